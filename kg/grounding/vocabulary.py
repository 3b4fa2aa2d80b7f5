"""Relation vocabularies of the calculi, read from ``ontology/qs.ttl``.

Each JEPD calculus is a class with ``owl:disjointUnionOf ( … )`` in the ontology; the position
of a relation in that list is its integer code in the numpy core, and ``qs:shortName`` is its
literature abbreviation. Nothing here is a hand-kept list: the calculus modules ask this module.

Besides the JEPD lists: :func:`members` resolves a derived class (an ``owl:unionOf`` of base
relations, or a superclass of some) to the codes it covers, and :func:`opra` builds the
generated vocabulary of OPRA_m, whose base relations the ontology does not enumerate.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from rdflib import Graph, URIRef
from rdflib.collection import Collection
from rdflib.namespace import OWL, RDFS

from kg.base.resources import ontology_dir
from kg.base.vocab import QS

__all__ = [
    "UNKNOWN",
    "Calculus",
    "allen",
    "block_algebra_axes",
    "calculus",
    "lr",
    "members",
    "movement",
    "opra",
    "qdc_distance",
    "qdc_size",
    "qs_graph",
    "rcc5",
    "rcc8",
]

#: Integer code for "unknown" (a masked or missing sample) in every relation series.
UNKNOWN = -1


@dataclass(frozen=True)
class Calculus:
    """The ordered base relations of one JEPD calculus (or one axis of block algebra)."""

    iri: str
    relations: tuple[str, ...]
    short_names: tuple[str, ...]

    def code(self, short_name: str) -> int:
        """Integer code of the relation with this ``qs:shortName``."""
        try:
            return self.short_names.index(short_name)
        except ValueError:
            raise KeyError(
                f"{self.iri} has no relation {short_name!r}; it has {', '.join(self.short_names)}"
            ) from None

    def iri_of(self, code: int) -> str:
        return self.relations[code]

    def __len__(self) -> int:
        return len(self.relations)


@cache
def qs_graph() -> Graph:
    """``ontology/qs.ttl`` parsed once (cached): the graph every vocabulary here is read from,
    for modules that need more of it than the relation lists (e.g. ``rdfs:subClassOf`` links).
    Do not modify it; it is shared."""
    return Graph().parse(ontology_dir() / "qs.ttl", format="turtle")


def _unions(class_iri: URIRef) -> list[Calculus]:
    graph = qs_graph()
    found = []
    for head in graph.objects(class_iri, OWL.disjointUnionOf):
        members = [URIRef(m) for m in Collection(graph, head)]
        shorts = []
        for m in members:
            short = graph.value(m, QS.shortName)
            if short is None:
                raise ValueError(f"ontology/qs.ttl: {m} has no qs:shortName")
            shorts.append(str(short))
        found.append(Calculus(str(class_iri), tuple(map(str, members)), tuple(shorts)))
    return found


@cache
def calculus(class_iri: str) -> Calculus:
    """The calculus whose JEPD set is the single ``owl:disjointUnionOf`` of ``class_iri``."""
    unions = _unions(URIRef(class_iri))
    if len(unions) != 1:
        raise ValueError(
            f"ontology/qs.ttl: {class_iri} has {len(unions)} owl:disjointUnionOf lists, "
            "expected exactly one"
        )
    return unions[0]


@cache
def block_algebra_axes() -> dict[str, Calculus]:
    """The per-axis Allen vocabularies of block algebra, keyed ``"x"``, ``"y"``, ``"z"``.

    ``qs:BlockAlgebraFluent`` has three disjoint unions; the axis is told by the shortName
    prefix (``x:b`` …), since RDF gives no order between the three lists.
    """
    axes = {}
    for union in _unions(URIRef(QS.BlockAlgebraFluent)):
        prefixes = {s.split(":", 1)[0] for s in union.short_names}
        if len(prefixes) != 1:
            raise ValueError(f"ontology/qs.ttl: mixed axes in one block-algebra list: {prefixes}")
        axes[prefixes.pop()] = union
    if sorted(axes) != ["x", "y", "z"]:
        raise ValueError(
            f"ontology/qs.ttl: block algebra axes are {sorted(axes)}, expected x, y, z"
        )
    return axes


def rcc8() -> Calculus:
    return calculus(str(QS.RCC8Fluent))


def rcc5() -> Calculus:
    return calculus(str(QS.RCC5Fluent))


def allen() -> Calculus:
    return calculus(str(QS.AllenFluent))


def lr() -> Calculus:
    return calculus(str(QS.LRFluent))


def qdc_distance() -> Calculus:
    return calculus(str(QS.QDCDistanceFluent))


def qdc_size() -> Calculus:
    return calculus(str(QS.QDCSizeFluent))


def movement() -> Calculus:
    return calculus(str(QS.MovementFluent))


@cache
def _subclass_closure(class_iri: str) -> frozenset[str]:
    """Every class that is ``rdfs:subClassOf*`` ``class_iri`` (named classes only)."""
    graph = qs_graph()
    found: set[str] = set()
    todo = [URIRef(class_iri)]
    while todo:
        for sub in graph.subjects(RDFS.subClassOf, todo.pop()):
            if isinstance(sub, URIRef) and str(sub) not in found:
                found.add(str(sub))
                todo.append(sub)
    return frozenset(found)


@cache
def _members_cached(calc: Calculus, relation_iri: str) -> frozenset[int]:
    graph = qs_graph()
    if relation_iri in calc.relations:
        return frozenset(i for i, r in enumerate(calc.relations) if r == relation_iri)
    if relation_iri == calc.iri:
        return frozenset(range(len(calc)))
    for eq in graph.objects(URIRef(relation_iri), OWL.equivalentClass):
        for head in graph.objects(eq, OWL.unionOf):
            codes: set[int] = set()
            for member in Collection(graph, head):
                codes |= _members_cached(calc, str(member))
            return frozenset(codes)
    subs = _subclass_closure(relation_iri)
    codes = frozenset(i for i, r in enumerate(calc.relations) if r in subs)
    if not codes:
        raise KeyError(
            f"{relation_iri} is neither a base relation of {calc.iri} nor, in ontology/qs.ttl, "
            "a union or superclass of its base relations"
        )
    return codes


def members(calc: Calculus, relation_iri: str) -> frozenset[int]:
    """Codes of the base relations of ``calc`` that make up the class ``relation_iri``.

    ``relation_iri`` is a base relation of ``calc``, the calculus class itself (all codes), a
    class defined in ``ontology/qs.ttl`` as ``owl:equivalentClass`` an ``owl:unionOf`` of base
    relations (e.g. ``qs:Contact`` for RCC-8), or a superclass of base relations (e.g. the
    RCC-5 ``qs:ProperPartOf`` ⊒ tpp, ntpp). Raises ``KeyError`` otherwise.
    """
    return _members_cached(calc, str(relation_iri))


@cache
def opra(granularity: int) -> Calculus:
    """The base relations of OPRA_m as a calculus, in code order (:mod:`kg.grounding.space.opra`).

    OPRA_m has 16m² + 4m base relations, which the ontology does not enumerate as classes: an
    ``qs:OPRAFluent`` node carries its granularity and sectors. So every code maps to the IRI
    ``qs:OPRAFluent``, and the short names are generated in the notation of the ontology's
    definition: ``"m<i^j"`` for code ``i*4m + j`` (distinct positions) and ``"m<s"`` for code
    ``16m² + s`` (equal positions), e.g. ``"2<1^5"``.
    """
    m = int(granularity)
    if not 1 <= m <= 44:
        raise ValueError(f"granularity must be in 1 … 44, got {granularity}")
    n = 4 * m
    shorts = [f"{m}<{i}^{j}" for i in range(n) for j in range(n)] + [f"{m}<{s}" for s in range(n)]
    return Calculus(str(QS.OPRAFluent), (str(QS.OPRAFluent),) * len(shorts), tuple(shorts))
