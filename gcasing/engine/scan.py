"""Fast scans: the verdicts of a whole grid at once, with exactly the per-pose answers.

:class:`BatchEvaluator` runs the pipeline of :func:`gcasing.wrenches.evaluate` on
stacks of poses with the very functions the per-pose path runs on stacks of one
(a leg by :func:`gcasing.verdict.leg_systems.leg_stack`; :mod:`gcasing.wrenches`'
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

The parts live beside it: the plan (:mod:`gcasing.engine.plan`), the verdict stage in
numpy (:mod:`gcasing.engine.batch_verdict`) and compiled (:mod:`gcasing.engine.compiled`
over :mod:`gcasing.engine.pose_kernel`, for the plans it covers, with
``GCASING_ENGINE=compiled``: not yet the default, it is not faster yet, docs/performance.md,
"#25 compiled engine"), and the walk (:mod:`gcasing.engine.walk`).
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.classify import DEFAULT_CASE_TOL
from gcasing.engine import kernels
from gcasing.engine.batch_verdict import (
    _FALLBACK_CONDITION,
    _FALLBACK_SIGMA,
    _PARALLEL,
    _TWO,
    numpy_verdicts,
)
from gcasing.engine.plan import CodedPlan, coded_plan, make_plan, uncovered
from gcasing.engine.pose_kernel import O_LINES, O_THREE, O_TWO
from gcasing.engine.walk import Walker
from gcasing.errors import GcasingError
from gcasing.io.poses import Grid, serpentine
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.batch import PREDICTORS, BatchKinematics
from gcasing.model.robot import POSE_COORDINATES, Robot, pose_twists
from gcasing.verdict.analysis import (
    _ASPECT_TOL,
    POSE_FAILURES,
    Analyzer,
    PoseResult,
    invalid_result,
)
from gcasing.verdict.conditions import MEET_GAP
from gcasing.verdict.jacobian import SIGMA_GRAM_GUARD
from gcasing.verdict.leg_systems import leg_pivots
from gcasing.verdict.lines import (
    _LINE_MARGIN,
    _PITCH_TOL,
    _REFERENCE,
    _REFERENCE_FRAME,
    _TIE,
    CLEAR_RANK,
    ROUNDING,
)
from gcasing.wrenches import DEFAULT_SINGULAR_TOL

__all__ = ["ENGINE", "BatchEvaluator", "ScanRow", "per_pose_blocks", "rows_per_pose"]

ENGINE = "numpy"
"""The batch's verdict stage unless ``GCASING_ENGINE`` says otherwise: ``numpy``
(:mod:`gcasing.engine.batch_verdict`) or ``compiled`` (:mod:`gcasing.engine.compiled`;
numba, compiled on first use and cached). numpy stays the default until the compiled
verdict is faster (docs/performance.md, "#25 compiled engine")."""

Columns = dict[str, npt.NDArray[Any]]  # named columns of a batch, one row a pose
Indices = npt.NDArray[Any]
BoolArray = npt.NDArray[np.bool_]

# The batch vouches for a pose only where each of its decisions is clear by a wide margin
# (docs/conventions.md, "Fast scans"); any other pose is left to the per-pose path. The
# per-pose path decides ranks at max(tol, its accuracy), up to ~3e-7 near a singularity,
# and refines nearly singular assemblies: the margins keep the batch well away from both.
_TIGHT = 1e-12  # scaled closure residual a batch pose must reach (its Newton stops at 1e-13)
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
        self.plan = make_plan(self.analyzer, self.home, tol)
        self.coded = self._code_plan()
        """The plan as the compiled verdict's tables, where it covers the plan and the
        compiled engine is asked for (``GCASING_ENGINE=compiled``); else ``None``, and the
        batch's verdicts are numpy's (:meth:`_verdicts`)."""
        self.fallbacks = 0

    @property
    def supported(self) -> bool:
        """True when the batched path applies (otherwise every pose goes per pose)."""
        return self.plan is not None

    def _code_plan(self) -> CodedPlan | None:
        """The plan as tables for the compiled verdict (gcasing.engine.compiled), decided
        once: ``None`` for a plan it does not cover yet (gcasing.engine.plan.uncovered)
        or unless ``GCASING_ENGINE=compiled``."""
        plan, home = self.plan, self.home.assembly
        if plan is None or home is None or uncovered(plan) is not None:
            return None
        if os.environ.get("GCASING_ENGINE", ENGINE) != "compiled":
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
        return numpy_verdicts(self, q, pose, placements)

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
            "constraints": out[:, O_LINES:].reshape(n, n_c, 6).copy(),
        }
        assert self.plan is not None
        if self.plan.klass == "I":
            columns["actuation"], columns["constraint"] = out[:, 3].copy(), out[:, 4].copy()
        if self.plan.three_order is not None:
            for k, name in enumerate(_THREE):
                columns[f"III.{name}"] = out[:, O_THREE + k].copy()
        if self.plan.klass == "II":
            for k, name in enumerate(_TWO):
                columns[f"II.{name}"] = out[:, O_TWO + k].copy()
        columns["regular"] = regular & finite
        return columns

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
        walker, start = Walker(self), None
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
        return self._list_block(items, progress, Walker(self), 0, None)[0]

    def _list_block(
        self,
        items: Sequence[Mapping[str, float] | GcasingError],
        progress: Callable[[int], None] | None,
        walker: Walker,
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
        walker = Walker(self)

        def task_of(i: int) -> Columns:
            return grid.task_values(np.arange(i * size, (i + 1) * size))

        # Small slabs (a line or a thin grid): close slab after slab here (or, where the
        # legs' closed forms solve each pose by itself, a group of slabs as one stack),
        # and compute the verdicts of several slabs at once.
        group = -(-_SLAB_BATCH // size)
        legs = self.kinematics.legs
        direct = legs is not None and not legs.free
        slabs = self._solve_slabs(shape, task_of)
        for begin in range(0, shape[0], group):
            tasks = [task_of(i) for i in range(begin, min(begin + group, shape[0]))]
            task = {k: np.concatenate([t[k] for t in tasks]) for k in self.robot.task}
            if direct:
                joined = self._solve_stack(task)
            else:
                closed = [next(slabs) for _ in tasks]
                joined = {k: np.concatenate([c[k] for c in closed]) for k in closed[0]}
            evaluated = self._evaluate_closed(joined, task, pool, workers)
            if size == 1:
                # A line: its slabs are single poses walked in order, one block.
                yield walker.block(begin, task, evaluated, np.arange(len(tasks)))
                if progress:
                    progress(len(tasks))
                continue
            slab_of = _slabs_of(evaluated, size)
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
        state: list[Walker] = [Walker(self) for _ in prefix]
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

    def _solve_stack(self, task: Columns) -> Columns:
        """Closure only of poses the legs' closed forms solve each by itself (every leg in
        its declared mode, the task fixing the pose: no start matters), as one stack."""
        home = self.home.assembly
        assert home is not None
        n = len(next(iter(task.values())))
        q0 = np.broadcast_to(home.q, (n, len(home.q))).copy()
        p0 = np.broadcast_to(home.pose, (n, 6)).copy()
        solution = self.batch.solve(q0, p0, task, tol=1e-9)
        return {"q": solution.q, "pose": solution.pose, "ok": solution.ok}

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


_THREE = ("eq27", "eq27_unit", "N", "tu", "tu_unit", "tuba", "tuba_unit", "tudc", "tudc_unit")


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
    th[kernels.CASE_TOL] = DEFAULT_CASE_TOL
    th[kernels.MEET_GAP] = MEET_GAP
    return th


_CONDITIONS = {
    "I": ("actuation", "constraint"),
    "II": ("planes", "degenerate_plane"),
    "III": ("eq27", "N", "tu", "tuba", "tudc"),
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
