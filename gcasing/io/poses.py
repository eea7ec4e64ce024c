"""Pose requests from the command line and from files: values, CSV/YAML lists, grids.

Positional values follow the robot's task coordinates (or actuated joints) in
order; ``name=value`` pairs may be given instead. Problems with a whole file
raise :class:`PoseInputError` (exit code 2 at the command line); a bad row of a
pose file becomes an error item in the list, so a batch reports it on its row
and goes on.
"""

from __future__ import annotations

import csv
import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import overload

import numpy as np

from gcasing.errors import GcasingError
from gcasing.io.inputs import excerpt
from gcasing.model.robot import Robot

__all__ = [
    "Grid",
    "GridPoses",
    "Lazy",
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
    """:func:`gcasing.io.inputs.number`, its error a :class:`PoseInputError`."""
    from gcasing.io import inputs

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
    value a decimal number (:func:`gcasing.io.inputs.number`), each name at most once.
    ``what`` names the text in an error's message.

    Examples
    --------
    >>> from gcasing.model.loader import load
    >>> robot = load("robots/3-upu.yaml")
    >>> parse_pose("0, 0.01, 0.3", robot)
    {'x': 0.0, 'y': 0.01, 'z': 0.3}
    >>> parse_pose("z=0.3", robot)
    {'z': 0.3}
    >>> parse_pose("z=0.3,z=0.4", robot)
    Traceback (most recent call last):
    gcasing.io.poses.PoseInputError: pose 'z=0.3,z=0.4': z is given twice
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
    :data:`gcasing.io.inputs.MAX_POSE_FILE_BYTES`). Problems with the whole file (it
    cannot be read, a column that is not a task coordinate, YAML that is not a list,
    no pose at all) raise :class:`PoseInputError` here, before any pose; a bad row is
    a :class:`PoseInputError` item in its place, naming its line, so a batch reports
    it and goes on. A CSV line is a row: each physical line is parsed on its own, so
    a bad line (not UTF-8, too long, a quote left open, a wrong number of values) is
    one bad row and never takes the rows after it.
    """
    from gcasing.errors import DescriptionError
    from gcasing.io import inputs

    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        try:
            text = inputs.read_text(path, limit=inputs.MAX_POSE_FILE_BYTES, what="pose file")
        except DescriptionError as exc:
            raise PoseInputError(str(exc)) from None
        poses = _poses_from_yaml(text, path, robot)
        if not poses:
            raise PoseInputError(f"{path}: no poses: the list is empty")
        return iter(poses)
    try:
        lines = inputs.read_lines(path, limit=inputs.MAX_POSE_FILE_BYTES, what="pose file")
        rows = _csv_rows(lines, path)
        header, where = _csv_header(rows, path, robot)
        first = next(rows, None)
    except DescriptionError as exc:
        raise PoseInputError(str(exc)) from None
    if first is None:
        raise PoseInputError(f"{where}: no poses after the header")
    return _poses_from_csv(itertools.chain([first], rows), header, path)


_REASON_CHARS = 300  # the longest reason of a bad row (its value excerpt cut short)


def _bad_row(message: str) -> PoseInputError:
    """The error item of a bad row: its message made one printable line
    (:func:`gcasing.text.shown`), cut to :data:`_REASON_CHARS`."""
    from gcasing.text import shown

    return PoseInputError(shown(message, limit=_REASON_CHARS))


def _csv_rows(
    lines: Iterator[str | Exception], path: Path
) -> Iterator[tuple[int, list[str] | PoseInputError]]:
    """(line number, fields) of each line that is not blank, every physical line parsed
    on its own (quoting cannot join lines: a quote left open is that line's error); a
    line that cannot be read or parsed gives its error in place of its fields."""
    for number, line in enumerate(lines, start=1):
        if isinstance(line, Exception):  # not UTF-8, too long (gcasing.io.inputs.read_lines)
            yield number, _bad_row(str(line))
            continue
        text = line.removesuffix("\n").removesuffix("\r")
        try:
            row = next(csv.reader([text], strict=True), [])
        except csv.Error as exc:
            yield number, _bad_row(f"{path}:{number}: not CSV: {exc}")
            continue
        if not _blank(row):
            yield number, row


def _blank(row: list[str]) -> bool:
    return not row or (len(row) == 1 and not row[0].strip())


def _csv_header(
    rows: Iterator[tuple[int, list[str] | PoseInputError]], path: Path, robot: Robot
) -> tuple[list[str], str]:
    """The header's columns and where it is (``path:line``)."""
    first = next(rows, None)
    if first is None:
        raise PoseInputError(f"{path}: empty pose file")
    number, fields = first
    if isinstance(fields, PoseInputError):
        raise fields
    header = [h.strip() for h in fields]
    where = f"{path}:{number}"
    for column in header:
        if column not in robot.task:
            raise PoseInputError(
                f"{where}: column {excerpt(column)} is not a task coordinate of {robot.name} "
                f"(task coordinates: {', '.join(robot.task)})"
            )
        if header.count(column) > 1:
            raise PoseInputError(f"{where}: column {excerpt(column)} is given twice")
    return header, where


def _poses_from_csv(
    rows: Iterator[tuple[int, list[str] | PoseInputError]], header: list[str], path: Path
) -> Iterator[Pose | PoseInputError]:
    """The rows after the header, one pose (or the error of its row) at a time."""
    from gcasing.errors import DescriptionError

    try:
        for number, row in rows:
            if isinstance(row, PoseInputError):
                yield row
                continue
            yield _csv_pose(row, header, f"{path}:{number}")
    except DescriptionError as exc:  # the file itself (too large, cannot be read)
        raise PoseInputError(str(exc)) from None


def _csv_pose(row: list[str], header: list[str], where: str) -> Pose | PoseInputError:
    """The pose of one row, or its error."""
    if len(row) != len(header):
        return _bad_row(f"{where}: {len(row)} values for {len(header)} columns")
    try:
        return {h: _number(v, f"{where}, {h}") for h, v in zip(header, row, strict=True)}
    except PoseInputError as exc:
        return _bad_row(str(exc))


def _poses_from_yaml(text: str, path: Path, robot: Robot) -> list[Pose | PoseInputError]:
    from gcasing.errors import DescriptionError
    from gcasing.io import yaml_reader

    try:
        data = yaml_reader.load(text, str(path))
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
            out.append(PoseInputError(f"{where}: expected a mapping, got {excerpt(item)}"))
            continue
        unknown = [k for k in item if k not in robot.task]
        if unknown:
            out.append(
                PoseInputError(
                    f"{where}: {excerpt(unknown[0])} is not a task coordinate "
                    f"(task coordinates: {', '.join(robot.task)})"
                )
            )
            continue
        try:
            out.append({str(k): _number(v, f"{where}, {k}") for k, v in item.items()})
        except PoseInputError as exc:
            out.append(exc)
    return out


class Lazy(Sequence[dict[str, float]]):
    """``size`` mappings made when asked for, item ``k`` by ``make(k)`` (a grid's poses,
    a sweep's designs: there may be 10^9 of them)."""

    def __init__(self, size: int, make: Callable[[int], dict[str, float]]) -> None:
        self._size, self._make = size, make

    def __len__(self) -> int:
        return self._size

    @overload
    def __getitem__(self, index: int) -> dict[str, float]: ...

    @overload
    def __getitem__(self, index: slice) -> list[dict[str, float]]: ...

    def __getitem__(self, index: int | slice) -> dict[str, float] | list[dict[str, float]]:
        if isinstance(index, slice):
            return [self[k] for k in range(*index.indices(len(self)))]
        if not -len(self) <= index < len(self):
            raise IndexError(index)
        return self._make(index % len(self))


class GridPoses(Lazy):
    """The poses of a grid in grid order, made when asked for (a grid may hold 10^9)."""

    def __init__(self, grid: Grid) -> None:
        def pose(k: int) -> dict[str, float]:
            values = grid.task_values(np.array([k]))
            return {name: float(column[0]) for name, column in values.items()}

        super().__init__(grid.size, pose)


@dataclass(frozen=True)
class Grid:
    """A scan grid: axes (name → ``(start, stop, count)``) over the home pose, in
    row-major grid order.

    Nothing of the size of the grid is stored: :meth:`task_values` computes the
    coordinates of any indices from the indices (the values ``np.linspace`` gives),
    ``poses`` the pose dictionaries, and :meth:`walk` any stretch of a serpentine
    that visits every pose once moving to a neighbour at each step, so continuation
    follows one working mode across the grid.
    """

    ranges: dict[str, tuple[float, float, int]]
    home: dict[str, float]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(count for _, _, count in self.ranges.values())

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def axes(self) -> dict[str, np.ndarray]:
        """Every axis's values (made here: for grids small enough to draw)."""
        return {name: self.axis(name, np.arange(spec[2])) for name, spec in self.ranges.items()}

    @property
    def poses(self) -> GridPoses:
        return GridPoses(self)

    @property
    def order(self) -> np.ndarray:
        """The whole serpentine (for small grids; :meth:`walk` gives a stretch)."""
        return self.walk(0, self.size)

    def walk(self, begin: int, end: int) -> np.ndarray:
        """Positions ``begin`` to ``end`` of the serpentine: :func:`serpentine`."""
        return serpentine(self.shape, begin, end)

    def axis(self, name: str, index: np.ndarray) -> np.ndarray:
        """Values of axis ``name`` at ``index``, as ``np.linspace`` computes them."""
        start, stop, count = self.ranges[name]
        i = np.asarray(index, dtype=np.int64)
        div = count - 1
        y = i.astype(float)
        if div > 0:
            step = (stop - start) / div
            y = y / div * (stop - start) if step == 0 else y * step
        else:
            y = y * (stop - start)
        y = y + start
        if div > 0:
            y[i == div] = stop
        return np.asarray(y, dtype=float)

    def task_values(self, index: np.ndarray) -> dict[str, np.ndarray]:
        """Task coordinates (robot order, home values off the axes) of grid indices."""
        index = np.asarray(index, dtype=np.int64)
        cells = np.unravel_index(index, self.shape)
        axis_of = {name: k for k, name in enumerate(self.ranges)}
        return {
            name: self.axis(name, cells[axis_of[name]])
            if name in axis_of
            else np.full(len(index), value)
            for name, value in self.home.items()
        }


MAX_POSES = 10**15  # poses of a grid (grid indices stay 64-bit integers)


def grid_from_ranges(ranges: Sequence[str], robot: Robot) -> Grid:
    """A grid from ``NAME=START:STOP:COUNT`` items; other task coordinates at home values.

    ``COUNT`` is written in digits (no sign, exponent or underscore); the grid holds
    at most ``MAX_POSES`` poses.

    Examples
    --------
    >>> from gcasing.model.loader import load
    >>> grid = grid_from_ranges(["x=-0.1:0.1:3", "y=0:0.1:2"], load("robots/3-upu.yaml"))
    >>> grid.shape, grid.order.tolist()
    ((3, 2), [0, 1, 3, 2, 4, 5])
    >>> grid.poses[3]
    {'x': 0.0, 'y': 0.1, 'z': 0.35}
    """
    if not ranges:
        raise PoseInputError("a scan needs at least one --range NAME=START:STOP:COUNT")
    axes: dict[str, tuple[float, float, int]] = {}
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
        digits = parts[2].strip()
        if not (digits.isascii() and digits.isdigit()):
            raise PoseInputError(
                f"range {item!r}: count {parts[2]!r} is not a whole number written in digits"
            )
        count = int(digits) if len(digits) <= 17 else MAX_POSES + 1
        if count < 1:
            raise PoseInputError(f"range {item!r}: count must be at least 1, got {count}")
        axes[name] = (start, stop, count)
        if math.prod(c for _, _, c in axes.values()) > MAX_POSES:
            raise PoseInputError(
                f"range {item!r}: the grid would hold more than {MAX_POSES:.0e} poses"
            )
    return Grid(axes, robot.home_task())


def serpentine(shape: Sequence[int], begin: int = 0, end: int | None = None) -> np.ndarray:
    """Indices (row-major) of positions ``begin`` to ``end`` (default: all) of a
    boustrophedon walk through a grid of ``shape``.

    The walk runs along the last axis, forwards or backwards, stepping the axes before
    it as a serpentine of one dimension less: axis ``j`` runs backwards where the
    position counted in whole passes over axes ``j`` onwards is odd. So any stretch is
    computed from its positions alone, in memory of its length.

    >>> serpentine((2, 3)).tolist()
    [0, 1, 2, 5, 4, 3]
    >>> serpentine((2, 3), 2, 5).tolist()
    [2, 5, 4]
    """
    size = math.prod(shape)
    end = size if end is None else min(end, size)
    position = np.arange(begin, max(begin, end), dtype=np.int64)
    index = np.zeros_like(position)
    after = size  # poses in one pass over axes j onwards
    for n in shape:
        passes = position // after
        after //= n
        digit = (position // after) % n
        index = index * n + np.where(passes % 2 == 0, digit, n - 1 - digit)
    return index
