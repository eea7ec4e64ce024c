"""Batched kinematics: closure solved for N poses at once with array operations.

The Pinocchio tree of :class:`gcasing.kinematics.Kinematics` is evaluated here
by plain numpy on stacks of configurations — same joints, same placements, same
configuration vector (quaternions for spheres), same residual — so that a batch
of poses is solved with a few vectorised Newton steps instead of one Pinocchio
call per pose. Joint screws come out in exactly the order and basis of
:meth:`Kinematics.screws`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcasing._arrays import FloatArray
from gcasing._arrays import cross as _cross
from gcasing.kinematics import Kinematics
from gcasing.model import POSE_COORDINATES, rotations_about

__all__ = ["PREDICTORS", "BatchKinematics", "BatchSolution"]

_REVOLUTE, _PRISMATIC, _HELICAL, _SPHERICAL = range(4)
# Weights of the polynomial predictor through the last n equally spaced solutions.
PREDICTORS = {2: (2.0, -1.0), 3: (3.0, -3.0, 1.0), 4: (4.0, -6.0, 4.0, -1.0)}
_STOP = 1e-13  # scaled residual at which a pose stops (as gcasing.kinematics)


def _rotation_from_quaternion(q: FloatArray) -> FloatArray:
    """Quaternions (N, 4) in Pinocchio's (x, y, z, w) order → rotations (N, 3, 3)."""
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def _quaternion_step(q: FloatArray, omega: FloatArray) -> FloatArray:
    """``q ⊗ exp(ω / 2)``: a local angular increment ω (N, 3), as ``pin.integrate`` does."""
    angle = np.linalg.norm(omega, axis=1)
    half = 0.5 * angle
    small = angle < 1e-12
    factor = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    dx, dy, dz = (omega * factor[:, None]).T
    dw = np.cos(half)
    x, y, z, w = q.T
    out = np.stack(
        [
            w * dx + x * dw + y * dz - z * dy,
            w * dy - x * dz + y * dw + z * dx,
            w * dz + x * dy - y * dx + z * dw,
            w * dw - x * dx - y * dy - z * dz,
        ],
        axis=1,
    )
    return np.asarray(out / np.linalg.norm(out, axis=1, keepdims=True), dtype=float)


def _log3(R: FloatArray) -> FloatArray:
    """Rotation vectors of rotations (N, 3, 3), for angles below π."""
    trace = np.trace(R, axis1=1, axis2=2)
    angle = np.arccos(np.clip((trace - 1.0) / 2.0, -1.0, 1.0))
    vee = 0.5 * np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1
    )
    sine = np.sin(angle)
    small = angle < 1e-6
    factor = np.where(small, 1.0 + angle**2 / 6.0, angle / np.where(small, 1.0, sine))
    return np.asarray(vee * factor[:, None], dtype=float)


@dataclass(frozen=True)
class BatchSolution:
    """Configurations, poses and closure residuals of N poses (``ok`` where assembled)."""

    q: FloatArray  # (N, nq)
    pose: FloatArray  # (N, 6)
    residual: FloatArray  # (N,), in the robot's length unit
    ok: FloatArray  # (N,) bool
    iterations: int


class BatchKinematics:
    """Vectorised evaluation of a :class:`Kinematics` tree."""

    def __init__(self, kinematics: Kinematics) -> None:
        import pinocchio as pin

        self.kin = kinematics
        model = kinematics.model
        self.n = model.njoints
        self.parent = [int(p) for p in model.parents]
        self.offset = [np.array(model.jointPlacements[j].translation) for j in range(self.n)]
        self.kind: list[int] = [-1]
        self.axis: list[FloatArray] = [np.zeros(3)]
        self.pitch: list[float] = [0.0]
        self.idx_q = [0] + [int(model.joints[j].idx_q) for j in range(1, self.n)]
        self.idx_v = [0] + [int(model.joints[j].idx_v) for j in range(1, self.n)]
        for j in range(1, self.n):
            joint = model.joints[j]
            name = joint.shortname()
            inner = joint.extract()
            if name == "JointModelRevoluteUnaligned":
                self.kind.append(_REVOLUTE)
            elif name == "JointModelPrismaticUnaligned":
                self.kind.append(_PRISMATIC)
            elif name == "JointModelHelicalUnaligned":
                self.kind.append(_HELICAL)
                self.pitch.append(float(inner.pitch))
            elif name == "JointModelSpherical":
                self.kind.append(_SPHERICAL)
            else:  # pragma: no cover - Kinematics builds only these
                raise NotImplementedError(name)
            if name != "JointModelHelicalUnaligned":
                self.pitch.append(0.0)
            self.axis.append(
                np.array(inner.axis) if name != "JointModelSpherical" else np.zeros(3)
            )
        self.tips = kinematics.tips
        self.tip_parent = [int(model.frames[t.frame_id].parentJoint) for t in self.tips]
        self.tip_offset = [
            np.array(model.frames[t.frame_id].placement.translation) for t in self.tips
        ]
        self.tip_path = []
        for parent in self.tip_parent:
            path = []
            j = parent
            while j > 0:
                path.append(j)
                j = self.parent[j]
            self.tip_path.append(path[::-1])
        self.nv = model.nv
        self.coupling = kinematics.coupling
        self.scale = kinematics.robot.length_scale
        del pin

    # --- forward kinematics -------------------------------------------------------------

    def placements(self, q: FloatArray) -> tuple[list[FloatArray], list[FloatArray]]:
        """World rotations and origins of every joint frame, lists of (N, 3, 3) and (N, 3)."""
        N = q.shape[0]
        rotations: list[FloatArray] = [np.broadcast_to(np.eye(3), (N, 3, 3))]
        origins: list[FloatArray] = [np.zeros((N, 3))]
        for j in range(1, self.n):
            Rp, tp = rotations[self.parent[j]], origins[self.parent[j]]
            kind, qi = self.kind[j], self.idx_q[j]
            offset = self.offset[j]
            if kind == _SPHERICAL:
                R = Rp @ _rotation_from_quaternion(q[:, qi : qi + 4])
                t = tp + Rp @ offset
            elif kind == _PRISMATIC:
                R = Rp
                t = tp + np.einsum("nij,nj->ni", Rp, offset + np.outer(q[:, qi], self.axis[j]))
            else:
                R = Rp @ rotations_about(self.axis[j], q[:, qi])
                local = offset + np.outer(q[:, qi] * self.pitch[j], self.axis[j])
                t = tp + np.einsum("nij,nj->ni", Rp, local)
            rotations.append(R)
            origins.append(t)
        return rotations, origins

    def tip_frames(
        self, rotations: list[FloatArray], origins: list[FloatArray], pose: FloatArray
    ) -> list[tuple[FloatArray, FloatArray]]:
        """World position (N, 3) and rotation (N, 3, 3) of every branch's end frame."""
        Rpl, ppl = _platform(pose)
        out = []
        for tip, parent, offset in zip(self.tips, self.tip_parent, self.tip_offset, strict=True):
            R, t = rotations[parent], origins[parent]
            pos = t + np.einsum("nij,j->ni", R, offset)
            if tip.mount == "platform":
                pos = np.einsum("nij,nj->ni", Rpl, pos) + ppl
                R = Rpl @ R
            out.append((pos, R))
        return out

    def world_jacobian(
        self, rotations: list[FloatArray], origins: list[FloatArray], tip: int
    ) -> FloatArray:
        """Columns (N, 6, nv) of the WORLD Jacobian of ``tip``, gcasing order (ω; v at origin)."""
        N = rotations[0].shape[0]
        J = np.zeros((N, 6, self.nv))
        for j in self.tip_path[tip]:
            R, t, v = rotations[j], origins[j], self.idx_v[j]
            if self.kind[j] == _SPHERICAL:
                for k in range(3):
                    a = R[:, :, k]
                    J[:, :3, v + k] = a
                    J[:, 3:, v + k] = _cross(t, a)
            elif self.kind[j] == _PRISMATIC:
                J[:, 3:, v] = R @ self.axis[j]
            else:
                a = R @ self.axis[j]
                J[:, :3, v] = a
                J[:, 3:, v] = _cross(t, a) + self.pitch[j] * a
        return J

    # --- closure ------------------------------------------------------------------------

    def _targets(self, pose: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
        R, p = _platform(pose)
        out = []
        for tip in self.tips:
            if tip.mount == "base":
                pos = np.einsum("nij,j->ni", R, tip.target_local) + p
                out.append((pos, R @ tip.target_rotation))
            else:
                N = pose.shape[0]
                out.append(
                    (
                        np.broadcast_to(tip.target_local, (N, 3)),
                        np.broadcast_to(tip.target_rotation, (N, 3, 3)),
                    )
                )
        return out

    def _residual(
        self,
        frames: list[tuple[FloatArray, FloatArray]],
        targets: list[tuple[FloatArray, FloatArray]],
    ) -> FloatArray:
        rows = []
        for tip, (pos, R), (tpos, tR) in zip(self.tips, frames, targets, strict=True):
            rows.append((pos - tpos) / self.scale)
            if not tip.spherical:
                rows.append(_log3(R @ np.swapaxes(tR, 1, 2)))
        return np.concatenate(rows, axis=1)

    def residual(self, q: FloatArray, pose: FloatArray) -> FloatArray:
        rotations, origins = self.placements(q)
        return self._residual(self.tip_frames(rotations, origins, pose), self._targets(pose))

    def _jacobian(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int]
    ) -> tuple[FloatArray, FloatArray]:
        rotations, origins = self.placements(q)
        frames = self.tip_frames(rotations, origins, pose)
        Rpl, _ = _platform(pose)
        blocks = []
        for index, tip in enumerate(self.tips):
            J = self.world_jacobian(rotations, origins, index)  # (N, 6, nv), platform frame
            pos = frames[index][0]
            if tip.mount == "platform":
                # v0 is then the velocity of the point at the platform origin.
                J = np.concatenate([Rpl @ J[:, :3], Rpl @ J[:, 3:]], axis=1)
                pos = pos - pose[:, :3]
            # Velocity of the tip point: v0 + ω × p (LOCAL_WORLD_ALIGNED), then model coordinates.
            linear = J[:, 3:] + _cross(np.swapaxes(J[:, :3], 1, 2), pos[:, None, :]).swapaxes(1, 2)
            blocks.append(linear / self.scale)
            if not tip.spherical:
                blocks.append(J[:, :3])
        joint_part = np.concatenate(blocks, axis=1) @ self.coupling
        pose_part = self._pose_columns(frames, self._targets(pose), pose, free_pose)
        return joint_part, pose_part

    def _pose_columns(
        self,
        frames: list[tuple[FloatArray, FloatArray]],
        targets: list[tuple[FloatArray, FloatArray]],
        pose: FloatArray,
        free_pose: list[int],
    ) -> FloatArray:
        """Derivatives (N, rows, len(free_pose)) of the residual by the free pose coordinates.

        A platform-mounted tip moves with the platform and a base-mounted tip's target
        does: a translation moves the point by e_k; an Euler rate turns both by the world
        angular velocity omega_k (Rz Ry Rx: omega_rz = e_z, omega_ry = Rz e_y,
        omega_rx = Rz Ry e_x). The rotation residual log(R tR^T) then moves by
        J_l^-1(phi) omega (a platform tip, turned on the left) or by -J_r^-1(phi) omega
        (a moved target, on the right), with the SO(3) Jacobians of Barfoot, "State
        Estimation for Robotics" (2017), ch. 7.
        """
        N = pose.shape[0]
        rz, ry = pose[:, 5], pose[:, 4]
        omega = {
            3: np.stack([np.cos(rz) * np.cos(ry), np.sin(rz) * np.cos(ry), -np.sin(ry)], axis=1),
            4: np.stack([-np.sin(rz), np.cos(rz), np.zeros(N)], axis=1),
            5: np.broadcast_to(np.array([0.0, 0.0, 1.0]), (N, 3)),
        }
        blocks = []
        for tip, (pos, R), (tpos, tR) in zip(self.tips, frames, targets, strict=True):
            sign = 1.0 if tip.mount == "platform" else -1.0
            moving = pos if tip.mount == "platform" else tpos
            arm = moving - pose[:, :3]
            linear = np.zeros((N, 3, len(free_pose)))
            angular = np.zeros((N, 3, len(free_pose)))
            if not tip.spherical:
                phi = _log3(R @ np.swapaxes(tR, 1, 2))
                inverse = _left_jacobian_inverse(sign * phi)
            for c, k in enumerate(free_pose):
                if k < 3:
                    linear[:, k, c] = sign / self.scale
                    continue
                linear[:, :, c] = sign * _cross(omega[k], arm) / self.scale
                if not tip.spherical:
                    angular[:, :, c] = sign * np.einsum("nij,nj->ni", inverse, omega[k])
            blocks.append(linear)
            if not tip.spherical:
                blocks.append(angular)
        return np.concatenate(blocks, axis=1)

    def integrate(self, q: FloatArray, v_model: FloatArray) -> FloatArray:
        """``pin.integrate`` for every row: model velocities (N, n_coordinates)."""
        v = v_model @ self.coupling.T
        out = q.copy()
        for j in range(1, self.n):
            qi, vi = self.idx_q[j], self.idx_v[j]
            if self.kind[j] == _SPHERICAL:
                out[:, qi : qi + 4] = _quaternion_step(q[:, qi : qi + 4], v[:, vi : vi + 3])
            else:
                out[:, qi] += v[:, vi]
        return out

    def extrapolate(self, *previous: FloatArray) -> FloatArray:
        """The polynomial predictor of configurations one grid step on from
        ``previous`` (newest first, equally spaced): ``2 q1 - q2`` from two,
        ``3 q1 - 3 q2 + q3`` from three, and so on to four; quaternions renormalised."""
        weights = PREDICTORS[len(previous)]
        out = sum(w * q for w, q in zip(weights, previous, strict=True))
        assert isinstance(out, np.ndarray)
        for j in range(1, self.n):
            if self.kind[j] == _SPHERICAL:
                qi = self.idx_q[j]
                first = previous[0][:, qi : qi + 4]
                quaternion = np.zeros_like(first)
                for w, q in zip(weights, previous, strict=True):
                    part = q[:, qi : qi + 4]
                    same = np.einsum("ni,ni->n", first, part) >= 0  # q and -q: one rotation
                    quaternion += w * np.where(same[:, None], part, -part)
                out[:, qi : qi + 4] = quaternion / np.linalg.norm(
                    quaternion, axis=1, keepdims=True
                )
        return out

    def solve(
        self,
        q: FloatArray,
        pose: FloatArray,
        task: dict[str, FloatArray],
        *,
        tol: float,
        max_iterations: int = 30,
    ) -> BatchSolution:
        """Damped Newton from ``(q, pose)`` with the task coordinates set to ``task``."""
        robot = self.kin.robot
        pose = pose.copy()
        for name, values in task.items():
            pose[:, POSE_COORDINATES.index(name)] = values
        if self.kin.legs is not None:
            return self._solve_closed(q, pose, tol)
        free = robot.free_pose()
        q = q.copy()
        r = self.residual(q, pose)
        cost = np.einsum("ni,ni->n", r, r)
        damping = np.full(q.shape[0], 1e-6)
        iterations = 0
        active = np.max(np.abs(r), axis=1) > _STOP
        while np.any(active) and iterations < max_iterations:
            iterations += 1
            idx = np.flatnonzero(active)
            Jq, Jx = self._jacobian(q[idx], pose[idx], free)
            J = np.concatenate([Jq, Jx], axis=2)
            norms = np.linalg.norm(J, axis=1)
            norms[norms == 0] = 1.0
            Js = J / norms[:, None, :]
            A = np.swapaxes(Js, 1, 2) @ Js
            A[:, np.arange(A.shape[1]), np.arange(A.shape[1])] += damping[idx, None] ** 2
            g = np.einsum("nji,nj->ni", Js, r[idx])
            try:
                step = -np.linalg.solve(A, g[:, :, None])[:, :, 0] / norms
            except np.linalg.LinAlgError:
                step = -np.einsum("nij,nj->ni", np.linalg.pinv(A), g) / norms
            n_joint = Jq.shape[2]
            q_new = self.integrate(q[idx], step[:, :n_joint])
            pose_new = pose[idx].copy()
            pose_new[:, free] += step[:, n_joint:]
            r_new = self.residual(q_new, pose_new)
            cost_new = np.einsum("ni,ni->n", r_new, r_new)
            better = cost_new < cost[idx]
            accept = idx[better]
            q[accept], pose[accept], r[accept], cost[accept] = (
                q_new[better],
                pose_new[better],
                r_new[better],
                cost_new[better],
            )
            # The floor keeps J^T J + λ² I invertible (idle rod spins make J^T J singular).
            damping[accept] = np.maximum(damping[accept] / 3.0, 1e-7)
            damping[idx[~better]] *= 4.0
            # Stop where converged, where damping has grown hopeless, and, after a few
            # steps, where the residual is still far from zero (out of reach).
            far = (iterations >= 8) & (np.max(np.abs(r), axis=1) > 1e-3)
            active = (np.max(np.abs(r), axis=1) > _STOP) & (damping < 1e6) & ~far
        residual = np.max(np.abs(r), axis=1) * self.scale
        return BatchSolution(q, pose, residual, residual <= tol * self.scale, iterations)

    def _solve_closed(self, q: FloatArray, pose: FloatArray, tol: float) -> BatchSolution:
        """Poses the task fixes, by the legs' closed forms (:mod:`gcasing.legs`), each leg
        in the working mode nearest ``q``'s; ``ok`` where every leg reaches and the
        closure residual (of this tree) is within ``tol``."""
        assert self.kin.legs is not None
        robot = self.kin.robot
        fixed = [k for k, name in enumerate(POSE_COORDINATES) if name not in robot.task]
        pose[:, fixed] = robot.reference[fixed]  # declared motion: reference orientation
        q, reached = self.kin.legs.solve(pose, q)
        residual = np.max(np.abs(self.residual(q, pose)), axis=1) * self.scale
        ok = np.all(reached, axis=1) & (residual <= tol * self.scale)
        return BatchSolution(q, pose, residual, ok, 0)

    def screws(self, q: FloatArray, pose: FloatArray) -> list[FloatArray]:
        """Per branch chain, its screws (N, n_rows, 6) in the rows of :meth:`Kinematics.screws`."""
        rotations, origins = self.placements(q)
        frames = self.tip_frames(rotations, origins, pose)
        Rpl, ppl = _platform(pose)
        out = []
        for index, tip in enumerate(self.tips):
            J = self.world_jacobian(rotations, origins, index) @ self.coupling  # (N, 6, ncoord)
            if tip.mount == "platform":
                omega = Rpl @ J[:, :3]
                v = Rpl @ J[:, 3:] + _cross(ppl[:, None, :], np.swapaxes(omega, 1, 2)).swapaxes(
                    1, 2
                )
                J = np.concatenate([omega, v], axis=1)
            rows = [np.swapaxes(J[:, :, pj.columns], 1, 2) for pj in tip.joints]
            if tip.spherical:
                pos = frames[index][0]
                eye = np.broadcast_to(np.eye(3), (pos.shape[0], 3, 3))
                rows.append(np.concatenate([eye, _cross(pos[:, None, :], eye)], axis=2))
            out.append(np.concatenate(rows, axis=1))
        return out


def _left_jacobian_inverse(phi: FloatArray) -> FloatArray:
    """J_l^-1 of rotation vectors (N, 3): I - [phi]/2 + (1/t^2 - (1 + cos t)/(2 t sin t)) [phi]^2
    (Barfoot, "State Estimation for Robotics", 2017, ch. 7); J_r^-1(phi) = J_l^-1(-phi)."""
    theta = np.linalg.norm(phi, axis=1)
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    coefficient = np.where(
        small,
        1.0 / 12.0 + theta**2 / 720.0,
        1.0 / t**2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t)),
    )
    x, y, z = phi[:, 0], phi[:, 1], phi[:, 2]
    zero = np.zeros_like(x)
    skew = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=1).reshape(-1, 3, 3)
    eye = np.broadcast_to(np.eye(3), skew.shape)
    return np.asarray(eye - 0.5 * skew + coefficient[:, None, None] * (skew @ skew))


def _platform(pose: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rotations (N, 3, 3) Rz Ry Rx and positions (N, 3) of platform poses (N, 6)."""
    cx, sx = np.cos(pose[:, 3]), np.sin(pose[:, 3])
    cy, sy = np.cos(pose[:, 4]), np.sin(pose[:, 4])
    cz, sz = np.cos(pose[:, 5]), np.sin(pose[:, 5])
    R = np.empty((pose.shape[0], 3, 3))
    R[:, 0, 0] = cz * cy
    R[:, 0, 1] = cz * sy * sx - sz * cx
    R[:, 0, 2] = cz * sy * cx + sz * sx
    R[:, 1, 0] = sz * cy
    R[:, 1, 1] = sz * sy * sx + cz * cx
    R[:, 1, 2] = sz * sy * cx - cz * sx
    R[:, 2, 0] = -sy
    R[:, 2, 1] = cy * sx
    R[:, 2, 2] = cy * cx
    return R, pose[:, :3]
