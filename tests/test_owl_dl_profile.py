"""OWL 2 DL profile check with the OWL API (what Protégé and ROBOT use), via tests/owlapi/.

Needs ``java``, ``javac`` and Debian's ``libowlapi-java`` (OWL API 5.1.20 and its dependencies
in /usr/share/java); every test skips with the reason when one is missing.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from owlapi_tools import write_catalog

from kg.base.resources import ontology_dir, ontology_files

pytestmark = pytest.mark.slow


def run_checker(command: list[str], catalog: Path, *files: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*command, str(catalog), *map(str, files)],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_shipped_ontology_is_in_owl2_dl(dl_checker: list[str]) -> None:
    result = run_checker(dl_checker, ontology_dir() / "catalog-v001.xml", *ontology_files())
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.count("in the OWL 2 DL profile") == len(ontology_files())


PREFIXES = """\
@prefix ex: <http://example.org/fixture#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix skos: <http://www.w3.org/2004/02/skos/core#> .
"""


def test_undeclared_annotation_property_is_a_violation(
    dl_checker: list[str], tmp_path: Path
) -> None:
    fixture = tmp_path / "undeclared.ttl"
    fixture.write_text(
        PREFIXES + "<http://example.org/fixture> a owl:Ontology .\n"
        'ex:A a owl:Class ; rdfs:label "a"@en ; skos:definition "An A."@en .\n',
        encoding="utf-8",
    )
    catalog = write_catalog(tmp_path, {})
    result = run_checker(dl_checker, catalog, fixture)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "UseOfUndeclaredAnnotationProperty" in result.stdout
    assert "skos/core#definition" in result.stdout

    # Declaring it is the whole fix, so the checker is not just rejecting everything.
    fixture.write_text(
        fixture.read_text() + "skos:definition a owl:AnnotationProperty .\n", encoding="utf-8"
    )
    assert run_checker(dl_checker, catalog, fixture).returncode == 0


def test_imports_come_from_the_catalog_only(dl_checker: list[str], tmp_path: Path) -> None:
    base = tmp_path / "base.ttl"
    base.write_text(
        PREFIXES + "<http://example.org/base> a owl:Ontology .\nex:B a owl:Class .\n",
        encoding="utf-8",
    )
    importer = tmp_path / "importer.ttl"
    importer.write_text(
        PREFIXES + "<http://example.org/importer> a owl:Ontology ;\n"
        "    owl:imports <http://example.org/base> .\n"
        "ex:A a owl:Class ; rdfs:subClassOf ex:B .\n",
        encoding="utf-8",
    )
    mapped = run_checker(
        dl_checker, write_catalog(tmp_path, {"http://example.org/base": "base.ttl"}), importer
    )
    assert mapped.returncode == 0, mapped.stdout + mapped.stderr

    unmapped = run_checker(dl_checker, write_catalog(tmp_path, {}), importer)
    assert unmapped.returncode == 2, unmapped.stdout + unmapped.stderr
    assert "not mapped by the catalog" in unmapped.stdout
