"""The motion relations as :class:`~kg.grounding.series.RelationSeries`: :data:`RELATIONS` (each
single-class relation by its ontology IRI), :func:`relate_series` and :func:`movement_series`."""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np

from kg.base.vocab import QS
from kg.grounding.geometry import check_index, nan_count
from kg.grounding.series import RelationSeries
from kg.grounding.space.kinematics import Solid
from kg.grounding.space.motion.contact import attached, merging, splitting
from kg.grounding.space.motion.context import DEFAULT_PARAMS, MotionContext, Params
from kg.grounding.space.motion.passing import passing_behind, passing_in_front
from kg.grounding.space.motion.path import moving_curved, moving_cyclic
from kg.grounding.space.motion.region import moving_into, moving_out_of
from kg.grounding.space.motion.rotation import (
    rotating_clockwise,
    rotating_counter_clockwise,
    rotating_down,
    rotating_left,
    rotating_right,
    rotating_up,
)
from kg.grounding.space.motion.shape import (
    growing_horizontally,
    growing_vertically,
    shrinking_horizontally,
    shrinking_vertically,
)
from kg.grounding.space.motion.translation import (
    approaching,
    movement,
    moving,
    moving_in_parallel,
    receding,
    stationary,
)
from kg.grounding.vocabulary import movement as _movement_calculus

__all__ = ["RELATIONS", "RELATION_IRIS", "movement_series", "relate_series"]

_MOVEMENT = _movement_calculus()

#: The single-class motion relations, keyed by their ontology IRI, and the function that
#: computes each (every IRI is checked against ``ontology/qs.ttl`` by the tests).
RELATIONS: dict[str, Callable[..., np.ndarray]] = {
    str(QS.Moving): moving,
    str(QS.Stationary): stationary,
    str(QS.Approaching): approaching,
    str(QS.Receding): receding,
    str(QS.MovingInParallel): moving_in_parallel,
    str(QS.GrowingVertically): growing_vertically,
    str(QS.GrowingHorizontally): growing_horizontally,
    str(QS.ShrinkingVertically): shrinking_vertically,
    str(QS.ShrinkingHorizontally): shrinking_horizontally,
    str(QS.PassingInFront): passing_in_front,
    str(QS.PassingBehind): passing_behind,
    str(QS.Splitting): splitting,
    str(QS.Merging): merging,
    str(QS.Attached): attached,
    str(QS.RotatingLeft): rotating_left,
    str(QS.RotatingRight): rotating_right,
    str(QS.RotatingUp): rotating_up,
    str(QS.RotatingDown): rotating_down,
    str(QS.RotatingClockwise): rotating_clockwise,
    str(QS.RotatingCounterClockwise): rotating_counter_clockwise,
    str(QS.MovingCurved): moving_curved,
    str(QS.MovingCyclic): moving_cyclic,
    str(QS.MovingInto): moving_into,
    str(QS.MovingOutOf): moving_out_of,
}
#: Every relation IRI the motion package outputs: the JEPD movement relations and the rest.
RELATION_IRIS: tuple[str, ...] = tuple(dict.fromkeys(_MOVEMENT.relations + tuple(RELATIONS)))


def relate_series(relation_iri: str, *args, **kwargs) -> RelationSeries:
    """One motion relation as a :class:`~kg.grounding.series.RelationSeries`.

    ``relation_iri`` is a key of :data:`RELATIONS` (e.g. ``QS.Approaching``); the other
    arguments are those of its function (e.g. ``approaching(e, pairs, params=…)``). The series
    is of that single relation (codes 1 / 0 / ``UNKNOWN``); its ``pairs`` are the function's
    pairs or triples, or ``(n_entities, 1)`` entity indices for a unary relation.

    >>> import numpy as np
    >>> from kg.base.vocab import QS
    >>> from kg.grounding.geometry import Points
    >>> t = np.arange(30) / 30.0
    >>> xyz = np.stack([np.outer(t, [0.3, 0, 0]), np.tile([2.0, 0, 0], (30, 1))], axis=1)
    >>> series = relate_series(QS.Approaching, Points(xyz, np.ones((30, 2), bool)), [[0, 1]])
    >>> series.pairs.tolist(), series.codes[15].tolist()
    ([[0, 1]], [1])
    """
    try:
        fn = RELATIONS[str(relation_iri)]
    except KeyError:
        raise KeyError(f"{relation_iri} is not a motion relation; see motion.RELATIONS") from None
    bound = inspect.signature(fn).bind(*args, **kwargs)
    codes = fn(*bound.args, **bound.kwargs)
    pairs, n_nan = _series_arguments(bound.arguments, codes.shape[1])
    return RelationSeries(codes, pairs, str(relation_iri), n_nan)


def movement_series(
    e: Solid, *, params: Params = DEFAULT_PARAMS, context: MotionContext | None = None
) -> RelationSeries:
    """:func:`~kg.grounding.space.motion.translation.movement` (the JEPD ``qs:MovementFluent``)
    as a :class:`~kg.grounding.series.RelationSeries`, one column per entity; arguments as
    :func:`~kg.grounding.space.motion.translation.moving`.

    >>> import numpy as np
    >>> from kg.grounding.geometry import Points
    >>> series = movement_series(Points(np.zeros((30, 2, 3)), np.ones((30, 2), bool)))
    >>> series.pairs.tolist(), series.calculus.short_names
    ([[0], [1]], ('moving', 'stationary'))
    """
    codes = movement(e, params=params, context=context)
    return RelationSeries(codes, np.arange(codes.shape[1])[:, None], _MOVEMENT, e.n_masked_nan)


def _series_arguments(args: dict, n_columns: int) -> tuple[np.ndarray, int]:
    """(pairs, NaN-masked sample count) of a motion function's bound arguments."""
    if "angle" in args or "pitch" in args:  # an angle array and its mask
        angle = np.asarray(args.get("angle", args.get("pitch")), dtype=np.float64)
        valid = np.asarray(args["valid"], dtype=bool)
        n_nan = int(np.count_nonzero(valid & ~np.isfinite(angle)))
        return np.arange(n_columns)[:, None], n_nan
    if "regions" in args:
        ip, ir = check_index(args["pairs"], (args["points"].n_entities, args["regions"].n_entities))
        return np.stack([ip, ir], axis=1), nan_count([(args["points"], ip), (args["regions"], ir)])
    e = args.get("e", args.get("boxes", args.get("points")))
    for name, width in (("pairs", 2), ("triples", 3)):
        if name in args:
            cols = check_index(args[name], (e.n_entities,) * width, name)
            idx = np.stack(cols, axis=1)
            return idx, nan_count([(e, idx.ravel())])
    return np.arange(n_columns)[:, None], e.n_masked_nan
