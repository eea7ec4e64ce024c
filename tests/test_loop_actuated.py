"""``--actuated`` on scan, explain and gate (the design's ``actuated``, ``base`` and
``platform``), for closed-loop files that declare no actuators: the MJCF Cassie's knee
loop (docs/examples/cassie-mjcf/closed_chain.xml, --base left-hip-pitch --platform
left-tarsus --actuated left-knee). Each command gives what ``check`` gives at the same
knee values, and a wrong name is one line (exit 2) with a suggestion."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from gcasing.cli import app

ROOT = Path(__file__).resolve().parent.parent
MJCF = ROOT / "docs" / "examples" / "cassie-mjcf" / "closed_chain.xml"
KNEE = ["--base", "left-hip-pitch", "--platform", "left-tarsus"]
VALUES = (-1.2, -1.0, -0.8, -0.6)
runner = CliRunner()


def run(*args: object) -> tuple[int, str, str]:
    result = runner.invoke(app, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def _same(a: dict[str, Any], b: dict[str, Any]) -> None:
    """Two closed rows alike: closure verdict and GCA result, numbers to 1e-9."""
    assert a["status"] == b["status"] == "closed"
    for key in ("kind", "mobility", "actuated_rank", "idle"):
        assert a[key] == b[key], key
    for key in ("sigma_parallel", "sigma_serial", "measure"):
        assert math.isclose(a[key], b[key], rel_tol=1e-9), key
    assert a["actuators"] == pytest.approx(b["actuators"], abs=1e-12)
    ga, gb = a["gca"], b["gca"]
    assert (ga["kind"], ga["class"]) == (gb["kind"], gb["class"])
    for key in ("det", "sigma_ratio"):
        assert math.isclose(ga[key], gb[key], rel_tol=1e-9, abs_tol=1e-12), key


def test_scan_with_actuated_equals_check_row_by_row() -> None:
    actuators = [f"--actuators=left-knee={v!r}" for v in VALUES]
    code, out, err = run("check", MJCF, *KNEE, "--actuated", "left-knee", *actuators, "-f", "json")
    assert code == 0, err
    checked = json.loads(out)["poses"]
    grid = f"left-knee={VALUES[0]!r}:{VALUES[-1]!r}:{len(VALUES)}"
    code, out, err = run(
        "scan", MJCF, *KNEE, "--actuated", "left-knee", "--range", grid, "-f", "json"
    )
    assert code == 0, err
    document = json.loads(out)
    assert document["actuated"] == ["left-knee"]
    scanned = document["poses"]
    assert len(scanned) == len(checked) == len(VALUES)
    for a, b in zip(scanned, checked, strict=True):
        _same(a, b)
    # explain of one knee value: check's row for it.
    code, out, err = run(
        "explain", MJCF, *KNEE, "--actuated", "left-knee", "--actuators", "left-knee=-1.2",
        "-f", "json",
    )  # fmt: skip
    assert code == 0, err
    (row,) = json.loads(out)["poses"]
    _same(row, checked[0])


def test_gate_names_the_sub_mechanism(tmp_path: Path) -> None:
    # docs/examples/cassie-knee-gate.yaml: the same rows as scan with the options.
    design = ROOT / "docs" / "examples" / "cassie-knee-gate.yaml"
    code, out, err = run("gate", design, "-f", "json")
    assert code == 0, err
    gated = json.loads(out)
    assert gated["design"] == str(design) and gated["margin"] == 0.01
    code, out, err = run(
        "scan", MJCF, *KNEE, "--actuated", "left-knee", "--range", "left-knee=-1.2:-0.6:7",
        "--margin", "0.01", "-f", "json",
    )  # fmt: skip
    assert code == 0, err
    for a, b in zip(gated["poses"], json.loads(out)["poses"], strict=True):
        _same(a, b)


def _one_line(*args: object) -> str:
    code, out, err = run(*args)
    assert code == 2, (out, err)
    (line,) = err.strip().splitlines()
    assert line.startswith("gcasing: ") and "Traceback" not in err
    return line


def test_a_wrong_joint_or_link_is_one_line_with_a_suggestion(tmp_path: Path) -> None:
    grid = ["--range", "left-knee=-1:-0.9:2"]
    for command in (["scan", MJCF, *KNEE, *grid], ["explain", MJCF, *KNEE]):
        line = _one_line(*command, "--actuated", "left-kne")
        assert "--actuated: no joint 'left-kne'" in line and "did you mean 'left-knee'?" in line
    design = tmp_path / "d.yaml"
    text = (ROOT / "docs" / "examples" / "cassie-knee-gate.yaml").read_text(encoding="utf-8")
    text = text.replace("cassie-mjcf/", f"{MJCF.parent}/")
    unnamed = text.replace("base: left-hip-pitch\n", "").replace("platform: left-tarsus\n", "")
    for written, says in [
        (
            text.replace("[left-knee]", "[left-kne]"),
            "d.yaml: actuated: no joint 'left-kne' in closed_chain.xml (did you mean "
            "'left-knee'?)",
        ),
        (
            text.replace("base: left-hip-pitch", "base: left-hip-pich"),
            "d.yaml: base: no link 'left-hip-pich' in closed_chain.xml (did you mean "
            "'left-hip-pitch'?)",
        ),
        (unnamed, "d.yaml: actuated: names a sub-mechanism's actuators: give its base"),
    ]:
        design.write_text(written, encoding="utf-8")
        assert says in _one_line("gate", design, "--root", ROOT)  # absolute paths inside


def test_actuated_is_refused_for_robot_files(tmp_path: Path) -> None:
    upu = ROOT / "robots" / "3-upu.yaml"
    for command in (
        ["check", upu],
        ["scan", upu, "--range", "z=0.3:0.4:2"],
        ["explain", upu],
    ):
        line = _one_line(*command, "--actuated", "P1")
        assert "--actuated P1" in line and "closed-loop files" in line
    design = tmp_path / "d.yaml"
    design.write_text(f"robot: {upu}\nactuated: [P1]\nworkspace: {{z: [0.3, 0.4, 2]}}\n")
    line = _one_line("gate", design, "--root", ROOT)  # the robot's absolute path: inside
    assert "d.yaml: actuated: is for closed-loop robot files" in line
