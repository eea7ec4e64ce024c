"""MJCF closed-loop files: compiled by MuJoCo, rebuilt as gcasing's one internal model.

The file is compiled by MuJoCo's own compiler (``mujoco.MjSpec``), so that defaults,
``childclass``, angle units, ``ref``, frames and the anchors of equality constraints
mean what they mean to MuJoCo; its ``<include>`` files are expanded first, read only
from inside its folder (:func:`gcasing.model.mjcf_compile.expand_includes`); meshes,
height fields, textures and skins are not read (the kinematics does not need them;
Menagerie's files are used without their mesh files): each geom that is or names a
mesh, height field or SDF becomes a 1 mm sphere before compiling, so that names that
refer to it still resolve (:mod:`gcasing.model.mjcf_compile`). From the compiled
``mjModel`` a Pinocchio model is built joint by joint
(:func:`gcasing.model.mjcf_build.pinocchio_from_mujoco`) and put in a
:class:`gcasing.model.loops.LoopModel` with the equality constraints as loops and
couplings and the actuators as MuJoCo counts them (:func:`read_mjcf`, this module; a
spatial tendon's path: :class:`gcasing.model.mjcf_tendons.SpatialPath`).

**Configurations.** Pinocchio's ``q`` of a hinge or a slide is MuJoCo's ``qpos`` of
that joint (the same number: a hinge's angle is measured as MuJoCo measures it, and the
body is where the file draws it at ``qpos = ref``: the joint placement carries a turn
of ``-ref`` about the axis, a slide a shift of ``-ref`` along it); a ball's and a free
joint's quaternion is MuJoCo's ``(w, x, y, z)`` written in Pinocchio's order
``(x, y, z, w)``. :class:`gcasing.model.mjcf_build.QposMap` is that mapping, in one
place.

References: MuJoCo documentation, "XML Reference" (``equality``, ``tendon``,
``actuator``) and "Computation" (kinematics: ``mj_kinematics`` turns a hinge about its
anchor by ``qpos − qpos0``); the equality equations as ``engine_core_constraint.c``
(``mj_instantiateEquality``) writes them.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from gcasing.errors import DescriptionError
from gcasing.model.loop_parts import Actuator, Coupling, Loop
from gcasing.model.loops import LoopModel
from gcasing.model.mjcf_build import (
    _SCALAR,
    _body_names,
    _Built,
    _name,
    _rotation,
    _se3,
    pinocchio_from_mujoco,
)
from gcasing.model.mjcf_compile import MAX_BODIES, MAX_JOINTS, _compile_root, expand_includes
from gcasing.model.mjcf_tendons import _fixed_tendon, _is_spatial, _spatial_actuator, _Wrapped
from gcasing.model.precision import precision_of

__all__ = ["read_mjcf"]


# --- the XML: refusals and bounds before MuJoCo reads it --------------------------------


# --- the Pinocchio model ------------------------------------------------------------------


# --- equality constraints, tendons, actuators ---------------------------------------------


def _coupling(
    mj: Any, e: int, kind: str, label: str, what: str, names: list[str], path: Path
) -> Coupling:
    """Equality ``e`` (``joint`` or ``tendon``) as a :class:`~gcasing.model.loop_parts.Coupling`:
    its objects' joints and coefficients, their values at ``qpos0`` (a joint's
    ``qpos0``, a tendon's ``tendon_length0``) and ``polycoef`` (``eq_data[0:5]``)."""
    one, two = int(mj.eq_obj1id[e]), int(mj.eq_obj2id[e])
    first: tuple[tuple[str, float], ...]
    second: tuple[tuple[str, float], ...]
    if kind == "joint":
        for j in (one, two):
            if j >= 0 and int(mj.jnt_type[j]) not in _SCALAR:
                raise DescriptionError(
                    f"{what}: joint {names[j]!r} is not a hinge or a slide", file=str(path)
                )
        first = ((names[one], 1.0),)
        second = ((names[two], 1.0),) if two >= 0 else ()
        refs = (
            float(mj.qpos0[mj.jnt_qposadr[one]]),
            float(mj.qpos0[mj.jnt_qposadr[two]]) if two >= 0 else 0.0,
        )
    else:
        first = _fixed_tendon(mj, names, one, path, what)
        second = _fixed_tendon(mj, names, two, path, what) if two >= 0 else ()
        refs = (
            float(mj.tendon_length0[one]),
            float(mj.tendon_length0[two]) if two >= 0 else 0.0,
        )
    if kind == "joint" and one == two:
        raise DescriptionError(f"{what}: couples joint {names[one]!r} to itself", file=str(path))
    polycoef = tuple(float(x) for x in mj.eq_data[e][:5])
    return Coupling(label or f"{kind}{e + 1}", kind, first, second, refs, polycoef)


def _loop_ends(mj: Any, e: int, kind: str, built: _Built) -> tuple[list[int], list[Any]]:
    """The bodies and placements (in their joints' frames) of the two ends of
    ``connect`` or ``weld`` ``e``: a body ``connect`` at ``eq_data[0:3]`` in body1's
    frame and ``eq_data[3:6]`` in body2's (as compiled: the two points coincide at
    ``qpos0``); a body ``weld`` on body1 at ``eq_data[3:6]`` turned by the ``relpose``
    quaternion ``eq_data[6:10]``, on body2 at the anchor ``eq_data[0:3]`` (MuJoCo holds
    body2's orientation at body1's times ``relpose``); a site constraint at its two
    sites' frames."""
    import mujoco

    one, two = int(mj.eq_obj1id[e]), int(mj.eq_obj2id[e])
    data = np.array(mj.eq_data[e], dtype=float)
    if int(mj.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
        owners = [int(mj.site_bodyid[s]) for s in (one, two)]
        placements = [
            built.body_frame[b] * _se3(_rotation(mj.site_quat[s]), mj.site_pos[s])
            for b, s in zip(owners, (one, two), strict=True)
        ]
    elif kind == "connect":
        owners = [one, two]
        placements = [
            built.body_frame[one] * _se3(np.eye(3), data[0:3]),
            built.body_frame[two] * _se3(np.eye(3), data[3:6]),
        ]
    else:
        owners = [one, two]
        placements = [
            built.body_frame[one] * _se3(_rotation(data[6:10]), data[3:6]),
            built.body_frame[two] * _se3(np.eye(3), data[0:3]),
        ]
    return owners, placements


def _equalities(
    mj: Any, built: _Built, path: Path
) -> tuple[list[Loop], list[Coupling], list[str]]:
    """The loops (``connect``: ``3d``, ``weld``: ``6d``, each end a frame ``loopK_a``,
    ``loopK_b`` added to ``built.model``: :func:`_loop_ends`) and couplings (``joint``,
    ``tendon``: :func:`_coupling`) of the compiled equality constraints. Inactive
    constraints (``eq_active0 = 0``) are left out and listed in the notes; a loop
    between two points of one body is an error."""
    import mujoco
    import pinocchio as pin

    bodies = _body_names(mj)
    loops: list[Loop] = []
    couplings: list[Coupling] = []
    notes: list[str] = []
    kinds = {
        int(mujoco.mjtEq.mjEQ_CONNECT): "connect",
        int(mujoco.mjtEq.mjEQ_WELD): "weld",
        int(mujoco.mjtEq.mjEQ_JOINT): "joint",
        int(mujoco.mjtEq.mjEQ_TENDON): "tendon",
    }
    for e in range(mj.neq):
        kind = kinds.get(int(mj.eq_type[e]))
        label = _name(mj, mujoco.mjtObj.mjOBJ_EQUALITY, e)
        what = f"<equality> {kind or 'constraint'} {label or e + 1}"
        if kind is None:
            raise DescriptionError(
                f"{what}: equality type {int(mj.eq_type[e])} (flex) is not read", file=str(path)
            )
        if not mj.eq_active0[e]:
            notes.append(
                f"{what} is inactive in the file (eq active=false): not a constraint here"
            )
        elif kind in ("joint", "tendon"):
            couplings.append(_coupling(mj, e, kind, label, what, built.joint_names, path))
        else:
            owners, placements = _loop_ends(mj, e, kind, built)
            if owners[0] == owners[1]:
                raise DescriptionError(
                    f"{what}: body {bodies[owners[0]]!r} is connected to itself (a "
                    "constraint between two points of one body)",
                    file=str(path),
                )
            k = len(loops) + 1
            for side, body, placement in zip("ab", owners, placements, strict=True):
                frame = pin.Frame(
                    f"loop{k}_{side}", built.body_joint[body], placement, pin.FrameType.OP_FRAME
                )
                built.model.addFrame(frame, False)
            kind_of = "3d" if kind == "connect" else "6d"
            loops.append(Loop(label or f"loop{k}", kind_of, f"loop{k}_a", f"loop{k}_b"))
    return loops, couplings, notes


def _actuators(mj: Any, built: _Built, path: Path) -> tuple[list[Actuator], list[str], list[str]]:
    """The actuators as MuJoCo counts them (``nu``): a joint transmission (``joint``,
    ``jointinparent``) on a hinge or slide drives that joint; a tendon transmission on a
    fixed tendon drives its combination of joints (``Σ coef·q̇``). A body transmission
    (an ``<adhesion>`` actuator) acts through the body's contacts and drives no joint
    rate: its name goes to the third list (:attr:`LoopModel.contact_actuators`). Other
    transmissions (site, slider-crank; a ball joint's) are listed in the notes, not
    counted."""
    import mujoco

    out: list[Actuator] = []
    contact: list[str] = []
    state = _Wrapped(mj)
    notes: list[str] = []
    joint_kinds = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
    for a in range(mj.nu):
        name = _name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"actuator{a}"
        trn, target = int(mj.actuator_trntype[a]), int(mj.actuator_trnid[a, 0])
        names = built.joint_names
        if trn in joint_kinds and int(mj.jnt_type[target]) in _SCALAR:
            out.append(Actuator(name, ((names[target], 1.0),), "joint"))
        elif trn == int(mujoco.mjtTrn.mjTRN_TENDON) and _is_spatial(mj, target):
            out.append(_spatial_actuator(mj, built, target, name, path, state))
        elif trn == int(mujoco.mjtTrn.mjTRN_TENDON):
            joints = _fixed_tendon(mj, names, target, path, f"<actuator> {name!r}")
            out.append(Actuator(name, joints, "tendon"))
        elif trn == int(mujoco.mjtTrn.mjTRN_BODY):
            contact.append(name)
        else:
            how = mujoco.mjtTrn(trn).name.removeprefix("mjTRN_").lower()
            notes.append(f"actuator {name!r} ({how} transmission) is not counted: not read")
    return out, contact, notes


def read_mjcf(path: Path, text: str) -> LoopModel:
    """The :class:`~gcasing.model.loops.LoopModel` of an MJCF file compiled by MuJoCo
    (:func:`compile_mjcf`, :func:`pinocchio_from_mujoco`): loops and couplings from its
    equality constraints, actuators as MuJoCo counts them, springs (joints with a
    ``stiffness``), keyframes (``key_qpos`` as Pinocchio ``q``), ``qpos0`` as the file's
    configuration."""
    import mujoco

    root = expand_includes(path, text)
    mj = _compile_root(path, root)
    if mj.nbody - 1 > MAX_BODIES or mj.njnt > MAX_JOINTS:
        raise DescriptionError(
            f"{mj.nbody - 1} bodies, {mj.njnt} joints: at most {MAX_BODIES} and {MAX_JOINTS}",
            file=str(path),
        )
    model_name = bytes(mj.names).split(b"\0", 1)[0].decode("utf-8", "replace")
    built = pinocchio_from_mujoco(mj, path, model_name or path.stem)
    loops, couplings, notes = _equalities(mj, built, path)
    tendon_driven = any(
        int(mj.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_TENDON) for a in range(mj.nu)
    )
    if not loops and not couplings and not tendon_driven:
        raise DescriptionError(
            "no <equality> constraint and no tendon actuator: a tree, not a closed-loop "
            "file (nothing couples its joints)",
            file=str(path),
        )
    actuators, contact, more = _actuators(mj, built, path)
    more.extend(_limited_tendons(mj))
    actuated = tuple(dict.fromkeys(a.joints[0][0] for a in actuators if a.transmission == "joint"))
    springs = tuple(built.joint_names[j] for j in range(mj.njnt) if float(mj.jnt_stiffness[j]) > 0)
    keyframes = {}
    for k in range(mj.nkey):
        key = _name(mj, mujoco.mjtObj.mjOBJ_KEY, k) or f"key{k}"
        keyframes[key] = built.qpos_map.q_from_qpos(np.array(mj.key_qpos[k]))
    result = LoopModel(
        str(path),
        built.model,
        tuple(loops),
        actuated,
        "mjcf",
        springs=springs,
        couplings=tuple(couplings),
        actuators=tuple(actuators),
        keyframes=keyframes,
        notes=(*notes, *more),
        precision=precision_of(root),
        contact_actuators=tuple(contact),
    )
    if any(a.transmission == "spatial" for a in actuators):
        result.actuators = _spatial_joints(result, actuators)
    return result


def _limited_tendons(mj: Any) -> list[str]:
    """A note for each tendon with a range that no tendon equality couples: its range is
    a limit, not a constraint of the mechanism."""
    import mujoco

    coupled = {
        int(mj.eq_obj1id[e])
        for e in range(mj.neq)
        if int(mj.eq_type[e]) == int(mujoco.mjtEq.mjEQ_TENDON)
    } | {
        int(mj.eq_obj2id[e])
        for e in range(mj.neq)
        if int(mj.eq_type[e]) == int(mujoco.mjtEq.mjEQ_TENDON)
    }
    more: list[str] = []
    for t in range(mj.ntendon):
        if mj.tendon_limited[t] and t not in coupled:
            label = _name(mj, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"
            low, high = (float(x) for x in mj.tendon_range[t])
            more.append(
                f"tendon {label!r} has a range [{low:g}, {high:g}] (a limit, not an "
                "equality): not a constraint here"
            )
    return more


def _spatial_joints(result: LoopModel, actuators: list[Actuator]) -> tuple[Actuator, ...]:
    """``actuators`` with each spatial tendon's joints: the coefficients of its row at
    qpos0 (what it drives there: LoopModel.actuated_joints, sub_model; the rows
    themselves depend on q)."""
    rows = result.actuator_rows(result.file_configuration())
    return tuple(
        dataclasses.replace(
            a,
            joints=tuple(
                (name, float(rows[k, result.columns[name][0]]))
                for name in result.joints
                if result.columns[name][1] - result.columns[name][0] == 1
                and abs(float(rows[k, result.columns[name][0]])) > 1e-12
            ),
        )
        if a.transmission == "spatial"
        else a
        for k, a in enumerate(actuators)
    )
