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

__all__ = ["csv_lines", "number_texts"]

_STRUCTURAL = r'[,"\r\n]'  # a text field holding one of these is quoted


def csv_lines(arrays: Sequence[Any]) -> bytes:
    """The CSV lines of Arrow arrays of equal length (float64, int64 or string), one
    line per row, each ending with ``\\n``; no header."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.compute as pc

    if not arrays or len(arrays[0]) == 0:
        return b""
    fields = []
    cast: list[tuple[Any, Any]] = []  # numeric columns and their text
    for array in arrays:
        if pa.types.is_string(array.type):
            array = pc.dictionary_encode(array)
        if pa.types.is_dictionary(array.type):
            # Text: each distinct value quoted once (:func:`_quoted`), then decoded.
            values = [_quoted(v) for v in array.dictionary.to_pylist()]
            array = pa.DictionaryArray.from_arrays(
                array.indices, pa.array(values, type=pa.string())
            ).cast(pa.string())
        else:
            # A column equal to one already cast (a condition's raw and unit values
            # where they agree) is cast once.
            same = next((text for seen, text in cast if seen.equals(array)), None)
            text = pc.cast(array, pa.string()) if same is None else same
            cast.append((array, text))
            array = text
        fields.append(array)
    lines = pc.binary_join_element_wise(*fields, ",", null_handling="replace", null_replacement="")
    # Each line with its line feed; the string array's data buffer is then the text.
    ended = pc.binary_join_element_wise(lines, pa.scalar(""), "\n")
    if isinstance(ended, pa.ChunkedArray):
        ended = ended.combine_chunks()
    offsets = np.frombuffer(ended.buffers()[1], dtype=np.int32)
    first, last = offsets[ended.offset], offsets[ended.offset + len(ended)]
    return bytes(memoryview(ended.buffers()[2])[first:last])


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
