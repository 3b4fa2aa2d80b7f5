"""Stage 1: vertical planar regions grown on normals become candidate wall segments.

Suchan & Bhatt detect planes by region growing on normals and keep the vertical planes that
are high enough or reach the ceiling as candidate wall segments, each abstracted by position,
size and orientation. Here:

1. the floor and ceiling levels are robust percentiles of z; points just above the floor are
   floor evidence (free space), points between the floor and ceiling bands go on;
2. those are voxel-averaged and their normals estimated with open3d (hybrid radius/kNN); in
   a sparse cloud (median 3rd-neighbour distance s) the normal and growing radii are raised
   to ``sparse_normal_factor * s`` and ``sparse_grow_factor * s``, so uneven SLAM density
   does not break walls into fragments;
3. points whose normal is within ``verticality_deg`` of horizontal are vertical-surface points;
4. region growing: two vertical points within ``grow_radius_m`` (among ``grow_neighbours``
   nearest) are joined when their normals differ by less than ``grow_angle_deg`` and each lies
   within ``grow_plane_distance_m`` of the other's tangent plane, and neither is on a crease
   (a point with a neighbour whose normal differs by more than ``crease_angle_deg``: the
   curvature test
   of seeded region growing); the regions are the connected components of that graph (the
   order-free form of seeded region growing);
5. a region is a wall candidate when it has ``min_region_points`` points, is planar (its
   floor-plan residual is below ``max_wall_rms_m``), at least ``min_wall_length_m`` long, and
   either ``min_wall_height_m`` high or reaching within ``ceiling_reach_m`` of the ceiling.

Everything after the open3d normal estimation is vectorised numpy over points and regions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from perception.floorplan.cloud_input import voxel_downsample
from perception.floorplan.params import DEFAULT_PARAMS, FloorPlanParams

__all__ = [
    "Levels",
    "WallCandidates",
    "estimate_normals",
    "extract_wall_candidates",
    "floor_grid",
    "grow_regions",
    "point_spacing",
    "region_lines",
    "storey_levels",
]


@dataclass(frozen=True)
class Levels:
    """Floor and ceiling heights of the storey (m)."""

    floor_z: float
    ceiling_z: float


@dataclass(frozen=True)
class WallCandidates:
    """The vertical regions kept as candidate wall segments, and their points.

    Per candidate k: ``centre[k]`` (x, y), ``angle[k]`` the direction of its floor-plan line in
    [0, pi), ``length[k]``, ``bottom[k]``/``top[k]`` (z), ``support[k]`` (input points behind
    it). Per point i of a candidate: ``points[i]`` (downsampled), ``weights[i]`` (input points
    in its voxel), ``label[i]`` (its candidate).
    """

    centre: np.ndarray
    angle: np.ndarray
    length: np.ndarray
    bottom: np.ndarray
    top: np.ndarray
    support: np.ndarray
    points: np.ndarray
    weights: np.ndarray
    label: np.ndarray
    levels: Levels
    counts: dict[str, int]

    @property
    def n(self) -> int:
        return len(self.angle)


def floor_grid(
    floor_xy: np.ndarray, bounds: tuple[float, float, float, float], cell_m: float
) -> np.ndarray:
    """Boolean (nx, ny) grid over ``bounds``: which ``cell_m`` squares hold floor points."""
    nx = int(np.ceil((bounds[2] - bounds[0]) / cell_m)) + 1
    ny = int(np.ceil((bounds[3] - bounds[1]) / cell_m)) + 1
    grid = np.zeros((nx, ny), dtype=bool)
    if len(floor_xy):
        ix = np.clip(((floor_xy[:, 0] - bounds[0]) / cell_m).astype(int), 0, nx - 1)
        iy = np.clip(((floor_xy[:, 1] - bounds[1]) / cell_m).astype(int), 0, ny - 1)
        grid[ix, iy] = True
    return grid


def storey_levels(z: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS) -> Levels:
    """Floor and ceiling levels as the ``floor_percentile``/``ceiling_percentile`` of z."""
    lo, hi = np.percentile(z, [params.floor_percentile, params.ceiling_percentile])
    return Levels(float(lo), float(hi))


def point_spacing(points: np.ndarray, n_queries: int = 5000, seed: int = 0) -> float:
    """Median distance (m) from a point to its 3rd nearest neighbour, on a seeded sample."""
    if len(points) < 4:
        return 0.0
    rng = np.random.default_rng(seed)
    query = points[rng.choice(len(points), min(n_queries, len(points)), replace=False)]
    dist, _ = cKDTree(points).query(query, k=4, workers=-1)
    return float(np.median(dist[:, 3]))


def estimate_normals(points: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS) -> np.ndarray:
    """Unit normals (unoriented) of ``points`` by open3d's PCA over a hybrid neighbourhood."""
    import open3d as o3d  # lazily: open3d needs libusb at import

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(
        o3d.geometry.KDTreeSearchParamHybrid(
            radius=params.normal_radius_m, max_nn=params.normal_max_nn
        )
    )
    return np.asarray(cloud.normals, dtype=np.float64)


def grow_regions(
    points: np.ndarray, normals: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS
) -> np.ndarray:
    """Region label per point: connected components of the smooth-and-coplanar neighbour graph."""
    n = len(points)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    k = min(params.grow_neighbours + 1, n)
    dist, idx = cKDTree(points).query(
        points, k=k, distance_upper_bound=params.grow_radius_m, workers=-1
    )
    dist, idx = dist.reshape(n, k), idx.reshape(n, k)
    rows = np.repeat(np.arange(n), k)
    cols = idx.ravel()
    ok = np.isfinite(dist.ravel()) & (cols < n) & (cols != rows)
    rows, cols = rows[ok], cols[ok]
    cos_angle = np.abs(np.einsum("ij,ij->i", normals[rows], normals[cols]))
    delta = points[cols] - points[rows]
    off_i = np.abs(np.einsum("ij,ij->i", normals[rows], delta))
    off_j = np.abs(np.einsum("ij,ij->i", normals[cols], delta))
    smooth_edge = cos_angle >= np.cos(np.radians(params.grow_angle_deg))
    # A point whose neighbourhood holds a normal beyond the crease angle is on a crease (a corner,
    # a wall meeting furniture): it may not bridge regions, or blended corner normals would
    # chain a wall into the perpendicular face next to it.
    smooth_point = np.ones(n, dtype=bool)
    smooth_point[rows[cos_angle < np.cos(np.radians(params.crease_angle_deg))]] = False
    keep = (
        smooth_edge
        & smooth_point[rows]
        & smooth_point[cols]
        & (off_i <= params.grow_plane_distance_m)
        & (off_j <= params.grow_plane_distance_m)
    )
    graph = coo_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels.astype(np.int64)


def region_lines(
    xy: np.ndarray, weights: np.ndarray, labels: np.ndarray, n_regions: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted total-least-squares line per region: centres (R, 2), angles in [0, pi), RMS.

    The direction is the principal axis of the weighted 2x2 scatter of the region's points
    (total least squares); the RMS is the weighted perpendicular residual.
    """
    w = np.bincount(labels, weights=weights, minlength=n_regions)
    w_safe = np.where(w > 0, w, 1.0)
    cx = np.bincount(labels, weights=weights * xy[:, 0], minlength=n_regions) / w_safe
    cy = np.bincount(labels, weights=weights * xy[:, 1], minlength=n_regions) / w_safe
    dx, dy = xy[:, 0] - cx[labels], xy[:, 1] - cy[labels]
    sxx = np.bincount(labels, weights=weights * dx * dx, minlength=n_regions) / w_safe
    syy = np.bincount(labels, weights=weights * dy * dy, minlength=n_regions) / w_safe
    sxy = np.bincount(labels, weights=weights * dx * dy, minlength=n_regions) / w_safe
    angle = np.mod(0.5 * np.arctan2(2.0 * sxy, sxx - syy), np.pi)
    # Smallest eigenvalue of [[sxx, sxy], [sxy, syy]]: the mean squared perpendicular residual.
    half_trace = 0.5 * (sxx + syy)
    root = np.sqrt(np.maximum(half_trace**2 - (sxx * syy - sxy**2), 0.0))
    rms = np.sqrt(np.maximum(half_trace - root, 0.0))
    return np.stack([cx, cy], axis=1), angle, rms


def _group_extremes(values: np.ndarray, labels: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, labels, values)
    np.maximum.at(hi, labels, values)
    return lo, hi


def extract_wall_candidates(
    points: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS
) -> tuple[WallCandidates, np.ndarray]:
    """Stage 1 on a cleaned (N, 3) cloud in metres: the wall candidates and the floor points.

    The second result holds the x, y of the points in the floor band: evidence of free space
    for stage 4.
    """
    levels = storey_levels(points[:, 2], params)
    z = points[:, 2]
    floor_xy = points[z < levels.floor_z + params.floor_band_m, :2]
    band = (z >= levels.floor_z + params.floor_band_m) & (
        z <= levels.ceiling_z - params.ceiling_band_m
    )
    mid, weights = voxel_downsample(points[band], params.voxel_m)
    counts = {"points": len(points), "wall_band_voxels": len(mid)}
    empty = WallCandidates(
        *(np.zeros((0, 2)), *(np.zeros(0) for _ in range(5))),
        np.zeros((0, 3)),
        np.zeros(0),
        np.zeros(0, dtype=np.int64),
        levels,
        counts,
    )
    if len(mid) < max(params.min_region_points, 3):
        return empty, floor_xy
    spacing = point_spacing(mid)
    counts["spacing_mm"] = round(spacing * 1000)
    params = params.with_(
        normal_radius_m=max(params.normal_radius_m, params.sparse_normal_factor * spacing),
        grow_radius_m=max(params.grow_radius_m, params.sparse_grow_factor * spacing),
    )
    normals = estimate_normals(mid, params)
    vertical = np.abs(normals[:, 2]) <= np.sin(np.radians(params.verticality_deg))
    counts["vertical_voxels"] = int(vertical.sum())
    mid, weights, normals = mid[vertical], weights[vertical], normals[vertical]
    labels = grow_regions(mid, normals, params)
    n_regions = int(labels.max()) + 1 if len(labels) else 0
    counts["regions"] = n_regions
    if n_regions == 0:
        return empty, floor_xy
    n_pts = np.bincount(labels, minlength=n_regions)
    centre, angle, rms = region_lines(mid[:, :2], weights, labels, n_regions)
    direction = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    t = np.einsum("ij,ij->i", mid[:, :2] - centre[labels], direction[labels])
    t_lo, t_hi = _group_extremes(t, labels, n_regions)
    bottom, top = _group_extremes(mid[:, 2], labels, n_regions)
    length, height = t_hi - t_lo, top - bottom
    reaches_ceiling = top >= levels.ceiling_z - params.ceiling_band_m - params.ceiling_reach_m
    big = n_pts >= params.min_region_points
    planar = rms <= params.max_wall_rms_m
    long_enough = length >= params.min_wall_length_m
    tall = (height >= params.min_wall_height_m) | reaches_ceiling
    keep = big & planar & long_enough & tall
    counts.update(
        regions_small=int((~big).sum()),
        regions_not_planar=int((big & ~planar).sum()),
        regions_short=int((big & planar & ~long_enough).sum()),
        regions_low=int((big & planar & long_enough & ~tall).sum()),
        candidates=int(keep.sum()),
    )
    new_id = np.cumsum(keep) - 1
    on_kept = keep[labels]
    # Re-centre each kept segment on the middle of its extent along the line.
    mid_t = 0.5 * (t_lo + t_hi)
    centre = centre + direction * mid_t[:, None]
    support = np.bincount(labels, weights=weights, minlength=n_regions)
    return (
        WallCandidates(
            centre=centre[keep],
            angle=angle[keep],
            length=length[keep],
            bottom=bottom[keep],
            top=top[keep],
            support=support[keep],
            points=mid[on_kept],
            weights=weights[on_kept],
            label=new_id[labels[on_kept]],
            levels=levels,
            counts=counts,
        ),
        floor_xy,
    )
