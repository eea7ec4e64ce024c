"""``gcasing sweep``: a robot's design parameters swept, one gate per design."""

from __future__ import annotations

import enum
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from gcasing.cli.options import DebugOpt, ProgressOpt, RootOpt
from gcasing.cli.running import progress_bar, run, stdout_console
from gcasing.text import shown

if TYPE_CHECKING:
    from gcasing.engine.sweeprun import SweepPlan, SweepResult


class SweepFormat(enum.StrEnum):
    table = "table"
    json = "json"
    csv = "csv"


_SWEEP_ROWS = 20  # designs listed by a sweep's table (the best first)


def sweep(
    design: Annotated[
        Path,
        typer.Argument(
            help="Sweep file (YAML): robot, parameters (grid or sample), workspace, margin.",
            metavar="SWEEP_FILE",
        ),
    ],
    out: Annotated[
        Path | None, typer.Option("--out", help="Write one row per design: .csv or .json.")
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot", help="Draw a design-space map over two parameters (PNG, SVG or PDF)."
        ),
    ] = None,
    plot_parameters: Annotated[
        str | None,
        typer.Option(
            "--plot-parameters",
            help="The two parameters of the map, NAME,NAME (default: the sweep's two).",
        ),
    ] = None,
    fmt: Annotated[
        SweepFormat, typer.Option("--format", "-f", help="Output: table, json or csv.")
    ] = SweepFormat.table,
    workers: Annotated[
        int,
        typer.Option(
            "--workers",
            help="Local processes, a design each at a time (default 0: all cores); the "
            "rows are the same with any number.",
            min=0,
        ),
    ] = 0,
    cluster: Annotated[
        str | None,
        typer.Option(
            "--cluster",
            envvar="GCASING_CLUSTER",
            help="Run the designs on a Dask distributed cluster at this scheduler address "
            "(tcp://host:8786); needs gcasing[cluster]. The rows are the same as local.",
        ),
    ] = None,
    progress: ProgressOpt = None,
    root: RootOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Sweep a robot's design parameters: one gate per design (a grid of designs or a
    random or Latin-hypercube sample), the best designs first. Exit 0 when every
    design passes, 1 otherwise."""

    def body() -> int:
        from gcasing.engine.sweeprun import plan_sweep, run_planned

        plan = plan_sweep(
            design,
            out=out,
            plot=plot,
            plot_parameters=plot_parameters,
            json_stdout=fmt is SweepFormat.json,
            workers=workers,
            cluster=cluster,
        )
        result = run_planned(
            plan,
            out=out,
            csv_stdout=sys.stdout if fmt is SweepFormat.csv else None,
            json_stdout=sys.stdout if fmt is SweepFormat.json else None,
            listed=_SWEEP_ROWS,
            progress=progress_bar(progress),
        )
        if fmt is SweepFormat.table:
            _table(plan, result)
        if plan.axes is not None and plot is not None:
            _design_map(plan, result, plot)
        return 0 if result.failed == 0 else 1

    run(debug, body, root)


def _table(plan: SweepPlan, result: SweepResult) -> None:
    """The best designs as a table (:func:`gcasing.io.report.print_sweep`) and the
    summary line."""
    from gcasing.io import report

    spec, settings, ranked = plan.spec, plan.spec.settings, result.ranked
    console = stdout_console()
    if len(spec) > _SWEEP_ROWS:
        console.print(
            f"the best {_SWEEP_ROWS} of {len(spec)} designs (--out FILE writes every row)",
            highlight=False,
            markup=False,
        )
    report.print_sweep(
        console,
        f"{spec.robot.name}, sweep {plan.design}",
        ranked,
        spec.names,
        measure=settings.measure,
        margin=settings.margin,
    )
    line = f"{len(spec)} designs: {result.passed} pass, {result.failed} fail"
    line += f" ({result.invalid} invalid)" if result.invalid else ""
    if ranked:
        top = ranked[0]
        values = ", ".join(f"{k}={v:.6g}" for k, v in top.parameters.items())
        line += f"; best design {top.index} ({values})"
        if math.isfinite(top.score()):
            line += f": smallest {settings.measure} {top.score():.4g}"
    console.print(shown(line), highlight=False, markup=False)


def _design_map(plan: SweepPlan, result: SweepResult, plot: Path) -> None:
    """``--plot``: the design-space map (:func:`gcasing.io.plots.plot_design_map`)."""
    from gcasing.engine.runs import write_plot
    from gcasing.io import plots

    assert plan.axes is not None
    spec, settings = plan.spec, plan.spec.settings
    points, scores, passed = result.design_map()
    write_plot(
        plot,
        plots.plot_design_map,
        plan.axes,
        points,
        scores,
        passed,
        measure=settings.measure,
        margin=settings.margin,
        title=f"{spec.robot.name}, {plan.design.name}: {len(spec)} designs, {result.passed} pass",
    )
