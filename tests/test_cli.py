"""The ``scenekg`` command line, run for real (in-process with click, and as a script)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from kg.base.vocab import QS
from kg.cli import main


@pytest.fixture
def run():
    runner = CliRunner()

    def invoke(*args: str, env: dict | None = None):
        return runner.invoke(main, ["--quiet", *args], env={"SCENEKG_STORE": "", **(env or {})})

    return invoke


def test_help_lists_the_subcommands(run):
    result = run("--help")
    assert result.exit_code == 0
    for command in ("demo", "load", "query", "validate"):
        assert command in result.output


def test_demo_prints_interactions_grounding_and_poss_at(run, tmp_path):
    result = run("demo", "--timeline-dir", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "act:ReachFor  agent person_1  patient bread_1" in result.output
    assert "← qs:Approaching(person_1/right_hand, bread_1)" in result.output
    assert "t = 6 s: yes (excused)" in result.output
    assert "t = 19 s: NO (blocked)" in result.output
    pictures = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pictures == ["kitchen-demo-timeline.png", "navigation-demo-timeline.png"]


def test_demo_store_then_query_it(run, tmp_path):
    store = str(tmp_path / "kg")
    assert run("demo", "--store", store, "--no-timeline").exit_code == 0
    result = run(
        "query",
        "contact_intervals",
        "--store",
        store,
        "--param",
        "subject=data:kitchen-demo/person_1/right_hand",
        "--param",
        "object=data:kitchen-demo/bread_1",
        "--format",
        "json",
    )
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)
    touches = {(r["beginFrame"], r["endFrame"]) for r in rows if r["relation"].endswith("Touches")}
    assert touches == {("48", "140")}


def test_query_without_store_asks_the_demo(run):
    result = run("query", "holds_at", "--param", "t=2.0", "--format", "csv")
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert lines[0].startswith("relation,subject,object")
    touching = [line for line in lines if line.startswith(str(QS.Touches))]
    assert len(touching) == 1 and "person_1/right_hand" in touching[0]


def test_query_list(run):
    result = run("query", "--list")
    assert result.exit_code == 0
    assert "holds_at" in result.output and "--param t=<time>" in result.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("query", "holds_at", "--param", "when=3"), "has no parameter when"),
        (("query", "holds_at"), "needs --param t="),
        (("query", "holds_at", "--param", "t=soon"), "cannot use 'soon'"),
        (
            ("query", "contact_intervals", "-p", "subject=data:nobody", "-p", "object=qs:Contact"),
            "unknown IRI",
        ),
        (("query", "no_such_question"), "no query called"),
    ],
)
def test_query_argument_errors_are_reported(run, args, message):
    result = run(*args)
    assert result.exit_code != 0
    assert message in result.output


def test_query_file_errors_name_file_and_position(run, tmp_path):
    bad_prefix = tmp_path / "bad_prefix.rq"
    bad_prefix.write_text("# Question: x?\nSELECT ?s WHERE {\n  ?s foo:p ?o }\n")
    result = run("query", str(bad_prefix))
    assert result.exit_code != 0
    assert f"{bad_prefix}:3:6: unknown prefix 'foo:'" in result.output
    bad_syntax = tmp_path / "bad_syntax.rq"
    bad_syntax.write_text("# Question: x?\nSELECT ?s WHERE {\n  ?s ?p }\n")
    result = run("query", str(bad_syntax))
    assert result.exit_code != 0
    assert f"{bad_syntax}:3:" in result.output


def test_load_malformed_turtle_names_file_and_line(run, tmp_path):
    bad = tmp_path / "bad.ttl"
    bad.write_text("@prefix ex: <https://e.org/> .\nex:a ex:b ex:c .\nex:a ex:b .\n")
    result = run("load", str(bad), "--episode", "x", "--store", str(tmp_path / "kg"))
    assert result.exit_code != 0
    assert str(bad) in result.output and "line 3" in result.output


def test_load_replaces_or_refuses(run, tmp_path):
    store = str(tmp_path / "kg")
    data = tmp_path / "a.ttl"
    data.write_text("@prefix ex: <https://e.org/> .\nex:a ex:b ex:c , ex:d .\n")
    assert "loaded 2 triples" in run("load", str(data), "--episode", "e1", "--store", store).output
    data.write_text("@prefix ex: <https://e.org/> .\nex:a ex:b ex:c .\n")
    assert "loaded 1 triples" in run("load", str(data), "--episode", "e1", "--store", store).output
    refused = run("load", str(data), "--episode", "e1", "--store", store, "--refuse-existing")
    assert refused.exit_code != 0 and "already exists" in refused.output


def test_load_rejects_a_bad_episode_id(run, tmp_path):
    data = tmp_path / "a.ttl"
    data.write_text("<https://e.org/a> <https://e.org/b> <https://e.org/c> .\n")
    result = run("load", str(data), "--episode", "a b>c")
    assert result.exit_code != 0 and "not usable in an IRI" in result.output


def test_validate_a_malformed_file(run, tmp_path):
    bad = tmp_path / "bad.ttl"
    bad.write_text("@prefix ex: <https://e.org/> .\nex:a ex:b .\n")
    result = run("validate", str(bad), "--no-reasoner")
    assert result.exit_code != 0
    assert f"{bad}:2:" in result.output


@pytest.mark.slow
def test_validate_the_shipped_ontology(run):
    if shutil.which("java") is None:
        pytest.skip("HermiT needs Java; `apt-get install default-jre-headless`")
    result = run("validate")
    assert result.exit_code == 0, result.output
    assert "HermiT: consistent, 0 unsatisfiable classes" in result.output


def test_installed_console_script_runs_outside_the_checkout(tmp_path):
    script = Path(sys.executable).with_name("scenekg")
    if not script.exists():
        pytest.skip("the scenekg console script is not installed in this environment")
    out = subprocess.run(
        [str(script), "--quiet", "demo", "--no-timeline"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert "act:ReachFor" in out.stdout
