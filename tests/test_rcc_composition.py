"""The RCC-8 composition table shipped as data, checked against brute force on boxes and balls.

Exhaustive enumeration: every box with integer corners in [0, K]^D, every ordered pair related by
``relate_boxes`` (tolerance 0), and for each (rel(a, b), rel(b, c)) the set of rel(a, c) over all
triples. Findings: 2D boxes on the 0..5 grid realise *every* table entry exactly; 1D intervals
(2D boxes with a flat y-extent) cannot realise ec∘ec ∋ ec, po, ec∘po ∋ ec and po∘ec ∋ ec, and
nothing outside the table is ever observed.
"""

from __future__ import annotations

import itertools
import json
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kg.grounding.geometry import Balls, Boxes
from kg.grounding.space import rcc
from kg.grounding.vocabulary import rcc8

R8 = rcc8()
NAMES = R8.short_names


def _grid_boxes(k: int, dim: int) -> tuple[np.ndarray, np.ndarray]:
    intervals = [(lo, hi) for lo in range(k + 1) for hi in range(lo + 1, k + 1)]
    boxes = list(itertools.product(intervals, repeat=dim))
    lo = np.array([[b[d][0] for d in range(dim)] for b in boxes], dtype=float)
    hi = np.array([[b[d][1] for d in range(dim)] for b in boxes], dtype=float)
    if dim == 1:  # intervals: a flat y-axis is ignored, so these relate as 1D intervals
        lo = np.concatenate([lo, np.zeros_like(lo)], axis=1)
        hi = np.concatenate([hi, np.zeros_like(hi)], axis=1)
    return lo, hi


def _all_pairs(n: int) -> np.ndarray:
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return np.stack([ii.ravel(), jj.ravel()], axis=1)


def _observed_compositions(rel: np.ndarray) -> dict[tuple[int, int], set[int]]:
    """For an (n, n) relation matrix: {(r1, r2): {rel(a, c) | rel(a, b) = r1, rel(b, c) = r2}}."""
    one_hot = [(rel == r).astype(np.float32) for r in range(len(R8))]
    out = {}
    for r1, r2 in itertools.product(range(len(R8)), repeat=2):
        reach = (one_hot[r1] @ one_hot[r2]) > 0
        out[r1, r2] = set(np.unique(rel[reach]).tolist())
    return out


def _box_relation_matrix(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    n = lo.shape[0]
    boxes = Boxes(lo[None], hi[None], np.ones((1, n), dtype=bool))
    codes = rcc.relate_boxes(boxes, boxes, _all_pairs(n), contact_tolerance_m=0.0)
    return codes[0].reshape(n, n)


def _names(codes) -> list[str]:
    return sorted(NAMES[c] for c in codes)


# --- the table itself --------------------------------------------------------------------------


def test_table_covers_every_ordered_pair_with_known_names():
    text = resources.files("kg.grounding").joinpath("data", "rcc8_composition.json").read_text()
    data = json.loads(text)
    assert set(data["relations"]) == set(NAMES)
    assert set(data["composition"]) == set(NAMES)
    for r1 in NAMES:
        assert set(data["composition"][r1]) == set(NAMES)
        for r2 in NAMES:
            entry = data["composition"][r1][r2]
            assert entry and set(entry) <= set(NAMES) and len(set(entry)) == len(entry)


def test_table_spot_checks_against_the_literature():
    eq, dc, ec = R8.code("eq"), R8.code("dc"), R8.code("ec")
    for r in range(len(R8)):
        assert rcc.composition(eq, r) == {r} and rcc.composition(r, eq) == {r}
    assert rcc.composition(dc, dc) == set(range(len(R8)))
    assert _names(rcc.composition("ec", "ec")) == sorted(["dc", "ec", "po", "eq", "tpp", "tppi"])
    assert _names(rcc.composition("tpp", "ntpp")) == ["ntpp"]
    assert _names(rcc.composition("ntppi", "ntpp")) == sorted(
        ["po", "eq", "tpp", "ntpp", "tppi", "ntppi"]
    )
    assert _names(rcc.composition("tppi", "tpp")) == sorted(["po", "eq", "tpp", "tppi"])
    assert rcc.composition("ntpp", "ec") == {dc}
    assert _names(rcc.composition("ec", "tppi")) == sorted(["dc", "ec"])
    assert ec in rcc.composition("tpp", "tppi")


def test_table_obeys_the_converse_law():
    # (r1 ∘ r2)˘ = r2˘ ∘ r1˘
    conv = rcc.converse_rcc8(np.arange(len(R8)))
    for r1, r2 in itertools.product(range(len(R8)), repeat=2):
        lhs = {int(conv[r]) for r in rcc.composition(r1, r2)}
        assert lhs == rcc.composition(int(conv[r2]), int(conv[r1])), (NAMES[r1], NAMES[r2])


def test_bitmask_table_matches_the_loader():
    table = rcc.composition_table()
    for r1, r2 in itertools.product(range(len(R8)), repeat=2):
        bits = {r for r in range(len(R8)) if table[r1, r2] >> r & 1}
        assert bits == rcc.composition(r1, r2)


def test_composition_rejects_bad_codes():
    with pytest.raises(ValueError):
        rcc.composition(8, 0)
    with pytest.raises(KeyError):
        rcc.composition("xx", "dc")


# --- brute force ------------------------------------------------------------------------------


def test_2d_grid_boxes_realise_every_entry_exactly():
    observed = _observed_compositions(_box_relation_matrix(*_grid_boxes(5, 2)))
    for (r1, r2), seen in observed.items():
        assert seen == rcc.composition(r1, r2), (NAMES[r1], NAMES[r2], _names(seen))


def test_3d_grid_boxes_stay_within_the_table():
    observed = _observed_compositions(_box_relation_matrix(*_grid_boxes(3, 3)))
    for (r1, r2), seen in observed.items():
        assert seen <= rcc.composition(r1, r2), (NAMES[r1], NAMES[r2], _names(seen))


def test_1d_intervals_stay_within_the_table_and_miss_only_the_known_entries():
    observed = _observed_compositions(_box_relation_matrix(*_grid_boxes(6, 1)))
    missing = {}
    for (r1, r2), seen in observed.items():
        table = rcc.composition(r1, r2)
        assert seen <= table, (NAMES[r1], NAMES[r2], _names(seen))
        if seen != table:
            missing[NAMES[r1], NAMES[r2]] = _names(table - seen)
    assert missing == {("ec", "ec"): ["ec", "po"], ("ec", "po"): ["ec"], ("po", "ec"): ["ec"]}


def test_random_discs_stay_within_the_table():
    rng = np.random.default_rng(7)
    n = 300
    centre = rng.integers(0, 8, (1, n, 2)).astype(float)
    radius = rng.integers(1, 5, (1, n)).astype(float)
    balls = Balls(centre, radius, np.ones((1, n), dtype=bool))
    rel = rcc.relate_balls(balls, balls, _all_pairs(n), contact_tolerance_m=0.0)[0].reshape(n, n)
    observed = _observed_compositions(rel)
    for (r1, r2), seen in observed.items():
        assert seen <= rcc.composition(r1, r2), (NAMES[r1], NAMES[r2], _names(seen))
    # integer discs already realise most entries
    assert sum(len(s) for s in observed.values()) > 0.8 * sum(
        len(rcc.composition(r1, r2)) for r1, r2 in observed
    )


# --- hypothesis: rel(a, c) ∈ rel(a, b) ∘ rel(b, c) -----------------------------------------------

_coord = st.integers(0, 6)


@st.composite
def _box(draw, dim):
    lo = [draw(_coord) for _ in range(dim)]
    hi = [c + draw(st.integers(1, 4)) for c in lo]
    return lo, hi


def _in_composition(codes: np.ndarray) -> bool:
    ab, bc, ac = (int(c) for c in codes)
    return ac in rcc.composition(ab, bc)


@settings(max_examples=300, deadline=None)
@given(dim=st.sampled_from([2, 3]), data=st.data())
def test_box_triples_compose(dim, data):
    triple = [data.draw(_box(dim)) for _ in range(3)]
    lo = np.array([[t[0] for t in triple]], dtype=float)
    hi = np.array([[t[1] for t in triple]], dtype=float)
    boxes = Boxes(lo, hi, np.ones((1, 3), dtype=bool))
    codes = rcc.relate_boxes(boxes, boxes, [[0, 1], [1, 2], [0, 2]], contact_tolerance_m=0.0)
    assert _in_composition(codes[0])


@settings(max_examples=300, deadline=None)
@given(
    dim=st.sampled_from([2, 3]),
    centres=st.lists(st.lists(_coord, min_size=3, max_size=3), min_size=3, max_size=3),
    radii=st.lists(st.integers(1, 4), min_size=3, max_size=3),
)
def test_ball_triples_compose(dim, centres, radii):
    centre = np.array([[c[:dim] for c in centres]], dtype=float)
    balls = Balls(centre, np.array([radii], dtype=float), np.ones((1, 3), dtype=bool))
    codes = rcc.relate_balls(balls, balls, [[0, 1], [1, 2], [0, 2]], contact_tolerance_m=0.0)
    assert _in_composition(codes[0])
