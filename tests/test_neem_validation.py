"""NEEM validation (issue #7, part 3): KnowRob's requirements as ASK checks, HermiT consistency
with SOMA/DUL, and the OWL 2 DL profile (OWL API) of the export.

The checks must pass on the demo episodes' exports and fail, each for its own reason, on
deliberately broken copies. SOMA/DUL are research-licence data in ../shared; those tests skip
when it is absent.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
import rdflib
from owlapi_tools import write_catalog
from rdflib import RDF, Literal, URIRef
from rdflib.namespace import XSD

from kg.base.vocab import ACT
from kg.demo import run_demo
from kg.neem.layout import write_neem
from kg.neem.narrative import DUL, SOMA
from kg.neem.validate import (
    NeemValidationError,
    check_dump,
    check_narrative,
    hermit_consistency,
    neem_checks,
    soma_files,
)
from kg.stores.embedded import OxigraphStore

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SOMA_RDFXML = SHARED / "ontologies" / "soma" / "rdfxml"

ALL_CHECKS = {
    "check_actions_have_participants",
    "check_actions_have_tasks",
    "check_actions_have_time_intervals",
    "check_episode_settings",
    "check_participants_have_roles",
    "check_subactions_linked",
}


@pytest.fixture(scope="module")
def dumps(tmp_path_factory):
    store = OxigraphStore()
    run_demo(store)
    out = tmp_path_factory.mktemp("neem")
    result = {
        "kitchen-demo": write_neem(
            store,
            "kitchen-demo",
            out / "kitchen",
            activity=str(ACT.MakingSandwich),
            environment_class=str(SOMA.Kitchen),
        ),
        "navigation-demo": write_neem(
            store, "navigation-demo", out / "navigation", activity=str(ACT.IndoorRobotNavigation)
        ),
    }
    store.close()
    return result


def _failed(graph: rdflib.Graph) -> set[str]:
    return {r.name for r in check_narrative(graph) if not r.passed}


def test_the_checks_are_the_shipped_ask_queries():
    assert {q.name for q in neem_checks()} == ALL_CHECKS
    assert all(q.form == "ASK" for q in neem_checks())


@pytest.mark.parametrize("episode", ["kitchen-demo", "navigation-demo"])
def test_demo_exports_meet_every_requirement(dumps, episode):
    results = check_dump(dumps[episode].path)
    assert {r.name for r in results} == ALL_CHECKS
    assert all(r.passed for r in results), [str(r) for r in results if not r.passed]


def _copy(dumps) -> tuple[rdflib.Graph, str]:
    narrative = dumps["kitchen-demo"].narrative
    graph = rdflib.Graph()
    graph += narrative.graph
    return graph, narrative.episode_iri.removesuffix("episode")


def _action(base: str) -> URIRef:
    return URIRef(base + "interaction/115")  # reach for the bread


def _drop_tasks(g, base):
    g.remove((_action(base), DUL.executesTask, None))


def _untype_task(g, base):
    task = g.value(_action(base), DUL.executesTask)
    for cls in list(g.objects(task, RDF.type)):
        if cls != rdflib.OWL.NamedIndividual:
            g.remove((task, RDF.type, cls))


def _drop_interval(g, base):
    g.remove((_action(base), DUL.hasTimeInterval, None))


def _reverse_interval(g, base):
    interval = g.value(_action(base), DUL.hasTimeInterval)
    g.set((interval, SOMA.hasIntervalEnd, Literal("0.5", datatype=XSD.float)))


def _drop_participants(g, base):
    g.remove((_action(base), DUL.hasParticipant, None))


def _drop_one_role(g, base):
    task = g.value(_action(base), DUL.executesTask)
    role = next(r for r in g.subjects(DUL.hasTask, task) if (None, DUL.hasRole, r) in g)
    g.remove((None, DUL.hasRole, role))


def _drop_environment(g, base):
    g.remove((URIRef(base + "episode"), DUL.isSettingFor, URIRef(base + "neem/environment")))


def _drop_agents(g, base):
    for person in ("person_1", "person_2"):
        g.remove((URIRef(base + "episode"), DUL.isSettingFor, URIRef(base + person)))


def _orphan_subaction(g, base):
    g.remove((None, DUL.hasConstituent, _action(base)))


def _untype_episode(g, base):
    g.remove((URIRef(base + "episode"), RDF.type, SOMA.HumanActivityRecording))


@pytest.mark.parametrize(
    ("breakage", "expected"),
    [
        (_drop_tasks, {"check_actions_have_tasks", "check_participants_have_roles"}),
        (_untype_task, {"check_actions_have_tasks"}),
        (_drop_interval, {"check_actions_have_time_intervals"}),
        (_reverse_interval, {"check_actions_have_time_intervals"}),
        (_drop_participants, {"check_actions_have_participants"}),
        (_drop_one_role, {"check_participants_have_roles"}),
        (_drop_environment, {"check_episode_settings"}),
        (_drop_agents, {"check_episode_settings"}),
        (_orphan_subaction, {"check_subactions_linked"}),
        (_untype_episode, {"check_episode_settings"}),
    ],
)
def test_a_broken_export_fails_exactly_its_check(dumps, breakage, expected):
    graph, base = _copy(dumps)
    assert _failed(graph) == set()
    breakage(graph, base)
    assert _failed(graph) == expected


def test_check_dump_on_a_folder_without_narrative(tmp_path):
    with pytest.raises(NeemValidationError, match="no triples/narrative"):
        check_dump(tmp_path)
    (tmp_path / "triples").mkdir()
    (tmp_path / "triples" / "narrative.nt").write_text("<a> <b> .\n")
    with pytest.raises(NeemValidationError, match=r"narrative\.nt: cannot parse"):
        check_dump(tmp_path)


# --- HermiT with SOMA/DUL -----------------------------------------------------------------------


def _soma() -> list[Path]:
    if not SOMA_RDFXML.is_dir():
        pytest.skip(f"SOMA/DUL RDF/XML not available ({SOMA_RDFXML}; research-licence data)")
    if shutil.which("java") is None:
        pytest.skip("java not on PATH (HermiT needs a JRE)")
    return soma_files(SOMA_RDFXML)


@pytest.mark.slow
def test_export_is_consistent_with_soma_and_dul(dumps):
    # The navigation export (robot, persons, rooms; ~2.5k triples) with all of SOMA-HOME + DUL:
    # about 100-150 s of HermiT on 2 cores.
    report = hermit_consistency(dumps["navigation-demo"].files["owl"], _soma(), timeout_s=900)
    assert report.consistent, report.message
    assert report.axiom_triples > 9000  # SOMA/DUL were really loaded beside the narrative


@pytest.mark.slow
def test_export_contradicting_dul_is_inconsistent(dumps):
    graph, base = _copy(dumps)
    # DUL: Event and Object are disjoint; an action cannot also be a physical object.
    graph.add((_action(base), RDF.type, DUL.PhysicalObject))
    report = hermit_consistency(graph, _soma(), timeout_s=900)
    assert not report.consistent
    assert "inconsistent" in report.message


def test_soma_files_names_what_is_missing(tmp_path):
    with pytest.raises(NeemValidationError, match=r"DUL\.owl"):
        soma_files(tmp_path)


# --- OWL 2 DL profile (OWL API) -----------------------------------------------------------------


def _catalog(folder: Path, entries: dict[str, Path]) -> Path:
    # DLProfileCheck resolves catalog paths against the catalog's folder: write relative ones.
    return write_catalog(
        folder, {name: os.path.relpath(path, folder) for name, path in entries.items()}
    )


@pytest.mark.slow
def test_export_alone_is_in_owl2_dl(dumps, dl_checker, tmp_path):
    for episode, dump in dumps.items():
        result = subprocess.run(
            [*dl_checker, str(_catalog(tmp_path, {})), str(dump.files["owl"])],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert result.returncode == 0, episode + result.stdout + result.stderr
        assert "in the OWL 2 DL profile" in result.stdout


@pytest.mark.slow
def test_export_with_soma_home_is_in_owl2_dl(dumps, dl_checker, tmp_path):
    _soma()
    dump = dumps["kitchen-demo"]
    wrapper = tmp_path / "with-soma.ttl"
    wrapper.write_text(
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "<urn:scenekg:test:with-soma> a owl:Ontology ;\n"
        f"    owl:imports <{dump.narrative.ontology_iri}> ,\n"
        "        <http://www.ease-crc.org/ont/SOMA-HOME.owl> .\n",
        encoding="utf-8",
    )
    soma_catalog = {
        f"http://www.ease-crc.org/ont/{p.name}": p for p in sorted(SOMA_RDFXML.glob("*.owl"))
    }
    entries = {dump.narrative.ontology_iri: dump.files["owl"], **soma_catalog}
    result = subprocess.run(
        [*dl_checker, str(_catalog(tmp_path, entries)), str(wrapper)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "in the OWL 2 DL profile" in result.stdout


@pytest.mark.slow
def test_punned_export_is_not_in_owl2_dl(dumps, dl_checker, tmp_path):
    graph, base = _copy(dumps)
    # soma:hasIntervalBegin is a datatype property; using it with an IRI makes it both.
    graph.add((_action(base), SOMA.hasIntervalBegin, URIRef(base + "interval/115")))
    graph.add((SOMA.hasIntervalBegin, RDF.type, rdflib.OWL.ObjectProperty))
    broken = tmp_path / "broken.owl"
    graph.serialize(broken, format="xml", encoding="utf-8")
    result = subprocess.run(
        [*dl_checker, str(_catalog(tmp_path, {})), str(broken)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 1, result.stdout + result.stderr
    assert "hasIntervalBegin" in result.stdout
