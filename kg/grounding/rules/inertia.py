"""Simple (inertial) fluents: initiation and termination rules, RTEC's semantics.

A simple fluent (``act:SimpleFluentDefinition``) holds from an initiation until a termination
(Kowalski & Sergot 1986; Artikis, Sergot & Paliouras 2015, whose RTEC semantics this is, see
``../shared/notes/peers.md``):

- an initiation at frame T (a rule's event happens at T and its ``act:holdsAt`` conditions hold
  at T, its ``act:notHoldsAt`` ones do not) starts the fluent at T + 1; a termination at T ends
  it at T + 1 (it still holds at T);
- each start is paired with the first end at or after it; starts while it holds are ignored;
  a start and an end at the same frame leave it not holding (the end wins);
- a start with no later end gives an open interval; a start at or after the end of the data
  is not reported (the fluent would hold only after the data);
- multi-valued (``act:valueVariable`` V): the fluent is keyed by its other role variables;
  initiating value V′ at T also ends every other value at T + 1 (RTEC's ``F = V``). A
  termination rule that does not bind V ends whatever value holds.

All rules of all definitions of one class are pooled (several definitions are alternatives).
The event points come from :func:`kg.grounding.rules.patterns.match_pattern`: each rule is a
pattern whose event is a one-frame interval lying within each ``act:holdsAt`` interval, minus
the ``act:notHoldsAt`` intervals (:func:`kg.grounding.rules.row_sets.subtract_excepts`).

The pairing is vectorised: the start and end events are sorted by (fluent instance, frame,
start before end); since an event sets the state whatever it was, the state after each event
is its kind, so an interval opens at a start whose previous event (of that instance) is an end
or none, and closes at the next end whose previous event is a start.

Each interval is grounded in the facts of the initiating event and its holdsAt conditions and,
when closed, of the terminating event.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from kg.grounding.facts import MAX_ARGS, NO_ARG
from kg.grounding.rules.definitions import EventRule, InteractionDefinition, TemporalConstraint
from kg.grounding.rules.matching import Matcher, dense_key, expand_ranges, joint_keys
from kg.grounding.rules.patterns import Rows, match_pattern
from kg.grounding.rules.row_sets import repeat_grounding, select_rows, subtract_excepts
from kg.grounding.time.allen import DURING, EQUALS, FINISHES, STARTS

__all__ = ["WITHIN", "simple_fluent_rows"]

#: Relations of an event's one-frame interval ``[t, t + 1)`` lying within an interval.
WITHIN = frozenset({STARTS, DURING, FINISHES, EQUALS})


def _rule_points(
    d: InteractionDefinition, rule: EventRule, matcher: Matcher, names: tuple[str, ...]
) -> Rows | None:
    """The frames at which ``rule`` fires, with the role variables it binds."""
    event = rule.event
    bound = {v for c in (event, *rule.holds) for v in c.variables}
    pattern = replace(
        d,
        kind="interaction",
        role_variables=tuple(v for v in d.role_variables if v in bound),
        roles=tuple(r for r, v in zip(d.roles, d.role_variables, strict=True) if v in bound),
        conditions=(event, *rule.holds),
        temporal=tuple(TemporalConstraint(event.name, h.name, WITHIN) for h in rule.holds),
        holds_throughout=(event.name,),
        begins_with=None,
        ends_with=None,
        ends_at_beginning_of=None,
        excepts=rule.holds_not,
        initiated=(),
        terminated=(),
    )
    rows = match_pattern(pattern, matcher, names)
    if rows is None:
        return None
    return subtract_excepts(rows, rule.holds_not, d.variables, matcher, names)


def _points(
    defs: Sequence[InteractionDefinition], which: str, matcher: Matcher, names
) -> tuple[list[Rows], list[str]]:
    out, iris = [], []
    for d in defs:
        for rule in getattr(d, which):
            rows = _rule_points(d, rule, matcher, names)
            if rows is not None and len(rows):
                out.append(rows)
                iris.append(d.iri)
    return out, iris


def _column(rows: Rows, var: str | None) -> np.ndarray:
    if var is None or var not in rows.cols:
        return np.full(len(rows), NO_ARG, np.int64)
    return rows.cols[var]


def simple_fluent_rows(
    defs: Sequence[InteractionDefinition],
    matcher: Matcher,
    names: tuple[str, ...],
    data_end: int,
    *,
    since: int | None = None,
    carried: Rows | None = None,
) -> tuple[Rows, list[str]] | None:
    """The maximal intervals of one simple fluent class (all its ``defs``), with the IRI of
    the definition whose initiation opened each; None when nothing initiates it.

    Windowed (``since``): events before ``since - 1`` are ignored (they affect only frames
    before ``since``, which are final), and each ``carried`` row — the class's rows that held
    at ``since - 1`` — is initiated again at its begin, grounded in itself."""
    d0 = defs[0]
    value = d0.value_variable
    keys = tuple(v for v in d0.role_variables if v != value)
    inits, init_iris = _points(defs, "initiated", matcher, names)
    terms, _ = _points(defs, "terminated", matcher, names)
    if since is not None:
        kept = [(_from(r, since - 1), iri) for r, iri in zip(inits, init_iris, strict=True)]
        kept = [(r, iri) for r, iri in kept if len(r)]
        inits, init_iris = [r for r, _ in kept], [iri for _, iri in kept]
        terms = [r for r in (_from(r, since - 1) for r in terms) if len(r)]
        if carried is not None and len(carried):
            cols = {v: carried.args[:, p] for p, v in enumerate(d0.role_variables)}
            inits.append(
                Rows(
                    cols,
                    carried.args,
                    carried.begin - 1,
                    carried.begin,
                    np.zeros(len(carried), bool),
                    carried.grounding,
                )
            )
            init_iris.append(d0.iri)
    if not inits:
        return None
    # one table of points: inits first, then terms
    tables = inits + terms
    kind_of_table = [0] * len(inits) + [1] * len(terms)
    t_table = np.concatenate([np.full(len(r), i, np.int64) for i, r in enumerate(tables)])
    t_row = np.concatenate([np.arange(len(r)) for r in tables])
    time = np.concatenate([r.begin + 1 for r in tables]).astype(np.int64)
    kind = np.concatenate(
        [np.full(len(r), k, np.int8) for r, k in zip(tables, kind_of_table, strict=True)]
    )
    val = np.concatenate([_column(r, value) for r in tables])
    key_cols = [np.concatenate([_column(r, v) for r in tables]) for v in keys]
    key = dense_key(key_cols, matcher.n) if keys else np.zeros(time.size, np.int64)
    is_init = kind == 0
    # fluent instances: (key, value) of the initiations
    base = matcher.n + 2
    instance = key[is_init] * base + (val[is_init] + 1)
    combo = np.unique(instance)
    g_of_init = np.searchsorted(combo, instance)
    g_key, g_val = combo // base, combo % base - 1
    ev_g, ev_t, ev_kind, ev_src = [], [], [], []
    init_idx = np.flatnonzero(is_init)
    ev_g.append(g_of_init)
    ev_t.append(time[init_idx])
    ev_kind.append(np.zeros(init_idx.size, np.int8))
    ev_src.append(init_idx)
    # ends: terminations of an instance (of any value when the rule leaves it unbound) …
    # A termination rule may also leave other role variables unbound ("disappear(Obj)" ends
    # leaving_object(P, Obj) for every P): it ends every instance that agrees on the key
    # variables it binds (RTEC: the fluent instance binds the rest). So terminations are
    # matched to instances on those variables, per set of them. (Before, the key had to match
    # whole, and such a rule was refused at load: docs/examples/leaving_object.ttl.)
    term_idx = np.flatnonzero(~is_init)
    if term_idx.size:
        first_init = init_idx[np.unique(g_of_init, return_index=True)[1]]  # one per instance
        bound = [tuple(j for j, v in enumerate(keys) if v in r.cols) for r in tables]
        term_bound = [bound[i] for i in t_table[term_idx].tolist()]
        for sig in dict.fromkeys(term_bound):
            sel = term_idx[np.array([b == sig for b in term_bound], dtype=bool)]
            if sig:
                lkey, rkey = joint_keys(
                    [key_cols[j][sel] for j in sig],
                    [key_cols[j][first_init] for j in sig],
                    matcher.n,
                )
            else:  # binds no key variable: ends every instance
                lkey, rkey = np.zeros(sel.size, np.int64), np.zeros(first_init.size, np.int64)
            order = np.argsort(rkey, kind="stable")
            lo = np.searchsorted(rkey[order], lkey, side="left")
            hi = np.searchsorted(rkey[order], lkey, side="right")
            owner, pos = expand_ranges(lo, hi)
            inst = order[pos]
            src = sel[owner]
            hit = (val[src] == NO_ARG) | (val[src] == g_val[inst]) | (value is None)
            ev_g.append(inst[hit])
            ev_t.append(time[src[hit]])
            ev_kind.append(np.ones(int(hit.sum()), np.int8))
            ev_src.append(src[hit])
    # … and initiations of another value of the same key
    if value is not None:
        order = np.argsort(g_key, kind="stable")
        lo = np.searchsorted(g_key[order], key[init_idx], side="left")
        hi = np.searchsorted(g_key[order], key[init_idx], side="right")
        owner, pos = expand_ranges(lo, hi)
        inst = order[pos]
        src = init_idx[owner]
        hit = g_val[inst] != val[src]
        ev_g.append(inst[hit])
        ev_t.append(time[src[hit]])
        ev_kind.append(np.ones(int(hit.sum()), np.int8))
        ev_src.append(src[hit])
    g = np.concatenate(ev_g)
    t = np.concatenate(ev_t)
    k = np.concatenate(ev_kind)
    src = np.concatenate(ev_src)
    order = np.lexsort((k, t, g))  # per instance, by frame, starts before ends
    g, t, k, src = g[order], t[order], k[order], src[order]
    first = np.ones(g.size, dtype=bool)
    first[1:] = g[1:] != g[:-1]
    prev = np.empty_like(k)
    prev[0] = 1
    prev[1:] = k[:-1]
    prev[first] = 1
    opens = np.flatnonzero((k == 0) & (prev == 1))
    closes = np.flatnonzero((k == 1) & (prev == 0))
    # the next close after each open, if it belongs to the same instance
    j = np.minimum(np.searchsorted(closes, opens), max(closes.size - 1, 0))
    close_at = closes[j] if closes.size else np.zeros(opens.size, np.int64)
    has_close = (closes.size > 0) & (close_at > opens) & (g[close_at] == g[opens])
    begin = t[opens]
    end = np.where(has_close, t[close_at], data_end)
    keep = np.where(has_close, end > begin, begin < data_end)
    opens, close_at, has_close = opens[keep], close_at[keep], has_close[keep]
    begin, end = begin[keep], end[keep]
    # arguments, in role order, from the initiation that opened each interval
    opener = src[opens]
    args = np.full((opens.size, MAX_ARGS), NO_ARG, np.int64)
    for p, v in enumerate(d0.role_variables):
        col = np.concatenate([_column(r, v) for r in tables])
        args[:, p] = col[opener]
    # grounding: the opener's edges and the closer's
    point_rows = [(t_table[opener], t_row[opener], np.arange(opens.size))]
    closed = np.flatnonzero(has_close)
    closer = src[close_at[closed]]
    point_rows.append((t_table[closer], t_row[closer], closed))
    g_row, g_src, g_cond = [], [], []
    for tab, row, out_row in point_rows:
        for i, r in enumerate(tables):
            sel = tab == i
            if not sel.any():
                continue
            nr, s, c = repeat_grounding(r.grounding, row[sel], len(r))
            g_row.append(out_row[sel][nr])
            g_src.append(s)
            g_cond.append(c)
    grounding = (
        np.concatenate(g_row) if g_row else np.zeros(0, np.int64),
        np.concatenate(g_src) if g_src else np.zeros(0, np.int64),
        np.concatenate(g_cond) if g_cond else np.zeros(0, np.int64),
    )
    iris = [init_iris[int(i)] for i in t_table[opener]]
    rows = Rows({}, args, begin, end, ~has_close, grounding)
    return rows, iris


def _from(rows: Rows, first: int) -> Rows:
    """The event points at or after frame ``first``."""
    keep = rows.begin >= first
    return rows if keep.all() else select_rows(rows, keep)
