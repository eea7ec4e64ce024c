"""The fused pass (gcasing.engine.fused, issue #25 item 2) against what it fuses: the
compiled closure then the compiled verdict (bit for bit: the same kernels), numpy's
closure and verdict (``BatchEvaluator._solve_part`` with numpy's engine, to rounding),
the walk's checks in numpy (``ClosedForm.follows``, ``Walker._signs``), and whole scans
walked as a comb through singular poses, on one thread and with the slab thread."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from gcasing.engine import fused_kernel
from gcasing.engine.closure import closure_inputs
from gcasing.engine.coded import verdict_columns
from gcasing.engine.fused import fused_slab
from gcasing.engine.scan import _TIGHT, BatchEvaluator
from gcasing.engine.walk import Walker
from gcasing.io.poses import grid_from_ranges, serpentine
from gcasing.model.loader import load
from gcasing.model.robot import POSE_COORDINATES
from tests.test_closure import CLOSED, _closed_poses
from tests.test_engine import _assert_same_rows, _chosen_by_lapack, _evaluator


def _slab(path: str) -> tuple[BatchEvaluator, Any, Any, Any]:
    """A covered robot's evaluator, the poses and starts of ``_closed_poses`` (through
    unreachable and singular poses) and a walk through them (the grid's serpentine, then
    the singular poses)."""
    evaluator = _evaluator(path)
    pose, start = _closed_poses(path)
    grid = grid_from_ranges(CLOSED[path][0], evaluator.robot)
    walk = np.r_[serpentine(grid.shape), np.arange(grid.size, len(pose))]
    return evaluator, pose, start, walk


@pytest.mark.parametrize("path", sorted(CLOSED))
def test_the_fused_pass_is_the_closure_then_the_verdict(path: str) -> None:
    """The fused columns are the compiled closure's and the compiled verdict's from its
    outputs, bit for bit (zeros where a pose did not close), ``follows`` is
    ``ClosedForm.follows`` of the closure's solutions, and the steps are ``Walker._signs``
    of each pose against its neighbour along the walk (and along it reversed)."""
    evaluator, pose, start, walk = _slab(path)
    coded = evaluator.coded_closure
    assert coded is not None and evaluator.coded is not None
    ours = fused_slab(evaluator, coded, start, pose, {}, _TIGHT, walk, 2)
    closed = closure_inputs(coded, pose, start, 1e-9, every=False)
    ok = closed.ok
    assert 0 < np.count_nonzero(ok) < len(ok)
    # Where the task leaves coordinates free, the poses the closure left are numpy's
    # Newton solve's (fused._newton_rest): tests/test_fused's comparison with numpy.
    rows = ok if coded.ints[8].size else np.ones(len(ok), dtype=bool)
    for name in ("q", "pose", "ok"):
        ours_rows, theirs = ours[name][rows], getattr(closed, name)[rows]
        assert np.array_equal(ours_rows, theirs, equal_nan=True), name
    verdict = verdict_columns(
        evaluator, closed.screws[ok], closed.origin[ok], closed.pivots[ok], closed.twists[ok],
        np.ones(np.count_nonzero(ok), dtype=bool),
    )  # fmt: skip
    verdict["regular"] &= closed.residual[ok] <= _TIGHT * evaluator.robot.length_scale
    for name, column in verdict.items():
        assert np.array_equal(ours[name][ok], column, equal_nan=True), name
        assert not np.any(ours[name][~ours["ok"]]), name
    legs = evaluator.kinematics.legs
    assert legs is not None
    kept = [(np.moveaxis(v[ok], 0, 1), r[ok].T) for v, r in closed.solutions]
    follows = legs.follows(closed.pose[ok], closed.q[ok], start[ok], kept)
    assert np.array_equal(ours["follows"][ok], follows)
    walker = Walker(evaluator)
    if walker.n_c == 0:
        return
    if "steps.forward" not in ours:  # poses closed by numpy's Newton: the walk's own steps
        assert coded.ints[8].size and np.any(ours["ok"] & ~ok)
        return
    a, b = walk[1:], walk[:-1]
    both = ours["regular"][a] & ours["regular"][b]
    assert np.count_nonzero(both) >= 10
    lines, origin = ours["constraints"], ours["pose"][:, :3]
    with np.errstate(invalid="ignore", divide="ignore"):  # as Walker._run (NaN lines)
        forward = walker._signs(lines[a], origin[a], lines[b], origin[b])
        backward = walker._signs(lines[b], origin[b], lines[a], origin[a])
    assert np.array_equal(ours["steps.forward"][a][both], forward[both])
    assert np.array_equal(ours["steps.backward"][b][both], backward[both])
    assert np.all(ours["steps.forward"][walk[0]] == 1.0)


@pytest.mark.parametrize("path", sorted(CLOSED))
def test_the_fused_pass_is_numpys_closure_and_verdict(path: str) -> None:
    """The fused columns are numpy's engine's (``BatchEvaluator._solve_part``: the batch's
    closure, then its verdicts), to rounding, from the home pose: the same ``ok`` and
    ``regular`` (but within rounding of a margin), q, pose and verdict columns."""
    evaluator = _evaluator(path)
    numpy = BatchEvaluator(evaluator.robot, engine="numpy")
    grid = grid_from_ranges(CLOSED[path][0], evaluator.robot)
    task = grid.task_values(np.arange(grid.size))
    home = evaluator.home.assembly
    assert home is not None and evaluator.coded_closure is not None
    n = grid.size
    q0, p0 = np.tile(home.q, (n, 1)), np.tile(home.pose, (n, 1))
    q, pose, ok, values = numpy._solve_part(q0, p0, task)
    ours = fused_slab(evaluator, evaluator.coded_closure, q0, p0, task, _TIGHT, None)
    assert "steps.forward" not in ours and "walk" not in ours
    assert np.array_equal(ours["ok"], ok) and np.count_nonzero(ok) > 0
    assert np.allclose(ours["q"], q, rtol=0, atol=1e-12)
    ok = ok.astype(bool)
    if evaluator.coded_closure.ints[8].size:  # free coordinates solved: to rounding
        assert np.allclose(ours["pose"][ok], pose[ok], rtol=0, atol=1e-12)
        assert np.allclose(ours["pose"], pose, rtol=0, atol=1e-9, equal_nan=True)
    else:
        assert np.array_equal(ours["pose"], pose)
    differ = ours["regular"][ok] != values["regular"]
    assert np.count_nonzero(differ) <= max(1, n // 1000)  # a margin within rounding
    same = values["regular"] & ~differ
    for name, column in values.items():
        if name.startswith("solutions") or name == "regular":
            continue
        if name == "constraints" and _chosen_by_lapack(evaluator):
            continue  # one basis among many (tests/test_engine.py compares the spans)
        theirs, mine = np.nan_to_num(column[same]), np.nan_to_num(ours[name][ok][same])
        gap = np.abs(theirs - mine)
        assert np.all(gap <= 1e-10 * np.maximum(1.0, np.abs(theirs))), name


def test_the_plain_pass_is_the_compiled_one() -> None:
    """The plain-Python kernels (the readable reference) give the compiled pass's columns
    bit for bit, on one thread and on two."""
    evaluator, pose, start, walk = _slab("robots/3-upu.yaml")
    pick = np.r_[0:40, len(pose) - 7 : len(pose)]  # some grid poses and the singular ones
    pose, start = pose[pick], start[pick]
    walk = np.arange(len(pick))[::-1]
    coded = evaluator.coded_closure
    assert coded is not None
    plain = fused_slab(evaluator, coded, start, pose, {}, _TIGHT, walk, plain=True)
    for threads in (1, 2):
        ours = fused_slab(evaluator, coded, start, pose, {}, _TIGHT, walk, threads)
        assert set(ours) == set(plain)
        for name, column in plain.items():
            assert np.array_equal(ours[name], column, equal_nan=True), name


@pytest.mark.parametrize("path", ["robots/3-upu.yaml", "robots/orthoglide.yaml"])
def test_follows_pose_is_closed_forms_follows(path: str) -> None:
    """``follows_pose`` is ``ClosedForm.follows`` at configurations off the solution: a leg's
    angles moved by whole turns (the same), by 1e-10 (within its 1e-9) and by 1e-6 (not,
    but in a column of no weight), a NaN, at poses that closed and poses that did not."""
    evaluator, pose, start, _ = _slab(path)
    coded = evaluator.coded_closure
    legs = evaluator.kinematics.legs
    assert coded is not None and legs is not None
    closed = closure_inputs(coded, pose, start, 1e-9, every=False, plain=True)
    rng = np.random.default_rng(5)
    n = len(pose)
    q = closed.q.copy()
    moved = rng.integers(0, 5, size=n)
    step = np.array([2 * np.pi * 3, 1e-10, 1e-6, np.nan, 0.0])[moved]
    column = rng.integers(0, q.shape[1], size=n)
    q[np.arange(n), column] += step
    kept = [(np.moveaxis(v, 0, 1), r.T) for v, r in closed.solutions]
    theirs = legs.follows(closed.pose, q, start, kept)
    flat = np.concatenate([v.reshape(n, -1) for v, _ in closed.solutions], axis=1)
    flags = np.concatenate([r for _, r in closed.solutions], axis=1).astype(float)
    ints, floats = coded.ints, coded.floats
    ours = [
        fused_kernel.follows_pose(q[i], ints[4], ints[5], floats[4], flat[i], flags[i])
        for i in range(n)
    ]
    assert np.array_equal(ours, theirs)
    # Both answers occur: a move by 1e-6 leaves the solution (where the column counts).
    assert np.count_nonzero(theirs) > 0 and np.count_nonzero(~theirs & (step == 1e-6)) > 0


def test_a_comb_of_slabs_gives_numpys_rows_on_one_thread_and_two() -> None:
    """A grid walked as a comb of slabs (serpentine slabs, every other one backwards)
    through singular poses: the fused pass's rows, with its steps oriented along each
    slab's walk, are numpy's engine's, on one thread and with the slab thread beside."""
    robot = load("robots/3-upu.yaml")
    grid = grid_from_ranges(["x=-0.3:0.3:5", "y=-0.3:0.3:16", "z=-0.1:0.6:16"], robot)
    assert math.prod(grid.shape[1:]) >= 256  # slabs of the comb (scan._SLAB_BATCH)
    compiled = BatchEvaluator(robot, engine="compiled")
    assert compiled.coded_closure is not None
    one = compiled.evaluate_grid(grid, workers=1)
    assert compiled.fallbacks > 0  # the walk leaves the batch and comes back
    two = compiled.evaluate_grid(grid, workers=2)
    reference = BatchEvaluator(robot, engine="numpy").evaluate_grid(grid)
    _assert_same_rows(one, reference)
    _assert_same_rows(two, reference)
    assert len({r.kind for r in one}) > 1
    # The constraint lines turn along the walk: the steps are not all +1.
    evaluator = _evaluator("robots/3-upu.yaml")
    inner = grid.shape[1:]
    task = grid.task_values(np.arange(math.prod(inner)))
    home = evaluator.home.assembly
    assert home is not None and evaluator.coded_closure is not None
    q0, p0 = np.tile(home.q, (len(task["x"]), 1)), np.tile(home.pose, (len(task["x"]), 1))
    slab = fused_slab(evaluator, evaluator.coded_closure, q0, p0, task, _TIGHT, serpentine(inner))
    assert np.any(slab["steps.forward"][slab["regular"]] < 0)


def test_threads_start_no_process(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the compiled closure, ``workers`` are threads of this process: no process pool
    is started (numpy's engine keeps its pool: tests/test_scan.py)."""
    import multiprocessing

    def refuse(*_: Any) -> Any:
        raise AssertionError("a process pool was started")

    monkeypatch.setattr(multiprocessing, "get_context", refuse)
    evaluator = _evaluator("robots/3-upu.yaml")
    grid = grid_from_ranges(["x=-0.1:0.1:4", "y=-0.1:0.1:80", "z=0.3:0.4:70"], evaluator.robot)
    assert grid.size >= 20000  # workers.PARALLEL_POSES: a pool would start
    one = [block.det for block in evaluator.blocks(grid, workers=1)]
    two = [block.det for block in evaluator.blocks(grid, workers=2)]
    assert all(np.array_equal(a, b) for a, b in zip(one, two, strict=True))


def test_poses_the_small_solve_leaves_are_numpys_newton() -> None:
    """Where the compiled small solve of the free coordinates leaves poses (here every
    one: its steps made zero, ``units``), the fused pass solves them as
    ``BatchKinematics.solve`` retries them, by Newton (``fused._newton_rest``): numpy's
    engine's q, pose, ok and verdict columns, ``follows`` as ``ClosedForm.follows``, and
    no steps (the walk computes its own)."""
    evaluator = _evaluator("robots/3-rps.yaml")
    coded = evaluator.coded_closure
    legs = evaluator.kinematics.legs
    assert coded is not None and legs is not None and legs.free
    units = coded.floats[9]
    stalled = dataclasses.replace(coded, floats=(*coded.floats[:9], np.zeros_like(units)))
    grid = grid_from_ranges(["z=0.3:0.5:4", "rx=-0.4:0.4:4", "ry=-0.4:0.4:4"], evaluator.robot)
    task = grid.task_values(np.arange(grid.size))
    home = evaluator.home.assembly
    assert home is not None
    q0, p0 = np.tile(home.q, (grid.size, 1)), np.tile(home.pose, (grid.size, 1))
    given = p0.copy()
    for name, values in task.items():
        given[:, POSE_COORDINATES.index(name)] = values
    left = ~closure_inputs(stalled, given, q0, 1e-9).ok
    assert np.all(left)  # (the home pose, not on this grid, would keep its start)
    ours = fused_slab(evaluator, stalled, q0, p0, task, _TIGHT, np.arange(grid.size))
    numpy = BatchEvaluator(evaluator.robot, engine="numpy")
    q, pose, ok, values = numpy._solve_part(q0, p0, task)
    assert np.all(ok) and np.array_equal(ours["ok"], ok)
    assert np.allclose(ours["q"], q, rtol=0, atol=1e-12)
    assert np.allclose(ours["pose"], pose, rtol=0, atol=1e-12)
    assert "steps.forward" not in ours and "steps.backward" not in ours
    assert np.array_equal(ours["follows"], legs.follows(pose, q, q0))
    assert np.array_equal(ours["regular"], values["regular"])
    for name, column in values.items():
        if name == "regular" or (name == "constraints" and _chosen_by_lapack(evaluator)):
            continue
        gap = np.abs(np.nan_to_num(column) - np.nan_to_num(ours[name]))
        assert np.all(gap <= 1e-10 * np.maximum(1.0, np.abs(np.nan_to_num(column)))), name
