"""Observations as SOSA-aligned triples: sensors, rate, masked samples never written."""

from __future__ import annotations

import numpy as np
import pytest

from kg.base.vocab import episode_graph
from kg.rdf.episode import EpisodeWriter, observation_stride
from kg.stores.embedded import OxigraphStore
from perception.trace import Entity, Trace


def _trace(sensor: str | None = "kinect") -> Trace:
    n = 30
    centres = np.zeros((n, 2, 3))
    centres[:, 0, 0] = np.linspace(0, 1, n)
    half = np.zeros_like(centres)
    half[:, 1] = 0.05
    valid = np.ones((n, 2), bool)
    valid[4, 0] = False
    return Trace(
        "obs",
        30.0,
        (
            Entity(
                "person_1/right_hand",
                "https://w3id.org/scenekg/ontology/activities#RightHand",
                "right hand",
                sensor=sensor,
            ),
            Entity(
                "cup", "https://w3id.org/scenekg/ontology/qs#PhysicalObject", "cup", sensor="camera"
            ),
        ),
        centres,
        half,
        valid,
        sensors={"kinect": "Kinect v2 body tracker", "camera": "tabletop segmentation"},
    )


def test_observations_name_their_sensor_and_follow_the_rate():
    trace = _trace()
    writer = EpisodeWriter(trace)
    stride = observation_stride(trace.frame_rate, 10.0)
    assert stride == 3
    store = OxigraphStore()
    store.replace_graph(
        episode_graph("obs"), writer.ntriples(trace=trace, observation_stride=stride)
    )
    rows = store.select(
        """PREFIX qs: <https://w3id.org/scenekg/ontology/qs#>
        SELECT ?label (COUNT(?o) AS ?n) WHERE {
          ?o qs:madeBySensor ?s . ?s a qs:Sensor ; rdfs:label ?label .
        } GROUP BY ?label ORDER BY ?label""".replace(
            "PREFIX qs:", "PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>\nPREFIX qs:"
        )
    )
    counts = {str(r["label"]): int(r["n"].toPython()) for r in rows}
    # frames 0, 3, ..., 27: ten samples each; none masked at those frames
    assert counts == {"camera": 10, "kinect": 10}


def test_masked_samples_are_not_written_and_unknown_sensors_rejected():
    trace = _trace()
    lines = "\n".join(EpisodeWriter(trace).observation_lines(trace, stride=1))
    assert "right_hand/obs/4>" not in lines and "right_hand/obs/5>" in lines
    with pytest.raises(ValueError, match="names sensor 'lidar'"):
        _trace("lidar")
    with pytest.raises(ValueError, match="must be > 0 Hz"):
        observation_stride(30.0, 0.0)
