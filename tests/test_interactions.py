"""Declarative interactions (kg.grounding.rules.interactions): shipped definitions on hand-built
fact
tables with known answers, boundary cases, fixpoint, user extension, load errors.

Definitions follow Suchan & Bhatt (2017); interval relations are Allen's (1983), on half-open
frame intervals, so meets is ``end == begin`` exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from factbuilders import entity_table, fact_table

from kg.base.resources import ontology_files
from kg.base.vocab import ACT, QS
from kg.grounding.facts import Facts
from kg.grounding.rules.interactions import (
    DefinitionError,
    concat_facts,
    describe,
    evaluate,
    load_definitions,
)
from kg.grounding.rules.matching import join_condition

DATA = Path(__file__).parent / "data"

# entity name -> (class, part of)
ENTITIES = {
    "person1": (QS.Person, None),
    "person2": (QS.Person, None),
    "hand1": (ACT.RightHand, "person1"),
    "hand1l": (ACT.LeftHand, "person1"),
    "hand2": (ACT.LeftHand, "person2"),
    "arm3": (ACT.RightArm, "person3"),
    "hand3": (ACT.RightHand, "arm3"),  # part of an arm, which is part of person3
    "person3": (QS.Person, None),
    "loose_hand": (ACT.RightHand, None),
    "bread": (ACT.BreadSlice, None),
    "cup": (ACT.Cup, None),
    "board": (ACT.ChoppingBoard, None),
    "table": (ACT.Table, None),
    "room1": (ACT.Room, None),
    "corridor2": (ACT.Corridor, None),
    "room2": (ACT.Room, None),
}
NAMES = tuple(ENTITIES)
TABLE = entity_table(ENTITIES)


def facts(*rows, first_id: int = 0) -> Facts:
    """Rows ``(type, (arg names…), begin, end[, open])``; fact ids are the row numbers."""
    return fact_table(NAMES, *rows, first_id=first_id)


@pytest.fixture(scope="module")
def rules():
    return load_definitions()


def found(evaluation, cls) -> list[tuple]:
    """(args names, begin, end) of the derived facts of ``cls``, in time order."""
    d = evaluation.derived
    return [
        (tuple(NAMES[a] for a in d.args[i] if a >= 0), int(d.begin[i]), int(d.end[i]))
        for i in evaluation.of_type(str(cls))
    ]


def grounding_of(evaluation, cls, k=0) -> dict[str, list[int]]:
    """Condition name -> source fact ids of the k-th derived fact of ``cls``."""
    d, g = evaluation.derived, evaluation.grounding
    fid = d.fact_id[evaluation.of_type(str(cls))[k]]
    out: dict[str, list[int]] = {}
    for e in np.flatnonzero(g.derived == fid):
        out.setdefault(g.condition_names[g.condition[e]], []).append(int(g.source[e]))
    return {k: sorted(v) for k, v in out.items()}


# --- loading --------------------------------------------------------------------------------


def test_shipped_definitions_load_with_roles(rules) -> None:
    defined = set(rules.defined_classes)
    for cls in ("ReachFor", "Grasping", "PickUp", "PutDown", "PassOver"):
        assert str(ACT[cls]) in defined
    for cls in ("MovesInto", "MovesOutOf", "Passes", "PassingInPlannedDirection"):
        assert str(ACT[cls]) in defined
    assert rules.roles_of(str(ACT.ReachFor)) == (str(QS.agent), str(QS.instrument), str(QS.patient))
    assert rules.roles_of(str(ACT.PassOver)) == (str(QS.agent), str(QS.recipient), str(QS.patient))
    assert rules.roles_of(str(ACT.PutDown))[-1] == str(QS.place)
    reach = rules.definitions_of(str(ACT.ReachFor))[0]
    assert reach.begins_with == "approach" and reach.ends_with == "touch"
    assert reach.source.name == "activities.ttl"
    # pick up uses grasping, so grasping is evaluated first
    order = [d.defines for stratum in rules.strata for d in stratum]
    assert order.index(str(ACT.Grasping)) < order.index(str(ACT.PickUp))
    assert not any(rules.cyclic)


# --- reach_for ------------------------------------------------------------------------------


def test_reach_for_meets_exactly(rules) -> None:
    f = facts(
        (QS.Approaching, ("hand1", "bread"), 0, 10),
        (QS.Touches, ("hand1", "bread"), 10, 14),
    )
    ev = evaluate(rules, f, TABLE)
    assert found(ev, ACT.ReachFor) == [(("person1", "hand1", "bread"), 0, 14)]
    assert grounding_of(ev, ACT.ReachFor) == {"approach": [0], "touch": [1]}
    assert ev.derived.fact_id.min() == 2  # after the input ids
    assert "act:ReachFor(person1, hand1, bread) [0, 14)" in describe(ev, TABLE, f)[0]


@pytest.mark.parametrize(("approach_end", "expected"), [(10, 1), (9, 0), (11, 0)])
def test_reach_for_boundaries(rules, approach_end, expected) -> None:
    # meets; a one-frame gap; a one-frame overlap
    f = facts(
        (QS.Approaching, ("hand1", "bread"), 0, approach_end),
        (QS.Touches, ("hand1", "bread"), 10, 20),
    )
    assert len(found(evaluate(rules, f, TABLE), ACT.ReachFor)) == expected


def test_reach_for_on_rcc_contact_runs_uses_their_maximal_union(rules) -> None:
    # touches ≡ contact between a body part and a physical object: ec then po is one contact
    f = facts(
        (QS.Approaching, ("hand1", "bread"), 0, 10),
        (QS.ExternallyConnectedTo, ("hand1", "bread"), 10, 20),
        (QS.PartiallyOverlapping, ("hand1", "bread"), 20, 40),
        (QS.Approaching, ("hand1", "bread"), 50, 60),  # approaches but never touches
    )
    ev = evaluate(rules, f, TABLE)
    assert found(ev, ACT.ReachFor) == [(("person1", "hand1", "bread"), 0, 40)]
    assert grounding_of(ev, ACT.ReachFor) == {"approach": [0], "touch": [1, 2]}
    # with the derived contact fact present, that one fact is the grounding
    f2 = concat_facts(f, facts((QS.Contact, ("hand1", "bread"), 10, 40), first_id=10))
    assert grounding_of(evaluate(rules, f2, TABLE), ACT.ReachFor)["touch"] == [10]


def test_class_and_part_of_constraints(rules) -> None:
    f = facts(
        (QS.Approaching, ("hand2", "cup"), 0, 5),  # a left hand (⊑ act:Hand) of person2
        (QS.Touches, ("hand2", "cup"), 5, 9),
        (QS.Approaching, ("hand3", "cup"), 0, 5),  # hand3 part of arm3 part of person3
        (QS.Touches, ("hand3", "cup"), 5, 9),
        (QS.Approaching, ("loose_hand", "cup"), 0, 5),  # a hand of nobody
        (QS.Touches, ("loose_hand", "cup"), 5, 9),
        (QS.Approaching, ("board", "cup"), 0, 5),  # not a hand
        (QS.Contact, ("board", "cup"), 5, 9),
    )
    assert found(evaluate(rules, f, TABLE), ACT.ReachFor) == [
        (("person2", "hand2", "cup"), 0, 9),
        (("person3", "hand3", "cup"), 0, 9),
    ]


def test_open_facts(rules) -> None:
    # the touch is still holding at the end of the data: reach_for is derived, and open
    f = facts(
        (QS.Approaching, ("hand1", "bread"), 0, 10),
        (QS.Touches, ("hand1", "bread"), 10, 30, True),
    )
    ev = evaluate(rules, f, TABLE)
    assert found(ev, ACT.ReachFor) == [(("person1", "hand1", "bread"), 0, 30)]
    assert ev.derived.open_end[ev.of_type(str(ACT.ReachFor))].tolist() == [True]
    # an approach still open has an unknown end, so it does not (yet) meet anything
    g = facts(
        (QS.Approaching, ("hand1", "bread"), 0, 10, True),
        (QS.Touches, ("hand1", "bread"), 10, 10),
    )
    assert found(evaluate(rules, g, TABLE), ACT.ReachFor) == []


# --- grasping, pick_up (fixpoint), put_down, pass_over --------------------------------------


@pytest.mark.parametrize(("length", "expected"), [(14, 0), (15, 1)])
def test_grasping_minimum_duration(rules, length, expected) -> None:
    f = facts((QS.Touches, ("hand1", "bread"), 100, 100 + length))
    assert len(found(evaluate(rules, f, TABLE), ACT.Grasping)) == expected


def test_a_hand_resting_on_the_table_neither_reaches_for_nor_grasps_it(rules) -> None:
    """act:variableNotClass act:Furniture on the patient of reach_for and grasping: the same
    approach and touch that make a reach for and a grasp of the cup make none of the table."""
    for target, expected in (("cup", 1), ("table", 0)):
        f = facts(
            (QS.Approaching, ("hand1", target), 0, 20),
            (QS.Touches, ("hand1", target), 20, 80),
        )
        ev = evaluate(rules, f, TABLE)
        assert len(found(ev, ACT.ReachFor)) == expected, target
        assert len(found(ev, ACT.Grasping)) == expected, target


def test_pick_up_builds_on_grasping(rules) -> None:
    f = facts(
        (QS.Touches, ("hand1", "bread"), 10, 60),
        (QS.Attached, ("bread", "hand1"), 25, 55),
        (ACT.MovingUp, ("bread",), 30, 40),
        (ACT.MovingUp, ("bread",), 70, 80),  # lifted again later, not while held
    )
    ev = evaluate(rules, f, TABLE)
    assert found(ev, ACT.Grasping) == [(("person1", "hand1", "bread"), 10, 60)]
    assert found(ev, ACT.PickUp) == [(("person1", "hand1", "bread"), 10, 40)]
    grasp_id = int(ev.derived.fact_id[ev.of_type(str(ACT.Grasping))[0]])
    assert grounding_of(ev, ACT.PickUp) == {"attached": [1], "grasp": [grasp_id], "lift": [2]}
    # no upward movement: grasped but not picked up
    no_lift = facts(
        (QS.Touches, ("hand1", "bread"), 10, 60), (QS.Attached, ("bread", "hand1"), 25, 55)
    )
    assert found(evaluate(rules, no_lift, TABLE), ACT.PickUp) == []


def test_put_down(rules) -> None:
    f = facts(
        (QS.Attached, ("bread", "hand1"), 0, 30),
        (ACT.MovingDown, ("bread",), 10, 30),
        (QS.ExternallyConnectedTo, ("bread", "board"), 30, 80),
        (QS.DisconnectedFrom, ("hand1", "bread"), 35, 100),
    )
    ev = evaluate(rules, f, TABLE)
    assert found(ev, ACT.PutDown) == [(("person1", "hand1", "bread", "board"), 0, 35)]
    assert grounding_of(ev, ACT.PutDown) == {
        "carry": [0],
        "lower": [1],
        "release": [3],
        "support": [2],
    }
    # the hand lets go only after the object left the board again: not a put down
    late = facts(
        (QS.Attached, ("bread", "hand1"), 0, 30),
        (ACT.MovingDown, ("bread",), 10, 30),
        (QS.ExternallyConnectedTo, ("bread", "board"), 30, 34),
        (QS.DisconnectedFrom, ("hand1", "bread"), 35, 100),
    )
    assert found(evaluate(rules, late, TABLE), ACT.PutDown) == []


def test_pass_over(rules) -> None:
    f = facts(
        (QS.Attached, ("cup", "hand1"), 0, 20),
        (QS.Touches, ("hand1", "cup"), 0, 30),
        (QS.Touches, ("hand2", "cup"), 20, 60),
        (QS.Attached, ("cup", "hand2"), 30, 60),
    )
    ev = evaluate(rules, f, TABLE)
    assert found(ev, ACT.PassOver) == [(("person1", "person2", "cup"), 0, 60)]
    assert grounding_of(ev, ACT.PassOver) == {"give": [0], "hold1": [1], "hold2": [2], "take": [3]}
    # from one hand of person1 to the other: not a pass over (the persons must differ)
    same = facts(
        (QS.Attached, ("cup", "hand1"), 0, 20),
        (QS.Touches, ("hand1", "cup"), 0, 30),
        (QS.Touches, ("hand1l", "cup"), 20, 60),
        (QS.Attached, ("cup", "hand1l"), 30, 60),
    )
    assert found(evaluate(rules, same, TABLE), ACT.PassOver) == []


# --- floor plan: moves_into, moves_out_of, passes -------------------------------------------


@pytest.mark.parametrize(("gap", "expected"), [(0, 1), (30, 1), (31, 0)])
def test_moves_into_and_out_of(rules, gap, expected) -> None:
    f = facts(
        (QS.DisconnectedFrom, ("person1", "room1"), 0, 50),
        (QS.TangentialProperPartOf, ("person1", "room1"), 50 + gap, 55 + gap),
        (QS.NonTangentialProperPartOf, ("person1", "room1"), 55 + gap, 100),
        (QS.ExternallyConnectedTo, ("person1", "room1"), 100 + gap, 200),
    )
    ev = evaluate(rules, f, TABLE)
    into = [(("person1", "room1"), 0, 100)] if expected else []
    out = [(("person1", "room1"), 50 + gap, 200)] if expected else []
    assert found(ev, ACT.MovesInto) == into
    assert found(ev, ACT.MovesOutOf) == out


def test_passes_requires_leaving_to_another_side(rules) -> None:
    through = facts(
        (QS.NonTangentialProperPartOf, ("person1", "room1"), 0, 100),
        (QS.NonTangentialProperPartOf, ("person1", "corridor2"), 100, 200),
        (QS.NonTangentialProperPartOf, ("person1", "room2"), 210, 300),  # 10 frames crossing
    )
    ev = evaluate(rules, through, TABLE)
    assert found(ev, ACT.Passes) == [(("person1", "corridor2"), 100, 200)]
    assert grounding_of(ev, ACT.Passes) == {"from": [0], "inside": [1], "to": [2]}
    back = facts(
        (QS.NonTangentialProperPartOf, ("person1", "room1"), 0, 100),
        (QS.NonTangentialProperPartOf, ("person1", "corridor2"), 100, 200),
        (QS.NonTangentialProperPartOf, ("person1", "room1"), 200, 300),
    )
    assert found(evaluate(rules, back, TABLE), ACT.Passes) == []


# --- a user's own interaction, data only ----------------------------------------------------


def test_extra_interaction_from_data_only() -> None:
    rules = load_definitions(DATA / "extra_interaction.ttl")
    retract = "http://example.org/extra#Retract"
    assert rules.roles_of(retract) == (str(QS.agent), str(QS.patient))
    f = facts(
        (QS.Touches, ("hand2", "cup"), 0, 10),
        (QS.Receding, ("hand2", "cup"), 10, 25),
        (QS.Touches, ("hand1", "cup"), 30, 40),
        (QS.Receding, ("hand1", "cup"), 41, 50),  # a gap: not a retract
    )
    assert found(evaluate(rules, f, TABLE), retract) == [(("person2", "cup"), 0, 25)]
    assert load_definitions().roles_of(retract) is None  # not shipped


# --- a cycle with progress runs to a fixpoint -----------------------------------------------

PREFIXES = """\
@prefix act: <https://w3id.org/scenekg/ontology/activities#> .
@prefix ex: <http://example.org/fixture#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix qs: <https://w3id.org/scenekg/ontology/qs#> .
"""

CHAIN = (
    PREFIXES
    + """
ex:Chain a owl:Class .
ex:ChainStart a act:InteractionDefinition ;
    act:defines ex:Chain ;
    act:roleBinding [ act:role qs:agent ; act:variable "H" ; act:position 0 ] ;
    act:condition [ act:conditionName "a" ; act:factType qs:Approaching ;
        act:argument [ act:role qs:subject ; act:variable "H" ] ] ;
    act:beginsWith "a" ; act:endsWith "a" .
ex:ChainStep a act:InteractionDefinition ;
    act:defines ex:Chain ;
    act:roleBinding [ act:role qs:agent ; act:variable "H" ; act:position 0 ] ;
    act:condition [ act:conditionName "so_far" ; act:factType ex:Chain ;
            act:argument [ act:role qs:agent ; act:variable "H" ] ] ,
        [ act:conditionName "next" ; act:factType qs:Approaching ;
            act:argument [ act:role qs:subject ; act:variable "H" ] ] ;
    act:temporalConstraint [ act:first "so_far" ; act:allenRelation qs:Meets ; act:second "next" ] ;
    act:beginsWith "so_far" ; act:endsWith "next" .
"""
)


def write(tmp_path: Path, text: str, name: str = "fixture.ttl") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_cycle_with_progress_runs_to_fixpoint(tmp_path) -> None:
    rules = load_definitions(write(tmp_path, CHAIN))
    assert any(rules.cyclic)
    f = facts(
        (QS.Approaching, ("hand1",), 0, 5),
        (QS.Approaching, ("hand1",), 5, 10),
        (QS.Approaching, ("hand1",), 10, 15),
    )
    ev = evaluate(rules, f, TABLE)
    spans = sorted((b, e) for _, b, e in found(ev, "http://example.org/fixture#Chain"))
    assert spans == [(0, 5), (0, 10), (0, 15), (5, 10), (5, 15), (10, 15)]
    assert ev.iterations > 2


# --- load errors name the offending term, the definition and the file ----------------------

REACH_LIKE = (
    PREFIXES
    + """
ex:Thing a owl:Class .
ex:Def a act:InteractionDefinition ;
    act:defines ex:Thing ;
    act:roleBinding [ act:role ROLE ; act:variable "H" ; act:position 0 ] ;
    act:condition [ act:conditionName "touch" ; act:factType FTYPE ;
        act:argument [ act:role ARGROLE ; act:variable "H" ] ] ;
    act:beginsWith "touch" ; act:endsWith END .
"""
)


def broken(role="qs:agent", ftype="qs:Touches", argrole="qs:subject", end='"touch"') -> str:
    return (
        REACH_LIKE.replace("ARGROLE", argrole)
        .replace("ROLE", role)
        .replace("FTYPE", ftype)
        .replace("END", end)
    )


def test_unknown_excluded_class_is_a_load_error(tmp_path) -> None:
    text = broken().replace(
        "act:beginsWith",
        'act:variableConstraint [ act:variable "H" ; act:variableNotClass ex:Nope ] ;\n'
        "    act:beginsWith",
    )
    with pytest.raises(DefinitionError, match=r"not_class\.ttl.*act:variableNotClass .*#Nope"):
        load_definitions(write(tmp_path, text, "not_class.ttl"))


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"ftype": "qs:Touchez"}, "undefined fluent type qs:Touchez"),
        ({"role": "qs:agnt"}, "undefined role qs:agnt"),
        ({"argrole": "qs:patient"}, "undefined role qs:patient"),
        ({"end": '"tuoch"'}, "undefined interval name 'tuoch'"),
    ],
)
def test_load_errors(tmp_path, kwargs, needle) -> None:
    assert "ex:Def" not in needle
    path = write(tmp_path, broken(), "good.ttl")
    load_definitions(path)  # the unbroken fixture loads
    path = write(tmp_path, broken(**kwargs), "broken_definition.ttl")
    with pytest.raises(DefinitionError) as caught:
        load_definitions(path)
    message = str(caught.value)
    assert needle in message
    assert "broken_definition.ttl" in message
    assert "http://example.org/fixture#Def" in message


def test_unknown_interval_in_temporal_constraint(tmp_path) -> None:
    text = CHAIN.replace('act:first "so_far"', 'act:first "sofar"')
    with pytest.raises(DefinitionError, match=r"fixture\.ttl.*ChainStep.*'sofar'"):
        load_definitions(write(tmp_path, text))


def test_unbounded_before_is_refused(tmp_path) -> None:
    text = CHAIN.replace("act:allenRelation qs:Meets", "act:allenRelation qs:Before")
    with pytest.raises(DefinitionError, match="act:maxGapFrames"):
        load_definitions(write(tmp_path, text))


def test_cycle_without_progress_is_rejected(tmp_path) -> None:
    text = (
        PREFIXES
        + """
ex:A a owl:Class .
ex:B a owl:Class .
ex:DefA a act:InteractionDefinition ;
    act:defines ex:A ;
    act:roleBinding [ act:role qs:agent ; act:variable "H" ; act:position 0 ] ;
    act:condition [ act:conditionName "b" ; act:factType ex:B ;
        act:argument [ act:role qs:agent ; act:variable "H" ] ] ;
    act:beginsWith "b" ; act:endsWith "b" .
ex:DefB a act:InteractionDefinition ;
    act:defines ex:B ;
    act:roleBinding [ act:role qs:agent ; act:variable "H" ; act:position 0 ] ;
    act:condition [ act:conditionName "a" ; act:factType ex:A ;
        act:argument [ act:role qs:agent ; act:variable "H" ] ] ;
    act:beginsWith "a" ; act:endsWith "a" .
"""
    )
    path = write(tmp_path, text, "cycle.ttl")
    with pytest.raises(DefinitionError) as caught:
        load_definitions(path)
    message = str(caught.value)
    assert "cyclic without progress" in message
    assert "cycle.ttl" in message
    assert "<http://example.org/fixture#A> → <http://example.org/fixture#B>" in message or (
        "<http://example.org/fixture#B> → <http://example.org/fixture#A>" in message
    )


def test_definition_in_an_extra_file_sees_the_shipped_classes() -> None:
    # the shipped files alone, explicitly: same rule set as the default
    assert load_definitions(ontology=ontology_files()).defined_classes == (
        load_definitions().defined_classes
    )


# --- the join step ------------------------------------------------------------------------


def test_join_condition_agrees_with_all_pairs() -> None:
    rng = np.random.default_rng(7)
    n = 300
    lb = rng.integers(0, 200, n)
    le = lb + rng.integers(1, 30, n)
    rb = rng.integers(0, 200, n)
    re = rb + rng.integers(1, 30, n)
    lk, rk = rng.integers(0, 3, n), rng.integers(0, 3, n)
    lo, ro = np.zeros(n, bool), np.zeros(n, bool)
    from kg.grounding.time.allen import relate_intervals

    codes = relate_intervals(lb[:, None], le[:, None], rb[None, :], re[None, :])
    same = lk[:, None] == rk[None, :]
    for rels in ({2}, {0, 2}, {4, 6, 8}, {1}, {10, 11, 12}, {3, 7, 9, 5}):
        got = join_condition((lk, lb, le, lo), (rk, rb, re, ro), frozenset(rels), max_gap=12)
        want = same & np.isin(codes, list(rels))
        gap_b = (rb[None, :] - le[:, None]) > 12
        gap_bi = (lb[:, None] - re[None, :]) > 12
        want &= ~((codes == 0) & gap_b) & ~((codes == 1) & gap_bi)
        assert sorted(zip(*got, strict=True)) == sorted(zip(*np.nonzero(want), strict=True))
