"""Benchmark of the remote store: upload to Virtuoso, and the paper's queries on both stores.

In one run:

- starts a throw-away Virtuoso on loopback (``tests/virtuoso.py``; or use ``--url`` with
  ``SCENEKG_SPARQL_USER`` / ``SCENEKG_SPARQL_PASSWORD`` for a running server);
- generates a ~1-million-triple episode with the project's writers (the sticky random fluents
  of ``bench/store_bench.py``, written by ``EpisodeWriter`` / ``FactsWriter``);
- loads it, with the ontology and the two demo episodes, into the embedded store and into
  Virtuoso through ``SparqlStore.replace_graph`` (GSP upload in N-Triples chunks to a staging
  graph, then the atomic ``MOVE``), and reports the upload rate, the switch time and the
  end-to-end rate (triples/s);
- runs every query of ``queries/*.rq`` on both stores (median of ``--repeat`` runs, results
  fully read), with arguments from the demo episodes and the bench episode.

Usage: ``python bench/remote_bench.py [--triples 1000000] [--repeat 5] [--url URL]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "bench"), str(ROOT / "tests")]

from store_bench import TRIPLES_PER_FLUENT, synthetic_fluents  # noqa: E402

from kg.base.vocab import episode_graph  # noqa: E402
from kg.demo import run_demo  # noqa: E402
from kg.rdf.episode import EpisodeWriter  # noqa: E402
from kg.rdf.facts import FactsWriter  # noqa: E402
from kg.stores.embedded import OxigraphStore  # noqa: E402
from kg.stores.query_files import list_queries, run_query  # noqa: E402
from kg.stores.remote import RemoteConfig, SparqlStore, load_config  # noqa: E402

#: Virtuoso's page cache for the bench: 170,000 pages of 8 KiB ≈ 1.3 GiB.
BENCH_BUFFERS = 170_000
UPLOAD_TARGET = 100_000  # triples/s, loopback (issue #7)


def median_ms(fn, repeat: int) -> tuple[float, int]:
    rows = fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000)
    return statistics.median(times), len(rows) if isinstance(rows, list) else int(rows)


def arguments(result, bench_entity: str) -> dict[str, dict[str, str]]:
    """Arguments for the parameterised queries, from the demo episodes and the bench."""
    k, n = result.kitchen, result.navigation

    def iri(episode, name: str) -> str:
        return episode.writer.entity_iri(episode.trace.index(name))[1:-1]

    reach = sorted({r["interaction"].value for r in result.answers["interactions"]})[0]
    return {
        "contact_intervals": {
            "subject": iri(k, "person_1/right_hand"),
            "object": iri(k, "bread_1"),
        },
        "fluents_of": {"entity": bench_entity},
        "holds_at": {"t": "600"},
        "may_enter": {"structure": iri(n, "corridor2"), "t": "6.0"},
        "person_object_history": {"person": iri(k, "person_1")},
        "why": {"occurrence": reach},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--triples", type=int, default=1_000_000)
    parser.add_argument("--entities", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--url", help="A running endpoint instead of a throw-away Virtuoso.")
    args = parser.parse_args()

    server = None
    if args.url:
        config = load_config(args.url)
    else:
        from virtuoso import DBA_PASSWORD, DBA_USER, start_virtuoso

        server = start_virtuoso(buffers=BENCH_BUFFERS)
        config = RemoteConfig(server.auth_url, user=DBA_USER, password=DBA_PASSWORD)
    try:
        run(args, SparqlStore(config), server)
    finally:
        if server is not None:
            server.stop()


def run(args, remote: SparqlStore, server) -> None:
    info, fluents = synthetic_fluents(
        int(args.triples / TRIPLES_PER_FLUENT), args.entities, 30 * 3600, args.seed
    )
    writer = EpisodeWriter(info)
    t0 = time.perf_counter()
    chunks = list(
        writer.ntriples(
            FactsWriter(writer, roles={}).lines(fluents, derivation="bench", comment="synthetic")
        )
    )
    generate_s = time.perf_counter() - t0
    graph = episode_graph("bench")

    embedded = OxigraphStore()
    result = run_demo(embedded)
    t0 = time.perf_counter()
    n_local = embedded.replace_graph(graph, chunks)
    local_s = time.perf_counter() - t0

    for g in embedded.graphs():  # the demo episodes and the ontology
        if g != graph:
            remote.replace_graph(g, embedded.to_rdflib(g).serialize(format="nt").encode())
    remote.drop_graph(graph)
    t0 = time.perf_counter()
    n_first = remote.replace_graph(graph, chunks)
    first_s = time.perf_counter() - t0
    first = remote.last_replace
    t0 = time.perf_counter()
    n_again = remote.replace_graph(graph, chunks)  # replacing an existing graph of the same size
    again_s = time.perf_counter() - t0
    again = remote.last_replace
    # the `scenekg export` path: data serialised by Oxigraph, not re-parsed by the client
    trusted = SparqlStore(replace(remote.config, validate=False))
    trusted.drop_graph(graph)
    t0 = time.perf_counter()
    n_trusted = trusted.replace_graph(graph, chunks)
    trusted_s = time.perf_counter() - t0
    trusted_timing = trusted.last_replace
    assert n_first == n_again == n_trusted == n_local, (n_first, n_again, n_trusted, n_local)

    where = remote.url if server is None else f"Virtuoso (pid {server.pid}) at {remote.url}"
    print(
        f"remote store benchmark: {n_local:,} triples in the bench episode; {os.cpu_count()} "
        f"cores; {where}"
    )
    print(f"  generate N-Triples         : {generate_s:6.2f} s")
    print(
        f"  embedded load + switch     : {local_s:6.2f} s  ({n_local / local_s:>9,.0f} triples/s)"
    )
    for label, total, timing in (
        ("new graph, chunks re-parsed by the client", first_s, first),
        ("replace existing graph, re-parsed", again_s, again),
        ("new graph, as `scenekg export` sends it (no re-parse)", trusted_s, trusted_timing),
    ):
        print(f"  Virtuoso, {label}:")
        print(
            f"    GSP upload to staging    : {timing.upload_s:6.2f} s  "
            f"({timing.triples / timing.upload_s:>9,.0f} triples/s)   target >= "
            f"{UPLOAD_TARGET:,}"
        )
        print(f"    atomic switch (MOVE)     : {timing.switch_s:6.2f} s")
        print(
            f"    end to end               : {total:6.2f} s  "
            f"({timing.triples / total:>9,.0f} triples/s)"
        )
    entity = writer.entity_iri(3)[1:-1]
    values = arguments(result, entity)
    print(f"  query latency, median of {args.repeat} (ms; rows), embedded vs Virtuoso:")
    for q in list_queries():
        params = values.get(q.name, {}) if q.parameters else {}
        local_ms, local_rows = median_ms(
            lambda q=q, p=params: run_query(embedded, q, p, native=True), args.repeat
        )
        remote_ms, remote_rows = median_ms(
            lambda q=q, p=params: run_query(remote, q, p, native=True), args.repeat
        )
        print(
            f"    {q.name:<22}: {local_ms:8.1f} ms {local_rows:>6}   {remote_ms:8.1f} ms "
            f"{remote_rows:>6}"
        )


if __name__ == "__main__":
    main()
