"""A URDF closed-loop file read by Pinocchio: the checked tree, its closing frames, mimics.

:func:`_build_urdf` checks the XML (its elements and numbers, the tree and its size:
:func:`check_urdf_tree`, at most :data:`MAX_LINKS` links and :data:`MAX_VELOCITIES`
velocity coordinates) before Pinocchio builds the model, urdfdom's console output
folded into the error line. Without a sidecar, the loops are onshape-to-robot's
``closing_NAME_1`` / ``closing_NAME_2`` frames (:func:`closing_loops`) and the actuated
joints the ``<transmission>`` joints; a ``<mimic>`` joint is a coupling
(:func:`mimic_couplings`). The sidecar form is :mod:`gcasing.model.sidecar`.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from gcasing.errors import BrokenReferenceError, DescriptionError
from gcasing.io import inputs
from gcasing.model.loop_parts import Coupling, Loop
from gcasing.model.loops import _suggest
from gcasing.model.xml_numbers import _URDF_NUMBERS, _check_numbers

__all__ = ["MAX_LINKS", "MAX_VELOCITIES", "check_urdf_tree", "closing_loops"]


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
            f"{MAX_VELOCITIES} (loop_urdf.MAX_VELOCITIES)",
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
