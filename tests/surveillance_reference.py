"""An independent, frame-by-frame evaluation of the four activity definitions of
``docs/examples/surveillance.ttl`` on a synthetic surveillance stream.

It is the expected answer the rule engine is compared with, so it is written for clarity, not
speed, and shares nothing with the engine or with the stream's derived inputs: it reads the
raw records (movement-state codes, abrupt flags, positions, the appear / disappear events and
the entity classes) and computes, per frame, booleans over ``frames × entities`` and
``frames × entities × entities``, straight from the semantics of ``docs/rule-language.md``
(RTEC's, Artikis et al. 2015):

- an input fluent holds at a frame when the record there says so; a distance is computed from
  the two positions, and NaN (either not tracked) is not within any threshold; thresholds are
  inclusive (``d <= k``, compared as ``d² <= k²`` on whole pixels: exact);
- a simple fluent initiated at frame T starts at T + 1, terminated at T ends at T + 1 (it still
  holds at T); when both happen at T, the end wins. As a recurrence over frames::

      holds[0] = False
      holds[T + 1] = (holds[T] or initiated[T]) and not terminated[T]

  (an initiation at the last frame would start the fluent after the data: no interval);
- a statically determined fluent holds at a frame when all its conditions hold there and no
  ``except`` condition does; several definitions of one class are united frame by frame;
- ordered pairs (``act:precedes``): the first entity's name sorts before the second's;
- a result is the maximal runs of frames where the fluent holds, per argument tuple; a run
  reaching the last frame is open.

The definitions, as evaluated here:

- ``PersonPresent(P)``: initiated by ``Appear(P)``, terminated by ``Disappear(P)``; P a person;
- ``LeavingObject(P, Obj)``: initiated by ``Appear(Obj)`` when ``Inactive(Obj)``,
  ``distance(P, Obj) <= 30`` and ``PersonPresent(P)`` hold at that frame; terminated by
  ``Disappear(Obj)``; P a person, Obj a carried object;
- ``Meeting(P1, P2)``: (``Active(P1)`` or ``Inactive(P1)``) and ``distance <= 25``, except
  ``Running(P2)``; P1 before P2, both persons;
- ``Moving(P1, P2)``: ``Walking(P1)``, ``Walking(P2)``, ``distance <= 34``, except
  ``Abrupt(P1)``, except ``Abrupt(P2)``; P1 before P2, both persons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kg.base.vocab import QS
from kg.synthetic.surveillance import ACTIVE, EX, INACTIVE, RUNNING, WALKING

#: The defined classes, by the short names the tests use.
ACTIVITIES = {
    "person": str(EX.PersonPresent),
    "leaving_object": str(EX.LeavingObject),
    "meeting": str(EX.Meeting),
    "moving": str(EX.Moving),
}

#: Thresholds of the definitions, in pixels.
LEAVING_CLOSE_PX = 30
MEETING_CLOSE_PX = 25
MOVING_CLOSE_PX = 34

Intervals = dict[tuple[str, tuple[str, ...]], list[tuple[int, int, bool]]]


@dataclass
class Inputs:
    """The raw records as per-frame booleans (``n`` frames, ``E`` entities)."""

    names: tuple[str, ...]
    is_person: np.ndarray  # (E,)
    is_object: np.ndarray  # (E,)
    inactive: np.ndarray  # (n, E)
    active: np.ndarray
    walking: np.ndarray
    running: np.ndarray
    abrupt: np.ndarray
    appear: np.ndarray  # (n, E): an Appear event of the entity at the frame
    disappear: np.ndarray
    squared_distance: np.ndarray  # (n, E, E), NaN where either entity is not tracked

    def close(self, threshold_px: float) -> np.ndarray:
        """(n, E, E): the two entities are at most ``threshold_px`` apart (NaN: not close)."""
        return self.squared_distance <= threshold_px**2

    def ordered_persons(self) -> np.ndarray:
        """(E, E): both persons, the first's name before the second's (``act:precedes``)."""
        before = np.array([[a < b for b in self.names] for a in self.names])
        return before & self.is_person[:, None] & self.is_person[None, :]


def inputs(stream) -> Inputs:
    """Read the stream's raw records."""
    n, n_entities = stream.codes.shape
    classes = stream.entities.classes
    appear = np.zeros((n, n_entities), dtype=bool)
    appear[stream.appear[:, 0], stream.appear[:, 1]] = True
    disappear = np.zeros((n, n_entities), dtype=bool)
    disappear[stream.disappear[:, 0], stream.disappear[:, 1]] = True
    pos = stream.positions
    delta = pos[:, :, None, :] - pos[:, None, :, :]
    return Inputs(
        names=stream.entities.names,
        is_person=np.array([c == str(QS.Person) for c in classes]),
        is_object=np.array([c == str(EX.CarriedObject) for c in classes]),
        inactive=stream.codes == INACTIVE,
        active=stream.codes == ACTIVE,
        walking=stream.codes == WALKING,
        running=stream.codes == RUNNING,
        abrupt=stream.abrupt.copy(),
        appear=appear,
        disappear=disappear,
        squared_distance=(delta**2).sum(axis=-1),
    )


def simple_fluent(initiated: np.ndarray, terminated: np.ndarray) -> np.ndarray:
    """Per frame, whether an inertial fluent holds, from per-frame initiations and
    terminations (any shape ``(n, …)``), by RTEC's recurrence (module docstring)."""
    holds = np.zeros_like(initiated)
    for t in range(initiated.shape[0] - 1):
        holds[t + 1] = (holds[t] | initiated[t]) & ~terminated[t]
    return holds


def person(x: Inputs) -> np.ndarray:
    """(n, E): PersonPresent(P)."""
    return simple_fluent(x.appear & x.is_person, x.disappear & x.is_person)


def leaving_object(x: Inputs, present: np.ndarray) -> np.ndarray:
    """(n, E, E): LeavingObject(P, Obj), indexed ``[t, P, Obj]``."""
    roles = x.is_person[:, None] & x.is_object[None, :]
    initiated = (
        x.appear[:, None, :]  # happensAt appear(Obj)
        & x.inactive[:, None, :]  # holdsAt inactive(Obj)
        & x.close(LEAVING_CLOSE_PX)  # holdsAt close(P, Obj) within 30
        & present[:, :, None]  # holdsAt person(P)
        & roles
    )
    terminated = x.disappear[:, None, :] & roles  # happensAt disappear(Obj)
    return simple_fluent(initiated, terminated)


def meeting(x: Inputs) -> np.ndarray:
    """(n, E, E): Meeting(P1, P2), the union of its two definitions."""
    close = x.close(MEETING_CLOSE_PX)
    not_running = ~x.running[:, None, :]  # except running(P2)
    by_active = x.active[:, :, None] & close & not_running
    by_inactive = x.inactive[:, :, None] & close & not_running
    return (by_active | by_inactive) & x.ordered_persons()


def moving(x: Inputs) -> np.ndarray:
    """(n, E, E): Moving(P1, P2)."""
    both_walking = x.walking[:, :, None] & x.walking[:, None, :]
    no_jolt = ~x.abrupt[:, :, None] & ~x.abrupt[:, None, :]  # except abrupt(P1), abrupt(P2)
    return both_walking & x.close(MOVING_CLOSE_PX) & no_jolt & x.ordered_persons()


def runs(holds: np.ndarray) -> list[tuple[int, int, bool]]:
    """The maximal runs ``(begin, end, open)`` of a 1-D boolean array: half-open, open when
    the run reaches the end of the array."""
    n = holds.shape[0]
    edges = np.flatnonzero(np.diff(np.concatenate([[False], holds, [False]]).astype(np.int8)))
    begins, ends = edges[0::2], edges[1::2]
    return [(int(b), int(e), bool(e == n)) for b, e in zip(begins, ends, strict=True)]


def masks(stream) -> dict[str, np.ndarray]:
    """Per activity, the per-frame truth: ``(n, E)`` for person, ``(n, E, E)`` for the pairs."""
    x = inputs(stream)
    present = person(x)
    return {
        "person": present,
        "leaving_object": leaving_object(x, present),
        "meeting": meeting(x),
        "moving": moving(x),
    }


def reference_intervals(stream) -> Intervals:
    """The expected maximal intervals: ``{(class IRI, argument names): [(begin, end, open)]}``,
    for every argument tuple with at least one interval."""
    names = stream.entities.names
    out: Intervals = {}
    for activity, holds in masks(stream).items():
        cls = ACTIVITIES[activity]
        if holds.ndim == 2:
            for p in range(holds.shape[1]):
                if holds[:, p].any():
                    out[cls, (names[p],)] = runs(holds[:, p])
        else:
            for a in range(holds.shape[1]):
                for b in range(holds.shape[2]):
                    if holds[:, a, b].any():
                        out[cls, (names[a], names[b])] = runs(holds[:, a, b])
    return out


def counts(intervals: Intervals) -> dict[str, int]:
    """Intervals per activity (short names)."""
    by_class = {cls: short for short, cls in ACTIVITIES.items()}
    found = dict.fromkeys(ACTIVITIES, 0)
    for (cls, _), ivs in intervals.items():
        found[by_class[cls]] += len(ivs)
    return found
