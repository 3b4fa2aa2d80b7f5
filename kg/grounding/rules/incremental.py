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
from rdflib import RDF, URIRef

from kg.base.intervals import OPEN
from kg.base.vocab import ACT
from kg.grounding.facts import MAX_ARGS, EntityTable, Facts, Grounding
from kg.grounding.rules.definition_checks import span_bound
from kg.grounding.rules.definitions import RuleSet
from kg.grounding.rules.interactions import CONTINUES, Evaluation, evaluate
from kg.grounding.rules.matching import concat_facts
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


def rules_span(rules: RuleSet) -> tuple[int | None, tuple[str, ...]]:
    """The largest span of the rule set's Allen patterns (frames; None if some is unbounded)
    and the definitions whose span is unbounded."""
    worst, unbounded = 0, []
    for d in rules.definitions:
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
        span, unbounded = rules_span(rules)
        resolved_gaps = _seconds_gaps(rules, rate_hz)
        if span is not None:
            span = max(span, resolved_gaps)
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
                symmetric = _symmetric(rules, quantity)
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
        self._emitted_keys = np.zeros(0, dtype=np.dtype((np.void, 8 * (MAX_ARGS + 4))))
        self._emitted_ids = np.zeros(0, np.int64)
        self._emitted_ends = np.zeros(0, np.int64)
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
        ) + int(self._emitted_keys.size)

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
        final = self._final_rows(ev, facts, pending, frontier, final_window)
        pointwise = np.isin(np.asarray(d.types, dtype=object)[d.type], list(self._pointwise))
        # stable ids: a fluent row continuing a carried one keeps its id (so what refers to it
        # while it is open still names it when it is final)
        g = ev.grounding
        stable = np.full(len(d), -1, np.int64)
        cont = g.condition == g.condition_names.index(CONTINUES)
        if cont.any():
            stable[np.searchsorted(d.fact_id, g.derived[cont])] = g.source[cont]
        # fluent rows final now are new (what was final before is not recomputed); an
        # interaction row may be derived again while its facts are kept: emitted once, by key
        bound = self._cut - (self._depth + 1) * (self.span + self.latency)
        monotone = np.flatnonzero(final & ~pointwise & ((d.end >= bound) | d.open_end))
        keys = self._keys(_take(d, monotone, d.fact_id[monotone]))
        seen = np.zeros(monotone.size, dtype=bool)
        if self._emitted_keys.size and monotone.size:
            pos = np.minimum(np.searchsorted(self._emitted_keys, keys), self._emitted_keys.size - 1)
            seen = self._emitted_keys[pos] == keys
            stable[monotone[seen]] = self._emitted_ids[pos[seen]]
        emit = np.zeros(len(d), dtype=bool)
        emit[monotone[~seen]] = True
        emit |= final & pointwise
        rows = np.flatnonzero(emit)
        fresh = rows[stable[rows] < 0]
        stable[fresh] = self._derived_ids + np.arange(fresh.size)
        self._derived_ids += fresh.size
        new_keys = keys[~seen]
        new_ids = stable[monotone[~seen]]
        new_ends = np.where(d.open_end[monotone[~seen]], OPEN, d.end[monotone[~seen]])
        all_keys = np.concatenate([self._emitted_keys, new_keys])
        all_ids = np.concatenate([self._emitted_ids, new_ids])
        all_ends = np.concatenate([self._emitted_ends, new_ends])
        live = all_ends >= bound
        order = np.argsort(all_keys[live], kind="stable")
        self._emitted_keys = all_keys[live][order]
        self._emitted_ids = all_ids[live][order]
        self._emitted_ends = all_ends[live][order]
        if not final_window:  # the rows carried on get their ids now, so they can be named
            carry = np.flatnonzero(
                pointwise & (d.begin < frontier) & (d.open_end | (d.end >= frontier))
            )
            fresh = carry[stable[carry] < 0]
            stable[fresh] = self._derived_ids + np.arange(fresh.size)
            self._derived_ids += fresh.size
        out = _take(d, rows, stable[rows])
        grounding = self._grounding(ev, rows, stable)
        provisional = _take(d, np.flatnonzero(~final), d.fact_id[~final])
        # state for the next window
        if not final_window:
            self._next_state(ev, facts, new_inputs, final, stable, frontier, keep_after)
        self._cut = frontier
        return WindowResult(
            t,
            out,
            grounding,
            tuple(ev.definition_of[i] for i in rows.tolist()),
            provisional,
            new_inputs if new_inputs is not None else _empty(d.types),
        )

    def _final_rows(self, ev: Evaluation, facts, pending, frontier, final_window) -> np.ndarray:
        d, g = ev.derived, ev.grounding
        if final_window:
            return np.ones(len(d), dtype=bool)
        final = ~d.open_end & (d.end < frontier)
        # sources: input facts must begin before the frontier; derived ones must be final
        if facts is not None and len(g.source):
            is_input = np.isin(g.source, facts.fact_id)
            order = np.argsort(facts.fact_id)
            pos = order[np.searchsorted(facts.fact_id[order], g.source[is_input])]
            late = np.zeros(len(g.source), dtype=bool)
            late[is_input] = facts.begin[pos] >= frontier - 1
        else:
            is_input = np.zeros(len(g.source), dtype=bool)
            late = np.zeros(len(g.source), dtype=bool)
        rid = np.searchsorted(d.fact_id, g.derived)
        pointwise = np.isin(np.asarray(d.types, dtype=object)[d.type], list(self._pointwise))
        bad = np.zeros(len(d), dtype=bool)
        bad[rid[late & ~pointwise[rid]]] = True
        final &= ~bad
        derived_src = ~is_input & np.isin(g.source, d.fact_id)
        src_row = np.searchsorted(d.fact_id, g.source[derived_src])
        dst_row = rid[derived_src]
        while True:
            bad = np.zeros(len(d), dtype=bool)
            bad[dst_row[~final[src_row]]] = True
            new = final & ~(bad & ~pointwise)
            if (new == final).all():
                return final
            final = new

    def _grounding(self, ev: Evaluation, rows: np.ndarray, stable: np.ndarray) -> Grounding:
        d, g = ev.derived, ev.grounding
        names = g.condition_names
        wanted = np.isin(g.derived, d.fact_id[rows])
        src = g.source[wanted]
        dst = stable[np.searchsorted(d.fact_id, g.derived[wanted])]
        cond = g.condition[wanted].astype(np.int64)
        # derived sources: their stable ids; carried rows: the edges they stood for
        is_row = np.isin(src, d.fact_id)
        src = src.copy()
        src[is_row] = stable[np.searchsorted(d.fact_id, src[is_row])]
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

    def _next_state(self, ev, facts, new_inputs, final, stable, frontier, keep_after) -> None:
        d, g = ev.derived, ev.grounding
        needed = ev.needed if ev.needed is not None else np.zeros(0, np.int64)
        # transitively: the sources of needed derived rows (one pass per stratum at most)
        while True:
            more = g.source[np.isin(g.derived, needed)]
            grown = np.union1d(needed, more)
            if grown.size == needed.size:
                break
            needed = grown
        # final input facts still needed (pending ones come back from the trackers)
        candidates = [p for p in (self._kept, new_inputs) if p is not None]
        if candidates:
            kept = concat_facts(*candidates)
            keep = (kept.end >= keep_after) | np.isin(kept.fact_id, needed)
            self._kept = _take(kept, np.flatnonzero(keep), kept.fact_id[keep])
        pointwise = np.isin(np.asarray(d.types, dtype=object)[d.type], list(self._pointwise))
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
        order = np.argsort(g.derived, kind="stable")
        gd = g.derived[order]
        cont = g.condition_names.index(CONTINUES)
        edges: dict[int, np.ndarray] = {}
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
            edges[new_id] = np.unique(np.concatenate(parts), axis=0)
        self._carried = _take(d, carry, ids)
        self._carried_edges = edges

    def _keys(self, f: Facts) -> np.ndarray:
        """One opaque (void) value per row: (type, args, begin, end, open), comparable and
        sortable across windows (types are numbered once)."""
        code = np.array(
            [self._type_codes.setdefault(t, len(self._type_codes)) for t in f.types], np.int64
        )
        cols = np.column_stack(
            [
                code[f.type] if len(f) else np.zeros(0, np.int64),
                f.args,
                f.begin,
                f.end,
                f.open_end.astype(np.int64),
            ]
        ).astype(np.int64)
        # big-endian bytes sort like the numbers they hold (all non-negative but args' -1:
        # shifted by one)
        cols[:, 1 : 1 + f.args.shape[1]] += 1
        cols = np.ascontiguousarray(cols.astype(">i8"))
        return cols.view(np.dtype((np.void, 8 * cols.shape[1]))).reshape(-1)


def _symmetric(rules: RuleSet, quantity: str) -> bool:
    onto = rules.ontology
    kinds = {str(k) for k in onto.graph.objects(URIRef(quantity), RDF.type)}
    return bool(kinds & onto.closure(str(ACT.SymmetricQuantity)))


def _seconds_gaps(rules: RuleSet, rate_hz: float | None) -> int:
    worst = 0
    for d in rules.definitions:
        for t in d.temporal:
            if t.max_gap_seconds is not None and rate_hz is not None:
                worst = max(worst, int(np.floor(t.max_gap_seconds * rate_hz + 1e-9)))
    return worst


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
