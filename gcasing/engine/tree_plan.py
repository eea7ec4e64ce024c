"""A robot's kinematic tree and closed-form legs as the compiled closure's tables
(issue #25 item 2): :func:`coded_closure` turns a
:class:`gcasing.kinematics.assembly.Kinematics` (its :class:`Tree` and its
:class:`ClosedForm`) into integer and float arrays once per robot, read by
:func:`gcasing.engine.closure_kernel.pose_closure` (the layouts are its, and
:mod:`gcasing.engine.tree_kernels`' and :mod:`gcasing.engine.leg_kernels`' docstrings);
:func:`uncovered_closure` says why a robot's closure stays numpy's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.engine import closure_kernel as ck
from gcasing.engine import free_kernels as fk
from gcasing.engine import leg_kernels as lk
from gcasing.engine import tree_kernels as tk
from gcasing.errors import GcasingError
from gcasing.kinematics import legs_planar, legs_spatial
from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.legs import ClosedForm
from gcasing.kinematics.legs_base import (
    _GEOMETRY_TOL,
    _at_reference,
    _axes_meet,
    _one_chain,
    _Platform,
    _subproblem1,
)
from gcasing.kinematics.tree import PRISMATIC, Tree
from gcasing.model.robot import (
    POSE_COORDINATES,
    Joint,
    JointType,
    Leg,
    Robot,
    rotation_from_pose,
)
from gcasing.text import shown
from gcasing.verdict.leg_systems import leg_pivots

__all__ = ["PATTERNS", "CodedClosure", "coded_closure", "uncovered_closure"]

PATTERNS = {
    legs_spatial._up_leg: lk.UP,
    legs_spatial._slider_rods: lk.RODS,
    legs_spatial._slider_parallelogram: lk.PARALLELOGRAM,
    legs_spatial._rrr_to_point: lk.RRR,
    legs_planar._rpr_leg: lk.RPR,
    legs_planar._spherical_rrr_leg: lk.SPHERICAL,
    legs_planar._rrr_planar_leg: lk.PLANAR,
    legs_planar._smg_leg: lk.SMG,
    legs_spatial._rps_leg: lk.RPS,
    legs_spatial._prs_leg: lk.PRS,
}
"""The closed forms compiled (:mod:`gcasing.engine.leg_kernels`), by recogniser."""
CONDITIONS = {legs_spatial._rps_leg: fk.PLANE, legs_spatial._prs_leg: fk.PLANE}
"""The legs' conditions compiled (:mod:`gcasing.engine.free_kernels`), by recogniser: a
robot whose task leaves pose coordinates free is covered where every leg's are. The
slider rods' (``fk.RODS``, VERNE) are coded and match numpy's small solve
(tests/test_closure.py), but VERNE's scans with them were not timed against numpy's in
session 14 (a 4·10⁵-pose scan did not end in 10 min; 8 000 poses took over 200 s with
the numpy closure too): not covered until they are."""


@dataclass(frozen=True)
class CodedClosure:
    """A robot's closure as tables (:mod:`gcasing.engine.closure_kernel`), and the sizes
    of its outputs: ``nq`` configuration values, ``rows`` stacked screw rows, ``legs``
    leg pivots; each leg's K solutions of C columns (``solutions``), in order."""

    ints: tuple[Any, ...]
    floats: tuple[Any, ...]
    scale: float
    nq: int
    rows: int
    legs: int
    solutions: tuple[tuple[int, int], ...]

    @property
    def free(self) -> Any:
        """The pose coordinates the small solve sets (indices; empty where the task fixes
        the pose): the last of ``ints``, :func:`_condition_tables`' ``free``."""
        return self.ints[-1]


def _recogniser(leg: Leg, robot: Robot) -> Any:
    """The recogniser whose closed form a leg is solved by (``legs._recognised``'s)."""
    for recognise in (*legs_spatial.RECOGNISERS, *legs_planar.RECOGNISERS):
        if recognise(leg, robot) is not None:
            return recognise
    return None


def uncovered_closure(kinematics: Kinematics) -> str | None:
    """Why the compiled closure does not cover ``kinematics``'s robot (its scans then close
    poses with numpy, :class:`gcasing.kinematics.batch.BatchKinematics`), or ``None``."""
    legs, robot = kinematics.legs, kinematics.robot
    if legs is None:
        return "a leg without a closed form (the numeric closure)"
    for solver in legs.solvers:
        recognise = _recogniser(solver.leg, robot)
        name = recognise.__name__.lstrip("_") if recognise is not None else "none"
        if recognise not in PATTERNS:
            return f"leg {shown(solver.leg.name)}: closed form {name} not compiled"
        if legs.free and recognise not in CONDITIONS:
            free = ", ".join(POSE_COORDINATES[k] for k in legs.free)
            return (
                f"pose coordinates the task leaves free ({free}): the conditions of "
                f"leg {shown(solver.leg.name)} ({name}) not compiled"
            )
    for column in kinematics.tree.coupling.T:
        if np.count_nonzero(column) > 2:
            return "a model coordinate of more than two joint velocities"
    return None


def _tree_tables(tree: Tree) -> tuple[list[Any], list[Any]]:
    """The tree's tables of :mod:`gcasing.engine.tree_kernels`."""
    n = tree.n
    joints = np.zeros((n, 3), dtype=np.int64)
    geometry = np.zeros((n, 9))
    for j in range(1, n):
        kind = int(tree.kind[j])
        joints[j] = (kind, tree.parent[j], tree.idx_q[j])
        geometry[j, tk.G_AXIS : tk.G_AXIS + 3] = tree.axis[j]
        geometry[j, tk.G_OFFSET : tk.G_OFFSET + 3] = tree.offset[j]
        geometry[j, tk.G_TURN] = 1.0 if kind in (tk.REVOLUTE, tk.HELICAL) else 0.0
        geometry[j, tk.G_SLIDE] = 1.0 if kind == PRISMATIC else tree.pitch[j]
        geometry[j, tk.G_PITCH] = tree.pitch[j]
    tips = np.zeros((len(tree.tips), 4), dtype=np.int64)
    tip_geometry = np.zeros((len(tree.tips), 15))
    row = 0
    screw_rows: list[tuple[int, int, int]] = []
    for k, tip in enumerate(tree.tips):
        tips[k] = (tip.parent, tip.mount == "platform", tip.spherical, row)
        row += 3 if tip.spherical else 6
        tip_geometry[k, tk.T_OFFSET : tk.T_OFFSET + 3] = tip.offset
        tip_geometry[k, tk.T_TARGET : tk.T_TARGET + 3] = tip.target_local
        tip_geometry[k, tk.T_ROTATION :] = tip.target_rotation.reshape(9)
        screw_rows += [(0, int(c), 0) for mj in tip.joints for c in mj.columns]
        screw_rows += [(1, k, axis) for axis in range(3)] if tip.spherical else []
    on_platform = {c for mj in tree.joints if mj.leg_mount == "platform" for c in mj.columns}
    coordinates = np.full((tree.n_coordinates, 3), -1, dtype=np.int64)
    coupling = np.zeros((tree.n_coordinates, 2))
    for c, column in enumerate(tree.coupling.T):
        (velocities,) = np.nonzero(column)
        coordinates[c, : len(velocities)] = velocities
        coupling[c, : len(velocities)] = column[velocities]
        coordinates[c, 2] = c in on_platform
    ints = [joints, tips, coordinates, np.array(screw_rows, dtype=np.int64).reshape(-1, 3)]
    return ints, [geometry, tip_geometry, coupling]


def _leg_parameters(pattern: int, leg: Leg, robot: Robot) -> tuple[list[float], int]:
    """A leg's parameters (``leg_kernels``' layout of its pattern) and its flag, read from
    its geometry at the reference as its recogniser reads it (``legs_spatial``)."""
    if pattern == lk.UP:
        found = _one_chain(leg, [JointType.U, JointType.P], True)
        if found is not None:
            branch, (base, slider) = found
            wrist, centre = None, _at_reference(robot, branch.attachment)
        else:
            found = _one_chain(leg, [JointType.U, JointType.P, JointType.U], False)
            assert found is not None  # recognised
            _, (base, slider, wrist) = found
            centre = wrist.point
        arm = centre - base.point
        length0 = float(np.linalg.norm(arm))
        direction0 = arm / length0
        u = slider.axes[0]
        b1, b2 = (wrist.axes[0], wrist.axes[1]) if wrist is not None else (u, u)
        values = [*base.axes[0], *base.axes[1], *u, *base.point, *centre, length0]
        values += [*direction0, float(u @ direction0), _GEOMETRY_TOL * robot.length_scale]
        return [*values, *b1, *b2], int(wrist is not None)
    if pattern == lk.RODS:
        (slider,) = leg.joints
        values = list(slider.axes[0])
        for b in leg.branches:
            rod, far = b.joints[0], _at_reference(robot, b.attachment)
            values += [
                *rod.point,
                *far,
                *(far - rod.point),
                float(np.linalg.norm(far - rod.point)),
            ]
        return values, len(leg.branches)
    if pattern == lk.RRR:
        return _rrr_parameters(leg, robot)
    if pattern in (lk.RPS, lk.PRS):
        return _sphere_parameters(pattern, leg, robot), 0
    if pattern in (lk.RPR, lk.SPHERICAL, lk.PLANAR):
        return _planar_parameters(pattern, leg), 0
    if pattern == lk.SMG:
        return _smg_parameters(leg, robot), 0
    found = _one_chain(leg, [JointType.P, JointType.R, JointType.PA, JointType.R], False)
    assert found is not None  # recognised
    _, (slider, first, pa, last) = found
    link = pa.link
    assert link is not None
    w_last = last.axes[0]
    values = [*slider.axes[0], *first.axes[0], *pa.axes[0], *link, *w_last, *pa.point]
    values += [*last.point, float(np.linalg.norm(link)), *_normal_to(w_last)]
    return values, 0


def _sphere_parameters(pattern: int, leg: Leg, robot: Robot) -> list[float]:
    """A ``R P`` or ``P R`` leg's parameters (``leg_kernels.RS_*``), as
    ``legs_spatial._rps_leg`` and ``_prs_leg`` read them."""
    ((branch, chain),) = leg.chains()
    pivot, slider = chain if pattern == lk.RPS else chain[::-1]
    w, u = pivot.axes[0], slider.axes[0]
    centre = _at_reference(robot, branch.attachment)
    arm = centre - pivot.point
    arm_p = arm - (arm @ w) * w
    reach = float(np.linalg.norm(arm_p))
    return [*w, *u, *pivot.point, *centre, *(arm_p if pattern == lk.RPS else arm), reach]


def _condition_tables(closed: ClosedForm, robot: Robot) -> tuple[list[Any], list[Any]]:
    """The free coordinates' tables of :mod:`gcasing.engine.free_kernels`: (conditions,
    free) and (condition_parameters, units); empty where the task fixes the pose."""
    rows: list[list[int]] = []
    values: list[float] = []
    for index, solver in enumerate(closed.solvers if closed.free else []):
        if _recogniser(solver.leg, robot) is legs_spatial._slider_rods:
            mode = int(closed.mode[index])
            values += _rods_conditions(solver.leg, robot, mode, rows, index, len(values))
            continue
        ((branch, chain),) = solver.leg.chains()
        pivot = next(j for j in chain if j.type == JointType.R)
        w, centre = pivot.axes[0], _at_reference(robot, branch.attachment)
        rows.append([fk.PLANE, len(values), index])
        offset = float(w @ (centre - pivot.point))  # legs_base._plane_condition
        values += [*w, *pivot.point, *centre, offset, robot.length_scale]
    ints = [np.array(rows, dtype=np.int64).reshape(-1, 3), np.array(closed.free, dtype=np.int64)]
    return ints, [np.array(values, dtype=float), np.array(closed._units, dtype=float)]


def _rods_conditions(
    leg: Leg, robot: Robot, mode: int, rows: list[list[int]], index: int, at: int
) -> list[float]:
    """A ``P`` + SS rods leg's RODS conditions (``free_kernels.RC_*``), one a rod after
    the first, in its working mode ``mode``: their rows (leg ``index``) appended to
    ``rows``, their parameters returned (to be written from ``at``)."""
    (slider,) = leg.joints
    rods = [(b.joints[0].point, _at_reference(robot, b.attachment)) for b in leg.branches]
    lengths = [float(np.linalg.norm(far - point)) for point, far in rods]
    sign = 1.0 - 2.0 * min(mode, 1)  # ClosedForm.conditions' min(best, K - 1)
    values: list[float] = []
    for r in range(1, len(rods)):
        rows.append([fk.RODS, at + len(values), index])
        values += [*slider.axes[0], *rods[0][0], *rods[0][1], lengths[0]]
        values += [*rods[r][0], *rods[r][1], lengths[r], robot.length_scale, sign]
    return values


def _normal_to(axis: FloatArray) -> FloatArray:
    """The unit vector ``legs_base._rotation_angle_about`` turns about ``axis``."""
    x = np.cross(axis, np.eye(3)[int(np.argmin(np.abs(axis)))])
    return np.asarray(x / np.linalg.norm(x), dtype=float)


def _planar_parameters(pattern: int, leg: Leg) -> list[float]:
    """A ``R P R`` or spherical ``R R R`` leg's parameters (``leg_kernels.RPR_*``,
    ``SP_*``), as ``legs_planar``'s recognisers read them."""
    ((_, chain),) = leg.chains()
    if pattern == lk.RPR:
        base, slider, top = chain
        w = base.axes[0]
        arm = top.point - base.point
        arm_p = arm - (arm @ w) * w  # legs_planar._normal
        values = [*w, *slider.axes[0], *base.point, *top.point, *arm_p, *top.axes[0]]
        return [*values, *_normal_to(top.axes[0])]
    first, second, third = chain
    if pattern == lk.PLANAR:
        values = [*first.axes[0], *second.axes[0], *first.point, *second.point, *third.point]
        values += [*third.axes[0], *_normal_to(third.axes[0])]
        return values + _subproblem3_constants(second, third.point, first.point)
    return [*first.axes[0], *second.axes[0], *third.axes[0], *_normal_to(third.axes[0])]


def _smg_parameters(leg: Leg, robot: Robot) -> list[float]:
    """A ``R Pa Pa R`` leg's parameters (``leg_kernels.SMG_*``), as
    ``legs_planar._smg_leg`` reads them."""
    found = legs_planar._smg_chain(leg, robot)
    assert found is not None  # recognised
    column, arm, forearm, top = found
    assert arm.link is not None and forearm.link is not None  # guaranteed by the loader
    w, u = column.axes[0], arm.axes[0]
    t1, t2 = arm.link, forearm.link
    offset = top.point - arm.link - forearm.link - column.point
    offset = offset + float((t1 + t2) @ u) * u
    u_h = u - (u @ w) * w
    side = np.cross(w, u_h)
    side = side if float(side @ (top.point - column.point)) > 0 else -side
    lengths = [float(np.linalg.norm(t - (t @ u) * u)) for t in (t1, t2)]
    values = [*w, *u, *t1, *t2, *top.point, *column.point, *offset, *u_h, *side, *top.axes[0]]
    values += [*_normal_to(top.axes[0]), _GEOMETRY_TOL * robot.length_scale, *lengths]
    return [*values, float(u @ offset), float(u @ w), float(np.linalg.norm(u_h))]


def _subproblem3_constants(joint: Joint, p: FloatArray, q: FloatArray) -> list[float]:
    """``legs_base._subproblem3``'s constants for the point ``p`` turned about ``joint``'s
    axis to a distance from ``q``: θ0, |u'|, |v'|, ω · (p − q)
    (``leg_kernels.subproblem3_spread``)."""
    axis = joint.axes[0]
    u, v = p - joint.point, q - joint.point
    u_p, v_p = u - (u @ axis) * axis, v - (v @ axis) * axis
    theta0 = float(_subproblem1(axis, u, v))
    return [theta0, float(np.linalg.norm(u_p)), float(np.linalg.norm(v_p)), float(axis @ (p - q))]


def _rrr_parameters(leg: Leg, robot: Robot) -> tuple[list[float], int]:
    """An ``R R R`` leg's parameters (``leg_kernels.RRR_*``), as
    ``legs_spatial._rrr_to_point`` and ``legs_base._subproblem3`` read them."""
    found = _one_chain(leg, [JointType.R] * 3, True, base_only=False)
    assert found is not None  # recognised
    branch, (first, second, third) = found
    a1, a2, a3 = first.axes[0], second.axes[0], third.axes[0]
    hip = _axes_meet(first.point, a1, second.point, a2, _GEOMETRY_TOL * robot.length_scale)
    assert hip is not None  # recognised
    on_platform = leg.mount == "platform"
    R_ref, p_ref = rotation_from_pose(robot.reference), robot.reference[:3]
    foot = (
        R_ref.T @ (branch.attachment - p_ref)
        if on_platform
        else _at_reference(robot, branch.attachment)
    )
    values = [*a1, *a2, *a3, *hip, *third.point, *foot, *branch.attachment]
    return values + _subproblem3_constants(third, foot, hip), int(on_platform)


def _leg_tables(closed: ClosedForm, robot: Robot) -> tuple[list[Any], list[Any], list[Any]]:
    """The legs' tables of :mod:`gcasing.engine.leg_kernels` (ints, floats) and each
    leg's (K, C)."""
    reference = _Platform.of(robot.reference[None], robot.reference)
    legs: list[list[int]] = []
    columns: list[list[int]] = []
    weights: list[list[float]] = []
    parameters: list[float] = []
    sizes: list[tuple[int, int]] = []
    at_solution = at_ok = 0
    for index, solver in enumerate(closed.solvers):
        pattern = PATTERNS[_recogniser(solver.leg, robot)]
        values, _ = solver.candidates(reference)
        coded = closed._columns_of(tuple(values))
        width = sum(int(np.shape(v)[-1]) for v in values.values())
        k, c = len(solver.modes), len(coded.index)
        own, flag = _leg_parameters(pattern, solver.leg, robot)
        row = [pattern, k, width, c, len(columns), int(closed.mode[index]), len(parameters)]
        legs.append([*row, at_solution, at_ok, flag])
        parameters += own
        columns += [
            [int(i), int(s), int(a)]
            for i, s, a in zip(coded.index, coded.source, coded.angular, strict=True)
        ]
        weights += [[float(s), float(w)] for s, w in zip(coded.sign, coded.weight, strict=True)]
        sizes.append((k, c))
        at_solution, at_ok = at_solution + k * c, at_ok + k
    ints = [
        np.array(legs, dtype=np.int64).reshape(-1, lk.LEG_ROW),
        np.array(columns, dtype=np.int64).reshape(-1, 3),
    ]
    return ints, [np.array(parameters), np.array(weights).reshape(-1, 2)], sizes


def coded_closure(kinematics: Kinematics) -> CodedClosure:
    """The closure of ``kinematics`` as tables (:mod:`gcasing.engine.closure_kernel`); the
    robot must be covered (:func:`uncovered_closure` is ``None``)."""
    reason = uncovered_closure(kinematics)
    if reason is not None:
        raise GcasingError(f"the compiled closure does not cover this robot: {reason}")
    robot, tree, closed = kinematics.robot, kinematics.tree, kinematics.legs
    assert closed is not None
    tree_ints, tree_floats = _tree_tables(tree)
    leg_ints, leg_floats, sizes = _leg_tables(closed, robot)
    fixed = np.ones(6, dtype=np.int64)
    fixed[[POSE_COORDINATES.index(name) for name in robot.task]] = 0
    fixed[closed.free] = 0
    meta = np.zeros(ck.META + len(robot.legs), dtype=np.int64)
    meta[ck.M_FIXED : ck.M_FIXED + 6] = fixed
    meta[ck.M_NV] = tree.nv
    meta[ck.M_ROWS] = sum(3 if tip.spherical else 6 for tip in tree.tips)
    meta[ck.M_SOLUTIONS] = max(k for k, _ in sizes)
    meta[ck.M_WIDTH] = max(int(max(row[lk.L_WIDTH], row[lk.L_COLUMNS])) for row in leg_ints[0])
    meta[ck.M_PIVOT_MOUNT :] = [leg.mount == "platform" for leg in robot.legs]
    # Each leg's mean attachment: its pivot at the zero pose (the identity rotation).
    anchors = leg_pivots(robot, np.zeros((1, 6)))[0]
    condition_ints, condition_floats = _condition_tables(closed, robot)
    ints = (*tree_ints, *leg_ints, meta, *condition_ints)
    floats = (
        *tree_floats,
        *leg_floats,
        np.array(robot.reference, dtype=float),
        rotation_from_pose(robot.reference),
        np.ascontiguousarray(anchors),
        *condition_floats,
    )
    rows = len(ints[3])
    return CodedClosure(
        ints, floats, robot.length_scale, tree.nq, rows, len(robot.legs), tuple(sizes)
    )


def empty_outputs(coded: CodedClosure, n: int) -> tuple[FloatArray, ...]:
    """The output arrays of :func:`gcasing.engine.closure_kernel.closure_block` for ``n``
    poses: q, pose, ok, residual, screws, pivots, twists, solutions, solutions_ok."""
    width = sum(k * c for k, c in coded.solutions)
    flags = sum(k for k, _ in coded.solutions)
    return (  # the kernels write every entry
        np.empty((n, coded.nq)),
        np.empty((n, 6)),
        np.empty(n, dtype=np.bool_),
        np.empty(n),
        np.empty((n, coded.rows, 6)),
        np.empty((n, coded.legs, 3)),
        np.empty((n, 6, 6)),
        np.empty((n, width)),
        np.empty((n, flags)),
    )
