"""The README's Quick start is what CI runs, and the docs name what the code defines."""

from __future__ import annotations

import re
from pathlib import Path

from gcasing import classify, screws, wrenches
from gcasing.kinematics import assembly as kinematics
from gcasing.kinematics import legs
from gcasing.model import precision
from gcasing.verdict import closure, gca, lines

ROOT = Path(__file__).resolve().parent.parent


def quick_start_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Quick start", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.DOTALL)
    assert block is not None, "README Quick start has no bash block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_quick_start_has_exactly_two_commands_and_ci_runs_them() -> None:
    commands = quick_start_commands()
    assert len(commands) == 2
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    for command in commands:
        assert command in ci, f"CI does not run the Quick start command: {command}"


def test_conventions_page_states_every_default_tolerance() -> None:
    page = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
    for module, name in (
        (screws, "DEFAULT_RANK_TOL"),
        (screws, "DEFAULT_PITCH_TOL"),
        (gca, "DEFAULT_INCIDENCE_TOL"),
        (kinematics, "DEFAULT_CLOSURE_TOL"),
        (wrenches, "DEFAULT_SINGULAR_TOL"),
        (lines, "DEFAULT_LINE_TOL"),
        (closure, "DEFAULT_CLOSURE_RANK_TOL"),
        (classify, "DEFAULT_CASE_TOL"),
        (legs, "CONDITION_TOL"),
        (legs, "CONDITION_SINGULAR"),
        (precision, "RANK_FACTOR"),
        (precision, "COMPOSED"),
        (precision, "MIN_DIGITS"),
    ):
        key = f"{module.__name__.removeprefix('gcasing.')}.{name}"
        row = re.search(rf"^\| `{re.escape(key)}` \| ([^|]+) \|", page, re.MULTILINE)
        assert row is not None, f"docs/conventions.md has no row for {key}"
        assert float(row.group(1)) == getattr(module, name), key
