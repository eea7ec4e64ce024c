"""The verdict of one pose from its joint screws, driven by the plan as arrays (issue #25
item 2): what :meth:`gcasing.engine.scan.BatchEvaluator._verdicts` computes for a stack,
for one pose, written for numba's nopython mode (:mod:`gcasing.engine.compiled` compiles
it; no compiler is imported here).

The plan (:class:`gcasing.engine.plan.CodedPlan`) is integer tables; every robot runs
the same code:

- ``chains`` (C, 10), one row a chain: its first screw row among the pose's rows, its
  number of rows, then (offset, count) pairs into ``pool`` for its passive rows, the
  structure's QR subset and its actuated rows (one row a joint), then its rank and its
  passive rows' rank (the home pose's);
- ``legs`` (L, 9), one row a leg: its first chain, number of chains, its first
  actuated joint in ``acts``, their number, then the home ranks of its wrench system,
  constraint system and its direction part, the chain forces' span, and the offset in
  ``pool`` of its constraint lines' couple flags;
- ``acts`` (A, 2): per actuated joint of a leg, leg by leg: its chain, its row;
- ``meta``: see the ``M_*`` indices below; ``free``, ``task``: pose-coordinate indices;
  ``aspect`` (n, 3): per actuated joint of the robot in its order, its leg, its index
  among the actuation wrenches and its screw's row among the pose's rows; ``six``
  (S, 6) and ``pairs`` (S, 6, 6): six actuation forces' indices among every leg's
  lines (constraint then actuation, leg by leg, then every chain force), and which
  pairs are parallel at home.

Every kernel works in one float workspace of rows of six (:mod:`gcasing.engine.small_linalg`),
allocated once for a run of poses (:func:`verdict_chunk`, :func:`work_rows` its size)
and laid out per pose by :func:`pose_verdict`; nothing is allocated pose by pose.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine.condition_kernels import class_three, class_two, meeting_pair
from gcasing.engine.kernels import (
    ASPECT_TOL,
    FALLBACK_CONDITION,
    FALLBACK_SIGMA,
    PARALLEL,
    IntArray,
    normalise_rows,
    orientation,
    principal_rows,
    reciprocal,
)
from gcasing.engine.leg_system_kernels import leg_step
from gcasing.engine.line_kernels import free_sigma, governing_line, matrix_verdict
from gcasing.engine.small_linalg import copy_rows, cross, det, dot, norm, pinv_apply

Tables = tuple[IntArray, IntArray, IntArray, IntArray, IntArray, IntArray, IntArray]

# Indices into ``meta``.
M_CLASS = 0  # 0: no class conditions, 1: class I, 2: class II
M_CONSTRAINTS = 1  # every leg's constraint rows (the matrix's, but for a principal basis)
M_ACTUATIONS = 2  # actuation rows of the matrix
M_COUPLES = 3  # constraint couples at home
M_FORCES = 4  # actuation forces at home
M_REFERENCE = 5  # the reference pose's aspect (0: no aspect)
M_CHAIN_FORCES = 6  # every chain force of every leg
M_PRINCIPAL = 7  # overconstrained: the principal basis's rows (0: none)
M_CHOSEN = 8  # its chosen constraint rows' offset in ``pool``
M_THREE = 9  # 1 where the plan has a class-III representation
M_THREE_AT = 10  # its six lines' offset in ``pool`` (indices among every line)
META = 11

# Columns of a pose's output row.
O_THREE = 5  # class III's nine conditions (verdict.conditions.class_three_conditions' order)
O_TWO = 14  # class II's planes, planes_unit, degenerate_plane, degenerate_plane_unit
O_LINES = 18  # then the matrix's constraint lines, six values each
CHUNK = 64  # poses a workspace serves in a row (one parallel task)


def row_scaled_det(w: FloatArray, a: int, k: int, top: int) -> float:
    """det of the square matrix (k, k) in rows ``a ..`` with each row over its largest
    |entry|, 1 for 0 × 0 (``verdict.analysis._row_scaled_det``). Scratch: 2k rows."""
    if k == 0:
        return 1.0
    for r in range(k):
        size = 0.0
        for c in range(k):
            size = max(size, abs(w[a + r, c]))
        for c in range(k):
            w[top + r, c] = w[a + r, c] / (size if size > 0 else 1.0)
    return det(w, top, k, top + k)


def _free_motion(
    w: FloatArray, twists: int, free: IntArray, task: IntArray, constraint: int, c: int,
    moving: int, top: int,
) -> bool:  # fmt: skip
    """The task twists (rows ``moving ..``) moved along the free coordinates' twists so
    that the constraints (c rows ``constraint ..``) do no work on them, and whether that
    solve is exact (``verdict.analysis.aspect_signs``' least squares)."""
    f, t = free.shape[0], task.shape[0]
    loose, lhs, rhs, solved = top, top + f, top + f + c, top + f + c + t
    for j in range(f):
        copy_rows(w, twists + free[j], loose + j, 1)
    reciprocal(w, constraint, c, loose, f, lhs)  # (c, f)
    reciprocal(w, moving, t, constraint, c, rhs)  # rhs's columns as rows (t, c)
    for b in range(t):
        for a in range(c):
            w[rhs + b, a] = -w[rhs + b, a]
    pinv_apply(w, lhs, c, f, rhs, t, solved, solved + t)  # C's columns as rows (t, f)
    worst, big = 0.0, 0.0
    for a in range(c):
        for b in range(t):
            total = 0.0
            for j in range(f):
                total += w[lhs + a, j] * w[solved + b, j]
            worst = max(worst, abs(total - w[rhs + b, a]))
            big = max(big, abs(w[rhs + b, a]))
    for b in range(t):  # moving + Cᵀ loose
        for i in range(6):
            total = 0.0
            for j in range(f):
                total += w[solved + b, j] * w[loose + j, i]
            w[moving + b, i] = w[moving + b, i] + total
    return worst <= 1e-9 * max(1.0, big)


def aspect_sign(
    w: FloatArray,
    twists: int,
    free: IntArray,
    task: IntArray,
    aspect: IntArray,
    actuation: int,
    screws: int,
    constraint: int,
    c: int,
    th: FloatArray,
    top: int,
) -> float:
    """The sign of det(∂q_a/∂task) at one pose, 0 where not defined
    (``verdict.analysis.aspect_signs``): rows ``twists ..`` the pose twists about the
    platform point; per actuated joint of the robot in its order (``aspect``), its
    actuation wrench among the rows ``actuation ..``, its screw among ``screws ..`` and
    its leg; the constraints (c rows ``constraint ..``)."""
    n, t = aspect.shape[0], task.shape[0]
    if n != t or t == 0:
        return 0.0
    moving, acting, joint, product = top, top + t, top + t + n, top + t + 2 * n
    scratch = product + n
    for j in range(t):
        copy_rows(w, twists + task[j], moving + j, 1)
    for j in range(n):
        copy_rows(w, actuation + aspect[j, 1], acting + j, 1)
        copy_rows(w, screws + aspect[j, 2], joint + j, 1)
    ok = True
    if free.shape[0]:
        if c == 0:
            return 0.0
        ok = _free_motion(w, twists, free, task, constraint, c, moving, scratch)
    reciprocal(w, acting, n, moving, t, product)
    det_a = row_scaled_det(w, product, n, scratch)
    det_b = 1.0
    last = 0
    for i in range(n):
        last = max(last, aspect[i, 0])
    for leg in range(last + 1):  # the legs in order, as np.unique
        count = 0
        for i in range(n):
            if aspect[i, 0] == leg:
                copy_rows(w, acting + i, scratch + count, 1)
                copy_rows(w, joint + i, scratch + n + count, 1)
                count += 1
        if count == 0:
            continue
        reciprocal(w, scratch, count, scratch + n, count, product)
        det_b = det_b * row_scaled_det(w, product, count, scratch + 2 * n)
    ok = ok and abs(det_a) > th[ASPECT_TOL] and abs(det_b) > th[ASPECT_TOL]
    if not ok:
        return 0.0
    return (1.0 if det_a > 0 else -1.0) * (1.0 if det_b > 0 else -1.0)


def matrix_step(
    w: FloatArray,
    rows: int,
    k: int,
    n_c: int,
    meta: IntArray,
    scale: float,
    th: FloatArray,
    frame: FloatArray,
    out: FloatArray,
    pose: int,
    lines: int,
    places: int,
    top: int,
) -> bool:
    """The governing lines of the matrix's rows (k rows ``rows ..``, ``n_c`` constraint
    rows first; a principal basis oriented canonically) into rows ``lines ..`` (unit
    screws) and ``places ..`` (directions, points), det and σ-ratio into
    ``out[pose, 0:2]``, and whether the lines' types, counts and the σ-ratio are the
    home's clearly (``BatchEvaluator._verdicts``)."""
    regular, couples, n_forces = True, 0, 0
    for r in range(k):
        kind, _, clear = governing_line(w, rows + r, scale, th, lines + r, places + r)
        regular = regular and clear
        couples += 1 if r < n_c and kind == 1 else 0
        n_forces += 1 if r >= n_c and kind == 0 else 0
    if meta[M_PRINCIPAL]:  # wrenches._oriented_rows: det(C F_rᵀ) >= 0, the last row turned
        copy_rows(w, lines, top, n_c)
        normalise_rows(w, top, n_c, scale)
        turn = orientation(w, top, n_c, frame, top + n_c)
        for i in range(6):
            w[lines + n_c - 1, i] *= turn
        for i in range(3):
            w[places + n_c - 1, i] *= turn
    regular = regular and couples == meta[M_COUPLES] and n_forces == meta[M_FORCES]
    matrix, sigma = top, top + k
    copy_rows(w, lines, matrix, k)
    normalise_rows(w, matrix, k, scale)
    finite = True
    for r in range(k):
        for i in range(6):
            finite = finite and math.isfinite(w[matrix + r, i])
    if not finite:
        regular = False
        for r in range(k):  # a placeholder, never a row's value
            for i in range(6):
                w[matrix + r, i] = 1.0 if r == i else 0.0
    _, ratio, determinant = matrix_verdict(w, matrix, k, th, sigma, sigma + 1)
    regular = regular and math.isfinite(ratio) and th[FALLBACK_SIGMA] <= ratio <= 1.0
    if k == 6:
        product = 1.0
        for i in range(6):
            product *= w[sigma, i]
        regular = (
            regular
            and math.isfinite(determinant)
            and abs(abs(determinant) - product) <= 1e-8 * product
        )
    out[pose, 0], out[pose, 1] = determinant, ratio
    return regular


def two_step(
    w: FloatArray, lines: int, places: int, n_c: int, scale: float, th: FloatArray,
    out: FloatArray, pose: int, top: int,
) -> bool:  # fmt: skip
    """Class II's conditions into ``out[pose, O_TWO : O_TWO + 4]``: each leg's two
    actuation forces (rows ``lines ..``, ``places ..`` from ``n_c``) made to meet (the
    first moved by the constraint couples, the first ``n_c`` places' directions),
    dimensionless; and whether the meetings are clear and neither Fig. 2 (i) nor (ii) is
    near holding (``BatchEvaluator._verdicts``'s class-II tests)."""
    regular = True
    met, ends, scratch = top, top + 2, top + 8
    for pair in range(2):
        for x in range(2):  # per force: direction, moment, point (dimensionless)
            r = n_c + 2 * pair + x
            for i in range(3):
                w[ends + 3 * x, i] = w[places + r, i]
                w[ends + 3 * x + 1, i] = w[lines + r, 3 + i] / scale
                w[ends + 3 * x + 2, i] = w[places + r, 3 + i] / scale
        found, clear = meeting_pair(w, ends, places, n_c, th, met + pair, scratch)
        regular = regular and found and clear
    class_two(w, met, met + 1, places + n_c, places, out, pose, O_TWO, scratch)
    margin = th[FALLBACK_CONDITION]
    return regular and out[pose, O_TWO + 2] >= margin and abs(out[pose, O_TWO + 1]) >= margin


def _across(w: FloatArray, a: int, b: int, top: int) -> float:
    """|w[a, :3] × w[b, :3]| (row ``top`` scratch)."""
    cross(w, a, 0, b, 0, top, 0)
    return norm(w, top, 0, 3)


def three_step(
    w: FloatArray, every: int, pool: IntArray, at: int, scale: float, th: FloatArray,
    out: FloatArray, pose: int, top: int,
) -> bool:  # fmt: skip
    """Class III's conditions of the representation's six lines (``pool[at : at + 6]``
    among every line, rows ``every ..``) into ``out[pose, O_THREE : O_THREE + 9]``, and
    whether none of Fig. 3's conditions is near holding (``BatchEvaluator._verdicts``'s
    class-III tests)."""
    places, line, scratch = top, top + 6, top + 7
    for x in range(6):
        governing_line(w, every + pool[at + x], scale, th, line, places + x)
        for i in range(3, 6):
            w[places + x, i] /= scale
    class_three(w, places, out, pose, O_THREE, scratch)
    o, margin = O_THREE, th[FALLBACK_CONDITION]
    regular = abs(out[pose, o + 1]) >= margin and out[pose, o + 4] >= margin
    regular = regular and out[pose, o + 2] >= margin
    regular = regular and max(abs(out[pose, o + 5]), abs(out[pose, o + 7])) >= margin
    ab, cd, ef, ij = places, places + 1, places + 2, places + 4
    regular = regular and max(_across(w, ef, cd, line), _across(w, ij, ab, line)) >= margin
    return bool(regular and max(_across(w, ef, ab, line), _across(w, ij, cd, line)) >= margin)


def class_step(
    w: FloatArray, places: int, n_c: int, every: int, meta: IntArray, pool: IntArray,
    six: IntArray, pairs: IntArray, scale: float, th: FloatArray, out: FloatArray,
    pose: int, top: int,
) -> bool:  # fmt: skip
    """Class I's conditions (Eq. (15)) into ``out[pose, 3:5]`` (``n_c`` constraint lines'
    directions first among the rows ``places ..``), class III's (:func:`three_step`),
    and whether they and the six actuation forces' parallel pairs are the home's
    clearly."""
    regular = True
    out[pose, 3], out[pose, 4] = 0.0, 0.0
    if meta[M_CLASS] == 1:
        s, n = places + n_c, places
        cross(w, s, 0, s + 1, 0, top, 0)
        out[pose, 3] = dot(w, top, 0, s + 2, 0, 3)  # Eq. (15a)
        cross(w, n, 0, n + 1, 0, top, 0)
        out[pose, 4] = dot(w, top, 0, n + 2, 0, 3)  # Eq. (15b)
        regular = min(abs(out[pose, 3]), abs(out[pose, 4])) >= th[FALLBACK_CONDITION]
    if meta[M_THREE]:
        clear = three_step(w, every, pool, meta[M_THREE_AT], scale, th, out, pose, top)
        regular = clear and regular
    chosen, line = top, top + 6
    for k in range(six.shape[0]):
        for x in range(6):
            kind, _, clear = governing_line(w, every + six[k, x], scale, th, line, chosen + x)
            regular = regular and kind == 0 and clear
        for x in range(6):
            for y in range(x + 1, 6):
                gap = _across(w, chosen + x, chosen + y, line)
                if pairs[k, x, y]:
                    regular = regular and gap <= th[PARALLEL]
                else:
                    regular = regular and gap >= th[FALLBACK_CONDITION]
    return regular


def work_rows(n_screws: int, n_legs: int, tables: Tables) -> int:
    """Rows of the workspace :func:`pose_verdict` needs (a bound: the pose's blocks, then
    the deepest kernel's scratch)."""
    legs, chains, meta = tables[0], tables[1], tables[4]
    widest = 6
    for leg in range(legs.shape[0]):
        locked = 0
        for c in range(legs[leg, 0], legs[leg, 0] + legs[leg, 1]):
            locked += 6 - chains[c, 9]
            widest = max(widest, chains[c, 1])
        widest = max(widest, locked, legs[leg, 3])
    k = meta[M_CONSTRAINTS] + meta[M_ACTUATIONS] + meta[M_PRINCIPAL]
    blocks = n_screws + n_legs + 6 + 5 * k + meta[M_CHAIN_FORCES]
    return int(blocks + 12 * widest + 4 * k + 160)


def _leg_lines(
    w: FloatArray, screws: int, pivots: int, tables: Tables, scale: float, tol: float,
    th: FloatArray, frame: FloatArray, rows: int, every: int, top: int,
) -> bool:  # fmt: skip
    """Every leg (:func:`gcasing.engine.leg_system_kernels.leg_step`): the matrix's rows (every
    leg's constraint lines, then every actuation line) into rows ``rows ..``, every line
    (each leg's constraint and actuation lines, leg by leg, then every chain force) into
    rows ``every ..``, and whether every leg is clear."""
    legs, meta = tables[0], tables[4]
    n_c, n_a = meta[M_CONSTRAINTS], meta[M_ACTUATIONS]
    forces = every + n_c + n_a
    regular, at_c, at_a, at_e = True, rows, rows + n_c, every
    for i in range(legs.shape[0]):
        clear = leg_step(
            w, screws, i, tables, pivots + i, scale, tol, th, frame, at_c, at_a, forces, top
        )
        regular = regular and clear
        copy_rows(w, at_c, at_e, legs[i, 5])
        copy_rows(w, at_a, at_e + legs[i, 5], legs[i, 3])
        at_c, at_a, at_e = at_c + legs[i, 5], at_a + legs[i, 3], at_e + legs[i, 5] + legs[i, 3]
        for c in range(legs[i, 0], legs[i, 0] + legs[i, 1]):
            forces += tables[1][c, 7]
    return regular


def _pose_rows(
    pose: int, raw: FloatArray, origin: FloatArray, pivots: FloatArray, twists: FloatArray,
    w: FloatArray, screws: int, piv: int, tw: int,
) -> None:  # fmt: skip
    """Pose ``pose``'s inputs into the workspace: its joint screws with moments about the
    platform point (m + (-origin) × s, ``verdict.lines._moved_screws``) into rows
    ``screws ..``, its leg pivots into ``piv ..``, its pose twists into ``tw ..``."""
    ox, oy, oz = -origin[pose, 0], -origin[pose, 1], -origin[pose, 2]
    for r in range(raw.shape[1]):
        s0, s1, s2 = raw[pose, r, 0], raw[pose, r, 1], raw[pose, r, 2]
        w[screws + r, 0], w[screws + r, 1], w[screws + r, 2] = s0, s1, s2
        w[screws + r, 3] = raw[pose, r, 3] + (oy * s2 - oz * s1)
        w[screws + r, 4] = raw[pose, r, 4] + (oz * s0 - ox * s2)
        w[screws + r, 5] = raw[pose, r, 5] + (ox * s1 - oy * s0)
    for leg in range(pivots.shape[1]):
        for i in range(3):
            w[piv + leg, i] = pivots[pose, leg, i]
    for j in range(6):
        for i in range(6):
            w[tw + j, i] = twists[pose, j, i]


def pose_verdict(
    pose: int,
    raw: FloatArray,
    origin: FloatArray,
    pivots: FloatArray,
    twists: FloatArray,
    tables: Tables,
    extra: tuple[IntArray, IntArray, IntArray],
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
    out: FloatArray,
    w: FloatArray,
    picked: IntArray,
) -> bool:
    """The verdict columns of pose ``pose`` from its joint screws ``raw[pose]`` (R, 6)
    (moments about the world origin), platform point ``origin[pose]``, leg pivots
    ``pivots[pose]`` (L, 3) and pose twists ``twists[pose]`` (6, 6)
    (:func:`gcasing.model.robot.pose_twists`); written into ``out[pose]``: det, σ-ratio,
    aspect, class I's two conditions, class III's nine (from ``O_THREE``), class II's
    four (from ``O_TWO``), then the constraint lines (c × 6, from ``O_LINES``). Returns
    ``regular`` (``BatchEvaluator._verdicts``). ``w`` (:func:`work_rows`, 6) and
    ``picked`` (as many ints) are the workspace."""
    meta, free = tables[4], tables[5]
    n_r, n_l = raw.shape[1], pivots.shape[1]
    n_c, n_a = meta[M_CONSTRAINTS], meta[M_ACTUATIONS]
    screws, piv, tw, rows = 0, n_r, n_r + n_l, n_r + n_l + 6
    every = rows + n_c + n_a
    matrix = every + n_c + n_a + meta[M_CHAIN_FORCES]
    _pose_rows(pose, raw, origin, pivots, twists, w, screws, piv, tw)
    regular = _leg_lines(w, screws, piv, tables, scale, tol, th, frame, rows, every, matrix)
    if meta[M_PRINCIPAL]:
        # Overconstrained: an orthonormal basis of the constraints' principal span.
        k = meta[M_PRINCIPAL]
        clear = principal_rows(
            w, rows, n_c, k, tables[3], meta[M_CHOSEN], scale, th, matrix, picked,
            matrix + k + n_a,
        )  # fmt: skip
        regular = regular and clear
        copy_rows(w, rows + n_c, matrix + k, n_a)
        n_c = k
    else:
        copy_rows(w, rows, matrix, n_c + n_a)
    k = n_c + n_a
    lines, places, top = matrix + k, matrix + 2 * k, matrix + 3 * k
    if n_c:
        # The task's serial singularity is decided per pose near it.
        copy_rows(w, matrix, top, n_c)
        normalise_rows(w, top, n_c, scale)
        for f in range(free.shape[0]):
            copy_rows(w, tw + free[f], top + n_c + f, 1)
        fixed = free_sigma(w, top, n_c, top + n_c, free.shape[0], top + n_c + free.shape[0])
        regular = regular and fixed >= th[FALLBACK_CONDITION]
    clear = matrix_step(w, matrix, k, n_c, meta, scale, th, frame, out, pose, lines, places, top)
    regular = regular and clear
    out[pose, 2] = 0.0
    if meta[M_REFERENCE] != 0:
        out[pose, 2] = meta[M_REFERENCE] * aspect_sign(
            w, tw, free, tables[6], extra[0], matrix + n_c, screws, matrix, n_c, th, top
        )
    six, pairs = extra[1], extra[2]
    clear = class_step(
        w, places, n_c, every, meta, tables[3], six, pairs, scale, th, out, pose, top
    )
    regular = regular and clear
    if meta[M_CLASS] == 2:
        clear = two_step(w, lines, places, n_c, scale, th, out, pose, top)
        regular = regular and clear
    for r in range(n_c):
        for i in range(6):
            out[pose, O_LINES + 6 * r + i] = w[lines + r, i]
    return regular


def verdict_chunk(
    first: int,
    last: int,
    raw: FloatArray,
    origin: FloatArray,
    pivots: FloatArray,
    twists: FloatArray,
    tables: Tables,
    extra: tuple[IntArray, IntArray, IntArray],
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
    out: FloatArray,
    regular: npt.NDArray[np.bool_],
) -> None:
    """:func:`pose_verdict` of the poses ``first .. last - 1`` into ``out`` and
    ``regular``, with one workspace for them all (NaN at first: a row read before it is
    written shows)."""
    size = work_rows(raw.shape[1], pivots.shape[1], tables)
    w = np.full((size, 6), np.nan)
    picked = np.zeros(size, dtype=np.int64)
    for pose in range(first, last):
        regular[pose] = pose_verdict(
            pose, raw, origin, pivots, twists, tables, extra, scale, tol, th, frame, out,
            w, picked,
        )  # fmt: skip
