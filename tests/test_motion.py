"""Motion relations over space-time histories (Suchan & Bhatt): known synthetic trajectories,
jitter robustness, masking, validation."""

from __future__ import annotations

import numpy as np
import pytest

from kg.grounding.geometry import Boxes, OrientedPoints, Points
from kg.grounding.space import motion as mo
from kg.grounding.vocabulary import UNKNOWN, movement

FPS = 30.0
T = 150
t = np.arange(T) / FPS
ALL = np.ones((T, 1), bool)
W = mo.DEFAULT_SMOOTHING_FRAMES
MID = slice(W, T - W)  # frames whose windows are away from the ends


def points(*tracks):
    xyz = np.stack([np.asarray(tr, float) for tr in tracks], axis=1)
    return Points(xyz, np.ones(xyz.shape[:2], bool))


def line(start, vel):
    return np.asarray(start, float) + np.outer(t, vel)


def test_jitter_stationary_and_moving():
    rng = np.random.default_rng(7)
    n = 3000
    still = rng.normal(scale=0.005, size=(n, 20, 3))
    p = Points(still, np.ones((n, 20), bool))
    assert (mo.moving(p) == 0).mean() >= 0.99
    assert (mo.stationary(p) == 1).mean() >= 0.99
    go = np.arange(n)[:, None, None] / FPS * np.array([0.3, 0, 0]) + still
    assert np.all(mo.moving(Points(go, np.ones((n, 20), bool))) == 1)
    codes = mo.movement(p)
    assert set(np.unique(codes)) <= {mo.MOVING, mo.STATIONARY}
    assert (movement().code("moving"), movement().code("stationary")) == (mo.MOVING, mo.STATIONARY)


def test_approaching_receding_parallel():
    p = points(
        line([0, 0, 0], [0.3, 0, 0]),
        line([5, 0, 0], [0, 0, 0]),
        line([0, 1, 0], [0.3, 0, 0]),
        line([0, 2, 0], [0, 0.3, 0]),
    )
    pairs = np.array([[0, 1], [1, 0], [0, 2], [0, 3]])
    ap, re, par = mo.approaching(p, pairs), mo.receding(p, pairs), mo.moving_in_parallel(p, pairs)
    assert np.all(ap[:, 0] == 1) and np.all(ap[:, 1] == 0)  # object 1 does not move
    assert np.all(re[:, :3] == 0)
    assert np.all(par[:, 2] == 1) and np.all(par[:, 0] == 0) and np.all(par[:, 3] == 0)
    back = points(line([0, 0, 0], [-0.3, 0, 0]), line([5, 0, 0], [0, 0, 0]))
    assert np.all(mo.receding(back, np.array([[0, 1]])) == 1)


def test_growing_shrinking():
    h = 0.5 + 0.2 * t  # height grows at 0.2 m/s; width shrinks at 0.2 m/s
    lo = np.zeros((T, 1, 3))
    hi = np.stack([2 - 0.2 * t, np.ones(T), h], axis=1)[:, None]
    b = Boxes(lo, hi, ALL)
    assert np.all(mo.growing_vertically(b) == 1) and np.all(mo.shrinking_vertically(b) == 0)
    assert np.all(mo.shrinking_horizontally(b) == 1) and np.all(mo.growing_horizontally(b) == 0)
    b2 = Boxes(lo[..., :2], np.stack([np.ones(T), h], axis=1)[:, None], ALL)  # image region
    assert np.all(mo.growing_vertically(b2) == 1) and np.all(mo.growing_horizontally(b2) == 0)


def test_passing_in_front_and_behind():
    crossing = T // 2
    y = (np.arange(T) - crossing) / FPS * 0.5  # crosses y = 0 at frame 75
    front = np.stack([np.full(T, 2.0), y, np.zeros(T)], 1)
    behind = np.stack([np.full(T, 6.0), y, np.zeros(T)], 1)
    p = points(front, behind, np.tile([4.0, 0, 0], (T, 1)), np.zeros((T, 3)))
    triples = np.array([[0, 2, 3], [1, 2, 3]])
    inf, beh = mo.passing_in_front(p, triples), mo.passing_behind(p, triples)
    near = slice(crossing - 5, crossing + 5)
    assert np.all(inf[near, 0] == 1) and np.all(beh[near, 0] == 0)
    assert np.all(beh[near, 1] == 1) and np.all(inf[near, 1] == 0)
    assert np.all(inf[:30] == 0) and np.all(beh[-30:] == 0)


def test_splitting_merging_attached():
    x = np.where(t < 2.5, 0.0, (t - 2.5) * 0.5)  # box 1 leaves box 0 at t = 2.5 s
    c0 = np.tile([0.0, 0, 0], (T, 1))
    c1 = np.stack([1.0 + x, np.zeros(T), np.zeros(T)], 1)
    half = np.full((T, 2, 3), 0.5)
    b = Boxes.from_centres(np.stack([c0, c1], 1), half, np.ones((T, 2), bool))
    sp, mg = mo.splitting(b, np.array([[0, 1]])), mo.merging(b, np.array([[1, 0]]))
    k = int(2.5 * FPS)
    assert sp[k + 3, 0] == 1 and np.all(sp[:40] == 0) and np.all(sp[-40:] == 0)
    assert np.all(mg == 0)
    rev = Boxes.from_centres(np.stack([c0, c1], 1)[::-1].copy(), half, np.ones((T, 2), bool))
    mg2 = mo.merging(rev, np.array([[0, 1]]))
    assert mg2[T - 1 - k - 3, 0] == 1 and np.all(mo.splitting(rev, np.array([[0, 1]])) == 0)
    # attached: a box carried on another while both move
    move = line([0, 0, 0], [0.3, 0, 0])
    carried = Boxes.from_centres(
        np.stack([move, move + [0, 0, 1.0]], 1), half, np.ones((T, 2), bool)
    )
    assert np.all(mo.attached(carried, np.array([[0, 1]])) == 1)
    assert np.all(mo.attached(b, np.array([[0, 1]])) == 0)  # box 0 never moves
    pts = points(move, move + [0.2, 0, 0], line([0, 0, 0], [0, 0.3, 0]))
    att = mo.attached(pts, np.array([[0, 1], [0, 2]]))
    assert np.all(att[:, 0] == 1) and np.all(att[MID, 1] == 0)


def test_rotations():
    heading = np.stack([np.pi - 0.5 + 1.0 * t, -1.0 * t, np.zeros(T)], 1)  # wraps past π
    op = OrientedPoints(np.zeros((T, 3, 2)), np.angle(np.exp(1j * heading)), np.ones((T, 3), bool))
    left, right = mo.rotating_left(op), mo.rotating_right(op)
    assert left[:, 0].all() and not right[:, 0].any()
    assert right[:, 1].all() and not left[:, 1].any()
    assert not left[:, 2].any() and not right[:, 2].any()
    v = np.ones((T, 3), bool)
    assert np.all(mo.rotating_up(heading, v)[:, 0] == 1)
    assert np.all(mo.rotating_down(heading, v)[:, 1] == 1)
    assert np.all(mo.rotating_counter_clockwise(heading, v)[:, 0] == 1)
    assert np.all(mo.rotating_clockwise(heading, v)[:, 0] == 0)
    assert np.all(mo.rotating_clockwise(heading, v, y_axis_down=True)[:, 0] == 1)
    assert np.allclose(mo.angular_rate(np.angle(np.exp(1j * heading)), v)[:, :2], [1, -1])


def test_curved_and_cyclic():
    n = 240
    tt = np.arange(n) / FPS
    circle = np.stack([0.1 * np.cos(2 * np.pi * tt), 0.1 * np.sin(2 * np.pi * tt), np.zeros(n)], 1)
    straight = np.outer(tt, [0.3, 0, 0])
    wipe = np.stack([0.2 * np.sin(2 * np.pi * tt), np.zeros(n), np.zeros(n)], 1)
    p = Points(np.stack([circle, straight, wipe], 1), np.ones((n, 3), bool))
    cur, cyc = mo.moving_curved(p), mo.moving_cyclic(p)
    inner = slice(40, n - 40)
    assert np.all(cur[inner, 0] == 1) and np.all(cur[:, 1] == 0)
    assert np.all(cyc[inner, 0] == 1) and np.all(cyc[:, 1] == 0)
    assert (cyc[inner, 2] == 1).mean() > 0.8  # stops only at the turning points (speed ~ 0)


def test_moving_into_out_of():
    p = points(line([-1.5, 0.5, 0.5], [0.5, 0, 0]))  # enters the unit box at t = 3 s
    room = Boxes(np.zeros((T, 1, 3)), np.ones((T, 1, 3)), ALL)
    into, out = (
        mo.moving_into(p, room, np.array([[0, 0]])),
        mo.moving_out_of(p, room, np.array([[0, 0]])),
    )
    k = int(3 * FPS)
    assert into[k, 0] == 1 and into[:60].sum() == 0 and np.all(out == 0)
    assert into[:, 0].sum() <= W  # only around the crossing
    leave = points(line([0.5, 0.5, 0.5], [0.5, 0, 0]))
    assert mo.moving_out_of(leave, room, np.array([[0, 0]]))[int(FPS), 0] == 1


def test_masked_window_is_unknown():
    xyz = np.stack([line([0, 0, 0], [0.3, 0, 0]), line([5, 0, 0], [0, 0, 0])], 1)
    valid = np.ones((T, 2), bool)
    valid[70, 0] = False
    xyz[70, 0] = np.nan
    p = Points(xyz, valid)
    h = W // 2
    m = mo.moving(p)
    assert np.all(m[70 - h : 71 + h, 0] == UNKNOWN) and m[70 - h - 1, 0] == 1
    assert m[70 + h + 1, 0] == 1 and np.all(m[:, 1] == 0)
    pairs = np.array([[0, 1]])
    for rel in (
        mo.approaching(p, pairs),
        mo.receding(p, pairs),
        mo.moving_in_parallel(p, pairs),
        mo.attached(p, pairs),
        mo.splitting(p, pairs),
        mo.merging(p, pairs),
        mo.movement(p),
        mo.moving_curved(p),
        mo.moving_cyclic(p),
        mo.passing_in_front(p, np.array([[0, 1, 1]])),
    ):
        assert rel[70, 0] == UNKNOWN
        assert rel.dtype == np.int8
    op = OrientedPoints(xyz[..., :2], np.zeros((T, 2)), valid)
    assert mo.rotating_left(op)[70, 0] == UNKNOWN


def test_bad_input():
    p = points(line([0, 0, 0], [0.3, 0, 0]), line([1, 0, 0], [0, 0, 0]))
    with pytest.raises(ValueError, match="smoothing_frames"):
        mo.moving(p, params=mo.Params(smoothing_frames=4))
    with pytest.raises(ValueError, match="moving_speed_m_s"):
        mo.moving(p, params=mo.Params(moving_speed_m_s=-1))
    with pytest.raises(ValueError, match="frame_rate_hz"):
        mo.moving(p, params=mo.Params(frame_rate_hz=0))
    with pytest.raises(ValueError, match="row 0"):
        mo.approaching(p, np.array([[0, 3]]))
    with pytest.raises(ValueError, match="triples"):
        mo.passing_in_front(p, np.array([[0, 1]]))
    room = Boxes(np.zeros((T + 1, 1, 3)), np.ones((T + 1, 1, 3)), np.ones((T + 1, 1), bool))
    with pytest.raises(ValueError, match="time axes"):
        mo.moving_into(p, room, np.array([[0, 0]]))
    with pytest.raises(ValueError, match="vertical_axis"):
        mo.growing_vertically(Boxes(np.zeros((T, 1, 3)), np.ones((T, 1, 3)), ALL), vertical_axis=3)
