"""``open_store``: the one place that picks a backend for a location.

It lives apart from the interface (:mod:`kg.stores.base`) so that the backends import the
interface and the factory imports the backends, with no cycle.
"""

from __future__ import annotations

from pathlib import Path

from kg.stores.base import TripleStore
from kg.stores.embedded import OxigraphStore
from kg.stores.remote import SparqlStore

__all__ = ["open_store"]


def open_store(location: str | Path | None = None) -> TripleStore:
    """Open the store at ``location``: ``None`` for a fresh in-memory store, a directory, or
    the URL of a SPARQL 1.1 endpoint (``http://`` / ``https://``, see ``kg.stores.remote``).

    >>> from rdflib import URIRef
    >>> store = open_store()  # in memory
    >>> store.replace_graph(
    ...     "https://example.org/graph/kitchen",
    ...     '<https://example.org/cup> <https://example.org/in> <https://example.org/kitchen> .',
    ... )
    1
    >>> store.ask("ASK { $x ?p ?o }", bindings={"x": URIRef("https://example.org/cup")})
    True
    >>> [str(row["room"]) for row in store.select("SELECT ?room WHERE { ?x ?p ?room }")]
    ['https://example.org/kitchen']
    """
    if location is None:
        return OxigraphStore()
    if str(location).startswith(("http://", "https://")):
        return SparqlStore(str(location))
    return OxigraphStore(Path(location))
