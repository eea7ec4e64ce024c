"""Closed-form inverse kinematics of the spatial legs (:data:`RECOGNISERS`, read by
:func:`gcasing.kinematics.legs.closed_form`; the shared pieces,
:mod:`gcasing.kinematics.legs_base`).

Each recogniser reads one leg's geometry at the reference configuration and returns
its :class:`gcasing.kinematics.legs_base._LegSolver`, or ``None`` for a leg of another
kind: ``U P`` to a sphere and ``U P U`` (UPS, UPU), ``P`` then ``SS`` rods
(Delta-linear, VERNE), ``P R Pa R`` (Orthoglide), ``R R R`` to a point with the first
two axes meeting (Solo-12), ``R P`` and ``P R`` to a sphere with the slider normal to
the R axis (3-RPS, 3-PRS). The list of recognised legs and their working modes is
:mod:`gcasing.kinematics.legs`'s docstring.
"""

from __future__ import annotations

import numpy as np

from gcasing._arrays import FloatArray, cross
from gcasing.kinematics.legs_base import (
    _GEOMETRY_TOL,
    _SLIDER_MODES,
    _U_MODES,
    BoolArray,
    Candidates,
    _at_reference,
    _axes_meet,
    _close,
    _dot,
    _LegSolver,
    _on_line,
    _one_chain,
    _plane_condition,
    _Platform,
    _product_modes,
    _quaternion_between,
    _rotation_angle_about,
    _slider_under_sphere,
    _subproblem1,
    _subproblem2,
    _subproblem3,
    _turned_slider,
)
from gcasing.model.robot import Joint, JointType, Leg, Robot, rotation_from_pose, rotations_about

__all__ = ["RECOGNISERS"]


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


RECOGNISERS = (_up_leg, _slider_rods, _slider_parallelogram, _rrr_to_point, _rps_leg, _prs_leg)
