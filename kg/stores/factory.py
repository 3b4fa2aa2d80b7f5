"""``open_store``: the one place that picks a backend for a location.

It lives apart from the interface (:mod:`kg.stores.base`) so that the backends import the
interface and the factory imports the backends, with no cycle.
"""

from __future__ import annotations

from pathlib import Path

from kg.stores.base import TripleStore
from kg.stores.embedded import OxigraphStore

__all__ = ["open_store"]

def open_store(location: str | Path | None = None) -> TripleStore:
    """Open the store at ``location``: ``None`` for a fresh in-memory store, a directory, or
    the URL of a SPARQL 1.1 endpoint (``http://`` / ``https://``, see ``kg.stores.remote``).
    """
    if location is None:
        return OxigraphStore()
    if str(location).startswith(("http://", "https://")):
        from kg.stores.remote import SparqlStore

        return SparqlStore(str(location))
    return OxigraphStore(Path(location))
