"""The closure stage of a scan's slab, compiled (issue #25 item 2): for a robot whose
task fixes the pose and whose legs all have compiled closed forms
(:func:`gcasing.engine.tree_plan.uncovered_closure` is ``None``), everything the
compiled verdict reads, pose by pose in one parallel loop
(:func:`gcasing.engine.compiled.closures`): what
:meth:`gcasing.kinematics.batch.BatchKinematics.solve`,
:meth:`~gcasing.kinematics.batch.BatchKinematics.screws`,
:func:`gcasing.verdict.leg_systems.leg_pivots` and
:func:`gcasing.model.robot.pose_twists` give for the stack. numba is imported by the
first call only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine.tree_plan import CodedClosure, coded_closure, uncovered_closure

if TYPE_CHECKING:  # the type only: the scan calls this module
    from gcasing.engine.scan import BatchEvaluator

__all__ = ["ClosureInputs", "closure_inputs", "code_closure"]


@dataclass(frozen=True)
class ClosureInputs:
    """A stack of N poses closed: ``q`` (N, nq), ``pose`` (N, 6) (the coordinates the task
    and motion fix set, ``BatchSolution.pose``), ``ok`` (N,), ``residual`` (N,) in the
    length unit (``BatchSolution``'s), the stacked joint screws (N, R, 6), the platform
    points ``origin`` (N, 3), the leg pivots (N, L, 3), the pose twists (N, 6, 6), and per
    leg its solutions (N, K, C) and their reality (N, K) (``BatchSolution.solutions``,
    pose first: the scan's ``solutions.i`` and ``solutions_ok.i`` columns, which
    :meth:`gcasing.kinematics.legs.ClosedForm.follows` reads). Where a leg does not
    reach, its values in ``q`` are the start's; the screws are those of ``q`` whatever
    ``ok``."""

    q: FloatArray
    pose: FloatArray
    ok: npt.NDArray[np.bool_]
    residual: FloatArray
    screws: FloatArray
    origin: FloatArray
    pivots: FloatArray
    twists: FloatArray
    solutions: list[tuple[FloatArray, npt.NDArray[np.bool_]]]


def closure_inputs(
    coded: CodedClosure,
    pose: FloatArray,
    start: FloatArray,
    tol: float,
    *,
    every: bool = True,
    plain: bool = False,
) -> ClosureInputs:
    """The closure of poses (N, 6) (the task's coordinates set, as ``BatchKinematics.solve``
    sets them) from starts (N, nq), ``tol`` relative to the length scale (the solve's):
    :class:`ClosureInputs`. ``every``: each leg's every solution (``BatchSolution``'s),
    else its working mode's only (the others NaN and not real: all
    ``ClosedForm.follows`` reads, at less cost). ``plain``: the kernels run as Python
    (the reference)."""
    from gcasing.engine.compiled import closures

    q, closed, ok, residual, screws, pivots, twists, flat, flags = closures(
        coded, pose, start, tol, every=every, plain=plain
    )
    n = len(q)
    solutions: list[tuple[Any, Any]] = []
    at = at_ok = 0
    for k, c in coded.solutions:
        values = flat[:, at : at + k * c].reshape(n, k, c)
        solutions.append((values, flags[:, at_ok : at_ok + k] != 0.0))
        at, at_ok = at + k * c, at_ok + k
    return ClosureInputs(
        q,
        closed,
        np.asarray(ok, dtype=np.bool_),
        residual,
        screws,
        closed[:, :3].copy(),
        pivots,
        twists,
        solutions,
    )


def code_closure(evaluator: BatchEvaluator) -> CodedClosure | None:
    """The evaluator's closure as the compiled closure's tables, decided once: ``None``
    unless its verdict is compiled (``evaluator.coded``) and the compiled closure covers
    its robot (:func:`gcasing.engine.tree_plan.uncovered_closure`)."""
    if evaluator.coded is None or uncovered_closure(evaluator.kinematics) is not None:
        return None
    return coded_closure(evaluator.kinematics)
