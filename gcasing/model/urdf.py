"""Legs taken from URDF files.

A leg's ``urdf:`` block names a URDF file and two of its links, ``base_link``
(fixed to the leg's mount) and ``tip_link`` (at the far body). The serial chain
of URDF joints between them, posed at the block's ``configuration``, becomes the
leg's joints; that pose is the reference configuration of the model, where
every gcasing joint value is zero.

URDF joints map to gcasing joints by type, never by Pinocchio's coordinate
counts (a ``continuous`` joint has two configuration coordinates in Pinocchio's
own URDF parser, but it is one revolute here):

============== ==========================================================
URDF type      gcasing
============== ==========================================================
``revolute``   R (or one axis of a merged U or S)
``continuous`` R (or one axis of a merged U or S)
``prismatic``  P
``fixed``      folded into the placement of the next joint
``floating``   :class:`~gcasing.errors.UnsupportedJointError`
``planar``     :class:`~gcasing.errors.UnsupportedJointError`
any ``mimic``  :class:`~gcasing.errors.UnsupportedJointError`
============== ==========================================================

Only the joints of the chain are converted; the rest of the file is not checked
beyond being a URDF tree.

Each joint's point is the origin of its URDF joint frame and its axis the URDF
axis turned into the leg's mount frame (the world for ``mount: base``, the
platform frame for ``mount: platform``), where the block's ``placement`` puts
``base_link``. URDF lengths are in metres; they are converted to the
description's unit. ``configuration`` values are URDF joint values (rad, or m
for a prismatic joint), as in an SRDF.

The file is parsed with yourdfpy (imported only when a URDF leg is loaded) into a
checked, cached tree (:mod:`gcasing.model.urdf_tree`); revolutes a ``merge`` entry names
become one U or S joint (:mod:`gcasing.model.urdf_merge`).
"""

from __future__ import annotations

import functools
import importlib.metadata
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import (
    BranchError,
    BrokenReferenceError,
    DescriptionError,
    InvalidValueError,
    RefusedPathError,
    UnsupportedJointError,
    URDFChainError,
    did_you_mean,
)
from gcasing.io import inputs
from gcasing.model.robot import Branch, Joint, Leg, rotation_from_pose
from gcasing.model.source import _Source
from gcasing.model.urdf_merge import _Merge, _merged_joint, _merges
from gcasing.model.urdf_tree import (
    _MOVABLE,
    _Lookup,
    _names,
    _read_tree,
    _ReadError,
    _UrdfJoint,
    _UrdfTree,
)

__all__ = ["EXAMPLE_ROBOT_DATA", "leg_from_urdf"]

EXAMPLE_ROBOT_DATA = "example-robot-data:"
"""Prefix of a ``file`` found below example-robot-data's ``share/example-robot-data/robots``."""


_URDF_TYPES = frozenset({"revolute", "continuous", "prismatic", "fixed", "floating", "planar"})
_UNSUPPORTED = frozenset({"floating", "planar"})
_LIMIT_SLACK = 1e-12  # configuration values may exceed the URDF limits by rounding only
_QUOTED = 200  # characters of a file name shown in a message


# --- reading -----------------------------------------------------------------------------


_ERD_ROBOTS = "share/example-robot-data/robots/"


@functools.cache
def _example_robot_data_dir() -> Path | None:
    """example-robot-data's ``robots`` folder, found from the distribution's file list."""
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for file in distribution.files or ():
        posix = file.as_posix()
        index = posix.find(_ERD_ROBOTS)
        if index >= 0:
            return Path(str(distribution.locate_file(posix[: index + len(_ERD_ROBOTS)])))
    return None


def _resolve(source: _Source, spec: str, base_dir: Path, at: list[Any]) -> Path:
    """The file a ``file`` value names, or BrokenReferenceError."""
    if spec.startswith(EXAMPLE_ROBOT_DATA):
        relative = spec[len(EXAMPLE_ROBOT_DATA) :].lstrip("/")
        robots = _example_robot_data_dir()
        if robots is None:
            raise source.error(
                BrokenReferenceError,
                f"URDF file {_quoted(spec)} not found: example-robot-data is not installed",
                at,
            )
        path = robots / relative
    else:
        try:
            path = inputs.referenced(
                spec, file=source.file, key="file", what="URDF file", folder=base_dir
            )
        except RefusedPathError as exc:
            raise source.error(RefusedPathError, f"URDF {exc.problem}", at) from None
    try:
        found = path.is_file()
    except OSError as exc:  # a name too long for the file system
        raise source.error(
            BrokenReferenceError, f"URDF file {_quoted(spec)} cannot be read ({exc.strerror})", at
        ) from None
    if not found:
        raise source.error(
            BrokenReferenceError, f"URDF file {_quoted(spec)} not found (looked for {path})", at
        )
    return path


def _quoted(text: str) -> str:
    """``text`` quoted for a message, a long one cut."""
    return repr(text) if len(text) <= _QUOTED else repr(text[: _QUOTED - 3]) + "..."


# --- geometry ----------------------------------------------------------------------------


def _rotation(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k))


def _rpy(rpy: FloatArray) -> FloatArray:
    """URDF roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    return rotation_from_pose(np.concatenate([np.zeros(3), rpy]))


# --- the leg -----------------------------------------------------------------------------


def _suggest(name: str, candidates: Sequence[str]) -> str:
    hint = did_you_mean(name, candidates)
    return f"{hint} " if hint else ""


def leg_from_urdf(
    source: _Source, raw: dict[str, Any], path: list[Any], base_dir: Path, reference: FloatArray
) -> tuple[Leg, FloatArray]:
    """Build a leg from the ``urdf:`` block of a leg description.

    Parameters
    ----------
    source
        The description being loaded (for data, line numbers and error messages).
    raw
        The leg's mapping; its ``urdf`` block has passed the JSON Schema.
    path
        Path of the leg in the description, e.g. ``["legs", 2]``.
    base_dir
        Folder against which a relative ``file`` is resolved.
    reference
        Shape (6,): the platform pose of the reference configuration (x, y, z, rx,
        ry, rz), used to express the default attachment in the far body's frame.

    Returns
    -------
    Leg
        One branch, named after the leg, with every joint shared; joint values
        are zero at the block's ``configuration``.
    FloatArray
        Shape (3,): where the chain posed at ``configuration`` puts the point of
        ``tip_link`` that meets the far body (``tip_point``), in the mount frame. The
        loader checks that it is the attachment (the leg closes at the reference).

    Raises
    ------
    gcasing.errors.BrokenReferenceError
        The URDF file, a link or a joint named in the block does not exist (or
        the joint is not on the chain).
    gcasing.errors.DescriptionError
        The URDF file cannot be parsed.
    gcasing.errors.URDFChainError
        ``tip_link`` is not below ``base_link``.
    gcasing.errors.UnsupportedJointError
        The chain holds a floating, planar or mimic joint.
    gcasing.errors.InvalidValueError
        A configuration value, actuated joint or merge is unusable (e.g. the
        merged axes do not meet in one point).
    """
    at = [*path, "urdf"]
    block: dict[str, Any] = raw["urdf"]
    spec: str = block["file"]
    label = f"URDF {_quoted(spec)}"
    file = _resolve(source, spec, base_dir, [*at, "file"])
    try:
        tree = _read_tree(file)
    except _ReadError as exc:
        raise source.error(DescriptionError, f"{label} {exc}", [*at, "file"]) from None

    base, tip = block["base_link"], block["tip_link"]
    _check_links(source, tree, base, tip, label, at)
    chain = _chain(source, tree, base, tip, label, [*at, "tip_link"])
    movable = [j for j in chain if j.type != "fixed"]
    movable_names = [j.name for j in movable]
    chain_joint = _lookup(source, tree, chain, base, tip, label)
    values = _configuration(source, block, chain_joint, label, [*at, "configuration"])
    merges = _merges(source, block, chain_joint, movable_names, label, [*at, "merge"])
    merged = {member: m for m in merges for member in m.members}
    actuated = _actuated(source, block, chain_joint, merged, label, at)
    lines, tip_point, extent = _posed(source, block, chain, values, label, at)
    joints = _leg_joints(source, movable, merged, actuated, lines, extent, label, at)
    if not joints:
        raise source.error(
            BranchError,
            f"a leg needs at least one joint: {label} has only fixed joints from {base!r} "
            f"to {tip!r}",
            at,
        )
    leg = _urdf_leg(source, raw, path, joints, tip_point, reference, f"{spec}, {base} to {tip}")
    return leg, tip_point


def _check_links(
    source: _Source, tree: _UrdfTree, base: str, tip: str, label: str, at: list[Any]
) -> None:
    """``base_link`` and ``tip_link`` are links of the file, or BrokenReferenceError."""
    for key, link in (("base_link", base), ("tip_link", tip)):
        if link not in tree.links:
            raise source.error(
                BrokenReferenceError,
                f"no link {link!r} in {label} ({_suggest(link, tree.links)}"
                f"links: {_names(tree.links)})",
                [*at, key],
            )


def _lookup(
    source: _Source,
    tree: _UrdfTree,
    chain: list[_UrdfJoint],
    base: str,
    tip: str,
    label: str,
) -> _Lookup:
    """The lookup of a joint of ``chain`` by name (a joint of the file off the chain, or
    of no such name, is a BrokenReferenceError at the YAML path given)."""
    on_chain = {j.name: j for j in chain}

    def chain_joint(name: str, where: list[Any]) -> _UrdfJoint:
        if name in on_chain:
            return on_chain[name]
        if name in tree.joints:
            raise source.error(
                BrokenReferenceError,
                f"joint {name!r} of {label} is not on the chain from {base!r} to {tip!r} "
                f"(its joints: {_names([j.name for j in chain])})",
                where,
            )
        raise source.error(
            BrokenReferenceError,
            f"no joint {name!r} in {label} ({_suggest(name, list(tree.joints))}"
            f"joints from {base!r} to {tip!r}: {_names([j.name for j in chain])})",
            where,
        )

    return chain_joint


def _actuated(
    source: _Source,
    block: dict[str, Any],
    chain_joint: _Lookup,
    merged: dict[str, _Merge],
    label: str,
    at: list[Any],
) -> set[str]:
    """The block's ``actuated`` joints, each a movable joint of the chain, not merged."""
    actuated: set[str] = set()
    for i, name in enumerate(block.get("actuated", [])):
        where = [*at, "actuated", i]
        joint = chain_joint(name, where)
        if joint.type == "fixed":
            raise source.error(
                InvalidValueError,
                f"joint {name!r} of {label} is fixed: it cannot be actuated",
                where,
            )
        if name in merged:
            raise source.error(
                InvalidValueError,
                f"joint {name!r} of {label} is merged into {merged[name].name!r}: "
                "set 'actuated' on the merge instead",
                where,
            )
        actuated.add(name)
    return actuated


def _posed(
    source: _Source,
    block: dict[str, Any],
    chain: list[_UrdfJoint],
    values: dict[str, float],
    label: str,
    at: list[Any],
) -> tuple[dict[str, tuple[FloatArray, FloatArray]], FloatArray, float]:
    """The chain posed at the configuration ``values``, in the mount frame and the file's
    unit: each movable joint's (point, axis), the point of ``tip_link`` that meets the
    far body, and the leg's extent (its farthest point from ``base_link``)."""
    scale = 1000.0 if source.data.get("units") == "mm" else 1.0
    placement = block.get("placement", {})
    frame = np.eye(4)
    frame[:3, :3] = _rpy(source.vector(placement.get("rpy", [0, 0, 0]), [*at, "placement", "rpy"]))
    frame[:3, 3] = source.vector(
        placement.get("position", [0, 0, 0]), [*at, "placement", "position"]
    )
    origin = frame[:3, 3].copy()
    lines: dict[str, tuple[FloatArray, FloatArray]] = {}
    for joint in chain:
        step = np.array(joint.origin)
        step[:3, 3] *= scale
        frame = frame @ step
        if joint.type == "fixed":
            continue
        norm = float(np.linalg.norm(joint.axis))
        if norm == 0.0:
            raise source.error(
                InvalidValueError, f"joint {joint.name!r} of {label} has a zero axis", at
            )
        local = joint.axis / norm
        lines[joint.name] = (frame[:3, 3].copy(), frame[:3, :3] @ local)
        motion = np.eye(4)
        if joint.type == "prismatic":
            motion[:3, 3] = values.get(joint.name, 0.0) * scale * local
        else:
            motion[:3, :3] = _rotation(local, values.get(joint.name, 0.0))
        frame = frame @ motion
    # The point of tip_link that meets the far body (its origin unless tip_point says).
    tip_local = source.vector(block.get("tip_point", [0, 0, 0]), [*at, "tip_point"])
    tip_point = frame[:3, :3] @ (tip_local * scale) + frame[:3, 3]
    extent = max(
        [float(np.linalg.norm(p - origin)) for p, _ in lines.values()]
        + [float(np.linalg.norm(tip_point - origin))]
    )
    return lines, tip_point, extent


def _leg_joints(
    source: _Source,
    movable: list[_UrdfJoint],
    merged: dict[str, _Merge],
    actuated: set[str],
    lines: dict[str, tuple[FloatArray, FloatArray]],
    extent: float,
    label: str,
    at: list[Any],
) -> list[Joint]:
    """The leg's joints: one per movable URDF joint at its posed line, and one per merge
    at its first member's place."""
    line = source.line(at)
    joints: list[Joint] = []
    for joint in movable:
        if joint.name not in merged:
            point, axis = lines[joint.name]
            joints.append(
                Joint(
                    name=joint.name,
                    type=_MOVABLE[joint.type],
                    point=point,
                    axes=axis[np.newaxis, :],
                    actuated=joint.name in actuated,
                    line=line,
                )
            )
        elif merged[joint.name].members[0] == joint.name:
            joints.append(_merged_joint(source, merged[joint.name], lines, extent, label))
    return joints


def _urdf_leg(
    source: _Source,
    raw: dict[str, Any],
    path: list[Any],
    joints: list[Joint],
    tip_point: FloatArray,
    reference: FloatArray,
    origin: str,
) -> Leg:
    """The leg of ``joints``: one branch attached at ``raw``'s ``attachment``, else where
    the chain puts ``tip_point`` (in the far body's frame at the ``reference`` pose)."""
    R_ref, p_ref = rotation_from_pose(reference), reference[:3]
    mount = raw.get("mount", "base")
    if "attachment" in raw:
        attachment = source.vector(raw["attachment"], [*path, "attachment"])
    elif mount == "base":
        attachment = R_ref.T @ (tip_point - p_ref)  # platform frame
    else:
        attachment = R_ref @ tip_point + p_ref  # world frame
    branch = Branch(
        name=raw["name"],
        joints=(),
        attachment=np.asarray(attachment, dtype=float),
        spherical_end=raw.get("end", "rigid") == "spherical",
        line=source.line(path),
    )
    return Leg(
        name=raw["name"],
        joints=tuple(joints),
        branches=(branch,),
        mount=mount,
        source=raw.get("source") or origin,
        line=source.line(path),
        mode=raw.get("mode"),
    )


def _chain(
    source: _Source, tree: _UrdfTree, base: str, tip: str, label: str, at: list[Any]
) -> list[_UrdfJoint]:
    """The URDF joints from ``base`` down to ``tip``, checked; raise URDFChainError if none."""
    walk: list[_UrdfJoint] = []
    link, seen = tip, {tip}
    while link != base:
        name = tree.parent_joint.get(link)
        if name is None:
            why = (
                f"{tip!r} is the root link"
                if link == tip
                else f"going up from {tip!r} reaches the root link {link!r} without meeting "
                f"{base!r}"
            )
            raise source.error(
                URDFChainError, f"{label} is not a chain from {base!r} to {tip!r}: {why}", at
            )
        joint = tree.joints[name]
        walk.append(joint)
        link = joint.parent
        if link in seen:
            raise source.error(
                URDFChainError,
                f"{label} is not a chain from {base!r} to {tip!r}: its joints form a loop "
                f"through link {link!r}",
                at,
            )
        seen.add(link)
    chain = walk[::-1]
    for joint in chain:
        if joint.type in _UNSUPPORTED:
            raise source.error(
                UnsupportedJointError,
                f"joint {joint.name!r} of {label} is {joint.type}: gcasing models revolute, "
                "continuous, prismatic and fixed URDF joints",
                at[:-1],
            )
        if joint.type not in _URDF_TYPES:
            raise source.error(
                DescriptionError,
                f"joint {joint.name!r} of {label} has type {joint.type!r}, which is not a URDF "
                f"joint type ({', '.join(sorted(_URDF_TYPES))})",
                at[:-1],
            )
        if joint.mimic is not None:
            raise source.error(
                UnsupportedJointError,
                f"joint {joint.name!r} of {label} mimics {joint.mimic!r}: coupled joints are "
                "not supported",
                at[:-1],
            )
    return chain


def _configuration(
    source: _Source,
    block: dict[str, Any],
    chain_joint: _Lookup,
    label: str,
    at: list[Any],
) -> dict[str, float]:
    """The ``configuration`` values, checked against the chain and the URDF limits."""
    values: dict[str, float] = {}
    for name, value in block.get("configuration", {}).items():
        where = [*at, name]
        joint = chain_joint(name, where)
        if joint.type == "fixed":
            raise source.error(
                InvalidValueError, f"joint {name!r} of {label} is fixed: it takes no value", where
            )
        number = source.number(value, where)
        low, high = joint.lower, joint.upper
        if (
            joint.type != "continuous"
            and low is not None
            and high is not None
            and low <= high
            and not low - _LIMIT_SLACK <= number <= high + _LIMIT_SLACK
        ):
            raise source.error(
                InvalidValueError,
                f"value {number:g} of joint {name!r} is outside its limits [{low:g}, {high:g}] "
                f"in {label}",
                where,
            )
        values[name] = number
    return values
