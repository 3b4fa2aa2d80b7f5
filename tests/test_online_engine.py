"""Online episodes (kg/grounding/rules/online_engine.py): window by window equals batch, exactly.

Random relation series for a few hand–object pairs (approaching, then touching, attached while
moving up or down, released) produce reach_for, grasping, pick_up and put_down; a person walks
through the corridor (poss_at). Window boundaries are random and placed exactly on events.
Whatever the windows, ``finish()`` equals the batch pipeline (fluents, interactions with their
grounding, permissions), every occurrence reported final is in the batch result, every fact
reported settled is a batch fact, and permission answers before ``permissions_final_before``
are the batch answers. Intervals are half-open frames (Allen 1983; Suchan & Bhatt 2017).
"""

from __future__ import annotations

import doctest
import functools
import itertools

import numpy as np
import pytest
from factbuilders import entity_table
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kg.base.vocab import ACT, QS
from kg.grounding.rules import online_engine
from kg.grounding.rules.interactions import load_definitions
from kg.grounding.rules.online_engine import (
    OnlineEpisode,
    Stream,
    batch_episode,
    fact_keys,
    fact_rows,
    stream_facts,
)
from kg.grounding.rules.permissions import RobotPlan
from kg.grounding.time.holds_in import fact_types_for
from kg.grounding.vocabulary import rcc8

ENTITIES = {
    "person1": (QS.Person, None),
    "hand1": (ACT.RightHand, "person1"),
    "person2": (QS.Person, None),
    "hand2": (ACT.LeftHand, "person2"),
    "bread": (ACT.BreadSlice, None),
    "cup": (ACT.Cup, None),
    "board": (ACT.ChoppingBoard, None),
    "person3": (QS.Person, None),
    "room1": (ACT.Room, None),
    "corridor2": (ACT.Corridor, None),
    "room2": (ACT.Room, None),
}
NAMES = tuple(ENTITIES)
TABLE = entity_table(ENTITIES)
PLAN = RobotPlan(("room1", "corridor2", "room2"), robot=None)
ENTER = str(ACT.Enter)
RCC = rcc8()
DC, EC, PO, NTPP = (RCC.code(s) for s in ("dc", "ec", "po", "ntpp"))


def ix(*names):
    return [NAMES.index(n) for n in names]


#: hand–object pairs that act (rcc, approach and attached streams use them)
HAND_PAIRS = [("hand1", "bread"), ("hand1", "cup"), ("hand2", "bread")]
OBJECTS = ["bread", "cup"]
STRUCTURES = ["room1", "corridor2", "room2"]


@functools.cache
def rules():
    return load_definitions()


def streams(min_frames: int = 1, gaps: int = 0) -> dict[str, Stream]:
    rcc_pairs = (
        [ix(h, o) for h, o in HAND_PAIRS]
        + [ix(o, "board") for o in OBJECTS]
        + [ix("person3", s) for s in STRUCTURES]
    )
    contact = {str(QS.Contact): [s for s in ("ec", "po", "tpp", "ntpp", "tppi", "ntppi", "eq")]}
    noise = dict(min_frames=min_frames, close_gaps_frames=gaps)
    return {
        "rcc": Stream(fact_types_for(RCC, contact), np.array(rcc_pairs), **noise),
        "approach": Stream(
            {str(QS.Approaching): {1}},
            np.array([ix(h, o) for h, o in HAND_PAIRS] + [ix("person3", "room2")]),
            **noise,
        ),
        "attached": Stream(
            {str(QS.Attached): {1}}, np.array([ix(o, h) for h, o in HAND_PAIRS]), **noise
        ),
        "moving": Stream(
            {str(ACT.MovingUp): {1}, str(ACT.MovingDown): {2}},
            np.array([ix(o) for o in OBJECTS]),
            **noise,
        ),
    }


def generate(rng: np.random.Generator, n_frames: int, jitter: float) -> dict[str, np.ndarray]:
    """Scripted episodes with jitter: per hand–object pair a sequence of phases (idle,
    approaching, touching, holding and lifting or lowering onto the board, released); the
    person walks room1 → corridor2 → room2 or back, approaching room2 for a while."""
    n_h = len(HAND_PAIRS)
    rcc = np.full((n_frames, n_h + len(OBJECTS) + 3), DC, dtype=np.int8)
    approach = np.zeros((n_frames, n_h + 1), dtype=np.int8)
    attached = np.zeros((n_frames, n_h), dtype=np.int8)
    moving = np.zeros((n_frames, len(OBJECTS)), dtype=np.int8)
    for k, (_, obj) in enumerate(HAND_PAIRS):
        o = OBJECTS.index(obj)
        f = 0
        while f < n_frames:
            phase = rng.choice(["idle", "reach", "grasp", "hold"], p=[0.3, 0.3, 0.2, 0.2])
            d = int(rng.integers(1, 25))
            if phase == "idle":
                f += d
                continue
            approach[f : f + d, k] = 1  # approaching, then touching from the next frame
            f += d
            touch = int(rng.integers(1, 30))
            rcc[f : f + touch, k] = rng.choice([EC, PO])
            if phase == "hold":
                a0 = f + int(rng.integers(0, 3))
                attached[a0 : f + touch, k] = 1
                lift = int(rng.integers(1, max(2, touch)))
                code = rng.choice([1, 2])
                moving[a0 : a0 + lift, o] = code
                if code == 2:  # lowered onto the board
                    rcc[a0 + lift : a0 + lift + 20, n_h + o] = EC
            f += touch
    # the person: room1, corridor2, room2 (or reversed), approaching room2 sometimes
    order = [0, 1, 2] if rng.random() < 0.6 else [2, 1, 0]
    cuts = np.sort(rng.integers(0, n_frames + 1, 2))
    bounds = [0, int(cuts[0]), int(cuts[1]), n_frames]
    for s, (b, e) in zip(order, itertools.pairwise(bounds), strict=True):
        rcc[b:e, n_h + len(OBJECTS) + s] = NTPP
    a = np.sort(rng.integers(0, n_frames + 1, 2))
    approach[a[0] : a[1], n_h] = 1
    # jitter: single frames flipped or unknown
    for arr, values in ((rcc, [DC, EC, -1]), (approach, [0, 1, -1]), (attached, [0, 1])):
        flip = rng.random(arr.shape) < jitter
        arr[flip] = rng.choice(values, size=int(flip.sum()))
    return {"rcc": rcc, "approach": approach, "attached": attached, "moving": moving}


def events(codes: dict[str, np.ndarray]) -> list[int]:
    """Frames where some code changes (a run begins or ends there)."""
    out = set()
    for c in codes.values():
        out.update((np.flatnonzero((c[1:] != c[:-1]).any(axis=1)) + 1).tolist())
    return sorted(out)


def run(codes, cuts, ss, plan=PLAN):
    n = next(iter(codes.values())).shape[0]
    episode = OnlineEpisode(rules(), TABLE, ss, plan=plan)
    snaps = []
    for b, e in itertools.pairwise([0, *sorted(set(cuts)), n]):
        snaps.append(episode.push({k: c[b:e] for k, c in codes.items()}))
    return snaps, episode.finish()


def frame_kinds(permission, hi: int) -> list[str]:
    out = []
    for s in permission.segments:
        out += [s.kind] * (min(s.end, hi) - max(s.begin, 0))
        if s.end >= hi:
            break
    return out[:hi]


def check_against_batch(codes, cuts, ss) -> tuple[list, object]:
    facts, evaluation, permissions = batch_episode(rules(), TABLE, ss, codes, plan=PLAN)
    snaps, final = run(codes, cuts, ss)
    # the end of the stream: identical to batch, row for row, ids and grounding included
    for name in ("type", "args", "begin", "end", "open_end", "fact_id"):
        assert np.array_equal(getattr(final.facts, name), getattr(facts, name)), name
        assert np.array_equal(
            getattr(final.evaluation.derived, name), getattr(evaluation.derived, name)
        ), name
    assert final.facts.types == facts.types
    g1, g2 = final.evaluation.grounding, evaluation.grounding
    for name in ("derived", "source", "condition"):
        assert np.array_equal(getattr(g1, name), getattr(g2, name)), name
    assert final.evaluation.definition_of == evaluation.definition_of
    assert [(s.begin, s.end, s.kind, s.blocking, s.excusing, s.who) for s in
            final.permissions.get(ENTER, "corridor2").segments] == [
        (s.begin, s.end, s.kind, s.blocking, s.excusing, s.who)
        for s in permissions.get(ENTER, "corridor2").segments
    ]  # fmt: skip
    # along the way: what was called final is final
    batch_facts = set(fact_keys(facts))
    batch_derived = set(fact_keys(evaluation.derived))
    batch_kinds = frame_kinds(permissions.get(ENTER, "corridor2"), facts.end.max(initial=0))
    reported = []
    for snap in snaps:
        keys = fact_keys(snap.facts)
        assert {keys[i] for i in np.flatnonzero(snap.fact_settled)} <= batch_facts
        d = fact_keys(snap.evaluation.derived)
        finals = {d[i] for i in snap.final_rows.tolist()}
        assert finals <= batch_derived, finals - batch_derived
        reported += [d[i] for i in snap.new_final.tolist()]
        z = snap.permissions_final_before
        assert 0 <= z <= snap.frames_seen
        if z:
            online_kinds = frame_kinds(snap.permissions.get(ENTER, "corridor2"), z)
            assert online_kinds == batch_kinds[:z]
    reported += [fact_keys(final.evaluation.derived)[i] for i in final.new_final.tolist()]
    assert sorted(reported) == sorted(fact_keys(evaluation.derived))  # each reported once
    return snaps, evaluation


@st.composite
def scenarios(draw):
    n_frames = draw(st.integers(1, 160))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    codes = generate(rng, n_frames, draw(st.sampled_from([0.0, 0.01, 0.05])))
    ev = events(codes)
    on_events = draw(st.lists(st.sampled_from(ev), max_size=8)) if ev else []
    near = [f + d for f in on_events for d in draw(st.lists(st.sampled_from([-1, 1]), max_size=1))]
    random_cuts = draw(st.lists(st.integers(1, max(1, n_frames - 1)), max_size=5))
    cuts = [c for c in on_events + near + random_cuts if 0 < c < n_frames]
    return codes, cuts


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(), st.integers(1, 3), st.integers(0, 2))
def test_online_equals_batch(scenario, min_frames, gaps):
    codes, cuts = scenario
    check_against_batch(codes, cuts, streams(min_frames, gaps))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 400), st.integers(1, 3))
def test_stream_facts_on_threads_equal_one_thread(seed, n_frames, workers):
    codes = generate(np.random.default_rng(seed), n_frames, 0.02)
    ss = streams(2, 1)
    one, many = stream_facts(ss, codes, workers=1), stream_facts(ss, codes, workers=workers)
    assert one.types == many.types
    for name in ("type", "args", "begin", "end", "open_end", "fact_id"):
        assert np.array_equal(getattr(one, name), getattr(many, name)), name
    assert np.array_equal(one.fact_id, np.arange(len(one)))  # consecutive over the streams
    per_stream = [len(stream_facts({k: s}, codes, workers=1)) for k, s in ss.items()]
    assert len(one) == sum(per_stream) > 0


def test_stream_facts_refuses_streams_of_different_lengths():
    codes = generate(np.random.default_rng(0), 50, 0.0)
    codes["moving"] = codes["moving"][:49]
    with pytest.raises(ValueError, match="'moving' has 49 frames, expected 50"):
        stream_facts(streams(), codes)


def test_generator_produces_the_interactions():
    """The random scripts do exercise the definitions (else the property test is vacuous)."""
    seen = set()
    for seed in range(15):
        codes = generate(np.random.default_rng(seed), 160, 0.01)
        _, evaluation, _ = batch_episode(rules(), TABLE, streams(), codes, plan=PLAN)
        seen |= {evaluation.derived.types[t] for t in evaluation.derived.type.tolist()}
    for cls in ("ReachFor", "Grasping", "PickUp", "PutDown", "PassingInPlannedDirection"):
        assert str(ACT[cls]) in seen, cls


def test_every_frame_a_window_and_cuts_on_all_events():
    rng = np.random.default_rng(7)
    codes = generate(rng, 120, 0.02)
    ss = streams(2, 1)
    check_against_batch(codes, list(range(1, 120)), ss)
    check_against_batch(codes, events(codes), ss)


def one_pair_reach(approach_end: int, touch_end: int, n: int):
    """hand1 approaches the bread on [2, approach_end) and touches it on [approach_end,
    touch_end); everything else idle."""
    codes = generate(np.random.default_rng(0), n, 0.0)
    for c in codes.values():
        c[:] = 0
    codes["rcc"][:] = DC
    codes["rcc"][:, len(HAND_PAIRS) + len(OBJECTS)] = NTPP  # person3 stays in room1
    codes["approach"][2:approach_end, 0] = 1
    codes["rcc"][approach_end:touch_end, 0] = EC
    return codes


@pytest.mark.parametrize("cut", [9, 10, 11, 29, 30, 31])
def test_reach_for_across_a_boundary_on_its_events(cut):
    """Approach [2, 10) meets touch [10, 30): boundaries on the meets frame and on the end."""
    codes = one_pair_reach(10, 30, 50)
    snaps, _ = check_against_batch(codes, [cut], streams())
    first, second = snaps
    reach = str(ACT.ReachFor)
    d = second.evaluation.derived
    rows = [i for i in second.final_rows.tolist() if d.types[d.type[i]] == reach]
    assert [(int(d.begin[i]), int(d.end[i])) for i in rows] == [(2, 30)]
    if cut <= 30:  # the touch is still going on at the first boundary: not final yet
        d1 = first.evaluation.derived
        assert not any(d1.types[d1.type[i]] == reach for i in first.final_rows.tolist())


def test_open_at_the_end_stays_open():
    codes = one_pair_reach(10, 50, 50)  # touching until the last frame
    snaps, final = run(codes, [10, 25], streams())
    d = final.evaluation.derived
    reach = [i for i in range(len(d)) if d.types[d.type[i]] == str(ACT.ReachFor)]
    assert [(int(d.begin[i]), int(d.end[i]), bool(d.open_end[i])) for i in reach] == [(2, 50, True)]
    touch = [
        r for r in fact_rows(final.facts) if r[0] == str(QS.ExternallyConnectedTo) and r[2] == 10
    ]
    assert touch == [(str(QS.ExternallyConnectedTo), (1, 4, -1, -1), 10, 50, True)]
    assert not snaps[-1].occurrence_final[reach].any()


def test_permissions_become_final_behind_the_stream():
    """The person walks through the corridor in the planned direction; early answers are
    final while the stream goes on, and they are the batch answers."""
    n = 300
    codes = one_pair_reach(10, 30, n)
    person = len(HAND_PAIRS) + len(OBJECTS)
    codes["rcc"][:, person : person + 3] = DC
    codes["rcc"][0:100, person] = NTPP
    codes["rcc"][100:200, person + 1] = NTPP
    codes["rcc"][200:300, person + 2] = NTPP
    codes["approach"][120:180, len(HAND_PAIRS)] = 1
    snaps, _ = check_against_batch(codes, list(range(30, n, 30)), streams())
    assert snaps[-1].permissions_final_before >= 200
    answer = snaps[-1].permissions.poss_at(ENTER, "corridor2", 150)
    assert answer.permitted and answer.kind == "excused"
    assert not snaps[-1].permissions.poss_at(ENTER, "corridor2", 110).permitted


def test_empty_windows_and_misuse():
    ss = streams()
    episode = OnlineEpisode(rules(), TABLE, ss, plan=PLAN)
    empty = {k: np.zeros((0, len(s.args)), dtype=np.int8) for k, s in ss.items()}
    snap = episode.push(empty)
    assert snap.frames_seen == 0 and len(snap.evaluation.derived) == 0
    with pytest.raises(ValueError, match="missing"):
        episode.push({"rcc": empty["rcc"]})
    bad = dict(empty, rcc=np.zeros((3, len(ss["rcc"].args)), dtype=np.int8))
    with pytest.raises(ValueError, match="disagree"):
        episode.push(bad)
    episode.finish()
    with pytest.raises(RuntimeError):
        episode.push(empty)
    with pytest.raises(RuntimeError):
        episode.finish()
    with pytest.raises(ValueError, match="at least one stream"):
        OnlineEpisode(rules(), TABLE, {})


def test_forward_bounded_analysis():
    r = rules()
    by = {d.defines: d for d in r.definitions}
    assert online_engine._forward_bounded(by[str(ACT.PassingInPlannedDirection)])
    assert online_engine._forward_bounded(by[str(ACT.Grasping)])
    assert not online_engine._forward_bounded(by[str(ACT.ReachFor)])  # begins before the touch
    assert not online_engine._forward_bounded(by[str(ACT.PutDown)])
    assert online_engine._permissions_forward_bounded(r)


def test_docstring_examples_run():
    assert doctest.testmod(online_engine).failed == 0
