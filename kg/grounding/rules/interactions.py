"""Declarative interactions: definitions read from ontology data, evaluated to a fixpoint.

Interactions are *defined in data*: each ``act:InteractionDefinition`` node (shipped in
``ontology/activities.ttl``, or in any Turtle file given to :func:`load_definitions`) names
conditions (fluents or other interactions, each with a name for its interval), binds variables
to their arguments by role, constrains the variables (class, part-of, distinct) and the
intervals (Allen 1983 relations), and says how the occurrence's own interval is formed. The
contract is ``docs/interactions.md``. Example, the paper's reach_for (Suchan & Bhatt 2017)::

    occurs_in(reach_for(P, O), D) :- holds_in(approaching(hand(P), O), Di),
        holds_in(touches(hand(P), O), Dj), meets(Di, Dj), starts(Di, D), finishes(Dj, D).

is the node ``act:ReachForDefinition`` with conditions "approach" (``qs:Approaching``) and
"touch" (``qs:Touches``), the constraint ``approach qs:Meets touch``, ``act:beginsWith
"approach"`` and ``act:endsWith "touch"``.

Semantics (time is frames, intervals half-open ``[begin, end)``, so ``meets`` is exact; the
convention of :mod:`kg.base.intervals`):

- A fact of type T matches a condition on class C when T is in the subclass closure of C
  (``rdfs:subClassOf``, ``owl:equivalentClass``, members of ``owl:unionOf`` and
  ``owl:disjointUnionOf``). A class defined as an intersection of a class B with
  ``someValuesFrom`` restrictions on ``qs:subject``/``qs:object``/``qs:reference`` (as
  ``qs:Touches`` ≡ ``qs:Contact`` ⊓ ∃subject.BodyPart ⊓ ∃object.PhysicalObject) also matches
  facts of B's closure whose arguments are of the restricted classes.
- A fluent condition ranges over *maximal* intervals (the paper's holds_in): when facts of
  several matching types (e.g. ``ec`` and ``po`` runs under ``qs:Contact``) hold for the same
  arguments, their union is taken per argument tuple, grounded in the facts it is made of.
  Conditions on interaction classes range over occurrences as they are.
- Open facts (``open_end``, still holding when the data ended) have an unknown end >= the
  observed one; an Allen constraint is taken to hold only if it holds for every possible end,
  so online and batch evaluation agree once the stream closes.
- Definitions are evaluated in dependency order (strongly connected components of "uses a
  class another definition derives"); a cyclic component is iterated until no new occurrence
  appears (fixpoint). At load time a cycle is accepted only if every definition on it strictly
  extends time, else it is rejected as "cyclic without progress", naming the cycle.

This module evaluates; the definitions are compiled by :mod:`kg.grounding.rules.definitions` and
the conditions matched and joined (vectorised: numpy sorting and ``searchsorted``) by
:mod:`kg.grounding.rules.matching`.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from kg.grounding.facts import MAX_ARGS, NO_ARG, EntityTable, Facts, Grounding
from kg.grounding.rules.definitions import (
    Argument,
    Condition,
    DefinitionError,
    InteractionDefinition,
    PermissionDefinition,
    RuleSet,
    TemporalConstraint,
    load_definitions,
    qname,
)
from kg.grounding.rules.inertia import simple_fluent_rows
from kg.grounding.rules.matching import Matcher, concat_facts, dense_key, sorted_unique
from kg.grounding.rules.patterns import Rows, match_pattern
from kg.grounding.rules.quantities import QuantitySeries
from kg.grounding.rules.row_sets import (
    SHARES_TIME,
    drop_short,
    merge_rows,
    select_rows,
    subtract_excepts,
)

__all__ = [
    "CONTINUES",
    "Argument",
    "Condition",
    "DefinitionError",
    "Evaluation",
    "InteractionDefinition",
    "PermissionDefinition",
    "RuleSet",
    "TemporalConstraint",
    "concat_facts",
    "condition_names",
    "describe",
    "evaluate",
    "frames_at_least",
    "frames_at_most",
    "load_definitions",
    "resolve",
]


# --------------------------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Evaluation:
    """The result of :func:`evaluate`.

    ``derived``: the derived occurrences (type = the defined class IRI, ``args`` in the
    definition's role order, interval, ``open_end``), with fact ids after those of the input;
    ``grounding``: edges derived fact → each fact matched by a condition, labelled by
    condition name; ``definition_of``: per derived row, the IRI of the definition that derived
    it; ``iterations``: passes over cyclic components.
    """

    derived: Facts
    grounding: Grounding
    definition_of: tuple[str, ...]
    iterations: int
    #: the threshold runs of quantity conditions, as facts (grounding may point at them)
    measured: Facts | None = None
    #: what the evaluation used: rate, data end, per definition the durations and gaps in
    #: frames (and the seconds they came from), the quantity thresholds
    parameters: Mapping[str, object] = field(default_factory=dict)
    #: with ``keep_after``: ids of the facts (inputs and derived) grounding what is still needed
    needed: np.ndarray | None = None

    def of_type(self, class_iri: str) -> np.ndarray:
        """Row indices of the derived facts of this class, in (begin, end) order."""
        if class_iri not in self.derived.types:
            return np.zeros(0, np.int64)
        rows = np.flatnonzero(self.derived.type == self.derived.types.index(class_iri))
        return rows[np.lexsort((self.derived.end[rows], self.derived.begin[rows]))]


class _Accumulator:
    """Derived rows, deduplicated per (type, args, begin, end, open)."""

    def __init__(self, types: tuple[str, ...], first_id: int, n_entities: int) -> None:
        self.types = types
        self.n_entities = n_entities
        self.next_id = first_id
        self.chunks: list[Facts] = []
        self.def_iris: list[str] = []
        self.ground: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.seen: dict[int, tuple[np.ndarray, ...]] = {}

    def add(self, type_index: int, args, begin, end, open_, definition, grounding) -> Facts:
        """Add the rows not derived before; returns them as Facts (possibly empty).
        ``definition``: the IRI of the definition that derived them, or one per row."""
        n_new = begin.shape[0]
        old = self.seen.get(type_index)
        if old is None:
            n_old = 0
            a_all, b_all, e_all, o_all = args, begin, end, open_
        else:
            n_old = old[1].shape[0]
            a_all, b_all, e_all, o_all = (
                np.concatenate([x, y]) for x, y in zip(old, (args, begin, end, open_), strict=True)
            )
        # first occurrence of every distinct row (old rows come first; the sort is stable)
        used = np.flatnonzero((a_all != NO_ARG).any(axis=0)).tolist() if n_old + n_new else []
        b_all, e_all = b_all.astype(np.int64, copy=False), e_all.astype(np.int64, copy=False)
        span = int(e_all.max()) + 1
        k_time = (b_all * span + e_all) * 2 + o_all.astype(np.int64)
        t_max = int(k_time.max()) + 1
        # the arguments' key: any with equal keys for equal tuples will do (the first row of
        # each is the same); mixed radix when it fits one sort key with the time, which
        # spares ranking them (~80 µs for the four arguments of a put-down), else ranks
        cols = [a_all[:, c] for c in used]
        k_args = _mixed_radix(cols, self.n_entities, (2**62) // t_max)
        if k_args is None:
            k_args = dense_key(cols, self.n_entities)
        if int(k_args.max()) < (2**62) // t_max:  # one sort key
            k_one = k_args * t_max + k_time
            order = np.argsort(k_one, kind="stable")
            k_sorted = k_one[order]
            first_of_run = np.ones(order.size, dtype=bool)
            np.not_equal(k_sorted[1:], k_sorted[:-1], out=first_of_run[1:])
        else:
            order = np.lexsort((k_time, k_args))
            first_of_run = np.ones(order.size, dtype=bool)
            first_of_run[1:] = (k_args[order][1:] != k_args[order][:-1]) | (
                k_time[order][1:] != k_time[order][:-1]
            )
        first = order[first_of_run]
        fresh = np.sort(first[first >= n_old]) - n_old
        new_rows = (args[fresh], begin[fresh], end[fresh], open_[fresh])
        self.seen[type_index] = (
            new_rows
            if old is None
            else tuple(np.concatenate([x, y]) for x, y in zip(old, new_rows, strict=True))
        )
        n = fresh.size
        ids = np.arange(self.next_id, self.next_id + n, dtype=np.int64)
        self.next_id += n
        facts = Facts(self.types, np.full(n, type_index, np.int32), *new_rows, ids)
        g_row, g_src, g_cond = grounding
        new_id = np.full(n_new, -1, np.int64)
        new_id[fresh] = ids
        keep = new_id[g_row] >= 0
        self.ground.append((new_id[g_row[keep]], g_src[keep], g_cond[keep]))
        self.chunks.append(facts)
        if isinstance(definition, str):
            self.def_iris.extend([definition] * n)
        else:
            self.def_iris.extend(definition[i] for i in fresh.tolist())
        return facts


def _mixed_radix(cols: list[np.ndarray], n_entities: int, below: int) -> np.ndarray | None:
    """Tuples of entity columns (-1 allowed) as mixed-radix int64 keys, if every key is
    below ``below`` (else None): equal keys for equal tuples, in the tuples' order."""
    base = n_entities + 1
    if base ** len(cols) > below:
        return None
    key = np.zeros(cols[0].shape[0] if cols else 0, np.int64)
    for c in cols:
        key = key * base + (c + 1)
    return key


def evaluate(
    rules: RuleSet,
    facts: Facts,
    entities: EntityTable,
    *,
    quantities: Sequence[QuantitySeries] = (),
    rate_hz: float | None = None,
    n_frames: int | None = None,
    since: int | None = None,
    carried: Facts | None = None,
    keep_after: int | None = None,
) -> Evaluation:
    """Derive every occurrence of every definition in ``rules`` from ``facts``, to a fixpoint.

    Parameters
    ----------
    rules : RuleSet
        From :func:`load_definitions`.
    facts : Facts
        Fluent intervals (and any facts given as input); entity indices into ``entities``.
    entities : EntityTable
        Names, classes (for class constraints, by subclass closure) and part-of links.
    quantities : sequence of QuantitySeries
        Measured series for quantity conditions (``act:quantity``, per-definition thresholds).
    rate_hz : float, optional
        Frames per second, to convert durations and gaps given in seconds; required when a
        definition uses seconds.
    n_frames : int, optional
        The end of the data (open facts and open simple fluents end there); default: the
        largest end of ``facts``.
    since, carried : optional
        Windowed evaluation (the incremental engine, :mod:`kg.grounding.rules.incremental`):
        the rows of fluent classes (simple, statically determined, and interactions with
        ``act:except``) are computed from frame ``since`` on, events before ``since - 1`` are
        ignored, and ``carried`` — the rows of those classes that held at frame ``since - 1``
        in the previous window — continue them (a carried row is joined to what holds from
        ``since`` on, and a carried simple fluent is initiated at its begin). Everything before
        ``since`` is taken as final.
    keep_after : int, optional
        Report in ``Evaluation.needed`` the ids of the facts that ground a candidate row
        (before negation) or a derived row ending at or after this frame, or open: what a
        window must keep.

    Returns
    -------
    Evaluation
        Derived facts and their grounding (Suchan & Bhatt 2017: "why do you say so?").

    Example
    -------
    A right hand approaches a cup for 10 frames, then touches it (RCC-8 ``ec``, code 1) for 20:
    the shipped definitions derive reach_for over both and grasping (a touch of at least 15
    frames) over the touch.

    >>> import numpy as np
    >>> from kg.base.vocab import ACT, QS
    >>> from kg.grounding.time.holds_in import holds_in
    >>> ents = EntityTable(("p", "h", "cup"), (str(QS.Person), str(ACT.RightHand),
    ...     str(ACT.Cup)), np.array([-1, 0, -1]))
    >>> approach = holds_in([[1]] * 10 + [[0]] * 30, {str(QS.Approaching): {1}}, [[1, 2]])
    >>> touch = holds_in([[0]] * 10 + [[1]] * 20 + [[0]] * 10,
    ...     {str(QS.ExternallyConnectedTo): {1}}, [[1, 2]], first_fact_id=1)
    >>> result = evaluate(load_definitions(), concat_facts(approach, touch), ents)
    >>> for line in describe(result, ents):
    ...     print(line)
    act:ReachFor(p, h, cup) [0, 30): approach ← #0; touch ← #1
    act:Grasping(p, h, cup) [10, 30): touch ← #1
    """
    if len(facts) and facts.args.max(initial=-1) >= len(entities.names):
        raise ValueError("evaluate: facts refer to entity indices beyond the entity table")
    resolved, parameters = _resolved(rules, rate_hz)
    data_end = int(n_frames) if n_frames is not None else int(facts.end.max(initial=0))
    parameters["n_frames"] = data_end
    matcher = Matcher(rules, entities, quantities)
    matcher.add(facts)
    types = _defined_classes(rules)
    first_id = int(facts.fact_id.max()) + 1 if len(facts) else 0
    if carried is not None and len(carried):  # derived ids must not collide with carried ones
        first_id = max(first_id, int(carried.fact_id.max()) + 1)
    acc = _Accumulator(types, first_id, len(entities.names))
    names = _condition_names(rules)
    iterations = 0
    needed: list[np.ndarray] = []
    carried_rows = _carried_rows(carried, types, names) if carried is not None else {}

    def note_needed(rows: Rows) -> None:
        if keep_after is not None and len(rows):
            live = rows.open | (rows.end >= keep_after)
            needed.append(rows.grounding[1][live[rows.grounding[0]]])

    def windowed(cls: str, rows: Rows | None) -> Rows | None:
        """From ``since`` on, joined to the carried rows of ``cls``."""
        if since is None:
            return rows
        parts = []
        if rows is not None and len(rows):
            live = rows.open | (rows.end > since)
            rows = select_rows(rows, live)
            rows.begin = np.maximum(rows.begin, since)
            parts.append(rows)
        if cls in carried_rows:  # its part before ``since`` is final; the rest is recomputed
            before = select_rows(carried_rows[cls], carried_rows[cls].begin < since)
            before.end = np.full(len(before), since, np.int64)
            before.open = np.zeros(len(before), dtype=bool)
            parts.append(before)
        return merge_rows(parts, len(entities.names)) if parts else None

    def add(cls: str, rows: Rows, iris) -> int:
        if len(rows) == 0:
            return 0
        added = acc.add(
            types.index(cls), rows.args, rows.begin, rows.end, rows.open, iris, rows.grounding
        )
        if len(added):
            matcher.add(added)
        return len(added)

    for stratum, cyclic in zip(rules.strata, rules.cyclic, strict=True):
        while True:
            iterations += 1
            new = 0
            fluents: dict[str, list[tuple[InteractionDefinition, Rows]]] = {}
            simple: dict[str, list[InteractionDefinition]] = {}
            for d in (resolved[x.iri] for x in stratum):
                if d.kind == "simple":
                    simple.setdefault(d.defines, []).append(d)
                    continue
                rows = match_pattern(d, matcher, names)
                if rows is None:
                    if d.defines in carried_rows and (d.is_fluent or d.excepts):
                        fluents.setdefault(d.defines, [])
                    continue
                note_needed(rows)
                rows = subtract_excepts(rows, d.excepts, d.variables, matcher, names)
                if d.is_fluent or d.excepts:  # maximal per argument tuple
                    fluents.setdefault(d.defines, []).append((d, rows))
                    continue
                new += add(d.defines, drop_short(rows, d.min_duration_frames), d.iri)
            for cls, parts in fluents.items():
                merged = merge_rows([r for _, r in parts], len(entities.names)) if parts else None
                merged = windowed(cls, merged)
                if merged is None:
                    continue
                defs = [resolved[x.iri] for x in rules.definitions_of(cls)]
                shortest = max(d.min_duration_frames for d in defs)
                new += add(cls, drop_short(merged, shortest), defs[0].iri)
            for cls, defs in simple.items():
                out = simple_fluent_rows(
                    defs, matcher, names, data_end, since=since, carried=carried_rows.get(cls)
                )
                if out is not None:
                    rows, iris = out
                    shortest = max(d.min_duration_frames for d in defs)
                    keep = rows.open | (rows.end - rows.begin >= max(shortest, 1))
                    iris = [i for i, k in zip(iris, keep, strict=True) if k]
                    new += add(cls, drop_short(rows, shortest), iris)
            if not cyclic or new == 0:
                break
    derived = concat_facts(*acc.chunks) if acc.chunks else _empty_facts(types)
    derived = Facts(types, *_fields(derived, types))
    if acc.ground:
        g = [np.concatenate([x[i] for x in acc.ground]) for i in range(3)]
    else:
        g = [np.zeros(0, np.int64)] * 3
    measured = concat_facts(*matcher.measured) if matcher.measured else None
    if keep_after is not None:
        live = derived.open_end | (derived.end >= keep_after)
        # every edge's derived row is in ``derived``, numbered from ``first_id`` on
        g_live = live[g[0] - first_id]
        needed.append(g[1][g_live])
    return Evaluation(
        derived,
        Grounding(g[0], g[1], g[2].astype(np.int32), names),
        tuple(acc.def_iris),
        iterations,
        measured,
        parameters,
        sorted_unique(np.concatenate(needed)) if keep_after is not None and needed else None,
    )


#: The grounding label of a row's link to the row it continues from the previous window.
CONTINUES = "(continues)"

#: Per rule set (by identity, with a weak reference to check it): what :func:`evaluate`
#: derives from the rule set alone, computed once (the incremental engine evaluates once per
#: window; :func:`resolve` alone took ~0.2 ms a window of the benchmark stream).
_PER_RULES: dict[int, tuple[weakref.ref, dict]] = {}


def _per_rules(rules: RuleSet) -> dict:
    """The cache of ``rules`` (a rule set is frozen but not hashable; the entry is dropped
    when it is collected)."""
    hit = _PER_RULES.get(id(rules))
    if hit is not None and hit[0]() is rules:
        return hit[1]
    cache: dict = {}
    key = id(rules)

    def drop(_ref) -> None:
        entry = _PER_RULES.get(key)
        if entry is not None and entry[1] is cache:
            del _PER_RULES[key]

    _PER_RULES[key] = (weakref.ref(rules, drop), cache)
    return cache


def _resolved(rules: RuleSet, rate_hz: float | None):
    """:func:`resolve`, cached per rule set and rate; the parameters are a fresh copy (the
    caller owns them)."""
    cache = _per_rules(rules)
    key = ("resolve", rate_hz)
    if key not in cache:
        cache[key] = resolve(rules, rate_hz)
    resolved, parameters = cache[key]
    return resolved, _copy_dicts(parameters)


def _copy_dicts(x):
    return {k: _copy_dicts(v) for k, v in x.items()} if isinstance(x, dict) else x


def _defined_classes(rules: RuleSet) -> tuple[str, ...]:
    cache = _per_rules(rules)
    if "defined" not in cache:
        cache["defined"] = rules.defined_classes
    return cache["defined"]


def _condition_names(rules: RuleSet) -> tuple[str, ...]:
    cache = _per_rules(rules)
    if "names" not in cache:
        cache["names"] = condition_names(rules)
    return cache["names"]


def _carried_rows(carried: Facts, types: tuple[str, ...], names) -> dict[str, Rows]:
    """The carried facts per class, as rows grounded in themselves (label CONTINUES)."""
    out = {}
    label = names.index(CONTINUES)
    for ti, cls in enumerate(carried.types):
        rows = np.flatnonzero(carried.type == ti)
        if rows.size == 0 or cls not in types:
            continue
        n = rows.size
        out[cls] = Rows(
            {},
            carried.args[rows],
            carried.begin[rows].astype(np.int64),
            carried.end[rows].astype(np.int64),
            carried.open_end[rows].copy(),
            (np.arange(n), carried.fact_id[rows], np.full(n, label, np.int64)),
        )
    return out


def condition_names(rules: RuleSet) -> tuple[str, ...]:
    """Every condition name of the rule set (positive, negated, events), numbered in the
    grounding of an :class:`Evaluation`."""
    return (
        *dict.fromkeys(c.name for d in rules.definitions for c in (*d.conditions, *d.excepts)),
        CONTINUES,
    )


def frames_at_least(seconds: float, rate_hz: float) -> int:
    """The least whole number of frames lasting at least ``seconds`` (``ceil``; a tolerance
    of 1e-9 frame keeps 0.5 s at 30 Hz 15 frames, not 16).

    >>> frames_at_least(0.5, 25), frames_at_least(0.5, 30)
    (13, 15)
    """
    return math.ceil(seconds * rate_hz - 1e-9)


def frames_at_most(seconds: float, rate_hz: float) -> int:
    """The most whole frames within ``seconds`` (``floor``, same tolerance).

    >>> frames_at_most(3, 25), frames_at_most(0.1, 30)
    (75, 3)
    """
    return math.floor(seconds * rate_hz + 1e-9)


def resolve(
    rules: RuleSet, rate_hz: float | None
) -> tuple[dict[str, InteractionDefinition], dict[str, object]]:
    """Each definition ready to evaluate: durations and gaps in seconds converted to frames at
    ``rate_hz``, a fluent definition's conditions constrained to share time pairwise (so the
    join is driven by time, not a product per key); and the parameters used.

    Raises
    ------
    ValueError
        If a definition gives seconds and ``rate_hz`` is None or not positive.
    """
    if rate_hz is not None and not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a positive number of frames per second, got {rate_hz}")
    out: dict[str, InteractionDefinition] = {}
    used: dict[str, object] = {"rate_hz": rate_hz}
    per_definition: dict[str, dict[str, object]] = {}

    def need_rate(d: InteractionDefinition, what: str) -> float:
        if rate_hz is None:
            raise ValueError(
                f"{d.source}: definition <{d.iri}> gives {what} in seconds; evaluating it needs "
                "the frame rate (rate_hz, the recording's frames per second)"
            )
        return rate_hz

    for d in rules.definitions:
        record: dict[str, object] = {}
        if d.min_duration_seconds is not None:
            frames = frames_at_least(d.min_duration_seconds, need_rate(d, "a minimum duration"))
            record["minDurationSeconds"] = d.min_duration_seconds
            d = replace(d, min_duration_frames=frames)
        if d.min_duration_frames:
            record["minDurationFrames"] = d.min_duration_frames
        temporal = []
        for t in d.temporal:
            if t.max_gap_seconds is not None:
                frames = frames_at_most(t.max_gap_seconds, need_rate(d, "a gap"))
                record[f"maxGapSeconds {t.first}-{t.second}"] = t.max_gap_seconds
                t = replace(t, max_gap_frames=frames)
            if t.max_gap_frames is not None:
                record[f"maxGapFrames {t.first}-{t.second}"] = t.max_gap_frames
            temporal.append(t)
        if d.kind == "fluent":
            names = [c.name for c in d.conditions]
            temporal += [
                TemporalConstraint(a, b, SHARES_TIME)
                for i, a in enumerate(names)
                for b in names[i + 1 :]
            ]
        for c in (*d.conditions, *d.excepts):
            if c.quantity is not None:
                record[f"threshold {c.name}"] = {
                    "quantity": c.quantity,
                    "atLeast": c.at_least,
                    "atMost": c.at_most,
                    "unit": c.unit,
                }
        out[d.iri] = replace(d, temporal=tuple(temporal))
        if record:
            per_definition[d.iri] = record
    used["definitions"] = per_definition
    return out, used


def _fields(f: Facts, types: tuple[str, ...]):
    remap = np.array([types.index(t) for t in f.types], dtype=np.int32)
    t = remap[f.type] if len(f) else np.zeros(0, np.int32)
    return t, f.args, f.begin, f.end, f.open_end, f.fact_id


def _empty_facts(types: tuple[str, ...]) -> Facts:
    return Facts(
        types,
        np.zeros(0, np.int32),
        np.zeros((0, MAX_ARGS), np.int64),
        np.zeros(0, np.int64),
        np.zeros(0, np.int64),
        np.zeros(0, bool),
        np.zeros(0, np.int64),
    )


def describe(
    evaluation: Evaluation, entities: EntityTable, inputs: Facts | None = None
) -> list[str]:
    """Human-readable lines, one per derived occurrence in time order, with its grounding
    (``reach_for(person1, hand1, bread) [10, 25): approach ← #3 [10, 20), touch ← #7 …``)."""
    d, g = evaluation.derived, evaluation.grounding
    tables = [d] + ([inputs] if inputs is not None else [])
    where = {}
    for f in tables:
        for i, fid in enumerate(f.fact_id.tolist()):
            where[fid] = (f, i)
    lines = []
    order = np.lexsort((d.end, d.begin))
    for i in order.tolist():
        args = ", ".join(entities.names[a] for a in d.args[i] if a >= 0)
        name = qname(d.types[d.type[i]])
        end = f"{int(d.end[i])}{'…' if d.open_end[i] else ''}"
        parts = []
        for e in np.flatnonzero(g.derived == d.fact_id[i]).tolist():
            src = int(g.source[e])
            label = g.condition_names[g.condition[e]]
            if src in where:
                f, j = where[src]
                parts.append(
                    f"{label} ← #{src} {qname(f.types[f.type[j]])} [{f.begin[j]}, {f.end[j]})"
                )
            else:
                parts.append(f"{label} ← #{src}")
        lines.append(f"{name}({args}) [{int(d.begin[i])}, {end}): " + "; ".join(parts))
    return lines
