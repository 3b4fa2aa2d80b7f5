"""Allen's interval algebra (kg.grounding.time.allen): definitions, points, converse, composition.

The composition table shipped as data is checked entry by entry against brute force: every
triple of proper intervals with integer bounds in 0..5 (enough for all orderings of six
endpoints) is related, and the set of observed rel(a, c) for each (rel(a, b), rel(b, c)) must
*equal* the table entry.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import rdflib
from hypothesis import given, settings
from hypothesis import strategies as st
from rdflib.namespace import OWL, RDF

from kg.base.resources import ontology_dir
from kg.grounding.time import allen
from kg.grounding.time.allen import (
    CALCULUS,
    composition,
    composition_masks,
    converse,
    relate_intervals,
)
from kg.grounding.vocabulary import UNKNOWN

SETTINGS = settings(max_examples=200, deadline=None)
N = len(CALCULUS)
code = CALCULUS.code


def reference(b1, e1, b2, e2) -> list[str]:
    """Every base relation whose qs.ttl definition holds (proper intervals: exactly one)."""
    defs = {
        "b": e1 < b2,
        "bi": e2 < b1,
        "m": e1 == b2,
        "mi": e2 == b1,
        "o": b1 < b2 < e1 < e2,
        "oi": b2 < b1 < e2 < e1,
        "s": b1 == b2 and e1 < e2,
        "si": b1 == b2 and e2 < e1,
        "d": b2 < b1 and e1 < e2,
        "di": b1 < b2 and e2 < e1,
        "f": b2 < b1 and e1 == e2,
        "fi": b1 < b2 and e1 == e2,
        "eq": b1 == b2 and e1 == e2,
    }
    return [name for name, holds in defs.items() if holds]


def point_reference(b1, e1, b2, e2) -> str:
    """The point–interval convention of the module docstring, written out case by case."""
    if b1 == e1 and b2 == e2:  # two points
        return "b" if b1 < b2 else "bi" if b1 > b2 else "eq"
    if b1 == e1:  # point p = b1 vs proper interval [b2, e2)
        p = b1
        return "b" if p < b2 else "s" if p == b2 else "d" if p < e2 else "f" if p == e2 else "bi"
    return {"b": "bi", "s": "si", "d": "di", "f": "fi", "bi": "b"}[point_reference(b2, e2, b1, e1)]


SMALL = [(b, e) for b in range(6) for e in range(6) if b < e]  # proper intervals
WITH_POINTS = [(b, e) for b in range(6) for e in range(6) if b <= e]


def test_every_code_is_a_declared_ontology_class():
    graph = rdflib.Graph().parse(ontology_dir() / "qs.ttl", format="turtle")
    assert N == 13
    for iri in CALCULUS.relations:
        assert (rdflib.URIRef(iri), RDF.type, OWL.Class) in graph, iri
    iv = np.array(SMALL)
    a, b = np.meshgrid(np.arange(len(iv)), np.arange(len(iv)), indexing="ij")
    codes = relate_intervals(iv[a, 0], iv[a, 1], iv[b, 0], iv[b, 1])
    assert set(np.unique(codes).tolist()) == set(range(N))  # every relation occurs


def test_jepd_and_definitions_on_all_small_proper_intervals():
    pairs = list(itertools.product(SMALL, SMALL))
    b1, e1, b2, e2 = np.array([(p[0], p[1], q[0], q[1]) for p, q in pairs]).T
    codes = relate_intervals(b1, e1, b2, e2)
    for k, (p, q) in enumerate(pairs):
        holding = reference(*p, *q)
        assert len(holding) == 1, (p, q, holding)  # exactly one definition holds
        assert CALCULUS.short_names[codes[k]] == holding[0], (p, q)


def test_points_follow_the_point_interval_convention():
    pairs = [
        (p, q)
        for p, q in itertools.product(WITH_POINTS, WITH_POINTS)
        if p[0] == p[1] or q[0] == q[1]
    ]
    b1, e1, b2, e2 = np.array([(p[0], p[1], q[0], q[1]) for p, q in pairs]).T
    codes = relate_intervals(b1, e1, b2, e2)
    for k, (p, q) in enumerate(pairs):
        assert CALCULUS.short_names[codes[k]] == point_reference(*p, *q), (p, q)
        # the chosen relation is always one whose definition holds
        assert CALCULUS.short_names[codes[k]] in reference(*p, *q), (p, q)
    assert np.array_equal(converse(codes), relate_intervals(b2, e2, b1, e1))


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [
        ((0, 3), (3, 5), "m"),  # half-open: end == begin exactly, no shared frame
        ((0, 3), (4, 5), "b"),
        ((3, 5), (0, 3), "mi"),
        ((0, 3), (0, 3), "eq"),
        ((0, 2), (0, 3), "s"),
        ((1, 3), (0, 3), "f"),
        ((2, 2), (0, 3), "d"),  # a point inside
        ((0, 0), (0, 3), "s"),  # a point at the begin starts the interval
        ((3, 3), (0, 3), "f"),  # a point at the end finishes it
        ((0, 3), (3, 3), "fi"),
        ((4, 4), (4, 4), "eq"),
        ((0, np.inf), (5, np.inf), "fi"),  # infinite ends compare like OPEN: after every bound
    ],
)
def test_hand_written_boundaries(a, b, expected):
    assert CALCULUS.short_names[relate_intervals(a[0], a[1], b[0], b[1])] == expected


def test_integer_frames_are_exact_and_float_tolerance_is_named():
    assert relate_intervals(0, 10**15, 10**15, 10**15 + 1) == code("m")
    assert relate_intervals(0, 10**15, 10**15 + 1, 10**15 + 2) == code("b")
    assert relate_intervals(0.0, 1.0, 1.0 + 1e-9, 2.0) == code("b")
    assert relate_intervals(0.0, 1.0, 1.0 + 1e-9, 2.0, tolerance=1e-6) == code("m")
    assert relate_intervals(0.0, 1.0, 1.0 - 1e-9, 2.0, tolerance=1e-6) == code("m")
    assert relate_intervals(0.0, 1.0, 1e-7, 1.0 + 1e-7, tolerance=1e-6) == code("eq")
    assert relate_intervals(np.uint8(0), np.uint8(3), np.uint8(3), np.uint8(5)) == code("m")
    with pytest.raises(ValueError, match="tolerance"):
        relate_intervals(0, 1, 1, 2, tolerance=-1e-3)
    with pytest.raises(ValueError, match="tolerance"):
        relate_intervals(0, 1, 1, 2, tolerance=np.nan)


def test_shapes_masks_nan_and_bad_intervals():
    rng = np.random.default_rng(0)
    b1 = rng.integers(0, 50, (7, 4))
    e1 = b1 + rng.integers(0, 5, (7, 4))
    codes = relate_intervals(b1, e1, b1[:, :1], e1[:, :1])  # broadcast one interval per frame
    assert codes.shape == (7, 4) and codes.dtype == np.int8
    assert (codes[:, 0] == code("eq")).all()
    valid = np.ones((7, 4), dtype=bool)
    valid[2, 3] = False
    masked = relate_intervals(b1, e1, b1, e1, valid=valid)
    assert masked[2, 3] == UNKNOWN and (masked[valid] == code("eq")).all()
    nan = relate_intervals(np.array([0.0, np.nan]), np.array([1.0, 2.0]), 0.5, np.nan)
    assert nan.tolist() == [UNKNOWN, UNKNOWN]
    nan = relate_intervals(np.array([0.0, np.nan]), np.array([1.0, 2.0]), 0.5, 3.0)
    assert nan.tolist() == [code("o"), UNKNOWN]
    with pytest.raises(ValueError, match=r"interval b at index \(1, 2\) ends before it begins"):
        b2 = np.zeros((3, 4))
        e2 = np.ones((3, 4))
        e2[1, 2] = -1.0
        relate_intervals(0.0, 1.0, b2, e2)
    with pytest.raises(ValueError, match="broadcast"):
        relate_intervals(np.zeros(3), np.ones(3), np.zeros(4), np.ones(4))


def test_converse_is_an_involution_and_keeps_unknown():
    codes = np.arange(UNKNOWN, N, dtype=np.int8)
    inv = converse(codes)
    assert inv[0] == UNKNOWN and np.array_equal(converse(inv), codes)
    names = CALCULUS.short_names
    assert {names[c]: names[inv[c + 1]] for c in range(N)}["o"] == "oi"
    with pytest.raises(ValueError):
        converse(np.array([N]))


def test_decision_table_pairs_every_rule_with_its_converse():
    # all 81 outcomes of the four comparisons (b1:b2, e1:e2, e1:b2, b1:e2), reachable or not:
    # swapping the intervals flips each comparison and exchanges e1:b2 with b1:e2
    flip = [2, 1, 0]
    for k in range(81):
        bb, ee, eb, be = k // 27, k // 9 % 3, k // 3 % 3, k % 3
        swapped = 27 * flip[bb] + 9 * flip[ee] + 3 * flip[be] + flip[eb]
        assert allen._TABLE[swapped] == converse(allen._TABLE[k]), (bb, ee, eb, be)


@pytest.mark.parametrize("tolerance", [0.5, 1e-6, 10.0])
def test_tolerance_comparison_is_symmetric_in_floating_point(tolerance):
    # regression: y - t and y + t round differently, so comparing x with them was asymmetric
    # (here b1 = -1.3e-282 vs b2 = 0.5 with t = 0.5 was "<" one way and "=" the other way)
    b1, e1, b2, e2 = -1.3016710331180455e-282, 0.0, 0.5, 1.0
    ab = relate_intervals(b1, e1, b2, e2, tolerance=tolerance)
    ba = relate_intervals(b2, e2, b1, e1, tolerance=tolerance)
    assert ba == converse(ab)
    assert CALCULUS.short_names[relate_intervals(b1, e1, b2, e2, tolerance=0.5)] == "s"


def test_composition_table_equals_brute_force():
    iv = np.array(SMALL)
    a, b, c = (x.ravel() for x in np.meshgrid(*[np.arange(len(iv))] * 3, indexing="ij"))
    r_ab = relate_intervals(iv[a, 0], iv[a, 1], iv[b, 0], iv[b, 1])
    r_bc = relate_intervals(iv[b, 0], iv[b, 1], iv[c, 0], iv[c, 1])
    r_ac = relate_intervals(iv[a, 0], iv[a, 1], iv[c, 0], iv[c, 1])
    observed = np.zeros((N, N), dtype=np.uint16)
    np.bitwise_or.at(observed, (r_ab, r_bc), (1 << r_ac.astype(np.uint16)).astype(np.uint16))
    n_checked = 0
    for r1, r2 in itertools.product(range(N), range(N)):
        seen = {r for r in range(N) if observed[r1, r2] >> r & 1}
        assert seen == composition(r1, r2), (CALCULUS.short_names[r1], CALCULUS.short_names[r2])
        n_checked += 1
    assert n_checked == 169
    assert np.array_equal(composition_masks(), observed)


def test_composition_loader():
    assert composition("m", "m") == {code("b")}
    assert composition("b", "bi") == frozenset(range(N))
    assert composition(code("eq"), code("d")) == {code("d")}
    assert composition("m", "mi") == {code("f"), code("fi"), code("eq")}
    with pytest.raises(ValueError):
        composition(13, 0)
    with pytest.raises(KeyError):
        composition("x", "m")
    assert allen._COMPOSITION_FILE.is_file()


# ---------------------------------------------------------------------------------------------
# hypothesis: random intervals


def _interval(bound):
    return st.tuples(bound, bound).map(sorted)


INT_BOUND = st.integers(-20, 20)
FLOAT_BOUND = st.floats(-1e3, 1e3, allow_nan=False)


@SETTINGS
@given(st.lists(st.tuples(_interval(INT_BOUND), _interval(INT_BOUND)), min_size=1, max_size=30))
def test_jepd_on_random_integer_intervals(pairs):
    b1, e1, b2, e2 = np.array([(p[0], p[1], q[0], q[1]) for p, q in pairs]).T
    codes = relate_intervals(b1, e1, b2, e2)
    assert ((codes >= 0) & (codes < N)).all()
    for k, (p, q) in enumerate(pairs):
        holding = reference(*p, *q)
        if p[0] < p[1] and q[0] < q[1]:
            assert holding == [CALCULUS.short_names[codes[k]]]
        else:
            assert CALCULUS.short_names[codes[k]] == point_reference(*p, *q)


@SETTINGS
@given(
    st.lists(st.tuples(_interval(FLOAT_BOUND), _interval(FLOAT_BOUND)), min_size=1, max_size=30),
    st.sampled_from([0.0, 1e-6, 0.5, 10.0]),
)
def test_converse_law_with_any_tolerance(pairs, tolerance):
    b1, e1, b2, e2 = np.array([(p[0], p[1], q[0], q[1]) for p, q in pairs]).T
    ab = relate_intervals(b1, e1, b2, e2, tolerance=tolerance)
    ba = relate_intervals(b2, e2, b1, e1, tolerance=tolerance)
    assert ((ab >= 0) & (ab < N)).all()
    assert np.array_equal(ba, converse(ab))


@SETTINGS
@given(st.lists(st.tuples(*[_interval(FLOAT_BOUND)] * 3), min_size=1, max_size=30))
def test_composition_consistency_on_random_proper_intervals(triples):
    triples = [t for t in triples if all(lo < hi for lo, hi in t)]
    if not triples:
        return
    (ab, ae), (bb, be), (cb, ce) = (np.array(x).T for x in zip(*triples, strict=True))
    r_ab = relate_intervals(ab, ae, bb, be)
    r_bc = relate_intervals(bb, be, cb, ce)
    r_ac = relate_intervals(ab, ae, cb, ce)
    assert ((composition_masks()[r_ab, r_bc] >> r_ac) & 1).all()


@SETTINGS
@given(
    st.lists(st.tuples(_interval(FLOAT_BOUND), _interval(FLOAT_BOUND)), min_size=1, max_size=30),
    st.sampled_from([1e-6, 0.5, 10.0]),
    st.sampled_from([0.0, 1.0, -1.0]),
)
def test_converse_law_at_the_tolerance_boundary(pairs, tolerance, sign):
    # endpoints exactly one tolerance apart (up to rounding) are the hard case
    b1, e1, b2, e2 = np.array([(p[0], p[1], q[0], q[1]) for p, q in pairs]).T
    b2 = b1 + sign * tolerance
    e2 = np.maximum(e2, b2)
    ab = relate_intervals(b1, e1, b2, e2, tolerance=tolerance)
    ba = relate_intervals(b2, e2, b1, e1, tolerance=tolerance)
    assert ((ab >= 0) & (ab < N)).all()
    assert np.array_equal(ba, converse(ab))
