"""Fast scans: the verdicts of a whole grid at once, with exactly the per-pose answers.

:class:`BatchEvaluator` runs the pipeline of :func:`gcasing.wrenches.evaluate` on
stacks of poses with the very functions the per-pose path runs on stacks of one
(a leg by :func:`gcasing.wrenches.leg_stack`; :mod:`gcasing.wrenches`'
``principal_rows``, ``governing_lines``, ``matrix_verdict``; :mod:`gcasing.classify`'s
class conditions), in the same order, so on the same joint screws its numbers are
the per-pose ones (docs/conventions.md, "One verdict, on stacks"). What is its own
is the *plan* (the home pose's ranks, which it assumes) and the ``regular`` mask of
poses where every decision is the home's by a margin. It takes every robot whose
home pose is regular and whose home verdict it can follow (every bundled robot);
any other robot goes pose by pose. The batch vouches for a pose only where its
structure is the home pose's and every decision it takes is clear by a wide margin
(a σ-ratio of at least 1e-3, ranks, line types, roots and class conditions far from
their thresholds; docs/conventions.md, "Fast scans"). Every other pose — a singular
or near-singular pose, a rank change, a line changing type, a pose the batch could
not close — is evaluated by the per-pose path (:class:`gcasing.verdict.analysis.Analyzer`),
which so decides every delicate case; after such a pose the walk stays per pose
until the per-pose assembly is the batch's again (from a singular pose the per-pose
path may take another working mode).

A grid is solved a slab of its first axis at a time, so memory stays flat: slab
``i`` starts from the cubic through the four slabs before it (one Newton step then
converges), the first slab the same way one dimension down; a slab of more than
``_SLAB_POSES`` poses is cut into slabs of the later axes, walked as a comb
(:meth:`BatchEvaluator._comb`). Rows leave as
:class:`gcasing.io.rows.RowBlock` objects, one a slab, with constraint rows oriented
along the scan's walk, as ``evaluate(previous=...)`` orients them, so ``det``
changes sign only by crossing zero. With a process pool the next slab is solved
while this one's rows are written.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.classify import (
    DEFAULT_CASE_TOL,
    class_one_conditions,
    class_three_conditions,
    class_two_conditions,
    meeting_pairs,
)
from gcasing.engine import kernels
from gcasing.engine.plan import CodedPlan, LegPlan, Plan, coded_plan, uncovered
from gcasing.errors import GcasingError
from gcasing.io.poses import Grid, serpentine
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.kinematics.assembly import SAME_ASSEMBLY_GAP, Assembly
from gcasing.kinematics.batch import PREDICTORS, BatchKinematics
from gcasing.model.robot import POSE_COORDINATES, JointType, Robot, is_angle, pose_twists
from gcasing.screws import scaled_rows, unit_rows
from gcasing.verdict.analysis import (
    _ASPECT_TOL,
    POSE_FAILURES,
    Analyzer,
    PoseResult,
    aspect_signs,
    invalid_result,
)
from gcasing.wrenches import (
    _LINE_MARGIN,
    _PITCH_TOL,
    _REFERENCE,
    _REFERENCE_FRAME,
    _TIE,
    CLEAR_RANK,
    DEFAULT_SINGULAR_TOL,
    ROUNDING,
    SIGMA_GRAM_GUARD,
    LegLayout,
    Verdict,
    _centred_chain,
    _moved_screws,
    free_coordinate_sigma,
    governing_lines,
    leg_pivots,
    leg_stack,
    matrix_verdict,
    normalised,
    orientation_signs,
    principal_rows,
    settled,
)

__all__ = ["BatchEvaluator", "ScanRow", "per_pose_blocks", "rows_per_pose"]

Columns = dict[str, npt.NDArray[Any]]  # named columns of a batch, one row a pose
Indices = npt.NDArray[Any]
BoolArray = npt.NDArray[np.bool_]

# The batch vouches for a pose only where each of its decisions is clear by a wide margin
# (docs/conventions.md, "Fast scans"); any other pose is left to the per-pose path. The
# per-pose path decides ranks at max(tol, its accuracy), up to ~3e-7 near a singularity,
# and refines nearly singular assemblies: the margins keep the batch well away from both.
_FALLBACK_SIGMA = 1e-3  # σ-ratio below this: near-singular, evaluated per pose
_FALLBACK_CONDITION = 1e3 * DEFAULT_CASE_TOL  # unit class conditions, parallel-pair gaps
_PARALLEL = 1e-10  # pairs parallel at home stay parallel within this (classes: 1e-7)
_TIGHT = 1e-12  # scaled closure residual a batch pose must reach (its Newton stops at 1e-13)
_SAME_ASSEMBLY = SAME_ASSEMBLY_GAP  # joint screws closer than this: one assembly
_CHUNK = 16384  # poses per batch, so memory stays flat however large the grid
_PARALLEL_POSES = 20000  # smaller grids are not worth starting processes for
_PARALLEL_BATCH = 512  # nor are smaller batches worth sending to them
_SLAB_BATCH = 256  # slabs smaller than this are closed here and evaluated several at once
_SLAB_POSES = 1 << 16  # a slab of more poses is cut (a slab of the axes after the first few)


# --- the batch's own decisions: where the shared kernels' answers are clear -----------------


# --- the plan: the structure of the home verdict, which the batch must reproduce ------------


class BatchEvaluator:
    """Evaluates scans of one robot in batches, and delicate poses one by one.

    Examples
    --------
    >>> from gcasing.model.loader import load
    >>> from gcasing.io.poses import grid_from_ranges
    >>> robot = load("robots/3-upu.yaml")
    >>> grid = grid_from_ranges(["z=0.30:0.34:3"], robot)
    >>> rows = BatchEvaluator(robot).evaluate_grid(grid)
    >>> [(r.kind, r.klass) for r in rows]
    [('none', 'I'), ('none', 'I'), ('none', 'I')]
    """

    def __init__(self, robot: Robot, *, tol: float = DEFAULT_SINGULAR_TOL) -> None:
        self.robot = robot
        self.tol = tol
        self.analyzer = Analyzer(robot, tol=tol)
        self.kinematics = self.analyzer.kinematics
        self.declared_modes = self.analyzer.modes_of()
        """Leg → the working mode every batch row is solved in (``None``: not named)."""
        self.batch = BatchKinematics(self.kinematics)
        self.home = self.analyzer.at_task(robot.home_task())
        self.plan = self._make_plan()
        self.coded = self._code_plan()
        """The plan as the compiled verdict's tables, where it covers the plan and the
        engine is not forced to numpy (``GCASING_ENGINE=numpy``); else ``None``, and the
        batch's verdicts are numpy's (:meth:`_verdicts`)."""
        self.fallbacks = 0

    @property
    def supported(self) -> bool:
        """True when the batched path applies (otherwise every pose goes per pose)."""
        return self.plan is not None

    def _make_plan(self) -> Plan | None:
        home, verdict, classification = self.home, self.home.verdict, self.home.classification
        if home.kind != "none" or verdict is None or classification is None:
            return None
        assert home.assembly is not None
        scale = self.robot.length_scale
        origin = home.assembly.pose[:3]
        every_constraint = [w for lw in verdict.legs for w in lw.constraint]
        expected = 6 - len(self.robot.task)
        principal = None
        if len(every_constraint) > expected:
            # Overconstrained: the matrix takes an orthonormal basis of the constraints'
            # principal span (wrenches.principal_rows), the same kernel on both paths
            # (couples only, as the SMG's, or with forces, as a planar or spherical
            # robot's); the batch follows it where its rows are chosen clearly at home.
            about = np.array([_moved_screws(w.screw, -origin) for w in every_constraint])[None]
            _, _, principal, clear = principal_rows(about, expected, scale)
            if not clear[0]:
                return None
        legs = []
        structure = self.analyzer.structure
        pivots = leg_pivots(self.robot, home.assembly.pose[None])[0]
        for leg, lw, pivot in zip(self.robot.legs, verdict.legs, pivots, strict=True):
            if lw.singular:
                return None
            # The per-pose path's QR rows (evaluate takes them from the structure).
            hints = None if structure is None else structure.subsets_of(leg.name)
            chains = [k for k, tip in enumerate(self.kinematics.tips) if tip.leg == leg.name]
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
                self.tol,
                subsets,
                pivot=pivot[None],
            ).ranks
            legs.append(LegPlan(leg.name, chains, layout, subsets, home_ranks))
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

    def _code_plan(self) -> CodedPlan | None:
        """The plan as tables for the compiled verdict (gcasing.engine.compiled), decided
        once: ``None`` for a plan it does not cover yet (gcasing.engine.plan.uncovered)
        or with ``GCASING_ENGINE=numpy``."""
        plan, home = self.plan, self.home.assembly
        if plan is None or home is None or uncovered(plan) is not None:
            return None
        if os.environ.get("GCASING_ENGINE", "compiled") == "numpy":
            return None
        return coded_plan(
            plan,
            [chain.stacked().shape[0] for chain in home.chains],
            [j.name for j in self.robot.actuated_joints()],
            [POSE_COORDINATES.index(name) for name in self.robot.task],
            self.robot.free_pose(),
            self.analyzer.reference_aspect,
            _thresholds(),
            np.concatenate([_REFERENCE[None], _REFERENCE_FRAME]),
        )

    # --- the batch ----------------------------------------------------------------------

    def _verdicts(
        self,
        q: FloatArray,
        pose: FloatArray,
        placements: tuple[FloatArray, FloatArray] | None = None,
    ) -> Columns:
        """Everything a scan row needs, for N assembled poses; ``regular`` marks where the
        structure is the home pose's and every decision is clear (elsewhere the per-pose
        path will decide). ``placements``: the tree's placements of ``q``, if the solve
        computed them (:attr:`gcasing.kinematics.batch.BatchSolution.placements`)."""
        if self.coded is not None:
            return self._compiled_verdicts(q, pose, placements)
        plan = self.plan
        assert plan is not None
        scale, tol = self.robot.length_scale, self.tol
        N = q.shape[0]
        # A pose with non-finite values is not computed on (its row goes per pose): it
        # would stop every LAPACK call of its batch.
        finite = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(pose), axis=1)
        home = self.home.assembly
        assert home is not None
        q = np.where(finite[:, None], q, home.q)
        pose = np.where(finite[:, None], pose, home.pose)
        origin = pose[:, :3]
        known = placements if np.all(finite) else None  # those of q as given
        centred = [
            _moved_screws(rows, -origin[:, None, :]) for rows in self.batch.screws(q, pose, known)
        ]
        regular = finite.copy()
        constraints: list[FloatArray] = []
        actuations: list[FloatArray] = []
        per_leg: list[FloatArray] = []  # every leg's constraint, then actuation wrenches
        chain_forces: list[FloatArray] = []
        acting: dict[str, tuple[FloatArray, FloatArray]] = {}  # actuated joint: wrench, screw
        # Each leg by wrenches.leg_stack, as the per-pose path runs it, on the stack of
        # poses with the home structure (the plan's ranks); ``regular`` keeps the poses
        # where every rank and choice is the home's, clearly.
        pivots = leg_pivots(self.robot, pose)
        for i, leg in enumerate(plan.legs):
            stack = leg_stack(
                [centred[k] for k in leg.chains],
                leg.layout,
                scale,
                tol,
                leg.subsets,
                leg.ranks,
                pivots[:, i],
            )
            regular &= stack.clear
            chain_forces.extend(stack.chain_forces)
            rows = [stack.constraint[:, i] for i in range(stack.constraint.shape[1])]
            constraints.extend(rows)
            actuations.extend(stack.actuation)
            per_leg.extend([*rows, *stack.actuation])
            for name, (chain, joint_rows), wrench in zip(
                leg.layout.names, leg.layout.actuated, stack.actuation, strict=True
            ):
                if len(joint_rows) == 1:
                    acting[name] = (
                        wrench,
                        centred[leg.chains[chain]][:, joint_rows[0]],
                    )
        if plan.principal is not None:
            # Overconstrained: an orthonormal basis of the constraints' principal span
            # (wrenches.principal_rows), its orientation canonical (wrenches._oriented_rows).
            k = len(plan.groups[0][1])
            basis, relative, _, clear = principal_rows(
                np.stack(constraints, axis=1), k, scale, plan.principal
            )
            regular &= clear & settled(relative, k)
            constraints = [basis[:, i] for i in range(k)]
        if constraints:
            # The task's serial singularity (free coordinates no longer fixed by the
            # constraints) is decided per pose near it.
            fixed = free_coordinate_sigma(
                normalised(np.stack(constraints, axis=1), scale), pose, self.robot.free_pose()
            )
            regular &= fixed >= _FALLBACK_CONDITION
        lines = [governing_lines(w, scale) for w in constraints + actuations]
        for line in lines:
            regular &= line["clear"]
        if plan.principal is not None:
            k = len(constraints)
            turn = orientation_signs(
                normalised(np.stack([line["screw"] for line in lines[:k]], axis=1), scale),
                _REFERENCE_FRAME[:k],
            )
            last = lines[k - 1]
            last["screw"] = last["screw"] * turn[:, None]
            last["direction"] = last["direction"] * turn[:, None]
        # The class depends on how many actuation forces and constraint couples there are;
        # those counts must be the home pose's (a constraint force may turn into a screw).
        n_c = len(constraints)
        couples = sum((line["kind"] == 1).astype(int) for line in lines[:n_c]) if n_c else 0
        forces = sum((line["kind"] == 0).astype(int) for line in lines[n_c:])
        regular &= (couples == plan.counts[0]) & (forces == plan.counts[1])
        matrix = normalised(np.stack([line["screw"] for line in lines], axis=1), scale)
        usable = np.all(np.isfinite(matrix), axis=(1, 2))
        regular &= usable
        matrix[~usable] = np.eye(matrix.shape[1], 6)  # a placeholder, never a row's value
        sigma, ratio, _, det = matrix_verdict(matrix, tol)
        # σ-ratio in [_FALLBACK_SIGMA, 1]; |det| the product of the singular values (both from
        # the same six rows, so they agree to rounding unless a basis degenerated).
        regular &= np.isfinite(ratio) & (ratio >= _FALLBACK_SIGMA) & (ratio <= 1.0)
        if matrix.shape[1] == 6:
            product = np.prod(sigma, axis=1)
            regular &= np.isfinite(det) & (np.abs(np.abs(det) - product) <= 1e-8 * product)
        out: Columns = {
            "aspect": self._aspects(pose, acting, constraints),
            "sigma_ratio": ratio,
            "det": det,
            "constraints": np.stack([line["screw"] for line in lines[: len(constraints)]], axis=1)
            if constraints
            else np.zeros((N, 0, 6)),
        }
        if plan.klass == "I":
            out.update(
                class_one_conditions(
                    [line["direction"] for line in lines[n_c:]],
                    [line["direction"] for line in lines[:n_c]],
                )
            )
            units = np.minimum(np.abs(out["actuation"]), np.abs(out["constraint"]))
            regular &= units >= _FALLBACK_CONDITION
        if plan.klass == "II":
            # classify._arrange's class II on stacks, dimensionless (about the platform
            # point, over the length scale): each leg's two forces made to meet.
            f = lines[n_c:]
            normals = np.stack([line["direction"] for line in lines[:n_c]], axis=1)
            met = []
            for one, two in ((f[0], f[1]), (f[2], f[3])):
                _, _, point, found, clear = meeting_pairs(
                    (one["direction"], one["screw"][:, 3:] / scale, one["point"] / scale),
                    (two["direction"], two["screw"][:, 3:] / scale, two["point"] / scale),
                    normals,
                    DEFAULT_CASE_TOL,
                )
                regular &= found & clear
                met.append(point)
            values = class_two_conditions(
                met[0],
                met[1],
                [line["direction"] for line in f],
                [line["direction"] for line in lines[:n_c]],
            )
            out.update({f"II.{name}": values[name] for name in _TWO})
            # classify._class_two names the regular case only where neither Fig. 2 (i) nor
            # (ii) holds: both kept clearly false.
            regular &= values["degenerate_plane"] >= _FALLBACK_CONDITION
            regular &= np.abs(values["planes_unit"]) >= _FALLBACK_CONDITION
        if plan.six_forces or plan.three_order is not None:
            every = [governing_lines(w, scale) for w in per_leg + chain_forces]
            for order, pairs in plan.six_forces:
                for x in range(6):
                    regular &= (every[order[x]]["kind"] == 0) & every[order[x]]["clear"]
                    for y in range(x + 1, 6):
                        gap = np.linalg.norm(
                            np.cross(every[order[x]]["direction"], every[order[y]]["direction"]),
                            axis=1,
                        )
                        regular &= (
                            (gap <= _PARALLEL) if (x, y) in pairs else (gap >= _FALLBACK_CONDITION)
                        )
            if plan.three_order is not None:
                chosen = [every[k] for k in plan.three_order]
                values = class_three_conditions(
                    [line["point"] / scale for line in chosen],
                    [line["direction"] for line in chosen],
                )
                out.update({f"III.{name}": value for name, value in values.items()})
                # classify._case_three names the regular case only where none of Fig. 3's
                # conditions holds: each is kept clearly false.
                regular &= np.abs(values["eq27_unit"]) >= _FALLBACK_CONDITION
                regular &= values["tu_unit"] >= _FALLBACK_CONDITION
                regular &= values["N"] >= _FALLBACK_CONDITION
                regular &= (
                    np.maximum(np.abs(values["tuba"]), np.abs(values["tudc"]))
                    >= _FALLBACK_CONDITION
                )
                ab, cd, ef, ij = (chosen[k]["direction"] for k in (0, 1, 2, 4))
                gap = {
                    name: np.linalg.norm(np.cross(u, v), axis=1)
                    for name, (u, v) in {
                        "ef.cd": (ef, cd),
                        "ij.ab": (ij, ab),
                        "ef.ab": (ef, ab),
                        "ij.cd": (ij, cd),
                    }.items()
                }
                regular &= np.maximum(gap["ef.cd"], gap["ij.ab"]) >= _FALLBACK_CONDITION
                regular &= np.maximum(gap["ef.ab"], gap["ij.cd"]) >= _FALLBACK_CONDITION
        out["regular"] = regular
        return out

    def _compiled_verdicts(
        self,
        q: FloatArray,
        pose: FloatArray,
        placements: tuple[FloatArray, FloatArray] | None = None,
    ) -> Columns:
        """:meth:`_verdicts` by the compiled kernels (gcasing.engine.pose_kernel), pose by
        pose in one parallel loop: the same columns, from the same joint screws."""
        from gcasing.engine.compiled import verdicts

        coded = self.coded
        assert coded is not None and self.home.assembly is not None
        finite = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(pose), axis=1)
        q = np.where(finite[:, None], q, self.home.assembly.q)
        pose = np.where(finite[:, None], pose, self.home.assembly.pose)
        known = placements if np.all(finite) else None
        screws = np.concatenate(self.batch.screws(q, pose, known), axis=1)
        out, regular = verdicts(
            coded,
            screws,
            pose[:, :3],
            leg_pivots(self.robot, pose),
            pose_twists(pose, pose[:, :3]),
            self.robot.length_scale,
            self.tol,
        )
        n, n_c = len(q), coded.constraints
        columns: Columns = {
            "aspect": out[:, 2].copy(),
            "sigma_ratio": out[:, 1].copy(),
            "det": out[:, 0].copy(),
            "constraints": out[:, 5:].reshape(n, n_c, 6).copy(),
        }
        if self.plan is not None and self.plan.klass == "I":
            columns["actuation"], columns["constraint"] = out[:, 3].copy(), out[:, 4].copy()
        columns["regular"] = regular & finite
        return columns

    def _aspects(
        self,
        pose: FloatArray,
        acting: dict[str, tuple[FloatArray, FloatArray]],
        constraints: list[FloatArray],
    ) -> FloatArray:
        """Each pose's assembly mode against the reference pose's: +1 the reference's, -1
        the other, 0 not defined (gcasing.verdict.analysis.aspect_signs, as the per-pose path)."""
        n = pose.shape[0]
        actuated = [j.name for j in self.robot.actuated_joints()]
        reference = self.analyzer.reference_aspect
        if reference == 0 or set(acting) != set(actuated):
            return np.zeros(n)
        legs_of = {leg.name: k for k, leg in enumerate(self.robot.legs)}
        owner = {j.name: legs_of[leg.name] for leg in self.robot.legs for j in leg.all_joints()}
        signs = aspect_signs(
            self.robot,
            pose,
            pose[:, :3],
            np.stack([acting[j][0] for j in actuated], axis=1),
            np.stack([acting[j][1] for j in actuated], axis=1),
            [owner[j] for j in actuated],
            np.stack(constraints, axis=1) if constraints else np.zeros((n, 0, 6)),
        )
        return np.asarray(signs * reference, dtype=float)

    # --- grids --------------------------------------------------------------------------

    @property
    def condition_names(self) -> tuple[str, ...]:
        """The conditions of the rows the batch computes (those of the home class)."""
        if self.plan is None:
            return tuple(self.home.conditions())
        return _CONDITIONS.get(self.plan.klass, ())

    def evaluate_grid(
        self,
        grid: Grid,
        *,
        progress: Callable[[int], None] | None = None,
        workers: int = 1,
    ) -> list[Any]:
        """Rows for every pose of a :class:`gcasing.io.poses.Grid`, in grid order (see
        :meth:`blocks`, which hands them out a slab at a time)."""
        return [
            r
            for block in self.blocks(grid, progress=progress, workers=workers)
            for r in block.rows()
        ]

    def evaluate_stream(
        self,
        items: Iterable[Mapping[str, float] | GcasingError],
        progress: Callable[[int], None] | None = None,
        *,
        chunk: int = _CHUNK,
    ) -> Iterator[RowBlock]:
        """The rows of a pose list of any length (a pose file read as it goes), a block
        of ``chunk`` poses at a time, as :meth:`evaluate_list` gives them for the whole
        list: each pose assembled from the last assembled one before it, and the rows
        oriented along the list, across blocks too."""
        from itertools import islice

        stream = iter(items)
        offset = 0
        if not self.supported:
            results = self.analyzer.along(stream)
            while rows := [ScanRow.from_result(r) for r in islice(results, chunk)]:
                if progress:
                    progress(len(rows))
                yield RowBlock.from_rows(rows, self.robot.task, offset)
                offset += len(rows)
            return
        walker, start = _Walker(self), None
        while part := list(islice(stream, chunk)):
            block, start = self._list_block(part, progress, walker, offset, start)
            yield block
            offset += len(part)

    def evaluate_list(
        self,
        items: Sequence[Mapping[str, float] | GcasingError],
        progress: Callable[[int], None] | None = None,
    ) -> RowBlock:
        """The rows of a pose list in its order, as :meth:`Analyzer.along` gives them.

        Each pose is assembled by the per-pose solver from the last assembled pose
        before it (a list's poses may be far apart, so the batch's Newton steps are
        not trusted to stay on the same working mode); the verdicts are then
        computed in batches, and delicate poses per pose. An item that is an
        exception (an unreadable row of a pose file) is an ``invalid`` row.
        """
        if not self.supported:
            rows = rows_per_pose(self.analyzer, items, range(len(items)), progress)
            return RowBlock.from_rows(rows, self.robot.task)
        return self._list_block(items, progress, _Walker(self), 0, None)[0]

    def _list_block(
        self,
        items: Sequence[Mapping[str, float] | GcasingError],
        progress: Callable[[int], None] | None,
        walker: _Walker,
        offset: int,
        previous: Assembly | None,
    ) -> tuple[RowBlock, Assembly | None]:
        """:meth:`evaluate_list`'s block of ``items`` (the list's poses from ``offset``),
        the first assembled from ``previous``; and the last assembly, to go on from."""
        n = len(items)
        home = self.robot.home_task()
        given: dict[int, ScanRow] = {}
        task = {name: np.zeros(n) for name in self.robot.task}
        closed: Columns = {
            "q": np.zeros((n, self.kinematics.nq)),
            "pose": np.zeros((n, 6)),
            "ok": np.zeros(n, dtype=bool),
        }
        noted = np.zeros(n, dtype=bool)
        for i, item in enumerate(items):
            if progress:
                progress(1)
            if isinstance(item, GcasingError):
                given[i] = ScanRow.from_result(PoseResult({}, "invalid", message=str(item)))
                continue
            requested = {k: float(v) for k, v in item.items()}
            try:
                assembly = self.kinematics.assemble(requested, start=previous)
            except POSE_FAILURES as exc:
                given[i] = ScanRow.from_result(invalid_result(requested, exc))
                continue
            full = {**home, **requested}
            for name in self.robot.task:
                task[name][i] = full[name]
            if not assembly.ok:
                given[i] = ScanRow.from_result(
                    PoseResult(full, "unreachable", assembly, message=assembly.message)
                )
                continue
            closed["q"][i], closed["pose"][i], closed["ok"][i] = assembly.q, assembly.pose, True
            noted[i] = bool(assembly.working_mode)  # the per-pose row carries the note
            previous = assembly
        # The verdicts at the per-pose solutions themselves, in chunks.
        done = np.flatnonzero(closed["ok"])
        for begin in range(0, len(done), _CHUNK):
            part = done[begin : begin + _CHUNK]
            _put(closed, part, self._verdicts(closed["q"][part], closed["pose"][part]), n)
        closed["regular"] = closed.get("regular", np.zeros(n, dtype=bool)) & closed["ok"] & ~noted
        return walker.block(offset, task, closed, np.arange(n), given), previous

    def workspace_blocks(
        self,
        items: Grid | Iterable[Mapping[str, float] | GcasingError],
        *,
        progress: Callable[[int], None] | None = None,
        workers: int = 1,
    ) -> Iterator[RowBlock]:
        """The rows of a workspace as ``scan``, ``gate`` and every design of a sweep
        evaluate it: a grid by :meth:`blocks` (batched, a slab at a time), a pose list or
        stream by :meth:`evaluate_stream` (assembled pose by pose, evaluated a chunk at a
        time)."""
        if isinstance(items, Grid):
            return self.blocks(items, progress=progress, workers=workers)
        return self.evaluate_stream(items, progress)

    def blocks(
        self,
        grid: Grid,
        *,
        progress: Callable[[int], None] | None = None,
        workers: int = 1,
    ) -> Iterator[RowBlock]:
        """The rows of a grid as :class:`gcasing.io.rows.RowBlock` objects, one a slab of the
        first axis, in grid order.

        Slab ``i`` starts from the cubic through the slabs before it (from slab
        ``i - 1`` alone at first); the first slab is solved the same way one
        dimension down. With ``workers > 1`` (and a robot loaded from a file) the
        slabs of a large grid are shared among that many processes; every pose is
        computed by the same operations as with one, so the rows are the same, in
        the same order. ``workers`` is also the compiled verdict's thread count
        (:func:`gcasing.engine.compiled.set_threads`; one in each pool process).
        """
        if not self.supported:
            yield from per_pose_blocks(self.analyzer, grid, progress)
            return
        if self.coded is not None:
            from gcasing.engine.compiled import set_threads

            set_threads(workers)  # the compiled verdict's threads (the pool's: one each)
        pool = None
        if workers > 1 and self.robot.path is not None and grid.size >= _PARALLEL_POSES:
            import multiprocessing

            context = multiprocessing.get_context("fork")
            # Forked workers inherit the robot itself: a parametric file loaded with
            # overrides (--set) is not the file read again.
            pool = context.Pool(workers, _start_worker, (self.robot, self.tol))
        try:
            yield from self._blocks(grid, progress, pool, workers)
        except BaseException:
            # Stopped early (an error, Ctrl-C, the consumer closing the generator):
            # slabs still being solved are not wanted.
            if pool is not None:
                pool.terminate()
            raise
        finally:
            if pool is not None:
                pool.close()
                pool.join()

    def _blocks(
        self,
        grid: Grid,
        progress: Callable[[int], None] | None,
        pool: Any,
        workers: int,
    ) -> Iterator[RowBlock]:
        shape = grid.shape
        size = math.prod(shape[1:])
        if size >= _SLAB_BATCH or size > _SLAB_POSES:
            # Large slabs of the first axis are cut (slabs of the axes after a few).
            depth = _depth(shape) if size > _SLAB_POSES else 1
            yield from self._comb(grid, depth, progress, pool, workers)
            return
        walk = serpentine(shape[1:]) if len(shape) > 1 else np.zeros(1, dtype=np.int64)
        walker = _Walker(self)

        def task_of(i: int) -> Columns:
            return grid.task_values(np.arange(i * size, (i + 1) * size))

        # Small slabs (a line or a thin grid): close slab after slab here, and
        # compute the verdicts of several slabs at once.
        group = -(-_SLAB_BATCH // size)
        slabs = self._solve_slabs(shape, task_of)
        for begin in range(0, shape[0], group):
            closed = [next(slabs) for _ in range(begin, min(begin + group, shape[0]))]
            joined = {k: np.concatenate([c[k] for c in closed]) for k in closed[0]}
            tasks = [task_of(i) for i in range(begin, begin + len(closed))]
            task = {k: np.concatenate([t[k] for t in tasks]) for k in self.robot.task}
            slab_of = _slabs_of(self._evaluate_closed(joined, task, pool, workers), size)
            for j, slab_task in enumerate(tasks):
                i = begin + j
                yield walker.block(
                    i * size, slab_task, slab_of(j), walk if i % 2 == 0 else walk[::-1]
                )
                if progress:
                    progress(size)

    def _comb(
        self,
        grid: Grid,
        depth: int,
        progress: Callable[[int], None] | None,
        pool: Any,
        workers: int,
    ) -> Iterator[RowBlock]:
        """The rows of a grid a slab of its axes from ``depth`` on at a time, in grid
        order (``depth`` 1: a slab of the first axis).

        The slabs form a comb: each is solved from the slabs before it along the last
        axis of the prefix that steps to it (the predictor of :meth:`_predict`), and
        walked from the pose next to where that slab's walk ended (the serpentine of
        the slab forwards or backwards), with the walk's state as it was there. For
        ``depth`` 1 this is the serpentine through the whole grid.
        """
        shape = grid.shape
        prefix, inner = shape[:depth], shape[depth:]
        size = math.prod(inner)
        walk = serpentine(inner) if inner else np.zeros(1, dtype=np.int64)

        def task_of(b: int) -> Columns:
            return grid.task_values(np.arange(b * size, (b + 1) * size))

        def step_of(b: int) -> tuple[int, bool]:
            """The prefix axis that steps to slab ``b`` (-1 for the first) and whether
            its walk runs backwards."""
            digits = [int(d) for d in np.unravel_index(b, prefix)]
            moved = max((k for k, d in enumerate(digits) if d), default=-1)
            return moved, sum(digits) % 2 == 1

        task = task_of(0)
        first = next(self._solve_slabs((1, *inner), task_of))
        slab = self._evaluate_closed(first, task, pool, workers)
        # Per prefix axis, the last four closed slabs along it, newest first (only what
        # the predictor reads), and the walk's state after the newest.
        history: list[list[Columns]] = [[] for _ in prefix]
        state: list[_Walker] = [_Walker(self) for _ in prefix]
        walker = state[-1]
        for b in range(math.prod(prefix)):
            moved, backwards = step_of(b)
            closed = {k: slab[k] for k in ("q", "pose", "ok")}
            if moved < 0:
                history = [[closed] for _ in prefix]
            else:
                history[moved] = [closed, *history[moved][:3]]
                history[moved + 1 :] = [[closed] for _ in prefix[moved + 1 :]]
                if moved < depth - 1:
                    walker = copy.copy(state[moved])
            # The next slab is sent off before this one's rows are made and written, so
            # the pool's processes solve while this one writes.
            collect = None
            if b + 1 < math.prod(prefix):
                following = task_of(b + 1)
                q0, p0 = self._predict(history[step_of(b + 1)[0]])
                collect = self._submit(q0, p0, following, pool, workers)
            yield walker.block(b * size, task, slab, walk[::-1] if backwards else walk)
            if progress:
                progress(size)
            start = max(moved, 0)
            state[start:-1] = [copy.copy(walker) for _ in prefix[start:-1]]
            state[-1] = walker
            if collect is not None:
                task, slab = following, collect()

    def _solve_slabs(
        self, shape: tuple[int, ...], task_of: Callable[[int], Columns]
    ) -> Iterator[Columns]:
        """Closure only (``q``, ``pose``, ``ok``) of the slabs of a grid of ``shape``, in
        order: slab ``i`` from the predictor through the slabs before it, the first
        slab the same way one dimension down (a single pose from home)."""
        home = self.home.assembly
        assert home is not None
        history: list[Columns] = []
        for i in range(shape[0]):
            task = task_of(i)
            if history:
                q0, p0 = self._predict(history)
            elif len(shape) > 1:
                inner = shape[1:]
                sub = math.prod(inner[1:])
                parts = list(self._solve_slabs(inner, _slabs_of(task, sub)))
                closed = {k: np.concatenate([c[k] for c in parts]) for k in parts[0]}
                history = [closed]
                yield closed
                continue
            else:
                q0, p0 = home.q[None].copy(), home.pose[None].copy()
            solution = self.batch.solve(q0, p0, task, tol=1e-9)
            closed = {"q": solution.q, "pose": solution.pose, "ok": solution.ok}
            history = [closed, *history[:3]]
            yield closed

    def _evaluate_closed(self, closed: Columns, task: Columns, pool: Any, workers: int) -> Columns:
        """The verdict columns of closed poses, in large batches, from their solutions
        (which a Newton start at the solution keeps); poses that did not close stay so."""
        n = len(closed["ok"])
        done = np.flatnonzero(closed["ok"])
        part = self._submit(
            closed["q"][done],
            closed["pose"][done],
            {k: v[done] for k, v in task.items()},
            pool,
            workers,
        )()
        out: Columns = {
            "q": closed["q"].copy(),
            "pose": closed["pose"].copy(),
            "ok": np.zeros(n, dtype=bool),
        }
        _put(out, done, part, n)
        out["regular"] = out.get("regular", np.zeros(n, dtype=bool)) & out["ok"]
        return out

    def _predict(self, history: list[Columns]) -> tuple[FloatArray, FloatArray]:
        """Starts for the next slab: the previous slab's solutions, or the polynomial
        through the last two to four where they all closed (the error of a cubic
        predictor is fourth order in the step, so one Newton step usually converges)."""
        home = self.home.assembly
        assert home is not None
        usable = history[0]["ok"][:, None]
        q0 = np.where(usable, history[0]["q"], home.q)
        p0 = np.where(usable, history[0]["pose"], home.pose)
        for depth in (2, 3, 4):
            if len(history) < depth:
                break
            closed = np.logical_and.reduce([h["ok"] for h in history[:depth]])[:, None]
            with np.errstate(invalid="ignore", divide="ignore"):
                ahead = self.batch.extrapolate(*(h["q"] for h in history[:depth]))
            weights = PREDICTORS[depth]
            pose_ahead = sum(w * h["pose"] for w, h in zip(weights, history[:depth], strict=True))
            q0 = np.where(closed, ahead, q0)
            p0 = np.where(closed, pose_ahead, p0)
        return q0, p0

    def _submit(
        self,
        q0: FloatArray,
        p0: FloatArray,
        task: Columns,
        pool: Any,
        workers: int,
    ) -> Callable[[], Columns]:
        """Start closing and evaluating poses from ``(q0, p0)``, in chunks: with a pool the
        chunks are sent to its processes at once and the call returned collects the
        columns, so this process can work meanwhile (without a pool the work is done
        here, before returning)."""
        n = len(q0)
        pending: list[tuple[int, Callable[[], list[Any]]]] = []
        for begin in range(0, n, _CHUNK):
            part = slice(begin, begin + _CHUNK)
            q, p, t = q0[part], p0[part], {k: v[part] for k, v in task.items()}
            if pool is None or len(q) < 2 * _PARALLEL_BATCH:
                pending.append((begin, _done([self._solve_part(q, p, t)])))
                continue
            pieces = np.array_split(np.arange(len(q)), workers)
            jobs = [(q[i], p[i], {k: v[i] for k, v in t.items()}) for i in pieces]
            pending.append((begin, pool.starmap_async(_worker_solve, jobs).get))

        def collect() -> Columns:
            out: Columns = {
                "q": np.zeros_like(q0),
                "pose": np.zeros_like(p0),
                "ok": np.zeros(n, dtype=bool),
            }
            for begin, get in pending:
                at = begin
                for q, pose, ok, values in get():
                    rows = slice(at, at + len(q))
                    out["q"][rows], out["pose"][rows], out["ok"][rows] = q, pose, ok
                    _put(out, np.flatnonzero(ok) + at, values, n)
                    at += len(q)
            out["regular"] = out.get("regular", np.zeros(n, dtype=bool)) & out["ok"]
            return out

        return collect

    def _solve_part(
        self, q0: FloatArray, p0: FloatArray, task: Columns
    ) -> tuple[FloatArray, FloatArray, FloatArray, Columns]:
        solution = self.batch.solve(q0, p0, task, tol=1e-9)
        values: Columns = {}
        if np.any(solution.ok):
            ok = solution.ok.astype(bool)
            values = self._verdicts(
                solution.q[ok], solution.pose[ok], solution.placements_at(solution.ok)
            )
            # A pose closed short of the Newton stop (a slow, nearly singular solve) is
            # the per-pose path's to refine.
            tight = solution.residual[ok] <= _TIGHT * self.robot.length_scale
            values["regular"] = values["regular"] & tight
            for i, (block, real) in enumerate(solution.solutions or []):
                # Each leg's solutions, pose first, for the walk's check (_continues).
                values[f"solutions.{i}"] = np.moveaxis(block, 0, 1)[ok]
                values[f"solutions_ok.{i}"] = real.T[ok]
        return solution.q, solution.pose, solution.ok, values


def _thresholds() -> FloatArray:
    """The thresholds the compiled verdict reads (gcasing.engine.kernels' indices): the
    constants of gcasing.wrenches and of this module, passed as data."""
    th = np.zeros(kernels.THRESHOLDS)
    th[kernels.CLEAR_RANK] = CLEAR_RANK
    th[kernels.ROUNDING] = ROUNDING
    th[kernels.TIE] = _TIE
    th[kernels.LINE_MARGIN] = _LINE_MARGIN
    th[kernels.PITCH_TOL] = _PITCH_TOL
    th[kernels.GRAM_GUARD] = SIGMA_GRAM_GUARD
    th[kernels.FALLBACK_SIGMA] = _FALLBACK_SIGMA
    th[kernels.FALLBACK_CONDITION] = _FALLBACK_CONDITION
    th[kernels.PARALLEL] = _PARALLEL
    th[kernels.ASPECT_TOL] = _ASPECT_TOL
    return th


_CONDITIONS = {
    "I": ("actuation", "constraint"),
    "II": ("planes", "degenerate_plane"),
    "III": ("eq27", "N", "tu", "tuba", "tudc"),
}
_TWO = ("planes", "planes_unit", "degenerate_plane", "degenerate_plane_unit")
_CASES = {
    "I": "Fig. 1 (a): regular: (s1 x s2) . s3 and (n1 x n2) . n3 are both non-zero",
    "II": "regular: the four planes of Eq. (17) have no common point",
    "III": "regular: Eq. (27) is non-zero",
}


def _depth(shape: Sequence[int]) -> int:
    """How many leading axes a grid's slabs fix: the fewest (at least one) leaving a
    slab of at most ``_SLAB_POSES`` poses."""
    depth = 1
    while depth < len(shape) and math.prod(shape[depth:]) > _SLAB_POSES:
        depth += 1
    return depth


def _done(value: list[Any]) -> Callable[[], list[Any]]:
    """A result already there, collected like a pool's."""
    return lambda: value


def _slabs_of(columns: Columns, size: int) -> Callable[[int], Columns]:
    """Slab ``j`` (``size`` rows) of named columns, as a function of ``j``."""

    def slab(j: int) -> Columns:
        return {k: v[j * size : (j + 1) * size] for k, v in columns.items()}

    return slab


def _put(target: Columns, rows: Indices, source: Columns, n: int) -> None:
    """Scatter the columns of ``source`` into rows ``rows`` of ``target`` (``n`` rows)."""
    for name, value in source.items():
        if name not in target:
            target[name] = np.zeros((n, *value.shape[1:]), dtype=value.dtype)
        target[name][rows] = value


class _Walker:
    """Rows of consecutive slabs along the scan's walk.

    Constraint rows are oriented along the walk exactly as the per-pose path
    orients them (``evaluate(previous=...)``, leg by leg), so det changes sign only
    by crossing zero: between two batch poses that follow each other the relative
    signs are multiplied up at once; a delicate pose is evaluated per pose,
    continuing from the last assembled pose before it, with that pose's verdict as
    ``previous``.
    """

    def __init__(self, evaluator: BatchEvaluator) -> None:
        self.evaluator = evaluator
        self.robot = evaluator.robot
        self.scale = evaluator.robot.length_scale
        assert evaluator.plan is not None
        self.plan = evaluator.plan
        self.groups = self.plan.groups
        self.n_c = len(self.groups)  # the orientations the walk follows
        # The last assembled pose, when it came from the batch: its raw constraint rows
        # (about its origin), origin, q, pose, task, and the signs that orient its rows.
        self.last: tuple[FloatArray, FloatArray, FloatArray, FloatArray, dict[str, float]] | None
        self.last = None
        self.orientation: FloatArray | None = None
        self.last_verdict: Verdict | None = None  # its per-pose verdict, once made
        # The last assembled pose, when it was evaluated per pose: verdict and assembly.
        self.previous_verdict: Verdict | None = None
        self.previous_assembly: Assembly | None = None
        # After a pose evaluated per pose, the per-pose path may continue on another
        # working mode than the batch (from a singular pose it takes the reference's):
        # the walk stays per pose until its assembly is the batch's again.
        self.checking = False
        # The tree's velocity columns whose values an assembly determines (all but the
        # idle spins of SS rods), which are angles, and each one's weight (lengths over
        # the length scale): two solutions of one working mode agree in these.
        determined, angular, weight = [], [], []
        for mj in evaluator.kinematics.joints:
            kind = mj.joint.type
            if kind is JointType.SS:
                continue
            for i, v in enumerate(mj.v_index):
                turns = is_angle(kind, i)
                determined.append(v)
                angular.append(turns)
                weight.append(1.0 if turns else 1.0 / self.scale)
        self._determined = np.array(determined, dtype=np.intp)
        self._angular = np.array(angular, dtype=bool)
        self._weight = np.array(weight)

    def block(
        self,
        start: int,
        task: Columns,
        slab: Columns,
        walk: Indices,
        given: dict[int, ScanRow] | None = None,
    ) -> RowBlock:
        """The rows of one slab walked in ``walk`` order; ``given`` rows (poses that are
        invalid or could not be assembled) are taken as they are and do not move the
        walk's state."""
        n = len(walk)
        names = self.robot.task
        regular = slab["regular"].copy()  # cleared below where the per-pose row is taken
        flip = np.ones(n)
        others: dict[int, Any] = {}
        given = given or {}
        on_walk = regular[walk] & self._continues(slab, walk, given)
        at = 0
        while at < n:
            if on_walk[at] and not self.checking:
                end = at + 1
                while end < n and on_walk[end]:
                    end += 1
                flip[walk[at:end]] = self._run(slab, walk[at:end], task)
                at = end
                continue
            k = int(walk[at])
            if k in given:
                others[k] = given[k]
                at += 1
                continue
            pose = {name: float(task[name][k]) for name in names}
            batch = (slab["q"][k], slab["pose"][k]) if on_walk[at] else None
            row = self._per_pose(pose, batch)
            if row is None:
                continue  # the per-pose assembly is the batch's: the batch resumes here
            others[k] = row
            regular[k] = False
            at += 1
        klass = self.plan.klass
        det = slab.get("det", np.full(n, np.nan)) * flip
        conditions: dict[str, tuple[FloatArray, FloatArray]] = {}
        if klass == "I":
            actuation = slab.get("actuation", np.zeros(n))
            constraint = slab.get("constraint", np.zeros(n)) * flip
            conditions = {
                "actuation": (actuation, actuation),
                "constraint": (constraint, constraint),
            }
        elif klass == "II":
            planes = slab.get("II.planes", np.zeros(n)) * flip
            unit = slab.get("II.planes_unit", np.zeros(n)) * flip
            conditions = {
                "planes": (planes, unit),
                "degenerate_plane": (
                    slab.get("II.degenerate_plane", np.zeros(n)),
                    slab.get("II.degenerate_plane_unit", np.zeros(n)),
                ),
            }
        elif klass == "III":

            def column(name: str) -> FloatArray:
                return slab.get(f"III.{name}", np.zeros(n))

            conditions = {
                "eq27": (column("eq27"), column("eq27_unit")),
                "N": (column("N"), column("N")),
                "tu": (column("tu"), column("tu_unit")),
                "tuba": (column("tuba"), column("tuba_unit")),
                "tudc": (column("tudc"), column("tudc_unit")),
            }
        return RowBlock(
            start=start,
            task_names=tuple(names),
            task=np.stack([task[name] for name in names], axis=1),
            regular=regular,
            det=det,
            sigma_ratio=slab.get("sigma_ratio", np.full(n, np.nan)),
            conditions=conditions,
            klass=klass,
            case=_CASES.get(klass, ""),
            others=others,
            modes=self.evaluator.declared_modes,
            aspect=slab.get("aspect"),
        )

    def _continues(self, slab: Columns, walk: Indices, given: dict[int, ScanRow]) -> BoolArray:
        """Where each batch pose of the walk is the continuation of the assembled pose
        before it (the walk's state before the slab for the first): what the per-pose
        path, assembling from that pose, gives. The batch's start is a predictor along
        the comb, which may lie nearer another working mode (a coarse grid, or a walk
        around a leg singularity); such a pose goes per pose. Closed-form legs at poses
        the task fixes choose each leg's mode nearest a start
        (gcasing.kinematics.legs.ClosedForm.follows); any other solve is run again from the walk's
        last pose and must reach the same assembly (:meth:`_same_joints`)."""
        legs = self.evaluator.kinematics.legs
        out = np.ones(len(walk), dtype=bool)
        if not len(walk):
            return out
        if self.last is not None:
            before = self.last[2]
        elif self.previous_assembly is not None:
            before = self.previous_assembly.q
        else:
            before = self.evaluator.kinematics.reference_q()
        # The poses the batch assembled (the others do not move the walk's state).
        closed = slab["ok"][walk] & ~np.isin(walk, np.array(list(given), dtype=np.intp))
        at = np.flatnonzero(closed)
        if not len(at):
            return out
        q, pose = slab["q"][walk[at]], slab["pose"][walk[at]]
        start = np.concatenate([before[None], q[:-1]])
        if legs is not None and not legs.free:
            # The solve's own solutions where the slab carries them (not computed again).
            rows = walk[at]
            kept = (
                [
                    (
                        np.moveaxis(slab[f"solutions.{i}"][rows], 0, 1),
                        slab[f"solutions_ok.{i}"][rows].T,
                    )
                    for i in range(len(legs.solvers))
                ]
                if "solutions.0" in slab
                else None
            )
            out[at] = legs.follows(pose, q, start, kept)
            return out
        # A solve (numeric, or the closed forms' small solve of the free coordinates): the
        # batch's from the walk's last pose must reach the same assembly (the per-pose
        # solve continues from there; a grid's step may carry the predictor into another
        # working mode).
        previous = np.concatenate([self._state_pose()[None], pose[:-1]])
        if legs is not None:
            # The closed forms' small solve from the last pose (what the batch's solve
            # runs; its residual check is the batch's own, already passed).
            fixed = [POSE_COORDINATES.index(name) for name in self.robot.task]
            previous[:, fixed] = pose[:, fixed]
            q2, pose2, reached, settled = legs.solve(legs.task_pose(previous), start)
            same = self._same_joints(q2, pose2, q, pose)
            out[at] = settled & np.all(reached, axis=1) & same
            return out
        task = {name: pose[:, POSE_COORDINATES.index(name)] for name in self.robot.task}
        again = self.evaluator.batch.solve(start, previous, task, tol=1e-9)
        out[at] = (
            np.asarray(again.ok, dtype=bool)
            & self._same_joints(again.q, again.pose, q, pose)
            # A numeric solve can reach another working mode: such a pose goes per pose,
            # which solves it in the declared mode or says why not.
            & self.evaluator.kinematics.in_declared_modes(pose, q)
        )
        return out

    def _state_pose(self) -> FloatArray:
        """The platform pose of the walk's last assembled pose (the reference's before any)."""
        if self.last is not None:
            return self.last[3]
        if self.previous_assembly is not None:
            return self.previous_assembly.pose
        return np.asarray(self.robot.reference, dtype=float)

    def _signs(
        self, lines: FloatArray, origin: FloatArray, before: FloatArray, before_origin: FloatArray
    ) -> FloatArray:
        """Signs (n, groups) of each group of constraint rows against the rows before it:
        the orientation of the one relative to the other, as wrenches._aligned (a leg's
        rows) and wrenches._oriented_rows (the principal basis) compare them (in
        dimensionless form, about the later pose)."""
        moved = before.copy()
        moved[..., 3:] -= np.cross((origin - before_origin)[:, None, :], moved[..., :3])
        new, old = normalised(lines, self.scale), normalised(moved, self.scale)
        return np.stack(
            [orientation_signs(new[:, rows], old[:, rows]) for _, rows in self.groups], axis=1
        ).reshape(len(lines), self.n_c)

    def _run(self, slab: Columns, run: Indices, task: Columns) -> FloatArray:
        """The det factors (±1) of a stretch of batch poses that follow each other."""
        lines, origin = slab["constraints"][run], slab["pose"][run, :3]
        m = len(run)
        if self.n_c == 0:
            orientation = np.ones((m, 0))
        else:
            first = np.ones(self.n_c)
            if self.last is not None and self.orientation is not None:
                first = (
                    self.orientation
                    * self._signs(lines[:1], origin[:1], self.last[0][None], self.last[1][None])[0]
                )
            elif self.previous_verdict is not None:
                first = self._follow(lines[0], origin[0], self.previous_verdict)
            steps = np.ones((m, self.n_c))
            if m > 1:
                with np.errstate(invalid="ignore", divide="ignore"):
                    steps[1:] = self._signs(lines[1:], origin[1:], lines[:-1], origin[:-1])
            orientation = first * np.cumprod(steps, axis=0)
        k = int(run[-1])
        self.last = (
            lines[-1].copy(),
            origin[-1].copy(),
            slab["q"][k].copy(),
            slab["pose"][k].copy(),
            {name: float(task[name][k]) for name in self.robot.task},
        )
        self.orientation = orientation[-1]
        self.last_verdict = None
        self.previous_verdict = None
        return np.asarray(np.prod(orientation, axis=1))

    def _follow(self, lines: FloatArray, origin: FloatArray, previous: Verdict) -> FloatArray:
        """Signs turning a batch pose's canonical constraint rows (about ``origin``) as
        ``evaluate(previous=...)`` turns them: each group follows the previous pose's
        rows of that group (a leg's constraint rows, or the matrix's constraint rows)
        when there are as many, and stays canonical otherwise."""
        signs = np.ones(self.n_c)
        for g, (leg, rows) in enumerate(self.groups):
            if leg is None:
                before = [w for w in previous.rows if w.role == "constraint"]
            else:
                before = next((list(lw.constraint) for lw in previous.legs if lw.leg == leg), [])
            if len(before) != len(rows):
                continue
            old = np.array([_moved_screws(w.screw, -origin) for w in before])
            signs[g] = orientation_signs(
                normalised(lines[rows], self.scale)[None], normalised(old, self.scale)
            )[0]
        return signs

    def _batch_verdict(self) -> Verdict:
        """The per-pose verdict of the last batch pose, its constraint rows turned as the
        walk has turned them (what the per-pose path would hold as ``previous``)."""
        assert self.last is not None and self.orientation is not None
        if self.last_verdict is None:
            evaluator = self.evaluator
            assembly = evaluator.kinematics.assemble(
                self.last[4], start=_assembly(self.last[2], self.last[3])
            )
            verdict = evaluator.analyzer.evaluate(assembly)
            # Each group turned by its last row, as the walk turned it.
            sign = {
                leg: s for (leg, _), s in zip(self.groups, self.orientation.tolist(), strict=True)
            }
            legs = []
            for lw in verdict.legs:
                if sign.get(lw.leg, 1.0) < 0 and lw.constraint:
                    lw = dataclasses.replace(
                        lw, constraint=(*lw.constraint[:-1], _turned(lw.constraint[-1]))
                    )
                legs.append(lw)
            rows = list(verdict.rows)
            if sign.get(None, 1.0) < 0:
                last = max(i for i, w in enumerate(rows) if w.role == "constraint")
                rows[last] = _turned(rows[last])
            self.last_verdict = dataclasses.replace(verdict, legs=tuple(legs), rows=tuple(rows))
        return self.last_verdict

    def _per_pose(
        self, task: dict[str, float], batch: tuple[FloatArray, FloatArray] | None = None
    ) -> ScanRow | None:
        """A delicate pose, by the per-pose path from the last assembled pose before it.

        ``batch`` is the batch's own solution ``(q, pose)`` where it vouches for the
        pose (the walk is checking the working mode after a per-pose pose): when the
        per-pose assembly has the same joint screws, nothing is evaluated and ``None``
        says the batch's row stands.
        """
        evaluator = self.evaluator
        if self.last is not None:
            start: Assembly | None = _assembly(self.last[2], self.last[3])
            previous: Verdict | None = self._batch_verdict()
        else:
            start, previous = self.previous_assembly, self.previous_verdict
        assembly = evaluator.kinematics.assemble(task, start=start)
        if (
            batch is not None
            and assembly.ok
            and not assembly.working_mode
            and self._same_screws(assembly, *batch)
        ):
            self.checking = False
            return None
        evaluator.fallbacks += 1
        self.checking = True
        # The per-pose path's own result (what Analyzer.at_task makes of this assembly).
        before = None if previous is None else PoseResult(task, "assembled", verdict=previous)
        result = evaluator.analyzer.result_of(task, assembly, before)
        if result.verdict is not None:
            self.previous_verdict, self.previous_assembly = result.verdict, assembly
            self.last, self.orientation, self.last_verdict = None, None, None
        return ScanRow.from_result(result)

    def _same_screws(self, assembly: Assembly, q: FloatArray, pose: FloatArray) -> bool:
        """Whether an assembly and a batch solution give the verdict the same input
        (:meth:`_same_inputs` on a stack of one)."""
        return bool(
            self._same_inputs(assembly.q[None], assembly.pose[None], q[None], pose[None])[0]
        )

    def _same_joints(
        self, q: FloatArray, pose: FloatArray, q2: FloatArray, pose2: FloatArray
    ) -> BoolArray:
        """Where two stacks of solutions have the same platform pose and joint values, to
        ``_SAME_ASSEMBLY`` (lengths over the length scale, angles mod 2π), the idle spins
        of SS rods aside (a rod's direction follows from its two ends)."""
        kinematics = self.evaluator.kinematics
        same = np.max(kinematics.pose_gap(pose, pose2), axis=1) <= _SAME_ASSEMBLY
        step = kinematics.tree.difference(q, q2)[:, self._determined]
        step = np.where(self._angular, (step + np.pi) % (2 * np.pi) - np.pi, step)
        return np.asarray(
            same & (np.max(np.abs(step) * self._weight, axis=1, initial=0.0) <= _SAME_ASSEMBLY)
        )

    def _same_inputs(
        self, q: FloatArray, pose: FloatArray, q2: FloatArray, pose2: FloatArray
    ) -> BoolArray:
        """Where two stacks of solutions are one assembly, to ``_SAME_ASSEMBLY`` (lengths
        over the length scale): the platform pose, every joint value but the idle spins
        of SS rods (two working modes may give one pose the same screws and the next
        poses different verdicts), every chain's passive span (its projector: an idle
        rod spin turns a sphere's rows, not their span) and its actuated screws, signed
        (another working mode may turn an actuator's axis)."""
        scale = self.scale
        same = self._same_joints(q, pose, q2, pose2)
        theirs, ours = self.evaluator.batch.screws(q, pose), self.evaluator.batch.screws(q2, pose2)
        for leg in self.plan.legs:
            for n, k in enumerate(leg.chains):
                acting = [r for rows in leg.layout.acting[n] for r in rows]
                gap = scaled_rows(theirs[k][:, acting] - ours[k][:, acting], scale)
                same &= np.max(np.abs(gap), axis=(1, 2), initial=0.0) <= _SAME_ASSEMBLY
                spans = []
                for rows in (theirs[k], ours[k]):
                    d = unit_rows(rows[:, list(leg.layout.passive[n])], scale)
                    _, _, vt = np.linalg.svd(d, full_matrices=False)
                    span = vt[:, : leg.ranks.locked[n]]
                    spans.append(np.swapaxes(span, 1, 2) @ span)
                same &= np.max(np.abs(spans[0] - spans[1]), axis=(1, 2), initial=0.0) <= (
                    _SAME_ASSEMBLY
                )
        return np.asarray(same)


def per_pose_blocks(
    analyzer: Analyzer, grid: Grid, progress: Callable[[int], None] | None = None
) -> Iterator[RowBlock]:
    """The rows of a grid by the per-pose path along the walk of
    :meth:`BatchEvaluator.blocks` (the comb of slabs), a slab a block."""
    shape = grid.shape
    depth = _depth(shape) if math.prod(shape[1:]) > _SLAB_POSES else 1
    prefix, inner = shape[:depth], shape[depth:]
    size = math.prod(inner)
    walk = serpentine(inner) if inner else np.zeros(1, dtype=np.int64)
    # Per prefix axis, the last assembled result of the walk after the newest slab
    # whose digits after that axis are zero (where the next slab along it starts).
    state: list[PoseResult | None] = [None for _ in prefix]
    previous: PoseResult | None = None
    for b in range(math.prod(prefix)):
        digits = [int(d) for d in np.unravel_index(b, prefix)]
        moved = max((k for k, d in enumerate(digits) if d), default=-1)
        if 0 <= moved < depth - 1:
            previous = state[moved]
        task = grid.task_values(b * size + np.arange(size))
        order = (walk[::-1] if sum(digits) % 2 else walk).tolist()
        rows: list[Any] = [None] * size
        for k in order:
            result = analyzer.at_task({name: float(c[k]) for name, c in task.items()}, previous)
            if result.status == "assembled":
                previous = result
            rows[k] = ScanRow.from_result(result)
        state[max(moved, 0) :] = [previous for _ in prefix[max(moved, 0) :]]
        if progress:
            progress(size)
        yield RowBlock.from_rows(
            rows, analyzer.robot.task, start=b * size, modes=analyzer.modes_of()
        )


def rows_per_pose(
    analyzer: Analyzer,
    poses: Sequence[Any],
    order: Sequence[int],
    progress: Callable[[int], None] | None = None,
) -> list[ScanRow]:
    """Rows of ``poses`` (in their order) by the per-pose path, walking them in ``order``."""
    rows: list[ScanRow | None] = [None] * len(poses)
    for k, result in zip(order, analyzer.along([poses[i] for i in order]), strict=True):
        rows[k] = ScanRow.from_result(result)
        if progress:
            progress(1)
    return [r for r in rows if r is not None]


_WORKER: BatchEvaluator | None = None


def _start_worker(robot: Robot, tol: float) -> None:
    """Process-pool initializer: every worker builds its own evaluator of the robot."""
    import signal

    # Ctrl-C reaches the whole process group: the scan's process stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the scan's handler (gcasing.io.outputs)
    global _WORKER
    _WORKER = BatchEvaluator(robot, tol=tol)
    if _WORKER.coded is not None:
        from gcasing.engine.compiled import set_threads

        set_threads(1)  # as many processes as cores already


def _worker_solve(
    q0: FloatArray, p0: FloatArray, task: Columns
) -> tuple[FloatArray, FloatArray, FloatArray, Columns]:
    assert _WORKER is not None
    return _WORKER._solve_part(q0, p0, task)


def _turned(w: Any) -> Any:
    """A wrench with its sign turned."""
    return dataclasses.replace(w, screw=-w.screw, direction=-w.direction)


def _assembly(q: FloatArray, pose: FloatArray) -> Assembly:
    """A start for a per-pose solve: only ``q`` and ``pose`` are read."""
    return Assembly("assembled", pose.copy(), q.copy(), 0.0, 0.0, 0, {})
