"""``scan --out FILE.parquet``: the CSV's rows, typed, read back with pyarrow."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pyarrow.parquet as pq  # the test extra installs it: no skip hides a missing one
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.io.rows import RowBlock, ScanRow, column_types
from gcasing.io.sections import CsvSection, ParquetSection

ROOT = Path(__file__).resolve().parent.parent
UPU = str(ROOT / "robots" / "3-upu.yaml")
SMG = str(ROOT / "robots" / "mcgill-smg.yaml")
runner = CliRunner()


def run(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.stdout, result.stderr


def assert_same_rows(csv_path: Path, parquet_path: Path) -> list[dict[str, str]]:
    """The Parquet file holds the CSV's rows exactly: same columns in the same order,
    floats equal to the CSV's text parsed back, nulls where a CSV field is empty."""
    with csv_path.open(newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    table = pq.read_table(parquet_path)
    assert table.column_names == header
    assert table.num_rows == len(rows) > 0
    for k, name in enumerate(header):
        field = table.schema.field(name)
        text = str(field.type) == "string"
        assert text or str(field.type) == "double", (name, field.type)
        got = table.column(name).to_pylist()
        for i, row in enumerate(rows):
            cell = row[k]
            if cell == "":
                assert got[i] is None, (name, i, got[i])
            elif text:
                assert got[i] == cell, (name, i)
            else:
                assert got[i] == float(cell), (name, i, got[i], cell)
    return [dict(zip(header, row, strict=True)) for row in rows]


def scan_both(tmp_path: Path, *args: str) -> tuple[int, list[dict[str, str]]]:
    codes = []
    for name in ("rows.csv", "rows.parquet"):
        code, _, err = run("scan", *args, "--out", str(tmp_path / name), "--workers", "1")
        assert code in (0, 1), err
        codes.append(code)
    assert codes[0] == codes[1]
    rows = assert_same_rows(tmp_path / "rows.csv", tmp_path / "rows.parquet")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.csv", "rows.parquet"]
    return codes[0], rows


def test_a_grid_across_the_constraint_cylinder_gives_the_csv_rows(tmp_path: Path) -> None:
    # x² + y² = 0.3²: the 3-UPU's constraint singularity (the paper's Fig. 1 (e)),
    # hit exactly at (±0.3, 0) and (0, ±0.3) and crossed between.
    code, rows = scan_both(tmp_path, UPU, "--range", "x=-0.3:0.3:9", "--range", "y=-0.3:0.3:7")
    assert code == 1
    kinds = {r["kind"] for r in rows}
    assert "constraint" in kinds and "none" in kinds
    table = pq.read_table(tmp_path / "rows.parquet")
    singular = [r for r in table.to_pylist() if r["kind"] == "constraint"]
    assert singular and all(r["message"] is None for r in singular)


def test_a_grid_with_unreachable_poses_gives_the_csv_rows(tmp_path: Path) -> None:
    code, rows = scan_both(tmp_path, SMG, "--range", "x=-0.1:0.35:10", "--range", "y=0.2:0.4:6")
    assert code == 1
    unreachable = [r for r in rows if r["status"] != "assembled"]
    assert unreachable and all(r["message"] and r["det"] == "" for r in unreachable)


def test_conditions_beyond_the_batch_are_added_as_in_the_csv(tmp_path: Path) -> None:
    # A row evaluated per pose may carry a condition the batch did not know: both files
    # then gain its columns, empty (null) in the other rows.
    task = ("x", "y")

    def row(x: float, conditions: dict[str, tuple[float, float]]) -> ScanRow:
        return ScanRow(
            task={"x": x, "y": 0.5},
            status="assembled",
            kind="none",
            klass="I",
            det=x / 3,
            sigma_ratio=0.25,
            condition_values=conditions,
            case='a, "quoted" case',
        )

    blocks = [
        RowBlock.from_rows([row(0.1, {"a": (1.0, 0.1)}), row(0.2, {"a": (2.0, 0.2)})], task),
        RowBlock.from_rows([row(0.3, {"a": (3.0, 0.3), "b": (-1e-300, -1.5)})], task, 2),
    ]
    sections = [CsvSection(task, ["a"], tmp_path), ParquetSection(task, ["a"], tmp_path, 2)]
    for section in sections:
        for block in blocks:
            section.add(block)
    with (tmp_path / "rows.csv").open("w", encoding="utf-8", newline="") as f:
        sections[0].write_to(f)
    sections[1].finish().replace(tmp_path / "rows.parquet")
    rows = assert_same_rows(tmp_path / "rows.csv", tmp_path / "rows.parquet")
    assert [r["b"] for r in rows] == ["", "", "-1e-300"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.csv", "rows.parquet"]


def test_the_schema_is_the_csv_header_typed() -> None:
    columns = column_types(("x", "status"), ["a"])
    assert [name for name, _ in columns] == [
        "x",
        "status",
        "status",
        "kind",
        "class",
        "det",
        "sigma_ratio",
        "a",
        "a_unit",
        "case",
        "message",
        "modes",
        "assembly",
    ]
    # A task coordinate is a number whatever its name.
    assert [kind for _, kind in columns][:3] == ["float", "float", "text"]


def test_without_pyarrow_parquet_is_a_one_line_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    out = tmp_path / "rows.parquet"
    code, stdout, err = run("scan", UPU, "--range", "x=0:0.1:3", "--out", str(out))
    assert code == 2 and stdout == ""
    assert err.strip() == (
        f"gcasing: --out {out}: Parquet output needs pyarrow: pip install 'gcasing[parquet]'"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_missing_directory_is_the_csv_error(tmp_path: Path) -> None:
    errors = []
    for name in ("scan.csv", "scan.parquet"):
        missing = tmp_path / "absent" / name
        code, _, err = run("scan", UPU, "--range", "x=0:0.1:3", "--out", str(missing))
        assert code == 2 and len(err.strip().splitlines()) == 1
        errors.append(err.replace(name, "FILE"))
    assert errors[0] == errors[1] and "does not exist" in errors[0]


def test_nothing_is_left_behind_after_an_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # An error in the middle of the scan (here: while a block is written) leaves neither
    # the file nor a temporary one.
    calls = []

    def failing(self: ParquetSection, block: RowBlock) -> None:
        calls.append(len(block))
        raise KeyboardInterrupt

    monkeypatch.setattr(ParquetSection, "add", failing)
    out = tmp_path / "rows.parquet"
    result = runner.invoke(
        app, ["scan", UPU, "--range", "x=0:0.1:3", "--out", str(out), "--workers", "1"]
    )
    assert calls and result.exit_code != 0
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args",
    [
        ["sweep", str(ROOT / "docs" / "examples" / "3-upu-sweep.yaml"), "--root", str(ROOT)],
        ["scan", UPU, SMG, "--range", "x=0:0.1:3"],
    ],
    ids=["sweep", "two-robots"],  # closed-loop scans write it: tests/test_loop_outputs.py
)
def test_parquet_is_refused_where_it_is_not_written(tmp_path: Path, args: list[str]) -> None:
    code, _, err = run(*args, "--out", str(tmp_path / "rows.parquet"))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "parquet" in err
    assert list(tmp_path.iterdir()) == []
