"""From a perception trace to one fact table: the glue trace → calculi → ``Facts`` (issue #4).

A :class:`~perception.trace.Trace` holds every tracked entity as an axis-aligned box over time
(a point is a box of zero extent). This module chooses *which* pairs to relate — never all pairs
blindly, but the pair groups a :class:`GroundingSpec` declares by class (hands × objects, objects
× hands, objects × objects, persons × floor-plan structures, …) — computes their relation
series with the calculi of :mod:`kg.grounding` and turns them into one
:class:`~kg.grounding.facts.Facts` table (maximal intervals, :mod:`kg.grounding.time.holds_in`)
with the fact types the shipped definitions (``ontology/activities.ttl`` section 6) need, plus
the :class:`~kg.grounding.facts.EntityTable`. :func:`ground_episode` then runs the interaction
definitions and, given a robot plan, the permissions.

Fact types produced, per pair group (flags of :class:`PairGroup`)
-----------------------------------------------------------------
``rcc``
    The eight RCC-8 base relations (``qs:DisconnectedFrom`` … ) of
    :func:`kg.grounding.space.rcc.relate_boxes`, and the derived unions ``qs:Contact``,
    ``qs:Discrete``, ``qs:Overlap``, ``qs:ProperPart``, ``qs:PartOf``, each with its own maximal
    intervals (not fragments).
``touches``
    ``qs:Touches`` (= ``qs:Contact`` between a body part and a physical object): the same
    contact codes, as facts of their own, so that a reach_for is grounded in a touch.
``approaching``
    ``qs:Approaching`` (:func:`kg.grounding.space.motion.approaching`), **masked by contact**:
    a pair in RCC contact (any relation but dc) is not approaching, since the gap cannot shrink
    any further. Without this, the centred smoothing window makes the approach run on for half
    a window into the touch (Allen *overlaps*), and the paper's ``meets(approach, touch)`` of
    reach_for could never hold on sensed data.
``attached``
    ``qs:Attached`` (:func:`kg.grounding.space.motion.attached`), subject the object, object
    the hand (``attached(O, hand)`` in pick_up, put_down, pass_over).
``support``
    The pairs are also *supports* for the vertical motion of their subjects (below).

Unary vertical motion (:class:`VerticalGroup`): ``act:MovingUp`` / ``act:MovingDown`` of each
entity of the group's classes: the smoothed vertical velocity
(:func:`kg.grounding.space.kinematics.velocity`, the least-squares slope over
``smoothing_frames``, axis z of the map frame) above ``vertical_speed_m_s`` / below
``-vertical_speed_m_s``. An entity **resting on a support** (in
RCC contact, within a support pair group, with an entity whose top face is at most the contact
tolerance above its bottom face) is not moving down: that makes put_down's ``meets(lower,
support)`` exact instead of overlapping the contact by the smoothing half-window.

Noise handling (:class:`NoiseParams`, per group, separately for the contact and the motion
relations): ``close_gaps_frames`` closes gaps of at most that many frames (a contact that
flickers off for two frames, or two frames of missed detections, is one contact);
``min_frames`` drops closed intervals shorter than that (spurious motion from jitter). Masked
samples (``trace.valid`` False) are ``UNKNOWN`` in every calculus and never hold, so they never
produce a fact; short runs of them are gaps like others.

Fact ids are unique across all calculi: each block continues the numbering of the previous.

Example
-------
>>> from kg.synthetic.kitchen import make_kitchen_episode
>>> entities, facts, evaluation, _ = ground_episode(make_kitchen_episode(seed=1))
>>> len(evaluation.of_type("https://w3id.org/scenekg/ontology/activities#ReachFor"))
3
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from kg.base.vocab import ACT, QS
from kg.grounding.facts import EntityTable, Facts
from kg.grounding.geometry import Boxes, check_nonneg
from kg.grounding.rules.interactions import (
    Evaluation,
    RuleSet,
    concat_facts,
    evaluate,
    load_definitions,
)
from kg.grounding.rules.permissions import PermissionResult, RobotPlan, poss_at
from kg.grounding.rules.quantities import QuantitySeries
from kg.grounding.space import motion, rcc
from kg.grounding.space.kinematics import velocity
from kg.grounding.time.holds_in import fact_types_for, holds_in, holds_in_single
from kg.grounding.vocabulary import UNKNOWN, members, rcc8
from perception.trace import Trace

__all__ = [
    "DEFAULT_SPEC",
    "GroundingSpec",
    "MotionParams",
    "NoiseParams",
    "PairGroup",
    "VerticalGroup",
    "distance_series",
    "entity_table",
    "ground_episode",
    "ground_trace",
    "select_pairs",
]

_R8 = rcc8()
#: Derived RCC relations given their own maximal intervals.
DERIVED_RCC: tuple[str, ...] = rcc.DERIVED_IRIS
_CONTACT_CODES = members(_R8, str(QS.Contact))
_DC = _R8.code("dc")


@dataclass(frozen=True)
class NoiseParams:
    """Noise handling of ``holds-in`` (:func:`kg.grounding.time.holds_in.holds_in`).

    ``close_gaps_frames``: gaps (frames not holding, known or masked) of at most this many
    frames are closed. ``min_frames``: closed intervals shorter than this are dropped (open
    ones, still holding at the end of the data, are kept).
    """

    min_frames: int = 1
    close_gaps_frames: int = 2


@dataclass(frozen=True)
class MotionParams(motion.Params):
    """The motion relations' parameters for one pair group: :class:`kg.grounding.space.motion.
    Params` (every field, checked the same way) with the defaults for hands and handled
    objects, and ``vertical_speed_m_s`` (m/s, >= 0), the vertical speed of moving up / down.

    The defaults suit hands and handled objects (0.3-0.5 m/s, millimetre jitter): a short
    window, so that a motion that starts or stops at frame f is seen to start or stop there
    (within a frame), with thresholds between 0.2 and 0.5 of the speed. The grounding sets
    ``frame_rate_hz`` from the trace and ``contact_tolerance_m`` from the spec.

    >>> MotionParams().moving_speed_m_s, WALKING.smoothing_frames
    (0.1, 9)
    """

    smoothing_frames: int = 5
    moving_speed_m_s: float = 0.1
    approach_speed_m_s: float = 0.1
    vertical_speed_m_s: float = 0.12

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(
            self, "vertical_speed_m_s", check_nonneg("vertical_speed_m_s", self.vertical_speed_m_s)
        )


#: Motion parameters for walking people (about 1.4 m/s, centimetre jitter).
WALKING = MotionParams(smoothing_frames=9, moving_speed_m_s=0.3, approach_speed_m_s=0.3)


@dataclass(frozen=True)
class PairGroup:
    """A declared choice of pairs: every entity of a ``subjects`` class (subclass closure in the
    ontology) with every other entity of an ``objects`` class, in that order (subject, object).

    ``same_whole``: also pair entities that are parts of the same whole or of each other
    (default False: a person's hand is not related to that person's other parts).
    """

    name: str
    subjects: tuple[str, ...]
    objects: tuple[str, ...]
    rcc: bool = True
    touches: bool = False
    approaching: bool = False
    attached: bool = False
    support: bool = False
    motion: MotionParams = field(default_factory=MotionParams)
    noise: NoiseParams = field(default_factory=NoiseParams)
    motion_noise: NoiseParams = field(default_factory=lambda: NoiseParams(3, 2))
    same_whole: bool = False


@dataclass(frozen=True)
class VerticalGroup:
    """Unary ``act:MovingUp`` / ``act:MovingDown`` of every entity of ``classes``."""

    name: str
    classes: tuple[str, ...]
    motion: MotionParams = field(default_factory=MotionParams)
    noise: NoiseParams = field(default_factory=lambda: NoiseParams(3, 2))


@dataclass(frozen=True)
class GroundingSpec:
    """What to ground: the pair groups, the vertical-motion groups and the contact tolerance
    (m) of RCC (:data:`kg.grounding.space.distance.DEFAULT_CONTACT_TOLERANCE_M`)."""

    pairs: tuple[PairGroup, ...]
    vertical: tuple[VerticalGroup, ...] = ()
    contact_tolerance_m: float = rcc.DEFAULT_CONTACT_TOLERANCE_M


_HAND, _OBJECT = str(ACT.Hand), str(QS.PhysicalObject)
_AGENTS = (str(QS.Person), str(QS.Robot))
_SPACES = (str(ACT.Room), str(ACT.Corridor))

#: The default choice: hands × objects (contact, touches, approaching), objects × hands
#: (attached), objects × objects (contact, support), persons and robots × rooms and corridors
#: (contact, approaching; walking speeds), vertical motion of objects.
DEFAULT_SPEC = GroundingSpec(
    pairs=(
        PairGroup("hand-object", (_HAND,), (_OBJECT,), touches=True, approaching=True),
        PairGroup("object-hand", (_OBJECT,), (_HAND,), rcc=False, attached=True),
        PairGroup("object-object", (_OBJECT,), (_OBJECT,), support=True),
        PairGroup("agent-structure", _AGENTS, _SPACES, approaching=True, motion=WALKING),
    ),
    vertical=(VerticalGroup("objects", (_OBJECT,)),),
)


# --------------------------------------------------------------------------------------------
# entities and pairs
# --------------------------------------------------------------------------------------------


def entity_table(trace: Trace) -> EntityTable:
    """The trace's entities as an :class:`EntityTable` (names, class IRIs, part-of index)."""
    names = tuple(e.name for e in trace.entities)
    part_of = np.array(
        [names.index(e.part_of) if e.part_of else -1 for e in trace.entities], dtype=np.int64
    )
    return EntityTable(names, tuple(e.class_iri for e in trace.entities), part_of)


def _class_mask(entities: EntityTable, classes: tuple[str, ...], rules: RuleSet) -> np.ndarray:
    below = set().union(*(rules.ontology.closure(c) for c in classes))
    return np.array([c in below for c in entities.classes], dtype=bool)


def _wholes(entities: EntityTable) -> list[set[int]]:
    """Each entity with all the entities it is part of (transitively)."""
    out = []
    for i in range(len(entities.names)):
        chain, j = {i}, int(entities.part_of[i])
        while j >= 0 and j not in chain:
            chain.add(j)
            j = int(entities.part_of[j])
        out.append(chain)
    return out


def select_pairs(group: PairGroup, entities: EntityTable, rules: RuleSet) -> np.ndarray:
    """The ``(n_pairs, 2)`` (subject, object) entity indices of a pair group, in (subject,
    object) order: subjects of the group's classes × objects of its classes, never an entity
    with itself, and (unless ``same_whole``) never two parts of one whole."""
    subj = np.flatnonzero(_class_mask(entities, group.subjects, rules))
    obj = np.flatnonzero(_class_mask(entities, group.objects, rules))
    wholes = _wholes(entities)
    pairs = [
        (int(s), int(o))
        for s in subj
        for o in obj
        if s != o and (group.same_whole or not (wholes[s] & wholes[o]))
    ]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def trace_boxes(trace: Trace) -> Boxes:
    """The trace as one :class:`Boxes` set (3D, map frame), masked where ``valid`` is False."""
    names = tuple(e.name for e in trace.entities)
    return Boxes.from_centres(trace.centres, trace.half_sizes, trace.valid, names)


# --------------------------------------------------------------------------------------------
# grounding
# --------------------------------------------------------------------------------------------


class _Builder:
    """Fact blocks with consecutive ids."""

    def __init__(self) -> None:
        self.blocks: list[Facts] = []
        self.next_id = 0

    def add(self, facts: Facts) -> None:
        if len(facts):
            self.blocks.append(facts)
            self.next_id = int(facts.fact_id.max()) + 1

    def facts(self) -> Facts:
        if not self.blocks:
            return holds_in(np.zeros((0, 0), np.int8), {str(QS.Contact): {1}}, np.zeros((0, 2)))
        return concat_facts(*self.blocks)


def _noise(n: NoiseParams) -> dict[str, int]:
    return {"min_frames": n.min_frames, "close_gaps_frames": n.close_gaps_frames}


def ground_trace(
    trace: Trace,
    spec: GroundingSpec = DEFAULT_SPEC,
    *,
    rules: RuleSet | None = None,
) -> tuple[EntityTable, Facts]:
    """Relation series of the declared pairs → one fluent fact table.

    Parameters
    ----------
    trace : Trace
        Entities with classes and box geometry over time (``valid`` False = masked).
    spec : GroundingSpec
        The pair groups and vertical-motion groups to ground (default :data:`DEFAULT_SPEC`).
    rules : RuleSet, optional
        For the class hierarchy (subclass closure); default the shipped definitions.

    Returns
    -------
    (EntityTable, Facts)
        Fact ids are unique and consecutive over all calculi.
    """
    rules = rules if rules is not None else load_definitions()
    entities = entity_table(trace)
    boxes = trace_boxes(trace)
    tol = spec.contact_tolerance_m
    out = _Builder()
    rcc_types = fact_types_for(_R8)
    rcc_types.update({iri: members(_R8, iri) for iri in DERIVED_RCC})
    support_codes: list[tuple[np.ndarray, np.ndarray]] = []
    for group in spec.pairs:
        pairs = select_pairs(group, entities, rules)
        if pairs.shape[0] == 0:
            continue
        codes = None
        if group.rcc or group.touches or group.approaching or group.support:
            codes = rcc.relate_boxes(boxes, boxes, pairs, contact_tolerance_m=tol)
        if group.rcc:
            out.add(
                holds_in(codes, rcc_types, pairs, first_fact_id=out.next_id, **_noise(group.noise))
            )
        if group.touches:
            touch_types = {str(QS.Touches): _CONTACT_CODES}
            out.add(
                holds_in(
                    codes, touch_types, pairs, first_fact_id=out.next_id, **_noise(group.noise)
                )
            )
        m = group.motion
        if group.approaching:
            a = motion.approaching(boxes, pairs, params=replace(m, frame_rate_hz=trace.frame_rate))
            a[(a == 1) & (codes != _DC) & (codes != UNKNOWN)] = 0  # in contact: not approaching
            out.add(
                holds_in_single(
                    a, str(QS.Approaching), pairs, first_fact_id=out.next_id,
                    **_noise(group.motion_noise),
                )
            )  # fmt: skip
        if group.attached:
            a = motion.attached(
                boxes,
                pairs,
                params=replace(m, contact_tolerance_m=tol, frame_rate_hz=trace.frame_rate),
            )
            out.add(
                holds_in_single(
                    a, str(QS.Attached), pairs, first_fact_id=out.next_id,
                    **_noise(group.motion_noise),
                )
            )  # fmt: skip
        if group.support:
            support_codes.append((pairs, codes))
    for group in spec.vertical:
        idx = np.flatnonzero(_class_mask(entities, group.classes, rules))
        if idx.size == 0:
            continue
        up, down = _vertical(trace, boxes, idx, group.motion, support_codes, tol)
        args = idx[:, None]
        for iri, series in ((ACT.MovingUp, up), (ACT.MovingDown, down)):
            out.add(
                holds_in_single(
                    series, str(iri), args, first_fact_id=out.next_id, **_noise(group.noise)
                )
            )
    return entities, out.facts()


def _vertical(trace, boxes: Boxes, idx, m: MotionParams, support_codes, tol):
    """Moving up / down series (n_frames, len(idx)) int8, moving down masked while resting."""
    vz = velocity(
        boxes.take(idx), smoothing_frames=m.smoothing_frames, frame_rate_hz=trace.frame_rate
    )[..., 2]
    unknown = np.isnan(vz)
    with np.errstate(invalid="ignore"):
        up = (vz > m.vertical_speed_m_s).astype(np.int8)
        down = (vz < -m.vertical_speed_m_s).astype(np.int8)
    resting = np.zeros(vz.shape, dtype=bool)
    column = {int(e): k for k, e in enumerate(idx.tolist())}
    bottom = boxes.lo[..., 2]
    top = boxes.hi[..., 2]
    for pairs, codes in support_codes:
        for p, (s, o) in enumerate(pairs.tolist()):
            if s not in column:
                continue
            touching = (codes[:, p] != _DC) & (codes[:, p] != UNKNOWN)
            below = top[:, o] <= bottom[:, s] + tol
            resting[:, column[s]] |= touching & below
    down[resting] = 0
    up[unknown] = UNKNOWN
    down[unknown] = UNKNOWN
    return up, down


def ground_episode(
    trace: Trace,
    spec: GroundingSpec = DEFAULT_SPEC,
    *,
    rules: RuleSet | None = None,
    plan: RobotPlan | None = None,
) -> tuple[EntityTable, Facts, Evaluation, PermissionResult | None]:
    """Ground a trace and evaluate the interaction (and, with a ``plan``, permission)
    definitions.

    Returns
    -------
    (entities, facts, evaluation, permissions)
        ``facts``: the fluent facts the evaluation ran on (with a plan, including its
        ``act:PlannedPassage`` facts, over the whole episode); ``evaluation``: the derived
        occurrences and their grounding (:func:`kg.grounding.rules.interactions.evaluate`);
        ``permissions``: :func:`kg.grounding.rules.permissions.poss_at` over ``[0, n_frames)``, or
        None without a plan.
    """
    rules = rules if rules is not None else load_definitions()
    entities, facts = ground_trace(trace, spec, rules=rules)
    options = {
        "rate_hz": trace.frame_rate,
        "n_frames": trace.n_frames,
        "quantities": distance_series(trace, spec, entities, rules)
        if _uses_distance(rules)
        else (),
    }
    if plan is None:
        return entities, facts, evaluate(rules, facts, entities, **options), None
    permissions, evaluation, with_plan = poss_at(
        facts, entities, plan, rules=rules, span=(0, trace.n_frames), **options
    )
    return entities, with_plan, evaluation, permissions


def _uses_distance(rules: RuleSet) -> bool:
    return any(
        c.quantity == str(ACT.Distance)
        for d in rules.definitions
        for c in (*d.conditions, *d.excepts)
    )


def distance_series(
    trace: Trace, spec: GroundingSpec, entities: EntityTable, rules: RuleSet
) -> tuple[QuantitySeries, ...]:
    """``act:Distance`` (metres) between the box centres of every pair the spec grounds, for
    definitions with their own distance thresholds (``act:quantity act:Distance``); NaN where
    either box is masked.

    Only the declared pairs are measured (never all pairs): a definition comparing the
    distance of two entities no pair group relates finds no series for them.
    """
    boxes = trace_boxes(trace)
    centre = (boxes.lo + boxes.hi) / 2
    centre[~boxes.valid] = np.nan
    groups = [select_pairs(g, entities, rules) for g in spec.pairs]
    pairs = np.concatenate([p for p in groups if p.shape[0]] or [np.zeros((0, 2), np.int64)])
    if pairs.shape[0] == 0:
        return ()
    pairs = np.unique(pairs, axis=0)
    d = np.linalg.norm(centre[:, pairs[:, 0]] - centre[:, pairs[:, 1]], axis=-1)
    return (QuantitySeries(str(ACT.Distance), d, pairs, "m"),)
