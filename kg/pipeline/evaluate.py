"""``scenekg evaluate``: definitions evaluated over an episode already in the store.

An episode is grounded once (``scenekg ground``, ``scenekg demo``); new definitions can be
tried on it later without grounding again. :func:`evaluate_in_store` reads the episode back
from its graph with the questions of ``queries/episode/`` (its entities with their classes and
part-of links, the fluent facts the definitions run on, and the occurrences already derived;
:mod:`kg.rdf.readback` is the exact inverse of the writers), evaluates the shipped definitions
and those of the user's rules files on it (:func:`kg.grounding.rules.evaluate`), and adds to the
episode's graph, in one atomic write (``TripleStore.add_to_graph``), only what is new:

- the occurrences of the classes the rules files define that the graph does not hold yet (the
  engine's identity: type, arguments, interval, open), each with its grounding
  (``qs:groundedIn`` the fluent and occurrence nodes already in the graph, whose IRIs are read
  back) — so evaluating the same files twice writes nothing the second time;
- an occurrence they are grounded in that the graph lacks (only when the shipped definitions
  changed since the episode was grounded), so that every grounding link names a node;
- the derivation that made them, ``{base}derivation/evaluate/<time>-<n>``: a ``prov:Activity``
  that ``prov:used`` the episode, every definition applied and each rules file (its path and the
  sha256 of its content), with its start and end time, the command in its ``rdfs:comment``, and
  the engine's parameters when it reports them (:mod:`kg.rdf.provenance`).

Permission definitions in the rules files are loaded and checked but not evaluated (poss_at
needs the robot's plan, which the graph does not hold).
"""

from __future__ import annotations

import inspect
import uuid
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from rdflib import Literal, URIRef

from kg.base.resources import queries_dir
from kg.base.vocab import episode_base, episode_graph
from kg.grounding.facts import Facts, Grounding
from kg.grounding.rules.interactions import Evaluation, evaluate
from kg.pipeline.episode import definition_roles
from kg.pipeline.rules_files import LoadedRules, load_rules, user_classes
from kg.rdf.episode import EpisodeWriter
from kg.rdf.facts import FactsWriter
from kg.rdf.ntriples import chunked
from kg.rdf.provenance import RulesFile, activity_lines, rules_file_lines
from kg.rdf.readback import StoredEpisode, fact_key, stored_episode
from kg.stores.base import StoreError, TripleStore
from kg.stores.query_files import QueryFile, find_query, parse_query_file

__all__ = [
    "StoreEvaluation",
    "UnknownEpisodeError",
    "episode_ids",
    "evaluate_in_store",
    "read_episode",
]


class UnknownEpisodeError(StoreError):
    """The store holds no graph of the episode asked for; the message lists those it holds."""


def _episode_query(name: str) -> QueryFile:
    path = queries_dir() / "episode" / f"{name}.rq"
    if not path.is_file():
        raise StoreError(f"query file {path} is missing; reinstall the package")
    return parse_query_file(path)


def episode_ids(store: TripleStore) -> list[str]:
    """The ids of the episodes in ``store`` (``queries/episodes.rq``), sorted."""
    rows = store.select(find_query("episodes").text, native=True)
    return sorted({str(r["graph"].value).rsplit("/", 1)[-1] for r in rows})


def read_episode(
    store: TripleStore, episode_id: str, roles: dict[str, tuple[str, ...]]
) -> StoredEpisode:
    """Episode ``episode_id`` as its graph holds it (:func:`kg.rdf.readback.stored_episode`);
    ``roles`` as :func:`kg.pipeline.episode.definition_roles` gives them.

    Raises :class:`UnknownEpisodeError` when the store has no graph of that episode, and
    ``ValueError`` for an id that is no episode id or a graph the writers could not have
    written.
    """
    graph = episode_graph(episode_id)
    if graph not in store.graphs():
        known = episode_ids(store)
        raise UnknownEpisodeError(
            f"episode {episode_id!r} is not in the store (no graph <{graph}>); it holds "
            + (f"the episodes {', '.join(known)}" if known else "no episodes")
            + "; list them with `scenekg query episodes --store …`"
        )
    graph_term = URIRef(graph)
    base = Literal(episode_base(episode_id))
    rows = {}
    for name in ("info", "entities", "facts", "arguments"):
        query = _episode_query(name)
        bindings = {"graph": graph_term, "base": base}
        wanted = {p.name: bindings[p.name] for p in query.parameters}
        rows[name] = store.select(query.text, bindings=wanted, native=True)
    return stored_episode(
        episode_id,
        info_rows=rows["info"],
        entity_rows=rows["entities"],
        fact_rows=rows["facts"],
        argument_rows=rows["arguments"],
        roles=roles,
    )


@dataclass
class StoreEvaluation:
    """What :func:`evaluate_in_store` found and wrote.

    ``written``: the facts added to the graph, with the ids of their nodes; ``grounding``: their
    ``qs:groundedIn`` links (sources are ids of nodes of the graph); ``new``: new occurrences per
    class the rules files define; ``supporting``: occurrences of other classes written because
    new ones are grounded in them; ``existing``: occurrences of the rules files' classes the
    graph already held; ``triples``: triples written (0 when nothing was new); ``activity``:
    the derivation's IRI (``None`` when nothing was written); ``iris``: the node of each row
    of ``written``; ``permissions_not_evaluated``: permission definitions of the rules files
    (loaded and checked, not evaluated).
    """

    episode_id: str
    files: tuple[RulesFile, ...]
    stored: StoredEpisode
    evaluation: Evaluation
    written: Facts
    grounding: Grounding
    new: dict[str, int]
    supporting: dict[str, int]
    existing: dict[str, int]
    triples: int = 0
    activity: str | None = None
    iris: tuple[str, ...] = ()
    permissions_not_evaluated: int = 0


def _engine_options(stored: StoredEpisode) -> dict[str, object]:
    """The episode's frame rate and length, for an engine that takes them."""
    accepted = inspect.signature(evaluate).parameters
    options = {"rate_hz": stored.info.frame_rate, "n_frames": stored.info.n_frames}
    return {k: v for k, v in options.items() if k in accepted}


def _local(iri: str) -> str:
    return iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def _subset(facts: Facts, rows: list[int], ids: list[int]) -> Facts:
    idx = np.asarray(rows, dtype=np.int64)
    return Facts(
        facts.types,
        facts.type[idx],
        facts.args[idx],
        facts.begin[idx],
        facts.end[idx],
        facts.open_end[idx],
        np.asarray(ids, dtype=np.int64),
    )


def evaluate_in_store(
    store: TripleStore,
    episode_id: str,
    rules: Sequence[str | Path] | LoadedRules,
    *,
    command: str | None = None,
) -> StoreEvaluation:
    """Evaluate the shipped definitions and those of ``rules`` (rules files, or
    :func:`~kg.pipeline.rules_files.load_rules`' result) over episode ``episode_id`` as the
    store holds it, and add the new occurrences with their grounding and provenance to its
    graph in one atomic write (module docstring). ``command`` is recorded as the derivation's
    comment (e.g. the command line).

    Raises :class:`~kg.pipeline.rules_files.RulesError` for a rules file that cannot be used,
    :class:`UnknownEpisodeError` for an episode the store does not hold, and ``ValueError`` when
    the definitions cannot be evaluated on what the graph holds.
    """
    started = datetime.now(UTC)
    loaded = rules if isinstance(rules, LoadedRules) else load_rules(rules)
    roles = definition_roles(loaded.rules)
    stored = read_episode(store, episode_id, roles)
    evaluation = evaluate(loaded.rules, stored.inputs, stored.entities, **_engine_options(stored))
    ended = datetime.now(UTC)
    derived = evaluation.derived
    mine = user_classes(loaded)
    in_graph_ids = {
        fact_key(stored.derived, r): int(fid)
        for r, fid in enumerate(stored.derived.fact_id.tolist())
    }
    in_graph: dict[int, int] = {}  # row of derived -> id of the node already in the graph
    for r in range(len(derived)):
        fid = in_graph_ids.get(fact_key(derived, r))
        if fid is not None:
            in_graph[r] = fid
    row_of = {int(fid): r for r, fid in enumerate(derived.fact_id.tolist())}
    sources: dict[int, list[int]] = defaultdict(list)
    g = evaluation.grounding
    for d, s in zip(g.derived.tolist(), g.source.tolist(), strict=True):
        sources[d].append(s)
    classes = [derived.types[t] for t in derived.type.tolist()]
    wanted = [r for r in range(len(derived)) if classes[r] in mine and r not in in_graph]
    write, stack = set(wanted), list(wanted)
    wanted_rows = set(wanted)
    while stack:
        for s in sources[int(derived.fact_id[stack.pop()])]:
            q = row_of.get(s)
            if q is not None and q not in in_graph and q not in write:
                write.add(q)
                stack.append(q)
    rows = sorted(write, key=lambda r: int(derived.fact_id[r]))
    first = stored.max_fact_id + 1
    new_id = {int(derived.fact_id[r]): first + k for k, r in enumerate(rows)}

    def node_id(fid: int) -> int:
        if fid in new_id:
            return new_id[fid]
        q = row_of.get(fid)
        return fid if q is None else in_graph[q]  # an input fact keeps its id

    keep = np.array([d in new_id for d in g.derived.tolist()], dtype=bool)
    grounding = Grounding(
        np.array([new_id[d] for d in g.derived[keep].tolist()], dtype=np.int64),
        np.array([node_id(s) for s in g.source[keep].tolist()], dtype=np.int64),
        g.condition[keep],
        g.condition_names,
    )
    written = _subset(derived, rows, [new_id[int(derived.fact_id[r])] for r in rows])
    user_files = {f.path for f in loaded.files}
    result = StoreEvaluation(
        episode_id,
        loaded.files,
        stored,
        evaluation,
        written,
        grounding,
        new=dict(Counter(_local(classes[r]) for r in wanted)),
        supporting=dict(Counter(_local(classes[r]) for r in rows if r not in wanted_rows)),
        existing=dict(Counter(_local(classes[r]) for r in in_graph if classes[r] in mine)),
        permissions_not_evaluated=sum(
            1
            for p in loaded.rules.permissions
            if p.source is not None and Path(p.source).resolve() in user_files
        ),
    )
    if not rows:
        return result
    writer = EpisodeWriter(stored.info)
    facts_writer = FactsWriter(writer, roles)
    facts_writer.known(stored.kinds)
    derivation = f"evaluate/{ended:%Y%m%dT%H%M%S%fZ}-{uuid.uuid4().hex[:8]}"
    activity = facts_writer.activity_iri(derivation)
    names = ", ".join(str(f.path) for f in loaded.files) or "(none)"
    comment = (
        f"{command or 'kg.pipeline.evaluate.evaluate_in_store'}: occurrences of the definitions "
        f"of the rules files {names}, evaluated over the episode's facts as the store held them"
    )
    used = [d.iri for d in loaded.rules.definitions]
    used += [f.iri(writer.base) for f in loaded.files]
    parts = [
        facts_writer.lines(written, derivation=derivation, comment=comment, used=used),
        facts_writer.grounding_lines(grounding),
        rules_file_lines(writer.base, loaded.files),
        activity_lines(
            activity,
            started=started,
            ended=ended,
            parameters=getattr(evaluation, "parameters", None),
        ),
    ]
    result.triples = store.add_to_graph(
        episode_graph(episode_id),
        chunked(parts),
        source_name=f"evaluation of episode {episode_id}",
    )
    result.activity = activity
    result.iris = tuple(facts_writer.fact_iri(fid)[1:-1] for fid in written.fact_id.tolist())
    return result
