"""Space-time histories of the paper's spatial entities, as arrays over time.

Every entity kind is a frozen dataclass of arrays whose first two axes are
``(n_frames, n_entities)``, plus a ``valid`` mask of that shape: False where a sample is missing
or untracked. Invalid samples may hold any value (often NaN); every calculus maps them to
``UNKNOWN`` and never to a relation. ``D`` is the dimension, 2 or 3. Units: metres, radians.

Construction validates shapes and values and names the entity and frame of the first problem;
NaN in a sample marks it invalid. Which samples NaN masked is kept in ``nan_mask`` and counted
by ``n_masked_nan``, so a relation computed from the entities can report it
(:attr:`kg.grounding.series.RelationSeries.n_masked_nan`).

Gathering entities: ``a.lo[:, i]`` (fancy indexing on the entity axis) returns a
non-contiguous array that is 4-8x slower to compute with; :func:`gather` and the ``take``
method of every entity kind use ``np.take(..., axis=1)``, which returns C-contiguous arrays.

Polygons: :func:`polygons_of` builds the shapely 2 polygons of chosen ``Polylines`` entities
and :func:`check_polygons` only validates them (simple, non-zero area; the error names entity
and frame). They live here, with the geometry they validate, so that
:meth:`Polylines.check_simple` and the calculi (:mod:`kg.grounding.space.rcc_polygons`) share
one check.

Shared argument checks for the calculus modules live here too: :func:`check_index` (pairs or
triples of entity indices) and :func:`check_same_frames` (entity sets on one time axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
import shapely

__all__ = [
    "Balls",
    "Boxes",
    "GeometryError",
    "IndexRangeError",
    "OrientedPoints",
    "Points",
    "Polylines",
    "Segments",
    "check_index",
    "check_kind",
    "check_nonneg",
    "check_polygons",
    "check_same_frames",
    "gather",
    "nan_count",
    "polygons_of",
]


class GeometryError(ValueError):
    """Geometry with a wrong shape or impossible values; the message names entity and frame."""


class IndexRangeError(GeometryError, IndexError):
    """An entity index (in pairs or triples) outside its entity set; both a ValueError and an
    IndexError."""


def _entity_name(names: tuple[str, ...] | None, index: int) -> str:
    return repr(names[index]) if names and index < len(names) else f"#{index}"


def _mask_nan(valid: np.ndarray, *arrays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """AND the mask with "all finite" over each array's trailing axes; return the new mask and
    the samples that NaN (or ±inf) masked."""
    finite = np.ones(valid.shape, dtype=bool)
    for a in arrays:
        axes = tuple(range(2, a.ndim))
        finite &= np.all(np.isfinite(a), axis=axes) if axes else np.isfinite(a)
    return valid & finite, valid & ~finite


def _check_mask(valid: np.ndarray, shape: tuple[int, int], kind: str) -> np.ndarray:
    valid = np.asarray(valid, dtype=bool)
    if valid.shape != shape:
        raise GeometryError(f"{kind}: valid must have shape {shape}, got {valid.shape}")
    return valid


def _check_lead(a: np.ndarray, kind: str, what: str, trailing: tuple[int | None, ...]) -> None:
    if a.ndim != 2 + len(trailing) or any(
        t is not None and a.shape[2 + i] != t for i, t in enumerate(trailing)
    ):
        want = "(n_frames, n_entities" + "".join(f", {t or 'k'}" for t in trailing) + ")"
        raise GeometryError(f"{kind}: {what} must have shape {want}, got {a.shape}")


def _as_float(a, kind: str, what: str) -> np.ndarray:
    try:
        return np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise GeometryError(f"{kind}: {what} must be a numeric array ({exc})") from None


def _check_names(names: tuple[str, ...] | None, n_entities: int, kind: str) -> None:
    if names is not None and len(names) != n_entities:
        raise GeometryError(f"{kind}: {len(names)} names for {n_entities} entities")


def _first_bad(bad: np.ndarray, names: tuple[str, ...] | None, kind: str, what: str) -> None:
    """Raise naming the entity and frame of the first True of a (n_frames, n_entities) mask."""
    hits = np.argwhere(bad)
    if hits.size:
        frame, entity = hits[0]
        raise GeometryError(
            f"{kind}: entity {_entity_name(names, int(entity))} {what} at frame {int(frame)}"
        )


def gather(a: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """``a[:, indices]`` as a C-contiguous array (``np.take`` along the entity axis)."""
    return np.take(a, indices, axis=1)


class _Entities:
    """Shared behaviour of the entity kinds (not instantiated on its own)."""

    #: Per-sample arrays whose axis 1 is the entity axis (besides ``valid``).
    _SAMPLE_ARRAYS: tuple[str, ...] = ()
    valid: np.ndarray
    nan_mask: np.ndarray
    names: tuple[str, ...] | None

    @property
    def n_frames(self) -> int:
        return int(self.valid.shape[0])

    @property
    def n_entities(self) -> int:
        return int(self.valid.shape[1])

    @property
    def n_masked_nan(self) -> int:
        """Number of samples (frame × entity) that NaN or ±inf in the input masked."""
        return int(np.count_nonzero(self.nan_mask))

    def name(self, entity: int) -> str:
        """The entity's name (quoted) or ``#index``, as used in error messages."""
        return _entity_name(self.names, int(entity))

    def take(self, indices) -> _Entities:
        """A set of the chosen entities (in that order, repeats allowed), gathered contiguously.

        The data was validated when this set was made, so nothing is checked again.
        """
        idx = check_index(np.asarray(indices).reshape(-1, 1), (self.n_entities,), "indices")[0]
        new = object.__new__(type(self))
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if f.name in self._SAMPLE_ARRAYS or f.name in ("valid", "nan_mask"):
                value = gather(value, idx)
            elif f.name == "counts":
                value = np.take(value, idx)
            elif f.name == "names" and value is not None:
                value = tuple(value[k] for k in idx)
            object.__setattr__(new, f.name, value)
        return new


@dataclass(frozen=True, eq=False)
class Points(_Entities):
    """Points ``xyz (n_frames, n_entities, D)``."""

    xyz: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...] | None = None
    nan_mask: np.ndarray = field(init=False, repr=False)
    _SAMPLE_ARRAYS = ("xyz",)

    def __post_init__(self) -> None:
        xyz = _as_float(self.xyz, "Points", "xyz")
        _check_lead(xyz, "Points", "xyz", (None,))
        if xyz.shape[2] not in (2, 3):
            raise GeometryError(f"Points: dimension must be 2 or 3, got {xyz.shape[2]}")
        _check_names(self.names, xyz.shape[1], "Points")
        valid, nan = _mask_nan(_check_mask(self.valid, xyz.shape[:2], "Points"), xyz)
        object.__setattr__(self, "xyz", xyz)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "nan_mask", nan)

    @property
    def dim(self) -> int:
        return int(self.xyz.shape[2])


@dataclass(frozen=True, eq=False)
class OrientedPoints(_Entities):
    """Oriented points in the plane: ``xy (n_frames, n_entities, 2)``, ``heading`` (rad, CCW
    from +x) of shape ``(n_frames, n_entities)``."""

    xy: np.ndarray
    heading: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...] | None = None
    nan_mask: np.ndarray = field(init=False, repr=False)
    _SAMPLE_ARRAYS = ("xy", "heading")

    def __post_init__(self) -> None:
        xy = _as_float(self.xy, "OrientedPoints", "xy")
        heading = _as_float(self.heading, "OrientedPoints", "heading")
        _check_lead(xy, "OrientedPoints", "xy", (2,))
        if heading.shape != xy.shape[:2]:
            raise GeometryError(
                f"OrientedPoints: heading must have shape {xy.shape[:2]}, got {heading.shape}"
            )
        _check_names(self.names, xy.shape[1], "OrientedPoints")
        valid, nan = _mask_nan(_check_mask(self.valid, xy.shape[:2], "OrientedPoints"), xy, heading)
        object.__setattr__(self, "xy", xy)
        object.__setattr__(self, "heading", heading)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "nan_mask", nan)

    @property
    def dim(self) -> int:
        return 2


@dataclass(frozen=True, eq=False)
class Boxes(_Entities):
    """Axis-aligned rectangles (D=2) or cuboids (D=3): corners ``lo <= hi``, each
    ``(n_frames, n_entities, D)``. Zero extent on an axis is allowed (degenerate boxes)."""

    lo: np.ndarray
    hi: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...] | None = None
    nan_mask: np.ndarray = field(init=False, repr=False)
    _SAMPLE_ARRAYS = ("lo", "hi")

    def __post_init__(self) -> None:
        lo = _as_float(self.lo, "Boxes", "lo")
        hi = _as_float(self.hi, "Boxes", "hi")
        _check_lead(lo, "Boxes", "lo", (None,))
        if hi.shape != lo.shape or lo.shape[2] not in (2, 3):
            raise GeometryError(
                f"Boxes: lo and hi must both be (n_frames, n_entities, 2|3), "
                f"got {lo.shape} and {hi.shape}"
            )
        _check_names(self.names, lo.shape[1], "Boxes")
        valid, nan = _mask_nan(_check_mask(self.valid, lo.shape[:2], "Boxes"), lo, hi)
        _first_bad(
            valid & np.any(hi < lo, axis=2), self.names, "Boxes", "has negative size (hi < lo)"
        )
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "nan_mask", nan)

    @classmethod
    def from_centres(
        cls,
        centre: np.ndarray,
        half_size: np.ndarray,
        valid: np.ndarray,
        names: tuple[str, ...] | None = None,
    ) -> Boxes:
        """Boxes from centres and half-extents ``(n_frames, n_entities, D)``, half-extents
        >= 0 (a negative one raises, naming entity and frame)."""
        centre = _as_float(centre, "Boxes", "centre")
        half_size = _as_float(half_size, "Boxes", "half_size")
        if half_size.shape != centre.shape:
            raise GeometryError(
                f"Boxes: centre and half_size shapes differ: {centre.shape} vs {half_size.shape}"
            )
        _check_lead(centre, "Boxes", "centre", (None,))
        _first_bad(
            np.asarray(valid, dtype=bool) & np.any(half_size < 0, axis=2),
            names,
            "Boxes",
            "has negative size (half_size < 0)",
        )
        return cls(centre - half_size, centre + half_size, valid, names)

    @property
    def dim(self) -> int:
        return int(self.lo.shape[2])


@dataclass(frozen=True, eq=False)
class Balls(_Entities):
    """Circles (D=2) or spheres (D=3): ``centre (n_frames, n_entities, D)``, ``radius >= 0``
    of shape ``(n_frames, n_entities)``."""

    centre: np.ndarray
    radius: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...] | None = None
    nan_mask: np.ndarray = field(init=False, repr=False)
    _SAMPLE_ARRAYS = ("centre", "radius")

    def __post_init__(self) -> None:
        centre = _as_float(self.centre, "Balls", "centre")
        radius = _as_float(self.radius, "Balls", "radius")
        _check_lead(centre, "Balls", "centre", (None,))
        if centre.shape[2] not in (2, 3):
            raise GeometryError(f"Balls: dimension must be 2 or 3, got {centre.shape[2]}")
        if radius.shape != centre.shape[:2]:
            raise GeometryError(
                f"Balls: radius must have shape {centre.shape[:2]}, got {radius.shape}"
            )
        _check_names(self.names, centre.shape[1], "Balls")
        valid, nan = _mask_nan(_check_mask(self.valid, centre.shape[:2], "Balls"), centre, radius)
        _first_bad(valid & (radius < 0), self.names, "Balls", "has a negative radius")
        object.__setattr__(self, "centre", centre)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "nan_mask", nan)

    @property
    def dim(self) -> int:
        return int(self.centre.shape[2])


@dataclass(frozen=True, eq=False)
class Segments(_Entities):
    """Line segments from ``a`` to ``b``, each ``(n_frames, n_entities, D)``."""

    a: np.ndarray
    b: np.ndarray
    valid: np.ndarray
    names: tuple[str, ...] | None = None
    nan_mask: np.ndarray = field(init=False, repr=False)
    _SAMPLE_ARRAYS = ("a", "b")

    def __post_init__(self) -> None:
        a = _as_float(self.a, "Segments", "a")
        b = _as_float(self.b, "Segments", "b")
        _check_lead(a, "Segments", "a", (None,))
        if b.shape != a.shape or a.shape[2] not in (2, 3):
            raise GeometryError(
                f"Segments: a and b must both be (n_frames, n_entities, 2|3), "
                f"got {a.shape} and {b.shape}"
            )
        _check_names(self.names, a.shape[1], "Segments")
        valid, nan = _mask_nan(_check_mask(self.valid, a.shape[:2], "Segments"), a, b)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "nan_mask", nan)

    @property
    def dim(self) -> int:
        return int(self.a.shape[2])


@dataclass(frozen=True, eq=False)
class Polylines(_Entities):
    """Polylines (open) or polygons (closed, simple) in the plane.

    ``vertices (n_frames, n_entities, max_vertices, 2)`` with ``counts (n_entities,)`` vertices
    used per entity (the rest is padding). ``closed`` says whether the last vertex joins the
    first. A polygon needs at least 3 vertices (checked here) and must not self-intersect nor
    have zero area (checked with shapely by :meth:`check_simple`, and by :func:`check_polygons`
    and :func:`polygons_of` for the polygons a calculus uses; the error names entity and frame).
    """

    vertices: np.ndarray
    counts: np.ndarray
    valid: np.ndarray
    closed: bool = True
    names: tuple[str, ...] | None = None
    nan_mask: np.ndarray = field(init=False, repr=False)
    _SAMPLE_ARRAYS = ("vertices",)

    def __post_init__(self) -> None:
        v = _as_float(self.vertices, "Polylines", "vertices")
        counts = np.asarray(self.counts)
        _check_lead(v, "Polylines", "vertices", (None, 2))
        if counts.shape != (v.shape[1],) or counts.dtype.kind not in "iu":
            raise GeometryError(
                f"Polylines: counts must be an int array of shape ({v.shape[1]},), "
                f"got shape {counts.shape} and dtype {counts.dtype}"
            )
        counts = counts.astype(np.int64)
        _check_names(self.names, v.shape[1], "Polylines")
        too_many = np.flatnonzero(counts > v.shape[2])
        if too_many.size:
            k = int(too_many[0])
            raise GeometryError(
                f"Polylines: entity {_entity_name(self.names, k)} has count {counts[k]} > "
                f"max_vertices {v.shape[2]}"
            )
        least = 3 if self.closed else 2
        short = np.flatnonzero(counts < least)
        if short.size:
            k = int(short[0])
            raise GeometryError(
                f"Polylines: entity {_entity_name(self.names, k)} has {counts[k]} vertices at "
                f"every frame (from frame 0); a {'polygon' if self.closed else 'polyline'} "
                f"needs at least {least}"
            )
        used = np.arange(v.shape[2])[None, :] < counts[:, None]  # (n_entities, max_vertices)
        finite = np.all(np.isfinite(v), axis=3) | ~used[None]
        valid = _check_mask(self.valid, v.shape[:2], "Polylines")
        ok = valid & np.all(finite, axis=2)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "counts", counts)
        object.__setattr__(self, "valid", ok)
        object.__setattr__(self, "nan_mask", valid & ~ok)

    @property
    def dim(self) -> int:
        return 2

    def check_simple(self, entities=None) -> None:
        """Raise :class:`GeometryError` naming entity and frame if a valid sample of a chosen
        polygon (default: all) self-intersects or has zero area (shapely's validity)."""
        ents = np.arange(self.n_entities) if entities is None else np.asarray(entities)
        polygons_of(self, np.unique(ents))


# --------------------------------------------------------------------------------------------
# polygons: shapely construction and validation

#: Relative margin of the numpy convexity shortcut: a strict turn must exceed this fraction of
#: the product of the two edge lengths (far above the rounding of either) before numpy decides
#: what shapely would.
_CONVEX_MARGIN = 1e-9
#: (frames × entities) values per block of frames in the numpy convexity test.
_FRAME_CHUNK_VALUES = 1 << 14


def _simple_convex(v: np.ndarray) -> np.ndarray:
    """True where the polygon (…, n, 2), n = 3 or 4, is strictly convex (every turn strictly
    the same way, no zero edge): then it is simple and of non-zero area, so shapely's
    ``is_valid`` and ``area > 0`` need not be asked. False means "ask shapely"."""
    n = v.shape[-2]
    nxt = list(range(1, n)) + [0]  # vertex k+1 (a roll by -1), one vertex at a time
    e = [v[..., nxt[k], :] - v[..., k, :] for k in range(n)]
    left = right = None
    with np.errstate(invalid="ignore"):
        for k in range(n):
            ek, fk = e[k], e[nxt[k]]
            turn = ek[..., 0] * fk[..., 1] - ek[..., 1] * fk[..., 0]
            margin = _CONVEX_MARGIN * (
                np.hypot(ek[..., 0], ek[..., 1]) * np.hypot(fk[..., 0], fk[..., 1])
            )
            lk, rk = turn > margin, turn < -margin
            left = lk if left is None else left & lk
            right = rk if right is None else right & rk
    return left | right


def _require_closed(p: Polylines) -> None:
    if not p.closed:
        raise GeometryError("Polylines: open polylines are not regions; RCC-8 needs closed=True")


def _invalid_polygon(p: Polylines, polygon, entity: int, frame: int) -> GeometryError:
    """The error for a polygon of entity ``entity`` at ``frame`` that shapely finds invalid or
    of zero area."""
    reason = shapely.is_valid_reason(polygon)
    if shapely.is_valid(polygon):
        reason = "zero area"
    return GeometryError(
        f"Polylines: polygon entity {p.name(entity)} is not a simple polygon "
        f"of non-zero area at frame {frame} ({reason})"
    )


def check_polygons(p: Polylines, entities: np.ndarray) -> None:
    """The checks of :func:`polygons_of` without keeping the polygons: GeometryError for an
    open polyline or an invalid polygon at a valid sample (the same first offender). Strictly
    convex triangles and quadrilaterals are accepted by numpy; the rest go to shapely."""
    _require_closed(p)
    for count in np.unique(p.counts[entities]):
        cols = np.flatnonzero(p.counts[entities] == count)
        ents = entities[cols]
        ok = p.valid[:, ents]
        v = p.vertices[:, ents, :count]
        if count <= 4:
            ask = np.empty(ok.shape, dtype=bool)
            step = max(1, _FRAME_CHUNK_VALUES // max(1, ents.size))
            for f0 in range(0, ok.shape[0], step):  # in blocks of frames: cache-sized
                f = slice(f0, f0 + step)
                np.logical_and(ok[f], ~_simple_convex(v[f]), out=ask[f])
        else:
            ask = ok
        if not ask.any():
            continue
        f_idx, c_idx = np.nonzero(ask)
        polys = shapely.polygons(v[f_idx, c_idx])
        bad = ~(shapely.is_valid(polys) & (shapely.area(polys) > 0))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise _invalid_polygon(p, polys[k], int(ents[c_idx[k]]), int(f_idx[k]))


def polygons_of(p: Polylines, entities: np.ndarray) -> np.ndarray:
    """Shapely polygons (n_frames, len(entities)); masked samples get a placeholder.

    Raises GeometryError for an open polyline or an invalid (self-intersecting, zero-area)
    polygon at a valid sample.
    """
    _require_closed(p)
    n_frames = p.vertices.shape[0]
    out = np.empty((n_frames, entities.size), dtype=object)
    for count in np.unique(p.counts[entities]):
        cols = np.flatnonzero(p.counts[entities] == count)
        ents = entities[cols]
        v = p.vertices[:, ents, :count].copy()
        ok = p.valid[:, ents]
        angle = 2 * np.pi * np.arange(count) / count
        v[~ok] = np.stack([np.cos(angle), np.sin(angle)], axis=1)  # placeholder, never used
        polys = shapely.polygons(v)
        bad = ok & ~(shapely.is_valid(polys) & (shapely.area(polys) > 0))
        if bad.any():
            frame, c = np.argwhere(bad)[0]
            raise _invalid_polygon(p, polys[frame, c], int(ents[c]), int(frame))
        out[:, cols] = polys
    return out


# --------------------------------------------------------------------------------------------
# argument checks shared by the calculus modules


def check_index(idx, sizes: tuple[int, ...], name: str = "pairs") -> list[np.ndarray]:
    """Columns of an ``(n, len(sizes))`` int array of entity indices, checked against
    ``sizes`` (the number of entities each column indexes).

    Raises
    ------
    GeometryError
        If the array has the wrong shape or dtype.
    IndexRangeError
        If an index is outside its entity set (the message gives row and column).
    """
    idx = np.asarray(idx)
    width = len(sizes)
    if idx.size == 0 and idx.ndim <= 2:
        idx = idx.reshape(0, width).astype(np.intp)
    if idx.ndim != 2 or idx.shape[1] != width or idx.dtype.kind not in "iu":
        raise GeometryError(
            f"{name} must be an (n, {width}) int array, got shape {idx.shape}, dtype {idx.dtype}"
        )
    cols = []
    for c, n in enumerate(sizes):
        col = idx[:, c].astype(np.intp)
        bad = np.flatnonzero((col < 0) | (col >= n))
        if bad.size:
            k = int(bad[0])
            raise IndexRangeError(
                f"{name} row {k} = {idx[k].tolist()}: column {c} indexes outside the {n} entities"
            )
        cols.append(col)
    return cols


def check_same_frames(**sets: _Entities | np.ndarray) -> int:
    """The common number of frames of entity sets (or arrays with time as axis 0), given by
    name; raises :class:`GeometryError` naming each set's frame count if they differ."""
    frames = {}
    for name, s in sets.items():
        frames[name] = s.n_frames if isinstance(s, _Entities) else int(np.shape(s)[0])
    if len(set(frames.values())) > 1:
        listed = ", ".join(f"{k} has {v}" for k, v in frames.items())
        raise GeometryError(f"time axes differ: {listed} frames; they must be the same")
    return next(iter(frames.values()))


def check_nonneg(name: str, value: float) -> float:
    """``value`` as a float, else ValueError naming ``name`` unless it is >= 0 (NaN is
    refused too): the check of every threshold and tolerance of the calculi."""
    value = float(value)
    if not value >= 0:  # also rejects NaN
        raise ValueError(f"{name} must be >= 0, got {value}")
    return value


def check_kind(value, kinds: tuple[type, ...], name: str) -> None:
    """Raise TypeError unless ``value`` is one of ``kinds``."""
    if not isinstance(value, kinds):
        want = " or ".join(k.__name__ for k in kinds)
        raise TypeError(f"{name} must be {want}, got {type(value).__name__}")


def nan_count(sets_and_entities) -> int:
    """Samples masked by NaN over the given ``(entity set, entity indices)`` pairs, each
    distinct (set, entity) counted once."""
    seen: dict[int, tuple[_Entities, set[int]]] = {}
    for s, idx in sets_and_entities:
        entry = seen.setdefault(id(s), (s, set()))
        entry[1].update(np.unique(np.asarray(idx)).tolist())
    total = 0
    for s, ents in seen.values():
        if ents and s.nan_mask.any():
            total += int(np.count_nonzero(np.take(s.nan_mask, sorted(ents), axis=1)))
    return total
