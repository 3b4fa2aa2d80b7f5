"""Object identities across frames, by position and colour.

Each frame's detections (centroids and median CIELAB colours) are assigned one-to-one to the
live tracks by the Hungarian method (``scipy.optimize.linear_sum_assignment``; Kuhn 1955) on

    cost = ‖c_track − c_det‖ / position_scale_m + ΔE(track, det) / colour_scale,

where only gated pairs are allowed: ‖Δc‖ ≤ min(max_distance_m + growth_m_per_s · Δt, max_gate_m)
with Δt the seconds since the track was last seen (the longer a track is unseen, the further
its object may have been moved — by the hand that hid it; in seconds, not frames, so that a
1 Hz cloud stream and a 30 Hz one are tracked alike) and ΔE ≤ max_colour_delta_e. An unmatched
detection starts a new track; an unmatched track is *occluded* and keeps its identity for up
to ``max_missed_s`` seconds, then ends. Parameters: ``params.TrackingParams``.

Held objects. Given the tracked hands of each frame (a fixed set of hand slots, NaN where a
hand is not seen), a track whose object was last seen within ``carry_distance_m`` of a hand is
predicted to have moved with that hand since (the hand that hides an object while carrying it
is the reason it is unseen); ``‖Δc‖`` is then the distance to the nearest of the last seen
position and the *carry path* — the polyline of predictions since, which the object followed
until the hand put it down — so an object the hand merely passed is still found where it was,
and one put down on the way and left there when the hand withdrew (between two frames, at a
low cloud rate) is found where it was left.
When such a hidden, carried object is found again where its hand took it, the frames between
are *inferred*: :func:`track_sequence` fills them with the hand-following prediction up to the
frame where it comes closest to where the object was found again, and with that place after
(the hand put it down and withdrew), and flags them in ``TrackArrays.inferred`` (object
permanence: the hand that took the object out of view brought it back). A hidden object that
is not found again is never filled.

``track_sequence`` runs the tracker over a list of frame segmentations and returns the tracks
as arrays over (frames × tracks) — centres, half-sizes and a validity mask — the shape that
``perception.trace.Trace`` holds.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import maximal_intervals
from perception.tabletop.colour import delta_e
from perception.tabletop.params import TrackingParams
from perception.tabletop.segmentation import FrameSegmentation

__all__ = [
    "DEFAULT_TRACKING",
    "FrameTracks",
    "ObjectTracker",
    "TrackArrays",
    "distance_to_path",
    "track_sequence",
]

DEFAULT_TRACKING = TrackingParams()
_BLOCKED = 1e9  # cost of a gated-out pair


@dataclass(frozen=True)
class FrameTracks:
    """The tracker's report for one frame.

    ids : (K,) int64 — the track id of each detection of the frame (row order of the input)
    new : ids that started in this frame
    occluded : ids not seen in this frame but kept (unseen for at most max_missed_s)
    ended : ids dropped in this frame (unseen for longer than max_missed_s)
    """

    frame: int
    ids: np.ndarray
    new: tuple[int, ...]
    occluded: tuple[int, ...]
    ended: tuple[int, ...]


class ObjectTracker:
    """Stateful identity assignment (module docstring); one ``update`` per frame, in order."""

    def __init__(self, params: TrackingParams = DEFAULT_TRACKING) -> None:
        self.params = params
        self._ids = np.zeros(0, dtype=np.int64)
        self._centre = np.zeros((0, 3))
        self._lab = np.zeros((0, 3))
        self._seen_at = np.zeros(0)  # when each track was last detected (s)
        self._carrier = np.zeros(0, dtype=np.int64)  # hand slot carrying the track, -1 none
        self._carrier_at = np.zeros((0, 3))  # that hand's position when last updated
        # each track's carry path since it was last seen; path[0] is where it was last seen
        self._path: list[np.ndarray] = []
        self._next_id = 0
        self._frame = -1
        self._time = -np.inf
        #: (ids, predicted centres, carried) of the live tracks before the last update
        self.last_prediction: tuple[np.ndarray, np.ndarray, np.ndarray] = (
            np.zeros(0, dtype=np.int64),
            np.zeros((0, 3)),
            np.zeros(0, dtype=bool),
        )

    @property
    def live_ids(self) -> np.ndarray:
        return self._ids.copy()

    def _predict(self, hands: np.ndarray | None) -> np.ndarray:
        """Where each live track's object is, if its carrying hand took it along."""
        if hands is None or not len(self._ids):
            return self._centre
        has = self._carrier >= 0
        moved = np.zeros_like(self._centre)
        now = hands[np.where(has, self._carrier, 0)]
        ok = has & np.isfinite(now).all(axis=1)
        moved[ok] = now[ok] - self._carrier_at[ok]
        return self._centre + moved

    def _carriers(self, centres: np.ndarray, hands: np.ndarray | None):
        """The nearest hand slot within carry_distance_m of each centre (-1: none), and its
        position."""
        n = len(centres)
        if hands is None or not len(hands) or not n:
            return np.full(n, -1, dtype=np.int64), np.zeros((n, 3))
        d = np.linalg.norm(centres[:, None, :] - hands[None], axis=2)
        d = np.where(np.isfinite(d), d, np.inf)
        slot = d.argmin(axis=1)
        near = d[np.arange(n), slot] <= self.params.carry_distance_m
        return np.where(near, slot, -1).astype(np.int64), np.where(near[:, None], hands[slot], 0.0)

    def update(
        self,
        centroids: np.ndarray,
        lab: np.ndarray,
        hands: np.ndarray | None = None,
        *,
        time: float | None = None,
    ) -> FrameTracks:
        """Assign ids to this frame's detections: (K, 3) centroids (m), (K, 3) CIELAB; ``hands``
        (H, 3): this frame's tracked hand positions in fixed slots (NaN = not seen); ``time``:
        the frame's time (s; later than the previous frame's), by default ``frame_rate_hz``
        after it."""
        p = self.params
        if hands is not None:
            hands = np.asarray(hands, dtype=np.float64).reshape(-1, 3)
        self._frame += 1
        now = self._frame / p.frame_rate_hz if time is None else float(time)
        if not now > self._time:
            raise ValueError(
                f"frame {self._frame}: time {now:.6f} s is not after the previous frame's "
                f"({self._time:.6f} s); give the frames in time order"
            )
        self._time = now
        det_c = np.asarray(centroids, dtype=np.float64).reshape(-1, 3)
        det_l = np.asarray(lab, dtype=np.float64).reshape(-1, 3)
        if len(det_c) != len(det_l):
            raise ValueError(
                f"frame {self._frame}: {len(det_c)} centroids but {len(det_l)} colours"
            )
        if not (np.isfinite(det_c).all() and np.isfinite(det_l).all()):
            raise ValueError(f"frame {self._frame}: non-finite centroid or colour")
        k, t = len(det_c), len(self._ids)
        det_track = np.full(k, -1, dtype=np.int64)  # index into the live tracks
        predicted = self._predict(hands)
        carried = self._carrier >= 0
        self.last_prediction = (self._ids.copy(), predicted.copy(), carried)
        paths = [
            np.vstack([path, predicted[i]]) if carried[i] else path
            for i, path in enumerate(self._path)
        ]
        if k and t:
            dist = np.stack([distance_to_path(path, det_c) for path in paths])
            de = delta_e(self._lab, det_l, p.lightness_weight)
            reach = np.minimum(
                p.max_distance_m + p.growth_m_per_s * (now - self._seen_at), p.max_gate_m
            )
            gate = (dist <= reach[:, None]) & (de <= p.max_colour_delta_e)
            cost = np.where(gate, dist / p.position_scale_m + de / p.colour_scale, _BLOCKED)
            from scipy.optimize import linear_sum_assignment

            rows, cols = linear_sum_assignment(cost)
            ok = gate[rows, cols]
            det_track[cols[ok]] = rows[ok]
        seen = np.zeros(t, dtype=bool)
        seen[det_track[det_track >= 0]] = True
        matched = det_track >= 0
        # unseen tracks move with their carrying hand; seen ones take their detection
        self._centre = predicted.copy()
        self._centre[det_track[matched]] = det_c[matched]
        self._carrier, self._carrier_at = self._carriers(self._centre, hands)
        self._lab[det_track[matched]] = det_l[matched]
        self._seen_at[seen] = now
        self._path = [self._centre[i : i + 1].copy() if seen[i] else paths[i] for i in range(t)]
        ids = np.full(k, -1, dtype=np.int64)
        ids[matched] = self._ids[det_track[matched]]
        # new tracks
        n_new = int((~matched).sum())
        new_ids = np.arange(self._next_id, self._next_id + n_new, dtype=np.int64)
        self._next_id += n_new
        ids[~matched] = new_ids
        ended_mask = now - self._seen_at > p.max_missed_s
        occluded = tuple(int(i) for i in self._ids[~seen & ~ended_mask])
        ended = tuple(int(i) for i in self._ids[ended_mask])
        keep = ~ended_mask
        self._ids = np.concatenate([self._ids[keep], new_ids])
        self._centre = np.concatenate([self._centre[keep], det_c[~matched]])
        self._lab = np.concatenate([self._lab[keep], det_l[~matched]])
        self._seen_at = np.concatenate([self._seen_at[keep], np.full(n_new, now)])
        new_carrier, new_at = self._carriers(det_c[~matched], hands)
        self._carrier = np.concatenate([self._carrier[keep], new_carrier])
        self._carrier_at = np.concatenate([self._carrier_at[keep], new_at])
        self._path = [pa for pa, k_ in zip(self._path, keep.tolist(), strict=True) if k_]
        self._path += [c[None].copy() for c in det_c[~matched]]
        return FrameTracks(self._frame, ids, tuple(int(i) for i in new_ids), occluded, ended)


def distance_to_path(path: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance (m) of each of ``points`` (K, 3) to the polyline ``path`` (P, 3), P >= 1."""
    if len(path) == 1:
        return np.linalg.norm(points - path[0], axis=1)
    a, ab = path[:-1], np.diff(path, axis=0)  # segments a → a + ab
    length2 = np.maximum((ab**2).sum(axis=1), 1e-18)
    u = np.clip(((points[:, None, :] - a[None]) * ab[None]).sum(axis=2) / length2, 0.0, 1.0)
    nearest = a[None] + u[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


@dataclass(frozen=True)
class TrackArrays:
    """Tracks over a sequence, as arrays (columns = tracks, in id order).

    ids : (T,) int64; names : (T,) most frequent prototype name of each track
    centres, half_sizes : (F, T, 3) — axis-aligned box of the track's detection (input frame)
    valid : (F, T) bool — the track was detected in the frame, or inferred
    inferred : (F, T) bool — not detected, but hidden while carried by a hand and found again
        where the hand took it: the position is the hand-following prediction (module docstring)
    reports : the per-frame ``FrameTracks``
    """

    ids: np.ndarray
    names: tuple[str, ...]
    centres: np.ndarray
    half_sizes: np.ndarray
    valid: np.ndarray
    reports: tuple[FrameTracks, ...]
    inferred: np.ndarray | None = None


def track_sequence(
    frames: Sequence[FrameSegmentation],
    params: TrackingParams = DEFAULT_TRACKING,
    hands: np.ndarray | None = None,
    times: np.ndarray | None = None,
) -> TrackArrays:
    """Track the objects of consecutive frame segmentations (module docstring); ``hands``
    (n_frames, H, 3) are the tracked hands of each frame in fixed slots (NaN = not seen);
    ``times`` (n_frames,) their times in s, increasing (default ``params.frame_rate_hz``)."""
    tracker = ObjectTracker(params)
    if hands is not None and len(hands) != len(frames):
        raise ValueError(f"hands are given for {len(hands)} frames, not {len(frames)}")
    if times is not None and len(times) != len(frames):
        raise ValueError(f"times are given for {len(times)} frames, not {len(frames)}")
    reports, predictions = [], []
    for i, f in enumerate(frames):
        reports.append(
            tracker.update(
                f.objects.centroid,
                f.objects.colour.lab_median,
                None if hands is None else hands[i],
                time=None if times is None else float(times[i]),
            )
        )
        predictions.append(tracker.last_prediction)
    n_tracks = tracker._next_id
    n_frames = len(frames)
    centres = np.zeros((n_frames, n_tracks, 3))
    half = np.zeros((n_frames, n_tracks, 3))
    valid = np.zeros((n_frames, n_tracks), dtype=bool)
    names: list[Counter[str]] = [Counter() for _ in range(n_tracks)]
    for fi, (seg, rep) in enumerate(zip(frames, reports, strict=True)):
        ob = seg.objects
        centres[fi, rep.ids] = (ob.box_min + ob.box_max) / 2
        half[fi, rep.ids] = (ob.box_max - ob.box_min) / 2
        valid[fi, rep.ids] = True
        for tid, name in zip(rep.ids, ob.names, strict=True):
            names[tid][name] += 1
    predicted = np.full((n_frames, n_tracks, 3), np.nan)
    carried = np.zeros((n_frames, n_tracks), dtype=bool)
    for fi, (ids, pred, carry) in enumerate(predictions):
        predicted[fi, ids], carried[fi, ids] = pred, carry
    inferred = np.zeros((n_frames, n_tracks), dtype=bool)
    for tid, a, b in zip(*_carried_gaps(valid, carried), strict=True):
        # the object went with the hand until it came closest to where it was found again
        # (frame b), and stayed there: a hand that put it down and withdrew left it behind
        path = predicted[a:b, tid]
        arrive = int(np.argmin(np.linalg.norm(path - centres[b, tid], axis=1)))
        centres[a : a + arrive + 1, tid] = path[: arrive + 1]
        centres[a + arrive + 1 : b, tid] = centres[b, tid]
        half[a : a + arrive + 1, tid] = half[a - 1, tid]
        half[a + arrive + 1 : b, tid] = half[b, tid]
        inferred[a:b, tid] = True
    valid |= inferred
    return TrackArrays(
        np.arange(n_tracks, dtype=np.int64),
        tuple(c.most_common(1)[0][0] if c else "object" for c in names),
        centres,
        half,
        valid,
        tuple(reports),
        inferred,
    )


def _carried_gaps(valid: np.ndarray, carried: np.ndarray):
    """The gaps of the tracks — unseen frames ``[begin, end)`` between two detections — in
    which the track was carried throughout: ``(track, begin, end)`` arrays."""
    n = valid.shape[0]
    gaps = maximal_intervals(~valid)
    inner = (gaps.begin > 0) & (gaps.end < n)
    carried_so_far = np.zeros((n + 1, valid.shape[1]), dtype=np.int64)
    np.cumsum(carried, axis=0, out=carried_so_far[1:])
    n_carried = carried_so_far[gaps.end, gaps.series] - carried_so_far[gaps.begin, gaps.series]
    keep = inner & (n_carried == gaps.end - gaps.begin)
    return gaps.series[keep], gaps.begin[keep], gaps.end[keep]
