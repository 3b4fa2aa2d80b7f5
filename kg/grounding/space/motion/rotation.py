"""Rotation: left / right (heading), up / down (pitch), clockwise / counter-clockwise (an
in-plane angle as seen by the observer). Definitions: :mod:`kg.grounding.space.motion`."""

from __future__ import annotations

import numpy as np

from kg.grounding.geometry import OrientedPoints
from kg.grounding.space.kinematics import angular_rate
from kg.grounding.space.motion.context import DEFAULT_PARAMS, Params, tri_codes

__all__ = [
    "rotating_clockwise",
    "rotating_counter_clockwise",
    "rotating_down",
    "rotating_left",
    "rotating_right",
    "rotating_up",
]


def _rotation(angle: np.ndarray, valid: np.ndarray, sign: float, params: Params) -> np.ndarray:
    rate = angular_rate(
        angle,
        valid,
        smoothing_frames=params.smoothing_frames,
        frame_rate_hz=params.frame_rate_hz,
    )
    return tri_codes(sign * rate > params.angular_speed_rad_s, rate)


def rotating_left(points: OrientedPoints, *, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """``qs:RotatingLeft``: the heading (yaw, counter-clockwise seen from above) increases faster
    than ``params.angular_speed_rad_s``. (n_frames, n_entities) int8.

    >>> import numpy as np
    >>> from kg.grounding.geometry import OrientedPoints
    >>> heading = np.stack([np.arange(30) / 30.0, np.zeros(30)], axis=1)  # 1 rad/s and still
    >>> turning = OrientedPoints(np.zeros((30, 2, 2)), heading, np.ones((30, 2), bool))
    >>> rotating_left(turning)[15].tolist(), rotating_right(turning)[15].tolist()
    ([1, 0], [0, 0])
    """
    return _rotation(points.heading, points.valid, 1.0, params)


def rotating_right(points: OrientedPoints, *, params: Params = DEFAULT_PARAMS) -> np.ndarray:
    """``qs:RotatingRight``: the heading decreases (clockwise seen from above) faster than
    ``params.angular_speed_rad_s``. (n_frames, n_entities) int8."""
    return _rotation(points.heading, points.valid, -1.0, params)


def rotating_up(
    pitch: np.ndarray, valid: np.ndarray, *, params: Params = DEFAULT_PARAMS
) -> np.ndarray:
    """``qs:RotatingUp``: the pitch ``(n_frames, n)`` (rad, positive = front up) increases faster
    than ``params.angular_speed_rad_s``. (n_frames, n) int8."""
    return _rotation(pitch, valid, 1.0, params)


def rotating_down(
    pitch: np.ndarray, valid: np.ndarray, *, params: Params = DEFAULT_PARAMS
) -> np.ndarray:
    """``qs:RotatingDown``: the pitch decreases faster than ``params.angular_speed_rad_s``.
    (n_frames, n) int8."""
    return _rotation(pitch, valid, -1.0, params)


def rotating_clockwise(
    angle: np.ndarray,
    valid: np.ndarray,
    *,
    y_axis_down: bool = False,
    params: Params = DEFAULT_PARAMS,
) -> np.ndarray:
    """``qs:RotatingClockwise``: the in-plane angle ``(n_frames, n)`` (rad) of the subject turns
    clockwise as seen by the observer faster than ``params.angular_speed_rad_s``. The angle is
    counter-clockwise as seen by the observer, or, with ``y_axis_down``, measured in pixel
    coordinates (x right, y down), where it grows clockwise on the image. (n_frames, n) int8."""
    sign = 1.0 if y_axis_down else -1.0
    return _rotation(angle, valid, sign, params)


def rotating_counter_clockwise(
    angle: np.ndarray,
    valid: np.ndarray,
    *,
    y_axis_down: bool = False,
    params: Params = DEFAULT_PARAMS,
) -> np.ndarray:
    """``qs:RotatingCounterClockwise``: as :func:`rotating_clockwise`, the other way.
    (n_frames, n) int8."""
    sign = -1.0 if y_axis_down else 1.0
    return _rotation(angle, valid, sign, params)
