"""A scan's rows as files (gcasing/io/{rows,csvtext,sections,parquet}.py) against a
reference rendering computed here, field by field, from the blocks' own numbers and rows.

The blocks hold what a scan's hold — regular rows of every class, per-pose rows (singular,
unreachable, invalid, with a condition the batch does not have), NaN and infinite values,
a grid's repeated task coordinates, texts with commas, quotes and control characters —
and are written through :class:`CsvSection` and :class:`ParquetSection` with small
gathering and row-group sizes, so that blocks are joined, row groups hold several
batches with different dictionaries, and the widened columns are added at the end.
The CSV must be the reference's bytes; the Parquet file must read back (pyarrow) with
the CSV header's names, float64 and string columns, and the reference's values.
"""

from __future__ import annotations

import copy
import math
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from gcasing.io import sections
from gcasing.io.csvtext import csv_buffer
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.io.sections import CsvSection, ParquetSection
from gcasing.text import shown
from gcasing.verdict.analysis import modes_text

TASK = ("x", "y", "rz")
NAMES = ["actuation", "constraint"]  # the batch's conditions, sorted as the header has them
EDGES = [1e-7, 1e-6, 1e10, 9999999999.0, -0.0, 5e-324, 1.7976931348623157e308, 0.1, -123.5]


def number(x: float | None) -> str:
    """The CSV text of a float (docs/cli.md, "CSV output"): the shortest decimal that reads
    back to it — Python's ``repr`` digits — written positionally when its leading digit's
    power of ten is in [−6, 10), else as ``d.ddde±X``; empty for none, NaN or an infinity."""
    if x is None or not math.isfinite(x):
        return ""
    if x == 0:
        return "-0" if math.copysign(1.0, x) < 0 else "0"
    sign, decimal = ("-" if x < 0 else ""), Decimal(repr(abs(x))).normalize()
    _, figures, exponent = decimal.as_tuple()
    digits = "".join(map(str, figures))
    e = len(digits) - 1 + int(exponent)
    if -6 <= e < 10:
        if e < 0:
            return sign + "0." + "0" * (-e - 1) + digits
        whole = digits[: e + 1].ljust(e + 1, "0")
        return sign + whole + ("." + digits[e + 1 :] if len(digits) > e + 1 else "")
    mantissa = digits[0] + ("." + digits[1:] if len(digits) > 1 else "")
    return f"{sign}{mantissa}e{'+' if e > 0 else '-'}{abs(e)}"


def text(value: str | None) -> str:
    """A text field: quoted, its quotes doubled, where it holds , " CR or LF (RFC 4180)."""
    value = value or ""
    if any(c in value for c in ',"\r\n'):
        return '"' + value.replace('"', '""') + '"'
    return value


def finite(x: Any) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def reference_rows(blocks: list[RowBlock], names: list[str]) -> list[list[Any]]:
    """Each row's values in the CSV header's order (None: an empty field), from the
    blocks' columns (regular rows) and their row objects (the others)."""
    rows: list[list[Any]] = []
    for b in blocks:
        for i in range(len(b)):
            if b.regular[i]:
                aspect = 0 if b.aspect is None else int(b.aspect[i])
                condition = {
                    n: (b.conditions[n][0][i], b.conditions[n][1][i]) for n in b.conditions
                }
                fixed = ["assembled", "none", b.klass, b.det[i], b.sigma_ratio[i]]
                tail = [b.case, None, shown(modes_text(b.modes))]
                tail.append({1: "reference", -1: "other"}.get(aspect))
                task = list(b.task[i])
            else:
                r = b.others[i]
                condition = r.condition_values
                fixed = [r.status, r.kind, r.klass, r.det, r.sigma_ratio]
                tail = [
                    shown(r.case),
                    shown(r.message),
                    shown(modes_text(r.modes)),
                    r.assembly_mode,
                ]
                task = [r.task.get(t) for t in b.task_names]
            row = [finite(v) for v in task] + fixed[:3] + [finite(v) for v in fixed[3:]]
            row += [finite(condition[n][0]) if n in condition else None for n in names]
            row += [finite(condition[n][1]) if n in condition else None for n in names]
            rows.append(row + [t or None for t in tail])
    return rows


def header(names: list[str]) -> list[str]:
    fixed = ["status", "kind", "class", "det", "sigma_ratio"]
    units = [f"{n}_unit" for n in names]
    return [*TASK, *fixed, *names, *units, "case", "message", "modes", "assembly"]


def reference_csv(rows: list[list[Any]], names: list[str]) -> bytes:
    lines = [",".join(header(names))]
    kinds = ["float"] * 3 + ["text"] * 3 + ["float"] * (2 + 2 * len(names)) + ["text"] * 4
    for row in rows:
        fields = [number(v) if k == "float" else text(v) for k, v in zip(kinds, row, strict=True)]
        lines.append(",".join(fields))
    return ("\n".join(lines) + "\n").encode("utf-8")


def other(x: float, status: str, kind: str, klass: str | None, **fields: Any) -> ScanRow:
    return ScanRow(
        task={"x": x, "y": 0.25, "rz": -1.5},
        status=status,
        kind=kind,
        klass=klass,
        det=fields.pop("det", None),
        sigma_ratio=fields.pop("sigma_ratio", None),
        **fields,
    )


def grid_block(start: int, n: int, klass: str | None, rng: np.random.Generator) -> RowBlock:
    """A slab of a grid: x constant, y and rz repeating, the numbers random with edge
    values, NaN and infinities here and there, every assembly mode."""
    task = np.stack(
        [
            np.full(n, 0.125 * start),
            np.repeat(np.linspace(-0.1, 0.1, 7), n)[:n],
            np.tile([0.0, 1e-7, 2.5], n)[:n],
        ],
        axis=1,
    )
    det = rng.normal(size=n) * 10.0 ** rng.integers(-9, 12, size=n)
    det[: len(EDGES)] = EDGES
    det[n // 2] = np.nan
    sigma = rng.random(n)
    sigma[3] = np.inf
    raw, unit = rng.normal(size=n), rng.normal(size=n)
    unit[5], raw[6] = np.nan, -np.inf
    conditions = {"constraint": (raw, unit), "actuation": (raw * 3, raw * 3)}
    others = {
        1: other(
            9.5,
            "assembled",
            "constraint",
            "I",
            det=0.0,
            sigma_ratio=0.0,
            condition_values={"constraint": (0.0, -0.0)},
            case="singular, at the cylinder",
            modes={"leg1": "elbow-"},
            assembly_mode="other",
        ),
        4: other(
            -2.0,
            "unreachable",
            "unreachable",
            None,
            message="leg 'a,b' does not reach \"this\" pose\n(no real solution)",
        ),
        7: other(math.nan, "invalid", "invalid", None, message="x: not a number"),
        n - 1: other(
            1e-300,
            "assembled",
            "leg",
            "II",
            det=-1e-300,
            sigma_ratio=1e-17,
            condition_values={"constraint": (1.0, 0.5), "planes": (2.0, -0.25)},
            case="Fig. 7: m1 || m2",
            modes={"leg1": "elbow+", "leg2": None},
        ),
    }
    regular = np.ones(n, dtype=bool)
    regular[list(others)] = False
    return RowBlock(
        start=start,
        task_names=TASK,
        task=task,
        regular=regular,
        det=det,
        sigma_ratio=sigma,
        conditions={k: v for k, v in conditions.items() if klass != "III" or k == "constraint"},
        klass=klass,
        case={"I": "Fig. 1 (a): regular", "II": 'the "four" planes, Eq. (17)'}.get(
            klass or "", ""
        ),
        others=others,
        modes={"leg1": "elbow+", "leg2": None} if klass != "III" else {},
        aspect=None if klass == "III" else rng.choice([-1.0, 0.0, 1.0], size=n),
    )


@pytest.fixture(scope="module")
def blocks() -> list[RowBlock]:
    rng = np.random.default_rng(25)
    out, start = [], 0
    for n, klass in [
        (300, "I"),
        (300, "I"),
        (40, "I"),
        (0, "I"),
        (400, "II"),
        (300, "III"),
        (20, None),
    ]:
        out.append(grid_block(start, n, klass, rng) if n else RowBlock.from_rows([], TASK, start))
        start += n
    out.append(
        RowBlock.from_rows(
            [other(0.5, "unreachable", "unreachable", None, message="far")], TASK, start
        )
    )
    return out


def written(
    blocks: list[RowBlock], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, group: int = 700
) -> tuple[bytes, Path]:
    """The CSV (by :meth:`CsvSection.write_to`, and the same by :meth:`CsvSection.finish`)
    and the Parquet file of ``blocks``."""
    tmp_path.mkdir(exist_ok=True)
    monkeypatch.setattr(sections, "JOIN_ROWS", 500)  # blocks joined, and several per file
    csv_sections = [CsvSection(TASK, NAMES, tmp_path) for _ in range(2)]
    parquet_section = ParquetSection(TASK, NAMES, tmp_path, group)
    for block in blocks:
        for section in [*csv_sections, parquet_section]:
            section.add(block)
    with (tmp_path / "rows.csv").open("w", encoding="utf-8", newline="") as f:
        csv_sections[0].write_to(f)
    csv = (tmp_path / "rows.csv").read_bytes()
    finished = csv_sections[1].finish()
    assert finished.read_bytes() == csv
    finished.unlink()
    path = parquet_section.finish()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, "rows.csv"])
    return csv, path


def test_the_csv_is_the_reference_rendering(blocks, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    names = [*NAMES, "planes"]  # a per-pose row's condition beyond the batch's: widened
    csv, _ = written(blocks, tmp_path, monkeypatch)
    expected = reference_csv(reference_rows(blocks, names), names)
    assert csv.splitlines() == expected.splitlines()
    assert csv == expected


def narrow_blocks(blocks: list[RowBlock]) -> list[RowBlock]:
    """The class I blocks without the row that widens the columns (a copy)."""
    narrow = [b for b in copy.deepcopy(blocks) if b.klass == "I"]
    for b in narrow:
        b.others.pop(len(b) - 1, None)
        b.regular[len(b) - 1 :] = True
    return narrow


def test_the_narrow_csv_is_the_reference_rendering(blocks, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # Without the row that widens the columns: the lines are copied as rendered.
    narrow = narrow_blocks(blocks)
    csv, _ = written(narrow, tmp_path, monkeypatch)
    assert csv == reference_csv(reference_rows(narrow, NAMES), NAMES)


def assert_reference_parquet(path: Path, blocks: list[RowBlock], names: list[str]) -> None:
    """The file read back: the header's names, double and string columns (never
    dictionaries), the reference's values, and the encodings docs/cli.md states."""
    table = pq.read_table(path)
    rows = reference_rows(blocks, names)
    assert table.column_names == header(names)
    kinds = {str(f.type) for f in table.schema}
    assert kinds == {"double", "string"}
    metadata = pq.ParquetFile(path).metadata
    assert metadata.num_row_groups > 1
    for g in range(metadata.num_row_groups):
        # Text and the task coordinates dictionary-encoded, the other numbers plain.
        group = metadata.row_group(g)
        coded = {
            group.column(k).path_in_schema
            for k in range(group.num_columns)
            if "RLE_DICTIONARY" in group.column(k).encodings
        }
        assert coded == {*TASK, "status", "kind", "class", "case", "message", "modes", "assembly"}
    for k, name in enumerate(table.column_names):
        got, want = table.column(name).to_pylist(), [row[k] for row in rows]
        assert [None if v is None else repr(v) for v in got] == [
            None if v is None else repr(v) for v in want
        ], name


def test_the_parquet_file_holds_the_reference_values(blocks, tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # With the widened columns (the file written again) and without (as written first).
    _, path = written(blocks, tmp_path, monkeypatch)
    assert_reference_parquet(path, blocks, [*NAMES, "planes"])
    narrow = narrow_blocks(blocks)
    _, path = written(narrow, tmp_path / "narrow", monkeypatch, group=300)
    assert_reference_parquet(path, narrow, NAMES)


def test_the_parquet_file_of_one_block_is_the_csv_s_values(blocks, tmp_path) -> None:  # type: ignore[no-untyped-def]
    # Default sizes: one row group, the blocks joined into one batch; pandas-free reading.
    section = ParquetSection(TASK, NAMES, tmp_path)
    section.add(blocks[0])
    table = pq.read_table(section.finish())
    assert table.schema.field("status").type == pa.string()
    assert table.to_pylist()[1]["kind"] == "constraint"
    assert table.column("det").to_pylist() == [row[6] for row in reference_rows(blocks[:1], NAMES)]


@pytest.mark.parametrize(
    "arrays, expected",
    [
        # The last field a number with nulls: each line still ends with its line feed.
        ([pa.array(["a", "a", "a"]), pa.array([1.5, None, 2.0])], b"a,1.5\na,\na,2\n"),
        # Every column one value: one line, repeated.
        ([pa.array([None, None], pa.string()), pa.array([3.0, 3.0])], b",3\n,3\n"),
        # A repeated number column (a grid's coordinate) ending a line, nulls among it.
        ([pa.array([0.5] * 300 + [None] * 2)], b"0.5\n" * 300 + b"\n\n"),
        # Text ending a line, null in some rows, quoted in others.
        (
            [pa.array([1, 2, 3], pa.int64()), pa.array(["x", None, 'a,"b"'])],
            b'1,x\n2,\n3,"a,""b"""\n',
        ),
    ],
)
def test_csv_lines_of_uniform_and_trailing_columns(arrays: list[Any], expected: bytes) -> None:
    assert bytes(csv_buffer(arrays)) == expected
