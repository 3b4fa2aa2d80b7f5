"""The embedded store: bulk loads, atomic replacement, bound parameters, rdflib interop."""

from __future__ import annotations

import pytest
from rdflib import Literal, URIRef

from kg.base.vocab import STAGING_BASE
from kg.stores.base import GraphExistsError, QuerySyntaxError, RdfSyntaxError
from kg.stores.embedded import OxigraphStore
from kg.stores.factory import open_store

G = "https://example.org/graph/a"
NT_OLD = b"<https://e.org/s> <https://e.org/p> <https://e.org/old> .\n"
NT_NEW = b"".join(b'<https://e.org/s%d> <https://e.org/p> "v%d" .\n' % (i, i) for i in range(1000))


@pytest.fixture
def store():
    return OxigraphStore()


def test_replace_graph_counts_and_replaces(store):
    assert store.replace_graph(G, NT_OLD) == 1
    assert store.replace_graph(G, NT_NEW) == 1000
    assert store.triple_count(G) == 1000
    assert not store.ask("ASK { ?s ?p <https://e.org/old> }")


def test_streamed_chunks_load_like_one_document(store):
    chunks = [NT_NEW[i : i + 777] for i in range(0, len(NT_NEW), 777)]
    assert store.replace_graph(G, iter(chunks)) == 1000


def test_failed_load_leaves_old_graph_and_no_staging(store):
    store.replace_graph(G, NT_OLD)
    broken = NT_NEW + b"<https://e.org/s> <https://e.org/p> .\n"
    with pytest.raises(RdfSyntaxError, match=r"line 1001"):
        store.replace_graph(G, broken, source_name="broken.nt")
    assert store.triple_count(G) == 1
    assert store.ask("ASK { ?s ?p <https://e.org/old> }")
    assert not any(g.startswith(STAGING_BASE) for g in store.graphs())
    assert store.graphs() == [G]


def test_refuse_existing(store):
    store.replace_graph(G, NT_OLD)
    with pytest.raises(GraphExistsError):
        store.replace_graph(G, NT_NEW, refuse_existing=True)
    assert store.triple_count(G) == 1


def test_bindings_are_terms_not_text(store):
    store.replace_graph(G, NT_NEW)
    rows = store.select("SELECT ?s WHERE { ?s ?p $v }", bindings={"v": Literal("v7")})
    assert rows == [{"s": URIRef("https://e.org/s7")}]
    # A value that tries to close the string and inject a pattern stays one literal.
    evil = 'v7" } UNION { ?s ?p ?o } #'
    assert store.select("SELECT ?s WHERE { ?s ?p $v }", bindings={"v": evil}) == []
    with pytest.raises(ValueError, match="not a valid IRI"):
        store.select("SELECT ?s WHERE { ?s ?p $v }", bindings={"v": URIRef("https://e.org/> ?x")})


def test_bindings_reach_into_sub_selects(store):
    store.replace_graph(G, NT_NEW)
    q = "SELECT ?s WHERE { { SELECT ?s WHERE { ?s ?p ?o FILTER(?o = $v) } } }"
    assert store.select(q, bindings={"v": "v3"}) == [{"s": URIRef("https://e.org/s3")}]


def test_query_forms_and_syntax_errors(store):
    store.replace_graph(G, NT_OLD)
    graph = store.construct("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }")
    assert len(graph) == 1
    store.update(f"INSERT DATA {{ GRAPH <{G}> {{ <https://e.org/a> <https://e.org/b> 1 }} }}")
    assert store.triple_count(G) == 2
    with pytest.raises(QuerySyntaxError):
        store.select("SELECT * WHERE { ?s ?p }")


def test_queries_see_only_the_graphs_asked_for(store):
    store.replace_graph(G, NT_OLD)
    store.replace_graph("https://example.org/graph/b", NT_NEW)
    assert len(store.select("SELECT ?s WHERE { ?s ?p ?o }", graphs=[G])) == 1
    assert len(store.select("SELECT ?s WHERE { ?s ?p ?o }")) == 1001


def test_rdflib_interop(store):
    store.replace_graph(G, NT_NEW)
    graph = store.to_rdflib(G)
    assert len(graph) == 1000
    assert (URIRef("https://e.org/s1"), URIRef("https://e.org/p"), Literal("v1")) in graph


def test_on_disk_store_persists_and_drops_stale_staging(tmp_path):
    with open_store(tmp_path / "kg") as store:
        store.replace_graph(G, NT_OLD)
        # A staging graph as an interrupted load would leave it.
        store.update(
            f"INSERT DATA {{ GRAPH <{STAGING_BASE}dead> {{ <https://e.org/x> "
            "<https://e.org/y> <https://e.org/z> } }"
        )
    with open_store(tmp_path / "kg") as store:
        assert store.graphs() == [G]
        assert store.triple_count() == 1


def test_failed_first_load_leaves_no_graph(store):
    broken = NT_NEW + b"<https://e.org/s> <https://e.org/p> .\n"
    with pytest.raises(RdfSyntaxError):
        store.replace_graph(G, broken)
    assert store.graphs() == []
    assert store.triple_count() == 0


def test_a_graph_under_a_loading_marker_is_invisible_and_dropped_on_reopen(tmp_path):
    # What a crash in the middle of a first load leaves behind: the marker and part of the data.
    import pyoxigraph as ox

    from kg.stores.embedded import LOADING_MARKER

    with open_store(tmp_path / "kg") as store:
        store.replace_graph("https://example.org/graph/kept", NT_OLD)
        raw = store._store
        raw.add(ox.Quad(ox.NamedNode(G), LOADING_MARKER, ox.Literal("t"), ox.DefaultGraph()))
        raw.bulk_load(
            input=NT_NEW[:5000].rsplit(b"\n", 1)[0] + b"\n",
            format=ox.RdfFormat.N_TRIPLES,
            to_graph=ox.NamedNode(G),
        )
        del raw  # the RocksDB lock goes with the last reference
        assert store.graphs() == ["https://example.org/graph/kept"]
        assert not store.ask('ASK { ?s ?p "v1" }')
    with open_store(tmp_path / "kg") as store:
        assert store.graphs() == ["https://example.org/graph/kept"]
        assert store.triple_count() == 1


_KILLED_LOADER = """
import sys
from kg.stores.factory import open_store
def chunks():
    for i in range(400):
        yield b"".join(b'<https://e.org/s%d> <https://e.org/p> "%d" .\\n' % (i * 5000 + j, j)
                       for j in range(5000))
        if i == 20:
            print("loading", flush=True)
with open_store(sys.argv[1]) as store:
    store.replace_graph(sys.argv[2], chunks())
print("done", flush=True)
"""


@pytest.mark.slow
@pytest.mark.parametrize("existing", [False, True], ids=["first-load", "replacement"])
def test_killing_a_load_leaves_the_old_graph_or_none(tmp_path, existing):
    import subprocess
    import sys

    location = tmp_path / "kg"
    if existing:
        with open_store(location) as store:
            store.replace_graph(G, NT_OLD)
    proc = subprocess.Popen(
        [sys.executable, "-c", _KILLED_LOADER, str(location), G], stdout=subprocess.PIPE
    )
    assert proc.stdout.readline().strip() == b"loading"
    proc.kill()
    proc.wait(timeout=30)
    with open_store(location) as store:
        if existing:
            assert store.graphs() == [G] and store.triple_count(G) == 1
        else:
            assert store.graphs() == []
        assert store.triple_count() == (1 if existing else 0)


def test_update_binds_parameters_as_terms(store):
    store.replace_graph(G, NT_OLD)
    store.update(
        f"INSERT {{ GRAPH <{G}> {{ ?s <https://e.org/note> $note }} }} "
        f"WHERE {{ GRAPH <{G}> {{ ?s ?p $old }} }}",
        bindings={"note": 'x" } ; DROP ALL ; #', "old": URIRef("https://e.org/old")},
    )
    rows = store.select("SELECT ?n WHERE { ?s <https://e.org/note> ?n }")
    assert rows == [{"n": Literal('x" } ; DROP ALL ; #')}]
    assert store.triple_count(G) == 2
