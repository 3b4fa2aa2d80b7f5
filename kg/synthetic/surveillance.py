"""A seeded synthetic surveillance stream: tracked persons and objects in a camera's view, at
25 Hz, with the inputs of the long-term activity definitions of ``docs/examples/surveillance.ttl``.

Why: RTEC (Artikis et al. 2015) is measured on CAVIAR-like streams — about ten persons and a
few objects coming and going in one camera view, each tracked entity giving a movement state
and a position per frame — and issue 14 measures the rule engine on a stream of that size and
shape: 1,000 s at 25 Hz, ≈180,000 records (one record is one tracked entity at one frame: its
movement state, its abrupt-motion flag and its position). The stream is generated, not read,
so that it is free to ship, of any size, and known frame by frame: the tests check the engine
against an independent frame-by-frame evaluation of the definitions on it
(``tests/surveillance_reference.py``).

The scene (pixels of CAVIAR's 384 × 288 frame; positions are whole pixels, as a tracker gives
them, so distances exactly at a threshold occur and the thresholds' inclusiveness is tested):

- **Persons** alternate absences (30–85 s) and visits (about 50–110 s). A visit enters at the
  border, walks between random points (some legs run), pauses (active or inactive) and leaves
  at the border.
- **Encounters** override parts of the visits, so the activities occur often, not by chance
  alone: *meetings* (two persons walk — or run — to one spot, stand 8–20 px apart, active or
  inactive, for 6–25 s, and leave at slightly different times, walking or running), *walking
  together* (side by side, 12–28 px apart, along a straight path) and *leaving an object* (a
  person stops, an object appears beside them, the person walks off; 20–100 s later a person
  comes, stands by it, and it disappears with them).
- **Objects** are tracked only between being left and being picked up, always ``inactive``.
- **Abrupt motion** comes in short bursts (0.2–0.8 s, about one per 40 s per person, and in
  most walks together). It is a flag beside the movement state, not a state of its own, so
  that a walking person can move abruptly: otherwise ``except abrupt`` could never cut
  ``moving``, which needs both persons walking.

The inputs of the rules (the types are ``ex:`` classes of the example file, :data:`EX`):

- movement states ``ex:Inactive``, ``ex:Active``, ``ex:Walking``, ``ex:Running`` (from
  :attr:`SurveillanceStream.codes`) and ``ex:Abrupt`` (from the flag), unary input fluents,
  maximal intervals by :func:`~kg.grounding.time.holds_in.holds_in` (no noise handling: the
  states are exact);
- instant events ``ex:Appear`` at the first frame of each tracked run of an entity and
  ``ex:Disappear`` at its last frame (none when it is still tracked at the end), as facts
  ``[t, t + 1)``; with RTEC's simple-fluent semantics ``person(P)`` then holds from the frame
  after the appearance to the frame after the disappearance;
- the distance between every two entities per frame, NaN where either is not tracked
  (:attr:`SurveillanceStream.distance`, the engine's ``QuantitySeries`` through
  :meth:`SurveillanceStream.quantity_series`).

Generation is vectorised over frames: visits, legs and encounters are drawn in Python loops
(a few hundred of them), each written into the frame arrays with slices and ``np.interp``.
The same seed gives the same stream.

Example
-------
>>> s = surveillance_stream(seconds=60, persons=4, objects=1, seed=3)
>>> s.n_frames, s.entities.names
(1500, ('person_0', 'person_1', 'person_2', 'person_3', 'object_0'))
>>> s.codes.shape, s.positions.shape, s.distance.shape
((1500, 5), (1500, 5, 2), (1500, 10))
>>> s.records == int((s.codes != UNTRACKED).sum()) == int((~np.isnan(s.positions[..., 0])).sum())
True
>>> bool(np.isnan(s.distance[~s.tracked[:, s.pairs[:, 0]]]).all())
True
>>> sorted({t.rsplit("#", 1)[1] for t in s.facts.types})
['Abrupt', 'Active', 'Appear', 'Disappear', 'Inactive', 'Running', 'Walking']
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from rdflib import Namespace

from kg.base.vocab import ACT, QS
from kg.grounding.facts import MAX_ARGS, NO_ARG, EntityTable, Facts
from kg.grounding.rules import concat_facts
from kg.grounding.time.holds_in import holds_in

if TYPE_CHECKING:
    from kg.grounding.rules.quantities import QuantitySeries

__all__ = [
    "ACTIVE",
    "DISTANCE_UNIT",
    "EX",
    "HEIGHT_PX",
    "INACTIVE",
    "RUNNING",
    "STATE_CLASSES",
    "UNTRACKED",
    "WALKING",
    "WIDTH_PX",
    "SurveillanceStream",
    "SurveillanceWindow",
    "input_facts",
    "pairwise_distances",
    "surveillance_stream",
    "surveillance_windows",
]

#: The namespace of the example's classes (``docs/examples/surveillance.ttl``).
EX = Namespace("https://w3id.org/scenekg/examples/surveillance#")

#: Movement-state codes of :attr:`SurveillanceStream.codes`; ``UNTRACKED`` where the entity is
#: not in view.
INACTIVE, ACTIVE, WALKING, RUNNING = 0, 1, 2, 3
UNTRACKED = -1
#: The input-fluent class of each movement state.
STATE_CLASSES: dict[int, str] = {
    INACTIVE: str(EX.Inactive),
    ACTIVE: str(EX.Active),
    WALKING: str(EX.Walking),
    RUNNING: str(EX.Running),
}
#: The camera frame (CAVIAR's), in pixels; positions lie in it.
WIDTH_PX, HEIGHT_PX = 384.0, 288.0
#: The unit of positions and distances (``act:unit`` of the definitions' quantity conditions).
DISTANCE_UNIT = "px"

# Speeds in px/s (a walking person covers ~1.2 px per frame at 25 Hz, as in CAVIAR).
_WALK_PX_S = (25.0, 40.0)
_RUN_PX_S = (70.0, 100.0)
# Tracker jitter (px, standard deviation) by movement state, before rounding to whole pixels.
_JITTER_PX = {INACTIVE: 0.2, ACTIVE: 0.8, WALKING: 0.4, RUNNING: 0.4}
_MARGIN_PX = 30.0  # random destinations keep this far from the border
_BASE = None  # a phase anchor that means "the person's own (random-walk) trajectory"


@dataclass(frozen=True)
class SurveillanceStream:
    """A generated stream: the tracked records and the rule inputs derived from them.

    Attributes
    ----------
    entities : EntityTable
        Persons ``person_<i>`` (``qs:Person``) then objects ``object_<k>``
        (``ex:CarriedObject``); no part-of links.
    rate_hz : float
    codes : (n_frames, n_entities) int8
        Movement state per frame (:data:`INACTIVE`, :data:`ACTIVE`, :data:`WALKING`,
        :data:`RUNNING`), :data:`UNTRACKED` where the entity is not in view.
    abrupt : (n_frames, n_entities) bool
        Abrupt motion (only where tracked).
    positions : (n_frames, n_entities, 2) float64
        Whole-pixel image positions, NaN where not tracked.
    appear, disappear : (n, 2) int64
        Instant events as rows ``(frame, entity)``, sorted: the first and the last frame of
        each tracked run (no disappearance for a run still tracked at the end).
    facts : Facts
        The input facts: movement-state and abrupt intervals, then the events as ``[t, t+1)``.
    pairs : (n_pairs, 2) int64
        Every two entities ``(i, j)``, ``i < j``, the columns of ``distance``.
    distance : (n_frames, n_pairs) float64
        Euclidean distance in pixels, NaN where either entity is not tracked.
    n_persons, n_objects : int
    """

    entities: EntityTable
    rate_hz: float
    codes: np.ndarray
    abrupt: np.ndarray
    positions: np.ndarray
    appear: np.ndarray
    disappear: np.ndarray
    facts: Facts
    pairs: np.ndarray
    distance: np.ndarray
    n_persons: int
    n_objects: int

    @property
    def n_frames(self) -> int:
        return int(self.codes.shape[0])

    @property
    def tracked(self) -> np.ndarray:
        """``(n_frames, n_entities)`` bool: the entity is in view."""
        return self.codes != UNTRACKED

    @property
    def records(self) -> int:
        """The number of input records: tracked (entity, frame) cells."""
        return int(self.tracked.sum())

    def quantity_series(self) -> QuantitySeries:
        """The distances as the engine's ``QuantitySeries`` of ``act:Distance`` (in px).

        Imported when asked for, so that the records, their facts and the reference checks
        do not depend on the engine's quantity module (written alongside this generator).
        """
        from kg.grounding.rules.quantities import QuantitySeries

        return QuantitySeries(str(ACT.Distance), self.distance, self.pairs, DISTANCE_UNIT)


@dataclass(frozen=True)
class SurveillanceWindow:
    """One window ``[begin, end)`` of a stream's records, as an online consumer receives them:
    the rows of ``codes``, ``abrupt`` and ``positions`` for those frames, and the events that
    happen in them (absolute frames)."""

    begin: int
    end: int
    codes: np.ndarray
    abrupt: np.ndarray
    positions: np.ndarray
    appear: np.ndarray
    disappear: np.ndarray


def surveillance_stream(
    seconds: float = 1000,
    rate_hz: float = 25,
    persons: int = 10,
    objects: int = 3,
    seed: int = 1,
) -> SurveillanceStream:
    """Generate a seeded surveillance stream (see the module docstring for what it holds).

    Parameters
    ----------
    seconds : float, default=1000
        Length of the stream; ``round(seconds * rate_hz)`` frames.
    rate_hz : float, default=25
        Frame rate; durations and speeds are drawn in seconds and converted.
    persons : int, default=10
        Tracked persons (at least 2: the encounters need pairs).
    objects : int, default=3
        Objects that persons leave and pick up again (0 allowed).
    seed : int, default=1

    Raises
    ------
    ValueError
        On a non-positive length or rate, fewer than 2 persons or negative objects.
    """
    if not (seconds > 0 and rate_hz > 0):
        raise ValueError(f"seconds and rate_hz must be positive, got {seconds}, {rate_hz}")
    if persons < 2 or objects < 0:
        raise ValueError(f"need at least 2 persons and no negative objects: {persons}, {objects}")
    n_frames = round(seconds * rate_hz)
    scene = _Scene(n_frames, persons, objects, float(rate_hz), np.random.default_rng(seed))
    scene.visits()
    scene.leave_objects()
    scene.encounters()
    scene.abrupt_bursts()
    codes, abrupt, positions = scene.finish()

    width = len(str(persons - 1))
    names = tuple(f"person_{i:0{width}d}" for i in range(persons))
    names += tuple(f"object_{k}" for k in range(objects))
    classes = (str(QS.Person),) * persons + (str(EX.CarriedObject),) * objects
    entities = EntityTable(names, classes, np.full(len(names), -1, dtype=np.int64))
    tracked = codes != UNTRACKED
    before = np.zeros_like(tracked[:1])
    appear = np.argwhere(tracked & ~np.concatenate([before, tracked[:-1]]))
    disappear = np.argwhere(tracked[:-1] & ~tracked[1:])
    pairs, distance = pairwise_distances(positions)
    return SurveillanceStream(
        entities=entities,
        rate_hz=float(rate_hz),
        codes=codes,
        abrupt=abrupt,
        positions=positions,
        appear=appear.astype(np.int64),
        disappear=disappear.astype(np.int64),
        facts=input_facts(codes, abrupt, appear, disappear),
        pairs=pairs,
        distance=distance,
        n_persons=persons,
        n_objects=objects,
    )


def input_facts(codes, abrupt, appear, disappear) -> Facts:
    """The rule inputs from the records: one maximal interval per run of each movement state
    and of abrupt motion (``holds_in``, ``min_frames=1``, ``close_gaps_frames=0``: the states
    are exact, nothing to smooth), then each ``appear`` / ``disappear`` row ``(frame, entity)``
    as a closed fact ``[frame, frame + 1)`` (an instant event is complete even at the last
    frame, so never open).

    >>> codes = np.array([[-1], [2], [2], [0]], dtype=np.int8)
    >>> f = input_facts(codes, codes == 0, np.array([[1, 0]]), np.zeros((0, 2), np.int64))
    >>> [(f.types[t].rsplit("#")[1], int(b), int(e), bool(o))
    ...  for t, b, e, o in zip(f.type, f.begin, f.end, f.open_end)]
    ... # doctest: +NORMALIZE_WHITESPACE
    [('Inactive', 3, 4, True), ('Walking', 1, 3, False), ('Abrupt', 3, 4, True),
     ('Appear', 1, 2, False)]
    """
    codes = np.asarray(codes)
    n_entities = codes.shape[1]
    args = np.arange(n_entities, dtype=np.int64)[:, None]
    noise = {"min_frames": 1, "close_gaps_frames": 0}
    states = holds_in(codes, {c: {code} for code, c in STATE_CLASSES.items()}, args, **noise)
    jolts = holds_in(
        np.asarray(abrupt, dtype=np.int8),
        {str(EX.Abrupt): {1}},
        args,
        first_fact_id=len(states),
        **noise,
    )
    first = len(states) + len(jolts)
    events = []
    for cls, rows in ((EX.Appear, appear), (EX.Disappear, disappear)):
        rows = np.asarray(rows, dtype=np.int64).reshape(-1, 2)
        events.append(_instant_facts(str(cls), rows[:, 0], rows[:, 1], first))
        first += rows.shape[0]
    return concat_facts(states, jolts, *events)


def _instant_facts(cls: str, frame: np.ndarray, entity: np.ndarray, first_id: int) -> Facts:
    args = np.full((frame.size, MAX_ARGS), NO_ARG, dtype=np.int64)
    args[:, 0] = entity
    return Facts(
        types=(cls,),
        type=np.zeros(frame.size, dtype=np.int32),
        args=args,
        begin=frame.copy(),
        end=frame + 1,
        open_end=np.zeros(frame.size, dtype=bool),
        fact_id=np.arange(first_id, first_id + frame.size, dtype=np.int64),
    )


def pairwise_distances(positions) -> tuple[np.ndarray, np.ndarray]:
    """``(pairs, distance)``: every two entities ``(i, j)``, ``i < j``, and their Euclidean
    distance per frame, ``(n_frames, n_pairs)``, NaN where either position is NaN.

    Computed as ``sqrt(dx² + dy²)`` (not ``hypot``): for whole-pixel positions the sum is an
    exact integer and the square root is correctly rounded, so a pair exactly 25 px apart is
    exactly 25.0 and meets "within 25" (thresholds are inclusive).

    >>> pos = np.array([[[0.0, 0.0], [15.0, 20.0], [np.nan, np.nan]]])
    >>> pairs, d = pairwise_distances(pos)
    >>> pairs.tolist(), d.tolist()
    ([[0, 1], [0, 2], [1, 2]], [[25.0, nan, nan]])
    """
    p = np.asarray(positions, dtype=np.float64)
    n_frames, n_entities = p.shape[:2]
    # Entity-major coordinates, so that each entity against all later ones is a contiguous
    # block (the pairs in np.triu_indices order): about 5x faster than indexing the pairs.
    x, y = (np.ascontiguousarray(p[:, :, k].T) for k in range(2))
    n_pairs = n_entities * (n_entities - 1) // 2
    squared = np.empty((n_pairs, n_frames))
    scratch = np.empty((max(n_entities - 1, 0), n_frames))
    row = 0
    for a in range(n_entities - 1):
        block, dy = squared[row : row + n_entities - 1 - a], scratch[: n_entities - 1 - a]
        np.subtract(x[a + 1 :], x[a], out=block)
        np.subtract(y[a + 1 :], y[a], out=dy)
        block *= block
        dy *= dy
        block += dy
        row += block.shape[0]
    distance = np.sqrt(squared, out=squared)
    i, j = np.triu_indices(n_entities, k=1)
    return np.column_stack([i, j]).astype(np.int64), np.ascontiguousarray(distance.T)


def surveillance_windows(
    stream: SurveillanceStream, window_s: float = 100.0
) -> Iterator[SurveillanceWindow]:
    """The stream in consecutive windows of ``window_s`` seconds (the last one may be
    shorter), for online evaluation: the hook the online benchmark feeds from. An event
    belongs to the window holding its frame.

    >>> s = surveillance_stream(seconds=10, persons=2, objects=0, seed=1)
    >>> [(w.begin, w.end) for w in surveillance_windows(s, window_s=4)]
    [(0, 100), (100, 200), (200, 250)]
    """
    step = round(window_s * stream.rate_hz)
    if step <= 0:
        raise ValueError(f"window_s must be at least one frame, got {window_s}")
    for begin in range(0, stream.n_frames, step):
        end = min(begin + step, stream.n_frames)

        def inside(events: np.ndarray, b: int = begin, e: int = end) -> np.ndarray:
            return events[(events[:, 0] >= b) & (events[:, 0] < e)]

        yield SurveillanceWindow(
            begin,
            end,
            stream.codes[begin:end],
            stream.abrupt[begin:end],
            stream.positions[begin:end],
            inside(stream.appear),
            inside(stream.disappear),
        )


# --------------------------------------------------------------------------------------------
# Generation
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Phase:
    """A stretch of a person's scripted path: from the previous phase's end anchor to ``to``
    (a point, or ``_BASE``: back onto the person's own trajectory) over ``frames`` frames, in
    ``states`` (one code, or one per frame)."""

    to: np.ndarray | None
    frames: int
    states: int | np.ndarray


@dataclass(frozen=True)
class _Encounter:
    """A planned encounter: each participant's phases from its first frame, and the bursts
    of abrupt motion in it, ``(person, first frame, frames)``."""

    scripts: list[tuple[int, list[_Phase]]]
    jolts: list[tuple[int, int, int]]


class _Scene:
    """The frame arrays being written, and the bookkeeping of who is busy when."""

    def __init__(
        self, n_frames: int, persons: int, objects: int, rate: float, rng: np.random.Generator
    ) -> None:
        self.n, self.persons, self.objects, self.rate, self.rng = (
            n_frames,
            persons,
            objects,
            rate,
            rng,
        )
        n_entities = persons + objects
        self.pos = np.full((n_frames, n_entities, 2), np.nan)
        self.code = np.full((n_frames, n_entities), UNTRACKED, dtype=np.int8)
        self.abrupt = np.zeros((n_frames, n_entities), dtype=bool)
        self.busy = np.zeros((n_frames, persons), dtype=bool)

    # -- small helpers ---------------------------------------------------------------------

    def frames(self, lo_s: float, hi_s: float | None = None) -> int:
        """A duration in frames: ``lo_s`` seconds, or drawn uniformly in ``[lo_s, hi_s]``."""
        s = lo_s if hi_s is None else self.rng.uniform(lo_s, hi_s)
        return max(1, round(s * self.rate))

    def speed(self, running: bool) -> float:
        """A walking or running speed in px per frame."""
        lo, hi = _RUN_PX_S if running else _WALK_PX_S
        return self.rng.uniform(lo, hi) / self.rate

    def inside(self, margin: float = _MARGIN_PX) -> np.ndarray:
        return self.rng.uniform([margin, margin], [WIDTH_PX - margin, HEIGHT_PX - margin])

    def border(self) -> np.ndarray:
        """A point on the border of the view (where persons enter and leave)."""
        u, side = self.rng.uniform(), int(self.rng.integers(4))
        w, h = WIDTH_PX, HEIGHT_PX
        return np.array([(u * w, 0.0), (u * w, h), (0.0, u * h), (w, u * h)][side])

    def travel(self, a: np.ndarray, b: np.ndarray, running: bool = False) -> int:
        """Frames to go from ``a`` to ``b`` (at least 1 s: nobody teleports)."""
        dist = float(np.hypot(*(b - a)))
        return max(self.frames(1.0), math.ceil(dist / self.speed(running)))

    def in_view(self, person: int, frame: int) -> bool:
        return 0 <= frame < self.n and self.code[frame, person] != UNTRACKED

    def free(self, person: int, begin: int, end: int) -> bool:
        """The person is in view and not in another encounter over ``[begin, end)`` and one
        second around it (so encounters never touch a visit's first or last frame)."""
        pad = self.frames(1.0)
        b, e = begin - pad, end + pad
        if b < 0 or e > self.n:
            return False
        return bool(
            (self.code[b:e, person] != UNTRACKED).all() and not self.busy[b:e, person].any()
        )

    def base(self, person: int, frame: int) -> np.ndarray:
        return self.pos[frame, person].copy()

    # -- visits: the persons' own random walks ----------------------------------------------

    def visits(self) -> None:
        """Each person alternates absences and visits; a visit is written into the arrays."""
        for p in range(self.persons):
            # about a third are in view from the first frame, the others come in the first minute
            t = -self.frames(0.0, 60.0) if self.rng.random() < 0.35 else self.frames(0.0, 60.0)
            while t < self.n:
                xy, states = self.visit()
                lo, hi = max(t, 0), min(t + len(states), self.n)
                if hi > lo:
                    self.pos[lo:hi, p] = xy[lo - t : hi - t]
                    self.code[lo:hi, p] = states[lo - t : hi - t]
                t += len(states) + self.frames(30.0, 85.0)

    def visit(self) -> tuple[np.ndarray, np.ndarray]:
        """One visit: enter at the border, legs of walking (sometimes running) to random
        points with pauses (active or inactive) between, leave at the border. Per frame
        positions (piecewise linear through the leg ends) and states."""
        stay = self.frames(40.0, 100.0)
        points, durations, states = [self.border()], [], []
        total, paused = 0, True
        while total < stay:
            if paused or self.rng.random() < 0.4:  # a leg of walking or running
                target = self.inside()
                running = bool(self.rng.random() < 0.12)
                d = self.travel(points[-1], target, running)
                states.append(RUNNING if running else WALKING)
                paused = False
            else:  # a pause where the last leg ended
                target = points[-1]
                d = self.frames(2.0, 12.0)
                states.append(ACTIVE if self.rng.random() < 0.5 else INACTIVE)
                paused = True
            points.append(target)
            durations.append(d)
            total += d
        exit_point = self.border()
        durations.append(self.travel(points[-1], exit_point))
        states.append(WALKING)
        points.append(exit_point)
        knots = np.concatenate([[0], np.cumsum(durations)])
        frames = np.arange(knots[-1])
        pts = np.array(points)
        xy = np.column_stack([np.interp(frames, knots, pts[:, k]) for k in range(2)])
        return xy, np.repeat(np.array(states, dtype=np.int8), durations)

    # -- encounters: scripted stretches that override the visits ----------------------------

    def script(self, person: int, begin: int, phases: list[_Phase]) -> None:
        """Write a person's scripted phases from frame ``begin``: each phase moves linearly
        from its start anchor to its end anchor, where an anchor is a point or the person's
        own trajectory at that frame (so the script leaves it and rejoins it smoothly)."""
        t = begin
        start: np.ndarray | None = _BASE
        for ph in phases:
            sl = slice(t, t + ph.frames)
            own = self.pos[sl, person]
            w = (np.arange(1, ph.frames + 1) / ph.frames)[:, None]
            a = own if start is _BASE else start
            b = own if ph.to is _BASE else ph.to
            self.pos[sl, person] = (1 - w) * a + w * b
            self.code[sl, person] = ph.states
            self.busy[sl, person] = True
            t += ph.frames
            start = ph.to

    def hold_states(self, frames: int) -> np.ndarray:
        """Standing still for ``frames``: one to three stretches, each active or inactive."""
        cuts = np.sort(self.rng.integers(1, max(frames, 2), size=self.rng.integers(0, 3)))
        parts = np.diff(np.concatenate([[0], cuts, [frames]]))
        codes = self.rng.choice([ACTIVE, INACTIVE], size=parts.size)
        return np.repeat(codes, parts).astype(np.int8)

    def leave_objects(self) -> None:
        """Each object, again and again: a person leaves it, a person picks it up later."""
        for k in range(self.objects):
            entity = self.persons + k
            t = self.frames(5.0, 120.0)
            while t < self.n:
                end = self.leave_and_pick_up(entity, t)
                t = (end if end is not None else t + self.frames(2.0)) + self.frames(30.0, 90.0)

    def stop_by(self, person: int, t0: int, spot: np.ndarray, hold: int) -> list[_Phase] | None:
        """A person's phases to walk to a point near ``spot``, stand ``hold`` frames and walk
        back onto their own path, if they are free for it (else None)."""
        if not self.in_view(person, t0):
            return None
        here = spot + _unit(self.rng.uniform(0, 2 * np.pi)) * self.rng.uniform(4.0, 10.0)
        go = self.travel(self.base(person, t0), here)
        if not self.in_view(person, t0 + go + hold):
            return None
        back = self.travel(here, self.base(person, t0 + go + hold))
        phases = [
            _Phase(here, go, WALKING),
            _Phase(here, hold, self.hold_states(hold)),
            _Phase(_BASE, back, WALKING),
        ]
        return phases if self.free(person, t0, t0 + go + hold + back) else None

    def leave_and_pick_up(self, entity: int, t0: int) -> int | None:
        """Script one leaving of object ``entity`` at ``t0`` (by the first free person in a
        random order) and its picking up. Returns the object's last tracked frame (the end of
        the data if it would appear after it), or None if nobody was free to leave it."""
        spot = np.round(self.inside(margin=40.0))
        hold = self.frames(4.0, 8.0)
        for p in self.rng.permutation(self.persons):
            phases = self.stop_by(int(p), t0, spot, hold)
            if phases is not None:
                break
        else:
            return None
        self.script(int(p), t0, phases)
        left = t0 + phases[0].frames + self.frames(1.0, 2.0)  # first frame of the object
        if left >= self.n:
            return self.n
        last = self.n - 1
        t1 = left + self.frames(20.0, 100.0)
        if t1 < self.n:
            last = t1  # nobody picks it up: it just disappears (taken out of view unseen)
            hold = self.frames(3.0, 5.0)
            for q in self.rng.permutation(self.persons):
                phases = self.stop_by(int(q), t1, spot, hold)
                if phases is not None:
                    self.script(int(q), t1, phases)
                    last = t1 + phases[0].frames + self.frames(1.0, 2.0)
                    break
        self.pos[left : last + 1, entity] = spot
        self.code[left : last + 1, entity] = INACTIVE
        return last

    def encounters(self) -> None:
        """Meetings (about one per 20 s) and walks together (one per 25 s), each between the
        first free pair of persons, in a random order, at a random time."""
        pairs = [(p, q) for p in range(self.persons) for q in range(p + 1, self.persons)]
        for mean_gap_s, plan in ((20.0, self.meeting), (25.0, self.walk_together)):
            t = self.frames(0.0, 2 * mean_gap_s)
            while t < self.n:
                for i in self.rng.permutation(len(pairs)):
                    p, q = pairs[i]
                    if not (self.in_view(p, t) and self.in_view(q, t)):
                        continue
                    planned = plan(p, q, t)
                    if planned is not None and all(
                        self.free(x, t, t + sum(ph.frames for ph in phases))
                        for x, phases in planned.scripts
                    ):
                        for x, phases in planned.scripts:
                            self.script(x, t, phases)
                        for x, b0, frames in planned.jolts:
                            self.abrupt[b0 : b0 + frames, x] = True
                        break
                t += self.frames(0.0, 2 * mean_gap_s)

    def meeting(self, p: int, q: int, t0: int) -> _Encounter | None:
        """Two persons walk (or run) to one spot, stand there 8–20 px apart for 6–25 s
        (active or inactive), and leave up to 3 s apart, walking or running. None if one of
        them is out of view when they would leave."""
        a, b = self.base(p, t0), self.base(q, t0)
        mid = np.clip((a + b) / 2, _MARGIN_PX, [WIDTH_PX - _MARGIN_PX, HEIGHT_PX - _MARGIN_PX])
        half = _unit(self.rng.uniform(0, 2 * np.pi)) * self.rng.uniform(8.0, 20.0) / 2
        spots = {p: mid - half, q: mid + half}
        run_in = {x: bool(self.rng.random() < 0.25) for x in (p, q)}
        go = {x: self.travel(self.base(x, t0), spots[x], run_in[x]) for x in (p, q)}
        together = max(go.values()) + self.frames(6.0, 25.0)  # both stand there until then
        first_to_leave = p if self.rng.random() < 0.5 else q
        scripts = []
        for x in (p, q):
            leave = together - (self.frames(0.0, 3.0) if x == first_to_leave else 0)
            hold = max(leave - go[x], self.frames(2.0))
            if not self.in_view(x, t0 + go[x] + hold):
                return None
            running = bool(self.rng.random() < 0.3)
            back = self.travel(spots[x], self.base(x, t0 + go[x] + hold), running)
            phases = [
                _Phase(spots[x], go[x], RUNNING if run_in[x] else WALKING),
                _Phase(spots[x], hold, self.hold_states(hold)),
                _Phase(_BASE, back, RUNNING if running else WALKING),
            ]
            scripts.append((x, phases))
        return _Encounter(scripts, [])

    def walk_together(self, p: int, q: int, t0: int) -> _Encounter | None:
        """Two persons meet at one point and walk side by side (12–28 px apart) to another
        100–250 px away, then walk off; in most walks one of them jolts (abrupt motion).
        None if one of them is out of view at the end."""
        a, b = self.base(p, t0), self.base(q, t0)
        lo = np.array([_MARGIN_PX, _MARGIN_PX])
        hi = np.array([WIDTH_PX, HEIGHT_PX]) - _MARGIN_PX
        start = np.clip((a + b) / 2, lo, hi)
        end = hi + lo - start  # the opposite side of the view, unless a direction fits
        for _ in range(8):
            angle = self.rng.uniform(0, 2 * np.pi)
            candidate = start + _unit(angle) * self.rng.uniform(100.0, 250.0)
            if ((candidate >= lo) & (candidate <= hi)).all():
                end = candidate
                break
        heading = math.atan2(end[1] - start[1], end[0] - start[0])
        side = _unit(heading + np.pi / 2) * self.rng.uniform(6.0, 14.0)
        go = max(self.travel(a, start - side), self.travel(b, start + side))
        walk = self.travel(start, end)
        if not (self.in_view(p, t0 + go + walk) and self.in_view(q, t0 + go + walk)):
            return None
        scripts = []
        for x, sign in ((p, -1.0), (q, 1.0)):
            back = self.travel(end + sign * side, self.base(x, t0 + go + walk))
            phases = [
                _Phase(start + sign * side, go, WALKING),
                _Phase(end + sign * side, walk, WALKING),
                _Phase(_BASE, back, WALKING),
            ]
            scripts.append((x, phases))
        jolts = []
        if self.rng.random() < 0.7:  # a jolt while walking together
            x = p if self.rng.random() < 0.5 else q
            b0 = t0 + go + int(self.rng.integers(0, max(walk - 25, 1)))
            jolts.append((x, b0, self.frames(0.2, 0.6)))
        return _Encounter(scripts, jolts)

    def abrupt_bursts(self) -> None:
        """Bursts of abrupt motion at random, about one per 40 s per person, 0.2–0.8 s each."""
        n_bursts = self.rng.poisson(self.n / (40.0 * self.rate) * self.persons)
        who = self.rng.integers(0, self.persons, size=n_bursts)
        start = self.rng.integers(0, self.n, size=n_bursts)
        length = self.rng.integers(self.frames(0.2), self.frames(0.8) + 1, size=n_bursts)
        change = np.zeros((self.n + 1, self.persons + self.objects), dtype=np.int64)
        np.add.at(change, (start, who), 1)
        np.add.at(change, (np.minimum(start + length, self.n), who), -1)
        self.abrupt |= np.cumsum(change, axis=0)[:-1] > 0

    # -- the records -----------------------------------------------------------------------

    def finish(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Codes, abrupt flags and positions as recorded: tracker jitter by state, whole
        pixels, NaN (and no abrupt motion) where not tracked; objects do not jitter."""
        tracked = self.code != UNTRACKED
        sigma = np.zeros(self.code.shape)
        for code, s in _JITTER_PX.items():
            sigma[self.code == code] = s
        sigma[:, self.persons :] = 0.0
        pos = self.pos + self.rng.normal(size=self.pos.shape) * sigma[..., None]
        pos = np.round(pos)
        pos[~tracked] = np.nan
        return self.code, self.abrupt & tracked, pos


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])
