"""Closed-form singular sets of reference robots, derived from their geometry alone.

Every function here is plain numpy written from the robot's geometry (the header
of its file in ``robots/``) and textbook screw theory; nothing of gcasing is
imported, so these are independent oracles for ``tests/test_singular_sets.py``.
Screws are ``(direction; moment)`` as in ``docs/conventions.md``; a *normalised*
wrench row has a unit direction (a unit moment for a couple) and its moment taken
about the platform reference point ``p`` and divided by a length scale ``L``, the
normalisation gcasing documents for its ``det``. The zero sets below do not depend
on that normalisation; only the comparisons of magnitudes do.

Robots and sources
------------------
- **3-UPU** (Tsai 1996; Kanaan et al., Sec. V.A): base joint centres ``A_i = a e_i``,
  platform joint centres ``B_i = p + b e_i``; first U axis ``w_i`` (tangent), second
  normal to ``w_i`` and to the leg, platform U axes parallel to these. Each leg
  transmits a force along the leg and a couple about ``n_i = w_i × u2_i``. Closed forms
  (with ``c = a − b``, ``ρ`` the horizontal distance of ``p`` from the axis):
  actuation ``(ŝ1 × ŝ2) · ŝ3 = (3√3/2) c² z / Π|d_i|`` (zero only at ``z = 0``), and
  constraint ``(n̂1 × n̂2) · n̂3 = −(3√3/2) z (c² − ρ²/4) / Π r_i``, zero on the
  cylinder ``ρ = 2|a − b|`` (any ``z``) and at ``z = 0``. Derivation in
  :func:`upu_constraint_triple`.
- **3-RPS** (Lee and Shah 1988; robots/3-rps.yaml): the parasitic motions solved by
  Newton from the leg constraint ``(B_i − O) · w_i = 0``, the 6×6 of the three leg
  forces and the three constraint forces through ``B_i`` along ``w_i``, and its roots
  along a tilt, bracketed on a sampling and bisected.
- **Gough–Stewart 6-UPS** (Fichter 1986; robots/gough-stewart.yaml): the 6×6 of the
  six leg lines; Fichter's locus ``rz = ±π/2`` with the platform level and centred.
- **Orthoglide** (Chablat and Wenger 2003; robots/orthoglide.yaml): each leg's
  link ``t_i`` from the carriage on its actuator line to ``p − e a_i`` has length
  ``L``, so the carriage is a root of a quadratic whose discriminant
  ``D_i = L² − |p|² + (p · a_i)²`` vanishes at the leg (serial) singularity
  (``t_i · a_i = 0``); the actuation forces run along the links and the constraint
  couples (normal to the fixed ``w_i``) block every rotation, so the parallel
  singularity is ``det[t̂_x; t̂_y; t̂_z] = 0``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

LEG_ANGLES = np.radians([0.0, 120.0, 240.0])
RADIAL = np.c_[np.cos(LEG_ANGLES), np.sin(LEG_ANGLES), np.zeros(3)]  # e_i
TANGENT = np.c_[-np.sin(LEG_ANGLES), np.cos(LEG_ANGLES), np.zeros(3)]  # w_i
Z = np.array([0.0, 0.0, 1.0])


def unit(vector: FloatArray) -> FloatArray:
    """``vector`` over its norm (rows of a 2-D array each over their norm)."""
    v = np.asarray(vector, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def rotation_zyx(rx: float, ry: float, rz: float) -> FloatArray:
    """``Rz(rz) Ry(ry) Rx(rx)``, the pose convention of ``docs/conventions.md``."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rot_x = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    rot_y = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rot_z = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rot_z @ rot_y @ rot_x


def force_rows(
    points: FloatArray, directions: FloatArray, origin: FloatArray, length_scale: float
) -> FloatArray:
    """Normalised rows of forces along ``directions`` through ``points``, shape (n, 6)."""
    s = unit(directions)
    return np.hstack([s, np.cross(np.asarray(points) - origin, s) / length_scale])


def couple_rows(axes: FloatArray) -> FloatArray:
    """Normalised rows of couples about ``axes``, shape (n, 6)."""
    return np.hstack([np.zeros((len(axes), 3)), unit(axes)])


def sigma_ratio(matrix: FloatArray) -> float:
    """σ_min / σ_max of a 6×6 matrix."""
    sigma = np.linalg.svd(matrix, compute_uv=False)
    return float(sigma[-1] / sigma[0])


def bracket_root(
    f: Callable[[float], float], lo: float, hi: float, samples: int = 400
) -> tuple[float, float]:
    """The first sign change of ``f`` on a uniform sampling of ``[lo, hi]``: a bracket."""
    ts = np.linspace(lo, hi, samples)
    values = [f(float(t)) for t in ts]
    for k in range(samples - 1):
        if values[k] == 0.0:
            return float(ts[k]), float(ts[k])
        if values[k] * values[k + 1] < 0:
            return float(ts[k]), float(ts[k + 1])
    raise ValueError("no sign change on the sampling")


def bisect(f: Callable[[float], float], lo: float, hi: float) -> float:
    """A root of ``f`` in the bracket ``[lo, hi]`` to the last bit (plain bisection)."""
    f_lo = f(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        f_mid = f(mid)
        if f_mid == 0.0:
            return mid
        if f_lo * f_mid < 0:
            hi = mid
        else:
            lo, f_lo = mid, f_mid
    return lo if abs(f(lo)) <= abs(f(hi)) else hi


def first_root(f: Callable[[float], float], lo: float, hi: float, samples: int = 400) -> float:
    """The first root of ``f`` on ``[lo, hi]`` (sampling, then bisection)."""
    a, b = bracket_root(f, lo, hi, samples)
    return a if a == b else bisect(f, a, b)


# --- 3-UPU ------------------------------------------------------------------------------


def upu_description(a: float, b: float, h: float) -> dict[str, Any]:
    """A Tsai 3-UPU description (the layout of robots/3-upu.yaml) for radii ``a``, ``b``.

    Base joint centres ``A_i = a e_i``, platform joint centres ``b e_i`` in the
    platform frame, home (reference) ``p = (0, 0, h)``. At home the leg direction is
    ``s_i = unit(B_i − A_i) = unit(−(a − b) e_i + h z)``, normal to ``w_i``, so the
    base U's second axis, normal to ``w_i`` and to the leg, is the unit vector
    ``w_i × s_i``; the platform U has the same two axes in the opposite order (the
    header of robots/3-upu.yaml).
    """
    legs = []
    for i in range(3):
        e, w = RADIAL[i], TANGENT[i]
        base = a * e
        top = b * e + h * Z
        s = unit(top - base)
        u2 = np.cross(w, s)
        k = i + 1
        legs.append(
            {
                "name": f"leg{k}",
                "joints": [
                    {
                        "name": f"U{k}b",
                        "type": "U",
                        "point": base.tolist(),
                        "axes": [w.tolist(), u2.tolist()],
                    },
                    {
                        "name": f"P{k}",
                        "type": "P",
                        "point": base.tolist(),
                        "axis": s.tolist(),
                        "actuated": True,
                    },
                    {
                        "name": f"U{k}p",
                        "type": "U",
                        "point": top.tolist(),
                        "axes": [u2.tolist(), w.tolist()],
                    },
                ],
                "attachment": (b * e).tolist(),
            }
        )
    return {
        "gcasing": 1,
        "name": f"3-UPU (Tsai), a = {a:g}, b = {b:g}",
        "source": "Tsai 1996; Kanaan et al., Sec. V.A, Fig. 4; dimensions of tests/oracles.py",
        "units": "m",
        "task": ["x", "y", "z"],
        "home": {"x": 0.0, "y": 0.0, "z": float(h)},
        "length_scale": float(max(a, b)),
        "legs": legs,
    }


def upu_legs(a: float, b: float, p: FloatArray) -> FloatArray:
    """Leg vectors ``d_i = B_i − A_i = p − (a − b) e_i`` (platform translated), shape (3, 3)."""
    return np.asarray(p, dtype=float) - (a - b) * RADIAL


def upu_constraint_axes(a: float, b: float, p: FloatArray) -> FloatArray:
    """The constraint couples' axes ``n_i = u1 × u2`` built from the U axes, shape (3, 3).

    ``u1 = w_i`` is fixed to the base; ``u2`` is normal to ``u1`` and to the leg,
    oriented as at home (``w_i × s_i``). A couple about ``n`` does no work on a
    rotation about ``u`` exactly when ``n · u = 0``; the leg's four revolute axes
    are ``u1`` and ``u2`` twice, and a couple does no work on the prismatic joint,
    so ``n_i ∝ u1 × u2`` is the leg's constraint couple (Sec. V.A).
    """
    s = unit(upu_legs(a, b, p))
    u2 = unit(np.cross(TANGENT, s))
    return np.asarray(np.cross(TANGENT, u2))


def upu_actuation_triple(a: float, b: float, p: FloatArray) -> float:
    """``(ŝ1 × ŝ2) · ŝ3`` in closed form: ``(3√3/2) (a − b)² z / Π|d_i|``.

    With ``q`` the horizontal part of ``p`` and ``c = a − b``, row ``i`` of
    ``det[d_i]`` is ``(q − c e_i, z)``; expanding along the third column gives
    ``z`` times twice the signed area of the triangle ``q − c e_i``, i.e.
    ``z c²`` times twice the area of the triangle of the ``e_i``, ``3√3/2``.
    """
    d = upu_legs(a, b, p)
    z = float(np.asarray(p)[2])
    return float(1.5 * np.sqrt(3.0) * (a - b) ** 2 * z / np.prod(np.linalg.norm(d, axis=1)))


def upu_constraint_triple(a: float, b: float, p: FloatArray) -> float:
    """``(n̂1 × n̂2) · n̂3`` in closed form, zero on the cylinder ``ρ = 2|a − b|``.

    Derivation: ``n_i = w × (w × ŝ) / |w × ŝ| = −ŝ⊥ / |ŝ⊥|``, with ``ŝ⊥`` the part of
    the leg direction normal to ``w_i``. For ``d_i = p − c e_i`` (``c = a − b``) that
    part is ``α_i e_i + z ẑ`` with ``α_i = p · e_i − c``, so
    ``(n̂1 × n̂2) · n̂3 = −det[α_i e_i + z ẑ] / Π r_i``, ``r_i = √(α_i² + z²)``.
    Expanding along the third column, with ``sin(t_j − t_i) = ±√3/2``:
    ``det = (√3/2) z (α1 α2 + α2 α3 + α3 α1)``. Since ``Σ α_i = −3c`` and
    ``Σ α_i² = 3ρ²/2 + 3c²``, the sum of products is ``3 (c² − ρ²/4)``:

    .. math:: (\\hat n_1 \\times \\hat n_2) \\cdot \\hat n_3
              = -\\frac{3\\sqrt 3}{2} \\frac{z (c^2 - \\rho^2/4)}{r_1 r_2 r_3}.
    """
    p = np.asarray(p, dtype=float)
    c = a - b
    alpha = RADIAL @ p - c
    z = float(p[2])
    rho2 = float(p[0] ** 2 + p[1] ** 2)
    r = np.sqrt(alpha**2 + z**2)
    return float(-1.5 * np.sqrt(3.0) * z * (c**2 - rho2 / 4.0) / np.prod(r))


def upu_cylinder_radius(a: float, b: float) -> float:
    """Radius of the constraint-singular cylinder: ``2 |a − b|``."""
    return 2.0 * abs(a - b)


def upu_matrix(a: float, b: float, p: FloatArray, length_scale: float) -> FloatArray:
    """The normalised 6×6 of the three constraint couples and the three leg forces.

    Built from the joint axes (not from the closed forms): its determinant is
    ``± actuation · constraint`` (block triangular: couples have no force part).
    """
    p = np.asarray(p, dtype=float)
    tops = p + b * RADIAL
    return np.vstack(
        [
            couple_rows(upu_constraint_axes(a, b, p)),
            force_rows(tops, upu_legs(a, b, p), p, length_scale),
        ]
    )


# --- 3-RPS ------------------------------------------------------------------------------

RPS_BASE_RADIUS = 0.30  # ra, robots/3-rps.yaml
RPS_PLATFORM_RADIUS = 0.15  # rb


def rps_parasitic(
    z: float,
    rx: float,
    ry: float,
    *,
    rb: float = RPS_PLATFORM_RADIUS,
) -> FloatArray:
    """The parasitic ``(x, y, rz)`` of a 3-RPS at task ``(z, rx, ry)`` (Newton, from 0).

    The revolute joint of leg ``i`` (axis ``w_i`` through ``A_i = ra e_i``) keeps the
    leg in the plane through ``A_i`` normal to ``w_i``, which passes through the
    origin (``e_i · w_i = 0``); so the sphere centre ``B_i = p + rb R e_i`` satisfies
    ``B_i · w_i = 0``: three equations in ``x, y, rz``, whose Jacobian has the
    columns ``w_i · x̂``, ``w_i · ŷ`` and ``w_i · (ẑ × rb R e_i)`` (``∂R/∂rz = [ẑ]× R``).
    The base radius does not enter.
    """
    u = np.zeros(3)
    for _ in range(100):
        x, y, rz = u
        arm = rb * (rotation_zyx(rx, ry, rz) @ RADIAL.T).T
        centres = np.array([x, y, z]) + arm
        f = np.einsum("ij,ij->i", centres, TANGENT)
        jacobian = np.c_[
            TANGENT[:, 0], TANGENT[:, 1], np.einsum("ij,ij->i", np.cross(Z, arm), TANGENT)
        ]
        step = np.linalg.solve(jacobian, -f)
        u = u + step
        if np.max(np.abs(step)) <= 1e-15:
            break
    return u


def rps_pose(z: float, rx: float, ry: float) -> FloatArray:
    """The full pose ``(x, y, z, rx, ry, rz)`` of the 3-RPS at task ``(z, rx, ry)``."""
    x, y, rz = rps_parasitic(z, rx, ry)
    return np.array([x, y, z, rx, ry, rz])


def rps_matrix(z: float, rx: float, ry: float, length_scale: float = 1.0) -> FloatArray:
    """The normalised 6×6 of a 3-RPS: constraint forces, then leg forces.

    Leg ``i`` transmits, with its actuator locked, the force through ``B_i`` along
    ``w_i`` (it meets the S centre, is parallel to the R axis and normal to the
    leg), and, through the actuator, the force along the leg ``A_i B_i`` (it meets
    the R axis at ``A_i`` and the S centre).
    """
    x, y, rz = rps_parasitic(z, rx, ry)
    p = np.array([x, y, z])
    centres = p + RPS_PLATFORM_RADIUS * (rotation_zyx(rx, ry, rz) @ RADIAL.T).T
    legs = centres - RPS_BASE_RADIUS * RADIAL
    return np.vstack(
        [
            force_rows(centres, TANGENT, p, length_scale),
            force_rows(centres, legs, p, length_scale),
        ]
    )


def rps_det(z: float, rx: float, ry: float) -> float:
    """``det`` of :func:`rps_matrix` (length scale 1)."""
    return float(np.linalg.det(rps_matrix(z, rx, ry)))


def rps_singular_tilt(z: float, azimuth: float, t_max: float = 1.6) -> float:
    """The smallest tilt ``t > 0`` with ``(rx, ry) = t (cos φ, sin φ)`` where the 6×6 is singular.

    The determinant is sampled on ``[0, t_max]`` (400 points) and the first sign change
    bisected to the last bit.
    """

    def f(t: float) -> float:
        return rps_det(z, t * np.cos(azimuth), t * np.sin(azimuth))

    return first_root(f, 0.0, t_max)


# --- Gough–Stewart ----------------------------------------------------------------------

GS_BASE_RADIUS = 0.50  # rb, robots/gough-stewart.yaml
GS_PLATFORM_RADIUS = 0.30  # rp
GS_BASE_HALF_ANGLE = np.radians(15.0)  # ab
GS_PLATFORM_HALF_ANGLE = np.radians(15.0)  # ap


def gough_stewart_joints() -> tuple[FloatArray, FloatArray]:
    """Base joint centres ``A_j`` (world) and platform joint centres ``b_j`` (platform frame).

    Leg ``2k+1`` joins base angle ``120k − ab`` to platform angle ``120k − (60 − ap)``,
    leg ``2k+2`` joins ``120k + ab`` to ``120k + (60 − ap)`` (the header of
    robots/gough-stewart.yaml).
    """
    base, top = [], []
    for k in range(3):
        centre = np.radians(120.0 * k)
        for sign in (-1.0, 1.0):
            beta = centre + sign * GS_BASE_HALF_ANGLE
            gamma = centre + sign * (np.radians(60.0) - GS_PLATFORM_HALF_ANGLE)
            base.append(GS_BASE_RADIUS * np.array([np.cos(beta), np.sin(beta), 0.0]))
            top.append(GS_PLATFORM_RADIUS * np.array([np.cos(gamma), np.sin(gamma), 0.0]))
    return np.array(base), np.array(top)


def gough_stewart_matrix(pose: FloatArray, length_scale: float = 1.0) -> FloatArray:
    """The normalised 6×6 of the six leg lines (force along ``A_j B_j`` through ``B_j``).

    A UPS leg's joint screws span all six dimensions except the one wrench
    reciprocal to them all: the force along the leg, which meets the U centre and the
    S centre and is normal to nothing but the prismatic joint.
    """
    pose = np.asarray(pose, dtype=float)
    base, top = gough_stewart_joints()
    p = pose[:3]
    centres = p + (rotation_zyx(*pose[3:]) @ top.T).T
    return force_rows(centres, centres - base, p, length_scale)


def gough_stewart_det(pose: FloatArray, length_scale: float = 1.0) -> float:
    return float(np.linalg.det(gough_stewart_matrix(pose, length_scale)))


def gough_stewart_singular_rz(pose: FloatArray, lo: float, hi: float) -> float:
    """The rotation ``rz`` in ``[lo, hi]`` where the leg lines become dependent, others fixed."""
    base = np.asarray(pose, dtype=float).copy()

    def f(rz: float) -> float:
        base[5] = rz
        return gough_stewart_det(base)

    return first_root(f, lo, hi)


# --- Orthoglide -------------------------------------------------------------------------

ORTHOGLIDE_LINK = 0.31  # L, robots/orthoglide.yaml
ORTHOGLIDE_OFFSET = 0.05  # e
ORTHOGLIDE_ACTUATORS = np.eye(3)  # a_x, a_y, a_z


def orthoglide_discriminants(p: FloatArray) -> FloatArray:
    """``D_i = L² − |p|² + (p · a_i)²``, shape (3,): leg ``i`` is serial-singular at ``D_i = 0``.

    Leg ``i``'s carriage moves on the line through the origin along ``a_i`` (at
    ``q_i a_i``), its platform joint is at ``B_i = p − e a_i`` and the link
    ``t_i = B_i − q_i a_i`` has length ``L``: ``(p · a_i − e − q_i)² + |p|² − (p · a_i)² = L²``,
    a quadratic in ``q_i`` with the two roots ``q_i = p · a_i − e ∓ √D_i``.
    """
    p = np.asarray(p, dtype=float)
    return np.asarray(ORTHOGLIDE_LINK**2 - p @ p + (ORTHOGLIDE_ACTUATORS @ p) ** 2)


def orthoglide_carriages(p: FloatArray) -> FloatArray:
    """The carriage positions ``q_i`` on the home branch (``q = −(e + L)`` at ``p = 0``)."""
    p = np.asarray(p, dtype=float)
    return np.asarray(
        ORTHOGLIDE_ACTUATORS @ p
        - ORTHOGLIDE_OFFSET
        - np.sqrt(np.maximum(orthoglide_discriminants(p), 0.0))
    )


def orthoglide_links(p: FloatArray) -> FloatArray:
    """The links ``t_i = (p − (p · a_i) a_i) + √D_i a_i``, shape (3, 3), each of length L."""
    p = np.asarray(p, dtype=float)
    along = ORTHOGLIDE_ACTUATORS @ p
    roots = np.sqrt(np.maximum(orthoglide_discriminants(p), 0.0))
    return np.asarray(
        p - along[:, None] * ORTHOGLIDE_ACTUATORS + roots[:, None] * ORTHOGLIDE_ACTUATORS
    )


def orthoglide_leg_condition(p: FloatArray) -> FloatArray:
    """``t̂_i · a_i = √D_i / L`` per leg: zero at the leg's serial singularity."""
    return np.asarray(np.sqrt(np.maximum(orthoglide_discriminants(p), 0.0)) / ORTHOGLIDE_LINK)


def orthoglide_actuation_triple(p: FloatArray) -> float:
    """``det[t̂_x; t̂_y; t̂_z]``: the actuation forces run along the links.

    Each P-R-Pa-R leg also applies two couples normal to its fixed R axis ``w_i``
    (``w_x = ŷ, w_y = ẑ, w_z = x̂``); together they block every rotation, so the
    parallel singularity is where the three link directions are coplanar.
    """
    return float(np.linalg.det(unit(orthoglide_links(p))))


def orthoglide_singular_distance(direction: FloatArray, s_max: float) -> float:
    """The first ``s > 0`` where ``p = s u`` (``u`` unit) is a parallel singularity."""
    u = unit(np.asarray(direction, dtype=float))
    return first_root(lambda s: orthoglide_actuation_triple(s * u), 0.0, s_max)
