"""Rotations and rigid motions on stacks of poses, for the kinematic tree.

The tree (:mod:`gcasing.kinematics.tree`) stores its arrays pose-last, (..., N):
:func:`_last` and :func:`_first` are the views between the two layouts, and
:func:`_turn`, :func:`_compose` and :func:`_cross` rotate vectors, compose 3 × 3 or
3 × 4 blocks and take cross products along the stack, elementwise (a pose's bits do
not depend on the stack it is in). Unit quaternions (x, y, z, w) turn into rotations
(:func:`rotation_from_quaternion`) and step by local angular increments
(:func:`_quaternion_step`); :func:`log3` is a rotation's vector, and
:func:`_left_jacobian_inverse` the inverse left Jacobian of SO(3) (Barfoot, "State
Estimation for Robotics", 2017, ch. 7).
"""

from __future__ import annotations

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.robot import skews

__all__ = ["log3"]


def _last(a: FloatArray) -> FloatArray:
    """The view (..., N) of a stack (N, ...): the pose axis last, where every elementwise
    operation below runs along it (numpy's loops over the tiny trailing axes of (N, 3, 3)
    stacks cost several times more)."""
    return a.transpose(_POSE_LAST[a.ndim])


def _first(a: FloatArray) -> FloatArray:
    """The view (N, ...) of a pose-last array (..., N)."""
    return a.transpose(_POSE_FIRST[a.ndim])


# Axis orders of _last and _first by number of dimensions (np.moveaxis costs more).
_POSE_LAST = [(), (0,), *[(*range(1, n), 0) for n in range(2, 7)]]
_POSE_FIRST = [(), (0,), *[(n - 1, *range(n - 1)) for n in range(2, 7)]]


def _turn(R: FloatArray, v: FloatArray) -> FloatArray:
    """``R v`` for rotations (..., 3, 3, N) and vectors (..., 3, N), pose-last, broadcast
    (N may be 1 in either): a sum of the columns, elementwise, so that a pose's bits do
    not depend on the stack it is in (``np.einsum`` sums differently at N = 1)."""
    out = R[..., 0, :] * v[..., 0, None, :]
    out += R[..., 1, :] * v[..., 1, None, :]
    out += R[..., 2, :] * v[..., 2, None, :]
    return np.asarray(out)


def _compose(A: FloatArray, B: FloatArray) -> FloatArray:
    """``A B`` for blocks (..., 3, 3, N) or (..., 3, 4, N), pose-last, broadcast,
    elementwise as :func:`_turn`; a 3 × 4 block ``[R | t]`` is the motion
    ``x -> R x + t``, so ``[Ra | ta] [Rb | tb]`` is ``[Ra Rb | Ra tb + ta]``."""
    # The three products side by side (..., 3, 3, b, N), summed in order: one call fewer
    # per product than adding them one by one, the same bits.
    C = (A[..., :, :3, None, :] * B[..., None, :, :, :]).sum(axis=-3)
    if A.shape[-2] == 4:
        C[..., 3, :] += A[..., 3, :]
    return np.asarray(C)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a × b`` of vectors (..., 3, N), pose-last, broadcast: ``(a × b)_i = a_(i+1)
    b_(i+2) - a_(i+2) b_(i+1)``, indices mod 3."""
    out = a[..., _NEXT, :] * b[..., _AFTER, :]
    out -= a[..., _AFTER, :] * b[..., _NEXT, :]
    return np.asarray(out)


_NEXT, _AFTER = np.array([1, 2, 0]), np.array([2, 0, 1])


def rotation_from_quaternion(q: FloatArray) -> FloatArray:
    """Unit quaternions (..., 4) in (x, y, z, w) order → rotations (..., 3, 3):
    ``(w² - |v|²) I + 2 v vᵀ + 2 w [v]x``."""
    v, w = q[..., :3], q[..., 3, None, None]
    R = 2.0 * v[..., :, None] * v[..., None, :]
    R += (w * w - 0.5 * np.trace(R, axis1=-2, axis2=-1)[..., None, None]) * _EYE
    R += 2.0 * w * skews(v)
    return np.asarray(R, dtype=float)


_EYE = np.eye(3)
_IDENTITY_BLOCK = np.eye(3, 4)  # [I | 0]: no motion, as a 3 × 4 block
_VEE_ROWS, _VEE_COLUMNS = np.array([2, 0, 1]), np.array([1, 2, 0])  # R32, R13, R21


def _quaternion_step(q: FloatArray, omega: FloatArray) -> FloatArray:
    """``q ⊗ exp(ω / 2)``: local angular increments ω (..., 3) of quaternions (..., 4),
    renormalised."""
    angle = np.sqrt(np.sum(omega * omega, axis=-1))
    half = 0.5 * angle
    small = angle < 1e-12
    factor = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / np.where(small, 1.0, angle))
    d = omega * factor[..., None]
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    dw = np.cos(half)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.stack(
        [
            w * dx + x * dw + y * dz - z * dy,
            w * dy - x * dz + y * dw + z * dx,
            w * dz + x * dy - y * dx + z * dw,
            w * dw - x * dx - y * dy - z * dz,
        ],
        axis=-1,
    )
    return np.asarray(out / np.sqrt(np.sum(out * out, axis=-1))[..., None], dtype=float)


def log3(R: FloatArray) -> FloatArray:
    """Rotation vectors (N, 3) of rotations (N, 3, 3), angles in [0, π].

    The angle is ``atan2(|vee(R)|, (tr R - 1) / 2)`` (accurate at every angle); the
    axis is ``vee(R) / sin θ`` except near π, where it comes from the symmetric part,
    ``(R + Rᵀ) / 2 - cos θ I = (1 - cos θ) a aᵀ``, its sign from ``vee(R)``.
    """
    cosine = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    vee = 0.5 * (R[:, _VEE_ROWS, _VEE_COLUMNS] - R[:, _VEE_COLUMNS, _VEE_ROWS])
    sine = np.sqrt(np.sum(vee * vee, axis=1))
    angle = np.arctan2(sine, cosine)
    # angle / sin θ, accurate down to the smallest angles (atan2 is); 0 at the identity.
    out = vee * (angle / np.where(sine > 0.0, sine, 1.0))[:, None]
    near_pi = cosine < -0.9
    if np.any(near_pi):
        c = cosine[near_pi]
        Rn = R[near_pi]
        B = 0.5 * (Rn + np.swapaxes(Rn, 1, 2)) - c[:, None, None] * np.eye(3)
        k = np.argmax(np.diagonal(B, axis1=1, axis2=2), axis=1)
        rows = np.arange(k.size)
        axis = B[rows, :, k] / np.sqrt(B[rows, k, k] * (1.0 - c))[:, None]
        sign = np.where(np.einsum("ni,ni->n", axis, vee[near_pi]) < 0, -1.0, 1.0)
        out[near_pi] = axis * (sign * angle[near_pi])[:, None]
    return np.asarray(out, dtype=float)


def _left_jacobian_inverse(phi: FloatArray) -> FloatArray:
    """J_l^-1 of rotation vectors (N, 3): I - [phi]/2 + (1/t^2 - (1 + cos t)/(2 t sin t)) [phi]^2
    (Barfoot, "State Estimation for Robotics", 2017, ch. 7); J_r^-1(phi) = J_l^-1(-phi).
    Evaluated with ``[phi]^2 = phi phiᵀ - t² I``."""
    theta2 = np.sum(phi * phi, axis=1)
    theta = np.sqrt(theta2)
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    coefficient = np.where(
        small,
        1.0 / 12.0 + theta2 / 720.0,
        1.0 / t**2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t)),
    )[:, None, None]
    outer = phi[:, :, None] * phi[:, None, :]
    return np.asarray(
        (1.0 - coefficient * theta2[:, None, None]) * _EYE - 0.5 * skews(phi) + coefficient * outer
    )
