"""The synthetic skeleton generator: determinism, geometry, ground truth, sensor model."""

from __future__ import annotations

import numpy as np
import pytest

from kg.synthetic.skeletons import (
    FOREARM_M,
    GRIP_GAP_M,
    TABLE_EDGE_MARGIN_M,
    TABLE_HALF_M,
    TABLE_Z_M,
    UPPER_ARM_M,
    SensorNoise,
    make_long_recording,
    make_skeleton_scene,
)
from perception.body import body_model
from perception.readers import read_ntu_skeleton


def test_seeded_and_deterministic():
    a, b = make_skeleton_scene(seed=4), make_skeleton_scene(seed=4)
    assert np.array_equal(a.sensor.joints, b.sensor.joints, equal_nan=True)
    c = make_skeleton_scene(seed=5)
    assert not np.array_equal(a.sensor.joints, c.sensor.joints, equal_nan=True)


def test_arm_lengths_and_held_objects():
    s = make_skeleton_scene(seed=1, noise=SensorNoise(jitter_m=0.0, inferred_rate=0.0,
                                                      dropout_rate=0.0))  # fmt: skip
    m = body_model()
    j = s.truth_joints
    sh, el, wr = (m.joint_index(n) for n in ("ShoulderRight", "ElbowRight", "WristRight"))
    upper = np.linalg.norm(j[:, :, el] - j[:, :, sh], axis=-1)
    fore = np.linalg.norm(j[:, :, wr] - j[:, :, el], axis=-1)
    assert np.allclose(upper, UPPER_ARM_M, atol=1e-6) and np.allclose(fore, FOREARM_M, atol=1e-6)
    hand = j[:, 0, m.joint_index("HandRight")]
    names = [o.name for o in s.objects]
    bread = s.object_centres[:, names.index("bread_1")]
    pick = next(i for i in s.interactions if i.type == "pick_up" and i.object == "bread_1")
    held = slice(pick.begin, pick.end)
    assert np.allclose(hand[held] - bread[held], hand[pick.begin] - bread[pick.begin])
    assert bread[pick.end, 1] > bread[pick.begin, 1] + 0.1  # lifted
    head, foot = m.joint_index("Head"), m.joint_index("FootLeft")
    assert (j[:, :, head, 1] > j[:, :, foot, 1] + 1.5).all()
    assert {i.type for i in s.interactions} == {"reach", "pick_up", "put_down", "pass_over"}
    assert all(o.colour_name and len(o.rgb) == 3 for o in s.objects)


def test_sensor_model_flags():
    s = make_skeleton_scene(seed=3)
    st = s.sensor.state
    assert (st == 1).any() and (st == 0)[s.sensor.present].any()
    rec = s.recording()
    assert np.isnan(rec.joints[st == 0]).all() and np.isnan(rec.joints[st == 1]).all()
    assert not s.sensor.present[380:440, 1].any()
    err = rec.joints - s.truth_joints
    assert np.nanstd(err) < 0.02  # jitter only: untracked/inferred are masked


def test_long_recording_shape_and_ntu_round_trip(tmp_path):
    s = make_long_recording(duration_s=20.0, n_persons=6)
    assert s.sensor.joints.shape == (600, 6, 25, 3)
    assert len(set(s.sensor.person_ids)) == 6
    assert not s.sensor.present[s.leave_frames[5][0], 5]
    back = read_ntu_skeleton(s.write_ntu(tmp_path / "long.skeleton"))
    rec = s.recording()
    assert back.person_ids == rec.person_ids
    assert np.array_equal(np.isfinite(back.joints), np.isfinite(rec.joints))
    assert np.nanmax(np.abs(back.joints - rec.joints)) < 1e-5


@pytest.mark.parametrize("persons", [1, 2, 3, 4, 5, 6])
def test_long_recording_objects_stay_on_the_table_and_within_reach(persons):
    s = make_long_recording(duration_s=30.0, n_persons=persons)
    c, half = s.object_centres, s.object_half_sizes
    # every footprint, at every frame, held or not, is over the top and clear of its edge
    reach_x = np.abs(c[..., 0]) + half[:, 0]
    reach_z = np.abs(c[..., 2] - TABLE_Z_M) + half[:, 2]
    assert reach_x.max() <= TABLE_HALF_M[0] - TABLE_EDGE_MARGIN_M + 1e-9
    assert reach_z.max() <= TABLE_HALF_M[2] - TABLE_EDGE_MARGIN_M + 1e-9
    # and the hand is where it grips the object when each pick-up begins (not stopped short)
    hand = body_model().joint_index("HandRight")
    for it in (i for i in s.interactions if i.type == "pick_up"):
        top = c[it.begin, it.person] + (0.0, half[it.person, 1], 0.0)
        gap = s.truth_joints[it.begin, it.person, hand] - top
        assert np.allclose(gap, (0.0, GRIP_GAP_M, 0.0), atol=1e-9)
