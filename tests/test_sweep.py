"""Design sweeps (``gcasing.engine.sweep``, ``gcasing sweep``) against independent computations.

Designs are Tsai 3-UPUs of base radius ``a`` and platform radius ``b``, built by
:class:`UpuDesigns` from ``tests/oracles.upu_description`` (an independent generator
of the robot file) through :func:`gcasing.model.loader.load_text`. The 3-UPU's
constraint-singular set is the cylinder ``ρ = 2|a − b|`` about the z axis (any z), and
its σ-ratio is that of ``oracles.upu_matrix``, built from the joint axes in numpy; so
which designs pass and the smallest σ-ratio of each are known without gcasing.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import shutil
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.engine import sweep as sweeping
from gcasing.errors import DescriptionError
from gcasing.model import sweep_file as sweep_spec
from gcasing.model.design import Settings, Workspace
from gcasing.model.loader import load_text
from gcasing.model.robot import Robot
from tests import oracles

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()

H = 0.35  # home height of every design (the reference file's)
W = 0.3  # the workspace: x from 0 to W at y = 0, z = H (a radial segment)
SEGMENT = Workspace(ranges=[f"x=0.0:{W!r}:31"])  # spacing 0.01
MARGIN = 0.004
CLI_MARGIN = 0.05  # the command's tests: 7 poses 0.05 apart


@dataclass(frozen=True)
class UpuDesigns:
    """Robot factory of the tests: the 3-UPU of radii ``a`` and ``b`` (defaults those
    of robots/3-upu.yaml), written by ``oracles.upu_description``. Setting any other
    name is refused, as the loader refuses a name that is not a parameter."""

    def __call__(self, values: Mapping[str, float]) -> Robot:
        unknown = sorted(set(values) - {"a", "b"})
        if unknown:
            raise DescriptionError(f"cannot set {unknown[0]}: not a parameter", file="3-upu")
        a, b = float(values.get("a", 0.30)), float(values.get("b", 0.15))
        if min(a, b) <= 0:
            raise DescriptionError(f"radii must be positive, got a = {a!r}, b = {b!r}")
        text = yaml.safe_dump(oracles.upu_description(a, b, H))
        return load_text(text, file=f"3-upu(a={a!r}, b={b!r})")


def oracle_sigma(a: float, b: float, xs: np.ndarray) -> np.ndarray:
    """σmin/σmax of the oracle's 6×6 at (x, 0, H), with gcasing's normalisation (moments
    about the platform point over the file's length scale max(a, b))."""
    return np.array(
        [
            oracles.sigma_ratio(oracles.upu_matrix(a, b, np.array([x, 0.0, H]), max(a, b)))
            for x in xs
        ]
    )


def run(*args: str, env: dict[str, str] | None = None) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args), env=env)
    return result.exit_code, result.stdout, result.stderr


# --- sampling ---------------------------------------------------------------------------


def test_grid_designs_are_the_product_of_linspaces_first_slowest() -> None:
    ranges = {"a": (0.2, 0.4, 3), "b": (0.05, 0.2, 4), "c": (1.0, 1.0, 1)}
    expected = list(
        itertools.product(*(np.linspace(lo, hi, n).tolist() for lo, hi, n in ranges.values()))
    )
    assert sweep_spec.grid_designs(ranges).tolist() == [list(e) for e in expected]


def test_latin_hypercube_puts_one_design_in_every_stratum_of_every_parameter() -> None:
    bounds = [(0.2, 0.4), (-1.0, 3.0), (5.0, 5.5)]
    for count, seed in ((1, 0), (7, 1), (50, 2)):
        designs = sweep_spec.lhs_designs(bounds, count, seed)
        assert designs.shape == (count, 3)
        for j, (lo, hi) in enumerate(bounds):
            strata = np.floor((designs[:, j] - lo) / (hi - lo) * count).astype(int)
            assert sorted(strata.tolist()) == list(range(count))
        np.testing.assert_array_equal(designs, sweep_spec.lhs_designs(bounds, count, seed))
    assert not np.array_equal(
        sweep_spec.lhs_designs(bounds, 50, 2), sweep_spec.lhs_designs(bounds, 50, 3)
    )


def test_random_designs_are_uniform_in_the_box_and_seeded() -> None:
    bounds = [(0.2, 0.4), (-1.0, 3.0)]
    designs = sweep_spec.random_designs(bounds, 4000, 5)
    low, high = np.array(bounds).T
    assert np.all(designs >= low) and np.all(designs < high)
    # Mean and variance of a uniform law, to 4 standard errors.
    u = (designs - low) / (high - low)
    assert np.all(np.abs(u.mean(axis=0) - 0.5) < 4 * np.sqrt(1 / 12 / 4000))
    np.testing.assert_allclose(u.var(axis=0), 1 / 12, rtol=0.05)
    np.testing.assert_array_equal(designs, sweep_spec.random_designs(bounds, 4000, 5))


# --- the engine against the closed form -------------------------------------------------


def test_sweep_finds_the_closed_form_constraint_cylinder_boundary() -> None:
    # Generic (a, b) of a Latin hypercube: a design fails exactly when the segment
    # 0 ≤ x ≤ W comes within the margin of the cylinder ρ = 2|a − b|.
    values = sweep_spec.lhs_designs([(0.20, 0.36), (0.06, 0.18)], 8, seed=4)
    designs = [{"a": a, "b": b} for a, b in values.tolist()]
    settings = Settings(margin=MARGIN)
    rows = list(sweeping.run_sweep(UpuDesigns(), designs, SEGMENT, settings))
    assert [r.index for r in rows] == list(range(len(designs)))
    xs = np.linspace(0.0, W, 31)
    inside, outside = [], []
    for row, d in zip(rows, designs, strict=True):
        a, b = d["a"], d["b"]
        sigma = oracle_sigma(a, b, xs)
        found = row.smallest["sigma_ratio"]
        assert found.value == pytest.approx(sigma.min(), rel=1e-7, abs=1e-12), row
        assert found.task == {"x": float(xs[np.argmin(sigma)]), "y": 0.0, "z": H}, row
        assert row.passed == bool(sigma.min() >= MARGIN), row
        assert row.poses == 31 and row.reachable == 1.0, row
        radius = oracles.upu_cylinder_radius(a, b)
        # The segment crosses the cylinder within 0.005 of a pose: σ ≤ 0.6 × 0.005 < margin.
        if radius < W - 0.01:
            inside.append(radius)
            assert not row.passed and row.failing > 0, row
        elif radius > W + 0.02:  # 0.02 beyond the segment's end: σ ≥ 0.28 × 0.02 > margin
            outside.append(radius)
            assert row.passed and row.failing == 0, row
    assert len(inside) >= 3 and len(outside) >= 3, (inside, outside)
    # The boundary found: failing designs lie below the closed form's radius W, passing
    # ones above it (within the margin's band of 0.02).
    radii = [oracles.upu_cylinder_radius(d["a"], d["b"]) for d in designs]
    failing = [radius for radius, r in zip(radii, rows, strict=True) if not r.passed]
    passing = [radius for radius, r in zip(radii, rows, strict=True) if r.passed]
    assert max(failing) < min(passing)
    assert max(failing) < W + 0.02 and min(passing) > W - 0.01


def test_designs_whose_cylinder_meets_a_pose_count_it_as_a_constraint_singularity() -> None:
    # a = 0.2 … 0.35 with b = 0.15: the cylinder's radius 0.1, 0.2, 0.3 falls on a pose of
    # x = 0, 0.025, …, 0.3 (to rounding); 0.4 misses the segment.
    spec = sweep_spec.grid_designs({"a": (0.2, 0.35, 4)})
    designs = [{"a": a} for (a,) in spec.tolist()]
    workspace = Workspace(ranges=["x=0.0:0.3:13"])
    rows = list(sweeping.run_sweep(UpuDesigns(), designs, workspace, Settings()))
    xs = np.linspace(0.0, 0.3, 13)
    for row, d in zip(rows, designs, strict=True):
        on = int(np.count_nonzero(oracle_sigma(d["a"], 0.15, xs) < 1e-12))
        assert on == (1 if d["a"] < 0.34 else 0)
        assert row.by_kind.get("constraint", 0) == on, row
        assert row.fraction("constraint") == on / 13
        assert row.fraction("actuation") == row.fraction("leg") == 0.0
        assert row.singular == on / 13
        assert row.passed == (on == 0), row


def test_a_design_that_cannot_be_built_is_an_invalid_row() -> None:
    rows = list(
        sweeping.run_sweep(
            UpuDesigns(), [{"a": 0.3}, {"a": -0.1}], Workspace(ranges=["x=0:0.1:2"]), Settings()
        )
    )
    assert rows[0].passed and rows[0].status == "evaluated"
    assert (rows[1].status, rows[1].passed, rows[1].poses) == ("invalid", False, 0)
    assert rows[1].message == "<robot>: radii must be positive, got a = -0.1, b = 0.15"
    fields = sweeping.csv_fields(rows[1], ["a"], ["x", "y", "z"])
    assert fields[2:5] == ["invalid", "false", "0"] and fields[-1] == rows[1].message


# --- a design's row is its gate run -----------------------------------------------------


@pytest.mark.parametrize("measure", ["sigma_ratio", "condition"])
def test_a_design_row_equals_a_separate_gate_run(tmp_path: Path, measure: str) -> None:
    workspace = {"x": [0.0, 0.3, 13], "z": [0.3, 0.4, 2]}
    settings = Settings(margin=0.01, measure=measure)
    ranges = [f"{n}={lo!r}:{hi!r}:{c}" for n, (lo, hi, c) in workspace.items()]
    for a, b in ((0.3, 0.15), (0.37, 0.11), (0.26, 0.19)):
        (row,) = sweeping.run_sweep(
            UpuDesigns(), [{"a": a, "b": b}], Workspace(ranges=ranges), settings
        )
        robot = tmp_path / f"upu-{a}-{b}.yaml"
        robot.write_text(yaml.safe_dump(oracles.upu_description(a, b, H)), encoding="utf-8")
        gate = tmp_path / f"gate-{a}-{b}.yaml"
        gate.write_text(
            yaml.safe_dump(
                {"robot": robot.name, "workspace": workspace, "margin": 0.01, "measure": measure}
            ),
            encoding="utf-8",
        )
        code, out, _ = run("gate", str(gate), "--format", "json")
        summary = json.loads(out)["summary"]
        assert code == (0 if row.passed else 1), row
        assert (row.poses, row.by_kind) == (summary["poses"], summary["by_kind"])
        smallest = summary["smallest_margin"]
        assert row.smallest[measure].value == smallest["value"]
        assert row.smallest[measure].task == smallest["task"]


# --- the command line -------------------------------------------------------------------


def sweep_file(tmp_path: Path, **fields: Any) -> Path:
    shutil.copy(ROOT / "robots" / "3-upu.yaml", tmp_path)  # a sweep's paths stay inside
    data = {
        "robot": "3-upu.yaml",
        "parameters": {"a": [0.20, 0.36], "b": [0.06, 0.18]},
        "sample": {"method": "lhs", "count": 6, "seed": 4},
        "workspace": {"x": [0.0, W, 7]},
        "margin": CLI_MARGIN,
    }
    data.update(fields)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def test_sweep_command_writes_one_row_per_design_and_ranks_the_table(tmp_path: Path) -> None:
    path = sweep_file(tmp_path)
    out, plot = tmp_path / "designs.csv", tmp_path / "map.svg"
    code, table, err = run(
        "sweep", str(path), "--out", str(out), "--plot", str(plot), "--workers", "1"
    )
    assert err == ""
    rows = list(csv.DictReader(io.StringIO(out.read_text(encoding="utf-8"))))
    expected = sweep_spec.lhs_designs([(0.20, 0.36), (0.06, 0.18)], 6, seed=4)
    assert [(float(r["a"]), float(r["b"])) for r in rows] == [tuple(e) for e in expected]
    assert [int(r["design"]) for r in rows] == list(range(6))
    passed = [r["passed"] == "true" for r in rows]
    assert code == (0 if all(passed) else 1) and any(passed) and not all(passed)
    for r in rows:
        a, b = float(r["a"]), float(r["b"])
        sigma = oracle_sigma(a, b, np.linspace(0.0, W, 7))
        assert float(r["sigma_ratio_min"]) == pytest.approx(sigma.min(), rel=1e-7, abs=1e-12)
        assert (r["passed"] == "true") == bool(sigma.min() >= CLI_MARGIN)
    # The table lists the passing designs first, by their smallest sigma ratio.
    order = sorted(rows, key=lambda r: (r["passed"] != "true", -float(r["sigma_ratio_min"])))
    listed = [line.split("│")[2].strip() for line in table.splitlines() if line.count("│") > 5]
    assert listed == [r["design"] for r in order], table
    assert "6 designs:" in table.splitlines()[-1]
    svg = plot.read_text(encoding="utf-8")
    assert 'id="failing"' in svg


def test_sweep_json_document(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, sample={"method": "random", "count": 3, "seed": 1})
    code, out, _ = run("sweep", str(path), "--format", "json", "--workers", "1")
    document = json.loads(out)
    assert document["parameters"] == ["a", "b"]
    assert document["sampling"] == {"method": "random", "count": 3, "seed": 1}
    assert document["summary"]["designs"] == 3
    first = document["designs"][0]
    assert set(first) >= {"design", "parameters", "passed", "reachable", "singular_by_kind"}
    assert set(first["smallest"]) == {"sigma_ratio", "det", "condition"}
    assert code == (0 if document["summary"]["failed"] == 0 else 1)
    # --format csv on standard output is the --out file.
    out_file = tmp_path / "designs.csv"
    code, text, _ = run(
        "sweep", str(path), "--format", "csv", "--out", str(out_file), "--workers", "1"
    )
    assert text == out_file.read_text(encoding="utf-8") and text.count("\n") == 4


def test_a_bad_pose_file_header_exits_2_before_the_sweep(tmp_path: Path) -> None:
    (tmp_path / "poses.csv").write_text("x,q\n0,1\n", encoding="utf-8")
    data = yaml.safe_load(sweep_file(tmp_path).read_text(encoding="utf-8"))
    del data["workspace"]
    data["poses_file"] = "poses.csv"
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    code, out, err = run("sweep", str(path))
    assert (code, out) == (2, "") and "poses.csv" in err and "q" in err, err


def test_local_processes_and_a_dask_cluster_write_the_same_csv(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from distributed import LocalCluster

    path = sweep_file(tmp_path)
    outs = {name: tmp_path / f"{name}.csv" for name in ("here", "processes", "cluster", "env")}
    assert run("sweep", str(path), "--out", str(outs["here"]), "--workers", "1")[0] == 1
    assert run("sweep", str(path), "--out", str(outs["processes"]), "--workers", "2")[0] == 1
    with LocalCluster(
        n_workers=2, processes=False, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        address = cluster.scheduler_address
        code, _, err = run("sweep", str(path), "--out", str(outs["cluster"]), "--cluster", address)
        assert (code, err) == (1, ""), err
        code, _, err = run(
            "sweep", str(path), "--out", str(outs["env"]), env={"GCASING_CLUSTER": address}
        )
        assert (code, err) == (1, ""), err
    reference = outs["here"].read_bytes()
    assert reference.count(b"\n") == 7
    for name in ("processes", "cluster", "env"):
        assert outs[name].read_bytes() == reference, name


def test_cluster_without_dask_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    code, _, err = run("sweep", str(sweep_file(tmp_path)), "--cluster", "tcp://127.0.0.1:1")
    assert code == 2
    assert err == (
        "gcasing: --cluster tcp://127.0.0.1:1: dask.distributed is not installed: install "
        "'gcasing[cluster]'\n"
    )


def test_sweep_of_a_file_without_parameters_says_so(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, robot="3-upu.yaml")
    robot = tmp_path / "3-upu.yaml"
    explicit = ROOT / "tests" / "data" / "explicit" / "3-upu.yaml"
    robot.write_text(explicit.read_text(encoding="utf-8"))
    code, out, err = run("sweep", str(path))
    assert (code, out) == (2, "")
    assert (
        err
        == f"gcasing: {robot}:1: cannot set 'a', 'b': the description has no 'parameters' block\n"
    )


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"parameters": {}}, r"sweep\.yaml:\d+: parameters: \{\} should be non-empty"),
        (
            {"parameters": {"a": [0.2, 0.4]}, "sample": None},
            r"parameters\.a: a grid of designs takes \[start, stop, count\]",
        ),
        ({"parameters": {"a": [0.4, 0.2]}}, r"parameters\.a: low 0\.4 is above high 0\.2"),
        ({"parameters": {"a": [0.2, 0.4, 3]}}, r"parameters\.a: a sampled parameter takes"),
        (
            {"parameters": {"a": [0.2, 0.4, 1001], "b": [0, 1, 1000]}, "sample": None},
            r"parameters: a grid of 1001000 designs: at most 1000000",
        ),
        (
            {"sample": {"method": "sobol", "count": 3, "seed": 1}},
            r"sample\.method: 'sobol' is not one of",
        ),
        ({"parameters": {"a": [".nan", 0.4]}}, r"parameters\.a\.0"),
        ({"poses": [{"x": 0.1}]}, r"give exactly one of workspace, poses, poses_file"),
        ({"margins": 0.1}, r"sweep\.yaml:\d+: margins: unknown key 'margins' \(expected one of"),
        ({"parameters": {"2a": [0.2, 0.4]}}, r"parameters: '2a' does not match"),
    ],
)
def test_bad_sweep_files_are_one_line_errors(
    tmp_path: Path, fields: dict[str, Any], message: str
) -> None:
    path = sweep_file(tmp_path, **fields)
    if fields.get("sample", {}) is None:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        del data["sample"]
        path.write_text(yaml.safe_dump(data), encoding="utf-8")
    with pytest.raises(DescriptionError, match=message):
        sweep_spec.read_sweep(path)
    code, out, err = run("sweep", str(path))
    assert (code, out) == (2, "")
    assert err.startswith(f"gcasing: {path}") and err.count("\n") == 1, err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--out", "x.txt"], "--out x.txt: the file name must end in .csv or .json"),
        (["--plot", "m.png", "--plot-parameters", "a"], "--plot draws a map over two parameters"),
        (["--plot", "m.png", "--plot-parameters", "a,c"], "'c' is not a parameter of the sweep"),
        (["--plot-parameters", "a,b"], "--plot-parameters goes with --plot"),
        (["--workers", "2", "--cluster", "tcp://h:1"], "give --workers (local processes) or"),
    ],
)
def test_bad_sweep_options_exit_2(tmp_path: Path, args: list[str], message: str) -> None:
    code, out, err = run("sweep", str(sweep_file(tmp_path)), *args)
    assert (code, out) == (2, "")
    assert message in err and err.count("\n") == 1, err


def test_a_workspace_that_does_not_fit_the_robot_exits_2(tmp_path: Path) -> None:
    path = sweep_file(tmp_path, workspace={"rz": [0, 1, 2]})
    code, _, err = run("sweep", str(path))
    assert code == 2 and "'rz' is not a task coordinate" in err, err


def test_a_sweep_row_equals_gate_with_set_on_the_parametric_file(tmp_path: Path) -> None:
    """The issue's equality, end to end: ``gcasing sweep`` of robots/3-upu.yaml over
    (a, b) and, per design, ``gcasing gate --set a=…,b=…`` of the same file: the same
    poses, counts by kind, smallest value and its pose, and pass/fail."""
    workspace = {"x": [0.0, 0.3, 7]}
    path = sweep_file(
        tmp_path, sample={"method": "lhs", "count": 3, "seed": 11}, workspace=workspace
    )
    code, out, _ = run("sweep", str(path), "--format", "json", "--workers", "1")
    designs = json.loads(out)["designs"]
    gate = tmp_path / "gate.yaml"
    gate.write_text(
        yaml.safe_dump(
            {
                "robot": "3-upu.yaml",  # copied beside it by sweep_file
                "workspace": workspace,
                "margin": CLI_MARGIN,
            }
        ),
        encoding="utf-8",
    )
    for design in designs:
        values = ",".join(f"{k}={v!r}" for k, v in design["parameters"].items())
        gate_code, gate_out, _ = run("gate", str(gate), "--set", values, "--format", "json")
        summary = json.loads(gate_out)["summary"]
        assert gate_code == (0 if design["passed"] else 1)
        assert design["poses"] == summary["poses"]
        assert design["by_kind"] == summary["by_kind"]
        smallest = design["smallest"]["sigma_ratio"]
        assert smallest["value"] == summary["smallest_margin"]["value"]
        assert smallest["task"] == summary["smallest_margin"]["task"]
    assert code == (0 if all(d["passed"] for d in designs) else 1)
