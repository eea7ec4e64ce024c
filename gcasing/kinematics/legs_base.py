"""The pieces every closed-form leg is built of, on stacks of poses.

Paden–Kahan subproblems 1–3 (Murray, Li, Sastry, "A Mathematical Introduction to
Robotic Manipulation", 1994, §3.3) and a slider under a sphere, vectorised over N
poses; :class:`_Platform`, a stack of platform poses; :class:`_LegSolver`, one leg's
closed form (its candidate solutions, working modes and conditions); and the
geometric tests the recognisers read a leg's reference geometry with. The
recognisers are :mod:`gcasing.kinematics.legs_spatial` and
:mod:`gcasing.kinematics.legs_planar`; :mod:`gcasing.kinematics.legs` assembles them
(:class:`gcasing.kinematics.legs.ClosedForm`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray, cross
from gcasing.model.robot import (
    Branch,
    Joint,
    JointType,
    Leg,
    Robot,
    rotation_from_pose,
    rotations_from_poses,
    turning_axes,
)

_GEOMETRY_TOL = 1e-9  # relative to the length scale (points) or absolute (unit vectors)
_ROOT_TOL = 1e-12  # a discriminant above -this (relative) is a double root, not none


BoolArray = npt.NDArray[np.bool_]
Candidates = tuple[dict[str, FloatArray], BoolArray]
"""A leg's K solutions at N poses: joint name → model coordinates (K, N, k)
(quaternions (K, N, 4) for spheres), and ``ok`` (K, N)."""


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(np.einsum("...i,...i->...", a, b), dtype=float)


def _subproblem1(axis: FloatArray, u: FloatArray, v: FloatArray) -> FloatArray:
    """Angles θ (N,) with ``Rot(axis, θ) u = v`` (u, v (N, 3), relative to a point of the
    axis): Paden–Kahan subproblem 1, Murray, Li, Sastry (1994), §3.3.1:
    θ = atan2(ω · (u' × v'), u' · v'), u', v' the projections normal to ω."""
    u_p = u - _dot(u, axis)[..., None] * axis
    v_p = v - _dot(v, axis)[..., None] * axis
    return np.asarray(np.arctan2(_dot(axis, cross(u_p, v_p)), _dot(u_p, v_p)), dtype=float)


def _subproblem2(
    first: FloatArray, second: FloatArray, p: FloatArray, q: FloatArray
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """The two solutions ``(θ1, θ2, ok)``, each of shape (2, ...), of
    ``Rot(first, θ1) Rot(second, θ2) p = q`` for unit axes through one point (p, q of
    shape (..., 3), relative to it): Paden–Kahan subproblem 2, Murray, Li, Sastry
    (1994), §3.3.1 — through the intermediate point z = α ω1 + β ω2 ± γ (ω1 × ω2) with

    α = ((ω1·ω2)(ω2·p) − ω1·q) / ((ω1·ω2)² − 1),
    β = ((ω1·ω2)(ω1·q) − ω2·p) / ((ω1·ω2)² − 1),
    γ² = (|p|² − α² − β² − 2αβ (ω1·ω2)) / |ω1 × ω2|²;

    then θ2 from ``Rot(ω2, θ2) p = z`` and θ1 from ``Rot(ω1, θ1) z = q`` (subproblem 1).
    ``ok`` is false where γ² < 0 (no real solution)."""
    c = float(first @ second)
    normal = cross(first, second)
    den = c * c - 1.0
    alpha = (c * _dot(second, p) - _dot(first, q)) / den
    beta = (c * _dot(first, q) - _dot(second, p)) / den
    gamma2 = (_dot(p, p) - alpha**2 - beta**2 - 2 * alpha * beta * c) / float(normal @ normal)
    ok = gamma2 >= -_ROOT_TOL * np.maximum(_dot(p, p), 1.0)
    gamma = np.sqrt(np.maximum(gamma2, 0.0)) * np.array([1.0, -1.0]).reshape(
        (2,) + (1,) * gamma2.ndim
    )
    z = alpha[..., None] * first + beta[..., None] * second + gamma[..., None] * normal
    return _subproblem1(first, z, q), _subproblem1(second, p, z), np.broadcast_to(ok, gamma.shape)


def _subproblem3(
    axis: FloatArray, point: FloatArray, p: FloatArray, q: FloatArray, distance: FloatArray
) -> tuple[FloatArray, BoolArray]:
    """The two angles θ (2, N) (with ``ok``) at which the point ``p`` (3,), turned about
    the axis through ``point``, is at ``distance`` (N,) from ``q`` (3,): Paden–Kahan
    subproblem 3, Murray, Li, Sastry (1994), §3.3.1: with u = p − r, v = q − r and u',
    v' their projections normal to ω, δ'² = δ² − (ω·(p − q))²,

    θ = atan2(ω · (u' × v'), u' · v') ± acos((|u'|² + |v'|² − δ'²) / (2 |u'| |v'|)).

    ``ok`` is false where the cosine is beyond ±1 (the distance is not reached)."""
    u, v = p - point, q - point
    u_p, v_p = u - (u @ axis) * axis, v - (v @ axis) * axis
    theta0 = float(_subproblem1(axis, u, v))  # the angle taking u' to v'
    reduced = distance**2 - float(axis @ (p - q)) ** 2
    nu, nv = float(np.linalg.norm(u_p)), float(np.linalg.norm(v_p))
    cosine = (nu**2 + nv**2 - reduced) / (2 * nu * nv)
    ok = np.abs(cosine) <= 1.0 + _ROOT_TOL
    spread = np.arccos(np.clip(cosine, -1.0, 1.0))
    return np.stack([theta0 + spread, theta0 - spread]), np.stack([ok, ok])


def _slider_under_sphere(
    axis: FloatArray, offset: FloatArray, length: float | FloatArray
) -> tuple[FloatArray, BoolArray]:
    """The two slider values ``s`` (shape (2, ...), with ``ok``) at which
    ``|offset − s·axis| = length``: the intersection of the slider's line with the
    sphere of radius ``length`` about the target, s = a·D ± √((a·D)² − |D|² + L²),
    ``offset`` = D (..., 3) from the slider's point at s = 0 to the target. ``ok`` is
    false where the discriminant is negative (the target is farther than ``length``
    from the line). ``length`` is a number or one per pose (N,)."""
    along = _dot(offset, axis)
    disc = along**2 - _dot(offset, offset) + length**2
    ok = disc >= -_ROOT_TOL * length**2
    root = np.sqrt(np.maximum(disc, 0.0))
    return np.stack([along + root, along - root]), np.stack([ok, ok])


def _quaternion_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """The minimal rotation taking directions ``a`` to ``b`` (N, 3), as quaternions (N, 4),
    Pinocchio's (x, y, z, w) order: q ∝ (a × b, |a||b| + a·b) (about a × b; the rule for
    an SS rod's idle spin, docs/conventions.md)."""
    q = np.concatenate(
        [
            cross(a, b),
            (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1) + _dot(a, b))[..., None],
        ],
        axis=-1,
    )
    return np.asarray(q / np.linalg.norm(q, axis=-1, keepdims=True), dtype=float)


def _rotation_angle_about(axis: FloatArray, rotation: FloatArray) -> FloatArray:
    """The angle θ (N,) of rotations (N, 3, 3) taken as ``Rot(axis, θ)``: subproblem 1 on a
    vector normal to the axis (exact when the rotation is about ``axis``; otherwise the
    closure residual says it is not)."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    x = cross(axis, helper)
    x = x / np.linalg.norm(x)
    return _subproblem1(axis, x, rotation @ x)


@dataclass(frozen=True)
class _Platform:
    """A stack of platform poses: ``rotation`` R(pose) and ``position`` p (N, 3), and
    ``relative`` = R(pose) R(reference)ᵀ."""

    rotation: FloatArray  # (N, 3, 3)
    position: FloatArray  # (N, 3)
    relative: FloatArray  # (N, 3, 3)
    reference: FloatArray  # (3,): the reference pose's position
    angles: FloatArray  # (N, 3): rx, ry, rz

    @classmethod
    def of(cls, pose: FloatArray, reference: FloatArray) -> _Platform:
        """Poses (N, 6) and the reference pose (6,)."""
        R = rotations_from_poses(pose)
        relative = R @ rotation_from_pose(reference).T
        return cls(R, pose[:, :3].copy(), relative, reference[:3], pose[:, 3:].copy())

    def point(self, x: FloatArray) -> FloatArray:
        """Where a world point ``x`` of the platform at the reference goes:
        R_rel (x − p_ref) + p (N, 3)."""
        return np.asarray(self.relative @ (x - self.reference) + self.position, dtype=float)

    @cached_property
    def turning(self) -> FloatArray:
        """The world axes (N, 3, 3), one a row, each angle of R = Rz Ry Rx turns about:
        a_rx = Rz Ry e_x (R's first column), a_ry = Rz e_y, a_rz = e_z (∂R/∂r_k =
        [a_k]× R; :func:`gcasing.model.robot.turning_axes`)."""
        return turning_axes(self.rotation, self.angles[:, 2])

    def motion(self, moved: FloatArray) -> FloatArray:
        """The derivative (N, 6, 3) of platform points now at ``moved`` (N, 3) with
        respect to the pose coordinates (x, y, z, rx, ry, rz): the unit vectors, then
        a_k × (B − p) (:attr:`turning`)."""
        turned = cross(self.turning, (moved - self.position)[:, None, :])
        return np.concatenate([np.broadcast_to(np.eye(3), turned.shape), turned], axis=1)

    def local(self, x: FloatArray) -> FloatArray:
        """A world point ``x`` (3,) in the platform frame: R(pose)ᵀ (x − p) (N, 3)."""
        return np.asarray(np.einsum("nji,nj->ni", self.rotation, x - self.position), dtype=float)


@dataclass(frozen=True)
class _LegSolver:
    """One leg's closed form: ``candidates(platform)`` lists its solutions.

    ``conditions(platform)``, for a leg that reaches a platform pose only where ``m``
    scalar conditions hold, gives them for each of the K solutions of ``candidates``
    (dimensionless: lengths over the length scale; shape (K, N, m), or (1, N, m) when
    they are the same for every solution), and their derivatives with respect to the
    six pose coordinates (K or 1, N, m, 6); they vanish where the solution reaches the
    pose. ``None`` for a leg whose conditions are not written here (its closed form is
    then used only where the task fixes the pose).
    """

    leg: Leg
    candidates: Callable[[_Platform], Candidates]
    modes: tuple[str, ...]
    """The name of each of the K solutions of ``candidates``, in their order: the leg's
    working modes (docs/conventions.md, "Working modes")."""
    conditions: Callable[[_Platform], tuple[FloatArray, FloatArray]] | None = None
    n_conditions: int = 0
    per_solution: bool = False  # the conditions differ between solutions (K, not 1)


_SLIDER_MODES = ("slider+", "slider-")
"""A slider under a sphere (or a circle): the larger root ``s = a·D + √…`` first."""
_U_MODES = ("U+", "U-")
"""A base U: the intermediate direction of subproblem 2 on the + side of ω1 × ω2 first."""


def _product_modes(first: str, second: str) -> tuple[str, str, str, str]:
    """The names of four solutions indexed ``2 i + j`` (``i``: the sign of ``first``'s
    choice, ``j``: of ``second``'s), e.g. ``elbow+/slider-`` for (0, 1)."""
    return tuple(f"{first}{a}/{second}{b}" for a in "+-" for b in "+-")  # type: ignore[return-value]


def _at_reference(robot: Robot, x: FloatArray) -> FloatArray:
    """A point ``x`` of the platform frame in the world at the reference pose."""
    return np.asarray(rotation_from_pose(robot.reference) @ x + robot.reference[:3], dtype=float)


def _close(a: FloatArray, b: FloatArray, tol: float) -> bool:
    return bool(np.linalg.norm(np.asarray(a) - np.asarray(b)) <= tol)


def _on_line(point: FloatArray, line_point: FloatArray, axis: FloatArray, tol: float) -> bool:
    d = point - line_point
    return bool(np.linalg.norm(d - (d @ axis) * axis) <= tol)


def _one_chain(
    leg: Leg, types: list[JointType], spherical_end: bool, *, base_only: bool = True
) -> tuple[Branch, tuple[Joint, ...]] | None:
    """The branch and chain of a leg that is one chain of joints of ``types``, ending in
    a sphere (``spherical_end``) or on the other body's frame, mounted on the base
    (either body unless ``base_only``); None for any other leg."""
    if (base_only and leg.mount != "base") or len(leg.branches) != 1:
        return None
    ((branch, chain),) = leg.chains()
    if [j.type for j in chain] != types or branch.spherical_end != spherical_end:
        return None
    return branch, chain


def _axes_meet(
    p1: FloatArray, a1: FloatArray, p2: FloatArray, a2: FloatArray, tol: float
) -> FloatArray | None:
    """The point where two non-parallel axis lines meet (within ``tol``), or ``None``."""
    normal = cross(a1, a2)
    if float(normal @ normal) <= _GEOMETRY_TOL:
        return None
    # p1 + t1 a1 = p2 + t2 a2 in the least-squares sense.
    (t1, t2), *_ = np.linalg.lstsq(np.column_stack([a1, -a2]), p2 - p1, rcond=None)
    meet1, meet2 = p1 + t1 * a1, p2 + t2 * a2
    return 0.5 * (meet1 + meet2) if _close(meet1, meet2, tol) else None


def _plane_condition(
    axis: FloatArray, point: FloatArray, centre: FloatArray, scale: float
) -> Callable[[_Platform], tuple[FloatArray, FloatArray]]:
    """The condition of a leg whose sphere centre turns about one R axis (``axis``
    through ``point``) and otherwise moves normal to it: the centre stays in its plane
    normal to the axis, ω · (B − A) − ω · (B0 − A) = 0 (over the length scale; shape
    (1, N, 1), the same for every solution), and its derivative ω · ∂B/∂pose."""
    offset = float(axis @ (centre - point))

    def conditions(platform: _Platform) -> tuple[FloatArray, FloatArray]:
        moved = platform.point(centre)
        now = (_dot(moved - point, axis) - offset) / scale
        gradient = platform.motion(moved) @ axis / scale  # ω · dB
        return now[None, :, None], gradient[None, :, None, :]

    return conditions


def _turned_slider(
    w: FloatArray, u: FloatArray, arm_p: FloatArray, now: FloatArray
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """An R (axis ω = ``w``) then a slider (``u``, normal to ω) carrying a point from
    ``arm_p`` (its reference offset from the R axis, normal to ω) to ``now`` (N, 3),
    both relative to a point of the axis: B = A + Rot(ω, θ) (B0 − A + s u) (product of
    exponentials). In the plane normal to ω, |(B0 − A)' + s u| = |(B − A)'| (the slider's
    line meets the circle of radius |(B − A)'| about the axis: two roots, the larger
    first), then θ by subproblem 1. Returns θ, s (2, N) and ``ok`` (2, N)."""
    now_p = now - _dot(now, w)[:, None] * w
    s, ok = _slider_under_sphere(
        u, np.broadcast_to(-arm_p, now.shape), np.linalg.norm(now_p, axis=1)
    )  # (2, N)
    return _subproblem1(w, arm_p + s[..., None] * u, now_p), s, ok
