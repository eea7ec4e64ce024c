"""What an assembly at a pose is: the results of :class:`gcasing.kinematics.assembly.Kinematics`.

:class:`Assembly` is the mechanism assembled (or not) at a pose: the pose and the
configuration found, the residual, the accuracy, the working modes, the joint values;
:class:`ChainScrews` the joint screws of one branch's serial chain
(:class:`JointScrews` each joint's), direction first; :class:`PoseError` a pose
request that names unknown coordinates or joints, or lacks values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import GcasingError
from gcasing.model.robot import POSE_COORDINATES, Robot

__all__ = ["Assembly", "ChainScrews", "JointScrews", "PoseError"]


class PoseError(GcasingError, ValueError):
    """A pose request names unknown coordinates or joints, or lacks values."""


@dataclass(frozen=True)
class JointScrews:
    """Screws of one joint at an assembled configuration.

    ``screws`` has shape (k, 6), world frame, direction first; one row per
    velocity coordinate of the joint (an SS rod has three: its first sphere), and
    three for the spherical end of a branch (``joint == "<branch>:end"``).
    """

    joint: str
    type: str
    actuated: bool
    screws: FloatArray


@dataclass(frozen=True)
class ChainScrews:
    """The serial chain of one branch of a leg: its joints' screws, base to platform."""

    leg: str
    branch: str
    joints: tuple[JointScrews, ...]

    def stacked(self) -> FloatArray:
        """All screws of the chain, shape (n, 6)."""
        return np.vstack([j.screws for j in self.joints])


@dataclass(frozen=True)
class Assembly:
    """The mechanism assembled (or not) at a pose.

    Attributes
    ----------
    status
        ``"assembled"`` or ``"unreachable"``.
    pose
        Shape (6,): platform pose (x, y, z, rx, ry, rz) found (or last tried).
    q
        Configuration of the whole tree (:class:`gcasing.kinematics.tree.Tree`: quaternions
        (x, y, z, w) for spheres).
    residual
        Closure residual: the largest position error over the branches, or
        length scale × rotation error, in the robot's length unit.
    tolerance
        Residual accepted, in the robot's length unit.
    iterations
        Solver iterations used.
    joint_values
        Name → coordinates of every joint relative to the reference (rad or
        length; an S joint's is its rotation vector).
    chains
        Screws of every branch chain, in leg order.
    message
        Why an unreachable pose failed.
    accuracy
        Estimated error of the solved unknowns (column-scaled, dimensionless: about
        radians, or lengths over the length scale) — see ``docs/conventions.md``,
        "Accuracy of a verdict".
    nullity
        At a refined singular root, the dimension of the closure Jacobian's null
        space beyond the mechanism's structural one (idle motions); 0 otherwise.
    refinement
        ``"newton"`` (a regular root polished by Newton steps) or ``"singular root"``
        (converged on the augmented system of a singular solution).
    working_mode
        Empty, or a sentence when this assembly was asked to continue from a singular
        one and continuation and a solve from the reference disagreed (see
        :meth:`Kinematics.assemble`).
    closure_sigma
        The smallest singular value of the column-scaled closure Jacobian over its
        largest (structural null directions left out), before refinement: small near
        a constraint or leg singularity given by task coordinates.
    modes
        Per leg, the working mode the assembly is in (a name of its closed form's
        solutions, :mod:`gcasing.kinematics.legs`); ``None`` for a leg without a closed form.
        Empty when not assembled by :meth:`Kinematics.assemble`.
    """

    status: str
    pose: FloatArray
    q: FloatArray
    residual: float
    tolerance: float
    iterations: int
    joint_values: Mapping[str, tuple[float, ...]]
    chains: tuple[ChainScrews, ...] = field(default=())
    message: str = ""
    accuracy: float = 0.0
    nullity: int = 0
    refinement: str = ""
    working_mode: str = ""
    closure_sigma: float = 1.0
    modes: tuple[str | None, ...] = ()

    @property
    def ok(self) -> bool:
        """True when the pose was assembled."""
        return self.status == "assembled"

    def task(self, robot: Robot) -> dict[str, float]:
        """Task coordinates of the assembled pose."""
        return {name: float(self.pose[POSE_COORDINATES.index(name)]) for name in robot.task}
