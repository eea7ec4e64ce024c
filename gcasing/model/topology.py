"""From a closed-loop file's tree and cuts to a base, a platform and legs: a :class:`Robot`.

A closed-loop file (:mod:`gcasing.model.loops`) is a tree with cut loops; the
Grassmann–Cayley analysis (Sec. V of the paper: the legs' governing lines from
serial chains between a base and a platform) needs the mechanism as a base, a
platform and legs. The rules (``docs/closed-loops.md``, "Topology"):

- the *side body* of a loop end is the body carrying its frame, less the cut bodies
  and virtual links above it (:func:`gcasing.verdict.loopsing.cut_joints`): the body that
  cut is idly attached to;
- the *platform* is a body that is a side body of every loop (the first loop's side
  ``a`` when both qualify) and no input link (one that the actuators alone place: a
  crank; :func:`_input_link`), or the one named (``--platform LINK``); the *base* the
  root body, or the one named (``--base LINK``); only the loops closing onto the
  platform from below the base count, the other joints are held where they are;
- the legs: the tree path from the base to the platform (rigid end), then one per
  loop: from the base down to the cut, through it, and up to the platform (the joints
  above the platform-side cut, traversed towards the platform, turned round). A
  ``6d`` cut whose two sides end with the same revolute axis is one revolute at the
  cut (the other one is its duplicate, left out); a ``3d`` cut is a spherical joint
  at the cut point;
- consecutive revolutes whose axes meet in one point merge into a U (two) or an S
  (three); a revolute whose axis goes through the meeting points of the groups on
  both of its sides is a rod's idle spin, left out; a ball at the platform end of a
  leg (three axes, or two and a spin through it) is a spherical end there.

The robot's world is the base frame, its platform frame the platform link's frame,
its reference and home the closed configuration given (every joint value 0 there);
it is built by :func:`gcasing.model.loader.load_description` from a description (one loader).

(Over 600 lines: the base/platform/legs decomposition, the loop groups and the derived
robot's description and task; one concept (the topology of a closed-loop file) whose
parts share private helpers; to be split by issue #25's restructuring.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError
from gcasing.model.loop_parts import Loop
from gcasing.model.loops import LoopModel
from gcasing.model.robot import POSE_COORDINATES, Robot, angles_from_rotation
from gcasing.model.urdf_merge import CONCURRENCY_TOL, _meeting_point

__all__ = [
    "Derived",
    "GcaWalk",
    "LoopGroup",
    "TaskChoice",
    "Topology",
    "TopologyError",
    "derive",
    "find_topology",
    "gca_walk",
    "group_model",
    "loop_groups",
    "pose_of",
    "sub_mechanism",
    "task_choice",
    "task_determined",
]

_PARALLEL_TOL = 1e-9  # |u1 × u2| below this: parallel axes (never concurrent)
_RANK_TOL = 1e-9  # relative singular value: a platform twist direction


class TopologyError(DescriptionError):
    """No base/platform/legs decomposition of a closed-loop file (one line)."""


@dataclass(frozen=True)
class Topology:
    """A base, a platform and the loops that close onto it.

    ``base`` and ``platform`` are link (body frame) names, ``base_joint`` and
    ``platform_joint`` their Pinocchio joint ids (0: the root); ``loops`` the loops
    that give legs; ``ignored`` the other loops with the reason; ``automatic`` when
    the platform was found rather than named; ``alternatives`` other bodies that would
    do as platform; ``point`` the frame whose origin is the platform's reference
    point (the task's x, y, z; default the platform's own origin).
    """

    base: str
    platform: str
    base_joint: int
    platform_joint: int
    loops: tuple[Loop, ...]
    ignored: tuple[str, ...]
    automatic: bool
    alternatives: tuple[str, ...] = ()
    point: str | None = None


@dataclass(frozen=True)
class _Line:
    """One joint of a leg at the closed configuration, in the base frame."""

    name: str
    type: str  # "R", "P" or "S"
    point: FloatArray
    axis: FloatArray
    actuated: bool


@dataclass(frozen=True)
class TaskChoice:
    """Task coordinates read from the platform's twists (see :func:`task_choice`).

    ``moving`` lists every pose coordinate whose rate is not zero over the platform's
    motions; ``aligned`` is true when these are exactly the chosen ones.
    """

    task: tuple[str, ...]
    moving: tuple[str, ...]
    degrees: int

    @property
    def aligned(self) -> bool:
        return self.moving == self.task


@dataclass(frozen=True)
class Derived:
    """The robot of a topology at one closed configuration, and how it was made."""

    robot: Robot
    topology: Topology
    task: TaskChoice
    legs: tuple[str, ...]  # one line per leg: its joints and end
    left_out: tuple[str, ...]  # joints left out, with why
    description: dict[str, Any] = field(repr=False)


# --- the tree ----------------------------------------------------------------------------


def _body_frame(lm: LoopModel, link: str, option: str) -> int:
    import pinocchio as pin

    m = lm.model
    bodies = [str(f.name) for f in m.frames if f.type == pin.FrameType.BODY]
    if link not in bodies:
        from gcasing.model.loops import _suggest

        raise TopologyError(f"{option}: no link {link!r}{_suggest(link, bodies)}", file=lm.path)
    return int(m.getFrameId(link, pin.FrameType.BODY))


def _link_of(lm: LoopModel, joint: int) -> str:
    import pinocchio as pin

    for f in lm.model.frames:
        if f.type == pin.FrameType.BODY and int(f.parentJoint) == joint:
            return str(f.name)
    return str(lm.model.names[joint])


def _ancestors(lm: LoopModel, joint: int) -> list[int]:
    """``joint`` and its ancestors up to the root (0), in that order."""
    out = [joint]
    while out[-1] != 0:
        out.append(int(lm.model.parents[out[-1]]))
    return out


def _below(lm: LoopModel, joint: int, top: int) -> bool:
    """``joint``'s body is ``top``'s or below it."""
    return top in _ancestors(lm, joint)


def _side_body(lm: LoopModel, frame: str, cut: set[str]) -> int:
    body = int(lm.model.frames[lm.frame_ids[frame]].parentJoint)
    while body != 0 and str(lm.model.names[body]) in cut:
        body = int(lm.model.parents[body])
    return body


def _sides(lm: LoopModel, named: int = 0) -> list[tuple[int, int]]:
    """Each loop's side bodies; a ``named`` (platform) body is never a cut body."""
    from gcasing.verdict.loopsing import cut_joints

    cut = cut_joints(lm) - {str(lm.model.names[named])}
    return [(_side_body(lm, x.frame_a, cut), _side_body(lm, x.frame_b, cut)) for x in lm.loops]


def candidates(lm: LoopModel) -> list[str]:
    """The links on one side of a loop (less cut bodies): where a platform can be."""
    out: list[str] = []
    for pair in _sides(lm):
        for body in pair:
            name = _link_of(lm, body)
            if body != 0 and name not in out:
                out.append(name)
    return out


def _input_link(lm: LoopModel, base_joint: int, body: int) -> bool:
    """Whether ``body`` is an input link: every joint that moves between the base and
    it is actuated, so the actuators alone place it (a crank of the planar 5-bar),
    whatever the loops do. The platform is what the loops close onto, the output of
    the mechanism: an input link is never chosen as one (a 5-bar whose tree ends its
    loop on a crank had a derived leg of the motor alone, and a false ``leg``
    singularity at every pose)."""
    moving = _moving(lm, _path(lm, base_joint, body))
    return bool(moving) and all(str(lm.model.names[j]) in lm.actuated for j in moving)


def _common(lm: LoopModel, sides: list[tuple[int, int]], base_joint: int) -> set[int]:
    """The bodies below the base on one side of every loop."""
    common = set(sides[0])
    for pair in sides[1:]:
        common &= set(pair)
    return {b for b in common if b != base_joint and _below(lm, b, base_joint)}


def _refusal(lm: LoopModel, why: str) -> TopologyError:
    return TopologyError(
        f"{why}: name one with --platform LINK; candidate bodies: {', '.join(candidates(lm))}",
        file=lm.path,
    )


def find_topology(
    lm: LoopModel,
    base: str | None = None,
    platform: str | None = None,
    point: str | None = None,
) -> Topology:
    """The base, the platform and the loops that close onto it (module docstring);
    ``point`` a frame fixed to the platform whose origin is its reference point.

    Raises :class:`TopologyError` (one line) when no platform is found or the named
    one does not make legs.
    """
    m = lm.model
    if not lm.loops:
        raise TopologyError(
            "no loop closes onto a platform (its constraints are couplings of joint "
            "values alone, or none)",
            file=lm.path,
        )
    base_joint = 0 if base is None else int(m.frames[_body_frame(lm, base, "--base")].parentJoint)
    base_name = _link_of(lm, 0) if base is None else base
    named = 0
    if platform is not None:
        named = int(m.frames[_body_frame(lm, platform, "--platform")].parentJoint)
    sides = _sides(lm, named)
    automatic = platform is None
    alternatives: list[str] = []
    if platform is None:
        common = _common(lm, sides, base_joint)
        cranks = {b for b in common if _input_link(lm, base_joint, b)}
        if not common - cranks:
            why = "no body is on one side of every loop (no platform)"
            if cranks:
                names = ", ".join(sorted(_link_of(lm, b) for b in cranks))
                why += f"; {names} only follow the actuators (an input link is no platform)"
            raise _refusal(lm, why)
        common -= cranks
        order = [b for b in sides[0] if b in common]
        platform_joint = order[0]
        platform_name = _link_of(lm, platform_joint)
        alternatives = [_link_of(lm, b) for b in order[1:]]
    else:
        frame = _body_frame(lm, platform, "--platform")
        platform_joint = int(m.frames[frame].parentJoint)
        platform_name = platform
    if platform_joint == base_joint or not _below(lm, platform_joint, base_joint):
        raise _refusal(lm, f"platform {platform_name!r} is not below base {base_name!r}")
    used, ignored = [], []
    for loop, (a, b) in zip(lm.loops, sides, strict=True):
        ends = [x for x in (a, b) if _below(lm, x, base_joint)]
        on_platform = [x for x in ends if _below(lm, x, platform_joint)]
        if len(ends) < 2:
            ignored.append(f"{loop.name} (outside the mechanism below {base_name!r})")
        elif len(on_platform) == 2:
            ignored.append(f"{loop.name} (beyond the platform)")
        elif not on_platform:
            raise _refusal(
                lm,
                f"{loop.name} ties {_link_of(lm, a)!r} to {_link_of(lm, b)!r}, not to "
                f"platform {platform_name!r}",
            )
        else:
            used.append(loop)
    if point is not None:
        _point_joints(lm, point, platform_joint, platform_name)
    return Topology(
        base_name,
        platform_name,
        base_joint,
        platform_joint,
        tuple(used),
        tuple(ignored),
        automatic,
        tuple(alternatives),
        point,
    )


def _point_joints(lm: LoopModel, point: str, platform_joint: int, platform: str) -> list[int]:
    """The joints between the platform and the frame ``point`` (none when the frame is
    on the platform): a one-line TopologyError when the frame is not beyond it."""
    import pinocchio as pin

    m = lm.model
    names = [*lm.frame_ids, *(str(f.name) for f in m.frames if f.type != pin.FrameType.JOINT)]
    if point not in names:
        from gcasing.model.loops import _suggest

        raise TopologyError(
            f"platform point: no frame {point!r}{_suggest(point, names)}",
            file=lm.path,
            element="platform_point",
        )
    joint = int(m.frames[_frame_id(lm, point)].parentJoint)
    if not _below(lm, joint, platform_joint):
        raise TopologyError(
            f"platform point {point!r} is not on platform {platform!r}",
            file=lm.path,
            element="platform_point",
        )
    return _path(lm, platform_joint, joint)


# --- independent loop groups -------------------------------------------------------------


@dataclass(frozen=True)
class LoopGroup:
    """Loops that share moving joints, and the body they all hang below.

    ``loops`` the group's loops; ``base`` and ``base_joint`` the lowest body above
    every one of them (the common ancestor of their frames' bodies: a biped's ankle
    group hangs below its tarsus); ``joints`` the moving joints between it and the
    loops' frames (the group's own mechanism)."""

    loops: tuple[Loop, ...]
    base: str
    base_joint: int
    joints: tuple[str, ...]


def _loop_chain(lm: LoopModel, loop: Loop) -> tuple[int, list[int]]:
    """The lowest body above both frames of ``loop``, and the moving joints from it down
    to each frame's body."""
    m = lm.model
    a = int(m.frames[lm.frame_ids[loop.frame_a]].parentJoint)
    b = int(m.frames[lm.frame_ids[loop.frame_b]].parentJoint)
    above_b = _ancestors(lm, b)
    top = next(x for x in _ancestors(lm, a) if x in above_b)
    return top, _moving(lm, _path(lm, top, a)) + _moving(lm, _path(lm, top, b))


def _tied(lm: LoopModel, names: set[str]) -> set[str]:
    """``names`` with every joint a coupling or a multi-joint actuator (a fixed or
    spatial tendon's) ties to them, transitively: joints that cannot move apart, or
    that one actuator drives together."""
    out = set(names)
    while True:
        grown = lm.coupled(out)
        for actuator in lm.actuator_forms:
            driven = {j for j, _ in actuator.joints}
            if len(driven) > 1 and driven & grown:
                grown |= driven
        if grown == out:
            return out
        out = grown


def loop_groups(lm: LoopModel) -> list[LoopGroup]:
    """The independent sub-mechanisms of a closed-loop file: loops whose chains (the
    moving joints from the lowest body above a loop's two frames down to them) share a
    joint, or are tied by a coupling or one actuator (:func:`_tied`: the 2F-85's two
    fingers, coupled by a ``<joint>`` equality and driven by one tendon), are in one
    group (transitively); loops that share none, the two ankles of a biped, are in
    separate groups, each of which can be analysed alone. In file order of their first
    loop. A group's joints include every joint tied to them (held, a coupling would
    lock its partner)."""
    names = lm.model.names
    chains = [_loop_chain(lm, loop) for loop in lm.loops]
    tied = [_tied(lm, {str(names[j]) for j in chain}) for _, chain in chains]
    group = list(range(len(chains)))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i in range(len(chains)):
        for j in range(i):
            if tied[i] & tied[j]:
                group[root(i)] = root(j)
    members: dict[int, list[int]] = {}
    for i in range(len(chains)):
        members.setdefault(root(i), []).append(i)
    out = []
    for indices in members.values():
        tops = [chains[i][0] for i in indices]
        common = _ancestors(lm, tops[0])
        for top in tops[1:]:
            above = _ancestors(lm, top)
            common = [x for x in common if x in above]
        base = common[0]
        joints = {str(names[j]) for i in indices for j in chains[i][1]}
        for top in tops:  # the joints between the group's base and each loop's top
            joints |= {str(names[j]) for j in _moving(lm, _path(lm, base, top))}
        joints = _tied(lm, joints)
        out.append(
            LoopGroup(
                tuple(lm.loops[i] for i in indices),
                _link_of(lm, base),
                base,
                tuple(j for j in lm.joints if j in joints),
            )
        )
    return out


def group_model(lm: LoopModel, group: LoopGroup) -> LoopModel:
    """The mechanism of ``group`` alone (:func:`gcasing.model.loop_actuation.sub_model`):
    its joints less the springs (held rigid, as in a sub-mechanism named with ``--base``:
    :func:`sub_mechanism`), its loops, the file's actuated joints among its joints;
    every other joint held where it is."""
    from gcasing.model.loop_actuation import sub_model

    joints = [j for j in group.joints if j not in lm.springs]
    return sub_model(lm, joints, group.loops, [j for j in lm.actuated if j in joints])


# --- the legs ----------------------------------------------------------------------------


class _Geometry:
    """Joint lines and frame placements at one closed configuration, in the base frame."""

    def __init__(self, lm: LoopModel, topo: Topology, q: FloatArray) -> None:
        import pinocchio as pin

        from gcasing.model.loops import _data_of

        m = lm.model
        # The model's one Data (its nv³ tensors are 0.5 GB at nv = 200), set from q here
        # as every computation sets it: read before any computation at another q.
        self.lm, self.data = lm, _data_of(m)
        self.driven = lm.driven_joints()  # a leg's joint is actuated when a motor moves it
        pin.computeJointJacobians(m, self.data, q)  # WORLD: (v at the origin; ω)
        pin.updateFramePlacements(m, self.data)
        if topo.base == _link_of(lm, 0) and topo.base_joint == 0:
            self.R, self.p = np.eye(3), np.zeros(3)
        else:
            placement = self.data.oMf[m.getFrameId(topo.base, pin.FrameType.BODY)]
            self.R, self.p = placement.rotation.copy(), placement.translation.copy()

    def point(self, world: FloatArray) -> FloatArray:
        return np.asarray(self.R.T @ (world - self.p), dtype=float)

    def frame(self, name: str) -> tuple[FloatArray, FloatArray]:
        """A frame's rotation and origin in the base frame."""
        placement = self.data.oMf[_frame_id(self.lm, name)]
        return self.R.T @ placement.rotation, self.point(placement.translation)

    def platform(self, topo: Topology) -> tuple[FloatArray, FloatArray]:
        """The platform's rotation and reference point in the base frame. A point frame
        beyond the platform must stay on it: every joint between them a revolute whose
        axis passes through the point here (a pin of the cut, idle), else a one-line
        TopologyError."""
        R, p = self.frame(topo.platform)
        if topo.point is None:
            return R, p
        _, point = self.frame(topo.point)
        for j in _point_joints(self.lm, topo.point, topo.platform_joint, topo.platform):
            line = self.line(j, False)
            if line.type != "R" or not _through(
                line, point, CONCURRENCY_TOL * max(_size(self, p), 1e-9)
            ):
                raise TopologyError(
                    f"platform point {topo.point!r} moves on platform {topo.platform!r} "
                    f"(joint {line.name!r} between them does not turn about it)",
                    file=self.lm.path,
                    element="platform_point",
                )
        return R, point

    def line(self, joint: int, reverse: bool) -> _Line:
        m, lm = self.lm.model, self.lm
        name = str(m.names[joint])
        model = m.joints[joint]
        point = self.point(self.data.oMi[joint].translation)
        if model.shortname() == "JointModelSpherical":
            return _Line(name, "S", point, np.zeros(3), name in self.driven)
        if model.nv != 1:
            raise TopologyError(
                f"joint {name!r} ({model.shortname()}) cannot be on a leg: one-coordinate "
                "joints and ball joints only",
                file=lm.path,
            )
        column = np.reshape(self.data.J, (6, -1))[:, model.idx_v]  # a vector when nv = 1
        omega, v = column[3:], column[:3]
        kind, axis = ("R", omega) if float(np.linalg.norm(omega)) > 0.5 else ("P", v)
        axis = self.R.T @ axis
        return _Line(name, kind, point, -axis if reverse else axis, name in self.driven)


def _size(geometry: _Geometry, centre: FloatArray) -> float:
    """The mechanism's size about ``centre``: its farthest joint origin."""
    m = geometry.lm.model
    return max(
        float(np.linalg.norm(geometry.point(geometry.data.oMi[j].translation) - centre))
        for j in range(1, m.njoints)
    )


def _path(lm: LoopModel, top: int, body: int) -> list[int]:
    """The joints from ``top``'s body down to ``body`` (tree order)."""
    chain = _ancestors(lm, body)
    return list(reversed(chain[: chain.index(top)]))


def _moving(lm: LoopModel, path: list[int]) -> list[int]:
    """The joints of ``path`` that move (held ones are rigid, :attr:`LoopModel.held`)."""
    return [j for j in path if str(lm.model.names[j]) in lm.columns]


def _coaxial(a: _Line, b: _Line, tol: float) -> bool:
    if a.type != "R" or b.type != "R":
        return False
    if float(np.linalg.norm(np.cross(a.axis, b.axis))) > _PARALLEL_TOL:
        return False
    gap = b.point - a.point
    return float(np.linalg.norm(gap - (gap @ a.axis) * a.axis)) <= tol


def _through(line: _Line, point: FloatArray, tol: float) -> bool:
    gap = point - line.point
    return float(np.linalg.norm(gap - (gap @ line.axis) * line.axis)) <= tol


def _groups(lines: list[_Line], tol: float) -> list[tuple[list[_Line], FloatArray | None]]:
    """Consecutive passive revolutes meeting in one point (at most three), with that
    point. An actuated revolute is a group of its own: a motor is never merged into a
    passive U or ball (the TALOS-like hip's three motors meet in one point; a U or S
    of the derived robot carries no actuator), it stays an actuated R."""
    out: list[tuple[list[_Line], FloatArray | None]] = []
    for line in lines:
        if (
            line.type == "R"
            and not line.actuated
            and out
            and out[-1][0][-1].type == "R"
            and not any(x.actuated for x in out[-1][0])
            and len(out[-1][0]) < 3
        ):
            group = out[-1][0]
            members = [*group, line]
            axes = np.array([x.axis for x in members])
            independent = (
                float(np.linalg.norm(np.cross(axes[0], axes[1]))) > _PARALLEL_TOL
                if len(members) == 2
                else abs(float(np.linalg.det(axes))) > _PARALLEL_TOL
            )
            if independent:
                meet, miss = _meeting_point(np.array([x.point for x in members]), axes)
                if miss <= tol:
                    out[-1] = (members, meet)
                    continue
        out.append(([line], line.point if line.type == "S" else None))
    return out


def _leg(
    name: str, lines: list[_Line], end_point: FloatArray, spherical: bool, tol: float, file: str
) -> tuple[dict[str, Any], list[str], str]:
    """A leg description from its joint lines (base to platform) and its end (a
    :class:`TopologyError` naming ``file`` when there is none)."""
    left: list[str] = []
    groups = _groups(lines, tol)
    spins: list[FloatArray] = []  # the meeting points a removed spin went through
    for k in range(len(groups) - 1):
        (g1, c1), (g2, c2) = groups[k], groups[k + 1]
        if c1 is None or c2 is None or float(np.linalg.norm(c1 - c2)) <= tol:
            continue
        for group in (g1, g2):
            for line in list(group):
                if len(group) >= 2 and _through(line, c1, tol) and _through(line, c2, tol):
                    group.remove(line)
                    spins += [c1, c2]
                    left.append(f"{line.name} (the idle spin of the rod between two balls)")
    if not spherical and groups:
        group, centre = groups[-1]
        ball = len(group) == 3 or (
            len(group) == 2
            and centre is not None
            and any(float(np.linalg.norm(centre - s)) <= tol for s in spins)
        )
        if centre is not None and (ball or group[0].type == "S"):
            spherical, end_point = True, centre
            groups = groups[:-1]
    # (after the end is known: a ball then a ball at the end, in either order of
    # derivation, e.g. a 3d cut on the base and the rod's top ball on the platform)
    last = groups[-1][0] if groups else []
    centre_of_last = groups[-1][1] if groups else None
    is_ball = (len(last) == 1 and last[0].type == "S") or len(last) == 3
    if spherical and is_ball and centre_of_last is not None:
        # A ball, then the spherical end: a rod between two balls. Its spin about the
        # rod is idle; the ball is a U of two axes across the rod (any two: the leg's
        # wrench is the force along the rod).
        names = "+".join(x.name for x in last)
        rod = end_point - centre_of_last
        if float(np.linalg.norm(rod)) > tol:
            u = rod / np.linalg.norm(rod)
            a = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
            a /= np.linalg.norm(a)
            pair = [_Line(names, "R", centre_of_last, x, False) for x in (a, np.cross(u, a))]
            groups[-1] = (pair, centre_of_last)
            left.append(f"{names}'s spin (the idle spin of the rod between two balls)")
    joints: list[dict[str, Any]] = []
    for group, centre in groups:
        first = group[0]
        entry: dict[str, Any] = {
            "name": "+".join(dict.fromkeys(x.name for x in group)),
            "point": [float(c) for c in (first.point if centre is None else centre)],
        }
        if len(group) == 1 and first.type != "S":
            entry.update(type=first.type, axis=[float(c) for c in first.axis])
        elif len(group) == 2:
            entry.update(type="U", axes=[[float(c) for c in x.axis] for x in group])
        else:
            entry["type"] = "S"
        if first.actuated:
            entry["actuated"] = True
        joints.append(entry)
    if not joints:
        raise TopologyError(f"leg {name!r} has no joint from the base to the platform", file=file)
    summary = (
        f"{name}: {' '.join(str(j['type']) for j in joints)} "
        f"({', '.join(str(j['name']) for j in joints)}), "
        f"{'spherical' if spherical else 'rigid'} end"
    )
    return (
        {
            "name": name,
            "joints": joints,
            "end": "spherical" if spherical else "rigid",
            "attachment": end_point,
        },
        left,
        summary,
    )


# --- task coordinates --------------------------------------------------------------------


def _angle_rates(R: FloatArray) -> FloatArray:
    """``E`` with ``ω = E (ṙx, ṙy, ṙz)`` for ``R = Rz Ry Rx`` (base-frame ω)."""
    _, ry, rz = angles_from_rotation(R)
    cz, sz, cy, sy = np.cos(rz), np.sin(rz), np.cos(ry), np.sin(ry)
    ex = np.array([cz * cy, sz * cy, -sy])  # Rz Ry e_x
    ey = np.array([-sz, cz, 0.0])  # Rz e_y
    return np.column_stack([ex, ey, [0.0, 0.0, 1.0]])


def pose_of(lm: LoopModel, topo: Topology, q: FloatArray) -> FloatArray:
    """The platform pose (x, y, z, rx, ry, rz) in the base frame at ``q``: its
    reference point (:attr:`Topology.point`) and orientation."""
    R, p = _Geometry(lm, topo, q).platform(topo)
    rx, ry, rz = angles_from_rotation(R)
    return np.array([*p, rx, ry, rz])


def _frame_id(lm: LoopModel, name: str) -> int:
    """A loop frame's id, else the body frame's (an MJCF joint frame shares its body's
    name)."""
    import pinocchio as pin

    if name in lm.frame_ids:
        return lm.frame_ids[name]
    return int(lm.model.getFrameId(name, pin.FrameType.BODY))


def sub_mechanism(
    lm: LoopModel, topo: Topology, actuated: Sequence[str] | None = None
) -> LoopModel:
    """The mechanism of ``topo`` alone (:func:`gcasing.model.loop_actuation.sub_model`):
    the joints on its legs (the tree path from the base to the platform, and each counted loop's
    paths to its cut) less the springs (:attr:`LoopModel.springs`: the real robot's
    stiff springs, rigid where they are), its counted loops; every other joint held.
    ``actuated`` (default: the file's actuated joints on the legs)."""
    from gcasing.model.loop_actuation import sub_model

    m = lm.model
    chains = [_path(lm, topo.base_joint, topo.platform_joint)]
    for loop in topo.loops:
        for frame in (loop.frame_a, loop.frame_b):
            body = int(m.frames[lm.frame_ids[frame]].parentJoint)
            top = topo.platform_joint if _below(lm, body, topo.platform_joint) else topo.base_joint
            chains.append(_path(lm, top, body))
    names = lm.coupled(str(m.names[j]) for chain in chains for j in chain)
    # A joint coupled to one of the legs' joints stays free with it: held, it would lock
    # its partner (ToddlerBot's neck yaw follows its motor through a <joint> equality).
    joints = [j for j in lm.joints if j in names and j not in lm.springs]
    chosen = [j for j in lm.actuated if j in joints] if actuated is None else list(actuated)
    return sub_model(lm, joints, topo.loops, chosen)


def _pivots(matrix: FloatArray, count: int, groups: Sequence[Sequence[int]]) -> list[int]:
    """``count`` pivot columns of a column-pivoted QR of ``matrix`` (Businger and Golub
    1965: at each step the column of largest norm orthogonal to those chosen), taken
    from the ``groups`` of columns in turn: a later group only once no column of the
    earlier ones adds a direction (relative norm above ``_RANK_TOL``)."""
    rest = matrix.astype(float).copy()
    floor = _RANK_TOL * float(np.max(np.linalg.norm(rest, axis=0)))
    chosen: list[int] = []
    for group in groups:
        while len(chosen) < count:
            norms = np.linalg.norm(rest, axis=0)
            candidates = [k for k in group if k not in chosen]
            if not candidates:
                break
            k = max(candidates, key=lambda c: float(norms[c]))
            if norms[k] <= floor:
                break
            chosen.append(k)
            u = rest[:, k] / norms[k]
            rest -= np.outer(u, u @ rest)
    return chosen


def _platform_rates(
    lm: LoopModel, topo: Topology, q: FloatArray, scale: float, tol: float = _RANK_TOL
) -> tuple[FloatArray, int]:
    """An orthonormal basis (6 x degrees) of the platform's pose-coordinate rates over
    the mechanism's motions at ``q`` with the actuators free (positions over ``scale``),
    and their number, the platform's degrees of freedom (see :func:`task_choice`);
    ``tol`` the relative rank tolerance of the closure Jacobian and of the rates (the
    session's: raised to a file's printed precision, :attr:`LoopSession.tol`)."""
    import pinocchio as pin

    m = lm.model
    K_all = lm.jacobian(q)
    rows: list[int] = []
    start = 0
    for loop in lm.loops:
        if loop in topo.loops:
            rows.extend(range(start, start + loop.rows))
        start += loop.rows
    below = [
        j
        for j in lm.joints
        if int(m.getJointId(j)) != topo.base_joint
        and _below(lm, int(m.getJointId(j)), topo.base_joint)
    ]
    cols = lm.dofs(below)

    K = (
        lm.scaled(K_all)[np.ix_(np.array(rows, dtype=int), np.array(cols, dtype=int))]
        if rows
        else np.zeros((0, len(cols)))
    )
    from gcasing.verdict.loopsing import _null

    N = _null(K, tol)
    geometry = _Geometry(lm, topo, q)
    fid = _frame_id(lm, topo.platform)
    J = pin.getFrameJacobian(m, geometry.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    J = np.reshape(J, (6, -1))  # a vector when nv = 1
    T = J[:, cols] @ N
    v, omega = geometry.R.T @ T[:3], geometry.R.T @ T[3:]
    R, origin = geometry.frame(topo.platform)
    _, point = geometry.platform(topo)
    v = v + np.cross(omega.T, point - origin).T  # the reference point's velocity
    rates = np.vstack([v / scale, np.linalg.solve(_angle_rates(R), omega)])
    u, s2, _ = np.linalg.svd(rates, full_matrices=False)
    degrees = int(np.sum(s2 > tol * s2[0])) if s2.size and s2[0] > 0 else 0
    if degrees == 0:
        raise TopologyError(
            f"platform {topo.platform!r} does not move with the loops closed", file=lm.path
        )
    basis = u[:, :degrees]  # orthonormal: the platform's coordinate-rate space
    return basis, degrees


def _determines(basis: FloatArray, degrees: int, chosen: Sequence[int]) -> bool:
    """Whether the coordinates ``chosen`` determine the platform's motion: as many as
    its degrees of freedom, their rows of the rate basis independent."""
    return (
        len(chosen) == degrees
        and len(_pivots(basis[list(chosen)].T, degrees, [range(degrees)])) == degrees
    )


def task_determined(
    lm: LoopModel,
    topo: Topology,
    q: FloatArray,
    scale: float,
    task: Sequence[str],
    tol: float = _RANK_TOL,
) -> bool:
    """Whether ``task`` still determines the platform's motion at ``q`` (it can stop
    doing so at a pose: the planar 5-bar's cut point on a leg's serial set, where the
    platform turns about the point while its coordinates stay still)."""
    basis, degrees = _platform_rates(lm, topo, q, scale, tol)
    return _determines(basis, degrees, [POSE_COORDINATES.index(c) for c in task])


def task_choice(
    lm: LoopModel,
    topo: Topology,
    q: FloatArray,
    scale: float,
    wanted: Sequence[str] | None = None,
    tol: float = _RANK_TOL,
) -> TaskChoice:
    """The task coordinates: the platform's pose-coordinate rates over the motions of
    the mechanism below the base with the actuators free (the null space of the
    counted loops' closure Jacobian; idle motions do not move the platform, which is
    no cut body), positions over ``scale``; the independent subset of
    (x, y, z, rx, ry, rz) that spans them, by column-pivoted QR of their basis: the
    rotations first, as many as the platform has rotational freedoms, then the
    translations (a platform turning about a fixed axis gets its angle, not the
    coordinates its origin sweeps; the paper's 3-RPS gets z, rx, ry; a translational
    robot x, y, z); with a reference point named (:attr:`Topology.point`) the
    translations first (the planar 5-bar's cut point gets its two coordinates).
    ``wanted`` (the user's task) is checked instead of chosen: as many coordinates as
    the platform has degrees of freedom, spanning its motions, else a one-line
    :class:`TopologyError`."""
    basis, degrees = _platform_rates(lm, topo, q, scale, tol)
    top = float(np.max(np.abs(basis)))
    moving = [k for k in range(6) if float(np.max(np.abs(basis[k]))) > 1e-9 * top]
    # A named reference point is there for its coordinates: translations first then.
    groups = [(0, 1, 2), (3, 4, 5)] if topo.point is not None else [(3, 4, 5), (0, 1, 2)]
    automatic = sorted(_pivots(basis.T, degrees, groups))
    chosen = automatic
    if wanted is not None:
        chosen = [POSE_COORDINATES.index(c) for c in wanted]
        if not _determines(basis, degrees, chosen):
            names = ", ".join
            raise TopologyError(
                f"task [{names(wanted)}] does not determine the platform's motion: it moves "
                f"with {degrees} degree(s) of freedom here, in "
                f"{names(POSE_COORDINATES[k] for k in moving)} (the automatic choice: "
                f"{names(POSE_COORDINATES[k] for k in automatic)})",
                file=lm.path,
                element="task",
            )
    return TaskChoice(
        tuple(POSE_COORDINATES[k] for k in chosen),
        tuple(POSE_COORDINATES[k] for k in moving),
        degrees,
    )


# --- the robot ---------------------------------------------------------------------------


def derive(
    lm: LoopModel,
    topo: Topology,
    q: FloatArray,
    *,
    length_scale: float | None = None,
    task: Sequence[str] | TaskChoice | None = None,
    rank_tol: float = _RANK_TOL,
) -> Derived:
    """The robot of ``topo`` at the closed configuration ``q`` (reference = home = ``q``),
    built by :func:`gcasing.model.loader.load_description`; ``length_scale`` and ``task`` as given
    (to keep one robot's along a path), else the loader's default and
    :func:`task_choice`'s. A ``task`` of coordinate names is checked against the
    platform's motions at ``q`` (:func:`task_choice`); a :class:`TaskChoice` (the
    walk's first one) is kept as it is. ``rank_tol``: the relative rank tolerance of
    the platform's motions (:func:`task_choice`; the walk's, :class:`GcaWalk`)."""
    from gcasing.model.loader import load_description

    m = lm.model
    geometry = _Geometry(lm, topo, q)
    R_p, p_p = geometry.platform(topo)
    size = _size(geometry, p_p)
    tol = CONCURRENCY_TOL * max(size, 1e-9)

    def local(point: FloatArray) -> list[float]:
        return [float(c) for c in R_p.T @ (point - p_p)]

    legs: list[dict[str, Any]] = []
    left: list[str] = []
    summaries: list[str] = []
    tree = [
        geometry.line(j, False)
        for j in _moving(lm, _path(lm, topo.base_joint, topo.platform_joint))
    ]
    spec, out, summary = _leg(f"{topo.base}-{topo.platform}", tree, p_p, False, tol, lm.path)
    legs.append(spec)
    left += out
    summaries.append(summary)
    used = {x.name for x in tree}
    for loop in topo.loops:
        a = int(m.frames[lm.frame_ids[loop.frame_a]].parentJoint)
        b = int(m.frames[lm.frame_ids[loop.frame_b]].parentJoint)
        up, down = (a, b) if _below(lm, a, topo.platform_joint) else (b, a)
        cut_frame = loop.frame_a if up == a else loop.frame_b
        down_lines = [
            geometry.line(j, False) for j in _moving(lm, _path(lm, topo.base_joint, down))
        ]
        up_lines = [
            geometry.line(j, True)
            for j in reversed(_moving(lm, _path(lm, topo.platform_joint, up)))
        ]
        shared = used & {x.name for x in down_lines}
        if shared:
            raise TopologyError(
                f"{loop.name}: its leg shares joints {', '.join(sorted(shared))} with another "
                "leg (branched legs are not derived)",
                file=lm.path,
            )
        used |= {x.name for x in down_lines + up_lines}
        _, cut_point = geometry.frame(cut_frame)
        lines = list(down_lines)
        if loop.kind == "6d":
            if down_lines and up_lines and _coaxial(down_lines[-1], up_lines[0], tol):
                left.append(
                    f"{up_lines[0].name} (on cut {loop.name}: the same axis as "
                    f"{down_lines[-1].name})"
                )
                up_lines = up_lines[1:]
        else:
            lines.append(_Line(f"{loop.name}_ball", "S", cut_point, np.zeros(3), False))
        lines += up_lines
        spherical = bool(lines and lines[-1].type == "S" and not up_lines)
        end = cut_point if spherical else p_p
        if spherical:
            lines = lines[:-1]
        spec, out, summary = _leg(loop.name, lines, end, spherical, tol, lm.path)
        legs.append(spec)
        left += out
        summaries.append(summary)
    for spec in legs:
        spec["attachment"] = local(np.asarray(spec["attachment"], dtype=float))
    rx, ry, rz = angles_from_rotation(R_p)
    pose = [*map(float, p_p), rx, ry, rz]
    scale = length_scale
    if isinstance(task, TaskChoice):
        choice = task
    else:
        # Positions over the mechanism's size: a rotation about any of its joints then
        # moves the platform point by at most its angle (a tie goes to the rotation).
        choice = task_choice(lm, topo, q, scale or max(size, 1e-9), task, rank_tol)
    description: dict[str, Any] = {
        "gcasing": 1,
        "name": f"{lm.name} ({topo.base} to {topo.platform})",
        "source": f"derived by gcasing.model.topology from {lm.path}",
        "units": "m",
        "task": list(choice.task),
        "home": dict(zip(POSE_COORDINATES, pose, strict=True)),
        "legs": legs,
    }
    if scale is not None:
        description["length_scale"] = scale
    robot = load_description(description, file=f"{lm.path} (derived)")
    return Derived(robot, topo, choice, tuple(summaries), tuple(left), description)


# --- the Grassmann–Cayley analysis along closed configurations ---------------------------


@dataclass(frozen=True)
class GcaPose:
    """The derived robot at one closed configuration and its GCA result there."""

    derived: Derived
    result: Any  # gcasing.verdict.analysis.PoseResult at the robot's home (= this configuration)
    task_determined: bool = True  # the task still determines the platform's motion here


class GcaWalk:
    """The GCA result at closed configurations given one after the other (a walk): the
    robot derived at each (the first one's length scale and task kept, so that det and
    σ ratio compare along the walk), analysed at its home, each verdict oriented after
    the previous one and judged with the first robot's structure (its wrench structure
    and class, read at a regular pose). No assembly is solved: the reference of each
    robot is the configuration itself."""

    def __init__(
        self,
        lm: LoopModel,
        topo: Topology,
        *,
        tol: float,
        reference: FloatArray | None = None,
        task: Sequence[str] | None = None,
    ) -> None:
        """``reference``: the mechanism's own configuration (the mounted one), where the
        length scale, the task and the structure are read and the walk starts, so that
        a pose's numbers do not depend on which pose a command met first. ``task``: the
        user's task coordinates (checked at the first step), else the automatic choice."""
        self.lm = lm
        self.topo = topo
        self.tol = tol
        self.task = None if task is None else tuple(task)
        self.first: _First | None = None
        self._previous: Any = None
        self._last: tuple[FloatArray, GcaPose] | None = None  # the last step's q and pose
        if reference is not None:
            self.step(reference)

    def step(self, q: FloatArray, previous: Any = None) -> GcaPose:
        """The GCA result at ``q``, oriented after ``previous`` (a result of this walk at
        a neighbouring configuration, e.g. a grid neighbour) or by default the last
        assembled one. A step at the last step's configuration (the mounted one, which
        the walk starts from, met again as a command's first pose) is that step's pose:
        derived again and oriented after it, it would be the same."""
        from gcasing.verdict.analysis import Analyzer

        if self._last is not None and previous is None and np.array_equal(self._last[0], q):
            return self._last[1]
        first = self.first
        if first is None:
            derived = derive(self.lm, self.topo, q, task=self.task, rank_tol=self.tol)
        else:
            try:
                derived = derive(
                    self.lm,
                    self.topo,
                    q,
                    length_scale=first.derived.robot.length_scale,
                    task=first.derived.task,
                    rank_tol=self.tol,
                )
            except TopologyError as exc:
                # The robot of the first pose was derived; this pose's is not (its legs
                # meet differently here): no GCA result here, the closure verdict stands.
                from gcasing.verdict.analysis import PoseResult

                why = f"no derived robot at this configuration: {exc.problem}"
                return GcaPose(first.derived, PoseResult({}, "invalid", message=why))
        # The mechanism's structure is read once (Analyzer.structure), on the first robot.
        analyzer = Analyzer(
            derived.robot, tol=self.tol, structure=first.structure if first is not None else None
        )
        assembly = analyzer.kinematics.assemble(derived.robot.home_task())
        result = analyzer.result_of(
            derived.robot.home_task(),
            assembly,
            self._previous if previous is None else previous,
        )
        try:
            determined = first is None or task_determined(
                self.lm, self.topo, q, derived.robot.length_scale, derived.task.task, self.tol
            )
        except TopologyError:  # the platform does not move here: no task determines it
            determined = False
        pose = GcaPose(derived, result, determined)
        if first is None:
            self.first = _First(pose, analyzer.structure)
        if result.status == "assembled":
            self._previous = result
        self._last = (np.array(q, dtype=float), pose)
        return pose


def gca_walk(
    lm: LoopModel,
    topo: Topology,
    configurations: Sequence[FloatArray],
    *,
    tol: float,
    reference: FloatArray | None = None,
    task: Sequence[str] | None = None,
) -> list[GcaPose]:
    """:class:`GcaWalk` along ``configurations`` (from ``reference`` when given)."""
    walk = GcaWalk(lm, topo, tol=tol, reference=reference, task=task)
    return [walk.step(q) for q in configurations]


@dataclass(frozen=True)
class _First:
    pose: GcaPose
    structure: Any

    @property
    def derived(self) -> Derived:
        return self.pose.derived
