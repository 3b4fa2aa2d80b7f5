"""Matching one definition: its conditions joined on shared variables and Allen constraints.

:func:`match_pattern` is the core of every kind of definition (docs/rule-language.md): an
Allen pattern's occurrences, a fluent definition's pointwise conjunction (its conditions
pairwise sharing time, added as constraints by the evaluation), and the event points of a
simple fluent's rules (the event, as a one-frame interval, within each ``act:holdsAt``
interval). The join starts from the smallest condition and adds, at each step, the condition
that has an Allen constraint to what is joined (else one sharing a variable), driving the join
by that constraint with :func:`kg.grounding.rules.matching.join_condition` and checking the
other constraints on the joined rows with
:func:`kg.grounding.time.allen_lists.allen_satisfied` (exact for open ends). Variable
constraints (class, part of, distinct, same, precedes, same class) are applied last by
:func:`apply_variable_constraints`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kg.grounding.facts import MAX_ARGS, NO_ARG
from kg.grounding.rules.definitions import InteractionDefinition, Variables
from kg.grounding.rules.matching import Matcher, Matches, join_condition, joint_keys
from kg.grounding.time.allen_lists import allen_satisfied

__all__ = ["Rows", "apply_variable_constraints", "join_order", "match_pattern"]


@dataclass
class Rows:
    """Candidate derived rows of one definition.

    ``cols``: every variable's entity column; ``args``: (n, MAX_ARGS) in role order;
    ``begin``, ``end``, ``open``: the derived interval; ``grounding``: (row, source fact id,
    condition name index) edges.
    """

    cols: dict[str, np.ndarray]
    args: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    open: np.ndarray
    grounding: tuple[np.ndarray, np.ndarray, np.ndarray]

    def __len__(self) -> int:
        return int(self.begin.shape[0])


def join_order(d: InteractionDefinition, rels: dict[str, Matches]) -> list[str]:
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


def match_pattern(
    d: InteractionDefinition, matcher: Matcher, names: tuple[str, ...]
) -> Rows | None:
    """The candidate rows of one definition: every match of its conditions that meets its
    Allen and variable constraints, with the derived interval formed as the definition says
    (before any ``act:except`` and minimum duration, which :mod:`kg.grounding.rules.row_sets`
    applies). None when nothing matches. ``names`` numbers the condition names in the
    grounding."""
    rels: dict[str, Matches] = {}
    empty = False
    try:
        for c in d.conditions:
            # once a condition has no match nothing does; the quantity conditions are still
            # matched (their threshold runs are reported, a missing series is an error)
            if not empty or c.quantity is not None:
                rels[c.name] = matcher.match(c, d.variables)
                empty |= len(rels[c.name]) == 0
    except ValueError as err:  # a quantity's series missing or in another unit
        raise ValueError(f"{d.source}: definition <{d.iri}>: {err}") from None
    if empty:
        return None
    order = join_order(d, rels)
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
    cols, keep = apply_variable_constraints(d.variables, cols, keep, matcher)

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
    rows = np.flatnonzero(keep)
    if rows.size == 0:
        return None
    args = np.full((rows.size, MAX_ARGS), NO_ARG, dtype=np.int64)
    for p, v in enumerate(d.role_variables):
        args[:, p] = cols[v][rows]
    g_rows, g_src, g_cond = [], [], []
    for c in d.conditions:
        lr, src = rels[c.name].sources(idx[c.name][rows])
        g_rows.append(lr)
        g_src.append(src)
        g_cond.append(np.full(lr.shape, names.index(c.name), np.int64))
    grounding = (np.concatenate(g_rows), np.concatenate(g_src), np.concatenate(g_cond))
    return Rows(
        {v: c[rows] for v, c in cols.items()},
        args,
        begin[rows],
        end[rows],
        open_[rows],
        grounding,
    )


def apply_variable_constraints(variables: Variables, cols, keep, matcher: Matcher):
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
    for a, b in variables.same:
        keep &= cols[a] == cols[b]
    if variables.precedes:
        rank = matcher.name_rank()
        for a, b in variables.precedes:
            keep &= rank[cols[a]] < rank[cols[b]]
    if variables.same_class:
        classes = matcher.class_index()
        for a, b in variables.same_class:
            keep &= classes[cols[a]] == classes[cols[b]]
    return cols, keep
