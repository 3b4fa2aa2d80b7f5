"""N-Triples upload documents: the source cut into whole-line chunks, checked before sending.

Lines holding a blank node (``_:``) all go into one last chunk, since a blank node label means
one node only within one document; every other chunk can be sent (and re-sent) on its own.
Each chunk remembers which source lines it holds, so an error names the source line.
"""

from __future__ import annotations

import collections
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pyoxigraph as ox

from kg.stores.base import RdfFormat, RdfSource, RdfSyntaxError, StoreError

__all__ = ["Chunk", "check_ntriples", "ntriples_chunks", "source_bytes"]


@dataclass
class Chunk:
    """One N-Triples document of the upload and the source lines it came from."""

    body: bytes
    lines: int
    first_line: int
    has_blank_nodes: bool = False
    line_numbers: list[int] | None = None  # for the blank-node chunk: original line numbers

    def where(self, message: str, *, within: bool = True) -> str:
        """The source line(s) an error ``message`` ("… line N …", N counted in this chunk)
        is about: ``line K``, or the chunk's ``lines A-B`` when N says nothing better.

        ``within=False`` also trusts an N past the chunk's end (pyoxigraph's line for an
        error at the end of the document).
        """
        where = f"lines {self.first_line}-{self.first_line + self.lines - 1}"
        match = re.search(r"line (\d+)", message)
        if match:
            n = int(match.group(1))
            if self.line_numbers is not None:
                if 0 < n <= len(self.line_numbers):
                    where = f"line {self.line_numbers[n - 1]}"
            elif not within or 0 < n <= self.lines:
                where = f"line {self.first_line + n - 1}"
        return where


def check_ntriples(chunk: Chunk, name: str) -> None:
    """Raise ``RdfSyntaxError`` naming the source line of the first malformed triple."""
    try:
        collections.deque(ox.parse(chunk.body, format=ox.RdfFormat.N_TRIPLES), maxlen=0)
    except SyntaxError as exc:
        message = str(exc)
        where = chunk.where(message, within=False)
        raise RdfSyntaxError(f"{name}: {where}: {message}; the old graph is unchanged") from None


def source_bytes(source: RdfSource, name: str) -> Iterator[bytes]:
    """The bytes of a load's source (a file is read in blocks of 16 MiB)."""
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


def ntriples_chunks(
    source: RdfSource, format: RdfFormat, name: str, chunk_bytes: int
) -> Iterator[Chunk]:
    """Split the source into N-Triples documents of about ``chunk_bytes`` bytes, whole lines.

    Turtle and RDF/XML are parsed (and checked) by pyoxigraph and rewritten as N-Triples first.
    Lines holding a blank node (``_:``) are collected into one last document, since a blank
    node label only means the same node within one document. Text without blank nodes is cut
    at newlines without splitting it into lines (the fast path).

    >>> data = b"<urn:a> <urn:p> <urn:b> .\\n_:x <urn:p> <urn:c> .\\n<urn:b> <urn:p> <urn:c> .\\n"
    >>> [(c.lines, c.has_blank_nodes) for c in ntriples_chunks(data, RdfFormat.N_TRIPLES, "d", 30)]
    [(1, False), (1, False), (1, True)]
    """
    if format is not RdfFormat.N_TRIPLES:
        data = b"".join(source_bytes(source, name))
        try:
            quads = ox.parse(data, format=format.oxigraph)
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

    def flush() -> Chunk:
        nonlocal pending, pending_size, pending_lines, pending_first
        chunk = Chunk(b"".join(pending), pending_lines, pending_first)
        pending_first += pending_lines
        pending, pending_size, pending_lines = [], 0, 0
        return chunk

    for block in source_bytes(source, name):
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
        yield Chunk(b"\n".join(blank) + b"\n", len(blank), blank_numbers[0], True, blank_numbers)
