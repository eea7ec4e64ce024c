"""A scan's rows as files: one robot's CSV or Parquet section, block by block.

:class:`CsvSection` writes the CSV lines of each :class:`gcasing.io.rows.RowBlock` to a
temporary file as it comes (:func:`gcasing.io.csvtext.csv_buffer`); :class:`ParquetSection`
writes the same typed columns as Parquet row groups (:mod:`gcasing.io.parquet`). Rows a
per-pose evaluation gave conditions the batch did not know get their columns at the end
(:func:`_widened`), the same way for both.
"""

from __future__ import annotations

import contextlib
import csv
import os
import shutil
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from gcasing.io import outputs
from gcasing.io.rows import RowBlock, column_types, csv_header

__all__ = ["CsvSection", "Joined", "ParquetSection", "parquet_schema"]

UTF8 = ("utf-8", "utf8")


JOIN_ROWS = 1 << 14
"""Blocks are gathered into one of at least this many rows before their columns are made
(:class:`Joined`): Arrow's kernels then run a few times a scan, not a few per slab."""


class Joined:
    """Consecutive blocks gathered into blocks of at least ``rows`` rows
    (:meth:`RowBlock.concatenate`; a block that does not :meth:`RowBlock.joins` the
    gathered ones starts a new one)."""

    def __init__(self, rows: int = JOIN_ROWS) -> None:
        self.rows = rows
        self._blocks: list[RowBlock] = []
        self._count = 0

    def add(self, block: RowBlock) -> list[RowBlock]:
        """The blocks ready with ``block`` added (none, one or two)."""
        ready = self.flush() if self._blocks and not self._blocks[0].joins(block) else []
        self._blocks.append(block)
        self._count += len(block)
        return ready + self.flush() if self._count >= self.rows else ready

    def flush(self) -> list[RowBlock]:
        """The gathered blocks as one (none if there are none)."""
        blocks, self._blocks, self._count = self._blocks, [], 0
        return [RowBlock.concatenate(blocks)] if blocks else []


class CsvSection:
    """One robot's CSV rows, written block by block to a temporary file.

    The header needs every condition name, which the batch knows (``names``) but a
    row evaluated per pose may add to. The file starts with the header of ``names``, and
    lines go out with them (:func:`gcasing.io.csvtext.csv_buffer` of
    :meth:`RowBlock.columns`, blocks gathered by :class:`Joined`); rows that have others
    are kept, and :meth:`finish` (or :meth:`write_to`) then reads the lines back typed
    and writes them again with the full set, the new columns given as the Parquet rows'
    are (:func:`_widened`).
    """

    def __init__(self, task_names: Sequence[str], names: Iterable[str], directory: Path) -> None:
        self.task_names = tuple(task_names)
        self.names = sorted(set(names))
        self._known = frozenset(self.names)
        self._extra: dict[int, Any] = {}  # row number → row with conditions beyond names
        self._rows = 0
        self._joined = Joined()
        fd, self.path = outputs.temporary(directory, ".csv.part")
        self._file: IO[bytes] = os.fdopen(fd, "wb")
        self._file.write(_header_line(self.task_names, self.names))

    def add(self, block: RowBlock) -> None:
        """Add the rows of ``block`` (written once enough are gathered)."""
        for i, r in block.others.items():
            if not r.conditions().keys() <= self._known:
                self._extra[self._rows + i] = r
        self._rows += len(block)
        if len(block):
            self._write(self._joined.add(block))

    def _write(self, blocks: list[RowBlock]) -> None:
        from gcasing.io.csvtext import csv_buffer

        for block in blocks:
            self._file.write(csv_buffer(block.columns(self.names)))

    def _names(self) -> list[str]:
        """Every condition of the rows: the batch's and those of the rows kept."""
        return sorted(set(self.names).union(*(r.conditions() for r in self._extra.values())))

    def finish(self) -> Path:
        """The whole CSV (header and rows), finished: a temporary file in the section's
        folder (:func:`gcasing.io.outputs.temporary`) for the caller to rename into place
        (:func:`gcasing.io.outputs.commit`), as :meth:`ParquetSection.finish` — no copy of
        the lines unless the columns are widened; the section's other temporary file is
        removed."""
        self._write(self._joined.flush())
        self._file.close()
        names = self._names()
        if names == self.names:
            return self.path
        with _replacing(self, ".csv.part", "w", encoding="utf-8", newline="") as (out, wider):
            out.write(_header_line(self.task_names, names).decode("utf-8"))
            self._widen_to(out, names)
        return wider

    def write_to(self, out: IO[str]) -> None:
        """Write the header and every line to ``out`` (the file of :meth:`finish` copied:
        to ``out``'s binary buffer when it has one and is UTF-8, else as text), and remove
        the temporary files."""
        path = self.finish()
        try:
            binary = getattr(out, "buffer", None)
            if binary is not None and str(getattr(out, "encoding", "")).lower() in UTF8:
                out.flush()
                with open(path, "rb") as body:
                    shutil.copyfileobj(body, binary, 1 << 20)
            else:
                with open(path, encoding="utf-8", newline="") as body:
                    for chunk in iter(lambda: body.read(1 << 20), ""):
                        out.write(chunk)
        finally:
            outputs.discard(path)

    def _widen_to(self, out: IO[str], names: list[str]) -> None:
        import pyarrow.csv as pcsv

        from gcasing.io.csvtext import csv_lines

        header = csv_header(self.task_names, self.names)
        types = dict(zip(header, parquet_schema(self.task_names, self.names).types, strict=True))
        reader = pcsv.open_csv(
            self.path,
            read_options=pcsv.ReadOptions(column_names=header, skip_rows=1),
            parse_options=pcsv.ParseOptions(newlines_in_values=True),
            convert_options=pcsv.ConvertOptions(column_types=types, strings_can_be_null=True),
        )
        schema, start = parquet_schema(self.task_names, names), 0
        for batch in reader:
            wide = _widened(batch, start, self.names, names, self._extra, schema)
            out.write(csv_lines(wide.columns).decode("utf-8"))
            start += batch.num_rows

    def discard(self) -> None:
        """Remove the temporary file (after an error, or once written)."""
        if not self._file.closed:
            self._file.close()
        outputs.discard(self.path)


class ParquetSection:
    """One robot's rows as a Parquet file, written block by block to a temporary file
    (:class:`gcasing.io.parquet.ParquetRows`, the one Parquet writer).

    The columns and their order are the CSV's (:func:`column_types`): floats as
    float64, text as strings, an empty CSV field a null. As for :class:`CsvSection`,
    a row evaluated per pose may have conditions beyond ``names``: its row is kept, and
    :meth:`finish` then adds their columns (null in the other rows). Blocks are joined
    (:class:`Joined`) and gathered into row groups of about ``group_rows`` rows, so memory
    stays flat; the task coordinates are dictionary-encoded in the file, as the text is.
    """

    def __init__(
        self,
        task_names: Sequence[str],
        names: Iterable[str],
        directory: Path,
        group_rows: int = 1 << 17,
    ) -> None:
        from gcasing.io.parquet import ParquetRows

        self.task_names = tuple(task_names)
        self.names = sorted(set(names))
        self._known = frozenset(self.names)
        self.group_rows = group_rows
        self._extra: dict[int, Any] = {}  # row number → row with conditions beyond names
        self._joined = Joined(min(group_rows, JOIN_ROWS))
        columns = column_types(self.task_names, self.names)
        self._rows = ParquetRows(columns, directory, group_rows, repeated=self.task_names)
        self.path = self._rows.path
        self._added = 0

    def add(self, block: RowBlock) -> None:
        """Write the rows of ``block`` (once a row group's worth is gathered)."""
        for i, r in block.others.items():
            if not r.conditions().keys() <= self._known:
                self._extra[self._added + i] = r
        self._added += len(block)
        if len(block):
            for ready in self._joined.add(block):
                self._rows.add(ready.columns(self.names))

    def finish(self) -> Path:
        """The whole file, finished: a temporary file in the section's folder
        (:func:`gcasing.io.outputs.temporary`), for the caller to rename into place
        (:func:`gcasing.io.outputs.commit`); the section's other temporary file is removed."""
        import pyarrow.parquet as pq

        from gcasing.io.parquet import writer

        for ready in self._joined.flush():
            self._rows.add(ready.columns(self.names))
        self._rows.close()
        names = sorted(set(self.names).union(*(r.conditions() for r in self._extra.values())))
        if names == self.names:
            return self.path
        # Conditions beyond the batch's: the new columns are added, null but in the
        # rows that have them, a row group at a time.
        schema = parquet_schema(self.task_names, names)
        with (
            _replacing(self, ".parquet.part", "wb") as (f, wider),
            writer(f, schema, self.task_names, False) as w,
        ):
            start = 0
            for batch in pq.ParquetFile(self.path).iter_batches(batch_size=self.group_rows):
                w.write_batch(_widened(batch, start, self.names, names, self._extra, schema))
                start += batch.num_rows
        return wider

    def discard(self) -> None:
        """Remove the temporary file (after an error, or once written)."""
        self._rows.discard()


@contextlib.contextmanager
def _replacing(
    section: CsvSection | ParquetSection, suffix: str, mode: str, **how: Any
) -> Iterator[tuple[Any, Path]]:
    """A new temporary file beside ``section``'s, open in ``mode`` (``how``: ``open``'s
    other arguments), and its path, for its rows with wider columns: removed if writing
    it fails; the section's own file removed either way."""
    fd, wider = outputs.temporary(section.path.parent, suffix)
    try:
        with os.fdopen(fd, mode, **how) as file:
            yield file, wider
    except BaseException:
        outputs.discard(wider)
        raise
    finally:
        section.discard()


def _header_line(task_names: Sequence[str], names: Sequence[str]) -> bytes:
    """The CSV header's line (:func:`csv_header`, written by :mod:`csv`), UTF-8."""
    import io

    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerow(csv_header(task_names, names))
    return text.getvalue().encode("utf-8")


def parquet_schema(task_names: Sequence[str], names: Sequence[str]) -> Any:
    """The Parquet schema of :func:`column_types`: float64 and string columns."""
    from gcasing.io.parquet import schema

    return schema(column_types(task_names, names))


def _widened(
    batch: Any,
    start: int,
    names: Sequence[str],
    wider: Sequence[str],
    extra: Mapping[int, Any],
    schema: Any,
) -> Any:
    """A record batch of rows from row ``start`` with the condition columns ``wider``
    instead of ``names``: a new column is null but in the rows of ``extra`` (row number
    → row) that have its condition."""
    import pyarrow as pa

    n = batch.num_rows
    rows = [(i - start, r) for i, r in extra.items() if start <= i < start + n]
    columns = {}
    for part, suffix in ((0, ""), (1, "_unit")):
        for name in wider:
            if name in names:
                continue
            column = np.full(n, np.nan)
            for i, r in rows:
                conditions = r.conditions()
                if name in conditions:
                    column[i] = conditions[name][part]
            columns[name + suffix] = _arrow(np.where(np.isfinite(column), column, np.nan))
    arrays = [columns[f.name] if f.name in columns else batch.column(f.name) for f in schema]
    return pa.RecordBatch.from_arrays(arrays, schema=schema)


def _arrow(column: npt.NDArray[Any]) -> Any:
    """A column of :meth:`RowBlock.columns` as an Arrow array (NaN and ``None`` null)."""
    import pyarrow as pa

    if column.dtype == object:
        return pa.array(column, type=pa.string())
    return pa.array(column, type=pa.float64(), mask=np.isnan(column))
