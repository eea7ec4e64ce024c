"""The command line's handling of malformed input: poses, pose files, options, outputs.

Every case goes through the command line (CliRunner or a subprocess): its exit code,
exactly one line on stderr naming the value, option or file, and no traceback.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app

ROOT = Path(__file__).resolve().parent.parent
UPU = str(ROOT / "robots" / "3-upu.yaml")
SMG = str(ROOT / "robots" / "mcgill-smg.yaml")
DELTA = str(ROOT / "robots" / "delta-linear.yaml")  # (0.5, 0, 0) is out of its reach
runner = CliRunner()


def run(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, list(args))
    return result.exit_code, result.stdout, result.stderr


def one_line_error(*args: str) -> str:
    """Run a command that must fail with bad input; its one stderr line."""
    code, out, err = run(*args)
    assert code == 2, (args, out, err)
    assert out == "", out
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert lines[0].startswith("gcasing: ")
    return lines[0]


# --- a malformed pose is bad input ---------------------------------------------------------


@pytest.mark.parametrize(
    ("pose", "message"),
    [
        ("0.02,-0.01", "--pose '0.02,-0.01': 2 values for 3 coordinates (x, y, z)"),
        ("nan,0,0.3", "--pose 'nan,0,0.3', x: 'nan' is not a decimal number"),
        ("a,b,c", "--pose 'a,b,c', x: 'a' is not a decimal number"),
        ("x=0.01,x=0.02", "--pose 'x=0.01,x=0.02': x is given twice"),
        ("0_3,0,0.3", "--pose '0_3,0,0.3', x: '0_3' is not a decimal number"),
        ("0x1,0,0.3", "--pose '0x1,0,0.3', x: '0x1' is not a decimal number"),
        ("0,inf,0.3", "--pose '0,inf,0.3', y: 'inf' is not a decimal number"),
        ("1e308,0,0.3", "x: '1e308' is larger in magnitude than 1e+09"),
        ("0,,0.3", "--pose '0,,0.3': value 2 is empty"),
        ("", "--pose '': no values"),  # explain used to take it for the home pose
        ("w=1", "--pose 'w=1': unknown name 'w' (expected: x, y, z)"),
        ("x=0,0,0.3", "mix of positional and name=value items"),
    ],
)
def test_a_malformed_pose_exits_2_with_one_line(pose: str, message: str) -> None:
    # These used to exit 1 with the reason in a table row (0_3 was read as 3).
    assert message in one_line_error("check", UPU, "--pose", pose)
    assert message in one_line_error("explain", UPU, "--pose", pose)


def test_a_malformed_actuator_value_exits_2() -> None:
    line = one_line_error("check", UPU, "--actuators", "0.01,a,0.01")
    assert line == "gcasing: --actuators '0.01,a,0.01', P2: 'a' is not a decimal number"
    line = one_line_error("explain", UPU, "--actuators", "P1=0,P1=1")
    assert line == "gcasing: --actuators 'P1=0,P1=1': P1 is given twice"


def test_a_malformed_pose_of_the_second_robot_prints_nothing_of_the_first() -> None:
    # The pose fits the 3-UPU (three coordinates) but not the SMG (four): nothing is printed.
    line = one_line_error("check", UPU, SMG, "--pose", "0,0,0.3")
    assert "3 values for 4 coordinates (x, y, z, rz)" in line


@pytest.mark.parametrize("bound", ["0_3", "nan", "1e10", "0x10"])
def test_a_range_bound_is_checked_as_every_number(bound: str) -> None:
    line = one_line_error("scan", UPU, "--range", f"x=0:{bound}:3")
    assert f"range 'x=0:{bound}:3': {bound!r}" in line


# --- pose files -----------------------------------------------------------------------------


def test_bad_rows_of_a_pose_file_are_reported_and_the_batch_goes_on(tmp_path: Path) -> None:
    # One 1e308 row used to abort the whole scan with a LinAlgError.
    poses = tmp_path / "poses.csv"
    poses.write_text(
        "x,y,z\n0,0,0.3\n1e308,0,0.3\n\n0,nan,0.3\n0.01,0\n0.01,0,0.3\n", encoding="utf-8"
    )
    messages = [
        "",
        f"{poses}:3, x: '1e308' is larger in magnitude than 1e+09",
        f"{poses}:5, y: 'nan' is not a decimal number",
        f"{poses}:6: 2 values for 3 columns",
        "",
    ]
    for command in ("check", "scan"):
        code, out, err = run(command, UPU, "--poses", str(poses), "--format", "json")
        assert code == 1, err
        results = json.loads(out)["results"]
        assert [r["status"] for r in results] == [
            "assembled",
            "invalid",
            "invalid",
            "invalid",
            "assembled",
        ]
        assert [r["message"] for r in results] == messages


def test_a_pose_file_header_is_a_whole_file_error(tmp_path: Path) -> None:
    poses = tmp_path / "poses.csv"
    poses.write_text("\nx,w\n0,1\n", encoding="utf-8")
    line = one_line_error("scan", UPU, "--poses", str(poses))
    assert line.startswith(f"gcasing: {poses}:2: column 'w' is not a task coordinate")
    poses.write_text("x,x\n0,1\n", encoding="utf-8")
    assert one_line_error("check", UPU, "--poses", str(poses)).endswith(
        f"{poses}:1: column 'x' is given twice"
    )
    poses.write_text("\n\n", encoding="utf-8")
    assert one_line_error("check", UPU, "--poses", str(poses)).endswith("empty pose file")


def test_a_yaml_pose_file_checks_every_number(tmp_path: Path) -> None:
    poses = tmp_path / "poses.yaml"
    poses.write_text("- {x: 0.01}\n- {x: .nan}\n- {x: true}\n- {z: 0.3}\n", encoding="utf-8")
    code, out, _ = run("check", UPU, "--poses", str(poses), "--format", "json")
    assert code == 1
    results = json.loads(out)["results"]
    assert [r["status"] for r in results] == ["assembled", "invalid", "invalid", "assembled"]
    assert results[1]["message"] == f"{poses}: pose #2, x: must be finite, got nan"
    assert results[2]["message"] == f"{poses}: pose #3, x: expected a number, got True"


def test_a_pose_file_larger_than_the_limit_is_refused_before_reading(tmp_path: Path) -> None:
    big = tmp_path / "big.csv"
    with big.open("wb") as f:
        f.write(b"x,y,z\n")
        f.truncate(300 * 1024**2)  # sparse: nothing to read, the size alone refuses it
    line = one_line_error("scan", UPU, "--poses", str(big))
    assert line == f"gcasing: {big}: larger than 256 MiB: not a pose file gcasing reads"


def test_a_numeric_failure_at_one_pose_makes_only_its_row_invalid(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    # The one place: a failure of the numerics (here a LinAlgError the solver raises at
    # x = 0.02) is that pose's invalid row, in check (per pose) and scan --poses (batch).
    from gcasing.kinematics.assembly import Kinematics

    solve = Kinematics.assemble

    def failing(self: Kinematics, task: dict[str, float], **kwargs: object) -> object:
        if task.get("x") == 0.02:
            raise np.linalg.LinAlgError("SVD did not converge")
        return solve(self, task, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(Kinematics, "assemble", failing)
    poses = tmp_path / "poses.csv"
    poses.write_text("x,y,z\n0.01,0,0.3\n0.02,0,0.3\n0.03,0,0.3\n", encoding="utf-8")
    for command in ("check", "scan"):
        code, out, _ = run(command, UPU, "--poses", str(poses), "--format", "json")
        assert code == 1
        results = json.loads(out)["results"]
        assert [r["status"] for r in results] == ["assembled", "invalid", "assembled"]
        assert results[1]["message"] == (
            "the computation failed at this pose (SVD did not converge)"
        )


def test_a_pose_list_streamed_in_chunks_gives_the_rows_of_the_whole_list() -> None:
    # Continuation (each pose from the one before) and the orientation of the constraint
    # rows go on across chunks: chunks of 2 give what one list gives.
    from gcasing.engine.scan import BatchEvaluator
    from gcasing.io.poses import PoseInputError
    from gcasing.model.loader import load

    robot = load(UPU)
    items: list[dict[str, float] | PoseInputError] = [
        {"x": x, "y": 0.5 * x, "z": 0.3} for x in np.linspace(-0.35, 0.35, 9).tolist()
    ]
    items.insert(4, PoseInputError("a bad row"))
    evaluator = BatchEvaluator(robot)
    whole = [r.to_dict() for r in evaluator.evaluate_list(items).rows()]
    chunked = [
        r.to_dict() for block in evaluator.evaluate_stream(items, chunk=2) for r in block.rows()
    ]
    assert len(whole) == 10 and chunked == whole
    # The path crosses the constraint-singularity circle twice: the constraint condition
    # changes sign, which it does only where the rows are oriented along the path.
    signs = [np.sign(r["conditions"]["constraint"]) for r in whole if r["status"] == "assembled"]
    assert signs == [1] + [-1] * 7 + [1]


def test_scan_of_a_pose_file_reads_it_a_line_at_a_time(tmp_path: Path) -> None:
    # A 96 MiB pose file (its rows malformed, so the test does not wait for solves): the
    # scan's peak memory is that of a small file's, not the file's size again and again
    # (it used to hold the text, its lines and every row at once).
    small, big = tmp_path / "small.csv", tmp_path / "big.csv"
    row = b"0.01," + b"0" * (48 * 1024) + b"\n"  # one value of 48 kB: "2 values" short
    small.write_bytes(b"x,y,z\n" + row * 4)
    with big.open("wb") as f:
        f.write(b"x,y,z\n")
        for _ in range(2048):
            f.write(row)
    code = (
        "import resource, sys\n"
        "from gcasing.cli import app\n"
        "try:\n"
        "    app(sys.argv[1:])\n"
        "except SystemExit as exc:\n"
        "    assert exc.code == 1, exc.code\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
    )
    peaks = []
    for path in (small, big):
        done = subprocess.run(
            [sys.executable, "-c", code, "scan", UPU, "--poses", str(path), "--no-progress"],
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
        )
        assert "2 poses" not in done.stdout  # the summary counts every row
        peaks.append(int(done.stdout.strip().splitlines()[-1]))  # kB
    assert peaks[1] - peaks[0] < 24 * 1024, peaks


# --- tables ---------------------------------------------------------------------------------


def test_tables_say_why_a_pose_is_invalid_or_unreachable(tmp_path: Path) -> None:
    poses = tmp_path / "poses.csv"
    poses.write_text("x,y,z\n0,oops,0.3\n0.5,0,0\n", encoding="utf-8")
    for command in ("check", "scan"):
        code, out, _ = run(command, DELTA, "--poses", str(poses))
        assert code == 1
        assert f"{poses}:2, y: 'oops' is not a decimal number" in out
        # The unreachable pose's message (the Delta-linear's legs are closed-form).
        assert "leg 'leg2' does not reach this pose" in out


def test_gate_table_says_why(tmp_path: Path) -> None:
    design = tmp_path / "design.yaml"
    robot = Path(shutil.copy(DELTA, tmp_path)).name  # a design's paths stay inside its folder
    design.write_text(f"robot: {robot}\nposes:\n  - {{x: 0.5, y: 0, z: 0}}\n", encoding="utf-8")
    code, out, _ = run("gate", str(design))
    assert code == 1 and "leg 'leg2' does not reach this pose" in out


def test_a_piped_table_is_not_cut_and_each_row_is_printed_once() -> None:
    code, out, _ = run("check", UPU, "--pose", "0,0,0.35", "--pose", "0.02,-0.01,0")
    assert code == 1
    assert "…" not in out
    assert "actuation=0.3706, constraint=0.3706" in out  # used to show actuation=0.3…
    table_rows = [line for line in out.splitlines() if line.startswith("│")]
    assert len(table_rows) == 2
    assert len([line for line in out.splitlines() if line.startswith("2 poses: ")]) == 1


# --- outputs checked before the scan --------------------------------------------------------


@pytest.mark.parametrize(
    ("ranges", "plot", "message"),
    [
        (["x=0:0.1:3", "y=0:0.1:3"], "absent/map.png", "the directory {tmp}/absent does not"),
        (["x=0:0.1:3", "y=0:0.1:3"], "map.gif", ".gif is not a format a map is drawn in"),
        (["x=0:0.1:3", "y=0:0.1:3"], "map", "no extension is not a format"),
        (["x=0:0.1:1", "y=0:0.1:1"], "map.png", "both --range options have one value"),
        (["x=0:0.1:3", "y=0:0.1:4097"], "map.png", "the --range of y has 4097 values"),
        (["x=0:0.1:3"], "map.png", "--plot needs a 2-D scan"),
    ],
)
def test_plot_is_checked_before_the_scan(
    tmp_path: Path, ranges: list[str], plot: str, message: str
) -> None:
    out = tmp_path / "rows.csv"
    args = [a for r in ranges for a in ("--range", r)]
    line = one_line_error("scan", UPU, *args, "--plot", str(tmp_path / plot), "--out", str(out))
    assert message.format(tmp=tmp_path) in line
    assert not out.exists() and not (tmp_path / plot).exists()


def test_an_unknown_plot_measure_is_refused_before_the_scan(tmp_path: Path) -> None:
    out = tmp_path / "rows.csv"
    args = ["--range", "x=0:0.1:3", "--range", "y=0:0.1:3", "--plot", str(tmp_path / "m.png")]
    line = one_line_error("scan", UPU, *args, "--plot-measure", "volume", "--out", str(out))
    assert "--plot-measure volume: not a measure nor a condition" in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("/proc/gcasing-test.csv", "--out /proc/gcasing-test.csv: cannot write in /proc ("),
        ("{tmp}/absent/rows.csv", "--out {tmp}/absent/rows.csv: the directory"),
        ("{tmp}/dir.csv", "--out {tmp}/dir.csv: is a directory, not a file"),
    ],
)
def test_an_unwritable_out_names_the_users_path(tmp_path: Path, target: str, message: str) -> None:
    # /proc used to give "FileNotFoundError: '/proc/.gcasing-x_dcy4nq.csv.part'".
    (tmp_path / "dir.csv").mkdir()
    out = target.format(tmp=tmp_path)
    line = one_line_error("scan", UPU, "--range", "x=0:0.1:3", "--out", out)
    assert message.format(tmp=tmp_path) in line
    assert ".part" not in line and "Error" not in line


# --- options, help, version, explain json, annotations --------------------------------------


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["check", UPU, "--margin", "abc"], "check: Invalid value for '--margin': 'abc'"),
        (["check", UPU, "--no-such-option"], "check: No such option: --no-such-option"),
        (["check"], "check: Missing argument"),
        (["scan", UPU, "--workers", "-1"], "scan: Invalid value for '--workers'"),
        (["explain", UPU, "--format", "csv"], "explain: Invalid value for '--format'"),
        (["chek", UPU], "No such command 'chek'"),
    ],
)
def test_a_usage_error_is_one_line(args: list[str], message: str) -> None:
    # click printed four lines: usage, a hint, a blank line and the error.
    line = one_line_error(*args)
    assert line.startswith(f"gcasing: {message}"), line


def test_usage_errors_are_one_line_from_the_installed_command() -> None:
    done = subprocess.run(
        [sys.executable, "-c", "from gcasing.cli import app; app()", "check", UPU, "-m", "1"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2
    assert done.stderr == "gcasing: check: No such option: -m\n"


@pytest.mark.parametrize("command", ["check", "scan", "explain", "gate", "sweep", "version"])
def test_h_is_help_on_every_command(command: str) -> None:
    short, long = run(command, "-h"), run(command, "--help")
    assert short[0] == 0 and short == long
    assert short[1].startswith(f"Usage: gcasing {command} ")


def test_version_option() -> None:
    from importlib.metadata import version

    assert run("--version") == (0, f"gcasing {version('gcasing')}\n", "")
    assert run("--version")[1] == run("version")[1]


def test_explain_json_is_checks_record_and_what_explain_shows() -> None:
    pose = ["--pose", "0.1,0.3,0.1,0"]
    code, out, _ = run("explain", SMG, *pose, "--format", "json")
    assert code == 0
    doc = json.loads(out)
    _, checked, _ = run("check", SMG, *pose, "--format", "json")
    assert doc["results"] == json.loads(checked)["results"]
    parts = doc["explain"]
    screws = [s for c in parts["joint_screws"] for j in c["joints"] for s in j["screws"]]
    assert all(len(s) == 6 for s in screws) and screws
    legs = {line["leg"] for line in doc["results"][0]["lines"]}
    assert [w["leg"] for w in parts["leg_wrenches"]] == sorted(legs)
    (rep,) = [r for r in parts["classification"]["representations"] if r["class"] == "II"]
    assert len(rep["points"]) == 12 and rep["point_labels"] == "abcbdefeghih"
    assert rep["conditions"]["planes"]["equation"] == "(18)"
    assert parts["inverse_jacobian"]["rank"] == 6


def test_explain_json_of_an_unreachable_pose() -> None:
    code, out, _ = run("explain", DELTA, "--pose", "0.5,0,0", "--format", "json")
    assert code == 1
    doc = json.loads(out)
    assert doc["results"][0]["status"] == "unreachable" and doc["explain"] == {}


def test_github_annotations_name_the_file_normalised(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    design = tmp_path / "docs" / "gate.yaml"
    design.parent.mkdir()
    shutil.copytree(ROOT / "robots", tmp_path / "robots")  # a link would lead out of the tree
    design.write_text(
        "robot: ../robots/3-upu.yaml\nposes:\n  - {x: 0.02, y: -0.01, z: 0}\n", encoding="utf-8"
    )
    monkeypatch.chdir(tmp_path)
    code, out, _ = run("gate", "docs/gate.yaml", "--format", "github", "--root", ".")
    assert code == 1
    files = {line.split("file=")[1].split(",")[0] for line in out.splitlines()}
    assert files == {"robots/3-upu.yaml"}  # not docs/../robots/3-upu.yaml
