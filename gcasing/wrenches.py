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
import functools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray, cross
from gcasing.kinematics.assembled import Assembly, ChainScrews
from gcasing.model.robot import POSE_COORDINATES, Robot, pose_twists, rotations_from_poses
from gcasing.screws import (
    combine,
    independent_rows,
    least_norm,
    null_space_rows,
    orthonormal_rows,
    reciprocal_products,
    reciprocal_rows,
    scaled_rows,
    unit_rows,
)
from gcasing.verdict.continua import FreeMotion

__all__ = [
    "DEFAULT_LINE_TOL",
    "DEFAULT_SINGULAR_TOL",
    "LegWrenches",
    "Structure",
    "Twist",
    "Verdict",
    "Wrench",
    "chain_transmission",
    "evaluate",
    "free_coordinate_sigma",
    "governing_line",
    "leg_pivots",
    "leg_system",
    "normalised_rows",
    "with_free_motions",
]

DEFAULT_SINGULAR_TOL = 1e-9
"""A pose is singular when σ_min/σ_max of the normalised wrench matrix is at most this."""

SIGMA_SENSITIVITY = 10.0
"""The accuracy of a verdict's σ-ratio (and of every rank decision) is this times the
accuracy of its assembly (:attr:`gcasing.kinematics.assembled.Assembly.accuracy`): the rows are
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
    subsets: tuple[tuple[int, ...], ...] = ()
    """Per chain, the passive rows whose QR gave its reciprocal system
    (:func:`gcasing.screws.independent_rows`)."""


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
    free_motions
        At a continuum of assemblies (:func:`with_free_motions`), the legs that move
        with the platform fixed; ``det`` is then ``None`` and ``sigma_ratio`` NaN:
        neither is a function of the pose there.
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
    free_motions: tuple[FreeMotion, ...] = ()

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
            "free_motions": [m.to_dict() for m in self.free_motions],
        }


def with_free_motions(verdict: Verdict, motions: Sequence[FreeMotion]) -> Verdict:
    """The verdict at a continuum of assemblies (:mod:`gcasing.verdict.continua`): a leg
    singularity whose legs ``motions`` move with the platform fixed. Along such a
    family every wrench of the moving leg turns, so ``det`` and ``sigma_ratio`` are one
    member's (the one the solve found): they are stated as no number (``None``, NaN),
    and the reason says why. ``verdict`` itself where ``motions`` is empty."""
    if not motions:
        return verdict
    words = "; ".join(m.words for m in motions)
    reason = (
        f"a continuum of assemblies: {words}; det and sigma ratio are not functions of "
        "the pose here (each assembly of the family has its own; the lines shown are "
        "the solved one's)"
    )
    return dataclasses.replace(
        verdict,
        kind="leg",
        det=None,
        sigma_ratio=float("nan"),
        reason="; ".join(text for text in (reason, verdict.reason) if text),
        free_motions=tuple(motions),
    )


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
    subsets: tuple[tuple[str, tuple[tuple[int, ...], ...]], ...] = ()

    @classmethod
    def of(cls, verdict: Verdict, klass: str = "") -> Structure:
        """The structure of a regular ``verdict``."""
        return cls(
            tuple((lw.leg, len(lw.constraint)) for lw in verdict.legs),
            tuple((lw.leg, tuple(str(w.joint) for w in lw.actuation)) for lw in verdict.legs),
            klass,
            tuple((lw.leg, lw.subsets) for lw in verdict.legs),
        )

    def subsets_of(self, leg: str) -> tuple[tuple[int, ...], ...] | None:
        """Per chain of ``leg``, its independent passive rows at the structure pose."""
        return dict(self.subsets).get(leg)

    def constraint_count(self, leg: str) -> int | None:
        return dict(self.constraint).get(leg)

    def actuated(self, leg: str) -> tuple[str, ...]:
        return dict(self.actuation).get(leg, ())


# --- governing lines and the verdict on stacks -------------------------------------------
#
# One implementation of each computation, on stacks (N, ...): the per-pose verdict
# (:func:`evaluate`) calls these with N = 1, the batched scan (gcasing.engine.scan) with N poses.
# Besides its values each returns where its decision is *clear*: far enough from its
# threshold that no other threshold (the per-pose tolerance or its accuracy) or rounding
# of the inputs decides otherwise (docs/conventions.md, "Fast scans"). The batch vouches
# for a pose only where every decision is clear; the per-pose path ignores the masks.

CLEAR_RANK = 1e-4
"""Kept relative singular values, root separations and ill-conditioned corrections: a
decision is clear when what it divides by is at least this (relative)."""
_TIE = 1e-8  # pitch-quadratic roots: double roots and ties in size, relative
_LINE_MARGIN = 10.0  # line types: this far inside DEFAULT_LINE_TOL on either side (the
# test is at the fixed DEFAULT_LINE_TOL; what may differ is rounding, or ~3e-8 of a
# near-singular assembly's drift: a factor 10 clears both, where 1e3 kept the Verne's
# leg-I constraint screw per pose wherever its pitch was below 1e-3 L)

ROUNDING = 1e-10
"""What a structural zero may reach: a dependent row's relative singular value, a
couple's direction part (relative). A rank is *settled* where the kept relative singular
value is at least ``CLEAR_RANK`` and the next at most this (:func:`settled`)."""

SIGMA_GRAM_GUARD = 1e-3
"""Below this σ-ratio the singular values of a 6 × 6 matrix are the SVD's, above it the
square roots of the eigenvalues of its Gram matrix (:func:`matrix_verdict`)."""


def pitches(w: FloatArray, scale: float) -> FloatArray:
    """Pitches (N,) of screws (N, 6): ``inf`` for a couple (direction part at most
    ``DEFAULT_LINE_TOL`` of the moment over ``scale``), else s·m / s·s."""
    s, m = w[:, :3], w[:, 3:]
    couple = np.linalg.norm(s, axis=1) * scale <= _PITCH_TOL * np.linalg.norm(m, axis=1)
    ss = np.einsum("ni,ni->n", s, s)
    h = np.einsum("ni,ni->n", s, m) / np.where(ss > 0, ss, 1.0)
    return np.asarray(np.where(couple, np.inf, h))


def governing_lines(w: FloatArray, scale: float) -> dict[str, FloatArray]:
    """Screws (N, 6), moments about the platform point, as forces, couples or screws.

    Returns the unit screw (a force rewritten ``[s; p × s]``, a couple ``[0; n]``),
    ``kind`` (0 force, 1 couple, 2 screw), the unit direction, the axis point nearest
    the platform point, the pitch (0 for forces, inf for couples) and ``clear``: the
    type is decided by a factor ``_LINE_MARGIN`` on either side of ``DEFAULT_LINE_TOL``
    (a couple's direction, a force's pitch at rounding level; a force not nearly at
    infinity, a screw's pitch not nearly zero).
    """
    h = pitches(w, scale)
    couple = np.isinf(h)
    size_s = np.linalg.norm(w[:, :3], axis=1)
    unit = w / np.where(couple | (size_s == 0), 1.0, size_s)[:, None]
    s = unit[:, :3]
    hh = np.where(couple, 0.0, h)
    foot = cross(s, unit[:, 3:] - hh[:, None] * s)
    point = foot - s * np.einsum("ni,ni->n", foot, s)[:, None]
    force = ~couple & (np.abs(h) <= _PITCH_TOL * scale)
    screw = unit.copy()
    screw[force, 3:] = cross(point[force], s[force])
    size_m = np.linalg.norm(w[:, 3:], axis=1)
    n = w[:, 3:] / np.where(size_m > 0, size_m, 1.0)[:, None]
    screw[couple, :3] = 0.0
    screw[couple, 3:] = n[couple]
    clear = np.where(
        couple,
        size_s * scale * _LINE_MARGIN <= _PITCH_TOL * size_m,
        (size_s * scale >= _LINE_MARGIN * _PITCH_TOL * size_m)
        & np.where(
            force,
            np.abs(hh) * _LINE_MARGIN <= _PITCH_TOL * scale,
            np.abs(hh) >= _LINE_MARGIN * _PITCH_TOL * scale,
        ),
    )
    return {
        "screw": screw,
        "kind": np.where(couple, 1, np.where(force, 0, 2)),
        "direction": np.where(couple[:, None], n, s),
        "point": point,
        "pitch": np.where(force, 0.0, h),
        "clear": clear & np.where(couple, size_m > 0, size_s > 0),
    }


def lines_in_coset(
    w: FloatArray, others: FloatArray, scale: float, pivot: FloatArray | None = None
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """An element of ``w + span(others)`` of zero pitch near ``w``, for stacks w (N, 6),
    others (N, k, 6); ``w`` itself where it is a line or a couple already, or where none
    is found. And ``clear`` (N,): where the choice is far from degenerate.

    With ``pivot`` (N, 3), a point (about the same origin as the moments), ``w`` is first
    moved by the couples among ``others`` to the element of its coset whose moment about
    the pivot is least: the line through the pivot where the coset has one (an actuation
    force through its leg's platform pivot, :func:`leg_pivots`), whatever the couples'
    angle to ``w``'s direction; the rules below then apply to that element.

    Where ``others`` hold couples ``[0; n]``, adding them changes only the moment:
    s·(m + Σ α_j n_j) = 0 is linear in α, and its least-norm solution is the smallest
    change that makes ``w`` a line. Otherwise each other screw c is tried alone: the
    pitch condition ``(s_w + λ s_c)·(m_w + λ m_c) = 0`` is a quadratic in λ; the
    smallest real root wins (the first on a tie). Clear, for couples (one or several,
    orthonormal, so the correction does not depend on their basis): |(n_j · s)_j| at least
    ``CLEAR_RANK`` of |s| |n|; for one other screw: the linear coefficient at least
    ``CLEAR_RANK`` of what it multiplies, the quadratic neither near a double root nor
    near a tie between its roots (``_TIE``: the two paths' inputs differ by rounding
    only); with several screws not all couples, only a ``w`` that needed nothing is clear.
    """
    n_poses, k = others.shape[:2]
    if k == 0:
        return np.array(w, dtype=float, copy=True), np.ones(n_poses, dtype=bool)
    flat = others.reshape(-1, 6)
    couple = np.isinf(pitches(flat, scale)).reshape(n_poses, k)
    if pivot is not None:
        w = _through_pivot(w, others * couple[..., None], pivot, scale)
    h = pitches(w, scale)
    done = np.isinf(h) | (np.abs(h) <= _PITCH_TOL * scale)
    out = np.array(w, dtype=float, copy=True)
    sw, mw = w[:, :3], w[:, 3:]
    along = np.einsum("nki,ni->nk", others[..., 3:], sw) * couple
    size = np.einsum("nk,nk->n", along, along)
    by_couples = ~done & couple.any(axis=1) & (size > 0)
    if by_couples.any():
        at = np.flatnonzero(by_couples)
        alpha = -np.einsum("ni,ni->n", sw[at], mw[at])[:, None] * along[at] / size[at, None]
        out[at] = w[at] + np.einsum("nk,nki->ni", alpha, others[at] * couple[at, :, None])
    sc, mc = others[..., :3], others[..., 3:]
    a2 = np.einsum("nki,nki->nk", sc, mc)
    a1 = np.einsum("ni,nki->nk", sw, mc) + np.einsum("nki,ni->nk", sc, mw)
    a0 = np.broadcast_to(np.einsum("ni,ni->n", sw, mw)[:, None], a2.shape)
    linear = np.abs(a2) <= 1e-14 * (np.abs(a1) + np.abs(a0))
    disc = a1 * a1 - 4 * a2 * a0
    root = np.sqrt(np.maximum(disc, 0.0))
    safe = np.where(linear, 1.0, a2)
    lam = np.stack([(-a1 + root) / (2 * safe), (-a1 - root) / (2 * safe)], axis=2)
    lam[..., 0] = np.where(linear, -a0 / np.where(a1 == 0, 1.0, a1), lam[..., 0])
    valid = np.stack([np.where(linear, a1 != 0, disc >= 0), ~linear & (disc >= 0)], axis=2)
    candidates = w[:, None, None, :] + lam[..., None] * others[:, :, None, :]
    valid &= np.linalg.norm(candidates[..., :3], axis=-1) > 0
    size_lam = np.where(valid, np.abs(lam), np.inf).reshape(n_poses, -1)
    best = np.argmin(size_lam, axis=1)
    found = np.isfinite(size_lam[np.arange(n_poses), best])
    by_roots = ~done & ~by_couples & found
    chosen = candidates.reshape(n_poses, -1, 6)[np.arange(n_poses), best]
    out[by_roots] = chosen[by_roots]
    # Couples only: the correction divides by |along|, which must not be small.
    by_couples_clear = np.sqrt(size) >= CLEAR_RANK * np.max(
        np.linalg.norm(others[..., 3:], axis=2), axis=1
    ) * np.linalg.norm(sw, axis=1)
    if k > 1:
        return out, done | (couple.all(axis=1) & by_couples_clear)
    first, second = lam[:, 0, 0], lam[:, 0, 1]
    b1, b0, b2, dd = a1[:, 0], a0[:, 0], a2[:, 0], disc[:, 0]
    quadratic = (np.abs(dd) >= _TIE * (b1 * b1 + np.abs(4 * b2 * b0))) & (
        np.abs(np.abs(first) - np.abs(second)) >= _TIE * (np.abs(first) + np.abs(second))
    )
    conditioned = np.where(
        couple[:, 0],
        by_couples_clear,
        np.where(linear[:, 0], np.abs(b1) >= CLEAR_RANK * np.abs(b0), quadratic),
    )
    return out, done | conditioned


def _through_pivot(
    w: FloatArray, couples: FloatArray, pivot: FloatArray, scale: float
) -> FloatArray:
    """``w + Σ α_j c_j`` (N, 6) for the couples ``c`` (N, k, 6; zero rows are no couple)
    whose moment about ``pivot`` (N, 3) is least: ``m + Σ α_j n_j`` nearest ``pivot × s``
    in least squares (the couples' moments, SVD-based ``pinv``: well conditioned, the
    couples of a system being independent). Where the coset has a line through the pivot
    this is that line to rounding, also where every couple is nearly normal to ``s``
    (there the pitch alone would move the line far away: the SMG's forearm force near
    vertical). Couples (``w``'s direction part at most ``DEFAULT_LINE_TOL``) are kept."""
    s, m = w[:, :3], w[:, 3:]
    axes = np.swapaxes(couples[..., 3:], 1, 2)  # (N, 3, k): the couples' moments
    alpha = np.einsum("nki,ni->nk", np.linalg.pinv(axes), cross(pivot, s) - m)
    moved = w + np.einsum("nk,nki->ni", alpha, couples)
    keep = np.isinf(pitches(w, scale))
    return np.asarray(np.where(keep[:, None], w, moved))


def settled(relative: FloatArray, rank: int) -> npt.NDArray[np.bool_]:
    """Where relative singular values (N, k), largest first, give ``rank`` clearly: the
    ``rank``-th at least ``CLEAR_RANK`` and the next at most ``ROUNDING`` (a structural
    zero), so no threshold between them (a tolerance or its accuracy) decides otherwise."""
    ok = np.ones(relative.shape[0], dtype=bool)
    if 0 < rank <= relative.shape[1]:
        ok &= relative[:, rank - 1] >= CLEAR_RANK
    if rank < relative.shape[1]:
        ok &= relative[:, rank] <= ROUNDING
    return ok


def orientation_signs(rows: FloatArray, reference: FloatArray) -> FloatArray:
    """+1 where det(rows · referenceᵀ) ≥ 0, else -1, for stacks of k rows (N, k, 6)
    against ``reference`` (N, k, 6) or (k, 6): the orientation of the span of each
    stack relative to the reference rows (+1 for k = 0)."""
    n, k = rows.shape[:2]
    if k == 0:
        return np.ones(n)
    value = np.linalg.det(rows @ np.swapaxes(reference, -1, -2))
    return np.where(value >= 0, 1.0, -1.0)


def constraint_lines(
    system: FloatArray,
    scale: float,
    tol: float,
    rank: int | None = None,
    direction_rank: int | None = None,
) -> tuple[FloatArray, int, int, npt.NDArray[np.bool_]]:
    """A basis of each screw system (N, k, 6) preferring lines, in its canonical form.

    An orthonormal basis of the system (:func:`gcasing.screws.orthonormal_rows`); with
    two rows or more, its couples first (the combinations with no direction part, from
    the SVD of the direction parts), then each remaining screw replaced by a zero-pitch
    element of its coset (:func:`lines_in_coset`, against the rows after it and the
    lines found). Each row is signed canonically (:func:`canonical_signs`), and the
    basis oriented canonically (det(C F_rᵀ) ≥ 0, C the rows in coordinates (s, m/L),
    F_r the first rows of a fixed generic frame; the last row turned if needed).

    ``rank`` and ``direction_rank`` (of the system and of its direction part) are the
    structure's where given (a stack of poses of one structure); else each is decided
    at ``tol`` for a stack of one (a single pose). Returns the lines (N, rank, 6), the
    two ranks and where every decision is clear (ranks :func:`settled`, each coset's
    line found clearly).
    """
    n = system.shape[0]
    basis, ranks, relative = orthonormal_rows(system, scale, tol)
    clear = np.ones(n, dtype=bool)
    if rank is None:
        rank = int(ranks[0]) if n else 0
    else:
        clear &= (ranks == rank) & settled(relative, rank)
    basis = basis[:, :rank]
    if rank < 2:
        lines = basis  # one row: its own line
        direction_rank = rank if direction_rank is None else direction_rank
    else:
        # Couples: combinations with zero direction part (right singular vectors of the
        # direction parts beyond their rank).
        _, sigma, vt = np.linalg.svd(np.swapaxes(basis[..., :3], 1, 2), full_matrices=True)
        top = np.maximum(1.0, sigma[:, :1])
        if direction_rank is None:
            direction_rank = int(np.sum(sigma[0] > tol * top[0])) if n else 0
        else:
            clear &= settled(sigma / top, direction_rank)
        if direction_rank == 0:
            # A system of couples only: kept as it is (an SVD of the rounding noise in its
            # direction part would only turn it arbitrarily).
            lines = basis
        else:
            found = list(np.swapaxes(vt[:, direction_rank:] @ basis, 0, 1))
            rest = list(np.swapaxes(vt[:, :direction_rank] @ basis, 0, 1))
            while rest:
                w = rest.pop(0)
                others = rest + found
                stacked = np.stack(others, axis=1) if others else np.zeros((n, 0, 6))
                line, ok = lines_in_coset(w, stacked, scale)
                clear &= ok
                found.append(line)
            lines = np.stack(found, axis=1)
    lines = lines * canonical_signs(lines.reshape(-1, 6), scale).reshape(n, rank)[..., None]
    if rank >= 2:
        turn = orientation_signs(scaled_rows(lines, scale), _REFERENCE_FRAME[:rank])
        lines[:, -1] *= turn[:, None]
    return lines, rank, int(direction_rank), clear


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


def normalised(rows: FloatArray, scale: float) -> FloatArray:
    """Rows (..., 6), moments already about the platform point, made dimensionless: moments
    over ``scale``, each row divided by the norm of its direction part (of its moment
    part for couples), so forces and couples become unit lines; zero rows stay zero."""
    out = scaled_rows(rows, scale)
    s = np.linalg.norm(out[..., :3], axis=-1)
    m = np.linalg.norm(out[..., 3:], axis=-1)
    size = np.where(s > 1e-12 * m, s, m)
    return np.asarray(out / np.where(size > 0, size, 1.0)[..., None])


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
        det = np.linalg.det(matrix)
    else:
        sigma = np.linalg.svd(matrix, compute_uv=False)
        det = np.full(n, np.nan)
    top = sigma[:, 0]
    ratio = sigma[:, 5] / np.where(top > 0, top, 1.0) if sigma.shape[1] >= 6 else np.zeros(n)
    rank = np.sum(sigma > tol * sigma[:, :1], axis=1)
    return np.asarray(sigma), np.asarray(ratio), np.asarray(rank), np.asarray(det)


# --- per-pose helpers (stacks of one) -------------------------------------------------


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
    """Describe a wrench as a force, a couple or a general screw (normalised), its point
    the one nearest ``origin`` (:func:`governing_lines` on a stack of one)."""
    moved = bool(np.any(origin))
    about = _moved_screws(screw, -origin) if moved else screw
    line = {key: value[0] for key, value in governing_lines(about[None], length_scale).items()}
    kind = ("force", "couple", "screw")[int(line["kind"])]
    unit = _moved_screws(line["screw"], origin) if moved else line["screw"]
    point = None if kind == "couple" else line["point"] + origin
    return Wrench(
        leg, role, unit, kind, line["direction"], point, float(line["pitch"]), joint, branch
    )


def normalised_rows(rows: FloatArray, origin: FloatArray, length_scale: float) -> FloatArray:
    """Rows made dimensionless: moments about ``origin`` over ``length_scale``, unit norm.

    Each row is divided by the norm of its direction part (the norm of its moment
    part for couples), so forces and couples become unit lines (:func:`normalised`).
    """
    return normalised(_moved_screws(rows, -origin), length_scale)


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


def leg_pivots(robot: Robot, poses: FloatArray) -> FloatArray:
    """Each leg's platform pivot (N, legs, 3) at poses (N, 6), about the platform point:
    where the leg meets the far body, the mean of its branches' attachments (for a leg
    mounted on the base, on the platform: ``R a``; for one mounted on the platform, on
    the base: ``a - p``).

    An actuation force is reciprocal to the leg's joints at that end, so it meets their
    axes; where the constraint couples leave it free to move, its line is taken through
    the pivot (:func:`lines_in_coset`), as the paper draws both forces of an SMG leg
    through ``r_i2``, its platform R joint's point (Sec. V.C, Eq. (32)).
    """
    rotations = rotations_from_poses(poses)
    out = np.zeros((poses.shape[0], len(robot.legs), 3))
    for i, leg in enumerate(robot.legs):
        attachment = np.mean([b.attachment for b in leg.branches], axis=0)
        if leg.mount == "platform":
            out[:, i] = attachment - poses[:, :3]
        else:
            out[:, i] = rotations @ attachment
    return out


# --- per leg --------------------------------------------------------------------------


def chain_transmission(
    screws: FloatArray,
    passive: Sequence[int],
    acting: Sequence[Sequence[int]],
    scale: float,
    tol: float,
    subset: tuple[int, ...] | None,
    locked_rank: int | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, list[FloatArray], list[FloatArray]]:
    """What one chain transmits with its actuators locked, on a stack of poses.

    ``screws`` (N, rows, 6) are the chain's joint screws (moments about the platform
    point); ``passive`` the rows of its passive joints, ``acting`` the rows of each
    actuated joint. The wrenches reciprocal to the passive screws are the chain's
    locked wrenches (:func:`gcasing.screws.reciprocal_rows` on ``subset``, the
    structure's independent rows); ``locked_rank`` is the passive screws' rank the
    caller expects (a scan's home rank), or ``None`` for the stack's own (one pose).
    Per actuated joint, its chain force is the least-norm locked wrench doing unit work
    on that joint and none on the chain's other actuated joints (Sec. III.B).

    Returns the locked wrenches (N, 6 - r, 6), the rank, its lower bound and the part
    beyond it (``reciprocal_rows``), the chain forces (N, 6) and whether each solves
    its equations exactly (N,).
    """
    basis, rank, floor, beyond = reciprocal_rows(screws[:, list(passive)], scale, tol, subset)
    locked = basis[:, (int(rank[0]) if locked_rank is None else locked_rank) :]
    forces, exact = [], []
    for m, rows in enumerate(acting):
        others = [row for o, joint in enumerate(acting) if o != m for row in joint]
        G = reciprocal_products(locked, screws[:, [*rows, *others]])
        target = np.zeros(G.shape[2])
        target[0] = 1.0
        coeffs, solved = least_norm(np.swapaxes(G, 1, 2), target)
        forces.append(combine(coeffs[:, None], locked)[:, 0])
        exact.append(solved)
    return locked, rank, floor, beyond, forces, exact


def leg_system(
    transmitted: Sequence[FloatArray],
    actuated: FloatArray,
    scale: float,
    tol: float,
    system_rank: int | None = None,
) -> tuple[
    FloatArray,
    FloatArray,
    FloatArray,
    FloatArray,
    list[FloatArray],
    list[FloatArray],
    list[FloatArray],
]:
    """A leg's wrench system and its actuation wrenches, on a stack of poses.

    ``transmitted``: every chain's locked wrenches (:func:`chain_transmission`), whose
    span is the leg's system (an orthonormal basis, :func:`gcasing.screws.orthonormal_rows`;
    ``system_rank`` as for ``locked_rank`` there); ``actuated`` (N, a, 6): the leg's
    actuated joint screws. Returns the system (N, k, 6), its rank and relative singular
    values, G^T (N, a, k) (the reciprocal products of the actuated screws with the
    system), and per actuated joint the least-norm wrench of the system doing unit work
    on it and none on the others — outside the constraint system, Sec. III.B — with
    whether it solves its equations exactly and the size of its coefficients.
    """
    basis, rank, relative = orthonormal_rows(np.concatenate(list(transmitted), axis=1), scale, tol)
    system = basis[:, : (int(rank[0]) if system_rank is None else system_rank)]
    GT = np.swapaxes(reciprocal_products(system, actuated), 1, 2)
    wrenches, exact, sizes = [], [], []
    for a in range(GT.shape[1]):
        target = np.zeros(GT.shape[1])
        target[a] = 1.0
        coeffs, solved = least_norm(GT, target)  # least norm: outside the constraints
        wrenches.append(combine(coeffs[:, None], system)[:, 0])
        exact.append(solved)
        sizes.append(np.linalg.norm(coeffs, axis=1))
    return system, rank, relative, GT, wrenches, exact, sizes


@dataclass(frozen=True)
class LegLayout:
    """Where a leg's joints sit in the screw rows of its chains (a chain's rows are its
    joints' screws in order, :meth:`gcasing.kinematics.assembled.ChainScrews.stacked`)."""

    passive: tuple[tuple[int, ...], ...]  # per chain, the rows of its passive joints
    acting: tuple[tuple[tuple[int, ...], ...], ...]  # per chain, each actuated joint's rows
    acting_names: tuple[tuple[str, ...], ...]  # per chain, those joints' names
    actuated: tuple[tuple[int, tuple[int, ...]], ...]  # the leg's actuated joints: (chain, rows)
    names: tuple[str, ...]  # their names, in that order
    generic: tuple[int, ...]  # per chain, its generic rank (SS rods count one row less)

    @classmethod
    def of(cls, chains: Sequence[ChainScrews]) -> LegLayout:
        passive, acting, acting_names, actuated, names, generic = [], [], [], [], [], []
        for c, chain in enumerate(chains):
            bounds = np.cumsum([0] + [j.screws.shape[0] for j in chain.joints]).tolist()
            rows = [tuple(range(bounds[n], bounds[n + 1])) for n in range(len(chain.joints))]
            passive.append(
                tuple(
                    r
                    for j, jr in zip(chain.joints, rows, strict=True)
                    if not j.actuated
                    for r in jr
                )
            )
            acting.append(
                tuple(jr for j, jr in zip(chain.joints, rows, strict=True) if j.actuated)
            )
            acting_names.append(tuple(j.joint for j in chain.joints if j.actuated))
            for j, jr in zip(chain.joints, rows, strict=True):
                if j.actuated and j.joint not in names:
                    names.append(j.joint)
                    actuated.append((c, jr))
            rods = sum(1 for j in chain.joints if j.type == "SS")
            generic.append(min(6, bounds[-1] - rods))
        return cls(
            tuple(passive),
            tuple(acting),
            tuple(acting_names),
            tuple(actuated),
            tuple(names),
            tuple(generic),
        )


@dataclass(frozen=True)
class LegRanks:
    """The ranks and choices of a leg's wrench systems, as one pose decides them: a scan
    takes the home pose's for every pose (:func:`leg_stack`)."""

    chains: tuple[int, ...]  # each chain's joint screws
    locked: tuple[int, ...]  # each chain's passive screws
    system: int  # the leg's wrench system
    constraint: int  # its constraint system
    direction: int  # the constraint system's direction part
    couples: tuple[bool, ...]  # per constraint line: a couple (else a force or a screw)
    chain_span: int  # the chain forces that solved their equations


@dataclass
class LegStack:
    """One leg's wrench systems on a stack of N poses (:func:`leg_stack`)."""

    constraint: FloatArray  # (N, c, 6): the constraint lines (constraint_lines)
    actuation: list[FloatArray]  # per actuated joint (N, 6): its actuation line
    solved: list[npt.NDArray[Any]]  # (N,) bool: where its equations were solved exactly
    sizes: list[FloatArray]  # the size of its coefficients in the system
    chain_forces: list[FloatArray]  # per chain and actuated joint in it (N, 6)
    chain_solved: list[npt.NDArray[Any]]
    ranks: LegRanks  # as given, or as the pose decided them (a stack of one)
    clear: npt.NDArray[np.bool_]  # (N,): every rank and choice the given ranks', clearly


def _chain_rank_clear(
    screws: FloatArray,
    layout: LegLayout,
    c: int,
    ranks: LegRanks,
    locked: FloatArray,
    smallest: FloatArray,
    scale: float,
    tol: float,
) -> npt.NDArray[np.bool_]:
    """Where chain ``c`` has the rank ``ranks.chains[c]`` clearly (:func:`settled`), as
    :func:`gcasing.screws.orthonormal_rows` of its screws shows.

    With one actuated screw a on passive screws P of rank r (rows normalised), the
    chain has rank r + 1 exactly when a leaves the span of P, and then
    sigma_{r+1} >= |a_perp| min(sigma_r(P), 0.73) / 2 while sigma_1 <= sqrt(r + 1);
    |a_perp| is a's part along the locked wrenches, ``smallest`` is sigma_r(P).
    Where that bound proves the rank clear (all but a sliver of poses), no SVD is
    needed; elsewhere it is done.
    """
    r, acting, rank = ranks.locked[c], layout.acting[c], ranks.chains[c]
    if not (len(acting) == 1 and len(acting[0]) == 1 and rank == r + 1):
        _, found, relative = orthonormal_rows(screws, scale, tol)
        return np.asarray((found == rank) & settled(relative, rank))
    a = screws[:, acting[0][0]]
    size = np.linalg.norm(scaled_rows(a, scale), axis=1)
    # Reciprocal products of unit locked rows with a: scale |a_scaled| times the
    # cosine between a (swapped, scaled) and each unit null direction.
    along = reciprocal_products(locked, a[:, None, :])[:, :, 0] / (scale * size[:, None])
    bound = np.linalg.norm(along, axis=1) * np.minimum(smallest, 0.73) / (2 * np.sqrt(r + 1))
    ok = bound >= CLEAR_RANK
    doubt = np.flatnonzero(~ok)
    if len(doubt):
        _, found, relative = orthonormal_rows(screws[doubt], scale, tol)
        ok[doubt] = (found == rank) & settled(relative, rank)
    return np.asarray(ok)


def leg_stack(
    screws: Sequence[FloatArray],
    layout: LegLayout,
    scale: float,
    tol: float,
    subsets: Sequence[tuple[int, ...] | None],
    ranks: LegRanks | None = None,
    pivot: FloatArray | None = None,
) -> LegStack:
    """One leg's wrench systems on a stack of poses: Sec. III.B's construction, the one
    implementation the per-pose verdict runs on a stack of one and a scan on N poses.

    ``screws``: each chain's joint screws (N, rows, 6), moments about the platform
    point; ``subsets``: per chain, the passive rows whose QR gives its locked wrenches
    (:func:`gcasing.screws.reciprocal_rows`; ``None`` for its own pivots). Per chain,
    its locked wrenches and, per actuated joint in it, its chain force
    (:func:`chain_transmission`); their span is the leg's wrench system, and per
    actuated joint the least-norm wrench of it doing unit work on that joint only
    (:func:`leg_system`); the constraint system, the combinations doing no work on any
    actuated joint, as lines (:func:`constraint_lines`); each actuation wrench made a
    line in its coset of the constraint system (:func:`lines_in_coset`), through the
    leg's platform ``pivot`` (N, 3) where the coset has such a line (:func:`leg_pivots`).

    ``ranks`` (a structure's, for a stack of poses) fixes every rank; ``clear`` then
    marks the poses where each is the pose's own clearly (:func:`settled`, the kernels'
    bounds), each choice too. Without ``ranks`` (a stack of one) the pose decides them
    at ``tol`` and returns them.
    """
    n = screws[0].shape[0] if screws else 1
    clear = np.ones(n, dtype=bool)
    decide = ranks is None
    chain_ranks, locked_ranks = [], []
    transmitted, chain_forces, chain_solved = [], [], []
    for c, rows in enumerate(screws):
        expected = None if ranks is None else ranks.locked[c]
        locked, rank, floor, beyond, forces, exact = chain_transmission(
            rows, layout.passive[c], layout.acting[c], scale, tol, subsets[c], expected
        )
        transmitted.append(locked)
        chain_forces.extend(forces)
        chain_solved.extend(exact)
        if ranks is None:
            chain_ranks.append(int(orthonormal_rows(rows, scale, tol)[1][0]))
            locked_ranks.append(int(rank[0]))
        else:
            # The rank clear (the kept relative singular value at least CLEAR_RANK, the
            # next a structural zero), by the kernel's bounds; floor bounds sigma_r /
            # sigma_1 from below, and sigma_1 >= 1 (unit rows): a bound of sigma_r itself.
            clear &= (rank == expected) & (floor >= CLEAR_RANK) & (beyond <= ROUNDING)
            clear &= _chain_rank_clear(rows, layout, c, ranks, locked, floor, scale, tol)
            for solved in exact:
                clear &= solved
    acting = np.concatenate(
        [np.zeros((n, 0, 6))] + [screws[c][:, list(rows)] for c, rows in layout.actuated], axis=1
    )
    system, rank, relative, GT, wrenches, exact, sizes = leg_system(
        transmitted, acting, scale, tol, None if ranks is None else ranks.system
    )
    system_rank = int(rank[0]) if ranks is None else ranks.system
    if ranks is not None:
        clear &= (rank == system_rank) & settled(relative, system_rank)
    solved_forces = [f for f, ok in zip(chain_forces, chain_solved, strict=True) if ok[0]]
    if ranks is None:
        chain_span = (
            int(orthonormal_rows(np.stack(solved_forces, axis=1), scale, tol)[1][0])
            if solved_forces
            else 0
        )
    else:
        chain_span = ranks.chain_span
        if len(chain_forces) == system_rank:
            # The chain forces are a representation where they span the system.
            _, found, relative = orthonormal_rows(np.stack(chain_forces, axis=1), scale, tol)
            clear &= (found == chain_span) & settled(relative, chain_span)
    # Constraint: combinations doing no work on any actuated joint.
    source = system  # a leg with no actuated joint: its whole system
    if GT.shape[1] and GT.shape[2]:
        largest = np.maximum(1.0, np.max(np.abs(GT), axis=(1, 2)))
        sg, vt = null_space_rows(GT)
        found = np.sum(sg > 1e-9 * largest[:, None], axis=1)
        kept = int(found[0]) if ranks is None else system_rank - ranks.constraint
        if ranks is not None:
            clear &= (found == kept) & settled(sg / largest[:, None], kept)
        source = combine(vt[:, kept:], system)
    constraint, count, direction, lines_clear = constraint_lines(
        source,
        scale,
        tol,
        None if ranks is None else ranks.constraint,
        None if ranks is None else ranks.direction,
    )
    if ranks is None:
        couples = tuple(bool(x) for x in np.isinf(pitches(constraint[0], scale)))
    else:
        clear &= lines_clear
        couples = ranks.couples
        # Each line a couple where its direction part is within the rank tolerance (the
        # per-pose one, or its accuracy), as the structure has it: clearly so, or not.
        force = np.linalg.norm(unit_rows(constraint, scale)[..., :3], axis=2)
        for i, couple in enumerate(couples):
            clear &= (force[:, i] <= ROUNDING) if couple else (force[:, i] >= CLEAR_RANK)
    actuation = []
    for w, solved in zip(wrenches, exact, strict=True):
        line, ok = lines_in_coset(w, constraint, scale, pivot)
        actuation.append(line)
        if ranks is not None:
            clear &= ok & solved.astype(bool)
    decided = (
        LegRanks(
            chains=tuple(chain_ranks),
            locked=tuple(locked_ranks),
            system=system_rank,
            constraint=count,
            direction=direction,
            couples=couples,
            chain_span=chain_span,
        )
        if decide
        else ranks
    )
    assert decided is not None
    return LegStack(
        constraint, actuation, exact, sizes, chain_forces, chain_solved, decided, clear
    )


def _leg_wrenches(
    robot: Robot,
    leg_name: str,
    chains: Sequence[ChainScrews],
    origin: FloatArray,
    tol: float,
    previous: LegWrenches | None = None,
    subsets: tuple[tuple[int, ...], ...] | None = None,
    pivot: FloatArray | None = None,
) -> LegWrenches:
    """One leg's wrench systems at a pose: :func:`leg_stack` on a stack of one, its
    ranks the pose's own, described in words (a leg singularity where a chain's rank
    or an actuation wrench fails)."""
    scale = robot.length_scale
    layout = LegLayout.of(chains)
    every = [chain.stacked() for chain in chains]
    # The structure's independent rows (as the batched scan takes them), else this
    # pose's own.
    used = (
        list(subsets)
        if subsets is not None and len(subsets) == len(chains)
        else [
            independent_rows(rows[list(p)], scale)
            for rows, p in zip(every, layout.passive, strict=True)
        ]
    )
    stack = leg_stack(
        [rows[None] for rows in every],
        layout,
        scale,
        tol,
        used,
        pivot=None if pivot is None else pivot[None],
    )
    ranks = stack.ranks
    reasons: list[str] = []
    chain_ranks = []
    for chain, r, generic in zip(chains, ranks.chains, layout.generic, strict=True):
        chain_ranks.append((chain.branch, r, generic))
        if r < generic:
            reasons.append(
                f"the joint screws of chain {leg_name}/{chain.branch} have rank {r} instead of "
                f"{generic} (a leg singularity)"
            )
    line_of = functools.partial(governing_line, leg=leg_name, origin=origin, length_scale=scale)
    chain_actuation: list[Wrench] = []
    forces = iter(zip(stack.chain_forces, stack.chain_solved, strict=True))
    for c, chain in enumerate(chains):
        for name in layout.acting_names[c]:
            force, solved = next(forces)
            if ranks.locked[c] < 6 and solved[0]:
                chain_actuation.append(
                    line_of(force[0], role="actuation", joint=name, branch=chain.branch)
                )
    lines: list[FloatArray] = list(stack.constraint[0])
    if previous is not None:
        lines = _aligned(lines, [w.screw for w in previous.constraint], origin, scale)
    actuation: list[Wrench] = []
    for name, line, solved, size in zip(
        layout.names, stack.actuation, stack.solved, stack.sizes, strict=True
    ):
        # In a chain found singular, an actuation wrench that does work on its joint
        # only at a thousandth of its size has turned into the constraint system (the
        # Orthoglide's link force normal to its slider): its sign and size would be
        # rounding's.
        degenerate = bool(reasons) and float(size[0]) > 1e3
        if ranks.system == 0 or degenerate or not solved[0]:
            reasons.append(
                f"actuated joint {name!r} of leg {leg_name} can transmit no wrench of its own: "
                "its actuation wrench is undefined (a leg singularity)"
            )
            continue
        actuation.append(line_of(line[0], role="actuation", joint=name))
    constraint = tuple(line_of(c, role="constraint") for c in lines)
    return LegWrenches(
        leg=leg_name,
        constraint=constraint,
        actuation=tuple(actuation),
        chain_actuation=tuple(chain_actuation),
        chain_ranks=tuple(chain_ranks),
        singular=bool(reasons),
        reason="; ".join(reasons),
        chain_forces_span=len(chain_actuation) == ranks.system > 0
        and ranks.chain_span == ranks.system,
        subsets=tuple(used),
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


def canonical_signs(screws: FloatArray, scale: float) -> FloatArray:
    """+1 or -1 for each screw (N, 6): the sign that makes its dimensionless form point
    along the fixed generic direction ``_REFERENCE``. An SVD's sign can flip under
    rounding when singular values tie; this choice does not (it fails only for screws
    normal to that direction)."""
    return np.where(scaled_rows(screws, scale) @ _REFERENCE >= 0, 1.0, -1.0)


def _canonical_sign(screw: FloatArray, scale: float) -> float:
    """:func:`canonical_signs` of one screw."""
    return float(canonical_signs(screw[None], scale)[0])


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
    if orientation_signs(turned[None], old)[0] < 0:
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
    out[..., 3:] += cross(offset, out[..., :3])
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
    """:func:`principal_rows` of ``rows`` (about ``origin``) on a stack of one, as wrenches."""
    about = np.array([_moved_screws(w.screw, -origin) for w in rows])[None]
    basis, _, chosen, _ = principal_rows(about, k, scale)
    return [
        governing_line(
            _moved_screws(screw, origin),
            leg=rows[i].leg,
            role=rows[i].role,
            origin=origin,
            length_scale=scale,
        )
        for screw, i in zip(basis[0], chosen, strict=True)
    ]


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
    if orientation_signs(new[None], reference)[0] >= 0:
        return rows
    last = rows[-1]
    turned = dataclasses.replace(last, screw=-last.screw, direction=-last.direction)
    return [*rows[:-1], turned]


def _free_sigma(robot: Robot, rows: Sequence[Wrench], pose: FloatArray, scale: float) -> float:
    """:func:`free_coordinate_sigma` of one pose's constraint rows (about the platform point)."""
    lines = normalised(np.array([w.screw for w in rows]).reshape(1, -1, 6), scale)
    return float(free_coordinate_sigma(lines, pose[None], robot.free_pose())[0])


def _free_reason(
    robot: Robot, legs: Sequence[LegWrenches], assembly: Assembly, scale: float, sigma: float
) -> str:
    """Why the task's serial singularity holds, naming the chains of the legs whose
    constraint wrenches resist the task's motion (those doing work on its twists)."""
    pose = assembly.pose[None]
    task = pose_twists(pose, pose[:, :3])[:, [POSE_COORDINATES.index(c) for c in robot.task]]
    free = ", ".join(POSE_COORDINATES[k] for k in robot.free_pose())
    named = []
    for lw in legs:
        if not lw.constraint:
            continue
        lines = normalised(np.array([w.screw for w in lw.constraint])[None], scale)
        if np.max(np.abs(reciprocal_products(lines, task))) > 1e-6:
            named += [f"{c.leg}/{c.branch}" for c in assembly.chains if c.leg == lw.leg]
    chains = ", ".join(f"chain {c}" for c in named) or "the legs"
    return (
        f"{chains}: the task coordinates {', '.join(robot.task)} do not move freely here: "
        f"the constraint wrenches do no work on the free coordinates {free} "
        f"(sigma {sigma:.3g}), so some task rate needs an unbounded rate of them (the task "
        "point at the edge of its reach: a serial singularity of the task)"
    )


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
        From :meth:`gcasing.kinematics.assembly.Kinematics.assemble` (any status).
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
    centred_legs = []
    pivots = leg_pivots(robot, assembly.pose[None])[0]
    for leg, pivot in zip(robot.legs, pivots, strict=True):
        chains = [_centred_chain(c, origin) for c in assembly.chains if c.leg == leg.name]
        before = None
        if previous is not None:
            old = next((lw for lw in previous.legs if lw.leg == leg.name), None)
            before = None if old is None else _moved_leg(old, -origin)
        hints = None if structure is None else structure.subsets_of(leg.name)
        centred = _leg_wrenches(robot, leg.name, chains, centre, tol, before, hints, pivot)
        if structure is not None:
            centred = _structural_leg(centred, structure, scale)
        centred_legs.append(centred)
    all_constraints = [w for lw in centred_legs for w in lw.constraint]
    # The paper's rows, structurally: as many constraint rows as the task leaves
    # (6 - len(task)), whatever their numerical rank at this pose, so a constraint
    # singularity keeps its 6 x 6 with det ~ 0 (Eq. (28): F1 F2 F3 M1 M2 M3).
    c_rank = _numerical_rank(all_constraints, scale, centre, tol)
    if len(all_constraints) > expected_constraint:
        # Overconstrained (the SMG's four coplanar couples span two dimensions): the
        # constraint span enters through an orthonormal basis of its principal
        # subspace, so det and sigma ratio do not depend on which dependent rows were
        # dropped.
        constraint_rows = _principal_rows(all_constraints, expected_constraint, centre, scale)
        # Which rows enter the principal basis, and so its orientation, can change from
        # one pose to the next: the basis is oriented as a whole, canonically (against
        # the reference frame) or following the previous pose's constraint rows.
        followed = (
            []
            if previous is None
            else [_moved_wrench(w, -origin) for w in previous.rows if w.role == "constraint"]
        )
        constraint_rows = _oriented_rows(constraint_rows, followed, centre, scale)
    else:
        constraint_rows = list(all_constraints)
    actuation_rows = [w for lw in centred_legs for w in lw.actuation]
    centred_rows = constraint_rows + actuation_rows
    # The matrix of the rows about the platform point, as the batch makes it.
    matrix = normalised(np.array([w.screw for w in centred_rows]).reshape(1, -1, 6), scale)
    sigmas, ratios, ranks, dets = matrix_verdict(matrix, tol)
    matrix = matrix[0]
    sigma = sigmas[0]
    sigma_ratio = float(ratios[0])
    rank = int(ranks[0])
    det = float(dets[0]) if matrix.shape[0] == 6 else None
    legs = [_moved_leg(lw, origin) for lw in centred_legs]
    rows = tuple(_moved_wrench(w, origin) for w in centred_rows)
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
        together = _numerical_rank(all_constraints + actuation_rows, scale, centre, tol)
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
    elif (free_sigma := _free_sigma(robot, constraint_rows, assembly.pose, scale)) <= tol:
        kind = "leg"
        reason = _free_reason(robot, centred_legs, assembly, scale, free_sigma)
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
        basis = list(constraint_lines(null[None], 1.0, tol)[0][0]) if nullity > 1 else [null[0]]
        twists = []
        for t in basis:
            # An SVD's sign is arbitrary: each twist is signed like a constraint wrench,
            # positive along the fixed generic direction (docs/conventions.md).
            world = t.copy() if float(t @ _REFERENCE) >= 0 else -t
            world[:3] /= scale  # back to world units, moment about the world origin
            world[3:] += cross(origin, world[:3])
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
