"""Incremental evaluation: online results equal to batch, at a cost per window that does not
grow with the time already seen (docs/rule-language.md, "Online").

:class:`IncrementalEpisode` takes relation series (and quantity series) window by window and
returns, after each window, the derived rows that have become **final** — they are in the
batch result of the whole stream exactly, whatever comes next — with their grounding, and
forgets what no later window can need. Its state is the open and pending intervals and what
the definitions still need; closed history is emitted and forgotten.

After the window that ends at frame ``t``:

- ``G = t - L`` is the **frontier**: every input fact that is not final yet (pending in gap
  closing, shorter than its minimum, or not seen) can only change frames at or after ``G``.
  ``L = max(close_gaps_frames + min_frames) + 1`` over the streams.
- Fluent classes (simple and statically determined fluents, and interactions with
  ``act:except``, all maximal per argument tuple) are **pointwise**: their value at a frame
  depends on the inputs around that frame only. They are evaluated from the previous frontier
  ``C`` on (``evaluate(since=C, carried=…)``), continuing the rows that held at ``C - 1``
  (carried: for a simple fluent, its begin is the state RTEC keeps; for the others, the final
  part before ``C`` joined to what holds from ``C`` on). Every frame before ``C`` was final
  before, so nothing there is recomputed, and every fact that can hold at a frame at or after
  ``C`` is kept.
- Interactions (Allen patterns) are monotone: recomputed from the kept facts, a row is final
  when it is closed, ends before ``G``, every input fact it is grounded in begins before ``G``
  (so it exists in every continuation: Allen constraints on open facts hold for every possible
  end, :func:`kg.grounding.time.allen_lists.allen_satisfied`), and every row it is grounded in
  is final. Each is emitted once.
- Kept for the next window: the facts ending at or after ``G - H - L`` (``H``, the largest
  span of a definition: how far after one condition ends another can begin,
  :func:`kg.grounding.rules.definition_checks.span_bound`), and every fact grounding a row
  that is open or ends there, or a candidate row before negation (transitively); the final
  rows of fluent classes ending there (as facts, for the patterns that use them); the carried
  rows. A definition whose span is unbounded (two conditions related only through a third,
  long one, e.g. passes: inside A, then through FS, then inside B) needs ``memory_frames``:
  the results are exact when no occurrence's conditions lie further apart than that.

Cost per window: one evaluation over the kept facts and the window's new ones — bounded by
the open state and ``H``, not by the stream's length (``bench/temporal_bench.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import OPEN
from kg.base.vocab import ACT
from kg.grounding.facts import MAX_ARGS, EntityTable, Facts, Grounding
from kg.grounding.rules.definition_checks import span_bound
from kg.grounding.rules.definitions import RuleSet
from kg.grounding.rules.interactions import CONTINUES, Evaluation, evaluate, resolve
from kg.grounding.rules.matching import concat_facts, sorted_unique
from kg.grounding.rules.quantities import threshold_type
from kg.grounding.time.online import OnlineHoldsIn

__all__ = ["IncrementalEpisode", "QuantityStream", "WindowResult", "rules_span"]

#: Id ranges: each input stream's facts, then the emitted and carried derived rows.
_STREAM_ID_STRIDE = 1 << 40


@dataclass(frozen=True)
class QuantityStream:
    """A quantity measured per frame for ``args`` pairs (``(n_pairs, 2)`` entities), in
    ``unit``; its windows are ``(n_frames, n_pairs)`` float arrays (NaN: not measured)."""

    quantity: str
    args: np.ndarray
    unit: str


@dataclass(frozen=True)
class WindowResult:
    """What one window made final: ``final`` rows (stable ids), their ``grounding`` (sources:
    ids of input facts in ``inputs`` of this or an earlier window, or of earlier final rows),
    the definition of each, and the ``provisional`` rows of this window's view (not final; may
    change). ``inputs``: the input facts that became final in this window (stable ids)."""

    frames_seen: int
    final: Facts
    grounding: Grounding
    definition_of: tuple[str, ...]
    provisional: Facts
    inputs: Facts


def rules_span(rules: RuleSet, rate_hz: float | None = None) -> tuple[int | None, tuple[str, ...]]:
    """The largest span of the rule set's Allen patterns (frames; None if some is unbounded)
    and the definitions whose span is unbounded; gaps in seconds at ``rate_hz``, converted as
    the evaluation converts them (:func:`kg.grounding.rules.interactions.resolve`)."""
    worst, unbounded = 0, []
    for d in resolve(rules, rate_hz)[0].values():
        if d.kind != "interaction" or not d.temporal:
            continue
        span = span_bound(
            [
                (t.first, t.second, t.relations, None if t.unbounded else t.max_gap_frames)
                for t in d.temporal
            ],
            [c.name for c in d.conditions],
        )
        if span is None:
            unbounded.append(d.iri)
        else:
            worst = max(worst, span)
    return (None if unbounded else worst), tuple(unbounded)


class IncrementalEpisode:
    """Definitions over a stream of windows, incrementally (see the module docstring).

    Parameters
    ----------
    rules, entities
        As for :func:`kg.grounding.rules.interactions.evaluate`.
    streams : mapping of name to ``Stream``
        Relation series (:class:`kg.grounding.rules.online_engine.Stream`).
    quantities : mapping of name to QuantityStream, optional
        Quantity series for the quantity conditions.
    rate_hz : float, optional
        For definitions in seconds.
    memory_frames : int, optional
        How far apart (frames) the conditions of one occurrence may lie; required when a
        definition's span is unbounded, else the computed span is used.
    """

    def __init__(
        self,
        rules: RuleSet,
        entities: EntityTable,
        streams: Mapping[str, object],
        *,
        quantities: Mapping[str, QuantityStream] | None = None,
        rate_hz: float | None = None,
        memory_frames: int | None = None,
    ) -> None:
        self.rules, self.entities, self.rate_hz = rules, entities, rate_hz
        span, unbounded = rules_span(rules, rate_hz)
        if span is None and memory_frames is None:
            raise ValueError(
                "the conditions of "
                + ", ".join(f"<{d}>" for d in unbounded)
                + " can lie arbitrarily far apart (two of them are related only through a "
                "third); give memory_frames: results are exact when no occurrence spans more"
            )
        self.span = int(memory_frames if memory_frames is not None else span)
        self._holds: dict[str, OnlineHoldsIn] = {}
        latency = 1
        for i, (name, s) in enumerate(streams.items()):
            self._holds[name] = OnlineHoldsIn(
                s.fact_types,
                s.args,
                min_frames=s.min_frames,
                close_gaps_frames=s.close_gaps_frames,
                first_fact_id=i * _STREAM_ID_STRIDE,
            )
            latency = max(latency, s.close_gaps_frames + s.min_frames + 1)
        self.latency = latency
        self._quantities = dict(quantities or {})
        self._thresholds: list[tuple[str, float | None, float | None, bool, OnlineHoldsIn]] = []
        n = len(self._holds)
        for c in {
            (c.quantity, c.at_least, c.at_most, c.unit)
            for d in rules.definitions
            for c in (*d.conditions, *d.excepts)
            if c.quantity is not None
        }:
            quantity, lo, hi, unit = c
            for name, q in self._quantities.items():
                if q.quantity != quantity:
                    continue
                if unit is not None and q.unit != unit:
                    raise ValueError(
                        f"a definition gives thresholds of <{quantity}> in {unit!r}, but the "
                        f"quantity stream {name!r} is in {q.unit!r}"
                    )
                args = np.asarray(q.args, dtype=np.int64)
                symmetric = rules.ontology.instance_of(quantity, str(ACT.SymmetricQuantity))
                both = np.concatenate([args, args[:, ::-1]]) if symmetric else args
                tracker = OnlineHoldsIn(
                    {threshold_type(quantity, lo, hi): {1}},
                    both,
                    min_frames=1,
                    close_gaps_frames=0,
                    first_fact_id=n * _STREAM_ID_STRIDE,
                )
                n += 1
                self._thresholds.append((name, lo, hi, symmetric, tracker))
        self._derived_ids = n * _STREAM_ID_STRIDE
        self._frames = 0
        self._cut = 0
        self._kept: Facts | None = None  # final input facts still needed
        self._history: Facts | None = None  # final rows of fluent classes still needed
        self._carried: Facts | None = None
        self._carried_edges: dict[int, np.ndarray] = {}  # carried row id -> (k, 2) src, cond
        self._emitted = _EmittedKeys(MAX_ARGS + 4)
        self._type_codes: dict[str, int] = {}
        self._pointwise = frozenset(
            d.defines for d in rules.definitions if d.is_fluent or d.excepts
        )
        self._finished = False
        self._depth = max(1, len(rules.strata))

    @property
    def frames_seen(self) -> int:
        return self._frames

    def state_size(self) -> int:
        """Rows held between windows: kept input facts, fluent rows kept for the patterns,
        carried rows and the keys of what was emitted recently."""
        return sum(
            len(x) for x in (self._kept, self._history, self._carried) if x is not None
        ) + len(self._emitted)

    # ------------------------------------------------------------------------------------
    def push(
        self,
        window: Mapping[str, np.ndarray],
        quantities: Mapping[str, np.ndarray] | None = None,
    ) -> WindowResult:
        """Consume the next window: codes per stream (and values per quantity stream)."""
        if self._finished:
            raise RuntimeError("IncrementalEpisode: push() after finish()")
        if set(window) != set(self._holds):
            raise ValueError(
                f"window must give codes for exactly the streams {sorted(self._holds)}, got "
                f"{sorted(window)}"
            )
        values = dict(quantities or {})
        if set(values) != set(self._quantities):
            raise ValueError(
                f"window must give values for exactly the quantity streams "
                f"{sorted(self._quantities)}, got {sorted(values)}"
            )
        sizes = {int(np.shape(c)[0]) for c in (*window.values(), *values.values())}
        if len(sizes) > 1:
            raise ValueError(f"streams disagree on the window's number of frames: {sizes}")
        settled = [h.push(window[name]) for name, h in self._holds.items()]
        for name, lo, hi, symmetric, tracker in self._thresholds:
            v = np.asarray(values[name], dtype=np.float64)
            with np.errstate(invalid="ignore"):
                within = np.ones(v.shape, dtype=bool)
                if lo is not None:
                    within &= v >= lo
                if hi is not None:
                    within &= v <= hi
            if symmetric:  # the tracker follows both orders of each pair
                within = np.concatenate([within, within], axis=1)
            settled.append(tracker.push(within.astype(np.int64)))
        self._frames += next(iter(sizes)) if sizes else 0
        return self._window(settled, final_window=False)

    def finish(self) -> WindowResult:
        """End of stream: everything left, open rows open (as batch)."""
        if self._finished:
            raise RuntimeError("IncrementalEpisode: finish() called twice")
        self._finished = True
        return self._window([], final_window=True)

    # ------------------------------------------------------------------------------------
    def _trackers(self):
        return [*self._holds.values(), *(t[-1] for t in self._thresholds)]

    def _window(self, settled: list[Facts], *, final_window: bool) -> WindowResult:
        t = self._frames
        frontier = t if final_window else t - self.latency
        new_inputs = concat_facts(*settled) if settled else None
        if final_window:
            pending = concat_facts(*(h.finish() for h in self._trackers()))
            new_inputs = pending
            pending = None
        else:
            pending = concat_facts(*(h.pending() for h in self._trackers()))
        parts = [p for p in (self._kept, new_inputs, pending, self._history) if p is not None]
        facts = concat_facts(*parts)
        keep_after = frontier - self.span - self.latency
        ev = evaluate(
            self.rules,
            facts,
            self.entities,
            rate_hz=self.rate_hz,
            n_frames=t,
            since=self._cut,
            carried=self._carried,
            keep_after=keep_after,
        )
        d = ev.derived
        edges = _Edges(ev)
        final = self._final_rows(ev, edges, facts, frontier, final_window)
        pointwise = self._pointwise_rows(d)
        # stable ids: a fluent row continuing a carried one keeps its id (so what refers to it
        # while it is open still names it when it is final)
        g = ev.grounding
        stable = np.full(len(d), -1, np.int64)
        cont = g.condition == g.condition_names.index(CONTINUES)
        if cont.any():
            stable[edges.dst_row[cont]] = g.source[cont]
        # fluent rows final now are new (what was final before is not recomputed); an
        # interaction row may be derived again while its facts are kept: emitted once, by key
        bound = self._cut - (self._depth + 1) * (self.span + self.latency)
        monotone = np.flatnonzero(final & ~pointwise & ((d.end >= bound) | d.open_end))
        keys = self._keys(d, monotone)
        hashes = self._emitted.hash(keys)
        seen, seen_ids = self._emitted.find(keys, hashes)
        stable[monotone[seen]] = seen_ids
        emit = np.zeros(len(d), dtype=bool)
        emit[monotone[~seen]] = True
        emit |= final & pointwise
        rows = np.flatnonzero(emit)
        fresh = rows[stable[rows] < 0]
        stable[fresh] = self._derived_ids + np.arange(fresh.size)
        self._derived_ids += fresh.size
        new = monotone[~seen]
        self._emitted.update(
            keys[~seen],
            hashes[~seen],
            stable[new],
            np.where(d.open_end[new], OPEN, d.end[new]),
            bound,
        )
        if not final_window:  # the rows carried on get their ids now, so they can be named
            carry = np.flatnonzero(
                pointwise & (d.begin < frontier) & (d.open_end | (d.end >= frontier))
            )
            fresh = carry[stable[carry] < 0]
            stable[fresh] = self._derived_ids + np.arange(fresh.size)
            self._derived_ids += fresh.size
        out = _take(d, rows, stable[rows])
        grounding = self._grounding(ev, edges, rows, stable)
        provisional = _take(d, np.flatnonzero(~final), d.fact_id[~final])
        # state for the next window
        if not final_window:
            self._next_state(ev, edges, new_inputs, final, stable, frontier, keep_after)
        self._cut = frontier
        return WindowResult(
            t,
            out,
            grounding,
            tuple(map(ev.definition_of.__getitem__, rows.tolist())),
            provisional,
            new_inputs if new_inputs is not None else _empty(d.types),
        )

    def _final_rows(self, ev: Evaluation, edges, facts, frontier, final_window) -> np.ndarray:
        d, g = ev.derived, ev.grounding
        if final_window:
            return np.ones(len(d), dtype=bool)
        final = ~d.open_end & (d.end < frontier)
        # sources: input facts must begin before the frontier; derived ones must be final
        late = np.zeros(len(g.source), dtype=bool)
        if facts is not None and len(g.source):
            # the ids of the few input facts that begin too late, looked up (not every
            # source's fact: ~5,700 facts and ~4,000 edges a window on the benchmark stream)
            late_ids = np.sort(facts.fact_id[facts.begin >= frontier - 1])
            late = _lookup(late_ids, g.source)[0]
        rid = edges.dst_row
        pointwise = self._pointwise_rows(d)
        bad = np.zeros(len(d), dtype=bool)
        bad[rid[late & ~pointwise[rid]]] = True
        final &= ~bad
        derived_src = edges.src_is_row  # (input ids are never row ids)
        src_row = edges.src_row[derived_src]
        dst_row = rid[derived_src]
        while True:
            bad = np.zeros(len(d), dtype=bool)
            bad[dst_row[~final[src_row]]] = True
            new = final & ~(bad & ~pointwise)
            if (new == final).all():
                return final
            final = new

    def _grounding(self, ev: Evaluation, edges, rows, stable) -> Grounding:
        d, g = ev.derived, ev.grounding
        names = g.condition_names
        emitted = np.zeros(len(d), dtype=bool)
        emitted[rows] = True
        wanted = emitted[edges.dst_row]
        src = g.source[wanted]
        dst = stable[edges.dst_row[wanted]]
        cond = g.condition[wanted].astype(np.int64)
        # derived sources: their stable ids; carried rows: the edges they stood for
        is_row = edges.src_is_row[wanted]
        src[is_row] = stable[edges.src_row[wanted][is_row]]
        cont = names.index(CONTINUES)
        extra_dst, extra_src, extra_cond = [], [], []
        for i in np.flatnonzero(cond == cont).tolist():
            edges = self._carried_edges.get(int(src[i]))
            if edges is not None and len(edges):
                extra_dst.append(np.full(len(edges), dst[i]))
                extra_src.append(edges[:, 0])
                extra_cond.append(edges[:, 1])
        keep = cond != cont
        dst = np.concatenate([dst[keep], *extra_dst])
        src = np.concatenate([src[keep], *extra_src])
        cond = np.concatenate([cond[keep], *extra_cond])
        return Grounding(dst, src, cond.astype(np.int32), names)

    def _next_state(self, ev, edges, new_inputs, final, stable, frontier, keep_after) -> None:
        d, g = ev.derived, ev.grounding
        needed = ev.needed if ev.needed is not None else np.zeros(0, np.int64)
        # transitively: the sources of needed derived rows (one pass per stratum at most),
        # as a mask over the rows
        is_row, row = edges.lookup(needed)
        marked = np.zeros(len(d), dtype=bool)
        marked[row[is_row]] = True
        while True:
            to_row = marked[edges.dst_row] & edges.src_is_row
            more = edges.src_row[to_row]
            more = more[~marked[more]]
            if more.size == 0:
                break
            marked[more] = True
        # the input facts among them (the kept facts are inputs)
        needed = sorted_unique(
            np.concatenate([needed[~is_row], g.source[marked[edges.dst_row] & ~edges.src_is_row]])
        )
        # final input facts still needed (pending ones come back from the trackers)
        candidates = [p for p in (self._kept, new_inputs) if p is not None]
        if candidates:
            kept = concat_facts(*candidates)
            keep = kept.end >= keep_after
            old = np.flatnonzero(~keep)  # the others are kept if something needs them
            keep[old] = _lookup(needed, kept.fact_id[old])[0]
            self._kept = _take(kept, np.flatnonzero(keep), kept.fact_id[keep])
        pointwise = self._pointwise_rows(d)
        # final rows of fluent classes, as facts for the patterns that use them
        hist = np.flatnonzero(pointwise & final & (d.end >= keep_after))
        new_hist = _take(d, hist, stable[hist])
        old = self._history
        if old is not None and len(old):
            live = old.end >= keep_after
            new_hist = concat_facts(_take(old, np.flatnonzero(live), old.fact_id[live]), new_hist)
        self._history = new_hist
        # carried: rows of fluent classes holding at frontier - 1, with the edges they stand for
        carry = np.flatnonzero(
            pointwise & (d.begin < frontier) & (d.open_end | (d.end >= frontier))
        )
        ids = stable[carry]
        carried_edges: dict[int, np.ndarray] = {}
        if carry.size:
            order = np.argsort(g.derived, kind="stable")
            gd = g.derived[order]
            cont = g.condition_names.index(CONTINUES)
            lo = np.searchsorted(gd, d.fact_id[carry], side="left")
            hi = np.searchsorted(gd, d.fact_id[carry], side="right")
            for new_id, a, b in zip(ids.tolist(), lo.tolist(), hi.tolist(), strict=True):
                sel = order[a:b]
                src, cond = g.source[sel], g.condition[sel].astype(np.int64)
                own = cond != cont
                parts = [np.stack([src[own], cond[own]], axis=1)]
                parts += [
                    self._carried_edges[s] for s in src[~own].tolist() if s in self._carried_edges
                ]
                carried_edges[new_id] = np.unique(np.concatenate(parts), axis=0)
        self._carried = _take(d, carry, ids)
        self._carried_edges = carried_edges

    def _pointwise_rows(self, d: Facts) -> np.ndarray:
        """Mask of the rows of ``d`` whose class is pointwise (a lookup per type: ``np.isin``
        on the rows' class names cost ~1 ms a window)."""
        lut = np.array([t in self._pointwise for t in d.types], dtype=bool)
        return lut[d.type] if len(d) else np.zeros(0, dtype=bool)

    def _keys(self, f: Facts, rows: np.ndarray) -> np.ndarray:
        """One row of int64 per row ``rows`` of ``f``: (type, args, begin, end, open),
        comparable across windows (types are numbered once)."""
        code = np.array(
            [self._type_codes.setdefault(t, len(self._type_codes)) for t in f.types], np.int64
        )
        keys = np.empty((rows.size, 4 + f.args.shape[1]), np.int64)
        keys[:, 0] = code[f.type[rows]] if rows.size else 0
        keys[:, 1:-3] = f.args[rows]
        keys[:, -3] = f.begin[rows]
        keys[:, -2] = f.end[rows]
        keys[:, -1] = f.open_end[rows]
        return keys


def _rows_equal(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Which rows of two 2-D arrays of one shape are equal. With 8 columns the row's 8
    comparisons are one 64-bit word (``(a == b).all(axis=1)`` took ~45 µs for the keys of a
    window, this ~9 µs; comparing the rows as byte strings ~110 µs)."""
    eq = a == b
    if eq.shape[1] != 8:
        return eq.all(axis=1)
    return np.ascontiguousarray(eq).view(np.uint64).reshape(-1) == np.uint64(0x0101010101010101)


class _EmittedKeys:
    """The keys of the rows emitted recently (:meth:`IncrementalEpisode._keys`), with their
    ids and ends, to find rows derived again.

    Looked up by a 64-bit hash of the key, sorted (``searchsorted`` on integers), then
    compared whole, so equal hashes of different keys cost a slower comparison, never a wrong
    answer. The keys stay where they were written (a buffer compacted when full); the
    sorted arrays hold their positions, so a window moves four numbers per key, not the key.
    (Keys as opaque byte strings, sorted and searched as such, took ~0.8 ms a window of the
    benchmark stream.)"""

    #: odd multipliers of the hash (a dot product modulo 2**64, then a murmur3 finaliser)
    _MIX = np.array(
        [
            0x9E3779B97F4A7C15,
            0xBF58476D1CE4E5B9,
            0x94D049BB133111EB,
            0xD6E8FEB86659FD93,
            0xA0761D6478BD642F,
            0xE7037ED1A0B428DB,
            0x8EBC6AF09C88C6E3,
            0x589965CC75374CC3,
            0x1D8E4E27C47D124F,
            0xC2B2AE3D27D4EB4F,
        ],
        dtype=np.uint64,
    )

    def __init__(self, width: int) -> None:
        self._buffer = np.zeros((0, width), np.int64)  # keys as written; rows < _used
        self._used = 0
        self.hashes = np.zeros(0, np.uint64)  # sorted; ``at``, ``ids``, ``ends`` alike
        self.at = np.zeros(0, np.int64)  # the key's row in the buffer
        self.ids = np.zeros(0, np.int64)
        self.ends = np.zeros(0, np.int64)

    def __len__(self) -> int:
        return int(self.hashes.size)

    def hash(self, keys: np.ndarray) -> np.ndarray:
        h = keys.view(np.uint64) @ self._MIX[: keys.shape[1]]
        h ^= h >> np.uint64(33)
        h *= np.uint64(0xFF51AFD7ED558CCD)
        h ^= h >> np.uint64(33)
        return h

    def find(self, keys: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which rows of ``keys`` (with hashes ``h``) were emitted, and their ids."""
        seen = np.zeros(keys.shape[0], dtype=bool)
        if not len(self) or not keys.shape[0]:
            return seen, np.zeros(0, np.int64)
        n = len(self)
        # sorted queries make the binary searches ~3x faster
        order = np.argsort(h)
        lo = np.empty(h.size, np.int64)
        lo[order] = np.searchsorted(self.hashes, h[order])
        at = np.minimum(lo, n - 1)
        hit = self.hashes[at] == h
        more = hit & (self.hashes[np.minimum(lo + 1, n - 1)] == h) & (lo + 1 < n)
        seen = hit & ~more & _rows_equal(self._buffer[self.at[at]], keys)
        for i in np.flatnonzero(more).tolist():  # equal hashes: compare each key
            for j in range(int(lo[i]), n):
                if self.hashes[j] != h[i]:
                    break
                if (self._buffer[self.at[j]] == keys[i]).all():
                    seen[i], at[i] = True, j
                    break
        return seen, self.ids[at[seen]]

    def update(self, keys, h, ids, ends, bound: int) -> None:
        """Add rows (not emitted before; hashes ``h``), drop those ending before ``bound``."""
        m = keys.shape[0]
        if self._used + m > self._buffer.shape[0]:  # full: keep what stays, make room
            live = self.ends >= bound
            kept = self._buffer[self.at[live]]
            self._buffer = np.zeros((max(2 * (kept.shape[0] + m), 1024), keys.shape[1]), np.int64)
            self._buffer[: kept.shape[0]] = kept
            self._used = kept.shape[0]
            self.hashes, self.ids, self.ends = self.hashes[live], self.ids[live], self.ends[live]
            self.at = np.arange(self._used, dtype=np.int64)
        self._buffer[self._used : self._used + m] = keys
        at = np.arange(self._used, self._used + m, dtype=np.int64)
        self._used += m
        all_hashes = np.concatenate([self.hashes, h])
        all_at = np.concatenate([self.at, at])
        all_ids = np.concatenate([self.ids, ids])
        all_ends = np.concatenate([self.ends, ends])
        live = np.flatnonzero(all_ends >= bound)
        live = live[np.argsort(all_hashes[live], kind="stable")]
        self.hashes, self.at = all_hashes[live], all_at[live]
        self.ids, self.ends = all_ids[live], all_ends[live]


class _Edges:
    """The grounding edges of an evaluation with the rows of ``derived`` they name: the row
    of each edge's derived end (``dst_row``) and of its source where that is a derived row
    (``src_is_row``, ``src_row``).

    ``evaluate`` numbers the derived rows consecutively from one past every id it was given,
    so a row is its id minus the first one; a search (``searchsorted``, ~8 per window of the
    benchmark stream, ~1 ms) only where the ids are not consecutive or a threshold run's id
    falls among them."""

    def __init__(self, ev: Evaluation) -> None:
        d, g = ev.derived, ev.grounding
        self.ids, self.n = d.fact_id, len(d)
        self.first = int(d.fact_id[0]) if self.n else 0
        offsets = self.n == 0 or bool((np.diff(d.fact_id) == 1).all())
        if offsets and ev.measured is not None and len(ev.measured):
            m = ev.measured.fact_id - self.first
            offsets = not ((m >= 0) & (m < self.n)).any()
        self._offsets = offsets
        # every edge's derived end is a row of ``derived``
        self.dst_row = g.derived - self.first if offsets else np.searchsorted(d.fact_id, g.derived)
        self.src_is_row, self.src_row = self.lookup(g.source)

    def lookup(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which ``ids`` are derived rows, and their rows (meaningless where they are not)."""
        if not self._offsets:
            return _lookup(self.ids, ids)
        row = ids - self.first
        return (row >= 0) & (row < self.n), row


def _lookup(sorted_ids: np.ndarray, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which of ``ids`` are in ``sorted_ids`` (sorted, unique), and where: ``np.isin`` by
    binary search, as ``np.isin`` sorts both sides on every call (the windows' id sets are
    sorted already; ~3 ms a window on the benchmark stream)."""
    if sorted_ids.size == 0:
        return np.zeros(ids.shape, dtype=bool), np.zeros(ids.shape, dtype=np.intp)
    pos = np.minimum(np.searchsorted(sorted_ids, ids), sorted_ids.size - 1)
    return sorted_ids[pos] == ids, pos


def _take(f: Facts, rows: np.ndarray, ids: np.ndarray) -> Facts:
    return Facts(
        f.types,
        f.type[rows],
        f.args[rows],
        f.begin[rows],
        f.end[rows],
        f.open_end[rows],
        np.asarray(ids, dtype=np.int64),
    )


def _empty(types) -> Facts:
    z = np.zeros(0, np.int64)
    return Facts(
        types, np.zeros(0, np.int32), np.zeros((0, 4), np.int64), z, z, np.zeros(0, bool), z
    )
