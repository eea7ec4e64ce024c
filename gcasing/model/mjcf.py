"""MJCF closed-loop files: compiled by MuJoCo, rebuilt as gcasing's one internal model.

The file is compiled by MuJoCo's own compiler (``mujoco.MjSpec``), so that defaults,
``childclass``, angle units, ``ref``, frames and the anchors of equality constraints
mean what they mean to MuJoCo; its ``<include>`` files are expanded first, read only
from inside its folder (:func:`expand_includes`); meshes, height fields, textures and
skins are not read (the kinematics does not need them; Menagerie's files are used
without their mesh files): each geom that is or names a mesh, height field or SDF
becomes a 1 mm sphere before compiling, so that names that refer to it still resolve.
From the compiled ``mjModel`` a Pinocchio model is built joint by joint
(:func:`pinocchio_from_mujoco`) and put in a :class:`gcasing.model.loops.LoopModel` with the
equality constraints as loops and couplings and the actuators as MuJoCo counts them
(:func:`read_mjcf`; a spatial tendon's path: :class:`SpatialPath`).

**Configurations.** Pinocchio's ``q`` of a hinge or a slide is MuJoCo's ``qpos`` of
that joint (the same number: a hinge's angle is measured as MuJoCo measures it, and the
body is where the file draws it at ``qpos = ref``: the joint placement carries a turn
of ``-ref`` about the axis, a slide a shift of ``-ref`` along it); a ball's and a free
joint's quaternion is MuJoCo's ``(w, x, y, z)`` written in Pinocchio's order
``(x, y, z, w)``. :class:`QposMap` is that mapping, in one place.

(Over 600 lines: the includes, the compile, the builder, the constraints and the
spatial tendons' paths read one compiled model and share its helpers; splitting them
would spread one mapping over several modules.)

References: MuJoCo documentation, "XML Reference" (``equality``, ``tendon``,
``actuator``) and "Computation" (kinematics: ``mj_kinematics`` turns a hinge about its
anchor by ``qpos − qpos0``); the equality equations as ``engine_core_constraint.c``
(``mj_instantiateEquality``) writes them.
"""

from __future__ import annotations

import dataclasses
import itertools
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError
from gcasing.io import inputs
from gcasing.model.loops import (
    _MJCF_NUMBERS,
    MAX_LOOPS,
    Actuator,
    Coupling,
    Loop,
    LoopModel,
    _check_numbers,
)

__all__ = ["MAX_BODIES", "MAX_JOINTS", "QposMap", "compile_mjcf", "read_mjcf"]

MAX_BODIES = 1024
"""At most this many ``<body>`` elements in an MJCF file (counted in the XML before
compiling, ``<replicate>`` counts multiplied)."""

MAX_JOINTS = 256
"""At most this many joints in an MJCF file (``<joint>`` and ``<freejoint>`` of the
bodies, counted as :data:`MAX_BODIES`): the verdict's dense linear algebra grows with
the cube of the joints (a 300-joint chain used to take gigabytes)."""

MIN_INERTIA = 1e-12
"""The lower bound (kg m², MuJoCo's ``compiler boundinertia``) on each body's principal
inertias when the file's own bound is lower: a 1 mm sphere of density 1000 has about
``1.7e-12``, so the bound changes the inertia of nothing but degenerate bodies."""

# MuJoCo's mjtJoint values (mjFREE 0, mjBALL 1, mjSLIDE 2, mjHINGE 3: mjmodel.h).
_FREE, _BALL, _SLIDE, _HINGE = 0, 1, 2, 3
_SCALAR = (_SLIDE, _HINGE)

_REFUSED = {
    "attach": "<attach> is not read: merge the attached model first",
}

MAX_INCLUDES = 64
"""At most this many ``<include>`` elements read for one MJCF file (Menagerie's
MS-Human-700 has 22), nested at most :data:`MAX_INCLUDE_DEPTH` deep, and at most
``gcasing.io.inputs.MAX_FILE_BYTES`` of text in all."""

MAX_INCLUDE_DEPTH = 8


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


# --- the XML: refusals and bounds before MuJoCo reads it --------------------------------


def _count(element: ET.Element, multiplier: int = 1) -> Iterator[tuple[str, int]]:
    """(tag, count) of the bodies and joints below ``element``, ``<replicate>`` counts
    multiplied."""
    for child in element:
        factor = multiplier
        if child.tag == "replicate":
            try:
                factor *= max(1, int(str(child.get("count", "1")).strip()))
            except ValueError:
                factor *= 1
        if child.tag in ("body", "joint", "freejoint"):
            yield str(child.tag), multiplier
        yield from _count(child, min(factor, 10**9))


def _parse(path: Path, text: str) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"is not valid XML ({exc})", file=str(path)) from None


@dataclass
class _Includes:
    """The state of one expansion: the model file's folder (every included file is in
    its tree), the files read and the bytes read so far."""

    top: Path
    count: int = 0
    size: int = 0


def _included(including: Path, element: ET.Element, state: _Includes) -> Path:
    """The file an ``<include file=...>`` of ``including`` names: a relative path,
    resolved from the including file's folder (as MuJoCo resolves it), inside the model
    file's folder tree once links are followed, a regular file
    (:func:`gcasing.io.inputs.referenced`, the one resolver of paths written in files);
    anything else is a one-line error naming the including file and the element."""
    from gcasing.io import inputs

    name = str(element.get("file", ""))
    what = f"<include file={name!r}>"
    if not name.strip():
        raise DescriptionError(f"{what}: no file named", file=str(including))
    if ":" in name:  # a drive or a URL: not a path relative to the model's folder
        raise DescriptionError(
            f"{what}: an absolute path is not read (only a path relative to the model "
            "file's folder)",
            file=str(including),
        )
    return inputs.referenced(
        name, file=including, key="<include file>", what="MJCF file", tree=state.top
    )


def _expand(path: Path, root: ET.Element, state: _Includes, stack: tuple[Path, ...]) -> None:
    """Replace each ``<include>`` below ``root`` (of the file ``path``) by the children of
    the included file's ``<mujoco>`` root, recursively (:func:`expand_includes`)."""
    for parent in list(root.iter()):
        for index, child in reversed(list(enumerate(parent))):
            if child.tag != "include":
                continue
            target = _included(path, child, state)
            what = f"<include file={child.get('file')!r}>"
            if target in stack:
                raise DescriptionError(f"{what}: includes itself (a cycle)", file=str(path))
            if len(stack) > MAX_INCLUDE_DEPTH:
                raise DescriptionError(
                    f"{what}: includes nested deeper than {MAX_INCLUDE_DEPTH} "
                    "(gcasing.model.mjcf.MAX_INCLUDE_DEPTH)",
                    file=str(path),
                )
            state.count += 1
            if state.count > MAX_INCLUDES:
                raise DescriptionError(
                    f"{what}: more than {MAX_INCLUDES} includes (gcasing.model.mjcf.MAX_INCLUDES)",
                    file=str(path),
                )
            try:
                text = inputs.read_text(target, what="included MJCF file")
            except DescriptionError as exc:
                raise DescriptionError(f"{what}: {exc.problem}", file=str(path)) from None
            state.size += len(text)
            if state.size > inputs.MAX_FILE_BYTES:
                raise DescriptionError(
                    f"{what}: the included files exceed "
                    f"{inputs.MAX_FILE_BYTES // 1024**2} MiB in all",
                    file=str(path),
                )
            included = _parse(target, text)
            if included.tag != "mujoco":
                raise DescriptionError(
                    f"is not MJCF: its root element is <{included.tag}>, not <mujoco> "
                    f"(included by {path.name})",
                    file=str(target),
                )
            _expand(target, included, state, (*stack, target))
            parent.remove(child)
            for k, grandchild in enumerate(list(included)):
                parent.insert(index + k, grandchild)


def expand_includes(path: Path, text: str) -> ET.Element:
    """The root of the MJCF ``text`` (of the file ``path``) with every ``<include
    file=...>`` replaced by the children of the included file's ``<mujoco>`` root, as
    MuJoCo does (the file named relative to the including file's folder). Only files
    inside ``path``'s folder tree are read (a relative path without an escaping
    ``..``, and no link leading out), each through ``gcasing.io.inputs.read_text``; at
    most :data:`MAX_INCLUDES` files, :data:`MAX_INCLUDE_DEPTH` deep, no cycle."""
    root = _parse(path, text)
    if root.find(".//include") is None:
        return root
    top = path.resolve().parent
    _expand(path, root, _Includes(top), (path.resolve(),))
    return root


def _check_xml(path: Path, root: ET.Element) -> None:
    """The refusals and bounds of :func:`read_mjcf` on the XML, before MuJoCo reads it."""
    if root.tag != "mujoco":
        raise DescriptionError(
            f"is not MJCF: its root element is <{root.tag}>, not <mujoco>", file=str(path)
        )
    for tag, message in _REFUSED.items():
        if root.find(f".//{tag}") is not None:
            raise DescriptionError(message, file=str(path))
    for asset in root.iter("model"):
        raise DescriptionError(
            f"<asset><model> {asset.get('name', '')!r} is not read: merge the model first",
            file=str(path),
        )
    bodies = joints = 0
    for world in root.iter("worldbody"):
        for tag, n in _count(world):
            if tag == "body":
                bodies += n
            else:
                joints += n
    if bodies > MAX_BODIES:
        raise DescriptionError(
            f"{bodies} bodies: at most {MAX_BODIES} (gcasing.model.mjcf.MAX_BODIES)",
            file=str(path),
        )
    if joints > MAX_JOINTS:
        raise DescriptionError(
            f"{joints} joints: at most {MAX_JOINTS} (gcasing.model.mjcf.MAX_JOINTS)",
            file=str(path),
        )
    _check_numbers(path, root, _MJCF_NUMBERS)
    equality = root.findall("equality/*")
    if len(equality) > MAX_LOOPS:
        raise DescriptionError(
            f"<equality> holds {len(equality)} constraints: at most {MAX_LOOPS} loops",
            file=str(path),
        )


def _one_line(exc: BaseException) -> str:
    return "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())


def compile_mjcf(path: Path, text: str) -> Any:
    """The ``mujoco.MjModel`` of the MJCF ``text`` (read from ``path``), compiled by
    MuJoCo without reading any other file but its includes (:func:`expand_includes`):
    mesh, height-field and SDF geoms become 1 mm spheres and the mesh, height-field,
    texture and skin assets are removed before compiling. A MuJoCo error is one
    :class:`DescriptionError` line."""
    return _compile_root(path, expand_includes(path, text))


_SDF_PLUGIN = "mujoco.sdf."


def _drop_sdf_plugins(root: ET.Element) -> None:
    """Remove the signed-distance-field plugins (``<extension><plugin
    plugin="mujoco.sdf.…">``, which MuJoCo loads from a library at parse time, and each
    geom's or mesh's ``<plugin>`` using one): their geoms become small spheres like the
    mesh geoms (:func:`_compile_root`), and no other plugin is touched (an actuator's
    plugin is an actuator)."""
    instances: set[str] = set()
    for extension in root.iter("extension"):
        for plugin in list(extension.findall("plugin")):
            if str(plugin.get("plugin", "")).startswith(_SDF_PLUGIN):
                instances |= {str(i.get("name")) for i in plugin.iter("instance")}
                extension.remove(plugin)
    for parent in root.iter():
        if parent.tag not in ("geom", "mesh"):
            continue
        for child in list(parent.findall("plugin")):
            if child.get("instance") in instances or str(child.get("plugin", "")).startswith(
                _SDF_PLUGIN
            ):
                parent.remove(child)


_FILE_ASSETS = ("mesh", "hfield", "texture", "skin")  # the assets that read a file


def _drop_file_assets(root: ET.Element) -> None:
    """Remove the assets that read a file (meshes, height fields, textures, skins) from
    the document before MuJoCo parses it: deleting them from the spec afterwards costs a
    search of the whole spec per asset (2.8 s for MS-Human-700's 190 meshes)."""
    for parent in root.iter():
        if parent.tag in ("asset", "deformable"):
            for child in [c for c in parent if c.tag in _FILE_ASSETS]:
                parent.remove(child)


def _compile_root(path: Path, root: ET.Element) -> Any:
    """:func:`compile_mjcf` of the parsed document ``root``, its includes expanded (its
    SDF plugins and file assets removed in place: :func:`_drop_sdf_plugins`,
    :func:`_drop_file_assets`)."""
    import mujoco

    _check_xml(path, root)
    _drop_sdf_plugins(root)
    _drop_file_assets(root)
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
        shapes = (
            mujoco.mjtGeom.mjGEOM_MESH,
            mujoco.mjtGeom.mjGEOM_HFIELD,
            mujoco.mjtGeom.mjGEOM_SDF,
        )
        for geom in spec.geoms:
            # A geom naming a mesh or a height field takes its shape from it, whatever
            # its type says (a default class may give the type, or none).
            if geom.type in shapes or geom.meshname or geom.hfieldname:
                geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
                geom.size = np.array([1e-3, 0.0, 0.0])
                geom.meshname = ""
                geom.hfieldname = ""
                geom.plugin.active = False
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
        # Small spheres in place of meshes can leave a light body (a fly's head: three
        # co-located spheres, centimetre units) with an inertia MuJoCo rejects as
        # degenerate; a lower bound on the principal inertias keeps it compilable and
        # changes no mass (only a mass of zero or not matters here: idle motions).
        spec.compiler.boundinertia = max(float(spec.compiler.boundinertia), MIN_INERTIA)
        return spec.compile()
    except (ValueError, RuntimeError) as exc:
        raise DescriptionError(
            f"MuJoCo cannot compile it: {_one_line(exc)}", file=str(path)
        ) from None


# --- the Pinocchio model ------------------------------------------------------------------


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
    import mujoco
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
        inertia = pin.Inertia(
            float(mj.body_mass[b]),
            np.array(mj.body_ipos[b]),
            _rotation(mj.body_iquat[b])
            @ np.diag(mj.body_inertia[b])
            @ _rotation(mj.body_iquat[b]).T,
        )
        model.appendBodyToJoint(joint, inertia, offset)
        parent_frame = frame_of[parent] if parent else 0
        frame_of[b] = int(
            model.addFrame(
                pin.Frame(bodies[b], joint, parent_frame, offset, pin.FrameType.BODY), False
            )
        )
    for s in range(mj.nsite):
        site = _name(mj, mujoco.mjtObj.mjOBJ_SITE, s)
        b = int(mj.site_bodyid[s])
        if site:
            placement = body_frame[b] * _se3(_rotation(mj.site_quat[s]), mj.site_pos[s])
            model.addFrame(
                pin.Frame(site, body_joint[b], frame_of[b], placement, pin.FrameType.OP_FRAME),
                False,
            )
    for iq, low, high in limits:
        model.lowerPositionLimit[iq] = low
        model.upperPositionLimit[iq] = high
    qpos_map = QposMap(tuple(entries), int(model.nq))
    model.referenceConfigurations["qpos0"] = qpos_map.q_from_qpos(np.array(mj.qpos0))
    return _Built(model, names, body_joint, body_frame, qpos_map)


# --- equality constraints, tendons, actuators ---------------------------------------------


def _fixed_tendon(
    mj: Any, names: list[str], t: int, path: Path, what: str
) -> tuple[tuple[str, float], ...]:
    """A fixed tendon's joints and coefficients (its length is ``Σ coef·qpos``); a
    spatial tendon is a one-line error naming ``what`` uses it."""
    import mujoco

    tendon = _name(mj, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"
    start, count = int(mj.tendon_adr[t]), int(mj.tendon_num[t])
    out = []
    for w in range(start, start + count):
        if int(mj.wrap_type[w]) != int(mujoco.mjtWrap.mjWRAP_JOINT):
            raise DescriptionError(
                f"{what}: tendon {tendon!r} is a spatial tendon: only fixed tendons (a "
                "combination of joint values) are read",
                file=str(path),
            )
        out.append((names[int(mj.wrap_objid[w])], float(mj.wrap_prm[w])))
    return tuple(out)


@dataclass
class _Wrapped:
    """One ``MjData`` for every spatial tendon of a model (an ``MjData`` of a 700-muscle
    model is large), with MuJoCo's tendon paths at the last ``qpos`` asked."""

    mj: Any
    data: Any = None
    qpos: FloatArray | None = None

    def at(self, qpos: FloatArray) -> Any:
        """The ``MjData`` after ``mj_kinematics``, ``mj_comPos`` and ``mj_tendon`` at
        ``qpos`` (computed once per configuration)."""
        import mujoco

        if self.data is None:
            self.data = mujoco.MjData(self.mj)
        if self.qpos is None or not np.array_equal(self.qpos, qpos):
            self.data.qpos[:] = qpos
            mujoco.mj_kinematics(self.mj, self.data)
            mujoco.mj_comPos(self.mj, self.data)
            mujoco.mj_tendon(self.mj, self.data)
            self.qpos = np.array(qpos)
        return self.data


@dataclass
class SpatialPath:
    """A spatial tendon's straight segments at a configuration
    (:class:`gcasing.model.loops.TendonPath`), its path as MuJoCo's ``mj_tendon`` lays it.

    The wrap objects (``tendon_adr``, ``tendon_num``, ``wrap_type``, ``wrap_objid``,
    ``wrap_prm``) in order: a site is a point of its body; a pulley starts a branch
    whose lengths count ``1 / divisor``; a wrapping geom (sphere, cylinder) adds the
    two points where the path touches it, or none when the straight path misses it
    (MuJoCo's ``wrap_xpos``, ``wrap_obj`` at that configuration: the one thing taken
    from MuJoCo at run time, and only for a tendon that has a wrapping geom; the arc
    between the two points is not a segment). Each point is given in the frame of the
    Pinocchio joint its body hangs on (:func:`pinocchio_from_mujoco`)."""

    mj: Any
    tendon: int
    built: _Built
    wraps: bool
    state: _Wrapped
    _fixed: list[tuple[int, FloatArray, int, FloatArray, float]] | None = field(
        default=None, init=False, repr=False
    )

    def _local(self, body: int, point: FloatArray) -> FloatArray:
        """A point of MuJoCo body ``body`` (in the body's frame) in its joint's frame."""
        frame = self.built.body_frame[body]
        return np.asarray(frame.rotation @ point + frame.translation, dtype=float)

    def _points(self, q: FloatArray) -> list[tuple[str, int, FloatArray, float]]:
        """The path's points in order: ``(kind, body, point in the body's frame,
        divisor)``, ``kind`` ``"site"``, ``"geom"`` or ``"pulley"``."""
        import mujoco

        mj = self.mj
        start, count = int(mj.tendon_adr[self.tendon]), int(mj.tendon_num[self.tendon])
        objects = [
            (int(mj.wrap_type[w]), int(mj.wrap_objid[w]), float(mj.wrap_prm[w]))
            for w in range(start, start + count)
        ]
        site, pulley = int(mujoco.mjtWrap.mjWRAP_SITE), int(mujoco.mjtWrap.mjWRAP_PULLEY)
        data, num = None, 0  # MuJoCo's path at q: only for a tendon with a wrapping geom
        if self.wraps:
            data = self.state.at(self.built.qpos_map.qpos_from_q(q, np.array(mj.qpos0)))
            adr, num = int(data.ten_wrapadr[self.tendon]), int(data.ten_wrapnum[self.tendon])
            ids = np.asarray(data.wrap_obj).ravel()[adr : adr + num]
            where = np.asarray(data.wrap_xpos).reshape(-1, 3)[adr : adr + num]
        out: list[tuple[str, int, FloatArray, float]] = []
        k = 0
        for kind, obj, prm in objects:
            if kind == site:
                out.append(("site", int(mj.site_bodyid[obj]), np.array(mj.site_pos[obj]), 0))
                k += 1
            elif kind == pulley:
                out.append(("pulley", 0, np.zeros(3), prm))
                k += 1
            elif data is not None and k + 1 < num and ids[k] == obj and ids[k + 1] == obj:
                body = int(mj.geom_bodyid[obj])
                rotation = np.array(data.xmat[body]).reshape(3, 3)
                for point in where[k : k + 2]:
                    local = rotation.T @ (point - np.array(data.xpos[body]))
                    out.append(("geom", body, local, float(obj)))
                k += 2
        return out

    def segments(self, q: FloatArray) -> list[tuple[int, FloatArray, int, FloatArray, float]]:
        """The straight segments at ``q`` (:class:`gcasing.model.loops.TendonPath`); a path
        without a wrapping geom has the same segments at every ``q`` (sites and pulleys
        are fixed in their bodies): they are laid once."""
        if not self.wraps and self._fixed is not None:
            return self._fixed
        out = self._segments(q)
        if not self.wraps:
            self._fixed = out
        return out

    def _segments(self, q: FloatArray) -> list[tuple[int, FloatArray, int, FloatArray, float]]:
        points = self._points(q)
        out = []
        weight = 1.0
        for (k0, b0, p0, x0), (k1, b1, p1, x1) in itertools.pairwise(points):
            if k0 == "pulley":
                weight = 1.0 / x0
                continue
            if k1 == "pulley" or (k0 == k1 == "geom" and x0 == x1):
                continue  # a branch's end, or the arc on a wrapping geom
            out.append(
                (
                    self.built.body_joint[b0],
                    self._local(b0, p0),
                    self.built.body_joint[b1],
                    self._local(b1, p1),
                    weight,
                )
            )
        return out


def _coupling(
    mj: Any, e: int, kind: str, label: str, what: str, names: list[str], path: Path
) -> Coupling:
    """Equality ``e`` (``joint`` or ``tendon``) as a :class:`~gcasing.model.loops.Coupling`:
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


def _is_spatial(mj: Any, t: int) -> bool:
    import mujoco

    start = int(mj.tendon_adr[t])
    return int(mj.wrap_type[start]) != int(mujoco.mjtWrap.mjWRAP_JOINT)


def _spatial_actuator(
    mj: Any, built: _Built, t: int, name: str, path: Path, state: _Wrapped
) -> Actuator:
    """The actuator of spatial tendon ``t`` (:class:`SpatialPath`); a wrap object other
    than a site, a pulley, a sphere or a cylinder is a one-line error."""
    import mujoco

    start, count = int(mj.tendon_adr[t]), int(mj.tendon_num[t])
    kinds = {int(mj.wrap_type[w]) for w in range(start, start + count)}
    geoms = {int(mujoco.mjtWrap.mjWRAP_SPHERE), int(mujoco.mjtWrap.mjWRAP_CYLINDER)}
    known = geoms | {int(mujoco.mjtWrap.mjWRAP_SITE), int(mujoco.mjtWrap.mjWRAP_PULLEY)}
    if not kinds <= known:
        tendon = _name(mj, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"
        raise DescriptionError(
            f"<actuator> {name!r}: spatial tendon {tendon!r} has a wrap object that is not "
            "a site, a pulley, a sphere or a cylinder: not read",
            file=str(path),
        )
    route = SpatialPath(mj, t, built, bool(kinds & geoms), state)
    return Actuator(name, (), "spatial", route)  # ``joints``: :func:`read_mjcf`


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

    from gcasing.model.precision import precision_of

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
    coupled = {
        int(mj.eq_obj1id[e])
        for e in range(mj.neq)
        if int(mj.eq_type[e]) == int(mujoco.mjtEq.mjEQ_TENDON)
    } | {
        int(mj.eq_obj2id[e])
        for e in range(mj.neq)
        if int(mj.eq_type[e]) == int(mujoco.mjtEq.mjEQ_TENDON)
    }
    for t in range(mj.ntendon):
        if mj.tendon_limited[t] and t not in coupled:
            label = _name(mj, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"
            low, high = (float(x) for x in mj.tendon_range[t])
            more.append(
                f"tendon {label!r} has a range [{low:g}, {high:g}] (a limit, not an "
                "equality): not a constraint here"
            )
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
        # A spatial tendon's joints: the coefficients of its row at qpos0 (what it drives
        # there: LoopModel.actuated_joints, sub_model; the rows themselves depend on q).
        rows = result.actuator_rows(result.file_configuration())
        result.actuators = tuple(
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
    return result
