"""Stages 2 and 3: two-stage DBSCAN of wall candidates, then a least-squares line per cluster.

Stage 2 (Suchan & Bhatt): DBSCAN first on the 2D orientation of the candidate segments, then,
after aligning each orientation cluster to its mean orientation, on the offset between the
parallel lines. Orientation is an axis (theta and theta + pi are the same wall direction), so
it is clustered on the doubled-angle circle (cos 2 theta, sin 2 theta), where the chord between
two directions differing by d is 2 |sin d|: no wrap-around seam at 0/180 degrees. Both stages
weight each candidate by its support (DBSCAN ``sample_weight``), so a core needs
``min_cluster_support`` points in its neighbourhood rather than a number of segments.

The offset stage finds the *faces* of walls (``offset_eps_m`` is below a wall's thickness);
two parallel faces at most ``max_wall_thickness_m`` apart that overlap along the line are the
two sides of one wall (a wall cluster); every other face is a wall seen from one side.

Stage 3: one total-least-squares line per wall cluster, weighted by support. The two faces of
a wall share one direction: it
is the principal axis of the pooled scatter of the points, each face centred on its own mean
(the least-squares fit of parallel lines). The wall's centre line lies midway between its
outermost faces; a wall seen from one side only has its one face as centre line.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from sklearn.cluster import DBSCAN

from perception.floorplan.params import DEFAULT_PARAMS, FloorPlanParams
from perception.floorplan.walls import WallCandidates, floor_grid

__all__ = [
    "WallLine",
    "cluster_walls",
    "complete_single_faces",
    "fit_wall_line",
    "mean_axis",
    "offset_clusters",
    "orientation_clusters",
    "pair_faces",
]


@dataclass(frozen=True)
class WallLine:
    """A fitted wall line ``normal . p = offset`` (centre line) with its faces and extent.

    ``direction`` is the unit vector along the line (angle in [0, pi)); ``t`` measures position
    along it from the foot of the origin: a point p is at ``t = direction . p``. ``faces`` are
    the offsets of the observed wall faces (one or more, sorted); ``pieces`` the (t0, t1)
    stretches separated by support gaps longer than ``wall_split_gap_m``; ``point_index`` the
    wall candidates' points that support it.
    """

    index: int
    direction: np.ndarray
    normal: np.ndarray
    offset: float
    faces: tuple[float, ...]
    t_range: tuple[float, float]
    pieces: tuple[tuple[float, float], ...]
    support: float
    point_index: np.ndarray

    @property
    def thickness(self) -> float:
        return float(self.faces[-1] - self.faces[0])

    def point_at(self, t: float, offset: float | None = None) -> np.ndarray:
        c = self.offset if offset is None else offset
        return self.normal * c + self.direction * t


def _doubled_angle(angle: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(2.0 * angle), np.sin(2.0 * angle)], axis=1)


def orientation_clusters(
    angle: np.ndarray, support: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS
) -> np.ndarray:
    """Stage 2a: DBSCAN label per candidate on the doubled-angle circle (-1 = noise)."""
    if len(angle) == 0:
        return np.zeros(0, dtype=np.int64)
    eps = 2.0 * np.sin(np.radians(params.orientation_eps_deg))
    return DBSCAN(eps=eps, min_samples=params.min_cluster_support).fit_predict(
        _doubled_angle(angle), sample_weight=support
    )


def mean_axis(angle: np.ndarray, weight: np.ndarray) -> float:
    """Weighted circular mean of axial angles (mod pi), in [0, pi)."""
    c = _doubled_angle(angle) * weight[:, None]
    sx, sy = c.sum(axis=0)
    return float(np.mod(0.5 * np.arctan2(sy, sx), np.pi))


def offset_clusters(
    offset: np.ndarray, support: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS
) -> np.ndarray:
    """Stage 2b: DBSCAN label per candidate on its offset along the common normal."""
    return DBSCAN(eps=params.offset_eps_m, min_samples=params.min_cluster_support).fit_predict(
        offset[:, None], sample_weight=support
    )


def _pieces(t: np.ndarray, gap: float) -> tuple[tuple[float, float], ...]:
    ts = np.sort(t)
    breaks = np.flatnonzero(np.diff(ts) > gap)
    starts = np.concatenate([[0], breaks + 1])
    ends = np.concatenate([breaks, [len(ts) - 1]])
    return tuple((float(ts[a]), float(ts[b])) for a, b in zip(starts, ends, strict=True))


def fit_wall_line(
    points_xy: np.ndarray,
    weights: np.ndarray,
    face_of_point: np.ndarray,
    index: int,
    point_index: np.ndarray,
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> WallLine:
    """Stage 3: weighted TLS of parallel face lines sharing one direction; centre line between.

    ``face_of_point`` numbers the face (0, 1, ...) each point lies on.
    """
    n_faces = int(face_of_point.max()) + 1
    w = np.bincount(face_of_point, weights=weights, minlength=n_faces)
    mean = (
        np.stack(
            [
                np.bincount(face_of_point, weights=weights * points_xy[:, k], minlength=n_faces)
                for k in (0, 1)
            ],
            axis=1,
        )
        / w[:, None]
    )
    d = points_xy - mean[face_of_point]
    scatter = (d * weights[:, None]).T @ d
    _, vectors = np.linalg.eigh(scatter)
    direction = vectors[:, 1]
    if direction[0] < 0 or (direction[0] == 0 and direction[1] < 0):
        direction = -direction
    normal = np.array([-direction[1], direction[0]])
    face_offsets = np.sort(mean @ normal)
    faces = tuple(float(v) for v in face_offsets)
    t = points_xy @ direction
    return WallLine(
        index=index,
        direction=direction,
        normal=normal,
        offset=0.5 * (faces[0] + faces[-1]),
        faces=faces,
        t_range=(float(t.min()), float(t.max())),
        pieces=_pieces(t, params.wall_split_gap_m),
        support=float(weights.sum()),
        point_index=point_index,
    )


def _intervals(lo: np.ndarray, hi: np.ndarray) -> list[tuple[float, float]]:
    """The union of the intervals [lo_k, hi_k] as sorted disjoint intervals."""
    merged: list[list[float]] = []
    for a, b in sorted(zip(lo.tolist(), hi.tolist(), strict=True)):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]


def _overlap(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> float:
    return float(sum(max(0.0, min(a1, b1) - max(a0, b0)) for a0, a1 in a for b0, b1 in b))


def pair_faces(
    offsets: np.ndarray,
    spans: list[list[tuple[float, float]]],
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> list[tuple[int, ...]]:
    """Group parallel faces into walls: pairs at most ``max_wall_thickness_m`` apart that
    overlap along the line over ``min_face_overlap`` of the shorter one, closest pairs first;
    every other face is a wall of its own."""
    n = len(offsets)
    length = [sum(b - a for a, b in sp) for sp in spans]
    pairs = []
    for i in range(n):
        for j in range(i + 1, n):
            gap = abs(float(offsets[i] - offsets[j]))
            if gap > params.max_wall_thickness_m:
                continue
            shorter = min(length[i], length[j])
            if shorter > 0 and _overlap(spans[i], spans[j]) >= params.min_face_overlap * shorter:
                pairs.append((gap, i, j))
    used: set[int] = set()
    walls: list[tuple[int, ...]] = []
    for _, i, j in sorted(pairs):
        if i not in used and j not in used:
            used |= {i, j}
            walls.append((i, j))
    walls += [(i,) for i in range(n) if i not in used]
    return walls


def cluster_walls(
    candidates: WallCandidates, params: FloorPlanParams = DEFAULT_PARAMS
) -> tuple[list[WallLine], dict[str, int]]:
    """Stages 2 and 3: the fitted wall lines of a set of candidates, and what was dropped.

    Per orientation cluster, the offset DBSCAN finds the faces (``offset_eps_m`` is below a
    wall's thickness); :func:`pair_faces` joins the two faces of a wall; each wall gets one
    least-squares line (:func:`fit_wall_line`).
    """
    counts = {"orientation_clusters": 0, "faces": 0, "wall_clusters": 0, "candidates_noise": 0}
    if candidates.n == 0:
        return [], counts
    orient = orientation_clusters(candidates.angle, candidates.support, params)
    counts["candidates_noise"] = int((orient < 0).sum())
    lines: list[WallLine] = []
    # Points grouped by candidate once: order[starts[k]:starts[k+1]] are candidate k's points.
    order = np.argsort(candidates.label, kind="stable")
    starts = np.searchsorted(candidates.label[order], np.arange(candidates.n + 1))
    for o in range(int(orient.max()) + 1):
        members = np.flatnonzero(orient == o)
        counts["orientation_clusters"] += 1
        phi = mean_axis(candidates.angle[members], candidates.support[members])
        direction = np.array([np.cos(phi), np.sin(phi)])
        normal = np.array([-np.sin(phi), np.cos(phi)])
        offsets = candidates.centre[members] @ normal
        along = candidates.centre[members] @ direction
        half = 0.5 * candidates.length[members]
        labels = offset_clusters(offsets, candidates.support[members], params)
        counts["candidates_noise"] += int((labels < 0).sum())
        n_faces = int(labels.max()) + 1
        counts["faces"] += n_faces
        sup = candidates.support[members]
        face_offset = np.array(
            [np.average(offsets[labels == f], weights=sup[labels == f]) for f in range(n_faces)]
        )
        spans = [
            _intervals(
                along[labels == f] - half[labels == f], along[labels == f] + half[labels == f]
            )
            for f in range(n_faces)
        ]
        for faces in pair_faces(face_offset, spans, params):
            faces = sorted(faces, key=lambda f: face_offset[f])
            parts = [members[labels == f] for f in faces]
            idx = np.concatenate([order[starts[k] : starts[k + 1]] for part in parts for k in part])
            face_of_point = np.concatenate(
                [
                    np.full(sum(starts[k + 1] - starts[k] for k in part), rank)
                    for rank, part in enumerate(parts)
                ]
            )
            lines.append(
                fit_wall_line(
                    candidates.points[idx, :2],
                    candidates.weights[idx],
                    face_of_point,
                    len(lines),
                    idx,
                    params,
                )
            )
    counts["wall_clusters"] = len(lines)
    return lines, counts


def complete_single_faces(
    lines: list[WallLine],
    floor_xy: np.ndarray,
    bounds: tuple[float, float, float, float],
    params: FloorPlanParams = DEFAULT_PARAMS,
) -> list[WallLine]:
    """Give walls seen from one side the median thickness of the walls seen from both.

    The wall body goes behind the observed face: on the side with less floor evidence within
    ``face_side_probe_m`` of the face (the floor is seen in front of a wall, not behind it).
    Without two-sided walls or without floor points the lines are returned unchanged.
    """
    thick = [ln.thickness for ln in lines if len(ln.faces) > 1]
    if not params.infer_single_face_thickness or not thick or len(floor_xy) == 0:
        return lines
    thickness = float(np.median(thick))
    grid = floor_grid(floor_xy, bounds, params.floor_grid_m)
    g = params.floor_grid_m
    out = []
    for ln in lines:
        if len(ln.faces) > 1:
            out.append(ln)
            continue
        face = ln.faces[0]
        t = np.arange(ln.t_range[0], ln.t_range[1], g / 2)
        seen = []
        for side in (-1.0, 1.0):
            xy = ln.normal * (face + side * params.face_side_probe_m) + t[:, None] * ln.direction
            ix = ((xy[:, 0] - bounds[0]) / g).astype(int)
            iy = ((xy[:, 1] - bounds[1]) / g).astype(int)
            ok = (ix >= 0) & (ix < grid.shape[0]) & (iy >= 0) & (iy < grid.shape[1])
            seen.append(float(grid[ix[ok], iy[ok]].sum()) / max(len(t), 1))
        if abs(seen[0] - seen[1]) < 0.1:
            out.append(ln)  # floor on both sides or neither: no side to put the body on
            continue
        behind = -1.0 if seen[0] < seen[1] else 1.0
        faces = tuple(sorted((face, face + behind * thickness)))
        out.append(replace(ln, faces=faces, offset=0.5 * (faces[0] + faces[1])))
    return out
