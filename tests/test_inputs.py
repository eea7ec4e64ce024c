"""One YAML reader for robot, design and pose files (gcasing.inputs): YAML 1.2 numbers,
duplicate keys, alias bombs and deep nesting, each a one-line error with exit code 2.

The hostile files are generated here, not stored."""

from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcasing import inputs
from gcasing.cli import app
from gcasing.errors import DescriptionError
from gcasing.loader import load_text
from tests.robotfiles import ROBOTS_DIR

runner = CliRunner()
UPU = ROBOTS_DIR / "3-upu.yaml"


def billion_laughs(levels: int = 9) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels + 1):
        refs = ", ".join([f"*a{k - 1}"] * 10)
        lines.append(f"a{k}: &a{k} [{refs}]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("text", "value"),
    [("3e-1", 0.3), ("1E+3", 1000.0), ("-2.5e-2", -0.025), (".5e1", 5.0), ("1e308", 1e308)],
)
def test_scientific_notation_is_a_number(text: str, value: float) -> None:
    assert inputs.load(f"x: {text}\n", "f.yaml") == {"x": value}


def test_strings_and_yaml_11_numbers_are_unchanged() -> None:
    data = inputs.load("a: 0.3\nb: 12\nc: e3\nd: 1e\ne: '1e-3'\nf: .inf\n", "f.yaml")
    assert data == {"a": 0.3, "b": 12, "c": "e3", "d": "1e", "e": "1e-3", "f": float("inf")}


def test_a_robot_file_may_write_its_numbers_in_scientific_notation() -> None:
    text = UPU.read_text(encoding="utf-8").replace("length_scale: 0.3", "length_scale: 3e-1")
    assert "3e-1" in text
    assert load_text(text, file=str(UPU), base_dir=UPU.parent).length_scale == 0.3


def test_a_key_given_twice_is_refused_with_its_line() -> None:
    with pytest.raises(DescriptionError, match=r"^f\.yaml:3: key 'axis' given twice"):
        inputs.load("joint:\n  axis: [1, 0, 0]\n  axis: [0, 1, 0]\n", "f.yaml")


def test_an_alias_bomb_fails_fast() -> None:
    start = time.perf_counter()
    with pytest.raises(DescriptionError, match="more than 1000000 YAML nodes"):
        inputs.load(billion_laughs(), "bomb.yaml")
    assert time.perf_counter() - start < 10.0
    # Aliases used a few times are fine (and constructed as one shared object).
    data = inputs.load("a: &p [1, 2, 3]\nb: *p\nc: *p\n", "ok.yaml")
    assert data["b"] is data["c"] and data["a"] == [1, 2, 3]


def test_deep_nesting_is_one_line() -> None:
    with pytest.raises(DescriptionError, match="nested"):
        inputs.load("[" * 1000 + "]" * 1000, "deep.yaml")
    with pytest.raises(DescriptionError, match=f"nested deeper than {inputs.MAX_DEPTH}"):
        inputs.load("[" * 150 + "]" * 150, "deep.yaml")


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("bomb", billion_laughs(), "more than 1000000 YAML nodes"),
        ("deep", "[" * 1000 + "]" * 1000, "nested"),
        ("twice", "gcasing: 1\nname: a\nname: b\n", "key 'name' given twice"),
    ],
)
def test_hostile_files_exit_2_with_one_line(
    tmp_path: Path, name: str, text: str, message: str
) -> None:
    robot = tmp_path / f"{name}.yaml"
    robot.write_text(text, encoding="utf-8")
    poses = tmp_path / f"{name}-poses.yaml"
    poses.write_text(text, encoding="utf-8")
    design = tmp_path / f"{name}-design.yaml"
    design.write_text(text, encoding="utf-8")
    for args in (
        ["check", str(robot)],
        ["check", str(UPU), "--poses", str(poses)],
        ["gate", str(design)],
    ):
        result = runner.invoke(app, args)
        assert result.exit_code == 2, (args, result.stdout, result.stderr)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], (args, result.stderr)
        assert "Traceback" not in result.stderr


def test_an_alias_bomb_stays_within_memory_and_time(tmp_path: Path) -> None:
    # In a subprocess under a 3 GB address-space limit (the bomb used to take check past
    # 2 GB in 30 s): it fails with exit 2 within seconds.
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(billion_laughs(), encoding="utf-8")
    code = "from gcasing.cli import app; app()"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (3 * 1024**3, 3 * 1024**3))

    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", code, "check", str(bomb)],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=limit,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert "more than 1000000 YAML nodes" in done.stderr
    assert time.perf_counter() - start < 30.0


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ("/dev/zero", "larger than 8 MiB: not a robot file gcasing reads"),
        (".", "is a directory, not a robot file"),
        (sys.executable, "not UTF-8 text"),
        ("no-such.yaml", "no such robot file"),
    ],
)
def test_unreadable_robot_files_are_one_line(path: str, message: str) -> None:
    # /dev/zero used to grow check to 11 GB; a binary file named UnicodeDecodeError.
    start = time.perf_counter()
    result = runner.invoke(app, ["check", path])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert time.perf_counter() - start < 10.0


def test_a_pose_file_is_read_bounded(tmp_path: Path) -> None:
    result = runner.invoke(app, ["check", str(UPU), "--poses", "/dev/zero"])
    assert result.exit_code == 2
    # Read a line at a time: /dev/zero has no line end within the 1 MiB a line may hold.
    assert result.stderr.strip().endswith("a line longer than 1024 KiB: not a pose file")
    binary = tmp_path / "poses.csv"
    binary.write_bytes(b"x,y,z\n\xff\xfe\n")
    result = runner.invoke(app, ["check", str(UPU), "--poses", str(binary)])
    assert result.exit_code == 2
    assert "not UTF-8 text (byte 6): not a pose file" in result.stderr
