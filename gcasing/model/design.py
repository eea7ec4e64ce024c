"""Design files for ``gcasing gate``: one place for a repository's singularity gate.

.. code-block:: yaml

    robot: robots/3-upu.yaml      # relative to this file
    workspace:                    # a box: task coordinate -> [start, stop, count]
      x: [-0.05, 0.05, 5]
      z: [0.30, 0.40, 5]
    margin: 0.05                  # fail below this measure, not only at singularities
    measure: sigma_ratio          # sigma_ratio | det | condition
    set: {b: 0.12}                # optional: parameters of a parametric robot file

Instead of ``workspace``, ``poses`` lists task-coordinate mappings, or
``poses_file`` names a CSV/YAML pose file (relative to the design file). A design
whose ``robot`` is a closed-loop file (URDF + loop sidecar, MJCF) may name its
sub-mechanism as ``check`` does: ``base``, ``platform`` (links) and ``actuated`` (a
list of joints, for files that declare none).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcasing.errors import DescriptionError
from gcasing.model.robot import Robot

__all__ = [
    "DESIGN_SCHEMA",
    "SETTING_PROPERTIES",
    "WORKSPACE_PROPERTIES",
    "Design",
    "Located",
    "Settings",
    "Workspace",
    "check_schema",
    "read_design",
    "read_settings",
    "read_workspace",
]

WORKSPACE_PROPERTIES: dict[str, Any] = {
    "workspace": {
        "type": "object",
        "minProperties": 1,
        # patternProperties, not additionalProperties: jsonschema checks those in a
        # set's order, so the first of many errors would change from run to run
        "patternProperties": {
            "": {
                "type": "array",
                "prefixItems": [{"type": "number"}, {"type": "number"}, {"type": "number"}],
                "minItems": 3,
                "maxItems": 3,
            }
        },
    },
    "poses": {
        "type": "array",
        "minItems": 1,
        "items": {"type": "object", "patternProperties": {"": {"type": "number"}}},
    },
    "poses_file": {"type": "string", "minLength": 1},
}
"""Where a design file (and a sweep file, :mod:`gcasing.engine.sweep`) looks: a grid, a list of
poses or a pose file; exactly one of them."""

SETTING_PROPERTIES: dict[str, Any] = {
    "margin": {"type": "number", "minimum": 0},
    "measure": {"enum": ["sigma_ratio", "det", "condition"]},
    "tolerance": {"type": "number", "exclusiveMinimum": 0},
    "notes": {"type": "string"},
}
"""How strict a design file (and a sweep file) is."""

DESIGN_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "gcasing gate design",
    "type": "object",
    "additionalProperties": False,
    "required": ["robot"],
    "properties": {
        "robot": {"type": "string", "minLength": 1},
        **WORKSPACE_PROPERTIES,
        **SETTING_PROPERTIES,
        # closed-loop robot files: as --base, --platform, --actuated
        "base": {"type": "string", "minLength": 1},
        "platform": {"type": "string", "minLength": 1},
        "actuated": {
            "type": "array",
            "minItems": 1,
            "items": {"type": "string", "minLength": 1},
        },
        "set": {
            "description": "Parameters of a parametric robot file for this gate.",
            "type": "object",
            "patternProperties": {"": {"type": "number"}},
        },
    },
}


@dataclass(frozen=True)
class Workspace:
    """Where a design is checked: grid ranges (``NAME=START:STOP:COUNT`` items), a list of
    poses, or a pose file."""

    ranges: list[str] = field(default_factory=list)
    pose_list: list[dict[str, float]] = field(default_factory=list)
    poses_file: Path | None = None
    origin: dict[str, tuple[str, int | None]] = field(default_factory=dict, compare=False)
    """Where each grid coordinate is written (file, line), for its errors."""

    def poses(self, robot: Robot) -> Iterator[Any]:
        """The poses of a list or a pose file, as :func:`gcasing.io.poses.read_poses` gives
        them (a pose file is streamed)."""
        from gcasing.io.poses import read_poses

        if self.poses_file is not None:
            return read_poses(self.poses_file, robot)
        return iter(self.pose_list)

    def items(self, robot: Robot) -> Any:
        """What :meth:`gcasing.engine.scan.BatchEvaluator.workspace_blocks` evaluates: the
        :class:`gcasing.io.poses.Grid` of the ranges, or the poses."""
        if self.ranges:
            from gcasing.io.poses import grid_from_ranges

            self.check_coordinates(robot)
            return grid_from_ranges(self.ranges, robot)
        return self.poses(robot)

    def check_coordinates(self, robot: Any) -> None:
        """Each grid coordinate is one of ``robot.task`` (a robot's task coordinates, a
        closed-loop file's actuators: :class:`gcasing.verdict.loopsession.ActuatorSpace`), else a
        one-line error in the file's words (its file, line and key), not a ``--range``'s."""
        from gcasing.io.inputs import excerpt

        for name, (file, line) in self.origin.items():
            if name not in robot.task:
                raise DescriptionError(
                    f"{excerpt(name)} is not a task coordinate of {robot.name} "
                    f"(task coordinates: {', '.join(robot.task)})",
                    file=file,
                    line=line,
                    element=f"workspace.{name}",
                )

    def size(self) -> int | None:
        """The number of poses (``None`` for a pose file, read as it goes)."""
        if self.ranges:
            return math.prod(int(r.rpartition(":")[2]) for r in self.ranges)
        return None if self.poses_file is not None else len(self.pose_list)


@dataclass(frozen=True)
class Settings:
    """The margin, its measure and the σ-ratio tolerance of a gate."""

    margin: float = 0.0
    measure: str = "sigma_ratio"
    tolerance: float = 1e-9


@dataclass(frozen=True)
class Located:
    """A design (or sweep) file's data and its node graph, where the line of each
    element is found (:func:`gcasing.io.yaml_reader.line_of`): every error it raises names the
    file, the line and the key (``workspace.z.2``)."""

    path: Path
    data: Any
    root: Any = None  # the YAML node graph (gcasing.io.yaml_reader.line_of), None: no lines

    @classmethod
    def read(cls, path: Path, what: str) -> Located:
        from gcasing.io import inputs, yaml_reader

        data, root = yaml_reader.load_located(inputs.read_text(path, what=what), str(path))
        return cls(path, data, root)

    def line(self, at: tuple[Any, ...]) -> int | None:
        from gcasing.io import yaml_reader

        return yaml_reader.line_of(self.root, at)

    def error(self, problem: str, at: tuple[Any, ...] = (), whole: str = "") -> DescriptionError:
        from gcasing.text import shown

        element = ".".join(shown(p, limit=40) for p in at) or whole
        return DescriptionError(problem, file=str(self.path), line=self.line(at), element=element)

    def number(self, value: Any, at: tuple[Any, ...]) -> float:
        """The one check of a number (the schema's bounds let a NaN through):
        :func:`gcasing.io.inputs.number`."""
        from gcasing.io import inputs

        try:
            return inputs.number(value, "value")
        except ValueError as exc:
            raise self.error(str(exc).removeprefix("value: "), at) from None

    def count(self, value: Any, at: tuple[Any, ...], least: int = 1) -> int:
        """A count (grid points, designs): :func:`gcasing.io.inputs.count` (``3``, ``3.0``
        and ``1e1`` when whole), at least ``least``."""
        from gcasing.io import inputs

        try:
            return inputs.count(value, "value", least=least)
        except ValueError as exc:
            raise self.error(str(exc).removeprefix("value: "), at) from None

    def path_at(self, key: str) -> Path:
        """The file the path under ``key`` names: :func:`gcasing.io.inputs.referenced`."""
        from gcasing.io import inputs

        return inputs.referenced(
            str(self.data[key]), file=self.path, key=key, line=self.line((key,))
        )

    def check_schema(self, schema: dict[str, Any], whole: str = "design") -> None:
        """The first schema error (:func:`gcasing.schemas.first_errors`, bounded) as a
        one-line DescriptionError naming its line and element (``whole`` for the mapping
        itself)."""
        from gcasing.schemas import first_errors
        from gcasing.text import shown

        errors = first_errors(schema, self.data)
        if not errors:
            return
        error = min(errors, key=lambda e: (self.line(tuple(e.absolute_path)) or 0, e.path))
        at = tuple(error.absolute_path)
        if error.validator == "additionalProperties" and isinstance(error.instance, dict):
            allowed = sorted(error.schema.get("properties", {}))
            extra = next(k for k in error.instance if k not in allowed)
            raise self.error(
                f"unknown key {shown(extra, limit=40)!r}"
                + (f" (expected one of: {', '.join(allowed)})" if allowed else ""),
                (*at, extra),
                whole,
            )
        raise self.error(shown(error.message, limit=200), at, whole)


def check_schema(data: Any, schema: dict[str, Any], path: Path, whole: str = "design") -> None:
    """The first schema error of ``data`` as a one-line DescriptionError naming its element
    (``whole`` for the mapping itself): :meth:`Located.check_schema` without lines."""
    Located(path, data).check_schema(schema, whole)


def read_workspace(file: Located) -> Workspace:
    """The workspace of a validated design (or sweep) file: counts whole (``3``, ``3.0``,
    ``1e1``), numbers checked, the pose file inside the file's tree."""
    data = file.data
    workspace = {
        name: (
            file.number(a, ("workspace", name, 0)),
            file.number(b, ("workspace", name, 1)),
            file.count(count, ("workspace", name, 2)),
        )
        for name, (a, b, count) in (data.get("workspace") or {}).items()
    }
    pose_list = [
        {str(k): file.number(v, ("poses", i, k)) for k, v in p.items()}
        for i, p in enumerate(data.get("poses", []))
    ]
    from gcasing.io.poses import MAX_POSES

    if math.prod(c for _, _, c in workspace.values()) > MAX_POSES:
        raise file.error(f"the grid would hold more than {MAX_POSES:.0e} poses", ("workspace",))
    sources = [k for k in ("workspace", "poses", "poses_file") if k in data]
    if len(sources) != 1:
        raise file.error(
            "give exactly one of workspace, poses, poses_file"
            + (f" (got {', '.join(sources)})" if sources else ""),
            (sources[1],) if len(sources) > 1 else (),
        )
    return Workspace(
        ranges=[f"{n}={a!r}:{b!r}:{c}" for n, (a, b, c) in workspace.items()],
        pose_list=pose_list,
        poses_file=file.path_at("poses_file") if "poses_file" in data else None,
        origin={n: (str(file.path), file.line(("workspace", n))) for n in workspace},
    )


def read_settings(file: Located) -> Settings:
    """The margin, measure and tolerance of a validated design (or sweep) file."""
    data = file.data
    return Settings(
        margin=file.number(data["margin"], ("margin",)) if "margin" in data else 0.0,
        measure=str(data.get("measure", "sigma_ratio")),
        tolerance=file.number(data["tolerance"], ("tolerance",)) if "tolerance" in data else 1e-9,
    )


@dataclass(frozen=True)
class Design:
    """A gate: the robot file, where to look, and how strict to be."""

    path: Path
    robot: Path
    ranges: list[str] = field(default_factory=list)
    pose_list: list[dict[str, float]] = field(default_factory=list)
    poses_file: Path | None = None
    margin: float = 0.0
    measure: str = "sigma_ratio"
    tolerance: float = 1e-9
    base: str | None = None  # closed-loop robot files: as --base, --platform, --actuated
    platform: str | None = None
    actuated: tuple[str, ...] | None = None
    overrides: dict[str, float] = field(default_factory=dict)
    """Parameters of the robot file set for this gate (``set``; docs/parameters.md)."""
    origin: dict[str, tuple[str, int | None]] = field(default_factory=dict, compare=False)
    """Where each grid coordinate is written (:attr:`Workspace.origin`)."""

    @property
    def workspace(self) -> Workspace:
        return Workspace(self.ranges, self.pose_list, self.poses_file, self.origin)

    def poses(self, robot: Robot) -> Iterator[Any]:
        """The poses to check, as :func:`gcasing.io.poses.read_poses` gives them (a pose
        file is streamed); a grid is built by the caller from ``ranges``."""
        return self.workspace.poses(robot)


def read_design(path: str | Path) -> Design:
    """Read and validate a design file; a problem raises a one-line DescriptionError
    naming the file, the line and the key. The paths it names stay inside its folder's
    tree (or ``--root``: :func:`gcasing.io.inputs.referenced`)."""
    file = Located.read(Path(path), "design file")
    file.check_schema(DESIGN_SCHEMA)
    data = file.data
    settings = read_settings(file)
    workspace = read_workspace(file)
    return Design(
        path=file.path,
        robot=file.path_at("robot"),
        ranges=workspace.ranges,
        pose_list=workspace.pose_list,
        poses_file=workspace.poses_file,
        margin=settings.margin,
        measure=settings.measure,
        tolerance=settings.tolerance,
        base=data.get("base"),
        platform=data.get("platform"),
        actuated=tuple(data["actuated"]) if "actuated" in data else None,
        overrides={str(k): file.number(v, ("set", k)) for k, v in (data.get("set") or {}).items()},
        origin=workspace.origin,
    )
