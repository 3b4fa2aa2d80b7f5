"""Checks on the shipped ontology: syntax, the conventions of ``docs/ontology-conventions.md``,
and OWL reasoning with HermiT.

This is the pure core behind ``scenekg validate``; it prints nothing and returns values or raises.

- :func:`parse_ontology_file` / :func:`load_ontology_graph` parse Turtle and turn syntax errors
  into :class:`OntologyError` messages of the form ``FILE:LINE:COL: message``.
- :func:`static_problems` checks the conventions on an :class:`rdflib.Graph` (declarations,
  ``@en`` labels and definitions, annotation properties, punning, typo IRIs, the
  ``owl:disjointUnionOf`` lists whose order is the numpy code of each relation);
  :func:`check_ontology_files` does the same and names the file of each problem.
- :func:`undeclared_terms` tells which of some IRIs (e.g. those used in ``queries/``) are missing.
- :func:`reason_with_hermit` runs HermiT (bundled with owlready2) for consistency and
  unsatisfiable classes.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pyoxigraph
import rdflib
from rdflib import RDF, RDFS, BNode, Literal, URIRef
from rdflib.namespace import OWL, SKOS
from rdflib.plugins.parsers.notation3 import BadSyntax

from kg.base.resources import ontology_files
from kg.base.vocab import ACT, QS

__all__ = [
    "OUR_NAMESPACES",
    "OntologyError",
    "Problem",
    "ReasoningReport",
    "check_ontology_files",
    "declared_terms",
    "load_ontology_graph",
    "parse_ontology_file",
    "reason_with_hermit",
    "static_problems",
    "undeclared_terms",
]


#: The term namespaces whose terms we own and therefore check strictly.
OUR_NAMESPACES: tuple[str, ...] = (str(QS), str(ACT))

#: ``rdf:type`` values that count as an OWL declaration of a term.
DECLARATION_TYPES: tuple[URIRef, ...] = (
    OWL.Class,
    OWL.ObjectProperty,
    OWL.DatatypeProperty,
    OWL.AnnotationProperty,
    OWL.NamedIndividual,
    RDFS.Datatype,
)

_PROPERTY_TYPES = (OWL.ObjectProperty, OWL.DatatypeProperty, OWL.AnnotationProperty)

# Pairs of declarations OWL 2 DL forbids on one IRI (class/individual punning is legal).
_ILLEGAL_PUNS: tuple[tuple[URIRef, URIRef], ...] = (
    (OWL.ObjectProperty, OWL.DatatypeProperty),
    (OWL.ObjectProperty, OWL.AnnotationProperty),
    (OWL.DatatypeProperty, OWL.AnnotationProperty),
    *((OWL.Class, p) for p in _PROPERTY_TYPES),
    (OWL.Class, RDFS.Datatype),
)

# The reserved vocabularies: their predicates need no declaration, but must exist (typo check).
_BUILTIN_VOCABULARIES = (RDF, RDFS, OWL)

SHORT_NAME = QS.shortName


class OntologyError(Exception):
    """An ontology file cannot be read; the message names the file (and line and column)."""


@dataclass(frozen=True)
class Problem:
    """One violation of the ontology conventions.

    Attributes
    ----------
    file : Path or None
        The file the offending term is defined (or else used) in; None when unknown.
    term : str
        The IRI the problem is about.
    kind : str
        A stable tag: ``undeclared-term``, ``missing-label``, ``missing-definition``,
        ``undeclared-annotation-property``, ``unknown-builtin``, ``punning``,
        ``bad-disjoint-union``, ``missing-short-name``, ``bad-short-name``.
    message : str
        A sentence for humans.
    """

    file: Path | None
    term: str
    kind: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}: " if self.file is not None else ""
        return f"{where}{self.kind}: {self.message}"


@dataclass
class ReasoningReport:
    """The outcome of one HermiT run.

    Attributes
    ----------
    consistent : bool
        False if the ontology has no model (then ``unsatisfiable`` is empty: nothing classified).
    unsatisfiable : list of str
        IRIs of the named classes equivalent to ``owl:Nothing``, sorted.
    seconds : float
        Wall time including the Turtle conversion and the JVM start.
    message : str
        A one-line summary.
    """

    consistent: bool
    unsatisfiable: list[str] = field(default_factory=list)
    seconds: float = 0.0
    message: str = ""

    @property
    def ok(self) -> bool:
        """True when consistent and every named class is satisfiable."""
        return self.consistent and not self.unsatisfiable


# --------------------------------------------------------------------------------------------
# Parsing


_OXIGRAPH_LOCATION = re.compile(r"^Parser error (?:at|between) [^:]*:\s*")


def parse_ontology_file(path: Path) -> rdflib.Graph:
    """Parse one Turtle file.

    Parameters
    ----------
    path : Path
        A Turtle file.

    Returns
    -------
    rdflib.Graph
        Its triples, with the file's prefixes bound.

    Raises
    ------
    OntologyError
        If the file is missing or not valid Turtle; the message reads ``FILE:LINE:COL: what``.
    """
    path = Path(path)
    if not path.is_file():
        raise OntologyError(f"{path}: no such file")
    base = path.resolve().as_uri()
    # oxigraph first: it reports line *and* column, and is strict where rdflib is lenient.
    try:
        for _ in pyoxigraph.parse(path=path, format=pyoxigraph.RdfFormat.TURTLE, base_iri=base):
            pass
    except SyntaxError as err:
        what = _OXIGRAPH_LOCATION.sub("", err.msg or str(err))
        raise OntologyError(f"{path}:{err.lineno}:{err.offset}: {what}") from err
    graph = rdflib.Graph()
    try:
        graph.parse(path, format="turtle", publicID=base)
    except BadSyntax as err:  # oxigraph accepted it; rdflib only knows the line
        raise OntologyError(f"{path}:{err.lines + 1}:1: {err._why}") from err
    return graph


def load_ontology_graph(paths: Sequence[Path] | None = None) -> rdflib.Graph:
    """Parse several Turtle files into one graph.

    Parameters
    ----------
    paths : sequence of Path, optional
        Defaults to the shipped ontology files (:func:`kg.base.resources.ontology_files`).

    Returns
    -------
    rdflib.Graph
        The union of the files' triples (blank nodes kept apart per file).

    Raises
    ------
    OntologyError
        On the first file that is missing or has a syntax error.
    """
    return _union(_parse_each(paths).values())


def _parse_each(paths: Sequence[Path] | None) -> dict[Path, rdflib.Graph]:
    chosen = ontology_files() if paths is None else paths
    return {Path(p): parse_ontology_file(Path(p)) for p in chosen}


def _union(graphs: Iterable[rdflib.Graph]) -> rdflib.Graph:
    union = rdflib.Graph()
    for graph in graphs:
        union += graph
        for prefix, namespace in graph.namespaces():
            union.bind(prefix, namespace, override=False)
    return union


# --------------------------------------------------------------------------------------------
# Static checks


def declared_terms(graph: rdflib.Graph) -> set[str]:
    """IRIs that carry an OWL declaration (see ``DECLARATION_TYPES``) in ``graph``."""
    return {
        str(s)
        for t in DECLARATION_TYPES
        for s in graph.subjects(RDF.type, t)
        if isinstance(s, URIRef)
    }


def undeclared_terms(iris: Iterable[str], graph: rdflib.Graph) -> list[str]:
    """Which of ``iris`` lie in our namespaces but are not declared in ``graph``.

    Parameters
    ----------
    iris : iterable of str
        Candidate IRIs, e.g. every ``qs:``/``act:`` IRI found in ``queries/*.rq`` and the code.
        IRIs outside :data:`OUR_NAMESPACES` are ignored.
    graph : rdflib.Graph
        The ontology (see :func:`load_ontology_graph`).

    Returns
    -------
    list of str
        The undeclared ones, without duplicates, in the order first given.
    """
    declared = declared_terms(graph)
    ours = (str(i) for i in iris if str(i).startswith(OUR_NAMESPACES))
    return [i for i in dict.fromkeys(ours) if i not in declared]


def static_problems(
    graph: rdflib.Graph,
    *,
    namespaces: Sequence[str] = OUR_NAMESPACES,
    sources: Mapping[Path, rdflib.Graph] | None = None,
) -> list[Problem]:
    """Check the ontology conventions (``docs/ontology-conventions.md``) on a graph.

    Parameters
    ----------
    graph : rdflib.Graph
        The ontology, typically all files together so that cross-file references resolve.
    namespaces : sequence of str
        Term namespaces held to the strict rules (declaration, label, definition, no typos).
    sources : mapping of Path to rdflib.Graph, optional
        The per-file graphs ``graph`` was built from; used only to fill :attr:`Problem.file`.

    Returns
    -------
    list of Problem
        Sorted by file, term and kind; empty when the ontology follows the conventions.
    """
    namespaces = tuple(str(n) for n in namespaces)
    found = [
        *_undeclared_problems(graph, namespaces),
        *_annotation_problems(graph, namespaces),
        *_undeclared_predicate_problems(graph, namespaces),
        *_punning_problems(graph),
        *_disjoint_union_problems(graph),
    ]
    if sources:
        found = [_with_file(p, sources) for p in found]
    return sorted(set(found), key=lambda p: (str(p.file or ""), p.term, p.kind, p.message))


def check_ontology_files(paths: Sequence[Path] | None = None) -> list[Problem]:
    """Parse files and run :func:`static_problems` on their union, naming each problem's file.

    Parameters
    ----------
    paths : sequence of Path, optional
        Turtle files; defaults to the shipped ontology (:func:`kg.base.resources.ontology_files`).

    Returns
    -------
    list of Problem
        As :func:`static_problems`, each with the file that defines (or else uses) its term.

    Raises
    ------
    OntologyError
        If a file is missing or has a syntax error.
    """
    each = _parse_each(paths)
    return static_problems(_union(each.values()), sources=each)


def _undeclared_problems(graph: rdflib.Graph, namespaces: Sequence[str]) -> list[Problem]:
    # Set operations on the distinct nodes: rdflib's SPARQL takes seconds for this on qs.ttl.
    declared = declared_terms(graph)
    positions = {
        "subject": graph.subjects(unique=True),
        "predicate": graph.predicates(unique=True),
        "object": graph.objects(unique=True),
    }
    seen: set[str] = set()
    problems = []
    for where, nodes in positions.items():
        ours = {str(n) for n in nodes if isinstance(n, URIRef) and str(n).startswith(namespaces)}
        for term in sorted(ours - declared - seen):
            seen.add(term)
            hint = "" if where == "subject" else " (a typo, or a term nobody declared?)"
            problems.append(
                Problem(
                    None,
                    term,
                    "undeclared-term",
                    f"{_short(URIRef(term), graph)} is used as {where} but has no OWL "
                    f"declaration (owl:Class, owl:ObjectProperty, …){hint}",
                )
            )
    return problems


def _annotation_problems(graph: rdflib.Graph, namespaces: Sequence[str]) -> list[Problem]:
    ours = {t for t in declared_terms(graph) if t.startswith(namespaces)}
    required = {"missing-label": RDFS.label, "missing-definition": SKOS.definition}
    problems = []
    for kind, prop in required.items():
        annotated = {
            str(s)
            for s, text in graph.subject_objects(prop)
            if isinstance(text, Literal) and _is_english(text)
        }
        problems.extend(
            Problem(
                None,
                term,
                kind,
                f"{_short(URIRef(term), graph)} has no {_short(prop, graph)} with language tag @en",
            )
            for term in sorted(ours - annotated)
        )
    return problems


def _undeclared_predicate_problems(graph: rdflib.Graph, namespaces: Sequence[str]) -> list[Problem]:
    declared = {s for t in _PROPERTY_TYPES for s in graph.subjects(RDF.type, t)}
    problems = []
    for prop in sorted(set(graph.predicates(unique=True)) - declared):
        if str(prop).startswith(namespaces):
            continue  # _undeclared_problems reports our own terms
        vocabulary = next((v for v in _BUILTIN_VOCABULARIES if str(prop).startswith(str(v))), None)
        if vocabulary is not None:
            if prop not in vocabulary:
                problems.append(
                    Problem(
                        None,
                        str(prop),
                        "unknown-builtin",
                        f"{_short(prop, graph)} is not a term of {vocabulary} (typo?)",
                    )
                )
            continue
        problems.append(
            Problem(
                None,
                str(prop),
                "undeclared-annotation-property",
                f"{_short(prop, graph)} is used as a predicate but not declared "
                "owl:AnnotationProperty (OWL 2 DL requires the declaration)",
            )
        )
    return problems


def _punning_problems(graph: rdflib.Graph) -> list[Problem]:
    pairs = " ".join(f"({a.n3()} {b.n3()})" for a, b in _ILLEGAL_PUNS)
    query = f"""
        SELECT DISTINCT ?x ?a ?b WHERE {{
            VALUES (?a ?b) {{ {pairs} }}
            ?x a ?a , ?b .
        }}"""
    return [
        Problem(
            None,
            str(x),
            "punning",
            f"{_short(x, graph)} is declared both {_short(a, graph)} and {_short(b, graph)} "
            "(illegal punning in OWL 2 DL)",
        )
        for x, a, b in graph.query(query)
    ]


def _disjoint_union_problems(graph: rdflib.Graph) -> list[Problem]:
    problems = []
    for cls, head in graph.subject_objects(OWL.disjointUnionOf):
        where = f"owl:disjointUnionOf of {_short(cls, graph)}"
        members, error = _walk_list(graph, head)
        errors = [error] if error else _member_errors(graph, members)
        problems.extend(
            Problem(None, str(cls), "bad-disjoint-union", f"{where}: {e}") for e in errors
        )
        if not error:
            problems.extend(_short_name_problems(graph, cls, members))
    return problems


def _walk_list(graph: rdflib.Graph, head: rdflib.term.Node) -> tuple[list, str | None]:
    """The members of an RDF list, or an error saying how it is malformed."""
    members: list = []
    visited: set = set()
    node = head
    while node != RDF.nil:
        if not isinstance(node, BNode):
            return (
                members,
                f"list node {node.n3()} is not a blank node (or the list does not end in rdf:nil)",
            )
        if node in visited:
            return members, "the RDF list has a cycle"
        visited.add(node)
        firsts = list(graph.objects(node, RDF.first))
        rests = list(graph.objects(node, RDF.rest))
        if len(firsts) != 1 or len(rests) != 1:
            return members, (
                f"list node after {len(members)} member(s) has {len(firsts)} rdf:first and "
                f"{len(rests)} rdf:rest (needs exactly one each)"
            )
        members.append(firsts[0])
        node = rests[0]
    return members, None


def _member_errors(graph: rdflib.Graph, members: list) -> list[str]:
    errors = []
    if len(members) < 2:
        errors.append(f"has {len(members)} member(s); a disjoint union needs at least two")
    anonymous = [m for m in members if not isinstance(m, URIRef)]
    if anonymous:
        errors.append(
            f"{len(anonymous)} member(s) are not named classes; the list position is the "
            "relation's code, so every member must be an IRI"
        )
    duplicates = sorted({_short(m, graph) for m in members if members.count(m) > 1})
    if duplicates:
        errors.append(f"lists {', '.join(duplicates)} more than once")
    return errors


def _short_name_problems(
    graph: rdflib.Graph, cls: rdflib.term.Node, members: list
) -> list[Problem]:
    where = f"member of the disjoint union of {_short(cls, graph)}"
    problems = []
    by_name: dict[str, list[str]] = {}
    for member in (m for m in dict.fromkeys(members) if isinstance(m, URIRef)):
        names = [str(n) for n in graph.objects(member, SHORT_NAME) if isinstance(n, Literal)]
        if len(names) != 1:
            problems.append(
                Problem(
                    None,
                    str(member),
                    "missing-short-name",
                    f"{_short(member, graph)} ({where}) has {len(names)} qs:shortName literals; "
                    "needs exactly one",
                )
            )
            continue
        if not names[0] or names[0] != names[0].lower():
            problems.append(
                Problem(
                    None,
                    str(member),
                    "bad-short-name",
                    f'qs:shortName "{names[0]}" of {_short(member, graph)} must be non-empty '
                    "lower case",
                )
            )
        by_name.setdefault(names[0], []).append(_short(member, graph))
    problems.extend(
        Problem(
            None,
            str(cls),
            "bad-short-name",
            f'{where.removeprefix("member of the ")}: qs:shortName "{n}" is used by '
            + ", ".join(ms),
        )
        for n, ms in by_name.items()
        if len(ms) > 1
    )
    return problems


def _short(term: rdflib.term.Node, graph: rdflib.Graph) -> str:
    if isinstance(term, URIRef):
        try:
            return graph.namespace_manager.curie(term, generate=False)
        except (KeyError, ValueError):
            return term.n3()
    return term.n3()


def _with_file(problem: Problem, sources: Mapping[Path, rdflib.Graph]) -> Problem:
    term = URIRef(problem.term)
    patterns = [(term, None, None), (None, term, None), (None, None, term)]
    for pattern in patterns:
        for path, graph in sources.items():
            if pattern in graph:
                return Problem(path, problem.term, problem.kind, problem.message)
    return problem


# --------------------------------------------------------------------------------------------
# Reasoning


def reason_with_hermit(
    paths: Sequence[Path] | None = None, *, timeout_s: float = 300
) -> ReasoningReport:
    """Check consistency and class satisfiability with HermiT (via owlready2).

    Each Turtle file is converted with rdflib (owlready2 cannot read Turtle) and loaded into a
    fresh :class:`owlready2.World`. ``owl:imports`` must be satisfied by the given files
    themselves; they are never fetched.

    Parameters
    ----------
    paths : sequence of Path, optional
        Turtle files; defaults to the shipped ontology (:func:`kg.base.resources.ontology_files`).
    timeout_s : float
        Give up after this many seconds of reasoning.

    Returns
    -------
    ReasoningReport

    Raises
    ------
    RuntimeError
        If ``java`` is not on ``PATH`` or HermiT fails for another reason than inconsistency.
    OntologyError
        If a file has a syntax error or imports an ontology that is not among ``paths``.
    TimeoutError
        If HermiT takes longer than ``timeout_s``.
    """
    if shutil.which("java") is None:
        raise RuntimeError(
            "HermiT needs Java (java not on PATH); install a JRE >= 11, "
            "e.g. `apt-get install default-jre-headless`"
        )
    started = time.perf_counter()
    graphs = _parse_each(paths)
    _check_imports_resolve(graphs)

    import owlready2  # slow to import: only when reasoning
    from owlready2 import reasoning

    world = owlready2.World()
    try:
        with tempfile.TemporaryDirectory(prefix="scenekg-hermit-") as tmp:
            for path, graph in graphs.items():
                _load_into_world(world, path, graph, Path(tmp))
            consistent, message = _run_hermit(world, reasoning, timeout_s)
        unsatisfiable = _unsatisfiable_classes(world) if consistent else []
    finally:
        world.close()
    if consistent:
        message = f"consistent; {len(unsatisfiable)} unsatisfiable class(es)" + (
            ": " + ", ".join(unsatisfiable) if unsatisfiable else ""
        )
    return ReasoningReport(consistent, unsatisfiable, time.perf_counter() - started, message)


def _unsatisfiable_classes(world) -> list[str]:
    # owl:Nothing is trivially among the classes equivalent to itself.
    return sorted({c.iri for c in world.inconsistent_classes()} - {str(OWL.Nothing)})


def _ontology_iris(graph: rdflib.Graph) -> set[str]:
    iris = {str(o) for o in graph.subjects(RDF.type, OWL.Ontology) if isinstance(o, URIRef)}
    return iris | {str(v) for v in graph.objects(None, OWL.versionIRI)}


def _check_imports_resolve(graphs: Mapping[Path, rdflib.Graph]) -> None:
    available = set().union(*(_ontology_iris(g) for g in graphs.values())) if graphs else set()
    for path, graph in graphs.items():
        for imported in graph.objects(None, OWL.imports):
            if str(imported) not in available:
                raise OntologyError(
                    f"{path}: owl:imports <{imported}> is not among the files given "
                    "(imports are never fetched from the network; pass its file too)"
                )


def _load_into_world(world, path: Path, graph: rdflib.Graph, tmp: Path) -> None:
    # The imports are all loaded explicitly, so drop them: owlready2 would otherwise try to
    # resolve each by downloading it when the import order differs from the load order.
    copy = rdflib.Graph()
    copy += graph
    copy.remove((None, OWL.imports, None))
    # N-Triples rather than RDF/XML: RDF/XML cannot write every predicate IRI.
    converted = tmp / f"{path.stem}.nt"
    copy.serialize(converted, format="nt", encoding="utf-8")
    iris = sorted(str(o) for o in copy.subjects(RDF.type, OWL.Ontology))
    onto = world.get_ontology(iris[0] if iris else converted.resolve().as_uri())
    with converted.open("rb") as handle:
        onto.load(fileobj=handle, format="ntriples")


def _run_hermit(world, reasoning, timeout_s: float) -> tuple[bool, str]:
    import owlready2

    # owlready2 exposes no timeout; its subprocess keyword arguments are the only hook.
    saved = dict(reasoning._subprocess_kargs)
    reasoning._subprocess_kargs["timeout"] = timeout_s
    try:
        owlready2.sync_reasoner(world, infer_property_values=False, debug=0)
    except owlready2.OwlReadyInconsistentOntologyError:
        return False, "inconsistent: the ontology has no model"
    except subprocess.TimeoutExpired as err:
        raise TimeoutError(f"HermiT did not finish within {timeout_s} s") from err
    except owlready2.OwlReadyJavaError as err:
        raise RuntimeError(f"HermiT failed: {err}") from err
    finally:
        reasoning._subprocess_kargs.clear()
        reasoning._subprocess_kargs.update(saved)
    return True, ""


def _is_english(text: Literal) -> bool:
    language = (text.language or "").lower()
    return language == "en" or language.startswith("en-")
