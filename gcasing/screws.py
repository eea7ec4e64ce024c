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

from typing import Any

import numpy as np

from gcasing._arrays import FloatArray, as_rows, as_vector, cross, unit
from gcasing.errors import GeometryError
from gcasing.verdict.screw_systems import reciprocal_rows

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
