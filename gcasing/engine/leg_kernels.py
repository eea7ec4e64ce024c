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
  then the two-link arm's two elbows (``elbow±``).

Each leg's row of ``legs`` (L, 10) int: its pattern, its number of solutions K, of raw
values W a solution, of configuration columns C, its first column in ``columns``, its
working mode, its first parameter in ``parameters``, its first value and first flag in
a pose's solutions, and a pattern flag (a UPU's wrist; a Delta leg's rods). ``columns``
(C, 3) int: a column's configuration index, its raw value and whether it is an angle;
``column_weights`` (C, 2): its sign and its weight in the distance to the start
(``legs._Columns``). Plain Python here is the readable reference; numba compiles it
(:mod:`gcasing.engine.compiled`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray

IntArray = npt.NDArray[np.int64]
Vector = tuple[float, float, float]

UP, RODS, PARALLELOGRAM, RRR, RPR, SPHERICAL, PLANAR, SMG = 0, 1, 2, 3, 4, 5, 6, 7  # patterns
ROOT_TOL = 1e-12  # gcasing.kinematics.legs_base._ROOT_TOL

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
# Of a RPR leg: the R axis, the slider's, the base R's point, the top R's point at the
# reference, its arm normal to the R axis, the top R's axis and a unit normal to it.
RPR_W, RPR_U, RPR_BASE, RPR_TOP, RPR_ARM, RPR_LAST, RPR_NORMAL, RPR_SIZE = (
    0, 3, 6, 9, 12, 15, 18, 21
)  # fmt: skip
# Of a SPHERICAL leg: its three axes and a unit normal to the last.
SP_A1, SP_A2, SP_A3, SP_NORMAL, SP_SIZE = 0, 3, 6, 9, 12
# Of a PLANAR leg: the first axis, the second's, the three axis points at the reference
# (base, elbow, tip), the last axis and a unit normal to it, then subproblem 3's
# constants about the second axis (as RRR_THETA0 ...: from the tip to the base).
PL_W, PL_A2, PL_BASE, PL_ELBOW, PL_TIP, PL_LAST, PL_NORMAL = 0, 3, 6, 9, 12, 15, 18
PL_THETA0, PL_NU, PL_NV, PL_ALONG, PL_SIZE = 21, 22, 23, 24, 25
# Of a SMG leg: the column's axis, the parallelograms', their links, the top R's point
# at the reference, the column's point, the fixed offset c, u normal to the column, the
# leg plane's side, the top R's axis and a unit normal to it; then the geometry
# tolerance, the links' lengths normal to u, u · c, u · ω and |u normal to ω|.
SMG_W, SMG_U, SMG_T1, SMG_T2, SMG_TOP, SMG_COLUMN, SMG_OFFSET = 0, 3, 6, 9, 12, 15, 18
SMG_UH, SMG_SIDE, SMG_LAST, SMG_NORMAL, SMG_TOL, SMG_L1, SMG_L2 = 21, 24, 27, 30, 33, 34, 35
SMG_UO, SMG_UW, SMG_UHN, SMG_SIZE = 36, 37, 38, 39


def vec(f: FloatArray, at: int) -> Vector:
    """``f[at : at + 3]`` as a 3-vector."""
    return (f[at], f[at + 1], f[at + 2])


def dot3(a: Vector, b: Vector) -> float:
    """a · b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a: Vector, b: Vector) -> Vector:
    """a × b (``gcasing._arrays.cross``)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def minus3(a: Vector, b: Vector) -> Vector:
    """a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def along3(a: Vector, s: float, b: Vector) -> Vector:
    """a + s b."""
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


def turn3(R: FloatArray, v: Vector) -> Vector:
    """R v for a rotation (3, 3)."""
    return (
        R[0, 0] * v[0] + R[0, 1] * v[1] + R[0, 2] * v[2],
        R[1, 0] * v[0] + R[1, 1] * v[1] + R[1, 2] * v[2],
        R[2, 0] * v[0] + R[2, 1] * v[1] + R[2, 2] * v[2],
    )


def rotation_about_into(axis: Vector, angle: float, out: FloatArray) -> None:
    """``Rot(axis, angle)`` (3, 3) into ``out``: ``c I + s [a]x + (1 - c) a aᵀ``
    (:func:`gcasing.model.robot.rotations_about`)."""
    c, s = math.cos(angle), math.sin(angle)
    a0, a1, a2 = axis
    d = 1.0 - c
    out[0, 0] = c + s * 0.0 + d * (a0 * a0)
    out[0, 1] = 0.0 + s * -a2 + d * (a0 * a1)
    out[0, 2] = 0.0 + s * a1 + d * (a0 * a2)
    out[1, 0] = 0.0 + s * a2 + d * (a1 * a0)
    out[1, 1] = c + s * 0.0 + d * (a1 * a1)
    out[1, 2] = 0.0 + s * -a0 + d * (a1 * a2)
    out[2, 0] = 0.0 + s * -a1 + d * (a2 * a0)
    out[2, 1] = 0.0 + s * a0 + d * (a2 * a1)
    out[2, 2] = c + s * 0.0 + d * (a2 * a2)


def product_into(A: FloatArray, B: FloatArray, out: FloatArray, transpose_a: bool) -> None:
    """``A B`` (or ``Aᵀ B``) of 3 × 3 matrices into ``out`` (not ``A`` nor ``B``)."""
    for i in range(3):
        for k in range(3):
            total = 0.0
            for m in range(3):
                total += (A[m, i] if transpose_a else A[i, m]) * B[m, k]
            out[i, k] = total


def platform_point(
    relative: FloatArray, reference: FloatArray, pose: FloatArray, x: Vector
) -> Vector:
    """Where a world point ``x`` of the platform at the reference goes at ``pose``:
    ``R_rel (x - p_ref) + p`` (``legs_base._Platform.point``)."""
    moved = turn3(relative, (x[0] - reference[0], x[1] - reference[1], x[2] - reference[2]))
    return (moved[0] + pose[0], moved[1] + pose[1], moved[2] + pose[2])


def subproblem1(axis: Vector, u: Vector, v: Vector) -> float:
    """θ with ``Rot(axis, θ) u = v``: Paden–Kahan subproblem 1
    (``legs_base._subproblem1``), ``atan2(ω · (u' × v'), u' · v')``."""
    ua, va = dot3(u, axis), dot3(v, axis)
    u_p = (u[0] - ua * axis[0], u[1] - ua * axis[1], u[2] - ua * axis[2])
    v_p = (v[0] - va * axis[0], v[1] - va * axis[1], v[2] - va * axis[2])
    return math.atan2(dot3(axis, cross3(u_p, v_p)), dot3(u_p, v_p))


def subproblem2(
    first: Vector, second: Vector, p: Vector, q: Vector, sign: float
) -> tuple[float, float, bool]:
    """``(θ1, θ2, ok)`` with ``Rot(first, θ1) Rot(second, θ2) p = q``, the solution of
    ``sign`` (+1 or -1: the intermediate point on that side of ω1 × ω2): Paden–Kahan
    subproblem 2 (``legs_base._subproblem2``)."""
    c = dot3(first, second)
    normal = cross3(first, second)
    den = c * c - 1.0
    alpha = (c * dot3(second, p) - dot3(first, q)) / den
    beta = (c * dot3(first, q) - dot3(second, p)) / den
    pp = dot3(p, p)
    gamma2 = (pp - alpha**2 - beta**2 - 2 * alpha * beta * c) / dot3(normal, normal)
    ok = gamma2 >= -ROOT_TOL * max(pp, 1.0)
    gamma = math.sqrt(max(gamma2, 0.0)) * sign
    z = (
        alpha * first[0] + beta * second[0] + gamma * normal[0],
        alpha * first[1] + beta * second[1] + gamma * normal[1],
        alpha * first[2] + beta * second[2] + gamma * normal[2],
    )
    return subproblem1(first, z, q), subproblem1(second, p, z), ok


def slider_under_sphere(
    axis: Vector, offset: Vector, length: float, sign: float
) -> tuple[float, bool]:
    """The slider value ``s = a·D ± √((a·D)² − |D|² + L²)`` (``sign``) at which
    ``|offset − s·axis| = length``, and whether it is real
    (``legs_base._slider_under_sphere``)."""
    along = dot3(offset, axis)
    disc = along**2 - dot3(offset, offset) + length**2
    return along + sign * math.sqrt(max(disc, 0.0)), disc >= -ROOT_TOL * length**2


def subproblem3_spread(nu: float, nv: float, along: float, distance: float) -> tuple[float, bool]:
    """Paden–Kahan subproblem 3's spread ``acos((|u'|² + |v'|² − δ'²) / (2 |u'| |v'|))``,
    δ'² = δ² − along², and whether it is real (``legs_base._subproblem3``; the solutions
    are θ0 ± the spread)."""
    cosine = (nu**2 + nv**2 - (distance**2 - along**2)) / (2 * nu * nv)
    return math.acos(min(max(cosine, -1.0), 1.0)), abs(cosine) <= 1.0 + ROOT_TOL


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


def quaternion_between_into(a: Vector, b: Vector, raw: FloatArray, k: int, at: int) -> None:
    """The minimal rotation taking direction ``a`` to ``b``, a unit quaternion (x, y, z, w)
    into ``raw[k, at : at + 4]``: ∝ (a × b, |a||b| + a·b)
    (``legs_base._quaternion_between``)."""
    axis = cross3(a, b)
    w = math.sqrt(dot3(a, a)) * math.sqrt(dot3(b, b)) + dot3(a, b)
    size = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2 + w**2)
    raw[k, at], raw[k, at + 1], raw[k, at + 2] = axis[0] / size, axis[1] / size, axis[2] / size
    raw[k, at + 3] = w / size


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


def angle_about(axis: Vector, normal: Vector, rest: FloatArray) -> float:
    """The angle θ of a rotation ``rest`` (3, 3) taken as ``Rot(axis, θ)``: subproblem 1 on
    ``normal`` (a unit vector normal to the axis; ``legs_base._rotation_angle_about``)."""
    return subproblem1(axis, normal, turn3(rest, normal))


def rpr_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    only: int, work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A planar ``R P R`` leg's two solutions (``legs_planar._rpr_leg``): in the plane
    normal to ω, the slider's line meets the circle of the top pivot's distance about the
    R axis (``legs_base._turned_slider``), θ by subproblem 1, the top R's angle from
    ``Rot(ω, θ)ᵀ R_rel``. ``raw`` (2, 3): θ, s, θ_top."""
    w, u, arm = vec(f, at + RPR_W), vec(f, at + RPR_U), vec(f, at + RPR_ARM)
    now = minus3(
        platform_point(relative, reference, pose, vec(f, at + RPR_TOP)), vec(f, at + RPR_BASE)
    )
    now_p = along3(now, -dot3(now, w), w)
    reach = math.sqrt(dot3(now_p, now_p))
    for k in range(2):
        if only >= 0 and k != only:
            continue
        s, ok = slider_under_sphere(u, (-arm[0], -arm[1], -arm[2]), reach, 1.0 - 2.0 * k)
        theta = subproblem1(w, along3(arm, s, u), now_p)
        rotation_about_into(w, theta, work[0])
        product_into(work[0], relative, work[1], True)  # Rot(ω, θ)ᵀ R_rel
        raw[k, 0], raw[k, 1] = theta, s
        raw[k, 2] = angle_about(vec(f, at + RPR_LAST), vec(f, at + RPR_NORMAL), work[1])
        real[k] = 1.0 if ok else 0.0


def spherical_leg(
    f: FloatArray, at: int, relative: FloatArray, only: int, work: FloatArray,
    raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A spherical ``R R R`` leg's two solutions (``legs_planar._spherical_rrr_leg``): the
    first two angles carry the last axis to ``R_rel a3`` (subproblem 2), the last from
    ``(Rot(a1, θ1) Rot(a2, θ2))ᵀ R_rel``. ``raw`` (2, 3): θ1, θ2, θ3."""
    a1, a2, a3 = vec(f, at + SP_A1), vec(f, at + SP_A2), vec(f, at + SP_A3)
    w = turn3(relative, a3)
    for k in range(2):
        if only >= 0 and k != only:
            continue
        t1, t2, ok = subproblem2(a1, a2, a3, w, 1.0 - 2.0 * k)
        rotation_about_into(a1, t1, work[0])
        rotation_about_into(a2, t2, work[1])
        product_into(work[0], work[1], work[2], False)
        product_into(work[2], relative, work[0], True)
        raw[k, 0], raw[k, 1] = t1, t2
        raw[k, 2] = angle_about(a3, vec(f, at + SP_NORMAL), work[0])
        real[k] = 1.0 if ok else 0.0


def planar_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A planar ``R R R`` leg's two solutions (``legs_planar._rrr_planar_leg``, its 2R arm
    ``legs_planar._Arm.solve``): the tip's target in its plane, the elbow angle by
    subproblem 3 (the distance from the base), θ1 by subproblem 1, the two ordered by
    the elbow's sign ω · ((B − A) × (C − B)) (the first root's: positive first), the last
    angle from ``(Rot(ω, θ1) Rot(ω2, θ2))ᵀ R_rel``. ``raw`` (2, 3): θ1, θ2, θ3."""
    w, a2 = vec(f, at + PL_W), vec(f, at + PL_A2)
    base, elbow, tip = vec(f, at + PL_BASE), vec(f, at + PL_ELBOW), vec(f, at + PL_TIP)
    target = platform_point(relative, reference, pose, tip)
    target = along3(target, -dot3(minus3(target, tip), w), w)
    to_target = minus3(target, base)
    spread, ok = subproblem3_spread(
        f[at + PL_NU], f[at + PL_NV], f[at + PL_ALONG], math.sqrt(dot3(to_target, to_target))
    )
    swap = False
    for r in range(2):
        t2 = f[at + PL_THETA0] + spread if r == 0 else f[at + PL_THETA0] - spread
        rotation_about_into(a2, t2, work[0])
        arm = turn3(work[0], minus3(tip, elbow))
        turned = (
            elbow[0] + arm[0] - base[0],
            elbow[1] + arm[1] - base[1],
            elbow[2] + arm[2] - base[2],
        )
        t1 = subproblem1(w, turned, to_target)
        if r == 0:
            rotation_about_into(w, t1, work[1])
            link = turn3(work[1], minus3(elbow, base))  # B − A
            point = (base[0] + link[0], base[1] + link[1], base[2] + link[2])
            swap = dot3(w, cross3(minus3(point, base), minus3(target, point))) < 0
        k = 1 - r if swap else r
        rotation_about_into(w, t1, work[1])
        product_into(work[1], work[0], work[2], False)
        product_into(work[2], relative, work[1], True)
        raw[k, 0], raw[k, 1] = t1, t2
        raw[k, 2] = angle_about(vec(f, at + PL_LAST), vec(f, at + PL_NORMAL), work[1])
        real[k] = 1.0 if ok else 0.0


def smg_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A ``R Pa Pa R`` leg's two solutions (``legs_planar._smg_leg``): the column turns u
    normal to ``Rot(ω, θ)ᵀ g − c`` (θ0 ± acos(k), the turn facing the platform pivot on
    the reference's side; 0 with the pivot on the column's axis), then in the leg's
    plane the elbow ``a D̂ ∓ h (u × D̂)`` of the two links, φ1, φ2 by subproblem 1, the
    last R from ``Rot(ω, θ)ᵀ R_rel``. ``raw`` (2, 4): θ, φ1, φ2, θ_top."""
    w, u, side = vec(f, at + SMG_W), vec(f, at + SMG_U), vec(f, at + SMG_SIDE)
    g = minus3(
        platform_point(relative, reference, pose, vec(f, at + SMG_TOP)), vec(f, at + SMG_COLUMN)
    )
    g_h = along3(g, -dot3(g, w), w)
    norm_h = math.sqrt(dot3(g_h, g_h))
    on_axis = norm_h <= f[at + SMG_TOL]
    k = (f[at + SMG_UO] - f[at + SMG_UW] * dot3(g, w)) / (
        f[at + SMG_UHN] * (1.0 if on_axis else norm_h)
    )
    ok_turn = abs(k) <= 1.0 or on_axis
    spread = math.acos(min(max(k, -1.0), 1.0))
    theta0 = subproblem1(w, vec(f, at + SMG_UH), g_h)
    rotation_about_into(w, theta0 + spread, work[0])
    rotation_about_into(w, theta0 - spread, work[1])
    first, second = dot3(turn3(work[0], side), g_h), dot3(turn3(work[1], side), g_h)
    theta = 0.0 if on_axis else (theta0 + spread if first >= second else theta0 - spread)
    rotation_about_into(w, theta, work[0])
    back_g = (
        work[0, 0, 0] * g[0] + work[0, 1, 0] * g[1] + work[0, 2, 0] * g[2],
        work[0, 0, 1] * g[0] + work[0, 1, 1] * g[1] + work[0, 2, 1] * g[2],
        work[0, 0, 2] * g[0] + work[0, 1, 2] * g[1] + work[0, 2, 2] * g[2],
    )  # Rot(ω, θ)ᵀ g
    v = minus3(back_g, vec(f, at + SMG_OFFSET))
    D = along3(v, -dot3(v, u), u)
    d = math.sqrt(dot3(D, D))
    safe = d if d > 0 else 1.0
    l1, l2 = f[at + SMG_L1], f[at + SMG_L2]
    along = (l1**2 - l2**2 + d**2) / (2 * safe)
    h2 = l1**2 - along**2
    ok = h2 >= -ROOT_TOL * l1**2 and d > 0 and ok_turn
    unit = (D[0] / safe, D[1] / safe, D[2] / safe)
    normal = cross3(u, unit)
    product_into(work[0], relative, work[1], True)  # Rot(ω, θ)ᵀ R_rel
    last = angle_about(vec(f, at + SMG_LAST), vec(f, at + SMG_NORMAL), work[1])
    for m in range(2):
        h = math.sqrt(max(h2, 0.0)) * (-1.0 if m == 0 else 1.0)
        elbow = (
            along * unit[0] + h * normal[0],
            along * unit[1] + h * normal[1],
            along * unit[2] + h * normal[2],
        )
        raw[m, 0], raw[m, 3] = theta, last
        raw[m, 1] = subproblem1(u, vec(f, at + SMG_T1), elbow)
        raw[m, 2] = subproblem1(u, vec(f, at + SMG_T2), minus3(D, elbow))
        real[m] = 1.0 if ok else 0.0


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
