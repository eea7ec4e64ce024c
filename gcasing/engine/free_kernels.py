"""The small solve of the pose coordinates a task leaves free, at one pose, for the
compiled closure (issue #25, session 14):
:meth:`gcasing.kinematics.legs.ClosedForm.free_coordinates` — Newton's method on the
m legs' conditions in the m free coordinates, with their analytic Jacobian — written on
small scratch rows with explicit loops, driven by tables
(:func:`gcasing.engine.tree_plan.coded_closure`). A condition is of a kind of leg, never
of a robot:

- :data:`PLANE`: a sphere centre turned about one R axis and otherwise moved normal to
  it stays in its plane (``legs_base._plane_condition``: the 3-RPS's and 3-PRS's legs);
- :data:`RODS`: a slider's rod after the first keeps its length with the slider where
  the first rod puts it, in the leg's working mode (``legs_spatial._slider_rods``'
  conditions: VERNE's legs).

``conditions`` (m, 3) int: a condition's kind, its first parameter in
``condition_parameters`` and its leg; ``free`` (m,) int: the free pose coordinates;
``units`` (m,): their units (the length scale for a length, 1 for an angle:
``ClosedForm._units``). Plain Python here is the readable reference; numba compiles it
(:mod:`gcasing.engine.compiled`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine.leg_pieces import (
    Vector,
    along3,
    dot3,
    minus3,
    platform_point,
    slider_under_sphere,
    vec,
)
from gcasing.engine.small_linalg import svd_values
from gcasing.engine.tree_kernels import pose_rotation

IntArray = npt.NDArray[np.int64]

PLANE, RODS = 0, 1  # condition kinds
# Of a PLANE condition: the R axis ω, a point A of it, the sphere centre B0 at the
# reference (world), ω · (B0 − A) and the length scale.
PC_AXIS, PC_POINT, PC_CENTRE, PC_OFFSET, PC_SCALE, PC_SIZE = 0, 3, 6, 9, 10, 11
# Of a RODS condition: the slider's axis u, the first rod's first sphere A0, its far
# sphere at the reference (world) and length, then this rod's, the length scale and the
# sign of the slider's root (the leg's working mode: + for its first).
RC_U, RC_POINT0, RC_FAR0, RC_LENGTH0, RC_POINT, RC_FAR, RC_LENGTH = 0, 3, 6, 9, 10, 13, 16
RC_SCALE, RC_SIGN, RC_SIZE = 17, 18, 19

CONDITION_TOL = 1e-13  # gcasing.kinematics.legs.CONDITION_TOL
CONDITION_SINGULAR = 1e-5  # gcasing.kinematics.legs.CONDITION_SINGULAR
MAX_STEPS = 16  # gcasing.kinematics.legs._MAX_STEPS
# Rows of the scratch ``w`` (FREE_ROWS, 8): the Jacobian (m, m) in rows 0 .., then these.
W_VALUES, W_GRADIENT, W_STEP, W_SIGMA, W_LU, W_SVD, FREE_ROWS = 6, 7, 8, 9, 10, 16, 32


def place_platform(
    pose: FloatArray, rotation0: FloatArray, platform: FloatArray, relative: FloatArray
) -> None:
    """The platform's placement (3, 4) of a pose (6,) into ``platform`` and R(pose)
    R(reference)ᵀ into ``relative`` (``legs_base._Platform.of``)."""
    pose_rotation(pose, platform)
    for i in range(3):
        platform[i, 3] = pose[i]
        for c in range(3):
            relative[i, c] = (
                platform[i, 0] * rotation0[c, 0]
                + platform[i, 1] * rotation0[c, 1]
                + platform[i, 2] * rotation0[c, 2]
            )


def plane_condition(
    f: FloatArray, at: int, pose: FloatArray, platform: FloatArray, relative: FloatArray,
    reference: FloatArray, gradient: FloatArray,
) -> float:  # fmt: skip
    """A PLANE condition's value ``(ω · (B − A) − ω · (B0 − A)) / scale`` and its
    derivative in the six pose coordinates into ``gradient`` (6,): ``ω · ∂B/∂pose /
    scale``, ∂B/∂x_k = e_k, ∂B/∂r_k = a_k × (B − p) for the turning axes a_rx = R e_x,
    a_ry = Rz e_y, a_rz = e_z (``legs_base._plane_condition``, ``_Platform.motion``)."""
    w, scale = vec(f, at + PC_AXIS), f[at + PC_SCALE]
    moved = platform_point(relative, reference, pose, vec(f, at + PC_CENTRE))
    value = (dot3(minus3(moved, vec(f, at + PC_POINT)), w) - f[at + PC_OFFSET]) / scale
    d = (moved[0] - pose[0], moved[1] - pose[1], moved[2] - pose[2])
    for k in range(3):
        gradient[k] = w[k] / scale
    axes = (
        (platform[0, 0], platform[1, 0], platform[2, 0]),
        (-math.sin(pose[5]), math.cos(pose[5]), 0.0),
        (0.0, 0.0, 1.0),
    )
    for k in range(3):
        a = axes[k]
        turned = (a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0])
        gradient[3 + k] = dot3(turned, w) / scale
    return float(value)


def _motion(platform: FloatArray, pose: FloatArray, moved: Vector, k: int) -> Vector:
    """∂B/∂(pose coordinate k) of a platform point now at ``moved``: e_k, then a_k × (B − p)
    for the turning axes a_rx = R e_x, a_ry = Rz e_y, a_rz = e_z (``_Platform.motion``)."""
    if k < 3:
        return (1.0 if k == 0 else 0.0, 1.0 if k == 1 else 0.0, 1.0 if k == 2 else 0.0)
    d = (moved[0] - pose[0], moved[1] - pose[1], moved[2] - pose[2])
    if k == 3:
        a = (platform[0, 0], platform[1, 0], platform[2, 0])
    elif k == 4:
        a = (-math.sin(pose[5]), math.cos(pose[5]), 0.0)
    else:
        a = (0.0, 0.0, 1.0)
    return (a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0])


def rods_condition(
    f: FloatArray, at: int, pose: FloatArray, platform: FloatArray, relative: FloatArray,
    reference: FloatArray, gradient: FloatArray,
) -> float:  # fmt: skip
    """A RODS condition's value ``(|v| − L) / scale``, v = B − A − s u with the slider's s
    under the first rod (its root of ``RC_SIGN``), and its derivative into ``gradient``
    (6,): ``v · (∂B − u ∂s) / (|v| scale)``, ∂s = v0 · ∂B0 / (v0 · u)
    (``legs_spatial._slider_rods``' conditions; not finite where v0 · u or |v| is 0)."""
    u, scale = vec(f, at + RC_U), f[at + RC_SCALE]
    far0 = platform_point(relative, reference, pose, vec(f, at + RC_FAR0))
    offset0 = minus3(far0, vec(f, at + RC_POINT0))
    s, _ = slider_under_sphere(u, offset0, f[at + RC_LENGTH0], f[at + RC_SIGN])
    far = platform_point(relative, reference, pose, vec(f, at + RC_FAR))
    v0, v = along3(offset0, -s, u), along3(minus3(far, vec(f, at + RC_POINT)), -s, u)
    size = math.sqrt(dot3(v, v))
    along0, along = dot3(v0, u), dot3(v, u)
    for k in range(6):
        if along0 == 0.0 or size == 0.0:  # numpy's x / 0: not finite
            gradient[k] = math.nan
            continue
        ds = dot3(v0, _motion(platform, pose, far0, k)) / along0
        gradient[k] = (dot3(v, _motion(platform, pose, far, k)) - along * ds) / (size * scale)
    return float((size - f[at + RC_LENGTH]) / scale)


def lu_solve(w: FloatArray, m: int, b: int, x: int, lu: int) -> None:
    """x = A⁻¹ b for the matrix A (m, m) in rows 0 .. m - 1 of ``w`` (left as it is), b
    in row ``b``, x into row ``x``: LU with partial pivoting (``np.linalg.solve``'s
    LAPACK ``gesv``), rows ``lu ..`` scratch (m rows; the right side in column m)."""
    for r in range(m):
        for c in range(m):
            w[lu + r, c] = w[r, c]
        w[lu + r, m] = w[b, r]
    for c in range(m):
        pivot = c
        for r in range(c + 1, m):
            if abs(w[lu + r, c]) > abs(w[lu + pivot, c]):
                pivot = r
        if pivot != c:
            for k in range(m + 1):
                w[lu + c, k], w[lu + pivot, k] = w[lu + pivot, k], w[lu + c, k]
        for r in range(c + 1, m):
            factor = w[lu + r, c] / w[lu + c, c]
            for k in range(c, m + 1):
                w[lu + r, k] -= factor * w[lu + c, k]
    for r in range(m - 1, -1, -1):
        total = w[lu + r, m]
        for k in range(r + 1, m):
            total -= w[lu + r, k] * w[x, k]
        w[x, r] = total / w[lu + r, r]


def condition_rows(
    pose: FloatArray, platform: FloatArray, relative: FloatArray, reference: FloatArray,
    conditions: IntArray, f: FloatArray, free: IntArray, units: FloatArray, w: FloatArray,
) -> bool:  # fmt: skip
    """Every condition's value into row ``W_VALUES`` and the Jacobian in the free
    coordinates (over their units) into rows 0 .. m - 1 (``ClosedForm.conditions``);
    whether all are finite."""
    finite = True
    for i in range(conditions.shape[0]):
        if conditions[i, 0] == PLANE:
            w[W_VALUES, i] = plane_condition(
                f, conditions[i, 1], pose, platform, relative, reference, w[W_GRADIENT]
            )
        else:
            w[W_VALUES, i] = rods_condition(
                f, conditions[i, 1], pose, platform, relative, reference, w[W_GRADIENT]
            )
        finite = finite and math.isfinite(w[W_VALUES, i])
        for j in range(free.shape[0]):
            w[i, j] = w[W_GRADIENT, free[j]] * units[j]
            finite = finite and math.isfinite(w[i, j])
    return finite


def free_coordinates(
    pose: FloatArray, platform: FloatArray, relative: FloatArray, reference: FloatArray,
    rotation0: FloatArray, conditions: IntArray, f: FloatArray, free: IntArray,
    units: FloatArray, w: FloatArray,
) -> bool:  # fmt: skip
    """The free coordinates of ``pose`` (6,; ``platform`` and ``relative`` its placement,
    kept up to date) solved in place so that every condition vanishes; whether it
    settled (:meth:`gcasing.kinematics.legs.ClosedForm.free_coordinates`, one pose):
    Newton steps ``J x = −c`` (LU, :func:`lu_solve`), the pose settled where every
    condition is within ``CONDITION_TOL`` with σmin/σmax of J (:func:`svd_values`) at
    least ``CONDITION_SINGULAR``; given up where not finite or ill-conditioned, or
    after the step of the ``MAX_STEPS + 1``-th evaluation."""
    m = free.shape[0]
    for _ in range(MAX_STEPS + 1):
        if not condition_rows(pose, platform, relative, reference, conditions, f, free, units, w):
            return False
        svd_values(w, 0, m, m, W_SIGMA, W_SVD)
        if not w[W_SIGMA, m - 1] >= CONDITION_SINGULAR * w[W_SIGMA, 0]:
            return False
        largest = 0.0
        for i in range(m):
            largest = max(largest, abs(w[W_VALUES, i]))
        if largest <= CONDITION_TOL:
            return True
        for i in range(m):
            w[W_VALUES, i] = -w[W_VALUES, i]
        lu_solve(w, m, W_VALUES, W_STEP, W_LU)
        for j in range(m):
            pose[free[j]] += w[W_STEP, j] * units[j]
        place_platform(pose, rotation0, platform, relative)
    return False
