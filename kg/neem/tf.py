"""Trajectories as tf-like JSON documents (the NEEM experience part openEASE replays).

KnowRob logs poses as ROS ``geometry_msgs/TransformStamped`` documents in a MongoDB collection
``tf``, one document per transform (not arrays; NEEM handbook, "pose data"; KnowRob's tf
logger)::

    {"header": {"seq": 0, "stamp": {"$date": "2026-01-01T00:00:00.033Z"}, "frame_id": "map"},
     "child_frame_id": "person_1/right_hand",
     "transform": {"translation": {"x": …, "y": …, "z": …},
                   "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}

One tf frame per tracked entity (each joint / body part and each object): the child frame is the
entity's name, which the narrative gives as its ``kr:frameName``; the parent is the world frame
(``map``, z up, metres). The translation is the entity's box centre. The trace carries
axis-aligned boxes and points only, so every rotation is the identity quaternion; that is a
statement of the data, not a default for unknown orientations. ``header.stamp`` is absolute
(episode start + frame / frame rate) in MongoDB extended JSON (``$date``, millisecond ISO 8601
in UTC), ``seq`` counts the documents of each child frame from 0. Invalid samples (the trace's
mask) are not written; their number is reported.

The poses come from a :class:`perception.trace.Trace` or from the store's observations
(``queries/neem/tf_poses.rq``); both give the same :class:`Poses`. Building is vectorised over
samples; only the final text formatting touches each document.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np
from rdflib import URIRef

from kg.base.vocab import episode_base, episode_graph
from kg.stores.base import TripleStore
from perception.trace import Trace

__all__ = ["Poses", "TfError", "poses_from_store", "poses_from_trace", "tf_lines"]

#: The world frame all transforms are given in (``docs/ontology-conventions.md``: map, z up).
WORLD_FRAME = "map"


class TfError(ValueError):
    """Poses cannot be written as tf documents; the message names entity and frame."""


@dataclass(frozen=True)
class Poses:
    """Samples of entity poses, one row per (entity, frame) sample, sorted by time then entity.

    Attributes
    ----------
    names : tuple of str — tf child frame names (sorted), indexed by ``entity``
    entity : (n,) int64 — index into ``names``
    frame : (n,) int64 — frame index in the episode
    time_s : (n,) float64 — seconds from the episode start
    translation : (n, 3) float64 — metres, world frame
    rotation : (n, 4) float64 — unit quaternions (x, y, z, w)
    skipped : int — samples not written because the trace marked them invalid (from the store:
        entities × observed frames minus observations)
    """

    names: tuple[str, ...]
    entity: np.ndarray
    frame: np.ndarray
    time_s: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    skipped: int = 0

    def __post_init__(self) -> None:
        n = self.entity.shape[0]
        for name, shape in (
            ("frame", (n,)),
            ("time_s", (n,)),
            ("translation", (n, 3)),
            ("rotation", (n, 4)),
        ):
            if getattr(self, name).shape != shape:
                raise TfError(f"Poses: {name} must have shape {shape}")
        bad = ~np.isfinite(self.translation).all(axis=1) | ~np.isfinite(self.rotation).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise TfError(
                f"pose of {self.names[self.entity[i]]!r} at frame {int(self.frame[i])} is not "
                f"finite ({self.translation[i].tolist()}); mark the sample invalid instead"
            )

    def __len__(self) -> int:
        return int(self.entity.shape[0])


def _sorted(
    names: tuple[str, ...],
    entity: np.ndarray,
    frame: np.ndarray,
    rate: float,
    xyz: np.ndarray,
    skipped: int,
) -> Poses:
    # Canonical frame order (sorted names), so trace and store give identical Poses.
    rank = np.argsort(np.argsort(np.array(names, dtype=object)))
    names = tuple(sorted(names))
    entity = rank[entity]
    order = np.lexsort((entity, frame))
    n = order.size
    rotation = np.zeros((n, 4))
    rotation[:, 3] = 1.0  # axis-aligned boxes and points: identity orientation
    return Poses(
        names=names,
        entity=entity[order].astype(np.int64),
        frame=frame[order].astype(np.int64),
        time_s=frame[order] / rate,
        translation=xyz[order],
        rotation=rotation,
        skipped=skipped,
    )


def poses_from_trace(trace: Trace) -> Poses:
    """Every valid sample of ``trace`` (box centres, identity rotation)."""
    frames, cols = np.nonzero(trace.valid)
    xyz = trace.centres[frames, cols]
    skipped = int(trace.valid.size - frames.size)
    names = tuple(e.name for e in trace.entities)
    return _sorted(names, cols, frames, trace.frame_rate, xyz, skipped)


def poses_from_store(store: TripleStore, episode_id: str) -> Poses:
    """The positions observed in the store's episode graph (``qs:PositionObservation`` /
    ``qs:BoxObservation`` of each entity), as written by ``kg.rdf.episode``.

    Raises
    ------
    TfError
        If the episode has no observations, or two observations give one entity one frame.
    """
    from kg.neem.narrative import neem_query

    graph = episode_graph(episode_id)
    rows = store.select(neem_query("tf_poses").text, bindings={"graph": URIRef(graph)}, native=True)
    if not rows:
        raise TfError(
            f"episode {episode_id!r} has no observations in <{graph}>: no trajectories to "
            "export (was it loaded with observations?)"
        )
    rates = {float(r["rate"].value) for r in rows}
    if len(rates) != 1:
        raise TfError(f"episode {episode_id!r} has {len(rates)} frame rates; expected one")
    base = episode_base(episode_id)
    iris = [r["entity"].value for r in rows]
    names, entity = np.unique(np.array(iris, dtype=object), return_inverse=True)
    frame = np.fromiter((int(r["frame"].value) for r in rows), dtype=np.int64, count=len(rows))
    xyz = np.array(
        [(float(r["x"].value), float(r["y"].value), float(r["z"].value)) for r in rows]
    ).reshape(-1, 3)
    key = entity.astype(np.int64) * (int(frame.max()) + 1) + frame
    uniq, counts = np.unique(key, return_counts=True)
    if (counts > 1).any():
        dup = int(uniq[np.flatnonzero(counts > 1)[0]])
        e, f = divmod(dup, int(frame.max()) + 1)
        raise TfError(
            f"episode {episode_id!r}: {int(counts.max())} observations of {names[e]} at frame {f}"
        )
    frame_names = tuple(str(n)[len(base) :] for n in names)
    # Masked samples leave no observation: count those missing at the observed frames.
    skipped = len(names) * np.unique(frame).size - len(rows)
    return _sorted(frame_names, entity, frame, rates.pop(), xyz, int(skipped))


def tf_lines(poses: Poses, start_time: datetime, *, world_frame: str = WORLD_FRAME) -> list[str]:
    """One JSON document per sample (JSON Lines, as ``mongoimport`` reads them).

    Stamps are ``start_time`` + ``time_s`` rounded to milliseconds (MongoDB dates hold
    milliseconds; finer than a frame up to 500 Hz).
    """
    if start_time.tzinfo is None:
        raise TfError("start_time must be time zone aware (the episode's qs:startTime)")
    start = np.datetime64(start_time.astimezone(UTC).replace(tzinfo=None), "us")
    stamps = start + np.round(poses.time_s * 1e3).astype("timedelta64[ms]")
    iso = np.datetime_as_string(stamps, unit="ms")
    # seq: position of each document within its child frame (rows are time-sorted).
    order = np.argsort(poses.entity, kind="stable")
    counts = np.bincount(poses.entity, minlength=len(poses.names))
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    seq = np.empty(len(poses), dtype=np.int64)
    seq[order] = np.arange(len(poses)) - np.repeat(starts, counts)
    parent = json.dumps(world_frame)
    children = [json.dumps(n) for n in poses.names]
    rows = zip(
        seq.tolist(),
        iso.tolist(),
        poses.entity.tolist(),
        poses.translation.tolist(),
        poses.rotation.tolist(),
        strict=True,
    )
    return [
        f'{{"header": {{"seq": {s}, "stamp": {{"$date": "{t}Z"}}, "frame_id": {parent}}}, '
        f'"child_frame_id": {children[e]}, "transform": {{"translation": '
        f'{{"x": {x!r}, "y": {y!r}, "z": {z!r}}}, '
        f'"rotation": {{"x": {qx!r}, "y": {qy!r}, "z": {qz!r}, "w": {qw!r}}}}}}}'
        for s, t, e, (x, y, z), (qx, qy, qz, qw) in rows
    ]
