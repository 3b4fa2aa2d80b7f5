"""Small, fast N-Triples writing helpers shared by the graph writers.

The writers build N-Triples text directly (one f-string per triple group) and stream it in
chunks into ``TripleStore.replace_graph``: far faster than building rdflib or pyoxigraph term
objects triple by triple. IRIs that come from data are validated with ``kg.rdf.terms.nt_iri``;
literals are escaped here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator

from kg.base.vocab import TIME_BUCKET_S

__all__ = [
    "CHUNK_LINES",
    "COMMENT",
    "LABEL",
    "PROV_ACTIVITY",
    "PROV_GENERATED_BY",
    "PROV_USED",
    "RDF_TYPE",
    "XSD",
    "chunked",
    "double",
    "integer",
    "ref",
    "string",
    "time_buckets",
]

XSD = "http://www.w3.org/2001/XMLSchema#"
RDF_TYPE = "<http://www.w3.org/1999/02/22-rdf-syntax-ns#type>"
LABEL = "<http://www.w3.org/2000/01/rdf-schema#label>"
COMMENT = "<http://www.w3.org/2000/01/rdf-schema#comment>"
PROV_ACTIVITY = "<http://www.w3.org/ns/prov#Activity>"
PROV_GENERATED_BY = "<http://www.w3.org/ns/prov#wasGeneratedBy>"
PROV_USED = "<http://www.w3.org/ns/prov#used>"

#: Lines per chunk handed to the store: large enough to amortise, small enough to stream.
CHUNK_LINES = 50_000


def ref(term: object) -> str:
    """A trusted IRI (an ontology term) in angle brackets."""
    return f"<{term}>"


def double(value: float) -> str:
    return f'"{float(value)!r}"^^<{XSD}double>'


def integer(value: int) -> str:
    return f'"{int(value)}"^^<{XSD}integer>'


def string(value: str) -> str:
    escaped = (
        value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\r", "\\r")
    )
    return f'"{escaped}"'


def time_buckets(begin_s: float, end_s: float) -> tuple[int, int]:
    """First and last ``qs:timeBucket`` index overlapped by ``[begin_s, end_s)``.

    ``t`` in ``[begin, end)`` implies ``floor(t / W)`` in ``[floor(begin / W), ceil(end / W) - 1]``.
    """
    first = math.floor(begin_s / TIME_BUCKET_S)
    return first, max(first, math.ceil(end_s / TIME_BUCKET_S) - 1)


def chunked(parts: Iterable[Iterable[str]]) -> Iterator[bytes]:
    """Join the lines of every part into N-Triples byte chunks of about ``CHUNK_LINES`` lines."""
    buffer: list[str] = []
    for part in parts:
        for line in part:
            buffer.append(line)
            if len(buffer) >= CHUNK_LINES:
                yield ("\n".join(buffer) + "\n").encode()
                buffer.clear()
    if buffer:
        yield ("\n".join(buffer) + "\n").encode()
