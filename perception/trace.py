"""The observation trace: what perception hands to grounding, as plain arrays.

A trace holds every tracked entity of one episode (persons' body parts, objects, structures)
as axis-aligned boxes over time, in the map frame (metres, z up). A point entity (a joint) is a
box of half-extent zero. Grounding consumes these arrays directly, with no round trip through
triples.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Entity", "EpisodeInfo", "Trace"]


@dataclass(frozen=True)
class Entity:
    """One tracked entity.

    ``name`` is unique within the episode and becomes the last IRI segment; ``class_iri`` is the
    ontology class (e.g. ``act:RightHand``); ``part_of`` names the entity it belongs to (a body
    part's person), or ``None``; ``sensor`` names the sensor whose data it was observed in (a
    key of the trace's ``sensors``), or ``None`` for generated or given geometry (a map);
    ``iri`` is set for an entity described in another graph — a floor-plan structure of a map
    graph, which the episodes recorded in that map reuse — and ``None`` for the episode's own.
    """

    name: str
    class_iri: str
    label: str
    part_of: str | None = None
    sensor: str | None = None
    iri: str | None = None


@dataclass(frozen=True)
class EpisodeInfo:
    """What the graph needs to know of an episode besides its samples."""

    episode_id: str
    frame_rate: float
    n_frames: int
    entities: tuple[Entity, ...]
    description: str = ""
    #: (name, description) of each sensor that entities refer to
    sensors: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Trace:
    """Entities over time.

    Attributes
    ----------
    episode_id : str
    frame_rate : float — frames per second
    entities : tuple[Entity, ...] — length n_entities; column order of the arrays
    centres : (n_frames, n_entities, 3) float64 — box centres (m, map frame)
    half_sizes : (n_frames, n_entities, 3) float64 — box half-extents (m), 0 for points
    valid : (n_frames, n_entities) bool — False where a sample is missing or untracked
    inferred : (n_frames, n_entities) bool, optional — valid samples that were not sensed but
        inferred (a hidden object carried by a hand); grounded like the others, never written
        as observations
    """

    episode_id: str
    frame_rate: float
    entities: tuple[Entity, ...]
    centres: np.ndarray
    half_sizes: np.ndarray
    valid: np.ndarray
    description: str = ""
    ground_truth: dict[str, object] = field(default_factory=dict)
    #: sensor name → what it is (e.g. ``"kinect": "Kinect v2 body tracker, 30 Hz"``)
    sensors: dict[str, str] = field(default_factory=dict)
    inferred: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.entities)
        if self.frame_rate <= 0:
            raise ValueError(f"episode {self.episode_id}: frame_rate must be > 0")
        if self.centres.ndim != 3 or self.centres.shape[1:] != (n, 3):
            raise ValueError(
                f"episode {self.episode_id}: centres must be (n_frames, {n}, 3), "
                f"got {self.centres.shape}"
            )
        if self.half_sizes.shape != self.centres.shape:
            raise ValueError(f"episode {self.episode_id}: half_sizes shape differs from centres")
        if self.valid.shape != self.centres.shape[:2]:
            raise ValueError(f"episode {self.episode_id}: valid must be (n_frames, {n})")
        if self.inferred is not None and (
            self.inferred.shape != self.valid.shape or (self.inferred & ~self.valid).any()
        ):
            raise ValueError(
                f"episode {self.episode_id}: inferred must be (n_frames, {n}) and only where valid"
            )
        negative = np.argwhere(self.half_sizes < 0)
        if negative.size:
            frame, entity, _ = negative[0]
            raise ValueError(
                f"episode {self.episode_id}: negative size for entity "
                f"{self.entities[entity].name!r} at frame {frame}"
            )
        names = [e.name for e in self.entities]
        if len(set(names)) != len(names):
            raise ValueError(f"episode {self.episode_id}: entity names must be unique")
        for e in self.entities:
            if e.sensor is not None and e.sensor not in self.sensors:
                raise ValueError(
                    f"episode {self.episode_id}: entity {e.name!r} names sensor {e.sensor!r}, "
                    f"which is not in the trace's sensors {sorted(self.sensors)}"
                )

    @property
    def n_frames(self) -> int:
        return int(self.centres.shape[0])

    @property
    def info(self) -> EpisodeInfo:
        return EpisodeInfo(
            self.episode_id,
            self.frame_rate,
            self.n_frames,
            self.entities,
            self.description,
            tuple(sorted(self.sensors.items())),
        )

    def index(self, name: str) -> int:
        """Column of the entity called ``name``."""
        for i, entity in enumerate(self.entities):
            if entity.name == name:
                return i
        raise KeyError(f"episode {self.episode_id} has no entity {name!r}")
