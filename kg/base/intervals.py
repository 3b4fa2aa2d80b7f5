"""Frame intervals: the convention every module follows, runs of codes, maximal intervals.

The interval convention
-----------------------
This is the one statement of it; every module that handles intervals points here.

- Time is the integer **frame index**; seconds are ``frame / frame_rate`` from the episode start.
- An interval ``[begin, end)`` is **half-open**: it holds at frames ``begin, …, end - 1``, and
  ``end`` is the first frame at which it no longer holds. So two intervals *meet* (Allen 1983)
  exactly when ``a.end == b.begin``, with no floating-point tolerance.
- **Open end.** An interval still holding at the last frame of the data is *open*: its true end
  is not known yet, only that it is some frame ``>= end``. It is recorded as ``open_end = True``
  with ``end`` = the end of the data so far (the frame up to which it was observed), never
  truncated to a closed interval; every table of intervals does so (:class:`IntervalSet`,
  ``kg.grounding.facts.Facts``, the inputs of the Allen joins and of the rule engine). Where a
  computation needs the unknown end *as a bound* — the keyed interval lists of
  ``kg.grounding.time.interval_algebra``, or the check that an Allen relation holds for every
  possible true end — that bound is :data:`OPEN`, which compares after every frame
  (``interval_algebra.from_facts`` / ``to_facts_end`` convert between the two forms).
- The beginning of the data is not marked: an interval starting at frame 0 starts there.

Maximal intervals
-----------------
:func:`maximal_intervals` gives, per column of a boolean ``(n_frames, n_series)`` mask, the
maximal intervals in which it is true. Worked example (one series, ``min_frames=1``,
``close_gaps_frames=0``)::

    frame   0 1 2 3 4 5 6 7
    holds   . x x x . . x x
    → [1, 4) and [6, 8) open

With ``close_gaps_frames=2`` the gap [4, 6) of two frames is closed, giving [1, 8) open.

It is built from three steps that ``kg.grounding.time.holds_in`` (maximal intervals of relation
codes, per fact type) uses as well: :func:`code_runs` (the runs of constant value of every
column, in one pass over the array: a cell is compared with the one a frame later 8 bytes at a
time, in cache-sized blocks, and only the words that differ are looked at again),
:func:`close_gaps` and :func:`drop_short`, which work on the runs only. Nothing loops over
frames in Python.

>>> iv = maximal_intervals([0, 1, 1, 1, 0, 0, 1, 1])
>>> list(zip(iv.begin.tolist(), iv.end.tolist(), iv.open_end.tolist()))
[(1, 4, False), (6, 8, True)]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_CLOSE_GAPS_FRAMES",
    "DEFAULT_MIN_FRAMES",
    "OPEN",
    "CodeRuns",
    "IntervalSet",
    "check_noise",
    "close_gaps",
    "code_runs",
    "drop_short",
    "maximal_intervals",
]

#: Default: a fluent must hold for at least this many frames to count (1 = no filtering).
DEFAULT_MIN_FRAMES = 1
#: Default: gaps of at most this many frames inside a fluent are closed (0 = none).
DEFAULT_CLOSE_GAPS_FRAMES = 0
#: The bound that stands for the unknown end of an open interval (the largest int64, so it
#: compares after every frame); see the module docstring.
OPEN = np.iinfo(np.int64).max

#: Cells compared per block by the cell-wise change scan (keeps the change mask in cache; the
#: result does not depend on it).
_BLOCK_CELLS = 1 << 21
#: 64-bit words compared per block by the word-wide change scan.
_WORD_BLOCK = 1 << 16


def check_noise(min_frames: int, close_gaps_frames: int) -> None:
    """Raise ``ValueError`` unless ``min_frames`` is an integer >= 1 and ``close_gaps_frames``
    an integer >= 0 (the noise parameters of :func:`maximal_intervals` and holds-in)."""
    if int(min_frames) != min_frames or min_frames < 1:
        raise ValueError(f"min_frames must be an integer >= 1, got {min_frames!r}")
    if int(close_gaps_frames) != close_gaps_frames or close_gaps_frames < 0:
        raise ValueError(f"close_gaps_frames must be an integer >= 0, got {close_gaps_frames!r}")


@dataclass(frozen=True)
class IntervalSet:
    """Maximal intervals of many series, sorted by (series, begin).

    Attributes
    ----------
    series : (n,) int64 — which column of the input mask each interval belongs to
    begin, end : (n,) int64 — half-open frame bounds ``[begin, end)``
    open_end : (n,) bool — the interval was still holding at the last frame of the input
        (its true end is not known yet; ``end`` is then the input length)
    """

    series: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    open_end: np.ndarray

    def __len__(self) -> int:
        return int(self.series.shape[0])


@dataclass(frozen=True)
class CodeRuns:
    """Maximal runs of constant code in every column of a code array, sorted by (series,
    begin); for every series they tile ``[offset, offset + n_frames)``.

    Attributes
    ----------
    series : (n,) int — the column each run belongs to
    begin, end : (n,) int — half-open frame bounds, absolute (``offset`` added)
    code : (n,) — the code held throughout the run
    """

    series: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    code: np.ndarray

    def __len__(self) -> int:
        return int(self.series.shape[0])

    def select(self, codes: np.ndarray) -> np.ndarray:
        """Mask of the runs whose code is one of ``codes`` (a sorted array of non-negative
        codes), by a lookup table over the range of codes present."""
        if self.code.size == 0:
            return np.zeros(0, dtype=bool)
        lo = min(int(self.code.min()), 0)
        hi = max(int(self.code.max()), int(codes.max()))
        lut = np.zeros(hi - lo + 1, dtype=bool)
        lut[codes - lo] = True
        return lut[self.code.astype(np.intp) - lo]


def code_runs(codes: np.ndarray, *, offset: int = 0, compact: bool = False) -> CodeRuns:
    """Maximal runs of equal code in every column of a ``(n_frames, n_series)`` code array.

    One pass over the codes, in blocks of frames; then O(runs).

    Parameters
    ----------
    codes : (n_frames, n_series) integer array
        Not checked here (``kg.grounding.time.holds_in.check_codes`` checks codes).
    offset : int, default=0
        Added to the frame numbers (for windows of a stream).
    compact : bool, default=False
        Keep ``series``, ``begin`` and ``end`` in int32 where they fit and ``code`` in the
        codes' dtype (less memory traffic for callers that cast at the end); otherwise every
        column is int64.
    """
    n_frames, n_series = codes.shape
    if n_frames == 0 or n_series == 0:
        z = np.zeros(0, dtype=np.int64)
        return CodeRuns(z, z, z, z)
    flat, new_code = _change_cells(codes)
    small = n_frames * n_series + offset < np.iinfo(np.int32).max
    idx = np.int32 if small else np.int64
    # A change between frames f and f + 1 of series s starts a run at f + 1.
    frame, series = np.divmod(flat.astype(idx, copy=False), idx(n_series))
    n = n_series + flat.size
    start_series = np.empty(n, dtype=idx)
    start_series[:n_series] = np.arange(n_series, dtype=idx)
    start_series[n_series:] = series
    start_frame = np.empty(n, dtype=idx)
    start_frame[:n_series] = offset
    np.add(frame, idx(offset + 1), out=start_frame[n_series:])
    start_code = np.concatenate((codes[0], new_code))
    # Changes come frame-major; a stable sort by series makes them (series, frame)-sorted.
    small_key = n_series <= np.iinfo(np.int16).max
    sort_key = start_series.astype(np.int16) if small_key else start_series
    order = np.argsort(sort_key, kind="stable")
    start_series, start_frame = start_series[order], start_frame[order]
    end_frame = np.empty_like(start_frame)
    end_frame[:-1] = start_frame[1:]
    last = np.ones(start_series.size, dtype=bool)
    last[:-1] = start_series[1:] != start_series[:-1]
    end_frame[last] = n_frames + offset
    runs = (start_series, start_frame, end_frame, start_code[order])
    if compact:
        return CodeRuns(*runs)
    return CodeRuns(*(x.astype(np.int64, copy=False) for x in runs))


def _change_cells(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted flat indices ``f * n_series + s`` of the cells where ``codes[f + 1, s] !=
    codes[f, s]``, and the new codes ``codes[f + 1, s]`` there: one pass over the codes in
    blocks of frames (the new codes are read while the block is in cache).

    A C-contiguous array is compared 8 bytes at a time (a cell and the one ``n_series`` cells
    later lie ``n_series * itemsize`` bytes apart in the flat buffer); only the words that
    differ are then split into cells."""
    n_frames, n_series = codes.shape
    if n_frames < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=codes.dtype)
    if codes.flags.c_contiguous and 8 % codes.itemsize == 0:
        return _change_cells_words(codes)
    block = max(1, _BLOCK_CELLS // n_series)
    buf = np.empty((min(block, max(n_frames - 1, 1)), n_series), dtype=bool)
    found, values = [], []
    for s in range(0, n_frames - 1, block):
        e = min(s + block, n_frames - 1)
        b = buf[: e - s]
        nxt = codes[s + 1 : e + 1]
        np.not_equal(nxt, codes[s:e], out=b)
        flat = np.flatnonzero(b)
        if flat.size:
            values.append(nxt.reshape(-1)[flat] if nxt.flags.c_contiguous else nxt[b])
            found.append(flat + s * n_series)
    if not found:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=codes.dtype)
    return np.concatenate(found), np.concatenate(values)


def _change_cells_words(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_change_cells` of a C-contiguous array, comparing 64-bit words."""
    n_frames, n_series = codes.shape
    item = codes.itemsize
    per_word = 8 // item
    flat = codes.reshape(-1)
    raw = flat.view(np.uint8)
    n_cells = (n_frames - 1) * n_series  # cells that have a successor n_series cells later
    n_words = n_cells // per_word
    shift = n_series * item  # bytes between a cell and the same series one frame later
    block = _WORD_BLOCK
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
        cur, nxt = flat[tail:n_cells], flat[tail + n_series : n_cells + n_series]
        idx = np.flatnonzero(nxt != cur)
        if idx.size:
            found.append(idx + tail)
            values.append(nxt[idx])
    if not found:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=codes.dtype)
    return np.concatenate(found), np.concatenate(values)


def close_gaps(series: np.ndarray, begin: np.ndarray, end: np.ndarray, close_gaps_frames: int):
    """Join consecutive intervals of the same series whose gap (``begin`` of the next minus
    ``end``) is at most ``close_gaps_frames``; with 0, intervals that meet are joined (the runs
    of a derived relation's member codes). Input and output ``(series, begin, end)`` sorted by
    (series, begin), disjoint.

    >>> s, b, e = close_gaps(np.array([0, 0, 1]), np.array([1, 6, 0]), np.array([4, 8, 2]), 2)
    >>> s.tolist(), b.tolist(), e.tolist()
    ([0, 1], [1, 0], [8, 2])
    """
    if series.size < 2:
        return series, begin, end
    merge = (series[1:] == series[:-1]) & (begin[1:] - end[:-1] <= close_gaps_frames)
    if not merge.any():
        return series, begin, end
    keep_start = np.ones(series.size, dtype=bool)
    keep_start[1:] = ~merge
    last_of_group = np.ones(series.size, dtype=bool)
    last_of_group[:-1] = keep_start[1:]
    return series[keep_start], begin[keep_start], end[last_of_group]


def drop_short(
    series: np.ndarray,
    begin: np.ndarray,
    end: np.ndarray,
    min_frames: int,
    *,
    open_at: int | None = None,
):
    """Drop the intervals shorter than ``min_frames`` frames.

    With ``open_at`` (the end of the data), an interval that reaches it — an open one — is kept
    whatever its length: its true length is unknown, at least what was seen, so it cannot be
    judged noise yet (holds-in's rule). Without it every interval is judged on its length.
    """
    if min_frames <= 1:
        return series, begin, end
    keep = end - begin >= min_frames
    if open_at is not None:
        keep |= end == open_at
    return series[keep], begin[keep], end[keep]


def maximal_intervals(
    holds,
    *,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
) -> IntervalSet:
    """Maximal half-open intervals where each column of ``holds`` is true.

    Parameters
    ----------
    holds : (n_frames, n_series) or (n_frames,) bool
        Whether the fluent holds at each frame, one column per series (e.g. per pair).
    min_frames : int, default=1
        Intervals shorter than this (after gap closing) are dropped as noise, open ones too
        (``kg.grounding.time.holds_in`` keeps open ones; see :func:`drop_short`).
    close_gaps_frames : int, default=0
        A gap of at most this many frames between two intervals of the same series is closed,
        so a fluent that flickers off for a frame or two stays one interval.

    Raises
    ------
    ValueError
        If ``holds`` is not 1-D or 2-D, or on bad noise parameters (:func:`check_noise`).

    >>> iv = maximal_intervals([[0, 1], [1, 1], [0, 0], [1, 0]], close_gaps_frames=1)
    >>> list(zip(iv.series.tolist(), iv.begin.tolist(), iv.end.tolist(), iv.open_end.tolist()))
    [(0, 1, 4, True), (1, 0, 2, False)]
    """
    holds = np.asarray(holds, dtype=bool)
    if holds.ndim == 1:
        holds = holds[:, None]
    if holds.ndim != 2:
        raise ValueError(f"holds must be (n_frames, n_series), got shape {holds.shape}")
    check_noise(min_frames, close_gaps_frames)
    n_frames = holds.shape[0]
    runs = code_runs(holds.view(np.int8), compact=True)
    on = runs.code == 1
    series, begin, end = runs.series[on], runs.begin[on], runs.end[on]
    if close_gaps_frames > 0:  # runs of True are never adjacent: only a gap can join them
        series, begin, end = close_gaps(series, begin, end, close_gaps_frames)
    series, begin, end = drop_short(series, begin, end, min_frames)
    series, begin, end = (x.astype(np.int64, copy=False) for x in (series, begin, end))
    return IntervalSet(series=series, begin=begin, end=end, open_end=end == n_frames)
