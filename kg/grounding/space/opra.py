"""OPRA_m, the oriented point relation algebra (Moratz, Dylla & Frommberger 2005; Moratz 2006).

Definitions (as in ``ontology/qs.ttl``, ``qs:OPRAFluent``):

At granularity m (``qs:opraGranularity``, m >= 1) each oriented point divides the plane by m
lines through its position into 2m half-lines and 2m open sectors between them, numbered
0 … 4m-1 counter-clockwise starting with 0 for the half-line along its orientation (even
numbers are half-lines, odd numbers open sectors). Half-line 2k points at the angle k·π/m from
the heading; the open sector 2k+1 is the angle range (k·π/m, (k+1)·π/m).

- Distinct positions: ``A m∠_i^j B`` with i = ``qs:opraSectorOfObject``, the sector of A's
  partition containing B, and j = ``qs:opraSectorOfSubject``, the sector of B's partition
  containing A.
- Equal positions: ``A m∠_s B`` with s = ``qs:opraSameSector``, the sector of A's partition into
  which B's orientation points.

There are 4m·4m + 4m base relations (JEPD). They are coded in one int16:
``i * 4m + j`` for distinct positions, ``16m² + s`` for equal positions, ``UNKNOWN`` (-1) for a
masked sample. Angles within ``angle_tolerance_rad`` of a half-line fall on the half-line (the
even sector); positions within ``same_position_tolerance_m`` are equal.

Converse: ``(i, j) -> (j, i)``; ``s -> (4m - s) mod 4m``.

Derived relations (``qs:FacingTowards`` …, all ⊑ ``qs:OPRAFluent``), as sets of base relations:

- facing towards(A, B): B lies within the angle π/m of A's orientation, i ∈ {4m-1, 0, 1}:
  A faces B (one-sided; "mutually facing" is facing towards(A, B) ∧ facing towards(B, A)).
  Defined for m >= 2.
- facing away(A, B): B lies within π/m of the direction opposite to A's orientation,
  i ∈ {2m-1, 2m, 2m+1}. Defined for m >= 2.
- same direction(A, B): for distinct positions j = (i + 2m) mod 4m, for equal positions s = 0
  (exactly the base relations that parallel orientations produce).
- opposite direction(A, B): for distinct positions j = i, for equal positions s = 2m (exactly
  the base relations that anti-parallel orientations produce).

The facing relations do not hold for equal positions (there is no direction to the object).

References: R. Moratz, F. Dylla & L. Frommberger, "A relative orientation algebra with adjustable
granularity", IJCAI 2005 workshop on Agents in Real-Time and Dynamic Environments (where OPRA_m
is introduced); R. Moratz, "Representing relative direction as a binary relation of oriented
points", ECAI 2006.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from kg.base.vocab import QS
from kg.grounding.geometry import (
    OrientedPoints,
    check_index,
    check_kind,
    check_nonneg,
    gather,
    nan_count,
)
from kg.grounding.series import RelationSeries
from kg.grounding.vocabulary import UNKNOWN, Calculus
from kg.grounding.vocabulary import opra as _opra_calculus

#: Default granularity m.
DEFAULT_GRANULARITY = 2
#: Default tolerance (rad) within which an angle is taken to lie on a half-line.
DEFAULT_ANGLE_TOLERANCE_RAD = 1e-9
#: Default distance (m) at or below which two positions are taken to be equal.
DEFAULT_SAME_POSITION_TOLERANCE_M = 1e-9
#: Largest granularity whose codes fit in int16 (16m² + 4m - 1 <= 32767).
MAX_GRANULARITY = 44

_TWO_PI = 2.0 * np.pi


def _check_m(m: int) -> int:
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)):
        raise ValueError(f"granularity must be an int, got {m!r}")
    if not 1 <= m <= MAX_GRANULARITY:
        raise ValueError(f"granularity must be in 1 … {MAX_GRANULARITY}, got {m}")
    return int(m)


def n_relations(granularity: int) -> int:
    """Number of base relations of OPRA_m: 4m·4m + 4m."""
    m = _check_m(granularity)
    return 16 * m * m + 4 * m


def sector(
    angle: np.ndarray, granularity: int, *, angle_tolerance_rad: float = DEFAULT_ANGLE_TOLERANCE_RAD
) -> np.ndarray:
    """Sector (0 … 4m-1, int16) of a relative angle (rad, counter-clockwise from the heading).

    Even sectors are the half-lines at k·π/m, odd sectors the open ranges between them; an angle
    within ``angle_tolerance_rad`` of a half-line is on it. NaN angles give ``UNKNOWN``.

    The partition is mirror-symmetric, and so is the computation: the sector of ``-x`` is
    ``(4m - sector(x)) mod 4m`` exactly (it is computed from ``|x|``), so the converse of an
    equal-position relation is exact even where an angle lies at the tolerance boundary.
    """
    m = _check_m(granularity)
    tol = check_nonneg("angle_tolerance_rad", angle_tolerance_rad)
    angle = np.asarray(angle, dtype=np.float64)
    step = np.pi / m
    k = np.abs(angle)
    # np.mod(|angle|, 2π) is |angle| itself below 2π (the relative angles of relate() lie
    # in (-π, 2π)): the slow floating-point mod only where it changes something
    big = k >= _TWO_PI
    if big.any():
        k[big] = np.mod(k[big], _TWO_PI)
    k /= step  # in [0, 2m]
    nearest = np.rint(k)
    on_line = np.abs(k - nearest) * step <= tol
    out = np.floor(k)
    out *= 2
    out += 1
    np.copyto(out, 2 * nearest, where=on_line)
    n = 4 * m
    np.copyto(out, n - out, where=angle < 0)  # mirror: sector(-x) = 4m - sector(x)
    # mod n of these small integers, exactly (floor(out / n) is exact for them)
    q = out / n
    np.floor(q, out=q)
    q *= n
    out -= q
    out[np.isnan(out)] = UNKNOWN
    return out.astype(np.int16)


def _pairs(pairs: np.ndarray, n_entities: int) -> np.ndarray:
    return np.stack(check_index(pairs, (n_entities, n_entities), "pairs"), axis=1)


def relate(
    points: OrientedPoints,
    pairs: np.ndarray,
    *,
    granularity: int = DEFAULT_GRANULARITY,
    angle_tolerance_rad: float = DEFAULT_ANGLE_TOLERANCE_RAD,
    same_position_tolerance_m: float = DEFAULT_SAME_POSITION_TOLERANCE_M,
) -> np.ndarray:
    """OPRA_m base relation of each pair (A = subject, B = object) at each frame.

    Parameters
    ----------
    points : OrientedPoints
        Positions and headings (rad, counter-clockwise from +x).
    pairs : (n_pairs, 2) int
        Entity indices (subject A, object B), chosen by the caller.
    granularity : int, default=2
        m >= 1 (at most ``MAX_GRANULARITY``).
    angle_tolerance_rad : float, default=1e-9
        An angle within this of a half-line lies on it (even sector). >= 0.
    same_position_tolerance_m : float, default=1e-9
        Positions at most this far apart are equal (the "same" relations). >= 0.

    Returns
    -------
    (n_frames, n_pairs) int16
        ``i * 4m + j`` (distinct positions), ``16m² + s`` (equal positions), ``UNKNOWN`` where
        either sample is masked. See :func:`decode`.
    """
    m = _check_m(granularity)
    tol_p = check_nonneg("same_position_tolerance_m", same_position_tolerance_m)
    check_kind(points, (OrientedPoints,), "points")
    pairs = _pairs(pairs, points.xy.shape[1])
    a, b = pairs[:, 0], pairs[:, 1]
    kw = {"angle_tolerance_rad": angle_tolerance_rad}
    sector(np.zeros(0), m, **kw)  # checks the tolerance even without frames
    n_frames = points.xy.shape[0]
    codes = np.empty((n_frames, a.size), dtype=np.int16)
    # in blocks of frames: the temporaries of a block stay in cache
    step = max(1, _CHUNK_VALUES // max(1, a.size))
    for f0 in range(0, n_frames, step):
        f = slice(f0, min(n_frames, f0 + step))
        codes[f] = _relate_frames(
            points.xy[f], points.heading[f], points.valid[f], a, b, m, kw, tol_p
        )
    return codes


#: (frames × pairs) values per block of :func:`relate`.
_CHUNK_VALUES = 1 << 14


def _relate_frames(xy, heading, valid, a, b, m: int, kw: dict, tol_p: float) -> np.ndarray:
    """The body of :func:`relate` on a block of frames."""
    dx = gather(xy[..., 0], b)
    dx -= gather(xy[..., 0], a)
    dy = gather(xy[..., 1], b)
    dy -= gather(xy[..., 1], a)
    # The direction A -> B is theta + pi * flip with theta in [0, pi], computed from the
    # direction vector or its negation, whichever points into the upper half-plane; B -> A is
    # then theta + pi * (1 - flip). Swapping A and B negates d exactly and gives the same theta,
    # so the converse law holds bit for bit, and for equal headings j = i + 2m exactly.
    flip = (dy < 0) | ((dy == 0) & (dx < 0))
    theta = np.arctan2(np.where(flip, -dy, dy), np.where(flip, -dx, dx))
    ha, hb = gather(heading, a), gather(heading, b)
    n = 4 * m
    half = np.int16(2 * m)
    i = sector(theta - ha, m, **kw)
    i += np.where(flip, half, np.int16(0))
    j = sector(theta - hb, m, **kw)
    j += np.where(flip, np.int16(0), half)
    known = (i >= 0) & (j >= 0)
    i %= n
    j %= n
    codes = i * np.int16(n)
    codes += j
    codes[~known] = UNKNOWN
    same = np.hypot(dx, dy) <= tol_p
    if same.any():
        s = sector(hb[same] - ha[same], m, **kw)
        codes[same] = s + np.int16(n * n)
    codes[~(gather(valid, a) & gather(valid, b))] = UNKNOWN
    return codes


def decode(
    codes: np.ndarray, granularity: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split codes into ``(i, j, same_mask, s)``.

    ``i``, ``j`` are the sectors for distinct positions (``UNKNOWN`` where the code is a "same"
    relation or unknown); ``same_mask`` is True for equal-position relations; ``s`` is the
    same-position sector (``UNKNOWN`` elsewhere). All int16 except the bool mask.
    """
    m = _check_m(granularity)
    codes = np.asarray(codes, dtype=np.int16)
    n = 4 * m
    known = codes != UNKNOWN
    same = codes >= n * n
    distinct = known & ~same
    i = np.where(distinct, codes // n, UNKNOWN).astype(np.int16)
    j = np.where(distinct, codes % n, UNKNOWN).astype(np.int16)
    s = np.where(same, codes - n * n, UNKNOWN).astype(np.int16)
    return i, j, same, s


def _tabulated(fn):
    """``fn(codes, m)``, a function of each code alone, by a lookup table of its values on
    every code of OPRA_m (``UNKNOWN`` … 16m² + 4m - 1): the same result in one pass. Codes
    outside that range go to ``fn`` itself."""

    @functools.cache
    def table(m: int) -> np.ndarray:
        n_codes = n_relations(m)
        values = fn(np.arange(UNKNOWN, n_codes, dtype=np.int16), m)
        return np.roll(values, -1)  # code c at index c, UNKNOWN (-1) last: take(mode="wrap")

    @functools.wraps(fn)
    def wrapper(codes: np.ndarray, granularity: int) -> np.ndarray:
        m = _check_m(granularity)
        c = np.asarray(codes)
        if (
            c.dtype.kind in "iu"
            and c.size
            and int(c.min()) >= UNKNOWN
            and int(c.max()) < n_relations(m)
        ):
            return table(m).take(c, mode="wrap")
        return fn(codes, granularity)

    return wrapper


@_tabulated
def converse(codes: np.ndarray, granularity: int) -> np.ndarray:
    """The converse relation: ``(i, j) -> (j, i)``, ``s -> (4m - s) mod 4m``; UNKNOWN stays."""
    m = _check_m(granularity)
    n = 4 * m
    i, j, same, s = decode(codes, m)
    out = np.where(same, n * n + (n - s) % n, j * n + i).astype(np.int16)
    out[np.asarray(codes) == UNKNOWN] = UNKNOWN
    return out


def _tristate(holds: np.ndarray, codes: np.ndarray) -> np.ndarray:
    out = holds.astype(np.int8)
    out[np.asarray(codes) == UNKNOWN] = UNKNOWN
    return out


def _need_m2(m: int, what: str) -> None:
    if m < 2:
        raise ValueError(f"{what} is defined for granularity m >= 2, got m = {m}")


@_tabulated
def facing_towards(codes: np.ndarray, granularity: int) -> np.ndarray:
    """``qs:FacingTowards``(A, B): B lies within π/m of A's orientation, i ∈ {4m-1, 0, 1}.

    One-sided (A faces B). Does not hold for equal positions (no direction to the object).
    Defined for m >= 2 (Moratz, Dylla & Frommberger 2005; Moratz 2006).
    Returns (n_frames, n_pairs) int8: 1 holds, 0 does not, ``UNKNOWN`` where the code is.
    """
    m = _check_m(granularity)
    _need_m2(m, "facing towards")
    i, _, _, _ = decode(codes, m)
    return _tristate((i == 0) | (i == 1) | (i == 4 * m - 1), codes)


@_tabulated
def facing_away(codes: np.ndarray, granularity: int) -> np.ndarray:
    """``qs:FacingAway``(A, B): B lies within π/m of the direction opposite to A's orientation,
    i ∈ {2m-1, 2m, 2m+1}. Does not hold for equal positions. Defined for m >= 2
    (Moratz, Dylla & Frommberger 2005; Moratz 2006).
    Returns int8 1/0/``UNKNOWN``."""
    m = _check_m(granularity)
    _need_m2(m, "facing away")
    i, _, _, _ = decode(codes, m)
    return _tristate((i >= 2 * m - 1) & (i <= 2 * m + 1), codes)


@_tabulated
def same_direction(codes: np.ndarray, granularity: int) -> np.ndarray:
    """``qs:SameDirection``(A, B): j = (i + 2m) mod 4m for distinct positions, s = 0 for equal
    positions — the base relations parallel orientations produce (Moratz 2006).
    Returns int8 1/0/``UNKNOWN``."""
    m = _check_m(granularity)
    i, j, same, s = decode(codes, m)
    holds = np.where(same, s == 0, (i >= 0) & (j == (i + 2 * m) % (4 * m)))
    return _tristate(holds, codes)


@_tabulated
def opposite_direction(codes: np.ndarray, granularity: int) -> np.ndarray:
    """``qs:OppositeDirection``(A, B): j = i for distinct positions, s = 2m for equal positions
    — the base relations anti-parallel orientations produce (Moratz 2006).
    Returns int8 1/0/``UNKNOWN``."""
    m = _check_m(granularity)
    i, j, same, s = decode(codes, m)
    holds = np.where(same, s == 2 * m, (i >= 0) & (j == i))
    return _tristate(holds, codes)


def calculus(granularity: int) -> Calculus:
    """The base relations of OPRA_m in code order, short names ``"m<i^j"`` / ``"m<s"``
    (:func:`kg.grounding.vocabulary.opra`); every code maps to the IRI ``qs:OPRAFluent``."""
    return _opra_calculus(_check_m(granularity))


def relate_series(
    points: OrientedPoints,
    pairs: np.ndarray,
    *,
    granularity: int = DEFAULT_GRANULARITY,
    angle_tolerance_rad: float = DEFAULT_ANGLE_TOLERANCE_RAD,
    same_position_tolerance_m: float = DEFAULT_SAME_POSITION_TOLERANCE_M,
) -> RelationSeries:
    """:func:`relate` as a :class:`~kg.grounding.series.RelationSeries` whose calculus is
    :func:`calculus` (m)."""
    codes = relate(
        points,
        pairs,
        granularity=granularity,
        angle_tolerance_rad=angle_tolerance_rad,
        same_position_tolerance_m=same_position_tolerance_m,
    )
    ij = _pairs(pairs, points.xy.shape[1])
    return RelationSeries(codes, ij, calculus(granularity), nan_count([(points, ij.ravel())]))


def granularity_of(series: RelationSeries) -> int:
    """The granularity m of an OPRA series (from the size of its calculus)."""
    calc = series.calculus
    if not isinstance(calc, Calculus) or calc.iri != str(QS.OPRAFluent):
        raise ValueError("expected an OPRA RelationSeries (from relate_series)")
    m = round((-4 + float(np.sqrt(16 + 64 * len(calc)))) / 32)
    if n_relations(m) != len(calc):
        raise ValueError(f"an OPRA calculus has 16m² + 4m relations, not {len(calc)}")
    return m


def derived_series(series: RelationSeries, relation_iri: str) -> RelationSeries:
    """The single-class series (1 holds, 0 not, -1 unknown) of a derived OPRA relation
    (``qs:FacingTowards``, ``qs:FacingAway``, ``qs:SameDirection``, ``qs:OppositeDirection``)
    from an OPRA series."""
    m = granularity_of(series)
    try:
        fn = DERIVED[str(relation_iri)]
    except KeyError:
        raise KeyError(
            f"{relation_iri} is not a derived OPRA relation; known: {sorted(DERIVED)}"
        ) from None
    return RelationSeries(fn(series.codes, m), series.pairs, str(relation_iri), series.n_masked_nan)


#: The derived relations, keyed by their ontology class IRI.
DERIVED: dict[str, Callable[[np.ndarray, int], np.ndarray]] = {
    str(QS.FacingTowards): facing_towards,
    str(QS.FacingAway): facing_away,
    str(QS.SameDirection): same_direction,
    str(QS.OppositeDirection): opposite_direction,
}
#: Every relation IRI this module outputs: ``qs:OPRAFluent`` (base relations, with the sectors
#: in the code) and the derived relations.
RELATION_IRIS: tuple[str, ...] = (str(QS.OPRAFluent), *DERIVED)

__all__ = [
    "DERIVED",
    "RELATION_IRIS",
    "calculus",
    "converse",
    "decode",
    "derived_series",
    "facing_away",
    "facing_towards",
    "granularity_of",
    "n_relations",
    "opposite_direction",
    "relate",
    "relate_series",
    "same_direction",
    "sector",
]
