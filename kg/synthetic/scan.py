"""Seeded synthetic 3D SLAM scans of an office floor, with the floor plan as ground truth
(issue #6, accuracy).

A *layout* (:class:`BuildingLayout`) is a set of axis-aligned *cells* (rectangles between wall
centre lines, metres, map frame) each owned by a structure (room or corridor; a structure of
several cells is a union of rectangles, e.g. an L), plus doors between pairs of structures.
Everything else is derived from it, so the scan and its ground truth cannot disagree:

* **walls** -- every edge shared by cells of two different structures, and the outline of the
  whole floor, as centre lines; collinear touching pieces are merged into maximal straight
  walls (the ground-truth :class:`~perception.floorplan.model.WallSegment` s). A wall is
  ``wall_thickness_m`` thick, from the floor (z = 0) to the ceiling (``ceiling_height_m``).
* **free space** of a structure -- the union of its cells minus the walls (buffered by half the
  thickness, square caps, so corners and T-junctions are solid): the ground-truth polygon.
* **doors** -- a gap of ``door_width_m`` through a wall between two structures, from the floor
  up to ``door_height_m`` < ceiling, so the wall above the door (the lintel) exists.

The scan samples the surfaces a robot sees from inside: the floor (free space and door
passages, z = 0), the ceiling (free space, z = ceiling), the wall faces (the outline of free
space ∪ door passages below the door height -- which includes the door jambs -- and the outline
of free space above it), the undersides of the lintels, and furniture boxes (desks, cabinets,
tall shelves; 4 sides and the top). Surfaces are planar parallelograms sampled by area,
vectorised. There is no occlusion model: surfaces behind furniture are still sampled.

SLAM-like artefacts (all seeded, all named in :class:`ScanParams`):

* *uneven density* -- a candidate point is kept with probability
  ``min_keep + (1 - min_keep) * exp(-d / density_falloff_m)``, d the floor distance (m) to the
  robot's simulated trajectory (a tour along the corridors into every room and back; see
  :func:`robot_trajectory`);
* *missing wall parts* -- ``n_missing_patches`` rectangular holes in wall faces, where no point
  is sampled;
* *sensor noise* -- isotropic Gaussian with standard deviation ``noise_sigma_m``;
* *outliers* -- a fraction ``outlier_fraction`` of the points, uniform in the floor's bounding
  box grown by ``outlier_margin_m``.

Determinism: the same seed, layout, ``n_points`` and :class:`ScanParams` (including
``chunk_points``, which sets how the random stream is consumed) give bit-identical points.

Defaults: 1 cm noise, keep probability 1 at the robot's path falling to 0.2 + 0.8/e ≈ 0.49 at
2 m (rooms are 5 m deep, so a room's far wall is sampled about half as densely as its door
wall), 12 holes of 0.4-1.2 × 0.3-1.0 m, 0.05 % outliers, walls 0.15 m thick (exterior walls
too: only their inner face is seen), ceiling 2.8 m, doors 0.9 × 2.1 m.

Units: metres. A cloud in millimetres (to test the pipeline's unit check) is
``make_building_scan(..., millimetres=True)``: the points are scaled by 1000, the ground truth
stays in metres.

Layouts: :func:`default_layout` (10 offices along one corridor, rectangular), and the
parametric :func:`layout_rooms` (any number of offices along one or two corridors, optionally
with one L-shaped office at the end of the corridor, ``l_shaped=True``; :func:`l_shaped_layout`
is the named example).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from scipy import ndimage
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.ops import unary_union

from perception.floorplan.model import FloorPlan, Opening, Structure, StructureKind, WallSegment

__all__ = [
    "KIND_NAMES",
    "BuildingLayout",
    "Cell",
    "DoorSpec",
    "FurnitureBox",
    "LayoutError",
    "MissingPatch",
    "Rect",
    "ScanParams",
    "SyntheticScan",
    "build_geometry",
    "default_layout",
    "ground_truth",
    "l_shaped_layout",
    "layout_rooms",
    "make_building_scan",
    "make_building_scan_detailed",
    "robot_trajectory",
    "write_scan",
]

# Surface kinds of the sampled points (``SyntheticScan.kind``).
FLOOR, CEILING, WALL, LINTEL, CLUTTER, OUTLIER = range(6)
KIND_NAMES = ("floor", "ceiling", "wall", "lintel", "clutter", "outlier")

Rect = tuple[float, float, float, float]  # x0, y0, x1, y1 (m)

#: Geometric tolerance (m) for deciding that two cell edges touch / are collinear.
_EPS = 1e-6


class LayoutError(ValueError):
    """A building layout that cannot be built (overlapping cells, a door on no shared wall)."""


@dataclass(frozen=True)
class Cell:
    """An axis-aligned rectangle between wall centre lines (m), owned by ``structure``."""

    structure: str
    rect: Rect


@dataclass(frozen=True)
class DoorSpec:
    """A door in the wall shared by structures ``a`` and ``b``.

    ``position`` (0..1) places the door centre along the longest wall piece the two share,
    between ``door_margin_m`` from either end; ``width_m`` overrides the layout's door width.
    """

    name: str
    a: str
    b: str
    position: float = 0.5
    width_m: float | None = None


@dataclass(frozen=True)
class BuildingLayout:
    """A floor: cells, the kind of each structure, doors and the building's dimensions.

    ``wall_thickness_m`` -- walls are this thick (m), centred on the cell edges;
    ``ceiling_height_m`` -- floor-to-ceiling height (m), also the walls' height;
    ``door_height_m`` -- height of the door gaps (m), < ceiling (the lintel above exists);
    ``door_width_m`` -- default clear width of a door (m);
    ``door_margin_m`` -- minimum distance (m) from a door's edge to the end of its wall piece.
    """

    name: str
    cells: tuple[Cell, ...]
    kinds: dict[str, StructureKind]
    doors: tuple[DoorSpec, ...]
    wall_thickness_m: float = 0.15
    ceiling_height_m: float = 2.8
    door_height_m: float = 2.1
    door_width_m: float = 0.9
    door_margin_m: float = 0.4

    @property
    def structure_names(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(c.structure for c in self.cells))


@dataclass(frozen=True)
class ScanParams:
    """Sensor and SLAM artefacts of a synthetic scan (all lengths in metres).

    ``noise_sigma_m`` -- standard deviation of the isotropic Gaussian sensor noise;
    ``outlier_fraction`` -- fraction of all points that are uniform outliers;
    ``outlier_margin_m`` -- outliers fill the floor's bounding box grown by this (x, y and z);
    ``density_falloff_m`` -- e-folding distance of the keep probability from the trajectory;
    ``min_keep`` -- keep probability far from the trajectory (0..1);
    ``density_grid_m`` -- cell size of the distance-to-trajectory raster;
    ``n_missing_patches`` -- number of holes in wall faces;
    ``missing_patch_length_m`` / ``missing_patch_height_m`` -- (min, max) size of a hole;
    ``clutter`` -- whether to furnish the rooms (desks, cabinets, shelves);
    ``desks_per_room`` / ``cabinets_per_room`` / ``shelves_per_room`` -- (min, max) counts;
    ``clutter_door_clearance_m`` -- furniture keeps this far from doors;
    ``chunk_points`` -- candidates drawn per vectorised batch (memory bound).
    """

    noise_sigma_m: float = 0.01
    outlier_fraction: float = 0.0005
    outlier_margin_m: float = 0.5
    density_falloff_m: float = 2.0
    min_keep: float = 0.2
    density_grid_m: float = 0.1
    n_missing_patches: int = 12
    missing_patch_length_m: tuple[float, float] = (0.4, 1.2)
    missing_patch_height_m: tuple[float, float] = (0.3, 1.0)
    clutter: bool = True
    desks_per_room: tuple[int, int] = (1, 3)
    cabinets_per_room: tuple[int, int] = (0, 2)
    shelves_per_room: tuple[int, int] = (0, 1)
    clutter_door_clearance_m: float = 1.0
    chunk_points: int = 1_000_000


@dataclass(frozen=True)
class FurnitureBox:
    """An axis-aligned furniture box on the floor: footprint ``rect`` (m), height (m)."""

    kind: str
    room: str
    rect: Rect
    height_m: float


@dataclass(frozen=True)
class MissingPatch:
    """A hole in a wall face: the floor segment ``start``-``end`` (m) between ``z0``/``z1``."""

    start: tuple[float, float]
    end: tuple[float, float]
    z0: float
    z1: float


@dataclass(frozen=True)
class SyntheticScan:
    """A scan with everything the generator knows: points (N, 3) m, the surface kind of each
    point (``KIND_NAMES``), the ground-truth floor plan, the robot trajectory (K, 2) m, the
    furniture and the holes."""

    points: np.ndarray
    kind: np.ndarray
    truth: FloorPlan
    trajectory: np.ndarray
    furniture: tuple[FurnitureBox, ...]
    missing: tuple[MissingPatch, ...]
    layout: BuildingLayout


# --------------------------------------------------------------------------------------------
# layouts


def _partition(total: float, widths: np.ndarray) -> np.ndarray:
    """Boundaries 0..total of consecutive widths scaled to sum to ``total``, rounded to 1 cm."""
    b = np.concatenate([[0.0], np.cumsum(widths)]) * (total / float(np.sum(widths)))
    b = np.round(b, 2)
    b[-1] = total
    return b


def layout_rooms(
    n_rooms: int = 10,
    *,
    n_corridors: int = 1,
    l_shaped: bool = False,
    room_width_m: tuple[float, float] = (3.0, 5.0),
    room_depth_m: float = 5.0,
    corridor_width_m: float = 2.2,
    layout_seed: int = 0,
    name: str | None = None,
    **dims: float,
) -> BuildingLayout:
    """Offices along straight corridors, all along x.

    One corridor: a row of offices below it, the corridor, a row above it. Two corridors: rows
    of offices / corridor 1 / two back-to-back rows of offices / corridor 2 / offices, the
    corridors joined at the east end by a short connecting corridor (``corridor_3``) with a
    double door (twice the door width, at most what the corridor end wall holds) at each end.
    Office widths (m between wall centre lines) are drawn uniformly from ``room_width_m``
    (seeded by ``layout_seed``) and scaled so every row has the same length; all offices are
    ``room_depth_m`` deep; corridors are ``corridor_width_m`` wide. Every office has one door
    into its corridor (at a seeded position along its corridor wall), the middle rows of the
    two-corridor floor too (into the nearer corridor).

    ``l_shaped=True`` makes the last office of the first row an L: it takes the east end of
    corridor 1 (east of 40 % of the office's width), and the office across the corridor end
    opens into it (one corridor only).

    ``dims`` are passed to :class:`BuildingLayout` (``wall_thickness_m``, ``ceiling_height_m``,
    ``door_height_m``, ``door_width_m``, ``door_margin_m``).
    """
    if n_corridors not in (1, 2):
        raise LayoutError(f"n_corridors must be 1 or 2, got {n_corridors}")
    if l_shaped and n_corridors != 1:
        raise LayoutError("l_shaped=True is made for one corridor (n_corridors=1)")
    n_rows = 2 if n_corridors == 1 else 4
    if n_rooms < n_rows:
        raise LayoutError(f"{n_corridors} corridor(s) need at least {n_rows} rooms, got {n_rooms}")
    rng = np.random.default_rng(layout_seed)
    per_row = [n_rooms // n_rows + (1 if r < n_rooms % n_rows else 0) for r in range(n_rows)]
    widths = [rng.uniform(*room_width_m, size=k) for k in per_row]
    length = round(float(max(np.sum(w) for w in widths)), 2)
    if n_corridors == 2:
        length += corridor_width_m  # room for the connecting corridor at the east end
    # rows from south to north: (kind, depth); office rows carry their index into ``widths``
    if n_corridors == 1:
        rows = [("office", 0), ("corridor_1", None), ("office", 1)]
    else:
        rows = [
            ("office", 0),
            ("corridor_1", None),
            ("office", 1),
            ("office", 2),
            ("corridor_2", None),
            ("office", 3),
        ]
    cells: list[Cell] = []
    kinds: dict[str, StructureKind] = {}
    doors: list[DoorSpec] = []
    y = 0.0
    room_no = 0
    corridor_of_row = {}
    row_bounds: dict[int, tuple[float, float, np.ndarray]] = {}
    for i, (what, idx) in enumerate(rows):
        depth = corridor_width_m if what.startswith("corridor") else room_depth_m
        if what.startswith("corridor"):
            x1 = length - corridor_width_m if n_corridors == 2 else length
            cells.append(Cell(what, (0.0, y, x1, y + depth)))
            kinds[what] = "corridor"
        else:
            if n_corridors == 1:
                xs = _partition(length, widths[idx])
            else:
                # offices span the corridors' length; the outer rows' last office also runs
                # past the connector, so it still shares most of its wall with its corridor
                xs = _partition(length - corridor_width_m, widths[idx])
                if i in (0, len(rows) - 1):
                    xs[-1] = length
            row_bounds[i] = (y, y + depth, xs)
            # the corridor an office row opens into: the adjacent corridor row
            below_or_above = i + 1 if i + 1 < len(rows) and rows[i + 1][0] != "office" else i - 1
            corridor_of_row[i] = rows[below_or_above][0]
            for k in range(len(xs) - 1):
                room_no += 1
                rname = f"room_{room_no}"
                cells.append(Cell(rname, (float(xs[k]), y, float(xs[k + 1]), y + depth)))
                kinds[rname] = "room"
                doors.append(
                    DoorSpec(
                        f"door_{room_no}",
                        rname,
                        corridor_of_row[i],
                        position=float(rng.choice([0.15, 0.5, 0.85])),
                    )
                )
        y += depth
    if n_corridors == 2:
        c1 = next(c for c in cells if c.structure == "corridor_1").rect
        c2 = next(c for c in cells if c.structure == "corridor_2").rect
        # connector between the corridors at the east end, beside the middle rows
        cells.append(Cell("corridor_3", (c1[2], c1[1], length, c2[3])))
        kinds["corridor_3"] = "corridor"
        # a double door, as wide as the corridor end wall allows
        wide = min(
            2.0 * dims.get("door_width_m", BuildingLayout.door_width_m),
            corridor_width_m
            - dims.get("wall_thickness_m", BuildingLayout.wall_thickness_m)
            - 2.0 * dims.get("door_margin_m", BuildingLayout.door_margin_m)
            - 0.05,
        )
        # corridors 1 and 2 end against the connector's west wall; the double doors go there
        doors.append(DoorSpec(f"door_{room_no + 1}", "corridor_1", "corridor_3", 0.5, wide))
        doors.append(DoorSpec(f"door_{room_no + 2}", "corridor_2", "corridor_3", 0.5, wide))
    if l_shaped:
        cells, doors = _make_l(cells, doors, row_bounds)
    label = name or (
        f"{n_rooms}-rooms-{n_corridors}-corridor{'s' if n_corridors == 2 else ''}"
        + ("-L" if l_shaped else "")
    )
    return BuildingLayout(label, tuple(cells), kinds, tuple(doors), **dims)


def _make_l(
    cells: list[Cell],
    doors: list[DoorSpec],
    row_bounds: dict[int, tuple[float, float, np.ndarray]],
) -> tuple[list[Cell], list[DoorSpec]]:
    """Turn the last office of row 0 into an L that takes the east end of corridor 1 (east of
    40 % of the office's width); the office across the corridor end opens into the L."""
    y0 = row_bounds[0][0]
    first = [c for c in cells if c.rect[1] == y0 and c.structure.startswith("room_")]
    l_room = max(first, key=lambda c: c.rect[0])
    # the L takes the corridor east of 40 % of its width: a notch where corridor and L meet
    cut = round(l_room.rect[0] + 0.4 * (l_room.rect[2] - l_room.rect[0]), 2)
    out: list[Cell] = []
    for c in cells:
        if c.structure == "corridor_1":
            x0, cy0, x1, cy1 = c.rect
            out.append(Cell("corridor_1", (x0, cy0, cut, cy1)))
            out.append(Cell(l_room.structure, (cut, cy0, x1, cy1)))
        else:
            out.append(c)
    # the office across the corridor end: the last office of row 2 (the row above corridor 1)
    ya = row_bounds[2][0]
    across = [c for c in out if c.rect[1] == ya and c.structure.startswith("room_")]
    # the office across the corridor end faces only the L: it starts at the cut
    last = max(across, key=lambda c: c.rect[0])
    neighbour = next(c for c in across if abs(c.rect[2] - last.rect[0]) < _EPS)
    if cut - neighbour.rect[0] < 1.5 or last.rect[2] - cut < 1.5:
        raise LayoutError("L-shaped layout: an office across the corridor end would be < 1.5 m")
    fixed: list[Cell] = []
    for c in out:
        if c == last:
            fixed.append(Cell(c.structure, (cut, c.rect[1], c.rect[2], c.rect[3])))
        elif c == neighbour:
            fixed.append(Cell(c.structure, (c.rect[0], c.rect[1], cut, c.rect[3])))
        else:
            fixed.append(c)
    new_doors = []
    for d in doors:
        if d.a == l_room.structure:
            # the L opens into the corridor through the corridor's east end wall
            new_doors.append(DoorSpec(d.name, d.a, "corridor_1", 0.5, d.width_m))
        elif d.a == last.structure:
            new_doors.append(DoorSpec(d.name, d.a, l_room.structure, d.position, d.width_m))
        else:
            new_doors.append(d)
    return fixed, new_doors


def default_layout() -> BuildingLayout:
    """The default floor: 10 rectangular offices (5 on each side) along one corridor."""
    return layout_rooms(10, name="default-10-rooms")


def l_shaped_layout() -> BuildingLayout:
    """10 offices along one corridor, the last south office an L taking the corridor's end."""
    return layout_rooms(10, l_shaped=True, name="l-shaped-10-rooms")


# --------------------------------------------------------------------------------------------
# geometry from the layout


@dataclass(frozen=True)
class _Geometry:
    walls: tuple[WallSegment, ...]
    free: dict[str, Polygon]
    passages: dict[str, Polygon]  # door name -> gap through the wall
    openings: tuple[Opening, ...]


def _shared_edge(a: Rect, b: Rect) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The segment two touching rectangles share (positive length), or None."""
    east, west = abs(a[2] - b[0]) < _EPS, abs(a[0] - b[2]) < _EPS  # a's east/west edge on b
    if east or west:
        x = a[2] if east else a[0]
        y0, y1 = max(a[1], b[1]), min(a[3], b[3])
        if y1 - y0 > _EPS:
            return (x, y0), (x, y1)
    north, south = abs(a[3] - b[1]) < _EPS, abs(a[1] - b[3]) < _EPS
    if north or south:
        y = a[3] if north else a[1]
        x0, x1 = max(a[0], b[0]), min(a[2], b[2])
        if x1 - x0 > _EPS:
            return (x0, y), (x1, y)
    return None


def _merge_pieces(pieces: list[tuple[tuple[float, float], tuple[float, float]]]):
    """Merge collinear touching axis-aligned segments into maximal segments."""
    groups: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for (x0, y0), (x1, y1) in pieces:
        if abs(x0 - x1) < _EPS:  # vertical, along y
            groups.setdefault(("v", round(x0, 6)), []).append((min(y0, y1), max(y0, y1)))
        else:
            groups.setdefault(("h", round(y0, 6)), []).append((min(x0, x1), max(x0, x1)))
    merged = []
    for (axis, c), spans in sorted(groups.items()):
        spans.sort()
        cur = list(spans[0])
        for lo, hi in [*spans[1:], (math.inf, math.inf)]:
            if lo <= cur[1] + _EPS:
                cur[1] = max(cur[1], hi)
                continue
            if axis == "v":
                merged.append(((c, cur[0]), (c, cur[1])))
            else:
                merged.append(((cur[0], c), (cur[1], c)))
            cur = [lo, hi]
    return merged


def build_geometry(layout: BuildingLayout) -> _Geometry:
    """Walls, free space, door passages and openings of a layout (see the module doc)."""
    cells = layout.cells
    rects = [box(*c.rect) for c in cells]
    for i in range(len(rects)):
        for j in range(i + 1, len(rects)):
            if rects[i].intersection(rects[j]).area > _EPS:
                raise LayoutError(
                    f"layout {layout.name!r}: cells of {cells[i].structure} and "
                    f"{cells[j].structure} overlap"
                )
    pieces = []
    shared: dict[frozenset[str], list] = {}
    for i in range(len(cells)):
        for j in range(i + 1, len(cells)):
            if cells[i].structure == cells[j].structure:
                continue
            e = _shared_edge(cells[i].rect, cells[j].rect)
            if e is not None:
                pieces.append(e)
                shared.setdefault(frozenset((cells[i].structure, cells[j].structure)), []).append(e)
    outline = unary_union(rects)
    if not isinstance(outline, Polygon) or outline.interiors:
        raise LayoutError(f"layout {layout.name!r}: the cells must form one simply connected floor")
    coords = np.asarray(outline.exterior.coords)
    pieces += [((a[0], a[1]), (b[0], b[1])) for a, b in itertools.pairwise(coords)]
    merged = _merge_pieces(pieces)
    h = layout.wall_thickness_m / 2.0
    wall_body = unary_union(
        [LineString(s).buffer(h, cap_style="square", join_style="mitre") for s in merged]
    )
    free = {}
    for s in layout.structure_names:
        area = unary_union([r for r, c in zip(rects, cells, strict=True) if c.structure == s])
        poly = area.difference(wall_body)
        if not isinstance(poly, Polygon):
            raise LayoutError(f"layout {layout.name!r}: free space of {s} is not one polygon")
        # snap to a micrometre grid and drop collinear vertices left by the cell union
        free[s] = shapely.simplify(shapely.set_precision(poly, 1e-6), 1e-9)
    passages, openings = {}, []
    for d in layout.doors:
        edges = shared.get(frozenset((d.a, d.b)))
        if not edges:
            raise LayoutError(
                f"layout {layout.name!r}: door {d.name}: {d.a} and {d.b} share no wall"
            )
        (x0, y0), (x1, y1) = max(edges, key=lambda e: math.dist(*e))
        width = d.width_m or layout.door_width_m
        length = math.dist((x0, y0), (x1, y1))
        room = length - 2 * (h + layout.door_margin_m) - width
        if room < -_EPS:
            raise LayoutError(
                f"layout {layout.name!r}: door {d.name} ({width} m) does not fit the "
                f"{length:.2f} m wall between {d.a} and {d.b}"
            )
        t = (h + layout.door_margin_m + width / 2 + d.position * room) / length
        cx, cy = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        s = (cx - ux * width / 2, cy - uy * width / 2)
        e = (cx + ux * width / 2, cy + uy * width / 2)
        passages[d.name] = LineString([s, e]).buffer(h, cap_style="flat")
        openings.append(Opening(d.name, (d.a, d.b), s, e))
    walls = tuple(
        WallSegment(f"wall_{k + 1}", s, e, 0.0, layout.ceiling_height_m)
        for k, (s, e) in enumerate(merged)
    )
    return _Geometry(walls, free, passages, tuple(openings))


def ground_truth(layout: BuildingLayout) -> FloorPlan:
    """The layout's floor plan: merged wall centre lines, free-space polygons, doors."""
    g = build_geometry(layout)
    structures = tuple(Structure(s, layout.kinds[s], g.free[s]) for s in layout.structure_names)
    meta = {
        "source": "kg.synthetic.scan",
        "layout": layout.name,
        "wall_thickness_m": layout.wall_thickness_m,
        "ceiling_height_m": layout.ceiling_height_m,
        "door_height_m": layout.door_height_m,
    }
    return FloorPlan(g.walls, structures, g.openings, "", meta)


# --------------------------------------------------------------------------------------------
# surfaces as parallelograms  o + u a + v b,  u, v in [0, 1)


@dataclass
class _Surfaces:
    o: list = field(default_factory=list)
    a: list = field(default_factory=list)
    b: list = field(default_factory=list)
    kind: list = field(default_factory=list)

    def add(self, o, a, b, kind: int) -> None:
        self.o.append(o)
        self.a.append(a)
        self.b.append(b)
        self.kind.append(kind)

    def arrays(self):
        return (
            np.asarray(self.o, float),
            np.asarray(self.a, float),
            np.asarray(self.b, float),
            np.asarray(self.kind, np.int8),
        )


def _rectangles(poly: Polygon | MultiPolygon) -> list[Rect]:
    """Decompose a rectilinear polygon into disjoint axis-aligned rectangles (the grid of its
    vertex coordinates, cells whose centre lies inside)."""
    xs = np.unique(np.round(shapely.get_coordinates(poly)[:, 0], 9))
    ys = np.unique(np.round(shapely.get_coordinates(poly)[:, 1], 9))
    cx, cy = np.meshgrid((xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2, indexing="ij")
    inside = shapely.contains_xy(poly, cx, cy)
    i, j = np.nonzero(inside)
    return [(xs[a], ys[b], xs[a + 1], ys[b + 1]) for a, b in zip(i, j, strict=True)]


def _boundary_edges(poly: Polygon | MultiPolygon) -> list[tuple[np.ndarray, np.ndarray]]:
    polys = poly.geoms if isinstance(poly, MultiPolygon) else [poly]
    out = []
    for p in polys:
        for ring in [p.exterior, *p.interiors]:
            c = np.asarray(ring.coords)
            out += [(c[k], c[k + 1]) for k in range(len(c) - 1)]
    return out


def _surfaces(layout: BuildingLayout, g: _Geometry, furniture: Sequence[FurnitureBox]):
    s = _Surfaces()
    zc, zd = layout.ceiling_height_m, layout.door_height_m
    free = unary_union(list(g.free.values()))
    with_doors = unary_union([free, *g.passages.values()])
    for x0, y0, x1, y1 in _rectangles(with_doors):
        s.add((x0, y0, 0.0), (x1 - x0, 0, 0), (0, y1 - y0, 0), FLOOR)
    for x0, y0, x1, y1 in _rectangles(free):
        s.add((x0, y0, zc), (x1 - x0, 0, 0), (0, y1 - y0, 0), CEILING)
    for p in g.passages.values():
        for x0, y0, x1, y1 in _rectangles(p):
            s.add((x0, y0, zd), (x1 - x0, 0, 0), (0, y1 - y0, 0), LINTEL)
    for p0, p1 in _boundary_edges(with_doors):
        s.add((p0[0], p0[1], 0.0), (p1[0] - p0[0], p1[1] - p0[1], 0), (0, 0, zd), WALL)
    for p0, p1 in _boundary_edges(free):
        s.add((p0[0], p0[1], zd), (p1[0] - p0[0], p1[1] - p0[1], 0), (0, 0, zc - zd), WALL)
    for f in furniture:
        x0, y0, x1, y1 = f.rect
        hgt = f.height_m
        s.add((x0, y0, hgt), (x1 - x0, 0, 0), (0, y1 - y0, 0), CLUTTER)
        for (ax, ay), (bx, by) in (
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        ):
            s.add((ax, ay, 0.0), (bx - ax, by - ay, 0), (0, 0, hgt), CLUTTER)
    return s.arrays()


# --------------------------------------------------------------------------------------------
# furniture, trajectory, holes


#: name -> ((width, depth) range in m, height range in m, against a wall?)
_FURNITURE = {
    "desk": (((1.2, 1.6), (0.6, 0.8)), (0.72, 0.78), False),
    "cabinet": (((0.6, 1.0), (0.4, 0.5)), (0.9, 1.3), True),
    "shelf": (((0.8, 1.2), (0.3, 0.4)), (1.9, 2.2), True),
}


def _furnish(
    layout: BuildingLayout, g: _Geometry, params: ScanParams, rng: np.random.Generator
) -> tuple[FurnitureBox, ...]:
    """Random non-overlapping boxes in each room (not corridors), clear of the doors; cabinets
    and shelves stand against a wall (touching the wall face)."""
    if not params.clutter:
        return ()
    door_zone = unary_union(
        [p.buffer(params.clutter_door_clearance_m) for p in g.passages.values()]
    )
    boxes: list[FurnitureBox] = []
    for sname in layout.structure_names:
        if layout.kinds[sname] != "room":
            continue
        room = g.free[sname]
        placed: list[Polygon] = []
        bx0, by0, bx1, by1 = room.bounds
        for kind, counts in (
            ("shelf", params.shelves_per_room),
            ("cabinet", params.cabinets_per_room),
            ("desk", params.desks_per_room),
        ):
            (wr, dr), hr, at_wall = _FURNITURE[kind]
            for _ in range(int(rng.integers(counts[0], counts[1] + 1))):
                for _attempt in range(30):  # rejection placement, bounded
                    w, d = rng.uniform(*wr), rng.uniform(*dr)
                    if at_wall:
                        side = int(rng.integers(4))
                        if side in (0, 1):  # south / north wall, long side along x
                            x = bx0 + rng.random() * (bx1 - bx0 - w)
                            y = by0 if side == 0 else by1 - d
                            r = (x, y, x + w, y + d)
                        else:  # west / east wall, long side along y
                            yy = by0 + rng.random() * (by1 - by0 - w)
                            xx = bx0 if side == 2 else bx1 - d
                            r = (xx, yy, xx + d, yy + w)
                    else:  # free-standing, 0.3 m from the walls
                        if rng.random() < 0.5:
                            w, d = d, w
                        x = bx0 + 0.3 + rng.random() * (bx1 - bx0 - w - 0.6)
                        y = by0 + 0.3 + rng.random() * (by1 - by0 - d - 0.6)
                        r = (x, y, x + w, y + d)
                    # a box that does not fit lands partly outside and is rejected below
                    fp = box(*r)
                    if (
                        room.covers(fp)
                        and not fp.intersects(door_zone)
                        and not any(fp.buffer(0.1).intersects(q) for q in placed)
                    ):
                        placed.append(fp)
                        boxes.append(FurnitureBox(kind, sname, r, float(rng.uniform(*hr))))
                        break
    return tuple(boxes)


def robot_trajectory(layout: BuildingLayout, truth: FloorPlan | None = None) -> np.ndarray:
    """The robot's tour (K, 2) m: a depth-first walk of the topological map from the first
    corridor; through each door it goes to a point in front of the door on either side (on the
    corridor's centre line for a corridor), then to the centre of the room beyond, and back."""
    plan = truth or ground_truth(layout)
    adj: dict[str, list[Opening]] = {s.name: [] for s in plan.structures}
    for o in plan.openings:
        adj[o.between[0]].append(o)
        adj[o.between[1]].append(o)
    start = next((s.name for s in plan.structures if s.kind == "corridor"), plan.structures[0].name)

    def front(o: Opening, side: str) -> np.ndarray:
        c = (np.asarray(o.start) + np.asarray(o.end)) / 2
        d = np.asarray(o.end) - np.asarray(o.start)
        n = np.array([-d[1], d[0]]) / np.hypot(*d)
        poly = plan.structure(side).polygon
        # the side's normal direction: the one whose probe lands in the structure
        if not poly.contains(shapely.Point(c + 0.5 * n)):
            n = -n
        x0, y0, x1, y1 = poly.bounds
        extent = (y1 - y0) if abs(n[1]) > 0.5 else (x1 - x0)
        return c + n * min(extent / 2, 1.5)

    def centre(name: str) -> np.ndarray:
        poly = plan.structure(name).polygon
        p = poly.centroid
        if not poly.contains(p):
            p = poly.representative_point()
        return np.array([p.x, p.y])

    path: list[np.ndarray] = []
    seen = {start}

    def visit(s: str, here: np.ndarray) -> None:
        for o in sorted(adj[s], key=lambda o: (o.start[0] + o.end[0], o.start[1] + o.end[1])):
            other = o.between[1] if o.between[0] == s else o.between[0]
            if other in seen:
                continue
            seen.add(other)
            c = (np.asarray(o.start) + np.asarray(o.end)) / 2
            a, b = front(o, s), front(o, other)
            path.extend([a, c, b])
            if plan.structure(other).kind == "room":
                path.append(centre(other))
            visit(other, b)
            path.extend([b, c, a])

    first = plan.structure(start).polygon
    x0, y0, x1, y1 = first.bounds
    p0 = (
        np.array([x0 + 0.5, (y0 + y1) / 2])
        if x1 - x0 >= y1 - y0
        else np.array([(x0 + x1) / 2, y0 + 0.5])
    )
    path.append(p0)
    visit(start, p0)
    return np.asarray(path, float)


def _distance_raster(traj: np.ndarray, bounds: Rect, cell_m: float):
    """Distance (m) from each cell of a raster over ``bounds`` to the trajectory polyline."""
    x0, y0, x1, y1 = bounds
    nx, ny = math.ceil((x1 - x0) / cell_m) + 1, math.ceil((y1 - y0) / cell_m) + 1
    seg = np.diff(traj, axis=0)
    steps = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / (cell_m / 2)).astype(int))
    rep = np.repeat(np.arange(len(seg)), steps)
    frac = (np.arange(len(rep)) - np.repeat(np.cumsum(steps) - steps, steps)) / np.repeat(
        steps, steps
    )
    pts = np.vstack([traj[rep] + frac[:, None] * seg[rep], traj[-1:]])
    ix = np.clip(((pts[:, 0] - x0) / cell_m).astype(int), 0, nx - 1)
    iy = np.clip(((pts[:, 1] - y0) / cell_m).astype(int), 0, ny - 1)
    free = np.ones((nx, ny), bool)
    free[ix, iy] = False
    return ndimage.distance_transform_edt(free) * cell_m


def _missing_patches(s_o, s_a, s_b, s_kind, params: ScanParams, rng: np.random.Generator):
    """Holes: (surface index, u0, u1, v0, v1) on wall faces chosen by area."""
    walls = np.flatnonzero(s_kind == WALL)
    length = np.hypot(s_a[walls, 0], s_a[walls, 1])
    ok = walls[length >= 1.5 * params.missing_patch_length_m[1]]
    if params.n_missing_patches <= 0 or ok.size == 0:
        return np.empty((0, 5)), ()
    area = np.hypot(s_a[ok, 0], s_a[ok, 1]) * s_b[ok, 2]
    idx = rng.choice(ok, size=params.n_missing_patches, p=area / area.sum())
    ln = np.hypot(s_a[idx, 0], s_a[idx, 1])
    ht = s_b[idx, 2]
    pl = rng.uniform(*params.missing_patch_length_m, size=idx.size)
    ph = np.minimum(rng.uniform(*params.missing_patch_height_m, size=idx.size), ht)
    u0 = rng.uniform(0, 1, idx.size) * (ln - pl) / ln
    v0 = rng.uniform(0, 1, idx.size) * (ht - ph) / ht
    holes = np.column_stack([idx, u0, u0 + pl / ln, v0, v0 + ph / ht])
    patches = tuple(
        MissingPatch(
            tuple(s_o[i, :2] + u0_ * s_a[i, :2]),
            tuple(s_o[i, :2] + u1_ * s_a[i, :2]),
            float(s_o[i, 2] + v0_ * s_b[i, 2]),
            float(s_o[i, 2] + v1_ * s_b[i, 2]),
        )
        for i, u0_, u1_, v0_, v1_ in zip(
            idx, holes[:, 1], holes[:, 2], holes[:, 3], holes[:, 4], strict=True
        )
    )
    return holes, patches


# --------------------------------------------------------------------------------------------
# the scan


def make_building_scan_detailed(
    seed: int = 0,
    *,
    layout: BuildingLayout | None = None,
    n_points: int = 1_000_000,
    params: ScanParams | None = None,
    millimetres: bool = False,
) -> SyntheticScan:
    """A seeded synthetic scan of ``layout`` (default: :func:`default_layout`) with exactly
    ``n_points`` points, and everything the generator knows (see the module doc)."""
    if n_points < 0:
        raise ValueError(f"n_points must be >= 0, got {n_points}")
    layout = layout or default_layout()
    params = params or ScanParams()
    rng = np.random.default_rng(seed)
    g = build_geometry(layout)
    truth = ground_truth(layout)
    furniture = _furnish(layout, g, params, rng)
    s_o, s_a, s_b, s_kind = _surfaces(layout, g, furniture)
    area = np.linalg.norm(np.cross(s_a, s_b), axis=1)
    cdf = np.cumsum(area) / area.sum()
    traj = robot_trajectory(layout, truth)
    bx0, by0, bx1, by1 = unary_union([box(*c.rect) for c in layout.cells]).bounds
    grid_origin = (bx0 - 1.0, by0 - 1.0)
    dist = _distance_raster(
        traj, (bx0 - 1.0, by0 - 1.0, bx1 + 1.0, by1 + 1.0), params.density_grid_m
    )
    keep_p = params.min_keep + (1.0 - params.min_keep) * np.exp(-dist / params.density_falloff_m)
    holes, patches = _missing_patches(s_o, s_a, s_b, s_kind, params, rng)

    n_out = round(n_points * params.outlier_fraction)
    n_surf = n_points - n_out
    # filled in place, batch by batch: the only full-size arrays are the result
    points = np.empty((n_points, 3))
    kind = np.empty(n_points, np.int8)
    hole_surfaces = np.unique(holes[:, 0]).astype(np.intp)
    have = 0
    accept = 0.5  # running estimate of the keep rate, sizes the next batch
    while have < n_surf:
        m = int(min(params.chunk_points, max(10_000, 1.1 * (n_surf - have) / accept)))
        idx = np.minimum(np.searchsorted(cdf, rng.random(m), side="right"), len(cdf) - 1)
        uv = rng.random((m, 2))
        pts = s_o[idx]
        pts += uv[:, :1] * s_a[idx]
        pts += uv[:, 1:] * s_b[idx]
        ix = ((pts[:, 0] - grid_origin[0]) / params.density_grid_m).astype(np.intp)
        iy = ((pts[:, 1] - grid_origin[1]) / params.density_grid_m).astype(np.intp)
        keep = rng.random(m) < keep_p[ix, iy]
        on_hole_face = np.flatnonzero(np.isin(idx, hole_surfaces))
        hu, hv, hi_ = uv[on_hole_face, 0], uv[on_hole_face, 1], idx[on_hole_face]
        for sidx, u0, u1, v0, v1 in holes:
            inside = (hi_ == int(sidx)) & (hu >= u0) & (hu < u1) & (hv >= v0) & (hv < v1)
            keep[on_hole_face[inside]] = False
        accept = max(float(keep.mean()), 0.01)
        sel = np.flatnonzero(keep)[: n_surf - have]
        k = len(sel)
        points[have : have + k] = pts[sel]
        points[have : have + k] += rng.normal(0.0, params.noise_sigma_m, size=(k, 3))
        kind[have : have + k] = s_kind[idx[sel]]
        have += k
    mg = params.outlier_margin_m
    lo = np.array([bx0 - mg, by0 - mg, -mg])
    hi = np.array([bx1 + mg, by1 + mg, layout.ceiling_height_m + mg])
    points[n_surf:] = lo + rng.random((n_out, 3)) * (hi - lo)
    kind[n_surf:] = OUTLIER
    # interleave the outliers with the rest (a SLAM map has no order to rely on): swap them with
    # random surface points; the surface points are i.i.d. draws, so any order of them is random
    if n_out and n_surf:
        pos = rng.choice(n_surf, size=min(n_out, n_surf), replace=False)
        tail = np.arange(n_surf, n_surf + len(pos))
        points[pos], points[tail] = points[tail], points[pos].copy()
        kind[pos], kind[tail] = kind[tail], kind[pos].copy()
    if millimetres:
        points *= 1000.0
    meta = dict(truth.meta)
    meta.update(
        seed=seed,
        n_points=n_points,
        units="mm" if millimetres else "m",
        noise_sigma_m=params.noise_sigma_m,
        n_furniture=len(furniture),
        n_missing_patches=len(patches),
    )
    truth = FloorPlan(truth.walls, truth.structures, truth.openings, truth.reason, meta)
    return SyntheticScan(points, kind, truth, traj, furniture, patches, layout)


def make_building_scan(
    seed: int = 0,
    *,
    layout: BuildingLayout | None = None,
    n_points: int = 1_000_000,
    params: ScanParams | None = None,
    millimetres: bool = False,
) -> tuple[np.ndarray, FloorPlan]:
    """Points (``n_points``, 3) float64 (m, map frame, z up; mm with ``millimetres``) of a
    synthetic office floor, and its ground-truth floor plan (metres). Deterministic in
    ``seed``. See the module doc for what is simulated and :class:`ScanParams` for the knobs."""
    s = make_building_scan_detailed(
        seed, layout=layout, n_points=n_points, params=params, millimetres=millimetres
    )
    return s.points, s.truth


def write_scan(path: str | Path, points: np.ndarray) -> Path:
    """Write points to ``.xyz`` (text, ``x y z`` per line, numpy) or ``.ply``/``.pcd`` (open3d,
    binary). Returns the path."""
    path = Path(path)
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"{path}: points must be (N, 3), got {pts.shape}")
    suffix = path.suffix.lower()
    if suffix == ".xyz":
        np.savetxt(path, pts, fmt="%.5f")
    elif suffix in (".ply", ".pcd"):
        import open3d as o3d  # lazy: needs libusb at import

        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        if not o3d.io.write_point_cloud(str(path), pcd, write_ascii=False):
            raise OSError(f"{path}: open3d could not write the point cloud")
    else:
        raise ValueError(f"{path}: unknown point-cloud format {suffix!r} (use .xyz, .ply, .pcd)")
    return path
