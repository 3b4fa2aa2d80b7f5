"""``SparqlStore``: a SPARQL 1.1 endpoint behind the ``TripleStore`` interface.

It ties the other modules of ``kg.stores.remote`` together: the configuration, the HTTP
transport for the first contact, the SPARQL Protocol for queries and updates, the result
parsing, and the staging upload with its atomic switch for ``replace_graph``.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

from rdflib import Graph

from kg.rdf.sparql_params import bind_parameters
from kg.rdf.terms import nt_iri
from kg.stores.base import (
    Bindings,
    RdfFormat,
    RdfSource,
    Row,
    StoreError,
    TripleStore,
    check_graph_names,
    is_staging_graph,
    new_staging_graph,
    staging_graph_age_s,
)
from kg.stores.remote.auth import Authenticator
from kg.stores.remote.chunks import ntriples_chunks
from kg.stores.remote.config import RemoteConfig, check_url, load_config
from kg.stores.remote.protocol import sparql_request
from kg.stores.remote.response import Response
from kg.stores.remote.results import (
    JSON_RESULTS,
    RDF_ACCEPT,
    ask_result,
    json_results,
    parse_json,
    parse_rdf,
    select_rows,
)
from kg.stores.remote.transport import HttpClient, probe_url
from kg.stores.remote.upload import StagingUploader, switch_in
from kg.stores.remote.virtuoso import (
    add_update,
    derived_gsp_url,
    detect_dialect,
    is_system_graph,
)

__all__ = ["EMPTY_GRAPH", "ReplaceTimings", "SparqlStore", "open_remote"]

#: A graph that never holds triples: the dataset of a query when no graph is live.
EMPTY_GRAPH = "https://w3id.org/scenekg/control#noGraph"


@dataclass(frozen=True)
class ReplaceTimings:
    """Where the time of the last ``replace_graph`` went (seconds)."""

    triples: int
    upload_s: float  # staging upload (GSP or INSERT DATA), checks and the count
    switch_s: float  # the final MOVE (or DROP for an empty source)


class SparqlStore(TripleStore):
    """A SPARQL 1.1 endpoint as a ``TripleStore``.

    The default graph of a query is the union of the live named graphs (not staging graphs, not
    the server's own system graphs), given to the server as ``default-graph-uri`` and
    ``named-graph-uri`` protocol parameters, exactly as the embedded store does.
    """

    def __init__(self, config: RemoteConfig | str) -> None:
        self.config = load_config(config) if isinstance(config, str) else config
        check_url(self.config.url)
        self.url = self.config.url
        self.update_url = self.config.update_url or self.config.url
        self.gsp_url = self.config.gsp_url or derived_gsp_url(self.config.url)
        self._auth = Authenticator(self.config.user, self.config.password, self.config.auth)
        self._http = HttpClient(self._auth, self.config)
        self._uploader = StagingUploader(self._http, self.config, self.gsp_url, self.update)
        self._probed = False
        self.last_replace: ReplaceTimings | None = None
        self._dialect = self.config.dialect

    def __repr__(self) -> str:
        who = "with credentials" if self.config.user else "anonymous"
        return f"SparqlStore({self.url!r}, {who})"

    __str__ = __repr__

    # -- connection ------------------------------------------------------------------------
    @property
    def dialect(self) -> str:
        """``"virtuoso"`` or ``"standard"`` (configured, or told by the server's header)."""
        self._probe()
        return self._dialect

    def _probe(self) -> None:
        """First contact: is it a SPARQL endpoint, which server, which auth challenge."""
        if self._probed:
            return
        response = self._http.call(
            "GET", probe_url(self.url), self.url, what="contact", accept=JSON_RESULTS
        )
        self._http.check(response, self.url, "contact")
        parse_json(response, self.url)
        if self._dialect == "auto":
            self._dialect = detect_dialect(self._http.server_header)
        self._probed = True

    def _sparql(
        self, text: str, *, update: bool = False, graphs: Sequence[str] = (), accept: str
    ) -> Response:
        """Run a query or update through the SPARQL Protocol; return the raw response."""
        self._probe()
        endpoint = self.update_url if update else self.url
        return sparql_request(
            self._http, endpoint, text, update=update, graphs=graphs, accept=accept
        )

    def _dataset(self, graphs: Sequence[str] | None) -> list[str]:
        """The graphs a query sees: the live ones by default (an empty list would mean the
        server's own default, which on Virtuoso is every graph, staging graphs included)."""
        if graphs is None:
            return self.graphs() or [EMPTY_GRAPH]
        return check_graph_names(graphs)

    # -- reading ----------------------------------------------------------------------------
    def _all_graphs(self) -> list[str]:
        # The sub-SELECT form lets Virtuoso answer from its graph index: 0.03 s instead of
        # 10 s for the plain DISTINCT at 2M quads (same answer everywhere).
        response = self._sparql(
            "SELECT ?g WHERE { { SELECT DISTINCT ?g WHERE { GRAPH ?g { ?s ?p ?o } } } }",
            accept=JSON_RESULTS,
        )
        self._http.check(response, self.url, "query")
        rows = json_results(response, self.url)["results"]["bindings"]
        return [r["g"]["value"] for r in rows if r.get("g", {}).get("type") == "uri"]

    def graphs(self) -> list[str]:
        return sorted(
            g
            for g in self._all_graphs()
            if not (is_staging_graph(g) or is_system_graph(g, self._dialect))
        )

    def has_graph(self, graph: str) -> bool:
        return self.ask(f"ASK {{ GRAPH {nt_iri(graph)} {{ ?s ?p ?o }} }}", graphs=[])

    def _count(self, graph: str) -> int:
        rows = self.select(
            f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH {nt_iri(graph)} {{ ?s ?p ?o }} }}",
            graphs=[],
            native=True,
        )
        return int(rows[0]["n"].value)

    def _run(
        self, query: str, bindings: Bindings | None, graphs: Sequence[str] | None, accept: str
    ) -> Response:
        text = bind_parameters(query, bindings or {})
        response = self._sparql(text, graphs=self._dataset(graphs), accept=accept)
        self._http.check(response, self.url, "query")
        return response

    def select(
        self,
        query: str,
        *,
        bindings: Bindings | None = None,
        graphs: Sequence[str] | None = None,
        native: bool = False,
    ) -> list[Row]:
        data = json_results(self._run(query, bindings, graphs, JSON_RESULTS), self.url)
        return select_rows(data, native=native)

    def ask(
        self, query: str, *, bindings: Bindings | None = None, graphs: Sequence[str] | None = None
    ) -> bool:
        return ask_result(json_results(self._run(query, bindings, graphs, JSON_RESULTS), self.url))

    def construct(
        self, query: str, *, bindings: Bindings | None = None, graphs: Sequence[str] | None = None
    ) -> Graph:
        return parse_rdf(self._run(query, bindings, graphs, RDF_ACCEPT), self.url)

    def to_rdflib(self, graph: str) -> Graph:
        target = nt_iri(graph)
        return self.construct(
            f"CONSTRUCT {{ ?s ?p ?o }} WHERE {{ GRAPH {target} {{ ?s ?p ?o }} }}", graphs=[]
        )

    # -- writing ----------------------------------------------------------------------------
    def update(self, update: str, *, bindings: Bindings | None = None) -> None:
        text = bind_parameters(update, bindings or {})
        response = self._sparql(text, update=True, accept="*/*")
        self._http.check(response, self.update_url, "update")

    def drop_graph(self, graph: str) -> None:
        self.update(f"DROP SILENT GRAPH {nt_iri(graph)}")

    def staging_graphs(self) -> list[str]:
        """Staging graphs on the server (uploads in progress, or left by killed clients)."""
        return sorted(g for g in self._all_graphs() if is_staging_graph(g))

    def drop_stale_staging(self, older_than_s: float | None = None) -> list[str]:
        """Drop staging graphs older than ``older_than_s`` (default ``stale_staging_s``)."""
        limit = self.config.stale_staging_s if older_than_s is None else older_than_s
        now_ns = time.time_ns()
        dropped = []
        for g in self.staging_graphs():
            age_s = staging_graph_age_s(g, now_ns)
            if age_s is not None and age_s >= limit:
                self.drop_graph(g)
                dropped.append(g)
        return dropped

    def replace_graph(
        self,
        graph: str,
        source: RdfSource,
        *,
        format: RdfFormat = RdfFormat.N_TRIPLES,
        refuse_existing: bool = False,
        source_name: str | None = None,
    ) -> int:
        nt_iri(graph)
        self._refuse_staging_name(graph)
        self._probe()
        if refuse_existing:
            self._refuse_existing(graph, where=f" on {self.url}")
        name = self._source_name(source, source_name)
        self.drop_stale_staging()
        staging = new_staging_graph()
        switched = False
        started = time.perf_counter()
        try:
            chunks = ntriples_chunks(source, format, name, self.config.chunk_bytes)
            self._uploader.upload_all(staging, chunks, name)
            count = self._count(staging)
            uploaded = time.perf_counter()
            switch_in(self.update, staging, graph, count, self._dialect)
            switched = True
            self.last_replace = ReplaceTimings(
                count, uploaded - started, time.perf_counter() - uploaded
            )
        finally:
            if not switched:
                # With the server gone, drop_stale_staging removes it later.
                with contextlib.suppress(StoreError):
                    self.drop_graph(staging)
        return count

    def add_to_graph(
        self,
        graph: str,
        source: RdfSource,
        *,
        format: RdfFormat = RdfFormat.N_TRIPLES,
        source_name: str | None = None,
    ) -> int:
        target = nt_iri(graph)
        self._refuse_staging_name(graph)
        self._probe()
        name = self._source_name(source, source_name)
        self.drop_stale_staging()
        staging = new_staging_graph()
        try:
            chunks = ntriples_chunks(source, format, name, self.config.chunk_bytes)
            self._uploader.upload_all(staging, chunks, name)
            count = self._count(staging)
            if count:
                self.update(add_update(staging, target, self._dialect))
        finally:
            # With the server gone, drop_stale_staging removes it later.
            with contextlib.suppress(StoreError):
                self.drop_graph(staging)
        return count

    def close(self) -> None:
        self._http.close()


def open_remote(url: str, **overrides: object) -> SparqlStore:
    """Open the endpoint at ``url`` with its configuration, and optional overrides."""
    config = load_config(url)
    return SparqlStore(replace(config, **overrides) if overrides else config)
