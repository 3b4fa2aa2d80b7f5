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
"""

from __future__ import annotations

import collections
import contextlib
import hashlib
import http.client
import json
import os
import re
import socket
import stat
import threading
import time
import tomllib
import urllib.error
import urllib.parse
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import pyoxigraph as ox
from rdflib import Graph

from kg.base.vocab import STAGING_BASE
from kg.rdf.sparql_params import bind_parameters
from kg.rdf.terms import XSD_BOOLEAN, nt_iri, to_rdflib
from kg.stores.base import (
    Bindings,
    QuerySyntaxError,
    RdfFormat,
    RdfSource,
    RdfSyntaxError,
    Row,
    StoreError,
    TripleStore,
)

USER_ENV = "SCENEKG_SPARQL_USER"
PASSWORD_ENV = "SCENEKG_SPARQL_PASSWORD"
CONFIG_ENV = "SCENEKG_STORES_CONFIG"

#: Graphs Virtuoso creates for itself; they are not the user's data.
VIRTUOSO_SYSTEM_GRAPHS = (
    "http://www.openlinksw.com/schemas/virtrdf#",
    "http://www.w3.org/ns/ldp#",
    "http://localuriqaserver/",
    "http://www.w3.org/2002/07/owl#",
)

#: A graph that never holds triples: the dataset of a query when no graph is live.
EMPTY_GRAPH = "https://w3id.org/scenekg/control#noGraph"

_OX_FORMAT = {
    RdfFormat.TURTLE: ox.RdfFormat.TURTLE,
    RdfFormat.RDF_XML: ox.RdfFormat.RDF_XML,
    RdfFormat.N_TRIPLES: ox.RdfFormat.N_TRIPLES,
}
_RDF_CONTENT = {
    "application/n-triples": "nt",
    "text/plain": "nt",
    "text/turtle": "turtle",
    "application/turtle": "turtle",
    "application/x-turtle": "turtle",
    "application/rdf+xml": "xml",
    "text/rdf+n3": "n3",
}
#: What Virtuoso (and others) answer when the user may not write.
_PERMISSION = re.compile(r"SR186|SQ110|SR159|permission|not allowed|forbidden|read.?only", re.I)
_AFTER_IMAGE = re.compile(r"SR325|after image")
_SYNTAX = re.compile(r"syntax error|SP029|SP030|parse error|RDFXX|TURTLE RDF loader", re.I)


# -- errors -------------------------------------------------------------------------------
class RemoteStoreError(StoreError):
    """A remote SPARQL store failed; the message names the endpoint (never the credentials)."""


class StoreUnreachableError(RemoteStoreError):
    """No connection to the server (refused, unknown host, network down)."""


class StoreTimeoutError(RemoteStoreError):
    """The server did not answer within the configured timeout."""


class StoreAuthError(RemoteStoreError):
    """The server wants credentials, or refused the ones given."""


class StoreRejectedError(RemoteStoreError):
    """The server refused the operation (e.g. the account may not write)."""


class BadResponseError(RemoteStoreError):
    """The server answered with something that is not a SPARQL answer (e.g. an HTML page)."""


class EndpointNotFoundError(RemoteStoreError):
    """There is no SPARQL (or Graph Store) endpoint at the URL (HTTP 404)."""


# -- configuration ------------------------------------------------------------------------
@dataclass(frozen=True)
class RemoteConfig:
    """How to reach one endpoint. Every field can be set in ``stores.toml`` under the URL.

    - ``url``: the SPARQL query endpoint, e.g. ``http://127.0.0.1:8890/sparql-auth``;
    - ``update_url``: the update endpoint (default: ``url``);
    - ``gsp_url``: the Graph Store Protocol endpoint; default: derived for Virtuoso paths
      (``/sparql`` → ``/sparql-graph-crud``, ``/sparql-auth`` → ``/sparql-graph-crud-auth``),
      else none, and loads fall back to ``INSERT DATA``;
    - ``user`` / ``password``: credentials (``password`` never appears in ``repr``);
    - ``auth``: ``"auto"`` (the scheme the server asks for), ``"digest"`` or ``"basic"``;
    - ``dialect``: ``"auto"`` (from the ``Server`` header), ``"virtuoso"`` or ``"standard"``;
    - ``timeout_s``: socket timeout of one request, seconds (default 300);
    - ``chunk_bytes``: size of one GSP upload request, whole N-Triples lines (default 16 MiB,
      about 100,000 triples of an episode graph);
    - ``insert_chunk_triples``: triples per ``INSERT DATA`` when there is no GSP endpoint
      (default 2,500: Virtuoso's SPARQL compiler fails above ≈ 4,990);
    - ``retries``: extra attempts of a failed request (default 4);
    - ``backoff_s`` / ``max_backoff_s``: first and largest wait between attempts, seconds
      (doubling: 0.5, 1, 2, 4 … capped at 8 by default);
    - ``stale_staging_s``: age after which a staging graph left by a killed client is dropped
      (default 6 h, long enough for any upload in progress elsewhere);
    - ``upload_connections``: chunks sent at once, each on its own connection (default 2: a
      server parses two requests on two cores; chunks with blank nodes go last, alone);
    - ``validate``: parse every chunk with pyoxigraph before sending it (default on; about
      1 s per million triples). Virtuoso 7.2's GSP endpoint *silently skips* malformed
      N-Triples lines and answers 201, so without this a bad line would vanish unnoticed.
    """

    url: str
    update_url: str | None = None
    gsp_url: str | None = None
    user: str | None = None
    password: str | None = field(default=None, repr=False)
    auth: str = "auto"
    dialect: str = "auto"
    timeout_s: float = 300.0
    chunk_bytes: int = 16 * 1024 * 1024
    insert_chunk_triples: int = 2_500
    retries: int = 4
    backoff_s: float = 0.5
    max_backoff_s: float = 8.0
    stale_staging_s: float = 6 * 3600.0
    validate: bool = True
    upload_connections: int = 2

    def __post_init__(self) -> None:
        if self.auth not in ("auto", "digest", "basic"):
            raise StoreError(
                f"auth for {self.url} must be auto, digest or basic, not {self.auth!r}"
            )
        if self.dialect not in ("auto", "virtuoso", "standard"):
            raise StoreError(
                f"dialect for {self.url} must be auto, virtuoso or standard, not {self.dialect!r}"
            )
        for name in (
            "timeout_s",
            "chunk_bytes",
            "insert_chunk_triples",
            "backoff_s",
            "upload_connections",
        ):
            if not getattr(self, name) > 0:
                raise StoreError(f"{name} for {self.url} must be positive")

    def __repr__(self) -> str:  # the password is already hidden; hide the user too
        auth = "no credentials" if self.user is None else f"credentials from config ({self.auth})"
        return f"RemoteConfig({self.url!r}, {auth})"


def default_config_path(env: Mapping[str, str] | None = None) -> Path:
    env = os.environ if env is None else env
    if env.get(CONFIG_ENV):
        return Path(env[CONFIG_ENV])
    base = Path(env.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    return base / "scenekg" / "stores.toml"


def _check_url(url: str) -> str:
    parts = urllib.parse.urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise StoreError(f"not an http(s) SPARQL endpoint URL: {_mask_url(url)!r}")
    if parts.username is not None or parts.password is not None:
        raise StoreError(
            f"credentials in the store URL are refused ({_mask_url(url)}): they would show in "
            f"shell history and logs; set {USER_ENV} / {PASSWORD_ENV} or put them in "
            f"{default_config_path()}"
        )
    try:
        parts.port  # noqa: B018 - raises ValueError for a malformed port
    except ValueError:
        raise StoreError(f"malformed port in store URL {_mask_url(url)!r}") from None
    return url


def _mask_url(url: str) -> str:
    """The URL with any userinfo replaced, for messages."""
    parts = urllib.parse.urlsplit(url)
    if "@" not in parts.netloc:
        return url
    return urllib.parse.urlunsplit(parts._replace(netloc="***@" + parts.netloc.split("@")[-1]))


def load_config(
    url: str, *, env: Mapping[str, str] | None = None, config_path: Path | None = None
) -> RemoteConfig:
    """The configuration for ``url``: its table in the config file, then the environment.

    A config file holding a password must not be readable by group or others (like ssh's
    files), since it holds a secret.
    """
    env = os.environ if env is None else env
    _check_url(url)
    path = config_path or default_config_path(env)
    values: dict[str, object] = {}
    if path.exists():
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise StoreError(f"{path}: cannot read the stores config: {exc}") from None
        table = data.get(url) or data.get(url.rstrip("/"))
        if table is not None:
            if not isinstance(table, dict):
                raise StoreError(f'{path}: ["{url}"] must be a table of settings')
            known = {f.name for f in fields(RemoteConfig)} - {"url"}
            unknown = sorted(set(table) - known)
            if unknown:
                raise StoreError(
                    f'{path}: ["{url}"] has unknown setting(s) {", ".join(unknown)}; known: '
                    + ", ".join(sorted(known))
                )
            if "password" in table and path.stat().st_mode & (stat.S_IRWXG | stat.S_IRWXO):
                raise StoreError(
                    f"{path} holds a password but is readable by other users; "
                    f"run `chmod 600 {path}`"
                )
            values.update(table)
    if env.get(USER_ENV):
        values["user"] = env[USER_ENV]
    if env.get(PASSWORD_ENV):
        values["password"] = env[PASSWORD_ENV]
    if values.get("password") is not None and values.get("user") is None:
        raise StoreError(f"a password is configured for {url} but no user; set {USER_ENV}")
    try:
        config = RemoteConfig(url=url, **values)  # type: ignore[arg-type]
    except TypeError as exc:
        raise StoreError(f"{path}: bad setting for {url}: {exc}") from None
    for name in ("update_url", "gsp_url"):
        if getattr(config, name):
            _check_url(getattr(config, name))
    return config


def derived_gsp_url(url: str) -> str | None:
    """Virtuoso's Graph Store endpoint next to its SPARQL endpoint, else ``None``."""
    parts = urllib.parse.urlsplit(url)
    for sparql, crud in (
        ("/sparql-auth", "/sparql-graph-crud-auth"),
        ("/sparql", "/sparql-graph-crud"),
    ):
        if parts.path.rstrip("/").endswith(sparql):
            path = parts.path.rstrip("/")[: -len(sparql)] + crud
            return urllib.parse.urlunsplit(parts._replace(path=path, query=""))
    return None


# -- HTTP with authentication ---------------------------------------------------------------
class _Authenticator:
    """Builds ``Authorization`` headers (basic, or digest per RFC 7616 with MD5 and qop=auth).

    Digest challenges are kept per endpoint path and reused with an increasing nonce count, so
    a large upload is sent once and not first answered by a 401. The password is held only
    here, and only its MD5 digest (or, for basic, its base64 form) ever leaves the process.
    """

    def __init__(self, user: str | None, password: str | None, scheme: str) -> None:
        self._user = user
        self._password = password
        self.scheme = scheme  # "auto" until a challenge says otherwise
        self._challenges: dict[str, dict[str, str]] = {}
        self._counts: dict[str, int] = {}
        self._lock = threading.Lock()  # uploads on several connections share the nonce counts

    def __repr__(self) -> str:
        return (
            f"_Authenticator(scheme={self.scheme!r}, credentials={'***' if self._user else None})"
        )

    @property
    def has_credentials(self) -> bool:
        return self._user is not None

    def learn(self, endpoint: str, header: str | None) -> bool:
        """Remember a ``WWW-Authenticate`` challenge; False if it is not one we can answer."""
        with self._lock:
            return self._learn(endpoint, header)

    def _learn(self, endpoint: str, header: str | None) -> bool:
        if not header:
            return False
        scheme, _, rest = header.partition(" ")
        scheme = scheme.lower()
        if scheme == "basic":
            if self.scheme == "auto":
                self.scheme = "basic"
            return self.scheme == "basic"
        if scheme != "digest":
            return False
        params = {m[0]: m[1] or m[2] for m in re.findall(r'(\w+)=(?:"([^"]*)"|([^,\s]*))', rest)}
        if params.get("algorithm", "MD5").upper() not in ("MD5", "MD5-SESS"):
            return False
        if self.scheme == "auto":
            self.scheme = "digest"
        self._challenges[endpoint] = params
        self._counts[params.get("nonce", "")] = 0
        return self.scheme == "digest"

    def header(self, endpoint: str, method: str, target: str) -> str | None:
        """The Authorization header for one request, or None (no credentials / no challenge)."""
        with self._lock:
            return self._header(endpoint, method, target)

    def _header(self, endpoint: str, method: str, target: str) -> str | None:
        if self._user is None:
            return None
        if self.scheme == "basic":
            import base64

            token = base64.b64encode(f"{self._user}:{self._password or ''}".encode()).decode()
            return f"Basic {token}"
        params = self._challenges.get(endpoint)
        if params is None:
            return None
        nonce = params.get("nonce", "")
        self._counts[nonce] = self._counts.get(nonce, 0) + 1
        nc = f"{self._counts[nonce]:08x}"
        cnonce = uuid.uuid4().hex[:16]
        realm = params.get("realm", "")

        def md5(text: str) -> str:
            return hashlib.md5(text.encode()).hexdigest()

        ha1 = md5(f"{self._user}:{realm}:{self._password or ''}")
        if params.get("algorithm", "MD5").upper() == "MD5-SESS":
            ha1 = md5(f"{ha1}:{nonce}:{cnonce}")
        ha2 = md5(f"{method}:{target}")
        qop = "auth" if "auth" in params.get("qop", "auth").split(",") else None
        if qop:
            response = md5(f"{ha1}:{nonce}:{nc}:{cnonce}:{qop}:{ha2}")
        else:
            response = md5(f"{ha1}:{nonce}:{ha2}")
        parts = [
            f'username="{self._user}"',
            f'realm="{realm}"',
            f'nonce="{nonce}"',
            f'uri="{target}"',
            f'response="{response}"',
            f"algorithm={params.get('algorithm', 'MD5')}",
        ]
        if "opaque" in params:
            parts.append(f'opaque="{params["opaque"]}"')
        if qop:
            parts += [f"qop={qop}", f"nc={nc}", f'cnonce="{cnonce}"']
        return "Digest " + ", ".join(parts)


@dataclass
class _Response:
    status: int
    reason: str
    headers: http.client.HTTPMessage
    body: bytes

    @property
    def content_type(self) -> str:
        return (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()

    def text(self, limit: int = 400) -> str:
        """The start of the body as text, tags stripped (for error messages)."""
        text = self.body[: limit * 4].decode("utf-8", errors="replace")
        if "html" in self.content_type or text.lstrip().startswith("<"):
            text = re.sub(r"<[^>]+>", " ", text)
        text = re.sub(r"\s+", " ", text).strip()
        return text[:limit] or f"HTTP {self.status} {self.reason}"


class _Http:
    """Keep-alive HTTP(S) connections with digest/basic authentication and a timeout."""

    def __init__(self, auth: _Authenticator, timeout_s: float) -> None:
        self.auth = auth
        self.timeout_s = timeout_s
        self._connections: dict[tuple[int, str, str, int], http.client.HTTPConnection] = {}
        self.server_header = ""

    def _connection(self, parts: urllib.parse.SplitResult) -> http.client.HTTPConnection:
        # one connection per thread: concurrent uploads never share a socket
        key = (threading.get_ident(), parts.scheme, parts.hostname or "", parts.port or 0)
        conn = self._connections.get(key)
        if conn is None:
            cls = (
                http.client.HTTPSConnection
                if parts.scheme == "https"
                else http.client.HTTPConnection
            )
            conn = cls(parts.hostname, parts.port, timeout=self.timeout_s)
            self._connections[key] = conn
        return conn

    def close(self) -> None:
        for conn in self._connections.values():
            conn.close()
        self._connections.clear()

    def request(
        self,
        method: str,
        url: str,
        *,
        endpoint: str,
        body: bytes | None = None,
        headers: Mapping[str, str] | None = None,
        authenticate: bool = True,
        fresh: bool = False,
    ) -> _Response:
        """One request; answers a 401 challenge (and a stale digest nonce) once each.

        ``authenticate=False`` returns a 401 as it is (after learning its challenge);
        ``fresh=True`` opens a new connection, so the request is certainly sent once.
        """
        parts = urllib.parse.urlsplit(url)
        target = parts.path or "/"
        if parts.query:
            target += "?" + parts.query
        response = self._send(method, parts, target, endpoint, body, headers, fresh)
        for _ in range(2):
            if response.status != 401 or not self.auth.has_credentials:
                break
            if not self.auth.learn(endpoint, response.headers.get("WWW-Authenticate")):
                break
            if not authenticate:
                break
            response = self._send(method, parts, target, endpoint, body, headers, fresh)
        return response

    def _send(self, method, parts, target, endpoint, body, headers, fresh) -> _Response:
        all_headers = dict(headers or {})
        authorization = self.auth.header(endpoint, method, target)
        if authorization:
            all_headers["Authorization"] = authorization
        conn = self._connection(parts)
        if fresh:
            conn.close()  # http.client reconnects on the next request
        try:
            conn.request(method, target, body=body, headers=all_headers)
            raw = conn.getresponse()
            data = raw.read()
        except BaseException:
            conn.close()
            raise
        if (raw.getheader("Connection") or "").lower() == "close":
            conn.close()
        self.server_header = raw.getheader("Server") or self.server_header
        return _Response(raw.status, raw.reason, raw.headers, data)


# -- the store ------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReplaceTimings:
    """Where the time of the last ``replace_graph`` went (seconds)."""

    triples: int
    upload_s: float  # staging upload (GSP or INSERT DATA), checks and the count
    switch_s: float  # the final MOVE (or DROP for an empty source)


@dataclass
class _Chunk:
    body: bytes
    lines: int
    first_line: int
    has_blank_nodes: bool = False
    line_numbers: list[int] | None = None  # for the blank-node chunk: original line numbers


class SparqlStore(TripleStore):
    """A SPARQL 1.1 endpoint as a ``TripleStore``.

    The default graph of a query is the union of the live named graphs (not staging graphs, not
    the server's own system graphs), given to the server as ``default-graph-uri`` and
    ``named-graph-uri`` protocol parameters, exactly as the embedded store does.
    """

    def __init__(self, config: RemoteConfig | str) -> None:
        self.config = load_config(config) if isinstance(config, str) else config
        _check_url(self.config.url)
        self.url = self.config.url
        self.update_url = self.config.update_url or self.config.url
        self.gsp_url = self.config.gsp_url or derived_gsp_url(self.config.url)
        self._auth = _Authenticator(self.config.user, self.config.password, self.config.auth)
        self._http = _Http(self._auth, self.config.timeout_s)
        self._probed = False
        self._gsp_primed = False
        self.last_replace: ReplaceTimings | None = None
        self._dialect = self.config.dialect

    def __repr__(self) -> str:
        who = "with credentials" if self.config.user else "anonymous"
        return f"SparqlStore({self.url!r}, {who})"

    __str__ = __repr__

    # -- connection, errors -----------------------------------------------------------------
    @property
    def dialect(self) -> str:
        self._probe()
        return self._dialect

    def _probe(self) -> None:
        """First contact: is it a SPARQL endpoint, which server, which auth challenge."""
        if self._probed:
            return
        query = urllib.parse.urlencode({"query": "ASK {}"})
        response = self._call(
            "GET",
            f"{self.url}?{query}",
            self.url,
            what="contact",
            accept="application/sparql-results+json",
        )
        self._check_status(response, self.url, "contact")
        self._json(response, self.url)
        if self._dialect == "auto":
            self._dialect = (
                "virtuoso" if "virtuoso" in self._http.server_header.lower() else "standard"
            )
        self._probed = True

    def _call(
        self,
        method: str,
        url: str,
        endpoint: str,
        *,
        what: str,
        body: bytes | None = None,
        content_type: str | None = None,
        accept: str | None = None,
        idempotent: bool = True,
    ) -> _Response:
        """One HTTP request with retries and back-off for transient failures.

        Transient: connection refused/reset, timeouts, HTTP 502/503/504. A request that is not
        ``idempotent`` is retried only when it certainly did not reach the server (refused).
        """
        headers = {"User-Agent": "scenekg"}
        if content_type:
            headers["Content-Type"] = content_type
        if accept:
            headers["Accept"] = accept
        attempts = self.config.retries + 1
        for attempt in range(attempts):
            last = attempt == attempts - 1
            try:
                response = self._http.request(
                    method,
                    url,
                    endpoint=endpoint,
                    body=body,
                    headers=headers,
                    fresh=not idempotent,
                )
            except TimeoutError:
                if last or not idempotent:
                    raise StoreTimeoutError(
                        f"{_mask_url(url)}: no answer within {self.config.timeout_s:g} s ({what}); "
                        "the server is overloaded or the request too large: raise timeout_s in "
                        f"{default_config_path()} or try again later"
                    ) from None
            except ConnectionRefusedError:
                if last:
                    raise StoreUnreachableError(
                        f"cannot connect to {_mask_url(url)} ({what}): connection refused; is the "
                        "SPARQL server running, and are host and port right?"
                    ) from None
            except (socket.gaierror, UnicodeError):
                raise StoreUnreachableError(
                    f"cannot connect to {_mask_url(url)} ({what}): unknown host; check the URL"
                ) from None
            except (OSError, http.client.HTTPException) as exc:
                if last or not idempotent:
                    raise StoreUnreachableError(
                        f"connection to {_mask_url(url)} failed during {what}: "
                        f"{type(exc).__name__}: {exc}; nothing was switched in, try again"
                    ) from None
            else:
                if response.status not in (502, 503, 504) or last:
                    return response
            time.sleep(min(self.config.backoff_s * 2**attempt, self.config.max_backoff_s))
        raise AssertionError("unreachable")  # the loop returns or raises

    def _check_status(self, response: _Response, url: str, what: str) -> None:
        if response.status < 300:
            return
        where = _mask_url(url)
        message = response.text()
        if response.status == 401:
            if not self._auth.has_credentials:
                raise StoreAuthError(
                    f"{where} needs credentials ({what}, HTTP 401): set {USER_ENV} and "
                    f"{PASSWORD_ENV}, or user/password for this URL in {default_config_path()}"
                )
            raise StoreAuthError(
                f"{where} refused the credentials ({what}, HTTP 401): check the user and "
                f"password ({USER_ENV} / {PASSWORD_ENV} or {default_config_path()})"
            )
        if response.status == 404:
            raise EndpointNotFoundError(
                f"no endpoint at {where} ({what}, HTTP 404): check the URL's path "
                "(Virtuoso: /sparql for reading, /sparql-auth for writing)"
            )
        if _AFTER_IMAGE.search(message):
            raise StoreRejectedError(
                f"{where} aborted the transaction ({what}): its log limit is too small for one "
                "atomic switch of this graph; raise TransactionAfterImageLimit in virtuoso.ini. "
                f"The old graph is unchanged. Server: {message}"
            )
        if response.status == 403 or _PERMISSION.search(message):
            raise StoreRejectedError(
                f"{where} refused the {what} (HTTP {response.status}): the account may not do "
                "this; use an endpoint and credentials with write rights (Virtuoso: "
                f"/sparql-auth with a SPARQL_UPDATE user). Server: {message}"
            )
        if response.status == 400 or (_SYNTAX.search(message) and response.status < 600):
            raise QuerySyntaxError(
                f"{where} rejected the {what} (HTTP {response.status}): {message}"
            )
        raise RemoteStoreError(
            f"{where} failed the {what} (HTTP {response.status} {response.reason}): {message}"
        )

    def _json(self, response: _Response, url: str) -> dict:
        if "json" not in response.content_type:
            raise BadResponseError(
                f"{_mask_url(url)} answered with {response.content_type or 'no content type'} "
                f"(HTTP {response.status}), not SPARQL JSON results: is this URL a SPARQL "
                f"endpoint (e.g. …/sparql)? It said: {response.text(200)}"
            )
        try:
            return json.loads(response.body)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise BadResponseError(
                f"{_mask_url(url)} sent malformed SPARQL JSON results: {exc}"
            ) from None

    # -- SPARQLWrapper requests -----------------------------------------------------------
    def _wrapper(self, endpoint: str, text: str, *, update: bool, graphs: Sequence[str]):
        from SPARQLWrapper import POST, SPARQLWrapper

        wrapper = SPARQLWrapper(endpoint, updateEndpoint=endpoint)
        wrapper.setMethod(POST)
        wrapper.setOnlyConneg(True)  # no format=… parameters: the Accept header decides
        wrapper.setTimeout(int(max(1, round(self.config.timeout_s))))
        wrapper.setQuery(text)
        if update:
            wrapper.queryType = "INSERT"  # any update form: SPARQLWrapper then POSTs update=
        for g in graphs:
            wrapper.addDefaultGraph(g)
            wrapper.addNamedGraph(g)
        return wrapper

    def _sparql(
        self,
        text: str,
        *,
        update: bool = False,
        graphs: Sequence[str] = (),
        accept: str = "application/sparql-results+json",
    ) -> _Response:
        """Run a query or update through SPARQLWrapper; return the raw response."""
        from SPARQLWrapper.SPARQLExceptions import SPARQLWrapperException

        self._probe()
        endpoint = self.update_url if update else self.url
        what = "update" if update else "query"
        parts = urllib.parse.urlsplit(endpoint)
        target = (parts.path or "/") + (f"?{parts.query}" if parts.query else "")
        for attempt in (0, 1):
            wrapper = self._wrapper(endpoint, text, update=update, graphs=graphs)
            wrapper.addCustomHttpHeader("Accept", accept)
            authorization = self._auth.header(endpoint, "POST", target)
            if authorization:
                wrapper.addCustomHttpHeader("Authorization", authorization)
            try:
                result = wrapper.query()
                raw = result.response
                return _Response(raw.status, raw.reason, raw.headers, raw.read())
            except SPARQLWrapperException as exc:
                body = _wrapper_body(exc)
                status = {
                    "QueryBadFormed": 400,
                    "Unauthorized": 401,
                    "EndPointNotFound": 404,
                    "URITooLong": 414,
                    "EndPointInternalError": 500,
                }.get(type(exc).__name__, 500)
                if status == 401 and attempt == 0 and self._auth.has_credentials:
                    self._refresh_challenge(endpoint)
                    continue
                response = _Response(status, type(exc).__name__, http.client.HTTPMessage(), body)
                self._check_status(response, endpoint, what)
                raise RemoteStoreError(f"{_mask_url(endpoint)}: {what} failed") from None
            except urllib.error.HTTPError as exc:
                response = _Response(exc.code, str(exc.reason), exc.headers, exc.read())
                if exc.code == 401 and attempt == 0 and self._auth.has_credentials:
                    self._auth.learn(endpoint, exc.headers.get("WWW-Authenticate"))
                    continue
                self._check_status(response, endpoint, what)
                raise RemoteStoreError(f"{_mask_url(endpoint)}: {what} failed") from None
            except urllib.error.URLError as exc:
                reason = exc.reason
                if isinstance(reason, (TimeoutError, socket.timeout)):
                    raise StoreTimeoutError(
                        f"{_mask_url(endpoint)}: no answer within {self.config.timeout_s:g} s "
                        f"({what}); raise timeout_s in {default_config_path()} or try later"
                    ) from None
                raise StoreUnreachableError(
                    f"cannot reach {_mask_url(endpoint)} ({what}): {reason}; is the server "
                    "running and the URL right?"
                ) from None
            except TimeoutError:
                raise StoreTimeoutError(
                    f"{_mask_url(endpoint)}: no answer within {self.config.timeout_s:g} s "
                    f"({what}); raise timeout_s in {default_config_path()} or try later"
                ) from None
            except (OSError, http.client.HTTPException) as exc:
                raise StoreUnreachableError(
                    f"connection to {_mask_url(endpoint)} failed during the {what}: "
                    f"{type(exc).__name__}: {exc}"
                ) from None
        raise StoreAuthError(
            f"{_mask_url(endpoint)} refused the credentials ({what}, HTTP 401): check the user "
            f"and password ({USER_ENV} / {PASSWORD_ENV} or {default_config_path()})"
        )

    def _refresh_challenge(
        self, endpoint: str, method: str = "GET", url: str | None = None
    ) -> None:
        """Fetch a fresh authentication challenge for ``endpoint`` with a small request."""
        if url is None:
            url = f"{endpoint}?{urllib.parse.urlencode({'query': 'ASK {}'})}"
        # A connection problem here is reported by the real request that follows.
        with contextlib.suppress(OSError, http.client.HTTPException):
            self._http.request(method, url, endpoint=endpoint, authenticate=False)

    def _dataset(self, graphs: Sequence[str] | None) -> list[str]:
        """The graphs a query sees: the live ones by default (an empty list would mean the
        server's own default, which on Virtuoso is every graph, staging graphs included)."""
        if graphs is None:
            return self.graphs() or [EMPTY_GRAPH]
        for g in graphs:
            nt_iri(g)
        return list(graphs)

    def _results(self, response: _Response) -> dict:
        data = self._json(response, self.url)
        max_rows = response.headers.get("X-SPARQL-MaxRows")
        if max_rows:
            raise RemoteStoreError(
                f"{_mask_url(self.url)} cut the answer short at {max_rows} rows (its "
                "ResultSetMaxRows); raise it in virtuoso.ini, or narrow the query"
            )
        return data

    # -- reading ----------------------------------------------------------------------------
    def _system_graph(self, iri: str) -> bool:
        return iri.startswith(STAGING_BASE) or (
            self._dialect == "virtuoso" and iri.startswith(VIRTUOSO_SYSTEM_GRAPHS)
        )

    def _all_graphs(self) -> list[str]:
        # The sub-SELECT form lets Virtuoso answer from its graph index: 0.03 s instead of
        # 10 s for the plain DISTINCT at 2M quads (same answer everywhere).
        response = self._sparql(
            "SELECT ?g WHERE { { SELECT DISTINCT ?g WHERE { GRAPH ?g { ?s ?p ?o } } } }"
        )
        self._check_status(response, self.url, "query")
        rows = self._results(response)["results"]["bindings"]
        return [r["g"]["value"] for r in rows if r.get("g", {}).get("type") == "uri"]

    def graphs(self) -> list[str]:
        return sorted(g for g in self._all_graphs() if not self._system_graph(g))

    def has_graph(self, graph: str) -> bool:
        return self.ask(f"ASK {{ GRAPH {nt_iri(graph)} {{ ?s ?p ?o }} }}", graphs=[])

    def triple_count(self, graph: str | None = None) -> int:
        if graph is not None:
            nt_iri(graph)
            return self._count(graph)
        return sum(self._count(g) for g in self.graphs())

    def _count(self, graph: str) -> int:
        rows = self.select(
            f"SELECT (COUNT(*) AS ?n) WHERE {{ GRAPH {nt_iri(graph)} {{ ?s ?p ?o }} }}",
            graphs=[],
            native=True,
        )
        return int(rows[0]["n"].value)

    def _run(
        self, query: str, bindings: Bindings | None, graphs: Sequence[str] | None, accept: str
    ):
        text = bind_parameters(query, bindings or {})
        response = self._sparql(text, graphs=self._dataset(graphs), accept=accept)
        self._check_status(response, self.url, "query")
        return response

    def select(
        self,
        query: str,
        *,
        bindings: Bindings | None = None,
        graphs: Sequence[str] | None = None,
        native: bool = False,
    ) -> list[Row]:
        data = self._results(self._run(query, bindings, graphs, "application/sparql-results+json"))
        if "results" not in data:
            raise StoreError("select() needs a SELECT query; use ask() or construct()")
        names = data.get("head", {}).get("vars", [])
        blanks: dict[str, ox.BlankNode] = {}
        rows = []
        for binding in data["results"]["bindings"]:
            row = {n: _ox_term(binding.get(n), blanks) for n in names}
            rows.append(row if native else {n: to_rdflib(t) for n, t in row.items()})
        return rows

    def ask(
        self, query: str, *, bindings: Bindings | None = None, graphs: Sequence[str] | None = None
    ) -> bool:
        data = self._results(self._run(query, bindings, graphs, "application/sparql-results+json"))
        if "boolean" not in data:
            raise StoreError("ask() needs an ASK query")
        return bool(data["boolean"])

    def construct(
        self, query: str, *, bindings: Bindings | None = None, graphs: Sequence[str] | None = None
    ) -> Graph:
        accept = "application/n-triples, text/plain;q=0.9, text/turtle;q=0.8"
        response = self._run(query, bindings, graphs, accept)
        return self._parse_rdf(response, self.url)

    def _parse_rdf(self, response: _Response, url: str) -> Graph:
        fmt = _RDF_CONTENT.get(response.content_type)
        if fmt is None:
            if "json" in response.content_type:
                raise StoreError("construct() needs a CONSTRUCT or DESCRIBE query")
            raise BadResponseError(
                f"{_mask_url(url)} answered with {response.content_type or 'no content type'}"
                f", not RDF: {response.text(200)}"
            )
        if response.headers.get("X-SPARQL-MaxRows"):
            raise RemoteStoreError(
                f"{_mask_url(url)} cut the answer short at "
                f"{response.headers['X-SPARQL-MaxRows']} triples (ResultSetMaxRows)"
            )
        try:
            return Graph().parse(data=response.body, format=fmt)
        except Exception as exc:  # rdflib's parsers raise many types
            raise BadResponseError(f"{_mask_url(url)} sent unparsable RDF: {exc}") from None

    def to_rdflib(self, graph: str) -> Graph:
        target = nt_iri(graph)
        return self.construct(
            f"CONSTRUCT {{ ?s ?p ?o }} WHERE {{ GRAPH {target} {{ ?s ?p ?o }} }}", graphs=[]
        )

    # -- writing ----------------------------------------------------------------------------
    def update(self, update: str, *, bindings: Bindings | None = None) -> None:
        text = bind_parameters(update, bindings or {})
        response = self._sparql(text, update=True, accept="*/*")
        self._check_status(response, self.update_url, "update")

    def drop_graph(self, graph: str) -> None:
        self.update(f"DROP SILENT GRAPH {nt_iri(graph)}")

    def staging_graphs(self) -> list[str]:
        """Staging graphs on the server (uploads in progress, or left by killed clients)."""
        return sorted(g for g in self._all_graphs() if g.startswith(STAGING_BASE))

    def drop_stale_staging(self, older_than_s: float | None = None) -> list[str]:
        """Drop staging graphs older than ``older_than_s`` (default ``stale_staging_s``)."""
        limit = self.config.stale_staging_s if older_than_s is None else older_than_s
        now_ns = time.time_ns()
        dropped = []
        for g in self.staging_graphs():
            stamp = g[len(STAGING_BASE) :].split("-", 1)[0]
            if stamp.isdigit() and (now_ns - int(stamp)) / 1e9 >= limit:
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
        target = nt_iri(graph)
        self._refuse_staging_name(graph)
        self._probe()
        if refuse_existing:
            self._refuse_existing(graph, where=f" on {self.url}")
        name = self._source_name(source, source_name)
        self.drop_stale_staging()
        staging = f"{STAGING_BASE}{time.time_ns()}-{uuid.uuid4().hex}"
        switched = False
        started = time.perf_counter()
        try:
            self._upload_all(
                staging, _ntriples_chunks(source, format, name, self.config.chunk_bytes), name
            )
            count = self._count(staging)
            uploaded = time.perf_counter()
            try:
                if count:
                    prefix = "DEFINE sql:log-enable 1 " if self._dialect == "virtuoso" else ""
                    self.update(f"{prefix}MOVE SILENT GRAPH <{staging}> TO {target}")
                else:
                    self.update(f"DROP SILENT GRAPH {target}")
            except (StoreUnreachableError, StoreTimeoutError) as exc:
                raise type(exc)(
                    f"{exc}. The connection failed during the final switch: {graph} now holds "
                    "either the old or the new triples (the switch is one transaction); export "
                    "again to be sure it is the new one"
                ) from None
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

    def _upload_all(self, staging: str, chunks: Iterator[_Chunk], name: str) -> None:
        """Upload every chunk: up to ``upload_connections`` at once (each on its own
        connection), each checked first; a chunk with blank nodes is sent alone, after the
        others (its labels mean the same nodes only within one document, so it is never split
        and never retried on a new connection)."""
        from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

        width = max(1, self.config.upload_connections)

        def send(chunk: _Chunk) -> None:
            if self.config.validate:
                _check_ntriples(chunk, name)
            self._upload(staging, chunk, name)

        pending: set = set()
        last: list[_Chunk] = []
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

    def _upload(self, staging: str, chunk: _Chunk, name: str) -> None:
        if self.gsp_url is None:
            self._insert_data(staging, chunk, name)
            return
        separator = "&" if "?" in self.gsp_url else "?"
        url = f"{self.gsp_url}{separator}graph={urllib.parse.quote(staging, safe='')}"
        if self._auth.has_credentials and not self._gsp_primed:
            # Learn the digest challenge with a small GET, so the first chunk is sent once.
            self._refresh_challenge(self.gsp_url, "GET", url)
            self._gsp_primed = True
        response = self._call(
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

    def _insert_data(self, staging: str, chunk: _Chunk, name: str) -> None:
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

    def _raise_upload_error(self, response: _Response, chunk: _Chunk, name: str) -> None:
        message = response.text()
        if (
            response.status in (400, 500)
            and _SYNTAX.search(message)
            and not _PERMISSION.search(message)
        ):
            where = f"lines {chunk.first_line}-{chunk.first_line + chunk.lines - 1}"
            match = re.search(r"line (\d+)", message)
            if match:
                n = int(match.group(1))
                numbers = chunk.line_numbers
                if numbers is not None and 0 < n <= len(numbers):
                    where = f"line {numbers[n - 1]}"
                elif numbers is None and 0 < n <= chunk.lines:
                    where = f"line {chunk.first_line + n - 1}"
            raise RdfSyntaxError(
                f"{name}: {where}: the server rejected the data: {message}; "
                "the old graph is unchanged"
            )
        self._check_status(response, self.gsp_url, "upload")
        raise RemoteStoreError(f"{_mask_url(self.gsp_url)}: upload failed: {message}")

    def close(self) -> None:
        self._http.close()


# -- terms and chunks -----------------------------------------------------------------------
def _ox_term(value: dict | None, blanks: dict[str, ox.BlankNode]):
    """A SPARQL JSON result term as a pyoxigraph term.

    Virtuoso writes booleans as ``1``/``0`` (valid xsd:boolean lexical forms); they are
    canonicalised to ``true``/``false``, the form the embedded store returns.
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


def _wrapper_body(exc: Exception) -> bytes:
    """The server's answer inside a SPARQLWrapper exception (it keeps only its repr)."""
    import ast

    text = str(exc)
    marker = "Response:\n"
    if marker not in text:
        return b""
    try:
        body = ast.literal_eval(text.split(marker, 1)[1])
    except (ValueError, SyntaxError):
        return text.split(marker, 1)[1].encode()
    return body if isinstance(body, bytes) else str(body).encode()


def _check_ntriples(chunk: _Chunk, name: str) -> None:
    """Raise ``RdfSyntaxError`` naming the source line of the first malformed triple."""
    try:
        collections.deque(ox.parse(chunk.body, format=ox.RdfFormat.N_TRIPLES), maxlen=0)
    except SyntaxError as exc:
        message = str(exc)
        match = re.search(r"line (\d+)", message)
        where = f"lines {chunk.first_line}-{chunk.first_line + chunk.lines - 1}"
        if match:
            n = int(match.group(1))
            if chunk.line_numbers is not None and 0 < n <= len(chunk.line_numbers):
                where = f"line {chunk.line_numbers[n - 1]}"
            elif chunk.line_numbers is None:
                where = f"line {chunk.first_line + n - 1}"
        raise RdfSyntaxError(f"{name}: {where}: {message}; the old graph is unchanged") from None


def _source_bytes(source: RdfSource, name: str) -> Iterator[bytes]:
    if isinstance(source, Path):
        try:
            with source.open("rb") as f:
                while block := f.read(1 << 24):
                    yield block
        except OSError as exc:
            raise StoreError(f"{name}: cannot read: {exc}; nothing was loaded") from None
    elif isinstance(source, str):
        yield source.encode()
    elif isinstance(source, bytes):
        yield source
    else:
        yield from source


def _ntriples_chunks(
    source: RdfSource, format: RdfFormat, name: str, chunk_bytes: int
) -> Iterator[_Chunk]:
    """Split the source into N-Triples documents of about ``chunk_bytes`` bytes, whole lines.

    Turtle and RDF/XML are parsed (and checked) by pyoxigraph and rewritten as N-Triples first.
    Lines holding a blank node (``_:``) are collected into one last document, since a blank
    node label only means the same node within one document. Text without blank nodes is cut
    at newlines without splitting it into lines (the fast path).
    """
    if format is not RdfFormat.N_TRIPLES:
        data = b"".join(_source_bytes(source, name))
        try:
            quads = ox.parse(data, format=_OX_FORMAT[format])
            data = ox.serialize(quads, format=ox.RdfFormat.N_TRIPLES) or b""
        except SyntaxError as exc:
            raise RdfSyntaxError(f"{name}: {exc}; nothing was loaded") from None
        source = [data]
    pending: list[bytes] = []  # whole lines, newline-terminated pieces
    pending_size = 0
    pending_lines = 0
    pending_first = 1
    blank: list[bytes] = []
    blank_numbers: list[int] = []
    number = 0  # lines read so far
    carry = b""

    def flush() -> _Chunk:
        nonlocal pending, pending_size, pending_lines, pending_first
        chunk = _Chunk(b"".join(pending), pending_lines, pending_first)
        pending_first += pending_lines
        pending, pending_size, pending_lines = [], 0, 0
        return chunk

    for block in _source_bytes(source, name):
        block = carry + block if carry else block
        cut = block.rfind(b"\n") + 1
        carry = block[cut:]
        whole = block[:cut] if cut < len(block) else block
        if whole.find(b"_:") >= 0:
            # Slow path, only where blank nodes occur: take their lines out.
            lines = whole.split(b"\n")[:-1]
            kept = []
            for i, line in enumerate(lines, start=number + 1):
                if b"_:" in line:
                    blank.append(line)
                    blank_numbers.append(i)
                else:
                    kept.append(line + b"\n")
            number += len(lines)
            whole = b"".join(kept)
        else:
            number += whole.count(b"\n")
        # Cut the blank-node-free text into documents of about chunk_bytes, at newlines.
        offset = 0
        while offset < len(whole):
            end = offset + chunk_bytes - pending_size
            if end < len(whole):
                nl = whole.rfind(b"\n", offset, end)
                end = nl + 1 if nl >= 0 else whole.find(b"\n", end) + 1
            else:
                end = len(whole)
            piece = whole[offset:end] if (offset, end) != (0, len(whole)) else whole
            pending.append(piece)
            pending_size += len(piece)
            pending_lines += piece.count(b"\n")
            offset = end
            if pending_size >= chunk_bytes or offset < len(whole):
                yield flush()
    if carry.strip():
        number += 1
        if b"_:" in carry:
            blank.append(carry)
            blank_numbers.append(number)
        else:
            pending.append(carry + b"\n")
            pending_lines += 1
    if pending:
        yield flush()
    if blank:
        yield _Chunk(b"\n".join(blank) + b"\n", len(blank), blank_numbers[0], True, blank_numbers)


def open_remote(url: str, **overrides: object) -> SparqlStore:
    """Open the endpoint at ``url`` with its configuration, and optional overrides."""
    config = load_config(url)
    return SparqlStore(replace(config, **overrides) if overrides else config)
