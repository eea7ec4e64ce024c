"""Closed-form kinematics of the working-mode robots of ``tests/data/modes/``, per mode.

Plain numpy written from each robot's geometry (the header of its file); nothing of
gcasing is imported, so these are independent oracles for
``tests/test_modes_acceptance.py``. For each robot: the inverse kinematics in a given
working mode (a label per leg) and in all of them, Chablat and Wenger's Jacobians
("Working modes and aspects in fully parallel manipulators", ICRA 1998: the velocity
equation ``A t + B q̇ = 0``, ``t`` the platform twist, ``q̇`` the actuated rates) with
``det A`` (zero at an actuation, "type 2", singularity) and the diagonal ``B`` (zero
at a leg's serial singularity; its sign is the leg's working mode), the closed-form
singular sets, and the five-bar's forward kinematics (its two assembly modes).

Working-mode labels are gcasing's (issue #24): ``elbow+``/``elbow-`` for the RRR and RR
legs (the sign of ``det[u, v, w]`` of a spherical leg's three axes, of
``z · ((B − A) × (C − B))`` of a planar leg's joint points A, B and end point C),
``length+``/``length-`` for the 3-RPR's legs (the sign of the leg's signed length).
Actuated joint values are, as in gcasing, displacements from the reference
configuration (angles wrapped to (−π, π]).

Robots and derivations
----------------------
- **Spherical 3-RRR, coaxial motors** (``spherical-3rrr.yaml``; Gosselin and Angeles
  1989, Bonev and Gosselin 2006 with β1 = 0): every axis through the centre O; motor
  axis ``u = z``; the intermediate axis ``v(θ) = (sin α1 cos θ, sin α1 sin θ, cos α1)``
  (θ its azimuth, the motor angle plus the reference's); the platform axis ``w_i = R
  w_i⁰``. The leg closes where ``v · w = cos α2``: with ``w = (ρ cos φ, ρ sin φ, w_z)``,
  ``sin α1 ρ cos(θ − φ) = cos α2 − cos α1 w_z``, so ``θ = φ ∓ δ``,
  ``δ = acos((cos α2 − cos α1 w_z) / (sin α1 ρ))``, and
  ``det[u, v, w] = sin α1 ρ sin(φ − θ)``: ``θ = φ − σ δ`` is the mode of sign σ.
  Differentiating ``v · w = cos α2`` with ``v̇ = θ̇ u × v``, ``ẇ = ω × w``:
  ``(w × v) · ω + det[u, v, w] θ̇ = 0``, so ``A`` has rows ``(w_i × v_i)ᵀ`` and
  ``B = diag(det[u, v_i, w_i])``.
- **Planar 3-RPR** (``planar-3rpr.yaml``; Sefrioui and Gosselin 1995): ``B_i = p +
  Rz(φ) b_i``, ``d_i = B_i − A_i = s_i e_i`` with the signed length ``s_i = σ |d_i|``.
  From ``|d_i|² = s_i²``: ``d_i · (ṗ + φ̇ z × r_i) − s_i ṡ_i = 0`` (``r_i = B_i − p``),
  so ``A`` has rows ``(d_x, d_y, (r_i × d_i)_z)`` and ``B = −diag(s_i)``. ``det A`` is
  the determinant of the three leg lines in homogeneous coordinates ``l_i = (A_i, 1) ×
  (B_i, 1)`` (the map between them has determinant 1): zero where the lines are
  concurrent or parallel.
- **Five-bar** (``five-bar.yaml``; Bourbonnais, Bigras and Bonev 2015 for the
  architecture): leg i is ``A_i → B_i`` (proximal length ``l_p``) ``→ P`` (distal
  ``l_d``). With ``e = (P − A)/|P − A|``, ``n = z × e`` and ``c = (l_p² − l_d² +
  |P − A|²)/(2 |P − A|)``, ``B = A + c e − σ √(l_p² − c²) n`` is the elbow of sign σ
  (``z · ((B − A) × (P − B)) = −(±h)|P − A|``). From ``|P − B_i|² = l_d²``:
  ``(P − B_i) · Ṗ − z · ((B_i − A_i) × (P − B_i)) θ̇_i = 0``, so ``A`` has rows
  ``(P − B_i)ᵀ`` (zero determinant: P on the line B1 B2) and
  ``B = −diag(z · ((B_i − A_i) × (P − B_i)))`` (zero: A_i, B_i, P aligned). Forward
  kinematics: P on the circles of radii ``l_d`` about B1 and B2, ``P = B1 + a ê + τ h
  n̂`` (``ê`` from B1 to B2); ``τ`` is the sign of ``z · ((P − B1) × (P − B2))``: the
  two assembly modes, separated by the type-2 singularity.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Modes = tuple[str, ...]

Z = np.array([0.0, 0.0, 1.0])
SIGN = {"elbow+": 1.0, "elbow-": -1.0, "length+": 1.0, "length-": -1.0}
ELBOWS = ("elbow+", "elbow-")
LENGTHS = ("length+", "length-")


def wrap(angle: FloatArray | float) -> FloatArray:
    """Angles in (−π, π]."""
    a = np.asarray(angle, dtype=float)
    return np.asarray(np.pi - (np.pi - a) % (2.0 * np.pi))


def unit(vector: FloatArray) -> FloatArray:
    v = np.asarray(vector, dtype=float)
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def rotation_zyx(rx: float, ry: float, rz: float) -> FloatArray:
    """``Rz(rz) Ry(ry) Rx(rx)``, the pose convention of ``docs/conventions.md``."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    rot_x = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    rot_y = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rot_z = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(rot_z @ rot_y @ rot_x)


def rotation_about(axis: FloatArray, angle: float) -> FloatArray:
    """Rodrigues: the rotation by ``angle`` about the unit ``axis``."""
    k = unit(axis)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K)


def all_modes(labels: Sequence[str], legs: int) -> list[Modes]:
    """Every combination of one label per leg (``2**legs`` working modes)."""
    return [tuple(m) for m in itertools.product(labels, repeat=legs)]


def cross2(a: FloatArray, b: FloatArray) -> FloatArray:
    """The z component of the cross product of planar vectors (..., 2)."""
    return np.asarray(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


def normalised_matrix(constraint: FloatArray, actuation: FloatArray) -> FloatArray:
    """The 6×6 gcasing judges (docs/conventions.md): an orthonormal basis of the
    constraint rows (whose span is what counts), then the actuation rows, each already
    normalised (unit direction, moment about the platform point over the length scale)."""
    q, _ = np.linalg.qr(np.asarray(constraint, dtype=float).T)
    return np.vstack([q.T, actuation])


def sigma_ratio(matrix: FloatArray) -> float:
    sigma = np.linalg.svd(matrix, compute_uv=False)
    return float(sigma[-1] / sigma[0])


# --- spherical 3-RRR, coaxial motors -----------------------------------------------------


@dataclass(frozen=True)
class SphGeometry:
    """A spherical 3-RRR with coaxial motors (``u = z``): per leg the link angles
    ``alpha1`` (u to v) and ``alpha2`` (v to w), each (3,), the platform axes ``w_i⁰``
    (3, 3, unit, platform frame = world at the reference) and the working mode each leg
    is in at the reference."""

    alpha1: FloatArray
    alpha2: FloatArray
    platform_axes: FloatArray
    reference_modes: Modes

    def cosines(self, rotation: FloatArray) -> FloatArray:
        """``cos δ_i`` (3,) of the platform at ``rotation``: the leg reaches it where it is
        in [−1, 1]."""
        w = self.platform_axes @ np.asarray(rotation).T
        rho = np.hypot(w[:, 0], w[:, 1])
        return np.asarray(
            (np.cos(self.alpha2) - np.cos(self.alpha1) * w[:, 2]) / (np.sin(self.alpha1) * rho)
        )

    def azimuths(self, rotation: FloatArray, modes: Modes) -> FloatArray:
        """The azimuths θ_i of the intermediate axes in ``modes``: ``θ = φ − σ δ``."""
        w = self.platform_axes @ np.asarray(rotation).T
        phi = np.arctan2(w[:, 1], w[:, 0])
        delta = np.arccos(np.clip(self.cosines(rotation), -1.0, 1.0))
        return np.asarray(phi - np.array([SIGN[m] for m in modes]) * delta)

    @property
    def theta_ref(self) -> FloatArray:
        """The azimuths of the ``v_i`` at the reference."""
        return self.azimuths(np.eye(3), self.reference_modes)

    def intermediate(self, theta: FloatArray) -> FloatArray:
        """``v_i(θ_i) = (sin α1 cos θ, sin α1 sin θ, cos α1)``, shape (3, 3)."""
        t = np.asarray(theta, dtype=float)
        s1, c1 = np.sin(self.alpha1), np.cos(self.alpha1)
        return np.stack([s1 * np.cos(t), s1 * np.sin(t), c1 * np.ones_like(t)], axis=-1)


SPH_ALPHA1 = np.radians(60.0)  # u to v
SPH_ALPHA2 = np.radians(85.0)  # v to w
SPH_BETA2 = np.radians(100.0)  # platform axes from the platform z axis
SPH_R = 0.1  # joint points written at this distance from O: the length scale
SPH_AZIMUTHS = np.radians([0.0, 120.0, 240.0])
SPH_PLATFORM_AXES = np.c_[
    np.sin(SPH_BETA2) * np.cos(SPH_AZIMUTHS),
    np.sin(SPH_BETA2) * np.sin(SPH_AZIMUTHS),
    np.full(3, np.cos(SPH_BETA2)),
]  # w_i⁰, platform frame (world at the reference)
SPH_REFERENCE_MODES: Modes = ("elbow-",) * 3  # θ = φ + δ: det[u, v, w] < 0
SPH = SphGeometry(
    np.full(3, SPH_ALPHA1), np.full(3, SPH_ALPHA2), SPH_PLATFORM_AXES, SPH_REFERENCE_MODES
)
"""The geometry of ``spherical-3rrr.yaml``."""
SPH_DELTA_REF = float(
    np.arccos(
        (np.cos(SPH_ALPHA2) - np.cos(SPH_ALPHA1) * np.cos(SPH_BETA2))
        / (np.sin(SPH_ALPHA1) * np.sin(SPH_BETA2))
    )
)
SPH_THETA_REF = SPH_AZIMUTHS + SPH_DELTA_REF  # azimuth of v_i at the reference


def sph_intermediate(theta: FloatArray, geometry: SphGeometry = SPH) -> FloatArray:
    """``v(θ)``, the intermediate axes of azimuths θ (3,), shape (3, 3)."""
    return geometry.intermediate(theta)


def sph_platform_axes(rotation: FloatArray, geometry: SphGeometry = SPH) -> FloatArray:
    """``w_i = R w_i⁰``, shape (3, 3)."""
    return np.asarray(geometry.platform_axes @ np.asarray(rotation).T)


def sph_cosines(rotation: FloatArray, geometry: SphGeometry = SPH) -> FloatArray:
    return geometry.cosines(rotation)


def sph_reachable(rotation: FloatArray, margin: float = 0.0, geometry: SphGeometry = SPH) -> bool:
    return bool(np.all(np.abs(geometry.cosines(rotation)) <= 1.0 - margin))


def sph_azimuths(rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH) -> FloatArray:
    return geometry.azimuths(rotation, modes)


def sph_actuators(rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH) -> FloatArray:
    """The motor angles (relative to the reference) of the platform at ``rotation``."""
    return wrap(geometry.azimuths(rotation, modes) - geometry.theta_ref)


def sph_axes(
    rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``u_i``, ``v_i``, ``w_i`` (each (3, 3)) of the legs in ``modes``."""
    v = geometry.intermediate(geometry.azimuths(rotation, modes))
    return np.tile(Z, (3, 1)), v, sph_platform_axes(rotation, geometry)


def sph_mode_of(rotation: FloatArray, motors: FloatArray, geometry: SphGeometry = SPH) -> Modes:
    """The working mode of each leg with its motor at ``motors`` (relative): the sign
    of ``det[u, v, w]`` of its axes."""
    v = geometry.intermediate(geometry.theta_ref + np.asarray(motors))
    w = sph_platform_axes(rotation, geometry)
    triple = np.einsum("ij,ij->i", np.tile(Z, (3, 1)), np.cross(v, w))
    return tuple("elbow+" if t > 0 else "elbow-" for t in triple)


def sph_jacobians(
    rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH
) -> tuple[FloatArray, FloatArray]:
    """Chablat and Wenger's ``A`` (rows ``w_i × v_i``) and ``B = diag(det[u, v_i, w_i])``:
    ``A ω + B θ̇ = 0``."""
    u, v, w = sph_axes(rotation, modes, geometry)
    return np.cross(w, v), np.diag(np.einsum("ij,ij->i", u, np.cross(v, w)))


def sph_serial(rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH) -> FloatArray:
    """``det[u_i, v_i, w_i]`` per leg, (3,): zero at leg i's serial singularity."""
    u, v, w = sph_axes(rotation, modes, geometry)
    return np.asarray(np.einsum("ij,ij->i", u, np.cross(v, w)))


def sph_type2(rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH) -> float:
    """``det[ŵ_i × v_i / |w_i × v_i|]``: zero at an actuation singularity."""
    _, v, w = sph_axes(rotation, modes, geometry)
    return float(np.linalg.det(unit(np.cross(w, v))))


def sph_matrix(rotation: FloatArray, modes: Modes, geometry: SphGeometry = SPH) -> FloatArray:
    """The normalised 6×6: each leg's constraint forces through O (a 3-system, the same
    for every leg), and its actuation couple about ``v_i × w_i`` (reciprocal to the
    rotations about ``v_i`` and ``w_i`` through O)."""
    _, v, w = sph_axes(rotation, modes, geometry)
    forces = np.hstack([np.eye(3), np.zeros((3, 3))])
    couples = np.hstack([np.zeros((3, 3)), unit(np.cross(v, w))])
    return normalised_matrix(forces, couples)


def sph_description(geometry: SphGeometry, modes: Modes | None = None) -> dict[str, Any]:
    """An explicit gcasing description of the coaxial spherical 3-RRR ``geometry`` (the
    layout of ``spherical-3rrr.yaml``: joint points on the axes at ``SPH_R`` from O, the
    v_i of the reference modes, rigid end, ``motion: spherical``), each leg in ``modes``
    when given."""
    v = geometry.intermediate(geometry.theta_ref)
    legs = []
    for i in range(3):
        w = geometry.platform_axes[i]
        k = i + 1
        leg: dict[str, Any] = {
            "name": f"leg{k}",
            "joints": [
                {
                    "name": f"M{k}",
                    "type": "R",
                    "point": (SPH_R * Z).tolist(),
                    "axis": Z.tolist(),
                    "actuated": True,
                },
                {
                    "name": f"V{k}",
                    "type": "R",
                    "point": (SPH_R * v[i]).tolist(),
                    "axis": v[i].tolist(),
                },
                {"name": f"W{k}", "type": "R", "point": (SPH_R * w).tolist(), "axis": w.tolist()},
            ],
            "attachment": (SPH_R * w).tolist(),
        }
        if modes is not None:
            leg["mode"] = modes[i]
        legs.append(leg)
    return {
        "gcasing": 1,
        "name": "spherical 3-RRR, coaxial motors (random geometry)",
        "source": "tests/mode_oracles.py, sph_description",
        "units": "m",
        "task": ["rx", "ry", "rz"],
        "home": {"rx": 0.0, "ry": 0.0, "rz": 0.0},
        "motion": "spherical",
        "legs": legs,
    }


def random_sph(rng: np.random.Generator) -> SphGeometry:
    """A random coaxial spherical 3-RRR: link angles in [40°, 100°] per leg, platform axes
    at random azimuths and polar angles in [60°, 120°], random reference modes; drawn
    again until every leg reaches the reference with |cos δ| ≤ 0.8."""
    while True:
        alpha1 = np.radians(rng.uniform(40.0, 100.0, 3))
        alpha2 = np.radians(rng.uniform(40.0, 100.0, 3))
        azimuth = rng.uniform(-np.pi, np.pi, 3)
        polar = np.radians(rng.uniform(60.0, 120.0, 3))
        axes = np.c_[
            np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)
        ]
        modes = tuple(str(m) for m in rng.choice(ELBOWS, 3))
        geometry = SphGeometry(alpha1, alpha2, axes, modes)
        if np.all(np.abs(geometry.cosines(np.eye(3))) <= 0.8):
            return geometry


# --- planar 3-RPR -----------------------------------------------------------------------


def rot2(phi: float) -> FloatArray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class RprGeometry:
    """A planar 3-RPR: base pivots ``A_i`` (3, 2), platform pivots ``b_i`` (3, 2) in the
    platform frame, and the home (reference) pose ``(x, y, φ)``."""

    base: FloatArray
    platform: FloatArray
    home: FloatArray

    def pivots(self, pose: FloatArray) -> FloatArray:
        """``B_i = p + Rz(φ) b_i``, shape (3, 2), at ``pose = (x, y, φ)``."""
        x, y, phi = np.asarray(pose, dtype=float)
        return np.asarray(np.array([x, y]) + self.platform @ rot2(phi).T)

    @property
    def length_ref(self) -> FloatArray:
        """The leg lengths at the reference, ``|B_i − A_i|``."""
        return np.asarray(np.linalg.norm(self.pivots(self.home) - self.base, axis=1))

    @property
    def length_scale(self) -> float:
        """The default length scale (docs/robot-format.md): the largest distance from
        the reference platform point to a joint point (A_i or B_i) or attachment (b_i)."""
        points = np.vstack([self.base, self.pivots(self.home)])
        return float(
            max(
                np.max(np.linalg.norm(points - self.home[:2], axis=1)),
                np.max(np.linalg.norm(self.platform, axis=1)),
            )
        )


RPR = RprGeometry(
    base=np.array([[0.0, 0.0], [0.50, 0.05], [0.15, 0.45]]),
    platform=np.array([[-0.08, -0.05], [0.12, -0.03], [0.01, 0.10]]),
    home=np.array([0.22, 0.17, 0.3]),
)
"""The geometry of ``planar-3rpr.yaml``."""
RPR_BASE, RPR_PLATFORM, RPR_HOME = RPR.base, RPR.platform, RPR.home
RPR_LENGTH_REF = RPR.length_ref
RPR_LENGTH_SCALE = RPR.length_scale
RPR_REFERENCE_MODES: Modes = ("length+",) * 3


def rpr_pivots(pose: FloatArray, geometry: RprGeometry = RPR) -> FloatArray:
    return geometry.pivots(pose)


def rpr_lengths(pose: FloatArray, modes: Modes, geometry: RprGeometry = RPR) -> FloatArray:
    """The signed leg lengths ``s_i = σ_i |B_i − A_i|``."""
    sigma = np.array([SIGN[m] for m in modes])
    return np.asarray(sigma * np.linalg.norm(geometry.pivots(pose) - geometry.base, axis=1))


def rpr_actuators(pose: FloatArray, modes: Modes, geometry: RprGeometry = RPR) -> FloatArray:
    """The slider values (relative to the reference): ``s_i − |B_i − A_i|_ref``."""
    return np.asarray(rpr_lengths(pose, modes, geometry) - geometry.length_ref)


def rpr_jacobians(
    pose: FloatArray, modes: Modes, geometry: RprGeometry = RPR
) -> tuple[FloatArray, FloatArray]:
    """``A`` (rows ``(d_x, d_y, (r_i × d_i)_z)``) and ``B = −diag(s_i)``: ``A t + B ṡ = 0``
    with ``t = (ẋ, ẏ, φ̇)``."""
    pivots = geometry.pivots(pose)
    d = pivots - geometry.base
    r = pivots - np.asarray(pose, dtype=float)[:2]
    return np.c_[d, cross2(r, d)], -np.diag(rpr_lengths(pose, modes, geometry))


def rpr_lines(pose: FloatArray, geometry: RprGeometry = RPR) -> FloatArray:
    """The leg lines in homogeneous coordinates, ``(A_i, 1) × (B_i, 1)``, shape (3, 3)."""
    ones = np.ones((3, 1))
    return np.cross(np.hstack([geometry.base, ones]), np.hstack([geometry.pivots(pose), ones]))


def rpr_concurrency(pose: FloatArray, geometry: RprGeometry = RPR) -> float:
    """``det[l̂_1; l̂_2; l̂_3]`` of the leg lines with unit normals: zero where the three
    are concurrent (or parallel: they meet at infinity)."""
    lines = rpr_lines(pose, geometry)
    return float(np.linalg.det(lines / np.linalg.norm(lines[:, :2], axis=1, keepdims=True)))


def rpr_matrix(
    pose: FloatArray, modes: Modes, length_scale: float, geometry: RprGeometry = RPR
) -> FloatArray:
    """The normalised 6×6: the constraint wrenches of a planar leg (a force along z and
    the couples about x and y, the same for every leg), and each leg's actuation force
    along ``e_i = d_i / s_i`` through ``B_i`` (moment about the platform point over
    ``length_scale``)."""
    pivots = geometry.pivots(pose)
    e = (pivots - geometry.base) / rpr_lengths(pose, modes, geometry)[:, None]
    r = pivots - np.asarray(pose, dtype=float)[:2]
    constraint = np.zeros((3, 6))
    constraint[0, 2] = constraint[1, 3] = constraint[2, 4] = 1.0
    actuation = np.zeros((3, 6))
    actuation[:, :2] = e
    actuation[:, 5] = cross2(r, e) / length_scale
    return normalised_matrix(constraint, actuation)


def rpr_description(geometry: RprGeometry, modes: Modes | None = None) -> dict[str, Any]:
    """An explicit gcasing description of the 3-RPR ``geometry`` (the layout of
    ``planar-3rpr.yaml``: R at A_i, the slider along A_i → B_i at home, R at B_i, rigid
    end at b_i, ``motion: planar``), each leg in ``modes`` when given."""
    pivots = geometry.pivots(geometry.home)
    legs = []
    for i in range(3):
        a, b = np.r_[geometry.base[i], 0.0], np.r_[pivots[i], 0.0]
        k = i + 1
        leg: dict[str, Any] = {
            "name": f"leg{k}",
            "joints": [
                {"name": f"R{k}", "type": "R", "point": a.tolist(), "axis": Z.tolist()},
                {
                    "name": f"P{k}",
                    "type": "P",
                    "point": a.tolist(),
                    "axis": unit(b - a).tolist(),
                    "actuated": True,
                },
                {"name": f"S{k}", "type": "R", "point": b.tolist(), "axis": Z.tolist()},
            ],
            "attachment": [*geometry.platform[i].tolist(), 0.0],
        }
        if modes is not None:
            leg["mode"] = modes[i]
        legs.append(leg)
    x, y, phi = (float(v) for v in geometry.home)
    return {
        "gcasing": 1,
        "name": "planar 3-RPR (random geometry)",
        "source": "tests/mode_oracles.py, rpr_description",
        "units": "m",
        "task": ["x", "y", "rz"],
        "home": {"x": x, "y": y, "rz": phi},
        "motion": "planar",
        "legs": legs,
    }


def random_rpr(rng: np.random.Generator) -> RprGeometry:
    """A random generic 3-RPR: base pivots in a 0.6 m square, platform pivots within 0.15 m
    of its point, home at a random pose inside the base triangle's box."""
    base = rng.uniform(-0.3, 0.3, (3, 2))
    platform = rng.uniform(-0.15, 0.15, (3, 2))
    home = np.r_[rng.uniform(-0.1, 0.1, 2), rng.uniform(-np.pi, np.pi)]
    return RprGeometry(base, platform, home)


# --- five-bar ---------------------------------------------------------------------------

FB_BASE = np.array([[0.0, 0.0], [0.25, 0.0]])  # A1, A2
FB_PROXIMAL = np.array([0.20, 0.18])  # |A_i B_i|
FB_DISTAL = np.array([0.28, 0.26])  # |B_i P|
FB_HOME = np.array([0.10, 0.30])  # P at the reference
FB_REFERENCE_MODES: Modes = ("elbow-", "elbow+")  # B1 left of A1 -> P, B2 right of A2 -> P


def fb_discriminants(point: FloatArray) -> FloatArray:
    """``l_p² − c_i²`` per leg (2,): leg i reaches P where it is ≥ 0."""
    p = np.asarray(point, dtype=float)
    d = np.linalg.norm(p - FB_BASE, axis=1)
    c = (FB_PROXIMAL**2 - FB_DISTAL**2 + d**2) / (2.0 * d)
    return np.asarray(FB_PROXIMAL**2 - c**2)


def fb_reachable(point: FloatArray, margin: float = 0.0) -> bool:
    return bool(np.all(fb_discriminants(point) >= margin * FB_PROXIMAL**2))


def fb_elbows(point: FloatArray, modes: Modes) -> FloatArray:
    """The elbows ``B_i = A_i + c e − σ h n``, shape (2, 2), of the legs in ``modes``."""
    p = np.asarray(point, dtype=float)
    out = np.zeros((2, 2))
    for i in range(2):
        d = float(np.linalg.norm(p - FB_BASE[i]))
        e = (p - FB_BASE[i]) / d
        n = np.array([-e[1], e[0]])
        c = (FB_PROXIMAL[i] ** 2 - FB_DISTAL[i] ** 2 + d**2) / (2.0 * d)
        h = np.sqrt(max(FB_PROXIMAL[i] ** 2 - c**2, 0.0))
        out[i] = FB_BASE[i] + c * e - SIGN[modes[i]] * h * n
    return out


FB_ANGLE_REF = np.arctan2(*(fb_elbows(FB_HOME, FB_REFERENCE_MODES) - FB_BASE).T[::-1])
FB_LENGTH_SCALE = float(np.max(np.linalg.norm(FB_BASE - FB_HOME, axis=1)))
"""The default length scale: the farthest joint point from P at the reference (A2)."""


def fb_actuators(point: FloatArray, modes: Modes) -> FloatArray:
    """The motor angles (relative to the reference) that put the end point at ``point``."""
    b = fb_elbows(point, modes) - FB_BASE
    return wrap(np.arctan2(b[:, 1], b[:, 0]) - FB_ANGLE_REF)


def fb_mode_of(point: FloatArray, motors: FloatArray) -> Modes:
    """Each leg's elbow with its motor at ``motors``: the sign of
    ``z · ((B − A) × (P − B))``."""
    angle = FB_ANGLE_REF + np.asarray(motors, dtype=float)
    b = FB_BASE + FB_PROXIMAL[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    side = cross2(b - FB_BASE, np.asarray(point) - b)
    return tuple("elbow+" if s > 0 else "elbow-" for s in side)


def fb_forward(motors: FloatArray) -> dict[str, FloatArray]:
    """The end points the motors at ``motors`` (relative) reach: the intersections of
    the circles of radii ``l_d`` about B1 and B2, by assembly mode (``assembly+`` where
    ``z · ((P − B1) × (P − B2)) > 0``); empty where the circles do not meet."""
    angle = FB_ANGLE_REF + np.asarray(motors, dtype=float)
    b = FB_BASE + FB_PROXIMAL[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    gap = float(np.linalg.norm(b[1] - b[0]))
    a = (FB_DISTAL[0] ** 2 - FB_DISTAL[1] ** 2 + gap**2) / (2.0 * gap)
    h2 = FB_DISTAL[0] ** 2 - a**2
    if h2 < 0:
        return {}
    e = (b[1] - b[0]) / gap
    n = np.array([-e[1], e[0]])
    h = np.sqrt(h2)
    return {"assembly+": b[0] + a * e + h * n, "assembly-": b[0] + a * e - h * n}


def fb_assembly_of(point: FloatArray, motors: FloatArray) -> str:
    """The assembly mode of end point ``point`` with the motors at ``motors``."""
    angle = FB_ANGLE_REF + np.asarray(motors, dtype=float)
    b = FB_BASE + FB_PROXIMAL[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    p = np.asarray(point, dtype=float)
    return "assembly+" if float(cross2(p - b[0], p - b[1])) > 0 else "assembly-"


def fb_jacobians(point: FloatArray, modes: Modes) -> tuple[FloatArray, FloatArray]:
    """``A`` (rows ``(P − B_i)ᵀ``) and ``B = −diag(z · ((B_i − A_i) × (P − B_i)))``:
    ``A Ṗ + B θ̇ = 0``."""
    p = np.asarray(point, dtype=float)
    b = fb_elbows(p, modes)
    return p - b, -np.diag(cross2(b - FB_BASE, p - b))


def fb_type2(point: FloatArray, modes: Modes) -> float:
    """The signed distance of P from the line B1 B2 over the distal length ``l_d1``:
    zero at an actuation singularity (the two distal links aligned)."""
    p = np.asarray(point, dtype=float)
    b = fb_elbows(p, modes)
    return float(cross2(b[1] - b[0], p - b[0]) / np.linalg.norm(b[1] - b[0]) / FB_DISTAL[0])


def fb_serial(point: FloatArray, modes: Modes) -> FloatArray:
    """The sine of each leg's elbow angle, ``z · ((B − A) × (P − B)) / (l_p l_d)``, (2,):
    zero where A_i, B_i and P are aligned (leg i's serial singularity)."""
    p = np.asarray(point, dtype=float)
    b = fb_elbows(p, modes)
    return np.asarray(cross2(b - FB_BASE, p - b) / (FB_PROXIMAL * FB_DISTAL))


def fb_matrix(point: FloatArray, modes: Modes, length_scale: float) -> FloatArray:
    """The normalised 6×6 about P: the planar constraint 3-system (a force along z, the
    couples about x and y), leg 1's constraint force along A1 B1 (its two revolute axes
    meet no other in-plane force's), leg 1's actuation force through B1 normal to
    A1 B1 and leg 2's along B2 P (reciprocal to the rotations about B2 and P)."""
    p = np.asarray(point, dtype=float)
    b = fb_elbows(p, modes)

    def force(through: FloatArray, direction: FloatArray) -> FloatArray:
        e = unit(direction)
        row = np.zeros(6)
        row[:2] = e
        row[5] = float(cross2(through - p, e)) / length_scale
        return row

    along = b[0] - FB_BASE[0]
    constraint = np.zeros((4, 6))
    constraint[0, 2] = constraint[1, 3] = constraint[2, 4] = 1.0
    constraint[3] = force(b[0], along)
    actuation = np.array([force(b[0], np.array([-along[1], along[0]])), force(p, p - b[1])])
    return normalised_matrix(constraint, actuation)
