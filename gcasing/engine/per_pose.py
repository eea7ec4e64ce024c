"""Scans by the per-pose path alone (:class:`gcasing.verdict.analysis.Analyzer`): a
robot the batch does not follow, and the tests' reference of the batch's rows.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from gcasing.io.poses import Grid, serpentine
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.verdict.analysis import Analyzer, PoseResult

__all__ = ["per_pose_blocks", "rows_per_pose"]


def per_pose_blocks(
    analyzer: Analyzer,
    grid: Grid,
    progress: Callable[[int], None] | None = None,
    *,
    depth: int = 1,
) -> Iterator[RowBlock]:
    """The rows of a grid by the per-pose path along the walk of
    :meth:`gcasing.engine.scan.BatchEvaluator.blocks` (the comb of slabs of the grid's
    axes from ``depth`` on, :func:`gcasing.engine.slabs.slab_depth`), a slab a block."""
    shape = grid.shape
    prefix, inner = shape[:depth], shape[depth:]
    size = math.prod(inner)
    walk = serpentine(inner) if inner else np.zeros(1, dtype=np.int64)
    # Per prefix axis, the last assembled result of the walk after the newest slab
    # whose digits after that axis are zero (where the next slab along it starts).
    state: list[PoseResult | None] = [None for _ in prefix]
    previous: PoseResult | None = None
    for b in range(math.prod(prefix)):
        digits = [int(d) for d in np.unravel_index(b, prefix)]
        moved = max((k for k, d in enumerate(digits) if d), default=-1)
        if 0 <= moved < depth - 1:
            previous = state[moved]
        task = grid.task_values(b * size + np.arange(size))
        order = (walk[::-1] if sum(digits) % 2 else walk).tolist()
        rows: list[Any] = [None] * size
        for k in order:
            result = analyzer.at_task({name: float(c[k]) for name, c in task.items()}, previous)
            if result.status == "assembled":
                previous = result
            rows[k] = ScanRow.from_result(result)
        state[max(moved, 0) :] = [previous for _ in prefix[max(moved, 0) :]]
        if progress:
            progress(size)
        yield RowBlock.from_rows(
            rows, analyzer.robot.task, start=b * size, modes=analyzer.modes_of()
        )


def rows_per_pose(
    analyzer: Analyzer,
    poses: Sequence[Any],
    order: Sequence[int],
    progress: Callable[[int], None] | None = None,
) -> list[ScanRow]:
    """Rows of ``poses`` (in their order) by the per-pose path, walking them in ``order``."""
    rows: list[ScanRow | None] = [None] * len(poses)
    for k, result in zip(order, analyzer.along([poses[i] for i in order]), strict=True):
        rows[k] = ScanRow.from_result(result)
        if progress:
            progress(1)
    return [r for r in rows if r is not None]
