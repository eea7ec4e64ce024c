"""The ``gcasing`` command line: check, scan, explain, gate, sweep.

Library modules are imported inside the commands that need them, so that
``gcasing --help`` answers without loading numpy, Pinocchio or the URDF stack.

Exit codes follow the ruff/mypy convention: 0 when every pose passes, 1 when a
pose is singular, within the margin, unreachable or invalid, 2 on bad input or
usage. Every :class:`~gcasing.errors.GcasingError` becomes one line on stderr
(``--debug`` shows the traceback).

(Over 600 lines: every command's options and rendering; business logic still here (the
sweeps, the scans' plumbing) moves to the library in issue #25.)
"""

from __future__ import annotations

import dataclasses
import enum
import math
import os
import sys
import tempfile
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from typer.core import TyperGroup

from gcasing.text import json_text, shown

# One BLAS thread a process unless the user says otherwise (read when numpy is first
# imported, which the commands do later): gcasing's linear algebra is on stacks of
# tiny matrices, where OpenBLAS's threads bring no speed-up, and with --workers they
# oversubscribe the cores (docs/performance.md, "BLAS threads").
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

if TYPE_CHECKING:
    from gcasing.io.rows import PlotData
    from gcasing.model.robot import Robot
    from gcasing.verdict.analysis import PoseResult

# click's usage error (typer 0.28 vendors click, older versions import it): found from
# typer's public BadParameter, so that every version is caught alike.
_USAGE_ERROR: type[Exception] = next(
    c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError"
)


class _UsageLine(typer.BadParameter):
    """A usage error shown as one line, ``gcasing: COMMAND: problem`` (exit code 2)."""

    def __init__(self, line: str) -> None:
        super().__init__(line)
        self.line = line

    def format_message(self) -> str:
        return self.line

    def show(self, file: Any = None) -> None:
        _say(self.line)


def _one_line(exc: Exception) -> Exception:
    """``exc`` (a click usage error) as a :class:`_UsageLine`; a request for help
    (``gcasing`` alone) is left to print the help."""
    if isinstance(exc, _UsageLine) or type(exc).__name__ == "NoArgsIsHelpError":
        return exc
    ctx = getattr(exc, "ctx", None)
    problem = exc.format_message()  # type: ignore[attr-defined]
    if ctx is not None and ctx.parent is not None:
        problem = f"{ctx.info_name}: {problem}"
    return _UsageLine(problem)


class _Group(TyperGroup):
    """The command group: every usage error (an unknown option, a value that does not
    convert, a missing argument) is one line on stderr instead of click's four."""

    def make_context(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().make_context(*args, **kwargs)
        except _USAGE_ERROR as exc:
            raise _one_line(exc) from None

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except _USAGE_ERROR as exc:
            raise _one_line(exc) from None


app = typer.Typer(
    name="gcasing",
    cls=_Group,
    context_settings={"help_option_names": ["-h", "--help"]},
    help=(
        "Find and explain the singularities of parallel manipulators, lower-mobility "
        "ones included, with the Grassmann-Cayley method of Kanaan, Wenger, Caro and "
        "Chablat. Exit codes: 0 all poses pass, 1 a pose fails, 2 bad input."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


_SCAN_ROWS = 20  # failing poses listed by a scan's table
_JSON_ROWS = 10**6  # rows of a grid scan's JSON output (the document is made in memory)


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


def _finite(value: float | None) -> float | None:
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
        callback=_finite,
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
        "--tolerance", help="Singular when σmin/σmax is at most this.", min=0, callback=_finite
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
        callback=_finite,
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


_LONGEST_MESSAGE = 500  # characters of an error line; a 100 kB value is cut in the middle


def _say(message: str) -> None:
    """``gcasing: message`` on stderr as one line, through the text sink
    (:func:`gcasing.text.shown`: a line break, a control or bidi character of a name
    or a value in it is escaped visibly), and a message that quotes a huge value cut in
    the middle (its start names the file and the element, its end the problem)."""
    line = shown(message.strip())
    if len(line) > _LONGEST_MESSAGE:
        half = (_LONGEST_MESSAGE - 5) // 2
        line = f"{line[:half]} […] {line[-half:]}"
    typer.echo(f"gcasing: {line}", err=True)


def _echo(line: str) -> None:
    """One line of text on stdout, through the text sink (:func:`gcasing.text.shown`):
    every line of the text output that may hold a name, a note or a path from a file."""
    typer.echo(shown(line))


def _fail(message: str) -> typer.Exit:
    _say(message)
    return typer.Exit(2)


def _run(debug: bool, body: Any, root: Path | None = None) -> None:
    """Run ``body``; a GcasingError becomes one stderr line and exit code 2, Ctrl-C one
    line and exit code 130, SIGTERM one line and exit code 143, and a reader closing
    standard output early exit code 141 (as a process stopped by SIGPIPE). However it
    ends, its temporary files are removed (:func:`gcasing.io.outputs.session`). Paths
    written in files may lead into ``root`` (``--root``: :func:`gcasing.io.inputs.rooted`)."""
    from gcasing.io import outputs

    with outputs.session():
        _run_body(debug, body, root)


def _run_body(debug: bool, body: Any, root: Path | None = None) -> None:
    from gcasing.errors import GcasingError
    from gcasing.io import inputs
    from gcasing.io.outputs import Terminated

    try:
        with inputs.rooted(root):
            code = body()
    except KeyboardInterrupt:
        if debug:
            raise
        _say("interrupted")
        raise typer.Exit(130) from None
    except Terminated:
        if debug:
            raise
        _say("terminated")
        raise typer.Exit(143) from None
    except BrokenPipeError:
        # Nothing more can reach the reader; what is still buffered would fail again
        # when Python flushes standard output at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        raise typer.Exit(141) from None
    except GcasingError as exc:
        if debug:
            raise
        raise _fail(str(exc)) from None
    except (OSError, ValueError) as exc:
        if debug:
            raise
        raise _fail(_problem(exc)) from None
    raise typer.Exit(code)


def _problem(exc: OSError | ValueError) -> str:
    """An unexpected OSError or ValueError in words (the file it concerns first)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror.lower()}"
    return str(exc) or "failed"


def _overrides(settings: Sequence[str] | None) -> dict[str, float]:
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


def _no_set(settings: Sequence[str] | None, paths: Sequence[Path]) -> None:
    """--set is for robot description files (YAML), not closed-loop files."""
    if settings:
        from gcasing.errors import GcasingError

        raise GcasingError(
            f"--set: {paths[0]} is a closed-loop file (URDF + sidecar, MJCF, or a mechanism "
            "file naming one), which has no parameters; --set applies to parametric robot "
            "files (docs/parameters.md)"
        )


def _no_modes(mode: Sequence[str] | None, all_modes: bool = False) -> None:
    """Refuse --mode and --all-modes for a closed-loop file (its legs have no named modes)."""
    if mode or all_modes:
        option = "--mode" if mode else "--all-modes"
        raise _fail(
            f"{option} is for robot descriptions (.yaml), whose closed-form legs name their "
            "working modes; a closed-loop file's assembly follows its configuration"
        )


def _load(path: Path, overrides: Mapping[str, float] | None = None) -> Robot:
    from gcasing.io.inputs import LOOP_SUFFIXES
    from gcasing.model.loader import load

    if path.suffix.lower() in LOOP_SUFFIXES:
        from gcasing.errors import DescriptionError

        raise DescriptionError(
            "a closed-loop file (URDF + sidecar or MJCF): check, scan and explain read it, "
            "not this command",
            file=str(path),
        )
    return load(path, overrides=overrides)


def _is_loop_file(path: Path) -> bool:
    """A closed-loop file (.urdf, .xml, .xacro) or a mechanism file naming one
    (:mod:`gcasing.model.mechanism`)."""
    from gcasing.io.inputs import LOOP_SUFFIXES
    from gcasing.model.mechanism import is_mechanism_file

    return path.suffix.lower() in LOOP_SUFFIXES or is_mechanism_file(path)


@dataclass(frozen=True)
class _LoopArgs:
    """What the command line and a mechanism file (:mod:`gcasing.model.mechanism`) say about
    one closed-loop file: an option given on the command line wins over the file."""

    file: Path
    loops: Path | None = None
    configuration: str | dict[str, float] | None = None
    base: str | None = None
    platform: str | None = None
    point: str | None = None
    actuated: str | None = None
    task: tuple[str, ...] | None = None
    margin: float = 0.0
    notes: str = ""
    mechanism: Path | None = None
    keyframe: str | None = None


def _loop_args(
    path: Path,
    loops: Path | None = None,
    configuration: str | None = None,
    base: str | None = None,
    platform: str | None = None,
    actuated: str | None = None,
    margin: float | None = None,
    keyframe: str | None = None,
) -> _LoopArgs:
    """The options for one closed-loop file, read with its mechanism file if it is one
    (a ``margin`` of None: not given on the command line)."""
    from gcasing.model.mechanism import is_mechanism_file, read_mechanism

    if not is_mechanism_file(path):
        given = 0.0 if margin is None else margin
        return _LoopArgs(
            path,
            loops,
            configuration,
            base,
            platform,
            None,
            actuated,
            None,
            given,
            keyframe=keyframe,
        )
    spec = read_mechanism(path)
    return _LoopArgs(
        file=spec.file,
        loops=loops or spec.loops,
        configuration=configuration if configuration is not None else spec.configuration,
        base=base or spec.base,
        platform=platform or spec.platform,
        point=spec.platform_point,
        actuated=actuated
        if actuated is not None
        else (",".join(spec.actuated) if spec.actuated is not None else None),
        task=spec.task,
        margin=margin if margin is not None else (spec.margin or 0.0),
        notes=spec.notes,
        mechanism=path,
        keyframe=keyframe if keyframe is not None else spec.keyframe,
    )


def _loop_session(
    args: _LoopArgs, tolerance: float, closure_tolerance: float | None = None
) -> Any:
    """A closed-loop file read (:mod:`gcasing.model.loops`) and mounted nearest its
    configuration (``--configuration``) to ``--closure-tolerance`` (default: the file's
    printed precision, :mod:`gcasing.model.precision`), with its generic ranks; with
    ``--base`` or ``--platform`` named, the sub-mechanism of that base and platform
    alone (:func:`gcasing.model.topology_task.sub_mechanism`, actuated by ``--actuated`` when
    given)."""
    from gcasing.io.poses import PoseInputError, _values
    from gcasing.model.loop_files import read_loop_model
    from gcasing.model.precision import closure_tolerance as tolerance_of
    from gcasing.model.topology import find_topology
    from gcasing.model.topology_task import sub_mechanism
    from gcasing.verdict.loopsing import LoopSession

    lm = read_loop_model(args.file, args.loops)
    for warning in lm.warnings:
        _say(f"warning: {warning}")
    base, platform, actuated = args.base, args.platform, args.actuated
    if base is None and platform is None and actuated is not None:
        # The whole mechanism, actuated by --actuated: only for a file that declares none.
        if lm.actuator_names:
            raise PoseInputError(
                "--actuated names a sub-mechanism's actuators, or those of a file that "
                f"declares none ({args.file.name} declares "
                f"{', '.join(lm.actuator_names)}): give --base"
            )
        from gcasing.model.loop_actuation import sub_model

        lm = sub_model(
            lm, lm.joints, lm.loops, [x.strip() for x in actuated.split(",") if x.strip()]
        )
    q0 = None if args.keyframe is None else lm.keyframe(args.keyframe)
    origin = "the file's configuration" if q0 is None else f"keyframe {args.keyframe!r}"
    configuration = args.configuration
    if configuration is not None:
        names = lm.configuration_names()
        if isinstance(configuration, str):
            values = _values(configuration, names, "--configuration")
        else:
            from gcasing.errors import DescriptionError, did_you_mean

            for name in configuration:
                if name not in names:
                    raise DescriptionError(
                        f"no joint coordinate {name!r} in {args.file.name}"
                        + did_you_mean(name, names),
                        file=str(args.mechanism),
                        element=f"configuration.{name}",
                    )
            values = configuration
        q0 = lm.configuration(values, q0)
    closure = tolerance_of(lm, closure_tolerance)
    session = LoopSession.open(lm, q0, tol=tolerance, origin=origin, closure=closure)
    if base is None and platform is None:
        return session
    topo = find_topology(lm, base, platform)
    chosen = None if actuated is None else [x.strip() for x in actuated.split(",") if x.strip()]
    if chosen is not None and not chosen:
        raise PoseInputError(f"--actuated {actuated!r}: names no joint")
    return LoopSession.open(
        sub_mechanism(lm, topo, chosen),
        session.start.q,
        tol=tolerance,
        origin=origin,
        closure=closure,
    )


def _loop_options(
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


def _loop_files_only(paths: list[Path]) -> None:
    from gcasing.io.poses import PoseInputError

    if not all(_is_loop_file(p) for p in paths):
        raise PoseInputError(
            "closed-loop files (.urdf, .xml) and robot descriptions (.yaml) go to separate "
            "commands"
        )


def _yaml_options(
    loops: Path | None,
    configuration: str | None,
    base: str | None,
    platform: str | None,
    actuated: str | None = None,
    keyframe: str | None = None,
    closure_tolerance: float | None = None,
) -> None:
    """Refuse the options of closed-loop files for a robot description (.yaml)."""
    from gcasing.io.poses import PoseInputError

    if keyframe is not None:
        raise PoseInputError("--keyframe is for MJCF closed-loop files (.xml)")
    if closure_tolerance is not None:
        raise PoseInputError("--closure-tolerance is for closed-loop files (.urdf, .xml)")

    if loops is not None or configuration is not None:
        raise PoseInputError("--loops and --configuration are for closed-loop files (.urdf, .xml)")
    if base is not None or platform is not None:
        raise PoseInputError("--base and --platform are for closed-loop files (.urdf, .xml)")
    if actuated is not None:
        raise PoseInputError(
            f"--actuated {actuated}: a robot description (.yaml) declares its actuated "
            "joints; --actuated is for closed-loop files (.urdf, .xml)"
        )


def _loop_topology(session: Any, args: _LoopArgs) -> tuple[Any, str]:
    """The base/platform/legs of a closed-loop file, or None and the note saying why
    (:func:`gcasing.verdict.loopgroups.topology_or_note`; an error when a base, platform,
    reference point or task was asked for)."""
    from gcasing.verdict.loopgroups import topology_or_note

    asked = (args.base, args.platform, args.point, args.task)
    return topology_or_note(
        session.model,
        args.base,
        args.platform,
        args.point,
        strict=any(x is not None for x in asked),
    )


def _group_lines(result: Any, detailed: bool) -> list[str]:
    """The text of one loop group analysed alone
    (:class:`gcasing.verdict.loopgroups.GroupResult`)."""
    from gcasing.verdict.loopsing import pose_lines

    g, lm, gen = result.group, result.session.model, result.session.generic
    out = [
        f"sub-mechanism {result.index} of {result.count} (loops "
        f"{', '.join(x.name for x in g.loops)}; base {g.base}; actuators "
        f"{', '.join(lm.actuated) or 'none'}): generic mobility {gen.mobility}, actuated "
        f"rank {gen.actuated_rank}, serial {gen.serial}"
    ]
    if result.first is not None:
        out += ["  " + x for x in _topology_lines(result.topo, result.first)]
    for k, pose in enumerate(result.poses):
        text = pose_lines(pose, detailed=detailed)
        if result.gca:
            text.insert(1, _gca_line(result.gca[k].result, result.gca[k].task_determined))
        out += ["  " + x for x in text]
    if result.note:
        out.append(f"  note: {result.note}")
    return out


def _group_document(result: Any) -> dict[str, Any]:
    """One loop group analysed alone as a JSON document's ``sub_mechanisms`` item."""
    from gcasing.verdict.loopsing import pose_row

    gen, g = result.session.generic, result.group
    rows = [pose_row(p) for p in result.poses]
    out: dict[str, Any] = {
        "loops": [x.name for x in g.loops],
        "base": g.base,
        "joints": list(g.joints),
        "actuated": list(result.session.model.actuated),
        "generic": {
            "mobility": gen.mobility,
            "actuated_rank": gen.actuated_rank,
            "serial": gen.serial,
            "samples": gen.samples,
        },
        "poses": rows,
        "note": result.note or "closure-Jacobian verdict and Grassmann-Cayley result",
    }
    _attach_gca(out, result)
    return out


def _attach_gca(document: dict[str, Any], result: Any) -> None:
    """The derived robot's part of a closed-loop document: its ``topology`` and each
    pose row's ``gca`` record (a :class:`gcasing.verdict.loopgroups.LoopCheck` or
    ``GroupResult``; nothing without a derived robot)."""
    if result.first is None:
        return
    document["topology"] = _topology_document(result.topo, result.first)
    for row, walked in zip(document["poses"], result.gca, strict=True):
        row["gca"] = _gca_record(walked)


def _topology_lines(topo: Any, first: Any) -> list[str]:
    d = first.derived
    how = "found: every loop closes onto it" if topo.automatic else "named"
    if topo.point is not None:
        how += f"; reference point {topo.point}"
    lines = [
        f"Grassmann-Cayley analysis: base {topo.base}, platform {topo.platform} ({how}"
        + (f"; {', '.join(topo.alternatives)} would do too" if topo.alternatives else "")
        + f"); {len(d.robot.legs)} legs:"
    ]
    lines += [f"  leg {text}" for text in d.legs]
    lines += [f"  left out: {text}" for text in d.left_out]
    lines += [f"  loop {text} not counted" for text in topo.ignored]
    choice = d.task
    others = [c for c in choice.moving if c not in choice.task]
    aligned = (
        "the other coordinates stay still"
        if choice.aligned
        else f"also moving: {', '.join(others)} (the motion is not along base axes alone)"
    )
    lines.append(
        f"  task [{', '.join(choice.task)}] ({choice.degrees} degree(s) of freedom with "
        f"the actuators free; {aligned})"
    )
    return lines


def _gca_line(result: Any, determined: bool = True) -> str:
    if result.status != "assembled":
        return f"  GCA: {result.status}: {result.message}"
    if not determined:
        task = ", ".join(result.task)
        determined_text = f"; task [{task}] does not determine the platform's motion here"
    else:
        determined_text = ""
    verdict = "SINGULAR " + result.kind if result.kind != "none" else "regular"
    conditions = ", ".join(f"{k} {v[1]:.3g}" for k, v in result.conditions().items())
    det = "-" if result.det is None else f"{result.det:.6g}"
    return (
        f"  GCA: {verdict}; class {result.klass}; det {det}; sigma ratio "
        f"{result.sigma_ratio:.3g}"
        + (f"; conditions {conditions}" if conditions else "")
        + determined_text
    )


def _gca_record(pose: Any) -> dict[str, Any]:
    """A walked pose's GCA result as a JSON row's ``gca``: the result, and whether the
    task still determines the platform's motion there."""
    return {**pose.result.to_dict(), "task_determined": pose.task_determined}


def _loop_check(
    paths: list[Path],
    actuators: list[str] | None,
    loops: Path | None,
    configuration: str | None,
    fmt: Format,
    margin: float | None,
    tolerance: float,
    detailed: bool = True,
    base: str | None = None,
    platform: str | None = None,
    actuated: str | None = None,
    keyframe: str | None = None,
    closure_tolerance: float | None = None,
) -> int:
    """``check`` of closed-loop files: the mounted configuration, or each
    ``--actuators`` value mounted nearest the previous one; the closure-Jacobian
    verdict, and the Grassmann-Cayley result of the derived robot when the file has a
    platform (:mod:`gcasing.model.topology`)."""
    from gcasing.io.poses import _values
    from gcasing.verdict.loopgroups import check_session
    from gcasing.verdict.loopsing import GCA_NOTE, session_lines

    if fmt is Format.github:
        return _loop_scan(
            paths,
            ranges=None,
            actuator_texts=actuators or [],
            loops=loops,
            configuration=configuration,
            fmt=fmt,
            margin=margin,
            tolerance=tolerance,
            progress=False,
            base=base,
            platform=platform,
            actuated=actuated,
            keyframe=keyframe,
            closure_tolerance=closure_tolerance,
        )
    documents, passed = [], True
    for path in paths:
        args = _loop_args(
            path, loops, configuration, base, platform, actuated, margin, keyframe=keyframe
        )
        session = _loop_session(args, tolerance, closure_tolerance)
        names = list(session.model.coordinates())
        requests = [_values(text, names, "--actuators") for text in actuators or []] or [{}]
        result = check_session(
            session,
            requests,
            tol=tolerance,
            base=args.base,
            platform=args.platform,
            point=args.point,
            task=args.task,
        )
        passed = passed and result.passes(args.margin)
        if fmt is Format.json:
            documents.append(_check_document(args, result))
            continue
        lines = session_lines(session, list(result.poses), detailed=detailed)
        lines = [x for x in lines if x != f"note: {GCA_NOTE}"]
        if result.first is not None:
            out = _topology_lines(result.topo, result.first)
            pose_lines = [i for i, x in enumerate(lines) if x.startswith("[")]
            for k, i in reversed(list(enumerate(pose_lines))):
                gca = result.gca[k]
                lines.insert(i + 1, _gca_line(gca.result, gca.task_determined))
            lines = lines[:3] + out + lines[3:]
        else:
            lines.append(f"note: {result.note}")
        for group in result.groups:
            lines += _group_lines(group, detailed)
        lines[1:1] = _mechanism_lines(args)
        for line in lines:
            _echo(line)
    if fmt is Format.json:
        from gcasing.io import report

        payload = documents[0] if len(documents) == 1 else documents
        sys.stdout.write(json_text(report.json_safe(payload), indent=2) + "\n")
    return 0 if passed else 1


def _check_document(args: _LoopArgs, result: Any) -> dict[str, Any]:
    """``check --format json`` of one closed-loop file
    (:class:`gcasing.verdict.loopgroups.LoopCheck`)."""
    from gcasing.verdict.loopsing import session_document

    document = session_document(result.session, list(result.poses))
    document["note"] = result.note or "closure-Jacobian verdict and Grassmann-Cayley result"
    document.update(_mechanism_document(args))
    _attach_gca(document, result)
    if result.groups:
        document["sub_mechanisms"] = [_group_document(g) for g in result.groups]
    return document


def _mechanism_document(args: _LoopArgs) -> dict[str, Any]:
    """A mechanism file's keys in a JSON document (none for a bare closed-loop file)."""
    if args.mechanism is None:
        return {}
    return {"mechanism": str(args.mechanism), "notes": args.notes, "margin": args.margin}


def _mechanism_lines(args: _LoopArgs) -> list[str]:
    if args.mechanism is None:
        return []
    notes = f": {args.notes}" if args.notes else ""
    return [f"mechanism file {args.mechanism}{notes}"]


def _topology_document(topo: Any, first: Any) -> dict[str, Any]:
    d = first.derived
    return {
        "base": topo.base,
        "platform": topo.platform,
        "automatic": topo.automatic,
        "alternatives": list(topo.alternatives),
        "legs": list(d.legs),
        "left_out": list(d.left_out),
        "ignored_loops": list(topo.ignored),
        "task": list(d.task.task),
        "moving": list(d.task.moving),
        "degrees_of_freedom": d.task.degrees,
        "length_scale_m": d.robot.length_scale,
    }


def _loop_scan(
    paths: list[Path],
    *,
    ranges: list[str] | None,
    pose_list: list[dict[str, float]] | None = None,
    poses_file: Path | None = None,
    actuator_texts: list[str] | None = None,
    where: str = "pose",
    loops: Path | None = None,
    configuration: str | None = None,
    fmt: Format = Format.table,
    margin: float | None = None,
    measure: str = "sigma_ratio",
    tolerance: float = 1e-9,
    out: Path | None = None,
    progress: bool | None = None,
    extra: dict[str, Any] | None = None,
    base: str | None = None,
    platform: str | None = None,
    actuated: str | None = None,
    plot: Path | None = None,
    plot_measure: str | None = None,
    keyframe: str | None = None,
    closure_tolerance: float | None = None,
    workspace: Any = None,
) -> int:
    """A scan of closed-loop files over a grid of actuator values (``ranges``) or a list
    of them (``pose_list``), each pose mounted nearest a neighbour solved before it
    (:func:`gcasing.verdict.loopsing.grid_poses`), streamed: the rows go to temporary files as
    they come (standard output's in the temporary folder, ``--out``'s beside it), which
    are copied or renamed once every pose is done — nothing partially written, and
    memory does not grow with the grid. With a platform (:mod:`gcasing.model.topology`), the
    derived robot's Grassmann-Cayley result at each closed pose too (in each row,
    ``gca``, and in the table's summary). With ``plot``, the singularity map of a 2-D
    grid (:func:`gcasing.io.report.plot_map`, the drawing of robot files) over the
    actuators, from :func:`gcasing.verdict.loopsing.map_row` of each pose, drawn once the rows
    are written."""
    import csv
    from typing import cast

    from rich.markup import escape
    from rich.progress import Progress

    from gcasing.errors import OutputError
    from gcasing.io import outputs, report
    from gcasing.io.poses import PoseInputError, _values, grid_from_ranges
    from gcasing.verdict import loopsing
    from gcasing.verdict.loopgroups import gca_passes, gca_walker

    if measure not in loopsing.LOOP_MEASURES:
        raise PoseInputError(
            f"--measure {measure}: a closed-loop file has sigma_ratio only (the smaller "
            "relative singular value of the closure verdict; det and condition need the "
            "Grassmann-Cayley class)"
        )
    inputs = [*paths, poses_file, loops]
    parquet = out is not None and _check_out(out, inputs=inputs) == ".parquet"
    if parquet:
        assert out is not None
        _check_parquet(out, paths[:1])  # pyarrow; several files go in one table
    if plot is not None:
        _check_plot_file(plot, inputs)
    maps: list[tuple[str, Any, Any, dict[str, str]]] = []  # (name, grid, data, units)
    sinks: list[tuple[str, Any]] = []  # (kind, open file)
    sections: list[tuple[str, Any]] = []  # (file, ParquetRows) of --out FILE.parquet
    stdout_file = None
    if fmt in (Format.json, Format.csv, Format.github):
        stdout_file = tempfile.TemporaryFile("w+", encoding="utf-8", newline="")  # noqa: SIM115 (closed below)
        sinks.append((fmt.value, stdout_file))
    partial = None
    if out is not None and not parquet:  # Parquet rows go to their sections
        try:
            fd, partial = outputs.temporary(out.parent)
        except OSError as exc:
            raise OutputError(f"--out {out}: cannot write it ({_why(exc)})") from None
        handle = os.fdopen(fd, "w", encoding="utf-8")
        sinks.append((out.suffix.lower().lstrip("."), handle))
    passed = True
    asked_margin = margin
    try:
        for k, path in enumerate(paths):
            args = _loop_args(
                path,
                loops,
                configuration,
                base,
                platform,
                actuated,
                asked_margin,
                keyframe=keyframe,
            )
            margin = args.margin
            session = _loop_session(args, tolerance, closure_tolerance)
            outputs.check_claims()  # a sidecar found beside the file is an input too
            space = session.actuator_space()
            if workspace is not None:  # a design's grid: its errors in the file's words
                workspace.check_coordinates(space)
            grid = grid_from_ranges(ranges, cast("Robot", space)) if ranges else None
            if plot is not None:
                _check_plot_grid(grid, ranges or [])
            if actuator_texts is not None:
                pose_list = [_values(t, space.task, "--actuators") for t in actuator_texts] or [{}]
            for i, request in enumerate(pose_list or []):
                unknown = [name for name in request if name not in space.task]
                if unknown:
                    raise PoseInputError(
                        f"{where}.{i}: {unknown[0]!r} is not an actuator of "
                        f"{path.name} (actuators: {', '.join(space.task) or 'none'})"
                    )
            requests: Any = pose_list or []
            if poses_file is not None:
                from gcasing.io.poses import read_poses

                # Streamed; its columns must be actuators; a bad row is an invalid pose.
                requests = read_poses(poses_file, cast("Robot", space))
            poses: Any = (
                (p for _, p in loopsing.grid_poses(session, grid))
                if grid is not None
                else loopsing.list_poses(session, requests)
            )
            # A grid's GCA verdicts are oriented after the grid neighbour its mounting
            # started from (the pose before in grid order is across the grid at a line's
            # start: the det's sign would flip there).
            oriented = loopsing.GridAnchors(grid.shape) if grid is not None else None
            topo, note = _loop_topology(session, args)
            walker, note = gca_walker(session, topo, tol=tolerance, task=args.task, note=note)
            if plot is not None:
                _check_loop_plot_measure(session, walker, plot_measure or "sigma_ratio")
            map_rows: list[Any] = []  # of the block being gathered
            map_parts: list[Any] = []
            gca_kinds: dict[str, int] = {}
            gca_least: tuple[float, dict[str, float]] | None = None
            undetermined = 0  # poses where the task does not determine the platform's motion
            tally = loopsing.LoopTally(margin, _SCAN_ROWS)
            file = report.annotation_path(session.model.path)
            writers = {}
            for kind, f in sinks:
                if kind == "json":
                    head = loopsing.document_head(session)
                    head.update(margin=margin, measure=measure, **(extra or {}))
                    head.update(_mechanism_document(args))
                    if walker is not None:
                        head["note"] = (
                            "closure-Jacobian verdict, and in each closed row's gca the "
                            f"Grassmann-Cayley result of the robot derived with base "
                            f"{topo.base} and platform {topo.platform}"
                        )
                    elif note:
                        head["note"] = note
                    text = json_text(report.json_safe(head), indent=2)
                    f.write(("[\n" if k == 0 else ",\n") if len(paths) > 1 else "")
                    f.write(text[: -len("\n}")] + ',\n  "poses": [')
                elif kind == "csv":
                    writers[id(f)] = csv.writer(f, lineterminator="\n")
                    writers[id(f)].writerow(loopsing.csv_header(session))
            if parquet:
                sections.append((shown(session.model.path), _loop_parquet_rows(session, out)))
            show = sys.stderr.isatty() if progress is None else progress
            with Progress(disable=not show, transient=True, console=_stderr_console()) as bar:
                task = bar.add_task(
                    f"scanning {escape(shown(session.model.name))}",
                    total=grid.size if grid else None,
                )
                for n, pose in enumerate(poses):
                    ok = tally.add(pose)
                    record = loopsing.pose_row(pose)
                    gca = None
                    if walker is not None and pose.status == "closed":
                        before = oriented.before(n) if oriented is not None else None
                        walked = walker.step(pose.mounting.q, before)
                        gca = walked.result
                        undetermined += not walked.task_determined
                    if oriented is not None:
                        ok_gca = gca is not None and gca.status == "assembled"
                        oriented.after(
                            n,
                            gca if ok_gca else oriented.before(n),
                            ok_gca,
                            pose.verdict.sigma_parallel if ok_gca else 0.0,
                        )
                    if gca is not None:
                        record["gca"] = _gca_record(walked)
                        gca_kinds[gca.kind] = gca_kinds.get(gca.kind, 0) + 1
                        if gca.sigma_ratio is not None and (
                            gca_least is None or gca.sigma_ratio < gca_least[0]
                        ):
                            gca_least = (gca.sigma_ratio, record["actuators"])
                        passed = passed and gca_passes(gca, margin)
                    for kind, f in sinks:
                        if kind == "json":
                            row = json_text(report.json_safe(record), indent=2)
                            f.write(("\n" if n == 0 else ",\n") + textwrap.indent(row, "    "))
                        elif kind == "csv":
                            writers[id(f)].writerow(loopsing.csv_fields(session, pose))
                        elif not ok:  # github
                            f.write(loopsing.github_line(session, pose, margin, file) + "\n")
                    if parquet:
                        sections[-1][1].add_row(loopsing.typed_fields(session, pose))
                    if plot is not None:
                        map_rows.append(loopsing.map_row(pose, gca))
                        if len(map_rows) == _MAP_BLOCK:
                            map_parts.append(_map_part(map_rows, space, plot_measure))
                            map_rows = []
                    bar.advance(task)
            if plot is not None:
                from gcasing.io.rows import PlotData

                map_parts.append(_map_part(map_rows, space, plot_measure))
                data = PlotData.concatenate(map_parts, plot_measure or "sigma_ratio")
                maps.append((session.model.name, grid, data, space.units))
            passed = passed and tally.failing == 0
            summary = tally.summary()
            for kind, f in sinks:
                if kind == "json":
                    f.write("\n  ]" if tally.poses else "]")
                    f.write(',\n  "summary": ' + json_text(report.json_safe(summary)) + "\n}")
                    f.write(("\n]\n" if k == len(paths) - 1 else "") if len(paths) > 1 else "\n")
                elif kind == "github":
                    f.write(
                        f"::notice file={report._escape(file)},"
                        f"title={report._escape(session.model.name)}::"
                        f"{summary['poses']} poses, {summary['singular']} singular, "
                        f"{summary['unreachable']} unreachable, {tally.failing} failing\n"
                    )
            if fmt is Format.table:
                _echo(tally.line(session.model.name))
                for text in _mechanism_lines(args):
                    _echo(text)
                if walker is not None and walker.first is not None:
                    for text in _topology_lines(topo, walker.first):
                        _echo(text)
                    least = ""
                    if gca_least is not None:
                        at = ", ".join(f"{k}={v:.6g}" for k, v in gca_least[1].items())
                        least = f"; smallest sigma ratio {gca_least[0]:.3g} at {at}"
                    kinds = ", ".join(f"{k} {n}" for k, n in gca_kinds.items())
                    if undetermined:
                        least += (
                            f"; at {undetermined} poses the task does not determine the "
                            "platform's motion"
                        )
                    _echo(f"  GCA: {kinds}{least}")
                elif note:
                    _echo(f"note: {note}")
                if tally.failing > _SCAN_ROWS:
                    _echo(
                        f"{tally.failing} poses fail; the first {_SCAN_ROWS} are listed "
                        "(--out FILE writes every row)"
                    )
                for pose in tally.failing_poses:
                    for line in loopsing.pose_lines(pose, detailed=False):
                        _echo(line)
                    if pose.verdict is not None and not pose.verdict.singular:
                        _echo(
                            f"  below the margin {margin:g}: sigma_ratio "
                            f"{pose.verdict.measure:.4g}"
                        )
        for _, f in sinks:
            f.flush()
        if out is not None:
            try:
                if parquet:
                    from gcasing.io.parquet import write_sections

                    partial = write_sections(sections, out.parent, "file")
                else:
                    sinks[-1][1].close()
            except OSError as exc:
                raise OutputError(f"--out {out}: cannot write it ({_why(exc)})") from None
            assert partial is not None
            outputs.commit("--out", partial, out)
        if stdout_file is not None:
            stdout_file.seek(0)
            for chunk in iter(lambda: stdout_file.read(1 << 20), ""):
                sys.stdout.write(chunk)
    finally:
        for _, f in sinks:
            f.close()
        for _, rows in sections:
            rows.discard()
        if partial is not None:
            outputs.discard(partial)
    for (name, grid, data, units), path in zip(maps, paths, strict=True) if maps else ():
        assert plot is not None
        target = plot if len(paths) == 1 else plot.with_stem(f"{plot.stem}-{path.stem}")
        _write_plot(target, report.plot_map, name, grid, data, units)
    return 0 if passed else 1


def _write_plot(target: Path, draw: Any, *args: Any, **kwargs: Any) -> None:
    """``--plot``'s map drawn by ``draw`` (:func:`gcasing.io.report.plot_map` or
    :func:`~gcasing.io.report.plot_design_map`) to ``target``, whole or not at all
    (:func:`gcasing.io.outputs.write`)."""
    from gcasing.io import outputs

    kind = target.suffix.lower().lstrip(".")
    outputs.write(
        "--plot", target, lambda f: draw(f, *args, format=kind, **kwargs), suffix=".part"
    )


_MAP_BLOCK = 4096  # poses of a closed-loop scan turned into map data at a time


def _loop_parquet_rows(session: Any, out: Path | None) -> Any:
    """The Parquet rows of one closed-loop file's scan (:class:`gcasing.io.parquet.ParquetRows`
    with the CSV's columns, typed: :func:`gcasing.verdict.loopsing.column_types`), in a
    temporary file beside ``out``."""
    from gcasing.errors import OutputError
    from gcasing.io.parquet import ParquetRows
    from gcasing.verdict import loopsing

    assert out is not None
    try:
        return ParquetRows(loopsing.column_types(session), out.parent)
    except OSError as exc:
        raise OutputError(
            f"--out {out}: cannot make a temporary file for the Parquet rows in "
            f"{out.parent} ({_why(exc)})"
        ) from None


def _map_part(rows: list[Any], space: Any, plot_measure: str | None) -> Any:
    """The map data (:class:`gcasing.io.rows.PlotData`) of :func:`gcasing.verdict.loopsing.map_row`
    rows."""
    from gcasing.io.rows import RowBlock

    return RowBlock.from_rows(rows, space.task).plot_data(plot_measure or "sigma_ratio")


def _check_loop_plot_measure(session: Any, walker: Any, measure: str) -> None:
    """Refuse, before the scan, a ``--plot-measure`` a closed-loop file's map cannot
    show: ``sigma_ratio`` and ``log-sigma`` are the closure verdict's measure; ``det``,
    ``condition`` and a condition's name need the Grassmann-Cayley result of a derived
    robot (a platform)."""
    from gcasing.io.poses import PoseInputError

    own = ["sigma_ratio", "log-sigma"]
    if measure in own:
        return
    names: list[str] = []
    if walker is not None and walker.first is not None:
        names = ["det", "condition", *walker.first.pose.result.conditions()]
        if measure in names:
            return
    why = "" if names else " (det and conditions need a platform: --platform LINK)"
    raise PoseInputError(
        f"--plot-measure {measure}: not a measure of {session.model.name}'s map "
        f"(expected one of: {', '.join([*own, *names])}){why}"
    )


class _Outcome:
    """One robot's results as the outputs need them, gathered a block at a time: the
    tally (summary, exit code, failing rows), every row when an output lists them all,
    the CSV sections being written, and the values of a map."""

    def __init__(
        self,
        robot: Robot,
        measure: str,
        margin: float,
        *,
        keep_rows: bool,
        keep_failing: int | None,
        plot_measure: str | None = None,
    ) -> None:
        from gcasing.io.rows import Tally

        self.robot = robot
        self.tally = Tally(measure, margin, keep=keep_failing)
        self.rows: list[Any] | None = [] if keep_rows else None
        self.csv: list[Any] = []  # CsvSection objects, set by _scan
        self.parquet: Any = None  # the ParquetSection of --out FILE.parquet, set by _scan
        self.plot_measure = plot_measure
        self.plot_parts: list[PlotData] = []  # of each block, when a map is drawn

    @classmethod
    def of(cls, robot: Robot, results: list[Any], measure: str, margin: float) -> _Outcome:
        """The outcome of a list of results (``check``), every row kept."""
        from gcasing.io.rows import RowBlock

        outcome = cls(robot, measure, margin, keep_rows=True, keep_failing=None)
        outcome.add(RowBlock.from_rows(results, robot.task))
        return outcome

    def add(self, block: Any) -> None:
        self.tally.add(block)
        if self.rows is not None:
            self.rows.extend(block.rows())
        for section in self.csv:
            section.add(block)
        if self.parquet is not None:
            self.parquet.add(block)
        if self.plot_measure is not None:
            self.plot_parts.append(block.plot_data(self.plot_measure))

    def plot_data(self) -> PlotData:
        """The PlotData of every row so far, in grid order (a map must be asked for)."""
        from gcasing.io.poses import PoseInputError
        from gcasing.io.rows import PLOT_MEASURES, PlotData

        assert self.plot_measure is not None
        data = PlotData.concatenate(self.plot_parts, self.plot_measure)
        if self.plot_measure not in (*PLOT_MEASURES, *data.conditions):
            have = ", ".join([*PLOT_MEASURES, *data.conditions])
            raise PoseInputError(
                f"--plot-measure {self.plot_measure}: not a measure nor a condition of "
                f"{self.robot.name}'s rows (expected one of: {have})"
            )
        return data

    def discard(self) -> None:
        """Remove the temporary files of unwritten CSV and Parquet sections."""
        for section in self.csv:
            section.discard()
        if self.parquet is not None:
            self.parquet.discard()


def _emit(
    fmt: Format,
    outcomes: list[_Outcome],
    *,
    tolerance: float,
    measure: str,
    margin: float,
    detailed: bool,
    extra: dict[str, Any] | None = None,
    stdout_csv: int | None = None,
) -> None:
    """Print the results in ``fmt``; ``stdout_csv`` is the index of the CSV section of
    each outcome that holds its rows for standard output."""
    from gcasing.io import report

    if fmt is Format.json:
        documents = [
            report.document(
                o.robot,
                o.rows or [],
                tolerance=tolerance,
                extra={
                    "margin": margin,
                    "measure": measure,
                    "summary": o.tally.summary(),
                    **(extra or {}),
                },
            )
            for o in outcomes
        ]
        payload: Any = documents[0] if len(documents) == 1 else documents
        sys.stdout.write(json_text(report.json_safe(payload), indent=2) + "\n")
    elif fmt is Format.github:
        for o in outcomes:
            lines = report.github_lines(
                o.robot,
                o.tally.failing_rows,
                o.tally.summary(),
                measure=measure,
                margin=margin,
                n_failing=o.tally.failing,
            )
            for line in lines:
                sys.stdout.write(line + "\n")
    elif fmt is Format.csv:
        for o in outcomes:
            if stdout_csv is not None:
                o.csv[stdout_csv].write_to(sys.stdout)
            else:
                sys.stdout.write(report.csv_text(o.robot, o.rows or []))
    else:
        console = _stdout_console()
        for o in outcomes:
            listed = o.rows or []
            if not detailed:
                # A scan: the table lists the poses that fail (the summary counts all).
                listed = o.tally.failing_rows[:_SCAN_ROWS]
                if o.tally.failing > _SCAN_ROWS:
                    console.print(
                        f"{o.tally.failing} poses fail; the first {_SCAN_ROWS} are listed "
                        "(--out FILE writes every row)",
                        highlight=False,
                        markup=False,
                    )
            if listed:
                report.print_results(
                    console, o.robot, listed, measure=measure, margin=margin, detailed=detailed
                )
            named = f"{o.robot.name}: " if len(outcomes) > 1 else ""  # several robots or modes
            console.print(
                shown(named + _summary_line(o.tally.summary())), highlight=False, markup=False
            )


def _summary_line(s: dict[str, Any]) -> str:
    kinds = ", ".join(f"{k} {n}" for k, n in s["by_kind"].items())
    line = f"{s['poses']} poses: {kinds}"
    smallest = s["smallest_margin"]
    if smallest is not None:
        task = ", ".join(f"{k}={v:.6g}" for k, v in smallest["task"].items())
        line += f"; smallest {s['measure']} {smallest['value']:.4g} at {task}"
    if s.get("crossings"):
        line += f"; det changes sign between {s['crossings']} pairs of neighbouring poses"
    if s.get("assembly_changes"):
        line += f"; the assembly mode changes between {s['assembly_changes']} pairs"
    if s.get("mode_changes"):
        line += f"; {s['mode_changes']} poses in another working mode than asked"
    return line


def _exit_code(outcomes: list[_Outcome]) -> int:
    return 0 if all(o.tally.passed for o in outcomes) else 1


def _requests(
    robot: Robot, poses: list[str] | None, poses_file: Path | None, actuators: list[str] | None
) -> list[tuple[str, Any]]:
    """("task" | "actuators" | "error", value) items in the order given. A malformed
    ``--pose`` or ``--actuators`` is bad input (PoseInputError, exit code 2); a bad row
    of a pose file is an "error" item, reported on its row."""
    from gcasing.io.poses import PoseInputError, parse_actuators, parse_pose, read_poses

    items: list[tuple[str, Any]] = [
        ("task", parse_pose(t, robot, what="--pose")) for t in poses or []
    ]
    if poses_file is not None:
        for pose in read_poses(poses_file, robot):
            items.append(("error", pose) if isinstance(pose, PoseInputError) else ("task", pose))
    for text in actuators or []:
        items.append(("actuators", parse_actuators(text, robot, what="--actuators")))
    if not items:
        items.append(("task", robot.home_task()))
    return items


def _with_modes(robot: Robot, mode: Sequence[str] | None) -> Robot:
    """``robot`` with ``--mode LEG=MODE`` applied (bad input: exit 2)."""
    from gcasing.kinematics.modes import parse_modes, with_modes

    return with_modes(robot, parse_modes(mode))


def _mode_variants(robot: Robot) -> list[Robot]:
    """``robot`` in every combination of its legs' working modes (its own first), each
    named with its modes (``scan --all-modes``: one outcome, one summary each)."""
    from gcasing.kinematics.modes import every_mode, with_modes

    return [
        dataclasses.replace(
            with_modes(robot, modes), name=f"{robot.name} [{' '.join(modes.values())}]"
        )
        for modes in every_mode(robot)
    ]


def _evaluate_requests(
    robot: Robot, items: list[tuple[str, Any]], tolerance: float, all_modes: bool = False
) -> list[PoseResult]:
    """The results of the requests in order; with ``all_modes``, each request's in every
    combination of the legs' working modes (the robot's own first)."""
    from gcasing.kinematics.modes import every_mode, with_modes
    from gcasing.verdict.analysis import Analyzer

    if not all_modes:
        return _evaluate_in_mode(Analyzer(robot, tol=tolerance), items)
    first = Analyzer(robot, tol=tolerance)
    per_mode = [
        _evaluate_in_mode(
            Analyzer(with_modes(robot, modes), tol=tolerance, structure=first.structure), items
        )
        for modes in every_mode(robot)
    ]
    return [results[i] for i in range(len(items)) for results in per_mode]


def _evaluate_in_mode(analyzer: Any, items: list[tuple[str, Any]]) -> list[PoseResult]:
    from gcasing.verdict.analysis import PoseResult

    results: list[PoseResult] = []
    previous = None
    for kind, value in items:
        if kind == "error":
            results.append(
                PoseResult({}, "invalid", message=str(value), modes=analyzer.modes_of())
            )
            continue
        result = (
            analyzer.at_task(value, previous)
            if kind == "task"
            else analyzer.at_actuators(value, previous)
        )
        results.append(result)
        if result.status == "assembled":
            previous = result
    return results


@app.command()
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
        if fmt is Format.csv:
            raise _fail("--format csv is for scans; use table, json or github")
        if any(_is_loop_file(p) for p in robots):
            _loop_files_only(robots)
            _no_set(settings, robots)
            _no_modes(mode, all_modes)
            _loop_options("check", pose, poses)
            return _loop_check(
                robots,
                actuators,
                loops,
                configuration,
                fmt,
                margin,
                tolerance,
                base=base,
                platform=platform,
                actuated=actuated,
                keyframe=keyframe,
                closure_tolerance=closure_tolerance,
            )
        _yaml_options(loops, configuration, base, platform, actuated, keyframe, closure_tolerance)
        overrides = _overrides(settings)
        outcomes = []
        margin_value = 0.0 if margin is None else margin
        if mode and all_modes:
            raise _fail("--mode and --all-modes: give one (--all-modes tries every mode)")
        for path in robots:
            robot = _with_modes(_load(path, overrides), mode)
            results = _evaluate_requests(
                robot, _requests(robot, pose, poses, actuators), tolerance, all_modes
            )
            outcomes.append(_Outcome.of(robot, results, measure.value, margin_value))
        _emit(
            fmt,
            outcomes,
            tolerance=tolerance,
            measure=measure.value,
            margin=margin_value,
            detailed=True,
        )
        return _exit_code(outcomes)

    _run(debug, body, root)


@app.command()
def scan(
    robots: RobotsArg,
    ranges: Annotated[
        list[str] | None,
        typer.Option(
            "--range",
            help="NAME=START:STOP:COUNT for a task coordinate (an actuated joint of a "
            "closed-loop file); repeat for a grid. Other coordinates stay at their home "
            "values.",
        ),
    ] = None,
    poses: PosesOpt = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="Write one row per pose: .csv, .json or .parquet (robot files; needs pyarrow).",
        ),
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option("--plot", help="Draw a singularity map of a 2-D scan (PNG, SVG or PDF)."),
    ] = None,
    fmt: FormatOpt = Format.table,
    margin: MarginOpt = None,
    measure: MeasureOpt = Measure.sigma_ratio,
    plot_measure: Annotated[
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
    ] = None,
    progress: ProgressOpt = None,
    workers: Annotated[
        int,
        typer.Option(
            "--workers",
            help="Processes for large grid scans (default 0: all cores); results are the "
            "same with any number.",
            min=0,
        ),
    ] = 0,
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

    def body() -> int:
        from gcasing.io import outputs
        from gcasing.io.poses import PoseInputError, grid_from_ranges, read_poses

        if any(_is_loop_file(p) for p in robots):
            _loop_files_only(robots)
            _no_set(settings, robots)
            _no_modes(mode, all_modes)
            if bool(ranges) == (poses is not None):
                raise PoseInputError(
                    "scan of a closed-loop file takes either --range ACTUATOR=A:B:N options "
                    "or --poses FILE (columns: actuators)"
                )
            return _loop_scan(
                robots,
                ranges=ranges,
                poses_file=poses,
                loops=loops,
                configuration=configuration,
                fmt=fmt,
                margin=margin,
                measure=measure.value,
                tolerance=tolerance,
                out=out,
                progress=progress,
                base=base,
                platform=platform,
                actuated=actuated,
                closure_tolerance=closure_tolerance,
                plot=plot,
                plot_measure=plot_measure,
                keyframe=keyframe,
            )
        _yaml_options(loops, configuration, base, platform, actuated, keyframe, closure_tolerance)
        overrides = _overrides(settings)
        margin_value = 0.0 if margin is None else margin
        measure_shown = plot_measure or "det"
        if bool(ranges) == (poses is not None):
            raise PoseInputError("scan takes either --range options or --poses FILE")
        if mode and all_modes:
            raise _fail("--mode and --all-modes: give one (--all-modes tries every mode)")
        if all_modes and (plot is not None or (out is not None and out.suffix == ".parquet")):
            option = "--plot" if plot is not None else "--out FILE.parquet"
            raise _fail(
                f"{option} draws or writes one mode's rows; --all-modes scans every "
                "combination: use --out FILE.csv or .json (each row names its modes)"
            )
        inputs = [*robots, poses]
        suffix = _check_out(out, inputs=inputs) if out is not None else None
        if out is not None and suffix == ".parquet":
            _check_parquet(out, robots)
        if plot is not None:
            _check_plot_file(plot, inputs)
        out_csv = suffix == ".csv"
        csv_dirs = [out.parent] if out is not None and out_csv else []
        if fmt is Format.csv:
            csv_dirs.append(Path(tempfile.gettempdir()))
        outcomes: list[_Outcome] = []
        grids = []
        try:
            variants = []
            for path in robots:
                loaded = _with_modes(_load(path, overrides), mode)
                outputs.check_claims()  # any file the robot's reading opened is an input too
                variants += _mode_variants(loaded) if all_modes else [loaded]
            for robot in variants:
                grid = grid_from_ranges(ranges, robot) if ranges else None
                if plot is not None:
                    _check_plot_grid(grid, ranges or [])
                    _check_plot_measure(robot, measure_shown)
                keep_rows = fmt is Format.json or suffix == ".json"
                if keep_rows and grid is not None and grid.size > _JSON_ROWS:
                    raise PoseInputError(
                        f"a grid of {grid.size} poses is too large for JSON output "
                        f"(at most {_JSON_ROWS} rows): use --out FILE.csv"
                    )
                outcome = _Outcome(
                    robot,
                    measure.value,
                    margin_value,
                    keep_rows=keep_rows,
                    keep_failing=None if fmt is Format.github else _SCAN_ROWS,
                    plot_measure=measure_shown if plot is not None else None,
                )
                outcomes.append(outcome)
                items = grid if grid is not None else read_poses(poses, robot)  # type: ignore[arg-type]
                _scan(
                    outcome,
                    items,
                    tolerance,
                    progress,
                    workers,
                    csv_dirs,
                    parquet_dir=out.parent if out is not None and suffix == ".parquet" else None,
                )
                grids.append(grid)
            _emit(
                fmt,
                outcomes,
                tolerance=tolerance,
                measure=measure.value,
                margin=margin_value,
                detailed=False,
                stdout_csv=len(csv_dirs) - 1 if fmt is Format.csv else None,
            )
            if out is not None:
                _write_rows(out, outcomes, tolerance)
        finally:
            for outcome in outcomes:
                outcome.discard()
        if plot is not None:
            from gcasing.io import report

            for outcome, grid in zip(outcomes, grids, strict=True):
                target = (
                    plot
                    if len(outcomes) == 1
                    else plot.with_stem(
                        f"{plot.stem}-{Path(outcome.robot.path or outcome.robot.name).stem}"
                    )
                )
                assert grid is not None
                data = outcome.plot_data()
                units = report.task_units(outcome.robot)
                _write_plot(target, report.plot_map, outcome.robot.name, grid, data, units)
        return _exit_code(outcomes)

    _run(debug, body, root)


def _check_parquet(out: Path, robots: Sequence[Path]) -> None:
    """``--out FILE.parquet``: pyarrow installed and one robot file (one table), checked
    before the scan."""
    from gcasing.io.poses import PoseInputError

    if len(robots) > 1:
        raise PoseInputError(
            f"--out {out}: a Parquet file holds the rows of one robot file "
            f"({len(robots)} given): scan them one at a time, or use --out FILE.csv"
        )
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise PoseInputError(
            f"--out {out}: Parquet output needs pyarrow: pip install 'gcasing[parquet]'"
        ) from None


def _why(exc: OSError) -> str:
    return (exc.strerror or str(exc)).lower()


def _check_out(
    out: Path, *, parquet_refused_by: str | None = None, inputs: Sequence[Path | None] = ()
) -> str:
    """Refuse, before any work, an ``--out`` the command cannot write: its suffix (.csv,
    .json, and .parquet unless ``parquet_refused_by`` names who writes CSV/JSON only),
    then the file itself (:func:`_check_output`, not one of ``inputs``). Returns the
    suffix, lower case."""
    from gcasing.io.poses import PoseInputError

    suffix = out.suffix.lower()
    if parquet_refused_by is not None and suffix == ".parquet":
        raise PoseInputError(
            f"--out {out}: Parquet output is for scans of robot files; "
            f"{parquet_refused_by} writes .csv or .json"
        )
    kinds = (".csv", ".json") if parquet_refused_by is not None else (".csv", ".json", ".parquet")
    if suffix not in kinds:
        names = ".csv or .json" if len(kinds) == 2 else ".csv, .json or .parquet"
        raise PoseInputError(f"--out {out}: the file name must end in {names}")
    _check_output("--out", out, inputs)
    return suffix


def _check_output(option: str, path: Path, inputs: Sequence[Path | None] = ()) -> None:
    """Refuse, before any work, an output file that cannot be written (a directory, a
    missing directory, one where no file can be made, each named as the user wrote
    it), that is one of ``inputs``, or that another run is writing; else hold it for
    this run (:func:`gcasing.io.outputs.claim`)."""
    from gcasing.io import outputs

    outputs.claim(option, path, [p for p in inputs if p is not None])


def _check_plot_file(plot: Path, inputs: Sequence[Path | None] = ()) -> None:
    """A map's file: a format matplotlib writes, in a directory that can be written."""
    from gcasing.errors import OutputError
    from gcasing.io import report

    kind = plot.suffix.lower().lstrip(".")
    if kind not in report.PLOT_FORMATS:
        raise OutputError(
            f"--plot {plot}: {plot.suffix or 'no extension'} is not a format a map is drawn "
            f"in (expected one of: {', '.join(report.PLOT_FORMATS)})"
        )
    _check_output("--plot", plot, inputs)


def _check_plot_grid(grid: Any, ranges: Sequence[str]) -> None:
    """A map needs a 2-D grid (of ``ranges``) of more than one pose (one axis of one
    value draws a strip), at most ``report.MAX_MAP_SIDE`` values along each axis."""
    from gcasing.io import report
    from gcasing.io.poses import PoseInputError

    if grid is None or len(grid.shape) != 2:
        raise PoseInputError("--plot needs a 2-D scan: exactly two --range options")
    if grid.shape == (1, 1):
        raise PoseInputError(
            "--plot: both --range options have one value; a map needs at least 2 along one axis"
        )
    names = [item.partition("=")[0].strip() for item in ranges]
    for name, count in zip(names, grid.shape, strict=True):
        if count > report.MAX_MAP_SIDE:
            raise PoseInputError(
                f"--plot: the --range of {name} has {count} values; a map draws at most "
                f"{report.MAX_MAP_SIDE} along each axis (scan without --plot, or use fewer)"
            )


def _check_plot_measure(robot: Robot, measure: str) -> None:
    """Refuse an unknown ``--plot-measure`` before the scan (and before ``--out`` is
    written): a measure, or a condition of the robot's class (at its home pose)."""
    from gcasing.io.poses import PoseInputError
    from gcasing.io.rows import PLOT_MEASURES
    from gcasing.verdict.analysis import Analyzer

    if measure in PLOT_MEASURES:
        return
    names = list(Analyzer(robot).at_task(robot.home_task()).conditions())
    if measure not in names:
        raise PoseInputError(
            f"--plot-measure {measure}: not a measure nor a condition of {robot.name} "
            f"(expected one of: {', '.join([*PLOT_MEASURES, *names])})"
        )


def _scan(
    outcome: _Outcome,
    items: Any,
    tolerance: float,
    progress: bool | None,
    workers: int = 0,
    csv_dirs: Sequence[Path] = (),
    parquet_dir: Path | None = None,
) -> None:
    """Scan a grid (batched, a slab at a time) or a pose list or stream (assembled pose
    by pose, evaluated a chunk at a time) into ``outcome``, with a CSV section in each of
    ``csv_dirs`` and a Parquet section in ``parquet_dir``."""
    from rich.markup import escape
    from rich.progress import Progress

    from gcasing.engine.scan import BatchEvaluator
    from gcasing.io.poses import Grid, PoseInputError
    from gcasing.io.rows import CsvSection, ParquetSection

    robot = outcome.robot
    show = sys.stderr.isatty() if progress is None else progress
    with Progress(disable=not show, transient=True, console=_stderr_console()) as bar:
        total = items.size if isinstance(items, Grid) else None  # a stream: not known
        task = bar.add_task(f"scanning {escape(shown(robot.name))}", total=total)

        def advance(n: int) -> None:
            bar.advance(task, n)

        evaluator = BatchEvaluator(robot, tol=tolerance)
        if isinstance(items, Grid):
            # Neighbours along the last axis of more than one value: the crossings counted.
            outcome.tally.line = next((k for k in reversed(items.shape) if k > 1), 1)
        count = workers if workers > 0 else (os.cpu_count() or 1)
        blocks = evaluator.workspace_blocks(items, progress=advance, workers=count)
        for directory in csv_dirs:
            try:
                outcome.csv.append(CsvSection(robot.task, evaluator.condition_names, directory))
            except OSError as exc:
                raise PoseInputError(
                    f"cannot make a temporary file for the CSV rows in {directory} ({_why(exc)})"
                ) from None
        if parquet_dir is not None:
            try:
                outcome.parquet = ParquetSection(
                    robot.task, evaluator.condition_names, parquet_dir
                )
            except OSError as exc:
                raise PoseInputError(
                    f"cannot make a temporary file for the Parquet rows in {parquet_dir} "
                    f"({_why(exc)})"
                ) from None
        try:
            for block in blocks:
                outcome.add(block)
        finally:
            if hasattr(blocks, "close"):
                blocks.close()  # a generator stopped early closes its process pool


_PIPE_WIDTH = 10_000  # columns of a table written to a file or a pipe: never cut


def _stdout_console() -> Any:
    """The console of tables: a terminal's width, or (into a file or a pipe) wide
    enough that no cell is cut to fit 80 columns. No emoji codes are replaced and
    nothing is highlighted: text from a file (a name ``:warning:``) is printed as it
    is, through :func:`gcasing.text.shown` (rich markup is escaped where it is used)."""
    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            # rich exits 1 here; _run ends as every other output does (exit 141).
            self.quiet = True
            raise BrokenPipeError

    return _Console(
        width=None if sys.stdout.isatty() else _PIPE_WIDTH, emoji=False, highlight=False
    )


def _stderr_console() -> Any:
    from rich.console import Console

    return Console(stderr=True, emoji=False, highlight=False)


def _write_rows(out: Path, outcomes: list[_Outcome], tolerance: float) -> None:
    """Every row to ``out`` (CSV, JSON or Parquet), through a temporary file: nothing
    partially written (:mod:`gcasing.io.outputs`)."""
    import io

    from gcasing.errors import OutputError
    from gcasing.io import outputs, report

    if out.suffix.lower() == ".parquet":
        (o,) = outcomes  # one robot file (_check_parquet)
        try:
            finished = o.parquet.finish()
        except OSError as exc:
            raise OutputError(f"--out {out}: cannot write it ({_why(exc)})") from None
        outputs.commit("--out", finished, out)
        return

    def fill(binary: Any) -> None:
        f = io.TextIOWrapper(binary, encoding="utf-8", newline="")
        try:
            if out.suffix.lower() == ".json":
                documents = [
                    report.document(
                        o.robot,
                        o.rows or [],
                        tolerance=tolerance,
                        extra={"summary": o.tally.summary()},
                    )
                    for o in outcomes
                ]
                f.write(json_text(documents[0] if len(documents) == 1 else documents, indent=2))
                f.write("\n")
            else:
                for o in outcomes:
                    o.csv[0].write_to(f)
        finally:
            f.detach()  # flushed; outputs.write closes the file

    outputs.write("--out", out, fill)


@app.command()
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
    fmt: Annotated[
        ExplainFormat,
        typer.Option(
            "--format", "-f", help="Output: table (text) or json (the same as one document)."
        ),
    ] = ExplainFormat.table,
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
        from gcasing.io import report
        from gcasing.io.poses import PoseInputError

        if pose is not None and actuators is not None:
            raise PoseInputError("give --pose or --actuators, not both")
        if _is_loop_file(robot_file):
            _no_set(settings, [robot_file])
            _no_modes(mode)
            _loop_options("explain", pose)
            return _loop_check(
                [robot_file],
                [actuators] if actuators is not None else None,
                loops,
                configuration,
                Format.json if fmt is ExplainFormat.json else Format.table,
                0.0,
                tolerance,
                base=base,
                platform=platform,
                actuated=actuated,
                keyframe=keyframe,
                closure_tolerance=closure_tolerance,
            )
        _yaml_options(loops, configuration, base, platform, actuated, keyframe, closure_tolerance)
        robot = _with_modes(_load(robot_file, _overrides(settings)), mode)
        items = _requests(
            robot,
            [pose] if pose is not None else None,
            None,
            [actuators] if actuators is not None else None,
        )
        (result,) = _evaluate_requests(robot, items, tolerance)
        if fmt is ExplainFormat.json:
            document = report.explain_document(robot, result, tolerance=tolerance)
            sys.stdout.write(json_text(document, indent=2) + "\n")
        else:
            typer.echo(report.explain_text(robot, result))
        return 0 if result.passes("sigma_ratio", 0.0) else 1

    _run(debug, body, root)


@app.command()
def gate(
    design: Annotated[
        Path,
        typer.Argument(
            help="Design file (YAML): robot, workspace, margin.", metavar="DESIGN_FILE"
        ),
    ],
    fmt: FormatOpt = Format.table,
    settings: SetOpt = None,
    root: RootOpt = None,
    debug: DebugOpt = False,
) -> None:
    """Gate a robot design in CI from one file: robot, workspace box or pose list,
    margin and measure. Exit 0 when every pose passes, 1 otherwise. ``--set`` overrides
    the design file's ``set`` values."""

    def body() -> int:
        from gcasing.model.design import read_design

        spec = read_design(design)
        overrides = {**spec.overrides, **_overrides(settings)}
        if _is_loop_file(spec.robot):
            _no_set(list(overrides), [spec.robot])
            return _loop_gate(spec, fmt)
        _design_keys(spec)
        robot = _load(spec.robot, overrides)
        items = spec.workspace.items(robot)
        outcome = _Outcome(
            robot,
            spec.measure,
            spec.margin,
            keep_rows=fmt is Format.json,
            keep_failing=None if fmt is Format.github else _SCAN_ROWS,
        )
        try:
            _scan(outcome, items, spec.tolerance, None, 0, [Path(tempfile.gettempdir())])
            _emit(
                fmt,
                [outcome],
                tolerance=spec.tolerance,
                measure=spec.measure,
                margin=spec.margin,
                detailed=False,
                extra={"design": str(design)},
                stdout_csv=0 if fmt is Format.csv else None,
            )
        finally:
            outcome.discard()
        return _exit_code([outcome])

    _run(debug, body, root)


def _design_keys(spec: Any) -> None:
    """Refuse a robot description's design that names a base, platform or actuated
    joints (a robot file declares them)."""
    from gcasing.errors import DescriptionError

    for key in ("base", "platform", "actuated"):
        if getattr(spec, key) is not None:
            raise DescriptionError(
                f"is for closed-loop robot files (.urdf, .xml); {spec.robot.name} declares "
                "its base, platform and actuated joints",
                file=str(spec.path),
                element=key,
            )


def _loop_gate(spec: Any, fmt: Format) -> int:
    """``gate`` of a design whose robot is a closed-loop file: :func:`_loop_scan` of its
    workspace, poses or pose file, with its ``base``, ``platform`` and ``actuated``
    (the options of ``check``); a wrong link or joint is an error naming the design
    file and its key."""
    from gcasing.errors import DescriptionError

    where = str(spec.path)
    if spec.actuated is not None and spec.base is None and spec.platform is None:
        raise DescriptionError(
            "names a sub-mechanism's actuators: give its base (or platform) too",
            file=where,
            element="actuated",
        )
    try:
        return _loop_scan(
            [spec.robot],
            workspace=spec.workspace,
            ranges=spec.ranges or None,
            pose_list=spec.pose_list,
            poses_file=spec.poses_file,
            where=f"{where}: poses",
            fmt=fmt,
            margin=spec.margin,
            measure=spec.measure,
            tolerance=spec.tolerance,
            progress=False,
            extra={"design": where},
            base=spec.base,
            platform=spec.platform,
            actuated=",".join(spec.actuated) if spec.actuated is not None else None,
        )
    except DescriptionError as exc:
        # The options' errors (--base: no link ..., --actuated: no joint ...) in the
        # design's words: its file and key.
        for key in ("base", "platform", "actuated"):
            option = f"--{key}"
            if exc.element == option or exc.problem.startswith(f"{option}: "):
                problem = exc.problem.removeprefix(f"{option}: ")
                name = Path(exc.file or spec.robot).name
                if name not in problem:
                    what, hint, rest = problem.partition(" (did you mean")
                    problem = f"{what} in {name}{hint}{rest}"
                raise DescriptionError(
                    problem,
                    file=where,
                    element=key,
                ) from None
        raise


class SweepFormat(enum.StrEnum):
    table = "table"
    json = "json"
    csv = "csv"


_SWEEP_ROWS = 20  # designs listed by a sweep's table (the best first)
_JSON_DESIGNS = 10**5  # designs of a sweep's JSON output (the document is made in memory)


@app.command()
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
        import csv
        import heapq

        import numpy as np
        from rich.progress import Progress

        from gcasing.engine import sweep as sweeping
        from gcasing.errors import OutputError
        from gcasing.io import outputs, report
        from gcasing.io.poses import Grid, PoseInputError

        address = cluster or None  # GCASING_CLUSTER set but empty: local
        if address is not None:
            from gcasing.engine.cluster import parse_address

            parse_address(address)  # a malformed address before any work
        spec = sweeping.read_sweep(design)
        if _is_loop_file(spec.robot):
            raise PoseInputError(
                f"{design}: robot {spec.robot}: a sweep reads robot description files "
                "(.yaml), not closed-loop files"
            )
        inputs = [design, spec.robot]
        if out is not None:
            _check_out(out, parquet_refused_by="a sweep", inputs=inputs)
        axes: tuple[str, str] | None = None
        if plot is not None:
            _check_plot_file(plot, inputs)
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
            axes = (chosen[0], chosen[1])
        elif plot_parameters is not None:
            raise PoseInputError("--plot-parameters goes with --plot")
        keep_all = fmt is SweepFormat.json or (out is not None and out.suffix.lower() == ".json")
        if keep_all and len(spec) > _JSON_DESIGNS:
            raise PoseInputError(
                f"a sweep of {len(spec)} designs is too large for JSON output (at most "
                f"{_JSON_DESIGNS}): use --out FILE.csv"
            )
        if address is not None and workers:
            raise PoseInputError("give --workers (local processes) or --cluster, not both")
        factory = sweeping.RobotText.read(spec.robot)
        # The file is built here with its own values: a file that cannot be loaded, a
        # parameter it does not have, a workspace that does not fit it, are bad input
        # (exit 2); a design that cannot be built, the first included, is an invalid row.
        first = factory.nominal(spec.names)
        items = spec.workspace.items(first)
        if not isinstance(items, Grid):
            next(iter(items), None)  # a pose file's header
        task = first.task
        settings = spec.settings
        client = _cluster_client(address) if address is not None else None
        count = workers if workers > 0 else (os.cpu_count() or 1)

        csv_out = out is not None and out.suffix.lower() == ".csv"
        partial = None
        sinks: list[Any] = []
        best: list[Any] = []
        kept: list[Any] = []
        plotted: list[tuple[float, float, float, bool]] = []
        passed = failed = invalid = 0
        header = sweeping.csv_header(spec.names, task)
        try:
            if out is not None:
                try:
                    fd, partial = outputs.temporary(out.parent)
                except OSError as exc:
                    raise OutputError(f"--out {out}: cannot write it ({_why(exc)})") from None
                handle = os.fdopen(fd, "w", encoding="utf-8", newline="")
                if csv_out:
                    sinks.append(handle)
            if fmt is SweepFormat.csv:
                sinks.append(sys.stdout)
            writers = [csv.writer(f, lineterminator="\n") for f in sinks]
            for writer in writers:
                writer.writerow(header)
            show = sys.stderr.isatty() if progress is None else progress
            rows = sweeping.run_sweep(
                factory,
                spec.designs,
                spec.workspace,
                settings,
                workers=count,
                client=client,
            )
            with Progress(disable=not show, transient=True, console=_stderr_console()) as bar:
                job = bar.add_task(f"sweeping {len(spec)} designs", total=len(spec))
                try:
                    for row in rows:
                        fields = sweeping.csv_fields(row, spec.names, task)
                        for writer in writers:
                            writer.writerow(fields)
                        passed += row.passed
                        invalid += row.status == "invalid"
                        failed += not row.passed
                        # The best _SWEEP_ROWS so far: a bounded heap of the worst first.
                        key = sweeping.rank_key(row)
                        item = (tuple(-k for k in key), row)
                        if len(best) < _SWEEP_ROWS:
                            heapq.heappush(best, item)
                        elif item > best[0]:
                            heapq.heapreplace(best, item)
                        if keep_all:
                            kept.append(row)
                        if axes is not None:
                            plotted.append(
                                (
                                    row.parameters[axes[0]],
                                    row.parameters[axes[1]],
                                    row.score(),
                                    row.passed,
                                )
                            )
                        bar.advance(job)
                finally:
                    if hasattr(rows, "close"):
                        rows.close()
            summary = {
                "designs": len(spec),
                "passed": passed,
                "failed": failed,
                "invalid": invalid,
            }
            ranked = [row for _, row in sorted(best, reverse=True)]
            if ranked:
                summary["best"] = ranked[0].index
            head: dict[str, Any] = {
                "sweep": str(design),
                "robot": str(spec.robot),
                "parameters": list(spec.names),
                "sampling": spec.sampling,
                "task_coordinates": list(task),
                "margin": settings.margin,
                "measure": settings.measure,
                "tolerance": settings.tolerance,
            }
            if keep_all:
                document = {
                    **head,
                    "summary": summary,
                    "designs": [r.to_dict() for r in kept],
                }
                text = json_text(report.json_safe(document), indent=2) + "\n"
                if out is not None and not csv_out:
                    try:
                        handle.write(text)
                    except OSError as exc:
                        raise OutputError(f"--out {out}: cannot write it ({_why(exc)})") from None
                if fmt is SweepFormat.json:
                    sys.stdout.write(text)
            for f in sinks:
                f.flush()
            if partial is not None and out is not None:
                try:
                    handle.close()
                except OSError as exc:
                    raise OutputError(f"--out {out}: cannot write it ({_why(exc)})") from None
                outputs.commit("--out", partial, out)
        finally:
            if partial is not None:
                handle.close()
                outputs.discard(partial)
            if client is not None:
                client.close()
        if fmt is SweepFormat.table:
            console = _stdout_console()
            if len(spec) > _SWEEP_ROWS:
                console.print(
                    f"the best {_SWEEP_ROWS} of {len(spec)} designs (--out FILE writes every row)",
                    highlight=False,
                    markup=False,
                )
            report.print_sweep(
                console,
                f"{spec.robot.name}, sweep {design}",
                ranked,
                spec.names,
                measure=settings.measure,
                margin=settings.margin,
            )
            line = f"{len(spec)} designs: {passed} pass, {failed} fail"
            line += f" ({invalid} invalid)" if invalid else ""
            if ranked:
                top = ranked[0]
                values = ", ".join(f"{k}={v:.6g}" for k, v in top.parameters.items())
                line += f"; best design {top.index} ({values})"
                if math.isfinite(top.score()):
                    line += f": smallest {settings.measure} {top.score():.4g}"
            console.print(shown(line), highlight=False, markup=False)
        if axes is not None and plot is not None:
            data = np.array([p[:3] for p in plotted], dtype=float).reshape(-1, 3)
            _write_plot(
                plot,
                report.plot_design_map,
                axes,
                data[:, :2],
                data[:, 2],
                np.array([p[3] for p in plotted], dtype=bool),
                measure=settings.measure,
                margin=settings.margin,
                title=f"{spec.robot.name}, {design.name}: {len(spec)} designs, {passed} pass",
            )
        return 0 if failed == 0 else 1

    _run(debug, body, root)


def _cluster_client(address: str) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address``:
    :func:`gcasing.engine.cluster.connect` (the address checked first; one line on failure)."""
    from gcasing.engine.cluster import connect

    return connect(address)


def _print_version() -> None:
    from importlib.metadata import version as dist_version

    typer.echo(f"gcasing {dist_version('gcasing')}")


@app.command()
def version() -> None:
    """Print the installed gcasing version."""
    _print_version()


def _version_option(value: bool) -> None:
    if value:
        _print_version()
        raise typer.Exit(0)


@app.callback()
def main(
    show_version: Annotated[
        bool,
        typer.Option(
            "--version",
            help="Print the installed gcasing version and exit.",
            callback=_version_option,
            is_eager=True,
        ),
    ] = False,
) -> None:
    """Singularity analysis of parallel manipulators (gcasing)."""
