"""An episode's graph as a NEEM narrative in the SOMA/DUL pattern (openEASE / KnowRob).

The narrative is built from the store with the CONSTRUCT queries in ``queries/neem/`` over the
episode's named graph and the ontology graph; the mapping to SOMA comes from
``ontology/alignment.ttl`` (``rdfs:subClassOf`` into SOMA/DUL for entity types,
``act:somaTaskClass`` for tasks, ``act:somaRoleClass`` for roles, ``act:somaStateType`` for
state types), never from a list in code. What is written (see ``docs/neem-export.md``):

- the episode, a ``soma:RecordedEpisode`` (``soma:HumanActivityRecording`` when persons and no
  robot were recorded), ``dul:isSettingFor`` its agents (persons, robots), the environment and
  the top-level action;
- each interaction (a node with ``qs:occursIn``) as a ``dul:Action`` that ``dul:executesTask`` a
  task individual typed ``dul:Task`` and by the SOMA task class (e.g. ``soma:PickingUp``), with
  ``dul:hasParticipant`` its participants, each ``dul:hasRole`` a role (``soma:AgentRole``,
  ``soma:Patient``, …) that ``dul:hasTask`` the action's task (the role's scope); the agent also
  ``soma:isPerformedBy``. All actions are ``dul:hasConstituent`` of the top-level action, which
  executes the task of the episode's activity class and spans the episode;
- time as ``dul:TimeInterval`` with ``soma:hasIntervalBegin`` / ``soma:hasIntervalEnd``;
- each fluent (a node with ``qs:holdsIn``) as a ``soma:State`` classified by a state type
  (``soma:ContactState``, …), its arguments participants in ``soma:LocatumRole`` /
  ``soma:RelatumRole`` roles;
- every entity typed by its SOMA/DUL superclasses, with its ``kr:frameName`` (= its tf frame),
  a ``soma:Localization`` and ``dul:hasComponent`` from a person to its body parts;
- OWL declarations of every term and individual used, so the file is OWL 2 DL on its own
  (it does not ``owl:imports`` SOMA; load SOMA beside it).

Time convention. ``soma:hasIntervalBegin/End`` are ``xsd:float`` in SOMA: a float32 cannot hold
Unix seconds (~1.7e9 s) to better than about 2 minutes, so the narrative uses **episode-relative
seconds** (0 = the first frame, exactly as ``qs:begin`` / ``qs:end`` in the store). The absolute
start goes into the ``meta`` document (Unix seconds and ISO 8601), and the tf stamps are
absolute. A float32 keeps 1 frame (1/30 s) resolution up to about 2.8 days of episode time
(``2**24 / 30 / 2`` s); :func:`build_narrative` refuses longer episodes instead of rounding.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime

import rdflib
from rdflib import RDF, RDFS, Literal, URIRef
from rdflib.namespace import OWL, XSD

from kg.base.resources import queries_dir
from kg.base.vocab import ACT, ONTOLOGY_GRAPH, episode_base, episode_graph
from kg.stores.base import TripleStore
from kg.stores.query_files import QueryFile, parse_query_file

__all__ = [
    "DUL",
    "KNOWROB",
    "NEEM_QUERIES",
    "SOMA",
    "Narrative",
    "NeemExportError",
    "build_narrative",
    "neem_query",
]

DUL = rdflib.Namespace("http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#")
SOMA = rdflib.Namespace("http://www.ease-crc.org/ont/SOMA.owl#")
KNOWROB = rdflib.Namespace("http://knowrob.org/kb/knowrob.owl#")

#: The CONSTRUCT files (``queries/neem/<name>.rq``) whose union is the narrative.
NEEM_QUERIES: tuple[str, ...] = (
    "narrative_episode",
    "narrative_entities",
    "narrative_places",
    "narrative_actions",
    "narrative_states",
)

#: Longest episode (s) whose frame times stay exact to 1/60 s in an xsd:float (24-bit mantissa).
MAX_FLOAT_EPISODE_S = 2.0**24 / 60.0


class NeemExportError(ValueError):
    """The episode cannot be exported as a NEEM; the message says why and what to do."""


@dataclass
class Narrative:
    """The NEEM narrative of one episode.

    Attributes
    ----------
    graph : rdflib.Graph
        The narrative triples, with OWL declarations and an ontology header.
    ontology_iri : str
        The IRI of the narrative as an ontology (``<episode base>neem``), also its named graph
        in N-Quads / TriG.
    episode_id, episode_iri : str
    start_time : datetime
        The absolute start of the episode (``qs:startTime``), time zone aware.
    duration_s : float
        The episode's span in seconds.
    frame_rate : float
    activity : str
        The activity class IRI of the top-level action.
    agents, entities : tuple of str
        IRIs of the agents and of all entities.
    frame_names : dict
        Entity IRI -> tf frame name (``kr:frameName``).
    """

    graph: rdflib.Graph
    ontology_iri: str
    episode_id: str
    episode_iri: str
    start_time: datetime
    duration_s: float
    frame_rate: float
    activity: str
    agents: tuple[str, ...]
    entities: tuple[str, ...]
    frame_names: dict[str, str]

    def count(self, cls: URIRef) -> int:
        """Number of individuals typed ``cls``."""
        return len(set(self.graph.subjects(RDF.type, cls)))


def neem_query(name: str) -> QueryFile:
    """One of the NEEM query files (``queries/neem/<name>.rq``), header and syntax checked."""
    path = queries_dir() / "neem" / f"{name}.rq"
    if not path.is_file():
        raise NeemExportError(f"NEEM query file {path} is missing; reinstall the package")
    return parse_query_file(path)


def _episode_facts(store: TripleStore, graph: str) -> dict[str, object]:
    rows = store.select(neem_query("episode_facts").text, bindings={"graph": URIRef(graph)})
    if len(rows) != 1:
        raise NeemExportError(
            f"graph <{graph}> has {len(rows)} qs:Episode nodes with qs:startTime, qs:frameRate "
            "and a closed qs:timeSpan; a NEEM needs exactly one (was it written by scenekg?)"
        )
    row = rows[0]
    start = row["start"].toPython()
    if not isinstance(start, datetime) or start.tzinfo is None:
        raise NeemExportError(
            f"graph <{graph}>: qs:startTime {row['start']!r} is not an xsd:dateTime with a time "
            "zone; the NEEM meta document needs the absolute start"
        )
    return {
        "episode": str(row["episode"]),
        "start": start,
        "rate": float(row["rate"].toPython()),
        "duration": float(row["end"].toPython()),
    }


def _check_sources(store: TripleStore, episode_id: str) -> str:
    graph = episode_graph(episode_id)
    live = store.graphs()
    if graph not in live:
        episodes = [g.rsplit("/", 1)[-1] for g in live if g != ONTOLOGY_GRAPH]
        raise NeemExportError(
            f"episode {episode_id!r} is not in the store (no graph <{graph}>); episodes there: "
            + (", ".join(episodes) or "none")
        )
    if ONTOLOGY_GRAPH not in live or not store.ask(
        neem_query("has_alignment").text, bindings={"graph": URIRef(ONTOLOGY_GRAPH)}
    ):
        raise NeemExportError(
            f"the store has no ontology graph <{ONTOLOGY_GRAPH}> with the SOMA alignment "
            "(act:somaTaskClass, act:somaRoleClass); load it with `scenekg load --ontology …` first"
        )
    return graph


def _declare(graph: rdflib.Graph) -> None:
    """Add the OWL declarations OWL 2 DL requires for every class, property and individual."""
    builtins = (str(RDF), str(RDFS), str(OWL), str(XSD))
    classes = {o for o in graph.objects(None, RDF.type) if isinstance(o, URIRef)}
    individuals = {s for s in graph.subjects(RDF.type, None) if isinstance(s, URIRef)}
    object_props, data_props = set(), set()
    for _, p, o in graph:
        if str(p).startswith(builtins):
            continue
        (data_props if isinstance(o, Literal) else object_props).add(p)
    for cls in classes:
        if not str(cls).startswith(builtins):
            graph.add((cls, RDF.type, OWL.Class))
    for ind in individuals:
        graph.add((ind, RDF.type, OWL.NamedIndividual))
    for p in object_props:
        graph.add((p, RDF.type, OWL.ObjectProperty))
    for p in data_props:
        graph.add((p, RDF.type, OWL.DatatypeProperty))


def build_narrative(
    store: TripleStore,
    episode_id: str,
    *,
    activity: str = str(ACT.Activity),
    environment_class: str = str(DUL.PhysicalPlace),
) -> Narrative:
    """The NEEM narrative of one episode of ``store`` (episode graph + ontology graph).

    Parameters
    ----------
    store : TripleStore
        Holds the episode's named graph and the ontology graph
        (``kg.stores.loading.load_ontology``).
    episode_id : str
    activity : str
        Class IRI of the episode's activity (e.g. ``act:MakingSandwich``); its
        ``act:somaTaskClass`` (via ``rdfs:subClassOf*``) types the top-level task, else
        ``soma:PhysicalTask``.
    environment_class : str
        Class IRI of the environment individual (e.g. ``soma:Kitchen``).

    Raises
    ------
    NeemExportError
        If the episode or the ontology graph is missing, the episode node is malformed, the
        episode is too long for ``xsd:float`` seconds, or an interaction has no participant.
    """
    graph = _check_sources(store, episode_id)
    facts = _episode_facts(store, graph)
    if facts["duration"] > MAX_FLOAT_EPISODE_S:
        raise NeemExportError(
            f"episode {episode_id!r} lasts {facts['duration']:.0f} s; soma:hasIntervalBegin/End "
            f"are xsd:float, exact to a frame only up to {MAX_FLOAT_EPISODE_S:.0f} s: split "
            "the episode"
        )
    bindings = {
        "graph": URIRef(graph),
        "activity": URIRef(activity),
        "environmentClass": URIRef(environment_class),
    }
    narrative = rdflib.Graph()
    for name in NEEM_QUERIES:
        query = neem_query(name)
        wanted = {p.name for p in query.parameters}
        narrative += store.construct(
            query.text, bindings={k: v for k, v in bindings.items() if k in wanted}
        )
    base = episode_base(episode_id)
    ontology_iri = base + "neem"
    _check_actions(narrative, episode_id)
    _declare(narrative)
    onto = URIRef(ontology_iri)
    narrative.add((onto, RDF.type, OWL.Ontology))
    narrative.add((onto, RDFS.label, Literal(f"NEEM narrative of episode {episode_id}", lang="en")))
    narrative.add(
        (
            onto,
            RDFS.comment,
            Literal(
                "Exported by scenekg in the SOMA/DUL NEEM pattern. Times "
                "(soma:hasIntervalBegin/End) are seconds from the episode start "
                f"{facts['start'].isoformat()}; see the meta document.",
                lang="en",
            ),
        )
    )
    for prefix, ns in (("dul", DUL), ("soma", SOMA), ("kr", KNOWROB), ("owl", OWL)):
        narrative.bind(prefix, ns)
    narrative.bind("data", base)
    entities = tuple(
        sorted(str(e) for e in narrative.subjects(KNOWROB.frameName, None) if isinstance(e, URIRef))
    )
    frame_names = {str(e): str(n) for e, n in narrative.subject_objects(KNOWROB.frameName)}
    episode = URIRef(facts["episode"])
    agents = tuple(
        sorted(
            str(a) for a in narrative.objects(episode, DUL.isSettingFor) if str(a) in frame_names
        )
    )
    return Narrative(
        graph=narrative,
        ontology_iri=ontology_iri,
        episode_id=episode_id,
        episode_iri=facts["episode"],
        start_time=facts["start"],
        duration_s=facts["duration"],
        frame_rate=facts["rate"],
        activity=activity,
        agents=agents,
        entities=entities,
        frame_names=frame_names,
    )


def _check_actions(narrative: rdflib.Graph, episode_id: str) -> None:
    # The store's interactions always have participants; data loaded from elsewhere may not,
    # and a NEEM action without participants is invalid for KnowRob: say which.
    lonely = sorted(
        str(a)
        for a in narrative.subjects(RDF.type, DUL.Action)
        if (a, DUL.hasParticipant, None) not in narrative
    )
    if lonely:
        raise NeemExportError(
            f"episode {episode_id!r}: {len(lonely)} interaction(s) have no participant "
            f"(qs:agent, qs:patient, …), e.g. <{lonely[0]}>; a NEEM action needs participants"
        )
