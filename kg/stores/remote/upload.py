"""Uploading into a staging graph, and the one update that switches it in.

The chunks go to the staging graph through the SPARQL 1.1 Graph Store HTTP Protocol (``POST
…?graph=<staging>``, ``application/n-triples``), up to ``upload_connections`` at once, each
parsed first; a server without a GSP endpoint gets ``INSERT DATA`` updates instead. Chunks
without blank nodes are retried after transient failures (a graph is a set: a re-sent chunk
adds nothing); the blank-node chunk goes last, alone, on a fresh connection, never retried
after an ambiguous failure. ``switch_in`` then replaces the target by the staging graph in one
transaction (``MOVE``; on Virtuoso inside ``DEFINE sql:log-enable 1``).
"""

from __future__ import annotations

import urllib.parse
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait

from kg.rdf.terms import nt_iri
from kg.stores.base import QuerySyntaxError, RdfSyntaxError
from kg.stores.remote.chunks import Chunk, check_ntriples
from kg.stores.remote.config import RemoteConfig, mask_url
from kg.stores.remote.errors import (
    PERMISSION,
    SYNTAX,
    RemoteStoreError,
    StoreTimeoutError,
    StoreUnreachableError,
)
from kg.stores.remote.response import Response
from kg.stores.remote.transport import HttpClient
from kg.stores.remote.virtuoso import switch_update

__all__ = ["StagingUploader", "switch_in"]

Update = Callable[[str], None]


class StagingUploader:
    """Sends the chunks of one load into a staging graph.

    ``update`` runs one SPARQL update (the ``INSERT DATA`` fallback when ``gsp_url`` is
    ``None``).
    """

    def __init__(
        self, client: HttpClient, config: RemoteConfig, gsp_url: str | None, update: Update
    ) -> None:
        self.client = client
        self.config = config
        self.gsp_url = gsp_url
        self.update = update
        self._primed = False  # the GSP endpoint's digest challenge is known

    def upload_all(self, staging: str, chunks: Iterator[Chunk], name: str) -> None:
        """Upload every chunk: up to ``upload_connections`` at once (each on its own
        connection), each checked first; a chunk with blank nodes is sent alone, after the
        others (its labels mean the same nodes only within one document, so it is never split
        and never retried on a new connection)."""
        width = max(1, self.config.upload_connections)

        def send(chunk: Chunk) -> None:
            if self.config.validate:
                check_ntriples(chunk, name)
            self.upload(staging, chunk, name)

        pending: set[Future[None]] = set()
        last: list[Chunk] = []
        with ThreadPoolExecutor(max_workers=width) as pool:
            try:
                for chunk in chunks:
                    if chunk.has_blank_nodes:
                        last.append(chunk)
                        continue
                    while len(pending) >= width:
                        done, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for future in done:
                            future.result()
                    pending.add(pool.submit(send, chunk))
                for future in pending:
                    future.result()
            finally:
                for future in pending:
                    future.cancel()
        for chunk in last:
            send(chunk)

    def upload(self, staging: str, chunk: Chunk, name: str) -> None:
        """Send one chunk (GSP ``POST``, or ``INSERT DATA`` without a GSP endpoint)."""
        if self.gsp_url is None:
            self._insert_data(staging, chunk, name)
            return
        separator = "&" if "?" in self.gsp_url else "?"
        url = f"{self.gsp_url}{separator}graph={urllib.parse.quote(staging, safe='')}"
        if self.client.auth.has_credentials and not self._primed:
            # Learn the digest challenge with a small GET, so the first chunk is sent once.
            self.client.refresh_challenge(self.gsp_url, "GET", url)
            self._primed = True
        response = self.client.call(
            "POST",
            url,
            self.gsp_url,
            what="upload",
            body=chunk.body,
            content_type="application/n-triples",
            idempotent=not chunk.has_blank_nodes,
        )
        if response.status >= 300:
            self._raise_upload_error(response, chunk, name)

    def _insert_data(self, staging: str, chunk: Chunk, name: str) -> None:
        """Fallback without a GSP endpoint: ``INSERT DATA`` of ``insert_chunk_triples`` lines.

        A blank-node chunk goes in one update, so its labels keep meaning one node each.
        """
        lines = chunk.body.decode().splitlines()
        step = len(lines) if chunk.has_blank_nodes else self.config.insert_chunk_triples
        for start in range(0, len(lines), step):
            body = "\n".join(lines[start : start + step])
            try:
                self.update(f"INSERT DATA {{ GRAPH <{staging}> {{\n{body}\n}} }}")
            except QuerySyntaxError as exc:
                first = chunk.first_line + start
                raise RdfSyntaxError(
                    f"{name}: lines {first}-{first + step - 1} were rejected by the server: "
                    f"{exc}; the old graph is unchanged"
                ) from None

    def _raise_upload_error(self, response: Response, chunk: Chunk, name: str) -> None:
        message = response.text()
        if (
            response.status in (400, 500)
            and SYNTAX.search(message)
            and not PERMISSION.search(message)
        ):
            raise RdfSyntaxError(
                f"{name}: {chunk.where(message)}: the server rejected the data: {message}; "
                "the old graph is unchanged"
            )
        self.client.check(response, self.gsp_url, "upload")
        raise RemoteStoreError(f"{mask_url(self.gsp_url)}: upload failed: {message}")


def switch_in(update: Update, staging: str, graph: str, count: int, dialect: str) -> None:
    """Replace ``graph`` by the ``count`` triples of ``staging`` in one update (``MOVE``), or
    drop it for an empty staging graph (servers such as Virtuoso keep no empty graphs)."""
    target = nt_iri(graph)
    try:
        if count:
            update(switch_update(staging, target, dialect))
        else:
            update(f"DROP SILENT GRAPH {target}")
    except (StoreUnreachableError, StoreTimeoutError) as exc:
        raise type(exc)(
            f"{exc}. The connection failed during the final switch: {graph} now holds "
            "either the old or the new triples (the switch is one transaction); export "
            "again to be sure it is the new one"
        ) from None
