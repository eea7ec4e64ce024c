"""Files from a pull request (issue #23, items 3, 4 and 6): the paths written in a design,
sweep, mechanism or robot file stay inside its folder's tree (or ``--root``) and name
regular files; numbers a float cannot hold, counts that are not whole and lengths the
analysis cannot resolve are bad input naming the file, line and key; schema validation
stops after a few errors. The hostile files are generated here, not stored."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from typer.testing import CliRunner

from gcasing import schemas
from gcasing.cli import app
from gcasing.errors import DescriptionError, InvalidValueError, RefusedPathError
from gcasing.io import inputs
from gcasing.model.design import read_design
from gcasing.model.loader import load_text
from gcasing.model.mechanism import read_mechanism
from gcasing.model.sweep_file import read_sweep

ROOT = Path(__file__).resolve().parent.parent
UPU = ROOT / "tests" / "data" / "explicit" / "3-upu.yaml"  # no parameters: scaled below
FIVEBAR = ROOT / "docs" / "examples" / "5bar_linkage"
SECRET = "gcasing-secret-3f9a1c"

runner = CliRunner()


def run(*args: object) -> tuple[int, str, str]:
    result = runner.invoke(app, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def one_line(*args: object) -> str:
    """The one stderr line of a run refused as bad input (exit 2)."""
    code, out, err = run(*args)
    assert code == 2, (out, err)
    (line,) = err.strip().splitlines()
    assert line.startswith("gcasing: ") and "Traceback" not in err
    return line


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """A repository: ``ci/`` for the design files, the robot at its top."""
    shutil.copy(UPU, tmp_path / "upu.yaml")
    (tmp_path / "ci").mkdir()
    return tmp_path


def design(folder: Path, body: str, name: str = "gate.yaml") -> Path:
    path = folder / name
    path.write_text(body, encoding="utf-8")
    return path


POSE = "poses: [{x: 0, y: 0, z: 0.35}]\n"


# --- item 3: paths stay inside ----------------------------------------------------------


def test_an_absolute_robot_path_is_refused_even_inside_the_folder(repo: Path) -> None:
    path = design(repo, f"robot: {repo / 'upu.yaml'}\n{POSE}")  # it exists, in the tree
    line = one_line("gate", path)
    assert f"{path}:1: robot: '{repo / 'upu.yaml'}' is an absolute path" in line
    # --root makes an absolute path inside the root acceptable, and nothing else
    assert run("gate", path, "--root", repo)[0] == 0
    assert "leads out of" in one_line("gate", path, "--root", repo / "ci")


def test_dot_dot_out_of_the_folder_is_refused_and_root_allows_a_parent(repo: Path) -> None:
    path = design(repo / "ci", f"robot: ../upu.yaml\n{POSE}")
    line = one_line("gate", path)
    assert f"{path}:1: robot: '../upu.yaml' leads out of the folder '{repo / 'ci'}'" in line
    assert "--root DIR" in line
    code, out, err = run("gate", path, "--root", repo)
    assert (code, err) == (0, "") and "1 poses" in out
    # inside the tree, '..' that comes back is fine
    (repo / "ci" / "sub").mkdir()
    shutil.copy(UPU, repo / "ci" / "upu.yaml")
    inner = design(repo / "ci", f"robot: sub/../upu.yaml\n{POSE}", "inner.yaml")
    assert run("gate", inner)[0] == 0


def test_a_link_inside_the_tree_leading_out_is_refused(repo: Path) -> None:
    (repo / "ci" / "robot.yaml").symlink_to(repo / "upu.yaml")
    path = design(repo / "ci", f"robot: robot.yaml\n{POSE}")
    assert "robot: 'robot.yaml' leads out of the folder" in one_line("gate", path)
    assert run("gate", path, "--root", repo)[0] == 0  # where it leads is inside the root


def test_proc_self_environ_is_refused_and_never_printed(
    repo: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("GCASING_TEST_SECRET", SECRET)
    shutil.copy(UPU, repo / "ci" / "upu.yaml")
    absolute = design(repo / "ci", "robot: upu.yaml\nposes_file: /proc/self/environ\n")
    line = one_line("gate", absolute)
    assert "poses_file: '/proc/self/environ' is an absolute path" in line
    # reached by '..' under --root /: a file of /proc, refused before it is opened
    up = "../" * len(repo.parts) + "proc/self/environ"
    dotted = design(repo / "ci", f"robot: upu.yaml\nposes_file: {up}\n", "dotted.yaml")
    for args in (["gate", absolute, "--root", "/"], ["gate", dotted, "--root", "/"]):
        code, out, err = run(*args)
        assert code == 2 and SECRET not in out + err
        assert "is a special file (/proc/" in err and len(err.splitlines()) == 1


def test_a_fifo_is_refused_without_blocking(repo: Path) -> None:
    shutil.copy(UPU, repo / "ci" / "upu.yaml")
    os.mkfifo(repo / "ci" / "poses.csv")  # no writer: opening it would block
    path = design(repo / "ci", "robot: upu.yaml\nposes_file: poses.csv\n")
    command = [sys.executable, "-c", "from gcasing.cli import app; app()", "gate", str(path)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(command, capture_output=True, text=True, timeout=60, env=env)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().endswith("poses_file: 'poses.csv' is a FIFO, not a regular file")


def test_a_directory_or_device_is_refused(repo: Path) -> None:
    (repo / "ci" / "dir.csv").mkdir()
    shutil.copy(UPU, repo / "ci" / "upu.yaml")
    path = design(repo / "ci", "robot: upu.yaml\nposes_file: dir.csv\n")
    assert one_line("gate", path).endswith("'dir.csv' is a directory, not a regular file")
    with (
        pytest.raises(RefusedPathError, match=r"is a special file \(/dev/null\)"),
        inputs.rooted("/"),
    ):
        inputs.referenced("../" * 40 + "dev/null", file=path, key="poses_file", line=None)


def test_sweep_mechanism_and_urdf_leg_paths_pass_the_same_check(repo: Path) -> None:
    sweep = design(
        repo / "ci",
        "robot: ../upu.yaml\nparameters: {a: [0.2, 0.3, 2]}\n" + POSE,
        "sweep.yaml",
    )
    with pytest.raises(RefusedPathError, match=r"sweep\.yaml:1: robot: '\.\./upu\.yaml' leads"):
        read_sweep(sweep)
    with inputs.rooted(repo):
        assert read_sweep(sweep).robot == repo / "ci" / "../upu.yaml"
    shutil.copytree(FIVEBAR, repo / "5bar")
    for text, key in (
        ("urdf: /etc/robot.urdf\n", "urdf"),
        ("urdf: robot.urdf\nloops: ../../x.yaml\n", "loops"),
    ):
        mechanism = design(repo / "5bar", text, "m.yaml")
        with pytest.raises(RefusedPathError, match=rf"m\.yaml:\d: {key}: "):
            read_mechanism(mechanism)
    robot = yaml.safe_load((ROOT / "tests" / "data" / "urdf-unknown-link.yaml").read_text())
    robot["legs"][0]["urdf"]["file"] = "../elsewhere/chain.urdf"
    with pytest.raises(RefusedPathError, match=r"urdf, file: URDF '\.\./elsewhere/chain\.urdf'"):
        load_text(yaml.safe_dump(robot), file=str(repo / "r.yaml"), base_dir=repo)


# --- item 4: numbers --------------------------------------------------------------------


@pytest.mark.parametrize("digits", [309, 5001])
def test_huge_integers_are_bad_input_naming_line_and_key(repo: Path, digits: int) -> None:
    huge = "9" * digits
    path = design(repo, f"robot: upu.yaml\nposes:\n  - {{x: 0, y: 0, z: {huge}}}\n")
    line = one_line("gate", path)
    assert line.startswith(f"gcasing: {path}:3: poses.0.z: integer 999")
    assert f"({digits} digits): too large" in line and len(line) < 300
    text = UPU.read_text(encoding="utf-8").replace("length_scale: 0.3", f"length_scale: {huge}")
    with pytest.raises(
        DescriptionError, match=rf"r\.yaml:\d+: length_scale: integer 9+… \({digits}"
    ):
        load_text(text, file="r.yaml")
    poses = repo / "poses.yaml"
    poses.write_text(f"- {{x: 0, y: 0, z: -{huge}}}\n", encoding="utf-8")
    line = one_line("check", repo / "upu.yaml", "--poses", poses)
    assert "poses.yaml:1: 0.z: integer -999" in line and len(line) < 300


@pytest.mark.parametrize("digits", [309, 5001])
def test_a_huge_number_in_a_csv_pose_file_is_one_short_invalid_row(
    repo: Path, digits: int
) -> None:
    poses = repo / "poses.csv"
    poses.write_text(f"x,y,z\n0,0,{'9' * digits}\n0,0,0.35\n", encoding="utf-8")
    code, out, err = run("check", repo / "upu.yaml", "--poses", poses, "--format", "json")
    assert code == 1 and "Traceback" not in err
    rows = yaml.safe_load(out)["results"]
    assert [r["status"] for r in rows] == ["invalid", "assembled"]
    assert "poses.csv:2" in rows[0]["message"] and len(rows[0]["message"]) < 300


def test_number_refuses_a_python_int_a_float_cannot_hold() -> None:
    with pytest.raises(ValueError, match=r"^z: 10{38}… is larger"):
        inputs.number(10**400, "z")
    with pytest.raises(ValueError, match=r"^z: an integer of about 5000 digits is larger"):
        inputs.number(10**5000, "z")  # too long for str()


@pytest.mark.parametrize(("count", "poses"), [("3", 3), ("3.0", 3), ("1e1", 10)])
def test_whole_counts_are_counts(repo: Path, count: str, poses: int) -> None:
    path = design(repo, f"robot: upu.yaml\nworkspace:\n  z: [0.3, 0.4, {count}]\n")
    code, out, err = run("gate", path, "--format", "json")
    assert (code, err) == (0, "")
    assert yaml.safe_load(out)["summary"]["poses"] == poses


def test_a_count_that_is_not_whole_names_the_line_and_key(repo: Path) -> None:
    path = design(repo, "robot: upu.yaml\nworkspace:\n  z: [0.3, 0.4, 3.5]\n")
    line = one_line("gate", path)
    assert line == f"gcasing: {path}:3: workspace.z.2: a count is a whole number, got 3.5"
    assert "range" not in line


def test_sweep_counts_accept_whole_numbers_and_name_the_key(repo: Path) -> None:
    body = (
        "robot: upu.yaml\nworkspace: {{z: [0.3, 0.4, {ws}]}}\nparameters: {{a: [0.2, 0.4, {n}]}}\n"
    )
    sweep = design(repo, body.format(ws="2.0", n="1e1"), "sweep.yaml")
    spec = read_sweep(sweep)
    assert len(spec) == 10 and spec.workspace.size() == 2
    sweep.write_text(body.format(ws="2", n="3.5"), encoding="utf-8")
    with pytest.raises(DescriptionError) as info:
        read_sweep(sweep)
    assert str(info.value) == f"{sweep}:3: parameters.a.2: a count is a whole number, got 3.5"
    sweep.write_text(body.format(ws="2", n="3") + "sample: {method: lhs, count: 4.0, seed: 1e0}\n")
    sweep.write_text(
        "robot: upu.yaml\nworkspace: {z: [0.3, 0.4, 2]}\nparameters: {a: [0.2, 0.4]}\n"
        "sample: {method: lhs, count: 4.0, seed: 1e0}\n"
    )
    assert len(read_sweep(sweep)) == 4


def scaled(factor: float) -> str:
    """The explicit 3-UPU with every length multiplied by ``factor``."""
    data: dict[str, Any] = yaml.safe_load(UPU.read_text(encoding="utf-8"))
    data["home"] = {k: v * factor for k, v in data["home"].items()}
    data["length_scale"] *= factor
    for leg in data["legs"]:
        leg["attachment"] = [x * factor for x in leg["attachment"]]
        for joint in leg["joints"]:
            joint["point"] = [x * factor for x in joint["point"]]
    return yaml.safe_dump(data)


@pytest.mark.parametrize("factor", [1e-200, 1e-9, 1e6])
def test_lengths_the_analysis_cannot_resolve_are_refused_at_load(factor: float) -> None:
    with pytest.raises(InvalidValueError, match=r"length_scale: .* the analysis holds for a"):
        load_text(scaled(factor), file="tiny.yaml")
    text = scaled(factor).replace("length_scale:", "# length_scale:")  # the geometry's own
    with pytest.raises(
        InvalidValueError, match=r"legs: joints and attachments up to [0-9.e+-]+ m"
    ):
        load_text(text, file="tiny.yaml")


@pytest.mark.parametrize("factor", [1e-5, 1e3])
def test_lengths_inside_the_range_give_the_same_verdict(tmp_path: Path, factor: float) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(scaled(factor), encoding="utf-8")
    code, out, err = run("check", path, "--format", "json")
    assert (code, err) == (0, "")  # home regular, as at factor 1 (no overflow warning)
    (result,) = yaml.safe_load(out)["results"]
    assert result["kind"] == "none" and result["sigma_ratio"] == pytest.approx(0.1741, abs=1e-4)


# --- item 6: bounded work before the first error ----------------------------------------


@pytest.fixture
def counted_errors(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """How many schema errors the validator was asked for, per validation."""
    pulled: list[int] = []
    original = jsonschema.Draft202012Validator.iter_errors

    def counting(self: Any, instance: Any) -> Any:
        pulled.append(0)
        for error in original(self, instance):
            pulled[-1] += 1
            yield error

    monkeypatch.setattr(jsonschema.Draft202012Validator, "iter_errors", counting)
    return pulled


def test_a_design_with_an_error_in_every_item_stops_after_a_few(
    repo: Path, counted_errors: list[int]
) -> None:
    items = "".join(f"  k{i}: [a, b, c]\n" for i in range(5000))  # 15 000 errors
    path = design(repo, f"robot: upu.yaml\nworkspace:\n{items}")
    with pytest.raises(DescriptionError) as info:
        read_design(path)
    assert str(info.value) == f"{path}:3: workspace.k0.0: 'a' is not of type 'number'"
    assert counted_errors == [schemas.MAX_ERRORS]


def test_a_robot_with_an_error_in_every_item_stops_after_a_few(
    counted_errors: list[int],
) -> None:
    text = UPU.read_text(encoding="utf-8").replace(
        "task: [x, y, z]", "task: [" + ", ".join(f"q{i}" for i in range(5000)) + "]"
    )
    with pytest.raises(InvalidValueError, match=r"task, item #1: invalid value 'q0'"):
        load_text(text, file="r.yaml")
    assert counted_errors == [schemas.MAX_ERRORS]


def test_a_loop_sidecar_linked_out_of_the_urdfs_folder_is_refused(tmp_path: Path) -> None:
    shutil.copytree(FIVEBAR, tmp_path / "5bar")
    sidecar = tmp_path / "5bar" / "robot.yaml"
    sidecar.unlink()
    sidecar.symlink_to(FIVEBAR / "robot.yaml")  # the same text, outside the folder
    line = one_line("check", tmp_path / "5bar" / "robot.urdf")
    assert "robot.urdf: loop sidecar: 'robot.yaml' leads out of the folder" in line
    assert run("check", tmp_path / "5bar" / "robot.urdf", "--root", FIVEBAR)[0] == 0


def test_a_workspace_coordinate_the_robot_lacks_names_the_line_not_a_range(repo: Path) -> None:
    path = design(repo, "robot: upu.yaml\nworkspace:\n  z: [0.3, 0.4, 2]\n  q: [0, 1, 1e1]\n")
    line = one_line("gate", path)
    assert line.startswith(f"gcasing: {path}:4: workspace.q: 'q' is not a task coordinate")
    assert "range" not in line and "1e1" not in line and "10" not in line


@pytest.mark.parametrize("value", ["urdf/\udc80x.urdf", "a\x00b.urdf"])
def test_a_path_no_file_system_can_name_is_one_refusal(value: str) -> None:
    """A lone surrogate (a YAML escape "\\udc80") or a NUL in a path is refused by the
    resolver before the file system sees it (resolving it raised UnicodeEncodeError,
    found by tests/test_mutation.py)."""
    from gcasing.errors import RefusedPathError
    from gcasing.io.inputs import referenced

    with pytest.raises(RefusedPathError, match="not a path"):
        referenced(value, file="tests/data/x.yaml", key="file")
