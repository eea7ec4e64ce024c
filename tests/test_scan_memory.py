"""Hostile scans in a subprocess: memory stays flat whatever the grid, Ctrl-C and a
closed standard output end quietly, nothing is left behind.

Each scan runs under an address-space limit and is interrupted after a few seconds;
what is asserted is the peak resident memory of every process of the scan and how
it ended, never a time.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from tests.robotfiles import ROBOTS_DIR

UPU = str(ROBOTS_DIR / "3-upu.yaml")
LIMIT = 3 << 30  # address space of each process of the scan
PEAK_MB = 600  # resident memory any process of the scan may reach


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT, LIMIT))


def _session(leader: int) -> list[int]:
    """The processes of the session ``leader`` started (the scan and its workers)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == leader:  # field 6 of stat: the session id
            found.append(int(entry.name))
    return found


def _peak_mb(pid: int) -> float:
    """The peak resident memory (VmHWM) of a process, in MB (0 if it has gone)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0.0
    line = next(line for line in status.splitlines() if line.startswith("VmHWM:"))
    return int(line.split()[1]) / 1024


def _interrupted(args: list[str], seconds: float, tmp_path: Path) -> tuple[int, str, float]:
    """Run ``gcasing args`` for ``seconds``, then Ctrl-C it (the whole process group, as
    a terminal does): exit code, stderr, and the largest peak memory of its processes."""
    env = dict(os.environ, TMPDIR=str(tmp_path))
    process = subprocess.Popen(
        [sys.executable, "-c", "from gcasing.cli import app; app()", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
        preexec_fn=_limit,
        start_new_session=True,
    )
    peak = 0.0
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and process.poll() is None:
        peak = max([peak, *(_peak_mb(pid) for pid in _session(process.pid))])
        time.sleep(0.2)
    assert process.poll() is None, process.communicate()[1]  # still scanning
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    return process.returncode, err, peak


@pytest.mark.parametrize(
    "ranges",
    [
        ["z=0.3:0.4:1000000000"],
        ["x=-0.1:0.1:10000", "y=-0.1:0.1:10000", "z=0.3:0.4:10000"],
        ["z=0.3:0.4:2", "x=-0.1:0.1:4000", "y=-0.1:0.1:4000"],
    ],
    ids=["long-line", "huge-box", "thin-first-axis"],
)
def test_a_huge_grid_scans_in_flat_memory(ranges: list[str], tmp_path: Path) -> None:
    args = ["scan", UPU, "--no-progress", "--out", "rows.csv"]
    for item in ranges:
        args += ["--range", item]
    code, err, peak = _interrupted(args, 6.0, tmp_path)
    assert "MemoryError" not in err
    assert (code, err) == (130, "gcasing: interrupted\n")
    assert 0 < peak < PEAK_MB, peak


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
def test_ctrl_c_stops_the_workers_and_leaves_nothing(engine: str, tmp_path: Path) -> None:
    """A two-worker scan writing a CSV file and CSV to stdout (temporary sections in TMPDIR
    and beside the file), interrupted: one line, exit 130, no process and no file left.
    numpy's engine runs a pool of two processes; the compiled one, threads of its own."""
    out = tmp_path / "out"
    out.mkdir()
    args = ["scan", UPU, "--no-progress", "--workers", "2", "--format", "csv"]
    args += ["--out", str(out / "rows.csv")]
    for axis, (lo, hi) in zip("xyz", [(-0.05, 0.05), (-0.05, 0.05), (0.3, 0.4)], strict=True):
        args += ["--range", f"{axis}={lo}:{hi}:300"]
    env = dict(os.environ, TMPDIR=str(tmp_path), GCASING_ENGINE=engine)
    process = subprocess.Popen(
        [sys.executable, "-c", "from gcasing.cli import app; app()", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )
    time.sleep(4.0)
    assert process.poll() is None
    # The scan and its two workers (or its threads).
    assert len(_session(process.pid)) == (3 if engine == "numpy" else 1)
    # Being written: the rows, and the marker holding rows.csv for this run.
    assert sorted(p.suffix for p in out.iterdir()) == [".lock", ".part"]
    os.killpg(process.pid, signal.SIGINT)
    stdout, err = process.communicate(timeout=120)
    assert (process.returncode, err, stdout) == (130, "gcasing: interrupted\n", "")
    time.sleep(0.5)
    assert _session(process.pid) == []
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["out"]


def test_ctrl_c_while_the_file_is_written_removes_the_partial_file(tmp_path: Path) -> None:
    """An interrupt while ``--out`` is being put in place (its finished temporary file
    renamed, :func:`gcasing.io.outputs.commit`): that temporary file goes too."""
    from gcasing.io import outputs

    def interrupted(option: str, temporary_file: Path, path: Path) -> None:
        assert temporary_file.parent == tmp_path and temporary_file.exists()
        assert temporary_file.name.endswith(".part")
        raise KeyboardInterrupt

    target = tmp_path / "rows.csv"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(outputs, "commit", interrupted)
        result = CliRunner().invoke(
            app, ["scan", UPU, "--range", "z=0.3:0.4:5", "--out", str(target)]
        )
    assert result.exit_code == 130
    assert result.output.endswith(
        "poses: none 5; smallest sigma_ratio 0.1419 at x=0, y=0, z=0.4\ngcasing: interrupted\n"
    )
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args",
    [
        ["scan", UPU, "--range", "z=0.3:0.4:50", "--format", "csv"],
        ["scan", UPU, "--range", "z=0.3:0.4:50", "--format", "json"],
        ["check", UPU, "--pose", "0,0,0.35", "--format", "json"],
        ["check", UPU, "--pose", "0,0,0.35"],
        ["scan", UPU, "--range", "z=0.3:0.4:50", "--margin", "0.99"],
    ],
    ids=["scan-csv", "scan-json", "check-json", "check-table", "scan-table"],
)
def test_a_closed_pipe_ends_quietly(args: list[str]) -> None:
    """The reader has gone before anything is written (``| head`` done): exit 141, as a
    process stopped by SIGPIPE, and nothing on stderr."""
    process = subprocess.Popen(
        [sys.executable, "-c", "from gcasing.cli import app; app()", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()
    with process.stderr:
        err = process.stderr.read()
    assert process.wait(timeout=120) == 141
    assert err == b""


@pytest.mark.parametrize("output", [["--format", "json"], ["--out", "rows.json"]])
def test_json_output_of_a_huge_grid_is_refused_before_the_scan(
    output: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    args = ["scan", UPU, "--range", "z=0.3:0.4:1000", "--range", "x=-0.1:0.1:1001", *output]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert result.output == (
        "gcasing: a grid of 1001000 poses is too large for JSON output "
        "(at most 1000000 rows): use --out FILE.csv\n"
    )
    assert list(tmp_path.iterdir()) == []
