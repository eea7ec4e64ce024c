"""Design sweeps: one robot file, many designs, the same gate for each (``gcasing sweep``;
the file: :mod:`gcasing.model.sweep_file`).

The designs of a sweep file (:func:`gcasing.model.sweep_file.read_sweep`: a grid of
the parameters, or a random or Latin-hypercube sample of their ranges) are evaluated here.
Every design is evaluated by
:func:`evaluate_design`: its robot built by a *factory* (``values → Robot``; the
command line's loads the file with ``overrides``), its workspace evaluated by
:meth:`gcasing.engine.scan.BatchEvaluator.workspace_blocks` and reduced by
:class:`gcasing.io.tally.Tally` — the code of ``scan`` and ``gate`` — so a design's row
holds the numbers a ``gate`` run of that design reports. :func:`run_sweep` evaluates
the designs here, on local processes or on a Dask distributed cluster, and gives the
rows in design order, the same rows whichever way (see ``docs/sweeps.md``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gcasing.errors import GcasingError
from gcasing.model.design import (
    Settings,
    Workspace,
)
from gcasing.model.robot import Robot
from gcasing.text import shown

__all__ = [
    "MEASURES",
    "DesignRow",
    "RobotText",
    "evaluate_design",
    "rank_key",
    "run_sweep",
]

MEASURES = ("sigma_ratio", "det", "condition")
"""The margin measures of a design's row: its smallest value over the workspace each."""
KINDS = ("actuation", "constraint", "leg")
"""The singular kinds a row counts in columns of their own (any other is in ``singular``)."""

RobotFactory = Callable[[Mapping[str, float]], Robot]

# --- one design -------------------------------------------------------------------------


@dataclass(frozen=True)
class Smallest:
    """The smallest value of a measure over a design's workspace and the pose where it
    occurs first (grid or list order), as ``gate``'s summary gives it."""

    value: float
    task: dict[str, float]


@dataclass(frozen=True)
class DesignRow:
    """The result of one design: what its ``gate`` run would report, in a row.

    ``by_kind`` counts the poses of each kind (``none``, ``actuation``, ``constraint``,
    ``leg``, ``unreachable``, ``invalid``), ``smallest`` each of :data:`MEASURES`'s
    smallest value and pose (absent where no pose has a value), ``failing`` the poses
    that fail the margin (:func:`gcasing.verdict.analysis.passes_margin`). A design whose robot
    cannot be built (``status`` ``invalid``) has no poses and says why in ``message``.
    """

    index: int
    parameters: dict[str, float]
    status: str  # "evaluated" | "invalid"
    poses: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)
    smallest: dict[str, Smallest] = field(default_factory=dict)
    failing: int = 0
    measure: str = "sigma_ratio"
    message: str = ""

    @property
    def passed(self) -> bool:
        """True when the design was evaluated and every pose passes, as ``gate`` exits 0."""
        return self.status == "evaluated" and self.failing == 0

    def fraction(self, kind: str) -> float | None:
        """The share of the poses of ``kind`` (``None`` for a design with no poses)."""
        return self.by_kind.get(kind, 0) / self.poses if self.poses else None

    @property
    def reachable(self) -> float | None:
        """The share of the poses assembled (singular ones included)."""
        if not self.poses:
            return None
        return 1.0 - (self.by_kind.get("unreachable", 0) + self.by_kind.get("invalid", 0)) / (
            self.poses
        )

    @property
    def singular(self) -> float | None:
        """The share of the poses singular, of any kind."""
        if not self.poses:
            return None
        other = ("none", "unreachable", "invalid")
        return sum(n for k, n in self.by_kind.items() if k not in other) / self.poses

    def score(self) -> float:
        """The smallest value of the sweep's measure (NaN where there is none)."""
        best = self.smallest.get(self.measure)
        return best.value if best is not None else math.nan

    def to_dict(self) -> dict[str, Any]:
        """The JSON record of the row (``docs/sweeps.md``)."""
        return {
            "design": self.index,
            "parameters": self.parameters,
            "status": self.status,
            "passed": self.passed,
            "poses": self.poses,
            "reachable": self.reachable,
            "singular": self.singular,
            "singular_by_kind": {k: self.fraction(k) for k in KINDS} if self.poses else {},
            "by_kind": dict(self.by_kind),
            "failing": self.failing,
            "smallest": {m: {"value": s.value, "task": s.task} for m, s in self.smallest.items()},
            "message": self.message,
        }


def rank_key(row: DesignRow) -> tuple[bool, float, int]:
    """Best designs first: passing ones, then by the largest smallest value of the
    sweep's measure (none last), then in design order."""
    score = row.score()
    return (not row.passed, -score if math.isfinite(score) else math.inf, row.index)


@dataclass(frozen=True)
class RobotText:
    """A robot factory: the description file's text read once, each design loaded from it
    with its parameters as ``overrides`` (what :func:`gcasing.model.loader.load` does with the
    file), so a cluster's workers need not see the file."""

    text: str
    file: str
    base_dir: str
    root: str | None = None  # --root, for a cluster's workers (gcasing.io.inputs.rooted)

    @classmethod
    def read(cls, path: Path) -> RobotText:
        from gcasing.io import inputs

        root = inputs.root()
        text = inputs.read_text(path, what="robot file")
        return cls(text, str(path), str(path.parent), None if root is None else str(root))

    def nominal(self, names: Sequence[str]) -> Robot:
        """The robot of the file's own parameter values, built before a sweep starts (its
        task coordinates, the workspace checked against them), with the sweep's ``names``
        checked: a name the file's ``parameters:`` block lacks (every name, for a file
        without one) is set, so that the loader refuses it with its own message. A
        design's values are not used: a design that cannot be built, the first as any
        other, is an ``invalid`` row (:func:`evaluate_design`)."""
        from gcasing.io import yaml_reader

        data = yaml_reader.load(self.text, self.file)
        block = data.get("parameters") if isinstance(data, dict) else None
        known = block if isinstance(block, dict) else {}
        return self({name: 0.0 for name in names if name not in known})

    def __call__(self, values: Mapping[str, float]) -> Robot:
        from gcasing.io import inputs
        from gcasing.model.loader import load_text

        with inputs.rooted(self.root):
            return load_text(self.text, file=self.file, base_dir=self.base_dir, overrides=values)


def csv_header(names: Sequence[str], task: Sequence[str]) -> list[str]:
    """The columns of a sweep's CSV (``docs/sweeps.md``)."""
    return [
        "design",
        *map(shown, names),
        "status",
        "passed",
        "poses",
        "reachable",
        "singular",
        *(f"singular_{k}" for k in KINDS),
        "unreachable",
        "invalid",
        "failing",
        *(c for m in MEASURES for c in (f"{m}_min", *(f"{m}_min_{t}" for t in task))),
        "message",
    ]


def csv_fields(row: DesignRow, names: Sequence[str], task: Sequence[str]) -> list[str]:
    """The CSV fields of a row: numbers rendered as every CSV's
    (:func:`gcasing.io.csvtext.number_texts`), an empty field where there is none."""
    from gcasing.io.csvtext import number_texts

    numbers: list[float | None] = [row.parameters[n] for n in names]
    numbers += [row.reachable, row.singular, *(row.fraction(k) for k in KINDS)]
    numbers += [row.fraction("unreachable"), row.fraction("invalid")]
    for m in MEASURES:
        s = row.smallest.get(m)
        numbers.append(s.value if s is not None else None)
        numbers += [s.task.get(t) if s is not None else None for t in task]
    text = number_texts(numbers)
    k, fractions = len(names), 2 + len(KINDS) + 2
    return [
        str(row.index),
        *text[:k],
        row.status,
        "true" if row.passed else "false",
        str(row.poses),
        *text[k : k + fractions],
        str(row.failing),
        *text[k + fractions :],
        shown(row.message),  # the text sink, as every text output
    ]


def evaluate_design(
    index: int,
    parameters: Mapping[str, float],
    factory: RobotFactory,
    workspace: Workspace,
    settings: Settings,
) -> DesignRow:
    """Design ``index``: its robot from ``factory(parameters)``, its workspace evaluated
    by :meth:`gcasing.engine.scan.BatchEvaluator.workspace_blocks` (one process) and counted by
    :class:`gcasing.io.tally.Tally` as ``gate`` counts it, once per measure of
    :data:`MEASURES`. A robot that cannot be built, or a workspace that does not fit it,
    makes an ``invalid`` row saying why."""
    from gcasing.engine.scan import BatchEvaluator
    from gcasing.io.tally import Tally

    values = {str(k): float(v) for k, v in parameters.items()}
    try:
        robot = factory(values)
        evaluator = BatchEvaluator(robot, tol=settings.tolerance)
        blocks = evaluator.workspace_blocks(workspace.items(robot), workers=1)
        gate = Tally(settings.measure, settings.margin, keep=0)
        others = {m: Tally(m, 0.0, keep=0) for m in MEASURES if m != settings.measure}
        for block in blocks:
            gate.add(block)
            for tally in others.values():
                tally.add(block)
    except GcasingError as exc:
        from gcasing.text import shown

        # The loader's one-line message, escaped (it may quote the robot file's text).
        return DesignRow(index, values, "invalid", measure=settings.measure, message=shown(exc))
    smallest = {}
    for m in MEASURES:
        found = (gate if m == settings.measure else others[m]).summary()["smallest_margin"]
        if found is not None:
            smallest[m] = Smallest(float(found["value"]), dict(found["task"]))
    return DesignRow(
        index,
        values,
        "evaluated",
        poses=gate.poses,
        by_kind=dict(sorted(gate.kinds.items())),
        smallest=smallest,
        failing=gate.failing,
        measure=settings.measure,
    )


# --- many designs -----------------------------------------------------------------------


_WINDOW_PER_WORKER = 4  # designs in flight or waiting to be written, per worker
_JOB: tuple[RobotFactory, Workspace, Settings] | None = None  # a pool process's sweep


def run_sweep(
    factory: RobotFactory,
    designs: Sequence[Mapping[str, float]],
    workspace: Workspace,
    settings: Settings,
    *,
    workers: int = 1,
    client: Any = None,
) -> Iterator[DesignRow]:
    """The rows of ``designs`` (:func:`evaluate_design`), in design order.

    With ``client`` (a ``dask.distributed.Client``) each design is a task of the
    cluster; otherwise ``workers`` local processes share them (one: here). Results
    come back in any order and are given in design order from a reorder buffer; at
    most ``4 × workers`` designs are in flight or buffered, so memory does not grow
    with the sweep. Each row is computed by the same function from the same inputs
    whichever way, so the rows are the same.
    """
    if client is not None:
        yield from _on_cluster(factory, designs, workspace, settings, client)
    elif workers <= 1 or len(designs) <= 1:
        for i, values in enumerate(designs):
            yield evaluate_design(i, values, factory, workspace, settings)
    else:
        yield from _on_processes(factory, designs, workspace, settings, workers)


def _on_processes(
    factory: RobotFactory,
    designs: Sequence[Mapping[str, float]],
    workspace: Workspace,
    settings: Settings,
    workers: int,
) -> Iterator[DesignRow]:
    import concurrent.futures as cf
    import multiprocessing

    # Forked, as scan's pool: the factory (a closure, maybe) is inherited, not pickled;
    # only (index, values) go to a process and a row comes back.
    context = multiprocessing.get_context("fork")
    pool = cf.ProcessPoolExecutor(
        min(workers, len(designs)),
        mp_context=context,
        initializer=_start_process,
        initargs=(factory, workspace, settings),
    )
    window = _WINDOW_PER_WORKER * workers
    pending: set[cf.Future[DesignRow]] = set()
    done: dict[int, DesignRow] = {}
    submitted = written = 0
    try:
        while written < len(designs):
            while submitted < len(designs) and submitted - written < window:
                pending.add(pool.submit(_evaluate_here, submitted, dict(designs[submitted])))
                submitted += 1
            finished, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in finished:
                row = future.result()
                done[row.index] = row
            while written in done:
                yield done.pop(written)
                written += 1
    except BaseException:
        # An error, Ctrl-C, or the consumer closing the generator: no more designs.
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _start_process(factory: RobotFactory, workspace: Workspace, settings: Settings) -> None:
    import signal

    # Ctrl-C reaches the whole process group: the sweep's process stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the sweep's handler (gcasing.io.outputs)
    global _JOB
    _JOB = (factory, workspace, settings)


def _evaluate_here(index: int, values: dict[str, float]) -> DesignRow:
    assert _JOB is not None
    return evaluate_design(index, values, *_JOB)


def _on_cluster(
    factory: RobotFactory,
    designs: Sequence[Mapping[str, float]],
    workspace: Workspace,
    settings: Settings,
    client: Any,
) -> Iterator[DesignRow]:
    from distributed import as_completed

    workers = max(1, len(client.scheduler_info().get("workers", {})))
    window = _WINDOW_PER_WORKER * workers
    job = client.scatter((factory, workspace, settings), broadcast=True)
    token = os.urandom(6).hex()
    # The client's own loop: a cluster client is not made the process's default.
    futures = as_completed(loop=client.loop)  # type: ignore[no-untyped-call]
    live: dict[int, Any] = {}
    done: dict[int, DesignRow] = {}
    submitted = written = 0

    def submit() -> None:
        nonlocal submitted
        future = client.submit(
            _evaluate_job,
            submitted,
            dict(designs[submitted]),
            job,
            key=f"design-{token}-{submitted}",
        )
        live[submitted] = future
        futures.add(future)  # type: ignore[no-untyped-call]
        submitted += 1

    try:
        while submitted < len(designs) and submitted < window:
            submit()
        for future in futures:
            row = future.result()
            live.pop(row.index, None)
            done[row.index] = row
            while written in done:
                yield done.pop(written)
                written += 1
            while submitted < len(designs) and submitted - written < window:
                submit()
    finally:
        if live:
            client.cancel(list(live.values()))


def _evaluate_job(
    index: int, values: dict[str, float], job: tuple[RobotFactory, Workspace, Settings]
) -> DesignRow:
    return evaluate_design(index, values, *job)
