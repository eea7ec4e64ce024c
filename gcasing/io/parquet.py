"""Typed rows as a Parquet file, written a row group at a time (pyarrow, imported here).

One writer for every scan that writes Parquet: the rows of a robot file
(:class:`gcasing.io.sections.ParquetSection`, from the columns of its row blocks) and the rows
of closed-loop files (:func:`gcasing.io.loop_report.typed_fields`, one file a section). The
columns are ``(name, kind)`` pairs, the kinds of the CSV fields they hold: ``float``
(float64), ``int`` (int64) and ``text`` (string); an empty CSV field is a null. Every
file is written with the same options (:func:`writer`: text and repeating columns
dictionary-encoded, text handed over as dictionary arrays and written as they are).
Rows go to a temporary file in the destination's folder as they come
(:func:`gcasing.io.outputs.temporary`, written through its descriptor), gathered into
row groups of about ``group_rows`` rows, so memory stays flat; the caller renames the
finished file into place (:func:`gcasing.io.outputs.commit`: nothing is ever partially
written at the destination).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gcasing.io import outputs

__all__ = ["COMPRESSION", "KINDS", "ParquetRows", "physical", "schema", "write_sections", "writer"]

KINDS = ("float", "int", "text")
"""The column kinds: float64, int64 and string."""
COMPRESSION = "snappy"
"""The pages' compression (docs/performance.md, "#25 rows at the engine's speed": zstd
makes a scan's file about a fifth smaller and its writing about twice as slow, none is
no faster and larger)."""


def schema(columns: Sequence[tuple[str, str]]) -> Any:
    """The Arrow schema of ``columns`` (``(name, kind)`` pairs, kinds of :data:`KINDS`)."""
    import pyarrow as pa

    types = {"float": pa.float64(), "int": pa.int64(), "text": pa.string()}
    return pa.schema([(name, types[kind]) for name, kind in columns])


def writer(where: Any, logical: Any, repeated: Sequence[str] = (), coded: bool = True) -> Any:
    """A ``pyarrow.parquet.ParquetWriter`` of the schema ``logical`` (:func:`schema`) to
    ``where`` (a path or a binary file), the one set of options of every file written:
    text columns and the columns ``repeated`` (values that repeat, as a grid's task
    coordinates) dictionary-encoded, every other column plain (a dictionary of values
    that do not repeat costs time and space), :data:`COMPRESSION`. With ``coded`` the
    batches it is given hold text as dictionary arrays (:func:`physical`), written as
    they are; else as strings. No Arrow schema is stored in the file: its columns are
    Parquet's own types (double, int64, string), and readers read a text column as
    strings however it came."""
    import pyarrow.parquet as pq

    names = set(logical.names)
    dictionary = [f.name for f in logical if str(f.type) == "string"]
    dictionary += [name for name in repeated if name in names and name not in dictionary]
    return pq.ParquetWriter(
        where,
        physical(logical) if coded else logical,
        use_dictionary=dictionary,
        compression=COMPRESSION,
        store_schema=False,
    )


def physical(logical: Any) -> Any:
    """The schema the writer is given: ``logical``'s with each string column a dictionary
    of strings (int32 indices), the form :meth:`gcasing.io.rows.RowBlock.columns` makes."""
    import pyarrow as pa

    text = pa.dictionary(pa.int32(), pa.string())
    return pa.schema([(f.name, text if f.type == pa.string() else f.type) for f in logical])


class ParquetRows:
    """Typed rows written to a temporary Parquet file in ``directory`` (``mkstemp``),
    a row group of about ``group_rows`` rows at a time (:func:`writer`, the columns
    ``repeated`` dictionary-encoded too); :meth:`close` finishes it."""

    def __init__(
        self,
        columns: Sequence[tuple[str, str]],
        directory: Path,
        group_rows: int = 1 << 17,
        repeated: Sequence[str] = (),
    ) -> None:
        self.columns = list(columns)
        self.group_rows = group_rows
        self.repeated = tuple(repeated)
        self.rows = 0
        self.schema = schema(self.columns)
        self._physical = physical(self.schema)
        self._pending: list[Any] = []  # record batches not yet written
        self._pending_rows = 0
        self._values: list[Sequence[Any]] = []  # rows of Python values not yet a batch
        fd, self.path = outputs.temporary(directory, ".parquet.part")
        self._file = os.fdopen(fd, "wb")
        try:
            self._writer: Any = writer(self._file, self.schema, self.repeated)
        except BaseException:
            self.discard()
            raise

    def add(self, arrays: Sequence[Any]) -> None:
        """Add a batch given as Arrow arrays, one per column, of the schema's types (text
        as strings or as dictionary arrays of strings)."""
        import pyarrow as pa

        self._gather()
        columns = [
            a if a.type == f.type else a.cast(f.type)
            for a, f in zip(arrays, self._physical, strict=True)
        ]
        batch = pa.RecordBatch.from_arrays(columns, schema=self._physical)
        self._queue(batch)

    def add_row(self, values: Sequence[Any]) -> None:
        """Add one row of Python values (``None`` a null), one per column."""
        self._values.append(values)
        if len(self._values) >= min(self.group_rows, 4096):
            self._gather()

    def _gather(self) -> None:
        """The rows added one at a time, as one batch."""
        import pyarrow as pa

        if not self._values:
            return
        arrays = [
            pa.array([row[k] for row in self._values], type=field.type)
            for k, field in enumerate(self.schema)
        ]
        self._values = []
        self.add(arrays)

    def _queue(self, batch: Any) -> None:
        if not batch.num_rows:
            return
        self._pending.append(batch)
        self._pending_rows += batch.num_rows
        self.rows += batch.num_rows
        if self._pending_rows >= self.group_rows:
            self._flush()

    def _flush(self) -> None:
        import pyarrow as pa

        if self._pending:
            # One dictionary a text column (the writer writes it as it is, no re-encoding).
            table = pa.Table.from_batches(self._pending, schema=self._physical)
            table = table.unify_dictionaries()
            self._writer.write_table(table, row_group_size=max(len(table), 1))
        self._pending, self._pending_rows = [], 0

    def close(self) -> Path:
        """Write what is pending and close the file; returns its path."""
        self._gather()
        self._flush()
        if self._writer.is_open:
            self._writer.close()
        self._file.close()
        return self.path

    def discard(self) -> None:
        """Remove the temporary file (after an error, or once written)."""
        writer = getattr(self, "_writer", None)
        if writer is not None and writer.is_open:
            writer.close()
        self._file.close()
        outputs.discard(self.path)


def write_sections(
    sections: Sequence[tuple[str, ParquetRows]], directory: Path, label: str
) -> Path:
    """The file of ``sections`` (each ``(name, rows)``): a finished temporary file in
    ``directory`` (:func:`gcasing.io.outputs.temporary`) for the caller to rename into place
    (:func:`gcasing.io.outputs.commit`); the sections' other temporary files are removed.
    One section is its file. Several are one table:
    first a ``label`` text column (the section's name; ``_label`` if a section has a
    column of that name, and so on), then every column of the
    sections in the order they first appear (a column a section lacks is null in its
    rows), its rows in section order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if len(sections) == 1:
        return sections[0][1].close()
    fd, out = outputs.temporary(directory, ".parquet.part")
    try:
        while any(label == name for _, rows in sections for name, _ in rows.columns):
            label = "_" + label
        columns: dict[str, str] = {label: "text"}
        for _, rows in sections:
            for name, kind in rows.columns:
                columns.setdefault(name, kind)
        whole = schema(list(columns.items()))
        repeated = [r for _, rows in sections for r in rows.repeated]
        with os.fdopen(fd, "wb") as f, writer(f, whole, repeated, coded=False) as w:
            for name, rows in sections:
                for batch in pq.ParquetFile(rows.close()).iter_batches(batch_size=rows.group_rows):
                    n = batch.num_rows
                    arrays = [
                        pa.array([name] * n, type=pa.string())
                        if field.name == label
                        else batch.column(field.name)
                        if field.name in batch.schema.names
                        else pa.nulls(n, type=field.type)
                        for field in whole
                    ]
                    w.write_batch(pa.RecordBatch.from_arrays(arrays, schema=whole))
    except BaseException:
        outputs.discard(out)
        raise
    finally:
        for _, rows in sections:
            rows.discard()
    return out
