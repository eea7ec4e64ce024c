"""The walk of a scan: rows of consecutive slabs, oriented along the walk, with the
delicate poses evaluated per pose (split from :mod:`gcasing.engine.scan`, whose
:class:`gcasing.engine.scan.BatchEvaluator` drives a :class:`Walker` a slab at a time)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.refine import SAME_ASSEMBLY_GAP
from gcasing.model.robot import POSE_COORDINATES, JointType, is_angle
from gcasing.verdict.analysis import PoseResult
from gcasing.verdict.lines import _moved_screws, normalised, orientation_signs
from gcasing.verdict.results import Verdict
from gcasing.verdict.screw_systems import scaled_rows, unit_rows

Columns = dict[str, npt.NDArray[Any]]  # named columns of a batch, one row a pose
Indices = npt.NDArray[Any]
BoolArray = npt.NDArray[np.bool_]

_CASES = {
    "I": "Fig. 1 (a): regular: (s1 x s2) . s3 and (n1 x n2) . n3 are both non-zero",
    "II": "regular: the four planes of Eq. (17) have no common point",
    "III": "regular: Eq. (27) is non-zero",
}


class Walker:
    """Rows of consecutive slabs along the scan's walk.

    Constraint rows are oriented along the walk exactly as the per-pose path
    orients them (``evaluate(previous=...)``, leg by leg), so det changes sign only
    by crossing zero: between two batch poses that follow each other the relative
    signs are multiplied up at once; a delicate pose is evaluated per pose,
    continuing from the last assembled pose before it, with that pose's verdict as
    ``previous``.
    """

    def __init__(self, evaluator: Any) -> None:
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
        stepped = _steps_along(slab, walk)
        at = 0
        while at < n:
            if on_walk[at] and not self.checking:
                end = at + 1
                while end < n and on_walk[end]:
                    end += 1
                flip[walk[at:end]] = self._run(slab, walk[at:end], task, stepped)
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
        conditions = _conditions(klass, slab, flip)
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
            if "follows" in slab:  # computed with the slab (gcasing.engine.fused_kernel)
                out[at] = slab["follows"][walk[at]]
                return out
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
        the orientation of the one relative to the other, as verdict.lines._aligned (a leg's
        rows) and wrenches._oriented_rows (the principal basis) compare them (in
        dimensionless form, about the later pose)."""
        moved = before.copy()
        moved[..., 3:] -= np.cross((origin - before_origin)[:, None, :], moved[..., :3])
        new, old = normalised(lines, self.scale), normalised(moved, self.scale)
        return np.stack(
            [orientation_signs(new[:, rows], old[:, rows]) for _, rows in self.groups], axis=1
        ).reshape(len(lines), self.n_c)

    def _run(
        self, slab: Columns, run: Indices, task: Columns, stepped: FloatArray | None = None
    ) -> FloatArray:
        """The det factors (±1) of a stretch of batch poses that follow each other;
        ``stepped``: each pose's signs against the pose before it along the walk, if the
        slab carries them (:func:`_steps_along`), else :meth:`_signs` computes them."""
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
            if m > 1 and stepped is not None:
                steps[1:] = stepped[run[1:]]
            elif m > 1:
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
        ``SAME_ASSEMBLY_GAP`` (lengths over the length scale, angles mod 2π), the idle spins
        of SS rods aside (a rod's direction follows from its two ends)."""
        kinematics = self.evaluator.kinematics
        same = np.max(kinematics.pose_gap(pose, pose2), axis=1) <= SAME_ASSEMBLY_GAP
        step = kinematics.tree.difference(q, q2)[:, self._determined]
        step = np.where(self._angular, (step + np.pi) % (2 * np.pi) - np.pi, step)
        return np.asarray(
            same & (np.max(np.abs(step) * self._weight, axis=1, initial=0.0) <= SAME_ASSEMBLY_GAP)
        )

    def _same_inputs(
        self, q: FloatArray, pose: FloatArray, q2: FloatArray, pose2: FloatArray
    ) -> BoolArray:
        """Where two stacks of solutions are one assembly, to ``SAME_ASSEMBLY_GAP`` (lengths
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
                same &= np.max(np.abs(gap), axis=(1, 2), initial=0.0) <= SAME_ASSEMBLY_GAP
                spans = []
                for rows in (theirs[k], ours[k]):
                    d = unit_rows(rows[:, list(leg.layout.passive[n])], scale)
                    _, _, vt = np.linalg.svd(d, full_matrices=False)
                    span = vt[:, : leg.ranks.locked[n]]
                    spans.append(np.swapaxes(span, 1, 2) @ span)
                same &= np.max(np.abs(spans[0] - spans[1]), axis=(1, 2), initial=0.0) <= (
                    SAME_ASSEMBLY_GAP
                )
        return np.asarray(same)


def _conditions(
    klass: str, slab: Columns, flip: FloatArray
) -> dict[str, tuple[FloatArray, FloatArray]]:
    """A slab's class conditions (raw, unit) by name, those the walk orients turned by
    ``flip`` (a constraint row turned turns them with det)."""
    n = len(flip)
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
    return conditions


def _steps_along(slab: Columns, walk: Indices) -> FloatArray | None:
    """The slab's signs of each pose against the pose before it along ``walk``, where the
    slab carries them for its walk (``steps.forward``) or that walk reversed
    (``steps.backward``; gcasing.engine.fused); else ``None``."""
    if "walk" not in slab:
        return None
    order = slab["walk"]
    if np.array_equal(walk, order):
        return np.asarray(slab["steps.forward"])
    if np.array_equal(walk, order[::-1]):
        return np.asarray(slab["steps.backward"])
    return None


def _turned(w: Any) -> Any:
    """A wrench with its sign turned."""
    return dataclasses.replace(w, screw=-w.screw, direction=-w.direction)


def _assembly(q: FloatArray, pose: FloatArray) -> Assembly:
    """A start for a per-pose solve: only ``q`` and ``pose`` are read."""
    return Assembly("assembled", pose.copy(), q.copy(), 0.0, 0.0, 0, {})
