"""Skeleton recording → Trace: entities, boxes against hand-computed joints, validity."""

from __future__ import annotations

import numpy as np

from kg.base.vocab import ACT, QS
from kg.synthetic.skeletons import make_skeleton_scene
from perception.body import body_model
from perception.skeleton_boxes import SkeletonTraceParams, skeleton_trace, transform_joints


def test_entities_and_hand_boxes():
    rec = make_skeleton_scene(seed=2).recording()
    trace = skeleton_trace(rec, "skel-test")
    assert [e.name for e in trace.entities] == [
        "person_1", "person_1/left_hand", "person_1/right_hand",
        "person_2", "person_2/left_hand", "person_2/right_hand",
    ]  # fmt: skip
    assert trace.entities[0].class_iri == str(QS.Person)
    assert trace.entities[2].class_iri == str(ACT.RightHand)
    assert trace.entities[2].part_of == "person_1"
    m = body_model()
    idx = [m.joint_index(n) for n in ("WristRight", "HandRight", "HandTipRight", "ThumbRight")]
    f = 100
    pts = rec.joints[f, 0, idx]
    ok = np.isfinite(pts).all(1)
    assert ok.sum() >= 2
    lo, hi = pts[ok].min(0), pts[ok].max(0)
    col = trace.index("person_1/right_hand")
    assert trace.valid[f, col]
    assert np.allclose(trace.centres[f, col], (lo + hi) / 2)
    assert np.allclose(trace.half_sizes[f, col], (hi - lo) / 2)


def test_validity_follows_tracked_joints():
    rec = make_skeleton_scene(seed=2).recording()
    m = body_model()
    idx = list(m.part("RightHand").joints)
    usable = np.isfinite(rec.joints[:, :, idx]).all(-1).sum(-1)
    for fraction, need in ((0.5, 2), (1.0, 4), (0.0, 1)):
        trace = skeleton_trace(rec, "t", SkeletonTraceParams(min_joint_fraction=fraction))
        col = trace.index("person_1/right_hand")
        assert np.array_equal(trace.valid[:, col], usable[:, 0] >= need)
    trace = skeleton_trace(rec, "t")
    col = trace.index("person_2")
    assert not trace.valid[380:440, col].any() and trace.valid[440:, col].all()
    assert (trace.centres[380:440, col] == 0).all()  # invalid samples carry no geometry


def test_parts_pad_and_transform():
    rec = make_skeleton_scene(seed=2).recording()
    params = SkeletonTraceParams(parts=("Head", "RightHand"), pad_m=0.02)
    a = skeleton_trace(rec, "t", params)
    assert a.entities[1].name == "person_1/head"
    b = skeleton_trace(rec, "t", SkeletonTraceParams(parts=("Head", "RightHand")))
    v = a.valid[:, 2]
    assert np.allclose(a.half_sizes[v, 2], b.half_sizes[v, 2] + 0.02)
    t = np.eye(4)
    t[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # camera (y up, z depth) → map (z up)
    t[:3, 3] = [5.0, 1.0, 0.0]
    moved = skeleton_trace(rec, "t", params, camera_to_map=t)
    c = a.centres[v, 2]
    assert np.allclose(moved.centres[v, 2], c @ t[:3, :3].T + t[:3, 3])
    per_frame = np.broadcast_to(t, (rec.n_frames, 4, 4))
    assert np.allclose(
        transform_joints(rec.joints, per_frame), transform_joints(rec.joints, t), equal_nan=True
    )
