"""Line kernels of one pose, for the compiled verdict: governing lines, lines in a coset,
constraint lines, the matrix verdict (issue #25 item 2).

One-pose forms of :mod:`gcasing.wrenches`' stacked functions (named in each
docstring), written on workspace rows like :mod:`gcasing.engine.kernels`, whose
conventions (``w``, ``top``, ``th``, ``frame``) they share. No compiler is imported here.
"""

from __future__ import annotations

import math

from gcasing._arrays import FloatArray
from gcasing.engine.kernels import (
    CLEAR_RANK,
    GRAM_GUARD,
    LINE_MARGIN,
    PITCH_TOL,
    TIE,
    canonical,
    orientation,
    orthonormal,
    pitch,
    reciprocal,
    scale_rows,
    settled,
)
from gcasing.engine.small_linalg import (
    copy_rows,
    det,
    dot,
    norm,
    pinv_apply,
    svd_values,
    svd_wide,
    symmetric_eigenvalues,
)


def governing_line(
    w: FloatArray, src: int, scale: float, th: FloatArray, line: int, place: int
) -> tuple[int, float, bool]:
    """The screw in row ``src`` (moments about the platform point) as a force, couple or
    screw (``verdict.lines.governing_lines``): its unit screw into row ``line``, its unit
    direction and the axis point nearest the platform point into row ``place``
    (columns 0-2, 3-5); returns the kind (0 force, 1 couple, 2 screw), the pitch (0 for
    a force) and whether the type is clear."""
    h = pitch(w, src, scale, th)
    couple = math.isinf(h)
    size_s = norm(w, src, 0, 3)
    size_m = norm(w, src, 3, 3)
    by = 1.0 if couple or size_s == 0 else size_s
    s0, s1, s2 = w[src, 0] / by, w[src, 1] / by, w[src, 2] / by
    m0, m1, m2 = w[src, 3] / by, w[src, 4] / by, w[src, 5] / by
    hh = 0.0 if couple else h
    v0, v1, v2 = m0 - hh * s0, m1 - hh * s1, m2 - hh * s2
    f0, f1, f2 = s1 * v2 - s2 * v1, s2 * v0 - s0 * v2, s0 * v1 - s1 * v0  # s × (m - h s)
    along = f0 * s0 + f1 * s1 + f2 * s2
    p0, p1, p2 = f0 - s0 * along, f1 - s1 * along, f2 - s2 * along
    force = not couple and abs(h) <= th[PITCH_TOL] * scale
    if force:
        m0, m1, m2 = p1 * s2 - p2 * s1, p2 * s0 - p0 * s2, p0 * s1 - p1 * s0  # p × s
    by_m = size_m if size_m > 0 else 1.0
    n0, n1, n2 = w[src, 3] / by_m, w[src, 4] / by_m, w[src, 5] / by_m
    if couple:
        w[line, 0], w[line, 1], w[line, 2] = 0.0, 0.0, 0.0
        w[line, 3], w[line, 4], w[line, 5] = n0, n1, n2
        w[place, 0], w[place, 1], w[place, 2] = n0, n1, n2
        clear = size_s * scale * th[LINE_MARGIN] <= th[PITCH_TOL] * size_m and size_m > 0
    else:
        w[line, 0], w[line, 1], w[line, 2] = s0, s1, s2
        w[line, 3], w[line, 4], w[line, 5] = m0, m1, m2
        w[place, 0], w[place, 1], w[place, 2] = s0, s1, s2
        clear = size_s * scale >= th[LINE_MARGIN] * th[PITCH_TOL] * size_m
        if force:
            clear = clear and abs(hh) * th[LINE_MARGIN] <= th[PITCH_TOL] * scale
        else:
            clear = clear and abs(hh) >= th[LINE_MARGIN] * th[PITCH_TOL] * scale
        clear = clear and size_s > 0
    w[place, 3], w[place, 4], w[place, 5] = p0, p1, p2
    kind = 1 if couple else (0 if force else 2)
    return kind, 0.0 if force else h, clear


def through_pivot(
    w: FloatArray,
    src: int,
    couples: int,
    k: int,
    pivot: int,
    scale: float,
    th: FloatArray,
    dst: int,
    top: int,
) -> None:
    """The screw in row ``src`` moved by the couples (k, 6) ``couples ..`` (zero rows no
    couple) to the least moment about ``pivot`` (row, columns 0-2) into row ``dst``
    (``verdict.lines._through_pivot``); a couple is kept. Scratch: k + 9 rows."""
    copy_rows(w, src, dst, 1)
    if math.isinf(pitch(w, src, scale, th)):
        return
    axes, target, alpha = top, top + 3, top + 4
    for j in range(k):
        for i in range(3):
            w[axes + i, j] = w[couples + j, 3 + i]
    x = w[pivot, 1] * w[src, 2] - w[pivot, 2] * w[src, 1]
    y = w[pivot, 2] * w[src, 0] - w[pivot, 0] * w[src, 2]
    z = w[pivot, 0] * w[src, 1] - w[pivot, 1] * w[src, 0]
    w[target, 0], w[target, 1], w[target, 2] = x - w[src, 3], y - w[src, 4], z - w[src, 5]
    pinv_apply(w, axes, 3, k, target, 1, alpha, top + 5)
    for j in range(k):
        for i in range(6):
            w[dst, i] += w[alpha, j] * w[couples + j, i]


def _couples_of(
    w: FloatArray, others: int, k: int, scale: float, th: FloatArray, flags: int, masked: int
) -> float:
    """Which screws (k, 6) ``others ..`` are couples (1.0 in row ``flags``), the screws with
    every other row zeroed (rows ``masked ..``), and the largest moment part's norm among
    them all."""
    largest = 0.0
    for j in range(k):
        couple = math.isinf(pitch(w, others + j, scale, th))
        w[flags, j] = 1.0 if couple else 0.0
        for i in range(6):
            w[masked + j, i] = w[others + j, i] if couple else 0.0
        largest = max(largest, norm(w, others + j, 3, 3))
    return largest


def lines_in_coset(
    w: FloatArray,
    src: int,
    others: int,
    k: int,
    scale: float,
    th: FloatArray,
    pivot: int,
    by_pivot: bool,
    dst: int,
    top: int,
) -> bool:
    """An element of ``w[src] + span(others)`` (others (k, 6), k <= 6) of zero pitch near
    ``w[src]`` into row ``dst``, and whether the choice is clear
    (``verdict.lines.lines_in_coset``; through ``pivot`` first where ``by_pivot``).
    Scratch: 2k + 12 rows."""
    if k == 0:
        copy_rows(w, src, dst, 1)
        return True
    flags, along, screw, masked = top, top + 1, top + 2, top + 3
    largest = _couples_of(w, others, k, scale, th, flags, masked)
    if by_pivot:
        through_pivot(w, src, masked, k, pivot, scale, th, screw, masked + k)
    else:
        copy_rows(w, src, screw, 1)
    h = pitch(w, screw, scale, th)
    done = math.isinf(h) or abs(h) <= th[PITCH_TOL] * scale
    copy_rows(w, screw, dst, 1)
    any_couple, all_couples = False, True
    for j in range(k):
        w[along, j] = dot(w, others + j, 3, screw, 0, 3) * w[flags, j]
        any_couple = any_couple or w[flags, j] == 1.0
        all_couples = all_couples and w[flags, j] == 1.0
    size = dot(w, along, 0, along, 0, k)
    by_couples = not done and any_couple and size > 0
    b0 = dot(w, screw, 0, screw, 3, 3)
    if by_couples:
        for j in range(k):
            alpha = -b0 * w[along, j] / size
            for i in range(6):
                w[dst, i] += alpha * w[masked + j, i]
    # Each other screw alone: the pitch quadratic (s + λ sc)·(m + λ mc) = 0.
    best_size, best_j, best_lam = math.inf, 0, 0.0
    a2_0, a1_0, disc_0, linear_0, first, second = 0.0, 0.0, 0.0, False, 0.0, 0.0
    for j in range(k):
        a2 = dot(w, others + j, 0, others + j, 3, 3)
        a1 = dot(w, screw, 0, others + j, 3, 3) + dot(w, others + j, 0, screw, 3, 3)
        linear = abs(a2) <= 1e-14 * (abs(a1) + abs(b0))
        disc = a1 * a1 - 4 * a2 * b0
        root = math.sqrt(max(disc, 0.0))
        safe = 1.0 if linear else a2
        lam0, lam1 = (-a1 + root) / (2 * safe), (-a1 - root) / (2 * safe)
        if linear:
            lam0 = -b0 / (1.0 if a1 == 0 else a1)
        if j == 0:
            a2_0, a1_0, disc_0, linear_0, first, second = a2, a1, disc, linear, lam0, lam1
        for r in range(2):
            lam = lam0 if r == 0 else lam1
            valid = (a1 != 0 if linear else disc >= 0) if r == 0 else (not linear and disc >= 0)
            if valid and abs(lam) < best_size:
                x = w[screw, 0] + lam * w[others + j, 0]
                y = w[screw, 1] + lam * w[others + j, 1]
                z = w[screw, 2] + lam * w[others + j, 2]
                if math.sqrt(x * x + y * y + z * z) > 0:
                    best_size, best_j, best_lam = abs(lam), j, lam
    if not done and not by_couples and math.isfinite(best_size):
        for i in range(6):
            w[dst, i] = w[screw, i] + best_lam * w[others + best_j, i]
    couples_clear = math.sqrt(size) >= th[CLEAR_RANK] * largest * norm(w, screw, 0, 3)
    if k > 1:
        return bool(done or (all_couples and couples_clear))
    if w[flags, 0] == 1.0:
        conditioned = couples_clear
    elif linear_0:
        conditioned = abs(a1_0) >= th[CLEAR_RANK] * abs(b0)
    else:
        conditioned = abs(disc_0) >= th[TIE] * (a1_0 * a1_0 + abs(4 * a2_0 * b0)) and abs(
            abs(first) - abs(second)
        ) >= th[TIE] * (abs(first) + abs(second))
    return done or conditioned


def constraint_lines(
    w: FloatArray,
    src: int,
    k: int,
    scale: float,
    tol: float,
    rank: int,
    direction_rank: int,
    th: FloatArray,
    frame: FloatArray,
    dst: int,
    top: int,
) -> bool:
    """A basis (rank, 6) into rows ``dst ..`` of the screw system (k, 6) ``src ..``
    preferring lines, canonical, with the structure's ranks, and whether every decision
    is clear (``verdict.lines.constraint_lines``). Scratch: 2k + 4 rank + 40 rows."""
    basis, rel = top, top + 6
    found_rank = orthonormal(w, src, k, scale, tol, basis, rel, rel + 1)
    clear = found_rank == rank and settled(w, rel, min(k, 6), rank, th)
    direction, sigma, vt = rel + 1, rel + 4, rel + 5
    mixed, others, scratch = vt + rank, vt + 2 * rank, vt + 3 * rank
    if rank >= 2:
        for r in range(rank):
            for i in range(3):
                w[direction + i, r] = w[basis + r, i]
        count = svd_wide(w, direction, 3, rank, sigma, vt, scratch)
        top_s = max(1.0, w[sigma, 0])
        for j in range(count):
            w[sigma, j] /= top_s
        clear = clear and settled(w, sigma, count, direction_rank, th)
    if rank >= 2 and direction_rank > 0:
        for r in range(rank):  # mixed = vt @ basis
            for i in range(6):
                total = 0.0
                for c in range(rank):
                    total += w[vt + r, c] * w[basis + c, i]
                w[mixed + r, i] = total
        at = 0
        for r in range(direction_rank, rank):  # the couples
            copy_rows(w, mixed + r, dst + at, 1)
            at += 1
        for r in range(direction_rank):  # each other row, a line in its coset
            o = 0
            for x in range(r + 1, direction_rank):
                copy_rows(w, mixed + x, others + o, 1)
                o += 1
            copy_rows(w, dst, others + o, at)
            o += at
            ok = lines_in_coset(w, mixed + r, others, o, scale, th, 0, False, dst + at, scratch)
            clear = clear and ok
            at += 1
    else:
        copy_rows(w, basis, dst, rank)
    for r in range(rank):
        sign = canonical(w, dst + r, scale, frame)
        for i in range(6):
            w[dst + r, i] *= sign
    if rank >= 2:
        copy_rows(w, dst, scratch, rank)
        scale_rows(w, scratch, rank, scale)
        turn = orientation(w, scratch, rank, frame, scratch + rank)
        for i in range(6):
            w[dst + rank - 1, i] *= turn
    return clear


def matrix_verdict(
    w: FloatArray, a: int, k: int, th: FloatArray, sigma: int, top: int
) -> tuple[int, float, float]:
    """Singular values (into row ``sigma``; their count returned), σ-ratio and
    determinant (NaN unless 6 × 6) of the normalised matrix (k, 6) in rows ``a ..``
    (``verdict.jacobian.matrix_verdict``: the Gram matrix's eigenvalues above the guard,
    the SVD's values below). Scratch: 2k + 7 rows."""
    if k == 0:
        return 0, 0.0, math.nan
    count = 6
    if k == 6:
        gram = top
        for x in range(6):
            for y in range(x, 6):  # symmetric: a · b is b · a to the bit
                w[gram + x, y] = dot(w, a + x, 0, a + y, 0, 6)
                w[gram + y, x] = w[gram + x, y]
        symmetric_eigenvalues(w, gram, 6, gram + 6, gram + 7)
        for i in range(6):
            w[sigma, i] = math.sqrt(max(w[gram + 6, 5 - i], 0.0))
        ratio = w[sigma, 5] / w[sigma, 0]
        if not ratio >= th[GRAM_GUARD]:
            svd_values(w, a, 6, 6, sigma, top)
        value = det(w, a, 6, top)
    else:
        count = svd_values(w, a, k, 6, sigma, top)
        value = math.nan
    top_s = w[sigma, 0]
    ratio = w[sigma, 5] / (top_s if top_s > 0 else 1.0) if count >= 6 else 0.0
    return count, ratio, value


def free_sigma(w: FloatArray, rows: int, c: int, twists: int, f: int, top: int) -> float:
    """How firmly normalised constraint lines (c, 6) ``rows ..`` fix the free
    coordinates' twists (f, 6) ``twists ..``: the least singular value of their work, 1
    with none or fewer rows (``verdict.jacobian.free_coordinate_sigma``). Scratch:
    2c + f + 2 rows."""
    if f == 0 or c < f:
        return 1.0
    reciprocal(w, rows, c, twists, f, top)
    count = svd_values(w, top, c, f, top + c, top + c + 1)
    return float(w[top + c, count - 1])
