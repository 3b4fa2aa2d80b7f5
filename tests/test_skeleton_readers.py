"""Skeleton readers: round trips through the writers on generated files, bad input, and the real
NTU / UTKinect samples (skipped when ../shared/data is absent)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kg.synthetic.skeletons import make_skeleton_scene
from perception.body import body_model
from perception.readers import (
    read_msr_action3d,
    read_ntu_skeleton,
    read_skeleton_csv,
    read_skeleton_json,
    read_utkinect_joints,
    read_utkinect_labels,
    write_ntu_skeleton,
    write_skeleton_csv,
    write_skeleton_json,
)
from perception.readers.kinect_v1 import write_msr_action3d, write_utkinect_joints
from perception.skeleton_recording import ReidentifyParams, SkeletonFormatError, reidentify

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
NTU = DATA / "ntu-rgbd-skeleton-samples"
UTK = DATA / "utkinect-action3d-sample"


@pytest.fixture(scope="module")
def scene():
    return make_skeleton_scene(seed=5)


def _same(a, b, tol):
    ua, ub = np.isfinite(a.joints), np.isfinite(b.joints)
    assert np.array_equal(ua, ub)
    assert np.nanmax(np.abs(a.joints - b.joints)) <= tol
    assert np.array_equal(a.present, b.present)


# ---------------------------------------------------------------- NTU round trip and bad input


def test_ntu_round_trip(scene, tmp_path):
    rec = scene.recording()
    path = scene.write_ntu(tmp_path / "s.skeleton")
    back = read_ntu_skeleton(path)
    assert back.person_ids == rec.person_ids  # 64-bit IDs 4 apart stay distinct
    _same(rec, back, 1e-5)
    assert np.array_equal(back.state, rec.state)
    assert back.report.masked_untracked == rec.report.masked_untracked > 0
    assert back.report.masked_inferred == rec.report.masked_inferred > 0
    assert back.report.frames_skipped == 0
    assert np.allclose(back.times[:3], [0, 1 / 30, 2 / 30])
    assert any("no timestamps" in n for n in back.report.notes)
    # person 2 left the view [380, 440) and came back under the same ID: one column
    assert back.n_persons == 2 and not back.present[380:440, 1].any()
    assert back.present[440:, 1].all()


def test_ntu_accept_inferred(scene, tmp_path):
    path = scene.write_ntu(tmp_path / "s.skeleton")
    strict, lax = read_ntu_skeleton(path), read_ntu_skeleton(path, accept_inferred=True)
    inferred = strict.state == 1
    assert inferred.any()
    assert np.isnan(strict.joints[inferred]).all()
    assert np.isfinite(lax.joints[inferred]).all()
    assert np.isnan(lax.joints[strict.state == 0]).all()
    assert lax.report.masked_inferred == 0


def _corrupt(path: Path, line_no: int, new: str | None) -> Path:
    lines = path.read_text().split("\n")
    if new is None:
        del lines[line_no - 1]
    else:
        lines[line_no - 1] = new
    path.write_text("\n".join(lines))
    return path


def _small(tmp_path, scene, frames=6):
    rec = scene.recording()
    sub = rec.__class__(
        **{**rec.__dict__, "times": rec.times[:frames], "joints": rec.joints[:frames],
           "state": rec.state[:frames], "orientations": rec.orientations[:frames],
           "present": rec.present[:frames], "frame_numbers": rec.frame_numbers[:frames]}
    )  # fmt: skip
    return sub, write_ntu_skeleton(tmp_path / "small.skeleton", sub)


# line of frame f's body b joint j in the small file: 2 bodies per frame, 1 + 2*27 lines/frame
def _joint_line(f, b, j):
    return 2 + f * 55 + 1 + b * 27 + 2 + j


@pytest.mark.parametrize(
    "edit, reason",
    [
        ("0.1 0.2 abc 1 1 1 1 0 0 0 0 2", "non-numeric value 'abc'"),
        ("0.1 0.2 0.3 1 1 1 1 0 0 0 2", "joint line has 11 values"),
        ("0.1 0.2 0.3 1 1 1 1 0 0 0 0 7", "tracking state 7"),
    ],
)
def test_ntu_corrupt_joint_line_skips_one_frame(tmp_path, scene, edit, reason):
    sub, path = _small(tmp_path, scene)
    line = _joint_line(2, 1, 4)
    _corrupt(path, line, edit)
    rec = read_ntu_skeleton(path)
    assert rec.report.frames_skipped == 1
    skip = rec.report.skipped[0]
    assert (skip.line, skip.frame) == (line, 2) and reason in skip.reason
    assert skip.file == str(path)
    assert rec.n_frames == 6 and not rec.present[2].any()
    keep = np.r_[0:2, 3:6]
    assert np.allclose(rec.joints[keep], sub.joints[keep], atol=1e-5, equal_nan=True)
    with pytest.raises(SkeletonFormatError, match=f"line {line}, frame 2"):
        read_ntu_skeleton(path, strict=True)


def test_ntu_wrong_joint_count(tmp_path, scene):
    sub, path = _small(tmp_path, scene)
    _corrupt(path, _joint_line(1, 0, 24), None)  # drop a joint line ...
    _corrupt(path, _joint_line(1, 0, 0) - 1, "24")  # ... and say so in the header
    rec = read_ntu_skeleton(path)
    assert [s.frame for s in rec.report.skipped] == [1]
    assert "wrong joint count 24" in rec.report.skipped[0].reason
    assert rec.present[[0, 2, 3, 4, 5]].all()
    assert np.allclose(rec.joints[5], sub.joints[5], atol=1e-5, equal_nan=True)


def test_ntu_lost_line_resynchronises(tmp_path, scene):
    sub, path = _small(tmp_path, scene)
    _corrupt(path, _joint_line(1, 1, 3), None)  # a frame loses a line: its extent is unknown
    rec = read_ntu_skeleton(path)
    assert rec.report.frames_skipped >= 1 and rec.report.skipped[0].frame == 1
    assert any("resynchronised" in n for n in rec.report.notes)
    assert rec.present[0].all() and rec.present[3:].all()
    assert np.allclose(rec.joints[4], sub.joints[4], atol=1e-5, equal_nan=True)


def test_ntu_truncated(tmp_path, scene):
    _, path = _small(tmp_path, scene)
    text = path.read_text().split("\n")
    path.write_text("\n".join(text[: _joint_line(4, 0, 10)]))
    rec = read_ntu_skeleton(path)
    assert [s.frame for s in rec.report.skipped] == [4, 5]
    assert "truncated" in rec.report.skipped[0].reason
    assert rec.n_frames == 6 and rec.present[:4].all()


def test_ntu_nan_joint_is_masked_and_located(tmp_path, scene):
    _, path = _small(tmp_path, scene)
    line = _joint_line(3, 0, 11)
    _corrupt(path, line, "nan 0.2 inf 1 1 1 1 0 0 0 0 2")
    rec = read_ntu_skeleton(path)
    assert rec.report.frames_skipped == 0 and rec.report.masked_nonfinite == 1
    ex = rec.report.nonfinite_examples[0]
    assert (ex.line, ex.frame) == (line, 3) and "HandRight" in ex.reason
    assert np.isnan(rec.joints[3, 0, 11]).all() and rec.present[3, 0]


def test_ntu_bad_header(tmp_path):
    path = tmp_path / "bad.skeleton"
    path.write_text("many\n")
    with pytest.raises(SkeletonFormatError, match=r"bad.skeleton, line 1: expected the frame"):
        read_ntu_skeleton(path)


@pytest.mark.parametrize("ids", [("72057594037944734", "72057594037944738"), ("7", "11")])
def test_ntu_body_ids_are_exact_long_or_short(scene, tmp_path, ids):
    """17-digit IDs 4 apart (the parser keeps their text) and short ones (read from the
    body-info lines) are both the persons' identities, verbatim."""
    rec = scene.recording()
    rec = rec.__class__(**{**rec.__dict__, "person_ids": ids})
    back = read_ntu_skeleton(write_ntu_skeleton(tmp_path / "ids.skeleton", rec))
    assert back.person_ids == ids and back.report.frames_skipped == 0
    assert np.array_equal(back.present, rec.present)


def test_ntu_writer_needs_integer_ids(scene, tmp_path):
    rec = scene.recording()
    rec = rec.__class__(**{**rec.__dict__, "person_ids": ("a", "b")})
    with pytest.raises(ValueError, match="must be integers"):
        write_ntu_skeleton(tmp_path / "x.skeleton", rec)


# ---------------------------------------------------------------- identity


def test_reidentify_merges_new_body_id(scene):
    rec = scene.recording()
    n = rec.n_frames
    # person 2 comes back from frame 440 under a new ID: split its column in two
    split = rec.__class__(
        **{**rec.__dict__,
           "person_ids": rec.person_ids + ("999",),
           "joints": np.concatenate([rec.joints, rec.joints[:, 1:2]], 1),
           "state": np.concatenate([rec.state, rec.state[:, 1:2]], 1),
           "orientations": np.concatenate([rec.orientations, rec.orientations[:, 1:2]], 1),
           "present": np.concatenate([rec.present, np.zeros((n, 1), bool)], 1)}
    )  # fmt: skip
    split.present[440:, 2] = True
    split.present[440:, 1] = False
    merged, merges = reidentify(split, ReidentifyParams(max_gap_s=3.0))  # gap: 2.03 s
    assert merges == {"999": rec.person_ids[1]}
    assert merged.n_persons == 2 and np.array_equal(merged.present, rec.present)
    assert np.allclose(merged.joints, rec.joints, equal_nan=True)
    # gap above max_gap_s, or a position jump above max_distance_m: not merged
    assert reidentify(split)[1] == {}
    assert reidentify(split, ReidentifyParams(max_gap_s=3.0, max_distance_m=0.001))[1] == {}


# ---------------------------------------------------------------- Kinect v1 formats


def test_utkinect_round_trip_and_v1_mapping(scene, tmp_path):
    rec = scene.recording()
    rec = rec.__class__(**{**rec.__dict__, "frame_numbers": 100 + 2 * np.arange(rec.n_frames)})
    path = write_utkinect_joints(tmp_path / "joints_s01_e01.txt", rec, person=0)
    back = read_utkinect_joints(path)
    m = body_model()
    v1 = m.v1_index_array()
    rows = np.flatnonzero(rec.present[:, 0])
    # every second frame number: the gaps are frames without the person
    assert back.n_frames == 2 * (rows[-1] - rows[0]) + 1
    assert np.allclose(back.joints[::2, 0][:, v1], rec.joints[rows, 0][:, v1], atol=1e-6,
                       equal_nan=True)  # fmt: skip
    assert not back.present[1::2].any()
    assert set(back.missing_joints) == {m.joint_names[i] for i in m.v2_without_v1}
    assert np.isnan(back.joints[:, :, list(m.v2_without_v1)]).all()
    assert back.report.masked_untracked == 0  # absent joints are not "untracked" samples
    assert back.times[0] == pytest.approx(100 / 30)


def test_utkinect_bad_input(tmp_path):
    good = " ".join(["0.5"] * 60)
    path = tmp_path / "joints_s02_e01.txt"
    path.write_text(f"10 {good}\n12 {good}\n12 {good}\n13 {good} 1\n14 {good}\n")
    rec = read_utkinect_joints(path)
    reasons = [(s.line, s.reason) for s in rec.report.skipped]
    assert reasons[0][0] == 3 and "repeated (first at line 2)" in reasons[0][1]
    assert reasons[1][0] == 4 and "expected 61 values" in reasons[1][1]
    assert rec.present[:, 0].tolist() == [True, False, True, False, True]
    with pytest.raises(SkeletonFormatError, match="line 3: frame number 12 repeated"):
        read_utkinect_joints(path, on_duplicate="error")
    path.write_text(f"10 {good}\n9 {good}\n")
    with pytest.raises(SkeletonFormatError, match="line 2: frame number 9 comes after 10"):
        read_utkinect_joints(path)


def test_utkinect_labels(tmp_path):
    p = tmp_path / "actionLabel.txt"
    p.write_text("s01_e01\nwalk: 252 390\nstandUp: 704 752 \ns01_e02\npush: 5 9\n")
    labels = read_utkinect_labels(p)
    assert [(a.action, a.first_frame, a.last_frame) for a in labels["s01_e01"]] == [
        ("walk", 252, 390), ("standUp", 704, 752)
    ]  # fmt: skip
    p.write_text("s01_e01\nwalk: 390 252\n")
    with pytest.raises(SkeletonFormatError, match="line 2: first frame after last"):
        read_utkinect_labels(p)


def test_msr_round_trip_and_bad_input(scene, tmp_path):
    rec = scene.recording()
    path = write_msr_action3d(tmp_path / "a01_s01_e01_skeleton3D.txt", rec, person=0)
    back = read_msr_action3d(path, frame_rate=30.0, min_confidence=0.5)
    v1 = body_model().v1_index_array()
    assert np.allclose(back.joints[:, 0][:, v1], rec.joints[:, 0][:, v1], atol=1e-6,
                       equal_nan=True)  # fmt: skip
    mirrored = read_msr_action3d(path, frame_rate=30.0, mirror=True, min_confidence=0.5)
    hl, hr = body_model().joint_index("HandLeft"), body_model().joint_index("HandRight")
    assert np.allclose(mirrored.joints[:, 0, hl], back.joints[:, 0, hr], equal_nan=True)
    lines = path.read_text().split("\n")
    lines[25] = "1 2 x 1"
    (tmp_path / "a01_s01_e02_skeleton3D.txt").write_text("\n".join(lines[:-11]))
    bad = read_msr_action3d(tmp_path / "a01_s01_e02_skeleton3D.txt")
    assert (bad.report.skipped[0].line, bad.report.skipped[0].frame) == (26, 1)
    assert "truncated" in bad.report.skipped[-1].reason
    assert bad.present[0, 0] and not bad.present[1, 0] and bad.present[2, 0]
    with pytest.raises(SkeletonFormatError, match="screen-coordinate release"):
        read_msr_action3d(tmp_path / "a01_s01_e01_skeleton.txt")


# ---------------------------------------------------------------- own CSV / JSON format


def test_csv_and_json_round_trip(scene, tmp_path):
    rec = scene.recording()
    for write, read, name in ((write_skeleton_csv, read_skeleton_csv, "s.csv"),
                              (write_skeleton_json, read_skeleton_json, "s.json")):  # fmt: skip
        back = read(write(tmp_path / name, rec), frame_rate=30.0)
        _same(rec, back, 1e-12)
        assert np.array_equal(back.state, rec.state)
        assert back.person_ids == rec.person_ids


def test_csv_frame_rate_inferred(scene, tmp_path):
    back = read_skeleton_csv(write_skeleton_csv(tmp_path / "s.csv", scene.recording()))
    assert back.frame_rate == pytest.approx(30.0)


HEADER = "time_s,person,joint,x,y,z,state\n"


@pytest.mark.parametrize(
    "body, match",
    [
        ("0,1,HandRight,0,0,1,2\n0,1,Tail,0,0,1,2\n", "line 3: unknown joint 'Tail'"),
        ("0.1,1,HandRight,0,0,1,2\n0.0,1,HandLeft,0,0,1,2\n", "line 3: time 0.0 s goes back"),
        ("0,1,HandRight,nan,0,1,2\n", "line 2: x is 'nan'"),
        ("0,1,HandRight,0,0,1,5\n", "line 2: state '5'"),
        ("0,1,HandRight,0,,1,2\n", "line 2: y is empty"),
        ("0,1,HandRight,0,0,1,2\n0,1,HandRight,0,0,1,2\n", "line 3: joint HandRight"),
    ],
)
def test_csv_bad_input(tmp_path, body, match):
    p = tmp_path / "bad.csv"
    p.write_text(HEADER + body)
    with pytest.raises(SkeletonFormatError, match=match):
        read_skeleton_csv(p, frame_rate=30.0)


def test_csv_missing_columns(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("time_s,person,joint,x,y\n0,1,HandRight,0,0\n")
    with pytest.raises(SkeletonFormatError, match=r"line 1: missing columns \['z', 'state'\]"):
        read_skeleton_csv(p)


def test_json_bad_input(tmp_path):
    p = tmp_path / "bad.json"
    joint = '{"Tail": {"xyz": [0, 0, 1], "state": 2}}'
    p.write_text(
        '{"format": "scenekg-skeleton", "frames": [{"time_s": 0, "bodies": '
        f'[{{"person": "1", "joints": {joint}}}]}}]}}'
    )
    with pytest.raises(SkeletonFormatError, match=r"frames\[0\].bodies\[0\].joints.Tail"):
        read_skeleton_json(p, frame_rate=30.0)


# ---------------------------------------------------------------- real samples


def _need(folder: Path) -> None:
    if not folder.is_dir():
        pytest.skip(reason=f"{folder} not present (research-licence data, not shipped)")


NTU_COUNTS = {
    "S001C001P001R001A011": (82, 1), "S001C003P008R002A058": (70, 2),
    "S002C001P003R001A003": (100, 1), "S003C001P015R001A034": (71, 1),
    "S004C002P003R001A017": (124, 1),
}  # fmt: skip


@pytest.mark.parametrize("stem", sorted(NTU_COUNTS))
def test_real_ntu_samples(stem):
    _need(NTU)
    rec = read_ntu_skeleton(NTU / f"{stem}.skeleton")
    frames, bodies = NTU_COUNTS[stem]
    assert (rec.n_frames, rec.n_persons) == (frames, bodies)
    assert rec.report.frames_skipped == 0 and rec.present.all()
    z = rec.joints[..., 2]
    assert np.nanmin(z) > 2.0 and np.nanmax(z) < 4.5  # SOURCE.md: 2.3-4.1 m
    head, foot = body_model().joint_index("Head"), body_model().joint_index("FootLeft")
    assert np.nanmean(rec.joints[:, :, head, 1]) > np.nanmean(rec.joints[:, :, foot, 1])
    if bodies == 2:
        assert rec.person_ids == ("72057594037944738", "72057594037944734")


def test_real_utkinect_sample():
    _need(UTK)
    rec = read_utkinect_joints(
        UTK / "joints_s01_e01.txt", labels_path=UTK / "actionLabel_s01_e01_excerpt.txt"
    )
    # SOURCE.md: 560 rows, frame numbers 190..2290, 15 repeated
    assert rec.frame_numbers[0] == 190 and rec.frame_numbers[-1] == 2290
    assert int(rec.present.sum()) == 560 - 15 and rec.report.frames_skipped == 15
    assert all("repeated" in s.reason for s in rec.report.skipped)
    actions = rec.metadata["actions"]
    assert len(actions) == 10 and actions[3].action == "pickUp"
    assert (actions[3].first_frame, actions[3].last_frame) == (822, 954)
    head, foot = body_model().joint_index("Head"), body_model().joint_index("FootRight")
    assert np.nanmean(rec.joints[:, 0, head, 1]) > np.nanmean(rec.joints[:, 0, foot, 1])
    assert math.isclose(rec.times[0], 190 / 30)
