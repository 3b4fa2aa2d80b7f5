"""``scenekg export --to URL EPISODE``: copy an episode's named graph to a remote SPARQL store.

The local store is opened read-only (pyoxigraph ``Store.read_only``), so an export can never
change it, even when the remote side fails half-way. The remote graph is replaced as a unit
(``SparqlStore.replace_graph``: staging graph, then one ``MOVE``), so exporting again is
idempotent: the same triples, no duplicates.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path

import click

from kg.base.vocab import episode_graph
from kg.stores.base import StoreError
from kg.stores.embedded import local_graph_ntriples

__all__ = ["EXPORT_CHUNK_BYTES", "export"]

#: Bytes per chunk handed to the remote store while streaming the local graph out.
EXPORT_CHUNK_BYTES = 8 * 1024 * 1024


def _chunks(data: bytes, size: int = EXPORT_CHUNK_BYTES) -> Iterator[bytes]:
    """Whole-line pieces of ``data`` of about ``size`` bytes (no copy of the whole text)."""
    view = memoryview(data)
    start = 0
    while start < len(data):
        end = data.rfind(b"\n", start, start + size) + 1 if start + size < len(data) else 0
        end = end if end > start else len(data)
        yield bytes(view[start:end])
        start = end


@click.command()
@click.argument("episode")
@click.option(
    "--to",
    "url",
    required=True,
    metavar="URL",
    help="SPARQL endpoint URL, e.g. http://127.0.0.1:8890/sparql-auth (credentials from "
    "$SCENEKG_SPARQL_USER / $SCENEKG_SPARQL_PASSWORD or ~/.config/scenekg/stores.toml).",
)
@click.option(
    "--store",
    "store_dir",
    type=click.Path(file_okay=False),
    help="Local store directory holding the episode. Default: $SCENEKG_STORE.",
)
@click.option(
    "--ontology/--no-ontology",
    default=True,
    show_default=True,
    help="Also (re)load the shipped ontology into the remote ontology graph (the shipped "
    "queries need it).",
)
def export(episode: str, url: str, store_dir: str | None, ontology: bool) -> None:
    """Copy EPISODE's named graph from the local store to the SPARQL store at URL.

    The remote graph is replaced as a unit: an interrupted export leaves the old remote graph
    (or, if the switch went through, the new one), never a mix. Exporting again gives the same
    triples. The local store is only read.
    """
    from dataclasses import replace

    from kg.stores.loading import load_ontology
    from kg.stores.remote import SparqlStore, load_config

    location = store_dir or os.environ.get("SCENEKG_STORE")
    if not location or location.startswith(("http://", "https://")):
        raise click.ClickException(
            "export needs the local store: give --store DIR (or set $SCENEKG_STORE)"
        )
    if not url.startswith(("http://", "https://")):
        raise click.ClickException(f"--to needs an http(s) SPARQL endpoint URL, got {url!r}")
    try:
        graph = episode_graph(episode)
        data, lines = local_graph_ntriples(Path(location), graph)
        started = time.perf_counter()
        # The data was serialised by the local Oxigraph store, so it is valid N-Triples: no
        # client-side re-parse (RemoteConfig.validate); the server's count is checked instead.
        with SparqlStore(replace(load_config(url), validate=False)) as remote:
            n = remote.replace_graph(graph, _chunks(data), source_name=f"episode {episode}")
            if n != lines:
                raise StoreError(
                    f"the server kept {n} of the {lines} triples of episode {episode}; the "
                    "remote graph may be incomplete — export again"
                )
            if ontology:
                load_ontology(remote)
        seconds = time.perf_counter() - started
    except (StoreError, ValueError) as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(
        f"exported {n} triples of episode {episode} to <{graph}> at {url} "
        f"in {seconds:.1f} s ({lines} N-Triples lines read locally)"
    )
