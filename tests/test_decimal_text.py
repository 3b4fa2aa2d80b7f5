"""The vectorised decimal parser: bit-identical to ``float`` (strtod) on every number it reads,
independent of threads and chunk size, and refusing what is not a decimal number."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from perception.readers.decimal_text import (
    NotDecimalTextError,
    parse_decimal_text,
    parse_decimals,
)


def _bits(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).view(np.int64)


def _reference(text: bytes) -> np.ndarray:
    return np.array([float(t) for t in text.split()], dtype=np.float64)


_FINITE = st.floats(allow_nan=False, allow_infinity=False, width=64)
_FORMATS = st.sampled_from(["{:.7g}", "{:.9g}", "{!r}", "{:.3f}", "{:.15g}", "{:.0f}", "{:e}"])


@st.composite
def _token(draw) -> str:
    kind = draw(st.integers(0, 5))
    if kind == 0:  # an integer, possibly long (17-digit body IDs) or signed
        return str(draw(st.integers(-(10**19), 10**19)))
    if kind == 1:  # digits and a point anywhere, leading zeros, trailing point, sign
        digits = draw(st.text("0123456789", min_size=1, max_size=17))
        cut = draw(st.integers(0, len(digits)))
        sign = draw(st.sampled_from(["", "-", "+"]))
        return f"{sign}{digits[:cut]}.{digits[cut:]}"
    value = draw(_FINITE.filter(lambda v: abs(v) < 1e300))
    return draw(_FORMATS).format(value)


_SEPARATORS = st.sampled_from([" ", "\n", "\t", "  ", "\r\n", " \n"])


@st.composite
def _texts(draw) -> bytes:
    tokens = draw(st.lists(_token(), max_size=60))
    seps = draw(st.lists(_SEPARATORS, min_size=len(tokens) + 1, max_size=len(tokens) + 1))
    lead = draw(st.sampled_from(["", " ", "\n"]))
    return (lead + "".join(t + s for t, s in zip(tokens, seps[1:], strict=True))).encode()


@settings(max_examples=400, deadline=None)
@given(_texts(), st.sampled_from([1, 7, 64, 1 << 20]), st.integers(1, 3))
def test_bit_identical_to_float(text, chunk_bytes, workers):
    got = parse_decimals(text, chunk_bytes=chunk_bytes, workers=workers)
    ref = _reference(text)
    assert got.shape == ref.shape
    assert np.array_equal(_bits(got), _bits(ref)), [
        (t, g, r) for t, g, r in zip(text.split(), got, ref, strict=True) if g != r or
        math.copysign(1, g) != math.copysign(1, r)
    ][:3]  # fmt: skip


def test_hand_picked_numbers():
    tokens = [
        "0", "-0", "+0", "-0.0", "5.", ".5", "-.5", "007", "0.1", "0.2", "0.3", "1032.328",
        "-0.1159187", "72057594037931648", "9007199254740993", "999999999999999",
        "9999999999999999", "0.000000000000001", "-7.257856E-05", "1e22", "1.5e-320",
        "123456789012345678901234", "2", "25",
    ]  # fmt: skip
    text = " ".join(tokens).encode()
    assert np.array_equal(_bits(parse_decimals(text)), _bits(_reference(text)))


def test_every_chunking_and_thread_count_agree():
    rng = np.random.default_rng(3)
    values = rng.normal(scale=rng.choice([1e-3, 1, 1e3], 6000))
    text = "\n".join(" ".join(f"{v:.7g}" for v in row) for row in values.reshape(-1, 12))
    text = text.encode()
    ref = parse_decimals(text, workers=1, chunk_bytes=1 << 30)
    assert np.array_equal(_bits(ref), _bits(_reference(text)))
    for chunk in (1, 13, 4096):
        for workers in (1, 2, 4):
            got = parse_decimals(text, workers=workers, chunk_bytes=chunk)
            assert np.array_equal(_bits(got), _bits(ref)), (chunk, workers)


def test_verbatim_text_of_the_tokens_converted_one_by_one():
    """Tokens a float64 may not hold (17-digit IDs, exponents, long ones) keep their text, at
    their global index, whatever the chunking and the threads."""
    long_ids = [72057594037931648 + 4 * k for k in range(40)]
    rows = [f"{i} 0 1 0.25 -7.257856E-05 {'9' * 20} 3.5" for i in long_ids]
    text = "\n".join(rows).encode()
    verbatim_cols = (0, 4, 5)
    expect = [k * 7 + c for k in range(len(rows)) for c in verbatim_cols]
    for chunk, workers in ((1 << 20, 1), (13, 2), (200, 3)):
        got = parse_decimal_text(text, chunk_bytes=chunk, workers=workers)
        assert got.verbatim_index.tolist() == expect
        assert got.verbatim == tuple(text.split()[i] for i in expect)
        ids = got.text_of(np.arange(len(rows)) * 7)
        assert [int(t) for t in ids] == long_ids  # exact, where float64 rounds them
        assert got.text_of(np.array([1, 3, 6])) == [None, None, None]  # short, converted exactly
        assert np.array_equal(_bits(got.values), _bits(_reference(text)))


def test_empty_and_blank():
    assert parse_decimals(b"").shape == (0,)
    assert parse_decimals(b" \n\t ").shape == (0,)


@pytest.mark.parametrize(
    "text, offset, reason",
    [
        (b"1 2 nan 3", 4, "not part of a number"),
        (b"1 inf", 2, "not part of a number"),
        (b"1.2.3 4", 0, "two decimal points"),
        (b"7 1-2", 3, "a sign inside a number"),
        (b"7 --2", 3, "a sign inside a number"),
        (b"3 - 4", 2, "without digits"),
        (b"3 . 4", 2, "without digits"),
        (b"3 -. 4", 2, "without digits"),
        (b"1 2,5", 3, "not part of a number"),
        (b"1 1e5e3", 2, "is not a number"),
        (b"1 1e", 2, "is not a number"),
    ],
)
def test_refuses_what_is_not_a_decimal_number(text, offset, reason):
    with pytest.raises(NotDecimalTextError, match=reason) as info:
        parse_decimals(text)
    assert info.value.offset == offset
    if b"nan" not in text and b"inf" not in text:  # float() reads those; the parser refuses
        with pytest.raises(ValueError):  # what float() refuses too
            [float(t) for t in text.split()]


def test_refusal_offset_is_in_the_whole_buffer_not_the_chunk():
    text = b"1.5 " * 10_000 + b"x"
    with pytest.raises(NotDecimalTextError) as info:
        parse_decimals(text, chunk_bytes=1000, workers=2)
    assert info.value.offset == len(text) - 1


def test_bad_chunk_size():
    with pytest.raises(ValueError, match="chunk_bytes"):
        parse_decimals(b"1", chunk_bytes=0)
