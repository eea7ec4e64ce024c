"""Screws and lines in Plücker coordinates.

A screw is a float array of shape ``(6,)`` ordered **direction first, then
moment**, as the paper writes a force ``F = [s; r × s]`` and a couple
``M = [0; n]`` (Kanaan et al., Sec. III and Eq. (28)). A joint twist uses the
same order: ``[ω; v]`` with ``v`` the velocity of the body point at the origin,
so a revolute joint of unit axis ``u`` through ``p`` has twist ``[u; p × u]``.
See ``docs/conventions.md``.

Tolerances are dimensionless. Whenever a test compares directions with moments
(pitch, rank, reciprocity) moments are first divided by a *length scale*, so that
the same mechanism in metres and in millimetres gives the same answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray, as_rows, as_vector, cross, unit
from gcasing.errors import GeometryError

__all__ = [
    "DEFAULT_PITCH_TOL",
    "DEFAULT_RANK_TOL",
    "adjoint_from_transform",
    "axis_from_screw",
    "characteristic_length",
    "couple_from_normal",
    "helical_twist",
    "is_couple",
    "is_line",
    "line_from_point_direction",
    "line_from_points",
    "lines_from_points",
    "pitch",
    "prismatic_twist",
    "rank",
    "reciprocal_basis",
    "reciprocal_product",
    "revolute_twist",
    "singular_values",
    "transform_screw",
]

DEFAULT_RANK_TOL = 1e-9
"""Relative singular-value threshold of :func:`rank` and :func:`reciprocal_basis`.

A singular value counts when it exceeds ``DEFAULT_RANK_TOL`` times the largest
singular value of the row-normalised, dimensionless screw matrix."""

DEFAULT_PITCH_TOL = 1e-9
"""Threshold of :func:`is_line` and :func:`is_couple`, relative to the length scale."""


def line_from_points(p: Any, q: Any) -> FloatArray:
    r"""Plücker vector of the line through two homogeneous points.

    Parameters
    ----------
    p, q
        Homogeneous points ``(x, y, z, w)``, shape (4,); ``w = 0`` is a point at
        infinity whose vector ``(x, y, z)`` is a direction.

    Returns
    -------
    numpy.ndarray
        Shape (6,), direction first:

        .. math:: \mathbf{s} = p_w \bar{q} - q_w \bar{p}, \qquad
                  \mathbf{m} = \bar{p} \times \bar{q}.

        Two finite points give ``(q − p; p × q)``; a finite point and a point at
        infinity of vector ``s`` give the line through ``p`` along ``s``; two points at
        infinity give the line at infinity ``(0; p̄ × q̄)``. The zero vector means the
        two points coincide (projectively).

    Examples
    --------
    >>> line_from_points([0, 0, 0, 1], [1, 0, 0, 1]).tolist()
    [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    >>> line_from_points([0, 1, 0, 1], [0, 0, 1, 0]).tolist()  # through (0, 1, 0) along z
    [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]
    """
    return lines_from_points(as_vector(p, 4, "point p"), as_vector(q, 4, "point q"))


def lines_from_points(p: FloatArray, q: FloatArray) -> FloatArray:
    """:func:`line_from_points` on stacks: homogeneous points (..., 4), lines (..., 6)."""
    direction = p[..., 3:] * q[..., :3] - q[..., 3:] * p[..., :3]
    return np.concatenate([direction, cross(p[..., :3], q[..., :3])], axis=-1)


def line_from_point_direction(point: Any, direction: Any) -> FloatArray:
    """Zero-pitch screw ``[s; r × s]`` of the line through ``point`` along unit ``direction``.

    Examples
    --------
    >>> line_from_point_direction([0, 1, 0], [0, 0, 2]).tolist()
    [0.0, 0.0, 1.0, 1.0, 0.0, 0.0]
    """
    r = as_vector(point, 3, "point")
    s = unit(direction, "direction")
    return np.concatenate([s, np.cross(r, s)])


def couple_from_normal(normal: Any) -> FloatArray:
    """Infinite-pitch screw ``[0; n]`` of a couple about unit ``normal`` (a line at infinity).

    Examples
    --------
    >>> couple_from_normal([0, 0, 3]).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    """
    return np.concatenate([np.zeros(3), unit(normal, "normal")])


def revolute_twist(axis: Any, point: Any) -> FloatArray:
    """Unit twist ``[u; p × u]`` of a revolute joint of axis ``axis`` through ``point``.

    Examples
    --------
    >>> revolute_twist([0, 0, 1], [1, 0, 0]).tolist()
    [0.0, 0.0, 1.0, 0.0, -1.0, 0.0]
    """
    return line_from_point_direction(point, axis)


def prismatic_twist(axis: Any) -> FloatArray:
    """Unit twist ``[0; u]`` of a prismatic joint sliding along ``axis``.

    Examples
    --------
    >>> prismatic_twist([2, 0, 0]).tolist()
    [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]
    """
    return couple_from_normal(axis)


def helical_twist(axis: Any, point: Any, pitch: float) -> FloatArray:
    """Unit twist ``[u; p × u + h u]`` of a helical joint of pitch ``h`` (length per radian).

    Examples
    --------
    >>> helical_twist([0, 0, 1], [0, 0, 0], 0.01).tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.01]
    """
    if not np.isfinite(pitch):
        raise GeometryError(f"helical pitch must be finite, got {pitch}")
    twist = revolute_twist(axis, point)
    twist[3:] += pitch * twist[:3]
    return twist


def reciprocal_product(a: Any, b: Any) -> float:
    """Reciprocal product ``a_s · b_m + b_s · a_m`` of two screws.

    A twist ``(ω; v)`` and a wrench ``(f; m)`` are reciprocal (the wrench does no
    work on the twist) when it is zero. Two lines meet (or are parallel) exactly
    when their reciprocal product is zero.

    Examples
    --------
    >>> reciprocal_product(revolute_twist([0, 0, 1], [0, 0, 0]),
    ...                    line_from_point_direction([0, 0, 5], [1, 0, 0]))
    0.0
    """
    a = as_vector(a, 6, "screw a")
    b = as_vector(b, 6, "screw b")
    return float(a[:3] @ b[3:] + b[:3] @ a[3:])


def _check_rotation(rotation: Any) -> FloatArray:
    R = np.asarray(rotation, dtype=float)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise GeometryError(f"rotation must be a finite (3, 3) array, got shape {R.shape}")
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
        raise GeometryError("rotation must be orthonormal with determinant +1")
    return R


def adjoint_from_transform(rotation: Any, translation: Any) -> FloatArray:
    r"""The (6, 6) matrix that maps screws under the rigid motion ``x ↦ R x + t``.

    .. math:: \begin{bmatrix} \mathbf{s}' \\ \mathbf{m}' \end{bmatrix} =
              \begin{bmatrix} R & 0 \\ [t]_\times R & R \end{bmatrix}
              \begin{bmatrix} \mathbf{s} \\ \mathbf{m} \end{bmatrix}

    The same matrix maps twists ``[ω; v]`` and wrenches ``[f; m]``, both ordered
    direction first.
    """
    R = _check_rotation(rotation)
    t = as_vector(translation, 3, "translation")
    t_cross = np.array([[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]])
    adjoint = np.zeros((6, 6))
    adjoint[:3, :3] = R
    adjoint[3:, 3:] = R
    adjoint[3:, :3] = t_cross @ R
    return adjoint


def transform_screw(screw: Any, rotation: Any, translation: Any) -> FloatArray:
    """Screw ``screw`` carried by the rigid motion ``x ↦ R x + t``.

    Examples
    --------
    >>> moved = transform_screw(revolute_twist([0, 0, 1], [0, 0, 0]), np.eye(3), [1, 0, 0])
    >>> np.allclose(moved, revolute_twist([0, 0, 1], [1, 0, 0]))
    True
    """
    return adjoint_from_transform(rotation, translation) @ as_vector(screw, 6, "screw")


def _moment_scale(screw: FloatArray, length_scale: float) -> tuple[float, float]:
    if not (np.isfinite(length_scale) and length_scale > 0):
        raise GeometryError(f"length_scale must be positive and finite, got {length_scale}")
    return float(np.linalg.norm(screw[:3])), float(np.linalg.norm(screw[3:])) / length_scale


def pitch(screw: Any, *, tol: float = DEFAULT_PITCH_TOL, length_scale: float = 1.0) -> float:
    """Pitch ``s·m / s·s`` of a screw (a length); ``inf`` for a couple.

    The screw is a couple when ``|s| ≤ tol·|m|/length_scale``. The zero screw
    raises :class:`~gcasing.errors.GeometryError`.

    Examples
    --------
    >>> pitch(helical_twist([0, 0, 1], [3, 0, 0], 0.25))
    0.25
    >>> pitch([0, 0, 0, 0, 0, 1])
    inf
    """
    s = as_vector(screw, 6, "screw")
    direction_norm, moment_norm = _moment_scale(s, length_scale)
    if direction_norm == 0.0 and moment_norm == 0.0:
        raise GeometryError("the zero screw has no pitch")
    if direction_norm <= tol * moment_norm:
        return float("inf")
    return float(s[:3] @ s[3:] / direction_norm**2)


def is_line(screw: Any, *, tol: float = DEFAULT_PITCH_TOL, length_scale: float = 1.0) -> bool:
    """True when ``screw`` is a finite line (zero pitch): ``|pitch| ≤ tol·length_scale``.

    Examples
    --------
    >>> is_line(line_from_points([0, 0, 0, 1], [1, 2, 3, 1]))
    True
    >>> is_line(helical_twist([0, 0, 1], [0, 0, 0], 0.1))
    False
    """
    h = pitch(screw, tol=tol, length_scale=length_scale)
    return bool(np.isfinite(h) and abs(h) <= tol * length_scale)


def is_couple(screw: Any, *, tol: float = DEFAULT_PITCH_TOL, length_scale: float = 1.0) -> bool:
    """True when ``screw`` is a line at infinity (infinite pitch, a couple ``[0; n]``).

    Examples
    --------
    >>> is_couple([0, 0, 0, 1, 0, 0]), is_couple([0, 0, 1, 0, 0, 0])
    (True, False)
    """
    return pitch(screw, tol=tol, length_scale=length_scale) == float("inf")


def axis_from_screw(
    screw: Any, *, tol: float = DEFAULT_PITCH_TOL, length_scale: float = 1.0
) -> tuple[FloatArray, FloatArray | None, float]:
    """Axis of a screw: unit direction, the axis point nearest the origin, and the pitch.

    For a couple (infinite pitch) the direction is the unit moment and the point is
    ``None``.

    Examples
    --------
    >>> direction, point, h = axis_from_screw(revolute_twist([0, 0, 1], [1, 2, 5]))
    >>> direction.tolist(), point.tolist(), h
    ([0.0, 0.0, 1.0], [1.0, 2.0, 0.0], 0.0)
    """
    s = as_vector(screw, 6, "screw")
    h = pitch(s, tol=tol, length_scale=length_scale)
    if h == float("inf"):
        return s[3:] / np.linalg.norm(s[3:]), None, h
    norm = float(np.linalg.norm(s[:3]))
    point = np.cross(s[:3], s[3:]) / norm**2
    return s[:3] / norm, point, h


def characteristic_length(screws: Any) -> float:
    """Length scale of a set of screws: the largest ``|m|/|s|`` over rows with ``s ≠ 0``.

    It is the distance from the origin of the farthest axis (for lines), so it
    scales with the unit of length. Returns 1.0 when no row has both a direction
    and a moment, in which case the scale does not affect any rank decision.
    """
    rows = as_rows(screws, 6, "screws")
    direction = np.linalg.norm(rows[:, :3], axis=1)
    moment = np.linalg.norm(rows[:, 3:], axis=1)
    total = np.hypot(direction, moment)
    usable = (direction > 1e-12 * total) & (moment > 0)
    if not np.any(usable):
        return 1.0
    return float(np.max(moment[usable] / direction[usable]))


def _dimensionless(screws: Any, length_scale: float | None) -> tuple[FloatArray, float]:
    rows = as_rows(screws, 6, "screws")
    scale = characteristic_length(rows) if length_scale is None else float(length_scale)
    if not (np.isfinite(scale) and scale > 0):
        raise GeometryError(f"length_scale must be positive and finite, got {length_scale}")
    scaled = rows.copy()
    scaled[:, 3:] /= scale
    norms = np.linalg.norm(scaled, axis=1)
    scaled = scaled[norms > 0] / norms[norms > 0, np.newaxis]
    return scaled, scale


def singular_values(screws: Any, *, length_scale: float | None = None) -> FloatArray:
    """Singular values of the row-normalised, dimensionless screw matrix, largest first.

    Moments are divided by ``length_scale`` (default: :func:`characteristic_length`)
    and each non-zero row is scaled to unit norm; zero rows are dropped.
    """
    scaled, _ = _dimensionless(screws, length_scale)
    if scaled.shape[0] == 0:
        return np.zeros(0)
    return np.asarray(np.linalg.svd(scaled, compute_uv=False), dtype=float)


def rank(screws: Any, *, tol: float = DEFAULT_RANK_TOL, length_scale: float | None = None) -> int:
    """Dimension of the screw system spanned by ``screws`` (shape (k, 6)).

    A singular value of the dimensionless matrix (see :func:`singular_values`)
    counts when it exceeds ``tol`` times the largest one.

    Examples
    --------
    >>> rank([revolute_twist([0, 0, 1], [0, 0, 0]), revolute_twist([0, 0, 1], [1, 0, 0])])
    2
    >>> rank([[0, 0, 0, 1, 0, 0], [0, 0, 0, 1000, 0, 0]])
    1
    """
    sigma = singular_values(screws, length_scale=length_scale)
    if sigma.size == 0:
        return 0
    return int(np.sum(sigma > tol * sigma[0]))


def reciprocal_basis(
    screws: Any, *, tol: float = DEFAULT_RANK_TOL, length_scale: float | None = None
) -> FloatArray:
    """Basis of the screw system reciprocal to ``screws``.

    Parameters
    ----------
    screws
        Shape (k, 6), direction first (twists of a leg's joints, typically).
    tol
        Rank threshold, relative to the largest singular value of the
        dimensionless, row-normalised matrix (see :func:`rank`).
    length_scale
        Length by which moments are divided before any comparison; default
        :func:`characteristic_length` of ``screws``, which makes the result the
        same (up to the unit of moments) in metres and in millimetres.

    Returns
    -------
    numpy.ndarray
        Shape (6 − r, 6) with ``r = rank(screws)``: every row ``w`` has
        ``reciprocal_product(w, t) = 0`` for every input row ``t``. Rows are
        orthonormal in the dimensionless coordinates ``(s, m / length_scale)``.

    Examples
    --------
    A spherical joint (three revolutes through one point) is reciprocal to the
    forces through that point:

    >>> centre = [1.0, 2.0, 3.0]
    >>> S = [revolute_twist(axis, centre) for axis in np.eye(3)]
    >>> W = reciprocal_basis(S)
    >>> W.shape
    (3, 6)
    >>> all(is_line(w) for w in W)
    True
    """
    scaled, scale = _dimensionless(screws, length_scale)
    scaled[:, 3:] *= scale  # the unit rows, moments back in length units
    basis, r, _, _ = reciprocal_rows(scaled[None], scale, tol)
    return np.asarray(basis[0, int(r[0]) :])


# --- screw algebra on stacks ------------------------------------------------------------
#
# The kernels below take stacks of screw matrices, shape (N, k, 6), and are the one
# implementation of each computation: the per-pose verdict (gcasing.wrenches.evaluate)
# calls them with N = 1, the batched scan (gcasing.engine.scan.BatchEvaluator) with N poses.
# Ranks are relative to the largest singular value of the dimensionless, row-normalised
# matrix (moments over ``scale``, each row of unit norm; a zero row stays zero).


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
