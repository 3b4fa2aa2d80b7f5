"""Stage 4: rooms and corridors from the cells the fitted wall lines cut the floor into.

Suchan & Bhatt take the intersection points of the fitted lines as corners of candidate rooms
and corridors and select candidates by the wall segments projected onto them. Here the lines
(extended across the map) and the map's bounding box are noded into their arrangement; every
face of it is a candidate cell (a rectangle when the walls are orthogonal, a quadrilateral or
other convex polygon otherwise). Then:

1. **support profiles**: along each line, the wall points between ``support_band_low_m`` and
   ``support_band_high_m`` above the floor mark ``support_resolution_m`` bins as supported;
   gaps between supported bins are closed (a door does not merge the two spaces it joins)
   when they are at most ``max_open_doorway_m`` wide, or at most ``max_opening_width_m`` with
   wall points above the band over them (a lintel); a wider gap with nothing above it -- a
   corridor crossing the line of two collinear walls -- stays open;
2. a cell side (an edge of the arrangement, on one line) **separates** its two cells when at
   least ``min_side_support`` of it is supported after closing;
3. a cell is **free space** when at least ``min_cell_floor_coverage`` of its floor grid
   (``floor_grid_m``) holds floor points; a cloud with no floor points at all treats every
   cell inside the outermost walls as free;
4. free cells not separated by a supported side are **merged** (union-find) into one space,
   so L-shaped and other rectilinear spaces come out as unions of rectangles;
5. a space becomes a structure when its area is at least ``min_structure_area_m2`` and at
   least ``min_boundary_support`` of its boundary is supported (the paper's selection);
6. its polygon is the union of its cells minus the wall slabs between the observed faces,
   i.e. the free-space footprint between wall faces;
7. it is a **corridor** when its equivalent rectangle (same area A and perimeter P: sides the
   roots of x^2 - (P/2) x + A = 0) is at least ``corridor_min_elongation`` times longer than
   wide and at most ``corridor_max_width_m`` wide, else a **room**.

Limits: spaces are unions of arrangement cells, so curved walls come out as polygons of
straight lines; a space open to another over more than ``max_opening_width_m`` is merged with
it (an open-plan area is one structure).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon, box
from shapely.ops import polygonize, unary_union

from perception.floorplan.model import Structure
from perception.floorplan.params import DEFAULT_PARAMS, FloorPlanParams
from perception.floorplan.wall_clusters import WallLine
from perception.floorplan.walls import Levels, floor_grid

__all__ = [
    "Arrangement",
    "Spaces",
    "SupportProfile",
    "build_arrangement",
    "cell_floor_free",
    "classify",
    "close_gaps",
    "equivalent_rectangle",
    "line_arrangement",
    "merge_free_cells",
    "select_spaces",
    "side_support",
    "support_profiles",
    "supported_pieces",
    "wall_slabs",
]

#: Edges of the arrangement are matched between cells by their rounded end points (m).
_EDGE_DIGITS = 7


@dataclass(frozen=True)
class SupportProfile:
    """Support of one wall line in bins of ``resolution`` from ``t0``: raw and gap-closed."""

    t0: float
    resolution: float
    raw: np.ndarray
    closed: np.ndarray

    def fraction(self, ta: float, tb: float, *, closed: bool = True) -> float:
        """Supported fraction of the stretch [ta, tb] of the line."""
        lo, hi = sorted((ta, tb))
        mask = self.closed if closed else self.raw
        a = int(np.clip(np.floor((lo - self.t0) / self.resolution), 0, len(mask)))
        b = int(np.clip(np.ceil((hi - self.t0) / self.resolution), 0, len(mask)))
        span = max(int(np.ceil((hi - lo) / self.resolution)), 1)
        return float(mask[a:b].sum()) / span if b > a else 0.0


def close_gaps(
    mask: np.ndarray, max_gap_bins: int, bridged: np.ndarray | None = None, max_open_bins: int = -1
) -> np.ndarray:
    """``mask`` with runs of False between two True bins set True when the run is short.

    A run of at most ``max_open_bins`` bins is always closed; one of at most ``max_gap_bins``
    only where ``bridged`` (e.g. a lintel above the gap) holds over half of it. Without
    ``bridged``, every run up to ``max_gap_bins`` is closed.
    """
    out = mask.copy()
    idx = np.flatnonzero(mask)
    if len(idx) < 2:
        return out
    gaps = np.diff(idx) - 1
    for start, gap in zip(idx[:-1][gaps > 0], gaps[gaps > 0], strict=True):
        if gap > max_gap_bins:
            continue
        span = slice(start + 1, start + 1 + gap)
        if bridged is None or gap <= max_open_bins or bridged[span].mean() >= 0.5:
            out[span] = True
    return out


def support_profiles(
    lines: list[WallLine],
    points: np.ndarray,
    levels: Levels,
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> list[SupportProfile]:
    """The support profile of every wall line from its points in the support height band."""
    res = params.support_resolution_m
    low = levels.floor_z + params.support_band_low_m
    high = levels.floor_z + params.support_band_high_m
    profiles = []
    for line in lines:
        p = points[line.point_index]
        t0 = line.t_range[0] - res
        n_bins = int(np.ceil((line.t_range[1] - t0) / res)) + 2
        bins = np.clip(((p[:, :2] @ line.direction - t0) / res).astype(int), 0, n_bins - 1)
        raw = np.zeros(n_bins, dtype=bool)
        raw[bins[(p[:, 2] >= low) & (p[:, 2] <= high)]] = True
        lintel = np.zeros(n_bins, dtype=bool)
        lintel[bins[p[:, 2] > high]] = True
        closed = close_gaps(
            raw,
            int(np.floor(params.max_opening_width_m / res)),
            lintel,
            int(np.floor(params.max_open_doorway_m / res)),
        )
        profiles.append(SupportProfile(t0, res, raw, closed))
    return profiles


def supported_pieces(
    profile: SupportProfile, min_length_m: float
) -> tuple[tuple[float, float], ...]:
    """The (t0, t1) runs of gap-closed support at least ``min_length_m`` long: the wall's
    actual pieces (a corridor crossing the line of two collinear walls separates them)."""
    mask = np.concatenate([[False], profile.closed, [False]])
    edges = np.flatnonzero(np.diff(mask.astype(np.int8)))
    starts, stops = edges[0::2], edges[1::2]
    res = profile.resolution
    return tuple(
        (profile.t0 + a * res, profile.t0 + b * res)
        for a, b in zip(starts, stops, strict=True)
        if (b - a) * res >= min_length_m
    )


@dataclass(frozen=True)
class Arrangement:
    """The cells of the line arrangement and their shared sides.

    ``edges`` rows: (cell a, cell b or -1 for the map border, line index or -1, ta, tb,
    length); ``free[c]`` says whether cell c has floor evidence.
    """

    cells: list[Polygon]
    edges: np.ndarray
    free: np.ndarray
    bounds: tuple[float, float, float, float]


def line_arrangement(
    lines: list[WallLine], bounds: tuple[float, float, float, float]
) -> list[Polygon]:
    """Cells (faces) of the lines, extended across ``bounds``, and the bounding box."""
    frame = box(*bounds)
    reach = 2.0 * float(np.hypot(bounds[2] - bounds[0], bounds[3] - bounds[1]))
    centre = np.array([(bounds[0] + bounds[2]) / 2, (bounds[1] + bounds[3]) / 2])
    segs = []
    for line in lines:
        t_c = float(centre @ line.direction)
        a, b = line.point_at(t_c - reach), line.point_at(t_c + reach)
        segs.append(LineString([a, b]).intersection(frame))
    noded = unary_union([frame.exterior, *[s for s in segs if not s.is_empty]])
    return [c for c in polygonize(noded) if c.area > 1e-9]


def _edge_key(a: np.ndarray, b: np.ndarray) -> tuple[float, ...]:
    pa = (round(float(a[0]), _EDGE_DIGITS), round(float(a[1]), _EDGE_DIGITS))
    pb = (round(float(b[0]), _EDGE_DIGITS), round(float(b[1]), _EDGE_DIGITS))
    return (*min(pa, pb), *max(pa, pb))


def build_arrangement(
    lines: list[WallLine],
    floor_xy: np.ndarray,
    bounds: tuple[float, float, float, float],
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> Arrangement:
    """The arrangement's cells, the sides they share (with their line) and their free flag."""
    cells = line_arrangement(lines, bounds)
    normals = np.array([ln.normal for ln in lines]).reshape(-1, 2)
    offsets = np.array([ln.offset for ln in lines])
    directions = np.array([ln.direction for ln in lines]).reshape(-1, 2)
    owner: dict[tuple[float, ...], int] = {}
    rows: list[tuple[float, ...]] = []
    for ci, cell in enumerate(cells):
        ring = np.asarray(cell.exterior.coords)
        for a, b in itertools.pairwise(ring):
            key = _edge_key(a, b)
            if key in owner:
                rows.append((owner.pop(key), ci, *_edge_line(a, b, normals, offsets, directions)))
            else:
                owner[key] = ci
    for key, ci in owner.items():
        a, b = np.array(key[:2]), np.array(key[2:])
        rows.append((ci, -1, *_edge_line(a, b, normals, offsets, directions)))
    edges = np.array(rows, dtype=np.float64).reshape(-1, 6)
    return Arrangement(cells, edges, cell_floor_free(cells, floor_xy, bounds, params), bounds)


def _edge_line(
    a: np.ndarray, b: np.ndarray, normals: np.ndarray, offsets: np.ndarray, directions: np.ndarray
) -> tuple[float, float, float, float]:
    """(line index or -1, ta, tb, length) of the side a-b."""
    length = float(np.hypot(*(b - a)))
    if len(offsets) == 0:
        return -1.0, 0.0, 0.0, length
    mid = 0.5 * (a + b)
    dist = np.abs(normals @ mid - offsets)
    j = int(np.argmin(dist))
    if dist[j] > 1e-6 or abs(float(normals[j] @ (b - a))) > 1e-6 * max(length, 1e-9):
        return -1.0, 0.0, 0.0, length
    return float(j), float(directions[j] @ a), float(directions[j] @ b), length


def cell_floor_free(
    cells: list[Polygon],
    floor_xy: np.ndarray,
    bounds: tuple[float, float, float, float],
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> np.ndarray:
    """Free-space flag per cell: the covered fraction of its floor grid squares.

    Without any floor points, a cell is free unless it touches the map border.
    """
    frame = box(*bounds).exterior
    if len(floor_xy) == 0:
        return np.array([not c.intersects(frame) for c in cells], dtype=bool)
    g = params.floor_grid_m
    grid = floor_grid(floor_xy, bounds, g)
    xs = bounds[0] + (np.arange(grid.shape[0]) + 0.5) * g
    ys = bounds[1] + (np.arange(grid.shape[1]) + 0.5) * g
    free = np.zeros(len(cells), dtype=bool)
    for ci, cell in enumerate(cells):
        x0, y0, x1, y1 = cell.bounds
        i0, i1 = np.searchsorted(xs, [x0, x1])
        j0, j1 = np.searchsorted(ys, [y0, y1])
        gx, gy = np.meshgrid(xs[i0:i1], ys[j0:j1], indexing="ij")
        inside = shapely.contains_xy(cell, gx.ravel(), gy.ravel())
        if inside.sum() == 0:
            continue
        covered = grid[i0:i1, j0:j1].ravel()[inside]
        free[ci] = covered.mean() >= params.min_cell_floor_coverage
    return free


def _find(parent: np.ndarray, i: int) -> int:
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = int(parent[i])
    return i


def side_support(arr: Arrangement, profiles: list[SupportProfile]) -> np.ndarray:
    """Supported (gap-closed) fraction of each side of the arrangement (0 on the border)."""
    out = np.zeros(len(arr.edges))
    for k, (_, _, line, ta, tb, _) in enumerate(arr.edges):
        if line >= 0:
            out[k] = profiles[int(line)].fraction(ta, tb)
    return out


def merge_free_cells(
    arr: Arrangement, support: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS
) -> np.ndarray:
    """Space label per cell (-1 for cells that are not free): union of unseparated free cells."""
    parent = np.arange(len(arr.cells))
    for (a, b, *_), s in zip(arr.edges, support, strict=True):
        a, b = int(a), int(b)
        if b >= 0 and arr.free[a] and arr.free[b] and s < params.min_side_support:
            ra, rb = _find(parent, a), _find(parent, b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([_find(parent, i) for i in range(len(arr.cells))])
    labels = np.full(len(arr.cells), -1)
    free_roots = np.unique(roots[arr.free])
    labels[arr.free] = np.searchsorted(free_roots, roots[arr.free])
    return labels


def equivalent_rectangle(area: float, perimeter: float) -> tuple[float, float]:
    """(length, width) of the rectangle with the given area and perimeter."""
    half = perimeter / 2.0
    disc = max(half * half - 4.0 * area, 0.0)
    length = (half + np.sqrt(disc)) / 2.0
    return float(length), float(area / length) if length > 0 else 0.0


def classify(polygon: Polygon, params: FloorPlanParams = DEFAULT_PARAMS) -> str:
    """``"corridor"`` for an elongated, narrow space, else ``"room"``."""
    length, width = equivalent_rectangle(polygon.area, polygon.length)
    elongated = width > 0 and length / width >= params.corridor_min_elongation
    return "corridor" if elongated and width <= params.corridor_max_width_m else "room"


def wall_slabs(lines: list[WallLine]) -> Polygon | MultiPolygon:
    """The footprint between the outermost faces of every wall piece (empty for one face)."""
    slabs = []
    for line in lines:
        if line.thickness <= 0:
            continue
        half = 0.5 * line.thickness
        for t0, t1 in line.pieces:
            corners = [
                line.point_at(t0 - half, line.faces[0]),
                line.point_at(t1 + half, line.faces[0]),
                line.point_at(t1 + half, line.faces[-1]),
                line.point_at(t0 - half, line.faces[-1]),
            ]
            slabs.append(Polygon(corners))
    return unary_union(slabs) if slabs else Polygon()


def _largest(geom: Polygon | MultiPolygon) -> Polygon:
    if isinstance(geom, Polygon):
        return geom
    parts = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon)]
    return max(parts, key=lambda g: g.area) if parts else Polygon()


@dataclass(frozen=True)
class Spaces:
    """Selected structures with the arrangement behind them (for openings and plots)."""

    structures: list[Structure]
    regions: list[Polygon]
    arrangement: Arrangement
    side_support: np.ndarray
    cell_space: np.ndarray
    counts: dict[str, int]


def select_spaces(
    lines: list[WallLine],
    profiles: list[SupportProfile],
    floor_xy: np.ndarray,
    bounds: tuple[float, float, float, float],
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> Spaces:
    """Stage 4: the rooms and corridors of the arrangement of ``lines`` (see module doc)."""
    arr = build_arrangement(lines, floor_xy, bounds, params)
    support = side_support(arr, profiles)
    labels = merge_free_cells(arr, support, params)
    n_spaces = int(labels.max()) + 1 if len(labels) else 0
    counts = {"cells": len(arr.cells), "free_cells": int(arr.free.sum()), "spaces": n_spaces}
    # Boundary support per space: supported length of its sides to other spaces / the border.
    a, b = arr.edges[:, 0].astype(int), arr.edges[:, 1].astype(int)
    la = labels[a]
    lb = np.where(b >= 0, labels[np.maximum(b, 0)], -1)
    boundary = la != lb
    length = arr.edges[:, 5]
    total = np.zeros(n_spaces)
    held = np.zeros(n_spaces)
    for side_label in (la, lb):
        on = boundary & (side_label >= 0)
        np.add.at(total, side_label[on], length[on])
        np.add.at(held, side_label[on], (length * np.minimum(support, 1.0))[on])
    slabs = wall_slabs(lines)
    selected: list[tuple[Polygon, Polygon, int]] = []
    dropped_small = dropped_open = 0
    for s in range(n_spaces):
        region = unary_union([arr.cells[c] for c in np.flatnonzero(labels == s)])
        region = _largest(region)
        if region.area < params.min_structure_area_m2:
            dropped_small += 1
            continue
        if total[s] <= 0 or held[s] / total[s] < params.min_boundary_support:
            dropped_open += 1
            continue
        footprint = _largest(region.difference(slabs)) if not slabs.is_empty else region
        footprint = footprint.simplify(1e-6)
        if footprint.area < params.min_structure_area_m2:
            dropped_small += 1
            continue
        selected.append((region, footprint, s))
    counts.update(spaces_small=dropped_small, spaces_unsupported=dropped_open)
    # Deterministic names: by kind, then centroid y, then x.
    kinds = [classify(fp, params) for _, fp, _ in selected]
    order = sorted(
        range(len(selected)),
        key=lambda i: (
            kinds[i],
            round(selected[i][1].centroid.y, 3),
            round(selected[i][1].centroid.x, 3),
        ),
    )
    structures, regions = [], []
    serial = {"room": 0, "corridor": 0}
    cell_space = np.full(len(arr.cells), -1)
    for i in order:
        region, footprint, s = selected[i]
        serial[kinds[i]] += 1
        structures.append(Structure(f"{kinds[i]}_{serial[kinds[i]]}", kinds[i], footprint))
        regions.append(region)
        cell_space[labels == s] = len(structures) - 1
    counts.update(rooms=serial["room"], corridors=serial["corridor"])
    return Spaces(structures, regions, arr, support, cell_space, counts)
