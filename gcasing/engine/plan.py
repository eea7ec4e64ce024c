"""The home plan of a scan, and the same plan as integer tables for the compiled verdict.

:class:`Plan` is the structure of the home pose's verdict that the batch of
:class:`gcasing.engine.scan.BatchEvaluator` assumes (:func:`make_plan` reads it off the
home pose's per-pose result); :func:`coded_plan` writes it as
the arrays :func:`gcasing.engine.pose_kernel.pose_verdict` reads (nothing generated per
robot), or says why the compiled verdict does not cover it yet (those plans keep the
numpy batch path; docs/performance.md, "#25 compiled engine").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.classify import DEFAULT_CASE_TOL
from gcasing.engine.kernels import IntArray
from gcasing.engine.pose_kernel import (
    M_ACTUATIONS,
    M_CHAIN_FORCES,
    M_CHOSEN,
    M_CLASS,
    M_CONSTRAINTS,
    M_COUPLES,
    M_FORCES,
    M_PRINCIPAL,
    M_REFERENCE,
    M_THREE,
    M_THREE_AT,
    META,
    O_LINES,
)
from gcasing.verdict.analysis import Analyzer, PoseResult
from gcasing.verdict.jacobian import principal_rows
from gcasing.verdict.leg_systems import LegLayout, LegRanks, leg_pivots, leg_stack
from gcasing.verdict.lines import _moved_screws
from gcasing.wrenches import _centred_chain


@dataclass
class LegPlan:
    name: str
    chains: list[int]  # the leg's chains among the kinematics' tips
    layout: LegLayout
    subsets: list[tuple[int, ...] | None]  # per chain, the structure's independent rows
    ranks: LegRanks  # as the home pose decides them (verdict.leg_systems.leg_stack)


@dataclass
class Plan:
    legs: list[LegPlan]
    counts: tuple[int, int]  # constraint couples, actuation forces at home
    klass: str
    # Lines are indexed in one list: every leg's constraint and actuation wrenches, leg
    # by leg (the governing lines), then every chain force (the chain forces).
    three_order: list[int] | None  # the class-III representation's rows, in its order
    six_forces: list[tuple[list[int], frozenset[tuple[int, int]]]]  # see BatchEvaluator
    # Overconstrained: the constraint rows (legs' rows, in order) the principal basis of
    # their span is built from (verdict.jacobian.principal_rows); None otherwise.
    principal: list[int] | None
    # The constraint rows of the matrix in groups oriented as a whole along the walk:
    # (leg, rows) per leg with constraints, or (None, rows) for the principal basis.
    groups: list[tuple[str | None, list[int]]]


def make_plan(analyzer: Analyzer, result: PoseResult, tol: float) -> Plan | None:
    """The plan of a robot's batch from its home pose's per-pose ``result`` (``None``
    where the batch cannot follow it: a singular home, a leg singular there, an
    unclear principal basis, a class-II pairing or representation rows it cannot
    tell apart)."""
    robot = analyzer.robot
    home, verdict, classification = result, result.verdict, result.classification
    if home.kind != "none" or verdict is None or classification is None:
        return None
    assert home.assembly is not None
    scale = robot.length_scale
    origin = home.assembly.pose[:3]
    every_constraint = [w for lw in verdict.legs for w in lw.constraint]
    expected = 6 - len(robot.task)
    principal = None
    if len(every_constraint) > expected:
        # Overconstrained: the matrix takes an orthonormal basis of the constraints'
        # principal span (verdict.jacobian.principal_rows), the same kernel on both paths
        # (couples only, as the SMG's, or with forces, as a planar or spherical
        # robot's); the batch follows it where its rows are chosen clearly at home.
        about = np.array([_moved_screws(w.screw, -origin) for w in every_constraint])[None]
        _, _, principal, clear = principal_rows(about, expected, scale)
        if not clear[0]:
            return None
    legs = _leg_plans(analyzer, result, tol)
    if legs is None:
        return None
    if classification.klass not in ("I", "II", "III", "general"):
        return None
    if classification.klass == "II":
        # The batch takes the legs' forces in pairs as they come (f11 f12, f21 f22:
        # the first arrangement classify tries); another pairing at home is refused.
        forces = [w for w in verdict.rows if w.type == "force" and w.role == "actuation"]
        primary = classification.representations[0]
        if primary.klass != "II" or [(w.leg, w.joint) for w in primary.rows[:4]] != [
            (w.leg, w.joint) for w in forces
        ]:
            return None
    found = _representations(result)
    if found is None:
        return None
    three_order, six_forces = found
    if principal is not None:
        groups: list[tuple[str | None, list[int]]] = [(None, list(range(expected)))]
    else:
        groups, at = [], 0
        for lp in legs:
            if lp.ranks.constraint:
                groups.append((lp.name, list(range(at, at + lp.ranks.constraint))))
                at += lp.ranks.constraint
    return Plan(
        legs=legs,
        counts=(
            sum(w.role == "constraint" and w.type == "couple" for w in verdict.rows),
            sum(w.role == "actuation" and w.type == "force" for w in verdict.rows),
        ),
        klass=classification.klass,
        three_order=three_order,
        six_forces=six_forces,
        principal=principal,
        groups=groups,
    )


def _leg_plans(analyzer: Analyzer, result: PoseResult, tol: float) -> list[LegPlan] | None:
    """Each leg's plan: its chains, layout, QR subsets and the ranks the home pose
    decides (``None`` where a leg is singular at home)."""
    robot = analyzer.robot
    home, verdict = result, result.verdict
    assert home.assembly is not None and verdict is not None
    scale = robot.length_scale
    origin = home.assembly.pose[:3]
    legs: list[LegPlan] = []
    structure = analyzer.structure
    pivots = leg_pivots(robot, home.assembly.pose[None])[0]
    for leg, lw, pivot in zip(robot.legs, verdict.legs, pivots, strict=True):
        if lw.singular:
            return None
        # The per-pose path's QR rows (evaluate takes them from the structure).
        hints = None if structure is None else structure.subsets_of(leg.name)
        chains = [k for k, tip in enumerate(analyzer.kinematics.tips) if tip.leg == leg.name]
        on_leg = [_centred_chain(home.assembly.chains[k], origin) for k in chains]
        layout = LegLayout.of(on_leg)
        subsets: list[tuple[int, ...] | None] = (
            [None] * len(chains) if hints is None else list(hints)
        )
        # The ranks the home pose decides, which the batch assumes.
        home_ranks = leg_stack(
            [c.stacked()[None] for c in on_leg],
            layout,
            scale,
            tol,
            subsets,
            pivot=pivot[None],
        ).ranks
        legs.append(LegPlan(leg.name, chains, layout, subsets, home_ranks))
    return legs


def _representations(
    result: PoseResult,
) -> tuple[list[int] | None, list[tuple[list[int], frozenset[tuple[int, int]]]]] | None:
    """The class-III representation's rows and the six-force representations' rows
    and parallel pairs, as indices into one list of lines (every leg's constraint and
    actuation wrenches, leg by leg, then every chain force); ``None`` where a leg's
    rows are not told apart by their keys."""
    verdict, classification = result.verdict, result.classification
    assert verdict is not None and classification is not None
    # One list of lines: the governing lines leg by leg, then the chain forces.
    source = [w for lw in verdict.legs for w in (*lw.constraint, *lw.actuation)]
    source += [w for lw in verdict.legs for w in lw.chain_actuation]
    keys = [(w.leg, w.branch, w.joint, w.role) for w in source]
    three_order = None
    six_forces = []
    for rep in classification.representations:
        if rep.klass != "III" and not all(w.type == "force" for w in rep.rows):
            continue
        if any(keys.count((w.leg, w.branch, w.joint, w.role)) != 1 for w in rep.rows):
            return None  # a leg's constraint rows are not told apart by their keys
        order = [keys.index((w.leg, w.branch, w.joint, w.role)) for w in rep.rows]
        if rep.klass == "III" and three_order is None:
            three_order = order
        if len(rep.rows) == 6 and all(
            w.type == "force" and w.role == "actuation" for w in rep.rows
        ):
            # Six actuation forces are class III wherever two pairs are parallel
            # (classify, to DEFAULT_CASE_TOL): the pairs parallel at home must stay
            # so, and no other pair may come near it.
            pairs = frozenset(
                (x, y)
                for x in range(6)
                for y in range(x + 1, 6)
                if np.linalg.norm(np.cross(rep.rows[x].direction, rep.rows[y].direction))
                <= DEFAULT_CASE_TOL
            )
            six_forces.append(([order[x] for x in range(6)], pairs))
    return three_order, six_forces


@dataclass(frozen=True)
class CodedPlan:
    """A :class:`Plan` as the compiled verdict's tables (see
    :mod:`gcasing.engine.pose_kernel`), with the numbers it runs on."""

    tables: tuple[IntArray, IntArray, IntArray, IntArray, IntArray, IntArray, IntArray]
    extra: tuple[IntArray, IntArray, IntArray]
    constraints: int  # constraint rows of the matrix
    width: int  # output columns a pose (gcasing.engine.pose_kernel's O_* layout)
    thresholds: FloatArray
    frame: FloatArray


_COVERED = ("I", "II", "III", "general")


def uncovered(plan: Plan) -> str | None:
    """Why the compiled verdict does not cover ``plan`` yet (``None``: it does)."""
    if plan.klass not in _COVERED:
        return f"class {plan.klass}"
    for leg in plan.legs:
        if any(subset is None for subset in leg.subsets):
            return "a chain without a structure subset"
        if any(len(rows) != 1 for chain in leg.layout.acting for rows in chain):
            return "an actuated joint of several screw rows"
        if len(set(leg.layout.names)) != len(leg.layout.names):
            return "an actuated joint in several chains"
    return None


def _leg_tables(
    plan: Plan, starts: IntArray, chain_rows: list[int], pool: list[int]
) -> tuple[list[list[int]], list[list[int]], list[list[int]], dict[str, tuple[int, int, int]]]:
    """The legs', chains' and actuated joints' tables of :func:`coded_plan` (their index
    lists appended to ``pool``), and per actuated joint its leg, its index among the
    actuation wrenches and its screw row."""

    def put(values: Sequence[int]) -> tuple[int, int]:
        pool.extend(int(v) for v in values)
        return len(pool) - len(values), len(values)

    legs: list[list[int]] = []
    chains: list[list[int]] = []
    acts: list[list[int]] = []
    where: dict[str, tuple[int, int, int]] = {}
    for i, leg in enumerate(plan.legs):
        first = len(chains)
        for c, k in enumerate(leg.chains):
            acting = [rows[0] for rows in leg.layout.acting[c]]
            subset = leg.subsets[c]
            assert subset is not None
            chains.append(
                [
                    int(starts[k]),
                    chain_rows[k],
                    *put(leg.layout.passive[c]),
                    *put(subset),
                    *put(acting),
                    leg.ranks.chains[c],
                    leg.ranks.locked[c],
                ]
            )
        at = len(acts)
        for a, (name, (c, rows)) in enumerate(
            zip(leg.layout.names, leg.layout.actuated, strict=True)
        ):
            acts.append([first + c, rows[0]])
            where[name] = (i, at + a, int(starts[leg.chains[c]]) + rows[0])
        couples, _ = put([int(x) for x in leg.ranks.couples])
        r = leg.ranks
        legs.append(
            [
                first,
                len(leg.chains),
                at,
                len(leg.layout.names),
                r.system,
                r.constraint,
                r.direction,
                r.chain_span,
                couples,
            ]
        )
    return legs, chains, acts, where


def coded_plan(
    plan: Plan,
    chain_rows: Sequence[int],
    actuated: Sequence[str],
    task: Sequence[int],
    free: Sequence[int],
    reference_aspect: int,
    thresholds: FloatArray,
    frame: FloatArray,
) -> CodedPlan:
    """``plan`` as tables: ``chain_rows`` the screw rows of every chain (the kinematics'
    tips, in order); ``actuated`` the names of the robot's actuated joints in order;
    ``task``, ``free`` pose-coordinate indices; the reference pose's aspect; the
    thresholds (gcasing.engine.kernels' indices) and the reference frame (7, 6)."""
    starts = np.concatenate([[0], np.cumsum(chain_rows)]).astype(np.int64)
    pool: list[int] = []
    legs, chains, acts, where = _leg_tables(plan, starts, [int(n) for n in chain_rows], pool)
    n_actuation = len(acts)
    n_c = sum(leg.ranks.constraint for leg in plan.legs)
    meta = np.zeros(META, dtype=np.int64)
    meta[M_CLASS] = {"I": 1, "II": 2}.get(plan.klass, 0)
    meta[M_CONSTRAINTS], meta[M_ACTUATIONS] = n_c, n_actuation
    meta[M_COUPLES], meta[M_FORCES] = plan.counts
    meta[M_CHAIN_FORCES] = sum(len(c) for leg in plan.legs for c in leg.layout.acting)
    rows = n_c
    if plan.principal is not None:
        rows = len(plan.groups[0][1])  # the principal basis's rows in the matrix
        meta[M_PRINCIPAL], meta[M_CHOSEN] = rows, len(pool)
        pool.extend(int(i) for i in plan.principal)
    if plan.three_order is not None:
        meta[M_THREE], meta[M_THREE_AT] = 1, len(pool)
        pool.extend(int(i) for i in plan.three_order)
    names = list(actuated)
    aspect = np.zeros((0, 3), dtype=np.int64)
    if reference_aspect != 0 and set(where) == set(names):
        meta[M_REFERENCE] = reference_aspect
        aspect = np.array([where[name] for name in names], dtype=np.int64).reshape(-1, 3)
    six = np.array([order for order, _ in plan.six_forces], dtype=np.int64).reshape(-1, 6)
    pairs = np.zeros((len(plan.six_forces), 6, 6), dtype=np.int64)
    for s, (_, parallel) in enumerate(plan.six_forces):
        for x, y in parallel:
            pairs[s, x, y] = 1

    def table(rows: list[list[int]], width: int) -> IntArray:
        return np.array(rows, dtype=np.int64).reshape(-1, width)

    return CodedPlan(
        tables=(
            table(legs, 9),
            table(chains, 10),
            table(acts, 2),
            np.array(pool, dtype=np.int64),
            meta,
            np.array(free, dtype=np.int64),
            np.array(task, dtype=np.int64),
        ),
        extra=(aspect, six, pairs),
        constraints=rows,
        width=O_LINES + 6 * rows,
        thresholds=np.ascontiguousarray(thresholds, dtype=float),
        frame=np.ascontiguousarray(frame, dtype=float),
    )
