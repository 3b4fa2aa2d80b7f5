"""The floor-plan pipeline: a 3D SLAM point cloud in, a :class:`FloorPlan` out (issue #6).

Stages (Suchan & Bhatt; the modules say how each is done and with which parameters):

1. ``walls``: vertical planar regions grown on normals -> candidate wall segments;
2. ``wall_clusters``: two-stage DBSCAN (orientation, then offset of parallel lines);
3. ``wall_clusters``: least-squares line per wall cluster;
4. ``rooms``: rooms and corridors among the cells of the line arrangement, by wall support;
5. ``openings``: doors as gaps in wall support between two structures -> topological map.

Bad input never crashes the pipeline and never fabricates a room: an empty cloud, a cloud with
no vertical structure or one where no enclosed space is found gives an empty
:class:`FloorPlan` whose ``reason`` says why. Non-finite points are dropped and counted
(``meta["n_nonfinite"]``); a cloud in millimetres raises
:class:`~perception.floorplan.cloud_input.CloudUnitsError`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from perception.floorplan.cloud_input import check_units, drop_nonfinite
from perception.floorplan.model import FloorPlan, WallSegment
from perception.floorplan.openings import find_openings
from perception.floorplan.params import DEFAULT_PARAMS, FloorPlanParams
from perception.floorplan.rooms import select_spaces, support_profiles, supported_pieces
from perception.floorplan.wall_clusters import WallLine, cluster_walls, complete_single_faces
from perception.floorplan.walls import Levels, extract_wall_candidates

__all__ = ["STEPS", "Progress", "extract_floor_plan", "wall_segments"]

#: The pipeline's steps, in order, for progress reporting.
STEPS = ("validate", "walls", "clusters", "rooms", "openings")

Progress = Callable[[str], None]

#: The bounding box of the arrangement is grown by this much beyond the data (m).
_FRAME_MARGIN_M = 1.0


def wall_segments(lines: list[WallLine], levels: Levels) -> tuple[WallSegment, ...]:
    """One :class:`WallSegment` per supported piece of every fitted wall line (centre line)."""
    out = []
    for line in lines:
        for t0, t1 in line.pieces:
            a, b = line.point_at(t0), line.point_at(t1)
            out.append(
                WallSegment(
                    f"wall_{len(out) + 1}",
                    (float(a[0]), float(a[1])),
                    (float(b[0]), float(b[1])),
                    levels.floor_z,
                    levels.ceiling_z,
                    round(line.support),
                )
            )
    return tuple(out)


def extract_floor_plan(
    points: np.ndarray,
    params: FloorPlanParams = DEFAULT_PARAMS,
    progress: Progress | None = None,
) -> FloorPlan:
    """Walls, rooms, corridors, openings and connectivity of an (N, 3) cloud in metres."""
    step = progress or (lambda name: None)
    t_start = time.perf_counter()
    timings: dict[str, float] = {}

    def tick(name: str) -> None:
        timings[name] = round(time.perf_counter() - t_start, 3)

    step("validate")
    points, n_bad = drop_nonfinite(points)
    check_units(points, params, source="cloud")
    meta: dict[str, object] = {"n_points": int(len(points) + n_bad), "n_nonfinite": n_bad}
    if n_bad:
        meta["warning"] = f"{n_bad} points with NaN/inf coordinates were dropped"
    if len(points) == 0:
        return FloorPlan(reason="empty cloud: no points with finite coordinates", meta=meta)
    tick("validate")

    step("walls")
    candidates, floor_xy = extract_wall_candidates(points, params)
    meta["levels"] = {
        "floor_z": candidates.levels.floor_z,
        "ceiling_z": candidates.levels.ceiling_z,
    }
    meta["counts"] = dict(candidates.counts)
    tick("walls")
    if candidates.n == 0:
        return FloorPlan(
            reason="no vertical structure: no planar vertical region is high enough or reaches "
            f"the ceiling (min_wall_height_m={params.min_wall_height_m:g})",
            meta=meta,
        )

    step("clusters")
    lines, cluster_counts = cluster_walls(candidates, params)
    meta["counts"].update(cluster_counts)
    lo = np.minimum(candidates.points[:, :2].min(axis=0), floor_xy.min(axis=0, initial=np.inf))
    hi = np.maximum(candidates.points[:, :2].max(axis=0), floor_xy.max(axis=0, initial=-np.inf))
    bounds = (
        float(lo[0] - _FRAME_MARGIN_M),
        float(lo[1] - _FRAME_MARGIN_M),
        float(hi[0] + _FRAME_MARGIN_M),
        float(hi[1] + _FRAME_MARGIN_M),
    )
    lines = complete_single_faces(lines, floor_xy, bounds, params)
    walls = wall_segments(lines, candidates.levels)
    tick("clusters")
    if not lines:
        return FloorPlan(
            reason="no wall: the vertical regions form no DBSCAN cluster with "
            f"min_cluster_support={params.min_cluster_support}",
            meta=meta,
        )

    step("rooms")
    profiles = support_profiles(lines, candidates.points, candidates.levels, params)
    lines = [
        replace(ln, pieces=supported_pieces(pr, params.min_wall_length_m) or ln.pieces)
        for ln, pr in zip(lines, profiles, strict=True)
    ]
    walls = wall_segments(lines, candidates.levels)
    spaces = select_spaces(lines, profiles, floor_xy, bounds, params)
    meta["counts"].update(spaces.counts)
    tick("rooms")
    if not spaces.structures:
        return FloorPlan(
            walls=walls,
            reason="no enclosed space: no cell of the wall-line arrangement is free floor "
            "bounded by supported walls",
            meta=meta,
        )

    step("openings")
    openings, opening_counts = find_openings(
        lines, profiles, spaces.structures, floor_xy, bounds, params
    )
    meta["counts"].update(opening_counts)
    tick("openings")
    meta["timings_s"] = timings
    return FloorPlan(
        walls=walls, structures=tuple(spaces.structures), openings=tuple(openings), meta=meta
    )
