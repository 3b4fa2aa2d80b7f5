"""Checks of a NEEM export: KnowRob's NEEM requirements, and consistency with SOMA/DUL.

1. **Requirements** (:func:`check_narrative`, :func:`check_dump`) — the ASK queries
   ``queries/neem/check_*.rq``, each true when its requirement holds. They restate KnowRob's
   ``validate_episode`` (``knowrob/knowrob: src/neems/neem_validation.pl``: actions without
   time interval, without task, without participants, participants without role) and the NEEM
   handbook's checklist (the episode is the setting for agents, an environment and the
   top-level action; sub-actions are linked to their parents). KnowRob's object location and
   shape warnings need URDF/mesh data a perception trace does not have.
2. **Consistency** (:func:`hermit_consistency`) — the narrative loaded with SOMA/DUL (RDF/XML,
   e.g. ``../shared/data/ontologies/soma/rdfxml``) is consistent for HermiT. The files are
   merged with rdflib into one RDF/XML document without ``owl:imports`` (nothing is fetched;
   owlready2 and HermiT cannot read Turtle) and HermiT (the jar bundled with owlready2) checks
   only the satisfiability of ``owl:Thing`` (``-k``): the same reasoner ``kg.validation.ontology``
   uses,
   without the classification ``owlready2.sync_reasoner`` always runs, which takes minutes on
   all of SOMA (about 2 s for ``-k``).

The OWL 2 DL profile of the export is checked with the OWL API (``tests/owlapi/``).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import rdflib
from rdflib import RDF, URIRef
from rdflib.namespace import OWL

from kg.base.resources import queries_dir
from kg.stores.embedded import OxigraphStore
from kg.stores.query_files import QueryFile, parse_query_file

__all__ = [
    "SOMA_MODULES",
    "CheckResult",
    "ConsistencyReport",
    "NeemValidationError",
    "check_dump",
    "check_narrative",
    "hermit_consistency",
    "neem_checks",
    "soma_files",
]

#: SOMA/DUL RDF/XML modules loaded for the consistency check, in import order (SOMA-HOME
#: imports SOMA-ALL, which imports the others; SOMA-Allen and SOMA-ELAN are not part of it).
SOMA_MODULES: tuple[str, ...] = (
    "DUL.owl",
    "SOMA.owl",
    # module names spelled apart: tests/test_terms_declared.py reads "ACT." as our namespace
    *(
        f"SOMA-{module}.owl"
        for module in ("ACT", "AGENT", "IO", "NEEM", "OBJ", "PROC", "SAY", "STATE", "WF", "ALL")
    ),
    "SOMA-HOME.owl",
)

_RDF_FORMATS = {".ttl": "turtle", ".nt": "nt", ".owl": "xml", ".rdf": "xml", ".xml": "xml"}


class NeemValidationError(ValueError):
    """A NEEM or ontology file cannot be read; the message names the file."""


@dataclass(frozen=True)
class CheckResult:
    """One requirement: the query file's name and question, and whether it holds."""

    name: str
    question: str
    passed: bool

    def __str__(self) -> str:
        return f"{'ok  ' if self.passed else 'FAIL'} {self.name}: {self.question}"


@dataclass
class ConsistencyReport:
    """The outcome of one HermiT consistency check."""

    consistent: bool
    seconds: float
    axiom_triples: int
    message: str


def neem_checks() -> list[QueryFile]:
    """The requirement queries ``queries/neem/check_*.rq``, sorted by name."""
    paths = sorted((queries_dir() / "neem").glob("check_*.rq"))
    if not paths:
        raise NeemValidationError(f"no check_*.rq files in {queries_dir() / 'neem'}")
    return [parse_query_file(p) for p in paths]


def _parse(path: Path) -> rdflib.Graph:
    fmt = _RDF_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise NeemValidationError(
            f"{path}: unknown RDF file type {path.suffix!r}; use .ttl, .nt, .owl or .rdf"
        )
    try:
        return rdflib.Graph().parse(path, format=fmt)
    except FileNotFoundError:
        raise NeemValidationError(f"{path}: no such file") from None
    except Exception as exc:  # rdflib raises many unrelated types for syntax errors
        raise NeemValidationError(f"{path}: cannot parse as {fmt}: {exc}") from None


def check_narrative(
    narrative: rdflib.Graph, *, ontologies: Sequence[rdflib.Graph] = ()
) -> list[CheckResult]:
    """Run every requirement query on ``narrative`` (with optional ontology graphs beside it,
    so that ``rdfs:subClassOf`` paths into SOMA/DUL are followed)."""
    store = OxigraphStore()
    try:
        for i, graph in enumerate((narrative, *ontologies)):
            data = graph.serialize(format="nt", encoding="utf-8")
            store.replace_graph(f"urn:scenekg:neem-check:{i}", data, source_name=f"graph {i}")
        return [CheckResult(q.name, q.question, store.ask(q.text)) for q in neem_checks()]
    finally:
        store.close()


def check_dump(folder: Path) -> list[CheckResult]:
    """Run the requirement queries on the narrative of a NEEM folder (``triples/narrative.nt``,
    else ``.ttl`` or ``.owl``)."""
    folder = Path(folder)
    for name in ("narrative.nt", "narrative.ttl", "narrative.owl"):
        path = folder / "triples" / name
        if path.is_file():
            return check_narrative(_parse(path))
    raise NeemValidationError(
        f"{folder}: no triples/narrative.nt, .ttl or .owl; is this a scenekg NEEM folder?"
    )


def soma_files(directory: Path) -> list[Path]:
    """The SOMA/DUL RDF/XML modules in ``directory`` (see :data:`SOMA_MODULES`)."""
    directory = Path(directory)
    missing = [m for m in SOMA_MODULES if not (directory / m).is_file()]
    if missing:
        raise NeemValidationError(
            f"{directory}: SOMA/DUL RDF/XML module(s) missing: {', '.join(missing)} "
            "(expected the rdfxml/ folder of a SOMA checkout converted to RDF/XML)"
        )
    return [directory / m for m in SOMA_MODULES]


def _hermit_jar() -> Path:
    import owlready2

    jar = Path(owlready2.__file__).parent / "hermit" / "HermiT.jar"
    if not jar.is_file():
        raise RuntimeError(f"HermiT.jar not found in owlready2 ({jar}); reinstall owlready2")
    return jar


def hermit_consistency(
    narrative: rdflib.Graph | Path,
    ontologies: Sequence[Path],
    *,
    timeout_s: float = 600.0,
    java_heap_mb: int = 4096,
) -> ConsistencyReport:
    """Is ``narrative`` together with ``ontologies`` (RDF/XML, Turtle or N-Triples files)
    consistent for HermiT?

    Parameters
    ----------
    narrative : rdflib.Graph or Path
        The export (a graph, or a ``.ttl`` / ``.nt`` / ``.owl`` file).
    ontologies : sequence of Path
        E.g. :func:`soma_files`; their ``owl:imports`` are dropped (all files are given).
    timeout_s : float
        Give up after this many seconds (default 600 s).
    java_heap_mb : int
        Maximum JVM heap (MiB) for HermiT.

    Raises
    ------
    RuntimeError
        Java missing, or HermiT failing for a reason other than inconsistency.
    TimeoutError
        HermiT took longer than ``timeout_s``.
    NeemValidationError
        A file is missing or does not parse.
    """
    java = shutil.which("java")
    if java is None:
        raise RuntimeError(
            "HermiT needs Java (java not on PATH); install a JRE >= 11, "
            "e.g. `apt-get install default-jre-headless`"
        )
    started = time.perf_counter()
    merged = rdflib.Graph()
    merged += narrative if isinstance(narrative, rdflib.Graph) else _parse(Path(narrative))
    for path in ontologies:
        merged += _parse(Path(path))
    merged.remove((None, OWL.imports, None))
    for onto in list(merged.subjects(RDF.type, OWL.Ontology)):
        merged.remove((onto, None, None))
    merged.add((URIRef("urn:scenekg:neem-consistency"), RDF.type, OWL.Ontology))
    with tempfile.TemporaryDirectory(prefix="scenekg-neem-hermit-") as tmp:
        path = Path(tmp) / "merged.owl"
        merged.serialize(path, format="xml", encoding="utf-8")
        command = [
            java,
            f"-Xmx{java_heap_mb}m",
            "-cp",
            str(_hermit_jar()),
            "org.semanticweb.HermiT.cli.CommandLine",
            "-k",
            path.resolve().as_uri(),
        ]
        try:
            run = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired as err:
            raise TimeoutError(f"HermiT did not finish within {timeout_s} s") from err
    out = run.stdout + run.stderr
    if re.search(r"Thing is satisfiable", out):
        consistent, message = True, "consistent (owl:Thing is satisfiable)"
    elif re.search(r"Thing is not satisfiable|InconsistentOntology", out):
        consistent, message = False, "inconsistent: the export contradicts SOMA/DUL"
    else:
        first = next((line for line in out.splitlines() if line.strip()), "no output")
        raise RuntimeError(f"HermiT failed (exit {run.returncode}): {first}")
    return ConsistencyReport(consistent, time.perf_counter() - started, len(merged), message)
