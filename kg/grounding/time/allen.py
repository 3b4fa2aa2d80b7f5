"""Allen's interval algebra: the thirteen relations between two time intervals (Allen 1983).

The subject is the interval i = [b1, e1), the object j = [b2, e2). Intervals are **half-open**
(the convention of :mod:`kg.base.intervals`); with exact integer frame bounds, ``meets`` is
therefore ``e1 == b2`` exactly, with neither gap nor shared frame. The base relations, in the
order of ``owl:disjointUnionOf`` of ``qs:AllenFluent`` (the order is the integer code, read from
``ontology/qs.ttl`` by :func:`kg.grounding.vocabulary.allen`), are defined as in ``qs.ttl``:

===  ===============  ==========================================================
b    before           e1 < b2: the subject ends before the object begins, with a gap
bi   after            e2 < b1: the subject begins after the object has ended, with a gap
m    meets            e1 = b2: the subject ends exactly where the object begins
mi   met by           e2 = b1: the object ends exactly where the subject begins
o    overlaps         b1 < b2 < e1 < e2
oi   overlapped by    b2 < b1 < e2 < e1
s    starts           b1 = b2 and e1 < e2
si   started by       b1 = b2 and e2 < e1
d    during           b2 < b1 and e1 < e2
di   contains         b1 < b2 and e2 < e1
f    finishes         b2 < b1 and e1 = e2
fi   finished by      b1 < b2 and e1 = e2
eq   equals           b1 = b2 and e1 = e2
===  ===============  ==========================================================

(Allen, J. F. 1983. Maintaining knowledge about temporal intervals. CACM 26(11), 832-843.)

**Points.** Allen's algebra is about proper intervals (b < e). A degenerate interval (b = e) is
*not* rejected: it is a time point, classified by the standard point–interval convention
(Vilain 1982; Meiri 1996), which the block algebra needs for zero-size boxes:

- point p and proper interval [b, e): p < b → b, p = b → s, b < p < e → d, p = e → f, p > e → bi
  (and the converses bi, si, di, fi, b for the interval relative to the point);
- two points: b, eq or bi.

In terms of the definitions above this is one precedence rule: eq first, then s/si (equal
begins), then f/fi (equal ends), then b/bi, then m/mi. For proper intervals the definitions are
disjoint, so the rule changes nothing there. The converse law holds for points too; composition
(:func:`composition`) is Allen's table for proper intervals and does not hold for points
(e.g. [0, 1) fi [1, 1) and [1, 1) s [1, 2), but [0, 1) m [1, 2), not fi∘s = o).

**Tolerance.** With float bounds (seconds), ``tolerance`` makes two endpoints x, y equal
when ``|x - y| <= tolerance``; otherwise ``x < y`` or ``x > y`` as usual. The default 0.0 is
exact comparison, which is what integer frame bounds want. The comparison is symmetric bit for
bit (one difference ``x - y`` is taken, and IEEE subtraction is antisymmetric), and the
decision table pairs every rule with its converse, so the converse law
``rel(j, i) = converse(rel(i, j))`` holds exactly for every tolerance and every input, and the
result is exactly one relation per pair. With a tolerance, "equal" is not transitive, so the
four endpoint comparisons may describe no real configuration; the precedence above (eq, s/si,
f/fi, then b/bi, then m/mi) still yields one relation, and composition need not hold.

**Open ends.** The unknown end of an open interval is given as the bound
:data:`kg.base.intervals.OPEN`, which compares after every frame; infinite float bounds compare
the same way.

Example
-------
>>> import numpy as np
>>> from kg.grounding.vocabulary import allen
>>> codes = relate_intervals(np.array([0, 0, 2]), np.array([3, 3, 3]),
...                          np.array([3, 0, 0]), np.array([5, 5, 3]))
>>> [allen().short_names[c] for c in codes]
['m', 's', 'f']
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np

from kg.grounding.geometry import GeometryError, check_index, gather
from kg.grounding.series import RelationSeries
from kg.grounding.vocabulary import UNKNOWN, allen

__all__ = [
    "AFTER",
    "BEFORE",
    "CALCULUS",
    "CONTAINS",
    "DEFAULT_TOLERANCE",
    "DURING",
    "EQUALS",
    "FINISHED_BY",
    "FINISHES",
    "MEETS",
    "MET_BY",
    "OUTCOME_CODES",
    "OVERLAPPED_BY",
    "OVERLAPS",
    "RELATION_IRIS",
    "STARTED_BY",
    "STARTS",
    "allen_codes",
    "check_tolerance",
    "comparison_outcomes",
    "composition",
    "composition_masks",
    "converse",
    "relate_intervals",
    "relate_series",
]

#: The calculus (relation IRIs in code order, short names), read from ``ontology/qs.ttl``.
CALCULUS = allen()
#: Every relation IRI this module outputs.
RELATION_IRIS: tuple[str, ...] = CALCULUS.relations
#: Default tolerance for equality of two endpoints (same unit as the bounds): exact.
DEFAULT_TOLERANCE = 0.0

_C = CALCULUS.code
#: The code of each base relation (its position in ``qs:AllenFluent``'s list, read from
#: ``ontology/qs.ttl``), named after the relation; the one place other modules take them from.
BEFORE, AFTER, MEETS, MET_BY = _C("b"), _C("bi"), _C("m"), _C("mi")
OVERLAPS, OVERLAPPED_BY, STARTS, STARTED_BY = _C("o"), _C("oi"), _C("s"), _C("si")
DURING, CONTAINS, FINISHES, FINISHED_BY, EQUALS = _C("d"), _C("di"), _C("f"), _C("fi"), _C("eq")

_COMPOSITION_FILE = Path(__file__).resolve().parent.parent / "data" / "allen_composition.json"

# Comparison outcomes of two endpoints x, y: 0 is x < y, 1 is x = y, 2 is x > y.
_LT, _EQ, _GT = 0, 1, 2


def _decide(bb: int, ee: int, eb: int, be: int) -> int:
    """The relation for the comparisons (b1:b2, e1:e2, e1:b2, b1:e2), with the point
    precedence of the module docstring (eq, then s/si, then f/fi, then b/bi, then m/mi).

    Every rule is paired with its converse rule (the rule that fires when subject and object
    are swapped, i.e. on the outcome ``(flip bb, flip ee, flip be, flip eb)``), so the table
    satisfies ``table[swap(k)] == converse(table[k])`` for all 81 outcomes, including those no
    pair of ordered intervals produces. Tests check this over the whole table.
    """
    if bb == _EQ and ee == _EQ:
        return EQUALS
    if bb == _EQ:
        return STARTS if ee == _LT else STARTED_BY
    if ee == _EQ:
        return FINISHES if bb == _GT else FINISHED_BY
    if eb == _LT and be == _GT:  # impossible for ordered bounds; decided by the begins
        return BEFORE if bb == _LT else AFTER
    if eb == _LT:
        return BEFORE
    if be == _GT:
        return AFTER
    if eb == _EQ and be == _EQ:  # impossible for ordered bounds; decided by the begins
        return MEETS if bb == _LT else MET_BY
    if eb == _EQ:
        return MEETS
    if be == _EQ:
        return MET_BY
    if bb == _LT:
        return OVERLAPS if ee == _LT else CONTAINS
    return DURING if ee == _LT else OVERLAPPED_BY


#: Relation code for each of the 81 outcomes, indexed 27*bb + 9*ee + 3*eb + be.
_TABLE = np.array(
    [_decide(i // 27, i // 9 % 3, i // 3 % 3, i % 3) for i in range(81)], dtype=np.int8
)
_TABLE.setflags(write=False)
#: The relation code of each comparison outcome of :func:`comparison_outcomes` (read-only).
OUTCOME_CODES = _TABLE


@cache
def _data() -> dict:
    with open(_COMPOSITION_FILE, encoding="utf-8") as fh:
        doc = json.load(fh)
    if doc.get("calculus") != CALCULUS.iri:
        raise ValueError(
            f"{_COMPOSITION_FILE}: calculus is {doc.get('calculus')!r}, expected {CALCULUS.iri}"
        )
    names = CALCULUS.short_names
    conv = doc.get("converse", {})
    if sorted(conv) != sorted(names) or sorted(conv.values()) != sorted(names):
        raise ValueError(f"{_COMPOSITION_FILE}: converse must map each of {names} to one of them")
    return doc


#: Converse of each code (rel(j, i) from rel(i, j)), from the "converse" map of the data file;
#: UNKNOWN maps to UNKNOWN (the last entry, index -1).
_CONVERSE = np.array(
    [_C(_data()["converse"][name]) for name in CALCULUS.short_names] + [UNKNOWN], dtype=np.int8
)


#: :data:`_CONVERSE` indexed by the byte of an int8 code (UNKNOWN = -1 is byte 255).
_CONVERSE_BYTES = np.zeros(256, dtype=np.int8)
_CONVERSE_BYTES[: len(_CONVERSE) - 1] = _CONVERSE[:-1]
_CONVERSE_BYTES[255] = _CONVERSE[-1]


def check_tolerance(tolerance: float, name: str) -> float:
    """``tolerance`` (frames or seconds, as the bounds) as a float; ValueError naming ``name``
    unless it is finite and >= 0. Shared with the block algebra, which applies it per axis."""
    tolerance = float(tolerance)
    if not np.isfinite(tolerance) or tolerance < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {tolerance}")
    return tolerance


def _add_comparison(idx: np.ndarray, x, y, tolerance: float, buf: np.ndarray) -> None:
    """``idx = 3*idx + cmp(x, y)``, with cmp 0 (<), 1 (=, within tolerance) or 2 (>).

    With a tolerance, x = y when ``x == y`` or ``|x - y| <= tolerance``; otherwise the sign of
    ``x - y`` decides. One difference is computed, and IEEE subtraction is exactly
    antisymmetric (``x - y == -(y - x)``), so ``cmp(y, x)`` is always the mirror of
    ``cmp(x, y)``. (Comparing ``x`` with ``y - tolerance`` and ``y + tolerance`` instead rounds
    differently on the two sides and breaks the converse law.) ``x == y`` catches two equal
    infinities, whose difference is NaN.
    """
    idx *= 3
    if tolerance == 0.0:
        np.greater_equal(x, y, out=buf)
        idx += buf.view(np.uint8)
        np.greater(x, y, out=buf)
        idx += buf.view(np.uint8)
        return
    diff = np.empty(buf.shape)
    equal = np.empty(buf.shape, dtype=bool)
    with np.errstate(invalid="ignore"):
        np.subtract(x, y, out=diff)
        np.abs(diff, out=diff)
        np.less_equal(diff, tolerance, out=equal)
    equal |= np.equal(x, y)
    idx += equal.view(np.uint8)
    np.greater(x, y, out=buf)  # x > y and not equal: 2
    buf &= ~equal
    idx += buf.view(np.uint8)
    idx += buf.view(np.uint8)


def comparison_outcomes(
    b1: np.ndarray, e1: np.ndarray, b2: np.ndarray, e2: np.ndarray
) -> np.ndarray:
    """The exact comparison outcomes of arrays of bounds of one shape, as an index into
    :data:`OUTCOME_CODES` (``27 cmp(b1, b2) + 9 cmp(e1, e2) + 3 cmp(e1, b2) + cmp(b1, e2)``,
    cmp 0 for <, 1 for =, 2 for >; uint8): the kernel of :func:`allen_codes` at tolerance 0,
    for callers that need more than the code (which comparisons an unknown end can change).

    ``cmp(x, y) = (x >= y) + (x > y)`` needs fewer numpy calls than :func:`_add_comparison`
    (the joins of the rule engine relate a few hundred pairs at a time, where the calls, not
    the data, are the cost: 28 µs instead of 42 µs for 800 pairs).

    >>> int(comparison_outcomes(np.array([0]), np.array([3]), np.array([3]), np.array([5]))[0])
    3
    >>> CALCULUS.short_names[OUTCOME_CODES[3]]
    'm'
    """
    u8 = np.uint8
    idx = (b1 >= b2).view(u8) + (b1 > b2).view(u8)
    for x, y in ((e1, e2), (e1, b2), (b1, e2)):
        idx *= u8(3)
        idx += (x >= y).view(u8)
        idx += (x > y).view(u8)
    return idx


def allen_codes(b1, e1, b2, e2, tolerance: float) -> np.ndarray:
    """Allen codes of broadcastable arrays of bounds, without any checking (int8): the kernel
    of :func:`relate_intervals`, which the block algebra runs per axis on checked arrays.
    Arrays of one shape compared exactly go through :func:`comparison_outcomes` (same codes,
    fewer numpy calls)."""
    if (
        tolerance == 0.0
        and type(b1) is type(e1) is type(b2) is type(e2) is np.ndarray
        and b1.ndim
        and b1.shape == e1.shape == b2.shape == e2.shape
    ):
        return _TABLE.take(comparison_outcomes(b1, e1, b2, e2))
    shape = np.broadcast_shapes(np.shape(b1), np.shape(e1), np.shape(b2), np.shape(e2))
    idx = np.zeros(shape, dtype=np.uint8)
    buf = np.empty(shape, dtype=bool)
    _add_comparison(idx, b1, b2, tolerance, buf)
    _add_comparison(idx, e1, e2, tolerance, buf)
    _add_comparison(idx, e1, b2, tolerance, buf)
    _add_comparison(idx, b1, e2, tolerance, buf)
    return _TABLE.take(idx)


#: Values per chunk of :func:`_codes_chunked`: the temporaries of a chunk stay in cache.
_CHUNK_VALUES = 1 << 14


def _codes_chunked(b1, e1, b2, e2, tolerance: float, shape: tuple) -> np.ndarray:
    """:func:`allen_codes` of bounds broadcasting to ``shape``, in chunks along the leading axis
    (elementwise, so the same codes)."""
    if len(shape) < 2 or shape[0] < 2:
        return allen_codes(b1, e1, b2, e2, tolerance)
    row = int(np.prod(shape[1:], dtype=np.int64))
    step = max(1, _CHUNK_VALUES // max(1, row))
    if step >= shape[0]:
        return allen_codes(b1, e1, b2, e2, tolerance)
    ndim = len(shape)

    def part(x, f):  # the chunk of an input that spans the leading axis, else all of it
        return x[f] if x.ndim == ndim and x.shape[0] != 1 else x

    out = np.empty(shape, dtype=np.int8)
    for f0 in range(0, shape[0], step):
        f = slice(f0, min(shape[0], f0 + step))
        out[f] = allen_codes(part(b1, f), part(e1, f), part(b2, f), part(e2, f), tolerance)
    return out


def _as_bounds(x, name: str) -> np.ndarray:
    x = np.asarray(x)
    if x.dtype.kind == "u":
        x = x.astype(np.int64)
    elif x.dtype.kind not in "if":
        raise ValueError(f"{name} must be an integer or float array, got dtype {x.dtype}")
    return x


def relate_intervals(
    begin_a,
    end_a,
    begin_b,
    end_b,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    valid: np.ndarray | None = None,
) -> np.ndarray:
    """Allen relation of interval a = [begin_a, end_a) to interval b = [begin_b, end_b).

    Each base relation is defined in the module docstring (as in ``ontology/qs.ttl``, after
    Allen 1983); a is the subject, b the object. A degenerate interval (begin = end) is a time
    point, classified by the point–interval convention of the module docstring.

    Parameters
    ----------
    begin_a, end_a, begin_b, end_b : array_like of int or float
        Half-open interval bounds, of any shapes that broadcast together, e.g.
        ``(n_frames, n_pairs)`` or ``(n,)``. Integer bounds (frame indices) are compared
        exactly; an open interval's unknown end is ``OPEN`` (:mod:`kg.base.intervals`). NaN
        in any bound makes that sample UNKNOWN.
    tolerance : float, default=0.0
        Two endpoints whose difference is at most this (same unit as the bounds) are equal.
        Must be finite and >= 0. Keep 0.0 for frame indices.
    valid : array_like of bool, optional
        False where a sample is missing; those samples give UNKNOWN. Broadcast to the result.

    Returns
    -------
    np.ndarray of int8, the broadcast shape
        Codes in the order of ``CALCULUS.relations``; ``UNKNOWN`` (-1) where masked or NaN.

    Raises
    ------
    ValueError
        If an interval ends before it begins (the message gives its index), if the shapes do
        not broadcast, or if ``tolerance`` is negative or not finite.
    """
    tolerance = check_tolerance(tolerance, "tolerance")
    b1, e1 = _as_bounds(begin_a, "begin_a"), _as_bounds(end_a, "end_a")
    b2, e2 = _as_bounds(begin_b, "begin_b"), _as_bounds(end_b, "end_b")
    try:
        shape = np.broadcast_shapes(b1.shape, e1.shape, b2.shape, e2.shape)
    except ValueError:
        raise ValueError(
            "relate_intervals: bounds do not broadcast together: shapes "
            f"{b1.shape}, {e1.shape}, {b2.shape}, {e2.shape}"
        ) from None
    unknown = None
    for name, lo, hi in (("a", b1, e1), ("b", b2, e2)):
        ordered = lo <= hi  # False for NaN as well as for a negative length
        if ordered.all():
            continue
        bad = ~np.broadcast_to(ordered, shape)
        nan = bad & np.broadcast_to(np.isnan(lo) | np.isnan(hi), shape)
        negative = bad & ~nan
        if negative.any():
            where = np.unravel_index(int(np.flatnonzero(negative)[0]), shape)
            at = tuple(int(i) for i in where)
            lo_v = np.broadcast_to(lo, shape)[at]
            hi_v = np.broadcast_to(hi, shape)[at]
            raise ValueError(
                f"relate_intervals: interval {name} at index {at} ends before it begins "
                f"(begin_{name} = {lo_v}, end_{name} = {hi_v})"
            )
        unknown = nan if unknown is None else unknown | nan
    codes = _codes_chunked(b1, e1, b2, e2, tolerance, shape)
    if codes.shape != shape:  # all inputs were scalars
        codes = np.broadcast_to(codes, shape).copy()
    if unknown is not None:
        codes[unknown] = UNKNOWN
    if valid is not None:
        codes[~np.broadcast_to(np.asarray(valid, dtype=bool), shape)] = UNKNOWN
    return codes


def relate_series(
    begin,
    end,
    pairs,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    valid=None,
    names: tuple[str, ...] | None = None,
) -> RelationSeries:
    """Allen relation of interval entity ``pairs[k, 0]`` to ``pairs[k, 1]``, per frame, as a
    :class:`~kg.grounding.series.RelationSeries`.

    Parameters
    ----------
    begin, end : (n_frames, n_entities) or (n_entities,) array_like of int or float
        Half-open bounds of each entity's interval at each frame (e.g. the z-extent of boxes
        per frame), or of a list of intervals (taken as one frame).
    pairs : (n_pairs, 2) int
        (subject, object) entity indices, chosen by the caller.
    tolerance : float, default=0.0
        As for :func:`relate_intervals`.
    valid : (n_frames, n_entities) array_like of bool, optional
        False where an entity's interval is missing. NaN bounds are masked too and counted
        in ``n_masked_nan``.
    names : tuple of str, optional
        Entity names, for error messages.

    Raises
    ------
    GeometryError
        If the shapes differ, or an interval ends before it begins (naming entity and frame).
    """
    b, e = _as_bounds(begin, "begin"), _as_bounds(end, "end")
    if b.ndim == 1:
        b, e = b[None], e[None]
        valid = None if valid is None else np.asarray(valid, dtype=bool)[None]
    if b.ndim != 2 or e.shape != b.shape:
        raise GeometryError(
            f"Allen: begin and end must both be (n_frames, n_entities), got {np.shape(begin)} "
            f"and {np.shape(end)}"
        )
    ok = np.ones(b.shape, dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    if ok.shape != b.shape:
        raise GeometryError(f"Allen: valid must have shape {b.shape}, got {ok.shape}")
    nan = ok & (np.isnan(b) | np.isnan(e)) if b.dtype.kind == "f" or e.dtype.kind == "f" else None
    if nan is not None:
        ok = ok & ~nan
    reversed_ = np.argwhere(ok & (e < b))
    if reversed_.size:
        frame, entity = (int(x) for x in reversed_[0])
        who = repr(names[entity]) if names and entity < len(names) else f"#{entity}"
        raise GeometryError(
            f"Allen: interval of entity {who} ends before it begins at frame {frame} "
            f"(begin = {b[frame, entity]}, end = {e[frame, entity]})"
        )
    i, j = check_index(pairs, (b.shape[1], b.shape[1]))
    codes = allen_codes(
        gather(b, i),
        gather(e, i),
        gather(b, j),
        gather(e, j),
        check_tolerance(tolerance, "tolerance"),
    )
    codes[~(gather(ok, i) & gather(ok, j))] = UNKNOWN
    n_nan = 0
    if nan is not None and nan.any():
        used = np.unique(np.concatenate([i, j]))
        n_nan = int(np.count_nonzero(gather(nan, used)))
    return RelationSeries(codes, np.stack([i, j], axis=1), CALCULUS, n_nan)


def converse(codes) -> np.ndarray:
    """The converse relation, rel(b, a), of each code rel(a, b): b↔bi, m↔mi, o↔oi, s↔si,
    d↔di, f↔fi, eq↔eq (Allen 1983). UNKNOWN stays UNKNOWN. Returns int8 of the same shape."""
    codes = np.asarray(codes)
    if codes.size and (codes.min() < UNKNOWN or codes.max() >= len(CALCULUS)):
        raise ValueError(f"converse: codes must be in [-1, {len(CALCULUS) - 1}]")
    if codes.dtype == np.int8 and codes.ndim:  # a byte table: no intp index array
        return _CONVERSE_BYTES[codes.view(np.uint8)]
    return _CONVERSE.take(codes.astype(np.intp, copy=False), mode="wrap")


@cache
def _composition_sets() -> tuple[tuple[frozenset[int], ...], ...]:
    doc = _data()
    table = doc["table"]
    names = CALCULUS.short_names
    if sorted(table) != sorted(names) or any(
        sorted(row) != sorted(names) for row in table.values()
    ):
        raise ValueError(f"{_COMPOSITION_FILE}: rows and columns must be exactly {names}")
    return tuple(tuple(frozenset(_C(r) for r in table[r1][r2]) for r2 in names) for r1 in names)


def composition(r1: int | str, r2: int | str) -> frozenset[int]:
    """Allen's composition r1 ∘ r2: the codes of every relation rel(A, C) possible when
    rel(A, B) = r1 and rel(B, C) = r2, for proper intervals (Allen 1983, transitivity table,
    shipped as ``kg/grounding/data/allen_composition.json``).

    ``r1`` and ``r2`` are codes or short names (``"m"``).
    """
    i = _C(r1) if isinstance(r1, str) else int(r1)
    j = _C(r2) if isinstance(r2, str) else int(r2)
    n = len(CALCULUS)
    if not (0 <= i < n and 0 <= j < n):
        raise ValueError(f"composition: codes must be in [0, {n - 1}], got {r1!r}, {r2!r}")
    return _composition_sets()[i][j]


@cache
def composition_masks() -> np.ndarray:
    """The composition table as a ``(13, 13)`` uint16 array of bit sets: bit r of
    ``[r1, r2]`` is set when relation r is in ``composition(r1, r2)``. For vectorised
    consistency checks: ``(masks[r_ab, r_bc] >> r_ac) & 1``."""
    n = len(CALCULUS)
    masks = np.zeros((n, n), dtype=np.uint16)
    for i, row in enumerate(_composition_sets()):
        for j, rels in enumerate(row):
            masks[i, j] = sum(1 << r for r in rels)
    masks.setflags(write=False)
    return masks
