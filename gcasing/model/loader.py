"""Robot description files (YAML; legs may come from URDF) → :class:`~gcasing.model.robot.Robot`.

The format is documented in ``docs/robot-format.md`` and fixed by the JSON
Schema shipped as ``gcasing/schemas/robot.schema.json``. Files are read by
:mod:`gcasing.io.inputs` and :mod:`gcasing.io.yaml_reader` (composed for line numbers,
then constructed) into a :class:`gcasing.model.source._Source`, expanded by
:mod:`gcasing.model.parametric` (:func:`_read_source`); every
problem raises a :class:`~gcasing.errors.DescriptionError` subclass whose
one-line message names the file, the line, the leg/joint and the bad value.
Nothing is returned until the whole file has been checked.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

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
from gcasing.model.source import (
    MAX_CHAIN_JOINTS,
    MAX_JOINTS,
    _format_value,
    _Source,
    _too_many,
    _validate,
)

__all__ = [
    "MAX_LENGTH_SCALE",
    "MIN_LENGTH_SCALE",
    "expand",
    "load",
    "load_description",
    "load_text",
]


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


MIN_LENGTH_SCALE = 1e-6
"""The smallest length scale of a robot (its largest distance from the platform's
reference point, or ``length_scale``), in its units: below, squared lengths underflow
and absolute tolerances of 1e-12 are no longer small (docs/robot-format.md)."""

MAX_LENGTH_SCALE = 1e4
"""The largest length scale of a robot, in its units (a 10 m robot in mm): above,
the classification of wrenches loses its tolerances (a delta ×5e4 misread its
constraint couples)."""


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


def _joint_axes(
    source: _Source, raw: dict[str, Any], path: list[Any], kind: JointType
) -> FloatArray:
    """The axes (k, 3) of a joint of type ``kind``: its ``axis``, its two ``axes`` (not
    parallel), or none."""
    if _AXIS_COUNT[kind] == 1:
        if "axis" not in raw:
            raise source.error(
                MissingFieldError,
                f"missing field 'axis' (a joint of type {kind} has one axis)",
                path,
            )
        return _vector(source, raw["axis"], [*path, "axis"], nonzero=True)[np.newaxis, :]
    if _AXIS_COUNT[kind] == 2:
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
        return axes
    return np.zeros((0, 3))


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
    allowed |= {1: {"axis"}, 2: {"axes"}}.get(_AXIS_COUNT[kind], set())
    axes = _joint_axes(source, raw, path, kind)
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


def _read_source(
    text: str | None,
    file: str,
    overrides: Mapping[str, float] | None = None,
    data: Any = None,
) -> _Source:
    """The description ``text`` (or ``data``, a description gcasing wrote) read
    (:class:`gcasing.model.source._Source`), its parametric parts expanded with
    ``overrides`` (:func:`gcasing.model.parametric.expand`) and its bounded lists checked."""
    source = _Source(text, file, data)
    parametric.expand(source, overrides)
    source.overrides = dict(overrides or {})
    source.check_lengths()
    return source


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
    data: dict[str, Any] = _read_source(text, str(path), overrides).data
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
    source = _read_source(text, file, overrides)
    if not isinstance(source.data, dict):
        raise DescriptionError("a robot description is a YAML mapping", file=file, line=1)
    _validate(source)
    return _robot(source, Path(base_dir))


def load_description(description: Mapping[str, Any], *, file: str) -> Robot:
    """The robot of a description gcasing wrote itself (the Grassmann–Cayley robot
    derived from a closed-loop file: :func:`gcasing.model.topology_robot.derive`), built as
    :func:`load_text` builds a file's (every number, size and geometry check), without
    the YAML text and the schema check that a file from outside needs
    (``tests/test_topology_derivation.py`` checks derived descriptions against the
    schema)."""
    data = json.loads(json.dumps(description))  # plain JSON types, as a file's would be
    return _robot(_read_source(None, file, data=data), Path("."))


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
