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
        # The pending (possibly still growing) interval of each (fact type, pair), flat at
        # ``type * n_pairs + pair`` so that one pass handles every type; -1 = none.
        n_slots = len(self._sets) * self._n_pairs
        self._pend_begin = np.full(n_slots, -1, dtype=np.int64)
        self._pend_end = np.full(n_slots, -1, dtype=np.int64)
        # The id given to a pending interval when it was first reported (pending()), kept
        # when it is emitted, so a fact has one id from when it is first seen; -1 = none yet.
        self._pend_id = np.full(n_slots, -1, dtype=np.int64)
        # The fact types each code is a member of, per code up to the largest member code
        # and a last entry for every other code (none): counts, offsets, types (ascending).
        self._n_codes = max((int(m.max()) + 1 for m in self._sets), default=0)
        member = np.zeros((self._n_codes + 1, len(self._sets)), dtype=bool)
        for k, members in enumerate(self._sets):
            member[members, k] = True
        self._n_types_of = member.sum(axis=1)
        self._types_ptr = np.concatenate([[0], np.cumsum(self._n_types_of)])
        self._types_of = np.nonzero(member)[1]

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
            z = np.zeros(0, np.int64)
            return self._facts(z, z, z, z)
        t0, t1 = self._frames, self._frames + n
        runs = code_runs(codes, offset=t0)
        # Every fact type at once, as series ``type * n_pairs + pair``: one set of numpy calls
        # instead of one per type (~0.3 ms each on the benchmark's 500 pairs). Each run is
        # paired with every type its code is a member of (run r, type k).
        n_codes = self._n_codes
        code = np.where((runs.code >= 0) & (runs.code < n_codes), runs.code, n_codes)
        count = self._n_types_of[code]
        r = np.repeat(np.arange(len(runs)), count)
        at = np.arange(r.size) - np.repeat(np.cumsum(count) - count, count)
        k = self._types_of[np.repeat(self._types_ptr[code], count) + at]
        pb, pe, pid = self._pend_begin, self._pend_end, self._pend_id
        has = np.flatnonzero(pb >= 0)
        slot = np.concatenate((has, k * self._n_pairs + runs.series[r]))
        begin = np.concatenate((pb[has], runs.begin[r]))
        end = np.concatenate((pe[has], runs.end[r]))
        # Pending intervals precede the window, and a slot's runs come in begin order: a
        # stable sort by slot gives (slot, begin) order, as one pass per type did.
        order = np.argsort(slot, kind="stable")
        slot, begin, end = close_gaps(slot[order], begin[order], end[order], self._gap)
        last = np.ones(slot.size, dtype=bool)
        last[:-1] = slot[1:] != slot[:-1]
        # The last interval of a slot can still grow if a run may yet join it.
        pending = last & (t1 - end <= self._gap)
        # an interval keeps the id of the pending one it continues (same slot and begin)
        known = np.where(pb[slot] == begin, pid[slot], -1)
        pb.fill(-1)
        pe.fill(-1)
        pid.fill(-1)
        pb[slot[pending]] = begin[pending]
        pe[slot[pending]] = end[pending]
        pid[slot[pending]] = known[pending]
        done = ~pending & (end - begin >= self._min_frames)
        self._frames = t1
        return self._facts(slot[done], begin[done], end[done], known[done])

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
        pb, pe = self._pend_begin, self._pend_end
        slot = np.flatnonzero(pb >= 0)  # every type at once, in (type, pair) order
        begin, end = pb[slot], pe[slot]
        is_open = end == self._frames
        keep = is_open | (end - begin >= self._min_frames)
        slot = slot[keep]
        facts = self._facts(slot, begin[keep], end[keep], self._pend_id[slot], is_open[keep])
        self._pend_id[slot] = facts.fact_id  # the id is kept if it is emitted later
        return facts

    def _facts(self, slot, begin, end, ids, open_mask=None) -> Facts:
        """Facts of the intervals of ``slot`` (``type * n_pairs + pair``, sorted) with the
        given ids, new ones (-1) drawn in order; closed unless ``open_mask``."""
        type_col, pair = np.divmod(slot, max(self._n_pairs, 1))
        fid = np.array(ids, dtype=np.int64)
        fresh = fid < 0
        n_fresh = int(fresh.sum())
        fid[fresh] = self._next_id + np.arange(n_fresh)
        self._next_id += n_fresh
        return Facts(
            self._types,
            type_col.astype(np.int32),
            self._table[pair],
            begin.astype(np.int64, copy=False),
            end.astype(np.int64, copy=False),
            np.zeros(slot.size, bool) if open_mask is None else np.asarray(open_mask, bool),
            fid,
        )
