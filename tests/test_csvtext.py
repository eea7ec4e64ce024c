"""The one CSV renderer (gcasing/io/csvtext.py) against Python's own float and CSV texts.

Numbers: every rendered float reads back to the same double, and is the same decimal
number as Python's ``repr`` (both are the shortest round-trip decimal, so they may differ
in notation only: ``2`` / ``2.0``, ``0.00001`` / ``1e-05``). Text: quoted exactly where
RFC 4180 needs it, read back unchanged by :mod:`csv`.
"""

from __future__ import annotations

import csv
import io
import math
import struct
from decimal import Decimal

import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcasing.io.csvtext import csv_lines, number_texts


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


FIXED = [
    0.0,
    -0.0,
    1.0,
    2.0,
    100.0,
    0.1,
    1e-5,
    1.5e-7,
    1e15,
    1e16,
    1e22,
    5e-324,
    2.2250738585072014e-308,
    1.7976931348623157e308,
    0.30000000000000004,
    -123456.789,
    123456789012345680.0,
]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=40))
def test_floats_read_back_exactly_as_the_shortest_decimal(values: list[float]) -> None:
    values = FIXED + values
    lines = csv_lines([pa.array(values, pa.float64())]).decode().splitlines()
    assert len(lines) == len(values)
    for value, text in zip(values, lines, strict=True):
        assert _bits(float(text)) == _bits(value), (value, text)
        assert Decimal(text) == Decimal(repr(value)), (value, text)  # the same digits as repr
    assert number_texts(values) == lines


def test_missing_numbers_are_empty_fields() -> None:
    column = np.array([1.0, np.nan, 3.0])
    arrays = [pa.array(column, mask=np.isnan(column)), pa.array([None, 7, -2], pa.int64())]
    assert csv_lines(arrays) == b"1,\n,7\n3,-2\n"
    assert number_texts([None, math.nan, math.inf, -math.inf, 0.5]) == ["", "", "", "", "0.5"]
    assert csv_lines([pa.array([], pa.float64())]) == b""


_TEXT = st.text(alphabet=st.sampled_from(list('ab ,"\n\ré;')), max_size=8)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(_TEXT, _TEXT), min_size=1, max_size=20))
def test_text_is_quoted_where_it_must_be_and_reads_back(rows: list[tuple[str, str]]) -> None:
    arrays = [pa.array([r[k] or None for r in rows], pa.string()) for k in (0, 1)]
    text = csv_lines([*arrays, pa.array([1.0] * len(rows))]).decode()
    back = list(csv.reader(io.StringIO(text, newline="")))
    assert back == [[a, b, "1"] for a, b in rows]
    # Each field alone: quoted (its quotes doubled) exactly where it must be.
    column = [f for r in rows for f in r]
    expected = "".join(
        ('"' + f.replace('"', '""') + '"' if any(c in f for c in ',"\r\n') else f) + "\n"
        for f in column
    )
    assert csv_lines([pa.array([f or None for f in column], pa.string())]).decode() == expected


def test_a_plain_line_is_what_csv_writes() -> None:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(["assembled", "a,b", 'say "x"', "0.25"])
    arrays = [pa.array([s]) for s in ("assembled", "a,b", 'say "x"')] + [pa.array([0.25])]
    assert csv_lines(arrays).decode() == out.getvalue()


@pytest.mark.parametrize("rows", [1, 70_000])
def test_sliced_and_long_arrays(rows: int) -> None:
    values = np.arange(rows + 3, dtype=float) / 8
    sliced = pa.array(values).slice(3, rows)
    lines = csv_lines([sliced]).decode().splitlines()
    assert [float(x) for x in lines] == values[3:].tolist()
