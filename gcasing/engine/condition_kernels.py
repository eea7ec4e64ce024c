"""Class conditions of one pose, for the compiled verdict: class II's meeting points and
planes, class III's brackets (issue #25 item 2).

One-pose forms of :mod:`gcasing.verdict.conditions`' stacked functions (named in each
docstring), written on workspace rows like :mod:`gcasing.engine.kernels` (a point or a
direction is columns 0-2 of a row, a homogeneous point columns 0-3). No compiler is
imported here.
"""

from __future__ import annotations

from gcasing._arrays import FloatArray
from gcasing.engine.kernels import CASE_TOL, CLEAR_RANK, MEET_GAP
from gcasing.engine.small_linalg import cross, det, dot, norm, pinv_apply, svd_values


def bracket(w: FloatArray, a: int, b: int, c: int, d: int, top: int) -> float:
    """[abcd] of four homogeneous points (rows, columns 0-3): det of the matrix of
    columns a, b, c, d, Eq. (1) (``gca.brackets``). Scratch: 8 rows."""
    for i in range(4):
        w[top + i, 0], w[top + i, 1] = w[a, i], w[b, i]
        w[top + i, 2], w[top + i, 3] = w[c, i], w[d, i]
    return det(w, top, 4, top + 4)


def line_of(w: FloatArray, p: int, q: int, dst: int) -> None:
    """The line joining two homogeneous points (rows ``p``, ``q``) into row ``dst``
    (``screws.lines_from_points``)."""
    for i in range(3):
        w[dst, i] = w[p, 3] * w[q, i] - w[q, 3] * w[p, i]
    cross(w, p, 0, q, 0, dst, 3)


def _difference(w: FloatArray, a: int, b: int, dst: int) -> None:
    """w[dst, :3] = w[a, :3] - w[b, :3]."""
    for i in range(3):
        w[dst, i] = w[a, i] - w[b, i]


def class_three(w: FloatArray, places: int, out: FloatArray, pose: int, o: int, top: int) -> None:
    """Class III's conditions of its six lines ab, cd, ef, gh, ij, kl (ef ∥ gh, ij ∥ kl):
    rows ``places ..`` (6) hold each line's unit direction (columns 0-2) and point
    (3-5), dimensionless; into ``out[pose, o : o + 9]``: Eq. (27) and over the lines' norms,
    |N|, |tu| and the planes' sine, [tuba], over max(1, |tu|), [tudc], over it
    (``verdict.conditions.class_three_conditions``). Scratch: 30 rows."""
    h, t = top, top + 12  # h: a, b, c, ... homogeneous (rows 2m, 2m + 1)
    for m in range(6):
        sign = 1.0
        if (m == 3 or m == 5) and dot(w, places + m - 1, 0, places + m, 0, 3) < 0:
            sign = -1.0
        for i in range(3):
            w[h + 2 * m, i] = w[places + m, 3 + i]
            w[h + 2 * m + 1, i] = w[places + m, 3 + i] + sign * w[places + m, i]
        w[h + 2 * m, 3], w[h + 2 * m + 1, 3] = 1.0, 1.0
    a, b, c, d, e, f, g = h, h + 1, h + 2, h + 3, h + 4, h + 5, h + 6
    i, j, k = h + 8, h + 9, h + 10
    norms = 1.0
    for m in range(6):
        line_of(w, h + 2 * m, h + 2 * m + 1, t)
        norms *= norm(w, t, 0, 6)
    n, tu, x, y = t, t + 1, t + 2, t + 3
    _difference(w, f, e, x)
    _difference(w, j, i, y)
    cross(w, x, 0, y, 0, n, 0)  # Eq. (19): N = ef x ij
    big = t + 4
    b_i = bracket(w, i, f, e, g, big)
    b_j = bracket(w, j, f, e, g, big)
    b_k = bracket(w, k, f, e, g, big)
    line_of(w, j, k, x)  # Eq. (8): (ijk) ∧ (feg)
    for q in range(6):
        w[tu, q] = b_i * w[x, q]
    line_of(w, i, k, x)
    for q in range(6):
        w[tu, q] = w[tu, q] - b_j * w[x, q]
    line_of(w, j, i, x)
    for q in range(6):
        w[tu, q] = w[tu, q] - b_k * w[x, q]
    tuba = bracket(w, f, e, g, b, big) * bracket(w, a, i, j, k, big) - bracket(
        w, f, e, g, a, big
    ) * bracket(w, b, i, j, k, big)
    tudc = bracket(w, f, e, g, d, big) * bracket(w, c, i, j, k, big) - bracket(
        w, f, e, g, c, big
    ) * bracket(w, d, i, j, k, big)
    _difference(w, d, c, x)
    _difference(w, b, a, y)
    value = dot(w, x, 0, n, 0, 3) * tuba - dot(w, y, 0, n, 0, 3) * tudc  # Eq. (26) = (27)
    two, three = t + 12, t + 13
    _difference(w, f, e, x)
    _difference(w, g, e, y)
    cross(w, x, 0, y, 0, two, 0)
    _difference(w, j, i, x)
    _difference(w, k, i, y)
    cross(w, x, 0, y, 0, three, 0)
    size_two, size_three = norm(w, two, 0, 3), norm(w, three, 0, 3)
    for q in range(3):
        w[two, q] /= size_two
        w[three, q] /= size_three
    size = max(1.0, norm(w, tu, 0, 6))
    cross(w, two, 0, three, 0, x, 0)
    out[pose, o], out[pose, o + 1], out[pose, o + 2] = value, value / norms, norm(w, n, 0, 3)
    out[pose, o + 3], out[pose, o + 4] = norm(w, tu, 0, 3), norm(w, x, 0, 3)
    out[pose, o + 5], out[pose, o + 6] = tuba, tuba / size
    out[pose, o + 7], out[pose, o + 8] = tudc, tudc / size


def meets(
    w: FloatArray, p1: int, s1: int, p2: int, s2: int, tol: float, th: FloatArray,
    dst: int, top: int,
) -> tuple[bool, float, float]:  # fmt: skip
    """Where two lines (points p, directions s: rows, columns 0-2) meet: their common
    point into row ``dst``, whether they do (not parallel to ``tol``, at most
    ``MEET_GAP`` apart), the distance between them over max(1, |p2 - p1|) and
    |s1 × s2| (``verdict.conditions.meets``). Scratch: 3 rows."""
    normal, d, x = top, top + 1, top + 2
    cross(w, s1, 0, s2, 0, normal, 0)
    size = norm(w, normal, 0, 3)
    _difference(w, p2, p1, d)
    safe = size if size > 0 else 1.0
    gap = abs(dot(w, d, 0, normal, 0, 3)) / safe / max(1.0, norm(w, d, 0, 3))
    cross(w, d, 0, s2, 0, x, 0)
    t = dot(w, x, 0, normal, 0, 3) / (safe * safe)
    for i in range(3):
        w[dst, i] = w[p1, i] + t * w[s1, i]
    return size > tol and gap <= th[MEET_GAP], gap, size


def meeting_pair(
    w: FloatArray, ends: int, normals: int, k: int, th: FloatArray, dst: int, top: int
) -> tuple[bool, bool]:
    """Two force lines (rows ``ends ..``: s1, m1, p1, s2, m2, p2, columns 0-2) made to
    intersect, the first moved by the couples of axes ``normals ..`` (k rows, columns
    0-2) where they do not meet: the common point into row ``dst``, whether one is
    found and whether each decision is clear (``verdict.conditions.meeting_pairs`` at
    ``DEFAULT_CASE_TOL``). Scratch: k + 16 rows."""
    tol, gap_tol = th[CASE_TOL], th[MEET_GAP]
    s1, m1, p1, s2, m2, p2 = ends, ends + 1, ends + 2, ends + 3, ends + 4, ends + 5
    system, target, alpha, moved, near, shifted = top, top + 2, top + 3, top + 4, top + 5, top + 6
    scratch = top + 7
    direct, gap, size = meets(w, p1, s1, p2, s2, tol, th, dst, scratch)
    clear = (gap <= gap_tol / 100 or gap >= gap_tol * 100) and size >= 10 * tol
    mismatch = dot(w, s1, 0, m2, 0, 3) + dot(w, s2, 0, m1, 0, 3)
    for j in range(k):
        w[system, j], w[system + 1, j] = (
            dot(w, normals + j, 0, s1, 0, 3),
            dot(w, normals + j, 0, s2, 0, 3),
        )
    w[target, 0], w[target, 1] = 0.0, -mismatch
    pinv_apply(w, system, 2, k, target, 1, alpha, scratch)
    solvable = True
    for e in range(2):
        solvable = solvable and abs(
            dot(w, system + e, 0, alpha, 0, k) - w[target, e]
        ) <= 1e-12 + 1e-5 * abs(w[target, e])
    for i in range(3):
        total = w[m1, i]
        for j in range(k):
            total += w[alpha, j] * w[normals + j, i]
        w[moved, i] = total
    cross(w, s1, 0, moved, 0, near, 0)  # the moved line's point nearest the origin
    _difference(w, p1, near, moved)
    along = dot(w, moved, 0, s1, 0, 3)
    for i in range(3):
        w[near, i] = w[near, i] + w[s1, i] * along
    ok, gap2, _ = meets(w, near, s1, p2, s2, tol, th, shifted, scratch)
    count = svd_values(w, system, 2, k, scratch, scratch + 1)
    conditioned = count > 0 and w[scratch, count - 1] >= th[CLEAR_RANK] * max(
        w[scratch, 0], 1e-300
    )
    if direct:
        return True, clear
    for i in range(3):
        w[dst, i] = w[shifted, i]
    return solvable and ok, clear and conditioned and solvable and gap2 <= gap_tol / 100


def class_two(
    w: FloatArray, b: int, e: int, forces: int, couples: int, out: FloatArray, pose: int,
    o: int, top: int,
) -> None:  # fmt: skip
    """Class II's conditions of the legs' meeting points b, e (rows), the forces' unit
    directions s11, s12, s21, s22 (rows ``forces ..``) and the couples' axes n1, n2
    (rows ``couples ..``), dimensionless, into ``out[pose, o : o + 4]``: Eq. (18)'s planes,
    over the normals' norms, the degenerate plane's product and over max(1, |e - b|)
    (``verdict.conditions.class_two_conditions``). Scratch: 6 rows."""
    h, m1, m2, m3, eb, x = top, top + 1, top + 2, top + 3, top + 4, top + 5
    cross(w, couples, 0, couples + 1, 0, h, 0)
    cross(w, forces, 0, forces + 1, 0, m1, 0)
    cross(w, forces + 2, 0, forces + 3, 0, m2, 0)
    _difference(w, e, b, eb)
    cross(w, eb, 0, h, 0, m3, 0)
    cross(w, m1, 0, m2, 0, x, 0)
    planes = dot(w, x, 0, m3, 0, 3)  # Eq. (18)
    sizes = norm(w, m1, 0, 3) * norm(w, m2, 0, 3) * norm(w, m3, 0, 3)
    degenerate = norm(w, h, 0, 3) * norm(w, m1, 0, 3) * norm(w, m2, 0, 3) * norm(w, m3, 0, 3)
    out[pose, o], out[pose, o + 1] = planes, planes / (sizes if sizes > 0 else 1.0)
    out[pose, o + 2], out[pose, o + 3] = degenerate, degenerate / max(1.0, norm(w, eb, 0, 3))
