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
(N, ...) arrays; the per-pose solver (:class:`gcasing.kinematics.assembly.Kinematics`)
calls them on stacks of one. Inside, arrays are stored pose-last (..., N), and the
(N, ...) results are views of them: every elementwise operation (Rodrigues' formula,
the composition of placements, cross products) then runs along the stack rather than
along a trailing axis of 3, which costs numpy several times more on large stacks.
Jacobian columns and screws are in gcasing's order, direction (angular) first, then
moment (linear) — see ``docs/conventions.md``. The operations on stacks of rotations
and rigid motions are :mod:`gcasing.kinematics.rotations`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar, cast

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.errors import GcasingError
from gcasing.kinematics.rotations import (
    _EYE,
    _IDENTITY_BLOCK,
    _compose,
    _cross,
    _first,
    _last,
    _left_jacobian_inverse,
    _quaternion_step,
    _turn,
    log3,
    rotation_from_quaternion,
)
from gcasing.model.robot import (
    Joint,
    JointType,
    Robot,
    rotation_from_pose,
    rotations_from_poses,
    skews,
)

__all__ = [
    "HELICAL",
    "PRISMATIC",
    "REVOLUTE",
    "SPHERICAL",
    "ModelJoint",
    "Tip",
    "Tree",
    "placements_at",
    "platform_placements",
]

REVOLUTE, PRISMATIC, HELICAL, SPHERICAL = range(4)
"""Kinds of elementary joint (``Tree.kind``)."""

CHUNK = 1024
"""Poses evaluated at a time by :meth:`Tree.residual`, :meth:`Tree.jacobian` and
:meth:`Tree.screws`: their intermediate arrays (joints × 3 × 4 × N, rows ×
n_coordinates × N) then stay in cache however many poses are asked for."""

# Long: one class, Tree, whose construction, configurations, forward kinematics, closure
# rows and screws all read the per-joint arrays it builds (_precompute); its operations on
# stacks of rotations and rigid motions are gcasing.kinematics.rotations.
_Result = TypeVar("_Result")


def _in_chunks(
    method: Callable[..., _Result],
) -> Callable[..., _Result]:
    """``method(self, q, *rest)`` on stacks of at most ``CHUNK`` poses: ``q`` and every
    argument that is a stack of as many (an array, or a tuple of arrays) are cut, the
    results (an array, or a tuple or list of arrays) joined along the stack."""

    @functools.wraps(method)
    def chunked(self: Tree, q: FloatArray, *rest: Any) -> _Result:
        N = q.shape[0]
        if N <= CHUNK:
            return method(self, q, *rest)

        def cut(value: Any, part: slice) -> Any:
            if isinstance(value, np.ndarray) and value.ndim and value.shape[0] == N:
                return value[part]
            if isinstance(value, tuple) and all(isinstance(v, np.ndarray) for v in value):
                return tuple(cut(v, part) for v in value)
            return value

        parts: list[Any] = []
        for i in range(0, N, CHUNK):
            part = slice(i, i + CHUNK)
            parts.append(method(self, q[part], *(cut(value, part) for value in rest)))
        if isinstance(parts[0], np.ndarray):
            return cast(_Result, np.concatenate(parts))
        joined = [np.concatenate(group) for group in zip(*parts, strict=True)]
        return cast(_Result, type(parts[0])(joined))

    return chunked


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

    Index 0 of the per-joint arrays and lists is the world (no joint). ``kind[j]``,
    ``axis[j]``, ``pitch[j]``, ``parent[j]`` and ``offset[j]`` (its frame's origin in
    the parent's at the reference) describe elementary joint ``j``; ``idx_q[j]`` and
    ``idx_v[j]`` are its first configuration and velocity index, ``names[j]`` its name
    (the model joint's, with a suffix for a piece of C, U or Pa). ``sphere_q`` (s, 4)
    holds the configuration indices of each sphere's quaternion.
    """

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.scale = robot.length_scale
        self.names: list[str] = ["universe"]
        self.parent: list[int] = [0]
        # Built as lists, then arrays (``_precompute``).
        self.offset: Any = [np.zeros(3)]
        self.kind: Any = [-1]
        self.axis: Any = [np.zeros(3)]
        self.pitch: Any = [0.0]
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
        self._precompute()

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
        if self.sphere_q.size:
            out[:, self.sphere_q] = _quaternion_step(q[:, self.sphere_q], v[:, self._sphere_v])
        return out

    def difference(self, q: FloatArray, other: FloatArray) -> FloatArray:
        """Tree velocities (N, nv) ``v`` with ``integrate``-ing ``q`` by ``v`` giving
        ``other``: scalar differences, and ``log(R(q)ᵀ R(other))`` for a sphere."""
        v = np.zeros((q.shape[0], self.nv))
        v[:, self._scalar_v] = other[:, self._scalar_q] - q[:, self._scalar_q]
        if self.sphere_q.size:
            R0 = rotation_from_quaternion(q[:, self.sphere_q])
            R1 = rotation_from_quaternion(other[:, self.sphere_q])
            turns = np.swapaxes(R0, -1, -2) @ R1  # (N, s, 3, 3)
            v[:, self._sphere_v] = log3(turns.reshape(-1, 3, 3)).reshape(q.shape[0], -1, 3)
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

    def _precompute(self) -> None:
        """Per-joint and per-tip arrays, so that every function below is a few array
        operations on all joints (or all tips) at once, looping only over tree depth."""
        self.kind = np.array(self.kind)
        self.axis = np.array(self.axis)
        self.offset = np.array(self.offset)
        self.pitch = np.array(self.pitch)
        kind = self.kind
        scalar = np.flatnonzero((kind >= 0) & (kind != SPHERICAL))
        self._scalar_j = scalar
        self._scalar_q = np.array([self.idx_q[j] for j in scalar], dtype=int)
        self._scalar_v = np.array([self.idx_v[j] for j in scalar], dtype=int)
        self._turns = np.isin(kind[scalar], (REVOLUTE, HELICAL)).astype(float)
        self._slides = np.where(kind[scalar] == PRISMATIC, 1.0, self.pitch[scalar])  # per unit q
        self._prismatic = kind[scalar] == PRISMATIC
        self._helix = self.pitch[scalar]
        spheres = np.flatnonzero(kind == SPHERICAL)
        self._sphere_j = spheres
        self.sphere_q = np.array([self.idx_q[j] for j in spheres], dtype=int).reshape(-1, 1)
        self.sphere_q = self.sphere_q + np.arange(4)  # (s, 4): each sphere's quaternion
        self._sphere_v = np.array([self.idx_v[j] for j in spheres], dtype=int).reshape(-1, 1)
        self._sphere_v = self._sphere_v + np.arange(3)
        self._neutral = np.zeros(self.nq)
        self._neutral[self.sphere_q[:, 3]] = 1.0  # w = 1
        depth = [0] * self.n
        for j in range(1, self.n):
            depth[j] = depth[self.parent[j]] + 1
        # Placements compose local motions root to tip, one depth of the tree at a time;
        # the joints on the world (depth 1) are placed by their local motion alone.
        self._levels = [
            (np.array(level), np.array([self.parent[j] for j in level]))
            for d in range(2, max(depth, default=0) + 1)
            if (level := [j for j in range(1, self.n) if depth[j] == d])
        ]
        self._precompute_tips()

    def _precompute_tips(self) -> None:
        """The per-tip arrays of :meth:`_precompute`: the tips' frames and targets, the
        model columns on each tip's path, and the layout of the residual's rows and of
        its Jacobian's non-zero blocks."""
        tips = self.tips
        self._tip_parent = np.array([t.parent for t in tips], dtype=int)
        self._tip_offset = np.array([t.offset for t in tips]).reshape(-1, 3)
        self._on_platform = np.array([t.mount == "platform" for t in tips], dtype=bool)
        self._sign = np.where(self._on_platform, 1.0, -1.0)
        self._oriented = np.array([not t.spherical for t in tips], dtype=bool)
        self._target_local = np.array([t.target_local for t in tips]).reshape(-1, 3)
        self._target_rotation = np.array([t.target_rotation for t in tips]).reshape(-1, 3, 3)
        blocks = np.concatenate([self._target_rotation, self._target_local[:, :, None]], axis=2)
        self._target_blocks = blocks.transpose(1, 0, 2).reshape(3, -1)  # (3, K · 4)
        # The velocity coordinate of each model coordinate that is one (``_mixed``: the
        # others), for :meth:`twists`.
        single = [
            np.flatnonzero(column).tolist() == [int(np.argmax(column))] and column.max() == 1.0
            for column in self.coupling.T
        ]
        self._coupled_v = np.argmax(self.coupling != 0, axis=0)
        self._mixed = np.flatnonzero(~np.array(single, dtype=bool))
        self._uncoupled = bool(np.array_equal(self.coupling, np.eye(self.nv)))
        # Model columns of the joints of legs on the platform (their twists are turned
        # into the world by the platform's pose).
        self._platform_columns = np.array(
            [c for mj in self.joints if mj.leg_mount == "platform" for c in mj.columns], dtype=int
        )
        self._tip_columns = [
            np.array([c for mj in tip.joints for c in mj.columns], dtype=int) for tip in tips
        ]
        # Residual rows: per tip, 3 position rows, then 3 rotation rows unless it ends in
        # a sphere; ``_rows`` picks them from a (tips, 6) layout.
        self._rows = np.array(
            [6 * k + i for k, tip in enumerate(tips) for i in range(3 if tip.spherical else 6)],
            dtype=int,
        )
        # The joint part of the residual's Jacobian is non-zero only at (tip, model column)
        # pairs with the column's joint on the tip's path: ``_pair_tip`` and
        # ``_pair_column`` list them; of their six values each (position rows, then
        # rotation rows), ``_pair_picked`` are residual rows, at ``_pair_at`` in the
        # flattened (rows, n_coordinates) block.
        pairs = [(k, c) for k, columns in enumerate(self._tip_columns) for c in columns]
        self._pair_tip = np.array([k for k, _ in pairs], dtype=int)
        self._pair_column = np.array([c for _, c in pairs], dtype=int)
        self._pair_on_platform = self._on_platform[self._pair_tip]
        row_of = np.full(6 * len(tips), -1)
        row_of[self._rows] = np.arange(len(self._rows))
        rows = row_of[6 * self._pair_tip[:, None] + np.arange(6)]  # (pairs, 6)
        self._pair_picked = np.flatnonzero(rows.reshape(-1) >= 0)
        at = rows * self.n_coordinates + self._pair_column[:, None]
        self._pair_at = at.reshape(-1)[self._pair_picked]

    def placements(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """World rotations (N, n, 3, 3) and origins (N, n, 3) of every joint frame (in the
        platform frame for a leg on the platform); index 0 is the world. Both are views
        of one array stored pose-last (n, 3, 4, N). Not cut in chunks: a caller keeping
        them for :meth:`residual` and :meth:`screws` (which are) holds N of them."""
        N = q.shape[0]
        # Each joint's motion in its parent's frame, a 3 × 4 block [rotation | translation]
        # (n, 3, 4, N): rotation about its axis (or by its quaternion), translation offset
        # + slide along the axis.
        local = np.empty((self.n, 3, 4, N))
        local[0] = _IDENTITY_BLOCK[..., None]
        values = q[:, self._scalar_q].T  # (S, N)
        scalar = self._scalar_j
        axis = self.axis[scalar]  # (S, 3)
        angle = values * self._turns[:, None]
        c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
        outer = (axis[:, :, None] * axis[:, None, :])[..., None]
        # Rodrigues' formula, cos θ I + sin θ [a]x + (1 - cos θ) a aᵀ, as a aᵀ + cos θ
        # (I - a aᵀ) + sin θ [a]x.
        local[scalar, :, :3] = outer + c * (_EYE[..., None] - outer) + s * skews(axis)[..., None]
        slide = axis[:, :, None] * (values * self._slides[:, None])[:, None]
        local[scalar, :, 3] = self.offset[scalar, :, None] + slide
        if self._sphere_j.size:
            turns = rotation_from_quaternion(q[:, self.sphere_q])  # (N, s, 3, 3)
            local[self._sphere_j, :, :3] = _last(turns)
            local[self._sphere_j, :, 3] = self.offset[self._sphere_j, :, None]
        world = local  # composed in place, parents before children
        for joints, parents in self._levels:
            world[joints] = _compose(world[parents], local[joints])
        world = _first(world)  # (N, n, 3, 4), a view
        return world[..., :3], world[..., 3]

    def frames(self, rotations: FloatArray, origins: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Positions (N, K, 3) and rotations (N, K, 3, 3) of the K tip frames in the tree's
        frame (the world's, or the platform's for a leg on the platform)."""
        R = _last(rotations)[self._tip_parent]  # (K, 3, 3, N)
        position = _last(origins)[self._tip_parent] + _turn(R, self._tip_offset[..., None])
        return _first(position), _first(R)

    def tip_frames(
        self, frames: tuple[FloatArray, FloatArray], platform: tuple[FloatArray, FloatArray]
    ) -> tuple[FloatArray, FloatArray]:
        """World positions (N, K, 3) and rotations (N, K, 3, 3) of the tip frames: ``frames``
        of the tree, those on the platform carried by its placements ``platform``
        (:func:`platform_placements`)."""
        m = self._on_platform
        if not m.any():
            return frames
        Rpl, ppl = _last(platform[0])[None], _last(platform[1])[None]
        pos, R = _last(frames[0]), _last(frames[1])
        if m.all():
            return _first(_turn(Rpl, pos) + ppl), _first(_compose(Rpl, R))
        pos, R = pos.copy(), R.copy()
        pos[m] = _turn(Rpl, pos[m]) + ppl
        R[m] = _compose(Rpl, R[m])
        return _first(pos), _first(R)

    def twists(self, rotations: FloatArray, origins: FloatArray) -> FloatArray:
        """The twist (N, n_coordinates, 6) of every model coordinate, tree frame: (ω;
        velocity of the point at the origin), ``Tree.coupling`` applied to the twists of
        the velocity coordinates: a revolute's ``[a; t × a]``, a helical's ``[a; t × a +
        h a]``, a prismatic's ``[0; a]``, a sphere's three rotations about its centre.
        A view of an array stored (n_coordinates, 6, N)."""
        R, t = _last(rotations), _last(origins)  # (n, 3, 3, N), (n, 3, N)
        N = R.shape[-1]
        out = np.empty((self.nv, 6, N))
        j = self._scalar_j
        a = _turn(R[j], self.axis[j][..., None])  # (S, 3, N)
        moment = _cross(t[j], a) + self._helix[:, None, None] * a
        out[self._scalar_v, :3] = a * self._turns[:, None, None]
        out[self._scalar_v, 3:] = np.where(self._prismatic[:, None, None], a, moment)
        if self._sphere_j.size:
            columns = R[self._sphere_j].swapaxes(1, 2).copy()  # (s, k, 3, N): R e_k turns about t
            out[self._sphere_v, :3] = columns
            out[self._sphere_v, 3:] = _cross(t[self._sphere_j][:, None], columns)  # t × R e_k
        # The coupling: most model coordinates are one velocity coordinate; the others (a
        # Pa's, two revolutes by opposite angles) by their column (entries ±1: exact).
        if self._uncoupled:
            return _first(out)
        coupled = out[self._coupled_v]
        if self._mixed.size:
            mixed = self.coupling[:, self._mixed].T @ out.reshape(self.nv, -1)
            coupled[self._mixed] = mixed.reshape(-1, 6, N)
        return _first(coupled)

    def _world_twists(
        self, rotations: FloatArray, origins: FloatArray, platform: tuple[FloatArray, FloatArray]
    ) -> FloatArray:
        """:meth:`twists` in the world frame, pose-last (n_coordinates, 6, N): the twists of
        legs on the platform moved by the adjoint of its pose, ``ω' = R ω``,
        ``v' = R v + p × ω'``."""
        T = _last(self.twists(rotations, origins))
        c = self._platform_columns
        if c.size:
            Rpl, ppl = _last(platform[0])[None], _last(platform[1])[None]
            omega = _turn(Rpl, T[c, :3])
            T = T.copy()
            T[c, 3:] = _turn(Rpl, T[c, 3:]) + _cross(ppl, omega)
            T[c, :3] = omega
        return T

    # --- closure ------------------------------------------------------------------------

    def targets(self, platform: tuple[FloatArray, FloatArray]) -> tuple[FloatArray, FloatArray]:
        """World positions (N, K, 3) and rotations (N, K, 3, 3) of the attachments: on the
        platform (placements ``platform``, :func:`platform_placements`) for a leg on the
        base, fixed for a leg on the platform."""
        m = self._on_platform
        if m.all():
            N = platform[0].shape[0]
            return (
                np.broadcast_to(self._target_local, (N, *self._target_local.shape)),
                np.broadcast_to(self._target_rotation, (N, *self._target_rotation.shape)),
            )
        Rpl, ppl = platform
        N = Rpl.shape[0]
        # One product turns every attachment's block [R_t | p_t] (side by side, 3 × 4K).
        moved = (Rpl.reshape(3 * N, 3) @ self._target_blocks).reshape(N, 3, -1, 4)
        moved = moved.transpose(0, 2, 1, 3)  # (N, K, 3, 4)
        pos, R = moved[..., 3] + ppl[:, None], moved[..., :3]
        if m.any():
            pos = np.where(m[:, None], self._target_local, pos)
            R = np.where(m[:, None, None], self._target_rotation, R)
        return pos, R

    def _rotation_errors(
        self, tips: tuple[FloatArray, FloatArray], targets: tuple[FloatArray, FloatArray]
    ) -> FloatArray:
        """``log(R Rtᵀ)`` (N, K', 3) of the K' tips that do not end in a sphere."""
        R = _last(tips[1])[self._oriented]
        E = _first(_compose(R, _last(targets[1])[self._oriented].swapaxes(1, 2)))
        return log3(E.reshape(-1, 3, 3)).reshape(E.shape[0], -1, 3)

    def residual_rows(
        self, tips: tuple[FloatArray, FloatArray], targets: tuple[FloatArray, FloatArray]
    ) -> FloatArray:
        """Dimensionless closure residual (N, rows): per tip, its position error over the
        length scale, then (unless it ends in a sphere) ``log(R Rtᵀ)``."""
        N = tips[0].shape[0]
        rows = np.zeros((N, len(self.tips), 6))
        rows[:, :, :3] = (tips[0] - targets[0]) / self.scale
        if self._oriented.any():
            rows[:, self._oriented, 3:] = self._rotation_errors(tips, targets)
        return rows.reshape(N, -1)[:, self._rows]

    @_in_chunks
    def residual(
        self,
        q: FloatArray,
        pose: FloatArray,
        placements: tuple[FloatArray, FloatArray] | None = None,
    ) -> FloatArray:
        """Closure residual (N, rows) at configurations (N, nq) and poses (N, 6);
        ``placements``, if given, are :meth:`placements` of ``q`` (not computed again)."""
        frames = self.frames(*(placements or self.placements(q)))
        platform = platform_placements(pose)
        return self.residual_rows(self.tip_frames(frames, platform), self.targets(platform))

    @_in_chunks
    def jacobian(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int]
    ) -> tuple[FloatArray, FloatArray]:
        """Derivatives of the residual by the model coordinates (N, rows, n_coordinates)
        and by the free pose coordinates (N, rows, len(free_pose)); in the rotation rows
        the joint part is the world angular velocity (first order in the rotation error).

        A tip's column is its joint's twist (ω; v) taken LOCAL_WORLD_ALIGNED at the tip's
        position p, ``(ω; v + ω × p)``, turned into the world by the platform for a leg
        on the platform; it is filled only where the joint is on the tip's path."""
        rotations, origins = self.placements(q)
        frames = self.frames(rotations, origins)
        twists = _last(self.twists(rotations, origins))[self._pair_column]  # (pairs, 6, N)
        omega = twists[:, :3]
        linear = twists[:, 3:] - _cross(_last(frames[0])[self._pair_tip], omega)
        platform = platform_placements(pose)
        m = self._pair_on_platform
        if m.any():
            Rpl = _last(platform[0])[None]
            omega, linear = omega.copy(), linear.copy()
            omega[m], linear[m] = _turn(Rpl, omega[m]), _turn(Rpl, linear[m])
        N = q.shape[0]
        values = np.concatenate([linear / self.scale, omega], axis=1).reshape(-1, N)
        joint_part = np.zeros((len(self._rows) * self.n_coordinates, N))
        joint_part[self._pair_at] = values[self._pair_picked]
        pose_part = self._pose_columns(
            self.tip_frames(frames, platform), self.targets(platform), pose, free_pose
        )
        return _first(joint_part.reshape(-1, self.n_coordinates, N)), pose_part

    def _pose_columns(
        self,
        tips: tuple[FloatArray, FloatArray],
        targets: tuple[FloatArray, FloatArray],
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
        N, F = pose.shape[0], len(free_pose)
        K, oriented = len(self.tips), self._oriented
        sign = self._sign
        out = np.zeros((N, K, 6, F))
        translations = [c for c, k in enumerate(free_pose) if k < 3]
        for c in translations:
            out[:, :, free_pose[c], c] = sign / self.scale
        turns = [c for c, k in enumerate(free_pose) if k >= 3]
        if turns:
            cz, sz = np.cos(pose[:, 5]), np.sin(pose[:, 5])
            cy, sy = np.cos(pose[:, 4]), np.sin(pose[:, 4])
            zero, one = np.zeros(N), np.ones(N)
            omega = {
                3: np.stack([cz * cy, sz * cy, -sy], axis=1),
                4: np.stack([-sz, cz, zero], axis=1),
                5: np.stack([zero, zero, one], axis=1),
            }
            Omega = np.stack([omega[free_pose[c]] for c in turns], axis=1)  # (N, T, 3)
            moving = np.where(self._on_platform[:, None], tips[0], targets[0])
            arm = moving - pose[:, None, :3]  # (N, K, 3)
            linear = _cross(_last(Omega)[None], _last(arm)[:, None])  # ω × arm: (K, T, 3, N)
            out[:, :, :3, turns] = (
                linear.transpose(3, 0, 2, 1) * (sign / self.scale)[:, None, None]
            )
            if oriented.any():
                phi = self._rotation_errors(tips, targets)  # (N, K', 3)
                signed = (sign[oriented][:, None] * phi).reshape(-1, 3)
                inverse = _left_jacobian_inverse(signed).reshape(N, -1, 3, 3)
                turned = inverse @ np.swapaxes(Omega, 1, 2)[:, None]  # (N, K', 3, T)
                angular = out[:, oriented]  # a copy (boolean index): written back below
                angular[:, :, 3:, turns] = turned * sign[oriented][:, None, None]
                out[:, oriented] = angular
        return out.reshape(N, 6 * K, F)[:, self._rows]

    # --- screws -------------------------------------------------------------------------

    @_in_chunks
    def screws(
        self,
        q: FloatArray,
        pose: FloatArray,
        placements: tuple[FloatArray, FloatArray] | None = None,
    ) -> list[FloatArray]:
        """Per branch chain, its screws (N, rows, 6), world frame, direction first: one row
        per model coordinate of each joint from the base, then, for a spherical end,
        three rotations about the world axes through the attachment point.
        ``placements``, if given, are :meth:`placements` of ``q`` (not computed again)."""
        rotations, origins = placements or self.placements(q)
        platform = platform_placements(pose)
        positions = _last(self.tip_frames(self.frames(rotations, origins), platform)[0])
        twists = self._world_twists(rotations, origins, platform)  # (n_coordinates, 6, N)
        out = []
        for k, tip in enumerate(self.tips):
            rows = twists[self._tip_columns[k]]
            if tip.spherical:
                end = np.zeros((3, 6, rows.shape[-1]))
                end[[0, 1, 2], [0, 1, 2]] = 1.0
                end[:, 3:] = _cross(positions[k][None], _EYE[..., None])  # p × e_k
                rows = np.concatenate([rows, end])
            out.append(np.ascontiguousarray(_first(rows)))
        return out


def platform_placements(pose: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rotations (N, 3, 3) Rz Ry Rx and positions (N, 3) of platform poses (N, 6)."""
    return rotations_from_poses(pose), pose[:, :3]


def placements_at(
    placements: tuple[FloatArray, FloatArray], rows: npt.NDArray[Any]
) -> tuple[FloatArray, FloatArray]:
    """The placements (:meth:`Tree.placements`) of the poses ``rows`` (indices or a mask)
    of a stack, stored pose-last as :meth:`Tree.placements` stores them."""
    rotations, origins = placements
    return _first(_last(rotations)[..., rows]), _first(_last(origins)[..., rows])
