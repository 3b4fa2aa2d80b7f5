"""Every module of the project's two packages, for the tests that check each of them."""

from __future__ import annotations

import importlib
import pkgutil
import warnings

PACKAGES = ("kg", "perception")


def project_modules() -> list[str]:
    """The names of ``kg``, ``perception`` and every module and package below them, sorted."""
    names = []
    for name in PACKAGES:
        package = importlib.import_module(name)
        names.append(name)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, name + ".")]
    return sorted(names)


def import_quietly(name: str):
    """Import ``name`` without the DeprecationWarning of the deprecated command shim."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return importlib.import_module(name)
