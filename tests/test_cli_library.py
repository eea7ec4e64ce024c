"""The commands' work is library code (issue #25: the CLI parses, calls, renders): the
closed-loop scan (:mod:`gcasing.engine.loopscan`) and the sweep run
(:mod:`gcasing.engine.sweeprun`) called without the command line give what the
command prints, and the command line registers one command a module."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from typer.testing import CliRunner

from gcasing.cli import app

ROOT = Path(__file__).resolve().parent.parent
FIVEBAR = ROOT / "docs" / "examples" / "5bar_linkage" / "5bar.yaml"
SWEEP = ROOT / "docs" / "examples" / "3-upu-sweep.yaml"
GRID = ["mot1=-0.4:0.4:3", "mot2=-0.4:0.4:3"]


def _cli(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, list(args))
    return result.exit_code, result.stdout


def test_the_closed_loop_scan_is_a_library_call() -> None:
    """:func:`scan_loop_files` with a CSV stdout and a ``render`` hook: the rows the
    command prints, one LoopFileScan handed over per file with every pose tallied, and
    the command's exit code."""
    from gcasing.engine.loopscan import LoopScanRequest, scan_loop_files

    seen = []
    stdout = io.StringIO()
    code = scan_loop_files(
        [FIVEBAR],
        LoopScanRequest(ranges=GRID),
        stdout=stdout,
        stdout_kind="csv",
        render=seen.append,
    )
    cli_code, cli_out = _cli(
        "scan", str(FIVEBAR), *(x for r in GRID for x in ("--range", r)), "--format", "csv"
    )
    assert (code, stdout.getvalue()) == (cli_code, cli_out)
    rows = list(csv.DictReader(io.StringIO(stdout.getvalue())))
    assert len(rows) == 9 and {"mot1", "mot2"} <= set(rows[0])
    (scan,) = seen
    assert scan.tally.poses == 9 and scan.grid.shape == (3, 3)
    assert scan.session.model.name and scan.walker is not None  # 5bar.yaml names a point


def test_the_sweep_run_is_a_library_call() -> None:
    """:func:`plan_sweep` then :func:`run_planned`: the counts, the best design and the
    JSON document of ``gcasing sweep --format json``; the ranked rows are in
    :func:`gcasing.engine.sweep.rank_key` order."""
    from gcasing.engine.sweep import rank_key
    from gcasing.engine.sweeprun import plan_sweep, run_planned, sweep_document
    from gcasing.io import inputs

    with inputs.rooted(ROOT):  # the sweep's robot is ../../robots/3-upu.yaml
        plan = plan_sweep(
            SWEEP,
            out=None,
            plot=None,
            plot_parameters=None,
            json_stdout=True,
            workers=1,
            cluster=None,
        )
        stdout = io.StringIO()
        result = run_planned(plan, out=None, json_stdout=stdout, listed=5)
    code, cli_out = _cli(
        *("sweep", str(SWEEP), "--root", str(ROOT), "--format", "json", "--workers", "1")
    )
    assert stdout.getvalue() == cli_out == sweep_document(plan, result)
    document = json.loads(cli_out)
    assert document["summary"] == result.summary()
    assert result.passed + result.failed == len(plan.spec) == 25
    assert code == (0 if result.failed == 0 else 1)
    assert len(result.ranked) == 5 and len(result.kept) == 25
    keys = [rank_key(r) for r in result.ranked]
    assert keys == sorted(keys) and keys[0] == min(rank_key(r) for r in result.kept)


def test_the_command_line_registers_one_command_a_module() -> None:
    names = sorted(c.name or c.callback.__name__ for c in app.registered_commands)  # type: ignore[union-attr]
    assert names == ["check", "explain", "gate", "scan", "sweep", "version"]
    for command in app.registered_commands:
        callback = command.callback
        assert callback is not None
        if callback.__name__ != "version":
            assert callback.__module__ == f"gcasing.cli.{callback.__name__}"
