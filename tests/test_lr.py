"""The LR calculus (kg.grounding.space.lr): definitions, tolerance, permutation laws, masks.

Laws tested (P r (A, B); "inverse" is one of the permutation operations of LR, Scivos &
Nebel 2005; the other two follow from the definitions of qs.ttl, as derived here):

- inverse, P r (A, B) → P r' (B, A): l↔r, b↔f, s↔e, i, dou, tri unchanged. Exact, with any
  tolerance (the module arranges the arithmetic for it).
- rotation, P r (A, B) → A r' (B, P): l→l, r→r, b→i, s→e, i→f, e→dou, f→b, dou→s, tri→tri
  (the orientation of a triangle is invariant under cyclic permutation; the collinear cases
  follow from the order of the three points on the line). Tested exactly (integer points,
  tolerance 0), since with a tolerance the three distances are measured to different lines.
- mirror (y → -y): l↔r, every other relation unchanged. Exact, with any tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
import rdflib
from hypothesis import given, settings
from hypothesis import strategies as st
from rdflib.namespace import OWL, RDF

from kg.base.resources import ontology_dir
from kg.grounding.geometry import Points
from kg.grounding.space.lr import CALCULUS, inverse, relate
from kg.grounding.vocabulary import UNKNOWN

SETTINGS = settings(max_examples=200, deadline=None)
N = len(CALCULUS)
C = CALCULUS.code
ROTATION = {
    "l": "l",
    "r": "r",
    "b": "i",
    "s": "e",
    "i": "f",
    "e": "dou",
    "f": "b",
    "dou": "s",
    "tri": "tri",
}


def reference(p, a, b) -> list[str]:
    """Every LR base relation whose qs.ttl definition holds, exact integer arithmetic."""
    (px, py), (ax, ay), (bx, by) = p, a, b
    line = a != b
    cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    t = (px - ax) * (bx - ax) + (py - ay) * (by - ay)  # |AB| times the position along AB
    length2 = (bx - ax) ** 2 + (by - ay) ** 2
    on = line and cross == 0
    defs = {
        "l": line and cross > 0,
        "r": line and cross < 0,
        "b": on and t < 0,  # A strictly between P and B
        "s": line and p == a,
        "i": on and 0 < t < length2,
        "e": line and p == b,
        "f": on and t > length2,  # B strictly between A and P
        "dou": not line and p != a,
        "tri": not line and p == a,
    }
    return [name for name, holds in defs.items() if holds]


def one_frame(*xy) -> Points:
    arr = np.asarray(xy, dtype=float)
    return Points(arr[None], np.ones((1, len(xy)), dtype=bool))


def name_of(codes) -> list[str]:
    return [CALCULUS.short_names[c] if c >= 0 else "?" for c in np.ravel(codes)]


def test_every_code_is_a_declared_ontology_class():
    graph = rdflib.Graph().parse(ontology_dir() / "qs.ttl", format="turtle")
    assert CALCULUS.short_names == ("l", "r", "b", "s", "i", "e", "f", "dou", "tri")
    for iri in CALCULUS.relations:
        assert (rdflib.URIRef(iri), RDF.type, OWL.Class) in graph, iri


@pytest.mark.parametrize(
    ("p", "expected"),
    [
        ((1, 1), "l"),
        ((1, -1), "r"),
        ((-1, 0), "b"),
        ((0, 0), "s"),
        ((1, 0), "i"),
        ((2, 0), "e"),
        ((3, 0), "f"),
        ((0.005, 0.004), "s"),  # within 1 cm of A
        ((2.006, -0.006), "e"),  # within 1 cm of B
        ((1, 0.0099), "i"),  # perpendicular distance 9.9 mm: on the line
        ((1, 0.0101), "l"),
        ((5, -0.0099), "f"),
        ((-5, 0.0099), "b"),
        ((0.009, 0.009), "i"),  # on the line but 12.7 mm from A: not s
    ],
)
def test_hand_written_cases_with_default_tolerance(p, expected):
    pts = one_frame(p, (0, 0), (2, 0))
    assert name_of(relate(pts, [[0, 1, 2]])) == [expected]


def test_degenerate_lines():
    pts = one_frame((0, 0), (1, 1), (1, 1), (1.004, 1.0), (1.004, 1.008))
    codes = relate(pts, [[0, 1, 2], [1, 1, 2], [3, 1, 2], [0, 1, 3], [4, 1, 3], [1, 3, 3]])
    assert name_of(codes) == ["dou", "tri", "tri", "dou", "tri", "tri"]
    # a line shorter than the tolerance is no line, even for a far point beside it
    assert name_of(relate(one_frame((0, 5), (0, 0), (0.005, 0)), [[0, 1, 2]])) == ["dou"]
    # a line shorter than 2 tol: a point at its exact midpoint is near both ends, so inside;
    # nearer to one end, it is at that end
    short = one_frame((0.1875, 0), (0, 0), (0.375, 0), (0.125, 0), (0.25, 0))
    codes = relate(short, [[0, 1, 2], [3, 1, 2], [4, 1, 2]], collinear_tolerance_m=0.25)
    assert name_of(codes) == ["i", "s", "e"]
    assert name_of(relate(short, [[0, 1, 2]], collinear_tolerance_m=0.0)) == ["i"]


def test_exact_mode_and_tolerance_validation():
    pts = one_frame((1, 1e-12), (0, 0), (2, 0))
    assert name_of(relate(pts, [[0, 1, 2]], collinear_tolerance_m=0.0)) == ["l"]
    assert name_of(relate(pts, [[0, 1, 2]])) == ["i"]
    for bad in (-0.01, np.inf, np.nan):
        with pytest.raises(ValueError, match="collinear_tolerance_m"):
            relate(pts, [[0, 1, 2]], collinear_tolerance_m=bad)


def test_3d_points_are_projected_onto_the_ground_plane():
    rng = np.random.default_rng(2)
    xy = rng.integers(-3, 4, (5, 6, 2)).astype(float)
    z = rng.random((5, 6, 1)) * 10
    flat = Points(xy, np.ones((5, 6), dtype=bool))
    solid = Points(np.concatenate([xy, z], axis=2), np.ones((5, 6), dtype=bool))
    triples = rng.integers(0, 6, (20, 3))
    assert np.array_equal(relate(flat, triples), relate(solid, triples))
    # a point straight above A is "s", whatever its height
    above = one_frame((0, 0, 1.8), (0, 0, 0), (2, 0, 0))
    assert name_of(relate(above, [[0, 1, 2]])) == ["s"]


def test_masked_and_nan_give_unknown():
    xy = np.array([[[1.0, 1.0], [0.0, 0.0], [2.0, 0.0]]] * 3)
    xy[1, 2, 0] = np.nan
    valid = np.ones((3, 3), dtype=bool)
    valid[2, 0] = False
    pts = Points(xy, valid)
    assert pts.n_masked_nan == 1
    codes = relate(pts, [[0, 1, 2], [1, 0, 0]])
    assert codes.shape == (3, 2) and codes.dtype == np.int8
    assert name_of(codes) == ["l", "dou", "?", "dou", "?", "?"]


def test_bad_triples():
    pts = one_frame((0, 0), (1, 0), (2, 0))
    with pytest.raises(ValueError, match=r"triples row 1"):
        relate(pts, [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(ValueError, match="triples"):
        relate(pts, [[0, 1]])
    with pytest.raises(ValueError, match="triples"):
        relate(pts, np.array([[0.0, 1.0, 2.0]]))


def test_inverse_mapping():
    codes = np.arange(UNKNOWN, N, dtype=np.int8)
    inv = inverse(codes)
    assert inv[0] == UNKNOWN and np.array_equal(inverse(inv), codes)
    assert name_of(inv[1:]) == ["r", "l", "f", "e", "i", "s", "b", "dou", "tri"]


# ---------------------------------------------------------------------------------------------
# hypothesis: random configurations

N_POINTS = 5
TRIPLES = np.array(
    [(p, a, b) for p in range(N_POINTS) for a in range(N_POINTS) for b in range(N_POINTS)]
)
ROTATED = TRIPLES[:, [1, 2, 0]]  # A relative to (B, P)
ROTATION_TABLE = np.array([C(ROTATION[s]) for s in CALCULUS.short_names], dtype=np.int8)


@st.composite
def grid_points(draw, n_frames=2):
    coords = st.lists(
        st.integers(-3, 3), min_size=n_frames * N_POINTS * 2, max_size=n_frames * N_POINTS * 2
    )
    xy = np.array(draw(coords), dtype=float).reshape(n_frames, N_POINTS, 2)
    return Points(xy, np.ones((n_frames, N_POINTS), dtype=bool))


@st.composite
def float_points(draw, n_frames=2):
    coords = st.lists(
        st.floats(-5, 5, allow_nan=False),
        min_size=n_frames * N_POINTS * 2,
        max_size=n_frames * N_POINTS * 2,
    )
    xy = np.array(draw(coords)).reshape(n_frames, N_POINTS, 2)
    # snap some points together or onto a common line, so the boundaries are hit
    k = draw(st.integers(0, N_POINTS - 1))
    xy[:, k] = xy[:, (k + 1) % N_POINTS] + draw(st.sampled_from([0.0, 0.004, 0.02]))
    xy[:, (k + 2) % N_POINTS, 1] = xy[:, (k + 3) % N_POINTS, 1] = xy[:, k, 1]
    return Points(xy, np.ones((n_frames, N_POINTS), dtype=bool))


@SETTINGS
@given(grid_points())
def test_jepd_and_definitions_exactly(pts):
    codes = relate(pts, TRIPLES, collinear_tolerance_m=0.0)
    assert ((codes >= 0) & (codes < N)).all()
    xy = pts.xyz.astype(int)
    for f in range(xy.shape[0]):
        for k, (p, a, b) in enumerate(TRIPLES):
            holding = reference(tuple(xy[f, p]), tuple(xy[f, a]), tuple(xy[f, b]))
            assert holding == [CALCULUS.short_names[codes[f, k]]], (xy[f, [p, a, b]], holding)


@SETTINGS
@given(grid_points())
def test_rotation_law_exactly(pts):
    codes = relate(pts, TRIPLES, collinear_tolerance_m=0.0)
    rotated = relate(pts, ROTATED, collinear_tolerance_m=0.0)
    assert np.array_equal(rotated, ROTATION_TABLE[codes])


@SETTINGS
@given(float_points(), st.sampled_from([0.0, 0.001, 0.01, 0.5]))
def test_inverse_and_mirror_laws_with_tolerance(pts, tol):
    codes = relate(pts, TRIPLES, collinear_tolerance_m=tol)
    assert ((codes >= 0) & (codes < N)).all()
    swapped = relate(pts, TRIPLES[:, [0, 2, 1]], collinear_tolerance_m=tol)
    assert np.array_equal(swapped, inverse(codes))
    mirrored = Points(pts.xyz * np.array([1.0, -1.0]), pts.valid)
    lr_swap = np.arange(N, dtype=np.int8)
    lr_swap[[C("l"), C("r")]] = C("r"), C("l")
    assert np.array_equal(relate(mirrored, TRIPLES, collinear_tolerance_m=tol), lr_swap[codes])
