"""The floor-plan pipeline (issue #6): input checks, each stage, and accuracy on seeded scans."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import box

from kg.synthetic.scan import l_shaped_layout, make_building_scan, write_scan
from perception.floorplan.cloud_input import (
    CloudError,
    CloudUnitsError,
    drop_nonfinite,
    load_cloud,
    voxel_downsample,
)
from perception.floorplan.evaluation import evaluate
from perception.floorplan.occupancy import OccupancyGrid, occupancy_to_points
from perception.floorplan.params import FloorPlanParams
from perception.floorplan.pipeline import extract_floor_plan
from perception.floorplan.rooms import classify, close_gaps, equivalent_rectangle
from perception.floorplan.wall_clusters import mean_axis, orientation_clusters

RNG = np.random.default_rng(6)


def plane(origin, u, v, density: float = 900.0) -> np.ndarray:
    """Uniform random points on the parallelogram origin + s u + t v (s, t in [0, 1])."""
    u, v = np.asarray(u, float), np.asarray(v, float)
    area = np.linalg.norm(np.cross(u, v))
    st = RNG.random((int(area * density), 2))
    return np.asarray(origin, float) + st[:, :1] * u + st[:, 1:] * v


def box_room(x0=0.0, y0=0.0, x1=4.0, y1=3.0, height=2.6) -> np.ndarray:
    """A closed rectangular room seen from inside: floor, ceiling and four wall faces."""
    w, d = x1 - x0, y1 - y0
    parts = [
        plane((x0, y0, 0), (w, 0, 0), (0, d, 0)),
        plane((x0, y0, height), (w, 0, 0), (0, d, 0)),
        plane((x0, y0, 0), (w, 0, 0), (0, 0, height)),
        plane((x0, y1, 0), (w, 0, 0), (0, 0, height)),
        plane((x0, y0, 0), (0, d, 0), (0, 0, height)),
        plane((x1, y0, 0), (0, d, 0), (0, 0, height)),
    ]
    return np.concatenate(parts) + RNG.normal(0, 0.005, (sum(len(p) for p in parts), 3))


# --- input --------------------------------------------------------------------------------


def test_empty_cloud_gives_an_empty_plan_with_a_reason():
    plan = extract_floor_plan(np.zeros((0, 3)))
    assert plan.is_empty and "empty cloud" in plan.reason


def test_nan_points_are_counted_dropped_and_reported():
    pts = box_room()
    bad = pts.copy()
    bad[::50] = np.nan
    kept, n = drop_nonfinite(bad)
    assert n == len(pts[::50]) and len(kept) == len(pts) - n
    plan = extract_floor_plan(bad)
    assert plan.meta["n_nonfinite"] == n and "dropped" in plan.meta["warning"]
    assert len(plan.structures) == 1


def test_a_cloud_in_millimetres_is_refused_with_advice():
    with pytest.raises(CloudUnitsError, match=r"0\.001"):
        extract_floor_plan(box_room() * 1000.0)


def test_no_vertical_structure_gives_a_reason_not_a_room():
    floor = plane((0, 0, 0), (10, 0, 0), (0, 8, 0))
    plan = extract_floor_plan(floor)
    assert plan.is_empty and "no vertical structure" in plan.reason


def test_random_clutter_fabricates_no_room():
    plan = extract_floor_plan(RNG.random((50_000, 3)) * [10.0, 10.0, 2.5])
    assert plan.is_empty and plan.reason


def test_files_are_read_with_their_format_and_bad_files_are_named(tmp_path):
    pts = box_room()
    write_scan(tmp_path / "room.ply", pts)
    np.savetxt(tmp_path / "room.xyz", pts[:100])
    loaded, report = load_cloud(tmp_path / "room.ply")
    assert len(loaded) == len(pts) and report.n_nonfinite == 0
    assert np.allclose(load_cloud(tmp_path / "room.xyz")[0], pts[:100], atol=1e-9)
    (tmp_path / "bad.xyz").write_text("1 2 3\n4 five 6\n")
    with pytest.raises(CloudError, match=r"bad\.xyz"):
        load_cloud(tmp_path / "bad.xyz")
    (tmp_path / "odd.bin").write_bytes(np.zeros(7, "<f4").tobytes())
    with pytest.raises(CloudError, match="rows of 6"):
        load_cloud(tmp_path / "odd.bin")
    (tmp_path / "room.las").write_text("")
    with pytest.raises(CloudError, match="unknown point-cloud format"):
        load_cloud(tmp_path / "room.las")
    with pytest.raises(CloudError, match="no such file"):
        load_cloud(tmp_path / "missing.pcd")


def test_voxel_downsample_keeps_the_count_behind_each_centroid():
    pts = np.array([[0.01, 0.01, 0.01], [0.02, 0.03, 0.04], [0.51, 0.5, 0.5]])
    centres, counts = voxel_downsample(pts, 0.1)
    assert sorted(counts.tolist()) == [1, 2] and counts.sum() == 3
    assert np.allclose(centres[counts == 2][0], [0.015, 0.02, 0.025])


# --- stages -------------------------------------------------------------------------------


def test_orientation_clustering_wraps_round_180_degrees():
    angles = np.radians([0.5, 179.5, 1.0, 90.0, 89.0])
    labels = orientation_clusters(angles, np.full(5, 100.0), FloorPlanParams())
    assert labels[0] == labels[1] == labels[2] != labels[3] == labels[4]
    assert min(mean_axis(angles[:3], np.ones(3)), np.pi - mean_axis(angles[:3], np.ones(3))) < 0.01


def test_close_gaps_fills_only_short_interior_gaps():
    mask = np.array([1, 0, 0, 1, 0, 0, 0, 0, 1, 0], bool)
    assert close_gaps(mask, 2).tolist() == [1, 1, 1, 1, 0, 0, 0, 0, 1, 0]


def test_corridor_or_room_by_elongation_and_width():
    assert equivalent_rectangle(8.0, 12.0) == pytest.approx((4.0, 2.0))
    assert classify(box(0, 0, 10, 2)) == "corridor"
    assert classify(box(0, 0, 5, 4)) == "room"
    assert classify(box(0, 0, 12, 4)) == "room"  # elongated but too wide for a corridor


def test_a_box_room_is_one_room_with_its_footprint():
    plan = extract_floor_plan(box_room(1.0, 2.0, 5.0, 5.0))
    assert [s.kind for s in plan.structures] == ["room"]
    truth = box(1.0, 2.0, 5.0, 5.0)
    poly = plan.structures[0].polygon
    assert poly.intersection(truth).area / poly.union(truth).area > 0.95
    assert len(plan.walls) == 4 and not plan.openings


def test_an_occupancy_grid_of_two_rooms_and_a_door():
    free = np.zeros((80, 160), bool)  # 4 x 8 m at 5 cm
    free[4:76, 4:78] = True
    free[4:76, 82:156] = True
    free[30:48, 78:82] = True  # a 0.9 m door through the 0.2 m wall
    occupied = np.zeros_like(free)
    occupied[:80, :160] = ~free
    grid = OccupancyGrid(free, occupied, 0.05)
    plan = extract_floor_plan(occupancy_to_points(grid))
    assert sorted(s.kind for s in plan.structures) == ["room", "room"]
    assert len(plan.openings) == 1
    # the door jambs (crease points at the corners) cost up to a voxel on either side
    assert plan.openings[0].width_m == pytest.approx(0.9, abs=0.16)
    assert plan.connections() == {frozenset(s.name for s in plan.structures)}


# --- accuracy on the generator's scans -------------------------------------------------------


@pytest.fixture(scope="module")
def default_scan():
    return make_building_scan(0)


def test_default_scan_meets_the_issue_targets(default_scan):
    points, truth = default_scan
    plan = extract_floor_plan(points)
    score = evaluate(plan, truth)
    assert score.mean_wall_error_cm <= 5.0, score.summary()
    assert not score.unmatched_walls, score.summary()
    assert score.min_iou >= 0.9, score.summary()
    assert score.n_predicted_rooms == score.n_truth_rooms == 10
    assert score.n_predicted_corridors == score.n_truth_corridors == 1
    assert score.classification_correct and score.connectivity_exact, score.summary()
    assert score.meets_targets()


def test_an_l_shaped_room_is_a_union_of_rectangles():
    points, truth = make_building_scan(1, layout=l_shaped_layout())
    plan = extract_floor_plan(points)
    score = evaluate(plan, truth)
    assert score.meets_targets(), score.summary()
    l_name = next(
        s.name for s in truth.structures if len(s.polygon.exterior.coords) > 5 and s.kind == "room"
    )
    predicted = plan.structure(score.matching[l_name]).polygon
    assert len(predicted.exterior.coords) - 1 >= 6  # not a rectangle
    assert predicted.area < predicted.minimum_rotated_rectangle.area * 0.95


def test_params_are_validated_and_named():
    with pytest.raises(ValueError, match="voxel_m"):
        FloorPlanParams(voxel_m=-1.0)
    with pytest.raises(ValueError, match="support_band_high_m"):
        FloorPlanParams(support_band_low_m=2.0, support_band_high_m=1.0)
    assert FloorPlanParams().with_(voxel_m=0.1).voxel_m == 0.1
