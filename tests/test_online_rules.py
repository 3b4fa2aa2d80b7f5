"""Online = batch for the rule language's new constructs (docs/rule-language.md): inertia with
instant events and start/end events, holdsAt, a fluent definition with act:except and ordered
pairs, streamed in random windows whose boundaries fall on events."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from kg.grounding.facts import EntityTable
from kg.grounding.rules import OnlineEpisode, Stream, load_definitions
from kg.grounding.rules.interactions import evaluate
from kg.grounding.rules.online_engine import fact_rows, stream_facts

EX = "http://example.org/s#"
RULES = Path(__file__).parent / "data" / "rules" / "online_constructs.ttl"


def _episode(rng: np.random.Generator, n_frames: int, n_persons: int):
    names = tuple(f"p{i}" for i in range(n_persons))
    ents = EntityTable(names, (EX + "Person",) * n_persons, np.full(n_persons, -1))
    args = np.arange(n_persons).reshape(-1, 1)
    # movement state per person: 0 still, 1 walking, 2 running, in runs of 1-15 frames
    state = np.zeros((n_frames, n_persons), np.int64)
    for p in range(n_persons):
        t = 0
        while t < n_frames:
            k = int(rng.integers(1, 16))
            state[t : t + k, p] = rng.choice(3, p=[0.4, 0.4, 0.2])
            t += k
    # isolated appear / disappear events (never on consecutive frames)
    events = np.zeros((n_frames, n_persons), np.int64)
    for p in range(n_persons):
        times = np.sort(rng.choice(np.arange(0, n_frames, 2), size=4, replace=False))
        events[times[::2], p] = 1  # appear
        events[times[1::2], p] = 2  # disappear
    streams = {
        "state": Stream({EX + "Walking": {1}, EX + "Running": {2}}, args, 1, 0),
        "events": Stream({EX + "Appear": {1}, EX + "Disappear": {2}}, args, 1, 0),
    }
    return ents, streams, {"state": state, "events": events}


@pytest.mark.parametrize("seed", range(12))
def test_stream_equals_batch_for_inertia_and_negation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_frames = int(rng.integers(40, 120))
    rules = load_definitions(RULES)
    ents, streams, codes = _episode(rng, n_frames, int(rng.integers(2, 4)))
    batch_facts = stream_facts(streams, codes, workers=1)
    batch = evaluate(rules, batch_facts, ents, n_frames=n_frames)
    assert len(batch.derived), "the episode should derive something"
    # window boundaries: random, and on every event frame of the first person
    cuts = set(rng.integers(1, n_frames, size=int(rng.integers(1, 8))).tolist())
    cuts |= set(np.flatnonzero(codes["events"][:, 0]).tolist())
    bounds = sorted({0, n_frames, *(c for c in cuts if 0 < c < n_frames)})
    online = OnlineEpisode(rules, ents, streams)
    reported = []
    for a, b in itertools.pairwise(bounds):
        snap = online.push({k: v[a:b] for k, v in codes.items()})
        reported += fact_rows(snap.evaluation.derived, snap.new_final)
    final = online.finish()
    assert fact_rows(final.evaluation.derived) == fact_rows(batch.derived)
    # everything reported final on the way is in the batch result, with the same interval
    assert set(reported) <= set(fact_rows(batch.derived))
