"""A robot's declared ``motion`` checked against the wrenches of its home assembly.

A couple ``[0; n]`` forbids the platform to rotate about ``n``, a constraint force to
translate along its line (Sec. III of Kanaan et al.): the platform's feasible twists are
those reciprocal to every leg's constraint wrench (:func:`feasible_twists`), and they
must lie in the twist space the declaration allows (:func:`motion_twists`; equal to it
for ``translational`` and ``schoenflies``), else :func:`check_motion` names what the
wrenches are (docs/conventions.md, "Declared motion check").
"""

from __future__ import annotations

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError
from gcasing.model.robot import MOTION_FIXES, POSE_COORDINATES, Robot, pose_twists
from gcasing.verdict.lines import normalised_rows
from gcasing.verdict.results import Verdict, Wrench

__all__ = ["check_motion", "feasible_twists", "motion_twists"]


_MOTION_RANK_TOL = 1e-6  # relative singular value of the couple axes counted in their rank


def motion_twists(robot: Robot) -> FloatArray:
    """An orthonormal basis (d, 6) of the platform twists the declared ``motion`` allows,
    in the coordinates (L ω, v) with v the velocity of the platform's reference point
    and L the length scale: the twists of unit rates of the pose coordinates the motion
    leaves (:data:`gcasing.model.robot.MOTION_FIXES`) at the reference pose
    (:func:`gcasing.model.robot.pose_twists`: a translation (0, e_i), a turn about the axis
    its angle turns about). Planar: ωx = ωy = v_z = 0; spherical: v = 0."""
    fixed = MOTION_FIXES[robot.motion]
    twists = pose_twists(robot.reference[None], robot.reference[None, :3])[0]  # (ω; v at p)
    rows = [k for k, name in enumerate(POSE_COORDINATES) if name not in fixed]
    if not rows:
        return np.zeros((0, 6))
    scaled = np.concatenate([twists[rows, :3] * robot.length_scale, twists[rows, 3:]], axis=1)
    basis, _ = np.linalg.qr(scaled.T)
    return np.asarray(basis.T, dtype=float)


def feasible_twists(verdict: Verdict, length_scale: float) -> FloatArray:
    """An orthonormal basis (f, 6) of the platform twists reciprocal to every leg's
    constraint wrench (what the legs let the platform do with the actuators free), in
    the coordinates of :func:`motion_twists` about ``verdict.origin`` (relative singular
    values of the unit wrench rows below ``1e-6`` are taken as zero)."""
    rows = np.array([w.screw for leg in verdict.legs for w in leg.constraint]).reshape(-1, 6)
    if not len(rows):
        return np.eye(6)
    unit = normalised_rows(rows, verdict.origin, length_scale)  # (f; m about origin / L)
    # (f; m/L) · (v; L ω) is the reciprocal product f·v + m·ω.
    acting = np.concatenate([unit[:, 3:], unit[:, :3]], axis=1)
    _, sigma, vt = np.linalg.svd(acting)
    rank = int(np.sum(sigma > _MOTION_RANK_TOL * max(1.0, float(sigma[0]))))
    return np.asarray(vt[rank:], dtype=float)


def check_motion(robot: Robot, verdict: Verdict) -> None:
    """Check a robot's declared ``motion`` against the verdict of its home assembly.

    The platform's feasible twists, reciprocal to every leg's constraint wrench
    (:func:`feasible_twists`; a couple [0; n] forbids rotation about n, a constraint
    force translation along its line, Sec. III of Kanaan et al.), must lie in the
    motion's twist space (:func:`motion_twists`): the declaration fixes those pose
    coordinates, which only holds if the legs allow no rate of them. ``planar`` and
    ``spherical`` ask that only (a five-bar whose platform is its first leg's distal
    link has a plane of twists inside the planar three). ``translational`` and
    ``schoenflies`` state the whole motion, and ask the two spaces to be equal: the
    legs' constraint wrenches are couples only, of rank 3 (translational), or of rank 2
    and every one normal to the base z axis (Schönflies: the platform can turn about z
    and about no other axis, and translate freely).

    Raises
    ------
    gcasing.errors.DescriptionError
        naming the file, the ``motion`` key and what the wrenches are.
    """
    if robot.motion == "general":
        return
    allowed = motion_twists(robot)
    feasible = feasible_twists(verdict, robot.length_scale)
    outside = feasible - (feasible @ allowed.T) @ allowed  # (f, 6)
    gaps = np.linalg.norm(outside, axis=1)
    contained = not gaps.size or float(np.max(gaps)) <= _MOTION_RANK_TOL
    exact = robot.motion in ("translational", "schoenflies")
    if contained and (not exact or len(feasible) == len(allowed)):
        return
    constraint = [w for leg in verdict.legs for w in leg.constraint]
    kinds = {
        kind: sum(w.type == kind for w in constraint) for kind in ("couple", "force", "screw")
    }
    found = ", ".join(f"{n} {kind}{'s' if n != 1 else ''}" for kind, n in kinds.items() if n)
    if exact:
        detail = _couples_detail(robot.motion, constraint)
    else:
        # The witness: the feasible twist farthest from the motion's, at the reference point
        # (unit in (L ω, v); components below the rank tolerance shown as 0).
        worst = feasible[int(np.argmax(gaps))]
        worst = np.where(np.abs(worst) > _MOTION_RANK_TOL, worst, 0.0) + 0.0
        omega, v = worst[:3] / robot.length_scale, worst[3:]
        needs = (
            "every feasible twist with ωx = ωy = vz = 0"
            if robot.motion == "planar"
            else "every feasible twist a rotation about the platform's reference point"
        )
        detail = (
            f"they let the platform move by ω = ({', '.join(f'{x:.3g}' for x in omega)}), "
            f"v = ({', '.join(f'{x:.3g}' for x in v)}) at its reference point; "
            f"{robot.motion} needs {needs}"
        )
    raise DescriptionError(
        f"{robot.motion!r}, but at the home assembly the legs' constraint wrenches are "
        f"{found or 'none'} ({detail})",
        file=robot.path,
        line=robot.motion_line,
        element="motion",
    )


def _couples_detail(motion: str, constraint: list[Wrench]) -> str:
    """What a translational or Schönflies declaration needs of the legs' couples, and what
    they are: their rank, and (Schönflies) how many are tilted out of the base plane."""
    couples = np.array([w.direction for w in constraint if w.type == "couple"]).reshape(-1, 3)
    sigma = np.linalg.svd(couples, compute_uv=False) if len(couples) else np.zeros(0)
    rank = int(np.sum(sigma > _MOTION_RANK_TOL * max(1.0, float(sigma[0]) if sigma.size else 0.0)))
    if motion == "translational":
        return f"couples of rank {rank}; translational needs couples of rank 3 and no force"
    # Unit axes: one tilted out of the base plane turns the platform about x or y.
    tilted = int(np.sum(np.abs(couples[:, 2]) > _MOTION_RANK_TOL))
    return (
        f"couples of rank {rank}, {tilted} not normal to z; schoenflies needs couples "
        "of rank 2, all normal to z, and no force"
    )
