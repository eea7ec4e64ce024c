"""The singularity map of a closed-loop scan (``scan LOOPFILE --range A --range B --plot``):
the data behind the drawing against the 5-bar's closed forms (tests/loop_oracles.py:
Gosselin and Angeles 1990, plain numpy, independent of gcasing).

The grid is built so that two of its nodes lie on singular sets, to round-off: the
oracle's point of the ``serial1`` set (leg 1 stretched) at node (1, 1) and of the
``serial2`` set (leg 2 stretched) at node (n - 2, n - 2) (the ranges start one step
before them and end one step after). Every other node is a grid step from both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.io import plots
from tests import loop_oracles as oracles

ROOT = Path(__file__).resolve().parent.parent
FIVEBAR = ROOT / "tests" / "data" / "example-parallel-robots" / "5bar_linkage" / "robot.urdf"
PNG = b"\x89PNG\r\n\x1a\n"
N = 11  # nodes along each axis
GRID = ["--range", "mot1=0:0.2:3", "--range", "mot2=0:0.2:3"]
runner = CliRunner()


def _ranges(bar: oracles.FiveBar) -> tuple[list[str], tuple[float, float], tuple[float, float]]:
    p = oracles.fivebar_singular_actuators(bar, "serial1", -0.6, +1)
    q = oracles.fivebar_singular_actuators(bar, "serial2", 0.3, +1)
    ranges = []
    for name, a, b in (("mot1", p[0], q[0]), ("mot2", p[1], q[1])):
        step = (b - a) / (N - 3)
        ranges += ["--range", f"{name}={a - step!r}:{b + step!r}:{N}"]
    return ranges, p, q


def _scan(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, *options: str) -> Any:
    """``gcasing scan`` of the 5-bar with ``--plot``: the exit code, and the grid, data
    and units the drawing was given (the drawing itself still runs)."""
    seen: dict[str, Any] = {}
    draw = plots.singularity_map

    def keep(mechanism: str, grid: Any, data: Any, units: Any) -> Any:
        seen.update(mechanism=mechanism, grid=grid, data=data, units=units)
        return draw(mechanism, grid, data, units)

    monkeypatch.setattr(plots, "singularity_map", keep)
    result = runner.invoke(app, ["scan", str(FIVEBAR), *options, "--no-progress"])
    return result, seen


@pytest.fixture(scope="module")
def bar() -> oracles.FiveBar:
    return oracles.fivebar_from_urdf(FIVEBAR)


def test_singular_cells_of_the_map_are_the_oracles(
    bar: oracles.FiveBar, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    ranges, p, _ = _ranges(bar)
    plot = tmp_path / "map.png"
    result, seen = _scan(tmp_path, monkeypatch, *ranges, "--plot", str(plot))
    assert result.exit_code == 1, result.output  # two singular poses
    assert plot.read_bytes()[:8] == PNG
    grid, data = seen["grid"], seen["data"]
    assert seen["units"] == {"mot1": "rad", "mot2": "rad"}
    assert grid.shape == (N, N) and len(data) == N * N and data.measure == "sigma_ratio"
    values = grid.task_values(np.arange(grid.size))
    assert np.allclose([values["mot1"][N + 1], values["mot2"][N + 1]], p, atol=1e-15)
    # The oracle's conditions at every node, on the scan's assembly branch.
    conditions = np.array(
        [
            oracles.fivebar_conditions(bar, oracles.fivebar_closed_configuration(bar, m1, m2, +1))
            for m1, m2 in zip(values["mot1"], values["mot2"], strict=True)
        ]
    ).reshape(N, N, 3)
    # Where the oracle puts a singular set through a node: a condition vanishes there
    # (to round-off) and changes sign between the node's neighbours on either side.
    expected = {}
    for i in range(N):
        for j in range(N):
            for k, kind in ((0, "parallel"), (1, "serial"), (2, "serial")):
                if abs(conditions[i, j, k]) > 1e-9:
                    continue
                across = [
                    conditions[i - 1, j, k] * conditions[i + 1, j, k],
                    conditions[i, j - 1, k] * conditions[i, j + 1, k],
                ]
                assert min(across) < 0, (i, j, k)  # cells adjacent to a sign change
                expected[i * N + j] = kind
    assert sorted(expected) == [N + 1, N * N - N - 2]  # serial1 at (1, 1), serial2 at (9, 9)
    singular = {int(i): str(data.kinds[i]) for i in np.flatnonzero(data.kinds != "none")}
    assert singular == expected
    # The colour field is the closure verdict's measure: ~0 on the sets, a grid step's
    # worth everywhere else (no other node is near-singular).
    off = np.ones(N * N, dtype=bool)
    off[list(expected)] = False
    assert np.all(data.values[~off] < 1e-9)
    assert np.all(data.values[off] > 1e-4)
    # The derived robot's det (platform rod_2), whose zero level is drawn, is there and
    # signed at every regular node.
    assert np.isfinite(data.det[off]).all() and data.det.min() < 0 < data.det.max()


def test_an_unknown_plot_measure_and_a_one_axis_scan_write_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    plot, out = tmp_path / "map.png", tmp_path / "rows.csv"
    cases = [
        (["--range", "mot1=0:0.2:3", "--plot", str(plot)], "--plot needs a 2-D scan"),
        (
            ["--range", "mot1=0:0.2:3", "--range", "mot2=0:0.2:2049", "--plot", str(plot)],
            "2049 values",
        ),
        (
            [*GRID, "--plot", str(plot), "--plot-measure", "volume"],
            "--plot-measure volume",
        ),
        ([*GRID, "--plot", str(tmp_path / "map.bmp")], "not a format"),
    ]
    for options, says in cases:
        result, seen = _scan(tmp_path, monkeypatch, *options, "--out", str(out))
        assert result.exit_code == 2, result.output
        (line,) = result.stderr.strip().splitlines()
        assert line.startswith("gcasing: ") and says in line, line
        assert not seen and not plot.exists() and not out.exists()


def test_sigma_and_det_maps_of_the_fivebar(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # log-sigma is the closure verdict's measure in log10; det is the derived robot's.
    ranges = ["--range", "mot1=-0.6:0.6:5", "--range", "mot2=-0.6:0.6:4"]
    for measure in ("log-sigma", "det"):
        plot = tmp_path / f"{measure}.svg"
        result, seen = _scan(
            tmp_path, monkeypatch, *ranges, "--plot", str(plot), "--plot-measure", measure
        )
        assert result.exit_code == 0, result.output
        assert plot.read_text(encoding="utf-8").lstrip().startswith("<?xml")
        data = seen["data"]
        assert data.signed is (measure == "det") and len(data) == 20
        if measure == "det":
            assert np.array_equal(data.values, data.det)
        else:
            assert np.all(data.values < 0)  # log10 of relative singular values


def test_poses_after_an_unreachable_stretch_start_beside_a_closed_neighbour() -> None:
    """Grid lines that begin in the 5-bar's unreachable corner: the first closed pose of
    each starts from the closed pose beside it in the previous line (the better
    conditioned neighbour), not from one across the grid. No pose of this window is
    singular (closure verdict) and the oracle's three conditions keep their signs on
    it, so det keeps its sign too (a whole column flipped before)."""
    import json

    bar = oracles.fivebar_from_urdf(FIVEBAR)
    result = runner.invoke(
        app,
        [
            "scan",
            str(FIVEBAR),
            "--range",
            "mot1=0.36:0.6:5",
            "--range",
            "mot2=-1.2:-0.72:9",
            "--format",
            "json",
        ],
    )
    rows = [p for p in json.loads(result.stdout)["poses"] if p["status"] == "closed"]
    assert len(rows) > 25 and all(p["kind"] == "none" for p in rows)
    # The scan's own closed configurations (grid_poses, the walk the command runs):
    # one assembly branch of the oracle all over the window.
    from gcasing.io.poses import grid_from_ranges
    from gcasing.model.loop_files import read_loop_model
    from gcasing.verdict.loopsession import LoopSession, grid_poses

    session = LoopSession.open(read_loop_model(FIVEBAR))
    grid = grid_from_ranges(["mot1=0.36:0.6:5", "mot2=-1.2:-0.72:9"], session.actuator_space())
    lm = session.model
    names = [j for j in lm.joints if len(lm.dofs([j])) == 1]
    signs = {
        tuple(np.sign(oracles.fivebar_conditions(bar, lm.joint_values(pose.mounting.q, names))))
        for _, pose in grid_poses(session, grid)
        if pose.status == "closed"
    }
    # Neither the parallel set (i) nor a leg's serial set (ii, iii: where a leg's
    # actuation line turns round, det's sign with it) crosses the window.
    assert len(signs) == 1
    assert len({np.sign(p["gca"]["det"]) for p in rows}) == 1
