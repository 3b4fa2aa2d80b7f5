"""Rectangle and block algebra (kg.grounding.space.block_algebra): per-axis Allen relations of
boxes."""

from __future__ import annotations

import numpy as np
import pytest
import rdflib
from hypothesis import given, settings
from hypothesis import strategies as st
from rdflib.namespace import OWL, RDF

from kg.base.resources import ontology_dir
from kg.grounding.geometry import Boxes, GeometryError
from kg.grounding.space.block_algebra import (
    AXES,
    converse,
    pack_product,
    product_iris,
    relate_boxes,
    unpack_product,
)
from kg.grounding.time import allen
from kg.grounding.vocabulary import UNKNOWN

SETTINGS = settings(max_examples=200, deadline=None)
A = allen.CALCULUS.code


def boxes(lo, hi, valid=None) -> Boxes:
    """Boxes from per-entity corners of one frame, or (n_frames, n_entities, D) arrays."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if lo.ndim == 2:
        lo, hi = lo[None], hi[None]
    if valid is None:
        valid = np.ones(lo.shape[:2], dtype=bool)
    return Boxes(lo, hi, valid)


def names(codes) -> list[str]:
    return [allen.CALCULUS.short_names[c] if c >= 0 else "?" for c in np.ravel(codes)]


def test_axis_vocabularies_follow_allen_and_are_declared():
    graph = rdflib.Graph().parse(ontology_dir() / "qs.ttl", format="turtle")
    for axis in "xyz":
        assert AXES[axis].short_names == tuple(f"{axis}:{s}" for s in allen.CALCULUS.short_names)
        for iri in AXES[axis].relations:
            assert (rdflib.URIRef(iri), RDF.type, OWL.Class) in graph, iri


@pytest.mark.parametrize(
    ("lo_b", "hi_b", "expected"),
    [
        ((1, 0), (2, 1), ["m", "eq"]),  # shared edge
        ((1, 1), (2, 2), ["m", "m"]),  # shared corner
        ((0, 0), (1, 1), ["eq", "eq"]),  # identical
        ((-1, -1), (2, 2), ["d", "d"]),
        ((0.5, 0.5), (0.5, 0.5), ["di", "di"]),  # zero-size box inside
        ((0, 0), (0, 0), ["si", "si"]),  # zero-size box at the lower corner
        ((1, 0.5), (1, 0.5), ["fi", "di"]),  # zero-size box on the right edge
        ((2, 0), (2, 0), ["b", "si"]),  # zero-size box outside
        ((0.5, 0), (0.7, 1), ["di", "eq"]),  # a thinner rectangle
        ((0, 2), (1, 2), ["eq", "b"]),  # zero height, above
    ],
)
def test_hand_written_boundaries_of_unit_square(lo_b, hi_b, expected):
    square_and_b = boxes([(0, 0), lo_b], [(1, 1), hi_b])
    codes = relate_boxes(square_and_b, square_and_b, [[0, 1]])
    assert codes.shape == (1, 1, 2) and codes.dtype == np.int8
    assert names(codes) == expected
    assert np.array_equal(relate_boxes(square_and_b, square_and_b, [[1, 0]]), converse(codes))


def test_two_zero_size_boxes():
    pts = boxes([(0, 0), (0, 0), (0, 1)], [(0, 0), (0, 0), (0, 1)])
    assert names(relate_boxes(pts, pts, [[0, 1], [0, 2]])) == ["eq", "eq", "eq", "b"]


def test_2d_equals_first_two_axes_of_3d_with_equal_z_extents():
    rng = np.random.default_rng(1)
    lo = rng.integers(0, 4, (6, 5, 2)).astype(float)
    hi = lo + rng.integers(0, 3, (6, 5, 2))
    flat = boxes(lo, hi)
    z_lo = np.full((6, 5, 1), 0.3)
    z_hi = np.full((6, 5, 1), 1.7)
    solid = boxes(np.concatenate([lo, z_lo], axis=2), np.concatenate([hi, z_hi], axis=2))
    pairs = np.array([(i, j) for i in range(5) for j in range(5)])
    codes_2d = relate_boxes(flat, flat, pairs)
    codes_3d = relate_boxes(solid, solid, pairs)
    assert codes_3d.shape == (6, 25, 3)
    assert np.array_equal(codes_3d[..., :2], codes_2d)
    assert (codes_3d[..., 2] == A("eq")).all()
    # and the packed 2D code is the 3D one without its z digit
    assert np.array_equal(pack_product(codes_3d) // 13, pack_product(codes_2d))


def test_masked_and_nan_give_unknown_on_every_axis():
    lo = np.zeros((3, 2, 3))
    hi = np.ones((3, 2, 3))
    valid = np.ones((3, 2), dtype=bool)
    valid[1, 0] = False
    lo[2, 1, 2] = np.nan
    bx = Boxes(lo, hi, valid)
    codes = relate_boxes(bx, bx, [[0, 1], [1, 1]])
    assert (codes[1, 0] == UNKNOWN).all() and (codes[2, :] == UNKNOWN).all()
    assert (codes[0] == A("eq")).all() and (codes[1, 1] == A("eq")).all()
    assert pack_product(codes)[1, 0] == UNKNOWN


def test_tolerance_makes_near_faces_equal():
    bx = boxes([(0, 0), (1.0005, 0.0002)], [(1, 1), (2, 1.0001)])
    assert names(relate_boxes(bx, bx, [[0, 1]])) == ["b", "o"]
    assert names(relate_boxes(bx, bx, [[0, 1]], tolerance_m=0.001)) == ["m", "eq"]
    with pytest.raises(ValueError, match="tolerance_m"):
        relate_boxes(bx, bx, [[0, 1]], tolerance_m=-0.1)


def test_two_box_sets_and_bad_input():
    a = boxes([(0, 0)], [(1, 1)])
    b = boxes([(2, 0), (0, 0)], [(3, 1), (1, 1)])
    assert names(relate_boxes(a, b, [[0, 0], [0, 1]])) == ["b", "eq", "eq", "eq"]
    with pytest.raises(ValueError, match=r"pairs row 0"):
        relate_boxes(a, b, [[1, 0]])
    with pytest.raises(ValueError, match=r"pairs row 1"):
        relate_boxes(a, b, [[0, 0], [0, 2]])
    with pytest.raises(ValueError, match="pairs"):
        relate_boxes(a, b, [0, 1])
    two_frames = Boxes(np.zeros((2, 1, 2)), np.ones((2, 1, 2)), np.ones((2, 1), dtype=bool))
    with pytest.raises(GeometryError, match="frames"):
        relate_boxes(a, two_frames, [[0, 0]])
    solid = Boxes(np.zeros((1, 1, 3)), np.ones((1, 1, 3)), np.ones((1, 1), dtype=bool))
    with pytest.raises(GeometryError, match="3D"):
        relate_boxes(a, solid, [[0, 0]])


def test_pack_unpack_and_iris():
    codes = np.array([[0, 0, 0], [12, 12, 12], [3, 7, 11], [UNKNOWN, 2, 2]], dtype=np.int8)
    packed = pack_product(codes)
    assert packed.dtype == np.int16
    assert packed.tolist() == [0, 2196, (3 * 13 + 7) * 13 + 11, UNKNOWN]
    assert np.array_equal(unpack_product(packed[:3], 3), codes[:3])
    assert (unpack_product(packed[3:], 3) == UNKNOWN).all()
    all_2d = np.arange(169, dtype=np.int16)
    assert np.array_equal(pack_product(unpack_product(all_2d, 2)), all_2d)
    x, y, z = product_iris(int(packed[2]), 3)
    assert x == AXES["x"].relations[3] and y == AXES["y"].relations[7]
    assert z == AXES["z"].relations[11] and x.endswith("MetByOnX")
    assert product_iris(A("m") * 13 + A("eq"), 2) == (
        AXES["x"].iri_of(A("m")),
        AXES["y"].iri_of(A("eq")),
    )
    assert product_iris(UNKNOWN, 3) == ()
    with pytest.raises(ValueError):
        unpack_product(np.array([169]), 2)
    with pytest.raises(ValueError):
        pack_product(np.zeros((4,), dtype=np.int8))


# ---------------------------------------------------------------------------------------------
# hypothesis: random boxes on a coarse grid (so that faces often coincide)

COORD = st.integers(0, 6)


@st.composite
def random_boxes(draw, n=4, dim=3):
    lo = np.array(draw(st.lists(COORD, min_size=n * dim, max_size=n * dim)), float)
    size = np.array(draw(st.lists(st.integers(0, 3), min_size=n * dim, max_size=n * dim)), float)
    return boxes(lo.reshape(n, dim), (lo + size).reshape(n, dim))


ALL_PAIRS = np.array([(i, j) for i in range(4) for j in range(4)])


@SETTINGS
@given(random_boxes(), st.sampled_from([0.0, 0.5]))
def test_jepd_converse_and_reference(bx, tolerance_m):
    codes = relate_boxes(bx, bx, ALL_PAIRS, tolerance_m=tolerance_m)
    assert ((codes >= 0) & (codes < 13)).all()  # one base relation per axis
    swapped = relate_boxes(bx, bx, ALL_PAIRS[:, ::-1], tolerance_m=tolerance_m)
    assert np.array_equal(swapped, converse(codes))
    i, j = ALL_PAIRS.T
    for k in range(3):
        expected = allen.relate_intervals(
            bx.lo[:, i, k], bx.hi[:, i, k], bx.lo[:, j, k], bx.hi[:, j, k], tolerance=tolerance_m
        )
        assert np.array_equal(codes[..., k], expected)
    packed = pack_product(codes)
    assert ((packed >= 0) & (packed < 13**3)).all()
    assert np.array_equal(unpack_product(packed, 3), codes)


@SETTINGS
@given(random_boxes())
def test_composition_consistency_per_axis_for_proper_boxes(bx):
    if np.any(bx.hi <= bx.lo):  # Allen's table is for proper intervals
        bx = Boxes(bx.lo, bx.hi + 1.0, bx.valid)
    r = relate_boxes(bx, bx, ALL_PAIRS)[0].reshape(4, 4, 3)
    masks = allen.composition_masks()
    a, b, c = (x.ravel() for x in np.meshgrid(*[np.arange(4)] * 3, indexing="ij"))
    for k in range(3):
        assert ((masks[r[a, b, k], r[b, c, k]] >> r[a, c, k]) & 1).all()
