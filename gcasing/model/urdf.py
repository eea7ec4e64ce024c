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

The file is parsed with yourdfpy (imported only when a URDF leg is loaded).
"""

from __future__ import annotations

import contextlib
import functools
import importlib.metadata
import io
import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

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
from gcasing.model.robot import Branch, Joint, JointType, Leg, rotation_from_pose

if TYPE_CHECKING:
    from gcasing.model.loader import _Source

__all__ = ["CONCURRENCY_TOL", "EXAMPLE_ROBOT_DATA", "leg_from_urdf"]

EXAMPLE_ROBOT_DATA = "example-robot-data:"
"""Prefix of a ``file`` found below example-robot-data's ``share/example-robot-data/robots``."""

CONCURRENCY_TOL = 1e-6
"""Merged revolute axes must meet within this fraction of the leg's size."""

_ERD_ROBOTS = "share/example-robot-data/robots/"
_MOVABLE = {"revolute": JointType.R, "continuous": JointType.R, "prismatic": JointType.P}
_URDF_TYPES = frozenset({"revolute", "continuous", "prismatic", "fixed", "floating", "planar"})
_UNSUPPORTED = frozenset({"floating", "planar"})
_PARALLEL_TOL = 1e-9  # |u1 × u2| (U) or |det(u1, u2, u3)| (S) below this: degenerate merge
_LIMIT_SLACK = 1e-12  # configuration values may exceed the URDF limits by rounding only
_LISTED_NAMES = 8  # names listed in a "not found" message
_QUOTED = 200  # characters of a file name shown in a message
# The numbers of a URDF joint that gcasing reads, each checked by gcasing.io.inputs.number
# (limits are only compared with configuration values: any finite one will do, and some
# files write -1e16 for "none").
_NUMBERS = (
    ("origin", "xyz", inputs.MAX_MAGNITUDE),
    ("origin", "rpy", inputs.MAX_MAGNITUDE),
    ("axis", "xyz", inputs.MAX_MAGNITUDE),
    ("limit", "lower", math.inf),
    ("limit", "upper", math.inf),
)


_Lookup = Callable[[str, list[Any]], "_UrdfJoint"]
"""Finds a joint of the chain by name, or raises BrokenReferenceError at a YAML path."""


class _ReadError(Exception):
    """The URDF file cannot be turned into a tree (message: what is wrong with it)."""


@dataclass(frozen=True)
class _UrdfJoint:
    """What gcasing needs of one URDF joint (lengths in metres)."""

    name: str
    type: str
    parent: str
    child: str
    origin: FloatArray  # (4, 4): parent link frame -> joint frame
    axis: FloatArray  # (3,): in the joint frame, as written (not normalised)
    mimic: str | None
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class _UrdfTree:
    """Links and joints of a URDF file, with the parent joint of every child link."""

    links: tuple[str, ...]
    joints: dict[str, _UrdfJoint]
    parent_joint: dict[str, str]


@dataclass(frozen=True)
class _Merge:
    """A ``merge`` entry, checked."""

    name: str
    type: JointType
    members: tuple[str, ...]
    actuated: bool
    path: list[Any]


# --- reading -----------------------------------------------------------------------------


@contextlib.contextmanager
def _silenced(logger_name: str) -> Iterator[None]:
    """Drop the records of one logger for the duration (yourdfpy logs parse failures)."""
    logger = logging.getLogger(logger_name)
    was_disabled = logger.disabled
    logger.disabled = True
    try:
        yield
    finally:
        logger.disabled = was_disabled


def _check_elements(data: bytes) -> None:
    """Check the XML and the attributes yourdfpy reads without checking them."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise _ReadError(f"is not valid XML ({exc})") from None
    if root.tag != "robot":
        raise _ReadError(f"is not a URDF: its root element is <{root.tag}>, not <robot>")
    if not root.get("name"):
        raise _ReadError("is not a URDF: <robot> has no name")
    for k, link in enumerate(root.findall("link"), start=1):
        if not link.get("name"):
            raise _ReadError(f"is not a URDF: link #{k} has no name")
    for k, joint in enumerate(root.findall("joint"), start=1):
        name = joint.get("name")
        if not name:
            raise _ReadError(f"is not a URDF: joint #{k} has no name")
        if not joint.get("type"):
            raise _ReadError(f"is not a URDF: joint {name!r} has no type")
        for end in ("parent", "child"):
            element = joint.find(end)
            if element is None or not element.get("link"):
                raise _ReadError(f"is not a URDF: joint {name!r} has no <{end} link=...>")
        for tag, attribute, bound in _NUMBERS:
            element = joint.find(tag)
            text = None if element is None else element.get(attribute)
            if text is not None:
                for word in text.split():
                    try:
                        inputs.number(word, f"joint {name!r}, <{tag} {attribute}>", bound=bound)
                    except ValueError as exc:
                        raise _ReadError(f"has an unusable number: {exc}") from None


def _vector3(value: Any, what: str) -> FloatArray:
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise _ReadError(f"is not a URDF: {what} must be three finite numbers")
    return array


def _tree_from_bytes(data: bytes) -> _UrdfTree:
    """Parse URDF text with yourdfpy."""
    _check_elements(data)
    import yourdfpy

    try:
        with _silenced("yourdfpy.urdf"):
            urdf = yourdfpy.URDF.load(
                io.BytesIO(data),
                load_meshes=False,
                build_scene_graph=False,
                load_collision_meshes=False,
                build_collision_scene_graph=False,
            )
    except (ValueError, KeyError, AttributeError, TypeError, IndexError) as exc:
        raise _ReadError(f"cannot be read ({type(exc).__name__}: {exc})") from None
    links = tuple(str(link.name) for link in urdf.robot.links)
    joints: dict[str, _UrdfJoint] = {}
    parent_joint: dict[str, str] = {}
    for raw in urdf.robot.joints:
        name = str(raw.name)
        if name in joints:
            raise _ReadError(f"is not a URDF: two joints are named {name!r}")
        origin = np.eye(4) if raw.origin is None else np.array(raw.origin, dtype=float)
        if origin.shape != (4, 4) or not np.all(np.isfinite(origin)):
            raise _ReadError(f"is not a URDF: the origin of joint {name!r} is not finite")
        axis = _vector3([1.0, 0.0, 0.0] if raw.axis is None else raw.axis, f"axis of {name!r}")
        limit = raw.limit
        joint = _UrdfJoint(
            name=name,
            type=str(raw.type),
            parent=str(raw.parent),
            child=str(raw.child),
            origin=origin,
            axis=axis,
            mimic=None if raw.mimic is None else str(raw.mimic.joint),
            lower=None if limit is None or limit.lower is None else float(limit.lower),
            upper=None if limit is None or limit.upper is None else float(limit.upper),
        )
        if joint.child in parent_joint:
            raise _ReadError(
                f"is not a tree: link {joint.child!r} is the child of joints "
                f"{parent_joint[joint.child]!r} and {name!r}"
            )
        joints[name] = joint
        parent_joint[joint.child] = name
    for array in (j.origin for j in joints.values()):
        array.setflags(write=False)
    return _UrdfTree(links=links, joints=joints, parent_joint=parent_joint)


@functools.lru_cache(maxsize=32)
def _cached_tree(path: str, mtime_ns: int, size: int) -> _UrdfTree:
    """The tree of a file, cached by path and modification stamp (legs share files)."""
    del mtime_ns, size  # only part of the cache key
    try:
        text = inputs.read_text(path, what="URDF file")  # bounded, like every input file
    except DescriptionError as exc:
        raise _ReadError(exc.problem) from None
    return _tree_from_bytes(text.encode("utf-8"))


def _read_tree(path: Path) -> _UrdfTree:
    try:
        stat = path.stat()
    except OSError as exc:
        raise _ReadError(f"cannot be read ({exc.strerror})") from None
    return _cached_tree(str(path), stat.st_mtime_ns, stat.st_size)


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


def _meeting_point(points: FloatArray, axes: FloatArray) -> tuple[FloatArray, float]:
    """Point nearest (least squares) to the lines, and the largest distance to one of them."""
    projectors = [np.eye(3) - np.outer(u, u) for u in axes]
    lhs = np.sum(projectors, axis=0)
    rhs = np.sum([P @ p for P, p in zip(projectors, points, strict=True)], axis=0)
    centre = np.asarray(np.linalg.solve(lhs, rhs), dtype=float)
    miss = max(
        float(np.linalg.norm(P @ (centre - p))) for P, p in zip(projectors, points, strict=True)
    )
    return centre, miss


# --- the leg -----------------------------------------------------------------------------


def _names(names: Sequence[str]) -> str:
    shown = ", ".join(names[:_LISTED_NAMES])
    if len(names) > _LISTED_NAMES:
        shown += f", ... ({len(names)} in all)"
    return shown or "none"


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
    for key, link in (("base_link", base), ("tip_link", tip)):
        if link not in tree.links:
            raise source.error(
                BrokenReferenceError,
                f"no link {link!r} in {label} ({_suggest(link, tree.links)}"
                f"links: {_names(tree.links)})",
                [*at, key],
            )
    chain = _chain(source, tree, base, tip, label, [*at, "tip_link"])
    on_chain = {j.name: j for j in chain}
    movable = [j for j in chain if j.type != "fixed"]
    movable_names = [j.name for j in movable]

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

    values = _configuration(source, block, chain_joint, label, [*at, "configuration"])
    merges = _merges(source, block, chain_joint, movable_names, label, [*at, "merge"])
    merged = {member: m for m in merges for member in m.members}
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

    # Pose the chain at the configuration, in the mount frame and the file's unit.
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
    if not joints:
        raise source.error(
            BranchError,
            f"a leg needs at least one joint: {label} has only fixed joints from {base!r} "
            f"to {tip!r}",
            at,
        )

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
    leg = Leg(
        name=raw["name"],
        joints=tuple(joints),
        branches=(branch,),
        mount=mount,
        source=raw.get("source") or f"{spec}, {base} to {tip}",
        line=source.line(path),
        mode=raw.get("mode"),
    )
    return leg, tip_point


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


def _merges(
    source: _Source,
    block: dict[str, Any],
    chain_joint: _Lookup,
    movable: list[str],
    label: str,
    at: list[Any],
) -> list[_Merge]:
    """The ``merge`` entries, checked for membership, type and order (not yet geometry)."""
    merges: list[_Merge] = []
    taken: dict[str, str] = {}
    for k, entry in enumerate(block.get("merge", [])):
        where = [*at, k]
        kind = JointType(entry["type"])
        members = tuple(entry["joints"])
        count = 2 if kind is JointType.U else 3
        if len(members) != count:
            raise source.error(
                InvalidValueError,
                f"{'an S' if kind is JointType.S else 'a U'} merges {count} revolute joints, "
                f"got {len(members)}: {', '.join(members)} of {label}",
                [*where, "joints"],
            )
        for i, name in enumerate(members):
            joint = chain_joint(name, [*where, "joints", i])
            if _MOVABLE.get(joint.type) is not JointType.R:
                raise source.error(
                    InvalidValueError,
                    f"joint {name!r} of {label} is {joint.type}: only revolute joints merge "
                    f"into a {kind}",
                    [*where, "joints", i],
                )
            if name in taken:
                raise source.error(
                    InvalidValueError,
                    f"joint {name!r} of {label} is already merged into {taken[name]!r}",
                    [*where, "joints", i],
                )
            taken[name] = entry["name"]
        first = movable.index(members[0])
        if list(members) != movable[first : first + count]:
            raise source.error(
                InvalidValueError,
                f"joints {', '.join(members)} of {label} are not consecutive along the chain, "
                f"listed from base to tip (its moving joints: {_names(movable)})",
                [*where, "joints"],
            )
        merges.append(
            _Merge(entry["name"], kind, members, bool(entry.get("actuated", False)), where)
        )
    return merges


def _merged_joint(
    source: _Source,
    merge: _Merge,
    lines: dict[str, tuple[FloatArray, FloatArray]],
    extent: float,
    label: str,
) -> Joint:
    """The U or S joint of a merge whose revolute axes meet in one point."""
    points = np.array([lines[name][0] for name in merge.members])
    axes = np.array([lines[name][1] for name in merge.members])
    members = ", ".join(repr(name) for name in merge.members)
    if merge.type is JointType.U:
        degenerate = float(np.linalg.norm(np.cross(axes[0], axes[1]))) < _PARALLEL_TOL
        shape, article = "are parallel", "a U"
    else:
        degenerate = abs(float(np.linalg.det(axes))) < _PARALLEL_TOL
        shape, article = "have coplanar directions", "an S"
    if degenerate:
        raise source.error(
            InvalidValueError,
            f"the axes of joints {members} of {label} {shape} at the reference: they do "
            f"not make {article}",
            merge.path,
        )
    centre, miss = _meeting_point(points, axes)
    tolerance = CONCURRENCY_TOL * (extent or 1.0)
    if miss > tolerance:
        units = source.data.get("units", "m")
        if merge.type is JointType.U:
            normal = np.cross(axes[0], axes[1])
            gap = abs(float((points[1] - points[0]) @ normal)) / float(np.linalg.norm(normal))
            how = f"they are {gap:.3g} {units} apart"
        else:
            how = f"one passes {miss:.3g} {units} from the point nearest to all three"
        raise source.error(
            InvalidValueError,
            f"the axes of joints {members} of {label} do not meet in one point: {how} "
            f"(tolerance {tolerance:.3g} {units} from a common point)",
            merge.path,
        )
    return Joint(
        name=merge.name,
        type=merge.type,
        point=centre,
        axes=axes if merge.type is JointType.U else np.zeros((0, 3)),
        actuated=merge.actuated,
        line=source.line(merge.path),
    )
