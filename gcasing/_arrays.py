"""Input checks shared by the algebra modules (private)."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing.errors import GeometryError

FloatArray = npt.NDArray[np.float64]


def as_vector(value: Any, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float array of shape ``(size,)`` or raise GeometryError."""
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise GeometryError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise GeometryError(f"{name} must be finite, got {array.tolist()}")
    return array


def as_rows(value: Any, width: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float array of shape ``(k, width)`` or raise GeometryError."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 1 and array.shape == (width,):
        array = array[np.newaxis, :]
    if array.ndim != 2 or array.shape[1] != width:
        raise GeometryError(f"{name} must have shape (k, {width}), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise GeometryError(f"{name} must be finite")
    return array


def unit(value: Any, name: str) -> FloatArray:
    """Return ``value`` scaled to unit length; zero or non-finite raises GeometryError."""
    vector = as_vector(value, 3, name)
    norm = float(np.linalg.norm(vector))
    if norm == 0.0:
        raise GeometryError(f"{name} must be non-zero, got {vector.tolist()}")
    return vector / norm


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``np.cross`` of vectors along the last axis (broadcast), by its own operations
    (the same products and differences, so the same bits) without its axis handling,
    which costs more than the arithmetic on a few vectors."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
