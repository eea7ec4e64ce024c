"""The gcasing robot of a closed-loop file's topology: :func:`derive`.

From a :class:`~gcasing.model.topology.Topology` and a closed configuration, the legs
(the tree path from the base to the platform, then one per loop through its cut:
:func:`_loop_leg`; each by :func:`gcasing.model.topology_legs._leg`), the platform
pose and the task (:func:`gcasing.model.topology_task.task_choice`) make a robot
description, loaded by :func:`gcasing.model.loader.load_description`
(:class:`Derived`: the robot and how it was derived).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loop_parts import Loop
from gcasing.model.loops import LoopModel
from gcasing.model.robot import POSE_COORDINATES, Robot, angles_from_rotation
from gcasing.model.topology import Topology, TopologyError, _below, _moving, _path
from gcasing.model.topology_legs import _coaxial, _Geometry, _leg, _Line, _size
from gcasing.model.topology_task import _RANK_TOL, TaskChoice, task_choice
from gcasing.model.urdf_merge import CONCURRENCY_TOL

__all__ = ["Derived", "derive"]


@dataclass(frozen=True)
class Derived:
    """The robot of a topology at one closed configuration, and how it was made."""

    robot: Robot
    topology: Topology
    task: TaskChoice
    legs: tuple[str, ...]  # one line per leg: its joints and end
    left_out: tuple[str, ...]  # joints left out, with why
    description: dict[str, Any] = field(repr=False)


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
        spec, out, summary = _loop_leg(lm, topo, geometry, loop, used, tol, p_p)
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


def _loop_leg(
    lm: LoopModel,
    topo: Topology,
    geometry: _Geometry,
    loop: Loop,
    used: set[str],
    tol: float,
    p_p: FloatArray,
) -> tuple[dict[str, Any], list[str], str]:
    """The leg of ``loop``: from the base down to the cut, through it, and up to the
    platform (module docstring of :mod:`gcasing.model.topology`); its description, the
    joints left out, and its summary. ``used`` (the joints of the legs so far) gains
    its joints; a leg sharing one is refused (branched legs are not derived)."""
    m = lm.model
    left: list[str] = []
    a = int(m.frames[lm.frame_ids[loop.frame_a]].parentJoint)
    b = int(m.frames[lm.frame_ids[loop.frame_b]].parentJoint)
    up, down = (a, b) if _below(lm, a, topo.platform_joint) else (b, a)
    cut_frame = loop.frame_a if up == a else loop.frame_b
    down_lines = [geometry.line(j, False) for j in _moving(lm, _path(lm, topo.base_joint, down))]
    up_lines = [
        geometry.line(j, True) for j in reversed(_moving(lm, _path(lm, topo.platform_joint, up)))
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
                f"{up_lines[0].name} (on cut {loop.name}: the same axis as {down_lines[-1].name})"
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
    return spec, left + out, summary
