"""OPRA_m (Moratz 2006): JEPD, converse, invariance, derived relations, masking."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from kg.base.vocab import QS
from kg.grounding.geometry import OrientedPoints
from kg.grounding.space import opra
from kg.grounding.vocabulary import UNKNOWN

coord = st.floats(-10, 10, allow_nan=False, width=32)
angle = st.floats(-7, 7, allow_nan=False, width=32)


def scene(xy, heading, valid=None):
    xy = np.asarray(xy, dtype=float)[None]
    heading = np.asarray(heading, dtype=float)[None]
    valid = np.ones(heading.shape, bool) if valid is None else np.asarray(valid)[None]
    return OrientedPoints(xy, heading, valid)


def one(xy_a, h_a, xy_b, h_b, m=2):
    return int(
        opra.relate(scene([xy_a, xy_b], [h_a, h_b]), np.array([[0, 1]]), granularity=m)[0, 0]
    )


configs = st.tuples(
    st.lists(st.tuples(coord, coord, angle), min_size=2, max_size=5), st.integers(1, 6)
)


def arrays(cfg):
    pts, m = cfg
    xy = np.array([p[:2] for p in pts], dtype=float)
    h = np.array([p[2] for p in pts], dtype=float)
    n = len(pts)
    pairs = np.array([(i, j) for i in range(n) for j in range(n)])
    return xy, h, pairs, m


@settings(max_examples=200, deadline=None)
@given(configs)
def test_jepd_exactly_one_base_relation(cfg):
    xy, h, pairs, m = arrays(cfg)
    codes = opra.relate(scene(xy, h), pairs, granularity=m)
    assert codes.dtype == np.int16
    assert np.all((codes >= 0) & (codes < opra.n_relations(m)))
    i, j, same, s = opra.decode(codes, m)
    distinct = ~same
    assert np.all((i[distinct] >= 0) & (i[distinct] < 4 * m))
    assert np.all((j[distinct] >= 0) & (j[distinct] < 4 * m))
    assert np.all((s[same] >= 0) & (s[same] < 4 * m))
    assert np.all(i[same] == UNKNOWN) and np.all(s[distinct] == UNKNOWN)
    # self pairs are "same" with s = 0
    diag = pairs[:, 0] == pairs[:, 1]
    assert np.all(same[0, diag]) and np.all(s[0, diag] == 0)


@settings(max_examples=200, deadline=None)
@given(configs)
def test_converse_law(cfg):
    xy, h, pairs, m = arrays(cfg)
    sc = scene(xy, h)
    ab = opra.relate(sc, pairs, granularity=m)
    ba = opra.relate(sc, pairs[:, ::-1].copy(), granularity=m)
    np.testing.assert_array_equal(ba, opra.converse(ab, m))
    np.testing.assert_array_equal(opra.converse(opra.converse(ab, m), m), ab)


@settings(max_examples=200, deadline=None)
@given(configs, st.floats(-np.pi, np.pi), coord, coord)
def test_rotation_translation_invariance(cfg, rho, tx, ty):
    xy, h, pairs, m = arrays(cfg)
    # a tolerance has a boundary: rounding may move an angle across it, so keep clear of it
    a, b = pairs[:, 0], pairs[:, 1]
    d = xy[b] - xy[a]
    rel = np.concatenate(
        [np.arctan2(d[:, 1], d[:, 0]) - h[a], np.arctan2(-d[:, 1], -d[:, 0]) - h[b], h[b] - h[a]]
    )
    off = np.abs(np.remainder(rel + np.pi / (2 * m), np.pi / m) - np.pi / (2 * m))
    assume(not np.any((off > 1e-10) & (off < 1e-8)))
    c, s = np.cos(rho), np.sin(rho)
    moved = xy @ np.array([[c, s], [-s, c]]) + [tx, ty]
    np.testing.assert_array_equal(
        opra.relate(scene(xy, h), pairs, granularity=m, same_position_tolerance_m=1e-6),
        opra.relate(scene(moved, h + rho), pairs, granularity=m, same_position_tolerance_m=1e-6),
    )


def test_hand_written_sectors_m2():
    # A at origin heading +x; B straight ahead facing A: i = 0, j = 0
    assert one((0, 0), 0, (1, 0), np.pi) == 0 * 8 + 0
    # B to A's left (half-line 1 -> sector 2), heading +x: A is at B's right (sector 6)
    assert one((0, 0), 0, (0, 1), 0) == 2 * 8 + 6
    # B in the open front-left quadrant: sector 1; A seen from B (heading +x) in sector 5
    assert one((0, 0), 0, (1, 1), 0) == 1 * 8 + 5
    # behind: sector 4
    assert one((0, 0), 0, (-1, 0), 0) // 8 == 4
    # same position: s = sector of B's heading relative to A's
    assert one((0, 0), 0, (0, 0), np.pi / 2) == 64 + 2
    assert one((0, 0), 0, (0, 0), 0.3) == 64 + 1
    assert one((0, 0), 1.0, (0, 0), 1.0) == 64


def test_angle_tolerance_decides_lines():
    eps = 1e-7
    assert one((0, 0), eps, (1, 0), 0) // 8 == 7  # just right of the heading: open sector
    codes = opra.relate(
        scene([(0, 0), (1, 0)], [eps, 0]), np.array([[0, 1]]), angle_tolerance_rad=1e-6
    )
    assert codes[0, 0] // 8 == 0  # within tolerance: on the half-line
    assert opra.sector(np.array([2 * np.pi - 1e-12, -1e-12, np.nan]), 2).tolist() == [0, 0, -1]


def test_masked_is_unknown():
    sc = scene([(0, 0), (1, 0), (2, 2)], [0, 0, 0], valid=[True, False, True])
    codes = opra.relate(sc, np.array([[0, 1], [1, 2], [0, 2]]))
    assert codes[0].tolist()[:2] == [UNKNOWN, UNKNOWN] and codes[0, 2] >= 0
    nan = OrientedPoints(np.zeros((1, 2, 2)), np.array([[0.0, np.nan]]), np.ones((1, 2), bool))
    assert opra.relate(nan, np.array([[0, 1]]))[0, 0] == UNKNOWN
    for f in opra.DERIVED.values():
        assert f(codes, 2)[0, 0] == UNKNOWN
    assert opra.converse(codes, 2)[0, 0] == UNKNOWN


@settings(max_examples=200, deadline=None)
@given(configs, angle)
def test_parallel_is_same_direction_antiparallel_is_opposite(cfg, heading):
    xy, _, pairs, m = arrays(cfg)
    h = np.full(len(xy), heading)
    codes = opra.relate(scene(xy, h), pairs, granularity=m)
    assert np.all(opra.same_direction(codes, m) == 1)
    h2 = h.copy()
    h2[::2] += np.pi
    # h + pi is rounded, so these pairs are antiparallel only up to ~1e-16 rad: where a relative
    # angle lies that close to the boundary of the angle tolerance, the exact relation of the
    # float inputs may legitimately differ. (Equal headings above are exactly parallel, and
    # the module computes j = i + 2m for them bit for bit, so there is no exception there.)
    assume(not _at_tolerance_boundary(xy, h2, pairs, m))
    codes = opra.relate(scene(xy, h2), pairs, granularity=m)
    opposite = (np.arange(len(xy))[pairs[:, 0]] % 2) != (np.arange(len(xy))[pairs[:, 1]] % 2)
    assert np.all(opra.opposite_direction(codes, m)[0, opposite] == 1)
    assert np.all(opra.same_direction(codes, m)[0, ~opposite] == 1)


def _at_tolerance_boundary(xy, h, pairs, m, tol=opra.DEFAULT_ANGLE_TOLERANCE_RAD, eps=1e-12):
    a, b = pairs[:, 0], pairs[:, 1]
    d = xy[b] - xy[a]
    rel = np.concatenate(
        [np.arctan2(d[:, 1], d[:, 0]) - h[a], np.arctan2(-d[:, 1], -d[:, 0]) - h[b], h[b] - h[a]]
    )
    off = np.abs(np.remainder(rel + np.pi / (2 * m), np.pi / m) - np.pi / (2 * m))
    return bool(np.any(np.abs(off - tol) < eps))


def test_facing():
    m = 4
    sc = scene([(0, 0), (3, 0.5), (-3, 0.2), (0, 3)], [0, np.pi, 0, 0])
    pairs = np.array([[0, 1], [1, 0], [0, 2], [0, 3]])
    codes = opra.relate(sc, pairs, granularity=m)
    assert opra.facing_towards(codes, m)[0].tolist() == [1, 1, 0, 0]
    assert opra.facing_away(codes, m)[0].tolist() == [0, 0, 1, 0]
    # same position: neither facing relation holds
    same = opra.relate(scene([(0, 0), (0, 0)], [0, 0]), np.array([[0, 1]]), granularity=m)
    assert opra.facing_towards(same, m)[0, 0] == 0 and opra.facing_away(same, m)[0, 0] == 0
    assert opra.same_direction(same, m)[0, 0] == 1
    with pytest.raises(ValueError, match="m >= 2"):
        opra.facing_towards(codes, 1)


def test_derived_iris_are_ontology_classes():
    assert set(opra.DERIVED) == {
        str(QS.FacingTowards),
        str(QS.FacingAway),
        str(QS.SameDirection),
        str(QS.OppositeDirection),
    }


def test_bad_input():
    sc = scene([(0, 0), (1, 0)], [0, 0])
    with pytest.raises(ValueError, match="granularity"):
        opra.relate(sc, np.array([[0, 1]]), granularity=0)
    with pytest.raises(ValueError, match="angle_tolerance_rad"):
        opra.relate(sc, np.array([[0, 1]]), angle_tolerance_rad=-1)
    with pytest.raises(ValueError, match="same_position_tolerance_m"):
        opra.relate(sc, np.array([[0, 1]]), same_position_tolerance_m=-1)
    with pytest.raises(ValueError, match="row 0"):
        opra.relate(sc, np.array([[0, 5]]))
    with pytest.raises(ValueError, match="pairs"):
        opra.relate(sc, np.array([0, 1]))


@pytest.mark.parametrize("m", [1, 2, 3, 6])
def test_knife_edge_of_the_angle_tolerance_is_decided_consistently(m):
    # regression: with both headings at exactly the tolerance off a half-line, i and j were
    # computed from different roundings (bearing - h and bearing + pi - h) and disagreed
    tol = opra.DEFAULT_ANGLE_TOLERANCE_RAD
    xy = [(0.0, 0.0), (1.0, 0.0), (0.0, -2.0), (-3.0, 0.0)]
    for h in (tol, -tol, np.float32(1e-9), np.pi / m + tol):
        sc = scene(xy, [h] * 4)
        pairs = np.array([(i, j) for i in range(4) for j in range(4)])
        codes = opra.relate(sc, pairs, granularity=m)
        assert np.all(opra.same_direction(codes, m) == 1)
        swapped = opra.relate(sc, pairs[:, ::-1].copy(), granularity=m)
        np.testing.assert_array_equal(swapped, opra.converse(codes, m))
    # the sector of -x mirrors the sector of x exactly
    x = np.array([tol, np.pi / m - tol, np.pi / m + tol, 1.0, np.pi, 0.0])
    n = 4 * m
    np.testing.assert_array_equal(opra.sector(-x, m), (n - opra.sector(x, m)) % n)
