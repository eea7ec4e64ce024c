"""Mechanism files (gcasing.model.mechanism): a gcasing YAML naming a closed-loop file."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from gcasing.errors import DescriptionError
from gcasing.model.mechanism import is_mechanism_file, read_mechanism
from tests import loop_oracles as oracles

EXAMPLE = Path("docs/examples/5bar_linkage/5bar.yaml")


def test_the_example_reads() -> None:
    spec = read_mechanism(EXAMPLE)
    assert spec.file == EXAMPLE.parent / "robot.urdf" and spec.file.is_file()
    assert (spec.platform_point, spec.task) == ("closedloop1_A", ("y", "z"))
    assert spec.loops is None and spec.margin is None and "Gosselin" in spec.notes
    assert is_mechanism_file(EXAMPLE)
    assert not is_mechanism_file("robots/3-upu.yaml")
    assert not is_mechanism_file(EXAMPLE.parent / "robot.urdf")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name: x\n", "give exactly one of urdf"),
        ("urdf: a.urdf\nmjcf: b.xml\n", "give exactly one of urdf"),
        ("urdf: a.xml\n", "'a.xml': a urdf file ends in .urdf"),
        ("mjcf: a.xml\nloops: robot.yaml\n", "no loops sidecar"),
        ("urdf: a.urdf\ntask: [y, w]\n", "task.1: 'w' is not one of"),
        ("urdf: a.urdf\ntask: [y, y]\n", "has non-unique elements"),
        ("urdf: a.urdf\nmargin: -1\n", "margin: -1 is less than the minimum of 0"),
        ("urdf: a.urdf\nconfiguration: {mot1: 1e12}\n", "configuration.mot1"),
        ("urdf: a.urdf\nplatfrom: rod\n", "'platfrom' was unexpected"),
    ],
)
def test_bad_mechanism_files_are_one_line_errors(text: str, message: str, tmp_path: Path) -> None:
    path = tmp_path / "m.yaml"
    path.write_text(text)
    with pytest.raises(DescriptionError) as info:
        read_mechanism(path)
    line = str(info.value)
    assert "\n" not in line and str(path) in line and message in line, line


def test_a_sidecar_given_for_its_urdf_says_so() -> None:
    with pytest.raises(DescriptionError, match=r"loop sidecar .* give the URDF beside it"):
        is_mechanism_file(EXAMPLE.parent / "robot.yaml")


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    gcasing = str(Path(sys.executable).with_name("gcasing"))
    return subprocess.run([gcasing, *args], capture_output=True, text=True, check=False)


def test_check_of_a_mechanism_file_is_its_closed_loop_file_with_its_keys() -> None:
    """The closure verdict is the bare URDF's, row for row; the GCA analysis takes the
    file's reference point and task; the JSON carries its notes."""
    mine = json.loads(_cli("check", str(EXAMPLE), "--format", "json").stdout)
    bare = json.loads(_cli("check", str(EXAMPLE.parent / "robot.urdf"), "--format", "json").stdout)
    assert mine["mechanism"] == str(EXAMPLE) and "Gosselin" in mine["notes"]
    assert mine["topology"]["task"] == ["y", "z"] and bare["topology"]["task"] == ["y", "ry"]
    for a, b in zip(mine["poses"], bare["poses"], strict=True):
        gca_a, gca_b = a.pop("gca"), b.pop("gca")
        assert a == b
        assert gca_a["task_determined"] and gca_a["kind"] == gca_b["kind"] == "none"


def test_a_mechanism_files_margin_is_the_default(tmp_path: Path) -> None:
    shutil.copytree(EXAMPLE.parent, tmp_path / "5bar")  # the paths in it stay inside
    path = tmp_path / "5bar" / "m.yaml"
    path.write_text("urdf: robot.urdf\nmargin: 0.9\n")
    assert _cli("check", str(path)).returncode == 1  # every sigma is below 0.9
    assert _cli("check", str(path), "--margin", "0.001").returncode == 0  # the option wins
    assert _cli("check", str(path), "--margin", "0").returncode == 0  # even a zero one


def test_the_cut_point_task_is_flagged_on_a_serial_set() -> None:
    """On leg 1's serial set (tests/loop_oracles.py) the cut point's coordinates stop
    determining the platform's motion: the GCA line says so; d = 1e-3 off it does not."""
    bar = oracles.fivebar_from_urdf(EXAMPLE.parent / "robot.urdf")
    lines = []
    for d in (0.0, 1e-3):
        mot1, mot2 = oracles.fivebar_offset(bar, "serial1", -0.7, d)
        run = _cli("check", str(EXAMPLE), "--actuators", f"mot1={mot1!r},mot2={mot2!r}")
        lines.append(next(x for x in run.stdout.splitlines() if x.startswith("  GCA:")))
    assert "does not determine the platform's motion here" in lines[0]
    assert "does not determine" not in lines[1]
