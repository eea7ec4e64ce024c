"""The legs of a closed-loop file's topology as lines: joints at the closed configuration.

:class:`_Geometry` places every joint of a :class:`~gcasing.model.loops.LoopModel` at a
closed configuration, in the base frame (each a :class:`_Line`: point, axis, type);
:func:`_leg` turns one leg's lines into the description of a gcasing leg
(``docs/closed-loops.md``, "Topology"): consecutive revolutes whose axes meet in one
point merge into a U or an S (:func:`_groups`, within ``CONCURRENCY_TOL`` of the
mechanism's size), a revolute through the meeting points on both its sides is a rod's
idle spin (left out), and a ball at the platform end is a spherical end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import LoopModel
from gcasing.model.topology import (
    Topology,
    TopologyError,
    _frame_id,
    _link_of,
    _point_joints,
)
from gcasing.model.urdf_merge import CONCURRENCY_TOL, _meeting_point

_PARALLEL_TOL = 1e-9  # |u1 × u2| below this: parallel axes (never concurrent)


@dataclass(frozen=True)
class _Line:
    """One joint of a leg at the closed configuration, in the base frame."""

    name: str
    type: str  # "R", "P" or "S"
    point: FloatArray
    axis: FloatArray
    actuated: bool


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
