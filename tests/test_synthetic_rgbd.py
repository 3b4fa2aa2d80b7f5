"""Synthetic RGB-D recordings (kg/synthetic/rgbd.py): folder format, frames, clouds,
occlusion, colours and determinism, checked against the generator's ground truth."""

from __future__ import annotations

import json
import re
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from kg.synthetic.rgbd import (
    CLASS_OF_KIND,
    SyntheticRecordingError,
    arm_spheres_map,
    decode_labels,
    encode_labels,
    kinect_to_map,
    write_synthetic_recording,
)
from kg.synthetic.tabletop import LABEL_FLOOR, LABEL_NONE, LABEL_OCCLUDER, LABEL_TABLE
from perception.pointcloud_io import read_point_cloud
from perception.readers.ntu_skeleton import read_ntu_skeleton
from perception.recording_manifest import read_manifest
from perception.tabletop.colour import ColourPrototypes, rgb_to_lab
from perception.tabletop.evaluation import match_objects
from perception.tabletop.segmentation import segment_frame

ONTOLOGY = Path(__file__).resolve().parents[1] / "ontology" / "activities.ttl"
#: Clouds per second in the module fixture: every 15th skeleton frame (40 clouds in 20 s).
TEST_CLOUD_RATE_HZ = 2.0
#: A labelled object point may lie this far outside its true box (m): depth noise at ~1 m
#: (σ ≈ 1.6 mm) along the ray, with margin.
BOX_MARGIN_M = 0.015


@pytest.fixture(scope="module")
def rec(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rgbd") / "scripted"
    truth = write_synthetic_recording(folder, seed=11, cloud_rate_hz=TEST_CLOUD_RATE_HZ)
    return truth, read_manifest(truth.manifest)


def _cloud_in_map(recording, truth, c):
    cloud = read_point_cloud(truth.cloud_files[c])
    chain = recording.transforms()
    t = np.array([truth.cloud_times[c]])
    xyz, valid = chain.transform_points(cloud.xyz[None], t, source="head_camera")
    assert valid.all()
    return cloud, xyz[0], decode_labels(cloud.label)


def test_folder_passes_the_manifest_reader(rec):
    truth, recording = rec
    assert recording.episode_id == truth.episode_id == "synthetic-rgbd-scripted-11"
    assert recording.skeletons.format == "ntu" and recording.skeletons.frame == "kinect"
    assert recording.clouds.frame == "head_camera"
    assert recording.clouds.mount.parent == "base_link"
    assert recording.clouds.colours == (truth.folder / "colours.toml").resolve()
    assert recording.poses.parent == "map" and recording.poses.child == "base_link"
    # 30 Hz poses over the whole recording; clouds on the skeleton clock, every 15th frame
    np.testing.assert_allclose(recording.poses.times, np.arange(600) / 30.0, atol=1e-6)
    assert len(recording.clouds.files) == len(truth.cloud_files) == 40
    np.testing.assert_allclose(recording.clouds.times, truth.cloud_frames / 30.0, atol=1e-6)
    np.testing.assert_array_equal(truth.cloud_frames, np.arange(0, 600, 15))
    assert [p.name for p in recording.clouds.files] == [p.name for p in truth.cloud_files]


def test_skeleton_file_columns_are_the_truth_persons(rec):
    truth, recording = rec
    sk = read_ntu_skeleton(recording.skeletons.file)
    assert sk.n_frames == truth.n_frames == 600
    doc = json.loads((truth.folder / "truth.json").read_text())
    # person column k of the reader (the trace's person_{k+1}) is the truth's person k
    assert list(sk.person_ids) == [p["body_id"] for p in doc["persons"]]
    assert [p["person_name"] for p in doc["persons"]] == ["person_1", "person_2"]
    first = doc["interactions"][0]
    assert first == {
        "type": "reach", "person": 0, "person_name": "person_1", "body_id": sk.person_ids[0],
        "object": "bread_1", "prototype": "bread", "class": "BreadSlice", "begin_frame": 30,
        "end_frame": 60, "begin_s": 1.0, "end_s": 2.0, "recipient": None,
        "recipient_name": None,
    }  # fmt: skip
    passes = [i for i in doc["interactions"] if i["type"] == "pass_over"]
    assert passes and passes[0]["recipient_name"] == "person_2"
    assert len(doc["interactions"]) == len(truth.interactions) == 11


def test_kinect_mount_puts_scene_geometry_where_the_truth_says(rec):
    truth, recording = rec
    chain = recording.transforms()
    sk = truth.scene
    f = truth.cloud_frames
    centres, valid = chain.transform_points(sk.object_centres[f], f / 30.0, source="kinect")
    assert valid.all()
    np.testing.assert_allclose(centres, truth.object_centres_map, atol=1e-9)
    np.testing.assert_allclose(centres, kinect_to_map(sk.object_centres[f]), atol=1e-9)
    # the Kinect's floor (y = -1) is the map floor; the table top is 0.90 m high, ahead (+x)
    floor, _ = chain.transform_points(np.array([[[0.3, -1.0, 2.0]]]), [0.0], source="kinect")
    np.testing.assert_allclose(floor[0, 0], [2.0, 0.3, 0.0], atol=1e-12)
    assert truth.table["top_z"] == pytest.approx(0.90)
    assert truth.table["centre_map"][0] == pytest.approx(2.6)
    # objects rest on the table top at frame 0 (map half sizes permuted: hz is the height)
    bottoms = truth.object_centres_map[0, :, 2] - truth.object_half_sizes_map[:, 2]
    np.testing.assert_allclose(bottoms, 0.90, atol=1e-9)


def test_trajectory_moves_the_camera_and_the_clouds_follow(rec):
    truth, recording = rec
    chain = recording.transforms()
    r, t, _ = chain.lookup("map", "head_camera", truth.cloud_times)
    np.testing.assert_allclose(r, truth.camera_to_map[:, :3, :3], atol=1e-9)
    np.testing.assert_allclose(t, truth.camera_to_map[:, :3, 3], atol=1e-9)
    assert np.ptp(t[:, 1]) > 0.05  # the robot sways sideways …
    yaw = np.degrees(np.arctan2(r[:, 1, 2], r[:, 0, 2]))  # … and turns (optical axis heading)
    assert np.ptp(yaw) > 5.0
    assert t[0, 2] == pytest.approx(1.4)
    # every labelled object point, placed in the map through poses + mount, lies in its box
    for c in (0, 4, 12, 20, 33):
        _, xyz, lab = _cloud_in_map(recording, truth, c)
        for k in range(len(truth.objects)):
            pts = xyz[lab == k]
            assert len(pts) > 100
            lo = truth.object_centres_map[c, k] - truth.object_half_sizes_map[k] - BOX_MARGIN_M
            hi = truth.object_centres_map[c, k] + truth.object_half_sizes_map[k] + BOX_MARGIN_M
            inside = ((pts >= lo) & (pts <= hi)).all(axis=1)
            assert inside.mean() > 0.995, (c, k, inside.mean())
        table = xyz[lab == LABEL_TABLE]
        top = table[np.abs(table[:, 2] - truth.table["top_z"]) < 0.03]
        assert len(top) > 0.5 * len(table)  # most table points are on its top …
        assert np.median(top[:, 2]) == pytest.approx(truth.table["top_z"], abs=0.003)
        floor = xyz[lab == LABEL_FLOOR]
        assert np.abs(np.median(floor[:, 2])) < 0.005  # … and the floor is at z = 0


def test_labels_round_trip_and_follow_the_mosd_object_scheme():
    from perception.tabletop.evaluation import mosd_objects

    lab = np.array([LABEL_NONE, LABEL_TABLE, LABEL_FLOOR, LABEL_OCCLUDER, 0, 1, 2, 7])
    enc = encode_labels(lab)
    np.testing.assert_array_equal(enc, [0, 1, 2, 3, 20, 30, 40, 90])
    np.testing.assert_array_equal(decode_labels(enc), lab)
    np.testing.assert_array_equal(mosd_objects(enc), [-1, -1, -1, -1, 0, 1, 2, 7])


#: An object with fewer rendered points may be hidden by another object (the cup stands in
#: front of the knife after the knife is put down), and is not required to be found.
MIN_VISIBLE_POINTS = 300
#: Measured per-object recall over every hand-free object of all 40 clouds (seed 11, 320 × 240):
#: bread 1.0, cup 1.0, knife 0.97 (the one miss: 205 points, behind the cup).
MIN_HAND_FREE_RECALL = 0.85
#: Share of the clustered points that are true object points (measured ≥ 0.99).
MIN_CLUSTER_PURITY = 0.97


def test_segmentation_finds_the_objects_no_hand_hides_and_names_them(rec):
    truth, recording = rec
    protos = ColourPrototypes.from_file(recording.clouds.colours)
    sk = truth.scene
    hand_free = truth.hidden_points == 0  # (clouds, objects)
    sample = np.arange(0, len(truth.cloud_files), 4)  # 10 clouds over the whole script
    assert hand_free[sample].sum() >= 20 and not hand_free[sample].all()
    found = np.zeros_like(hand_free)
    n_named = names_ok = 0
    for c in sample:
        cloud, xyz, lab = _cloud_in_map(recording, truth, c)
        f = truth.cloud_frames[c]
        # the hands a skeleton tracker reports, excluded as the pipeline does
        arms = arm_spheres_map(kinect_to_map(sk.truth_joints[f][None]), sk.sensor.present[f][None])
        arms = arms.reshape(-1, 4)
        seg = segment_frame(
            xyz,
            cloud.rgb,
            gravity=np.array([0.0, 0.0, -1.0]),
            viewpoint=truth.camera_to_map[c, :3, 3],
            exclude_spheres=arms[np.isfinite(arms).all(axis=1)],
            prototypes=protos,
            source=str(truth.cloud_files[c]),
        )
        assert seg.status == "ok"
        assert seg.plane.normal[2] > 0.99
        assert seg.plane.origin[2] == pytest.approx(truth.table["top_z"], abs=0.01)
        m = match_objects(seg.point_labels, lab)
        assert m.n_true == 3
        # hands excluded: the clusters are object points, not hand or table
        assert (lab[seg.point_labels >= 0] >= 0).mean() > MIN_CLUSTER_PURITY
        if hand_free[c].all():
            assert m.precision == 1.0
        for true_k, pred_k in m.pairs:
            found[c, true_k] = True
            n_named += 1
            names_ok += seg.objects.names[pred_k] == truth.objects[true_k]["prototype"]
    free = hand_free[sample]
    recall = found[sample].sum(axis=0, where=free) / free.sum(axis=0)
    assert (recall >= MIN_HAND_FREE_RECALL).all(), recall
    well_seen = free & (truth.visible_points[sample] >= MIN_VISIBLE_POINTS)
    assert found[sample][well_seen].all()  # every hand-free, well-seen object is found
    assert n_named == found.sum() and names_ok == n_named  # … and named by its colour


def test_a_grasping_hand_hides_the_object(rec):
    truth, _ = rec
    names = truth.object_names
    grasps = [i for i in truth.interactions if i["type"] == "pick_up"]
    assert {g["object"] for g in grasps} == set(names)
    for g in grasps:
        k = names.index(g["object"])
        # the cloud from just before the grasp to the end of the pick-up where the hand hides
        # most of the object; the object is still (nearly) where it stood at frame 0
        window = np.flatnonzero(
            (truth.cloud_frames >= g["begin_frame"] - 15) & (truth.cloud_frames < g["end_frame"])
        )
        c = int(window[np.argmax(truth.hidden_points[window, k])])
        moved = truth.object_centres_map[c, k] - truth.object_centres_map[0, k]
        assert np.linalg.norm(moved) < 0.02
        assert truth.hidden_points[c, k] > 50
        assert truth.hand_gap_m[c] < 0.0  # the hand touches the object's box
        assert truth.visible_points[c, k] < 0.85 * truth.visible_points[0, k]
        # the same, from the files: fewer object points, and hand points, in the grasp cloud
        before = decode_labels(read_point_cloud(truth.cloud_files[0]).label)
        during = decode_labels(read_point_cloud(truth.cloud_files[c]).label)
        assert (during == k).sum() == truth.visible_points[c, k]
        assert (during == k).sum() < 0.85 * (before == k).sum()
        assert (during == LABEL_OCCLUDER).sum() > (before == LABEL_OCCLUDER).sum()


def test_colour_config_loads_and_names_objects_from_rendered_colours(rec):
    truth, recording = rec
    config = tomllib.loads(recording.clouds.colours.read_text())
    protos = ColourPrototypes.from_file(recording.clouds.colours)
    assert set(protos.names) == {"bread", "cup", "knife"}
    ttl = ONTOLOGY.read_text(encoding="utf-8")
    for name, entry in config["prototypes"].items():
        assert entry["class"] == CLASS_OF_KIND[name]
        assert re.search(rf"^act:{entry['class']} a owl:Class", ttl, re.M), entry["class"]
    # the median colour of each object's ground-truth points, in every cloud, takes its name
    for c in range(0, len(truth.cloud_files), 3):
        cloud = read_point_cloud(truth.cloud_files[c])
        lab = decode_labels(cloud.label)
        for k, obj in enumerate(truth.objects):
            rgb = cloud.rgb[lab == k]
            if len(rgb) < 50:
                continue
            name, dist = protos.label(np.median(rgb_to_lab(rgb), axis=0)[None])
            assert name[0] == obj["prototype"], (c, obj["name"], dist)


def test_truth_json_matches_memory(rec):
    truth, _ = rec
    doc = json.loads((truth.folder / "truth.json").read_text())
    assert doc["seed"] == 11 and doc["n_frames"] == 600 and doc["duration_s"] == 20.0
    assert doc["intrinsics"] == {
        "width": 320, "height": 240, "fx": 262.5, "fy": 262.5, "cx": 159.5, "cy": 119.5,
    }  # fmt: skip
    assert len(doc["clouds"]) == len(truth.cloud_files)
    c = doc["clouds"][4]
    assert c["frame"] == 60 and c["file"] == "clouds/cloud_00060.pcd"
    np.testing.assert_allclose(c["object_centres_map"], truth.object_centres_map[4], atol=1e-5)
    assert c["visible_points"] == truth.visible_points[4].tolist()
    assert [o["class"] for o in doc["objects"]] == ["BreadSlice", "Cup", "Knife"]
    assert doc["table"]["half_size_map"] == pytest.approx([0.4, 0.6, 0.0125])


def test_same_seed_same_files_other_seed_other_noise(rec, tmp_path):
    truth, _ = rec
    again = write_synthetic_recording(tmp_path / "again", seed=11, cloud_rate_hz=0.25)
    other = write_synthetic_recording(tmp_path / "other", seed=12, cloud_rate_hz=0.25)
    np.testing.assert_array_equal(again.cloud_frames, [0, 120, 240, 360, 480])
    for name in ("skeletons.skeleton", "poses.txt", "colours.toml"):
        assert (again.folder / name).read_bytes() == (truth.folder / name).read_bytes()
    for path in again.cloud_files:  # a cloud depends on (seed, frame) only
        assert path.read_bytes() == (truth.folder / "clouds" / path.name).read_bytes()
    assert (other.folder / "skeletons.skeleton").read_bytes() != (
        truth.folder / "skeletons.skeleton"
    ).read_bytes()
    a = read_point_cloud(again.cloud_files[1]).xyz
    b = read_point_cloud(other.cloud_files[1]).xyz
    near = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1) & (a[:, 2] < 2.0)
    diff = np.abs(a[near, 2] - b[near, 2])  # same scene, other depth noise (σ < 5 mm at 2 m)
    assert 0 < np.median(diff) < 0.005 and diff.max() < 0.05
    np.testing.assert_array_equal(again.visible_points[0] > 0, other.visible_points[0] > 0)


def test_long_recording_without_clouds_is_fast(tmp_path):
    start = time.perf_counter()
    truth = write_synthetic_recording(
        tmp_path / "long", scene="long", duration_s=120.0, n_persons=6, with_clouds=False
    )
    elapsed = time.perf_counter() - start
    recording = read_manifest(truth.manifest)
    assert recording.clouds is None and not (tmp_path / "long" / "clouds.txt").exists()
    assert truth.n_frames == 3600 and len(recording.poses.times) == 3600
    assert len(truth.scene.sensor.person_ids) == 6
    assert {i["person_name"] for i in truth.interactions} == {f"person_{k}" for k in range(1, 7)}
    # measured ~1.5 s on the shared 2-core machine (skeleton generation and NTU writing)
    assert elapsed < 15.0


def test_long_recording_with_clouds(tmp_path):
    truth = write_synthetic_recording(
        tmp_path / "long", scene="long", duration_s=8.0, n_persons=6, cloud_rate_hz=1.0, seed=4
    )
    recording = read_manifest(truth.manifest)
    assert len(recording.clouds.files) == 8
    assert truth.object_names == ("bread_1", "cup_2", "knife_3", "bread_4", "cup_5", "knife_6")
    protos = ColourPrototypes.from_file(recording.clouds.colours)
    assert set(protos.names) == {"bread", "cup", "knife"}
    # every object is on the table and seen in the first cloud
    assert (truth.visible_points[0] > 50).all()
    chain = recording.transforms()
    f = truth.cloud_frames
    centres, _ = chain.transform_points(truth.scene.object_centres[f], f / 30.0, source="kinect")
    np.testing.assert_allclose(centres, truth.object_centres_map, atol=1e-9)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"scene": "kitchen"}, "use 'scripted' or 'long'"),
        ({"cloud_rate_hz": 0.0}, "cloud_rate_hz"),
        ({"cloud_rate_hz": 60.0}, "cloud_rate_hz"),
        ({"duration_s": 10.0}, "scene='long'"),
        ({"resolution": (4, 3)}, "resolution"),
        ({"encoding": "ascii"}, "encoding 'ascii'"),
    ],
)
def test_bad_arguments_are_refused(tmp_path, kwargs, message):
    with pytest.raises(SyntheticRecordingError, match=re.escape(message)):
        write_synthetic_recording(tmp_path / "bad", with_clouds=False, **kwargs)
