"""Set operations on candidate rows: negation (``act:except``), maximal merging, minimum
duration — each keeping the grounding of what it produces.

- :func:`subtract_excepts`: each row's interval minus the union of the except conditions'
  intervals that match its variables (shared variables equal; the others existential):
  RTEC's ``relative_complement_all`` (Artikis et al. 2015), one keyed list per row, by
  :func:`kg.grounding.time.interval_algebra.difference`. A row that is cut becomes several
  rows, one per maximal piece; a piece keeps the row's grounding and is also grounded in the
  except facts that bound it (that end where it begins or begin where it ends).
- :func:`merge_rows`: maximal intervals per argument tuple (``union_all``), for fluent
  classes (several definitions of one class are a disjunction); a merged interval is grounded
  in everything its rows were.
- :func:`drop_short`: the minimum duration, applied to closed rows (an open one's length is
  unknown, so it is kept, as holds-in keeps open intervals).

Open ends follow :mod:`kg.base.intervals`: ``open`` rows have an unknown true end at least
``end``; in the keyed lists they are ``OPEN``.
"""

from __future__ import annotations

import numpy as np

from kg.base.intervals import OPEN
from kg.grounding.rules.definitions import Condition, Variables
from kg.grounding.rules.matching import Matcher, dense_key, join_condition, joint_keys
from kg.grounding.rules.patterns import Rows
from kg.grounding.time.allen import AFTER, BEFORE, MEETS, MET_BY
from kg.grounding.time.allen import CALCULUS as ALLEN
from kg.grounding.time.interval_algebra import IntervalLists, difference, normalise

__all__ = [
    "SHARES_TIME",
    "drop_short",
    "merge_rows",
    "repeat_grounding",
    "select_rows",
    "subtract_excepts",
]

#: The Allen relations under which two intervals share at least one frame.
SHARES_TIME = frozenset(range(len(ALLEN.relations))) - {BEFORE, AFTER, MEETS, MET_BY}


def _with_open(end: np.ndarray, open_: np.ndarray) -> np.ndarray:
    return np.where(open_, OPEN, end).astype(np.int64)


def _csr(owner: np.ndarray, n: int) -> np.ndarray:
    """Row pointers of the items grouped by ``owner`` (sorted)."""
    return np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=n))]).astype(np.int64)


def repeat_grounding(grounding, row_of_new: np.ndarray, n_old: int):
    """The grounding edges of each old row, once for each new row made from it."""
    g_row, g_src, g_cond = grounding
    order = np.argsort(g_row, kind="stable")
    ptr = _csr(g_row[order], n_old)
    counts = ptr[row_of_new + 1] - ptr[row_of_new]
    new_row = np.repeat(np.arange(row_of_new.size), counts)
    starts = np.repeat(ptr[row_of_new], counts)
    offset = np.arange(new_row.size) - np.repeat(np.cumsum(counts) - counts, counts)
    pick = order[starts + offset]
    return new_row, g_src[pick], g_cond[pick]


def subtract_excepts(
    rows: Rows,
    excepts: tuple[Condition, ...],
    variables: Variables,
    matcher: Matcher,
    names: tuple[str, ...],
) -> Rows:
    """``rows`` minus their except conditions (see the module docstring)."""
    n = len(rows)
    if n == 0 or not excepts:
        return rows
    end = _with_open(rows.end, rows.open)
    pr, pb, pe, p_src_ptr, p_src, p_cond = [], [], [], [], [], []
    for c in excepts:
        m = matcher.match(c, variables)
        if len(m) == 0:
            continue
        shared = [v for v in c.variables if v in rows.cols]
        if shared:
            lkey, rkey = joint_keys(
                [rows.cols[v] for v in shared], [m.cols[v] for v in shared], matcher.n
            )
        else:
            lkey, rkey = np.zeros(n, np.int64), np.zeros(len(m), np.int64)
        ia, ib = join_condition(
            (lkey, rows.begin, rows.end, rows.open), (rkey, m.begin, m.end, m.open), SHARES_TIME
        )
        if ia.size == 0:
            continue
        pos, src = m.sources(ib)
        pr.append(ia)
        pb.append(m.begin[ib])
        pe.append(_with_open(m.end[ib], m.open[ib]))
        order = np.argsort(pos, kind="stable")
        p_src_ptr.append(_csr(pos[order], ia.size))
        p_src.append(src[order])
        p_cond.append(names.index(c.name))
    if not pr:
        return rows
    row = np.concatenate(pr)
    cut = normalise(row, np.concatenate(pb), np.concatenate(pe))
    whole = IntervalLists(np.arange(n, dtype=np.int64), rows.begin.astype(np.int64), end)
    pieces = difference(whole, cut, check=False)
    kr, kb, ke = pieces.key, pieces.begin, pieces.end
    g_row, g_src, g_cond = repeat_grounding(rows.grounding, kr, n)
    # the except facts that bound a piece: they end where it begins or begin where it ends
    bounds_row, bounds_src, bounds_cond = [], [], []
    for ia, eb, ee, ptr, src, cond in zip(pr, pb, pe, p_src_ptr, p_src, p_cond, strict=True):
        order = np.argsort(ia, kind="stable")
        lo = np.searchsorted(ia[order], kr, side="left")
        hi = np.searchsorted(ia[order], kr, side="right")
        counts = hi - lo
        piece = np.repeat(np.arange(kr.size), counts)
        offset = np.arange(piece.size) - np.repeat(np.cumsum(counts) - counts, counts)
        pair = order[np.repeat(lo, counts) + offset]
        hit = (ee[pair] == kb[piece]) | (eb[pair] == ke[piece])
        piece, pair = piece[hit], pair[hit]
        n_src = ptr[pair + 1] - ptr[pair]
        bounds_row.append(np.repeat(piece, n_src))
        start = np.repeat(ptr[pair], n_src)
        off = np.arange(int(n_src.sum())) - np.repeat(np.cumsum(n_src) - n_src, n_src)
        bounds_src.append(src[start + off])
        bounds_cond.append(np.full(int(n_src.sum()), cond, np.int64))
    grounding = (
        np.concatenate([g_row, *bounds_row]),
        np.concatenate([g_src, *bounds_src]),
        np.concatenate([g_cond, *bounds_cond]),
    )
    is_open = ke == OPEN
    return Rows(
        {v: c[kr] for v, c in rows.cols.items()},
        rows.args[kr],
        kb,
        np.where(is_open, rows.end[kr], ke),
        is_open,
        grounding,
    )


def merge_rows(parts: list[Rows], n_entities: int) -> Rows:
    """Maximal intervals per argument tuple over all ``parts`` (union), grounded in every row
    merged into them. ``cols`` of the result holds only the role arguments' columns."""
    args = np.concatenate([p.args for p in parts])
    begin = np.concatenate([p.begin for p in parts]).astype(np.int64)
    end_obs = np.concatenate([p.end for p in parts]).astype(np.int64)
    open_ = np.concatenate([p.open for p in parts])
    offsets = np.cumsum([0] + [len(p) for p in parts])
    g = [
        np.concatenate([p.grounding[0] + off for p, off in zip(parts, offsets, strict=False)]),
        np.concatenate([p.grounding[1] for p in parts]),
        np.concatenate([p.grounding[2] for p in parts]),
    ]
    used = [c for c in range(args.shape[1]) if (args[:, c] >= 0).any()]
    key = (
        dense_key([args[:, c] for c in used], n_entities)
        if used
        else np.zeros(len(begin), np.int64)
    )
    merged = normalise(key, begin, _with_open(end_obs, open_))
    # the merged interval each row lies in: the last one of its key beginning at or before it
    span = int(begin.max()) + 1 if begin.size else 1
    mk = merged.key * span + merged.begin
    owner = np.searchsorted(mk, key * span + begin, side="right") - 1
    first_row = np.zeros(len(merged), np.int64)
    rev = np.arange(len(begin))[::-1]
    first_row[owner[rev]] = rev  # the first row of each merged interval (for its arguments)
    is_open = merged.end == OPEN
    obs_end = np.zeros(len(merged), np.int64)
    np.maximum.at(obs_end, owner, end_obs)
    edges = np.stack([owner[g[0]], g[1], g[2]], axis=1)
    edges = np.unique(edges, axis=0) if edges.size else edges.reshape(0, 3)
    return Rows(
        {},
        args[first_row],
        merged.begin,
        np.where(is_open, obs_end, merged.end),
        is_open,
        (edges[:, 0], edges[:, 1], edges[:, 2]),
    )


def drop_short(rows: Rows, min_frames: int) -> Rows:
    """The rows at least ``min_frames`` long, and the open ones that hold within the data.

    An open row can be empty, ``[n, n)``: an open row minus an except closed at the data end
    ``n`` leaves a piece that holds only from ``n`` on. It is kept until here, so that a union
    (:func:`merge_rows`) joins it to an interval ending at ``n`` (which is then open), and is
    dropped here, as a simple fluent starting at the data end is not reported. (Without this,
    it came out as a derived fact ``[n, n)``: tests/test_rule_examples.py, the fluent property
    test.)"""
    if len(rows) == 0:
        return rows
    keep = np.where(rows.open, rows.end > rows.begin, rows.end - rows.begin >= min_frames)
    return rows if keep.all() else select_rows(rows, keep)


def select_rows(rows: Rows, keep: np.ndarray) -> Rows:
    """The rows where ``keep`` is true, with their grounding renumbered (new arrays: the
    caller may change the result's columns)."""
    new_index = np.cumsum(keep) - 1
    g_row, g_src, g_cond = rows.grounding
    k = keep[g_row]
    return Rows(
        {v: c[keep] for v, c in rows.cols.items()},
        rows.args[keep],
        rows.begin[keep],
        rows.end[keep],
        rows.open[keep],
        (new_index[g_row[k]], g_src[k], g_cond[k]),
    )
