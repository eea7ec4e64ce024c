"""An independent singularity check: the rank of the closure-constraint Jacobian.

The closure equations of :mod:`gcasing.kinematics.assembly` (every branch's end frame on
its attachment) are differentiated with respect to every joint coordinate and
to a platform twist ``ξ = (ω; v)`` (Pinocchio Jacobians for the joints; the
platform part in closed form). With ``J_q = [J_a  J_p]`` (actuated, passive
columns) and ``J_ξ``:

- *leg* singularity: the legs can move with the platform fixed beyond their idle
  rod spins: ``dim null(J_q) > idle``;
- *parallel* singularity: with the actuators locked the platform still moves:
  ``dim null([J_p J_ξ]) > dim null(J_p)``;
- among those, *constraint* singularity: with the actuators free the platform has
  more than its ``len(task)`` degrees of freedom.

No wrench, screw reciprocity or governing line is used: it checks
:func:`gcasing.wrenches.evaluate` by a different computation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.robot import JointType

__all__ = ["DEFAULT_CLOSURE_RANK_TOL", "ClosureCheck", "closure_check"]

DEFAULT_CLOSURE_RANK_TOL = 1e-8
"""Relative singular-value threshold of the column-normalised closure Jacobian."""


@dataclass(frozen=True)
class ClosureCheck:
    """The closure-Jacobian verdict of a pose.

    Attributes
    ----------
    kind
        ``"none"``, ``"actuation"``, ``"constraint"`` or ``"leg"``.
    locked_mobility
        Platform degrees of freedom with the actuators locked (0 when regular).
    free_mobility
        Platform degrees of freedom with the actuators free (``len(task)`` when regular).
    internal_mobility, idle
        Leg motions with the platform fixed, and how many of them are idle rod spins.
    tolerance
        Relative singular-value threshold used.
    """

    kind: str
    locked_mobility: int
    free_mobility: int
    internal_mobility: int
    idle: int
    tolerance: float


def _nullity(matrix: FloatArray, tol: float) -> int:
    if matrix.shape[1] == 0:
        return 0
    norms = np.linalg.norm(matrix, axis=0)
    norms[norms == 0] = 1.0
    scaled = matrix / norms
    sigma = np.linalg.svd(scaled, compute_uv=False)
    largest = sigma[0] if sigma.size else 0.0
    rank = int(np.sum(sigma > tol * largest)) if largest > 0 else 0
    return int(matrix.shape[1]) - rank


def closure_jacobians(kinematics: Kinematics, assembly: Assembly) -> tuple[FloatArray, FloatArray]:
    """``(J_q, J_ξ)``: closure rows by joint coordinates and by platform twist (ω; v)."""
    q, pose = assembly.q, assembly.pose
    J_q = kinematics._joint_jacobian(q, pose)
    scale = kinematics.robot.length_scale
    tips = kinematics.tip_placements(q, pose)
    targets = kinematics._targets(pose)
    blocks = []
    for tip, (tip_pos, _), (target_pos, _) in zip(kinematics.tips, tips, targets, strict=True):
        # A platform twist moves the attachment (legs on the base) or the leg's root
        # (legs on the platform); a point x of the platform moves with v + ω × x.
        point = target_pos if tip.mount == "base" else tip_pos
        sign = -1.0 if tip.mount == "base" else 1.0
        skew = np.array(
            [[0.0, point[2], -point[1]], [-point[2], 0.0, point[0]], [point[1], -point[0], 0.0]]
        )  # ω × x = skew @ ω
        blocks.append(sign * np.hstack([skew, np.eye(3)]) / scale)
        if not tip.spherical:
            blocks.append(sign * np.hstack([np.eye(3), np.zeros((3, 3))]))
    return J_q, np.vstack(blocks)


def closure_check(
    kinematics: Kinematics, assembly: Assembly, *, tol: float = DEFAULT_CLOSURE_RANK_TOL
) -> ClosureCheck:
    """Classify an assembled pose from the closure-constraint Jacobian alone."""
    J_q, J_x = closure_jacobians(kinematics, assembly)
    actuated = set(kinematics.actuated_columns)
    passive = [c for c in range(J_q.shape[1]) if c not in actuated]
    J_p = J_q[:, passive]
    idle = sum(1 for pj in kinematics.joints if pj.joint.type is JointType.SS)
    internal = _nullity(J_q, tol)
    locked = _nullity(np.hstack([J_p, J_x]), tol) - _nullity(J_p, tol)
    free = _nullity(np.hstack([J_q, J_x]), tol) - internal
    dof = len(kinematics.robot.task)
    if internal > idle:
        kind = "leg"
    elif free != dof:
        kind = "constraint"
    elif locked > 0:
        kind = "actuation"
    else:
        kind = "none"
    return ClosureCheck(kind, locked, free, internal, idle, tol)
