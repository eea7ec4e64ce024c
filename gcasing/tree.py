"""The kinematic tree of a robot description, evaluated with numpy on stacks of poses.

All legs of a robot form one tree of elementary joints: every joint frame is
aligned with the world at the reference configuration and sits at the joint's
point, so a joint's value is its displacement from the reference. R, P and H are
one revolute, prismatic or helical joint about their axis; C is a revolute then a
prismatic; U two revolutes; S and SS a spherical joint (configuration a unit
quaternion (x, y, z, w), three velocity coordinates); Pa a revolute at each pivot,
coupled to turn by opposite angles. A branch ends in a frame at its attachment.

The configuration vector ``q`` (length :attr:`Tree.nq`) and the velocity vector
(length :attr:`Tree.nv`) hold the elementary joints in tree order — the layout of
the Pinocchio model of the same tree (``tests/pin_reference.py`` builds that model
and is the independent check of everything here). Model coordinates (one per
degree of freedom of a model joint; ``Tree.n_coordinates``) map to velocities by
``Tree.coupling``.

Every function takes stacks: configurations (N, nq), poses (N, 6), and returns
(N, ...) arrays; the per-pose solver (:class:`gcasing.kinematics.Kinematics`)
calls them on stacks of one. Jacobian columns and screws are in gcasing's order,
direction (angular) first, then moment (linear) — see ``docs/conventions.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import GcasingError
from gcasing.model import Joint, JointType, Robot, rotation_from_pose, rotations_about

__all__ = [
    "HELICAL",
    "PRISMATIC",
    "REVOLUTE",
    "SPHERICAL",
    "ModelJoint",
    "Tip",
    "Tree",
    "log3",
    "platform_placements",
]

REVOLUTE, PRISMATIC, HELICAL, SPHERICAL = range(4)
"""Kinds of elementary joint (``Tree.kind``)."""


@dataclass
class ModelJoint:
    """How one model joint maps to the tree's elementary joints."""

    joint: Joint
    leg_mount: str
    v_index: list[int]  # velocity indices of the joint's elementary joints
    q_index: list[int]  # configuration indices
    coupling: FloatArray  # (len(v_index), coordinates): v_tree = coupling @ v_model
    columns: list[int] = field(default_factory=list)  # model velocity columns


@dataclass
class Tip:
    """The end frame of one branch, and what closure asks of it."""

    leg: str
    branch: str
    mount: str
    parent: int  # elementary joint carrying the frame
    offset: FloatArray  # the frame's origin in that joint's frame (frames are world-aligned)
    spherical: bool
    target_local: FloatArray  # attachment position on the far body (its frame)
    target_rotation: FloatArray  # attachment orientation on the far body (its frame)
    joints: list[ModelJoint]
    path: list[int] = field(default_factory=list)  # elementary joints from the root


class Tree:
    """The kinematic tree of ``robot``: elementary joints, tips and the coupling.

    Index 0 of the per-joint lists is the world (no joint). ``kind[j]``, ``axis[j]``,
    ``pitch[j]``, ``parent[j]`` and ``offset[j]`` (its frame's origin in the parent's
    at the reference) describe elementary joint ``j``; ``idx_q[j]`` and ``idx_v[j]``
    are its first configuration and velocity index.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.scale = robot.length_scale
        self.names: list[str] = ["universe"]
        self.parent: list[int] = [0]
        self.offset: list[FloatArray] = [np.zeros(3)]
        self.kind: list[int] = [-1]
        self.axis: list[FloatArray] = [np.zeros(3)]
        self.pitch: list[float] = [0.0]
        self.idx_q: list[int] = [0]
        self.idx_v: list[int] = [0]
        self.nq = 0
        self.nv = 0
        self.joints: list[ModelJoint] = []
        self.tips: list[Tip] = []
        self._build()
        self.n = len(self.kind)
        self.n_coordinates = sum(j.joint.coordinates for j in self.joints)
        column = 0
        for mj in self.joints:
            mj.columns = list(range(column, column + mj.joint.coordinates))
            column += mj.joint.coordinates
        self.coupling = np.zeros((self.nv, self.n_coordinates))
        for mj in self.joints:
            self.coupling[np.ix_(mj.v_index, mj.columns)] = mj.coupling
        self.actuated_columns = [mj.columns[0] for mj in self.joints if mj.joint.actuated]
        scalar = [j for j in range(1, self.n) if self.kind[j] != SPHERICAL]
        self._scalar_q = [self.idx_q[j] for j in scalar]
        self._scalar_v = [self.idx_v[j] for j in scalar]
        self._spheres = [
            (self.idx_q[j], self.idx_v[j]) for j in range(1, self.n) if j not in scalar
        ]
        self._neutral = np.zeros(self.nq)
        self._neutral[[qi + 3 for qi, _ in self._spheres]] = 1.0

    # --- construction -------------------------------------------------------------------

    def _add(
        self,
        parent: int,
        parent_point: FloatArray,
        name: str,
        kind: int,
        axis: FloatArray,
        pitch: float,
        point: FloatArray,
    ) -> int:
        self.names.append(name)
        self.parent.append(parent)
        self.offset.append(np.asarray(point - parent_point, dtype=float))
        self.kind.append(kind)
        self.axis.append(np.array(axis, dtype=float))  # unit: the loader normalises axes
        self.pitch.append(pitch)
        self.idx_q.append(self.nq)
        self.idx_v.append(self.nv)
        self.nq += 4 if kind == SPHERICAL else 1
        self.nv += 3 if kind == SPHERICAL else 1
        return len(self.kind) - 1

    def _add_joint(
        self, joint: Joint, parent: int, parent_point: FloatArray, mount: str
    ) -> tuple[int, FloatArray]:
        """Add the elementary joints of ``joint``; return the last one and its point."""
        kind, p = joint.type, joint.point
        axes = joint.axes
        pieces: list[tuple[str, int, FloatArray, FloatArray]]  # suffix, kind, axis, point
        coupling: FloatArray
        if kind is JointType.R:
            pieces, coupling = [("", REVOLUTE, axes[0], p)], np.eye(1)
        elif kind is JointType.P:
            pieces, coupling = [("", PRISMATIC, axes[0], p)], np.eye(1)
        elif kind is JointType.H:
            pieces, coupling = [("", HELICAL, axes[0], p)], np.eye(1)
        elif kind is JointType.C:
            pieces = [(":R", REVOLUTE, axes[0], p), (":P", PRISMATIC, axes[0], p)]
            coupling = np.eye(2)
        elif kind is JointType.U:
            pieces = [(":1", REVOLUTE, axes[0], p), (":2", REVOLUTE, axes[1], p)]
            coupling = np.eye(2)
        elif kind in (JointType.S, JointType.SS):
            pieces, coupling = [("", SPHERICAL, np.zeros(3), p)], np.eye(3)
        elif kind is JointType.PA:
            assert joint.link is not None  # guaranteed by the loader
            # Pa: a revolute at the parent pivot and one at the child pivot, turning by
            # opposite angles, so the output link translates (Sec. V.C).
            pieces = [
                (":parent", REVOLUTE, axes[0], p),
                (":child", REVOLUTE, axes[0], p + joint.link),
            ]
            coupling = np.array([[1.0], [-1.0]])
        else:  # pragma: no cover - JointType is exhaustive
            raise GcasingError(f"joint type {kind} has no kinematic model")
        pitch = joint.pitch if kind is JointType.H else 0.0
        v_index: list[int] = []
        q_index: list[int] = []
        for suffix, piece, axis, point in pieces:
            parent = self._add(
                parent, parent_point, joint.name + suffix, piece, axis, pitch, point
            )
            parent_point = point
            nq, nv = (4, 3) if piece == SPHERICAL else (1, 1)
            v_index.extend(range(self.idx_v[parent], self.idx_v[parent] + nv))
            q_index.extend(range(self.idx_q[parent], self.idx_q[parent] + nq))
        self.joints.append(ModelJoint(joint, mount, v_index, q_index, coupling))
        return parent, parent_point

    def _build(self) -> None:
        robot = self.robot
        R_ref = rotation_from_pose(robot.reference)
        p_ref = robot.reference[:3]
        for leg in robot.legs:
            parent, parent_point = 0, np.zeros(3)
            shared: list[ModelJoint] = []
            for joint in leg.joints:
                parent, parent_point = self._add_joint(joint, parent, parent_point, leg.mount)
                shared.append(self.joints[-1])
            for branch in leg.branches:
                b_parent, b_point = parent, parent_point
                own: list[ModelJoint] = []
                for joint in branch.joints:
                    b_parent, b_point = self._add_joint(joint, b_parent, b_point, leg.mount)
                    own.append(self.joints[-1])
                if leg.mount == "base":
                    tip_point = R_ref @ branch.attachment + p_ref  # world, at the reference
                    target_rotation = R_ref.T  # tip frame is world-aligned at the reference
                else:
                    tip_point = R_ref.T @ (branch.attachment - p_ref)  # platform frame
                    target_rotation = R_ref
                path = []
                j = b_parent
                while j > 0:
                    path.append(j)
                    j = self.parent[j]
                self.tips.append(
                    Tip(
                        leg=leg.name,
                        branch=branch.name,
                        mount=leg.mount,
                        parent=b_parent,
                        offset=np.asarray(tip_point - b_point, dtype=float),
                        spherical=branch.spherical_end,
                        target_local=branch.attachment.copy(),
                        target_rotation=target_rotation,
                        joints=shared + own,
                        path=path[::-1],
                    )
                )

    # --- configurations -----------------------------------------------------------------

    def neutral(self) -> FloatArray:
        """The reference configuration, shape (nq,): every value zero, unit quaternions."""
        return self._neutral.copy()

    def integrate(self, q: FloatArray, v_model: FloatArray) -> FloatArray:
        """Configurations (N, nq) moved by model velocities (N, n_coordinates): scalars
        add, a sphere turns by ``q ⊗ exp(ω / 2)`` (a local increment)."""
        v = v_model @ self.coupling.T
        out = q.copy()
        out[:, self._scalar_q] += v[:, self._scalar_v]
        for qi, vi in self._spheres:
            out[:, qi : qi + 4] = _quaternion_step(q[:, qi : qi + 4], v[:, vi : vi + 3])
        return out

    def difference(self, q: FloatArray, other: FloatArray) -> FloatArray:
        """Tree velocities (N, nv) ``v`` with ``integrate``-ing ``q`` by ``v`` giving
        ``other``: scalar differences, and ``log(R(q)ᵀ R(other))`` for a sphere."""
        v = np.zeros((q.shape[0], self.nv))
        for j in range(1, self.n):
            qi, vi = self.idx_q[j], self.idx_v[j]
            if self.kind[j] == SPHERICAL:
                R0 = rotation_from_quaternion(q[:, qi : qi + 4])
                R1 = rotation_from_quaternion(other[:, qi : qi + 4])
                v[:, vi : vi + 3] = log3(np.swapaxes(R0, 1, 2) @ R1)
            else:
                v[:, vi] = other[:, qi] - q[:, qi]
        return v

    def joint_values(self, q: FloatArray) -> list[FloatArray]:
        """Per model joint, its coordinates (N, coordinates) relative to the reference (an
        S joint's: its rotation vector; a Pa's: its first revolute's angle)."""
        out = []
        for mj in self.joints:
            if mj.joint.type in (JointType.S, JointType.SS):
                out.append(log3(rotation_from_quaternion(q[:, mj.q_index])))
            else:
                out.append(q[:, mj.q_index[: mj.joint.coordinates]])
        return out

    # --- forward kinematics -------------------------------------------------------------

    def placements(self, q: FloatArray) -> tuple[list[FloatArray], list[FloatArray]]:
        """World rotations (N, 3, 3) and origins (N, 3) of every joint frame (the
        platform frame for a leg on the platform)."""
        N = q.shape[0]
        rotations: list[FloatArray] = [np.broadcast_to(np.eye(3), (N, 3, 3))]
        origins: list[FloatArray] = [np.zeros((N, 3))]
        for j in range(1, self.n):
            Rp, tp = rotations[self.parent[j]], origins[self.parent[j]]
            kind, qi = self.kind[j], self.idx_q[j]
            offset = self.offset[j]
            if kind == SPHERICAL:
                R = Rp @ rotation_from_quaternion(q[:, qi : qi + 4])
                t = tp + Rp @ offset
            elif kind == PRISMATIC:
                R = Rp
                t = tp + np.einsum("nij,nj->ni", Rp, offset + np.outer(q[:, qi], self.axis[j]))
            else:
                R = Rp @ rotations_about(self.axis[j], q[:, qi])
                local = offset + np.outer(q[:, qi] * self.pitch[j], self.axis[j])
                t = tp + np.einsum("nij,nj->ni", Rp, local)
            rotations.append(R)
            origins.append(t)
        return rotations, origins

    def frames(
        self, rotations: list[FloatArray], origins: list[FloatArray]
    ) -> list[tuple[FloatArray, FloatArray]]:
        """Position (N, 3) and rotation (N, 3, 3) of every tip frame in the tree's frame
        (the world's, or the platform's for a leg on the platform)."""
        return [
            (origins[tip.parent] + rotations[tip.parent] @ tip.offset, rotations[tip.parent])
            for tip in self.tips
        ]

    def tip_frames(
        self, frames: list[tuple[FloatArray, FloatArray]], pose: FloatArray
    ) -> list[tuple[FloatArray, FloatArray]]:
        """World position (N, 3) and rotation (N, 3, 3) of every tip frame: ``frames``
        of the tree, those on the platform carried by ``pose`` (N, 6)."""
        Rpl, ppl = platform_placements(pose)
        out = []
        for tip, (pos, R) in zip(self.tips, frames, strict=True):
            if tip.mount == "platform":
                pos = np.einsum("nij,nj->ni", Rpl, pos) + ppl
                R = Rpl @ R
            out.append((pos, R))
        return out

    def world_jacobian(
        self, rotations: list[FloatArray], origins: list[FloatArray], tip: int
    ) -> FloatArray:
        """Columns (N, 6, nv) of ``tip``'s WORLD Jacobian in the tree's frame: the twist
        (ω; velocity of the point at the origin) of each elementary joint on its path."""
        N = rotations[0].shape[0]
        J = np.zeros((N, 6, self.nv))
        for j in self.tips[tip].path:
            R, t, v = rotations[j], origins[j], self.idx_v[j]
            if self.kind[j] == SPHERICAL:
                J[:, :3, v : v + 3] = R
                J[:, 3:, v : v + 3] = _cross(t[:, None, :], np.swapaxes(R, 1, 2)).swapaxes(1, 2)
            elif self.kind[j] == PRISMATIC:
                J[:, 3:, v] = R @ self.axis[j]
            else:
                a = R @ self.axis[j]
                J[:, :3, v] = a
                J[:, 3:, v] = _cross(t, a) + self.pitch[j] * a
        return J

    def frame_jacobian(self, world: FloatArray, position: FloatArray) -> FloatArray:
        """A WORLD Jacobian (N, 6, k) turned LOCAL_WORLD_ALIGNED: (ω; velocity of the
        point at ``position`` (N, 3)), ``v0 + ω × p``."""
        linear = world[:, 3:] + _cross(
            np.swapaxes(world[:, :3], 1, 2), position[:, None, :]
        ).swapaxes(1, 2)
        return np.concatenate([world[:, :3], linear], axis=1)

    # --- closure ------------------------------------------------------------------------

    def targets(self, pose: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
        """World position (N, 3) and rotation (N, 3, 3) of every branch's attachment."""
        R, p = platform_placements(pose)
        N = pose.shape[0]
        out = []
        for tip in self.tips:
            if tip.mount == "base":
                out.append((R @ tip.target_local + p, R @ tip.target_rotation))
            else:
                out.append(
                    (
                        np.broadcast_to(tip.target_local, (N, 3)),
                        np.broadcast_to(tip.target_rotation, (N, 3, 3)),
                    )
                )
        return out

    def residual_rows(
        self,
        tips: list[tuple[FloatArray, FloatArray]],
        targets: list[tuple[FloatArray, FloatArray]],
    ) -> FloatArray:
        """Dimensionless closure residual (N, rows): per tip, its position error over the
        length scale, then (unless it ends in a sphere) ``log(R Rtᵀ)``."""
        rows = []
        for tip, (pos, R), (tpos, tR) in zip(self.tips, tips, targets, strict=True):
            rows.append((pos - tpos) / self.scale)
            if not tip.spherical:
                rows.append(log3(R @ np.swapaxes(tR, 1, 2)))
        return np.concatenate(rows, axis=1)

    def residual(self, q: FloatArray, pose: FloatArray) -> FloatArray:
        """Closure residual (N, rows) at configurations (N, nq) and poses (N, 6)."""
        frames = self.frames(*self.placements(q))
        return self.residual_rows(self.tip_frames(frames, pose), self.targets(pose))

    def jacobian(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int]
    ) -> tuple[FloatArray, FloatArray]:
        """Derivatives of the residual by the model coordinates (N, rows, n_coordinates)
        and by the free pose coordinates (N, rows, len(free_pose)), to first order in
        the rotation error for the joint part."""
        rotations, origins = self.placements(q)
        frames = self.frames(rotations, origins)
        world = self.tip_frames(frames, pose)
        Rpl, _ = platform_placements(pose)
        blocks = []
        for index, tip in enumerate(self.tips):
            J = self.frame_jacobian(
                self.world_jacobian(rotations, origins, index), frames[index][0]
            )
            if tip.mount == "platform":
                J = np.concatenate([Rpl @ J[:, :3], Rpl @ J[:, 3:]], axis=1)
            blocks.append(J[:, 3:] / self.scale)
            if not tip.spherical:
                blocks.append(J[:, :3])
        joint_part = np.concatenate(blocks, axis=1) @ self.coupling
        pose_part = self._pose_columns(world, self.targets(pose), pose, free_pose)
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
                phi = log3(R @ np.swapaxes(tR, 1, 2))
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

    # --- screws -------------------------------------------------------------------------

    def screws(self, q: FloatArray, pose: FloatArray) -> list[FloatArray]:
        """Per branch chain, its screws (N, rows, 6), world frame, direction first: one row
        per model coordinate of each joint from the base, then, for a spherical end,
        three rotations about the world axes through the attachment point."""
        rotations, origins = self.placements(q)
        frames = self.tip_frames(self.frames(rotations, origins), pose)
        Rpl, ppl = platform_placements(pose)
        out = []
        for index, tip in enumerate(self.tips):
            J = self.world_jacobian(rotations, origins, index) @ self.coupling  # (N, 6, ncoord)
            if tip.mount == "platform":
                # The adjoint of the platform pose: ω' = R ω, v' = R v + p × ω'.
                omega = Rpl @ J[:, :3]
                v = Rpl @ J[:, 3:] + _cross(ppl[:, None, :], np.swapaxes(omega, 1, 2)).swapaxes(
                    1, 2
                )
                J = np.concatenate([omega, v], axis=1)
            rows = [np.swapaxes(J[:, :, mj.columns], 1, 2) for mj in tip.joints]
            if tip.spherical:
                pos = frames[index][0]
                eye = np.broadcast_to(np.eye(3), (pos.shape[0], 3, 3))
                rows.append(np.concatenate([eye, _cross(pos[:, None, :], eye)], axis=2))
            out.append(np.concatenate(rows, axis=1))
        return out


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross products along the last axis (numpy.cross without its axis bookkeeping)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def rotation_from_quaternion(q: FloatArray) -> FloatArray:
    """Unit quaternions (N, 4) in (x, y, z, w) order → rotations (N, 3, 3)."""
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
    """``q ⊗ exp(ω / 2)``: a local angular increment ω (N, 3), renormalised."""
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


def log3(R: FloatArray) -> FloatArray:
    """Rotation vectors (N, 3) of rotations (N, 3, 3), angles in [0, π].

    The angle is ``atan2(|vee(R)|, (tr R - 1) / 2)`` (accurate at every angle); the
    axis is ``vee(R) / sin θ`` except near π, where it comes from the symmetric part,
    ``(R + Rᵀ) / 2 - cos θ I = (1 - cos θ) a aᵀ``, its sign from ``vee(R)``.
    """
    cosine = 0.5 * (R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2] - 1.0)
    vee = 0.5 * np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1
    )
    sine = np.sqrt(np.einsum("ni,ni->n", vee, vee))
    angle = np.arctan2(sine, cosine)
    small = angle < 1e-6
    factor = np.where(small, 1.0 + angle**2 / 6.0, angle / np.where(small, 1.0, sine))
    out = vee * factor[:, None]
    near_pi = cosine < -0.9
    if np.any(near_pi):
        c = cosine[near_pi]
        Rn = R[near_pi]
        B = 0.5 * (Rn + np.swapaxes(Rn, 1, 2)) - c[:, None, None] * np.eye(3)
        k = np.argmax(np.diagonal(B, axis1=1, axis2=2), axis=1)
        rows = np.arange(k.size)
        axis = B[rows, :, k] / np.sqrt(B[rows, k, k] * (1.0 - c))[:, None]
        sign = np.where(np.einsum("ni,ni->n", axis, vee[near_pi]) < 0, -1.0, 1.0)
        out[near_pi] = axis * (sign * angle[near_pi])[:, None]
    return np.asarray(out, dtype=float)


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


def platform_placements(pose: FloatArray) -> tuple[FloatArray, FloatArray]:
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
