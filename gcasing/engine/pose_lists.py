"""Pose lists on the batch: each pose assembled by the per-pose solver from the last
assembled one before it, the verdicts computed in chunks
(:meth:`gcasing.engine.scan.BatchEvaluator.evaluate_list`, ``evaluate_stream``), and the
rows walked in the list's order.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from gcasing.engine.walk import Walker
from gcasing.errors import GcasingError
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.kinematics.assembled import Assembly
from gcasing.verdict.analysis import POSE_FAILURES, PoseResult, invalid_result

if TYPE_CHECKING:  # the type only: the scan calls this module
    from gcasing.engine.scan import BatchEvaluator, Columns, Indices

__all__ = ["CHUNK", "list_block", "put_rows"]

CHUNK = 16384  # poses per batch, so memory stays flat however large the grid


def list_block(
    self: BatchEvaluator,
    items: Sequence[Mapping[str, float] | GcasingError],
    progress: Callable[[int], None] | None,
    walker: Walker,
    offset: int,
    previous: Assembly | None,
) -> tuple[RowBlock, Assembly | None]:
    """:meth:`BatchEvaluator.evaluate_list`'s block of ``items`` (the list's poses from
    ``offset``), the first assembled from ``previous``; and the last assembly, to go on
    from."""
    n = len(items)
    home = self.robot.home_task()
    given: dict[int, ScanRow] = {}
    task = {name: np.zeros(n) for name in self.robot.task}
    closed: Columns = {
        "q": np.zeros((n, self.kinematics.nq)),
        "pose": np.zeros((n, 6)),
        "ok": np.zeros(n, dtype=bool),
    }
    noted = np.zeros(n, dtype=bool)
    for i, item in enumerate(items):
        if progress:
            progress(1)
        if isinstance(item, GcasingError):
            given[i] = ScanRow.from_result(PoseResult({}, "invalid", message=str(item)))
            continue
        requested = {k: float(v) for k, v in item.items()}
        try:
            assembly = self.kinematics.assemble(requested, start=previous)
        except POSE_FAILURES as exc:
            given[i] = ScanRow.from_result(invalid_result(requested, exc))
            continue
        full = {**home, **requested}
        for name in self.robot.task:
            task[name][i] = full[name]
        if not assembly.ok:
            given[i] = ScanRow.from_result(
                PoseResult(full, "unreachable", assembly, message=assembly.message)
            )
            continue
        closed["q"][i], closed["pose"][i], closed["ok"][i] = assembly.q, assembly.pose, True
        noted[i] = bool(assembly.working_mode)  # the per-pose row carries the note
        previous = assembly
    # The verdicts at the per-pose solutions themselves, in chunks.
    done = np.flatnonzero(closed["ok"])
    for begin in range(0, len(done), CHUNK):
        part = done[begin : begin + CHUNK]
        put_rows(closed, part, self._verdicts(closed["q"][part], closed["pose"][part]), n)
    closed["regular"] = closed.get("regular", np.zeros(n, dtype=bool)) & closed["ok"] & ~noted
    return walker.block(offset, task, closed, np.arange(n), given), previous


def put_rows(target: Columns, rows: Indices, source: Columns, n: int) -> None:
    """Scatter the columns of ``source`` into rows ``rows`` of ``target`` (``n`` rows)."""
    for name, value in source.items():
        if name not in target:
            target[name] = np.zeros((n, *value.shape[1:]), dtype=value.dtype)
        target[name][rows] = value
