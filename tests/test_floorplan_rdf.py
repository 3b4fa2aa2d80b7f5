"""A floor plan as the named graph of its map: classes, WKT geometry and connectivity."""

from __future__ import annotations

import pytest
import shapely
from shapely.geometry import box

from kg.base.vocab import ACT, map_base, map_graph
from kg.rdf.floorplan import floorplan_lines
from kg.rdf.ntriples import chunked
from kg.stores.factory import open_store
from kg.stores.loading import load_ontology
from kg.stores.query_files import find_query, run_query
from perception.floorplan.model import FloorPlan, Opening, Structure, WallSegment

ACT_PREFIX = f"PREFIX act: <{ACT}> "

PLAN = FloorPlan(
    walls=(
        WallSegment("wall_1", (0.0, 0.0), (9.0, 0.0), support=100),
        WallSegment("wall_2", (0.0, 4.0), (9.0, 4.0), support=100),
        WallSegment("wall_3", (4.0, 0.0), (4.0, 4.0), support=50),
        WallSegment("wall_4", (6.0, 0.0), (6.0, 4.0), support=50),
        WallSegment("wall_5", (0.0, 0.0), (0.0, 4.0), support=50),
        WallSegment("wall_6", (9.0, 0.0), (9.0, 4.0), support=50),
    ),
    structures=(
        Structure("corridor_1", "corridor", box(4.1, 0.1, 5.9, 3.9)),
        Structure("room_1", "room", box(0.1, 0.1, 3.9, 3.9)),
        Structure("room_2", "room", box(6.1, 0.1, 8.9, 3.9)),
    ),
    openings=(
        Opening("door_1", ("corridor_1", "room_1"), (4.0, 1.0), (4.0, 1.9)),
        Opening("door_2", ("corridor_1", "room_2"), (6.0, 2.0), (6.0, 2.9)),
    ),
)


@pytest.fixture(scope="module")
def store():
    with open_store(None) as s:
        load_ontology(s)
        s.replace_graph(map_graph("office"), chunked([floorplan_lines(PLAN, "office")]))
        yield s


def test_map_graph_and_ids():
    assert map_graph("office") == "https://w3id.org/scenekg/graph/map/office"
    assert map_base("office") == "https://w3id.org/scenekg/data/map/office/"
    with pytest.raises(ValueError, match="not usable in an IRI"):
        map_graph("my map")


def test_floor_plan_query_lists_structures_and_connections(store):
    rows = run_query(store, find_query("floor_plan"))
    base = map_base("office")
    kinds = {str(r["structure"]): str(r["kind"]) for r in rows}
    assert kinds[base + "room_1"] == str(ACT.Room)
    assert kinds[base + "corridor_1"] == str(ACT.Corridor)
    assert kinds[base + "wall_3"] == str(ACT.Wall)
    assert kinds[base + "door_1"] == str(ACT.Opening)
    links = {
        (str(r["structure"])[len(base) :], str(r["connectedTo"])[len(base) :], str(r["through"]))
        for r in rows
        if r["connectedTo"] is not None
    }
    assert ("room_1", "corridor_1", base + "door_1") in links
    assert ("corridor_1", "room_2", base + "door_2") in links
    assert not any({a, b} == {"room_1", "room_2"} for a, b, _ in links)


def test_polygons_and_walls_round_trip_as_wkt(store):
    rows = store.select(
        """
        PREFIX geo: <http://www.opengis.net/ont/geosparql#>
        PREFIX qs: <https://w3id.org/scenekg/ontology/qs#>
        PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>
        SELECT ?label ?wkt ?geo WHERE {
          ?s rdfs:label ?label ; geo:hasGeometry ?g .
          ?g qs:wkt ?wkt ; geo:asWKT ?geo .
        }"""
    )
    by_label = {str(r["label"]): r for r in rows}
    room = shapely.from_wkt(str(by_label["room_1"]["wkt"]))
    assert room.equals(PLAN.structure("room_1").polygon)
    assert str(by_label["room_1"]["geo"].datatype) == (
        "http://www.opengis.net/ont/geosparql#wktLiteral"
    )
    wall = shapely.from_wkt(str(by_label["wall_3"]["wkt"]))
    assert wall.geom_type == "LineString" and wall.length == pytest.approx(4.0)


def test_walls_bound_structures_and_hold_their_openings(store):
    base = map_base("office")
    bounded = store.select(
        ACT_PREFIX + f"SELECT ?w WHERE {{ <{base}room_1> act:boundedBy ?w }}",
    )
    assert {str(r["w"])[len(base) :] for r in bounded} >= {"wall_1", "wall_2", "wall_3", "wall_5"}
    holder = store.select(ACT_PREFIX + f"SELECT ?w WHERE {{ ?w act:hasOpening <{base}door_1> }}")
    assert [str(r["w"])[len(base) :] for r in holder] == ["wall_3"]


def test_may_enter_runs_on_a_map_structure(store):
    # No episode defines a permission in this store: the question has no answer, not an error.
    rows = run_query(
        store,
        find_query("may_enter"),
        {"structure": map_base("office") + "corridor_1", "t": "1.0"},
    )
    assert rows == []


def test_an_empty_plan_states_its_reason():
    lines = list(floorplan_lines(FloorPlan(reason="empty cloud"), "nothing"))
    assert any("empty: empty cloud" in line for line in lines)
    assert not any(str(ACT.Room) in line for line in lines)
