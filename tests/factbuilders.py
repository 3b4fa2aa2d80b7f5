"""Builders for hand-written fact tables, shared by the temporal-layer tests."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from kg.grounding.facts import MAX_ARGS, EntityTable, Facts

__all__ = ["entity_table", "fact_table"]


def entity_table(entities: Mapping[str, tuple[object, str | None]]) -> EntityTable:
    """``{name: (class IRI, name of the whole it is part of, or None)}`` as an EntityTable."""
    names = tuple(entities)
    return EntityTable(
        names,
        tuple(str(c) for c, _ in entities.values()),
        np.array([names.index(p) if p else -1 for _, p in entities.values()]),
    )


def fact_table(
    names: tuple[str, ...], *rows, first_id: int = 0, empty_types: tuple[str, ...] = ()
) -> Facts:
    """Rows ``(type, (arg names…), begin, end[, open])``; fact ids count up from ``first_id``.

    ``empty_types`` are the types of a table given no rows.
    """
    types = tuple(dict.fromkeys(str(r[0]) for r in rows)) or empty_types
    args = np.full((len(rows), MAX_ARGS), -1, dtype=np.int64)
    for i, r in enumerate(rows):
        for j, a in enumerate(r[1]):
            args[i, j] = names.index(a)
    return Facts(
        types,
        np.array([types.index(str(r[0])) for r in rows], dtype=np.int32),
        args,
        np.array([r[2] for r in rows], dtype=np.int64),
        np.array([r[3] for r in rows], dtype=np.int64),
        np.array([bool(r[4]) if len(r) > 4 else False for r in rows], dtype=bool),
        np.arange(first_id, first_id + len(rows), dtype=np.int64),
    )
