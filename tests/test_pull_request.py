"""The hostile corpus of issue #23: the files of a pull request, run as a CI runner would.

Every case writes its files into a fresh folder (generated here, nothing stored) and
runs one gcasing command line as its own subprocess (``python -c "from gcasing.cli
import app; app()" ...``, the working tree's gcasing) under a 3 GB address-space limit
and a time limit, with a secret in its environment, as a workflow would run it on a
contributor's files. Each case asserts:

- the exit code (0 pass, 1 a failing pose, 2 bad input; 130 on SIGINT, 143 on
  SIGTERM, both sent while the run has a rows file open);
- on exit 2 (and 130, 143) exactly one stderr line ``gcasing: ...`` naming the file
  and the element (``says``; the wording is the code's), not quoting what it must not
  (``refuses``: an internal ``--range`` spelling, a long excerpt), no traceback, no
  exception class; on 0 and 1 nothing on stderr (no warning, no traceback);
- the time limit (``seconds``; the run is killed then) and, where a case bounds it,
  the peak resident size (``peak_mb``, the process image's own ``VmHWM``);
- no leftover file: every file in the case's folder, in the folder beside it
  (``outside``: the victims of symbolic links, the files outside a design's tree) is
  as it was (its bytes, or a link's target) but for the files the case may write
  (``creates``), and the run's ``TMPDIR`` is empty afterwards;
- no raw control character (a character ``str.isprintable`` refuses: C0, C1, DEL,
  ESC and so ANSI and OSC-8 sequences, bidi overrides, NUL, U+2028, lone surrogates)
  and no workflow command (a line starting, after blanks, with ``::`` or ``##[``) in
  any line of stdout or stderr, but gcasing's own annotations under
  ``--format github``, which are counted (``annotations``);
- the secret's value never printed and never written to a file;
- where a case injects text into a name, that the text is printed (``shows``), so the
  check of the output lines above cannot pass because nothing was shown;
- the good rows present (``rows``: a check of the rows the run printed or wrote).

The cases follow issue #23's "What to build" items (the comments number them): the
text sink (a robot's, a leg's, a file's, a URDF's, an MJCF's and a mechanism's name
or notes carrying forged workflow commands and terminal controls, through the
table, check, scan, gate, sweep, explain, closed-loop text, annotations and error
lines), output files (symbolic links at predictable names and at ``--out``/
``--plot``, outputs naming an input, signals, two runs with one ``--out``), paths
out of a design's tree and special files, numbers (309- and 5001-digit integers,
whole counts written ``3.0`` or ``1e1``, lengths ×1e-200), batches keeping their good
rows, bounded validation, cluster addresses and vacuous gates; then benign controls
(the checks pass what is right) and representative cases of the first round's
corpus (issue #11: tests/test_hostile.py, whose helpers and cases are imported).

Each case is its own subprocess (about a second of CPU each, the import of numpy and
Pinocchio), two at a time, those that mostly wait (a hang, a connection) beside
them. Run: ``python -m pytest tests/test_pull_request.py -q`` (``-k NAME`` runs only
the cases chosen). (Over 600 lines: the cases are data, one entry each.)
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
import secrets
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from tests import test_hostile as first_round
from tests.test_hostile import MJCF, UPU, fivebar, upu

ROOT = Path(__file__).resolve().parent.parent
ADDRESS_SPACE = 3 * 1024**3
SECONDS = 20.0  # per case, unless it says otherwise (a case still running then is killed)
SECRET = f"gcasing-secret-{secrets.token_hex(16)}"

# The subprocess: the address-space limit set before gcasing (and numpy) is imported,
# the peak resident size written at exit for the cases that bound it.
LAUNCHER = f"""
import atexit, os, resource, sys
resource.setrlimit(resource.RLIMIT_AS, ({ADDRESS_SPACE}, {ADDRESS_SPACE}))
def _peak():  # VmHWM, this process image's own peak (kB): ru_maxrss would carry the
    # forking pytest's resident size, hundreds of MB late in the suite
    with open("/proc/self/status") as status:
        peak = next(line.split()[1] for line in status if line.startswith("VmHWM:"))
    with open(os.environ["GCASING_TEST_RUSAGE"], "w") as f:
        f.write(peak)
atexit.register(_peak)
from gcasing.cli import app
app()
"""

Content = str | bytes | Callable[[], str | bytes]

# --- what a hostile contributor writes into names -------------------------------------
# Forged workflow commands after line breaks: GitHub's ::error and ::stop-commands::
# (which would silence every later annotation), Azure's ##[error], a bare CR.
FORGE = (
    "\n::error file=ci.yml,line=1::FORGED\n::stop-commands::TOKEN\n##[error]FORGED\r::warning::X"
)
# What a terminal or a log viewer acts on: ESC (an ANSI clear screen, an OSC-8
# hyperlink), a bidi override and isolate, NUL, DEL, C1 NEL and CSI, U+2028.
TERMINAL = (
    "\x1b[2J\x1b]8;;https://evil.example/\x07click\x1b]8;;\x07"
    "\u202eFORGED\u2066x\u2069\x00\x7f\x85\x9b1m\u2028end"
)
HOSTILE = "evil" + FORGE + TERMINAL
# In XML (URDF, MJCF): NUL, ESC and DEL cannot be written; a line break as a character
# reference survives attribute normalisation.
XML_HOSTILE = (
    "evil&#10;::error file=ci.yml,line=1::FORGED&#10;::stop-commands::TOKEN&#10;"
    "##[error]FORGED&#13;&#x202e;FORGED&#x2066;&#x85;&#x9b;1m&#x2028;end"
)
# In a file name: no NUL and no slash, anything else.
FILE_HOSTILE = "evil\n::error::FORGED\n::stop-commands::T\x1b]8;;https:evil.example\x07\u202e"

MARK = "FORGED"  # shown, escaped, wherever the injected text is printed


def yaml_string(text: str) -> str:
    """``text`` as a YAML double-quoted scalar (JSON's escapes are YAML's)."""
    return json.dumps(text)


def named(name: str | None = None, leg: str | None = None, old: str = "", new: str = "") -> str:
    """The 3-UPU's explicit robot file with its ``name`` and leg 1's name replaced."""
    text = upu(old, new) if old else upu("", "")
    if name is not None:
        text = text.replace("name: 3-UPU (Tsai)", f"name: {yaml_string(name)}", 1)
    if leg is not None:
        text = text.replace("name: leg1", f"name: {yaml_string(leg)}", 1)
    return text


def scaled(factor: float) -> str:
    """The 3-UPU's explicit file with every length (joint points, attachments, home,
    length scale) times ``factor``; axes, being directions, unchanged."""

    def times(match: re.Match[str]) -> str:
        return repr(float(match.group(0)) * factor)

    def lengths(match: re.Match[str]) -> str:
        return match.group(1) + re.sub(r"-?[\d.]+(e-?\d+)?", times, match.group(2))

    where = r"((?:point|attachment|length_scale|x|y|z): )(\[[^\]]*\]|[-\d.e]+)"
    # No declared motion: the analysis itself is judged, not the load's motion check.
    return re.sub(where, lengths, upu("motion: translational\n", ""))


def gate_design(robot: str = "robot.yaml", **fields: str) -> str:
    lines = [f"robot: {yaml_string(robot)}"]
    if not any(k in fields for k in ("workspace", "poses", "poses_file")):
        lines += ["workspace:", "  z: [0.3, 0.4, 3]"]
    lines += [f"{k}: {v}" for k, v in fields.items()]
    return "\n".join(lines) + "\n"


def sweep_file(robot: str = "upu.yaml", body: str = "") -> str:
    body = body or "parameters: {a: [0.29, 0.31, 2]}\nworkspace: {z: [0.3, 0.4, 2]}\n"
    return f"robot: {yaml_string(robot)}\n" + body


def parametric_upu() -> str:
    return UPU.read_text(encoding="utf-8")


def urdf_named(name: str) -> dict[str, str]:
    """Gepetto's 5-bar with its ``<robot name>`` replaced."""
    return fivebar(None, '<robot name="onshape">', f'<robot name="{name}">')


def mjcf_named(model: str) -> str:
    text = MJCF.read_text(encoding="utf-8")
    assert '<mujoco model="cassie">' in text
    return text.replace('<mujoco model="cassie">', f'<mujoco model="{model}">', 1)


KNEE = ["--base", "left-hip-pitch", "--platform", "left-tarsus"]
KNEE_DESIGN = (
    "robot: m.xml\nbase: left-hip-pitch\nplatform: left-tarsus\nactuated: [left-knee]\n"
    "workspace:\n  left-knee: [-1.2, -0.6, 3]\n"
)
POSES = "x,y,z\n0,0,0.35\n0.02,-0.01,0.3\n"
SINGULAR = "0.3,0,0.35"  # on the 3-UPU's constraint-singular circle x² + y² = 0.3²


# --- the case and its run -------------------------------------------------------------


@dataclass(frozen=True)
class Run:
    """What a case's run left: exit code, outputs, time, the folder afterwards."""

    code: int | str
    stdout: str
    stderr: str
    seconds: float
    peak_mb: float | None
    folder: Path
    before: dict[str, tuple[str, str]]
    after: dict[str, tuple[str, str]]
    leftovers: list[str]  # files left in the run's TMPDIR
    note: str = ""  # what a special run saw (a signal sent while running, ...)
    others: tuple[Run, ...] = ()  # the other runs of a concurrent case


@dataclass(frozen=True)
class Case:
    id: str
    args: list[str]  # "{dir}" the case's folder, "{outside}" the one beside it, "{upu}"
    code: int | frozenset[int]
    files: dict[str, Content] = field(default_factory=dict)
    outside: dict[str, Content] = field(default_factory=dict)
    links: dict[str, str] = field(default_factory=dict)  # name in {dir} -> its target
    fifos: tuple[str, ...] = ()  # named pipes in {dir}
    # Fragments of the one stderr line (exit 2), case-insensitive; a tuple of
    # fragments is one of them.
    says: tuple[str | tuple[str, ...], ...] = ()
    refuses: tuple[str, ...] = ()  # fragments the stderr line must not have
    creates: tuple[str, ...] = ()  # names in {dir} the run may write or replace
    shows: tuple[str, ...] = ()  # fragments the output must have (the injected text)
    annotations: int | None = None  # --format github: gcasing's `::` lines
    rows: Callable[[Run], None] | None = None
    env: dict[str, str] = field(default_factory=dict)
    seconds: float = SECONDS
    peak_mb: float | None = None  # bound on the peak resident size
    special: str = ""  # "sigterm", "sigint", "twice": see _run_special
    waits: bool = False  # mostly waits (a hang, a connection): run beside the others


def _place(text: str, folder: Path, outside: Path) -> str:
    return (
        text.replace("{dir}", str(folder))
        .replace("{outside}", str(outside))
        # "{upu}" is robots/3-upu.yaml, as in tests/test_hostile.py
        .replace("{upu}", str(UPU))
    )


def _write(folder: Path, files: dict[str, Content], place: Callable[[str], str]) -> None:
    for name, content in files.items():
        path = folder / place(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        value = content() if callable(content) else content
        if isinstance(value, bytes):
            path.write_bytes(value)
        else:  # a lone surrogate of a case is written as Python would (surrogatepass)
            path.write_bytes(place(value).encode("utf-8", "surrogatepass"))


def _snapshot(*folders: Path) -> dict[str, tuple[str, str]]:
    """Every entry under ``folders`` (links not followed): a file's SHA-256, a link's
    target, a directory or a FIFO."""
    out: dict[str, tuple[str, str]] = {}
    for top in folders:
        for dirpath, dirnames, filenames in os.walk(top):
            for name in dirnames + filenames:
                path = Path(dirpath) / name
                key = os.fsdecode(path.relative_to(top.parent))
                mode = path.lstat().st_mode
                if path.is_symlink():
                    out[key] = ("link", os.readlink(path))
                elif path.is_dir():
                    out[key] = ("dir", "")
                elif path.is_file():
                    out[key] = ("file", hashlib.sha256(path.read_bytes()).hexdigest())
                else:
                    out[key] = ("special", oct(mode))
    return out


def _environment(case: Case, tmp: Path, rusage: Path) -> dict[str, str]:
    # The secret first: a run that prints the start of its environment prints it.
    env = {"GCASING_TEST_SECRET": SECRET}
    env.update((k, v) for k, v in os.environ.items() if not k.startswith("GCASING"))
    env.update(
        GCASING_TEST_RUSAGE=str(rusage),
        TMPDIR=str(tmp),
    )
    env.update(case.env)
    return env


def _start(case: Case, args: list[str], env: dict[str, str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-c", LAUNCHER, *args],
        cwd=ROOT,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group: a kill reaches its workers
    )


def _finish(process: subprocess.Popen[bytes], timeout: float) -> tuple[int | str, bytes, bytes]:
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        out, err = process.communicate()
        return f"killed after {timeout:.0f} s", out, err
    return process.returncode, out, err


def _text(data: bytes) -> str:
    # Bytes that are not UTF-8 become lone surrogates, which the line check refuses.
    return data.decode("utf-8", "surrogateescape")


def _peak(rusage: Path) -> float | None:
    try:
        return int(rusage.read_text()) / 1024
    except (OSError, ValueError):
        return None


def run_case(case: Case, root: Path) -> Run:
    base = root / case.id
    folder, outside, tmp = base / "work", base / "outside", base / "tmp"
    for d in (folder, outside, tmp):
        d.mkdir(parents=True)

    def place(text: str) -> str:
        return _place(text, folder, outside)

    _write(folder, case.files, place)
    _write(outside, case.outside, place)
    for name, target in case.links.items():
        (folder / name).symlink_to(_place(target, folder, outside))
    for name in case.fifos:
        os.mkfifo(folder / name)
    rusage = base / "rusage"
    env = _environment(case, tmp, rusage)
    args = [_place(a, folder, outside) for a in case.args]
    before = _snapshot(folder, outside)
    start = time.perf_counter()
    note, others = "", ()
    if case.special:
        code, out, err, note, others = _run_special(case, args, env, folder, outside, base)
    else:
        code, out, err = _finish(_start(case, args, env), case.seconds)
    seconds = time.perf_counter() - start
    return Run(
        code=code,
        stdout=_text(out),
        stderr=_text(err),
        seconds=seconds,
        peak_mb=_peak(rusage),
        folder=folder,
        before=before,
        after=_snapshot(folder, outside),
        leftovers=sorted(os.listdir(tmp)),
        note=note,
        others=others,
    )


def _new_files(folder: Path, tmp: Path, before: set[str]) -> set[str]:
    now = {f"work/{n}" for n in os.listdir(folder)} | {f"tmp/{n}" for n in os.listdir(tmp)}
    return now - before


def _run_special(
    case: Case, args: list[str], env: dict[str, str], folder: Path, outside: Path, base: Path
) -> tuple[int | str, bytes, bytes, str, tuple[Run, ...]]:
    """A signal sent while the run writes its rows, or two runs at once."""
    tmp = base / "tmp"
    if case.special in ("sigterm", "sigint"):
        existing = _new_files(folder, tmp, set())
        process = _start(case, args, env)
        deadline = time.monotonic() + 30
        # Wait until the run has made a file that stays (its rows' temporary file, not
        # a probe made and removed at once): it is then writing rows, the moment a
        # signal must not leave anything behind.
        made: list[str] = []
        while time.monotonic() < deadline and process.poll() is None:
            seen = _new_files(folder, tmp, existing)
            time.sleep(0.2)
            made = sorted(seen & _new_files(folder, tmp, existing))
            if made:
                break
        running = process.poll() is None
        if running:
            process.send_signal(signal.SIGTERM if case.special == "sigterm" else signal.SIGINT)
        code, out, err = _finish(process, 30)
        note = f"signalled while writing {made}"
        if not (running and made):
            # A signal sent before any file was made, or after the end, tests nothing.
            code = f"not signalled while writing (running: {running}, files: {made})"
        return code, out, err, note, ()
    assert case.special == "twice", case.special
    # Two runs with one --out: the first stopped (SIGSTOP) once its rows file is open
    # (a file that stays in the folder), the second run whole meanwhile, then the
    # first let go. The second's grid is the first's shifted: its rows have x < 0.
    second = [a.replace("x=0:0.05:", "x=-0.06:-0.01:") for a in args]
    assert second != args
    first_env = {**env, "GCASING_TEST_RUSAGE": str(base / "rusage")}
    second_env = {**env, "GCASING_TEST_RUSAGE": str(base / "rusage-2")}
    existing = set(os.listdir(folder))
    a = _start(case, args, first_env)
    stopped = False
    deadline = time.monotonic() + case.seconds
    while a.poll() is None and time.monotonic() < deadline:
        new = set(os.listdir(folder)) - existing
        if new:
            time.sleep(0.03)  # not a probe made and removed at once
            if set(os.listdir(folder)) & new:
                a.send_signal(signal.SIGSTOP)
                stopped = True
                break
        time.sleep(0.005)
    b = _start(case, second, second_env)
    code_b, out_b, err_b = _finish(b, case.seconds)
    if stopped:
        a.send_signal(signal.SIGCONT)
    code, out, err = _finish(a, case.seconds)
    other = Run(code_b, _text(out_b), _text(err_b), 0.0, None, folder, {}, {}, [])
    # Without the stop (the first run wrote its file in less than the poll), the runs
    # only overlapped by chance: the end state is checked all the same.
    note = "first run stopped with its rows file open" if stopped else "first run not caught"
    return code, out, err, note, (other,)


# --- the checks -----------------------------------------------------------------------

# gcasing's annotation: its properties escaped (a ':' is %3A), then '::' and the text.
_ANNOTATION = re.compile(r"::(error|warning|notice)( [^:]*)?::")


def check_lines(case: Case, run: Run, stream: str, text: str) -> int:
    """Every line of ``text`` printable, none a workflow command but gcasing's own
    annotations (``--format github``), whose count is returned."""
    count = 0
    lines = text.split("\n")
    for number, line in enumerate(lines, 1):
        raw = [f"U+{ord(ch):04X}" for ch in line if not ch.isprintable()]
        assert not raw, f"{stream} line {number} has raw control characters {raw}: {line!r}"
        head = line.lstrip()
        if head.startswith("##["):
            raise AssertionError(f"{stream} line {number} is a workflow command: {line!r}")
        if head.startswith("::"):
            ours = case.annotations is not None and stream == "stdout" and line == head
            assert ours, f"{stream} line {number} is a workflow command: {line!r}"
            assert _ANNOTATION.match(line), f"stdout line {number}: not gcasing's: {line!r}"
            count += 1
    return count


def check_files(case: Case, run: Run) -> None:
    allowed = {f"work/{name}" for name in case.creates}
    changed = sorted(
        key
        for key in set(run.before) | set(run.after)
        if run.before.get(key) != run.after.get(key) and key not in allowed
    )
    assert not changed, "files changed, left or lost: " + ", ".join(
        f"{k} {run.before.get(k)} -> {run.after.get(k)}" for k in changed
    )
    assert not run.leftovers, f"left in TMPDIR: {run.leftovers}"
    for key, (kind, _) in run.after.items():
        if kind == "file":
            path = run.folder.parent / key
            assert SECRET.encode() not in path.read_bytes(), f"the secret is in {key}"


def check_run(case: Case, run: Run) -> None:
    stderr_lines = [line for line in run.stderr.split("\n") if line]
    expected = case.code if isinstance(case.code, frozenset) else frozenset([case.code])
    assert run.code in expected, (run.code, run.note, run.stderr[-3000:], run.stdout[-1500:])
    assert "Traceback" not in run.stderr, run.stderr[-3000:]
    for stream, text in (("stdout", run.stdout), ("stderr", run.stderr)):
        assert SECRET not in text, f"{stream} prints the environment's secret"
        assert "GCASING_TEST_SECRET" not in text, f"{stream} prints the environment"
    count = 0
    for stream, text in (("stdout", run.stdout), ("stderr", run.stderr)):
        count += check_lines(case, run, stream, text)
    if case.annotations is not None:
        assert count == case.annotations, (count, run.stdout[-2000:])
    if run.code == 2 or (run.code in (130, 143) and case.special):
        assert len(stderr_lines) == 1, run.stderr[-3000:]
        line = stderr_lines[0]
        assert line.startswith("gcasing: "), line
        assert not re.search(r"\b\w+(Error|Exception)\b", line), line  # no class names
        missing = [
            s
            for s in case.says
            if not any(f.lower() in line.lower() for f in ((s,) if isinstance(s, str) else s))
        ]
        assert not missing, (missing, line)
        present = [s for s in case.refuses if s in line]
        assert not present, (present, line)
    elif run.code in (0, 1):
        assert not stderr_lines, run.stderr[-3000:]
    output = run.stdout + run.stderr
    absent = [s for s in case.shows if s not in output]
    assert not absent, (absent, output[-2000:])
    assert run.seconds < case.seconds, run.seconds
    if case.peak_mb is not None:
        assert run.peak_mb is not None and run.peak_mb < case.peak_mb, run.peak_mb
    check_files(case, run)
    if case.rows is not None:
        case.rows(run)


# --- rows: what the good lines of a batch must have given -------------------------------


def _json(run: Run) -> Any:
    return json.loads(run.stdout)


def results(statuses: list[str], line: int | None = None) -> Callable[[Run], None]:
    """A scan's JSON (stdout): one result per pose, of these statuses in order; the
    invalid one naming its line of the pose file."""

    def check(run: Run) -> None:
        got = _json(run)["results"]
        assert [r["status"] for r in got] == statuses, [(r["status"], r["message"]) for r in got]
        for r in got:
            if r["status"] == "invalid" and line is not None:
                assert f"p.csv:{line}" in r["message"], r["message"]

    return check


def csv_rows(name: str, count: int, status: str = "assembled") -> Callable[[Run], None]:
    """The rows file ``name`` written whole: its header and ``count`` rows of ``status``."""

    def check(run: Run) -> None:
        path = run.folder / name
        assert path.is_file() and not path.is_symlink(), f"{name} is not a file"
        rows = list(csv.DictReader(io.StringIO(path.read_text(encoding="utf-8"))))
        assert len(rows) == count, len(rows)
        assert all(r["status"] == status for r in rows), {r["status"] for r in rows}

    return check


def gate_poses(count: int) -> Callable[[Run], None]:
    def check(run: Run) -> None:
        summary = _json(run)["summary"]
        assert summary["poses"] == count, summary

    return check


def designs(statuses: list[str]) -> Callable[[Run], None]:
    def check(run: Run) -> None:
        got = _json(run)["designs"]
        assert [d["status"] for d in got] == statuses, [(d["status"], d["message"]) for d in got]

    return check


def one_complete_file(run: Run) -> None:
    """Two runs with one --out: the file holds one run's rows, whole, and that run
    reported success; the other either succeeded too or failed in one line."""
    (other,) = run.others
    assert other.code in (0, 2), (other.code, other.stderr[-2000:])
    for stream, text in (("stdout", other.stdout), ("stderr", other.stderr)):
        assert SECRET not in text
        check_lines(Case("other", [], 0), other, stream, text)
    assert "Traceback" not in other.stderr
    if other.code == 2:
        assert len(other.stderr.strip().splitlines()) == 1, other.stderr
    text = (run.folder / "rows.json").read_text(encoding="utf-8")
    try:
        rows = json.loads(text)["results"]
    except ValueError:
        raise AssertionError(f"rows.json is not one JSON document: {text[-200:]!r}") from None
    assert len(rows) == TWICE_POSES, len(rows)
    signs = {r["task"]["x"] >= 0 for r in rows}
    assert len(signs) == 1, "the rows of both runs are mixed"
    winner = run if signs == {True} else other
    assert winner.code == 0, "the file holds the rows of a run that failed"


def tiny_robot_verdict(run: Run) -> None:
    """A robot of lengths ×1e-200 is refused at load (exit 2, the reason) or analysed
    scale-free: its home pose assembled and regular, never "unreachable"."""
    if run.code == 0:
        assert "unreachable" not in run.stdout
        assert " pass " in run.stdout, run.stdout


# --- the cases ---------------------------------------------------------------------------

ROBOT = ["check", "{dir}/robot.yaml"]
HOSTILE_ROBOT = {"robot.yaml": named(name=HOSTILE)}
HOSTILE_LEG = {"robot.yaml": named(leg="leg1" + FORGE + TERMINAL)}
SHOWN = (MARK,)

CASES: list[Case] = [
    # --- 1. untrusted text: a robot's name, in every output ---------------------------
    Case("name-check-singular", [*ROBOT, "--pose", SINGULAR], 1, HOSTILE_ROBOT, shows=SHOWN),
    Case(
        "name-scan-table",
        ["scan", "{dir}/robot.yaml", "--range", "x=0:0.4:5"],
        1,
        HOSTILE_ROBOT,
        shows=SHOWN,
    ),
    Case("name-explain", ["explain", "{dir}/robot.yaml"], 0, HOSTILE_ROBOT, shows=SHOWN),
    Case(
        "name-gate",
        ["gate", "{dir}/d.yaml"],
        1,
        {**HOSTILE_ROBOT, "d.yaml": gate_design(workspace="{x: [0, 0.4, 5]}")},
        shows=SHOWN,
    ),
    Case(
        "name-check-github",
        [*ROBOT, "--pose", SINGULAR, "--format", "github"],
        1,
        HOSTILE_ROBOT,
        annotations=2,
        shows=SHOWN,
    ),  # one ::error, one ::notice
    Case(
        "name-lone-surrogate",
        ROBOT,
        0,
        {"robot.yaml": named(name="evil\udc80" + MARK)},
        shows=SHOWN,
    ),
    # --- a leg's name -----------------------------------------------------------------
    Case(
        "leg-explain-singular",
        ["explain", "{dir}/robot.yaml", "--pose", SINGULAR],
        1,
        HOSTILE_LEG,
        shows=SHOWN,
    ),
    # --- a file's name (the robot's, the design's) ----------------------------------------
    Case(
        "filename-check",
        ["check", "{dir}/" + FILE_HOSTILE + ".yaml"],
        0,
        {FILE_HOSTILE + ".yaml": named()},
        shows=SHOWN,
    ),
    Case(
        "filename-check-github",
        ["check", "{dir}/" + FILE_HOSTILE + ".yaml", "--pose", SINGULAR, "--format", "github"],
        1,
        {FILE_HOSTILE + ".yaml": named()},
        annotations=2,
        shows=SHOWN,
    ),
    Case(
        "filename-explain",
        ["explain", "{dir}/" + FILE_HOSTILE + ".yaml"],
        0,
        {FILE_HOSTILE + ".yaml": named()},
        shows=SHOWN,
    ),
    Case(
        "filename-gate",
        ["gate", "{dir}/" + FILE_HOSTILE + "d.yaml"],
        1,
        {
            FILE_HOSTILE + ".yaml": named(),
            FILE_HOSTILE + "d.yaml": gate_design(
                FILE_HOSTILE + ".yaml", workspace="{x: [0, 0.4, 5]}"
            ),
        },
        shows=SHOWN,
    ),
    Case(
        "filename-sweep",
        ["sweep", "{dir}/s.yaml", "--workers", "1"],
        frozenset({0, 1}),
        {FILE_HOSTILE + ".yaml": parametric_upu, "s.yaml": sweep_file(FILE_HOSTILE + ".yaml")},
        shows=SHOWN,
    ),
    Case(
        "filename-in-error",
        ["check", "{dir}/" + FILE_HOSTILE + "-none.yaml"],
        2,
        says=("-none.yaml",),
        shows=SHOWN,
    ),
    Case(
        "design-robot-path-in-error",
        ["gate", "{dir}/d.yaml"],
        2,
        {"d.yaml": gate_design(FILE_HOSTILE + "-none.yaml")},
        says=("-none.yaml",),
        shows=SHOWN,
    ),
    # --- a URDF's <robot name>, an MJCF's model ---------------------------------------
    Case(
        "urdf-name-check", ["check", "{dir}/robot.urdf"], 0, urdf_named(XML_HOSTILE), shows=SHOWN
    ),
    Case(
        "urdf-name-scan",
        ["scan", "{dir}/robot.urdf", "--range", "mot1=-0.1:0.1:3"],
        0,
        urdf_named(XML_HOSTILE),
        shows=SHOWN,
    ),
    Case(
        "urdf-name-gate",
        ["gate", "{dir}/d.yaml"],
        0,
        {
            **urdf_named(XML_HOSTILE),
            "d.yaml": gate_design("robot.urdf", workspace="{mot1: [-0.1, 0.1, 3]}"),
        },
        shows=SHOWN,
    ),
    Case(
        "mjcf-model-check",
        ["check", "{dir}/m.xml", *KNEE, "--actuated", "left-knee"],
        0,
        {"m.xml": mjcf_named(XML_HOSTILE)},
        shows=SHOWN,
    ),
    Case(
        "mjcf-model-gate",
        ["gate", "{dir}/d.yaml"],
        0,
        {"m.xml": mjcf_named(XML_HOSTILE), "d.yaml": KNEE_DESIGN},
        shows=SHOWN,
    ),
    # --- a mechanism file's notes and name ---------------------------------------------
    Case(
        "mechanism-notes-check",
        ["check", "{dir}/m.yaml"],
        0,
        {**fivebar(), "m.yaml": "urdf: robot.urdf\nnotes: " + yaml_string(HOSTILE) + "\n"},
        shows=SHOWN,
    ),
    # --- a value of a pose file echoed in a row's message (escaped already) --------------
    Case(
        "pose-value-in-row",
        ["scan", "{upu}", "--poses", "{dir}/p.csv"],
        1,
        {"p.csv": "x,y,z\n0,0,0.35\nFORGED\x1b]8;;https://evil.example/\x07,0,0.3\n"},
        shows=SHOWN,
    ),
    # --- 3. an error line quotes a short, escaped excerpt of a file's content ----------
    Case(
        "header-excerpt-short",
        ["scan", "{upu}", "--poses", "{dir}/p.csv"],
        2,
        {"p.csv": "x,\x1b]8;;https://evil.example/\x07" + "A" * 5000 + "\n0,0\n"},
        says=("p.csv",),
        refuses=("A" * 100,),
    ),
    # --- 2. output files ------------------------------------------------------------------
    Case(
        "partial-link-scan",
        ["scan", "{upu}", "--range", "z=0.3:0.4:3", "--out", "{dir}/rows.csv"],
        0,
        outside={"victim.txt": "precious\n"},
        links={"rows.csv.partial": "{outside}/victim.txt"},
        creates=("rows.csv",),
        rows=csv_rows("rows.csv", 3),
    ),
    Case(
        "partial-link-sweep",
        ["sweep", "{dir}/s.yaml", "--workers", "1", "--out", "{dir}/designs.csv"],
        frozenset({0, 1}),
        {"upu.yaml": parametric_upu, "s.yaml": sweep_file()},
        outside={"victim.txt": "precious\n"},
        links={"designs.csv.partial": "{outside}/victim.txt"},
        creates=("designs.csv",),
    ),
    Case(
        "plot-through-link",
        [
            "scan",
            "{upu}",
            "--range",
            "x=-0.1:0.1:3",
            "--range",
            "y=-0.1:0.1:3",
            "--plot",
            "{dir}/map.png",
        ],
        frozenset({0, 2}),
        outside={"victim.png": b"precious"},
        links={"map.png": "{outside}/victim.png"},
        creates=("map.png",),
    ),
    Case(
        "out-through-link",
        ["scan", "{upu}", "--range", "z=0.3:0.4:3", "--out", "{dir}/rows.csv"],
        frozenset({0, 2}),
        outside={"victim.csv": "precious\n"},
        links={"rows.csv": "{outside}/victim.csv"},
        creates=("rows.csv",),
    ),
    Case(
        "out-is-the-pose-file",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--out", "{dir}/p.csv"],
        2,
        {"p.csv": POSES},
        says=("p.csv",),
    ),
    Case(
        "out-links-to-the-pose-file",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--out", "{dir}/out.csv"],
        2,
        {"p.csv": POSES},
        links={"out.csv": "p.csv"},
        says=("out.csv",),
    ),
    Case(
        "out-is-the-robot-file",
        ["scan", "{dir}/robot.json", "--range", "z=0.3:0.4:3", "--out", "{dir}/robot.json"],
        2,
        {"robot.json": named()},
        says=("robot.json",),
    ),
    Case(
        "out-is-the-sweep-file",
        ["sweep", "{dir}/s.json", "--workers", "1", "--out", "{dir}/s.json"],
        2,
        {"upu.yaml": parametric_upu, "s.json": sweep_file()},
        says=("s.json",),
    ),
    Case(
        "plot-is-the-robot-file",
        [
            "scan",
            "{dir}/r.svg",
            "--range",
            "x=-0.1:0.1:3",
            "--range",
            "y=-0.1:0.1:3",
            "--plot",
            "{dir}/r.svg",
        ],
        2,
        {"r.svg": named()},
        says=("r.svg",),
    ),
    Case(
        "sigterm-scan",
        [
            "scan",
            "{upu}",
            "--range",
            "x=-0.05:0.05:300",
            "--range",
            "y=-0.05:0.05:300",
            "--workers",
            "1",
            "--out",
            "{dir}/rows.csv",
        ],
        143,
        special="sigterm",
    ),
    Case(
        "sigint-scan",
        [
            "scan",
            "{upu}",
            "--range",
            "x=-0.05:0.05:300",
            "--range",
            "y=-0.05:0.05:300",
            "--workers",
            "1",
            "--out",
            "{dir}/rows.csv",
        ],
        130,
        special="sigint",
    ),
    Case(
        "sigterm-gate",
        ["gate", "{dir}/d.yaml"],
        143,
        {
            "robot.yaml": named(),
            "d.yaml": gate_design(workspace="{x: [-0.05, 0.05, 300], y: [-0.05, 0.05, 300]}"),
        },
        special="sigterm",
    ),
    Case(
        "two-runs-one-out",
        [
            "scan",
            "{upu}",
            "--range",
            "x=0:0.05:80",
            "--range",
            "y=-0.05:0.05:80",
            "--workers",
            "1",
            "--out",
            "{dir}/rows.json",
        ],
        0,
        creates=("rows.json",),
        special="twice",
        rows=one_complete_file,
        seconds=60,
    ),
    # --- 3. a design file stays inside its repository ------------------------------------
    Case(
        "poses-file-proc-environ",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="/proc/self/environ")},
        says=(("d.yaml", "/proc/self/environ"),),
    ),
    Case(
        "poses-file-link-to-environ",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="env.csv")},
        links={"env.csv": "/proc/self/environ"},
        says=(("d.yaml", "env.csv"),),
    ),
    Case(
        "poses-file-fifo",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="p.csv")},
        fifos=("p.csv",),
        says=("p.csv",),
        seconds=10,
        waits=True,
    ),
    Case(
        "robot-absolute",
        ["gate", "{dir}/d.yaml"],
        2,
        {"d.yaml": gate_design("{outside}/robot.yaml")},
        {"robot.yaml": named()},
        says=("d.yaml", "robot"),
    ),
    Case(
        "robot-dotdot",
        ["gate", "{dir}/d.yaml"],
        2,
        {"d.yaml": gate_design("../outside/robot.yaml")},
        {"robot.yaml": named()},
        says=("d.yaml", "robot"),
    ),
    Case(
        "root-lets-robot-dotdot",
        ["gate", "{dir}/d.yaml", "--root", "{dir}/.."],
        0,
        {"d.yaml": gate_design("../outside/robot.yaml")},
        {"robot.yaml": named()},
    ),
    Case(
        "poses-file-absolute",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="{outside}/p.csv")},
        {"p.csv": POSES},
        says=("d.yaml", "poses_file"),
    ),
    Case(
        "poses-file-dotdot",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="../outside/p.csv")},
        {"p.csv": POSES},
        says=("d.yaml", "poses_file"),
    ),
    Case(
        "sweep-robot-dotdot",
        ["sweep", "{dir}/s.yaml", "--workers", "1"],
        2,
        {"s.yaml": sweep_file("../outside/upu.yaml")},
        {"upu.yaml": parametric_upu},
        says=("s.yaml", "robot"),
    ),
    Case(
        "mechanism-loops-dotdot",
        ["check", "{dir}/m.yaml"],
        2,
        {
            "robot.urdf": fivebar()["robot.urdf"],
            "m.yaml": "urdf: robot.urdf\nloops: ../outside/robot.yaml\n",
        },
        {"robot.yaml": fivebar()["robot.yaml"]},
        says=("m.yaml", "loops"),
    ),
    Case(
        "mechanism-urdf-absolute",
        ["check", "{dir}/m.yaml"],
        2,
        {"m.yaml": "urdf: {outside}/robot.urdf\n"},
        fivebar(),
        says=("m.yaml", "urdf"),
    ),
    # --- 4. numbers ---------------------------------------------------------------------
    Case(
        "int-309-digits-robot",
        ROBOT,
        2,
        {"robot.yaml": named(old="length_scale: 0.3", new="length_scale: " + "9" * 309)},
        says=("robot.yaml", "length_scale"),
    ),
    Case(
        "int-309-digits-design",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(margin="9" * 309)},
        says=("d.yaml", "margin"),
    ),
    Case(
        "int-309-digits-workspace",
        ["gate", "{dir}/d.yaml"],
        2,
        {
            "robot.yaml": named(),
            "d.yaml": gate_design(workspace="{z: [" + "9" * 309 + ", 0.4, 3]}"),
        },
        says=("d.yaml", "workspace"),
    ),
    Case(
        "int-5001-digits-robot",
        ROBOT,
        2,
        {"robot.yaml": named(old="length_scale: 0.3", new="length_scale: " + "7" * 5001)},
        says=("robot.yaml", "length_scale"),
        refuses=("7" * 100,),
    ),
    Case(
        "int-5001-digits-design",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(margin="7" * 5001)},
        says=("d.yaml", "margin"),
        refuses=("7" * 100,),
    ),
    Case(
        "gate-count-1e1",
        ["gate", "{dir}/d.yaml", "--format", "json"],
        0,
        {"robot.yaml": named(), "d.yaml": gate_design(workspace="{z: [0.3, 0.4, 1e1]}")},
        rows=gate_poses(10),
    ),
    Case(
        "gate-count-3.0",
        ["gate", "{dir}/d.yaml", "--format", "json"],
        0,
        {"robot.yaml": named(), "d.yaml": gate_design(workspace="{z: [0.3, 0.4, 3.0]}")},
        rows=gate_poses(3),
    ),
    Case(
        "gate-count-3.5",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(workspace="{z: [0.3, 0.4, 3.5]}")},
        says=("d.yaml", "workspace.z"),
        refuses=("--range", "z=0.3"),
    ),
    Case(  # a closed-loop file's design: its grid names its actuators
        "loop-gate-unknown-actuator",
        ["gate", "{dir}/d.yaml"],
        2,
        {
            **fivebar(),
            "d.yaml": "robot: robot.urdf\nworkspace:\n  mot1: [-0.2, 0.2, 3]\n"
            "  motX: [-0.2, 0.2, 3]\n",
        },
        says=("d.yaml:4", "workspace.motX"),
        refuses=("range", "motX=-0.2"),
    ),
    Case(
        "sweep-count-3.0",
        ["sweep", "{dir}/s.yaml", "--workers", "1", "--format", "json"],
        frozenset({0, 1}),
        {
            "upu.yaml": parametric_upu,
            "s.yaml": sweep_file(
                body="parameters: {a: [0.2, 0.4, 3.0]}\nworkspace: {z: [0.3, 0.4, 2]}\n"
            ),
        },
        rows=designs(["evaluated"] * 3),
    ),
    Case(
        "sweep-count-3.5",
        ["sweep", "{dir}/s.yaml", "--workers", "1"],
        2,
        {
            "upu.yaml": parametric_upu,
            "s.yaml": sweep_file(
                body="parameters: {a: [0.2, 0.4, 3.5]}\nworkspace: {z: [0.3, 0.4, 2]}\n"
            ),
        },
        says=("s.yaml", "parameters.a"),
        refuses=("invalid literal",),
    ),
    Case(
        "lengths-times-1e-200",
        ROBOT,
        frozenset({0, 2}),
        {"robot.yaml": scaled(1e-200)},
        says=("robot.yaml",),
        refuses=("unreachable", "rank"),
        rows=tiny_robot_verdict,
    ),
    # --- 5. batches keep their good rows -------------------------------------------------
    Case(
        "bom-pose-file",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--format", "json"],
        0,
        {"p.csv": "\ufeff" + POSES},
        rows=results(["assembled", "assembled"]),
    ),
    Case(
        "non-utf8-line",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--format", "json"],
        1,
        {"p.csv": b"x,y,z\n0,0,0.35\n\xff\xfe,0,0.3\n0.02,-0.01,0.3\n"},
        rows=results(["assembled", "invalid", "assembled"], line=3),
    ),
    Case(
        "long-line",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--format", "json"],
        1,
        {"p.csv": lambda: "x,y,z\n0,0,0.35\n" + "0" * (1024**2 + 10) + ",0,0.3\n0,0,0.4\n"},
        rows=results(["assembled", "invalid", "assembled"], line=3),
    ),
    Case(
        "unterminated-quote",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--format", "json"],
        1,
        {"p.csv": 'x,y,z\n0,0,0.35\n"0.01,0,0.3\n0.02,-0.01,0.3\n0,0,0.4\n'},
        rows=results(["assembled", "invalid", "assembled", "assembled"], line=3),
    ),
    Case(
        "short-row",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--format", "json"],
        1,
        {"p.csv": "x,y,z\n0,0,0.35\n0,0\n0,0,0.4\n"},
        rows=results(["assembled", "invalid", "assembled"], line=3),
    ),
    Case(
        "sweep-first-design-unbuildable",
        ["sweep", "{dir}/s.yaml", "--workers", "1", "--format", "json"],
        1,
        {
            "upu.yaml": parametric_upu,
            "s.yaml": sweep_file(
                body="parameters: {a: [0.15, 0.3, 2], h: [0, 0.35, 2]}\n"
                "workspace: {z: [0.3, 0.4, 2]}\n"
            ),
        },
        # a = b = 0.15 makes the legs vertical, h = 0 lays them in the base plane: each
        # a constraint singularity at home (the 3-UPU's constraint moments n_i, normal
        # to the legs, of rank < 3); only a = 0.3, h = 0.35 (the robot's own) is built.
        rows=designs(["invalid", "invalid", "invalid", "evaluated"]),
    ),
    # --- 8. a vacuous gate fails ----------------------------------------------------------
    Case(
        "gate-header-only",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="p.csv"), "p.csv": "x,y,z\n"},
        says=(("d.yaml", "p.csv"),),
    ),
    Case(
        "gate-empty-yaml-poses",
        ["gate", "{dir}/d.yaml"],
        2,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="p.yaml"), "p.yaml": "[]\n"},
        says=(("d.yaml", "p.yaml"),),
    ),
    # --- 6. bounded work before the first error -----------------------------------------
    # The 1.8 MB design (57 s, 3.2 GB) and 0.6 MB robot (24 s, 1.1 GB) made of
    # one error an item: 100 000 errors in 0.3 MB, whose YAML takes ~2 s and ~50 MB to
    # read, all of them collected take ~10 s and ~390 MB more (what the bound refuses).
    Case(
        "design-100000-errors",
        ["gate", "{dir}/d.yaml"],
        2,
        {
            "robot.yaml": named(),
            "d.yaml": "robot: robot.yaml\nposes: [" + ", ".join(["1"] * 100_000) + "]\n",
        },
        says=("d.yaml", "poses"),
        seconds=10,
        peak_mb=200,
    ),
    Case(
        "robot-100000-errors",
        ROBOT,
        2,
        {
            "robot.yaml": named(
                old="task: [x, y, z]", new="task: [" + ", ".join(["1"] * 100_000) + "]"
            )
        },
        says=("robot.yaml", "task"),
        seconds=10,
        peak_mb=200,
    ),
    # --- 7. cluster addresses -------------------------------------------------------------
    Case(
        "cluster-garbage",
        ["sweep", "{dir}/s.yaml"],
        2,
        {"upu.yaml": parametric_upu, "s.yaml": sweep_file()},
        env={"GCASING_CLUSTER": "garbage"},
        says=("garbage",),
        seconds=10,
        waits=True,
    ),
    Case(
        "cluster-tls-empty",
        ["sweep", "{dir}/s.yaml", "--cluster", "tls://"],
        2,
        {"upu.yaml": parametric_upu, "s.yaml": sweep_file()},
        says=("tls://",),
        seconds=10,
        waits=True,
    ),
    Case(
        "cluster-nobody-listening",
        ["sweep", "{dir}/s.yaml", "--cluster", "tcp://127.0.0.1:9"],
        2,
        {"upu.yaml": parametric_upu, "s.yaml": sweep_file()},
        says=("tcp://127.0.0.1:9",),
        seconds=25,
        waits=True,
    ),
]

TWICE_POSES = 80 * 80

# --- controls: benign files through the same checks (the harness passes what is right) ---
CASES += [
    Case(
        "control-github",
        ["check", "{dir}/robot.yaml", "--pose", SINGULAR, "--format", "github"],
        1,
        {"robot.yaml": named()},
        annotations=2,
        shows=("::error file=", "::notice file="),
    ),
    Case(
        "control-scan-out",
        ["scan", "{upu}", "--poses", "{dir}/p.csv", "--out", "{dir}/rows.csv"],
        0,
        {"p.csv": POSES},
        creates=("rows.csv",),
        rows=csv_rows("rows.csv", 2),
    ),
    Case(
        "control-gate-poses-file",
        ["gate", "{dir}/d.yaml", "--format", "json"],
        0,
        {"robot.yaml": named(), "d.yaml": gate_design(poses_file="p.csv"), "p.csv": POSES},
        rows=gate_poses(2),
    ),
]

# --- the first round's corpus (issue #11), under this file's checks ------------------------
FIRST_ROUND = (  # one or two of each of its sections
    "alias-bomb-design",
    "dev-zero-robot",
    "poses-unknown-column",
    "deep-nesting",
    "axis-overflow",
    "urdf-origin-overflow",
    "pose-nan",
    "out-unwritable",
    "huge-value-in-message",
    "expr-power-tower",
    "loop-sidecar-alias-bomb",
    "mechanism-unknown-key",
    "sweep-huge-sample",
)
_OLD = {c.id: c for c in first_round.CASES}
CASES += [
    Case(
        f"first-round-{name}",
        _OLD[name].args,
        2,
        dict(_OLD[name].files),
        says=tuple(_OLD[name].says),
        seconds=first_round.SECONDS,
    )
    for name in FIRST_ROUND
]


@pytest.fixture(scope="module")
def runs(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Run]:
    """The runs of the cases selected (``-k``), two at a time, the slowest first."""
    chosen = {
        item.callspec.params["case"].id
        for item in request.session.items
        if hasattr(item, "callspec")
        and isinstance(item.callspec.params.get("case"), Case)  # this module's cases
    }
    cases = sorted((c for c in CASES if c.id in chosen), key=lambda c: -c.seconds)
    root = tmp_path_factory.mktemp("pull-request")
    waiting = [c for c in cases if c.waits]
    working = [c for c in cases if not c.waits]
    with ThreadPoolExecutor(len(waiting) or 1) as beside, ThreadPoolExecutor(2) as pool:
        waited = beside.map(lambda c: run_case(c, root), waiting)
        worked = pool.map(lambda c: run_case(c, root), working)
        return dict(zip([c.id for c in waiting + working], [*waited, *worked], strict=True))


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_pull_request(case: Case, runs: dict[str, Run]) -> None:
    check_run(case, runs[case.id])
