"""Closed-loop mechanisms as the ecosystem writes them: reading, loop kinematics, mounting.

Two input forms, read unchanged:

- a URDF tree with a loop sidecar ``robot.yaml`` beside it (Gepetto's
  example-parallel-robots / toolbox-parallel-robots, arXiv 2504.04767): ``closed_loop``
  (pairs of frame names), ``type`` (``3d``: the two frames' origins coincide; ``6d``:
  the two frames coincide; gcasing's additions ``5d``/``revolute``, ``cylindrical``,
  ``planar`` about the frames' z axes: :data:`LOOP_KINDS`), ``name_mot`` (the actuated
  joints), optional ``joint_name``/``joint_type`` (a revolute standing in for a ball,
  a universal joint or a rigid link: :data:`JOINT_TYPES`);
- an MJCF file whose ``<equality>`` holds ``connect`` (point) and ``weld`` (frame)
  constraints, built by Pinocchio's MJCF parser (actuated joints: those of
  ``<actuator>``'s ``joint=`` attributes).

Both become one :class:`LoopModel`: a Pinocchio model, its loops as pairs of frames,
the actuated joints. Its :meth:`LoopModel.residual` and :meth:`LoopModel.jacobian`
are the one implementation of the closure equations; :func:`mount` solves them for
the closed configuration nearest a given one.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gcasing import inputs
from gcasing._arrays import FloatArray
from gcasing.errors import (
    BrokenReferenceError,
    DescriptionError,
    GcasingError,
    InvalidValueError,
    did_you_mean,
)
from gcasing.inputs import LOOP_SUFFIXES

if TYPE_CHECKING:
    from gcasing.precision import ClosureTolerance

__all__ = [
    "CLOSURE_TOL",
    "LOOP_ALIASES",
    "LOOP_KINDS",
    "LOOP_SUFFIXES",
    "MAX_LOOPS",
    "Loop",
    "LoopModel",
    "Mounting",
    "MountingError",
    "distance",
    "mount",
    "read_loop_model",
    "sub_model",
]


CLOSURE_TOL = 1e-10
"""A configuration is closed when every loop's residual is at most this: positions in
units of the model's length scale (:attr:`LoopModel.length_scale`), angles in radians."""

LOOP_KINDS: dict[str, tuple[int, int]] = {
    "6d": (3, 3),
    "3d": (3, 0),
    "5d": (3, 2),
    "cylindrical": (2, 2),
    "planar": (1, 2),
}
"""Closure types by sidecar ``type``: (position equations, rotation equations)."""

LOOP_ALIASES = {"revolute": "5d"}
"""Other sidecar ``type`` spellings."""

MAX_LOOPS = 256
"""At most this many loops in one file (the peer files have 1 to 4): the verdict's
dense linear algebra grows with the cube of the closure rows."""

_MAX_ITERATIONS = 100
_SIDECAR_KEYS = ("closed_loop", "type", "name_mot", "joint_name", "joint_type")
_LOCKED_JOINTS = ("JointModelFreeFlyer", "JointModelPlanar")


class MountingError(GcasingError):
    """No closed configuration was found near the one asked for."""


@dataclass(frozen=True)
class Loop:
    """One loop closure: two frames of the tree that the mechanism joins.

    ``kind`` is one of :data:`LOOP_KINDS` (``"revolute"`` is read as ``"5d"``): its
    equations are ``position_rows`` position equations (metres) then
    ``rows - position_rows`` rotation equations (radians, or sines of angles).
    """

    name: str
    kind: str
    frame_a: str
    frame_b: str

    @property
    def rows(self) -> int:
        return sum(LOOP_KINDS[self.kind])

    @property
    def position_rows(self) -> int:
        return LOOP_KINDS[self.kind][0]


@dataclass
class LoopModel:
    """A closed-loop mechanism: a Pinocchio tree, its loops and its actuated joints.

    ``joints`` lists the movable joints whose velocities are the columns of the closure
    Jacobian (a free-flyer or planar root is held fixed: the loops are internal; so is
    each joint of ``held``, e.g. the joints outside a sub-mechanism);
    ``columns[name]`` is that joint's velocity index range in Pinocchio's ``v``.
    """

    path: str
    model: Any
    loops: tuple[Loop, ...]
    actuated: tuple[str, ...]
    source: str  # "urdf+sidecar" or "mjcf"
    sidecar: str | None = None
    springs: tuple[str, ...] = ()  # MJCF joints with a stiffness: held in a sub-mechanism
    held: tuple[str, ...] = ()  # movable joints held where they are (not in ``joints``)
    data: Any = field(init=False, repr=False)
    frame_ids: dict[str, int] = field(init=False, repr=False)
    joints: tuple[str, ...] = field(init=False)
    columns: dict[str, tuple[int, int]] = field(init=False)
    length_scale: float = field(init=False)

    def __post_init__(self) -> None:
        import pinocchio as pin

        m = self.model
        self.data = m.createData()
        self.frame_ids = {}
        for loop in self.loops:
            for name in (loop.frame_a, loop.frame_b):
                self.frame_ids[name] = int(m.getFrameId(name))
        joints, columns = [], {}
        for jid in range(1, m.njoints):
            joint = m.joints[jid]
            name = str(m.names[jid])
            if joint.nv == 0 or joint.shortname() in _LOCKED_JOINTS or name in self.held:
                continue
            joints.append(name)
            columns[name] = (int(joint.idx_v), int(joint.idx_v + joint.nv))
        self.joints = tuple(joints)
        self.columns = columns
        q = self.neutral()
        pin.forwardKinematics(m, self.data, q)
        origins = np.array([self.data.oMi[j].translation for j in range(1, m.njoints)])
        spread = float(np.max(np.linalg.norm(origins - origins.mean(axis=0), axis=1)))
        self.length_scale = spread if spread > 1e-9 else 1.0

    @property
    def name(self) -> str:
        return str(self.model.name) or Path(self.path).stem

    @property
    def rows(self) -> int:
        return sum(loop.rows for loop in self.loops)

    def dofs(self, names: Sequence[str] | None = None) -> list[int]:
        """Velocity indices of ``names`` (default: every joint of :attr:`joints`)."""
        out: list[int] = []
        for name in self.joints if names is None else names:
            start, stop = self.columns[name]
            out.extend(range(start, stop))
        return out

    def unit(self, name: str) -> str:
        """The unit of joint ``name``'s value: ``m`` for a prismatic joint, ``rad`` for
        the others (revolute and continuous)."""
        shortname = self.model.joints[self.model.getJointId(name)].shortname()
        return "m" if shortname in _TRANSLATIONS else "rad"

    def velocity(self, by_name: Mapping[str, float]) -> FloatArray:
        """A velocity ``v`` (shape ``(model.nv,)``) from joint rates by name (``name`` for
        a one-coordinate joint, ``name[i]`` for coordinate ``i`` of a joint of several)."""
        v = np.zeros(self.model.nv)
        for key, value in by_name.items():
            name, _, index = key.partition("[")
            start, _ = self.columns[name]
            v[start + (int(index.rstrip("]")) if index else 0)] = value
        return v

    def neutral(self) -> FloatArray:
        import pinocchio as pin

        return np.asarray(pin.neutral(self.model), dtype=float)

    def file_configuration(self) -> FloatArray:
        """The file's own configuration: MJCF's ``qpos0`` (the joints' ``ref`` values)
        where Pinocchio keeps one, else the neutral configuration (URDF: all zero)."""
        for entry in self.model.referenceConfigurations:
            if entry.key() == "qpos0":
                return np.asarray(entry.data(), dtype=float).copy()
        return self.neutral()

    def configuration(
        self, values: Mapping[str, float], q: FloatArray | None = None
    ) -> FloatArray:
        """``q`` (default the file's configuration) with one-coordinate joints set to
        ``values`` (radians or metres, as Pinocchio reads the joint)."""
        q = (self.file_configuration() if q is None else q).copy()
        for name, value in values.items():
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nq == 1:
                q[joint.idx_q] = value
            elif joint.nq == 2 and joint.nv == 1:  # continuous: (cos, sin)
                q[joint.idx_q : joint.idx_q + 2] = [np.cos(value), np.sin(value)]
            else:
                raise InvalidValueError(
                    f"joint {name!r} has {joint.nv} velocity coordinates: only one-coordinate "
                    "joints take a value",
                    file=self.path,
                )
        return q

    def joint_values(self, q: FloatArray, names: Sequence[str]) -> dict[str, float]:
        """The value of each one-coordinate joint of ``names`` at ``q``."""
        out = {}
        for name in names:
            joint = self.model.joints[self.model.getJointId(name)]
            if joint.nq == 2 and joint.nv == 1:
                out[name] = float(np.arctan2(q[joint.idx_q + 1], q[joint.idx_q]))
            else:
                out[name] = float(q[joint.idx_q])
        return out

    def _update(self, q: FloatArray) -> None:
        import pinocchio as pin

        pin.computeJointJacobians(self.model, self.data, q)  # WORLD screws, (v; ω) order
        pin.updateFramePlacements(self.model, self.data)

    def residual(self, q: FloatArray) -> FloatArray:
        """The closure residual, shape ``(rows,)``, per loop (frame ``a``'s axes
        ``x_a, y_a, z_a``, ``d = p_b − p_a`` in world coordinates, metres):

        - ``6d``: ``d``, then ``log3(R_aᵀ R_b)`` (radians);
        - ``3d``: ``d``;
        - ``5d`` (a revolute joint about the frames' common z axis): ``d``, then
          ``(x_a·z_b, y_a·z_b)`` (the sines of z_b's tilt from z_a);
        - ``cylindrical`` (z axes on one line): ``(x_a·d, y_a·d)``, then
          ``(x_a·z_b, y_a·z_b)``;
        - ``planar`` (the z axes are the normals of one plane): ``z_a·d``, then
          ``(x_a·z_b, y_a·z_b)``.
        """
        import pinocchio as pin

        self._update(q)
        parts = []
        for loop in self.loops:
            a = self.data.oMf[self.frame_ids[loop.frame_a]]
            b = self.data.oMf[self.frame_ids[loop.frame_b]]
            d = b.translation - a.translation
            R_a = a.rotation
            if loop.kind in ("6d", "3d", "5d"):
                parts.append(d)
            elif loop.kind == "cylindrical":
                parts.append(R_a[:, :2].T @ d)
            else:  # planar
                parts.append(R_a[:, 2:].T @ d)
            if loop.kind == "6d":
                parts.append(pin.log3(R_a.T @ b.rotation))
            elif loop.kind in ("5d", "cylindrical", "planar"):
                parts.append(R_a[:, :2].T @ b.rotation[:, 2])
        return np.concatenate(parts) if parts else np.zeros(0)

    def jacobian(self, q: FloatArray) -> FloatArray:
        """The closure Jacobian ``K = ∂residual/∂v``, shape ``(rows, model.nv)`` (the
        columns of held joints are zero): the exact derivative of :meth:`residual`
        along ``pin.integrate`` (so that a finite difference of it checks it).

        With ``J_a``, ``J_b`` the frames' LOCAL_WORLD_ALIGNED Jacobians (linear rows
        ``v``, the frame origin's velocity, then angular rows ``ω``; Pinocchio's
        order), ``Δv = v_b − v_a``, ``Δω = ω_b − ω_a``, and ``ṫ = ω × t`` for a unit
        vector ``t`` carried by a frame:

        - ``d``: ``Δv``; ``log3(R_aᵀR_b)``: ``Jlog3(R_aᵀR_b) R_bᵀ Δω``;
        - ``t_a·z_b`` (``t`` = x, y): ``(z_b × t_a)·Δω``;
        - ``t_a·d`` (``t`` = x, y, z): ``t_a·Δv + (t_a × d)·ω_a``.
        """
        import pinocchio as pin

        self._update(q)
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        blocks = []
        for loop in self.loops:
            fa, fb = self.frame_ids[loop.frame_a], self.frame_ids[loop.frame_b]
            J_a = pin.getFrameJacobian(self.model, self.data, fa, world)
            J_b = pin.getFrameJacobian(self.model, self.data, fb, world)
            dv, dw = J_b[:3] - J_a[:3], J_b[3:] - J_a[3:]
            R_a, R_b = self.data.oMf[fa].rotation, self.data.oMf[fb].rotation
            d = self.data.oMf[fb].translation - self.data.oMf[fa].translation
            if loop.kind in ("6d", "3d", "5d"):
                blocks.append(dv)
            else:
                axes = R_a[:, :2] if loop.kind == "cylindrical" else R_a[:, 2:]
                blocks.append(axes.T @ dv + np.cross(axes.T, d) @ J_a[3:])
            if loop.kind == "6d":
                blocks.append(pin.Jlog3(R_a.T @ R_b) @ R_b.T @ dw)
            elif loop.kind in ("5d", "cylindrical", "planar"):
                blocks.append(np.cross(R_b[:, 2], R_a[:, :2].T) @ dw)
        K = np.vstack(blocks) if blocks else np.zeros((0, self.model.nv))
        held = [k for k in range(self.model.nv) if k not in set(self.dofs())]
        K[:, held] = 0.0
        return np.asarray(K, dtype=float)

    def transmitted(self, loop: Loop, J: FloatArray) -> FloatArray:
        """The rows of a twist map ``J`` (6 × n, LOCAL_WORLD_ALIGNED, of frame ``a`` of
        ``loop``) that ``loop`` makes the same on both sides at a closed
        configuration: all six for ``6d``, the origin's velocity for ``3d``, and for
        the other kinds the rates of their equations with frame ``b`` held (the
        velocity along the axes of the position equations, ``ω`` about ``x_a``,
        ``y_a``)."""
        if loop.kind == "6d":
            return J
        if loop.kind == "3d":
            return J[:3]
        R_a = self.data.oMf[self.frame_ids[loop.frame_a]].rotation
        tilt = R_a[:, :2].T @ J[3:]
        if loop.kind == "5d":
            return np.vstack([J[:3], tilt])
        axes = R_a[:, :2] if loop.kind == "cylindrical" else R_a[:, 2:]
        return np.vstack([axes.T @ J[:3], tilt])

    def scaled(self, residual: FloatArray) -> FloatArray:
        """``residual`` (or a Jacobian: its rows) with its position rows divided by
        :attr:`length_scale`."""
        out = residual.copy()
        row = 0
        for loop in self.loops:
            out[row : row + loop.position_rows] /= self.length_scale
            row += loop.rows
        return out

    def body_twists(self, q: FloatArray) -> dict[str, FloatArray]:
        """Each joint's child body twist map (world frame, (v; ω)), shape ``(6, nv)``:
        the columns of ``data.J`` of the joints that support it (after :meth:`_update`)."""
        self._update(q)
        out = {}
        for jid in range(1, self.model.njoints):
            support = [s for s in self.model.supports[jid] if s > 0]
            J = np.zeros((6, self.model.nv))
            for s in support:
                joint = self.model.joints[s]
                cols = slice(joint.idx_v, joint.idx_v + joint.nv)
                J[:, cols] = self.data.J[:, cols]
            out[str(self.model.names[jid])] = J
        return out


# --- reading -----------------------------------------------------------------------------


def _suggest(name: str, candidates: Iterable[str]) -> str:
    hint = did_you_mean(name, candidates)
    return f" ({hint})" if hint else ""


def read_loop_model(path: str | Path, loops_file: str | Path | None = None) -> LoopModel:
    """Read a closed-loop mechanism: ``.urdf`` (with ``loops_file`` or the ``robot.yaml``
    / ``<stem>.yaml`` beside it) or ``.xml`` (MJCF); a ``.xacro`` file is refused."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".xacro":
        raise DescriptionError(
            f"a xacro file: expand it first (xacro {path.name} > {path.stem}.urdf) and check "
            "the URDF",
            file=str(path),
        )
    text = inputs.read_text(path, what="robot file")
    if suffix == ".xml":
        if loops_file is not None:
            raise DescriptionError(
                "--loops is for a URDF; an MJCF file holds its loops (<equality>)", file=str(path)
            )
        return _read_mjcf(path, text)
    if suffix != ".urdf":
        raise DescriptionError(
            f"{path.suffix or 'no suffix'}: not a closed-loop file (.urdf or .xml)", file=str(path)
        )
    if loops_file is None:
        for candidate in (path.with_name("robot.yaml"), path.with_suffix(".yaml")):
            if candidate.is_file():
                loops_file = candidate
                break
        else:
            raise DescriptionError(
                f"no loop sidecar: neither {path.with_name('robot.yaml').name} nor "
                f"{path.with_suffix('.yaml').name} is beside it (give --loops FILE)",
                file=str(path),
            )
    return _read_urdf(path, text, Path(loops_file))


def _read_urdf(path: Path, text: str, sidecar: Path) -> LoopModel:
    import pinocchio as pin

    from gcasing.urdf import _check_elements, _ReadError

    try:
        _check_elements(text.encode("utf-8"))
    except _ReadError as exc:
        raise DescriptionError(str(exc), file=str(path)) from None
    _check_numbers(path, ET.fromstring(text), _URDF_NUMBERS)
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise DescriptionError(f"Pinocchio cannot build it ({exc})", file=str(path)) from None
    raw = inputs.load(inputs.read_text(sidecar, what="loop sidecar"), str(sidecar))
    where = str(sidecar)
    if not isinstance(raw, dict):
        raise InvalidValueError(
            f"a loop sidecar is a mapping ({', '.join(_SIDECAR_KEYS)}), got {type(raw).__name__}",
            file=where,
        )
    for key in raw:
        if key not in _SIDECAR_KEYS:
            raise DescriptionError(
                f"unknown key {key!r}{_suggest(str(key), _SIDECAR_KEYS)} "
                f"(keys: {', '.join(_SIDECAR_KEYS)})",
                file=where,
            )
    pairs = raw.get("closed_loop")
    if not isinstance(pairs, list) or not pairs:
        raise InvalidValueError(
            f"a non-empty list of [frame, frame] pairs, got {pairs!r}",
            file=where,
            element="closed_loop",
        )
    if len(pairs) > MAX_LOOPS:
        raise InvalidValueError(
            f"{len(pairs)} loops: at most {MAX_LOOPS}", file=where, element="closed_loop"
        )
    names = ", ".join([*LOOP_KINDS, *LOOP_ALIASES])
    kinds = raw.get("type", ["6d"] * len(pairs))
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise InvalidValueError(
            f"one of {names} per loop ({len(pairs)} loops), got {kinds!r}",
            file=where,
            element="type",
        )
    frames = [str(f.name) for f in model.frames]
    loops = []
    for k, (pair, kind) in enumerate(zip(pairs, kinds, strict=True), start=1):
        element = f"closed_loop[{k}]"
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not all(isinstance(n, str) for n in pair)
        ):
            raise InvalidValueError(
                f"expected [frame, frame], got {pair!r}", file=where, element=element
            )
        kind = LOOP_ALIASES.get(kind, kind) if isinstance(kind, str) else kind
        if kind not in LOOP_KINDS:
            raise InvalidValueError(
                f"expected one of {names}, got {kind!r}", file=where, element=f"type[{k}]"
            )
        for name in pair:
            if not model.existFrame(name):
                raise BrokenReferenceError(
                    f"no frame {name!r} in {path.name}{_suggest(name, frames)}",
                    file=where,
                    element=element,
                )
        loops.append(Loop(f"loop{k}", str(kind), pair[0], pair[1]))
    motors = raw.get("name_mot", [])
    if not isinstance(motors, list) or not all(isinstance(n, str) for n in motors):
        raise InvalidValueError(
            f"a list of joint names, got {motors!r}", file=where, element="name_mot"
        )
    model = _retyped(model, raw, path, where)
    result = LoopModel(str(path), model, tuple(loops), tuple(motors), "urdf+sidecar", where)
    _check_actuated(result, where, "name_mot")
    return result


JOINT_TYPES = ("SPHERICAL", "CARDAN", "FIXED")
"""What a sidecar's ``joint_type`` may make of a joint named in ``joint_name`` (the
convention of Gepetto's example-parallel-robots loader: a URDF has no ball or
universal joint, so a revolute stands in for one)."""


def _retyped(model: Any, raw: Mapping[str, Any], path: Path, where: str) -> Any:
    """The model with the sidecar's ``joint_name`` joints turned into ``joint_type``:
    ``SPHERICAL`` a ball at the joint's placement; ``CARDAN`` two revolutes, about the
    joint frame's x then y (named ``NAME_X``, ``NAME_Y``; the child body and frames
    follow ``NAME_Y``); ``FIXED`` locked at its neutral value. Every frame keeps its
    name and placement."""
    import pinocchio as pin

    names = raw.get("joint_name", [])
    types = raw.get("joint_type", [])
    for key, value in (("joint_name", names), ("joint_type", types)):
        if not isinstance(value, list) or not all(isinstance(n, str) for n in value):
            raise InvalidValueError(f"a list of names, got {value!r}", file=where, element=key)
    if len(names) != len(types):
        raise InvalidValueError(
            f"one type per joint of joint_name ({len(names)} joints), got {len(types)}",
            file=where,
            element="joint_type",
        )
    if not names:
        return model
    joints = [str(n) for n in model.names]
    retype: dict[str, str] = {}
    for k, (name, kind) in enumerate(zip(names, types, strict=True), start=1):
        if name not in joints[1:]:
            raise BrokenReferenceError(
                f"no joint {name!r} in {path.name}{_suggest(name, joints[1:])}",
                file=where,
                element=f"joint_name[{k}]",
            )
        if kind.upper() not in JOINT_TYPES:
            raise InvalidValueError(
                f"expected one of {', '.join(JOINT_TYPES)}, got {kind!r}",
                file=where,
                element=f"joint_type[{k}]",
            )
        if name in retype:
            raise InvalidValueError(
                f"joint {name!r} is named twice", file=where, element=f"joint_name[{k}]"
            )
        retype[name] = kind.upper()
        if name in raw.get("name_mot", []):
            raise InvalidValueError(
                f"joint {name!r} is actuated (name_mot): it cannot be made {retype[name]}",
                file=where,
                element=f"joint_type[{k}]",
            )
    new = pin.Model()
    new.name = model.name
    ends: dict[int, int] = {0: 0}  # old joint id -> the new joint its body hangs on
    fixed: list[str] = []
    for j in range(1, model.njoints):
        name, parent = joints[j], ends[int(model.parents[j])]
        placement, joint = model.jointPlacements[j], model.joints[j]
        kind = retype.get(name)
        if kind == "SPHERICAL":
            joint = pin.JointModelSpherical()
        elif kind == "CARDAN":
            parent = new.addJoint(parent, pin.JointModelRX(), placement, f"{name}_X")
            joint, placement, name = pin.JointModelRY(), pin.SE3.Identity(), f"{name}_Y"
        elif kind == "FIXED":
            fixed.append(name)
        ends[j] = new.addJoint(parent, joint, placement, name)
        new.appendBodyToJoint(ends[j], model.inertias[j], pin.SE3.Identity())
    for frame in list(model.frames)[1:]:  # the universe frame is already there
        parent_frame = str(model.frames[int(frame.parentFrame)].name)
        new.addFrame(
            pin.Frame(
                str(frame.name),
                ends[int(frame.parentJoint)],
                int(new.getFrameId(parent_frame)) if new.existFrame(parent_frame) else 0,
                frame.placement,
                frame.type,
                frame.inertia,
            ),
            False,
        )
    if fixed:
        ids = [int(new.getJointId(n)) for n in fixed]
        new = pin.buildReducedModel(new, ids, pin.neutral(new))
    return new


# Numeric attributes Pinocchio reads that gcasing.urdf's checks (joints only) leave out:
# (element tag, attributes). Each word must be a finite decimal number.
_URDF_NUMBERS: dict[str, tuple[str, ...]] = {
    "origin": ("xyz", "rpy"),
    "axis": ("xyz",),
    "mass": ("value",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "limit": ("effort", "velocity"),
    "dynamics": ("damping", "friction"),
    "mimic": ("multiplier", "offset"),
}
_MJCF_NUMBERS: dict[str, tuple[str, ...]] = {
    tag: ("pos", "quat", "axisangle", "euler", "xyaxes", "zaxis", "mass", "diaginertia")
    for tag in ("body", "inertial", "site", "geom", "frame")
} | {
    "joint": ("pos", "axis", "range", "ref", "springref"),
    "connect": ("anchor",),
    "weld": ("relpose", "anchor", "torquescale"),
}


def _check_numbers(path: Path, root: ET.Element, spec: Mapping[str, tuple[str, ...]]) -> None:
    """Every numeric attribute of ``spec`` under ``root`` is made of finite decimal
    numbers of magnitude at most :data:`gcasing.inputs.MAX_MAGNITUDE` (Pinocchio would
    read ``nan`` or ``1e308`` and carry it into every placement)."""
    for element in root.iter():
        for attribute in spec.get(str(element.tag), ()):
            text = element.get(attribute)
            if text is None:
                continue
            owner = element.get("name")
            what = f"<{element.tag}{f' name={owner!r}' if owner else ''} {attribute}>"
            for word in text.split():
                try:
                    inputs.number(word, what)
                except ValueError as exc:
                    raise DescriptionError(
                        f"has an unusable number: {exc}", file=str(path)
                    ) from None


def _check_actuated(result: LoopModel, where: str, element: str) -> None:
    seen: set[str] = set()
    for name in result.actuated:
        if name not in result.columns:
            file_name = Path(result.path).name
            problem = (
                f"joint {name!r} of {file_name} is not a movable joint"
                if name in [str(n) for n in result.model.names]
                else f"no joint {name!r} in {file_name}{_suggest(name, result.joints)}"
            )
            raise BrokenReferenceError(
                problem,
                file=where,
                element=element,
            )
        if name in seen:
            raise InvalidValueError(f"joint {name!r} is given twice", file=where, element=element)
        seen.add(name)


_MJCF_ACTUATORS = ("motor", "position", "velocity", "general", "intvelocity", "damper", "cylinder")


def _read_mjcf(path: Path, text: str) -> LoopModel:
    import pinocchio as pin

    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"is not valid XML ({exc})", file=str(path)) from None
    if root.tag != "mujoco":
        raise DescriptionError(
            f"is not MJCF: its root element is <{root.tag}>, not <mujoco>", file=str(path)
        )
    if root.find(".//include") is not None:
        raise DescriptionError(
            "<include> is not read: merge the included files first", file=str(path)
        )
    _check_numbers(path, root, _MJCF_NUMBERS)
    equality = root.findall("equality/*")
    if len(equality) > MAX_LOOPS:
        raise DescriptionError(
            f"<equality> holds {len(equality)} constraints: at most {MAX_LOOPS} loops",
            file=str(path),
        )
    try:
        model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(path))
    except (RuntimeError, ValueError) as exc:
        raise DescriptionError(f"Pinocchio cannot build it ({exc})", file=str(path)) from None
    loops: list[Loop] = []
    for kind, constraints in (("3d", points), ("6d", frames)):
        for c in constraints:
            k = len(loops) + 1
            ends = []
            for side, jid, placement in (
                ("a", c.joint1_id, c.joint1_placement),
                ("b", c.joint2_id, c.joint2_placement),
            ):
                # One frame per constraint end, on the joint the constraint names.
                frame_name = f"loop{k}_{side}"
                model.addFrame(
                    pin.Frame(
                        frame_name,
                        int(jid),
                        pin.SE3(placement),
                        pin.FrameType.OP_FRAME,
                    )
                )
                ends.append(frame_name)
            loops.append(Loop(str(c.name) or f"loop{k}", kind, ends[0], ends[1]))
    if not loops:
        raise DescriptionError("no <equality> connect or weld constraint: no loop", file=str(path))
    motors = []
    actuator = root.find("actuator")
    if actuator is not None:
        for element in actuator:
            if element.tag in _MJCF_ACTUATORS and element.get("joint"):
                motors.append(str(element.get("joint")))
    springs = tuple(
        str(j.get("name"))
        for j in root.iter("joint")
        if j.get("name") and float(j.get("stiffness", "0")) > 0
    )
    result = LoopModel(str(path), model, tuple(loops), tuple(motors), "mjcf", springs=springs)
    _check_actuated(result, str(path), "<actuator>")
    return result


def sub_model(
    lm: LoopModel, joints: Sequence[str], loops: Sequence[Loop], actuated: Sequence[str]
) -> LoopModel:
    """The mechanism of ``joints`` and ``loops`` alone, actuated by ``actuated`` (each one
    of ``joints``): the same tree, every other joint held (:attr:`LoopModel.held`: no
    column of the closure Jacobian, so mounting and the verdicts keep its value)."""
    held = tuple(j for j in lm.joints if j not in joints)
    result = LoopModel(
        lm.path,
        lm.model,
        tuple(loops),
        tuple(actuated),
        lm.source,
        lm.sidecar,
        lm.springs,
        (*lm.held, *held),
    )
    _check_actuated(result, lm.path, "--actuated")
    return result


# --- mounting ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Mounting:
    """A closed configuration and how it was found.

    ``initial_gap`` and ``residual`` are the closure residual's largest position error
    (metres) and largest rotation error (radians) at the start and at ``q``;
    ``distance`` is how far ``q`` is from the start (:func:`distance`), ``pulls`` the
    number of pull-back steps taken toward the start within the closed set, and
    ``stationarity`` the norm of the distance's gradient along the closed set at ``q``
    (zero at a nearest point; NaN when no pull-back was asked). ``tolerance`` is the
    largest position error (metres) and rotation error (radians) that counted as
    closed, from ``tolerance_source`` (:data:`gcasing.precision.SOURCES`: the file's
    printed precision, ``--closure-tolerance``, or the default :data:`CLOSURE_TOL`);
    ``relative_residual`` the norm of the scaled residual at ``q``
    (:meth:`LoopModel.scaled`), from which the verdict's rank tolerance follows
    (:func:`gcasing.precision.rank_tolerance`).
    """

    q: FloatArray
    initial_gap: tuple[float, float]
    residual: tuple[float, float]
    iterations: int
    fixed: dict[str, float]
    distance: float = math.nan
    pulls: int = 0
    stationarity: float = math.nan
    tolerance: tuple[float, float] = (math.nan, math.nan)
    tolerance_source: str = "default"
    relative_residual: float = 0.0


def _gaps(lm: LoopModel, residual: FloatArray) -> tuple[float, float]:
    position, rotation = 0.0, 0.0
    row = 0
    for loop in lm.loops:
        split = row + loop.position_rows
        position = max(position, float(np.linalg.norm(residual[row:split])))
        rotation = max(rotation, float(np.linalg.norm(residual[split : row + loop.rows])))
        row += loop.rows
    return position, rotation


_TRANSLATIONS = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


def _weights(lm: LoopModel) -> FloatArray:
    """Per velocity coordinate, the unit of :func:`distance`: 1 for a rotation (radian),
    ``1 / length_scale`` for a prismatic joint's translation."""
    w = np.ones(lm.model.nv)
    for name, (start, stop) in lm.columns.items():
        if lm.model.joints[lm.model.getJointId(name)].shortname() in _TRANSLATIONS:
            w[start:stop] = 1.0 / lm.length_scale
    return w


def distance(lm: LoopModel, q0: FloatArray, q: FloatArray) -> float:
    """``‖W (q ⊖ q0)‖``: the norm of ``pin.difference(q0, q)`` (the velocity that takes
    ``q0`` to ``q`` in unit time) with translations divided by the length scale
    (:func:`_weights`) — radians for revolute joints, scaled lengths for prismatic ones."""
    import pinocchio as pin

    return float(np.linalg.norm(_weights(lm) * pin.difference(lm.model, q0, q)))


_STEP_BOUND = 0.5  # radians (or scaled lengths): the largest Gauss–Newton step
_STALLED = 0.5  # a step that keeps more than this fraction of ‖r‖ is slow progress
_STATIONARY = 1e-6  # a step that removes less than this fraction of ‖r‖ is none


def _within(gaps: tuple[float, float], limits: tuple[float, float] | None) -> bool:
    return limits is not None and gaps[0] <= limits[0] and gaps[1] <= limits[1]


def _search(
    lm: LoopModel, q: FloatArray, free: list[int], step: FloatArray, norm: float
) -> tuple[FloatArray, FloatArray, float]:
    """The backtracking line search along ``step`` (at most :data:`_STEP_BOUND`): the
    first of the steps ``α step`` (α = 1, 1/2, ... down to 1e-4) that lowers the scaled
    residual below ``norm``, else the last tried: ``(q, r, ‖r‖)``."""
    import pinocchio as pin

    largest = float(np.max(np.abs(step))) if step.size else 0.0
    if largest > _STEP_BOUND:  # keep Newton in its basin
        step = step * (_STEP_BOUND / largest)
    alpha = 1.0
    while True:
        v = np.zeros(lm.model.nv)
        v[free] = alpha * step
        trial = np.asarray(pin.integrate(lm.model, q, v), dtype=float)
        r_trial = lm.scaled(lm.residual(trial))
        n_trial = float(np.linalg.norm(r_trial))
        if n_trial < norm or alpha < 1e-4:
            return trial, r_trial, n_trial
        alpha /= 2


def _pinv_step(c: FloatArray, sigma: FloatArray, vt: FloatArray, cut: float) -> FloatArray:
    """``V Σ⁺ c`` over the singular values above ``cut`` (``c = Uᵀ(−r)``)."""
    keep = sigma > cut
    return np.asarray(vt[keep].T @ (c[keep] / sigma[keep]), dtype=float)


def _close(
    lm: LoopModel,
    q: FloatArray,
    free: list[int],
    tol: float,
    max_iterations: int,
    limits: tuple[float, float] | None = None,
) -> tuple[FloatArray, float, int]:
    """Gauss–Newton on the scaled residual from ``q`` (free velocity coordinates
    ``free``) to ``‖r‖ ≤ tol`` or a stationary residual: ``(q, ‖r‖, steps)``.

    Minimum-norm steps ``δv = −K⁺ r`` (singular values below 1e-12 of the largest
    dropped), at most :data:`_STEP_BOUND`, with a backtracking line search
    (:func:`_search`). A file rounded to its printed digits has directions along which
    ``K`` is of the rounding's order (the mechanism's motions, which a redundant closure
    holds only to the rounding): the Gauss–Newton step along them is huge and useless.
    So, given ``limits`` (metres, radians: the file's precision,
    :class:`gcasing.precision.ClosureTolerance`), a step that does not halve the
    residual is tried again without the singular values at most ``limits`` relative to
    the length scale, and the better of the two is taken; once the residual is within
    ``limits``, only that truncated step is taken, also without the singular values at
    most ``‖r‖ / _STEP_BOUND`` (a direction along which a step of the bound changes the
    residual by less than the residual itself cannot close it near here): Gauss–Newton
    then converges to the least-squares point across the closure instead of wandering
    along it. Stops when a step removes less than :data:`_STATIONARY` of ``‖r‖``.
    """
    r = lm.scaled(lm.residual(q))
    norm = float(np.linalg.norm(r))
    iterations = 0
    precision = 0.0 if limits is None else limits[0] / lm.length_scale
    while norm > tol and iterations < max_iterations:
        iterations += 1
        K = lm.scaled(lm.jacobian(q))[:, free]
        if K.size == 0:
            break
        u, sigma, vt = np.linalg.svd(K, full_matrices=False)
        top = float(sigma[0]) if sigma.size else 0.0
        c = u.T @ -r
        exact = 1e-12 * top
        cut = max(exact, precision * top)
        if precision > 0 and _within(_gaps(lm, lm.residual(q)), limits):
            # Closed to the file's precision: no chase along the closure.
            step = _pinv_step(c, sigma, vt, max(cut, norm / _STEP_BOUND))
            trial, r_trial, n_trial = _search(lm, q, free, step, norm)
        else:
            trial, r_trial, n_trial = _search(lm, q, free, _pinv_step(c, sigma, vt, exact), norm)
            if n_trial > _STALLED * norm and cut > exact:
                other = _search(lm, q, free, _pinv_step(c, sigma, vt, cut), norm)
                if other[2] < n_trial:
                    trial, r_trial, n_trial = other
        if n_trial >= norm:
            break  # a local minimum of ‖r‖
        stationary = n_trial > (1 - _STATIONARY) * norm
        q, r, norm = trial, r_trial, n_trial
        if stationary:
            break
    return q, norm, iterations


_MAX_PULLS = 50
_NULL_RCOND = 1e-9  # relative singular value below which a direction of K is free


def _pull_back(
    lm: LoopModel,
    q: FloatArray,
    q0: FloatArray,
    free: list[int],
    tol: float,
    limits: tuple[float, float] | None = None,
) -> tuple[FloatArray, int, float]:
    """From the closed ``q``, steps that shorten :func:`distance` to ``q0`` along the
    closed set: the Gauss–Newton step of ``½‖W (q ⊖ q0)‖²`` restricted to the
    closure's tangent space ``null(K)`` (``pin.dDifference`` is the exact derivative
    of ``q ⊖ q0``), then closed again (:func:`_close`), halved until the distance
    falls. Stops when the gradient along ``null(K)`` is at roundoff or no step
    shortens the distance. Returns ``(q, steps, gradient norm along null(K))``.

    ``null(K)`` counts singular values up to the rank tolerance of the residual at ``q``
    (:func:`gcasing.precision.rank_tolerance` of :data:`_NULL_RCOND`); a step is closed
    when its residual is within ``limits`` (metres, radians; default ``tol`` on the
    scaled residual)."""
    import pinocchio as pin

    from gcasing.precision import rank_tolerance

    w = _weights(lm)[free]
    steps, gradient = 0, math.nan
    here = distance(lm, q0, q)
    for _ in range(_MAX_PULLS):
        r = lm.scaled(lm.residual(q))
        rcond = rank_tolerance(_NULL_RCOND, float(np.linalg.norm(r)))
        K = lm.scaled(lm.jacobian(q))[:, free]
        _, sigma, vt = np.linalg.svd(K) if K.size else (None, np.zeros(0), np.eye(len(free)))
        rank = int(np.sum(sigma > rcond * sigma[0])) if sigma.size and sigma[0] > 0 else 0
        N = vt[rank:].T  # free velocity coordinates
        if N.shape[1] == 0:
            return q, steps, 0.0
        e = w * np.asarray(pin.difference(lm.model, q0, q), dtype=float)[free]
        D = w[:, None] * np.asarray(pin.dDifference(lm.model, q0, q, pin.ARG1))[np.ix_(free, free)]
        A = D @ N
        g = A.T @ e
        gradient = float(np.linalg.norm(g))
        if gradient <= 1e-12 * max(1.0, here):
            break
        y = np.linalg.lstsq(A, -e, rcond=1e-12)[0]
        alpha, moved = 1.0, False
        while alpha >= 1.0 / 64:
            v = np.zeros(lm.model.nv)
            v[free] = alpha * (N @ y)
            trial, norm, _ = _close(
                lm, np.asarray(pin.integrate(lm.model, q, v), dtype=float), free, tol, 20, limits
            )
            closed = (
                norm <= tol if limits is None else _within(_gaps(lm, lm.residual(trial)), limits)
            )
            there = distance(lm, q0, trial)
            if closed and there < here:
                q, here, moved = trial, there, True
                break
            alpha /= 2
        if not moved:
            break
        steps += 1
    return q, steps, gradient


def mount(
    lm: LoopModel,
    q0: FloatArray,
    fixed: Mapping[str, float] | None = None,
    *,
    tol: float = CLOSURE_TOL,
    max_iterations: int = _MAX_ITERATIONS,
    nearest: bool = True,
    closure: ClosureTolerance | None = None,
) -> Mounting:
    """The closed configuration nearest ``q0`` (joints of ``fixed`` held at their values).

    First minimum-norm Gauss–Newton steps ``δv = −K⁺ r`` on the scaled residual (the
    Moore–Penrose step moves ``q`` as little as the linearised closure allows: to first
    order, the nearest), with a backtracking line search on ``‖r‖``, steps through
    ``pin.integrate``, to ``‖r‖ ≤ tol`` or, for a file closed only to its printed
    precision, the least-squares point across the closure (:func:`_close`); then
    (``nearest``) :func:`_pull_back` toward ``q0`` within the closed set, to a
    configuration where the :func:`distance` to ``q0`` is stationary along the closure's
    tangent space (a local minimum: a step along it and a new closure does not shorten
    the distance).

    ``closure`` (:class:`gcasing.precision.ClosureTolerance`; default: ``tol`` length
    scales and radians, an exact closure) says which residual counts as closed, by
    :meth:`~gcasing.precision.ClosureTolerance.limits` at the configuration reached.
    Raises :class:`MountingError` when the residual is above it, naming both.
    """
    from gcasing.precision import ClosureTolerance

    closure = closure or ClosureTolerance()
    fixed = dict(fixed or {})
    start = lm.configuration(fixed, q0)
    held = set(fixed)
    free = lm.dofs([j for j in lm.joints if j not in held])
    initial = _gaps(lm, lm.residual(start))
    limits = closure.limits(lm, start)
    q, norm, iterations = _close(lm, start, free, tol, max_iterations, limits)
    final = _gaps(lm, lm.residual(q))
    limits = closure.limits(lm, q)
    if norm > tol and not _within(final, limits):
        what = f" with {', '.join(f'{k}={v:.6g}' for k, v in fixed.items())} held" if fixed else ""
        raise MountingError(
            f"{lm.path}: no closed configuration found{what}: residual "
            f"{final[0]:.3g} m, {final[1]:.3g} rad after {iterations} steps from a gap of "
            f"{initial[0]:.3g} m, {initial[1]:.3g} rad (tolerance {closure.describe(limits)})"
        )
    pulls, gradient = 0, math.nan
    if nearest:
        q, pulls, gradient = _pull_back(lm, q, start, free, tol, limits)
    r = lm.scaled(lm.residual(q))
    return Mounting(
        q,
        initial,
        _gaps(lm, lm.residual(q)),
        iterations,
        fixed,
        distance(lm, start, q),
        pulls,
        gradient,
        limits,
        closure.source,
        float(np.linalg.norm(r)),
    )
