"""poss_at (kg.grounding.rules.permissions): the navigation example of Suchan & Bhatt (2017).

A robot plans room1 → corridor2 → room2; it may enter corridor2 at T if nobody is inside, or if
everyone inside is passing through in the robot's planned direction (came from room1 and is
approaching room2). Intervals are half-open frames; relations after Allen (1983).
"""

from __future__ import annotations

import numpy as np
import pytest
import rdflib
from factbuilders import fact_table

from kg.base.vocab import ACT, QS
from kg.grounding.facts import EntityTable, Facts
from kg.grounding.rules.interactions import load_definitions
from kg.grounding.rules.permissions import RobotPlan, plan_facts, poss_at, read_plan

ENTITIES = {
    "robot": QS.Robot,
    "person1": QS.Person,
    "person2": QS.Person,
    "room1": ACT.Room,
    "corridor2": ACT.Corridor,
    "room2": ACT.Room,
}
NAMES = tuple(ENTITIES)
TABLE = EntityTable(
    NAMES, tuple(str(c) for c in ENTITIES.values()), np.full(len(NAMES), -1, dtype=np.int64)
)
PLAN = RobotPlan(("room1", "corridor2", "room2"), robot="robot")
ENTER = str(ACT.Enter)
SPAN = (0, 300)


def facts(*rows) -> Facts:
    return fact_table(NAMES, *rows, empty_types=(str(QS.Moving),))


def walk(person: str, rooms: tuple[str, str, str], heading: tuple[int, int] | None) -> list:
    """``person`` is in rooms[0] on [0, 100), in the corridor on [100, 200), in rooms[2] on
    [200, 300), approaching ``rooms[2]`` during ``heading``."""
    first, corridor, last = rooms
    rows = [
        (QS.NonTangentialProperPartOf, (person, first), 0, 100),
        (QS.NonTangentialProperPartOf, (person, corridor), 100, 200),
        (QS.NonTangentialProperPartOf, (person, last), 200, 300),
    ]
    if heading:
        rows.append((QS.Approaching, (person, last), *heading))
    return rows


@pytest.fixture(scope="module")
def rules():
    return load_definitions()


def ask(rules, rows, t):
    result, _, _ = poss_at(facts(*rows), TABLE, PLAN, rules=rules, span=SPAN)
    return result.get(ENTER, "corridor2"), result.poss_at(ENTER, "corridor2", t)


def test_person_passing_in_the_planned_direction_permits(rules) -> None:
    rows = walk("person1", ("room1", "corridor2", "room2"), heading=(100, 200))
    perm, answer = ask(rules, rows, 150)
    assert answer.permitted and answer.kind == "excused"
    assert answer.persons == ("person1",)
    assert "person1" in answer.reason and "room2" in answer.reason
    assert answer.blocking_facts == (1,)  # the fact "person1 inside corridor2"
    assert len(answer.excusing_facts) == 1
    assert perm.blocked.tolist() == []
    assert perm.permitted.tolist() == [[0, 300]]


def test_person_against_the_planned_direction_blocks(rules) -> None:
    rows = walk("person2", ("room2", "corridor2", "room1"), heading=(100, 200))
    perm, answer = ask(rules, rows, 150)
    assert not answer.permitted and answer.kind == "blocked"
    assert answer.persons == ("person2",)
    assert "person2" in answer.reason and answer.blocking_facts == (1,)
    assert perm.blocked.tolist() == [[100, 200]]
    assert perm.permitted.tolist() == [[0, 100], [200, 300]]


def test_empty_corridor_permits(rules) -> None:
    rows = [(QS.NonTangentialProperPartOf, ("person1", "room1"), 0, 300)]
    perm, answer = ask(rules, rows, 150)
    assert answer.permitted and answer.kind == "empty"
    assert "empty" in answer.reason and answer.persons == ()
    assert perm.permitted.tolist() == [[0, 300]]
    # and before anyone enters, in the scenarios above
    assert ask(rules, walk("person1", ("room1", "corridor2", "room2"), (100, 200)), 50)[1].kind == (
        "empty"
    )


def test_every_person_must_be_excused(rules) -> None:
    same = walk("person1", ("room1", "corridor2", "room2"), heading=(100, 200))
    against = [
        (QS.NonTangentialProperPartOf, ("person2", "room2"), 0, 150),
        (QS.NonTangentialProperPartOf, ("person2", "corridor2"), 150, 250),
        (QS.Approaching, ("person2", "room1"), 150, 250),
    ]
    perm, answer = ask(rules, same + against, 170)
    assert not answer.permitted and answer.persons == ("person2",)
    assert perm.blocked.tolist() == [[150, 250]]
    assert perm.at(120).kind == "excused" and perm.at(120).persons == ("person1",)
    assert perm.at(220).kind == "blocked"


def test_stopping_to_approach_ends_the_excuse(rules) -> None:
    # person1 came from room1 but stops heading for room2 at frame 150 (turns round, waits)
    rows = walk("person1", ("room1", "corridor2", "room2"), heading=(100, 150))
    perm, _ = ask(rules, rows, 120)
    assert perm.at(120).permitted and not perm.at(160).permitted
    assert perm.blocked.tolist() == [[150, 200]]


def test_plan_as_data() -> None:
    g = rdflib.Graph()
    ex = rdflib.Namespace("http://example.org/nav#")
    plan = ex.plan
    g.add((plan, rdflib.RDF.type, ACT.RobotPlan))
    g.add((plan, ACT.planOf, ex.robot))
    for i, s in enumerate((ex.room1, ex.corridor2, ex.room2)):
        step = rdflib.BNode()
        g.add((plan, ACT.hasRouteStep, step))
        g.add((step, ACT.stepIndex, rdflib.Literal(i)))
        g.add((step, ACT.stepStructure, s))
    read = read_plan(g, str(plan), name_of=lambda iri: iri.rsplit("#", 1)[1])
    assert read.route == ("room1", "corridor2", "room2") and read.robot == "robot"
    f = plan_facts(read, TABLE, 0, 300)
    assert f.types == (str(ACT.PlannedPassage),)
    assert [NAMES[a] for a in f.args[0, :3]] == ["corridor2", "room1", "room2"]
