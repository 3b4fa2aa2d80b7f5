"""HTTP authentication: the ``Authorization`` header of each request (basic, or digest).

Digest follows RFC 7616 with MD5 (and MD5-sess) and ``qop=auth``; the password never leaves
the process, only its MD5 response does.
"""

from __future__ import annotations

import base64
import hashlib
import re
import threading
import uuid

__all__ = ["Authenticator"]


class Authenticator:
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
        return f"Authenticator(scheme={self.scheme!r}, credentials={'***' if self._user else None})"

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
