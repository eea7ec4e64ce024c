"""A compiled MuJoCo model rebuilt joint by joint as a Pinocchio model.

:func:`pinocchio_from_mujoco` turns an ``mjModel`` into a Pinocchio model with the same
bodies, joints and sites: a hinge's or a slide's ``q`` is MuJoCo's ``qpos`` of that
joint (its placement carries a turn or a shift of ``-ref``), a ball's and a free
joint's quaternion MuJoCo's ``(w, x, y, z)`` in Pinocchio's ``(x, y, z, w)`` order
(:class:`QposMap`, the one mapping).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError

__all__ = ["QposMap"]


# MuJoCo's mjtJoint values (mjFREE 0, mjBALL 1, mjSLIDE 2, mjHINGE 3: mjmodel.h).
_FREE, _BALL, _SLIDE, _HINGE = 0, 1, 2, 3
_SCALAR = (_SLIDE, _HINGE)


@dataclass(frozen=True)
class QposMap:
    """MuJoCo's ``qpos`` and Pinocchio's ``q``, joint by joint: for each MuJoCo joint,
    its type (``free``, ``ball``, ``slide``, ``hinge``), ``qpos`` address, Pinocchio
    ``idx_q``, MuJoCo ``dof`` address and Pinocchio ``idx_v``."""

    joints: tuple[tuple[str, int, int, int, int], ...]
    nq: int

    def q_from_qpos(self, qpos: FloatArray) -> FloatArray:
        """Pinocchio's ``q`` (shape ``(nq,)``) of MuJoCo's ``qpos``."""
        q = np.zeros(self.nq)
        for kind, adr, iq, _, _ in self.joints:
            if kind == "free":
                q[iq : iq + 3] = qpos[adr : adr + 3]
                q[iq + 3 : iq + 6], q[iq + 6] = qpos[adr + 4 : adr + 7], qpos[adr + 3]
            elif kind == "ball":
                q[iq : iq + 3], q[iq + 3] = qpos[adr + 1 : adr + 4], qpos[adr]
            else:
                q[iq] = qpos[adr]
        return q

    def qpos_from_q(self, q: FloatArray, qpos: FloatArray) -> FloatArray:
        """MuJoCo's ``qpos`` of Pinocchio's ``q`` (``qpos`` a template of the right
        size: MuJoCo's own ``qpos0``)."""
        out = np.array(qpos, dtype=float)
        for kind, adr, iq, _, _ in self.joints:
            if kind == "free":
                out[adr : adr + 3] = q[iq : iq + 3]
                out[adr + 3], out[adr + 4 : adr + 7] = q[iq + 6], q[iq + 3 : iq + 6]
            elif kind == "ball":
                out[adr], out[adr + 1 : adr + 4] = q[iq + 3], q[iq : iq + 3]
            else:
                out[adr] = q[iq]
        return out


def _se3(rotation: FloatArray, translation: FloatArray) -> Any:
    import pinocchio as pin

    return pin.SE3(np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float))


def _rotation(quat: FloatArray) -> FloatArray:
    """The rotation matrix of a MuJoCo quaternion ``(w, x, y, z)`` (normalised)."""
    import mujoco

    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q)
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, q)
    return out.reshape(3, 3)


def _axis_joint(kind: str, axis: FloatArray) -> Any:
    """A Pinocchio revolute or prismatic joint about ``axis`` (the aligned model when
    ``axis`` is a coordinate axis)."""
    import pinocchio as pin

    for k, letter in enumerate("XYZ"):
        if np.array_equal(axis, np.eye(3)[k]):
            return getattr(pin, f"JointModel{'R' if kind == 'hinge' else 'P'}{letter}")()
    if kind == "hinge":
        return pin.JointModelRevoluteUnaligned(axis)
    return pin.JointModelPrismaticUnaligned(axis)


def _name(model: Any, kind: Any, index: int) -> str:
    import mujoco

    return str(mujoco.mj_id2name(model, kind, index) or "")


def _joint_names(mj: Any) -> list[str]:
    """Each MuJoCo joint's name; an unnamed one ``BODY_free`` (a free joint) or
    ``BODY_jointK`` (the K-th joint of its body), as Pinocchio's MJCF parser names a
    free joint; never two alike."""
    import mujoco

    names = [_name(mj, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(mj.njnt)]
    taken = set(names)
    bodies = _body_names(mj) if not all(names) else []
    for j, name in enumerate(names):
        if name:
            continue
        body = bodies[int(mj.jnt_bodyid[j])]
        k = j - int(mj.body_jntadr[mj.jnt_bodyid[j]])
        base = f"{body}_free" if int(mj.jnt_type[j]) == _FREE else f"{body}_joint{k}"
        candidate, n = base, 1
        while candidate in taken:
            n += 1
            candidate = f"{base}{n}"
        names[j] = candidate
        taken.add(candidate)
    return names


def _body_names(mj: Any) -> list[str]:
    import mujoco

    names = [_name(mj, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(mj.nbody)]
    return [name or f"body{b}" for b, name in enumerate(names)]


def _joint_step(mj: Any, j: int, offset: Any) -> tuple[Any, Any, str, Any]:
    """MuJoCo joint ``j`` as a Pinocchio joint after the placement ``offset`` (of its
    body, or from the previous joint of the body): ``(placement, joint model, type,
    the offset after it)``. A hinge's placement is ``offset · T(pos) · R(axis, −ref)``
    and the body follows at ``T(−pos)``, so that the joint turns the body about its
    anchor by ``qpos − ref`` as ``mj_kinematics`` does; a slide's is shifted by
    ``−ref·axis``; a ball turns about its anchor; a free joint places the body in the
    world (MuJoCo's free-joint ``qpos`` is the body's world pose)."""
    import pinocchio as pin

    kind = int(mj.jnt_type[j])
    anchor, axis = np.array(mj.jnt_pos[j]), np.array(mj.jnt_axis[j])
    ref = float(mj.qpos0[mj.jnt_qposadr[j]])
    if kind == _FREE:
        return pin.SE3.Identity(), pin.JointModelFreeFlyer(), "free", pin.SE3.Identity()
    after = _se3(np.eye(3), -anchor)
    if kind == _BALL:
        return offset * _se3(np.eye(3), anchor), pin.JointModelSpherical(), "ball", after
    if kind == _HINGE:
        turn = pin.AngleAxis(-ref, axis).matrix()
        placement = offset * _se3(np.eye(3), anchor) * _se3(turn, np.zeros(3))
        return placement, _axis_joint("hinge", axis), "hinge", after
    placement = offset * _se3(np.eye(3), anchor - ref * axis)
    return placement, _axis_joint("slide", axis), "slide", after


@dataclass
class _Built:
    model: Any  # pin.Model
    joint_names: list[str]
    body_joint: list[int]  # per MuJoCo body, the Pinocchio joint it hangs on
    body_frame: list[Any]  # per MuJoCo body, its frame in that joint's frame (SE3)
    qpos_map: QposMap


def _inertia(mj: Any, b: int) -> Any:
    """The Pinocchio inertia of MuJoCo body ``b`` (``body_mass``, ``body_ipos``,
    ``body_iquat``, ``body_inertia``)."""
    import pinocchio as pin

    return pin.Inertia(
        float(mj.body_mass[b]),
        np.array(mj.body_ipos[b]),
        _rotation(mj.body_iquat[b]) @ np.diag(mj.body_inertia[b]) @ _rotation(mj.body_iquat[b]).T,
    )


def _add_sites(
    mj: Any, model: Any, body_joint: list[int], body_frame: list[Any], frame_of: list[int]
) -> None:
    """An ``OP_FRAME`` per named site of ``mj``, on its body's joint and frame."""
    import mujoco
    import pinocchio as pin

    for s in range(mj.nsite):
        site = _name(mj, mujoco.mjtObj.mjOBJ_SITE, s)
        b = int(mj.site_bodyid[s])
        if site:
            placement = body_frame[b] * _se3(_rotation(mj.site_quat[s]), mj.site_pos[s])
            model.addFrame(
                pin.Frame(site, body_joint[b], frame_of[b], placement, pin.FrameType.OP_FRAME),
                False,
            )


def pinocchio_from_mujoco(mj: Any, path: Path, name: str) -> _Built:
    """The Pinocchio model of the compiled MuJoCo model ``mj``.

    Per body (MuJoCo orders parents first): its placement ``body_pos``/``body_quat`` in
    its parent's frame; each of its joints, in MuJoCo's order, becomes a Pinocchio joint
    of MuJoCo's name (hinge: revolute about ``jnt_axis`` through ``jnt_pos``; slide:
    prismatic along ``jnt_axis``; ball: spherical at ``jnt_pos``; free: a free-flyer on
    the world), several joints of one body chained through massless intermediate
    bodies; a hinge's placement turned by ``-ref`` about its axis and a slide's
    shifted by ``-ref`` along it, so that Pinocchio's value is MuJoCo's ``qpos``
    (module docstring). A body without a joint is rigidly fixed to the joint its
    parent hangs on. Each body's inertia (``body_mass``, ``body_ipos``,
    ``body_iquat``, ``body_inertia``) goes to the last joint of its chain; a ``BODY``
    frame per body and an ``OP_FRAME`` per named site carry their names. Joint ranges
    (``jnt_range`` where ``jnt_limited``) are the position limits; the others are
    unbounded.
    """
    import pinocchio as pin

    model = pin.Model()
    model.name = name
    bodies = _body_names(mj)
    names = _joint_names(mj)
    body_joint = [0] * mj.nbody
    body_frame = [pin.SE3.Identity()] * mj.nbody
    frame_of = [0] * mj.nbody  # the Pinocchio frame id of each body's BODY frame
    entries: list[tuple[str, int, int, int, int]] = []
    limits: list[tuple[int, float, float]] = []
    for b in range(1, mj.nbody):
        parent = int(mj.body_parentid[b])
        joint = body_joint[parent]
        offset = body_frame[parent] * _se3(_rotation(mj.body_quat[b]), mj.body_pos[b])
        for j in range(int(mj.body_jntadr[b]), int(mj.body_jntadr[b] + mj.body_jntnum[b])):
            if int(mj.jnt_type[j]) == _FREE and parent != 0:
                raise DescriptionError(
                    f"free joint {names[j]!r} of body {bodies[b]!r} is not on a top-level "
                    "body: not supported",
                    file=str(path),
                )
            placement, model_j, tag, offset = _joint_step(mj, j, offset)
            joint = int(model.addJoint(joint, model_j, placement, names[j]))
            model.addJointFrame(joint, -1)
            entries.append(
                (
                    tag,
                    int(mj.jnt_qposadr[j]),
                    int(model.joints[joint].idx_q),
                    int(mj.jnt_dofadr[j]),
                    int(model.joints[joint].idx_v),
                )
            )
            if tag in ("hinge", "slide") and mj.jnt_limited[j]:
                low, high = (float(x) for x in mj.jnt_range[j])
                limits.append((int(model.joints[joint].idx_q), low, high))
        body_joint[b], body_frame[b] = joint, offset
        model.appendBodyToJoint(joint, _inertia(mj, b), offset)
        parent_frame = frame_of[parent] if parent else 0
        frame_of[b] = int(
            model.addFrame(
                pin.Frame(bodies[b], joint, parent_frame, offset, pin.FrameType.BODY), False
            )
        )
    _add_sites(mj, model, body_joint, body_frame, frame_of)
    for iq, low, high in limits:
        model.lowerPositionLimit[iq] = low
        model.upperPositionLimit[iq] = high
    qpos_map = QposMap(tuple(entries), int(model.nq))
    model.referenceConfigurations["qpos0"] = qpos_map.q_from_qpos(np.array(mj.qpos0))
    return _Built(model, names, body_joint, body_frame, qpos_map)
