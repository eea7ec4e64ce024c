"""Scan throughput, measured honestly in one run (not a test; it prints a table).

    python benchmarks/scan.py                 # 10^6-pose grids (takes a while)
    python benchmarks/scan.py --side 40       # 40^3 = 64 000-pose grids, quicker

For each of 3-upu, delta-linear and verne, in one run on one machine:

(a) the floor: numpy's batched ``det`` of 10^6 random 6 x 6 matrices, per second;
(b) ``gcasing scan`` end to end (file load to written CSV) on a side^3 grid of the
    task coordinates x, y, z, per second (a fresh process; its peak memory is read
    from the operating system);
(c) the per-pose path (``Analyzer.along``: Pinocchio assembly, wrenches, class)
    on a 2 000-pose sample of the same grid, per second;

with the ratios b/a and b/c; then (b) once more for the 3-UPU on a 216^3 grid
(10 077 696 poses) for the peak memory of 10^7 poses. Peak memory is the largest
sum of resident set sizes of the scan's process and its workers, sampled every
0.1 s (shared pages counted once per process, so an overestimate). Figures vary
with the machine's load: compare ratios from one run, not absolute numbers from
different runs.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = {
    # name: (x range, y range, z range) of the scanned box, inside the reachable workspace
    "3-upu": ((-0.05, 0.05), (-0.05, 0.05), (0.30, 0.40)),
    "delta-linear": ((-0.04, 0.04), (-0.04, 0.04), (-0.05, 0.05)),
    "verne": ((-0.04, 0.04), (-0.04, 0.04), (-0.05, 0.05)),
}


def floor(n: int = 1_000_000) -> float:
    matrices = np.random.default_rng(0).normal(size=(n, 6, 6))
    start = time.perf_counter()
    np.linalg.det(matrices)
    return n / (time.perf_counter() - start)


def _tree_rss_kb(pid: int) -> int:
    """Resident set size (kB) of a process and all its descendants, from /proc."""
    total, stack = 0, [pid]
    while stack:
        p = stack.pop()
        try:
            for line in Path(f"/proc/{p}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    total += int(line.split()[1])
            children = Path(f"/proc/{p}/task/{p}/children").read_text().split()
        except OSError:
            continue
        stack += [int(c) for c in children]
    return total


def end_to_end(name: str, side: int, workers: int = 0) -> tuple[float, float, int]:
    """Poses per second of ``gcasing scan`` on a side^3 grid, its peak memory (MB), rows."""
    box = ROBOTS[name]
    ranges = [f"{c}={lo}:{hi}:{side}" for c, (lo, hi) in zip("xyz", box, strict=True)]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "scan.csv"
        robot = str(ROOT / "robots" / f"{name}.yaml")
        command = [sys.executable, "-c", "from gcasing.cli import app; app()", "scan", robot]
        for r in ranges:
            command += ["--range", r]
        command += ["--out", str(out), "--no-progress", "--workers", str(workers)]
        peak = [0]
        start = time.perf_counter()
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

        def sample() -> None:
            while process.poll() is None:
                peak[0] = max(peak[0], _tree_rss_kb(process.pid))
                time.sleep(0.1)

        sampler = threading.Thread(target=sample)
        sampler.start()
        process.wait()
        elapsed = time.perf_counter() - start
        sampler.join()
        with out.open() as f:
            rows = sum(1 for _ in f) - 1
    return side**3 / elapsed, peak[0] / 1024.0, rows


def per_pose(name: str, side: int, sample: int = 2000) -> float:
    from gcasing.io.poses import grid_from_ranges
    from gcasing.model.loader import load
    from gcasing.verdict.analysis import Analyzer

    robot = load(ROOT / "robots" / f"{name}.yaml")
    box = ROBOTS[name]
    ranges = [f"{c}={lo}:{hi}:{side}" for c, (lo, hi) in zip("xyz", box, strict=True)]
    grid = grid_from_ranges(ranges, robot)
    poses = [grid.poses[k] for k in grid.walk(0, sample)]
    analyzer = Analyzer(robot)
    start = time.perf_counter()
    for _ in analyzer.along(poses):
        pass
    return len(poses) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=100, help="points per axis (side^3 poses)")
    parser.add_argument("--sample", type=int, default=2000, help="poses of the per-pose sample")
    parser.add_argument(
        "--memory-side", type=int, default=216, help="side of the 3-UPU memory run (0: skip)"
    )
    parser.add_argument(
        "--workers", type=int, default=0, help="gcasing scan --workers (default 0: all cores)"
    )
    args = parser.parse_args()
    a = floor()
    print(f"(a) numpy det of 10^6 6x6 matrices: {a:,.0f} per second", flush=True)
    print(f"(b) with --workers {args.workers} (0: all cores)", flush=True)
    header = ("robot", "poses", "(b) scan/s", "(c) per-pose/s", "b/a", "b/c", "peak MB")
    print("{:<14}{:>10}{:>14}{:>16}{:>9}{:>9}{:>9}".format(*header), flush=True)
    for name in ROBOTS:
        b, peak, rows = end_to_end(name, args.side, args.workers)
        c = per_pose(name, args.side, args.sample)
        print(
            f"{name:<14}{rows:>10}{b:>14,.0f}{c:>16,.0f}{b / a:>9.4f}{b / c:>9.1f}{peak:>9.0f}",
            flush=True,
        )
    if args.memory_side:
        b, peak, rows = end_to_end("3-upu", args.memory_side, args.workers)
        print(f"3-upu {rows:,} poses: {b:,.0f} per second, peak memory {peak:,.0f} MB", flush=True)


if __name__ == "__main__":
    main()
