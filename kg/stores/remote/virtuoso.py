"""Server dialects: what differs on Virtuoso (the server the remote store is tested against).

- its system graphs (``virtrdf#``, …) are not the user's data, so ``graphs()`` leaves them out;
- its Graph Store endpoint sits next to its SPARQL endpoint (``derived_gsp_url``);
- ``MOVE`` is atomic only inside one logged transaction (``switch_update``);
- it cuts answers at ``ResultSetMaxRows`` and says so in a header (``MAX_ROWS_HEADER``);
- a switch larger than its transaction log aborts with ``SR325`` (``AFTER_IMAGE``).

The dialect is ``"virtuoso"`` or ``"standard"``; ``detect_dialect`` reads the ``Server`` header.
See ``docs/remote-stores.md`` for the measurements behind each point.
"""

from __future__ import annotations

import re
import urllib.parse

__all__ = [
    "AFTER_IMAGE",
    "MAX_ROWS_HEADER",
    "VIRTUOSO_SYSTEM_GRAPHS",
    "add_update",
    "derived_gsp_url",
    "detect_dialect",
    "is_system_graph",
    "switch_update",
]

#: Graphs Virtuoso creates for itself; they are not the user's data.
VIRTUOSO_SYSTEM_GRAPHS = (
    "http://www.openlinksw.com/schemas/virtrdf#",
    "http://www.w3.org/ns/ldp#",
    "http://localuriqaserver/",
    "http://www.w3.org/2002/07/owl#",
)

#: The header by which Virtuoso says it cut an answer short (its ``ResultSetMaxRows``).
MAX_ROWS_HEADER = "X-SPARQL-MaxRows"

#: Virtuoso's error when one transaction outgrows ``TransactionAfterImageLimit``.
AFTER_IMAGE = re.compile(r"SR325|after image")


def detect_dialect(server_header: str) -> str:
    """``"virtuoso"`` when the HTTP ``Server`` header names Virtuoso, else ``"standard"``.

    >>> detect_dialect("Virtuoso/07.20.3240 (Linux) x86_64-pc-linux-gnu")
    'virtuoso'
    """
    return "virtuoso" if "virtuoso" in server_header.lower() else "standard"


def is_system_graph(iri: str, dialect: str) -> bool:
    """Whether ``iri`` is one of the server's own graphs."""
    return dialect == "virtuoso" and iri.startswith(VIRTUOSO_SYSTEM_GRAPHS)


def derived_gsp_url(url: str) -> str | None:
    """Virtuoso's Graph Store endpoint next to its SPARQL endpoint, else ``None``.

    >>> derived_gsp_url("http://127.0.0.1:8890/sparql-auth")
    'http://127.0.0.1:8890/sparql-graph-crud-auth'
    >>> derived_gsp_url("http://127.0.0.1:3030/ds/query") is None
    True
    """
    parts = urllib.parse.urlsplit(url)
    for sparql, crud in (
        ("/sparql-auth", "/sparql-graph-crud-auth"),
        ("/sparql", "/sparql-graph-crud"),
    ):
        if parts.path.rstrip("/").endswith(sparql):
            path = parts.path.rstrip("/")[: -len(sparql)] + crud
            return urllib.parse.urlunsplit(parts._replace(path=path, query=""))
    return None


def add_update(staging: str, target: str, dialect: str) -> str:
    """The update that adds the staging graph to ``target`` (an ``<IRI>``) in one transaction.

    >>> add_update("urn:s", "<urn:g>", "standard")
    'ADD SILENT GRAPH <urn:s> TO <urn:g>'
    """
    prefix = "DEFINE sql:log-enable 1 " if dialect == "virtuoso" else ""
    return f"{prefix}ADD SILENT GRAPH <{staging}> TO {target}"


def switch_update(staging: str, target: str, dialect: str) -> str:
    """The update that moves the staging graph onto ``target`` (an ``<IRI>``) atomically.

    Virtuoso runs ``MOVE`` as clear, copy, clear; ``DEFINE sql:log-enable 1`` makes the three
    one logged transaction (without it readers see an empty target while the copy runs).

    >>> switch_update("urn:s", "<urn:g>", "virtuoso")
    'DEFINE sql:log-enable 1 MOVE SILENT GRAPH <urn:s> TO <urn:g>'
    """
    prefix = "DEFINE sql:log-enable 1 " if dialect == "virtuoso" else ""
    return f"{prefix}MOVE SILENT GRAPH <{staging}> TO {target}"
