"""Scan rows as columns: blocks, their tally and CSV, against the row objects they stand for."""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from gcasing.cli import app
from gcasing.engine.scan import BatchEvaluator
from gcasing.io import report
from gcasing.io.poses import grid_from_ranges, serpentine
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.io.sections import CsvSection
from gcasing.io.tally import Tally
from gcasing.model.loader import load
from tests.robotfiles import ROBOTS_DIR

# The 3-UPU across z = 0 (legs in the base plane: constraint singular, per-pose rows).
UPU_RANGES = ["z=0.2:-0.05:6", "x=-0.05:0.05:5"]


@pytest.fixture(scope="module")
def upu_scan() -> tuple[object, object, list[RowBlock]]:
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    grid = grid_from_ranges(UPU_RANGES, robot)
    blocks = list(BatchEvaluator(robot).blocks(grid))
    return robot, grid, blocks


def test_blocks_hold_both_batch_and_per_pose_rows_in_grid_order(upu_scan) -> None:  # type: ignore[no-untyped-def]
    _, grid, blocks = upu_scan
    assert [b.start for b in blocks] == [5 * i for i in range(6)]
    assert sum(len(b) for b in blocks) == grid.size
    regular = sum(int(b.regular.sum()) for b in blocks)
    others = sum(len(b.others) for b in blocks)
    assert regular > 0 and others > 0 and regular + others == grid.size
    rows = [r for b in blocks for r in b.rows()]
    for k, r in enumerate(rows):
        assert r.task == pytest.approx(grid.poses[k])


def test_streamed_csv_is_the_csv_of_the_rows(upu_scan, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from typer.testing import CliRunner

    robot, _, blocks = upu_scan
    out = tmp_path / "scan.csv"
    args = ["scan", str(ROBOTS_DIR / "3-upu.yaml"), "--out", str(out), "--no-progress"]
    for r in UPU_RANGES:
        args += ["--range", r]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 1, result.stdout  # the z = 0 row is singular
    expected = report.csv_text(robot, [r for b in blocks for r in b.rows()])
    assert out.read_text(encoding="utf-8") == expected
    assert not list(tmp_path.glob(".gcasing-*")), "temporary files are removed"


def test_csv_section_adds_the_columns_a_per_pose_row_brings(tmp_path: Path) -> None:
    other = ScanRow(
        task={"x": 0.5, "y": 0.25}, status="assembled", kind="constraint", klass="III",
        det=0.0, sigma_ratio=1e-12, condition_values={"eq27": (0.0, 0.0)}, case="a, \"quoted\"",
        message="two planes meet",
    )  # fmt: skip
    block = RowBlock(
        start=0,
        task_names=("x", "y"),
        task=np.array([[0.0, 0.1], [0.5, 0.25], [1.0, 1 / 3]]),
        regular=np.array([True, False, True]),
        det=np.array([0.25, np.nan, -1e-300]),
        sigma_ratio=np.array([0.5, np.nan, 0.125]),
        conditions={"actuation": (np.array([1.0, 0, 2.0]), np.array([0.1, 0, 0.2]))},
        klass="I",
        case="Fig. 1 (a): regular",
        others={1: other},
    )
    section = CsvSection(block.task_names, ["actuation"], tmp_path)
    section.add(block)
    with (tmp_path / "out.csv").open("w", encoding="utf-8", newline="") as f:
        section.write_to(f)

    class _Robot:
        task = ("x", "y")

    expected = report.csv_text(_Robot(), block.rows())  # type: ignore[arg-type]
    assert (tmp_path / "out.csv").read_text(encoding="utf-8") == expected
    assert "eq27_unit" in expected.splitlines()[0]
    assert not section.path.exists()
    # Read back by Python's csv module: every value the row's exactly, text unchanged.
    back = list(csv.DictReader(io.StringIO(expected, newline="")))
    for line, row in zip(back, block.rows(), strict=True):
        assert [float(line[t]) for t in ("x", "y")] == [row.task["x"], row.task["y"]]
        assert float(line["det"]) == row.det and float(line["sigma_ratio"]) == row.sigma_ratio
        for name, (raw, unit) in row.conditions().items():
            assert (float(line[name]), float(line[f"{name}_unit"])) == (raw, unit)
        assert (line["case"], line["message"], line["class"]) == (row.case, row.message, row.klass)
    assert back[0]["eq27"] == back[2]["eq27_unit"] == ""


def test_tally_counts_like_the_rows_it_saw(upu_scan) -> None:  # type: ignore[no-untyped-def]
    _, _, blocks = upu_scan
    rows = [r for b in blocks for r in b.rows()]
    for measure, margin in (("sigma_ratio", 0.0), ("det", 0.2), ("condition", 0.05)):
        tally = Tally(measure, margin, keep=3)
        for b in blocks:
            tally.add(b)
        s = tally.summary()
        assert s["poses"] == len(rows)
        assert s["by_kind"] == dict(sorted(Counter(r.kind for r in rows).items()))
        failing = [r for r in rows if not r.passes(measure, margin)]
        assert tally.failing == len(failing) > 0
        assert [r.task for r in tally.failing_rows] == [r.task for r in failing[:3]]
        values = [r.measure(measure) for r in rows if math.isfinite(r.measure(measure))]
        assert s["smallest_margin"]["value"] == min(values)
        block_values = np.concatenate([b.measures(measure) for b in blocks])
        np.testing.assert_array_equal(block_values, [r.measure(measure) for r in rows])


def test_grids_are_lazy_and_walk_to_neighbours() -> None:
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    big = grid_from_ranges(["x=-0.05:0.05:216", "y=-0.05:0.05:216", "z=0.3:0.4:216"], robot)
    assert big.size == len(big.poses) == 216**3 > 10**7
    assert big.poses[-1] == pytest.approx({"x": 0.05, "y": 0.05, "z": 0.4})
    assert big.poses[216] == pytest.approx({"x": -0.05, "y": -0.05 + 0.1 / 215, "z": 0.3})
    shape = (3, 4, 2)
    walk = serpentine(shape)
    assert sorted(walk.tolist()) == list(range(24))
    cells = np.stack(np.unravel_index(walk, shape), axis=1)
    assert np.all(np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1)
