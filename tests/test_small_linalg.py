"""The compiled verdict's hand-written linear algebra (gcasing.engine.small_linalg) against
numpy.linalg (LAPACK): singular values, right singular vectors (their span and null
space: a basis of a repeated value's space is any), pseudo-inverse solves, symmetric
eigenvalues, the Householder QR (LAPACK's convention: the same Q and R), LU det and
|R⁻¹|_F, on random, rank-deficient, badly scaled and tiny matrices."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcasing.engine import small_linalg as la

ROWS = 40  # workspace rows: the matrix, then what the functions write and scratch


def _matrices(seed: int) -> list[Any]:
    """Matrices (m, n), n <= 6, of every shape a kernel hands over: random, with equal
    or proportional columns, a zero column or row, rows scaled over 1e8, rank one."""
    rng = np.random.default_rng(seed)
    out = []
    for m in range(1, 10):
        for n in range(1, 7):
            a = rng.normal(size=(m, n))
            out.append(a)
            if n >= 2:
                b = a.copy()
                b[:, -1] = 2.5 * b[:, 0]
                out.append(b)
                c = a.copy()
                c[:, 1] = 0.0
                out.append(c)
            out.append(np.outer(rng.normal(size=m), rng.normal(size=n)))
            d = a * np.logspace(0, -8, m)[:, None]
            out.append(d)
    return out


def _put(a: Any) -> Any:
    w = np.full((ROWS, 6), np.nan)
    w[: a.shape[0], : a.shape[1]] = a
    return w


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_svd_is_lapacks(seed: int) -> None:
    for a in _matrices(seed):
        m, n = a.shape
        w = _put(a)
        count = la.svd(w, 0, m, n, 12, 13)
        assert_svd_is_lapacks(a, w, count)


def assert_svd_is_lapacks(a: Any, w: Any, count: int) -> None:
    """The SVD of ``a`` (m, n) left in the workspace ``w`` (A V in rows 0.., σ in row 12,
    Vᵀ in rows 13..) is LAPACK's: values to rounding of the largest, vectors orthonormal
    spanning its null space and, across a clear gap, its span."""
    m, n = a.shape
    sigma, vt = w[12, :n], w[13 : 13 + n, :n]
    reference = np.linalg.svd(a, compute_uv=False)
    assert count == min(m, n) == len(reference)
    top = max(reference[0], 1e-300)
    # Values: LAPACK's to rounding of the largest, largest first, the rest rounding.
    assert np.all(np.abs(sigma[:count] - reference) <= 1e-14 * top), (a, sigma, reference)
    assert np.all(np.diff(sigma) <= 0) and np.all(sigma[count:] <= 1e-14 * top)
    # Vectors: orthonormal, A V = the rotated columns, σ_j = |A v_j|.
    assert np.allclose(vt @ vt.T, np.eye(n), rtol=0, atol=1e-14)
    assert np.allclose(a @ vt.T, w[:m, :n], rtol=0, atol=1e-14 * top)
    assert np.allclose(np.linalg.norm(a @ vt.T, axis=0), sigma, rtol=0, atol=1e-14 * top)
    # Rows past min(m, n) span the null space; the first rank ones, LAPACK's span.
    assert np.all(np.linalg.norm(a @ vt[count:].T, axis=0) <= 1e-14 * top)
    rank = int(np.count_nonzero(reference > 1e-6 * top))
    gap = reference[rank] / reference[rank - 1] if 0 < rank < count else 0.0
    if rank and gap < 1e-3:  # a clear gap: the span is defined to rounding
        v = np.linalg.svd(a)[2]
        ours, theirs = vt[:rank].T @ vt[:rank], v[:rank].T @ v[:rank]
        assert np.allclose(ours, theirs, rtol=0, atol=1e-8)


def test_svd_values_leave_the_matrix() -> None:
    for a in _matrices(3):
        m, n = a.shape
        w = _put(a)
        count = la.svd_values(w, 0, m, n, 12, 13)
        assert np.array_equal(w[:m, :n], a)
        reference = np.linalg.svd(a, compute_uv=False)
        assert np.allclose(w[12, :count], reference, rtol=0, atol=1e-14 * reference[0])


@pytest.mark.parametrize("seed", [0, 1])
def test_pinv_apply_is_numpys_pinv(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for a in _matrices(seed):
        m, n = a.shape
        if m > 6:
            continue
        b = rng.normal(size=(3, m))
        w = _put(a)
        w[10:13, :m] = b
        la.pinv_apply(w, 0, m, n, 10, 3, 14, 20)
        reference = (np.linalg.pinv(a) @ b.T).T
        # Where numpy's pinv is defined to rounding: a well-conditioned numerical rank.
        s = np.linalg.svd(a, compute_uv=False)
        kept = s[s > 1e-15 * s[0]]
        if kept[-1] < 1e-6 * s[0] or (0 < len(kept) < len(s) and s[len(kept)] > 1e-17 * s[0]):
            continue
        size = max(1.0, float(np.abs(reference).max()))
        assert np.allclose(w[14:17, :n], reference, rtol=0, atol=1e-12 * size), a


def test_pinv_apply_of_zero_is_zero() -> None:
    for m, n in ((1, 3), (3, 1), (2, 2), (3, 4)):
        w = _put(np.zeros((m, n)))
        w[10, :m] = 1.0
        la.pinv_apply(w, 0, m, n, 10, 1, 14, 20)
        assert np.array_equal(w[14, :n], np.zeros(n))


def _symmetric(seed: int) -> list[Any]:
    rng = np.random.default_rng(seed)
    out = []
    for n in range(1, 7):
        s = rng.normal(size=(n, n))
        out += [s @ s.T, s + s.T, np.diag(rng.normal(size=n)), np.eye(n), np.zeros((n, n))]
        t = s.copy()
        t[:, : max(1, n // 2)] *= 1e-7
        out.append(t @ t.T)  # a Gram matrix with tiny eigenvalues
        r = s[: max(1, n - 2)]
        out.append(r.T @ r)  # rank-deficient
    return out


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_symmetric_eigenvalues_are_eigvalsh(seed: int) -> None:
    for a in _symmetric(seed):
        n = a.shape[0]
        w = _put(a)
        la.symmetric_eigenvalues(w, 0, n, 12, 13)
        reference = np.linalg.eigvalsh(a)
        size = max(float(np.abs(reference).max()), 1e-300)
        assert np.all(np.diff(w[12, :n]) >= 0)
        assert np.all(np.abs(w[12, :n] - reference) <= 4e-15 * size), (a, w[12, :n], reference)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.integers(-3, 3), min_size=36, max_size=36),
    st.integers(1, 6),
)
def test_eigenvalues_of_small_integer_gram_matrices(entries: list[int], n: int) -> None:
    """Gram matrices of small integer rows: exact ties, zeros and rank deficiency."""
    s = np.array(entries, dtype=float).reshape(6, 6)[:n]
    gram = s @ s.T
    w = _put(gram)
    la.symmetric_eigenvalues(w, 0, n, 12, 13)
    reference = np.linalg.eigvalsh(gram)
    size = max(float(np.abs(reference).max()), 1.0)
    assert np.all(np.abs(w[12, :n] - reference) <= 4e-15 * size)


def test_householder_is_lapacks_qr() -> None:
    rng = np.random.default_rng(5)
    for m in range(1, 7):
        for a in (rng.normal(size=(6, m)), np.vstack([np.zeros((1, m)), rng.normal(size=(5, m))])):
            w = _put(a)
            la.householder(w, 0, 6, m, 10, 16)
            q, r = np.linalg.qr(a, mode="complete")
            assert np.allclose(w[10:16, :6], q, rtol=0, atol=1e-14)
            assert np.allclose(np.triu(w[:6, :m]), r, rtol=0, atol=1e-14)
            assert np.array_equal(np.tril(w[:6, :m], -1), np.zeros((6, m)))


def test_det_and_inverse_size() -> None:
    rng = np.random.default_rng(6)
    for k in range(0, 7):
        a = rng.normal(size=(k, k))
        w = _put(a)
        assert la.det(w, 0, k, 10) == pytest.approx(np.linalg.det(a) if k else 1.0, rel=1e-13)
        assert np.array_equal(w[:k, :k], a)  # left as it is
        if k:
            triangle = np.triu(a) + 3 * np.eye(k)
            w = _put(triangle)
            expected = np.linalg.norm(np.linalg.inv(triangle))
            assert la.inverse_size(w, 0, k, 10) == pytest.approx(expected, rel=1e-13)
    singular = np.ones((3, 3))
    assert la.det(_put(singular), 0, 3, 10) == 0.0
