"""The every-possible-end check of Allen constraints with open ends, against brute force
(the join itself is checked the same way in ``tests/test_allen_lists.py``).

An open interval (``kg.base.intervals``) holds from ``begin`` to some unknown frame at or
after ``end``. A pair is related when its relation is requested for **every** possible pair of
true ends. The brute force here enumerates those ends directly: every frame from the observed
end to three frames past the largest bound (beyond all bounds, two ends can only be in one of
three orders, and three frames realise all of them).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grounding.time.allen import (
    AFTER,
    BEFORE,
    CALCULUS,
    MEETS,
    MET_BY,
    relate_intervals,
)
from kg.grounding.time.allen_lists import allen_join, allen_satisfied

ALL = frozenset(range(len(CALCULUS.relations)))
SHARING_TIME = ALL - {BEFORE, AFTER, MEETS, MET_BY}


def _possible_ends(end: int, is_open: bool, top: int) -> range:
    return range(end, top + 4) if is_open else range(end, end + 1)


def _row(begin, end, is_open, k) -> tuple[int, int, bool]:
    return int(begin[k]), int(end[k]), bool(is_open[k])


def _brute(b1, e1, o1, b2, e2, o2, want, max_gap, top) -> bool:
    for x in _possible_ends(e1, o1, top):
        for y in _possible_ends(e2, o2, top):
            code = int(relate_intervals(b1, x, b2, y))
            if code not in want:
                return False
            if max_gap is not None and code == BEFORE and b2 - x > max_gap:
                return False
            if max_gap is not None and code == AFTER and b1 - y > max_gap:
                return False
    return True


@st.composite
def interval_sets(draw):
    def side():
        n = draw(st.integers(0, 7))
        key = draw(st.lists(st.integers(0, 1), min_size=n, max_size=n))
        begin = draw(st.lists(st.integers(0, 12), min_size=n, max_size=n))
        length = draw(st.lists(st.integers(1, 6), min_size=n, max_size=n))
        is_open = draw(st.lists(st.booleans(), min_size=n, max_size=n))
        end = [b + d for b, d in zip(begin, length, strict=True)]
        return (np.array(key, np.int64), np.array(begin, np.int64), np.array(end, np.int64),
                np.array(is_open, bool))  # fmt: skip

    relations = draw(st.sets(st.sampled_from(sorted(ALL)), min_size=1))
    gap = draw(st.integers(1, 4)) if relations & {BEFORE, AFTER} else None
    return side(), side(), frozenset(relations), gap


@settings(max_examples=400, deadline=None)
@given(interval_sets())
def test_allen_satisfied_equals_brute_force(data):
    (ka, ba, ea, oa), (kb, bb, eb, ob), want, gap = data
    n = min(ka.size, kb.size)
    if n == 0:
        return
    top = int(max(ea.max(), eb.max()))
    got = allen_satisfied(ba[:n], ea[:n], oa[:n], bb[:n], eb[:n], ob[:n], want, gap)
    expected = [
        _brute(*_row(ba, ea, oa, k), *_row(bb, eb, ob, k), want, gap, top) for k in range(n)
    ]
    assert got.tolist() == expected


def test_two_intervals_open_at_the_same_frame_are_related_when_every_order_is_allowed():
    """The reported bug: [5, 10) open and [0, 10) open, allowing the 9 relations that share
    time, gave no pair although every possible pair of true ends gives one of them."""
    pairs = allen_join([0], [5], [10], [0], [0], [10], SHARING_TIME, open_a=[True], open_b=[True])
    assert pairs.ia.tolist() == [0] and pairs.ib.tolist() == [0]
    # during, finishes or overlapped by, depending on which true end comes first: all three
    # are needed, none alone is enough
    for relation in ("d", "f", "oi"):
        one = allen_join([0], [5], [10], [0], [0], [10], [relation], open_a=[True], open_b=[True])
        assert one.ia.size == 0


def test_one_open_end_reaching_the_others_bounds():
    """[0, 3) open against [5, 8): before at the observed end, and meets, overlaps, finished by
    or contains later; only a request allowing all five relates them."""
    names = ["b", "m", "o", "fi", "di"]
    pairs = allen_join([0], [0], [3], [0], [5], [8], names, open_a=[True], max_gap_frames=2)
    assert pairs.ia.tolist() == [0] and CALCULUS.short_names[int(pairs.code[0])] == "b"
    for missing in names:
        fewer = [n for n in names if n != missing]
        none = allen_join([0], [0], [3], [0], [5], [8], fewer, open_a=[True], max_gap_frames=2)
        assert none.ia.size == 0, missing
