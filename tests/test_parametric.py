"""Parametric descriptions (docs/parameters.md): the six symmetric robots of ``robots/``
written from their sources' parameters equal their explicit files, overrides equal an
independent construction, and every error is one line naming file, line and value.

References
----------
- ``tests/data/explicit/*.yaml``: the explicit files the parametric ones replaced, kept
  unchanged; their numbers are the header formulas to 12 significant digits.
- ``tests/oracles.py``: independent closed forms (``upu_description``, singular tilts of
  the 3-RPS, the Gough–Stewart's leg-line determinant, the Orthoglide's parallel
  singularity) giving singular poses.

Tolerance
---------
``SAME = 1e-11`` on det, σ-ratio and unit conditions between a parametric file and its
explicit copy: the explicit numbers are rounded to 12 significant digits (a relative
error up to 5e-12 on a number like 0.1xx), which moves these dimensionless measures by
the same order; measured, the largest difference over the poses below is 6.5e-12 (the
3-UPU in its base plane; 2e-12 at its regular poses). An
override against the oracle's description (no rounding on either side) is held to
``EXACT = 1e-12``.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.errors import DescriptionError, GcasingError, InvalidValueError, UnknownKeyError
from gcasing.io import yaml_reader
from gcasing.model import expressions, parametric
from gcasing.model.expressions import ExpressionError, evaluate
from gcasing.model.loader import expand, load, load_text
from gcasing.model.source import MAX_LEGS
from gcasing.verdict.analysis import Analyzer, PoseResult
from tests import oracles

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "robots"
EXPLICIT = ROOT / "tests" / "data" / "explicit"
PARAMETRIC = ["3-upu", "3-rps", "3-prs", "delta-linear", "gough-stewart", "orthoglide"]
SAME = 1e-11
EXACT = 1e-12

runner = CliRunner()


def test_every_explicit_copy_has_its_parametric_file() -> None:
    assert sorted(p.stem for p in EXPLICIT.glob("*.yaml")) == sorted(PARAMETRIC)
    for name in PARAMETRIC:
        text = (ROBOTS / f"{name}.yaml").read_text(encoding="utf-8")
        assert "parameters:" in text and "repeat:" in text, name


# --- the six robots: geometry -----------------------------------------------------------


def _same_to_printed_digits(ours: Any, theirs: Any, path: tuple[Any, ...] = ()) -> None:
    """``ours`` (expanded, full precision) printed to 12 significant digits is ``theirs``."""
    if isinstance(theirs, dict):
        assert isinstance(ours, dict) and set(ours) == set(theirs), (path, ours, theirs)
        for key in theirs:
            _same_to_printed_digits(ours[key], theirs[key], (*path, key))
    elif isinstance(theirs, list):
        assert isinstance(ours, list) and len(ours) == len(theirs), (path, ours, theirs)
        for k, (a, b) in enumerate(zip(ours, theirs, strict=True)):
            _same_to_printed_digits(a, b, (*path, k))
    elif isinstance(theirs, int | float) and not isinstance(theirs, bool):
        if theirs == 0:
            assert abs(ours) <= 1e-15, (path, ours)  # a structural zero, to rounding
        else:
            assert float(f"{ours:.12g}") == theirs, (path, ours, theirs)
    else:
        assert ours == theirs, (path, ours, theirs)


@pytest.mark.parametrize("name", PARAMETRIC)
def test_parametric_file_prints_as_the_explicit_one(name: str) -> None:
    explicit = yaml_reader.load((EXPLICIT / f"{name}.yaml").read_text(encoding="utf-8"), name)
    _same_to_printed_digits(expand(ROBOTS / f"{name}.yaml"), explicit)


def test_the_comparison_sees_a_difference_in_the_twelfth_digit() -> None:
    explicit = yaml_reader.load((EXPLICIT / "3-upu.yaml").read_text(encoding="utf-8"), "3-upu")
    ours = expand(ROBOTS / "3-upu.yaml", overrides={"h": 0.35 + 5e-12})
    with pytest.raises(AssertionError):
        _same_to_printed_digits(ours, explicit)


# --- the six robots: verdicts -----------------------------------------------------------


def _poses(name: str) -> list[dict[str, float]]:
    """Regular and singular poses of each robot (singular ones from tests/oracles.py)."""
    rng = np.random.default_rng(131)
    if name == "3-upu":
        theta, z = rng.uniform(0, 2 * np.pi), rng.uniform(0.2, 0.5)
        radius = oracles.upu_cylinder_radius(0.30, 0.15)  # constraint singular (Sec. V.A)
        return [
            {"x": 0.03, "y": -0.02, "z": 0.31},
            {"x": 0.1, "y": 0.05, "z": 0.2},
            {"x": radius * np.cos(theta), "y": radius * np.sin(theta), "z": z},
            {"x": 0.02, "y": 0.01, "z": 0.0},  # base plane: actuation and constraint
        ]
    if name == "3-rps":
        tilt = oracles.rps_singular_tilt(0.4, 0.7)
        return [
            {"z": 0.38, "rx": 0.1, "ry": -0.05},
            {"z": 0.4, "rx": tilt * np.cos(0.7), "ry": tilt * np.sin(0.7)},
        ]
    if name == "3-prs":
        return [{"z": 0.28, "rx": 0.1, "ry": 0.05}, {"z": 0.33, "rx": -0.2, "ry": 0.1}]
    if name == "delta-linear":
        return [{"x": 0.03, "y": -0.04, "z": 0.02}, {"x": -0.05, "y": 0.03, "z": 0.04}]
    if name == "gough-stewart":
        return [
            {"x": 0.02, "y": -0.01, "z": 0.52, "rx": 0.05, "ry": -0.1, "rz": 0.2},
            {"x": 0, "y": 0, "z": 0.45, "rx": 0, "ry": 0, "rz": np.pi / 2},  # Fichter 1986
        ]
    direction = oracles.unit(-np.ones(3) / np.sqrt(3) + 0.3 * rng.normal(size=3))
    s = oracles.orthoglide_singular_distance(direction, 0.3)  # links coplanar
    on = s * direction
    return [
        {"x": 0.05, "y": -0.03, "z": 0.02},
        {"x": float(on[0]), "y": float(on[1]), "z": float(on[2])},
    ]


def _assert_same_verdict(ours: PoseResult, theirs: PoseResult, tol: float) -> None:
    info = (ours.task, ours.kind, theirs.kind, ours.det, theirs.det)
    assert ours.status == theirs.status == "assembled", info
    assert (ours.kind, ours.klass) == (theirs.kind, theirs.klass), info
    assert ours.classification is not None and theirs.classification is not None
    assert ours.classification.equivalent_classes == theirs.classification.equivalent_classes
    assert (ours.det is None) == (theirs.det is None), info
    if ours.det is not None and theirs.det is not None:
        assert abs(ours.det - theirs.det) <= tol, info
    assert ours.sigma_ratio is not None and theirs.sigma_ratio is not None
    assert abs(ours.sigma_ratio - theirs.sigma_ratio) <= tol, info
    a, b = ours.conditions(), theirs.conditions()
    assert set(a) == set(b), info
    for key in a:
        assert abs(a[key][1] - b[key][1]) <= tol, (key, a[key], b[key], info)


@pytest.mark.parametrize("name", PARAMETRIC)
def test_parametric_file_gives_the_explicit_verdicts(name: str) -> None:
    ours = Analyzer(load(ROBOTS / f"{name}.yaml"))
    theirs = Analyzer(load(EXPLICIT / f"{name}.yaml"))
    kinds = set()
    for task in [ours.robot.home_task(), *_poses(name)]:
        a, b = ours.at_task(task), theirs.at_task(task)
        _assert_same_verdict(a, b, SAME)
        kinds.add(a.kind)
    assert "none" in kinds
    if name in ("3-upu", "3-rps", "gough-stewart", "orthoglide"):
        assert kinds - {"none"}, kinds  # a singular pose was among them


# --- overrides against an independent construction ---------------------------------------


@pytest.mark.parametrize(("a", "b", "h"), [(0.40, 0.10, 0.30), (0.22, 0.34, 0.28)])
def test_upu_overrides_equal_the_oracle_description(a: float, b: float, h: float) -> None:
    ours = load(ROBOTS / "3-upu.yaml", overrides={"a": a, "b": b, "h": h})
    oracle = oracles.upu_description(a, b, h)
    oracle["length_scale"] = a  # the file's (its base radius); the oracle takes max(a, b)
    theirs = load_text(yaml.safe_dump(oracle), file="oracle.yaml")
    for mine, other in zip(ours.joints(), theirs.joints(), strict=True):
        assert mine.name == other.name
        np.testing.assert_allclose(mine.point, other.point, atol=1e-15)
        np.testing.assert_allclose(mine.axes, other.axes, atol=1e-15)
    mine_analyzer, other_analyzer = Analyzer(ours), Analyzer(theirs)
    radius = oracles.upu_cylinder_radius(a, b)
    tasks = [{"x": 0.02, "y": 0.01, "z": h - 0.03}, {"x": radius, "y": 0.0, "z": h}]
    for task in tasks:
        _assert_same_verdict(mine_analyzer.at_task(task), other_analyzer.at_task(task), EXACT)
    assert mine_analyzer.at_task(tasks[1]).kind == "constraint"


def test_a_degree_parameter_is_converted_to_radians() -> None:
    robot = load(ROBOTS / "gough-stewart.yaml", overrides={"ab": 20})
    angle = math.radians(-20)
    np.testing.assert_allclose(
        robot.legs[0].joints[0].point,
        [0.5 * math.cos(angle), 0.5 * math.sin(angle), 0],
        atol=1e-15,
    )
    rotated = math.radians(120 + 20)  # leg 4 is leg 2 turned by 120 degrees
    np.testing.assert_allclose(
        robot.legs[3].joints[0].point,
        [0.5 * math.cos(rotated), 0.5 * math.sin(rotated), 0],
        atol=1e-15,
    )


def _check_json(*args: str) -> tuple[int, list[dict[str, Any]]]:
    result = runner.invoke(app, ["check", *args, "--format", "json"])
    assert result.exit_code in (0, 1), result.stderr
    return result.exit_code, json.loads(result.stdout)["results"]


def test_set_on_the_command_line_equals_the_oracle_file(tmp_path: Path) -> None:
    oracle = tmp_path / "oracle.yaml"
    oracle.write_text(yaml.safe_dump(oracles.upu_description(0.4, 0.1, 0.3)), encoding="utf-8")
    pose = ["--pose", "0.02,0.01,0.27", "--pose", "0.6,0,0.3"]
    upu = str(ROBOTS / "3-upu.yaml")
    ours = _check_json(upu, "--set", "a=0.4,b=0.1", "--set", "h=0.3", *pose)
    theirs = _check_json(str(oracle), *pose)
    assert ours[0] == theirs[0] == 1  # the second pose is on the cylinder of radius 0.6
    for mine, other in zip(ours[1], theirs[1], strict=True):
        assert (mine["kind"], mine["class"]) == (other["kind"], other["class"])
        assert mine["det"] == pytest.approx(other["det"], abs=EXACT)
        assert mine["sigma_ratio"] == pytest.approx(other["sigma_ratio"], abs=EXACT)


def test_scan_workers_use_the_overridden_robot(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Workers used to read the robot file again: they would scan the file's own design.
    monkeypatch.setattr("gcasing.engine.workers.PARALLEL_POSES", 10)
    oracle = tmp_path / "oracle.yaml"
    oracle.write_text(yaml.safe_dump(oracles.upu_description(0.4, 0.1, 0.3)), encoding="utf-8")
    grid = ["--range", "x=-0.1:0.1:6", "--range", "y=-0.1:0.1:6", "--range", "z=0.25:0.3:3"]
    rows = []
    for args in (
        [str(ROBOTS / "3-upu.yaml"), "--set", "a=0.4,b=0.1,h=0.3", "--workers", "2"],
        [str(oracle), "--workers", "1"],
    ):
        out = tmp_path / f"rows{len(rows)}.json"
        result = runner.invoke(app, ["scan", *args, *grid, "--out", str(out)])
        assert result.exit_code in (0, 1), result.stderr
        rows.append(json.loads(out.read_text(encoding="utf-8"))["results"])
    assert len(rows[0]) == len(rows[1]) == 108
    for mine, other in zip(*rows, strict=True):
        assert mine["det"] == pytest.approx(other["det"], abs=EXACT)


def test_a_design_file_sets_parameters(tmp_path: Path) -> None:
    design = tmp_path / "gate.yaml"
    robot = shutil.copy(ROBOTS / "3-upu.yaml", tmp_path)  # a design's paths stay inside
    body = f"robot: {Path(robot).name}\nposes: [{{x: 0.6, y: 0, z: 0.3}}]\n"
    design.write_text(body, encoding="utf-8")
    assert runner.invoke(app, ["gate", str(design)]).exit_code == 0
    design.write_text(body + "set: {a: 0.4, b: 0.1, h: 0.3}\n", encoding="utf-8")
    assert runner.invoke(app, ["gate", str(design)]).exit_code == 1  # on the cylinder
    result = runner.invoke(app, ["gate", str(design), "--set", "b=0.15"])
    assert result.exit_code == 0, result.stderr  # --set wins: radius 0.5


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--set", "b"], "--set 'b': expected NAME=VALUE"),
        (["--set", "b=x"], "--set b: 'x' is not a decimal number"),
        (["--set", "b=0.1,b=0.2"], "--set: 'b' given twice"),
        (["--set", "bb=0.1"], "cannot set 'bb': not a parameter of this file (did you mean 'b'?"),
    ],
)
def test_a_bad_set_is_one_line_and_exit_2(args: list[str], says: str) -> None:
    result = runner.invoke(app, ["check", str(ROBOTS / "3-upu.yaml"), *args])
    assert result.exit_code == 2
    assert result.stderr.count("\n") == 1 and says in result.stderr, result.stderr


def test_set_is_refused_for_closed_loop_files_and_explicit_files() -> None:
    loop = ROOT / "docs" / "examples" / "5bar_linkage" / "robot.urdf"
    result = runner.invoke(app, ["check", str(loop), "--set", "a=1"])
    assert result.exit_code == 2 and "closed-loop file" in result.stderr, result.stderr
    result = runner.invoke(app, ["explain", str(EXPLICIT / "3-upu.yaml"), "--set", "a=1"])
    assert result.exit_code == 2 and "no 'parameters' block" in result.stderr, result.stderr


# --- the format: patterns, define, errors ------------------------------------------------

BASE = """\
name: test
source: tests/test_parametric.py
units: m
task: [z]
parameters:
  a: 0.3
  h: {value: 0.35, unit: m}
define:
  A: [a, 0, 0]
home: {z: h}
legs:
  - repeat: {count: 3}
    legs:
      - name: "leg{i}"
        joints:
          - {name: "P{i}", type: P, point: A, axis: [0, 0, 1], actuated: true}
        attachment: [a, 0, 0]
"""


def test_a_pattern_rotates_about_its_axis_through_its_point() -> None:
    text = BASE.replace("{count: 3}", "{angles: [0, pi/2], axis: [0, 0, 2], point: [0.1, 0, 0]}")
    robot = load_text(text)
    np.testing.assert_allclose(robot.legs[1].joints[0].point, [0.1, 0.2, 0.0], atol=1e-15)
    # The attachment is in the platform frame, whose origin is on the world z axis.
    np.testing.assert_allclose(robot.legs[1].branches[0].attachment, [0.1, 0.2, 0], atol=1e-15)
    assert [leg.name for leg in robot.legs] == ["leg1", "leg2"]


def test_pattern_values_and_variables_in_names_and_expressions() -> None:
    text = BASE.replace(
        "{count: 3}", "{count: 2, step: 0, values: {side: [left, right], k: [2, 3]}}"
    )
    text = text.replace('"leg{i}"', '"leg_{side}{2*i + 1}"').replace("point: A,", "point: A * k,")
    robot = load_text(text)
    assert [leg.name for leg in robot.legs] == ["leg_left3", "leg_right5"]
    np.testing.assert_allclose(robot.legs[1].joints[0].point, [0.9, 0, 0])


def test_errors_in_a_pattern_copy_point_at_the_template_line() -> None:
    text = BASE.replace("point: A,", "point: A / (i - 2),")
    with pytest.raises(InvalidValueError) as info:
        load_text(text, file="r.yaml")
    assert str(info.value) == (
        "r.yaml:16: leg 'leg2', joint 'P2', point: expression 'A / (i - 2)': "
        "division by zero in A / (i - 2)"
    )


def test_a_loader_error_in_a_copy_names_the_copy_and_the_template_line() -> None:
    text = BASE.replace("axis: [0, 0, 1]", "axis: [0, 0, i - 3]")
    with pytest.raises(InvalidValueError, match=r"^r\.yaml:16: leg 'leg3', joint 'P3', axis: "):
        load_text(text, file="r.yaml")


@pytest.mark.parametrize(
    ("old", "new", "error", "message"),
    [
        ("point: A,", "point: B,", InvalidValueError, r":16: .*undefined name 'B'"),
        (
            "point: A,",
            "point: AA,",
            InvalidValueError,
            r"undefined name 'AA' \(did you mean 'A'\?\)",
        ),
        (
            "  A: [a, 0, 0]",
            "  A: [a, 0, 0]\n  a: 2",
            InvalidValueError,
            r":10: define, a: 'a' is defined twice",
        ),
        (
            "  A: [a, 0, 0]",
            "  A: [a, C, 0]\n  C: 1",
            InvalidValueError,
            r"undefined name 'C' \(it is defined later, at line 10",
        ),
        ("  A: [a, 0, 0]", "  A: A + 1", InvalidValueError, r"undefined name 'A'"),
        ("  A: [a, 0, 0]", "  A: [a, 0]", InvalidValueError, r"a vector has 3 components, got 2"),
        ("point: A,", "point: '[a, 0]',", InvalidValueError, r"a vector has 3 components, got 2"),
        ("point: A,", "point: a,", InvalidValueError, r"expected a vector, got a number"),
        (
            "home: {z: h}",
            "home: {z: A}",
            InvalidValueError,
            r":10: home, z: expression 'A': expected a number, got a vector",
        ),
        (
            "home: {z: h}",
            "home: {z: sqrt(-a)}",
            InvalidValueError,
            r"sqrt of a negative number, -0.3",
        ),
        (
            "home: {z: h}",
            "home: {z: 10**400}",
            InvalidValueError,
            r"10 \*\* 400 is larger in magnitude than 1e\+09",
        ),
        (
            "home: {z: h}",
            "home: {z: 9**9**9}",
            InvalidValueError,
            r"9 \*\* 9 \*\* 9 is larger in magnitude",
        ),
        (
            "home: {z: h}",
            "home: {z: a * 1e9 * 10}",
            InvalidValueError,
            r"a \* 1000000000.0 \* 10: 3000000000.0 is larger in magnitude than 1e\+09",
        ),
        ("  a: 0.3", "  a: 0.3 + 1", InvalidValueError, r"a parameter is a number"),
        ("  a: 0.3", "  a: {value: 0.3, unit: inch}", InvalidValueError, r"unknown unit 'inch'"),
        (
            "  a: 0.3",
            "  a: {value: 0.3, unit: mm}",
            InvalidValueError,
            r"unit 'mm' is not the file's unit of length 'm'",
        ),
        ("  a: 0.3", "  a: {value: 0.3, units: m}", UnknownKeyError, r"unknown key 'units'"),
        (
            "  a: 0.3",
            "  sin: 0.3\n  a: 0.3",
            InvalidValueError,
            r"'sin' is the name of a function",
        ),
        ("  a: 0.3", "  2a: 0.3\n  a: 0.3", InvalidValueError, r"'2a' is not a name"),
        (
            "  a: 0.3",
            "  i: 1\n  a: 0.3",
            InvalidValueError,
            r"the pattern variable 'i' would hide the parameter",
        ),
        (
            "{count: 3}",
            "{count: 1000000000}",
            InvalidValueError,
            r":12: .*too many legs: the pattern makes 1000000000 × 1 = 1000000000 legs",
        ),
        (
            "{count: 3}",
            "{count: 2.5}",
            InvalidValueError,
            r"a count is a positive integer, got 2.5",
        ),
        (
            "{count: 3}",
            "{count: 3, axis: [0, 0, 0]}",
            InvalidValueError,
            r"the rotation axis must be non-zero",
        ),
        (
            "{count: 3}",
            "{count: 3, stepp: 1}",
            UnknownKeyError,
            r"unknown key 'stepp' \(did you mean 'step'\?",
        ),
        (
            "{count: 3}",
            "{count: 2, values: {n: [x]}}",
            InvalidValueError,
            r"expected a list of 2 values",
        ),
        ("{count: 3}", "{step: 1}", InvalidValueError, r"missing field 'count' \(or 'angles'\)"),
        ('"leg{i}"', '"leg"', InvalidValueError, r"duplicate leg name 'leg'"),
        ('"leg{i}"', '"leg{i/2}"', InvalidValueError, r"\{i/2\} is not a whole number or a word"),
        ('"leg{i}"', '"leg{i"', InvalidValueError, r"unmatched brace"),
        ("point: A,", "point: A.x,", InvalidValueError, r"an attribute \(a\.b\) is not allowed"),
        (
            "point: A,",
            "point: \"__import__('os')\",",
            InvalidValueError,
            r"unknown function '__import__'",
        ),
        (
            "point: A,",
            "point: [atan2(1, 1), 0, 0],",
            InvalidValueError,
            r"quote an item that holds a comma",
        ),
    ],
)
def test_expression_and_pattern_errors_are_one_line(
    old: str, new: str, error: type[GcasingError], message: str
) -> None:
    assert old in BASE
    with pytest.raises(error, match=message) as info:
        load_text(BASE.replace(old, new, 1), file="r.yaml")
    assert "\n" not in str(info.value) and str(info.value).startswith("r.yaml:")


def test_patterns_are_bounded_before_they_are_expanded() -> None:
    many = BASE.replace("{count: 3}", f"{{count: {MAX_LEGS - 1}}}") + (
        "  - repeat: {count: 2}\n"
        "    legs:\n"
        '      - name: "more{i}"\n'
        "        joints:\n"
        '          - {name: "Q{i}", type: P, point: A, axis: [0, 0, 1], actuated: true}\n'
        "        attachment: [a, 0, 0]\n"
    )
    with pytest.raises(
        DescriptionError, match=r"r\.yaml:18: .*makes 2 × 1 = 2 legs, and at most 1"
    ):
        load_text(many, file="r.yaml")
    assert len(load_text(many.replace("{count: 2}", "{count: 1}")).legs) == MAX_LEGS


def test_overrides_are_checked() -> None:
    with pytest.raises(
        DescriptionError, match=r"r\.yaml:5: parameters: cannot set 'x': not a parameter"
    ):
        load_text(BASE, file="r.yaml", overrides={"x": 1.0})
    with pytest.raises(DescriptionError, match=r"cannot set 'a': must be finite"):
        load_text(BASE, file="r.yaml", overrides={"a": math.inf})
    explicit = (EXPLICIT / "3-rps.yaml").read_text(encoding="utf-8")
    with pytest.raises(
        DescriptionError, match=r"r\.yaml:1: cannot set 'a': the description has no 'parameters'"
    ):
        load_text(explicit, file="r.yaml", overrides={"a": 1.0})
    robot = load_text(BASE, overrides={"a": 0.2})
    np.testing.assert_allclose(robot.legs[0].joints[0].point, [0.2, 0, 0])


# --- the evaluator ------------------------------------------------------------------------


def test_vector_helpers_against_numpy() -> None:
    rng = np.random.default_rng(7)
    u, v, t = rng.normal(size=3), rng.normal(size=3), float(rng.uniform(-3, 3))
    names = {"u": u, "v": v, "t": t}
    np.testing.assert_allclose(evaluate("cross(u, v)", names), np.cross(u, v), rtol=1e-15)
    assert evaluate("dot(u, v)", names) == pytest.approx(float(u @ v), rel=1e-15)
    assert evaluate("norm(u)", names) == pytest.approx(float(np.linalg.norm(u)), rel=1e-15)
    np.testing.assert_allclose(evaluate("normalize(u)", names), u / np.linalg.norm(u))
    c, s = math.cos(t), math.sin(t)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    np.testing.assert_allclose(evaluate("rotz(t)", names), rz, atol=1e-15)
    np.testing.assert_allclose(evaluate("rotx(t)", names), rx, atol=1e-15)
    np.testing.assert_allclose(evaluate("roty(t)", names), ry, atol=1e-15)
    # rot(axis, angle) is Rodrigues' formula: R = I + s K + (1 - c) K² for unit axis k.
    k = u / np.linalg.norm(u)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    np.testing.assert_allclose(
        evaluate("rot(u, t) @ v", names), (np.eye(3) + s * K + (1 - c) * K @ K) @ v, atol=1e-14
    )
    assert evaluate("atan2(1, -1) + degrees(radians(30)) + [1, 2, 3][2]", {}) == pytest.approx(
        3 * math.pi / 4 + 30 + 3
    )
    assert evaluate("acos(dot(normalize(u), normalize(u)))", names) == 0.0  # rounding clamped


def _balanced(leaves: int) -> str:
    """A sum of ``leaves`` a's as a balanced tree: many terms, little depth."""
    return "a" if leaves == 1 else f"({_balanced(leaves // 2)}+{_balanced(leaves - leaves // 2)})"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1" + "+1" * 500, "longer than"),
        ("sin(" * 50 + "1" + ")" * 50, "nested deeper than 40 levels"),
        ("(" * 150 + "1" + ")" * 150 + "/0", "division by zero"),  # parentheses are no depth
        ("(" * 300 + "1" + ")" * 300, "too many nested parentheses"),
        (_balanced(128), "more than 200 terms"),
        ("1/0", "division by zero"),
        ("0 ** -1", "division by zero"),
        ("(-8) ** 0.5", "a negative number to a fractional power"),
        ("2 ** 30", "is larger in magnitude than 1e+09"),
        ("1e400", "overflows"),
        ("12345678901", "is larger in magnitude"),
        ("asin(1.5)", "asin(1.5): outside [-1, 1]"),
        ("normalize([0, 0, 0])", "normalize of a zero vector"),
        ("rotz(1) * [1, 0, 0]", "use @"),
        ("[1, 0, 0] * [1, 0, 0]", "use dot() or cross()"),
        ("[1, 0, 0] + 1", "cannot + a vector and a number"),
        ("[1, 0, 0] @ [1, 0, 0]", "@ takes a rotation"),
        ("cross(1, 2)", "expected a vector, got a number"),
        ("sqrt(1, 2)", "sqrt takes 1 argument"),
        ("sin", "'sin' is a function"),
        ("True", "True is not a number"),
        ("'text'", "'text' is not a number"),
        ("a if 1 else 2", "if/else is not allowed"),
        ("lambda: 1", "lambda is not allowed"),
        ("[1, 2, 3][5]", "a vector's index is 0, 1 or 2"),
        ("(1).real", "an attribute"),
        ("a", "undefined name 'a'"),
    ],
)
def test_evaluator_refuses_with_one_line(text: str, message: str) -> None:
    with pytest.raises(ExpressionError) as info:
        evaluate(text, {"aa": 1.0})
    assert message in str(info.value) and "\n" not in str(info.value)


def test_the_limits_are_those_documented() -> None:
    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    for module, name in (
        (expressions, "MAX_CHARS"),
        (expressions, "MAX_NODES"),
        (expressions, "MAX_DEPTH"),
        (parametric, "MAX_EXPRESSIONS"),
    ):
        value = getattr(module, name)
        spelled = "|".join({str(value), f"{value:,}".replace(",", " ")})
        pattern = rf"(?:{spelled})[^0-9`]{{1,40}}`{module.__name__}\.{name}`"
        assert re.search(pattern, page), name


def test_the_worked_example_is_the_shipped_3_upu() -> None:
    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    block = re.search(r"```yaml\n(.*?)```", page, re.DOTALL)
    assert block is not None
    text = (ROBOTS / "3-upu.yaml").read_text(encoding="utf-8")
    assert block.group(1) == text.split("gcasing: 1\n", 1)[1]


def test_error_lines_shown_in_the_docs_are_what_the_loader_prints() -> None:
    page = (ROOT / "docs" / "parameters.md").read_text(encoding="utf-8")
    block = re.search(r"```text\n(.*?)```", page, re.DOTALL)
    assert block is not None
    lines = block.group(1).splitlines()
    assert len(lines) == 3
    for line in lines:
        with pytest.raises(DescriptionError) as info:
            load(ROOT / line.split(":", 1)[0])
        assert str(info.value).replace(str(ROOT) + "/", "") == line


def test_a_variant_says_which_in_its_name() -> None:
    """With parameters set, the robot's name (every table's title, JSON's ``robot``)
    says which, so a variant's output is never taken for the file's."""
    assert load(ROBOTS / "3-upu.yaml").name == "3-UPU (Tsai)"
    assert load(ROBOTS / "3-upu.yaml", overrides={"b": 0.1, "a": 0.35}).name == (
        "3-UPU (Tsai) [b=0.1, a=0.35]"
    )
