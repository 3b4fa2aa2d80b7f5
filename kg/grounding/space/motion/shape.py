"""Shape change: growing / shrinking, vertically and horizontally, of boxes. Definitions:
:mod:`kg.grounding.space.motion`."""

from __future__ import annotations

import numpy as np

from kg.grounding.geometry import Boxes
from kg.grounding.space.kinematics import rate_of_change
from kg.grounding.space.motion.context import DEFAULT_PARAMS, Params, tri_codes

__all__ = [
    "growing_horizontally",
    "growing_vertically",
    "shrinking_horizontally",
    "shrinking_vertically",
]


def _extent_rate(
    boxes: Boxes, vertical: bool, vertical_axis: int | None, params: Params
) -> np.ndarray:
    if not isinstance(boxes, Boxes):
        raise TypeError(f"growing/shrinking need Boxes, got {type(boxes).__name__}")
    dim = boxes.dim
    axis = dim - 1 if vertical_axis is None else int(vertical_axis)
    if not 0 <= axis < dim:
        raise ValueError(f"vertical_axis must be in 0 … {dim - 1}, got {vertical_axis}")
    ext = boxes.hi - boxes.lo
    if vertical:
        size = ext[..., axis]
    else:
        others = [k for k in range(dim) if k != axis]
        size = np.sqrt(np.sum(ext[..., others] ** 2, axis=-1))
    return rate_of_change(
        size,
        boxes.valid,
        smoothing_frames=params.smoothing_frames,
        frame_rate_hz=params.frame_rate_hz,
    )


def _growth(
    boxes: Boxes, vertical: bool, sign: float, vertical_axis: int | None, params: Params
) -> np.ndarray:
    rate = _extent_rate(boxes, vertical, vertical_axis, params)
    return tri_codes(sign * rate > params.growth_rate_m_s, rate)


def growing_vertically(
    boxes: Boxes, *, vertical_axis: int | None = None, params: Params = DEFAULT_PARAMS
) -> np.ndarray:
    """``qs:GrowingVertically``: the vertical extent (axis ``vertical_axis``, default the last:
    z in 3D, image y in 2D) increases faster than ``params.growth_rate_m_s``.
    Returns (n_frames, n_entities) int8.

    >>> import numpy as np
    >>> from kg.grounding.geometry import Boxes
    >>> t = np.arange(30) / 30.0
    >>> hi = np.stack([np.ones(30), np.ones(30), 1 + 0.2 * t], axis=1)[:, None]  # 0.2 m/s up
    >>> box = Boxes(np.zeros((30, 1, 3)), hi, np.ones((30, 1), bool))
    >>> growing_vertically(box)[15].tolist(), growing_horizontally(box)[15].tolist()
    ([1], [0])
    """
    return _growth(boxes, True, 1.0, vertical_axis, params)


def shrinking_vertically(
    boxes: Boxes, *, vertical_axis: int | None = None, params: Params = DEFAULT_PARAMS
) -> np.ndarray:
    """``qs:ShrinkingVertically``: the vertical extent decreases faster than
    ``params.growth_rate_m_s``. Returns (n_frames, n_entities) int8."""
    return _growth(boxes, True, -1.0, vertical_axis, params)


def growing_horizontally(
    boxes: Boxes, *, vertical_axis: int | None = None, params: Params = DEFAULT_PARAMS
) -> np.ndarray:
    """``qs:GrowingHorizontally``: the horizontal extent (norm of the extents on the axes other
    than ``vertical_axis``) increases faster than ``params.growth_rate_m_s``.
    (n_frames, n_entities) int8."""
    return _growth(boxes, False, 1.0, vertical_axis, params)


def shrinking_horizontally(
    boxes: Boxes, *, vertical_axis: int | None = None, params: Params = DEFAULT_PARAMS
) -> np.ndarray:
    """``qs:ShrinkingHorizontally``: the horizontal extent decreases faster than
    ``params.growth_rate_m_s``. (n_frames, n_entities) int8."""
    return _growth(boxes, False, -1.0, vertical_axis, params)
