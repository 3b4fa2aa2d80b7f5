"""RelationSeries (kg.grounding.series): construction, IRIs, holds/known, and the per-module
wrappers agreeing with the raw array functions."""

from __future__ import annotations

import numpy as np
import pytest

from kg.base.vocab import QS
from kg.grounding.geometry import Boxes, OrientedPoints, Points
from kg.grounding.series import RelationSeries
from kg.grounding.space import block_algebra, lr, motion, opra, qdc, rcc
from kg.grounding.time import allen
from kg.grounding.vocabulary import UNKNOWN, members, rcc5, rcc8
from kg.grounding.vocabulary import opra as opra_calculus

R8 = rcc8()


def test_construction_is_validated():
    pairs = np.array([[0, 1]])
    with pytest.raises(ValueError, match="int8 or int16"):
        RelationSeries(np.zeros((2, 1), dtype=np.int64), pairs, R8)
    with pytest.raises(ValueError, match="int8 or int16"):
        RelationSeries(np.zeros(2, dtype=np.int8), pairs, R8)
    with pytest.raises(ValueError, match="2 code columns but 1 pairs"):
        RelationSeries(np.zeros((2, 2), dtype=np.int8), pairs, R8)
    with pytest.raises(ValueError, match=r"pairs must be an \(n_pairs, 1\|2\|3\)"):
        RelationSeries(np.zeros((2, 1), dtype=np.int8), np.zeros((1, 4), int), R8)
    with pytest.raises(ValueError, match=r"codes must be in \[-1, 7\]"):
        RelationSeries(np.full((2, 1), 8, dtype=np.int8), pairs, R8)
    with pytest.raises(ValueError, match=r"codes must be in \[-1, 1\]"):
        RelationSeries(np.full((2, 1), 2, dtype=np.int8), pairs, str(QS.Moving))
    with pytest.raises(TypeError, match="Calculus or a relation IRI"):
        RelationSeries(np.zeros((2, 1), dtype=np.int8), pairs, 3)


def test_iris_holds_and_known_on_an_rcc8_series():
    codes = np.array([[0, 1, 4], [-1, 5, 3]], dtype=np.int8)
    s = RelationSeries(codes, np.array([[0, 1], [0, 2], [1, 2]]), R8, n_masked_nan=1)
    assert (s.n_frames, s.n_pairs, s.n_unknown, s.n_masked_nan) == (2, 3, 1, 1)
    assert s.calculus_iri == str(QS.RCC8Fluent) and not s.is_single_relation
    iris = s.iris()
    assert iris.shape == codes.shape and iris.dtype == object
    assert iris[0, 1] == str(QS.ExternallyConnectedTo) and iris[1, 0] is None
    for code in range(-1, 8):
        assert s.iri_of(code) == (None if code < 0 else R8.relations[code])
    with pytest.raises(ValueError):
        s.iri_of(8)
    assert s.known.tolist() == [[True, True, True], [False, True, True]]
    assert s.holds("ec").tolist() == [[False, True, False], [False, False, False]]
    assert np.array_equal(s.holds(QS.ExternallyConnectedTo), s.holds("ec"))
    # derived unions and RCC-5 superclasses, through the ontology
    np.testing.assert_array_equal(s.holds(QS.Contact), rcc.derived(codes, QS.Contact) == 1)
    assert s.holds(QS.ProperPartOf).tolist() == [[False, False, True], [False, True, False]]
    assert s.holds(QS.PartOf).tolist() == [[False, False, True], [False, True, True]]
    assert s.holds(QS.RCC8Fluent).tolist() == s.known.tolist()
    with pytest.raises(KeyError):
        s.holds(QS.Touches)
    with pytest.raises(KeyError):
        s.holds("xx")
    part = s.select([2, 0])
    assert part.codes.tolist() == [[4, 0], [3, -1]] and part.pairs.tolist() == [[1, 2], [0, 1]]


def test_single_class_series():
    codes = np.array([[1, 0, -1]], dtype=np.int8)
    s = RelationSeries(codes, np.array([[0], [1], [2]]), QS.Moving)
    assert s.is_single_relation and s.calculus == str(QS.Moving)
    assert s.iris().tolist() == [[str(QS.Moving), None, None]]
    assert (s.iri_of(1), s.iri_of(0), s.iri_of(-1)) == (str(QS.Moving), None, None)
    assert s.holds(QS.Moving).tolist() == [[True, False, False]]
    assert s.known.tolist() == [[True, True, False]]
    with pytest.raises(KeyError):
        s.holds(QS.Stationary)


def test_vocabulary_members():
    assert members(R8, str(QS.Discrete)) == {R8.code("dc"), R8.code("ec")}
    assert members(R8, str(QS.DiscreteFrom)) == {R8.code("dc"), R8.code("ec")}
    assert members(rcc5(), str(QS.ProperPartOf)) == {rcc5().code("pp")}
    with pytest.raises(KeyError):
        members(R8, str(QS.Before))


def test_opra_calculus_names_follow_the_ontology_notation():
    calc = opra_calculus(2)
    assert len(calc) == opra.n_relations(2) == 72
    assert calc.short_names[1 * 8 + 5] == "2<1^5" and calc.short_names[64 + 3] == "2<3"
    assert set(calc.relations) == {str(QS.OPRAFluent)}
    sc = OrientedPoints(
        np.array([[[0.0, 0.0], [1.0, 1.0]]]), np.zeros((1, 2)), np.ones((1, 2), bool)
    )
    s = opra.relate_series(sc, np.array([[0, 1], [1, 0]]))
    assert s.holds("2<1^5").tolist() == [[True, False]]
    assert opra.granularity_of(s) == 2
    facing = opra.derived_series(s, QS.FacingTowards)
    assert facing.calculus == str(QS.FacingTowards) and facing.codes.tolist() == [[1, 0]]
    with pytest.raises(KeyError):
        opra.derived_series(s, QS.Moving)


def test_wrappers_agree_with_the_raw_functions():
    rng = np.random.default_rng(3)
    n_frames, n = 30, 4
    lo = np.round(rng.uniform(0, 3, (n_frames, n, 3)), 1)
    bx = Boxes(
        lo, lo + np.round(rng.uniform(0, 1, (n_frames, n, 3)), 1), rng.random((n_frames, n)) > 0.1
    )
    pts = Points(lo, bx.valid)
    pairs = np.array([(i, j) for i in range(n) for j in range(n)])
    triples = np.array([(i, j, k) for i in range(n) for j in range(n) for k in range(n)])
    checks = [
        (rcc.relate_series(bx, bx, pairs), rcc.relate_boxes(bx, bx, pairs)),
        (rcc.relate_series(pts, bx, pairs), rcc.relate_point_region(pts, bx, pairs)),
        (
            rcc.relate_series(bx, pts, pairs),
            rcc.converse_rcc8(rcc.relate_point_region(pts, bx, pairs[:, ::-1])),
        ),
        (qdc.relate_distance_series(bx, pairs), qdc.relate_distance(bx, pairs)),
        (qdc.relate_size_series(bx, pairs), qdc.relate_size(bx, pairs)),
        (lr.relate_series(pts, triples), lr.relate(pts, triples)),
        (motion.relate_series(QS.Approaching, pts, pairs), motion.approaching(pts, pairs)),
        (motion.movement_series(pts), motion.movement(pts)),
        (
            allen.relate_series(bx.lo[..., 2], bx.hi[..., 2], pairs, valid=bx.valid),
            block_algebra.relate_boxes(bx, bx, pairs)[..., 2],
        ),
    ]
    for series, raw in checks:
        np.testing.assert_array_equal(series.codes, raw)
        assert series.pairs.shape[0] == raw.shape[1]
    per_axis = block_algebra.relate_series(bx, bx, pairs)
    assert sorted(per_axis) == ["x", "y", "z"]
    raw = block_algebra.relate_boxes(bx, bx, pairs)
    for k, axis in enumerate("xyz"):
        np.testing.assert_array_equal(per_axis[axis].codes, raw[..., k])
        assert per_axis[axis].calculus is block_algebra.AXES[axis]
    assert motion.relate_series(QS.Moving, pts).pairs.tolist() == [[k] for k in range(n)]
    with pytest.raises(KeyError):
        motion.relate_series(QS.Before, pts)
    # RCC-5 and derived series
    s8 = rcc.relate_series(bx, bx, pairs)
    np.testing.assert_array_equal(rcc.rcc5_series(s8).codes, rcc.to_rcc5(s8.codes))
    contact = rcc.derived_series(s8, QS.Contact)
    assert contact.calculus == str(QS.Contact)
    np.testing.assert_array_equal(contact.holds(QS.Contact), s8.holds(QS.Contact))
    np.testing.assert_array_equal(contact.known, s8.known)
    with pytest.raises(ValueError, match="RCC-8"):
        rcc.rcc5_series(contact)
    assert UNKNOWN in s8.codes
