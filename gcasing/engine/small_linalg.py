"""Small dense linear algebra on workspace rows, for the compiled verdict (issue #25 item 2).

Every matrix here lives in rows of one float workspace ``w`` (rows of six columns,
:mod:`gcasing.engine.pose_kernel` hands it out): a matrix (m, n), n <= 6, is the rows
``a .. a + m - 1`` of ``w`` and their first n columns; a vector of at most six values is
one row. The functions take row indices and sizes, write their results into rows the
caller names, and allocate nothing (no array views, no temporaries: numba then compiles
them to plain loops, without reference counts or heap allocation). They replace LAPACK
on these tiny matrices:

- :func:`svd` — one-sided Jacobi (Hestenes) SVD: singular values largest first and the
  right singular vectors (as ``np.linalg.svd``'s ``vt`` rows, all n of them);
  :func:`svd_wide` the same for a matrix with fewer rows than columns, through its LQ
  factorisation (Jacobi on n columns of m < n entries turns n - m columns down to
  rounding, sweep after sweep: five to six times the work);
- :func:`svd_values` — the singular values alone (a wide matrix's by its transpose);
- :func:`pinv_apply` — ``np.linalg.pinv(A) @ b`` from that SVD (of Aᵀ where A is wide;
  singular values above 1e-15 of the largest inverted; one row or column in closed
  form);
- :func:`symmetric_eigenvalues` — eigenvalues of a symmetric matrix, ascending (as
  ``np.linalg.eigvalsh``): Householder tridiagonalisation, then implicit QL;
- :func:`householder` — the complete QR by Householder reflections (LAPACK's
  ``geqrf``/``orgqr`` convention); :func:`det` — LU with partial pivoting (``getrf``).

Plain Python runs the same algorithms (the readable reference); they agree with numpy's
LAPACK to rounding (singular values and eigenvalues to ~1e-15 of the largest; a
singular vector to its sign, a basis of a repeated singular value's space to a rotation:
``tests/test_small_linalg.py``). No compiler is imported here.
"""

from __future__ import annotations

import math

from gcasing._arrays import FloatArray

EPS = 2.220446049250313e-16  # numpy.finfo(float).eps
SWEEPS = 40  # Jacobi sweeps at most (a 6-column matrix converges in 5-8)
EASY = 3  # sweeps svd_wide grants Jacobi on a wide matrix before its LQ


def dot(w: FloatArray, a: int, ca: int, b: int, cb: int, n: int) -> float:
    """Σ w[a, ca + i] w[b, cb + i] over i < n, summed in order."""
    total = 0.0
    for i in range(n):
        total += w[a, ca + i] * w[b, cb + i]
    return total


def norm(w: FloatArray, a: int, ca: int, n: int) -> float:
    """|w[a, ca : ca + n]|, as ``np.linalg.norm`` (the squares summed in order)."""
    return math.sqrt(dot(w, a, ca, a, ca, n))


def cross(w: FloatArray, a: int, ca: int, b: int, cb: int, d: int, cd: int) -> None:
    """w[d, cd : cd + 3] = w[a, ca : ca + 3] × w[b, cb : cb + 3] (either may be d)."""
    x = w[a, ca + 1] * w[b, cb + 2] - w[a, ca + 2] * w[b, cb + 1]
    y = w[a, ca + 2] * w[b, cb] - w[a, ca] * w[b, cb + 2]
    z = w[a, ca] * w[b, cb + 1] - w[a, ca + 1] * w[b, cb]
    w[d, cd], w[d, cd + 1], w[d, cd + 2] = x, y, z


def copy_rows(w: FloatArray, src: int, dst: int, k: int) -> None:
    """Rows ``src .. src + k - 1`` of ``w`` copied to ``dst ..`` (disjoint or dst <= src)."""
    for r in range(k):
        for i in range(6):
            w[dst + r, i] = w[src + r, i]


def zero_rows(w: FloatArray, dst: int, k: int) -> None:
    """Rows ``dst .. dst + k - 1`` of ``w`` set to zero."""
    for r in range(k):
        for i in range(6):
            w[dst + r, i] = 0.0


def _rotate_columns(w: FloatArray, a: int, m: int, p: int, q: int, c: float, s: float) -> None:
    """Columns p, q of the rows a .. a + m - 1 turned by the rotation (c, s)."""
    for i in range(m):
        x, y = w[a + i, p], w[a + i, q]
        w[a + i, p] = c * x - s * y
        w[a + i, q] = s * x + c * y


def _rotate_rows(w: FloatArray, v: int, n: int, p: int, q: int, c: float, s: float) -> None:
    """Rows v + p, v + q (first n columns) turned by the rotation (c, s)."""
    for j in range(n):
        x, y = w[v + p, j], w[v + q, j]
        w[v + p, j] = c * x - s * y
        w[v + q, j] = s * x + c * y


def _tangent(difference: float, off: float) -> float:
    """tan of the Jacobi rotation zeroing ``off`` between two diagonal entries (or
    column norms²) ``difference`` apart: the smaller root of t² + 2ζt - 1 = 0,
    ζ = difference / (2 off) (Golub and Van Loan, Alg. 8.5.1); t ≈ 1 / (2ζ) where ζ
    would overflow."""
    if abs(difference) > 1e150 * abs(off):
        return off / difference
    zeta = difference / (2.0 * off)
    return (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))


def _pair(turn: int, k: int, slots: int) -> tuple[int, int]:
    """Pair ``k`` of round ``turn`` of a round-robin on ``slots`` (even) columns, p < q:
    slot 0 stays, the others turn (each pair once in slots - 1 rounds, the pairs of a
    round disjoint)."""
    if k == 0:
        return 0, 1 + turn
    p, q = turn + k, turn - k
    if p >= slots - 1:
        p -= slots - 1
    if q < 0:
        q += slots - 1
    return (p + 1, q + 1) if p < q else (q + 1, p + 1)


def svd(w: FloatArray, a: int, m: int, n: int, sigma: int, vt: int) -> int:
    """The SVD of the matrix A (m, n), n <= 6, in rows ``a ..`` of ``w``, by one-sided
    Jacobi (Hestenes) rotations of its columns, in place: on return those rows are
    A V (column j is σ_j u_j), row ``sigma`` holds σ_0 >= σ_1 >= ... (n values, the first
    min(m, n) of them ``np.linalg.svd``'s), and rows ``vt .. vt + n - 1`` the right
    singular vectors (as ``np.linalg.svd``'s ``vt``, all n rows: those past the rank span
    A's null space). Returns min(m, n), the count ``np.linalg.svd`` gives. A column
    below EPS |A|_F is left as it is (rounding: its singular value is that small, LAPACK's
    too, and its vector is in the null space to that accuracy); every other pair of
    columns is turned until orthogonal to EPS, sweep by sweep, each sweep's pairs in
    rounds of disjoint ones (their rotations independent: they overlap in the
    processor; a cyclic order by rows chains every rotation on the one before).
    ``vt < 0``: the values and A V alone (the rotations not accumulated)."""
    _jacobi(w, a, m, n, sigma, vt, SWEEPS)
    return min(m, n)


def _jacobi(w: FloatArray, a: int, m: int, n: int, sigma: int, vt: int, sweeps: int) -> bool:
    """:func:`svd`'s rotations, at most ``sweeps`` sweeps; whether the last one turned
    nothing (converged)."""
    size = 0.0  # |A|²_F: a column below EPS |A|_F is rounding, zero to the rotations
    for r in range(n):
        for j in range(n if vt >= 0 else 0):
            w[vt + r, j] = 1.0 if r == j else 0.0
        for i in range(m):
            size += w[a + i, r] * w[a + i, r]
    negligible = EPS * EPS * size
    slots = n + n % 2  # the pairs of a sweep in round-robin order (the circle method)
    turned = True
    for _ in range(sweeps):
        turned = False
        for turn in range(slots - 1):  # rounds of disjoint pairs: independent rotations
            for k in range(slots // 2):
                p, q = _pair(turn, k, slots)
                if q >= n:
                    continue  # the odd column's rest
                alpha, beta, gamma = 0.0, 0.0, 0.0
                for i in range(m):
                    x, y = w[a + i, p], w[a + i, q]
                    alpha += x * x
                    beta += y * y
                    gamma += x * y
                if gamma == 0.0 or abs(gamma) <= EPS * math.sqrt(alpha * beta):
                    continue
                if min(alpha, beta) <= negligible:
                    continue
                turned = True
                t = _tangent(beta - alpha, gamma)
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                _rotate_columns(w, a, m, p, q, c, s)
                if vt >= 0:
                    _rotate_rows(w, vt, n, p, q, c, s)
        if not turned:
            break
    for j in range(n):
        total = 0.0
        for i in range(m):
            total += w[a + i, j] * w[a + i, j]
        w[sigma, j] = math.sqrt(total)
    for j in range(n):  # largest first (selection: at most six values)
        best = j
        for x in range(j + 1, n):
            if w[sigma, x] > w[sigma, best]:
                best = x
        if best != j:
            w[sigma, j], w[sigma, best] = w[sigma, best], w[sigma, j]
            for i in range(m):
                w[a + i, j], w[a + i, best] = w[a + i, best], w[a + i, j]
            for i in range(n if vt >= 0 else 0):
                w[vt + j, i], w[vt + best, i] = w[vt + best, i], w[vt + j, i]
    return not turned


def svd_values(w: FloatArray, a: int, m: int, n: int, sigma: int, top: int) -> int:
    """The singular values of the matrix (m, n) in rows ``a ..`` (left as they are) into
    row ``sigma``, largest first, as ``np.linalg.svd(..., compute_uv=False)``: returns
    their count min(m, n). A row or a column in closed form (its norm), a wide matrix's
    (m < n, more than m columns to turn: :func:`turning`) as its transpose's (the same
    values; Jacobi then turns m columns, not n),
    the rotations not accumulated (:func:`svd` without ``vt``); rows from ``top``
    scratch (m + n + 1 rows)."""
    if m == 0 or n == 0:
        return 0
    if n == 1:
        w[sigma, 0] = norm_column(w, a, m, 0)
        return 1
    if m == 1:
        w[sigma, 0] = norm(w, a, 0, n)
        return 1
    if m < n and turning(w, a, m, n) > m:
        for r in range(n):
            for j in range(m):
                w[top + r, j] = w[a + j, r]
        count = svd(w, top, n, m, top + m + n, -1)
    else:
        for r in range(m):
            for j in range(n):
                w[top + r, j] = w[a + r, j]
        count = svd(w, top, m, n, top + m + n, -1)
    for j in range(count):
        w[sigma, j] = w[top + m + n, j]
    return count


def turning(w: FloatArray, a: int, m: int, n: int) -> int:
    """How many columns of the matrix (m, n) in rows ``a ..`` :func:`svd` turns: those
    above its negligible size, EPS |A|_F (|A|²_F summed as it sums it). A wide matrix
    with at most m of them is as cheap to it as a square one (a planar screw system's
    zero columns): its transpose or its LQ would only add work."""
    size = 0.0
    for j in range(n):
        for i in range(m):
            size += w[a + i, j] * w[a + i, j]
    found = 0
    for j in range(n):
        column = 0.0
        for i in range(m):
            column += w[a + i, j] * w[a + i, j]
        found += 1 if column > EPS * EPS * size else 0
    return found


def svd_wide(w: FloatArray, a: int, m: int, n: int, sigma: int, vt: int, top: int) -> int:
    """:func:`svd` of the matrix A (m, n), n <= 6, in rows ``a ..``, with the same
    results (A V in place, σ into row ``sigma``, Vᵀ into rows ``vt ..``, the count
    min(m, n) returned), a wide one (m < n) through its LQ factorisation: Aᵀ = Q R
    (:func:`householder`), so A = R₁ᵀ Q₁ᵀ with R₁ (m, m) and Q = [Q₁ Q₂]; then
    :func:`svd` of B = R₁ᵀ (m, m): B V_B = U Σ. A's right singular vectors are
    Q₁ V_B (rows ``vt .. vt + m - 1``) and Q₂ (its null space: rows past m, σ 0
    there); A V = [B V_B, 0] (A Q₂ = 0). Where :func:`svd` turns at most m columns
    (:func:`turning`), :func:`svd` itself; else :func:`svd` where it converges in
    ``EASY`` sweeps (rows nearly orthogonal already: the LQ costs more than that), the
    LQ where not. Rows from ``top`` scratch (2m + n + 1)."""
    if m >= n or turning(w, a, m, n) <= m:
        return svd(w, a, m, n, sigma, vt)
    t, v, kept = top, top + n, top + m + n + 1
    copy_rows(w, a, kept, m)
    if _jacobi(w, a, m, n, sigma, vt, EASY):
        return m
    copy_rows(w, kept, a, m)
    for r in range(n):  # Aᵀ (n, m)
        for j in range(m):
            w[t + r, j] = w[a + j, r]
    householder(w, t, n, m, vt, v)  # R (n, m) into rows t .., Q (n, n) into rows vt ..
    for i in range(m):  # B = R₁ᵀ, lower triangular; A V's columns past m are zero
        for j in range(n):
            w[a + i, j] = w[t + j, i] if j <= i else 0.0
    svd(w, a, m, m, sigma, t)  # V_Bᵀ (m, m) into rows t ..
    out = t + m
    for j in range(m):  # row j of Vᵀ: Σ_i V_Bᵀ[j, i] Q[:, i]
        for c in range(n):
            total = 0.0
            for i in range(m):
                total += w[t + j, i] * w[vt + c, i]
            w[out + j, c] = total
    for j in range(m, n):  # Q₂ᵀ
        for c in range(n):
            w[out + j, c] = w[vt + c, j]
    for j in range(n):
        for c in range(n):
            w[vt + j, c] = w[out + j, c]
    for j in range(m, n):
        w[sigma, j] = 0.0
    return m


def norm_column(w: FloatArray, a: int, m: int, j: int) -> float:
    """|column j| of the rows a .. a + m - 1 (squares summed in order)."""
    total = 0.0
    for i in range(m):
        total += w[a + i, j] * w[a + i, j]
    return math.sqrt(total)


def pinv_apply(w: FloatArray, a: int, m: int, n: int, b: int, nb: int, x: int, top: int) -> None:
    """x_j = pinv(A) b_j for nb right-hand sides: A (m, n) in rows ``a ..`` (m <= 6 and
    n <= 6), b_j (m,) the rows ``b ..``, x_j (n,) into the rows ``x ..``
    (``np.linalg.pinv(A) @ B`` with B's columns the rows b_j: singular values above 1e-15
    of the largest inverted; a single row or column aᵀ / |a|² in closed form). A wide A
    (m < n, more than m columns to turn: :func:`turning`) by the SVD of its transpose
    (:func:`svd` on m columns: Aᵀ Z = W Σ, so pinv(A) = W Σ⁻¹ Zᵀ). Rows from ``top``
    scratch (m + n + 1 + nb)."""
    out = top + m + n + 1
    for r in range(nb):
        for j in range(n):
            w[out + r, j] = 0.0
    if m == 1 or n == 1:
        size = 0.0
        for r in range(m):
            for c in range(n):
                size += w[a + r, c] * w[a + r, c]
        if size > 0:
            for h in range(nb):
                for r in range(n):
                    total = 0.0
                    for c in range(m):
                        total += w[a + c, r] / size * w[b + h, c]
                    w[out + h, r] = total
    elif 0 < m < n and turning(w, a, m, n) > m:
        u, z, sigma = top, top + n, top + m + n
        for r in range(n):
            for c in range(m):
                w[u + r, c] = w[a + c, r]
        svd(w, u, n, m, sigma, z)
        cut = 1e-15 * w[sigma, 0]
        for j in range(m):
            s = w[sigma, j]
            if s > cut:
                for h in range(nb):
                    along = 0.0  # z_j · b; column j of Aᵀ Z is σ_j w_j
                    for c in range(m):
                        along += w[z + j, c] * w[b + h, c]
                    for r in range(n):
                        w[out + h, r] += w[u + r, j] / s * along / s
    elif m > 0 and n > 0:
        u, vt, sigma = top, top + m, top + m + n
        for r in range(m):
            for c in range(n):
                w[u + r, c] = w[a + r, c]
        svd(w, u, m, n, sigma, vt)
        cut = 1e-15 * w[sigma, 0]
        for j in range(min(m, n)):
            s = w[sigma, j]
            if s > cut:
                for h in range(nb):
                    along = 0.0  # u_j · b, with column j of A V = σ_j u_j
                    for c in range(m):
                        along += w[u + c, j] / s * w[b + h, c]
                    for r in range(n):
                        w[out + h, r] += w[vt + j, r] * along / s
    for h in range(nb):
        for j in range(n):
            w[x + h, j] = w[out + h, j]


def symmetric_eigenvalues(w: FloatArray, a: int, n: int, values: int, top: int) -> None:
    """The eigenvalues of the symmetric matrix (n, n), n <= 6, entries below 1e150
    in size, in rows ``a ..`` (destroyed) into row ``values``, ascending
    (``np.linalg.eigvalsh``, whose LAPACK ``syevd`` takes the same two steps):
    Householder reduction to a tridiagonal matrix, then implicit QL iterations with
    Wilkinson shifts on it (``tql1``; Press et al., *Numerical Recipes*, ``tqli``,
    eigenvalues only). Rows ``top``, ``top + 1`` scratch."""
    d, e = values, top
    _tridiagonal(w, a, n, top + 1)
    for i in range(n):
        w[d, i] = w[a + i, i]
        w[e, i] = w[a + i + 1, i] if i + 1 < n else 0.0
    for first in range(n):
        for _ in range(60):
            m = first
            while m < n - 1:
                if abs(w[e, m]) <= EPS * (abs(w[d, m]) + abs(w[d, m + 1])):
                    break
                m += 1
            if m == first:
                break
            _ql_step(w, d, e, first, m)
    for j in range(n):  # ascending (selection)
        low = j
        for x in range(j + 1, n):
            if w[d, x] < w[d, low]:
                low = x
        w[d, j], w[d, low] = w[d, low], w[d, j]


def _tridiagonal(w: FloatArray, a: int, n: int, v: int) -> None:
    """The symmetric matrix (n, n) in rows ``a ..`` reduced in place to a tridiagonal one
    with the same eigenvalues, A <- H A H by Householder reflections (LAPACK's
    ``sytrd``, lower; only the diagonal and the subdiagonal are meaningful after);
    rows ``v``, ``v + 1`` scratch."""
    p = v + 1
    for k in range(n - 2):
        size = 0.0
        for i in range(k + 1, n):
            size += w[a + i, k] * w[a + i, k]
        if size == 0.0:
            continue
        x0 = w[a + k + 1, k]
        alpha = -math.sqrt(size) if x0 >= 0 else math.sqrt(size)
        for i in range(k + 1, n):
            w[v, i] = w[a + i, k]
        w[v, k + 1] = x0 - alpha
        vv = size - x0 * x0 + w[v, k + 1] * w[v, k + 1]  # |v|²
        for i in range(k + 1, n):  # p = A v · 2 / |v|²
            total = 0.0
            for j in range(k + 1, n):
                total += w[a + i, j] * w[v, j]
            w[p, i] = total * 2.0 / vv
        along = 0.0
        for i in range(k + 1, n):
            along += w[v, i] * w[p, i]
        along /= vv
        for i in range(k + 1, n):  # q = p - (vᵀp / |v|²) v; A <- A - v qᵀ - q vᵀ
            w[p, i] -= along * w[v, i]
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                w[a + i, j] -= w[v, i] * w[p, j] + w[p, i] * w[v, j]
        w[a + k + 1, k] = alpha
        w[a + k, k + 1] = alpha


def _ql_step(w: FloatArray, d: int, e: int, first: int, m: int) -> None:
    """One implicit QL step with a Wilkinson shift on the unreduced tridiagonal block
    ``first .. m`` (diagonal row ``d``, subdiagonal row ``e``), in place."""
    g = (w[d, first + 1] - w[d, first]) / (2.0 * w[e, first])
    r = math.sqrt(g * g + 1.0) if abs(g) < 1e150 else abs(g)
    g = w[d, m] - w[d, first] + w[e, first] / (g + (r if g >= 0 else -r))
    s, c, p = 1.0, 1.0, 0.0
    i = m - 1
    while i >= first:
        f, b = s * w[e, i], c * w[e, i]
        r = math.sqrt(f * f + g * g)  # entries below 1e150: no overflow
        w[e, i + 1] = r
        if r == 0.0:  # underflow: the block splits here
            w[d, i + 1] -= p
            w[e, m] = 0.0
            return
        s, c = f / r, g / r
        g = w[d, i + 1] - p
        r = (w[d, i] - g) * s + 2.0 * c * b
        p = s * r
        w[d, i + 1] = g + p
        g = c * r - b
        i -= 1
    w[d, first] -= p
    w[e, first] = g
    w[e, m] = 0.0


def householder(w: FloatArray, r: int, n: int, m: int, q: int, v: int) -> None:
    """The complete QR of A (n, m), m <= n <= 6, in rows ``r ..`` by Householder
    reflections (LAPACK's ``geqrf``/``orgqr`` convention, R's diagonal -sign(alpha) |x|):
    R (n, m) in place, Q (n, n) into rows ``q ..``; row ``v`` scratch."""
    for i in range(n):
        for j in range(n):
            w[q + i, j] = 1.0 if i == j else 0.0
    for j in range(m):
        alpha = w[r + j, j]
        rest = 0.0
        for i in range(j + 1, n):
            rest += w[r + i, j] * w[r + i, j]
        if rest == 0.0:
            continue  # H = I (LAPACK's tau = 0)
        size = math.sqrt(alpha * alpha + rest)
        beta = -size if alpha >= 0 else size
        tau = (beta - alpha) / beta
        w[v, j] = 1.0
        for i in range(j + 1, n):
            w[v, i] = w[r + i, j] / (alpha - beta)
        for c in range(j, m):  # R <- H R
            s = 0.0
            for i in range(j, n):
                s += w[v, i] * w[r + i, c]
            s *= tau
            for i in range(j, n):
                w[r + i, c] -= s * w[v, i]
        for row in range(n):  # Q <- Q H
            s = 0.0
            for i in range(j, n):
                s += w[q + row, i] * w[v, i]
            s *= tau
            for i in range(j, n):
                w[q + row, i] -= s * w[v, i]
        for i in range(j + 1, n):
            w[r + i, j] = 0.0


def det(w: FloatArray, a: int, k: int, top: int) -> float:
    """The determinant of the square matrix (k, k), k <= 6, in rows ``a ..`` (left as it
    is; rows ``top ..`` scratch) by LU with partial pivoting (LAPACK's ``getrf``, as
    ``np.linalg.det``; the first largest pivot), 1 for 0 × 0."""
    for r in range(k):
        for c in range(k):
            w[top + r, c] = w[a + r, c]
    value = 1.0
    for j in range(k):
        p = j
        for i in range(j + 1, k):
            if abs(w[top + i, j]) > abs(w[top + p, j]):
                p = i
        if p != j:
            value = -value
            for c in range(k):
                w[top + j, c], w[top + p, c] = w[top + p, c], w[top + j, c]
        pivot = float(w[top + j, j])
        value *= pivot
        if pivot == 0.0:
            return 0.0 * value
        for i in range(j + 1, k):
            factor = w[top + i, j] / pivot
            for c in range(j + 1, k):
                w[top + i, c] -= factor * w[top + j, c]
    return value


def inverse_size(w: FloatArray, a: int, k: int, top: int) -> float:
    """|R⁻¹|_F of the upper triangle (k, k) in rows ``a ..`` by back substitution, inf
    or NaN where a diagonal entry is zero (``screws._inverse_size``); rows ``top ..``
    scratch."""
    for j in range(k):
        w[top + j, j] = 1.0 / w[a + j, j]
        for i in range(j - 1, -1, -1):
            partial = 0.0
            for m in range(i + 1, j + 1):
                partial += w[a + i, m] * w[top + m, j]
            w[top + i, j] = -partial / w[a + i, i]
    total = 0.0
    for i in range(k):
        for j in range(i, k):
            total += w[top + i, j] * w[top + i, j]
    return math.sqrt(total)
