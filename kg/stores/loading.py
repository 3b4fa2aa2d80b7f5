"""Loading RDF into the store: the ontology graph, RDF files, and generated episodes."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import pyoxigraph as ox

from kg.base.resources import ontology_files
from kg.base.vocab import ONTOLOGY_GRAPH
from kg.stores.base import RdfFormat, RdfSyntaxError, StoreError, TripleStore

__all__ = ["load_files", "load_ontology"]


def _as_ntriples(path: Path) -> bytes:
    """Parse one RDF file completely (so a syntax error is found before anything is written)."""
    fmt = RdfFormat.from_path(path)
    try:
        quads = ox.parse(path=str(path), format=fmt.oxigraph)
        return ox.serialize(quads, format=ox.RdfFormat.N_TRIPLES)
    except SyntaxError as exc:
        raise RdfSyntaxError(f"{path}: {exc}") from None
    except OSError as exc:
        raise StoreError(f"cannot read {path}: {exc}") from None


def load_files(
    store: TripleStore,
    graph: str,
    paths: Iterable[Path],
    *,
    refuse_existing: bool = False,
    on_parsed: Callable[[Path], None] | None = None,
) -> int:
    """Replace ``graph`` by the union of the RDF files; every file is parsed before writing.

    ``on_parsed`` is called after each file has parsed (for progress reporting).
    """
    paths = [Path(p) for p in paths]
    chunks = []
    for path in paths:
        chunks.append(_as_ntriples(path))
        if on_parsed is not None:
            on_parsed(path)
    return store.replace_graph(
        graph, chunks, refuse_existing=refuse_existing, source_name=", ".join(map(str, paths))
    )


def load_ontology(store: TripleStore) -> int:
    """(Re)load the shipped ontology into its own graph."""
    return load_files(store, ONTOLOGY_GRAPH, ontology_files())
