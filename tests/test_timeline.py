"""The timeline picture (kg/presentation/timeline.py): rows, links, permissions, a real PNG, bad
input."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from test_online_engine import (
    DC,
    EC,
    HAND_PAIRS,
    NTPP,
    OBJECTS,
    PLAN,
    TABLE,
    one_pair_reach,
    rules,
    streams,
)

from kg.grounding.facts import MAX_ARGS, Facts
from kg.grounding.rules.online_engine import batch_episode
from kg.presentation.timeline import _label, plot_timeline

pytest.importorskip("matplotlib")


def episode():
    n = 300
    codes = one_pair_reach(10, 60, n)
    person = len(HAND_PAIRS) + len(OBJECTS)
    codes["rcc"][:, person : person + 3] = DC
    codes["rcc"][0:100, person] = NTPP
    codes["rcc"][100:200, person + 1] = NTPP
    codes["rcc"][200:300, person + 2] = NTPP
    codes["approach"][150:185, len(HAND_PAIRS)] = 1
    codes["attached"][25:60, 0] = 1
    codes["moving"][30:50, 0] = 1
    codes["rcc"][80:95, 2] = EC
    codes["approach"][70:80, 2] = 1
    return batch_episode(rules(), TABLE, streams(), codes, plan=PLAN)


def test_picture_has_a_row_per_fluent_interaction_and_permission(tmp_path):
    facts, evaluation, permissions = episode()
    path = tmp_path / "timeline.png"
    s = plot_timeline(
        facts, evaluation, TABLE, path, frame_rate=30.0, permissions=permissions, title="t"
    )
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 30_000
    d = evaluation.derived
    interactions = {(d.type[i], tuple(d.args[i])) for i in range(len(d))}
    fluents = {(facts.type[i], tuple(facts.args[i])) for i in range(len(facts))}
    assert s.n_interaction_rows == len(interactions)
    assert s.n_fluent_rows == len(fluents)
    assert s.n_permission_rows == 1
    assert len(s.rows) == len(interactions) + len(fluents) + 1
    assert s.n_links == len(evaluation.grounding.derived)  # every grounding edge is drawn
    assert "act:ReachFor(person1, hand1, bread)" in s.rows
    assert "poss_at act:Enter(corridor2)" in s.rows
    fluent_rows = s.rows[s.n_interaction_rows + 1 :]
    assert list(fluent_rows) == sorted(fluent_rows)


def test_grounding_only_and_type_filter(tmp_path):
    facts, evaluation, _ = episode()
    s = plot_timeline(
        facts, evaluation, TABLE, tmp_path / "g.png", frame_rate=30.0, grounding_only=True
    )
    used = set(evaluation.grounding.source.tolist())
    expected = {_label(facts, i, TABLE) for i in range(len(facts)) if int(facts.fact_id[i]) in used}
    assert set(s.rows[s.n_interaction_rows :]) == expected
    s2 = plot_timeline(
        facts, None, TABLE, tmp_path / "f.png", frame_rate=30.0,
        fluent_types=[facts.types[0]],
    )  # fmt: skip
    assert s2.n_interaction_rows == 0 and s2.n_links == 0
    assert all(r.startswith("qs:DisconnectedFrom") for r in s2.rows)


def test_empty_input_fails_clearly(tmp_path):
    empty = Facts(
        ("x",),
        np.zeros(0, np.int32),
        np.zeros((0, MAX_ARGS), np.int64),
        np.zeros(0, np.int64),
        np.zeros(0, np.int64),
        np.zeros(0, bool),
    )
    with pytest.raises(ValueError, match="nothing to draw"):
        plot_timeline(empty, None, TABLE, tmp_path / "e.png", frame_rate=30.0)
    assert not (tmp_path / "e.png").exists()
    with pytest.raises(ValueError, match="frame_rate"):
        plot_timeline(empty, None, TABLE, tmp_path / "e.png", frame_rate=0)
