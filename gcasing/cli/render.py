"""The rendering of robot files' results: a check's or a scan's outcomes
(:class:`gcasing.engine.outcome.Outcome`) as a table, JSON, CSV or GitHub annotations.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

from gcasing.cli.options import SCAN_ROWS, Format
from gcasing.cli.running import stdout_console
from gcasing.text import json_text, shown

if TYPE_CHECKING:
    from gcasing.engine.outcome import Outcome


def emit(
    fmt: Format,
    outcomes: list[Outcome],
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
        console = stdout_console()
        for o in outcomes:
            listed = o.rows or []
            if not detailed:
                # A scan: the table lists the poses that fail (the summary counts all).
                listed = o.tally.failing_rows[:SCAN_ROWS]
                if o.tally.failing > SCAN_ROWS:
                    console.print(
                        f"{o.tally.failing} poses fail; the first {SCAN_ROWS} are listed "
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
                shown(named + summary_line(o.tally.summary())), highlight=False, markup=False
            )


def summary_line(s: dict[str, Any]) -> str:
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
