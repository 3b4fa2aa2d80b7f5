"""RCC-8 / RCC-5 grounding (kg.grounding.space.rcc): boundary cases, tolerance, degenerate regions,
polygons, the ontology remaps, converse and JEPD properties, and throughput."""

from __future__ import annotations

import time

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.base.vocab import QS
from kg.grounding.geometry import Balls, Boxes, GeometryError, Points, Polylines
from kg.grounding.space import kinematics, rcc
from kg.grounding.space.distance import DEFAULT_CONTACT_TOLERANCE_M, contact
from kg.grounding.vocabulary import UNKNOWN, rcc5, rcc8

R8, R5 = rcc8(), rcc5()
NAMES = R8.short_names


def boxes(lo, hi, valid=None) -> Boxes:
    """One frame of boxes from lists of corners."""
    lo = np.asarray(lo, dtype=float)[None]
    hi = np.asarray(hi, dtype=float)[None]
    return Boxes(lo, hi, np.ones(lo.shape[:2], dtype=bool) if valid is None else valid)


def rel_names(codes) -> list[str]:
    return [NAMES[c] if c >= 0 else "?" for c in np.asarray(codes).ravel()]


def one(a_lo, a_hi, b_lo, b_hi, tol=0.0) -> str:
    bx = boxes([a_lo, b_lo], [a_hi, b_hi])
    return rel_names(rcc.relate_boxes(bx, bx, [[0, 1]], contact_tolerance_m=tol))[0]


def rect_polygons(lo: np.ndarray, hi: np.ndarray) -> Polylines:
    """Axis-aligned rectangles (frames, entities, 2) as counter-clockwise polygons."""
    v = np.stack(
        [
            np.stack([lo[..., 0], lo[..., 1]], -1),
            np.stack([hi[..., 0], lo[..., 1]], -1),
            np.stack([hi[..., 0], hi[..., 1]], -1),
            np.stack([lo[..., 0], hi[..., 1]], -1),
        ],
        axis=-2,
    )
    return Polylines(v, np.full(v.shape[1], 4), np.ones(v.shape[:2], dtype=bool))


# --- codes and vocabulary ------------------------------------------------------------------------


def test_codes_are_the_ontology_order():
    ours = [rcc.DC, rcc.EC, rcc.PO, rcc.EQ, rcc.TPP, rcc.NTPP, rcc.TPPI, rcc.NTPPI]
    shorts = ("dc", "ec", "po", "eq", "tpp", "ntpp", "tppi", "ntppi")
    assert ours == [R8.code(s) for s in shorts] == list(range(8))


def test_default_tolerance_is_the_distance_modules():
    import inspect

    for f in (rcc.relate_boxes, rcc.relate_balls, rcc.relate_polygons, rcc.relate_point_region):
        default = inspect.signature(f).parameters["contact_tolerance_m"].default
        assert default == DEFAULT_CONTACT_TOLERANCE_M


# --- boxes by hand -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("a_lo", "a_hi", "b_lo", "b_hi", "expected"),
    [
        ([0, 0], [1, 1], [2, 0], [3, 1], "dc"),
        ([0, 0], [1, 1], [1, 0], [2, 1], "ec"),  # shared edge
        ([0, 0], [1, 1], [1, 1], [2, 2], "ec"),  # shared corner
        ([0, 0], [1, 1], [0.5, 0.5], [2, 2], "po"),
        ([0, 0], [1, 1], [0, 0], [1, 1], "eq"),  # identical
        ([0, 0], [1, 1], [0, 0], [2, 2], "tpp"),
        ([0.5, 0.5], [1, 1], [0, 0], [2, 2], "ntpp"),
        ([0, 0], [2, 2], [0, 0], [1, 1], "tppi"),
        ([0, 0], [2, 2], [0.5, 0.5], [1, 1], "ntppi"),
        ([0, 0], [1, 1], [0, 1], [1, 1], "tppi"),  # zero-height box on the top edge
        ([0.5, 0.5], [0.5, 0.5], [0, 0], [1, 1], "ntpp"),  # zero-size box (a point) inside
        ([1, 0.5], [1, 0.5], [0, 0], [1, 1], "tpp"),  # point on the boundary
        ([1, 1], [1, 1], [0, 0], [1, 1], "tpp"),  # point on a corner
        ([2, 2], [2, 2], [0, 0], [1, 1], "dc"),
        ([3, 3], [3, 3], [3, 3], [3, 3], "eq"),  # two equal points
        ([0, 0], [2, 0], [1, -1], [1, 1], "ec"),  # two crossing segments share a point only
    ],
)
def test_boxes_exact(a_lo, a_hi, b_lo, b_hi, expected):
    assert one(a_lo, a_hi, b_lo, b_hi, tol=0.0) == expected


@pytest.mark.parametrize(
    ("a_lo", "a_hi", "b_lo", "b_hi", "expected"),
    [
        ([0, 0], [1, 1], [1.01, 0], [2, 1], "ec"),  # gap 1 cm ≤ 2 cm
        ([0, 0], [1, 1], [1.03, 0], [2, 1], "dc"),  # gap 3 cm
        ([0, 0], [1, 1], [1.015, 1.015], [2, 2], "dc"),  # corner gap 2.1 cm (Euclidean)
        ([0, 0], [1, 1], [0.99, 0], [2, 1], "ec"),  # interiors overlap by 1 cm only
        ([0, 0], [1, 1], [0.97, 0.5], [2, 1.5], "po"),  # overlap 3 cm
        ([0, 0], [1, 1], [0.01, -0.01], [1.015, 0.99], "eq"),  # every face within 2 cm
        ([0.01, 0.5], [0.5, 0.9], [0, 0], [1, 1], "tpp"),  # face within 2 cm of y's boundary
        ([0.03, 0.1], [0.5, 0.9], [0, 0], [1, 1], "ntpp"),  # every face > 2 cm inside
        ([-0.01, 0.1], [0.5, 0.9], [0, 0], [1, 1], "tpp"),  # 1 cm outside: still a part
        ([0.5, 0.5], [0.5, 0.5], [0, 0], [1, 1], "ntpp"),
        ([0.99, 0.5], [0.99, 0.5], [0, 0], [1, 1], "tpp"),  # point within 2 cm of the boundary
        ([1.01, 0.5], [1.01, 0.5], [0, 0], [1, 1], "tpp"),  # ... from outside
        ([0.5, 0.5], [0.5, 0.5], [0.51, 0.49], [0.51, 0.49], "eq"),  # points 1.4 cm apart
    ],
)
def test_boxes_with_the_default_tolerance(a_lo, a_hi, b_lo, b_hi, expected):
    assert one(a_lo, a_hi, b_lo, b_hi, tol=DEFAULT_CONTACT_TOLERANCE_M) == expected


def test_masked_and_nan_samples_are_unknown():
    lo = np.array([[[0, 0], [1, 0], [np.nan, 0]], [[0, 0], [1, 0], [2, 0]]])
    hi = lo + 1
    valid = np.array([[True, True, True], [True, False, True]])
    bx = Boxes(lo, np.where(np.isnan(hi), 1.0, hi), valid)
    codes = rcc.relate_boxes(bx, bx, [[0, 1], [0, 2], [1, 2]])
    assert rel_names(codes[0]) == ["ec", "?", "?"]
    assert rel_names(codes[1]) == ["?", "dc", "?"]
    assert codes.dtype == np.int8
    assert np.all(rcc.to_rcc5(codes)[codes == UNKNOWN] == UNKNOWN)
    assert np.all(rcc.derived(codes, QS.Contact)[codes == UNKNOWN] == -1)
    assert np.all(rcc.converse_rcc8(codes)[codes == UNKNOWN] == UNKNOWN)


def test_flat_3d_boxes_relate_as_their_2d_footprints():
    rng = np.random.default_rng(1)
    lo = rng.integers(0, 6, (40, 8, 2)).astype(float)
    hi = lo + rng.integers(0, 4, (40, 8, 2))
    pairs = np.array([(i, j) for i in range(8) for j in range(8)])
    two = rcc.relate_boxes(
        b2 := Boxes(lo, hi, np.ones((40, 8), bool)), b2, pairs, contact_tolerance_m=0.5
    )
    z = np.full((40, 8, 1), 3.0)
    flat = Boxes(np.concatenate([lo, z], 2), np.concatenate([hi, z], 2), np.ones((40, 8), bool))
    np.testing.assert_array_equal(rcc.relate_boxes(flat, flat, pairs, contact_tolerance_m=0.5), two)
    # a shared non-degenerate z-extent makes true cuboids: top and bottom faces coincide
    thick = Boxes(
        np.concatenate([lo, z], 2), np.concatenate([hi, z + 1], 2), np.ones((40, 8), bool)
    )
    expected = np.where(two == rcc.NTPP, rcc.TPP, np.where(two == rcc.NTPPI, rcc.TPPI, two))
    np.testing.assert_array_equal(
        rcc.relate_boxes(thick, thick, pairs, contact_tolerance_m=0.5), expected
    )


def _de9im_rcc8(a, b) -> int:
    """Independent reference: RCC-8 of two regular closed polygons from shapely's DE-9IM."""
    if not shapely.intersects(a, b):
        return rcc.DC
    if shapely.equals(a, b):
        return rcc.EQ
    if shapely.covered_by(a, b):
        return rcc.TPP if shapely.intersects(a.boundary, b.boundary) else rcc.NTPP
    if shapely.covered_by(b, a):
        return rcc.TPPI if shapely.intersects(a.boundary, b.boundary) else rcc.NTPPI
    return rcc.PO if shapely.relate_pattern(a, b, "T********") else rcc.EC


def test_zero_tolerance_boxes_are_the_exact_rcc8_of_closed_sets():
    rng = np.random.default_rng(2)
    n = 60
    lo = rng.integers(0, 5, (1, n, 2)).astype(float)
    hi = lo + rng.integers(1, 4, (1, n, 2))
    pairs = np.array([(i, j) for i in range(n) for j in range(n)])
    got = rcc.relate_boxes(
        Boxes(lo, hi, np.ones((1, n), bool)),
        Boxes(lo, hi, np.ones((1, n), bool)),
        pairs,
        contact_tolerance_m=0,
    )
    geoms = [shapely.box(*lo[0, k], *hi[0, k]) for k in range(n)]
    expected = [_de9im_rcc8(geoms[i], geoms[j]) for i, j in pairs]
    np.testing.assert_array_equal(got[0], expected)
    assert set(np.unique(got)) == set(range(8))


def test_contact_agrees_with_the_distance_module():
    rng = np.random.default_rng(3)
    centre = np.round(rng.uniform(0, 2, (200, 10, 3)), 2)
    half = np.round(rng.uniform(0, 0.4, (200, 10, 3)), 2)
    valid = rng.random((200, 10)) > 0.05
    bx = Boxes.from_centres(centre, half, valid)
    pairs = np.array([(i, j) for i in range(10) for j in range(10) if i != j])
    codes = rcc.relate_boxes(bx, bx, pairs)
    gap = kinematics.gap(bx, pairs)
    ok = np.abs(gap - DEFAULT_CONTACT_TOLERANCE_M) > 1e-9  # away from rounding at the threshold
    np.testing.assert_array_equal(rcc.derived(codes, QS.Contact)[ok], contact(gap)[ok])


def test_argument_errors():
    bx = boxes([[0, 0]], [[1, 1]])
    with pytest.raises(ValueError):
        rcc.relate_boxes(bx, bx, [[0, 0]], contact_tolerance_m=-1)
    with pytest.raises(IndexError):
        rcc.relate_boxes(bx, bx, [[0, 1]])
    cube = Boxes(np.zeros((1, 1, 3)), np.ones((1, 1, 3)), np.ones((1, 1), bool))
    with pytest.raises(GeometryError):
        rcc.relate_boxes(bx, cube, [[0, 0]])
    assert rcc.relate_boxes(bx, bx, np.zeros((0, 2), int)).shape == (1, 0)


# --- balls and points ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("c1", "r1", "c2", "r2", "tol", "expected"),
    [
        ([0, 0], 1, [3, 0], 1, 0, "dc"),
        ([0, 0], 1, [2, 0], 1, 0, "ec"),
        ([0, 0], 1, [1, 0], 1, 0, "po"),
        ([0, 0], 1, [0, 0], 1, 0, "eq"),
        ([1, 0], 1, [0, 0], 2, 0, "tpp"),
        ([0.5, 0], 1, [0, 0], 2, 0, "ntpp"),
        ([0, 0], 2, [1, 0], 1, 0, "tppi"),
        ([0, 0], 1, [2.01, 0], 1, 0.02, "ec"),
        ([0, 0], 1, [2.03, 0], 1, 0.02, "dc"),
        ([0, 0], 1, [0.01, 0], 1.005, 0.02, "eq"),
        ([0.99, 0], 1, [0, 0], 2, 0.02, "tpp"),
        ([0.97, 0], 1, [0, 0], 2, 0.02, "ntpp"),
        ([0, 0], 0, [0, 0], 1, 0, "ntpp"),  # a radius-0 ball is a point
        ([1, 0], 0, [0, 0], 1, 0, "tpp"),
    ],
)
def test_balls(c1, r1, c2, r2, tol, expected):
    bl = Balls(np.array([[c1, c2]], float), np.array([[r1, r2]], float), np.ones((1, 2), bool))
    assert rel_names(rcc.relate_balls(bl, bl, [[0, 1]], contact_tolerance_m=tol)) == [expected]


def test_points_against_boxes_balls_and_polygons_agree():
    pts = Points(
        np.array([[[0.5, 0.5], [1.0, 0.5], [1.01, 0.5], [0.99, 0.99], [3, 3], [np.nan, 0]]]),
        np.ones((1, 6), bool),
    )
    pairs = [[k, 0] for k in range(6)]
    square = boxes([[0, 0]], [[1, 1]])
    poly = rect_polygons(square.lo, square.hi)
    for tol, expected in [
        (0.0, ["ntpp", "tpp", "dc", "ntpp", "dc", "?"]),
        (0.02, ["ntpp", "tpp", "tpp", "tpp", "dc", "?"]),
    ]:
        via_box = rcc.relate_point_region(pts, square, pairs, contact_tolerance_m=tol)
        via_poly = rcc.relate_point_region(pts, poly, pairs, contact_tolerance_m=tol)
        assert rel_names(via_box) == expected
        np.testing.assert_array_equal(via_poly, via_box)
    disc = Balls(np.array([[[0.0, 0.0]]]), np.array([[1.0]]), np.ones((1, 1), bool))
    on_circle = Points(np.array([[[1.0, 0.0], [0.2, 0.0], [2, 0], [0, 0]]]), np.ones((1, 4), bool))
    got = rcc.relate_point_region(
        on_circle, disc, [[0, 0], [1, 0], [2, 0], [3, 0]], contact_tolerance_m=0
    )
    assert rel_names(got) == ["tpp", "ntpp", "dc", "ntpp"]
    tiny = boxes([[0.5, 0.5]], [[0.51, 0.51]])
    assert rel_names(rcc.relate_point_region(pts, tiny, [[0, 0]])) == ["eq"]
    with pytest.raises(TypeError):
        rcc.relate_point_region(pts, pts, pairs)


# --- polygons ------------------------------------------------------------------------------------


def test_polygons_of_rectangles_match_boxes():
    rng = np.random.default_rng(4)
    lo = rng.integers(0, 6, (30, 7, 2)).astype(float)
    hi = lo + rng.integers(1, 4, (30, 7, 2))
    valid = rng.random((30, 7)) > 0.1
    bx = Boxes(lo, hi, valid)
    poly = rect_polygons(lo, hi)
    poly = Polylines(poly.vertices, poly.counts, valid)
    pairs = np.array([(i, j) for i in range(7) for j in range(7)])
    for tol in (0.0, 0.5):
        np.testing.assert_array_equal(
            rcc.relate_polygons(poly, poly, pairs, contact_tolerance_m=tol),
            rcc.relate_boxes(bx, bx, pairs, contact_tolerance_m=tol),
        )


def test_non_convex_polygons():
    # a U shape and a square sitting in its notch, touching its inner edges
    u = [[0, 0], [3, 0], [3, 3], [2, 3], [2, 1], [1, 1], [1, 3], [0, 3]]
    notch = [[1, 1], [2, 1], [2, 2], [1, 2]]
    hull = [[0, 0], [3, 0], [3, 3], [0, 3]]
    v = np.full((1, 3, 8, 2), np.nan)
    for k, p in enumerate([u, notch, hull]):
        v[0, k, : len(p)] = p
    polys = Polylines(v, np.array([8, 4, 4]), np.ones((1, 3), bool))
    got = rcc.relate_polygons(polys, polys, [[1, 0], [0, 2], [1, 2], [2, 2]], contact_tolerance_m=0)
    assert rel_names(got) == ["ec", "tpp", "ntpp", "eq"]


def test_invalid_polygons_are_rejected_with_entity_and_frame():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    bowtie = [[0, 0], [1, 1], [1, 0], [0, 1]]
    line = [[0, 0], [1, 1], [2, 2], [3, 3]]
    v = np.array([[square, square], [square, bowtie]], float)
    polys = Polylines(v, np.array([4, 4]), np.ones((2, 2), bool), names=("table", "rug"))
    with pytest.raises(GeometryError, match=r"'rug'.*frame 1"):
        rcc.relate_polygons(polys, polys, [[0, 1]])
    masked = Polylines(v, np.array([4, 4]), np.array([[True, True], [True, False]]))
    assert rel_names(rcc.relate_polygons(masked, masked, [[0, 1]])) == ["eq", "?"]
    flat = Polylines(np.array([[square, line]], float), np.array([4, 4]), np.ones((1, 2), bool))
    with pytest.raises(GeometryError, match=r"#1.*frame 0"):
        rcc.relate_polygons(flat, flat, [[0, 1]])
    open_ = Polylines(v, np.array([4, 4]), np.ones((2, 2), bool), closed=False)
    with pytest.raises(GeometryError, match="closed"):
        rcc.relate_polygons(open_, open_, [[0, 0]])


# --- properties: converse, JEPD, composition -----------------------------------------------------

_tol = st.sampled_from([0.0, 0.02, 0.3, 1.0])
_c = st.integers(0, 8).map(lambda v: v / 2)


@st.composite
def _box_sets(draw, n=4):
    dim = draw(st.sampled_from([2, 3]))
    lo = np.array([[[draw(_c) for _ in range(dim)] for _ in range(n)]])
    hi = lo + np.array([[[draw(st.integers(0, 6)) / 2 for _ in range(dim)] for _ in range(n)]])
    return Boxes(lo, hi, np.ones((1, n), bool))


_ALL_PAIRS = np.array([(i, j) for i in range(4) for j in range(4)])


@settings(max_examples=200, deadline=None)
@given(bx=_box_sets(), tol=_tol)
def test_boxes_converse_and_jepd(bx, tol):
    codes = rcc.relate_boxes(bx, bx, _ALL_PAIRS, contact_tolerance_m=tol)
    back = rcc.relate_boxes(bx, bx, _ALL_PAIRS[:, ::-1], contact_tolerance_m=tol)
    np.testing.assert_array_equal(back, rcc.converse_rcc8(codes))
    assert np.all((codes >= 0) & (codes < 8))
    # exactly one RCC-5 relation and the derived relations partition accordingly
    np.testing.assert_array_equal(rcc.converse_rcc5(rcc.to_rcc5(codes)), rcc.to_rcc5(back))
    contact_ = rcc.derived(codes, QS.Contact)
    overlap = rcc.derived(codes, QS.Overlap)
    assert np.all(overlap <= contact_)
    np.testing.assert_array_equal(rcc.derived(codes, QS.Discrete), 1 - overlap)
    self_rel = codes[:, _ALL_PAIRS[:, 0] == _ALL_PAIRS[:, 1]]
    assert np.all(self_rel == rcc.EQ)


@settings(max_examples=150, deadline=None)
@given(
    dim=st.sampled_from([2, 3]),
    tol=_tol,
    xyzr=st.lists(st.lists(_c, min_size=4, max_size=4), min_size=4, max_size=4),
)
def test_balls_converse_and_jepd(dim, tol, xyzr):
    arr = np.array([xyzr])
    bl = Balls(arr[..., :dim], arr[..., 3], np.ones((1, 4), bool))
    codes = rcc.relate_balls(bl, bl, _ALL_PAIRS, contact_tolerance_m=tol)
    back = rcc.relate_balls(bl, bl, _ALL_PAIRS[:, ::-1], contact_tolerance_m=tol)
    np.testing.assert_array_equal(back, rcc.converse_rcc8(codes))
    assert np.all((codes >= 0) & (codes < 8))


_pt = st.tuples(st.integers(0, 6), st.integers(0, 6))


@st.composite
def _triangles(draw, n=3):
    """Non-degenerate integer triangles: (x, y), (x + dx, y), (x + ex, y ± ey), dx, ey >= 1."""
    tris = []
    for _ in range(n):
        x, y = draw(_pt)
        dx, ex, ey = draw(st.integers(1, 5)), draw(st.integers(-3, 5)), draw(st.integers(1, 5))
        ey *= draw(st.sampled_from([1, -1]))
        tris.append([(x, y), (x + dx, y), (x + ex, y + ey)])
    return Polylines(np.array([tris], float), np.full(n, 3), np.ones((1, n), bool))


@settings(max_examples=150, deadline=None)
@given(polys=_triangles(), tol=_tol)
def test_polygons_converse_compose_and_match_de9im(polys, tol):
    pairs = np.array([(i, j) for i in range(3) for j in range(3)])
    codes = rcc.relate_polygons(polys, polys, pairs, contact_tolerance_m=tol)
    back = rcc.relate_polygons(polys, polys, pairs[:, ::-1], contact_tolerance_m=tol)
    np.testing.assert_array_equal(back, rcc.converse_rcc8(codes))
    if tol == 0:
        geoms = [shapely.Polygon(polys.vertices[0, k]) for k in range(3)]
        assert codes[0].tolist() == [_de9im_rcc8(geoms[i], geoms[j]) for i, j in pairs]
        r = codes[0].reshape(3, 3)
        assert r[0, 2] in rcc.composition(r[0, 1], r[1, 2])


# --- RCC-5 and derived relations from the ontology -----------------------------------------------


def test_rcc5_and_derived_remaps_follow_the_ontology():
    all8 = np.arange(-1, 8)
    r5 = [R5.short_names[c] if c >= 0 else "?" for c in rcc.to_rcc5(all8)]
    assert r5 == ["?", "dr", "dr", "po5", "eq5", "pp", "pp", "ppi", "ppi"]
    expect = {
        QS.Contact: {"ec", "po", "eq", "tpp", "ntpp", "tppi", "ntppi"},
        QS.Discrete: {"dc", "ec"},
        QS.DiscreteFrom: {"dc", "ec"},
        QS.Overlap: {"po", "eq", "tpp", "ntpp", "tppi", "ntppi"},
        QS.ProperPart: {"tpp", "ntpp"},
        QS.PartOf: {"tpp", "ntpp", "eq"},
        QS.ExternallyConnectedTo: {"ec"},
    }
    for iri, members in expect.items():
        mask = rcc.derived(all8, iri)
        assert mask.dtype == np.int8 and mask[0] == -1
        assert {NAMES[c] for c in range(8) if mask[c + 1] == 1} == members, iri
    with pytest.raises(KeyError):
        rcc.derived(all8, QS.Touches)
    conv5 = rcc.converse_rcc5(np.arange(-1, 5))
    assert [R5.short_names[c] if c >= 0 else "?" for c in conv5] == [
        "?",
        "dr",
        "po5",
        "eq5",
        "ppi",
        "pp",
    ]


# --- throughput ----------------------------------------------------------------------------------


def test_box_throughput():
    """Well above 10 M values/s when the machine is idle; a low bar here to stay robust."""
    rng = np.random.default_rng(5)
    n_frames, n = 18_000, 12
    centre = rng.uniform(0, 3, (n_frames, n, 3))
    bx = Boxes.from_centres(
        centre, rng.uniform(0.05, 0.5, (n_frames, n, 3)), np.ones((n_frames, n), bool)
    )
    pairs = np.array([(i, j) for i in range(n) for j in range(n) if i != j])[:110]
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        codes = rcc.relate_boxes(bx, bx, pairs)
        best = min(best, time.perf_counter() - t0)
    rate = codes.size / best
    assert rate > 3e6, f"{rate / 1e6:.1f} M relation values/s"
