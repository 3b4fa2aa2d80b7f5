"""Allen relations between two *sets* of intervals: joins by sort and sweep (issue #4 §2).

Given two fact sets A and B (``begin``, ``end``, ``open`` columns and an integer join ``key``
per row), :func:`allen_join` finds every pair (a, b) with ``key_a == key_b`` whose Allen
relation (Allen 1983; codes and definitions in :mod:`kg.grounding.time.allen`) is in a requested
set. It never forms all pairs: it is output-sensitive, O((n_a + n_b) log n + output) for the
relations other than before/after.

Conventions
-----------
- Intervals are half-open integer frames ``[begin, end)`` (:mod:`kg.base.intervals`), so
  ``meets`` is ``end_a == begin_b`` exactly.
- ``open_a`` / ``open_b`` mark intervals still holding when the data ended, in that
  convention: ``end`` is the end of the data so far, the true end is some frame ``>= end``. A
  pair is reported only if its relation is **in the requested set for every possible true
  end** (``docs/interactions.md``: open facts are treated as "end ≥ end-of-data" and only what
  holds for every possible end is derived, so that online and batch agree once the stream
  closes); its reported code is the relation at the observed ends. Two open intervals are
  related too, when every order of their unknown ends gives a requested relation (e.g. both
  open, the one beginning later is during, finishes or is overlapped by the other: a pair for
  any request that allows all three). :func:`allen_satisfied` decides this exactly: the
  relation depends on the ends only through their comparisons with the other interval's
  bounds, so the possible relations are those at the observed end, at each bound of the other
  interval it can reach (and one frame after), and beyond every bound (``OPEN`` and
  ``OPEN - 1``, for two open ends in either order or equal).
- Within one key group intervals may overlap each other (e.g. when the key does not include
  every argument of the fact); nothing here assumes otherwise.

How
---
For the relations other than before/after the two intervals share at least a point of their
*closures*: ``b1 <= e2`` and ``b2 <= e1``. Such pairs are exactly the disjoint union of

- (1) for each a, the b whose begin lies in ``[b1, e1]`` — a range query; and
- (2) for each b, the a whose begin lies in ``(b2, e2]``,

each answered with ``np.searchsorted`` on the other side sorted by (key, begin), so every
candidate comes out once and candidates are only pairs that touch or overlap. When only
``m``/``mi``/``s``/``si``/``eq`` are asked, the ranges shrink to points (``b2 = e1``,
``b1 = e2``, ``b2 = b1``). ``before`` (``e1 < b2``) and ``after`` would join every earlier fact
with every later one, a quadratic output; they need ``max_gap_frames`` (``b2 - e1 <=
max_gap_frames``) and are refused without it. The candidates' codes come from the kernel of
:func:`kg.grounding.time.allen.relate_intervals` (the bounds are checked once, on input) and
are filtered to the requested set; a candidate with an open end is then checked as
:func:`allen_satisfied` checks it.

Also the paper's *loose* ``starts``/``ends`` (Suchan & Bhatt: ``starts(δi, δ)`` and
``ends(δj, δ)`` say that δ begins with δi and ends with δj, without Allen's strictness on the
other end): :func:`paper_starts`, :func:`paper_ends`, :func:`interval_from`, and the equality
joins :func:`join_same_begin`, :func:`join_same_end`.

Example
-------
>>> import numpy as np
>>> k = np.zeros(2, dtype=np.int64)
>>> pairs = allen_join(k, [0, 10], [5, 12], k, [5, 11], [9, 20], ["m", "o"])
>>> pairs.ia.tolist(), pairs.ib.tolist(), [CALCULUS.short_names[c] for c in pairs.code]
([0, 1], [0, 1], ['m', 'o'])
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import OPEN
from kg.grounding.time.allen import (
    AFTER,
    BEFORE,
    CALCULUS,
    CONTAINS,
    DURING,
    EQUALS,
    FINISHED_BY,
    FINISHES,
    MEETS,
    MET_BY,
    OUTCOME_CODES,
    OVERLAPPED_BY,
    OVERLAPS,
    STARTED_BY,
    STARTS,
    allen_codes,
    comparison_outcomes,
    relate_intervals,
)

__all__ = [
    "CALCULUS",
    "AllenPairs",
    "allen_join",
    "allen_satisfied",
    "interval_from",
    "join_same_begin",
    "join_same_end",
    "paper_ends",
    "paper_starts",
    "relation_codes",
]

#: The relations whose pairs are found by the range queries over the closures' overlap.
_NEEDS_OVERLAP = frozenset((OVERLAPS, OVERLAPPED_BY, DURING, CONTAINS, FINISHES, FINISHED_BY))


@dataclass(frozen=True)
class AllenPairs:
    """Pairs found by a join: row ``ia[i]`` of A and row ``ib[i]`` of B (indices into the
    arrays as given), with Allen code ``code[i]`` = rel(a, b). Sorted by (ia, ib)."""

    ia: np.ndarray
    ib: np.ndarray
    code: np.ndarray

    def __len__(self) -> int:
        return int(self.ia.shape[0])


def relation_codes(relations: Iterable[int | str]) -> frozenset[int]:
    """Allen codes from codes, short names (``"m"``) or relation IRIs."""
    out = set()
    for r in relations:
        if isinstance(r, str):
            out.add(CALCULUS.relations.index(r) if r in CALCULUS.relations else CALCULUS.code(r))
        else:
            c = int(r)
            if not 0 <= c < len(CALCULUS):
                raise ValueError(f"not an Allen code: {r!r}")
            out.add(c)
    return frozenset(out)


def _col(x, name: str, n: int | None = None, dtype=np.int64) -> np.ndarray:
    a = np.asarray(x, dtype=dtype)
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "1-D"
        raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    return a


class _Coords:
    """One int64 coordinate for (key, time), order-preserving, for searchsorted."""

    def __init__(self, keys: list[np.ndarray], times: list[np.ndarray], slack: int) -> None:
        allk = np.concatenate(keys)
        allt = np.concatenate(times)
        self.tmin = int(allt.min()) - 1
        span = int(allt.max()) + slack + 2 - self.tmin
        self.dense = None
        self.kmin = int(allk.min())
        nk = int(allk.max()) - self.kmin + 1
        if nk * span >= 2**62:
            self.dense = np.unique(allk)
            nk = self.dense.size
            if nk * span >= 2**62:
                raise ValueError("allen_join: key and frame ranges too large to combine")
        self.span = span

    def __call__(self, key: np.ndarray, t: np.ndarray) -> np.ndarray:
        k = key - self.kmin if self.dense is None else np.searchsorted(self.dense, key)
        return k * self.span + (t - self.tmin)


class _Side:
    """Rows sorted by (key, value) in one coordinate system."""

    def __init__(self, coords: _Coords, key: np.ndarray, value: np.ndarray) -> None:
        c = coords(key, value)
        if c.size > 1 and (c[1:] < c[:-1]).any():
            self.order = np.argsort(c, kind="stable")
            self.c = c[self.order]
        else:
            self.order = None
            self.c = c

    def rows(self, pos: np.ndarray) -> np.ndarray:
        return pos if self.order is None else self.order[pos]


def _expand(side: _Side, coords: _Coords, qkey, lo_t, hi_t, lo_open: bool = False):
    """(query row, target row) for every target of ``side`` with the query's key and value in
    ``[lo_t, hi_t]`` (``(lo_t, hi_t]`` with ``lo_open``)."""
    lo = np.searchsorted(side.c, coords(qkey, lo_t), side="right" if lo_open else "left")
    hi = np.searchsorted(side.c, coords(qkey, hi_t), side="right")
    count = np.maximum(hi - lo, 0)
    total = int(count.sum())
    q = np.repeat(np.arange(qkey.size, dtype=np.int64), count)
    first = np.cumsum(count) - count
    pos = np.arange(total, dtype=np.int64) - np.repeat(first - lo, count)
    return q, side.rows(pos)


def _sorted_unique_pairs(ia: np.ndarray, ib: np.ndarray, code: np.ndarray) -> AllenPairs:
    if ia.size > 1 and (ia[1:] >= ia[:-1]).all():
        # already sorted by ia (one search family): only ib within equal ia may be out of order
        same = ia[1:] == ia[:-1]
        if not (same & (ib[1:] <= ib[:-1])).any():
            return AllenPairs(ia, ib, code)  # strictly increasing (ia, ib): nothing to do
    n_b = int(ib.max()) + 1 if ib.size else 1
    if ia.size and int(ia.max()) < (2**62) // n_b:  # one int64 sort key
        order = np.argsort(ia * n_b + ib, kind="stable")
    else:
        order = np.lexsort((ib, ia))
    ia, ib, code = ia[order], ib[order], code[order]
    if ia.size > 1:
        keep = np.ones(ia.size, dtype=bool)
        keep[1:] = (ia[1:] != ia[:-1]) | (ib[1:] != ib[:-1])
        ia, ib, code = ia[keep], ib[keep], code[keep]
    return AllenPairs(ia, ib, code)


def allen_join(
    key_a,
    begin_a,
    end_a,
    key_b,
    begin_b,
    end_b,
    relations: Iterable[int | str],
    *,
    open_a=None,
    open_b=None,
    max_gap_frames: int | None = None,
) -> AllenPairs:
    """All pairs (a, b) with equal keys whose Allen relation rel(a, b) is in ``relations``.

    Parameters
    ----------
    key_a, begin_a, end_a : (n_a,) int
        Intervals ``[begin, end)`` of A with their join key (e.g. an entity index, or a
        combined index of several arguments). Any order; any overlap within a key.
    key_b, begin_b, end_b : (n_b,) int
        The same for B.
    relations : iterable of int or str
        Allen codes, short names (``"m"``, ``"o"``, …) or relation IRIs.
    open_a, open_b : (n,) bool, optional
        Open intervals (``Facts.open_end``); ``end`` is then the end of the data so far. A
        pair involving an open interval is reported only when its relation is in
        ``relations`` for every possible true end (:func:`allen_satisfied`).
    max_gap_frames : int, optional
        Required when ``relations`` contains before (``b``) or after (``bi``): only pairs
        whose gap (``begin_b - end_a`` for before, ``begin_a - end_b`` for after) is at most
        this many frames (>= 1) are found.

    Returns
    -------
    AllenPairs
        ``ia``, ``ib`` (indices into the inputs) and ``code``, sorted by (ia, ib).

    Raises
    ------
    ValueError
        If before/after is asked without ``max_gap_frames`` (the result would be all
        earlier-later pairs, quadratic in the input: bound the gap, or join by key alone), on
        bad shapes, or if an interval ends before it begins.

    Example
    -------
    A = [0, 4), [5, 7) open; B = [4, 9) open, [6, 8). [0, 4) meets [4, 9) whatever its true
    end, and is before [6, 8) with a gap of 2; [5, 7) overlaps [6, 8) only if it ends before
    frame 8, which is not known, and is during, finishes or is overlapped by the open [4, 9)
    depending on which of the two ends first:

    >>> p = allen_join([0, 0], [0, 5], [4, 7], [0, 0], [4, 6], [9, 8], ["m", "b", "o"],
    ...                open_a=[False, True], open_b=[True, False], max_gap_frames=3)
    >>> p.ia.tolist(), p.ib.tolist(), [CALCULUS.short_names[c] for c in p.code]
    ([0, 0], [0, 1], ['m', 'b'])
    >>> p = allen_join([0, 0], [0, 5], [4, 7], [0, 0], [4, 6], [9, 8], ["d", "f", "oi"],
    ...                open_a=[False, True], open_b=[True, False])
    >>> p.ia.tolist(), p.ib.tolist(), [CALCULUS.short_names[c] for c in p.code]
    ([1], [0], ['d'])
    """
    want = relation_codes(relations)
    ka = _col(key_a, "key_a")
    n_a = ka.size
    ba, ea = _col(begin_a, "begin_a", n_a), _col(end_a, "end_a", n_a)
    kb = _col(key_b, "key_b")
    n_b = kb.size
    bb, eb = _col(begin_b, "begin_b", n_b), _col(end_b, "end_b", n_b)
    oa = np.zeros(n_a, bool) if open_a is None else _col(open_a, "open_a", n_a, bool)
    ob = np.zeros(n_b, bool) if open_b is None else _col(open_b, "open_b", n_b, bool)
    for name, b, e in (("a", ba, ea), ("b", bb, eb)):
        bad = np.flatnonzero(e < b)
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"allen_join: interval {i} of {name} ends before it begins")
    if want & {BEFORE, AFTER}:
        if max_gap_frames is None:
            raise ValueError(
                "allen_join: before/after need max_gap_frames: without a bound every fact "
                "is before every later fact with the same key, a quadratic result; give "
                "max_gap_frames (the largest gap in frames) or join on the key alone"
            )
        if int(max_gap_frames) != max_gap_frames or max_gap_frames < 1:
            raise ValueError(f"max_gap_frames must be an integer >= 1, got {max_gap_frames!r}")
    empty = np.zeros(0, dtype=np.int64)
    if n_a == 0 or n_b == 0 or not want:
        return AllenPairs(empty, empty, np.zeros(0, dtype=np.int8))
    gap = int(max_gap_frames) if max_gap_frames is not None else 0
    coords = _Coords([ka, kb], [ba, ea, bb, eb], gap + 1)
    by_b = _Side(coords, kb, bb)  # B by (key, begin)
    by_a = _Side(coords, ka, ba)  # A by (key, begin)
    found_a, found_b = [], []

    def from_a(lo, hi, lo_open=False):  # for each a: the b whose begin is in [lo, hi]
        q, t = _expand(by_b, coords, ka, lo, hi, lo_open)
        found_a.append(q)
        found_b.append(t)

    def from_b(lo, hi, lo_open=False):  # for each b: the a whose begin is in [lo, hi]
        q, t = _expand(by_a, coords, kb, lo, hi, lo_open)
        found_a.append(t)
        found_b.append(q)

    if want & _NEEDS_OVERLAP:
        from_a(ba, ea)  # b2 in [b1, e1]
        from_b(bb, eb, lo_open=True)  # b1 in (b2, e2]
    else:
        if MEETS in want:
            from_a(ea, ea)
        if MET_BY in want:
            from_b(eb, eb)
        if want & {STARTS, STARTED_BY, EQUALS}:
            from_a(ba, ba)
    if BEFORE in want:
        from_a(ea + 1, ea + gap)
    if AFTER in want:
        from_b(eb + 1, eb + gap)
    ia = np.concatenate(found_a) if len(found_a) > 1 else found_a[0]
    ib = np.concatenate(found_b) if len(found_b) > 1 else found_b[0]
    b1, e1, b2, e2 = ba[ia], ea[ia], bb[ib], eb[ib]
    # the bounds were checked above (every interval ends at or after its begin), so the
    # kernel of relate_intervals without its checks
    outcome = comparison_outcomes(b1, e1, b2, e2)
    code = OUTCOME_CODES.take(outcome)
    keep = _allowed(want)[code]
    oa_c, ob_c = oa[ia], ob[ib]
    idx = (keep & (oa_c | ob_c)).nonzero()[0]
    if idx.size:  # the observed ends are allowed (a before/after within the gap, by the
        # ranges searched); so must be every other possible end
        keep[idx] = _open_allowed(
            outcome[idx], b1[idx], e1[idx], oa_c[idx], b2[idx], e2[idx], ob_c[idx], want,
            int(max_gap_frames) if max_gap_frames is not None else None,
        )  # fmt: skip
    return _sorted_unique_pairs(ia[keep], ib[keep], code[keep])


def allen_satisfied(
    lb, le, lo, rb, re, ro, relations: frozenset[int], max_gap: int | None = None
) -> np.ndarray:
    """Which pairs satisfy ``rel(left, right) in relations`` for **every** possible true end of
    an open interval: the observed end where ``lo`` / ``ro`` is False, any end at or after it
    where True (:mod:`kg.base.intervals`). ``max_gap`` bounds the gap of before/after (None:
    any gap).

    Each argument is a column over the pairs: left and right ``begin``, ``end``, ``open``. The
    relation depends on an end only through its comparisons with the other interval's bounds,
    which change at those bounds, so the possible relations are those at the observed end, at
    each bound of the other interval it can reach and one frame after, and beyond every bound
    (``OPEN - 1`` and ``OPEN``, so two open ends are also compared both ways and equal): at
    most 7 × 7 end pairs, evaluated at once for every pair.

    >>> allen_satisfied([5], [10], [True], [0], [10], [True], frozenset({DURING, FINISHES}))
    array([False])
    >>> allen_satisfied([5], [10], [True], [0], [10], [True],
    ...                 frozenset({DURING, FINISHES, OVERLAPPED_BY})).tolist()
    [True]
    """
    b1, e1, b2, e2 = (np.asarray(x, dtype=np.int64) for x in (lb, le, rb, re))
    o1, o2 = np.asarray(lo, dtype=bool), np.asarray(ro, dtype=bool)
    code = relate_intervals(b1, e1, b2, e2)
    good = _check(_allowed(relations), max_gap, code, b1, b2, e1, e2)
    some_open = np.flatnonzero(o1 | o2)
    if some_open.size == 0:
        return good
    i = some_open
    outcome = comparison_outcomes(b1[i], e1[i], b2[i], e2[i])
    good[i] &= _open_allowed(outcome, b1[i], e1[i], o1[i], b2[i], e2[i], o2[i], relations, max_gap)
    return good


def _open_allowed(outcome, b1, e1, o1, b2, e2, o2, relations, max_gap) -> np.ndarray:
    """For pairs with an open end whose observed ends are allowed (their relation in
    ``relations``, a before/after within ``max_gap``): whether every possible end is.

    The candidate ends of :func:`_every_end_allowed` are the bounds, the frames after them
    and two beyond every bound, so the answer depends only on the order of the four bounds
    and on which of them are exactly one frame apart: on the observed comparison outcomes
    (:func:`kg.grounding.time.allen.comparison_outcomes`), each interval's length (0, 1, 2
    or more) and whether ``|e1 - b2|``, ``|e1 - e2|``, ``|b1 - e2|``, ``|b1 - b2|`` are 1.
    The answer for each such case is read from a table made once per relation set by
    :func:`_every_end_allowed` on one representative of the case. A gap that holds for the
    observed ends holds for every later end (an open end only shortens a before/after gap),
    so ``max_gap`` needs no table. (On the benchmark stream ~600 pairs of a window have an
    open end; enumerating their ends took ~0.8 ms, the lookup ~0.35 ms.)"""
    if int(np.maximum(e1.max(), e2.max())) >= OPEN - 2:  # ends at the OPEN bound: enumerate
        return _every_end_allowed(b1, e1, o1, b2, e2, o2, _allowed(relations), max_gap)
    return _open_table(frozenset(relations))[_open_case(outcome, b1, e1, o1, b2, e2, o2)]


def _open_case(outcome, b1, e1, o1, b2, e2, o2) -> np.ndarray:
    """The case of each pair in the table of :func:`_open_allowed`."""
    case = outcome.astype(np.intp) * 9
    case += np.minimum(e1 - b1, 2) * 3
    case += np.minimum(e2 - b2, 2)
    for x, y in ((e1, b2), (e1, e2), (b1, e2), (b1, b2)):
        d = x - y
        case *= 2
        case += (d == 1) | (d == -1)
    case *= 4
    case += o1.astype(np.intp) * 2
    case += o2
    return case


#: Per relation set, the table of :func:`_open_allowed`.
_OPEN_TABLES: dict[frozenset[int], np.ndarray] = {}


def _open_table(relations: frozenset[int]) -> np.ndarray:
    """Per case of :func:`_open_case`: whether every possible end is allowed (read-only).

    Every case that integer bounds realise is realised with bounds in [0, 7): shortening
    the gaps between distinct bounds to at most 2 keeps every comparison, every length
    category and which bounds are one frame apart (bounds that are not neighbours in order
    are at least two apart either way); the entries of the other cases, which never occur,
    are False."""
    table = _OPEN_TABLES.get(relations)
    if table is None:
        v = np.arange(7)
        b1, e1, b2, e2 = (x.reshape(-1) for x in np.meshgrid(v, v, v, v, indexing="ij"))
        ordered = (b1 <= e1) & (b2 <= e2)
        b1, e1, b2, e2 = b1[ordered], e1[ordered], b2[ordered], e2[ordered]
        outcome = comparison_outcomes(b1, e1, b2, e2)
        allowed = _allowed(relations)
        table = np.zeros(81 * 9 * 16 * 4, dtype=bool)
        for o1, o2 in ((True, False), (False, True), (True, True)):
            opens = np.full(b1.size, o1), np.full(b1.size, o2)
            case = _open_case(outcome, b1, e1, opens[0], b2, e2, opens[1])
            table[case] = _every_end_allowed(b1, e1, opens[0], b2, e2, opens[1], allowed, None)
        table.setflags(write=False)
        _OPEN_TABLES[relations] = table
    return table


def _allowed(relations: frozenset[int]) -> np.ndarray:
    """Mask over Allen codes (indexed by code): the codes in ``relations``."""
    allowed = np.zeros(len(CALCULUS.relations), dtype=bool)
    allowed[list(relations)] = True
    return allowed


def _check(allowed, max_gap, code, b1, b2, x, y) -> np.ndarray:
    """``code`` (of ``[b1, x)`` to ``[b2, y)``) allowed, a before/after within ``max_gap``."""
    ok = allowed[code]
    if max_gap is not None:
        ok &= ~((code == BEFORE) & (b2 - x > max_gap))
        ok &= ~((code == AFTER) & (b1 - y > max_gap))
    return ok


def _every_end_allowed(b1, e1, o1, b2, e2, o2, allowed, max_gap) -> np.ndarray:
    """:func:`allen_satisfied` for pairs with an open end (int64 bounds, bool opens, the
    mask of :func:`_allowed`): every candidate end pair, the observed ends among them, in
    one evaluation.

    A closed end has one candidate, so a pair with one open end has 7 end pairs, not 49 (the
    other 42 repeat them); most open pairs of the benchmark stream have one open end."""
    xs, ys, owners = [], [], []
    for rows, x_open, y_open in (
        (np.flatnonzero(o1 & ~o2), True, False),
        (np.flatnonzero(~o1 & o2), False, True),
        (np.flatnonzero(o1 & o2), True, True),
    ):
        n = rows.size
        if n == 0:
            continue
        # (k_x, n) and (k_y, n) candidate ends, combined every way: (k_x * k_y, n)
        x = _end_candidates(e1[rows], b2[rows], e2[rows]) if x_open else e1[rows][None, :]
        y = _end_candidates(e2[rows], b1[rows], e1[rows]) if y_open else e2[rows][None, :]
        kx, ky = x.shape[0], y.shape[0]
        xs.append(np.repeat(x, ky, axis=0).reshape(-1))  # x varies slowest
        ys.append((np.repeat(y[None], kx, axis=0) if kx > 1 else y).reshape(-1))
        owners.append(np.repeat(rows[None, :], kx * ky, axis=0).reshape(-1))
    x, y, owner = (a[0] if len(a) == 1 else np.concatenate(a) for a in (xs, ys, owners))
    rb1, rb2 = b1[owner], b2[owner]
    code = allen_codes(rb1, x, rb2, y, 0.0)  # valid: x >= e1 >= b1, y >= e2 >= b2
    ok = np.ones(b1.size, dtype=bool)
    ok[owner[~_check(allowed, max_gap, code, rb1, rb2, x, y)]] = False
    return ok


def _end_candidates(end, other_begin, other_end) -> np.ndarray:
    """The ends an open interval's true end may be compared as, ``(7, n)``: the observed
    one, each bound of the other interval and one frame after (those it reaches), and beyond
    every bound (``OPEN - 1`` and ``OPEN``)."""
    out = np.empty((7, end.size), dtype=np.int64)
    out[0] = end
    out[1] = other_begin
    np.add(other_begin, 1, out=out[2])
    out[3] = other_end
    np.add(other_end, 1, out=out[4])
    out[5] = OPEN - 1
    out[6] = OPEN
    np.maximum(out, end, out=out)
    return out


def join_same_begin(key_a, begin_a, key_b, begin_b) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (ia, ib) with equal keys and equal begins: the paper's ``starts(a, b)``.

    Sorted by (ia, ib). Begins are always known, so open intervals take part.
    """
    ka, ba = _col(key_a, "key_a"), _col(begin_a, "begin_a")
    kb, bb = _col(key_b, "key_b"), _col(begin_b, "begin_b")
    return _equality_join(ka, ba, kb, bb)


def join_same_end(
    key_a, end_a, key_b, end_b, *, open_a=None, open_b=None
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (ia, ib) with equal keys and equal ends: the paper's ``ends(a, b)``.

    An open interval's true end is unknown, so it never has the same end as another fact here
    (two independent open facts may end at different frames). Sorted by (ia, ib).
    """
    ka, ea = _col(key_a, "key_a"), _col(end_a, "end_a")
    kb, eb = _col(key_b, "key_b"), _col(end_b, "end_b")
    ia, ib = _equality_join(ka, ea, kb, eb)
    oa = np.zeros(ka.size, bool) if open_a is None else _col(open_a, "open_a", ka.size, bool)
    ob = np.zeros(kb.size, bool) if open_b is None else _col(open_b, "open_b", kb.size, bool)
    keep = ~(oa[ia] | ob[ib])
    return ia[keep], ib[keep]


def _equality_join(ka, va, kb, vb) -> tuple[np.ndarray, np.ndarray]:
    if ka.size != va.size or kb.size != vb.size:
        raise ValueError("keys and values must have the same length")
    if ka.size == 0 or kb.size == 0:
        z = np.zeros(0, dtype=np.int64)
        return z, z
    coords = _Coords([ka, kb], [va, vb], 0)
    q, t = _expand(_Side(coords, kb, vb), coords, ka, va, va)
    p = _sorted_unique_pairs(q, t, np.zeros(q.size, dtype=np.int8))
    return p.ia, p.ib


def paper_starts(begin_i, begin) -> np.ndarray:
    """``starts(δi, δ)`` as the paper uses it: δ begins where δi begins (``begin_i ==
    begin``), whatever their ends (looser than Allen's ``s``, which needs ``end_i < end``)."""
    return np.asarray(begin_i) == np.asarray(begin)


def paper_ends(end_j, end, open_j=False, open_=False) -> np.ndarray:
    """``ends(δj, δ)`` as the paper uses it: δ ends where δj ends, whatever their begins
    (looser than Allen's ``f``).

    For intervals *formed* from δj (:func:`interval_from`), an open δj gives an open δ with the
    same end, so equal ``(end, open)`` means equal ends. Between independently observed facts
    use :func:`join_same_end`, which never matches open ends.
    """
    return (np.asarray(end_j) == np.asarray(end)) & (np.asarray(open_j) == np.asarray(open_))


def interval_from(begin_i, end_j, open_j=False):
    """The δ with ``starts(δi, δ)`` and ``ends(δj, δ)``: ``[begin_i, end_j)``, open when δj is.

    Returns
    -------
    begin, end : np.ndarray of int64
    open_end : np.ndarray of bool
    valid : np.ndarray of bool — ``begin < end`` (δ must be non-empty; docs/interactions.md)
    """
    b = np.asarray(begin_i, dtype=np.int64)
    e = np.asarray(end_j, dtype=np.int64)
    o = np.broadcast_to(np.asarray(open_j, dtype=bool), np.broadcast_shapes(b.shape, e.shape))
    return b, e, o.copy(), b < e
