"""The synthetic surveillance stream (issue 14) and the activity definitions on it.

Two kinds of check. The generator's: the stream has the size of a CAVIAR-like benchmark, is
deterministic, its derived inputs (facts, events, distances) say what its records say, and it
exercises every construct of the rule language the four definitions use (each activity
occurs; the negations, the union and the thresholds all change results). The engine's: on
several seeds, the rule engine's intervals for ``docs/examples/surveillance.ttl`` equal the
independent frame-by-frame evaluation of ``tests/surveillance_reference.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rdflib
import surveillance_reference as ref
from rdflib.namespace import RDF, RDFS, SKOS

from kg.base.vocab import ACT, QS
from kg.synthetic.surveillance import (
    EX,
    INACTIVE,
    STATE_CLASSES,
    UNTRACKED,
    surveillance_stream,
    surveillance_windows,
)

EXAMPLE = Path(__file__).resolve().parent.parent / "docs" / "examples" / "surveillance.ttl"

#: The size the stream is built to: CAVIAR-like, as RTEC is measured on.
TARGET_RECORDS = 180_000


@pytest.fixture(scope="module")
def full():
    return surveillance_stream()


@pytest.fixture(scope="module")
def full_masks(full):
    return ref.masks(full)


@pytest.fixture(scope="module")
def small():
    return surveillance_stream(seconds=120, persons=6, objects=2, seed=1)


# --------------------------------------------------------------------------------------------
# The generator
# --------------------------------------------------------------------------------------------


def test_full_size_is_a_long_term_surveillance_benchmark(full):
    assert full.n_frames == 25_000 and full.rate_hz == 25.0
    assert (full.n_persons, full.n_objects) == (10, 3)
    assert full.pairs.shape == (13 * 12 // 2, 2)
    assert abs(full.records - TARGET_RECORDS) <= 0.1 * TARGET_RECORDS, full.records
    # everybody comes and goes: several visits per person, several stays per object
    visits = np.bincount(full.appear[:, 1], minlength=13)
    assert (visits[:10] >= 3).all() and (visits[10:] >= 3).all(), visits
    assert len(full.disappear) >= len(full.appear) - 13


def test_same_seed_same_stream_other_seed_other_stream():
    a, b = (surveillance_stream(seconds=60, persons=4, objects=1, seed=7) for _ in range(2))
    for name in ("codes", "abrupt", "positions", "appear", "disappear", "distance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.facts.types == b.facts.types
    np.testing.assert_array_equal(a.facts.begin, b.facts.begin)
    c = surveillance_stream(seconds=60, persons=4, objects=1, seed=8)
    assert not np.array_equal(a.codes, c.codes)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="positive"):
        surveillance_stream(seconds=0)
    with pytest.raises(ValueError, match="2 persons"):
        surveillance_stream(persons=1)


def test_records_are_whole_pixels_where_tracked_and_nothing_elsewhere(small):
    tracked = small.tracked
    assert set(np.unique(small.codes)) <= {UNTRACKED, *STATE_CLASSES}
    assert (np.isnan(small.positions).any(axis=-1) == ~tracked).all()
    xy = small.positions[tracked]
    np.testing.assert_array_equal(xy, np.round(xy))
    assert not small.abrupt[~tracked].any()
    objects = slice(small.n_persons, None)
    codes = small.codes[:, objects]
    assert (codes[codes != UNTRACKED] == INACTIVE).all()
    assert not small.abrupt[:, objects].any()
    assert small.entities.classes == (str(QS.Person),) * 6 + (str(EX.CarriedObject),) * 2


def test_events_are_the_first_and_last_frames_of_each_tracked_run(small):
    n = small.n_frames
    appear, disappear = [], []
    for e in range(small.codes.shape[1]):
        for b, end, still_tracked in ref.runs(small.tracked[:, e]):
            appear.append((b, e))
            if not still_tracked:
                disappear.append((end - 1, e))
    assert sorted(map(tuple, small.appear.tolist())) == sorted(appear)
    assert sorted(map(tuple, small.disappear.tolist())) == sorted(disappear)
    assert (small.disappear[:, 0] < n - 1).all()


def _raster(facts, cls: str, shape) -> np.ndarray:
    """Per frame and entity, whether a fact of ``cls`` holds (unary facts)."""
    out = np.zeros(shape, dtype=int)
    rows = np.flatnonzero(np.array(facts.types)[facts.type] == cls)
    for r in rows:
        out[facts.begin[r] : facts.end[r], facts.args[r, 0]] += 1
    return out


def test_the_input_facts_say_what_the_records_say(small):
    f, shape = small.facts, small.codes.shape
    for code, cls in STATE_CLASSES.items():
        np.testing.assert_array_equal(_raster(f, cls, shape), small.codes == code, err_msg=cls)
    np.testing.assert_array_equal(_raster(f, str(EX.Abrupt), shape), small.abrupt)
    for cls, events in ((EX.Appear, small.appear), (EX.Disappear, small.disappear)):
        expected = np.zeros(shape, dtype=int)
        expected[events[:, 0], events[:, 1]] = 1
        np.testing.assert_array_equal(_raster(f, str(cls), shape), expected, err_msg=cls)
    events = np.isin(np.array(f.types)[f.type], [str(EX.Appear), str(EX.Disappear)])
    assert (f.end[events] - f.begin[events] == 1).all() and not f.open_end[events].any()
    assert (f.open_end[~events] == (f.end[~events] == small.n_frames)).all()
    assert len(np.unique(f.fact_id)) == len(f)


def test_distances_are_from_the_positions_and_nan_where_untracked(small):
    i, j = small.pairs.T
    assert (i < j).all()
    expected = np.linalg.norm(small.positions[:, i] - small.positions[:, j], axis=-1)
    np.testing.assert_allclose(small.distance, expected, rtol=0, atol=1e-9)
    both = small.tracked[:, i] & small.tracked[:, j]
    assert (np.isnan(small.distance) == ~both).all()


def test_windows_partition_the_stream(small):
    windows = list(surveillance_windows(small, window_s=50))
    assert [(w.begin, w.end) for w in windows] == [(0, 1250), (1250, 2500), (2500, 3000)]
    np.testing.assert_array_equal(np.concatenate([w.codes for w in windows]), small.codes)
    np.testing.assert_array_equal(np.concatenate([w.abrupt for w in windows]), small.abrupt)
    np.testing.assert_array_equal(np.concatenate([w.positions for w in windows]), small.positions)
    for name in ("appear", "disappear"):
        parts = [getattr(w, name) for w in windows]
        np.testing.assert_array_equal(np.concatenate(parts), getattr(small, name))
        for w, part in zip(windows, parts, strict=True):
            assert ((part[:, 0] >= w.begin) & (part[:, 0] < w.end)).all()
    with pytest.raises(ValueError, match="at least one frame"):
        next(surveillance_windows(small, window_s=0))


# --------------------------------------------------------------------------------------------
# The stream exercises the definitions (from the reference)
# --------------------------------------------------------------------------------------------


def test_every_activity_occurs_many_times_at_full_size(full):
    counts = ref.counts(ref.reference_intervals(full))
    assert counts["person"] >= 50, counts
    assert counts["leaving_object"] >= 10, counts
    assert counts["meeting"] >= 50, counts
    assert counts["moving"] >= 50, counts


def test_every_activity_occurs_on_a_200_s_stream():
    counts = ref.counts(ref.reference_intervals(surveillance_stream(seconds=200, seed=2)))
    assert min(counts.values()) >= 2, counts


def test_the_negations_cut_intervals(full, full_masks):
    x = ref.inputs(full)
    pairs = x.ordered_persons()
    walking_close = (
        x.walking[:, :, None] & x.walking[:, None, :] & x.close(ref.MOVING_CLOSE_PX) & pairs
    )
    assert (walking_close & ~full_masks["moving"]).sum() >= 50  # abrupt(P1) / abrupt(P2)
    still_close = (x.active | x.inactive)[:, :, None] & x.close(ref.MEETING_CLOSE_PX) & pairs
    assert (still_close & ~full_masks["meeting"]).sum() >= 50  # running(P2)


def test_the_union_merges_intervals_of_both_meeting_definitions(full, full_masks):
    """Some meeting intervals need both definitions: the first person is active in part of
    it and inactive in the rest, so only the union gives one maximal interval."""
    x = ref.inputs(full)
    meeting = full_masks["meeting"]
    spanning = 0
    for p1, p2 in zip(*np.nonzero(meeting.any(axis=0)), strict=True):
        for b, e, _ in ref.runs(meeting[:, p1, p2]):
            spanning += bool(x.active[b:e, p1].any() and x.inactive[b:e, p1].any())
    assert spanning >= 10


def test_distances_exactly_at_the_thresholds_occur(full):
    """Whole-pixel positions make distances of exactly 25, 30 and 34 px: the inclusive bound
    is exercised, not just approached."""
    for threshold in (ref.MEETING_CLOSE_PX, ref.LEAVING_CLOSE_PX, ref.MOVING_CLOSE_PX):
        assert (full.distance == threshold).sum() >= 20, threshold


def test_inertia_spans_absences_and_objects_stay_left(full_masks):
    present = full_masks["person"]
    assert all(len(ref.runs(present[:, p])) >= 3 for p in range(10))
    left = full_masks["leaving_object"]
    assert left.any(axis=0)[:10, 10:].sum() >= 6  # several (person, object) tuples


# --------------------------------------------------------------------------------------------
# The reference itself, on hand-made cases
# --------------------------------------------------------------------------------------------


def test_reference_simple_fluent_semantics():
    n = 12
    init, term = np.zeros(n, bool), np.zeros(n, bool)
    init[[1, 3, 8]] = True  # 3 while holding: ignored
    term[[5, 8]] = True  # 8 with an initiation: the end wins
    holds = ref.simple_fluent(init, term)
    assert ref.runs(holds) == [(2, 6, False)]
    init[10] = True  # no later end: open
    assert ref.runs(ref.simple_fluent(init, term)) == [(2, 6, False), (11, 12, True)]


def test_reference_runs():
    holds = np.array([1, 1, 0, 0, 1, 0, 1, 1], dtype=bool)
    assert ref.runs(holds) == [(0, 2, False), (4, 5, False), (6, 8, True)]
    assert ref.runs(np.zeros(3, bool)) == []


# --------------------------------------------------------------------------------------------
# The example file, and the engine against the reference
# --------------------------------------------------------------------------------------------


def test_the_example_declares_its_classes_and_definitions():
    g = rdflib.Graph().parse(EXAMPLE)
    expected_parents = {
        **{cls: ACT.InputFluent for cls in STATE_CLASSES.values()},
        str(EX.Abrupt): ACT.InputFluent,
        str(EX.Appear): ACT.InstantEvent,
        str(EX.Disappear): ACT.InstantEvent,
        str(EX.CarriedObject): QS.PhysicalObject,
        **{cls: QS.Fluent for cls in ref.ACTIVITIES.values()},
    }
    for cls, parent in expected_parents.items():
        node = rdflib.URIRef(cls)
        assert (node, RDFS.subClassOf, parent) in g, cls
        assert g.value(node, SKOS.definition) is not None, cls
    kinds = {ACT.SimpleFluentDefinition: 2, ACT.FluentDefinition: 3}
    for kind, count in kinds.items():
        assert len(set(g.subjects(RDF.type, kind))) == count, kind
    meeting = list(g.subjects(ACT.defines, EX.Meeting))
    assert len(meeting) == 2  # the union
    bounds = sorted(float(v) for v in g.objects(None, ACT.atMost))
    assert bounds == [25.0, 25.0, 30.0, 34.0]


def _engine_intervals(stream) -> ref.Intervals:
    from kg.grounding.rules import evaluate, load_definitions

    rules = load_definitions(EXAMPLE)
    evaluation = evaluate(
        rules,
        stream.facts,
        stream.entities,
        quantities=(stream.quantity_series(),),
        rate_hz=stream.rate_hz,
        n_frames=stream.n_frames,
    )
    d, names = evaluation.derived, stream.entities.names
    arity = {cls: 1 if short == "person" else 2 for short, cls in ref.ACTIVITIES.items()}
    out: ref.Intervals = {}
    for row in range(len(d)):
        cls = d.types[d.type[row]]
        if cls in arity:
            key = (cls, tuple(names[a] for a in d.args[row, : arity[cls]]))
            out.setdefault(key, []).append(
                (int(d.begin[row]), int(d.end[row]), bool(d.open_end[row]))
            )
    return {key: sorted(ivs) for key, ivs in out.items()}


def _assert_same(got: ref.Intervals, expected: ref.Intervals) -> None:
    for short, cls in ref.ACTIVITIES.items():
        g = {k: v for k, v in got.items() if k[0] == cls}
        e = {k: v for k, v in expected.items() if k[0] == cls}
        wrong = [k[1] for k in sorted(set(g) | set(e)) if g.get(k) != e.get(k)]
        assert not wrong, (
            f"{short}: {len(wrong)} argument tuples differ, first {wrong[0]}: engine "
            f"{g.get((cls, wrong[0]))}, reference {e.get((cls, wrong[0]))}"
        )


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_engine_equals_reference_on_small_streams(seed):
    stream = surveillance_stream(seconds=120, persons=6, objects=2, seed=seed)
    expected = ref.reference_intervals(stream)
    assert expected  # something to compare
    _assert_same(_engine_intervals(stream), expected)


def test_engine_equals_reference_at_full_size(full):
    _assert_same(_engine_intervals(full), ref.reference_intervals(full))
