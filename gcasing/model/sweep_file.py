"""Sweep files: one robot file, many designs, the same gate for each (``gcasing sweep``).

.. code-block:: yaml

    robot: 3-upu-parametric.yaml  # relative to this file; a file with parameters
    parameters:                   # name -> [start, stop, count]: a grid of designs
      a: [0.20, 0.40, 5]
      b: [0.10, 0.20, 3]
    workspace:                    # as a design file's (or poses, poses_file)
      x: [0.0, 0.3, 31]
    margin: 0.003
    measure: sigma_ratio

With ``sample: {method: random | lhs, count: N, seed: S}`` the parameters are
ranges ``[low, high]`` sampled ``N`` times instead. :func:`read_sweep` reads and checks
the file (:class:`Sweep`); the designs are evaluated by :mod:`gcasing.engine.sweep`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gcasing.model.design import (
    SETTING_PROPERTIES,
    WORKSPACE_PROPERTIES,
    Located,
    Settings,
    Workspace,
    read_settings,
    read_workspace,
)

__all__ = [
    "MAX_DESIGNS",
    "MAX_SWEEP_POSES",
    "SWEEP_SCHEMA",
    "Sweep",
    "grid_designs",
    "lhs_designs",
    "random_designs",
    "read_sweep",
]

MAX_DESIGNS = 10**6  # designs of one sweep (each row is kept for the table's order)
MAX_SWEEP_POSES = 10**12  # designs × poses of a grid or list workspace

SWEEP_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "gcasing design sweep",
    "type": "object",
    "additionalProperties": False,
    "required": ["robot", "parameters"],
    "properties": {
        "robot": {"type": "string", "minLength": 1},
        "parameters": {
            "type": "object",
            "minProperties": 1,
            "propertyNames": {"pattern": "^[A-Za-z_][A-Za-z0-9_]*$"},
            "patternProperties": {  # not additionalProperties: see design.py
                "": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3}
            },
        },
        "sample": {
            "type": "object",
            "additionalProperties": False,
            "required": ["method", "count", "seed"],
            "properties": {
                "method": {"enum": ["random", "lhs"]},
                "count": {"type": "number", "minimum": 1, "maximum": MAX_DESIGNS},
                "seed": {"type": "number", "minimum": 0},
            },
        },
        **WORKSPACE_PROPERTIES,
        **SETTING_PROPERTIES,
    },
}


# --- sampling ---------------------------------------------------------------------------


def grid_designs(ranges: Mapping[str, tuple[float, float, int]]) -> np.ndarray:
    """The designs of a grid, shape (designs, parameters), in row-major order (the first
    parameter varies slowest), each axis's values as ``np.linspace`` computes them.

    >>> grid_designs({"a": (0.0, 0.4, 3), "b": (0.1, 0.2, 2)}).tolist()
    [[0.0, 0.1], [0.0, 0.2], [0.2, 0.1], [0.2, 0.2], [0.4, 0.1], [0.4, 0.2]]
    """
    from gcasing.io.poses import Grid

    grid = Grid(dict(ranges), {name: start for name, (start, _, _) in ranges.items()})
    values = grid.task_values(np.arange(grid.size))
    return np.column_stack([values[name] for name in ranges])


def random_designs(bounds: Sequence[tuple[float, float]], count: int, seed: int) -> np.ndarray:
    """``count`` designs uniform in the box ``bounds`` (numpy's PCG64 Generator of
    ``seed``), shape (count, parameters).

    >>> random_designs([(0.0, 1.0), (10.0, 20.0)], 2, seed=0).round(3).tolist()
    [[0.637, 12.698], [0.041, 10.165]]
    """
    low, high = _box(bounds)
    u = np.random.default_rng(seed).random((count, len(low)))
    return np.asarray(low + u * (high - low))


def lhs_designs(bounds: Sequence[tuple[float, float]], count: int, seed: int) -> np.ndarray:
    """``count`` designs of a Latin hypercube in the box ``bounds``, shape (count,
    parameters): each parameter's range cut into ``count`` equal strata, each stratum
    holding one design, at a uniform position within it, the strata of the parameters
    paired by independent random permutations (McKay, Beckman and Conover 1979,
    *Technometrics* 21 (2), 239–245, Sec. 2.3). Numpy's PCG64 Generator of ``seed``.

    >>> designs = lhs_designs([(0.0, 1.0), (0.0, 1.0)], 4, seed=1)
    >>> sorted(np.floor(designs[:, 0] * 4).tolist()), sorted(np.floor(designs[:, 1] * 4).tolist())
    ([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 3.0])
    """
    low, high = _box(bounds)
    rng = np.random.default_rng(seed)
    u = np.empty((count, len(low)))
    for j in range(len(low)):
        # Stratum perm[i] of parameter j holds design i, at a uniform offset in it.
        u[:, j] = (rng.permutation(count) + rng.random(count)) / count
    return np.asarray(low + u * (high - low))


def _box(bounds: Sequence[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    box = np.asarray(bounds, dtype=float).reshape(-1, 2)
    return box[:, 0], box[:, 1]


# --- the sweep file ---------------------------------------------------------------------


@dataclass(frozen=True)
class Sweep:
    """A sweep file read: the robot file, the designs (``values``, one row a design, a
    column a parameter), the workspace and the gate's settings."""

    path: Path
    robot: Path
    names: tuple[str, ...]
    values: np.ndarray
    workspace: Workspace
    settings: Settings
    sampling: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.values)

    def design(self, index: int) -> dict[str, float]:
        """Design ``index`` as parameter name → value."""
        return dict(zip(self.names, self.values[index].tolist(), strict=True))

    @property
    def designs(self) -> Sequence[dict[str, float]]:
        """Every design, made when asked for (a sweep may hold 10^6)."""
        from gcasing.io.poses import Lazy

        return Lazy(len(self), self.design)


def read_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; a problem raises a one-line DescriptionError
    naming the file, the line, the element and the value. The paths it names stay
    inside its folder's tree (or ``--root``: :func:`gcasing.io.inputs.referenced`)."""
    file = Located.read(Path(path), "sweep file")
    file.check_schema(SWEEP_SCHEMA, whole="sweep")
    data = file.data
    settings = read_settings(file)
    workspace = read_workspace(file)
    names = tuple(data["parameters"])
    sample = data.get("sample")
    box: list[tuple[float, float]] = []
    ranges: dict[str, tuple[float, float, int]] = {}
    for name, spec in data["parameters"].items():
        at = ("parameters", name)
        if sample is None:
            if len(spec) != 3:
                raise file.error(
                    "a grid of designs takes [start, stop, count] (or give sample: to "
                    f"sample [low, high]), got {len(spec)} values",
                    at,
                )
            ranges[name] = (
                file.number(spec[0], (*at, 0)),
                file.number(spec[1], (*at, 1)),
                file.count(spec[2], (*at, 2)),
            )
            continue
        if len(spec) != 2:
            raise file.error(f"a sampled parameter takes [low, high], got {len(spec)} values", at)
        low, high = file.number(spec[0], (*at, 0)), file.number(spec[1], (*at, 1))
        if low > high:
            raise file.error(f"low {low!r} is above high {high!r}", at)
        box.append((low, high))
    if sample is None:
        count = math.prod(c for _, _, c in ranges.values())
        if count > MAX_DESIGNS:
            raise file.error(
                f"a grid of {count} designs: at most {MAX_DESIGNS} (sample some with "
                "sample: {method: lhs, count: N, seed: S})",
                ("parameters",),
            )
        values = grid_designs(ranges)
        sampling: dict[str, Any] = {"method": "grid"}
    else:
        sampler = lhs_designs if sample["method"] == "lhs" else random_designs
        size = file.count(sample["count"], ("sample", "count"))
        seed = file.count(sample["seed"], ("sample", "seed"), least=0)
        values = sampler(box, size, seed)
        sampling = {**sample, "count": size, "seed": seed}
    poses = workspace.size()
    if poses is not None and poses * len(values) > MAX_SWEEP_POSES:
        raise file.error(
            f"{len(values)} designs × {poses} poses: at most {MAX_SWEEP_POSES:.0e} poses in all"
        )
    return Sweep(
        path=file.path,
        robot=file.path_at("robot"),
        names=names,
        values=values,
        workspace=workspace,
        settings=settings,
        sampling=sampling,
    )
