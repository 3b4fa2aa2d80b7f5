"""Tabletop segmentation on seeded synthetic frames with per-point ground truth."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kg.synthetic.tabletop import (
    DEFAULT_COLOURS,
    LABEL_TABLE,
    default_camera,
    random_scene,
    render_frame,
)
from perception.pointcloud_io import UnitsError
from perception.tabletop.colour import ColourPrototypes, rgb_to_lab
from perception.tabletop.evaluation import match_objects, summarise
from perception.tabletop.segmentation import LABEL_TABLE as SEG_TABLE
from perception.tabletop.segmentation import dbscan, segment_frame


@pytest.fixture(scope="module")
def frames():
    out = []
    for seed in range(3):
        table, objects = random_scene(seed, 5)
        out.append(render_frame(default_camera(), table, objects, rng=seed))
    return out


@pytest.mark.parametrize("use_gravity", [True, False])
def test_per_object_precision_recall(frames, use_gravity):
    matches = []
    for fr in frames:
        g = fr.gravity_camera if use_gravity else None
        seg = segment_frame(fr.xyz, fr.rgb, gravity=g, source="synthetic")
        assert seg.status == "ok"
        matches.append(match_objects(seg.point_labels, fr.label))
    s = summarise(matches)
    # measured: 15/15 objects matched, precision = recall = 1.0, mean IoU 0.93
    assert s.n_true == 15
    assert s.precision >= 0.9 and s.recall >= 0.9
    assert s.mean_matched_iou >= 0.85


def test_map_frame_input_gives_the_same_objects(frames):
    fr = frames[0]
    pose = fr.camera_to_world
    world = fr.xyz.astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]
    seg_cam = segment_frame(fr.xyz, fr.rgb, gravity=fr.gravity_camera)
    seg_map = segment_frame(world, fr.rgb, gravity=(0, 0, -1), viewpoint=pose[:3, 3])
    assert len(seg_map.objects) == len(seg_cam.objects) == 5
    assert match_objects(seg_map.point_labels, fr.label).n_matched == 5
    # the table normal in the map frame is up
    assert seg_map.plane.normal[2] > 0.99
    # boxes lie on the table (top at 0.75 m), the bottoms within 3 cm of it
    assert np.all(np.abs(seg_map.objects.box_min[:, 2] - 0.75) < 0.03)


def test_table_points_are_labelled(frames):
    fr = frames[1]
    seg = segment_frame(fr.xyz, fr.rgb, gravity=fr.gravity_camera)
    table_pred = seg.point_labels == SEG_TABLE
    precision = (fr.label[table_pred] == LABEL_TABLE).mean()
    pose = fr.camera_to_world
    z_world = fr.xyz.astype(np.float64) @ pose[2, :3] + pose[2, 3]
    top = (fr.label == LABEL_TABLE) & (z_world > 0.74)  # the top, not the table's sides
    recall = table_pred[top].mean()
    assert precision > 0.98 and recall > 0.95


def test_colour_prototypes_name_the_objects(frames, tmp_path):
    cfg = tmp_path / "colours.json"
    cfg.write_text(json.dumps({"max_delta_e": 30, "prototypes": DEFAULT_COLOURS}))
    protos = ColourPrototypes.from_file(cfg)
    right = total = 0
    for fr in frames:
        seg = segment_frame(fr.xyz, fr.rgb, gravity=fr.gravity_camera, prototypes=protos)
        m = match_objects(seg.point_labels, fr.label)
        for t, p in m.pairs:
            total += 1
            right += seg.objects.names[p] == fr.object_names[t]
    assert total == 15 and right == total
    # far from every prototype → "object"
    names, _ = protos.label(rgb_to_lab(np.array([[255, 0, 255]], np.uint8)))
    assert names == ("object",)


def test_toml_config_and_bad_config(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text('max_delta_e = 12\n[prototypes]\nbread = "#c8965a"\ncup = {lab = [40, 10, -50]}\n')
    protos = ColourPrototypes.from_file(p)
    assert protos.names == ("bread", "cup") and protos.max_delta_e == 12
    p.write_text("[prototypes]\nbread = [300, 0, 0]\n")
    with pytest.raises(ValueError, match="bread"):
        ColourPrototypes.from_file(p)


def test_no_table_gives_a_warning_and_no_objects():
    rng = np.random.default_rng(0)
    blob = rng.normal([0, 0, 1.5], 0.3, (20000, 3)).astype(np.float32)  # no plane anywhere
    seg = segment_frame(blob, source="blob.pcd#3")
    assert seg.status == "no_table" and len(seg.objects) == 0
    assert "blob.pcd#3" in seg.warnings[0] and "no table" in seg.warnings[0]
    # an empty floor, with gravity: the floor is the support and nothing stands on it
    fr = render_frame(default_camera(), None, [], rng=0)
    seg = segment_frame(fr.xyz, fr.rgb, gravity=fr.gravity_camera)
    assert len(seg.objects) == 0


def test_empty_and_millimetre_frames(frames):
    seg = segment_frame(np.full((100, 3), np.nan), source="nan-frame")
    assert seg.status == "empty" and "nan-frame" in seg.warnings[0]
    with pytest.raises(UnitsError, match="millimetres"):
        segment_frame(frames[0].xyz * 1000, source="mm-frame")
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        segment_frame(np.zeros((10, 2)))


def test_dbscan_matches_sklearn():
    from sklearn.cluster import DBSCAN

    rng = np.random.default_rng(1)
    pts = np.concatenate([rng.normal(c, 0.05, (200, 3)) for c in ([0, 0, 0], [1, 0, 0], [0, 1, 1])])
    pts = np.concatenate([pts, rng.uniform(-1, 2, (50, 3))])
    ours = dbscan(pts, 0.08, 5)
    ref = DBSCAN(eps=0.08, min_samples=5).fit_predict(pts)
    core = DBSCAN(eps=0.08, min_samples=5).fit(pts).core_sample_indices_
    # same noise set and the same partition of the core points
    np.testing.assert_array_equal(ours < 0, ref < 0)
    pairs = set(zip(ours[core], ref[core], strict=True))
    assert len(pairs) == len(set(ref[core])) == len(set(ours[core]))


def test_a_previous_table_plane_is_kept_while_it_fits(frames):
    fr = frames[0]
    first = segment_frame(fr.xyz, fr.rgb, gravity=fr.gravity_camera)
    again = segment_frame(fr.xyz, fr.rgb, gravity=fr.gravity_camera, previous_plane=first.plane)
    assert again.plane is first.plane  # no new search
    np.testing.assert_array_equal(again.point_labels, first.point_labels)
    # the camera moved 10 cm along its view axis: the old plane no longer fits, a new one is found
    moved = fr.xyz + np.float32([0.0, 0.0, 0.10])
    seg = segment_frame(moved, fr.rgb, gravity=fr.gravity_camera, previous_plane=first.plane)
    assert seg.plane is not first.plane
    assert match_objects(seg.point_labels, fr.label).n_matched == 5


def test_inside_hull_agrees_with_every_edge_test():
    """The sector shortcut gives what testing every edge of the grown hull gives, for random
    convex polygons in either vertex order, margins from 0 to 0.5 m, points on vertices and
    edges included."""
    from scipy.spatial import ConvexHull

    from perception.tabletop.segmentation import _inside_hull

    rng = np.random.default_rng(0)
    for trial in range(200):
        pts = rng.normal(size=(rng.integers(3, 300), 2)) * rng.uniform(0.1, 2, 2)
        hull = pts[ConvexHull(pts).vertices]
        hull = hull[::-1] if trial % 2 else np.roll(hull, 3, axis=0)
        uv = np.vstack([rng.normal(size=(2000, 2)) * 2, hull, (hull + np.roll(hull, 1, 0)) / 2])
        uv = uv.astype(np.float32)
        margin = float(rng.choice([0.0, 0.01, 0.1, 0.5]))
        eq = ConvexHull(hull).equations
        every_edge = (uv @ eq[:, :2].T + eq[:, 2] <= margin).all(axis=1)
        np.testing.assert_array_equal(_inside_hull(uv, hull, margin), every_edge)
