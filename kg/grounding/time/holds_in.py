"""``holds-in``: maximal intervals of fluents from relation series (issue #4 §1).

A relation series is a ``(n_frames, n_pairs)`` integer array of codes of one calculus (the
position of the relation in the calculus' ``owl:disjointUnionOf`` list,
:mod:`kg.grounding.vocabulary`), with ``UNKNOWN = -1`` where the relation could not be
computed (a masked or missing sample). A *fact type* is a set of codes: a base relation is one
code (``qs:ExternallyConnectedTo`` = {ec}), a derived relation several (``qs:Contact`` = every
RCC-8 relation but dc). The fact type **holds** at a frame when the code there is one of its
codes. For each (fact type, pair) the result has the maximal intervals in which it holds, as
``Facts`` (:mod:`kg.grounding.facts`), in the interval convention of
:mod:`kg.base.intervals`: integer frames, half-open ``[begin, end)``.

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

**Open ends.** An interval that still holds at the last frame has ``open_end=True`` and
``end = n_frames`` (the end of the data so far); it is never silently truncated to a closed
one. The beginning of the data is not marked: an interval starting at frame 0 starts there.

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

Everything is vectorised over pairs: the code array is scanned once (in cache-sized blocks of
frames) for the frames where a pair's code changes; the rest works on those runs only, so the
cost is one pass over the codes plus O(number of runs) per fact type.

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
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import DEFAULT_CLOSE_GAPS_FRAMES, DEFAULT_MIN_FRAMES
from kg.grounding.facts import MAX_ARGS, NO_ARG, Facts
from kg.grounding.vocabulary import UNKNOWN, Calculus

__all__ = [
    "DEFAULT_CLOSE_GAPS_FRAMES",
    "DEFAULT_MIN_FRAMES",
    "CodeRuns",
    "check_frame_times",
    "code_runs",
    "fact_types_for",
    "holds_in",
    "holds_in_quantity",
    "holds_in_series",
    "holds_in_single",
    "hysteresis",
]

#: Frames scanned per block (keeps the change mask in cache; the result does not depend on it).
_BLOCK_CELLS = 1 << 21
#: 64-bit words compared per block by the word-wide change scan.
_WORD_BLOCK = 1 << 16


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


def _check_noise(min_frames: int, close_gaps_frames: int) -> None:
    if int(min_frames) != min_frames or min_frames < 1:
        raise ValueError(f"min_frames must be an integer >= 1, got {min_frames!r}")
    if int(close_gaps_frames) != close_gaps_frames or close_gaps_frames < 0:
        raise ValueError(f"close_gaps_frames must be an integer >= 0, got {close_gaps_frames!r}")


@dataclass(frozen=True)
class CodeRuns:
    """Runs of constant code, sorted by (pair, begin); they tile ``[offset, offset + n_frames)``
    for every pair. ``begin``, ``end`` are absolute frames (``offset`` added)."""

    pair: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    code: np.ndarray


def code_runs(codes: np.ndarray, *, offset: int = 0) -> CodeRuns:
    """Maximal runs of equal code in every column of a ``(n_frames, n_pairs)`` code array.

    One pass over the codes, in blocks of frames; then O(runs). ``offset`` is added to the
    frame numbers (for windows of a stream).
    """
    runs = _code_runs(codes, offset=offset)
    return CodeRuns(*(x.astype(np.int64, copy=False) for x in runs))


def _code_runs(codes: np.ndarray, *, offset: int = 0) -> tuple[np.ndarray, ...]:
    """:func:`code_runs` as ``(pair, begin, end, code)``, in int32 where it fits (frames,
    pairs) and the codes' own dtype (code)."""
    n_frames, n_pairs = codes.shape
    if n_frames == 0 or n_pairs == 0:
        z = np.zeros(0, dtype=np.int64)
        return z, z, z, z
    flat, new_code = _change_cells(codes)
    small = n_frames * n_pairs + offset < np.iinfo(np.int32).max
    idx = np.int32 if small else np.int64
    # A change between frames f and f + 1 of pair p starts a run at f + 1.
    frame, pair = np.divmod(flat.astype(idx, copy=False), idx(n_pairs))
    n = n_pairs + flat.size
    start_pair = np.empty(n, dtype=idx)
    start_pair[:n_pairs] = np.arange(n_pairs, dtype=idx)
    start_pair[n_pairs:] = pair
    start_frame = np.empty(n, dtype=idx)
    start_frame[:n_pairs] = offset
    np.add(frame, idx(offset + 1), out=start_frame[n_pairs:])
    start_code = np.concatenate((codes[0], new_code))
    # Changes come frame-major; a stable sort by pair makes them (pair, frame)-sorted.
    sort_key = start_pair.astype(np.int16) if n_pairs <= np.iinfo(np.int16).max else start_pair
    order = np.argsort(sort_key, kind="stable")
    start_pair, start_frame = start_pair[order], start_frame[order]
    end_frame = np.empty_like(start_frame)
    end_frame[:-1] = start_frame[1:]
    last = np.ones(start_pair.size, dtype=bool)
    last[:-1] = start_pair[1:] != start_pair[:-1]
    end_frame[last] = n_frames + offset
    return start_pair, start_frame, end_frame, start_code[order]


def _change_cells(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted flat indices ``f * n_pairs + p`` of the cells where ``codes[f + 1, p] !=
    codes[f, p]``, and the new codes ``codes[f + 1, p]`` there: one pass over the codes in
    blocks of frames (the new codes are read while the block is in cache).

    A C-contiguous array is compared 8 bytes at a time (a cell and the one ``n_pairs`` cells
    later lie ``n_pairs * itemsize`` bytes apart in the flat buffer); only the words that
    differ are then split into cells."""
    n_frames, n_pairs = codes.shape
    if n_frames < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=codes.dtype)
    if codes.flags.c_contiguous and 8 % codes.itemsize == 0:
        return _change_cells_words(codes)
    block = max(1, _BLOCK_CELLS // n_pairs)
    buf = np.empty((min(block, max(n_frames - 1, 1)), n_pairs), dtype=bool)
    found, values = [], []
    for s in range(0, n_frames - 1, block):
        e = min(s + block, n_frames - 1)
        b = buf[: e - s]
        nxt = codes[s + 1 : e + 1]
        np.not_equal(nxt, codes[s:e], out=b)
        flat = np.flatnonzero(b)
        if flat.size:
            values.append(nxt.reshape(-1)[flat] if nxt.flags.c_contiguous else nxt[b])
            found.append(flat + s * n_pairs)
    if not found:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=codes.dtype)
    return np.concatenate(found), np.concatenate(values)


def _change_cells_words(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_change_cells` of a C-contiguous array, comparing 64-bit words."""
    n_frames, n_pairs = codes.shape
    item = codes.itemsize
    per_word = 8 // item
    flat = codes.reshape(-1)
    raw = flat.view(np.uint8)
    n_cells = (n_frames - 1) * n_pairs  # cells that have a successor n_pairs cells later
    n_words = n_cells // per_word
    shift = n_pairs * item  # bytes between a cell and the same pair one frame later
    block = max(1, _WORD_BLOCK)
    buf = np.empty(min(block, max(n_words, 1)), dtype=bool)
    found, values = [], []
    for w0 in range(0, n_words, block):
        m = min(block, n_words - w0)
        cur = np.ndarray((m,), np.uint64, buffer=raw, offset=w0 * 8)
        nxt = np.ndarray((m,), np.uint64, buffer=raw, offset=w0 * 8 + shift)
        b = buf[:m]
        np.not_equal(nxt, cur, out=b)
        words = np.flatnonzero(b)
        if words.size:
            nw = nxt[words].view(codes.dtype)
            q = np.flatnonzero(cur[words].view(codes.dtype) != nw)
            found.append((words[q // per_word] + w0) * per_word + q % per_word)
            values.append(nw[q])
    tail = n_words * per_word
    if tail < n_cells:
        cur, nxt = flat[tail:n_cells], flat[tail + n_pairs : n_cells + n_pairs]
        idx = np.flatnonzero(nxt != cur)
        if idx.size:
            found.append(idx + tail)
            values.append(nxt[idx])
    if not found:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=codes.dtype)
    return np.concatenate(found), np.concatenate(values)


def _merge(pair, begin, end, close_gaps_frames: int):
    """Merge consecutive intervals of the same pair whose gap is <= close_gaps_frames (a gap
    of 0 joins runs of different member codes of a derived relation). Input sorted by
    (pair, begin)."""
    if pair.size < 2:
        return pair, begin, end
    merge = (pair[1:] == pair[:-1]) & (begin[1:] - end[:-1] <= close_gaps_frames)
    if not merge.any():
        return pair, begin, end
    keep_start = np.ones(pair.size, dtype=bool)
    keep_start[1:] = ~merge
    last_of_group = np.ones(pair.size, dtype=bool)
    last_of_group[:-1] = keep_start[1:]
    return pair[keep_start], begin[keep_start], end[last_of_group]


def _membership(fact_types: Mapping[str, Collection[int]]) -> list[np.ndarray]:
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


def _args_table(args, n_pairs: int) -> np.ndarray:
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


def _check_codes(codes) -> np.ndarray:
    c = np.asarray(codes)
    if c.ndim == 1:
        c = c[:, None]
    if c.ndim != 2:
        raise ValueError(f"codes must be (n_frames, n_pairs), got shape {c.shape}")
    if c.dtype.kind not in "iu":
        raise ValueError(f"codes must be an integer array, got dtype {c.dtype}")
    return c


def _select(runs: CodeRuns, members: np.ndarray) -> np.ndarray:
    """Mask of the runs whose code is one of ``members`` (via a lookup table)."""
    if runs.code.size == 0:
        return np.zeros(0, dtype=bool)
    lo = min(int(runs.code.min()), 0)
    hi = max(int(runs.code.max()), int(members.max()))
    lut = np.zeros(hi - lo + 1, dtype=bool)
    lut[members - lo] = True
    return lut[runs.code.astype(np.intp) - lo]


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
    codes = _check_codes(codes)
    _check_noise(min_frames, close_gaps_frames)
    n_frames, n_pairs = codes.shape
    if frame_times is not None:
        check_frame_times(frame_times, n_frames)
    table = _args_table(args, n_pairs)
    sets = _membership(fact_types)
    runs = CodeRuns(*_code_runs(codes))
    if single_class is not None:
        bad = np.flatnonzero((runs.code < UNKNOWN) | (runs.code > 1))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"{single_class}: a single-class series must hold only 1, 0 or -1; pair "
                f"{int(runs.pair[i])} has {int(runs.code[i])} at frame {int(runs.begin[i])}"
            )
    by_code = _RunsByCode(runs) if any(m.size == 1 for m in sets) else None
    parts = []
    for t, members in enumerate(sets):
        if members.size == 1:
            # A base relation: its runs are one slice of the runs sorted by code, and two
            # runs of one code are never adjacent, so only gap closing can merge them.
            pair, begin, end = by_code.slice(int(members[0]))
            if close_gaps_frames > 0:
                pair, begin, end = _merge(pair, begin, end, close_gaps_frames)
        else:
            sel = _select(runs, members)
            pair, begin, end = _merge(
                runs.pair[sel], runs.begin[sel], runs.end[sel], close_gaps_frames
            )
        if min_frames > 1:
            keep = (end - begin >= min_frames) | (end == n_frames)
            pair, begin, end = pair[keep], begin[keep], end[keep]
        parts.append((t, pair, begin, end))
    return _to_facts(tuple(fact_types), parts, table, n_frames, first_fact_id)


class _RunsByCode:
    """The runs stably sorted by code: (pair, begin)-sorted within each code."""

    def __init__(self, runs: CodeRuns) -> None:
        code = runs.code
        if code.dtype.itemsize > 2:
            small = code.size == 0 or (code.min() >= -(2**15) and code.max() < 2**15)
            code = code.astype(np.int16) if small else code
        order = np.argsort(code, kind="stable")
        self.code = code[order]
        self.pair, self.begin, self.end = runs.pair[order], runs.begin[order], runs.end[order]

    def slice(self, code: int):
        lo, hi = np.searchsorted(self.code, [code, code + 1])
        return self.pair[lo:hi], self.begin[lo:hi], self.end[lo:hi]


def _to_facts(types, parts, table, data_end: int | None, first_fact_id: int, open_mask=None):
    if parts:
        type_col = np.concatenate([np.full(p.size, t, dtype=np.int32) for t, p, _, _ in parts])
        pair = np.concatenate([p for _, p, _, _ in parts])
        begin = np.concatenate([b for _, _, b, _ in parts])
        end = np.concatenate([e for _, _, _, e in parts])
    else:
        type_col = np.zeros(0, dtype=np.int32)
        pair = begin = end = np.zeros(0, dtype=np.int64)
    open_end = (end == data_end) if open_mask is None else open_mask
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
