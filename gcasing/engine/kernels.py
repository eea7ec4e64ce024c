"""Screw-algebra kernels of one pose, for the compiled verdict (issue #25 item 2).

Each function here is the one-pose form of a stacked numpy function of the verdict
(named in its docstring): the same formulas, the same thresholds, in the same order,
written with explicit loops on rows of one float workspace ``w`` (rows of six columns;
:mod:`gcasing.engine.small_linalg` states the convention) so that numba's nopython mode
compiles them as they are (:mod:`gcasing.engine.compiled`) into loops that allocate
nothing. A kernel reads and writes the rows it is given by index (``src``, ``dst``: a
first row; ``k``: a count) and may use every row from ``top`` on as scratch. This module
imports no compiler: run as plain Python it is a (slow) readable reference of the
compiled code, and ``import gcasing`` never pays for a compiler.

Thresholds arrive as data, the float array ``th`` built by
``gcasing.engine.coded._thresholds`` from the constants of :mod:`gcasing.wrenches`,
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
from gcasing.engine.small_linalg import (
    copy_rows,
    det,
    dot,
    householder,
    inverse_size,
    norm,
    pinv_apply,
    svd_values,
    svd_wide,
)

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


def scale_rows(w: FloatArray, a: int, k: int, scale: float) -> None:
    """Rows (k, 6) with moments over ``scale``, in place (``screws.scaled_rows``)."""
    for r in range(k):
        for i in range(3, 6):
            w[a + r, i] /= scale


def unit_rows(w: FloatArray, a: int, k: int, scale: float) -> None:
    """Rows scaled and normalised to unit norm, zero rows kept, in place
    (``screws.unit_rows``)."""
    scale_rows(w, a, k, scale)
    for r in range(k):
        size = norm(w, a + r, 0, 6)
        if size > 0:
            for i in range(6):
                w[a + r, i] /= size


def normalise_rows(w: FloatArray, a: int, k: int, scale: float) -> None:
    """Rows made dimensionless, forces and couples unit lines, in place
    (``verdict.lines.normalised``)."""
    scale_rows(w, a, k, scale)
    for r in range(k):
        s, m = norm(w, a + r, 0, 3), norm(w, a + r, 3, 3)
        size = s if s > 1e-12 * m else m
        if size > 0:
            for i in range(6):
                w[a + r, i] /= size


def reciprocal(w: FloatArray, wrenches: int, na: int, twists: int, nb: int, dst: int) -> None:
    """(na, 6) wrenches and (nb, 6) twists → (na, nb) reciprocal products into rows
    ``dst ..`` (``screws.reciprocal_products``; symmetric in its two sides)."""
    for a in range(na):
        for b in range(nb):
            w[dst + a, b] = dot(w, wrenches + a, 0, twists + b, 3, 3) + dot(
                w, wrenches + a, 3, twists + b, 0, 3
            )


def combine(w: FloatArray, x: int, k: int, basis: int, dst: int) -> None:
    """The combination Σ x_j basis_j of k basis rows into row ``dst`` (``screws.combine``)."""
    for i in range(6):
        total = 0.0
        for j in range(k):
            total += w[x, j] * w[basis + j, i]
        w[dst, i] = total


def relative(w: FloatArray, sigma: int, n: int, dst: int) -> None:
    """Singular values (row ``sigma``, n of them) over the largest into row ``dst``, 0 for a
    zero matrix (``screws.relative_singular_values``)."""
    top = w[sigma, 0] if n and w[sigma, 0] > 0 else 1.0
    for i in range(n):
        w[dst, i] = w[sigma, i] / top


def settled(w: FloatArray, rel: int, n: int, rank: int, th: FloatArray) -> bool:
    """Whether n relative singular values (row ``rel``) give ``rank`` clearly
    (``verdict.lines.settled``)."""
    ok = True
    if 0 < rank <= n:
        ok = ok and w[rel, rank - 1] >= th[CLEAR_RANK]
    if rank < n:
        ok = ok and w[rel, rank] <= th[ROUNDING]
    return ok


def count_above(w: FloatArray, sigma: int, n: int, cut: float) -> int:
    """How many of n singular values (row ``sigma``) exceed ``cut``."""
    found = 0
    for i in range(n):
        if w[sigma, i] > cut:
            found += 1
    return found


def contains(items: IntArray, first: int, count: int, value: int) -> bool:
    """Whether ``value`` is among ``items[first : first + count]`` (a loop, no view)."""
    for i in range(first, first + count):  # noqa: SIM110
        if items[i] == value:
            return True
    return False


def orthonormal(
    w: FloatArray, src: int, k: int, scale: float, tol: float, dst: int, rel: int, top: int
) -> int:
    """An orthonormal basis of the span of the rows (k, 6) ``src ..`` into min(k, 6) rows
    ``dst ..`` (moments times ``scale``), the relative singular values into row ``rel``,
    and the rank (``screws.orthonormal_rows``: one row its own unit row, two rows in
    closed form, more by the SVD). Scratch: 3k + 14 rows from ``top``."""
    if k == 0:
        return 0
    d = top
    copy_rows(w, src, d, k)
    unit_rows(w, d, k, scale)
    if k == 1:
        copy_rows(w, d, dst, 1)
        w[rel, 0] = 1.0
        rank = 1 if norm(w, d, 0, 6) > 0 else 0
    elif k == 2:
        sign = 1.0 if dot(w, d, 0, d + 1, 0, 6) >= 0 else -1.0
        for i in range(6):  # dst: plus, dst + 1: minus
            w[dst, i], w[dst + 1, i] = w[d, i] + sign * w[d + 1, i], w[d, i] - sign * w[d + 1, i]
        big = norm(w, dst, 0, 6)
        for i in range(6):
            w[dst, i] = w[dst, i] / (big if big > 0 else 1.0)
        for _ in range(2):
            along = dot(w, dst + 1, 0, dst, 0, 6)
            for i in range(6):
                w[dst + 1, i] = w[dst + 1, i] - along * w[dst, i]
        small = norm(w, dst + 1, 0, 6)
        for i in range(6):
            w[dst + 1, i] = w[dst + 1, i] / (small if small > 0 else 1.0)
        ratio = small / (big if big > 0 else 1.0)
        w[rel, 0] = 1.0 if big > 0 else 0.0
        w[rel, 1] = ratio
        rank = (2 if ratio > tol else 1) if big > 0 else 0
    else:
        sigma, vt = d + k, d + k + 1
        count = svd_wide(w, d, k, 6, sigma, vt, vt + 6)
        copy_rows(w, vt, dst, count)
        relative(w, sigma, count, rel)
        rank = count_above(w, sigma, count, tol * w[sigma, 0])
    for r in range(min(k, 6)):
        for i in range(3, 6):
            w[dst + r, i] *= scale
    return rank


def orthonormal_rank(
    w: FloatArray, src: int, k: int, scale: float, tol: float, rel: int, top: int
) -> int:
    """:func:`orthonormal`'s rank and relative singular values (row ``rel``) alone, the
    basis not built (the same closed forms; more rows by their singular values, which
    :func:`gcasing.engine.small_linalg.svd_values` finds without the vectors).
    Scratch: 3k + 14 rows from ``top``."""
    if k <= 2:
        return orthonormal(w, src, k, scale, tol, top, rel, top + 2)
    d, sigma = top, top + k
    copy_rows(w, src, d, k)
    unit_rows(w, d, k, scale)
    count = svd_values(w, d, k, 6, sigma, sigma + 1)
    relative(w, sigma, count, rel)
    return count_above(w, sigma, count, tol * w[sigma, 0])


def reciprocal_system(
    w: FloatArray,
    src: int,
    k: int,
    scale: float,
    tol: float,
    pool: IntArray,
    subset: int,
    m: int,
    dst: int,
    first: int,
    top: int,
) -> tuple[int, float, float]:
    """Six orthonormal rows whose rows ``rank:`` span the system reciprocal to the screws
    (k, 6) ``src ..``, into ``dst ..`` from row ``first`` on (the rows a caller wants;
    the others are not written); the rank, a lower bound of σ_rank/σ_1 and an upper
    bound of σ_rank+1/σ_1 (``screws.reciprocal_rows`` with the structure's subset, the
    ``m`` rows ``pool[subset:]``: the complete QR of those rows where it proves the
    rank, the SVD elsewhere). Scratch: 3k + 28 rows from ``top``."""
    if k == 0:
        for r in range(6):
            for i in range(6):
                w[dst + r, i] = 1.0 if r == i else 0.0
        return 0, 1.0, 0.0
    d, a = top, top + k
    q, v, t = a + 6, a + 12, a + 13
    copy_rows(w, src, d, k)
    unit_rows(w, d, k, scale)
    for r in range(k):  # swapped: (m, s)
        for i in range(3):
            w[d + r, i], w[d + r, 3 + i] = w[d + r, 3 + i], w[d + r, i]
    rank, floor, beyond, proved = 0, 0.0, 0.0, False
    if m > 0:
        for c in range(m):
            for i in range(6):
                w[a + i, c] = w[d + pool[subset + c], i]
        low = min(m, first)  # Qᵀ's rows past the rank, and those the caller wants
        householder(w, a, 6, m, q, v)
        inverse = inverse_size(w, a, m, t)
        smallest = 1.0 / inverse if math.isfinite(inverse) else 0.0
        gap = 0.0
        for row in range(k):
            if contains(pool, subset, m, row):  # only the rows left out
                continue
            for c in range(m, 6):
                along = 0.0
                for i in range(6):
                    along += w[d + row, i] * w[q + i, c]
                gap += along * along
        gap = math.sqrt(gap)
        proved = smallest > tol * math.sqrt(k) and gap <= 1e-12
        for r in range(low, 6):  # Qᵀ
            for i in range(6):
                w[dst + r, i] = w[q + i, r]
        rank, floor, beyond = m, smallest / math.sqrt(k), gap
    if not proved:
        copy_rows(w, d, t, k)
        sigma = t + k
        count = svd_wide(w, t, k, 6, sigma, dst, sigma + 1)
        relative(w, sigma, count, sigma)
        rank = count_above(w, sigma, count, tol * w[sigma, 0])
        floor = 1.0 if rank == 0 else w[sigma, rank - 1]
        beyond = w[sigma, rank] if rank < count else 0.0
    for r in range(first, 6):
        for i in range(3, 6):
            w[dst + r, i] *= scale
    return rank, floor, beyond


def least_norm(
    w: FloatArray, gt: int, m: int, k: int, target: int, nb: int, x: int, top: int
) -> bool:
    """Least-norm x_j (k,) into the rows ``x ..`` with ``gt x_j = target_j`` for nb
    targets (gt (m, k) rows ``gt ..``, the targets rows ``target ..``), and whether every
    one is exact to 1e-9 (``screws.least_norm``: one equation in closed form, more by
    the pseudo-inverse, one SVD for every target). Scratch: m + k + nb + 1 rows."""
    if k == 0:
        pass
    elif m == 1:
        gg = dot(w, gt, 0, gt, 0, k)
        for h in range(nb):
            for i in range(k):
                w[x + h, i] = w[gt, i] * (w[target + h, 0] / (gg if gg > 0 else 1.0))
                if gg == 0:
                    w[x + h, i] = 0.0
    else:
        pinv_apply(w, gt, m, k, target, nb, x, top)
    exact = True
    for h in range(nb):
        for e in range(m):
            if not abs(dot(w, gt + e, 0, x + h, 0, k) - w[target + h, e]) <= 1e-9:
                exact = False
    return exact


def null_space(w: FloatArray, gt: int, a: int, k: int, sigma: int, vt: int, top: int) -> int:
    """Singular values (row ``sigma``) and right singular vectors (k, k) (rows ``vt ..``)
    of gt (a, k) (rows ``gt ..``), rows past the rank spanning its null space
    (``screws.null_space_rows``; one row of two in closed form); returns the count of
    singular values, min(a, k). Scratch: 3a + k + 1 rows."""
    if a == 1 and k == 2:
        size = norm(w, gt, 0, 2)
        first, second = (w[gt, 0] / size, w[gt, 1] / size) if size > 0 else (1.0, 0.0)
        w[vt, 0], w[vt, 1] = first, second
        w[vt + 1, 0], w[vt + 1, 1] = -second, first
        w[sigma, 0] = size
        return 1
    for r in range(a):
        for j in range(k):
            w[top + r, j] = w[gt + r, j]
    return svd_wide(w, top, a, k, sigma, vt, top + a)


def pitch(w: FloatArray, a: int, scale: float, th: FloatArray) -> float:
    """The pitch of the screw in row ``a``, ``inf`` for a couple (``verdict.lines.pitches``)."""
    if norm(w, a, 0, 3) * scale <= th[PITCH_TOL] * norm(w, a, 3, 3):
        return math.inf
    ss = dot(w, a, 0, a, 0, 3)
    return dot(w, a, 0, a, 3, 3) / (ss if ss > 0 else 1.0)


def canonical(w: FloatArray, a: int, scale: float, frame: FloatArray) -> float:
    """+1 or -1: the sign making the screw in row ``a``'s dimensionless form point along
    ``frame[0]`` (``verdict.lines.canonical_signs``)."""
    total = 0.0
    for i in range(6):
        total += (w[a, i] / scale if i >= 3 else w[a, i]) * frame[0, i]
    return 1.0 if total >= 0 else -1.0


def orientation(w: FloatArray, a: int, k: int, frame: FloatArray, top: int) -> float:
    """+1 where det(rows · referenceᵀ) >= 0 for the rows (k, 6) ``a ..`` and the reference
    ``frame[1 : k + 1]``, else -1 (``verdict.lines.orientation_signs``). Scratch: 2k rows."""
    if k == 0:
        return 1.0
    for x in range(k):
        for y in range(k):
            total = 0.0
            for i in range(6):
                total += w[a + x, i] * frame[1 + y, i]
            w[top + x, y] = total
    return 1.0 if det(w, top, k, top + k) >= 0 else -1.0


def principal_rows(
    w: FloatArray,
    src: int,
    m: int,
    k: int,
    pool: IntArray,
    chosen: int,
    scale: float,
    th: FloatArray,
    dst: int,
    picked: IntArray,
    top: int,
) -> bool:
    """``k`` orthonormal rows into ``dst ..`` spanning the principal k-dimensional
    subspace of the rows (m, 6) ``src ..``, built from the structure's chosen rows
    (``pool[chosen : chosen + k]``; projected onto it, then QR with a positive
    diagonal), moments times ``scale``; and whether the choice is clear and the rank
    ``k`` settled (``verdict.jacobian.principal_rows`` with ``chosen``, and
    ``settled``). ``picked``: k ints of scratch; rows: 2m + 3k + 21 from ``top``."""
    d, u = top, top + m
    sigma, span = u + m, u + m + 1
    trial = span + 6
    copy_rows(w, src, d, m)
    normalise_rows(w, d, m, scale)
    copy_rows(w, d, u, m)
    count_s = svd_wide(w, u, m, 6, sigma, span, trial)
    relative(w, sigma, count_s, sigma)
    clear = settled(w, sigma, count_s, k, th)
    count = 0
    for i in range(m):
        if count == k:
            break
        for p in range(count + 1):
            row = d + picked[p] if p < count else d + i
            for c in range(k):
                w[trial + p, c] = dot(w, row, 0, span + c, 0, 6)
        n_s = svd_values(w, trial, count + 1, k, trial + k, trial + k + 1)
        top_s = w[trial + k, 0]
        ratio = w[trial + k, n_s - 1] / (top_s if top_s > 0 else 1.0)
        take = contains(pool, chosen, k, i)
        clear = clear and (ratio >= 1e-5 if take else ratio <= 1e-7)
        if take:
            picked[count] = i
            count += 1
    if count < k:  # fewer independent rows than k: the rest fill the basis
        clear = False
        for i in range(m):
            if count < k and not contains(picked, 0, count, i):
                picked[count] = i
                count += 1
    projected, q, v = trial, trial + 6, trial + 12  # columns: the picked rows projected
    for i in range(6):
        for p in range(k):
            w[projected + i, p] = 0.0
    for p in range(k):
        for c in range(k):
            along = dot(w, d + picked[p], 0, span + c, 0, 6)
            for i in range(6):
                w[projected + i, p] += along * w[span + c, i]
    householder(w, projected, 6, k, q, v)
    for p in range(k):
        sign = -1.0 if w[projected + p, p] < 0 else 1.0
        for i in range(6):
            w[dst + p, i] = sign * w[q + i, p] * (scale if i >= 3 else 1.0)
    return clear
