"""Time: maximal intervals of relation series (holds-in, batch and online), Allen's interval
algebra between two intervals and between two sets of intervals, and set operations on keyed
interval lists. Intervals follow the convention of :mod:`kg.base.intervals` (integer frames,
half-open ``[begin, end)``, open ends).

The function :func:`~kg.grounding.time.holds_in.holds_in` is re-exported under the name of its
module, so as an attribute of this package ``holds_in`` is the function; the module is
``importlib.import_module("kg.grounding.time.holds_in")`` (or ``from
kg.grounding.time.holds_in import …``).

>>> from kg.grounding.time import holds_in
>>> f = holds_in([[0], [1], [1], [0]], {"qs:Contact": {1}}, [[0, 1]])
>>> f.begin.tolist(), f.end.tolist(), f.open_end.tolist()
([1], [3], [False])
"""

from kg.base.intervals import OPEN, IntervalSet, maximal_intervals
from kg.grounding.time.allen import (
    CALCULUS,
    composition,
    converse,
    relate_intervals,
    relate_series,
)
from kg.grounding.time.allen_lists import AllenPairs, allen_join, relation_codes
from kg.grounding.time.holds_in import (
    fact_types_for,
    holds_in,
    holds_in_quantity,
    holds_in_series,
    holds_in_single,
    hysteresis,
)
from kg.grounding.time.interval_algebra import (
    IntervalLists,
    complement,
    difference,
    from_facts,
    intersect_all,
    intersection,
    normalise,
    relative_complement_all,
    to_facts_end,
    union,
    union_all,
)
from kg.grounding.time.online import OnlineHoldsIn

__all__ = [
    "CALCULUS",
    "OPEN",
    "AllenPairs",
    "IntervalLists",
    "IntervalSet",
    "OnlineHoldsIn",
    "allen_join",
    "complement",
    "composition",
    "converse",
    "difference",
    "fact_types_for",
    "from_facts",
    "holds_in",
    "holds_in_quantity",
    "holds_in_series",
    "holds_in_single",
    "hysteresis",
    "intersect_all",
    "intersection",
    "maximal_intervals",
    "normalise",
    "relate_intervals",
    "relate_series",
    "relation_codes",
    "relative_complement_all",
    "to_facts_end",
    "union",
    "union_all",
]
