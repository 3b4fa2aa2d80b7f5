"""The RCC-8 codes, their converse and the argument checks shared by the RCC modules.

:mod:`kg.grounding.space.rcc` (boxes, balls, the dispatch and the RCC-5 / derived relations)
and :mod:`kg.grounding.space.rcc_polygons` (the shapely path, which ``rcc`` imports) both use
them; they live here, below both, so that neither imports the other's internals.

A code is the 0-based position of the relation in the ``owl:disjointUnionOf`` of
``qs:RCC8Fluent`` (dc, ec, po, eq, tpp, ntpp, tppi, ntppi); ``UNKNOWN`` (-1) marks a masked
sample. The converse comes from ``data/rcc8_composition.json`` (the file that also holds the
composition table), checked against the ontology's relations.

>>> int(converse_rcc8(TPP)) == TPPI
True
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources as _resources

import numpy as np

from kg.grounding.geometry import GeometryError, check_index
from kg.grounding.vocabulary import UNKNOWN, rcc8

__all__ = [
    "DC",
    "EC",
    "EQ",
    "NTPP",
    "NTPPI",
    "PO",
    "TPP",
    "TPPI",
    "check_frames",
    "check_pairs",
    "code_lookup",
    "composition_data",
    "converse_rcc8",
]

_R8 = rcc8()
DC = _R8.code("dc")
EC = _R8.code("ec")
PO = _R8.code("po")
EQ = _R8.code("eq")
TPP = _R8.code("tpp")
NTPP = _R8.code("ntpp")
TPPI = _R8.code("tppi")
NTPPI = _R8.code("ntppi")


def check_pairs(pairs, n_a: int, n_b: int) -> tuple[np.ndarray, np.ndarray]:
    """Subject and object index columns of ``pairs`` (n_pairs, 2), checked against the
    ``n_a`` subjects and ``n_b`` objects (:func:`kg.grounding.geometry.check_index`)."""
    i, j = check_index(pairs, (n_a, n_b), "pairs")
    return i, j


def check_frames(a_frames: int, b_frames: int) -> None:
    """Raise :class:`~kg.grounding.geometry.GeometryError` unless the two sets have the same
    number of frames."""
    if a_frames != b_frames:
        raise GeometryError(
            f"time axes differ: a has {a_frames} frames and b has {b_frames}; they must be the same"
        )


def code_lookup(table) -> np.ndarray:
    """A look-up table of int8 codes indexed by code, with UNKNOWN appended so that
    ``lut[codes]`` maps code -1 (the last entry) to UNKNOWN."""
    return np.append(np.asarray(table, dtype=np.int8), np.int8(UNKNOWN))


@cache
def composition_data() -> dict:
    """The contents of ``data/rcc8_composition.json`` (converse, RCC-5 converse, composition),
    after checking that its relations are those of ``qs:RCC8Fluent``."""
    text = _resources.files("kg.grounding").joinpath("data", "rcc8_composition.json").read_text()
    data = json.loads(text)
    if sorted(data["relations"]) != sorted(_R8.short_names):
        raise ValueError("data/rcc8_composition.json: relations differ from qs:RCC8Fluent's")
    return data


@cache
def _converse8() -> np.ndarray:
    conv = composition_data()["converse"]
    return code_lookup([_R8.code(conv[s]) for s in _R8.short_names])


def converse_rcc8(codes) -> np.ndarray:
    """RCC-8 codes of ``R(y, x)`` from those of ``R(x, y)`` (tpp ↔ tppi, ntpp ↔ ntppi)."""
    return _converse8()[np.asarray(codes, dtype=np.int64)]
