"""Pinocchio model of a robot description: the independent reference of
``gcasing.kinematics.tree``.

This is the builder gcasing used before its numpy tree (``gcasing.kinematics.tree.Tree``):
every joint frame world-aligned at the reference and at the joint's point; R, P, H
unaligned Pinocchio joints, C a revolute then a prismatic, U two revolutes, S and SS
``JointModelSpherical``, Pa two revolutes coupled by ``[1, -1]``; one OP_FRAME per
branch at its attachment. The tree is evaluated by Pinocchio (forward kinematics,
frame Jacobians, ``integrate``, ``difference``, ``neutral``), and the platform pose
and the (linear; angular) → (direction; moment) reorder applied here, independently
of gcasing's code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from gcasing.model.robot import Joint, JointType, Robot, rotation_from_pose


@dataclass
class PinTip:
    """One branch end: its Pinocchio frame and the joints' velocity columns on its path."""

    leg: str
    branch: str
    mount: str
    frame_id: int
    spherical: bool
    attachment: np.ndarray
    target_rotation: np.ndarray
    joints: list[str]  # the model joints on its path, from the root


class PinReference:
    """The Pinocchio model of ``robot`` and the kinematics evaluated with it."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = pin.Model()
        self.joint_v: list[tuple[Joint, list[int], list[int], np.ndarray]] = []
        self.tips: list[PinTip] = []
        self._build()
        self.data = self.model.createData()
        n = sum(j.coordinates for j, *_ in self.joint_v)
        self.coupling = np.zeros((self.model.nv, n))
        self.columns: dict[str, list[int]] = {}
        column = 0
        for joint, v_index, _, coupling in self.joint_v:
            cols = list(range(column, column + joint.coordinates))
            self.coupling[np.ix_(v_index, cols)] = coupling
            self.columns[joint.name] = cols
            column += joint.coordinates

    def _joint(
        self, joint: Joint, parent: int, parent_point: np.ndarray
    ) -> tuple[int, np.ndarray]:
        p, axes = joint.point, joint.axes
        if joint.type is JointType.R:
            pieces = [("", pin.JointModelRevoluteUnaligned(axes[0]), p)]
            coupling = np.eye(1)
        elif joint.type is JointType.P:
            pieces = [("", pin.JointModelPrismaticUnaligned(axes[0]), p)]
            coupling = np.eye(1)
        elif joint.type is JointType.H:
            pieces = [("", pin.JointModelHelicalUnaligned(axes[0], joint.pitch), p)]
            coupling = np.eye(1)
        elif joint.type is JointType.C:
            pieces = [
                (":R", pin.JointModelRevoluteUnaligned(axes[0]), p),
                (":P", pin.JointModelPrismaticUnaligned(axes[0]), p),
            ]
            coupling = np.eye(2)
        elif joint.type is JointType.U:
            pieces = [
                (":1", pin.JointModelRevoluteUnaligned(axes[0]), p),
                (":2", pin.JointModelRevoluteUnaligned(axes[1]), p),
            ]
            coupling = np.eye(2)
        elif joint.type in (JointType.S, JointType.SS):
            pieces = [("", pin.JointModelSpherical(), p)]
            coupling = np.eye(3)
        else:
            assert joint.type is JointType.PA and joint.link is not None
            pieces = [
                (":parent", pin.JointModelRevoluteUnaligned(axes[0]), p),
                (":child", pin.JointModelRevoluteUnaligned(axes[0]), p + joint.link),
            ]
            coupling = np.array([[1.0], [-1.0]])
        v_index: list[int] = []
        q_index: list[int] = []
        for suffix, model, point in pieces:
            placement = pin.SE3(np.eye(3), np.asarray(point - parent_point, dtype=float))
            parent = int(self.model.addJoint(parent, model, placement, joint.name + suffix))
            parent_point = point
            jm = self.model.joints[parent]
            v_index.extend(range(jm.idx_v, jm.idx_v + jm.nv))
            q_index.extend(range(jm.idx_q, jm.idx_q + jm.nq))
        self.joint_v.append((joint, v_index, q_index, coupling))
        return parent, parent_point

    def _build(self) -> None:
        robot = self.robot
        R_ref = rotation_from_pose(robot.reference)
        p_ref = robot.reference[:3]
        for leg in robot.legs:
            parent, point = 0, np.zeros(3)
            shared: list[Joint] = []
            for joint in leg.joints:
                parent, point = self._joint(joint, parent, point)
                shared.append(joint)
            for branch in leg.branches:
                b_parent, b_point = parent, point
                own: list[Joint] = []
                for joint in branch.joints:
                    b_parent, b_point = self._joint(joint, b_parent, b_point)
                    own.append(joint)
                if leg.mount == "base":
                    tip_point, target_rotation = R_ref @ branch.attachment + p_ref, R_ref.T
                else:
                    tip_point, target_rotation = R_ref.T @ (branch.attachment - p_ref), R_ref
                frame = pin.Frame(
                    f"{leg.name}/{branch.name}",
                    b_parent,
                    pin.SE3(np.eye(3), np.asarray(tip_point - b_point, dtype=float)),
                    pin.FrameType.OP_FRAME,
                )
                self.tips.append(
                    PinTip(
                        leg.name,
                        branch.name,
                        leg.mount,
                        int(self.model.addFrame(frame)),
                        branch.spherical_end,
                        branch.attachment.copy(),
                        target_rotation,
                        [j.name for j in shared + own],
                    )
                )

    # --- evaluated with Pinocchio -----------------------------------------------------

    def random_q(self, rng: np.random.Generator, spread: float = 1.0) -> np.ndarray:
        """A random configuration: joint values ``spread``·N(0, 1), random unit quaternions."""
        q = np.asarray(pin.neutral(self.model), dtype=float).copy()
        for joint in self.model.joints[1:]:
            if joint.nq == 4:
                quaternion = rng.normal(size=4)
                q[joint.idx_q : joint.idx_q + 4] = quaternion / np.linalg.norm(quaternion)
            else:
                q[joint.idx_q] = spread * rng.normal()
        return q

    def frames(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every tip frame's (position, rotation) in the tree's frame."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return [
            (
                np.array(self.data.oMf[t.frame_id].translation),
                np.array(self.data.oMf[t.frame_id].rotation),
            )
            for t in self.tips
        ]

    def frame_jacobians(self, q: np.ndarray) -> list[np.ndarray]:
        """Every tip frame's LOCAL_WORLD_ALIGNED Jacobian (6, nv), (linear; angular)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return [
            np.array(
                pin.getFrameJacobian(
                    self.model, self.data, t.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                )
            )
            for t in self.tips
        ]

    def residual(self, q: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Closure residual: per tip, position error over the length scale, then
        ``log3(R Rtᵀ)`` unless it ends in a sphere."""
        R, p = rotation_from_pose(pose), pose[:3]
        rows = []
        for tip, (pos, rot) in zip(self.tips, self.frames(q), strict=True):
            if tip.mount == "platform":
                pos, rot = R @ pos + p, R @ rot
                target, target_rot = tip.attachment, tip.target_rotation
            else:
                target, target_rot = R @ tip.attachment + p, R @ tip.target_rotation
            rows.append((pos - target) / self.robot.length_scale)
            if not tip.spherical:
                rows.append(np.asarray(pin.log3(rot @ target_rot.T)))
        return np.concatenate(rows)

    def screws(self, q: np.ndarray, pose: np.ndarray) -> list[np.ndarray]:
        """Per tip, its chain's screws (rows, 6), direction first, world frame: the WORLD
        Jacobian columns (linear; angular) reordered, moved by the platform's adjoint
        for a leg on the platform, then the spherical end's three rotations."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        R, p = rotation_from_pose(pose), pose[:3]
        motion = pin.SE3(R, p)
        out = []
        for tip in self.tips:
            J = np.array(
                pin.getFrameJacobian(self.model, self.data, tip.frame_id, pin.ReferenceFrame.WORLD)
            )
            if tip.mount == "platform":
                J = motion.toActionMatrix() @ J  # (linear; angular) twists, moved by the pose
            columns = [c for name in tip.joints for c in self.columns[name]]
            J = (J @ self.coupling)[:, columns]
            rows = [np.hstack([J[3:].T, J[:3].T])]
            if tip.spherical:
                position = np.array(self.data.oMf[tip.frame_id].translation)
                if tip.mount == "platform":
                    position = R @ position + p
                rows.append(np.array([np.r_[e, np.cross(position, e)] for e in np.eye(3)]))
            out.append(np.vstack(rows))
        return out
