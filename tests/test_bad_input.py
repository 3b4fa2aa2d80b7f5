"""Bad input across the grounding modules (issue #3, "Bad input").

Geometry with wrong shapes, mismatched time axes, negative sizes or inconsistent polygons raises
a clear error naming the entity and frame (where there is one); NaN becomes masked, is counted
(``n_masked_nan`` of the geometry, passed on by every ``RelationSeries``) and yields UNKNOWN,
never a relation.
"""

from __future__ import annotations

import numpy as np
import pytest

from kg.base.vocab import QS
from kg.grounding.geometry import (
    Balls,
    Boxes,
    GeometryError,
    IndexRangeError,
    OrientedPoints,
    Points,
    Polylines,
    Segments,
)
from kg.grounding.space import block_algebra, kinematics, lr, motion, opra, qdc, rcc
from kg.grounding.time import allen
from kg.grounding.vocabulary import UNKNOWN

T = 20
ONE = np.ones((T, 2), dtype=bool)
PAIRS = np.array([[0, 1], [1, 0]])


def boxes(n_frames=T, dim=3, names=None) -> Boxes:
    lo = np.zeros((n_frames, 2, dim))
    lo[:, 1, 0] = 2.0
    return Boxes(lo, lo + 1.0, np.ones((n_frames, 2), bool), names)


def points(n_frames=T, dim=3) -> Points:
    xyz = np.zeros((n_frames, 2, dim))
    xyz[:, 1, 0] = 2.0
    return Points(xyz, np.ones((n_frames, 2), bool))


# --- geometry: shapes ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Points(np.zeros((T, 2)), ONE), r"xyz must have shape \(n_frames, n_entities, k\)"),
        (lambda: Points(np.zeros((T, 2, 4)), ONE), "dimension must be 2 or 3"),
        (lambda: Points(np.zeros((T, 2, 3)), np.ones((T, 3), bool)), "valid must have shape"),
        (lambda: Points(np.zeros((T, 2, 3)), ONE, ("a",)), "1 names for 2 entities"),
        (lambda: Points([["x"]], ONE), "numeric"),
        (lambda: Boxes(np.zeros((T, 2, 3)), np.ones((T, 2, 2)), ONE), "lo and hi must both"),
        (lambda: Boxes.from_centres(np.zeros((T, 2, 3)), np.ones((T, 1, 3)), ONE), "shapes"),
        (lambda: Balls(np.zeros((T, 2, 3)), np.ones((T, 3)), ONE), "radius must have shape"),
        (lambda: Balls(np.zeros((T, 2, 1)), np.ones((T, 2)), ONE), "dimension must be 2 or 3"),
        (lambda: OrientedPoints(np.zeros((T, 2, 3)), np.zeros((T, 2)), ONE), r"xy must have"),
        (lambda: OrientedPoints(np.zeros((T, 2, 2)), np.zeros((T,)), ONE), "heading must"),
        (lambda: Segments(np.zeros((T, 2, 2)), np.zeros((T, 2, 3)), ONE), "a and b must both"),
        (
            lambda: Polylines(np.zeros((T, 2, 4, 3)), np.array([4, 4]), ONE),
            r"vertices must have shape",
        ),
        (
            lambda: Polylines(np.zeros((T, 2, 4, 2)), np.array([4.0, 4.0]), ONE),
            "counts must be an int array",
        ),
        (lambda: Polylines(np.zeros((T, 2, 4, 2)), np.array([4, 5]), ONE), "#1 has count 5"),
    ],
)
def test_wrong_shapes_are_rejected_with_a_clear_message(make, match):
    with pytest.raises(GeometryError, match=match):
        make()


# --- geometry: values, naming entity and frame -----------------------------------------------


def test_negative_sizes_name_entity_and_frame():
    lo = np.zeros((T, 2, 3))
    hi = np.ones((T, 2, 3))
    hi[7, 1, 2] = -0.5
    with pytest.raises(GeometryError, match=r"entity 'cup' has negative size .* at frame 7"):
        Boxes(lo, hi, ONE, ("table", "cup"))
    half = np.ones((T, 2, 3))
    half[4, 0, 0] = -1e-3
    with pytest.raises(GeometryError, match=r"entity 'table' has negative size .* at frame 4"):
        Boxes.from_centres(lo, half, ONE, ("table", "cup"))
    radius = np.ones((T, 2))
    radius[11, 1] = -2.0
    with pytest.raises(GeometryError, match=r"entity #1 has a negative radius at frame 11"):
        Balls(lo, radius, ONE)
    # a masked sample may hold anything
    valid = ONE.copy()
    valid[7, 1] = False
    assert Boxes(lo, hi, valid).valid.sum() == 2 * T - 1


def test_polygons_with_too_few_vertices_or_self_intersections():
    v = np.zeros((T, 2, 4, 2))
    with pytest.raises(GeometryError, match=r"entity 'rug' has 2 vertices .* at least 3"):
        Polylines(v, np.array([4, 2]), ONE, names=("table", "rug"))
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    bowtie = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], dtype=float)
    v = np.broadcast_to(square, (T, 2, 4, 2)).copy()
    v[13, 1] = bowtie
    polys = Polylines(v, np.array([4, 4]), ONE, names=("table", "rug"))
    with pytest.raises(GeometryError, match=r"'rug' is not a simple polygon .* at frame 13"):
        polys.check_simple()
    polys.check_simple([0])  # the table is fine
    with pytest.raises(GeometryError, match=r"'rug' .* at frame 13"):
        rcc.relate_polygons(polys, polys, PAIRS)
    with pytest.raises(GeometryError, match=r"'rug' .* at frame 13"):
        rcc.relate_point_region(Points(np.zeros((T, 1, 2)), np.ones((T, 1), bool)), polys, [[0, 1]])
    flat = v.copy()
    flat[2, 0] = [[0, 0], [1, 1], [2, 2], [3, 3]]  # zero area
    with pytest.raises(GeometryError, match=r"#0 is not a simple polygon .* at frame 2"):
        Polylines(flat, np.array([4, 4]), ONE).check_simple()
    # an invalid polygon at a masked sample is never looked at
    valid = ONE.copy()
    valid[13, 1] = False
    masked = Polylines(v, np.array([4, 4]), valid)
    codes = rcc.relate_polygons(masked, masked, PAIRS)
    assert (codes[13] == UNKNOWN).all() and (codes[:13] != UNKNOWN).all()


# --- relate: mismatched time axes, dimensions, kinds, indices --------------------------------


@pytest.mark.parametrize(
    "call",
    [
        lambda a, b: rcc.relate_boxes(a, b, PAIRS),
        lambda a, b: rcc.relate_series(a, b, PAIRS),
        lambda a, b: rcc.relate_point_region(points(T), b, PAIRS),
        lambda a, b: block_algebra.relate_boxes(a, b, PAIRS),
        lambda a, b: block_algebra.relate_series(a, b, PAIRS),
        lambda a, b: qdc.relate_distance(a, PAIRS, b=b),
        lambda a, b: qdc.relate_distance(a, PAIRS, b=b, relative_to_size=True),
        lambda a, b: qdc.relate_size(a, PAIRS, b=b),
        lambda a, b: kinematics.gap(a, PAIRS, b=b),
        lambda a, b: kinematics.centre_distance(a, PAIRS, b=b),
        lambda a, b: motion.moving_into(points(T), b, PAIRS),
    ],
)
def test_mismatched_time_axes_are_rejected(call):
    a, b = boxes(T), boxes(T + 3)
    with pytest.raises(GeometryError, match=rf"(?s)time axes differ.*{T}.*{T + 3}"):
        call(a, b)


def test_mismatched_time_axes_of_balls_and_polygons():
    ball_a = Balls(np.zeros((T, 2, 2)), np.ones((T, 2)), ONE)
    ball_b = Balls(np.zeros((T + 1, 2, 2)), np.ones((T + 1, 2)), np.ones((T + 1, 2), bool))
    with pytest.raises(GeometryError, match="time axes differ"):
        rcc.relate_balls(ball_a, ball_b, PAIRS)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    pa = Polylines(np.broadcast_to(square, (T, 2, 4, 2)), np.array([4, 4]), ONE)
    pb = Polylines(
        np.broadcast_to(square, (T + 1, 2, 4, 2)), np.array([4, 4]), np.ones((T + 1, 2), bool)
    )
    with pytest.raises(GeometryError, match="time axes differ"):
        rcc.relate_polygons(pa, pb, PAIRS)
    with pytest.raises(GeometryError, match="time axes differ"):
        rcc.relate_point_region(
            Points(np.zeros((T + 1, 2, 2)), np.ones((T + 1, 2), bool)), pa, PAIRS
        )


def test_mismatched_dimensions_and_kinds():
    with pytest.raises(GeometryError, match="3D"):
        rcc.relate_boxes(boxes(dim=2), boxes(dim=3), PAIRS)
    with pytest.raises(GeometryError, match="3D"):
        block_algebra.relate_boxes(boxes(dim=2), boxes(dim=3), PAIRS)
    with pytest.raises(GeometryError, match="dimension"):
        qdc.relate_distance(boxes(dim=2), PAIRS, b=boxes(dim=3))
    with pytest.raises(GeometryError, match="dimension"):
        rcc.relate_point_region(points(dim=2), boxes(dim=3), PAIRS)
    with pytest.raises(TypeError, match="Boxes"):
        rcc.relate_boxes(points(), boxes(), PAIRS)
    with pytest.raises(TypeError, match="Points"):
        lr.relate(boxes(), [[0, 1, 1]])
    with pytest.raises(TypeError, match="OrientedPoints"):
        opra.relate(points(), PAIRS)
    with pytest.raises(TypeError, match="not supported"):
        rcc.relate_series(boxes(), Balls(np.zeros((T, 2, 3)), np.ones((T, 2)), ONE), PAIRS)
    with pytest.raises(TypeError, match="Points, Boxes or Balls"):
        qdc.relate_distance(OrientedPoints(np.zeros((T, 2, 2)), np.zeros((T, 2)), ONE), PAIRS)


@pytest.mark.parametrize(
    "call",
    [
        lambda p: rcc.relate_boxes(boxes(), boxes(), p),
        lambda p: block_algebra.relate_boxes(boxes(), boxes(), p),
        lambda p: qdc.relate_distance(boxes(), p),
        lambda p: opra.relate(OrientedPoints(np.zeros((T, 2, 2)), np.zeros((T, 2)), ONE), p),
        lambda p: motion.approaching(points(), p),
        lambda p: allen.relate_series(np.zeros((T, 2)), np.ones((T, 2)), p),
        lambda p: kinematics.gap(points(), p),
    ],
)
def test_bad_pairs_name_the_row(call):
    with pytest.raises(IndexRangeError, match=r"pairs row 1 = \[0, 2\]: column 1"):
        call(np.array([[0, 1], [0, 2]]))
    with pytest.raises(GeometryError, match=r"pairs must be an \(n, 2\) int array"):
        call(np.array([[0.0, 1.0]]))
    with pytest.raises(GeometryError, match="pairs must be"):
        call(np.array([0, 1]))


def test_allen_series_names_a_reversed_interval():
    begin = np.zeros((T, 3))
    end = np.ones((T, 3))
    end[5, 2] = -1.0
    with pytest.raises(GeometryError, match=r"entity 'walk' ends before it begins at frame 5"):
        allen.relate_series(begin, end, [[0, 2]], names=("reach", "grasp", "walk"))
    with pytest.raises(GeometryError, match="begin and end"):
        allen.relate_series(begin, end[:, :2], [[0, 1]])


def test_motion_angle_arrays_must_match_their_mask():
    with pytest.raises(GeometryError, match="angle and valid"):
        motion.rotating_up(np.zeros((T, 2)), np.ones((T, 3), bool))
    with pytest.raises(GeometryError, match="valid must be"):
        kinematics.smooth(np.zeros((T, 2, 3)), np.ones((T + 1, 2), bool))


# --- NaN: masked, counted, unknown -----------------------------------------------------------


def test_nan_is_masked_counted_and_unknown_in_every_series():
    xyz = np.zeros((T, 3, 3))
    xyz[:, 1, 0] = 2.0
    xyz[:, 2, 1] = 1.0
    xyz[4, 1, 2] = np.nan
    xyz[9, 0, 0] = np.inf
    pts = Points(xyz, np.ones((T, 3), bool))
    assert pts.n_masked_nan == 2 and not pts.valid[4, 1] and not pts.valid[9, 0]
    bx = Boxes(xyz, xyz + 0.5, np.ones((T, 3), bool))
    assert bx.n_masked_nan == 2
    op = OrientedPoints(
        xyz[..., :2], np.where(np.isnan(xyz[..., 2]), np.nan, 0.0), np.ones((T, 3), bool)
    )
    assert op.n_masked_nan == 2  # the inf position and the NaN heading
    pairs = np.array([[0, 1], [1, 0], [0, 2]])
    both = rcc.relate_series(pts, bx, pairs)
    assert both.n_masked_nan == 4  # two entity sets, two NaN samples each
    series = [
        rcc.relate_series(bx, bx, pairs),
        qdc.relate_distance_series(bx, pairs),
        qdc.relate_size_series(bx, pairs),
        lr.relate_series(pts, [[2, 0, 1]]),
        opra.relate_series(op, pairs),
        *block_algebra.relate_series(bx, bx, pairs).values(),
    ]
    for s in series:
        assert s.n_masked_nan == 2, s.calculus_iri
        assert (s.codes[4, :2] == UNKNOWN).all() and (s.codes[9] == UNKNOWN).all()
        assert s.n_unknown == int((~s.known).sum()) > 0
        assert (s.iris()[~s.known] == None).all()  # noqa: E711 - an object array
        for name in s.calculus.short_names:  # nothing holds where unknown
            assert not s.holds(name)[~s.known].any()
    # Allen on raw bounds counts the NaN bounds it is given (+inf is a valid open end)
    begin = np.zeros((T, 3))
    begin[4, 1] = np.nan
    iv = allen.relate_series(begin, np.ones((T, 3)), pairs)
    assert iv.n_masked_nan == 1 and (iv.codes[4, :2] == UNKNOWN).all() and iv.n_unknown == 2
    # only the entities the pairs use are counted
    assert rcc.relate_series(bx, bx, [[0, 2]]).n_masked_nan == 1
    assert rcc.relate_series(bx, bx, [[2, 2]]).n_masked_nan == 0
    m = motion.relate_series(QS.Moving, pts)
    assert m.n_masked_nan == 2 and m.pairs.shape == (3, 1)
    w = motion.DEFAULT_SMOOTHING_FRAMES // 2
    assert (m.codes[4 - w : 4 + w + 1, 1] == UNKNOWN).all()  # the window around the NaN
    angle = np.zeros((T, 2))
    angle[3, 1] = np.nan
    rot = motion.relate_series(QS.RotatingUp, angle, np.ones((T, 2), bool))
    assert rot.n_masked_nan == 1 and rot.codes[3, 1] == UNKNOWN
