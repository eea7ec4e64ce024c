"""The legs' wrenches and the singularity verdict at a pose (Sec. III.B, Joshi–Tsai).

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
constraint wrenches followed by the actuation wrenches (Eq. (28)). Each row is written
as a *governing line* where one exists: a finite line (a force), a line at infinity (a
couple), or else a general screw with its pitch.

:func:`evaluate` is the verdict of one pose: each leg by :func:`_leg_wrenches` (the
construction of :func:`gcasing.verdict.leg_systems.leg_stack` on a stack of one, in
words), the rows, the matrix's numbers (:mod:`gcasing.verdict.jacobian`), the kind and
its reason, and the uncontrolled twists; its result types are
:mod:`gcasing.verdict.results`', its line kernels :mod:`gcasing.verdict.lines`'.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.kinematics.assembled import Assembly, ChainScrews
from gcasing.model.robot import POSE_COORDINATES, Robot, pose_twists
from gcasing.verdict.jacobian import free_coordinate_sigma, matrix_verdict, principal_rows
from gcasing.verdict.leg_systems import LegLayout, LegRanks, LegStack, leg_pivots, leg_stack
from gcasing.verdict.lines import (
    _REFERENCE_FRAME,
    _aligned,
    _moved_screws,
    canonical_signs,
    governing_lines,
    normalised,
    normalised_rows,
    orientation_signs,
)
from gcasing.verdict.results import LegWrenches, Structure, Twist, Verdict, Wrench
from gcasing.verdict.screw_systems import independent_rows, reciprocal_products
from gcasing.verdict.twists import uncontrolled_twists

__all__ = [
    "DEFAULT_SINGULAR_TOL",
    "SIGMA_SENSITIVITY",
    "evaluate",
    "governing_line",
]

DEFAULT_SINGULAR_TOL = 1e-9
"""A pose is singular when σ_min/σ_max of the normalised wrench matrix is at most this."""

SIGMA_SENSITIVITY = 10.0
"""The accuracy of a verdict's σ-ratio (and of every rank decision) is this times the
accuracy of its assembly (:attr:`gcasing.kinematics.assembled.Assembly.accuracy`): the rows are
unit lines and couples whose directions and moments move by about the error of the
joint values and platform pose (radians, lengths over the length scale); the factor
leaves a margin of ten over what the reference robots show."""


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
    chain_ranks, reasons = _chain_rank_reasons(leg_name, chains, layout, ranks)
    line_of = functools.partial(governing_line, leg=leg_name, origin=origin, length_scale=scale)
    chain_actuation = _chain_actuation(chains, layout, stack, line_of)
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


def _chain_rank_reasons(
    leg_name: str, chains: Sequence[ChainScrews], layout: LegLayout, ranks: LegRanks
) -> tuple[list[tuple[str, int, int]], list[str]]:
    """Per chain its branch, rank and generic rank, and the reasons of a leg singularity
    where a chain's joint screws have less than their generic rank."""
    reasons: list[str] = []
    chain_ranks = []
    for chain, r, generic in zip(chains, ranks.chains, layout.generic, strict=True):
        chain_ranks.append((chain.branch, r, generic))
        if r < generic:
            reasons.append(
                f"the joint screws of chain {leg_name}/{chain.branch} have rank {r} instead of "
                f"{generic} (a leg singularity)"
            )
    return chain_ranks, reasons


def _chain_actuation(
    chains: Sequence[ChainScrews],
    layout: LegLayout,
    stack: LegStack,
    line_of: Callable[..., Wrench],
) -> list[Wrench]:
    """The chain forces (per chain and actuated joint in it) that solved their equations,
    as governing lines: the per-rod forces of Eqs. (29) and (33)."""
    chain_actuation: list[Wrench] = []
    forces = iter(zip(stack.chain_forces, stack.chain_solved, strict=True))
    for c, chain in enumerate(chains):
        for name in layout.acting_names[c]:
            force, solved = next(forces)
            if stack.ranks.locked[c] < 6 and solved[0]:
                chain_actuation.append(
                    line_of(force[0], role="actuation", joint=name, branch=chain.branch)
                )
    return chain_actuation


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


def _canonical_sign(screw: FloatArray, scale: float) -> float:
    """:func:`canonical_signs` of one screw."""
    return float(canonical_signs(screw[None], scale)[0])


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
        return _unreachable(assembly, tol, expected_constraint)
    # The accuracy model (docs/conventions.md, "Accuracy of a verdict"): every rank is
    # decided at the tolerance or at the accuracy the assembly allows, whichever is
    # coarser; a pose singular only at the coarser one is singular within accuracy.
    accuracy = SIGMA_SENSITIVITY * assembly.accuracy if np.isfinite(assembly.accuracy) else tol
    requested_tol = tol
    tol = max(tol, accuracy)
    origin, scale = assembly.pose[:3], robot.length_scale
    centred_legs = _centred_legs(robot, assembly, tol, previous, structure)
    all_constraints = [w for lw in centred_legs for w in lw.constraint]
    # The paper's rows, structurally: as many constraint rows as the task leaves
    # (6 - len(task)), whatever their numerical rank at this pose, so a constraint
    # singularity keeps its 6 x 6 with det ~ 0 (Eq. (28): F1 F2 F3 M1 M2 M3).
    c_rank = _numerical_rank(all_constraints, scale, np.zeros(3), tol)
    constraint_rows = _constraint_rows(
        all_constraints, expected_constraint, previous, origin, scale
    )
    actuation_rows = [w for lw in centred_legs for w in lw.actuation]
    centred_rows = constraint_rows + actuation_rows
    # The matrix of the rows about the platform point, as the batch makes it.
    matrix = normalised(np.array([w.screw for w in centred_rows]).reshape(1, -1, 6), scale)
    sigmas, ratios, ranks, dets = matrix_verdict(matrix, tol)
    matrix, sigma_ratio = matrix[0], float(ratios[0])
    kind, reason = _kind_and_reason(
        robot, assembly, centred_legs, constraint_rows, actuation_rows, c_rank, sigma_ratio, tol
    )
    uncontrolled: tuple[Twist, ...] = ()
    if kind in ("actuation", "constraint") and matrix.shape[0]:
        uncontrolled = uncontrolled_twists(matrix, tol, scale, origin)
    within = kind not in ("none", "unreachable") and accuracy > requested_tol
    reason += _within_accuracy(accuracy, assembly, requested_tol) if within else ""
    return Verdict(
        status="assembled",
        kind=kind,
        det=float(dets[0]) if matrix.shape[0] == 6 else None,
        sigma_ratio=sigma_ratio,
        rank=int(ranks[0]),
        tolerance=requested_tol,
        constraint_rank=c_rank,
        expected_constraint_rank=expected_constraint,
        rows=tuple(_moved_wrench(w, origin) for w in centred_rows),
        legs=tuple(_moved_leg(lw, origin) for lw in centred_legs),
        origin=origin.copy(),
        singular_values=np.asarray(sigmas[0], dtype=float),
        uncontrolled=uncontrolled,
        reason=reason,
        accuracy=accuracy,
        within_accuracy=within,
    )


def _within_accuracy(accuracy: float, assembly: Assembly, requested_tol: float) -> str:
    """What a verdict singular only within its ``accuracy`` adds to its reason."""
    return (
        f"; singular within accuracy {accuracy:.2g} (the assembly is known to "
        f"{assembly.accuracy:.2g}; the tolerance {requested_tol:.2g} cannot be resolved)"
    )


def _unreachable(assembly: Assembly, tol: float, expected_constraint: int) -> Verdict:
    """The verdict of a pose that does not assemble, with the assembly's message."""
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


def _centred_legs(
    robot: Robot,
    assembly: Assembly,
    tol: float,
    previous: Verdict | None,
    structure: Structure | None,
) -> list[LegWrenches]:
    """Every leg's wrench systems (:func:`_leg_wrenches`), about the platform point.

    Every choice of basis (least-norm solutions, orthonormal bases, line representatives)
    is made in coordinates centred on the platform reference point, with moments over the
    length scale, so the verdict does not depend on where the world origin is or on units.
    """
    origin = assembly.pose[:3]
    scale = robot.length_scale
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
    return centred_legs


def _constraint_rows(
    all_constraints: list[Wrench],
    expected_constraint: int,
    previous: Verdict | None,
    origin: FloatArray,
    scale: float,
) -> list[Wrench]:
    """The constraint rows of the inverse Jacobian (about the platform point): the legs'
    constraint wrenches, or, when they are more than ``expected_constraint``, an
    oriented orthonormal basis of their principal subspace."""
    centre = np.zeros(3)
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
    return constraint_rows


def _kind_and_reason(
    robot: Robot,
    assembly: Assembly,
    centred_legs: list[LegWrenches],
    constraint_rows: list[Wrench],
    actuation_rows: list[Wrench],
    c_rank: int,
    sigma_ratio: float,
    tol: float,
) -> tuple[str, str]:
    """The kind of an assembled pose's verdict and the sentence saying why: a leg
    singularity first, then a constraint singularity (the constraint wrenches' rank
    ``c_rank`` is not 6 - len(task)), an actuation singularity (σ-ratio at most ``tol``
    with the constraints intact), the task's serial singularity, else regular."""
    expected_constraint = 6 - len(robot.task)
    scale = robot.length_scale
    centre = np.zeros(3)
    all_constraints = [w for lw in centred_legs for w in lw.constraint]
    if any(lw.singular for lw in centred_legs):
        kind = "leg"
        reason = "; ".join(lw.reason for lw in centred_legs if lw.singular)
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
        rows = len(constraint_rows) + len(actuation_rows)
        reason = f"the {rows} governing lines are independent (sigma ratio {sigma_ratio:.3g})"
    return kind, reason
