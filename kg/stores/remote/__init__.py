"""A remote store: any SPARQL 1.1 endpoint, behind the same interface as the embedded store.

Queries and updates go through SPARQLWrapper (SPARQL 1.1 Protocol, POST, JSON results). Bulk
loads go through the SPARQL 1.1 Graph Store HTTP Protocol (GSP) in N-Triples chunks, with
retries and exponential back-off; a server without a GSP endpoint is loaded with ``INSERT DATA``
chunks instead (slower). See ``docs/remote-stores.md``.

Replacing a graph (``replace_graph``)
-------------------------------------
1. The new triples are uploaded to a fresh *staging* graph (``kg.base.vocab.STAGING_BASE`` + time +
   uuid). Staging graphs are never listed by ``graphs()`` and never part of a query's dataset.
2. One SPARQL update switches it in: ``MOVE SILENT GRAPH <staging> TO <graph>``. On Virtuoso the
   update is prefixed with ``DEFINE sql:log-enable 1``, which runs the whole MOVE (clear the
   target, copy, clear the staging graph) as one logged transaction; without it Virtuoso commits
   the clear of the target separately, and readers see an empty graph for seconds.
3. A failure before the switch (server killed, connection lost, data rejected) leaves the old
   graph as it was; the staging graph is dropped if the server still answers, or is dropped
   later by any ``replace_graph`` once older than ``stale_staging_s``.

Blank nodes are scoped to one uploaded document, so every N-Triples line holding a blank node
goes into one final chunk; chunks without blank nodes are idempotent (a graph is a set), so
those are the ones retried after an ambiguous failure.

Credentials come from ``SCENEKG_SPARQL_USER`` / ``SCENEKG_SPARQL_PASSWORD`` or from the config
file (``$SCENEKG_STORES_CONFIG``, default ``~/.config/scenekg/stores.toml``), a TOML table per
endpoint URL. They are never part of ``repr``/``str``/error messages, never logged, and never
written into exported data. Credentials inside the URL (``http://user:pw@host``) are refused.

Modules
-------
- ``config``: ``RemoteConfig`` and ``load_config`` (stores.toml, environment, URL checks);
- ``auth``: the ``Authorization`` header (digest per RFC 7616, or basic);
- ``response``: one HTTP answer (status, headers, body);
- ``errors``: the exceptions, and the mapping of a failed answer to them;
- ``transport``: keep-alive connections, 401 challenges, retries with back-off;
- ``protocol``: SPARQL 1.1 Protocol queries and updates through SPARQLWrapper;
- ``results``: SPARQL JSON results and CONSTRUCT answers as terms, rows and graphs;
- ``virtuoso``: the server dialect's quirks (system graphs, GSP URL, logged ``MOVE``, …);
- ``chunks``: the source cut into checked N-Triples documents, blank nodes last;
- ``upload``: the GSP upload into a staging graph and the switch that moves it in;
- ``store``: ``SparqlStore``, which ties them together.
"""

from kg.stores.remote.config import (
    CONFIG_ENV,
    PASSWORD_ENV,
    USER_ENV,
    RemoteConfig,
    default_config_path,
    load_config,
)
from kg.stores.remote.errors import (
    BadResponseError,
    EndpointNotFoundError,
    RemoteStoreError,
    StoreAuthError,
    StoreRejectedError,
    StoreTimeoutError,
    StoreUnreachableError,
)
from kg.stores.remote.store import EMPTY_GRAPH, ReplaceTimings, SparqlStore, open_remote
from kg.stores.remote.virtuoso import VIRTUOSO_SYSTEM_GRAPHS, derived_gsp_url

__all__ = [
    "CONFIG_ENV",
    "EMPTY_GRAPH",
    "PASSWORD_ENV",
    "USER_ENV",
    "VIRTUOSO_SYSTEM_GRAPHS",
    "BadResponseError",
    "EndpointNotFoundError",
    "RemoteConfig",
    "RemoteStoreError",
    "ReplaceTimings",
    "SparqlStore",
    "StoreAuthError",
    "StoreRejectedError",
    "StoreTimeoutError",
    "StoreUnreachableError",
    "default_config_path",
    "derived_gsp_url",
    "load_config",
    "open_remote",
]
