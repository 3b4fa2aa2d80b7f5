"""Interval-list algebra (kg/grounding/time/interval_algebra.py) against boolean masks."""

from __future__ import annotations

import doctest
from functools import reduce

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grounding.time.interval_algebra import (
    OPEN,
    IntervalLists,
    check_lists,
    complement,
    difference,
    from_facts,
    intersect_all,
    intersection,
    relative_complement_all,
    to_facts_end,
    union,
    union_all,
)

H = 24  # frames 0..H-1; frame H-1 stands for [H-1, infinity), so a run reaching it is OPEN
N_KEYS = 3


def lists_from_masks(masks: np.ndarray, keys=None) -> IntervalLists:
    """(n_keys, H) masks -> keyed lists; a run through the last frame is open."""
    rows = []
    for k, m in enumerate(masks):
        key = k if keys is None else keys[k]
        f = 0
        while f < H:
            if m[f]:
                b = f
                while f < H and m[f]:
                    f += 1
                rows.append((key, b, OPEN if f == H else f))
            else:
                f += 1
    if not rows:
        return IntervalLists.empty()
    r = np.array(rows, dtype=np.int64)
    return IntervalLists(r[:, 0], r[:, 1], r[:, 2])


def masks_of(lists: IntervalLists, n_keys: int = N_KEYS) -> np.ndarray:
    out = np.zeros((n_keys, H), dtype=bool)
    for k, b, e in lists.as_tuples():
        out[k, b : H if e == OPEN else e] = True
    return out


masks = st.lists(
    st.lists(st.booleans(), min_size=H, max_size=H), min_size=N_KEYS, max_size=N_KEYS
).map(lambda x: np.array(x, dtype=bool))
sparse_masks = st.integers(0, 2**32 - 1).map(
    lambda seed: (
        np.random.default_rng(seed).random((N_KEYS, H)) < np.random.default_rng(seed + 1).random()
    )
)
any_masks = st.one_of(masks, sparse_masks)


def test_worked_example_of_the_module_docstring():
    a = IntervalLists.single([(1, 4), (6, OPEN)])
    b = IntervalLists.single([(3, 7)])
    assert union(a, b).as_tuples() == [(0, 1, OPEN)]
    assert intersection(a, b).as_tuples() == [(0, 3, 4), (0, 6, 7)]
    assert difference(a, b).as_tuples() == [(0, 1, 3), (0, 7, OPEN)]
    assert complement(a, 0, 9).as_tuples() == [(0, 0, 1), (0, 4, 6)]


@settings(max_examples=200, deadline=None)
@given(any_masks, any_masks)
def test_binary_operations_equal_the_boolean_masks(ma, mb):
    a, b = lists_from_masks(ma), lists_from_masks(mb)
    for op, expect in (
        (union, ma | mb),
        (intersection, ma & mb),
        (difference, ma & ~mb),
    ):
        got = op(a, b)
        check_lists(got, op.__name__)  # outputs are maximal (sorted, disjoint, non-adjacent)
        assert got.as_tuples() == lists_from_masks(expect).as_tuples(), op.__name__


@settings(max_examples=100, deadline=None)
@given(st.lists(any_masks, min_size=1, max_size=5))
def test_nary_operations_equal_masks_and_folds(ms):
    ls = [lists_from_masks(m) for m in ms]
    u = union_all(ls)
    assert u.as_tuples() == lists_from_masks(np.logical_or.reduce(ms)).as_tuples()
    assert u.as_tuples() == reduce(union, ls).as_tuples()
    i = intersect_all(ls)
    assert i.as_tuples() == lists_from_masks(np.logical_and.reduce(ms)).as_tuples()
    assert i.as_tuples() == reduce(intersection, ls).as_tuples()
    r = relative_complement_all(ls[0], ls[1:])
    expect = ms[0] & ~np.logical_or.reduce([np.zeros_like(ms[0]), *ms[1:]])
    assert r.as_tuples() == lists_from_masks(expect).as_tuples()
    assert r.as_tuples() == reduce(difference, ls[1:], ls[0]).as_tuples()


@settings(max_examples=100, deadline=None)
@given(any_masks, st.integers(0, H - 2), st.one_of(st.integers(1, H - 1), st.just(OPEN)))
def test_complement_is_difference_from_the_span(ma, s, e):
    if e != OPEN and e <= s:
        e = s + 1
    a = lists_from_masks(ma)
    span = np.zeros(H, dtype=bool)
    span[s : H if e == OPEN else e] = True
    got = complement(a, s, e, keys=range(N_KEYS))
    assert got.as_tuples() == lists_from_masks(span[None, :] & ~ma).as_tuples()


def test_complement_gives_the_whole_span_to_an_absent_key():
    a = IntervalLists.single([(2, 3)], key=5)
    assert complement(a, 0, 10, keys=[1, 5]).as_tuples() == [(1, 0, 10), (5, 0, 2), (5, 3, 10)]
    assert complement(a, 0, 10).as_tuples() == [(5, 0, 2), (5, 3, 10)]


def test_keys_need_not_be_small_or_positive():
    a = IntervalLists(np.array([-(2**40), 2**50]), np.array([0, 5]), np.array([3, OPEN]))
    b = IntervalLists(np.array([-(2**40), 2**50]), np.array([2, 0]), np.array([9, 6]))
    assert union(a, b).as_tuples() == [(-(2**40), 0, 9), (2**50, 0, OPEN)]


@pytest.mark.parametrize(
    "rows, message",
    [
        ([(0, 3, 3)], "empty or reversed"),
        ([(0, 1, 3), (0, 3, 5)], "adjacent"),
        ([(0, 4, 6), (0, 1, 2)], "unsorted"),
        ([(1, 1, 2), (0, 4, 6)], "not sorted by key"),
    ],
)
def test_inputs_that_are_not_maximal_lists_are_refused(rows, message):
    r = np.array(rows)
    bad = IntervalLists(r[:, 0], r[:, 1], r[:, 2])
    with pytest.raises(ValueError, match=message):
        union(bad, IntervalLists.empty())


def test_facts_convention_round_trip():
    lists = from_facts([0, 0], [1, 5], [3, 9], [False, True])
    assert lists.as_tuples() == [(0, 1, 3), (0, 5, OPEN)]
    end, is_open = to_facts_end(lists, 9)
    assert end.tolist() == [3, 9] and is_open.tolist() == [False, True]


def test_intersect_all_of_nothing_is_refused():
    with pytest.raises(ValueError, match="at least one"):
        intersect_all([])


def test_many_keys_at_once_match_masks():
    rng = np.random.default_rng(7)
    n_keys = 300
    ma = rng.random((n_keys, H)) < 0.5
    mb = rng.random((n_keys, H)) < 0.5
    a, b = lists_from_masks(ma), lists_from_masks(mb)
    got = masks_of(intersection(a, b), n_keys)
    assert (got == (ma & mb)).all()


def test_docstring_examples_run():
    import kg.grounding.time.interval_algebra as module

    result = doctest.testmod(module)
    assert result.attempted > 0 and result.failed == 0
