"""Online holds-in (kg/grounding/time/online.py) equals batch holds-in, whatever the windows."""

from __future__ import annotations

import doctest
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grounding.time.holds_in import holds_in
from kg.grounding.time.online import OnlineHoldsIn

TYPES = {"A": {0}, "B": {1, 2}, "C": {3}}


def rows(facts):
    return sorted(
        zip(
            facts.type.tolist(),
            map(tuple, facts.args.tolist()),
            facts.begin.tolist(),
            facts.end.tolist(),
            facts.open_end.tolist(),
            strict=True,
        )
    )


def run_online(codes, cuts, **params):
    args = np.arange(codes.shape[1])[:, None]
    online = OnlineHoldsIn(TYPES, args, **params)
    out, ids = [], []
    bounds = [0, *sorted(set(cuts)), codes.shape[0]]
    for s, e in itertools.pairwise(bounds):
        f = online.push(codes[s:e])
        assert not f.open_end.any()  # only finished intervals come out before the end
        out += rows(f)
        ids += f.fact_id.tolist()
    f = online.finish()
    out += rows(f)
    ids += f.fact_id.tolist()
    assert ids == list(range(len(ids)))
    return sorted(out)


@st.composite
def streams(draw):
    n_frames = draw(st.integers(1, 60))
    n_pairs = draw(st.integers(1, 3))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    switch = rng.random()
    codes = np.empty((n_frames, n_pairs), dtype=np.int8)
    codes[0] = rng.integers(-1, 4, n_pairs)
    for f in range(1, n_frames):
        codes[f] = np.where(
            rng.random(n_pairs) < switch, rng.integers(-1, 4, n_pairs), codes[f - 1]
        )
    # Window boundaries: some random, some exactly on events (frames where a code changes,
    # i.e. where a run starts or ends), plus their neighbours.
    events = sorted({int(f) for f in np.flatnonzero((codes[1:] != codes[:-1]).any(axis=1)) + 1})
    on_events = draw(st.lists(st.sampled_from(events), max_size=6)) if events else []
    near = [f + d for f in on_events for d in draw(st.lists(st.sampled_from([-1, 1]), max_size=1))]
    random_cuts = draw(st.lists(st.integers(1, max(1, n_frames - 1)), max_size=6))
    cuts = [c for c in on_events + near + random_cuts if 0 < c < n_frames]
    return codes, cuts


@settings(max_examples=400, deadline=None)
@given(streams(), st.integers(1, 4), st.integers(0, 3))
def test_online_equals_batch(stream, min_frames, gaps):
    codes, cuts = stream
    args = np.arange(codes.shape[1])[:, None]
    batch = rows(holds_in(codes, TYPES, args, min_frames=min_frames, close_gaps_frames=gaps))
    online = run_online(codes, cuts, min_frames=min_frames, close_gaps_frames=gaps)
    assert online == batch


@pytest.mark.parametrize("gaps", [0, 2])
def test_one_frame_windows_equal_batch(gaps):
    rng = np.random.default_rng(5)
    codes = rng.integers(-1, 4, (200, 4)).astype(np.int8)
    codes = np.repeat(codes, rng.integers(1, 4, 200), axis=0)
    args = np.arange(4)[:, None]
    batch = rows(holds_in(codes, TYPES, args, min_frames=2, close_gaps_frames=gaps))
    assert (
        run_online(codes, range(1, codes.shape[0]), min_frames=2, close_gaps_frames=gaps) == batch
    )


def test_gap_closing_waits_and_open_intervals_stay_open():
    online = OnlineHoldsIn({"X": {1}}, [[0]], close_gaps_frames=2)
    assert len(online.push(np.array([[1], [1], [0], [0]]))) == 0  # gap of 2 may still close
    assert len(online.push(np.array([[1]]))) == 0  # it did: [0, 5) is still running
    f = online.push(np.array([[0], [0], [0]]))  # gap of 3 > 2: finished
    assert (f.begin.tolist(), f.end.tolist(), f.open_end.tolist()) == ([0], [5], [False])
    online.push(np.array([[1], [1]]))
    f = online.finish()
    assert (f.begin.tolist(), f.end.tolist(), f.open_end.tolist()) == ([8], [10], [True])


def test_empty_windows_and_misuse():
    online = OnlineHoldsIn({"X": {1}}, [[0], [1]])
    assert len(online.push(np.zeros((0, 2), dtype=np.int8))) == 0
    with pytest.raises(ValueError, match="pairs"):
        online.push(np.zeros((3, 1), dtype=np.int8))
    online.push(np.zeros((2, 2), dtype=np.int8), frame_times=[0.0, 0.1])
    with pytest.raises(ValueError, match="not after the previous"):
        online.push(np.zeros((1, 2), dtype=np.int8), frame_times=[0.1])
    assert online.frames_seen == 2
    online.finish()
    with pytest.raises(RuntimeError):
        online.push(np.zeros((1, 2), dtype=np.int8))


def test_docstring_examples_run():
    import kg.grounding.time.online as module

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
