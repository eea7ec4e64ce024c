"""Whole-process 3-UPU scans with 1 and 2 workers, this tree against another, alternated.

    python benchmarks/workers.py --base /path/to/other/tree [--rounds 4] [--side 100]

Runs ``gcasing scan robots/3-upu.yaml --range x=-0.1:0.1:SIDE --range y=-0.1:0.1:SIDE
--range z=0.3:0.4:30 --out FILE.parquet --no-progress --workers W`` from each tree's
root (so each imports its own ``gcasing``), W = 1 then 2, the trees alternated, and
prints each run's wall time, its user + system CPU time and how idle the machine was
meanwhile (``/proc/stat``: on a shared machine a 2-worker run measures the load as much
as the threads), then the medians and minima. The rows of every run are compared with
the first's, column by column (they must be identical). docs/performance.md, "#25 fused
kernel and threads (session 14)", was measured so.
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

ROOT = Path(__file__).resolve().parents[1]


def _idle() -> tuple[int, int]:
    """Idle and total jiffies of the machine so far (``/proc/stat``; zeros elsewhere)."""
    try:
        fields = [int(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except OSError:
        return 0, 0
    return fields[3] + fields[4], sum(fields)


def _run(tree: Path, workers: int, side: int, out: Path) -> tuple[float, float, float]:
    """One scan from ``tree``: wall seconds, CPU seconds of it and its children, and the
    machine's idle share meanwhile."""
    args = ["scan", "robots/3-upu.yaml", "--no-progress", "--workers", str(workers)]
    for axis, count in (("x", side), ("y", side)):
        args += ["--range", f"{axis}=-0.1:0.1:{count}"]
    args += ["--range", "z=0.3:0.4:30", "--out", str(out)]
    code = "from gcasing.cli import app; app()"
    idle0, total0 = _idle()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code, *args], cwd=tree, check=True, stdout=subprocess.DEVNULL
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    idle1, total1 = _idle()
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return wall, cpu, (idle1 - idle0) / max(1, total1 - total0)


def _same_rows(a: Path, b: Path) -> bool:
    """Whether two Parquet files hold the same rows, column by column."""
    import numpy as np
    import pyarrow.parquet as pq

    one, two = pq.read_table(a), pq.read_table(b)
    if one.column_names != two.column_names or one.num_rows != two.num_rows:
        return False
    for name in one.column_names:
        x = one[name].to_numpy(zero_copy_only=False)
        y = two[name].to_numpy(zero_copy_only=False)
        same = np.array_equal(x, y, equal_nan=x.dtype.kind == "f")
        if not same:
            return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--base", type=Path, required=True, help="the other tree's root")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--side", type=int, default=100)
    options = parser.parse_args()
    trees = {"base": options.base.resolve(), "this": ROOT}
    times: dict[tuple[str, int], list[tuple[float, float, float]]] = {}
    with tempfile.TemporaryDirectory() as folder:
        first: Path | None = None
        for _ in range(options.rounds):
            for workers in (1, 2):
                for name, tree in trees.items():
                    out = Path(folder) / f"{name}-{workers}.parquet"
                    wall, cpu, idle = _run(tree, workers, options.side, out)
                    times.setdefault((name, workers), []).append((wall, cpu, idle))
                    first = first or Path(folder) / "first.parquet"
                    if not first.exists():
                        os.replace(out, first)
                        same = True
                    else:
                        same = _same_rows(first, out)
                    print(
                        f"{name} workers {workers}: {wall:6.2f} s wall, {cpu:6.2f} s CPU, "
                        f"machine idle {100 * idle:3.0f} %, rows {'same' if same else 'DIFFER'}",
                        flush=True,
                    )
    for (name, workers), runs in times.items():
        walls, cpus = [r[0] for r in runs], [r[1] for r in runs]
        print(
            f"{name} workers {workers}: wall median {statistics.median(walls):.2f} s "
            f"(min {min(walls):.2f}), CPU median {statistics.median(cpus):.2f} s"
        )


if __name__ == "__main__":
    main()
