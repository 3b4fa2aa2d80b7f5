"""holds-in from relation series (kg/grounding/time/holds_in.py) against a scalar reference."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.base.intervals import maximal_intervals
from kg.grounding.facts import NO_ARG
from kg.grounding.time.holds_in import (
    check_frame_times,
    fact_types_for,
    holds_in,
    holds_in_quantity,
    holds_in_series,
    holds_in_single,
    hysteresis,
)
from kg.grounding.vocabulary import rcc8

TYPES = {"A": {0}, "B": {1, 2}, "C": {3}, "D": {0, 1, 2, 3}}


def reference(codes, fact_types, min_frames, close_gaps_frames):
    """Scalar per-pair loop: rows (type, pair, begin, end, open)."""
    n_frames, n_pairs = codes.shape
    rows = []
    for t, members in enumerate(fact_types.values()):
        for p in range(n_pairs):
            runs = []
            f = 0
            while f < n_frames:
                if codes[f, p] in members:
                    b = f
                    while f < n_frames and codes[f, p] in members:
                        f += 1
                    if runs and b - runs[-1][1] <= close_gaps_frames:
                        runs[-1][1] = f
                    else:
                        runs.append([b, f])
                else:
                    f += 1
            for b, e in runs:
                if e == n_frames or e - b >= min_frames:
                    rows.append((t, p, b, e, e == n_frames))
    return rows


def rows_of(facts):
    return list(
        zip(
            facts.type.tolist(),
            facts.args[:, 0].tolist(),
            facts.begin.tolist(),
            facts.end.tolist(),
            facts.open_end.tolist(),
            strict=True,
        )
    )


@st.composite
def code_arrays(draw, max_frames=40, max_pairs=4):
    n_frames = draw(st.integers(1, max_frames))
    n_pairs = draw(st.integers(1, max_pairs))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    switch = rng.random()  # how often the code changes
    codes = np.empty((n_frames, n_pairs), dtype=np.int8)
    codes[0] = rng.integers(-1, 4, n_pairs)
    for f in range(1, n_frames):
        change = rng.random(n_pairs) < switch
        codes[f] = np.where(change, rng.integers(-1, 4, n_pairs), codes[f - 1])
    return codes


@settings(max_examples=300, deadline=None)
@given(code_arrays(), st.integers(1, 4), st.integers(0, 3))
def test_matches_the_scalar_reference(codes, min_frames, gaps):
    args = np.arange(codes.shape[1])[:, None]
    facts = holds_in(codes, TYPES, args, min_frames=min_frames, close_gaps_frames=gaps)
    assert rows_of(facts) == reference(codes, TYPES, min_frames, gaps)
    assert facts.types == tuple(TYPES)
    assert facts.fact_id.tolist() == list(range(len(facts)))


def test_worked_example_of_the_module_docstring():
    codes = np.array([0, 1, 1, -1, 1, 1, 0, 0, 1, 1], dtype=np.int8)[:, None]
    got = {
        g: [
            (b, e, o)
            for _, _, b, e, o in rows_of(holds_in(codes, {"X": {1}}, [[0]], close_gaps_frames=g))
        ]
        for g in (0, 1, 2)
    }
    assert got == {
        0: [(1, 3, False), (4, 6, False), (8, 10, True)],
        1: [(1, 6, False), (8, 10, True)],
        2: [(1, 10, True)],
    }


def test_derived_relation_is_one_interval_not_fragments():
    calc = rcc8()
    contact = [s for s in calc.short_names if s != "dc"]
    types = fact_types_for(calc, {"qs:Contact": contact})
    seq = ["dc", "ec", "ec", "po", "po", "tpp", "dc"]
    codes = np.array([calc.code(s) for s in seq], dtype=np.int8)[:, None]
    facts = holds_in(codes, types, [[1, 2]])
    contact_rows = [r for r in rows_of(facts) if facts.types[r[0]] == "qs:Contact"]
    assert [(b, e) for _, _, b, e, _ in contact_rows] == [(1, 6)]
    ec = facts.types.index(calc.iri_of(calc.code("ec")))
    assert [(b, e) for t, _, b, e, _ in rows_of(facts) if t == ec] == [(1, 3)]
    assert facts.args[0].tolist() == [1, 2, NO_ARG, NO_ARG]


def test_unknown_never_holds_and_short_unknown_gaps_close():
    codes = np.array([1, 1, -1, -1, 1, -1, -1, -1], dtype=np.int8)[:, None]
    assert [(b, e) for *_, b, e, _ in rows_of(holds_in_single(codes, "X", [[0]]))] == [
        (0, 2),
        (4, 5),
    ]
    closed = holds_in_single(codes, "X", [[0]], close_gaps_frames=2)
    assert [(b, e, o) for *_, b, e, o in rows_of(closed)] == [(0, 5, False)]


def test_min_frames_keeps_open_intervals():
    codes = np.array([1, 0, 0, 1, 1, 1, 0, 0, 1], dtype=np.int8)[:, None]
    facts = holds_in_single(codes, "X", [[0]], min_frames=2)
    assert [(b, e, o) for *_, b, e, o in rows_of(facts)] == [(3, 6, False), (8, 9, True)]


def test_agrees_with_maximal_intervals_of_a_mask():
    rng = np.random.default_rng(1)
    holds = rng.random((300, 6)) < 0.5
    for gaps in (0, 2):
        iv = maximal_intervals(holds, close_gaps_frames=gaps)
        f = holds_in_single(
            holds.astype(np.int8), "X", np.arange(6)[:, None], close_gaps_frames=gaps
        )
        assert f.args[:, 0].tolist() == iv.series.tolist()
        assert (f.begin.tolist(), f.end.tolist()) == (iv.begin.tolist(), iv.end.tolist())
        assert f.open_end.tolist() == iv.open_end.tolist()


def test_fact_ids_start_where_asked():
    f = holds_in_single(np.array([[1], [0], [1]]), "X", [[0]], first_fact_id=10)
    assert f.fact_id.tolist() == [10, 11]


def test_single_class_series_must_be_one_zero_or_unknown():
    with pytest.raises(ValueError, match="1, 0 or -1"):
        holds_in_single(np.array([[2]]), "X", [[0]])


@pytest.mark.parametrize(
    "times, message",
    [
        ([0.0, 0.1, 0.1, 0.2], "index 2 .*duplicates.*index 1"),
        ([0.0, 0.2, 0.1, 0.3], "index 2 .*earlier than.*index 1"),
        ([0.0, float("nan")], "index 1 is NaN"),
    ],
)
def test_bad_frame_times_are_rejected_naming_the_index(times, message):
    codes = np.zeros((len(times), 1), dtype=np.int8)
    with pytest.raises(ValueError, match=message):
        holds_in(codes, {"X": {0}}, [[0]], frame_times=times)
    check_frame_times([0.0, 1.0, 2.5])


def test_bad_parameters_are_rejected():
    codes = np.zeros((3, 1), dtype=np.int8)
    with pytest.raises(ValueError, match="min_frames"):
        holds_in(codes, {"X": {0}}, [[0]], min_frames=0)
    with pytest.raises(ValueError, match="close_gaps_frames"):
        holds_in(codes, {"X": {0}}, [[0]], close_gaps_frames=-1)
    with pytest.raises(ValueError, match="args"):
        holds_in(codes, {"X": {0}}, [[0], [1]])
    with pytest.raises(ValueError, match="negative code"):
        holds_in(codes, {"X": {-1}}, [[0]])


def hysteresis_reference(values, enter_below, exit_above):
    out = np.zeros(values.shape, dtype=bool)
    for s in range(values.shape[1]):
        state = False
        for f, v in enumerate(values[:, s]):
            if v < enter_below:
                state = True
            elif v > exit_above:
                state = False
            out[f, s] = state and not np.isnan(v)
    return out


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.lists(
            st.one_of(st.floats(0.0, 5.0), st.just(float("nan")), st.sampled_from([2.0, 3.0])),
            min_size=3,
            max_size=3,
        ),
        min_size=1,
        max_size=40,
    ),
    st.sampled_from([(2.0, 3.0), (2.5, 2.5), (1.0, 4.0)]),
)
def test_hysteresis_matches_a_frame_loop(values, thresholds):
    v = np.array(values)
    assert (hysteresis(v, *thresholds) == hysteresis_reference(v, *thresholds)).all()


def test_contact_begins_below_2cm_and_ends_above_3cm():
    d = np.array([0.05, 0.019, 0.025, 0.029, 0.031, 0.025, 0.015, np.nan, 0.025, 0.04])
    facts = holds_in_quantity(d, "qs:Touches", [[0, 1]], enter_below=0.02, exit_above=0.03)
    assert [(b, e) for *_, b, e, _ in rows_of(facts)] == [(1, 4), (6, 7), (8, 9)]
    bridged = holds_in_quantity(
        d, "qs:Touches", [[0, 1]], enter_below=0.02, exit_above=0.03, close_gaps_frames=1
    )
    assert [(b, e) for *_, b, e, _ in rows_of(bridged)] == [(1, 4), (6, 9)]
    with pytest.raises(ValueError, match="enter_below <= exit_above"):
        hysteresis(d, 0.03, 0.02)


def test_hysteresis_handles_many_columns_in_blocks():
    rng = np.random.default_rng(2)
    v = rng.random((50, 70_000)).astype(np.float64) * 4  # more than one column block
    v[rng.random(v.shape) < 0.05] = np.nan
    got = hysteresis(v, 1.5, 2.5)
    assert (got[:, :5] == hysteresis_reference(v[:, :5], 1.5, 2.5)).all()
    assert (got[:, -5:] == hysteresis_reference(v[:, -5:], 1.5, 2.5)).all()


def test_docstring_examples_run():
    # by name: the package kg.grounding.time re-exports the function holds_in, which shadows
    # the module of the same name as an attribute of the package
    module = importlib.import_module("kg.grounding.time.holds_in")

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0


def test_relation_series_objects_are_accepted():
    from types import SimpleNamespace

    calc = rcc8()
    codes = np.array([[calc.code("ec")], [calc.code("ec")], [calc.code("dc")]], dtype=np.int8)
    facts = holds_in_series(SimpleNamespace(codes=codes, pairs=np.array([[0, 1]]), calculus=calc))
    assert facts.types == calc.relations and len(facts) == 2
    motion = SimpleNamespace(
        codes=np.array([[1], [0]], dtype=np.int8),
        pairs=np.array([[0, 1]]),
        calculus="qs:Approaching",
    )
    assert holds_in_series(motion).types == ("qs:Approaching",)
