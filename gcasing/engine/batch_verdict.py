"""The batch's verdict stage in numpy, on stacks of poses (split from
:mod:`gcasing.engine.scan`): what :meth:`gcasing.engine.scan.BatchEvaluator._verdicts`
computes for plans the compiled verdict does not cover (gcasing.engine.plan.uncovered)
or with ``GCASING_ENGINE=numpy``, and the tests' reference for those it covers.

It runs the very functions the per-pose path runs on stacks of one (a leg by
:func:`gcasing.verdict.leg_systems.leg_stack`; ``principal_rows``, ``governing_lines``,
``matrix_verdict``; :mod:`gcasing.classify`'s class conditions), in the same order, and
keeps in ``regular`` the poses where every decision is the home pose's by a wide margin
(docs/conventions.md, "Fast scans").
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.classify import DEFAULT_CASE_TOL
from gcasing.engine.plan import Plan
from gcasing.verdict.analysis import aspect_signs
from gcasing.verdict.conditions import (
    class_one_conditions,
    class_three_conditions,
    class_two_conditions,
    meeting_pairs,
)
from gcasing.verdict.jacobian import free_coordinate_sigma, matrix_verdict, principal_rows
from gcasing.verdict.leg_systems import leg_pivots, leg_stack
from gcasing.verdict.lines import (
    _REFERENCE_FRAME,
    _moved_screws,
    governing_lines,
    normalised,
    orientation_signs,
    settled,
)

Columns = dict[str, npt.NDArray[Any]]  # named columns of a batch, one row a pose
Lines = dict[str, FloatArray]  # verdict.lines.governing_lines of a stack of wrenches

# The batch vouches for a pose only where each of its decisions is clear by a wide margin
# (docs/conventions.md, "Fast scans"); any other pose is left to the per-pose path. The
# per-pose path decides ranks at max(tol, its accuracy), up to ~3e-7 near a singularity,
# and refines nearly singular assemblies: the margins keep the batch well away from both.
_FALLBACK_SIGMA = 1e-3  # σ-ratio below this: near-singular, evaluated per pose
_FALLBACK_CONDITION = 1e3 * DEFAULT_CASE_TOL  # unit class conditions, parallel-pair gaps
_PARALLEL = 1e-10  # pairs parallel at home stay parallel within this (classes: 1e-7)
_TWO = ("planes", "planes_unit", "degenerate_plane", "degenerate_plane_unit")


def numpy_verdicts(
    evaluator: Any,
    q: FloatArray,
    pose: FloatArray,
    placements: tuple[FloatArray, FloatArray] | None = None,
) -> Columns:
    """Everything a scan row needs, for N assembled poses of ``evaluator``'s robot (a
    :class:`gcasing.engine.scan.BatchEvaluator`; ``regular`` marks where the structure is
    the home pose's and every decision is clear (elsewhere the per-pose path will
    decide). ``placements``: the tree's placements of ``q``, if the solve computed them
    (:attr:`gcasing.kinematics.batch.BatchSolution.placements`)."""
    legs = _legs(evaluator, q, pose, placements)
    pose, regular, constraints, actuations, per_leg, chain_forces, acting = legs
    plan = evaluator.plan
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    N = pose.shape[0]
    if plan.principal is not None:
        # Overconstrained: an orthonormal basis of the constraints' principal span
        # (verdict.jacobian.principal_rows), its orientation canonical (wrenches._oriented_rows).
        k = len(plan.groups[0][1])
        basis, relative, _, clear = principal_rows(
            np.stack(constraints, axis=1), k, scale, plan.principal
        )
        regular &= clear & settled(relative, k)
        constraints = [basis[:, i] for i in range(k)]
    if constraints:
        # The task's serial singularity (free coordinates no longer fixed by the
        # constraints) is decided per pose near it.
        fixed = free_coordinate_sigma(
            normalised(np.stack(constraints, axis=1), scale), pose, evaluator.robot.free_pose()
        )
        regular &= fixed >= _FALLBACK_CONDITION
    lines = [governing_lines(w, scale) for w in constraints + actuations]
    for line in lines:
        regular &= line["clear"]
    if plan.principal is not None:
        k = len(constraints)
        turn = orientation_signs(
            normalised(np.stack([line["screw"] for line in lines[:k]], axis=1), scale),
            _REFERENCE_FRAME[:k],
        )
        last = lines[k - 1]
        last["screw"] = last["screw"] * turn[:, None]
        last["direction"] = last["direction"] * turn[:, None]
    # The class depends on how many actuation forces and constraint couples there are;
    # those counts must be the home pose's (a constraint force may turn into a screw).
    n_c = len(constraints)
    couples = sum((line["kind"] == 1).astype(int) for line in lines[:n_c]) if n_c else 0
    forces = sum((line["kind"] == 0).astype(int) for line in lines[n_c:])
    regular &= (couples == plan.counts[0]) & (forces == plan.counts[1])
    matrix = normalised(np.stack([line["screw"] for line in lines], axis=1), scale)
    usable = np.all(np.isfinite(matrix), axis=(1, 2))
    regular &= usable
    matrix[~usable] = np.eye(matrix.shape[1], 6)  # a placeholder, never a row's value
    sigma, ratio, _, det = matrix_verdict(matrix, tol)
    # σ-ratio in [_FALLBACK_SIGMA, 1]; |det| the product of the singular values (both from
    # the same six rows, so they agree to rounding unless a basis degenerated).
    regular &= np.isfinite(ratio) & (ratio >= _FALLBACK_SIGMA) & (ratio <= 1.0)
    if matrix.shape[1] == 6:
        product = np.prod(sigma, axis=1)
        regular &= np.isfinite(det) & (np.abs(np.abs(det) - product) <= 1e-8 * product)
    out: Columns = {
        "aspect": _aspects(evaluator, pose, acting, constraints),
        "sigma_ratio": ratio,
        "det": det,
        "constraints": np.stack([line["screw"] for line in lines[: len(constraints)]], axis=1)
        if constraints
        else np.zeros((N, 0, 6)),
    }
    if plan.klass == "I":
        regular &= _class_one(lines, n_c, out)
    if plan.klass == "II":
        regular &= _class_two(lines, len(constraints), scale, out)
    if plan.six_forces or plan.three_order is not None:
        regular &= _representations(plan, per_leg + chain_forces, scale, out)
    out["regular"] = regular
    return out


def _legs(
    evaluator: Any,
    q: FloatArray,
    pose: FloatArray,
    placements: tuple[FloatArray, FloatArray] | None,
) -> tuple[
    FloatArray,
    npt.NDArray[Any],
    list[FloatArray],
    list[FloatArray],
    list[FloatArray],
    list[FloatArray],
    dict[str, tuple[FloatArray, FloatArray]],
]:
    """Each leg by :func:`gcasing.verdict.leg_systems.leg_stack` on the stack: the poses
    (non-finite ones replaced by home's), where every leg is clear, the constraint and actuation
    wrenches, every leg's lines (constraint then actuation), the chain forces, and per
    actuated joint of one screw row its wrench and screw."""
    plan = evaluator.plan
    assert plan is not None
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    # A pose with non-finite values is not computed on (its row goes per pose): it
    # would stop every LAPACK call of its batch.
    finite = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(pose), axis=1)
    home = evaluator.home.assembly
    assert home is not None
    q = np.where(finite[:, None], q, home.q)
    pose = np.where(finite[:, None], pose, home.pose)
    origin = pose[:, :3]
    known = placements if np.all(finite) else None  # those of q as given
    centred = [
        _moved_screws(rows, -origin[:, None, :]) for rows in evaluator.batch.screws(q, pose, known)
    ]
    regular = finite.copy()
    constraints: list[FloatArray] = []
    actuations: list[FloatArray] = []
    per_leg: list[FloatArray] = []  # every leg's constraint, then actuation wrenches
    chain_forces: list[FloatArray] = []
    acting: dict[str, tuple[FloatArray, FloatArray]] = {}  # actuated joint: wrench, screw
    # Each leg by verdict.leg_systems.leg_stack, as the per-pose path runs it, on the stack of
    # poses with the home structure (the plan's ranks); ``regular`` keeps the poses
    # where every rank and choice is the home's, clearly.
    pivots = leg_pivots(evaluator.robot, pose)
    for i, leg in enumerate(plan.legs):
        stack = leg_stack(
            [centred[k] for k in leg.chains],
            leg.layout,
            scale,
            tol,
            leg.subsets,
            leg.ranks,
            pivots[:, i],
        )
        regular &= stack.clear
        chain_forces.extend(stack.chain_forces)
        rows = [stack.constraint[:, i] for i in range(stack.constraint.shape[1])]
        constraints.extend(rows)
        actuations.extend(stack.actuation)
        per_leg.extend([*rows, *stack.actuation])
        for name, (chain, joint_rows), wrench in zip(
            leg.layout.names, leg.layout.actuated, stack.actuation, strict=True
        ):
            if len(joint_rows) == 1:
                acting[name] = (
                    wrench,
                    centred[leg.chains[chain]][:, joint_rows[0]],
                )
    return pose, regular, constraints, actuations, per_leg, chain_forces, acting


def _class_one(lines: list[Lines], n_c: int, out: Columns) -> npt.NDArray[np.bool_]:
    """Class I's conditions into ``out`` (Eq. (15)), and where they are clear."""
    out.update(
        class_one_conditions(
            [line["direction"] for line in lines[n_c:]],
            [line["direction"] for line in lines[:n_c]],
        )
    )
    units = np.minimum(np.abs(out["actuation"]), np.abs(out["constraint"]))
    return np.asarray(units >= _FALLBACK_CONDITION)


def _class_two(lines: list[Lines], n_c: int, scale: float, out: Columns) -> npt.NDArray[np.bool_]:
    """Class II's conditions into ``out`` (``II.*``), and where they are clear."""
    regular = np.ones(len(lines[0]["screw"]), dtype=bool)
    # classify._arrange's class II on stacks, dimensionless (about the platform
    # point, over the length scale): each leg's two forces made to meet.
    f = lines[n_c:]
    normals = np.stack([line["direction"] for line in lines[:n_c]], axis=1)
    met = []
    for one, two in ((f[0], f[1]), (f[2], f[3])):
        _, _, point, found, clear = meeting_pairs(
            (one["direction"], one["screw"][:, 3:] / scale, one["point"] / scale),
            (two["direction"], two["screw"][:, 3:] / scale, two["point"] / scale),
            normals,
            DEFAULT_CASE_TOL,
        )
        regular &= found & clear
        met.append(point)
    values = class_two_conditions(
        met[0],
        met[1],
        [line["direction"] for line in f],
        [line["direction"] for line in lines[:n_c]],
    )
    out.update({f"II.{name}": values[name] for name in _TWO})
    # classify._class_two names the regular case only where neither Fig. 2 (i) nor
    # (ii) holds: both kept clearly false.
    regular &= values["degenerate_plane"] >= _FALLBACK_CONDITION
    regular &= np.abs(values["planes_unit"]) >= _FALLBACK_CONDITION
    return regular


def _representations(
    plan: Plan, every_wrench: list[FloatArray], scale: float, out: Columns
) -> npt.NDArray[np.bool_]:
    """The six actuation forces' parallel pairs and class III's conditions (``III.*`` into
    ``out``) on every line, and where they are the home's clearly."""
    every = [governing_lines(w, scale) for w in every_wrench]
    regular = np.ones(len(every_wrench[0]), dtype=bool)
    for order, pairs in plan.six_forces:
        for x in range(6):
            regular &= (every[order[x]]["kind"] == 0) & every[order[x]]["clear"]
            for y in range(x + 1, 6):
                gap = np.linalg.norm(
                    np.cross(every[order[x]]["direction"], every[order[y]]["direction"]),
                    axis=1,
                )
                regular &= (gap <= _PARALLEL) if (x, y) in pairs else (gap >= _FALLBACK_CONDITION)
    if plan.three_order is not None:
        chosen = [every[k] for k in plan.three_order]
        values = class_three_conditions(
            [line["point"] / scale for line in chosen],
            [line["direction"] for line in chosen],
        )
        out.update({f"III.{name}": value for name, value in values.items()})
        # verdict.conditions._case_three names the regular case only where none of Fig. 3's
        # conditions holds: each is kept clearly false.
        regular &= np.abs(values["eq27_unit"]) >= _FALLBACK_CONDITION
        regular &= values["tu_unit"] >= _FALLBACK_CONDITION
        regular &= values["N"] >= _FALLBACK_CONDITION
        regular &= (
            np.maximum(np.abs(values["tuba"]), np.abs(values["tudc"])) >= _FALLBACK_CONDITION
        )
        ab, cd, ef, ij = (chosen[k]["direction"] for k in (0, 1, 2, 4))
        gap = {
            name: np.linalg.norm(np.cross(u, v), axis=1)
            for name, (u, v) in {
                "ef.cd": (ef, cd),
                "ij.ab": (ij, ab),
                "ef.ab": (ef, ab),
                "ij.cd": (ij, cd),
            }.items()
        }
        regular &= np.maximum(gap["ef.cd"], gap["ij.ab"]) >= _FALLBACK_CONDITION
        regular &= np.maximum(gap["ef.ab"], gap["ij.cd"]) >= _FALLBACK_CONDITION
    return regular


def _aspects(
    evaluator: Any,
    pose: FloatArray,
    acting: dict[str, tuple[FloatArray, FloatArray]],
    constraints: list[FloatArray],
) -> FloatArray:
    """Each pose's assembly mode against the reference pose's: +1 the reference's, -1
    the other, 0 not defined (gcasing.verdict.analysis.aspect_signs, as the per-pose path)."""
    n = pose.shape[0]
    actuated = [j.name for j in evaluator.robot.actuated_joints()]
    reference = evaluator.analyzer.reference_aspect
    if reference == 0 or set(acting) != set(actuated):
        return np.zeros(n)
    legs_of = {leg.name: k for k, leg in enumerate(evaluator.robot.legs)}
    owner = {j.name: legs_of[leg.name] for leg in evaluator.robot.legs for j in leg.all_joints()}
    signs = aspect_signs(
        evaluator.robot,
        pose,
        pose[:, :3],
        np.stack([acting[j][0] for j in actuated], axis=1),
        np.stack([acting[j][1] for j in actuated], axis=1),
        [owner[j] for j in actuated],
        np.stack(constraints, axis=1) if constraints else np.zeros((n, 0, 6)),
    )
    return np.asarray(signs * reference, dtype=float)
