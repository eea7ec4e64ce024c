"""Issue #25's acceptance table, measured as a user sees it, in one run (not a test).

    python benchmarks/acceptance.py                  # the 10^6-pose 3-UPU grid: ~10 minutes
    python benchmarks/acceptance.py --side 40 --robot-side 12 --no-big    # quicker

(a) numpy's batched ``det`` of 10^6 random 6 x 6 matrices, in this process;
(b) the 3-UPU grid of the issue (x, y in [-0.1, 0.1], z in [0.3, 0.4], ``--side``
    points each): the hand-written numpy script of ``benchmarks/baselines.py`` as a
    whole process (numpy imported, the closed-form rows, det and the sigma ratio, no
    output file) alternated, ``--runs`` times, with ``gcasing scan ... --out FILE.parquet``
    and ``--out FILE.csv`` (one and two workers), each a fresh process: the median wall
    times, the rates, the ratios to the script, and the CSV scan's rate over (a);
(c) the start-up, a one-pose scan to CSV and to Parquet (import, load, the home
    verdict; a compiled engine's cache hit), median of ``--runs``, and each scan's rate
    net of it;
(d) the peak memory (maximum resident set, ``getrusage`` of the child) of a 10^7-pose
    3-UPU scan to CSV (``--no-big`` skips it);
(e) a sweep of 25 designs x 61 poses of ``robots/3-upu.yaml`` (its parameters a, b), in
    this process: designs per second;
(f) ``gcasing check robots/3-upu.yaml``, wall time, median of ``--runs`` (bytecode
    cached, as a user's installation);
(g) every bundled robot, the SMG's parametric copy and a closed-loop file: a
    ``--robot-side``-per-axis scan around the home pose to CSV, one worker, rate and rate
    net of its start-up.

The machine is shared: compare ratios from one run.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import baselines
import pipeline

ROOT = baselines.ROOT
BOX = ((-0.1, 0.1), (-0.1, 0.1), (0.3, 0.4))  # the 3-UPU grid

# Per robot: the ranges of a small scan around its home pose (inside its workspace).
ROBOTS: dict[str, list[str]] = {
    "3-upu.yaml": ["x=-0.05:0.05", "y=-0.05:0.05", "z=0.3:0.4"],
    "3-rps.yaml": ["z=0.35:0.45", "rx=-0.1:0.1", "ry=-0.1:0.1"],
    "3-prs.yaml": ["z=0.25:0.35", "rx=-0.1:0.1", "ry=-0.1:0.1"],
    "delta-linear.yaml": ["x=-0.04:0.04", "y=-0.04:0.04", "z=-0.05:0.05"],
    "orthoglide.yaml": ["x=-0.05:0.05", "y=-0.05:0.05", "z=-0.05:0.05"],
    "gough-stewart.yaml": ["x=-0.02:0.02", "y=-0.02:0.02", "z=0.48:0.52"],
    "verne.yaml": ["x=-0.02:0.02", "y=-0.02:0.02", "z=-0.02:0.02"],
    "mcgill-smg.yaml": ["x=0.0:0.1", "y=0.25:0.35"],
}
LOOP_FILE = (ROOT / "docs/examples/5bar_linkage/robot.urdf", ["mot1=-0.6:0.6", "mot2=-0.6:0.6"])


def _baseline_script(side: int) -> str:
    bench = str(Path(__file__).parent)
    return (
        f"import sys; sys.path.insert(0, {bench!r}); import baselines; "
        f"g = baselines.geometry('3-upu'); p = baselines.grid({BOX!r}, {side}); "
        f"det, sigma = baselines.baseline('3-upu', g, p); assert len(det) == {side**3}"
    )


# Child processes keep Python's bytecode cache, as a user's installation does (the
# project's machines set PYTHONDONTWRITEBYTECODE; the first run writes the cache).
_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _timed(command: list[str]) -> tuple[float, int]:
    """Wall seconds and exit code of a fresh process."""
    start = time.perf_counter()
    done = subprocess.run(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_ENV, check=False
    )
    return time.perf_counter() - start, done.returncode


def _scan(path: Path, ranges: list[str], out: Path, workers: int) -> list[str]:
    args = [*pipeline._gcasing(), "scan", str(path)]
    for r in ranges:
        args += ["--range", r]
    return [*args, "--out", str(out), "--no-progress", "--workers", str(workers)]


def _box_ranges(side: int) -> list[str]:
    return [f"{c}={lo}:{hi}:{side}" for c, (lo, hi) in zip("xyz", BOX, strict=True)]


def _peak_rss_mb(command: list[str]) -> float:
    """Maximum resident set of a child process (and its children), MiB."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    subprocess.run(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_ENV, check=False
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(before, after) / 1024


def sweep_rate() -> float:
    from gcasing.engine.sweep import RobotText, run_sweep
    from gcasing.model.design import Settings, Workspace
    from gcasing.model.sweep_file import lhs_designs

    values = lhs_designs([(0.20, 0.36), (0.06, 0.18)], 25, seed=1)
    designs = [{"a": a, "b": b} for a, b in values.tolist()]
    factory = RobotText.read(ROOT / "robots" / "3-upu.yaml")
    workspace, settings = Workspace(ranges=["x=0.0:0.3:61"]), Settings(margin=0.004)
    list(run_sweep(factory, designs[:1], workspace, settings))  # imports are not timed
    start = time.perf_counter()
    rows = list(run_sweep(factory, designs, workspace, settings))
    assert len(rows) == 25
    return 25 / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=100, help="points per axis of the grid")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--robot-side", type=int, default=20, help="points per axis in (g)")
    parser.add_argument("--no-big", action="store_true", help="skip the 10^7-pose scan")
    args = parser.parse_args()
    n = args.side**3
    det = pipeline.det_rate()
    print(f"(a) numpy batched det of 10^6 random 6x6: {det:,.0f} per second", flush=True)

    script = [sys.executable, "-c", _baseline_script(args.side)]
    times: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        outs = {kind: Path(tmp) / f"rows.{kind}" for kind in ("parquet", "csv")}
        upu, box = ROOT / "robots/3-upu.yaml", _box_ranges(args.side)
        runs = {
            "numpy script": script,
            "scan parquet 1w": _scan(upu, box, outs["parquet"], 1),
            "scan csv 1w": _scan(upu, box, outs["csv"], 1),
            "scan csv 2w": _scan(upu, box, outs["csv"], 2),
        }
        for command in runs.values():  # a warm-up: the bytecode cache written
            _timed(command)
        for _ in range(args.runs):  # alternated, so the machine's load falls on all alike
            for label, command in runs.items():
                seconds, code = _timed(command)
                if code not in (0, 1):
                    raise RuntimeError(f"{label}: exit code {code}")
                times.setdefault(label, []).append(seconds)
        one = ["x=0:0:1", "y=0:0:1", "z=0.35:0.35:1"]
        start_up = {
            kind: statistics.median(_timed(_scan(upu, one, out, 1))[0] for _ in range(args.runs))
            for kind, out in outs.items()
        }
    base = statistics.median(times["numpy script"])
    print(f"(b) 3-UPU grid {args.side}^3 = {n:,} poses, whole processes, median of {args.runs}")
    print(f"    {'run':<18}{'s':>8}{'poses/s':>12}{'x script':>10}{'net poses/s':>13}")
    for label, ts in times.items():
        t = statistics.median(ts)
        kind = "parquet" if "parquet" in label else "csv"
        net = n / (t - start_up[kind]) if label != "numpy script" else float("nan")
        print(f"    {label:<18}{t:>8.2f}{n / t:>12,.0f}{base / t:>10.2f}{net:>13,.0f}")
    csv1 = statistics.median(times["scan csv 1w"])
    csv2 = statistics.median(times["scan csv 2w"])
    print(f"    CSV scan over numpy det rate: 1w {n / csv1 / det:.3f}, 2w {n / csv2 / det:.3f}")
    print(f"    2 workers over 1 (CSV): {csv1 / csv2:.2f}")
    csv0, parquet0 = start_up["csv"], start_up["parquet"]
    print(f"(c) start-up (one-pose scan): CSV {csv0:.2f} s, Parquet {parquet0:.2f} s")
    if not args.no_big:
        with tempfile.TemporaryDirectory() as tmp:
            big = ["x=-0.1:0.1:250", "y=-0.1:0.1:200", "z=0.3:0.4:200"]
            command = _scan(ROOT / "robots/3-upu.yaml", big, Path(tmp) / "big.csv", 1)
            start = time.perf_counter()
            peak = _peak_rss_mb(command)
            seconds = time.perf_counter() - start
            print(f"(d) 10^7-pose scan to CSV: peak {peak:,.0f} MiB, {seconds:.0f} s")
    print(f"(e) sweep 25 designs x 61 poses: {sweep_rate():.1f} designs/s", flush=True)
    check = pipeline.check_seconds(args.runs)
    print(f"(f) gcasing check robots/3-upu.yaml: median {statistics.median(check):.3f} s")
    print(f"(g) scans of {args.robot_side} per axis around home, CSV, 1 worker")
    print(f"    {'file':<38}{'poses':>8}{'s':>8}{'poses/s':>10}{'start s':>9}{'net/s':>10}")
    files = [(ROOT / "robots" / name, ranges) for name, ranges in ROBOTS.items()]
    files.append((ROOT / "tests/data/mcgill-smg-parametric.yaml", ROBOTS["mcgill-smg.yaml"]))
    files.append(LOOP_FILE)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rows.csv"
        for path, ranges in files:
            side = args.robot_side
            full = [f"{r}:{side}" for r in ranges]
            at = [r.split("=") for r in ranges]
            single = [f"{c}={v.split(':')[0]}:{v.split(':')[0]}:1" for c, v in at]
            poses = side ** len(ranges)
            timed = [_timed(_scan(path, full, out, 1)) for _ in range(args.runs)]
            if any(code not in (0, 1) for _, code in timed):
                raise RuntimeError(f"{path}: exit code {[code for _, code in timed]}")
            seconds = statistics.median(t for t, _ in timed)
            start = statistics.median(
                _timed(_scan(path, single, out, 1))[0] for _ in range(args.runs)
            )
            net = poses / (seconds - start) if seconds > start else float("nan")
            name = str(path.relative_to(ROOT))
            print(
                f"    {name:<38}{poses:>8}{seconds:>8.2f}{poses / seconds:>10,.0f}"
                f"{start:>9.2f}{net:>10,.0f}",
                flush=True,
            )


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    np.seterr(all="ignore")
    main()
