"""Point-cloud maps in, clean (N, 3) float arrays out: reading, validation, downsampling.

Formats: ``.ply`` and ``.pcd`` (read with open3d, imported lazily because it needs Debian's
libusb at import time), ``.xyz``/``.txt``/``.pts`` (whitespace text, x y z first on each line,
``#`` comments), ``.npy`` (an (N, >=3) array) and ``.bin`` (raw little-endian float32 rows of
``bin_columns`` values, x y z first: the ScanNet/SUN RGB-D layout of the mmdetection3d demos).

Validation never drops anything silently: non-finite points are counted and reported in a
:class:`CloudReport`; a cloud whose extent says it is in millimetres raises
:class:`CloudUnitsError` with the scale to use.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.floorplan.params import DEFAULT_PARAMS, FloorPlanParams

__all__ = [
    "OPEN3D_SUFFIXES",
    "SUFFIXES",
    "TEXT_SUFFIXES",
    "CloudError",
    "CloudReport",
    "CloudUnitsError",
    "check_units",
    "drop_nonfinite",
    "load_cloud",
    "read_points",
    "voxel_downsample",
]

TEXT_SUFFIXES = (".xyz", ".txt", ".pts")
OPEN3D_SUFFIXES = (".ply", ".pcd")
SUFFIXES = TEXT_SUFFIXES + OPEN3D_SUFFIXES + (".npy", ".bin")


class CloudError(ValueError):
    """A point-cloud file or array that cannot be used; the message says what to do."""


class CloudUnitsError(CloudError):
    """A cloud whose extent shows it is not in metres (usually millimetres)."""


@dataclass(frozen=True)
class CloudReport:
    """What happened to a cloud on the way in: counts before and after cleaning."""

    source: str
    n_read: int
    n_nonfinite: int
    scale: float = 1.0

    @property
    def n_kept(self) -> int:
        return self.n_read - self.n_nonfinite

    def summary(self) -> str:
        text = f"{self.source}: {self.n_read} points read"
        if self.n_nonfinite:
            text += f", {self.n_nonfinite} with NaN/inf coordinates dropped"
        if self.scale != 1.0:
            text += f", scaled by {self.scale:g}"
        return text


def _declared_count(path: Path) -> int | None:
    """The point count a PCD (``POINTS n``) or PLY (``element vertex n``) header declares."""
    with path.open("rb") as handle:
        head = handle.read(4096).decode("latin-1")
    match = re.search(r"^POINTS\s+(\d+)", head, re.MULTILINE) or re.search(
        r"^element\s+vertex\s+(\d+)", head, re.MULTILINE
    )
    return int(match.group(1)) if match else None


def _read_open3d(path: Path) -> np.ndarray:
    import open3d as o3d  # lazily: open3d needs libusb at import

    cloud = o3d.io.read_point_cloud(
        str(path), remove_nan_points=False, remove_infinite_points=False
    )
    points = np.asarray(cloud.points, dtype=np.float64)
    declared = _declared_count(path)
    if len(points) == 0 and declared is None:
        raise CloudError(
            f"{path}: open3d read no points and found no PCD/PLY header; is it a valid "
            f"{path.suffix} file?"
        )
    if declared is not None and declared > 0 and len(points) == 0:
        raise CloudError(
            f"{path}: the header declares {declared} points but none could be decoded; "
            "the file is truncated or corrupt"
        )
    return points


def _read_text(path: Path) -> np.ndarray:
    try:
        data = np.loadtxt(path, comments="#", usecols=(0, 1, 2), ndmin=2, dtype=np.float64)
    except ValueError as exc:
        raise CloudError(
            f"{path}: not a whitespace-separated x y z text file ({exc}); fix or remove the "
            "offending line"
        ) from exc
    return data.reshape(-1, 3)


def _read_bin(path: Path, columns: int) -> np.ndarray:
    raw = np.fromfile(path, dtype="<f4")
    if columns < 3 or raw.size % columns:
        raise CloudError(
            f"{path}: {raw.size} float32 values are not whole rows of {columns}; give the right "
            "bin_columns (6 for x y z r g b)"
        )
    return raw.reshape(-1, columns)[:, :3].astype(np.float64)


def _read_npy(path: Path) -> np.ndarray:
    data = np.load(path, allow_pickle=False)
    if data.ndim != 2 or data.shape[1] < 3:
        raise CloudError(f"{path}: expected an (N, 3) array, got shape {data.shape}")
    return np.asarray(data[:, :3], dtype=np.float64)


def read_points(path: str | Path, *, bin_columns: int = 6) -> np.ndarray:
    """The raw x y z rows of a point-cloud file (non-finite rows included), as float64."""
    path = Path(path)
    if not path.is_file():
        raise CloudError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in OPEN3D_SUFFIXES:
        return _read_open3d(path)
    if suffix in TEXT_SUFFIXES:
        return _read_text(path)
    if suffix == ".bin":
        return _read_bin(path, bin_columns)
    if suffix == ".npy":
        return _read_npy(path)
    raise CloudError(f"{path}: unknown point-cloud format {suffix!r}; use one of {SUFFIXES}")


def drop_nonfinite(points: np.ndarray) -> tuple[np.ndarray, int]:
    """The rows of ``points`` with finite x, y, z, and how many were dropped."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise CloudError(f"expected an (N, 3) array of points, got shape {points.shape}")
    finite = np.isfinite(points).all(axis=1)
    return points[finite], int(len(points) - finite.sum())


def check_units(
    points: np.ndarray, params: FloorPlanParams = DEFAULT_PARAMS, *, source: str = "cloud"
) -> None:
    """Raise :class:`CloudUnitsError` when the extent says the cloud is not in metres.

    A building storey spans at most a few hundred metres and is a few metres high: a
    horizontal extent over ``max_extent_m`` or a height over ``max_height_m`` means
    millimetres (or centimetres).
    """
    if len(points) == 0:
        return
    lo, hi = np.percentile(points, [0.5, 99.5], axis=0)
    extent = hi - lo
    horizontal, height = float(max(extent[0], extent[1])), float(extent[2])
    if horizontal > params.max_extent_m or height > params.max_height_m:
        raise CloudUnitsError(
            f"{source}: the cloud spans {horizontal:.0f} x {height:.0f} units (horizontal x "
            f"height); a storey in metres spans at most {params.max_extent_m:g} x "
            f"{params.max_height_m:g}. It looks like millimetres: scale it by 0.001 "
            "(--scale 0.001 on the command line)."
        )


def load_cloud(
    path: str | Path,
    *,
    scale: float = 1.0,
    params: FloorPlanParams = DEFAULT_PARAMS,
    bin_columns: int = 6,
) -> tuple[np.ndarray, CloudReport]:
    """Read, scale, clean and unit-check a cloud file: (N, 3) metres and what was dropped."""
    raw = read_points(path, bin_columns=bin_columns) * float(scale)
    points, n_bad = drop_nonfinite(raw)
    check_units(points, params, source=str(path))
    return points, CloudReport(str(path), len(raw), n_bad, float(scale))


def voxel_downsample(points: np.ndarray, voxel_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Average the points in each occupied voxel of edge ``voxel_m``.

    Returns the centroids (M, 3) and the number of input points behind each (M,), which later
    stages use as support weights, so downsampling does not change what counts as support.
    """
    if len(points) == 0:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    # A fixed grid (multiples of voxel_m), not one anchored at the first point: a point on a
    # grid line of its own cloud would otherwise sit on a voxel boundary.
    cells = np.floor(points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    dims = cells.max(axis=0) + 1
    keys = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, weights=points[:, k]) for k in range(3)], axis=1)
    return sums / counts[:, None], counts.astype(np.int64)
