"""The closure stage of one pose, for the compiled closure (issue #25 item 2): from a
full platform pose and a start configuration to everything the compiled verdict
(:func:`gcasing.engine.pose_kernel.pose_verdict`) reads — what
:meth:`gcasing.kinematics.batch.BatchKinematics.solve` (its closed forms, where the task
fixes the pose), :meth:`~gcasing.kinematics.batch.BatchKinematics.screws`,
:func:`gcasing.verdict.leg_systems.leg_pivots` and
:func:`gcasing.model.robot.pose_twists` compute for a stack.

Driven by the robot's tables (:class:`gcasing.engine.tree_plan.CodedClosure`), the same
code for every robot: ``ints`` = (joints, tips, coordinates, screw_rows, legs, columns,
meta, conditions, free) and ``floats`` = (joint_geometry, tip_geometry, coupling,
parameters, column_weights, reference, reference_rotation, pivot_points,
condition_parameters, units); the tables of :mod:`gcasing.engine.tree_kernels`,
:mod:`gcasing.engine.leg_kernels` and :mod:`gcasing.engine.free_kernels`, ``meta`` as
the ``M_*`` indices below, ``reference`` the reference pose (6,), ``reference_rotation``
its rotation (3, 3), ``pivot_points`` (L, 3) each leg's mean attachment. Plain Python
here is the readable reference; numba compiles it (:mod:`gcasing.engine.compiled`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.engine.free_kernels import FREE_ROWS, free_coordinates, place_platform
from gcasing.engine.leg_kernels import place_legs
from gcasing.engine.tree_kernels import joint_screws, placements, residual_rows, tip_frames

# Indices into ``meta``: the pose coordinates neither the task nor a free coordinate
# sets (1: kept at the reference's, ``ClosedForm.task_pose``), then sizes.
M_FIXED = 0  # six flags
M_NV = 6  # velocity coordinates
M_ROWS = 7  # closure residual rows
M_SOLUTIONS = 8  # most solutions of a leg
M_WIDTH = 9  # most raw values (or columns) of a solution
M_PIVOT_MOUNT = 10  # then one flag a leg: 1 on the platform
META = 10
STOP = 1e-13  # gcasing.kinematics.batch._STOP: a start closing within this is kept


def closure_scratch(ints: Any) -> Any:
    """The scratch arrays of :func:`pose_closure` for the tables ``ints`` (allocated once
    for a block of poses)."""
    joints, tips, meta = ints[0], ints[1], ints[6]
    n, k = joints.shape[0], tips.shape[0]
    return (
        np.empty((n, 3, 4)),  # world: every joint frame's placement
        np.empty((3, 4)),  # local: one joint's motion; then the platform's placement
        np.empty((3, 4)),  # platform
        np.empty((k, 3)),  # tip positions
        np.empty((k, 3, 3)),  # tip rotations
        np.empty((3, 4)),  # block
        np.empty((3, 3)),  # error
        np.empty(meta[M_ROWS]),  # residual rows
        np.empty((meta[M_NV], 6)),  # velocity twists
        np.empty((3, 3)),  # relative rotation
        np.empty((3, 3, 3)),  # the legs' work
        np.empty((meta[M_SOLUTIONS], meta[M_WIDTH])),  # a leg's raw solutions
        np.empty(meta[M_SOLUTIONS]),  # their reality
        np.empty((FREE_ROWS, 8)),  # the small solve of the free coordinates
    )


def tree_residual(
    q: FloatArray, ints: Any, floats: Any, scale: float, scratch: Any, platform: FloatArray
) -> float:
    """The closure residual's largest row (dimensionless; NaN spreads, as ``np.max``) of
    the configuration ``q`` at the platform placement ``platform`` (3, 4), the tree
    placed into the scratch (``BatchKinematics._solve_closed``'s ``tree.residual``)."""
    joints, tips, geometry, tip_geometry = ints[0], ints[1], floats[0], floats[1]
    world, local, _, position, rotation, block, error, rows = scratch[:8]
    placements(q, joints, geometry, local, world)
    tip_frames(world, tips, tip_geometry, platform, position, rotation, block)
    residual_rows(tips, tip_geometry, platform, position, rotation, scale, block, error, rows)
    largest = 0.0
    for r in range(rows.shape[0]):
        size = abs(rows[r])
        if size > largest or size != size:  # NaN propagates, as np.max
            largest = size
            if size != size:
                break
    return largest


def pose_closure(
    given: FloatArray, start: FloatArray, ints: Any, floats: Any, scale: float, tol: float,
    every: bool, scratch: Any, q: FloatArray, pose: FloatArray, screws: FloatArray,
    pivots: FloatArray, twists: FloatArray, solutions: FloatArray, solutions_ok: FloatArray,
) -> tuple[bool, float]:  # fmt: skip
    """One pose's closure from the platform pose ``given`` (6; the task set) and the start
    ``start`` (nq,): writes the pose with the coordinates the task and motion fix
    (``pose``; free ones solved by :func:`gcasing.engine.free_kernels.free_coordinates`
    unless the start closes already, within ``STOP``, when it is kept), the configuration
    ``q`` (each leg in its working mode, angles nearest the start's), the joint screws
    (R, 6), the leg pivots (L, 3), the pose twists (6, 6) and each leg's solutions
    (``every`` solution, or its working mode's only:
    :func:`gcasing.engine.leg_kernels.place_legs`); returns ``(ok, residual)``: the
    closure residual's largest row in the length unit
    (:meth:`BatchKinematics._solve_closed`), ``ok`` where the start was kept or the free
    coordinates settled and every leg reaches, and it is within ``tol`` (relative to
    the length scale)."""
    joints, _, coordinates, screw_rows, legs, columns, meta, conditions, free = ints
    geometry, _, coupling, parameters, weights, reference, rotation0, anchors = floats[:8]
    condition_parameters, units = floats[8], floats[9]
    world, _, platform, position, _, _, _, _, velocity = scratch[:9]
    relative, work, raw, real, free_work = scratch[9:]
    for i in range(6):
        pose[i] = reference[i] if meta[M_FIXED + i] else given[i]
    place_platform(pose, rotation0, platform, relative)
    kept, settled = False, True
    if free.shape[0] > 0:  # a closing start is kept (not NaN: not above STOP, as numpy's)
        kept = not tree_residual(start, ints, floats, scale, scratch, platform) > STOP
        if not kept:
            settled = free_coordinates(
                pose, platform, relative, reference, rotation0, conditions,
                condition_parameters, free, units, free_work,
            )  # fmt: skip
    reached = place_legs(
        pose, platform, relative, reference, start, legs, parameters, columns, weights, every,
        work, raw, real, q, solutions, solutions_ok,
    )  # fmt: skip
    if kept:
        for i in range(q.shape[0]):
            q[i] = start[i]
    residual = tree_residual(q, ints, floats, scale, scratch, platform) * scale
    joint_screws(
        world, joints, geometry, coordinates, coupling, screw_rows, position, platform,
        velocity, screws,
    )  # fmt: skip
    for leg in range(pivots.shape[0]):
        for i in range(3):
            if meta[M_PIVOT_MOUNT + leg]:
                pivots[leg, i] = anchors[leg, i] - pose[i]
            else:
                pivots[leg, i] = (
                    platform[i, 0] * anchors[leg, 0]
                    + platform[i, 1] * anchors[leg, 1]
                    + platform[i, 2] * anchors[leg, 2]
                )
    pose_twist_rows(pose, platform, twists)
    return (kept or (reached and settled)) and residual <= tol * scale, residual


def pose_twist_rows(pose: FloatArray, platform: FloatArray, out: FloatArray) -> None:
    """The platform twists (6, 6) of unit rates of x, y, z, rx, ry, rz, moments about the
    platform point (:func:`gcasing.model.robot.pose_twists` with ``origin`` the pose's
    point): ``(0; e_k)``, then ``(a_k; (p - p) × a_k)`` (zero, or NaN for a pose not a
    number) for the turning axes a_rx = R e_x, a_ry = Rz e_y, a_rz = e_z
    (:func:`gcasing.model.robot.turning_axes`)."""
    for r in range(6):
        for i in range(6):
            out[r, i] = 0.0
    for k in range(3):
        out[k, 3 + k] = 1.0
        out[3, k] = platform[k, 0]
    out[4, 0], out[4, 1] = -math.sin(pose[5]), math.cos(pose[5])
    out[5, 2] = 1.0
    d0, d1, d2 = pose[0] - pose[0], pose[1] - pose[1], pose[2] - pose[2]
    for r in range(3, 6):
        a0, a1, a2 = out[r, 0], out[r, 1], out[r, 2]
        out[r, 3] = d1 * a2 - d2 * a1
        out[r, 4] = d2 * a0 - d0 * a2
        out[r, 5] = d0 * a1 - d1 * a0


def closure_block(
    begin: int, end: int, given: FloatArray, start: FloatArray, ints: Any, floats: Any,
    scale: float, tol: float, every: bool, q: FloatArray, pose: FloatArray, ok: Any,
    residual: FloatArray, screws: FloatArray, pivots: FloatArray, twists: FloatArray,
    solutions: FloatArray, solutions_ok: FloatArray,
) -> None:  # fmt: skip
    """:func:`pose_closure` of the poses ``begin`` to ``end`` of a stack (the outputs'
    rows), one scratch for all."""
    scratch = closure_scratch(ints)
    for n in range(begin, end):
        ok[n], residual[n] = pose_closure(
            given[n], start[n], ints, floats, scale, tol, every, scratch, q[n], pose[n], screws[n],
            pivots[n], twists[n], solutions[n], solutions_ok[n],
        )  # fmt: skip
