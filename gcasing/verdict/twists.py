"""The uncontrolled motion at a parallel singularity: the platform twists the rows resist not.

At an actuation or constraint singularity the normalised rows of the inverse Jacobian
(Eq. (28)) lose rank, and the twists reciprocal to every row (the null space of the rows
with direction and moment swapped) are motions the platform makes with every actuator
locked (the 3-UPU with its legs in the base plane, Fig. 1 (b) and (e): a vertical
translation and a rotation about a vertical axis). Each is written as a
:class:`gcasing.verdict.results.Twist`: a translation, a rotation about an axis, or a
screw motion with its pitch.
"""

from __future__ import annotations

import numpy as np

from gcasing._arrays import FloatArray, cross
from gcasing.verdict.lines import _REFERENCE, constraint_lines
from gcasing.verdict.results import Twist

__all__ = ["uncontrolled_twists"]


def uncontrolled_twists(
    matrix: FloatArray, tol: float, scale: float, origin: FloatArray
) -> tuple[Twist, ...]:
    """At a parallel singularity, a basis of the platform twists the normalised rows
    ``matrix`` (k, 6) do not resist, in world units (translations first, then rotations).

    The twists reciprocal to every row: null space of the rows with (s, m) swapped, of
    dimension 6 - rank; its basis prefers translations, then pure rotations.
    """
    padded = np.zeros((max(6, matrix.shape[0]), 6))
    padded[: matrix.shape[0]] = matrix
    swapped = np.hstack([padded[:, 3:], padded[:, :3]])
    _, sigma_all, vt = np.linalg.svd(swapped)
    nullity = max(1, int(np.sum(sigma_all <= tol * sigma_all[0])))
    null = vt[6 - nullity :]
    # In these coordinates a twist is (L ω, v at the platform point): translations are
    # the "couples" and rotations the "lines" of the same pitch algebra.
    basis = list(constraint_lines(null[None], 1.0, tol)[0][0]) if nullity > 1 else [null[0]]
    twists = []
    for t in basis:
        # An SVD's sign is arbitrary: each twist is signed like a constraint wrench,
        # positive along the fixed generic direction (docs/conventions.md).
        world = t.copy() if float(t @ _REFERENCE) >= 0 else -t
        world[:3] /= scale  # back to world units, moment about the world origin
        world[3:] += cross(origin, world[:3])
        twists.append(_twist_words(world, scale))
    return tuple(twists)


def _twist_words(twist: FloatArray, scale: float) -> Twist:
    omega, v = twist[:3], twist[3:]
    if np.linalg.norm(omega) * scale <= 1e-9 * np.linalg.norm(v):
        u = v / np.linalg.norm(v)
        return Twist(np.r_[np.zeros(3), u], u, None, float("inf"), f"translation along {_fmt(u)}")
    norm = float(np.linalg.norm(omega))
    unit = twist / norm
    u = unit[:3]
    h = float(u @ unit[3:])
    point = cross(u, unit[3:])  # axis point nearest the origin
    if abs(h) <= 1e-9 * scale:
        words = f"rotation about the axis through {_fmt(point)} along {_fmt(u)}"
    else:
        words = (
            f"screw motion (pitch {h:.6g}) about the axis through {_fmt(point)} along {_fmt(u)}"
        )
    return Twist(unit, u, point, h, words)


def _fmt(vector: FloatArray) -> str:
    return "(" + ", ".join(f"{x:.4g}" if abs(x) > 5e-13 else "0" for x in vector) + ")"
