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

from dataclasses import dataclass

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
    Variables,
    load_definitions,
    qname,
)
from kg.grounding.rules.matching import (
    Matcher,
    Matches,
    concat_facts,
    dense_key,
    join_condition,
    joint_keys,
)
from kg.grounding.time.allen_lists import allen_satisfied

__all__ = [
    "Argument",
    "Condition",
    "DefinitionError",
    "Evaluation",
    "InteractionDefinition",
    "PermissionDefinition",
    "RuleSet",
    "TemporalConstraint",
    "concat_facts",
    "describe",
    "evaluate",
    "load_definitions",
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

    def add(self, type_index: int, args, begin, end, open_, definition: str, grounding) -> Facts:
        """Add the rows not derived before; returns them as Facts (possibly empty)."""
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
        k_args = dense_key([a_all[:, c] for c in used], self.n_entities)
        b_all, e_all = b_all.astype(np.int64, copy=False), e_all.astype(np.int64, copy=False)
        span = int(e_all.max()) + 1
        k_time = (b_all * span + e_all) * 2 + o_all.astype(np.int64)
        t_max = int(k_time.max()) + 1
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
        self.def_iris.extend([definition] * n)
        return facts


def evaluate(rules: RuleSet, facts: Facts, entities: EntityTable) -> Evaluation:
    """Derive every occurrence of every definition in ``rules`` from ``facts``, to a fixpoint.

    Parameters
    ----------
    rules : RuleSet
        From :func:`load_definitions`.
    facts : Facts
        Fluent intervals (and any facts given as input); entity indices into ``entities``.
    entities : EntityTable
        Names, classes (for class constraints, by subclass closure) and part-of links.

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
    matcher = Matcher(rules, entities)
    matcher.add(facts)
    types = rules.defined_classes
    first_id = int(facts.fact_id.max()) + 1 if len(facts) else 0
    acc = _Accumulator(types, first_id, len(entities.names))
    names = tuple(dict.fromkeys(c.name for d in rules.definitions for c in d.conditions))
    iterations = 0
    for stratum, cyclic in zip(rules.strata, rules.cyclic, strict=True):
        while True:
            iterations += 1
            new = 0
            for d in stratum:
                out = _evaluate_one(d, matcher, names)
                if out is None:
                    continue
                args, begin, end, open_, grounding = out
                added = acc.add(types.index(d.defines), args, begin, end, open_, d.iri, grounding)
                if len(added):
                    matcher.add(added)
                    new += len(added)
            if not cyclic or new == 0:
                break
    derived = concat_facts(*acc.chunks) if acc.chunks else _empty_facts(types)
    derived = Facts(types, *_fields(derived, types))
    if acc.ground:
        g = [np.concatenate([x[i] for x in acc.ground]) for i in range(3)]
    else:
        g = [np.zeros(0, np.int64)] * 3
    return Evaluation(
        derived,
        Grounding(g[0], g[1], g[2].astype(np.int32), names),
        tuple(acc.def_iris),
        iterations,
    )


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


def _join_order(d: InteractionDefinition, rels: dict[str, Matches]) -> list[str]:
    linked: dict[str, set[str]] = {c.name: set() for c in d.conditions}
    for t in d.temporal:
        linked[t.first].add(t.second)
        linked[t.second].add(t.first)
    order = [min(rels, key=lambda n: (len(rels[n]), n))]
    while len(order) < len(rels):
        done = set(order)
        bound = {v for n in order for v in rels[n].cols}
        rest = [n for n in rels if n not in done]

        def rank(n: str, done=done, bound=bound) -> tuple:
            temporal = bool(linked[n] & done)
            shared = bool(set(rels[n].cols) & bound)
            return (not temporal, not shared, len(rels[n]), n)

        order.append(min(rest, key=rank))
    return order


def _evaluate_one(d: InteractionDefinition, matcher: Matcher, names: tuple[str, ...]):
    rels = {c.name: matcher.match(c, d.variables) for c in d.conditions}
    if any(len(r) == 0 for r in rels.values()):
        return None
    order = _join_order(d, rels)
    n_ent = matcher.n
    # the state: one row per partial match; per condition the row index into its relation
    first = order[0]
    # the variables' columns are gathered lazily: variable -> the condition it was first bound by
    src = dict.fromkeys(rels[first].cols, first)
    idx = {first: np.arange(len(rels[first]))}

    def col(v):
        return rels[src[v]].cols[v][idx[src[v]]]

    applied: set[int] = set()
    for name in order[1:]:
        rel = rels[name]
        shared = sorted(set(src) & set(rel.cols))
        if shared:
            lkey, rkey = joint_keys([col(v) for v in shared], [rel.cols[v] for v in shared], n_ent)
        else:
            lkey = np.zeros(next(iter(idx.values())).shape[0], np.int64)
            rkey = np.zeros(len(rel), np.int64)
        # one temporal constraint to an already joined condition drives the join
        drive = None
        for k, t in enumerate(d.temporal):
            other = t.first if t.second == name else t.second if t.first == name else None
            if other in idx:
                drive = (k, t, other)
                break
        if drive is None:
            ia, ib = join_condition((lkey, None, None, None), (rkey, None, None, None), None)
        else:
            k, t, other = drive
            o = rels[other]
            oi = idx[other]
            ia, ib = join_condition(
                (lkey, o.begin[oi], o.end[oi], o.open[oi]),
                (rkey, rel.begin, rel.end, rel.open),
                t.relations_from(other),
                t.max_gap_frames,
                t.unbounded,
            )
            applied.add(k)
        for v in rel.cols:
            src.setdefault(v, name)
        idx = {n: i[ia] for n, i in idx.items()}
        idx[name] = ib
        # the remaining constraints between joined conditions are filters
        keep = None
        for k, t in enumerate(d.temporal):
            if k in applied or t.first not in idx or t.second not in idx:
                continue
            a, b = rels[t.first], rels[t.second]
            ai, bi = idx[t.first], idx[t.second]
            ok = allen_satisfied(
                a.begin[ai],
                a.end[ai],
                a.open[ai],
                b.begin[bi],
                b.end[bi],
                b.open[bi],
                t.relations,
                None if t.unbounded else t.max_gap_frames,
            )
            keep = ok if keep is None else keep & ok
            applied.add(k)
        if keep is not None:
            idx = {n: i[keep] for n, i in idx.items()}
        if idx[name].size == 0:
            return None
    m = next(iter(idx.values())).shape[0]
    keep = np.ones(m, dtype=bool)
    cols = {v: col(v) for v in src}
    cols, keep = _apply_variable_constraints(d.variables, cols, keep, matcher)

    # the derived interval
    def iv(n):
        r, i = rels[n], idx[n]
        return r.begin[i], r.end[i], r.open[i]

    if d.holds_throughout:
        bs, es, os_ = zip(*(iv(n) for n in d.holds_throughout), strict=True)
        begin = np.max(np.stack(bs), axis=0)
        ends = np.stack(es)
        end = ends.min(axis=0)
        open_ = np.all(np.where(ends == end, np.stack(os_), True), axis=0)
    else:
        begin = iv(d.begins_with)[0]
        if d.ends_with is not None:
            _, end, open_ = iv(d.ends_with)
        else:
            end = iv(d.ends_at_beginning_of)[0]
            open_ = np.zeros(m, dtype=bool)
    keep &= end > begin
    if d.min_duration_frames:
        keep &= end - begin >= d.min_duration_frames
    rows = np.flatnonzero(keep)
    if rows.size == 0:
        return None
    args = np.full((rows.size, MAX_ARGS), NO_ARG, dtype=np.int64)
    for p, v in enumerate(d.role_variables):
        args[:, p] = cols[v][rows]
    g_rows, g_src, g_cond = [], [], []
    local = np.arange(rows.size)
    for c in d.conditions:
        r = rels[c.name]
        sub = r.take(idx[c.name][rows])
        lr, src = sub.sources(local)
        g_rows.append(lr)
        g_src.append(src)
        g_cond.append(np.full(lr.shape, names.index(c.name), np.int64))
    grounding = (np.concatenate(g_rows), np.concatenate(g_src), np.concatenate(g_cond))
    return args, begin[rows], end[rows], open_[rows], grounding


def _apply_variable_constraints(variables: Variables, cols, keep, matcher: Matcher):
    """Bind wholes from parts (nearest ancestor meeting the whole's class constraints), then
    check part-of, class and distinctness constraints. Returns (cols, keep)."""
    anc = matcher.ancestors
    pending = [(p, w) for p, w in variables.part_of]
    progress = True
    while pending and progress:
        progress = False
        for p, w in list(pending):
            if p not in cols:
                continue
            cand = anc[np.maximum(cols[p], 0)]
            cand = np.where((cols[p] >= 0)[:, None], cand, -1)
            if w in cols:
                keep &= (cand == cols[w][:, None]).any(axis=1)
            else:
                mask = matcher.var_mask(variables, w)
                ok = cand >= 0
                if mask is not None:
                    ok &= mask[cand]
                pick = np.argmax(ok, axis=1)
                cols[w] = np.where(ok.any(axis=1), cand[np.arange(cand.shape[0]), pick], -1)
                keep &= cols[w] >= 0
            pending.remove((p, w))
            progress = True
    for var in variables.constrained():
        mask = matcher.var_mask(variables, var)
        if var in cols and mask is not None:
            keep &= mask[cols[var]]
    for a, b in variables.distinct:
        keep &= cols[a] != cols[b]
    return cols, keep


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
