"""Tests of the command line (typer.testing.CliRunner): outputs parsed, exit codes asserted."""

from __future__ import annotations

import csv
import io
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.errors import DescriptionError

ROOT = Path(__file__).resolve().parent.parent
UPU = str(ROOT / "robots" / "3-upu.yaml")
SMG = str(ROOT / "robots" / "mcgill-smg.yaml")
DATA = Path(__file__).resolve().parent / "data"
runner = CliRunner()


def run(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.stdout, result.stderr


def run_json(*args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    code, out, _ = run(*args, "--format", "json")
    return code, json.loads(out)


# --- help ---------------------------------------------------------------------------------


def test_help_lists_the_commands() -> None:
    code, out, _ = run("--help")
    assert code == 0
    for command in ("check", "scan", "explain", "gate", "sweep", "version"):
        assert command in out
    assert "singularities of parallel manipulators" in out


@pytest.mark.parametrize(
    ("command", "options"),
    [
        ("check", ["--pose", "--poses", "--actuators", "--format", "--margin", "--measure"]),
        ("scan", ["--range", "--poses", "--out", "--plot", "--format", "--margin", "--progress"]),
        ("explain", ["--pose", "--actuators"]),
        ("gate", ["--format"]),
        ("sweep", ["--out", "--plot", "--plot-parameters", "--format", "--workers", "--cluster"]),
    ],
)
def test_every_subcommand_has_complete_help(command: str, options: list[str]) -> None:
    code, out, _ = run(command, "--help")
    assert code == 0
    for option in [*options, "--debug"]:
        assert option in out, option


def test_version_prints_the_installed_version() -> None:
    from importlib.metadata import version

    code, out, _ = run("version")
    assert code == 0 and out.strip() == f"gcasing {version('gcasing')}"


def test_unknown_command_or_option_is_a_usage_error() -> None:
    assert run("no-such-command")[0] == 2
    assert run("check", UPU, "--no-such-option")[0] == 2


def test_cli_import_loads_no_heavy_module() -> None:
    code = (
        "import sys, gcasing.cli; "
        "heavy = [m for m in ('pinocchio', 'yourdfpy', 'matplotlib', 'trimesh', 'numpy') "
        "if m in sys.modules]; print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.parametrize(("given", "expected"), [(None, "1"), ("3", "3")])
def test_cli_runs_one_blas_thread_unless_told(given: str | None, expected: str) -> None:
    """The command line asks OpenBLAS (and OpenMP, MKL) for one thread before numpy is
    imported, unless the user set the variable: with --workers, threads oversubscribe
    the cores (docs/performance.md, "BLAS threads")."""
    code = (
        "import os, gcasing.cli, numpy; "
        "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])"
    )
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = given
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.split() == [expected, expected]


_RUN_AND_LIST_PINOCCHIO = (
    "import sys\n"
    "from gcasing.cli import app\n"
    "try:\n"
    "    app(sys.argv[1:], standalone_mode=False)\n"
    "finally:\n"
    "    print('pinocchio' in sys.modules, file=sys.stderr)\n"
)


@pytest.mark.parametrize(
    ("args", "loaded"),
    [
        (["check", UPU], "False"),
        (["scan", UPU, "--range", "x=-0.02:0.02:3", "--range", "z=0.3:0.4:3"], "False"),
        (["check", SMG, "--format", "json"], "False"),
        (
            [
                *("check", str(DATA / "pinocchio" / "closed_chain.xml")),
                *("--base", "left-hip-pitch", "--platform", "left-tarsus"),
            ],
            "True",
        ),
    ],
    ids=["check", "scan", "check-json", "closed-loop"],
)
def test_robot_files_run_without_pinocchio(args: list[str], loaded: str) -> None:
    """Robot files are solved by gcasing's own tree (gcasing.kinematics.tree); Pinocchio is
    imported only by the closed-loop file path, which still works."""
    out = subprocess.run(
        [sys.executable, "-c", _RUN_AND_LIST_PINOCCHIO, *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip()
    assert out.stderr.strip().splitlines()[-1] == loaded


# --- check --------------------------------------------------------------------------------


def test_check_json_holds_the_documented_keys() -> None:
    code, doc = run_json("check", UPU, "--pose", "0,0,0.35")
    assert code == 0
    for key in ("robot", "file", "tolerance", "results", "summary"):
        assert key in doc
    (result,) = doc["results"]
    for key in (
        "task",
        "status",
        "kind",
        "class",
        "equivalent_classes",
        "det",
        "sigma_ratio",
        "conditions",
        "case",
        "lines",
    ):
        assert key in result, key
    assert result["task"] == {"x": 0.0, "y": 0.0, "z": 0.35}
    assert (result["status"], result["kind"], result["class"]) == ("assembled", "none", "I")
    assert set(result["conditions"]) == {"actuation", "constraint"}
    assert len(result["lines"]) == 6
    for line in result["lines"]:
        assert line["type"] in ("force", "couple", "screw")
        assert len(line["direction"]) == 3
        assert line["leg"] in ("leg1", "leg2", "leg3")
        if line["type"] == "force":
            assert len(line["point"]) == 3


def test_constraint_singular_pose_exits_1_and_says_constraint() -> None:
    code, doc = run_json("check", UPU, "--pose", "0.02,-0.01,0")
    assert code == 1
    (result,) = doc["results"]
    assert result["kind"] == "constraint"
    assert "Fig. 1 (e)" in result["case"]
    words = [t["words"] for t in result["uncontrolled"]]
    assert any(w.startswith("rotation about") for w in words)
    code, out, _ = run("check", UPU, "--pose", "0.02,-0.01,0")
    assert code == 1 and "constraint" in out and "FAIL" in out


def test_home_pose_is_the_default_and_margin_gates_it() -> None:
    code, doc = run_json("check", UPU)
    assert code == 0 and doc["results"][0]["task"] == {"x": 0.0, "y": 0.0, "z": 0.35}
    sigma = doc["results"][0]["sigma_ratio"]
    assert run("check", UPU, "--margin", str(sigma * 0.9))[0] == 0
    assert run("check", UPU, "--margin", str(sigma * 1.1))[0] == 1


def test_named_poses_pose_files_and_actuators() -> None:
    code, doc = run_json(
        "check", UPU, "--pose", "z=0.3", "--poses", str(ROOT / "docs/examples/3-upu-poses.csv")
    )
    assert code == 1  # the file's last pose is singular
    kinds = [r["kind"] for r in doc["results"]]
    assert kinds == ["none", "none", "none", "constraint"]
    assert doc["results"][0]["task"] == {"x": 0.0, "y": 0.0, "z": 0.3}
    code, doc = run_json("check", UPU, "--actuators", "0.01,0.01,0.01")
    assert code == 0
    (result,) = doc["results"]
    assert result["actuators"] == {"P1": 0.01, "P2": 0.01, "P3": 0.01}
    assert result["task"]["z"] > 0.35  # longer legs lift the platform


def test_bad_poses_are_reported_on_their_rows(tmp_path: Path) -> None:
    poses = tmp_path / "poses.csv"
    poses.write_text("x,y,z\n0,0,0\n0,oops,0\n0.5,0,0\n0.01,0,0\n", encoding="utf-8")
    delta = str(ROOT / "robots" / "delta-linear.yaml")
    code, doc = run_json("check", delta, "--poses", str(poses))
    assert code == 1
    statuses = [r["status"] for r in doc["results"]]
    assert statuses == ["assembled", "invalid", "unreachable", "assembled"]
    assert doc["results"][1]["message"] == f"{poses}:3, y: 'oops' is not a decimal number"
    # Delta-linear poses are closed-form (gcasing.kinematics.legs): the message names the leg.
    assert "leg 'leg2' does not reach this pose" in doc["results"][2]["message"]


def test_yaml_pose_file(tmp_path: Path) -> None:
    poses = tmp_path / "poses.yaml"
    poses.write_text("- {x: 0.01, z: 0.3}\n- {z: 0.32}\n- {w: 1}\n", encoding="utf-8")
    code, doc = run_json("check", UPU, "--poses", str(poses))
    assert code == 1
    assert [r["status"] for r in doc["results"]] == ["assembled", "assembled", "invalid"]


def test_several_robots_in_one_call() -> None:
    code, out, _ = run("check", UPU, SMG, "--format", "json")
    assert code == 0
    documents = json.loads(out)
    assert [d["robot"] for d in documents] == ["3-UPU (Tsai)", "McGill SMG"]


def test_github_annotations_for_failing_poses() -> None:
    code, out, _ = run(
        "check", UPU, "--pose", "0,0,0.35", "--pose", "0.02,-0.01,0", "--format", "github"
    )
    assert code == 1
    lines = out.strip().splitlines()
    assert len([line for line in lines if line.startswith("::error file=")]) == 1
    assert "constraint" in lines[0] and lines[-1].startswith("::notice ")


# --- errors -------------------------------------------------------------------------------


def test_broken_robot_file_is_one_line_and_exit_2() -> None:
    broken = str(DATA / "zero-axis.yaml")
    code, out, err = run("check", broken)
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0
    assert re.search(r"zero-axis\.yaml:9: leg 'leg1', joint 'P1', axis: must be non-zero", err)
    assert "Traceback" not in err


def test_debug_shows_the_exception() -> None:
    result = runner.invoke(app, ["check", str(DATA / "zero-axis.yaml"), "--debug"])
    assert isinstance(result.exception, DescriptionError)


def test_missing_file_and_bad_options_exit_2(tmp_path: Path) -> None:
    assert run("check", str(tmp_path / "none.yaml"))[0] == 2
    assert run("check", UPU, "--format", "csv")[0] == 2
    assert run("scan", UPU, "--range", "x=0:1")[0] == 2
    assert run("scan", UPU, "--range", "q=0:1:3")[0] == 2
    assert run("scan", UPU)[0] == 2
    assert run("scan", UPU, "--range", "x=0:0.1:3", "--plot", str(tmp_path / "p.png"))[0] == 2
    assert run("scan", UPU, "--range", "x=0:0.1:3", "--out", str(tmp_path / "p.txt"))[0] == 2
    assert not (tmp_path / "p.png").exists() and not (tmp_path / "p.txt").exists()
    missing = tmp_path / "absent" / "scan.csv"
    code, _, err = run("scan", UPU, "--range", "x=0:0.1:3", "--out", str(missing))
    assert code == 2 and "does not exist" in err and len(err.strip().splitlines()) == 1
    assert run("check", UPU, "--poses", str(tmp_path / "absent.csv"))[0] == 2


# --- scan ---------------------------------------------------------------------------------


def test_scan_writes_rows_in_grid_order_and_a_map(tmp_path: Path) -> None:
    out, plot = tmp_path / "scan.csv", tmp_path / "map.png"
    code, stdout, _ = run(
        "scan", SMG, "--range", "x=0.15:0.3:4", "--range", "y=0.25:0.35:3",
        "--out", str(out), "--plot", str(plot), "--no-progress",
    )  # fmt: skip
    assert code == 0, stdout  # regular poses on both sides of the Eq. (18) curve (x ~ 0.24)
    rows = list(csv.DictReader(io.StringIO(out.read_text(encoding="utf-8"))))
    assert len(rows) == 12
    got = [v for r in rows[:4] for v in (float(r["x"]), float(r["y"]))]
    assert got == pytest.approx([0.15, 0.25, 0.15, 0.3, 0.15, 0.35, 0.2, 0.25])
    assert {"det", "sigma_ratio", "planes", "planes_unit", "class", "kind"} <= set(rows[0])
    signs = {float(r["det"]) > 0 for r in rows if r["det"]}
    assert signs == {True, False}
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "12 poses" in stdout


def test_scan_json_and_summary(tmp_path: Path) -> None:
    code, doc = run_json("scan", UPU, "--range", "z=0.3:0.4:3")
    assert code == 0
    assert doc["summary"]["poses"] == 3 and doc["summary"]["by_kind"] == {"none": 3}
    out = tmp_path / "scan.json"
    assert run("scan", UPU, "--range", "z=0.3:0.4:3", "--out", str(out))[0] == 0
    assert len(json.loads(out.read_text(encoding="utf-8"))["results"]) == 3


def test_scan_csv_on_stdout() -> None:
    code, out, _ = run("scan", UPU, "--range", "x=-0.02:0.02:2", "--format", "csv")
    assert code == 0
    assert len(list(csv.DictReader(io.StringIO(out)))) == 2


# --- explain and gate ---------------------------------------------------------------------


def test_explain_shows_screws_points_monomials_and_equations() -> None:
    code, out, _ = run("explain", SMG, "--pose", "0.1,0.3,0.1,0")
    assert code == 0
    for text in (
        "Joint screws",
        "Wrenches applied by each leg",
        "GCA points",
        "superbracket [ab, cb, de, fe, gh, ih], Eq. (13)",
        "vanishing monomials",
        "repeats a point",
        "planes, Eq. (18)",
        "Class II",
        "assembly accuracy: ",
    ):
        assert text in out, text


def test_explain_on_the_singular_set_says_the_assembly_was_refined(tmp_path: Path) -> None:
    # Without its declared translational motion the 3-UPU's rotations are unknowns of
    # the closure, which has a singular root on the constraint cylinder.
    shipped = ROOT / "robots" / "3-upu.yaml"
    text = shipped.read_text(encoding="utf-8")
    undeclared = tmp_path / "3-upu.yaml"
    undeclared.write_text(text.replace("\nmotion: translational", "\n", 1), encoding="utf-8")
    code, out, _ = run("explain", str(undeclared), "--pose", "0,0.3,0.35")
    assert code == 1
    assert "refined to a singular root, closure null space +1" in out
    assert "Inverse Jacobian: 6 rows, rank 5" in out
    assert "Verdict: constraint" in out
    # Declared, the pose fixes the assembly (closed-form legs): a regular root.
    code, out, _ = run("explain", str(shipped), "--pose", "0,0.3,0.35")
    assert code == 1
    assert "(Newton)" in out and "singular root" not in out
    assert "Verdict: constraint" in out


def test_gate_passes_and_fails_by_margin(tmp_path: Path) -> None:
    design = ROOT / "docs" / "examples" / "gate.yaml"
    # its robot is ../../robots/3-upu.yaml: outside its folder, inside the repository
    assert run("gate", str(design))[0] == 2
    assert run("gate", str(design), "--root", str(ROOT))[0] == 0
    strict = tmp_path / "strict.yaml"
    strict.write_text(
        design.read_text(encoding="utf-8")
        .replace("../../robots", str(ROOT / "robots"))
        .replace("margin: 0.05", "margin: 0.5"),
        encoding="utf-8",
    )
    code, out, _ = run("gate", str(strict), "--format", "github", "--root", str(ROOT))
    assert code == 1 and "::error" in out


def test_gate_streams_its_pose_file_and_reports_a_bad_row_on_its_row(tmp_path: Path) -> None:
    (tmp_path / "poses.csv").write_text("x,y,z\n0,0,0.35\n0,0,nan\n0.01,0,0.33\n")
    design = tmp_path / "design.yaml"
    shutil.copy(UPU, tmp_path)  # the paths in a design file stay inside its folder
    design.write_text("robot: 3-upu.yaml\nposes_file: poses.csv\n")
    code, out, err = run("gate", str(design), "--format", "json")
    assert code == 1 and err == ""
    rows = json.loads(out)["results"]
    assert [r["status"] for r in rows] == ["assembled", "invalid", "assembled"]
    assert "poses.csv:3" in rows[1]["message"] and "nan" in rows[1]["message"]
    assert rows[2]["task"] == {"x": 0.01, "y": 0.0, "z": 0.33}


def test_gate_rejects_a_bad_design(tmp_path: Path) -> None:
    design = tmp_path / "design.yaml"
    design.write_text("robot: x.yaml\nmargin: -1\n", encoding="utf-8")
    code, _, err = run("gate", str(design))
    assert code == 2 and "design.yaml" in err
    design.write_text("robot: x.yaml\nworkspace: {x: [0, 1, 2]}\nmargn: 1\n", encoding="utf-8")
    code, _, err = run("gate", str(design))
    assert code == 2 and "margn" in err


# --- every command shown in the docs runs as shown ----------------------------------------


def documented_commands() -> list[tuple[str, str, int]]:
    out = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = page.read_text(encoding="utf-8")
        for block in re.findall(r"```bash\n(.*?)```", text, re.DOTALL):
            for line in block.splitlines():
                if line.startswith("gcasing "):
                    command, _, comment = line.partition("#")
                    expected = re.search(r"exits (\d)", comment)
                    out.append(
                        (page.name, command.strip(), int(expected.group(1)) if expected else 0)
                    )
    return out


@pytest.mark.parametrize(("page", "command", "expected"), documented_commands())
def test_documented_command_runs_as_shown(
    page: str, command: str, expected: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("robots", "docs"):  # copies: a link would lead out of --root .
        shutil.copytree(ROOT / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    args = shlex.split(command)[1:]
    result = runner.invoke(app, args)
    assert result.exit_code == expected, (page, command, result.stdout, result.stderr)
    if "--format" in args and args[args.index("--format") + 1] == "json":
        json.loads(result.stdout)


@pytest.mark.parametrize("option", ["--margin", "--tolerance"])
@pytest.mark.parametrize("value", ["nan", "inf"])
def test_a_non_finite_margin_or_tolerance_is_bad_input(option: str, value: str) -> None:
    # A NaN margin used to be ignored (exit 0), an infinite tolerance made every pose a
    # rank-0 leg singularity.
    code, _, err = run("check", str(ROOT / "robots" / "3-upu.yaml"), option, value)
    assert code == 2
    assert f"Invalid value for '{option}': must be a finite number, got {value}" in err


def test_a_design_with_a_nan_margin_is_bad_input(tmp_path: Path) -> None:
    robot = shutil.copy(UPU, tmp_path)  # the paths in a design file stay inside its folder
    design = tmp_path / "design.yaml"
    design.write_text(
        f"robot: {Path(robot).name}\nworkspace: {{z: [0.3, 0.4, 3]}}\nmargin: .nan\n",
        encoding="utf-8",
    )
    code, _, err = run("gate", str(design))
    assert code == 2
    assert err.strip().endswith("margin: must be finite, got nan")
    assert len(err.strip().splitlines()) == 1
