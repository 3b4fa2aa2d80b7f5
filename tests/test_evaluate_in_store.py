"""`scenekg evaluate`: definitions evaluated over an episode already in the store.

The demo's two episodes are grounded once into a real embedded store on disk; each test works
on a copy of it. The read-back (``queries/episode/``, ``kg.rdf.readback``) must be the exact
inverse of the writers, the occurrences written must be those the engine derives from the
in-memory facts of the same episode, grounded in the nodes already in the graph, and evaluating
twice must add nothing.
"""

from __future__ import annotations

import hashlib
import shutil

import pytest
from click.testing import CliRunner
from rdflib import URIRef

from kg.base.vocab import QS, episode_base, episode_graph
from kg.cli import main
from kg.demo import run_demo
from kg.grounding.rules.interactions import evaluate
from kg.pipeline.episode import definition_roles
from kg.pipeline.evaluate import evaluate_in_store, read_episode
from kg.pipeline.rules_files import load_rules
from kg.rdf.readback import fact_key
from kg.stores.base import RdfSyntaxError
from kg.stores.embedded import OxigraphStore

EX = "http://example.org/user#"
PROV = "http://www.w3.org/ns/prov#"
SPDX = "http://spdx.org/rdf/terms#"

#: New interactions over shipped fluents (a hand touching an object while it moves up; a
#: person inside a corridor), over shipped interactions (a pick-up then a put-down of the same
#: object) and over a derived fluent (passing through in the robot's direction).
USER_RULES = """
@prefix act: <https://w3id.org/scenekg/ontology/activities#> .
@prefix ex: <http://example.org/user#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix qs: <https://w3id.org/scenekg/ontology/qs#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .

ex:Lift a owl:Class ; rdfs:subClassOf qs:Interaction ; rdfs:label "lift"@en .
ex:LiftDefinition a act:InteractionDefinition ;
    act:defines ex:Lift ;
    act:roleBinding [ act:role qs:agent ; act:variable "P" ; act:position 0 ] ,
        [ act:role qs:patient ; act:variable "O" ; act:position 1 ] ;
    act:variableConstraint [ act:variable "H" ; act:variableClass act:Hand ] ,
        [ act:variable "H" ; act:partOfVariable "P" ] ,
        [ act:variable "P" ; act:variableClass qs:Person ] ;
    act:condition [ act:conditionName "touch" ; act:factType qs:Touches ;
            act:argument [ act:role qs:subject ; act:variable "H" ] ,
                [ act:role qs:object ; act:variable "O" ] ] ,
        [ act:conditionName "up" ; act:factType act:MovingUp ;
            act:argument [ act:role qs:subject ; act:variable "O" ] ] ;
    act:temporalConstraint [ act:first "up" ; act:second "touch" ;
        act:allenRelation qs:During , qs:Starts , qs:Finishes , qs:Equals ] ;
    act:beginsWith "up" ; act:endsWith "up" .

ex:Relocate a owl:Class ; rdfs:subClassOf qs:Interaction ; rdfs:label "relocate"@en .
ex:RelocateDefinition a act:InteractionDefinition ;
    act:defines ex:Relocate ;
    act:roleBinding [ act:role qs:agent ; act:variable "P" ; act:position 0 ] ,
        [ act:role qs:patient ; act:variable "O" ; act:position 1 ] ;
    act:condition [ act:conditionName "up" ; act:factType act:PickUp ;
            act:argument [ act:role qs:agent ; act:variable "P" ] ,
                [ act:role qs:patient ; act:variable "O" ] ] ,
        [ act:conditionName "down" ; act:factType act:PutDown ;
            act:argument [ act:role qs:agent ; act:variable "P" ] ,
                [ act:role qs:patient ; act:variable "O" ] ] ;
    act:temporalConstraint [ act:first "up" ; act:second "down" ;
        act:allenRelation qs:Before , qs:Meets , qs:Overlaps ; act:maxGapFrames 90 ] ;
    act:beginsWith "up" ; act:endsWith "down" .

ex:InCorridor a owl:Class ; rdfs:subClassOf qs:Interaction ; rdfs:label "in a corridor"@en .
ex:InCorridorDefinition a act:InteractionDefinition ;
    act:defines ex:InCorridor ;
    act:roleBinding [ act:role qs:agent ; act:variable "P" ; act:position 0 ] ,
        [ act:role qs:place ; act:variable "C" ; act:position 1 ] ;
    act:variableConstraint [ act:variable "P" ; act:variableClass qs:Person ] ,
        [ act:variable "C" ; act:variableClass act:Corridor ] ;
    act:condition [ act:conditionName "in" ; act:factType qs:ProperPart ;
            act:argument [ act:role qs:subject ; act:variable "P" ] ,
                [ act:role qs:object ; act:variable "C" ] ] ;
    act:beginsWith "in" ; act:endsWith "in" .

ex:WalkAhead a owl:Class ; rdfs:subClassOf qs:Interaction ;
    rdfs:label "walking ahead of the robot"@en .
ex:WalkAheadDefinition a act:InteractionDefinition ;
    act:defines ex:WalkAhead ;
    act:roleBinding [ act:role qs:agent ; act:variable "Q" ; act:position 0 ] ,
        [ act:role qs:place ; act:variable "C" ; act:position 1 ] ;
    act:condition [ act:conditionName "pass" ; act:factType act:PassingInPlannedDirection ;
            act:argument [ act:role qs:subject ; act:variable "Q" ] ,
                [ act:role qs:object ; act:variable "C" ] ] ;
    act:beginsWith "pass" ; act:endsWith "pass" .
"""
USER_CLASSES = {EX + name for name in ("Lift", "Relocate", "InCorridor", "WalkAhead")}


@pytest.fixture(scope="module")
def grounded(tmp_path_factory):
    """The demo's episodes grounded into an on-disk store (closed), with the in-memory result."""
    folder = tmp_path_factory.mktemp("evaluate")
    store = OxigraphStore(folder / "kg")
    result = run_demo(store)
    store.close()
    return folder / "kg", result


@pytest.fixture
def store_dir(grounded, tmp_path):
    """A fresh copy of the grounded store, for a test that writes to it."""
    copy = tmp_path / "kg"
    shutil.copytree(grounded[0], copy)
    return copy


@pytest.fixture
def rules_file(tmp_path):
    path = tmp_path / "user rules.ttl"  # a space in the name: the path is recorded as an IRI
    path.write_text(USER_RULES, encoding="utf-8")
    return path


def _run(*args: str):
    return CliRunner().invoke(main, ["--quiet", *args], env={"SCENEKG_STORE": ""})


def _named(facts, entities, row):
    """A fact by names, not indices: (type, argument names, begin, end, open)."""
    t, args, b, e, o = fact_key(facts, row)
    return (t, tuple(entities.names[a] for a in args if a >= 0), b, e, o)


@pytest.mark.parametrize("which", ["kitchen", "navigation"])
def test_the_read_back_is_the_exact_inverse_of_the_writers(grounded, which):
    path, result = grounded
    episode = getattr(result, which)
    rules = load_rules([]).rules
    with OxigraphStore(path) as store:
        stored = read_episode(store, episode.trace.episode_id, definition_roles(rules))
    assert stored.info.frame_rate == episode.trace.frame_rate
    assert stored.info.n_frames == episode.trace.n_frames
    mem = episode.entities
    # every entity a fact refers to, with its class and whole (a map's rooms included)
    for k, name in enumerate(stored.entities.names):
        i = mem.index(name)
        assert stored.entities.classes[k] == mem.classes[i]
        whole = stored.entities.part_of[k]
        assert (mem.names[mem.part_of[i]] if mem.part_of[i] >= 0 else None) == (
            stored.entities.names[whole] if whole >= 0 else None
        )

    def table(facts, entities):
        return sorted(
            (*_named(facts, entities, r), int(facts.fact_id[r])) for r in range(len(facts))
        )

    # the facts the definitions ran on, ids (so nodes) included; open ones end at the data's end
    assert table(stored.inputs, stored.entities) == table(episode.facts, mem)
    assert any(stored.inputs.open_end) and all(
        stored.inputs.end[stored.inputs.open_end] == episode.trace.n_frames
    )
    # and what was derived from them, each with the id of its node
    assert table(stored.derived, stored.entities) == table(episode.evaluation.derived, mem)
    assert stored.skipped == 0


def _stored_occurrences(store, episode_id):
    """The user classes' occurrence nodes in the graph: node → (type, names, b, e, open)."""
    base = episode_base(episode_id)
    rows = store.select(
        f"""PREFIX qs: <{QS}>
        SELECT ?node ?type ?agent ?second ?b ?e ?open WHERE {{
          GRAPH $graph {{
            ?node qs:occursIn ?iv ; a ?type .
            FILTER(STRSTARTS(STR(?type), "{EX}"))
            ?node qs:agent ?agent .
            OPTIONAL {{ ?node qs:patient ?second }} OPTIONAL {{ ?node qs:place ?second }}
            ?iv qs:beginFrame ?b .
            OPTIONAL {{ ?iv qs:endFrame ?e }}
            BIND(EXISTS {{ ?iv a qs:OpenInterval }} AS ?open)
          }}
        }}""",
        bindings={"graph": URIRef(episode_graph(episode_id))},
    )

    def name(iri):
        text = str(iri)
        return text[len(base) :] if text.startswith(base) else text.rsplit("/", 1)[-1]

    return {
        str(r["node"]): (
            str(r["type"]),
            (name(r["agent"]), name(r["second"])),
            int(r["b"]),
            None if r["e"] is None else int(r["e"]),
            r["open"].toPython(),
        )
        for r in rows
    }


def _grounding(store, episode_id):
    rows = store.select(
        f"SELECT ?node ?source WHERE {{ GRAPH $graph {{ ?node <{QS.groundedIn}> ?source . "
        f'FILTER(STRSTARTS(STR(?node), "{episode_base(episode_id)}interaction/")) }} }}',
        bindings={"graph": URIRef(episode_graph(episode_id))},
    )
    out: dict[str, set[str]] = {}
    for r in rows:
        out.setdefault(str(r["node"]), set()).add(str(r["source"]))
    return out


@pytest.mark.parametrize("which", ["kitchen", "navigation"])
def test_evaluate_writes_what_the_engine_derives_in_memory(grounded, store_dir, rules_file, which):
    _, result = grounded
    episode = getattr(result, which)
    episode_id = episode.trace.episode_id
    with OxigraphStore(store_dir) as store:
        before = _grounding(store, episode_id)
        shipped = read_episode(store, episode_id, definition_roles(load_rules([]).rules))
    nodes_before = {shipped.fact_iri(fid) for fid in shipped.kinds}
    out = _run(
        "evaluate", "--episode", episode_id, "--rules", str(rules_file), "--store", str(store_dir)
    )
    assert out.exit_code == 0, out.output
    # what the engine derives from the in-memory facts of the same episode
    loaded = load_rules([rules_file])
    mem = evaluate(loaded.rules, episode.facts, episode.entities)
    rows = [
        r for r in range(len(mem.derived)) if mem.derived.types[mem.derived.type[r]] in USER_CLASSES
    ]
    assert rows, "the user definitions find nothing in this episode; choose better ones"
    expected = {}
    for r in rows:
        t, names, b, e, is_open = _named(mem.derived, episode.entities, r)
        expected[(t, names, b, None if is_open else e, is_open)] = r
    with OxigraphStore(store_dir) as store:
        written = _stored_occurrences(store, episode_id)
        grounding = _grounding(store, episode_id)
    assert sorted(written.values()) == sorted(expected)
    for cls in {k[0] for k in expected}:
        n = sum(1 for k in expected if k[0] == cls)
        assert f"  {cls.rsplit('#', 1)[1]} {n}" in out.output
    # the grounding links point at the nodes already in the graph that the engine matched:
    # input fluents keep their ids (so their nodes); a derived fact is found by what it is
    node_of_derived = {
        _named(shipped.derived, shipped.entities, k): shipped.fact_iri(shipped.derived.fact_id[k])
        for k in range(len(shipped.derived))
    }
    derived_row = {int(f): k for k, f in enumerate(mem.derived.fact_id.tolist())}
    g = mem.grounding
    base = episode_base(episode_id)
    for node, key in written.items():
        fid = int(mem.derived.fact_id[expected[key]])
        want = set()
        for s in g.source[g.derived == fid].tolist():
            if s in derived_row:
                want.add(node_of_derived[_named(mem.derived, episode.entities, derived_row[s])])
            else:
                want.add(f"{base}fluent/{s}")
        assert grounding[node] == want, key
        assert want <= nodes_before  # every link names a node that was there before
    # nothing that was there changed
    assert all(grounding[n] == s for n, s in before.items())


def test_evaluating_twice_adds_nothing(store_dir, rules_file):
    args = (
        "evaluate",
        "--episode",
        "kitchen-demo",
        "--rules",
        str(rules_file),
        "--store",
        str(store_dir),
    )
    first = _run(*args)
    assert first.exit_code == 0, first.output
    with OxigraphStore(store_dir) as store:
        count = store.triple_count(episode_graph("kitchen-demo"))
        nodes = _stored_occurrences(store, "kitchen-demo")
    second = _run(*args)
    assert second.exit_code == 0, second.output
    assert "0 new occurrence(s)" in second.output and "nothing new" in second.output
    assert f"{len(nodes)} already in the graph" in second.output
    with OxigraphStore(store_dir) as store:
        assert store.triple_count(episode_graph("kitchen-demo")) == count
        assert _stored_occurrences(store, "kitchen-demo") == nodes
    # the API says the same
    with OxigraphStore(store_dir) as store:
        again = evaluate_in_store(store, "kitchen-demo", [rules_file])
    assert again.triples == 0 and again.activity is None and len(again.written) == 0
    assert sum(again.existing.values()) == len(nodes)


def test_the_provenance_names_the_rules_files_their_hash_the_time_and_the_command(
    store_dir, rules_file
):
    out = _run(
        "evaluate",
        "--episode",
        "kitchen-demo",
        "--rules",
        str(rules_file),
        "--store",
        str(store_dir),
    )
    assert out.exit_code == 0, out.output
    digest = hashlib.sha256(rules_file.read_bytes()).hexdigest()
    with OxigraphStore(store_dir) as store:
        rows = store.select(
            f"""PREFIX prov: <{PROV}> PREFIX spdx: <{SPDX}>
            PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
            SELECT DISTINCT ?activity ?location ?hash ?started ?ended ?command WHERE {{
              GRAPH $graph {{
                ?node a <{EX}Lift> ; prov:wasGeneratedBy ?activity .
                ?activity a prov:Activity ; prov:used ?file , $definition ;
                    prov:startedAtTime ?started ; prov:endedAtTime ?ended ; rdfs:comment ?command .
                ?file a prov:Entity ; prov:atLocation ?location ; spdx:checksum ?c .
                ?c spdx:algorithm spdx:checksumAlgorithm_sha256 ; spdx:checksumValue ?hash .
              }}
            }}""",
            bindings={
                "graph": URIRef(episode_graph("kitchen-demo")),
                "definition": URIRef(EX + "LiftDefinition"),
            },
        )
    assert len(rows) == 1, rows
    (row,) = rows
    assert str(row["hash"]) == digest
    assert str(row["location"]) == rules_file.resolve().as_uri()
    assert row["started"].toPython() <= row["ended"].toPython()
    assert str(row["command"]).startswith("scenekg evaluate --episode kitchen-demo --rules ")
    assert "/derivation/evaluate/" in str(row["activity"])
    assert digest[:12] in out.output


def test_an_unknown_episode_is_named_with_how_to_list_them(store_dir, rules_file):
    out = _run(
        "evaluate",
        "--episode",
        "kitchen-dmeo",
        "--rules",
        str(rules_file),
        "--store",
        str(store_dir),
    )
    assert out.exit_code == 1
    assert "episode 'kitchen-dmeo' is not in the store" in out.output
    assert "kitchen-demo, navigation-demo" in out.output
    assert "scenekg query episodes" in out.output
    assert "Traceback" not in out.output and isinstance(out.exception, SystemExit)
    listed = _run("query", "episodes", "--store", str(store_dir), "--format", "csv")
    assert listed.exit_code == 0 and "graph/kitchen-demo" in listed.output


def test_bad_rules_files_for_evaluate_are_one_line_errors(store_dir, tmp_path):
    bad = tmp_path / "bad.ttl"
    bad.write_text("this is { not turtle", encoding="utf-8")
    for path in (tmp_path / "missing.ttl", bad):
        out = _run(
            "evaluate", "--episode", "kitchen-demo", "--rules", str(path), "--store", str(store_dir)
        )
        assert out.exit_code == 1
        assert out.output.startswith(f"Error: rules file {path}")
        assert out.output.count("\n") == 1 and "Traceback" not in out.output


def test_add_to_graph_is_atomic(tmp_path):
    graph = "https://w3id.org/scenekg/graph/add-test"
    with OxigraphStore(tmp_path / "kg") as store:
        store.replace_graph(graph, "<http://ex.org/a> <http://ex.org/p> <http://ex.org/b> .")
        n = store.add_to_graph(
            graph,
            [
                b"<http://ex.org/a> <http://ex.org/p> <http://ex.org/c> .\n",
                b"<http://ex.org/a> <http://ex.org/p> <http://ex.org/b> .\n",
            ],
        )
        assert n == 2 and store.triple_count(graph) == 2
        with pytest.raises(RdfSyntaxError, match="nothing was loaded"):
            store.add_to_graph(
                graph,
                [b"<http://ex.org/a> <http://ex.org/p> <http://ex.org/d> .\n", b"oops .\n"],
            )
        assert store.triple_count(graph) == 2
        assert store.graphs() == [graph]  # no staging graph left behind


def test_add_to_graph_and_evaluate_on_a_remote_store(virtuoso, grounded, rules_file):
    """The same questions and the same atomic add on Virtuoso: the episode is exported there,
    evaluated there, and the remote result equals the embedded one."""
    from virtuoso import DBA_PASSWORD, DBA_USER

    from kg.stores.embedded import local_graph_ntriples
    from kg.stores.remote import RemoteConfig, SparqlStore

    path, _ = grounded
    graph = episode_graph("kitchen-demo")
    data, _ = local_graph_ntriples(path, graph)
    remote = SparqlStore(RemoteConfig(virtuoso.auth_url, user=DBA_USER, password=DBA_PASSWORD))
    try:
        remote.replace_graph(graph, data)
        before = remote.triple_count(graph)
        result = evaluate_in_store(remote, "kitchen-demo", [rules_file])
        assert result.triples > 0 and remote.triple_count(graph) == before + result.triples
        with OxigraphStore() as embedded:
            embedded.replace_graph(graph, data)
            mine = evaluate_in_store(embedded, "kitchen-demo", [rules_file])
            links = _grounding(embedded, "kitchen-demo")
        assert result.new == mine.new and result.iris == mine.iris
        assert _grounding(remote, "kitchen-demo") == links
        again = evaluate_in_store(remote, "kitchen-demo", [rules_file])
        assert again.triples == 0 and remote.triple_count(graph) == before + result.triples
    finally:
        remote.drop_graph(graph)
        remote.close()
