"""The pieces every compiled closed-form leg is built of, at one pose (issue #25 item 2):
3-vectors as tuples, Paden–Kahan subproblems 1–3 (Murray, Li, Sastry, "A Mathematical
Introduction to Robotic Manipulation", 1994, §3.3), the slider under a sphere, the
minimal rotation between two directions and a rotation's angle about an axis — the
one-pose forms of :mod:`gcasing.kinematics.legs_base`'s, for
:mod:`gcasing.engine.leg_kernels` and :mod:`gcasing.engine.planar_leg_kernels`. Plain
Python here is the readable reference; numba compiles it (:mod:`gcasing.engine.compiled`).
"""

from __future__ import annotations

import math

from gcasing._arrays import FloatArray

Vector = tuple[float, float, float]
ROOT_TOL = 1e-12  # gcasing.kinematics.legs_base._ROOT_TOL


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


def quaternion_between_into(a: Vector, b: Vector, raw: FloatArray, k: int, at: int) -> None:
    """The minimal rotation taking direction ``a`` to ``b``, a unit quaternion (x, y, z, w)
    into ``raw[k, at : at + 4]``: ∝ (a × b, |a||b| + a·b)
    (``legs_base._quaternion_between``)."""
    axis = cross3(a, b)
    w = math.sqrt(dot3(a, a)) * math.sqrt(dot3(b, b)) + dot3(a, b)
    size = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2 + w**2)
    raw[k, at], raw[k, at + 1], raw[k, at + 2] = axis[0] / size, axis[1] / size, axis[2] / size
    raw[k, at + 3] = w / size


def angle_about(axis: Vector, normal: Vector, rest: FloatArray) -> float:
    """The angle θ of a rotation ``rest`` (3, 3) taken as ``Rot(axis, θ)``: subproblem 1 on
    ``normal`` (a unit vector normal to the axis; ``legs_base._rotation_angle_about``)."""
    return subproblem1(axis, normal, turn3(rest, normal))
