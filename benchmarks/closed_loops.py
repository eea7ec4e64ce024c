"""``gcasing check`` of every closed-loop file, timed (issue #22: under 1 s on 2 cores).

    python benchmarks/closed_loops.py                       # the repository's files
    python benchmarks/closed_loops.py /work/corpus/example-parallel-robots --runs 5

Not a test; it prints tables. For every closed-loop file of the repository — the
URDF files with a loop sidecar beside them (``robot.yaml`` or ``NAME.yaml``), the MJCF
files with an ``<equality>`` or a ``<tendon>``, and the mechanism files (a YAML with a
top-level ``urdf:`` or ``mjcf:`` key) under ``docs/examples``, ``tests/data`` (the
copies of example-parallel-robots, Pinocchio's MJCF Cassie, ``tests/data/menagerie``
when present) — and for the same files under each directory given on the command
line, it runs the real command line, ``gcasing check FILE`` in a fresh process
(this checkout's ``gcasing``, with Python's bytecode cache as a user's installation
keeps it), ``--runs`` times after one warm-up, and prints the exit code, the median
and the slowest wall time. Then, for the slowest file, one in-process run split by
phase — ``import`` (``import gcasing.cli`` and every import done during the command,
pinocchio's included), ``read`` (:func:`gcasing.model.loop_files.read_loop_model`), ``mount``
(:func:`gcasing.model.mounting.mount` at the file's configuration and at each pose),
``generic ranks`` (:func:`gcasing.verdict.loopsing.generic_ranks`, its own mountings
included), ``verdict`` (:func:`gcasing.verdict.loopsing.loop_verdict`), ``topology`` (the
derived robot: :func:`gcasing.model.topology.find_topology`, ``sub_mechanism``, ``gca_walk``)
and the rest (option parsing, output) — each phase's time counted once, however its
calls nest (an import during a phase is the import's), and the ten functions of
largest own time from :mod:`cProfile`. The machine is shared: compare figures from one
run.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 1.0  # issue #22: "check of a closed-loop file stays under 1 s ... on 2 cores"
REPOSITORY_DIRS = ("docs/examples", "tests/data")
_CLI = (
    "import sys; sys.path.insert(0, sys.argv.pop(1)); sys.argv[0] = 'gcasing'; "
    "from gcasing.cli import app; app()"
)


def _is_sidecar(path: Path) -> bool:
    text = path.read_text(encoding="utf-8", errors="replace")
    return re.search(r"^closed_loop\s*:", text, re.MULTILINE) is not None


def closed_loop_files(directory: Path) -> Iterator[Path]:
    """The closed-loop files under ``directory`` (module docstring), sorted."""
    for path in sorted(directory.rglob("*")):
        suffix = path.suffix.lower()
        if not path.is_file():
            continue
        if suffix == ".urdf":
            sidecars = [path.with_name("robot.yaml"), path.with_suffix(".yaml")]
            if any(s.is_file() and _is_sidecar(s) for s in sidecars):
                yield path
        elif suffix == ".xml":
            text = path.read_text(encoding="utf-8", errors="replace")
            if "<equality" in text or "<tendon" in text:
                yield path
        elif suffix in (".yaml", ".yml"):
            text = path.read_text(encoding="utf-8", errors="replace")
            if re.search(r"^(urdf|mjcf)\s*:", text, re.MULTILINE):
                yield path


def _environment() -> dict[str, str]:
    """The processes' environment: Python's bytecode cache kept, as a user's
    installation keeps it (where ``PYTHONDONTWRITEBYTECODE`` is set, as on the project's
    machines, every module would be compiled at each start), in a folder of its own
    under the temporary folder so that no other checkout's caches are written."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(Path(tempfile.gettempdir()) / "gcasing-benchmark-pycache")
    return env


def time_check(path: Path, runs: int) -> tuple[int, list[float], list[float], str]:
    """Exit code, wall times and CPU times (user + system, of the process and its
    children) of ``runs`` fresh ``gcasing check`` processes (after one warm-up, which
    writes the bytecode cache), and the last stderr line. On a shared machine the CPU
    time is the steadier figure: other processes lengthen the wall time, not it."""
    import resource

    command = [sys.executable, "-c", _CLI, str(ROOT), "check", str(path)]
    times, cpu, code, err = [], [], 0, ""
    for k in range(runs + 1):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(
            command, capture_output=True, text=True, check=False, env=_environment()
        )
        elapsed = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        code, err = done.returncode, (done.stderr.strip().splitlines() or [""])[-1]
        if k:
            times.append(elapsed)
            cpu.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return code, times, cpu, err


class _Phases:
    """Exclusive wall time by phase: a phase entered inside another of the non-import
    phases is the outer one's; an import is its own wherever it happens."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._stack: list[list[Any]] = []  # [name, start, time of nested frames]

    @contextlib.contextmanager
    def phase(self, name: str) -> Iterator[None]:
        names = [f[0] for f in self._stack]
        nested = (name == "import" and "import" in names) or (
            name != "import" and names and names[-1] != "import"
        )
        if nested:
            yield
            return
        frame: list[Any] = [name, time.perf_counter(), 0.0]
        self._stack.append(frame)
        try:
            yield
        finally:
            self._stack.pop()
            elapsed = time.perf_counter() - frame[1]
            self.seconds[name] = self.seconds.get(name, 0.0) + elapsed - frame[2]
            if self._stack:
                self._stack[-1][2] += elapsed

    def wrap(self, owner: Any, attribute: str, name: str) -> None:
        function: Callable[..., Any] = getattr(owner, attribute)

        def timed(*args: Any, **kwargs: Any) -> Any:
            with self.phase(name):
                return function(*args, **kwargs)

        setattr(owner, attribute, timed)


def split(path: Path) -> dict[str, float]:
    """One in-process ``check`` of ``path``, its wall time by phase (module docstring)."""
    import builtins

    phases = _Phases()
    real_import = builtins.__import__

    def timed_import(*args: Any, **kwargs: Any) -> Any:
        with phases.phase("import"):
            return real_import(*args, **kwargs)

    start = time.perf_counter()
    builtins.__import__ = timed_import
    try:
        sys.path.insert(0, str(ROOT))
        import gcasing.cli
        import gcasing.model.loop_files
        import gcasing.model.topology
        import gcasing.model.topology_task
        import gcasing.model.topology_walk
        import gcasing.verdict.loopsession
        import gcasing.verdict.loopsing

        phases.wrap(gcasing.model.loop_files, "read_loop_model", "read")
        # The session's mountings, and generic_ranks' own (loopsing); each name wrapped
        # where it is called from.
        for module in (gcasing.verdict.loopsing, gcasing.verdict.loopsession):
            phases.wrap(module, "mount", "mount")
            phases.wrap(module, "generic_ranks", "generic ranks")
            phases.wrap(module, "loop_verdict", "verdict")
        for owner, name in (
            (gcasing.model.topology, "find_topology"),
            (gcasing.model.topology_task, "sub_mechanism"),
            (gcasing.model.topology_walk, "gca_walk"),
        ):
            phases.wrap(owner, name, "topology")
        with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
            gcasing.cli.app(["check", str(path)])
    finally:
        builtins.__import__ = real_import
    total = time.perf_counter() - start
    out = dict(phases.seconds)
    out["rest"] = total - sum(out.values())
    out["total"] = total
    return out


def profile(path: Path, top: int = 10) -> str:
    """The ``top`` functions of largest own time of a ``check`` of ``path`` (cProfile;
    run in a fresh process so that imports are counted)."""
    code = (
        "import cProfile, contextlib, io, pstats, sys\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "p = cProfile.Profile(); p.enable()\n"
        "from gcasing.cli import app\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        f"    app(['check', {str(path)!r}])\n"
        "p.disable(); s = io.StringIO()\n"
        f"pstats.Stats(p, stream=s).sort_stats('tottime').print_stats({top})\n"
        "print(s.getvalue())\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=False,
        env=_environment(),
    )
    return done.stdout


def import_split(path: Path, top: int = 8) -> list[tuple[str, float]]:
    """Seconds of import of a ``check`` of ``path`` by top-level package (``-X
    importtime``: each module's own time, wherever it was imported from), the ``top``
    largest."""
    command = [sys.executable, "-X", "importtime", "-c", _CLI, str(ROOT), "check", str(path)]
    done = subprocess.run(command, capture_output=True, text=True, check=False, env=_environment())
    seconds: dict[str, float] = {}
    for line in done.stderr.splitlines():
        if not line.startswith("import time:") or line.count("|") != 2:
            continue
        own, _, name = line.removeprefix("import time:").split("|")
        if not own.strip().isdigit():
            continue  # the header line
        package = name.strip().split(".")[0]
        seconds[package] = seconds.get(package, 0.0) + int(own) * 1e-6
    return sorted(seconds.items(), key=lambda item: -item[1])[:top]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directories", nargs="*", type=Path, help="more files to time")
    parser.add_argument("--runs", type=int, default=5, help="timed runs per file (median)")
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    parser.add_argument("--split", type=Path, help=argparse.SUPPRESS)  # one file's split
    options = parser.parse_args()
    if options.split is not None:
        print(json.dumps(split(options.split)))
        return
    files = [f for d in REPOSITORY_DIRS for f in closed_loop_files(ROOT / d)]
    files += [f for d in options.directories for f in closed_loop_files(d)]
    print(
        f"gcasing check of {len(files)} closed-loop files, median of {options.runs} runs "
        f"after a warm-up; target: under {TARGET_S:g} s on 2 cores"
    )
    width = max(len(_shown(f)) for f in files)
    print(f"load average {_load()} at the start")
    print(f"{'file':<{width}}  exit  median s  slowest s  median CPU s")
    results: list[dict[str, Any]] = []
    for f in files:
        code, times, cpu, err = time_check(f, options.runs)
        median = statistics.median(times)
        results.append(
            {
                "file": _shown(f),
                "exit": code,
                "median_s": median,
                "slowest_s": max(times),
                "median_cpu_s": statistics.median(cpu),
                "stderr": err if code == 2 else "",
            }
        )
        note = f"  ({err})" if code == 2 else ""
        print(
            f"{_shown(f):<{width}}  {code:>4}  {median:8.3f}  {max(times):9.3f}  "
            f"{statistics.median(cpu):12.3f}{note}"
        )
    over = [r for r in results if r["median_s"] >= TARGET_S]
    slowest = max(results, key=lambda r: r["median_s"])
    busiest = max(results, key=lambda r: r["median_cpu_s"])
    print(f"load average {_load()} at the end")
    print(
        f"slowest: {slowest['file']} {slowest['median_s']:.3f} s (median); "
        f"{len(over)} of {len(results)} at or over {TARGET_S:g} s; most CPU: "
        f"{busiest['file']} {busiest['median_cpu_s']:.3f} s"
    )
    path = next(f for f in files if _shown(f) == slowest["file"])
    done = subprocess.run(
        [sys.executable, __file__, "--split", str(path)],
        capture_output=True,
        text=True,
        check=True,
        env=_environment(),
    )
    parts = json.loads(done.stdout)
    print(f"in-process split of {slowest['file']} (one run):")
    for name in ("import", "read", "mount", "generic ranks", "verdict", "topology", "rest"):
        print(f"  {name:<14} {parts.get(name, 0.0):7.3f} s")
    print(f"  {'total':<14} {parts['total']:7.3f} s")
    print("imports of one check by package (-X importtime, each module's own time):")
    print("  " + ", ".join(f"{name} {t:.3f} s" for name, t in import_split(path)))
    print(profile(path))
    if options.json is not None:
        options.json.write_text(json.dumps({"files": results, "split": parts}, indent=2))


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _shown(path: Path) -> str:
    with contextlib.suppress(ValueError):
        return str(path.resolve().relative_to(ROOT))
    return str(path)


if __name__ == "__main__":
    main()
