"""A seeded, synthetic kitchen episode with known ground truth.

:func:`make_kitchen_episode`: the paper's "making a sandwich" example with a second
person. 30 Hz, 450 frames (15 s). Person 1 reaches for a slice of bread, picks it up, moves the
hand with the bread to the chopping board and puts it down; then picks up a cup and passes it
over to person 2, who puts it down on the table. Ground truth of the *interactions* (type,
participants by role, interval ``[begin, end)`` in frames) is written down from the scripted
phases (:data:`KITCHEN_PHASES`, the table in :func:`make_kitchen_episode`), not computed.

Geometry: axis-aligned boxes in the map frame (metres, z up); the table top is at z = 0.75 m.
Hands are 8 × 8 × 4 cm boxes, so RCC contact between a hand (``act:RightHand``) and an object
(``qs:PhysicalObject``) is ``qs:Touches``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kg.base.vocab import ACT, QS
from perception.trace import Entity, Trace

__all__ = [
    "BODY_NOISE_M",
    "FRAME_RATE_HZ",
    "HAND_NOISE_M",
    "KITCHEN_FRAMES",
    "KITCHEN_OBJECT_NOISE_M",
    "KITCHEN_PHASES",
    "Occurrence",
    "Phase",
    "keyframe_track",
    "make_kitchen_episode",
]

FRAME_RATE_HZ = 30.0


@dataclass(frozen=True)
class Phase:
    """One scripted phase of an actor: ``[begin, end)`` in frames."""

    actor: str
    name: str
    begin: int
    end: int
    note: str = ""


@dataclass(frozen=True)
class Occurrence:
    """A ground-truth interaction (or derived fluent) occurrence.

    ``type``: class IRI (``act:ReachFor`` …); ``roles``: ``(role IRI, entity name)`` pairs in
    the argument order of the type's definition (``act:roleBinding`` positions); ``begin``,
    ``end``: half-open frame interval; ``open_end``: still holding when the episode ends (then
    ``end`` is the number of frames).
    """

    type: str
    roles: tuple[tuple[str, str], ...]
    begin: int
    end: int
    open_end: bool = False

    @property
    def participants(self) -> tuple[str, ...]:
        return tuple(name for _, name in self.roles)


def keyframe_track(n_frames: int, keys: list[tuple[int, tuple[float, ...]]]) -> np.ndarray:
    """Positions ``(n_frames, 3)``: piecewise linear between keyframes ``(frame, xyz)`` (constant
    velocity per segment), held before the first and after the last. Two keyframes on
    consecutive frames make a one-frame step."""
    frames = np.array([k for k, _ in keys], dtype=np.float64)
    pos = np.array([p for _, p in keys], dtype=np.float64)
    if np.any(np.diff(frames) <= 0):
        raise ValueError("keyframes must be strictly increasing in frame")
    t = np.arange(n_frames, dtype=np.float64)
    return np.stack([np.interp(t, frames, pos[:, d]) for d in range(3)], axis=1)


KITCHEN_FRAMES = 450
#: Standard deviation (m) of the white Gaussian jitter of tracked hands, objects, bodies.
HAND_NOISE_M = 0.0015
KITCHEN_OBJECT_NOISE_M = 0.001
BODY_NOISE_M = 0.005

_TABLE = ((0.0, 0.0, 0.375), (0.60, 0.40, 0.375))
_BOARD_BOX = ((-0.20, 0.0, 0.765), (0.15, 0.10, 0.015))
_BREAD_HALF_K = (0.06, 0.05, 0.015)
_CUP_HALF = (0.04, 0.04, 0.05)
_HAND_HALF = (0.04, 0.04, 0.02)

_B0 = np.array([0.25, 0.10, 0.765])  # bread on the table
_B_ON_BOARD = np.array([-0.20, 0.0, 0.795])
_C0 = np.array([0.35, -0.20, 0.80])  # cup on the table
_HANDOVER = np.array([0.10, 0.05, 0.896])  # cup held between the two persons
_C_DOWN = np.array([0.10, 0.25, 0.80])  # where person 2 puts the cup
_ON_BREAD = np.array([0.0, 0.0, 0.035])  # hand centre - bread centre while holding (on top)
_CUP_SIDE_1 = np.array([0.0, -0.08, 0.01])  # person 1's hand on the cup's -y face
_CUP_SIDE_2 = np.array([0.0, 0.08, 0.01])  # person 2's hand on the cup's +y face

#: The scripted phases of :func:`make_kitchen_episode` (frames, half-open). Hand motions are
#: at constant speed (0.35-0.45 m/s) between keyframes; contacts begin where the hand or object
#: comes within the 2 cm contact tolerance (the last step of 1.2-1.5 cm), and end with a 3 cm
#: step of the hand (release).
KITCHEN_PHASES: tuple[Phase, ...] = (
    Phase("person_1", "rest", 0, 30, "right hand held 28 cm above the bread"),
    Phase("person_1", "reach for bread", 30, 49, "straight to the top of the bread; touch from 48"),
    Phase("person_1", "grasp bread", 49, 70, "hand on the bread, still"),
    Phase("person_1", "lift bread", 70, 80, "hand and bread 12 cm straight up"),
    Phase("person_1", "carry bread", 80, 118, "horizontally to above the chopping board"),
    Phase("person_1", "lower bread", 118, 124, "down onto the board; contact from 123"),
    Phase("person_1", "hold bread on board", 124, 140, "still"),
    Phase("person_1", "release bread", 140, 141, "hand steps 3 cm up"),
    Phase("person_1", "move to cup", 141, 201, "hand up and away, to 20 cm in front of the cup"),
    Phase("person_1", "wait", 201, 220, ""),
    Phase("person_1", "reach for cup", 220, 234, "to the cup's side; touch from 233"),
    Phase("person_1", "grasp cup", 234, 250, "still"),
    Phase("person_1", "lift cup", 250, 258, "9.6 cm up"),
    Phase("person_1", "carry cup", 258, 287, "to the hand-over point between the persons"),
    Phase("person_1", "hold out cup", 287, 330, "still; person 2 takes hold from 313"),
    Phase("person_1", "release cup", 330, 331, "hand steps 3 cm back"),
    Phase("person_1", "retract", 331, 374, "hand back to rest"),
    Phase("person_1", "rest", 374, 420, ""),
    Phase("person_1", "hand out of view", 420, 450, "right hand no longer tracked (masked)"),
    Phase("person_2", "rest", 0, 270, "right hand beside the body"),
    Phase("person_2", "raise hand", 270, 290, "to 20 cm from the held-out cup"),
    Phase("person_2", "wait", 290, 300, ""),
    Phase("person_2", "reach for cup", 300, 314, "to the cup's other side; touch from 313"),
    Phase("person_2", "hold cup with person 1", 314, 345, "still; person 1 lets go at 330"),
    Phase("person_2", "carry cup", 345, 362, "20 cm towards person 2"),
    Phase("person_2", "lower cup", 362, 369, "onto the table; contact from 368"),
    Phase("person_2", "hold cup on table", 369, 390, "still"),
    Phase("person_2", "release cup", 390, 391, "hand steps 3 cm back"),
    Phase("person_2", "retract", 391, 420, "hand back to rest"),
    Phase("person_2", "rest", 420, 435, ""),
    Phase("person_2", "hand out of view", 435, 450, "right hand no longer tracked (masked)"),
)

#: Frames of the hold phases in which a hand sample may drop out (two frames, seeded); kept
#: clear of motion by more than the smoothing half-window.
_DROPOUT_WINDOWS = (("person_1/right_hand", 54, 64), ("person_1/right_hand", 129, 136),
                    ("person_2/right_hand", 376, 385))  # fmt: skip


def _kitchen_truth() -> tuple[Occurrence, ...]:
    """The interactions of :data:`KITCHEN_PHASES`, by the shipped definitions' reading:

    - reach_for(P, H, O): from the start of the reach (approach) to the end of the touch;
    - grasping(P, H, O): the touch (from the frame the hand is within the contact tolerance);
    - pick_up(P, H, O): from the touch to the end of the upward movement (its last frame + 1:
      the frame the object is first seen still);
    - put_down(P, H, O, S): from the start of the movement with the object (attached) to the
      release;
    - pass_over(P1, P2, O): from the start of P1's movement with the object to the end of P2's
      (the frame after it stops).
    """
    a = ACT
    agent, instr, patient = str(QS.agent), str(QS.instrument), str(QS.patient)
    p1, h1, p2, h2 = "person_1", "person_1/right_hand", "person_2", "person_2/right_hand"

    def occ(t, begin, end, *roles):
        return Occurrence(str(t), tuple((str(r), n) for r, n in roles), begin, end)

    def triple(p, h, o):
        return ((agent, p), (instr, h), (patient, o))

    return (
        # bread: touch [48, 140), lift [70, 80] up, attached from 70
        occ(a.ReachFor, 30, 140, *triple(p1, h1, "bread_1")),
        occ(a.Grasping, 48, 140, *triple(p1, h1, "bread_1")),
        occ(a.PickUp, 48, 81, *triple(p1, h1, "bread_1")),
        occ(a.PutDown, 70, 140, *triple(p1, h1, "bread_1"), (QS.place, "chopping_board_1")),
        # cup by person 1: touch [233, 330), lift [250, 258] up
        occ(a.ReachFor, 220, 330, *triple(p1, h1, "cup_1")),
        occ(a.Grasping, 233, 330, *triple(p1, h1, "cup_1")),
        occ(a.PickUp, 233, 259, *triple(p1, h1, "cup_1")),
        # cup by person 2: touch [313, 390), carried [345, 369]
        occ(a.ReachFor, 300, 390, *triple(p2, h2, "cup_1")),
        occ(a.Grasping, 313, 390, *triple(p2, h2, "cup_1")),
        occ(a.PutDown, 345, 390, *triple(p2, h2, "cup_1"), (QS.place, "table_1")),
        occ(a.PassOver, 250, 370, (agent, p1), (QS.recipient, p2), (patient, "cup_1")),
    )


def make_kitchen_episode(seed: int = 7, episode_id: str = "kitchen-demo") -> Trace:
    """The issue-4 kitchen episode (the same seed gives the same trace, bit for bit).

    Scripted phases: :data:`KITCHEN_PHASES` ::

        person 1  rest [0,30) · reach for bread [30,49) · grasp [49,70) · lift [70,80)
                  · carry [80,118) · lower onto board [118,124) · hold [124,140)
                  · release 140 · move to cup [141,201) · wait · reach for cup [220,234)
                  · grasp [234,250) · lift [250,258) · carry to hand-over point [258,287)
                  · hold out [287,330) · release 330 · retract · hand out of view [420,450)
        person 2  rest [0,270) · raise hand [270,290) · wait · reach for cup [300,314)
                  · hold with person 1 [314,345) · carry [345,362) · lower onto table
                  [362,369) · hold [369,390) · release 390 · retract · hand out of view
                  [435,450)

    ``ground_truth``: ``"interactions"`` — tuple of :class:`Occurrence` (reach_for, grasping,
    pick_up, put_down of the bread; reach_for, grasping, pick_up of the cup by person 1;
    reach_for, grasping, put_down by person 2; pass_over from person 1 to person 2);
    ``"phases"`` — :data:`KITCHEN_PHASES`.

    Noise (seeded): white Gaussian jitter on every centre (:data:`HAND_NOISE_M`,
    :data:`KITCHEN_OBJECT_NOISE_M`, :data:`BODY_NOISE_M`), and one two-frame dropout (masked
    samples) of a hand in each of three hold phases, at a seeded frame. At the end the hands
    leave the tracked volume (masked), so the hand's relations end there (closed), while the
    objects' contacts with their supports stay open.
    """
    rng = np.random.default_rng(seed)
    n = KITCHEN_FRAMES
    entities = (
        Entity("person_1", str(QS.Person), "person 1"),
        Entity("person_1/right_hand", str(ACT.RightHand), "right hand of person 1", "person_1"),
        Entity("person_1/left_hand", str(ACT.LeftHand), "left hand of person 1", "person_1"),
        Entity("person_1/head", str(ACT.Head), "head of person 1", "person_1"),
        Entity("person_2", str(QS.Person), "person 2"),
        Entity("person_2/right_hand", str(ACT.RightHand), "right hand of person 2", "person_2"),
        Entity("bread_1", str(ACT.BreadSlice), "bread slice 1"),
        Entity("chopping_board_1", str(ACT.ChoppingBoard), "chopping board 1"),
        Entity("cup_1", str(ACT.Cup), "cup 1"),
        Entity("table_1", str(ACT.Table), "kitchen table 1"),
    )
    bread = keyframe_track(
        n,
        [(0, _B0), (70, _B0), (80, _B0 + [0, 0, 0.12]), (118, [-0.20, 0.0, 0.885]),
         (124, _B_ON_BOARD)],
    )  # fmt: skip
    cup = keyframe_track(
        n,
        [(0, _C0), (250, _C0), (258, _C0 + [0, 0, 0.096]), (287, _HANDOVER), (345, _HANDOVER),
         (362, _HANDOVER + [0, 0.20, 0]), (369, _C_DOWN)],
    )  # fmt: skip
    rest1 = _B0 + _ON_BREAD + [0.0, -0.05, 0.28]
    ready1 = _C0 + _CUP_SIDE_1 + [0.0, -0.20, 0.0]
    released1 = _B_ON_BOARD + _ON_BREAD + [0.0, 0.0, 0.03]
    let_go1 = _HANDOVER + _CUP_SIDE_1 + [0.0, -0.03, 0.0]
    hand1 = keyframe_track(
        n,
        [(0, rest1), (30, rest1), (49, _B0 + _ON_BREAD), (139, _B_ON_BOARD + _ON_BREAD),
         (140, released1), (170, (0.10, -0.30, 0.95)), (201, ready1), (220, ready1),
         (234, _C0 + _CUP_SIDE_1),
         (329, _HANDOVER + _CUP_SIDE_1), (330, let_go1), (374, (0.30, -0.55, 0.95))],
    )  # fmt: skip
    hand1[49:140] = bread[49:140] + _ON_BREAD
    hand1[234:330] = cup[234:330] + _CUP_SIDE_1
    rest2 = np.array([0.10, 0.60, 0.95])
    ready2 = _HANDOVER + _CUP_SIDE_2 + [0.0, 0.20, 0.0]
    hand2 = keyframe_track(
        n,
        [(0, rest2), (270, rest2), (290, ready2), (300, ready2), (314, _HANDOVER + _CUP_SIDE_2),
         (389, _C_DOWN + _CUP_SIDE_2), (390, _C_DOWN + _CUP_SIDE_2 + [0, 0.03, 0]),
         (420, rest2)],
    )  # fmt: skip
    hand2[314:390] = cup[314:390] + _CUP_SIDE_2

    centres = np.zeros((n, len(entities), 3))
    half = np.zeros_like(centres)
    static = {
        0: ((0.30, -0.80, 1.10), (0.20, 0.12, 0.45)),
        2: ((-0.45, -0.55, 0.95), _HAND_HALF),
        3: ((0.30, -0.80, 1.65), (0.10, 0.10, 0.12)),
        4: ((0.10, 0.95, 1.10), (0.20, 0.12, 0.45)),
        7: _BOARD_BOX,
        9: _TABLE,
    }
    for i, (c, h) in static.items():
        centres[:, i], half[:, i] = c, h
    for i, track, h in ((1, hand1, _HAND_HALF), (5, hand2, _HAND_HALF),
                        (6, bread, _BREAD_HALF_K), (8, cup, _CUP_HALF)):  # fmt: skip
        centres[:, i], half[:, i] = track, h
    sigma = np.array([BODY_NOISE_M, HAND_NOISE_M, HAND_NOISE_M, BODY_NOISE_M, BODY_NOISE_M,
                      HAND_NOISE_M] + [KITCHEN_OBJECT_NOISE_M] * 4)  # fmt: skip
    centres += rng.normal(0.0, 1.0, centres.shape) * sigma[None, :, None]
    valid = np.ones((n, len(entities)), dtype=bool)
    names = [e.name for e in entities]
    for name, lo, hi in _DROPOUT_WINDOWS:
        f = int(rng.integers(lo, hi - 1))
        valid[f : f + 2, names.index(name)] = False
    for name, begin in (("person_1/right_hand", 420), ("person_2/right_hand", 435)):
        valid[begin:, names.index(name)] = False  # the hands leave the tracked volume
    return Trace(
        episode_id=episode_id,
        frame_rate=FRAME_RATE_HZ,
        entities=entities,
        centres=centres,
        half_sizes=half,
        valid=valid,
        description="Person 1 reaches for a slice of bread, picks it up and puts it down on the "
        "chopping board; then picks up a cup and passes it over to person 2, who puts it down "
        "on the table (synthetic, seeded).",
        ground_truth={"interactions": _kitchen_truth(), "phases": KITCHEN_PHASES},
    )
