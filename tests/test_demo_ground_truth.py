"""The demo episodes (issue #4 §7): the recognised interactions equal the scripted ground truth
exactly in types and participants, with intervals within one frame; the poss_at answers match.

The ground truth is written down from the scripted phases (kg/synthetic/kitchen.py,
kg/synthetic/building.py), never computed by the engine.
"""

from __future__ import annotations

import numpy as np
import pytest

from kg.base.vocab import ACT
from kg.grounding.rules.interactions import load_definitions
from kg.grounding.scene import ground_episode
from kg.synthetic.building import make_navigation_episode, robot_plan
from kg.synthetic.kitchen import make_kitchen_episode

SEEDS = [0, 1, 7, 42, 2024]


@pytest.fixture(scope="module")
def rules():
    return load_definitions()


def recognised(entities, evaluation):
    d = evaluation.derived
    return sorted(
        (
            d.types[d.type[i]],
            tuple(entities.names[a] for a in d.args[i] if a >= 0),
            int(d.begin[i]),
            int(d.end[i]),
            bool(d.open_end[i]),
        )
        for i in range(len(d))
    )


def expected(trace):
    return sorted(
        (o.type, o.participants, o.begin, o.end, o.open_end)
        for o in trace.ground_truth["interactions"]
    )


def assert_matches(got, want):
    """Same (type, participants) multiset; each interval bound within one frame; same open."""
    assert [g[:2] for g in got] == [w[:2] for w in want]
    for g, w in zip(got, want, strict=True):
        assert abs(g[2] - w[2]) <= 1 and abs(g[3] - w[3]) <= 1, (g, w)
        assert g[4] == w[4], (g, w)


def test_episodes_are_deterministic():
    for make in (make_kitchen_episode, make_navigation_episode):
        a, b = make(seed=3), make(seed=3)
        assert np.array_equal(a.centres, b.centres) and np.array_equal(a.valid, b.valid)
        assert not np.array_equal(a.centres, make(seed=4).centres)


def test_kitchen_ground_truth_covers_the_paper_example():
    truth = make_kitchen_episode().ground_truth["interactions"]
    kinds = {(o.type, o.participants[-1] if o.type != str(ACT.PutDown) else o.participants[2])
             for o in truth}  # fmt: skip
    assert (str(ACT.ReachFor), "bread_1") in kinds
    assert (str(ACT.PickUp), "bread_1") in kinds
    assert (str(ACT.PutDown), "bread_1") in kinds
    assert (str(ACT.PassOver), "cup_1") in kinds
    put = next(o for o in truth if o.type == str(ACT.PutDown) and "bread_1" in o.participants)
    assert put.participants == ("person_1", "person_1/right_hand", "bread_1", "chopping_board_1")


@pytest.mark.parametrize("seed", SEEDS)
def test_kitchen_interactions_equal_ground_truth(seed, rules):
    trace = make_kitchen_episode(seed=seed)
    entities, _, evaluation, permissions = ground_episode(trace, rules=rules)
    assert permissions is None
    assert_matches(recognised(entities, evaluation), expected(trace))


@pytest.mark.parametrize("seed", SEEDS)
def test_navigation_interactions_and_poss_at_equal_ground_truth(seed, rules):
    trace = make_navigation_episode(seed=seed)
    entities, _, evaluation, permissions = ground_episode(trace, rules=rules, plan=robot_plan())
    assert_matches(recognised(entities, evaluation), expected(trace))

    enter = permissions.get(str(ACT.Enter), "corridor2")
    truth = trace.ground_truth["poss_at"]
    segments = [(s.begin, s.end, s.kind) for s in enter.segments]
    assert [k for _, _, k in segments] == [k for _, _, k, _ in truth]
    for (b, e, _), (tb, te, _, _) in zip(segments, truth, strict=True):
        assert abs(b - tb) <= 1 and abs(e - te) <= 1
    # per frame, away from the segment boundaries (within one frame of one, either side)
    bounds = np.array([b for b, _, _, _ in truth[1:]])
    for begin, end, kind, persons in truth:
        for t in range(begin, end):
            if bounds.size and np.min(np.abs(bounds - t)) <= 1:
                continue
            answer = permissions.poss_at(str(ACT.Enter), "corridor2", t)
            assert answer.kind == kind, (t, answer.reason)
            assert answer.permitted == (kind != "blocked")
            assert answer.persons == persons


def test_poss_at_reasons_name_the_person_and_direction(rules):
    trace = make_navigation_episode(seed=5)
    _, _, _, permissions = ground_episode(trace, rules=rules, plan=robot_plan())
    (_, _, _, _), (b1, e1, _, _), _, (b2, e2, _, _), _ = trace.ground_truth["poss_at"]
    excused = permissions.poss_at(str(ACT.Enter), "corridor2", (b1 + e1) // 2)
    assert excused.permitted and "person_1" in excused.reason and "room2" in excused.reason
    blocked = permissions.poss_at(str(ACT.Enter), "corridor2", (b2 + e2) // 2)
    assert not blocked.permitted and blocked.persons == ("person_2",)
