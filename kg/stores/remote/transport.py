"""The HTTP transport: keep-alive connections, authentication, retries with back-off.

``HttpClient.request`` sends one request and answers a 401 challenge; ``HttpClient.call`` adds
the retries of transient failures (refused or reset connections, timeouts, HTTP 502/503/504)
and turns socket errors into ``StoreError``s that name the URL, never the credentials.
"""

from __future__ import annotations

import contextlib
import http.client
import socket
import threading
import time
import urllib.parse
from collections.abc import Mapping

from kg.stores.remote.auth import Authenticator
from kg.stores.remote.config import RemoteConfig, default_config_path, mask_url
from kg.stores.remote.errors import StoreTimeoutError, StoreUnreachableError, check_status
from kg.stores.remote.response import Response

__all__ = ["HttpClient", "probe_url"]


def probe_url(endpoint: str) -> str:
    """The smallest query of an endpoint, as a GET URL (``ASK {}``).

    >>> probe_url("http://127.0.0.1:8890/sparql")
    'http://127.0.0.1:8890/sparql?query=ASK+%7B%7D'
    """
    return f"{endpoint}?{urllib.parse.urlencode({'query': 'ASK {}'})}"


class HttpClient:
    """Keep-alive HTTP(S) connections with digest/basic authentication and a timeout."""

    def __init__(self, auth: Authenticator, config: RemoteConfig) -> None:
        self.auth = auth
        self.config = config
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
            conn = cls(parts.hostname, parts.port, timeout=self.config.timeout_s)
            self._connections[key] = conn
        return conn

    def close(self) -> None:
        """Close every connection (a later request opens a new one)."""
        for conn in self._connections.values():
            conn.close()
        self._connections.clear()

    def check(self, response: Response, url: str, what: str) -> None:
        """Raise the ``StoreError`` a failed answer means (``errors.check_status``)."""
        check_status(response, url, what, has_credentials=self.auth.has_credentials)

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
    ) -> Response:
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

    def _send(self, method, parts, target, endpoint, body, headers, fresh) -> Response:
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
        return Response(raw.status, raw.reason, raw.headers, data)

    def refresh_challenge(self, endpoint: str, method: str = "GET", url: str | None = None) -> None:
        """Fetch a fresh authentication challenge for ``endpoint`` with a small request."""
        if url is None:
            url = probe_url(endpoint)
        # A connection problem here is reported by the real request that follows.
        with contextlib.suppress(OSError, http.client.HTTPException):
            self.request(method, url, endpoint=endpoint, authenticate=False)

    def call(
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
    ) -> Response:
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
                response = self.request(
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
                        f"{mask_url(url)}: no answer within {self.config.timeout_s:g} s ({what}); "
                        "the server is overloaded or the request too large: raise timeout_s in "
                        f"{default_config_path()} or try again later"
                    ) from None
            except ConnectionRefusedError:
                if last:
                    raise StoreUnreachableError(
                        f"cannot connect to {mask_url(url)} ({what}): connection refused; is the "
                        "SPARQL server running, and are host and port right?"
                    ) from None
            except (socket.gaierror, UnicodeError):
                raise StoreUnreachableError(
                    f"cannot connect to {mask_url(url)} ({what}): unknown host; check the URL"
                ) from None
            except (OSError, http.client.HTTPException) as exc:
                if last or not idempotent:
                    raise StoreUnreachableError(
                        f"connection to {mask_url(url)} failed during {what}: "
                        f"{type(exc).__name__}: {exc}; nothing was switched in, try again"
                    ) from None
            else:
                if response.status not in (502, 503, 504) or last:
                    return response
            time.sleep(min(self.config.backoff_s * 2**attempt, self.config.max_backoff_s))
        raise AssertionError("unreachable")  # the loop returns or raises
