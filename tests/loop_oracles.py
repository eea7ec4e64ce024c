"""Closed-form oracles for closed-loop mechanisms: the planar 5-bar and the 4-bar.

Independent of gcasing: plain numpy and the standard library's XML parser (PyYAML only
to read the loop sidecar ``robot.yaml``). The URDF files are those of Gepetto's
example-parallel-robots, read in the convention of its toolbox-parallel-robots (arXiv
2504.04767): the URDF is the tree with each loop cut, the two frames of a cut pair
coincide when the loop is closed (``3d``: their origins; ``6d``: their whole
placements), and a revolute joint on a ``6d`` cut is written twice, once as the last
joint of each side.

Conventions
-----------
- The **plane of motion** has unit normal ``n``, the world direction of the first
  motor's axis at ``q = 0``; every revolute axis on the loop must be parallel to it
  (:func:`fivebar_from_urdf` raises otherwise). In-plane coordinates ``(x, y)`` are
  taken along ``e1, e2`` with ``e1 × e2 = n``; angles are counter-clockwise about
  ``n``; ``cross(a, b) = a_x b_y − a_y b_x``.
- A URDF joint value ``q`` turns everything after it by ``σ q`` in the plane, with
  ``σ = +1`` if the joint's world axis is ``+n`` and ``−1`` if ``−n``.
- Leg ``i`` (``i = 1, 2``): base pivot ``P_i`` (motor axis), elbow ``E_i`` (passive
  axis), cut point ``C`` (origin of the cut frame). Proximal direction
  ``v_i = (E_i − P_i) / l_i`` at planar angle ``θ_i``, distal direction
  ``w_i = (C − E_i) / r_i`` at planar angle ``φ_i``.
- The **assembly branch** is ``sign cross(E2 − E1, C − E1)``: ``+1`` when the cut
  point lies to the left of the line from elbow 1 to elbow 2. One has
  ``cross(E2 − E1, C − E1) = r1 r2 cross(w1, w2)``, so the branch is also the sign of
  the parallel condition (i) of :func:`fivebar_conditions`; the two branches meet on
  the parallel singular set.
- On a ``6d`` cut the two cut joints turn about the same physical axis: only the
  difference of their values is fixed by the closure. The side-A cut joint is set to
  ``cut_a`` (default 0) and the side-B one solved.

Sources of the closed forms
---------------------------
- Circle–circle intersection (two distances from two known points), elementary
  plane geometry: :func:`circle_intersection`.
- Singularities of the 5-bar: Gosselin and Angeles, "Singularity analysis of
  closed-loop kinematic chains", IEEE Trans. Robotics and Automation 6(3):281–290,
  1990 (the planar five-bar example): with ``A θ̇ + B q̇ = 0`` written for the cut
  point, ``B`` (actuators' side) is singular when a leg's proximal and distal links
  are aligned (type I, "serial"), ``A`` when the two distal links are aligned
  (type II, "parallel").
- 4-bar transmission angle and dead points: the law of cosines on the diagonal from
  the output pivot to the crank pin, e.g. Uicker, Pennock and Shigley, *Theory of
  Machines and Mechanisms*, Ch. 2 and 3 (transmission angle, Grashof's law, toggle
  positions).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import yaml

FloatArray = npt.NDArray[np.float64]

ROTATIONAL = ("revolute", "continuous")
KINDS = ("parallel", "serial1", "serial2")


# --------------------------------------------------------------------------- URDF tree


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a URDF: its fixed origin (4×4), unit axis, type and links."""

    name: str
    type: str
    parent: str
    child: str
    origin: FloatArray
    axis: FloatArray


def rotation_rpy(roll: float, pitch: float, yaw: float) -> FloatArray:
    """URDF's ``rpy``: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rotation_axis_angle(axis: FloatArray, angle: float) -> FloatArray:
    """Rodrigues' rotation by ``angle`` about the unit ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def _floats(text: str | None, default: str) -> FloatArray:
    return np.array([float(x) for x in (text or default).split()], dtype=float)


def urdf_joints(path: str | Path) -> dict[str, UrdfJoint]:
    """The joints of the URDF file at ``path``, by name."""
    root = ET.parse(path).getroot()
    joints: dict[str, UrdfJoint] = {}
    for element in root.iter("joint"):
        origin = element.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), "0 0 0")
        rpy = _floats(None if origin is None else origin.get("rpy"), "0 0 0")
        axis_element = element.find("axis")
        axis = _floats(None if axis_element is None else axis_element.get("xyz"), "1 0 0")
        placement = np.eye(4)
        placement[:3, :3] = rotation_rpy(*rpy)
        placement[:3, 3] = xyz
        parent, child = element.find("parent"), element.find("child")
        if parent is None or child is None:
            raise ValueError(f"{path}: joint {element.get('name')!r} lacks a parent or child")
        norm = float(np.linalg.norm(axis))
        joints[element.get("name", "")] = UrdfJoint(
            name=element.get("name", ""),
            type=element.get("type", ""),
            parent=parent.get("link", ""),
            child=child.get("link", ""),
            origin=placement,
            axis=axis / norm if norm > 0 else axis,
        )
    return joints


def urdf_placements(
    joints: Mapping[str, UrdfJoint], q: Mapping[str, float]
) -> dict[str, FloatArray]:
    """World placements (4×4) of every link and every joint frame at joint values ``q``.

    A joint's frame is its child link's frame, after the joint's motion (the frame
    Pinocchio gives a joint); joints missing from ``q`` are at 0; the root link is
    at the identity.
    """
    by_child = {j.child: j for j in joints.values()}
    placements: dict[str, FloatArray] = {}

    def link(name: str) -> FloatArray:
        if name in placements:
            return placements[name]
        joint = by_child.get(name)
        if joint is None:
            placements[name] = np.eye(4)
            return placements[name]
        motion = np.eye(4)
        value = float(q.get(joint.name, 0.0))
        if joint.type in ROTATIONAL:
            motion[:3, :3] = rotation_axis_angle(joint.axis, value)
        elif joint.type == "prismatic":
            motion[:3, 3] = joint.axis * value
        placements[name] = link(joint.parent) @ joint.origin @ motion
        return placements[name]

    for joint in joints.values():
        placements[joint.name] = link(joint.child)
    return placements


def _path_to_root(joints: Mapping[str, UrdfJoint], frame: str) -> list[UrdfJoint]:
    """Joints from the root link to the frame ``frame`` (a joint or a link name)."""
    by_child = {j.child: j for j in joints.values()}
    link = joints[frame].child if frame in joints else frame
    if link not in by_child and link not in {j.parent for j in joints.values()}:
        raise ValueError(f"no joint or link named {frame!r}")
    path: list[UrdfJoint] = []
    while link in by_child:
        path.append(by_child[link])
        link = by_child[link].parent
    return path[::-1]


# --------------------------------------------------------------------------- plane


def cross2(a: FloatArray, b: FloatArray) -> float:
    """``a_x b_y − a_y b_x``."""
    return float(a[0] * b[1] - a[1] * b[0])


def _direction(angle: float) -> FloatArray:
    return np.array([math.cos(angle), math.sin(angle)])


def _angle(vector: FloatArray) -> float:
    return math.atan2(float(vector[1]), float(vector[0]))


def _wrap(angle: float) -> float:
    """``angle`` brought into [−π, π)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def circle_intersection(
    c1: FloatArray, r1: float, c2: FloatArray, r2: float, side: int, *, tol: float = 1e-12
) -> FloatArray:
    """The point ``X`` with ``|X − c1| = r1``, ``|X − c2| = r2`` on ``side`` of ``c1 → c2``.

    ``side = +1`` picks ``cross(c2 − c1, X − c1) ≥ 0``. With ``D = |c2 − c1|``,
    ``a = (r1² − r2² + D²) / (2D)`` and ``h² = r1² − a²``:
    ``X = c1 + a e + side h e⊥`` (``e`` the unit of ``c2 − c1``, ``e⊥`` it turned by
    +90°). A ``h²`` in ``[−tol r1², 0)`` (tangent circles, to rounding) is taken as 0.

    Raises
    ------
    ValueError
        When the circles do not meet (or are concentric).
    """
    delta = np.asarray(c2, dtype=float) - np.asarray(c1, dtype=float)
    dist = float(np.hypot(*delta))
    if dist == 0.0:
        raise ValueError("concentric circles")
    a = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist)
    h2 = r1 * r1 - a * a
    if h2 < -tol * r1 * r1:
        raise ValueError(f"circles do not meet (h² = {h2:.3g})")
    e = delta / dist
    e_perp = np.array([-e[1], e[0]])
    return (
        np.asarray(c1, dtype=float)
        + a * e
        + (1 if side >= 0 else -1) * math.sqrt(max(h2, 0.0)) * e_perp
    )


# --------------------------------------------------------------------------- 5-bar


@dataclass(frozen=True)
class FiveBarLeg:
    """One leg of a planar 5-bar, in the plane's coordinates (see module docstring).

    ``motor``, ``elbow``, ``tip`` are URDF joint names (``tip`` the leg's copy of the
    cut revolute, or None); ``signs`` their ``σ``; ``theta0``/``phi0`` the planar
    angles of the proximal/distal link at ``q = 0``; ``frame`` the cut frame.
    """

    motor: str
    elbow: str
    tip: str | None
    frame: str
    pivot: FloatArray
    proximal: float
    distal: float
    signs: tuple[int, int, int]
    theta0: float
    phi0: float

    @property
    def joints(self) -> tuple[str, ...]:
        """The leg's joint names, base to cut."""
        return (self.motor, self.elbow) + (() if self.tip is None else (self.tip,))


@dataclass(frozen=True)
class FiveBar:
    """A planar 5-bar read from a URDF (:func:`fivebar_from_urdf`).

    ``normal``, ``e1``, ``e2``: the plane (world). ``legs``: leg 1 ends at
    ``loop[0]``, leg 2 at ``loop[1]``. ``cut_type``: ``"3d"`` or ``"6d"``.
    ``cut_twist``: the planar angle ``μ`` with ``R0_A R0_B^T = Rot_n(μ)`` for the cut
    frames' orientations at ``q = 0``. ``other_joints``: movable joints off the loop
    (returned at 0).
    """

    path: str
    normal: FloatArray
    e1: FloatArray
    e2: FloatArray
    loop: tuple[str, str]
    cut_type: str
    legs: tuple[FiveBarLeg, FiveBarLeg]
    cut_twist: float
    other_joints: tuple[str, ...]


def _sidecar(path: Path) -> tuple[tuple[str, str], str, tuple[str, str]]:
    sidecar = path.with_name("robot.yaml")
    data = yaml.safe_load(sidecar.read_text())
    loops, types, motors = data["closed_loop"], data["type"], data["name_mot"]
    if len(loops) != 1 or len(motors) != 2:
        raise ValueError(f"{sidecar}: not one loop and two motors")
    return (str(loops[0][0]), str(loops[0][1])), str(types[0]), (str(motors[0]), str(motors[1]))


def fivebar_from_urdf(
    path: str | Path,
    *,
    loop: tuple[str, str] | None = None,
    cut_type: str | None = None,
    motors: tuple[str, str] | None = None,
    tol: float = 1e-9,
) -> FiveBar:
    """Read a planar 5-bar from a cut-loop URDF.

    ``loop``, ``cut_type`` and ``motors`` default to the sidecar ``robot.yaml`` beside
    the file (``closed_loop``, ``type``, ``name_mot``). Each side of the cut is the
    path from the root to its cut frame; leg ``i`` is the side holding a motor. A leg
    must be: the motor at the base, one passive elbow, and optionally a tip revolute
    whose axis passes through the cut point (the duplicated cut revolute). ``tol``
    (metres, and on unit vectors) bounds parallelism and coincidence at ``q = 0``.

    Raises
    ------
    ValueError
        Axes not parallel, a leg not of that shape, cut points at different heights
        along the normal (the loop could never close), or a ``6d`` cut with no
        revolute about which to close the orientation.
    """
    path = Path(path)
    if loop is None or cut_type is None or motors is None:
        side_loop, side_type, side_motors = _sidecar(path)
        loop, cut_type, motors = loop or side_loop, cut_type or side_type, motors or side_motors
    joints = urdf_joints(path)
    zero = urdf_placements(joints, {})
    sides = [_path_to_root(joints, frame) for frame in loop]
    # Order the motors by the side they sit on.
    ordered: list[str] = []
    for side, frame in zip(sides, loop, strict=True):
        on_side = [m for m in motors if m in {j.name for j in side}]
        if len(on_side) != 1:
            raise ValueError(f"{path}: the side ending at {frame!r} holds motors {on_side}")
        ordered.append(on_side[0])

    def world_axis(joint: UrdfJoint) -> FloatArray:
        return zero[joint.name][:3, :3] @ joint.axis

    def axis_point(joint: UrdfJoint) -> FloatArray:
        return zero[joint.name][:3, 3]

    first_motor = joints[ordered[0]]
    normal = world_axis(first_motor)
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    e1 = np.cross(helper, normal)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)

    def planar(point: FloatArray) -> FloatArray:
        return np.array([point @ e1, point @ e2])

    legs: list[FiveBarLeg] = []
    for side, frame, motor in zip(sides, loop, ordered, strict=True):
        movable = [j for j in side if j.type != "fixed"]
        for joint in movable:
            if joint.type not in ROTATIONAL:
                raise ValueError(f"{path}: joint {joint.name!r} is {joint.type}, not revolute")
            if np.linalg.norm(np.cross(world_axis(joint), normal)) > tol:
                raise ValueError(
                    f"{path}: joint {joint.name!r} axis {world_axis(joint)} not parallel to "
                    f"{ordered[0]!r} axis {normal}: not a planar mechanism"
                )
        if not movable or movable[0].name != motor:
            raise ValueError(f"{path}: motor {motor!r} is not the base joint of its leg")
        cut_point = zero[frame][:3, 3]
        tip: UrdfJoint | None = None
        if len(movable) == 3 and np.linalg.norm(planar(axis_point(movable[2]) - cut_point)) <= tol:
            tip = movable[2]
        if len(movable) != (2 if tip is None else 3):
            raise ValueError(
                f"{path}: leg to {frame!r} has joints {[j.name for j in movable]}, "
                "not motor, elbow (and a tip revolute on the cut point)"
            )
        base, elbow = planar(axis_point(movable[0])), planar(axis_point(movable[1]))
        tip_point = planar(cut_point)
        signs = tuple(int(np.sign(world_axis(j) @ normal)) for j in movable) + (
            (1,) if tip is None else ()
        )
        legs.append(
            FiveBarLeg(
                motor=motor,
                elbow=movable[1].name,
                tip=None if tip is None else tip.name,
                frame=frame,
                pivot=base,
                proximal=float(np.linalg.norm(elbow - base)),
                distal=float(np.linalg.norm(tip_point - elbow)),
                signs=(signs[0], signs[1], signs[2]),
                theta0=_angle(elbow - base),
                phi0=_angle(tip_point - elbow),
            )
        )
    height_gap = float((zero[loop[0]][:3, 3] - zero[loop[1]][:3, 3]) @ normal)
    if abs(height_gap) > tol:
        raise ValueError(f"{path}: cut points {height_gap:.6g} m apart along the normal")
    relative = zero[loop[0]][:3, :3] @ zero[loop[1]][:3, :3].T
    twist = 0.0
    if cut_type == "6d":
        if np.linalg.norm(relative @ normal - normal) > tol:
            raise ValueError(
                f"{path}: cut frames' orientations differ by more than a turn about n"
            )
        if legs[0].tip is None and legs[1].tip is None:
            raise ValueError(f"{path}: 6d cut without a revolute on the cut")
        turned = relative @ e1
        twist = math.atan2(float(turned @ e2), float(turned @ e1))
    on_loop = {name for leg in legs for name in leg.joints}
    others = tuple(j.name for j in joints.values() if j.type != "fixed" and j.name not in on_loop)
    return FiveBar(
        path=str(path),
        normal=normal,
        e1=e1,
        e2=e2,
        loop=(loop[0], loop[1]),
        cut_type=cut_type,
        legs=(legs[0], legs[1]),
        cut_twist=twist,
        other_joints=others,
    )


@dataclass(frozen=True)
class FiveBarState:
    """Planar points of a 5-bar: pivots ``P``, elbows ``E``, each leg's cut point ``C``."""

    pivots: tuple[FloatArray, FloatArray]
    elbows: tuple[FloatArray, FloatArray]
    tips: tuple[FloatArray, FloatArray]


def fivebar_state(bar: FiveBar, angles: Mapping[str, float]) -> FiveBarState:
    """Planar FK of both legs from URDF joint values (missing joints at 0)."""
    elbows, tips = [], []
    for leg in bar.legs:
        turn_motor = leg.signs[0] * float(angles.get(leg.motor, 0.0))
        turn_elbow = leg.signs[1] * float(angles.get(leg.elbow, 0.0))
        elbow = leg.pivot + leg.proximal * _direction(leg.theta0 + turn_motor)
        elbows.append(elbow)
        tips.append(elbow + leg.distal * _direction(leg.phi0 + turn_motor + turn_elbow))
    pivots = (bar.legs[0].pivot, bar.legs[1].pivot)
    return FiveBarState(pivots, (elbows[0], elbows[1]), (tips[0], tips[1]))


def _configuration(
    bar: FiveBar, elbows: tuple[FloatArray, FloatArray], cut: FloatArray, cut_a: float
) -> dict[str, float]:
    """URDF joint values putting the elbows at ``elbows`` and both tips at ``cut``."""
    values: dict[str, float] = dict.fromkeys(bar.other_joints, 0.0)
    turns = []
    for leg, elbow in zip(bar.legs, elbows, strict=True):
        theta = _angle(elbow - leg.pivot)
        phi = _angle(cut - elbow)
        values[leg.motor] = _wrap(leg.signs[0] * (theta - leg.theta0))
        values[leg.elbow] = _wrap(leg.signs[1] * ((phi - leg.phi0) - (theta - leg.theta0)))
        turns.append(phi - leg.phi0)
    leg_a, leg_b = bar.legs
    if bar.cut_type == "6d":
        # Rot(turn_A + σ_A q_A) R0_A = Rot(turn_B + σ_B q_B) R0_B, R0_A R0_B^T = Rot(μ).
        if leg_a.tip is not None and leg_b.tip is not None:
            values[leg_a.tip] = cut_a
            total_b = turns[0] + leg_a.signs[2] * cut_a + bar.cut_twist - turns[1]
            values[leg_b.tip] = _wrap(leg_b.signs[2] * total_b)
        elif leg_b.tip is not None:
            values[leg_b.tip] = _wrap(leg_b.signs[2] * (turns[0] + bar.cut_twist - turns[1]))
        elif leg_a.tip is not None:
            values[leg_a.tip] = _wrap(leg_a.signs[2] * (turns[1] - bar.cut_twist - turns[0]))
    else:
        for leg in bar.legs:
            if leg.tip is not None:
                values[leg.tip] = 0.0
    return values


def fivebar_closed_configuration(
    bar: FiveBar, mot1: float, mot2: float, branch: int = +1, *, cut_a: float = 0.0
) -> dict[str, float]:
    """The closed configuration at actuator values ``mot1``, ``mot2`` (URDF, radians).

    The cut point is where the circles of radius ``r_i`` about the elbows ``E_i``
    meet (:func:`circle_intersection`), on the side ``branch`` of ``E1 → E2`` (see the
    module docstring). Returns every movable joint of the URDF tree, by name: the
    motors as given (wrapped to [−π, π)), elbows and cut joints solved, joints off the
    loop at 0. ``mot1``/``mot2`` are the motors of ``bar.legs[0]``/``[1]``.

    Raises
    ------
    ValueError
        When the distal links cannot reach each other's end (no assembly).
    """
    leg1, leg2 = bar.legs
    state = fivebar_state(bar, {leg1.motor: mot1, leg2.motor: mot2})
    e1, e2 = state.elbows
    cut = circle_intersection(e1, leg1.distal, e2, leg2.distal, branch)
    return _configuration(bar, (e1, e2), cut, cut_a)


def fivebar_conditions(bar: FiveBar, angles: Mapping[str, float]) -> tuple[float, float, float]:
    """Signed singularity conditions of the 5-bar at URDF joint values ``angles``.

    ``(cross(w1, w2), cross(v1, w1), cross(v2, w2))``: (i) the sine of the angle
    between the distal links (0 on the parallel, type II set: distal links aligned;
    its sign is the assembly branch), (ii)/(iii) the sine of the angle between
    proximal and distal link of leg 1/leg 2 (0 on the serial, type I set: the leg
    stretched or folded). Gosselin and Angeles 1990 (module docstring), five-bar
    example. Each leg's own joint values give its links, so the values are meaningful
    on closed configurations.
    """
    state = fivebar_state(bar, angles)
    v = [
        (e - p) / leg.proximal
        for e, p, leg in zip(state.elbows, state.pivots, bar.legs, strict=True)
    ]
    w = [
        (c - e) / leg.distal for c, e, leg in zip(state.tips, state.elbows, bar.legs, strict=True)
    ]
    return cross2(w[0], w[1]), cross2(v[0], w[0]), cross2(v[1], w[1])


def _actuators(bar: FiveBar, elbows: tuple[FloatArray, FloatArray]) -> tuple[float, float]:
    """Motor values (URDF) putting the elbows at ``elbows``."""
    values = [
        _wrap(leg.signs[0] * (_angle(elbow - leg.pivot) - leg.theta0))
        for leg, elbow in zip(bar.legs, elbows, strict=True)
    ]
    return values[0], values[1]


def _branch_of(elbows: tuple[FloatArray, FloatArray], cut: FloatArray) -> int:
    return 1 if cross2(elbows[1] - elbows[0], cut - elbows[0]) >= 0 else -1


def _place(
    bar: FiveBar, kind: str, t: float, d: float, branch: int, folded: bool, solution: int
) -> tuple[float, float]:
    """Actuators of a configuration ``d`` (radians) off the set ``kind`` at parameter ``t``.

    parallel: ``w1 = (cos t, sin t)``, ``w2 = ∓Rot(−branch d) w1`` (``−`` for the distal
    links on either side of the cut point, ``+`` with ``folded``), so
    ``cross(w1, w2) = branch sin d`` (resp. ``−branch sin d``, folded). The elbows
    ``E2 = E1 + r1 w1 − r2 w2`` and ``E1`` on the circles about ``P1`` (radius ``l1``)
    and ``P2 − (r1 w1 − r2 w2)`` (``l2``), side ``solution``.
    serialK: leg K's proximal direction ``v = (cos t, sin t)``, its distal
    ``w = ±Rot(d) v`` (``−`` with ``folded``): condition ``±sin d``; the other elbow on
    the circles about its pivot and about the cut point, the side (``solution``
    first) whose assembly branch is ``branch``.
    """
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r} not one of {KINDS}")
    leg1, leg2 = bar.legs
    if kind == "parallel":
        w1 = _direction(t)
        w2 = (1.0 if folded else -1.0) * _direction(t - branch * d)
        reach = leg1.distal * w1 - leg2.distal * w2
        e1 = circle_intersection(
            leg1.pivot, leg1.proximal, leg2.pivot - reach, leg2.proximal, solution
        )
        elbows = (e1, e1 + reach)
        cut = e1 + leg1.distal * w1
        if d != 0.0 and _branch_of(elbows, cut) != branch:
            raise ValueError("internal: parallel offset on the wrong branch")
        return _actuators(bar, elbows)
    own, other = (0, 1) if kind == "serial1" else (1, 0)
    leg, far = bar.legs[own], bar.legs[other]
    v = _direction(t)
    w = (-1.0 if folded else 1.0) * _direction(t + d)
    elbow = leg.pivot + leg.proximal * v
    cut = elbow + leg.distal * w
    for side in (solution, -solution):
        far_elbow = circle_intersection(far.pivot, far.proximal, cut, far.distal, side)
        elbows = (elbow, far_elbow) if own == 0 else (far_elbow, elbow)
        if _branch_of(elbows, cut) == branch:
            return _actuators(bar, elbows)
    raise ValueError(f"no {kind} point on branch {branch} at t = {t}")


def fivebar_singular_actuators(
    bar: FiveBar,
    kind: str,
    t: float,
    branch: int = +1,
    *,
    folded: bool = False,
    solution: int = +1,
) -> tuple[float, float]:
    """Actuators ``(mot1, mot2)`` of a point of the singular set ``kind`` at parameter ``t``.

    ``kind``: ``"parallel"`` (distal links aligned; ``t`` the planar angle of ``w1``),
    ``"serial1"``/``"serial2"`` (leg 1/2 stretched, or folded with ``folded``; ``t``
    the planar angle of that leg's proximal link). ``fivebar_closed_configuration``
    of the result on ``branch`` is that point. ``folded`` picks the set's other
    component, ``solution`` (±1) the other of the two auxiliary circle intersections
    (see ``_place``). Raises ValueError where the set has no point at ``t`` (links
    cannot reach, or, serial, no such point on ``branch``).
    """
    return _place(bar, kind, t, 0.0, branch, folded, solution)


def fivebar_offset(
    bar: FiveBar,
    kind: str,
    t: float,
    d: float,
    branch: int = +1,
    *,
    folded: bool = False,
    solution: int = +1,
) -> tuple[float, float]:
    """Actuators of the configuration turned ``d`` (radians) off the set ``kind`` at ``t``.

    The angle whose sine is the vanishing condition is set to ``d`` (parallel: between
    the distal links; serial: between the leg's proximal and distal links), so that
    condition of ``fivebar_closed_configuration(bar, *result, branch)`` is ``± sin d``
    exactly, the sign fixed by ``kind``, ``branch`` and ``folded``. Same parameters
    and errors as :func:`fivebar_singular_actuators`; at ``d = 0`` the two agree.
    """
    return _place(bar, kind, t, d, branch, folded, solution)


# --------------------------------------------------------------------------- 4-bar


@dataclass(frozen=True)
class FourBar:
    """A planar 4-bar by its lengths: ground ``O2 O4``, crank ``O2 A``, coupler ``A B``,
    rocker ``O4 B``. The input angle ``θ`` is the crank's angle from ``O2 → O4``; the
    output angle ``ψ`` the rocker's (``O4 → B``), from the same direction.
    """

    ground: float
    crank: float
    coupler: float
    rocker: float


def fourbar_from_fivebar(bar: FiveBar, mot1: float) -> tuple[FourBar, float]:
    """The 4-bar left when ``mot1`` is locked, driven by ``mot2``.

    Ground ``P2 → E1`` (elbow 1 fixed), crank proximal 2, coupler distal 2, rocker
    distal 1. Returns the 4-bar and the offset ``θ = σ2 mot2 + offset`` (radians)
    between ``mot2`` and the input angle. Its transmission angle is the angle between
    the distal links, so its dead points are the 5-bar's parallel set at that ``mot1``.
    """
    leg1, leg2 = bar.legs
    e1 = fivebar_state(bar, {leg1.motor: mot1}).elbows[0]
    ground = e1 - leg2.pivot
    offset = leg2.theta0 - _angle(ground)
    four = FourBar(float(np.hypot(*ground)), leg2.proximal, leg2.distal, leg1.distal)
    return four, offset


def _diagonal(bar: FourBar, theta: float) -> float:
    """``|O4 A|`` at input angle ``θ``: ``f² = a² + b² − 2ab cos θ`` (law of cosines)."""
    a, b = bar.ground, bar.crank
    return math.sqrt(max(a * a + b * b - 2.0 * a * b * math.cos(theta), 0.0))


def fourbar_transmission(bar: FourBar, theta: float) -> float:
    """The transmission angle ``μ`` ∈ [0, π] between coupler and rocker at input ``θ``.

    ``cos μ = (c² + d² − f²) / (2cd)``, ``f`` the diagonal (:func:`_diagonal`), the
    same on both assembly branches (Uicker, Pennock, Shigley, transmission angle).
    ``μ`` = 0 or π at a dead point. Raises ValueError when the 4-bar does not close.
    """
    c, d = bar.coupler, bar.rocker
    f = _diagonal(bar, theta)
    cos_mu = (c * c + d * d - f * f) / (2.0 * c * d)
    if abs(cos_mu) > 1.0 + 1e-12:
        raise ValueError(f"the 4-bar does not close at θ = {theta}")
    return math.acos(min(max(cos_mu, -1.0), 1.0))


def fourbar_output(bar: FourBar, theta: float, branch: int = +1) -> float:
    """The output angle ``ψ`` at input ``θ``: ``B`` on the circles about ``A`` (radius
    ``c``) and ``O4`` (radius ``d``), on side ``branch`` of ``A → O4``."""
    crank_pin = bar.crank * _direction(theta)
    pivot = np.array([bar.ground, 0.0])
    joint = circle_intersection(crank_pin, bar.coupler, pivot, bar.rocker, branch)
    return _angle(joint - pivot)


def fourbar_dead_points(bar: FourBar) -> FloatArray:
    """Input angles in [−π, π) at which ``μ`` = 0 or π, sorted (may be empty).

    There ``f = c + d`` or ``f = |c − d|``, so ``cos θ = (a² + b² − f²) / (2ab)``: each
    of the two values of ``f`` with ``|cos θ| ≤ 1`` gives ``±θ``. A Grashof linkage
    whose crank is the shortest link has none (:func:`fourbar_grashof`).
    """
    a, b, c, d = bar.ground, bar.crank, bar.coupler, bar.rocker
    angles: list[float] = []
    for f in (c + d, abs(c - d)):
        cos_theta = (a * a + b * b - f * f) / (2.0 * a * b)
        if abs(cos_theta) <= 1.0:
            theta = math.acos(cos_theta)
            angles.extend({_wrap(theta), _wrap(-theta)})
    return np.array(sorted(angles))


def fourbar_grashof(bar: FourBar) -> bool:
    """Grashof's condition ``s + l ≤ p + q`` (shortest plus longest link)."""
    lengths = sorted((bar.ground, bar.crank, bar.coupler, bar.rocker))
    return lengths[0] + lengths[3] <= lengths[1] + lengths[2]
