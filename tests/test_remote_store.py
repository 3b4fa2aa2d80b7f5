"""The remote store against a real Virtuoso: the TripleStore interface, configuration and
credentials, idempotent re-export, and the ``export`` / ``query --store URL`` commands."""

from __future__ import annotations

import os
import re
import stat

import pytest
from click.testing import CliRunner
from rdflib import Literal, URIRef
from virtuoso import DBA_PASSWORD, DBA_USER

from kg.base.vocab import STAGING_BASE, episode_graph
from kg.cli import main
from kg.stores.base import GraphExistsError, RdfFormat, RdfSyntaxError, StoreError
from kg.stores.embedded import OxigraphStore
from kg.stores.factory import open_store
from kg.stores.remote import PASSWORD_ENV, USER_ENV, RemoteConfig, SparqlStore, load_config
from kg.stores.remote.chunks import ntriples_chunks

G = "https://w3id.org/scenekg/graph/test-remote-store"
XSD = "http://www.w3.org/2001/XMLSchema#"


def _triples(n: int, offset: int = 0) -> bytes:
    return "".join(
        f'<http://ex.org/s{i}> <http://ex.org/p> "{i * 0.1!r}"^^<{XSD}double> .\n'
        for i in range(offset, offset + n)
    ).encode()


@pytest.fixture
def remote(virtuoso):
    store = SparqlStore(RemoteConfig(virtuoso.auth_url, user=DBA_USER, password=DBA_PASSWORD))
    yield store
    store.drop_graph(G)
    store.close()


def test_replace_select_ask_construct(remote):
    assert remote.replace_graph(G, _triples(10)) == 10
    assert remote.has_graph(G)
    assert G in remote.graphs()
    assert remote.triple_count(G) == 10
    rows = remote.select(
        "SELECT ?o WHERE { $s <http://ex.org/p> ?o }",
        bindings={"s": URIRef("http://ex.org/s3")},
        graphs=[G],
    )
    assert rows == [{"o": Literal("0.30000000000000004", datatype=URIRef(XSD + "double"))}] or (
        float(rows[0]["o"]) == pytest.approx(0.3)
    )
    assert remote.ask("ASK { <http://ex.org/s9> ?p ?o }", graphs=[G])
    assert not remote.ask("ASK { <http://ex.org/s10> ?p ?o }", graphs=[G])
    assert len(remote.construct("CONSTRUCT { ?s ?p ?o } WHERE { ?s ?p ?o }", graphs=[G])) == 10
    assert len(remote.to_rdflib(G)) == 10


def test_replace_is_a_replacement_and_idempotent(remote):
    # the server is shared with tests that interrupt uploads on purpose: only this test's
    # replacements must leave no staging graph behind
    before = set(remote.staging_graphs())
    remote.replace_graph(G, _triples(100))
    assert remote.replace_graph(G, _triples(50, offset=1000)) == 50
    assert remote.triple_count(G) == 50
    for _ in range(2):  # the same export twice: the same triples, no duplicates
        assert remote.replace_graph(G, _triples(50, offset=1000)) == 50
    assert remote.triple_count(G) == 50
    assert set(remote.staging_graphs()) <= before


def test_small_chunks_and_blank_nodes_keep_their_identity(virtuoso):
    store = SparqlStore(
        RemoteConfig(virtuoso.auth_url, user=DBA_USER, password=DBA_PASSWORD, chunk_bytes=200)
    )
    data = _triples(20) + b"_:a <http://ex.org/q> _:b .\n_:b <http://ex.org/q> _:a .\n"
    try:
        assert store.replace_graph(G, data) == 22
        rows = store.select(
            "SELECT ?x ?y WHERE { ?x <http://ex.org/q> ?y . ?y <http://ex.org/q> ?x }",
            graphs=[G],
        )
        assert len(rows) == 2  # one cycle of two nodes, not four unrelated nodes
    finally:
        store.drop_graph(G)


def test_turtle_source_and_empty_source(remote):
    ttl = b"@prefix ex: <http://ex.org/> . ex:a ex:p ex:b , ex:c ."
    assert remote.replace_graph(G, ttl, format=RdfFormat.TURTLE) == 2
    assert remote.replace_graph(G, b"") == 0
    assert not remote.has_graph(G)  # Virtuoso keeps no empty graphs


def test_refuse_existing(remote):
    remote.replace_graph(G, _triples(3))
    with pytest.raises(GraphExistsError, match="already exists"):
        remote.replace_graph(G, _triples(3), refuse_existing=True)


def test_bad_ntriples_names_the_line_and_keeps_the_old_graph(remote):
    before = set(remote.staging_graphs())
    remote.replace_graph(G, _triples(5))
    bad = _triples(3) + b"<http://ex.org/x> <http://ex.org/p> oops .\n"
    with pytest.raises(RdfSyntaxError, match=r"mydata: line"):
        remote.replace_graph(G, bad, source_name="mydata")
    assert remote.triple_count(G) == 5
    assert set(remote.staging_graphs()) <= before


def test_staging_graphs_are_invisible_and_stale_ones_dropped(remote):
    staging = f"{STAGING_BASE}1-deadbeef"  # time stamp 1 ns after the epoch: stale
    remote.update(
        f"INSERT DATA {{ GRAPH <{staging}> {{ <http://ex.org/a> <http://ex.org/b> 1 }} }}"
    )
    assert staging not in remote.graphs()
    assert not remote.select("SELECT ?s WHERE { ?s <http://ex.org/b> ?o }")
    assert remote.drop_stale_staging() == [staging]
    assert staging not in remote.staging_graphs()


def test_credentials_never_shown(virtuoso, tmp_path):
    secret = "s3cr3t-Pa55"
    env = {USER_ENV: "someone", PASSWORD_ENV: secret, "SCENEKG_STORES_CONFIG": str(tmp_path / "x")}
    config = load_config(virtuoso.auth_url, env=env)
    store = SparqlStore(config)
    assert secret not in repr(config) and secret not in str(config)
    assert secret not in repr(store) and secret not in str(store)
    with pytest.raises(StoreError) as info:
        store.graphs()
    assert secret not in str(info.value)
    assert "refused the credentials" in str(info.value)


def test_config_file(virtuoso, tmp_path):
    path = tmp_path / "stores.toml"
    path.write_text(
        f'["{virtuoso.auth_url}"]\nuser = "{DBA_USER}"\npassword = "{DBA_PASSWORD}"\n'
        "timeout_s = 30\n"
    )
    os.chmod(path, stat.S_IRUSR | stat.S_IWUSR | stat.S_IRGRP)
    with pytest.raises(StoreError, match="chmod 600"):
        load_config(virtuoso.auth_url, env={}, config_path=path)
    os.chmod(path, stat.S_IRUSR | stat.S_IWUSR)
    config = load_config(virtuoso.auth_url, env={}, config_path=path)
    assert (config.user, config.timeout_s) == (DBA_USER, 30)
    assert SparqlStore(config).ask("ASK {}")
    path.write_text(f'["{virtuoso.auth_url}"]\nusr = "x"\n')
    with pytest.raises(StoreError, match="unknown setting"):
        load_config(virtuoso.auth_url, env={}, config_path=path)


def test_credentials_in_the_url_are_refused():
    with pytest.raises(StoreError, match="credentials in the store URL") as info:
        open_store("http://dba:topsecret@127.0.0.1:1/sparql")
    assert "topsecret" not in str(info.value)


def test_chunker_keeps_every_line():
    data = _triples(1000) + b"_:x <http://ex.org/p> <http://ex.org/o> ."  # no final newline
    chunks = list(ntriples_chunks([data[:777], data[777:]], RdfFormat.N_TRIPLES, "d", 4096))
    assert sum(c.lines for c in chunks) == 1001
    assert chunks[-1].has_blank_nodes and chunks[-1].line_numbers == [1001]
    assert all(len(c.body) <= 4096 for c in chunks[:-1])
    assert b"".join(c.body for c in chunks[:-1]) == _triples(1000)


def _env(virtuoso) -> dict[str, str]:
    return {USER_ENV: DBA_USER, PASSWORD_ENV: DBA_PASSWORD, "SCENEKG_STORE": ""}


def test_cli_export_then_query_remote(virtuoso, tmp_path):
    local = tmp_path / "local"
    graph = episode_graph("cli-export")
    data = b"".join(
        f"<https://w3id.org/scenekg/data/cli-export/e{i}> "
        f"<https://w3id.org/scenekg/ontology/qs#inEpisode> "
        f"<https://w3id.org/scenekg/data/cli-export/episode> .\n"
        f"<https://w3id.org/scenekg/data/cli-export/e{i}> "
        f"<http://www.w3.org/1999/02/22-rdf-syntax-ns#type> "
        f"<https://w3id.org/scenekg/ontology/qs#PhysicalObject> .\n".encode()
        for i in range(5)
    )
    with OxigraphStore(local) as store:
        store.replace_graph(graph, data)
    runner = CliRunner()
    env = _env(virtuoso)
    for _ in range(2):  # exporting twice gives the same graph
        result = runner.invoke(
            main,
            ["export", "--to", virtuoso.auth_url, "--store", str(local), "cli-export"],
            env=env,
        )
        assert result.exit_code == 0, result.output
        assert "exported 10 triples" in result.output
        assert DBA_PASSWORD not in result.output
    result = runner.invoke(
        main, ["query", "entities", "--store", virtuoso.auth_url, "--format", "csv"], env=env
    )
    assert result.exit_code == 0, result.output
    assert len(re.findall(r"cli-export/e\d,", result.output)) == 5
    remote = SparqlStore(load_config(virtuoso.auth_url, env=env))
    assert remote.triple_count(graph) == 10
    remote.drop_graph(graph)


def test_cli_export_of_a_missing_episode(virtuoso, tmp_path):
    local = tmp_path / "local"
    with OxigraphStore(local):
        pass
    result = CliRunner().invoke(
        main,
        ["export", "--to", virtuoso.auth_url, "--store", str(local), "nope"],
        env=_env(virtuoso),
    )
    assert result.exit_code != 0
    assert "is not in the local store" in result.output
