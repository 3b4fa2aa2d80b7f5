"""Reading (and, for tests and generated data, writing) PCD and PLY point clouds.

Every field of a file is kept: ``xyz`` (metres), colour as ``uint8`` triples, a per-point
``label`` where the file has one, any other field by name, and the organised ``width × height``
layout (invalid pixels stay in place as NaN, so ``xyz.reshape(height, width, 3)`` is the image).

PCD (PCL's Point Cloud Data format, v0.7, https://pointclouds.org/documentation/tutorials/
pcd_file_format.html) is parsed here: the header, then the body as ``ascii``, ``binary``
(interleaved, little-endian records) or ``binary_compressed``. The last is PCL's layout: two
little-endian ``uint32`` (compressed size, uncompressed size), then one LZF block which decodes
to the fields *column by column* (all of the first field, then all of the second …). LZF
decoding is a byte-serial loop: in pure Python it costs ~330 ms for one 640×480 frame, so the
compressed body is decoded by Open3D's tensor reader (C++, ~40–100 ms per frame, and unlike the
legacy reader it keeps ``label`` and other custom fields); the header, the sizes and the field
set are checked here first, so a truncated or inconsistent file fails with a message that names
it instead of coming back as an empty cloud. PLY is read through the same Open3D reader after a
header check. Open3D is imported lazily (it needs libusb at import time).

Packed colour: PCL stores ``rgb`` as a float32 and ``rgba`` as a uint32 whose low 24 bits are
``0x00RRGGBB``.

Units: a tabletop RGB-D cloud lies within a few metres of its sensor. ``check_units`` flags a
cloud whose median range from the sensor exceeds ``MILLIMETRE_MEDIAN_RANGE_M`` (20 m) as being
in millimetres (a table at 1 m then reads 1000).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "MILLIMETRE_MEDIAN_RANGE_M",
    "EmptyCloudError",
    "PcdHeader",
    "PointCloud",
    "PointCloudError",
    "UnitsError",
    "check_units",
    "lzf_compress_literal",
    "pack_rgb",
    "read_pcd",
    "read_ply",
    "read_point_cloud",
    "unpack_rgb",
    "write_pcd",
    "write_ply",
]

#: Median distance of the finite points from the sensor origin (metres) above which a cloud is
#: taken to be in millimetres: RGB-D sensors see 0.4–8 m, so 20 m is far beyond any real
#: tabletop or room frame, while the same frame in millimetres reads 400–8000.
MILLIMETRE_MEDIAN_RANGE_M = 20.0

_PCD_TYPES = {
    ("F", 4): "<f4",
    ("F", 8): "<f8",
    ("U", 1): "u1",
    ("U", 2): "<u2",
    ("U", 4): "<u4",
    ("U", 8): "<u8",
    ("I", 1): "i1",
    ("I", 2): "<i2",
    ("I", 4): "<i4",
    ("I", 8): "<i8",
}
_PCD_ENCODINGS = ("ascii", "binary", "binary_compressed")
# Fields that the reader turns into xyz / rgb / label; everything else is kept by name.
_XYZ = ("x", "y", "z")
_COLOUR_FIELDS = ("rgb", "rgba")
_LABEL_FIELDS = ("label",)


class PointCloudError(ValueError):
    """A point cloud file could not be read; the message names the file and what to do."""


class EmptyCloudError(PointCloudError):
    """The cloud has no points, or no finite point."""


class UnitsError(PointCloudError):
    """The cloud's coordinates are not in metres (most likely millimetres)."""


@dataclass
class PointCloud:
    """A point cloud with all of its fields.

    Attributes
    ----------
    xyz : (N, 3) float32 — coordinates in metres; NaN where a pixel has no return
    rgb : (N, 3) uint8 or None — colour
    label : (N,) int64 or None — per-point label as stored in the file
    width, height : int — organised layout (``height == 1`` for an unorganised cloud)
    fields : dict[str, ndarray] — every other field, (N,) or (N, count)
    viewpoint : (7,) float64 — PCD VIEWPOINT (tx ty tz qw qx qy qz); identity for PLY
    source : str — the file it came from (for messages)
    """

    xyz: np.ndarray
    rgb: np.ndarray | None = None
    label: np.ndarray | None = None
    width: int = 0
    height: int = 1
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    viewpoint: np.ndarray = field(
        default_factory=lambda: np.array([0, 0, 0, 1, 0, 0, 0], dtype=np.float64)
    )
    source: str = "<memory>"

    def __post_init__(self) -> None:
        if self.width == 0:
            self.width = len(self.xyz)

    @property
    def n_points(self) -> int:
        return len(self.xyz)

    @property
    def organized(self) -> bool:
        return self.height > 1

    @property
    def finite(self) -> np.ndarray:
        """(N,) bool — points whose three coordinates are finite."""
        return np.isfinite(self.xyz).all(axis=1)


# --------------------------------------------------------------------------------------------
# colour packing


def unpack_rgb(packed: np.ndarray) -> np.ndarray:
    """(N,) float32 ``rgb`` or uint32 ``rgba`` (0x00RRGGBB) → (N, 3) uint8."""
    as_u32 = np.ascontiguousarray(packed).view(np.uint32).reshape(-1)
    out = np.empty((len(as_u32), 3), dtype=np.uint8)
    out[:, 0] = (as_u32 >> 16) & 0xFF
    out[:, 1] = (as_u32 >> 8) & 0xFF
    out[:, 2] = as_u32 & 0xFF
    return out


def pack_rgb(rgb: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 → (N,) uint32 0x00RRGGBB (view as float32 for a PCD ``rgb`` field)."""
    c = np.asarray(rgb, dtype=np.uint32)
    return (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]


# --------------------------------------------------------------------------------------------
# PCD header


@dataclass(frozen=True)
class PcdHeader:
    fields: tuple[str, ...]
    sizes: tuple[int, ...]
    types: tuple[str, ...]
    counts: tuple[int, ...]
    width: int
    height: int
    points: int
    viewpoint: tuple[float, ...]
    data: str
    data_offset: int  # byte offset of the body

    @property
    def dtype(self) -> np.dtype:
        """The interleaved record dtype (``binary`` layout)."""
        return np.dtype(
            [
                (name, _PCD_TYPES[(t, s)], (c,)) if c > 1 else (name, _PCD_TYPES[(t, s)])
                for name, s, t, c in zip(
                    self._unique_names(), self.sizes, self.types, self.counts, strict=True
                )
            ]
        )

    def _unique_names(self) -> list[str]:
        # PCL writes padding fields as "_"; numpy needs unique names.
        seen: dict[str, int] = {}
        names = []
        for f in self.fields:
            k = seen.get(f, 0)
            seen[f] = k + 1
            names.append(f if k == 0 else f"{f}__{k}")
        return names


def _parse_pcd_header(raw: bytes, source: str) -> PcdHeader:
    """Parse the text header up to and including the DATA line."""
    values: dict[str, list[str]] = {}
    pos = 0
    line_no = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0:
            raise PointCloudError(
                f"{source}: PCD header ends without a DATA line (file truncated or not a PCD)"
            )
        line_no += 1
        try:
            line = raw[pos:end].decode("ascii").strip()
        except UnicodeDecodeError as exc:
            raise PointCloudError(
                f"{source}, header line {line_no}: not ASCII text — not a PCD file?"
            ) from exc
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *rest = line.split()
        values[key.upper()] = rest
        if key.upper() == "DATA":
            break
        if line_no > 64:
            raise PointCloudError(f"{source}: no DATA line in the first 64 lines — not a PCD file?")

    def need(key: str) -> list[str]:
        if key not in values:
            raise PointCloudError(f"{source}: PCD header has no {key} line")
        return values[key]

    fields = tuple(need("FIELDS"))
    try:
        sizes = tuple(int(v) for v in need("SIZE"))
        counts = tuple(int(v) for v in values.get("COUNT", ["1"] * len(fields)))
        width = int(need("WIDTH")[0])
        height = int(values.get("HEIGHT", ["1"])[0])
        points = int(values.get("POINTS", [str(width * height)])[0])
        viewpoint = tuple(
            float(v) for v in values.get("VIEWPOINT", ["0", "0", "0", "1", "0", "0", "0"])
        )
    except (ValueError, IndexError) as exc:
        raise PointCloudError(f"{source}: malformed number in the PCD header ({exc})") from exc
    types = tuple(t.upper() for t in need("TYPE"))
    data = need("DATA")[0].lower() if need("DATA") else ""
    if not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise PointCloudError(
            f"{source}: PCD header has {len(fields)} FIELDS but {len(sizes)} SIZE, "
            f"{len(types)} TYPE and {len(counts)} COUNT entries"
        )
    for name, t, s in zip(fields, types, sizes, strict=True):
        if (t, s) not in _PCD_TYPES:
            raise PointCloudError(
                f"{source}: field {name!r} has unsupported TYPE {t} SIZE {s} "
                f"(supported: F4 F8 U1 U2 U4 U8 I1 I2 I4 I8)"
            )
    if data not in _PCD_ENCODINGS:
        raise PointCloudError(
            f"{source}: unknown PCD DATA encoding {data!r} (expected one of {_PCD_ENCODINGS})"
        )
    if width * height != points:
        raise PointCloudError(
            f"{source}: PCD header says WIDTH {width} × HEIGHT {height} = {width * height} "
            f"but POINTS {points}"
        )
    if not all(f in fields for f in _XYZ):
        raise PointCloudError(f"{source}: PCD has no x y z fields (FIELDS {' '.join(fields)})")
    return PcdHeader(fields, sizes, types, counts, width, height, points, viewpoint, data, pos)


# --------------------------------------------------------------------------------------------
# PCD bodies


def _ascii_body(raw: bytes, hdr: PcdHeader, source: str) -> dict[str, np.ndarray]:
    text = raw[hdr.data_offset :].decode("ascii", errors="replace")
    lines = [ln for ln in text.splitlines() if ln.strip()]
    per_point = sum(hdr.counts)
    if len(lines) != hdr.points:
        raise PointCloudError(
            f"{source}: ascii PCD has {len(lines)} data lines but POINTS {hdr.points} "
            f"(truncated file or wrong header)"
        )
    tokens = " ".join(lines).split()
    if len(tokens) != hdr.points * per_point:
        bad = next(i for i, ln in enumerate(lines) if len(ln.split()) != per_point)
        raise PointCloudError(
            f"{source}, data line {bad + 1}: expected {per_point} values, "
            f"found {len(lines[bad].split())}"
        )
    try:
        table = np.array(tokens, dtype=np.float64).reshape(hdr.points, per_point)
    except ValueError as exc:
        raise PointCloudError(f"{source}: non-numeric value in ascii PCD data ({exc})") from exc
    columns: dict[str, np.ndarray] = {}
    col = 0
    for name, t, s, c in zip(hdr._unique_names(), hdr.types, hdr.sizes, hdr.counts, strict=True):
        block = table[:, col : col + c]
        col += c
        if name in _COLOUR_FIELDS and t == "F":
            # PCL prints the packed float; its bit pattern is the colour.
            block = block.astype(np.float32)
        else:
            block = block.astype(_PCD_TYPES[(t, s)])
        columns[name] = block[:, 0] if c == 1 else block
    return columns


def _binary_body(raw: bytes, hdr: PcdHeader, source: str) -> dict[str, np.ndarray]:
    dt = hdr.dtype
    need = dt.itemsize * hdr.points
    have = len(raw) - hdr.data_offset
    if have < need:
        raise PointCloudError(
            f"{source}: binary PCD body has {have} bytes but {hdr.points} points × "
            f"{dt.itemsize} bytes = {need} are needed (file truncated?)"
        )
    records = np.frombuffer(raw, dtype=dt, count=hdr.points, offset=hdr.data_offset)
    return {name: np.array(records[name]) for name in dt.names}


def _compressed_body(raw: bytes, hdr: PcdHeader, source: str) -> dict[str, np.ndarray]:
    dt = hdr.dtype
    body = len(raw) - hdr.data_offset
    if body < 8:
        raise PointCloudError(f"{source}: binary_compressed PCD has no size words after DATA")
    csize, usize = (int(v) for v in np.frombuffer(raw, "<u4", count=2, offset=hdr.data_offset))
    if usize != dt.itemsize * hdr.points:
        raise PointCloudError(
            f"{source}: binary_compressed PCD says {usize} uncompressed bytes but the header's "
            f"{hdr.points} points × {dt.itemsize} bytes = {dt.itemsize * hdr.points}"
        )
    if body - 8 < csize:
        raise PointCloudError(
            f"{source}: binary_compressed PCD body has {body - 8} bytes but the size word says "
            f"{csize} (file truncated?)"
        )
    if hdr.points == 0:
        return {name: np.zeros((0,) + dt[name].shape, dt[name].base) for name in dt.names}
    return _open3d_decode(source, hdr)


def _open3d_decode(source: str, hdr: PcdHeader) -> dict[str, np.ndarray]:
    """Decode a checked binary_compressed PCD with Open3D's tensor reader."""
    import open3d as o3d  # lazy: needs libusb at import

    pc = o3d.t.io.read_point_cloud(source, remove_nan_points=False, remove_infinite_points=False)
    attrs = {k: pc.point[k].numpy() for k in pc.point}
    if "positions" not in attrs or len(attrs["positions"]) != hdr.points:
        got = len(attrs.get("positions", ()))
        raise PointCloudError(
            f"{source}: LZF block does not decode to {hdr.points} points (got {got}); "
            f"the compressed data are corrupt"
        )
    out: dict[str, np.ndarray] = {}
    xyz = attrs.pop("positions")
    for i, name in enumerate(_XYZ):
        out[name] = xyz[:, i]
    colours = attrs.pop("colors", None)
    normals = attrs.pop("normals", None)
    for name, t, s, c in zip(hdr.fields, hdr.types, hdr.sizes, hdr.counts, strict=True):
        if name in _XYZ:
            continue
        if name in _COLOUR_FIELDS:
            if colours is None:
                raise PointCloudError(f"{source}: Open3D returned no colour for field {name!r}")
            out[name] = pack_rgb(colours)
            if t == "F":
                out[name] = out[name].view(np.float32)
        elif name in ("normal_x", "normal_y", "normal_z") and normals is not None:
            out[name] = normals[:, "xyz".index(name[-1])]
        elif name in attrs:
            a = attrs[name]
            out[name] = (a[:, 0] if c == 1 else a).astype(_PCD_TYPES[(t, s)], copy=False)
        elif name == "_":
            continue  # padding
        else:
            raise PointCloudError(
                f"{source}: binary_compressed field {name!r} (TYPE {t}{s} COUNT {c}) is not "
                f"decoded by Open3D; convert the file to binary PCD (pcl_convert_pcd_ascii_binary)"
            )
    return out


def read_pcd(path: str | Path, *, units: str = "m", allow_empty: bool = False) -> PointCloud:
    """Read a PCD file (ascii, binary or binary_compressed) with all of its fields.

    ``units``: ``"m"`` checks that the cloud is in metres (``check_units``) and raises
    ``UnitsError`` otherwise; ``"mm"`` scales xyz by 0.001; ``"unchecked"`` does neither.
    Raises ``PointCloudError`` (a ``ValueError``) for malformed or truncated files and
    ``EmptyCloudError`` for clouds without any finite point unless ``allow_empty``.
    """
    source = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise PointCloudError(f"{source}: cannot read ({exc.strerror})") from exc
    hdr = _parse_pcd_header(raw, source)
    body = {"ascii": _ascii_body, "binary": _binary_body, "binary_compressed": _compressed_body}
    columns = body[hdr.data](raw, hdr, source)
    return _assemble(
        columns,
        width=hdr.width,
        height=hdr.height,
        viewpoint=np.array(hdr.viewpoint, dtype=np.float64),
        source=source,
        units=units,
        allow_empty=allow_empty,
    )


def _assemble(
    columns: dict[str, np.ndarray],
    *,
    width: int,
    height: int,
    viewpoint: np.ndarray,
    source: str,
    units: str,
    allow_empty: bool,
) -> PointCloud:
    xyz = np.stack([np.asarray(columns.pop(k), dtype=np.float32) for k in _XYZ], axis=1)
    rgb = None
    for k in _COLOUR_FIELDS:
        if k in columns:
            rgb = unpack_rgb(columns.pop(k))
            break
    label = None
    for k in _LABEL_FIELDS:
        if k in columns:
            label = np.asarray(columns.pop(k)).astype(np.int64)
            break
    columns = {k: v for k, v in columns.items() if not k.startswith("_")}
    cloud = PointCloud(xyz, rgb, label, width, height, columns, viewpoint, source)
    if cloud.n_points == 0 or not cloud.finite.any():
        if not allow_empty:
            what = "no points" if cloud.n_points == 0 else f"{cloud.n_points} points, none finite"
            raise EmptyCloudError(f"{source}: empty cloud ({what})")
        return cloud
    if units == "mm":
        cloud.xyz *= np.float32(0.001)
    elif units == "m":
        check_units(cloud.xyz, source=source)
    elif units != "unchecked":
        raise ValueError(f"units must be 'm', 'mm' or 'unchecked', not {units!r}")
    return cloud


def check_units(
    xyz: np.ndarray,
    *,
    source: str = "<memory>",
    origin: np.ndarray | None = None,
    max_median_range_m: float = MILLIMETRE_MEDIAN_RANGE_M,
) -> float:
    """Return the median range (m) of the finite points from ``origin`` (the sensor).

    Raises ``UnitsError`` when it exceeds ``max_median_range_m``: the cloud is then almost
    certainly in millimetres (read it with ``units="mm"`` or divide by 1000).
    """
    # a strided sample (taken before any copy) keeps this cheap on 300k-point frames
    pts = np.asarray(xyz)
    pts = np.asarray(pts[:: max(1, len(pts) // 20000)], dtype=np.float64)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) == 0:
        pts = np.asarray(xyz, dtype=np.float64)  # the sample missed the few finite points
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) == 0:
            return float("nan")
    o = np.zeros(3) if origin is None else np.asarray(origin, dtype=np.float64)
    median_range = float(np.median(np.linalg.norm(pts - o, axis=1)))
    if median_range > max_median_range_m:
        raise UnitsError(
            f"{source}: median range from the sensor is {median_range:.1f}, beyond "
            f"{max_median_range_m:g} m for an RGB-D frame — the cloud looks like millimetres; "
            f"read it with units='mm' (or divide the coordinates by 1000)"
        )
    return median_range


# --------------------------------------------------------------------------------------------
# PLY


_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}


def _check_ply_header(raw: bytes, source: str) -> tuple[int, str]:
    """Check a PLY header; return (vertex count, format)."""
    if not raw.startswith(b"ply"):
        raise PointCloudError(f"{source}: not a PLY file (no 'ply' magic)")
    end = raw.find(b"end_header")
    if end < 0:
        raise PointCloudError(f"{source}: PLY header has no end_header (truncated?)")
    header = raw[:end].decode("ascii", errors="replace")
    fmt_m = re.search(r"^format\s+(\S+)", header, re.M)
    fmt = fmt_m.group(1) if fmt_m else ""
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise PointCloudError(f"{source}: unknown PLY format {fmt!r}")
    elements = re.findall(r"^element\s+(\S+)\s+(\d+)", header, re.M)
    counts = dict((name, int(n)) for name, n in elements)
    if "vertex" not in counts:
        raise PointCloudError(f"{source}: PLY has no vertex element")
    # body size check for vertex-only binary files (the common point-cloud case)
    if fmt != "ascii" and [e for e, _ in elements] == ["vertex"]:
        props = re.findall(r"^property\s+(\S+)\s+(\S+)\s*$", header, re.M)
        try:
            itemsize = sum(np.dtype(_PLY_TYPES[t]).itemsize for t, _ in props)
        except KeyError as exc:
            raise PointCloudError(f"{source}: unknown PLY property type {exc}") from exc
        body_start = raw.find(b"\n", end) + 1
        need = itemsize * counts["vertex"]
        if len(raw) - body_start < need:
            raise PointCloudError(
                f"{source}: PLY body has {len(raw) - body_start} bytes but {counts['vertex']} "
                f"vertices × {itemsize} bytes = {need} are needed (file truncated?)"
            )
    return counts["vertex"], fmt


def read_ply(path: str | Path, *, units: str = "m", allow_empty: bool = False) -> PointCloud:
    """Read a PLY point cloud (vertex x y z, optional red green blue, label, other properties).

    Decoded by Open3D's tensor reader after a header and size check here. Same ``units`` and
    ``allow_empty`` rules as ``read_pcd``.
    """
    source = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise PointCloudError(f"{source}: cannot read ({exc.strerror})") from exc
    n_vertex, _ = _check_ply_header(raw, source)
    if n_vertex == 0:
        if allow_empty:
            return PointCloud(np.zeros((0, 3), np.float32), source=source)
        raise EmptyCloudError(f"{source}: empty cloud (PLY has 0 vertices)")
    import open3d as o3d  # lazy

    pc = o3d.t.io.read_point_cloud(source, remove_nan_points=False, remove_infinite_points=False)
    attrs = {k: pc.point[k].numpy() for k in pc.point}
    xyz = attrs.pop("positions", np.zeros((0, 3), np.float32))
    if len(xyz) != n_vertex:
        raise PointCloudError(
            f"{source}: PLY declares {n_vertex} vertices but {len(xyz)} were decoded "
            f"(malformed or truncated body)"
        )
    columns: dict[str, np.ndarray] = {k: xyz[:, i] for i, k in enumerate(_XYZ)}
    colours = attrs.pop("colors", None)
    if colours is not None:
        if colours.dtype != np.uint8:  # Open3D gives float colours in [0, 1] for float props
            colours = np.clip(np.rint(colours * 255.0), 0, 255).astype(np.uint8)
        columns["rgb"] = pack_rgb(colours)
    for k, v in attrs.items():
        columns[k] = v[:, 0] if v.ndim == 2 and v.shape[1] == 1 else v
    return _assemble(
        columns,
        width=n_vertex,
        height=1,
        viewpoint=np.array([0, 0, 0, 1, 0, 0, 0], dtype=np.float64),
        source=source,
        units=units,
        allow_empty=allow_empty,
    )


def read_point_cloud(path: str | Path, **kwargs: object) -> PointCloud:
    """Read a ``.pcd`` or ``.ply`` file (by extension); keywords as in ``read_pcd``."""
    suffix = Path(path).suffix.lower()
    if suffix == ".pcd":
        return read_pcd(path, **kwargs)  # type: ignore[arg-type]
    if suffix == ".ply":
        return read_ply(path, **kwargs)  # type: ignore[arg-type]
    raise PointCloudError(f"{path}: unknown point cloud extension {suffix!r} (use .pcd or .ply)")


# --------------------------------------------------------------------------------------------
# writers (tests and generated data)


def lzf_compress_literal(data: bytes) -> bytes:
    """Encode ``data`` as a valid LZF stream of literal runs only (vectorised).

    Every 32-byte run is prefixed by its control byte (run length − 1). The output is ~3 %
    larger than the input — PCL and Open3D decode it like any LZF block; it exists so that
    binary_compressed files can be written without a compressor dependency.
    """
    buf = np.frombuffer(data, dtype=np.uint8)
    n_full, rest = divmod(len(buf), 32)
    full = np.empty((n_full, 33), dtype=np.uint8)
    full[:, 0] = 31
    full[:, 1:] = buf[: n_full * 32].reshape(n_full, 32)
    tail = b"" if rest == 0 else bytes([rest - 1]) + buf[n_full * 32 :].tobytes()
    return full.tobytes() + tail


def write_pcd(
    path: str | Path,
    xyz: np.ndarray,
    *,
    rgb: np.ndarray | None = None,
    label: np.ndarray | None = None,
    width: int | None = None,
    height: int = 1,
    encoding: str = "binary",
    colour_field: str = "rgb",
) -> None:
    """Write x y z [rgb|rgba] [label] as a PCD v0.7 file in the given ``encoding``.

    ``rgb`` is written as PCL does: a packed float32 ``rgb`` or uint32 ``rgba`` field.
    """
    if encoding not in _PCD_ENCODINGS:
        raise ValueError(f"encoding must be one of {_PCD_ENCODINGS}, not {encoding!r}")
    xyz = np.asarray(xyz, dtype=np.float32)
    n = len(xyz)
    width = n if width is None else width
    if width * height != n:
        raise ValueError(f"width {width} × height {height} != {n} points")
    cols: list[tuple[str, str, int, np.ndarray]] = [
        ("x", "F", 4, xyz[:, 0]),
        ("y", "F", 4, xyz[:, 1]),
        ("z", "F", 4, xyz[:, 2]),
    ]
    if rgb is not None:
        packed = pack_rgb(rgb)
        if colour_field == "rgb":
            cols.append(("rgb", "F", 4, packed.view(np.float32)))
        else:
            cols.append(("rgba", "U", 4, packed))
    if label is not None:
        cols.append(("label", "U", 4, np.asarray(label, dtype=np.uint32)))
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(c[0] for c in cols)}\n"
        f"SIZE {' '.join(str(c[2]) for c in cols)}\n"
        f"TYPE {' '.join(c[1] for c in cols)}\n"
        f"COUNT {' '.join('1' for _ in cols)}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\n"
        f"DATA {encoding}\n"
    ).encode("ascii")
    if encoding == "ascii":
        lines = []
        for i in range(n):
            vals = []
            for _, t, _, a in cols:
                v = a[i]
                vals.append(repr(float(v)) if t == "F" else str(int(v)))
            lines.append(" ".join(vals))
        body = ("\n".join(lines) + ("\n" if lines else "")).encode("ascii")
    elif encoding == "binary":
        dt = np.dtype([(c[0], _PCD_TYPES[(c[1], c[2])]) for c in cols])
        rec = np.empty(n, dtype=dt)
        for name, _, _, a in cols:
            rec[name] = a
        body = rec.tobytes()
    else:
        raw = b"".join(
            np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<")).tobytes() for *_, a in cols
        )
        comp = lzf_compress_literal(raw)
        body = np.array([len(comp), len(raw)], dtype="<u4").tobytes() + comp
    Path(path).write_bytes(header + body)


def write_ply(
    path: str | Path,
    xyz: np.ndarray,
    *,
    rgb: np.ndarray | None = None,
    label: np.ndarray | None = None,
    binary: bool = True,
) -> None:
    """Write a vertex-only PLY (x y z, optional red green blue, optional int label)."""
    xyz = np.asarray(xyz, dtype=np.float32)
    fields: list[tuple[str, str, np.ndarray]] = [
        ("x", "float", xyz[:, 0]),
        ("y", "float", xyz[:, 1]),
        ("z", "float", xyz[:, 2]),
    ]
    if rgb is not None:
        rgb = np.asarray(rgb, dtype=np.uint8)
        fields += [("red", "uchar", rgb[:, 0]), ("green", "uchar", rgb[:, 1])]
        fields.append(("blue", "uchar", rgb[:, 2]))
    if label is not None:
        fields.append(("label", "int", np.asarray(label, dtype=np.int32)))
    fmt = "binary_little_endian" if binary else "ascii"
    header = f"ply\nformat {fmt} 1.0\nelement vertex {len(xyz)}\n"
    header += "".join(f"property {t} {name}\n" for name, t, _ in fields) + "end_header\n"
    if binary:
        dt = np.dtype([(name, "<" + _PLY_TYPES[t]) for name, t, _ in fields])
        rec = np.empty(len(xyz), dtype=dt)
        for name, _, a in fields:
            rec[name] = a
        body = rec.tobytes()
    else:
        body = "".join(
            " ".join(repr(float(a[i])) if t == "float" else str(int(a[i])) for _, t, a in fields)
            + "\n"
            for i in range(len(xyz))
        ).encode("ascii")
    Path(path).write_bytes(header.encode("ascii") + body)
