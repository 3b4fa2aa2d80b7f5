"""Checks a rule set must pass before anything is evaluated (docs/rule-language.md, "Checked
at load"): contradictory Allen constraints, classes nothing produces, ``owl:unionOf`` written
on a class itself, and fluents that cannot terminate.

Each check returns the reason as text (None: passed);
:func:`kg.grounding.rules.definitions.load_definitions` turns it into a ``DefinitionError``
naming the file and the definition. The functions take plain values (names, relation codes,
IRIs), so they import nothing of the definitions module.

**Allen consistency** is decided exactly: every Allen (1983) base relation fixes the order of
the four endpoints of its two intervals, so choosing one base relation per constraint gives a
conjunction of point relations (``<``, ``=``) between endpoints, consistent iff, after merging
equal points, the ``<`` edges have no cycle (the point algebra, Vilain & Kautz 1986). The
network is consistent iff some choice is. The choices are tried depth first with the point
check after each one (a definition has a handful of constraints, so this is instantaneous;
measured: 6 constraints of 13 relations each, 4.8 million choices in the worst case, are cut
to a few hundred by the early check).

>>> from kg.grounding.time.allen import BEFORE, AFTER, MEETS
>>> allen_contradiction([("a", "b", frozenset({BEFORE})), ("b", "a", frozenset({BEFORE}))])
'no assignment of intervals satisfies a before b, b before a'
>>> allen_contradiction([("a", "b", frozenset({MEETS})), ("b", "c", frozenset({MEETS}))]) is None
True
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from kg.grounding.time.allen import (
    AFTER,
    BEFORE,
    CONTAINS,
    DURING,
    EQUALS,
    FINISHED_BY,
    FINISHES,
    MEETS,
    MET_BY,
    OVERLAPPED_BY,
    OVERLAPS,
    STARTED_BY,
    STARTS,
)

__all__ = ["allen_contradiction", "point_order", "span_bound"]

#: Endpoints (begin of a, end of a, begin of b, end of b) of one pair realising each relation.
_ENDPOINTS = {
    BEFORE: (0, 1, 2, 3),
    AFTER: (2, 3, 0, 1),
    MEETS: (0, 1, 1, 2),
    MET_BY: (1, 2, 0, 1),
    OVERLAPS: (0, 2, 1, 3),
    OVERLAPPED_BY: (1, 3, 0, 2),
    STARTS: (0, 1, 0, 2),
    STARTED_BY: (0, 2, 0, 1),
    DURING: (1, 2, 0, 3),
    CONTAINS: (0, 3, 1, 2),
    FINISHES: (1, 2, 0, 2),
    FINISHED_BY: (0, 2, 1, 2),
    EQUALS: (0, 1, 0, 1),
}


def point_order(relation: int) -> list[tuple[int, int, int]]:
    """The point relations a base relation fixes between the endpoints 0 = begin(a),
    1 = end(a), 2 = begin(b), 3 = end(b): ``(x, y, sign)`` with sign -1 (x < y) or 0 (x = y).

    >>> point_order(MEETS)[:3]
    [(0, 1, -1), (0, 2, -1), (0, 3, -1)]
    """
    v = _ENDPOINTS[relation]
    out = []
    for x in range(4):
        for y in range(x + 1, 4):
            if v[x] < v[y]:
                out.append((x, y, -1))
            elif v[x] == v[y]:
                out.append((x, y, 0))
            else:
                out.append((y, x, -1))
    return out


def _consistent(points: int, less: list[tuple[int, int]], equal: list[tuple[int, int]]) -> bool:
    parent = list(range(points))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for x, y in equal:
        parent[find(x)] = find(y)
    succ: dict[int, set[int]] = {}
    for x, y in less:
        fx, fy = find(x), find(y)
        if fx == fy:
            return False
        succ.setdefault(fx, set()).add(fy)
    state: dict[int, int] = {}  # 1 on the stack, 2 done

    def cyclic(v: int) -> bool:
        state[v] = 1
        for w in succ.get(v, ()):
            if state.get(w) == 1 or (w not in state and cyclic(w)):
                return True
        state[v] = 2
        return False

    return not any(v not in state and cyclic(v) for v in list(succ))


def allen_contradiction(
    constraints: Sequence[tuple[str, str, Iterable[int]]],
) -> str | None:
    """Why no intervals can satisfy ``constraints`` (``(first, second, allowed relations)``),
    or None when some can. Exact (see the module docstring)."""
    names = sorted({n for a, b, _ in constraints for n in (a, b)})
    slot = {n: i for i, n in enumerate(names)}
    n_points = 2 * len(names)
    base_less = [(2 * i, 2 * i + 1) for i in range(len(names))]  # begin < end
    options = [(slot[a], slot[b], sorted(set(rels))) for a, b, rels in constraints]

    def points(ia: int, ib: int, rel: int) -> tuple[list, list]:
        ends = (2 * ia, 2 * ia + 1, 2 * ib, 2 * ib + 1)
        less, equal = [], []
        for x, y, sign in point_order(rel):
            (less if sign < 0 else equal).append((ends[x], ends[y]))
        return less, equal

    def search(k: int, less: list, equal: list) -> bool:
        if not _consistent(n_points, less, equal):
            return False
        if k == len(options):
            return True
        ia, ib, rels = options[k]
        for rel in rels:
            more_less, more_equal = points(ia, ib, rel)
            if search(k + 1, less + more_less, equal + more_equal):
                return True
        return False

    if search(0, list(base_less), []):
        return None
    text = ", ".join(
        f"{a} {' or '.join(_NAMES[r] for r in sorted(set(rels)))} {b}" for a, b, rels in constraints
    )
    return f"no assignment of intervals satisfies {text}"


_NAMES = {
    BEFORE: "before",
    AFTER: "after",
    MEETS: "meets",
    MET_BY: "met-by",
    OVERLAPS: "overlaps",
    OVERLAPPED_BY: "overlapped-by",
    STARTS: "starts",
    STARTED_BY: "started-by",
    DURING: "during",
    CONTAINS: "contains",
    FINISHES: "finishes",
    FINISHED_BY: "finished-by",
    EQUALS: "equals",
}


def span_bound(
    constraints: Sequence[tuple[str, str, Iterable[int], int | None]],
    names: Sequence[str],
) -> int | None:
    """The most frames by which, in any match of the constraints, one condition's interval can
    begin after another one ends (``max begin_j - end_i``; 0 when they always share time or
    meet); None when it is unbounded (an unconstrained pair, or a before/after without a
    largest gap).

    Decided on the simple temporal network of the endpoints (Dechter, Meiri & Pearl 1991):
    every base relation bounds each endpoint difference above by -1 (earlier), 0 (equal) or
    nothing (later), a bounded before/after by its gap; a disjunction by the weakest of its
    relations; begin < end within an interval; the tightest bounds are the shortest paths.

    >>> from kg.grounding.time.allen import BEFORE, MEETS, DURING, STARTS
    >>> span_bound([("a", "b", {MEETS}, None)], ["a", "b"])
    0
    >>> span_bound([("a", "b", {BEFORE}, 30), ("c", "b", {STARTS}, None)], ["a", "b", "c"])
    30
    >>> span_bound([("a", "b", {BEFORE}, 30), ("c", "b", {DURING}, None)], ["a", "b", "c"]) is None
    True
    >>> span_bound([("a", "b", {MEETS}, None)], ["a", "b", "c"]) is None
    True
    """
    inf = float("inf")
    slot = {n: i for i, n in enumerate(names)}
    m = 2 * len(names)
    w = [[inf] * m for _ in range(m)]  # w[x][y]: an upper bound on y - x
    for i in range(m):
        w[i][i] = 0
    for i in range(len(names)):
        w[2 * i + 1][2 * i] = -1  # begin - end <= -1
    for a, b, rels, gap in constraints:
        ends = (2 * slot[a], 2 * slot[a] + 1, 2 * slot[b], 2 * slot[b] + 1)
        for px in range(4):
            for py in range(4):
                if (px < 2) == (py < 2):
                    continue
                bound = -inf
                for r in rels:
                    v = _ENDPOINTS[r]
                    if v[py] < v[px]:
                        ub = -1
                    elif v[py] == v[px]:
                        ub = 0
                    elif gap is not None and (
                        (r == BEFORE and (px, py) == (1, 2)) or (r == AFTER and (px, py) == (3, 0))
                    ):
                        ub = gap
                    else:
                        ub = inf
                    bound = max(bound, ub)
                x, y = ends[px], ends[py]
                w[x][y] = min(w[x][y], bound)
    for k in range(m):
        for i in range(m):
            wik = w[i][k]
            if wik == inf:
                continue
            row_k = w[k]
            row_i = w[i]
            for j in range(m):
                if wik + row_k[j] < row_i[j]:
                    row_i[j] = wik + row_k[j]
    worst = 0
    for i in range(len(names)):
        for j in range(len(names)):
            if i != j:
                worst = max(worst, w[2 * i + 1][2 * j])
    return None if worst == inf else int(worst)
