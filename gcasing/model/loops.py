"""The closed-loop model: a Pinocchio tree, its loops, couplings and actuators.

Every closed-loop file (:mod:`gcasing.model.loop_files`: URDF with a loop sidecar or
closing frames, MJCF) becomes one :class:`LoopModel`: a Pinocchio model, its loops as
pairs of frames (:class:`~gcasing.model.loop_parts.Loop`), its couplings, the
actuators. Its :meth:`LoopModel.residual` and :meth:`LoopModel.jacobian` are the one
implementation of the closure equations; :func:`gcasing.model.mounting.mount` solves
them for the closed configuration nearest a given one; :func:`sub_model` is the
mechanism of some of its joints and loops alone.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import InvalidValueError, did_you_mean
from gcasing.model.loop_parts import Actuator, Coupling, FilePrecision, Loop

__all__ = ["CLOSURE_TOL", "LoopModel"]


CLOSURE_TOL = 1e-10
"""A configuration is closed when every loop's residual is at most this: positions in
units of the model's length scale (:attr:`LoopModel.length_scale`), angles in radians."""


_LOCKED_JOINTS = ("JointModelFreeFlyer", "JointModelPlanar")
_ROTATIONS = {"JointModelSpherical": 3, "JointModelFreeFlyer": 6}
"""Joints that :meth:`LoopModel.configuration` sets by ``NAME[i]``: how many."""

_TRANSLATIONS = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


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


# --- mounting ----------------------------------------------------------------------------
