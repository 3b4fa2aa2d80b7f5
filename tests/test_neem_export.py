"""NEEM export (issue #7, part 3): narrative, tf documents, dump layout, formats, CLI.

The demo episodes are grounded from seeded synthetic traces with known interactions; the export
is compared with the grounded facts and the trace arrays they came from, and the SOMA mapping
with ontology/alignment.ttl read independently with rdflib.
"""

from __future__ import annotations

import json
from datetime import UTC, datetime

import numpy as np
import pyoxigraph as ox
import pytest
import rdflib
from click.testing import CliRunner
from rdflib import RDF, URIRef
from rdflib.compare import isomorphic
from rdflib.namespace import OWL, XSD

from kg.base.resources import ontology_dir
from kg.base.vocab import ACT, QS, episode_graph
from kg.cli import main
from kg.demo import run_demo
from kg.neem.layout import FORMATS, write_neem
from kg.neem.narrative import DUL, KNOWROB, SOMA, NeemExportError, build_narrative
from kg.neem.tf import Poses, TfError, poses_from_store, poses_from_trace, tf_lines
from kg.rdf.episode import EpisodeWriter
from kg.rdf.ntriples import chunked
from kg.stores.embedded import OxigraphStore
from kg.stores.loading import load_ontology

CREATED = datetime(2026, 3, 1, 12, 0, tzinfo=UTC)


@pytest.fixture(scope="module")
def demo():
    store = OxigraphStore()
    result = run_demo(store)
    yield store, result
    store.close()


@pytest.fixture(scope="module")
def kitchen_dump(demo, tmp_path_factory):
    store, _ = demo
    out = tmp_path_factory.mktemp("neem") / "kitchen"
    return write_neem(
        store,
        "kitchen-demo",
        out,
        activity=str(ACT.MakingSandwich),
        environment_class=str(SOMA.Kitchen),
        created_at=CREATED,
    )


@pytest.fixture(scope="module")
def alignment() -> rdflib.Graph:
    return rdflib.Graph().parse(ontology_dir() / "alignment.ttl", format="turtle")


def _interactions(result):
    derived = result.kitchen.evaluation.derived
    roles = {str(ACT.PassingInPlannedDirection)}  # a fluent derived by a definition
    keep = [i for i, t in enumerate(derived.type.tolist()) if derived.types[t] not in roles]
    return derived, keep


# --- narrative ----------------------------------------------------------------------------------


def test_each_interaction_is_an_action_with_the_aligned_soma_task(demo, kitchen_dump, alignment):
    _, result = demo
    graph = kitchen_dump.narrative.graph
    derived, rows = _interactions(result)
    base = result.kitchen.writer.base
    for i in rows:
        action = URIRef(f"{base}interaction/{int(derived.fact_id[i])}")
        assert (action, RDF.type, DUL.Action) in graph
        (task,) = graph.objects(action, DUL.executesTask)
        expected = alignment.value(URIRef(derived.types[derived.type[i]]), ACT.somaTaskClass)
        assert expected is not None
        assert set(graph.objects(task, RDF.type)) >= {DUL.Task, expected}
        # the top-level action has every interaction as a constituent
        assert (URIRef(base + "neem/activity"), DUL.hasConstituent, action) in graph
    picks = [i for i in rows if derived.types[derived.type[i]] == str(ACT.PickUp)]
    assert len(picks) == 2
    tasks = {t for t in graph.subjects(RDF.type, SOMA.PickingUp)}
    assert len(tasks) == len(picks)


def test_action_intervals_are_episode_relative_float_seconds(demo, kitchen_dump):
    _, result = demo
    graph = kitchen_dump.narrative.graph
    derived, rows = _interactions(result)
    rate = result.kitchen.trace.frame_rate
    base = result.kitchen.writer.base
    for i in rows:
        action = URIRef(f"{base}interaction/{int(derived.fact_id[i])}")
        (interval,) = graph.objects(action, DUL.hasTimeInterval)
        assert (interval, RDF.type, DUL.TimeInterval) in graph
        begin = graph.value(interval, SOMA.hasIntervalBegin)
        end = graph.value(interval, SOMA.hasIntervalEnd)
        assert begin.datatype == XSD.float and end.datatype == XSD.float
        assert float(begin) == pytest.approx(derived.begin[i] / rate, abs=1e-6)
        assert float(end) == pytest.approx(derived.end[i] / rate, abs=1e-6)


def test_participants_play_the_aligned_roles_scoped_by_the_task(demo, kitchen_dump, alignment):
    _, result = demo
    graph = kitchen_dump.narrative.graph
    derived, rows = _interactions(result)
    writer = result.kitchen.writer
    roles_of = {str(ACT.ReachFor): (QS.agent, QS.instrument, QS.patient)}
    reach = [i for i in rows if derived.types[derived.type[i]] == str(ACT.ReachFor)]
    assert reach
    for i in reach:
        action = URIRef(f"{writer.base}interaction/{int(derived.fact_id[i])}")
        (task,) = graph.objects(action, DUL.executesTask)
        for prop, column in zip(roles_of[str(ACT.ReachFor)], derived.args[i], strict=False):
            entity = URIRef(writer.entity_iri(int(column))[1:-1])
            assert (action, DUL.hasParticipant, entity) in graph
            soma_role = alignment.value(prop, ACT.somaRoleClass)
            scoped = [
                r
                for r in graph.objects(entity, DUL.hasRole)
                if (r, DUL.hasTask, task) in graph and (r, RDF.type, soma_role) in graph
            ]
            assert len(scoped) == 1, (prop, entity)
        agent = URIRef(writer.entity_iri(int(derived.args[i][0]))[1:-1])
        assert (action, SOMA.isPerformedBy, agent) in graph


def test_fluents_are_states_with_aligned_state_types(demo, kitchen_dump, alignment):
    _, result = demo
    graph = kitchen_dump.narrative.graph
    facts = result.kitchen.facts
    assert kitchen_dump.narrative.count(SOMA.State) == len(facts)
    base = result.kitchen.writer.base
    touches = facts.types.index(str(QS.Touches))
    (row,) = np.flatnonzero(facts.type == touches)[:1]
    state = URIRef(f"{base}fluent/{int(facts.fact_id[row])}")
    (state_type,) = graph.subjects(DUL.classifies, state)
    assert (state_type, RDF.type, alignment.value(QS.Touches, ACT.somaStateType)) in graph
    assert alignment.value(QS.Touches, ACT.somaStateType) == SOMA.ContactState
    participants = set(graph.objects(state, DUL.hasParticipant))
    writer = result.kitchen.writer
    expected = {URIRef(writer.entity_iri(int(a))[1:-1]) for a in facts.args[row] if a >= 0}
    assert participants == expected
    # a relation with no SOMA state type gets the generic one
    dc = facts.types.index(str(QS.DisconnectedFrom))
    (row,) = np.flatnonzero(facts.type == dc)[:1]
    state = URIRef(f"{base}fluent/{int(facts.fact_id[row])}")
    (state_type,) = graph.subjects(DUL.classifies, state)
    assert (state_type, RDF.type, SOMA.StateType) in graph


def test_open_fluents_have_no_interval_end(demo, kitchen_dump):
    _, result = demo
    facts = result.kitchen.facts
    graph = kitchen_dump.narrative.graph
    (row,) = np.flatnonzero(facts.open_end)[:1]
    state = URIRef(f"{result.kitchen.writer.base}fluent/{int(facts.fact_id[row])}")
    (interval,) = graph.objects(state, DUL.hasTimeInterval)
    assert graph.value(interval, SOMA.hasIntervalBegin) is not None
    assert graph.value(interval, SOMA.hasIntervalEnd) is None


def test_entities_body_parts_episode_and_environment(demo, kitchen_dump):
    _, result = demo
    graph = kitchen_dump.narrative.graph
    trace = result.kitchen.trace
    writer = result.kitchen.writer
    iri = {e.name: URIRef(writer.entity_iri(i)[1:-1]) for i, e in enumerate(trace.entities)}
    assert (iri["person_1"], RDF.type, DUL.NaturalPerson) in graph
    assert (iri["bread_1"], RDF.type, SOMA.Bread) in graph
    assert (iri["person_1/right_hand"], RDF.type, SOMA.Hand) in graph
    assert (iri["person_1"], DUL.hasComponent, iri["person_1/right_hand"]) in graph
    for name, node in iri.items():
        assert graph.value(node, KNOWROB.frameName) == rdflib.Literal(name)
    episode = URIRef(writer.base + "episode")
    assert (episode, RDF.type, SOMA.HumanActivityRecording) in graph
    settings = set(graph.objects(episode, DUL.isSettingFor))
    env = URIRef(writer.base + "neem/environment")
    assert {
        iri["person_1"],
        iri["person_2"],
        env,
        URIRef(writer.base + "neem/activity"),
    } <= settings
    assert (env, RDF.type, SOMA.Kitchen) in graph
    assert (env, DUL.isLocationOf, iri["table_1"]) in graph
    assert (env, DUL.isLocationOf, iri["person_1/right_hand"]) not in graph
    top_task = graph.value(URIRef(writer.base + "neem/activity"), DUL.executesTask)
    assert (top_task, RDF.type, SOMA.PhysicalTask) in graph  # act:MakingSandwich's task


def test_navigation_episode_with_robot_is_a_recorded_episode(demo, tmp_path):
    store, result = demo
    narrative = build_narrative(store, "navigation-demo", activity=str(ACT.IndoorRobotNavigation))
    graph = narrative.graph
    episode = URIRef(result.navigation.writer.base + "episode")
    assert (episode, RDF.type, SOMA.RecordedEpisode) in graph
    agents = {narrative.frame_names[a] for a in narrative.agents}
    assert agents == {"robot_1", "person_1", "person_2"}
    top_task = graph.value(
        URIRef(result.navigation.writer.base + "neem/activity"), DUL.executesTask
    )
    assert (top_task, RDF.type, SOMA.Navigating) in graph


def test_places_of_the_map_graph_are_typed_participants(demo):
    """The navigation episode refers to the rooms and corridor of its map graph; the NEEM types
    them as places although the episode graph does not restate them."""
    store, result = demo
    graph = build_narrative(store, "navigation-demo").graph
    nav = result.navigation
    corridor = URIRef(nav.writer.entity_iri(nav.trace.index("corridor2"))[1:-1])
    assert "/map/building-1/" in str(corridor)
    assert (corridor, RDF.type, DUL.PhysicalPlace) in graph
    assert (None, DUL.hasParticipant, corridor) in graph


def test_every_used_term_and_individual_is_declared(kitchen_dump):
    graph = kitchen_dump.narrative.graph
    declared = set(graph.subjects(RDF.type, None))
    for s, p, o in graph:
        if str(p).startswith(str(DUL)) or str(p).startswith(str(SOMA)):
            assert (p, RDF.type, OWL.ObjectProperty) in graph or (
                p,
                RDF.type,
                OWL.DatatypeProperty,
            ) in graph
        if p == RDF.type and o != OWL.NamedIndividual and not str(o).startswith(str(OWL)):
            assert (o, RDF.type, OWL.Class) in graph
            assert (s, RDF.type, OWL.NamedIndividual) in graph
    assert not any(isinstance(n, rdflib.BNode) for t in graph for n in t)
    assert URIRef(kitchen_dump.narrative.ontology_iri) in declared


# --- tf -----------------------------------------------------------------------------------------


def test_tf_documents_reproduce_the_trace(demo, kitchen_dump):
    _, result = demo
    trace = result.kitchen.trace
    path = kitchen_dump.files["tf"]
    docs = [json.loads(line) for line in path.read_text().splitlines()]
    assert len(docs) == int(trace.valid.sum()) == kitchen_dump.tf_documents
    assert kitchen_dump.tf_skipped == trace.valid.size - int(trace.valid.sum())
    index = {e.name: i for i, e in enumerate(trace.entities)}
    start = result.kitchen.writer.start_time
    got = np.array([[d["transform"]["translation"][k] for k in "xyz"] for d in docs])
    cols = np.array([index[d["child_frame_id"]] for d in docs])
    stamps = [
        datetime.fromisoformat(d["header"]["stamp"]["$date"].replace("Z", "+00:00")) for d in docs
    ]
    frames = np.rint(
        np.array([(s - start).total_seconds() for s in stamps]) * trace.frame_rate
    ).astype(int)
    np.testing.assert_array_equal(got, trace.centres[frames, cols])
    assert trace.valid[frames, cols].all()
    assert {d["header"]["frame_id"] for d in docs} == {"map"}
    assert {d["child_frame_id"] for d in docs} == set(index)
    rotations = np.array([[d["transform"]["rotation"][k] for k in "xyzw"] for d in docs])
    np.testing.assert_array_equal(rotations, np.tile([0.0, 0.0, 0.0, 1.0], (len(docs), 1)))
    assert stamps == sorted(stamps)
    # seq counts the documents of each frame from 0
    for name in ("bread_1", "person_1/right_hand"):
        seqs = [d["header"]["seq"] for d in docs if d["child_frame_id"] == name]
        assert seqs == list(range(len(seqs)))


def test_poses_from_store_equal_poses_from_trace(demo):
    store, result = demo
    a = poses_from_trace(result.kitchen.trace)
    b = poses_from_store(store, "kitchen-demo")
    assert a.names == b.names
    for name in ("entity", "frame", "time_s", "translation", "rotation"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_non_finite_pose_names_entity_and_frame(demo):
    _, result = demo
    poses = poses_from_trace(result.kitchen.trace)
    bad = poses.translation.copy()
    bad[7, 1] = np.nan
    with pytest.raises(TfError, match=rf"{poses.names[poses.entity[7]]}.*frame {poses.frame[7]}"):
        Poses(poses.names, poses.entity, poses.frame, poses.time_s, bad, poses.rotation)


def test_tf_needs_an_aware_start_time(demo):
    _, result = demo
    with pytest.raises(TfError, match="time zone"):
        tf_lines(poses_from_trace(result.kitchen.trace), datetime(2026, 1, 1))


# --- layout, formats, meta ----------------------------------------------------------------------


def test_dump_layout_and_meta(demo, kitchen_dump):
    root = kitchen_dump.path
    for rel in (
        "meta.json",
        "tf/roslog/tf.json",
        "triples/roslog/triples.json",
        *(f"triples/{FORMATS[f][0]}" for f in FORMATS),
    ):
        assert (root / rel).is_file(), rel
    assert not list(root.parent.glob(".kitchen.partial-*"))
    meta = json.loads((root / "meta.json").read_text())
    assert meta["name"] == "kitchen-demo"
    assert meta["activity"] == {"name": "making a sandwich", "url": str(ACT.MakingSandwich)}
    assert meta["agents"] == ["person_1", "person_2"]
    assert meta["environment_class"] == str(SOMA.Kitchen)
    assert meta["created_at"] == "2026-03-01T12:00:00Z"
    start = demo[1].kitchen.writer.start_time
    assert meta["episode_start"]["unix"] == start.timestamp()
    assert "seconds from the episode start" in meta["time_convention"]
    versions = meta["ontology_versions"]
    assert versions["https://w3id.org/scenekg/ontology/qs"].endswith("/0.1.0")
    assert "http://www.ease-crc.org/ont/SOMA.owl" in versions
    assert meta["counts"]["tf_documents"] == kitchen_dump.tf_documents
    assert meta["description"].startswith("Person 1 reaches for a slice of bread")


@pytest.mark.parametrize("fmt", ["ttl", "nt", "owl"])
def test_rdf_formats_hold_the_same_triples(kitchen_dump, fmt):
    parser = {"ttl": "turtle", "nt": "nt", "owl": "xml"}[fmt]
    graph = rdflib.Graph().parse(kitchen_dump.files[fmt], format=parser)
    assert isomorphic(graph, kitchen_dump.narrative.graph)


@pytest.mark.parametrize("fmt", ["nq", "trig"])
def test_named_graph_formats(kitchen_dump, fmt):
    ox_format = {"nq": ox.RdfFormat.N_QUADS, "trig": ox.RdfFormat.TRIG}[fmt]
    quads = list(ox.parse(path=kitchen_dump.files[fmt], format=ox_format))
    assert {q.graph_name.value for q in quads} == {kitchen_dump.narrative.ontology_iri}
    assert len(quads) == len(kitchen_dump.narrative.graph)


def test_knowrob_json_triples_with_role_scopes(kitchen_dump, demo):
    _, result = demo
    docs = [json.loads(x) for x in kitchen_dump.files["json"].read_text().splitlines()]
    graph = kitchen_dump.narrative.graph
    assert all(set(d) <= {"s", "p", "o", "since", "until"} for d in docs)
    roles = [d for d in docs if d["p"] == str(DUL.hasRole)]
    assert len(roles) == len(list(graph.triples((None, DUL.hasRole, None))))
    assert all("since" in d for d in roles)
    assert not any("since" in d for d in docs if d["p"] != str(DUL.hasRole))
    derived, rows = _interactions(result)
    rate = result.kitchen.trace.frame_rate
    i = rows[0]
    role_prefix = f"{result.kitchen.writer.base}neem/role/interaction/{int(derived.fact_id[i])}/"
    scoped = [d for d in roles if d["o"].startswith(role_prefix)]
    assert scoped
    for d in scoped:
        assert d["since"] == pytest.approx(derived.begin[i] / rate, abs=1e-6)
        assert d["until"] == pytest.approx(derived.end[i] / rate, abs=1e-6)
    begins = [d for d in docs if d["p"] == str(SOMA.hasIntervalBegin)]
    assert begins and all(isinstance(d["o"], float) for d in begins)
    # OWL bookkeeping is left to SOMA: no class or property declarations
    assert not any(d["o"] in (str(OWL.Class), str(OWL.ObjectProperty)) for d in docs)


def test_export_is_deterministic(demo, tmp_path):
    store, _ = demo
    a = write_neem(store, "kitchen-demo", tmp_path / "a", formats=("nt",), created_at=CREATED)
    b = write_neem(store, "kitchen-demo", tmp_path / "b", formats=("nt",), created_at=CREATED)
    assert a.files["nt"].read_bytes() == b.files["nt"].read_bytes()
    assert (tmp_path / "a/meta.json").read_text() == (tmp_path / "b/meta.json").read_text()


# --- bad input ----------------------------------------------------------------------------------


def test_unknown_episode_lists_the_episodes(demo, tmp_path):
    store, _ = demo
    with pytest.raises(NeemExportError, match=r"'nope' is not in the store.*kitchen-demo"):
        write_neem(store, "nope", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_store_without_ontology_graph_is_refused(demo, tmp_path):
    _, result = demo
    trace = result.kitchen.trace
    with OxigraphStore() as bare:
        writer = EpisodeWriter(trace)
        bare.replace_graph(episode_graph(trace.episode_id), writer.ntriples(trace=trace))
        with pytest.raises(NeemExportError, match=r"no ontology graph.*--ontology"):
            build_narrative(bare, trace.episode_id)
        load_ontology(bare)
        # no interactions in this graph: a valid, if small, narrative
        narrative = build_narrative(bare, trace.episode_id)
        assert narrative.count(DUL.Action) == 1  # the top-level action only


def test_non_empty_outdir_and_unknown_format_are_refused(demo, tmp_path):
    store, _ = demo
    out = tmp_path / "full"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(NeemExportError, match="not an empty folder"):
        write_neem(store, "kitchen-demo", out)
    assert (out / "keep.txt").read_text() == "mine"
    with pytest.raises(NeemExportError, match=r"unknown export format.*bson"):
        write_neem(store, "kitchen-demo", tmp_path / "x", formats=("bson",))
    dump = write_neem(store, "kitchen-demo", out, formats=("ttl",), overwrite=True)
    assert not (out / "keep.txt").exists() and dump.files["ttl"].is_file()


def test_episode_without_start_time_is_refused(demo):
    _, result = demo
    trace = result.kitchen.trace
    writer = EpisodeWriter(trace)
    lines = [x for x in writer.episode_lines() if "startTime" not in x]
    with OxigraphStore() as store:
        load_ontology(store)
        store.replace_graph(episode_graph(trace.episode_id), chunked([lines]))
        with pytest.raises(NeemExportError, match="qs:startTime"):
            build_narrative(store, trace.episode_id)


# --- CLI ----------------------------------------------------------------------------------------


def test_cli_exports_a_demo_episode(tmp_path):
    out = tmp_path / "neem"
    result = CliRunner().invoke(
        main, ["-q", "neem", "kitchen-demo", str(out), "--format", "ttl", "--format", "json"]
    )
    assert result.exit_code == 0, result.output
    assert "NEEM of kitchen-demo" in result.output
    assert result.output.count("ok   check_") == 6
    assert (out / "triples/narrative.ttl").is_file()
    assert not (out / "triples/narrative.nt").exists()
    meta = json.loads((out / "meta.json").read_text())
    assert meta["activity"]["url"] == str(ACT.MakingSandwich)


def test_cli_errors(tmp_path):
    runner = CliRunner()
    bad = runner.invoke(main, ["-q", "neem", "nope", str(tmp_path / "o")])
    assert bad.exit_code != 0 and "is not in the store" in bad.output
    bad = runner.invoke(
        main, ["-q", "neem", "kitchen-demo", str(tmp_path / "o"), "--activity", "x"]
    )
    assert bad.exit_code != 0 and "is not an IRI" in bad.output
