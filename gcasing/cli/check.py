"""``gcasing check``: poses of robot files or closed-loop files, judged one by one."""

from __future__ import annotations

from pathlib import Path

from gcasing.cli.options import (
    ActuatedOpt,
    ActuatorsOpt,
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
    PoseOpt,
    PosesOpt,
    RobotsArg,
    RootOpt,
    SetOpt,
    ToleranceOpt,
)
from gcasing.cli.running import fail, run


def check(
    robots: RobotsArg,
    pose: PoseOpt = None,
    poses: PosesOpt = None,
    actuators: ActuatorsOpt = None,
    fmt: FormatOpt = Format.table,
    margin: MarginOpt = None,
    measure: MeasureOpt = Measure.sigma_ratio,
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
    """Check poses (default: the home pose) for singularity, and say which kind and why.

    Per pose: verdict, kind, class (and equivalent classes), normalised det, σ ratio,
    the class's conditions (raw and unit), the geometric case and, at a singularity,
    the uncontrolled motion. A closed-loop file (.urdf with its loop sidecar, MJCF .xml)
    is mounted and judged from its closure Jacobian (docs/closed-loops.md).
    """

    def body() -> int:
        from gcasing.cli.loops import loop_check
        from gcasing.cli.options import (
            loop_files_only,
            loop_options,
            no_modes,
            no_set,
            yaml_options,
        )
        from gcasing.engine.loopfile import LoopOptions, is_loop_file

        loop = LoopOptions(
            loops, configuration, base, platform, actuated, keyframe, closure_tolerance
        )
        if fmt is Format.csv:
            raise fail("--format csv is for scans; use table, json or github")
        if any(is_loop_file(p) for p in robots):
            loop_files_only(robots)
            no_set(settings, robots)
            no_modes(mode, all_modes)
            loop_options("check", pose, poses)
            return loop_check(robots, actuators, loop, fmt, margin, tolerance)
        yaml_options(loop)
        requests = (pose, poses, actuators)
        return _check_robots(
            robots, requests, fmt, margin, measure, tolerance, settings, mode, all_modes
        )

    run(debug, body, root)


def _check_robots(
    robots: list[Path],
    asked: tuple[list[str] | None, Path | None, list[str] | None],
    fmt: Format,
    margin: float | None,
    measure: Measure,
    tolerance: float,
    settings: list[str] | None,
    mode: list[str] | None,
    all_modes: bool,
) -> int:
    """``check`` of robot description files: the poses ``asked`` (``--pose``,
    ``--poses``, ``--actuators``) of each robot evaluated
    (:func:`gcasing.engine.requests.evaluate_requests`), rendered."""
    from gcasing.cli.options import parsed_settings
    from gcasing.cli.render import emit
    from gcasing.engine.outcome import Outcome, exit_code
    from gcasing.engine.requests import (
        evaluate_requests,
        load_robot,
        requests,
        with_modes_given,
    )

    given = parsed_settings(settings)
    outcomes = []
    margin_value = 0.0 if margin is None else margin
    if mode and all_modes:
        raise fail("--mode and --all-modes: give one (--all-modes tries every mode)")
    for path in robots:
        robot = with_modes_given(load_robot(path, given), mode)
        results = evaluate_requests(robot, requests(robot, *asked), tolerance, all_modes)
        outcomes.append(Outcome.of(robot, results, measure.value, margin_value))
    emit(
        fmt,
        outcomes,
        tolerance=tolerance,
        measure=measure.value,
        margin=margin_value,
        detailed=True,
    )
    return exit_code(outcomes)
