"""Every ``>>>`` example in ``kg`` and ``perception`` runs, on the package the tests import.

This is ``pytest --doctest-modules`` over the two packages, written as a test so that plain
``pytest`` runs it and it checks the *installed* copy (CI installs the project with
``pip install .``; collecting the checkout's files as doctest modules would import a second
copy of the package beside it). Options as pytest's: ``ELLIPSIS`` and
``NORMALIZE_WHITESPACE``.
"""

from __future__ import annotations

import doctest
import importlib

import pytest
from project_modules import import_quietly, project_modules

FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _modules_with_examples() -> list[str]:
    finder = doctest.DocTestFinder()
    return [
        name
        for name in project_modules()
        if any(t.examples for t in finder.find(import_quietly(name), name))
    ]


MODULES = _modules_with_examples()


def test_the_packages_have_examples_to_run():
    assert len(MODULES) >= 40, MODULES


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example that writes a file writes it here
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report: list[str] = []
    for test in finder.find(module, name):
        if test.examples:
            runner.run(test, out=report.append)
    result = runner.summarize(verbose=False)
    assert result.attempted > 0
    assert result.failed == 0, "".join(report)
