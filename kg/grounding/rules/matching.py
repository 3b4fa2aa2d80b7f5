"""Fact tables and the matching of definition conditions against them, with the joins.

A :class:`Matcher` holds fact tables (fluents, then each batch of derived occurrences) and
answers one condition at a time as :class:`Matches`, variable columns and intervals: facts of
every type in the condition class's closure, fluents as maximal intervals per argument tuple
(:meth:`Matcher._coalesce`), class constraints applied. :func:`join_condition` combines the
matches of two conditions on shared variables (keys from :func:`joint_keys`) and one Allen
constraint, with the sort-and-sweep join of :func:`kg.grounding.time.allen_lists.allen_join`;
:func:`kg.grounding.time.allen_lists.allen_satisfied` checks a further constraint on pairs
already joined. Intervals and open
ends follow :mod:`kg.base.intervals`. Used by :mod:`kg.grounding.rules.interactions` and
:mod:`kg.grounding.rules.permissions`.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from kg.base.vocab import ACT, QS
from kg.grounding.facts import MAX_ARGS, EntityTable, Facts
from kg.grounding.rules.definitions import FLUENT_ROLES, Condition, RuleSet, Variables
from kg.grounding.rules.quantities import QuantitySeries, threshold_facts, threshold_type
from kg.grounding.time.allen import AFTER, BEFORE
from kg.grounding.time.allen_lists import allen_join

__all__ = [
    "MEASURED_ID_BASE",
    "Matcher",
    "Matches",
    "concat_facts",
    "dense_key",
    "expand_ranges",
    "join_condition",
    "joint_keys",
    "sorted_unique",
]

#: Fact ids of the threshold runs of quantity conditions (apart from input and derived ids).
MEASURED_ID_BASE = 1 << 45

# --------------------------------------------------------------------------------------------
# Fact tables
# --------------------------------------------------------------------------------------------


def concat_facts(*tables: Facts) -> Facts:
    """One table holding the rows of all ``tables`` (types united, fact ids kept)."""
    types = tuple(dict.fromkeys(t for f in tables for t in f.types))
    index = {t: i for i, t in enumerate(types)}
    parts = []
    for f in tables:
        if f.types == types[: len(f.types)]:  # numbered alike: no remapping
            parts.append(f.type)
            continue
        remap = np.array([index[t] for t in f.types], dtype=np.int32)
        parts.append(remap[f.type] if len(f) else np.zeros(0, np.int32))
    cat = np.concatenate
    return Facts(
        types,
        cat(parts).astype(np.int32, copy=False) if parts else np.zeros(0, np.int32),
        cat([f.args for f in tables]) if tables else np.zeros((0, MAX_ARGS), np.int64),
        cat([f.begin for f in tables]) if tables else np.zeros(0, np.int64),
        cat([f.end for f in tables]) if tables else np.zeros(0, np.int64),
        cat([f.open_end for f in tables]) if tables else np.zeros(0, bool),
        cat([f.fact_id for f in tables]) if tables else np.zeros(0, np.int64),
    )


class _Table:
    """A Facts table with its rows grouped by type (for fast condition matching)."""

    def __init__(self, facts: Facts) -> None:
        self.facts = facts
        self.order = np.argsort(facts.type, kind="stable")
        counts = (
            np.bincount(facts.type, minlength=len(facts.types))
            if len(facts)
            else np.zeros(len(facts.types), np.int64)
        )
        self.starts = np.concatenate([[0], np.cumsum(counts)])
        self.present = frozenset(t for t, c in zip(facts.types, counts.tolist(), strict=True) if c)

    def rows(self, type_index: int) -> np.ndarray:
        return self.order[self.starts[type_index] : self.starts[type_index + 1]]


@dataclass
class Matches:
    """The matches of one condition: variable columns and intervals, one row per match.

    ``ref[i] >= 0`` is the fact id the row was matched with; ``ref[i] < 0`` means a union of
    several facts (a maximal interval no single fact covers): group ``g = -ref[i] - 1``, whose
    fact ids are ``group_ids[group_ptr[g]:group_ptr[g + 1]]``.
    """

    cols: dict[str, np.ndarray]
    begin: np.ndarray
    end: np.ndarray
    open: np.ndarray
    ref: np.ndarray
    group_ptr: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))
    group_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __len__(self) -> int:
        return int(self.begin.shape[0])

    def take(self, idx: np.ndarray) -> Matches:
        return Matches(
            {v: c[idx] for v, c in self.cols.items()},
            self.begin[idx],
            self.end[idx],
            self.open[idx],
            self.ref[idx],
            self.group_ptr,
            self.group_ids,
        )

    def sources(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(position in ``rows``, fact id) pairs grounding the given rows."""
        ref = self.ref[rows]
        single = np.flatnonzero(ref >= 0)
        multi = np.flatnonzero(ref < 0)
        if multi.size == 0:
            return single, ref[single]
        g = -ref[multi] - 1
        owner, pos = expand_ranges(self.group_ptr[g], self.group_ptr[g + 1])
        return (
            np.concatenate([single, multi[owner]]),
            np.concatenate([ref[single], self.group_ids[pos]]),
        )


class _Static:
    """What matching needs that depends only on a rule set and an entity table: class masks,
    ancestors, name ranks, and per condition class which fact types it takes and how. Shared
    by the Matchers of the pair (:func:`_static_for`): evaluating a window of the benchmark
    stream built the masks again for ~0.7 ms, and the ontology lookups of every condition
    another ~1 ms. Masks are read-only."""

    def __init__(self, rules: RuleSet, entities: EntityTable) -> None:
        # no reference to ``rules`` or ``entities`` themselves: the cache of _static_for
        # holds this while they live, and must not keep them alive
        self.onto = onto = rules.ontology
        self.names, self.classes = entities.names, entities.classes
        self.n = len(entities.names)
        self.defined = frozenset(rules.defined_classes)
        self._roles: dict[str, tuple[str, ...]] = {}
        for d in rules.definitions:  # as RuleSet.roles_of: the first definition of a class
            self._roles.setdefault(d.defines, d.roles)
        self._interactions = onto.closure(str(QS.Interaction))
        self._inputs = onto.closure(str(ACT.InputFluent))
        self._is_a: dict[tuple[str, ...], np.ndarray] = {}
        self._var_masks: dict[tuple, np.ndarray | None] = {}
        self._admits_none: dict[tuple, bool] = {}
        self._matchable: dict[str, frozenset[str]] = {}
        self._plans: dict[tuple, tuple | None] = {}
        self._table_plans: dict[tuple, list[tuple[int, tuple]]] = {}
        self._name_rank: np.ndarray | None = None
        self._class_index: np.ndarray | None = None
        depth = []
        parent = np.asarray(entities.part_of, dtype=np.int64)
        current = parent.copy()
        for _ in range(max(self.n, 1)):
            if not (current >= 0).any():
                break
            depth.append(current)
            current = np.where(current >= 0, parent[np.maximum(current, 0)], -1)
        self.ancestors = np.stack(depth, axis=1) if depth else np.full((self.n, 1), -1)
        self.ancestors.setflags(write=False)
        self.part_of = parent.copy()  # to notice a table whose part-of links were changed

    def is_a(self, alternatives: tuple[str, ...]) -> np.ndarray:
        mask = self._is_a.get(alternatives)
        if mask is None:
            below = set().union(*(self.onto.closure(k) for k in alternatives))
            mask = np.array([c in below for c in self.classes] + [False], dtype=bool)
            mask.setflags(write=False)
            self._is_a[alternatives] = mask
        return mask

    def var_mask(self, alts, banned) -> np.ndarray | None:
        key = (alts, banned)
        if key in self._var_masks:
            return self._var_masks[key]
        mask = None
        if alts or banned:
            mask = np.ones(self.n + 1, dtype=bool)
            for alt in alts or ():
                mask &= self.is_a(alt)
            if banned:
                mask &= ~self.is_a(banned)
            mask[-1] = False  # index -1 (no entity) never satisfies a class constraint
            mask.setflags(write=False)
        self._var_masks[key] = mask
        return mask

    def admits_none(self, alts, banned) -> bool:
        """Whether no entity meets the constraints of :meth:`var_mask`."""
        key = (alts, banned)
        if key not in self._admits_none:
            mask = self.var_mask(alts, banned)
            self._admits_none[key] = mask is not None and not mask[:-1].any()
        return self._admits_none[key]

    def name_rank(self) -> np.ndarray:
        if self._name_rank is None:
            order = sorted(range(self.n), key=lambda i: self.names[i])
            rank = np.empty(self.n + 1, dtype=np.int64)
            rank[order] = np.arange(self.n)
            rank[-1] = -1
            rank.setflags(write=False)
            self._name_rank = rank
        return self._name_rank

    def class_index(self) -> np.ndarray:
        if self._class_index is None:
            codes = {c: i for i, c in enumerate(dict.fromkeys(self.classes))}
            index = np.array([codes[c] for c in self.classes] + [-1], dtype=np.int64)
            index.setflags(write=False)
            self._class_index = index
        return self._class_index

    def matchable(self, fact_type: str) -> frozenset[str]:
        """The fact types a condition on ``fact_type`` can take (its closure, and the base
        closure of a restricted class)."""
        out = self._matchable.get(fact_type)
        if out is None:
            onto = self.onto
            restricted = onto.restricted(fact_type)
            out = onto.closure(fact_type) | (restricted[0] if restricted is not None else set())
            self._matchable[fact_type] = out
        return out

    def table_plans(
        self, fact_type: str, roles: tuple[str, ...], types: tuple[str, ...]
    ) -> list[tuple[int, tuple]]:
        """(type index, :meth:`type_plan`) of the types of a table that match."""
        key = (fact_type, roles, types)
        plans = self._table_plans.get(key)
        if plans is None:
            if len(self._table_plans) > 4096:  # tables of ever new type lists: start again
                self._table_plans.clear()
            plans = [(ti, p) for ti, t in enumerate(types) if (p := self.type_plan(*key[:2], t))]
            self._table_plans[key] = plans
        return plans

    def type_plan(self, fact_type: str, roles: tuple[str, ...], t: str) -> tuple | None:
        """How facts of type ``t`` match a condition on ``fact_type`` with ``roles``: (the
        argument restrictions to check, the argument positions of the roles, whether ``t``
        is derived or an interaction, whether it is an input fluent); None: they do not."""
        key = (fact_type, roles, t)
        if key in self._plans:
            return self._plans[key]
        onto = self.onto
        plan = None
        extra: tuple[tuple[int, str], ...] = ()
        restricted = onto.restricted(fact_type)
        matched = t in onto.closure(fact_type)
        if not matched and restricted is not None and t in restricted[0]:
            matched, extra = True, restricted[1]
        if matched:
            pos = self._positions(t, roles)
            if pos is not None:
                defined = t in self.defined or t in self._interactions
                plan = (extra, pos, defined, t in self._inputs)
        self._plans[key] = plan
        return plan

    def _positions(self, type_iri: str, wanted: tuple[str, ...]) -> list[int] | None:
        roles = self._roles.get(type_iri) if type_iri in self.defined else None
        roles = roles if roles is not None else FLUENT_ROLES
        if any(r not in roles for r in wanted):
            return None
        return [roles.index(r) for r in wanted]


#: (id of rule set, id of entity table) -> (weak references to both, their _Static).
_STATICS: dict[tuple[int, int], tuple[weakref.ref, weakref.ref, _Static]] = {}


def _static_for(rules: RuleSet, entities: EntityTable) -> _Static:
    """The :class:`_Static` of this rule set and entity table, made once while both live
    (keyed by identity: neither is hashable; an entry is dropped when either is collected)."""
    key = (id(rules), id(entities))
    hit = _STATICS.get(key)
    if (
        hit is not None
        and hit[0]() is rules
        and hit[1]() is entities
        and np.array_equal(hit[2].part_of, entities.part_of)  # (a frozen table's array)
    ):
        return hit[2]
    static = _Static(rules, entities)

    def drop(_ref, key=key) -> None:
        entry = _STATICS.get(key)
        if entry is not None and entry[2] is static:
            del _STATICS[key]

    _STATICS[key] = (weakref.ref(rules, drop), weakref.ref(entities, drop), static)
    return static


class Matcher:
    """Matches conditions against fact tables, for one rule set and one entity table.

    Used by :func:`evaluate` and by ``kg.grounding.rules.permissions``.
    """

    def __init__(
        self, rules: RuleSet, entities: EntityTable, quantities: Sequence[QuantitySeries] = ()
    ) -> None:
        self.rules = rules
        self.entities = entities
        self.quantities = tuple(quantities)
        #: the threshold runs of the quantity conditions matched so far (Evaluation.measured)
        self.measured: list[Facts] = []
        self._measured_types: dict[tuple, str] = {}
        self.n = len(entities.names)
        # what depends only on the rule set and the entity table is shared by every Matcher
        # of the pair (the incremental engine evaluates once per window)
        self._static = _static_for(rules, entities)
        self.defined = self._static.defined
        self.tables: list[_Table] = []
        self._cache: dict[tuple, Matches] = {}
        self.ancestors = self._static.ancestors

    def add(self, facts: Facts) -> None:
        self.tables.append(_Table(facts))

    def is_a(self, alternatives: tuple[str, ...]) -> np.ndarray:
        """Mask over entities: the entity's class is below any of ``alternatives``
        (read-only; cached per rule set and entity table)."""
        return self._static.is_a(alternatives)

    def var_mask(self, variables: Variables, var: str) -> np.ndarray | None:
        """Mask over entities (and the trailing "no entity" slot): the classes ``var`` must
        have (every constraint, any of its alternatives) and must not have; None: no
        constraint (read-only; cached per rule set and entity table)."""
        return self._static.var_mask(variables.classes.get(var), variables.excluded.get(var))

    def name_rank(self) -> np.ndarray:
        """Per entity, its rank in the order of entity names (for ``act:precedes``), with a
        trailing slot for "no entity"."""
        return self._static.name_rank()

    def class_index(self) -> np.ndarray:
        """Per entity, an index of its recorded class (for ``act:sameClassAs``), with -1 for
        the trailing "no entity" slot."""
        return self._static.class_index()

    def _threshold_type(self, cond: Condition) -> str:
        """Threshold runs of a quantity condition, as a table of their own (computed once per
        quantity, bounds and unit)."""
        key = (cond.quantity, cond.at_least, cond.at_most, cond.unit)
        type_iri = self._measured_types.get(key)
        given = threshold_type(cond.quantity, cond.at_least, cond.at_most)
        if type_iri is None and any(given in t.facts.types for t in self.tables):
            # the runs were given as facts (the incremental engine tracks them window by window)
            self._measured_types[key] = type_iri = given
        if type_iri is None:
            symmetric = self.rules.ontology.instance_of(cond.quantity, str(ACT.SymmetricQuantity))
            first = MEASURED_ID_BASE + sum(len(f) for f in self.measured)
            facts = threshold_facts(
                self.quantities,
                cond.quantity,
                cond.at_least,
                cond.at_most,
                cond.unit,
                symmetric=symmetric,
                first_fact_id=first,
            )
            self.measured.append(facts)
            self.add(facts)
            type_iri = facts.types[0]
            self._measured_types[key] = type_iri
        return type_iri

    def match(self, cond: Condition, variables: Variables) -> Matches:
        """All matches of ``cond``, with the class constraints of ``variables`` applied.

        An event condition gives one row per event, as the one-frame interval ``[t, t + 1)``
        of the frame ``t`` it happens at (docs/rule-language.md)."""
        roles = tuple(a.role for a in cond.arguments)
        threshold = self._threshold_type(cond) if cond.quantity is not None else None
        variables_of = dict.fromkeys(a.variable for a in cond.arguments)
        constraints = {
            v: (variables.classes.get(v), variables.excluded.get(v)) for v in variables_of
        }
        if any(self._static.admits_none(*c) for c in constraints.values()):
            # a variable no entity can bind: nothing matches, whatever the facts (skips the
            # facts' gathering and coalescing, ~0.4 ms for qs:Discrete on the benchmark)
            z = np.zeros(0, np.int64)
            return Matches({v: z for v in variables_of}, z, z, np.zeros(0, dtype=bool), z)
        if threshold is not None:
            raw = self._raw(threshold, roles, coalesce=False)
        elif cond.event == "instant":
            raw = self._raw(cond.fact_type, roles, coalesce=False)
            raw = _points(raw, raw.begin, np.ones(len(raw), dtype=bool))
        else:
            raw = self._raw(cond.fact_type, roles, coalesce=True if cond.maximal else None)
            if cond.event == "start":
                raw = _points(raw, raw.begin, np.ones(len(raw), dtype=bool))
            elif cond.event == "end":
                raw = _points(raw, raw.end, ~raw.open)
        cols: dict[str, np.ndarray] = {}
        keep = np.ones(len(raw), dtype=bool)
        for a in cond.arguments:
            col = raw.cols[a.role]
            if a.variable in cols:
                keep &= cols[a.variable] == col
            else:
                cols[a.variable] = col
        for var, col in cols.items():
            mask = self._static.var_mask(*constraints[var])
            if mask is not None:
                keep &= mask[col]
        rel = Matches(cols, raw.begin, raw.end, raw.open, raw.ref, raw.group_ptr, raw.group_ids)
        return rel if keep.all() else rel.take(np.flatnonzero(keep))

    def _raw(self, fact_type: str, roles: tuple[str, ...], coalesce: bool | None = None) -> Matches:
        """Facts matching ``fact_type``, columns keyed by role, as maximal intervals for
        fluents (``coalesce`` None), always (True: ``act:maximal``) or never (False: events,
        thresholds). Cached per fact type, roles, coalescing and the tables that hold matching
        facts (derived facts come in new tables)."""
        static = self._static
        matchable = static.matchable(fact_type)
        relevant = tuple(
            i for i, tb in enumerate(self.tables) if not matchable.isdisjoint(tb.present)
        )
        key = (fact_type, roles, relevant, coalesce)
        if key in self._cache:
            return self._cache[key]
        parts: list[tuple[np.ndarray, ...]] = []
        n_types = 0
        any_defined = False
        any_input = False
        for table in (self.tables[i] for i in relevant):
            f = table.facts
            # the rows of every matching type, gathered once per run of types with the same
            # argument positions (in type order, as one gather per type would give them)
            runs: list[tuple[list[int], list[np.ndarray]]] = []
            for ti, (extra, pos, defined, is_input) in static.table_plans(
                fact_type, roles, f.types
            ):
                rows = table.rows(ti)
                if rows.size == 0:
                    continue
                n_types += 1
                any_defined |= defined
                # facts given as input need not be maximal (holds-in's are): merge them
                any_input |= is_input
                if extra:
                    keep = np.ones(rows.size, dtype=bool)
                    for p, k in extra:
                        keep &= self.is_a((k,))[f.args[rows, p]]
                    rows = rows[keep]
                if runs and runs[-1][0] == pos:
                    runs[-1][1].append(rows)
                else:
                    runs.append((pos, [rows]))
            for pos, chunks in runs:
                rows = chunks[0] if len(chunks) == 1 else np.concatenate(chunks)
                parts.append(
                    (
                        *(f.args[rows, p] for p in pos),
                        f.begin[rows],
                        f.end[rows],
                        f.open_end[rows],
                        f.fact_id[rows],
                    )
                )
        k = len(roles)
        if parts:
            cat = [np.concatenate([p[i] for p in parts]) for i in range(k + 4)]
        else:
            cat = [np.zeros(0, np.int64)] * (k + 2) + [np.zeros(0, bool), np.zeros(0, np.int64)]
        cols = {r: c.astype(np.int64, copy=False) for r, c in zip(roles, cat[:k], strict=True)}
        rel = Matches(cols, cat[k], cat[k + 1], cat[k + 2], cat[k + 3])
        if coalesce or (coalesce is None and (n_types > 1 or any_input) and not any_defined):
            rel = self._coalesce(rel)
        self._cache[key] = rel
        return rel

    def _coalesce(self, rel: Matches) -> Matches:
        """Maximal intervals per argument tuple: union of overlapping or meeting rows."""
        if len(rel) == 0:
            return rel
        key = dense_key([rel.cols[v] for v in sorted(rel.cols)], self.n)
        span = int(rel.end.max()) + 2
        key = (
            np.unique(key, return_inverse=True)[1].reshape(-1)
            if key.max() >= 2**62 // span
            else key
        )
        comp = key * span
        comp += rel.begin
        order = np.argsort(comp, kind="stable")
        b, e, o = rel.begin[order], rel.end[order], rel.open[order]
        ref = rel.ref[order]
        base = comp[order]
        base -= b  # key * span, sorted
        run_max = base + e
        np.maximum.accumulate(run_max, out=run_max)
        run_max -= base
        start = np.ones(b.shape, dtype=bool)
        start[1:] = (base[1:] != base[:-1]) | (b[1:] > run_max[:-1])
        run = np.cumsum(start) - 1
        first = np.flatnonzero(start)
        rb = b[first]
        re = np.maximum.reduceat(e, first)
        at_end = e == re[run]
        # open when some row reaching the run's end is open
        ro = np.zeros(first.shape, dtype=bool)
        ro[run[at_end & o]] = True
        cover = at_end & (b == rb[run])
        out_ref = np.full(first.shape, -1, dtype=np.int64)
        cover_idx = np.flatnonzero(cover)[::-1]
        out_ref[run[cover_idx]] = ref[cover_idx]  # the first covering row wins
        # unions that no single fact covers: grounded in all their rows
        uncovered = out_ref < 0
        members = np.flatnonzero(uncovered[run])
        counts = np.bincount(run[members], minlength=first.size)[uncovered]
        group_ptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        out_ref[uncovered] = -1 - np.arange(int(uncovered.sum()))
        picked = order[first]
        cols = {v: c[picked] for v, c in rel.cols.items()}
        return Matches(cols, rb, re, ro, out_ref, group_ptr, ref[members])


def _points(rel: Matches, time: np.ndarray, keep: np.ndarray) -> Matches:
    """The rows of ``rel`` selected by ``keep`` as one-frame intervals ``[time, time + 1)``
    (events), grounded in the same facts."""
    rows = np.flatnonzero(keep)
    t = time[rows].astype(np.int64)
    return Matches(
        {v: c[rows] for v, c in rel.cols.items()},
        t,
        t + 1,
        np.zeros(rows.size, dtype=bool),
        rel.ref[rows],
        rel.group_ptr,
        rel.group_ids,
    )


def joint_keys(
    lcols: list[np.ndarray], rcols: list[np.ndarray], n_entities: int
) -> tuple[np.ndarray, np.ndarray]:
    """Small non-negative int64 keys, in one key space for both sides, for tuples of entity
    columns (-1 allowed): equal tuples get equal keys. Mixed radix when it is small, else
    ranks (``np.unique``) of both sides together."""
    nl = lcols[0].shape[0] if lcols else 0
    nr = rcols[0].shape[0] if rcols else 0
    if not lcols:
        return np.zeros(nl, np.int64), np.zeros(nr, np.int64)
    base = n_entities + 1
    if base ** len(lcols) < 2**62:
        keys = []
        for cols in (lcols, rcols):
            key = np.zeros(cols[0].shape[0], np.int64)
            for c in cols:
                key = key * base + (c + 1)
            keys.append(key)
        if base ** len(lcols) < 2**31:
            return keys[0], keys[1]
        inv = np.unique(np.concatenate(keys), return_inverse=True)[1].reshape(-1)
    else:
        stacked = np.concatenate([np.stack(lcols, axis=1), np.stack(rcols, axis=1)])
        inv = np.unique(stacked, axis=0, return_inverse=True)[1].reshape(-1)
    inv = inv.astype(np.int64)
    return inv[:nl], inv[nl:]


def sorted_unique(x: np.ndarray) -> np.ndarray:
    """``np.unique(x)`` of a 1-D array, by one sort: numpy 2's ``np.unique`` hashes first,
    which took ~1.9 ms for the 12,000 fact ids a window of the benchmark stream needs, the
    sort ~0.13 ms.

    >>> sorted_unique(np.array([3, 1, 3, 2])).tolist()
    [1, 2, 3]
    """
    x = np.sort(x)
    if x.size > 1:
        x = x[np.concatenate(([True], x[1:] != x[:-1]))]
    return x


def dense_key(cols: list[np.ndarray], n_entities: int) -> np.ndarray:
    """As :func:`joint_keys`, for one side."""
    return joint_keys(cols, [c[:0] for c in cols], n_entities)[0]


# --------------------------------------------------------------------------------------------
# Joins
# --------------------------------------------------------------------------------------------


def expand_ranges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For ranges ``[lo[i], hi[i])``: (owner i, position) for every position in every range."""
    counts = np.maximum(hi - lo, 0)
    total = int(counts.sum())
    owner = np.repeat(np.arange(lo.shape[0]), counts)
    if total == 0:
        return owner, np.zeros(0, np.int64)
    starts = np.cumsum(counts) - counts
    pos = np.arange(total) - np.repeat(starts - lo, counts)
    return owner, pos


def _key_join(lkey: np.ndarray, rkey: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j) with ``lkey[i] == rkey[j]``, sorted by (i, j): the right side sorted by key
    once, each left row's range found with two ``searchsorted`` calls (O((n + m) log m +
    output))."""
    order = np.argsort(rkey, kind="stable")
    keys = rkey[order]
    lo = np.searchsorted(keys, lkey, side="left")
    hi = np.searchsorted(keys, lkey, side="right")
    owner, pos = expand_ranges(lo, hi)
    return owner, order[pos]


def join_condition(
    left: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    right: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    relations: frozenset[int] | None,
    max_gap: int | None = None,
    unbounded: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """The join step: pairs (ia, ib) of left and right rows with equal key and, if
    ``relations`` is given, ``rel(left interval, right interval)`` among them (Allen 1983).

    ``left`` and ``right`` are ``(key, begin, end, open)``; without ``relations`` only the keys
    are used (``begin``, ``end``, ``open`` may be None). With ``relations`` this is
    :func:`kg.grounding.time.allen_lists.allen_join` (output-sensitive, never all pairs of a
    key; a relation is taken only if it holds for every possible end of an open interval): a
    before/after bounded by ``max_gap``, or, with ``unbounded`` (or no ``max_gap``), by the
    whole data span. Returns the pairs sorted by (ia, ib).

    >>> from kg.grounding.time.allen import MEETS
    >>> k = np.zeros(2, dtype=np.int64)
    >>> closed = np.zeros(2, dtype=bool)
    >>> left = (k, np.array([0, 10]), np.array([5, 12]), closed)
    >>> right = (k, np.array([5, 11]), np.array([9, 20]), closed)
    >>> ia, ib = join_condition(left, right, frozenset({MEETS}))
    >>> ia.tolist(), ib.tolist()
    ([0], [0])
    """
    lkey, lb, le, lo = left
    rkey, rb, re, ro = right
    if lkey.size == 0 or rkey.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if relations is None:  # equi-join on the key only
        return _key_join(lkey, rkey)
    rels = set(relations)
    gap = None
    if rels & {BEFORE, AFTER}:
        span = int(max(le.max(), re.max()) - min(lb.min(), rb.min())) + 1
        gap = span if unbounded or max_gap is None else int(max_gap)
        if gap < 1:  # a gap of at least one frame is what before means
            rels -= {BEFORE, AFTER}
            gap = None
    pairs = allen_join(lkey, lb, le, rkey, rb, re, rels, open_a=lo, open_b=ro, max_gap_frames=gap)
    return pairs.ia, pairs.ib
