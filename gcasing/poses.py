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
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, overload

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


Pose = dict[str, float]
"""Task coordinate (or actuated joint) name → value."""


def _number(value: str | float, what: str) -> float:
    """:func:`gcasing.inputs.number`, its error a :class:`PoseInputError`."""
    from gcasing import inputs

    try:
        return inputs.number(value, what)
    except ValueError as exc:
        raise PoseInputError(str(exc)) from None


def _values(text: str, names: Sequence[str], what: str) -> Pose:
    if not text.strip():
        raise PoseInputError(f"{what} {text!r}: no values")
    items = [item.strip() for item in text.split(",")]
    if items[-1] == "" and len(items) > 1:
        items.pop()  # a trailing comma
    if "" in items:
        raise PoseInputError(f"{what} {text!r}: value {items.index('') + 1} is empty")
    if all("=" in item for item in items):
        out: Pose = {}
        for item in items:
            name, value = (part.strip() for part in item.split("=", 1))
            if name not in names:
                raise PoseInputError(
                    f"{what} {text!r}: unknown name {name!r} (expected: {', '.join(names)})"
                )
            if name in out:
                raise PoseInputError(f"{what} {text!r}: {name} is given twice")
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


def parse_pose(text: str, robot: Robot, *, what: str = "pose") -> Pose:
    """Task coordinates from ``"0,0,0.35"`` (task order) or ``"x=0.1,z=0.3"``; every
    value a decimal number (:func:`gcasing.inputs.number`), each name at most once.
    ``what`` names the text in an error's message.

    Examples
    --------
    >>> from gcasing.loader import load
    >>> robot = load("robots/3-upu.yaml")
    >>> parse_pose("0, 0.01, 0.3", robot)
    {'x': 0.0, 'y': 0.01, 'z': 0.3}
    >>> parse_pose("z=0.3", robot)
    {'z': 0.3}
    >>> parse_pose("z=0.3,z=0.4", robot)
    Traceback (most recent call last):
    gcasing.poses.PoseInputError: pose 'z=0.3,z=0.4': z is given twice
    """
    return _values(text, robot.task, what)


def parse_actuators(text: str, robot: Robot, *, what: str = "actuators") -> Pose:
    """Actuator values from ``"0.1,0.1,0.1"`` (actuated-joint order) or ``"P1=0.1,..."``."""
    names = [j.name for j in robot.actuated_joints()]
    return _values(text, names, what)


def read_poses(path: str | Path, robot: Robot) -> Iterator[Pose | PoseInputError]:
    """Poses from a CSV file (header = task coordinate names) or a YAML list of mappings.

    A CSV file is read a line at a time as the poses are asked for, so memory does
    not grow with the file; a YAML file is read whole (at most
    :data:`gcasing.inputs.MAX_POSE_FILE_BYTES`). Problems with the whole file (it
    cannot be read, a column that is not a task coordinate, YAML that is not a list)
    raise :class:`PoseInputError` here, before any pose; a bad row is a
    :class:`PoseInputError` item in its place, so a batch reports it and goes on.
    """
    from gcasing import inputs
    from gcasing.errors import DescriptionError

    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        try:
            text = inputs.read_text(path, limit=inputs.MAX_POSE_FILE_BYTES, what="pose file")
        except DescriptionError as exc:
            raise PoseInputError(str(exc)) from None
        return iter(_poses_from_yaml(text, path, robot))
    lines = inputs.read_lines(path, limit=inputs.MAX_POSE_FILE_BYTES, what="pose file")
    rows = csv.reader(lines)
    try:
        header = _csv_header(rows, path, robot)
    except DescriptionError as exc:
        raise PoseInputError(str(exc)) from None
    return _poses_from_csv(rows, header, path)


def _blank(row: list[str]) -> bool:
    return not row or (len(row) == 1 and not row[0].strip())


def _next_row(rows: Iterator[list[str]]) -> list[str] | None:
    """The next row that is not blank (None at the end)."""
    for row in rows:
        if not _blank(row):
            return row
    return None


def _csv_header(rows: Any, path: Path, robot: Robot) -> list[str]:
    try:
        first = _next_row(rows)
    except csv.Error as exc:
        raise PoseInputError(f"{path}:{rows.line_num}: not CSV: {exc}") from None
    if first is None:
        raise PoseInputError(f"{path}: empty pose file")
    header = [h.strip() for h in first]
    where = f"{path}:{rows.line_num}"
    for column in header:
        if column not in robot.task:
            raise PoseInputError(
                f"{where}: column {column!r} is not a task coordinate of {robot.name} "
                f"(task coordinates: {', '.join(robot.task)})"
            )
        if header.count(column) > 1:
            raise PoseInputError(f"{where}: column {column!r} is given twice")
    return header


def _poses_from_csv(rows: Any, header: list[str], path: Path) -> Iterator[Pose | PoseInputError]:
    """The rows after the header, one pose (or the error of its row) at a time."""
    from gcasing.errors import DescriptionError

    while True:
        try:
            row = _next_row(rows)
        except csv.Error as exc:
            yield PoseInputError(f"{path}:{rows.line_num}: not CSV: {exc}")
            continue
        except DescriptionError as exc:  # the file itself (not UTF-8, too large)
            raise PoseInputError(str(exc)) from None
        if row is None:
            return
        where = f"{path}:{rows.line_num}"
        if len(row) != len(header):
            yield PoseInputError(f"{where}: {len(row)} values for {len(header)} columns")
            continue
        try:
            yield {h: _number(v, f"{where}, {h}") for h, v in zip(header, row, strict=True)}
        except PoseInputError as exc:
            yield exc


def _poses_from_yaml(text: str, path: Path, robot: Robot) -> list[Pose | PoseInputError]:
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
    out: list[Pose | PoseInputError] = []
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
            out.append({str(k): _number(v, f"{where}, {k}") for k, v in item.items()})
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
