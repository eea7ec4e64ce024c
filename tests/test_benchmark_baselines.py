"""The hand-written numpy baselines of benchmarks/baselines.py equal gcasing's results.

The baselines (issue #14) build each robot's 6 x 6 from closed-form inverse kinematics
and the file's numbers only; here their ``|det|`` and ``σ-ratio`` are compared with
gcasing's per-pose path (``Analyzer``) on seeded random poses and with ``gcasing scan
--format json`` (the batched grid path the benchmark times) on a grid, to 1e-9. So the
baselines cannot drift from what they are measured against, and gcasing is checked by
a computation that shares none of its kinematics. The last test shows the comparison
can fail: each robot's rows changed by one plausible mistake miss by far more.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.model.loader import load
from gcasing.verdict.analysis import Analyzer

ROOT = Path(__file__).resolve().parent.parent
TOL = 1e-9


def _baselines() -> ModuleType:
    spec = importlib.util.spec_from_file_location("baselines", ROOT / "benchmarks/baselines.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["baselines"] = module
    spec.loader.exec_module(module)
    return module


B = _baselines()
ROBOTS = list(B.BASELINES)


def _random_poses(name: str, count: int = 40) -> Any:
    box = np.array(B.BOXES[name])
    rng = np.random.default_rng(14)
    return box[:, 0] + rng.random((count, 3)) * (box[:, 1] - box[:, 0])


def _gcasing_per_pose(name: str, poses: Any) -> tuple[Any, Any]:
    analyzer = Analyzer(load(ROOT / "robots" / f"{name}.yaml"))
    results = list(analyzer.along([dict(zip("xyz", map(float, p), strict=True)) for p in poses]))
    assert all(r.kind == "none" for r in results), name  # regular poses: det and σ defined
    dets = [abs(r.det) for r in results if r.det is not None]  # a None shortens it: a failure
    return np.array(dets), np.array([r.sigma_ratio for r in results])


def _deviation(name: str, matrices: Any, poses: Any, expected: tuple[Any, Any]) -> float:
    det, sigma = B.measures(matrices(B.geometry(name), poses))
    return float(max(np.max(np.abs(det - expected[0])), np.max(np.abs(sigma - expected[1]))))


@pytest.mark.parametrize("name", ROBOTS)
def test_baseline_equals_the_per_pose_path(name: str) -> None:
    poses = _random_poses(name)
    expected = _gcasing_per_pose(name, poses)
    det, sigma = B.baseline(name, B.geometry(name), poses)
    assert np.ptp(sigma) > 0.01  # the poses are not all alike
    np.testing.assert_allclose(det, expected[0], rtol=0, atol=TOL)
    np.testing.assert_allclose(sigma, expected[1], rtol=0, atol=TOL)


@pytest.mark.parametrize("name", ROBOTS)
def test_baseline_equals_gcasing_scan_on_a_grid(name: str) -> None:
    ranges = [f"{c}={lo}:{hi}:4" for c, (lo, hi) in zip("xyz", B.BOXES[name], strict=True)]
    args = ["scan", str(ROOT / "robots" / f"{name}.yaml"), "--format", "json"]
    for r in ranges:
        args += ["--range", r]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)["results"]
    assert len(rows) == 64
    poses = np.array([[row["task"][c] for c in "xyz"] for row in rows])
    det, sigma = B.baseline(name, B.geometry(name), poses)
    np.testing.assert_allclose(det, [abs(row["det"]) for row in rows], rtol=0, atol=TOL)
    np.testing.assert_allclose(sigma, [row["sigma_ratio"] for row in rows], rtol=0, atol=TOL)


def _upu_unscaled(g: dict[str, Any], p: Any) -> Any:
    """The 3-UPU with moments not divided by the length scale."""
    return B.upu_matrices({**g, "L": 1.0}, p)


def _delta_orthogonal(g: dict[str, Any], p: Any) -> Any:
    """The Delta-linear's actuation force moved by its couple to be orthogonal to it (the
    least-norm line gcasing took before its lines went through the platform pivot)."""
    matrices = B.delta_matrices(g, p)
    m, n = matrices[:, 3:, 3:], matrices[:, :3, 3:]
    matrices[:, 3:, 3:] = m - np.einsum("nki,nki->nk", m, n)[..., None] * n
    return matrices


def _orthoglide_least_change(g: dict[str, Any], p: Any) -> Any:
    """The Orthoglide's actuation force by the least change of its couples to zero pitch
    (a line, but not through the platform pivot B)."""
    matrices = B.orthoglide_matrices(g, p)
    t = matrices[:, 3:, :3]
    w = B._unit(g["w"])
    m = np.einsum("nki,ki->nk", matrices[:, 3:, 3:], w)[..., None] * w
    normal = t - np.einsum("nki,ki->nk", t, w)[..., None] * w
    scale = np.einsum("nki,nki->nk", t, m) / np.einsum("nki,nki->nk", normal, normal)
    matrices[:, 3:, 3:] = m - scale[..., None] * normal
    return matrices


@pytest.mark.parametrize(
    ("name", "wrong"),
    [
        ("3-upu", _upu_unscaled),
        ("delta-linear", _delta_orthogonal),
        ("orthoglide", _orthoglide_least_change),
    ],
)
def test_the_comparison_catches_a_wrong_row(name: str, wrong: Any) -> None:
    poses = _random_poses(name, 10)
    expected = _gcasing_per_pose(name, poses)
    assert _deviation(name, B.BASELINES[name][1], poses, expected) <= TOL
    assert _deviation(name, wrong, poses, expected) > 1e-4
