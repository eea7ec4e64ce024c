"""A leg's wrench systems on a stack of poses: the construction of Sec. III.B.

Per chain of a leg, the wrenches it transmits with its actuators locked (reciprocal to
its passive joint screws) and, per actuated joint in it, its chain force
(:func:`chain_transmission`; the per-rod forces of Eqs. (29) and (33)); their span is
the leg's wrench system, and per actuated joint the least-norm wrench of it doing unit
work on that joint only is its actuation wrench (:func:`leg_system`); the combinations
doing no work on any actuated joint are the leg's constraint wrenches, as lines
(:func:`gcasing.verdict.lines.constraint_lines`). :func:`leg_stack` runs the whole
construction: the per-pose verdict (:func:`gcasing.wrenches.evaluate`) on a stack of one,
a scan (:mod:`gcasing.engine.scan`) on N poses with the home pose's ranks
(:class:`LegRanks`), marking where each decision is clear.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.kinematics.assembled import ChainScrews
from gcasing.model.robot import Robot, rotations_from_poses
from gcasing.verdict.lines import (
    CLEAR_RANK,
    ROUNDING,
    constraint_lines,
    lines_in_coset,
    pitches,
    settled,
)
from gcasing.verdict.screw_systems import (
    combine,
    least_norm,
    null_space_rows,
    orthonormal_rows,
    reciprocal_products,
    reciprocal_rows,
    scaled_rows,
    unit_rows,
)

__all__ = [
    "LegLayout",
    "LegRanks",
    "LegStack",
    "chain_transmission",
    "leg_pivots",
    "leg_stack",
    "leg_system",
]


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
    locked wrenches (:func:`gcasing.verdict.screw_systems.reciprocal_rows` on ``subset``, the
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
        # Sec. III.B: unit work on its own joint, none on the chain's other actuated joints.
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
    span is the leg's system (an orthonormal basis,
    :func:`gcasing.verdict.screw_systems.orthonormal_rows`; ``system_rank`` as for
    ``locked_rank`` there); ``actuated`` (N, a, 6): the leg's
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
        coeffs, solved = least_norm(GT, target)  # Sec. III.B: least norm, outside the constraints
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
    :func:`gcasing.verdict.screw_systems.orthonormal_rows` of its screws shows.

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
    (:func:`gcasing.verdict.screw_systems.reciprocal_rows`; ``None`` for its own pivots).
    Per chain, its locked wrenches and, per actuated joint in it, its chain force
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
    transmitted, chain_forces, chain_solved, chain_ranks, locked_ranks, chains_clear = (
        _chains_transmission(screws, layout, scale, tol, subsets, ranks)
    )
    clear &= chains_clear
    acting = np.concatenate(
        [np.zeros((n, 0, 6))] + [screws[c][:, list(rows)] for c, rows in layout.actuated], axis=1
    )
    system, rank, relative, GT, wrenches, exact, sizes = leg_system(
        transmitted, acting, scale, tol, None if ranks is None else ranks.system
    )
    system_rank = int(rank[0]) if ranks is None else ranks.system
    if ranks is not None:
        clear &= (rank == system_rank) & settled(relative, system_rank)
    chain_span, span_clear = _chain_span(
        chain_forces, chain_solved, system_rank, scale, tol, ranks
    )
    clear &= span_clear
    source, source_clear = _constraint_source(system, GT, system_rank, ranks)
    clear &= source_clear
    constraint, count, direction, lines_clear = constraint_lines(
        source,
        scale,
        tol,
        None if ranks is None else ranks.constraint,
        None if ranks is None else ranks.direction,
    )
    couples, couples_clear = _constraint_couples(constraint, lines_clear, scale, ranks)
    clear &= couples_clear
    actuation = []
    for w, solved in zip(wrenches, exact, strict=True):
        line, ok = lines_in_coset(w, constraint, scale, pivot)
        actuation.append(line)
        if ranks is not None:
            clear &= ok & solved.astype(bool)
    decided = (
        ranks
        if ranks is not None
        else LegRanks(
            chains=tuple(chain_ranks),
            locked=tuple(locked_ranks),
            system=system_rank,
            constraint=count,
            direction=direction,
            couples=couples,
            chain_span=chain_span,
        )
    )
    return LegStack(
        constraint, actuation, exact, sizes, chain_forces, chain_solved, decided, clear
    )


def _chains_transmission(
    screws: Sequence[FloatArray],
    layout: LegLayout,
    scale: float,
    tol: float,
    subsets: Sequence[tuple[int, ...] | None],
    ranks: LegRanks | None,
) -> tuple[
    list[FloatArray],
    list[FloatArray],
    list[FloatArray],
    list[int],
    list[int],
    npt.NDArray[np.bool_],
]:
    """:func:`leg_stack`'s first step: per chain, :func:`chain_transmission`. Returns the
    chains' locked wrenches, their chain forces and whether each solved its equations,
    the chains' ranks and their passive screws' ranks (decided at this pose without
    ``ranks``, else left empty), and where the given ranks are the poses' clearly."""
    n = screws[0].shape[0] if screws else 1
    clear = np.ones(n, dtype=bool)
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
    return transmitted, chain_forces, chain_solved, chain_ranks, locked_ranks, clear


def _chain_span(
    chain_forces: list[FloatArray],
    chain_solved: list[FloatArray],
    system_rank: int,
    scale: float,
    tol: float,
    ranks: LegRanks | None,
) -> tuple[int, npt.NDArray[np.bool_]]:
    """The rank of the chain forces that solved their equations (decided at this pose
    without ``ranks``, else the structure's), and where it is the poses' clearly (tested
    where the chain forces are as many as the system's rank: they represent it there)."""
    clear = np.ones(chain_forces[0].shape[0] if chain_forces else 1, dtype=bool)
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
    return chain_span, clear


def _constraint_source(
    system: FloatArray, GT: FloatArray, system_rank: int, ranks: LegRanks | None
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """The leg's constraint system (N, c, 6): the combinations of its ``system`` doing no
    work on any actuated joint (the null space of G^T; the whole system for a leg with no
    actuated joint), and where its dimension is the structure's clearly."""
    clear = np.ones(system.shape[0], dtype=bool)
    # Sec. III.B: the constraint wrenches do no work on any actuated joint (null G^T).
    source = system  # a leg with no actuated joint: its whole system
    if GT.shape[1] and GT.shape[2]:
        largest = np.maximum(1.0, np.max(np.abs(GT), axis=(1, 2)))
        sg, vt = null_space_rows(GT)
        found = np.sum(sg > 1e-9 * largest[:, None], axis=1)
        kept = int(found[0]) if ranks is None else system_rank - ranks.constraint
        if ranks is not None:
            clear &= (found == kept) & settled(sg / largest[:, None], kept)
        source = combine(vt[:, kept:], system)
    return source, clear


def _constraint_couples(
    constraint: FloatArray,
    lines_clear: npt.NDArray[np.bool_],
    scale: float,
    ranks: LegRanks | None,
) -> tuple[tuple[bool, ...], npt.NDArray[np.bool_]]:
    """Per constraint line, whether it is a couple (decided at this pose without
    ``ranks``, else the structure's), and where the lines (``lines_clear``, from
    :func:`gcasing.verdict.lines.constraint_lines`) and their types are the poses' clearly."""
    clear = np.ones(constraint.shape[0], dtype=bool)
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
    return couples, clear
