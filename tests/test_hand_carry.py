"""An object's move between two clouds rebuilt from the hand that carried it."""

from __future__ import annotations

import numpy as np
import pytest

from perception.hand_carry import CarryParams, follow_carrying_hands

RATE = 30.0
A, B = np.array([0.0, 0.0, 0.9]), np.array([0.3, 0.0, 0.9])


def _scene(hand_path: np.ndarray, b: np.ndarray = B):
    """Clouds at 0 s and 2 s (the object at A, then at b), frames at 30 Hz, one hand."""
    frame_times = np.arange(61) / RATE
    cloud_times = np.array([0.0, 2.0])
    cloud_values = np.stack([np.r_[A, 0.05, 0.05, 0.05], np.r_[b, 0.05, 0.05, 0.06]])[:, None]
    straight = A + (b - A) * (frame_times / 2.0)[:, None]
    values = np.concatenate([straight, np.full((61, 3), 0.05)], axis=1)[:, None]
    ok = np.ones((61, 1), dtype=bool)
    sensed = np.ones((2, 1), dtype=bool)
    return cloud_times, cloud_values, sensed, frame_times, values, ok, hand_path[:, None]


def _carry_path() -> np.ndarray:
    """The hand comes to A by frame 15 (grasp), lifts, carries to B by frame 45, withdraws."""
    f = np.arange(61)
    grip = np.array([0.0, 0.0, 0.05])
    rest = np.array([-0.3, 0.0, 1.0])
    path = np.empty((61, 3))
    path[:16] = rest + (A + grip - rest) * (f[:16] / 15)[:, None]
    s = (f[16:46] - 15) / 30
    path[16:46] = (
        A + grip + (B - A) * s[:, None] + np.array([0, 0, 0.1]) * np.sin(np.pi * s)[:, None]
    )
    path[46:] = B + grip + (rest - B - grip) * ((f[46:] - 45) / 15)[:, None]
    return path


def test_the_object_rests_follows_the_hand_and_rests_again():
    values, ok, carried = follow_carrying_hands(*_scene(_carry_path()))
    c = values[:, 0, :3]
    grip = np.array([0.0, 0.0, 0.05])
    np.testing.assert_allclose(c[1:15], np.tile(A, (14, 1)))  # until the grasp
    np.testing.assert_allclose(c[16:45], _carry_path()[16:45] - grip, atol=1e-12)
    np.testing.assert_allclose(c[46:60], np.tile(B, (14, 1)))  # put down, left there
    assert c[30, 2] > A[2] + 0.09  # the lift a straight line would lose
    assert np.flatnonzero(carried[:, 0]).tolist() == list(range(15, 46))
    assert ok.all()
    # the other values: the first cloud's until the release, then the second's
    assert (values[1:46, 0, 5] == 0.05).all() and (values[46:60, 0, 5] == 0.06).all()


def test_no_hand_near_keeps_the_straight_line():
    far = np.tile([2.0, 2.0, 1.0], (61, 1))
    scene = _scene(far)
    values, _, carried = follow_carrying_hands(*scene)
    np.testing.assert_array_equal(values, scene[4])
    assert not carried.any()


def test_a_hand_only_at_the_start_does_not_explain_the_move():
    path = _carry_path()
    path[16:] = path[15] + np.array([0.0, 0.3, 0.2])  # grasps at A, then goes elsewhere
    scene = _scene(path)
    values, _, carried = follow_carrying_hands(*scene)
    assert not carried.any()
    np.testing.assert_array_equal(values, scene[4])


def test_a_small_move_is_noise_and_a_long_gap_is_not_bridged():
    scene = _scene(_carry_path(), b=A + np.array([0.01, 0.0, 0.0]))
    assert not follow_carrying_hands(*scene)[2].any()
    scene = _scene(_carry_path())
    assert not follow_carrying_hands(*scene, params=CarryParams(max_gap_s=1.5))[2].any()


def test_untracked_hand_frames_are_bridged_not_propagated():
    path = _carry_path()
    path[20:25] = np.nan  # the tracker lost the hand for five frames mid-carry
    values, _, carried = follow_carrying_hands(*_scene(path))
    assert np.isfinite(values).all() and carried[20:25, 0].all()
    np.testing.assert_allclose(values[22, 0, :3], (values[19, 0, :3] + values[25, 0, :3]) / 2)


@pytest.mark.parametrize("hands", [0, 2])
def test_shapes(hands):
    scene = list(_scene(_carry_path()))
    scene[6] = np.repeat(scene[6], hands, axis=1) if hands else np.zeros((61, 0, 3))
    values, ok, carried = follow_carrying_hands(*scene)
    assert values.shape == (61, 1, 6) and ok.shape == carried.shape == (61, 1)
    assert carried.any() == bool(hands)
