"""A sweep run end to end (``gcasing sweep``): the sweep file and the outputs checked
before any work (:func:`plan_sweep`), then its designs evaluated
(:func:`gcasing.engine.sweep.run_sweep`, here or on a cluster) and streamed as they come
— each design's CSV row to ``--out`` and standard output, the best designs kept in a
bounded heap, every row kept only for a JSON document, the map's points gathered —
into a :class:`SweepResult` (:func:`run_planned`); the command line renders it.
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from gcasing.engine.runs import Progress, no_progress, why
from gcasing.text import json_text

if TYPE_CHECKING:
    import numpy as np

    from gcasing.engine.sweep import DesignRow, RobotText
    from gcasing.model.sweep_file import Sweep

JSON_DESIGNS = 10**5  # designs of a sweep's JSON output (the document is made in memory)


@dataclass(frozen=True)
class SweepPlan:
    """A sweep ready to run: its file read (``spec``), the robot factory, the task
    coordinates of the nominal design, the map's two parameters (None: no map),
    whether every row is kept (a JSON output), the cluster's address (None: local) and
    the local processes."""

    design: Path
    spec: Sweep
    factory: RobotText
    task: tuple[str, ...]
    axes: tuple[str, str] | None
    keep_all: bool
    address: str | None
    workers: int


def plan_sweep(
    design: Path,
    *,
    out: Path | None,
    plot: Path | None,
    plot_parameters: str | None,
    json_stdout: bool,
    workers: int,
    cluster: str | None,
) -> SweepPlan:
    """Read the sweep file ``design`` and refuse, before any work, what cannot run: a
    malformed cluster address, an unknown ``GCASING_ENGINE``, a closed-loop robot, an
    ``--out`` or ``--plot`` that cannot be written, a map's parameters the sweep has not,
    a JSON output too large, ``--workers`` with ``--cluster``; the robot file built with
    its own values (a file that cannot be loaded, a parameter it does not have, a
    workspace that does not fit it, are bad input; a design that cannot be built, the
    first included, is an invalid row)."""
    from gcasing.engine import sweep as sweeping
    from gcasing.engine.coded import chosen_engine
    from gcasing.engine.loopfile import is_loop_file
    from gcasing.engine.runs import check_out, check_plot_file
    from gcasing.io.poses import Grid, PoseInputError
    from gcasing.model import sweep_file

    address = cluster or None  # GCASING_CLUSTER set but empty: local
    if address is not None:
        from gcasing.engine.cluster import parse_address

        parse_address(address)  # a malformed address before any work
    chosen_engine()  # an unknown GCASING_ENGINE before any work, not a design's error
    spec = sweep_file.read_sweep(design)
    if is_loop_file(spec.robot):
        raise PoseInputError(
            f"{design}: robot {spec.robot}: a sweep reads robot description files "
            "(.yaml), not closed-loop files"
        )
    inputs = [design, spec.robot]
    if out is not None:
        check_out(out, parquet_refused_by="a sweep", inputs=inputs)
    axes: tuple[str, str] | None = None
    if plot is not None:
        check_plot_file(plot, inputs)
        axes = _map_axes(spec, plot_parameters)
    elif plot_parameters is not None:
        raise PoseInputError("--plot-parameters goes with --plot")
    keep_all = json_stdout or (out is not None and out.suffix.lower() == ".json")
    if keep_all and len(spec) > JSON_DESIGNS:
        raise PoseInputError(
            f"a sweep of {len(spec)} designs is too large for JSON output (at most "
            f"{JSON_DESIGNS}): use --out FILE.csv"
        )
    if address is not None and workers:
        raise PoseInputError("give --workers (local processes) or --cluster, not both")
    factory = sweeping.RobotText.read(spec.robot)
    first = factory.nominal(spec.names)
    items = spec.workspace.items(first)
    if not isinstance(items, Grid):
        next(iter(items), None)  # a pose file's header
    count = workers if workers > 0 else (os.cpu_count() or 1)
    return SweepPlan(design, spec, factory, first.task, axes, keep_all, address, count)


def _map_axes(spec: Sweep, plot_parameters: str | None) -> tuple[str, str]:
    """The two parameters of ``--plot``'s map: ``--plot-parameters NAME,NAME`` or the
    sweep's two."""
    from gcasing.io.poses import PoseInputError

    chosen = (
        [n.strip() for n in plot_parameters.split(",")]
        if plot_parameters is not None
        else list(spec.names)
    )
    if len(chosen) != 2 or len(set(chosen)) != 2:
        raise PoseInputError(
            "--plot draws a map over two parameters: "
            + (
                f"--plot-parameters {plot_parameters!r} names {len(chosen)}"
                if plot_parameters is not None
                else f"the sweep has {len(spec.names)}; choose two with "
                "--plot-parameters NAME,NAME"
            )
        )
    for name in chosen:
        if name not in spec.names:
            raise PoseInputError(
                f"--plot-parameters: {name!r} is not a parameter of the sweep "
                f"(parameters: {', '.join(spec.names)})"
            )
    return (chosen[0], chosen[1])


@dataclass
class SweepResult:
    """A sweep's outcome: the counts of passing, failing (invalid included) and invalid
    designs, the best ``listed`` rows best first (``ranked``), every row when kept, and
    the map's points (the two parameters, the score, passed)."""

    designs: int
    passed: int = 0
    failed: int = 0
    invalid: int = 0
    ranked: list[DesignRow] = field(default_factory=list)
    kept: list[DesignRow] = field(default_factory=list)
    plotted: list[tuple[float, float, float, bool]] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """The JSON document's ``summary``."""
        out: dict[str, Any] = {
            "designs": self.designs,
            "passed": self.passed,
            "failed": self.failed,
            "invalid": self.invalid,
        }
        if self.ranked:
            out["best"] = self.ranked[0].index
        return out

    def design_map(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The map's points (n, 2), scores (n,) and whether each passed (n,)."""
        import numpy as np

        data = np.array([p[:3] for p in self.plotted], dtype=float).reshape(-1, 3)
        return data[:, :2], data[:, 2], np.array([p[3] for p in self.plotted], dtype=bool)


def run_planned(
    plan: SweepPlan,
    *,
    out: Path | None,
    csv_stdout: IO[str] | None = None,
    json_stdout: IO[str] | None = None,
    listed: int = 20,
    progress: Progress = no_progress,
) -> SweepResult:
    """Evaluate ``plan``'s designs: the CSV rows streamed to ``--out`` (``.csv``) and
    ``csv_stdout``, the JSON document written to ``--out`` (``.json``) and
    ``json_stdout`` at the end, through a temporary file (nothing partially written);
    the best ``listed`` rows ranked (:func:`gcasing.engine.sweep.rank_key`)."""
    from gcasing.errors import OutputError
    from gcasing.io import outputs

    client = _cluster_client(plan.address) if plan.address is not None else None
    csv_out = out is not None and out.suffix.lower() == ".csv"
    partial = None
    try:
        sinks: list[Any] = []
        if out is not None:
            try:
                fd, partial = outputs.temporary(out.parent)
            except OSError as exc:
                raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
            handle = os.fdopen(fd, "w", encoding="utf-8", newline="")
            if csv_out:
                sinks.append(handle)
        if csv_stdout is not None:
            sinks.append(csv_stdout)
        result = _stream(plan, client, sinks, listed, progress)
        if plan.keep_all:
            text = sweep_document(plan, result)
            if out is not None and not csv_out:
                try:
                    handle.write(text)
                except OSError as exc:
                    raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
            if json_stdout is not None:
                json_stdout.write(text)
        for f in sinks:
            f.flush()
        if partial is not None and out is not None:
            try:
                handle.close()
            except OSError as exc:
                raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
            outputs.commit("--out", partial, out)
    finally:
        if partial is not None:
            handle.close()
            outputs.discard(partial)
        if client is not None:
            client.close()
    return result


def _stream(
    plan: SweepPlan, client: Any, sinks: Sequence[Any], listed: int, progress: Progress
) -> SweepResult:
    """The designs' rows as they come: written to the CSV ``sinks``, counted, the best
    ``listed`` kept (a bounded heap of the worst first)."""
    import csv

    from gcasing.engine import sweep as sweeping

    spec, task, axes = plan.spec, plan.task, plan.axes
    writers = [csv.writer(f, lineterminator="\n") for f in sinks]
    for writer in writers:
        writer.writerow(sweeping.csv_header(spec.names, task))
    result = SweepResult(len(spec))
    best: list[Any] = []
    rows = sweeping.run_sweep(
        plan.factory,
        spec.designs,
        spec.workspace,
        spec.settings,
        workers=plan.workers,
        client=client,
    )
    with progress(f"sweeping {len(spec)} designs", len(spec)) as advance:
        try:
            for row in rows:
                fields = sweeping.csv_fields(row, spec.names, task)
                for writer in writers:
                    writer.writerow(fields)
                result.passed += row.passed
                result.invalid += row.status == "invalid"
                result.failed += not row.passed
                item = (tuple(-k for k in sweeping.rank_key(row)), row)
                if len(best) < listed:
                    heapq.heappush(best, item)
                elif item > best[0]:
                    heapq.heapreplace(best, item)
                if plan.keep_all:
                    result.kept.append(row)
                if axes is not None:
                    at = (row.parameters[axes[0]], row.parameters[axes[1]])
                    result.plotted.append((*at, row.score(), row.passed))
                advance(1)
        finally:
            if hasattr(rows, "close"):
                rows.close()
    result.ranked = [row for _, row in sorted(best, reverse=True)]
    return result


def sweep_document(plan: SweepPlan, result: SweepResult) -> str:
    """The JSON document of a sweep (``docs/sweeps.md``), as text."""
    from gcasing.io import report

    spec, settings = plan.spec, plan.spec.settings
    document = {
        "sweep": str(plan.design),
        "robot": str(spec.robot),
        "parameters": list(spec.names),
        "sampling": spec.sampling,
        "task_coordinates": list(plan.task),
        "margin": settings.margin,
        "measure": settings.measure,
        "tolerance": settings.tolerance,
        "summary": result.summary(),
        "designs": [r.to_dict() for r in result.kept],
    }
    return json_text(report.json_safe(document), indent=2) + "\n"


def _cluster_client(address: str) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address``:
    :func:`gcasing.engine.cluster.connect` (the address checked first; one line on failure)."""
    from gcasing.engine.cluster import connect

    return connect(address)
