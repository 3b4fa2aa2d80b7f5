"""Robot control permissions, ``poss_at``, from declarative definitions (Suchan & Bhatt 2017).

The paper's navigation example: a robot plans room1 → corridor2 → room2. It may execute
``enter(corridor2)`` at time T if no person is in the corridor at T, or if every person in it is
passing through in the same direction as the robot's planned path.

Both parts are data in ``ontology/activities.ttl``:

- ``act:EnterCorridorPermission`` (an ``act:PermissionDefinition``): for each corridor C the
  action ``act:Enter`` is blocked by ``qs:ProperPart(Q, C)`` for a person Q (Q is inside C),
  unless ``act:PassingInPlannedDirection(Q, C, ·)``.
- ``act:PassingInPlannedDirectionDefinition`` (an interaction definition deriving a fluent):
  the plan passes from A through C into N (an ``act:PlannedPassage`` fact), Q came into C from
  A (``ProperPart(Q, A)`` meets, or is at most 30 frames before, ``ProperPart(Q, C)``) and Q is
  approaching N (``qs:Approaching(Q, N)``); it holds in the common part of those intervals. So
  "same direction" is: entered from the side the robot comes from and heading for the structure
  the robot heads for. It only uses what has been observed up to T, so a robot can decide
  online.

The plan is data too: an :class:`RobotPlan` (read from an ``act:RobotPlan`` individual with
ordered ``act:RouteStep``s by :func:`read_plan`) becomes ``act:PlannedPassage`` facts
(:func:`plan_facts`), one per inner step of the route, holding over the plan's time span.

Semantics of a permission definition, per binding of its role variables (here C): the action is
blocked during ``⋃_Q (interval(blockedBy) − ⋃ interval(unless with the same Q, C))`` and possible
at every other frame of the span. The answer for a time T names its reason: the blocking
persons and facts; or that every person inside was excused, with the excusing facts; or that
the structure was empty.

Interval arithmetic is by elementary segments: the bounds of all relevant intervals split the
span, and coverage of each segment is found with ``searchsorted`` (linear merges over sorted
lists; Allen 1983 for the relations). The blocked set is computed a second time with
:mod:`kg.grounding.time.interval_algebra` and the two must agree (checked whenever the unless
conditions share the same variables with each blocking condition).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import rdflib
from rdflib import URIRef

from kg.base.intervals import close_gaps
from kg.base.vocab import ACT
from kg.grounding.facts import MAX_ARGS, NO_ARG, EntityTable, Facts
from kg.grounding.rules.definitions import PermissionDefinition, RuleSet, load_definitions, qname
from kg.grounding.rules.interactions import Evaluation, evaluate
from kg.grounding.rules.matching import Matcher, concat_facts, joint_keys
from kg.grounding.time.interval_algebra import IntervalLists, difference, normalise, union_all

__all__ = [
    "BLOCKED",
    "EMPTY",
    "EXCUSED",
    "ActionPermission",
    "PermissionAnswer",
    "PermissionResult",
    "RobotPlan",
    "Segment",
    "evaluate_permissions",
    "plan_facts",
    "poss_at",
    "read_plan",
]

#: The kinds of :class:`Segment`: nothing blocks, every blocking fact is excused, blocked.
EMPTY, EXCUSED, BLOCKED = "empty", "excused", "blocked"


@dataclass(frozen=True)
class RobotPlan:
    """A robot's navigation plan: the route as entity names, in order (room1, corridor2, …)."""

    route: tuple[str, ...]
    robot: str | None = None
    iri: str | None = None


def read_plan(graph: rdflib.Graph, plan: str, name_of: Callable[[str], str] = str) -> RobotPlan:
    """Read an ``act:RobotPlan`` individual: its ``act:hasRouteStep`` nodes ordered by
    ``act:stepIndex``, each with an ``act:stepStructure``; ``name_of`` maps a structure IRI to
    its entity name (default: the IRI itself)."""
    node = URIRef(plan)
    steps = []
    for step in graph.objects(node, ACT.hasRouteStep):
        index = graph.value(step, ACT.stepIndex)
        structure = graph.value(step, ACT.stepStructure)
        if index is None or structure is None:
            raise ValueError(
                f"plan <{plan}>: a route step lacks act:stepIndex or act:stepStructure"
            )
        steps.append((int(index.toPython()), name_of(str(structure))))
    steps.sort()
    if [i for i, _ in steps] != list(range(len(steps))):
        raise ValueError(
            f"plan <{plan}>: step indices must be 0 … n-1, got {[i for i, _ in steps]}"
        )
    robot = graph.value(node, ACT.planOf)
    return RobotPlan(
        tuple(s for _, s in steps), name_of(str(robot)) if robot is not None else None, plan
    )


def plan_facts(
    plan: RobotPlan, entities: EntityTable, begin: int, end: int, *, first_id: int = 0
) -> Facts:
    """``act:PlannedPassage(via, previous, next)`` facts for each inner step of the route,
    holding over ``[begin, end)``; fact ids from ``first_id``."""
    idx = [entities.index(s) for s in plan.route]
    triples = [(idx[i], idx[i - 1], idx[i + 1]) for i in range(1, len(idx) - 1)]
    n = len(triples)
    args = np.full((n, MAX_ARGS), NO_ARG, dtype=np.int64)
    if n:
        args[:, :3] = np.array(triples, dtype=np.int64)
    return Facts(
        (str(ACT.PlannedPassage),),
        np.zeros(n, np.int32),
        args,
        np.full(n, begin, np.int64),
        np.full(n, end, np.int64),
        np.zeros(n, bool),
        np.arange(first_id, first_id + n, dtype=np.int64),
    )


@dataclass(frozen=True)
class Segment:
    """A maximal stretch ``[begin, end)`` with one status and one reason.

    ``kind`` is ``"empty"`` (nothing blocks: permitted), ``"excused"`` (every blocking fact is
    excused: permitted) or ``"blocked"``. ``blocking``: fact ids of the blocking facts holding
    then (for "blocked" the unexcused ones); ``excusing``: fact ids of the excusing facts;
    ``who``: entity indices of the non-role variables of the blocking facts (the persons).
    """

    begin: int
    end: int
    kind: str
    blocking: tuple[int, ...]
    excusing: tuple[int, ...]
    who: tuple[int, ...]

    @property
    def permitted(self) -> bool:
        return self.kind != BLOCKED


@dataclass(frozen=True)
class PermissionAnswer:
    """``poss_at(action(binding), t)`` with its reason."""

    action: str
    binding: tuple[str, ...]
    time: int
    permitted: bool
    kind: str
    reason: str
    persons: tuple[str, ...]
    blocking_facts: tuple[int, ...]
    excusing_facts: tuple[int, ...]


@dataclass(frozen=True)
class ActionPermission:
    """The permission of one action binding (e.g. enter(corridor2)) over the span.

    ``permitted`` / ``blocked``: ``(k, 2)`` arrays of maximal half-open frame intervals;
    ``segments``: the reasons, in time order, covering the span.
    """

    definition: PermissionDefinition
    binding: tuple[int, ...]
    binding_names: tuple[str, ...]
    span: tuple[int, int]
    permitted: np.ndarray
    blocked: np.ndarray
    segments: tuple[Segment, ...]
    describe_fact: Callable[[int], str]
    entity_names: tuple[str, ...]

    def at(self, t: int) -> PermissionAnswer:
        """The answer and its reason at frame ``t``."""
        lo, hi = self.span
        if not lo <= t < hi:
            raise ValueError(f"frame {t} is outside the span [{lo}, {hi})")
        starts = np.array([s.begin for s in self.segments])
        seg = self.segments[int(np.searchsorted(starts, t, side="right")) - 1]
        names = self.binding_names
        persons = tuple(self._names(seg.who))
        action = f"{qname(self.definition.defines)}({', '.join(names)})"
        place = ", ".join(names)
        if seg.kind == EMPTY:
            reason = f"permitted: {place} is empty (no blocking fact holds at frame {t})"
        elif seg.kind == EXCUSED:
            why = "; ".join(self.describe_fact(f) for f in seg.excusing)
            reason = (
                f"permitted: every person in {place} ({', '.join(persons)}) is excused at frame "
                f"{t}: {why}"
            )
        else:
            why = "; ".join(self.describe_fact(f) for f in seg.blocking)
            reason = (
                f"blocked: {', '.join(persons)} in {place} at frame {t} and not excused "
                f"(not passing in the planned direction): {why}"
            )
        return PermissionAnswer(
            action, names, t, seg.permitted, seg.kind, reason, persons, seg.blocking, seg.excusing
        )

    def _names(self, who):
        return [self.entity_names[i] for i in who]


@dataclass(frozen=True)
class PermissionResult:
    """All action bindings of all permission definitions."""

    items: tuple[ActionPermission, ...]

    def get(self, action: str, *binding: str) -> ActionPermission:
        for item in self.items:
            if item.definition.defines == action and item.binding_names == binding:
                return item
        raise KeyError(f"no permission for {qname(action)}({', '.join(binding)})")

    def poss_at(self, action: str, binding: tuple[str, ...] | str, t: int) -> PermissionAnswer:
        binding = (binding,) if isinstance(binding, str) else tuple(binding)
        return self.get(action, *binding).at(t)


def _merge(intervals: np.ndarray) -> np.ndarray:
    """Maximal intervals of sorted, disjoint-or-adjacent segments ``(k, 2)``: adjacent ones
    joined (linear)."""
    one = np.zeros(intervals.shape[0], dtype=np.int64)  # all segments are of one series
    _, begin, end = close_gaps(one, intervals[:, 0], intervals[:, 1], 0)
    return np.column_stack([begin, end]).reshape(-1, 2)


def _blocked_set(pieces) -> np.ndarray:
    """``⋃_k (blocked_k − ⋃ unless_k)`` with ``interval_algebra``; ``pieces`` is a list of
    (blocked key, begin, end, unless key, begin, end) clipped to the span. Returns ``(k, 2)``
    intervals."""
    parts = []
    for bk, bb, be, uk, ub, ue in pieces:
        blocked = normalise(bk, bb, be)
        excused = normalise(uk, ub, ue)
        left = difference(blocked, excused)
        parts.append(IntervalLists(np.zeros(len(left), np.int64), left.begin, left.end))
    if not parts:
        return np.zeros((0, 2), np.int64)
    merged = union_all([normalise(p.key, p.begin, p.end) for p in parts])
    return np.column_stack([merged.begin, merged.end]).astype(np.int64).reshape(-1, 2)


def evaluate_permissions(
    rules: RuleSet,
    facts: Facts,
    entities: EntityTable,
    evaluation: Evaluation | None = None,
    span: tuple[int, int] | None = None,
) -> PermissionResult:
    """Evaluate every permission definition of ``rules``.

    Parameters
    ----------
    facts : Facts
        The input facts (including plan facts), and ``evaluation`` the interactions derived
        from them (computed here if None).
    span : (begin, end), optional
        The frames asked about; defaults to the span of ``facts``.
    """
    if evaluation is None:
        evaluation = evaluate(rules, facts, entities)
    if span is None:
        span = (int(facts.begin.min()), int(facts.end.max())) if len(facts) else (0, 0)
    matcher = Matcher(rules, entities)
    matcher.add(facts)
    matcher.add(evaluation.derived)
    tables = (facts, evaluation.derived)

    def describe_fact(fid: int) -> str:
        for f in tables:
            hit = np.flatnonzero(f.fact_id == fid)
            if hit.size:
                i = int(hit[0])
                args = ", ".join(entities.names[a] for a in f.args[i] if a >= 0)
                end = f"{int(f.end[i])}{'…' if f.open_end[i] else ''}"
                return f"{qname(f.types[f.type[i]])}({args}) [{int(f.begin[i])}, {end}) #{fid}"
        return f"#{fid}"

    items = []
    for p in rules.permissions:
        items.extend(_evaluate_permission(p, matcher, entities, span, describe_fact))
    return PermissionResult(tuple(items))


def _evaluate_permission(p, matcher: Matcher, entities, span, describe_fact):
    lo, hi = span
    blocked = [(c, matcher.match(c, p.variables)) for c in p.blocked_by]
    unless = [(c, matcher.match(c, p.variables)) for c in p.unless]
    # candidate bindings of the role variables: entities of their class, else those seen
    role_vals = []
    for v in p.role_variables:
        mask = matcher.var_mask(p.variables, v)
        if mask is not None:
            role_vals.append(np.flatnonzero(mask[:-1]))
        else:
            seen = [r.cols[v] for _, r in blocked if v in r.cols]
            role_vals.append(np.unique(np.concatenate(seen)) if seen else np.zeros(0, np.int64))
    grids = np.meshgrid(*role_vals, indexing="ij") if role_vals else []
    bindings = np.stack([g.reshape(-1) for g in grids], axis=1) if grids else np.zeros((1, 0), int)
    out = []
    for binding in bindings.tolist():
        bind = dict(zip(p.role_variables, binding, strict=True))
        out.append(_one_binding(p, bind, blocked, unless, entities, (lo, hi), describe_fact))
    return out


def _select(rel, bind: dict[str, int]) -> np.ndarray:
    keep = np.ones(len(rel), dtype=bool)
    for v, val in bind.items():
        if v in rel.cols:
            keep &= rel.cols[v] == val
    return np.flatnonzero(keep)


def _one_binding(p, bind, blocked, unless, entities, span, describe_fact) -> ActionPermission:
    lo, hi = span
    b_parts, u_parts = [], []
    for ci, (c, rel) in enumerate(blocked):
        rows = _select(rel, bind)
        b_parts.append((ci, c, rel, rows))
    for ui, (c, rel) in enumerate(unless):
        rows = _select(rel, bind)
        u_parts.append((ui, c, rel, rows))
    bounds = [np.array([lo, hi])]
    for _, _, rel, rows in (*b_parts, *u_parts):
        bounds.append(np.clip(rel.begin[rows], lo, hi))
        bounds.append(np.clip(rel.end[rows], lo, hi))
    bounds = np.unique(np.concatenate(bounds))
    n_seg = bounds.size - 1

    def cover(rel, rows):
        """(segment, row) pairs: the row's interval covers the segment."""
        s0 = np.searchsorted(bounds, np.clip(rel.begin[rows], lo, hi), side="left")
        s1 = np.searchsorted(bounds, np.clip(rel.end[rows], lo, hi), side="left")
        owner = np.repeat(np.arange(rows.size), np.maximum(s1 - s0, 0))
        seg = np.arange(owner.size) - np.repeat(np.cumsum(s1 - s0) - (s1 - s0) - s0, s1 - s0)
        return seg.astype(np.int64), rows[owner]

    seg_block = [[] for _ in range(n_seg)]
    seg_unblocked = [[] for _ in range(n_seg)]
    seg_excuse = [[] for _ in range(n_seg)]
    seg_who = [[] for _ in range(n_seg)]
    pieces = []
    for _, c, rel, rows in b_parts:
        seg, row = cover(rel, rows)
        if seg.size == 0:
            continue
        excused = np.zeros(seg.size, dtype=bool)
        others = [v for v in c.variables if v not in bind]
        who = rel.cols[others[0]][row] if others else np.full(seg.size, -1)
        for _, uc, urel, urows in u_parts:
            shared = sorted((set(c.variables) & set(uc.variables)) - set(bind))
            useg, urow = cover(urel, urows)
            if useg.size == 0:
                continue
            lk, rk = joint_keys(
                [rel.cols[v][row] for v in shared],
                [urel.cols[v][urow] for v in shared],
                len(entities.names),
            )
            n = max(int(lk.max(initial=0)), int(rk.max(initial=0))) + 1
            lcode, rcode = seg * n + lk, useg * n + rk
            hit = np.isin(lcode, rcode)
            excused |= hit
            order = np.argsort(rcode, kind="stable")
            for i in np.flatnonzero(hit).tolist():  # reasons only; per segment and person
                a = np.searchsorted(rcode[order], lcode[i], side="left")
                b = np.searchsorted(rcode[order], lcode[i], side="right")
                seg_excuse[seg[i]].extend(
                    int(x) for x in _fact_ids(urel, urow[order[a:b]]).tolist()
                )
        ids = _fact_ids(rel, row)
        for s, fid, w, ex in zip(
            seg.tolist(), ids.tolist(), who.tolist(), excused.tolist(), strict=True
        ):
            seg_block[s].append(fid)
            seg_who[s].append(w)
            if not ex:
                seg_unblocked[s].append((fid, w))
    segments = []
    for s in range(n_seg):
        if seg_unblocked[s]:
            kind = BLOCKED
            blocking = tuple(sorted({f for f, _ in seg_unblocked[s]}))
            who = tuple(sorted({w for _, w in seg_unblocked[s] if w >= 0}))
        elif seg_block[s]:
            kind = EXCUSED
            blocking = tuple(sorted(set(seg_block[s])))
            who = tuple(sorted({w for w in seg_who[s] if w >= 0}))
        else:
            kind, blocking, who = EMPTY, (), ()
        excusing = tuple(sorted(set(seg_excuse[s])))
        seg = Segment(int(bounds[s]), int(bounds[s + 1]), kind, blocking, excusing, who)
        if segments and (
            segments[-1].kind,
            segments[-1].blocking,
            segments[-1].excusing,
            segments[-1].who,
        ) == (kind, blocking, excusing, who):
            prev = segments.pop()
            seg = Segment(prev.begin, seg.end, kind, blocking, excusing, who)
        segments.append(seg)
    iv = np.array([[s.begin, s.end] for s in segments], dtype=np.int64).reshape(-1, 2)
    ok = np.array([s.permitted for s in segments], dtype=bool)
    for _, c, rel, rows in b_parts:  # the same sets, by interval algebra
        free = set(c.variables) - set(bind)
        shared_sets = {frozenset(free & set(uc.variables)) for _, uc, _, _ in u_parts}
        if len(shared_sets) > 1:
            pieces = None  # unless conditions on different variables: no cross-check
            break
        shared = sorted(shared_sets.pop()) if shared_sets else []
        u_cols = [
            np.concatenate([urel.cols[v][urows] for _, _, urel, urows in u_parts]) for v in shared
        ]
        u_b = [urel.begin[urows] for _, _, urel, urows in u_parts] or [np.zeros(0, np.int64)]
        u_e = [urel.end[urows] for _, _, urel, urows in u_parts] or [np.zeros(0, np.int64)]
        u_n = sum(urows.size for _, _, _, urows in u_parts)
        if shared:
            bk, uk = joint_keys([rel.cols[v][rows] for v in shared], u_cols, len(entities.names))
        else:
            bk, uk = np.zeros(rows.size, np.int64), np.zeros(u_n, np.int64)
        clip = np.clip
        pieces.append(
            (
                bk, clip(rel.begin[rows], lo, hi), clip(rel.end[rows], lo, hi),
                uk, clip(np.concatenate(u_b), lo, hi), clip(np.concatenate(u_e), lo, hi),
            )
        )  # fmt: skip
    checked = _blocked_set(pieces) if pieces is not None else None
    if checked is not None and checked.tolist() != _merge(iv[~ok]).tolist():
        raise AssertionError(  # the reasons (segments) and the interval algebra must agree
            f"poss_at: blocked set {checked.tolist()} != {_merge(iv[~ok]).tolist()}"
        )
    binding = tuple(bind[v] for v in p.role_variables)
    result = ActionPermission(
        p,
        binding,
        tuple(entities.names[i] for i in binding),
        (lo, hi),
        _merge(iv[ok]),
        _merge(iv[~ok]),
        tuple(segments),
        describe_fact,
        entities.names,
    )
    return result


def _fact_ids(rel, rows: np.ndarray) -> np.ndarray:
    """The fact ids behind relation rows (all members of a union without one covering fact)."""
    pos, ids = rel.sources(rows)
    first = np.full(rows.size, -1, np.int64)
    first[pos[::-1]] = ids[::-1]
    return first


def poss_at(
    facts: Facts,
    entities: EntityTable,
    plan: RobotPlan,
    *,
    rules: RuleSet | None = None,
    span: tuple[int, int] | None = None,
    **evaluate_options,
) -> tuple[PermissionResult, Evaluation, Facts]:
    """Everything at once: plan facts, interactions, permissions.

    Returns ``(permissions, evaluation, facts with the plan facts)``; ask
    ``permissions.poss_at(str(ACT.Enter), "corridor2", t)``. ``evaluate_options`` go to
    :func:`kg.grounding.rules.interactions.evaluate` (``quantities``, ``rate_hz``,
    ``n_frames``).
    """
    rules = rules if rules is not None else load_definitions()
    if span is None:
        span = (int(facts.begin.min()), int(facts.end.max())) if len(facts) else (0, 0)
    first_id = int(facts.fact_id.max()) + 1 if len(facts) else 0
    with_plan = concat_facts(facts, plan_facts(plan, entities, *span, first_id=first_id))
    evaluation = evaluate(rules, with_plan, entities, **evaluate_options)
    return evaluate_permissions(rules, with_plan, entities, evaluation, span), evaluation, with_plan
