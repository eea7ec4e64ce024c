"""What a verdict says: the frozen results of :func:`gcasing.wrenches.evaluate`.

A :class:`Verdict` holds whether and how a pose is singular with what is needed to
reproduce it: the rows of the inverse Jacobian as governing lines (:class:`Wrench`: a
force, a couple or a screw, Sec. III.B; Eq. (28)'s ``F1 F2 F3 M1 M2 M3``), every leg's
wrench systems (:class:`LegWrenches`), the normalised matrix's numbers and, at a parallel
singularity, the platform twists the rows do not resist (:class:`Twist`). A robot's
:class:`Structure` is read from a regular verdict and keeps the rows and the class at
its leg singularities (docs/conventions.md, "Structure").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.verdict.continua import FreeMotion

__all__ = ["LegWrenches", "Structure", "Twist", "Verdict", "Wrench", "with_free_motions"]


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
    (:func:`gcasing.verdict.screw_systems.independent_rows`)."""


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
