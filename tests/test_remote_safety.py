"""Data safety of the remote store, against a real Virtuoso and real sockets.

- the connection dies mid-upload (a loopback proxy that cuts it after N bytes): the old graph
  stays, whole; a connection that dies once is retried and the new graph arrives whole;
- the server is SIGKILLed mid-upload or during the switch and restarted on its data directory:
  the graph is the old one or the new one, never a mix;
- unreachable server, wrong URL, wrong credentials, an HTML page, an error page, a timeout, a
  server that refuses updates: each has its own clear error, the CLI exits non-zero, and the
  local store is untouched.
"""

from __future__ import annotations

import contextlib
import http.server
import socket
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from virtuoso import DBA_PASSWORD, DBA_USER, free_port

from kg.base.vocab import episode_graph
from kg.cli import main
from kg.stores.embedded import OxigraphStore
from kg.stores.remote import (
    PASSWORD_ENV,
    USER_ENV,
    BadResponseError,
    EndpointNotFoundError,
    RemoteConfig,
    RemoteStoreError,
    SparqlStore,
    StoreAuthError,
    StoreRejectedError,
    StoreTimeoutError,
    StoreUnreachableError,
)

G = episode_graph("safety")
XSD = "http://www.w3.org/2001/XMLSchema#"


def _triples(n: int, tag: str) -> bytes:
    return "".join(
        f'<http://ex.org/{tag}/s{i}> <http://ex.org/p> "{tag} {i}" .\n' for i in range(n)
    ).encode()


def _tags(store: SparqlStore) -> dict[str, int]:
    """How many triples of each generation ("old"/"new") the graph holds."""
    rows = store.select(
        f"SELECT ?tag (COUNT(*) AS ?n) WHERE {{ GRAPH <{G}> {{ ?s ?p ?o }} "
        'BIND(STRBEFORE(STR(?o), " ") AS ?tag) } GROUP BY ?tag',
        graphs=[],
        native=True,
    )
    return {r["tag"].value: int(r["n"].value) for r in rows}


def _dba(url: str, **options) -> SparqlStore:
    return SparqlStore(RemoteConfig(url, user=DBA_USER, password=DBA_PASSWORD, **options))


class CuttingProxy:
    """A loopback TCP proxy that forwards to ``target_port`` and, once ``cut_after`` bytes
    went from client to server, closes the connection (``cuts`` times; later connections are
    refused while ``down`` is set)."""

    def __init__(self, target_port: int, cut_after: int, cuts: int = 1_000_000) -> None:
        self.target_port = target_port
        self.cut_after = cut_after
        self.cuts_left = cuts
        self.sent = 0
        self.port = free_port()
        self.down = False
        self._server = socket.create_server(("127.0.0.1", self.port))
        self._stop = False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while not self._stop:
            try:
                client, _ = self._server.accept()
            except OSError:
                return
            if self.down:
                client.close()
                continue
            upstream = socket.create_connection(("127.0.0.1", self.target_port))
            threading.Thread(target=self._pipe, args=(client, upstream, True), daemon=True).start()
            threading.Thread(target=self._pipe, args=(upstream, client, False), daemon=True).start()

    def _pipe(self, src: socket.socket, dst: socket.socket, counted: bool) -> None:
        try:
            while data := src.recv(65536):
                if counted and self.cuts_left > 0 and self.sent + len(data) > self.cut_after:
                    self.cuts_left -= 1
                    self.sent = 0
                    for s in (src, dst):
                        s.shutdown(socket.SHUT_RDWR)
                        s.close()
                    return
                if counted:
                    self.sent += len(data)
                dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                with contextlib.suppress(OSError):
                    s.close()

    def close(self) -> None:
        self._stop = True
        self._server.close()


@pytest.fixture
def direct(virtuoso):
    store = _dba(virtuoso.auth_url)
    store.replace_graph(G, _triples(2000, "old"))
    yield store
    store.drop_graph(G)
    store.close()


def test_connection_cut_mid_upload_keeps_the_old_graph(virtuoso, direct):
    proxy = CuttingProxy(virtuoso.http_port, cut_after=300_000)
    proxy.down = False
    base = f"http://127.0.0.1:{proxy.port}"
    store = _dba(base + "/sparql-auth", chunk_bytes=100_000, retries=0)
    try:
        with pytest.raises(StoreUnreachableError, match="nothing was switched in"):
            store.replace_graph(G, _triples(20_000, "new"))
    finally:
        proxy.close()
    assert _tags(direct) == {"old": 2000}


def test_connection_lost_for_good_keeps_the_old_graph(virtuoso, direct):
    proxy = CuttingProxy(virtuoso.http_port, cut_after=300_000)
    store = _dba(
        f"http://127.0.0.1:{proxy.port}/sparql-auth", chunk_bytes=100_000, retries=2, backoff_s=0.05
    )
    original = proxy._pipe

    def pipe_then_down(src, dst, counted):  # after the cut, the network stays down
        original(src, dst, counted)
        if proxy.cuts_left < 1_000_000:
            proxy.down = True

    proxy._pipe = pipe_then_down
    try:
        with pytest.raises(StoreUnreachableError):
            store.replace_graph(G, _triples(20_000, "new"))
    finally:
        proxy.close()
    assert _tags(direct) == {"old": 2000}


def test_a_dropped_connection_is_retried(virtuoso, direct):
    proxy = CuttingProxy(virtuoso.http_port, cut_after=300_000, cuts=1)
    store = _dba(
        f"http://127.0.0.1:{proxy.port}/sparql-auth", chunk_bytes=100_000, retries=3, backoff_s=0.05
    )
    try:
        assert store.replace_graph(G, _triples(20_000, "new")) == 20_000
    finally:
        proxy.close()
    assert proxy.cuts_left == 0  # the cut did happen
    assert _tags(direct) == {"new": 20_000}


def _kill_when(server, condition, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            server.kill()
            return
        time.sleep(0.01)
    raise AssertionError("the condition to kill the server never came")


@pytest.mark.parametrize("moment", ["upload", "switch"])
def test_server_killed_mid_replace(private_virtuoso, moment):
    server = private_virtuoso
    store = _dba(server.auth_url, chunk_bytes=2_000_000, retries=0, timeout_s=60)
    old_n, new_n = 5_000, 200_000
    store.replace_graph(G, _triples(old_n, "old"))
    errors: list[Exception] = []
    watcher = _dba(server.auth_url, retries=0)

    def upload() -> None:
        try:
            store.replace_graph(G, _triples(new_n, "new"))
        except Exception as exc:
            errors.append(exc)

    def staged() -> int:
        try:
            return sum(watcher.triple_count(g) for g in watcher.staging_graphs())
        except RemoteStoreError:
            return -1

    thread = threading.Thread(target=upload)
    thread.start()
    if moment == "upload":
        _kill_when(server, lambda: 0 < staged() < new_n)
    else:
        # The staging graph is complete: the MOVE is about to run or running.
        _kill_when(server, lambda: staged() == new_n)
    thread.join(120)
    server.start()
    tags = _tags(_dba(server.auth_url))
    print(f"\nkilled during {moment}: after restart the graph holds {tags}")
    assert tags in ({"old": old_n}, {"new": new_n}), tags
    if moment == "upload":
        assert errors and isinstance(errors[0], RemoteStoreError)
        assert tags == {"old": old_n}


# -- failing servers ------------------------------------------------------------------------
class _Handler(http.server.BaseHTTPRequestHandler):
    status = 200
    body = b"<html><body><h1>Welcome to nginx!</h1></body></html>"
    content_type = "text/html"

    def _answer(self) -> None:
        length = int(self.headers.get("Content-Length") or 0)
        if length:
            self.rfile.read(length)
        self.send_response(self.status)
        self.send_header("Content-Type", self.content_type)
        self.send_header("Content-Length", str(len(self.body)))
        self.end_headers()
        self.wfile.write(self.body)

    do_GET = do_POST = _answer  # noqa: N815 - http.server's method names

    def log_message(self, *args) -> None:  # keep test output clean
        pass


@pytest.fixture
def fake_server():
    servers = []

    def start(status: int, body: bytes, content_type: str) -> str:
        handler = type(
            "H", (_Handler,), {"status": status, "body": body, "content_type": content_type}
        )
        server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
        return f"http://127.0.0.1:{server.server_address[1]}/sparql"

    yield start
    for server in servers:
        server.shutdown()
        server.server_close()


def test_html_page_instead_of_sparql(fake_server):
    url = fake_server(200, _Handler.body, "text/html")
    with pytest.raises(BadResponseError, match=r"text/html.*not SPARQL JSON results.*nginx"):
        SparqlStore(RemoteConfig(url)).graphs()


def test_error_page(fake_server):
    url = fake_server(
        500, b"<html><h1>Internal Server Error</h1> database is down</html>", "text/html"
    )
    with pytest.raises(RemoteStoreError, match=r"HTTP 500.*database is down") as info:
        SparqlStore(RemoteConfig(url, retries=0)).graphs()
    assert "<h1>" not in str(info.value)


def test_timeout():
    listener = socket.create_server(("127.0.0.1", 0))  # accepts, never answers
    port = listener.getsockname()[1]
    try:
        store = SparqlStore(
            RemoteConfig(f"http://127.0.0.1:{port}/sparql", timeout_s=0.5, retries=0)
        )
        t0 = time.monotonic()
        with pytest.raises(StoreTimeoutError, match=r"no answer within 0.5 s"):
            store.graphs()
        assert time.monotonic() - t0 < 10
    finally:
        listener.close()


def test_unreachable():
    store = SparqlStore(
        RemoteConfig(f"http://127.0.0.1:{free_port()}/sparql", retries=1, backoff_s=0.01)
    )
    with pytest.raises(StoreUnreachableError, match="connection refused"):
        store.graphs()


def test_unknown_host():
    with pytest.raises(StoreUnreachableError, match="unknown host"):
        SparqlStore(RemoteConfig("http://no-such-host.invalid/sparql", retries=0)).graphs()


def test_wrong_url(virtuoso):
    with pytest.raises(EndpointNotFoundError, match=r"HTTP 404.*check the URL's path"):
        SparqlStore(RemoteConfig(virtuoso.base + "/sparkle")).graphs()


def test_wrong_credentials(virtuoso):
    store = SparqlStore(RemoteConfig(virtuoso.auth_url, user=DBA_USER, password="Wr0ng-Pa55"))
    with pytest.raises(StoreAuthError, match="refused the credentials") as info:
        store.graphs()
    assert "Wr0ng-Pa55" not in str(info.value)


def test_missing_credentials(virtuoso):
    with pytest.raises(StoreAuthError, match="needs credentials"):
        SparqlStore(RemoteConfig(virtuoso.auth_url)).graphs()


def test_server_that_rejects_updates(virtuoso):
    store = SparqlStore(RemoteConfig(virtuoso.sparql_url))  # anonymous: read-only
    assert store.ask("ASK {}")
    with pytest.raises(StoreRejectedError, match="may not do this"):
        store.replace_graph(G, _triples(10, "new"))
    with pytest.raises(StoreRejectedError, match="may not do this"):
        store.update(
            "INSERT DATA { GRAPH <http://ex.org/g> { <http://ex.org/a> <http://ex.org/b> 1 } }"
        )


# -- the CLI: non-zero exit, clear message, local store untouched ---------------------------
@pytest.fixture
def local_store(tmp_path) -> Path:
    directory = tmp_path / "local"
    with OxigraphStore(directory) as store:
        store.replace_graph(G, _triples(100, "local"))
    return directory


def _snapshot(directory: Path) -> bytes:
    with OxigraphStore(directory) as store:
        return b"".join(sorted(store.to_rdflib(G).serialize(format="nt").encode().splitlines()))


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("unreachable", "connection refused"),
        ("wrong-url", "HTTP 404"),
        ("wrong-password", "refused the credentials"),
        ("read-only", "may not do this"),
    ],
)
def test_cli_export_failures(virtuoso, local_store, case, message):
    before = _snapshot(local_store)
    url = {
        "unreachable": f"http://127.0.0.1:{free_port()}/sparql",
        "wrong-url": virtuoso.base + "/sparkle",
        "wrong-password": virtuoso.auth_url,
        "read-only": virtuoso.sparql_url,
    }[case]
    password = "Wr0ng-Pa55" if case == "wrong-password" else DBA_PASSWORD
    env = {USER_ENV: DBA_USER, PASSWORD_ENV: password} if case != "read-only" else {}
    env |= {"SCENEKG_STORES_CONFIG": str(local_store / "none.toml")}
    result = CliRunner().invoke(
        main, ["export", "--to", url, "--store", str(local_store), "safety"], env=env
    )
    assert result.exit_code == 1, result.output
    assert message in result.output
    assert "Wr0ng-Pa55" not in result.output
    assert _snapshot(local_store) == before
