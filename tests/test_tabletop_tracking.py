"""Object identities through a hand occlusion (synthetic, seeded) and the tracker's rules."""

from __future__ import annotations

import numpy as np
import pytest

from kg.synthetic.tabletop import Intrinsics, occlusion_sequence
from perception.tabletop.evaluation import match_objects
from perception.tabletop.params import SegmentationParams, TrackingParams
from perception.tabletop.segmentation import segment_frame
from perception.tabletop.tracking import ObjectTracker, track_sequence

# half resolution keeps the test fast; the cluster size floor scales with the pixel count
HALF = Intrinsics(320, 240, 262.5, 262.5, 159.5, 119.5)
PARAMS = SegmentationParams(min_object_points=40)


@pytest.fixture(scope="module")
def tracked():
    seq = occlusion_sequence(0, n_frames=24, intrinsics=HALF)
    segs = [
        segment_frame(
            f.xyz,
            f.rgb,
            gravity=f.gravity_camera,
            exclude_spheres=seq.occluders_camera(i),
            params=PARAMS,
        )
        for i, f in enumerate(seq.frames)
    ]
    return seq, segs, track_sequence(segs)


def test_identities_survive_the_occlusion(tracked):
    seq, segs, tracks = tracked
    ids_of_object: dict[int, set[int]] = {}
    hidden_frames = 0
    for f, (seg, rep) in enumerate(zip(segs, tracks.reports, strict=True)):
        m = match_objects(seg.point_labels, seq.frames[f].label)
        for t, p in m.pairs:
            ids_of_object.setdefault(int(t), set()).add(int(rep.ids[p]))
        hidden_frames += 0 not in set(m.pairs[:, 0].tolist())
    assert hidden_frames >= 2  # object 0 really was hidden by the hand
    assert len(tracks.ids) == 4  # no new object after the occlusion
    assert all(len(v) == 1 for v in ids_of_object.values())
    assert len({next(iter(v)) for v in ids_of_object.values()}) == 4
    # the moved object's track follows it to its new place
    moved = next(iter(ids_of_object[0]))
    last = np.flatnonzero(tracks.valid[:, moved])[-1]
    assert tracks.valid[:, moved].sum() < len(segs)  # occluded for some frames
    world = seq.frames[last].camera_to_world
    c = tracks.centres[last, moved] @ world[:3, :3].T + world[:3, 3]
    assert np.linalg.norm(c[:2] - seq.object_centres[last, 0, :2]) < 0.04


def test_tracker_rules():
    # 1 Hz: a track unseen for more than 2 s ends; within 0.1 m, plus 0.01 m per unseen second
    tr = ObjectTracker(
        TrackingParams(max_missed_s=2.5, max_distance_m=0.1, growth_m_per_s=0.01, frame_rate_hz=1)
    )
    lab = np.array([[50, 40, 20], [60, -30, 30]], float)
    r0 = tr.update([[0, 0, 1], [0.5, 0, 1]], lab)
    assert r0.ids.tolist() == [0, 1] and r0.new == (0, 1)
    r1 = tr.update([[0.51, 0, 1], [0.01, 0, 1]], lab[::-1])  # order swapped
    assert r1.ids.tolist() == [1, 0]
    r2 = tr.update([[0.02, 0, 1]], lab[:1])  # object 1 hidden
    assert r2.ids.tolist() == [0] and r2.occluded == (1,)
    tr.update([[0.02, 0, 1]], lab[:1])
    r4 = tr.update([[0.02, 0, 1]], lab[:1])  # third missed frame: ended
    assert r4.ended == (1,)
    r5 = tr.update([[0.5, 0, 1]], lab[1:])  # comes back too late: a new identity
    assert r5.ids.tolist() == [2]
    r6 = tr.update([[0.02, 0, 1]], [[60, -30, 30]])  # right place, wrong colour: new
    assert r6.ids.tolist() == [3]
    with pytest.raises(ValueError, match="frame 7"):
        tr.update([[0, 0, np.nan]], lab[:1])


def test_gate_grows_with_unseen_time_not_frames():
    """The same 0.25 m move, hidden 1 s: found again at 1 Hz (1 frame) and at 30 Hz (30)."""
    lab = np.array([[50.0, 40.0, 20.0]])
    for rate in (1.0, 30.0):
        tr = ObjectTracker(TrackingParams(frame_rate_hz=rate))
        first = tr.update([[0.0, 0.0, 1.0]], lab)
        for _ in range(round(rate) - 1):
            tr.update(np.zeros((0, 3)), np.zeros((0, 3)))
        again = tr.update([[0.25, 0.0, 1.0]], lab)
        assert again.ids.tolist() == first.ids.tolist(), rate
    tr = ObjectTracker()  # beyond max_gate_m, however long it was unseen: another object
    tr.update([[0.0, 0.0, 1.0]], lab)
    assert tr.update([[0.9, 0.0, 1.0]], lab, time=5.0).new == (1,)


def test_times_must_increase():
    tr = ObjectTracker()
    tr.update(np.zeros((0, 3)), np.zeros((0, 3)), time=2.0)
    with pytest.raises(ValueError, match=r"frame 1: time 2\.000000 s is not after"):
        tr.update(np.zeros((0, 3)), np.zeros((0, 3)), time=2.0)


def test_a_carried_object_put_down_between_frames_keeps_its_identity():
    """At a low rate the hand takes the object away, puts it down 0.3 m on and withdraws, all
    between two frames; it is found on the hand's path, so it is the same object."""
    lab = np.array([[50.0, 40.0, 20.0]])
    tr = ObjectTracker(TrackingParams(frame_rate_hz=1.0, growth_m_per_s=0.0))
    nothing = np.zeros((0, 3))
    start = tr.update([[0.0, 0.0, 1.0]], lab, [[0.0, 0.05, 1.0]])  # hand at the object
    tr.update(nothing, nothing, [[0.15, 0.05, 1.0]])  # hidden, carried
    tr.update(nothing, nothing, [[0.30, 0.05, 1.0]])
    tr.update(nothing, nothing, [[0.30, 0.30, 0.6]])  # the hand withdrew, the object stayed
    found = tr.update([[0.30, 0.0, 1.0]], lab, [[0.30, 0.30, 0.6]])
    assert found.ids.tolist() == start.ids.tolist() and found.new == ()
