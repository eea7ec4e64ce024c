"""The compiled closure (gcasing.engine.closure, issue #25 item 2) against the numpy
reference: the tree kernels equal ``Tree.placements``/``residual``/``screws`` at random
configurations of every covered robot, the closed forms equal ``BatchKinematics.solve``
on grids that reach unreachable and singular poses (q, ok, residual, screws, pivots,
pose twists and each leg's solutions), and the compiled driver is the plain kernels."""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import pytest

from gcasing.engine import leg_kernels as lk
from gcasing.engine import tree_kernels as tk
from gcasing.engine.closure import closure_inputs, code_closure
from gcasing.engine.scan import BatchEvaluator
from gcasing.engine.tree_plan import (
    _condition_tables,
    _tree_tables,
    coded_closure,
    uncovered_closure,
)
from gcasing.errors import GcasingError
from gcasing.io.poses import grid_from_ranges
from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.batch import BatchKinematics
from gcasing.kinematics.rotations import log3
from gcasing.model.loader import load
from gcasing.model.robot import (
    POSE_COORDINATES,
    pose_twists,
    rotation_from_pose,
    rotations_about,
)
from gcasing.verdict.leg_systems import leg_pivots
from tests.test_engine import COVERED, _evaluator


def _turned(degrees: float, radius: float) -> Any:
    """``radius (cos, sin)`` of an angle in degrees: a Gough-Stewart joint's (x, y)."""
    return radius * np.array([np.cos(np.radians(degrees)), np.sin(np.radians(degrees))])


# Poses whose free coordinates numpy's small solve does not settle (3-RPS and 3-PRS),
# and poses not a number (in a task or a free coordinate).
_UNSETTLED = [
    [0.5914, 0.488, -0.2607, 0.0454, -3.1298, 1.9056],
    [0.1462, -0.3253, 0.0776, -0.5414, -0.1542, -1.528],
    [0.7689, -0.0092, -0.0762, 0.297, 2.3223, -1.2505],
    [0.4196, 0.0312, -0.4666, -0.0011, 3.1489, -1.0019],
    [0, 0, np.nan, 0, 0, 0],
    [np.nan, 0, 0.4, 0, 0, 0],
    [0, 0, 0.4, 0, 0, np.nan],
]
# Robots the compiled closure covers → grids through unreachable and singular poses, and
# poses on a leg's singular set (a slider's double root, a leg of zero length).
CLOSED: dict[str, tuple[list[str], list[list[float]]]] = {
    # The 3-UPU: its leg 1 of zero length at p = (0.15, 0, 0) (unreachable), along its
    # first U axis at p = (0.15, 0.1, 0) (the U's serial singularity).
    "robots/3-upu.yaml": (
        ["x=-0.3:0.3:9", "y=-0.3:0.3:9", "z=-0.1:0.6:15"],
        [
            [0.15, 0, 0],
            [0.15, 0, 1e-12],
            [0.15, 0.1, 0],
            [0.15, 0.1, 1e-9],
            [0.15, 0.1, -1e-9],
            [np.nan, 0, 0.35],  # not a number: no leg reaches
            [0, np.nan, np.nan],
        ],
    ),
    # The Gough-Stewart: its architecture singularity at rz = ±π/2, leg 1 of zero length
    # (its base and platform joints at one point: the platform level at z = 0).
    "robots/gough-stewart.yaml": (
        ["x=-0.6:0.6:5", "z=0.0:1.0:6", "rx=-1.2:1.2:5", "rz=-1.6:1.6:5"],
        [
            [0, 0, 0.5, 0, 0, np.pi / 2],
            [0, 0, 0.5, 0, 0, -np.pi / 2],
            [*(_turned(-15, 0.5) - _turned(-45, 0.3)), 0.0],
            [*(_turned(-15, 0.5) - _turned(-45, 0.3)), 1e-13],
        ],
    ),
    # Delta-linear: leg 1's rods horizontal at x = R - r - L = -0.1 (the slider's double
    # root), beyond reach just past it.
    "robots/delta-linear.yaml": (
        ["x=-0.3:0.3:9", "y=-0.3:0.3:9", "z=-0.3:0.3:5"],
        [
            [-0.1, 0, 0],
            [-0.1 + 1e-9, 0, 0],
            [-0.1 - 1e-9, 0, 0],
            [-0.1 - 1e-15, 0, 0.1],
            [0, 0, np.nan],
        ],
    ),
    # Orthoglide: leg x's link normal to its actuator at |(y, z)| = L (a double root).
    "robots/orthoglide.yaml": (
        ["x=-0.35:0.35:9", "y=-0.35:0.35:9", "z=-0.35:0.35:9"],
        [[0, 0.31, 0], [0, 0.31 - 1e-10, 0], [0, 0.31 + 1e-10, 0], [0.1, 0, 0.31]],
    ),
    # Solo-12 standing (legs on the platform, the body): feet beyond reach above z ≈ 0.33.
    "robots/solo12-stance.yaml": (
        ["x=-0.1:0.1:5", "z=0.1:0.4:13", "ry=-0.6:0.6:5", "rz=-0.3:0.3:3"],
        [[0, 0, 0.6], [0, 0, np.nan]],
    ),
    # The planar 3-RPR reaches every pose of its plane (its sliders through their pivots).
    "tests/data/legs_planar/3-rpr.yaml": (
        ["x=-1:1.5:9", "y=-1:1.4:9", "rz=-1.4:1.8:9"],
        [[np.nan, 0.22]],
    ),
    "tests/data/legs_planar/spherical-3rrr.yaml": (
        ["rx=-1.5:1.5:9", "ry=-1.5:1.5:9", "rz=-1.2:1.8:9"],
        [[0.05, -0.02, 0.3, np.nan]],
    ),
    "tests/data/legs_planar/3-rrr.yaml": (
        ["x=-0.3:0.9:9", "y=-0.4:0.8:9", "rz=-1.2:1.0:9"],
        [[np.nan, 0.2]],
    ),
    # The McGill SMG (Schönflies motion), through poses beyond reach.
    "robots/mcgill-smg.yaml": (
        ["x=-0.5:0.5:7", "y=-0.3:0.9:7", "z=-0.4:0.5:7", "rz=-0.8:0.8:5"],
        [[np.nan, 0.3, 0.1]],
    ),
    # Free x, y, rz (the small solve, from the pose's): flipped platforms, poses where
    # the small solve does not settle (its Jacobian ill-conditioned on the way) and
    # legs beyond reach (3-PRS), NaN.
    "robots/3-rps.yaml": (["z=-0.2:0.8:6", "rx=-3:3:9", "ry=-3:3:9"], _UNSETTLED),
    "robots/3-prs.yaml": (["z=-0.2:0.6:5", "rx=-3:3:9", "ry=-3:3:9"], _UNSETTLED),
}
NOT_CLOSED = {
    "robots/verne.yaml": "pose coordinates the task leaves free (rx, ry, rz): the conditions "
    "of leg legI (slider_rods) not compiled",
    "tests/data/cassie-ankle.yaml": "a leg without a closed form (the numeric closure)",
    "tests/data/legs_planar/five-bar.yaml": "leg leg1: closed form rr_planar_leg not compiled",
}


@cache
def _kinematics(path: str) -> Kinematics:
    return Kinematics(load(path))


def _random_q(kin: Kinematics, rng: Any, n: int) -> Any:
    q = rng.normal(scale=2.0, size=(n, kin.nq))
    for block in kin.tree.sphere_q:
        q[:, block] /= np.linalg.norm(q[:, block], axis=1, keepdims=True)
    return q


@pytest.mark.parametrize("path", sorted(COVERED))
def test_tree_kernels_are_the_trees(path: str) -> None:
    """Placements, closure residual rows and stacked screws of the tree kernels equal
    ``Tree``'s at random configurations and poses."""
    kin = _kinematics(path)
    tree = kin.tree
    (joints, tips, coordinates, screw_rows), (geometry, tip_geometry, coupling) = _tree_tables(
        tree
    )
    rng = np.random.default_rng(11)
    n = 12
    q = _random_q(kin, rng, n)
    pose = np.concatenate([rng.normal(size=(n, 3)), rng.uniform(-3, 3, size=(n, 3))], axis=1)
    rotations, origins = tree.placements(q)
    residual = tree.residual(q, pose)
    screws = np.concatenate(tree.screws(q, pose), axis=1)
    world, local = np.empty((tree.n, 3, 4)), np.empty((3, 4))
    platform, block, error = np.empty((3, 4)), np.empty((3, 4)), np.empty((3, 3))
    position, rotation = np.empty((len(tree.tips), 3)), np.empty((len(tree.tips), 3, 3))
    rows, velocity = np.empty(residual.shape[1]), np.empty((tree.nv, 6))
    out = np.empty((len(screw_rows), 6))
    assert out.shape == screws.shape[1:]
    for i in range(n):
        tk.placements(q[i], joints, geometry, local, world)
        assert np.allclose(world[:, :, :3], rotations[i], rtol=0, atol=1e-12)
        assert np.allclose(world[:, :, 3], origins[i], rtol=0, atol=1e-12)
        tk.pose_rotation(pose[i], platform)
        platform[:, 3] = pose[i, :3]
        tk.tip_frames(world, tips, tip_geometry, platform, position, rotation, block)
        tk.residual_rows(
            tips, tip_geometry, platform, position, rotation, tree.scale, block, error, rows
        )
        assert np.allclose(rows, residual[i], rtol=0, atol=1e-12)
        tk.joint_screws(
            world, joints, geometry, coordinates, coupling, screw_rows, position, platform,
            velocity, out,
        )  # fmt: skip
        assert np.allclose(out, screws[i], rtol=0, atol=1e-12)


def test_log3_at_every_angle() -> None:
    """The rotation vector kernel is ``log3`` at small angles, generic ones, near π and at π
    (where the axis comes from the symmetric part)."""
    rng = np.random.default_rng(5)
    axes = rng.normal(size=(400, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate(
        [rng.uniform(0, np.pi, 200), np.pi - 10.0 ** -rng.uniform(1, 12, 150), np.full(50, np.pi)]
    )
    angles[:10] = 10.0 ** -rng.uniform(6, 15, 10)
    R = rotations_about(axes, angles)
    expected = log3(R)
    assert np.count_nonzero(0.5 * (np.trace(R, axis1=1, axis2=2) - 1) < -0.9) > 150
    out = np.empty(3)
    for i in range(len(R)):
        tk.log3_into(R[i], out, 0)
        assert np.allclose(out, expected[i], rtol=0, atol=1e-12), i


# VERNE: its rods' conditions are compiled (free_kernels.RODS), its closure not covered
# (tree_plan.CONDITIONS); its grid, through poses beyond reach.
FREE_ONLY = {
    "robots/verne.yaml": (["x=-0.3:0.3:9", "y=-0.3:0.3:9", "z=-0.3:0.3:9"], [[0, 0, np.nan]])
}


def _closed_poses(path: str) -> tuple[Any, Any]:
    """The grid's poses and the singular ones, with starts: the reference configuration,
    its angles moved by whole turns and by noise (the wrap picks the nearest)."""
    kin = _kinematics(path)
    robot = kin.robot
    specs, singular = CLOSED[path] if path in CLOSED else FREE_ONLY[path]
    grid = grid_from_ranges(specs, robot)
    task = grid.task_values(np.arange(int(np.prod(grid.shape))))
    n = len(next(iter(task.values())))
    pose = np.tile(robot.reference, (n + len(singular), 1))
    for name, values in task.items():
        pose[:n, POSE_COORDINATES.index(name)] = values
    for i, point in enumerate(singular):
        pose[n + i, : len(point)] = point
    rng = np.random.default_rng(3)
    start = np.tile(kin.reference_q(), (len(pose), 1))
    start += rng.normal(scale=0.3, size=start.shape) + 2 * np.pi * rng.integers(-2, 3, start.shape)
    for block in kin.tree.sphere_q:  # quaternions: unit, as any start
        start[:, block] = kin.reference_q()[block]
    return pose, start


@pytest.mark.parametrize("path", sorted(CLOSED))
def test_closed_forms_are_the_batch_solve(path: str) -> None:
    """q, ok, residual, pose, screws, pivots, pose twists and each leg's solutions equal
    numpy's (``BatchKinematics.solve`` then ``.screws``, ``leg_pivots``, ``pose_twists``),
    on a grid reaching poses where legs do not reach and poses on legs' singular sets."""
    kin = _kinematics(path)
    assert uncovered_closure(kin) is None
    coded = coded_closure(kin)
    pose, start = _closed_poses(path)
    batch = BatchKinematics(kin)
    reference = _reference(batch, start, pose)
    ours = closure_inputs(coded, pose, start, 1e-9, plain=True)
    ok = reference.ok.astype(bool)
    assert 0 < np.count_nonzero(ok) < len(ok)  # some poses are beyond reach
    assert np.array_equal(ours.ok, ok)
    assert np.allclose(ours.q, reference.q, rtol=0, atol=1e-12)
    # Where coordinates are free, the poses solved agree to rounding (unsettled: iterates).
    free = kin.legs is not None and bool(kin.legs.free)
    if free:
        assert np.allclose(ours.pose[ok], reference.pose[ok], rtol=0, atol=1e-12)
        assert np.allclose(ours.pose, reference.pose, rtol=0, atol=1e-9, equal_nan=True)
    else:
        assert np.array_equal(ours.pose, reference.pose, equal_nan=True)
    rows = ok if free else np.ones(len(ok), dtype=bool)
    assert np.allclose(ours.residual[ok], reference.residual[ok], rtol=0, atol=1e-12)
    screws = np.concatenate(batch.screws(reference.q, reference.pose), axis=1)
    assert np.allclose(ours.screws[rows], screws[rows], rtol=0, atol=1e-12, equal_nan=True)
    assert np.array_equal(ours.origin, ours.pose[:, :3], equal_nan=True)
    pivots = leg_pivots(kin.robot, reference.pose)
    assert np.allclose(ours.pivots[rows], pivots[rows], rtol=0, atol=1e-12, equal_nan=True)
    twists = pose_twists(reference.pose, reference.pose[:, :3])
    assert np.allclose(ours.twists[rows], twists[rows], rtol=0, atol=1e-12, equal_nan=True)
    assert reference.solutions is not None
    legs_table, columns = coded.ints[4], coded.ints[5]
    pairs = zip(ours.solutions, reference.solutions, legs_table, strict=True)
    for (values, real), (block, flags), row in pairs:
        assert np.array_equal(real[rows], flags.T[rows])
        values, expected = values[rows], np.moveaxis(block, 0, 1)[rows]
        assert np.array_equal(np.isnan(values), np.isnan(expected))
        gap = np.nan_to_num(values) - np.nan_to_num(expected)
        # Angles mod 2π: at the cut, ±π, the sign of a zero picks either.
        angular = columns[row[lk.L_COLUMN_AT] : row[lk.L_COLUMN_AT] + row[lk.L_COLUMNS], 2] == 1
        gap[..., angular] = (gap[..., angular] + np.pi) % (2 * np.pi) - np.pi
        assert np.all(np.abs(gap) <= 1e-12)
    # The walk's check reads the solutions: the same verdict from ours.
    legs = kin.legs
    assert legs is not None
    kept = [(np.moveaxis(v[ok], 0, 1), r[ok].T) for v, r in ours.solutions]
    theirs = [(b[:, ok], f[:, ok]) for b, f in reference.solutions]
    follows = legs.follows(reference.pose[ok], reference.q[ok], start[ok], theirs)
    assert np.array_equal(legs.follows(ours.pose[ok], ours.q[ok], start[ok], kept), follows)


def _reference(batch: BatchKinematics, start: Any, pose: Any) -> Any:
    """numpy's closure of the poses, each leg's solutions with it: ``BatchKinematics.solve``
    where the task fixes the pose; where it leaves coordinates free, its closed forms'
    part (``_solve_closed``: the small solve, or a closing start kept), which the
    compiled closure is — the Newton solve of the poses it leaves is numpy's in a scan
    too (``fused._newton_rest``) — with the solutions at its poses (``ClosedForm.place``),
    and where it closes ``solve``'s answer is that."""
    legs = batch.kin.legs
    assert legs is not None
    full = batch.solve(start, pose, {}, tol=1e-9)
    if not legs.free:
        return full
    closed = batch._solve_closed(start, pose, 1e-9)
    solutions: list[Any] = []
    legs.place(closed.pose, start, solutions)
    ok = closed.ok
    assert np.array_equal(full.q[ok], closed.q[ok]) and np.all(full.ok[ok])
    return type(closed)(closed.q, closed.pose, closed.residual, ok, 0, None, solutions)


@pytest.mark.parametrize("path", ["robots/3-rps.yaml", "robots/3-prs.yaml", "robots/verne.yaml"])
def test_free_coordinates_are_the_small_solve(path: str) -> None:
    """The kernel of the free coordinates' small solve gives numpy's
    (``ClosedForm.free_coordinates``): the same ``settled``, the solved poses to 1e-12
    where settled (and where not: the same steps, to 1e-9), from the grid's poses and
    free coordinates started far off, unsettled and NaN ones."""
    from gcasing.engine import free_kernels as fk

    kin = _kinematics(path)
    legs = kin.legs
    assert legs is not None
    (conditions, free), (parameters, units) = _condition_tables(legs, kin.robot)
    pose, _ = _closed_poses(path)
    rng = np.random.default_rng(8)
    pose[: len(pose) // 2, legs.free] += rng.normal(scale=0.3, size=(len(pose) // 2, 3))
    pose = legs.task_pose(pose)
    expected, settled = legs.free_coordinates(pose)
    assert 0 < np.count_nonzero(~settled) < len(pose) - 20
    rotation0 = rotation_from_pose(kin.robot.reference)
    platform, relative, w = np.empty((3, 4)), np.empty((3, 3)), np.empty((fk.FREE_ROWS, 8))
    for n in range(len(pose)):
        ours = pose[n].copy()
        fk.place_platform(ours, rotation0, platform, relative)
        done = fk.free_coordinates(
            ours, platform, relative, kin.robot.reference, rotation0, conditions,
            parameters, free, units, w,
        )  # fmt: skip
        assert done == settled[n], n
        gap = 1e-12 if done else 1e-9
        assert np.allclose(ours, expected[n], rtol=0, atol=gap, equal_nan=True), n


def test_a_mode_is_chosen_by_index() -> None:
    """Each leg is solved in its working mode (``ClosedForm.mode``), by index: another
    mode in the tables gives that mode's solution, as numpy's solve in it."""
    kin = _kinematics("robots/orthoglide.yaml")
    coded = coded_closure(kin)
    pose, start = _closed_poses("robots/orthoglide.yaml")
    legs = kin.legs
    assert legs is not None
    table = coded.ints[4].copy()
    table[:, 5] = (table[:, 5] + 1) % 4
    moved = type(coded)(
        (*coded.ints[:4], table, *coded.ints[5:]), coded.floats, coded.scale, coded.nq,
        coded.rows, coded.legs, coded.solutions,
    )  # fmt: skip
    modes = np.broadcast_to(table[:, 5], (len(pose), len(legs.solvers)))
    q, ok = legs.place(legs.task_pose(pose), start, None, modes)
    ours = closure_inputs(moved, pose, start, 1e-9, plain=True)
    assert np.allclose(ours.q, q, rtol=0, atol=1e-12)
    assert not np.allclose(ours.q, closure_inputs(coded, pose, start, 1e-9, plain=True).q)
    assert np.array_equal(ours.ok, np.all(ok, axis=1) & (ours.residual <= 1e-9 * coded.scale))


def test_what_is_not_covered_says_why() -> None:
    for path, reason in NOT_CLOSED.items():
        kin = _kinematics(path)
        assert uncovered_closure(kin) == reason
        with pytest.raises(GcasingError, match="does not cover this robot: " + reason[:20]):
            coded_closure(kin)
    # A scan closes with numpy unless its verdict is compiled too (GCASING_ENGINE).
    assert code_closure(BatchEvaluator(load("robots/3-upu.yaml"), engine="numpy")) is None
    assert code_closure(_evaluator("robots/3-upu.yaml")) is not None


def test_an_empty_stack() -> None:
    kin = _kinematics("robots/3-upu.yaml")
    coded = coded_closure(kin)
    for plain in (True, False):
        empty = closure_inputs(coded, np.zeros((0, 6)), np.zeros((0, kin.nq)), 1e-9, plain=plain)
        assert empty.q.shape == (0, kin.nq) and empty.screws.shape == (0, coded.rows, 6)
        assert [values.shape for values, _ in empty.solutions] == [(0, 2, 5)] * 3


@pytest.mark.parametrize("path", sorted(CLOSED))
def test_compiled_driver_is_the_plain_kernels(path: str) -> None:
    """The compiled driver (numba, two threads' worth of blocks) gives the plain kernels'
    numbers bit for bit, and a stack of one the pose in the stack."""
    kin = _kinematics(path)
    coded = coded_closure(kin)
    pose, start = _closed_poses(path)
    pick = np.r_[0 : len(pose) : max(1, len(pose) // 150), len(pose) - 6 : len(pose)]
    pose, start = pose[pick], start[pick]
    for every in (True, False):
        compiled = closure_inputs(coded, pose, start, 1e-9, every=every)
        plain = closure_inputs(coded, pose, start, 1e-9, every=every, plain=True)
        for name in ("q", "pose", "ok", "residual", "screws", "origin", "pivots", "twists"):
            ours, theirs = getattr(compiled, name), getattr(plain, name)
            assert np.array_equal(ours, theirs, equal_nan=True), name
        for (a, ra), (b, rb) in zip(compiled.solutions, plain.solutions, strict=True):
            assert np.array_equal(a, b, equal_nan=True) and np.array_equal(ra, rb)
    one = closure_inputs(coded, pose[-3:-2], start[-3:-2], 1e-9)
    assert np.array_equal(one.q[0], compiled.q[-3]) and np.array_equal(
        one.screws[0], compiled.screws[-3]
    )


@pytest.mark.parametrize("path", ["robots/orthoglide.yaml", "robots/3-upu.yaml"])
def test_the_working_modes_solution_alone(path: str) -> None:
    """``every=False`` computes each leg's working mode's solution only: the same q, ok,
    residual and screws, that solution as with every one, the others NaN and not real,
    and the walk's check (``ClosedForm.follows``) the same."""
    kin = _kinematics(path)
    coded = coded_closure(kin)
    pose, start = _closed_poses(path)
    every = closure_inputs(coded, pose, start, 1e-9, plain=True)
    alone = closure_inputs(coded, pose, start, 1e-9, every=False, plain=True)
    for name in ("q", "pose", "ok", "residual", "screws", "pivots", "twists"):
        assert np.array_equal(getattr(every, name), getattr(alone, name), equal_nan=True), name
    legs = kin.legs
    assert legs is not None
    for (a, ra), (b, rb), mode in zip(every.solutions, alone.solutions, legs.mode, strict=True):
        assert np.array_equal(a[:, mode], b[:, mode], equal_nan=True)
        assert np.array_equal(ra[:, mode], rb[:, mode])
        others = np.arange(a.shape[1]) != mode
        assert np.all(np.isnan(b[:, others])) and not np.any(rb[:, others])
    ok = every.ok
    kept = [
        [(np.moveaxis(v[ok], 0, 1), r[ok].T) for v, r in inputs.solutions]
        for inputs in (every, alone)
    ]
    args = (every.pose[ok], every.q[ok], start[ok])
    assert np.array_equal(legs.follows(*args, kept[0]), legs.follows(*args, kept[1]))
