"""Screw-algebra kernels of one pose, for the compiled verdict (issue #25 item 2).

Each function here is the one-pose form of a stacked numpy function of the verdict
(named in its docstring): the same formulas, the same thresholds, in the same order,
written on small 2-D ``float64`` arrays with explicit loops so that numba's nopython
mode compiles them as they are (:mod:`gcasing.engine.compiled`). This module imports
no compiler: run as plain Python it is a (slow) readable reference of the compiled
code, and ``import gcasing`` never pays for a compiler.

Thresholds arrive as data, the float array ``th`` built by
``gcasing.engine.scan._thresholds`` from the constants of :mod:`gcasing.wrenches`,
:mod:`gcasing.engine.batch_verdict` and :mod:`gcasing.verdict.analysis` (one definition
of each); the indices are below.
``frame`` (7, 6): row 0 the canonical sign's direction (``verdict.lines._REFERENCE``), rows
1-6 the fixed generic frame (``verdict.lines._REFERENCE_FRAME``).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray

IntArray = npt.NDArray[np.int64]

# Indices into ``th``.
CLEAR_RANK = 0  # verdict.lines.CLEAR_RANK
ROUNDING = 1  # verdict.lines.ROUNDING
TIE = 2  # verdict.lines._TIE
LINE_MARGIN = 3  # verdict.lines._LINE_MARGIN
PITCH_TOL = 4  # wrenches._PITCH_TOL (DEFAULT_LINE_TOL)
GRAM_GUARD = 5  # verdict.jacobian.SIGMA_GRAM_GUARD
FALLBACK_SIGMA = 6  # batch_verdict._FALLBACK_SIGMA
FALLBACK_CONDITION = 7  # batch_verdict._FALLBACK_CONDITION
PARALLEL = 8  # batch_verdict._PARALLEL
ASPECT_TOL = 9  # verdict.analysis._ASPECT_TOL
CASE_TOL = 10  # classify.DEFAULT_CASE_TOL
MEET_GAP = 11  # verdict.conditions.MEET_GAP
THRESHOLDS = 12


def dot(a: FloatArray, b: FloatArray) -> float:
    """a · b of two vectors, summed in order."""
    total = 0.0
    for i in range(a.shape[0]):
        total += a[i] * b[i]
    return total


def norm(a: FloatArray) -> float:
    """|a|, as ``np.linalg.norm`` (the squares summed in order)."""
    return math.sqrt(dot(a, a))


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b (3,), as :func:`gcasing._arrays.cross`."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


def moved(screw: FloatArray, offset: FloatArray) -> FloatArray:
    """A screw with the origin moved by ``-offset``: m ↦ m + offset × s
    (``verdict.lines._moved_screws``)."""
    out = screw.copy()
    turn = cross(offset, screw[:3])
    for i in range(3):
        out[3 + i] += turn[i]
    return out


def scaled(rows: FloatArray, scale: float) -> FloatArray:
    """Rows (k, 6) with moments over ``scale`` (``screws.scaled_rows``)."""
    out = rows.copy()
    for r in range(rows.shape[0]):
        for i in range(3, 6):
            out[r, i] /= scale
    return out


def unit(rows: FloatArray, scale: float) -> FloatArray:
    """Rows scaled and normalised to unit norm, zero rows kept (``screws.unit_rows``)."""
    out = scaled(rows, scale)
    for r in range(rows.shape[0]):
        size = norm(out[r])
        if size > 0:
            for i in range(6):
                out[r, i] /= size
    return out


def normalised(rows: FloatArray, scale: float) -> FloatArray:
    """Rows made dimensionless, forces and couples unit lines (``verdict.lines.normalised``)."""
    out = scaled(rows, scale)
    for r in range(rows.shape[0]):
        s, m = norm(out[r, :3]), norm(out[r, 3:])
        size = s if s > 1e-12 * m else m
        if size > 0:
            for i in range(6):
                out[r, i] /= size
    return out


def reciprocal(wrenches: FloatArray, twists: FloatArray) -> FloatArray:
    """(a, 6) wrenches and (b, 6) twists → (a, b) reciprocal products
    (``screws.reciprocal_products``)."""
    out = np.zeros((wrenches.shape[0], twists.shape[0]))
    for a in range(wrenches.shape[0]):
        for b in range(twists.shape[0]):
            out[a, b] = dot(wrenches[a, :3], twists[b, 3:]) + dot(wrenches[a, 3:], twists[b, :3])
    return out


def relative(sigma: FloatArray) -> FloatArray:
    """Singular values over the largest, 0 for a zero matrix
    (``screws.relative_singular_values``)."""
    out = sigma.copy()
    top = sigma[0] if sigma.shape[0] and sigma[0] > 0 else 1.0
    for i in range(sigma.shape[0]):
        out[i] = sigma[i] / top
    return out


def settled(rel: FloatArray, rank: int, th: FloatArray) -> bool:
    """Whether relative singular values give ``rank`` clearly (``verdict.lines.settled``)."""
    ok = True
    if 0 < rank <= rel.shape[0]:
        ok = ok and rel[rank - 1] >= th[CLEAR_RANK]
    if rank < rel.shape[0]:
        ok = ok and rel[rank] <= th[ROUNDING]
    return ok


def count_above(sigma: FloatArray, cut: float) -> int:
    """How many singular values exceed ``cut``."""
    found = 0
    for i in range(sigma.shape[0]):
        if sigma[i] > cut:
            found += 1
    return found


def contains(items: IntArray, value: int) -> bool:
    """Whether ``value`` is among ``items`` (a loop: numba compiles no generator)."""
    for i in range(items.shape[0]):  # noqa: SIM110
        if items[i] == value:
            return True
    return False


def svd_values(a: FloatArray) -> FloatArray:
    """Singular values of a matrix, largest first (LAPACK's, as ``np.linalg.svd``)."""
    if a.shape[0] == 0 or a.shape[1] == 0:
        return np.zeros(0)
    return np.linalg.svd(np.ascontiguousarray(a), full_matrices=False)[1]


def svd_full(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Singular values and all right singular vectors (rows) of a matrix (m, n)."""
    _, sigma, vt = np.linalg.svd(np.ascontiguousarray(a), full_matrices=True)
    return sigma, vt


def pinv(a: FloatArray) -> FloatArray:
    """The pseudo-inverse (n, m) of a matrix (m, n), as ``np.linalg.pinv`` (SVD, singular
    values above 1e-15 of the largest inverted; a single row or column in closed form)."""
    m, n = a.shape
    out = np.zeros((n, m))
    if m == 0 or n == 0:
        return out
    if m == 1 or n == 1:
        # One row or column a: its SVD's pseudo-inverse in closed form, aᵀ / |a|².
        size = 0.0
        for r in range(m):
            for c in range(n):
                size += a[r, c] * a[r, c]
        if size > 0:
            for r in range(n):
                for c in range(m):
                    out[r, c] = a[c, r] / size
        return out
    u, sigma, vt = np.linalg.svd(np.ascontiguousarray(a), full_matrices=False)
    cut = 1e-15 * sigma[0]
    for j in range(sigma.shape[0]):
        if sigma[j] > cut:
            inverse = 1.0 / sigma[j]
            for r in range(n):
                for c in range(m):
                    out[r, c] += vt[j, r] * inverse * u[c, j]
    return out


def combine(coefficients: FloatArray, basis: FloatArray) -> FloatArray:
    """Combinations (c, 6) of basis rows (k, 6) (``screws.combine``)."""
    out = np.zeros((coefficients.shape[0], 6))
    for c in range(coefficients.shape[0]):
        for k in range(basis.shape[0]):
            for i in range(6):
                out[c, i] += coefficients[c, k] * basis[k, i]
    return out


def orthonormal(rows: FloatArray, scale: float, tol: float) -> tuple[FloatArray, int, FloatArray]:
    """An orthonormal basis of the rows' span, its rank and the relative singular values
    (``screws.orthonormal_rows``: one row its own unit row, two rows in closed form,
    more by the SVD)."""
    k = rows.shape[0]
    d = unit(rows, scale)
    if k == 0:
        return np.zeros((0, 6)), 0, np.zeros(0)
    if k == 1:
        basis = d
        rel = np.ones(1)
        rank = 1 if norm(d[0]) > 0 else 0
    elif k == 2:
        sign = 1.0 if dot(d[0], d[1]) >= 0 else -1.0
        plus = d[0] + sign * d[1]
        minus = d[0] - sign * d[1]
        big = norm(plus)
        first = plus / (big if big > 0 else 1.0)
        for _ in range(2):
            minus = minus - dot(minus, first) * first
        small = norm(minus)
        basis = np.empty((2, 6))
        basis[0] = first
        basis[1] = minus / (small if small > 0 else 1.0)
        ratio = small / (big if big > 0 else 1.0)
        rel = np.empty(2)
        rel[0] = 1.0 if big > 0 else 0.0
        rel[1] = ratio
        rank = (2 if ratio > tol else 1) if big > 0 else 0
    else:
        _, sigma, vt = np.linalg.svd(d, full_matrices=False)
        basis = vt.copy()
        rel = relative(sigma)
        rank = count_above(sigma, tol * sigma[0])
    for r in range(basis.shape[0]):
        for i in range(3, 6):
            basis[r, i] *= scale
    return basis, rank, rel


def householder(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The complete QR of a (n, m), m <= n, by Householder reflections (LAPACK's
    ``geqrf``/``orgqr`` convention, R's diagonal -sign(alpha) |x|): Q (n, n), R (n, m)."""
    n, m = a.shape
    r = a.copy()
    q = np.eye(n)
    for j in range(m):
        alpha = r[j, j]
        rest = 0.0
        for i in range(j + 1, n):
            rest += r[i, j] * r[i, j]
        if rest == 0.0:
            continue  # H = I (LAPACK's tau = 0)
        size = math.sqrt(alpha * alpha + rest)
        beta = -size if alpha >= 0 else size
        tau = (beta - alpha) / beta
        v = np.zeros(n)
        v[j] = 1.0
        for i in range(j + 1, n):
            v[i] = r[i, j] / (alpha - beta)
        for c in range(j, m):  # R <- H R
            s = 0.0
            for i in range(j, n):
                s += v[i] * r[i, c]
            s *= tau
            for i in range(j, n):
                r[i, c] -= s * v[i]
        for row in range(n):  # Q <- Q H
            s = 0.0
            for i in range(j, n):
                s += q[row, i] * v[i]
            s *= tau
            for i in range(j, n):
                q[row, i] -= s * v[i]
        for i in range(j + 1, n):
            r[i, j] = 0.0
    return q, r


def inverse_size(triangle: FloatArray) -> float:
    """|R⁻¹|_F of an upper triangle (k, k) by back substitution, inf or NaN where a
    diagonal entry is zero (``screws._inverse_size``)."""
    k = triangle.shape[0]
    x = np.zeros((k, k))
    for j in range(k):
        x[j, j] = 1.0 / triangle[j, j]
        for i in range(j - 1, -1, -1):
            partial = 0.0
            for m in range(i + 1, j + 1):
                partial += triangle[i, m] * x[m, j]
            x[i, j] = -partial / triangle[i, i]
    total = 0.0
    for i in range(k):
        for j in range(k):
            total += x[i, j] * x[i, j]
    return math.sqrt(total)


def reciprocal_system(
    screws: FloatArray, scale: float, tol: float, subset: IntArray
) -> tuple[FloatArray, int, float, float]:
    """Six orthonormal rows whose rows ``rank:`` span the system reciprocal to ``screws``
    (k, 6), the rank, a lower bound of σ_rank/σ_1 and an upper bound of σ_rank+1/σ_1
    (``screws.reciprocal_rows`` with the structure's ``subset``, an int array of rows:
    the complete QR of those rows where it proves the rank, the SVD elsewhere)."""
    k = screws.shape[0]
    basis = np.zeros((6, 6))
    if k == 0:
        return np.eye(6), 0, 1.0, 0.0
    d = unit(screws, scale)
    swapped = np.empty((k, 6))
    for r in range(k):
        for i in range(3):
            swapped[r, i] = d[r, 3 + i]
            swapped[r, 3 + i] = d[r, i]
    m = subset.shape[0]
    rank, floor, beyond, proved = 0, 0.0, 0.0, False
    if m > 0:
        chosen = np.empty((6, m))
        for c in range(m):
            for i in range(6):
                chosen[i, c] = swapped[int(subset[c]), i]
        q, upper = householder(chosen)
        inverse = inverse_size(upper[:m, :m])
        smallest = 1.0 / inverse if math.isfinite(inverse) else 0.0
        gap = 0.0
        for row in range(k):
            if contains(subset, row):  # only the rows left out
                continue
            for c in range(m, 6):
                along = 0.0
                for i in range(6):
                    along += swapped[row, i] * q[i, c]
                gap += along * along
        gap = math.sqrt(gap)
        proved = smallest > tol * math.sqrt(k) and gap <= 1e-12
        basis = q.T.copy()
        rank, floor, beyond = m, smallest / math.sqrt(k), gap
    if not proved:
        sigma, vt = svd_full(swapped)
        rel = relative(sigma)
        rank = count_above(sigma, tol * sigma[0])
        basis = vt.copy()
        padded = np.zeros(rel.shape[0] + 2)
        padded[0] = 1.0
        padded[1 : rel.shape[0] + 1] = rel
        floor, beyond = padded[rank], padded[rank + 1]
    for r in range(6):
        for i in range(3, 6):
            basis[r, i] *= scale
    return basis, rank, floor, beyond


def least_norm(gt: FloatArray, target: FloatArray) -> tuple[FloatArray, bool]:
    """Least-norm x with ``gt x = target`` (gt (m, k)) and whether it is exact to 1e-9
    (``screws.least_norm``: one equation in closed form, more by the pseudo-inverse)."""
    m, k = gt.shape
    if k == 0:
        x = np.zeros(0)
    elif m == 1:
        gg = dot(gt[0], gt[0])
        x = gt[0] * (target[0] / (gg if gg > 0 else 1.0))
        if gg == 0:
            x[:] = 0.0
    else:
        inverse = pinv(gt)
        x = np.zeros(k)
        for i in range(k):
            x[i] = dot(inverse[i], target)
    exact = True
    for e in range(m):
        if not abs(dot(gt[e], x) - target[e]) <= 1e-9:
            exact = False
    return x, exact


def null_space(gt: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Singular values and right singular vectors (k, k) of gt (a, k), rows past the rank
    spanning its null space (``screws.null_space_rows``; one row of two in closed form)."""
    if gt.shape[0] == 1 and gt.shape[1] == 2:
        size = norm(gt[0])
        first = np.empty(2)
        if size > 0:
            first[0], first[1] = gt[0, 0] / size, gt[0, 1] / size
        else:
            first[0], first[1] = 1.0, 0.0
        vt = np.empty((2, 2))
        vt[0] = first
        vt[1, 0], vt[1, 1] = -first[1], first[0]
        sigma = np.empty(1)
        sigma[0] = size
        return sigma, vt
    return svd_full(gt)


def pitch(w: FloatArray, scale: float, th: FloatArray) -> float:
    """The pitch of a screw, ``inf`` for a couple (``verdict.lines.pitches``)."""
    s, m = w[:3], w[3:]
    if norm(s) * scale <= th[PITCH_TOL] * norm(m):
        return math.inf
    ss = dot(s, s)
    return dot(s, m) / (ss if ss > 0 else 1.0)


def canonical(screw: FloatArray, scale: float, frame: FloatArray) -> float:
    """+1 or -1: the sign making the screw's dimensionless form point along
    ``frame[0]`` (``verdict.lines.canonical_signs``)."""
    total = 0.0
    for i in range(6):
        total += (screw[i] / scale if i >= 3 else screw[i]) * frame[0, i]
    return 1.0 if total >= 0 else -1.0


def det(a: FloatArray) -> float:
    """The determinant of a square matrix by LU with partial pivoting (LAPACK's
    ``getrf``, as ``np.linalg.det``; the first largest pivot), 1 for 0 × 0."""
    k = a.shape[0]
    lu = a.copy()
    value = 1.0
    for j in range(k):
        p = j
        for i in range(j + 1, k):
            if abs(lu[i, j]) > abs(lu[p, j]):
                p = i
        if p != j:
            value = -value
            for c in range(k):
                lu[j, c], lu[p, c] = lu[p, c], lu[j, c]
        pivot = float(lu[j, j])
        value *= pivot
        if pivot == 0.0:
            return 0.0 * value
        for i in range(j + 1, k):
            factor = lu[i, j] / pivot
            for c in range(j + 1, k):
                lu[i, c] -= factor * lu[j, c]
    return value


def orientation(rows: FloatArray, reference: FloatArray) -> float:
    """+1 where det(rows · referenceᵀ) >= 0, else -1 (``verdict.lines.orientation_signs``)."""
    k = rows.shape[0]
    if k == 0:
        return 1.0
    product = np.zeros((k, k))
    for a in range(k):
        for b in range(k):
            product[a, b] = dot(rows[a], reference[b])
    return 1.0 if det(product) >= 0 else -1.0


def principal_rows(
    rows: FloatArray, k: int, chosen: IntArray, scale: float, th: FloatArray
) -> tuple[FloatArray, bool]:
    """``k`` orthonormal rows spanning the principal k-dimensional subspace of the rows
    (m, 6), built from the structure's ``chosen`` rows (projected onto it, then QR with a
    positive diagonal), moments times ``scale``; and whether the choice is clear and the
    rank ``k`` settled (``verdict.jacobian.principal_rows`` with ``chosen``, and ``settled``)."""
    m = rows.shape[0]
    d = normalised(rows, scale)
    _, sigma, vt = np.linalg.svd(d, full_matrices=False)
    span = vt[:k].copy()
    clear = settled(relative(sigma), k, th)
    picked = np.zeros(k, dtype=np.int64)
    count = 0
    for i in range(m):
        if count == k:
            break
        trial = np.empty((count + 1, k))
        for p in range(count + 1):
            row = d[picked[p]] if p < count else d[i]
            for c in range(k):
                trial[p, c] = dot(row, span[c])
        s = svd_values(trial)
        ratio = s[s.shape[0] - 1] / (s[0] if s[0] > 0 else 1.0)
        take = contains(chosen, i)
        clear = clear and (ratio >= 1e-5 if take else ratio <= 1e-7)
        if take:
            picked[count] = i
            count += 1
    if count < k:  # fewer independent rows than k: the rest fill the basis
        clear = False
        for i in range(m):
            if count < k and not contains(picked[:count], i):
                picked[count] = i
                count += 1
    projected = np.zeros((6, k))  # columns: the chosen rows projected onto the span
    for p in range(k):
        for c in range(k):
            along = dot(d[picked[p]], span[c])
            for i in range(6):
                projected[i, p] += along * span[c, i]
    q, r = householder(projected)
    out = np.empty((k, 6))
    for p in range(k):
        sign = -1.0 if r[p, p] < 0 else 1.0
        for i in range(6):
            out[p, i] = sign * q[i, p] * (scale if i >= 3 else 1.0)
    return out, clear
