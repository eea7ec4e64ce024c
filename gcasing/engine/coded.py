"""The compiled verdict as a scan calls it: the home plan coded as tables, and the
compiled kernels' output as the batch's columns (:mod:`gcasing.engine.compiled`,
:mod:`gcasing.engine.pose_kernel`; the default, ``GCASING_ENGINE=numpy`` asks for numpy's).

The thresholds the kernels read are the constants of the numpy path
(:mod:`gcasing.verdict.lines`, :mod:`gcasing.verdict.jacobian`,
:mod:`gcasing.verdict.conditions`, :mod:`gcasing.engine.batch_verdict`), passed as data.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.classify import DEFAULT_CASE_TOL
from gcasing.engine import kernels
from gcasing.engine.batch_verdict import (
    _FALLBACK_CONDITION,
    _FALLBACK_SIGMA,
    _PARALLEL,
    _TWO,
)
from gcasing.engine.plan import CodedPlan, coded_plan, uncovered
from gcasing.engine.pose_kernel import O_LINES, O_THREE, O_TWO
from gcasing.errors import GcasingError
from gcasing.model.robot import POSE_COORDINATES, pose_twists
from gcasing.text import shown
from gcasing.verdict.analysis import _ASPECT_TOL
from gcasing.verdict.conditions import MEET_GAP
from gcasing.verdict.jacobian import SIGMA_GRAM_GUARD
from gcasing.verdict.leg_systems import leg_pivots
from gcasing.verdict.lines import (
    _LINE_MARGIN,
    _PITCH_TOL,
    _REFERENCE,
    _REFERENCE_FRAME,
    _TIE,
    CLEAR_RANK,
    ROUNDING,
)

if TYPE_CHECKING:  # the type only: the scan calls this module
    from gcasing.engine.scan import BatchEvaluator, Columns

__all__ = [
    "AUTO_POSES",
    "ENGINE",
    "ENGINES",
    "chosen_engine",
    "code_plan",
    "compiled_columns",
    "named_columns",
    "verdict_columns",
]

ENGINE = "auto"
"""The batch's engine unless ``GCASING_ENGINE`` says otherwise: ``compiled``
(:mod:`gcasing.engine.compiled`: the verdict, and the closure where
:func:`gcasing.engine.tree_plan.uncovered_closure` covers the robot, pose by pose; numba,
compiled on first use and cached on disk), ``numpy`` (:mod:`gcasing.engine.batch_verdict`
and :mod:`gcasing.kinematics.batch`: the reference the tests compare it with, and the
engine of plans the compiled one does not cover), or ``auto``: compiled for a workload of
at least :data:`AUTO_POSES` poses, numpy below. The same rows either way, to rounding
(docs/performance.md, "#25 at the end of session 13")."""

AUTO_POSES = 32_768
"""Where ``auto`` turns to the compiled engine: loading it (numba's import and its cache)
costs a process about 0.7 s, and it saves about 22 µs a 3-UPU pose against numpy
(docs/performance.md, "#25 at the end of session 13"): even from about 32 000 poses."""


ENGINES = ("auto", "compiled", "numpy")


def chosen_engine(engine: str | None = None) -> str:
    """``engine`` if given, else ``GCASING_ENGINE``, else :data:`ENGINE`; anything but
    :data:`ENGINES` is a :class:`~gcasing.errors.GcasingError` naming it."""
    chosen = engine or os.environ.get("GCASING_ENGINE") or ENGINE  # set but empty: unset
    if chosen not in ENGINES:
        where = "engine" if engine else "GCASING_ENGINE"
        raise GcasingError(
            f"{where}: unknown engine '{shown(chosen, 40)}' (expected auto, compiled or numpy)"
        )
    return chosen


def code_plan(self: BatchEvaluator) -> CodedPlan | None:
    """The plan as tables for the compiled verdict (gcasing.engine.compiled), decided
    once: ``None`` for a plan it does not cover yet (gcasing.engine.plan.uncovered)
    or unless the evaluator's engine is ``compiled`` or ``auto``."""
    plan, home = self.plan, self.home.assembly
    if plan is None or home is None or uncovered(plan) is not None:
        return None
    if self.engine not in ("compiled", "auto"):
        return None
    return coded_plan(
        plan,
        [chain.stacked().shape[0] for chain in home.chains],
        [j.name for j in self.robot.actuated_joints()],
        [POSE_COORDINATES.index(name) for name in self.robot.task],
        self.robot.free_pose(),
        self.analyzer.reference_aspect,
        _thresholds(),
        np.concatenate([_REFERENCE[None], _REFERENCE_FRAME]),
    )


def compiled_columns(
    self: BatchEvaluator,
    q: FloatArray,
    pose: FloatArray,
    placements: tuple[FloatArray, FloatArray] | None = None,
) -> Columns:
    """:meth:`BatchEvaluator._verdicts` by the compiled kernels
    (gcasing.engine.pose_kernel), pose by pose in one parallel loop: the same columns,
    from the same joint screws."""
    assert self.home.assembly is not None
    finite = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(pose), axis=1)
    q = np.where(finite[:, None], q, self.home.assembly.q)
    pose = np.where(finite[:, None], pose, self.home.assembly.pose)
    known = placements if np.all(finite) else None
    screws = np.concatenate(self.batch.screws(q, pose, known), axis=1)
    pivots, twists = leg_pivots(self.robot, pose), pose_twists(pose, pose[:, :3])
    return verdict_columns(self, screws, pose[:, :3], pivots, twists, finite)


def verdict_columns(
    self: BatchEvaluator,
    screws: FloatArray,
    origin: FloatArray,
    pivots: FloatArray,
    twists: FloatArray,
    finite: npt.NDArray[np.bool_],
) -> Columns:
    """:func:`compiled_columns` from the verdict's inputs: the joint screws (N, R, 6),
    platform points (N, 3), leg pivots (N, L, 3) and pose twists (N, 6, 6) of N poses
    (``finite``: where their q and pose were finite; elsewhere not regular)."""
    from gcasing.engine.compiled import verdicts

    coded = self.coded
    assert coded is not None
    out, regular = verdicts(
        coded, screws, origin, pivots, twists, self.robot.length_scale, self.tol
    )
    columns = named_columns(self, out)
    columns["regular"] = regular & finite
    return columns


def named_columns(self: BatchEvaluator, out: FloatArray) -> Columns:
    """The verdict columns of the compiled verdict's output ``out`` (N, ``coded.width``;
    :func:`gcasing.engine.pose_kernel.pose_verdict`'s layout) by the batch's names, as
    views of it (no copies): det, σ-ratio, aspect, the constraint lines (N, c, 6) and the
    conditions of the plan's class."""
    coded, plan = self.coded, self.plan
    assert coded is not None and plan is not None
    n, n_c = len(out), coded.constraints
    columns: Columns = {
        "aspect": out[:, 2],
        "sigma_ratio": out[:, 1],
        "det": out[:, 0],
        "constraints": out[:, O_LINES:].reshape(n, n_c, 6),
    }
    if plan.klass == "I":
        columns["actuation"], columns["constraint"] = out[:, 3], out[:, 4]
    if plan.three_order is not None:
        for k, name in enumerate(_THREE):
            columns[f"III.{name}"] = out[:, O_THREE + k]
    if plan.klass == "II":
        for k, name in enumerate(_TWO):
            columns[f"II.{name}"] = out[:, O_TWO + k]
    return columns


_THREE = ("eq27", "eq27_unit", "N", "tu", "tu_unit", "tuba", "tuba_unit", "tudc", "tudc_unit")


def _thresholds() -> FloatArray:
    """The thresholds the compiled verdict reads (gcasing.engine.kernels' indices): the
    constants of gcasing.wrenches and of this module, passed as data."""
    th = np.zeros(kernels.THRESHOLDS)
    th[kernels.CLEAR_RANK] = CLEAR_RANK
    th[kernels.ROUNDING] = ROUNDING
    th[kernels.TIE] = _TIE
    th[kernels.LINE_MARGIN] = _LINE_MARGIN
    th[kernels.PITCH_TOL] = _PITCH_TOL
    th[kernels.GRAM_GUARD] = SIGMA_GRAM_GUARD
    th[kernels.FALLBACK_SIGMA] = _FALLBACK_SIGMA
    th[kernels.FALLBACK_CONDITION] = _FALLBACK_CONDITION
    th[kernels.PARALLEL] = _PARALLEL
    th[kernels.ASPECT_TOL] = _ASPECT_TOL
    th[kernels.CASE_TOL] = DEFAULT_CASE_TOL
    th[kernels.MEET_GAP] = MEET_GAP
    return th
