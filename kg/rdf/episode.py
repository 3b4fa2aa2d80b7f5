"""An episode as N-Triples, generated in bulk for ``TripleStore.replace_graph``.

What is written (IRIs under ``kg.base.vocab.episode_base``; see ``docs/ontology-conventions.md``):

- the episode (``qs:Episode``: frame rate, absolute start, frame span);
- each entity with its class, label, ``qs:inEpisode`` and ``qs:partOf`` its person;
- the sensors (``qs:Sensor``, aligned to ``sosa:Sensor``) that entities were observed with;
- time-stamped observations, one per entity and sampled frame (``qs:PositionObservation`` for
  points, ``qs:BoxObservation`` for boxes; ``qs:Observation`` is a ``sosa:Observation``, its
  ``qs:observedEntity`` the feature of interest and ``qs:madeBySensor`` its sensor), every
  ``observation_stride`` frames (:func:`observation_stride` turns a rate in Hz into one);
- further parts given by the caller: fluents, interactions and their grounding are written by
  ``kg.rdf.facts.FactsWriter`` with the IRIs minted here.

Text is produced in chunks of lines, so a long episode streams into the store.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from datetime import UTC, datetime

import numpy as np

from kg.base.vocab import QS, episode_base
from kg.rdf.ntriples import (
    COMMENT,
    LABEL,
    RDF_TYPE,
    XSD,
    chunked,
    double,
    integer,
    ref,
    string,
)
from kg.rdf.terms import nt_iri
from perception.trace import EpisodeInfo, Trace

__all__ = ["DEFAULT_OBSERVATION_RATE_HZ", "EpisodeWriter", "observation_stride"]

#: Observations written per entity and second by default (Hz): the fluents keep every frame's
#: precision, the observations are for looking back at the geometry. ``scenekg ground
#: --observation-rate`` and :func:`kg.pipeline.recording.ground_recording` default to it.
DEFAULT_OBSERVATION_RATE_HZ = 10.0


def observation_stride(frame_rate: float, observation_rate_hz: float | None) -> int:
    """Frames between written observations for a wanted rate (Hz; ``None`` = every frame).

    The stride is the nearest whole number of frames, at least 1, so the rate written is
    ``frame_rate / stride`` (e.g. 30 Hz at 10 Hz → every 3rd frame; at 7 Hz → every 4th)."""
    if observation_rate_hz is None:
        return 1
    if not observation_rate_hz > 0:
        raise ValueError(f"observation rate must be > 0 Hz, got {observation_rate_hz}")
    return max(1, round(frame_rate / observation_rate_hz))


class EpisodeWriter:
    """Writes one episode's triples. IRIs are deterministic, so re-writing is idempotent."""

    def __init__(self, episode: EpisodeInfo | Trace, *, start_time: datetime | None = None) -> None:
        self.episode = episode.info if isinstance(episode, Trace) else episode
        self.base = episode_base(self.episode.episode_id)
        self.episode_iri = f"<{self.base}episode>"
        self.start_time = start_time or datetime(2026, 1, 1, tzinfo=UTC)
        self._entity_iri = [nt_iri(e.iri or self.base + e.name) for e in self.episode.entities]

    def entity_iri(self, column: int) -> str:
        return self._entity_iri[column]

    def time(self, frame: int) -> float:
        return frame / self.episode.frame_rate

    # -- parts -----------------------------------------------------------------------------
    def episode_lines(self) -> Iterator[str]:
        t, ep = self.episode, self.episode_iri
        yield f"{ep} {RDF_TYPE} {ref(QS.Episode)} ."
        yield f"{ep} {LABEL} {string('episode ' + t.episode_id)} ."
        if t.description:
            yield f"{ep} {COMMENT} {string(t.description)} ."
        yield f"{ep} {ref(QS.frameRate)} {double(t.frame_rate)} ."
        stamp = self.start_time.isoformat().replace("+00:00", "Z")
        yield f'{ep} {ref(QS.startTime)} "{stamp}"^^<{XSD}dateTime> .'
        span = f"<{self.base}interval/episode>"
        yield f"{ep} {ref(QS.timeSpan)} {span} ."
        yield f"{span} {RDF_TYPE} {ref(QS.TimeInterval)} ."
        yield f"{span} {ref(QS.beginFrame)} {integer(0)} ."
        yield f"{span} {ref(QS.endFrame)} {integer(t.n_frames)} ."
        yield f"{span} {ref(QS.begin)} {double(0.0)} ."
        yield f"{span} {ref(QS.end)} {double(self.time(t.n_frames))} ."

    def sensor_iri(self, name: str) -> str:
        return nt_iri(f"{self.base}sensor/{name}")

    def sensor_lines(self) -> Iterator[str]:
        for name, description in self.episode.sensors:
            iri = self.sensor_iri(name)
            yield f"{iri} {RDF_TYPE} {ref(QS.Sensor)} ."
            yield f"{iri} {LABEL} {string(name)} ."
            if description:
                yield f"{iri} {COMMENT} {string(description)} ."
            yield f"{iri} {ref(QS.inEpisode)} {self.episode_iri} ."

    def entity_lines(self) -> Iterator[str]:
        names = {e.name: i for i, e in enumerate(self.episode.entities)}
        for i, entity in enumerate(self.episode.entities):
            if entity.iri is not None:
                continue  # described in its own graph (a map), not restated per episode
            iri = self._entity_iri[i]
            yield f"{iri} {RDF_TYPE} {nt_iri(entity.class_iri)} ."
            yield f"{iri} {LABEL} {string(entity.label)} ."
            yield f"{iri} {ref(QS.inEpisode)} {self.episode_iri} ."
            if entity.part_of is not None:
                if entity.part_of not in names:
                    raise ValueError(
                        f"episode {self.episode.episode_id}: {entity.name!r} is part of unknown "
                        f"entity {entity.part_of!r}"
                    )
                yield f"{iri} {ref(QS.partOf)} {self._entity_iri[names[entity.part_of]]} ."

    def observation_lines(self, t: Trace, stride: int = 1) -> Iterator[str]:
        """One observation per entity and sampled frame of ``t``; invalid and inferred samples
        are skipped (they are counted in the trace's masks, and nothing is invented for them)."""
        if stride < 1:
            raise ValueError(f"observation stride must be >= 1, got {stride}")
        if t.info != self.episode:
            raise ValueError(f"trace of episode {t.episode_id} does not match this writer")
        frames = np.arange(0, t.n_frames, stride)
        is_box = np.any(t.half_sizes[frames] > 0, axis=(0, 2))
        made_by = ref(QS.madeBySensor)
        # the predicates once, not per observation (a namespace lookup builds a URIRef)
        p_entity, p_frame, p_time = ref(QS.observedEntity), ref(QS.frame), ref(QS.time)
        p_x, p_y, p_z = ref(QS.x), ref(QS.y), ref(QS.z)
        p_sx, p_sy, p_sz = ref(QS.sizeX), ref(QS.sizeY), ref(QS.sizeZ)
        for col in range(len(t.entities)):
            if t.entities[col].iri is not None:
                continue  # map geometry, not observed in this episode
            iri = self._entity_iri[col]
            stem = iri[:-1] + "/obs/"
            kind = ref(QS.BoxObservation) if is_box[col] else ref(QS.PositionObservation)
            sensor = t.entities[col].sensor
            by = "" if sensor is None else f" {made_by} {self.sensor_iri(sensor)} ."
            sensed = t.valid[frames, col]
            if t.inferred is not None:
                sensed &= ~t.inferred[frames, col]
            ok = frames[sensed]
            xyz = t.centres[ok, col].tolist()
            size = (2.0 * t.half_sizes[ok, col]).tolist()
            for f, (x, y, z), (sx, sy, sz) in zip(ok.tolist(), xyz, size, strict=True):
                o = f"{stem}{f}>"
                yield (
                    f"{o} {RDF_TYPE} {kind} .\n{o} {p_entity} {iri} .\n"
                    f"{o} {p_frame} {integer(f)} .\n"
                    f"{o} {p_time} {double(f / t.frame_rate)} .\n"
                    f"{o} {p_x} {double(x)} .\n{o} {p_y} {double(y)} .\n"
                    f"{o} {p_z} {double(z)} ." + (f"\n{o}{by}" if by else "")
                )
                if is_box[col]:
                    yield (
                        f"{o} {p_sx} {double(sx)} .\n{o} {p_sy} {double(sy)} .\n"
                        f"{o} {p_sz} {double(sz)} ."
                    )

    # -- whole episode ---------------------------------------------------------------------
    def ntriples(
        self,
        *parts: Iterable[str],
        trace: Trace | None = None,
        observation_stride: int = 1,
    ) -> Iterator[bytes]:
        """The episode, its entities, observations (with a ``trace``) and further ``parts``
        (e.g. ``kg.rdf.facts.FactsWriter`` lines) as N-Triples byte chunks."""
        head = [self.episode_lines(), self.sensor_lines(), self.entity_lines()]
        if trace is not None:
            head.append(self.observation_lines(trace, observation_stride))
        return chunked([*head, *parts])
