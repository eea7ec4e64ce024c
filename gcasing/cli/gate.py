"""``gcasing gate``: a design file's workspace gated in CI (robot files and
closed-loop files)."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from typing import Annotated, Any

import typer

from gcasing.cli.options import SCAN_ROWS, DebugOpt, Format, FormatOpt, RootOpt, SetOpt
from gcasing.cli.running import run, warn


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
        from gcasing.cli.loops import scan_table
        from gcasing.cli.options import no_set, parsed_settings
        from gcasing.engine.loopfile import is_loop_file
        from gcasing.engine.loopscan import scan_loop_design
        from gcasing.model.design import read_design

        spec = read_design(design)
        overrides = {**spec.overrides, **parsed_settings(settings)}
        if is_loop_file(spec.robot):
            no_set(list(overrides), [spec.robot])
            table = fmt is Format.table
            return scan_loop_design(
                spec,
                listed=SCAN_ROWS,
                stdout=sys.stdout,
                stdout_kind=None if table else fmt.value,
                warn=warn,
                render=scan_table if table else None,
            )
        _design_keys(spec)
        return _gate_robot(design, spec, overrides, fmt)

    run(debug, body, root)


def _gate_robot(design: Path, spec: Any, overrides: dict[str, float], fmt: Format) -> int:
    """``gate`` of a design whose robot is a robot description: its workspace scanned
    (:func:`gcasing.engine.outcome.scan_into`), rendered."""
    from gcasing.cli.render import emit
    from gcasing.cli.running import progress_bar
    from gcasing.engine.outcome import Outcome, exit_code, scan_into
    from gcasing.engine.requests import load_robot

    robot = load_robot(spec.robot, overrides)
    items = spec.workspace.items(robot)
    outcome = Outcome(
        robot,
        spec.measure,
        spec.margin,
        keep_rows=fmt is Format.json,
        keep_failing=None if fmt is Format.github else SCAN_ROWS,
    )
    try:
        scan_into(
            outcome,
            items,
            spec.tolerance,
            progress_bar(None),
            csv_dirs=[Path(tempfile.gettempdir())],
        )
        emit(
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
    return exit_code([outcome])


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
