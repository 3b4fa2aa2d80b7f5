"""Motion relations over space-time histories (Suchan & Bhatt; Hazarika & Cohn 2002).

Every relation is computed from the space-time histories of its arguments over a **centred
window** of ``smoothing_frames`` samples (odd, >= 3; truncated at the ends of the stream) at
``frame_rate_hz``. Rates of change (velocity, the rate of a distance, of an extent, of an angle)
are the least-squares slope of the samples in the window; positions are the window mean. This
smoothing and the named thresholds keep sensor jitter from flickering: with the defaults (15
frames = 0.5 s at 30 Hz, 0.05 m/s) a stationary point with 5 mm Gaussian noise is stationary at
well over 99 % of frames. Everything is vectorised over time with cumulative sums; the
smoothing, velocity, speed and angular rate are the functions of
:mod:`kg.grounding.space.kinematics`
(re-exported here), the gap is :func:`kg.grounding.space.kinematics.gap`.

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
them
  (the gap between their extents, :func:`kg.grounding.space.qdc.gap`) decreases / increases faster
  than
  ``approach_speed_m_s`` while s is moving.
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
- ``qs:Splitting`` / ``qs:Merging``: s and o are in contact (gap <= ``contact_tolerance_m``) at the
  start of the window and not at its end / not at the start and in contact at the end, while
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
- ``qs:MovingInto`` / ``qs:MovingOutOf`` (point s, box region o): the moving point is outside the
  (closed) box at the start of the window and inside it at its end / inside at the start and
  outside at the end.
- ``qs:Attached``: s and o both move, their relative position (of centres) stays within
  ``attached_tolerance_m`` (root-mean-square deviation over the window) and — for entities with
  extent (Boxes, Balls) — they are in contact (smoothed gap <= ``contact_tolerance_m``).

References: J. Suchan & M. Bhatt, "Commonsense scene semantics for cognitive robotics: towards
grounding embodied visuo-locomotive interactions" (ICCV workshops 2017); S. M. Hazarika &
A. G. Cohn, "Abducing qualitative spatio-temporal histories from partial observations"
(KR 2002).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np

from kg.base.vocab import QS
from kg.grounding.geometry import (
    Balls,
    Boxes,
    GeometryError,
    OrientedPoints,
    Points,
    check_index,
    check_same_frames,
    gather,
    nan_count,
)
from kg.grounding.series import RelationSeries
from kg.grounding.space.distance import DEFAULT_CONTACT_TOLERANCE_M as _DEFAULT_CONTACT_TOLERANCE_M
from kg.grounding.space.kinematics import (
    DEFAULT_FRAME_RATE_HZ,
    DEFAULT_SMOOTHING_FRAMES,
    _bshape,
    _masked_block,
    _masked_rows,
    _window,
    _window_blocks,
    angular_rate,
    centres,
    check_rate,
    check_window,
    gap,
    rate_of_change,
    smooth,
    speed,
    velocity,
)
from kg.grounding.vocabulary import UNKNOWN
from kg.grounding.vocabulary import movement as _movement_calculus

_MOVEMENT = _movement_calculus()
MOVING = _MOVEMENT.code("moving")
STATIONARY = _MOVEMENT.code("stationary")

#: Default speed (m/s) above which an entity is moving.
DEFAULT_MOVING_SPEED_M_S = 0.05
#: Default rate of distance change (m/s) for approaching / receding.
DEFAULT_APPROACH_SPEED_M_S = 0.05
#: Default angle (rad) within which two velocities are parallel (15°).
DEFAULT_PARALLEL_ANGLE_RAD = np.pi / 12
#: Default rate of change of an extent (m/s) for growing / shrinking.
DEFAULT_GROWTH_RATE_M_S = 0.05
#: Default angular speed (rad/s) for the rotations.
DEFAULT_ANGULAR_SPEED_RAD_S = 0.2
#: Default turning rate (rad/s) of the direction of motion for moving curved.
DEFAULT_TURN_RATE_RAD_S = 0.5
#: Default window (frames) for moving cyclic: 2 s at 30 Hz.
DEFAULT_CYCLE_FRAMES = 61
#: Default number of cycles in the window for moving cyclic.
DEFAULT_MIN_CYCLES = 1.0
#: Default contact tolerance (m) for splitting, merging and attached (the one of RCC contact).
DEFAULT_CONTACT_TOLERANCE_M = _DEFAULT_CONTACT_TOLERANCE_M
#: Default tolerance (m) on the relative position for attached (rms over the window).
DEFAULT_ATTACHED_TOLERANCE_M = 0.03

Entities = Points | Boxes | Balls


# --------------------------------------------------------------------------------------------
# validation and small helpers


def _nonneg(name: str, value: float) -> float:
    value = float(value)
    if not value >= 0:
        raise ValueError(f"{name} must be >= 0, got {value}")
    return value


def _check_entities(e, name: str = "e") -> None:
    if not isinstance(e, (Points, Boxes, Balls)):
        raise TypeError(f"{name} must be Points, Boxes or Balls, got {type(e).__name__}")


def _index(name: str, idx: np.ndarray, width: int, sizes: tuple[int, ...]) -> list[np.ndarray]:
    return check_index(idx, sizes, name)


def _tri(holds: np.ndarray, *unknown_from: np.ndarray) -> np.ndarray:
    out = holds.astype(np.int8)
    for u in unknown_from:
        out[np.isnan(u) if u.dtype.kind == "f" else u] = UNKNOWN
    return out


def _shift(x: np.ndarray, k: int) -> np.ndarray:
    """``x[clip(t + k)]`` along the time axis."""
    idx = np.clip(np.arange(x.shape[0]) + k, 0, x.shape[0] - 1)
    return x[idx]


#: Frames per block in the frame-chunked relations (passing, curved): the temporaries of a
#: block stay in cache instead of being whole-recording arrays.
_FRAME_BLOCK = 512


def _dot(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``einsum("...d,...d->...", p, q)`` for D = 2 or 3, bit-identical: numpy's einsum adds
    the 3D products as ``(p0 q0 + p2 q2) + p1 q1``."""
    out = p[..., 0] * q[..., 0]
    if p.shape[-1] == 3:
        out += p[..., 2] * q[..., 2]
    out += p[..., 1] * q[..., 1]
    return out


def _dot_list(p: list, q: list) -> np.ndarray:
    """:func:`_dot` of vectors given as lists of component arrays (same order of additions)."""
    out = p[0] * q[0]
    if len(p) == 3:
        out += p[2] * q[2]
    if len(p) >= 2:
        out += p[1] * q[1]
    return out


class MotionContext:
    """The quantities the motion relations share, computed once per entity set and reused.

    Every motion relation recomputes the smoothed velocity and speed of its entities and, for
    pairs, the gap, its rate of change and its smoothed value. A context computes each of them
    once, on first use, and every relation given ``context=`` takes them from it; the codes are
    bit-identical to those computed without a context.

    Parameters
    ----------
    e : Points, Boxes or Balls
        The entity set the relations will be called with (``context.entities is e`` is checked).
    pairs : (n_pairs, 2) int, optional
        Pairs whose gap quantities to compute together (those of every relation that will use
        the context); pairs asked for later are added then (the pair quantities are then
        recomputed for the enlarged set).
    smoothing_frames, frame_rate_hz
        The window and frame rate of every relation that uses the context (checked).

    Example
    -------
    >>> ctx = MotionContext(boxes, pairs=hand_object_pairs)  # doctest: +SKIP
    >>> approaching(boxes, hand_object_pairs, context=ctx)  # doctest: +SKIP
    """

    def __init__(
        self,
        e: Entities,
        *,
        pairs: np.ndarray | None = None,
        smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
        frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    ) -> None:
        _check_entities(e)
        self.entities = e
        self.smoothing_frames = check_window("smoothing_frames", smoothing_frames)
        self.frame_rate_hz = check_rate(frame_rate_hz)
        self._cache: dict[str, np.ndarray] = {}
        self._pair_cache: dict[str, np.ndarray] = {}
        self._column: dict[tuple[int, int], int] = {}
        #: passing in front / behind computed in one pass: the one not yet asked for
        self._passing: dict[tuple, np.ndarray] = {}
        # Gap (a, b) and (b, a) are bit-identical but for balls (radii subtracted in order)
        self._symmetric = not isinstance(e, Balls)
        if pairs is not None:
            self._columns(pairs)

    # --- per entity -------------------------------------------------------------------------

    def _check(self, e, w: int, fps: float) -> None:
        if e is not self.entities:
            raise ValueError("context: built for another entity set (context.entities is not e)")
        if w != self.smoothing_frames or fps != self.frame_rate_hz:
            raise ValueError(
                f"context: built for smoothing_frames={self.smoothing_frames}, frame_rate_hz="
                f"{self.frame_rate_hz}, called with {w}, {fps}"
            )

    @property
    def velocity(self) -> np.ndarray:
        """:func:`kg.grounding.space.kinematics.velocity` of the entities, (n_frames, n, D)."""
        if "velocity" not in self._cache:
            # as kinematics.velocity: rate_of_change of the (shared) centres
            self._cache["velocity"] = rate_of_change(
                self.centres,
                self.entities.valid,
                smoothing_frames=self.smoothing_frames,
                frame_rate_hz=self.frame_rate_hz,
            )
        return self._cache["velocity"]

    @property
    def centres(self) -> np.ndarray:
        """:func:`kg.grounding.space.kinematics.centres` of the entities, (n_frames, n, D)."""
        if "centres" not in self._cache:
            self._cache["centres"] = centres(self.entities)
        return self._cache["centres"]

    @property
    def speed(self) -> np.ndarray:
        """:func:`kg.grounding.space.kinematics.speed` of the entities, (n_frames, n)."""
        if "speed" not in self._cache:
            v = self.velocity
            self._cache["speed"] = np.sqrt(np.einsum("tnd,tnd->tn", v, v))
        return self._cache["speed"]

    @property
    def ground_position(self) -> np.ndarray:
        """Smoothed positions in the ground plane (x, y), (n_frames, n, 2)."""
        if "ground" not in self._cache:
            e = self.entities
            self._cache["ground"] = smooth(
                self.centres[..., :2], e.valid, smoothing_frames=self.smoothing_frames
            )
        return self._cache["ground"]

    # --- per pair ---------------------------------------------------------------------------

    def _columns(self, pairs: np.ndarray) -> np.ndarray:
        """Columns of ``pairs`` in the pair quantities, adding the pairs not yet there."""
        a, b = _index("pairs", pairs, 2, (self.entities.valid.shape[1],) * 2)
        if self._symmetric:
            a, b = np.minimum(a, b), np.maximum(a, b)
        keys = list(zip(a.tolist(), b.tolist(), strict=True))
        new = [k for k in dict.fromkeys(keys) if k not in self._column]
        if new:
            for k in new:
                self._column[k] = len(self._column)
            self._pair_cache.clear()
        return np.fromiter((self._column[k] for k in keys), dtype=np.intp, count=len(keys))

    def _pair_quantity(self, name: str, cols: np.ndarray) -> np.ndarray:
        return gather(self._pair_array(name), cols)

    def _pair_array(self, name: str) -> np.ndarray:
        """The whole cached pair quantity ``name`` (every registered column)."""
        if name not in self._pair_cache:
            if "gap" not in self._pair_cache:
                registry = np.array(list(self._column), dtype=np.intp).reshape(-1, 2)
                self._pair_cache["gap"] = gap(self.entities, registry)
            g = self._pair_cache["gap"]
            ok = ~np.isnan(g)
            w, fps = self.smoothing_frames, self.frame_rate_hz
            if name == "gap_rate":
                self._pair_cache[name] = rate_of_change(
                    g, ok, smoothing_frames=w, frame_rate_hz=fps
                )
            elif name == "gap_smooth":
                self._pair_cache[name] = smooth(g, ok, smoothing_frames=w)
        return self._pair_cache[name]

    def gap_rate(self, pairs: np.ndarray) -> np.ndarray:
        """Rate of change (m/s) of the gap of each pair, (n_frames, n_pairs)."""
        return self._pair_quantity("gap_rate", self._columns(pairs))

    def smoothed_gap(self, pairs: np.ndarray) -> np.ndarray:
        """The gap of each pair smoothed over the window, (n_frames, n_pairs)."""
        return self._pair_quantity("gap_smooth", self._columns(pairs))


def _context(context: MotionContext | None, e: Entities, w: int, fps: float) -> MotionContext:
    """The given context (checked against ``e``, ``w``, ``fps``) or a fresh one."""
    if context is None:
        return MotionContext(e, smoothing_frames=w, frame_rate_hz=fps)
    if not isinstance(context, MotionContext):
        raise TypeError(f"context must be a MotionContext, got {type(context).__name__}")
    context._check(e, w, fps)
    return context


# --------------------------------------------------------------------------------------------
# moving / stationary


def moving(
    e: Entities,
    *,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:Moving``: the smoothed speed exceeds ``moving_speed_m_s`` (m/s, default 0.05).

    Parameters
    ----------
    e : Points, Boxes or Balls
    moving_speed_m_s : float, default=0.05
        Speed (m/s, >= 0) above which the entity moves.
    smoothing_frames : int, default=15
        Centred window (odd, >= 3).
    frame_rate_hz : float, default=30.0
    context : MotionContext, optional
        Shared precomputation for ``e`` (see :class:`MotionContext`); same codes without.

    Returns
    -------
    (n_frames, n_entities) int8: 1 / 0 / ``UNKNOWN``.
    """
    thr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    if context is None:
        _check_entities(e)
        s = speed(e, smoothing_frames=smoothing_frames, frame_rate_hz=frame_rate_hz)
    else:
        w = check_window("smoothing_frames", smoothing_frames)
        s = _context(context, e, w, check_rate(frame_rate_hz)).speed
    return _tri(s > thr, s)


def stationary(e: Entities, **kwargs: float) -> np.ndarray:
    """``qs:Stationary``: the smoothed speed is at most ``moving_speed_m_s``; keywords as
    :func:`moving`. (n_frames, n_entities) int8."""
    m = moving(e, **kwargs)
    out = 1 - m
    out[m == UNKNOWN] = UNKNOWN
    return out


def movement(e: Entities, **kwargs: float) -> np.ndarray:
    """Codes of the JEPD ``qs:MovementFluent`` (moving / stationary, from the ontology order),
    ``UNKNOWN`` where masked; keywords as :func:`moving`. (n_frames, n_entities) int8."""
    m = moving(e, **kwargs)
    out = np.where(m == 1, MOVING, STATIONARY).astype(np.int8)
    out[m == UNKNOWN] = UNKNOWN
    return out


# --------------------------------------------------------------------------------------------
# approaching / receding / parallel


def _approach(
    e: Entities,
    pairs: np.ndarray,
    sign: float,
    approach_speed_m_s: float,
    moving_speed_m_s: float,
    w: int,
    fps: float,
    context: MotionContext | None = None,
) -> np.ndarray:
    thr = _nonneg("approach_speed_m_s", approach_speed_m_s)
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    _check_entities(e)
    a, _ = _index("pairs", pairs, 2, (e.valid.shape[1],) * 2)
    ctx = _context(context, e, w, fps)
    cols = ctx._columns(pairs)  # registers the pairs first
    rate_all, sp_all = ctx._pair_array("gap_rate"), ctx.speed
    out = np.empty((rate_all.shape[0], a.size), dtype=np.int8)
    for t0 in range(0, out.shape[0], _FRAME_BLOCK):  # blocks of frames: temporaries in cache
        f = slice(t0, t0 + _FRAME_BLOCK)
        rate, sp = gather(rate_all[f], cols), gather(sp_all[f], a)
        out[f] = _tri((sign * rate > thr) & (sp > mthr), rate, sp)
    return out


def approaching(
    e: Entities,
    pairs: np.ndarray,
    *,
    approach_speed_m_s: float = DEFAULT_APPROACH_SPEED_M_S,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:Approaching``(s, o): the gap between s and o decreases faster than
    ``approach_speed_m_s`` (m/s, default 0.05) while s moves (speed > ``moving_speed_m_s``).

    ``pairs`` (n_pairs, 2) int indexes ``e`` (subject, object). Returns (n_frames, n_pairs) int8.
    """
    return _approach(
        e,
        pairs,
        -1.0,
        approach_speed_m_s,
        moving_speed_m_s,
        check_window("smoothing_frames", smoothing_frames),
        check_rate(frame_rate_hz),
        context,
    )


def receding(
    e: Entities,
    pairs: np.ndarray,
    *,
    approach_speed_m_s: float = DEFAULT_APPROACH_SPEED_M_S,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:Receding``(s, o): the gap between s and o increases faster than
    ``approach_speed_m_s`` (m/s, default 0.05) while s moves. Returns (n_frames, n_pairs) int8.
    """
    return _approach(
        e,
        pairs,
        1.0,
        approach_speed_m_s,
        moving_speed_m_s,
        check_window("smoothing_frames", smoothing_frames),
        check_rate(frame_rate_hz),
        context,
    )


def moving_in_parallel(
    e: Entities,
    pairs: np.ndarray,
    *,
    parallel_angle_rad: float = DEFAULT_PARALLEL_ANGLE_RAD,
    approach_speed_m_s: float = DEFAULT_APPROACH_SPEED_M_S,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:MovingInParallel``(s, o): both move (speed > ``moving_speed_m_s``), the angle between
    their velocities is at most ``parallel_angle_rad`` (default π/12), and their gap changes by
    at most ``approach_speed_m_s`` (m/s). Returns (n_frames, n_pairs) int8."""
    ang = _nonneg("parallel_angle_rad", parallel_angle_rad)
    thr = _nonneg("approach_speed_m_s", approach_speed_m_s)
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    _check_entities(e)
    a, b = _index("pairs", pairs, 2, (e.valid.shape[1],) * 2)
    ctx = _context(context, e, w, fps)
    cols = ctx._columns(pairs)  # registers the pairs first
    v_all, sp_all, rate_all = ctx.velocity, ctx.speed, ctx._pair_array("gap_rate")
    out = np.empty((v_all.shape[0], a.size), dtype=np.int8)
    for t0 in range(0, out.shape[0], _FRAME_BLOCK):  # blocks of frames: temporaries in cache
        f = slice(t0, t0 + _FRAME_BLOCK)
        v, sp = v_all[f], sp_all[f]
        dot = gather(v[..., 0], a) * gather(v[..., 0], b)  # as einsum: (x x + z z) + y y
        if v.shape[-1] == 3:
            dot += gather(v[..., 2], a) * gather(v[..., 2], b)
        dot += gather(v[..., 1], a) * gather(v[..., 1], b)
        spa, spb = gather(sp, a), gather(sp, b)
        rate = gather(rate_all[f], cols)
        with np.errstate(invalid="ignore"):
            holds = (spa > mthr) & (spb > mthr) & (dot >= np.cos(ang) * spa * spb)
        holds &= np.abs(rate) <= thr
        out[f] = _tri(holds, rate, dot)
    return out


# --------------------------------------------------------------------------------------------
# growing / shrinking


def _extent_rate(
    boxes: Boxes, vertical: bool, vertical_axis: int | None, w: int, fps: float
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
    return rate_of_change(size, boxes.valid, smoothing_frames=w, frame_rate_hz=fps)


def _growth(
    boxes: Boxes,
    vertical: bool,
    sign: float,
    growth_rate_m_s: float,
    vertical_axis: int | None,
    smoothing_frames: int,
    frame_rate_hz: float,
) -> np.ndarray:
    thr = _nonneg("growth_rate_m_s", growth_rate_m_s)
    rate = _extent_rate(
        boxes,
        vertical,
        vertical_axis,
        check_window("smoothing_frames", smoothing_frames),
        check_rate(frame_rate_hz),
    )
    return _tri(sign * rate > thr, rate)


def growing_vertically(
    boxes: Boxes,
    *,
    growth_rate_m_s: float = DEFAULT_GROWTH_RATE_M_S,
    vertical_axis: int | None = None,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:GrowingVertically``: the vertical extent (axis ``vertical_axis``, default the last)
    increases faster than ``growth_rate_m_s`` (m/s, default 0.05).
    Returns (n_frames, n_entities) int8."""
    return _growth(
        boxes, True, 1.0, growth_rate_m_s, vertical_axis, smoothing_frames, frame_rate_hz
    )


def shrinking_vertically(
    boxes: Boxes,
    *,
    growth_rate_m_s: float = DEFAULT_GROWTH_RATE_M_S,
    vertical_axis: int | None = None,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:ShrinkingVertically``: the vertical extent decreases faster than
    ``growth_rate_m_s``. Returns (n_frames, n_entities) int8."""
    return _growth(
        boxes, True, -1.0, growth_rate_m_s, vertical_axis, smoothing_frames, frame_rate_hz
    )


def growing_horizontally(
    boxes: Boxes,
    *,
    growth_rate_m_s: float = DEFAULT_GROWTH_RATE_M_S,
    vertical_axis: int | None = None,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:GrowingHorizontally``: the horizontal extent (norm of the extents on the axes other
    than ``vertical_axis``) increases faster than ``growth_rate_m_s``. (n_frames, n_entities)
    int8."""
    return _growth(
        boxes, False, 1.0, growth_rate_m_s, vertical_axis, smoothing_frames, frame_rate_hz
    )


def shrinking_horizontally(
    boxes: Boxes,
    *,
    growth_rate_m_s: float = DEFAULT_GROWTH_RATE_M_S,
    vertical_axis: int | None = None,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:ShrinkingHorizontally``: the horizontal extent decreases faster than
    ``growth_rate_m_s``. (n_frames, n_entities) int8."""
    return _growth(
        boxes, False, -1.0, growth_rate_m_s, vertical_axis, smoothing_frames, frame_rate_hz
    )


# --------------------------------------------------------------------------------------------
# passing in front / behind


def _passing(
    e: Entities,
    triples: np.ndarray,
    front: bool,
    moving_speed_m_s: float,
    smoothing_frames: int,
    frame_rate_hz: float,
    context: MotionContext | None = None,
) -> np.ndarray:
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    _check_entities(e)
    s, o, r = _index("triples", triples, 3, (e.valid.shape[1],) * 3)
    shared = context is not None  # then both relations come from one pass (see below)
    ctx = _context(context, e, w, fps)
    key = ("passing", front, mthr, s.tobytes(), o.tobytes(), r.tobytes())  # the one asked for
    if shared and key in ctx._passing:
        return ctx._passing.pop(key)  # computed with the other relation, handed over once
    p = ctx.ground_position  # ground plane
    sp_all = ctx.speed
    n_frames, h = p.shape[0], w // 2
    out = np.empty((n_frames, s.size), dtype=np.int8)
    other = np.empty((n_frames, s.size), dtype=np.int8) if shared else None
    # in blocks of frames, each with the h frames either side that the shifts reach
    for t0 in range(0, n_frames, _FRAME_BLOCK):
        t1 = min(n_frames, t0 + _FRAME_BLOCK)
        f0, f1 = max(0, t0 - h), min(n_frames, t1 + h)
        pb = p[f0:f1]
        px, py = pb[..., 0], pb[..., 1]
        rx, ry = gather(px, r), gather(py, r)
        ux, uy = gather(px, o) - rx, gather(py, o) - ry  # line of sight
        vx, vy = gather(px, s) - rx, gather(py, s) - ry
        uu = ux * ux
        uu += uy * uy
        with np.errstate(invalid="ignore", divide="ignore"):
            side = (ux * vy - uy * vx) / np.sqrt(uu)
            uv = ux * vx
            uv += uy * vy
            along = uv / uu  # 0 at observer, 1 at object
        t = np.arange(t0, t1)
        i0 = np.clip(t - h, 0, n_frames - 1) - f0
        i1 = np.clip(t + h, 0, n_frames - 1) - f0
        c0, c1 = side[i0], side[i1]
        a0, a1 = along[i0], along[i1]
        with np.errstate(invalid="ignore", divide="ignore"):
            crosses = c0 * c1 < 0
            f = c0 / (c0 - c1)
            at = a0 + f * (a1 - a0)
            sp = gather(sp_all[t0:t1], s)
            in_front, behind = (at > 0) & (at < 1), at > 1
            crosses &= sp > mthr
        unknown = np.isnan(c0) | np.isnan(c1) | np.isnan(sp)
        out[t0:t1] = _tri(crosses & (in_front if front else behind), unknown)
        if shared:
            other[t0:t1] = _tri(crosses & (behind if front else in_front), unknown)
    if shared:
        # the other relation of the same triples, for the context's next call asking for it
        ctx._passing = {key[:1] + (not front,) + key[2:]: other}
    return out


def passing_in_front(
    e: Entities,
    triples: np.ndarray,
    *,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:PassingInFront``(s, o, r): seen from observer r, the moving subject s crosses the
    line of sight r→o (in the ground plane x, y) between r and o within the window.

    ``triples`` (n, 3) int indexes ``e`` (subject, object, observer). Returns (n_frames, n) int8.
    """
    return _passing(e, triples, True, moving_speed_m_s, smoothing_frames, frame_rate_hz, context)


def passing_behind(
    e: Entities,
    triples: np.ndarray,
    *,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:PassingBehind``(s, o, r): seen from observer r, the moving subject s crosses the line
    of sight r→o beyond o within the window. Returns (n_frames, n) int8."""
    return _passing(e, triples, False, moving_speed_m_s, smoothing_frames, frame_rate_hz, context)


# --------------------------------------------------------------------------------------------
# splitting / merging / attached


def _contact_change(
    e: Entities,
    pairs: np.ndarray,
    split: bool,
    contact_tolerance_m: float,
    moving_speed_m_s: float,
    smoothing_frames: int,
    frame_rate_hz: float,
    context: MotionContext | None = None,
) -> np.ndarray:
    tol = _nonneg("contact_tolerance_m", contact_tolerance_m)
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    _check_entities(e)
    a, b = _index("pairs", pairs, 2, (e.valid.shape[1],) * 2)
    ctx = _context(context, e, w, fps)
    cols = ctx._columns(pairs)  # registers the pairs first
    g_all, sp = ctx._pair_array("gap_smooth"), ctx.speed
    h, n_frames = w // 2, g_all.shape[0]
    out = np.empty((n_frames, a.size), dtype=np.int8)
    for t0 in range(0, n_frames, _FRAME_BLOCK):  # blocks of frames: temporaries in cache
        t = np.arange(t0, min(n_frames, t0 + _FRAME_BLOCK))
        i0, i1 = np.clip(t - h, 0, n_frames - 1), np.clip(t + h, 0, n_frames - 1)
        g0, g1 = gather(g_all[i0], cols), gather(g_all[i1], cols)
        spa, spb = gather(sp[t0 : t0 + t.size], a), gather(sp[t0 : t0 + t.size], b)
        with np.errstate(invalid="ignore"):
            change = (g0 <= tol) & (g1 > tol) if split else (g0 > tol) & (g1 <= tol)
            holds = change & ((spa > mthr) | (spb > mthr))
        out[t0 : t0 + t.size] = _tri(
            holds, np.isnan(g0) | np.isnan(g1) | np.isnan(spa) | np.isnan(spb)
        )
    return out


def splitting(
    e: Entities,
    pairs: np.ndarray,
    *,
    contact_tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:Splitting``(s, o): in contact (smoothed gap <= ``contact_tolerance_m``, default
    0.02 m) half a window before, not in contact half a window after, while s or o moves.
    Returns (n_frames, n_pairs) int8."""
    return _contact_change(
        e,
        pairs,
        True,
        contact_tolerance_m,
        moving_speed_m_s,
        smoothing_frames,
        frame_rate_hz,
        context,
    )


def merging(
    e: Entities,
    pairs: np.ndarray,
    *,
    contact_tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:Merging``(s, o): not in contact half a window before, in contact half a window
    after, while s or o moves. Returns (n_frames, n_pairs) int8."""
    return _contact_change(
        e,
        pairs,
        False,
        contact_tolerance_m,
        moving_speed_m_s,
        smoothing_frames,
        frame_rate_hz,
        context,
    )


def attached(
    e: Entities,
    pairs: np.ndarray,
    *,
    attached_tolerance_m: float = DEFAULT_ATTACHED_TOLERANCE_M,
    contact_tolerance_m: float = DEFAULT_CONTACT_TOLERANCE_M,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:Attached``(s, o): both move, the relative position of their centres deviates by at
    most ``attached_tolerance_m`` (rms over the window, default 0.03 m), and, for Boxes and
    Balls, their smoothed gap is at most ``contact_tolerance_m`` (points have no extent, so
    for Points the contact condition is not tested). Returns (n_frames, n_pairs) int8."""
    tol = _nonneg("attached_tolerance_m", attached_tolerance_m)
    ctol = _nonneg("contact_tolerance_m", contact_tolerance_m)
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    _check_entities(e)
    a, b = _index("pairs", pairs, 2, (e.valid.shape[1],) * 2)
    ctx = _context(context, e, w, fps)
    sp = ctx.speed
    if not isinstance(e, Points):
        g_cols = ctx._columns(pairs)  # registers the pairs first
        g_all = ctx._pair_array("gap_smooth")
    dim = e.dim
    n_frames = e.valid.shape[0]
    n_win = _window(n_frames, w)[2]

    def rows(f0: int, f1: int) -> np.ndarray:
        # the relative position axis by axis (no (n_frames, n_pairs, D) temporaries), and its
        # squared norm summed in the order of ``(rel * rel).sum(axis=-1)``; as
        # smooth_channels, masked samples zeroed
        c = _centre_rows(e, f0, f1)
        stack = np.empty((f1 - f0, dim + 1, a.size))
        for k in range(dim):
            ck = c[..., k]
            np.subtract(gather(ck, b), gather(ck, a), out=stack[:, k])
        sq = stack[:, dim]
        np.multiply(stack[:, 0], stack[:, 0], out=sq)
        for k in range(1, dim):
            sq += stack[:, k] * stack[:, k]
        np.copyto(stack, 0.0, where=~_pair_ok(e, a, b, f0, f1)[:, None])
        return stack

    out = np.empty((n_frames, a.size), dtype=np.int8)
    for t0, t1, sm in _window_blocks(n_frames, w, rows):  # mean of each axis, mean square
        sm /= _bshape(n_win[t0:t1], sm.ndim)
        np.copyto(sm, np.nan, where=_masked_block_of(e, a, b, t0, t1, w)[:, None])
        msq = sm[:, dim]
        mean = [sm[:, k] for k in range(dim)]
        msq -= _dot_list(mean, mean)  # variance of the relative position
        spa, spb = gather(sp[t0:t1], a), gather(sp[t0:t1], b)
        with np.errstate(invalid="ignore"):
            holds = (spa > mthr) & (spb > mthr) & (msq <= tol * tol)
            if not isinstance(e, Points):
                holds &= gather(g_all[t0:t1], g_cols) <= ctol
        out[t0:t1] = _tri(holds, np.isnan(msq) | np.isnan(spa) | np.isnan(spb))
    return out


def _centre_rows(e: Entities, f0: int, f1: int) -> np.ndarray:
    """``centres(e)[f0:f1]`` (the same arithmetic on the rows only)."""
    if isinstance(e, Boxes):
        return 0.5 * (e.lo[f0:f1] + e.hi[f0:f1])
    return centres(e)[f0:f1]


def _pair_ok(e: Entities, a: np.ndarray, b: np.ndarray, f0: int, f1: int) -> np.ndarray:
    ok = gather(e.valid[f0:f1], a)
    ok &= gather(e.valid[f0:f1], b)
    return ok


def _masked_block_of(e, a, b, t0: int, t1: int, w: int) -> np.ndarray:
    """``window_has_masked(valid[:, a] & valid[:, b], w)[t0:t1]``."""
    h, n_frames = w // 2, e.valid.shape[0]
    f0, f1 = max(0, t0 - h), min(n_frames, t1 + h)
    return _masked_rows(_pair_ok(e, a, b, f0, f1), f0, t0, t1, w, n_frames)


# --------------------------------------------------------------------------------------------
# rotation


def _rotation(
    angle: np.ndarray,
    valid: np.ndarray,
    sign: float,
    angular_speed_rad_s: float,
    smoothing_frames: int,
    frame_rate_hz: float,
) -> np.ndarray:
    thr = _nonneg("angular_speed_rad_s", angular_speed_rad_s)
    rate = angular_rate(
        angle, valid, smoothing_frames=smoothing_frames, frame_rate_hz=frame_rate_hz
    )
    return _tri(sign * rate > thr, rate)


def rotating_left(
    points: OrientedPoints,
    *,
    angular_speed_rad_s: float = DEFAULT_ANGULAR_SPEED_RAD_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:RotatingLeft``: the heading (yaw, counter-clockwise seen from above) increases faster
    than ``angular_speed_rad_s`` (rad/s, default 0.2). (n_frames, n_entities) int8."""
    return _rotation(
        points.heading, points.valid, 1.0, angular_speed_rad_s, smoothing_frames, frame_rate_hz
    )


def rotating_right(
    points: OrientedPoints,
    *,
    angular_speed_rad_s: float = DEFAULT_ANGULAR_SPEED_RAD_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:RotatingRight``: the heading decreases (clockwise seen from above) faster than
    ``angular_speed_rad_s``. (n_frames, n_entities) int8."""
    return _rotation(
        points.heading, points.valid, -1.0, angular_speed_rad_s, smoothing_frames, frame_rate_hz
    )


def rotating_up(
    pitch: np.ndarray,
    valid: np.ndarray,
    *,
    angular_speed_rad_s: float = DEFAULT_ANGULAR_SPEED_RAD_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:RotatingUp``: the pitch ``(n_frames, n)`` (rad, positive = front up) increases faster
    than ``angular_speed_rad_s``. (n_frames, n) int8."""
    return _rotation(pitch, valid, 1.0, angular_speed_rad_s, smoothing_frames, frame_rate_hz)


def rotating_down(
    pitch: np.ndarray,
    valid: np.ndarray,
    *,
    angular_speed_rad_s: float = DEFAULT_ANGULAR_SPEED_RAD_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:RotatingDown``: the pitch decreases faster than ``angular_speed_rad_s``.
    (n_frames, n) int8."""
    return _rotation(pitch, valid, -1.0, angular_speed_rad_s, smoothing_frames, frame_rate_hz)


def rotating_clockwise(
    angle: np.ndarray,
    valid: np.ndarray,
    *,
    y_axis_down: bool = False,
    angular_speed_rad_s: float = DEFAULT_ANGULAR_SPEED_RAD_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:RotatingClockwise``: the in-plane angle ``(n_frames, n)`` (rad) of the subject turns
    clockwise as seen by the observer faster than ``angular_speed_rad_s``. The angle is
    counter-clockwise as seen by the observer, or, with ``y_axis_down``, measured in pixel
    coordinates (x right, y down), where it grows clockwise on the image. (n_frames, n) int8."""
    sign = 1.0 if y_axis_down else -1.0
    return _rotation(angle, valid, sign, angular_speed_rad_s, smoothing_frames, frame_rate_hz)


def rotating_counter_clockwise(
    angle: np.ndarray,
    valid: np.ndarray,
    *,
    y_axis_down: bool = False,
    angular_speed_rad_s: float = DEFAULT_ANGULAR_SPEED_RAD_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:RotatingCounterClockwise``: as :func:`rotating_clockwise`, the other way.
    (n_frames, n) int8."""
    sign = -1.0 if y_axis_down else 1.0
    return _rotation(angle, valid, sign, angular_speed_rad_s, smoothing_frames, frame_rate_hz)


# --------------------------------------------------------------------------------------------
# curved / cyclic


def moving_curved(
    e: Entities,
    *,
    turn_rate_rad_s: float = DEFAULT_TURN_RATE_RAD_S,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:MovingCurved``: the entity moves (speed > ``moving_speed_m_s`` half a window before,
    now and half a window after) and its direction of motion turns by more than
    ``turn_rate_rad_s`` (rad/s, default 0.5) in each half, about the same sense of rotation.
    (n_frames, n_entities) int8."""
    turn = _nonneg("turn_rate_rad_s", turn_rate_rad_s)
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    _check_entities(e)
    ctx = _context(context, e, w, fps)
    v, speed_all = ctx.velocity, ctx.speed
    n_frames, h = v.shape[0], w // 2
    min_turn = turn * h / fps
    dim = v.shape[-1]

    def cross(p: list, q: list) -> list:
        """Components of p × q (as np.cross); in 2D the one z component."""
        if dim == 2:
            return [p[0] * q[1] - p[1] * q[0]]
        return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]

    dot = _dot_list  # as einsum over the components: 3D (x x + z z) + y y

    def angle(p: list, q: list, c: list) -> np.ndarray:
        return np.arctan2(np.sqrt(dot(c, c)), dot(p, q))

    out = np.empty(v.shape[:2], dtype=np.int8)
    for t0 in range(0, n_frames, _FRAME_BLOCK):  # blocks of frames: temporaries stay in cache
        t = np.arange(t0, min(n_frames, t0 + _FRAME_BLOCK))
        i0, i2 = np.clip(t - h, 0, n_frames - 1), np.clip(t + h, 0, n_frames - 1)
        v0 = [v[i0, :, k] for k in range(dim)]
        v1 = [v[t0 : t0 + t.size, :, k] for k in range(dim)]
        v2 = [v[i2, :, k] for k in range(dim)]
        c1, c2 = cross(v0, v1), cross(v1, v2)
        with np.errstate(invalid="ignore"):
            sp = [speed_all[i0], speed_all[t0 : t0 + t.size], speed_all[i2]]
            holds = (sp[0] > mthr) & (sp[1] > mthr) & (sp[2] > mthr)
            holds &= (angle(v0, v1, c1) > min_turn) & (angle(v1, v2, c2) > min_turn)
            holds &= dot(c1, c2) > 0
        out[t0 : t0 + t.size] = _tri(holds, np.isnan(sp[0]) | np.isnan(sp[1]) | np.isnan(sp[2]))
    return out


def _masked_time_sum(x: np.ndarray, vmask: np.ndarray) -> np.ndarray:
    """``np.where(vmask, x, 0.0).sum(axis=0)`` in blocks of frames (no whole-recording
    temporary): each block's reduction starts from the running total, so the samples are added
    in frame order, as the one reduction over axis 0 adds them."""
    acc = None
    for t0 in range(0, x.shape[0], _FRAME_BLOCK):
        blk = np.where(vmask[t0 : t0 + _FRAME_BLOCK], x[t0 : t0 + _FRAME_BLOCK], 0.0)
        acc = blk.sum(axis=0) if acc is None else np.concatenate([acc[None], blk]).sum(axis=0)
    if acc is None:
        return np.where(vmask, x, 0.0).sum(axis=0)
    return acc


def moving_cyclic(
    e: Entities,
    *,
    cycle_frames: int = DEFAULT_CYCLE_FRAMES,
    min_cycles: float = DEFAULT_MIN_CYCLES,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
    context: MotionContext | None = None,
) -> np.ndarray:
    """``qs:MovingCyclic``: the entity moves, and over the centred window of ``cycle_frames``
    (odd, default 61 = 2 s at 30 Hz) its path length (of the smoothed speed) is at least
    2π·``min_cycles`` (default 1.0) times the radius of gyration of its positions in that
    window: the path keeps returning close to earlier positions. (n_frames, n_entities) int8."""
    wc = check_window("cycle_frames", cycle_frames)
    k = _nonneg("min_cycles", min_cycles)
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    _check_entities(e)
    ctx = _context(context, e, w, fps)
    sp_all = ctx.speed
    sp_ok = ~np.isnan(sp_all)
    n_frames = sp_all.shape[0]
    c_all = ctx.centres
    vmask = e.valid[..., None]
    ref = _masked_time_sum(c_all, vmask) / np.maximum(vmask.sum(axis=0), 1)
    dim = c_all.shape[-1]
    n_win = _window(n_frames, wc)[2]
    valid = e.valid

    def path_rows(f0: int, f1: int) -> np.ndarray:
        return np.where(sp_ok[f0:f1], sp_all[f0:f1], 0.0)

    def position_rows(f0: int, f1: int) -> np.ndarray:
        # as smooth_channels of the axes and the squared norm of the positions about a
        # per-entity origin (for precision), masked samples zeroed
        vm = valid[f0:f1, :, None]
        c = np.where(vm, c_all[f0:f1] - ref, 0.0)
        stack = np.empty((f1 - f0, dim + 1) + valid.shape[1:])
        for q in range(dim):
            np.copyto(stack[:, q], c[..., q])
        np.copyto(stack[:, dim], np.einsum("tnd,tnd->tn", c, c))
        np.copyto(stack, 0.0, where=~valid[f0:f1, None])
        return stack

    out = np.empty(sp_all.shape, dtype=np.int8)
    blocks = zip(
        _window_blocks(n_frames, wc, path_rows),
        _window_blocks(n_frames, wc, position_rows),
        strict=True,
    )
    for (t0, t1, path), (_, _, sm) in blocks:
        path /= fps
        path[_masked_block(sp_ok, t0, t1, wc)] = np.nan
        sm /= _bshape(n_win[t0:t1], sm.ndim)
        np.copyto(sm, np.nan, where=_masked_block(valid, t0, t1, wc)[:, None])
        msq = sm[:, dim]
        msq -= _dot_list([sm[:, q] for q in range(dim)], [sm[:, q] for q in range(dim)])
        rg = np.sqrt(np.maximum(msq, 0.0))
        sp = sp_all[t0:t1]
        with np.errstate(invalid="ignore"):
            holds = (sp > mthr) & (path >= 2 * np.pi * k * rg)
        out[t0:t1] = _tri(holds, np.isnan(path) | np.isnan(rg) | np.isnan(sp))
    return out


# --------------------------------------------------------------------------------------------
# into / out of a region


def _region_change(
    points: Points,
    regions: Boxes,
    pairs: np.ndarray,
    into: bool,
    moving_speed_m_s: float,
    smoothing_frames: int,
    frame_rate_hz: float,
) -> np.ndarray:
    if not isinstance(points, Points) or not isinstance(regions, Boxes):
        raise TypeError("moving into / out of need Points (subjects) and Boxes (regions)")
    mthr = _nonneg("moving_speed_m_s", moving_speed_m_s)
    w = check_window("smoothing_frames", smoothing_frames)
    fps = check_rate(frame_rate_hz)
    check_same_frames(points=points, regions=regions)
    if points.dim != regions.dim:
        raise GeometryError(f"points are {points.dim}D but regions {regions.dim}D")
    ip, ir = _index("pairs", pairs, 2, (points.valid.shape[1], regions.valid.shape[1]))
    p_all = smooth(points.xyz, points.valid, smoothing_frames=w)
    lo_all = smooth(regions.lo, regions.valid, smoothing_frames=w)
    hi_all = smooth(regions.hi, regions.valid, smoothing_frames=w)
    sp_all = speed(points, smoothing_frames=w, frame_rate_hz=fps)
    h, n_frames = w // 2, p_all.shape[0]
    out = np.empty((n_frames, ip.size), dtype=np.int8)
    # in blocks of frames, each with the h frames either side that the shifts reach
    for t0 in range(0, n_frames, _FRAME_BLOCK):
        t1 = min(n_frames, t0 + _FRAME_BLOCK)
        f0, f1 = max(0, t0 - h), min(n_frames, t1 + h)
        p = gather(p_all[f0:f1], ip)
        lo = gather(lo_all[f0:f1], ir)
        hi = gather(hi_all[f0:f1], ir)
        inside = np.all((lo <= p) & (p <= hi), axis=-1)
        unknown = np.isnan(p[..., 0]) | np.isnan(lo[..., 0])
        t = np.arange(t0, t1)
        i0 = np.clip(t - h, 0, n_frames - 1) - f0
        i1 = np.clip(t + h, 0, n_frames - 1) - f0
        in0, in1 = inside[i0], inside[i1]
        unk = unknown[i0] | unknown[i1]
        sp = gather(sp_all[t0:t1], ip)
        with np.errstate(invalid="ignore"):
            holds = (~in0 & in1 if into else in0 & ~in1) & (sp > mthr)
        out[t0:t1] = _tri(holds, unk | np.isnan(sp))
    return out


def moving_into(
    points: Points,
    regions: Boxes,
    pairs: np.ndarray,
    *,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:MovingInto``(s, o): the moving point s is outside the closed box o half a window
    before and inside it half a window after (smoothed positions and boxes).

    ``pairs[:, 0]`` indexes ``points``, ``pairs[:, 1]`` indexes ``regions``.
    Returns (n_frames, n_pairs) int8."""
    return _region_change(
        points, regions, pairs, True, moving_speed_m_s, smoothing_frames, frame_rate_hz
    )


def moving_out_of(
    points: Points,
    regions: Boxes,
    pairs: np.ndarray,
    *,
    moving_speed_m_s: float = DEFAULT_MOVING_SPEED_M_S,
    smoothing_frames: int = DEFAULT_SMOOTHING_FRAMES,
    frame_rate_hz: float = DEFAULT_FRAME_RATE_HZ,
) -> np.ndarray:
    """``qs:MovingOutOf``(s, o): the moving point s is inside the closed box o half a window
    before and outside it half a window after. Returns (n_frames, n_pairs) int8."""
    return _region_change(
        points, regions, pairs, False, moving_speed_m_s, smoothing_frames, frame_rate_hz
    )


# --------------------------------------------------------------------------------------------
# relation series


#: The single-class motion relations, keyed by their ontology IRI, and the function that
#: computes each (every IRI is checked against ``ontology/qs.ttl`` by the tests).
RELATIONS: dict[str, Callable[..., np.ndarray]] = {
    str(QS.Moving): moving,
    str(QS.Stationary): stationary,
    str(QS.Approaching): approaching,
    str(QS.Receding): receding,
    str(QS.MovingInParallel): moving_in_parallel,
    str(QS.GrowingVertically): growing_vertically,
    str(QS.GrowingHorizontally): growing_horizontally,
    str(QS.ShrinkingVertically): shrinking_vertically,
    str(QS.ShrinkingHorizontally): shrinking_horizontally,
    str(QS.PassingInFront): passing_in_front,
    str(QS.PassingBehind): passing_behind,
    str(QS.Splitting): splitting,
    str(QS.Merging): merging,
    str(QS.Attached): attached,
    str(QS.RotatingLeft): rotating_left,
    str(QS.RotatingRight): rotating_right,
    str(QS.RotatingUp): rotating_up,
    str(QS.RotatingDown): rotating_down,
    str(QS.RotatingClockwise): rotating_clockwise,
    str(QS.RotatingCounterClockwise): rotating_counter_clockwise,
    str(QS.MovingCurved): moving_curved,
    str(QS.MovingCyclic): moving_cyclic,
    str(QS.MovingInto): moving_into,
    str(QS.MovingOutOf): moving_out_of,
}
#: Every relation IRI this module outputs: the JEPD movement relations and the rest.
RELATION_IRIS: tuple[str, ...] = tuple(dict.fromkeys(_MOVEMENT.relations + tuple(RELATIONS)))


def relate_series(relation_iri: str, *args, **kwargs) -> RelationSeries:
    """One motion relation as a :class:`~kg.grounding.series.RelationSeries`.

    ``relation_iri`` is a key of :data:`RELATIONS` (e.g. ``QS.Approaching``); the other
    arguments are those of its function (e.g. ``approaching(e, pairs, …)``). The series is of
    that single relation (codes 1 / 0 / ``UNKNOWN``); its ``pairs`` are the function's pairs or
    triples, or ``(n_entities, 1)`` entity indices for a unary relation.
    """
    try:
        fn = RELATIONS[str(relation_iri)]
    except KeyError:
        raise KeyError(f"{relation_iri} is not a motion relation; see motion.RELATIONS") from None
    bound = inspect.signature(fn).bind(*args, **kwargs)
    codes = fn(*bound.args, **bound.kwargs)
    pairs, n_nan = _series_arguments(bound.arguments, codes.shape[1])
    return RelationSeries(codes, pairs, str(relation_iri), n_nan)


def movement_series(e: Entities, **kwargs: float) -> RelationSeries:
    """:func:`movement` (the JEPD ``qs:MovementFluent``) as a
    :class:`~kg.grounding.series.RelationSeries`, one column per entity."""
    codes = movement(e, **kwargs)
    return RelationSeries(codes, np.arange(codes.shape[1])[:, None], _MOVEMENT, e.n_masked_nan)


def _series_arguments(args: dict, n_columns: int) -> tuple[np.ndarray, int]:
    """(pairs, NaN-masked sample count) of a motion function's bound arguments."""
    if "angle" in args or "pitch" in args:  # an angle array and its mask
        angle = np.asarray(args.get("angle", args.get("pitch")), dtype=np.float64)
        valid = np.asarray(args["valid"], dtype=bool)
        n_nan = int(np.count_nonzero(valid & ~np.isfinite(angle)))
        return np.arange(n_columns)[:, None], n_nan
    if "regions" in args:
        ip, ir = check_index(args["pairs"], (args["points"].n_entities, args["regions"].n_entities))
        return np.stack([ip, ir], axis=1), nan_count([(args["points"], ip), (args["regions"], ir)])
    e = args.get("e", args.get("boxes", args.get("points")))
    for name, width in (("pairs", 2), ("triples", 3)):
        if name in args:
            cols = check_index(args[name], (e.n_entities,) * width, name)
            idx = np.stack(cols, axis=1)
            return idx, nan_count([(e, idx.ravel())])
    return np.arange(n_columns)[:, None], e.n_masked_nan


__all__ = [
    "MOVING",
    "RELATIONS",
    "RELATION_IRIS",
    "STATIONARY",
    "MotionContext",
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
