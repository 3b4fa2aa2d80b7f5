"""A :class:`~perception.floorplan.model.FloorPlan` as N-Triples for its own named graph.

A map (a floor plan extracted from one SLAM cloud or plan image) is stored as the named graph
``map_graph(map_id)`` = ``https://w3id.org/scenekg/graph/map/<map-id>``, its individuals under
``map_base(map_id)`` = ``https://w3id.org/scenekg/data/map/<map-id>/``. Episodes recorded in
the map refer to its structures by these IRIs, so the map graph is written once and reused.

Per structure (``activities.ttl``): rooms ``act:Room``, corridors ``act:Corridor``, walls
``act:Wall``, openings ``act:Opening``, each with ``rdfs:label`` (its name) and a geometry node
linked by ``geo:hasGeometry`` (GeoSPARQL 1.1): a ``qs:Polygon`` (rooms, corridors) or a
``qs:LineSegment`` (walls and openings, with ``qs:hasStartPoint``/``qs:hasEndPoint`` points
carrying ``qs:x``/``qs:y``), written as OGC WKT both in ``qs:wkt`` (``xsd:string``, the
ontology's own property) and in ``geo:asWKT`` as a ``geo:wktLiteral`` (for GeoSPARQL
engines). Coordinates are the map frame in metres.

Topology: for an opening O between A and B: ``A act:connectedTo B``, ``A act:connectsThrough
O``, ``B act:connectsThrough O`` (what ``queries/floor_plan.rq`` and the permission rules read),
and ``W act:hasOpening O`` for the wall W the opening lies in. ``S act:boundedBy W`` for every
wall running along a structure's boundary. The extraction is a ``prov:Activity`` that every
structure ``prov:wasGeneratedBy``.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import shapely
from shapely.geometry import LineString

from kg.base.vocab import ACT, QS, map_base
from kg.rdf.ntriples import (
    COMMENT,
    LABEL,
    PROV_ACTIVITY,
    PROV_GENERATED_BY,
    RDF_TYPE,
    double,
    ref,
    string,
)
from kg.rdf.terms import nt_iri
from perception.floorplan.model import FloorPlan

__all__ = [
    "BOUNDARY_MIN_LENGTH_M",
    "BOUNDARY_TOLERANCE_M",
    "GEO",
    "GEO_AS_WKT",
    "GEO_HAS_GEOMETRY",
    "GEO_WKT_LITERAL",
    "OPENING_WALL_TOLERANCE_M",
    "WKT_DIGITS",
    "floorplan_lines",
    "wkt",
]

GEO = "http://www.opengis.net/ont/geosparql#"
GEO_HAS_GEOMETRY = f"<{GEO}hasGeometry>"
GEO_AS_WKT = f"<{GEO}asWKT>"
GEO_WKT_LITERAL = f"{GEO}wktLiteral"

#: Decimal places of WKT coordinates (0.1 mm).
WKT_DIGITS = 4
#: A wall bounds a structure when this much of it (m) runs within ``BOUNDARY_TOLERANCE_M`` of
#: the structure's polygon.
BOUNDARY_MIN_LENGTH_M = 0.3
BOUNDARY_TOLERANCE_M = 0.3
#: An opening lies in the wall whose segment passes within this distance (m) of its middle.
OPENING_WALL_TOLERANCE_M = 0.3

_KIND_CLASS = {"room": ACT.Room, "corridor": ACT.Corridor}


def wkt(geometry: shapely.Geometry) -> str:
    """OGC WKT of a shapely geometry, coordinates rounded to ``WKT_DIGITS`` places."""
    return shapely.to_wkt(geometry, rounding_precision=WKT_DIGITS, trim=True)


def _wkt_lines(node: str, text: str) -> list[str]:
    return [
        f"{node} {ref(QS.wkt)} {string(text)} .",
        f"{node} {GEO_AS_WKT} {string(text)}^^<{GEO_WKT_LITERAL}> .",
    ]


def _segment_lines(node: str, start: tuple[float, float], end: tuple[float, float]) -> list[str]:
    lines = [f"{node} {RDF_TYPE} {ref(QS.LineSegment)} ."]
    for prop, name, (x, y) in ((QS.hasStartPoint, "start", start), (QS.hasEndPoint, "end", end)):
        point = nt_iri(node[1:-1] + "/" + name)
        lines += [
            f"{node} {ref(prop)} {point} .",
            f"{point} {RDF_TYPE} {ref(QS.Point)} .",
            f"{point} {ref(QS.x)} {double(x)} .",
            f"{point} {ref(QS.y)} {double(y)} .",
        ]
    return lines + _wkt_lines(node, wkt(LineString([start, end])))


def floorplan_lines(plan: FloorPlan, map_id: str, *, source: str = "") -> Iterator[str]:
    """N-Triples lines of ``plan`` as the map ``map_id`` (see the module doc)."""
    base = map_base(map_id)

    def iri(name: str) -> str:
        return nt_iri(base + name)

    activity = iri("extraction")
    yield f"{activity} {RDF_TYPE} {PROV_ACTIVITY} ."
    yield f"{activity} {LABEL} {string(f'floor-plan extraction of map {map_id}')} ."
    comment = (
        "walls, rooms, corridors and openings extracted by perception.floorplan.pipeline "
        "(Suchan & Bhatt: region growing, two-stage DBSCAN, least-squares lines, "
        "line-arrangement cells selected by wall support)"
    )
    if source:
        comment += f" from {source}"
    if plan.reason:
        comment += f"; empty: {plan.reason}"
    yield f"{activity} {COMMENT} {string(comment)} ."

    def feature(name: str, cls) -> Iterator[str]:
        """The lines every map feature has: class, label, provenance, its geometry node."""
        node = iri(name)
        yield f"{node} {RDF_TYPE} {ref(cls)} ."
        yield f"{node} {LABEL} {string(name)} ."
        yield f"{node} {PROV_GENERATED_BY} {activity} ."
        yield f"{node} {GEO_HAS_GEOMETRY} {iri(name + '/geometry')} ."

    for s in plan.structures:
        geom = iri(s.name + "/geometry")
        yield from feature(s.name, _KIND_CLASS[s.kind])
        yield f"{geom} {RDF_TYPE} {ref(QS.Polygon)} ."
        yield from _wkt_lines(geom, wkt(s.polygon))

    for w in plan.walls:
        yield from feature(w.name, ACT.Wall)
        yield from _segment_lines(iri(w.name + "/geometry"), w.start, w.end)

    wall_lines = [LineString([w.start, w.end]) for w in plan.walls]
    for o in plan.openings:
        node = iri(o.name)
        a, b = (iri(n) for n in o.between)
        yield from feature(o.name, ACT.Opening)
        yield from _segment_lines(iri(o.name + "/geometry"), o.start, o.end)
        yield f"{a} {ref(ACT.connectedTo)} {b} ."
        yield f"{a} {ref(ACT.connectsThrough)} {node} ."
        yield f"{b} {ref(ACT.connectsThrough)} {node} ."
        mid = shapely.Point(np.add(o.start, o.end) / 2.0)
        if wall_lines:
            dist = shapely.distance(np.array(wall_lines, dtype=object), mid)
            k = int(np.argmin(dist))
            if dist[k] <= OPENING_WALL_TOLERANCE_M:
                yield f"{iri(plan.walls[k].name)} {ref(ACT.hasOpening)} {node} ."

    for s in plan.structures:
        zone = s.polygon.exterior.buffer(BOUNDARY_TOLERANCE_M)
        for w, line in zip(plan.walls, wall_lines, strict=True):
            if line.intersection(zone).length >= BOUNDARY_MIN_LENGTH_M:
                yield f"{iri(s.name)} {ref(ACT.boundedBy)} {iri(w.name)} ."
