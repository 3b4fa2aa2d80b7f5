"""Online = batch for the rule language's new constructs (docs/rule-language.md): inertia with
instant events and start/end events, holdsAt, a fluent definition with act:except and ordered
pairs, streamed in random windows whose boundaries fall on events."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from kg.grounding.facts import EntityTable
from kg.grounding.rules import OnlineEpisode, Stream, load_definitions
from kg.grounding.rules.incremental import IncrementalEpisode
from kg.grounding.rules.interactions import evaluate
from kg.grounding.rules.online_engine import fact_rows, stream_facts

EX = "http://example.org/s#"
RULES = Path(__file__).parent / "data" / "rules" / "online_constructs.ttl"


def _episode(rng: np.random.Generator, n_frames: int, n_persons: int):
    names = tuple(f"p{i}" for i in range(n_persons))
    ents = EntityTable(names, (EX + "Person",) * n_persons, np.full(n_persons, -1))
    args = np.arange(n_persons).reshape(-1, 1)
    # movement state per person: 0 still, 1 walking, 2 running, in runs of 1-15 frames
    state = np.zeros((n_frames, n_persons), np.int64)
    for p in range(n_persons):
        t = 0
        while t < n_frames:
            k = int(rng.integers(1, 16))
            state[t : t + k, p] = rng.choice(3, p=[0.4, 0.4, 0.2])
            t += k
    # isolated appear / disappear events (never on consecutive frames)
    events = np.zeros((n_frames, n_persons), np.int64)
    for p in range(n_persons):
        times = np.sort(rng.choice(np.arange(0, n_frames, 2), size=4, replace=False))
        events[times[::2], p] = 1  # appear
        events[times[1::2], p] = 2  # disappear
    streams = {
        "state": Stream({EX + "Walking": {1}, EX + "Running": {2}}, args, 1, 0),
        "events": Stream({EX + "Appear": {1}, EX + "Disappear": {2}}, args, 1, 0),
    }
    return ents, streams, {"state": state, "events": events}


@pytest.mark.parametrize("seed", range(12))
def test_stream_equals_batch_for_inertia_and_negation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_frames = int(rng.integers(40, 120))
    rules = load_definitions(RULES)
    ents, streams, codes = _episode(rng, n_frames, int(rng.integers(2, 4)))
    batch_facts = stream_facts(streams, codes, workers=1)
    batch = evaluate(rules, batch_facts, ents, n_frames=n_frames)
    assert len(batch.derived), "the episode should derive something"
    # window boundaries: random, and on every event frame of the first person
    cuts = set(rng.integers(1, n_frames, size=int(rng.integers(1, 8))).tolist())
    cuts |= set(np.flatnonzero(codes["events"][:, 0]).tolist())
    bounds = sorted({0, n_frames, *(c for c in cuts if 0 < c < n_frames)})
    online = OnlineEpisode(rules, ents, streams)
    reported = []
    for a, b in itertools.pairwise(bounds):
        snap = online.push({k: v[a:b] for k, v in codes.items()})
        reported += fact_rows(snap.evaluation.derived, snap.new_final)
    final = online.finish()
    assert fact_rows(final.evaluation.derived) == fact_rows(batch.derived)
    # everything reported final on the way is in the batch result, with the same interval
    assert set(reported) <= set(fact_rows(batch.derived))


@pytest.mark.parametrize("seed", range(20))
def test_incremental_equals_batch(seed: int) -> None:
    """The incremental engine's final rows, over all windows and finish(), are the batch rows
    exactly, each once; with no memory beyond the computed span (the constructs file's
    definitions are pointwise, so none is needed)."""
    rng = np.random.default_rng(100 + seed)
    n_frames = int(rng.integers(40, 160))
    rules = load_definitions(RULES)
    ents, streams, codes = _episode(rng, n_frames, int(rng.integers(2, 4)))
    batch = evaluate(rules, stream_facts(streams, codes, workers=1), ents, n_frames=n_frames)
    cuts = set(rng.integers(1, n_frames, size=int(rng.integers(1, 12))).tolist())
    cuts |= set(np.flatnonzero(codes["events"][:, 0]).tolist())  # on events
    bounds = sorted({0, n_frames, *(c for c in cuts if 0 < c < n_frames)})
    inc = IncrementalEpisode(rules, ents, streams, memory_frames=0)
    got, early = [], 0
    for a, b in itertools.pairwise(bounds):
        out = inc.push({k: v[a:b] for k, v in codes.items()})
        got += fact_rows(out.final)
        early += len(out.final)
    got += fact_rows(inc.finish().final)
    assert sorted(got) == fact_rows(batch.derived)
    if n_frames > 100:
        assert early > 0  # results come out before the end


def test_incremental_grounding_points_at_inputs() -> None:
    """Every grounding edge of a final row points at an input fact reported by some window
    or at an earlier final row: provenance survives forgetting."""
    rng = np.random.default_rng(7)
    rules = load_definitions(RULES)
    ents, streams, codes = _episode(rng, 150, 3)
    inc = IncrementalEpisode(rules, ents, streams, memory_frames=0)
    known: set[int] = set()
    outs = [inc.push({k: v[a : a + 10] for k, v in codes.items()}) for a in range(0, 150, 10)]
    outs.append(inc.finish())
    edges = []
    for out in outs:
        known |= set(out.inputs.fact_id.tolist())
        edges.append((set(out.final.fact_id.tolist()), out.grounding))
    for out in outs:
        known |= set(out.final.fact_id.tolist())
    for _, g in edges:
        assert set(g.source.tolist()) <= known


def test_incremental_state_does_not_grow() -> None:
    """The same hour-like pattern repeated: what is kept after 4× the stream is what was kept
    after 1× (the state is the open intervals and the span, not the history)."""
    rng = np.random.default_rng(3)
    rules = load_definitions(RULES)
    ents, streams, codes = _episode(rng, 100, 3)
    inc = IncrementalEpisode(rules, ents, streams, memory_frames=0)
    sizes = []
    for _ in range(8):
        for a in range(0, 100, 10):
            inc.push({k: v[a : a + 10] for k, v in codes.items()})
        sizes.append(inc.state_size())
    assert max(sizes[4:]) <= max(sizes[:4]) + 5
