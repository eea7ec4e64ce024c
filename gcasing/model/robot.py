"""A parallel manipulator as frozen data: robot, legs, branches, joints.

Geometry is given at the robot's *reference configuration*: every joint value
is zero and the platform is at the reference pose. Joint axes and points are in
world coordinates at that configuration (for a leg mounted on the platform, in
platform coordinates). Lengths are in the file's unit (``Robot.units``).

A leg is a chain of joints from its mount (the base, or the platform) to the
other body. It may split into branches that share the leg's joints: a
Delta-linear leg is one actuated slider (shared) carrying two rods (branches).
Each branch, read together with the shared joints, is a serial chain; the
paper's governing lines come from these chains (Sec. V.B).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from gcasing._arrays import FloatArray

__all__ = [
    "JOINT_COORDINATES",
    "MOTION_FIXES",
    "POSE_COORDINATES",
    "Branch",
    "Joint",
    "JointType",
    "Leg",
    "Robot",
    "angles_from_rotation",
    "is_angle",
    "rotation_from_pose",
    "rotations_about",
    "rotations_from_poses",
    "skews",
    "turning_axes",
]

POSE_COORDINATES = ("x", "y", "z", "rx", "ry", "rz")
"""Platform pose coordinates: position of the platform reference point and ZYX angles.

The orientation is ``R = Rz(rz) · Ry(ry) · Rx(rx)`` (radians)."""

MOTION_FIXES: dict[str, tuple[str, ...]] = {
    "general": (),
    "translational": ("rx", "ry", "rz"),
    "schoenflies": ("rx", "ry"),
    "planar": ("z", "rx", "ry"),
    "spherical": ("x", "y", "z"),
}
"""The pose coordinates each declared ``motion`` keeps at the reference's. With ``rx``
and ``ry`` fixed at ``rx0``, ``ry0``, ``R = Rz(rz) · Ry(ry0) · Rx(rx0)``: a Schönflies
platform turns about the base z axis only, a planar one (``z`` fixed too) moves in
the base xy plane; a spherical one keeps its reference point, turning about it."""


class JointType(enum.StrEnum):
    """Joint types, by the letters of the paper."""

    R = "R"
    """Revolute: one axis through a point."""
    P = "P"
    """Prismatic: sliding along an axis."""
    H = "H"
    """Helical: rotation about an axis with translation ``pitch`` per radian."""
    C = "C"
    """Cylindrical: rotation about and translation along one axis (R then P)."""
    U = "U"
    """Universal: two revolute axes through one point, the first fixed to the parent."""
    S = "S"
    """Spherical: three rotations about a point."""
    PA = "Pa"
    """Planar parallelogram (McGill SMG): the output link translates on a circle.

    Its revolute axes are along ``axis``; the links go from the parent pivot at
    ``point`` to the child pivot at ``point + link``. Twist ``[0; u × t]``
    (Sec. V.C), with ``t`` the current link vector."""
    SS = "SS"
    """Rod: a binary link with a spherical joint at each end; it transmits only a
    force along the rod. Centre of the first sphere at ``point``; the second is the
    branch's platform attachment, at distance ``length``."""


JOINT_COORDINATES = {
    JointType.R: 1,
    JointType.P: 1,
    JointType.H: 1,
    JointType.C: 2,
    JointType.U: 2,
    JointType.S: 3,
    JointType.PA: 1,
    JointType.SS: 3,
}
"""Number of velocity coordinates of each joint type.

An SS rod has three (the sphere at its first end; the spin about the rod is
one of them and is idle); the sphere at its far end is the branch's spherical
attachment, which adds three twists but no coordinate."""


def is_angle(kind: JointType, coordinate: int) -> bool:
    """Whether velocity coordinate ``coordinate`` of a joint of type ``kind`` turns (radians)
    rather than slides: all but a prismatic joint's and a cylindrical joint's second (R
    then P)."""
    return kind is not JointType.P and not (kind is JointType.C and coordinate == 1)


@dataclass(frozen=True)
class Joint:
    """One joint of a leg, at the reference configuration.

    Attributes
    ----------
    name
        Unique within the robot.
    type
        See :class:`JointType`.
    point
        Shape (3,): a point of the axis (R, H, C, U, Pa: first pivot), the centre
        (S, first sphere of SS), or the frame origin (P).
    axes
        Unit axes, shape (k, 3): one for R, P, H, C, Pa; two for U (the first
        fixed to the parent); none for S and SS.
    pitch
        Helical pitch, length per radian (H only).
    link
        Shape (3,), the parallelogram link vector from parent pivot to child pivot (Pa only).
    length
        Rod length (SS only).
    actuated
        Whether the joint is driven. A Pa or SS joint may be actuated as a whole.
    line
        Line of the description file that defines the joint, when known.
    """

    name: str
    type: JointType
    point: FloatArray
    axes: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    pitch: float = 0.0
    link: FloatArray | None = None
    length: float | None = None
    actuated: bool = False
    line: int | None = None

    @property
    def coordinates(self) -> int:
        """Number of velocity coordinates (see :data:`JOINT_COORDINATES`)."""
        return JOINT_COORDINATES[self.type]


@dataclass(frozen=True)
class Branch:
    """The end of a leg: joints after the leg's shared ones and the attachment.

    Attributes
    ----------
    name
        Unique within the leg.
    joints
        Joints of this branch alone, from the shared joints towards the far body.
    attachment
        Shape (3,): where the branch meets the far body, in that body's frame
        (the platform frame for a leg mounted on the base, the world frame for a
        leg mounted on the platform).
    spherical_end
        True when the branch meets the far body through a spherical joint at the
        attachment (always true for a branch ending with an SS rod): closure fixes
        the attachment point only, and three rotations about it join the screws.
        Otherwise closure fixes the whole frame.
    line
        Line of the description file, when known.
    """

    name: str
    joints: tuple[Joint, ...]
    attachment: FloatArray
    spherical_end: bool = False
    line: int | None = None


@dataclass(frozen=True)
class Leg:
    """A leg: shared joints from its mount, then one or more branches."""

    name: str
    joints: tuple[Joint, ...]
    branches: tuple[Branch, ...]
    mount: str = "base"
    source: str | None = None
    line: int | None = None
    mode: str | None = None
    """The working mode the description declares for this leg (a label of its closed
    form, :mod:`gcasing.kinematics.legs`), or ``None``: the reference configuration's."""

    def chains(self) -> tuple[tuple[Branch, tuple[Joint, ...]], ...]:
        """Each branch with its serial chain (shared joints, then the branch's own)."""
        return tuple((branch, self.joints + branch.joints) for branch in self.branches)

    def all_joints(self) -> tuple[Joint, ...]:
        """Every joint of the leg once: shared first, then each branch's."""
        return self.joints + tuple(j for b in self.branches for j in b.joints)


@dataclass(frozen=True)
class Robot:
    """A parallel manipulator.

    Attributes
    ----------
    name, source
        Display name and citation (paper, section, figure).
    units
        Unit of every length in the description (``"m"`` or ``"mm"``).
    task
        Independent task coordinates, a subset of :data:`POSE_COORDINATES` in that order.
    home
        Shape (6,): the platform pose (x, y, z, rx, ry, rz) at the home assembly.
        Task coordinates are taken from it when a pose leaves them out; the others
        are the starting guess of the closure solve.
    reference
        Shape (6,): the platform pose of the reference configuration, where every
        joint value is zero and the geometry of the file is given.
    legs
        The legs.
    length_scale
        A characteristic length of the robot, in ``units``, by which moments are
        divided to make screws dimensionless.
    path
        The description file, when loaded from one.
    motion
        The declared platform motion: ``"general"`` (none declared),
        ``"translational"`` (the platform keeps its reference orientation, so the
        task's translations fix the whole pose), ``"schoenflies"`` (it translates
        and turns about the base z axis only: ``rx`` and ``ry`` keep their reference
        values), ``"planar"`` (it moves in the base xy plane: ``z``, ``rx``, ``ry``
        keep theirs) or ``"spherical"`` (it turns about its reference point: ``x``,
        ``y``, ``z`` keep theirs), :data:`MOTION_FIXES`; checked at the home assembly
        by :class:`gcasing.verdict.analysis.Analyzer`
        (:func:`gcasing.verdict.motion.check_motion`).
    motion_line
        Line of the ``motion`` key in the description file, when known.
    """

    name: str
    source: str
    units: str
    task: tuple[str, ...]
    home: FloatArray
    reference: FloatArray
    legs: tuple[Leg, ...]
    length_scale: float
    path: str | None = None
    motion: str = "general"
    motion_line: int | None = None

    def free_pose(self) -> list[int]:
        """Indices in :data:`POSE_COORDINATES` of the pose coordinates the closure solves:
        neither task coordinates nor fixed by the declared ``motion``
        (:data:`MOTION_FIXES`: a translational platform keeps the reference
        orientation, a Schönflies one its reference ``rx`` and ``ry``, a planar one
        ``z``, ``rx``, ``ry``, a spherical one its reference point)."""
        fixed = set(self.task) | set(MOTION_FIXES[self.motion])
        return [k for k, name in enumerate(POSE_COORDINATES) if name not in fixed]

    def joints(self) -> tuple[Joint, ...]:
        """Every joint of the robot once, leg by leg."""
        return tuple(j for leg in self.legs for j in leg.all_joints())

    def actuated_joints(self) -> tuple[Joint, ...]:
        """The actuated joints, leg by leg."""
        return tuple(j for j in self.joints() if j.actuated)

    def home_task(self) -> dict[str, float]:
        """The task coordinates of the home pose."""
        return {name: float(self.home[POSE_COORDINATES.index(name)]) for name in self.task}


def rotation_from_pose(pose: FloatArray) -> FloatArray:
    """Rotation ``Rz(rz) Ry(ry) Rx(rx)`` of a pose (x, y, z, rx, ry, rz).

    Examples
    --------
    >>> R = rotation_from_pose(np.array([0, 0, 0, 0, 0, np.pi / 2]))
    >>> np.round(R @ [1, 0, 0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    rotation: FloatArray = rotations_from_poses(np.asarray(pose, dtype=float)[None])[0]
    return rotation


def rotations_from_poses(poses: FloatArray) -> FloatArray:
    """Rotations ``Rz(rz) · Ry(ry) · Rx(rx)`` (N, 3, 3) of poses (N, 6).

    Examples
    --------
    >>> R = rotations_from_poses(np.array([[0, 0, 0, 0, 0, np.pi / 2]]))[0]
    >>> np.round(R @ [1, 0, 0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    about = rotations_about(_EYE, poses[:, 3:])  # (N, 3, 3, 3): Rx(rx), Ry(ry), Rz(rz)
    return np.asarray(about[:, 2] @ about[:, 1] @ about[:, 0], dtype=float)


def pose_twists(pose: FloatArray, origin: FloatArray) -> FloatArray:
    """The platform twists (N, 6, 6) (direction; moment about ``origin`` (N, 3)) of unit
    rates of the pose coordinates x, y, z, rx, ry, rz at poses (N, 6): a translation
    ``(0; e)``, a rotation ``(a; (p − o) × a)`` about the platform point p, about the
    axis ``a`` of :func:`turning_axes`.

    Examples
    --------
    >>> t = pose_twists(np.array([[1.0, 0, 0, 0, 0, 0]]), np.zeros((1, 3)))[0]
    >>> t[5].tolist()  # rz: about e_z through (1, 0, 0)
    [0.0, 0.0, 1.0, 0.0, -1.0, 0.0]
    """
    n = pose.shape[0]
    axes = turning_axes(rotations_from_poses(pose), pose[:, 5])
    out = np.zeros((n, 6, 6))
    out[:, :3, 3:] = np.eye(3)
    out[:, 3:, :3] = axes
    out[:, 3:, 3:] = np.cross((pose[:, :3] - origin)[:, None, :], axes)
    return out


def turning_axes(rotations: FloatArray, rz: FloatArray) -> FloatArray:
    """The world axes (N, 3, 3), one a row, each pose angle of ``R = Rz Ry Rx`` turns
    about, for rotations (N, 3, 3) and their ``rz`` (N,): a_rx = Rz Ry e_x (R's first
    column), a_ry = Rz e_y, a_rz = e_z (∂R/∂r_k = [a_k]× R).

    Examples
    --------
    >>> R = rotations_from_poses(np.array([[0, 0, 0, 0, 0, np.pi / 2]]))
    >>> np.round(turning_axes(R, np.array([np.pi / 2]))[0], 12).tolist()
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    zero = np.zeros_like(rz)
    a_ry = np.stack([-np.sin(rz), np.cos(rz), zero], axis=-1)
    a_rz = np.stack([zero, zero, zero + 1.0], axis=-1)
    return np.stack([rotations[:, :, 0], a_ry, a_rz], axis=1)


def rotations_about(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rotations about unit axes ``axis`` (shape (..., 3)) by ``angle`` (shape (...)),
    broadcast against each other, by Rodrigues' formula: shape (..., 3, 3).

    Examples
    --------
    >>> R = rotations_about(np.array([0.0, 0.0, 1.0]), np.array([np.pi / 2]))[0]
    >>> np.round(R @ [1, 0, 0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    # R = cos θ I + sin θ [a]x + (1 - cos θ) a aᵀ, a few array operations on whole stacks.
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    skew = skews(axis)
    outer = axis[..., :, None] * axis[..., None, :]
    return np.asarray(c * _EYE + s * skew + (1.0 - c) * outer, dtype=float)


def skews(vectors: FloatArray) -> FloatArray:
    """Cross-product matrices ``[v]x`` (..., 3, 3) of vectors (..., 3): ``[v]x u = v × u``.

    Examples
    --------
    >>> skews(np.array([1.0, 2.0, 3.0])) @ [0.0, 0.0, 1.0]
    array([ 2., -1.,  0.])
    """
    return np.asarray(vectors[..., _SKEW_INDEX] * _SKEW_SIGN, dtype=float)


_SKEW_INDEX = np.array([[0, 2, 1], [2, 0, 0], [1, 0, 0]])
_SKEW_SIGN = np.array([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]])
_EYE = np.eye(3)


def angles_from_rotation(R: FloatArray) -> tuple[float, float, float]:
    """Angles ``(rx, ry, rz)`` with ``Rz(rz) Ry(ry) Rx(rx) = R``: the inverse of
    :func:`rotation_from_pose` for ``|ry| < π/2`` (at ``|ry| = π/2`` only ``rz ± rx``
    is defined).

    Examples
    --------
    >>> pose = np.array([0, 0, 0, 0.1, -0.2, 0.3])
    >>> np.round(angles_from_rotation(rotation_from_pose(pose)), 12).tolist()
    [0.1, -0.2, 0.3]
    """
    ry = float(np.arctan2(-R[2, 0], np.hypot(R[2, 1], R[2, 2])))
    return float(np.arctan2(R[2, 1], R[2, 2])), ry, float(np.arctan2(R[1, 0], R[0, 0]))
