"""A scan's slab by the fused compiled pass (issue #25 item 2): for a robot the compiled
closure covers (:func:`gcasing.engine.closure.code_closure`), one parallel loop from the
slab's task values and starts to every column the walk reads
(:mod:`gcasing.engine.fused_kernel`, driven by :func:`gcasing.engine.compiled.fused`):
what :func:`gcasing.engine.closure.solve_part` gives for the slab, with the walk's
per-pose checks beside (``follows``: ``ClosedForm.follows``; ``steps.forward`` and
``steps.backward``: each pose's constraint-line signs against its neighbour along the
slab's walk and along it reversed, ``Walker._signs``), written by the kernels into the
arrays the walk reads. numba is imported by the first call only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.engine.coded import named_columns
from gcasing.engine.pose_lists import put_rows
from gcasing.engine.tree_plan import CodedClosure
from gcasing.model.robot import POSE_COORDINATES

if TYPE_CHECKING:  # the type only: the scan calls this module
    from gcasing.engine.scan import BatchEvaluator, Columns, Indices

__all__ = ["BLOCK", "SlabThread", "fused_slab", "submit_fused"]

BLOCK = 64
"""Poses a block of the fused loop (one task a thread takes at a time)."""


def _groups(evaluator: BatchEvaluator) -> tuple[Any, Any]:
    """The plan's groups of constraint lines (``Plan.groups``) as the kernels' tables: the
    lines' indices, group after group, and each group's offset (G + 1,)."""
    assert evaluator.plan is not None
    groups = evaluator.plan.groups
    rows = np.array([r for _, group in groups for r in group], dtype=np.int64)
    at = np.cumsum([0, *(len(group) for _, group in groups)]).astype(np.int64)
    return rows, at


def fused_slab(
    evaluator: BatchEvaluator,
    coded: CodedClosure,
    q0: FloatArray,
    p0: FloatArray,
    task: Columns,
    tight: float,
    walk: Indices | None,
    threads: int = 1,
    *,
    plain: bool = False,
) -> Columns:
    """The columns of a slab of N poses walked in ``walk`` order (a permutation of
    ``range(N)``; ``None``: no walk, no steps), from starts ``q0`` (N, nq) and platform
    poses ``p0`` (N, 6) with the task's coordinates set to ``task``: ``q``, ``pose``,
    ``ok``, ``regular`` (false where not ``ok``), the verdict columns
    (:func:`gcasing.engine.coded.named_columns`; zeros where the pose did not close),
    ``follows`` (N,), ``steps.forward`` and ``steps.backward`` (N, groups) and ``walk``
    (the order they refer to); on ``threads`` threads. ``plain``: the kernels run as
    Python (the reference; slow)."""
    from gcasing.engine.compiled import fused

    coded_plan = evaluator.coded
    assert coded_plan is not None
    n = len(q0)
    given = np.array(p0, dtype=float)
    for name, column in task.items():
        given[:, POSE_COORDINATES.index(name)] = column
    q, pose = np.empty((n, coded.nq)), np.empty((n, 6))
    ok, residual = np.empty(n, dtype=np.bool_), np.empty(n)
    out = np.empty((n, coded_plan.width))
    regular = np.empty(n, dtype=np.bool_)
    follows = np.empty(n, dtype=np.bool_)
    rows, at = _groups(evaluator)
    forward, backward = np.ones((n, len(at) - 1)), np.ones((n, len(at) - 1))
    order = np.ascontiguousarray(np.zeros(0) if walk is None else walk, dtype=np.int64)
    blocks = np.unique(np.r_[np.arange(0, n, BLOCK), n]).astype(np.int64)
    arguments = (
        blocks, order, given, np.ascontiguousarray(q0, dtype=float), coded.ints, coded.floats,
        float(coded.scale), coded_plan.tables, coded_plan.extra,
        float(evaluator.robot.length_scale), float(evaluator.tol), coded_plan.thresholds,
        coded_plan.frame, float(tight), int(coded.rows), int(coded.legs),
        int(coded_plan.constraints), rows, at, q, pose, ok, residual, out, regular, follows,
        forward, backward,
    )  # fmt: skip
    fused(arguments, threads, plain=plain)
    columns = named_columns(evaluator, out)
    columns.update(
        {
            "q": q,
            "pose": pose,
            "ok": ok,
            "regular": regular,
            "follows": follows,
        }
    )
    if walk is not None:
        columns.update({"steps.forward": forward, "steps.backward": backward, "walk": order})
    _newton_rest(evaluator, coded, columns, q0, p0, task)
    return columns


def _newton_rest(
    evaluator: BatchEvaluator,
    coded: CodedClosure,
    columns: Columns,
    q0: FloatArray,
    p0: FloatArray,
    task: Columns,
) -> None:
    """Where the task leaves pose coordinates free, the poses the compiled closure did not
    close (its small solve did not settle, a leg did not reach) solved again as
    :meth:`gcasing.kinematics.batch.BatchKinematics.solve` retries them, by Newton
    (``BatchEvaluator._solve_part``, numpy): their ``q``, ``pose``, ``ok``, verdict
    columns and ``follows`` (``ClosedForm.follows``) replaced in ``columns``; the walk's
    steps, computed against the poses the kernels left, are then dropped (the walk
    computes its own, ``Walker._signs``)."""
    if coded.free.size == 0:
        return
    rest = np.flatnonzero(np.logical_not(columns["ok"]))
    if rest.size == 0:
        return
    part = {name: values[rest] for name, values in task.items()}
    q, pose, solved, values = evaluator._solve_part(q0[rest], p0[rest], part)
    ok = np.asarray(solved, dtype=bool)
    columns["q"][rest], columns["pose"][rest], columns["ok"][rest] = q, pose, ok
    closed = rest[ok]
    if closed.size == 0:
        return
    put_rows(columns, closed, values, len(q0))
    legs = evaluator.kinematics.legs
    assert legs is not None  # a robot the compiled closure covers
    columns["follows"][closed] = legs.follows(pose[ok], q[ok], q0[closed])
    columns.pop("steps.forward", None)
    columns.pop("steps.backward", None)


class SlabThread:
    """One thread beside the scan's, which runs the fused pass of the next slab (numba
    releases the GIL: it computes while the scan's thread walks and writes this slab's
    rows), on ``threads`` numba threads of its own."""

    def __init__(self, threads: int) -> None:
        from concurrent.futures import ThreadPoolExecutor

        self.threads = threads
        self.executor = ThreadPoolExecutor(1, thread_name_prefix="gcasing-slab")

    def close(self) -> None:
        """Wait for the slab under way (a pass cannot be stopped; it is short) and end the
        thread."""
        self.executor.shutdown(wait=True, cancel_futures=True)


def submit_fused(
    evaluator: BatchEvaluator,
    coded: CodedClosure,
    q0: FloatArray,
    p0: FloatArray,
    task: Columns,
    tight: float,
    walk: Indices | None,
    thread: SlabThread | None,
    workers: int,
) -> Callable[[], Columns]:
    """Start :func:`fused_slab` on ``thread`` (or run it here, on ``workers`` threads, when
    there is none) and return what collects its columns (``BatchEvaluator._submit``'s
    contract)."""
    if thread is None:
        columns = fused_slab(evaluator, coded, q0, p0, task, tight, walk, workers)
        return lambda: columns
    future = thread.executor.submit(
        fused_slab, evaluator, coded, q0, p0, task, tight, walk, thread.threads
    )
    return future.result
