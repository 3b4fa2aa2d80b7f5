"""The remote store's errors, and the mapping of a failed HTTP answer to one of them.

Every error is a ``StoreError`` whose message names the endpoint (userinfo masked), says what
failed and what to do; it never holds the user or the password.
"""

from __future__ import annotations

import re

from kg.stores.base import QuerySyntaxError, StoreError
from kg.stores.remote.config import PASSWORD_ENV, USER_ENV, default_config_path, mask_url
from kg.stores.remote.response import Response
from kg.stores.remote.virtuoso import AFTER_IMAGE

__all__ = [
    "PERMISSION",
    "SYNTAX",
    "BadResponseError",
    "EndpointNotFoundError",
    "RemoteStoreError",
    "StoreAuthError",
    "StoreRejectedError",
    "StoreTimeoutError",
    "StoreUnreachableError",
    "check_status",
    "credentials_refused",
]

#: What Virtuoso (and others) answer when the user may not write.
PERMISSION = re.compile(r"SR186|SQ110|SR159|permission|not allowed|forbidden|read.?only", re.I)
#: What servers answer for a query, update or data that does not parse.
SYNTAX = re.compile(r"syntax error|SP029|SP030|parse error|RDFXX|TURTLE RDF loader", re.I)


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


def credentials_refused(url: str, what: str) -> StoreAuthError:
    """The error for credentials the server refused (HTTP 401 although we sent them)."""
    return StoreAuthError(
        f"{mask_url(url)} refused the credentials ({what}, HTTP 401): check the user and "
        f"password ({USER_ENV} / {PASSWORD_ENV} or {default_config_path()})"
    )


def check_status(response: Response, url: str, what: str, *, has_credentials: bool) -> None:
    """Raise the error an answer of HTTP 300 or more means; ``what`` names the operation."""
    if response.status < 300:
        return
    where = mask_url(url)
    message = response.text()
    if response.status == 401:
        if not has_credentials:
            raise StoreAuthError(
                f"{where} needs credentials ({what}, HTTP 401): set {USER_ENV} and "
                f"{PASSWORD_ENV}, or user/password for this URL in {default_config_path()}"
            )
        raise credentials_refused(url, what)
    if response.status == 404:
        raise EndpointNotFoundError(
            f"no endpoint at {where} ({what}, HTTP 404): check the URL's path "
            "(Virtuoso: /sparql for reading, /sparql-auth for writing)"
        )
    if AFTER_IMAGE.search(message):
        raise StoreRejectedError(
            f"{where} aborted the transaction ({what}): its log limit is too small for one "
            "atomic switch of this graph; raise TransactionAfterImageLimit in virtuoso.ini. "
            f"The old graph is unchanged. Server: {message}"
        )
    if response.status == 403 or PERMISSION.search(message):
        raise StoreRejectedError(
            f"{where} refused the {what} (HTTP {response.status}): the account may not do "
            "this; use an endpoint and credentials with write rights (Virtuoso: "
            f"/sparql-auth with a SPARQL_UPDATE user). Server: {message}"
        )
    if response.status == 400 or (SYNTAX.search(message) and response.status < 600):
        raise QuerySyntaxError(f"{where} rejected the {what} (HTTP {response.status}): {message}")
    raise RemoteStoreError(
        f"{where} failed the {what} (HTTP {response.status} {response.reason}): {message}"
    )
