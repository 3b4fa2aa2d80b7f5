"""Online mode (issue #4 §5): relation series arriving window by window.

:class:`OnlineHoldsIn` is the streaming form of :func:`kg.grounding.time.holds_in.holds_in`. It
accepts code arrays of any number of frames (down to one, or zero) and returns, after each
window, the intervals that have *finished*: those that can no longer change whatever frames
come next. It keeps, per (fact type, pair), the last interval seen, which may still grow:

- an interval whose last holding frame is the window's last frame is still running;
- an interval that stopped less than ``close_gaps_frames + 1`` frames before the window's end
  may still be joined by a run that starts in the next window (gap closing), so it is not
  emitted until the gap exceeds ``close_gaps_frames``;
- ``min_frames`` is applied when an interval is emitted (closed).

:meth:`OnlineHoldsIn.finish` returns what is left: intervals still holding at the last frame
come back **open** (``open_end=True``, ``end`` = frames seen: :mod:`kg.base.intervals`), never
truncated; the others are closed and filtered by ``min_frames``. The concatenation of all
outputs equals the batch ``holds_in`` of the whole stream exactly (same rows; ``fact_id``
follows emission order, so compare by (type, args, begin)). Tested with random windows whose
boundaries fall on events.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping

import numpy as np

from kg.base.intervals import (
    DEFAULT_CLOSE_GAPS_FRAMES,
    DEFAULT_MIN_FRAMES,
    check_noise,
    close_gaps,
    code_runs,
)
from kg.grounding.facts import Facts
from kg.grounding.time.holds_in import (
    args_table,
    check_codes,
    check_frame_times,
    fact_type_codes,
    facts_from_intervals,
)

__all__ = ["OnlineHoldsIn"]


class OnlineHoldsIn:
    """Incremental ``holds_in`` over a stream of ``(n_window_frames, n_pairs)`` code windows.

    Parameters
    ----------
    fact_types, args, min_frames, close_gaps_frames, first_fact_id
        As for :func:`kg.grounding.time.holds_in.holds_in`; ``args`` fixes ``n_pairs``.

    Example
    -------
    >>> import numpy as np
    >>> online = OnlineHoldsIn({"qs:Contact": {1}}, np.array([[0, 1]]), close_gaps_frames=1)
    >>> len(online.push(np.array([[1], [1], [0]])))   # [0, 2) may still be continued
    0
    >>> f = online.push(np.array([[1], [0], [0]]))    # gap of 1 closed, then 2 frames off
    >>> (int(f.begin[0]), int(f.end[0]), bool(f.open_end[0]))
    (0, 4, False)
    >>> len(online.finish())
    0
    """

    def __init__(
        self,
        fact_types: Mapping[str, Collection[int]],
        args,
        *,
        min_frames: int = DEFAULT_MIN_FRAMES,
        close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES,
        first_fact_id: int = 0,
    ) -> None:
        check_noise(min_frames, close_gaps_frames)
        a = np.asarray(args)
        self._n_pairs = int(a.shape[0])
        self._table = args_table(a, self._n_pairs)
        self._types = tuple(fact_types)
        self._sets = fact_type_codes(fact_types)
        self._min_frames = int(min_frames)
        self._gap = int(close_gaps_frames)
        self._next_id = int(first_fact_id)
        self._frames = 0
        self._last_time: float | None = None
        self._finished = False
        # Per fact type, the pending (possibly still growing) interval of each pair; -1 = none.
        self._pend_begin = [np.full(self._n_pairs, -1, dtype=np.int64) for _ in self._sets]
        self._pend_end = [np.full(self._n_pairs, -1, dtype=np.int64) for _ in self._sets]
        # The id given to a pending interval when it was first reported (pending()), kept
        # when it is emitted, so a fact has one id from when it is first seen; -1 = none yet.
        self._pend_id = [np.full(self._n_pairs, -1, dtype=np.int64) for _ in self._sets]

    @property
    def frames_seen(self) -> int:
        """Number of frames pushed so far (the next window starts at this frame)."""
        return self._frames

    def push(self, codes, frame_times=None) -> Facts:
        """Consume the next window; return the intervals that finished (all closed).

        Parameters
        ----------
        codes : (n_window_frames, n_pairs) int array
            The window's codes; frames are numbered on from :attr:`frames_seen`.
        frame_times : (n_window_frames,) float, optional
            Checked to be strictly increasing, also across windows.
        """
        if self._finished:
            raise RuntimeError("OnlineHoldsIn: push() after finish()")
        codes = check_codes(codes)
        if codes.shape[1] != self._n_pairs:
            raise ValueError(f"window has {codes.shape[1]} pairs, expected {self._n_pairs}")
        n = codes.shape[0]
        if frame_times is not None:
            t = check_frame_times(frame_times, n)
            if n and self._last_time is not None and t[0] <= self._last_time:
                raise ValueError(
                    f"frame_times: timestamp at index 0 of this window (stream frame "
                    f"{self._frames}, {t[0]!r}) is not after the previous one "
                    f"({self._last_time!r})"
                )
            if n:
                self._last_time = float(t[-1])
        if n == 0:
            return self._facts([])
        t0, t1 = self._frames, self._frames + n
        runs = code_runs(codes, offset=t0)
        parts, ids = [], []
        for k, members in enumerate(self._sets):
            sel = runs.select(members)
            pb, pe, pid = self._pend_begin[k], self._pend_end[k], self._pend_id[k]
            has = np.flatnonzero(pb >= 0)
            pair = np.concatenate((has, runs.series[sel]))
            begin = np.concatenate((pb[has], runs.begin[sel]))
            end = np.concatenate((pe[has], runs.end[sel]))
            # Pending intervals precede the window: a stable sort by pair keeps (pair, begin).
            order = np.argsort(pair, kind="stable")
            pair, begin, end = close_gaps(pair[order], begin[order], end[order], self._gap)
            last = np.ones(pair.size, dtype=bool)
            last[:-1] = pair[1:] != pair[:-1]
            # The last interval of a pair can still grow if a run may yet join it.
            pending = last & (t1 - end <= self._gap)
            # an interval keeps the id of the pending one it continues (same pair and begin)
            known = np.where(pb[pair] == begin, pid[pair], -1)
            pb.fill(-1)
            pe.fill(-1)
            pid.fill(-1)
            pb[pair[pending]] = begin[pending]
            pe[pair[pending]] = end[pending]
            pid[pair[pending]] = known[pending]
            done = ~pending & (end - begin >= self._min_frames)
            parts.append((k, pair[done], begin[done], end[done]))
            ids.append(known[done])
        self._frames = t1
        return self._facts(parts, ids=ids)

    def finish(self) -> Facts:
        """End of stream: the pending intervals, open where they hold at the last frame."""
        if self._finished:
            raise RuntimeError("OnlineHoldsIn: finish() called twice")
        self._finished = True
        return self.pending()

    def pending(self) -> Facts:
        """The pending intervals as :meth:`finish` would return them if the stream ended now
        (open where they hold at the last frame), without ending it; fact ids are drawn as for
        emitted facts."""
        parts, opens = [], []
        for k in range(len(self._sets)):
            pb, pe = self._pend_begin[k], self._pend_end[k]
            pair = np.flatnonzero(pb >= 0)
            begin, end = pb[pair], pe[pair]
            is_open = end == self._frames
            keep = is_open | (end - begin >= self._min_frames)
            parts.append((k, pair[keep], begin[keep], end[keep]))
            opens.append(is_open[keep])
        open_mask = np.concatenate(opens) if opens else np.zeros(0, dtype=bool)
        facts = self._facts(parts, open_mask, ids=[self._pend_id[k][p] for k, p, _, _ in parts])
        for (k, p, _, _), fid in zip(
            parts,
            np.split(facts.fact_id, np.cumsum([x[1].size for x in parts])[:-1]) if parts else [],
            strict=False,
        ):
            self._pend_id[k][p] = fid  # the id is kept if it is emitted later
        return facts

    def _facts(self, parts, open_mask=None, ids=None) -> Facts:
        if open_mask is None:
            n = sum(p[1].size for p in parts)
            open_mask = np.zeros(n, dtype=bool)
        facts = facts_from_intervals(
            self._types, parts, self._table, first_fact_id=self._next_id, open_end=open_mask
        )
        if ids is not None and len(facts):
            given = np.concatenate(ids) if ids else np.zeros(0, np.int64)
            fresh = given < 0
            fid = given.copy()
            fid[fresh] = self._next_id + np.arange(int(fresh.sum()))
            self._next_id += int(fresh.sum())
            return Facts(
                facts.types, facts.type, facts.args, facts.begin, facts.end, facts.open_end, fid
            )
        self._next_id += len(facts)
        return facts
