"""Time-stamped facts, the tables the temporal layer works on (issue #4).

A *fact* is one maximal interval of a fluent (``holds-in``) or one occurrence of an interaction
(``occurs-in``): a type, its arguments, and a half-open frame interval ``[begin, end)``, open
when it was still holding at the end of the data (the convention of :mod:`kg.base.intervals`).
Facts of every kind share one columnar table, so rules can build on fluents and on other
interactions alike. Entities are referred to by their index in an ``EntityTable``.

Arguments are positional. For fluents the positions are (subject, object, reference); for an
interaction type they follow the role order of its definition (``act:roleBinding``), which the
definition records. ``-1`` marks an unused position.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["MAX_ARGS", "NO_ARG", "EntityTable", "Facts", "Grounding"]

#: Argument slots a fact can carry (ternary fluents; interactions with up to 4 roles).
MAX_ARGS = 4
#: The entity index of an unused argument slot.
NO_ARG = -1


@dataclass(frozen=True)
class EntityTable:
    """The entities of an episode: names (unique), class IRIs and part-of links.

    ``part_of[i]`` is the index of the entity that entity ``i`` is part of (a hand's person),
    or -1.
    """

    names: tuple[str, ...]
    classes: tuple[str, ...]
    part_of: np.ndarray

    def __post_init__(self) -> None:
        if len(self.names) != len(self.classes) or self.part_of.shape != (len(self.names),):
            raise ValueError("EntityTable: names, classes and part_of must have one row each")
        if len(set(self.names)) != len(self.names):
            raise ValueError("EntityTable: entity names must be unique")

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no entity called {name!r}") from None


@dataclass(frozen=True)
class Facts:
    """Columnar fact table.

    Attributes
    ----------
    types : tuple[str, ...] — fact type IRIs (fluent relation classes, interaction classes);
        ``type`` indexes into it
    type : (n,) int32
    args : (n, MAX_ARGS) int64 — entity indices, ``NO_ARG`` where unused
    begin, end : (n,) int64 — half-open frame interval; for an open fact ``end`` is the end of
        the data so far (:mod:`kg.base.intervals`)
    open_end : (n,) bool — still holding when the data ended (true end unknown, ``>= end``)
    fact_id : (n,) int64 — unique ids, stable within an evaluation, used by ``Grounding``
    """

    types: tuple[str, ...]
    type: np.ndarray
    args: np.ndarray
    begin: np.ndarray
    end: np.ndarray
    open_end: np.ndarray
    fact_id: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = self.type.shape[0]
        if self.fact_id is None:
            object.__setattr__(self, "fact_id", np.arange(n, dtype=np.int64))
        for name in ("begin", "end", "open_end", "fact_id"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"Facts: {name} must have shape ({n},)")
        if self.args.shape != (n, MAX_ARGS):
            raise ValueError(f"Facts: args must have shape ({n}, {MAX_ARGS})")
        bad = np.flatnonzero(self.end < self.begin)
        if bad.size:
            raise ValueError(
                f"Facts: fact {int(self.fact_id[bad[0]])} ends (frame {int(self.end[bad[0]])}) "
                f"before it begins (frame {int(self.begin[bad[0]])})"
            )

    def __len__(self) -> int:
        return int(self.type.shape[0])


@dataclass(frozen=True)
class Grounding:
    """Why each derived fact holds: edges ``derived → source`` labelled by condition name.

    ``derived`` and ``source`` are ``fact_id``s; ``condition`` indexes ``condition_names``
    (the names used in the definition, e.g. "approach", "touch").
    """

    derived: np.ndarray
    source: np.ndarray
    condition: np.ndarray
    condition_names: tuple[str, ...]
