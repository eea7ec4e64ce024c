"""Pose requests from the command line and from files: values, CSV/YAML lists, grids.

Positional values follow the robot's task coordinates (or actuated joints) in
order; ``name=value`` pairs may be given instead. Problems with a whole file
raise :class:`PoseInputError` (exit code 2 at the command line); a bad row of a
pose file becomes an error item in the list, so a batch reports it on its row
and goes on.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import overload

import numpy as np

from gcasing.errors import GcasingError
from gcasing.model import Robot

__all__ = [
    "Grid",
    "GridPoses",
    "PoseInputError",
    "grid_from_ranges",
    "parse_actuators",
    "parse_pose",
    "read_poses",
    "serpentine",
]


class PoseInputError(GcasingError, ValueError):
    """A pose, a pose file or a scan range is malformed."""


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise PoseInputError(f"{what}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise PoseInputError(f"{what}: {text.strip()!r} is not finite")
    return value


def _values(text: str, names: Sequence[str], what: str) -> dict[str, float]:
    items = [item.strip() for item in text.split(",") if item.strip()]
    if not items:
        raise PoseInputError(f"{what} {text!r}: no values")
    if all("=" in item for item in items):
        out: dict[str, float] = {}
        for item in items:
            name, value = (part.strip() for part in item.split("=", 1))
            if name not in names:
                raise PoseInputError(
                    f"{what} {text!r}: unknown name {name!r} (expected: {', '.join(names)})"
                )
            out[name] = _number(value, f"{what} {text!r}, {name}")
        return out
    if any("=" in item for item in items):
        raise PoseInputError(f"{what} {text!r}: mix of positional and name=value items")
    if len(items) != len(names):
        raise PoseInputError(
            f"{what} {text!r}: {len(items)} values for {len(names)} coordinates "
            f"({', '.join(names)})"
        )
    return {n: _number(v, f"{what} {text!r}, {n}") for n, v in zip(names, items, strict=True)}


def parse_pose(text: str, robot: Robot) -> dict[str, float]:
    """Task coordinates from ``"0,0,0.35"`` (task order) or ``"x=0.1,z=0.3"``.

    Examples
    --------
    >>> from gcasing.loader import load
    >>> robot = load("robots/3-upu.yaml")
    >>> parse_pose("0, 0.01, 0.3", robot)
    {'x': 0.0, 'y': 0.01, 'z': 0.3}
    >>> parse_pose("z=0.3", robot)
    {'z': 0.3}
    """
    return _values(text, robot.task, "pose")


def parse_actuators(text: str, robot: Robot) -> dict[str, float]:
    """Actuator values from ``"0.1,0.1,0.1"`` (actuated-joint order) or ``"P1=0.1,..."``."""
    names = [j.name for j in robot.actuated_joints()]
    return _values(text, names, "actuators")


def read_poses(path: str | Path, robot: Robot) -> list[dict[str, float] | PoseInputError]:
    """Poses from a CSV file (header = task coordinate names) or a YAML list of mappings."""
    from gcasing import inputs
    from gcasing.errors import DescriptionError

    path = Path(path)
    try:
        text = inputs.read_text(path, limit=inputs.MAX_POSE_FILE_BYTES, what="pose file")
    except DescriptionError as exc:
        raise PoseInputError(str(exc)) from None
    if path.suffix.lower() in (".yaml", ".yml"):
        return _poses_from_yaml(text, path, robot)
    return _poses_from_csv(text, path, robot)


def _poses_from_csv(
    text: str, path: Path, robot: Robot
) -> list[dict[str, float] | PoseInputError]:
    rows = list(csv.reader(line for line in text.splitlines() if line.strip()))
    if not rows:
        raise PoseInputError(f"{path}: empty pose file")
    header = [h.strip() for h in rows[0]]
    unknown = [h for h in header if h not in robot.task]
    if unknown:
        raise PoseInputError(
            f"{path}:1: column {unknown[0]!r} is not a task coordinate of {robot.name} "
            f"(task coordinates: {', '.join(robot.task)})"
        )
    out: list[dict[str, float] | PoseInputError] = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            out.append(
                PoseInputError(f"{path}:{line}: {len(row)} values for {len(header)} columns")
            )
            continue
        try:
            out.append(
                {h: _number(v, f"{path}:{line}, {h}") for h, v in zip(header, row, strict=True)}
            )
        except PoseInputError as exc:
            out.append(exc)
    return out


def _poses_from_yaml(
    text: str, path: Path, robot: Robot
) -> list[dict[str, float] | PoseInputError]:
    from gcasing import inputs
    from gcasing.errors import DescriptionError

    try:
        data = inputs.load(text, str(path))
    except DescriptionError as exc:
        raise PoseInputError(str(exc)) from None
    if isinstance(data, dict) and "poses" in data:
        data = data["poses"]
    if not isinstance(data, list):
        raise PoseInputError(f"{path}: expected a list of poses (mappings of task coordinates)")
    out: list[dict[str, float] | PoseInputError] = []
    for index, item in enumerate(data, start=1):
        where = f"{path}: pose #{index}"
        if not isinstance(item, dict):
            out.append(PoseInputError(f"{where}: expected a mapping, got {item!r}"))
            continue
        unknown = [k for k in item if k not in robot.task]
        if unknown:
            out.append(
                PoseInputError(
                    f"{where}: {unknown[0]!r} is not a task coordinate "
                    f"(task coordinates: {', '.join(robot.task)})"
                )
            )
            continue
        try:
            out.append({str(k): _number(str(v), f"{where}, {k}") for k, v in item.items()})
        except PoseInputError as exc:
            out.append(exc)
    return out


class GridPoses(Sequence[dict[str, float]]):
    """The poses of a grid in grid order, made when asked for (a grid may hold 10^7)."""

    def __init__(self, grid: Grid) -> None:
        self._grid = grid

    def __len__(self) -> int:
        return self._grid.size

    @overload
    def __getitem__(self, index: int) -> dict[str, float]: ...

    @overload
    def __getitem__(self, index: slice) -> list[dict[str, float]]: ...

    def __getitem__(self, index: int | slice) -> dict[str, float] | list[dict[str, float]]:
        if isinstance(index, slice):
            return [self[k] for k in range(*index.indices(len(self)))]
        if not -len(self) <= index < len(self):
            raise IndexError(index)
        values = self._grid.task_values(np.array([index % len(self)]))
        return {name: float(column[0]) for name, column in values.items()}


@dataclass(frozen=True)
class Grid:
    """A scan grid: axes (name → values) over the home pose, in row-major grid order.

    ``poses`` gives the pose dictionaries and :meth:`task_values` columns of any
    indices, both computed on demand. ``order`` visits every pose once moving to a
    neighbour at each step (a serpentine), so continuation follows one working mode
    across the grid; each slab of the first axis is one stretch of it.
    """

    axes: dict[str, np.ndarray]
    home: dict[str, float]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def poses(self) -> GridPoses:
        return GridPoses(self)

    @property
    def order(self) -> np.ndarray:
        return serpentine(self.shape)

    def task_values(self, index: np.ndarray) -> dict[str, np.ndarray]:
        """Task coordinates (robot order, home values off the axes) of grid indices."""
        cells = np.unravel_index(np.asarray(index, dtype=np.int64), self.shape)
        axis_of = {name: k for k, name in enumerate(self.axes)}
        return {
            name: self.axes[name][cells[axis_of[name]]]
            if name in axis_of
            else np.full(len(index), value)
            for name, value in self.home.items()
        }


def grid_from_ranges(ranges: Sequence[str], robot: Robot) -> Grid:
    """A grid from ``NAME=START:STOP:COUNT`` items; other task coordinates at home values.

    Examples
    --------
    >>> from gcasing.loader import load
    >>> grid = grid_from_ranges(["x=-0.1:0.1:3", "y=0:0.1:2"], load("robots/3-upu.yaml"))
    >>> grid.shape, grid.order.tolist()
    ((3, 2), [0, 1, 3, 2, 4, 5])
    >>> grid.poses[3]
    {'x': 0.0, 'y': 0.1, 'z': 0.35}
    """
    if not ranges:
        raise PoseInputError("a scan needs at least one --range NAME=START:STOP:COUNT")
    axes: dict[str, np.ndarray] = {}
    for item in ranges:
        name, _, spec = item.partition("=")
        name = name.strip()
        parts = spec.split(":")
        if not _ or len(parts) != 3:
            raise PoseInputError(f"range {item!r}: expected NAME=START:STOP:COUNT")
        if name not in robot.task:
            raise PoseInputError(
                f"range {item!r}: {name!r} is not a task coordinate of {robot.name} "
                f"(task coordinates: {', '.join(robot.task)})"
            )
        if name in axes:
            raise PoseInputError(f"range {item!r}: {name} is given twice")
        start, stop = _number(parts[0], f"range {item!r}"), _number(parts[1], f"range {item!r}")
        try:
            count = int(parts[2])
        except ValueError:
            raise PoseInputError(f"range {item!r}: count {parts[2]!r} is not an integer") from None
        if count < 1:
            raise PoseInputError(f"range {item!r}: count must be at least 1, got {count}")
        axes[name] = np.linspace(start, stop, count)
    return Grid(axes, robot.home_task())


def serpentine(shape: Sequence[int]) -> np.ndarray:
    """Indices (row-major) of a boustrophedon walk through a grid of ``shape``.

    >>> serpentine((2, 3)).tolist()
    [0, 1, 2, 5, 4, 3]
    """
    if len(shape) == 1:
        return np.arange(shape[0], dtype=np.int64)
    inner = serpentine(shape[1:])
    size = math.prod(shape[1:])
    walks = np.stack([inner, inner[::-1]])[np.arange(shape[0]) % 2]
    return (walks + size * np.arange(shape[0], dtype=np.int64)[:, None]).ravel()
