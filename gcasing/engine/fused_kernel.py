"""A scan's slab in one pass, pose by pose (issue #25 item 2, the fused pipeline): the
compiled closure (:func:`gcasing.engine.closure_kernel.pose_closure`), then the compiled
verdict (:func:`gcasing.engine.pose_kernel.pose_verdict`) from its outputs, then the
walk's per-pose checks that need no state of the walk — what
:class:`gcasing.engine.walk.Walker` otherwise computes in numpy from the slab's columns:

- :func:`follows_pose`: whether a pose's configuration is each leg's working-mode
  solution (:meth:`gcasing.kinematics.legs.ClosedForm.follows`, ``_nearest``'s distance
  from ``q`` itself within 1e-9);
- :func:`step_signs`: the orientation of a pose's constraint lines against its
  neighbour's along the slab's walk, group by group (``Walker._signs``:
  ``verdict.lines.normalised`` then ``orientation_signs``, det(N Oᵀ) ≥ 0), for both
  walk directions (a slab walked backwards reads the other).

Plain Python here is the readable reference; numba compiles it
(:mod:`gcasing.engine.compiled`, ``fused``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine.closure_kernel import closure_scratch, pose_closure
from gcasing.engine.leg_kernels import L_COLUMN_AT, L_COLUMNS, L_K, L_MODE, L_OK_AT, L_SOLUTION_AT
from gcasing.engine.pose_kernel import O_LINES, pose_verdict, work_rows
from gcasing.engine.small_linalg import det

IntArray = npt.NDArray[np.int64]

FOLLOW_GAP = 1e-9
"""``ClosedForm.follows``' bound on a leg's distance from its working-mode solution."""


def follows_pose(
    q: FloatArray, legs: IntArray, columns: IntArray, column_weights: FloatArray,
    solutions: FloatArray, solutions_ok: FloatArray,
) -> bool:  # fmt: skip
    """Whether the configuration ``q`` (nq,) is, leg by leg, its working mode's solution
    (``solutions``, ``solutions_ok``: one pose's, as
    :func:`gcasing.engine.leg_kernels.place_legs` writes them): that solution real, its
    angles wrapped nearest ``q``'s (mod 2π) and its weighted distance from ``q`` at most
    :data:`FOLLOW_GAP` (:meth:`gcasing.kinematics.legs.ClosedForm.follows` with the
    solve's solutions, ``ClosedForm._nearest``'s distance; NaN is not within it)."""
    for leg in range(legs.shape[0]):
        best, n_c, first = legs[leg, L_MODE], legs[leg, L_COLUMNS], legs[leg, L_COLUMN_AT]
        if solutions_ok[legs[leg, L_OK_AT] + best] == 0.0:
            return False
        at = legs[leg, L_SOLUTION_AT] + best * n_c
        cost = 0.0
        for c in range(n_c):
            near = q[columns[first + c, 0]]
            value = solutions[at + c]
            if columns[first + c, 2]:
                value = near + (value - near + math.pi) % (2 * math.pi) - math.pi
            cost += abs(value - near) * column_weights[first + c, 1]
        if not cost <= FOLLOW_GAP:
            return False
    return True


def _normalised_row(w: FloatArray, r: int, scale: float) -> None:
    """Row ``r`` of ``w`` made dimensionless in place (``verdict.lines.normalised``):
    moment over ``scale``, then divided by the norm of its direction part (of its moment
    part for a couple); a zero row stays zero."""
    for i in range(3, 6):
        w[r, i] = w[r, i] / scale
    s = math.sqrt(w[r, 0] * w[r, 0] + w[r, 1] * w[r, 1] + w[r, 2] * w[r, 2])
    m = math.sqrt(w[r, 3] * w[r, 3] + w[r, 4] * w[r, 4] + w[r, 5] * w[r, 5])
    size = s if s > 1e-12 * m else m
    if not size > 0:
        size = 1.0
    for i in range(6):
        w[r, i] = w[r, i] / size


def step_signs(
    out: FloatArray, origin: FloatArray, a: int, b: int, n_c: int, group_rows: IntArray,
    group_at: IntArray, scale: float, w: FloatArray, signs: FloatArray,
) -> None:  # fmt: skip
    """Into ``signs`` (G,): per group of constraint lines (``group_at`` its offsets into
    ``group_rows``, the lines' indices), +1 where pose ``a``'s lines keep the orientation
    of pose ``b``'s, else -1 (``Walker._signs(lines[a], origin[a], lines[b], origin[b])``):
    ``b``'s lines moved to ``a``'s platform point (``origin[pose, :3]``), both made dimensionless
    (:func:`_normalised_row`), and the sign of det(N Oᵀ) (``orientation_signs``; NaN is
    -1). The lines are ``out[pose, O_LINES + 6 r ..]`` (n_c of them); ``w`` (2 n_c + 12,
    6) is scratch."""
    d0, d1 = origin[a, 0] - origin[b, 0], origin[a, 1] - origin[b, 1]
    d2 = origin[a, 2] - origin[b, 2]
    for r in range(n_c):
        at = O_LINES + 6 * r
        for i in range(6):
            w[r, i] = out[a, at + i]
            w[n_c + r, i] = out[b, at + i]
        s0, s1, s2 = w[n_c + r, 0], w[n_c + r, 1], w[n_c + r, 2]
        w[n_c + r, 3] -= d1 * s2 - d2 * s1
        w[n_c + r, 4] -= d2 * s0 - d0 * s2
        w[n_c + r, 5] -= d0 * s1 - d1 * s0
        _normalised_row(w, r, scale)
        _normalised_row(w, n_c + r, scale)
    matrix, top = 2 * n_c, 2 * n_c + 6
    for g in range(group_at.shape[0] - 1):
        k = group_at[g + 1] - group_at[g]
        for i in range(k):
            new = group_rows[group_at[g] + i]
            for j in range(k):
                old = n_c + group_rows[group_at[g] + j]
                total = 0.0
                for c in range(6):
                    total += w[new, c] * w[old, c]
                w[matrix + i, j] = total
        value = det(w, matrix, k, top)
        signs[g] = 1.0 if value >= 0 else -1.0


def walk_signs(
    first: int, last: int, walk: IntArray, out: FloatArray, pose: FloatArray, n_c: int,
    group_rows: IntArray, group_at: IntArray, scale: float, forward: FloatArray,
    backward: FloatArray,
) -> None:  # fmt: skip
    """For the walk's positions ``first .. last - 1`` (from 1): ``forward[walk[j]]`` the
    signs of pose ``walk[j]`` against ``walk[j - 1]`` (its step along ``walk``) and
    ``backward[walk[j - 1]]`` those of ``walk[j - 1]`` against ``walk[j]`` (its step
    along the walk reversed) (:func:`step_signs`; ``pose`` (N, 6) the platform poses)."""
    w = np.zeros((2 * n_c + 12, 6))
    for j in range(max(first, 1), min(last, walk.shape[0])):
        a, b = walk[j], walk[j - 1]
        step_signs(out, pose, a, b, n_c, group_rows, group_at, scale, w, forward[a])
        step_signs(out, pose, b, a, n_c, group_rows, group_at, scale, w, backward[b])


def solution_sizes(legs: IntArray) -> tuple[int, int]:
    """The widths of one pose's solutions and their flags (``place_legs``' layout)."""
    width, flags = 0, 0
    for leg in range(legs.shape[0]):
        k, n_c = legs[leg, L_K], legs[leg, L_COLUMNS]
        width = max(width, legs[leg, L_SOLUTION_AT] + k * n_c)
        flags = max(flags, legs[leg, L_OK_AT] + k)
    return width, flags


def fused_block(
    begin: int, end: int, given: FloatArray, start: FloatArray, ints: Any, floats: Any,
    closure_scale: float, tables: Any, extra: Any, scale: float, tol: float, th: FloatArray,
    frame: FloatArray, tight: float, n_rows: int, n_legs: int, q: FloatArray, pose: FloatArray,
    ok: Any, residual: FloatArray, out: FloatArray, regular: Any, follows: Any,
) -> None:  # fmt: skip
    """Poses ``begin .. end - 1`` of a slab from their platform poses ``given`` (the task
    set) and starts: the closure (:func:`pose_closure`, each leg's working mode only,
    within 1e-9 of the length scale ``closure_scale``) into ``q``, ``pose``, ``ok`` and
    ``residual``; where it closed, the verdict (:func:`pose_verdict`, from the closure's
    ``n_rows`` joint screws, ``n_legs`` leg pivots and pose twists, kept for the block
    only) into ``out`` and ``regular`` (also the residual within ``tight`` of ``scale``:
    ``closure.solve_part``) and :func:`follows_pose` into ``follows``; elsewhere zeros and
    false (the scan's columns of a pose not closed)."""
    legs, columns, weights = ints[4], ints[5], floats[4]
    scratch = closure_scratch(ints)
    width, flags = solution_sizes(legs)
    solutions, solutions_ok = np.empty(width), np.empty(flags)
    m = end - begin
    screws, pivots = np.empty((m, n_rows, 6)), np.empty((m, n_legs, 3))
    twists, origin = np.empty((m, 6, 6)), np.empty((m, 3))
    rows = out[begin:end]  # the block's rows of ``out``, indexed from 0 as the scratch is
    size = work_rows(n_rows, n_legs, tables)
    w = np.full((size, 6), np.nan)
    picked = np.zeros(size, dtype=np.int64)
    for n in range(begin, end):
        k = n - begin
        closed, residual[n] = pose_closure(
            given[n], start[n], ints, floats, closure_scale, 1e-9, False, scratch, q[n], pose[n],
            screws[k], pivots[k], twists[k], solutions, solutions_ok,
        )  # fmt: skip
        ok[n] = closed
        if closed:
            for i in range(3):
                origin[k, i] = pose[n, i]
            clear = pose_verdict(
                k, screws, origin, pivots, twists, tables, extra, scale, tol, th, frame, rows,
                w, picked,
            )  # fmt: skip
            regular[n] = clear and residual[n] <= tight * scale
            follows[n] = follows_pose(q[n], legs, columns, weights, solutions, solutions_ok)
        else:
            for i in range(out.shape[1]):
                out[n, i] = 0.0
            regular[n] = False
            follows[n] = False
