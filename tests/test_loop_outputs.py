"""``scan LOOPFILE --out rows.parquet`` and ``--plot``: the Parquet rows are the CSV
rows, typed (read back with pyarrow), and agree with the JSON rows (written by
:func:`gcasing.io.loop_report.pose_row`, not from the CSV fields); the map of a 2-actuator
scan of docs/examples/5bar_linkage marks exactly the rows' singular poses."""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq  # the test extra installs it: no skip hides a missing one
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.io import loop_report, plots
from tests import loop_oracles as oracles

ROOT = Path(__file__).resolve().parent.parent
FIVEBAR = ROOT / "docs" / "examples" / "5bar_linkage" / "robot.urdf"
ISO6D = ROOT / "tests" / "data" / "example-parallel-robots" / "5bar_linkage_iso6d" / "robot.urdf"
# A grid with an unreachable corner (3 poses) and closed rows.
GRID = ["--range", "mot1=-1:1:5", "--range", "mot2=-1:1:5"]
PNG = b"\x89PNG\r\n\x1a\n"
ARROW = {"float": "double", "int": "int64", "text": "string"}
runner = CliRunner()


def scan(*args: str) -> tuple[int, str]:
    result = runner.invoke(app, ["scan", *args, "--no-progress"])
    return result.exit_code, result.stderr


def csv_sections(path: Path) -> list[tuple[list[str], list[list[str]]]]:
    """A closed-loop scan's CSV: one (header, rows) a file (a header starts each)."""
    sections: list[tuple[list[str], list[list[str]]]] = []
    with path.open(newline="", encoding="utf-8") as f:
        for row in csv.reader(f):
            if row and row[-len(loop_report.CSV_COLUMNS) :] == list(loop_report.CSV_COLUMNS):
                sections.append((row, []))
            else:
                sections[-1][1].append(row)
    return sections


def parsed(cell: str, kind: str) -> Any:
    if cell == "":
        return None
    return {"float": float, "int": int, "text": str}[kind](cell)


def kinds(header: list[str], actuators: int) -> list[str]:
    return ["float" if k < actuators else loop_report.CSV_KINDS[n] for k, n in enumerate(header)]


def test_every_csv_column_has_a_kind() -> None:
    """A column added to the CSV needs its Parquet kind (float, int or text)."""
    assert list(loop_report.CSV_KINDS) == list(loop_report.CSV_COLUMNS)
    assert set(loop_report.CSV_KINDS.values()) <= {"float", "int", "text"}


def test_parquet_rows_are_the_csv_rows_typed(tmp_path: Path) -> None:
    outs = {s: tmp_path / f"rows.{s}" for s in ("csv", "parquet", "json")}
    for out in outs.values():
        code, err = scan(str(FIVEBAR), *GRID, "--out", str(out))
        assert code == 1, err  # the unreachable corner
    ((header, rows),) = csv_sections(outs["csv"])
    table = pq.read_table(outs["parquet"])
    assert table.column_names == header
    assert table.num_rows == len(rows) == 25
    types = kinds(header, 2)
    assert [str(table.schema.field(n).type) for n in header] == [ARROW[k] for k in types]
    # As docs/closed-loops.md gives them: counts are integers, motions and words text.
    documented = {"mot1": "double", "status": "string", "mobility": "int64", "idle": "int64"}
    documented |= {"actuated_rank": "int64", "sigma_serial": "double", "held": "string"}
    documented |= {"distance": "double", "residual_rad": "double", "message": "string"}
    assert {n: str(table.schema.field(n).type) for n in documented} == documented
    got = table.to_pylist()
    for i, row in enumerate(rows):
        assert [got[i][n] for n in header] == [
            parsed(c, k) for c, k in zip(row, types, strict=True)
        ], i
    statuses = [r["status"] for r in got]
    assert statuses.count("unreachable") == 3 and statuses.count("closed") == 22
    # The JSON rows (pose_row: the verdict's own values, not the CSV text) agree.
    poses = json.loads(outs["json"].read_text(encoding="utf-8"))["poses"]
    assert len(poses) == len(got)
    for mine, theirs in zip(got, poses, strict=True):
        assert mine["status"] == theirs["status"]
        for name, value in theirs["actuators"].items():
            assert math.isclose(mine[name], value, rel_tol=1e-11, abs_tol=1e-12)
        if theirs["status"] != "closed":
            assert mine["message"] == theirs["message"] and mine["mobility"] is None
            continue
        for name in ("kind", "actuation", "mobility", "actuated_rank", "idle"):
            assert mine[name] == theirs[name], name
        for name in ("sigma_parallel", "sigma_serial", "measure"):
            assert mine[name] == theirs[name], name
        assert mine["residual_m"] == theirs["residual"]["position_m"]
        assert mine["message"] is None and mine["uncontrolled"] is None


def test_several_files_are_one_table_with_their_file(tmp_path: Path) -> None:
    csv_out, parquet_out = tmp_path / "rows.csv", tmp_path / "rows.parquet"
    json_out = tmp_path / "rows.json"
    files = [str(FIVEBAR), str(ISO6D)]
    for out in (csv_out, parquet_out, json_out):
        code, err = scan(
            *files, "--range", "mot1=-0.4:0.4:3", "--range", "mot2=0:0.3:2", "--out", str(out)
        )
        assert code == 0, err
    sections = csv_sections(csv_out)
    documents = json.loads(json_out.read_text(encoding="utf-8"))
    assert len(sections) == len(documents) == 2
    table = pq.read_table(parquet_out)
    assert table.column_names == ["file", *sections[0][0]]
    assert str(table.schema.field("file").type) == "string"
    got = table.to_pylist()
    assert len(got) == sum(len(rows) for _, rows in sections) == 12
    start = 0
    for (header, rows), document in zip(sections, documents, strict=True):
        types = kinds(header, 2)
        for i, row in enumerate(rows):
            mine = got[start + i]
            assert mine["file"] == document["file"]
            assert [mine[n] for n in header] == [
                parsed(c, k) for c, k in zip(row, types, strict=True)
            ]
        start += len(rows)
    assert {r["file"] for r in got} == {str(FIVEBAR), str(ISO6D)}


def test_a_failed_scan_leaves_the_parquet_file_as_it_was(tmp_path: Path) -> None:
    """Nothing partially written: the second file fails after the first's rows."""
    out = tmp_path / "rows.parquet"
    out.write_bytes(b"old")
    missing = tmp_path / "missing.urdf"
    code, err = scan(str(FIVEBAR), str(missing), *GRID, "--out", str(out))
    assert code == 2 and "missing.urdf" in err and "\n" not in err.strip()
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.parquet"]


def test_parquet_out_needs_a_known_suffix_before_the_scan(tmp_path: Path) -> None:
    code, err = scan(str(FIVEBAR), *GRID, "--out", str(tmp_path / "rows.feather"))
    assert code == 2 and ".csv, .json or .parquet" in err
    assert not list(tmp_path.iterdir())


def test_the_map_marks_the_rows_singular_poses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``--plot`` of docs/examples/5bar_linkage over mot1 × mot2 with the oracle's
    serial sets through two nodes: a PNG, axes named by the actuators (rad), and the
    map's singular poses are those of the Parquet rows written in the same scan."""
    bar = oracles.fivebar_from_urdf(FIVEBAR)
    p = oracles.fivebar_singular_actuators(bar, "serial1", -0.6, +1)
    q = oracles.fivebar_singular_actuators(bar, "serial2", 0.3, +1)
    n = 9
    ranges = []
    for name, a, b in (("mot1", p[0], q[0]), ("mot2", p[1], q[1])):
        step = (b - a) / (n - 3)
        ranges += ["--range", f"{name}={a - step!r}:{b + step!r}:{n}"]
    seen: dict[str, Any] = {}
    draw = plots.singularity_map

    def keep(mechanism: str, grid: Any, data: Any, units: Any) -> Any:
        figure = draw(mechanism, grid, data, units)
        seen.update(grid=grid, data=data, units=units, figure=figure)
        return figure

    monkeypatch.setattr(plots, "singularity_map", keep)
    plot, out = tmp_path / "5bar.png", tmp_path / "rows.parquet"
    code, err = scan(str(FIVEBAR), *ranges, "--plot", str(plot), "--out", str(out))
    assert code == 1, err  # two serial poses
    assert plot.read_bytes()[:8] == PNG
    axes = seen["figure"].axes[0]
    assert (axes.get_xlabel(), axes.get_ylabel()) == ("mot1 [rad]", "mot2 [rad]")
    rows = pq.read_table(out).to_pylist()
    data = seen["data"]
    assert len(rows) == len(data) == n * n
    marked = {int(i): str(data.kinds[i]) for i in np.flatnonzero(data.kinds != "none")}
    singular = {i: r["kind"] for i, r in enumerate(rows) if r["kind"] != "none"}
    assert marked == singular == {n + 1: "serial", n * n - n - 2: "serial"}


def test_without_pyarrow_parquet_is_a_one_line_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    out = tmp_path / "rows.parquet"
    code, err = scan(str(FIVEBAR), *GRID, "--out", str(out))
    assert code == 2
    assert err.strip() == (
        f"gcasing: --out {out}: Parquet output needs pyarrow: pip install 'gcasing[parquet]'"
    )
    assert list(tmp_path.iterdir()) == []


def test_sections_of_other_columns_are_one_table_with_nulls(tmp_path: Path) -> None:
    """:func:`gcasing.io.parquet.write_sections`: the union of the sections' columns in
    the order they first appear, null where a section has no such column; the label
    column renamed when a section has a column of its name; row groups of 2 rows."""
    from gcasing.io.parquet import ParquetRows, write_sections

    a = ParquetRows([("file", "float"), ("n", "int"), ("word", "text")], tmp_path, 2)
    b = ParquetRows([("x", "float"), ("word", "text")], tmp_path, 2)
    for row in ([1.5, 2, "one"], [None, None, None], [-0.0, -3, "three"]):
        a.add_row(row)
    b.add_row([1e-300, "b"])
    out = tmp_path / "out.parquet"
    write_sections([("A", a), ("B", b)], tmp_path, "file").replace(out)
    table = pq.read_table(out)
    assert table.column_names == ["_file", "file", "n", "word", "x"]
    assert [str(t) for t in table.schema.types] == [
        "string",
        "double",
        "int64",
        "string",
        "double",
    ]
    assert table.to_pylist() == [
        {"_file": "A", "file": 1.5, "n": 2, "word": "one", "x": None},
        {"_file": "A", "file": None, "n": None, "word": None, "x": None},
        {"_file": "A", "file": -0.0, "n": -3, "word": "three", "x": None},
        {"_file": "B", "file": None, "n": None, "word": "b", "x": 1e-300},
    ]
    assert pq.ParquetFile(out).metadata.num_rows == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.parquet"]  # no temporary left
