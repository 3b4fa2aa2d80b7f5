"""One HTTP answer as the remote store keeps it: status, headers and the whole body."""

from __future__ import annotations

import http.client
import re
from dataclasses import dataclass

__all__ = ["Response"]


@dataclass
class Response:
    """An answer read to its end (the connection is free for the next request)."""

    status: int
    reason: str
    headers: http.client.HTTPMessage
    body: bytes

    @property
    def content_type(self) -> str:
        """The media type, lower case, without parameters (``""`` when there is none)."""
        return (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()

    def text(self, limit: int = 400) -> str:
        """The start of the body as text, tags stripped (for error messages)."""
        text = self.body[: limit * 4].decode("utf-8", errors="replace")
        if "html" in self.content_type or text.lstrip().startswith("<"):
            text = re.sub(r"<[^>]+>", " ", text)
        text = re.sub(r"\s+", " ", text).strip()
        return text[:limit] or f"HTTP {self.status} {self.reason}"
