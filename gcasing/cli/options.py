"""The command line's options: the output formats, every option shared by several
commands (its help text once), and the checks of options against the kind of file
given (a closed-loop file's options for a robot description, and the reverse).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from gcasing.cli.running import fail

if TYPE_CHECKING:
    from gcasing.engine.loopfile import LoopOptions

SCAN_ROWS = 20  # failing poses listed by a scan's table
JSON_ROWS = 10**6  # rows of a grid scan's JSON output (the document is made in memory)


class Format(enum.StrEnum):
    table = "table"
    json = "json"
    csv = "csv"
    github = "github"


class ExplainFormat(enum.StrEnum):
    table = "table"
    json = "json"


class Measure(enum.StrEnum):
    sigma_ratio = "sigma_ratio"
    det = "det"
    condition = "condition"


RobotsArg = Annotated[
    list[Path],
    typer.Argument(
        help="Robot description files (YAML), or closed-loop files (.urdf + loop sidecar, "
        "MJCF .xml).",
        show_default=False,
        metavar="ROBOT_FILE...",
    ),
]
PoseOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--pose",
        help="Task coordinates, in the robot's task order (0,0,0.35) or by name (z=0.3). "
        "Repeat for several poses.",
    ),
]
PosesOpt = Annotated[
    Path | None,
    typer.Option("--poses", help="A CSV (header: task coordinate names) or YAML list of poses."),
]
ActuatorsOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--actuators",
        help="Actuated joint values (forward kinematics), in actuated-joint order or by name.",
    ),
]
FormatOpt = Annotated[
    Format, typer.Option("--format", "-f", help="Output: table, json, csv (scan) or github.")
]


def finite(value: float | None) -> float | None:
    """Option callback: a NaN or an infinity is bad input (exit 2), not a silent no-op."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter(f"must be a finite number, got {value}")
    return value


MarginOpt = Annotated[
    float | None,
    typer.Option(
        "--margin",
        help="Fail poses whose measure is below this, not only singular ones (default 0; "
        "for a mechanism file, its margin).",
        min=0,
        callback=finite,
    ),
]
MeasureOpt = Annotated[
    Measure,
    typer.Option(
        "--measure",
        help="Margin measure: sigma_ratio (σmin/σmax), det (|normalised det|) or condition "
        "(smallest |unit condition| of the class).",
    ),
]
ToleranceOpt = Annotated[
    float,
    typer.Option(
        "--tolerance", help="Singular when σmin/σmax is at most this.", min=0, callback=finite
    ),
]
ClosureToleranceOpt = Annotated[
    float | None,
    typer.Option(
        "--closure-tolerance",
        help="Closed-loop files: a configuration is closed when every loop's residual is at "
        "most this many metres and radians (default: what the file's printed digits allow; "
        "docs/closed-loops.md).",
        min=0,
        callback=finite,
        metavar="T",
    ),
]
DebugOpt = Annotated[bool, typer.Option("--debug", help="Show tracebacks of errors.")]
ProgressOpt = Annotated[
    bool | None,
    typer.Option(
        "--progress/--no-progress", help="Progress bar on stderr (default: if a terminal)."
    ),
]
RootOpt = Annotated[
    Path | None,
    typer.Option(
        "--root",
        help="A directory the paths written in the files read may lead into (robot, "
        "poses_file, urdf, loops); by default each stays inside its file's folder.",
        metavar="DIR",
        exists=True,
        file_okay=False,
        dir_okay=True,
    ),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="NAME=VALUE: a parameter of a parametric robot file for this run, in the "
        "parameter's unit (docs/parameters.md); repeat it or separate by commas.",
        metavar="NAME=VALUE",
    ),
]
ModeOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--mode",
        help="LEG=MODE: solve that leg in that working mode (a name of its closed-form "
        "solutions, e.g. elbow-; docs/robot-format.md, Working and assembly modes) "
        "instead of the file's; repeat it or separate by commas.",
        metavar="LEG=MODE",
    ),
]
AllModesOpt = Annotated[
    bool,
    typer.Option(
        "--all-modes",
        help="Evaluate every pose in every combination of the legs' working modes (the "
        "file's first), one result each, naming its modes.",
    ),
]
LoopsOpt = Annotated[
    Path | None,
    typer.Option(
        "--loops",
        help="Loop sidecar of a .urdf (closed_loop, type, name_mot); default: robot.yaml, "
        "<stem>.yaml or the one YAML file with closed_loop beside it, else closing_* frames.",
    ),
]
ConfigurationOpt = Annotated[
    str | None,
    typer.Option(
        "--configuration",
        help="Closed-loop files: joint values name=value,... to mount nearest (default: "
        "the file's neutral configuration).",
    ),
]
KeyframeOpt = Annotated[
    str | None,
    typer.Option(
        "--keyframe",
        help="MJCF closed-loop files: mount nearest this <keyframe> (its qpos; default: "
        "the file's qpos0); --configuration values are set on top of it.",
        metavar="NAME",
    ),
]
BaseOpt = Annotated[
    str | None,
    typer.Option(
        "--base",
        help="Closed-loop files: the link that is the base of the Grassmann-Cayley analysis "
        "(default: the root).",
        metavar="LINK",
    ),
]
ActuatedOpt = Annotated[
    str | None,
    typer.Option(
        "--actuated",
        help="Closed-loop files with --base/--platform: the sub-mechanism's actuated joints "
        "JOINT,... (default: the file's actuated joints on its legs); alone, for a file "
        "that declares none.",
        metavar="JOINTS",
    ),
]
PlatformOpt = Annotated[
    str | None,
    typer.Option(
        "--platform",
        help="Closed-loop files: the link that is the platform (default: the body every loop "
        "closes onto, if there is one).",
        metavar="LINK",
    ),
]

ExplainFormatOpt = Annotated[
    ExplainFormat,
    typer.Option(
        "--format", "-f", help="Output: table (text) or json (the same as one document)."
    ),
]
RangesOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--range",
        help="NAME=START:STOP:COUNT for a task coordinate (an actuated joint of a "
        "closed-loop file); repeat for a grid. Other coordinates stay at their home "
        "values.",
    ),
]
ScanOutOpt = Annotated[
    Path | None,
    typer.Option(
        "--out",
        help="Write one row per pose: .csv, .json or .parquet (Parquet needs pyarrow).",
    ),
]
ScanPlotOpt = Annotated[
    Path | None,
    typer.Option("--plot", help="Draw a singularity map of a 2-D scan (PNG, SVG or PDF)."),
]
PlotMeasureOpt = Annotated[
    str | None,
    typer.Option(
        "--plot-measure",
        help="What the map's colours show: det (signed normalised det; the default), "
        "a condition name of the robot's class (signed unit value, e.g. constraint), "
        "sigma_ratio (σmin/σmax), log-sigma (log10 σmin/σmax) or condition (smallest "
        "|unit condition|). Every condition's zero level is drawn whatever is shown. "
        "Closed-loop files: sigma_ratio (the default) or log-sigma of the closure "
        "verdict; det and conditions of the derived robot when there is a platform.",
    ),
]
ScanWorkersOpt = Annotated[
    int,
    typer.Option(
        "--workers",
        help="Processes for large grid scans (default 0: all cores); results are the "
        "same with any number.",
        min=0,
    ),
]


def parsed_settings(settings: Sequence[str] | None) -> dict[str, float]:
    """``--set NAME=VALUE[,NAME=VALUE...]`` options as a mapping; malformed is bad input."""
    from gcasing.errors import GcasingError
    from gcasing.io import inputs

    out: dict[str, float] = {}
    for option in settings or []:
        for item in option.split(","):
            name, equals, value = (part.strip() for part in item.partition("="))
            if not equals or not name:
                raise GcasingError(f"--set {item.strip()!r}: expected NAME=VALUE, e.g. a=0.35")
            if name in out:
                raise GcasingError(f"--set: {name!r} given twice")
            try:
                out[name] = inputs.number(value, f"--set {name}")
            except ValueError as exc:
                raise GcasingError(str(exc)) from None
    return out


def no_set(settings: Sequence[str] | None, paths: Sequence[Path]) -> None:
    """--set is for robot description files (YAML), not closed-loop files."""
    if settings:
        from gcasing.errors import GcasingError

        raise GcasingError(
            f"--set: {paths[0]} is a closed-loop file (URDF + sidecar, MJCF, or a mechanism "
            "file naming one), which has no parameters; --set applies to parametric robot "
            "files (docs/parameters.md)"
        )


def no_modes(mode: Sequence[str] | None, all_modes: bool = False) -> None:
    """Refuse --mode and --all-modes for a closed-loop file (its legs have no named modes)."""
    if mode or all_modes:
        option = "--mode" if mode else "--all-modes"
        raise fail(
            f"{option} is for robot descriptions (.yaml), whose closed-form legs name their "
            "working modes; a closed-loop file's assembly follows its configuration"
        )


def loop_options(
    command: str, pose: Any = None, poses: Any = None, loops: Path | None = None, **more: Any
) -> None:
    """Refuse options a closed-loop file does not take (and --loops for a YAML file)."""
    from gcasing.io.poses import PoseInputError

    if pose or poses is not None:
        raise PoseInputError(
            f"{command}: a closed-loop file takes --actuators (actuated joint values), "
            "not --pose/--poses"
        )
    for option, value in more.items():
        if value:
            raise PoseInputError(f"{command}: {option} is not available for closed-loop files")


def loop_files_only(paths: list[Path]) -> None:
    from gcasing.engine.loopfile import is_loop_file
    from gcasing.io.poses import PoseInputError

    if not all(is_loop_file(p) for p in paths):
        raise PoseInputError(
            "closed-loop files (.urdf, .xml) and robot descriptions (.yaml) go to separate "
            "commands"
        )


def yaml_options(loop: LoopOptions) -> None:
    """Refuse the options of closed-loop files for a robot description (.yaml)."""
    from gcasing.io.poses import PoseInputError

    if loop.keyframe is not None:
        raise PoseInputError("--keyframe is for MJCF closed-loop files (.xml)")
    if loop.closure_tolerance is not None:
        raise PoseInputError("--closure-tolerance is for closed-loop files (.urdf, .xml)")

    if loop.loops is not None or loop.configuration is not None:
        raise PoseInputError("--loops and --configuration are for closed-loop files (.urdf, .xml)")
    if loop.base is not None or loop.platform is not None:
        raise PoseInputError("--base and --platform are for closed-loop files (.urdf, .xml)")
    if loop.actuated is not None:
        raise PoseInputError(
            f"--actuated {loop.actuated}: a robot description (.yaml) declares its actuated "
            "joints; --actuated is for closed-loop files (.urdf, .xml)"
        )
