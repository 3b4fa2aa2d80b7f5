"""HermiT (bundled with owlready2) on the shipped ontology and on fixtures it must reject."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kg.base.resources import ontology_files
from kg.validation.ontology import OntologyError, reason_with_hermit

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        shutil.which("java") is None, reason="HermiT needs Java and `java` is not on PATH"
    ),
]

PREFIXES = """\
@prefix ex: <http://example.org/fixture#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""

# A ⊑ B, A ⊑ C, B disjoint C: consistent (A can be empty) but A is unsatisfiable.
UNSATISFIABLE = (
    PREFIXES
    + """
<http://example.org/fixture> a owl:Ontology .
ex:B a owl:Class .
ex:C a owl:Class ; owl:disjointWith ex:B .
ex:A a owl:Class ; rdfs:subClassOf ex:B , ex:C .
ex:D a owl:Class ; rdfs:subClassOf ex:B .
"""
)

# An individual in two disjoint classes: no model at all.
INCONSISTENT = (
    PREFIXES
    + """
<http://example.org/fixture> a owl:Ontology .
ex:B a owl:Class .
ex:C a owl:Class ; owl:disjointWith ex:B .
ex:i a owl:NamedIndividual , ex:B , ex:C .
"""
)


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_shipped_ontology_is_consistent_and_satisfiable() -> None:
    report = reason_with_hermit(ontology_files())
    assert report.consistent, report.message
    assert report.unsatisfiable == [], report.message


def test_reports_unsatisfiable_class(tmp_path: Path) -> None:
    report = reason_with_hermit([write(tmp_path, "unsat.ttl", UNSATISFIABLE)])
    assert report.consistent
    assert report.unsatisfiable == ["http://example.org/fixture#A"]
    assert not report.ok
    assert "fixture#A" in report.message


def test_reports_inconsistency(tmp_path: Path) -> None:
    report = reason_with_hermit([write(tmp_path, "incons.ttl", INCONSISTENT)])
    assert not report.consistent
    assert report.unsatisfiable == []
    assert "inconsistent" in report.message


def test_imports_resolve_to_given_files_only(tmp_path: Path) -> None:
    # The importer comes first, so a loader that followed owl:imports would go to the network.
    importer = write(
        tmp_path,
        "importer.ttl",
        PREFIXES + "<http://example.org/importer> a owl:Ontology ;\n"
        "    owl:imports <http://example.org/fixture> .\n"
        "ex:E a owl:Class ; rdfs:subClassOf ex:A .\n",
    )
    imported = write(tmp_path, "unsat.ttl", UNSATISFIABLE)
    report = reason_with_hermit([importer, imported])
    assert report.unsatisfiable == ["http://example.org/fixture#A", "http://example.org/fixture#E"]

    with pytest.raises(OntologyError, match=r"importer\.ttl.*never fetched"):
        reason_with_hermit([importer])


def test_syntax_error_is_reported_before_java(tmp_path: Path) -> None:
    broken = write(tmp_path, "broken.ttl", PREFIXES + "ex:A a owl:Class ex:B .\n")
    with pytest.raises(OntologyError, match=r"broken\.ttl:4:"):
        reason_with_hermit([broken])
