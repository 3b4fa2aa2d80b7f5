"""Kinect v1 (20-joint) text formats: UTKinect-Action3D and MSR Action3D, reader and writer.

Both are mapped onto the 25 Kinect v2 joints through the ontology's v1 annotation
(:attr:`perception.body.BodyModel.v1_to_v2`); the five v2 joints without a v1 counterpart
(Neck, HandTipLeft, ThumbLeft, HandTipRight, ThumbRight) are masked, never invented, and named in
``SkeletonRecording.missing_joints``. Neither format has tracking states or orientations: every
joint read is "tracked" (MSR: unless below ``min_confidence``), orientations are NaN.

**UTKinect-Action3D** ``joints_sXX_eXX.txt``: one skeleton per line, 61 numbers: the frame
number (the index of the RGB/depth image), then 20 × (x y z) in metres, Kinect v1 SDK joint
order (HipCenter … FootRight). Frame numbers are not contiguous; they give the times
(``frame_number / frame_rate``, 30 Hz) and the frames in between are frames without the person.
A frame number lower than the one before is an error (names the line). A repeated frame number
(the public files have some: two rows for one image) is skipped by default, keeping the first
row, and reported; ``on_duplicate="error"`` raises instead. Rows with a wrong value count or a
non-numeric value are skipped and reported. ``actionLabel.txt``: a sequence-id line, then lines
``action: first_frame last_frame`` (:func:`read_utkinect_labels`).

**MSR Action3D** ``aXX_sYY_eZZ_skeleton3D.txt`` (the "Real3D" release): 20 lines per frame, no
header, each ``x y z c`` (camera coordinates, confidence), in the joint order of the MSR
tracker, which is not the SDK order (:data:`MSR_JOINT_ORDER`). The ``_skeleton.txt`` release holds
screen coordinates (u, v, depth) instead and is rejected, since turning it into metres needs the
unpublished camera intrinsics. The left/right labelling of the MSR order is not documented by
the dataset and third-party loaders disagree; :data:`MSR_JOINT_ORDER` puts the right side first
(as a C++ dataset toolkit does); ``mirror=True`` swaps the sides.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from perception.body import N_JOINTS_V1, N_JOINTS_V2, body_model
from perception.skeleton_recording import (
    SkeletonFormatError,
    SkeletonRecording,
    SkippedFrame,
    assemble_recording,
)

__all__ = [
    "MSR_FRAME_RATE_HZ",
    "MSR_JOINT_ORDER",
    "UTKINECT_FRAME_RATE_HZ",
    "ActionLabel",
    "read_msr_action3d",
    "read_utkinect_joints",
    "read_utkinect_labels",
    "write_msr_action3d",
    "write_utkinect_joints",
]

UTKINECT_FRAME_RATE_HZ = 30.0
#: MSR Action3D was recorded at 15 frames per second (Li, Zhang & Liu, CVPR-W 2010).
MSR_FRAME_RATE_HZ = 15.0

#: Kinect v1 joint names (``act:kinectV1JointName``) of the 20 MSR Action3D rows of a frame.
MSR_JOINT_ORDER: tuple[str, ...] = (
    "ShoulderRight", "ShoulderLeft", "ShoulderCenter", "Spine", "HipRight", "HipLeft",
    "HipCenter", "ElbowRight", "ElbowLeft", "WristRight", "WristLeft", "HandRight", "HandLeft",
    "KneeRight", "KneeLeft", "AnkleRight", "AnkleLeft", "FootRight", "FootLeft", "Head",
)  # fmt: skip


@dataclass(frozen=True)
class ActionLabel:
    """One labelled action: ``[first_frame, last_frame]`` in the source's frame numbers."""

    action: str
    first_frame: int
    last_frame: int


def _v1_layout(v1_names: tuple[str, ...]) -> tuple[np.ndarray, tuple[str, ...]]:
    model = body_model()
    try:
        v2 = np.array([model.v1_to_v2[model.v1_joint_names.index(n)] for n in v1_names])
    except ValueError as exc:
        raise ValueError(f"unknown Kinect v1 joint name in {v1_names}") from exc
    missing = tuple(model.joint_names[i] for i in range(N_JOINTS_V2) if i not in set(v2))
    return v2, missing


def _rows(path: Path) -> list[tuple[int, list[bytes]]]:
    out = []
    for n, line in enumerate(path.read_bytes().split(b"\n"), start=1):
        tok = line.split()
        if tok:
            out.append((n, tok))
    return out


def _to_floats(tok: list[bytes]) -> np.ndarray | None:
    try:
        return np.array([float(t) for t in tok])
    except ValueError:
        return None


def read_utkinect_joints(
    path: str | Path,
    *,
    frame_rate: float = UTKINECT_FRAME_RATE_HZ,
    on_duplicate: Literal["skip", "error"] = "skip",
    labels_path: str | Path | None = None,
    person_id: str = "1",
) -> SkeletonRecording:
    """Read a UTKinect-Action3D ``joints_sXX_eXX.txt`` file (format: module docstring).

    ``labels_path``: an ``actionLabel.txt``; the labels of this file's sequence (``sXX_eXX``
    from the file name) go to ``metadata["actions"]`` as :class:`ActionLabel` tuples.
    ``person_id``: the identity of the one person of the file.
    """
    path = Path(path)
    src = str(path)
    skipped: list[SkippedFrame] = []
    kept: list[tuple[int, int, np.ndarray]] = []  # (line, frame number, 60 values)
    seen: dict[int, int] = {}
    last = None
    for line, tok in _rows(path):
        values = _to_floats(tok)
        number = values[0] if values is not None else None
        if values is None or len(tok) != 1 + 3 * N_JOINTS_V1 or number != int(number):
            reason = (
                f"expected 61 values (frame number, 20 x (x y z)), got {len(tok)}"
                if values is not None
                else "non-numeric value"
            )
            if values is not None and len(tok) == 61:
                reason = f"frame number {tok[0].decode()} is not an integer"
            skipped.append(SkippedFrame(src, line, None, reason))
            continue
        number = int(number)
        if last is not None and number < last:
            raise SkeletonFormatError(
                src, line, None,
                f"frame number {number} comes after {last}: rows must be in frame order; "
                "sort the file by its first column",
            )  # fmt: skip
        if number in seen:
            msg = f"frame number {number} repeated (first at line {seen[number]})"
            if on_duplicate == "error":
                raise SkeletonFormatError(src, line, None, msg)
            skipped.append(SkippedFrame(src, line, None, msg + "; the first row is kept"))
            continue
        seen[number], last = line, number
        kept.append((line, number, values[1:]))
    if not kept:
        raise SkeletonFormatError(src, None, None, "no valid skeleton row")
    lines = np.array([k[0] for k in kept])
    numbers = np.array([k[1] for k in kept], dtype=np.int64)
    v1 = np.stack([k[2] for k in kept]).reshape(-1, N_JOINTS_V1, 3)
    first = int(numbers[0])
    metadata: dict[str, object] = {}
    if labels_path is not None:
        seq = re.search(r"(s\d+_e\d+)", path.name)
        labels = read_utkinect_labels(labels_path)
        if seq is None or seq.group(1) not in labels:
            raise SkeletonFormatError(
                labels_path, None, None, f"no labels for the sequence of {path.name}"
            )
        metadata["actions"] = labels[seq.group(1)]
    n_gaps = int(np.count_nonzero(np.diff(numbers) > 1))
    return _assemble_v1(
        src,
        v1,
        np.ones(v1.shape[:2], dtype=np.int8) * 2,
        numbers - first,
        int(numbers[-1] - first + 1),
        frame_rate,
        np.arange(first, numbers[-1] + 1),
        first / frame_rate,
        body_model().v1_joint_names,
        skipped,
        [
            "UTKinect has no tracking states or orientations: every joint read counts as tracked",
            f"frame numbers {first}..{int(numbers[-1])} at {frame_rate:g} Hz; {n_gaps} gaps "
            "between them are frames without the person",
        ],
        lines,
        person_id,
        metadata,
    )


def _assemble_v1(
    src, v1, states, frames, n_frames, frame_rate, frame_numbers, t0, order, skipped, notes,
    lines, person_id, metadata,
) -> SkeletonRecording:  # fmt: skip
    v2_index, missing = _v1_layout(order)
    n = v1.shape[0]
    joints = np.full((n, N_JOINTS_V2, 3), np.nan)
    state = np.zeros((n, N_JOINTS_V2), dtype=np.int8)
    joints[:, v2_index] = v1
    state[:, v2_index] = states
    line_of_joint = np.repeat(np.asarray(lines, dtype=np.int64)[:, None], N_JOINTS_V2, axis=1)
    return assemble_recording(
        src,
        frame_of_body=frames,
        person_of_body=[person_id] * n,
        joints=joints,
        state=state,
        orientations=None,
        n_frames=n_frames,
        frame_rate=frame_rate,
        frame_numbers=frame_numbers,
        t0=t0,
        skipped=skipped,
        notes=notes,
        line_of_joint=line_of_joint,
        missing_joints=missing,
        metadata=metadata,
    )


_LABEL = re.compile(r"^\s*([A-Za-z_][\w]*)\s*:\s*(-?\d+)\s+(-?\d+)\s*$")


def read_utkinect_labels(path: str | Path) -> dict[str, tuple[ActionLabel, ...]]:
    """Parse a UTKinect ``actionLabel.txt``: ``{sequence id: (ActionLabel, …)}`` in file order.
    A label line before any sequence line, a malformed line or ``first > last`` is an error."""
    path = Path(path)
    out: dict[str, list[ActionLabel]] = {}
    current = None
    for n, line in enumerate(path.read_text(encoding="ascii", errors="replace").splitlines(), 1):
        if not line.strip():
            continue
        m = _LABEL.match(line)
        if m is None:
            if ":" in line or len(line.split()) != 1:
                raise SkeletonFormatError(
                    path, n, None, f"expected 'action: first last' or a sequence id, got {line!r}"
                )
            current = line.strip()
            out.setdefault(current, [])
            continue
        if current is None:
            raise SkeletonFormatError(path, n, None, "action label before any sequence id")
        label = ActionLabel(m.group(1), int(m.group(2)), int(m.group(3)))
        if label.first_frame > label.last_frame:
            raise SkeletonFormatError(path, n, None, f"first frame after last frame: {line!r}")
        out[current].append(label)
    return {k: tuple(v) for k, v in out.items()}


def read_msr_action3d(
    path: str | Path,
    *,
    frame_rate: float = MSR_FRAME_RATE_HZ,
    min_confidence: float | None = None,
    mirror: bool = False,
    scale_to_m: float = 1.0,
    person_id: str = "1",
) -> SkeletonRecording:
    """Read an MSR Action3D ``aXX_sYY_eZZ_skeleton3D.txt`` file (format: module docstring).

    ``min_confidence``: joints whose confidence column is below it are marked untracked (the
    dataset does not document the column's scale, so the default ``None`` keeps all joints and
    only stores the column in ``metadata["confidence"]``, shape (n_frames, 20), MSR order).
    ``mirror``: swap left and right of :data:`MSR_JOINT_ORDER`. ``scale_to_m``: factor from the
    file's units to metres (1.0: the values are taken as metres). A frame with a malformed row
    is skipped and reported; an incomplete last frame (a truncated file) too.
    """
    path = Path(path)
    src = str(path)
    if path.name.endswith("_skeleton.txt"):
        raise SkeletonFormatError(
            src, None, None,
            "this is the screen-coordinate release (u, v, depth per row); read the Real3D "
            "release (*_skeleton3D.txt), which holds camera coordinates",
        )  # fmt: skip
    rows = _rows(path)
    n_frames = len(rows) // N_JOINTS_V1
    skipped: list[SkippedFrame] = []
    if len(rows) % N_JOINTS_V1:
        skipped.append(
            SkippedFrame(
                src, rows[n_frames * N_JOINTS_V1][0], n_frames,
                f"incomplete last frame: {len(rows) % N_JOINTS_V1} of {N_JOINTS_V1} rows "
                "(truncated file)",
            )
        )  # fmt: skip
    values = np.full((n_frames, N_JOINTS_V1, 4), np.nan)
    ok = np.ones(n_frames, dtype=bool)
    for r, (line, tok) in enumerate(rows[: n_frames * N_JOINTS_V1]):
        f, j = divmod(r, N_JOINTS_V1)
        parsed = _to_floats(tok)
        if parsed is None or len(tok) != 4:
            if ok[f]:
                reason = "non-numeric value" if parsed is None else f"{len(tok)} values, not 4"
                skipped.append(SkippedFrame(src, line, f, reason + " (x y z confidence)"))
            ok[f] = False
            continue
        values[f, j] = parsed
    order = MSR_JOINT_ORDER
    if mirror:
        swap = {"Left": "Right", "Right": "Left"}
        order = tuple(re.sub("Left|Right", lambda m: swap[m.group(0)], n) for n in order)
    confidence = values[..., 3]
    states = np.full((n_frames, N_JOINTS_V1), 2, dtype=np.int8)
    if min_confidence is not None:
        states[~(confidence >= min_confidence)] = 0
    lines = np.array([rows[f * N_JOINTS_V1][0] for f in range(n_frames)], dtype=np.int64)
    frames = np.flatnonzero(ok)
    notes = [
        f"MSR Action3D has no timestamps: frames assumed {frame_rate:g} Hz apart",
        "no orientations; the five Kinect v2 joints without a v1 counterpart are masked",
    ]
    rec = _assemble_v1(
        src, values[ok, :, :3] * scale_to_m, states[ok], frames,
        n_frames + (1 if len(rows) % N_JOINTS_V1 else 0), frame_rate, None, 0.0, order,
        skipped, notes, lines[ok], person_id, {"confidence": confidence},
    )  # fmt: skip
    return rec


def write_utkinect_joints(path: str | Path, recording: SkeletonRecording, person: int = 0) -> Path:
    """Write one person of ``recording`` in the UTKinect joints format (frames where the person
    is present; frame numbers from ``recording.frame_numbers``; masked joints as ``nan``)."""
    v1 = recording.joints[:, person][:, body_model().v1_index_array()]
    rows = np.flatnonzero(recording.present[:, person])
    table = np.concatenate(
        [recording.frame_numbers[rows, None].astype(np.float64), v1[rows].reshape(-1, 60)], 1
    )
    np.savetxt(path, table, fmt=["%d"] + ["%.6f"] * 60, delimiter="  ")
    return Path(path)


def write_msr_action3d(path: str | Path, recording: SkeletonRecording, person: int = 0) -> Path:
    """Write one person of ``recording`` in the MSR Action3D Real3D format (every frame; the
    confidence column is 1 where the joint has a position, else 0 with ``0 0 0``)."""
    v1_names = body_model().v1_joint_names
    v2 = np.array([body_model().v1_to_v2[v1_names.index(n)] for n in MSR_JOINT_ORDER])
    xyz = recording.joints[:, person][:, v2]
    ok = np.isfinite(xyz).all(-1)
    table = np.concatenate([np.where(ok[..., None], xyz, 0.0), ok[..., None] * 1.0], -1)
    np.savetxt(path, table.reshape(-1, 4), fmt="%.6f")
    return Path(path)
