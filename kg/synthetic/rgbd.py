"""Seeded synthetic RGB-D recordings with ground truth, as a recording folder (issue #5, item 5).

One call writes what a real recording session leaves behind, in the folder format of
:mod:`perception.recording_manifest`, plus the ground truth that made it:

- ``skeletons.skeleton`` — the Kinect v2 skeletons of :mod:`kg.synthetic.skeletons`
  (the scripted two-person scene, or the long many-person recording), NTU format, 30 Hz;
- ``poses.txt`` — the robot's trajectory ``map ← base_link`` (TUM format) at 30 Hz over the
  whole recording: the robot stands :attr:`RobotPath.distance_m` from the table centre on the
  far side from the Kinect, facing the table, turning slowly by ± ``yaw_amplitude_deg`` and
  swaying sideways by ± ``sway_m`` (so that the clouds can only be placed in the map through
  the trajectory, not through one fixed pose);
- ``clouds/cloud_XXXXX.pcd`` + ``clouds.txt`` — organised point clouds of the robot's head
  RGB-D camera (mount ``base_link ← head_camera``, optical axes) at ``cloud_rate_hz``,
  ray-cast by :func:`kg.synthetic.tabletop.render_frame`: the table, the objects at
  their scripted positions and, as occluders, spheres along each present person's hands and
  forearms (from the noise-free joints), so a grasping hand hides the object under it.
  ``XXXXX`` is the skeleton frame the cloud was taken at;
- ``colours.toml`` — colour prototypes (``[prototypes] kind = { rgb = [...], class = "…" }``,
  readable by :meth:`perception.tabletop.colour.ColourPrototypes.from_file`; ``class`` is the
  local class name in ``ontology/activities.ttl``);
- ``recording.toml`` — the manifest; ``truth.json`` — the ground truth (below).

Frames (metres). The Kinect stands in the map on the static mount ``map ← kinect`` with axes
``kinect`` at translation ``(0, 0, KINECT_HEIGHT_M)``: a Kinect point ``(x, y, z)`` is the map
point ``(z, x, y + 1)`` (:data:`KINECT_TO_MAP`), so the skeleton scene's floor ``y = −1`` is
``z = 0`` of the map (z up), its table top ``y = −0.10`` is at 0.90 m, and the Kinect looks
along map +x. Box half sizes permute the same way: ``(hx, hy, hz)`` → ``(hz, hx, hy)``.

Clock. Skeleton frame ``f`` is at ``f / 30`` s (episode time 0 = frame 0). Clouds are taken at
skeleton frames ``round(k · 30 / cloud_rate_hz)``, so the ground truth at a cloud is that of
one skeleton frame, without interpolation.

Point labels (PCD field ``label``, uint32; :func:`decode_labels` maps them back to the
renderer's labels): 0 no return, 1 table, 2 floor, 3 hand or forearm, ``20 + 10 k`` object
``k`` (the mOSD object scheme, so :func:`perception.tabletop.evaluation.mosd_objects` gives the
object index ``k`` and −1 for everything else).

Ground truth (``truth.json`` and :class:`RecordingTruth`): the scripted interactions (type,
person index, the trace's person name ``person_{k+1}``, body ID, object, its prototype and
class, begin/end frame and seconds, recipient), the objects (kind, class, map-frame half size,
albedo), the table box in the map, the intrinsics and mounts, and per cloud: its time and
frame, every object's map-frame centre, its rendered point count, the number of hand pixels
in front of it (:func:`hidden_points`), and the smallest gap (m) between a hand/forearm sphere
and any object box (negative: they touch; ``inf`` / null without a present arm).

Not rendered: the persons' bodies other than hands and forearms, and the Kinect itself.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kg.synthetic.skeletons import (
    FRAME_RATE_HZ,
    SyntheticSkeletons,
    make_long_recording,
    make_skeleton_scene,
)
from kg.synthetic.tabletop import (
    LABEL_FLOOR,
    LABEL_NONE,
    LABEL_OCCLUDER,
    LABEL_TABLE,
    Intrinsics,
    SceneObject,
    SensorNoise,
    Table,
    render_frame,
)
from perception.body import body_model
from perception.frames import (
    CAMERA_AXES,
    PoseSeries,
    StaticTransform,
    TransformChain,
    camera_mount,
)
from perception.pointcloud_io import write_pcd
from perception.recording_manifest import read_manifest

__all__ = [
    "CLASS_OF_KIND",
    "KINECT_HEIGHT_M",
    "KINECT_TO_MAP",
    "ArmSpheres",
    "HeadCamera",
    "RecordingTruth",
    "RobotPath",
    "SyntheticRecordingError",
    "arm_spheres_map",
    "decode_labels",
    "encode_labels",
    "expected_rgb",
    "hand_object_gap",
    "hidden_points",
    "kinect_to_map",
    "robot_poses",
    "scaled_intrinsics",
    "write_synthetic_recording",
]

#: Height (m) of the Kinect above the map floor: its frame's floor y = −1 m becomes z = 0.
KINECT_HEIGHT_M = 1.0
#: Rotation map ← kinect for the ``kinect`` axes (columns: Kinect x, y, z in the map), the same
#: as :data:`perception.frames.CAMERA_AXES` ``["kinect"]``; written out so that the tests check
#: the manifest's mount against an independent statement of the geometry.
KINECT_TO_MAP = CAMERA_AXES["kinect"]
#: Kinect-frame half sizes → map-frame half sizes: map (x, y, z) = kinect (z, x, y).
_HALF_PERMUTATION = (2, 0, 1)

#: Object kind (``SyntheticObject.kind``) → local class name in ``ontology/activities.ttl``.
#: The scenes' bread is a slice (1.5 cm half thickness), hence ``BreadSlice``.
CLASS_OF_KIND: dict[str, str] = {
    "bread": "BreadSlice",
    "cup": "Cup",
    "knife": "Knife",
    "plate": "Plate",
    "kettle": "Kettle",
    "board": "ChoppingBoard",
    "teabag": "TeaBag",
}
#: Rendered shape per kind (others are boxes): a cup is a vertical cylinder inside its box.
_SHAPE_OF_KIND = {"cup": "cylinder"}

#: Table colour (0–255): a muted green, unlike every object prototype.
TABLE_RGB = (95, 125, 95)
#: Lighting passed to the renderer (its defaults), also used to predict prototype colours.
LIGHT_DIR = (0.3, -0.4, 1.0)
AMBIENT = 0.6

#: The renderer's Kinect-like depth and colour noise (its documented defaults).
DEFAULT_DEPTH_NOISE = SensorNoise()

# File label codes (module docstring).
_FILE_NONE, _FILE_TABLE, _FILE_FLOOR, _FILE_OCCLUDER = 0, 1, 2, 3
_FILE_OBJECT_BASE, _FILE_OBJECT_STEP = 20, 10


class SyntheticRecordingError(ValueError):
    """Arguments that cannot make a recording; the message says which and what to use."""


@dataclass(frozen=True)
class RobotPath:
    """The robot base ``map ← base_link`` over time (metres, degrees, seconds).

    The base stands ``distance_m`` from the table centre along map +x (the far side from the
    Kinect), facing the table (yaw 180°); its yaw is ``180° + yaw_amplitude_deg · sin(2π t /
    period_s)`` and its map y is ``sway_m · sin(2π t / period_s)`` (a slow turn and sideways
    sway, so the cloud-to-map transform changes over the recording).
    """

    distance_m: float = 0.85
    yaw_amplitude_deg: float = 4.0
    sway_m: float = 0.04
    period_s: float = 20.0


@dataclass(frozen=True)
class HeadCamera:
    """The head RGB-D camera: mount ``base_link ← head_camera`` (optical axes) at
    ``translation`` (m), tilted down by ``pitch_down_deg``; the intrinsics are the Kinect v1
    defaults of :class:`kg.synthetic.tabletop.Intrinsics` scaled to ``resolution``."""

    translation: tuple[float, float, float] = (0.0, 0.0, 1.4)
    pitch_down_deg: float = 35.0


@dataclass(frozen=True)
class ArmSpheres:
    """Occluder spheres of one arm (radii in m): one on the hand tip, the hand and the wrist,
    ``forearm_samples`` evenly between wrist and elbow (exclusive) and one on the elbow."""

    tip_radius_m: float = 0.03
    hand_radius_m: float = 0.045
    wrist_radius_m: float = 0.035
    forearm_radius_m: float = 0.04
    forearm_samples: int = 3


@dataclass
class RecordingTruth:
    """What :func:`write_synthetic_recording` wrote, in memory (module docstring).

    cloud_frames : (C,) skeleton frame of each cloud; cloud_times : (C,) s
    object_centres_map : (C, K, 3) object box centres in the map at each cloud
    object_half_sizes_map : (K, 3)
    visible_points : (C, K) rendered points of each object per cloud
    hidden_points : (C, K) hand pixels in front of each object (:func:`hidden_points`)
    hand_gap_m : (C,) smallest gap between an arm sphere and an object box (inf: no arm)
    camera_to_map : (C, 4, 4) head camera pose at each cloud
    """

    folder: Path
    manifest: Path
    seed: int
    scene_kind: str
    episode_id: str
    n_frames: int
    frame_rate_hz: float
    interactions: tuple[dict, ...]
    objects: tuple[dict, ...]
    table: dict
    intrinsics: Intrinsics
    cloud_frames: np.ndarray
    cloud_times: np.ndarray
    cloud_files: tuple[Path, ...]
    object_centres_map: np.ndarray
    object_half_sizes_map: np.ndarray
    visible_points: np.ndarray
    hidden_points: np.ndarray
    hand_gap_m: np.ndarray
    camera_to_map: np.ndarray
    scene: SyntheticSkeletons = field(repr=False)

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o["name"] for o in self.objects)


def kinect_to_map(points: np.ndarray) -> np.ndarray:
    """Kinect camera-frame points (…, 3) → map frame (module docstring)."""
    return np.asarray(points, float) @ KINECT_TO_MAP.T + np.array([0.0, 0.0, KINECT_HEIGHT_M])


def encode_labels(label: np.ndarray) -> np.ndarray:
    """Renderer labels → file labels (uint32; module docstring)."""
    label = np.asarray(label, dtype=np.int64)
    out = np.full(label.shape, _FILE_NONE, dtype=np.uint32)
    out[label == LABEL_TABLE] = _FILE_TABLE
    out[label == LABEL_FLOOR] = _FILE_FLOOR
    out[label == LABEL_OCCLUDER] = _FILE_OCCLUDER
    obj = label >= 0
    out[obj] = _FILE_OBJECT_BASE + _FILE_OBJECT_STEP * label[obj]
    return out


def decode_labels(file_label: np.ndarray) -> np.ndarray:
    """File labels → renderer labels (object index ≥ 0, or the ``LABEL_*`` codes)."""
    lab = np.asarray(file_label, dtype=np.int64)
    out = np.full(lab.shape, LABEL_NONE, dtype=np.int64)
    out[lab == _FILE_TABLE] = LABEL_TABLE
    out[lab == _FILE_FLOOR] = LABEL_FLOOR
    out[lab == _FILE_OCCLUDER] = LABEL_OCCLUDER
    obj = lab >= _FILE_OBJECT_BASE
    out[obj] = (lab[obj] - _FILE_OBJECT_BASE) // _FILE_OBJECT_STEP
    return out


def scaled_intrinsics(resolution: tuple[int, int]) -> Intrinsics:
    """Kinect v1 intrinsics (640×480, f = 525 px) scaled to ``(width, height)``; the principal
    point scales about pixel centres: c' = (c + ½) · s − ½."""
    w, h = int(resolution[0]), int(resolution[1])
    if w < 8 or h < 8:
        raise SyntheticRecordingError(f"resolution {resolution}: use at least 8 × 8 pixels")
    k = Intrinsics()
    sx, sy = w / k.width, h / k.height
    return Intrinsics(w, h, k.fx * sx, k.fy * sy, (k.cx + 0.5) * sx - 0.5, (k.cy + 0.5) * sy - 0.5)


def _yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """(n,) yaw about map z (rad) → (n, 4) quaternions x, y, z, w."""
    q = np.zeros((len(yaw), 4))
    q[:, 2] = np.sin(yaw / 2)
    q[:, 3] = np.cos(yaw / 2)
    return q


def robot_poses(times: np.ndarray, table_centre_xy: np.ndarray, path: RobotPath) -> PoseSeries:
    """The base trajectory ``map ← base_link`` of :class:`RobotPath` at ``times`` (s)."""
    phase = 2 * np.pi * np.asarray(times, float) / path.period_s
    trans = np.zeros((len(times), 3))
    trans[:, 0] = table_centre_xy[0] + path.distance_m
    trans[:, 1] = table_centre_xy[1] + path.sway_m * np.sin(phase)
    yaw = np.pi + np.deg2rad(path.yaw_amplitude_deg) * np.sin(phase)
    return PoseSeries("map", "base_link", np.asarray(times, float), trans, _yaw_quaternions(yaw))


def _write_tum(path: Path, poses: PoseSeries) -> None:
    rows = np.column_stack([poses.times, poses.translations, poses.rotations_xyzw])
    header = "# synthetic robot trajectory map <- base_link (TUM: timestamp tx ty tz qx qy qz qw)\n"
    body = "".join(f"{r[0]:.6f} " + " ".join(f"{v:.9f}" for v in r[1:]) + "\n" for r in rows)
    path.write_text(header + body, encoding="ascii")


def arm_spheres_map(
    joints_map: np.ndarray, present: np.ndarray, arm: ArmSpheres = ArmSpheres()
) -> np.ndarray:
    """Occluder spheres of both arms of every person: joints (C, P, 25, 3) map frame and
    ``present`` (C, P) → (C, P, 2·S, 4) spheres (x, y, z, r); rows of absent persons are NaN."""
    m = body_model()
    per_side = []
    for side in ("Right", "Left"):
        tip, hand, wrist, elbow = (
            joints_map[:, :, m.joint_index(f"{j}{side}")]
            for j in ("HandTip", "Hand", "Wrist", "Elbow")
        )
        s = np.linspace(0.0, 1.0, arm.forearm_samples + 2)[1:]  # wrist excluded, elbow included
        fore = wrist[:, :, None] + s[None, None, :, None] * (elbow - wrist)[:, :, None]
        centres = np.concatenate([tip[:, :, None], hand[:, :, None], wrist[:, :, None], fore], 2)
        radii = [arm.tip_radius_m, arm.hand_radius_m, arm.wrist_radius_m]
        radii += [arm.forearm_radius_m] * len(s)
        r = np.broadcast_to(np.asarray(radii), centres.shape[:3])
        per_side.append(np.concatenate([centres, r[..., None]], axis=3))
    spheres = np.concatenate(per_side, axis=2)
    spheres[~present] = np.nan
    return spheres


def hand_object_gap(spheres: np.ndarray, centres: np.ndarray, half_sizes: np.ndarray) -> np.ndarray:
    """Smallest gap (m) per cloud between any sphere surface and any object box (negative:
    they intersect): spheres (C, M, 4) with NaN rows ignored, box centres (C, K, 3), half
    sizes (K, 3) → (C,); ``inf`` where a cloud has no sphere."""
    d = np.abs(spheres[:, :, None, :3] - centres[:, None, :, :]) - half_sizes[None, None]
    dist = np.linalg.norm(np.maximum(d, 0.0), axis=3) - spheres[:, :, None, 3]
    dist = np.where(np.isnan(dist), np.inf, dist)
    return dist.reshape(len(spheres), -1).min(axis=1, initial=np.inf)


def hidden_points(
    label: np.ndarray,
    camera_to_map: np.ndarray,
    intrinsics: Intrinsics,
    centres: np.ndarray,
    half_sizes: np.ndarray,
) -> np.ndarray:
    """Points of each object hidden by a hand in one rendered frame: the pixels labelled
    ``LABEL_OCCLUDER`` whose ray also meets the object's box (K,). The z-buffer put the hand in
    front there, so the object is behind it. For a cylinder the box bounds the object, so the
    count is an upper bound; pixels without a return (dropouts) are not counted."""
    k = intrinsics
    idx = np.flatnonzero(np.asarray(label) == LABEL_OCCLUDER)
    if idx.size == 0:
        return np.zeros(len(centres), dtype=np.int64)
    u, v = idx % k.width, idx // k.width
    d_cam = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones(idx.size)], axis=1)
    d = d_cam @ camera_to_map[:3, :3].T
    o = camera_to_map[:3, 3]
    lo, hi = centres - half_sizes, centres + half_sizes  # (K, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d[:, None, :]
        t1, t2 = (lo[None] - o) * inv, (hi[None] - o) * inv
    t_near = np.fmin(t1, t2).max(axis=2)
    t_far = np.fmax(t1, t2).min(axis=2)
    return ((t_far >= t_near) & (t_far > 0)).sum(axis=0)


def expected_rgb(
    albedo: np.ndarray, half_size: np.ndarray, centre: np.ndarray, eye: np.ndarray
) -> np.ndarray:
    """The colour an object is expected to show the camera at ``eye``: its albedo (0–255) times
    the renderer's Lambert shade ``ambient + (1 − ambient) · max(0, n·l)`` averaged over the
    box faces, each weighted by its area projected towards the eye (face area · max(0, n·v))."""
    normals = np.vstack([np.eye(3), -np.eye(3)])
    h = np.asarray(half_size, float)
    areas = 4 * np.array([h[1] * h[2], h[0] * h[2], h[0] * h[1]] * 2)
    view = np.asarray(eye, float) - np.asarray(centre, float)
    view /= np.linalg.norm(view)
    light = np.asarray(LIGHT_DIR, float) / np.linalg.norm(LIGHT_DIR)
    weight = areas * np.clip(normals @ view, 0.0, None)
    shade = AMBIENT + (1 - AMBIENT) * np.clip(normals @ light, 0.0, None)
    mean_shade = float((weight * shade).sum() / max(weight.sum(), 1e-12))
    return np.clip(np.rint(np.asarray(albedo, float) * mean_shade), 0, 255).astype(int)


def _toml_value(v: object) -> str:
    if isinstance(v, str):
        return json.dumps(v)  # a JSON string is a valid TOML basic string
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def _mount_dict(parent: str, tf: dict) -> dict:
    return {"parent": parent, **tf}


def _check_args(scene: str, duration_s, n_persons, cloud_rate_hz: float) -> None:
    if scene not in ("scripted", "long"):
        raise SyntheticRecordingError(f"scene {scene!r}: use 'scripted' or 'long'")
    if scene == "scripted" and (duration_s is not None or n_persons is not None):
        raise SyntheticRecordingError(
            "the scripted scene has a fixed length (20 s) and two persons; duration_s and "
            "n_persons are for scene='long'"
        )
    if not (math.isfinite(cloud_rate_hz) and 0 < cloud_rate_hz <= FRAME_RATE_HZ):
        raise SyntheticRecordingError(
            f"cloud_rate_hz = {cloud_rate_hz}: use a rate in (0, {FRAME_RATE_HZ:g}] Hz (clouds "
            "are taken at skeleton frames)"
        )


def write_synthetic_recording(
    folder: str | Path,
    *,
    seed: int = 11,
    scene: str = "scripted",
    duration_s: float | None = None,
    n_persons: int | None = None,
    cloud_rate_hz: float = 5.0,
    resolution: tuple[int, int] = (320, 240),
    with_clouds: bool = True,
    encoding: str = "binary",
    robot: RobotPath = RobotPath(),
    camera: HeadCamera = HeadCamera(),
    arm: ArmSpheres = ArmSpheres(),
    noise: SensorNoise = DEFAULT_DEPTH_NOISE,
) -> RecordingTruth:
    """Write a synthetic recording folder (module docstring) and return its ground truth.

    ``scene``: ``"scripted"`` (:func:`make_skeleton_scene`, 20 s, two persons) or ``"long"``
    (:func:`make_long_recording` with ``duration_s`` (default 600 s) and ``n_persons``
    (default 6)). ``seed`` drives the skeleton sensor noise and the depth/colour noise (each
    cloud's generator is seeded by ``(seed, frame)``, so a cloud does not depend on which other
    clouds are rendered). ``with_clouds=False`` writes skeletons and poses only (fast).
    ``encoding``: PCD body encoding: ``binary`` (PCL's ``savePCDFileBinary``, the default: read
    with numpy, ~7 ms per 320×240 cloud) or ``binary_compressed`` (PCL's LZF layout, decoded by
    open3d's reader, ~50 ms per cloud).
    """
    _check_args(scene, duration_s, n_persons, cloud_rate_hz)
    if encoding not in ("binary", "binary_compressed"):
        raise SyntheticRecordingError(f"encoding {encoding!r}: use 'binary_compressed' or 'binary'")
    intr = scaled_intrinsics(resolution)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if scene == "scripted":
        sk = make_skeleton_scene(seed)
    else:
        sk = make_long_recording(
            600.0 if duration_s is None else float(duration_s),
            6 if n_persons is None else int(n_persons),
            seed,
        )
    n_frames = sk.sensor.n_frames
    episode = f"synthetic-rgbd-{scene}-{seed}"
    sk.write_ntu(folder / "skeletons.skeleton")

    # static Kinect mount and the robot; the chain is built as a reader of the manifest would
    kinect_mount = {"translation": [0.0, 0.0, KINECT_HEIGHT_M], "axes": "kinect"}
    head_mount = {
        "translation": [float(x) for x in camera.translation],
        "axes": "optical",
        "pitch_down_deg": float(camera.pitch_down_deg),
    }
    table_c_k, table_h_k = (np.asarray(v, float) for v in sk.table)
    table_centre = kinect_to_map(table_c_k)
    table_half = table_h_k[list(_HALF_PERMUTATION)]
    table_top = float(table_centre[2] + table_half[2])
    frame_times = np.arange(n_frames) / FRAME_RATE_HZ
    poses = robot_poses(frame_times, table_centre[:2], robot)
    _write_tum(folder / "poses.txt", poses)
    head: StaticTransform = camera_mount(
        "base_link",
        "head_camera",
        translation=tuple(head_mount["translation"]),
        axes="optical",
        pitch_down_deg=camera.pitch_down_deg,
    )
    chain = TransformChain([poses, head])

    objects = sk.objects
    half_map = np.asarray(sk.object_half_sizes, float)[:, list(_HALF_PERMUTATION)]
    kinds = sorted({o.kind for o in objects})
    unknown = [k for k in kinds if k not in CLASS_OF_KIND]
    if unknown:
        raise SyntheticRecordingError(f"object kind(s) {unknown} have no ontology class")

    # clouds at skeleton frames
    step = FRAME_RATE_HZ / cloud_rate_hz
    cloud_frames = np.unique(np.rint(np.arange(0.0, n_frames, step)).astype(np.int64))
    cloud_frames = cloud_frames[cloud_frames < n_frames]
    cloud_times = cloud_frames / FRAME_RATE_HZ
    rot, trans, _ = chain.lookup("map", "head_camera", cloud_times)
    cam_to_map = np.tile(np.eye(4), (len(cloud_frames), 1, 1))
    cam_to_map[:, :3, :3], cam_to_map[:, :3, 3] = rot, trans
    centres_map = kinect_to_map(sk.object_centres[cloud_frames])
    joints_map = kinect_to_map(sk.truth_joints[cloud_frames])
    spheres = arm_spheres_map(joints_map, sk.sensor.present[cloud_frames], arm)
    spheres = spheres.reshape(len(cloud_frames), -1, 4)
    gap = hand_object_gap(spheres, centres_map, half_map)

    # colour prototypes: one per kind, the colour its first object shows the first cloud's eye
    eye0 = cam_to_map[0, :3, 3]
    first = {}
    for i, o in enumerate(objects):
        first.setdefault(o.kind, i)
    prototypes = {
        kind: {
            "rgb": expected_rgb(
                np.asarray(objects[i].rgb) * 255, half_map[i], centres_map[0, i], eye0
            ).tolist(),
            "class": CLASS_OF_KIND[kind],
        }
        for kind, i in first.items()
    }
    colours = "# colour prototypes of the synthetic objects (perception.tabletop.colour)\n"
    colours += "max_delta_e = 25.0\nlightness_weight = 2.0\n\n[prototypes]\n"
    colours += "".join(f"{k} = {_toml_value(v)}\n" for k, v in prototypes.items())
    (folder / "colours.toml").write_text(colours, encoding="utf-8")

    visible = np.zeros((len(cloud_frames), len(objects)), dtype=np.int64)
    hidden = np.zeros_like(visible)
    files: list[Path] = []
    if with_clouds:
        (folder / "clouds").mkdir(exist_ok=True)
        table = Table(tuple(table_centre[:2]), tuple(table_half[:2]), table_top, TABLE_RGB)
        rgb255 = [tuple(round(c * 255) for c in o.rgb) for o in objects]
        shapes = [_SHAPE_OF_KIND.get(o.kind, "box") for o in objects]
        lines = ["# synthetic head-camera clouds: timestamp (s) path\n"]
        for c, f in enumerate(cloud_frames):  # one render per cloud
            scene_objects = [
                SceneObject(o.name, tuple(centres_map[c, i]), tuple(half_map[i]), rgb, shape)
                for i, (o, rgb, shape) in enumerate(zip(objects, rgb255, shapes, strict=True))
            ]
            occ = spheres[c][np.isfinite(spheres[c]).all(axis=1)]
            frame = render_frame(
                cam_to_map[c],
                table,
                scene_objects,
                occ,
                rng=np.random.default_rng([seed, int(f)]),
                intrinsics=intr,
                noise=noise,
                light_dir=LIGHT_DIR,
                ambient=AMBIENT,
            )
            visible[c] = np.bincount(frame.label[frame.label >= 0], minlength=len(objects))
            hidden[c] = hidden_points(frame.label, cam_to_map[c], intr, centres_map[c], half_map)
            name = f"clouds/cloud_{int(f):05d}.pcd"
            write_pcd(
                folder / name,
                frame.xyz,
                rgb=frame.rgb,
                label=encode_labels(frame.label),
                width=frame.width,
                height=frame.height,
                encoding=encoding,
            )
            files.append(folder / name)
            lines.append(f"{cloud_times[c]:.6f} {name}\n")
        (folder / "clouds.txt").write_text("".join(lines), encoding="ascii")

    desc = (
        f"synthetic RGB-D recording ({scene} scene, {sk.truth_joints.shape[1]} persons, "
        f"{n_frames / FRAME_RATE_HZ:g} s, seed {seed}): Kinect v2 skeletons"
        + (f" and head-camera clouds at {cloud_rate_hz:g} Hz" if with_clouds else "")
    )
    manifest = [
        f"episode = {_toml_value(episode)}",
        f"description = {_toml_value(desc)}",
        "",
        "[skeletons]",
        'file = "skeletons.skeleton"',
        'format = "ntu"',
        'frame = "kinect"',
        f"mount = {_toml_value(_mount_dict('map', kinect_mount))}",
        "",
    ]
    if with_clouds:
        manifest += [
            "[clouds]",
            'list = "clouds.txt"',
            'frame = "head_camera"',
            f"mount = {_toml_value(_mount_dict('base_link', head_mount))}",
            'colours = "colours.toml"',
            "",
        ]
    manifest += ["[poses]", 'file = "poses.txt"', 'parent = "map"', 'child = "base_link"', ""]
    manifest_path = folder / "recording.toml"
    manifest_path.write_text("\n".join(manifest), encoding="utf-8")
    read_manifest(manifest_path)  # what we wrote must be a valid recording

    body_ids = sk.sensor.person_ids
    kind_of = {o.name: o.kind for o in objects}
    interactions = tuple(
        {
            "type": it.type,
            "person": it.person,
            "person_name": f"person_{it.person + 1}",
            "body_id": body_ids[it.person],
            "object": it.object,
            "prototype": kind_of[it.object],
            "class": CLASS_OF_KIND[kind_of[it.object]],
            "begin_frame": it.begin,
            "end_frame": it.end,
            "begin_s": it.begin / FRAME_RATE_HZ,
            "end_s": it.end / FRAME_RATE_HZ,
            "recipient": it.recipient,
            "recipient_name": None if it.recipient is None else f"person_{it.recipient + 1}",
        }
        for it in sk.interactions
    )
    object_rows = tuple(
        {
            "name": o.name,
            "kind": o.kind,
            "prototype": o.kind,
            "class": CLASS_OF_KIND[o.kind],
            "shape": _SHAPE_OF_KIND.get(o.kind, "box"),
            "rgb": [round(c * 255) for c in o.rgb],
            "half_size_map": half_map[i].tolist(),
        }
        for i, o in enumerate(objects)
    )
    table_row = {  # the scene's top board; rendered as a box from the floor up to top_z
        "centre_map": np.round(table_centre, 9).tolist(),
        "half_size_map": np.round(table_half, 9).tolist(),
        "top_z": round(table_top, 9),
        "rendered_as": "box from z = 0 to top_z over centre ± half_size in x and y",
        "rgb": list(TABLE_RGB),
    }
    truth = RecordingTruth(
        folder=folder,
        manifest=manifest_path,
        seed=seed,
        scene_kind=scene,
        episode_id=episode,
        n_frames=n_frames,
        frame_rate_hz=FRAME_RATE_HZ,
        interactions=interactions,
        objects=object_rows,
        table=table_row,
        intrinsics=intr,
        cloud_frames=cloud_frames if with_clouds else cloud_frames[:0],
        cloud_times=cloud_times if with_clouds else cloud_times[:0],
        cloud_files=tuple(files),
        object_centres_map=centres_map if with_clouds else centres_map[:0],
        object_half_sizes_map=half_map,
        visible_points=visible if with_clouds else visible[:0],
        hidden_points=hidden if with_clouds else hidden[:0],
        hand_gap_m=gap if with_clouds else gap[:0],
        camera_to_map=cam_to_map if with_clouds else cam_to_map[:0],
        scene=sk,
    )
    _write_truth_json(folder / "truth.json", truth, kinect_mount, head_mount, robot, noise)
    return truth


def _write_truth_json(
    path: Path,
    t: RecordingTruth,
    kinect_mount: dict,
    head_mount: dict,
    robot: RobotPath,
    noise: SensorNoise,
) -> None:
    k = t.intrinsics
    doc = {
        "episode": t.episode_id,
        "seed": t.seed,
        "scene": t.scene_kind,
        "frame_rate_hz": t.frame_rate_hz,
        "n_frames": t.n_frames,
        "duration_s": t.n_frames / t.frame_rate_hz,
        "persons": [
            {"index": i, "person_name": f"person_{i + 1}", "body_id": b}
            for i, b in enumerate(t.scene.sensor.person_ids)
        ],
        "interactions": list(t.interactions),
        "objects": list(t.objects),
        "table": t.table,
        "frames": {
            "kinect": {"parent": "map", **kinect_mount},
            "head_camera": {"parent": "base_link", **head_mount},
            "robot_path": vars(robot),
        },
        "intrinsics": {
            "width": k.width,
            "height": k.height,
            "fx": k.fx,
            "fy": k.fy,
            "cx": k.cx,
            "cy": k.cy,
        },
        "depth_noise": {n: v if math.isfinite(v) else None for n, v in vars(noise).items()},
        "label_codes": {
            "none": _FILE_NONE,
            "table": _FILE_TABLE,
            "floor": _FILE_FLOOR,
            "hand": _FILE_OCCLUDER,
            "object": f"{_FILE_OBJECT_BASE} + {_FILE_OBJECT_STEP} * object index",
        },
        "clouds": [
            {
                "time_s": round(float(t.cloud_times[c]), 6),
                "frame": int(t.cloud_frames[c]),
                "file": t.cloud_files[c].relative_to(t.folder).as_posix(),
                "object_centres_map": np.round(t.object_centres_map[c], 5).tolist(),
                "visible_points": t.visible_points[c].tolist(),
                "hidden_points": t.hidden_points[c].tolist(),
                "hand_gap_m": None
                if not np.isfinite(t.hand_gap_m[c])
                else round(float(t.hand_gap_m[c]), 5),
            }
            for c in range(len(t.cloud_frames))
        ],
    }
    path.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    """``python -m kg.synthetic.rgbd FOLDER [--scene long] …``: write a recording."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--scene", choices=("scripted", "long"), default="scripted")
    ap.add_argument("--duration", type=float, default=None, help="s (scene long)")
    ap.add_argument("--persons", type=int, default=None, help="(scene long)")
    ap.add_argument("--cloud-rate", type=float, default=5.0, help="Hz")
    ap.add_argument("--resolution", type=int, nargs=2, default=(320, 240), metavar=("W", "H"))
    ap.add_argument("--no-clouds", action="store_true")
    a = ap.parse_args(argv)
    truth = write_synthetic_recording(
        a.folder,
        seed=a.seed,
        scene=a.scene,
        duration_s=a.duration,
        n_persons=a.persons,
        cloud_rate_hz=a.cloud_rate,
        resolution=tuple(a.resolution),
        with_clouds=not a.no_clouds,
    )
    print(
        f"{truth.manifest}: {truth.n_frames} skeleton frames, {len(truth.cloud_files)} clouds, "
        f"{len(truth.objects)} objects, {len(truth.interactions)} scripted interactions"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
