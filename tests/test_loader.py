"""Tests of gcasing.model.loader: the YAML format, its schema, and every error path."""

from __future__ import annotations

import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from gcasing.errors import (
    BranchError,
    DescriptionError,
    GcasingError,
    InvalidValueError,
    MissingFieldError,
    UnknownJointTypeError,
    UnknownKeyError,
)
from gcasing.io import inputs
from gcasing.model.loader import expand, load, load_text
from gcasing.model.robot import JointType
from gcasing.model.source import MAX_BRANCHES, MAX_CHAIN_JOINTS, MAX_LEGS, schema

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"


def test_3upu_loads_with_its_declared_parameters() -> None:
    robot = load(ROOT / "robots" / "3-upu.yaml")
    assert robot.task == ("x", "y", "z")
    assert robot.units == "m" and robot.length_scale == 0.3
    np.testing.assert_allclose(robot.home, [0, 0, 0.35, 0, 0, 0])
    assert [j.name for j in robot.actuated_joints()] == ["P1", "P2", "P3"]
    for i, leg in enumerate(robot.legs):
        base_u, prismatic, platform_u = leg.joints
        assert (base_u.type, prismatic.type, platform_u.type) == (
            JointType.U,
            JointType.P,
            JointType.U,
        )
        angle = np.radians(120 * i)
        e = np.array([np.cos(angle), np.sin(angle), 0.0])
        np.testing.assert_allclose(base_u.point, 0.30 * e, atol=1e-12)
        np.testing.assert_allclose(platform_u.point, [0, 0, 0.35] + 0.15 * e, atol=1e-12)
        # Middle axes parallel, outer axes parallel and tangent to the base circle (Sec. V.A).
        np.testing.assert_allclose(base_u.axes[1], platform_u.axes[0], atol=1e-12)
        np.testing.assert_allclose(base_u.axes[0], platform_u.axes[1], atol=1e-12)
        np.testing.assert_allclose(base_u.axes[0], [-np.sin(angle), np.cos(angle), 0], atol=1e-12)
        # The prismatic joint runs along the leg.
        leg_direction = platform_u.point - base_u.point
        assert np.linalg.norm(np.cross(prismatic.axes[0], leg_direction)) < 1e-11


def test_every_axis_is_a_unit_vector() -> None:
    robot = load(ROOT / "docs" / "examples" / "3-rps-example.yaml")
    for joint in robot.joints():
        np.testing.assert_allclose(np.linalg.norm(joint.axes, axis=1), 1.0)


def test_schema_is_valid_and_accepts_every_robot_file() -> None:
    # The schema is that of the explicit form: parametric files are expanded first
    # (docs/parameters.md); the explicit copies of tests/data/explicit are read as they are.
    document = schema()
    jsonschema.Draft202012Validator.check_schema(document)
    for path in sorted((ROOT / "robots").glob("*.yaml")):
        jsonschema.validate(expand(path), document)
    for path in sorted((ROOT / "tests" / "data" / "explicit").glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(path.read_text(encoding="utf-8")), document)


@pytest.mark.parametrize(
    ("name", "error", "message"),
    [
        (
            "unknown-joint-type",
            UnknownJointTypeError,
            r"unknown-joint-type\.yaml:10: leg 'leg1', joint 'Q1', type: unknown joint type 'Q' "
            r"\(expected one of: R, P, H, C, U, S, Pa, SS\)",
        ),
        (
            "zero-axis",
            InvalidValueError,
            r"zero-axis\.yaml:9: leg 'leg1', joint 'P1', axis: must be non-zero, got \[0, 0, 0\]",
        ),
        (
            "nan-axis",
            InvalidValueError,
            r"nan-axis\.yaml:9: leg 'leg1', joint 'R1', axis: must be finite, got nan",
        ),
        (
            "missing-axis",
            MissingFieldError,
            r"missing-axis\.yaml:9: leg 'leg1', joint 'R1': missing field 'axis'",
        ),
        ("missing-source", MissingFieldError, r"missing-source\.yaml:1: missing field 'source'"),
        (
            "unknown-key",
            UnknownKeyError,
            r"unknown-key\.yaml:8: leg 'leg1', joits: unknown key 'joits' \(expected one of: ",
        ),
        (
            "key-not-for-type",
            UnknownKeyError,
            r"key-not-for-type\.yaml:9: leg 'leg1', joint 'P1', pitch: key 'pitch' does not apply "
            r"to a joint of type P",
        ),
        (
            "rod-does-not-reach",
            BranchError,
            r"rod-does-not-reach\.yaml:13: leg 'leg1', joint 'S1': branch 'rod1' does not reach "
            r"the platform: rod length 0\.3 m but its attachment is 0\.26925824 m",
        ),
        (
            "rod-not-last",
            BranchError,
            r"rod-not-last\.yaml:7: leg 'leg1': rod 'S1' must be the last joint of its branch",
        ),
        (
            "rod-rigid-end",
            BranchError,
            r"rod-rigid-end\.yaml:11: leg 'leg1', branch 'rod1': a branch ending with an SS rod",
        ),
        (
            "duplicate-joint",
            InvalidValueError,
            r"duplicate-joint\.yaml:13: leg 'leg2', joint 'P1': duplicate joint name 'P1'",
        ),
        ("bad-yaml", DescriptionError, r"bad-yaml\.yaml:10: not valid YAML: expected ','"),
        (
            "parallel-u-axes",
            InvalidValueError,
            r"parallel-u-axes\.yaml:9: leg 'leg1', joint 'U1', axes: the two axes of a U joint "
            r"must not be parallel",
        ),
        (
            "wrong-type",
            InvalidValueError,
            r"wrong-type\.yaml:9: leg 'leg1', joint 'P1', point, item #3: "
            r"expression 'a': undefined name 'a'",
        ),
        (
            "bad-units",
            InvalidValueError,
            r"bad-units\.yaml:4: units: invalid value 'inch' \(expected one of: m, mm\)",
        ),
    ],
)
def test_broken_files_give_one_line_errors(
    name: str, error: type[GcasingError], message: str
) -> None:
    with pytest.raises(error, match=message) as info:
        load(DATA / f"{name}.yaml")
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(str(DATA / f"{name}.yaml"))


def test_missing_file_is_reported() -> None:
    with pytest.raises(DescriptionError, match=r"no-such-robot\.yaml: no such robot file"):
        load(DATA / "no-such-robot.yaml")


def test_a_document_that_is_not_a_mapping_is_rejected() -> None:
    with pytest.raises(
        DescriptionError, match=r"<string>:1: a robot description is a YAML mapping"
    ):
        load_text("- just\n- a list\n")


def test_unsafe_yaml_tags_are_refused() -> None:
    with pytest.raises(DescriptionError, match="not valid YAML"):
        load_text("name: !!python/object/apply:os.system ['true']\n")


def test_leg_attachment_and_branches_do_not_mix() -> None:
    text = (DATA / "rod-does-not-reach.yaml").read_text(encoding="utf-8")
    text = text.replace("    branches:", "    attachment: [0, 0, 0]\n    branches:")
    with pytest.raises(InvalidValueError, match=r"'attachment' belongs to each branch"):
        load_text(text)


def test_rod_length_is_derived_when_omitted() -> None:
    text = (DATA / "rod-does-not-reach.yaml").read_text(encoding="utf-8")
    robot = load_text(text.replace(", length: 0.3", ""))
    (rod,) = robot.legs[0].branches[0].joints
    assert rod.type is JointType.SS and rod.length is None
    assert robot.legs[0].branches[0].spherical_end


def test_docs_example_file_is_the_one_in_the_page() -> None:
    page = (ROOT / "docs" / "robot-format.md").read_text(encoding="utf-8")
    block = re.search(r"```yaml\n(.*?)```", page, re.DOTALL)
    assert block is not None
    example = (ROOT / "docs" / "examples" / "3-rps-example.yaml").read_text(encoding="utf-8")
    assert block.group(1) == example


def test_error_lines_shown_in_the_docs_are_what_the_loader_prints() -> None:
    page = (ROOT / "docs" / "robot-format.md").read_text(encoding="utf-8")
    block = re.search(r"```text\n(.*?)```", page, re.DOTALL)
    assert block is not None
    for line in block.group(1).splitlines():
        file = line.split(":", 1)[0]
        with pytest.raises(DescriptionError) as info:
            load(ROOT / file)
        assert str(info.value).replace(str(ROOT) + "/", "") == line


# --- numbers: finite and bounded where they enter ----------------------------------------

NUMBERS = """\
name: numbers
source: tests
units: m
task: [z]
home: {z: 0.25}
length_scale: 0.3
legs:
  - name: L1
    joints:
      - {name: p1, type: P, axis: [0, 0, 1], point: [0, 0, 0], actuated: true}
      - {name: h1, type: H, axis: [0, 0, 1], point: [0, 0, 0], pitch: 0.01}
    branches:
      - name: rod
        joints:
          - {name: s1, type: SS, point: [0.1, 0, 0], length: 0.1}
        attachment: [0.1, 0, -0.15]
"""


def test_the_numbers_file_loads() -> None:
    robot = load_text(NUMBERS)
    assert robot.length_scale == 0.3 and robot.legs[0].joints[1].pitch == 0.01


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("length_scale: 0.3", "length_scale: .inf", r":6: length_scale: must be finite, got inf"),
        ("length_scale: 0.3", "length_scale: .nan", r":6: length_scale: must be finite, got nan"),
        ("length_scale: 0.3", "length_scale: 0", r":6: length_scale: 0 is less than or equal"),
        ("pitch: 0.01", "pitch: .nan", r":11: leg 'L1', joint 'h1', pitch: must be finite"),
        ("length: 0.1", "length: .nan", r":15: leg 'L1', branch 'rod', joint 's1', length: must"),
        ("length: 0.1", "length: -0.1", r":15: .* length: -0\.1 is less than or equal to"),
        (
            "axis: [0, 0, 1], point: [0, 0, 0], actuated",
            "axis: [1e308, 1e308, 1e308], point: [0, 0, 0], actuated",
            r":10: leg 'L1', joint 'p1', axis: 1e\+308 is larger in magnitude than 1e\+09",
        ),
        (
            "point: [0.1, 0, 0]",
            "point: [1e308, 0, 0]",
            r":15: leg 'L1', branch 'rod', joint 's1', point: 1e\+308 is larger in magnitude",
        ),
        ("home: {z: 0.25}", "home: {z: 1e308}", r":5: home, z: 1e\+308 is larger in magnitude"),
        ("home: {z: 0.25}", "home: {z: -.inf}", r":5: home, z: must be finite, got -inf"),
        (
            "attachment: [0.1, 0, -0.15]",
            "attachment: [0.1, .nan, -0.15]",
            r":16: leg 'L1', branch 'rod', attachment: must be finite, got nan",
        ),
    ],
)
def test_non_finite_and_huge_numbers_are_refused_where_they_enter(
    old: str, new: str, message: str
) -> None:
    assert old in NUMBERS
    with pytest.raises(InvalidValueError, match=r"^robot\.yaml" + message) as info:
        load_text(NUMBERS.replace(old, new, 1), file="robot.yaml")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("workspace: {z: [.nan, 0.4, 3]}", "workspace.z.0: must be finite, got nan"),
        ("workspace: {z: [0.3, 1e300, 3]}", "workspace.z.1: 1e+300 is larger in magnitude"),
        ("poses: [{z: 0.3}, {z: .inf}]", "poses.1.z: must be finite, got inf"),
        ("workspace: {z: [0.3, 0.4, 3]}\ntolerance: .nan", "tolerance: must be finite, got nan"),
    ],
)
def test_design_file_numbers_go_through_the_one_number_check(
    tmp_path: Path, line: str, message: str
) -> None:
    from gcasing.model.design import read_design

    design = tmp_path / "design.yaml"
    design.write_text(f"robot: {ROOT / 'robots' / '3-upu.yaml'}\n{line}\n", encoding="utf-8")
    with pytest.raises(DescriptionError) as info, inputs.rooted(ROOT):  # the robot's path
        read_design(design)
    # its line, since issue #23: the line the value is written on
    assert str(info.value).startswith(f"{design}:{1 + line.count(chr(10)) + 1}: {message}")


# --- limits on the size of a description ---------------------------------------------------

HEAD = "name: big\nsource: tests\nunits: m\ntask: [z]\nlegs:\n"


def slider_leg(i: int, joints: int = 1) -> str:
    """A leg of ``joints`` sliders along z (its first actuated), as YAML lines."""
    lines = [f"  - name: L{i}\n    joints:\n"]
    lines += [
        f"      - {{name: p{i}_{k}, type: P, axis: [0, 0, 1], point: [0, 0, {k}]}}\n"
        for k in range(joints)
    ]
    return "".join(lines) + "    attachment: [0, 0, 0]\n"


def test_a_description_at_the_limits_loads() -> None:
    robot = load_text(HEAD + "".join(slider_leg(i) for i in range(MAX_LEGS)))
    assert len(robot.legs) == MAX_LEGS
    robot = load_text(HEAD + slider_leg(0, MAX_CHAIN_JOINTS))
    assert len(robot.joints()) == MAX_CHAIN_JOINTS


def branched_leg(branches: int, shared: int, own: int) -> str:
    lines = ["  - name: L\n    joints:\n"]
    lines += [
        f"      - {{name: s{k}, type: R, axis: [0, 0, 1], point: [0, 0, 0]}}\n"
        for k in range(shared)
    ]
    lines.append("    branches:\n")
    for b in range(branches):
        lines.append(f"      - name: b{b}\n        attachment: [0, 0, 0]\n        joints:\n")
        lines += [
            f"          - {{name: j{b}_{k}, type: R, axis: [1, 0, 0], point: [0, 0, 0]}}\n"
            for k in range(own)
        ]
    return "".join(lines)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            HEAD + "".join(slider_leg(i) for i in range(MAX_LEGS + 1)),
            r":262: too many legs: 65 or more, at most 64$",
        ),
        (
            HEAD + slider_leg(0, MAX_CHAIN_JOINTS + 1),
            r":40: too many joints in one chain: 33 or more, at most 32$",
        ),
        (
            HEAD + "".join(slider_leg(i, 31) for i in range(17)),
            r":568: too many joints: 513 or more, at most 512$",
        ),
        (
            HEAD + branched_leg(MAX_BRANCHES + 1, 0, 1),
            r":73: too many branches in one leg: 17 or more, at most 16$",
        ),
        # Each chain is short, but the shared joints and a branch's make 33.
        (
            HEAD + branched_leg(1, 20, 13),
            r":29: leg 'L', branch 'b0': too many joints in one chain: 33, at most 32$",
        ),
        # A list given by an alias: counted once expanded.
        (
            HEAD.replace("legs:\n", "defs: &many [" + ", ".join(["{name: L}"] * 70) + "]\n")
            + "legs: *many\n",
            r":5: too many legs: 70, at most 64$",  # where the 65th is written
        ),
        (
            HEAD.replace("legs:\n", "defs: &many [" + ", ".join(["{name: j}"] * 33) + "]\n")
            + "legs: [{name: L, branches: [{name: b, attachment: [0, 0, 0], joints: *many}]}]\n",
            r":5: too many joints in one chain: 33, at most 32$",
        ),
    ],
)
def test_too_many_legs_branches_or_joints_is_one_line(text: str, message: str) -> None:
    with pytest.raises(DescriptionError, match=r"^big\.yaml" + message):
        load_text(text, file="big.yaml")


def maximal_files() -> dict[str, tuple[str, str]]:
    """Files just under the 8 MiB read limit: (text, the end of the error line)."""
    from gcasing.io.inputs import MAX_FILE_BYTES

    # About 60 000 legs. Composing its YAML took 12 s and 600 MB before the node limit
    # refused it; the count stops at the 65th leg as the file is parsed.
    parts, size, i = [HEAD], len(HEAD), 0
    while size + len(leg := slider_leg(i)) <= MAX_FILE_BYTES:
        parts.append(leg)
        size, i = size + len(leg), i + 1
    legs = "".join(parts)
    # One leg and four million numbers: 40 s and 1.5 GB before the node count was made
    # on the parse events, before the node graph is composed.
    dense = HEAD + slider_leg(0) + "notes: [" + "0," * ((MAX_FILE_BYTES - 300) // 2) + "0]\n"
    return {
        "legs": (legs, ":262: too many legs: 65 or more, at most 64"),
        "numbers": (dense, ":10: more than 1000000 YAML nodes"),
    }


@pytest.mark.parametrize("kind", ["legs", "numbers"])
def test_a_maximal_file_is_refused_within_memory_and_time(tmp_path: Path, kind: str) -> None:
    # In a subprocess under a 3 GB address-space limit.
    import resource
    import subprocess
    import sys

    from gcasing.io.inputs import MAX_FILE_BYTES

    text, end = maximal_files()[kind]
    big = tmp_path / "big.yaml"
    big.write_text(text, encoding="utf-8")
    assert MAX_FILE_BYTES - 1000 < big.stat().st_size <= MAX_FILE_BYTES

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (3 * 1024**3, 3 * 1024**3))

    done = subprocess.run(
        [sys.executable, "-c", "from gcasing.cli import app; app()", "check", str(big)],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=limit,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == f"gcasing: {big}{end}"


def test_overrides_of_a_file_without_parameters_are_refused(tmp_path: Path) -> None:
    # The keyword of parametric files (#13); a description without a parameters block
    # has nothing to set, and an empty mapping sets nothing.
    robot = tmp_path / "3-upu.yaml"
    explicit = ROOT / "tests" / "data" / "explicit" / "3-upu.yaml"
    robot.write_text(explicit.read_text(encoding="utf-8"))
    assert load(robot, overrides={}).name == load(robot).name
    with pytest.raises(
        DescriptionError,
        match=r"3-upu\.yaml:1: cannot set 'a': the description has no 'parameters' block$",
    ):
        load(robot, overrides={"a": 0.3})
    with pytest.raises(
        DescriptionError,
        match=r"^<string>:1: cannot set 'b': the description has no 'parameters' block$",
    ):
        load_text(robot.read_text(encoding="utf-8"), overrides={"b": 0.1})
