"""Contact with a named tolerance, from the gap between entities over time.

The *gap* is :func:`kg.grounding.space.kinematics.gap` (defined there, for any mix of points,
boxes and balls). Contact holds when the gap is at most a named tolerance, because sensed objects
never touch exactly (Kinect joint noise is of the order of 1-2 cm).

Masked (missing or untracked) samples have NaN gaps and give "unknown" contact, never a relation.

>>> import numpy as np
>>> contact(np.array([[0.0, 0.02, 0.5, np.nan]])).tolist()
[[1, 1, 0, -1]]
"""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_CONTACT_TOLERANCE_M", "contact"]

#: Default contact tolerance (m): the gap below which two sensed entities are taken to touch.
DEFAULT_CONTACT_TOLERANCE_M = 0.02


def contact(gap: np.ndarray, *, tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M) -> np.ndarray:
    """Contact per pair and frame as int8: 1 = contact, 0 = no contact, -1 = unknown (masked).

    Contact (the mereotopological C of Randell, Cui & Cohn 1992, relaxed by a tolerance for
    sensed data) holds when the gap between the two entities (NaN where masked, as
    :func:`kg.grounding.space.kinematics.gap` gives it) is at most ``tolerance_m``.
    """
    if tolerance_m < 0:
        raise ValueError(f"tolerance_m must be >= 0, got {tolerance_m}")
    out = (gap <= tolerance_m).astype(np.int8)
    out[np.isnan(gap)] = -1
    return out
