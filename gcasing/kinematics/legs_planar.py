"""Closed-form inverse kinematics of planar and spherical legs (:data:`RECOGNISERS`, read
by :func:`gcasing.kinematics.legs.closed_form`; the machinery,
:class:`gcasing.kinematics.legs.ClosedForm`; the shared pieces,
:mod:`gcasing.kinematics.legs_base`).

Recognised legs, each mounted on the base and ending on the platform frame (geometry
read at the reference configuration, to ``1e-9`` of the length scale, as in
:mod:`gcasing.kinematics.legs`):

- ``R P R``, the R axes parallel and the slider normal to them (a planar 3-RPR leg,
  Merlet, "Parallel Robots", 2006, §3.1; Gosselin, Sefrioui, Richard, "Solutions
  polynomiales au problème de la cinématique directe des manipulateurs parallèles
  plans à trois degrés de liberté", Mech. Mach. Theory 27(2), 1992);
- ``R R R`` with the three axes through one point (a spherical 3-RRR leg, Gosselin and
  Angeles, "The optimum kinematic design of a spherical three-degree-of-freedom
  parallel manipulator", J. Mech. Transm. Autom. Des. 111(2), 1989; the Agile Eye);
- ``R R R`` with the three axes parallel (a planar 3-RRR leg; the five-bar's second
  leg);
- ``R R`` with the two axes parallel: a 2R arm whose distal link is the platform (the
  five-bar's first leg), with the platform's reference point as its end point.
- ``R Pa Pa R`` (McGill SMG, Angeles et al. 2006; Kanaan et al., Sec. V.C): a column
  about the base z axis, two parallelograms of one horizontal axis u hung one from the
  other (arm, forearm) and an R about z on the platform, in a robot declaring
  ``motion: schoenflies`` (no condition; without it, none is written and the leg has
  no closed form: four conditions on the two free tilts).

A planar leg reaches only the poses of its plane. Where the declared motion keeps it
there (``motion: planar``, the axes along the base z axis: ``z``, ``rx``, ``ry`` at the
reference's), the 3-DOF legs reach every pose the closure looks at (no condition), and
the 2R arm has one condition, the platform's turn equal to its distal link's; without
that declaration their conditions are not written (the closed form serves where the
task fixes the pose, and names the modes of a numeric solve, ``legs.leg_modes``). A
spherical leg has no condition where ``motion: spherical`` keeps the platform's
reference point at the axes' common point, three (that point stays) otherwise.

Working modes (``_LegSolver.modes``, two per leg; docs/conventions.md,
"Closed-form legs"):

- ``R P R``: ``length+`` / ``length-``, the sign of the leg's length ℓ = (C − A) · u,
  the signed distance along the slider's current direction u from the base R axis
  (through A) to the platform R axis (through C), in the plane; ``length-`` is the
  slider assembled through its base pivot.
- spherical ``R R R``: ``elbow+`` / ``elbow-``, the sign of det[u, v, w], the first,
  middle and last axis directions at the pose.
- planar ``R R R`` and ``R R``: ``elbow+`` / ``elbow-``, the sign of
  ω · ((B − A) × (C − B)), A, B, C the points of the three axes (for ``R R``, C the
  platform's reference point) and ω the first axis's direction.
- ``R Pa Pa R``: ``elbow+`` / ``elbow-``, the sign of u · (t1 × t2), u the
  parallelograms' axis direction as the column turned it, t1 and t2 the arm's and the
  forearm's link vectors at the pose (the two-link arm in the leg's vertical plane).
  The column faces the platform pivot on the reference's side (the arm reaching over
  the column is no solution here).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gcasing._arrays import FloatArray, cross
from gcasing.kinematics.legs_base import (
    _GEOMETRY_TOL,
    _ROOT_TOL,
    BoolArray,
    Candidates,
    _axes_meet,
    _close,
    _dot,
    _LegSolver,
    _on_line,
    _one_chain,
    _Platform,
    _rotation_angle_about,
    _subproblem1,
    _subproblem2,
    _subproblem3,
    _turned_slider,
)
from gcasing.model.robot import Joint, JointType, Leg, Robot, rotations_about

__all__ = ["ELBOW_MODES", "LENGTH_MODES", "RECOGNISERS"]

LENGTH_MODES = ("length+", "length-")
"""An ``R P R`` leg: the signed leg length ℓ = (C − A) · u positive, then negative."""
ELBOW_MODES = ("elbow+", "elbow-")
"""A spherical ``R R R`` (det[u, v, w]), planar ``R R R``, ``R R`` (ω · ((B − A) ×
(C − B))) or ``R Pa Pa R`` leg (u · (t1 × t2)): the sign positive, then negative."""

_Z = np.array([0.0, 0.0, 1.0])
Conditions = Callable[[_Platform], tuple[FloatArray, FloatArray]]


def _parallel(axes: list[FloatArray]) -> bool:
    """Whether the axes are parallel (to ``1e-9``, either sense)."""
    return all(float(np.linalg.norm(cross(a, axes[0]))) <= _GEOMETRY_TOL for a in axes)


def _kept_planar(robot: Robot, axis: FloatArray) -> bool:
    """Whether the declared motion keeps a leg of parallel R axes along ``axis`` in its
    plane: ``motion: planar`` (z, rx, ry at the reference's), the axes along base z."""
    return robot.motion == "planar" and float(np.linalg.norm(cross(axis, _Z))) <= _GEOMETRY_TOL


def _no_conditions(platform: _Platform) -> tuple[FloatArray, FloatArray]:
    """A leg that reaches every pose of the declared motion: no condition (shapes
    (1, N, 0) and (1, N, 0, 6))."""
    n = platform.position.shape[0]
    return np.zeros((1, n, 0)), np.zeros((1, n, 0, 6))


def _normal(v: FloatArray, axis: FloatArray) -> FloatArray:
    """``v`` (..., 3) without its component along ``axis``."""
    return np.asarray(v - _dot(v, axis)[..., None] * axis, dtype=float)


def _rpr_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R P R`` to the platform frame, in the plane (planar 3-RPR)."""
    found = _one_chain(leg, [JointType.R, JointType.P, JointType.R], False)
    if found is None:
        return None
    _, (base, slider, top) = found
    w, u, w_top = base.axes[0], slider.axes[0], top.axes[0]
    if not _parallel([w, w_top]) or abs(float(w @ u)) > _GEOMETRY_TOL:
        return None  # not a plane's leg, or the slider leaves the plane
    arm_p = _normal(top.point - base.point, w)  # C0 − A in the plane

    def candidates(platform: _Platform) -> Candidates:
        # C = A + Rot(ω, θ) (C0 − A + s u) (R, P; the last R keeps its own axis point):
        # ℓ = (C0 − A)'·u + s = ±√(discriminant), the larger root first (length+); then
        # the last angle from Rot(ω, θ) Rot(ω_top, θ_top) = R_rel.
        theta, s, ok = _turned_slider(w, u, arm_p, platform.point(top.point) - base.point)
        rest = np.swapaxes(rotations_about(w, theta), -1, -2) @ platform.relative
        values = {
            base.name: theta[..., None],
            slider.name: s[..., None],
            top.name: _rotation_angle_about(w_top, rest)[..., None],
        }
        return values, ok

    return _LegSolver(leg, candidates, LENGTH_MODES, *_planar_conditions(robot, w))


def _spherical_rrr_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R R R`` to the platform frame, the three axes through one point (spherical
    3-RRR)."""
    found = _one_chain(leg, [JointType.R] * 3, False)
    if found is None:
        return None
    _, (first, second, third) = found
    tol = _GEOMETRY_TOL * robot.length_scale
    a1, a2, a3 = first.axes[0], second.axes[0], third.axes[0]
    centre = _axes_meet(first.point, a1, second.point, a2, tol)
    if centre is None or not _on_line(centre, third.point, a3, tol):
        return None
    if float(np.linalg.norm(cross(a2, a3))) <= _GEOMETRY_TOL:
        return None  # the last axis along the middle one: the middle angle is not fixed

    def candidates(platform: _Platform) -> Candidates:
        # The last axis at the pose is w = R_rel w0 (the last turn keeps it): subproblem 2
        # carries w0 to w by the first two turns, Rot(u, θ1) Rot(v0, θ2) w0 = w; its
        # intermediate z = Rot(v0, θ2) w0 = α u + β v0 + γ (u × v0) gives det[u, v, w] =
        # det[u, v0, z] = γ |u × v0|² (v = Rot(u, θ1) v0, w = Rot(u, θ1) z): γ ≥ 0 first is
        # elbow+. The last angle by subproblem 1 on (Rot(u, θ1) Rot(v0, θ2))ᵀ R_rel.
        w = platform.relative @ a3  # (N, 3)
        t1, t2, ok = _subproblem2(a1, a2, np.broadcast_to(a3, w.shape), w)  # (2, N)
        rest = (
            np.swapaxes(rotations_about(a1, t1) @ rotations_about(a2, t2), -1, -2)
            @ platform.relative
        )
        values = {
            first.name: t1[..., None],
            second.name: t2[..., None],
            third.name: _rotation_angle_about(a3, rest)[..., None],
        }
        return values, ok

    if robot.motion == "spherical" and _close(centre, robot.reference[:3], tol):
        return _LegSolver(leg, candidates, ELBOW_MODES, _no_conditions, 0)
    return _LegSolver(leg, candidates, ELBOW_MODES, _centre_stays(centre, robot.length_scale), 3)


def _centre_stays(centre: FloatArray, scale: float) -> Conditions:
    """The conditions of a spherical leg whose platform is not held at its centre: the
    platform's point at the centre stays there, (B − O) / L = 0 (shape (1, N, 3)), and
    their derivatives ∂B/∂pose / L (1, N, 3, 6)."""

    def conditions(platform: _Platform) -> tuple[FloatArray, FloatArray]:
        moved = platform.point(centre)
        gradient = np.swapaxes(platform.motion(moved), -1, -2) / scale  # (N, 3, 6)
        return ((moved - centre) / scale)[None], gradient[None]

    return conditions


class _Arm:
    """A planar 2R arm: first axis through ``base`` (A), second through ``elbow`` (B0),
    carrying the point ``tip`` (C0), every axis along ω = ``axis`` (± for the second).
    :meth:`solve` gives both solutions ordered by the elbow sign
    ω · ((B − A) × (C − B)), positive first (``ELBOW_MODES``)."""

    def __init__(
        self,
        axis: FloatArray,
        second: FloatArray,
        base: FloatArray,
        elbow: FloatArray,
        tip: FloatArray,
    ) -> None:
        self.axis, self.second = axis, second
        self.base, self.elbow, self.tip = base, elbow, tip

    def solve(self, target: FloatArray) -> tuple[FloatArray, FloatArray, BoolArray, FloatArray]:
        """Angles ``(θ1, θ2)`` (2, N) putting the tip at ``target`` (N, 3) (the elbow angle
        by subproblem 3, the distance |C − A|, then θ1 by subproblem 1), ``ok`` (2, N), and
        the elbow point B (2, N, 3). The target is taken in the tip's plane (normal to
        ω): the arm reaches nothing else, and the angles do not depend on its height."""
        target = target - _dot(target - self.tip, self.axis)[..., None] * self.axis
        reach = np.linalg.norm(target - self.base, axis=1)
        t2, ok = _subproblem3(self.second, self.elbow, self.tip, self.base, reach)
        turned = self.elbow + np.einsum(
            "...ij,j->...i", rotations_about(self.second, t2), self.tip - self.elbow
        )  # (2, N, 3)
        t1 = _subproblem1(self.axis, turned - self.base, target - self.base)
        elbow = self.base + np.einsum(
            "...ij,j->...i", rotations_about(self.axis, t1), self.elbow - self.base
        )
        sign = _dot(self.axis, cross(elbow - self.base, target - elbow))  # (2, N)
        swap = sign[0] < 0
        order = np.where(swap, 1, 0), np.where(swap, 0, 1)
        rows = np.arange(target.shape[0])
        pick = [np.stack([x[order[0], rows], x[order[1], rows]]) for x in (t1, t2, elbow)]
        return pick[0], pick[1], ok, pick[2]


def _planar_arm(leg: Leg, types: list[JointType]) -> tuple[Joint, ...] | None:
    """The joints of a leg of ``types`` (all R) to the platform frame, its axes parallel."""
    found = _one_chain(leg, types, False)
    if found is None:
        return None
    _, joints = found
    return joints if _parallel([j.axes[0] for j in joints]) else None


def _planar_conditions(robot: Robot, axis: FloatArray) -> tuple[Conditions | None, int]:
    """A 3-DOF planar leg's conditions: none where the declared motion keeps it in its
    plane, not written otherwise."""
    return (_no_conditions, 0) if _kept_planar(robot, axis) else (None, 0)


def _rrr_planar_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R R R`` to the platform frame, the three axes along z (planar 3-RRR)."""
    joints = _planar_arm(leg, [JointType.R] * 3)
    if joints is None:
        return None
    first, second, third = joints
    tol = _GEOMETRY_TOL * robot.length_scale
    w = first.axes[0]
    if _on_line(second.point, first.point, w, tol) or _on_line(third.point, second.point, w, tol):
        return None  # an axis on the previous one: no distance fixes the elbow
    arm = _Arm(w, second.axes[0], first.point, second.point, third.point)

    def candidates(platform: _Platform) -> Candidates:
        # C = A + Rot(ω1, θ1)(B0 − A + Rot(ω2, θ2)(C0 − B0)) (the last R keeps its axis
        # point): the 2R arm to C, then the last angle from the remaining rotation.
        t1, t2, ok, _ = arm.solve(platform.point(third.point))
        rest = (
            np.swapaxes(rotations_about(w, t1) @ rotations_about(second.axes[0], t2), -1, -2)
            @ platform.relative
        )
        values = {
            first.name: t1[..., None],
            second.name: t2[..., None],
            third.name: _rotation_angle_about(third.axes[0], rest)[..., None],
        }
        return values, ok

    return _LegSolver(leg, candidates, ELBOW_MODES, *_planar_conditions(robot, w))


def _rr_planar_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R R`` to the platform frame, the two axes along z: a 2R arm whose distal link is
    the platform (the five-bar's first leg), its end point the platform's reference
    point; one condition, the platform's turn about ω equal to the distal link's."""
    joints = _planar_arm(leg, [JointType.R] * 2)
    if joints is None:
        return None
    first, second = joints
    tol = _GEOMETRY_TOL * robot.length_scale
    w, w2 = first.axes[0], second.axes[0]
    tip = robot.reference[:3].copy()
    if _on_line(second.point, first.point, w, tol) or _on_line(tip, second.point, w, tol):
        return None
    arm = _Arm(w, w2, first.point, second.point, tip)
    along = float(w @ w2)  # ±1: the second angle turns the distal link by ±θ2 about ω

    def candidates(platform: _Platform) -> Candidates:
        t1, t2, ok, _ = arm.solve(platform.position)
        return {first.name: t1[..., None], second.name: t2[..., None]}, ok

    def conditions(platform: _Platform) -> tuple[FloatArray, FloatArray]:
        # c = wrap(ψ − φ): ψ the platform's turn about ω (R_rel = Rot(ω, ψ) in the plane),
        # φ = θ1 ± θ2 the distal link's (2, N, 1). ∂ψ/∂r_k = ω · a_k (the axis angle k
        # turns about); the arm's tip moves as dC = θ1' ω × (B − A) + φ' ω × (C − B), so
        # φ' = u · dC / (ω · ((C − B) × u)), u = (B − A)' (normal to ω).
        target = platform.position
        t1, t2, _, elbow = arm.solve(target)
        psi = _rotation_angle_about(w, platform.relative)  # (N,)
        phi = t1 + along * t2
        values = (psi - phi + np.pi) % (2 * np.pi) - np.pi
        u = _normal(elbow - first.point, w)  # (2, N, 3)
        v = target - elbow
        motion = platform.motion(target)  # (N, 6, 3): dC per pose coordinate
        turns = np.concatenate([np.zeros((target.shape[0], 3)), platform.turning @ w], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            dphi = np.einsum("kni,nji->knj", u, motion) / _dot(w, cross(v, u))[..., None]
        return values[..., None], (turns - dphi)[:, :, None, :]

    if not _kept_planar(robot, w):
        return _LegSolver(leg, candidates, ELBOW_MODES)
    return _LegSolver(leg, candidates, ELBOW_MODES, conditions, 1, per_solution=True)


def _smg_chain(leg: Leg, robot: Robot) -> tuple[Joint, Joint, Joint, Joint] | None:
    """The column, arm, forearm and top joints of an SMG leg (:func:`_smg_leg`), or
    ``None`` for a leg of another geometry."""
    types = [JointType.R, JointType.PA, JointType.PA, JointType.R]
    found = _one_chain(leg, types, False)
    if found is None or robot.motion != "schoenflies":
        return None
    _, (column, arm, forearm, top) = found
    assert arm.link is not None and forearm.link is not None  # guaranteed by the loader
    tol = _GEOMETRY_TOL * robot.length_scale
    w, u = column.axes[0], arm.axes[0]
    t1, t2 = arm.link, forearm.link
    if not (_parallel([w, top.axes[0], _Z]) and _parallel([u, forearm.axes[0]])):
        return None
    if abs(float(u @ w)) > _GEOMETRY_TOL or max(abs(float(t1 @ u)), abs(float(t2 @ u))) > tol:
        return None  # the arms leave the leg's vertical plane
    if not (
        _on_line(arm.point, column.point, w, tol)
        and _close(forearm.point, arm.point + t1, tol)
        and _close(forearm.point + t2, top.point, tol)
    ):
        return None
    return column, arm, forearm, top


def _smg_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``R Pa Pa R`` to the platform frame (McGill SMG): both R axes along the base z axis,
    the two parallelograms of one axis u normal to z, hung one from the other (the
    second's parent pivot the first's child pivot, the first's parent pivot on the
    column's axis, the last R through the second's child pivot), in a robot declaring
    ``motion: schoenflies`` (rx, ry at the reference's: the leg reaches every such pose)."""
    found = _smg_chain(leg, robot)
    if found is None:
        return None
    column, arm, forearm, top = found
    assert arm.link is not None and forearm.link is not None  # guaranteed by the loader
    tol = _GEOMETRY_TOL * robot.length_scale
    w, u = column.axes[0], arm.axes[0]
    t1, t2 = arm.link, forearm.link
    top_point = top.point
    # A point X of the last axis moves to C = B + Rot(ω, θ)(X − B + R1 t1 − t1 + R2 t2 − t2)
    # (R_k = Rot(u, φ_k): the parallelograms translate their output links on circles):
    # with t_k = t_k' + (t_k·u) u, C − B = Rot(ω, θ)(c + R1 t1' + R2 t2'), c = X − t1 − t2
    # − B + ((t1 + t2)·u) u fixed (every term exact, whatever the file's rounding).
    offset = top_point - arm.link - forearm.link - column.point
    offset = offset + float((t1 + t2) @ u) * u
    u_h = _normal(u, w)
    side = cross(w, u_h)  # the leg plane's horizontal direction, on the reference's reach
    side = side if float(side @ (top_point - column.point)) > 0 else -side
    if float(np.linalg.norm(_normal(top_point - column.point, w))) <= tol:
        return None  # the platform pivot on the column's axis: no turn of it fixed
    lengths = float(np.linalg.norm(_normal(t1, u))), float(np.linalg.norm(_normal(t2, u)))

    def candidates(platform: _Platform) -> Candidates:
        # The column turns u to be normal to Rot(ω, θ)ᵀ(C − B) − c: (Rot(ω, θ) u)·g = u·c,
        # g = C − B, two turns θ0 ± acos(k) about the direction of g', the one whose reach
        # (``side``) faces g' taken. In the leg's plane D = Rot(ω, θ)ᵀ g − c = R1 t1' + R2
        # t2': the elbow E = a D̂ ∓ h (u × D̂), a = (L1² − L2² + d²) / 2d, h = √(L1² − a²),
        # d = |D|; u · (t1 × t2) = −h'd for E = a D̂ + h'(u × D̂), so −h first is elbow+.
        # Then φ1, φ2 by subproblem 1, and the last R from Rot(ω, θ) Rot(ω_top, θ_top) = R_rel.
        g = platform.point(top_point) - column.point
        g_h = _normal(g, w)
        norm_h = np.linalg.norm(g_h, axis=1)
        k = (float(u @ offset) - float(u @ w) * _dot(g, w)) / (
            float(np.linalg.norm(u_h)) * np.where(norm_h > tol, norm_h, 1.0)
        )
        # The platform pivot on the column's axis (within 1e-9 of the length scale): every
        # turn of the column reaches it, a continuum of assemblies (gcasing.verdict.continua);
        # the reference's turn, 0, is the one given.
        on_axis = norm_h <= tol
        ok_turn = (np.abs(k) <= 1.0) | on_axis
        spread = np.arccos(np.clip(k, -1.0, 1.0))
        theta0 = _subproblem1(w, np.broadcast_to(u_h, g.shape), g_h)
        turns = np.stack([theta0 + spread, theta0 - spread])  # (2, N)
        facing = _dot(np.einsum("knij,j->kni", rotations_about(w, turns), side), g_h[None])
        theta = np.where(on_axis, 0.0, np.where(facing[0] >= facing[1], turns[0], turns[1]))
        back = np.swapaxes(rotations_about(w, theta), -1, -2)
        D = _normal(np.einsum("nij,nj->ni", back, g) - offset, u)
        d = np.linalg.norm(D, axis=1)
        safe = np.where(d > 0, d, 1.0)
        along = (lengths[0] ** 2 - lengths[1] ** 2 + d**2) / (2 * safe)
        h2 = lengths[0] ** 2 - along**2
        ok = (h2 >= -_ROOT_TOL * lengths[0] ** 2) & (d > 0) & ok_turn
        h = np.sqrt(np.maximum(h2, 0.0)) * np.array([-1.0, 1.0])[:, None]  # (2, N)
        unit = D / safe[:, None]
        elbow = along[:, None] * unit + h[..., None] * cross(u, unit)  # (2, N, 3)
        phi1 = _subproblem1(u, np.broadcast_to(t1, elbow.shape), elbow)
        phi2 = _subproblem1(u, np.broadcast_to(t2, elbow.shape), D - elbow)
        last = _rotation_angle_about(top.axes[0], back @ platform.relative)
        values = {
            column.name: np.broadcast_to(theta, (2, theta.shape[0]))[..., None],
            arm.name: phi1[..., None],
            forearm.name: phi2[..., None],
            top.name: np.broadcast_to(last, (2, last.shape[0]))[..., None],
        }
        return values, np.stack([ok, ok])

    return _LegSolver(leg, candidates, ELBOW_MODES, _no_conditions, 0)


RECOGNISERS = (_rpr_leg, _spherical_rrr_leg, _rrr_planar_leg, _rr_planar_leg, _smg_leg)
"""This module's recognisers, in the order :func:`gcasing.kinematics.legs.closed_form` tries them
(after those of :mod:`gcasing.kinematics.legs_spatial`)."""
