"""Line kernels of one pose, for the compiled verdict: governing lines, lines in a coset,
constraint lines, the matrix verdict (issue #25 item 2).

One-pose forms of :mod:`gcasing.wrenches`' stacked functions (named in each
docstring), written for numba's nopython mode like :mod:`gcasing.engine.kernels`,
whose conventions (``th``, ``frame``) they share. No compiler is imported here.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine.kernels import (
    CASE_TOL,
    CLEAR_RANK,
    GRAM_GUARD,
    LINE_MARGIN,
    MEET_GAP,
    PITCH_TOL,
    TIE,
    canonical,
    count_above,
    cross,
    det,
    dot,
    norm,
    orientation,
    orthonormal,
    pinv,
    pitch,
    reciprocal,
    scaled,
    settled,
    svd_full,
    svd_values,
)


def governing_line(
    w: FloatArray, scale: float, th: FloatArray
) -> tuple[FloatArray, int, FloatArray, FloatArray, float, bool]:
    """A screw (6,), moments about the platform point, as a force, couple or screw
    (``verdict.lines.governing_lines``): the unit screw, the kind (0 force, 1 couple, 2 screw),
    the unit direction, the axis point nearest the platform point, the pitch, and
    whether the type is clear."""
    h = pitch(w, scale, th)
    couple = math.isinf(h)
    size_s = norm(w[:3])
    unit = w / (1.0 if couple or size_s == 0 else size_s)
    s = unit[:3].copy()
    hh = 0.0 if couple else h
    foot = cross(s, unit[3:] - hh * s)
    point = foot - s * dot(foot, s)
    force = not couple and abs(h) <= th[PITCH_TOL] * scale
    screw = unit.copy()
    if force:
        screw[3:] = cross(point, s)
    size_m = norm(w[3:])
    n = w[3:] / (size_m if size_m > 0 else 1.0)
    if couple:
        screw[:3] = 0.0
        screw[3:] = n
        clear = size_s * scale * th[LINE_MARGIN] <= th[PITCH_TOL] * size_m and size_m > 0
    else:
        clear = size_s * scale >= th[LINE_MARGIN] * th[PITCH_TOL] * size_m
        if force:
            clear = clear and abs(hh) * th[LINE_MARGIN] <= th[PITCH_TOL] * scale
        else:
            clear = clear and abs(hh) >= th[LINE_MARGIN] * th[PITCH_TOL] * scale
        clear = clear and size_s > 0
    kind = 1 if couple else (0 if force else 2)
    direction = n.copy() if couple else s
    return screw, kind, direction, point, 0.0 if force else h, clear


def through_pivot(
    w: FloatArray, couples: FloatArray, pivot: FloatArray, scale: float, th: FloatArray
) -> FloatArray:
    """``w`` moved by the couples (k, 6; zero rows no couple) to the least moment about
    ``pivot`` (``verdict.lines._through_pivot``); a couple ``w`` is kept."""
    if math.isinf(pitch(w, scale, th)):
        return w.copy()
    k = couples.shape[0]
    axes = np.empty((3, k))
    for j in range(k):
        for i in range(3):
            axes[i, j] = couples[j, 3 + i]
    target = cross(pivot, w[:3]) - w[3:]
    inverse = pinv(axes)
    out = w.copy()
    for j in range(k):
        alpha = dot(inverse[j], target)
        for i in range(6):
            out[i] += alpha * couples[j, i]
    return out


def couples_of(
    others: FloatArray, scale: float, th: FloatArray
) -> tuple[npt.NDArray[np.bool_], FloatArray, float]:
    """Which screws (k, 6) are couples, the screws with every other row zeroed, and the
    largest moment part's norm among them all."""
    k = others.shape[0]
    couple = np.zeros(k, dtype=np.bool_)
    masked = np.zeros((k, 6))
    largest = 0.0
    for j in range(k):
        couple[j] = math.isinf(pitch(others[j], scale, th))
        if couple[j]:
            masked[j] = others[j]
        largest = max(largest, norm(others[j, 3:]))
    return couple, masked, largest


def lines_in_coset(
    w: FloatArray,
    others: FloatArray,
    scale: float,
    th: FloatArray,
    pivot: FloatArray,
    by_pivot: bool,
) -> tuple[FloatArray, bool]:
    """An element of ``w + span(others)`` (others (k, 6)) of zero pitch near ``w``, and
    whether the choice is clear (``verdict.lines.lines_in_coset``; through ``pivot`` first
    where ``by_pivot``)."""
    k = others.shape[0]
    if k == 0:
        return w.copy(), True
    couple, masked, largest = couples_of(others, scale, th)
    if by_pivot:
        w = through_pivot(w, masked, pivot, scale, th)
    h = pitch(w, scale, th)
    done = math.isinf(h) or abs(h) <= th[PITCH_TOL] * scale
    out = w.copy()
    sw, mw = w[:3], w[3:]
    along = np.zeros(k)
    for j in range(k):
        along[j] = dot(others[j, 3:], sw) * (1.0 if couple[j] else 0.0)
    size = dot(along, along)
    by_couples = not done and np.any(couple) and size > 0
    if by_couples:
        a0 = dot(sw, mw)
        for j in range(k):
            alpha = -a0 * along[j] / size
            for i in range(6):
                out[i] += alpha * masked[j, i]
    # Each other screw alone: the pitch quadratic (s + λ sc)·(m + λ mc) = 0.
    lam = np.zeros((k, 2))
    best_size, best_j, best_r = math.inf, 0, 0
    a2 = np.zeros(k)
    a1 = np.zeros(k)
    disc = np.zeros(k)
    linear = np.zeros(k, dtype=np.bool_)
    b0 = dot(sw, mw)
    for j in range(k):
        sc, mc = others[j, :3], others[j, 3:]
        a2[j] = dot(sc, mc)
        a1[j] = dot(sw, mc) + dot(sc, mw)
        linear[j] = abs(a2[j]) <= 1e-14 * (abs(a1[j]) + abs(b0))
        disc[j] = a1[j] * a1[j] - 4 * a2[j] * b0
        root = math.sqrt(max(disc[j], 0.0))
        safe = 1.0 if linear[j] else a2[j]
        lam[j, 0] = (-a1[j] + root) / (2 * safe)
        lam[j, 1] = (-a1[j] - root) / (2 * safe)
        if linear[j]:
            lam[j, 0] = -b0 / (1.0 if a1[j] == 0 else a1[j])
        for r in range(2):
            valid = (
                (a1[j] != 0 if linear[j] else disc[j] >= 0)
                if r == 0
                else (not linear[j] and disc[j] >= 0)
            )
            found = valid and norm(sw + lam[j, r] * others[j, :3]) > 0
            if found and abs(lam[j, r]) < best_size:
                best_size, best_j, best_r = abs(lam[j, r]), j, r
    if not done and not by_couples and math.isfinite(best_size):
        out = w + lam[best_j, best_r] * others[best_j]
    couples_clear = math.sqrt(size) >= th[CLEAR_RANK] * largest * norm(sw)
    if k > 1:
        return out, bool(done or (np.all(couple) and couples_clear))
    first, second = lam[0, 0], lam[0, 1]
    if couple[0]:
        conditioned = couples_clear
    elif linear[0]:
        conditioned = abs(a1[0]) >= th[CLEAR_RANK] * abs(b0)
    else:
        conditioned = abs(disc[0]) >= th[TIE] * (a1[0] * a1[0] + abs(4 * a2[0] * b0)) and abs(
            abs(first) - abs(second)
        ) >= th[TIE] * (abs(first) + abs(second))
    return out, done or conditioned


def constraint_lines(
    system: FloatArray,
    scale: float,
    tol: float,
    rank: int,
    direction_rank: int,
    th: FloatArray,
    frame: FloatArray,
) -> tuple[FloatArray, bool]:
    """A basis (rank, 6) of the screw system (k, 6) preferring lines, canonical, with
    the structure's ranks, and whether every decision is clear
    (``verdict.lines.constraint_lines``)."""
    basis, found_rank, rel = orthonormal(system, scale, tol)
    clear = found_rank == rank and settled(rel, rank, th)
    basis = basis[:rank].copy()
    lines = basis
    if rank >= 2:
        direction = np.empty((3, rank))
        for r in range(rank):
            for i in range(3):
                direction[i, r] = basis[r, i]
        sigma, vt = svd_full(direction)
        top = max(1.0, sigma[0])
        clear = clear and settled(sigma / top, direction_rank, th)
        if direction_rank > 0:
            mixed = vt @ basis
            lines = np.empty((rank, 6))
            at = 0
            for r in range(direction_rank, rank):  # the couples
                lines[at] = mixed[r]
                at += 1
            for r in range(direction_rank):  # each other row, a line in its coset
                others = np.empty((direction_rank - 1 - r + at, 6))
                o = 0
                for x in range(r + 1, direction_rank):
                    others[o] = mixed[x]
                    o += 1
                for x in range(at):
                    others[o] = lines[x]
                    o += 1
                line, ok = lines_in_coset(mixed[r], others, scale, th, np.zeros(3), False)
                clear = clear and ok
                lines[at] = line
                at += 1
    for r in range(rank):
        sign = canonical(lines[r], scale, frame)
        for i in range(6):
            lines[r, i] *= sign
    if rank >= 2:
        turn = orientation(scaled(lines, scale), frame[1 : rank + 1])
        for i in range(6):
            lines[rank - 1, i] *= turn
    return lines, clear


def matrix_verdict(matrix: FloatArray, th: FloatArray) -> tuple[FloatArray, float, float]:
    """Singular values, σ-ratio and determinant (NaN unless 6 × 6) of a normalised
    matrix (k, 6) (``verdict.jacobian.matrix_verdict``: the Gram matrix's eigenvalues above
    the guard, the SVD's values below)."""
    k = matrix.shape[0]
    if k == 0:
        return np.zeros(0), 0.0, math.nan
    if k == 6:
        gram = np.empty((6, 6))
        for a in range(6):
            for b in range(6):
                gram[a, b] = dot(matrix[a], matrix[b])
        values = np.linalg.eigvalsh(gram)
        sigma = np.empty(6)
        for i in range(6):
            sigma[i] = math.sqrt(max(values[5 - i], 0.0))
        ratio = sigma[5] / sigma[0]
        if not ratio >= th[GRAM_GUARD]:
            sigma = svd_values(matrix)
        value = det(matrix)
    else:
        sigma = svd_values(matrix)
        value = math.nan
    top = sigma[0]
    ratio = sigma[5] / (top if top > 0 else 1.0) if sigma.shape[0] >= 6 else 0.0
    return sigma, ratio, value


def free_sigma(rows: FloatArray, twists: FloatArray) -> float:
    """How firmly normalised constraint lines (c, 6) fix the free coordinates' twists
    (f, 6): the least singular value of their work, 1 with none or fewer rows
    (``verdict.jacobian.free_coordinate_sigma``)."""
    if twists.shape[0] == 0 or rows.shape[0] < twists.shape[0]:
        return 1.0
    sigma = svd_values(reciprocal(rows, twists))
    return float(sigma[sigma.shape[0] - 1])


def rank_of(sigma: FloatArray, tol: float) -> int:
    """The rank of singular values at relative ``tol``."""
    return count_above(sigma, tol * sigma[0]) if sigma.shape[0] else 0


def bracket(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> float:
    """[abcd] of four homogeneous points (4,): det of the matrix of columns a, b, c, d,
    Eq. (1) (``gca.brackets``)."""
    m = np.empty((4, 4))
    for i in range(4):
        m[i, 0], m[i, 1], m[i, 2], m[i, 3] = a[i], b[i], c[i], d[i]
    return det(m)


def line_of(p: FloatArray, q: FloatArray) -> FloatArray:
    """The line (6,) joining two homogeneous points (``screws.lines_from_points``)."""
    out = np.empty(6)
    for i in range(3):
        out[i] = p[3] * q[i] - q[3] * p[i]
    out[3:] = cross(p[:3], q[:3])
    return out


def class_three(points: FloatArray, directions: FloatArray, out: FloatArray) -> None:
    """Class III's conditions of its six lines ab, cd, ef, gh, ij, kl (ef ∥ gh, ij ∥ kl):
    points (6, 3) and unit directions (6, 3), dimensionless; into ``out`` (9,): Eq. (27)
    and over the lines' norms, |N|, |tu| and the planes' sine, [tuba], over max(1, |tu|),
    [tudc], over it (``verdict.conditions.class_three_conditions``)."""
    dirs = directions.copy()
    for first, second in ((2, 3), (4, 5)):
        if dot(dirs[first], dirs[second]) < 0:
            dirs[second] = -dirs[second]
    h = np.ones((12, 4))
    for m in range(6):
        h[2 * m, :3] = points[m]
        h[2 * m + 1, :3] = points[m] + dirs[m]
    a, b, c, d, e, f, g, i, j, k = h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[8], h[9], h[10]
    norms = 1.0
    for m in range(6):
        norms *= norm(line_of(h[2 * m], h[2 * m + 1]))
    n = cross(f[:3] - e[:3], j[:3] - i[:3])  # Eq. (19): N = ef x ij
    tu = (  # Eq. (8): (ijk) ∧ (feg)
        bracket(i, f, e, g) * line_of(j, k)
        - bracket(j, f, e, g) * line_of(i, k)
        - bracket(k, f, e, g) * line_of(j, i)
    )
    tuba = bracket(f, e, g, b) * bracket(a, i, j, k) - bracket(f, e, g, a) * bracket(b, i, j, k)
    tudc = bracket(f, e, g, d) * bracket(c, i, j, k) - bracket(f, e, g, c) * bracket(d, i, j, k)
    value = dot(d[:3] - c[:3], n) * tuba - dot(b[:3] - a[:3], n) * tudc  # Eq. (26) = (27)
    two = cross(f[:3] - e[:3], g[:3] - e[:3])
    three = cross(j[:3] - i[:3], k[:3] - i[:3])
    two, three = two / norm(two), three / norm(three)
    size = max(1.0, norm(tu))
    out[0], out[1], out[2] = value, value / norms, norm(n)
    out[3], out[4] = norm(tu[:3]), norm(cross(two, three))
    out[5], out[6], out[7], out[8] = tuba, tuba / size, tudc, tudc / size


def meets(
    p1: FloatArray, s1: FloatArray, p2: FloatArray, s2: FloatArray, tol: float, th: FloatArray
) -> tuple[FloatArray, bool, float, float]:
    """Where two lines (points p, directions s (3,)) meet: their common point, whether
    they do (not parallel to ``tol``, at most ``MEET_GAP`` apart), the distance between
    them over max(1, |p2 - p1|) and |s1 × s2| (``verdict.conditions.meets``)."""
    normal = cross(s1, s2)
    size = norm(normal)
    d = p2 - p1
    safe = size if size > 0 else 1.0
    gap = abs(dot(d, normal)) / safe / max(1.0, norm(d))
    t = dot(cross(d, s2), normal) / (safe * safe)
    return p1 + t * s1, size > tol and gap <= th[MEET_GAP], gap, size


def meeting_pair(
    first: FloatArray, second: FloatArray, normals: FloatArray, th: FloatArray
) -> tuple[FloatArray, bool, bool]:
    """Two force lines (rows s, m, point: (3, 3) each) made to intersect, the first moved
    by the couples of axes ``normals`` (k, 3) where they do not meet: the common point,
    whether one is found and whether each decision is clear (``verdict.conditions.meeting_pairs``
    at ``DEFAULT_CASE_TOL``)."""
    tol, gap_tol = th[CASE_TOL], th[MEET_GAP]
    s1, m1, p1 = first[0], first[1], first[2]
    s2, m2, p2 = second[0], second[1], second[2]
    point, direct, gap, size = meets(p1, s1, p2, s2, tol, th)
    clear = (gap <= gap_tol / 100 or gap >= gap_tol * 100) and size >= 10 * tol
    mismatch = dot(s1, m2) + dot(s2, m1)
    k = normals.shape[0]
    system = np.empty((2, k))
    for j in range(k):
        system[0, j], system[1, j] = dot(normals[j], s1), dot(normals[j], s2)
    target = np.zeros(2)
    target[1] = -mismatch
    inverse = pinv(system)
    alpha = np.zeros(k)
    for j in range(k):
        alpha[j] = dot(inverse[j], target)
    solvable = True
    for e in range(2):
        solvable = solvable and abs(dot(system[e], alpha) - target[e]) <= 1e-12 + 1e-5 * abs(
            target[e]
        )
    moved = m1.copy()
    for j in range(k):
        moved += alpha[j] * normals[j]
    near = cross(s1, moved)  # the moved line's point nearest the origin
    near = near + s1 * dot(p1 - near, s1)
    shifted, ok, gap2, _ = meets(near, s1, p2, s2, tol, th)
    sigma = svd_values(system)
    conditioned = sigma[sigma.shape[0] - 1] >= th[CLEAR_RANK] * max(sigma[0], 1e-300)
    if direct:
        return point, True, clear
    return shifted, solvable and ok, clear and conditioned and solvable and gap2 <= gap_tol / 100


def class_two(
    b: FloatArray, e: FloatArray, forces: FloatArray, couples: FloatArray, out: FloatArray
) -> None:
    """Class II's conditions of the legs' meeting points b, e (3,), the forces' unit
    directions s11, s12, s21, s22 (4, 3) and the couples' axes n1, n2 (2, 3),
    dimensionless, into ``out`` (4,): Eq. (18)'s planes, over the normals' norms, the
    degenerate plane's product and over max(1, |e - b|)
    (``verdict.conditions.class_two_conditions``)."""
    h = cross(couples[0], couples[1])
    m1, m2 = cross(forces[0], forces[1]), cross(forces[2], forces[3])
    m3 = cross(e - b, h)
    planes = dot(cross(m1, m2), m3)  # Eq. (18)
    sizes = norm(m1) * norm(m2) * norm(m3)
    degenerate = norm(h) * norm(m1) * norm(m2) * norm(m3)
    out[0], out[1] = planes, planes / (sizes if sizes > 0 else 1.0)
    out[2], out[3] = degenerate, degenerate / max(1.0, norm(e - b))
