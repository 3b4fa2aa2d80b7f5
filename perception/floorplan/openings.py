"""Openings (doors) as gaps in wall support between two structures, and the topological map.

An opening is a stretch of a wall line, inside the wall's supported extent, where no wall
point lies in the support height band (``support_band_low_m`` .. ``support_band_high_m``
above the floor) over a width between ``min_opening_width_m`` and ``max_opening_width_m``
(shorter gaps are scan holes and are closed first). A door has a lintel above it, so the wall
line itself runs on across it; a hole in a scan rarely empties the whole band. When the cloud
has floor points, the gap must also have floor evidence in at least ``opening_min_floor``
of its floor grid squares (a doorway is walked through; the floor under a wall is not seen).
The structures on the two sides are the ones containing the points ``opening_probe_m`` in
front of the wall's two faces at the middle of the gap; an opening joins two different
structures. The topological map is the set of structure pairs joined by an opening
(:meth:`FloorPlan.connections`).
"""

from __future__ import annotations

import numpy as np
import shapely

from perception.floorplan.model import Opening, Structure
from perception.floorplan.params import DEFAULT_PARAMS, FloorPlanParams
from perception.floorplan.rooms import SupportProfile, close_gaps
from perception.floorplan.wall_clusters import WallLine
from perception.floorplan.walls import floor_grid

__all__ = ["find_openings", "support_gaps"]


def support_gaps(profile: SupportProfile, params: FloorPlanParams = DEFAULT_PARAMS) -> np.ndarray:
    """(K, 2) stretches [t_a, t_b] of interior support gaps of opening width."""
    res = profile.resolution
    mask = close_gaps(profile.raw, int(np.floor(params.min_opening_width_m / res)) - 1)
    idx = np.flatnonzero(mask)
    if len(idx) < 2:
        return np.zeros((0, 2))
    gap = np.diff(idx) - 1
    width = gap * res
    ok = (width >= params.min_opening_width_m - res) & (width <= params.max_opening_width_m)
    start = idx[:-1][ok] + 1
    stop = start + gap[ok]
    return np.stack([profile.t0 + start * res, profile.t0 + stop * res], axis=1)


def _structure_at(structures: list[Structure], xy: np.ndarray) -> np.ndarray:
    """Index of the structure containing each point (-1 outside every structure)."""
    out = np.full(len(xy), -1)
    for k, s in enumerate(structures):
        out[(out < 0) & shapely.contains_xy(s.polygon, xy[:, 0], xy[:, 1])] = k
    return out


def find_openings(
    lines: list[WallLine],
    profiles: list[SupportProfile],
    structures: list[Structure],
    floor_xy: np.ndarray,
    bounds: tuple[float, float, float, float],
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> tuple[list[Opening], dict[str, int]]:
    """Openings between the ``structures`` in the support gaps of the wall ``lines``."""
    counts = {"gaps": 0, "gaps_without_floor": 0, "gaps_not_between_structures": 0}
    grid = floor_grid(floor_xy, bounds, params.floor_grid_m) if len(floor_xy) else None
    found: list[tuple[tuple[str, str], np.ndarray, np.ndarray]] = []
    for line, profile in zip(lines, profiles, strict=True):
        gaps = support_gaps(profile, params)
        counts["gaps"] += len(gaps)
        for ta, tb in gaps:
            mid = 0.5 * (ta + tb)
            if grid is not None and not _has_floor(line, ta, tb, grid, bounds, params):
                counts["gaps_without_floor"] += 1
                continue
            probes = np.array(
                [
                    line.point_at(mid, line.faces[0] - params.opening_probe_m),
                    line.point_at(mid, line.faces[-1] + params.opening_probe_m),
                ]
            )
            a, b = _structure_at(structures, probes)
            if a < 0 or b < 0 or a == b:
                counts["gaps_not_between_structures"] += 1
                continue
            pair = tuple(sorted((structures[a].name, structures[b].name)))
            found.append((pair, line.point_at(ta), line.point_at(tb)))
    found.sort(key=lambda f: (f[0], tuple(np.round(f[1], 3))))
    openings = [
        Opening(f"door_{k + 1}", pair, (float(s[0]), float(s[1])), (float(e[0]), float(e[1])))
        for k, (pair, s, e) in enumerate(found)
    ]
    counts["openings"] = len(openings)
    return openings, counts


def _has_floor(
    line: WallLine,
    ta: float,
    tb: float,
    grid: np.ndarray,
    bounds: tuple[float, float, float, float],
    params: FloorPlanParams,
) -> bool:
    """Whether the floor grid squares along the gap's centre line are seen as floor."""
    g = params.floor_grid_m
    t = np.arange(ta + g / 2, tb, g / 2)
    if len(t) == 0:
        t = np.array([0.5 * (ta + tb)])
    xy = line.normal * line.offset + t[:, None] * line.direction
    ix = np.clip(((xy[:, 0] - bounds[0]) / g).astype(int), 0, grid.shape[0] - 1)
    iy = np.clip(((xy[:, 1] - bounds[1]) / g).astype(int), 0, grid.shape[1] - 1)
    return float(grid[ix, iy].mean()) >= params.opening_min_floor
