"""Reading the server's answers: SPARQL JSON results (SELECT, ASK) and RDF (CONSTRUCT).

Terms come back as pyoxigraph terms (``ox_term``), then as rows like the embedded store's
(``kg.stores.base.solution_rows``). An answer that is not what was asked for (an HTML page,
malformed JSON, an answer cut short by the server) raises instead of returning less.
"""

from __future__ import annotations

import json

import pyoxigraph as ox
from rdflib import Graph

from kg.rdf.terms import XSD_BOOLEAN, OxTerm
from kg.stores.base import Row, solution_rows, wrong_query_form
from kg.stores.remote.config import mask_url
from kg.stores.remote.errors import BadResponseError, RemoteStoreError
from kg.stores.remote.response import Response
from kg.stores.remote.virtuoso import MAX_ROWS_HEADER

__all__ = [
    "JSON_RESULTS",
    "RDF_ACCEPT",
    "ask_result",
    "json_results",
    "ox_term",
    "parse_json",
    "parse_rdf",
    "select_rows",
]

#: The ``Accept`` header of SELECT and ASK queries.
JSON_RESULTS = "application/sparql-results+json"
#: The ``Accept`` header of CONSTRUCT and DESCRIBE queries.
RDF_ACCEPT = "application/n-triples, text/plain;q=0.9, text/turtle;q=0.8"

#: rdflib's parser for each RDF media type a server may answer with.
_RDF_CONTENT = {
    "application/n-triples": "nt",
    "text/plain": "nt",
    "text/turtle": "turtle",
    "application/turtle": "turtle",
    "application/x-turtle": "turtle",
    "application/rdf+xml": "xml",
    "text/rdf+n3": "n3",
}


def parse_json(response: Response, url: str) -> dict:
    """The answer's JSON document (``BadResponseError`` if it is anything else)."""
    if "json" not in response.content_type:
        raise BadResponseError(
            f"{mask_url(url)} answered with {response.content_type or 'no content type'} "
            f"(HTTP {response.status}), not SPARQL JSON results: is this URL a SPARQL "
            f"endpoint (e.g. …/sparql)? It said: {response.text(200)}"
        )
    try:
        return json.loads(response.body)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise BadResponseError(
            f"{mask_url(url)} sent malformed SPARQL JSON results: {exc}"
        ) from None


def json_results(response: Response, url: str) -> dict:
    """SPARQL JSON results, refused when the server cut them short."""
    data = parse_json(response, url)
    max_rows = response.headers.get(MAX_ROWS_HEADER)
    if max_rows:
        raise RemoteStoreError(
            f"{mask_url(url)} cut the answer short at {max_rows} rows (its "
            "ResultSetMaxRows); raise it in virtuoso.ini, or narrow the query"
        )
    return data


def select_rows(data: dict, *, native: bool = False) -> list[Row]:
    """The rows of SELECT results; one blank node label is one node across the answer."""
    if "results" not in data:
        raise wrong_query_form("select")
    names = data.get("head", {}).get("vars", [])
    blanks: dict[str, ox.BlankNode] = {}
    solutions = (
        [ox_term(binding.get(n), blanks) for n in names] for binding in data["results"]["bindings"]
    )
    return solution_rows(names, solutions, native=native)


def ask_result(data: dict) -> bool:
    """The answer of ASK results."""
    if "boolean" not in data:
        raise wrong_query_form("ask")
    return bool(data["boolean"])


def parse_rdf(response: Response, url: str) -> Graph:
    """The graph a CONSTRUCT or DESCRIBE answered with."""
    fmt = _RDF_CONTENT.get(response.content_type)
    if fmt is None:
        if "json" in response.content_type:
            raise wrong_query_form("construct")
        raise BadResponseError(
            f"{mask_url(url)} answered with {response.content_type or 'no content type'}"
            f", not RDF: {response.text(200)}"
        )
    if response.headers.get(MAX_ROWS_HEADER):
        raise RemoteStoreError(
            f"{mask_url(url)} cut the answer short at "
            f"{response.headers[MAX_ROWS_HEADER]} triples (ResultSetMaxRows)"
        )
    try:
        return Graph().parse(data=response.body, format=fmt)
    except Exception as exc:  # rdflib's parsers raise many types
        raise BadResponseError(f"{mask_url(url)} sent unparsable RDF: {exc}") from None


def ox_term(value: dict | None, blanks: dict[str, ox.BlankNode]) -> OxTerm | None:
    """A SPARQL JSON result term as a pyoxigraph term.

    Virtuoso writes booleans as ``1``/``0`` (valid xsd:boolean lexical forms); they are
    canonicalised to ``true``/``false``, the form the embedded store returns.

    >>> str(ox_term({"type": "literal", "value": "1", "datatype": XSD_BOOLEAN}, {}))
    '"true"^^<http://www.w3.org/2001/XMLSchema#boolean>'
    """
    if value is None:
        return None
    kind = value.get("type")
    text = value.get("value", "")
    if kind == "uri":
        return ox.NamedNode(text)
    if kind == "bnode":
        if text not in blanks:
            blanks[text] = ox.BlankNode()
        return blanks[text]
    if kind in ("literal", "typed-literal"):
        if "xml:lang" in value:
            return ox.Literal(text, language=value["xml:lang"])
        datatype = value.get("datatype")
        if datatype:
            if datatype == XSD_BOOLEAN and text in ("1", "0"):
                text = "true" if text == "1" else "false"
            return ox.Literal(text, datatype=ox.NamedNode(datatype))
        return ox.Literal(text)
    raise BadResponseError(f"unknown term type {kind!r} in SPARQL JSON results")
