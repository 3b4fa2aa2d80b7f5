"""docs/api.md is a tutorial that runs: its examples, in order, in a fresh folder, with the
package the tests import (read a recording → ground → load → query → rdflib graph → add a
definition → export a NEEM)."""

from __future__ import annotations

import doctest
from pathlib import Path

import pytest

API_DOC = Path(__file__).resolve().parent.parent / "docs" / "api.md"


@pytest.mark.slow
def test_the_api_guide_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    report: list[str] = []
    parser = doctest.DocTestParser()
    test = parser.get_doctest(API_DOC.read_text(encoding="utf-8"), {}, "api.md", str(API_DOC), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test, out=report.append)
    result = runner.summarize(verbose=False)
    assert result.attempted >= 30
    assert result.failed == 0, "".join(report)
