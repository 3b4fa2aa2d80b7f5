"""Benchmark of the embedded store on a synthetic episode graph shaped like ours.

Generates fluent intervals for many pairs over a long episode (the same N-Triples writer the
project uses: fluent nodes typed by relation, subject/object, interval nodes with seconds and
frames), then reports, in one run:

- the bulk-load rate into the embedded store (triples/s, staging graph + atomic switch),
- the peak memory of the process (ru_maxrss),
- median latency of three queries from ``queries/``: a selective lookup of one object's
  fluents (``fluents_of``), a count per relation (``relation_counts``) and "what holds at t"
  (``holds_at``).

Usage: ``python bench/store_bench.py [--triples 1000000] [--seed 1] [--repeat 15]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time

import numpy as np

from kg.base.vocab import ACT, QS, episode_graph
from kg.grounding.facts import MAX_ARGS, NO_ARG, Facts
from kg.grounding.vocabulary import rcc8
from kg.rdf.episode import EpisodeWriter
from kg.rdf.facts import FactsWriter
from kg.stores.embedded import OxigraphStore
from kg.stores.loading import load_ontology
from kg.stores.query_files import find_query, run_query
from perception.trace import Entity, EpisodeInfo

TRIPLES_PER_FLUENT = 11.5  # 5 on the fluent node, 5 on its interval node, ~1.5 time buckets


def synthetic_fluents(
    n_fluents: int, n_entities: int, n_frames: int, seed: int
) -> tuple[EpisodeInfo, Facts]:
    """Sticky random fluents: each pair switches relation every few seconds."""
    rng = np.random.default_rng(seed)
    entities = tuple(
        Entity(f"hand_{i}", str(ACT.RightHand), f"hand {i}")
        if i % 4 == 0
        else Entity(f"object_{i}", str(QS.PhysicalObject), f"object {i}")
        for i in range(n_entities)
    )
    n_pairs = n_entities * 2
    pairs = np.stack(
        [rng.integers(0, n_entities, n_pairs), rng.integers(0, n_entities, n_pairs)], 1
    )
    per_pair = int(np.ceil(n_fluents / n_pairs))
    lengths = rng.integers(30, 300, size=(n_pairs, per_pair))  # 1-10 s at 30 Hz
    ends = np.cumsum(lengths, axis=1)
    begins = ends - lengths
    keep = ends <= n_frames
    pair_idx = np.repeat(np.arange(n_pairs)[:, None], per_pair, 1)[keep][:n_fluents]
    vocabulary = rcc8().relations
    info = EpisodeInfo("bench", 30.0, n_frames, entities, "store benchmark")
    order = np.lexsort((pair_idx, begins[keep][:n_fluents]))
    n = pair_idx.size
    args = np.full((n, MAX_ARGS), NO_ARG, dtype=np.int64)
    args[:, 0] = pairs[pair_idx, 0][order]
    args[:, 1] = pairs[pair_idx, 1][order]
    fluents = Facts(
        types=vocabulary,
        type=rng.integers(0, len(vocabulary), n).astype(np.int32)[order],
        args=args,
        begin=begins[keep][:n_fluents][order],
        end=ends[keep][:n_fluents][order],
        open_end=np.zeros(n, dtype=bool),
    )
    return info, fluents


def median_ms(fn, repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--triples", type=int, default=1_000_000)
    parser.add_argument("--entities", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()

    n_frames = 30 * 3600
    covered_s = 600.0  # every synthetic pair has fluents through at least the first 20 min
    info, fluents = synthetic_fluents(
        int(args.triples / TRIPLES_PER_FLUENT), args.entities, n_frames, args.seed
    )
    writer = EpisodeWriter(info)
    facts_writer = FactsWriter(writer, roles={})
    t0 = time.perf_counter()
    chunks = list(
        writer.ntriples(facts_writer.lines(fluents, derivation="bench", comment="synthetic"))
    )
    generate_s = time.perf_counter() - t0

    store = OxigraphStore()
    load_ontology(store)
    t0 = time.perf_counter()
    n = store.replace_graph(episode_graph("bench"), chunks)
    load_s = time.perf_counter() - t0
    del chunks

    entity = writer.entity_iri(3)[1:-1]
    t_mid = covered_s
    queries = {
        "fluents_of (selective)": (find_query("fluents_of"), {"entity": entity}),
        "relation_counts": (find_query("relation_counts"), {}),
        "holds_at (t = 10 min)": (find_query("holds_at"), {"t": str(t_mid)}),
    }
    rows, latency, latency_rdflib = {}, {}, {}
    for name, (q, params) in queries.items():
        rows[name] = len(run_query(store, q, params))
        latency[name] = median_ms(
            lambda q=q, p=params: run_query(store, q, p, native=True), args.repeat
        )
        latency_rdflib[name] = median_ms(lambda q=q, p=params: run_query(store, q, p), args.repeat)
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    print(
        f"store benchmark: {n:,} triples in the episode graph, {len(fluents):,} fluents, "
        f"{args.entities} entities; {os.cpu_count()} cores"
    )
    print(f"  generate N-Triples : {generate_s:6.2f} s  ({n / generate_s:,.0f} triples/s)")
    print(
        f"  bulk load + switch : {load_s:6.2f} s  ({n / load_s:,.0f} triples/s)   target >= 300,000"
    )
    print(f"  peak memory (RSS)  : {peak_mib:,.0f} MiB")
    print(
        f"  query latency, median of {args.repeat} (results fully read; in brackets: with "
        "every value converted to an rdflib term)"
    )
    for name in queries:
        target = "" if name.startswith("relation") else "   target <= 20 ms"
        print(
            f"  {name:<24}: {latency[name]:7.1f} ms  [{latency_rdflib[name]:6.1f} ms]"
            f"  {rows[name]:>5} rows{target}"
        )


if __name__ == "__main__":
    main()
