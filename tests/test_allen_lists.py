"""Allen joins between interval sets (kg/grounding/time/allen_lists.py) against all pairs."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grounding.time.allen import CALCULUS, relate_intervals
from kg.grounding.time.allen_lists import (
    allen_join,
    interval_from,
    join_same_begin,
    join_same_end,
    paper_ends,
    paper_starts,
    relation_codes,
)

ALL = tuple(range(len(CALCULUS)))
B, BI = CALCULUS.code("b"), CALCULUS.code("bi")


@st.composite
def fact_sets(draw, max_n=12):
    """Keyed intervals with overlaps inside key groups, points and open intervals."""
    n = draw(st.integers(0, max_n))
    key = draw(st.lists(st.integers(0, 2), min_size=n, max_size=n))
    begin = draw(st.lists(st.integers(0, 15), min_size=n, max_size=n))
    length = draw(st.lists(st.integers(0, 6), min_size=n, max_size=n))
    is_open = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    end = [b + d for b, d in zip(begin, length, strict=True)]
    # An open interval holds at its last observed frame, so it is proper.
    is_open = [o and d > 0 for o, d in zip(is_open, length, strict=True)]
    return tuple(
        np.array(x, dtype=t)
        for x, t in ((key, np.int64), (begin, np.int64), (end, np.int64), (is_open, bool))
    )


def brute_force(a, b, want, max_gap):
    """All pairs; an open end ranges over every frame from its observed end to past all bounds."""
    ka, ba, ea, oa = a
    kb, bb, eb, ob = b
    horizon = int(max([*ea, *eb, 0])) + 3
    found = []
    for i in range(ka.size):
        for j in range(kb.size):
            if ka[i] != kb[j]:
                continue
            ends_a = range(ea[i], horizon) if oa[i] else [ea[i]]
            ends_b = range(eb[j], horizon) if ob[j] else [eb[j]]
            # related only if every possible pair of true ends gives a wanted relation (within
            # the gap for before/after); the code reported is the one at the observed ends
            ok = True
            for x in ends_a:
                for y in ends_b:
                    c = int(relate_intervals(ba[i], x, bb[j], y))
                    ok &= c in want
                    ok &= not (c == B and bb[j] - x > max_gap)
                    ok &= not (c == BI and ba[i] - y > max_gap)
            if ok:
                found.append((i, j, int(relate_intervals(ba[i], ea[i], bb[j], eb[j]))))
    return found


@settings(max_examples=400, deadline=None)
@given(fact_sets(), fact_sets(), st.sets(st.sampled_from(ALL), min_size=1), st.integers(1, 5))
def test_join_equals_all_pairs(a, b, want, max_gap):
    pairs = allen_join(
        a[0], a[1], a[2], b[0], b[1], b[2], want, open_a=a[3], open_b=b[3], max_gap_frames=max_gap
    )
    got = list(zip(pairs.ia.tolist(), pairs.ib.tolist(), pairs.code.tolist(), strict=True))
    assert got == brute_force(a, b, want, max_gap)


@settings(max_examples=200, deadline=None)
@given(fact_sets(), fact_sets())
def test_equality_joins_equal_all_pairs(a, b):
    ia, ib = join_same_begin(a[0], a[1], b[0], b[1])
    expect = [
        (i, j)
        for i in range(a[0].size)
        for j in range(b[0].size)
        if a[0][i] == b[0][j] and a[1][i] == b[1][j]
    ]
    assert list(zip(ia.tolist(), ib.tolist(), strict=True)) == expect
    ia, ib = join_same_end(a[0], a[2], b[0], b[2], open_a=a[3], open_b=b[3])
    expect = [
        (i, j)
        for i in range(a[0].size)
        for j in range(b[0].size)
        if a[0][i] == b[0][j] and a[2][i] == b[2][j] and not (a[3][i] or b[3][j])
    ]
    assert list(zip(ia.tolist(), ib.tolist(), strict=True)) == expect


def test_overlapping_intervals_in_one_key_group_are_all_found():
    # Within key 0, A holds three mutually overlapping intervals (the key is not every
    # argument); a long one would hide the later short ones from a naive sweep on begins.
    ka = np.zeros(3, dtype=np.int64)
    ba, ea = np.array([0, 2, 4]), np.array([20, 5, 6])
    kb = np.zeros(2, dtype=np.int64)
    bb, eb = np.array([5, 10]), np.array([8, 12])
    pairs = allen_join(ka, ba, ea, kb, bb, eb, ALL, max_gap_frames=100)
    got = {
        (i, j): CALCULUS.short_names[c]
        for i, j, c in zip(pairs.ia, pairs.ib, pairs.code, strict=True)
    }
    assert got == {(0, 0): "di", (0, 1): "di", (1, 0): "m", (1, 1): "b", (2, 0): "o", (2, 1): "b"}


def test_before_and_after_need_a_gap_bound():
    k = np.zeros(1, dtype=np.int64)
    with pytest.raises(ValueError, match="max_gap_frames"):
        allen_join(k, [0], [1], k, [5], [6], ["b"])
    with pytest.raises(ValueError, match="max_gap_frames"):
        allen_join(k, [0], [1], k, [5], [6], ["bi", "m"])
    pairs = allen_join(k, [0], [1], k, [5], [6], ["b"], max_gap_frames=4)
    assert pairs.code.tolist() == [B]
    assert len(allen_join(k, [0], [1], k, [5], [6], ["b"], max_gap_frames=3)) == 0


def test_open_intervals_only_relate_when_the_end_does_not_matter():
    k = np.zeros(1, dtype=np.int64)
    # a = [0, 10) open: whether it meets b = [10, 12) depends on its true end.
    assert len(allen_join(k, [0], [10], k, [10], [12], ["m"], open_a=[True])) == 0
    # b = [3, 5) begins after a does and ends before a's observed end: a contains b whatever.
    pairs = allen_join(k, [0], [10], k, [3], [5], ["di"], open_a=[True])
    assert pairs.code.tolist() == [CALCULUS.code("di")]
    # a closed meets an open b: b's end does not matter.
    assert len(allen_join(k, [0], [10], k, [10], [12], ["m"], open_b=[True])) == 1


def test_keys_are_arbitrary_int64():
    ka = np.array([-(2**62), 2**62])
    pairs = allen_join(ka, [0, 0], [5, 5], ka[::-1], [5, 5], [9, 9], ["m"])
    assert list(zip(pairs.ia.tolist(), pairs.ib.tolist(), strict=True)) == [(0, 1), (1, 0)]


def test_relation_names_codes_and_iris_are_accepted():
    m = CALCULUS.code("m")
    assert relation_codes(["m", m, CALCULUS.relations[m]]) == {m}
    with pytest.raises(KeyError):
        relation_codes(["meets"])


def test_the_papers_starts_and_ends():
    # reach_for: approach [2, 7) meets touch [7, 12): δ = [2, 12), starts(δi, δ), ends(δj, δ).
    b, e, o, valid = interval_from([2], [12], [False])
    assert (b.tolist(), e.tolist(), o.tolist(), valid.tolist()) == ([2], [12], [False], [True])
    assert paper_starts([2], b).tolist() == [True]
    assert paper_ends([12], e, [False], o).tolist() == [True]
    assert paper_ends([12], e, [True], o).tolist() == [False]
    assert interval_from([5], [5])[3].tolist() == [False]


def test_docstring_examples_run():
    import kg.grounding.time.allen_lists as module

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
