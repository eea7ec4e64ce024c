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
``gcasing.engine.slabs.SLAB_POSES`` poses is cut into slabs of the later axes, walked as a comb
(:meth:`BatchEvaluator._comb`). Rows leave as
:class:`gcasing.io.rows.RowBlock` objects, one a slab, with constraint rows oriented
along the scan's walk, as ``evaluate(previous=...)`` orients them, so ``det``
changes sign only by crossing zero. With a process pool the next slab is solved
while this one's rows are written; so is it by the compiled engine's slab thread
(:mod:`gcasing.engine.fused`, :mod:`gcasing.engine.workers`).

Beside it: the plan (:mod:`gcasing.engine.plan`), the verdict stage in numpy
(:mod:`gcasing.engine.batch_verdict`) or compiled (:mod:`gcasing.engine.coded`, opt-in),
the walk (:mod:`gcasing.engine.walk`), pose lists (:mod:`gcasing.engine.pose_lists`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.engine import slabs as cuts  # SLAB_POSES read at run time (tests set it)
from gcasing.engine.batch_verdict import numpy_verdicts
from gcasing.engine.closure import code_closure
from gcasing.engine.coded import AUTO_POSES, chosen_engine, code_plan, compiled_columns
from gcasing.engine.fused import submit_fused
from gcasing.engine.per_pose import per_pose_blocks, rows_per_pose
from gcasing.engine.plan import CodedPlan, make_plan
from gcasing.engine.pose_lists import CHUNK, list_block, put_rows
from gcasing.engine.slabs import depth_of, done, slab_depth, slabs_of
from gcasing.engine.tree_plan import CodedClosure
from gcasing.engine.walk import Walker
from gcasing.engine.workers import close_workers, start_workers, worker_solve
from gcasing.errors import GcasingError
from gcasing.io.poses import Grid, serpentine
from gcasing.io.rows import RowBlock, ScanRow
from gcasing.kinematics.batch import PREDICTORS, BatchKinematics
from gcasing.model.robot import Robot
from gcasing.verdict.analysis import Analyzer
from gcasing.wrenches import DEFAULT_SINGULAR_TOL

__all__ = ["BatchEvaluator", "ScanRow", "slab_depth"]


Columns = dict[str, npt.NDArray[Any]]  # named columns of a batch, one row a pose
Indices = npt.NDArray[Any]
BoolArray = npt.NDArray[np.bool_]

# The batch vouches for a pose only where each of its decisions is clear by a wide margin
# (docs/conventions.md, "Fast scans"); any other pose is left to the per-pose path. The
# per-pose path decides ranks at max(tol, its accuracy), up to ~3e-7 near a singularity,
# and refines nearly singular assemblies: the margins keep the batch well away from both.
_TIGHT = 1e-12  # scaled closure residual a batch pose must reach (its Newton stops at 1e-13)
_PARALLEL_BATCH = 512  # nor are smaller batches worth sending to them
_SLAB_BATCH = 256  # slabs smaller than this are closed here and evaluated several at once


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

    def __init__(
        self, robot: Robot, *, tol: float = DEFAULT_SINGULAR_TOL, engine: str | None = None
    ) -> None:
        """``engine``: ``"numpy"``, ``"compiled"`` or ``"auto"`` (by the workload,
        :meth:`engine_for`) for the batch's closure and verdicts (default:
        ``GCASING_ENGINE``, else :data:`gcasing.engine.coded.ENGINE`)."""
        self.robot = robot
        self.tol = tol
        self.engine = chosen_engine(engine)
        self.analyzer = Analyzer(robot, tol=tol)
        self.kinematics = self.analyzer.kinematics
        self.declared_modes = self.analyzer.modes_of()
        """Leg → the working mode every batch row is solved in (``None``: not named)."""
        self.batch = BatchKinematics(self.kinematics)
        self.home = self.analyzer.at_task(robot.home_task())
        self.plan = make_plan(self.analyzer, self.home, tol)
        self.coded: CodedPlan | None = None
        """The plan as the compiled verdict's tables while the compiled engine runs
        (:meth:`engine_for`: always for ``compiled``, for large workloads with ``auto``, the
        default), where it covers the plan; else ``None``, and the batch's verdicts are
        numpy's (:meth:`_verdicts`)."""
        self.coded_closure: CodedClosure | None = None  # the closure's, likewise
        self._tables: tuple[CodedPlan | None, CodedClosure | None] | None = None
        self.engine_for(0)
        self.fallbacks = 0

    def engine_for(self, poses: int) -> None:
        """Run the compiled engine's tables (where the plan has them) for a workload of
        ``poses`` poses when the engine is ``compiled``, or ``auto`` and ``poses`` is at
        least :data:`gcasing.engine.coded.AUTO_POSES`; numpy's otherwise. The tables are
        coded on the first workload that runs compiled (a small scan never codes them)."""
        on = self.engine == "compiled" or (self.engine == "auto" and poses >= AUTO_POSES)
        if on and self._tables is None:
            self.coded = code_plan(self)
            self.coded_closure = code_closure(self)  # reads self.coded
            self._tables = (self.coded, self.coded_closure)
        self.coded, self.coded_closure = self._tables if on and self._tables else (None, None)

    @property
    def supported(self) -> bool:
        """True when the batched path applies (otherwise every pose goes per pose)."""
        return self.plan is not None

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
            return compiled_columns(self, q, pose, placements)
        return numpy_verdicts(self, q, pose, placements)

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
        chunk: int = CHUNK,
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
            block, start = list_block(self, part, progress, walker, offset, start)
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
        self.engine_for(len(items))
        return list_block(self, items, progress, Walker(self), 0, None)[0]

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
        dimension down. With ``workers > 1`` the compiled closure's fused pass runs
        on that many threads beside this one (the next slab while this one's rows
        are made and written); else (and a robot loaded from a file) the slabs of a
        large grid are shared among that many processes
        (:func:`gcasing.engine.workers.start_workers`). Every pose is computed by the
        same operations as with one, so the rows are the same, in the same order.
        ``workers`` is also the compiled verdict's thread count
        (:func:`gcasing.engine.compiled.set_threads`; one in each pool process).
        """
        if not self.supported:
            yield from per_pose_blocks(self.analyzer, grid, progress, depth=slab_depth(grid.shape))
            return
        self.engine_for(grid.size)
        if self.coded is not None:
            from gcasing.engine.compiled import set_threads

            set_threads(workers)  # the compiled verdict's threads (the pool's: one each)
        pool = start_workers(self, grid.size, workers)
        stopped = False
        try:
            yield from self._blocks(grid, progress, pool, workers)
        except BaseException:
            stopped = True
            raise
        finally:
            close_workers(pool, stopped=stopped)

    def _blocks(
        self,
        grid: Grid,
        progress: Callable[[int], None] | None,
        pool: Any,
        workers: int,
    ) -> Iterator[RowBlock]:
        shape = grid.shape
        size = math.prod(shape[1:])
        if size >= _SLAB_BATCH or size > cuts.SLAB_POSES:
            # Large slabs of the first axis are cut (slabs of the axes after a few).
            depth = depth_of(shape) if size > cuts.SLAB_POSES else 1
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
            slab_of = slabs_of(evaluated, size)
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
                collect = self._submit(q0, p0, following, pool, workers, walk)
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
                parts = list(self._solve_slabs(inner, slabs_of(task, sub)))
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
        put_rows(out, done, part, n)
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
        walk: Indices | None = None,
    ) -> Callable[[], Columns]:
        """Start closing and evaluating poses from ``(q0, p0)``, in chunks: with a pool the
        chunks are sent to its processes at once and the call returned collects the
        columns, so this process can work meanwhile (without a pool the work is done
        here, before returning). Where the compiled closure covers the robot, the
        poses go through the fused pass at once (gcasing.engine.fused; ``pool`` its
        thread, if any), with the walk's checks along ``walk``."""
        if self.coded_closure is not None:
            closure = self.coded_closure
            return submit_fused(self, closure, q0, p0, task, _TIGHT, walk, pool, workers)
        n = len(q0)
        pending: list[tuple[int, Callable[[], list[Any]]]] = []
        for begin in range(0, n, CHUNK):
            part = slice(begin, begin + CHUNK)
            q, p, t = q0[part], p0[part], {k: v[part] for k, v in task.items()}
            if pool is None or len(q) < 2 * _PARALLEL_BATCH:
                pending.append((begin, done([self._solve_part(q, p, t)])))
                continue
            pieces = np.array_split(np.arange(len(q)), workers)
            jobs = [(q[i], p[i], {k: v[i] for k, v in t.items()}) for i in pieces]
            pending.append((begin, pool.starmap_async(worker_solve, jobs).get))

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
                    put_rows(out, np.flatnonzero(ok) + at, values, n)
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


_CONDITIONS = {
    "I": ("actuation", "constraint"),
    "II": ("planes", "degenerate_plane"),
    "III": ("eq27", "N", "tu", "tuba", "tudc"),
}
