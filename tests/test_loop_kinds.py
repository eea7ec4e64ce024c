"""The same scan outputs for every kind of closed-loop file (issue #25 item 1): a URDF +
loop sidecar, a mechanism file naming one, and an MJCF file each take ``scan --out
rows.parquet`` (the CSV's rows, read back with pyarrow) and ``--plot`` (a PNG whose
data is the rows' measure, in grid order) in one run, as robot files do."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq  # the test extra installs it: no skip hides a missing one
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.io import loop_report, plots

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "docs" / "examples" / "5bar_linkage"
PNG = b"\x89PNG\r\n\x1a\n"
GRID = ["--range", "mot1=-0.3:0.3:3", "--range", "mot2=-0.3:0.3:4"]
SIN60 = "0.8660254037844386"
# A planar 5-bar in MJCF: cranks of length 1 at x = 0 and x = 1 about z, distal links of
# length 1 meeting at (0.5, 1 + sin 60°), closed at qpos0 by a connect constraint.
FIVEBAR_MJCF = f"""<mujoco model="mjcf 5-bar">
  <worldbody>
    <body name="l1"><joint name="mot1" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0 1 0" size=".02"/>
      <body name="d1" pos="0 1 0"><joint name="j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 .5 {SIN60} 0" size=".02"/></body>
    </body>
    <body name="l2" pos="1 0 0"><joint name="mot2" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0 1 0" size=".02"/>
      <body name="d2" pos="0 1 0"><joint name="j2" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 -.5 {SIN60} 0" size=".02"/></body>
    </body>
  </worldbody>
  <equality><connect body1="d1" body2="d2" anchor=".5 {SIN60} 0"/></equality>
  <actuator><motor name="mot1" joint="mot1"/><motor name="mot2" joint="mot2"/></actuator>
</mujoco>
"""


def _file(kind: str, tmp_path: Path) -> Path:
    if kind == "urdf+sidecar":
        return EXAMPLE / "robot.urdf"
    if kind == "mechanism":
        return EXAMPLE / "5bar.yaml"
    path = tmp_path / "5bar.xml"
    path.write_text(FIVEBAR_MJCF, encoding="utf-8")
    return path


def _typed(cell: str, kind: str) -> Any:
    return None if cell == "" else {"float": float, "int": int, "text": str}[kind](cell)


@pytest.mark.parametrize("kind", ["urdf+sidecar", "mechanism", "mjcf"])
def test_every_closed_loop_kind_writes_parquet_and_a_map(
    kind: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _file(kind, tmp_path)
    seen: dict[str, Any] = {}
    draw = plots.singularity_map

    def keep(mechanism: str, grid: Any, data: Any, units: Any) -> Any:
        seen.update(grid=grid, data=data)
        return draw(mechanism, grid, data, units)

    monkeypatch.setattr(plots, "singularity_map", keep)
    runner = CliRunner()
    rows_csv, rows_parquet, plot = (tmp_path / n for n in ("rows.csv", "rows.parquet", "m.png"))
    codes = []
    for options in (
        ["--out", str(rows_csv)],
        ["--out", str(rows_parquet), "--plot", str(plot)],
    ):
        result = runner.invoke(app, ["scan", str(path), *GRID, *options, "--no-progress"])
        assert result.exit_code in (0, 1) and not result.stderr, result.output
        codes.append(result.exit_code)
    assert codes[0] == codes[1]
    with rows_csv.open(newline="", encoding="utf-8") as f:
        header, *rows = list(csv.reader(f))
    assert header == ["mot1", "mot2", *loop_report.CSV_COLUMNS] and len(rows) == 12
    kinds = ["float", "float", *(loop_report.CSV_KINDS[n] for n in loop_report.CSV_COLUMNS)]
    table = pq.read_table(rows_parquet)
    assert table.column_names == header
    expected = [
        {n: _typed(c, k) for n, c, k in zip(header, row, kinds, strict=True)} for row in rows
    ]
    assert table.to_pylist() == expected
    assert {r["status"] for r in expected} == {"closed"}  # every pose mounted
    # The map (RowBlock.plot_data of loop_report.map_row, not the CSV text): its grid, and
    # the closure verdict's measure and kind at each pose, in the rows' order.
    assert plot.read_bytes()[:8] == PNG
    grid, data = seen["grid"], seen["data"]
    assert grid.shape == (3, 4) and data.measure == "sigma_ratio"
    assert data.values.tolist() == [r["measure"] for r in expected]
    assert data.kinds.tolist() == [r["kind"] for r in expected]
    values = grid.task_values(range(grid.size))
    assert [float(v) for v in values["mot1"]] == [r["mot1"] for r in expected]


def test_scan_help_offers_parquet_for_every_file() -> None:
    """``--out``'s help no longer says Parquet is for robot files only."""
    result = CliRunner().invoke(app, ["scan", "--help"])
    text = " ".join(result.stdout.split())
    assert ".parquet (Parquet needs pyarrow)" in text and "robot files; needs" not in text
