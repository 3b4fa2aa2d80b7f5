"""The NEEM dump folder, laid out as openEASE / KnowRob load it.

KnowRob's ``memorize(Dir)`` writes one folder per MongoDB collection (``triples/``, ``tf/``,
…, each ``<collection>/roslog/<collection>.bson``) and openEASE keeps a ``meta`` document per
NEEM. scenekg writes the same folders as JSON Lines (what ``mongoimport`` reads, like the
public VR-NEEM converters), plus the narrative as RDF files::

    OUTDIR/
      meta.json                     name, description, activity, agent, environment, created_at,
                                    episode start (time convention), ontology versions, counts
      triples/roslog/triples.json   the narrative as KnowRob JSON triples {s, p, o, since, until}
      triples/narrative.ttl         Turtle            (also .nt N-Triples, .owl RDF/XML,
      triples/narrative.nq          N-Quads             .trig TriG: the named graph is the
      tf/roslog/tf.json             one tf document per pose sample (kg.neem.tf)

``since`` / ``until`` of a ``dul:hasRole`` triple are the interval of the action (or state) the
role belongs to, in episode-relative seconds like every time in the narrative; other triples
hold universally and have no scope. The folder is written under a temporary name and renamed
when complete, so a failed export leaves no half-written NEEM.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import pyoxigraph as ox
import rdflib
from rdflib import RDF, Literal, URIRef
from rdflib.namespace import OWL, XSD

from kg.base.vocab import ACT, ONTOLOGY_GRAPH
from kg.neem.narrative import (
    DUL,
    SOMA,
    Narrative,
    NeemExportError,
    build_narrative,
    neem_query,
)
from kg.neem.tf import poses_from_store, tf_lines
from kg.stores.base import TripleStore
from kg.stores.embedded import OxigraphStore

__all__ = [
    "FORMATS",
    "TARGET_ONTOLOGIES",
    "NeemDump",
    "knowrob_json_triples",
    "write_neem",
]

#: Export formats: name -> (file under ``triples/``, pyoxigraph format).
FORMATS: dict[str, tuple[str, ox.RdfFormat | None]] = {
    "ttl": ("narrative.ttl", None),  # rdflib: grouped by subject, with prefixes
    "nt": ("narrative.nt", ox.RdfFormat.N_TRIPLES),
    "owl": ("narrative.owl", None),  # RDF/XML via rdflib, what older tools (and owlready2) read
    "nq": ("narrative.nq", ox.RdfFormat.N_QUADS),
    "trig": ("narrative.trig", ox.RdfFormat.TRIG),
    "json": ("roslog/triples.json", None),
}

#: The upstream ontologies whose terms the narrative uses, and the release it was checked with
#: (SOMA publishes no version IRI; the copy in ../shared/data/ontologies/soma is 2.2.x).
TARGET_ONTOLOGIES: dict[str, str] = {
    "http://www.ease-crc.org/ont/SOMA.owl": "SOMA 2.2.x (ease-crc/soma master, 2024-08)",
    "http://www.ease-crc.org/ont/DUL.owl": "DUL 3.34 (SOMA's copy)",
    "http://knowrob.org/kb/knowrob.owl": "KnowRob 2.x (kr:frameName only)",
}

TIME_CONVENTION = (
    "All times in the narrative (soma:hasIntervalBegin/End, xsd:float) and the since/until of "
    "the JSON triples are seconds from the episode start (episode_start); tf header stamps are "
    "absolute UTC dates. SOMA's xsd:float cannot hold Unix seconds to better than ~2 minutes."
)


@dataclass
class NeemDump:
    """What :func:`write_neem` wrote."""

    path: Path
    narrative: Narrative
    meta: dict
    files: dict[str, Path] = field(default_factory=dict)
    tf_documents: int = 0
    tf_skipped: int = 0


def _scopes(narrative: Narrative) -> dict[tuple[str, str], tuple[float, float | None]]:
    store = OxigraphStore()
    try:
        data = narrative.graph.serialize(format="nt", encoding="utf-8")
        store.replace_graph(narrative.ontology_iri, data, source_name="narrative")
        rows = store.select(neem_query("role_scopes").text, native=True)
    finally:
        store.close()
    scopes = {}
    for r in rows:
        end = r["end"]
        scopes[(r["object"].value, r["role"].value)] = (
            float(r["begin"].value),
            None if end is None else float(end.value),
        )
    return scopes


def _json_object(o: rdflib.term.Node) -> object:
    if isinstance(o, Literal):
        if o.datatype in (XSD.float, XSD.double, XSD.decimal):
            return float(o)
        if o.datatype in (XSD.integer, XSD.int, XSD.long):
            return int(o)
        if o.datatype == XSD.boolean:
            return bool(o.toPython())
        return str(o)
    return str(o)


def knowrob_json_triples(narrative: Narrative) -> list[str]:
    """The narrative's individuals' triples as KnowRob JSON triples, one per line.

    OWL bookkeeping (the ontology header and the declarations of classes and properties) is
    left out: KnowRob brings SOMA's own. ``dul:hasRole`` triples carry ``since`` (and ``until``
    unless the interval is open) from the role's action or state.
    """
    graph = narrative.graph
    tbox = {OWL.Class, OWL.ObjectProperty, OWL.DatatypeProperty, OWL.Ontology}
    schema = {s for t in tbox for s in graph.subjects(RDF.type, t)}
    scopes = _scopes(narrative)
    lines = []
    for s, p, o in sorted(graph):
        if s in schema or (p == RDF.type and o == OWL.NamedIndividual):
            continue
        doc: dict[str, object] = {"s": str(s), "p": str(p), "o": _json_object(o)}
        if p == DUL.hasRole:
            since, until = scopes[(str(s), str(o))]
            doc["since"] = since
            if until is not None:
                doc["until"] = until
        lines.append(json.dumps(doc, ensure_ascii=False))
    return lines


def _ontology_versions(store: TripleStore) -> dict[str, str]:
    rows = store.select(
        neem_query("ontology_versions").text, bindings={"graph": URIRef(ONTOLOGY_GRAPH)}
    )
    ours = {
        str(r["ontology"]): str(r["versionIRI"] or r["versionInfo"] or "unversioned") for r in rows
    }
    return {**ours, **TARGET_ONTOLOGIES}


def _label(store: TripleStore, iri: str) -> str:
    rows = store.select(neem_query("label_of").text, bindings={"term": URIRef(iri)})
    return str(rows[0]["label"]) if rows else iri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def _meta(
    store: TripleStore,
    narrative: Narrative,
    *,
    description: str | None,
    environment_class: str,
    created_by: str,
    created_at: datetime,
    counts: dict[str, int],
) -> dict:
    start = narrative.start_time.astimezone(UTC)
    if description is None:
        rows = store.select(
            neem_query("episode_description").text,
            bindings={"episode": URIRef(narrative.episode_iri)},
        )
        description = str(rows[0]["description"]) if rows else ""
    agents = [narrative.frame_names[a] for a in narrative.agents]
    return {
        "_id": narrative.episode_id,
        "name": narrative.episode_id,
        "description": description,
        "created_by": created_by,
        "created_at": created_at.astimezone(UTC).isoformat().replace("+00:00", "Z"),
        "activity": {"name": _label(store, narrative.activity), "url": narrative.activity},
        "agent": ", ".join(agents),
        "agents": agents,
        "environment": _label(store, environment_class),
        "environment_class": environment_class,
        "keywords": ["scenekg", "qualitative spatio-temporal", narrative.episode_id],
        "url": narrative.ontology_iri,
        "episode_start": {
            "unix": start.timestamp(),
            "iso": start.isoformat().replace("+00:00", "Z"),
        },
        "duration_s": narrative.duration_s,
        "frame_rate_hz": narrative.frame_rate,
        "time_convention": TIME_CONVENTION,
        "world_frame": "map",
        "ontology_versions": _ontology_versions(store),
        "counts": counts,
    }


def _serialise(narrative: Narrative, fmt: str, path: Path) -> None:
    _, ox_format = FORMATS[fmt]
    if fmt == "ttl":
        narrative.graph.serialize(path, format="turtle", encoding="utf-8")
    elif fmt == "owl":
        narrative.graph.serialize(path, format="xml", encoding="utf-8")
    else:
        data = narrative.graph.serialize(format="nt", encoding="utf-8")
        # Sorted, so exporting the same episode twice gives byte-identical files.
        triples = sorted(ox.parse(data, format=ox.RdfFormat.N_TRIPLES), key=str)
        if ox_format in (ox.RdfFormat.N_QUADS, ox.RdfFormat.TRIG):
            graph = ox.NamedNode(narrative.ontology_iri)
            quads: Iterable = (ox.Quad(t.subject, t.predicate, t.object, graph) for t in triples)
        else:
            quads = triples
        prefixes = {"dul": str(DUL), "soma": str(SOMA)} if fmt == "trig" else None
        with path.open("wb") as handle:
            ox.serialize(quads, handle, format=ox_format, prefixes=prefixes)


def write_neem(
    store: TripleStore,
    episode_id: str,
    outdir: Path,
    *,
    formats: Sequence[str] = tuple(FORMATS),
    activity: str = str(ACT.Activity),
    environment_class: str = str(DUL.PhysicalPlace),
    description: str | None = None,
    created_by: str = "scenekg",
    created_at: datetime | None = None,
    overwrite: bool = False,
) -> NeemDump:
    """Export one episode of ``store`` as a NEEM folder ``outdir``.

    Parameters
    ----------
    store : TripleStore
        Holds the episode graph (with observations, for tf) and the ontology graph.
    episode_id : str
    outdir : Path
        Created; must not exist or be empty unless ``overwrite``.
    formats : sequence of str
        Any of :data:`FORMATS` (default all).
    activity, environment_class : str
        See :func:`kg.neem.narrative.build_narrative`.
    description : str, optional
        For ``meta``; defaults to the episode's ``rdfs:comment``.
    created_by : str
    created_at : datetime, optional
        Defaults to now (UTC); pass a fixed value for reproducible output.
    overwrite : bool
        Replace a non-empty ``outdir``.

    Raises
    ------
    NeemExportError
        On an unknown format, a non-empty ``outdir``, or anything
        :func:`~kg.neem.narrative.build_narrative` refuses; nothing is left behind.
    """
    unknown = sorted(set(formats) - set(FORMATS))
    if unknown or not formats:
        raise NeemExportError(
            f"unknown export format(s) {', '.join(unknown) or '(none given)'}; "
            f"choose from {', '.join(FORMATS)}"
        )
    outdir = Path(outdir)
    if outdir.exists() and (not outdir.is_dir() or any(outdir.iterdir())) and not overwrite:
        raise NeemExportError(
            f"{outdir} exists and is not an empty folder; choose another OUTDIR or overwrite "
            "it (--overwrite)"
        )
    narrative = build_narrative(
        store, episode_id, activity=activity, environment_class=environment_class
    )
    poses = poses_from_store(store, episode_id)
    tmp = outdir.parent / f".{outdir.name}.partial-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    try:
        (tmp / "triples" / "roslog").mkdir(parents=True)
        (tmp / "tf" / "roslog").mkdir(parents=True)
        files = {}
        for fmt in dict.fromkeys(formats):
            path = tmp / "triples" / FORMATS[fmt][0]
            if fmt == "json":
                lines = knowrob_json_triples(narrative)
                path.write_text("\n".join(lines) + "\n", encoding="utf-8")
            else:
                _serialise(narrative, fmt, path)
            files[fmt] = outdir / path.relative_to(tmp)
        tf = tf_lines(poses, narrative.start_time)
        (tmp / "tf" / "roslog" / "tf.json").write_text("\n".join(tf) + "\n", encoding="utf-8")
        files["tf"] = outdir / "tf" / "roslog" / "tf.json"
        counts = {
            "triples": len(narrative.graph),
            "actions": narrative.count(DUL.Action),
            "states": narrative.count(SOMA.State),
            "time_intervals": narrative.count(DUL.TimeInterval),
            "roles": narrative.count(DUL.Role),
            "entities": len(narrative.entities),
            "tf_frames": len(poses.names),
            "tf_documents": len(tf),
        }
        meta = _meta(
            store,
            narrative,
            description=description,
            environment_class=environment_class,
            created_by=created_by,
            created_at=created_at or datetime.now(UTC),
            counts=counts,
        )
        (tmp / "meta.json").write_text(
            json.dumps(meta, indent=2, ensure_ascii=False) + "\n", encoding="utf-8"
        )
        files["meta"] = outdir / "meta.json"
        if outdir.exists():
            shutil.rmtree(outdir) if outdir.is_dir() else outdir.unlink()
        tmp.rename(outdir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return NeemDump(outdir, narrative, meta, files, len(tf), poses.skipped)
