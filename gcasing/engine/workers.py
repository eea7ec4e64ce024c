"""A scan's workers (split from :mod:`gcasing.engine.scan`): the slab thread of the fused
pass (:class:`gcasing.engine.fused.SlabThread`: threads of the scan's own process, where
the compiled closure runs), else a pool of forked processes for a large grid, each with
its own evaluator of the robot."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from gcasing._arrays import FloatArray
from gcasing.engine.fused import SlabThread
from gcasing.model.robot import Robot

if TYPE_CHECKING:  # the type only: the scan calls this module
    from gcasing.engine.scan import BatchEvaluator, Columns

__all__ = ["PARALLEL_POSES", "close_workers", "start_workers", "worker_solve"]

PARALLEL_POSES = 20000  # smaller grids are not worth starting processes for


def start_workers(evaluator: BatchEvaluator, poses: int, workers: int) -> Any:
    """The workers of a scan of ``poses`` poses: ``None`` for one; a
    :class:`~gcasing.engine.fused.SlabThread` on ``workers`` threads where the compiled
    closure runs (``evaluator.coded_closure``); else, for a grid of at least
    :data:`PARALLEL_POSES` poses of a robot loaded from a file, a pool of ``workers``
    forked processes running the evaluator's engine (the same rows)."""
    if workers <= 1:
        return None
    if evaluator.coded_closure is not None:
        return SlabThread(workers)
    if evaluator.robot.path is None or poses < PARALLEL_POSES:
        return None
    import multiprocessing

    context = multiprocessing.get_context("fork")
    # Forked workers inherit the robot itself: a parametric file loaded with overrides
    # (--set) is not the file read again.
    engine = "compiled" if evaluator.coded is not None else "numpy"
    factory = type(evaluator)
    return context.Pool(workers, _start_worker, (factory, evaluator.robot, evaluator.tol, engine))


def close_workers(pool: Any, *, stopped: bool) -> None:
    """End a scan's workers; ``stopped`` (an error, Ctrl-C, the consumer closing the
    generator): a pool's slabs still being solved are not wanted."""
    if isinstance(pool, SlabThread):
        pool.close()
    elif pool is not None:
        if stopped:
            pool.terminate()
        pool.close()
        pool.join()


_WORKER: BatchEvaluator | None = None


def _start_worker(factory: Any, robot: Robot, tol: float, engine: str) -> None:
    """Process-pool initializer: every worker builds its own evaluator of the robot
    (``factory``: :class:`gcasing.engine.scan.BatchEvaluator`)."""
    import signal

    # Ctrl-C reaches the whole process group: the scan's process stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the scan's handler (gcasing.io.outputs)
    global _WORKER
    _WORKER = factory(robot, tol=tol, engine=engine)
    if _WORKER is not None and _WORKER.coded is not None:
        from gcasing.engine.compiled import set_threads

        set_threads(1)  # as many processes as cores already


def worker_solve(
    q0: FloatArray, p0: FloatArray, task: Columns
) -> tuple[FloatArray, FloatArray, FloatArray, Columns]:
    """A pool worker's part of a slab: ``BatchEvaluator._solve_part`` of its evaluator."""
    assert _WORKER is not None
    return _WORKER._solve_part(q0, p0, task)
