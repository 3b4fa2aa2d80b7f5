"""Every ontology term the code and the queries use is declared in ``ontology/``."""

from __future__ import annotations

from pathlib import Path

import pytest

from kg.base.resources import ontology_files, queries_dir
from kg.validation import ontology as validate
from kg.validation.term_usage import terms_in_text

ROOT = Path(__file__).resolve().parent.parent
SOURCES = sorted(
    p for d in ("kg", "perception", "bench") for p in (ROOT / d).rglob("*.py")
) + sorted(queries_dir().rglob("*.rq"))


@pytest.fixture(scope="module")
def ontology():
    return validate.load_ontology_graph(ontology_files())


def test_the_scan_sees_the_code_and_queries():
    assert len(SOURCES) >= 10
    assert any(p.suffix == ".rq" for p in SOURCES)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_terms_used_are_declared(path, ontology):
    used = terms_in_text(path.read_text(encoding="utf-8"))
    assert validate.undeclared_terms(used, ontology) == []


def test_the_check_catches_a_typo(ontology):
    used = terms_in_text("x = QS.Touchess\nSELECT * { ?f a qs:Contact }")
    assert validate.undeclared_terms(used, ontology) == [
        "https://w3id.org/scenekg/ontology/qs#Touchess"
    ]
