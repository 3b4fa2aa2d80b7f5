"""Motion relations over space-time histories (Suchan & Bhatt; Hazarika & Cohn 2002).

Every relation is computed from the space-time histories of its arguments over a **centred
window** of ``smoothing_frames`` samples (odd, >= 3; truncated at the ends of the stream) at
``frame_rate_hz``. Rates of change (velocity, the rate of a distance, of an extent, of an angle)
are the least-squares slope of the samples in the window; positions are the window mean. This
smoothing and the named thresholds keep sensor jitter from flickering: with the defaults (15
frames = 0.5 s at 30 Hz, 0.05 m/s) a stationary point with 5 mm Gaussian noise is stationary at
well over 99 % of frames. Everything is vectorised over time with cumulative sums; the
smoothing, velocity, speed and angular rate are the functions of
:mod:`kg.grounding.space.kinematics` (re-exported here), the gap is
:func:`kg.grounding.space.kinematics.gap`.

Parameters: every threshold named below, the window and the frame rate are the fields of one
:class:`Params` (each default written once, as a ``DEFAULT_*`` constant), which every relation
takes as ``params=``; the data's own conventions (``vertical_axis``, ``y_axis_down``) are
keywords of the relations they concern. A :class:`MotionContext` (``context=``) shares the
velocities, speeds and gaps between the relations of one entity set.

>>> import numpy as np
>>> from kg.grounding.geometry import Points
>>> from kg.grounding.space import motion
>>> t = np.arange(30) / 30.0
>>> points = Points(np.outer(t, [0.08, 0, 0])[:, None], np.ones((30, 1), bool))  # 8 cm/s
>>> motion.moving(points)[15].tolist()  # faster than the default 0.05 m/s
[1]
>>> motion.moving(points, params=motion.Params(moving_speed_m_s=0.1))[15].tolist()
[0]

The relations live in one module per kind: :mod:`~kg.grounding.space.motion.translation`,
:mod:`~kg.grounding.space.motion.shape`, :mod:`~kg.grounding.space.motion.passing`,
:mod:`~kg.grounding.space.motion.contact`, :mod:`~kg.grounding.space.motion.rotation`,
:mod:`~kg.grounding.space.motion.path`, :mod:`~kg.grounding.space.motion.region`; the shared
parameters and context are :mod:`~kg.grounding.space.motion.context`, the series wrappers
:mod:`~kg.grounding.space.motion.series`. This package re-exports their public names.

Output of every relation: ``(n_frames, n_entities)`` (unary), ``(n_frames, n_pairs)`` or
``(n_frames, n_triples)`` int8, 1 = holds, 0 = does not, ``UNKNOWN`` (-1) where a window the
relation needs holds a masked sample. :func:`movement` returns the codes of the JEPD
``qs:MovementFluent`` (``vocabulary.movement()``). :func:`relate_series` (keyed by the
relation's IRI, :data:`RELATIONS`) and :func:`movement_series` give the same codes as a
:class:`~kg.grounding.series.RelationSeries`.

Definitions (``ontology/qs.ttl``; s = subject, o = object, r = reference/observer):

- ``qs:Moving`` / ``qs:Stationary``: the position of s changes by more than the sensing
  tolerance: its smoothed speed exceeds ``moving_speed_m_s`` / does not.
- ``qs:Approaching`` / ``qs:Receding``: s moves towards / away from o: the distance between
  them (the gap between their extents, :func:`kg.grounding.space.kinematics.gap`) decreases /
  increases faster than ``approach_speed_m_s`` while s is moving.
- ``qs:MovingInParallel``: s and o both move, their velocities within ``parallel_angle_rad`` of
  each other, while their distance changes by no more than ``approach_speed_m_s``.
- ``qs:GrowingVertically`` / ``qs:ShrinkingVertically``: the vertical extent of s's box (axis
  ``vertical_axis``, default the last: z in 3D, image y in 2D) increases / decreases faster than
  ``growth_rate_m_s``. ``qs:GrowingHorizontally`` / ``qs:ShrinkingHorizontally``: the same for
  the horizontal extent (the Euclidean norm of the extents on the other axes: the width in 2D,
  the diagonal of the footprint in 3D).
- ``qs:PassingInFront`` / ``qs:PassingBehind`` (triples s, o, r): as seen from the observer r
  (in the ground plane x, y), the moving subject crosses the line of sight from r to o within the
  window — its side of the directed line r→o changes — at a point between r and o (in front: it
  occludes o) / beyond o (behind: o occludes it).
- ``qs:Splitting`` / ``qs:Merging``: s and o are in contact (gap <= ``contact_tolerance_m``) at
  the start of the window and not at its end / not at the start and in contact at the end, while
  at least one of them moves.
- ``qs:RotatingLeft`` / ``qs:RotatingRight``: the heading (yaw, counter-clockwise seen from
  above) of an oriented point increases / decreases faster than ``angular_speed_rad_s``.
- ``qs:RotatingUp`` / ``qs:RotatingDown``: the pitch increases (front rising) / decreases faster
  than ``angular_speed_rad_s``.
- ``qs:RotatingClockwise`` / ``qs:RotatingCounterClockwise``: the in-plane angle of s, as seen by
  the observer (the image plane), turns clockwise / counter-clockwise faster than
  ``angular_speed_rad_s``. The angle is counter-clockwise as seen by the observer unless
  ``y_axis_down`` (pixel coordinates, where an increasing ``atan2(dy, dx)`` looks clockwise).
- ``qs:MovingCurved``: s moves and its direction of motion keeps turning the same way: from the
  velocity half a window before to the velocity now, and from now to half a window later, the
  direction turns by more than ``turn_rate_rad_s`` (per second) about the same sense of rotation.
- ``qs:MovingCyclic``: s moves along a path that repeatedly returns close to earlier positions:
  over a centred window of ``cycle_frames`` the path length is at least 2π·``min_cycles`` times
  the radius of gyration of the positions in that window (a circle traversed n times gives n, a
  back-and-forth stroke about 0.9 per stroke, a straight path 0.55). The smoothed speed
  under-reads fast strokes (by about 20 % at 1 Hz with the default window): lower
  ``smoothing_frames`` for faster cycles.
- ``qs:MovingInto`` / ``qs:MovingOutOf`` (point s, box region o): the moving point is outside
  the (closed) box at the start of the window and inside it at its end / inside at the start and
  outside at the end.
- ``qs:Attached``: s and o both move, their relative position (of centres) stays within
  ``attached_tolerance_m`` (root-mean-square deviation over the window) and — for entities with
  extent (Boxes, Balls) — they are in contact (smoothed gap <= ``contact_tolerance_m``).

References: J. Suchan & M. Bhatt, "Commonsense scene semantics for cognitive robotics: towards
grounding embodied visuo-locomotive interactions" (ICCV workshops 2017); S. M. Hazarika &
A. G. Cohn, "Abducing qualitative spatio-temporal histories from partial observations"
(KR 2002).
"""

from kg.grounding.space.distance import DEFAULT_CONTACT_TOLERANCE_M
from kg.grounding.space.kinematics import (
    DEFAULT_FRAME_RATE_HZ,
    DEFAULT_SMOOTHING_FRAMES,
    angular_rate,
    centres,
    rate_of_change,
    smooth,
    speed,
    velocity,
)
from kg.grounding.space.motion.contact import attached, merging, splitting
from kg.grounding.space.motion.context import (
    DEFAULT_ANGULAR_SPEED_RAD_S,
    DEFAULT_APPROACH_SPEED_M_S,
    DEFAULT_ATTACHED_TOLERANCE_M,
    DEFAULT_CYCLE_FRAMES,
    DEFAULT_GROWTH_RATE_M_S,
    DEFAULT_MIN_CYCLES,
    DEFAULT_MOVING_SPEED_M_S,
    DEFAULT_PARALLEL_ANGLE_RAD,
    DEFAULT_PARAMS,
    DEFAULT_TURN_RATE_RAD_S,
    MotionContext,
    Params,
)
from kg.grounding.space.motion.passing import passing_behind, passing_in_front
from kg.grounding.space.motion.path import moving_curved, moving_cyclic
from kg.grounding.space.motion.region import moving_into, moving_out_of
from kg.grounding.space.motion.rotation import (
    rotating_clockwise,
    rotating_counter_clockwise,
    rotating_down,
    rotating_left,
    rotating_right,
    rotating_up,
)
from kg.grounding.space.motion.series import (
    RELATION_IRIS,
    RELATIONS,
    movement_series,
    relate_series,
)
from kg.grounding.space.motion.shape import (
    growing_horizontally,
    growing_vertically,
    shrinking_horizontally,
    shrinking_vertically,
)
from kg.grounding.space.motion.translation import (
    MOVING,
    STATIONARY,
    approaching,
    movement,
    moving,
    moving_in_parallel,
    receding,
    stationary,
)

__all__ = [
    "DEFAULT_ANGULAR_SPEED_RAD_S",
    "DEFAULT_APPROACH_SPEED_M_S",
    "DEFAULT_ATTACHED_TOLERANCE_M",
    "DEFAULT_CONTACT_TOLERANCE_M",
    "DEFAULT_CYCLE_FRAMES",
    "DEFAULT_FRAME_RATE_HZ",
    "DEFAULT_GROWTH_RATE_M_S",
    "DEFAULT_MIN_CYCLES",
    "DEFAULT_MOVING_SPEED_M_S",
    "DEFAULT_PARALLEL_ANGLE_RAD",
    "DEFAULT_PARAMS",
    "DEFAULT_SMOOTHING_FRAMES",
    "DEFAULT_TURN_RATE_RAD_S",
    "MOVING",
    "RELATIONS",
    "RELATION_IRIS",
    "STATIONARY",
    "MotionContext",
    "Params",
    "angular_rate",
    "approaching",
    "attached",
    "centres",
    "growing_horizontally",
    "growing_vertically",
    "merging",
    "movement",
    "movement_series",
    "moving",
    "moving_curved",
    "moving_cyclic",
    "moving_in_parallel",
    "moving_into",
    "moving_out_of",
    "passing_behind",
    "passing_in_front",
    "rate_of_change",
    "receding",
    "relate_series",
    "rotating_clockwise",
    "rotating_counter_clockwise",
    "rotating_down",
    "rotating_left",
    "rotating_right",
    "rotating_up",
    "shrinking_horizontally",
    "shrinking_vertically",
    "smooth",
    "speed",
    "splitting",
    "stationary",
    "velocity",
]
