"""Where the shipped ontology and SPARQL files are, in a checkout and in an installed wheel.

The wheel carries ``ontology/`` and ``queries/`` under ``kg/_data/`` (see ``pyproject.toml``);
a checkout or an editable install keeps them at the repository root. Callers never build these
paths themselves, so both layouts behave the same.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["ONTOLOGY_FILES", "ontology_dir", "ontology_files", "queries_dir"]

_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # kg/


def _locate(name: str) -> Path:
    packaged = _PACKAGE_DIR / "_data" / name
    if packaged.is_dir():
        return packaged
    checkout = _PACKAGE_DIR.parent / name
    if checkout.is_dir():
        return checkout
    raise FileNotFoundError(
        f"cannot find the project's {name}/ folder (looked in {packaged} and {checkout}); "
        "reinstall the package with `pip install .`"
    )


def ontology_dir() -> Path:
    """The folder holding ``qs.ttl``, ``activities.ttl``, ``alignment.ttl`` and the catalog."""
    return _locate("ontology")


def queries_dir() -> Path:
    """The folder holding the ``.rq`` files."""
    return _locate("queries")


#: The ontology files in import order (each imports the one before).
ONTOLOGY_FILES: tuple[str, ...] = ("qs.ttl", "activities.ttl", "alignment.ttl")


def ontology_files() -> list[Path]:
    """The shipped ontology files, in import order."""
    return [ontology_dir() / name for name in ONTOLOGY_FILES]
