"""Closed-form inverse kinematics of standard legs, for stacks of full platform poses.

When every leg of a robot is of a kind recognised here and the platform pose is
fully determined (a task of all six coordinates, or a declared ``motion:
translational``), the joint values of a pose follow from the pose alone, leg by
leg, with no closure iterations. :class:`gcasing.kinematics.Kinematics` and
:class:`gcasing.batch.BatchKinematics` then use :class:`ClosedForm` instead of
their numeric solves (which stay the reference the closed forms are tested
against).

Recognised legs (joints from the base; geometry read at the reference
configuration, where every frame is world-aligned, so a chain's motion is the
product of exponentials of its reference twists, Murray, Li, Sastry, "A
Mathematical Introduction to Robotic Manipulation", 1994, §3.2):

- ``U P`` with a spherical end, and ``U P U`` (UPS of the Gough–Stewart
  platform, UPU of the 3-UPU): the prismatic axis on the line from the base U
  centre to the wrist centre (the platform sphere, or the platform U centre);
- ``P`` then branches that are each one ``SS`` rod (Delta-linear, VERNE): the
  slider under the rods;
- ``P R Pa R`` (Orthoglide): the first R axis through the parallelogram's
  parent pivot, the last R axis through its child pivot.

A leg with several solutions (slider above or below, the two solutions of a
two-axis subproblem) takes, pose by pose, the one nearest a start configuration
(the previous pose, or the reference), so that a scan keeps one working mode.
An SS rod's first sphere turns by the minimal rotation that carries the rod from
its reference direction to its current one (no spin about the rod); see
``docs/conventions.md``, "Closed-form legs".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.model import Joint, JointType, Leg, Robot, rotation_from_pose, rotations_about

if TYPE_CHECKING:
    from gcasing.kinematics import Kinematics

__all__ = ["ClosedForm", "closed_form"]

_GEOMETRY_TOL = 1e-9  # relative to the length scale (points) or absolute (unit vectors)
_ROOT_TOL = 1e-12  # a discriminant above -this (relative) is a double root, not none

BoolArray = npt.NDArray[np.bool_]
Candidate = tuple[dict[str, FloatArray], BoolArray]
"""Joint name → model coordinates (N, k) (quaternions (N, 4) for spheres), and ``ok`` (N,)."""


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(np.einsum("...i,...i->...", a, b), dtype=float)


def _subproblem1(axis: FloatArray, u: FloatArray, v: FloatArray) -> FloatArray:
    """Angles θ (N,) with ``Rot(axis, θ) u = v`` (u, v (N, 3), relative to a point of the
    axis): Paden–Kahan subproblem 1, Murray, Li, Sastry (1994), §3.3.1:
    θ = atan2(ω · (u' × v'), u' · v'), u', v' the projections normal to ω."""
    u_p = u - _dot(u, axis)[..., None] * axis
    v_p = v - _dot(v, axis)[..., None] * axis
    return np.asarray(np.arctan2(_dot(axis, np.cross(u_p, v_p)), _dot(u_p, v_p)), dtype=float)


def _subproblem2(
    first: FloatArray, second: FloatArray, p: FloatArray, q: FloatArray
) -> list[tuple[FloatArray, FloatArray, BoolArray]]:
    """The two solutions ``(θ1, θ2, ok)`` of ``Rot(first, θ1) Rot(second, θ2) p = q`` for
    unit axes through one point (p, q (N, 3) relative to it): Paden–Kahan subproblem 2,
    Murray, Li, Sastry (1994), §3.3.1 — through the intermediate point
    z = α ω1 + β ω2 ± γ (ω1 × ω2) with

    α = ((ω1·ω2)(ω2·p) − ω1·q) / ((ω1·ω2)² − 1),
    β = ((ω1·ω2)(ω1·q) − ω2·p) / ((ω1·ω2)² − 1),
    γ² = (|p|² − α² − β² − 2αβ (ω1·ω2)) / |ω1 × ω2|²;

    then θ2 from ``Rot(ω2, θ2) p = z`` and θ1 from ``Rot(ω1, θ1) z = q`` (subproblem 1).
    ``ok`` is false where γ² < 0 (no real solution)."""
    c = float(first @ second)
    normal = np.cross(first, second)
    den = c * c - 1.0
    alpha = (c * _dot(second, p) - _dot(first, q)) / den
    beta = (c * _dot(first, q) - _dot(second, p)) / den
    gamma2 = (_dot(p, p) - alpha**2 - beta**2 - 2 * alpha * beta * c) / float(normal @ normal)
    ok = gamma2 >= -_ROOT_TOL * np.maximum(_dot(p, p), 1.0)
    gamma = np.sqrt(np.maximum(gamma2, 0.0))
    out = []
    for sign in (1.0, -1.0):
        z = (
            alpha[..., None] * first
            + beta[..., None] * second
            + (sign * gamma)[..., None] * normal
        )
        out.append((_subproblem1(first, z, q), _subproblem1(second, p, z), ok))
    return out


def _slider_under_sphere(
    axis: FloatArray, offset: FloatArray, length: float
) -> list[tuple[FloatArray, BoolArray]]:
    """The two slider values ``s`` (with ``ok``) at which ``|offset − s·axis| = length``:
    the intersection of the slider's line with the sphere of radius ``length`` about the
    target, s = a·D ± √((a·D)² − |D|² + L²), ``offset`` = D (N, 3) from the slider's
    point at s = 0 to the target. ``ok`` is false where the discriminant is negative
    (the target is farther than ``length`` from the line)."""
    along = _dot(offset, axis)
    disc = along**2 - _dot(offset, offset) + length**2
    ok = disc >= -_ROOT_TOL * length**2
    root = np.sqrt(np.maximum(disc, 0.0))
    return [(along + root, ok), (along - root, ok)]


def _quaternion_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """The minimal rotation taking directions ``a`` to ``b`` (N, 3), as quaternions (N, 4),
    Pinocchio's (x, y, z, w) order: q ∝ (a × b, |a||b| + a·b) (about a × b; the rule for
    an SS rod's idle spin, docs/conventions.md)."""
    q = np.concatenate(
        [
            np.cross(a, b),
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
    x = np.cross(axis, helper)
    x = x / np.linalg.norm(x)
    return _subproblem1(axis, np.broadcast_to(x, rotation.shape[:-1]), rotation @ x)


@dataclass(frozen=True)
class _Platform:
    """Where reference points go for a stack of poses: x ↦ R_rel (x − p_ref) + p."""

    relative: FloatArray  # (N, 3, 3): R(pose) R(reference)ᵀ
    position: FloatArray  # (N, 3)
    reference: FloatArray  # (3,)

    def point(self, x: FloatArray) -> FloatArray:
        return np.asarray(self.relative @ (x - self.reference) + self.position, dtype=float)


def _rotations(pose: FloatArray) -> FloatArray:
    """Rz(rz) Ry(ry) Rx(rx) of poses (N, 6), as :func:`gcasing.model.rotation_from_pose`."""
    e = np.eye(3)
    return np.asarray(
        rotations_about(e[2], pose[:, 5])
        @ rotations_about(e[1], pose[:, 4])
        @ rotations_about(e[0], pose[:, 3]),
        dtype=float,
    )


@dataclass(frozen=True)
class _LegSolver:
    """One leg's closed form: ``candidates(platform)`` lists its solutions."""

    leg: Leg
    candidates: Callable[[_Platform], list[Candidate]]


def _close(a: FloatArray, b: FloatArray, tol: float) -> bool:
    return bool(np.linalg.norm(np.asarray(a) - np.asarray(b)) <= tol)


def _on_line(point: FloatArray, line_point: FloatArray, axis: FloatArray, tol: float) -> bool:
    d = point - line_point
    return bool(np.linalg.norm(d - (d @ axis) * axis) <= tol)


def _up_leg(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``U P`` to a sphere, or ``U P U`` to the platform frame (UPS, UPU)."""
    if len(leg.branches) != 1:
        return None
    ((branch, chain),) = leg.chains()
    types = [j.type for j in chain]
    tol = _GEOMETRY_TOL * robot.length_scale
    R_ref, p_ref = rotation_from_pose(robot.reference), robot.reference[:3]
    if types == [JointType.U, JointType.P] and branch.spherical_end:
        base, slider = chain
        wrist: Joint | None = None
        centre = R_ref @ branch.attachment + p_ref
    elif types == [JointType.U, JointType.P, JointType.U] and not branch.spherical_end:
        base, slider, wrist = chain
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

    def candidates(platform: _Platform) -> list[Candidate]:
        v = platform.point(centre) - base.point
        length = np.linalg.norm(v, axis=1)
        ok_length = length > tol
        s = (length - length0) * sense  # |arm + s u| = |v| along the leg line
        unit = v / np.where(ok_length, length, 1.0)[:, None]
        out: list[Candidate] = []
        for t1, t2, ok in _subproblem2(a1, a2, np.broadcast_to(direction0, v.shape), unit):
            values = {base.name: np.stack([t1, t2], axis=1), slider.name: s[:, None]}
            if wrist is not None:
                # Rot(b1, θ3) Rot(b2, θ4) = (Rot(a1, θ1) Rot(a2, θ2))ᵀ R_rel: θ3 from the
                # image of b2 (which Rot(b2) keeps), θ4 from that of b1 (subproblem 1).
                b1, b2 = wrist.axes[0], wrist.axes[1]
                R12 = rotations_about(a1, t1) @ rotations_about(a2, t2)
                M = np.swapaxes(R12, 1, 2) @ platform.relative
                t3 = _subproblem1(b1, np.broadcast_to(b2, v.shape), M @ b2)
                t4 = _subproblem1(
                    b2,
                    np.broadcast_to(b1, v.shape),
                    np.einsum("nji,nj->ni", rotations_about(b1, t3), M @ b1),
                )
                values[wrist.name] = np.stack([t3, t4], axis=1)
            out.append((values, ok & ok_length))
        return out

    return _LegSolver(leg, candidates)


def _slider_rods(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``P`` then branches of one ``SS`` rod each (Delta-linear, VERNE)."""
    if [j.type for j in leg.joints] != [JointType.P] or not leg.branches:
        return None
    if any(
        [j.type for j in b.joints] != [JointType.SS] or not b.spherical_end for b in leg.branches
    ):
        return None
    (slider,) = leg.joints
    u = slider.axes[0]
    R_ref, p_ref = rotation_from_pose(robot.reference), robot.reference[:3]
    rods = [(b.joints[0], R_ref @ b.attachment + p_ref) for b in leg.branches]

    def candidates(platform: _Platform) -> list[Candidate]:
        first, far0 = rods[0]
        rod0 = far0 - first.point
        out: list[Candidate] = []
        for s, ok in _slider_under_sphere(
            u, platform.point(far0) - first.point, float(np.linalg.norm(rod0))
        ):
            values = {slider.name: s[:, None]}
            for rod, far in rods:
                # The rod from its first sphere (moved with the slider) to its far one.
                now = platform.point(far) - rod.point - s[:, None] * u
                values[rod.name] = _quaternion_between(
                    np.broadcast_to(far - rod.point, now.shape), now
                )
            out.append((values, ok))
        return out

    return _LegSolver(leg, candidates)


def _slider_parallelogram(leg: Leg, robot: Robot) -> _LegSolver | None:
    """``P R Pa R`` to the platform frame (Orthoglide)."""
    if len(leg.branches) != 1:
        return None
    ((branch, chain),) = leg.chains()
    if [j.type for j in chain] != [JointType.P, JointType.R, JointType.PA, JointType.R]:
        return None
    if branch.spherical_end:
        return None
    slider, first, pa, last = chain
    assert pa.link is not None  # guaranteed by the loader
    tol = _GEOMETRY_TOL * robot.length_scale
    w, v, link, w_last = first.axes[0], pa.axes[0], pa.link, last.axes[0]
    u = slider.axes[0]
    if not _on_line(pa.point, first.point, w, tol) or not _close(last.point, pa.point + link, tol):
        return None  # the R axes do not pass through the parallelogram's pivots
    if abs(float(np.cross(w, v) @ np.cross(w, v))) <= _GEOMETRY_TOL:
        return None  # parallel axes: not a two-axis subproblem
    centre = last.point  # the child pivot, on the last R axis

    def candidates(platform: _Platform) -> list[Candidate]:
        offset = platform.point(centre) - pa.point
        out: list[Candidate] = []
        for s, ok_s in _slider_under_sphere(u, offset, float(np.linalg.norm(link))):
            # Rot(w, θ) Rot(v, φ) link = offset − s u: the R then the parallelogram's turn
            # (its child pivot turns back by −φ, so the link only translates).
            y = offset - s[:, None] * u
            for theta, phi, ok in _subproblem2(w, v, np.broadcast_to(link, y.shape), y):
                # Rot(w, θ) Rot(w_last, θ_last) = R_rel: the last R's angle.
                rest = np.swapaxes(rotations_about(w, theta), 1, 2) @ platform.relative
                values = {
                    slider.name: s[:, None],
                    first.name: theta[:, None],
                    pa.name: phi[:, None],
                    last.name: _rotation_angle_about(w_last, rest)[:, None],
                }
                out.append((values, ok & ok_s))
        return out

    return _LegSolver(leg, candidates)


_RECOGNISERS = (_up_leg, _slider_rods, _slider_parallelogram)


class ClosedForm:
    """Closed-form inverse kinematics of every leg of a robot, on stacks of poses.

    Built by :func:`closed_form`; :meth:`solve` gives the configurations (the
    layout of :class:`gcasing.kinematics.Kinematics`) of full platform poses.
    """

    def __init__(self, kinematics: Kinematics, solvers: list[_LegSolver]) -> None:
        self.robot = kinematics.robot
        self.solvers = solvers
        self._layout = {pj.joint.name: pj for pj in kinematics.joints}

    def solve(self, pose: FloatArray, start: FloatArray) -> tuple[FloatArray, BoolArray]:
        """Configurations (N, nq) at full platform poses (N, 6), each leg in the working
        mode nearest ``start`` (N, nq); and ``ok`` (N, legs): false where a leg has no
        real solution (its row of the configuration is then ``start``'s).

        Nearest: the smallest sum over the leg's R, U, Pa, C angles of the angle moved
        (mod 2π) and over its slider values of the length moved over the length scale;
        an angle is written as the start's plus the wrapped difference, so that joint
        values are continuous along a path.
        """
        R_ref = rotation_from_pose(self.robot.reference)
        platform = _Platform(
            _rotations(pose) @ R_ref.T, pose[:, :3].copy(), self.robot.reference[:3]
        )
        q = start.copy()
        n = pose.shape[0]
        ok_legs = np.zeros((n, len(self.solvers)), dtype=bool)
        for index, solver in enumerate(self.solvers):
            options = solver.candidates(platform)
            written = [self._written(values, start) for values, _ in options]
            cost = np.stack(
                [np.where(ok, self._moved(values, start), np.inf) for (values, ok) in options],
                axis=1,
            )
            best = np.argmin(cost, axis=1)
            found = np.isfinite(cost[np.arange(n), best])
            ok_legs[:, index] = found
            for k, columns in enumerate(written):
                rows = found & (best == k)
                for idx, value in columns:
                    q[np.ix_(rows, idx)] = value[rows]
        return q, ok_legs

    def _written(
        self, values: dict[str, FloatArray], start: FloatArray
    ) -> list[tuple[list[int], FloatArray]]:
        """Configuration columns and values (N, len(columns)) of one candidate."""
        out = []
        for name, value in values.items():
            pj = self._layout[name]
            kind = pj.joint.type
            if kind in (JointType.S, JointType.SS):
                out.append((pj.q_index, value))
                continue
            model = value
            if kind is JointType.PA:
                model = value @ pj.coupling.T  # both pivots: [φ, −φ]
            near = start[:, pj.q_index]
            angular = self._angular(pj.joint, len(pj.q_index))
            wrapped = near + (model - near + np.pi) % (2 * np.pi) - np.pi
            out.append((pj.q_index, np.where(angular, wrapped, model)))
        return out

    def _moved(self, values: dict[str, FloatArray], start: FloatArray) -> FloatArray:
        """How far a candidate is from ``start`` (N,): angles mod 2π, lengths / length scale."""
        total = np.zeros(start.shape[0])
        for name, value in values.items():
            pj = self._layout[name]
            if pj.joint.type in (JointType.S, JointType.SS):
                continue  # spheres follow the other joints
            columns = pj.q_index[: pj.joint.coordinates]
            gap = value - start[:, columns]
            angular = self._angular(pj.joint, len(columns))
            wrapped = np.abs((gap + np.pi) % (2 * np.pi) - np.pi)
            length = np.abs(gap) / self.robot.length_scale
            total += np.sum(np.where(angular, wrapped, length), axis=1)
        return total

    @staticmethod
    def _angular(joint: Joint, columns: int) -> BoolArray:
        """Which of a joint's configuration columns are angles."""
        if joint.type is JointType.P:
            return np.zeros(columns, dtype=bool)
        if joint.type is JointType.C:
            return np.array([True, False][:columns])
        return np.ones(columns, dtype=bool)


def closed_form(kinematics: Kinematics) -> ClosedForm | None:
    """The closed form of every leg of ``kinematics.robot``, or ``None`` when some leg is
    not of a recognised kind (module docstring) or is mounted on the platform."""
    solvers: list[_LegSolver] = []
    for leg in kinematics.robot.legs:
        if leg.mount != "base":
            return None
        solver = next(
            (s for s in (r(leg, kinematics.robot) for r in _RECOGNISERS) if s is not None), None
        )
        if solver is None:
            return None
        solvers.append(solver)
    return ClosedForm(kinematics, solvers)
