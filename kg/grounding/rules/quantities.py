"""Quantity series and threshold conditions: "close within 25 units" per definition.

A grounding run fixes its qualitative thresholds (QDC's ``near``) once; a definition that
needs its own threshold names a quantity (``act:quantity act:Distance``) and a bound
(``act:atMost 25``) instead of a relation class (docs/rule-language.md). The engine is given
the measured series, :class:`QuantitySeries` (frames × pairs, NaN where a pair was not
measured), and turns each distinct (quantity, bounds) of the rule set into facts: the maximal
runs of frames where the value is within the bounds, inclusive. A NaN frame is not within
(an unobserved distance is not "close"). A symmetric quantity (``act:SymmetricQuantity``)
also gives each run with its arguments swapped, so the condition matches either order.

The runs are facts like any other (ids, grounding), of a synthetic type that names the
quantity and the bounds (:func:`threshold_type`), returned in ``Evaluation.measured``.

>>> import numpy as np
>>> from kg.base.vocab import ACT
>>> s = QuantitySeries(str(ACT.Distance), np.array([[30.], [20.], [25.], [np.nan], [10.]]),
...     np.array([[0, 1]]), "px")
>>> f = threshold_facts([s], str(ACT.Distance), None, 25.0, "px", symmetric=False)
>>> list(zip(f.begin.tolist(), f.end.tolist(), f.open_end.tolist()))
[(1, 3, False), (4, 5, True)]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kg.base.intervals import maximal_intervals
from kg.grounding.facts import MAX_ARGS, NO_ARG, Facts

__all__ = ["QuantitySeries", "threshold_facts", "threshold_type"]


@dataclass(frozen=True)
class QuantitySeries:
    """Measured values of one quantity for pairs of entities, per frame.

    Attributes
    ----------
    quantity : str
        The quantity's IRI (an ``act:Quantity``, e.g. ``act:Distance``).
    values : (n_frames, n_pairs) float
        The value per frame and pair, in ``unit``; NaN where it was not measured.
    args : (n_pairs, 2) int
        Entity indices (subject, object) of each pair.
    unit : str
        The unit of ``values`` (e.g. ``"m"``, ``"px"``); a condition that names another unit
        is refused.
    first_frame : int
        The frame of ``values[0]``.
    """

    quantity: str
    values: np.ndarray
    args: np.ndarray
    unit: str
    first_frame: int = 0

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=np.float64)
        a = np.asarray(self.args, dtype=np.int64)
        if v.ndim != 2:
            raise ValueError(f"QuantitySeries {self.quantity}: values must be (frames, pairs)")
        if a.shape != (v.shape[1], 2):
            raise ValueError(
                f"QuantitySeries {self.quantity}: args must be ({v.shape[1]}, 2), got {a.shape}"
            )
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "args", a)


def threshold_type(quantity: str, at_least: float | None, at_most: float | None) -> str:
    """The synthetic fact type of the runs of one quantity within bounds, e.g.
    ``…#Distance?atMost=25``.

    >>> threshold_type("http://x#Distance", None, 25.0)
    'http://x#Distance?atMost=25'
    """
    parts = []
    if at_least is not None:
        parts.append(f"atLeast={at_least:g}")
    if at_most is not None:
        parts.append(f"atMost={at_most:g}")
    return f"{quantity}?{'&'.join(parts)}"


def threshold_facts(
    series: Sequence[QuantitySeries],
    quantity: str,
    at_least: float | None,
    at_most: float | None,
    unit: str | None,
    *,
    symmetric: bool,
    first_fact_id: int = 0,
) -> Facts:
    """Maximal runs where ``quantity`` is within ``[at_least, at_most]`` (inclusive), for every
    pair of every series of that quantity; both orders of each pair when ``symmetric``.

    Raises
    ------
    ValueError
        If a series of the quantity is in another unit than ``unit`` (when given), or if no
        series of the quantity was given.
    """
    chosen = [s for s in series if s.quantity == quantity]
    if not chosen:
        raise ValueError(
            f"a definition compares the quantity <{quantity}>, but no series of it was given "
            "(pass it as quantities= to evaluate)"
        )
    parts = []
    for s in chosen:
        if unit is not None and s.unit != unit:
            raise ValueError(
                f"a definition gives thresholds of <{quantity}> in {unit!r}, but its series is "
                f"in {s.unit!r}"
            )
        with np.errstate(invalid="ignore"):  # NaN compares False: not within
            within = np.ones(s.values.shape, dtype=bool)
            if at_least is not None:
                within &= s.values >= at_least
            if at_most is not None:
                within &= s.values <= at_most
        runs = maximal_intervals(within, min_frames=1, close_gaps_frames=0)
        pair = s.args[runs.series]
        begin = runs.begin + s.first_frame
        end = runs.end + s.first_frame
        parts.append((pair, begin, end, runs.open_end))
        if symmetric:
            parts.append((pair[:, ::-1], begin, end, runs.open_end))
    pair = np.concatenate([p[0] for p in parts])
    n = pair.shape[0]
    args = np.full((n, MAX_ARGS), NO_ARG, dtype=np.int64)
    args[:, :2] = pair
    return Facts(
        (threshold_type(quantity, at_least, at_most),),
        np.zeros(n, np.int32),
        args,
        np.concatenate([p[1] for p in parts]).astype(np.int64),
        np.concatenate([p[2] for p in parts]).astype(np.int64),
        np.concatenate([p[3] for p in parts]),
        np.arange(first_fact_id, first_fact_id + n, dtype=np.int64),
    )
