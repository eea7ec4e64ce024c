"""Closed-loop mechanisms as the ecosystem writes them: reading, loop kinematics, mounting.

Input forms, read unchanged:

- a URDF tree with a loop sidecar beside it (``robot.yaml``, ``<stem>.yaml`` or the one
  YAML file with a ``closed_loop`` key: :func:`find_sidecar`; Gepetto's
  example-parallel-robots / toolbox-parallel-robots, arXiv 2504.04767): ``closed_loop``
  (pairs of frame names), ``type`` (``3d``: the two frames' origins coincide; ``6d``:
  the two frames coincide, in any case; gcasing's additions ``5d``/``revolute``,
  ``cylindrical``, ``planar`` about the frames' z axes: :data:`LOOP_KINDS`),
  ``name_mot`` (the actuated joints), optional ``joint_name``/``joint_type`` (a
  revolute standing in for a ball, a universal joint or a rigid link:
  :data:`JOINT_TYPES`);
- a URDF tree without a sidecar whose frames follow onshape-to-robot's
  ``closing_NAME_1`` / ``closing_NAME_2`` convention (:func:`closing_loops`; actuated
  joints: its ``<transmission>`` joints, else none declared);
- an MJCF file, compiled by MuJoCo and rebuilt as a Pinocchio model
  (:mod:`gcasing.model.mjcf`): ``connect`` and ``weld`` equalities are loops, ``joint`` and
  ``tendon`` equalities couplings (:class:`Coupling`), actuators as MuJoCo counts them
  (:class:`Actuator`: a joint, or a fixed tendon's combination of joints).

Both become one :class:`LoopModel`: a Pinocchio model, its loops as pairs of frames,
its couplings, the actuators. Its :meth:`LoopModel.residual` and :meth:`LoopModel.jacobian`
are the one implementation of the closure equations; :func:`mount` solves them for
the closed configuration nearest a given one.

(Over 600 lines: the closed-loop model, its two URDF readers (sidecar and closing
frames) and the mounting: three layers (model/, io/, kinematics/ in the style guide's
terms) kept in one module until issue #25's restructuring splits the flat package; each
part is delimited by a ``# --- …`` banner.)
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import sys
import tempfile
import weakref
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import (
    BrokenReferenceError,
    DescriptionError,
    GcasingError,
    InvalidValueError,
    did_you_mean,
)
from gcasing.io import inputs
from gcasing.io.inputs import LOOP_SUFFIXES

if TYPE_CHECKING:
    from gcasing.model.precision import ClosureTolerance, FilePrecision

__all__ = [
    "CLOSURE_TOL",
    "LOOP_ALIASES",
    "LOOP_KINDS",
    "LOOP_SUFFIXES",
    "MAX_LINKS",
    "MAX_LOOPS",
    "MAX_VELOCITIES",
    "Actuator",
    "Coupling",
    "Loop",
    "LoopModel",
    "Mounting",
    "MountingError",
    "check_loop_ends",
    "check_urdf_tree",
    "closing_loops",
    "distance",
    "find_sidecar",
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


_DATAS: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def _data_of(model: Any) -> Any:
    """The one Pinocchio ``Data`` of ``model``, shared by every :class:`LoopModel` of it
    (a sub-mechanism's too): Pinocchio 4.1's ``Data`` holds ``nv × nv × nv`` tensors
    (0.5 GB at ``nv = 200``). Every computation sets it from its own ``q`` first
    (:meth:`LoopModel._update`), so what it holds depends on ``q`` alone."""
    data = _DATAS.get(model)
    if data is None:
        data = _DATAS[model] = model.createData()
    return data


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


@dataclass(frozen=True)
class Coupling:
    """A scalar equality between joint values (MuJoCo's ``<equality><joint>`` and
    ``<equality><tendon>`` between fixed tendons).

    With ``x = Σ c·q`` over ``first`` and ``y = Σ c·q`` over ``second`` (a joint
    equality: one joint, coefficient 1; a fixed tendon: its joints and coefficients; q
    the Pinocchio value, which is MuJoCo's ``qpos``), the equation is MuJoCo's

    .. math:: (x - x_0) - \\sum_{k=0}^{4} c_k (y - y_0)^k = 0

    with ``x_0``, ``y_0`` (``refs``) the values at MuJoCo's ``qpos0`` and ``c``
    (``polycoef``) the constraint's ``eq_data[0:5]``; without ``second`` it is
    ``x - x_0 - c_0 = 0`` (MuJoCo's ``engine_core_constraint.c``, ``mjEQ_JOINT`` /
    ``mjEQ_TENDON``). Its residual row is in the joints' units (radians or metres).
    """

    name: str
    kind: str  # "joint", "tendon" (MJCF) or "mimic" (URDF)
    first: tuple[tuple[str, float], ...]
    second: tuple[tuple[str, float], ...]
    refs: tuple[float, float]
    polycoef: tuple[float, ...]


class TendonPath(Protocol):
    """The straight segments of a spatial tendon at a configuration (MJCF: a
    ``gcasing.model.mjcf.SpatialPath``): per segment ``(joint0, point0, joint1, point1,
    weight)``, each end a point fixed in a Pinocchio joint's frame at ``q`` (a site, or
    where the tendon leaves a wrapping geom), ``weight`` one over the divisor of the
    branch it is on (1 before any pulley)."""

    def segments(self, q: FloatArray) -> list[tuple[int, FloatArray, int, FloatArray, float]]:
        """The segments at ``q`` (Pinocchio's configuration)."""
        ...


@dataclass(frozen=True)
class Actuator:
    """An actuator as a linear form on the joint rates: ``rate = Σ c·q̇`` over
    ``joints`` (a joint actuator: one joint, coefficient 1; a fixed-tendon actuator: the
    tendon's joints and coefficients; a spatial-tendon actuator: ``path``, its rate
    depending on the configuration (:meth:`LoopModel.actuator_rows`), ``joints`` its
    coefficients at the file's configuration, for display)."""

    name: str
    joints: tuple[tuple[str, float], ...]
    transmission: str = "joint"  # "joint", "tendon" (fixed) or "spatial"
    path: TendonPath | None = field(default=None, compare=False, repr=False)


@dataclass
class LoopModel:
    """A closed-loop mechanism: a Pinocchio tree, its loops and its actuated joints.

    ``joints`` lists the movable joints whose velocities are the columns of the closure
    Jacobian (a free-flyer or planar root is held fixed: the loops are internal; so is
    each joint of ``held``, e.g. the joints outside a sub-mechanism);
    ``columns[name]`` is that joint's velocity index range in Pinocchio's ``v``.

    ``couplings`` are scalar equations between joint values (their rows follow the
    loops' in :meth:`residual` and :meth:`jacobian`); ``actuators`` the actuators as
    linear forms on the joint rates (empty: one per joint of ``actuated``, which is
    then the whole list; an MJCF file gives them as MuJoCo counts them, ``actuated``
    then naming the joints that a joint actuator drives); ``keyframes`` named
    configurations (Pinocchio ``q``); ``notes`` what the reader left out or found
    (inactive constraints, transmissions not counted), one line each;
    ``contact_actuators`` the names of actuators that act through contacts only (MuJoCo's
    adhesion actuators, a body transmission): MuJoCo counts them in ``nu``, but they drive
    no joint rate, so they are reported apart and are not in ``actuators`` or the verdict;
    ``precision`` the
    printed precision of the file's placement numbers
    (:func:`gcasing.model.precision.precision_of` of the XML the reader parsed; None for a
    model built in memory); ``ranges`` the
    joint ranges ``(lower, upper)`` of one-coordinate joints, from the Pinocchio
    model's position limits where they are finite and ``lower < upper``.
    """

    path: str
    model: Any
    loops: tuple[Loop, ...]
    actuated: tuple[str, ...]
    source: str  # "urdf+sidecar", "urdf+closing" (closing_* frames) or "mjcf"
    sidecar: str | None = None
    springs: tuple[str, ...] = ()  # MJCF joints with a stiffness: held in a sub-mechanism
    held: tuple[str, ...] = ()  # movable joints held where they are (not in ``joints``)
    warnings: tuple[str, ...] = ()  # one line each, for the reader (e.g. a sidecar typo)
    couplings: tuple[Coupling, ...] = ()
    actuators: tuple[Actuator, ...] = ()
    keyframes: dict[str, FloatArray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    precision: FilePrecision | None = None  # the file's printed precision, as read
    contact_actuators: tuple[str, ...] = ()  # MJCF adhesion actuators: act through contacts
    data: Any = field(init=False, repr=False)
    frame_ids: dict[str, int] = field(init=False, repr=False)
    joints: tuple[str, ...] = field(init=False)
    columns: dict[str, tuple[int, int]] = field(init=False)
    length_scale: float = field(init=False)
    _held_columns: list[int] = field(init=False, repr=False)
    ranges: dict[str, tuple[float, float]] = field(init=False)
    _scalar: dict[str, tuple[int, int]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        import pinocchio as pin

        m = self.model
        self.data = _data_of(m)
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
        free = set(self.dofs())
        self._held_columns = [k for k in range(m.nv) if k not in free]
        self._scalar, self.ranges = {}, {}
        for jid in range(1, m.njoints):
            joint = m.joints[jid]
            if joint.nq == 1 and joint.nv == 1:
                name = str(m.names[jid])
                self._scalar[name] = (int(joint.idx_q), int(joint.idx_v))
                low = float(m.lowerPositionLimit[joint.idx_q])
                high = float(m.upperPositionLimit[joint.idx_q])
                if low < high and max(abs(low), abs(high)) < 1e300:
                    self.ranges[name] = (low, high)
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
        return sum(loop.rows for loop in self.loops) + len(self.couplings)

    @property
    def actuator_forms(self) -> tuple[Actuator, ...]:
        """The actuators (:attr:`actuators`, else one joint actuator per joint of
        :attr:`actuated`)."""
        return self.actuators or tuple(Actuator(j, ((j, 1.0),)) for j in self.actuated)

    @property
    def actuator_names(self) -> tuple[str, ...]:
        """The actuators' names (a URDF's: its actuated joints)."""
        return tuple(a.name for a in self.actuator_forms)

    def actuated_joints(self) -> tuple[str, ...]:
        """Every joint an actuator drives (a joint actuator's, a tendon's joints)."""
        forms = self.actuator_forms
        return tuple(dict.fromkeys(j for a in forms for j, c in a.joints if c != 0))

    def coupled(self, joints: Iterable[str]) -> set[str]:
        """``joints`` with every joint a coupling ties to them, transitively (a coupling
        between two joints, or between tendons: all their joints)."""
        out = set(joints)
        grown = True
        while grown:
            grown = False
            for c in self.couplings:
                names = {j for j, _ in (*c.first, *c.second)}
                if names & out and not names <= out:
                    out |= names
                    grown = True
        return out

    def driven_joints(self) -> set[str]:
        """The joints the actuators move: :meth:`actuated_joints` and every joint a
        coupling ties to one (:meth:`coupled`: ToddlerBot's ``neck_yaw_driven``, a
        ``<joint>`` equality's follower of the motor ``neck_yaw_drive``)."""
        return self.coupled(self.actuated_joints())

    def actuator_rows(self, q: FloatArray | None = None) -> FloatArray:
        """The actuators as rows on Pinocchio's ``v`` at the configuration ``q``, shape
        ``(actuators, model.nv)``: actuator ``k``'s rate is ``rows[k] @ v`` (a joint
        actuator: a unit row; a fixed tendon: its coefficients, whatever ``q``).

        A spatial tendon (:attr:`Actuator.path`) is the sum of its straight segments'
        lengths ``Σ w |p₁ − p₀|`` (an arc on a wrapping geom moves with the geom: by
        the envelope theorem, the tangent points being where the length is least, it
        adds nothing to the rate), so its row is ``Σ w u·(J₁ − J₀)`` with ``u`` the
        segment's unit vector and ``J`` each end's point Jacobian (world frame,
        ``J_lin − [p]ₓ J_ang`` of its joint's ``data.J``), computed as
        ``u·J = u·J_lin − (u × p)·J_ang`` (the triple product; :meth:`_segment_rows`).
        MuJoCo's ``mj_tendon``
        computes ``ten_J`` the same way ("Computation: tendons"); ``q`` is required
        then (default: the file's configuration)."""
        forms = self.actuator_forms
        out = np.zeros((len(forms), self.model.nv))
        spatial = []  # (actuator, joint₀, point₀, joint₁, point₁, weight) per segment
        for k, actuator in enumerate(forms):
            if actuator.path is None:
                for name, coefficient in actuator.joints:
                    out[k, self._scalar[name][1]] += coefficient
                continue
            q = self.file_configuration() if q is None else q
            spatial += [(k, *segment) for segment in actuator.path.segments(q)]
        if spatial:
            assert q is not None  # set above for a spatial tendon
            self._update(q)
            out += self._segment_rows(len(forms), spatial)
        return out

    def _segment_rows(
        self, count: int, segments: list[tuple[int, int, FloatArray, int, FloatArray, float]]
    ) -> FloatArray:
        """:meth:`actuator_rows`' spatial-tendon part, every segment at once (after
        :meth:`_update`): row ``k`` gathers ``w (c_b·J_b − c_a·J_a)``, ``c = (u, −u × p)``
        the 6-vector that takes a joint's WORLD ``(v; ω)`` Jacobian to the point rate
        along ``u``, summed per (actuator, joint) before one product with the Jacobians."""
        import pinocchio as pin

        k, j0, p0, j1, p1, weight = (np.array(column) for column in zip(*segments, strict=True))
        used = np.unique(np.concatenate([j0, j1]))
        slot = np.searchsorted(used, np.concatenate([j0, j1]))
        placements = [self.data.oMi[int(j)] for j in used]
        R = np.array([m.rotation for m in placements])
        t = np.array([m.translation for m in placements])
        ends = np.einsum("sij,sj->si", R[slot], np.concatenate([p0, p1])) + t[slot]
        a, b = ends[: len(k)], ends[len(k) :]
        length = np.linalg.norm(b - a, axis=1)
        moving = length > 0
        u = np.zeros_like(a)
        u[moving] = (b - a)[moving] / length[moving, None]
        coefficient = np.zeros((count, len(used), 6))
        for sign, point, part in ((1.0, b, slot[len(k) :]), (-1.0, a, slot[: len(k)])):
            c = np.hstack([u, -np.cross(u, point)]) * (sign * weight)[:, None]
            np.add.at(coefficient, (k, part), c)
        J = np.array(
            [
                pin.getJointJacobian(self.model, self.data, int(j), pin.ReferenceFrame.WORLD)
                for j in used
            ]
        )
        rows: FloatArray = np.einsum("kjc,jcn->kn", coefficient, J)
        return rows

    def out_of_range(
        self, q: FloatArray, tol: float = 1e-9
    ) -> dict[str, tuple[float, float, float]]:
        """The joints of :attr:`joints` whose value at ``q`` is outside their range
        (:attr:`ranges`, widened by ``tol``): ``name: (value, lower, upper)``."""
        out = {}
        for name, (low, high) in self.ranges.items():
            if name in self.columns:
                value = float(q[self._scalar[name][0]])
                if value < low - tol or value > high + tol:
                    out[name] = (value, low, high)
        return out

    def keyframe(self, name: str) -> FloatArray:
        """The configuration of keyframe ``name`` (:attr:`keyframes`); an unknown name is
        a one-line error listing the keyframes."""
        if name not in self.keyframes:
            have = ", ".join(self.keyframes) or "none"
            raise InvalidValueError(
                f"no keyframe {name!r} in {Path(self.path).name}{_suggest(name, self.keyframes)}"
                f" (keyframes: {have})",
                file=self.path,
                element="--keyframe",
            )
        return self.keyframes[name].copy()

    @property
    def source_label(self) -> str:
        """:attr:`source`, with the sidecar's file name when one was read (it may differ
        from the URDF's stem: :func:`find_sidecar`)."""
        return f"{self.source} {Path(self.sidecar).name}" if self.sidecar else self.source

    def dofs(self, names: Sequence[str] | None = None) -> list[int]:
        """Velocity indices of ``names`` (default: every joint of :attr:`joints`)."""
        out: list[int] = []
        for name in self.joints if names is None else names:
            start, stop = self.columns[name]
            out.extend(range(start, stop))
        return out

    def unit(self, name: str) -> str:
        """The unit of joint ``name``'s value: ``m`` for a prismatic joint, ``rad`` for
        the others (revolute and continuous); of a held tendon (:meth:`held_tendons`),
        ``m`` when one of its joints is prismatic, else ``rad``."""
        tendon = self.held_tendons().get(name)
        if tendon is not None:
            units = {self.unit(joint) for joint, _ in tendon.joints}
            return "m" if "m" in units else "rad"
        shortname = self.model.joints[self.model.getJointId(name)].shortname()
        return "m" if shortname in _TRANSLATIONS else "rad"

    def held_tendons(self) -> dict[str, Actuator]:
        """The fixed-tendon actuators that a configuration can be asked at, by name (an
        ``--actuators NAME=value`` or a scan coordinate: the tendon's length
        ``Σ coef·q`` held at the value while mounting, :func:`mount`); those named like a
        joint are left out (the joint is meant)."""
        joints = {str(n) for n in self.model.names}
        return {
            a.name: a
            for a in self.actuators
            if a.transmission == "tendon"
            and a.name not in joints
            and all(j in self.columns for j, _ in a.joints)
        }

    def coordinates(self) -> tuple[str, ...]:
        """The actuators' coordinates of a configuration: the actuated joints, then the
        held tendons (:meth:`held_tendons`)."""
        return (*self.actuated, *self.held_tendons())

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

    def configuration_names(self) -> list[str]:
        """The names :meth:`configuration` takes: each one-coordinate joint of
        :attr:`joints`, ``NAME[0]``..``NAME[2]`` for a ball joint (its rotation vector)
        and ``NAME[0]``..``NAME[5]`` for a free joint (its position, then its rotation
        vector), held or not."""
        out = []
        for jid in range(1, self.model.njoints):
            name, joint = str(self.model.names[jid]), self.model.joints[jid]
            if joint.nv == 1 and name in self.columns:
                out.append(name)
            elif joint.shortname() in _ROTATIONS:
                out.extend(f"{name}[{i}]" for i in range(_ROTATIONS[joint.shortname()]))
        return out

    def configuration(
        self, values: Mapping[str, float], q: FloatArray | None = None
    ) -> FloatArray:
        """``q`` (default the file's configuration) with joints set to ``values``:
        a one-coordinate joint by name (radians or metres, as Pinocchio reads the
        joint); a ball joint by ``NAME[i]``, ``i`` = 0, 1, 2, the components of its
        rotation vector (axis times angle, radians: ``R = exp(r)``, the child's
        orientation in the joint frame; components not given keep their values at
        ``q``); a free joint by ``NAME[0..2]``, its position (metres), and
        ``NAME[3..5]``, its rotation vector."""
        import pinocchio as pin

        q = (self.file_configuration() if q is None else q).copy()
        vectors: dict[str, dict[int, float]] = {}
        for key, value in values.items():
            # A joint whose own name holds a "[" is that joint, not a component of one.
            whole = self.model.existJointName(key)
            name, bracket, index = (key, "", "") if whole else key.partition("[")
            joint = self.model.joints[self.model.getJointId(name)]
            if bracket:
                vectors.setdefault(name, {})[int(index.rstrip("]"))] = value
            elif joint.nq == 1:
                q[joint.idx_q] = value
            elif joint.nq == 2 and joint.nv == 1:  # continuous: (cos, sin)
                q[joint.idx_q : joint.idx_q + 2] = [np.cos(value), np.sin(value)]
            else:
                raise InvalidValueError(
                    f"joint {name!r} has {joint.nv} velocity coordinates: give "
                    f"{name}[0]..{name}[{_ROTATIONS.get(joint.shortname(), joint.nv) - 1}]",
                    file=self.path,
                )
        for name, given in vectors.items():
            joint = self.model.joints[self.model.getJointId(name)]
            start = int(joint.idx_q)
            free = joint.shortname() == "JointModelFreeFlyer"
            quat = start + 3 if free else start  # (x, y, z, w) in Pinocchio's order
            rotation = pin.Quaternion(q[quat + 3], *q[quat : quat + 3]).normalized().matrix()
            current = [*(q[start : start + 3] if free else []), *pin.log3(rotation)]
            for i, value in given.items():
                if not 0 <= i < len(current):
                    raise InvalidValueError(
                        f"{name}[{i}]: a {'free' if free else 'ball'} joint takes "
                        f"{name}[0]..{name}[{len(current) - 1}]",
                        file=self.path,
                    )
                current[i] = value
            if free:
                q[start : start + 3] = current[:3]
            r = pin.Quaternion(pin.exp3(np.array(current[-3:], dtype=float)))
            q[quat : quat + 4] = [r.x, r.y, r.z, r.w]
        return q

    def joint_values(self, q: FloatArray, names: Sequence[str]) -> dict[str, float]:
        """The value of each one-coordinate joint of ``names`` at ``q``, and of each held
        tendon's length ``Σ coef·q`` (:meth:`held_tendons`)."""
        out = {}
        tendons = self.held_tendons()
        for name in names:
            if name in tendons:
                out[name] = sum(c * float(q[self._scalar[j][0]]) for j, c in tendons[name].joints)
                continue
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
          ``(x_a·z_b, y_a·z_b)``;

        then one row per coupling (:class:`Coupling`), in the joints' units.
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
        if self.couplings:
            parts.append(np.array([self._coupling(c, q)[0] for c in self.couplings]))
        return np.concatenate(parts) if parts else np.zeros(0)

    def _coupling(self, c: Coupling, q: FloatArray) -> tuple[float, FloatArray]:
        """Coupling ``c``'s residual at ``q`` and its row of the Jacobian on ``v``
        (:class:`Coupling`: ``∂/∂q̇ = Σ c·e_first − p'(y − y_0) Σ c·e_second``)."""
        row = np.zeros(self.model.nv)
        x = 0.0
        for name, coefficient in c.first:
            iq, iv = self._scalar[name]
            x += coefficient * float(q[iq])
            row[iv] += coefficient
        value = x - c.refs[0]
        if c.second:
            y = 0.0
            second = np.zeros(self.model.nv)
            for name, coefficient in c.second:
                iq, iv = self._scalar[name]
                y += coefficient * float(q[iq])
                second[iv] += coefficient
            dif = y - c.refs[1]
            value -= sum(a * dif**k for k, a in enumerate(c.polycoef))
            slope = sum(k * a * dif ** (k - 1) for k, a in enumerate(c.polycoef) if k > 0)
            row -= slope * second
        else:
            value -= c.polycoef[0]
        return value, row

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
        - ``t_a·d`` (``t`` = x, y, z): ``t_a·Δv + (t_a × d)·ω_a``;
        - a coupling (:class:`Coupling`): its row, after the loops'.
        """
        import pinocchio as pin

        self._update(q)
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        blocks = []
        for loop in self.loops:
            fa, fb = self.frame_ids[loop.frame_a], self.frame_ids[loop.frame_b]
            # (6, nv) also at nv = 1 (Pinocchio then returns a vector of 6)
            J_a = np.reshape(pin.getFrameJacobian(self.model, self.data, fa, world), (6, -1))
            J_b = np.reshape(pin.getFrameJacobian(self.model, self.data, fb, world), (6, -1))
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
        for c in self.couplings:
            blocks.append(self._coupling(c, q)[1][None, :])
        K = np.vstack(blocks) if blocks else np.zeros((0, self.model.nv))
        K[:, self._held_columns] = 0.0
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
        screws = np.reshape(self.data.J, (6, -1))  # a vector when nv = 1
        out = {}
        for jid in range(1, self.model.njoints):
            support = [s for s in self.model.supports[jid] if s > 0]
            J = np.zeros((6, self.model.nv))
            for s in support:
                joint = self.model.joints[s]
                cols = slice(joint.idx_v, joint.idx_v + joint.nv)
                J[:, cols] = screws[:, cols]
            out[str(self.model.names[jid])] = J
        return out


# --- reading -----------------------------------------------------------------------------


def _suggest(name: str, candidates: Iterable[str]) -> str:
    hint = did_you_mean(name, candidates)
    return f" ({hint})" if hint else ""


def read_loop_model(path: str | Path, loops_file: str | Path | None = None) -> LoopModel:
    """Read a closed-loop mechanism: ``.urdf`` (with ``loops_file``, else the sidecar
    :func:`find_sidecar` finds beside it, else the ``closing_*`` frames of the
    onshape-to-robot / PlaCo convention: :func:`closing_loops`) or ``.xml`` (MJCF); a
    ``.xacro`` file is refused."""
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
    sidecar = Path(loops_file) if loops_file is not None else find_sidecar(path)
    return _read_urdf(path, text, sidecar)


_SIDECAR_KEY = re.compile(r"^closed_loop\s*:", re.MULTILINE)
_MAX_DIRECTORY_ENTRIES = 1024  # entries of a URDF's folder looked at for its sidecar
_MAX_SIDECAR_BYTES = 1024**2


def find_sidecar(path: Path) -> Path | None:
    """The loop sidecar of the URDF ``path``: ``robot.yaml`` beside it, else
    ``<stem>.yaml``, else the one YAML file (``.yaml``, ``.yml``) of its folder with a
    top-level ``closed_loop:`` key (Gepetto's loader takes the sidecar's name from its
    robot list, e.g. ``true_talos_2_legs``: ``talos_full_v2.urdf`` + ``robot.yaml``);
    ``None`` when there is none. Several such YAML files are a one-line error. Each is
    a file of the URDF's folder tree (:func:`gcasing.io.inputs.referenced`): a link leading
    out of it, a FIFO or a device named like a sidecar is refused."""
    for candidate in (path.with_name("robot.yaml"), path.with_suffix(".yaml")):
        if os.path.lexists(candidate):
            inputs.referenced(candidate.name, file=path, key="loop sidecar", what="sidecar")
        if candidate.is_file():
            return candidate
    found: list[Path] = []
    try:
        with os.scandir(path.parent) as entries:
            for k, entry in enumerate(entries):
                if k >= _MAX_DIRECTORY_ENTRIES:
                    break
                name = entry.name
                if not name.lower().endswith((".yaml", ".yml")) or not entry.is_file():
                    continue
                try:
                    inputs.referenced(name, file=path, key="loop sidecar")
                except DescriptionError:  # a link out of the folder: not its sidecar
                    continue
                if entry.stat().st_size > _MAX_SIDECAR_BYTES:
                    continue
                try:
                    text = inputs.read_text(entry.path, limit=_MAX_SIDECAR_BYTES, what="YAML file")
                except DescriptionError:  # not UTF-8, unreadable: not a sidecar
                    continue
                if _SIDECAR_KEY.search(text):
                    found.append(Path(entry.path))
    except OSError:
        return None
    if len(found) > 1:
        names = ", ".join(sorted(p.name for p in found))
        raise DescriptionError(
            f"several loop sidecars beside it ({names}): give one with --loops FILE",
            file=str(path),
        )
    return found[0] if found else None


MAX_VELOCITIES = 200
"""At most this many velocity coordinates in a URDF closed-loop file (revolute,
continuous, prismatic joints 1, planar 3, floating 6, counted on the XML before
Pinocchio reads it): Pinocchio 4.1's ``Data`` holds second-order derivative tensors of
``nv × nv × nv`` numbers (0.5 GB at ``nv = 200``, 1.1 GB at 256, growing as ``nv³``)."""

MAX_LINKS = 1024
"""At most this many links in a URDF closed-loop file (links on fixed joints become
Pinocchio frames, which cost little)."""

_URDF_VELOCITIES = {"revolute": 1, "continuous": 1, "prismatic": 1, "planar": 3, "floating": 6}


def check_urdf_tree(path: Path, root: ET.Element) -> None:
    """The URDF ``root`` is one tree, within the size limits, before Pinocchio reads it
    (its parser, urdfdom, reports a broken tree on the C++ standard error stream, and
    takes a link that is the child of two joints as two bodies): unique link and joint
    names, every joint's links exist, no link is the child of two joints, one root,
    every link reached from it; at most :data:`MAX_LINKS` links and
    :data:`MAX_VELOCITIES` velocity coordinates."""
    where = str(path)
    links = [str(link.get("name")) for link in root.findall("link")]
    if len(links) > MAX_LINKS:
        raise DescriptionError(f"{len(links)} links: at most {MAX_LINKS}", file=where)
    joints = root.findall("joint")
    velocities = sum(_URDF_VELOCITIES.get(str(j.get("type")), 0) for j in joints)
    if velocities > MAX_VELOCITIES:
        raise DescriptionError(
            f"{velocities} joint velocity coordinates ({len(joints)} joints): at most "
            f"{MAX_VELOCITIES} (loops.MAX_VELOCITIES)",
            file=where,
        )
    known: set[str] = set()
    for name in links:
        if name in known:
            raise DescriptionError(f"link {name!r} is defined twice", file=where)
        known.add(name)
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    names: set[str] = set()
    for joint in joints:
        name = str(joint.get("name"))
        if name in names:
            raise DescriptionError(f"joint {name!r} is defined twice", file=where)
        names.add(name)
        ends = []
        for end in ("parent", "child"):
            element = joint.find(end)
            link = str(element.get("link")) if element is not None else ""
            if link not in known:
                raise BrokenReferenceError(
                    f"joint {name!r}: no {end} link {link!r}{_suggest(link, known)}", file=where
                )
            ends.append(link)
        parent, child = ends
        if child in parent_of:
            raise DescriptionError(
                f"link {child!r} is the child of two joints ({parent_of[child]!r} and "
                f"{name!r}): a URDF is a tree; close a loop with a sidecar or closing_* frames",
                file=where,
            )
        parent_of[child] = name
        children.setdefault(parent, []).append(child)
    roots = [link for link in links if link not in parent_of]
    if len(roots) != 1:
        what = ", ".join(repr(r) for r in roots[:4]) if roots else "none (a cycle)"
        raise DescriptionError(f"a URDF tree has one root link, found {what}", file=where)
    reached, stack = {roots[0]}, [roots[0]]
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in reached:
                reached.add(child)
                stack.append(child)
    if len(reached) != len(links):
        cut = sorted(set(links) - reached)[0]
        raise DescriptionError(
            f"link {cut!r} is on a cycle of joints, not reached from the root {roots[0]!r}",
            file=where,
        )


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Capture what C++ code writes on file descriptor 2 (urdfdom's console messages)
    into the yielded list, instead of the terminal."""
    lines: list[str] = []
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr (captured in tests)
        fd = 2
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), fd)
        try:
            yield lines
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            sink.seek(0)
            text = sink.read(64 * 1024).decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines() if line.strip())


def _build_urdf(path: Path, text: str) -> tuple[Any, ET.Element]:
    """Pinocchio's model of the URDF ``text``, after gcasing's checks of the XML
    (elements, numbers, the tree and its size), and the parsed XML; urdfdom's console
    output is captured and, when it fails, its first line is the error's."""
    import pinocchio as pin

    from gcasing.model.urdf_tree import _check_elements, _ReadError

    try:
        _check_elements(text.encode("utf-8"))
    except _ReadError as exc:
        raise DescriptionError(str(exc), file=str(path)) from None
    root = ET.fromstring(text)
    _check_numbers(path, root, _URDF_NUMBERS)
    check_urdf_tree(path, root)
    with _captured_stderr() as said:
        try:
            return pin.buildModelFromXML(text), root
        except (RuntimeError, ValueError) as exc:
            problem = str(exc)
    why = f"{said[0]}; " if said else ""
    raise DescriptionError(f"Pinocchio cannot build it ({why}{problem})", file=str(path))


def _transmission_joints(root: ET.Element) -> list[str]:
    """The joints of the URDF's ``<transmission>`` elements (ROS's actuator list)."""
    out: list[str] = []
    for transmission in root.findall("transmission"):
        for joint in transmission.findall("joint"):
            name = joint.get("name")
            if name and name not in out:
                out.append(str(name))
    return out


_CLOSING = re.compile(r"^closing_(.+)_([12])(_z)?$")


def closing_loops(model: Any, path: Path) -> list[Loop]:
    """The loops of the onshape-to-robot convention (``assembly.py``: a mate named
    ``closing_NAME`` becomes frames ``closing_NAME_1`` and ``closing_NAME_2`` at the mate
    connector on its two parts, a URDF dummy link each; a revolute mate adds
    ``closing_NAME_1_z`` and ``closing_NAME_2_z``, 0.1 m along each connector's z axis):
    each pair is a ``3d`` loop (the two points coincide, as PlaCo's relative-position
    task and the MuJoCo ``connect`` the exporter writes; a URDF does not say whether
    the mate was fastened or a ball), a pair with its ``_z`` points a ``5d`` loop (a
    revolute about the connectors' common z axis), or two ``3d`` loops when the ``_z``
    points are not on their connector's z axis."""
    frames = {str(f.name): k for k, f in enumerate(model.frames)}
    found: dict[str, set[str]] = {}
    for name in frames:
        match = _CLOSING.match(name)
        if match:
            found.setdefault(match.group(1), set()).add(match.group(2) + (match.group(3) or ""))
    loops: list[Loop] = []
    for stem in sorted(found):
        ends = found[stem]
        a, b = f"closing_{stem}_1", f"closing_{stem}_2"
        if not {"1", "2"} <= ends:
            have = next(iter(sorted(ends)))
            raise BrokenReferenceError(
                f"frame closing_{stem}_{have} has no partner "
                f"closing_{stem}_{'2' if have.startswith('1') else '1'}{have[1:]}",
                file=str(path),
            )
        if {"1_z", "2_z"} <= ends:
            if all(
                _on_z_axis(model, frames[f"closing_{stem}_{k}"], frames[f"closing_{stem}_{k}_z"])
                for k in (1, 2)
            ):
                loops.append(Loop(f"closing_{stem}", "5d", a, b))
            else:
                loops.append(Loop(f"closing_{stem}", "3d", a, b))
                loops.append(Loop(f"closing_{stem}_z", "3d", f"{a}_z", f"{b}_z"))
        else:
            loops.append(Loop(f"closing_{stem}", "3d", a, b))
    return loops


def _on_z_axis(model: Any, frame: int, point: int) -> bool:
    """Whether frame ``point``'s origin is on frame ``frame``'s positive z axis (the two
    on one body): the ``_z`` point of a revolute closing."""
    f, p = model.frames[frame], model.frames[point]
    if int(f.parentJoint) != int(p.parentJoint):
        return False
    # Frame placements are in their parent joint's frame.
    offset = np.asarray(f.placement.actInv(p.placement.translation), dtype=float)
    return bool(offset[2] > 0 and np.linalg.norm(offset[:2]) <= 1e-6 * offset[2])


_GEPETTO_FRAME = re.compile(r"closedloop(\d+)_([AB])(_\w*)?")
"""A loop frame as example-parallel-robots names them (``closedloop3_A``,
``closedloop3_B_6D``; not the frame of its fixed joint, ``closedloop3_A_frame``, as
upstream's ``getNameFrameConstraint`` skips it): its loader reads them only through a
sidecar."""


def _no_loops(path: Path, model: Any) -> str:
    """What was looked for, when a URDF has neither a sidecar nor closing frames; and,
    when its frames are named as example-parallel-robots names its loop frames
    (``closedloopK_A`` / ``closedloopK_B``, kangaroo_like_2leg's ``closedloop3_A_6D``),
    the pairs found: upstream's loader reads them only from a sidecar's
    ``closed_loop`` and ``type`` (``completeRobotLoader``; ``getNameFrameConstraint``,
    which pairs them by name, is deprecated and makes every loop ``6d``), so gcasing
    does not guess their types either."""
    names = dict.fromkeys(["robot.yaml", path.with_suffix(".yaml").name])
    pairs: dict[str, dict[str, str]] = {}
    for frame in model.frames:
        match = _GEPETTO_FRAME.fullmatch(str(frame.name))
        if match and "frame" not in str(frame.name):  # not the fixed joint's frame
            pairs.setdefault(match.group(1), {})[match.group(2)] = str(frame.name)
    found = [
        (p["A"], p["B"])
        for _, p in sorted(pairs.items(), key=lambda kv: int(kv[0]))
        if len(p) == 2
    ]
    hint = ""
    if found:
        first = f"{found[0][0]}~{found[0][1]}"
        hint = (
            f"; its frames name {len(found)} loop{'s' if len(found) > 1 else ''} as "
            "example-parallel-robots does "
            f"({first}{', ...' if len(found) > 1 else ''}), which upstream reads only from "
            "a sidecar (closed_loop, type 3d/6d)"
        )
    return (
        f"no loop found: no loop sidecar ({', '.join(names)}, or the one YAML file with a "
        "closed_loop key beside it) and no closing_NAME_1 / closing_NAME_2 frames "
        f"(onshape-to-robot): give --loops FILE{hint}"
    )


def mimic_couplings(path: Path, root: ET.Element, model: Any) -> tuple[Coupling, ...]:
    """A URDF's ``<mimic joint="J" multiplier="m" offset="o"/>`` joints as couplings:
    ``q = m·q_J + o`` (the URDF specification's ``value = multiplier * other_joint_value
    + offset``), i.e. the :class:`Coupling` ``first`` = the mimicking joint, ``second``
    = J, ``refs`` 0, ``polycoef`` (o, m). Pinocchio's parser reads a mimic joint as an
    independent one; without this row the mechanism would gain a motion it does not
    have. Both joints must be one-coordinate joints of the model (a continuous joint,
    or one a sidecar retyped, is refused in one line)."""
    out = []
    names = [str(n) for n in model.names]
    for element in root.iter("joint"):
        mimic = element.find("mimic")
        if mimic is None:
            continue
        name, other = str(element.get("name")), mimic.get("joint")
        what = f"<joint name={name!r}> <mimic joint={other!r}>"
        for joint in (name, other):
            jid = int(model.getJointId(joint)) if joint in names else 0
            if jid == 0 or model.joints[jid].nq != 1 or model.joints[jid].nv != 1:
                raise DescriptionError(
                    f"{what}: {joint!r} is not a one-coordinate joint of the model "
                    "(a mimic joint couples two revolute or prismatic joints)",
                    file=str(path),
                )
        try:
            factor = inputs.number(mimic.get("multiplier", "1"), f"{what} multiplier")
            offset = inputs.number(mimic.get("offset", "0"), f"{what} offset")
        except ValueError as exc:
            raise DescriptionError(str(exc), file=str(path)) from None
        first, second = ((name, 1.0),), ((str(other), 1.0),)
        out.append(Coupling(f"mimic {name}", "mimic", first, second, (0.0, 0.0), (offset, factor)))
    return tuple(out)


def _read_urdf(path: Path, text: str, sidecar: Path | None) -> LoopModel:
    from gcasing.model.precision import precision_of

    model, root = _build_urdf(path, text)
    precision = precision_of(root)
    if sidecar is None:
        loops = closing_loops(model, path)
        if not loops:
            raise DescriptionError(_no_loops(path, model), file=str(path))
        if len(loops) > MAX_LOOPS:
            raise DescriptionError(f"{len(loops)} loops: at most {MAX_LOOPS}", file=str(path))
        motors = _transmission_joints(root)
        check_loop_ends(model, loops, str(path))
        result = LoopModel(
            str(path),
            model,
            tuple(loops),
            tuple(motors),
            "urdf+closing",
            couplings=mimic_couplings(path, root, model),
            precision=precision,
        )
        _check_actuated(result, str(path), "<transmission>")
        return result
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
        # Upstream reads '3D' and '3d' as a point loop (any other value as 6D).
        kind = kind.lower() if isinstance(kind, str) else kind
        kind = LOOP_ALIASES.get(kind, kind) if isinstance(kind, str) else kind
        if kind not in LOOP_KINDS:
            raise InvalidValueError(
                f"expected one of {names}, got {kind!r} (in any case)",
                file=where,
                element=f"type[{k}]",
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
    model, warnings = _retyped(model, raw, path, where)
    check_loop_ends(model, loops, where)
    result = LoopModel(
        str(path),
        model,
        tuple(loops),
        tuple(motors),
        "urdf+sidecar",
        where,
        warnings=warnings,
        couplings=mimic_couplings(path, root, model),
        precision=precision,
    )
    _check_actuated(result, where, "name_mot")
    return result


def check_loop_ends(model: Any, loops: Sequence[Loop], where: str) -> None:
    """Each loop joins two frames on two bodies: a loop of a frame to itself, or of two
    frames on one body (one Pinocchio joint: links welded by fixed joints are one
    body), constrains nothing and is refused."""
    for k, loop in enumerate(loops, start=1):
        element = f"loop {k} ({loop.name})"
        if loop.frame_a == loop.frame_b:
            raise InvalidValueError(
                f"joins frame {loop.frame_a!r} to itself: a loop joins two bodies",
                file=where,
                element=element,
            )
        ja = int(model.frames[int(model.getFrameId(loop.frame_a))].parentJoint)
        jb = int(model.frames[int(model.getFrameId(loop.frame_b))].parentJoint)
        if ja == jb:
            raise InvalidValueError(
                f"frames {loop.frame_a!r} and {loop.frame_b!r} are on one body (joint "
                f"{str(model.names[ja])!r}): a loop joins two bodies",
                file=where,
                element=element,
            )


UJOINT_TYPES = tuple(f"UJOINT_{a}{b}" for a in "XYZ" for b in "XYZ" if a != b)
"""``UJOINT_AB``: a universal joint, a revolute about the joint frame's ``A`` axis then
one about the (moved) ``B`` axis (Gepetto's loader reads the last two letters:
``loader_tools.py``, ``ujoints_type[joint_type[-2]]`` then ``[-1]``)."""

JOINT_TYPES = ("SPHERICAL", "CARDAN", "FIXED", *UJOINT_TYPES)
"""What a sidecar's ``joint_type`` may make of a joint named in ``joint_name`` (the
convention of Gepetto's example-parallel-robots loader: a URDF has no ball or
universal joint, so a revolute stands in for one). ``CARDAN`` is the loader's older
name of ``UJOINT_XY`` (commit c725d36, replaced by ``UJOINT_*`` in 751f2b8)."""


def _retyped(
    model: Any, raw: Mapping[str, Any], path: Path, where: str
) -> tuple[Any, tuple[str, ...]]:
    """The model with the sidecar's ``joint_name`` joints turned into ``joint_type``, and
    the warnings: ``SPHERICAL`` a ball at the joint's placement; ``UJOINT_AB`` (and
    ``CARDAN`` = ``UJOINT_XY``) two revolutes, about the joint frame's ``A`` axis then
    ``B`` (named ``NAME_A``, ``NAME_B``, with a joint frame each; the child body and
    frames follow ``NAME_B``); ``FIXED`` locked at its neutral value. Every frame keeps
    its name and placement. A named joint the URDF lacks is a warning naming the
    nearest joint (Gepetto's loader ignores it)."""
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
    joints = [str(n) for n in model.names]
    retype: dict[str, str] = {}
    warnings: list[str] = []
    for k, (name, kind) in enumerate(zip(names, types, strict=True), start=1):
        if kind.upper() not in JOINT_TYPES:
            raise InvalidValueError(
                f"expected one of {', '.join(JOINT_TYPES)}, got {kind!r}",
                file=where,
                element=f"joint_type[{k}]",
            )
        if name not in joints[1:]:
            warnings.append(
                f"{where}: joint_name[{k}]: no joint {name!r} in {path.name}"
                f"{_suggest(name, joints[1:])}: ignored, as Gepetto's loader does"
            )
            continue
        if name in retype:
            raise InvalidValueError(
                f"joint {name!r} is named twice", file=where, element=f"joint_name[{k}]"
            )
        upper = kind.upper()
        retype[name] = "UJOINT_XY" if upper == "CARDAN" else upper
        if name in raw.get("name_mot", []):
            raise InvalidValueError(
                f"joint {name!r} is actuated (name_mot): it cannot be made {upper}",
                file=where,
                element=f"joint_type[{k}]",
            )
    if not retype:
        return model, tuple(warnings)
    axes = {"X": pin.JointModelRX, "Y": pin.JointModelRY, "Z": pin.JointModelRZ}
    new = pin.Model()
    new.name = model.name
    ends: dict[int, int] = {0: 0}  # old joint id -> the new joint its body hangs on
    fixed: list[str] = []
    split: list[tuple[str, int]] = []  # (name, new joint id) of each universal joint's halves
    for j in range(1, model.njoints):
        name, parent = joints[j], ends[int(model.parents[j])]
        placement, joint = model.jointPlacements[j], model.joints[j]
        kind = retype.get(name)
        if kind == "SPHERICAL":
            joint = pin.JointModelSpherical()
        elif kind is not None and kind.startswith("UJOINT_"):
            first, second = kind[-2], kind[-1]
            parent = new.addJoint(parent, axes[first](), placement, f"{name}_{first}")
            split.append((f"{name}_{first}", parent))
            joint, placement, name = axes[second](), pin.SE3.Identity(), f"{name}_{second}"
        elif kind == "FIXED":
            fixed.append(name)
        if kind is None:  # kept as it is: with its URDF limits (joint ranges are checked)
            q, v = (
                slice(joint.idx_q, joint.idx_q + joint.nq),
                slice(joint.idx_v, joint.idx_v + joint.nv),
            )
            ends[j] = new.addJoint(
                parent,
                joint,
                placement,
                name,
                model.effortLimit[v],
                model.velocityLimit[v],
                model.lowerPositionLimit[q],
                model.upperPositionLimit[q],
            )
        else:
            ends[j] = new.addJoint(parent, joint, placement, name)
        if kind is not None and kind.startswith("UJOINT_"):
            split.append((name, ends[j]))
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
    for name, jid in split:  # as Gepetto's loader: a joint frame for each half
        if not new.existFrame(name):
            new.addFrame(pin.Frame(name, jid, 0, pin.SE3.Identity(), pin.FrameType.JOINT), False)
    if fixed:
        ids = [int(new.getJointId(n)) for n in fixed]
        new = pin.buildReducedModel(new, ids, pin.neutral(new))
    return new, tuple(warnings)


# Numeric attributes Pinocchio reads that gcasing.model.urdf's checks (joints only) leave out:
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
    numbers of magnitude at most :data:`gcasing.io.inputs.MAX_MAGNITUDE` (Pinocchio would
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


def _read_mjcf(path: Path, text: str) -> LoopModel:
    """An MJCF file compiled by MuJoCo and rebuilt as a :class:`LoopModel`
    (:func:`gcasing.model.mjcf.read_mjcf`)."""
    from gcasing.model.mjcf import read_mjcf

    result = read_mjcf(path, text)
    _check_actuated(result, str(path), "<actuator>")
    return result


def sub_model(
    lm: LoopModel, joints: Sequence[str], loops: Sequence[Loop], actuated: Sequence[str]
) -> LoopModel:
    """The mechanism of ``joints`` and ``loops`` alone, actuated by ``actuated`` (each one
    of ``joints``): the same tree, every other joint held (:attr:`LoopModel.held`: no
    column of the closure Jacobian, so mounting and the verdicts keep its value). The
    couplings stay (a coupling with a held joint holds the other); of the file's
    :attr:`LoopModel.actuators`, those on ``joints`` alone stay."""
    held = tuple(j for j in lm.joints if j not in joints)
    actuators: tuple[Actuator, ...] = ()
    if lm.actuators:
        # The file's actuators within ``joints`` (a joint actuator: on a joint of
        # ``actuated``), and a joint actuator for each other joint of ``actuated``.
        kept = [
            a
            for a in lm.actuators
            if all(j in joints for j, _ in a.joints)
            and (a.transmission != "joint" or a.joints[0][0] in actuated)
        ]
        driven = {a.joints[0][0] for a in kept if a.transmission == "joint"}
        kept += [Actuator(j, ((j, 1.0),)) for j in actuated if j not in driven]
        actuators = tuple(kept)
    result = LoopModel(
        lm.path,
        lm.model,
        tuple(loops),
        tuple(actuated),
        lm.source,
        lm.sidecar,
        lm.springs,
        (*lm.held, *held),
        lm.warnings,
        lm.couplings,
        actuators,
        lm.keyframes,
        lm.notes,
        lm.precision,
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
    closed, from ``tolerance_source`` (:data:`gcasing.model.precision.SOURCES`: the file's
    printed precision, ``--closure-tolerance``, or the default :data:`CLOSURE_TOL`);
    ``relative_residual`` the norm of the scaled residual at ``q``
    (:meth:`LoopModel.scaled`), from which the verdict's rank tolerance follows
    (:func:`gcasing.model.precision.rank_tolerance`).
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


def _loop_gaps(lm: LoopModel, residual: FloatArray) -> list[tuple[float, float]]:
    """Per loop of ``lm``, the norm of its position rows (metres) and of its rotation
    rows (radians) in ``residual`` (:meth:`LoopModel.residual`)."""
    out = []
    row = 0
    for loop in lm.loops:
        split = row + loop.position_rows
        out.append(
            (
                float(np.linalg.norm(residual[row:split])),
                float(np.linalg.norm(residual[split : row + loop.rows])),
            )
        )
        row += loop.rows
    return out


def _gaps(lm: LoopModel, residual: FloatArray) -> tuple[float, float]:
    per_loop = _loop_gaps(lm, residual)
    position = max((p for p, _ in per_loop), default=0.0)
    rotation = max((r for _, r in per_loop), default=0.0)
    row = sum(loop.rows for loop in lm.loops)
    if residual.size > row:  # the couplings' rows (radians, or metres of a slide)
        rotation = max(rotation, float(np.max(np.abs(residual[row:]))))
    return position, rotation


_ROTATIONS = {"JointModelSpherical": 3, "JointModelFreeFlyer": 6}
"""Joints that :meth:`LoopModel.configuration` sets by ``NAME[i]``: how many."""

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
) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """The backtracking line search along ``step`` (at most :data:`_STEP_BOUND`): the
    first of the steps ``α step`` (α = 1, 1/2, ... down to 1e-4) that lowers the scaled
    residual below ``norm``, else the last tried: ``(q, residual, r, ‖r‖)`` (the
    residual, :meth:`LoopModel.residual`, and ``r`` it scaled)."""
    import pinocchio as pin

    largest = float(np.max(np.abs(step))) if step.size else 0.0
    if largest > _STEP_BOUND:  # keep Newton in its basin
        step = step * (_STEP_BOUND / largest)
    alpha = 1.0
    while True:
        v = np.zeros(lm.model.nv)
        v[free] = alpha * step
        trial = np.asarray(pin.integrate(lm.model, q, v), dtype=float)
        raw = lm.residual(trial)
        r_trial = lm.scaled(raw)
        n_trial = float(np.linalg.norm(r_trial))
        if n_trial < norm or alpha < 1e-4:
            return trial, raw, r_trial, n_trial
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
) -> tuple[FloatArray, FloatArray, float, int]:
    """Gauss–Newton on the scaled residual from ``q`` (free velocity coordinates
    ``free``) to ``‖r‖ ≤ tol`` or a stationary residual: ``(q, residual, ‖r‖, steps)``
    (the residual at ``q``, :meth:`LoopModel.residual`, unscaled).

    Minimum-norm steps ``δv = −K⁺ r`` (singular values below 1e-12 of the largest
    dropped), at most :data:`_STEP_BOUND`, with a backtracking line search
    (:func:`_search`). A file rounded to its printed digits has directions along which
    ``K`` is of the rounding's order (the mechanism's motions, which a redundant closure
    holds only to the rounding): the Gauss–Newton step along them is huge and useless.
    So, given ``limits`` (metres, radians: the file's precision,
    :class:`gcasing.model.precision.ClosureTolerance`), a step that does not halve the
    residual is tried again without the singular values at most ``limits`` relative to
    the length scale, and the better of the two is taken; once the residual is within
    ``limits``, only that truncated step is taken, also without the singular values at
    most ``‖r‖ / _STEP_BOUND`` (a direction along which a step of the bound changes the
    residual by less than the residual itself cannot close it near here): Gauss–Newton
    then converges to the least-squares point across the closure instead of wandering
    along it. Stops when a step removes less than :data:`_STATIONARY` of ``‖r‖``.
    """
    raw = lm.residual(q)
    r = lm.scaled(raw)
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
        if precision > 0 and _within(_gaps(lm, raw), limits):
            # Closed to the file's precision: no chase along the closure.
            step = _pinv_step(c, sigma, vt, max(cut, norm / _STEP_BOUND))
            found = _search(lm, q, free, step, norm)
        else:
            found = _search(lm, q, free, _pinv_step(c, sigma, vt, exact), norm)
            if found[3] > _STALLED * norm and cut > exact:
                other = _search(lm, q, free, _pinv_step(c, sigma, vt, cut), norm)
                if other[3] < found[3]:
                    found = other
        trial, raw_trial, r_trial, n_trial = found
        if n_trial >= norm:
            break  # a local minimum of ‖r‖
        stationary = n_trial > (1 - _STATIONARY) * norm
        q, raw, r, norm = trial, raw_trial, r_trial, n_trial
        if stationary:
            break
    return q, raw, norm, iterations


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
    (:func:`gcasing.model.precision.rank_tolerance` of :data:`_NULL_RCOND`); a step is closed
    when its residual is within ``limits`` (metres, radians; default ``tol`` on the
    scaled residual)."""
    import pinocchio as pin

    from gcasing.model.precision import rank_tolerance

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
            trial, residual, norm, _ = _close(
                lm, np.asarray(pin.integrate(lm.model, q, v), dtype=float), free, tol, 20, limits
            )
            closed = norm <= tol if limits is None else _within(_gaps(lm, residual), limits)
            there = distance(lm, q0, trial)
            if closed and there < here:
                q, here, moved = trial, there, True
                break
            alpha /= 2
        if not moved:
            break
        steps += 1
    return q, steps, gradient


_NAMED_OPEN = 3  # the open loops a failed mounting names
_ALONE_CHECKS = 32  # the open loops (the widest first) it tries to close alone


def _open_loops(
    lm: LoopModel,
    q: FloatArray,
    free: list[int],
    tol: float,
    limits: tuple[float, float],
    held: bool = False,
) -> str:
    """Where a failed mounting stays open, for its error line, e.g. ``"; 5 of 11 loops
    stay open even alone (check their type and frames): closedloop10_A~closedloop10_B
    0.0205 m, 0.0508 rad; ...; 2 more"`` (example-parallel-robots' kangaroo_like).

    Each loop open at ``q`` (the closest configuration found: gap above ``limits``) is
    closed again alone, every other loop and coupling removed, the same joints free,
    from ``q`` (:func:`_close`; the :data:`_ALONE_CHECKS` widest open). A loop that stays
    open alone cannot be met by the joints between its two frames near there, whatever
    the rest of the mechanism does: its type (a ``6d`` weld where the joints leave
    fewer than six motions between the frames) or its frames are the place to look;
    those are named, with their gap alone, the widest first (position over the length
    scale plus rotation). When every open loop closes alone, the loops conflict with one
    another, and the widest open at ``q`` are named. With joints ``held`` (not in
    ``free``), a loop open alone may be open only because of them: the line says so
    instead of pointing at the file. Couplings are not named (their gap is in the
    residual's radians)."""
    from dataclasses import replace

    def width(gap: tuple[float, float]) -> float:
        return gap[0] / lm.length_scale + gap[1]

    gaps = _loop_gaps(lm, lm.residual(q))
    open_ = sorted(
        (k for k, gap in enumerate(gaps) if not _within(gap, limits)),
        key=lambda k: -width(gaps[k]),
    )
    if not open_:
        return ""
    alone_open = []
    for k in open_[:_ALONE_CHECKS]:
        alone = replace(lm, loops=(lm.loops[k],), couplings=())
        _, residual, norm, _ = _close(alone, q, free, tol, _MAX_ITERATIONS, limits)
        gap = _gaps(alone, residual)
        if norm > tol and not _within(gap, limits):
            alone_open.append((k, gap))
    if alone_open:
        alone_open.sort(key=lambda item: -width(item[1]))
        named = alone_open
        why = "with those joints held" if held else "(check their type and frames)"
        head = f"{len(alone_open)} of {len(lm.loops)} loops stay open even alone {why}"
    else:
        named = [(k, gaps[k]) for k in open_]
        head = f"{len(open_)} of {len(lm.loops)} loops open, each closes alone (they conflict)"
    parts = []
    for k, gap in named[:_NAMED_OPEN]:
        loop = lm.loops[k]
        text = f"{loop.frame_a}~{loop.frame_b} {gap[0]:.3g} m"
        if loop.rows > loop.position_rows:
            text += f", {gap[1]:.3g} rad"
        parts.append(text)
    more = f"; {len(named) - _NAMED_OPEN} more" if len(named) > _NAMED_OPEN else ""
    return f"; {head}: {'; '.join(parts)}{more}"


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
    """The closed configuration nearest ``q0`` (joints of ``fixed`` held at their values;
    a held tendon of ``fixed``, :meth:`LoopModel.held_tendons`, held at its length by
    one more row ``Σ coef·q − value``, a coupling of the mounting alone).

    First minimum-norm Gauss–Newton steps ``δv = −K⁺ r`` on the scaled residual (the
    Moore–Penrose step moves ``q`` as little as the linearised closure allows: to first
    order, the nearest), with a backtracking line search on ``‖r‖``, steps through
    ``pin.integrate``, to ``‖r‖ ≤ tol`` or, for a file closed only to its printed
    precision, the least-squares point across the closure (:func:`_close`); then
    (``nearest``) :func:`_pull_back` toward ``q0`` within the closed set, to a
    configuration where the :func:`distance` to ``q0`` is stationary along the closure's
    tangent space (a local minimum: a step along it and a new closure does not shorten
    the distance).

    ``closure`` (:class:`gcasing.model.precision.ClosureTolerance`; default: ``tol`` length
    scales and radians, an exact closure) says which residual counts as closed, by
    :meth:`~gcasing.model.precision.ClosureTolerance.limits` at the configuration reached.
    Raises :class:`MountingError` when the residual is above it, naming both.
    """
    from gcasing.model.precision import ClosureTolerance

    closure = closure or ClosureTolerance()
    fixed = dict(fixed or {})
    tendons = lm.held_tendons()
    lengths = {k: v for k, v in fixed.items() if k in tendons}
    if lengths:  # each held tendon: one more row, its length less the value asked
        holds = tuple(
            Coupling(f"{k} held", "tendon", tendons[k].joints, (), (0.0, 0.0), (v, 0, 0, 0, 0))
            for k, v in lengths.items()
        )
        lm = dataclasses.replace(lm, couplings=(*lm.couplings, *holds))
    start = lm.configuration({k: v for k, v in fixed.items() if k not in lengths}, q0)
    held = set(fixed) - set(lengths)
    free = lm.dofs([j for j in lm.joints if j not in held])
    initial = _gaps(lm, lm.residual(start))
    limits = closure.limits(lm, start)
    q, residual, norm, iterations = _close(lm, start, free, tol, max_iterations, limits)
    final = _gaps(lm, residual)
    limits = closure.limits(lm, q)
    if norm > tol and not _within(final, limits):
        what = f" with {', '.join(f'{k}={v:.6g}' for k, v in fixed.items())} held" if fixed else ""
        raise MountingError(
            f"{lm.path}: no closed configuration found{what}: residual "
            f"{final[0]:.3g} m, {final[1]:.3g} rad after {iterations} steps from a gap of "
            f"{initial[0]:.3g} m, {initial[1]:.3g} rad (tolerance {closure.describe(limits)})"
            f"{_open_loops(lm, q, free, tol, limits, bool(fixed))}"
        )
    pulls, gradient = 0, math.nan
    if nearest:
        q, pulls, gradient = _pull_back(lm, q, start, free, tol, limits)
        residual = lm.residual(q)
    return Mounting(
        q,
        initial,
        _gaps(lm, residual),
        iterations,
        fixed,
        distance(lm, start, q),
        pulls,
        gradient,
        limits,
        closure.source,
        float(np.linalg.norm(lm.scaled(residual))),
    )
