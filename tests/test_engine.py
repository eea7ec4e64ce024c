"""The compiled verdict (gcasing.engine.compiled, issue #25 item 2) against the numpy
reference (``BatchEvaluator._verdicts`` with ``GCASING_ENGINE=numpy``): the same columns
on every covered robot at grid poses and at random poses near them, a stack of one the
same pose inside a stack of N, and the plain-Python kernels the compiled ones."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import subprocess
import sys
from collections.abc import Iterator
from functools import cache
from typing import Any

import numpy as np
import pytest

from gcasing.engine import compiled, kernels, pose_kernel
from gcasing.engine.plan import uncovered
from gcasing.engine.scan import BatchEvaluator
from gcasing.io.poses import grid_from_ranges
from gcasing.model.loader import load
from gcasing.model.robot import pose_twists
from gcasing.verdict.leg_systems import leg_pivots

# Robot file → a grid around its home pose, wide enough to reach near-singular poses.
COVERED = {
    "robots/3-upu.yaml": ["x=-0.3:0.3:7", "y=-0.3:0.3:7", "z=-0.1:0.6:15"],
    "robots/3-prs.yaml": ["z=0.1:0.5:7", "rx=-1.2:1.2:9", "ry=-1.2:1.2:9"],
    "robots/3-rps.yaml": ["z=0.25:0.6:7", "rx=-0.6:0.6:9", "ry=-0.6:0.6:9"],
    "robots/delta-linear.yaml": ["x=-0.2:0.2:9", "y=-0.2:0.2:9", "z=-0.2:0.2:9"],
    "robots/gough-stewart.yaml": ["x=-0.4:0.4:5", "z=0.2:0.9:5", "rx=-0.9:0.9:5", "rz=-1.5:1.5:5"],
    "robots/mcgill-smg.yaml": ["x=-0.1:0.1:5", "y=0.2:0.4:5", "z=0.0:0.2:5", "rz=-0.6:0.6:5"],
    "robots/orthoglide.yaml": ["x=-0.2:0.2:9", "y=-0.2:0.2:9", "z=-0.2:0.2:9"],
    "robots/solo12-stance.yaml": ["x=-0.1:0.1:5", "z=0.1:0.3:9", "ry=-0.6:0.6:5"],
    "robots/verne.yaml": ["x=-0.3:0.3:9", "y=-0.3:0.3:9", "z=-0.3:0.3:9"],
    "tests/data/upu-yaml.yaml": ["x=-0.2:0.2:7", "y=-0.2:0.2:7", "z=-0.1:0.5:13"],
    "tests/data/upu-urdf.yaml": ["x=-0.2:0.2:7", "y=-0.2:0.2:7", "z=-0.1:0.5:13"],
    "tests/data/cassie-ankle.yaml": ["rz=2.2:3.8:81"],
    "tests/data/cassie-knee.yaml": ["rz=2.2:3.6:81"],
    "tests/data/legs_planar/3-rpr.yaml": ["x=0.1:0.5:9", "y=0.05:0.4:9", "rz=-0.4:0.8:9"],
    "tests/data/legs_planar/3-rrr.yaml": ["x=0.1:0.5:9", "y=0.0:0.4:9", "rz=-0.6:0.4:9"],
    "tests/data/legs_planar/five-bar.yaml": ["x=-0.2:0.4:25", "y=0.1:0.6:25"],
    "tests/data/legs_planar/spherical-3rrr.yaml": [
        "rx=-0.5:0.5:9",
        "ry=-0.5:0.5:9",
        "rz=-0.2:0.8:9",
    ],
}
# Those whose grids reach near-singular poses (σ-ratio below 1e-3: the per-pose path's).
NEAR_SINGULAR = set(COVERED) - {
    "robots/delta-linear.yaml",
    "robots/solo12-stance.yaml",
    "robots/orthoglide.yaml",
    "tests/data/cassie-knee.yaml",
    "tests/data/legs_planar/spherical-3rrr.yaml",
}
# Plans the compiled verdict does not cover yet (the numpy batch path runs them).
NOT_COVERED: dict[str, str] = {}
_NEAR = 1e-9  # a margin this close to its threshold may decide either way (rounding)


@contextlib.contextmanager
def _compiled() -> Iterator[None]:
    """``GCASING_ENGINE=compiled`` while an evaluator is made (the default, unless the
    environment running the tests asks for numpy)."""
    before = os.environ.get("GCASING_ENGINE")
    os.environ["GCASING_ENGINE"] = "compiled"
    try:
        yield
    finally:
        if before is None:
            del os.environ["GCASING_ENGINE"]
        else:
            os.environ["GCASING_ENGINE"] = before


@cache
def _evaluator(path: str) -> BatchEvaluator:
    with _compiled():
        return BatchEvaluator(load(path))


def _poses(evaluator: BatchEvaluator, specs: list[str]) -> tuple[Any, Any]:
    """The closed poses (q, pose) of a grid, then of random poses near them."""
    grid = grid_from_ranges(specs, evaluator.robot)
    size = math.prod(grid.shape[1:])

    def task_of(i: int) -> dict[str, Any]:
        return grid.task_values(np.arange(i * size, (i + 1) * size))

    slabs = list(evaluator._solve_slabs(grid.shape, task_of))
    q = np.concatenate([s["q"][s["ok"]] for s in slabs])
    pose = np.concatenate([s["pose"][s["ok"]] for s in slabs])
    rng = np.random.default_rng(7)
    task = {
        name: pose[:, ["x", "y", "z", "rx", "ry", "rz"].index(name)]
        + rng.normal(scale=0.01, size=len(pose))
        for name in evaluator.robot.task
    }
    near = evaluator.batch.solve(q, pose, task, tol=1e-9)
    ok = near.ok.astype(bool)
    return np.concatenate([q, near.q[ok]]), np.concatenate([pose, near.pose[ok]])


def _both(evaluator: BatchEvaluator, q: Any, pose: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    coded = evaluator.coded
    assert coded is not None
    try:
        evaluator.coded = None
        reference = evaluator._verdicts(q, pose)
    finally:
        evaluator.coded = coded
    return reference, evaluator._verdicts(q, pose)


def _margins(evaluator: BatchEvaluator, columns: dict[str, Any]) -> Any:
    """Where a margin the batch tests is within ``_NEAR`` of its threshold."""
    ratio = columns["sigma_ratio"]
    near = np.abs(ratio - 1e-3) <= _NEAR
    if evaluator.plan is not None and evaluator.plan.klass == "I":
        units = np.minimum(np.abs(columns["actuation"]), np.abs(columns["constraint"]))
        near |= np.abs(units - 1e-4) <= _NEAR
    return near


def test_coverage_is_the_listed_robots() -> None:
    """The covered list cannot shrink silently: each listed robot runs compiled, each
    other bundled robot says why not."""
    for path in COVERED:
        evaluator = _evaluator(path)
        assert evaluator.plan is not None and uncovered(evaluator.plan) is None, path
        assert evaluator.coded is not None, path
    for path, reason in NOT_COVERED.items():
        evaluator = _evaluator(path)
        assert evaluator.plan is not None
        assert uncovered(evaluator.plan) == reason
        assert evaluator.coded is None
    # What it does not cover is said (and such a plan keeps the numpy path).
    plan = _evaluator("robots/3-upu.yaml").plan
    assert plan is not None
    assert uncovered(dataclasses.replace(plan, klass="IV")) == "class IV"
    leg = dataclasses.replace(plan.legs[0], subsets=[None])
    assert uncovered(dataclasses.replace(plan, legs=[leg])) == "a chain without a structure subset"


@pytest.mark.parametrize("path", sorted(COVERED))
def test_compiled_columns_are_numpys(path: str) -> None:
    evaluator = _evaluator(path)
    q, pose = _poses(evaluator, COVERED[path])
    reference, ours = _both(evaluator, q, pose)
    assert set(reference) == set(ours)
    regular = reference["regular"]
    # Some poses are near-singular (the batch leaves them to the per-pose path), most not.
    assert np.count_nonzero(~regular) < len(q) // 4
    assert (np.count_nonzero(reference["sigma_ratio"] < 1e-3) > 0) == (path in NEAR_SINGULAR)
    doubt = _margins(evaluator, reference)
    assert np.count_nonzero(doubt) <= max(1, len(q) // 1000)
    differ = reference["regular"] != ours["regular"]
    assert not np.any(differ & ~doubt), np.flatnonzero(differ & ~doubt)[:5]
    both = reference["regular"] & ours["regular"]
    for name in reference:
        if name == "regular":
            continue
        a, b = np.asarray(reference[name], dtype=float), np.asarray(ours[name], dtype=float)
        assert a.shape == b.shape, name
        if name == "aspect":
            assert np.array_equal(a, b), name
            continue
        if name == "constraints" and _chosen_by_lapack(evaluator):
            for _, rows in evaluator.plan.groups:  # each oriented as a whole
                _assert_same_spans(
                    a[both][:, rows], b[both][:, rows], evaluator.robot.length_scale
                )
            continue
        assert np.array_equal(np.isnan(a), np.isnan(b)), name  # det: NaN unless 6 × 6
        a, b = np.nan_to_num(a), np.nan_to_num(b)
        # The dimensionless values (|det|, σ-ratio, unit conditions, unit lines ≤ 1).
        gap = np.abs(a - b)[both]
        assert np.all(gap <= 1e-12 * np.maximum(1.0, np.abs(a[both]))), (name, gap.max())
        # Where the batch leaves a pose to the per-pose path, the numbers still agree
        # (a near-singular matrix's det and σ to rounding of its entries).
        left = ~both
        assert np.allclose(a[left], b[left], rtol=1e-8, atol=1e-10), name


def _chosen_by_lapack(evaluator: BatchEvaluator) -> bool:
    """Whether some constraint rows are one basis among many of a space that an SVD's
    null space gives: a leg's couples where it has two or more (any orthonormal basis
    of its couple space; LAPACK's choice, which numpy's and numba's builds may make
    differently), and a principal basis made of such rows."""
    plan = evaluator.plan
    assert plan is not None
    return plan.principal is not None or any(sum(leg.ranks.couples) >= 2 for leg in plan.legs)


def _assert_same_spans(a: Any, b: Any, scale: float) -> None:
    """Two stacks of constraint rows (N, k, 6) are the same up to an orthogonal change of
    rows of determinant +1 (another basis of a couple space, the last row turned to keep
    the orientation): equal Gram projectors AᵀA in (s, m / L) and det(A Bᵀ) > 0. Where
    an SVD chose the rows (:func:`_chosen_by_lapack`) that is all that is defined."""
    a, b = a.copy(), b.copy()
    a[..., 3:] /= scale
    b[..., 3:] /= scale
    projector = np.swapaxes(a, 1, 2) @ a
    assert np.allclose(projector, np.swapaxes(b, 1, 2) @ b, rtol=0, atol=1e-12)
    assert np.all(np.linalg.det(a @ np.swapaxes(b, 1, 2)) > 0.5)


def test_a_stack_of_one_is_the_pose_in_a_stack_of_n() -> None:
    evaluator = _evaluator("robots/3-upu.yaml")
    q, pose = _poses(evaluator, ["x=-0.2:0.2:4", "y=-0.2:0.2:4", "z=0.2:0.5:4"])
    whole = evaluator._verdicts(q, pose)
    for i in (0, 17, len(q) - 1):
        one = evaluator._verdicts(q[i : i + 1], pose[i : i + 1])
        for name, column in whole.items():
            assert np.array_equal(one[name][0], column[i], equal_nan=True), name


def _kernel_inputs(evaluator: BatchEvaluator, q: Any, pose: Any) -> tuple[Any, ...]:
    screws = np.concatenate(evaluator.batch.screws(q, pose), axis=1)
    return (
        screws,
        pose[:, :3].copy(),
        leg_pivots(evaluator.robot, pose),
        pose_twists(pose, pose[:, :3]),
    )


@pytest.mark.parametrize("path", sorted(COVERED))
def test_plain_kernels_fit_their_workspace(path: str) -> None:
    """On every covered robot, the kernels run as plain Python (numpy arrays: a row read
    or written past the workspace ``pose_kernel.work_rows`` sizes raises, and a row read
    before it is written is NaN) give the compiled driver's columns, on a few poses of
    its grid."""
    evaluator = _evaluator(path)
    coded = evaluator.coded
    assert coded is not None
    q, pose = _poses(evaluator, COVERED[path])
    pick = np.linspace(0, len(q) - 1, 6).astype(int)
    inputs = _kernel_inputs(evaluator, q[pick], pose[pick])
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    ours, regular = compiled.verdicts(coded, *inputs, scale, tol)
    plain = np.zeros_like(ours)
    plain_regular = np.zeros(len(pick), dtype=bool)
    compiled._drive(
        *inputs, coded.tables, coded.extra, scale, tol, coded.thresholds, coded.frame,
        plain, plain_regular,
    )  # fmt: skip
    assert np.array_equal(regular, plain_regular)
    assert np.allclose(ours, plain, rtol=0, atol=1e-13, equal_nan=True)


def test_thresholds_are_data() -> None:
    """A threshold moved in the data moves the verdict: the kernels read the plan's
    thresholds, not constants of their own (here the σ-ratio fallback)."""
    evaluator = _evaluator("robots/3-upu.yaml")
    coded = evaluator.coded
    assert coded is not None
    q, pose = _poses(evaluator, ["x=-0.1:0.1:3", "y=-0.1:0.1:3", "z=0.3:0.4:3"])
    inputs = _kernel_inputs(evaluator, q, pose)
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    out, regular = compiled.verdicts(coded, *inputs, scale, tol)
    assert np.all(regular)
    strict = coded.thresholds.copy()
    strict[kernels.FALLBACK_SIGMA] = float(np.median(out[:, 1]))
    moved = type(coded)(
        coded.tables, coded.extra, coded.constraints, coded.width, strict, coded.frame
    )
    _, fewer = compiled.verdicts(moved, *inputs, scale, tol)
    assert np.array_equal(fewer, out[:, 1] >= strict[kernels.FALLBACK_SIGMA])


def test_scan_rows_are_the_same_with_either_engine() -> None:
    """A whole scan (walk, per-pose fallbacks, rows) gives the same rows compiled."""
    evaluator = _evaluator("robots/3-upu.yaml")
    grid = grid_from_ranges(["x=-0.2:0.2:3", "y=-0.2:0.2:3", "z=-0.1:0.5:13"], evaluator.robot)
    ours = evaluator.evaluate_grid(grid)
    assert evaluator.coded is not None and evaluator.coded_closure is not None
    numpy = BatchEvaluator(evaluator.robot, engine="numpy")
    reference = numpy.evaluate_grid(grid)
    assert numpy.coded is None and numpy.coded_closure is None
    _assert_same_rows(ours, reference)
    assert len({r.kind for r in ours}) > 1  # the grid reaches singular poses


def _assert_same_rows(ours: list[Any], reference: list[Any]) -> None:
    """Two scans' rows: the same words, the same numbers to 1e-12."""

    def words(rows: list[Any]) -> list[Any]:
        return [(r.status, r.kind, r.klass, r.assembly_mode, r.case) for r in rows]

    def numbers(rows: list[Any]) -> Any:
        return np.array(
            [
                [
                    np.nan if r.det is None else r.det,
                    np.nan if r.sigma_ratio is None else r.sigma_ratio,
                ]
                + [v for pair in r.condition_values.values() for v in pair]
                for r in rows
            ]
        )

    assert words(ours) == words(reference)
    assert np.allclose(numbers(ours), numbers(reference), rtol=0, atol=1e-12, equal_nan=True)


def test_auto_runs_numpy_below_the_threshold_and_compiled_from_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``engine="auto"`` (the default) runs numpy for a grid below ``AUTO_POSES`` poses
    and the compiled closure and verdict from it (a pool's workers too), the same rows."""
    from gcasing.engine import scan

    robot = load("robots/3-upu.yaml")
    grid = grid_from_ranges(["x=-0.2:0.2:3", "y=-0.2:0.2:3", "z=0.1:0.5:5"], robot)
    evaluator = BatchEvaluator(robot, engine="auto")
    below = evaluator.evaluate_grid(grid)
    assert evaluator.coded is None and evaluator.coded_closure is None
    monkeypatch.setattr(scan, "AUTO_POSES", grid.size)
    at = evaluator.evaluate_grid(grid)
    assert evaluator.coded is not None and evaluator.coded_closure is not None
    _assert_same_rows(at, below)
    monkeypatch.setattr(scan, "AUTO_POSES", grid.size + 1)
    evaluator.evaluate_grid(grid)
    assert evaluator.coded is None


def test_import_loads_no_compiler() -> None:
    """``import gcasing`` and the compiled module's import load no numba: only a scan's
    first compiled verdict does."""
    code = (
        "import sys, gcasing, gcasing.engine.scan, gcasing.engine.compiled;"
        "print('numba' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"


def test_meta_layout_is_the_kernels() -> None:
    """The plan's tables have the widths the kernel reads."""
    coded = _evaluator("robots/3-upu.yaml").coded
    assert coded is not None
    legs, chains, acts, pool, meta, _, _ = coded.tables
    assert legs.shape[1] == 9 and chains.shape[1] == 10 and acts.shape[1] == 2
    assert meta.shape == (pose_kernel.META,)
    assert meta[pose_kernel.M_CLASS] == 1 and meta[pose_kernel.M_REFERENCE] == 1
    assert coded.width == pose_kernel.O_LINES + 6 * 3 and pool.dtype == np.int64


def test_a_pool_of_workers_after_the_compiled_verdict_ran() -> None:
    """``workers`` processes forked after this process ran the compiled verdict's
    threads (numba's work queue is fork-safe; GNU OpenMP would abort) give the rows of
    one worker: a robot whose verdict is compiled and whose closure is numpy's (the
    3-UPU of tests/data/upu-yaml.yaml: its legs are solved numerically) keeps the pool."""
    with _compiled():
        evaluator = BatchEvaluator(load("tests/data/upu-yaml.yaml"))
    assert evaluator.coded is not None and evaluator.coded_closure is None
    home = evaluator.home.assembly
    assert home is not None
    evaluator._verdicts(np.repeat(home.q[None], 4, 0), np.repeat(home.pose[None], 4, 0))
    grid = grid_from_ranges(["z=0.3:0.4:6", "x=-0.05:0.05:60", "y=-0.05:0.05:60"], evaluator.robot)
    # A pool starts (workers.PARALLEL_POSES) and takes slabs (2 * scan._PARALLEL_BATCH).
    assert grid.size >= 20000 and grid.size // 6 >= 1024
    one = [block.det for block in evaluator.blocks(grid, workers=1)]
    two = [block.det for block in evaluator.blocks(grid, workers=2)]
    assert all(np.array_equal(a, b) for a, b in zip(one, two, strict=True))


def test_a_cold_compile_is_announced(tmp_path: Any, capsys: pytest.CaptureFixture[str]) -> None:
    """Before compiling with no cache for these kernels, one line on stderr says why the
    first scan pauses and where the cache goes; with a cache there, nothing."""
    empty = tmp_path / "cold"
    compiled._announce(empty)
    said = capsys.readouterr().err
    assert said.startswith("gcasing: compiling the scan engine once") and str(empty) in said
    assert said.count("\n") == 1
    empty.mkdir()
    (empty / "index.nbi").write_bytes(b"")
    compiled._announce(empty)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "command",
    [
        ["scan", "robots/3-upu.yaml", "--range", "z=0.3:0.4:3", "--no-progress"],
        ["sweep", "docs/examples/3-upu-sweep.yaml", "--root", "."],
    ],
)
def test_an_unknown_engine_is_one_line_and_exit_2(
    command: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """An unknown ``GCASING_ENGINE`` (its text escaped) is bad input before any work:
    exit 2 and one line naming it, for a scan and for a sweep (not an invalid row per
    design); set but empty, it is unset (the default engine)."""
    from typer.testing import CliRunner

    from gcasing.cli import app

    monkeypatch.setenv("GCASING_ENGINE", "fast\x1b[31m")
    result = CliRunner().invoke(app, command)
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        "gcasing: GCASING_ENGINE: unknown engine 'fast\\x1b[31m' "
        "(expected auto, compiled or numpy)\n"
    )
    assert result.stdout == ""
    monkeypatch.setenv("GCASING_ENGINE", "")
    ran = CliRunner().invoke(app, command)
    assert ran.exit_code in (0, 1) and "engine" not in ran.stderr  # the sweep's 1: failing designs
