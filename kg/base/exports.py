"""Package façades that import what they export only when it is first used (PEP 562).

The top-level packages ``kg`` and ``perception`` re-export the names a user needs, but they
sit at the top of floors that lower floors import through: ``perception.trace`` is imported by
``kg.grounding``, and ``kg.base`` by everything. An ``__init__`` that imported its exports
eagerly would import the upper floors whenever a lower one is imported: ``import kg.base.vocab``
would pull in the pipeline, perception and open3d (a cycle, and about a second per process).
:func:`lazy_exports` gives a package a ``__getattr__`` and ``__dir__`` that import a name's
module on first access instead, from a table written once in the package.

>>> getattr_, dir_ = lazy_exports("demo_pkg", {"sqrt": "math", "pi": "math"})
>>> getattr_("sqrt")(9.0)
3.0
>>> dir_()
['pi', 'sqrt']
>>> getattr_("nope")
Traceback (most recent call last):
...
AttributeError: module 'demo_pkg' has no attribute 'nope'
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, table: Mapping[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``: each name of ``table`` is read from the module
    it maps to (a full module name) when first asked for."""

    def getattr_(name: str) -> object:
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(module), name)

    def dir_() -> list[str]:
        return sorted(table)

    return getattr_, dir_
