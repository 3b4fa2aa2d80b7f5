"""Conversions between Python values, rdflib terms and pyoxigraph terms.

Query parameters are bound as RDF terms, never pasted into query text: these functions are the
only place where a Python value becomes a term, and they reject what is not a valid term.
"""

from __future__ import annotations

import math
from datetime import datetime

import pyoxigraph as ox
from rdflib import BNode, Literal, URIRef
from rdflib.term import Identifier

__all__ = [
    "XSD_BOOLEAN",
    "XSD_DATETIME",
    "XSD_DOUBLE",
    "XSD_INTEGER",
    "XSD_STRING",
    "OxTerm",
    "nt_iri",
    "to_oxigraph",
    "to_rdflib",
]

XSD_DOUBLE = "http://www.w3.org/2001/XMLSchema#double"
XSD_INTEGER = "http://www.w3.org/2001/XMLSchema#integer"
XSD_BOOLEAN = "http://www.w3.org/2001/XMLSchema#boolean"
XSD_DATETIME = "http://www.w3.org/2001/XMLSchema#dateTime"
XSD_STRING = "http://www.w3.org/2001/XMLSchema#string"

OxTerm = ox.NamedNode | ox.BlankNode | ox.Literal


def to_oxigraph(value: object) -> OxTerm:
    """Turn a Python value or rdflib term into a pyoxigraph term.

    ``URIRef`` → ``NamedNode`` (validated IRI); ``Literal`` keeps its datatype or language;
    ``bool``/``int``/``float``/``str``/``datetime`` become typed literals. A float NaN is refused
    because no query over it could mean anything.
    """
    if isinstance(value, ox.NamedNode | ox.BlankNode | ox.Literal):
        return value
    if isinstance(value, URIRef):
        try:
            return ox.NamedNode(str(value))
        except ValueError as exc:
            raise ValueError(f"not a valid IRI: {str(value)!r} ({exc})") from None
    if isinstance(value, BNode):
        return ox.BlankNode(str(value))
    if isinstance(value, Literal):
        if value.language:
            return ox.Literal(str(value), language=value.language)
        if value.datatype:
            return ox.Literal(str(value), datatype=ox.NamedNode(str(value.datatype)))
        return ox.Literal(str(value))
    if isinstance(value, bool):
        return ox.Literal("true" if value else "false", datatype=ox.NamedNode(XSD_BOOLEAN))
    if isinstance(value, int):
        return ox.Literal(str(value), datatype=ox.NamedNode(XSD_INTEGER))
    if isinstance(value, float):
        if math.isnan(value):
            raise ValueError("NaN cannot be bound as a query value")
        return ox.Literal(repr(value), datatype=ox.NamedNode(XSD_DOUBLE))
    if isinstance(value, datetime):
        return ox.Literal(value.isoformat(), datatype=ox.NamedNode(XSD_DATETIME))
    if isinstance(value, str):
        return ox.Literal(value)
    raise TypeError(f"cannot bind a {type(value).__name__} as an RDF term: {value!r}")


def to_rdflib(term: object) -> Identifier | None:
    """Turn a pyoxigraph term (or ``None`` for an unbound variable) into an rdflib term."""
    if term is None:
        return None
    if isinstance(term, ox.NamedNode):
        return URIRef(term.value)
    if isinstance(term, ox.BlankNode):
        return BNode(term.value)
    if isinstance(term, ox.Literal):
        if term.language:
            return Literal(term.value, lang=term.language)
        if term.datatype.value == XSD_STRING:
            # RDF 1.1: a simple literal is an xsd:string; rdflib spells it without a datatype.
            return Literal(term.value)
        return Literal(term.value, datatype=URIRef(term.datatype.value))
    raise TypeError(f"unsupported term from the store: {term!r}")


def nt_iri(iri: str) -> str:
    """An IRI written as an N-Triples/SPARQL IRI reference, after validating it.

    Validation by pyoxigraph guarantees the IRI holds no ``>``, space or control character, so
    the returned text cannot break out of the angle brackets.
    """
    try:
        return str(ox.NamedNode(iri))
    except ValueError as exc:
        raise ValueError(f"not a valid IRI: {iri!r} ({exc})") from None
