"""``holds-in``: maximal intervals of fluents from relation series (issue #4 §1).

A relation series is a ``(n_frames, n_pairs)`` integer array of codes of one calculus (the
position of the relation in the calculus' ``owl:disjointUnionOf`` list,
:mod:`kg.grounding.vocabulary`), with ``UNKNOWN = -1`` where the relation could not be
computed (a masked or missing sample). A *fact type* is a set of codes: a base relation is one
code (``qs:ExternallyConnectedTo`` = {ec}), a derived relation several (``qs:Contact`` = every
RCC-8 relation but dc). The fact type **holds** at a frame when the code there is one of its
codes. For each (fact type, pair) the result has the maximal intervals in which it holds, as
``Facts`` (:mod:`kg.grounding.facts`), in the interval convention of
:mod:`kg.base.intervals`: integer frames, half-open ``[begin, end)``, an interval still holding
at the last frame open (``open_end=True``, ``end = n_frames``, never truncated to a closed one).

Noise handling (named parameters, the same in :class:`kg.grounding.time.online.OnlineHoldsIn`):

``close_gaps_frames`` (default 0)
    A gap of at most this many frames between two intervals of the same fact type and pair is
    closed: a contact that flickers off for two frames is one contact.
``min_frames`` (default 1)
    After gap closing, a *closed* interval shorter than this is dropped. An *open* interval
    (still holding at the last frame) is always kept: its true duration is unknown, at least
    what was seen, so it cannot be judged noise yet (this is also what makes the online result
    equal to the batch result).
hysteresis (:func:`hysteresis`, :func:`holds_in_quantity`)
    On the underlying continuous quantity: e.g. contact begins when the distance drops below
    2 cm and ends only when it rises above 3 cm.

**Unknown frames.** An UNKNOWN frame never counts as holding, for any fact type. A run of
unknown frames is a gap like any other, and so is closed when it is at most
``close_gaps_frames`` long: one missed detection does not split a contact, a long occlusion
does.

**Derived relations** get their own maximal intervals from the union of their member codes'
masks: ``qs:Contact`` over ``ec ec po po tpp`` is one interval, not three fragments.

**Frame times.** ``frame_times`` (seconds of each frame), when given, must be strictly
increasing: unsorted or duplicated timestamps are *rejected* (``ValueError`` naming the first
bad index) rather than sorted, because the rows of the code array are tied to them and
reordering would silently pair codes with the wrong times; the upstream reader is the place to
fix them.

Worked example (fact type {1}, one pair)::

    frame            0  1  2  3  4  5  6  7  8  9
    code             0  1  1 -1  1  1  0  0  1  1
    close_gaps=0     .  [1,3)   .  [4,6)  .  .  [8,10) open
    close_gaps=1     .  [1,        6)     .  .  [8,10) open
    close_gaps=2     .  [1,                      10) open

Everything is vectorised over pairs, with the steps of :func:`kg.base.intervals.maximal_intervals`:
the code array is scanned once for the runs of constant code of every pair
(:func:`~kg.base.intervals.code_runs`); each fact type then selects its runs and closes gaps
(:func:`~kg.base.intervals.close_gaps`) and drops short ones
(:func:`~kg.base.intervals.drop_short`, open ones kept) on those runs only, so the cost is one
pass over the codes plus O(number of runs) per fact type. (One boolean mask per fact type given
to ``maximal_intervals`` would build and scan a mask per fact type: about 20 times slower on
the streams of ``bench/temporal_bench.py``.)

Example
-------
>>> import numpy as np
>>> codes = np.array([[0], [1], [1], [-1], [1], [1], [0], [0], [1], [1]], dtype=np.int8)
>>> f = holds_in(codes, {"qs:Contact": {1}}, np.array([[3, 4]]), close_gaps_frames=1)
>>> list(zip(f.begin.tolist(), f.end.tolist(), f.open_end.tolist()))
[(1, 6, False), (8, 10, True)]
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping

import numpy as np

from kg.base.intervals import (
    DEFAULT_CLOSE_GAPS_FRAMES,
    DEFAULT_MIN_FRAMES,
    CodeRuns,
    check_noise,
    close_gaps,
    code_runs,
    drop_short,
)
from kg.grounding.facts import MAX_ARGS, NO_ARG, Facts
from kg.grounding.vocabulary import UNKNOWN, Calculus

__all__ = [
    "DEFAULT_CLOSE_GAPS_FRAMES",
    "DEFAULT_MIN_FRAMES",
    "args_table",
    "check_codes",
    "check_frame_times",
    "fact_type_codes",
    "fact_types_for",
    "facts_from_intervals",
    "holds_in",
    "holds_in_quantity",
    "holds_in_series",
    "holds_in_single",
    "hysteresis",
]

#: Cells per block of columns in :func:`hysteresis` (bounds the memory of its running maxima).
_BLOCK_CELLS = 1 << 21


def check_frame_times(frame_times, n_frames: int | None = None) -> np.ndarray:
    """Check that frame timestamps are strictly increasing; return them as float64.

    Raises
    ------
    ValueError
        If ``frame_times`` is not 1-D, does not have ``n_frames`` entries, contains NaN, or is
        not strictly increasing; the message names the first bad index (the first ``i`` with
        ``t[i] <= t[i - 1]``) and says whether it is a duplicate or out of order.
    """
    t = np.asarray(frame_times, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"frame_times must be 1-D, got shape {t.shape}")
    if n_frames is not None and t.shape[0] != n_frames:
        raise ValueError(f"frame_times has {t.shape[0]} entries for {n_frames} frames")
    nan = np.flatnonzero(np.isnan(t))
    if nan.size:
        raise ValueError(f"frame_times: timestamp at index {int(nan[0])} is NaN")
    bad = np.flatnonzero(t[1:] <= t[:-1])
    if bad.size:
        i = int(bad[0]) + 1
        kind = "duplicates" if t[i] == t[i - 1] else "is earlier than"
        raise ValueError(
            f"frame_times: timestamp at index {i} ({t[i]!r}) {kind} the one at index {i - 1} "
            f"({t[i - 1]!r}); timestamps must be strictly increasing (they are rejected, not "
            "sorted, so that codes are never paired with the wrong time)"
        )
    return t


def fact_type_codes(fact_types: Mapping[str, Collection[int]]) -> list[np.ndarray]:
    """The codes of each fact type, in order, as sorted int64 arrays (the form
    :meth:`~kg.base.intervals.CodeRuns.select` takes).

    Raises
    ------
    ValueError
        If a fact type has no codes or a negative one (``UNKNOWN`` never holds).
    """
    sets = []
    for name, members in fact_types.items():
        codes = np.array(sorted({int(c) for c in members}), dtype=np.int64)
        if codes.size == 0:
            raise ValueError(f"fact type {name!r} has no codes")
        if (codes < 0).any():
            raise ValueError(
                f"fact type {name!r} includes a negative code; UNKNOWN ({UNKNOWN}) never holds"
            )
        sets.append(codes)
    return sets


def args_table(args, n_pairs: int) -> np.ndarray:
    """Each pair's argument entities as a ``(n_pairs, MAX_ARGS)`` int64 table padded with
    ``NO_ARG`` (the ``Facts.args`` rows of its intervals); ``args`` is ``(n_pairs, k)`` or
    ``(n_pairs,)``."""
    a = np.asarray(args, dtype=np.int64)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] != n_pairs or a.shape[1] > MAX_ARGS:
        raise ValueError(
            f"args must be (n_pairs={n_pairs}, k<={MAX_ARGS}) entity indices, got shape {a.shape}"
        )
    full = np.full((n_pairs, MAX_ARGS), NO_ARG, dtype=np.int64)
    full[:, : a.shape[1]] = a
    return full


def check_codes(codes) -> np.ndarray:
    """``codes`` as a ``(n_frames, n_pairs)`` integer array (a 1-D series is one pair).

    Raises
    ------
    ValueError
        If it is not 1-D or 2-D, or not of an integer dtype.
    """
    c = np.asarray(codes)
    if c.ndim == 1:
        c = c[:, None]
    if c.ndim != 2:
        raise ValueError(f"codes must be (n_frames, n_pairs), got shape {c.shape}")
    if c.dtype.kind not in "iu":
        raise ValueError(f"codes must be an integer array, got dtype {c.dtype}")
    return c


def holds_in(
    codes,
    fact_types: Mapping[str, Collection[int]],
    args,
    *,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
    frame_times=None,
    first_fact_id: int = 0,
) -> Facts:
    """Maximal intervals of each fact type, per pair, from a relation series.

    Parameters
    ----------
    codes : (n_frames, n_pairs) int array
        Relation codes of one calculus per frame and pair; ``UNKNOWN`` (-1) never holds.
    fact_types : mapping of str to set of int
        Fact type IRI → the codes for which it holds, e.g. ``{RCC8 ec IRI: {ec}, QS.Contact:
        {ec, po, tpp, ntpp, tppi, ntppi, eq}}`` (see :func:`fact_types_for`). Base and derived
        relations may be mixed; each gets its own maximal intervals.
    args : (n_pairs, k) int array, k <= MAX_ARGS
        Entity indices of each pair's arguments in position order (subject, object[,
        reference]); padded with ``NO_ARG``.
    min_frames : int, default=1
        Closed intervals shorter than this (after gap closing) are dropped. Open ones are kept.
    close_gaps_frames : int, default=0
        Gaps (frames not holding, known or UNKNOWN) of at most this many frames are closed.
    frame_times : (n_frames,) float, optional
        Timestamps of the frames, only checked (strictly increasing, see the module docstring).
    first_fact_id : int, default=0
        ``fact_id`` of the first fact; ids are consecutive.

    Returns
    -------
    Facts
        ``types`` = the keys of ``fact_types`` in order; rows sorted by (type, pair, begin);
        ``open_end`` where the interval reaches the last frame (``end = n_frames``).

    Raises
    ------
    ValueError
        On bad shapes, parameters or timestamps (naming the first bad index).

    Example
    -------
    Two pairs; "A" is the base relation of code 1, "A or B" a derived one (codes 1 and 2),
    which is one interval where the codes alternate:

    >>> codes = np.array([[1, 0], [2, 1], [1, 1], [0, 1]])
    >>> f = holds_in(codes, {"A": {1}, "A or B": {1, 2}}, np.array([[0, 1], [0, 2]]))
    >>> [(f.types[t], a.tolist()[:2], int(b), int(e), bool(o))
    ...  for t, a, b, e, o in zip(f.type, f.args, f.begin, f.end, f.open_end)]
    ... # doctest: +NORMALIZE_WHITESPACE
    [('A', [0, 1], 0, 1, False), ('A', [0, 1], 2, 3, False), ('A', [0, 2], 1, 4, True),
     ('A or B', [0, 1], 0, 3, False), ('A or B', [0, 2], 1, 4, True)]
    """
    return _holds_in(
        codes,
        fact_types,
        args,
        min_frames=min_frames,
        close_gaps_frames=close_gaps_frames,
        frame_times=frame_times,
        first_fact_id=first_fact_id,
    )


def _holds_in(
    codes,
    fact_types: Mapping[str, Collection[int]],
    args,
    *,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
    frame_times=None,
    first_fact_id: int = 0,
    single_class: str | None = None,
) -> Facts:
    """:func:`holds_in`; ``single_class`` names a 1/0/-1 series whose values are checked."""
    codes = check_codes(codes)
    check_noise(min_frames, close_gaps_frames)
    n_frames, n_pairs = codes.shape
    if frame_times is not None:
        check_frame_times(frame_times, n_frames)
    table = args_table(args, n_pairs)
    sets = fact_type_codes(fact_types)
    runs = code_runs(codes, compact=True)
    if single_class is not None:
        bad = np.flatnonzero((runs.code < UNKNOWN) | (runs.code > 1))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"{single_class}: a single-class series must hold only 1, 0 or -1; pair "
                f"{int(runs.series[i])} has {int(runs.code[i])} at frame {int(runs.begin[i])}"
            )
    by_code = _RunsByCode(runs) if any(m.size == 1 for m in sets) else None
    parts = []
    for t, members in enumerate(sets):
        if members.size == 1:
            # A base relation: its runs are one slice of the runs sorted by code, and two
            # runs of one code are never adjacent, so only gap closing can merge them.
            pair, begin, end = by_code.slice(int(members[0]))
            if close_gaps_frames > 0:
                pair, begin, end = close_gaps(pair, begin, end, close_gaps_frames)
        else:
            sel = runs.select(members)
            pair, begin, end = close_gaps(
                runs.series[sel], runs.begin[sel], runs.end[sel], close_gaps_frames
            )
        pair, begin, end = drop_short(pair, begin, end, min_frames, open_at=n_frames)
        parts.append((t, pair, begin, end))
    return facts_from_intervals(
        tuple(fact_types), parts, table, first_fact_id=first_fact_id, data_end=n_frames
    )


class _RunsByCode:
    """The runs stably sorted by code: (pair, begin)-sorted within each code."""

    def __init__(self, runs: CodeRuns) -> None:
        code = runs.code
        if code.dtype.itemsize > 2:
            small = code.size == 0 or (code.min() >= -(2**15) and code.max() < 2**15)
            code = code.astype(np.int16) if small else code
        order = np.argsort(code, kind="stable")
        self.code = code[order]
        self.pair, self.begin, self.end = runs.series[order], runs.begin[order], runs.end[order]

    def slice(self, code: int):
        lo, hi = np.searchsorted(self.code, [code, code + 1])
        return self.pair[lo:hi], self.begin[lo:hi], self.end[lo:hi]


def facts_from_intervals(
    types: tuple[str, ...],
    parts,
    table: np.ndarray,
    *,
    first_fact_id: int = 0,
    data_end: int | None = None,
    open_end=None,
) -> Facts:
    """The ``Facts`` of intervals given per fact type.

    Parameters
    ----------
    types : tuple of str
        The fact type IRIs (``Facts.types``).
    parts : sequence of (type index, pair, begin, end)
        The intervals of one fact type each, as arrays; the rows come out in this order.
    table : (n_pairs, MAX_ARGS) int64
        The arguments of each pair (:func:`args_table`).
    first_fact_id : int, default=0
        ``fact_id`` of the first row; ids are consecutive.
    data_end : int, optional
        The end of the data: the intervals that reach it are open. Used when ``open_end`` is
        not given; without either, every interval is closed.
    open_end : (n,) bool, optional
        Which rows are open.
    """
    if parts:
        type_col = np.concatenate([np.full(p.size, t, dtype=np.int32) for t, p, _, _ in parts])
        pair = np.concatenate([p for _, p, _, _ in parts])
        begin = np.concatenate([b for _, _, b, _ in parts])
        end = np.concatenate([e for _, _, _, e in parts])
    else:
        type_col = np.zeros(0, dtype=np.int32)
        pair = begin = end = np.zeros(0, dtype=np.int64)
    if open_end is None:
        open_end = end == data_end if data_end is not None else np.zeros(end.size, dtype=bool)
    n = type_col.size
    return Facts(
        types=types,
        type=type_col,
        args=table[pair],
        begin=begin.astype(np.int64, copy=False),
        end=end.astype(np.int64, copy=False),
        open_end=np.asarray(open_end, dtype=bool),
        fact_id=np.arange(first_fact_id, first_fact_id + n, dtype=np.int64),
    )


def holds_in_single(
    series,
    fact_type: str,
    args,
    *,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
    frame_times=None,
    first_fact_id: int = 0,
) -> Facts:
    """:func:`holds_in` for a single-class relation whose series is 1 (holds), 0 (does not)
    or -1 (UNKNOWN), e.g. the motion relations (``qs:Approaching``). Other values are refused.
    """
    return _holds_in(
        series,
        {fact_type: {1}},
        args,
        min_frames=min_frames,
        close_gaps_frames=close_gaps_frames,
        frame_times=frame_times,
        first_fact_id=first_fact_id,
        single_class=fact_type,
    )


def hysteresis(values, enter_below: float, exit_above: float) -> np.ndarray:
    """A two-threshold switch on a continuous quantity, per column.

    The state becomes true at a frame where ``value < enter_below``, and false at a frame
    where ``value > exit_above``; in between (``enter_below <= value <= exit_above``) it keeps
    its previous value. It starts false. A NaN frame is false (unknown never holds) and does
    not change the latched state, which resumes after it.

    Vectorised: the state at frame t is set by the last frame <= t that was below
    ``enter_below`` or above ``exit_above``; both are running maxima of frame indices
    (``np.maximum.accumulate``), computed in blocks of columns to bound memory.

    Parameters
    ----------
    values : (n_frames,) or (n_frames, n_series) float
        E.g. distances in metres.
    enter_below, exit_above : float
        Thresholds, ``enter_below <= exit_above`` (equal: a plain threshold ``value <
        enter_below`` except on frames exactly at it, which keep the state).

    Returns
    -------
    np.ndarray of bool, the shape of ``values``

    Example
    -------
    >>> hysteresis([5.0, 1.9, 2.5, 2.9, 3.1, 2.5], 2.0, 3.0).tolist()
    [False, True, True, True, False, False]
    """
    v = np.asarray(values, dtype=np.float64)
    if not (np.isfinite(enter_below) and np.isfinite(exit_above)) or enter_below > exit_above:
        raise ValueError(
            f"hysteresis needs finite enter_below <= exit_above, got {enter_below}, {exit_above}"
        )
    squeeze = v.ndim == 1
    if squeeze:
        v = v[:, None]
    if v.ndim != 2:
        raise ValueError(f"values must be (n_frames,) or (n_frames, n_series), got {v.shape}")
    n_frames, n_series = v.shape
    out = np.zeros(v.shape, dtype=bool)
    idx_dtype = np.int32 if n_frames < np.iinfo(np.int32).max else np.int64
    frames = np.arange(n_frames, dtype=idx_dtype)[:, None]
    width = max(1, _BLOCK_CELLS // max(n_frames, 1))
    for s in range(0, n_series, width):
        block = v[:, s : s + width]
        last_enter = np.maximum.accumulate(np.where(block < enter_below, frames, -1), axis=0)
        last_exit = np.maximum.accumulate(np.where(block > exit_above, frames, -1), axis=0)
        out[:, s : s + width] = (last_enter > last_exit) & ~np.isnan(block)
    return out[:, 0] if squeeze else out


def holds_in_quantity(
    values,
    fact_type: str,
    args,
    *,
    enter_below: float,
    exit_above: float,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
    frame_times=None,
    first_fact_id: int = 0,
) -> Facts:
    """Maximal intervals of a fluent defined by :func:`hysteresis` on a continuous quantity
    (NaN frames are UNKNOWN), e.g. contact with ``enter_below=0.02, exit_above=0.03`` metres.
    """
    v = np.asarray(values, dtype=np.float64)
    state = hysteresis(v, enter_below, exit_above).astype(np.int8)
    state[np.isnan(v)] = UNKNOWN
    return holds_in_single(
        state,
        fact_type,
        args,
        min_frames=min_frames,
        close_gaps_frames=close_gaps_frames,
        frame_times=frame_times,
        first_fact_id=first_fact_id,
    )


def fact_types_for(
    calculus: Calculus, derived: Mapping[str, Iterable[str]] | None = None
) -> dict[str, frozenset[int]]:
    """Fact types for :func:`holds_in`: every base relation of ``calculus`` (its IRI → its
    code), then each derived relation IRI → the codes of the listed short names.

    >>> from kg.grounding.vocabulary import rcc8
    >>> types = fact_types_for(rcc8(), {"qs:Contact": ["ec", "po", "tpp", "ntpp", "tppi",
    ...                                                "ntppi", "eq"]})
    >>> sorted(types["qs:Contact"]) == sorted(rcc8().code(s) for s in ["ec", "po", "tpp",
    ...                                       "ntpp", "tppi", "ntppi", "eq"])
    True
    """
    types = {iri: frozenset({code}) for code, iri in enumerate(calculus.relations)}
    for iri, shorts in (derived or {}).items():
        types[iri] = frozenset(calculus.code(s) for s in shorts)
    return types


def holds_in_series(
    series,
    fact_types: Mapping[str, Collection[int]] | None = None,
    *,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
    frame_times=None,
    first_fact_id: int = 0,
) -> Facts:
    """:func:`holds_in` of a relation series object (``codes``, ``pairs``, ``calculus``, as
    ``kg.grounding.series.RelationSeries``).

    With ``fact_types=None``: every base relation of a JEPD calculus, or, when ``calculus`` is
    the IRI of a single-class relation, that relation (codes 1/0/-1, checked). Pass
    ``fact_types`` (e.g. from :func:`fact_types_for` with derived relations) to choose.
    """
    params = dict(
        min_frames=min_frames,
        close_gaps_frames=close_gaps_frames,
        frame_times=frame_times,
        first_fact_id=first_fact_id,
    )
    if isinstance(series.calculus, str):
        if fact_types is None:
            return holds_in_single(series.codes, series.calculus, series.pairs, **params)
        return holds_in(series.codes, fact_types, series.pairs, **params)
    if fact_types is None:
        fact_types = fact_types_for(series.calculus)
    return holds_in(series.codes, fact_types, series.pairs, **params)
