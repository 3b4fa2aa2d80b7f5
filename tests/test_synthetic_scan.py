"""The seeded synthetic building scan and its ground truth (issue #6, accuracy)."""

from __future__ import annotations

import itertools
from collections import deque

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, box
from shapely.ops import substring

from kg.synthetic.scan import (
    CLUTTER,
    FLOOR,
    LINTEL,
    OUTLIER,
    WALL,
    BuildingLayout,
    Cell,
    DoorSpec,
    LayoutError,
    ScanParams,
    default_layout,
    l_shaped_layout,
    layout_rooms,
    make_building_scan,
    make_building_scan_detailed,
    write_scan,
)

LAYOUTS = {
    "default": default_layout(),
    "l_shaped": l_shaped_layout(),
    "two_corridors": layout_rooms(16, n_corridors=2),
    "twenty_rooms": layout_rooms(20, layout_seed=3),
    "l_shaped_12": layout_rooms(12, l_shaped=True, layout_seed=5),
    "two_corridors_10": layout_rooms(10, n_corridors=2, layout_seed=2),
    "thick_walls": layout_rooms(11, wall_thickness_m=0.25, layout_seed=1),
}


@pytest.fixture(scope="module")
def scan():
    return make_building_scan_detailed(7, n_points=400_000)


def test_deterministic_under_seed():
    a, ta = make_building_scan(3, n_points=20_000)
    b, tb = make_building_scan(3, n_points=20_000)
    c, _ = make_building_scan(4, n_points=20_000)
    assert np.array_equal(a, b)
    assert ta.walls == tb.walls and ta.openings == tb.openings
    assert [s.polygon.wkt for s in ta.structures] == [s.polygon.wkt for s in tb.structures]
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("n", [0, 1, 999, 54_321])
def test_point_count_as_asked(n):
    pts, _ = make_building_scan(0, n_points=n)
    assert pts.shape == (n, 3) and pts.dtype == np.float64
    assert np.isfinite(pts).all()


def test_default_floor_has_ten_offices_and_a_corridor(scan):
    kinds = [s.kind for s in scan.truth.structures]
    assert kinds.count("room") == 10 and kinds.count("corridor") == 1
    # every structure a rectangle in the default layout
    for s in scan.truth.structures:
        assert s.polygon.area == pytest.approx(s.polygon.envelope.area)
    assert len(scan.truth.openings) == 10


def test_parametric_layouts_count_rooms():
    for n in (10, 13, 20):
        plan = make_building_scan(0, layout=layout_rooms(n), n_points=10)[1]
        assert sum(s.kind == "room" for s in plan.structures) == n
    two = make_building_scan(0, layout=LAYOUTS["two_corridors"], n_points=10)[1]
    assert sum(s.kind == "corridor" for s in two.structures) == 3
    assert sum(s.kind == "room" for s in two.structures) == 16


def test_l_shaped_layout_has_one_l_room():
    plan = make_building_scan(0, layout=l_shaped_layout(), n_points=10)[1]
    non_rect = [s for s in plan.structures if s.polygon.area < 0.99 * s.polygon.envelope.area]
    assert len(non_rect) == 1 and non_rect[0].kind == "room"
    assert len(shapely.get_coordinates(non_rect[0].polygon.exterior)) == 7  # 6 corners, closed


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_ground_truth_consistent(name):
    layout = LAYOUTS[name]
    plan = make_building_scan(0, layout=layout, n_points=10)[1]
    half = layout.wall_thickness_m / 2
    polys = {s.name: s.polygon for s in plan.structures}
    # structures are valid and pairwise disjoint, separated by a wall's thickness
    for a, b in itertools.combinations(plan.structures, 2):
        assert a.polygon.is_valid and b.polygon.is_valid
        assert a.polygon.intersection(b.polygon).area == 0.0
        assert a.polygon.distance(b.polygon) >= 2 * half - 1e-6
    walls = [LineString([w.start, w.end]) for w in plan.walls]
    for o in plan.openings:
        seg = LineString([o.start, o.end])
        # the door lies on a wall centre line, along it
        assert any(w.buffer(1e-6).contains(seg) for w in walls), o.name
        # ... and that wall separates exactly the two structures it joins: both faces of the
        # gap touch their free space, half a wall thickness away
        for s in o.between:
            assert seg.distance(polys[s]) == pytest.approx(half, abs=1e-6), (o.name, s)
        c = seg.interpolate(0.5, normalized=True)
        near = [n for n, p in polys.items() if p.distance(c) <= half + 1e-6]
        assert sorted(near) == sorted(o.between), o.name
        assert o.width_m >= 0.8
    # every structure is reachable from the first corridor through the doors
    adj = {s: set() for s in polys}
    for a, b in (tuple(e) for e in plan.connections()):
        adj[a].add(b)
        adj[b].add(a)
    start = next(s.name for s in plan.structures if s.kind == "corridor")
    seen, todo = {start}, deque([start])
    while todo:
        for n in adj[todo.popleft()] - seen:
            seen.add(n)
            todo.append(n)
    assert seen == set(polys)


def test_walls_are_centre_lines_of_the_free_space(scan):
    """Every edge of a structure's outline is half a wall thickness from a wall centre line."""
    half = scan.layout.wall_thickness_m / 2
    walls = shapely.union_all([LineString([w.start, w.end]) for w in scan.truth.walls])
    for s in scan.truth.structures:
        c = shapely.get_coordinates(s.polygon.exterior)
        for p, q in itertools.pairwise(c):
            mid = Point((p + q) / 2)
            assert walls.distance(mid) == pytest.approx(half, abs=1e-6)
    for w in scan.truth.walls:
        assert w.top_m == scan.layout.ceiling_height_m and w.bottom_m == 0.0


def test_surfaces_where_they_belong(scan):
    pts, kind = scan.points, scan.kind
    zc = scan.layout.ceiling_height_m
    sigma = 0.01
    assert set(np.unique(kind)) == {0, 1, 2, 3, 4, 5}
    floor = pts[kind == FLOOR]
    assert np.abs(floor[:, 2]).max() < 6 * sigma
    assert np.abs(pts[kind == 1, 2] - zc).max() < 6 * sigma
    n_out = np.count_nonzero(kind == OUTLIER)
    assert n_out == round(len(pts) * ScanParams().outlier_fraction)
    # noise: floor heights have the named standard deviation
    assert np.std(floor[:, 2]) == pytest.approx(sigma, rel=0.05)


def test_doors_have_lintels(scan):
    """Below the door height the door gap is empty; the wall above the door exists."""
    zd = scan.layout.door_height_m
    pts, kind = scan.points, scan.kind
    solid = (kind == WALL) | (kind == LINTEL)
    half = scan.layout.wall_thickness_m / 2
    for o in scan.truth.openings:
        seg = LineString([o.start, o.end])
        # the gap minus 5 cm at the jambs
        inner = substring(seg, 0.05, seg.length - 0.05)
        gap = inner.buffer(half - 0.03, cap_style="flat")
        inside = shapely.contains_xy(gap, pts[:, 0], pts[:, 1]) & solid
        z = pts[inside, 2]
        assert np.count_nonzero(z < zd - 0.05) == 0, o.name
        assert np.count_nonzero(z > zd - 0.05) > 0, o.name  # lintel underside


def test_density_decreases_away_from_the_trajectory(scan):
    """Floor points per 0.5 m cell: near the robot's path at least 1.6 times as dense as > 2 m
    from it (the floor is a uniform surface, so only the SLAM density model varies)."""
    pts = scan.points[scan.kind == FLOOR]
    cell = 0.5
    ix = np.floor(pts[:, 0] / cell).astype(int)
    iy = np.floor(pts[:, 1] / cell).astype(int)
    keys, counts = np.unique(np.column_stack([ix, iy]), axis=0, return_counts=True)
    centres = (keys + 0.5) * cell
    free = shapely.union_all([s.polygon.buffer(-cell) for s in scan.truth.structures])
    inner = shapely.contains_xy(free, centres[:, 0], centres[:, 1])
    path = LineString(scan.trajectory)
    d = shapely.distance(shapely.points(centres[inner]), path)
    c = counts[inner]
    assert np.count_nonzero(d > 2.0) >= 20
    near, far = c[d < 0.5].mean(), c[d > 2.0].mean()
    assert near > 1.6 * far
    assert np.corrcoef(d, c)[0, 1] < -0.5


def test_missing_wall_parts(scan):
    """No wall point inside a hole, while the same wall face has points just above or below
    it (so the hole is a real gap in an otherwise sampled face)."""
    assert len(scan.missing) == ScanParams().n_missing_patches
    pts = scan.points[scan.kind == WALL]
    bordered = 0
    for m in scan.missing:
        face = LineString([m.start, m.end])
        # a 4 cm slab around the wall face, the hole shrunk by 5 cm for the noise
        slab = shapely.contains_xy(
            substring(face, 0.05, face.length - 0.05).buffer(0.02, cap_style="flat"),
            pts[:, 0],
            pts[:, 1],
        )
        z = pts[slab, 2]
        assert np.count_nonzero((z > m.z0 + 0.05) & (z < m.z1 - 0.05)) == 0
        below = (z > m.z0 - 0.3) & (z < m.z0 - 0.05)
        above = (z > m.z1 + 0.05) & (z < m.z1 + 0.3)
        bordered += np.count_nonzero(below | above) > 0
    assert bordered >= len(scan.missing) // 2


def test_clutter_inside_rooms(scan):
    rooms = {s.name: s.polygon for s in scan.truth.structures if s.kind == "room"}
    assert len(scan.furniture) >= len(rooms)  # at least one desk per room
    assert any(f.kind == "shelf" and f.height_m >= 1.9 for f in scan.furniture)
    touching = 0
    for f in scan.furniture:
        fp = box(*f.rect)
        assert rooms[f.room].covers(fp)
        touching += rooms[f.room].exterior.distance(fp) < 1e-6
        assert all(  # furniture keeps clear of the doors
            LineString([o.start, o.end]).distance(fp) >= ScanParams().clutter_door_clearance_m
            for o in scan.truth.openings
        )
    assert touching >= 3  # cabinets and shelves stand against walls
    pts = scan.points[scan.kind == CLUTTER]
    inside = shapely.union_all([p.buffer(0.05) for p in rooms.values()])
    assert shapely.contains_xy(inside, pts[:, 0], pts[:, 1]).all()
    assert not any(  # nothing in the corridor
        s.kind == "corridor" and f.room == s.name
        for s in scan.truth.structures
        for f in scan.furniture
    )


def test_millimetres_scales_points_only():
    m, tm = make_building_scan(2, n_points=5_000)
    mm, tmm = make_building_scan(2, n_points=5_000, millimetres=True)
    assert np.allclose(mm, m * 1000.0)
    assert tm.walls == tmm.walls and tmm.meta["units"] == "mm"


def test_no_clutter_option():
    s = make_building_scan_detailed(0, n_points=20_000, params=ScanParams(clutter=False))
    assert not s.furniture and not np.any(s.kind == CLUTTER)


def test_write_xyz_roundtrip(tmp_path):
    pts, _ = make_building_scan(0, n_points=2_000)
    p = write_scan(tmp_path / "scan.xyz", pts)
    back = np.loadtxt(p)
    assert back.shape == pts.shape and np.abs(back - pts).max() < 1e-5


def test_write_ply_roundtrip(tmp_path):
    o3d = pytest.importorskip("open3d")
    pts, _ = make_building_scan(0, n_points=2_000)
    p = write_scan(tmp_path / "scan.ply", pts)
    back = np.asarray(o3d.io.read_point_cloud(str(p)).points)
    assert np.allclose(back, pts)


def test_write_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="unknown point-cloud format"):
        write_scan(tmp_path / "scan.las", np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        write_scan(tmp_path / "scan.xyz", np.zeros((3, 2)))


def test_bad_layouts_are_refused():
    overlapping = BuildingLayout(
        "bad",
        (Cell("a", (0, 0, 4, 4)), Cell("b", (3, 0, 8, 4))),
        {"a": "room", "b": "room"},
        (),
    )
    with pytest.raises(LayoutError, match="overlap"):
        make_building_scan(0, layout=overlapping, n_points=10)
    apart = BuildingLayout(
        "bad",
        (Cell("a", (0, 0, 4, 4)), Cell("b", (4, 0, 8, 4)), Cell("c", (8, 0, 12, 4))),
        {"a": "room", "b": "corridor", "c": "room"},
        (DoorSpec("d", "a", "c"),),
    )
    with pytest.raises(LayoutError, match="share no wall"):
        make_building_scan(0, layout=apart, n_points=10)
    with pytest.raises(LayoutError, match="at least"):
        layout_rooms(3, n_corridors=2)
    with pytest.raises(LayoutError, match="one corridor"):
        layout_rooms(12, n_corridors=2, l_shaped=True)
    with pytest.raises(ValueError, match="n_points"):
        make_building_scan(0, n_points=-1)


@pytest.mark.parametrize("layout_seed", range(6))
@pytest.mark.parametrize(
    ("n_rooms", "n_corridors", "l_shaped"), [(10, 1, False), (13, 1, True), (14, 2, False)]
)
def test_parametric_layouts_build_for_many_seeds(layout_seed, n_rooms, n_corridors, l_shaped):
    layout = layout_rooms(
        n_rooms, n_corridors=n_corridors, l_shaped=l_shaped, layout_seed=layout_seed
    )
    s = make_building_scan_detailed(layout_seed, layout=layout, n_points=3_000)
    assert s.points.shape == (3_000, 3)
    assert sum(st.kind == "room" for st in s.truth.structures) == n_rooms
    assert len(s.truth.openings) == len(layout.doors)
    rooms = {st.name: st.polygon for st in s.truth.structures}
    assert all(rooms[f.room].covers(box(*f.rect)) for f in s.furniture)
