"""URDF files read into a tree of joints: the XML checked, parsed by yourdfpy, cached.

:func:`_read_tree` turns a URDF file into a :class:`_UrdfTree` (its links, and what
gcasing needs of each joint: type, parent and child links, origin, axis, mimic, limits),
after checking the XML and the joint attributes yourdfpy reads without checking
(:func:`_check_elements`: names, types, links, every number finite); the tree is cached
by path and modification stamp, as legs share files. A file that cannot be read raises
:class:`_ReadError`, which the caller turns into a one-line error naming the
description's element (:mod:`gcasing.model.urdf`); the closed-loop reader checks its
URDF with :func:`_check_elements` too (:mod:`gcasing.model.loop_urdf`).
"""

from __future__ import annotations

import contextlib
import functools
import io
import logging
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError
from gcasing.io import inputs
from gcasing.model.robot import JointType

_MOVABLE = {"revolute": JointType.R, "continuous": JointType.R, "prismatic": JointType.P}
_LISTED_NAMES = 8  # names listed in a "not found" message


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


_Lookup = Callable[[str, list[Any]], _UrdfJoint]
"""Finds a joint of the chain by name, or raises BrokenReferenceError at a YAML path."""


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


def _names(names: Sequence[str]) -> str:
    shown = ", ".join(names[:_LISTED_NAMES])
    if len(names) > _LISTED_NAMES:
        shown += f", ... ({len(names)} in all)"
    return shown or "none"
