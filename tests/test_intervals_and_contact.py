"""Maximal intervals and contact: the minimal grounding the demo uses."""

from __future__ import annotations

import numpy as np
import pytest

from kg.base.intervals import maximal_intervals
from kg.grounding.geometry import Boxes
from kg.grounding.space import kinematics
from kg.grounding.space.distance import contact


def test_worked_example_of_the_module_docstring():
    holds = np.array([0, 1, 1, 1, 0, 0, 1, 1], dtype=bool)
    iv = maximal_intervals(holds)
    assert iv.begin.tolist() == [1, 6] and iv.end.tolist() == [4, 8]
    assert iv.open_end.tolist() == [False, True]
    closed = maximal_intervals(holds, close_gaps_frames=2)
    assert (closed.begin.tolist(), closed.end.tolist()) == ([1], [8])


def test_min_frames_drops_short_blips_per_series():
    holds = np.zeros((10, 2), dtype=bool)
    holds[2, 0] = True
    holds[3:9, 1] = True
    iv = maximal_intervals(holds, min_frames=2)
    assert iv.series.tolist() == [1]
    assert (iv.begin[0], iv.end[0]) == (3, 9)


def test_matches_a_scalar_reference_on_random_series():
    rng = np.random.default_rng(3)
    holds = rng.random((500, 7)) < 0.4
    iv = maximal_intervals(holds)
    expected = []
    for s in range(holds.shape[1]):
        f = 0
        while f < holds.shape[0]:
            if holds[f, s]:
                b = f
                while f < holds.shape[0] and holds[f, s]:
                    f += 1
                expected.append((s, b, f))
            else:
                f += 1
    got = list(zip(iv.series.tolist(), iv.begin.tolist(), iv.end.tolist(), strict=True))
    assert got == expected


def test_gap_between_boxes_and_points():
    centres = np.array([[[0, 0, 0], [1.0, 0, 0], [0.5, 0.0, 0.0]]], dtype=float)
    half = np.array([[[0.25, 0.25, 0.25], [0.25, 0.25, 0.25], [0, 0, 0]]])
    valid = np.ones((1, 3), dtype=bool)
    boxes = Boxes.from_centres(centres, half, valid)
    gap = kinematics.gap(boxes, np.array([[0, 1], [0, 2], [2, 1]]))
    assert gap[0] == pytest.approx([0.5, 0.25, 0.25])


def test_masked_samples_are_unknown_not_a_relation():
    centres = np.zeros((2, 2, 3))
    half = np.zeros((2, 2, 3))
    valid = np.array([[True, True], [True, False]])
    c = contact(kinematics.gap(Boxes.from_centres(centres, half, valid), np.array([[0, 1]])))
    assert c[:, 0].tolist() == [1, -1]


def test_contact_tolerance_is_inclusive_and_checked():
    gap = np.array([[0.019, 0.02, 0.021]])
    assert contact(gap, tolerance_m=0.02).tolist() == [[1, 1, 0]]
    with pytest.raises(ValueError):
        contact(gap, tolerance_m=-1)
