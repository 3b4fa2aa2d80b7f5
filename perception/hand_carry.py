"""Object motion between two point clouds, from the hand that carried it (issue #5).

Clouds come at 1–10 Hz, skeletons at 30 Hz. An object found at ``a`` in one cloud and at ``b``
in the next was moved in between, and a pick-up or put-down lasts about half a second, so
joining ``a`` and ``b`` by a straight line (:mod:`perception.resample`) loses the lift and the
contact that grounding recognises interactions from. When a tracked hand explains the move, the
object's path between the two clouds is taken from that hand, at the skeleton rate:

- the hand ``h`` explains the move if its closest approach to ``a`` (frame ``g``, the grasp) and
  its closest approach to ``b`` at or after ``g`` (frame ``r``, the release) are both within
  ``carry_distance_m``; of several such hands, the one with the smaller sum of the two
  distances;
- the object rests at ``a`` until ``g``, moves with the hand from ``g`` to ``r`` (hand position
  plus an offset blended linearly from ``a − h(g)`` to ``b − h(r)``, so the path starts at ``a``
  and ends at ``b``), and rests at ``b`` after ``r``;
- a move shorter than ``min_move_m`` is the object staying put (detection noise); two clouds
  more than ``max_gap_s`` apart are not bridged. A move no hand explains keeps the straight
  line.

Object permanence in the sense of the tracker's hidden-carry fill (``tabletop.tracking``): these
positions are *inferred*, not sensed — grounded like the others, never written as observations
(the caller marks every frame away from a detection as inferred).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CarryParams", "follow_carrying_hands"]


@dataclass(frozen=True)
class CarryParams:
    """carry_distance_m: a hand this close (m) to where the object was grasped and put down
    explains the move; min_move_m: shorter moves are noise (m); max_gap_s: clouds further apart
    (s) are not bridged."""

    carry_distance_m: float = 0.15
    min_move_m: float = 0.03
    max_gap_s: float = 5.0


def follow_carrying_hands(
    cloud_times: np.ndarray,
    cloud_values: np.ndarray,
    sensed: np.ndarray,
    frame_times: np.ndarray,
    values: np.ndarray,
    ok: np.ndarray,
    hands: np.ndarray,
    params: CarryParams = CarryParams(),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rebuild each track between consecutive sensed clouds from its carrying hand.

    cloud_times : (C,) s, increasing; cloud_values : (C, T, k) — box centre (the first 3) and
    further per-track values such as half-sizes; sensed : (C, T) bool — the track was detected
    in the cloud (not inferred); frame_times : (F,) s; values : (F, T, k) and ok : (F, T) — the
    tracks resampled onto the frames; hands : (F, H, 3), NaN where a hand is not tracked.

    Returns ``(values, ok, carried)``: copies with the rebuilt stretches (``ok`` set there; the
    values after the centre are those of the cloud before the release, then of the one after)
    and ``carried`` (F, T) — the frames where the object moved with a hand.
    """
    values, ok = values.copy(), ok.copy()
    carried = np.zeros(ok.shape, dtype=bool)
    if not hands.shape[1]:
        return values, ok, carried
    hands = np.where(np.isfinite(hands).all(axis=2, keepdims=True), hands, np.inf)
    for track in range(sensed.shape[1]):
        seen = np.flatnonzero(sensed[:, track])
        for s0, s1 in zip(seen[:-1].tolist(), seen[1:].tolist(), strict=True):
            t0, t1 = cloud_times[s0], cloud_times[s1]
            a, b = cloud_values[s0, track], cloud_values[s1, track]
            if t1 - t0 > params.max_gap_s or np.linalg.norm(b[:3] - a[:3]) < params.min_move_m:
                continue
            # the frames strictly between the two clouds
            lo = int(np.searchsorted(frame_times, t0, side="right"))
            hi = int(np.searchsorted(frame_times, t1, side="left"))
            found = _carrier(hands[lo:hi], a[:3], b[:3], params.carry_distance_m)
            if found is None:
                continue
            h, g, r = found
            path = _bridged(hands[lo:hi, h])
            w = np.linspace(0.0, 1.0, r - g + 1)[:, None]
            offset = (1 - w) * (a[:3] - path[g]) + w * (b[:3] - path[r])
            # a's values until the release, b's after; the centre rests, follows, rests
            stretch = np.where(np.arange(hi - lo)[:, None] <= r, a, b)
            stretch[:g, :3] = a[:3]
            stretch[g : r + 1, :3] = path[g : r + 1] + offset
            values[lo:hi, track] = stretch
            ok[lo:hi, track] = True
            carried[lo + g : lo + r + 1, track] = True
    return values, ok, carried


def _carrier(hands: np.ndarray, a: np.ndarray, b: np.ndarray, limit: float):
    """(hand, grasp frame, release frame) of the hand that explains a move a → b, or None."""
    if len(hands) < 2:
        return None
    d_a = np.linalg.norm(hands - a, axis=2)  # (frames, hands); inf where untracked
    d_b = np.linalg.norm(hands - b, axis=2)
    g = d_a.argmin(axis=0)
    cols = np.arange(hands.shape[1])
    # closest approach to b at or after the grasp: mask the frames before it
    after = np.where(np.arange(len(hands))[:, None] >= g[None], d_b, np.inf)
    r = after.argmin(axis=0)
    score = d_a[g, cols] + after[r, cols]
    fits = (d_a[g, cols] <= limit) & (after[r, cols] <= limit) & (r > g)
    if not fits.any():
        return None
    h = int(np.flatnonzero(fits)[np.argmin(score[fits])])
    return h, int(g[h]), int(r[h])


def _bridged(path: np.ndarray) -> np.ndarray:
    """A hand's path (frames, 3) with the frames where it was not tracked (inf) filled by linear
    interpolation between the tracked ones (held at the ends)."""
    seen = np.isfinite(path).all(axis=1)
    if seen.all():
        return path
    frames = np.arange(len(path))
    return np.stack([np.interp(frames, frames[seen], path[seen, c]) for c in range(3)], axis=1)
