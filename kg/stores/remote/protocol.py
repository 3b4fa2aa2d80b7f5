"""SPARQL 1.1 Protocol requests (queries and updates) through SPARQLWrapper.

Every request is a POST whose ``Accept`` header decides the result format; the dataset is
given as ``default-graph-uri`` / ``named-graph-uri`` parameters. SPARQLWrapper's exceptions
and urllib's errors become the remote store's ``StoreError``s (``errors.check_status``).
"""

from __future__ import annotations

import ast
import http.client
import socket
import urllib.error
import urllib.parse
from collections.abc import Sequence

from kg.stores.remote.config import default_config_path, mask_url
from kg.stores.remote.errors import (
    RemoteStoreError,
    StoreTimeoutError,
    StoreUnreachableError,
    credentials_refused,
)
from kg.stores.remote.response import Response
from kg.stores.remote.transport import HttpClient

__all__ = ["sparql_request"]

#: HTTP status of each SPARQLWrapper exception (it keeps no status of its own).
_STATUS = {
    "QueryBadFormed": 400,
    "Unauthorized": 401,
    "EndPointNotFound": 404,
    "URITooLong": 414,
    "EndPointInternalError": 500,
}


def _wrapper(endpoint: str, text: str, *, update: bool, graphs: Sequence[str], timeout_s: float):
    from SPARQLWrapper import POST, SPARQLWrapper

    wrapper = SPARQLWrapper(endpoint, updateEndpoint=endpoint)
    wrapper.setMethod(POST)
    wrapper.setOnlyConneg(True)  # no format=… parameters: the Accept header decides
    wrapper.setTimeout(int(max(1, round(timeout_s))))
    wrapper.setQuery(text)
    if update:
        wrapper.queryType = "INSERT"  # any update form: SPARQLWrapper then POSTs update=
    for g in graphs:
        wrapper.addDefaultGraph(g)
        wrapper.addNamedGraph(g)
    return wrapper


def _wrapper_body(exc: Exception) -> bytes:
    """The server's answer inside a SPARQLWrapper exception (it keeps only its repr)."""
    text = str(exc)
    marker = "Response:\n"
    if marker not in text:
        return b""
    try:
        body = ast.literal_eval(text.split(marker, 1)[1])
    except (ValueError, SyntaxError):
        return text.split(marker, 1)[1].encode()
    return body if isinstance(body, bytes) else str(body).encode()


def _timeout(endpoint: str, what: str, timeout_s: float) -> StoreTimeoutError:
    return StoreTimeoutError(
        f"{mask_url(endpoint)}: no answer within {timeout_s:g} s "
        f"({what}); raise timeout_s in {default_config_path()} or try later"
    )


def sparql_request(
    client: HttpClient,
    endpoint: str,
    text: str,
    *,
    update: bool,
    graphs: Sequence[str],
    accept: str,
) -> Response:
    """Run a query (or, with ``update``, an update) at ``endpoint``; return the raw answer.

    ``client`` lends its authentication (a 401 is answered once, with a fresh challenge) and
    its timeout; an answer of HTTP 300 or more raises the ``StoreError`` it means.
    """
    from SPARQLWrapper.SPARQLExceptions import SPARQLWrapperException

    auth = client.auth
    timeout_s = client.config.timeout_s
    what = "update" if update else "query"
    parts = urllib.parse.urlsplit(endpoint)
    target = (parts.path or "/") + (f"?{parts.query}" if parts.query else "")
    for attempt in (0, 1):
        wrapper = _wrapper(endpoint, text, update=update, graphs=graphs, timeout_s=timeout_s)
        wrapper.addCustomHttpHeader("Accept", accept)
        authorization = auth.header(endpoint, "POST", target)
        if authorization:
            wrapper.addCustomHttpHeader("Authorization", authorization)
        try:
            result = wrapper.query()
            raw = result.response
            return Response(raw.status, raw.reason, raw.headers, raw.read())
        except SPARQLWrapperException as exc:
            body = _wrapper_body(exc)
            status = _STATUS.get(type(exc).__name__, 500)
            if status == 401 and attempt == 0 and auth.has_credentials:
                client.refresh_challenge(endpoint)
                continue
            response = Response(status, type(exc).__name__, http.client.HTTPMessage(), body)
            client.check(response, endpoint, what)
            raise RemoteStoreError(f"{mask_url(endpoint)}: {what} failed") from None
        except urllib.error.HTTPError as exc:
            response = Response(exc.code, str(exc.reason), exc.headers, exc.read())
            if exc.code == 401 and attempt == 0 and auth.has_credentials:
                auth.learn(endpoint, exc.headers.get("WWW-Authenticate"))
                continue
            client.check(response, endpoint, what)
            raise RemoteStoreError(f"{mask_url(endpoint)}: {what} failed") from None
        except urllib.error.URLError as exc:
            reason = exc.reason
            if isinstance(reason, (TimeoutError, socket.timeout)):
                raise _timeout(endpoint, what, timeout_s) from None
            raise StoreUnreachableError(
                f"cannot reach {mask_url(endpoint)} ({what}): {reason}; is the server "
                "running and the URL right?"
            ) from None
        except TimeoutError:
            raise _timeout(endpoint, what, timeout_s) from None
        except (OSError, http.client.HTTPException) as exc:
            raise StoreUnreachableError(
                f"connection to {mask_url(endpoint)} failed during the {what}: "
                f"{type(exc).__name__}: {exc}"
            ) from None
    raise credentials_refused(endpoint, what)
