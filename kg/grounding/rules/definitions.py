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
from kg.grounding.rules.definition_checks import allen_contradiction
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
    "EXCEPT",
    "FLUENT_ROLES",
    "KINDS",
    "Argument",
    "Condition",
    "DefinitionError",
    "EventRule",
    "InteractionDefinition",
    "OntologyIndex",
    "PermissionDefinition",
    "RuleSet",
    "TemporalConstraint",
    "Variables",
    "load_definitions",
    "qname",
]

#: Argument positions of fluent facts, by role (docs/ontology-conventions.md).
FLUENT_ROLES: tuple[str, ...] = (str(QS.subject), str(QS.object), str(QS.reference))

#: ``act:eventOf`` values: the time point of each interval an event condition takes.
_EVENT_POINTS = {str(ACT.StartOf): "start", str(ACT.EndOf): "end"}
#: ``act:except`` ("except" is a Python keyword, so not an attribute of the namespace)
EXCEPT = ACT["except"]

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
    """``act:condition``: a fact of (a subclass of) ``fact_type`` holds in interval ``name``.

    ``event``: None for an interval condition; ``"start"`` / ``"end"`` (``act:eventOf``) for the
    start or end event of each interval of the class; ``"instant"`` for a class below
    ``act:InstantEvent`` used as an event. ``maximal`` (``act:maximal``): range over the
    maximal intervals of the union of the matching facts per argument tuple (always so for
    fluents). A quantity condition (``act:quantity``) has the quantity IRI as ``fact_type``
    and holds where the quantity is within ``[at_least, at_most]`` (inclusive; None: no
    bound), in ``unit`` when given (docs/rule-language.md).
    """

    name: str
    fact_type: str
    arguments: tuple[Argument, ...]
    event: str | None = None
    maximal: bool = False
    quantity: str | None = None
    at_most: float | None = None
    at_least: float | None = None
    unit: str | None = None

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
    #: ``act:maxGapSeconds``: converted to frames at evaluation (``floor(s * rate_hz)``)
    max_gap_seconds: float | None = None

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
    #: pairs of variables bound to the same entity (act:sameAs)
    same: tuple[tuple[str, str], ...] = ()
    #: (x, y): x's entity name sorts before y's (act:precedes: ordered pairs, each once)
    precedes: tuple[tuple[str, str], ...] = ()
    #: pairs of variables whose entities have the same class (act:sameClassAs)
    same_class: tuple[tuple[str, str], ...] = ()

    def related(self) -> tuple[str, ...]:
        """Every variable named by a pairwise constraint."""
        pairs = (*self.distinct, *self.same, *self.precedes, *self.same_class)
        return tuple(dict.fromkeys(v for pair in pairs for v in pair))

    def constrained(self) -> tuple[str, ...]:
        """The variables with a class constraint of either kind."""
        return tuple(sorted({*self.classes, *self.excluded}))


@dataclass(frozen=True)
class EventRule:
    """One ``act:initiatedBy`` / ``act:terminatedBy`` rule of a simple fluent: the event
    (``act:event``) and the conditions that must (``act:holdsAt``) or must not
    (``act:notHoldsAt``) hold at the event's frame."""

    event: Condition
    holds: tuple[Condition, ...] = ()
    holds_not: tuple[Condition, ...] = ()

    @property
    def conditions(self) -> tuple[Condition, ...]:
        return (self.event, *self.holds, *self.holds_not)


#: Definition kinds (docs/rule-language.md): Allen-pattern interactions, statically determined
#: fluents, simple (inertial) fluents.
KINDS = ("interaction", "fluent", "simple")


@dataclass(frozen=True)
class InteractionDefinition:
    """A compiled ``act:InteractionDefinition``, ``act:FluentDefinition`` or
    ``act:SimpleFluentDefinition`` (``kind``: one of :data:`KINDS`).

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
    kind: str = "interaction"
    #: ``act:except`` conditions: the derived interval minus their union (negation)
    excepts: tuple[Condition, ...] = ()
    #: ``act:minDurationSeconds``: converted at evaluation (``ceil(s * rate_hz)`` frames)
    min_duration_seconds: float | None = None
    #: simple fluents: the initiation and termination rules, and the value variable
    initiated: tuple[EventRule, ...] = ()
    terminated: tuple[EventRule, ...] = ()
    value_variable: str | None = None

    def condition(self, name: str) -> Condition:
        return next(c for c in (*self.conditions, *self.excepts) if c.name == name)

    @property
    def is_fluent(self) -> bool:
        """Its class is a fluent: maximal intervals per argument tuple."""
        return self.kind != "interaction"

    def negative_conditions(self) -> tuple[Condition, ...]:
        """The conditions it depends on negatively (except, notHoldsAt)."""
        return (
            *self.excepts,
            *(c for r in (*self.initiated, *self.terminated) for c in r.holds_not),
        )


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


class OntologyIndex:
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

    def instance_of(self, individual: str, class_iri: str) -> bool:
        """Is ``individual`` typed (``rdf:type``) with ``class_iri`` or a class below it?"""
        kinds = {str(k) for k in self.graph.objects(URIRef(individual), RDF.type)}
        return bool(kinds & self.closure(class_iri))

    @functools.cache  # noqa: B019
    def superclasses(self, iri: str) -> frozenset[str]:
        """``iri`` and every class above it (the inverse of :meth:`closure`)."""
        parents: dict[str, set[str]] = getattr(self, "_parents", None) or {}
        if not parents:
            for sup, subs in self._children.items():
                for sub in subs:
                    parents.setdefault(sub, set()).add(sup)
            self._parents = parents
        seen = {iri}
        todo = [iri]
        while todo:
            for c in parents.get(todo.pop(), ()):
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

    def __init__(self, graph: rdflib.Graph, path: Path | None, ontology: OntologyIndex) -> None:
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
        quantity = self.one(node, ACT.quantity, kind, required=False)
        if quantity is not None:
            return self.quantity_condition(node, name, quantity)
        fact_type = self.iri(node, ACT.factType, kind)
        if fact_type not in self.onto.classes:
            raise self.fail(
                f"condition {name!r}: undefined fluent type {qname(fact_type)} (act:factType is "
                "not a class declared in the loaded ontology)"
            )
        args = self.arguments(node, name)
        point = self.one(node, ACT.eventOf, kind, required=False)
        event = None
        if point is not None:
            event = _EVENT_POINTS.get(str(point))
            if event is None:
                raise self.fail(
                    f"condition {name!r}: act:eventOf must be act:StartOf or act:EndOf, got "
                    f"{qname(point)}"
                )
        maximal = self.one(node, ACT.maximal, kind, required=False)
        return Condition(
            name,
            fact_type,
            args,
            event=event,
            maximal=bool(maximal.toPython()) if isinstance(maximal, Literal) else False,
        )

    def arguments(self, node, name: str) -> tuple[Argument, ...]:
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
        return tuple(args)

    def quantity_condition(self, node, name: str, quantity) -> Condition:
        kind = f"quantity condition {name!r}"
        if not isinstance(quantity, URIRef) or not self.onto.instance_of(
            str(quantity), str(ACT.Quantity)
        ):
            raise self.fail(
                f"condition {name!r}: act:quantity {qname(quantity)} is not an act:Quantity "
                "declared in the loaded ontology"
            )
        if self.one(node, ACT.factType, kind, required=False) is not None:
            raise self.fail(f"condition {name!r}: give act:quantity or act:factType, not both")
        bounds = [self.number(node, p, kind) for p in (ACT.atMost, ACT.atLeast)]
        if bounds == [None, None]:
            raise self.fail(f"condition {name!r}: a quantity needs act:atMost and/or act:atLeast")
        if None not in bounds and bounds[1] > bounds[0]:
            raise self.fail(
                f"condition {name!r}: act:atLeast {bounds[1]} exceeds act:atMost {bounds[0]} "
                "(the condition can never hold)"
            )
        args = self.arguments(node, name)
        if {a.role for a in args} != {str(QS.subject), str(QS.object)}:
            raise self.fail(
                f"condition {name!r}: a quantity is between qs:subject and qs:object; give both"
            )
        return Condition(
            name,
            str(quantity),
            args,
            quantity=str(quantity),
            at_most=bounds[0],
            at_least=bounds[1],
            unit=self.text(node, ACT.unit, kind, required=False),
        )

    def number(self, subject, prop, kind: str) -> float | None:
        value = self.one(subject, prop, kind, required=False)
        if value is None:
            return None
        try:
            number = float(value.toPython()) if isinstance(value, Literal) else None
        except (TypeError, ValueError):
            number = None
        if number is None or not np.isfinite(number):
            raise self.fail(f"{qname(prop)} must be a finite number, got {value!r}")
        return number

    def seconds(self, subject, prop, kind: str) -> float | None:
        value = self.number(subject, prop, kind)
        if value is not None and value < 0:
            raise self.fail(f"{qname(prop)} must not be negative, got {value}")
        return value

    def variables(self) -> Variables:
        classes: dict[str, list[tuple[str, ...]]] = {}
        excluded: dict[str, set[str]] = {}
        part_of, distinct, same, precedes, same_class = [], [], [], [], []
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
            for prop, out in (
                (ACT.sameAs, same),
                (ACT.precedes, precedes),
                (ACT.sameClassAs, same_class),
            ):
                for other in sorted(str(w) for w in self.g.objects(c, prop)):
                    if other == var:
                        raise self.fail(
                            f"variable {var!r}: {qname(prop)} names the variable itself"
                        )
                    out.append((var, other))
        return Variables(
            {v: tuple(a) for v, a in sorted(classes.items())},
            tuple(part_of),
            tuple(distinct),
            {v: tuple(sorted(k)) for v, k in sorted(excluded.items())},
            tuple(same),
            tuple(precedes),
            tuple(same_class),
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
            gap_s = self.seconds(t, ACT.maxGapSeconds, "temporal constraint")
            if gap is not None and gap_s is not None:
                raise self.fail(
                    f"temporal constraint {first!r}–{second!r}: give act:maxGapFrames or "
                    "act:maxGapSeconds, not both"
                )
            unbounded_value = self.one(t, ACT.unbounded, "temporal constraint", required=False)
            unbounded = bool(unbounded_value.toPython()) if unbounded_value is not None else False
            if rels & {BEFORE, AFTER} and gap is None and gap_s is None and not unbounded:
                raise self.fail(
                    f"temporal constraint {first!r}–{second!r} allows before/after without "
                    "act:maxGapFrames (an unbounded before joins every earlier fact; say "
                    "act:unbounded true to allow it)"
                )
            if rels <= {BEFORE, AFTER} and (gap == 0 or gap_s == 0) and not unbounded:
                raise self.fail(
                    f"temporal constraint {first!r}–{second!r}: before/after with a largest gap "
                    "of 0 can never hold (before means a gap of at least one frame)"
                )
            out.append(TemporalConstraint(first, second, frozenset(rels), gap, unbounded, gap_s))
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
        used = [*role_vars, *variables.constrained(), *variables.related()]
        for var in used:
            if var not in derivable:
                raise self.fail(
                    f"variable {var!r} is not bound by any condition or act:partOfVariable link"
                )

    def conditions_of(self, prop, kind: str) -> tuple[Condition, ...]:
        return tuple(
            sorted(
                (self.condition(c, prop) for c in self.g.objects(self.node, prop)),
                key=lambda c: c.name,
            )
        )

    def durations(self) -> tuple[int, float | None]:
        frames = self.integer(self.node, ACT.minDurationFrames, "definition")
        seconds = self.seconds(self.node, ACT.minDurationSeconds, "definition")
        if frames is not None and seconds is not None:
            raise self.fail("give act:minDurationFrames or act:minDurationSeconds, not both")
        return frames or 0, seconds

    def check_names(self, conditions) -> set[str]:
        names = [c.name for c in conditions]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise self.fail(f"two conditions have the same act:conditionName {dup[0]!r}")
        return set(names)

    def check_events(self, conditions, where: str) -> None:
        """Event points are only meaningful where a rule asks for an event."""
        for c in conditions:
            if c.event is not None:
                raise self.fail(
                    f"condition {c.name!r}: act:eventOf is only allowed on the act:event of an "
                    f"act:initiatedBy / act:terminatedBy rule, not in {where}"
                )

    def interaction(self, kind: str = "interaction") -> InteractionDefinition:
        defines = self.defined_class()
        roles, role_vars = self.roles()
        conditions = self.conditions_of(ACT.condition, "condition")
        excepts = self.conditions_of(EXCEPT, "except")
        if not conditions:
            raise self.fail("no act:condition")
        names = self.check_names((*conditions, *excepts))
        self.check_events((*conditions, *excepts), "act:condition or act:except")
        variables = self.variables()
        self.check_bound(role_vars, variables, {v for c in conditions for v in c.variables})
        temporal = self.temporal(names)
        for t in temporal:
            for n in (t.first, t.second):
                if any(e.name == n for e in excepts):
                    raise self.fail(
                        f"act:temporalConstraint names the act:except condition {n!r}; an "
                        "except condition is subtracted, it has no interval of its own"
                    )
        begins = self.text(self.node, ACT.beginsWith, "definition", required=False)
        ends = self.text(self.node, ACT.endsWith, "definition", required=False)
        ends_at = self.text(self.node, ACT.endsAtBeginningOf, "definition", required=False)
        throughout = tuple(sorted(str(v) for v in self.g.objects(self.node, ACT.holdsThroughout)))
        positive = {c.name for c in conditions}
        for prop, value in (
            ("act:beginsWith", begins),
            ("act:endsWith", ends),
            ("act:endsAtBeginningOf", ends_at),
            *(("act:holdsThroughout", v) for v in throughout),
        ):
            if value is not None and value not in positive:
                raise self.fail(_unknown_interval(value, prop, positive))
        if kind == "fluent":
            if temporal or begins or ends or ends_at:
                raise self.fail(
                    "an act:FluentDefinition is pointwise: it holds where all its conditions "
                    "hold; act:temporalConstraint, act:beginsWith, act:endsWith and "
                    "act:endsAtBeginningOf belong to act:InteractionDefinition"
                )
            throughout = throughout or tuple(sorted(positive))
        elif throughout:
            if begins or ends or ends_at:
                raise self.fail("act:holdsThroughout excludes act:beginsWith/act:endsWith")
        elif begins is None or (ends is None) == (ends_at is None):
            raise self.fail(
                "the interval needs act:beginsWith and one of act:endsWith, "
                "act:endsAtBeginningOf (or act:holdsThroughout)"
            )
        minimum, minimum_s = self.durations()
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
            kind=kind,
            excepts=excepts,
            min_duration_seconds=minimum_s,
        )

    def rule(self, node, prop) -> EventRule:
        label = qname(prop) + " rule"
        event_node = self.one(node, ACT.event, label)
        event = self.condition(event_node, ACT.event)
        instant = str(ACT.InstantEvent) in self.onto.superclasses(event.fact_type)
        if event.event is None:
            if not instant:
                raise self.fail(
                    f"the event {event.name!r} of an {qname(prop)} rule is neither an "
                    f"act:InstantEvent class nor marked act:eventOf act:StartOf / act:EndOf "
                    f"({qname(event.fact_type)} is a fluent: say which of its time points)"
                )
            event = Condition(event.name, event.fact_type, event.arguments, event="instant")
        holds = tuple(
            sorted(
                (self.condition(c, ACT.holdsAt) for c in self.g.objects(node, ACT.holdsAt)),
                key=lambda c: c.name,
            )
        )
        holds_not = tuple(
            sorted(
                (self.condition(c, ACT.notHoldsAt) for c in self.g.objects(node, ACT.notHoldsAt)),
                key=lambda c: c.name,
            )
        )
        self.check_events((*holds, *holds_not), "act:holdsAt or act:notHoldsAt")
        for c in (*holds, *holds_not):
            if str(ACT.InstantEvent) in self.onto.superclasses(c.fact_type):
                raise self.fail(
                    f"condition {c.name!r}: {qname(c.fact_type)} is an instantaneous event; it "
                    "happens, it does not hold (use it as the act:event)"
                )
        return EventRule(event, holds, holds_not)

    def simple_fluent(self) -> InteractionDefinition:
        defines = self.defined_class()
        roles, role_vars = self.roles()
        initiated = tuple(
            self.rule(r, ACT.initiatedBy) for r in self.g.objects(self.node, ACT.initiatedBy)
        )
        terminated = tuple(
            self.rule(r, ACT.terminatedBy) for r in self.g.objects(self.node, ACT.terminatedBy)
        )
        initiated = tuple(sorted(initiated, key=lambda r: r.event.name))
        terminated = tuple(sorted(terminated, key=lambda r: r.event.name))
        if not initiated:
            raise self.fail("a simple fluent needs at least one act:initiatedBy rule")
        value = self.text(self.node, ACT.valueVariable, "definition", required=False)
        if value is not None and value not in role_vars:
            raise self.fail(
                f"act:valueVariable {value!r} is not one of the role variables {list(role_vars)}"
            )
        conditions = tuple(c for r in (*initiated, *terminated) for c in r.conditions)
        self.check_names(conditions)
        variables = self.variables()
        for r in (*initiated, *terminated):
            bound = {v for c in (r.event, *r.holds) for v in c.variables}
            # notHoldsAt variables not bound positively are existential: not needed here. A
            # termination rule may leave role variables unbound: it ends the fluent for every
            # value of them (RTEC; kg.grounding.rules.inertia). Only initiations must bind all.
            needed = role_vars if r in initiated else ()
            missing = [v for v in needed if v not in bound]
            if missing:
                raise self.fail(
                    f"variable {missing[0]!r} is not bound by the event or the act:holdsAt "
                    f"conditions of the rule of event {r.event.name!r}"
                )
        self.check_bound((), variables, {v for c in conditions for v in c.variables})
        minimum, minimum_s = self.durations()
        return InteractionDefinition(
            str(self.node),
            defines,
            roles,
            role_vars,
            conditions,
            (),
            variables,
            None,
            None,
            None,
            (),
            minimum,
            self.path,
            kind="simple",
            min_duration_seconds=minimum_s,
            initiated=initiated,
            terminated=terminated,
            value_variable=value,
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
    ontology: OntologyIndex = field(repr=False)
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
    onto = OntologyIndex(union)
    definitions: list[InteractionDefinition] = []
    permissions: list[PermissionDefinition] = []
    for path, g in graphs:
        reader = _Reader(g, path, onto)
        for node in sorted(g.subjects(RDF.type, ACT.InteractionDefinition)):
            reader.node = node
            definitions.append(reader.interaction())
        for node in sorted(g.subjects(RDF.type, ACT.FluentDefinition)):
            reader.node = node
            definitions.append(reader.interaction("fluent"))
        for node in sorted(g.subjects(RDF.type, ACT.SimpleFluentDefinition)):
            reader.node = node
            definitions.append(reader.simple_fluent())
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
    _check_union_on_class(graphs, definitions, permissions)
    kinds: dict[str, InteractionDefinition] = {}
    for d in definitions:
        other = kinds.setdefault(d.defines, d)
        if other.kind != d.kind:
            raise DefinitionError(
                f"{d.source}: definition <{d.iri}>: {qname(d.defines)} is defined by a {d.kind} "
                f"definition here and by a {other.kind} definition <{other.iri}> "
                f"({other.source}); a class has definitions of one kind"
            )
    produced = _producible(definitions, onto)
    for d in definitions:
        _check_roles(d, (*d.conditions, *d.excepts), roles_by_class, onto)
        _check_definition(d, produced, onto)
    for p in permissions:
        for c in (*p.blocked_by, *p.unless):
            _check_produced(p, c, produced, onto)
    for p in permissions:
        _check_roles(p, (*p.blocked_by, *p.unless), roles_by_class, onto)
    strata, cyclic = _stratify(definitions, onto)
    return RuleSet(tuple(definitions), tuple(permissions), strata, cyclic, onto, tuple(paths))


def _check_union_on_class(graphs, definitions=(), permissions=()) -> None:
    for path, g in graphs:
        for cls in sorted(g.subjects(OWL.unionOf, None)):
            if isinstance(cls, URIRef):
                # name a definition whose condition is on the class, when there is one
                # (docs/rule-language.md: load errors name the file and the definition)
                where = f"{path}: "
                for d in (*definitions, *permissions):
                    conditions = (
                        (*d.conditions, *d.excepts)
                        if isinstance(d, InteractionDefinition)
                        else (*d.blocked_by, *d.unless)
                    )
                    used = [c.name for c in conditions if c.fact_type == str(cls)]
                    if used:
                        where = f"{d.source}: definition <{d.iri}>: condition {used[0]!r}: "
                        break
                raise DefinitionError(
                    f"{where}class {qname(cls)} has owl:unionOf written on the class itself "
                    f"({path}); write {qname(cls)} owl:equivalentClass [ owl:unionOf ( … ) ] (as "
                    "written, its members are not its subclasses and a condition on it never "
                    "matches)"
                )


#: Classes whose facts come from outside the definitions: inputs and the plan.
_INPUT_ROOTS = (str(ACT.InputFluent), str(ACT.InstantEvent))


def _producible(definitions, onto: OntologyIndex) -> frozenset[str]:
    """Classes some fact can have: the relations of the calculi (members of an
    ``owl:disjointUnionOf``, and every class with a ``qs:shortName``, the calculus's name for
    it), the fluents the grounding computes besides (``act:GroundedFluent``), input classes,
    and the classes the definitions derive."""
    g = onto.graph
    out: set[str] = {d.defines for d in definitions}
    out.update(str(c) for c in g.subjects(QS.shortName, None) if isinstance(c, URIRef))
    for _, head in g.subject_objects(OWL.disjointUnionOf):
        out.update(str(m) for m in Collection(g, head) if isinstance(m, URIRef))
    for root in (*_INPUT_ROOTS, str(ACT.GroundedFluent)):
        out.update(onto.closure(root))
    return frozenset(out)


def _check_produced(d, c: Condition, produced: frozenset[str], onto: OntologyIndex) -> None:
    if c.quantity is not None:
        return
    below = onto.closure(c.fact_type)
    restricted = onto.restricted(c.fact_type)
    if restricted is not None:
        below = below | restricted[0]
    if not below & produced:
        raise DefinitionError(
            f"{d.source}: definition <{d.iri}>: condition {c.name!r}: nothing produces "
            f"{qname(c.fact_type)} or a subclass (no calculus relation, no definition, no input "
            "class): the condition would never match. Define it, or declare it an input with "
            "rdfs:subClassOf act:InputFluent (or act:InstantEvent for an instantaneous event)"
        )


def _check_definition(d: InteractionDefinition, produced, onto: OntologyIndex) -> None:
    for c in (*d.conditions, *d.excepts):
        _check_produced(d, c, produced, onto)
    if d.kind == "simple" and not d.terminated and d.value_variable is None:
        raise DefinitionError(
            f"{d.source}: definition <{d.iri}>: the simple fluent {qname(d.defines)} cannot "
            "terminate: it has no act:terminatedBy rule and no act:valueVariable (once "
            "initiated it would hold forever)"
        )
    if d.temporal:
        reason = allen_contradiction([(t.first, t.second, t.relations) for t in d.temporal])
        if reason is not None:
            raise DefinitionError(
                f"{d.source}: definition <{d.iri}>: contradictory Allen constraints: {reason}"
            )


def _check_roles(definition, conditions, roles_by_class, onto: OntologyIndex) -> None:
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


def _depends(d: InteractionDefinition, e: InteractionDefinition, onto: OntologyIndex) -> list[str]:
    """Names of the conditions of ``d`` (positive or negative) that can match facts derived
    by ``e``."""
    out = []
    for c in (*d.conditions, *d.excepts):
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
    """Strata: the strongly connected components of "uses a class another definition derives"
    (positively or negatively), in dependency order; the definitions of one fluent class are
    kept in one stratum (their intervals are united). A component with a dependency inside is
    a cycle: refused when it goes through a fluent definition or a negative condition, else
    accepted only with progress (docs/interactions.md)."""
    n = len(definitions)
    uses = {
        i: [j for j in range(n) if _depends(definitions[i], definitions[j], onto)] for i in range(n)
    }
    edges = {i: list(uses[i]) for i in range(n)}
    for i, d in enumerate(definitions):  # one fluent class, one stratum
        if d.is_fluent:
            edges[i] += [j for j, e in enumerate(definitions) if j != i and e.defines == d.defines]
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
        members = set(scc)
        is_cycle = any(j in members for i in scc for j in uses[i])
        if is_cycle:
            _check_cycle(definitions, scc, uses, onto)
        strata.append(tuple(definitions[i] for i in scc))
        cyclic.append(is_cycle)
    return tuple(strata), tuple(cyclic)


def _check_cycle(definitions, scc, uses, onto) -> None:
    members = set(scc)
    cycle = " → ".join(
        [*(qname(definitions[k].defines) for k in scc), qname(definitions[scc[0]].defines)]
    )
    files = ", ".join(f"<{definitions[k].iri}> ({definitions[k].source})" for k in scc)
    for i in scc:
        d = definitions[i]
        negative = {c.name for c in d.negative_conditions()}
        for j in uses[i]:
            if j not in members:
                continue
            for name in _depends(d, definitions[j], onto):
                if name in negative:
                    reason = (
                        f"negates itself: condition {name!r} "
                        f"({qname(d.condition(name).fact_type)}) is negated and depends on "
                        "the definition's own output (negation must be stratified)"
                    )
                elif d.is_fluent or definitions[j].is_fluent:
                    reason = (
                        f"cyclic through a fluent definition: condition {name!r} uses the "
                        "cycle's own output (fluent definitions must not be cyclic, as in RTEC)"
                    )
                elif not _progress(d, name):
                    reason = (
                        f"cyclic without progress: condition {name!r} of {qname(d.defines)} uses "
                        "the cycle's own output but the derived interval does not strictly "
                        "contain or follow it"
                    )
                else:
                    continue
                raise DefinitionError(
                    f"{d.source}: definition <{d.iri}>: {reason}; cycle {cycle} "
                    f"(definitions on the cycle: {files})"
                )
