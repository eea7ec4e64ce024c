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
"""

from __future__ import annotations

import math

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.engine.kernels import (
    ASPECT_TOL,
    CLEAR_RANK,
    FALLBACK_CONDITION,
    FALLBACK_SIGMA,
    PARALLEL,
    ROUNDING,
    IntArray,
    combine,
    cross,
    det,
    dot,
    least_norm,
    moved,
    norm,
    normalised,
    null_space,
    orientation,
    orthonormal,
    pinv,
    principal_rows,
    reciprocal,
    reciprocal_system,
    scaled,
    settled,
    unit,
)
from gcasing.engine.line_kernels import (
    class_three,
    class_two,
    constraint_lines,
    free_sigma,
    governing_line,
    lines_in_coset,
    matrix_verdict,
    meeting_pair,
)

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


def chain_rank_clear(
    rows: FloatArray,
    acting: IntArray,
    rank: int,
    r: int,
    locked: FloatArray,
    smallest: float,
    scale: float,
    tol: float,
    th: FloatArray,
) -> bool:
    """Whether a chain's screws (k, 6) have ``rank`` clearly, by the bound on one
    actuated row beyond passive rows of rank ``r`` where it serves, else by their
    orthonormal rows (``verdict.leg_systems._chain_rank_clear``)."""
    if acting.shape[0] == 1 and rank == r + 1:
        a = rows[acting[0]]
        size = norm(scaled(a.reshape(1, 6), scale)[0])
        along = reciprocal(locked, a.reshape(1, 6))[:, 0] / (scale * size)
        bound = norm(along) * min(smallest, 0.73) / (2 * math.sqrt(r + 1))
        if bound >= th[CLEAR_RANK]:
            return True
    _, found, rel = orthonormal(rows, scale, tol)
    return found == rank and settled(rel, rank, th)


def chain_step(
    rows: FloatArray,
    chain: IntArray,
    pool: IntArray,
    scale: float,
    tol: float,
    th: FloatArray,
    forces: FloatArray,
    at: int,
) -> tuple[FloatArray, bool]:
    """One chain with its actuators locked (``verdict.leg_systems.chain_transmission`` and the
    clear tests ``leg_stack`` puts on it): its locked wrenches, its chain forces written
    into ``forces`` from row ``at``, and whether every rank and solve is clear."""
    passive = pool[chain[2] : chain[2] + chain[3]]
    subset = pool[chain[4] : chain[4] + chain[5]]
    acting = pool[chain[6] : chain[6] + chain[7]]
    chain_rank, expected = chain[8], chain[9]
    inputs = np.empty((passive.shape[0], 6))
    for p in range(passive.shape[0]):
        inputs[p] = rows[passive[p]]
    basis, rank, floor, beyond = reciprocal_system(inputs, scale, tol, subset)
    locked = basis[expected:].copy()
    clear = True
    n_acting = acting.shape[0]
    for m in range(n_acting):
        twists = np.empty((n_acting, 6))
        twists[0] = rows[acting[m]]
        o = 1
        for other in range(n_acting):
            if other != m:
                twists[o] = rows[acting[other]]
                o += 1
        gt = reciprocal(locked, twists).T.copy()
        target = np.zeros(n_acting)
        target[0] = 1.0
        x, exact = least_norm(gt, target)
        forces[at + m] = combine(x.reshape(1, -1), locked)[0]
        clear = clear and exact
    clear = clear and rank == expected and floor >= th[CLEAR_RANK] and beyond <= th[ROUNDING]
    return locked, clear and chain_rank_clear(
        rows, acting, chain_rank, expected, locked, floor, scale, tol, th
    )


def leg_step(
    screws: FloatArray,
    leg: IntArray,
    chains: IntArray,
    acts: IntArray,
    pool: IntArray,
    pivot: FloatArray,
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, bool]:
    """One leg's constraint lines (c, 6), actuation lines (a, 6) and chain forces, and
    whether every rank and choice is the home's clearly (``verdict.leg_systems.leg_stack`` with the
    home ranks)."""
    first, n_chains, a0, n_act = leg[0], leg[1], leg[2], leg[3]
    system_rank, n_constraint, direction, chain_span = leg[4], leg[5], leg[6], leg[7]
    n_forces, n_locked = 0, 0
    for c in range(first, first + n_chains):
        n_forces += chains[c, 7]
        n_locked += 6 - chains[c, 9]
    forces = np.zeros((n_forces, 6))
    transmitted = np.zeros((n_locked, 6))
    clear, at, put = True, 0, 0
    for c in range(first, first + n_chains):
        rows = screws[chains[c, 0] : chains[c, 0] + chains[c, 1]]
        locked, ok = chain_step(rows, chains[c], pool, scale, tol, th, forces, at)
        transmitted[put : put + locked.shape[0]] = locked
        put += locked.shape[0]
        at += chains[c, 7]
        clear = clear and ok
    acting = np.empty((n_act, 6))
    for a in range(n_act):
        acting[a] = screws[chains[acts[a0 + a, 0], 0] + acts[a0 + a, 1]]
    basis, rank, rel = orthonormal(transmitted, scale, tol)
    system = basis[:system_rank].copy()
    clear = clear and rank == system_rank and settled(rel, system_rank, th)
    gt = reciprocal(system, acting).T.copy()
    wrenches = np.zeros((n_act, 6))
    for a in range(n_act):
        target = np.zeros(n_act)
        target[a] = 1.0
        x, exact = least_norm(gt, target)  # least norm: outside the constraints
        wrenches[a] = combine(x.reshape(1, -1), system)[0]
        clear = clear and exact
    if n_forces == system_rank:
        _, found, rel = orthonormal(forces, scale, tol)
        clear = clear and found == chain_span and settled(rel, chain_span, th)
    source = system
    if n_act and system_rank:
        largest = 1.0
        for a in range(n_act):
            for k in range(system_rank):
                largest = max(largest, abs(gt[a, k]))
        sigma, vt = null_space(gt)
        kept = system_rank - n_constraint
        found = 0
        for i in range(sigma.shape[0]):
            if sigma[i] > 1e-9 * largest:
                found += 1
        clear = clear and found == kept and settled(sigma / largest, kept, th)
        source = combine(vt[kept:].copy(), system)
    constraint, ok = constraint_lines(source, scale, tol, n_constraint, direction, th, frame)
    clear = clear and ok
    units = unit(constraint, scale)
    for i in range(n_constraint):
        size = norm(units[i, :3])
        if pool[leg[8] + i]:
            clear = clear and size <= th[ROUNDING]
        else:
            clear = clear and size >= th[CLEAR_RANK]
    actuation = np.empty((n_act, 6))
    for a in range(n_act):
        line, ok = lines_in_coset(wrenches[a], constraint, scale, th, pivot, True)
        actuation[a] = line
        clear = clear and ok
    return constraint, actuation, forces, clear


def row_scaled_det(m: FloatArray) -> float:
    """det of a square matrix with each row over its largest |entry|, 1 for 0 × 0
    (``verdict.analysis._row_scaled_det``)."""
    k = m.shape[0]
    if k == 0:
        return 1.0
    scaled_rows = m.copy()
    for r in range(k):
        size = 0.0
        for c in range(k):
            size = max(size, abs(m[r, c]))
        for c in range(k):
            scaled_rows[r, c] = m[r, c] / (size if size > 0 else 1.0)
    return det(scaled_rows)


def aspect_sign(
    twists: FloatArray,
    free: IntArray,
    task: IntArray,
    actuation: FloatArray,
    joint_screws: FloatArray,
    legs: IntArray,
    constraint: FloatArray,
    th: FloatArray,
) -> float:
    """The sign of det(∂q_a/∂task) at one pose, 0 where not defined
    (``verdict.analysis.aspect_signs``): ``twists`` (6, 6) the pose twists about the
    platform point; ``actuation`` (n, 6) every actuation wrench in the robot's order of
    actuated joints, with their screws and legs; ``constraint`` (c, 6)."""
    n, t = actuation.shape[0], task.shape[0]
    if n != t or t == 0:
        return 0.0
    moving = np.empty((t, 6))
    for j in range(t):
        moving[j] = twists[task[j]]
    ok = True
    if free.shape[0]:
        if constraint.shape[0] == 0:
            return 0.0
        loose = np.empty((free.shape[0], 6))
        for f in range(free.shape[0]):
            loose[f] = twists[free[f]]
        lhs = reciprocal(constraint, loose)
        rhs = -reciprocal(constraint, moving)
        c = pinv(lhs) @ rhs
        residual = lhs @ c - rhs
        worst, big = 0.0, 0.0
        for a in range(rhs.shape[0]):
            for b in range(rhs.shape[1]):
                worst = max(worst, abs(residual[a, b]))
                big = max(big, abs(rhs[a, b]))
        ok = worst <= 1e-9 * max(1.0, big)
        moving = moving + c.T.copy() @ loose
    det_a = row_scaled_det(reciprocal(actuation, moving))
    det_b = 1.0
    top = 0
    for i in range(n):
        top = max(top, legs[i])
    for leg in range(top + 1):  # the legs in order, as np.unique
        count = 0
        for i in range(n):
            if legs[i] == leg:
                count += 1
        if count == 0:
            continue
        mine = np.empty((count, 6))
        screws = np.empty((count, 6))
        at = 0
        for i in range(n):
            if legs[i] == leg:
                mine[at], screws[at] = actuation[i], joint_screws[i]
                at += 1
        det_b = det_b * row_scaled_det(reciprocal(mine, screws))
    ok = ok and abs(det_a) > th[ASPECT_TOL] and abs(det_b) > th[ASPECT_TOL]
    if not ok:
        return 0.0
    return (1.0 if det_a > 0 else -1.0) * (1.0 if det_b > 0 else -1.0)


def legs_step(
    screws: FloatArray,
    pivots: FloatArray,
    tables: tuple[IntArray, IntArray, IntArray, IntArray, IntArray, IntArray, IntArray],
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
) -> tuple[FloatArray, FloatArray, bool]:
    """Every leg (:func:`leg_step`): the matrix's rows (every leg's constraint lines, then
    every actuation line), every line (each leg's constraint and actuation lines, leg by
    leg, then every chain force) and whether every leg is clear."""
    legs, chains, acts, pool, meta, _, _ = tables
    n_c, n_a = meta[M_CONSTRAINTS], meta[M_ACTUATIONS]
    rows = np.empty((n_c + n_a, 6))
    every = np.empty((n_c + n_a + meta[M_CHAIN_FORCES], 6))
    chain_forces = np.empty((meta[M_CHAIN_FORCES], 6))
    regular, at_c, at_a, at_e, at_f = True, 0, n_c, 0, 0
    for i in range(legs.shape[0]):
        constraint, actuation, forces, clear = leg_step(
            screws, legs[i], chains, acts, pool, pivots[i], scale, tol, th, frame
        )
        regular = regular and clear
        for r in range(constraint.shape[0]):
            rows[at_c], every[at_e] = constraint[r], constraint[r]
            at_c, at_e = at_c + 1, at_e + 1
        for r in range(actuation.shape[0]):
            rows[at_a], every[at_e] = actuation[r], actuation[r]
            at_a, at_e = at_a + 1, at_e + 1
        for r in range(forces.shape[0]):
            chain_forces[at_f] = forces[r]
            at_f += 1
    every[at_e:] = chain_forces
    return rows, every, regular


def matrix_step(
    rows: FloatArray,
    n_c: int,
    meta: IntArray,
    scale: float,
    th: FloatArray,
    frame: FloatArray,
    out: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, bool]:
    """The governing lines of the matrix's rows (``n_c`` constraint rows first; a
    principal basis oriented canonically), det and σ-ratio into ``out[0:2]``, the lines'
    unit screws, directions and points, and whether the lines' types, counts and the σ-ratio
    are the home's clearly (``BatchEvaluator._verdicts``)."""
    k = rows.shape[0]
    lines = np.empty((k, 6))
    directions = np.empty((k, 3))
    points = np.empty((k, 3))
    kinds = np.empty(k, dtype=np.int64)
    regular, couples, n_forces = True, 0, 0
    for r in range(k):
        screw, kind, direction, point, _, clear = governing_line(rows[r], scale, th)
        lines[r], directions[r], points[r], kinds[r] = screw, direction, point, kind
        regular = regular and clear
    if meta[M_PRINCIPAL]:  # wrenches._oriented_rows: det(C F_rᵀ) >= 0, the last row turned
        turn = orientation(normalised(lines[:n_c], scale), frame[1 : n_c + 1])
        lines[n_c - 1] *= turn
        directions[n_c - 1] *= turn
    for r in range(k):
        couples += 1 if r < n_c and kinds[r] == 1 else 0
        n_forces += 1 if r >= n_c and kinds[r] == 0 else 0
    regular = regular and couples == meta[M_COUPLES] and n_forces == meta[M_FORCES]
    matrix = normalised(lines, scale)
    if not np.all(np.isfinite(matrix)):
        regular = False
        matrix = np.eye(k, 6)  # a placeholder, never a row's value
    sigma, ratio, determinant = matrix_verdict(matrix, th)
    regular = regular and math.isfinite(ratio) and th[FALLBACK_SIGMA] <= ratio <= 1.0
    if k == 6:
        product = 1.0
        for i in range(6):
            product *= sigma[i]
        regular = (
            regular
            and math.isfinite(determinant)
            and abs(abs(determinant) - product) <= 1e-8 * product
        )
    out[0], out[1] = determinant, ratio
    return lines, directions, points, regular


def two_step(
    lines: FloatArray,
    directions: FloatArray,
    points: FloatArray,
    n_c: int,
    scale: float,
    th: FloatArray,
    out: FloatArray,
) -> bool:
    """Class II's conditions into ``out`` (4,): each leg's two actuation forces made to
    meet (the first moved by the constraint couples), dimensionless; and whether the
    meetings are clear and neither Fig. 2 (i) nor (ii) is near holding
    (``BatchEvaluator._verdicts``'s class-II tests)."""
    regular = True
    met = np.empty((2, 3))
    for pair in range(2):
        ends = np.empty((2, 3, 3))  # per force: direction, moment, point (dimensionless)
        for x in range(2):
            r = n_c + 2 * pair + x
            ends[x, 0] = directions[r]
            ends[x, 1] = lines[r, 3:] / scale
            ends[x, 2] = points[r] / scale
        point, found, clear = meeting_pair(ends[0], ends[1], directions[:n_c], th)
        regular = regular and found and clear
        met[pair] = point
    class_two(met[0], met[1], directions[n_c : n_c + 4], directions[:n_c], out)
    margin = th[FALLBACK_CONDITION]
    return regular and out[2] >= margin and abs(out[1]) >= margin


def three_step(
    every: FloatArray, rows: IntArray, scale: float, th: FloatArray, out: FloatArray
) -> bool:
    """Class III's conditions of the representation's six lines (``rows`` among every
    line) into ``out`` (9,), and whether none of Fig. 3's conditions is near holding
    (``BatchEvaluator._verdicts``'s class-III tests)."""
    points = np.empty((6, 3))
    directions = np.empty((6, 3))
    for x in range(6):
        _, _, direction, point, _, _ = governing_line(every[rows[x]], scale, th)
        points[x], directions[x] = point / scale, direction
    class_three(points, directions, out)
    margin = th[FALLBACK_CONDITION]
    regular = abs(out[1]) >= margin and out[4] >= margin and out[2] >= margin
    regular = regular and max(abs(out[5]), abs(out[7])) >= margin
    ab, cd, ef, ij = directions[0], directions[1], directions[2], directions[4]
    regular = regular and max(norm(cross(ef, cd)), norm(cross(ij, ab))) >= margin
    return bool(regular and max(norm(cross(ef, ab)), norm(cross(ij, cd))) >= margin)


def class_step(
    directions: FloatArray,
    n_c: int,
    every: FloatArray,
    meta: IntArray,
    pool: IntArray,
    six: IntArray,
    pairs: IntArray,
    scale: float,
    th: FloatArray,
    out: FloatArray,
) -> bool:
    """Class I's conditions (Eq. (15)) into ``out[3:5]`` (``n_c`` constraint lines
    first), and whether they and the six actuation forces' parallel pairs are the
    home's clearly."""
    regular = True
    out[3], out[4] = 0.0, 0.0
    if meta[M_CLASS] == 1:
        s, n = directions[n_c:], directions[:n_c]
        out[3] = dot(cross(s[0], s[1]), s[2])  # Eq. (15a)
        out[4] = dot(cross(n[0], n[1]), n[2])  # Eq. (15b)
        regular = min(abs(out[3]), abs(out[4])) >= th[FALLBACK_CONDITION]
    if meta[M_THREE]:
        rows = pool[meta[M_THREE_AT] : meta[M_THREE_AT] + 6]
        regular = three_step(every, rows, scale, th, out[O_THREE : O_THREE + 9]) and regular
    for k in range(six.shape[0]):
        chosen = np.empty((6, 3))
        for x in range(6):
            _, kind, direction, _, _, clear = governing_line(every[six[k, x]], scale, th)
            chosen[x] = direction
            regular = regular and kind == 0 and clear
        for x in range(6):
            for y in range(x + 1, 6):
                gap = norm(cross(chosen[x], chosen[y]))
                if pairs[k, x, y]:
                    regular = regular and gap <= th[PARALLEL]
                else:
                    regular = regular and gap >= th[FALLBACK_CONDITION]
    return regular


def pose_verdict(
    raw: FloatArray,
    origin: FloatArray,
    pivots: FloatArray,
    twists: FloatArray,
    tables: tuple[IntArray, IntArray, IntArray, IntArray, IntArray, IntArray, IntArray],
    extra: tuple[IntArray, IntArray, IntArray],
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
    out: FloatArray,
) -> bool:
    """The verdict columns of one pose from its joint screws ``raw`` (R, 6) (moments
    about the world origin), platform point ``origin``, leg pivots (L, 3) and pose
    twists (6, 6) (:func:`gcasing.model.robot.pose_twists`); written into ``out``: det,
    σ-ratio, aspect, class I's two conditions, class III's nine (from ``O_THREE``),
    class II's four (from ``O_TWO``), then the constraint lines (c × 6, from
    ``O_LINES``). Returns ``regular``
    (``BatchEvaluator._verdicts``)."""
    meta, free, task = tables[4], tables[5], tables[6]
    aspect_rows, six, pairs = extra
    screws = np.empty_like(raw)
    for r in range(raw.shape[0]):
        screws[r] = moved(raw[r], -origin)
    rows, every, regular = legs_step(screws, pivots, tables, scale, tol, th, frame)
    n_c = meta[M_CONSTRAINTS]
    if meta[M_PRINCIPAL]:
        # Overconstrained: an orthonormal basis of the constraints' principal span.
        k = meta[M_PRINCIPAL]
        chosen = tables[3][meta[M_CHOSEN] : meta[M_CHOSEN] + k]
        basis, clear = principal_rows(rows[:n_c], k, chosen, scale, th)
        regular = regular and clear
        rows = np.concatenate((basis, rows[n_c:]))
        n_c = k
    if n_c:
        # The task's serial singularity is decided per pose near it.
        loose = np.empty((free.shape[0], 6))
        for f in range(free.shape[0]):
            loose[f] = twists[free[f]]
        fixed = free_sigma(normalised(rows[:n_c], scale), loose)
        regular = regular and fixed >= th[FALLBACK_CONDITION]
    lines, directions, points, clear = matrix_step(rows, n_c, meta, scale, th, frame, out)
    regular = regular and clear
    out[2] = 0.0
    if meta[M_REFERENCE] != 0:
        acting = np.empty((aspect_rows.shape[0], 6))
        joint = np.empty((aspect_rows.shape[0], 6))
        for j in range(aspect_rows.shape[0]):
            acting[j] = rows[n_c + aspect_rows[j, 1]]
            joint[j] = screws[aspect_rows[j, 2]]
        out[2] = meta[M_REFERENCE] * aspect_sign(
            twists, free, task, acting, joint, aspect_rows[:, 0].copy(), rows[:n_c], th
        )
    clear = class_step(directions, n_c, every, meta, tables[3], six, pairs, scale, th, out)
    regular = regular and clear
    if meta[M_CLASS] == 2:
        clear = two_step(lines, directions, points, n_c, scale, th, out[O_TWO : O_TWO + 4])
        regular = regular and clear
    for r in range(n_c):
        out[O_LINES + 6 * r : O_LINES + 6 + 6 * r] = lines[r]
    return regular
