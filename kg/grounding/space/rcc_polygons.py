"""RCC-8 of simple polygons and of points against polygons, with shapely 2.

The rules and the tolerance are those of :mod:`kg.grounding.space.rcc` (see its docstring); this
module holds only the polygon path (the polygons are built and validated by
:func:`kg.grounding.geometry.polygons_of` and :func:`kg.grounding.geometry.check_polygons`). All
work is vectorised over the flattened (frames × pairs) arrays of shapely geometries: one geometry
is built per (frame, entity), never per pair, and the grown (``buffer(+t)``) polygons and
boundaries are built once per (frame, entity) too.

Exact converse: GEOS need not give bit-identical answers for ``f(x, y)`` and ``f(y, x)`` of the
symmetric tests (distance, intersection). Each pair is therefore evaluated with its two
polygons in a canonical order (lexicographic on vertex count and coordinates) and the code is
conversed back where the order was swapped, so ``relate(b, a, pairs[:, ::-1])`` is exactly
``converse_rcc8(relate(a, b, pairs))``.
"""

from __future__ import annotations

import numpy as np
import shapely

from kg.grounding.geometry import (
    GeometryError,
    Points,
    Polylines,
    check_polygons,
    polygons_of,
)
from kg.grounding.space.rcc_codes import (
    DC,
    EC,
    EQ,
    NTPP,
    NTPPI,
    PO,
    TPP,
    TPPI,
    check_frames,
    check_pairs,
    converse_rcc8,
)
from kg.grounding.vocabulary import UNKNOWN

__all__ = ["relate_point_polygon", "relate_polygons"]

_MITRE = "mitre"
_ROW_CHUNK = 1 << 15

#: Margin (m) of the exact bounding-box shortcut: a box gap must exceed the tolerance by this
#: much before numpy decides "dc" for what shapely would (far above the rounding of either).
_EPS_M = 1e-9

#: (frames × pairs) values per block of frames in the numpy parts.
_FRAME_CHUNK_VALUES = 1 << 14


def _bounds(
    p: Polylines, entities: np.ndarray, frames: slice = slice(None)
) -> tuple[np.ndarray, np.ndarray]:
    """Bounding boxes of the used vertices, (n_frames, len(entities), 2) lo and hi (of the
    frames ``frames`` only, if given)."""
    width = p.vertices.shape[2]
    v = p.vertices[frames, entities]
    if width and (p.counts[entities] == width).all():  # every vertex used: min/max vertex-wise
        lo, hi = v[:, :, 0].copy(), v[:, :, 0].copy()
        with np.errstate(invalid="ignore"):
            for k in range(1, width):
                np.minimum(lo, v[:, :, k], out=lo)
                np.maximum(hi, v[:, :, k], out=hi)
        return lo, hi
    used = np.arange(width)[None, :] < p.counts[entities][:, None]  # (n_chosen, width)
    with np.errstate(invalid="ignore"):
        lo = np.where(used[None, :, :, None], v, np.inf).min(axis=2)
        hi = np.where(used[None, :, :, None], v, -np.inf).max(axis=2)
    return lo, hi


def _first_is_smaller(va, ca, vb, cb) -> np.ndarray:
    """Row-wise lexicographic (count, coordinates) order: True where row of a < row of b.

    va, vb: (rows, width*2) float; ca, cb: (rows,) int. Equal rows give False.
    """
    out = ca < cb
    same = ca == cb
    rows = np.flatnonzero(same)
    for r0 in range(0, rows.size, _ROW_CHUNK):
        r = rows[r0 : r0 + _ROW_CHUNK]
        diff = va[r] != vb[r]
        first = np.argmax(diff, axis=1)
        any_diff = diff[np.arange(r.size), first]
        out[r] = any_diff & (va[r, first] < vb[r, first])
    return out


def _relate_geoms(x, y, bx, by, tol: float) -> np.ndarray:
    """RCC-8 codes of R(x, y) for 1-D arrays of geometries.

    bx, by: x and y grown by tol (mitred), or x and y themselves when tol == 0.
    """
    n = x.size
    code = np.full(n, DC, dtype=np.int8)
    near = shapely.intersects(x, y) if tol == 0 else shapely.dwithin(x, y, tol)
    idx = np.flatnonzero(near)
    if idx.size == 0:
        return code
    x_in_y = shapely.covered_by(x[idx], by[idx])
    y_in_x = shapely.covered_by(y[idx], bx[idx])

    def touches_boundary(g, h):
        boundary = shapely.boundary(h)
        return shapely.intersects(g, boundary) if tol == 0 else shapely.dwithin(g, boundary, tol)

    sub = np.full(idx.size, EC, dtype=np.int8)
    both = x_in_y & y_in_x
    pp = x_in_y & ~y_in_x
    ppi = y_in_x & ~x_in_y
    rest = ~(x_in_y | y_in_x)
    sub[both] = EQ
    if pp.any():
        k = idx[pp]
        sub[pp] = np.where(touches_boundary(x[k], y[k]), TPP, NTPP)
    if ppi.any():
        k = idx[ppi]
        sub[ppi] = np.where(touches_boundary(y[k], x[k]), TPPI, NTPPI)
    if rest.any():
        k = idx[rest]
        if tol == 0:
            po = shapely.relate_pattern(x[k], y[k], "T********")
        else:
            core = shapely.buffer(shapely.intersection(x[k], y[k]), -tol / 2, join_style=_MITRE)
            po = ~shapely.is_empty(core)
        sub[rest] = np.where(po, PO, EC)
    code[idx] = sub
    return code


def relate_polygons(a: Polylines, b: Polylines, pairs, *, contact_tolerance_m: float) -> np.ndarray:
    """RCC-8 codes ``(n_frames, n_pairs)`` of simple polygons (the rules of the module
    docstring); see :func:`kg.grounding.space.rcc.relate_polygons`, which checks the arguments
    and calls this with a checked tolerance."""
    tol = float(contact_tolerance_m)
    check_frames(a.vertices.shape[0], b.vertices.shape[0])
    i, j = check_pairs(pairs, a.vertices.shape[1], b.vertices.shape[1])
    n_frames = a.vertices.shape[0]
    out = np.full((n_frames, i.size), UNKNOWN, dtype=np.int8)
    if i.size == 0 or n_frames == 0:
        return out
    ea, ia = np.unique(i, return_inverse=True)
    eb, ib = np.unique(j, return_inverse=True)
    check_polygons(a, ea)
    # the same polygons: those of ea are checked already (and the first offender is the same)
    check_polygons(b, np.setdiff1d(eb, ea) if a is b else eb)
    # exact shortcut: where the bounding boxes are farther apart than the tolerance, so are
    # the polygons (dc) — decided without shapely, and symmetric in the two polygons
    ask = np.empty((n_frames, i.size), dtype=bool)
    step = max(1, _FRAME_CHUNK_VALUES // max(1, i.size))
    for f0 in range(0, n_frames, step):  # in blocks of frames: the temporaries stay in cache
        f = slice(f0, min(n_frames, f0 + step))
        lo_a, hi_a = _bounds(a, ea, f)
        lo_b, hi_b = _bounds(b, eb, f)
        gap2 = np.zeros((f.stop - f0, i.size))
        for k in range(2):
            sep = np.maximum(lo_b[:, ib, k] - hi_a[:, ia, k], lo_a[:, ia, k] - hi_b[:, ib, k])
            np.maximum(sep, 0.0, out=sep)
            sep *= sep
            gap2 += sep
        known = a.valid[f][:, i] & b.valid[f][:, j]
        far = gap2 > (tol + _EPS_M) ** 2
        out[f][known & far] = DC
        np.logical_and(known, ~far, out=ask[f])
    f_idx, p_idx = np.nonzero(ask)  # the rows shapely decides
    if f_idx.size == 0:
        return out
    # shapely geometries only for the (frame, entity) samples those rows use
    if a is b:  # one set of polygons (and one buffer) for the samples of both sides
        eu, inv = np.unique(np.concatenate([i, j]), return_inverse=True)
        n = f_idx.size
        cols = np.concatenate([inv[: i.size][p_idx], inv[i.size :][p_idx]])
        both = _Samples(a, eu, np.concatenate([f_idx, f_idx]), cols)
        ga, gb = both.part(0, n), both.part(n, 2 * n)
    else:
        ga = _polygons_at(a, ea, f_idx, ia[p_idx])
        gb = _polygons_at(b, eb, f_idx, ib[p_idx])
    width = int(max(a.counts[ea].max(), b.counts[eb].max()))
    for r0 in range(0, f_idx.size, _ROW_CHUNK):
        r = slice(r0, r0 + _ROW_CHUNK)
        out[f_idx[r], p_idx[r]] = _relate_rows(
            a, b, f_idx[r], i[p_idx[r]], j[p_idx[r]], ga, gb, r, width, tol
        )
    return out


class _Samples:
    """Shapely polygons (and their mitred ``buffer(+tol)``, on demand) of the distinct
    (frame, entity) samples a set of rows uses; ``take(r, tol)`` gives those of rows ``r``."""

    def __init__(self, p: Polylines, entities: np.ndarray, frames: np.ndarray, cols: np.ndarray):
        key = frames.astype(np.int64) * entities.size + cols
        uniq, self.inverse = np.unique(key, return_inverse=True)
        f, c = np.divmod(uniq, entities.size)
        self.polys = np.empty(uniq.size, dtype=object)
        for count in np.unique(p.counts[entities[c]]):
            m = np.flatnonzero(p.counts[entities[c]] == count)
            self.polys[m] = shapely.polygons(p.vertices[f[m], entities[c[m]], :count])
        self.grown: np.ndarray | None = None

    def take(self, r: slice, tol: float) -> tuple[np.ndarray, np.ndarray]:
        return self._take(self.inverse[r], tol)

    def _take(self, inv: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
        if tol > 0 and self.grown is None:
            self.grown = shapely.buffer(self.polys, tol, join_style=_MITRE)
        return self.polys[inv], (self.grown if tol > 0 else self.polys)[inv]

    def part(self, r0: int, r1: int) -> _SamplesPart:
        """The samples of rows ``r0 … r1-1`` (sharing the polygons and their buffer)."""
        return _SamplesPart(self, self.inverse[r0:r1])


class _SamplesPart:
    """Rows of a :class:`_Samples`, with the same ``take``."""

    def __init__(self, whole: _Samples, inverse: np.ndarray):
        self.whole, self.inverse = whole, inverse

    def take(self, r: slice, tol: float) -> tuple[np.ndarray, np.ndarray]:
        return self.whole._take(self.inverse[r], tol)


def _polygons_at(p: Polylines, entities, frames, cols) -> _Samples:
    return _Samples(p, entities, frames, cols)


def _relate_rows(a, b, f, ei, ej, ga: _Samples, gb: _Samples, r, width, tol) -> np.ndarray:
    """Codes of rows (frame ``f``, a-entity ``ei``, b-entity ``ej``), canonical order as in
    the module docstring."""
    va = _padded_rows(a, f, ei, width)
    vb = _padded_rows(b, f, ej, width)
    s = _first_is_smaller(vb, b.counts[ej], va, a.counts[ei])  # b first: R(b, a), conversed
    x, bx = ga.take(r, tol)
    y, by = gb.take(r, tol)
    codes = _relate_geoms(
        np.where(s, y, x), np.where(s, x, y), np.where(s, by, bx), np.where(s, bx, by), tol
    )
    return np.where(s, converse_rcc8(codes), codes)


def _padded_rows(p: Polylines, f: np.ndarray, e: np.ndarray, width: int) -> np.ndarray:
    """Vertices of samples (f, e), (rows, width*2), zero past each count ."""
    v = p.vertices[f, e]
    out = np.zeros((v.shape[0], width, 2))
    k = min(width, v.shape[1])
    out[:, :k] = v[:, :k]
    out[np.arange(width)[None, :] >= p.counts[e][:, None]] = 0.0
    return out.reshape(-1, width * 2)


def relate_point_polygon(
    points: Points, polygons: Polylines, pairs, *, contact_tolerance_m: float
) -> np.ndarray:
    """R(point, polygon): ``dc`` (gap > t), ``eq`` (every vertex within t of the point on each
    axis), ``ntpp`` (point inside, farther than t from the boundary), else ``tpp``."""
    tol = float(contact_tolerance_m)
    if points.dim != 2:
        raise GeometryError(f"points against polygons must be 2D, got dimension {points.dim}")
    check_frames(points.xyz.shape[0], polygons.vertices.shape[0])
    i, j = check_pairs(pairs, points.xyz.shape[1], polygons.vertices.shape[1])
    n_frames = points.xyz.shape[0]
    out = np.full((n_frames, i.size), UNKNOWN, dtype=np.int8)
    if i.size == 0 or n_frames == 0:
        return out
    eb, ib = np.unique(j, return_inverse=True)
    gb = polygons_of(polygons, eb)
    known = points.valid[:, i] & polygons.valid[:, j]
    f_idx, p_idx = np.nonzero(known)
    xy = points.xyz[f_idx, i[p_idx]]
    poly = gb[f_idx, ib[p_idx]]
    pts = shapely.points(xy)
    near = shapely.intersects(pts, poly) if tol == 0 else shapely.dwithin(pts, poly, tol)
    inside = shapely.contains(poly, pts)
    deep = inside & ~(
        shapely.dwithin(pts, shapely.boundary(poly), tol)
        if tol > 0
        else np.zeros(inside.shape, dtype=bool)
    )
    # eq: the polygon lies within t of the point on every axis (its farthest points are vertices)
    v = polygons.vertices[f_idx, j[p_idx]]
    used = np.arange(v.shape[1])[None, :] < polygons.counts[j[p_idx]][:, None]
    far = np.where(used, np.max(np.abs(v - xy[:, None, :]), axis=2), 0.0).max(axis=1)
    code = np.where(deep, NTPP, TPP)
    code = np.where(far <= tol, EQ, code)
    code = np.where(near, code, DC)
    out[f_idx, p_idx] = code
    return out
