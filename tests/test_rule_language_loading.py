"""Every check of ``docs/rule-language.md`` "Checked at load": a ``DefinitionError`` naming the
file, the definition and the reason, before anything is evaluated; and the two checks that
need the data (seconds without a frame rate, a quantity series in another unit), which
``evaluate`` refuses. The shipped definitions and the worked examples still load.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from factbuilders import entity_table, fact_table

from kg.base.vocab import ACT, QS
from kg.grounding.rules.definitions import DefinitionError, load_definitions
from kg.grounding.rules.interactions import evaluate
from kg.grounding.rules.quantities import QuantitySeries

EXAMPLES = Path(__file__).resolve().parent.parent / "docs" / "examples"
EX = "http://example.org/load#"

HEAD = """\
@prefix act: <https://w3id.org/scenekg/ontology/activities#> .
@prefix ex: <http://example.org/load#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix qs: <https://w3id.org/scenekg/ontology/qs#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
ex:A a owl:Class ; rdfs:subClassOf act:InputFluent .
ex:B a owl:Class ; rdfs:subClassOf act:InputFluent .
ex:Tick a owl:Class ; rdfs:subClassOf act:InstantEvent .
ex:F a owl:Class ; rdfs:subClassOf qs:Fluent .
ex:G a owl:Class ; rdfs:subClassOf qs:Fluent .
ex:I a owl:Class ; rdfs:subClassOf qs:Interaction .
"""

ROLE_X = '[ act:role qs:subject ; act:variable "X" ; act:position 0 ]'


def cond(name: str, cls: str, var: str = "X", role: str = "qs:subject", extra: str = "") -> str:
    """A condition node named ``name`` on ``cls`` with one argument."""
    return (
        f'[ act:conditionName "{name}" ; act:factType {cls} ; {extra}'
        f'act:argument [ act:role {role} ; act:variable "{var}" ] ]'
    )


def fluent(iri: str, cls: str, *conditions: str, excepts=(), roles: str = ROLE_X) -> str:
    text = (
        f"ex:{iri} a act:FluentDefinition ; act:defines {cls} ; act:roleBinding {roles} ;\n"
        f"    act:condition {' , '.join(conditions)}"
    )
    if excepts:
        text += f" ;\n    act:except {' , '.join(excepts)}"
    return text + " .\n"


def simple(iri: str, cls: str, initiated: str, terminated: str | None = None, extra="") -> str:
    text = (
        f"ex:{iri} a act:SimpleFluentDefinition ; act:defines {cls} ; act:roleBinding {ROLE_X} ;"
        f"\n    act:initiatedBy {initiated}"
    )
    if terminated:
        text += f" ;\n    act:terminatedBy {terminated}"
    return text + extra + " .\n"


def interaction(iri: str, *constraints: str, extra: str = "") -> str:
    """ex:I from two conditions "a" (on ex:A) and "b" (on ex:B) with the given Allen
    constraints, from the begin of a to the end of b."""
    text = (
        f"ex:{iri} a act:InteractionDefinition ; act:defines ex:I ;\n"
        '    act:roleBinding [ act:role qs:agent ; act:variable "X" ; act:position 0 ] ;\n'
        f"    act:condition {cond('a', 'ex:A')} , {cond('b', 'ex:B')} ;\n"
    )
    if constraints:
        text += f"    act:temporalConstraint {' , '.join(constraints)} ;\n"
    return text + f'    act:beginsWith "a" ; act:endsWith "b" {extra}.\n'


def allen(first: str, relations: str, second: str, extra: str = "") -> str:
    rels = " , ".join(f"qs:{r}" for r in relations.split())
    return f'[ act:first "{first}" ; act:allenRelation {rels} ; act:second "{second}" {extra}]'


def refused(tmp_path: Path, body: str, definition: str, *reasons: str, name="rules.ttl") -> str:
    """Loading ``HEAD + body`` fails naming the file, the definition ex:``definition`` and
    every reason; returns the message."""
    path = tmp_path / name
    path.write_text(HEAD + body, encoding="utf-8")
    with pytest.raises(DefinitionError) as caught:
        load_definitions(path)
    message = str(caught.value)
    assert name in message, message
    assert f"<{EX}{definition}>" in message, message
    for reason in reasons:
        assert reason in message, message
    return message


def loads(tmp_path: Path, body: str, name="rules.ttl"):
    path = tmp_path / name
    path.write_text(HEAD + body, encoding="utf-8")
    return load_definitions(path)


# --- the fixtures' good forms load ----------------------------------------------------------


def test_the_good_forms_load(tmp_path) -> None:
    rules = loads(
        tmp_path,
        fluent("FDef", "ex:F", cond("a", "ex:A"), excepts=[cond("b", "ex:B")])
        + simple(
            "GDef",
            "ex:G",
            f"[ act:event {cond('tick', 'ex:Tick')} ; act:holdsAt {cond('a', 'ex:A')} ]",
            f"[ act:event {cond('b_end', 'ex:B', extra='act:eventOf act:EndOf ; ')} ]",
        )
        + interaction("IDef", allen("a", "Before", "b", "; act:maxGapFrames 3 ")),
    )
    kinds = {d.iri.split("#")[1]: d.kind for d in rules.definitions if d.iri.startswith(EX)}
    assert kinds == {"FDef": "fluent", "GDef": "simple", "IDef": "interaction"}


# --- conditions and classes -----------------------------------------------------------------


def test_condition_on_a_class_nothing_produces(tmp_path) -> None:
    refused(
        tmp_path,
        "ex:Ghost a owl:Class .\n" + fluent("FDef", "ex:F", cond("ghost", "ex:Ghost")),
        "FDef",
        "condition 'ghost'",
        "nothing produces",
        "act:InputFluent",
    )


def test_union_written_on_the_class_itself(tmp_path) -> None:
    body = "ex:Either a owl:Class ; owl:unionOf ( ex:A ex:B ) .\n" + fluent(
        "FDef", "ex:F", cond("either", "ex:Either")
    )
    refused(tmp_path, body, "FDef", "condition 'either'", "owl:unionOf written on the class itself")
    # through owl:equivalentClass it is a union of its members, and loads
    good = "ex:Either a owl:Class ; owl:equivalentClass [ owl:unionOf ( ex:A ex:B ) ] .\n"
    loads(tmp_path, good + fluent("FDef", "ex:F", cond("either", "ex:Either")))


def test_unknown_role(tmp_path) -> None:
    refused(
        tmp_path,
        fluent("FDef", "ex:F", cond("a", "ex:A", role="qs:patient")),
        "FDef",
        "condition 'a'",
        "undefined role qs:patient",
    )


def test_role_bound_twice(tmp_path) -> None:
    roles = f'{ROLE_X} , [ act:role qs:subject ; act:variable "Y" ; act:position 1 ]'
    body = fluent("FDef", "ex:F", cond("a", "ex:A"), cond("b", "ex:B", "Y"), roles=roles)
    refused(tmp_path, body, "FDef", "a role is bound twice")


@pytest.mark.parametrize(
    ("extra", "variable"),
    [
        ('[ act:role qs:object ; act:variable "Q" ; act:position 1 ]', "Q"),  # a role
        ("", "Z"),  # a pairwise constraint
    ],
)
def test_unknown_variable(tmp_path, extra, variable) -> None:
    roles = f"{ROLE_X} , {extra}" if extra else ROLE_X
    body = fluent("FDef", "ex:F", cond("a", "ex:A"), roles=roles)
    if not extra:
        body = body.replace(
            "act:condition",
            'act:variableConstraint [ act:variable "X" ; act:precedes "Z" ] ;\n    act:condition',
        )
    refused(tmp_path, body, "FDef", f"variable {variable!r} is not bound")


def test_unknown_condition_name(tmp_path) -> None:
    body = interaction("IDef").replace('act:endsWith "b"', 'act:endsWith "c"')
    refused(tmp_path, body, "IDef", "undefined interval name 'c'", "act:endsWith")


def test_event_of_on_a_plain_condition(tmp_path) -> None:
    body = fluent("FDef", "ex:F", cond("a", "ex:A", extra="act:eventOf act:EndOf ; "))
    refused(tmp_path, body, "FDef", "condition 'a'", "act:eventOf is only allowed on the act:event")


def test_instant_event_used_in_holds_at(tmp_path) -> None:
    body = simple(
        "GDef",
        "ex:G",
        f"[ act:event {cond('a_start', 'ex:A', extra='act:eventOf act:StartOf ; ')} ; "
        f"act:holdsAt {cond('tick', 'ex:Tick')} ]",
        f"[ act:event {cond('b', 'ex:B', extra='act:eventOf act:StartOf ; ')} ]",
    )
    refused(tmp_path, body, "GDef", "condition 'tick'", "instantaneous event", "it does not hold")


def test_a_fluent_as_an_event_must_say_which_time_point(tmp_path) -> None:
    body = simple(
        "GDef",
        "ex:G",
        f"[ act:event {cond('a', 'ex:A')} ]",
        f"[ act:event {cond('tick', 'ex:Tick')} ]",
    )
    refused(tmp_path, body, "GDef", "'a'", "act:eventOf act:StartOf / act:EndOf")


def test_mixing_kinds_for_one_class(tmp_path) -> None:
    body = fluent("FDef", "ex:F", cond("a", "ex:A")) + simple(
        "FSimple",
        "ex:F",
        f"[ act:event {cond('tick', 'ex:Tick')} ]",
        f"[ act:event {cond('b', 'ex:B', extra='act:eventOf act:StartOf ; ')} ]",
    )
    message = refused(tmp_path, body, "FSimple", "a class has definitions of one kind")
    assert f"<{EX}FDef>" in message


# --- simple fluents -------------------------------------------------------------------------


def test_a_simple_fluent_that_cannot_terminate(tmp_path) -> None:
    body = simple("GDef", "ex:G", f"[ act:event {cond('tick', 'ex:Tick')} ]")
    refused(tmp_path, body, "GDef", "cannot terminate", "act:terminatedBy", "act:valueVariable")
    # a multi-valued fluent terminates by initiating another value
    roles = f'{ROLE_X} , [ act:role qs:object ; act:variable "V" ; act:position 1 ]'
    event = (
        '[ act:conditionName "tick" ; act:factType ex:Tick ; '
        'act:argument [ act:role qs:subject ; act:variable "X" ] , '
        '[ act:role qs:object ; act:variable "V" ] ]'
    )
    multi = (
        f"ex:GDef a act:SimpleFluentDefinition ; act:defines ex:G ; act:roleBinding {roles} ;\n"
        f'    act:valueVariable "V" ; act:initiatedBy [ act:event {event} ] .\n'
    )
    loads(tmp_path, multi)


# --- negation and cycles --------------------------------------------------------------------


def test_except_on_its_own_class(tmp_path) -> None:
    body = fluent("FDef", "ex:F", cond("a", "ex:A"), excepts=[cond("self", "ex:F")])
    refused(tmp_path, body, "FDef", "negates itself", "condition 'self'", "stratified")


def test_not_holds_at_its_own_class(tmp_path) -> None:
    body = simple(
        "GDef",
        "ex:G",
        f"[ act:event {cond('tick', 'ex:Tick')} ; act:notHoldsAt {cond('self', 'ex:G')} ]",
        f"[ act:event {cond('b', 'ex:B', extra='act:eventOf act:StartOf ; ')} ]",
    )
    refused(tmp_path, body, "GDef", "negates itself", "condition 'self'")


def test_negative_cycle_of_two_definitions_names_the_cycle(tmp_path) -> None:
    body = fluent("FDef", "ex:F", cond("a", "ex:A"), excepts=[cond("g", "ex:G")]) + fluent(
        "GDef", "ex:G", cond("f", "ex:F")
    )
    message = refused(tmp_path, body, "FDef", "negates itself", "condition 'g'")
    f, g = f"<{EX}F>", f"<{EX}G>"
    assert f"cycle {f} → {g} → {f}" in message or f"cycle {g} → {f} → {g}" in message
    assert f"<{EX}GDef>" in message  # both definitions on the cycle are named


def test_positive_cycle_through_fluent_definitions(tmp_path) -> None:
    body = fluent("FDef", "ex:F", cond("g", "ex:G")) + fluent("GDef", "ex:G", cond("f", "ex:F"))
    path = tmp_path / "rules.ttl"
    path.write_text(HEAD + body, encoding="utf-8")
    with pytest.raises(DefinitionError) as caught:
        load_definitions(path)
    message = str(caught.value)
    assert "rules.ttl" in message and "cyclic through a fluent definition" in message
    assert f"<{EX}FDef>" in message and f"<{EX}GDef>" in message
    assert "→" in message


# --- Allen constraints ----------------------------------------------------------------------

GAP = "; act:maxGapFrames 5 "


@pytest.mark.parametrize(
    "constraints",
    [
        (allen("a", "Before", "b", GAP), allen("b", "Before", "a", GAP)),
        (allen("a", "During", "b"), allen("b", "During", "a")),
        # a disjunction each way that still leaves no choice
        (allen("a", "Meets Before", "b", GAP), allen("b", "Meets Overlaps", "a")),
    ],
    ids=["before-both-ways", "during-both-ways", "disjunctions"],
)
def test_contradictory_allen_constraints(tmp_path, constraints) -> None:
    refused(
        tmp_path,
        interaction("IDef", *constraints),
        "IDef",
        "contradictory Allen constraints",
        "no assignment of intervals satisfies",
    )


def test_consistent_disjunctive_allen_constraints_load(tmp_path) -> None:
    # a before-or-meets b and b after-or-met-by a: the same, consistent
    loads(
        tmp_path,
        interaction(
            "IDef", allen("a", "Meets Before", "b", GAP), allen("b", "MetBy After", "a", GAP)
        ),
    )


@pytest.mark.parametrize("gap", ["act:maxGapFrames 0", "act:maxGapSeconds 0.0"])
def test_before_with_a_largest_gap_of_zero(tmp_path, gap) -> None:
    refused(
        tmp_path,
        interaction("IDef", allen("a", "Before", "b", f"; {gap} ")),
        "IDef",
        "largest gap of 0 can never hold",
    )


# --- quantities -----------------------------------------------------------------------------


def quantity(bounds: str, unit: str = "") -> str:
    unit = f'act:unit "{unit}" ; ' if unit else ""
    return (
        f'[ act:conditionName "close" ; act:quantity act:Distance ; {bounds} ; {unit}'
        'act:argument [ act:role qs:subject ; act:variable "X" ] , '
        '[ act:role qs:object ; act:variable "Y" ] ]'
    )


PAIR = f'{ROLE_X} , [ act:role qs:object ; act:variable "Y" ; act:position 1 ]'


def test_at_least_above_at_most(tmp_path) -> None:
    body = fluent("FDef", "ex:F", quantity("act:atLeast 30 ; act:atMost 25"), roles=PAIR)
    refused(tmp_path, body, "FDef", "condition 'close'", "exceeds act:atMost", "never hold")


def test_quantity_in_another_unit_than_its_series(tmp_path) -> None:
    rules = loads(tmp_path, fluent("FDef", "ex:F", quantity("act:atMost 25", "m"), roles=PAIR))
    names = ("a", "b")
    table = entity_table({"a": (QS.Person, None), "b": (QS.Person, None)})
    facts = fact_table(names, (f"{EX}A", ("a",), 0, 5))
    series = QuantitySeries(str(ACT.Distance), np.full((5, 1), 10.0), np.array([[0, 1]]), "px")
    with pytest.raises(ValueError, match=r"act.*Distance.* in 'm', but its series is in 'px'"):
        evaluate(rules, facts, table, quantities=[series])
    # in the series' unit it evaluates
    same = loads(tmp_path, fluent("FDef", "ex:F", quantity("act:atMost 25", "px"), roles=PAIR))
    ev = evaluate(same, facts, table, quantities=[series], n_frames=5)
    assert len(ev.of_type(f"{EX}F")) == 2  # (a, b) and (b, a): no act:precedes here


def test_seconds_without_a_rate_at_evaluate(tmp_path) -> None:
    rules = loads(
        tmp_path,
        fluent("FDef", "ex:F", cond("a", "ex:A")).replace(
            " .\n", " ;\n    act:minDurationSeconds 0.5 .\n"
        ),
    )
    table = entity_table({"a": (QS.Person, None)})
    facts = fact_table(("a",), (f"{EX}A", ("a",), 0, 20))
    with pytest.raises(ValueError, match=rf"rules\.ttl: definition <{EX}FDef>.*seconds.*rate_hz"):
        evaluate(rules, facts, table)
    ev = evaluate(rules, facts, table, rate_hz=25.0)
    assert ev.parameters["definitions"][f"{EX}FDef"]["minDurationFrames"] == 13


# --- what ships still loads -----------------------------------------------------------------


def test_the_shipped_definitions_load() -> None:
    rules = load_definitions()
    for cls in ("ReachFor", "Grasping", "PickUp", "PutDown", "PassOver", "Passes"):
        assert str(ACT[cls]) in rules.defined_classes
    assert rules.permissions
    assert not any(rules.cyclic)


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.ttl")), ids=lambda p: p.name)
def test_the_worked_examples_load(path) -> None:
    rules = load_definitions(path)
    own = [d for d in rules.definitions if d.source == path]
    assert own, f"{path.name} defines nothing"
