"""Protégé round trip (issue #7, part 4): the ontology survives being saved by the tools people
edit it with.

- OWL API (the library Protégé uses; Debian ``libowlapi-java``): ``tests/owlapi/RoundTrip.java``
  loads ``qs.ttl`` / ``activities.ttl`` (imports through ``ontology/catalog-v001.xml`` only),
  saves RDF/XML and OWL/XML, reloads, and compares axiom counts and the axioms themselves.
- owlready2: the same files (converted with rdflib, since owlready2 cannot read Turtle) saved as
  RDF/XML and N-Triples and reloaded, compared triple by triple (owlready2's RDF/XML parser
  drops the trailing "/" of object IRIs: pinned as a known difference).
- The catalog resolves every import of every shipped file to a local file declaring that IRI.
"""

from __future__ import annotations

import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import rdflib
from owlapi_tools import compile_owlapi
from rdflib import RDF, Literal, URIRef
from rdflib.compare import isomorphic
from rdflib.namespace import OWL, XSD

from kg.base.resources import ontology_dir, ontology_files

OWLAPI = Path(__file__).parent / "owlapi"
ROUND_TRIP_FILES = ("qs.ttl", "activities.ttl")
_LINE = re.compile(
    r"^(?P<file>\S+) (?P<format>\S+) axioms=(?P<axioms>\d+) logical=(?P<logical>\d+) "
    r"reloaded=(?P<reloaded>\d+) logical=(?P<relogical>\d+) same-axioms=(?P<same>\w+) "
    r"same-annotations=(?P<annotations>\w+)$"
)


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory) -> list[str]:
    """The command prefix running the compiled RoundTrip (with DLProfileCheck's catalog reader)."""
    sources = [OWLAPI / "DLProfileCheck.java", OWLAPI / "RoundTrip.java"]
    return compile_owlapi(tmp_path_factory, sources, "RoundTrip", "the OWL API round trip")


def _run(command: list[str], catalog: Path, outdir: Path, *files: Path):
    return subprocess.run(
        [*command, str(catalog), str(outdir), *map(str, files)],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
def test_owlapi_round_trip_keeps_every_axiom(round_trip, tmp_path):
    files = [ontology_dir() / name for name in ROUND_TRIP_FILES]
    result = _run(round_trip, ontology_dir() / "catalog-v001.xml", tmp_path, *files)
    assert result.returncode == 0, result.stdout + result.stderr
    lines = [_LINE.match(x) for x in result.stdout.splitlines() if not x.startswith("  ")]
    assert all(lines), result.stdout
    seen = {(Path(m["file"]).name, m["format"]) for m in lines}
    assert seen == {(n, f) for n in ROUND_TRIP_FILES for f in ("RDF/XML_Syntax", "OWL/XML_Syntax")}
    for m in lines:
        assert int(m["axioms"]) > 100  # a real parse, not an empty ontology
        assert m["axioms"] == m["reloaded"] and m["logical"] == m["relogical"]
        assert m["same"] == "true" and m["annotations"] == "true"
    for name in ROUND_TRIP_FILES:
        stem = Path(name).stem
        assert (tmp_path / f"{stem}.owl").is_file() and (tmp_path / f"{stem}.owx").is_file()
    # The saved RDF/XML is what older tools read: rdflib agrees it holds the same triples.
    saved = rdflib.Graph().parse(tmp_path / "qs.owl", format="xml")
    source = rdflib.Graph().parse(ontology_dir() / "qs.ttl", format="turtle")
    assert len(saved) == len(source)


@pytest.mark.slow
def test_owlapi_round_trip_refuses_unmapped_imports(round_trip, tmp_path):
    # An import the catalog does not map is an error, never a download.
    orphan = tmp_path / "orphan.ttl"
    orphan.write_text(
        "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n"
        "<http://example.org/orphan> a owl:Ontology ; owl:imports <http://example.org/absent> .\n",
        encoding="utf-8",
    )
    result = _run(round_trip, ontology_dir() / "catalog-v001.xml", tmp_path / "out", orphan)
    assert result.returncode == 2, result.stdout + result.stderr
    assert "not mapped by the catalog" in result.stdout


@pytest.mark.slow
def test_the_whole_import_closure_loads_offline_through_the_catalog(round_trip, tmp_path):
    # alignment.ttl imports activities, which imports qs: all must resolve via the catalog.
    result = _run(
        round_trip, ontology_dir() / "catalog-v001.xml", tmp_path, ontology_dir() / "alignment.ttl"
    )
    assert result.returncode == 0, result.stdout + result.stderr


# owlready2's own bookkeeping: the ontology that holds what belongs to no loaded ontology.
_OWLREADY_ANONYMOUS = URIRef("http://anonymous")


def _normalised(graph: rdflib.Graph) -> rdflib.Graph:
    """RDF 1.1 terms compared by value: a simple literal *is* an xsd:string literal (owlready2
    writes the datatype explicitly, rdflib's Turtle parser does not)."""
    out = rdflib.Graph()
    for s, p, o in graph:
        if s == _OWLREADY_ANONYMOUS:
            continue
        if isinstance(o, Literal) and o.language is None and o.datatype is None:
            o = Literal(str(o), datatype=XSD.string)
        out.add((s, p, o))
    return out


def _owlready_triples(path: Path, fmt: str, iri: str) -> rdflib.Graph:
    import owlready2

    world = owlready2.World()
    try:
        onto = world.get_ontology(iri)
        with path.open("rb") as handle:
            onto.load(fileobj=handle, format=fmt)
        graph = rdflib.Graph()
        for triple in world.as_rdflib_graph():
            graph.add(triple)
        return _normalised(graph)
    finally:
        world.close()


def _without_trailing_slash(graph: rdflib.Graph) -> rdflib.Graph:
    out = rdflib.Graph()
    for s, p, o in graph:
        if isinstance(o, URIRef) and str(o).endswith("/"):
            o = URIRef(str(o)[:-1])
        out.add((s, p, o))
    return out


@pytest.mark.parametrize("name", ROUND_TRIP_FILES)
def test_owlready2_round_trip_keeps_every_triple(name, tmp_path):
    import owlready2

    source = rdflib.Graph().parse(ontology_dir() / name, format="turtle")
    source.remove((None, OWL.imports, None))  # imports are loaded explicitly, never fetched
    (iri,) = [str(o) for o in source.subjects(RDF.type, OWL.Ontology)]
    converted = tmp_path / "source.nt"
    source.serialize(converted, format="nt", encoding="utf-8")
    source = _normalised(source)
    loaded = _owlready_triples(converted, "ntriples", iri)
    assert len(loaded) == len(source) > 1000  # owlready2 read all of it (it is silent if not)
    assert isomorphic(loaded, source)

    world = owlready2.World()
    try:
        onto = world.get_ontology(iri)
        with converted.open("rb") as handle:
            onto.load(fileobj=handle, format="ntriples")
        saved = {"rdfxml": tmp_path / "saved.owl", "ntriples": tmp_path / "saved.nt"}
        for fmt, path in saved.items():
            onto.save(str(path), format=fmt)
    finally:
        world.close()
    again = _owlready_triples(saved["ntriples"], "ntriples", iri)
    assert len(again) == len(source) and isomorphic(again, source)
    # owlready2's RDF/XML *parser* drops the trailing "/" of object IRIs (here the licence
    # https://creativecommons.org/licenses/by/4.0/); everything else survives. Pinned, so a fix
    # upstream shows up here; the project therefore feeds owlready2 N-Triples
    # (kg/validation/ontology.py).
    rdfxml = _owlready_triples(saved["rdfxml"], "rdfxml", iri)
    assert len(rdfxml) == len(source)
    assert not isomorphic(rdfxml, source)
    assert isomorphic(rdfxml, _without_trailing_slash(source))


def test_owlready2_reads_nothing_from_turtle_so_we_convert(tmp_path):
    # Why the tests convert first: owlready2 guesses N-Triples for Turtle and fails to parse.
    import owlready2

    world = owlready2.World()
    try:
        onto = world.get_ontology("https://w3id.org/scenekg/ontology/qs")
        source = (ontology_dir() / "qs.ttl").open("rb")
        with source as handle, pytest.raises(owlready2.OwlReadyOntologyParsingError):
            onto.load(fileobj=handle)
    finally:
        world.close()


def _catalog_entries() -> dict[str, Path]:
    catalog = ontology_dir() / "catalog-v001.xml"
    root = ET.parse(catalog).getroot()
    ns = "{urn:oasis:names:tc:entity:xmlns:xml:catalog}"
    assert root.tag == f"{ns}catalog"
    return {e.get("name"): (catalog.parent / e.get("uri")) for e in root.iter(f"{ns}uri")}


def test_catalog_resolves_every_import_offline():
    entries = _catalog_entries()
    declared: dict[Path, set[str]] = {}
    for path in ontology_files():
        graph = rdflib.Graph().parse(path, format="turtle")
        ids = {str(o) for o in graph.subjects(RDF.type, OWL.Ontology)}
        ids |= {str(v) for v in graph.objects(None, OWL.versionIRI)}
        declared[path.resolve()] = ids
        # every shipped ontology is reachable by its own IRI (so Protégé opens it offline)
        for iri in ids:
            assert iri in entries and entries[iri].resolve() == path.resolve(), iri
    for path in ontology_files():
        graph = rdflib.Graph().parse(path, format="turtle")
        for imported in graph.objects(None, OWL.imports):
            target = entries.get(str(imported))
            assert target is not None, f"{path.name}: import <{imported}> not in the catalog"
            assert target.is_file(), f"{path.name}: catalog maps <{imported}> to missing {target}"
            assert str(imported) in declared[target.resolve()], (
                f"<{imported}> maps to {target.name}, which declares {declared[target.resolve()]}"
            )
    for name, target in entries.items():
        assert target.is_file(), f"catalog entry {name} -> missing {target}"
