"""The legs' closed forms at one full platform pose, per joint pattern, for the compiled
closure (issue #25 item 2): :meth:`gcasing.kinematics.legs.ClosedForm.place` (each leg's
``_LegSolver.candidates``, :mod:`gcasing.kinematics.legs_spatial`, from the pieces of
:mod:`gcasing.kinematics.legs_base`) written on 3-vectors (tuples) and small scratch
arrays with explicit loops, driven by tables (:func:`gcasing.engine.tree_plan.coded_closure`).
A pattern is a kind of leg, never a robot:

- :data:`UP`: ``U P`` to a sphere or ``U P U`` (UPS, UPU): two solutions, the base U's
  intermediate direction on either side of ω1 × ω2 (``U+``, ``U-``);
- :data:`RODS`: ``P`` then one ``SS`` rod a branch (Delta-linear): the slider's two roots
  under the first rod, each rod's first sphere by the minimal rotation;
- :data:`PARALLELOGRAM`: ``P R Pa R`` (Orthoglide): four solutions, ``2 g + r`` for the
  sign ``g`` of the two-axis subproblem and the slider's root ``r``;
- :data:`RRR`: ``R R R`` to a sphere, the first two axes meeting (Solo-12's legs, on the
  base or the platform): four solutions, ``2 g + r`` for the hip's subproblem-2 sign and
  the knee's subproblem-3 root;
- :data:`RPR`: planar ``R P R`` (3-RPR): the slider's two roots (``length±``);
- :data:`SPHERICAL`: ``R R R``, the axes through one point (spherical 3-RRR): two
  solutions, subproblem 2's signs (``elbow±``);
- :data:`PLANAR`: ``R R R``, the axes parallel (planar 3-RRR): two solutions ordered by
  the elbow's sign (``elbow±``);
- :data:`SMG`: ``R Pa Pa R`` (McGill SMG): the column's turn facing the platform pivot,
  then the two-link arm's two elbows (``elbow±``);
- :data:`RPS`, :data:`PRS`: ``R P`` and ``P R`` to a sphere, the slider normal to the R
  axis (3-RPS, 3-PRS): the slider's two roots (``slider±``).

Each leg's row of ``legs`` (L, 10) int: its pattern, its number of solutions K, of raw
values W a solution, of configuration columns C, its first column in ``columns``, its
working mode, its first parameter in ``parameters``, its first value and first flag in
a pose's solutions, and a pattern flag (a UPU's wrist; a Delta leg's rods). ``columns``
(C, 3) int: a column's configuration index, its raw value and whether it is an angle;
``column_weights`` (C, 2): its sign and its weight in the distance to the start
(``legs._Columns``). The planar, spherical and SMG patterns' kernels are
:mod:`gcasing.engine.planar_leg_kernels`, the shared pieces
:mod:`gcasing.engine.leg_pieces`. Plain Python here is the readable reference; numba
compiles it (:mod:`gcasing.engine.compiled`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine.leg_pieces import (
    along3,
    dot3,
    minus3,
    platform_point,
    product_into,
    quaternion_between_into,
    rotation_about_into,
    slider_under_sphere,
    subproblem1,
    subproblem2,
    subproblem3_spread,
    turn3,
    vec,
)
from gcasing.engine.planar_leg_kernels import planar_leg, rpr_leg, smg_leg, spherical_leg

IntArray = npt.NDArray[np.int64]

UP, RODS, PARALLELOGRAM, RRR, RPR, SPHERICAL, PLANAR, SMG, RPS, PRS = range(10)  # patterns

# Columns of a leg's row of ``legs``.
L_PATTERN, L_K, L_WIDTH, L_COLUMNS, L_COLUMN_AT, L_MODE = 0, 1, 2, 3, 4, 5
L_PARAMETERS, L_SOLUTION_AT, L_OK_AT, L_FLAG = 6, 7, 8, 9
LEG_ROW = 10
# Parameters of an UP leg: the base U's axes, the slider's, the base U's centre, the
# wrist centre at the reference, the leg's reference length, direction and sense, the
# geometry tolerance, the wrist U's axes.
UP_A1, UP_A2, UP_U, UP_BASE, UP_CENTRE, UP_LENGTH = 0, 3, 6, 9, 12, 15
UP_DIRECTION, UP_SENSE, UP_TOL, UP_B1, UP_B2, UP_SIZE = 16, 19, 20, 21, 24, 27
# Of a RODS leg: the slider's axis, then per rod its first sphere, its far sphere at the
# reference, the reference rod (far - first) and its length.
ROD_U, ROD_FIRST, ROD_POINT, ROD_FAR, ROD_REFERENCE, ROD_LENGTH, ROD_SIZE = 0, 3, 0, 3, 6, 9, 10
# Of a PARALLELOGRAM leg: the slider's axis, the first R's, the Pa's, its link, the last
# R's, the Pa's parent pivot, its child pivot at the reference, the link's length and a
# unit vector normal to the last R axis (``legs_base._rotation_angle_about``).
PA_U, PA_W, PA_V, PA_LINK, PA_LAST, PA_PIVOT, PA_CENTRE = 0, 3, 6, 9, 12, 15, 18
PA_LENGTH, PA_NORMAL, PA_SIZE = 21, 22, 25
# Of a RRR leg: the three axes, the hip (where the first two meet), a point of the knee
# axis, the foot at the reference (in the chain's frame), the attachment, then subproblem
# 3's constants: the reference angle from the foot to the hip about the knee, the two
# arms' lengths normal to the knee axis, and the knee axis' component of foot − hip.
RRR_A1, RRR_A2, RRR_A3, RRR_HIP, RRR_KNEE, RRR_FOOT, RRR_ATTACHMENT = 0, 3, 6, 9, 12, 15, 18
RRR_THETA0, RRR_NU, RRR_NV, RRR_ALONG, RRR_SIZE = 21, 22, 23, 24, 25
# Of a RPS or PRS leg: the R axis, the slider's, the R's point, the sphere centre at the
# reference (world), its arm from the R's point (RPS: normal to the R axis) and, for a
# PRS, the arm's length normal to the R axis.
RS_W, RS_U, RS_POINT, RS_CENTRE, RS_ARM, RS_REACH, RS_SIZE = 0, 3, 6, 9, 12, 15, 16


def up_leg(
    f: FloatArray, at: int, wrist: bool, relative: FloatArray, reference: FloatArray,
    pose: FloatArray, only: int, work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """An UP leg's two solutions (``legs_spatial._up_leg``): the slider by the distance of
    the two centres, the base U by subproblem 2 from the reference direction to the
    current one, a wrist U from ``(Rot(a1, θ1) Rot(a2, θ2))ᵀ R_rel`` (subproblem 1 twice).
    ``raw`` (2, W): θ1, θ2, s (then θ3, θ4); ``real`` (2,) (solution ``only`` alone
    unless it is -1); ``work`` (3, 3, 3) scratch."""
    a1, a2, base = vec(f, at + UP_A1), vec(f, at + UP_A2), vec(f, at + UP_BASE)
    v = minus3(platform_point(relative, reference, pose, vec(f, at + UP_CENTRE)), base)
    length = math.sqrt(dot3(v, v))
    ok_length = length > f[at + UP_TOL]
    s = (length - f[at + UP_LENGTH]) * f[at + UP_SENSE]
    size = length if ok_length else 1.0
    unit = (v[0] / size, v[1] / size, v[2] / size)
    direction = vec(f, at + UP_DIRECTION)
    for k in range(2):
        if only >= 0 and k != only:
            continue
        t1, t2, ok = subproblem2(a1, a2, direction, unit, 1.0 - 2.0 * k)
        raw[k, 0], raw[k, 1], raw[k, 2] = t1, t2, s
        real[k] = 1.0 if ok and ok_length else 0.0
        if not wrist:
            continue
        b1, b2 = vec(f, at + UP_B1), vec(f, at + UP_B2)
        rotation_about_into(a1, t1, work[0])
        rotation_about_into(a2, t2, work[1])
        product_into(work[0], work[1], work[2], False)
        product_into(work[2], relative, work[0], True)  # M = (Rot(a1) Rot(a2))ᵀ R_rel
        t3 = subproblem1(b1, b2, turn3(work[0], b2))
        rotation_about_into(b1, t3, work[1])
        mb1 = turn3(work[0], b1)
        back = (
            work[1, 0, 0] * mb1[0] + work[1, 1, 0] * mb1[1] + work[1, 2, 0] * mb1[2],
            work[1, 0, 1] * mb1[0] + work[1, 1, 1] * mb1[1] + work[1, 2, 1] * mb1[2],
            work[1, 0, 2] * mb1[0] + work[1, 1, 2] * mb1[1] + work[1, 2, 2] * mb1[2],
        )  # Rot(b1, θ3)ᵀ M b1
        raw[k, 3], raw[k, 4] = t3, subproblem1(b2, b1, back)


def rods_leg(
    f: FloatArray, at: int, rods: int, relative: FloatArray, reference: FloatArray,
    pose: FloatArray, only: int, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A slider's leg of ``rods`` SS rods (``legs_spatial._slider_rods``): its two roots
    under the first rod, then each rod's first sphere by the minimal rotation from its
    reference direction to ``B − A − s u``. ``raw`` (2, W): s, then a quaternion a rod."""
    u = vec(f, at + ROD_U)
    first = at + ROD_FIRST
    far0 = platform_point(relative, reference, pose, vec(f, first + ROD_FAR))
    for k in range(2):
        if only >= 0 and k != only:
            continue
        s, ok = slider_under_sphere(
            u, minus3(far0, vec(f, first + ROD_POINT)), f[first + ROD_LENGTH], 1.0 - 2.0 * k
        )
        raw[k, 0] = s
        real[k] = 1.0 if ok else 0.0
        for r in range(rods):
            rod = first + ROD_SIZE * r
            far = platform_point(relative, reference, pose, vec(f, rod + ROD_FAR))
            now = along3(minus3(far, vec(f, rod + ROD_POINT)), -s, u)
            quaternion_between_into(vec(f, rod + ROD_REFERENCE), now, raw, k, 1 + 4 * r)


def parallelogram_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    only: int, work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A ``P R Pa R`` leg's four solutions (``legs_spatial._slider_parallelogram``): the
    slider under the child pivot's sphere of the link's length, then ``Rot(w, θ) Rot(v,
    φ) link = offset − s u`` (subproblem 2), the last R's angle from ``Rot(w, θ)ᵀ R_rel``.
    ``raw`` (4, 4): s, θ, φ, θ_last; solution ``2 g + r``."""
    u, w, v = vec(f, at + PA_U), vec(f, at + PA_W), vec(f, at + PA_V)
    link, last = vec(f, at + PA_LINK), vec(f, at + PA_LAST)
    offset = minus3(
        platform_point(relative, reference, pose, vec(f, at + PA_CENTRE)), vec(f, at + PA_PIVOT)
    )
    x = vec(f, at + PA_NORMAL)
    for r in range(2):
        if only >= 0 and r != only % 2:
            continue
        s, ok_s = slider_under_sphere(u, offset, f[at + PA_LENGTH], 1.0 - 2.0 * r)
        y = along3(offset, -s, u)
        for g in range(2):
            k = 2 * g + r
            if only >= 0 and k != only:
                continue
            theta, phi, ok = subproblem2(w, v, link, y, 1.0 - 2.0 * g)
            rotation_about_into(w, theta, work[0])
            product_into(work[0], relative, work[1], True)  # Rot(w, θ)ᵀ R_rel
            raw[k, 0], raw[k, 1], raw[k, 2] = s, theta, phi
            raw[k, 3] = subproblem1(last, x, turn3(work[1], x))
            real[k] = 1.0 if ok and ok_s else 0.0


def rrr_leg(
    f: FloatArray, at: int, on_platform: bool, relative: FloatArray, reference: FloatArray,
    pose: FloatArray, platform: FloatArray, only: int, work: FloatArray, raw: FloatArray,
    real: FloatArray,
) -> None:  # fmt: skip
    """A ``R R R`` leg's four solutions (``legs_spatial._rrr_to_point``): the knee by
    subproblem 3 (the foot at the target's distance from the hip: θ0 ± acos((|u'|² +
    |v'|² − δ'²) / (2 |u'| |v'|)), ``legs_base._subproblem3``), then the hip's two angles
    by subproblem 2 from the turned foot to the target, both relative to the hip. The
    target: the attachment in the platform frame, ``R(pose)ᵀ (x − p)``, for a leg on the
    platform (``platform`` (3, 4) its placement), else the foot carried by the platform.
    ``raw`` (4, 3): θ1, θ2, knee; solution ``2 g + r``."""
    hip, knee_point, foot = vec(f, at + RRR_HIP), vec(f, at + RRR_KNEE), vec(f, at + RRR_FOOT)
    if on_platform:
        x = minus3(vec(f, at + RRR_ATTACHMENT), (pose[0], pose[1], pose[2]))
        target = (
            platform[0, 0] * x[0] + platform[1, 0] * x[1] + platform[2, 0] * x[2],
            platform[0, 1] * x[0] + platform[1, 1] * x[1] + platform[2, 1] * x[2],
            platform[0, 2] * x[0] + platform[1, 2] * x[1] + platform[2, 2] * x[2],
        )
    else:
        target = platform_point(relative, reference, pose, foot)
    d = minus3(target, hip)
    reach = math.sqrt(dot3(d, d))
    spread, ok_knee = subproblem3_spread(f[at + RRR_NU], f[at + RRR_NV], f[at + RRR_ALONG], reach)
    a1, a2, a3 = vec(f, at + RRR_A1), vec(f, at + RRR_A2), vec(f, at + RRR_A3)
    for r in range(2):
        if only >= 0 and r != only % 2:
            continue
        knee = f[at + RRR_THETA0] + spread if r == 0 else f[at + RRR_THETA0] - spread
        rotation_about_into(a3, knee, work[0])
        arm = turn3(work[0], minus3(foot, knee_point))
        turned = minus3(
            (knee_point[0] + arm[0], knee_point[1] + arm[1], knee_point[2] + arm[2]), hip
        )
        for g in range(2):
            k = 2 * g + r
            if only >= 0 and k != only:
                continue
            t1, t2, ok = subproblem2(a1, a2, turned, d, 1.0 - 2.0 * g)
            raw[k, 0], raw[k, 1], raw[k, 2] = t1, t2, knee
            real[k] = 1.0 if ok and ok_knee else 0.0


def sphere_leg(
    f: FloatArray, at: int, turned_first: bool, relative: FloatArray, reference: FloatArray,
    pose: FloatArray, only: int, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A ``R P`` (``turned_first``) or ``P R`` leg's two solutions to a sphere centre B,
    the slider normal to ω, in the plane normal to ω: RPS, the slider's line meets the
    circle of radius |(B − A)'| about the axis, θ by subproblem 1 from (B0 − A)' + s u
    (``legs_spatial._rps_leg``, ``legs_base._turned_slider``); PRS, the line meets the
    circle of the arm's length about B', θ from B0 − A to B − A − s u
    (``legs_spatial._prs_leg``). ``raw`` (2, 2): θ, s (RPS) or s, θ (PRS)."""
    w, u, arm = vec(f, at + RS_W), vec(f, at + RS_U), vec(f, at + RS_ARM)
    now = minus3(
        platform_point(relative, reference, pose, vec(f, at + RS_CENTRE)), vec(f, at + RS_POINT)
    )
    now_p = along3(now, -dot3(now, w), w)
    for k in range(2):
        if only >= 0 and k != only:
            continue
        if turned_first:
            reach = math.sqrt(dot3(now_p, now_p))
            s, ok = slider_under_sphere(u, (-arm[0], -arm[1], -arm[2]), reach, 1.0 - 2.0 * k)
            raw[k, 0], raw[k, 1] = subproblem1(w, along3(arm, s, u), now_p), s
        else:
            s, ok = slider_under_sphere(u, now_p, f[at + RS_REACH], 1.0 - 2.0 * k)
            raw[k, 0], raw[k, 1] = s, subproblem1(w, arm, along3(now, -s, u))
        real[k] = 1.0 if ok else 0.0


def place_legs(
    pose: FloatArray, platform: FloatArray, relative: FloatArray, reference: FloatArray,
    start: FloatArray,
    legs: IntArray, parameters: FloatArray, columns: IntArray, column_weights: FloatArray,
    every: bool, work: FloatArray, raw: FloatArray, real: FloatArray,
    q: FloatArray, solutions: FloatArray, solutions_ok: FloatArray,
) -> bool:  # fmt: skip
    """``start`` (nq,) with each leg placed in its working mode at the full platform pose
    ``pose`` (6,) (``platform`` its placement (3, 4), ``relative`` R(pose) R(reference)ᵀ),
    into ``q``; ``True`` where every
    leg reaches (:meth:`gcasing.kinematics.legs.ClosedForm.place`): a leg's angles are
    ``start``'s plus the difference wrapped to [-π, π) (``ClosedForm._nearest``), and a
    leg whose chosen solution is not real (or not finite) keeps ``start``'s values. Each
    leg's solutions (K, C), before wrapping, go to ``solutions`` and their reality to
    ``solutions_ok`` (``BatchSolution.solutions``); unless ``every``, only the working
    mode's is computed (the others NaN, not real), which is all ``ClosedForm.follows``
    reads."""
    for i in range(q.shape[0]):
        q[i] = start[i]
    reached = True
    for leg in range(legs.shape[0]):
        pattern, at = legs[leg, L_PATTERN], legs[leg, L_PARAMETERS]
        best = legs[leg, L_MODE]
        only = -1 if every else best
        if pattern == UP:
            wrist = legs[leg, L_FLAG] == 1
            up_leg(parameters, at, wrist, relative, reference, pose, only, work, raw, real)
        elif pattern == RODS:
            rods = legs[leg, L_FLAG]
            rods_leg(parameters, at, rods, relative, reference, pose, only, raw, real)
        elif pattern == PARALLELOGRAM:
            parallelogram_leg(parameters, at, relative, reference, pose, only, work, raw, real)
        elif pattern == RPR:
            rpr_leg(parameters, at, relative, reference, pose, only, work, raw, real)
        elif pattern == SPHERICAL:
            spherical_leg(parameters, at, relative, only, work, raw, real)
        elif pattern == PLANAR:
            planar_leg(parameters, at, relative, reference, pose, work, raw, real)
        elif pattern == SMG:
            smg_leg(parameters, at, relative, reference, pose, work, raw, real)
        elif pattern in (RPS, PRS):
            turned = pattern == RPS
            sphere_leg(parameters, at, turned, relative, reference, pose, only, raw, real)
        else:
            on_platform = legs[leg, L_FLAG] == 1
            rrr_leg(
                parameters, at, on_platform, relative, reference, pose, platform, only,
                work, raw, real,
            )  # fmt: skip
        n_k, n_c, first = legs[leg, L_K], legs[leg, L_COLUMNS], legs[leg, L_COLUMN_AT]
        out, out_ok = legs[leg, L_SOLUTION_AT], legs[leg, L_OK_AT]
        for k in range(n_k):
            computed = every or k == best
            solutions_ok[out_ok + k] = real[k] if computed else 0.0
            for c in range(n_c):
                value = raw[k, columns[first + c, 1]] * column_weights[first + c, 0]
                solutions[out + k * n_c + c] = value if computed else math.nan
        cost = 0.0
        for c in range(n_c):
            near = start[columns[first + c, 0]]
            value = solutions[out + best * n_c + c]
            if columns[first + c, 2]:
                value = near + (value - near + math.pi) % (2 * math.pi) - math.pi
            raw[best, c] = value  # the chosen solution, wrapped (its raw values are spent)
            cost += abs(value - near) * column_weights[first + c, 1]
        found = real[best] != 0.0 and math.isfinite(cost)
        reached = reached and found
        if found:
            for c in range(n_c):
                q[columns[first + c, 0]] = raw[best, c]
    return reached
