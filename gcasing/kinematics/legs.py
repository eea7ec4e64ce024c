"""Closed-form inverse kinematics of standard legs, for stacks of full platform poses.

When every leg of a robot is of a kind recognised here and the platform pose is
fully determined (a task of all six coordinates, or those a declared ``motion``
leaves), the joint values of a pose follow from the pose alone, leg by
leg, with no closure iterations. Where the task leaves pose coordinates free
(the parasitic motions of the 3-RPS, 3-PRS, VERNE), each leg reaches a full pose
only where a few scalar conditions hold; when they are as many as the free
coordinates, these are solved first by a small Newton solve on stacks
(:meth:`ClosedForm.free_coordinates`), then the legs' closed forms apply.
:class:`gcasing.kinematics.assembly.Kinematics` and
:class:`gcasing.kinematics.batch.BatchKinematics`
then use :class:`ClosedForm` instead of their numeric solves (which stay the
reference the closed forms are tested against, and solve the poses the small
solve does not settle).

Recognised legs (geometry read at the reference
configuration, where every frame is world-aligned, so a chain's motion is the
product of exponentials of its reference twists, Murray, Li, Sastry, "A
Mathematical Introduction to Robotic Manipulation", 1994, §3.2):

- ``U P`` with a spherical end, and ``U P U`` (UPS of the Gough–Stewart
  platform, UPU of the 3-UPU): the prismatic axis on the line from the base U
  centre to the wrist centre (the platform sphere, or the platform U centre);
- ``P`` then branches that are each one ``SS`` rod (Delta-linear, VERNE): the
  slider under the rods;
- ``P R Pa R`` (Orthoglide): the first R axis through the parallelogram's
  parent pivot, the last R axis through its child pivot;
- ``R R R`` to a spherical end, the first two axes meeting (a quadruped's leg to
  its foot contact, Solo-12), on the base or on the platform;
- ``R P`` and ``P R`` to a spherical end on the base, the slider normal to the R
  axis (3-RPS, 3-PRS);
- planar ``R P R``, ``R R R``, ``R R``, spherical ``R R R`` and the McGill SMG's
  ``R Pa Pa R`` legs (:mod:`gcasing.kinematics.legs_planar`).

A leg with several solutions (slider above or below, the two solutions of a
two-axis subproblem) names each (``_LegSolver.modes``: its working modes, Chablat
and Wenger, "Working modes and aspects in fully parallel manipulators", ICRA 1998),
and is solved in one of them at every pose: the description's ``mode`` of the leg,
or the reference configuration's (:attr:`ClosedForm.mode`). A pose has one answer
per working mode, the same from a single solve and from a scan.
An SS rod's first sphere turns by the minimal rotation that carries the rod from
its reference direction to its current one (no spin about the rod); see
``docs/conventions.md``, "Closed-form legs".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray, cross
from gcasing.errors import GcasingError, InvalidValueError
from gcasing.model.robot import (
    POSE_COORDINATES,
    Branch,
    Joint,
    JointType,
    Leg,
    Robot,
    is_angle,
    rotation_from_pose,
    rotations_about,
    rotations_from_poses,
    turning_axes,
)
from gcasing.text import shown

if TYPE_CHECKING:
    from gcasing.kinematics.assembly import Kinematics

__all__ = ["ClosedForm", "closed_form", "leg_modes", "mode_error"]

_GEOMETRY_TOL = 1e-9  # relative to the length scale (points) or absolute (unit vectors)
_ROOT_TOL = 1e-12  # a discriminant above -this (relative) is a double root, not none
CONDITION_TOL = 1e-13
"""The small solve of the free pose coordinates stops where every leg's condition is
within this (dimensionless: lengths over the length scale)."""
CONDITION_SINGULAR = 1e-5
"""Where the conditions' Jacobian (scaled unknowns) has σmin/σmax below this, the small
solve gives the pose up (a constraint singularity near): the numeric solve takes it."""
_MAX_STEPS = 16  # Newton steps of the small solve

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


def _up_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``U P`` to a sphere, or ``U P U`` to the platform frame (UPS, UPU)."""
    tol = _GEOMETRY_TOL * robot.length_scale
    if ups := _one_chain(leg, [JointType.U, JointType.P], True):
        branch, (base, slider) = ups
        wrist: Joint | None = None
        centre = _at_reference(robot, branch.attachment)
    elif upu := _one_chain(leg, [JointType.U, JointType.P, JointType.U], False):
        _, (base, slider, wrist) = upu
        centre = wrist.point
    else:
        return None
    a1, a2 = base.axes[0], base.axes[1]
    u = slider.axes[0]
    arm = centre - base.point
    length0 = float(np.linalg.norm(arm))
    if length0 <= tol or not _on_line(centre, base.point, u, tol):
        return None  # the slider is not on the line of the two centres
    if not _on_line(slider.point, base.point, u, tol):
        return None
    direction0 = arm / length0
    sense = float(u @ direction0)  # ±1: the slider extends or shortens the leg

    def candidates(platform: _Platform) -> Candidates:
        v = platform.point(centre) - base.point
        length = np.linalg.norm(v, axis=1)
        ok_length = length > tol
        s = (length - length0) * sense  # |arm + s u| = |v| along the leg line
        unit = v / np.where(ok_length, length, 1.0)[:, None]
        t1, t2, ok = _subproblem2(a1, a2, direction0, unit)  # (2, N) each
        values = {
            base.name: np.stack([t1, t2], axis=-1),
            slider.name: np.broadcast_to(s[:, None], (2, *s.shape, 1)),
        }
        if wrist is not None:
            # Rot(b1, θ3) Rot(b2, θ4) = (Rot(a1, θ1) Rot(a2, θ2))ᵀ R_rel: θ3 from the
            # image of b2 (which Rot(b2) keeps), θ4 from that of b1 (subproblem 1).
            b1, b2 = wrist.axes[0], wrist.axes[1]
            M = (
                np.swapaxes(rotations_about(a1, t1) @ rotations_about(a2, t2), -1, -2)
                @ platform.relative
            )
            t3 = _subproblem1(b1, b2, M @ b2)
            back = np.swapaxes(rotations_about(b1, t3), -1, -2)
            t4 = _subproblem1(b2, b1, np.einsum("...ij,...j->...i", back, M @ b1))
            values[wrist.name] = np.stack([t3, t4], axis=-1)
        return values, ok & ok_length

    return _LegSolver(leg, candidates, _U_MODES)


def _slider_rods(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``P`` then branches of one ``SS`` rod each (Delta-linear, VERNE)."""
    if leg.mount != "base":
        return None
    if [j.type for j in leg.joints] != [JointType.P] or not leg.branches:
        return None
    if any(
        [j.type for j in b.joints] != [JointType.SS] or not b.spherical_end for b in leg.branches
    ):
        return None
    (slider,) = leg.joints
    u = slider.axes[0]
    rods = [(b.joints[0], _at_reference(robot, b.attachment)) for b in leg.branches]
    lengths = [float(np.linalg.norm(far - rod.point)) for rod, far in rods]

    def slider_value(platform: _Platform) -> tuple[FloatArray, BoolArray]:
        """The slider's two values (2, N) under the first rod."""
        first, far0 = rods[0]
        return _slider_under_sphere(u, platform.point(far0) - first.point, lengths[0])

    def rod_vectors(platform: _Platform, s: FloatArray) -> list[FloatArray]:
        """Each rod from its first sphere (moved with the slider) to its far one (2, N, 3)."""
        return [platform.point(far) - rod.point - s[..., None] * u for rod, far in rods]

    def candidates(platform: _Platform) -> Candidates:
        s, ok = slider_value(platform)  # (2, N)
        values = {slider.name: s[..., None]}
        for (rod, far), now in zip(rods, rod_vectors(platform, s), strict=True):
            values[rod.name] = _quaternion_between(far - rod.point, now)
        return values, ok

    def conditions(platform: _Platform) -> tuple[FloatArray, FloatArray]:
        # The other rods' lengths with the slider where the first rod puts it:
        # c_k = (|v_k| − L_k) / length scale, v_k = B_k − A_k − s u, one per rod after
        # the first. Derivatives: |v_0| = L_0 gives ds = v_0 · dB_0 / (v_0 · u), and
        # dc_k = v_k · (dB_k − u ds) / (|v_k| length scale).
        s, _ = slider_value(platform)
        vectors = rod_vectors(platform, s)  # (2, N, 3) each
        motions = [platform.motion(platform.point(far)) for _, far in rods]  # (N, 6, 3)
        v0 = vectors[0]
        values, gradients = [], []
        # A first rod normal to the slider (beyond reach, clipped there): not finite,
        # which the small solve does not step on.
        with np.errstate(divide="ignore", invalid="ignore"):
            ds = np.einsum("kni,nji->knj", v0, motions[0]) / _dot(v0, u)[..., None]  # (2, N, 6)
            for v, length, motion in zip(vectors[1:], lengths[1:], motions[1:], strict=True):
                norm = np.linalg.norm(v, axis=-1)
                values.append((norm - length) / robot.length_scale)
                moved = np.einsum("kni,nji->knj", v, motion) - _dot(v, u)[..., None] * ds
                gradients.append(moved / (norm * robot.length_scale)[..., None])
        return np.stack(values, axis=-1), np.stack(gradients, axis=-2)

    return _LegSolver(leg, candidates, _SLIDER_MODES, conditions, len(rods) - 1, per_solution=True)


def _slider_parallelogram(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``P R Pa R`` to the platform frame (Orthoglide)."""
    found = _one_chain(leg, [JointType.P, JointType.R, JointType.PA, JointType.R], False)
    if found is None:
        return None
    _, (slider, first, pa, last) = found
    assert pa.link is not None  # guaranteed by the loader
    tol = _GEOMETRY_TOL * robot.length_scale
    w, v, link, w_last = first.axes[0], pa.axes[0], pa.link, last.axes[0]
    u = slider.axes[0]
    if not _on_line(pa.point, first.point, w, tol) or not _close(last.point, pa.point + link, tol):
        return None  # the R axes do not pass through the parallelogram's pivots
    if abs(float(cross(w, v) @ cross(w, v))) <= _GEOMETRY_TOL:
        return None  # parallel axes: not a two-axis subproblem
    centre = last.point  # the child pivot, on the last R axis

    def candidates(platform: _Platform) -> Candidates:
        offset = platform.point(centre) - pa.point
        s, ok_s = _slider_under_sphere(u, offset, float(np.linalg.norm(link)))  # (2, N)
        # Rot(w, θ) Rot(v, φ) link = offset − s u: the R then the parallelogram's turn
        # (its child pivot turns back by −φ, so the link only translates).
        y = offset - s[..., None] * u
        theta, phi, ok = _subproblem2(w, v, link, y)  # (2, 2, N): sign of γ, then root
        # Rot(w, θ) Rot(w_last, θ_last) = R_rel: the last R's angle.
        rest = np.swapaxes(rotations_about(w, theta), -1, -2) @ platform.relative
        n = offset.shape[0]
        values = {
            slider.name: np.broadcast_to(s, (2, 2, n)).reshape(4, n, 1),
            first.name: theta.reshape(4, n, 1),
            pa.name: phi.reshape(4, n, 1),
            last.name: _rotation_angle_about(w_last, rest).reshape(4, n, 1),
        }
        return values, (ok & ok_s).reshape(4, n)

    return _LegSolver(leg, candidates, _product_modes("elbow", "slider"))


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


def _rrr_to_point(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R R R`` to a spherical end, the first two axes meeting at a point (a quadruped's
    hip abduction, hip flexion and knee to its foot contact, Solo-12); on the base or
    on the platform."""
    found = _one_chain(leg, [JointType.R] * 3, True, base_only=False)
    if found is None:
        return None
    branch, (first, second, third) = found
    tol = _GEOMETRY_TOL * robot.length_scale
    a1, a2, a3 = first.axes[0], second.axes[0], third.axes[0]
    hip = _axes_meet(first.point, a1, second.point, a2, tol)
    if hip is None:
        return None
    R_ref, p_ref = rotation_from_pose(robot.reference), robot.reference[:3]
    on_platform = leg.mount == "platform"
    # The far point at the reference, in the chain's frame (the world, or the platform's).
    foot0 = (
        R_ref.T @ (branch.attachment - p_ref)
        if on_platform
        else _at_reference(robot, branch.attachment)
    )
    third_on_hip = _on_line(hip, third.point, a3, tol)
    if third_on_hip:
        return None  # the knee turns about the hip: no distance fixes it

    def candidates(platform: _Platform) -> Candidates:
        target = platform.local(branch.attachment) if on_platform else platform.point(foot0)
        reach = np.linalg.norm(target - hip, axis=1)
        # The knee sets the distance from the hip (which the first two turns keep).
        knee, ok_knee = _subproblem3(a3, third.point, foot0, hip, reach)  # (2, N)
        turned = third.point + np.einsum(
            "...ij,j->...i", rotations_about(a3, knee), foot0 - third.point
        )  # (2, N, 3)
        t1, t2, ok = _subproblem2(a1, a2, turned - hip, target - hip)  # (2, 2, N)
        n = target.shape[0]
        values = {
            first.name: t1.reshape(4, n, 1),
            second.name: t2.reshape(4, n, 1),
            third.name: np.broadcast_to(knee, (2, 2, n)).reshape(4, n, 1),
        }
        return values, (ok & ok_knee).reshape(4, n)

    return _LegSolver(leg, candidates, _product_modes("hip", "knee"))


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


def _rps_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R P`` to a spherical end on the base, the slider normal to the R axis (3-RPS)."""
    found = _one_chain(leg, [JointType.R, JointType.P], True)
    if found is None:
        return None
    branch, (pivot, slider) = found
    w, u = pivot.axes[0], slider.axes[0]
    if abs(float(w @ u)) > _GEOMETRY_TOL:
        return None  # the slider leaves the plane normal to the R axis
    centre = _at_reference(robot, branch.attachment)
    arm = centre - pivot.point
    arm_p = arm - (arm @ w) * w  # B0 − A normal to the R axis

    def candidates(platform: _Platform) -> Candidates:
        theta, s, ok = _turned_slider(w, u, arm_p, platform.point(centre) - pivot.point)
        return {pivot.name: theta[..., None], slider.name: s[..., None]}, ok

    conditions = _plane_condition(w, pivot.point, centre, robot.length_scale)
    return _LegSolver(leg, candidates, _SLIDER_MODES, conditions, 1)


def _prs_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``P R`` to a spherical end on the base, the slider normal to the R axis (3-PRS)."""
    found = _one_chain(leg, [JointType.P, JointType.R], True)
    if found is None:
        return None
    branch, (slider, pivot) = found
    u, w = slider.axes[0], pivot.axes[0]
    if abs(float(w @ u)) > _GEOMETRY_TOL:
        return None  # the slider leaves the plane normal to the R axis
    centre = _at_reference(robot, branch.attachment)
    arm = centre - pivot.point
    reach = float(np.linalg.norm(arm - (arm @ w) * w))  # the link normal to the R axis

    def candidates(platform: _Platform) -> Candidates:
        # B = A + s u + Rot(ω, θ) (B0 − A) (P then R): in the plane normal to ω the
        # slider's line meets the circle of the link's length about B, then θ by
        # subproblem 1 from B0 − A to B − A − s u.
        now = platform.point(centre) - pivot.point
        now_p = now - _dot(now, w)[:, None] * w
        s, ok = _slider_under_sphere(u, now_p, reach)  # (2, N)
        theta = _subproblem1(w, arm, now - s[..., None] * u)
        return {slider.name: s[..., None], pivot.name: theta[..., None]}, ok

    conditions = _plane_condition(w, pivot.point, centre, robot.length_scale)
    return _LegSolver(leg, candidates, _SLIDER_MODES, conditions, 1)


_RECOGNISERS = (_up_leg, _slider_rods, _slider_parallelogram, _rrr_to_point, _rps_leg, _prs_leg)


@dataclass(frozen=True)
class _Columns:
    """Where one leg's candidate values go in the configuration vector: the values of
    its joints, concatenated in the order ``candidates`` gives them, become
    ``q[:, index] = values[:, source] * sign`` (a parallelogram's second pivot is its
    first's opposite); ``angular`` columns are angles (compared mod 2π), ``weight``
    is each column's share of the distance to the start (0 for sphere quaternions and
    a parallelogram's second pivot)."""

    index: npt.NDArray[np.intp]
    source: npt.NDArray[np.intp]
    sign: FloatArray
    angular: BoolArray
    weight: FloatArray


class ClosedForm:
    """Closed-form inverse kinematics of every leg of a robot, on stacks of poses.

    Built by :func:`closed_form`; :meth:`solve` gives the configurations (the
    layout of :class:`gcasing.kinematics.assembly.Kinematics`) of platform poses, their free
    coordinates (``free``, where the task leaves some) first solved by
    :meth:`free_coordinates`.
    """

    def __init__(self, kinematics: Kinematics, solvers: list[_LegSolver]) -> None:
        self.robot = kinematics.robot
        self.solvers = solvers
        self.free = self.robot.free_pose()
        """The pose coordinates solved by the small solve (:meth:`free_coordinates`)."""
        self._units = np.where(np.array(self.free) < 3, self.robot.length_scale, 1.0)
        self._layout = {pj.joint.name: pj for pj in kinematics.joints}
        self._columns: dict[tuple[str, ...], _Columns] = {}
        self._leg_columns: dict[int, _Columns] = {}  # each solver's, once it has solved
        reference = self.robot.reference[None]
        self.reference_modes = tuple(
            self.identify(reference, kinematics.reference_q()[None])[0][0].tolist()
        )
        """Each solver's solution (an index into its ``modes``) that is the reference
        configuration at the reference pose: its working mode there."""
        self.mode = np.array(
            [
                self._declared(solver, k)
                for solver, k in zip(self.solvers, self.reference_modes, strict=True)
            ],
            dtype=np.intp,
        )
        """The working mode each solver's leg is solved in: the description's ``mode``
        of the leg, or the reference's (:attr:`reference_modes`)."""

    def _declared(self, solver: _LegSolver, reference: int) -> int:
        """The index of the leg's declared working mode (``Leg.mode``), else ``reference``."""
        leg = solver.leg
        if leg.mode is None:
            return reference
        if leg.mode not in solver.modes:
            raise mode_error(
                self.robot,
                leg,
                f"unknown working mode {shown(leg.mode)!r} (this leg's working modes: "
                f"{', '.join(solver.modes)})",
            )
        return solver.modes.index(leg.mode)

    def mode_names(self, index: npt.NDArray[np.intp] | None = None) -> tuple[str, ...]:
        """The name of each solver's working mode ``index`` (default: :attr:`mode`)."""
        chosen = self.mode if index is None else index
        return tuple(s.modes[int(k)] for s, k in zip(self.solvers, chosen, strict=True))

    def identify(self, pose: FloatArray, q: FloatArray) -> tuple[npt.NDArray[np.intp], FloatArray]:
        """Which working mode each solver's leg is in at configurations ``q`` (N, nq) of
        full platform poses ``pose`` (N, 6): the index (N, solvers) of the solution nearest
        ``q`` (angles mod 2π), and that solution's distance from ``q`` (N, solvers), in
        the distance :meth:`solve` uses (about 0 where ``q`` is that solution; ``inf``
        where no solution is real)."""
        platform = _Platform.of(pose, self.robot.reference)
        rows = np.arange(pose.shape[0])
        index = np.zeros((pose.shape[0], len(self.solvers)), dtype=np.intp)
        gap = np.zeros((pose.shape[0], len(self.solvers)))
        for i, solver in enumerate(self.solvers):
            columns, block, ok = self._solutions(solver, platform)
            cost = self._nearest(columns, block, ok, q)[1]
            index[:, i] = np.argmin(cost, axis=0)
            gap[:, i] = cost[index[:, i], rows]
        return index, gap

    def _columns_of(self, names: tuple[str, ...]) -> _Columns:
        if names not in self._columns:
            index: list[int] = []
            source: list[int] = []
            sign: list[float] = []
            angular: list[bool] = []
            weight: list[float] = []
            at = 0
            for name in names:
                pj = self._layout[name]
                kind = pj.joint.type
                if kind in (JointType.S, JointType.SS):
                    index += pj.q_index
                    source += range(at, at + 4)
                    sign += [1.0] * 4
                    angular += [False] * 4
                    weight += [0.0] * 4
                    at += 4
                    continue
                coordinates = pj.joint.coordinates
                for row, column in enumerate(pj.q_index):
                    # Pinocchio columns of the joint: v_pin = coupling @ v_model.
                    (model,) = np.flatnonzero(pj.coupling[row])
                    index.append(column)
                    source.append(at + int(model))
                    sign.append(float(pj.coupling[row, model]))
                    turns = is_angle(kind, int(model))
                    angular.append(turns)
                    first = row == model  # a Pa's second pivot repeats its first
                    weight.append(
                        (1.0 if turns else 1.0 / self.robot.length_scale) if first else 0.0
                    )
                at += coordinates
            self._columns[names] = _Columns(
                np.array(index, dtype=np.intp),
                np.array(source, dtype=np.intp),
                np.array(sign),
                np.array(angular, dtype=bool),
                np.array(weight),
            )
        return self._columns[names]

    def task_pose(self, pose: FloatArray) -> FloatArray:
        """Poses (N, 6) with the coordinates neither the task nor the small solve sets
        (``self.free``) as the declared motion keeps them (a translational platform:
        the reference orientation); the free ones stay, the small solve's start."""
        fixed = [
            k
            for k, name in enumerate(POSE_COORDINATES)
            if name not in self.robot.task and k not in self.free
        ]
        out = pose.copy()
        out[:, fixed] = self.robot.reference[fixed]
        return out

    def solve(
        self,
        pose: FloatArray,
        start: FloatArray,
        solutions: list[tuple[FloatArray, BoolArray]] | None = None,
        modes: npt.NDArray[np.intp] | None = None,
    ) -> tuple[FloatArray, FloatArray, BoolArray, BoolArray]:
        """Configurations (N, nq) at platform poses (N, 6), each leg in its working mode
        (:attr:`mode`, or ``modes`` (N, solvers) given), after the free pose coordinates
        are solved (:meth:`free_coordinates`, from ``pose``'s). The mode is chosen by its
        name, never by nearness to ``start``: a pose has one answer per working mode,
        whatever the path to it. Returns ``(q, pose, ok, settled)``:
        the poses solved, ``ok`` (N, legs) false where a leg has no real solution (its
        row of the configuration is then ``start``'s), ``settled`` (N,) false where the
        small solve did not settle (then nothing here is an assembly). A ``solutions``
        list given receives each leg's solutions at the poses solved (values
        (K, N, columns), ``ok`` (K, N)), for :meth:`follows`.

        An angle is written as ``start``'s plus the wrapped difference (mod 2π), so that
        joint values are continuous along a path.
        """
        pose, settled = self.free_coordinates(pose, modes)
        q, ok_legs = self.place(pose, start, solutions, modes)
        return q, pose, ok_legs, settled

    def place(
        self,
        pose: FloatArray,
        start: FloatArray,
        solutions: list[tuple[FloatArray, BoolArray]] | None = None,
        modes: npt.NDArray[np.intp] | None = None,
    ) -> tuple[FloatArray, BoolArray]:
        """``start`` (N, nq) with each solver's leg placed in its working mode at full
        platform poses ``pose`` (N, 6) (:meth:`solve` without the small solve): the
        configurations and ``ok`` (N, solvers)."""
        platform = _Platform.of(pose, self.robot.reference)
        q = start.copy()
        n = pose.shape[0]
        rows = np.arange(n)
        ok_legs = np.zeros((n, len(self.solvers)), dtype=bool)
        for index, solver in enumerate(self.solvers):
            columns, raw, real = self._solutions(solver, platform)
            if solutions is not None:
                solutions.append((raw, real))
            block, cost = self._nearest(columns, raw, real, start)
            best = np.broadcast_to(self.mode[index], (n,)) if modes is None else modes[:, index]
            found = np.isfinite(cost[best, rows])
            ok_legs[:, index] = found
            q[np.ix_(found, columns.index)] = block[best, rows][found]
        return q, ok_legs

    def free_coordinates(
        self, pose: FloatArray, modes: npt.NDArray[np.intp] | None = None
    ) -> tuple[FloatArray, BoolArray]:
        """The free pose coordinates (``self.free``; none when the task fixes the pose) of
        poses (N, 6), solved from theirs so that every leg's conditions vanish, each leg
        in its working mode (:attr:`mode`, or ``modes`` (N, solvers)). Returns the poses
        and ``settled`` (N,).

        Newton's method on the m = len(free) conditions (:class:`_LegSolver`) in the
        free coordinates (lengths over the length scale, angles), with their analytic
        Jacobian. A pose settles where every condition is within ``CONDITION_TOL`` with
        the Jacobian's σmin/σmax at least ``CONDITION_SINGULAR`` at every iterate; it
        does not where that is ill-conditioned, or ``_MAX_STEPS`` steps do not reach
        the tolerance (a leg with no real solution is found by :meth:`solve`).
        """
        n = pose.shape[0]
        if not self.free:
            return pose, np.ones(n, dtype=bool)
        pose = pose.copy()
        platform = _Platform.of(pose, self.robot.reference)
        rows = np.arange(n)
        chosen = [
            (np.broadcast_to(self.mode[i], (n,)) if modes is None else modes[:, i]).copy()
            if s.per_solution
            else np.zeros(n, dtype=np.intp)
            for i, s in enumerate(self.solvers)
        ]
        settled = np.zeros(n, dtype=bool)
        active = rows
        for _ in range(_MAX_STEPS + 1):
            c, J = self.conditions(platform, [best[active] for best in chosen])
            finite = np.all(np.isfinite(J), axis=(1, 2)) & np.all(np.isfinite(c), axis=1)
            J[~finite] = np.eye(len(self.free))
            sigma = np.linalg.svd(J, compute_uv=False)  # (n, m), largest first
            regular = finite & (sigma[:, -1] >= CONDITION_SINGULAR * sigma[:, 0])
            done = np.max(np.abs(c), axis=1) <= CONDITION_TOL
            settled[active[done & regular]] = True
            go = ~done & regular
            if not np.any(go):
                break
            active = active[go]
            step = np.linalg.solve(J[go], -c[go][..., None])[..., 0]
            pose[np.ix_(active, self.free)] += step * self._units
            platform = _Platform.of(pose[active], self.robot.reference)
        return pose, settled

    def conditions(
        self, platform: _Platform, chosen: list[npt.NDArray[np.intp]]
    ) -> tuple[FloatArray, FloatArray]:
        """Every leg's conditions at platform poses (N), leg i in its solution
        ``chosen[i]`` (N,): the values (N, m) and their Jacobian (N, m, m) in the free
        coordinates (lengths over the length scale, angles)."""
        rows = np.arange(platform.position.shape[0])
        values, gradients = [], []
        for solver, best in zip(self.solvers, chosen, strict=True):
            assert solver.conditions is not None  # closed_form checks
            c, dc = solver.conditions(platform)
            k = np.minimum(best, c.shape[0] - 1)
            values.append(c[k, rows])
            gradients.append(dc[k, rows])
        jacobian = np.concatenate(gradients, axis=1)[:, :, self.free] * self._units
        return np.concatenate(values, axis=-1), jacobian

    def ranked(
        self, solver: _LegSolver, platform: _Platform, start: FloatArray
    ) -> tuple[npt.NDArray[np.intp], FloatArray, FloatArray]:
        """Every solution of one leg: its configuration columns, their values
        (K, N, columns) (angles nearest ``start``'s mod 2π), and each solution's distance
        from ``start`` (K, N) (``inf`` where it is not real)."""
        columns, block, ok = self._solutions(solver, platform)
        block, cost = self._nearest(columns, block, ok, start)
        return columns.index, block, cost

    def _solutions(
        self, solver: _LegSolver, platform: _Platform
    ) -> tuple[_Columns, FloatArray, BoolArray]:
        """One leg's solutions: its columns, their values (K, N, columns) and ``ok`` (K, N)."""
        values, ok = solver.candidates(platform)
        columns = self._columns_of(tuple(values))
        self._leg_columns[id(solver)] = columns
        raw = np.concatenate([np.asarray(v, dtype=float) for v in values.values()], axis=-1)
        return columns, raw[..., columns.source] * columns.sign, ok

    @staticmethod
    def _nearest(
        columns: _Columns, block: FloatArray, ok: BoolArray, start: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Candidate values (K, N, columns) with their angles nearest ``start``'s mod 2π, and
        each candidate's distance from ``start`` (K, N) (``inf`` where not real)."""
        near = start[:, columns.index]
        wrapped = near + (block - near + np.pi) % (2 * np.pi) - np.pi
        block = np.where(columns.angular, wrapped, block)
        cost = np.where(ok, np.abs(block - near) @ columns.weight, np.inf)  # (K, N)
        return block, cost

    def follows(
        self,
        pose: FloatArray,
        q: FloatArray,
        start: FloatArray,
        solutions: list[tuple[FloatArray, BoolArray]] | None = None,
    ) -> BoolArray:
        """Where configurations ``q`` (N, nq), solutions at full poses ``pose`` (N, 6), are
        what :meth:`solve` from ``start`` (N, nq) gives: every leg in its working mode
        (:attr:`mode`; its values within 1e-9 of ``q``'s, angles mod 2π, in the distance
        of :meth:`identify`). ``solutions``: the legs' solutions at these poses as
        :meth:`solve` gave them (else they are computed)."""
        platform = None if solutions is not None else _Platform.of(pose, self.robot.reference)
        rows = np.arange(pose.shape[0])
        same = np.ones(pose.shape[0], dtype=bool)
        for index, solver in enumerate(self.solvers):
            if solutions is None:
                assert platform is not None
                columns, block, ok = self._solutions(solver, platform)
            else:
                columns = self._leg_columns[id(solver)]
                block, ok = solutions[index]
            best = np.broadcast_to(self.mode[index], rows.shape)
            # The chosen solution's distance from q itself.
            same &= self._nearest(columns, block, ok, q)[1][best, rows] <= 1e-9
        return same


def mode_error(robot: Robot, leg: Leg, problem: str) -> GcasingError:
    """The one-line error of a leg's ``mode``: at its line of the description, or, for a
    mode set for one run (``--mode``, no line), naming the option."""
    if leg.line is None:
        return GcasingError(f"--mode {shown(leg.name)}={shown(leg.mode or '')}: {problem}")
    return InvalidValueError(
        problem, file=robot.path, line=leg.line, element=f"leg {shown(leg.name)!r}, mode"
    )


def leg_modes(kinematics: Kinematics) -> ClosedForm | None:
    """The closed forms of the legs of ``kinematics.robot`` that have one (its
    :attr:`Kinematics.legs` when every leg has), to name the working modes of
    assemblies however solved; ``None`` when no leg has one."""
    if kinematics.legs is not None:
        return kinematics.legs
    robot = kinematics.robot
    solvers = [s for s in (_recognised(leg, robot) for leg in robot.legs) if s is not None]
    return ClosedForm(kinematics, solvers) if solvers else None


def _recognised(leg: Leg, robot: Robot) -> _LegSolver | None:
    # Planar and spherical legs (gcasing.kinematics.legs_planar) build on this module's helpers.
    from gcasing.kinematics.legs_planar import RECOGNISERS

    found = (r(leg, robot) for r in (*_RECOGNISERS, *RECOGNISERS))
    return next((s for s in found if s is not None), None)


def closed_form(kinematics: Kinematics) -> ClosedForm | None:
    """The closed form of every leg of ``kinematics.robot``, or ``None`` when some leg is
    not of a recognised kind (module docstring), or when the task leaves pose
    coordinates free and the legs' conditions are not written or are not as many as
    the free coordinates."""
    solvers: list[_LegSolver] = []
    for leg in kinematics.robot.legs:
        solver = _recognised(leg, kinematics.robot)
        if solver is None:
            return None
        solvers.append(solver)
    free = kinematics.robot.free_pose()
    if free and (
        any(s.conditions is None for s in solvers)
        or sum(s.n_conditions for s in solvers) != len(free)
    ):
        return None
    return ClosedForm(kinematics, solvers)
