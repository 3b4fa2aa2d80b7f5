"""The worked examples of the rule language (``docs/examples/*.ttl``) on small synthetic
episodes, with answers written out by hand from ``docs/rule-language.md``; RTEC's manual
examples of ``union_all`` / ``intersect_all`` / ``relative_complement_all`` as fluent
definitions; and seeded property tests against a frame-by-frame reference.

Conventions (``docs/rule-language.md``): frames are integers, intervals ``[b, e)``; an open
interval is still holding when the data ended (``n_frames``). A simple fluent initiated at T
starts at T + 1 and terminated at T ends at T + 1; a start and an end at one frame: the end
wins; a start while it holds is ignored. Expected rows are ``(argument names, begin, end,
open)``.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from factbuilders import entity_table, fact_table

from kg.base.vocab import ACT, QS
from kg.grounding.rules.interactions import evaluate, load_definitions
from kg.grounding.rules.quantities import QuantitySeries

EXAMPLES = Path(__file__).resolve().parent.parent / "docs" / "examples"


def ns(example: str) -> str:
    """The namespace of an example file's own classes."""
    return f"https://w3id.org/scenekg/examples/{example}#"


@functools.cache
def example_rules(example: str):
    return load_definitions(EXAMPLES / f"{example}.ttl")


class Episode:
    """Entities and fact rows of one synthetic episode; fact ids are the row numbers."""

    def __init__(self, entities: dict) -> None:
        self.entities = {k: (v, None) for k, v in entities.items()}
        self.names = tuple(entities)
        self.table = entity_table(self.entities)
        self.rows: list[tuple] = []

    def fact(self, cls, args, begin, end, open_=False) -> int:
        """An interval fact; returns its id."""
        self.rows.append((cls, tuple(args), begin, end, open_))
        return len(self.rows) - 1

    def event(self, cls, args, t) -> int:
        """An instantaneous event at frame ``t`` (given as ``[t, t + 1)``); returns its id."""
        return self.fact(cls, args, t, t + 1)

    def facts(self):
        return fact_table(self.names, *self.rows)

    def evaluate(self, rules, n_frames, **kwargs):
        return evaluate(rules, self.facts(), self.table, n_frames=n_frames, **kwargs)


def derived(ev, cls, names) -> list[tuple]:
    """``(argument names, begin, end, open)`` of the derived rows of ``cls``, sorted."""
    d = ev.derived
    out = [
        (
            tuple(names[a] for a in d.args[i] if a >= 0),
            int(d.begin[i]),
            int(d.end[i]),
            bool(d.open_end[i]),
        )
        for i in ev.of_type(str(cls))
    ]
    return sorted(out)


def grounding(ev, cls, names, args, begin) -> dict[str, list[int]]:
    """Condition name -> sorted source fact ids of the derived row of ``cls`` with these
    arguments and begin."""
    d, g = ev.derived, ev.grounding
    hits = [
        i
        for i in ev.of_type(str(cls))
        if tuple(names[a] for a in d.args[i] if a >= 0) == tuple(args) and d.begin[i] == begin
    ]
    assert len(hits) == 1, hits
    out: dict[str, set[int]] = {}
    for e in np.flatnonzero(g.derived == d.fact_id[hits[0]]):
        out.setdefault(g.condition_names[g.condition[e]], set()).add(int(g.source[e]))
    return {k: sorted(v) for k, v in out.items()}


# --------------------------------------------------------------------------------------------
# person_present.ttl: inertia
# --------------------------------------------------------------------------------------------


def test_person_present_inertia() -> None:
    ex = ns("person_present")
    appear, disappear, present = ex + "Appear", ex + "Disappear", ex + "PersonPresent"
    ep = Episode(
        {"person1": QS.Person, "person2": QS.Person, "person3": QS.Person, "bag": QS.PhysicalObject}
    )
    a2 = ep.event(appear, ["person1"], 2)
    ep.event(appear, ["person1"], 5)  # while present: ignored
    d10 = ep.event(disappear, ["person1"], 10)
    ep.event(appear, ["person1"], 15)  # with a disappearance at the same frame: the end wins
    ep.event(disappear, ["person1"], 15)
    a20 = ep.event(appear, ["person1"], 20)
    ep.event(appear, ["person1"], 25)  # both again at one frame, now while present: it ends
    d25 = ep.event(disappear, ["person1"], 25)
    a30 = ep.event(appear, ["person1"], 30)  # never disappears: open at the end of the data
    ep.event(appear, ["person2"], 30)
    ep.event(disappear, ["person2"], 39)  # at the last frame: closed, ends at the data end
    ep.event(appear, ["person3"], 39)  # at the last frame: it would hold only after the data
    rng = np.random.default_rng(14)
    for t in rng.choice(40, size=8, replace=False).tolist():  # not a person: no effect
        ep.event(appear if t % 2 else disappear, ["bag"], t)
    ev = ep.evaluate(example_rules("person_present"), 40)
    assert derived(ev, present, ep.names) == [
        (("person1",), 3, 11, False),
        (("person1",), 21, 26, False),
        (("person1",), 31, 40, True),
        (("person2",), 31, 40, False),
    ]
    # grounded in the event that opened the interval (not the ignored one) and the one that
    # closed it; an open interval only in its initiation
    assert grounding(ev, present, ep.names, ["person1"], 3) == {
        "appear": [a2],
        "disappear": [d10],
    }
    assert grounding(ev, present, ep.names, ["person1"], 21) == {
        "appear": [a20],
        "disappear": [d25],
    }
    assert grounding(ev, present, ep.names, ["person1"], 31) == {"appear": [a30]}
    # without n_frames the data ends at the largest end of the facts (40, the last event)
    ev = evaluate(example_rules("person_present"), ep.facts(), ep.table)
    assert derived(ev, present, ep.names)[-2] == (("person1",), 31, 40, True)


# --------------------------------------------------------------------------------------------
# leaving_object.ttl: inertia with holdsAt conditions at the event
# --------------------------------------------------------------------------------------------


def test_leaving_object_holds_at_the_event_frame() -> None:
    ex = ns("leaving_object")
    leaving = ex + "LeavingObject"
    ep = Episode(
        {
            "person1": QS.Person,
            "person2": QS.Person,
            "bag": QS.PhysicalObject,
            "box": QS.PhysicalObject,
        }
    )
    rest_bag = ep.fact(ex + "AtRest", ["bag"], 8, 30)
    near1 = ep.fact(ex + "Near", ["person1", "bag"], 5, 11)  # holds at 10 (b <= t < e)
    ep.fact(ex + "Near", ["person1", "bag"], 22, 24)  # ends at 24: not at 24
    near2 = ep.fact(ex + "Near", ["person2", "bag"], 24, 27)  # begins at 24: holds at 24
    ep.event(ex + "Appear", ["bag"], 7)  # not at rest yet (it begins at 8): nothing
    a10 = ep.event(ex + "Appear", ["bag"], 10)
    up20 = ep.event(ex + "PickedUp", ["bag"], 20)
    a24 = ep.event(ex + "Appear", ["bag"], 24)
    gone28 = ep.event(ex + "Disappear", ["bag"], 28)
    ep.fact(ex + "AtRest", ["box"], 30, 40, True)
    ep.fact(ex + "Near", ["person1", "box"], 30, 40, True)
    ep.fact(ex + "Near", ["person2", "box"], 31, 40, True)
    ep.event(ex + "Appear", ["box"], 32)  # near both persons: left by both
    ep.event(ex + "Appear", ["box"], 35)  # while holding: ignored
    ev = ep.evaluate(example_rules("leaving_object"), 40)
    assert derived(ev, leaving, ep.names) == [
        (("person1", "bag"), 11, 21, False),
        (("person1", "box"), 33, 40, True),
        (("person2", "bag"), 25, 29, False),
        (("person2", "box"), 33, 40, True),
    ]
    assert grounding(ev, leaving, ep.names, ["person1", "bag"], 11) == {
        "appear": [a10],
        "at_rest": [rest_bag],
        "near": [near1],
        "picked_up": [up20],
    }
    assert grounding(ev, leaving, ep.names, ["person2", "bag"], 25) == {
        "appear": [a24],
        "at_rest": [rest_bag],
        "disappear": [gone28],
        "near": [near2],
    }


# --------------------------------------------------------------------------------------------
# moving_not_running.ttl: negation
# --------------------------------------------------------------------------------------------


def test_moving_not_running_negation() -> None:
    ex = ns("moving_not_running")
    strolling = ex + "Strolling"
    ep = Episode(
        {
            "person1": QS.Person,
            "person2": QS.Person,
            "person3": QS.Person,
            "cart": QS.PhysicalObject,
            "box": QS.PhysicalObject,
        }
    )
    m1 = ep.fact(ex + "InMotion", ["person1"], 0, 30)
    r1 = ep.fact(ex + "Running", ["person1"], 5, 12)
    push_cart = ep.fact(ex + "Pushing", ["person1", "cart"], 20, 25)
    push_box = ep.fact(ex + "Pushing", ["person1", "box"], 23, 27)  # any object: united
    m2 = ep.fact(ex + "InMotion", ["person2"], 30, 40, True)
    r2 = ep.fact(ex + "Running", ["person2"], 35, 40, True)
    ep.fact(ex + "Pushing", ["person2", "cart"], 0, 10)  # not while person2 moves
    ep.fact(ex + "InMotion", ["person3"], 0, 10)
    ep.fact(ex + "Running", ["person3"], 0, 10)  # runs throughout: never strolls
    ev = ep.evaluate(example_rules("moving_not_running"), 40)
    assert derived(ev, strolling, ep.names) == [
        (("person1",), 0, 5, False),
        (("person1",), 12, 20, False),
        (("person1",), 27, 30, False),
        (("person2",), 30, 35, False),  # the open running cuts the open motion: closed
    ]
    # each piece: the moving fact, and the except facts that bound it
    g = functools.partial(grounding, ev, strolling, ep.names)
    assert g(["person1"], 0) == {"moving": [m1], "running": [r1]}
    assert g(["person1"], 12) == {"moving": [m1], "pushing": [push_cart], "running": [r1]}
    assert g(["person1"], 27) == {"moving": [m1], "pushing": [push_box]}
    assert g(["person2"], 30) == {"moving": [m2], "running": [r2]}


# --------------------------------------------------------------------------------------------
# meeting.ttl: two definitions of one class, united
# --------------------------------------------------------------------------------------------


def test_meeting_merged_disjunction() -> None:
    ex = ns("meeting")
    meeting = ex + "Meeting"
    ep = Episode({"p1": QS.Person, "p2": QS.Person})
    near = ep.fact(ex + "Near", ["p1", "p2"], 0, 40, True)
    act1 = ep.fact(ex + "Active", ["p1"], 5, 15)
    ina1 = ep.fact(ex + "Inactive", ["p1"], 15, 25)  # meets the active one: one meeting
    act2 = ep.fact(ex + "Active", ["p1"], 30, 35)
    ina2 = ep.fact(ex + "Inactive", ["p1"], 33, 40, True)  # overlaps it: one, open
    ep.fact(ex + "Active", ["p2"], 0, 10)  # p2 is near nobody
    ev = ep.evaluate(example_rules("meeting"), 40)
    assert derived(ev, meeting, ep.names) == [
        (("p1", "p2"), 5, 25, False),
        (("p1", "p2"), 30, 40, True),
    ]
    g = functools.partial(grounding, ev, meeting, ep.names)
    assert g(["p1", "p2"], 5) == {"active": [act1], "inactive": [ina1], "near": [near]}
    assert g(["p1", "p2"], 30) == {"active": [act2], "inactive": [ina2], "near": [near]}


# --------------------------------------------------------------------------------------------
# stops_walking.ttl: start / end events and notHoldsAt
# --------------------------------------------------------------------------------------------


def test_stops_walking_events() -> None:
    ex = ns("stops_walking")
    walking, running, stopped = ex + "Walking", ex + "Running", ex + "Stopped"
    ep = Episode({f"person{i}": QS.Person for i in range(1, 6)})
    w1 = ep.fact(walking, ["person1"], 0, 10)  # ends (becomes false) at 10
    w2 = ep.fact(walking, ["person1"], 20, 30)
    w3 = ep.fact(walking, ["person1"], 35, 40, True)  # open: no end event
    ep.fact(walking, ["person2"], 0, 8)  # ends at 8, where running begins: not stopped
    ep.fact(running, ["person2"], 8, 15)
    w5 = ep.fact(walking, ["person2"], 15, 20)
    r6 = ep.fact(running, ["person2"], 25, 30)  # its start terminates
    ep.fact(walking, ["person3"], 30, 40)  # closed at the data end: ends at 40, starts at 41
    ep.fact(walking, ["person4"], 5, 40, True)
    ep.fact(walking, ["person5"], 2, 12)  # running ends at 12 too: it no longer holds at 12
    ep.fact(running, ["person5"], 5, 12)
    ev = ep.evaluate(example_rules("stops_walking"), 40)
    assert derived(ev, stopped, ep.names) == [
        (("person1",), 11, 21, False),
        (("person1",), 31, 36, False),
        (("person2",), 21, 26, False),
        (("person5",), 13, 40, True),
    ]
    g = functools.partial(grounding, ev, stopped, ep.names)
    assert g(["person1"], 11) == {"stops": [w1], "walks": [w2]}
    assert g(["person1"], 31) == {"stops": [w2], "walks": [w3]}
    assert g(["person2"], 21) == {"runs": [r6], "stops": [w5]}


# --------------------------------------------------------------------------------------------
# close_pairs.ttl: ordered pairs, two thresholds of one quantity
# --------------------------------------------------------------------------------------------


def test_close_pairs_thresholds_and_ordered_pairs() -> None:
    ex = ns("close_pairs")
    ep = Episode({"anna": QS.Person, "bob": QS.Person, "carl": QS.Person, "dog": QS.PhysicalObject})
    nan = np.nan
    rng = np.random.default_rng(14)
    values = np.stack(
        [
            [40, 34, 30, 25, 20, 25.5, 34, nan, 10, 10],  # (bob, anna): measured reversed
            [nan] * 10,  # (anna, carl): never measured
            [34.0] * 10,  # (bob, carl): exactly 34 throughout
            rng.uniform(0, 50, 10),  # (anna, dog): not a person
        ],
        axis=1,
    )
    pairs = np.array([[1, 0], [0, 2], [1, 2], [0, 3]])
    series = QuantitySeries(str(ACT.Distance), values, pairs, "px")
    rules = example_rules("close_pairs")
    ev = ep.evaluate(rules, 10, quantities=[series])
    assert derived(ev, ex + "Close", ep.names) == [
        (("anna", "bob"), 3, 5, False),  # 25 is within 25 (inclusive), 25.5 is not
        (("anna", "bob"), 8, 10, True),
    ]
    assert derived(ev, ex + "Near", ep.names) == [
        (("anna", "bob"), 1, 7, False),  # 34 is within 34; NaN at 7 is not within
        (("anna", "bob"), 8, 10, True),
        (("bob", "carl"), 0, 10, True),
    ]
    # one table of threshold runs per bound, recorded with the parameters
    assert sorted(set(ev.measured.types)) == [
        f"{ACT.Distance}?atMost=25",
        f"{ACT.Distance}?atMost=34",
    ]
    used = ev.parameters["definitions"]
    assert used[ex + "CloseDefinition"]["threshold within25"]["atMost"] == 25.0
    assert used[ex + "NearDefinition"]["threshold within34"]["unit"] == "px"


# --------------------------------------------------------------------------------------------
# location.ttl: a multi-valued simple fluent
# --------------------------------------------------------------------------------------------


def test_location_multi_valued() -> None:
    ex = ns("location")
    enters, leaves, in_room = ex + "Enters", ex + "LeavesBuilding", ex + "InRoom"
    rooms = {"kitchen": ACT.Room, "hall": ACT.Room, "office": ACT.Room}
    ep = Episode({"person1": QS.Person, "person2": QS.Person, "person3": QS.Person, **rooms})
    k2 = ep.event(enters, ["person1", "kitchen"], 2)
    h10 = ep.event(enters, ["person1", "hall"], 10)  # ends kitchen, starts hall
    ep.event(enters, ["person1", "hall"], 15)  # the value it has: nothing changes
    out20 = ep.event(leaves, ["person1"], 20)  # ends whatever value holds
    ep.event(enters, ["person1", "kitchen"], 39)  # at the last frame: after the data
    ep.event(enters, ["person2", "kitchen"], 30)  # two rooms at one frame: neither
    ep.event(enters, ["person2", "hall"], 30)
    ep.event(enters, ["person2", "office"], 35)
    o5 = ep.event(enters, ["person3", "office"], 5)
    k39 = ep.event(enters, ["person3", "kitchen"], 39)  # ends office at the data end
    ev = ep.evaluate(example_rules("location"), 40)
    assert derived(ev, in_room, ep.names) == [
        (("person1", "hall"), 11, 21, False),
        (("person1", "kitchen"), 3, 11, False),
        (("person2", "office"), 36, 40, True),
        (("person3", "office"), 6, 40, False),
    ]
    g = functools.partial(grounding, ev, in_room, ep.names)
    assert g(["person1", "kitchen"], 3) == {"enters": [k2, h10]}
    assert g(["person1", "hall"], 11) == {"enters": [h10], "leaves": [out20]}
    assert g(["person3", "office"], 6) == {"enters": [o5, k39]}


# --------------------------------------------------------------------------------------------
# seconds.ttl: durations and gaps in seconds
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("rate", "min_frames", "gap_frames", "waiting", "hesitation"),
    [
        (25.0, 13, 5, [(20, 33), (40, 54), (60, 75), (80, 96)], [(0, 20)]),
        (30.0, 15, 6, [(60, 75), (80, 96)], [(0, 20), (15, 30)]),
    ],
)
def test_seconds_at_two_rates(rate, min_frames, gap_frames, waiting, hesitation) -> None:
    ex = ns("seconds")
    ep = Episode({"person1": QS.Person, "person2": QS.Person})
    for b, e in [(0, 12), (20, 33), (40, 54), (60, 75), (80, 96)]:  # 12, 13, 14, 15, 16 frames
        ep.fact(ex + "Standing", ["person1"], b, e)
    ep.fact(ex + "Standing", ["person1"], 97, 100, True)  # open: kept, its length unknown
    for b, e in [(0, 10), (15, 20), (26, 30), (37, 40)]:  # gaps of 5, 6 and 7 frames
        ep.fact(ex + "Walking", ["person2"], b, e)
    ev = ep.evaluate(example_rules("seconds"), 100, rate_hz=rate)
    assert derived(ev, ex + "Waiting", ep.names) == [
        *((("person1",), b, e, False) for b, e in waiting),
        (("person1",), 97, 100, True),
    ]
    assert derived(ev, ex + "Hesitation", ep.names) == [
        (("person2",), b, e, False) for b, e in hesitation
    ]
    used = ev.parameters
    assert used["rate_hz"] == rate
    assert used["definitions"][ex + "WaitingDefinition"] == {
        "minDurationSeconds": 0.5,
        "minDurationFrames": min_frames,
    }
    assert used["definitions"][ex + "HesitationDefinition"] == {
        "maxGapSeconds walk1-walk2": 0.2,
        "maxGapFrames walk1-walk2": gap_frames,
    }


def test_seconds_without_a_rate_is_an_error_naming_the_definition() -> None:
    ep = Episode({"person1": QS.Person})
    ep.fact(ns("seconds") + "Standing", ["person1"], 0, 20)
    with pytest.raises(ValueError, match=r"seconds\.ttl: definition <.*seconds#\w+Definition>"):
        ep.evaluate(example_rules("seconds"), 20)


# --------------------------------------------------------------------------------------------
# RTEC's manual examples, as fluent definitions over input fluents
# --------------------------------------------------------------------------------------------

PREFIXES = """\
@prefix act: <https://w3id.org/scenekg/ontology/activities#> .
@prefix ex: <http://example.org/rules#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix qs: <https://w3id.org/scenekg/ontology/qs#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""
EX = "http://example.org/rules#"


def unary(name: str, var: str = "X") -> str:
    """A condition node on ``ex:{name}`` with its subject bound to ``var``."""
    return (
        f'[ act:conditionName "{name.lower()}" ; act:factType ex:{name} ; '
        f'act:argument [ act:role qs:subject ; act:variable "{var}" ] ]'
    )


def fluent_definition(
    iri: str, cls: str, conditions: list[str], excepts: list[str] = (), roles: str = ""
) -> str:
    roles = roles or '[ act:role qs:subject ; act:variable "X" ; act:position 0 ]'
    text = (
        f"ex:{iri} a act:FluentDefinition ; act:defines ex:{cls} ;\n"
        f"    act:roleBinding {roles} ;\n"
        f"    act:condition {' , '.join(conditions)}"
    )
    if excepts:
        text += f" ;\n    act:except {' , '.join(excepts)}"
    return text + " .\n"


RTEC_MANUAL = (
    PREFIXES
    + "".join(f"ex:{c} a owl:Class ; rdfs:subClassOf act:InputFluent .\n" for c in "ABC")
    + "".join(f"ex:{c} a owl:Class ; rdfs:subClassOf qs:Fluent .\n" for c in "UIR")
    + fluent_definition("U1", "U", [unary("A")])
    + fluent_definition("U2", "U", [unary("B")])
    + fluent_definition("I1", "I", [unary("A"), unary("B")])
    + fluent_definition("R1", "R", [unary("A")], [unary("B"), unary("C")])
)


def rtec_case(tmp_path, a, b, c=()) -> dict[str, list[tuple[int, int]]]:
    path = tmp_path / "rtec_manual.ttl"
    path.write_text(RTEC_MANUAL, encoding="utf-8")
    ep = Episode({"x": QS.PhysicalObject})
    for cls, spans in (("A", a), ("B", b), ("C", c)):
        for begin, end in spans:
            ep.fact(EX + cls, ["x"], begin, end)
    ev = ep.evaluate(load_definitions(path), 60)
    out = {}
    for cls in ("U", "I", "R"):
        rows = derived(ev, EX + cls, ep.names)
        assert all(not o for *_, o in rows)
        out[cls] = [(b, e) for _, b, e, _ in rows]
    return out


def test_rtec_manual_union_all(tmp_path) -> None:
    # union_all([[(5,20),(26,30)],[(28,35)]]) = [(5,20),(26,35)]
    assert rtec_case(tmp_path, [(5, 20), (26, 30)], [(28, 35)])["U"] == [(5, 20), (26, 35)]


def test_rtec_manual_intersect_all(tmp_path) -> None:
    # intersect_all([[(26,31)],[(21,26),(30,40)]]) = [(30,31)]
    assert rtec_case(tmp_path, [(26, 31)], [(21, 26), (30, 40)])["I"] == [(30, 31)]


def test_rtec_manual_relative_complement_all(tmp_path) -> None:
    # relative_complement_all([(5,20),(26,50)], [[(1,4),(18,22)],[(28,35)]])
    #   = [(5,18),(26,28),(35,50)]
    out = rtec_case(tmp_path, [(5, 20), (26, 50)], [(1, 4), (18, 22)], [(28, 35)])
    assert out["R"] == [(5, 18), (26, 28), (35, 50)]


# --------------------------------------------------------------------------------------------
# Property tests against a frame-by-frame reference
# --------------------------------------------------------------------------------------------


def runs(frames: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``[b, e)`` of True in a bool array."""
    padded = np.concatenate([[False], frames, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def reference_rows(frames: np.ndarray, n: int) -> list[tuple[int, int, bool]]:
    """The intervals of a fluent given per frame on ``0 … n``: frame ``n`` stands for "after
    the data" (true there: the interval still holds, it is open). A run only after the data is
    not reported."""
    return [(b, e, bool(frames[n]) and e == n) for b, e in runs(frames[:n])]


def random_fluent(rng, n: int) -> tuple[np.ndarray, list[tuple[int, int, bool]]]:
    """A random input fluent: per frame on ``0 … n`` (frame n: open) and its facts (one per
    maximal run; a run reaching the data end is open or closed at random)."""
    frames = np.zeros(n + 1, dtype=bool)
    frames[:n] = rng.random(n) < rng.uniform(0.2, 0.8)
    facts = []
    for b, e in runs(frames[:n]):
        open_ = e == n and bool(rng.random() < 0.6)
        frames[n] |= open_
        facts.append((b, e, open_))
    return frames, facts


def binary(name: str, s: str, o: str) -> str:
    return (
        f'[ act:conditionName "{name.lower()}" ; act:factType ex:{name} ; '
        f'act:argument [ act:role qs:subject ; act:variable "{s}" ] , '
        f'[ act:role qs:object ; act:variable "{o}" ] ]'
    )


SIMPLE = (
    PREFIXES
    + f"""
ex:Start a owl:Class ; rdfs:subClassOf act:InstantEvent .
ex:Stop a owl:Class ; rdfs:subClassOf act:InstantEvent .
ex:C a owl:Class ; rdfs:subClassOf act:InputFluent .
ex:D a owl:Class ; rdfs:subClassOf act:InputFluent .
ex:W a owl:Class ; rdfs:subClassOf act:InputFluent .
ex:F a owl:Class ; rdfs:subClassOf qs:Fluent .
ex:FDefinition a act:SimpleFluentDefinition ; act:defines ex:F ;
    act:roleBinding [ act:role qs:subject ; act:variable "P" ; act:position 0 ] ;
    act:initiatedBy [ act:event {unary("Start", "P")} ;
            act:holdsAt {unary("C", "P")} ; act:notHoldsAt {unary("D", "P")} ] ,
        [ act:event [ act:conditionName "w_end" ; act:factType ex:W ; act:eventOf act:EndOf ;
            act:argument [ act:role qs:subject ; act:variable "P" ] ] ] ;
    act:terminatedBy [ act:event {unary("Stop", "P")} ] ,
        [ act:event [ act:conditionName "d_start" ; act:factType ex:D ; act:eventOf act:StartOf ;
            act:argument [ act:role qs:subject ; act:variable "P" ] ] ] .
ex:Grab a owl:Class ; rdfs:subClassOf act:InstantEvent .
ex:Drop a owl:Class ; rdfs:subClassOf act:InstantEvent .
ex:Lost a owl:Class ; rdfs:subClassOf act:InstantEvent .
ex:Holding a owl:Class ; rdfs:subClassOf qs:Fluent .
ex:HoldingDefinition a act:SimpleFluentDefinition ; act:defines ex:Holding ;
    act:roleBinding [ act:role qs:subject ; act:variable "P" ; act:position 0 ] ,
        [ act:role qs:object ; act:variable "O" ; act:position 1 ] ;
    act:initiatedBy [ act:event {binary("Grab", "P", "O")} ] ;
    act:terminatedBy [ act:event {binary("Drop", "P", "O")} ] ,
        [ act:event {unary("Stop", "P")} ] ,
        [ act:event {unary("Lost", "O")} ] .
"""
)


def inertia(init: np.ndarray, term: np.ndarray) -> np.ndarray:
    """RTEC's inertia frame by frame: holds at t + 1 iff (it holds at t or is initiated at t)
    and it is not terminated at t. Returns the fluent on frames ``0 … n``."""
    n = init.size
    holds = np.zeros(n + 1, dtype=bool)
    for t in range(n):
        holds[t + 1] = (holds[t] or init[t]) and not term[t]
    return holds


def test_simple_fluent_against_frame_by_frame_reference(tmp_path) -> None:
    path = tmp_path / "simple.ttl"
    path.write_text(SIMPLE, encoding="utf-8")
    rules = load_definitions(path)
    rng = np.random.default_rng(2015)
    people = ("p0", "p1")
    for _ in range(300):
        n = int(rng.integers(3, 20))
        ep = Episode(dict.fromkeys(people, QS.Person))
        expected = []
        for p in people:
            start = rng.random(n) < 0.2
            stop = rng.random(n) < 0.15
            c, c_facts = random_fluent(rng, n)
            d, d_facts = random_fluent(rng, n)
            _, w_facts = random_fluent(rng, n)
            for t in np.flatnonzero(start).tolist():
                ep.event(EX + "Start", [p], t)
            for t in np.flatnonzero(stop).tolist():
                ep.event(EX + "Stop", [p], t)
            for cls, fs in (("C", c_facts), ("D", d_facts), ("W", w_facts)):
                for b, e, o in fs:
                    ep.fact(EX + cls, [p], b, e, o)
            w_end = np.zeros(n, dtype=bool)  # end events within the data (a later one is
            for _, e, o in w_facts:  # an initiation after the data: it starts nothing)
                if not o and e < n:
                    w_end[e] = True
            d_start = np.zeros(n, dtype=bool)
            d_start[[b for b, _, _ in d_facts]] = True
            init = (start & c[:n] & ~d[:n]) | w_end
            holds = inertia(init, stop | d_start)
            expected += [((p,), *row) for row in reference_rows(holds, n)]
        # Holding(P, O): grab(P, O) initiates; drop(P, O), stop(P) and lost(O) terminate (the
        # last two leave a role variable unbound: they end it for every value of it)
        holding = []
        grab = rng.random((2, 2, n)) < 0.2
        drop = rng.random((2, 2, n)) < 0.1
        lost = rng.random((2, n)) < 0.08
        for i, p in enumerate(people):
            for j, o in enumerate(people):
                for t in np.flatnonzero(grab[i, j]).tolist():
                    ep.event(EX + "Grab", [p, o], t)
                for t in np.flatnonzero(drop[i, j]).tolist():
                    ep.event(EX + "Drop", [p, o], t)
        for j, o in enumerate(people):
            for t in np.flatnonzero(lost[j]).tolist():
                ep.event(EX + "Lost", [o], t)
        stops = {
            p: np.isin(np.arange(n), [r[2] for r in ep.rows if r[:2] == (EX + "Stop", (p,))])
            for p in people
        }
        for i, p in enumerate(people):
            for j, o in enumerate(people):
                holds = inertia(grab[i, j], drop[i, j] | stops[p] | lost[j])
                holding += [((p, o), *row) for row in reference_rows(holds, n)]
        ev = ep.evaluate(rules, n)
        assert derived(ev, EX + "F", ep.names) == sorted(expected), ep.rows
        assert derived(ev, EX + "Holding", ep.names) == sorted(holding), ep.rows


def test_multi_valued_fluent_against_frame_by_frame_reference() -> None:
    ex = ns("location")
    rules = example_rules("location")
    rooms = ("hall", "kitchen", "office")
    rng = np.random.default_rng(1986)
    for _ in range(300):
        n = int(rng.integers(3, 20))
        ep = Episode({"p0": QS.Person, "p1": QS.Person, **dict.fromkeys(rooms, ACT.Room)})
        expected = []
        for p in ("p0", "p1"):
            enters = rng.random((len(rooms), n)) < 0.15
            leaves = rng.random(n) < 0.1
            for r, t in zip(*np.nonzero(enters), strict=True):
                ep.event(ex + "Enters", [p, rooms[r]], int(t))
            for t in np.flatnonzero(leaves).tolist():
                ep.event(ex + "LeavesBuilding", [p], t)
            for r, room in enumerate(rooms):
                other = np.delete(enters, r, axis=0).any(axis=0)
                holds = inertia(enters[r], leaves | other)
                expected += [((p, room), *row) for row in reference_rows(holds, n)]
        ev = ep.evaluate(rules, n)
        assert derived(ev, ex + "InRoom", ep.names) == sorted(expected), ep.rows


BINARY_ROLES = (
    '[ act:role qs:subject ; act:variable "P" ; act:position 0 ] , '
    '[ act:role qs:object ; act:variable "Q" ; act:position 1 ]'
)


UNARY_ROLES = '[ act:role qs:subject ; act:variable "P" ; act:position 0 ]'
PAIR_ORDER = 'act:variableConstraint [ act:variable "P" ; act:precedes "Q" ] ;\n    act:condition'
FLUENTS = (
    PREFIXES
    + "".join(f"ex:{c} a owl:Class ; rdfs:subClassOf act:InputFluent .\n" for c in "ABCEK")
    + "ex:G a owl:Class ; rdfs:subClassOf qs:Fluent .\n"
    + "ex:H a owl:Class ; rdfs:subClassOf qs:Fluent .\n"
    # G(P) = A(P) and B(P), except E(P, X) for any X; or C(P) except A(P)
    + fluent_definition(
        "G1", "G", [unary("A", "P"), unary("B", "P")], [binary("E", "P", "X")], UNARY_ROLES
    )
    + fluent_definition("G2", "G", [unary("C", "P")], [unary("A", "P")], UNARY_ROLES)
    # H(P, Q), P before Q in name order: K(P, Q) and A(Q), except B(P), except C(Q)
    + fluent_definition(
        "H1",
        "H",
        [binary("K", "P", "Q"), unary("A", "Q")],
        [unary("B", "P"), unary("C", "Q")],
        BINARY_ROLES,
    ).replace("act:condition", PAIR_ORDER, 1)
)


def test_fluent_definitions_against_frame_by_frame_reference(tmp_path) -> None:
    path = tmp_path / "fluents.ttl"
    path.write_text(FLUENTS, encoding="utf-8")
    rules = load_definitions(path)
    rng = np.random.default_rng(2023)
    names = ("e0", "e1", "e2")
    for _ in range(300):
        n = int(rng.integers(2, 16))
        ep = Episode(dict.fromkeys(names, QS.PhysicalObject))
        frames: dict[tuple, np.ndarray] = {}
        for x in names:
            for cls, args, p in [
                *((cls, (x,), 0.7) for cls in "ABC"),
                *(("E", (x, y), 0.2) for y in names),
                *(("K", (x, y), 0.5) for y in names),
            ]:
                f = np.zeros(n + 1, dtype=bool)
                if rng.random() < p:
                    f, fs = random_fluent(rng, n)
                    for b, e, o in fs:
                        ep.fact(EX + cls, list(args), b, e, o)
                frames[(cls, *args)] = f
        expected_g, expected_h = [], []
        for p in names:
            a, b, c = (frames[(cls, p)] for cls in "ABC")
            any_e = np.any([frames[("E", p, x)] for x in names], axis=0)
            g = (a & b & ~any_e) | (c & ~a)
            expected_g += [((p,), *row) for row in reference_rows(g, n)]
            for q in names:
                if p < q:
                    h = frames[("K", p, q)] & frames[("A", q)] & ~b & ~frames[("C", q)]
                    expected_h += [((p, q), *row) for row in reference_rows(h, n)]
        ev = ep.evaluate(rules, n)
        assert derived(ev, EX + "G", ep.names) == sorted(expected_g), ep.rows
        assert derived(ev, EX + "H", ep.names) == sorted(expected_h), ep.rows
