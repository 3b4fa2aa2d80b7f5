"""Whitespace-separated decimal numbers → float64, vectorised, bit-identical to ``strtod``.

Text sensor formats (NTU RGB+D ``.skeleton``, Kinect joint dumps) are mostly numbers like
``-0.1159187`` or ``1032.328``. numpy's parsers (``np.fromstring``, ``np.loadtxt``) convert one
token at a time and hold the GIL while they do: about 15 M tokens/s per core here, while a
6-body NTU frame has 1,867 tokens. This module converts a whole buffer with array operations:

1. the bytes are mapped through two 256-entry tables (``bytes.translate``): a class (whitespace,
   digit, point, sign, exponent mark, other) and a digit code (0–9, ``0x80`` for the point);
   the token boundaries are the edges of the non-whitespace runs;
2. each token is read as the 16 bytes that end where it ends — two unaligned 64-bit words from
   an overlapping view, the bytes before the token masked off by its length — and its digits
   are combined eight at a time with the SWAR multiply–shift steps (as in simdjson's
   ``parse_eight_digits_unrolled``) into the integer ``m'`` of all its digits, the point read
   as a zero digit; the point's column ``f`` (digits after it) comes from the ``0x80`` bit's
   position. With ``r = m' % 10**f`` (the digits right of the point) the true mantissa ``m``
   satisfies ``10 m = m' + 9 r``;
3. the value is ``±(m' + 9 r) / 10**(f + 1)`` (``±m'`` without a point);
4. tokens this does not cover — an exponent (``7.2E-05``), more than 16 characters, ``10 m``
   of 2**53 or more (NTU's 17-digit body IDs) — are converted one by one with ``float``: a
   handful per frame.

**Exactness.** ``10 m`` is an exact integer below 2**53 (uint64 arithmetic, then an exact
conversion) and ``10**(f + 1)`` is exact (``f <= 15``), so the one IEEE division is correctly
rounded: the result is the correctly rounded value of the
decimal, which is what ``strtod`` and ``float`` return — bit-identical (``-0`` gives ``-0.0``).

**Refused** (:class:`NotDecimalTextError`, with the byte offset): a byte that is not part of a
decimal number (so also ``nan`` and ``inf``), two points or a misplaced sign in a token, a
token without digits. The caller decides what to do next; the NTU reader falls back to numpy's
parser and then to its line-checking path, which names the line and frame.

The buffer is cut into chunks at whitespace and the chunks are converted on a thread pool: the
work is numpy kernels, which release the GIL.
"""

from __future__ import annotations

import itertools
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from kg.base.runtime import usable_cores

__all__ = [
    "DEFAULT_CHUNK_BYTES",
    "DecimalText",
    "NotDecimalTextError",
    "parse_decimal_text",
    "parse_decimals",
]

#: Bytes per chunk: large enough that the per-chunk Python steps do not matter, small enough
#: that a chunk's temporaries stay in the cache.
DEFAULT_CHUNK_BYTES = 1 << 20
#: Tokens longer than this go through ``float`` (two 64-bit words of digits).
_WORD_CHARS = 16
_PAD = _WORD_CHARS  # zero bytes before each chunk, so that every 16-byte read is in bounds

_WS, _DIGIT, _POINT, _MINUS, _PLUS, _EXP, _OTHER = range(7)


def _table(mapping: dict[int, int], default: int) -> bytes:
    t = bytearray([default]) * 256
    for k, v in mapping.items():
        t[k] = v
    return bytes(t)


_DIGITS = range(ord("0"), ord("9") + 1)
_CLASS = _table(
    {
        **{c: _WS for c in (9, 10, 11, 12, 13, 32)},
        **{c: _DIGIT for c in _DIGITS},
        ord("."): _POINT,
        ord("-"): _MINUS,
        ord("+"): _PLUS,
        ord("e"): _EXP,
        ord("E"): _EXP,
    },
    _OTHER,
)
_POINT_CODE = 0x80
_CODE = _table({**{c: c - ord("0") for c in _DIGITS}, ord("."): _POINT_CODE}, 0)

_U64 = np.uint64
_LOW_NIBBLES = _U64(0x0F0F0F0F0F0F0F0F)
_HIGH_BITS = _U64(0x8080808080808080)
_POW10_INT = np.array([10**k for k in range(17)], dtype=np.uint64)
_POW10 = np.array([10.0**k for k in range(18)])
_EXACT_LIMIT = _U64(2**53)


def _keep_masks() -> tuple[np.ndarray, np.ndarray]:
    """Per token length L: masks of the bytes of the (high, low) words that belong to the token
    (the last L of the 16 bytes; little-endian, so the high bytes of each word)."""
    hi = np.zeros(_WORD_CHARS + 1, dtype=np.uint64)
    lo = np.zeros(_WORD_CHARS + 1, dtype=np.uint64)
    for n in range(_WORD_CHARS + 1):
        in_lo, in_hi = min(n, 8), max(n - 8, 0)
        lo[n] = ((1 << 64) - 1) ^ ((1 << (8 * (8 - in_lo))) - 1)
        hi[n] = ((1 << 64) - 1) ^ ((1 << (8 * (8 - in_hi))) - 1) if in_hi else 0
    return hi, lo


_KEEP_HI, _KEEP_LO = _keep_masks()
_BLOCK = np.dtype((np.void, _WORD_CHARS))


class NotDecimalTextError(ValueError):
    """The buffer holds something other than whitespace-separated decimal numbers."""

    def __init__(self, offset: int, reason: str) -> None:
        super().__init__(f"byte {offset}: {reason}")
        self.offset = offset
        self.reason = reason


@dataclass(frozen=True)
class DecimalText:
    """The numbers of a text, and the verbatim text of those converted one by one.

    values : (n,) float64, every token in order
    verbatim_index : (m,) int64, ascending — the tokens converted with ``float`` (an exponent,
        more than 16 characters, or ``10 m >= 2**53``), whose text may say more than a float64
        holds (e.g. a 17-digit integer ID)
    verbatim : their text, in the same order
    """

    values: np.ndarray
    verbatim_index: np.ndarray
    verbatim: tuple[bytes, ...]

    def text_of(self, index: np.ndarray) -> list[bytes | None]:
        """The verbatim text of each token of ``index`` (None where it was not kept)."""
        index = np.asarray(index, dtype=np.int64)
        at = np.searchsorted(self.verbatim_index, index)
        found = at < self.verbatim_index.size
        found[found] = self.verbatim_index[at[found]] == index[found]
        return [
            self.verbatim[a] if f else None
            for a, f in zip(at.tolist(), found.tolist(), strict=True)
        ]


def parse_decimals(
    data: bytes | bytearray | memoryview,
    *,
    workers: int | None = None,
    chunk_bytes: int = DEFAULT_CHUNK_BYTES,
) -> np.ndarray:
    """Every whitespace-separated decimal number of ``data``, in order, as float64 (the values
    of :func:`parse_decimal_text`, which documents the parameters and errors)."""
    return parse_decimal_text(data, workers=workers, chunk_bytes=chunk_bytes).values


def parse_decimal_text(
    data: bytes | bytearray | memoryview,
    *,
    workers: int | None = None,
    chunk_bytes: int = DEFAULT_CHUNK_BYTES,
) -> DecimalText:
    """Every whitespace-separated decimal number of ``data``, in order, as float64, with the
    verbatim text of the tokens converted one by one.

    Parameters
    ----------
    data : bytes-like
        ASCII text; tokens like ``12``, ``-0.25``, ``+3.``, ``.5``, ``7.2E-05``.
    workers : int, optional
        Threads (default: the usable cores); the result does not depend on it.
    chunk_bytes : int
        Nominal chunk size (each chunk ends at the next whitespace). A buffer of one chunk is
        converted in this thread (a pool would cost more than it saves).

    Raises
    ------
    NotDecimalTextError
        For a token that is not a decimal number, with its byte offset in ``data`` (the first
        offending token of its kind in the first chunk that has one).
    """
    threads = workers or usable_cores()
    if chunk_bytes < 1:
        raise ValueError(f"chunk_bytes must be >= 1, got {chunk_bytes}")
    data = bytes(data)
    bounds = _chunk_bounds(data, chunk_bytes)
    spans = list(itertools.pairwise(bounds))
    width = min(len(spans), threads)
    if width <= 1:
        parts = [_parse_chunk(data, s, e) for s, e in spans]
    else:
        with ThreadPoolExecutor(max_workers=width) as pool:
            parts = list(pool.map(lambda se: _parse_chunk(data, *se), spans))
    if not parts:
        return DecimalText(np.zeros(0), np.zeros(0, dtype=np.int64), ())
    first = np.cumsum([0] + [p[0].size for p in parts[:-1]])
    return DecimalText(
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] + f for p, f in zip(parts, first.tolist(), strict=True)]),
        tuple(itertools.chain.from_iterable(p[2] for p in parts)),
    )


def _chunk_bounds(data: bytes, chunk_bytes: int) -> list[int]:
    """Chunk edges at whitespace (a token never spans two chunks)."""
    out, pos, n = [0], chunk_bytes, len(data)
    while pos < n:
        cut = min((i for i in (data.find(w, pos) for w in b" \n") if i >= 0), default=-1)
        if cut < 0:
            break
        out.append(cut)
        pos = cut + chunk_bytes
    out.append(n)
    return out


_NOTHING = (np.zeros(0), np.zeros(0, dtype=np.int64), [])


def _parse_chunk(data: bytes, s: int, e: int) -> tuple[np.ndarray, np.ndarray, list[bytes]]:
    """Values of the chunk ``data[s:e]``, and the index and text of its one-by-one tokens."""
    text = data[s:e]
    if not text:
        return _NOTHING
    cls = np.frombuffer(text.translate(_CLASS), dtype=np.uint8)
    if (cls == _OTHER).any():
        i = int(np.argmax(cls == _OTHER))
        raise NotDecimalTextError(s + i, f"byte {text[i : i + 1]!r} is not part of a number")
    tok = cls != _WS
    change = np.empty(tok.size + 1, dtype=bool)  # change[i]: tok[i - 1] != tok[i]
    change[0], change[-1] = tok[0], tok[-1]
    np.not_equal(tok[1:], tok[:-1], out=change[1:-1])
    edges = np.flatnonzero(change)
    starts, ends = edges[0::2], edges[1::2]
    n = starts.size
    if n == 0:
        return _NOTHING
    length = ends - starts
    single = length > _WORD_CHARS
    exp_marks = np.flatnonzero(cls == _EXP) if (cls == _EXP).any() else None
    if exp_marks is not None:
        single[np.searchsorted(starts, exp_marks, side="right") - 1] = True
    # the 16 bytes ending at each token's end (an overlapping view of 16-byte items), as two
    # words; the 16 bytes before the chunk are read too (zeros before the first chunk)
    before = min(s, _PAD)
    code = data[s - before : e].translate(_CODE)
    if before < _PAD:
        code = bytes(_PAD - before) + code
    blocks = np.ndarray((len(code) - 15,), dtype=_BLOCK, buffer=code, strides=(1,))
    pair = blocks[ends].view("<u8").reshape(n, 2)  # [i] = bytes ends[i] - 16 .. ends[i] - 1
    short = np.minimum(length, _WORD_CHARS).astype(np.uint8)
    hi = pair[:, 0] & np.take(_KEEP_HI, short)
    lo = pair[:, 1] & np.take(_KEEP_LO, short)
    # the point: its byte (0x80 bit) gives the digits after it; then it reads as a zero digit
    p_lo, p_hi = lo & _HIGH_BITS, hi & _HIGH_BITS
    n_points = np.bitwise_count(p_lo)
    n_points += np.bitwise_count(p_hi)
    two = n_points > 1
    if two.any() and (two & ~single).any():
        j = int(np.argmax(two & ~single))
        raise NotDecimalTextError(s + int(starts[j]), "two decimal points in one number")
    has_point = n_points == 1
    # a point in byte j of a word is its bit 8j + 7, so bitwise_count(p - 1) >> 3 = j; for a
    # word without a point p - 1 has 64 bits set, giving 8
    p_lo -= _U64(1)
    p_hi -= _U64(1)
    j_lo = np.bitwise_count(p_lo) >> np.uint8(3)
    j_hi = np.bitwise_count(p_hi) >> np.uint8(3)
    # digits after the point: 7 - j_lo (low word) or 15 - j_hi (high word; j_lo = 8 then)
    frac = np.uint8(15) - j_hi
    frac -= j_lo
    frac += (j_lo == 8) * np.uint8(8)
    frac *= has_point
    first = cls[starts]
    signed = (first - np.uint8(_MINUS)) <= np.uint8(_PLUS - _MINUS)
    _check_signs(cls, s, starts, signed, single, exp_marks)
    no_digits = length - signed - has_point < 1
    if no_digits.any() and (no_digits & ~single).any():
        j = int(np.argmax(no_digits & ~single))
        raise NotDecimalTextError(s + int(starts[j]), "a sign or point without digits")
    lo &= _LOW_NIBBLES
    hi &= _LOW_NIBBLES
    mantissa = _eight_digits(hi)
    mantissa *= _U64(10**8)
    mantissa += _eight_digits(lo)  # all digits, the point read as a zero digit
    # with r the digits right of the point (f of them): the value is (m' + 9 r) / 10**(f + 1)
    right = mantissa % np.take(_POW10_INT, frac)
    right *= _U64(9)
    mantissa += right
    single |= mantissa >= _EXACT_LIMIT
    out = mantissa.astype(np.float64)
    frac += has_point
    out /= np.take(_POW10, frac)
    np.negative(out, out=out, where=first == _MINUS)
    ones = np.flatnonzero(single)
    verbatim = []
    for j in ones.tolist():  # exponents, long tokens: the standard conversion
        token = text[starts[j] : ends[j]]
        try:
            out[j] = float(token)
        except ValueError:
            raise NotDecimalTextError(s + int(starts[j]), f"{token!r} is not a number") from None
        verbatim.append(token)
    return out, ones, verbatim


def _eight_digits(w: np.ndarray) -> np.ndarray:
    """The 8-digit integers of words holding one digit (0–9) per byte, first digit in the
    lowest byte: pairs, then quadruples, then the eight (SWAR multiply–shift)."""
    w *= _U64(10 * 256 + 1)
    w >>= _U64(8)
    w &= _U64(0x00FF00FF00FF00FF)
    w *= _U64(100 * 65536 + 1)
    w >>= _U64(16)
    w &= _U64(0x0000FFFF0000FFFF)
    w *= _U64(10000 * 2**32 + 1)
    w >>= _U64(32)
    return w


def _check_signs(cls, s, starts, signed, single, exp_marks) -> None:
    """A sign is allowed as a token's first byte, and right after an exponent mark (those
    tokens go through ``float``, which checks them)."""
    is_sign = (cls - np.uint8(_MINUS)) <= np.uint8(_PLUS - _MINUS)
    allowed = int(np.count_nonzero(signed))
    if exp_marks is not None:
        after = exp_marks + 1
        allowed += int(np.count_nonzero(is_sign[after[after < cls.size]]))
    if int(np.count_nonzero(is_sign)) == allowed:
        return
    at = np.flatnonzero(is_sign)
    tok = np.searchsorted(starts, at, side="right") - 1
    after_mark = np.zeros(at.size, dtype=bool)
    if exp_marks is not None:
        after_mark = np.isin(at - 1, exp_marks)
    bad = (at != starts[tok]) & ~after_mark
    i = int(at[bad][0]) if bad.any() else int(at[0])
    raise NotDecimalTextError(s + i, "a sign inside a number")
