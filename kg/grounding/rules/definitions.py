"""Interaction and permission definitions in ontology data: the compiled form and loading.

:func:`load_definitions` reads every ``act:InteractionDefinition`` and
``act:PermissionDefinition`` node of the shipped ontology (and of any extra Turtle file) into
a :class:`RuleSet`: conditions with their fact types and role-bound variables, variable
constraints (class, part-of, distinct), Allen constraints between condition intervals and how
the derived interval is formed. Loading checks what an engine could not: undefined fact types,
roles or interval names (naming the definition and its file), and cycles without progress;
it orders the definitions into strata (strongly connected components of "uses a class another
definition derives"). The semantics of evaluation is in :mod:`kg.grounding.rules.interactions`; the
contract is ``docs/interactions.md``.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rdflib
from rdflib import RDF, RDFS, BNode, Literal, URIRef
from rdflib.collection import Collection
from rdflib.namespace import OWL

from kg.base.resources import ontology_files
from kg.base.vocab import ACT, QS
from kg.base.vocab import qname as project_qname
from kg.grounding.facts import MAX_ARGS
from kg.grounding.time.allen import (
    AFTER,
    BEFORE,
    CONTAINS,
    DURING,
    EQUALS,
    FINISHED_BY,
    FINISHES,
    MEETS,
    MET_BY,
    OVERLAPPED_BY,
    OVERLAPS,
    STARTED_BY,
    STARTS,
)
from kg.grounding.time.allen import CALCULUS as ALLEN
from kg.grounding.time.allen import converse as allen_converse

__all__ = [
    "FLUENT_ROLES",
    "Argument",
    "Condition",
    "DefinitionError",
    "InteractionDefinition",
    "PermissionDefinition",
    "RuleSet",
    "TemporalConstraint",
    "Variables",
    "load_definitions",
    "qname",
]

#: Argument positions of fluent facts, by role (docs/ontology-conventions.md).
FLUENT_ROLES: tuple[str, ...] = (str(QS.subject), str(QS.object), str(QS.reference))

_ALLEN_BY_IRI = {iri: code for code, iri in enumerate(ALLEN.relations)}
#: One interval pair (subject, object) realising each Allen relation, for the progress check.
_EXAMPLES = {
    BEFORE: ((0, 1), (2, 3)),
    AFTER: ((2, 3), (0, 1)),
    MEETS: ((0, 1), (1, 2)),
    MET_BY: ((1, 2), (0, 1)),
    OVERLAPS: ((0, 2), (1, 3)),
    OVERLAPPED_BY: ((1, 3), (0, 2)),
    STARTS: ((0, 1), (0, 2)),
    STARTED_BY: ((0, 2), (0, 1)),
    DURING: ((1, 2), (0, 3)),
    CONTAINS: ((0, 3), (1, 2)),
    FINISHES: ((1, 2), (0, 2)),
    FINISHED_BY: ((0, 2), (1, 2)),
    EQUALS: ((0, 1), (0, 1)),
}


class DefinitionError(ValueError):
    """A definition cannot be loaded; the message names the file, the definition and the
    offending name."""


# --------------------------------------------------------------------------------------------
# Compiled definitions
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Argument:
    """``act:argument``: the fact argument given by ``role`` is bound to ``variable``."""

    role: str
    variable: str


@dataclass(frozen=True)
class Condition:
    """``act:condition``: a fact of (a subclass of) ``fact_type`` holds in interval ``name``."""

    name: str
    fact_type: str
    arguments: tuple[Argument, ...]

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(a.variable for a in self.arguments))


@dataclass(frozen=True)
class TemporalConstraint:
    """``first R second`` for R in ``relations`` (Allen codes, a disjunction).

    ``max_gap_frames`` bounds the gap of ``before``/``after``; ``unbounded`` allows any gap.
    """

    first: str
    second: str
    relations: frozenset[int]
    max_gap_frames: int | None = None
    unbounded: bool = False

    def relations_from(self, name: str) -> frozenset[int]:
        """The allowed relations read with ``name`` as the subject."""
        if name == self.first:
            return self.relations
        codes = np.fromiter(self.relations, dtype=np.int8, count=len(self.relations))
        return frozenset(allen_converse(codes).tolist())


@dataclass(frozen=True)
class Variables:
    """Variable constraints shared by interaction and permission definitions."""

    #: var -> tuple of alternatives; each alternative is a tuple of class IRIs (any of them)
    classes: Mapping[str, tuple[tuple[str, ...], ...]]
    #: (part variable, whole variable)
    part_of: tuple[tuple[str, str], ...]
    #: pairs of variables whose entities must differ
    distinct: tuple[tuple[str, str], ...]
    #: var -> class IRIs the entity must not belong to (act:variableNotClass)
    excluded: Mapping[str, tuple[str, ...]] = field(default_factory=dict)

    def constrained(self) -> tuple[str, ...]:
        """The variables with a class constraint of either kind."""
        return tuple(sorted({*self.classes, *self.excluded}))


@dataclass(frozen=True)
class InteractionDefinition:
    """A compiled ``act:InteractionDefinition``.

    ``roles`` are the role IRIs in argument order (``act:position``), so the graph writer can
    emit ``qs:agent <P>`` etc. for the derived facts; ``role_variables`` are the variables
    bound to them. The derived interval is ``[begins_with.begin, ends_with.end)``, or ends at
    ``ends_at_beginning_of.begin``, or is the common part of the ``holds_throughout``
    conditions.
    """

    iri: str
    defines: str
    roles: tuple[str, ...]
    role_variables: tuple[str, ...]
    conditions: tuple[Condition, ...]
    temporal: tuple[TemporalConstraint, ...]
    variables: Variables
    begins_with: str | None
    ends_with: str | None
    ends_at_beginning_of: str | None
    holds_throughout: tuple[str, ...]
    min_duration_frames: int
    source: Path | None = None

    def condition(self, name: str) -> Condition:
        return next(c for c in self.conditions if c.name == name)


@dataclass(frozen=True)
class PermissionDefinition:
    """A compiled ``act:PermissionDefinition`` (poss_at; see ``kg.grounding.rules.permissions``)."""

    iri: str
    defines: str
    roles: tuple[str, ...]
    role_variables: tuple[str, ...]
    blocked_by: tuple[Condition, ...]
    unless: tuple[Condition, ...]
    variables: Variables
    source: Path | None = None


# --------------------------------------------------------------------------------------------
# The ontology as the engine needs it: declarations and subclass closure
# --------------------------------------------------------------------------------------------


class _Ontology:
    """Declared classes and properties and the subclass closure of the loaded graphs."""

    def __init__(self, graph: rdflib.Graph) -> None:
        self.graph = graph
        self.classes = {
            str(s) for s in graph.subjects(RDF.type, OWL.Class) if isinstance(s, URIRef)
        }
        self.properties = {
            str(s)
            for t in (OWL.ObjectProperty, OWL.DatatypeProperty, OWL.AnnotationProperty)
            for s in graph.subjects(RDF.type, t)
            if isinstance(s, URIRef)
        }
        children: dict[str, set[str]] = {}

        def edge(sub: str, sup: str) -> None:
            children.setdefault(sup, set()).add(sub)

        for s, o in graph.subject_objects(RDFS.subClassOf):
            if isinstance(s, URIRef) and isinstance(o, URIRef):
                edge(str(s), str(o))
        for s, o in graph.subject_objects(OWL.equivalentClass):
            for a, b in ((s, o), (o, s)):
                if isinstance(a, URIRef) and isinstance(b, URIRef):
                    edge(str(a), str(b))
                elif isinstance(a, URIRef) and isinstance(b, BNode):
                    for head in graph.objects(b, OWL.unionOf):
                        for m in Collection(graph, head):
                            if isinstance(m, URIRef):
                                edge(str(m), str(a))
        for s, head in graph.subject_objects(OWL.disjointUnionOf):
            for m in Collection(graph, head):
                if isinstance(s, URIRef) and isinstance(m, URIRef):
                    edge(str(m), str(s))
        self._children = children

    @functools.cache  # noqa: B019 (one instance per RuleSet, kept for its lifetime)
    def closure(self, iri: str) -> frozenset[str]:
        """``iri`` and every class below it."""
        seen = {iri}
        todo = [iri]
        while todo:
            for c in self._children.get(todo.pop(), ()):
                if c not in seen:
                    seen.add(c)
                    todo.append(c)
        return frozenset(seen)

    @functools.cache  # noqa: B019
    def restricted(self, iri: str) -> tuple[frozenset[str], tuple[tuple[int, str], ...]] | None:
        """For ``iri ≡ B ⊓ ∃p.K ⊓ …`` (p a fluent argument role): (closure of B, ((position,
        K), …)); None if the class has no such definition."""
        g = self.graph
        for eq in g.objects(URIRef(iri), OWL.equivalentClass):
            for head in g.objects(eq, OWL.intersectionOf):
                bases, restrictions = [], []
                for m in Collection(g, head):
                    if isinstance(m, URIRef):
                        bases.append(str(m))
                        continue
                    prop = g.value(m, OWL.onProperty)
                    some = g.value(m, OWL.someValuesFrom)
                    if str(prop) in FLUENT_ROLES and isinstance(some, URIRef):
                        restrictions.append((FLUENT_ROLES.index(str(prop)), str(some)))
                    else:
                        bases = []
                        break
                if len(bases) == 1 and restrictions:
                    return self.closure(bases[0]), tuple(restrictions)
        return None


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


@functools.cache
def _parse_cached(path: str, mtime_ns: int, size: int) -> rdflib.Graph:
    fmt = rdflib.util.guess_format(path) or "turtle"
    return rdflib.Graph().parse(path, format=fmt)


def _parse(path: Path) -> rdflib.Graph:
    stat = path.stat()
    return _parse_cached(str(path), stat.st_mtime_ns, stat.st_size)


class _Reader:
    """Reads the definition nodes of one file; every error names the file and definition."""

    def __init__(self, graph: rdflib.Graph, path: Path | None, ontology: _Ontology) -> None:
        self.g, self.path, self.onto = graph, path, ontology
        self.node: URIRef | None = None

    def fail(self, message: str) -> DefinitionError:
        return DefinitionError(f"{self.path}: definition <{self.node}>: {message}")

    def one(self, subject, prop, kind: str, *, required: bool = True):
        values = list(self.g.objects(subject, prop))
        if len(values) > 1:
            raise self.fail(f"more than one {qname(prop)} on a {kind}")
        if not values:
            if required:
                raise self.fail(f"a {kind} has no {qname(prop)}")
            return None
        return values[0]

    def text(self, subject, prop, kind: str, *, required: bool = True) -> str | None:
        value = self.one(subject, prop, kind, required=required)
        if value is None:
            return None
        if not isinstance(value, Literal):
            raise self.fail(f"{qname(prop)} of a {kind} must be a literal, got {value}")
        return str(value)

    def integer(self, subject, prop, kind: str) -> int | None:
        value = self.one(subject, prop, kind, required=False)
        if value is None:
            return None
        try:
            number = int(value.toPython()) if isinstance(value, Literal) else None
        except (TypeError, ValueError):
            number = None
        if number is None or number < 0:
            raise self.fail(f"{qname(prop)} must be a non-negative integer, got {value!r}")
        return number

    def iri(self, subject, prop, kind: str) -> str:
        value = self.one(subject, prop, kind)
        if not isinstance(value, URIRef):
            raise self.fail(f"{qname(prop)} of a {kind} must be an IRI, got {value!r}")
        return str(value)

    def defined_class(self) -> str:
        cls = self.iri(self.node, ACT.defines, "definition")
        if cls not in self.onto.classes:
            raise self.fail(
                f"act:defines {qname(cls)}, which is not a class declared in the loaded ontology"
            )
        return cls

    def roles(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        bindings = []
        for b in self.g.objects(self.node, ACT.roleBinding):
            role = self.iri(b, ACT.role, "role binding")
            if role not in self.onto.properties:
                raise self.fail(
                    f"undefined role {qname(role)} in act:roleBinding (not a property declared "
                    "in the loaded ontology)"
                )
            var = self.text(b, ACT.variable, "role binding")
            pos = self.integer(b, ACT.position, "role binding")
            if pos is None:
                raise self.fail(f"role binding {qname(role)} has no act:position")
            bindings.append((pos, role, var))
        bindings.sort()
        if [p for p, _, _ in bindings] != list(range(len(bindings))):
            raise self.fail(
                "act:position values must be 0 … n-1 without gaps, got "
                f"{[p for p, _, _ in bindings]}"
            )
        if len(bindings) > MAX_ARGS:
            raise self.fail(f"at most {MAX_ARGS} roles, got {len(bindings)}")
        if len({r for _, r, _ in bindings}) != len(bindings):
            raise self.fail("a role is bound twice")
        return tuple(r for _, r, _ in bindings), tuple(v for _, _, v in bindings)

    def condition(self, node, prop) -> Condition:
        kind = qname(prop) + " condition"
        name = self.text(node, ACT.conditionName, kind)
        fact_type = self.iri(node, ACT.factType, kind)
        if fact_type not in self.onto.classes:
            raise self.fail(
                f"condition {name!r}: undefined fluent type {qname(fact_type)} (act:factType is "
                "not a class declared in the loaded ontology)"
            )
        args = []
        for a in self.g.objects(node, ACT.argument):
            role = self.iri(a, ACT.role, f"argument of condition {name!r}")
            var = self.text(a, ACT.variable, f"argument of condition {name!r}")
            args.append(Argument(role, var))
        if not args:
            raise self.fail(f"condition {name!r} has no act:argument")
        args.sort(key=lambda a: a.role)
        if len({a.role for a in args}) != len(args):
            raise self.fail(f"condition {name!r} gives a role twice")
        return Condition(name, fact_type, tuple(args))

    def variables(self) -> Variables:
        classes: dict[str, list[tuple[str, ...]]] = {}
        excluded: dict[str, set[str]] = {}
        part_of, distinct = [], []
        for c in self.g.objects(self.node, ACT.variableConstraint):
            var = self.text(c, ACT.variable, "variable constraint")
            alternatives = sorted(str(k) for k in self.g.objects(c, ACT.variableClass))
            banned = sorted(str(k) for k in self.g.objects(c, ACT.variableNotClass))
            for prop, k in [("variableClass", k) for k in alternatives] + [
                ("variableNotClass", k) for k in banned
            ]:
                if k not in self.onto.classes:
                    raise self.fail(
                        f"variable {var!r}: act:{prop} {qname(k)} is not a class declared "
                        "in the loaded ontology"
                    )
            if alternatives:
                classes.setdefault(var, []).append(tuple(alternatives))
            if banned:
                excluded.setdefault(var, set()).update(banned)
            for whole in sorted(str(w) for w in self.g.objects(c, ACT.partOfVariable)):
                part_of.append((var, whole))
            for other in sorted(str(w) for w in self.g.objects(c, ACT.distinctFrom)):
                distinct.append((var, other))
        return Variables(
            {v: tuple(a) for v, a in sorted(classes.items())},
            tuple(part_of),
            tuple(distinct),
            {v: tuple(sorted(k)) for v, k in sorted(excluded.items())},
        )

    def temporal(self, names: set[str]) -> tuple[TemporalConstraint, ...]:
        out = []
        for t in self.g.objects(self.node, ACT.temporalConstraint):
            first = self.text(t, ACT.first, "temporal constraint")
            second = self.text(t, ACT.second, "temporal constraint")
            for n in (first, second):
                if n not in names:
                    raise self.fail(_unknown_interval(n, "act:temporalConstraint", names))
            rels = set()
            for r in self.g.objects(t, ACT.allenRelation):
                if str(r) not in _ALLEN_BY_IRI:
                    raise self.fail(
                        f"act:allenRelation {qname(r)} is not an Allen base relation "
                        "(a member of qs:AllenFluent)"
                    )
                rels.add(_ALLEN_BY_IRI[str(r)])
            if not rels:
                raise self.fail(
                    f"temporal constraint {first!r}–{second!r} has no act:allenRelation"
                )
            gap = self.integer(t, ACT.maxGapFrames, "temporal constraint")
            unbounded_value = self.one(t, ACT.unbounded, "temporal constraint", required=False)
            unbounded = bool(unbounded_value.toPython()) if unbounded_value is not None else False
            if rels & {BEFORE, AFTER} and gap is None and not unbounded:
                raise self.fail(
                    f"temporal constraint {first!r}–{second!r} allows before/after without "
                    "act:maxGapFrames (an unbounded before joins every earlier fact; say "
                    "act:unbounded true to allow it)"
                )
            out.append(TemporalConstraint(first, second, frozenset(rels), gap, unbounded))
        return tuple(out)

    def check_bound(self, role_vars, variables: Variables, bound: set[str]) -> None:
        derivable = set(bound)
        changed = True
        while changed:
            changed = False
            for part, whole in variables.part_of:
                if part in derivable and whole not in derivable:
                    derivable.add(whole)
                    changed = True
        for part, whole in variables.part_of:
            if part not in derivable:
                raise self.fail(f"variable {part!r} (act:partOfVariable {whole!r}) is never bound")
        used = [
            *role_vars,
            *variables.constrained(),
            *(v for pair in variables.distinct for v in pair),
        ]
        for var in used:
            if var not in derivable:
                raise self.fail(
                    f"variable {var!r} is not bound by any condition or act:partOfVariable link"
                )

    def interaction(self) -> InteractionDefinition:
        defines = self.defined_class()
        roles, role_vars = self.roles()
        conditions = tuple(
            sorted(
                (
                    self.condition(c, ACT.condition)
                    for c in self.g.objects(self.node, ACT.condition)
                ),
                key=lambda c: c.name,
            )
        )
        if not conditions:
            raise self.fail("no act:condition")
        names = {c.name for c in conditions}
        if len(names) != len(conditions):
            raise self.fail("two conditions have the same act:conditionName")
        variables = self.variables()
        self.check_bound(role_vars, variables, {v for c in conditions for v in c.variables})
        temporal = self.temporal(names)
        begins = self.text(self.node, ACT.beginsWith, "definition", required=False)
        ends = self.text(self.node, ACT.endsWith, "definition", required=False)
        ends_at = self.text(self.node, ACT.endsAtBeginningOf, "definition", required=False)
        throughout = tuple(sorted(str(v) for v in self.g.objects(self.node, ACT.holdsThroughout)))
        for prop, value in (
            ("act:beginsWith", begins),
            ("act:endsWith", ends),
            ("act:endsAtBeginningOf", ends_at),
            *(("act:holdsThroughout", v) for v in throughout),
        ):
            if value is not None and value not in names:
                raise self.fail(_unknown_interval(value, prop, names))
        if throughout:
            if begins or ends or ends_at:
                raise self.fail("act:holdsThroughout excludes act:beginsWith/act:endsWith")
        elif begins is None or (ends is None) == (ends_at is None):
            raise self.fail(
                "the interval needs act:beginsWith and one of act:endsWith, "
                "act:endsAtBeginningOf (or act:holdsThroughout)"
            )
        minimum = self.integer(self.node, ACT.minDurationFrames, "definition") or 0
        return InteractionDefinition(
            str(self.node),
            defines,
            roles,
            role_vars,
            conditions,
            temporal,
            variables,
            begins,
            ends,
            ends_at,
            throughout,
            minimum,
            self.path,
        )

    def permission(self) -> PermissionDefinition:
        defines = self.defined_class()
        roles, role_vars = self.roles()
        blocked = tuple(
            self.condition(c, ACT.blockedBy) for c in self.g.objects(self.node, ACT.blockedBy)
        )
        unless = tuple(self.condition(c, ACT.unless) for c in self.g.objects(self.node, ACT.unless))
        if not blocked:
            raise self.fail("no act:blockedBy condition")
        variables = self.variables()
        bound = {v for c in (*blocked, *unless) for v in c.variables}
        # role variables may also range over all entities of their class
        self.check_bound((), variables, bound | set(role_vars))
        return PermissionDefinition(
            str(self.node), defines, roles, role_vars, blocked, unless, variables, self.path
        )


def qname(iri) -> str:
    """``iri`` as ``qs:…`` or ``act:…`` when it is in one of the project's namespaces, else
    ``<iri>`` (for messages and descriptions).

    >>> qname(QS.Touches), qname("http://example.org/x")
    ('qs:Touches', '<http://example.org/x>')
    """
    return project_qname(iri) or f"<{iri}>"


def _unknown_interval(name: str, where: str, names: set[str]) -> str:
    return (
        f"undefined interval name {name!r} in {where} (not an act:conditionName of this "
        f"definition; those are {', '.join(sorted(names))})"
    )


@dataclass(frozen=True)
class RuleSet:
    """Loaded and checked definitions, ready to evaluate.

    ``strata`` lists the interaction definitions grouped by strongly connected component, in
    evaluation order; a component of more than one definition (or one using its own output)
    is iterated to a fixpoint.
    """

    definitions: tuple[InteractionDefinition, ...]
    permissions: tuple[PermissionDefinition, ...]
    strata: tuple[tuple[InteractionDefinition, ...], ...]
    cyclic: tuple[bool, ...]
    ontology: _Ontology = field(repr=False)
    files: tuple[Path, ...] = ()

    @property
    def defined_classes(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(d.defines for d in self.definitions))

    def roles_of(self, class_iri: str) -> tuple[str, ...] | None:
        """Role IRIs, in argument order, of the facts of a defined class (None if undefined)."""
        for d in self.definitions:
            if d.defines == class_iri:
                return d.roles
        return None

    def definitions_of(self, class_iri: str) -> tuple[InteractionDefinition, ...]:
        return tuple(d for d in self.definitions if d.defines == class_iri)

    def definition(self, iri: str) -> InteractionDefinition | PermissionDefinition:
        for d in (*self.definitions, *self.permissions):
            if d.iri == iri:
                return d
        raise KeyError(f"no definition <{iri}>")


def load_definitions(*extra: Path | str, ontology: Sequence[Path | str] | None = None) -> RuleSet:
    """Load, check and compile the definitions of the ontology files and ``extra`` files.

    Parameters
    ----------
    *extra : path
        Further Turtle files with definitions (and the classes they use); a user adds an
        interaction this way, with no Python change.
    ontology : sequence of path, optional
        The ontology files; defaults to the shipped ones (``kg.base.resources.ontology_files()``).

    Raises
    ------
    DefinitionError
        Naming the file, the definition and the offending name, for: an undefined fluent type
        (an ``act:factType`` that is not a declared class), an undefined role, an interval
        name that is not a condition of the definition, an unbound variable, a malformed
        node, or a cycle of definitions without progress.
    """
    paths = [Path(p) for p in (ontology if ontology is not None else ontology_files())]
    paths += [Path(p) for p in extra]
    graphs = [(p, _parse(p)) for p in paths]
    union = rdflib.Graph()
    for _, g in graphs:
        union += g
    onto = _Ontology(union)
    definitions: list[InteractionDefinition] = []
    permissions: list[PermissionDefinition] = []
    for path, g in graphs:
        reader = _Reader(g, path, onto)
        for node in sorted(g.subjects(RDF.type, ACT.InteractionDefinition)):
            reader.node = node
            definitions.append(reader.interaction())
        for node in sorted(g.subjects(RDF.type, ACT.PermissionDefinition)):
            reader.node = node
            permissions.append(reader.permission())
    definitions = list({d.iri: d for d in definitions}.values())
    roles_by_class: dict[str, tuple[str, ...]] = {}
    for d in definitions:
        if roles_by_class.setdefault(d.defines, d.roles) != d.roles:
            raise DefinitionError(
                f"{d.source}: definition <{d.iri}>: its roles differ from those of another "
                f"definition of {qname(d.defines)}"
            )
    for d in definitions:
        _check_roles(d, d.conditions, roles_by_class, onto)
    for p in permissions:
        _check_roles(p, (*p.blocked_by, *p.unless), roles_by_class, onto)
    strata, cyclic = _stratify(definitions, onto)
    return RuleSet(tuple(definitions), tuple(permissions), strata, cyclic, onto, tuple(paths))


def _check_roles(definition, conditions, roles_by_class, onto: _Ontology) -> None:
    for c in conditions:
        defined = [k for k in roles_by_class if k in onto.closure(c.fact_type)]
        allowed = set(FLUENT_ROLES)
        if defined:
            allowed = set.intersection(*(set(roles_by_class[k]) for k in defined))
        for a in c.arguments:
            if a.role not in allowed:
                what = (
                    f"roles of {', '.join(qname(k) for k in defined)}"
                    if defined
                    else "qs:subject, qs:object, qs:reference for a fluent"
                )
                raise DefinitionError(
                    f"{definition.source}: definition <{definition.iri}>: condition {c.name!r}: "
                    f"undefined role {qname(a.role)} (allowed: {what})"
                )


def _depends(d: InteractionDefinition, e: InteractionDefinition, onto: _Ontology) -> list[str]:
    """Names of the conditions of ``d`` that can match facts derived by ``e``."""
    out = []
    for c in d.conditions:
        hit = e.defines in onto.closure(c.fact_type)
        restricted = onto.restricted(c.fact_type)
        if restricted is not None and e.defines in restricted[0]:
            hit = True
        if hit:
            out.append(c.name)
    return out


def _progress(d: InteractionDefinition, name: str) -> bool:
    """Does ``d`` strictly extend time over its condition ``name``: is the derived interval
    strictly larger than (containing) or strictly later than that condition's interval, for
    every allowed Allen relation? Decided on one example per relation (the relation fixes the
    order of all four endpoints)."""
    if d.holds_throughout:
        return False
    other = d.ends_with or d.ends_at_beginning_of
    if d.begins_with == name:
        partner = other
    elif other == name:
        partner = d.begins_with
    else:
        return False
    if partner == name:
        return False
    rels = None
    for t in d.temporal:
        if {t.first, t.second} == {name, partner}:
            r = t.relations_from(name)
            rels = r if rels is None else rels & r
    if not rels:
        return False
    for r in rels:
        x, y = _EXAMPLES[r]
        iv = {name: x, partner: y}
        begin = iv[d.begins_with][0]
        end = iv[d.ends_with][1] if d.ends_with else iv[d.ends_at_beginning_of][0]
        contains = begin <= x[0] and end >= x[1] and (begin, end) != x
        later = begin > x[0] and end > x[1]
        if not (contains or later):
            return False
    return True


def _stratify(definitions, onto):
    n = len(definitions)
    edges = {
        i: [j for j in range(n) if _depends(definitions[i], definitions[j], onto)] for i in range(n)
    }
    index, low, on_stack, stack, sccs = {}, {}, set(), [], []
    counter = [0]

    def visit(v: int) -> None:  # Tarjan; emits an SCC after every SCC it depends on
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                scc.append(w)
                if w == v:
                    break
            sccs.append(sorted(scc))

    for v in range(n):
        if v not in index:
            visit(v)
    strata, cyclic = [], []
    for scc in sccs:
        is_cycle = len(scc) > 1 or scc[0] in edges[scc[0]]
        if is_cycle:
            members = set(scc)
            for i in scc:
                d = definitions[i]
                for j in edges[i]:
                    if j not in members:
                        continue
                    for name in _depends(d, definitions[j], onto):
                        if not _progress(d, name):
                            cycle = " → ".join(
                                [
                                    *(qname(definitions[k].defines) for k in scc),
                                    qname(definitions[scc[0]].defines),
                                ]
                            )
                            files = ", ".join(
                                f"<{definitions[k].iri}> ({definitions[k].source})" for k in scc
                            )
                            raise DefinitionError(
                                f"{d.source}: definition <{d.iri}>: cyclic without progress: "
                                f"{cycle}; condition {name!r} of {qname(d.defines)} uses the "
                                "cycle's own output but the derived interval does not strictly "
                                f"contain or follow it (definitions on the cycle: {files})"
                            )
        strata.append(tuple(definitions[i] for i in scc))
        cyclic.append(is_cycle)
    return tuple(strata), tuple(cyclic)
