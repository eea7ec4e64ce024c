"""Robot description files (YAML; legs may come from URDF) → :class:`~gcasing.model.robot.Robot`.

The format is documented in ``docs/robot-format.md`` and fixed by the JSON
Schema shipped as ``gcasing/schemas/robot.schema.json``. Files are read by
:mod:`gcasing.io.inputs` (composed for line numbers, then constructed); every
problem raises a :class:`~gcasing.errors.DescriptionError` subclass whose
one-line message names the file, the line, the leg/joint and the bad value.
Nothing is returned until the whole file has been checked.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from gcasing._arrays import FloatArray
from gcasing.errors import (
    BranchError,
    DescriptionError,
    InvalidValueError,
    MissingFieldError,
    UnknownJointTypeError,
    UnknownKeyError,
)
from gcasing.io import inputs
from gcasing.model import parametric
from gcasing.model.robot import (
    MOTION_FIXES,
    POSE_COORDINATES,
    Branch,
    Joint,
    JointType,
    Leg,
    Robot,
    rotation_from_pose,
)
from gcasing.text import shown

__all__ = [
    "MAX_BRANCHES",
    "MAX_CHAIN_JOINTS",
    "MAX_JOINTS",
    "MAX_LEGS",
    "MAX_LENGTH_SCALE",
    "MIN_LENGTH_SCALE",
    "SCHEMA",
    "expand",
    "load",
    "load_description",
    "load_text",
    "schema",
]

SCHEMA = "robot.schema.json"
"""File name of the JSON Schema inside the ``gcasing.schemas`` package data."""

_AXIS_COUNT = {
    JointType.R: 1,
    JointType.P: 1,
    JointType.H: 1,
    JointType.C: 1,
    JointType.PA: 1,
    JointType.U: 2,
    JointType.S: 0,
    JointType.SS: 0,
}
_REACH_TOL = 1e-9  # relative to the robot's length scale: rods must reach their attachment

MAX_LEGS = 64
"""The most legs a description may have (the largest in ``robots/`` has 6)."""

MAX_BRANCHES = 16
"""The most branches one leg may have."""

MAX_CHAIN_JOINTS = 32
"""The most joints of one chain from the mount to the far body: a leg's shared joints
and one branch's, or the moving joints of a URDF leg (after merges)."""

MAX_JOINTS = 512
"""The most joints a robot may have."""

MIN_LENGTH_SCALE = 1e-6
"""The smallest length scale of a robot (its largest distance from the platform's
reference point, or ``length_scale``), in its units: below, squared lengths underflow
and absolute tolerances of 1e-12 are no longer small (docs/robot-format.md)."""

MAX_LENGTH_SCALE = 1e4
"""The largest length scale of a robot, in its units (a 10 m robot in mm): above,
the classification of wrenches loses its tolerances (a delta ×5e4 misread its
constraint couples)."""

# The lists of a description whose length is bounded: (path, limit, what they hold); an
# int in a path stands for any index.
_BOUNDED: tuple[tuple[tuple[str | int, ...], int, str], ...] = (
    (("legs",), MAX_LEGS, "legs"),
    (("legs", 0, "branches"), MAX_BRANCHES, "branches in one leg"),
    (("legs", 0, "joints"), MAX_CHAIN_JOINTS, "joints in one chain"),
    (("legs", 0, "branches", 0, "joints"), MAX_CHAIN_JOINTS, "joints in one chain"),
)
# libyaml's event parser where PyYAML has it: counting needs events only.
_EVENTS: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def schema() -> dict[str, Any]:
    """The JSON Schema of the robot format, as a dict."""
    text = resources.files("gcasing.schemas").joinpath(SCHEMA).read_text(encoding="utf-8")
    result: dict[str, Any] = json.loads(text)
    return result


def _bound(path: Sequence[Any]) -> tuple[int, str] | None:
    """The limit on the length of the list at ``path`` and what it holds, if bounded."""
    for pattern, limit, what in _BOUNDED:
        if len(pattern) == len(path) and all(
            isinstance(p, int) if isinstance(q, int) else p == q
            for p, q in zip(path, pattern, strict=True)
        ):
            return limit, what
    return None


def _too_many(what: str, count: str, limit: int, file: str, line: int | None) -> DescriptionError:
    return DescriptionError(f"too many {what}: {count}, at most {limit}", file=file, line=line)


@dataclass
class _Open:
    """A collection open while :func:`_check_sizes` walks the YAML events."""

    path: tuple[Any, ...] | None  # None inside a complex (collection) key
    mapping: bool
    is_key: bool  # the collection is itself a mapping key
    bound: tuple[int, str] | None = None  # a bounded sequence's limit (see _BOUNDED)
    items: int = 0  # a sequence's items so far
    key: Any = None  # a mapping's current key
    wants_key: bool = True  # a mapping's next node is a key


def _check_sizes(text: str, file: str) -> None:
    """Refuse a description with too many legs, branches or joints while parsing it, at
    the first item past a limit: a huge file fails before it is composed (the YAML node
    graph of 8 MiB takes seconds and hundreds of MB). YAML errors are left to compose."""
    stack: list[_Open] = []
    joints = 0
    try:
        for count, event in enumerate(yaml.parse(text, Loader=_EVENTS)):
            if count > inputs.MAX_NODES:
                return  # too many nodes in any case: gcasing.io.inputs refuses the file
            if isinstance(event, yaml.CollectionEndEvent):
                closed = stack.pop()
                if stack and stack[-1].mapping:
                    stack[-1].wants_key = not closed.is_key  # a key's value, or the next key
                continue
            if not isinstance(event, yaml.NodeEvent):
                continue
            opens = isinstance(event, yaml.CollectionStartEvent)
            step: Any = None  # the key or index of the node, when it opens a collection
            is_key = False
            if stack:
                top = stack[-1]
                if top.mapping and top.wants_key:
                    is_key = True
                    top.key = event.value if isinstance(event, yaml.ScalarEvent) else None
                    top.wants_key = opens  # a collection key: wait until it closes
                elif top.mapping:
                    step, top.wants_key = top.key, not opens
                else:
                    step, top.items = top.items, top.items + 1
                    if top.bound is not None:
                        line = event.start_mark.line + 1 if event.start_mark else None
                        limit, what = top.bound
                        if step >= limit:
                            raise _too_many(what, f"{limit + 1} or more", limit, file, line)
                        if what.startswith("joints"):
                            joints += 1
                            if joints > MAX_JOINTS:
                                raise _too_many(
                                    "joints", f"{joints} or more", MAX_JOINTS, file, line
                                )
            if opens:
                parent = stack[-1].path if stack else None
                path: tuple[Any, ...] | None = (
                    () if not stack else None if is_key or parent is None else (*parent, step)
                )
                mapping = isinstance(event, yaml.MappingStartEvent)
                bound = None if path is None or mapping else _bound(path)
                stack.append(_Open(path, mapping, is_key, bound))
    except yaml.YAMLError:
        return


class _Source:
    """The parsed file: data, the line of every node, and how to name an element."""

    def __init__(
        self,
        text: str | None,
        file: str,
        overrides: Mapping[str, float] | None = None,
        data: Any = None,
    ) -> None:
        self.file = file
        root = None
        if text is not None:
            _check_sizes(text, file)
            # One reader for every YAML input (gcasing.io.inputs): YAML 1.2 numbers, no
            # duplicate keys, bounded aliases and nesting.
            root = inputs.compose(text, file)
            data = inputs.construct(root, file)
        self.data: Any = data  # ``data``: a description gcasing wrote (no lines then)
        self.lines: dict[tuple[Any, ...], int] = {}
        self.key_lines: dict[tuple[Any, ...], int] = {}
        # ("legs", n) of the expanded description -> where that leg is written in the
        # file (a leg pattern's template for its copies): see gcasing.model.parametric.
        self.remap: dict[tuple[Any, ...], tuple[Any, ...]] = {}
        if root is not None:
            self._index(root, ())
        parametric.expand(self, overrides)
        self.overrides = dict(overrides or {})
        self._check_lengths(self.data, ())

    def _check_lengths(self, node: Any, path: tuple[Any, ...]) -> None:
        """The bounded lists of the data (aliases expanded), exactly: see _check_sizes."""
        if isinstance(node, list):
            bound = _bound(path)
            if bound is not None and len(node) > bound[0]:
                line = self.line([*path, bound[0]])
                raise _too_many(bound[1], str(len(node)), bound[0], self.file, line)
            items: Iterable[tuple[Any, Any]] = enumerate(node)
        elif isinstance(node, dict):
            items = node.items()
        else:
            return
        for key, value in items:
            if isinstance(value, list | dict) and len(path) < 5:  # the deepest bound list
                self._check_lengths(value, (*path, key))

    def _index(self, node: yaml.Node, path: tuple[Any, ...]) -> None:
        self.lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                key = key_node.value
                self.key_lines[(*path, key)] = key_node.start_mark.line + 1
                self._index(value_node, (*path, key))
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self._index(item, (*path, i))

    def line(self, path: Sequence[Any]) -> int | None:
        path = tuple(path)
        if path[:2] in self.remap:
            path = self.remap[path[:2]] + path[2:]
        while path:
            if path in self.key_lines:
                return self.key_lines[path]
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get(())

    def element(self, path: Sequence[Any]) -> str:
        """Human name of the element at ``path``: ``leg 'L1', joint 'p1', axis``."""
        parts: list[str] = []
        node: Any = self.data
        kinds = {"legs": "leg", "joints": "joint", "branches": "branch", "merge": "merge"}
        pending: str | None = None
        for step in path:
            if isinstance(step, int):
                label = pending or "item"
                name = node[step].get("name") if isinstance(node[step], dict) else None
                if label == "leg" and isinstance(node[step], dict) and "repeat" in node[step]:
                    label = "leg pattern"  # gcasing.model.parametric
                parts.append(f"{label} {name!r}" if name else f"{label} #{step + 1}")
                pending = None
            elif step in kinds and isinstance(node, dict) and isinstance(node.get(step), list):
                pending = kinds[step]
            else:
                parts.append(str(step))
            try:
                node = node[step]
            except (KeyError, IndexError, TypeError):
                break
        if pending:
            parts.append(pending + "s")
        return ", ".join(parts)

    def error(
        self, cls: type[DescriptionError], problem: str, path: Sequence[Any]
    ) -> DescriptionError:
        return cls(problem, file=self.file, line=self.line(path), element=self.element(path))

    def number(self, value: Any, path: Sequence[Any]) -> float:
        """The number at ``path``, through :func:`gcasing.io.inputs.number` (finite, of
        magnitude at most ``MAX_MAGNITUDE``): every number of a description is read here."""
        try:
            return inputs.number(value, self.element(path))
        except ValueError as exc:
            raise InvalidValueError(str(exc), file=self.file, line=self.line(path)) from None

    def vector(self, value: Any, path: Sequence[Any]) -> FloatArray:
        """The vector at ``path`` (three numbers after the schema), each through :meth:`number`."""
        return np.array([self.number(x, path) for x in value], dtype=float)


def _format_value(value: Any) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _validate(source: _Source) -> None:
    import jsonschema

    from gcasing.schemas import first_errors

    errors = first_errors(schema(), source.data)  # bounded: see gcasing.schemas
    if not errors:
        return

    def first_line(error: jsonschema.ValidationError) -> tuple[int, int]:
        return (source.line(list(error.absolute_path)) or 0, -len(error.absolute_path))

    error = min(errors, key=first_line)
    # Descend into the most specific cause of a failed composite check.
    while error.context:
        error = min(error.context, key=first_line)
    path = list(error.absolute_path)
    if error.validator == "required":
        missing = [name for name in error.validator_value if name not in error.instance]
        raise source.error(MissingFieldError, f"missing field {missing[0]!r}", path)
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = [key for key in error.instance if key not in allowed]
        hint = f" (expected one of: {', '.join(allowed)})" if allowed else ""
        raise source.error(UnknownKeyError, f"unknown key {extra[0]!r}{hint}", [*path, extra[0]])
    if error.validator == "enum":
        choices = ", ".join(str(c) for c in error.validator_value)
        raise source.error(
            InvalidValueError,
            f"invalid value {_format_value(error.instance)} (expected one of: {choices})",
            path,
        )
    if error.validator == "type":
        raise source.error(
            InvalidValueError,
            f"expected {error.validator_value}, got {_format_value(error.instance)}",
            path,
        )
    raise source.error(InvalidValueError, shown(error.message, limit=200), path)


def _vector(source: _Source, value: Any, path: list[Any], *, nonzero: bool = False) -> FloatArray:
    array = source.vector(value, path)
    if nonzero:
        norm = float(np.linalg.norm(array))
        if norm == 0.0:
            raise source.error(
                InvalidValueError, f"must be non-zero, got {_format_value(value)}", path
            )
        array = array / norm
    return array


def _pose(source: _Source, value: dict[str, Any] | None, path: list[Any]) -> FloatArray:
    pose = np.zeros(6)
    for key, number in (value or {}).items():
        pose[POSE_COORDINATES.index(key)] = source.number(number, [*path, key])
    return pose


def _joint(source: _Source, raw: dict[str, Any], path: list[Any]) -> Joint:
    try:
        kind = JointType(raw["type"])
    except ValueError:
        known = ", ".join(t.value for t in JointType)
        raise source.error(
            UnknownJointTypeError,
            f"unknown joint type {raw['type']!r} (expected one of: {known})",
            [*path, "type"],
        ) from None
    allowed = {"name", "type", "actuated", "point"}
    axes: FloatArray = np.zeros((0, 3))
    if _AXIS_COUNT[kind] == 1:
        allowed.add("axis")
        if "axis" not in raw:
            raise source.error(
                MissingFieldError,
                f"missing field 'axis' (a joint of type {kind} has one axis)",
                path,
            )
        axes = _vector(source, raw["axis"], [*path, "axis"], nonzero=True)[np.newaxis, :]
    elif _AXIS_COUNT[kind] == 2:
        allowed.add("axes")
        if "axes" not in raw:
            raise source.error(
                MissingFieldError,
                f"missing field 'axes' (a joint of type {kind} has two axes)",
                path,
            )
        axes = np.array(
            [
                _vector(source, axis, [*path, "axes", i], nonzero=True)
                for i, axis in enumerate(raw["axes"])
            ]
        )
        if np.linalg.norm(np.cross(axes[0], axes[1])) < 1e-9:
            raise source.error(
                InvalidValueError,
                "the two axes of a U joint must not be parallel, "
                f"got {_format_value(raw['axes'])}",
                [*path, "axes"],
            )
    if kind is JointType.H:
        allowed.add("pitch")
    if kind is JointType.PA:
        allowed.add("link")
    if kind is JointType.SS:
        allowed.add("length")
    for key in raw:
        if key not in allowed:
            raise source.error(
                UnknownKeyError,
                f"key {key!r} does not apply to a joint of type {kind} "
                f"(allowed: {', '.join(sorted(allowed))})",
                [*path, key],
            )
    if "point" not in raw:
        raise source.error(MissingFieldError, "missing field 'point' (every joint has one)", path)
    point = _vector(source, raw["point"], [*path, "point"])
    link = None
    if kind is JointType.PA:
        if "link" not in raw:
            raise source.error(MissingFieldError, "missing field 'link' of a Pa joint", path)
        link = _vector(source, raw["link"], [*path, "link"])
        if np.linalg.norm(np.cross(link, axes[0])) < 1e-12 * max(1.0, float(np.linalg.norm(link))):
            raise source.error(
                InvalidValueError,
                "a parallelogram link must not be parallel to its axis, "
                f"got {_format_value(raw['link'])}",
                [*path, "link"],
            )
    return Joint(
        name=raw["name"],
        type=kind,
        point=point,
        axes=axes,
        pitch=source.number(raw["pitch"], [*path, "pitch"]) if "pitch" in raw else 0.0,
        link=link,
        length=source.number(raw["length"], [*path, "length"]) if "length" in raw else None,
        actuated=bool(raw.get("actuated", False)),
        line=source.line(path),
    )


def _branch(
    source: _Source,
    raw_joints: Iterable[tuple[dict[str, Any], list[Any]]],
    name: str,
    attachment: Any,
    end: str | None,
    path: list[Any],
) -> Branch:
    joints = tuple(_joint(source, raw, p) for raw, p in raw_joints)
    for k, joint in enumerate(joints):
        if joint.type is JointType.SS and k != len(joints) - 1:
            raise source.error(
                BranchError,
                f"rod {joint.name!r} must be the last joint of its branch: its far sphere "
                "is the attachment",
                path,
            )
    ends_with_rod = bool(joints) and joints[-1].type is JointType.SS
    if ends_with_rod and end == "rigid":
        raise source.error(
            BranchError, "a branch ending with an SS rod meets the platform through a sphere", path
        )
    if attachment is None:
        raise source.error(MissingFieldError, "missing field 'attachment'", path)
    return Branch(
        name=name,
        joints=joints,
        attachment=_vector(source, attachment, [*path, "attachment"]),
        spherical_end=ends_with_rod or end == "spherical",
        line=source.line(path),
    )


def _leg(
    source: _Source, raw: dict[str, Any], path: list[Any], base_dir: Path, reference: FloatArray
) -> tuple[Leg, FloatArray | None]:
    """The leg at ``path``, and for a URDF leg where its chain puts the attachment."""
    mount = raw.get("mount", "base")
    if "urdf" in raw:
        from gcasing.model.urdf import leg_from_urdf

        for key in ("joints", "branches"):
            if key in raw:
                raise source.error(
                    InvalidValueError,
                    f"a leg takes its joints from 'urdf' or from {key!r}, not both",
                    [*path, key],
                )
        return leg_from_urdf(source, raw, path, base_dir, reference)
    raw_joints = [(j, [*path, "joints", i]) for i, j in enumerate(raw.get("joints", []))]
    if "branches" in raw:
        for key in ("attachment", "end"):
            if key in raw:
                raise source.error(
                    InvalidValueError,
                    f"{key!r} belongs to each branch when a leg has branches",
                    [*path, key],
                )
        shared = tuple(_joint(source, j, p) for j, p in raw_joints)
        branches = tuple(
            _branch(
                source,
                [(j, [*path, "branches", b, "joints", i]) for i, j in enumerate(br["joints"])],
                br["name"],
                br.get("attachment"),
                br.get("end"),
                [*path, "branches", b],
            )
            for b, br in enumerate(raw["branches"])
        )
        for joint in shared:
            if joint.type is JointType.SS:
                raise source.error(
                    BranchError,
                    f"rod {joint.name!r} must be the last joint of a branch, not a shared joint",
                    path,
                )
    else:
        branch = _branch(
            source, raw_joints, raw["name"], raw.get("attachment"), raw.get("end"), path
        )
        shared, branches = (
            branch.joints,
            (Branch(branch.name, (), branch.attachment, branch.spherical_end, branch.line),),
        )
    if not shared and not any(b.joints for b in branches):
        raise source.error(BranchError, "a leg needs at least one joint", path)
    leg = Leg(
        name=raw["name"],
        joints=shared,
        branches=branches,
        mount=mount,
        source=raw.get("source"),
        line=source.line(path),
        mode=raw.get("mode"),
    )
    return leg, None


def _check_names(source: _Source, robot_legs: Sequence[Leg], raw_legs: list[Any]) -> None:
    seen_legs: set[str] = set()
    seen_joints: set[str] = set()
    for index, leg in enumerate(robot_legs):
        if leg.name in seen_legs:
            raise source.error(
                InvalidValueError, f"duplicate leg name {leg.name!r}", ["legs", index]
            )
        seen_legs.add(leg.name)
        branch_names = [b.name for b in leg.branches]
        if len(set(branch_names)) != len(branch_names):
            raise source.error(
                InvalidValueError, "branch names must be unique within a leg", ["legs", index]
            )
        for joint in leg.all_joints():
            if joint.name in seen_joints:
                raise InvalidValueError(
                    f"duplicate joint name {joint.name!r} (joint names are unique in a robot)",
                    file=source.file,
                    line=joint.line,
                    element=f"leg {leg.name!r}, joint {joint.name!r}",
                )
            seen_joints.add(joint.name)


def _check_joint_counts(source: _Source, legs: Sequence[Leg]) -> None:
    """No chain has more than MAX_CHAIN_JOINTS joints, the robot no more than MAX_JOINTS."""
    total = 0
    for leg in legs:
        total += len(leg.all_joints())
        for branch, chain in leg.chains():
            if len(chain) > MAX_CHAIN_JOINTS:
                raise DescriptionError(
                    f"too many joints in one chain: {len(chain)}, at most {MAX_CHAIN_JOINTS}",
                    file=source.file,
                    line=branch.line,
                    element=f"leg {leg.name!r}"
                    + (f", branch {branch.name!r}" if branch.name != leg.name else ""),
                )
    if total > MAX_JOINTS:
        raise _too_many("joints", str(total), MAX_JOINTS, source.file, source.line(["legs"]))


def _check_motion(source: _Source, robot: Robot) -> None:
    """A declared ``motion`` keeps some pose coordinates at the reference's
    (:data:`gcasing.model.robot.MOTION_FIXES`): the task may not list them, and the home
    pose gives them the reference's values."""
    fixed = MOTION_FIXES[robot.motion]
    listed = [name for name in robot.task if name in fixed]
    if listed:
        raise source.error(
            InvalidValueError,
            f"lists {listed[0]!r}, which motion {robot.motion!r} keeps at the reference's "
            f"(a {robot.motion} task leaves out {', '.join(fixed)})",
            ["task"],
        )
    for name in fixed:
        k = POSE_COORDINATES.index(name)
        if robot.home[k] != robot.reference[k]:
            raise source.error(
                InvalidValueError,
                f"{robot.home[k]:g}, but motion {robot.motion!r} keeps {name} at the "
                f"reference's {robot.reference[k]:g}",
                ["home", name] if name in (source.data.get("home") or {}) else ["home"],
            )


def _check_reach(source: _Source, robot: Robot) -> None:
    """Every rod reaches its attachment at the reference configuration (length check)."""
    R = rotation_from_pose(robot.reference)
    p = robot.reference[:3]
    for leg in robot.legs:
        for branch in leg.branches:
            chain = leg.joints + branch.joints
            if not chain or chain[-1].type is not JointType.SS:
                continue
            rod = chain[-1]
            far = (
                R @ branch.attachment + p if leg.mount == "base" else R.T @ (branch.attachment - p)
            )
            distance = float(np.linalg.norm(far - rod.point))
            length = rod.length if rod.length is not None else distance
            if distance == 0.0 or abs(distance - length) > _REACH_TOL * robot.length_scale:
                raise BranchError(
                    f"branch {branch.name!r} does not reach the platform: rod length "
                    f"{length:.9g} {robot.units} but its attachment is {distance:.9g} "
                    f"{robot.units} from the rod's first sphere",
                    file=source.file,
                    line=rod.line,
                    element=f"leg {leg.name!r}, joint {rod.name!r}",
                )


def _check_urdf_closure(source: _Source, robot: Robot, tips: Sequence[FloatArray | None]) -> None:
    """Every URDF leg, posed at its configuration, reaches its attachment at the reference
    pose: an attachment given beside a configuration that does not close would silently
    stretch the tip link to it (another mechanism)."""
    R = rotation_from_pose(robot.reference)
    p = robot.reference[:3]
    for index, (leg, tip) in enumerate(zip(robot.legs, tips, strict=True)):
        if tip is None:
            continue
        (branch,) = leg.branches
        far = R @ branch.attachment + p if leg.mount == "base" else R.T @ (branch.attachment - p)
        gap = float(np.linalg.norm(far - tip))
        tolerance = _REACH_TOL * robot.length_scale
        if gap > tolerance:
            block = source.data["legs"][index]["urdf"]
            raise source.error(
                BranchError,
                f"the leg does not reach it at the reference: URDF {block['file']!r} posed "
                f"at its configuration puts {block['tip_link']!r} {gap:.9g} {robot.units} "
                f"away (tolerance {tolerance:.3g} {robot.units})",
                ["legs", index, "attachment"],
            )


def _length_scale(legs: Sequence[Leg], reference: FloatArray) -> float:
    """Largest distance from the reference platform point to a joint point or attachment."""
    R, p = rotation_from_pose(reference), reference[:3]
    points: list[FloatArray] = []
    for leg in legs:
        for joint in leg.all_joints():
            points.append(joint.point if leg.mount == "base" else R @ joint.point + p)
        for branch in leg.branches:
            points.append(R @ branch.attachment + p if leg.mount == "base" else branch.attachment)
    distances = [math.hypot(*(q - p)) for q in points]  # no underflow, unlike a sum of squares
    return max(distances, default=1.0) or 1.0


def _check_scale(source: _Source, legs: Sequence[Leg], reference: FloatArray) -> float:
    """The robot's length scale (``length_scale``, else :func:`_length_scale`), refused
    unless it and the geometry's scale lie within [MIN_LENGTH_SCALE, MAX_LENGTH_SCALE]:
    outside, products of lengths underflow or overflow and the tolerances of the
    analysis (relative to 1 in places) stop meaning what they say, so a regular pose
    would read unreachable or singular (every length ×1e-200 did)."""
    geometric = _length_scale(legs, reference)
    units = source.data["units"]
    where = f"{units} from the platform's reference point"
    scales = [(f"joints and attachments up to {geometric:.3g} {where}", geometric, ["legs"])]
    if "length_scale" in source.data:
        declared = source.number(source.data["length_scale"], ["length_scale"])
        scales.insert(0, (f"{declared:.3g} {units}", declared, ["length_scale"]))
    for what, scale, path in scales:
        if not MIN_LENGTH_SCALE <= scale <= MAX_LENGTH_SCALE:
            raise source.error(
                InvalidValueError,
                f"{what}: the analysis holds for a robot whose length scale is between "
                f"{MIN_LENGTH_SCALE:g} and {MAX_LENGTH_SCALE:g} {units} (give the lengths in "
                "other units)",
                path,
            )
    return scales[0][1]


def _robot(source: _Source, base_dir: Path) -> Robot:
    data = source.data
    home = _pose(source, data.get("home"), ["home"])
    reference = _pose(source, data["reference"], ["reference"]) if "reference" in data else home
    raw_legs = data["legs"]
    built = [_leg(source, raw, ["legs", i], base_dir, reference) for i, raw in enumerate(raw_legs)]
    legs = tuple(leg for leg, _ in built)
    _check_names(source, legs, raw_legs)
    _check_joint_counts(source, legs)
    task = tuple(name for name in POSE_COORDINATES if name in data["task"])
    length_scale = _check_scale(source, legs, reference)
    name = str(data["name"])
    if source.overrides:  # a variant of the file: say which, wherever the name is shown
        name += " [" + ", ".join(f"{k}={v:g}" for k, v in source.overrides.items()) + "]"
    robot = Robot(
        name=name,
        source=data["source"],
        units=data["units"],
        task=task,
        home=home,
        reference=reference,
        legs=legs,
        length_scale=length_scale,
        path=source.file,
        motion=str(data.get("motion", "general")),
        motion_line=source.line(["motion"]) if "motion" in data else None,
    )
    _check_motion(source, robot)
    _check_reach(source, robot)
    _check_urdf_closure(source, robot, [tip for _, tip in built])
    return robot


def expand(path: str | Path, *, overrides: Mapping[str, float] | None = None) -> dict[str, Any]:
    """The explicit form of a robot description file: its parameters, ``define`` names,
    expressions and leg patterns evaluated (``docs/parameters.md``); an explicit file's
    data as it is. The result is not validated: :func:`load` does that.

    Examples
    --------
    >>> data = expand("robots/3-upu.yaml", overrides={"b": 0.1})
    >>> "parameters" in data, [leg["name"] for leg in data["legs"]]
    (False, ['leg1', 'leg2', 'leg3'])
    >>> data["legs"][0]["attachment"]
    [0.1, 0.0, 0.0]
    """
    path = Path(path)
    text = inputs.read_text(path, what="robot file")
    data: dict[str, Any] = _Source(text, str(path), overrides).data
    return data


def load_text(
    text: str,
    *,
    file: str = "<string>",
    base_dir: str | Path = ".",
    overrides: Mapping[str, float] | None = None,
) -> Robot:
    """Load a robot description from YAML text (see :func:`load`).

    Examples
    --------
    >>> robot = load_text('''
    ... name: one leg
    ... source: doctest
    ... units: m
    ... task: [z]
    ... legs:
    ...   - name: L1
    ...     joints:
    ...       - {name: p, type: P, axis: [0, 0, 1], point: [0, 0, 0], actuated: true}
    ...     attachment: [0, 0, 0]
    ... ''')
    >>> robot.legs[0].joints[0].type, robot.task
    (<JointType.P: 'P'>, ('z',))
    """
    source = _Source(text, file, overrides)
    if not isinstance(source.data, dict):
        raise DescriptionError("a robot description is a YAML mapping", file=file, line=1)
    _validate(source)
    return _robot(source, Path(base_dir))


def load_description(description: Mapping[str, Any], *, file: str) -> Robot:
    """The robot of a description gcasing wrote itself (the Grassmann–Cayley robot
    derived from a closed-loop file: :func:`gcasing.model.topology.derive`), built as
    :func:`load_text` builds a file's (every number, size and geometry check), without
    the YAML text and the schema check that a file from outside needs
    (``tests/test_topology_derivation.py`` checks derived descriptions against the
    schema)."""
    data = json.loads(json.dumps(description))  # plain JSON types, as a file's would be
    return _robot(_Source(None, file, data=data), Path("."))


def load(path: str | Path, *, overrides: Mapping[str, float] | None = None) -> Robot:
    """Load a robot description file.

    Parameters
    ----------
    path
        A YAML file in the format of ``docs/robot-format.md``, explicit or parametric
        (``docs/parameters.md``).
    overrides
        Values of parameters of the file for this load (name → value, each in its
        parameter's unit), as ``gcasing check --set a=0.35`` or a design of a sweep
        (``docs/sweeps.md``) gives them. A name that is not a parameter, or overrides
        of a file without parameters, are a one-line :class:`DescriptionError`.

    Raises
    ------
    gcasing.errors.DescriptionError
        (or a subclass) with a one-line message naming the file, line, element
        and value, for any problem; nothing is partially loaded.
    """
    path = Path(path)
    text = inputs.read_text(path, what="robot file")
    return load_text(text, file=str(path), base_dir=path.parent, overrides=overrides)
