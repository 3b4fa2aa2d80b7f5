"""Online episodes (issue #4 §5): fluents, interactions and permissions, window by window.

:class:`OnlineEpisode` takes relation series window by window — several streams at once (one per
calculus or pair set, each with its own fact-type mapping and noise parameters, as
:class:`kg.grounding.time.online.OnlineHoldsIn`) — keeps the fluent facts known so far, and
after each window re-evaluates the interaction definitions and permissions over everything
known. Each window returns a :class:`Snapshot`: what a robot knows *now*, with every fluent
fact and every occurrence marked **final** (cannot change any more, whatever frames come next) or
**provisional** (may still grow, shrink, vanish or be joined). :meth:`OnlineEpisode.finish`
returns the result of the whole stream, equal to the batch pipeline (:func:`batch_episode`)
exactly — same rows, same fact ids, same grounding — because the final fluents are put in the
batch order and numbered as batch numbers them. Open intervals at the stream's end stay open.

What is known after a window that ends at frame ``t``:

- the fluent facts :class:`~kg.grounding.time.online.OnlineHoldsIn` has emitted (closed for good);
- its pending intervals as they would be if the stream ended now (``finish()`` on a copy):
  those still holding at ``t`` are open, the others closed (provisional: gap closing may still
  extend them, and a short one may still be dropped or grow past ``min_frames``);
- the robot plan's ``act:PlannedPassage`` facts over ``[0, t)`` (batch: over ``[0, n_frames)``).

**Finality.** Evaluation is monotone (joins, Allen filters, class constraints) except for one
thing: a fluent condition ranges over *maximal* intervals, the union of the matching facts
that overlap or meet per argument tuple. So:

- a fluent fact is **settled** when it is emitted and ends before ``H``, the earliest frame at
  which a fact that is not final yet could begin for the same arguments (as projected by the
  conditions that can match it). ``H = min(t - close_gaps_frames - min_frames + 1`` over the
  streams (a pending interval too short to show yet begins no earlier), the begins of the
  provisional facts with the same projected arguments``)``. No later fact can overlap or meet
  a settled one, so its maximal-interval rows never change;
- a plan fact is settled for an occurrence when its condition is only used in
  ``act:holdsThroughout`` (no Allen constraint on it) and the occurrence ends before ``t``: its
  growing end then cannot matter;
- an occurrence is **final** when it is closed and every fact it is grounded in is settled or
  a final occurrence. Its inputs are then fixed, so the same occurrence (type, arguments,
  interval, open) is in the final result. (Checked: a final occurrence that later vanishes
  raises ``AssertionError``; the tests compare every final report with the batch result.)

Permissions: ``poss_at`` is answered each window over ``[0, t)`` from the snapshot (what the
robot would decide now). ``Snapshot.permissions_final_before`` is a frame ``Z`` before which the
answers cannot change: every fact that is not settled lies in a chain of overlapping or
meeting facts (same projected arguments) beginning at or after ``Z``, so every maximal interval
that can still change begins at or after ``Z``; and every definition the permission conditions
use (transitively) is *forward-bounded* — its occurrence begins no earlier than any of its
conditions (``act:holdsThroughout``, or ``act:beginsWith`` X where X's Allen constraints force
``begin(X) >= begin(R)`` for every other condition R, directly or through a chain), so an
occurrence that can still change begins at or after ``Z`` too. With a definition that is not
forward-bounded, ``Z = 0`` until the stream ends.

**Cost.** Each window re-derives everything known: ``push`` costs O(window frames × pairs) for
the runs, O(pairs × fact types) for the pending snapshot, and one full :func:`evaluate` plus
permissions over all facts so far. Over a stream of ``W`` windows the evaluation work is about
``W / 2`` batch evaluations of the whole stream, plus the snapshot bookkeeping (O(facts so
far) per window). Measured by ``bench/temporal_bench.py`` (500 pairs, 1 h at 30 Hz, 10 s
windows, 2 cores): 219 s for the hour, 16x real time (batch: 0.54 s); the last windows take
about 1.2 s each, still well inside their 10 s. A robot that only needs recent decisions can
restart an episode periodically. The final result costs one batch evaluation.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Collection, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import DEFAULT_CLOSE_GAPS_FRAMES, DEFAULT_MIN_FRAMES
from kg.base.runtime import usable_cores
from kg.base.vocab import ACT
from kg.grounding.facts import MAX_ARGS, NO_ARG, EntityTable, Facts
from kg.grounding.rules.definitions import FLUENT_ROLES, InteractionDefinition, RuleSet
from kg.grounding.rules.interactions import Evaluation, evaluate
from kg.grounding.rules.matching import Matcher, concat_facts
from kg.grounding.rules.permissions import (
    PermissionResult,
    RobotPlan,
    evaluate_permissions,
    plan_facts,
)
from kg.grounding.time.allen import CALCULUS as ALLEN
from kg.grounding.time.holds_in import holds_in
from kg.grounding.time.online import OnlineHoldsIn

__all__ = [
    "PLAN_ID_BASE",
    "PROVISIONAL_ID_BASE",
    "OnlineEpisode",
    "Snapshot",
    "Stream",
    "batch_episode",
    "fact_keys",
    "fact_rows",
    "stream_facts",
]

#: Fact ids of provisional fluent facts in a snapshot (they change from window to window).
PROVISIONAL_ID_BASE = 1 << 40
#: Fact ids of plan facts in a snapshot.
PLAN_ID_BASE = 1 << 50

# Allen relations ``X r R`` under which begin(X) >= begin(R) for every pair of intervals.
_BEGINS_NO_EARLIER = frozenset(ALLEN.code(s) for s in ("bi", "mi", "oi", "s", "si", "d", "f", "eq"))


@dataclass(frozen=True)
class Stream:
    """One relation series stream: fact types (IRI → codes), ``(n_pairs, k)`` argument
    entities, and the noise parameters of :func:`kg.grounding.time.holds_in.holds_in`."""

    fact_types: Mapping[str, Collection[int]]
    args: np.ndarray
    min_frames: int = DEFAULT_MIN_FRAMES
    close_gaps_frames: int = DEFAULT_CLOSE_GAPS_FRAMES


@dataclass(frozen=True)
class Snapshot:
    """Everything known after a window (or, with ``complete=True``, after the stream).

    ``facts``: the fluent facts (and plan facts); ``fact_settled``: per row, final and unable
    to join a later fact. ``evaluation``: interactions over ``facts``; ``occurrence_final``: per
    derived row, final; ``new_final``: derived rows reported final for the first time.
    ``permissions`` over ``[0, frames_seen)`` (None without permission definitions) and
    ``permissions_final_before``: answers for earlier frames cannot change.
    """

    frames_seen: int
    complete: bool
    facts: Facts
    fact_settled: np.ndarray
    evaluation: Evaluation
    occurrence_final: np.ndarray
    new_final: np.ndarray
    permissions: PermissionResult | None
    permissions_final_before: int

    @property
    def final_rows(self) -> np.ndarray:
        return np.flatnonzero(self.occurrence_final)

    @property
    def provisional_rows(self) -> np.ndarray:
        return np.flatnonzero(~self.occurrence_final)


def fact_rows(facts: Facts, rows=None) -> list[tuple[str, tuple[int, ...], int, int, bool]]:
    """Sorted ``(type IRI, args, begin, end, open_end)`` tuples, for comparing fact tables
    regardless of fact ids."""
    idx = range(len(facts)) if rows is None else np.asarray(rows).tolist()
    return sorted(
        (
            facts.types[int(facts.type[i])],
            tuple(int(a) for a in facts.args[i]),
            int(facts.begin[i]),
            int(facts.end[i]),
            bool(facts.open_end[i]),
        )
        for i in idx
    )


def stream_facts(
    streams: Mapping[str, Stream],
    codes: Mapping[str, np.ndarray],
    *,
    workers: int | None = None,
) -> Facts:
    """``holds_in`` of every stream, fact ids consecutive over the streams in their order.

    The streams are independent and ``holds_in`` spends its time in numpy kernels that release
    the GIL, so they run on a thread pool of ``workers`` threads (default: the usable cores,
    at most one per stream); ``workers=1`` runs them in this thread. The result does not
    depend on ``workers``."""
    n_frames = None
    for name in streams:
        c = codes[name]
        if n_frames is not None and np.shape(c)[0] != n_frames:
            raise ValueError(f"stream {name!r} has {np.shape(c)[0]} frames, expected {n_frames}")
        n_frames = np.shape(c)[0]

    def one(name: str) -> Facts:
        s = streams[name]
        return holds_in(
            np.asarray(codes[name]),
            s.fact_types,
            s.args,
            min_frames=s.min_frames,
            close_gaps_frames=s.close_gaps_frames,
        )

    names = list(streams)
    width = min(len(names), workers or usable_cores())
    if width <= 1:
        parts = [one(n) for n in names]
    else:
        with ThreadPoolExecutor(max_workers=width) as pool:
            parts = list(pool.map(one, names))
    out, next_id = [], 0
    for f in parts:
        out.append(_renumber(f, next_id))
        next_id += len(f)
    return concat_facts(*out)


def batch_episode(
    rules: RuleSet,
    entities: EntityTable,
    streams: Mapping[str, Stream],
    codes: Mapping[str, np.ndarray],
    *,
    plan: RobotPlan | None = None,
) -> tuple[Facts, Evaluation, PermissionResult | None]:
    """The batch pipeline :meth:`OnlineEpisode.finish` equals: :func:`stream_facts` (``holds_in``
    per stream, fact ids consecutive over the streams, in their order), the plan facts over
    ``[0, n_frames)``, :func:`evaluate`, then :func:`evaluate_permissions` over
    ``[0, n_frames)``."""
    facts = stream_facts(streams, codes)
    n_frames = int(np.shape(codes[next(iter(streams))])[0]) if streams else 0
    if plan is not None:
        plan_part = plan_facts(plan, entities, 0, n_frames, first_id=len(facts))
        facts = concat_facts(facts, plan_part)
    evaluation = evaluate(rules, facts, entities)
    permissions = (
        evaluate_permissions(rules, facts, entities, evaluation, (0, n_frames))
        if rules.permissions
        else None
    )
    return facts, evaluation, permissions


class OnlineEpisode:
    """Fluents, interactions and permissions of a stream of windows.

    Parameters
    ----------
    rules : RuleSet
        From :func:`kg.grounding.rules.interactions.load_definitions`.
    entities : EntityTable
    streams : mapping of name to :class:`Stream`
        Every window gives codes for every stream, with the same number of frames.
    plan : RobotPlan, optional
        The robot's plan (``act:PlannedPassage`` facts over the frames seen so far).

    Example
    -------
    >>> import numpy as np
    >>> from kg.grounding.rules.interactions import load_definitions
    >>> from kg.base.vocab import ACT, QS
    >>> ents = EntityTable(("p", "h", "cup"), (str(QS.Person), str(ACT.RightHand),
    ...     str(ACT.Cup)), np.array([-1, 0, -1]))
    >>> s = Stream({str(QS.ExternallyConnectedTo): {1}}, np.array([[1, 2]]))
    >>> ep = OnlineEpisode(load_definitions(), ents, {"rcc": s})
    >>> snap = ep.push({"rcc": np.array([[0]] * 5 + [[1]] * 20)})   # touching, still open
    >>> [bool(x) for x in snap.occurrence_final]                    # grasping, provisional
    [False]
    >>> snap = ep.push({"rcc": np.array([[0]] * 5)})                # released at frame 25
    >>> [(int(b), int(e)) for b, e in zip(snap.evaluation.derived.begin,
    ...     snap.evaluation.derived.end)], snap.new_final.tolist()
    ([(5, 25)], [0])
    """

    def __init__(
        self,
        rules: RuleSet,
        entities: EntityTable,
        streams: Mapping[str, Stream],
        *,
        plan: RobotPlan | None = None,
        rate_hz: float | None = None,
    ) -> None:
        if not streams:
            raise ValueError("OnlineEpisode needs at least one stream")
        self.rules = rules
        self.rate_hz = rate_hz
        self._pointwise = _pointwise_classes(rules)
        self.entities = entities
        self.streams = dict(streams)
        self.plan = plan
        self._online = {
            name: OnlineHoldsIn(
                s.fact_types,
                s.args,
                min_frames=s.min_frames,
                close_gaps_frames=s.close_gaps_frames,
            )
            for name, s in self.streams.items()
        }
        self._final: dict[str, list[Facts]] = {name: [] for name in self.streams}
        self._n_final = 0
        self._frames = 0
        self._finished = False
        self._reported_keys: np.ndarray | None = None
        self._type_codes: dict[str, int] = {}
        self._lookback = max(s.close_gaps_frames + s.min_frames - 1 for s in self.streams.values())
        self._groups = _projection_groups(rules, entities)
        self._plan_ok = _plan_conditions_harmless(rules)
        self._bounded = _permissions_forward_bounded(rules)

    @property
    def frames_seen(self) -> int:
        return self._frames

    # -- stream ---------------------------------------------------------------------------
    def push(self, window: Mapping[str, np.ndarray]) -> Snapshot:
        """Consume the next window (codes per stream); return what is known now."""
        if self._finished:
            raise RuntimeError("OnlineEpisode: push() after finish()")
        missing = set(self.streams) - set(window)
        extra = set(window) - set(self.streams)
        if missing or extra:
            raise ValueError(
                f"window must give codes for exactly the streams {sorted(self.streams)}; "
                f"missing {sorted(missing)}, unknown {sorted(extra)}"
            )
        sizes = {name: int(np.shape(c)[0]) for name, c in window.items()}
        if len(set(sizes.values())) > 1:
            raise ValueError(f"streams disagree on the window's number of frames: {sizes}")
        for name, online in self._online.items():
            f = online.push(window[name])
            f = _renumber(f, self._n_final)
            self._n_final += len(f)
            self._final[name].append(f)
        self._frames += next(iter(sizes.values()))
        return self._snapshot()

    def finish(self) -> Snapshot:
        """End of stream: the batch result (open intervals stay open), all final."""
        if self._finished:
            raise RuntimeError("OnlineEpisode: finish() called twice")
        self._finished = True
        parts, next_id = [], 0
        for name, online in self._online.items():
            f = concat_facts(*self._final[name], online.finish())
            f = _batch_order(f, self.streams[name])
            f = _renumber(f, next_id)
            next_id += len(f)
            parts.append(f)
        n = self._frames
        if self.plan is not None:
            parts.append(plan_facts(self.plan, self.entities, 0, n, first_id=next_id))
        facts = concat_facts(*parts)
        evaluation = evaluate(self.rules, facts, self.entities, rate_hz=self.rate_hz, n_frames=n)
        permissions = (
            evaluate_permissions(self.rules, facts, self.entities, evaluation, (0, n))
            if self.rules.permissions
            else None
        )
        final = np.ones(len(evaluation.derived), dtype=bool)
        return Snapshot(
            n,
            True,
            facts,
            np.ones(len(facts), dtype=bool),
            evaluation,
            final,
            self._new_final(evaluation.derived, final),
            permissions,
            n,
        )

    # -- snapshot ---------------------------------------------------------------------------
    def _snapshot(self) -> Snapshot:
        t = self._frames
        final = concat_facts(*itertools.chain.from_iterable(self._final.values()))
        provisional = concat_facts(*(copy.deepcopy(o).finish() for o in self._online.values()))
        provisional = _renumber(provisional, PROVISIONAL_ID_BASE)
        parts = [final, provisional]
        plan = None
        if self.plan is not None:
            plan = plan_facts(self.plan, self.entities, 0, t, first_id=PLAN_ID_BASE)
            parts.append(plan)
        facts = concat_facts(*parts)
        n_final, n_prov = len(final), len(provisional)
        is_final = np.zeros(len(facts), dtype=bool)
        is_final[:n_final] = True
        fluent = np.zeros(len(facts), dtype=bool)
        fluent[: n_final + n_prov] = True
        # plan facts are left out here: settled per occurrence (see _occurrence_final)
        settled, horizon = self._settled(facts, is_final, fluent, t)
        evaluation = evaluate(self.rules, facts, self.entities, rate_hz=self.rate_hz, n_frames=t)
        occ_final = self._occurrence_final(facts, settled, evaluation, t, plan)
        new_final = self._new_final(evaluation.derived, occ_final)
        permissions = None
        z = 0
        if self.rules.permissions:
            permissions = evaluate_permissions(self.rules, facts, self.entities, evaluation, (0, t))
            z = max(0, min(horizon, t)) if self._bounded and (plan is None or self._plan_ok) else 0
        return Snapshot(t, False, facts, settled, evaluation, occ_final, new_final, permissions, z)

    def _settled(
        self, facts: Facts, is_final: np.ndarray, fluent: np.ndarray, t: int
    ) -> tuple[np.ndarray, int]:
        """Settled fluent facts (among ``fluent`` rows), and the frame Z before which no
        maximal interval can change."""
        lower = t - self._lookback  # no fact that is not visible yet begins before this
        settled = is_final & fluent
        z = lower
        chains = []
        for positions, types, masks, feeds in self._groups:  # one per fluent condition
            type_in = np.array([ty in types for ty in facts.types], dtype=bool)
            in_group = type_in[facts.type] & fluent if len(facts) else fluent
            for p, m in zip(positions, masks, strict=True):
                if m is not None:
                    in_group &= m[facts.args[:, p]]
            if not in_group.any():
                continue
            rows = np.flatnonzero(in_group)
            key = _key(facts.args[rows][:, positions], len(self.entities.names))
            prov = ~is_final[rows]
            # H per key: the earliest begin of a provisional fact with that key
            h = np.full(rows.size, lower, dtype=np.int64)
            if prov.any():
                pk, pb = key[prov], facts.begin[rows][prov]
                order = np.lexsort((pb, pk))
                pk, pb = pk[order], pb[order]
                first = np.ones(pk.size, dtype=bool)
                first[1:] = pk[1:] != pk[:-1]
                uk, ub = pk[first], pb[first]
                pos = np.clip(np.searchsorted(uk, key), 0, uk.size - 1)
                hit = uk[pos] == key
                h = np.where(hit, np.minimum(h, ub[pos]), h)
            bad = facts.end[rows] >= h
            settled[rows[bad]] = False
            if feeds:
                chains.append((rows, key))
        unsettled = ~settled
        for rows, key in chains:
            z = min(z, _chain_horizon(key, facts.begin[rows], facts.end[rows], unsettled[rows]))
        return settled, z

    def _occurrence_final(self, facts, settled, evaluation, t, plan) -> np.ndarray:
        d, g = evaluation.derived, evaluation.grounding
        final = ~d.open_end.copy()
        if len(d) == 0:
            return final
        if self._pointwise:
            # negation, inertia and merging are not monotone: a fact not visible yet (it
            # begins at or after t - lookback) could still cut, end or extend such a row, so it
            # is final only when it ends before that (and, as every row, when its grounding is)
            pointwise = np.isin(np.asarray(d.types, dtype=object)[d.type], list(self._pointwise))
            final &= ~pointwise | (d.end < t - self._lookback - 1)
        ids = np.concatenate([facts.fact_id, d.fact_id])
        order = np.argsort(ids)
        sorted_ids = ids[order]

        def locate(x):
            return order[np.searchsorted(sorted_ids, x)]

        src = locate(g.source)
        dst = locate(g.derived) - len(facts)
        edge_ok_static = np.zeros(src.size, dtype=bool)
        is_fact = src < len(facts)
        edge_ok_static[is_fact] = settled[src[is_fact]]
        if plan is not None and len(plan):
            plan_edge = is_fact & (facts.fact_id[np.minimum(src, len(facts) - 1)] >= PLAN_ID_BASE)
            if plan_edge.any():
                harmless = self._plan_ok_conditions(g.condition_names)
                cond_ok = harmless[g.condition[plan_edge]]
                ends_before = d.end[dst[plan_edge]] < t
                edge_ok_static[plan_edge] = cond_ok & ends_before
        occ_src = np.flatnonzero(~is_fact)
        while True:
            edge_ok = edge_ok_static.copy()
            edge_ok[occ_src] = final[src[occ_src] - len(facts)]
            bad = np.zeros(len(d), dtype=bool)
            bad[dst[~edge_ok]] = True
            new = final & ~bad
            if (new == final).all():
                return final
            final = new

    def _plan_ok_conditions(self, names: tuple[str, ...]) -> np.ndarray:
        return np.array([n in self._plan_ok_names for n in names], dtype=bool)

    @property
    def _plan_ok_names(self) -> frozenset[str]:
        return _plan_harmless_names(self.rules)

    def _new_final(self, derived: Facts, final: np.ndarray) -> np.ndarray:
        """Rows final now and not reported before; checks that no reported one vanished."""
        keys = self._key_rows(derived)
        if self._reported_keys is not None and len(self._reported_keys):
            lost = ~np.isin(self._reported_keys, keys)
            if lost.any():
                raise AssertionError(
                    f"online: {int(lost.sum())} occurrences reported final have vanished"
                )
            new = np.flatnonzero(final & ~np.isin(keys, self._reported_keys))
        else:
            new = np.flatnonzero(final)
        # rows are unique per key (evaluate deduplicates), so no key is reported twice
        fresh = keys[new]
        self._reported_keys = (
            fresh if self._reported_keys is None else np.concatenate([self._reported_keys, fresh])
        )
        return new.astype(np.int64)

    def _key_rows(self, f: Facts) -> np.ndarray:
        """One opaque (void) value per row: (type, args, begin, end, open_end)."""
        code = np.array([self._type_codes.setdefault(t, len(self._type_codes)) for t in f.types])
        cols = np.column_stack(
            [
                code[f.type] if len(f) else np.zeros(0, np.int64),
                f.args,
                f.begin,
                f.end,
                f.open_end.astype(np.int64),
            ]
        ).astype(np.int64)
        cols = np.ascontiguousarray(cols)
        return cols.view(np.dtype((np.void, cols.dtype.itemsize * cols.shape[1]))).reshape(-1)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def fact_keys(facts: Facts) -> list[tuple]:
    """Per row, ``(type IRI, args, begin, end, open_end)`` (unsorted)."""
    return list(
        zip(
            [facts.types[i] for i in facts.type.tolist()],
            map(tuple, facts.args.tolist()),
            facts.begin.tolist(),
            facts.end.tolist(),
            facts.open_end.tolist(),
            strict=True,
        )
    )


def _renumber(f: Facts, first: int) -> Facts:
    ids = np.arange(first, first + len(f), dtype=np.int64)
    return Facts(f.types, f.type, f.args, f.begin, f.end, f.open_end, ids)


def _batch_order(f: Facts, stream: Stream) -> Facts:
    """Rows in the order ``holds_in`` gives them: (fact type, pair, begin), types as listed."""
    types = tuple(stream.fact_types)
    table = np.full((len(stream.args), MAX_ARGS), NO_ARG, dtype=np.int64)
    a = np.asarray(stream.args, dtype=np.int64)
    a = a[:, None] if a.ndim == 1 else a
    table[:, : a.shape[1]] = a
    remap = np.array([types.index(t) for t in f.types], dtype=np.int32)
    type_col = remap[f.type] if len(f) else np.zeros(0, np.int32)
    _, inverse = np.unique(np.concatenate([table, f.args]), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    first_pair = np.full(inverse.max(initial=-1) + 1, len(table), dtype=np.int64)
    np.minimum.at(first_pair, inverse[: len(table)], np.arange(len(table)))
    pair = first_pair[inverse[len(table) :]]
    order = np.lexsort((f.begin, pair, type_col))
    return Facts(
        types,
        type_col[order],
        f.args[order],
        f.begin[order],
        f.end[order],
        f.open_end[order],
        f.fact_id[order],
    )


def _key(cols: np.ndarray, n_entities: int) -> np.ndarray:
    key = np.zeros(cols.shape[0], dtype=np.int64)
    for c in range(cols.shape[1]):
        key = key * (n_entities + 1) + (cols[:, c] + 1)
    return key


def _chain_horizon(key, begin, end, unsettled) -> int:
    """The earliest begin of a chain (facts overlapping or meeting, same key) containing an
    unsettled fact; a large number if there is none."""
    if not unsettled.any():
        return np.iinfo(np.int64).max
    order = np.lexsort((begin, key))
    k, b, e, u = key[order], begin[order], end[order], unsettled[order]
    span = int(e.max()) + 2
    run_max = np.maximum.accumulate(k * span + e) - k * span
    start = np.ones(k.size, dtype=bool)
    start[1:] = (k[1:] != k[:-1]) | (b[1:] > run_max[:-1])
    chain = np.cumsum(start) - 1
    has = np.zeros(int(chain[-1]) + 1, dtype=bool)
    has[chain[u]] = True
    return int(b[start][has].min())


def _fluent_conditions(rules: RuleSet):
    defined = set(rules.defined_classes)
    for d in (*rules.definitions, *rules.permissions):
        conds = d.conditions if isinstance(d, InteractionDefinition) else (*d.blocked_by, *d.unless)
        for c in conds:
            yield d, c, c.fact_type in defined


def _projection_groups(rules: RuleSet, entities: EntityTable) -> list[tuple]:
    """Per fluent condition, the facts whose maximal intervals it unites: (argument
    positions, fact types, per position the mask of entities its variable admits or None)."""
    onto = rules.ontology
    matcher = Matcher(rules, entities)
    groups: dict[tuple, tuple] = {}
    feeding = _feeding_permissions(rules)
    for d, c, is_interaction in _fluent_conditions(rules):
        if is_interaction:
            continue
        if any(a.role not in FLUENT_ROLES for a in c.arguments):
            continue
        positions = sorted({FLUENT_ROLES.index(a.role) for a in c.arguments})
        masks = []
        for p in positions:
            var = next(a.variable for a in c.arguments if FLUENT_ROLES.index(a.role) == p)
            masks.append(matcher.var_mask(d.variables, var))
        types = set(onto.closure(c.fact_type))
        restricted = onto.restricted(c.fact_type)
        if restricted is not None:
            types |= restricted[0]
        key = (
            tuple(positions),
            frozenset(types),
            tuple(None if m is None else m.tobytes() for m in masks),
        )
        old = groups.get(key)
        feeds = d.iri in feeding or (old is not None and old[3])
        groups[key] = (positions, frozenset(types), masks, feeds)
    return list(groups.values())


def _pointwise_classes(rules: RuleSet) -> frozenset[str]:
    """Classes whose rows a later fact can change other than by adding rows: fluents (simple
    or statically determined), definitions with act:except, and every class that depends on
    one of them (transitively)."""
    onto = rules.ontology
    out = {d.defines for d in rules.definitions if d.is_fluent or d.excepts}
    changed = True
    while changed:
        changed = False
        for d in rules.definitions:
            if d.defines in out:
                continue
            if any(k in onto.closure(c.fact_type) for c in d.conditions for k in out):
                out.add(d.defines)
                changed = True
    return frozenset(out)


def _plan_harmless_names(rules: RuleSet) -> frozenset[str]:
    """Names of the conditions on plan facts used only in ``act:holdsThroughout``, without an
    Allen constraint (their growing end cannot change an occurrence that ends earlier)."""
    plan_types = {str(ACT.PlannedPassage)}
    out, bad = set(), set()
    for d, c, _ in _fluent_conditions(rules):
        if not plan_types & set(rules.ontology.closure(c.fact_type)):
            continue
        ok = (
            isinstance(d, InteractionDefinition)
            and c.name in d.holds_throughout
            and not any(c.name in (t.first, t.second) for t in d.temporal)
        )
        (out if ok else bad).add(c.name)
    return frozenset(out - bad)


def _plan_conditions_harmless(rules: RuleSet) -> bool:
    plan_types = {str(ACT.PlannedPassage)}
    harmless = _plan_harmless_names(rules)
    return all(
        c.name in harmless
        for _, c, _ in _fluent_conditions(rules)
        if plan_types & set(rules.ontology.closure(c.fact_type))
    )


def _forward_bounded(d: InteractionDefinition) -> bool:
    """The occurrence begins no earlier than any of its conditions' intervals."""
    names = {c.name for c in d.conditions}
    if d.holds_throughout:
        reached = set(d.holds_throughout)
    elif d.begins_with is not None:
        reached = {d.begins_with}
    else:
        return False
    edges: dict[str, set[str]] = {n: set() for n in names}
    for t in d.temporal:
        if t.relations and t.relations <= _BEGINS_NO_EARLIER:
            edges[t.first].add(t.second)
        if t.relations and t.relations_from(t.second) <= _BEGINS_NO_EARLIER:
            edges[t.second].add(t.first)
    todo = list(reached)
    while todo:
        for m in edges[todo.pop()]:
            if m not in reached:
                reached.add(m)
                todo.append(m)
    return reached >= names


def _feeding_permissions(rules: RuleSet) -> set[str]:
    """IRIs of the permission definitions and of the interaction definitions their
    conditions use, transitively."""
    onto = rules.ontology
    seen = {p.iri for p in rules.permissions}
    todo = [c.fact_type for p in rules.permissions for c in (*p.blocked_by, *p.unless)]
    while todo:
        cls = todo.pop()
        for d in rules.definitions:
            if d.iri not in seen and d.defines in onto.closure(cls):
                seen.add(d.iri)
                todo.extend(c.fact_type for c in d.conditions)
    return seen


def _permissions_forward_bounded(rules: RuleSet) -> bool:
    """Every definition the permission conditions use, transitively, is forward-bounded."""
    feeding = _feeding_permissions(rules)
    return all(_forward_bounded(d) for d in rules.definitions if d.iri in feeding)
