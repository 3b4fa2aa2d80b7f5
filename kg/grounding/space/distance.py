"""Distances between axis-aligned boxes and points over time, and contact with a tolerance.

Entities are axis-aligned boxes given by centre and half-extent (a point is a box of half-extent
zero), as arrays over time. The *gap* between two boxes is the Euclidean distance between their
closest points (0 when they overlap). Contact holds when the gap is at most a named tolerance,
because sensed objects never touch exactly (Kinect joint noise is of the order of 1-2 cm).

Masked (missing or untracked) samples give NaN gaps and "unknown" contact, never a relation.
"""

from __future__ import annotations

import numpy as np

#: Default contact tolerance (m): the gap below which two sensed entities are taken to touch.
DEFAULT_CONTACT_TOLERANCE_M = 0.02


def box_gap(
    centres: np.ndarray,
    half_sizes: np.ndarray,
    valid: np.ndarray,
    pairs: np.ndarray,
) -> np.ndarray:
    """Gap (m) between the boxes of each pair at each frame.

    Parameters
    ----------
    centres, half_sizes : (n_frames, n_entities, 3) float
    valid : (n_frames, n_entities) bool — False where a sample is missing
    pairs : (n_pairs, 2) int — entity indices (subject, object), chosen by the caller

    Returns
    -------
    (n_frames, n_pairs) float, NaN where either sample is invalid.
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    a, b = pairs[:, 0], pairs[:, 1]
    separation = np.abs(centres[:, a] - centres[:, b]) - half_sizes[:, a] - half_sizes[:, b]
    gap = np.sqrt(np.sum(np.square(np.maximum(separation, 0.0)), axis=-1))
    gap[~(valid[:, a] & valid[:, b])] = np.nan
    return gap


def contact(gap: np.ndarray, *, tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M) -> np.ndarray:
    """Contact per pair and frame as int8: 1 = contact, 0 = no contact, -1 = unknown (masked).

    Contact (the mereotopological C of Randell, Cui & Cohn 1992, relaxed by a tolerance for
    sensed data) holds when the gap between the two entities is at most ``tolerance_m``.
    """
    if tolerance_m < 0:
        raise ValueError(f"tolerance_m must be >= 0, got {tolerance_m}")
    out = (gap <= tolerance_m).astype(np.int8)
    out[np.isnan(gap)] = -1
    return out
