"""Screw systems on stacks of poses: orthonormal bases, reciprocal systems, least norm.

The kernels below take stacks of screw matrices, shape (N, k, 6), and are the one
implementation of each computation: the per-pose verdict (:func:`gcasing.wrenches.evaluate`)
calls them with N = 1, the batched scan (:class:`gcasing.engine.scan.BatchEvaluator`) with N
poses. Ranks are relative to the largest singular value of the dimensionless, row-normalised
matrix (moments over ``scale``, each row of unit norm; a zero row stays zero).

They are the linear algebra of Sec. III.B: the wrenches a chain transmits are the screw
system reciprocal to its passive joint screws (:func:`reciprocal_rows`, a QR of the
independent rows, :func:`independent_rows`), the leg's system is the span of its chains'
(:func:`orthonormal_rows`), an actuation wrench is the least-norm element doing unit work
on its joint (:func:`least_norm`), and the constraint wrenches are the null space of the
reciprocal products with the actuated joints (:func:`null_space_rows`,
:func:`reciprocal_products`: ``a_s · b_m + b_s · a_m``, docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray

__all__ = [
    "combine",
    "independent_rows",
    "least_norm",
    "null_space_rows",
    "orthonormal_rows",
    "reciprocal_products",
    "reciprocal_rows",
    "relative_singular_values",
    "scaled_rows",
    "unit_rows",
]


def scaled_rows(rows: FloatArray, scale: float) -> FloatArray:
    """``rows`` (..., 6) with moments divided by ``scale``."""
    out = np.array(rows, dtype=float, copy=True)
    out[..., 3:] /= scale
    return out


def unit_rows(rows: FloatArray, scale: float) -> FloatArray:
    """``rows`` (..., 6) scaled (moments over ``scale``) and normalised to unit norm; a
    zero row stays zero (the rank drops)."""
    d = scaled_rows(rows, scale)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    return np.asarray(d / np.where(norm > 0, norm, 1.0))


def relative_singular_values(sigma: FloatArray) -> FloatArray:
    """Singular values (N, k), largest first, over the largest (0 for a zero matrix)."""
    return np.asarray(sigma / np.where(sigma[:, :1] > 0, sigma[:, :1], 1.0))


def reciprocal_products(wrenches: FloatArray, twists: FloatArray) -> FloatArray:
    """(N, a, 6) wrenches and (N, b, 6) twists → (N, a, b) reciprocal products
    ``w_s · t_m + w_m · t_s``."""
    return np.asarray(
        np.einsum("nai,nbi->nab", wrenches[..., :3], twists[..., 3:])
        + np.einsum("nai,nbi->nab", wrenches[..., 3:], twists[..., :3])
    )


def orthonormal_rows(
    rows: FloatArray, scale: float, tol: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """An orthonormal basis of the span of every (k, 6) matrix of ``rows`` (N, k, 6).

    Returns the basis (N, k, 6), orthonormal in the coordinates (s, m / scale), moments
    multiplied back by ``scale``: its first ``rank`` rows span the rows, largest
    singular direction first; the ranks (N,) (relative singular values above ``tol``);
    and the relative singular values (N, k) of the unit rows (:func:`unit_rows`).

    One row is its own unit row. Two unit rows d0, d1 with cosine c are done in closed
    form, as their SVD: singular vectors (d0 ± d1)/|d0 ± d1| (sign of c first) with
    singular values |d0 ± d1|/√2, so σ2/σ1 = |d0 - sgn(c) d1| / |d0 + sgn(c) d1|,
    accurate for nearly parallel rows (no 1 - |c| cancels); the second is made
    orthogonal to the first to rounding. More rows: the SVD.
    """
    n, k = rows.shape[:2]
    d = unit_rows(rows, scale)
    if k == 0:
        return np.zeros((n, 0, 6)), np.zeros(n, dtype=int), np.zeros((n, 0))
    if k == 1:
        size = np.linalg.norm(d[:, 0], axis=1)
        basis = d.copy()
        relative = np.ones((n, 1))
        rank = (size > 0).astype(int)
    elif k == 2:
        sign = np.where(np.einsum("ni,ni->n", d[:, 0], d[:, 1]) >= 0, 1.0, -1.0)[:, None]
        plus, minus = d[:, 0] + sign * d[:, 1], d[:, 0] - sign * d[:, 1]
        big = np.linalg.norm(plus, axis=1)
        first = plus / np.where(big > 0, big, 1.0)[:, None]
        # (d0 + d1)·(d0 - d1) = |d0|² - |d1|² is zero only to rounding, which a small
        # |d0 - d1| would amplify: its rounding-level part along the first row is removed.
        for _ in range(2):
            minus -= np.einsum("ni,ni->n", minus, first)[:, None] * first
        small = np.linalg.norm(minus, axis=1)
        basis = np.stack([first, minus / np.where(small > 0, small, 1.0)[:, None]], axis=1)
        ratio = small / np.where(big > 0, big, 1.0)
        relative = np.stack([np.where(big > 0, 1.0, 0.0), ratio], axis=1)
        rank = np.where(big > 0, 1 + (ratio > tol), 0)
    else:
        _, sigma, vt = np.linalg.svd(d, full_matrices=False)
        basis = vt.copy()
        relative = relative_singular_values(sigma)
        rank = np.sum(sigma > tol * sigma[:, :1], axis=1)
    basis[..., 3:] *= scale
    return basis, np.asarray(rank), relative


def reciprocal_rows(
    screws: FloatArray, scale: float, tol: float, subset: Sequence[int] | None = None
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The screw systems reciprocal to every (k, 6) matrix of ``screws`` (N, k, 6).

    Returns six orthonormal rows (N, 6, 6) (coordinates (s, m / scale), moments
    multiplied back), of which the first ``rank`` span the (s, m)-swapped unit screws
    and the rest, rows ``rank:``, the reciprocal system; the ranks (N,) (relative
    singular values of the unit screws above ``tol``, as an SVD decides them); a lower
    bound of σ_rank/σ_1 and an upper bound of σ_{rank+1}/σ_1 (0 when rank = k) of
    the unit screws, exact where the SVD was taken.

    The rows are taken in greedy pivot order (each step the row farthest from the span
    of those before it); the first m of them whose distance exceeds 1e-12 are
    factorised by a complete QR, whose last 6 - m rows are the reciprocal system.
    That is the SVD's answer, as accurately (Householder QR is backward stable, as the
    SVD), wherever the rank is proved m: the triangle's σ_min ≥ 1/|R⁻¹|_F exceeds
    ``tol`` √k (σ_m of the whole matrix is at least the subset's, by interlacing; its
    σ_1 at most √k for k unit rows), and the rows left out are within 1e-12 of the
    span (|residue|_F bounds σ_{m+1}, and σ_1 ≥ 1). Elsewhere — a rank not proved,
    a leg singularity — the SVD decides and its basis is taken. ``subset`` (the rows
    :func:`independent_rows` chose at the robot's structure pose) replaces the pivots:
    the same proof, then, decides where it still serves.
    """
    n, k = screws.shape[:2]
    if k == 0:
        eye = np.broadcast_to(np.eye(6), (n, 6, 6)).copy()
        return eye, np.zeros(n, dtype=int), np.ones(n), np.zeros(n)
    d = unit_rows(screws, scale)
    swapped = np.concatenate([d[..., 3:], d[..., :3]], axis=-1)
    if subset is None:
        order, distance = _pivots(swapped)
        size = np.sum(distance > 1e-12, axis=1)
    else:
        others = [i for i in range(k) if i not in subset]
        order = np.broadcast_to(np.array([*subset, *others], dtype=np.intp), (n, k))
        size = np.full(n, len(subset))
    basis = np.zeros((n, 6, 6))
    rank = np.zeros(n, dtype=int)
    floor = np.zeros(n)
    beyond = np.zeros(n)
    proved = np.zeros(n, dtype=bool)
    for m in sorted(set(size.tolist())):  # (np.unique would import numpy.ma)
        at = np.flatnonzero(size == m)
        if m == 0:
            continue
        chosen = np.take_along_axis(swapped[at], order[at, :m, None], axis=1)  # (n_m, m, 6)
        q, r = np.linalg.qr(np.swapaxes(chosen, 1, 2), mode="complete")
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inverse = _inverse_size(r[:, :m, :m])
            smallest = np.where(np.isfinite(inverse), 1.0 / inverse, 0.0)
        left = order[at, m:]
        if left.shape[1]:
            rest = np.take_along_axis(swapped[at], left[..., None], axis=1)
            residue = np.einsum("nai,nbi->nab", rest, np.swapaxes(q, 1, 2)[:, m:])
            gap = np.sqrt(np.einsum("nab,nab->n", residue, residue))
        else:
            gap = np.zeros(len(at))
        ok = (smallest > tol * np.sqrt(k)) & (gap <= 1e-12)
        basis[at] = np.swapaxes(q, 1, 2)
        rank[at] = m
        floor[at] = smallest / np.sqrt(k)
        beyond[at] = gap
        proved[at] = ok
    doubt = np.flatnonzero(~proved)
    if len(doubt):
        _, sigma, vt = np.linalg.svd(swapped[doubt])
        relative = relative_singular_values(sigma)
        rank[doubt] = np.sum(sigma > tol * sigma[:, :1], axis=1)
        basis[doubt] = vt
        padded = np.concatenate([np.ones((len(doubt), 1)), relative, np.zeros((len(doubt), 1))], 1)
        rows = np.arange(len(doubt))
        floor[doubt] = padded[rows, rank[doubt]]
        beyond[doubt] = padded[rows, rank[doubt] + 1]
    basis[..., 3:] *= scale
    return basis, rank, floor, beyond


def independent_rows(screws: FloatArray, scale: float) -> tuple[int, ...]:
    """The rows of one screw matrix (k, 6) that :func:`reciprocal_rows` factorises: the
    first in greedy pivot order at distance above 1e-12 from the span of those before."""
    d = unit_rows(screws[None], scale)
    order, distance = _pivots(np.concatenate([d[..., 3:], d[..., :3]], axis=-1))
    return tuple(int(i) for i in order[0, : int(np.sum(distance[0] > 1e-12))])


def _pivots(rows: FloatArray) -> tuple[npt.NDArray[np.intp], FloatArray]:
    """Greedy pivot order of the rows of every matrix (N, k, 6): each step the row of
    largest distance from the span of those taken (modified Gram–Schmidt; the first on a
    tie), and that distance; the rows past six (or past a zero distance) follow in order."""
    n, k = rows.shape[:2]
    rest = rows.copy()
    taken = np.zeros((n, k), dtype=bool)
    order = np.zeros((n, k), dtype=np.intp)
    distance = np.zeros((n, k))
    every = np.arange(n)
    for step in range(k):
        norms = np.linalg.norm(rest, axis=2)
        norms[taken] = -1.0
        best = np.argmax(norms, axis=1)
        value = norms[every, best]
        order[:, step], distance[:, step] = best, value
        taken[every, best] = True
        if step < min(k, 6) - 1:
            unit = rest[every, best] / np.where(value > 0, value, 1.0)[:, None]
            rest -= np.einsum("nk,ni->nki", np.einsum("nki,ni->nk", rest, unit), unit)
    distance[:, 6:] = 0.0  # at most six independent rows
    return order, distance


def _inverse_size(triangle: FloatArray) -> FloatArray:
    """|R⁻¹|_F of upper-triangular matrices (N, k, k), by back substitution (inf where a
    diagonal entry is zero)."""
    k = triangle.shape[1]
    X = np.zeros_like(triangle)
    for j in range(k):
        X[:, j, j] = 1.0 / triangle[:, j, j]
        for i in range(j - 1, -1, -1):
            partial = np.einsum("nl,nl->n", triangle[:, i, i + 1 : j + 1], X[:, i + 1 : j + 1, j])
            X[:, i, j] = -partial / triangle[:, i, i]
    return np.asarray(np.sqrt(np.einsum("nij,nij->n", X, X)))


def least_norm(GT: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least-norm x with ``GT x = target`` for every matrix GT (N, m, k), and whether the
    solution is exact (residual at most 1e-9 in every equation).

    One equation (one actuated joint) has the closed form x = t g / |g|² — the
    pseudo-inverse's value, exact on the singular set too; more equations: the
    pseudo-inverse (SVD).
    """
    if GT.shape[2] == 0:
        x = np.zeros(GT.shape[::2])
    elif GT.shape[1] == 1:
        g = GT[:, 0, :]
        gg = np.einsum("nk,nk->n", g, g)
        x = g * (target[0] / np.where(gg > 0, gg, 1.0))[:, None]
        x[gg == 0] = 0.0
    else:
        x = np.einsum("nkm,m->nk", np.linalg.pinv(GT), target)
    exact = np.all(np.abs(np.einsum("nmk,nk->nm", GT, x) - target) <= 1e-9, axis=1)
    return np.asarray(x), np.asarray(exact)


def null_space_rows(GT: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Singular values (N, min(a, k)) and right singular vectors (N, k, k) of every
    matrix GT (N, a, k): rows past the rank span its null space. A single row of two
    in closed form: g/|g| and (-g2, g1)/|g|, singular value |g|."""
    if GT.shape[1:] == (1, 2):
        g = GT[:, 0, :]
        norm = np.linalg.norm(g, axis=1)
        safe = np.where(norm > 0, norm, 1.0)[:, None]
        first = np.where((norm > 0)[:, None], g / safe, np.array([1.0, 0.0]))
        null = np.stack([-first[:, 1], first[:, 0]], axis=1)
        return norm[:, None], np.stack([first, null], axis=1)
    _, sigma, vt = np.linalg.svd(GT, full_matrices=True)
    return np.asarray(sigma), np.asarray(vt)


def combine(coefficients: FloatArray, basis: FloatArray) -> FloatArray:
    """Combinations (N, c, 6) of basis rows (N, k, 6) with coefficients (N, c, k)."""
    return np.asarray(np.einsum("nck,nki->nci", coefficients, basis))
