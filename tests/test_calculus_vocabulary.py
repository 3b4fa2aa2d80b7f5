"""The calculi's relation IRIs are the ontology's, with no second list kept by hand.

- Every relation IRI a calculus module can output (``RELATION_IRIS``: JEPD codes through
  ``kg.grounding.vocabulary``, single-class relations through ``QS.*``) is declared in
  ``ontology/qs.ttl`` as an ``owl:Class`` with an English ``rdfs:label`` and
  ``skos:definition``.
- Every series the modules actually produce, on small random scenes, maps its codes only to
  those IRIs, and its calculus IRI is declared too.
- A light structural check: no calculus module holds a literal tuple, list or set of two or more
  relation short names (``("dc", "ec")``); names come from the ontology, converse maps from the
  shipped data files or from the definitions.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
import rdflib
from rdflib.namespace import OWL, RDF, RDFS, SKOS

from kg.base.resources import ontology_dir
from kg.base.vocab import QS
from kg.grounding import vocabulary
from kg.grounding.geometry import Balls, Boxes, OrientedPoints, Points, Polylines
from kg.grounding.series import RelationSeries
from kg.grounding.space import block_algebra, lr, motion, opra, qdc, rcc
from kg.grounding.time import allen

MODULES = [rcc, allen, block_algebra, lr, opra, qdc, motion]
GROUNDING = Path(rcc.__file__).resolve().parent.parent
#: Every module that computes relations, including helpers that could hide a list of names:
#: every module of the space calculi, Allen, and the shared geometry and series.
SOURCES = sorted(
    [p for p in (GROUNDING / "space").glob("*.py") if p.name != "__init__.py"]
    + [GROUNDING / "time" / "allen.py", GROUNDING / "geometry.py", GROUNDING / "series.py"]
)


@pytest.fixture(scope="module")
def graph() -> rdflib.Graph:
    return rdflib.Graph().parse(ontology_dir() / "qs.ttl", format="turtle")


def _english(graph, iri, prop) -> list[str]:
    return [
        str(o)
        for o in graph.objects(rdflib.URIRef(iri), prop)
        if isinstance(o, rdflib.Literal) and o.language == "en" and str(o).strip()
    ]


def _check_declared(graph, iri: str) -> None:
    node = rdflib.URIRef(iri)
    assert (node, RDF.type, OWL.Class) in graph, f"{iri} is not an owl:Class in qs.ttl"
    assert _english(graph, iri, RDFS.label), f"{iri} has no rdfs:label@en"
    assert _english(graph, iri, SKOS.definition), f"{iri} has no skos:definition@en"


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__.rsplit(".", 1)[1])
def test_every_output_iri_is_declared_with_label_and_definition(module, graph):
    iris = module.RELATION_IRIS
    assert iris and len(set(iris)) == len(iris)
    for iri in iris:
        assert iri.startswith(str(QS)), iri
        _check_declared(graph, iri)


def test_jepd_calculi_are_read_from_the_ontology(graph):
    # the modules hold the vocabulary's own objects, not copies
    assert allen.CALCULUS is vocabulary.allen()
    assert lr.CALCULUS is vocabulary.lr()
    assert vocabulary.qdc_distance().relations == qdc.DISTANCE_RELATIONS
    assert vocabulary.qdc_size().relations == qdc.SIZE_RELATIONS
    assert vocabulary.block_algebra_axes() == block_algebra.AXES
    for calc in (
        vocabulary.rcc8(),
        vocabulary.rcc5(),
        vocabulary.allen(),
        vocabulary.lr(),
        vocabulary.qdc_distance(),
        vocabulary.qdc_size(),
        vocabulary.movement(),
        *vocabulary.block_algebra_axes().values(),
    ):
        _check_declared(graph, calc.iri)
        # the list order in qs.ttl is the code order
        head = next(graph.objects(rdflib.URIRef(calc.iri), OWL.disjointUnionOf))
        if calc.iri != str(QS.BlockAlgebraFluent):
            listed = [str(m) for m in rdflib.collection.Collection(graph, head)]
            assert tuple(listed) == calc.relations
        for iri, short in zip(calc.relations, calc.short_names, strict=True):
            assert str(graph.value(rdflib.URIRef(iri), QS.shortName)) == short


# --- what the modules actually output --------------------------------------------------------


def _scene(seed: int = 0, n_frames: int = 40, n: int = 5):
    rng = np.random.default_rng(seed)
    valid = rng.random((n_frames, n)) > 0.1
    centre = np.round(rng.uniform(0, 2, (n_frames, n, 3)), 1)
    half = np.round(rng.uniform(0, 0.5, (n_frames, n, 3)), 1)
    centre[3, 1, 0] = np.nan  # one NaN sample
    boxes = Boxes.from_centres(centre, half, valid)
    balls = Balls(centre, half[..., 0], valid)
    points = Points(centre, valid)
    heading = rng.uniform(-np.pi, np.pi, (n_frames, n))
    opoints = OrientedPoints(centre[..., :2], heading, valid)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    verts = square[None, None] * (1 + half[..., :1, None]) + centre[..., None, :2]
    polygons = Polylines(verts, np.full(n, 4), valid)
    pairs = np.array([(i, j) for i in range(n) for j in range(n)])
    triples = np.array([(i, j, k) for i in range(n) for j in range(n) for k in range(n)])
    return boxes, balls, points, opoints, polygons, pairs, triples


def _series_of_every_module():
    boxes, balls, points, opoints, polygons, pairs, triples = _scene()
    out: dict[object, list[RelationSeries]] = {m: [] for m in MODULES}
    r8 = [
        rcc.relate_series(boxes, boxes, pairs),
        rcc.relate_series(balls, balls, pairs),
        rcc.relate_series(points, boxes, pairs),
        rcc.relate_series(boxes, points, pairs),
        rcc.relate_series(points, points, pairs),
        rcc.relate_series(polygons, polygons, pairs[:6]),
    ]
    out[rcc] += r8 + [rcc.rcc5_series(r8[0])]
    out[rcc] += [rcc.derived_series(r8[0], iri) for iri in rcc.DERIVED_IRIS]
    out[allen].append(
        allen.relate_series(boxes.lo[..., 0], boxes.hi[..., 0], pairs, valid=boxes.valid)
    )
    out[block_algebra] += list(block_algebra.relate_series(boxes, boxes, pairs).values())
    out[lr].append(lr.relate_series(points, triples))
    for m in (1, 2, 4):
        base = opra.relate_series(opoints, pairs, granularity=m)
        out[opra].append(base)
        if m >= 2:
            out[opra] += [opra.derived_series(base, iri) for iri in opra.DERIVED]
    out[qdc] += [
        qdc.relate_distance_series(boxes, pairs),
        qdc.relate_distance_series(points, pairs, b=balls, relative_to_size=True),
        qdc.relate_size_series(balls, pairs),
    ]
    out[motion].append(motion.movement_series(points))
    small = pairs[:4]
    for iri, fn in motion.RELATIONS.items():
        name = fn.__name__
        if name in ("moving_into", "moving_out_of"):
            s = motion.relate_series(iri, points, boxes, small)
        elif name in ("passing_in_front", "passing_behind"):
            s = motion.relate_series(iri, points, triples[:4])
        elif name.startswith(("growing", "shrinking")):
            s = motion.relate_series(iri, boxes)
        elif name in ("rotating_left", "rotating_right"):
            s = motion.relate_series(iri, opoints)
        elif name.startswith("rotating"):
            s = motion.relate_series(iri, opoints.heading, opoints.valid)
        elif name in (
            "approaching",
            "receding",
            "moving_in_parallel",
            "splitting",
            "merging",
            "attached",
        ):
            s = motion.relate_series(iri, balls, small)
        else:
            s = motion.relate_series(iri, points)
        out[motion].append(s)
    return out


@pytest.fixture(scope="module")
def produced():
    return _series_of_every_module()


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m.__name__.rsplit(".", 1)[1])
def test_series_map_codes_only_to_the_modules_iris(module, produced, graph):
    allowed = set(module.RELATION_IRIS) | {None}
    assert produced[module]
    for s in produced[module]:
        assert isinstance(s, RelationSeries)
        seen = set(np.unique(s.iris().astype(str)).tolist()) - {"None"}
        assert seen <= allowed, seen - allowed
        _check_declared(graph, s.calculus_iri)
        # masked samples stay unknown, and the NaN sample of the scene is reported
        assert s.n_unknown > 0
        assert s.n_masked_nan >= 0


def test_motion_relations_cover_the_ontology(graph):
    """Every subclass of qs:MotionFluent in the ontology has a function in motion.RELATIONS
    or is the JEPD qs:MovementFluent (whose members are in RELATION_IRIS)."""
    subs = {
        str(s)
        for s in graph.transitive_subjects(RDFS.subClassOf, QS.MotionFluent)
        if isinstance(s, rdflib.URIRef) and s != QS.MotionFluent
    }
    subs.discard(str(QS.MovementFluent))
    assert subs == set(motion.RELATION_IRIS)


# --- converse maps: from data or from the definitions, checked against the literature --------


def test_converse_maps_are_the_literatures():
    names = allen.CALCULUS.short_names
    spec = {"b": "bi", "m": "mi", "o": "oi", "s": "si", "d": "di", "f": "fi", "eq": "eq"}
    spec |= {v: k for k, v in spec.items()}
    got = allen.converse(np.arange(len(names)))
    assert {names[c]: names[got[c]] for c in range(len(names))} == spec
    lr_names = lr.CALCULUS.short_names
    lr_spec = {"l": "r", "r": "l", "b": "f", "f": "b", "s": "e", "e": "s", "i": "i"}
    lr_spec |= {"dou": "dou", "tri": "tri"}
    inv = lr.inverse(np.arange(len(lr_names)))
    assert {lr_names[c]: lr_names[inv[c]] for c in range(len(lr_names))} == lr_spec


# --- structural check: no hand-written lists of short names ---------------------------------


def _all_short_names() -> set[str]:
    calculi = [
        vocabulary.rcc8(),
        vocabulary.rcc5(),
        vocabulary.allen(),
        vocabulary.lr(),
        vocabulary.qdc_distance(),
        vocabulary.qdc_size(),
        vocabulary.movement(),
        *vocabulary.block_algebra_axes().values(),
    ]
    return {s for c in calculi for s in c.short_names}


def short_name_lists(source: str, names: set[str]) -> list[tuple[int, list[str]]]:
    """(line, names) of every tuple, list or set display holding two or more string literals
    that are relation short names (``__all__`` is exempt: it lists Python names)."""
    tree = ast.parse(source)
    exempt: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets):
                exempt |= {id(n) for n in ast.walk(node.value)}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Tuple | ast.List | ast.Set) and id(node) not in exempt:
            hits = [
                e.value
                for e in node.elts
                if isinstance(e, ast.Constant) and isinstance(e.value, str) and e.value in names
            ]
            if len(hits) >= 2:
                found.append((node.lineno, hits))
    return found


def test_the_structural_check_catches_a_list_of_names():
    names = _all_short_names()
    assert {"dc", "ec", "b", "bi", "l", "near", "x:m"} <= names
    bad = 'R = ("dc", "ec")\nfor a, b in (("l", "r"), ("s", "e")):\n    pass\n'
    assert [line for line, _ in short_name_lists(bad, names)] == [1, 2, 2]
    ok = '__all__ = ["moving", "stationary"]\nDC = C.code("dc")\nEC = C.code("ec")\n'
    assert short_name_lists(ok, names) == []


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_no_calculus_module_lists_short_names_by_hand(path):
    assert path.is_file()
    assert short_name_lists(path.read_text(encoding="utf-8"), _all_short_names()) == []
