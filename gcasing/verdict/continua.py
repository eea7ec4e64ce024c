"""Continua of assemblies: a leg that moves with the platform fixed, at one pose.

Where a leg's platform pivot lies on the axis of its base revolute joint (the McGill
SMG's R1p on the axis of R1b), the whole leg turns about that axis while the platform
stays where it is: the closure has a one-parameter family of solutions at that one
pose. Every wrench of the leg turns with it, so the determinant, the σ-ratio and the
class conditions differ from one member of the family to the next; a solve returns one
member, which one depending on where it started. Such a pose is a leg singularity of
its own kind (docs/conventions.md, "Continua of assemblies").

Found at an assembled configuration, leg by leg: the closure Jacobian in the leg's
joint coordinates alone (the platform and the other legs fixed) has more null
directions than at the reference configuration (its structural ones: an SS rod's idle
spin), and a finite step along them closes again (:func:`free_motions`). A serial
singularity at the boundary of a leg's reach has the extra null direction too, but
there the family is a single point: a step along it does not close.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.robot import JointType

__all__ = ["FINITE_STEP", "FreeMotion", "free_motions"]

FINITE_STEP = 0.1
"""The step along a leg's extra null directions (column-scaled unknowns: about radians,
or lengths over the length scale) after which the closure must close again for the
motion to be finite."""

_CLOSED = 1e-12  # scaled closure residual of a member of the family
_MOVING = 1e-6  # a joint moves when its share of the motion is at least this
_ITERATIONS = 20


@dataclass(frozen=True)
class FreeMotion:
    """A finite motion of one leg's joints with the platform fixed.

    Attributes
    ----------
    leg
        The leg.
    joints
        The joints that move, base to platform.
    axis_joint
        When the leg turns as a rigid body about the axis of its first joint (every
        joint between it and the platform end still), that joint; else ``None``.
    dimension
        The dimension of the family (beyond the leg's structural idle motions).
    words
        A sentence naming the motion.
    """

    leg: str
    joints: tuple[str, ...]
    axis_joint: str | None
    dimension: int
    words: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "leg": self.leg,
            "joints": list(self.joints),
            "axis_joint": self.axis_joint,
            "dimension": self.dimension,
            "words": self.words,
        }


def free_motions(kinematics: Kinematics, assembly: Assembly, tol: float) -> tuple[FreeMotion, ...]:
    """The legs of ``assembly`` that move with the platform fixed beyond their structural
    idle motions, each along a finite family (module docstring).

    ``tol``: relative singular-value threshold of the column-scaled closure Jacobian in
    the leg's coordinates (the verdict's rank tolerance, or its accuracy).

    Examples
    --------
    >>> from gcasing.model.loader import load
    >>> kinematics = Kinematics(load("robots/mcgill-smg.yaml"))
    >>> free_motions(kinematics, kinematics.assemble({"x": -0.1, "y": 0.0}), 1e-9)
    ()
    >>> coaxial = kinematics.assemble({"x": -0.15, "y": 0.0})  # R1p on the axis of R1b
    >>> [(m.leg, m.joints, m.axis_joint) for m in free_motions(kinematics, coaxial, 1e-9)]
    [('leg1', ('R1b', 'R1p'), 'R1b')]
    """
    if not assembly.ok:
        return ()
    out = []
    every = range(kinematics.n_coordinates)
    for leg in kinematics.robot.legs:
        joints = _leg_joints(kinematics, leg.name)
        columns = sorted({c for mj in joints for c in mj.columns})
        if not columns:
            continue
        fixed = [c for c in every if c not in set(columns)]
        structural = kinematics.structural_nullity([], fixed)
        null, norms = _null_space(kinematics, assembly, columns, tol)
        extra = null.shape[1] - structural
        if extra <= 0 or not _finite(kinematics, assembly, columns, null, norms):
            continue
        out.append(_described(kinematics, leg.name, joints, columns, null, extra))
    return tuple(out)


def _leg_joints(kinematics: Kinematics, leg: str) -> list[Any]:
    """The model joints of ``leg`` in tree order (base to platform, branch by branch)."""
    seen: dict[str, Any] = {}
    for tip in kinematics.tips:
        if tip.leg == leg:
            for mj in tip.joints:
                seen.setdefault(mj.joint.name, mj)
    return list(seen.values())


def _null_space(
    kinematics: Kinematics, assembly: Assembly, columns: list[int], tol: float
) -> tuple[FloatArray, FloatArray]:
    """The null directions (column-scaled, as columns) of the closure Jacobian in the
    leg's ``columns``, the platform fixed, and the column norms."""
    scaled, norms = kinematics._scaled_jacobian(assembly.q, assembly.pose, [], columns)
    _, sigma, vt = np.linalg.svd(scaled, full_matrices=True)
    padded = np.zeros(len(columns))
    padded[: sigma.size] = sigma[: len(columns)]
    rank = int(np.sum(padded > tol * max(float(padded[0]), 1e-300)))
    return np.asarray(vt[rank:].T), norms


def _finite(
    kinematics: Kinematics,
    assembly: Assembly,
    columns: list[int],
    null: FloatArray,
    norms: FloatArray,
) -> bool:
    """Whether a step of ``FINITE_STEP`` along a generic direction of ``null`` closes
    again by Gauss–Newton steps normal to ``null`` (the platform fixed): the leg's
    solutions at this pose form a family of that dimension, not a single point."""
    weights = np.sqrt(np.arange(2.0, 2.0 + null.shape[1]))  # a fixed generic combination
    direction = null @ (weights / np.linalg.norm(weights))
    q, pose = kinematics._moved(
        assembly.q, assembly.pose, FINITE_STEP * direction / norms, [], columns
    )
    normal = np.eye(len(columns)) - null @ null.T
    for _ in range(_ITERATIONS):
        r = kinematics.residual(q, pose)
        if np.max(np.abs(r), initial=0.0) <= _CLOSED:
            return True
        J = kinematics._closure_jacobian(q, pose, [], columns) / norms
        step = -normal @ (np.linalg.pinv(J @ normal, rcond=1e-10) @ r)
        if np.linalg.norm(step) > FINITE_STEP:
            return False  # it would move as far as the step: not this family's member
        q, pose = kinematics._moved(q, pose, step / norms, [], columns)
    return bool(np.max(np.abs(kinematics.residual(q, pose)), initial=0.0) <= _CLOSED)


def _described(
    kinematics: Kinematics,
    leg: str,
    joints: list[Any],
    columns: list[int],
    null: FloatArray,
    extra: int,
) -> FreeMotion:
    """The motion in words: which joints move (an SS rod's idle spin left out), and,
    when only the leg's first joint and its platform end move, the turn about it."""
    share = np.zeros(len(joints))
    # The idle spins: combinations of the null directions supported on SS joints only.
    spins = [
        i
        for i, c in enumerate(columns)
        if any(mj.joint.type is JointType.SS and c in mj.columns for mj in joints)
    ]
    others = [i for i in range(len(columns)) if i not in spins]
    motion = null
    if spins and others:
        _, sigma, vt = np.linalg.svd(null[others], full_matrices=True)
        kept = int(np.sum(sigma > 1e-8 * max(float(sigma[0]) if sigma.size else 0.0, 1e-300)))
        motion = null @ vt[:kept].T  # the null directions not idle
    for k, mj in enumerate(joints):
        rows = [columns.index(c) for c in mj.columns]
        share[k] = float(np.linalg.norm(motion[rows])) if rows else 0.0
    moving = [k for k in range(len(joints)) if share[k] >= _MOVING * max(share.max(), 1e-300)]
    names = tuple(joints[k].joint.name for k in moving)
    first = joints[0].joint
    turn = (
        moving
        and moving[0] == 0
        and first.type is JointType.R
        and len(moving) >= 2
        and moving == [0, *range(moving[1], moving[-1] + 1)]
        and moving[-1] == len(joints) - 1
    )
    family = "a one-parameter family" if extra == 1 else f"a {extra}-parameter family"
    if turn:
        words = (
            f"{leg} turns freely about the axis of {first.name} (its platform pivot is on "
            f"that axis): joints {', '.join(names)} move with the platform fixed, {family} "
            "of assemblies at this pose"
        )
    else:
        words = (
            f"{leg} moves freely with the platform fixed: joints {', '.join(names)} move, "
            f"{family} of assemblies at this pose"
        )
    return FreeMotion(leg, names, first.name if turn else None, extra, words)
