"""The inverse Jacobian's matrix and its verdict, on stacks of poses (Eq. (28)).

The rows of the inverse Jacobian are the legs' constraint wrenches followed by their
actuation wrenches (the 3-UPU's ``F1 F2 F3 M1 M2 M3``, Eq. (28)), moments about the
platform reference point. Made dimensionless (:func:`normalised`: moments over the length
scale, forces and couples unit lines), the matrix gives the verdict's numbers
(:func:`matrix_verdict`: singular values, σ-ratio, rank, ``det``). An overconstrained
robot's constraint rows enter through an orthonormal basis of their principal subspace
(:func:`principal_rows`); :func:`free_coordinate_sigma` tells the task's serial
singularity, where the constraint wrenches stop fixing the free pose coordinates.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.model.robot import pose_twists
from gcasing.verdict.lines import normalised
from gcasing.verdict.screw_systems import reciprocal_products

__all__ = ["SIGMA_GRAM_GUARD", "free_coordinate_sigma", "matrix_verdict", "principal_rows"]


SIGMA_GRAM_GUARD = 1e-3
"""Below this σ-ratio the singular values of a 6 × 6 matrix are the SVD's, above it the
square roots of the eigenvalues of its Gram matrix (:func:`matrix_verdict`)."""


def principal_rows(
    rows: FloatArray, k: int, scale: float, chosen: Sequence[int] | None = None
) -> tuple[FloatArray, FloatArray, list[int], npt.NDArray[np.bool_]]:
    """``k`` orthonormal rows spanning the principal k-dimensional subspace of each stack
    of rows (N, m, 6) (moments about the platform point).

    In the dimensionless coordinates (:func:`normalised`): the span of the k largest
    right singular vectors, its basis obtained by projecting the first independent rows
    onto it and Gram–Schmidt (QR, each row keeping its orientation), so it follows the
    rows continuously. A row is independent of the ones chosen before it where the
    projections' smallest singular value exceeds 1e-6 of the largest.

    ``chosen`` (the rows a structure chooses) is given for a stack of poses; else it is
    decided for a stack of one. Returns the rows (N, k, 6) (moments times ``scale``),
    the relative singular values (N, min(m, 6)) of all the rows, the chosen rows and
    where the choice is clear (every row tried a factor 10 from the 1e-6 threshold, and
    k rows found independent).
    """
    n, m = rows.shape[:2]
    dimensionless = normalised(rows, scale)
    _, sigma, vt = np.linalg.svd(dimensionless, full_matrices=False)
    top = sigma[:, :1]
    relative = sigma / np.where(top > 0, top, 1.0)
    span = vt[:, :k]
    clear = np.ones(n, dtype=bool)

    def independence(picked: list[int]) -> FloatArray:
        trial = dimensionless[:, picked] @ np.swapaxes(span, 1, 2)
        s = np.linalg.svd(trial, compute_uv=False)
        return np.asarray(s[:, -1] / np.where(s[:, 0] > 0, s[:, 0], 1.0))

    picked: list[int] = []
    for i in range(m):
        if len(picked) == k:
            break
        ratio = independence([*picked, i])
        take = float(ratio[0]) > 1e-6 if chosen is None else i in chosen
        clear &= (ratio >= 1e-5) if take else (ratio <= 1e-7)
        if take:
            picked.append(i)
    if len(picked) < k:
        clear[:] = False  # fewer independent rows than k: the rest fill the basis
        picked += [i for i in range(m) if i not in picked][: k - len(picked)]
    chosen = picked
    projected = (dimensionless[:, chosen] @ np.swapaxes(span, 1, 2)) @ span
    q, r = np.linalg.qr(np.swapaxes(projected, 1, 2))
    q = q * np.where(np.diagonal(r, axis1=1, axis2=2) < 0, -1.0, 1.0)[:, None, :]
    out = np.swapaxes(q, 1, 2).copy()
    out[..., 3:] *= scale
    return out, relative, chosen, clear


def matrix_verdict(
    matrix: FloatArray, tol: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Singular values (N, min(k, 6)), largest first, σ-ratio σ6/σ1 (N,) (0 with fewer
    than six rows or a zero matrix), rank (N,) (relative tolerance ``tol``) and
    determinant (N,) (NaN unless k = 6) of normalised matrices (N, k, 6).

    For 6 × 6 matrices the singular values are the square roots of the eigenvalues of
    the Gram matrix M Mᵀ (``eigvalsh``, cheaper than an SVD): they square the condition
    number, so σ6 carries a relative error of about ε (σ1/σ6)², 2e-10 at the guard
    ``SIGMA_GRAM_GUARD`` = 1e-3 (an absolute error of 2e-13 in the σ-ratio). Below the
    guard — near-singular and singular poses, where users read the σ-ratio at the 1e-9
    threshold — the SVD's values are taken.
    """
    n, k = matrix.shape[:2]
    if k == 0:
        return np.zeros((n, 0)), np.zeros(n), np.zeros(n, dtype=int), np.full(n, np.nan)
    if k == 6:
        gram = matrix @ np.swapaxes(matrix, 1, 2)
        sigma = np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, ::-1], 0.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = sigma[:, 5] / sigma[:, 0]
        low = np.flatnonzero(~(ratio >= SIGMA_GRAM_GUARD))
        if len(low):
            sigma[low] = np.linalg.svd(matrix[low], compute_uv=False)
        det = np.linalg.det(matrix)  # Eq. (28): det [F1 F2 F3 M1 M2 M3], normalised
    else:
        sigma = np.linalg.svd(matrix, compute_uv=False)
        det = np.full(n, np.nan)
    top = sigma[:, 0]
    ratio = sigma[:, 5] / np.where(top > 0, top, 1.0) if sigma.shape[1] >= 6 else np.zeros(n)
    rank = np.sum(sigma > tol * sigma[:, :1], axis=1)
    return np.asarray(sigma), np.asarray(ratio), np.asarray(rank), np.asarray(det)


def free_coordinate_sigma(rows: FloatArray, pose: FloatArray, free: Sequence[int]) -> FloatArray:
    """How firmly the constraint wrenches fix the pose coordinates the task leaves free:
    the smallest singular value (N,) of the work ``rows`` (N, c, 6), normalised lines
    about the platform point (:func:`normalised`), do on unit rates of the ``free``
    coordinates at poses (N, 6) (:func:`gcasing.model.robot.pose_twists`, rotations about the
    platform point): 1 where there are none or the rows are fewer (they cannot fix them:
    not this test's to judge). Where it vanishes with the governing lines independent,
    some rate of the task coordinates needs an unbounded rate of a free coordinate: the
    task point at the edge of its reach (a five-bar whose platform is its first leg's
    distal link, that leg stretched), the task's serial singularity."""
    n = pose.shape[0]
    if not free or rows.shape[1] < len(free):
        return np.ones(n)
    twists = pose_twists(pose, pose[:, :3])[:, list(free)]
    work = reciprocal_products(rows, twists)  # (N, c, f)
    return np.asarray(np.linalg.svd(work, compute_uv=False)[:, -1])
