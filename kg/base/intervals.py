"""Maximal intervals of boolean fluent series (the ``holds-in`` of the paper).

Convention (stated once, assumed everywhere): time is the integer **frame index**; an interval
``[begin, end)`` is **half-open**, ``end`` being the first frame at which the fluent no longer
holds. Seconds are ``frame / frame_rate`` from the episode start. So two intervals *meet*
(Allen 1983) exactly when ``a.end == b.begin``, with no floating-point tolerance.

Worked example (one series, ``min_frames=1``, ``close_gaps_frames=0``)::

    frame   0 1 2 3 4 5 6 7
    holds   . x x x . . x x
    → [1, 4) and [6, 8)

With ``close_gaps_frames=2`` the gap [4, 6) of two frames is closed, giving [1, 8).

Everything here is vectorised over pairs: a ``(n_frames, n_series)`` mask is scanned with one
``np.diff``, never with a per-frame Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Default: a fluent must hold for at least this many frames to count (1 = no filtering).
DEFAULT_MIN_FRAMES = 1
#: Default: gaps of at most this many frames inside a fluent are closed (0 = none).
DEFAULT_CLOSE_GAPS_FRAMES = 0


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


def maximal_intervals(
    holds: np.ndarray,
    *,
    min_frames: int = DEFAULT_MIN_FRAMES,
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
) -> IntervalSet:
    """Maximal half-open intervals where each column of ``holds`` is true.

    Parameters
    ----------
    holds : (n_frames, n_series) bool
        Whether the fluent holds at each frame, one column per series (e.g. per pair).
    min_frames : int, default=1
        Intervals shorter than this (after gap closing) are dropped as noise.
    close_gaps_frames : int, default=0
        A gap of at most this many frames between two intervals of the same series is closed,
        so a fluent that flickers off for a frame or two stays one interval.
    """
    holds = np.asarray(holds, dtype=bool)
    if holds.ndim == 1:
        holds = holds[:, None]
    if holds.ndim != 2:
        raise ValueError(f"holds must be (n_frames, n_series), got shape {holds.shape}")
    if min_frames < 1 or close_gaps_frames < 0:
        raise ValueError("min_frames must be >= 1 and close_gaps_frames >= 0")
    n_frames, _ = holds.shape
    padded = np.zeros((n_frames + 2, holds.shape[1]), dtype=np.int8)
    padded[1:-1] = holds
    # Column-major scan: transitions come out sorted by series, then by frame.
    edges = np.diff(padded.T, axis=1)
    start_series, begin = np.nonzero(edges == 1)
    _, end = np.nonzero(edges == -1)
    series = start_series.astype(np.int64)
    begin = begin.astype(np.int64)
    end = end.astype(np.int64)
    if close_gaps_frames > 0 and series.size > 1:
        gap = begin[1:] - end[:-1]
        merge = (series[1:] == series[:-1]) & (gap <= close_gaps_frames)
        keep_start = np.concatenate(([True], ~merge))
        last_of_group = np.concatenate((keep_start[1:], [True]))
        series, begin, end = series[keep_start], begin[keep_start], end[last_of_group]
    keep = (end - begin) >= min_frames
    series, begin, end = series[keep], begin[keep], end[keep]
    return IntervalSet(series=series, begin=begin, end=end, open_end=end == n_frames)
