"""Set algebra on keyed lists of maximal intervals: union, intersection, difference, complement.

This is the interval manipulation of RTEC (Artikis, Sergot & Paliouras 2015, "An event calculus
for event recognition", IEEE TKDE 27(4), 895-908): a fluent's value is a list of maximal
intervals, and every operation on such lists is a linear merge of sorted lists, with the n-ary
operations as folds of the binary ones. Here the lists of *many* fluents are processed at once:
the engine works on thousands of fluents (one list per fluent and argument tuple), so every
function takes and returns one :class:`IntervalLists` table holding all of them, keyed.

Representation
--------------
- Intervals follow the convention of :mod:`kg.base.intervals`: integer frames, an interval
  ``(begin, end)`` is the **half-open** ``[begin, end)``, holding at frames ``begin, …, end - 1``.
- An :class:`IntervalLists` is three int64 columns ``key, begin, end``. Rows with the same
  ``key`` form one list (one fluent instance). Rows are **sorted by (key, begin)**, and within a
  key the intervals are **non-empty, disjoint and non-adjacent** (``begin < end`` and
  ``begin[i] > end[i - 1]``): they are *maximal* intervals. Every function checks this of its
  inputs (``check=False`` skips the O(n) check) and guarantees it of its outputs.
- **Open ends.** An interval still holding when the data ended has ``end == OPEN``, the bound
  :mod:`kg.base.intervals` defines for an unknown end (the largest int64, which compares after
  every frame), since a list has no flag column; :func:`from_facts` / :func:`to_facts_end`
  convert to and from the tables' form (``open_end`` flag, ``end`` = frame up to which it was
  observed).

Operations, per key (a key missing from an input has the empty list there):

===========================  ==================================================================
``union(a, b)``              frames in a or in b
``intersection(a, b)``       frames in a and in b
``difference(a, b)``         frames in a and not in b (relative complement, RTEC's
                             ``relative_complement_all`` with one list)
``complement(a, s, e)``      frames of the span [s, e) not in a: ``difference(span, a)``, as in
                             RTEC, where complement is defined through relative complement
``union_all(lists)``         fold of ``union``
``intersect_all(lists)``     fold of ``intersection``
``relative_complement_all``  a minus the union of the others
===========================  ==================================================================

Lists are built from :class:`IntervalLists` rows that already meet the preconditions, from any
rows by :func:`normalise`, or from ``Facts`` columns by :func:`from_facts`.

Worked example (one key)::

    frame      0 1 2 3 4 5 6 7 8 9 …
    a          . x x x . . x x x x →     [1, 4), [6, OPEN)
    b          . . . x x x x . . . .     [3, 7)
    union      . x x x x x x x x x →     [1, OPEN)
    intersect  . . . x . . x . . . .     [3, 4), [6, 7)
    a − b      . x x . . . . x x x →     [1, 3), [7, OPEN)
    ¬a in [0, 9)  x . . . x x . . .      [0, 1), [4, 6)

How: each interval contributes a +w event at its begin and a -w event at its end; the events
of all inputs are merged in (key, frame) order (one stable sort of already-sorted runs, i.e. a
k-way merge) and a running sum tells, after all events of one frame, whether the frame is in
the result (union: sum ≥ 1; intersection of k lists: sum = k; difference: a weighs 1, b 2,
and the frame is in a − b when the sum is exactly 1). Transitions of that predicate are the
result's maximal intervals, non-adjacent because events at the same frame are applied together.
The n-ary folds are computed by one such merge, which gives the same lists as folding the
binary operation (tested).

Example
-------
>>> a = IntervalLists.single([(1, 4), (6, OPEN)])
>>> b = IntervalLists.single([(3, 7)])
>>> difference(a, b).as_tuples()
[(0, 1, 3), (0, 7, 9223372036854775807)]
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import OPEN

__all__ = [
    "OPEN",
    "IntervalLists",
    "check_lists",
    "complement",
    "difference",
    "from_facts",
    "intersect_all",
    "intersection",
    "normalise",
    "relative_complement_all",
    "to_facts_end",
    "union",
    "union_all",
]


@dataclass(frozen=True)
class IntervalLists:
    """Many lists of maximal half-open intervals, keyed (see the module docstring).

    Attributes
    ----------
    key, begin, end : (n,) int64
        Sorted by (key, begin); within a key non-empty, disjoint and non-adjacent;
        ``end == OPEN`` for an interval still open.
    """

    key: np.ndarray
    begin: np.ndarray
    end: np.ndarray

    def __post_init__(self) -> None:
        for name in ("key", "begin", "end"):
            arr = np.asarray(getattr(self, name), dtype=np.int64)
            if arr.ndim != 1:
                raise ValueError(f"IntervalLists: {name} must be 1-D, got shape {arr.shape}")
            object.__setattr__(self, name, arr)
        if not (self.key.shape == self.begin.shape == self.end.shape):
            raise ValueError("IntervalLists: key, begin and end must have the same length")

    @classmethod
    def single(cls, intervals: Iterable[tuple[int, int]], key: int = 0) -> IntervalLists:
        """One list (all rows with ``key``) from ``(begin, end)`` pairs, in order."""
        pairs = np.asarray(list(intervals), dtype=np.int64).reshape(-1, 2)
        return cls(np.full(len(pairs), key, dtype=np.int64), pairs[:, 0], pairs[:, 1])

    @classmethod
    def empty(cls) -> IntervalLists:
        z = np.zeros(0, dtype=np.int64)
        return cls(z, z, z)

    @property
    def open_end(self) -> np.ndarray:
        """(n,) bool: the interval is open (``end == OPEN``)."""
        return self.end == OPEN

    def as_tuples(self) -> list[tuple[int, int, int]]:
        """Rows as ``(key, begin, end)`` tuples (for tests and printing)."""
        return list(zip(self.key.tolist(), self.begin.tolist(), self.end.tolist(), strict=True))

    def __len__(self) -> int:
        return int(self.key.shape[0])


def check_lists(lists: IntervalLists, name: str = "intervals") -> None:
    """Raise ``ValueError`` unless ``lists`` meets the preconditions of the module docstring.

    The message names the first offending row.
    """
    k, b, e = lists.key, lists.begin, lists.end
    bad = np.flatnonzero(b >= e)
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name}: row {i} is empty or reversed: [{int(b[i])}, {int(e[i])}) "
            "(begin must be < end)"
        )
    if k.size > 1:
        same = k[1:] == k[:-1]
        unsorted = np.flatnonzero(k[1:] < k[:-1])
        if unsorted.size:
            i = int(unsorted[0]) + 1
            raise ValueError(
                f"{name}: row {i} is not sorted by key ({int(k[i - 1])} > {int(k[i])})"
            )
        clash = np.flatnonzero(same & (b[1:] <= e[:-1]))
        if clash.size:
            i = int(clash[0]) + 1
            raise ValueError(
                f"{name}: rows {i - 1} and {i} of key {int(k[i])} are unsorted, overlapping or "
                f"adjacent: [{int(b[i - 1])}, {int(e[i - 1])}) then [{int(b[i])}, {int(e[i])}) "
                "(lists must hold sorted, disjoint, non-adjacent maximal intervals)"
            )


def normalise(key, begin, end) -> IntervalLists:
    """Per key, the maximal intervals of the frames covered by arbitrary rows ``[begin, end)``
    (in any order, overlapping, adjacent or empty): lists that meet the preconditions of the
    module docstring. One sort, then a linear merge (a running maximum of the ends). An end
    may be ``OPEN``.

    >>> normalise([1, 0, 0, 0], [0, 5, 1, 3], [2, 7, 4, 3]).as_tuples()
    [(0, 1, 4), (0, 5, 7), (1, 0, 2)]
    """
    key, begin, end = (np.asarray(x, dtype=np.int64) for x in (key, begin, end))
    keep = end > begin
    key, begin, end = key[keep], begin[keep], end[keep]
    if key.size == 0:
        return IntervalLists(key, begin, end)
    is_open = end == OPEN
    beyond = None
    if is_open.any():  # a finite end beyond every bound stands for OPEN in the arithmetic
        beyond = max(int(end[~is_open].max(initial=0)), int(begin.max())) + 1
        end = np.where(is_open, beyond, end)
    order = np.lexsort((begin, key))
    key, begin, end = key[order], begin[order], end[order]
    span = int(end.max()) - int(begin.min()) + 2
    shifted = end - int(begin.min())
    run_max = np.maximum.accumulate(key * span + shifted) - key * span + int(begin.min())
    start = np.ones(key.size, dtype=bool)
    start[1:] = (key[1:] != key[:-1]) | (begin[1:] > run_max[:-1])
    first = np.flatnonzero(start)
    merged_end = np.maximum.reduceat(end, first)
    if beyond is not None:
        merged_end[merged_end == beyond] = OPEN
    return IntervalLists(key[first], begin[first], merged_end)


def from_facts(key, begin, end, open_end) -> IntervalLists:
    """``IntervalLists`` from ``Facts``-style columns (``open_end`` flag → ``end = OPEN``).

    The rows must already be sorted by (key, begin); they are not reordered.
    """
    end = np.where(np.asarray(open_end, dtype=bool), OPEN, np.asarray(end, dtype=np.int64))
    return IntervalLists(key, begin, end)


def to_facts_end(lists: IntervalLists, data_end: int) -> tuple[np.ndarray, np.ndarray]:
    """``(end, open_end)`` in the ``Facts`` convention: an open end becomes ``data_end``."""
    is_open = lists.open_end
    return np.where(is_open, np.int64(data_end), lists.end), is_open


def _sweep(
    parts: Sequence[tuple[IntervalLists, int]], accept, *, check: bool, names: Sequence[str]
) -> IntervalLists:
    """Maximal intervals of the frames whose weighted coverage sum satisfies ``accept``.

    ``parts`` are ``(lists, weight)``; ``accept(sum)`` must be False for a sum of 0 (so every
    key's last event closes the result).
    """
    if check:
        for (lists, _), name in zip(parts, names, strict=True):
            check_lists(lists, name)
    total = sum(len(lists) for lists, _ in parts)
    if total == 0:
        return IntervalLists.empty()
    keys = np.concatenate([np.concatenate((p.key, p.key)) for p, _ in parts])
    times = np.concatenate([np.concatenate((p.begin, p.end)) for p, _ in parts])
    delta = np.concatenate([np.repeat(np.array([w, -w], dtype=np.int64), len(p)) for p, w in parts])
    order = _merge_order(keys, times)
    keys, times, delta = keys[order], times[order], delta[order]
    running = np.cumsum(delta)
    # The state after the last event of each (key, frame) group.
    last = np.ones(keys.size, dtype=bool)
    last[:-1] = (keys[1:] != keys[:-1]) | (times[1:] != times[:-1])
    g_key, g_time = keys[last], times[last]
    state = accept(running[last])
    prev = np.zeros_like(state)
    prev[1:] = state[:-1] & (g_key[1:] == g_key[:-1])
    starts = np.flatnonzero(state & ~prev)
    ends = np.flatnonzero(~state & prev)
    return IntervalLists(g_key[starts], g_time[starts], g_time[ends])


def _merge_order(keys: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Order of events by (key, time): the inputs are concatenations of sorted runs, so a
    stable sort (timsort) on one composite int64 merges them; lexsort when it would overflow."""
    kmin, kmax = int(keys.min()), int(keys.max())
    finite = times != OPEN
    tmin = int(times.min())
    tmax = int(times[finite].max()) if finite.any() else tmin
    span = tmax - tmin + 2  # one extra slot for OPEN
    if (kmax - kmin + 1) * span < 2**62:
        t = np.where(finite, times - tmin, span - 1)
        return np.argsort((keys - kmin) * span + t, kind="stable")
    return np.lexsort((times, keys))


def union(a: IntervalLists, b: IntervalLists, *, check: bool = True) -> IntervalLists:
    """Per key, the maximal intervals of the frames in ``a`` or in ``b`` (RTEC ``union_all``
    of two lists)."""
    return _sweep([(a, 1), (b, 1)], lambda s: s >= 1, check=check, names=("a", "b"))


def intersection(a: IntervalLists, b: IntervalLists, *, check: bool = True) -> IntervalLists:
    """Per key, the maximal intervals of the frames in both ``a`` and ``b``."""
    return _sweep([(a, 1), (b, 1)], lambda s: s == 2, check=check, names=("a", "b"))


def difference(a: IntervalLists, b: IntervalLists, *, check: bool = True) -> IntervalLists:
    """Per key, the maximal intervals of the frames in ``a`` and not in ``b`` (relative
    complement of ``b`` in ``a``)."""
    return _sweep([(a, 1), (b, 2)], lambda s: s == 1, check=check, names=("a", "b"))


def union_all(lists: Sequence[IntervalLists], *, check: bool = True) -> IntervalLists:
    """Per key, the union of all ``lists`` (equal to folding :func:`union`)."""
    names = [f"lists[{i}]" for i in range(len(lists))]
    return _sweep([(x, 1) for x in lists], lambda s: s >= 1, check=check, names=names)


def intersect_all(lists: Sequence[IntervalLists], *, check: bool = True) -> IntervalLists:
    """Per key, the intersection of all ``lists`` (equal to folding :func:`intersection`).

    A key absent from any list has an empty intersection. An empty sequence is refused (its
    intersection would be all time).
    """
    if not lists:
        raise ValueError(
            "intersect_all: needs at least one list (the empty intersection is unbounded)"
        )
    k = len(lists)
    names = [f"lists[{i}]" for i in range(k)]
    return _sweep([(x, 1) for x in lists], lambda s: s == k, check=check, names=names)


def relative_complement_all(
    a: IntervalLists, others: Sequence[IntervalLists], *, check: bool = True
) -> IntervalLists:
    """Per key, the frames of ``a`` in none of ``others`` (RTEC ``relative_complement_all``)."""
    names = ["a", *(f"others[{i}]" for i in range(len(others)))]
    parts = [(a, 1), *((x, 2) for x in others)]
    return _sweep(parts, lambda s: s == 1, check=check, names=names)


def complement(
    a: IntervalLists,
    span_begin: int,
    span_end: int,
    *,
    keys: Iterable[int] | np.ndarray | None = None,
    check: bool = True,
) -> IntervalLists:
    """Per key, the frames of the span ``[span_begin, span_end)`` not in ``a``.

    Defined, as in RTEC, through relative complement: ``difference(span, a)`` with the span
    repeated for every key. ``span_end`` may be ``OPEN``.

    Parameters
    ----------
    keys : array_like of int, optional
        The keys to complement; a key absent from ``a`` gets the whole span. Default: the
        keys present in ``a``.
    """
    if span_begin >= span_end:
        raise ValueError(f"complement: empty span [{span_begin}, {span_end})")
    if keys is None:
        k = np.unique(a.key)
    else:
        k = np.unique(np.asarray(keys if isinstance(keys, np.ndarray) else list(keys), np.int64))
    span = IntervalLists(k, np.full(k.size, span_begin), np.full(k.size, span_end))
    if check:
        check_lists(a, "a")
    return difference(span, a, check=False)
