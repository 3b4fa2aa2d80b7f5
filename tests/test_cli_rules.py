"""`scenekg ground --rules FILE.ttl` and a recording's `rules = [...]`: user definitions
evaluated beside the shipped ones, recorded in the provenance with their sha256, and every bad
rules file a one-line error naming it (no traceback, nothing written).

A real synthetic recording (skeletons, robot poses, head-camera clouds at 1 Hz), the real
embedded store on disk, real files; nothing is mocked.
"""

from __future__ import annotations

import hashlib

import pytest
from click.testing import CliRunner
from rdflib import URIRef

from kg.base.vocab import episode_graph
from kg.cli import main
from kg.stores.embedded import OxigraphStore
from kg.synthetic.rgbd import write_synthetic_recording

EPISODE = "synthetic-rgbd-scripted-11"
EX = "http://example.org/user#"
PROV = "http://www.w3.org/ns/prov#"
SPDX = "http://spdx.org/rdf/terms#"
PREFIXES = """
@prefix act: <https://w3id.org/scenekg/ontology/activities#> .
@prefix ex: <http://example.org/user#> .
@prefix owl: <http://www.w3.org/2002/07/owl#> .
@prefix qs: <https://w3id.org/scenekg/ontology/qs#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
"""
#: A hand touches an object while the object moves up (over shipped fluents).
LIFT = (
    PREFIXES
    + """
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
"""
)
#: A pick-up, then a put-down of the same object within 3 s (over shipped interactions).
RELOCATE = (
    PREFIXES
    + """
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
"""
)
#: Loads as Turtle, but the engine refuses it: its interval is named after no condition.
UNKNOWN_NAME = LIFT.replace('act:endsWith "up"', 'act:endsWith "nonesuch"')


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli-rules") / "rec"
    write_synthetic_recording(folder, seed=11, cloud_rate_hz=1.0)
    rules = folder / "rules"
    rules.mkdir()
    (rules / "lift.ttl").write_text(LIFT, encoding="utf-8")
    (rules / "relocate.ttl").write_text(RELOCATE, encoding="utf-8")
    return folder


def _run(*args: str):
    return CliRunner().invoke(main, ["--quiet", *args], env={"SCENEKG_STORE": ""})


def _ground(store, *args: str):
    result = _run("ground", *args, "--store", str(store), "--observation-rate", "1")
    assert result.exit_code == 0, result.output
    return result


def _count(store_dir, cls: str) -> int:
    with OxigraphStore(store_dir) as store:
        return len(
            store.select(
                "SELECT ?o WHERE { GRAPH $g { ?o a $cls } }",
                bindings={"g": URIRef(episode_graph(EPISODE)), "cls": URIRef(cls)},
            )
        )


def _rules_provenance(store_dir) -> dict[str, str]:
    """The rules files the interactions' derivation used: file IRI → sha256."""
    with OxigraphStore(store_dir) as store:
        rows = store.select(
            f"""PREFIX prov: <{PROV}> PREFIX spdx: <{SPDX}>
            SELECT ?location ?hash WHERE {{ GRAPH $g {{
              ?activity prov:used ?file .
              ?file a prov:Entity ; prov:atLocation ?location ;
                    spdx:checksum [ spdx:algorithm spdx:checksumAlgorithm_sha256 ;
                                    spdx:checksumValue ?hash ] .
              FILTER(STRENDS(STR(?activity), "/derivation/interactions"))
            }} }}""",
            bindings={"g": URIRef(episode_graph(EPISODE))},
        )
    return {str(r["location"]): str(r["hash"]) for r in rows}


@pytest.fixture(scope="module")
def plain(recording, tmp_path_factory):
    store = tmp_path_factory.mktemp("plain") / "kg"
    return store, _ground(store, str(recording))


@pytest.fixture(scope="module")
def with_rules(recording, tmp_path_factory):
    store = tmp_path_factory.mktemp("with-rules") / "kg"
    rules = recording / "rules"
    out = _ground(
        store,
        str(recording),
        "--rules",
        str(rules / "lift.ttl"),
        "--rules",
        str(rules / "relocate.ttl"),
    )
    return store, out


def test_rules_add_the_user_classes_to_what_is_grounded(plain, with_rules):
    plain_store, plain_out = plain
    store, out = with_rules
    assert _count(plain_store, EX + "Lift") == 0 and "Lift" not in plain_out.output
    # repeated --rules: both files' classes, beside the shipped ones
    lifts, relocations = _count(store, EX + "Lift"), _count(store, EX + "Relocate")
    assert lifts > 0 and relocations > 0
    assert f"Lift {lifts}" in out.output and f"Relocate {relocations}" in out.output
    shipped = "https://w3id.org/scenekg/ontology/activities#PickUp"
    assert _count(store, shipped) == _count(plain_store, shipped) > 0


def test_the_provenance_records_each_rules_file_and_its_hash(recording, plain, with_rules):
    store, out = with_rules
    files = [recording / "rules" / "lift.ttl", recording / "rules" / "relocate.ttl"]
    expected = {f.resolve().as_uri(): hashlib.sha256(f.read_bytes()).hexdigest() for f in files}
    assert _rules_provenance(store) == expected
    for f in files:
        assert f"rules file {f.resolve()} (sha256 {expected[f.resolve().as_uri()][:12]}…)" in (
            out.output
        )
    assert _rules_provenance(plain[0]) == {}
    # the derivation names the definitions it applied, the user's among them
    with OxigraphStore(store) as kg:
        assert kg.ask(
            f"ASK {{ GRAPH $g {{ ?o a <{EX}Lift> ; <{PROV}wasGeneratedBy> ?d . "
            f"?d <{PROV}used> <{EX}LiftDefinition> }} }}",
            bindings={"g": URIRef(episode_graph(EPISODE))},
        )


def test_recording_toml_names_rules_files_relative_to_itself(recording, with_rules, tmp_path):
    manifest = recording / "with_rules.toml"
    text = (recording / "recording.toml").read_text(encoding="utf-8")
    manifest.write_text('rules = ["rules/lift.ttl"]\n' + text, encoding="utf-8")
    store = tmp_path / "kg"
    # the manifest's file, and one more from the command line
    out = _ground(store, str(manifest), "--rules", str(recording / "rules" / "relocate.ttl"))
    assert _count(store, EX + "Lift") == _count(with_rules[0], EX + "Lift") > 0
    assert _count(store, EX + "Relocate") == _count(with_rules[0], EX + "Relocate") > 0
    assert _rules_provenance(store) == _rules_provenance(with_rules[0])
    assert "lift.ttl" in out.output and "relocate.ttl" in out.output


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('rules = "rules/lift.ttl"', "rules must be a list of file names"),
        ("rules = [3]", "rules must be a list of file names"),
        ('rules = ["rules/missing.ttl"]', "rules[0]: file 'rules/missing.ttl' does not exist"),
    ],
)
def test_bad_rules_in_recording_toml_name_the_manifest_and_the_key(recording, line, message):
    manifest = recording / f"bad_{abs(hash(line))}.toml"
    text = (recording / "recording.toml").read_text(encoding="utf-8")
    manifest.write_text(line + "\n" + text, encoding="utf-8")
    out = _run("ground", str(manifest))
    assert out.exit_code == 1, out.output
    assert out.output.startswith(f"Error: {manifest}: ") and message in out.output
    assert "Traceback" not in out.output


def _bad_files(folder):
    missing = folder / "missing.ttl"
    not_turtle = folder / "not_turtle.ttl"
    not_turtle.write_text("ex:Lift a owl:Class ; this is { not turtle\n", encoding="utf-8")
    refused = folder / "refused.ttl"
    refused.write_text(UNKNOWN_NAME, encoding="utf-8")
    return [
        (missing, f"rules file {missing}: no such file"),
        (not_turtle, f"rules file {not_turtle}: not valid Turtle: "),
        (refused, f"{refused}: definition <{EX}LiftDefinition>: undefined interval name"),
    ]


@pytest.mark.parametrize("kind", ["missing", "not Turtle", "DefinitionError"])
def test_a_bad_rules_file_is_a_one_line_error_and_nothing_is_written(recording, tmp_path, kind):
    path, message = _bad_files(tmp_path)[["missing", "not Turtle", "DefinitionError"].index(kind)]
    store = tmp_path / "kg"
    out = _run("ground", str(recording), "--rules", str(path), "--store", str(store))
    assert out.exit_code != 0
    assert isinstance(out.exception, SystemExit) and "Traceback" not in out.output
    assert out.output.startswith("Error: ") and message in out.output, out.output
    assert out.output.count("\n") == 1  # one line
    with OxigraphStore(store) as kg:
        assert episode_graph(EPISODE) not in kg.graphs()


def test_a_bad_rules_file_named_by_the_manifest_is_reported_too(recording, tmp_path):
    refused = recording / "rules" / "refused.ttl"
    refused.write_text(UNKNOWN_NAME, encoding="utf-8")
    manifest = recording / "refused.toml"
    text = (recording / "recording.toml").read_text(encoding="utf-8")
    manifest.write_text('rules = ["rules/refused.ttl"]\n' + text, encoding="utf-8")
    out = _run("ground", str(manifest), "--store", str(tmp_path / "kg"))
    assert out.exit_code == 1 and "Traceback" not in out.output
    assert out.output.startswith(f"Error: {refused.resolve()}: definition <{EX}LiftDefinition>")
