"""Tests of the singularity map (``scan --plot``): what is drawn, not only that a file is.

The reference is Tsai's 3-UPU at z = 0.35 (``robots/3-upu.yaml``): its constraint
condition (n1 x n2) . n3, Eq. (15b), and so its det change sign across the circle
x^2 + y^2 = 0.3^2 — the constraint singularity of the paper's Fig. 1 (e) — and nowhere
else in the window |x|, |y| <= 0.4.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.io import plots
from gcasing.io.rows import PlotData, RowBlock, ScanRow

ROOT = Path(__file__).resolve().parent.parent
UPU = str(ROOT / "robots" / "3-upu.yaml")
SMG = str(ROOT / "robots" / "mcgill-smg.yaml")
runner = CliRunner()


def draw(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, robot: str, *options: str) -> Any:
    """Run ``gcasing scan ROBOT OPTIONS --plot`` and return the figure it saved."""
    figures = []
    build = plots.singularity_map

    def keep(*args: Any, **kwargs: Any) -> Any:
        figures.append(build(*args, **kwargs))
        return figures[-1]

    monkeypatch.setattr(plots, "singularity_map", keep)
    plot = tmp_path / "map.png"
    result = runner.invoke(app, ["scan", robot, *options, "--plot", str(plot), "--no-progress"])
    assert result.exit_code in (0, 1), result.output
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (figure,) = figures
    return figure


def mesh_of(figure: Any) -> Any:
    from matplotlib.collections import QuadMesh

    return next(c for c in figure.axes[0].collections if isinstance(c, QuadMesh))


def legend_texts(figure: Any) -> list[str]:
    legends = [a.get_legend() for a in figure.axes if a.get_legend() is not None]
    return [t.get_text() for legend in legends for t in legend.get_texts()]


def zero_level(figure: Any, name: str) -> np.ndarray:
    """The vertices of the zero-level contour of ``name`` (none when not drawn)."""
    (contour,) = [c for c in figure.axes[0].collections if c.get_gid() == f"zero:{name}"] or [None]
    if contour is None:
        return np.zeros((0, 2))
    return np.concatenate([p.vertices for p in contour.get_paths()] or [np.zeros((0, 2))])


# --- colour scale -------------------------------------------------------------------------


def test_an_outlier_does_not_set_the_colour_limit() -> None:
    values = np.random.default_rng(3).uniform(-1.0, 1.0, 400)
    values[17] = 1e6
    lo, hi, extend = plots.colour_limits(values, signed=True)
    assert lo == -hi and 0.9 < hi <= 1.0 and extend == "both"
    lo, hi, extend = plots.colour_limits(np.abs(values), signed=False)
    assert 0.0 <= lo < 0.05 and 0.9 < hi <= 1.0 and extend == "both"
    # One outlier among few values is clipped too: the quantile is taken at a value.
    assert plots.colour_limits(np.array([0.1, -0.2, 0.3, 1e6]), signed=True)[1] == 0.3


def test_colour_limits_without_outliers_or_values() -> None:
    assert plots.colour_limits(np.array([-0.5, 0.5]), signed=True) == (-0.5, 0.5, "neither")
    assert plots.colour_limits(np.array([np.nan]), signed=True) == (-1.0, 1.0, "neither")
    assert plots.colour_limits(np.zeros(3), signed=True) == (-1.0, 1.0, "neither")
    assert plots.colour_limits(np.full(4, 2.0), signed=False) == (1.5, 2.5, "neither")


# --- what a map of the 3-UPU shows --------------------------------------------------------


def test_map_of_the_3upu_shows_the_constraint_circle(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # 21 x 21 poses, none of them on the circle: no row is singular, but the det and the
    # constraint condition change sign across it.
    figure = draw(
        tmp_path, monkeypatch, UPU, "--range", "x=-0.4:0.4:21", "--range", "y=-0.4:0.4:21"
    )
    for name in ("constraint", "det"):
        vertices = zero_level(figure, name)
        assert len(vertices) > 20, name
        radius = np.hypot(vertices[:, 0], vertices[:, 1])
        assert np.allclose(radius, 0.3, atol=0.01), name  # Fig. 1 (e)
    assert not len(zero_level(figure, "actuation"))  # (s1 x s2) . s3 keeps its sign here
    texts = legend_texts(figure)
    assert {"det = 0", "constraint condition = 0"} <= set(texts)
    assert not any("singularity (" in t or "actuation" in t for t in texts)
    mesh = mesh_of(figure)
    vmin, vmax = mesh.norm.vmin, mesh.norm.vmax
    assert np.isfinite([vmin, vmax]).all() and vmin == -vmax and 0.05 < vmax <= 1.0
    title = figure.axes[0].get_title()
    assert "no parallel singularity" not in title
    assert "crossing zero: det, constraint condition" in title


def test_map_marks_singular_poses_by_kind(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # A grid with twelve poses on the circle: (0, ±0.3), (±0.3, 0), (±0.18, ±0.24), ...
    figure = draw(
        tmp_path, monkeypatch, UPU, "--range", "x=-0.3:0.3:11", "--range", "y=-0.3:0.3:11"
    )
    ax = figure.axes[0]
    (marks,) = [line for line in ax.lines if line.get_gid() == "singular:constraint"]
    x, y = marks.get_data()
    assert len(x) >= 1 and np.allclose(np.hypot(x, y), 0.3)
    texts = legend_texts(figure)
    assert f"constraint singularity ({len(x)} pose{'s' if len(x) > 1 else ''})" in texts
    assert "constraint condition = 0" in texts
    title = ax.get_title()
    assert f"constraint singularity: {len(x)} pose" in title
    assert "no parallel singularity" not in title
    # The normalised det is at most 1 in magnitude (Hadamard): no row sets the scale.
    assert mesh_of(figure).norm.vmax <= 1.0


def test_a_window_without_singularity_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    figure = draw(
        tmp_path, monkeypatch, UPU, "--range", "x=-0.05:0.05:5", "--range", "y=-0.05:0.05:5"
    )
    assert not [c for c in figure.axes[0].collections if str(c.get_gid()).startswith("zero:")]
    assert legend_texts(figure) == []
    assert "no parallel singularity in this window" in figure.axes[0].get_title()


def test_a_one_pose_axis_is_drawn_and_its_crossing_told(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # One row of poses across the circle: no contour can be drawn, the title says the
    # det changes sign, and the cells have a height (the map was once blank).
    figure = draw(tmp_path, monkeypatch, UPU, "--range", "x=-0.4:0.4:21", "--range", "y=0.1:0.1:1")
    mesh = mesh_of(figure)
    assert mesh.get_array().count() == 21
    y0, y1 = figure.axes[0].get_ylim()
    assert y1 - y0 > 0.01
    title = figure.axes[0].get_title()
    assert "crossing zero: det" in title and "no parallel singularity" not in title
    assert legend_texts(figure) == []


def test_log_sigma_map_and_unreachable_poses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The McGill SMG's corner is out of reach; its Eq. (18) curve crosses the window.
    figure = draw(
        tmp_path, monkeypatch, SMG,
        "--range", "x=-0.1:0.35:10", "--range", "y=0.2:0.4:6", "--plot-measure", "log-sigma",
    )  # fmt: skip
    mesh = mesh_of(figure)
    assert -16.0 <= mesh.norm.vmin < mesh.norm.vmax < 0.0  # log10 of ratios below 1
    assert mesh.colorbar.ax.get_ylabel() == "log10 σmin/σmax"
    texts = legend_texts(figure)
    assert "planes condition = 0" in texts and "det = 0" in texts
    assert any(t.startswith("unreachable (") for t in texts)
    assert "no parallel singularity" not in figure.axes[0].get_title()


def test_unknown_plot_measure_exits_2(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        ["scan", UPU, "--range", "x=0:0.1:2", "--range", "y=0:0.1:2", "--no-progress",
         "--plot", str(tmp_path / "m.png"), "--plot-measure", "planes"],
    )  # fmt: skip
    assert result.exit_code == 2
    assert "--plot-measure planes" in result.stderr and "constraint" in result.stderr
    assert not (tmp_path / "m.png").exists()
    # Refused before the scan: nothing is written with --out either.
    out = tmp_path / "rows.csv"
    result = runner.invoke(
        app,
        ["scan", UPU, "--range", "x=0:0.1:2", "--range", "y=0:0.1:2", "--no-progress",
         "--out", str(out), "--plot", str(tmp_path / "m.png"), "--plot-measure", "planes"],
    )  # fmt: skip
    assert result.exit_code == 2 and not out.exists()


# --- the data behind a map ----------------------------------------------------------------


def test_plot_data_of_singular_rows_keeps_the_field_signed() -> None:
    # A singular row of the general class has no det and no conditions: NaN there, its
    # kind kept for the marker, the det field still signed (it was once turned unsigned).
    rows = [
        ScanRow({"x": 0.0, "y": 0.0}, "assembled", "none", "I", -0.1, 0.2,
                {"actuation": (0.3, 0.3), "constraint": (-0.2, -0.2)}),
        ScanRow({"x": 0.0, "y": 1.0}, "assembled", "constraint", "general", None, 0.0),
        ScanRow({"x": 1.0, "y": 0.0}, "unreachable", "unreachable", None, None, None),
    ]  # fmt: skip
    block = RowBlock.from_rows(rows, ("x", "y"))
    data = PlotData.concatenate([block.plot_data("det"), block.plot_data("det")], "det")
    assert data.signed and len(data) == 6
    assert np.allclose(data.values, [-0.1, np.nan, np.nan] * 2, equal_nan=True)
    assert np.allclose(data.conditions["constraint"], [-0.2, np.nan, np.nan] * 2, equal_nan=True)
    assert data.kinds.tolist() == ["none", "constraint", "unreachable"] * 2
    log = block.plot_data("log-sigma")
    assert not log.signed
    assert np.allclose(log.values, [np.log10(0.2), -16.0, np.nan], equal_nan=True)
