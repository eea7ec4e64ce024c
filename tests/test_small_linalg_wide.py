"""The compiled verdict's wide-matrix paths of gcasing.engine.small_linalg against
numpy.linalg (LAPACK): :func:`svd_wide` (the LQ, then Jacobi on the square factor),
:func:`svd_values` and :func:`pinv_apply` on fewer rows than columns (by the transpose),
on the matrices of
``tests/test_small_linalg.py``: random, rank-deficient, badly scaled and tiny."""

from __future__ import annotations

import numpy as np
import pytest

from gcasing.engine import small_linalg as la
from tests.test_small_linalg import _matrices, _put, assert_svd_is_lapacks


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_svd_wide_is_svds(seed: int) -> None:
    wide = 0
    for a in _matrices(seed):
        m, n = a.shape
        if m > 6:
            continue
        wide += m < n
        w = _put(a)
        count = la.svd_wide(w, 0, m, n, 12, 13, 20)
        assert_svd_is_lapacks(a, w, count)
    assert wide > 50  # the LQ path ran


def test_wide_values_and_solves_are_the_transposes() -> None:
    rng = np.random.default_rng(7)
    for a in _matrices(4):
        m, n = a.shape
        if not 1 < m < n:
            continue
        w = _put(a)
        count = la.svd_values(w, 0, m, n, 12, 13)
        reference = np.linalg.svd(a, compute_uv=False)
        assert count == m and np.array_equal(w[:m, :n], a)
        assert np.allclose(w[12, :count], reference, rtol=0, atol=1e-14 * reference[0])
        b = rng.normal(size=(2, m))
        w[10:12, :m] = b
        la.pinv_apply(w, 0, m, n, 10, 2, 14, 20)
        kept = reference[reference > 1e-15 * reference[0]]
        if kept[-1] < 1e-6 * reference[0] or 0 < len(kept) < len(reference):
            continue  # pinv is not defined to rounding there
        expected = (np.linalg.pinv(a) @ b.T).T
        size = max(1.0, float(np.abs(expected).max()))
        assert np.allclose(w[14:16, :n], expected, rtol=0, atol=1e-12 * size), a
