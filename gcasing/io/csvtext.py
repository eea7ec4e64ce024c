"""CSV text of typed columns, rendered column by column by Arrow (pyarrow, imported here).

The one renderer of the rows of every CSV file gcasing writes (the rows of ``scan``,
``check --format csv``): whole columns go through Arrow's compute kernels, never a
Python call per value. The rendering (docs/cli.md, "CSV output"):

- a float64 is written as the shortest decimal text that reads back to the same
  double (Arrow's cast to string: ``2``, ``0.1``, ``0.00001``, ``1.5e-7``, ``1e+16``), and
  an int64 in decimal; a null (NaN, an infinity, a missing value) is an empty field;
- a text field is quoted only where it must be (RFC 4180) — it holds a comma, a double
  quote, a carriage return or a line feed — with its double quotes doubled; an empty or
  missing text is an empty field (text from files reaches it escaped,
  :func:`gcasing.text.shown`, so a control character never does);
- fields are separated by ``,`` and every line ends with ``\\n``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

__all__ = ["csv_buffer", "csv_lines", "number_texts"]

_STRUCTURAL = r'[,"\r\n]'  # a text field holding one of these is quoted
_SAMPLE = 256  # a number column's first values, to see whether its values repeat
_DISTINCT = 64  # ... they may when the sample has at most this many distinct values
_REPEATS = 16  # ... and do when the column has a distinct value to this many rows


def csv_lines(arrays: Sequence[Any]) -> bytes:
    """The CSV lines of Arrow arrays of equal length (float64, int64, string or a
    dictionary of strings), one line per row, each ending with ``\\n``; no header."""
    return bytes(csv_buffer(arrays))


def csv_buffer(arrays: Sequence[Any]) -> memoryview:
    """:func:`csv_lines` as a view of the text's buffer (no copy of it).

    Whole columns go through Arrow's kernels: a column whose rows all hold one value
    (a block's status, kind, class, case, ...) is rendered once, a scalar; a text
    column's distinct values are quoted once (:func:`_text_field`); a number column's
    values are cast to text (``pyarrow.compute.cast``), its distinct ones only where they
    repeat (:func:`_number_field`); one ``binary_join_element_wise`` then makes the
    lines, the line feed in the last field."""
    import pyarrow as pa
    import pyarrow.compute as pc

    n = len(arrays[0]) if arrays else 0
    if n == 0:
        return memoryview(b"")
    cast: list[tuple[Any, Any]] = []  # number columns cast so far, and their text
    pieces: list[Any] = []  # string arrays and, for runs of one-value columns, str
    for k, array in enumerate(arrays):
        end = "\n" if k == len(arrays) - 1 else ""
        if pa.types.is_string(array.type) or pa.types.is_dictionary(array.type):
            piece = _text_field(array, end)
        else:
            piece = _number_field(array, cast, end)
        if isinstance(piece, str) and pieces and isinstance(pieces[-1], str):
            pieces[-1] += "," + piece
        else:
            pieces.append(piece)
    if len(pieces) == 1 and isinstance(pieces[0], str):
        return memoryview(pieces[0].encode("utf-8") * n)
    if len(pieces) == 1:
        lines = pieces[0]
    else:
        scalars = [pa.scalar(p, pa.string()) if isinstance(p, str) else p for p in pieces]
        lines = pc.binary_join_element_wise(
            *scalars, ",", null_handling="replace", null_replacement=""
        )
    return _text_buffer(lines)


def _text_buffer(lines: Any) -> memoryview:
    """The characters of a string array (no nulls) one after the other."""
    import numpy as np

    offsets = np.frombuffer(lines.buffers()[1], dtype=np.int32)
    first, last = offsets[lines.offset], offsets[lines.offset + len(lines)]
    return memoryview(lines.buffers()[2])[first:last]


def _text_field(array: Any, end: str) -> Any:
    """A text column's fields followed by ``end``: a ``str`` when every row holds the
    same one (an empty field for a null), else a string array (null: an empty field
    but where ``end`` is given). Each distinct value is quoted once (:func:`_quoted`)
    and the rows take theirs (Arrow's dictionary decoding)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if not pa.types.is_dictionary(array.type):
        array = pc.dictionary_encode(array)
    indices = array.indices
    values = [(_quoted(v) or "") + end for v in array.dictionary.to_pylist()]
    nulls = indices.null_count
    if nulls == len(indices):
        return end
    if nulls == 0:
        bounds = pc.min_max(indices)
        if bounds["min"] == bounds["max"]:
            return values[bounds["min"].as_py()]
    if nulls and end:
        indices = pc.fill_null(indices, pa.scalar(len(values), indices.type))
        values.append(end)
    return pc.take(pa.array(values, type=pa.string()), indices)


def _number_field(array: Any, cast: list[tuple[Any, Any]], end: str) -> Any:
    """A number column's fields (:func:`_text_field`'s forms): its values cast to text,
    once each where they repeat (the first :data:`_SAMPLE` values tell: a grid's
    coordinates do), else the whole column — or the text of an equal column in ``cast``
    (a condition's raw and unit values where they agree), which gets this one."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if pc.count_distinct(array.slice(0, _SAMPLE), mode="all").as_py() <= _DISTINCT:
        coded = pc.dictionary_encode(array)
        if len(coded.dictionary) * _REPEATS <= len(array):
            texts = pc.cast(coded.dictionary, pa.string())
            return _text_field(pa.DictionaryArray.from_arrays(coded.indices, texts), end)
    text = next((text for seen, text in cast if seen.equals(array)), None)
    if text is None:
        text = pc.cast(array, pa.string())
        cast.append((array, text))
    if end:
        text = pc.binary_join_element_wise(
            text, pa.scalar(""), end, null_handling="replace", null_replacement=""
        )
    return text


def number_texts(values: Sequence[float | None]) -> list[str]:
    """The CSV fields of a few numbers, rendered as :func:`csv_lines` renders a float64
    column (an empty field for ``None``, NaN or an infinity)."""
    import math

    import pyarrow as pa
    import pyarrow.compute as pc

    finite = [None if v is None or not math.isfinite(v) else float(v) for v in values]
    texts = pc.cast(pa.array(finite, type=pa.float64()), pa.string()).to_pylist()
    return [t or "" for t in texts]


def _quoted(text: str | None) -> str | None:
    """One text field (``None``: null), quoted where it holds a structural character."""
    if text is None or not re.search(_STRUCTURAL, text):
        return text
    return '"' + text.replace('"', '""') + '"'
