"""Static checks of the ontology conventions (kg.validation.ontology), on the shipped files and on
fixtures.

Each fixture test starts from a small ontology that passes every check and breaks one thing,
so a passing check on the shipped files means something.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import rdflib
from rdflib.namespace import OWL

from kg.base.resources import ontology_dir, ontology_files
from kg.validation.ontology import (
    OntologyError,
    Problem,
    check_ontology_files,
    load_ontology_graph,
    parse_ontology_file,
    static_problems,
    undeclared_terms,
)

QS = "https://w3id.org/scenekg/ontology/qs#"
ACT = "https://w3id.org/scenekg/ontology/activities#"

PREFIXES = """\
@prefix qs: <https://w3id.org/scenekg/ontology/qs#> .
@prefix act: <https://w3id.org/scenekg/ontology/activities#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix skos: <http://www.w3.org/2004/02/skos/core#> .
@prefix xsd: <http://www.w3.org/2001/XMLSchema#> .
@prefix dcterms: <http://purl.org/dc/terms/> .
"""

# A miniature qs.ttl that follows every rule of docs/ontology-conventions.md.
GOOD_QS = (
    PREFIXES
    + """
<https://w3id.org/scenekg/ontology/qs> a owl:Ontology ;
    owl:versionIRI <https://w3id.org/scenekg/ontology/qs/0.1.0> ;
    owl:versionInfo "0.1.0" ;
    rdfs:label "Qualitative scene semantics"@en ;
    dcterms:license <https://www.apache.org/licenses/LICENSE-2.0> .

dcterms:license a owl:AnnotationProperty .
skos:definition a owl:AnnotationProperty .
qs:shortName a owl:AnnotationProperty ;
    rdfs:label "short name"@en ;
    skos:definition "The literature's abbreviation of a base relation."@en .

qs:Entity a owl:Class ;
    rdfs:label "entity"@en ;
    skos:definition "Anything a relation can be about."@en .
qs:MovementFluent a owl:Class ;
    rdfs:label "movement fluent"@en ;
    skos:definition "Whether an entity moves."@en ;
    owl:disjointUnionOf ( qs:Moving qs:Stationary ) .
qs:Moving a owl:Class ;
    rdfs:subClassOf qs:MovementFluent ;
    rdfs:label "moving"@en ;
    skos:definition "The subject changes position."@en ;
    qs:shortName "moving" .
qs:Stationary a owl:Class ;
    rdfs:subClassOf qs:MovementFluent ;
    rdfs:label "stationary"@en ;
    skos:definition "The subject keeps its position."@en ;
    qs:shortName "stationary" .
qs:subject a owl:ObjectProperty ;
    rdfs:range qs:Entity ;
    rdfs:label "subject"@en ;
    skos:definition "The first argument of a fluent."@en .
qs:time a owl:DatatypeProperty ;
    rdfs:range xsd:double ;
    rdfs:label "time"@en ;
    skos:definition "Seconds since the episode start."@en .
"""
)

GOOD_ACT = (
    PREFIXES
    + """
<https://w3id.org/scenekg/ontology/activities> a owl:Ontology ;
    owl:imports <https://w3id.org/scenekg/ontology/qs> ;
    rdfs:label "Activities"@en .
skos:definition a owl:AnnotationProperty .
act:PickUp a owl:Class ;
    rdfs:label "pick up"@en ;
    skos:definition "An agent lifts an object."@en .
"""
)


def write(tmp_path: Path, text: str, name: str = "qs.ttl") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(tmp_path: Path, *texts: str) -> list[Problem]:
    paths = [write(tmp_path, t, f"f{i}.ttl") for i, t in enumerate(texts)]
    return check_ontology_files(paths)


def kinds(problems: list[Problem]) -> set[tuple[str, str]]:
    return {(p.term, p.kind) for p in problems}


# --- the shipped ontology ---------------------------------------------------------------------


@pytest.mark.parametrize("path", ontology_files(), ids=lambda p: p.name)
def test_shipped_file_parses(path: Path) -> None:
    graph = parse_ontology_file(path)
    assert len(graph) > 0


def test_shipped_ontology_follows_conventions() -> None:
    problems = check_ontology_files()
    assert problems == [], "\n" + "\n".join(map(str, problems))


def test_shipped_imports_are_mapped_by_catalog() -> None:
    # Protégé and the OWL API resolve imports only through the catalog, so each must be listed.
    catalog = ontology_dir() / "catalog-v001.xml"
    entries = {
        e.get("name"): e.get("uri") for e in ET.parse(catalog).getroot().iter() if e.get("name")
    }
    imports = {str(o) for o in load_ontology_graph().objects(None, OWL.imports)}
    assert imports, "activities.ttl and alignment.ttl should import their predecessor"
    for iri in imports:
        assert iri in entries, f"{catalog}: no <uri name='{iri}'>"
        assert (catalog.parent / entries[iri]).is_file(), f"{catalog}: {entries[iri]} missing"


# --- the fixture passes, so every failure below is due to the one thing broken ----------------


def test_good_fixture_has_no_problems(tmp_path: Path) -> None:
    assert problems_of(tmp_path, GOOD_QS, GOOD_ACT) == []


def test_problems_name_their_file(tmp_path: Path) -> None:
    broken = GOOD_ACT + "act:Typo a owl:Class .\n"
    problems = problems_of(tmp_path, GOOD_QS, broken)
    assert {p.file.name for p in problems} == {"f1.ttl"}
    assert "f1.ttl" in str(problems[0])


# --- each check fires ------------------------------------------------------------------------


def test_undeclared_annotation_property(tmp_path: Path) -> None:
    text = GOOD_QS.replace("skos:definition a owl:AnnotationProperty .\n", "")
    problems = problems_of(tmp_path, text)
    assert kinds(problems) == {
        ("http://www.w3.org/2004/02/skos/core#definition", "undeclared-annotation-property")
    }
    assert "skos:definition" in problems[0].message


def test_unknown_builtin_predicate(tmp_path: Path) -> None:
    text = GOOD_QS + 'qs:Entity rdfs:lable "entity"@en .\n'
    assert kinds(problems_of(tmp_path, text)) == {
        ("http://www.w3.org/2000/01/rdf-schema#lable", "unknown-builtin")
    }


def test_missing_label(tmp_path: Path) -> None:
    text = GOOD_QS.replace('rdfs:label "entity"@en ;', "")
    assert kinds(problems_of(tmp_path, text)) == {(QS + "Entity", "missing-label")}


def test_label_without_english_tag(tmp_path: Path) -> None:
    text = GOOD_QS.replace('rdfs:label "entity"@en ;', 'rdfs:label "Entität"@de ;')
    assert kinds(problems_of(tmp_path, text)) == {(QS + "Entity", "missing-label")}


def test_missing_definition(tmp_path: Path) -> None:
    # Turtle allows the dangling ";" this leaves behind.
    text = GOOD_QS.replace('skos:definition "Seconds since the episode start."@en .', ".")
    assert kinds(problems_of(tmp_path, text)) == {(QS + "time", "missing-definition")}


def test_object_datatype_punning(tmp_path: Path) -> None:
    text = GOOD_QS + "qs:subject a owl:DatatypeProperty .\n"
    problems = problems_of(tmp_path, text)
    assert kinds(problems) == {(QS + "subject", "punning")}
    assert "owl:ObjectProperty" in problems[0].message
    assert "owl:DatatypeProperty" in problems[0].message


def test_class_property_punning(tmp_path: Path) -> None:
    text = GOOD_QS + "qs:Entity a owl:ObjectProperty .\n"
    assert kinds(problems_of(tmp_path, text)) == {(QS + "Entity", "punning")}


def test_typo_iri_used_as_object(tmp_path: Path) -> None:
    text = GOOD_QS.replace("rdfs:range qs:Entity", "rdfs:range qs:Entty")
    problems = problems_of(tmp_path, text)
    assert kinds(problems) == {(QS + "Entty", "undeclared-term")}
    assert "object" in problems[0].message


def test_typo_iri_used_as_predicate(tmp_path: Path) -> None:
    text = GOOD_QS + 'qs:Entity qs:shortname "e" .\n'
    assert kinds(problems_of(tmp_path, text)) == {(QS + "shortname", "undeclared-term")}


def test_typo_across_files(tmp_path: Path) -> None:
    # act: refers to qs: terms; they resolve only against the union of the files.
    text = GOOD_ACT + "act:PickUp rdfs:subClassOf qs:Interaction .\n"
    assert problems_of(tmp_path, GOOD_QS, text.replace("qs:Interaction", "qs:Entity")) == []
    assert kinds(problems_of(tmp_path, GOOD_QS, text)) == {(QS + "Interaction", "undeclared-term")}


def test_subject_without_declaration(tmp_path: Path) -> None:
    text = GOOD_QS + 'qs:Ghost rdfs:label "ghost"@en ; skos:definition "Not declared."@en .\n'
    problems = problems_of(tmp_path, text)
    assert kinds(problems) == {(QS + "Ghost", "undeclared-term")}
    assert "subject" in problems[0].message


def test_missing_short_name(tmp_path: Path) -> None:
    text = GOOD_QS.replace('qs:shortName "stationary" .', ".")
    problems = problems_of(tmp_path, text)
    assert kinds(problems) == {(QS + "Stationary", "missing-short-name")}


def test_duplicate_and_upper_case_short_names(tmp_path: Path) -> None:
    text = GOOD_QS.replace('qs:shortName "stationary"', 'qs:shortName "moving"')
    assert kinds(problems_of(tmp_path, text)) == {(QS + "MovementFluent", "bad-short-name")}
    text = GOOD_QS.replace('qs:shortName "stationary"', 'qs:shortName "Stat"')
    assert kinds(problems_of(tmp_path, text)) == {(QS + "Stationary", "bad-short-name")}


def test_malformed_disjoint_union_list(tmp_path: Path) -> None:
    # A list node with two rdf:first: Turtle's ( ) syntax cannot produce it, so spell it out.
    text = GOOD_QS.replace(
        "owl:disjointUnionOf ( qs:Moving qs:Stationary ) .",
        "owl:disjointUnionOf _:l1 .\n_:l1 rdf:first qs:Moving , qs:Stationary ; rdf:rest rdf:nil .",
    )
    problems = problems_of(tmp_path, text)
    assert kinds(problems) == {(QS + "MovementFluent", "bad-disjoint-union")}
    assert "rdf:first" in problems[0].message


def test_disjoint_union_needs_named_distinct_members(tmp_path: Path) -> None:
    one = GOOD_QS.replace("( qs:Moving qs:Stationary )", "( qs:Moving )")
    assert kinds(problems_of(tmp_path, one)) == {(QS + "MovementFluent", "bad-disjoint-union")}
    twice = GOOD_QS.replace("( qs:Moving qs:Stationary )", "( qs:Moving qs:Moving )")
    assert kinds(problems_of(tmp_path, twice)) == {(QS + "MovementFluent", "bad-disjoint-union")}
    anonymous = GOOD_QS.replace(
        "( qs:Moving qs:Stationary )",
        "( qs:Moving qs:Stationary [ a owl:Class ; owl:complementOf qs:Entity ] )",
    )
    assert kinds(problems_of(tmp_path, anonymous)) == {
        (QS + "MovementFluent", "bad-disjoint-union")
    }


def test_static_problems_on_plain_graph_has_no_file(tmp_path: Path) -> None:
    graph = rdflib.Graph().parse(data=GOOD_QS + "qs:X rdfs:seeAlso qs:Y .\n", format="turtle")
    problems = static_problems(graph, namespaces=[QS])
    assert {p.term for p in problems} == {QS + "X", QS + "Y"}
    assert all(p.file is None for p in problems)


# --- syntax errors ---------------------------------------------------------------------------


def test_syntax_error_names_file_line_and_column(tmp_path: Path) -> None:
    lines = GOOD_QS.splitlines()
    broken_line = len(lines) + 1
    path = write(tmp_path, GOOD_QS + "qs:Entity rdfs:label qs:x qs:y .\n", "broken.ttl")
    with pytest.raises(OntologyError) as caught:
        parse_ontology_file(path)
    message = str(caught.value)
    assert message.startswith(f"{path}:"), message
    line, column, what = message.removeprefix(f"{path}:").split(":", 2)
    assert int(line) == broken_line
    assert int(column) == len("qs:Entity rdfs:label qs:x ") + 1  # 1-based, at the stray qs:y
    assert what.strip()


def test_undeclared_prefix_is_a_syntax_error(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD_QS + "qs:Entity zz:p qs:Entity .\n", "prefix.ttl")
    with pytest.raises(OntologyError, match=r"prefix\.ttl:\d+:\d+: .*zz"):
        load_ontology_graph([path])


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(OntologyError, match=r"nope\.ttl"):
        parse_ontology_file(tmp_path / "nope.ttl")


# --- undeclared_terms ------------------------------------------------------------------------


def test_undeclared_terms(tmp_path: Path) -> None:
    graph = load_ontology_graph([write(tmp_path, GOOD_QS), write(tmp_path, GOOD_ACT, "a.ttl")])
    asked = [
        QS + "Moving",
        QS + "Movng",
        ACT + "PickUp",
        ACT + "PutDown",
        QS + "Movng",
        "http://example.org/other#Thing",
    ]
    assert undeclared_terms(asked, graph) == [QS + "Movng", ACT + "PutDown"]
