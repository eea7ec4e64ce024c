"""``gcasing explain``: one pose in full."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from gcasing.cli.options import (
    ActuatedOpt,
    BaseOpt,
    ClosureToleranceOpt,
    ConfigurationOpt,
    DebugOpt,
    ExplainFormat,
    ExplainFormatOpt,
    Format,
    KeyframeOpt,
    LoopsOpt,
    ModeOpt,
    PlatformOpt,
    RootOpt,
    SetOpt,
    ToleranceOpt,
)
from gcasing.cli.running import run
from gcasing.text import json_text


def explain(
    robot_file: Annotated[
        Path,
        typer.Argument(
            help="Robot description file (YAML) or closed-loop file.", metavar="ROBOT_FILE"
        ),
    ],
    pose: Annotated[
        str | None, typer.Option("--pose", help="Task coordinates (default: home).")
    ] = None,
    actuators: Annotated[
        str | None, typer.Option("--actuators", help="Actuated joint values instead of a pose.")
    ] = None,
    fmt: ExplainFormatOpt = ExplainFormat.table,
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
    root: RootOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Explain one pose in full: every leg's joint screws and wrenches, the governing
    lines with their twelve GCA points, the superbracket monomials that vanish and why,
    the class and its conditions with the paper's equation numbers."""

    def body() -> int:
        from gcasing.cli.loops import loop_check
        from gcasing.cli.options import loop_options, no_modes, no_set, yaml_options
        from gcasing.engine.loopfile import LoopOptions, is_loop_file
        from gcasing.io.poses import PoseInputError

        loop = LoopOptions(
            loops, configuration, base, platform, actuated, keyframe, closure_tolerance
        )
        if pose is not None and actuators is not None:
            raise PoseInputError("give --pose or --actuators, not both")
        if is_loop_file(robot_file):
            no_set(settings, [robot_file])
            no_modes(mode)
            loop_options("explain", pose)
            text = Format.json if fmt is ExplainFormat.json else Format.table
            asked = [actuators] if actuators is not None else None
            return loop_check([robot_file], asked, loop, text, 0.0, tolerance)
        yaml_options(loop)
        return _explain_robot(robot_file, pose, actuators, fmt, tolerance, settings, mode)

    run(debug, body, root)


def _explain_robot(
    robot_file: Path,
    pose: str | None,
    actuators: str | None,
    fmt: ExplainFormat,
    tolerance: float,
    settings: list[str] | None,
    mode: list[str] | None,
) -> int:
    """``explain`` of a robot description: the pose evaluated
    (:func:`gcasing.engine.requests.evaluate_requests`), its report
    (:func:`gcasing.io.report.explain_text` or ``explain_document``)."""
    from gcasing.cli.options import parsed_settings
    from gcasing.engine.requests import (
        evaluate_requests,
        load_robot,
        requests,
        with_modes_given,
    )
    from gcasing.io import report

    robot = with_modes_given(load_robot(robot_file, parsed_settings(settings)), mode)
    items = requests(
        robot,
        [pose] if pose is not None else None,
        None,
        [actuators] if actuators is not None else None,
    )
    (result,) = evaluate_requests(robot, items, tolerance)
    if fmt is ExplainFormat.json:
        document = report.explain_document(robot, result, tolerance=tolerance)
        sys.stdout.write(json_text(document, indent=2) + "\n")
    else:
        typer.echo(report.explain_text(robot, result))
    return 0 if result.passes("sigma_ratio", 0.0) else 1
