"""Output files written safely (issue #23, item 2; :mod:`gcasing.io.outputs`).

Every writer — ``scan`` rows (CSV, JSON, Parquet, of robot and closed-loop files),
``sweep`` rows, ``--plot`` maps — goes through a ``mkstemp`` file beside the
destination renamed with ``os.replace``: links committed in the folder (a predictable
``rows.csv.partial``, ``.gcasing-*`` names, a marker's name) are never followed, a
destination that is a link is replaced, not written through; ``--out`` and ``--plot``
refuse to name an input of the run, by any link; SIGTERM is a clean exit 143 that
leaves no temporary file; a second run writing the same file while the first runs
stops with exit 2. Signals and concurrent runs are real subprocesses.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcasing.cli import app

ROOT = Path(__file__).resolve().parents[1]
UPU = ROOT / "robots" / "3-upu.yaml"
FIVEBAR = ROOT / "docs" / "examples" / "5bar_linkage"
VICTIM = "precious: do not overwrite\n"
GCASING = [sys.executable, "-c", "from gcasing.cli import app; app()"]


def _run(*args: str | Path) -> tuple[int, str]:
    """Exit code and standard error of an in-process run (a sweep may read the
    repository's robot: ``--root``, its files here naming it by absolute path)."""
    rooted = ["--root", str(ROOT)] if args and args[0] == "sweep" else []
    result = CliRunner().invoke(app, [*(str(a) for a in args), *rooted])
    return result.exit_code, result.stderr


def _one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gcasing: "), err
    assert "Traceback" not in err
    return lines[0]


def _marker_prefix(name: str) -> str:
    """The start of the name of the marker that holds ``name`` for a run."""
    return ".gcasing-" + hashlib.sha256(name.encode()).hexdigest()[:16] + "-"


def _traps(folder: Path, name: str) -> Path:
    """A victim file and the links a pull request could commit beside ``name``: the
    old predictable temporary name, ``.gcasing-*`` names, a marker's name, and the
    destination itself, each pointing at the victim."""
    victim = folder / "victim.txt"
    victim.write_text(VICTIM)
    for trap in [
        f"{name}.partial",
        ".gcasing-x",
        ".gcasing-x.part",
        f"{_marker_prefix(name)}x.lock",
        name,
    ]:
        (folder / trap).symlink_to("victim.txt")
    return victim


def _leftovers(folder: Path) -> list[str]:
    """Files in ``folder`` not committed by the test: temporary files and markers
    (links made by :func:`_traps` excluded)."""
    return sorted(
        p.name for p in folder.iterdir() if p.name.startswith(".gcasing-") and not p.is_symlink()
    )


def _sweep_file(folder: Path, poses: str | None = None) -> Path:
    """A sweep of four designs of the 3-UPU over three poses (a workspace, or the pose
    file ``poses``)."""
    path = folder / "sweep.yaml"
    where = f"poses_file: {poses}\n" if poses else "workspace:\n  x: [0.0, 0.3, 3]\n"
    path.write_text(
        f"robot: {UPU}\n"
        "parameters:\n  a: [0.2, 0.4, 2]\n  b: [0.05, 0.25, 2]\n"
        f"{where}margin: 0.004\nmeasure: sigma_ratio\n"
    )
    return path


@pytest.mark.parametrize(
    "kind", ["scan-csv", "scan-json", "scan-parquet", "loop-csv", "loop-parquet", "sweep-csv"]
)
def test_committed_links_are_never_followed(tmp_path: Path, kind: str) -> None:
    suffix = kind.rpartition("-")[2]
    name = f"rows.{suffix}"
    victim = _traps(tmp_path, name)
    out = tmp_path / name
    if kind.startswith("scan"):
        code, err = _run("scan", UPU, "--range", "x=-0.1:0.1:5", "--out", out)
    elif kind.startswith("loop"):
        urdf = FIVEBAR / "robot.urdf"
        code, err = _run("scan", urdf, "--range", "mot1=-0.5:0.5:3", "--out", out)
    else:
        sweep = _sweep_file(tmp_path)
        code, err = _run("sweep", sweep, "--out", out, "--workers", "1")
    assert code in (0, 1), err
    assert victim.read_text() == VICTIM
    assert not out.is_symlink() and out.is_file()  # the link replaced by the rows
    rows = {"scan": 5, "loop": 3, "sweep": 4}[kind.partition("-")[0]]  # poses or designs
    if suffix == "parquet":
        pq = pytest.importorskip("pyarrow.parquet")
        assert pq.read_table(out).num_rows == rows
    elif suffix == "json":
        assert len(json.loads(out.read_text())["results"]) == rows
    else:
        assert len(out.read_text().splitlines()) == rows + 1  # and a header
    assert _leftovers(tmp_path) == []


@pytest.mark.parametrize("command", ["scan", "sweep"])
def test_plot_through_a_link_replaces_the_link(tmp_path: Path, command: str) -> None:
    victim = _traps(tmp_path, "map.png")
    plot = tmp_path / "map.png"
    args: list[str | Path]
    if command == "scan":
        args = ["scan", UPU, "--range", "x=-0.1:0.1:3", "--range", "y=-0.1:0.1:3"]
    else:
        args = ["sweep", _sweep_file(tmp_path), "--workers", "1"]
    code, err = _run(*args, "--plot", plot)
    assert code in (0, 1), err
    assert victim.read_text() == VICTIM
    assert not plot.is_symlink()
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert _leftovers(tmp_path) == []


def _inputs(tmp_path: Path) -> dict[str, Path]:
    """Inputs of runs, under names an output could have: a robot file read as YAML
    whatever its suffix, a pose file, a closed-loop file's sidecar, a sweep file."""
    robot = tmp_path / "robot.json"  # a robot description: YAML, whatever the suffix
    shutil.copy(UPU, robot)
    poses = tmp_path / "poses.csv"
    poses.write_text("x,y,z\n0,0,0.35\n0.01,0,0.35\n")
    loop = tmp_path / "5bar"
    shutil.copytree(FIVEBAR, loop)
    return {"robot": robot, "poses": poses, "sidecar": loop / "robot.yaml"}


@pytest.mark.parametrize(
    ("case", "option"),
    [
        ("robot itself", "--out"),
        ("robot by a symbolic link", "--out"),
        ("robot by a hard link", "--out"),
        ("robot by a hard link", "--plot"),
        ("robot by a path through ..", "--out"),
        ("pose file itself", "--out"),
        ("sidecar by a symbolic link", "--out"),
        ("sweep file by a symbolic link", "--out"),
        ("sweep file by a symbolic link", "--plot"),
        ("sweep's pose file by a hard link", "--out"),
    ],
)
def test_an_output_never_names_an_input(tmp_path: Path, case: str, option: str) -> None:
    files = _inputs(tmp_path)
    before = {p: p.read_bytes() for p in files.values()}
    suffix = ".png" if option == "--plot" else ".csv"
    grid = ["--range", "x=-0.1:0.1:3", "--range", "y=-0.1:0.1:3"]
    args: list[str | Path] = ["scan", files["robot"], *grid]
    if case == "robot itself":
        target = files["robot"]
    elif case == "robot by a symbolic link":
        target = tmp_path / f"link{suffix}"
        target.symlink_to(files["robot"].name)
    elif case == "robot by a hard link":
        target = tmp_path / f"hard{suffix}"
        os.link(files["robot"], target)
    elif case == "robot by a path through ..":
        (tmp_path / "sub").mkdir()
        target = tmp_path / "sub" / ".." / files["robot"].name
    elif case == "pose file itself":
        target = files["poses"]
        args = ["scan", files["robot"], "--poses", target]
    elif case == "sidecar by a symbolic link":
        target = files["sidecar"].parent / "rows.csv"
        target.symlink_to("robot.yaml")
        urdf = files["sidecar"].parent / "robot.urdf"
        args = ["scan", urdf, "--range", "mot1=-0.5:0.5:3"]
    elif case == "sweep's pose file by a hard link":
        sweep = _sweep_file(tmp_path, poses=files["poses"].name)
        target = tmp_path / "rows.csv"
        os.link(files["poses"], target)
        args = ["sweep", sweep, "--workers", "1"]
    else:
        sweep = _sweep_file(tmp_path)
        before[sweep] = sweep.read_bytes()
        target = tmp_path / f"sweep{suffix}"
        target.symlink_to(sweep.name)
        args = ["sweep", sweep, "--workers", "1"]
    args += [option, target, *(["--root", ROOT] if args[0] == "sweep" else [])]
    result = CliRunner().invoke(app, [str(a) for a in args])
    code, err = result.exit_code, result.stderr
    line = _one_line(err)
    assert code == 2, err
    assert result.stdout == ""  # refused before the work, not after it
    assert line.startswith(f"gcasing: {option} {target}: is an input of this run ("), line
    assert {p: p.read_bytes() for p in before} == before
    assert _leftovers(tmp_path) == [] and _leftovers(files["sidecar"].parent) == []


def test_an_output_that_is_a_special_file_is_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "rows.csv"
    os.mkfifo(fifo)
    code, err = _run("scan", UPU, "--range", "x=-0.1:0.1:3", "--out", fifo)
    assert code == 2
    assert _one_line(err) == (
        f"gcasing: --out {fifo}: is not a regular file (a device, a FIFO or a socket); "
        "gcasing writes new files"
    )
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def _scan_process(
    out: Path, side: int, workers: int = 1, engine: str = "auto"
) -> subprocess.Popen[str]:
    args = ["scan", str(UPU), "--no-progress", "--workers", str(workers), "--out", str(out)]
    args += ["--range", f"x=-0.1:0.1:{side}", "--range", f"y=-0.1:0.1:{side}"]
    return subprocess.Popen(
        [*GCASING, *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, GCASING_ENGINE=engine),
    )


def _wait_for(condition: Callable[[], bool], timeout: float = 60.0) -> None:
    start = time.monotonic()
    while not condition():
        assert time.monotonic() - start < timeout, "timed out"
        time.sleep(0.02)


@pytest.mark.parametrize(
    ("workers", "engine", "forked"),
    [(1, "auto", 0), (2, "numpy", 2), (2, "compiled", 0)],
    ids=["one", "pool", "threads"],
)
def test_sigterm_exits_143_and_leaves_no_temporary_file(
    tmp_path: Path, workers: int, engine: str, forked: int
) -> None:
    """A long scan, stopped by SIGTERM while its rows go to their temporary file: one
    line, exit code 143, and nothing left in the folder (nor any worker). Two workers
    are a pool of ``forked`` processes with numpy's engine, threads of the scan's own
    process with the compiled one (docs/cli.md, "The scan engine")."""
    out = tmp_path / "rows.csv"
    process = _scan_process(out, 3000, workers, engine)
    children = Path(f"/proc/{process.pid}/task/{process.pid}/children")
    try:
        _wait_for(
            lambda: (
                any(p.name.endswith(".csv.part") for p in tmp_path.iterdir())
                and len(children.read_text().split()) == forked
            )
        )
        pool = children.read_text().split()
        process.send_signal(signal.SIGTERM)
        stdout, err = process.communicate(timeout=60)
    finally:
        process.kill()
    assert (process.returncode, err, stdout) == (143, "gcasing: terminated\n", "")
    assert list(tmp_path.iterdir()) == []
    _wait_for(lambda: not any(_alive(pid) for pid in pool), timeout=10)  # the pool stopped


def _alive(pid: str) -> bool:
    """Whether process ``pid`` runs (exists and is not a zombie)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_two_runs_with_one_out_leave_one_whole_file(tmp_path: Path) -> None:
    """Two runs with one ``--out``: the first, held still (SIGSTOP) once it holds the
    file, so that the runs overlap whatever the machine's load; the second stops at
    once, exit 2, naming the file; the first, let go, writes its rows, whole. Then the
    file can be written again."""
    out = tmp_path / "rows.csv"
    first = _scan_process(out, 30)
    second = None
    try:
        _wait_for(lambda: any(p.suffix == ".lock" for p in tmp_path.iterdir()))
        first.send_signal(signal.SIGSTOP)
        second = _scan_process(out, 3)
        _, err = second.communicate(timeout=60)
        first.send_signal(signal.SIGCONT)
        _, first_err = first.communicate(timeout=60)
    finally:
        for process in (first, second):
            if process is not None:
                process.send_signal(signal.SIGCONT)
                process.kill()
    assert (second.returncode, err) == (
        2,
        f"gcasing: --out {out}: is being written by another gcasing run\n",
    )
    assert first.returncode == 0, first_err
    lines = out.read_text().splitlines()
    assert len(lines) == 30 * 30 + 1 and lines[0].startswith("x,y,z,status")
    assert lines[-1].startswith("0.1,0.1,0.35,assembled")
    assert list(tmp_path.iterdir()) == [out]
    code, err = _run("scan", UPU, "--range", "x=-0.1:0.1:3", "--out", out)  # released
    assert code == 0, err
    assert len(out.read_text().splitlines()) == 4


def test_a_dead_runs_marker_does_not_hold_the_file(tmp_path: Path) -> None:
    """A marker no live run holds (left by a killed run, or committed), and a FIFO of a
    marker's name: the run writes the file, and leaves them as they are."""
    out = tmp_path / "rows.csv"
    stale = tmp_path / f"{_marker_prefix(out.name)}stale.lock"
    stale.write_text("left by a killed run\n")
    fifo = tmp_path / f"{_marker_prefix(out.name)}fifo.lock"
    os.mkfifo(fifo)
    process = _scan_process(out, 3)
    try:
        _, err = process.communicate(timeout=60)  # a FIFO opened for reading would block
    finally:
        process.kill()
    assert process.returncode == 0, err
    assert len(out.read_text().splitlines()) == 10
    assert stale.read_text() == "left by a killed run\n" and stat.S_ISFIFO(fifo.stat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, stale.name, fifo.name])
