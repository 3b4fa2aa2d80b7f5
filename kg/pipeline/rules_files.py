"""User rules files: Turtle files of further definitions, loaded beside the shipped ones.

``scenekg ground --rules FILE`` and ``scenekg evaluate --rules FILE`` (and a recording's
``rules = [...]`` in ``recording.toml``) name them. :func:`load_rules` checks each file (it
exists, it is readable, it parses) and then the definitions
(:func:`kg.grounding.rules.load_definitions`), and turns every problem into one
:class:`RulesError` whose one-line message names the file; it also hashes each file's content
for the provenance of what the definitions produce (:class:`kg.rdf.provenance.RulesFile`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from kg.grounding.rules.definitions import DefinitionError, RuleSet, load_definitions
from kg.rdf.provenance import RulesFile

__all__ = ["LoadedRules", "RulesError", "load_rules", "user_classes"]

#: How a rules file is parsed, by its suffix; any other suffix is read as Turtle (as the engine
#: reads it).
_FORMATS = {
    ".nt": ox.RdfFormat.N_TRIPLES,
    ".n3": ox.RdfFormat.N3,
    ".rdf": ox.RdfFormat.RDF_XML,
    ".owl": ox.RdfFormat.RDF_XML,
    ".xml": ox.RdfFormat.RDF_XML,
}
_FORMAT_NAMES = {
    ox.RdfFormat.N_TRIPLES: "N-Triples",
    ox.RdfFormat.N3: "N3",
    ox.RdfFormat.RDF_XML: "RDF/XML",
    ox.RdfFormat.TURTLE: "Turtle",
}


class RulesError(ValueError):
    """A rules file cannot be used; the message (one line) names the file and why."""


@dataclass(frozen=True)
class LoadedRules:
    """The shipped definitions and those of the user's rules files, and the files as read."""

    rules: RuleSet
    files: tuple[RulesFile, ...]

    @property
    def paths(self) -> tuple[Path, ...]:
        return tuple(f.path for f in self.files)


def _one_line(text: str) -> str:
    return "; ".join(part.strip() for part in str(text).splitlines() if part.strip())


def _check_file(path: Path) -> RulesFile:
    if not path.exists():
        raise RulesError(f"rules file {path}: no such file")
    if not path.is_file():
        raise RulesError(f"rules file {path}: not a file")
    try:
        read = RulesFile.read(path)
    except OSError as exc:
        raise RulesError(f"rules file {path}: cannot read it ({exc.strerror or exc})") from None
    fmt = _FORMATS.get(path.suffix.lower(), ox.RdfFormat.TURTLE)
    try:
        for _ in ox.parse(path=str(path), format=fmt):
            pass
    except SyntaxError as exc:
        raise RulesError(
            f"rules file {path}: not valid {_FORMAT_NAMES[fmt]}: {_one_line(str(exc))}"
        ) from None
    except (OSError, ValueError) as exc:
        raise RulesError(f"rules file {path}: cannot read it ({_one_line(str(exc))})") from None
    return read


def load_rules(paths: Iterable[str | Path]) -> LoadedRules:
    """The shipped definitions plus those of ``paths`` (each once, in the order given).

    Raises :class:`RulesError` (one line, naming the file) for a missing or unreadable file,
    one that does not parse, or a definition the engine refuses (``DefinitionError``).

    >>> loaded = load_rules([])
    >>> loaded.files, "https://w3id.org/scenekg/ontology/activities#ReachFor" in (
    ...     loaded.rules.defined_classes)
    ((), True)
    >>> load_rules(["no/such/rules.ttl"])
    Traceback (most recent call last):
    ...
    kg.pipeline.rules_files.RulesError: rules file ...rules.ttl: no such file
    """
    files: dict[Path, RulesFile] = {}
    for p in paths:
        resolved = Path(p).expanduser().resolve()
        if resolved not in files:
            files[resolved] = _check_file(resolved)
    try:
        rules = load_definitions(*files)
    except DefinitionError as exc:
        raise RulesError(_one_line(str(exc))) from None
    except (SyntaxError, OSError, ValueError) as exc:
        names = ", ".join(str(p) for p in files)
        raise RulesError(f"rules file(s) {names}: {_one_line(str(exc))}") from None
    return LoadedRules(rules, tuple(files.values()))


def user_classes(loaded: LoadedRules) -> frozenset[str]:
    """The classes that a definition of one of the user's rules files defines."""
    mine = {f.path for f in loaded.files}
    return frozenset(
        d.defines
        for d in loaded.rules.definitions
        if d.source is not None and Path(d.source).resolve() in mine
    )
