"""A seeded, synthetic navigation episode with known ground truth (issue #4, the paper's
robot-control example; Suchan & Bhatt 2017).

Floor plan (map frame, metres; footprints, z = 0)::

    y=4 +-----------+                                  +-----------+
        |           |                                  |           |
    y=3 |   room1   +----------------------------------+   room2   |
        |   robot_1 |door_1      corridor2       door_2|           |
    y=1 |           +----------------------------------+           |
    y=0 +-----------+                                  +-----------+
        x=0       x=5 5.2                          13.2 13.4       x=18.4

Room1, corridor2 and room2 are adjacent, separated by 0.2 m walls, each wall with a 1 m
opening (``door_1``, ``door_2``; ``act:Door``). A robot in room1 plans room1 → corridor2 →
room2 (:func:`robot_plan`). Person 1 walks from room1 through the corridor into room2 (the
robot's direction); later person 2 walks from room2 through the corridor into room1 (against
it). 30 Hz, 780 frames (26 s); walking speed 1.4 m/s; persons are 0.5 × 0.5 m footprints.

Ground truth (``trace.ground_truth``):

``"interactions"``
    :class:`~kg.synthetic.kitchen.Occurrence` s: moves_out_of / moves_into / passes of
    each person, and the derived fluent ``act:PassingInPlannedDirection(person_1, corridor2,
    room2)`` (which the shipped definitions derive once the robot plan is given).
``"poss_at"``
    The expected answer of ``poss_at(enter(corridor2), t)`` as segments ``(begin, end, kind,
    persons)`` covering the episode: ``"empty"`` (permitted, nobody inside), ``"excused"``
    (permitted: person 1 inside, passing in the planned direction), ``"blocked"`` (person 2
    inside, walking against the planned direction).
``"phases"``
    The scripted phases (:class:`~kg.synthetic.kitchen.Phase`).

The interval bounds are the frames at which the scripted (noise-free) footprint enters or
leaves a structure, read with the RCC contact tolerance: *inside* (``qs:ProperPart``) from the
first frame the footprint lies within the structure up to the tolerance, *outside*
(``qs:Discrete``) while it overlaps the structure by at most the tolerance. Noise: white
Gaussian jitter of the tracked persons (:data:`PERSON_NOISE_M`), two-frame dropouts (masked)
while they stand still; the map (structures) is exact.
"""

from __future__ import annotations

import itertools

import numpy as np
from shapely.geometry import box

from kg.base.intervals import maximal_intervals
from kg.base.vocab import ACT, QS, map_base
from kg.grounding.rules.permissions import RobotPlan
from kg.grounding.space.distance import DEFAULT_CONTACT_TOLERANCE_M
from kg.synthetic.kitchen import Occurrence, Phase, keyframe_track
from perception.floorplan.model import FloorPlan, Opening, Structure
from perception.trace import Entity, Trace

__all__ = [
    "BUILDING_FRAMES",
    "CONNECTIONS",
    "FRAME_RATE_HZ",
    "MAP_ID",
    "PERSON_NOISE_M",
    "ROUTE",
    "STRUCTURES",
    "WALKING_SPEED_M_S",
    "building_floor_plan",
    "make_navigation_episode",
    "robot_plan",
]

FRAME_RATE_HZ = 30.0
BUILDING_FRAMES = 780
WALKING_SPEED_M_S = 1.4
#: Standard deviation (m) of the white Gaussian jitter of the tracked persons.
PERSON_NOISE_M = 0.01
#: The robot's planned route.
ROUTE = ("room1", "corridor2", "room2")
#: (structure, structure, opening): which structures are connected through which opening.
CONNECTIONS = (("room1", "corridor2", "door_1"), ("corridor2", "room2", "door_2"))

#: name -> (class, (x_lo, y_lo), (x_hi, y_hi))
STRUCTURES = {
    "room1": (ACT.Room, (0.0, 0.0), (5.0, 4.0)),
    "corridor2": (ACT.Corridor, (5.2, 1.0), (13.2, 3.0)),
    "room2": (ACT.Room, (13.4, 0.0), (18.4, 4.0)),
    "door_1": (ACT.Door, (5.0, 1.5), (5.2, 2.5)),
    "door_2": (ACT.Door, (13.2, 1.5), (13.4, 2.5)),
}
#: The map the navigation episode is recorded in (its own named graph, kg.rdf.floorplan).
MAP_ID = "building-1"
_PERSON_HALF = (0.25, 0.25, 0.0)
_ROBOT = ((4.2, 3.2, 0.0), (0.3, 0.3, 0.0))


def _walk(start: int, points: list[tuple[float, float]]) -> list[tuple[int, tuple]]:
    """Keyframes walking through ``points`` at :data:`WALKING_SPEED_M_S` from frame ``start``
    (each leg takes a whole number of frames, the nearest to the walking speed)."""
    keys = [(start, (*points[0], 0.0))]
    frame = start
    for a, b in itertools.pairwise(points):
        frame += round(np.hypot(b[0] - a[0], b[1] - a[1]) / WALKING_SPEED_M_S * FRAME_RATE_HZ)
        keys.append((frame, (*b, 0.0)))
    return keys


_P1_KEYS = _walk(30, [(2.0, 2.2), (16.5, 2.2)])
_P2_KEYS = _walk(420, [(16.5, 0.8), (14.0, 1.8), (2.5, 1.8)])


def building_floor_plan() -> FloorPlan:
    """The building as a floor plan (the map the episode is recorded in): the rooms and the
    corridor as their free-space rectangles, each door as the opening segment along the middle
    of its wall gap, joining the two structures of :data:`CONNECTIONS`. Walls are not modelled
    (the episode needs only the spaces and their connectivity)."""
    structures, openings = [], []
    for name, (cls, lo, hi) in STRUCTURES.items():
        if cls in (ACT.Room, ACT.Corridor):
            kind = "room" if cls == ACT.Room else "corridor"
            structures.append(Structure(name, kind, box(lo[0], lo[1], hi[0], hi[1])))
    for a, b, door in CONNECTIONS:
        _, lo, hi = STRUCTURES[door]
        x = (lo[0] + hi[0]) / 2
        openings.append(Opening(door, (a, b), (x, lo[1]), (x, hi[1])))
    return FloorPlan(structures=tuple(structures), openings=tuple(openings))


def robot_plan() -> RobotPlan:
    """The robot's plan: room1 → corridor2 → room2, followed by ``robot_1``."""
    return RobotPlan(route=ROUTE, robot="robot_1")


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``[begin, end)`` of True."""
    runs = maximal_intervals(mask)
    return list(zip(runs.begin.tolist(), runs.end.tolist(), strict=True))


def _footprint_relation(track: np.ndarray, name: str, tol: float):
    """Noise-free inside / outside masks of a person's footprint against a structure."""
    _, lo, hi = STRUCTURES[name]
    plo = track[:, :2] - _PERSON_HALF[0]
    phi = track[:, :2] + _PERSON_HALF[0]
    lo, hi = np.array(lo), np.array(hi)
    inside = np.all((plo >= lo - tol) & (phi <= hi + tol), axis=1)
    overlap = np.min(np.minimum(phi, hi) - np.maximum(plo, lo), axis=1)
    outside = overlap <= tol  # disconnected or externally connected
    return inside, outside


def _truth(tracks: dict[str, np.ndarray], n: int, tol: float):
    """Ground truth from the scripted walks: each person walks from one room through
    corridor2 into the other room, once."""
    agent, place = str(QS.agent), str(QS.place)
    occ, phases, times = [], [], {}
    walks = {"person_1": ("room1", "room2"), "person_2": ("room2", "room1")}
    for person, (src, dst) in walks.items():
        t = tracks[person]
        (in_src,) = [r for r in _runs(_footprint_relation(t, src, tol)[0]) if r[0] == 0]
        (in_c,) = _runs(_footprint_relation(t, "corridor2", tol)[0])
        (in_dst,) = [r for r in _runs(_footprint_relation(t, dst, tol)[0]) if r[1] == n]
        times[person] = in_c
        phases += [
            Phase(person, f"in {src}", *in_src),
            Phase(person, "through door into corridor2", in_src[1], in_c[0]),
            Phase(person, "in corridor2", *in_c),
            Phase(person, f"through door into {dst}", in_c[1], in_dst[0]),
            Phase(person, f"in {dst}", *in_dst),
        ]
        occ += [
            # moves_out_of = [begin(inside), end(outside)): out of the source for good
            Occurrence(str(ACT.MovesOutOf), ((agent, person), (place, src)), 0, n, True),
            # moves_into = [begin(outside), end(inside)): outside the corridor since frame 0
            Occurrence(str(ACT.MovesInto), ((agent, person), (place, "corridor2")), 0, in_c[1]),
            Occurrence(
                str(ACT.MovesOutOf), ((agent, person), (place, "corridor2")), in_c[0], n, True
            ),
            Occurrence(str(ACT.MovesInto), ((agent, person), (place, dst)), 0, n, True),
            Occurrence(str(ACT.Passes), ((agent, person), (place, "corridor2")), *in_c),
        ]  # fmt: skip
    # person 1 came from room1 and heads for room2, as the plan: passing in planned direction
    roles = ((str(QS.subject), "person_1"), (str(QS.object), "corridor2"))
    roles += ((str(QS.reference), "room2"),)
    occ.append(Occurrence(str(ACT.PassingInPlannedDirection), roles, *times["person_1"]))
    (a, b), (c, d) = times["person_1"], times["person_2"]
    poss = (
        (0, a, "empty", ()),
        (a, b, "excused", ("person_1",)),
        (b, c, "empty", ()),
        (c, d, "blocked", ("person_2",)),
        (d, n, "empty", ()),
    )
    return tuple(occ), poss, tuple(phases)


def make_navigation_episode(
    seed: int = 7, episode_id: str = "navigation-demo", map_id: str | None = MAP_ID
) -> Trace:
    """The navigation episode (the same seed gives the same trace, bit for bit).

    Scripted phases: person 1 stands in room1 [0, 30), walks along y = 2.2 to (16.5, 2.2) in
    room2 (arriving at frame 341) and stands there; person 2 stands in room2 at (16.5, 0.8)
    until frame 420, walks to (14.0, 1.8), then along y = 1.8 to (2.5, 1.8) in room1 (arriving
    at frame 724) and stands there; the robot stands in room1 throughout. The exact frames of
    entering and leaving each structure are in ``ground_truth["phases"]``.

    With a ``map_id``, the structures are the individuals of that map's graph
    (:func:`building_floor_plan` written by :func:`kg.rdf.floorplan.floorplan_lines`): the
    episode refers to them by their map IRIs and does not restate them.
    """
    rng = np.random.default_rng(seed)
    n = BUILDING_FRAMES
    tol = DEFAULT_CONTACT_TOLERANCE_M
    base = None if map_id is None else map_base(map_id)
    entities = [
        Entity(name, str(cls), name.replace("_", " "), iri=None if base is None else base + name)
        for name, (cls, _, _) in STRUCTURES.items()
    ]
    entities += [
        Entity("robot_1", str(QS.Robot), "robot 1"),
        Entity("person_1", str(QS.Person), "person 1"),
        Entity("person_2", str(QS.Person), "person 2"),
    ]
    m = len(entities)
    centres = np.zeros((n, m, 3))
    half = np.zeros((n, m, 3))
    for i, (_, lo, hi) in enumerate(STRUCTURES.values()):
        centres[:, i, :2] = (np.array(lo) + hi) / 2
        half[:, i, :2] = (np.array(hi) - lo) / 2
    k = len(STRUCTURES)
    centres[:, k], half[:, k] = _ROBOT
    tracks = {"person_1": keyframe_track(n, _P1_KEYS), "person_2": keyframe_track(n, _P2_KEYS)}
    for j, name in enumerate(("person_1", "person_2"), start=k + 1):
        centres[:, j], half[:, j] = tracks[name], _PERSON_HALF
    truth, poss, phases = _truth(tracks, n, tol)
    noise = rng.normal(0.0, PERSON_NOISE_M, (n, 2, 2))
    centres[:, k + 1 :, :2] += noise
    valid = np.ones((n, m), dtype=bool)
    # one two-frame dropout of each person while standing still (away from the walk)
    for j, (lo, hi) in ((k + 1, (360, 400)), (k + 2, (100, 380))):
        f = int(rng.integers(lo, hi))
        valid[f : f + 2, j] = False
    return Trace(
        episode_id=episode_id,
        frame_rate=FRAME_RATE_HZ,
        entities=tuple(entities),
        centres=centres,
        half_sizes=half,
        valid=valid,
        description="Person 1 walks from room1 through corridor2 into room2; later person 2 "
        "walks the other way; a robot in room1 plans room1 → corridor2 → room2 (synthetic, "
        "seeded).",
        ground_truth={"interactions": truth, "poss_at": poss, "phases": phases},
    )
