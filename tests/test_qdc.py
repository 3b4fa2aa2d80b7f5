"""QDC distance and size (Clementini, Di Felice & Hernández 1997; Gerevini & Renz 2002)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grounding.geometry import Balls, Boxes, Points
from kg.grounding.space import qdc
from kg.grounding.vocabulary import UNKNOWN, qdc_distance, qdc_size

ADJ, NEAR, FAR = (qdc_distance().code(n) for n in ("adjacent", "near", "far"))
SMALLER, EQUI, LARGER = (qdc_size().code(n) for n in ("smaller", "equi", "larger"))

coord = st.floats(-3, 3, allow_nan=False, width=32)
extent = st.floats(0, 1, allow_nan=False, width=32)


def boxes(rows, dim=3):
    c = np.array([r[:dim] for r in rows], dtype=float)[None]
    half = np.array([r[dim : 2 * dim] for r in rows], dtype=float)[None]
    return Boxes.from_centres(c, half, np.ones(c.shape[:2], bool))


box_rows = st.lists(st.tuples(*([coord] * 3 + [extent] * 3)), min_size=2, max_size=5)


def all_pairs(n):
    return np.array([(i, j) for i in range(n) for j in range(n)])


@settings(max_examples=200, deadline=None)
@given(box_rows, st.booleans())
def test_jepd_and_converse(rows, relative):
    b = boxes(rows)
    pairs = all_pairs(len(rows))
    kw = {"relative_to_size": relative}
    d = qdc.relate_distance(b, pairs, **kw)
    assert d.dtype == np.int8 and np.all(np.isin(d, [ADJ, NEAR, FAR]))
    np.testing.assert_array_equal(
        qdc.relate_distance(b, pairs[:, ::-1].copy(), **kw), qdc.converse_distance(d)
    )
    s = qdc.relate_size(b, pairs)
    assert np.all(np.isin(s, [SMALLER, EQUI, LARGER]))
    np.testing.assert_array_equal(qdc.relate_size(b, pairs[:, ::-1].copy()), qdc.converse_size(s))
    # diagonal: adjacent (gap 0) and equi
    diag = pairs[:, 0] == pairs[:, 1]
    assert np.all(d[0, diag] == ADJ) and np.all(s[0, diag] == EQUI)
    # the codes agree with the gap
    g = qdc.gap(b, pairs)
    np.testing.assert_array_equal(d if relative else qdc.distance_codes(g), d)


def test_thresholds_inclusive_at_boundary():
    # binary fractions, so the gap equals the threshold exactly
    p = Points(
        np.array(
            [[[0.0, 0, 0], [0.25, 0, 0], [0.5, 0, 0], [0.5 + 2**-20, 0, 0], [0.25 + 2**-20, 0, 0]]]
        ),
        np.ones((1, 5), bool),
    )
    pairs = np.array([[0, 1], [0, 2], [0, 3], [0, 4]])
    codes = qdc.relate_distance(p, pairs, adjacent_m=0.25, near_m=0.5)
    assert codes[0].tolist() == [ADJ, NEAR, FAR, NEAR]
    b = Boxes(
        np.array([[[0.0, 0], [1.25, 0]]]), np.array([[[1.0, 1], [2.0, 1]]]), np.ones((1, 2), bool)
    )
    assert qdc.relate_distance(b, np.array([[0, 1]]), adjacent_m=0.25)[0, 0] == ADJ
    assert qdc.relate_distance(b, np.array([[0, 1]]), adjacent_m=0.125)[0, 0] == NEAR
    # zero thresholds: adjacent is exactly touching
    touch = Boxes(
        np.array([[[0.0, 0], [1.0, 0]]]), np.array([[[1.0, 1], [2.0, 1]]]), np.ones((1, 2), bool)
    )
    assert qdc.relate_distance(touch, np.array([[0, 1]]), adjacent_m=0, near_m=0)[0, 0] == ADJ


def test_relative_thresholds():
    # a 2 m box and a 0.2 m box 0.3 m apart: L = 2, d1 = 0.2, d2 = 2
    b = Boxes(
        np.array([[[0.0, 0], [2.3, 0], [10.0, 0]]]),
        np.array([[[2.0, 2], [2.5, 0.2], [10.2, 0.2]]]),
        np.ones((1, 3), bool),
    )
    pairs = np.array([[0, 1], [1, 0], [0, 2]])
    assert qdc.relate_distance(b, pairs, relative_to_size=True)[0].tolist() == [NEAR, NEAR, FAR]
    assert qdc.relate_distance(b, pairs, relative_to_size=True, adjacent_factor=0.2)[
        0
    ].tolist() == [ADJ, ADJ, FAR]


def test_mixed_entities_exact_gap():
    ball = Balls(np.array([[[0.0, 0, 0]]]), np.array([[0.5]]), np.ones((1, 1), bool))
    box = Boxes(np.array([[[2.0, -1, -1]]]), np.array([[[3.0, 1, 1]]]), np.ones((1, 1), bool))
    pt = Points(np.array([[[0.0, 3, 0]]]), np.ones((1, 1), bool))
    p = np.array([[0, 0]])
    assert qdc.gap(ball, p, b=box)[0, 0] == pytest.approx(1.5)
    assert qdc.gap(pt, p, b=ball)[0, 0] == pytest.approx(2.5)
    assert qdc.gap(pt, p, b=box)[0, 0] == pytest.approx(np.hypot(2, 2))
    assert qdc.relate_distance(ball, p, b=box, adjacent_m=1.5, near_m=2)[0, 0] == ADJ
    assert qdc.relate_distance(ball, p, b=box, adjacent_m=1.0, near_m=2)[0, 0] == NEAR


def test_size():
    b = boxes([(0, 0, 0, 1, 1, 1), (5, 0, 0, 1, 1, 1.05), (9, 0, 0, 1, 1, 2)])
    pairs = np.array([[0, 1], [0, 2], [2, 0], [1, 0]])
    assert qdc.relate_size(b, pairs)[0].tolist() == [EQUI, SMALLER, LARGER, EQUI]
    assert qdc.relate_size(b, pairs, equal_size_ratio=0.01)[0].tolist() == [
        SMALLER,
        SMALLER,
        LARGER,
        LARGER,
    ]
    disc = Balls(np.zeros((1, 2, 2)), np.array([[1.0, 1.0]]), np.ones((1, 2), bool))
    assert qdc.size(disc)[0, 0] == pytest.approx(np.pi)
    pts = Points(np.zeros((1, 2, 3)), np.ones((1, 2), bool))
    assert qdc.relate_size(pts, np.array([[0, 1]]))[0, 0] == EQUI


def test_masked_is_unknown():
    b = Boxes(np.zeros((2, 2, 3)), np.ones((2, 2, 3)), np.array([[True, False], [True, True]]))
    pairs = np.array([[0, 1]])
    for rel in (
        qdc.relate_distance(b, pairs),
        qdc.relate_distance(b, pairs, relative_to_size=True),
        qdc.relate_size(b, pairs),
    ):
        assert rel[:, 0].tolist() == [UNKNOWN, rel[1, 0]] and rel[1, 0] != UNKNOWN
    assert np.isnan(qdc.gap(b, pairs)[0, 0])
    assert qdc.distance_codes(np.array([np.nan, 0.0]))[0] == UNKNOWN
    assert qdc.converse_size(np.array([UNKNOWN], np.int8))[0] == UNKNOWN


def test_codes_come_from_the_ontology():
    assert qdc_distance().relations == qdc.DISTANCE_RELATIONS
    assert qdc_size().relations == qdc.SIZE_RELATIONS
    assert (qdc.ADJACENT, qdc.NEAR, qdc.FAR) == (ADJ, NEAR, FAR)


def test_bad_input():
    b = boxes([(0, 0, 0, 1, 1, 1), (5, 0, 0, 1, 1, 1)])
    p = np.array([[0, 1]])
    with pytest.raises(ValueError, match="adjacent_m"):
        qdc.relate_distance(b, p, adjacent_m=1, near_m=0.5)
    with pytest.raises(ValueError, match="near_m"):
        qdc.relate_distance(b, p, near_m=-1)
    with pytest.raises(ValueError, match="adjacent_factor"):
        qdc.relate_distance(b, p, relative_to_size=True, adjacent_factor=2, near_factor=1)
    with pytest.raises(ValueError, match="equal_size_ratio"):
        qdc.relate_size(b, p, equal_size_ratio=-0.1)
    with pytest.raises(ValueError, match="row 0"):
        qdc.relate_distance(b, np.array([[0, 2]]))
    other = Boxes(np.zeros((3, 1, 3)), np.ones((3, 1, 3)), np.ones((3, 1), bool))
    with pytest.raises(ValueError, match="time axes"):
        qdc.gap(b, p, b=other)
