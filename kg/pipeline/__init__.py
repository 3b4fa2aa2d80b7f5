"""The pipeline: a trace or a recording through perception and grounding into a store, as one
episode graph written in one atomic replacement (``scenekg ground``; the demo uses it too)."""

from kg.pipeline.episode import GroundedEpisode, ground, load_grounded
from kg.pipeline.recording import (
    BARE_SKELETON_MOUNT,
    GroundedRecording,
    ground_recording,
    open_recording,
)

__all__ = [
    "BARE_SKELETON_MOUNT",
    "GroundedEpisode",
    "GroundedRecording",
    "ground",
    "ground_recording",
    "load_grounded",
    "open_recording",
]
