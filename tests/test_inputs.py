"""One YAML reader for robot, design and pose files (gcasing.io.inputs): YAML 1.2 numbers,
duplicate keys, alias bombs and deep nesting, each a one-line error with exit code 2.

The hostile files are generated here, not stored."""

from __future__ import annotations

import time

import pytest
from typer.testing import CliRunner

from gcasing.errors import DescriptionError
from gcasing.io import yaml_reader
from gcasing.model.loader import load_text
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
    assert yaml_reader.load(f"x: {text}\n", "f.yaml") == {"x": value}


def test_strings_and_yaml_11_numbers_are_unchanged() -> None:
    data = yaml_reader.load("a: 0.3\nb: 12\nc: e3\nd: 1e\ne: '1e-3'\nf: .inf\n", "f.yaml")
    assert data == {"a": 0.3, "b": 12, "c": "e3", "d": "1e", "e": "1e-3", "f": float("inf")}


def test_yaml_11_only_scalars_are_read_as_yaml_12_core_does() -> None:
    # PyYAML's YAML 1.1 reads these as 3, 90, 8, True, False and a date.
    text = "a: 0_3\nb: 1:30\nc: 010\nd: yes\ne: off\nf: 2024-01-01\ng: 0o10\nh: 0x1F\ni: TRUE\n"
    assert yaml_reader.load(text, "f.yaml") == {
        "a": "0_3",
        "b": "1:30",
        "c": 10,
        "d": "yes",
        "e": "off",
        "f": "2024-01-01",
        "g": 8,
        "h": 31,
        "i": True,
    }


def test_a_robot_file_may_write_its_numbers_in_scientific_notation() -> None:
    explicit = ROBOTS_DIR.parent / "tests" / "data" / "explicit" / "3-upu.yaml"
    text = explicit.read_text(encoding="utf-8").replace("length_scale: 0.3", "length_scale: 3e-1")
    assert "3e-1" in text
    assert load_text(text, file=str(UPU), base_dir=UPU.parent).length_scale == 0.3
    # A parametric file's parameters are YAML numbers too (docs/parameters.md).
    text = UPU.read_text(encoding="utf-8").replace("a: {value: 0.30,", "a: {value: 3e-1,")
    assert "3e-1" in text
    assert load_text(text, file=str(UPU), base_dir=UPU.parent).length_scale == 0.3


def test_a_key_given_twice_is_refused_with_its_line() -> None:
    with pytest.raises(DescriptionError, match=r"^f\.yaml:3: key 'axis' given twice"):
        yaml_reader.load("joint:\n  axis: [1, 0, 0]\n  axis: [0, 1, 0]\n", "f.yaml")


def test_an_alias_bomb_fails_fast() -> None:
    start = time.perf_counter()
    with pytest.raises(DescriptionError, match="more than 1000000 YAML nodes"):
        yaml_reader.load(billion_laughs(), "bomb.yaml")
    assert time.perf_counter() - start < 10.0
    # Aliases used a few times are fine (and constructed as one shared object).
    data = yaml_reader.load("a: &p [1, 2, 3]\nb: *p\nc: *p\n", "ok.yaml")
    assert data["b"] is data["c"] and data["a"] == [1, 2, 3]


def test_deep_nesting_is_one_line() -> None:
    with pytest.raises(DescriptionError, match="nested"):
        yaml_reader.load("[" * 1000 + "]" * 1000, "deep.yaml")
    with pytest.raises(DescriptionError, match=f"nested deeper than {yaml_reader.MAX_DEPTH}"):
        yaml_reader.load("[" * 150 + "]" * 150, "deep.yaml")
