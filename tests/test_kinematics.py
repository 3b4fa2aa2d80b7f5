"""The paper's functions on the geometry arrays (kg.grounding.space.kinematics): position, size,
distance, angle, velocity, movement direction, rotation; smoothing windows and masks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.base.vocab import QS
from kg.grounding.geometry import (
    Balls,
    Boxes,
    OrientedPoints,
    Points,
    Polylines,
    Segments,
    gather,
)
from kg.grounding.space import kinematics as kin
from kg.grounding.space import motion, qdc, rcc

FPS = 30.0


def test_the_calculi_use_these_functions():
    assert motion.speed is kin.speed and motion.velocity is kin.velocity
    assert motion.smooth is kin.smooth and motion.angular_rate is kin.angular_rate
    assert motion.rate_of_change is kin.rate_of_change and motion.centres is kin.centres
    assert qdc.gap is kin.gap and qdc.size is kin.size
    assert qdc.characteristic_length is kin.characteristic_length


def test_position_of_every_kind():
    valid = np.array([[True, False]])
    xyz = np.array([[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]])
    np.testing.assert_array_equal(kin.position(Points(xyz, valid))[0, 0], [1, 2, 3])
    assert np.isnan(kin.position(Points(xyz, valid))[0, 1]).all()
    np.testing.assert_array_equal(kin.position(Boxes(xyz, xyz + 2, valid))[0, 0], [2, 3, 4])
    np.testing.assert_array_equal(kin.position(Balls(xyz, np.ones((1, 2)), valid))[0, 0], xyz[0, 0])
    np.testing.assert_array_equal(kin.position(Segments(xyz, xyz + 4, valid))[0, 0], [3, 4, 5])
    op = OrientedPoints(xyz[..., :2], np.zeros((1, 2)), valid)
    np.testing.assert_array_equal(kin.position(op)[0, 0], [1, 2])
    tri = np.array([[[[0, 0], [3, 0], [0, 3], [9, 9]], [[0, 0], [1, 0], [1, 1], [0, 1]]]], float)
    poly = Polylines(tri, np.array([3, 4]), np.ones((1, 2), bool))
    np.testing.assert_allclose(kin.position(poly)[0], [[1, 1], [0.5, 0.5]])
    with pytest.raises(TypeError):
        kin.position(xyz)


def test_size_extent_and_characteristic_length():
    bx = Boxes(np.zeros((1, 1, 3)), np.array([[[1.0, 2.0, 3.0]]]), np.ones((1, 1), bool))
    assert kin.size(bx)[0, 0] == 6.0 and kin.characteristic_length(bx)[0, 0] == 3.0
    np.testing.assert_array_equal(kin.extent(bx)[0, 0], [1, 2, 3])
    disc = Balls(np.zeros((1, 1, 2)), np.array([[2.0]]), np.ones((1, 1), bool))
    ball = Balls(np.zeros((1, 1, 3)), np.array([[2.0]]), np.ones((1, 1), bool))
    assert kin.size(disc)[0, 0] == pytest.approx(4 * np.pi)
    assert kin.size(ball)[0, 0] == pytest.approx(32 / 3 * np.pi)
    assert kin.characteristic_length(ball)[0, 0] == 4.0
    pts = Points(np.zeros((1, 2, 3)), np.array([[True, False]]))
    assert kin.size(pts)[0, 0] == 0 and np.isnan(kin.size(pts)[0, 1])


def test_gap_and_centre_distance_for_mixed_kinds():
    ball = Balls(np.array([[[0.0, 0, 0]]]), np.array([[0.5]]), np.ones((1, 1), bool))
    box = Boxes(np.array([[[2.0, -1, -1]]]), np.array([[[3.0, 1, 1]]]), np.ones((1, 1), bool))
    pt = Points(np.array([[[0.0, 3, 0]]]), np.ones((1, 1), bool))
    p = np.array([[0, 0]])
    assert kin.gap(ball, p, b=box)[0, 0] == pytest.approx(1.5)
    assert kin.gap(box, p, b=ball)[0, 0] == pytest.approx(1.5)
    assert kin.gap(pt, p, b=box)[0, 0] == pytest.approx(np.hypot(2, 2))
    assert kin.centre_distance(pt, p, b=box)[0, 0] == pytest.approx(np.hypot(2.5, 3))
    inside = Points(np.array([[[0.1, 0, 0]]]), np.ones((1, 1), bool))
    assert kin.gap(inside, p, b=ball)[0, 0] == 0.0


_c = st.integers(0, 8).map(lambda v: v / 2)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(*[_c] * 6), min_size=2, max_size=5), st.booleans())
def test_gap_is_symmetric_and_zero_exactly_at_rcc_contact(rows, three_d):
    dim = 3 if three_d else 2
    arr = np.array(rows, dtype=float)
    lo = arr[None, :, :dim]
    bx = Boxes(lo, lo + arr[None, :, 3 : 3 + dim], np.ones((1, len(rows)), bool))
    pairs = np.array([(i, j) for i in range(len(rows)) for j in range(len(rows))])
    g = kin.gap(bx, pairs)
    np.testing.assert_array_equal(g, kin.gap(bx, pairs[:, ::-1].copy()))
    codes = rcc.relate_boxes(bx, bx, pairs, contact_tolerance_m=0.0)
    np.testing.assert_array_equal(g == 0, rcc.derived(codes, QS.Contact) == 1)


def test_angle_between_and_heading():
    u = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    v = np.array([[0.0, 2.0], [-1.0, 0.0], [1.0, 1e-9], [1.0, 0.0]])
    got = kin.angle_between(u, v)
    np.testing.assert_allclose(got[:3], [np.pi / 2, np.pi, 1e-9], rtol=1e-12)
    assert np.isnan(got[3])
    assert kin.angle_between([1.0, 0, 0], [0, 0, 3.0]) == pytest.approx(np.pi / 2)
    np.testing.assert_allclose(
        kin.heading_of(np.array([[0.0, 1.0], [-1.0, 0.0]])), [np.pi / 2, np.pi]
    )
    assert np.isnan(kin.heading_of(np.array([0.0, 0.0, 5.0])))


def test_velocity_speed_and_direction_of_linear_motion_are_exact():
    n = 100
    t = np.arange(n) / FPS
    xyz = np.stack([0.3 * t, -0.4 * t, np.zeros(n)], axis=1)[:, None]
    pts = Points(xyz, np.ones((n, 1), bool))
    v = kin.velocity(pts, frame_rate_hz=FPS)
    np.testing.assert_allclose(v[:, 0], np.tile([0.3, -0.4, 0.0], (n, 1)), atol=1e-9)
    np.testing.assert_allclose(kin.speed(pts)[:, 0], 0.5, atol=1e-9)
    np.testing.assert_allclose(
        kin.direction(pts)[:, 0], np.tile([0.6, -0.8, 0.0], (n, 1)), atol=1e-9
    )
    still = Points(np.ones((n, 1, 3)), np.ones((n, 1), bool))
    assert np.isnan(kin.direction(still)).all()  # no movement, no direction


def test_smoothing_windows_and_masks():
    n, w = 50, 7
    x = np.arange(n, dtype=float)[:, None]
    valid = np.ones((n, 1), bool)
    valid[20] = False
    sm = kin.smooth(x, valid, smoothing_frames=w)
    h = w // 2
    assert np.isnan(sm[20 - h : 20 + h + 1]).all()
    assert sm[10, 0] == 10.0 and sm[0, 0] == pytest.approx(np.mean(np.arange(h + 1)))
    rate = kin.rate_of_change(x, valid, smoothing_frames=w, frame_rate_hz=10.0)
    ok = ~np.isnan(rate[:, 0])
    np.testing.assert_allclose(rate[ok, 0], 10.0)  # one unit per frame at 10 Hz, ends included
    assert kin.window_sum(np.ones((n, 1)), w)[0, 0] == h + 1
    assert kin.window_has_masked(valid, w)[:, 0].sum() == w
    for bad in (4, 1, 2.0, True):
        with pytest.raises(ValueError, match="smoothing_frames"):
            kin.smooth(x, valid, smoothing_frames=bad)
    with pytest.raises(ValueError, match="frame_rate_hz"):
        kin.rate_of_change(x, valid, frame_rate_hz=0)


def test_angular_rate_unwraps():
    n = 120
    t = np.arange(n) / FPS
    angle = np.angle(np.exp(1j * (3.0 - 1.5 * t)))[:, None]  # wraps across -pi
    rate = kin.angular_rate(angle, np.ones((n, 1), bool), frame_rate_hz=FPS)
    np.testing.assert_allclose(rate[:, 0], -1.5, atol=1e-9)
    angle[30] = np.nan
    rate = kin.angular_rate(angle, np.ones((n, 1), bool), frame_rate_hz=FPS)
    assert np.isnan(rate[30, 0]) and np.isfinite(rate[60, 0])
    np.testing.assert_allclose(rate[60, 0], -1.5, atol=1e-9)


def test_gather_is_contiguous_and_take_keeps_everything():
    rng = np.random.default_rng(0)
    lo = rng.random((10, 6, 3))
    valid = rng.random((10, 6)) > 0.2
    lo[2, 4, 1] = np.nan
    valid[2, 4] = True
    bx = Boxes(lo, lo + 1, valid, names=tuple("abcdef"))
    idx = np.array([4, 0, 4])
    g = gather(bx.lo, idx)
    assert g.flags["C_CONTIGUOUS"] and np.array_equal(g, bx.lo[:, idx], equal_nan=True)
    sub = bx.take(idx)
    assert isinstance(sub, Boxes) and sub.names == ("e", "a", "e")
    assert sub.lo.flags["C_CONTIGUOUS"] and sub.valid.shape == (10, 3)
    np.testing.assert_array_equal(sub.valid, bx.valid[:, idx])
    assert sub.n_masked_nan == 2 * bx.n_masked_nan == 2
    np.testing.assert_array_equal(
        rcc.relate_boxes(sub, sub, [[0, 1]]), rcc.relate_boxes(bx, bx, [[4, 0]])
    )
    poly = Polylines(np.zeros((2, 3, 4, 2)), np.array([3, 4, 4]), np.ones((2, 3), bool))
    assert poly.take([2, 0]).counts.tolist() == [4, 3]
