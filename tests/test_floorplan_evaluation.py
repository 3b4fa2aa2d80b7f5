"""Floor-plan accuracy metrics (issue #6, accuracy): vector and raster."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from shapely import affinity
from shapely.geometry import Polygon, box

from kg.synthetic.scan import ground_truth, l_shaped_layout, layout_rooms
from perception.floorplan.evaluation import (
    EvaluationError,
    EvaluationParams,
    evaluate,
    evaluate_segmentation,
    match_walls,
    rasterise,
    segmentation_labels,
)
from perception.floorplan.model import FloorPlan, Opening, Structure, WallSegment

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


@pytest.fixture(scope="module")
def truth() -> FloorPlan:
    return ground_truth(layout_rooms(10))


def _shift_wall(w: WallSegment, dx: float, dy: float) -> WallSegment:
    return dataclasses.replace(
        w, start=(w.start[0] + dx, w.start[1] + dy), end=(w.end[0] + dx, w.end[1] + dy)
    )


def test_perfect_plan(truth):
    s = evaluate(truth, truth)
    assert s.mean_wall_error_cm == 0.0 and s.max_wall_error_cm == 0.0
    assert not s.unmatched_walls and not s.extra_walls
    assert s.min_iou == pytest.approx(1.0) and s.mean_iou == pytest.approx(1.0)
    assert s.n_predicted == s.n_truth == 11
    assert (s.n_truth_rooms, s.n_truth_corridors) == (10, 1)
    assert s.classification_correct and s.connectivity_exact and s.meets_targets()
    assert s.matching == {st.name: st.name for st in truth.structures}
    assert all(e == 0.0 for e in s.opening_error_m.values()) and len(s.opening_error_m) == 10
    assert "connectivity: exact" in s.summary() and "met" in s.summary()


def test_renamed_plan_matches_by_geometry(truth):
    """The matching is geometric: renaming every structure changes nothing but the names."""
    ren = {st.name: f"s{k}" for k, st in enumerate(truth.structures)}
    pred = FloorPlan(
        truth.walls,
        tuple(dataclasses.replace(st, name=ren[st.name]) for st in truth.structures),
        tuple(
            dataclasses.replace(o, between=(ren[o.between[0]], ren[o.between[1]]))
            for o in truth.openings
        ),
    )
    s = evaluate(pred, truth)
    assert s.matching == ren and s.connectivity_exact and s.min_iou == pytest.approx(1.0)


@pytest.mark.parametrize("offset", [0.03, -0.03, 0.045])
def test_shifted_walls_give_their_offset(truth, offset):
    # every wall moved perpendicular to itself by ``offset``
    pred = FloorPlan(
        tuple(
            _shift_wall(w, offset, 0.0) if w.start[0] == w.end[0] else _shift_wall(w, 0.0, offset)
            for w in truth.walls
        ),
        truth.structures,
        truth.openings,
    )
    s = evaluate(pred, truth)
    assert s.mean_wall_error_cm == pytest.approx(abs(offset) * 100)
    assert s.max_wall_error_cm == pytest.approx(abs(offset) * 100)
    assert s.meets_targets()


def test_tilted_wall_error_is_mean_of_sample_distances():
    gt = WallSegment("w", (0.0, 0.0), (4.0, 0.0))
    # line through (0, 0) and (4, 0.04): distances 0..4 cm along the wall, mean 2 cm
    pred = WallSegment("p", (-1.0, -0.01), (5.0, 0.05))
    (m,), extra = match_walls((pred,), (gt,))
    d_end = 0.04 * 4.0 / math.hypot(4.0, 0.04)  # perpendicular distance at x = 4
    assert m.predicted == "p" and not extra
    assert m.max_error_cm == pytest.approx(d_end * 100)
    assert m.mean_error_cm == pytest.approx(d_end * 50)


def test_wall_matching_tolerances():
    gt = (WallSegment("w", (0.0, 0.0), (4.0, 0.0)),)
    far = (WallSegment("p", (0.0, 0.5), (4.0, 0.5)),)  # beyond the 0.3 m offset tolerance
    steep = (WallSegment("p", (0.0, 0.0), (4.0, 1.0)),)  # 14° off
    short = (WallSegment("p", (3.5, 0.0), (6.0, 0.0)),)  # covers 12.5 % of the wall
    for pred in (far, steep, short):
        (m,), extra = match_walls(pred, gt)
        assert m.predicted is None and extra == ("p",)
        assert math.isnan(m.mean_error_cm)
    (m,), _ = match_walls(far, gt, EvaluationParams(wall_offset_tol_m=0.6))
    assert m.predicted == "p" and m.mean_error_cm == pytest.approx(50.0)
    with pytest.raises(EvaluationError, match="zero length"):
        match_walls((WallSegment("z", (1.0, 1.0), (1.0, 1.0)),), gt)


def test_one_long_line_matches_collinear_walls(truth):
    """The paper's pipeline fits one line per cluster of collinear walls: both partition walls
    at the same x (either side of the corridor) match it."""
    g = (WallSegment("a", (5.0, 0.0), (5.0, 5.0)), WallSegment("b", (5.0, 7.2), (5.0, 12.2)))
    pred = (WallSegment("line", (5.02, -0.1), (5.02, 12.3)),)
    matches, extra = match_walls(pred, g)
    assert [m.predicted for m in matches] == ["line", "line"] and not extra
    assert all(m.mean_error_cm == pytest.approx(2.0) for m in matches)


def test_missing_and_extra_walls(truth):
    pred = FloorPlan(
        truth.walls[1:] + (WallSegment("ghost", (100.0, 0.0), (104.0, 0.0)),),
        truth.structures,
        truth.openings,
    )
    s = evaluate(pred, truth)
    assert s.unmatched_walls == (truth.walls[0].name,)
    assert s.extra_walls == ("ghost",)
    assert not s.meets_targets()


def test_missing_room_wrong_corridor_label_missing_door(truth):
    room = next(st for st in truth.structures if st.kind == "room")
    other = next(st for st in truth.structures if st.kind == "room" and st is not room)
    door = next(o for o in truth.openings if other.name in o.between)
    pred = FloorPlan(
        truth.walls,
        tuple(
            dataclasses.replace(st, kind="corridor") if st is other else st
            for st in truth.structures
            if st is not room
        ),
        tuple(o for o in truth.openings if o is not door and room.name not in o.between),
    )
    s = evaluate(pred, truth)
    assert s.unmatched_truth == (room.name,) and s.iou[room.name] == 0.0
    assert (s.n_predicted, s.n_truth) == (10, 11)
    assert (s.n_predicted_rooms, s.n_predicted_corridors) == (8, 2)
    assert s.kind_errors == ((other.name, "room", "corridor"),)
    assert not s.classification_correct
    room_edges = {tuple(sorted(e)) for e in truth.connections() if room.name in e}
    assert set(s.missing_edges) == room_edges | {tuple(sorted(door.between))}
    assert s.extra_edges == ()
    assert not s.connectivity_exact and not s.meets_targets()
    text = s.summary()
    assert f"unmatched true: {room.name}" in text and "predicted corridor" in text
    assert "missing" in text and "NOT met" in text


def test_extra_edge_and_extra_structure(truth):
    a, b = truth.structures[0], truth.structures[1]  # two neighbouring rooms, no door between
    assert frozenset((a.name, b.name)) not in truth.connections()
    blob = Structure("blob", "room", box(100, 100, 104, 104))
    pred = FloorPlan(
        truth.walls,
        truth.structures + (blob,),
        truth.openings
        + (
            Opening("x1", (a.name, b.name), (0, 0), (1, 0)),
            Opening("x2", ("blob", a.name), (0, 0), (1, 0)),
        ),
    )
    s = evaluate(pred, truth)
    assert s.unmatched_predicted == ("blob",)
    assert set(s.extra_edges) == {
        tuple(sorted((a.name, b.name))),
        tuple(sorted(("predicted:blob", a.name))),
    }
    assert s.missing_edges == ()


def test_iou_of_a_shrunk_room_and_one_to_one_matching():
    a = Structure("a", "room", box(0, 0, 4, 5))
    b = Structure("b", "room", box(4.2, 0, 8, 5))
    truth = FloorPlan(structures=(a, b))
    # one predicted room spanning both true rooms and a 10 % smaller copy of ``a``
    big = Structure("big", "room", box(0, 0, 8, 5))
    small = Structure("small", "room", affinity.scale(a.polygon, 0.9, 1.0, origin=(0, 0)))
    s = evaluate(FloorPlan(structures=(big, small)), truth)
    # Hungarian: small <-> a (0.9), big <-> b (19 / 40), never both to big
    assert s.matching == {"a": "small", "b": "big"}
    assert s.iou["a"] == pytest.approx(0.9)
    assert s.iou["b"] == pytest.approx(3.8 * 5 / 40)
    assert s.min_iou < 0.9 and not s.meets_targets()


def test_l_shaped_room_iou(truth):
    lt = ground_truth(l_shaped_layout())
    l_room = next(st for st in lt.structures if st.polygon.area < 0.99 * st.polygon.envelope.area)
    # a pipeline limited to rectangles predicting the L's bounding box
    pred = FloorPlan(
        lt.walls,
        tuple(
            dataclasses.replace(st, polygon=st.polygon.envelope) if st is l_room else st
            for st in lt.structures
        ),
        lt.openings,
    )
    s = evaluate(pred, lt)
    assert s.iou[l_room.name] == pytest.approx(l_room.area_m2 / l_room.polygon.envelope.area)
    assert s.iou[l_room.name] < 0.9


def test_empty_predicted_plan(truth):
    s = evaluate(FloorPlan(reason="no vertical structure"), truth)
    assert len(s.unmatched_walls) == len(truth.walls) and math.isnan(s.mean_wall_error_cm)
    assert s.min_iou == 0.0 and set(s.missing_edges) == {
        tuple(sorted(e)) for e in truth.connections()
    }
    assert not s.meets_targets()
    assert "0/14 true walls matched" in s.summary()


def test_bad_plans(truth):
    twice = FloorPlan(structures=truth.structures + truth.structures[:1])
    with pytest.raises(EvaluationError, match="duplicate structure names: room_1"):
        evaluate(twice, truth)
    # a self-intersecting (bow-tie) prediction is repaired, not a crash
    bow = Structure("bow", "room", Polygon([(0, 0), (4, 5), (4, 0), (0, 5)]))
    s = evaluate(FloorPlan(structures=(bow,)), truth)
    assert 0.0 < max(s.iou.values()) < 0.5


def test_as_dict_is_json(truth):
    d = evaluate(truth, truth).as_dict()
    back = json.loads(json.dumps(d))
    assert back["connectivity_exact"] is True and back["mean_wall_error_cm"] == 0.0
    assert back["iou"]["corridor_1"] == pytest.approx(1.0)
    assert back["params"]["target_wall_error_cm"] == 5.0


# --------------------------------------------------------------------------------------------
# raster


def test_segmentation_split_room():
    gt = np.zeros((10, 10), np.int32)
    gt[:, :5], gt[:, 5:] = 1, 2
    pred = np.zeros_like(gt)
    pred[:, :5], pred[:, 5:8], pred[:, 8:] = 7, 3, 4
    s = evaluate_segmentation(pred, gt)
    assert s.matching == {1: 7, 2: 3}
    assert s.iou == {1: 1.0, 2: pytest.approx(0.6)}
    assert s.precision == pytest.approx(2 / 3) and s.recall == 1.0
    assert "precision 0.67" in s.summary()
    json.dumps(s.as_dict())


def test_segmentation_background_handling():
    gt = np.zeros((10, 10), np.int32)
    gt[2:8, 2:8] = 5
    pred = np.zeros_like(gt)
    pred[1:9, 1:9] = 1  # reaches one pixel into the (unlabelled) wall all round
    assert evaluate_segmentation(pred, gt).iou[5] == 1.0
    strict = evaluate_segmentation(pred, gt, ignore_gt_background=False)
    assert strict.iou[5] == pytest.approx(36 / 64)
    assert strict.recall == 1.0
    missed = evaluate_segmentation(np.zeros_like(gt), gt)
    assert missed.iou == {5: 0.0} and missed.recall == 0.0 and math.isnan(missed.precision)


def test_segmentation_bad_input():
    with pytest.raises(EvaluationError, match="shape"):
        evaluate_segmentation(np.zeros((3, 3), int), np.zeros((3, 4), int))
    with pytest.raises(EvaluationError, match="integer"):
        evaluate_segmentation(np.zeros((3, 3)), np.zeros((3, 3), int))


def test_rasterise_orientation_and_areas():
    plan = FloorPlan(
        structures=(
            Structure("a", "room", box(0.0, 0.0, 1.0, 0.5)),
            Structure("b", "corridor", box(1.0, 0.0, 2.0, 2.0)),
        )
    )
    lab = rasterise(plan, (40, 40), 0.05, (0.0, 0.0))
    assert np.count_nonzero(lab == 1) == 20 * 10 and np.count_nonzero(lab == 2) == 20 * 40
    assert lab[-1, 0] == 1 and lab[0, 0] == 0  # row 0 is the top (y = 2 m)
    up = rasterise(plan, (40, 40), 0.05, (0.0, 0.0), flip_y=False)
    assert np.array_equal(up, lab[::-1])
    with pytest.raises(EvaluationError, match="resolution"):
        rasterise(plan, (4, 4), 0.0, (0.0, 0.0))


def test_rasterised_truth_against_shifted_plan(truth):
    """Raster and vector IoU agree on the synthetic floor: the plan shifted by 10 cm."""
    res = 0.05
    x0, y0, x1, y1 = np.array([st.polygon.bounds for st in truth.structures]).T
    origin = (float(x0.min()) - 1.0, float(y0.min()) - 1.0)
    shape = (int((y1.max() - origin[1] + 1) / res), int((x1.max() - origin[0] + 1) / res))
    shifted = FloorPlan(
        structures=tuple(
            dataclasses.replace(st, polygon=affinity.translate(st.polygon, 0.1, 0.0))
            for st in truth.structures
        )
    )
    gt = rasterise(truth, shape, res, origin)
    pr = rasterise(shifted, shape, res, origin)
    r = evaluate_segmentation(pr, gt, ignore_gt_background=False)
    v = evaluate(shifted, truth)
    assert r.precision == r.recall == 1.0
    names = [st.name for st in truth.structures]
    for k, n in enumerate(names, start=1):
        assert r.iou[k] == pytest.approx(v.iou[n], abs=0.02)


def test_segmentation_labels_from_image():
    img = np.full((20, 30), 255, np.uint8)
    img[:, 14:16] = 180  # a wall
    img[8:12, 14:16] = 255  # a doorway ...
    img[8:12, 15] = 20  # ... closed by a dark separator line
    img[0:2, 0:2] = 100
    img[0, 0] = 255  # a one-pixel speck
    lab, dropped = segmentation_labels(img)
    assert lab.max() == 2 and dropped == 1
    assert len(np.unique(lab[:, :14])) == 2  # background (speck, corner) + one room
    with pytest.raises(EvaluationError, match="2D"):
        segmentation_labels(np.zeros((2, 2, 2, 2)))


def test_freiburg52_ground_truth_rooms():
    """The Freiburg 52 ground-truth segmentation (research licence, read in place): 10 rooms
    and corridors of 19.8-64.9 m² at 0.05 m per pixel (SOURCE.md)."""
    path = DATA / "ipa-room-segmentation-sample" / "Freiburg52_scan_gt_segmentation.png"
    if not path.exists():
        pytest.skip(reason=f"real data not present: {path}")
    import matplotlib.image

    lab, _ = segmentation_labels(matplotlib.image.imread(path))
    areas = np.bincount(lab.ravel())[1:] * 0.05**2
    assert len(areas) == 10
    assert areas.min() == pytest.approx(19.8, abs=0.05)
    assert areas.max() == pytest.approx(64.9, abs=0.05)
    assert evaluate_segmentation(lab, lab).recall == 1.0
