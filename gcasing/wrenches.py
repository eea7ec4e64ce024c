"""Leg wrenches, the inverse Jacobian and the singularity verdict (Sec. III.B, Joshi–Tsai).

At an assembled pose every leg applies to the platform

- *constraint wrenches*: the wrenches its chains transmit with no actuator effort
  (for a serial leg, the screw system reciprocal to all its joint screws);
- one *actuation wrench* per actuated joint: transmitted by the leg, reciprocal
  to every other actuated joint of the leg, outside the constraint system, and
  scaled so that its reciprocal product with its own joint's twist is positive.

For a serial leg these are exactly the definitions of Sec. III.B. A leg that
splits into branches (a spatial parallelogram) transmits what each branch chain
transmits with the actuators locked; the Delta-linear's two parallel rod forces
then give one actuation force and one constraint couple per leg, as in Sec. V.B.

The rows of the inverse Jacobian are an independent basis of all the legs'
constraint wrenches followed by the actuation wrenches. Each row is written as a
*governing line* where one exists: a finite line (a force), a line at infinity (a
couple), or else a general screw with its pitch.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.kinematics import Assembly, ChainScrews
from gcasing.model import Robot
from gcasing.screws import reciprocal_basis

__all__ = [
    "DEFAULT_LINE_TOL",
    "DEFAULT_SINGULAR_TOL",
    "LegWrenches",
    "Structure",
    "Twist",
    "Verdict",
    "Wrench",
    "evaluate",
    "governing_line",
    "normalised_rows",
]

DEFAULT_SINGULAR_TOL = 1e-9
"""A pose is singular when σ_min/σ_max of the normalised wrench matrix is at most this."""

SIGMA_SENSITIVITY = 10.0
"""The accuracy of a verdict's σ-ratio (and of every rank decision) is this times the
accuracy of its assembly (:attr:`gcasing.kinematics.Assembly.accuracy`): the rows are
unit lines and couples whose directions and moments move by about the error of the
joint values and platform pose (radians, lengths over the length scale); the factor
leaves a margin of ten over what the reference robots show."""

DEFAULT_LINE_TOL = 1e-6
"""A wrench is written as a line when its pitch is at most this fraction of the length
scale, and as a couple when its direction part is at most this fraction of its moment
(dimensionless). Looser than the rank tolerance: near a singularity the closure solve
leaves parasitic coordinates uncertain at the 1e-13 level, which tilts ideal couples
and lines into screws of tiny pitch."""
_PITCH_TOL = DEFAULT_LINE_TOL


@dataclass(frozen=True)
class Wrench:
    """One governing line (or screw) applied by a leg to the platform.

    Attributes
    ----------
    leg, branch
        Where it comes from (``branch`` is set for the per-chain actuation forces).
    role
        ``"actuation"`` or ``"constraint"``.
    joint
        The actuated joint of an actuation wrench.
    screw
        Shape (6,), world frame, direction first; unit direction for forces and
        general screws, unit moment for couples.
    type
        ``"force"`` (zero pitch, a finite line), ``"couple"`` (a line at
        infinity) or ``"screw"`` (neither).
    direction
        Unit vector: the force's line direction, the couple's axis ``n``, the
        screw's axis.
    point
        A point of the line (forces, screws): the one nearest the platform
        reference point. ``None`` for couples.
    pitch
        0 for forces, ``inf`` for couples.
    """

    leg: str
    role: str
    screw: FloatArray
    type: str
    direction: FloatArray
    point: FloatArray | None
    pitch: float
    joint: str | None = None
    branch: str | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "leg": self.leg,
            "role": self.role,
            "type": self.type,
            "direction": self.direction.tolist(),
        }
        if self.joint is not None:
            out["joint"] = self.joint
        if self.branch is not None:
            out["branch"] = self.branch
        if self.point is not None:
            out["point"] = self.point.tolist()
        if self.type == "screw":
            out["pitch"] = self.pitch
        out["screw"] = self.screw.tolist()
        return out


@dataclass(frozen=True)
class LegWrenches:
    """The wrench systems of one leg at a pose.

    ``chain_actuation`` holds, per branch chain and actuated joint, the force
    that chain applies when only that actuator works (the paper's per-rod forces
    of Eqs. (29) and (33)); they span the same system as ``constraint`` +
    ``actuation`` when ``chain_forces_span`` is true.
    """

    leg: str
    constraint: tuple[Wrench, ...]
    actuation: tuple[Wrench, ...]
    chain_actuation: tuple[Wrench, ...]
    chain_ranks: tuple[tuple[str, int, int], ...]
    singular: bool
    reason: str = ""
    chain_forces_span: bool = False


@dataclass(frozen=True)
class Twist:
    """An instantaneous platform motion as a screw: the uncontrolled motion at a singularity."""

    screw: FloatArray
    direction: FloatArray
    point: FloatArray | None
    pitch: float
    words: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "screw": self.screw.tolist(),
            "direction": self.direction.tolist(),
            "point": None if self.point is None else self.point.tolist(),
            "pitch": self.pitch,
            "words": self.words,
        }


@dataclass(frozen=True)
class Verdict:
    """Whether and how a pose is singular, with what is needed to reproduce it.

    Attributes
    ----------
    status
        ``"assembled"`` or ``"unreachable"``.
    kind
        ``"none"``, ``"actuation"``, ``"constraint"``, ``"leg"`` or ``"unreachable"``.
    det
        Determinant of the normalised 6 × 6 matrix (rows: unit directions and
        couples, moments about the platform reference point divided by the
        length scale); ``None`` when there are not exactly six rows.
    sigma_ratio
        σ_min/σ_max of the normalised matrix (its sixth singular value over its first).
    rank
        Rank of the normalised matrix.
    tolerance
        Threshold on ``sigma_ratio`` (and relative rank tolerance).
    constraint_rank, expected_constraint_rank
        Rank of the legs' constraint wrenches, and 6 minus the number of task coordinates.
    rows
        The rows of the inverse Jacobian, in order: constraint basis, then actuation.
    legs
        Every leg's wrench systems.
    singular_values
        Of the normalised matrix, largest first.
    origin
        The platform reference point about which the normalised rows take moments.
    uncontrolled
        At a parallel singularity, a basis of the platform twists the rows do not
        resist (translations first, then rotations), each with its axis and pitch.
    reason
        A sentence saying why the verdict holds.
    accuracy
        The accuracy of ``sigma_ratio`` and of every rank decision, from the
        accuracy of the assembly (``SIGMA_SENSITIVITY`` times it).
    within_accuracy
        True when the pose is singular only within that accuracy: the accuracy is
        coarser than ``tolerance`` even after refinement, so ranks were decided at
        ``accuracy`` and the pose may be regular by less than it.
    """

    status: str
    kind: str
    det: float | None
    sigma_ratio: float
    rank: int
    tolerance: float
    constraint_rank: int
    expected_constraint_rank: int
    rows: tuple[Wrench, ...] = ()
    legs: tuple[LegWrenches, ...] = ()
    origin: FloatArray = field(default_factory=lambda: np.zeros(3))
    singular_values: FloatArray = field(default_factory=lambda: np.zeros(0))
    uncontrolled: tuple[Twist, ...] = ()
    reason: str = ""
    accuracy: float = 0.0
    within_accuracy: bool = False

    @property
    def singular(self) -> bool:
        """True unless the pose is regular."""
        return self.kind != "none"

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "kind": self.kind,
            "det": self.det,
            "sigma_ratio": self.sigma_ratio,
            "rank": self.rank,
            "tolerance": self.tolerance,
            "constraint_rank": self.constraint_rank,
            "expected_constraint_rank": self.expected_constraint_rank,
            "singular_values": self.singular_values.tolist(),
            "lines": [w.to_dict() for w in self.rows],
            "uncontrolled": [t.to_dict() for t in self.uncontrolled],
            "reason": self.reason,
            "accuracy": self.accuracy,
            "within_accuracy": self.within_accuracy,
        }


@dataclass(frozen=True)
class Structure:
    """The wrench structure of a robot, read at a regular pose: how many constraint
    wrenches each leg applies, and the class of its governing lines.

    The rows of the inverse Jacobian and the class are properties of the structure
    (docs/conventions.md): at a leg singularity a leg's constraint system grows (the
    Orthoglide's link force turns reciprocal to its slider), and the rows keep the
    leg's structural number of constraint wrenches; the class is kept too.
    """

    constraint: tuple[tuple[str, int], ...]
    actuation: tuple[tuple[str, tuple[str, ...]], ...] = ()
    klass: str = ""

    @classmethod
    def of(cls, verdict: Verdict, klass: str = "") -> Structure:
        """The structure of a regular ``verdict``."""
        return cls(
            tuple((lw.leg, len(lw.constraint)) for lw in verdict.legs),
            tuple((lw.leg, tuple(str(w.joint) for w in lw.actuation)) for lw in verdict.legs),
            klass,
        )

    def constraint_count(self, leg: str) -> int | None:
        return dict(self.constraint).get(leg)

    def actuated(self, leg: str) -> tuple[str, ...]:
        return dict(self.actuation).get(leg, ())


# --- screw helpers ------------------------------------------------------------------


def _reciprocal_matrix(wrenches: FloatArray, twists: FloatArray) -> FloatArray:
    """Entry (i, j): reciprocal product of wrench i with twist j."""
    return np.asarray(wrenches[:, :3] @ twists[:, 3:].T + wrenches[:, 3:] @ twists[:, :3].T)


def _orthonormal(rows: FloatArray, scale: float, tol: float) -> FloatArray:
    """An orthonormal basis (in coordinates (s, m/scale)) of the span of ``rows``."""
    if rows.shape[0] == 0:
        return np.zeros((0, 6))
    d = rows.copy()
    d[:, 3:] /= scale
    norms = np.linalg.norm(d, axis=1)
    d = d[norms > 0] / norms[norms > 0, None]
    if d.shape[0] == 0:
        return np.zeros((0, 6))
    _, sigma, vt = np.linalg.svd(d, full_matrices=False)
    r = int(np.sum(sigma > tol * sigma[0]))
    basis = vt[:r].copy()
    basis[:, 3:] *= scale
    return basis


def _pitch(screw: FloatArray, scale: float) -> float:
    s, m = screw[:3], screw[3:]
    if np.linalg.norm(s) * scale <= _PITCH_TOL * np.linalg.norm(m):
        return float("inf")
    return float(s @ m / (s @ s))


def governing_line(
    screw: FloatArray,
    *,
    leg: str,
    role: str,
    origin: FloatArray,
    length_scale: float,
    joint: str | None = None,
    branch: str | None = None,
) -> Wrench:
    """Describe a wrench as a force, a couple or a general screw (normalised)."""
    h = _pitch(screw, length_scale)
    if h == float("inf"):
        n = screw[3:] / np.linalg.norm(screw[3:])
        return Wrench(leg, role, np.r_[np.zeros(3), n], "couple", n, None, h, joint, branch)
    norm = float(np.linalg.norm(screw[:3]))
    unit = screw / norm
    s = unit[:3]
    # The axis point nearest the platform reference point.
    foot = np.cross(s, unit[3:] - h * s)
    point = foot + s * ((origin - foot) @ s)
    kind = "force" if abs(h) <= _PITCH_TOL * length_scale else "screw"
    if kind == "force":
        unit = np.r_[s, np.cross(point, s)]
        h = 0.0
    return Wrench(leg, role, unit, kind, s.copy(), point, h, joint, branch)


def _line_in_coset(w: FloatArray, others: FloatArray, scale: float) -> FloatArray:
    """An element of ``w + span(others)`` of zero pitch if one is found near ``w``, else ``w``.

    Each direction of ``others`` is tried alone: the pitch condition
    ``(s_w + λ s_c)·(m_w + λ m_c) = 0`` is a quadratic in λ; the smallest real root wins.
    """
    if abs(_pitch(w, scale)) <= _PITCH_TOL * scale or _pitch(w, scale) == float("inf"):
        return w
    couples = [c for c in others if _pitch(c, scale) == float("inf")]
    if couples:
        # Adding couples [0; n] changes only the moment: s·(m + Σ α_k n_k) = 0 is linear
        # in α; its least-norm solution is the smallest change that makes w a line.
        normals = np.array([c[3:] for c in couples])
        along = normals @ w[:3]
        if float(along @ along) > 0:
            alpha = -(w[:3] @ w[3:]) * along / float(along @ along)
            return np.asarray(w + alpha @ np.array(couples), dtype=float)
    best: tuple[float, FloatArray] | None = None
    for c in others:
        sw, mw, sc, mc = w[:3], w[3:], c[:3], c[3:]
        a2, a1, a0 = sc @ mc, sw @ mc + sc @ mw, sw @ mw
        roots: list[float]
        if abs(a2) <= 1e-14 * (abs(a1) + abs(a0)):
            roots = [-a0 / a1] if abs(a1) > 0 else []
        else:
            disc = a1 * a1 - 4 * a2 * a0
            roots = [] if disc < 0 else [(-a1 + sg * np.sqrt(disc)) / (2 * a2) for sg in (1, -1)]
        for lam in roots:
            candidate = w + lam * c
            if np.linalg.norm(candidate[:3]) == 0:
                continue
            if best is None or abs(lam) < abs(best[0]):
                best = (lam, candidate)
    return w if best is None else best[1]


def _line_basis(system: FloatArray, scale: float, tol: float) -> list[FloatArray]:
    """A basis of a screw system preferring lines: couples first, then zero-pitch screws."""
    basis = _orthonormal(system, scale, tol)
    if basis.shape[0] == 0:
        return []
    # Couples: combinations with zero direction part.
    _, sigma, vt = np.linalg.svd(basis[:, :3].T, full_matrices=True)
    rank_s = int(np.sum(sigma > tol * max(1.0, sigma[0] if sigma.size else 0.0)))
    if rank_s == 0:
        # A system of couples only: keep the basis as it is (an SVD of the rounding noise
        # in its direction part would only turn it arbitrarily).
        return list(basis)
    couple_coeffs = vt[rank_s:]
    out: list[FloatArray] = [c @ basis for c in couple_coeffs]
    rest = [c @ basis for c in vt[:rank_s]]
    # Zero-pitch elements: pair the remaining screws and solve the pitch quadratic.
    while rest:
        w = rest.pop(0)
        line = _line_in_coset(
            w, np.array(rest + out) if (rest or out) else np.zeros((0, 6)), scale
        )
        out.append(line)
    return out


def normalised_rows(rows: FloatArray, origin: FloatArray, length_scale: float) -> FloatArray:
    """Rows made dimensionless: moments about ``origin`` over ``length_scale``, unit norm.

    Each row is divided by the norm of its direction part (the norm of its moment
    part for couples), so forces and couples become unit lines.
    """
    out = rows.copy()
    out[:, 3:] -= np.cross(origin, out[:, :3])  # moment about the platform reference point
    out[:, 3:] /= length_scale
    s_norm = np.linalg.norm(out[:, :3], axis=1)
    m_norm = np.linalg.norm(out[:, 3:], axis=1)
    denominator = np.where(s_norm > 1e-12 * m_norm, s_norm, m_norm)
    return np.asarray(out / denominator[:, None], dtype=float)


# --- per leg --------------------------------------------------------------------------


def _leg_wrenches(
    robot: Robot,
    leg_name: str,
    chains: Sequence[ChainScrews],
    origin: FloatArray,
    tol: float,
    previous: LegWrenches | None = None,
) -> LegWrenches:
    scale = robot.length_scale
    transmitted: list[FloatArray] = []
    chain_ranks: list[tuple[str, int, int]] = []
    actuated: dict[str, FloatArray] = {}
    reasons: list[str] = []
    chain_actuation: list[Wrench] = []
    for chain in chains:
        all_twists = chain.stacked()
        passive = np.vstack(
            [j.screws for j in chain.joints if not j.actuated] or [np.zeros((0, 6))]
        )
        rods = sum(1 for j in chain.joints if j.type == "SS")
        generic = min(6, all_twists.shape[0] - rods)
        r = _orthonormal(all_twists, scale, tol).shape[0]
        chain_ranks.append((chain.branch, r, generic))
        if r < generic:
            reasons.append(
                f"the joint screws of chain {leg_name}/{chain.branch} have rank {r} instead of "
                f"{generic} (a leg singularity)"
            )
        locked = reciprocal_basis(passive, tol=tol, length_scale=scale)
        transmitted.append(locked)
        for j in chain.joints:
            if j.actuated:
                actuated.setdefault(j.joint, j.screws)
                # Per-chain actuation force: what this chain transmits that works on j only.
                others = [k.screws for k in chain.joints if k.actuated and k.joint != j.joint]
                G = _reciprocal_matrix(locked, np.vstack([j.screws, *others]))
                target = np.zeros(G.shape[1])
                target[0] = 1.0
                coeffs, *_ = np.linalg.lstsq(G.T, target, rcond=None)
                if locked.shape[0] and np.allclose(G.T @ coeffs, target, atol=1e-9):
                    w = _line_in_coset(coeffs @ locked, np.zeros((0, 6)), scale)
                    chain_actuation.append(
                        governing_line(
                            w,
                            leg=leg_name,
                            role="actuation",
                            origin=origin,
                            length_scale=scale,
                            joint=j.joint,
                            branch=chain.branch,
                        )
                    )
    leg_system = _orthonormal(np.vstack(transmitted), scale, tol)
    names = list(actuated)
    act_twists = np.vstack([actuated[n] for n in names]) if names else np.zeros((0, 6))
    G = _reciprocal_matrix(leg_system, act_twists)  # (k, n_act)
    # Constraint: combinations doing no work on any actuated joint.
    if G.shape[1]:
        _, sigma, vt = np.linalg.svd(G.T, full_matrices=True)
        scale_g = max(1.0, float(np.max(np.abs(G), initial=0.0)))
        r_g = int(np.sum(sigma > 1e-9 * scale_g))
        constraint_coeffs = vt[r_g:]
    else:
        constraint_coeffs = np.eye(leg_system.shape[0])
    constraint_system = constraint_coeffs @ leg_system if leg_system.shape[0] else leg_system
    constraint_lines = _oriented(
        [_canonical(c, scale) for c in _line_basis(constraint_system, scale, tol)], scale
    )
    if previous is not None:
        constraint_lines = _aligned(
            constraint_lines, [w.screw for w in previous.constraint], origin, scale
        )
    actuation: list[Wrench] = []
    for a, name in enumerate(names):
        target = np.zeros(len(names))
        target[a] = 1.0
        coeffs, *_ = np.linalg.lstsq(G.T, target, rcond=None)  # least norm: outside C
        # In a chain found singular, an actuation wrench that does work on its joint
        # only at a thousandth of its size has turned into the constraint system (the
        # Orthoglide's link force normal to its slider): its sign and size would be
        # rounding's.
        degenerate = bool(reasons) and float(np.linalg.norm(coeffs)) > 1e3
        if (
            leg_system.shape[0] == 0
            or degenerate
            or not np.allclose(G.T @ coeffs, target, atol=1e-9)
        ):
            reasons.append(
                f"actuated joint {name!r} of leg {leg_name} can transmit no wrench of its own: "
                "its actuation wrench is undefined (a leg singularity)"
            )
            continue
        w = _line_in_coset(coeffs @ leg_system, np.array(constraint_lines).reshape(-1, 6), scale)
        actuation.append(
            governing_line(
                w, leg=leg_name, role="actuation", origin=origin, length_scale=scale, joint=name
            )
        )
    constraint = tuple(
        governing_line(c, leg=leg_name, role="constraint", origin=origin, length_scale=scale)
        for c in constraint_lines
    )
    spans = False
    if chain_actuation and leg_system.shape[0]:
        stacked = np.array([w.screw for w in chain_actuation])
        spans = (
            len(chain_actuation) == leg_system.shape[0]
            and _orthonormal(stacked, scale, tol).shape[0] == leg_system.shape[0]
        )
    return LegWrenches(
        leg=leg_name,
        constraint=constraint,
        actuation=tuple(actuation),
        chain_actuation=tuple(chain_actuation),
        chain_ranks=tuple(chain_ranks),
        singular=bool(reasons),
        reason="; ".join(reasons),
        chain_forces_span=spans,
    )


def _structural_leg(leg: LegWrenches, structure: Structure, scale: float) -> LegWrenches:
    """``leg`` with its structural rows: at a leg singularity its constraint system grows
    by the wrenches its undefined actuation wrenches turned into; those surplus wrenches
    (after the structural number of constraint rows, couples first) stand in as the
    missing actuation rows, so the matrix keeps six rows."""
    count = structure.constraint_count(leg.leg)
    if count is None or len(leg.constraint) <= count:
        return leg
    surplus = list(leg.constraint[count:])
    have = {w.joint for w in leg.actuation}
    missing = [name for name in structure.actuated(leg.leg) if name not in have]
    # Such a wrench does no work on its joint: it is signed canonically (positive along
    # the fixed generic direction, about the platform point: the leg is centred here).
    filled = []
    for w, name in zip(surplus, missing, strict=False):
        sign = _canonical_sign(w.screw, scale)
        filled.append(
            dataclasses.replace(
                w, role="actuation", joint=name, screw=sign * w.screw, direction=sign * w.direction
            )
        )
    return dataclasses.replace(
        leg, constraint=leg.constraint[:count], actuation=(*leg.actuation, *filled)
    )


_REFERENCE = np.sqrt([1.0, 2.0, 3.0, 5.0, 7.0, 11.0]) / np.sqrt(29.0)


def _reference_frame() -> FloatArray:
    """A fixed generic orthonormal frame of screw space (rows), its first row ``_REFERENCE``:
    Gram–Schmidt of ``r`` and ``r_i cos(j i)`` (j = 1…5, i = 0…5), with r = (√1, √2, √3, √5,
    √7, √11)."""
    r = _REFERENCE * np.sqrt(29.0)
    seeds = np.array([r, *(r * np.cos(j * np.arange(6.0)) for j in range(1, 6))])
    q, upper = np.linalg.qr(seeds.T)
    frame = (q * np.where(np.diag(upper) < 0, -1.0, 1.0)).T
    frame.setflags(write=False)
    return np.asarray(frame, dtype=float)


_REFERENCE_FRAME = _reference_frame()


def _canonical(screw: FloatArray, scale: float) -> FloatArray:
    """``screw`` or its opposite: the one whose dimensionless form has a positive component
    along a fixed generic direction. An SVD's sign can flip under rounding when singular
    values tie; this choice does not (it fails only for screws normal to that direction)."""
    return _canonical_sign(screw, scale) * screw


def _canonical_sign(screw: FloatArray, scale: float) -> float:
    """+1 or -1: the sign that makes ``screw``'s dimensionless form point along the fixed
    generic direction (see :func:`_canonical`)."""
    d = screw.copy()
    d[3:] /= scale
    return 1.0 if float(d @ _REFERENCE) >= 0 else -1.0


def _orientation(rows: FloatArray, reference: FloatArray) -> float:
    """det(rows · referenceᵀ): its sign is the orientation of the span of ``rows`` (k, 6)
    relative to the k rows of ``reference``; 0 when the two are not transversal."""
    return float(np.linalg.det(rows @ reference.T)) if rows.shape[0] else 1.0


def _oriented(rows: list[FloatArray], scale: float) -> list[FloatArray]:
    """``rows`` (a basis of one screw system, moments about the platform point) with the
    canonical orientation: det(C F_kᵀ) ≥ 0, with C the rows in dimensionless form (s, m/L)
    and F_k the first k rows of ``_REFERENCE_FRAME``. ``det`` sees a system only through
    its orientation, and the basis a system is computed in (an SVD, line representatives)
    is not continuous: the orientation, unlike each row's sign, is a property of the
    system. It is fixed by turning the last row; a single row keeps ``_canonical``."""
    if len(rows) < 2:
        return rows
    d = np.array(rows)
    d[:, 3:] /= scale
    if _orientation(d, _REFERENCE_FRAME[: len(rows)]) >= 0:
        return rows
    return [*rows[:-1], -rows[-1]]


def _aligned(
    rows: list[FloatArray], previous: list[FloatArray], origin: FloatArray, scale: float
) -> list[FloatArray]:
    """``rows`` re-oriented to follow ``previous`` (the same leg at a neighbouring pose).

    A system of couples only is rotated within itself onto the previous basis
    (orthogonal Procrustes), so the rows vary continuously along a path. Other rows
    (lines) are matched to the previous rows of the same type they overlap most (the
    basis of a system of several lines may come in another order at the next pose) and
    flipped in sign to follow them, which keeps them lines. Last, the orientation of the
    system is kept, det(N Oᵀ) > 0 for the new and previous rows in dimensionless form,
    by turning the least certain row if needed: that is what makes ``det`` continuous.
    """
    if len(rows) != len(previous) or not rows:
        return rows
    new = normalised_rows(np.array(rows), origin, scale)
    old = normalised_rows(np.array(previous), origin, scale)
    if np.allclose(new[:, :3], 0.0) and np.allclose(old[:, :3], 0.0) and len(rows) > 1:
        u, _, vt = np.linalg.svd(old @ new.T)
        rotated = (u @ vt) @ new
        out = [np.r_[np.zeros(3), r[3:] / np.linalg.norm(r[3:])] for r in rotated]
    else:
        order = _matching(new, old)
        rows = [rows[i] for i in order]
        new = new[order]
        out = [r if float(n @ o) >= 0 else -r for r, n, o in zip(rows, new, old, strict=True)]
    turned = normalised_rows(np.array(out), origin, scale)
    overlap = turned @ old.T
    if _orientation(turned, old) < 0:
        k = int(np.argmin(np.abs(np.diag(overlap))))
        out[k] = -out[k]
    return out


def _matching(new: FloatArray, old: FloatArray) -> list[int]:
    """For each previous row, the new row (of the same type: couple or not) it overlaps
    most, greedily by |overlap|; the identity when the types do not correspond."""
    couple_new = np.linalg.norm(new[:, :3], axis=1) <= _PITCH_TOL * np.linalg.norm(new, axis=1)
    couple_old = np.linalg.norm(old[:, :3], axis=1) <= _PITCH_TOL * np.linalg.norm(old, axis=1)
    identity = list(range(new.shape[0]))
    if sorted(couple_new.tolist()) != sorted(couple_old.tolist()):
        return identity
    overlap = np.abs(old @ new.T)
    overlap[couple_old[:, None] != couple_new[None, :]] = -1.0
    order = [-1] * new.shape[0]
    free_old, free_new = set(identity), set(identity)
    for flat in np.argsort(-overlap, axis=None, kind="stable"):
        i, j = divmod(int(flat), new.shape[0])
        if i in free_old and j in free_new and overlap[i, j] >= 0:
            order[i] = j
            free_old.discard(i)
            free_new.discard(j)
    return order if not free_old else identity


def _moved_screws(screws: FloatArray, offset: FloatArray) -> FloatArray:
    """Screws (rows) expressed with the origin moved by ``-offset``: m ↦ m + offset × s."""
    out = np.array(screws, dtype=float, copy=True)
    out[..., 3:] += np.cross(offset, out[..., :3])
    return out


def _centred_chain(chain: ChainScrews, origin: FloatArray) -> ChainScrews:
    joints = tuple(
        dataclasses.replace(j, screws=_moved_screws(j.screws, -origin)) for j in chain.joints
    )
    return dataclasses.replace(chain, joints=joints)


def _moved_wrench(w: Wrench, offset: FloatArray) -> Wrench:
    return dataclasses.replace(
        w,
        screw=_moved_screws(w.screw, offset),
        point=None if w.point is None else w.point + offset,
    )


def _moved_leg(leg: LegWrenches, offset: FloatArray) -> LegWrenches:
    return dataclasses.replace(
        leg,
        constraint=tuple(_moved_wrench(w, offset) for w in leg.constraint),
        actuation=tuple(_moved_wrench(w, offset) for w in leg.actuation),
        chain_actuation=tuple(_moved_wrench(w, offset) for w in leg.chain_actuation),
    )


def _numerical_rank(rows: list[Wrench], scale: float, origin: FloatArray, tol: float) -> int:
    """Rank of ``rows`` in the dimensionless coordinates (relative tolerance ``tol``)."""
    if not rows:
        return 0
    normalised = normalised_rows(np.array([w.screw for w in rows]), origin, scale)
    sigma = np.linalg.svd(normalised, compute_uv=False)
    return int(np.sum(sigma > tol * sigma[0])) if sigma[0] > 0 else 0


def _principal_rows(rows: list[Wrench], k: int, origin: FloatArray, scale: float) -> list[Wrench]:
    """``k`` orthonormal rows spanning the principal k-dimensional subspace of ``rows``.

    In the dimensionless coordinates: the span of the k largest right singular vectors,
    with the basis obtained by projecting the first independent rows onto it and
    Gram–Schmidt (orientation kept), so it follows the rows continuously.
    """
    dimensionless = normalised_rows(np.array([w.screw for w in rows]), origin, scale)
    _, _, vt = np.linalg.svd(dimensionless, full_matrices=False)
    span = vt[:k]
    chosen: list[int] = []
    for i in range(len(rows)):
        trial = dimensionless[[*chosen, i]] @ span.T
        sigma = np.linalg.svd(trial, compute_uv=False)
        if sigma[-1] > 1e-6 * sigma[0]:
            chosen.append(i)
        if len(chosen) == k:
            break
    chosen += [i for i in range(len(rows)) if i not in chosen][: k - len(chosen)]
    projected = (dimensionless[chosen] @ span.T) @ span
    q, r = np.linalg.qr(projected.T)
    q = q * np.where(np.diag(r) < 0, -1.0, 1.0)  # each row keeps its orientation
    out = []
    for i, column in zip(chosen, q.T, strict=True):
        screw = column.copy()
        screw[3:] *= scale
        screw[3:] += np.cross(origin, screw[:3])  # back to moments about the world origin
        w = rows[i]
        out.append(
            governing_line(screw, leg=w.leg, role=w.role, origin=origin, length_scale=scale)
        )
    return out


def _oriented_rows(
    rows: list[Wrench], previous: list[Wrench], origin: FloatArray, scale: float
) -> list[Wrench]:
    """Constraint rows (world frame) oriented as a whole: det(N Oᵀ) > 0 against the
    previous pose's rows when there are as many, else det(N F_kᵀ) ≥ 0 (``_oriented``);
    N, O dimensionless about the platform point. The last row is turned when needed."""
    if not rows:
        return rows
    new = normalised_rows(np.array([w.screw for w in rows]), origin, scale)
    if len(previous) == len(rows):
        reference = normalised_rows(np.array([w.screw for w in previous]), origin, scale)
    else:
        reference = _REFERENCE_FRAME[: len(rows)]
    if _orientation(new, reference) >= 0:
        return rows
    last = rows[-1]
    turned = dataclasses.replace(last, screw=-last.screw, direction=-last.direction)
    return [*rows[:-1], turned]


def _twist_words(twist: FloatArray, scale: float) -> Twist:
    omega, v = twist[:3], twist[3:]
    if np.linalg.norm(omega) * scale <= 1e-9 * np.linalg.norm(v):
        u = v / np.linalg.norm(v)
        return Twist(np.r_[np.zeros(3), u], u, None, float("inf"), f"translation along {_fmt(u)}")
    norm = float(np.linalg.norm(omega))
    unit = twist / norm
    u = unit[:3]
    h = float(u @ unit[3:])
    point = np.cross(u, unit[3:])  # axis point nearest the origin
    if abs(h) <= 1e-9 * scale:
        words = f"rotation about the axis through {_fmt(point)} along {_fmt(u)}"
    else:
        words = (
            f"screw motion (pitch {h:.6g}) about the axis through {_fmt(point)} along {_fmt(u)}"
        )
    return Twist(unit, u, point, h, words)


def _fmt(vector: FloatArray) -> str:
    return "(" + ", ".join(f"{x:.4g}" if abs(x) > 5e-13 else "0" for x in vector) + ")"


def evaluate(
    robot: Robot,
    assembly: Assembly,
    *,
    tol: float = DEFAULT_SINGULAR_TOL,
    previous: Verdict | None = None,
    structure: Structure | None = None,
) -> Verdict:
    """The singularity verdict of an assembled pose.

    Parameters
    ----------
    robot
        The robot.
    assembly
        From :meth:`gcasing.kinematics.Kinematics.assemble` (any status).
    tol
        Threshold on σ_min/σ_max of the normalised wrench matrix, and the
        relative rank tolerance of every screw system.
    previous
        The verdict at a neighbouring pose of a path: constraint wrenches are then
        oriented to follow it, so that ``det`` changes sign only by crossing zero.
        Without it, their orientation is canonical (docs/conventions.md).
    structure
        The robot's :class:`Structure` (from a regular pose): a leg whose constraint
        system grew at a leg singularity keeps its structural number of rows (its
        couples first), so the matrix keeps the paper's rows.
    """
    expected_constraint = 6 - len(robot.task)
    if not assembly.ok:
        return Verdict(
            status="unreachable",
            kind="unreachable",
            det=None,
            sigma_ratio=float("nan"),
            rank=0,
            tolerance=tol,
            constraint_rank=0,
            expected_constraint_rank=expected_constraint,
            reason=assembly.message,
        )
    # The accuracy model (docs/conventions.md, "Accuracy of a verdict"): every rank is
    # decided at the tolerance or at the accuracy the assembly allows, whichever is
    # coarser; a pose singular only at the coarser one is singular within accuracy.
    accuracy = SIGMA_SENSITIVITY * assembly.accuracy if np.isfinite(assembly.accuracy) else tol
    requested_tol = tol
    tol = max(tol, accuracy)
    origin = assembly.pose[:3]
    scale = robot.length_scale
    # Every choice of basis (least-norm solutions, orthonormal bases, line representatives)
    # is made in coordinates centred on the platform reference point, with moments over the
    # length scale, so the verdict does not depend on where the world origin is or on units.
    centre = np.zeros(3)
    legs = []
    for leg in robot.legs:
        chains = [_centred_chain(c, origin) for c in assembly.chains if c.leg == leg.name]
        before = None
        if previous is not None:
            old = next((lw for lw in previous.legs if lw.leg == leg.name), None)
            before = None if old is None else _moved_leg(old, -origin)
        centred = _leg_wrenches(robot, leg.name, chains, centre, tol, before)
        if structure is not None:
            centred = _structural_leg(centred, structure, scale)
        legs.append(_moved_leg(centred, origin))
    all_constraints = [w for lw in legs for w in lw.constraint]
    # The paper's rows, structurally: as many constraint rows as the task leaves
    # (6 - len(task)), whatever their numerical rank at this pose, so a constraint
    # singularity keeps its 6 x 6 with det ~ 0 (Eq. (28): F1 F2 F3 M1 M2 M3).
    c_rank = _numerical_rank(all_constraints, scale, origin, tol)
    if len(all_constraints) > expected_constraint:
        # Overconstrained (the SMG's four coplanar couples span two dimensions): the
        # constraint span enters through an orthonormal basis of its principal
        # subspace, so det and sigma ratio do not depend on which dependent rows were
        # dropped.
        constraint_rows = _principal_rows(all_constraints, expected_constraint, origin, scale)
        # Which rows enter the principal basis, and so its orientation, can change from
        # one pose to the next: the basis is oriented as a whole, canonically (against
        # the reference frame) or following the previous pose's constraint rows.
        followed = [] if previous is None else [w for w in previous.rows if w.role == "constraint"]
        constraint_rows = _oriented_rows(constraint_rows, followed, origin, scale)
    else:
        constraint_rows = list(all_constraints)
    actuation_rows = [w for lw in legs for w in lw.actuation]
    rows = tuple(constraint_rows + actuation_rows)
    matrix = normalised_rows(np.array([w.screw for w in rows]).reshape(-1, 6), origin, scale)
    sigma = np.linalg.svd(matrix, compute_uv=False) if matrix.shape[0] else np.zeros(0)
    full = np.zeros(6)
    full[: min(6, sigma.size)] = sigma[:6]
    sigma_ratio = float(full[5] / full[0]) if full[0] > 0 else 0.0
    rank = int(np.sum(sigma > tol * sigma[0])) if sigma.size else 0
    det = float(np.linalg.det(matrix)) if matrix.shape[0] == 6 else None
    uncontrolled: tuple[Twist, ...] = ()
    if any(lw.singular for lw in legs):
        kind = "leg"
        reason = "; ".join(lw.reason for lw in legs if lw.singular)
    elif c_rank < expected_constraint:
        kind = "constraint"
        reason = (
            f"the legs' constraint wrenches span {c_rank} dimensions instead of "
            f"{expected_constraint}: the platform gains a motion it should not have"
        )
        together = _numerical_rank(all_constraints + actuation_rows, scale, origin, tol)
        if together < c_rank + len(actuation_rows):
            # Both at once (the 3-UPU with its legs in the base plane, Fig. 1 (b)+(e)).
            reason += (
                f"; the actuation wrenches are dependent too (with the constraints they "
                f"span {together} dimensions, not {c_rank + len(actuation_rows)})"
            )
    elif c_rank > expected_constraint:
        kind = "constraint"
        reason = (
            f"the legs' constraint wrenches span {c_rank} dimensions, more than "
            f"{expected_constraint}: the platform loses a degree of freedom"
        )
    elif sigma_ratio <= tol:
        kind = "actuation"
        reason = (
            f"the actuation wrenches are dependent with the constraints intact "
            f"(sigma_min/sigma_max = {sigma_ratio:.3g})"
        )
    else:
        kind = "none"
        reason = f"the {len(rows)} governing lines are independent (sigma ratio {sigma_ratio:.3g})"
    if kind in ("actuation", "constraint") and matrix.shape[0]:
        # The twists reciprocal to every row: null space of the rows with (s, m) swapped,
        # of dimension 6 - rank; its basis prefers translations, then pure rotations.
        padded = np.zeros((max(6, matrix.shape[0]), 6))
        padded[: matrix.shape[0]] = matrix
        swapped = np.hstack([padded[:, 3:], padded[:, :3]])
        _, sigma_all, vt = np.linalg.svd(swapped)
        nullity = max(1, int(np.sum(sigma_all <= tol * sigma_all[0])))
        null = vt[6 - nullity :]
        # In these coordinates a twist is (L ω, v at the platform point): translations are
        # the "couples" and rotations the "lines" of the same pitch algebra.
        basis = _line_basis(null, 1.0, tol) if nullity > 1 else [null[0]]
        twists = []
        for t in basis:
            # An SVD's sign is arbitrary: each twist is signed like a constraint wrench,
            # positive along the fixed generic direction (docs/conventions.md).
            world = t.copy() if float(t @ _REFERENCE) >= 0 else -t
            world[:3] /= scale  # back to world units, moment about the world origin
            world[3:] += np.cross(origin, world[:3])
            twists.append(_twist_words(world, scale))
        uncontrolled = tuple(twists)
    within = kind not in ("none", "unreachable") and accuracy > requested_tol
    if within:
        reason += (
            f"; singular within accuracy {accuracy:.2g} (the assembly is known to "
            f"{assembly.accuracy:.2g}; the tolerance {requested_tol:.2g} cannot be resolved)"
        )
    return Verdict(
        status="assembled",
        kind=kind,
        det=det,
        sigma_ratio=sigma_ratio,
        rank=rank,
        tolerance=requested_tol,
        constraint_rank=c_rank,
        expected_constraint_rank=expected_constraint,
        rows=rows,
        legs=tuple(legs),
        origin=origin.copy(),
        singular_values=np.asarray(sigma, dtype=float),
        uncontrolled=uncontrolled,
        reason=reason,
        accuracy=accuracy,
        within_accuracy=within,
    )
