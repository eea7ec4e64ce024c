"""``gcasing scan``: a grid or a pose file of robot files or closed-loop files, its
summary, rows (``--out``) and map (``--plot``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from gcasing.cli.options import (
    SCAN_ROWS,
    ActuatedOpt,
    AllModesOpt,
    BaseOpt,
    ClosureToleranceOpt,
    ConfigurationOpt,
    DebugOpt,
    Format,
    FormatOpt,
    KeyframeOpt,
    LoopsOpt,
    MarginOpt,
    Measure,
    MeasureOpt,
    ModeOpt,
    PlatformOpt,
    PlotMeasureOpt,
    PosesOpt,
    ProgressOpt,
    RangesOpt,
    RobotsArg,
    RootOpt,
    ScanOutOpt,
    ScanPlotOpt,
    ScanWorkersOpt,
    SetOpt,
    ToleranceOpt,
)
from gcasing.cli.running import fail, progress_bar, run, warn

if TYPE_CHECKING:
    from gcasing.engine.loopfile import LoopOptions


@dataclass(frozen=True)
class _Scan:
    """The options of one ``scan`` that both kinds of file take."""

    robots: list[Path]
    ranges: list[str] | None
    poses: Path | None
    out: Path | None
    plot: Path | None
    plot_measure: str | None
    fmt: Format
    margin: float | None
    measure: Measure
    tolerance: float
    progress: bool | None


def scan(
    robots: RobotsArg,
    ranges: RangesOpt = None,
    poses: PosesOpt = None,
    out: ScanOutOpt = None,
    plot: ScanPlotOpt = None,
    fmt: FormatOpt = Format.table,
    margin: MarginOpt = None,
    measure: MeasureOpt = Measure.sigma_ratio,
    plot_measure: PlotMeasureOpt = None,
    progress: ProgressOpt = None,
    workers: ScanWorkersOpt = 0,
    tolerance: ToleranceOpt = 1e-9,
    loops: LoopsOpt = None,
    configuration: ConfigurationOpt = None,
    keyframe: KeyframeOpt = None,
    base: BaseOpt = None,
    platform: PlatformOpt = None,
    actuated: ActuatedOpt = None,
    closure_tolerance: ClosureToleranceOpt = None,
    settings: SetOpt = None,
    mode: ModeOpt = None,
    all_modes: AllModesOpt = False,
    root: RootOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Scan a grid of task coordinates (or a pose file), in one working mode.

    Prints a summary (poses, singular count by kind, unreachable count, the pose of
    smallest margin) and writes the rows with --out and a map with --plot.
    """
    asked = _Scan(
        robots, ranges, poses, out, plot, plot_measure, fmt, margin, measure, tolerance, progress
    )

    def body() -> int:
        from gcasing.cli.options import (
            loop_files_only,
            no_modes,
            no_set,
            parsed_settings,
            yaml_options,
        )
        from gcasing.engine.loopfile import LoopOptions, is_loop_file

        loop = LoopOptions(
            loops, configuration, base, platform, actuated, keyframe, closure_tolerance
        )
        if any(is_loop_file(p) for p in robots):
            loop_files_only(robots)
            no_set(settings, robots)
            no_modes(mode, all_modes)
            return _scan_loops(asked, loop)
        yaml_options(loop)
        return _scan_robots(asked, parsed_settings(settings), mode, all_modes, workers)

    run(debug, body, root)


def _scan_loops(asked: _Scan, loop: LoopOptions) -> int:
    """``scan`` of closed-loop files (:func:`gcasing.engine.loopscan.scan_loop_files`),
    each file's table rendered as it is done."""
    import sys

    from gcasing.cli.loops import scan_table
    from gcasing.engine.loopscan import LoopScanRequest, scan_loop_files
    from gcasing.io.poses import PoseInputError

    if bool(asked.ranges) == (asked.poses is not None):
        raise PoseInputError(
            "scan of a closed-loop file takes either --range ACTUATOR=A:B:N options "
            "or --poses FILE (columns: actuators)"
        )
    request = LoopScanRequest(
        ranges=asked.ranges,
        poses_file=asked.poses,
        options=loop,
        margin=asked.margin,
        measure=asked.measure.value,
        tolerance=asked.tolerance,
        listed=SCAN_ROWS,
    )
    table = asked.fmt is Format.table
    return scan_loop_files(
        asked.robots,
        request,
        stdout=sys.stdout,
        stdout_kind=None if table else asked.fmt.value,
        out=asked.out,
        plot=asked.plot,
        plot_measure=asked.plot_measure,
        progress=progress_bar(asked.progress),
        warn=warn,
        render=scan_table if table else None,
    )


def _scan_robots(
    asked: _Scan,
    overrides: dict[str, float],
    mode: list[str] | None,
    all_modes: bool,
    workers: int,
) -> int:
    """``scan`` of robot description files (:func:`gcasing.engine.outcome.scan_robots`),
    rendered (:func:`gcasing.cli.render.emit`); then ``--out`` and ``--plot``."""
    from gcasing.cli.render import emit
    from gcasing.engine import outcome as scans
    from gcasing.io.poses import PoseInputError

    out, plot = asked.out, asked.plot
    margin = 0.0 if asked.margin is None else asked.margin
    if bool(asked.ranges) == (asked.poses is not None):
        raise PoseInputError("scan takes either --range options or --poses FILE")
    if mode and all_modes:
        raise fail("--mode and --all-modes: give one (--all-modes tries every mode)")
    if all_modes and (plot is not None or (out is not None and out.suffix == ".parquet")):
        option = "--plot" if plot is not None else "--out FILE.parquet"
        raise fail(
            f"{option} draws or writes one mode's rows; --all-modes scans every "
            "combination: use --out FILE.csv or .json (each row names its modes)"
        )
    suffix = scans.check_scan_outputs(asked.robots, asked.poses, out, plot)
    outcomes: list[scans.Outcome] = []
    try:
        grids, stdout_csv = scans.scan_robots(
            outcomes,
            asked.robots,
            ranges=asked.ranges,
            poses=asked.poses,
            out=out,
            suffix=suffix,
            stdout=asked.fmt.value,
            overrides=overrides,
            mode=mode,
            all_modes=all_modes,
            tolerance=asked.tolerance,
            measure=asked.measure.value,
            margin=margin,
            plot_measure=(asked.plot_measure or "det") if plot is not None else None,
            workers=workers,
            listed=SCAN_ROWS,
            progress=progress_bar(asked.progress),
        )
        emit(
            asked.fmt,
            outcomes,
            tolerance=asked.tolerance,
            measure=asked.measure.value,
            margin=margin,
            detailed=False,
            stdout_csv=stdout_csv,
        )
        if out is not None:
            scans.write_rows(out, outcomes, asked.tolerance)
    finally:
        for outcome in outcomes:
            outcome.discard()
    if plot is not None:
        scans.write_maps(plot, outcomes, grids)
    return scans.exit_code(outcomes)
