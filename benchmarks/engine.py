"""The compiled verdict against numpy's (issue #25 item 2), on the 3-UPU.

Run from the repository root: ``python benchmarks/engine.py [--side 60]``. Prints

- the verdict stage's µs a pose (``BatchEvaluator._verdicts`` from the closed poses'
  ``q`` and ``pose``, joint screws included) on a ``side``³ grid (x, y in
  [-0.1, 0.1], z in [0.3, 0.4]): numpy's, then compiled on 1 and 2 threads, alternated
  in one run (best of three, in chunks of the scan's 16 384 poses);
- the cold compile (a fresh cache directory) and a warm start (a new process:
  ``import gcasing.engine.compiled`` and the first call, cache hit), both whole
  processes.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
# The compiled verdict is opt-in (gcasing.engine.coded.ENGINE): asked for here, in this
# process and in the processes it starts.
os.environ.setdefault("GCASING_ENGINE", "compiled")

from gcasing.engine import compiled  # noqa: E402
from gcasing.engine.scan import BatchEvaluator  # noqa: E402
from gcasing.io.poses import grid_from_ranges  # noqa: E402
from gcasing.model.loader import load  # noqa: E402

_FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
from gcasing.engine.scan import BatchEvaluator
from gcasing.model.loader import load
evaluator = BatchEvaluator(load("robots/3-upu.yaml"))
home = evaluator.home.assembly
t1 = time.perf_counter()
evaluator._verdicts(home.q[None], home.pose[None])
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""


def _closed(evaluator: BatchEvaluator, side: int) -> tuple[Any, Any]:
    specs = [f"x=-0.1:0.1:{side}", f"y=-0.1:0.1:{side}", f"z=0.3:0.4:{side}"]
    grid = grid_from_ranges(specs, evaluator.robot)
    size = math.prod(grid.shape[1:])

    def task_of(i: int) -> dict[str, Any]:
        return grid.task_values(np.arange(i * size, (i + 1) * size))

    slabs = list(evaluator._solve_slabs(grid.shape, task_of))
    q = np.concatenate([s["q"][s["ok"]] for s in slabs])
    pose = np.concatenate([s["pose"][s["ok"]] for s in slabs])
    return q, pose


def _stage(evaluator: BatchEvaluator, q: Any, pose: Any) -> float:
    """Seconds of the verdict stage over every pose, in the scan's chunks."""
    start = time.perf_counter()
    for begin in range(0, len(q), 16384):
        evaluator._verdicts(q[begin : begin + 16384], pose[begin : begin + 16384])
    return time.perf_counter() - start


def _process(env: dict[str, str]) -> tuple[float, float, float]:
    """Whole process, its set-up and its first compiled call, in seconds."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _FIRST_CALL],
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT), **env},
        capture_output=True,
        text=True,
        check=True,
    )
    whole = time.perf_counter() - start
    setup, first = (float(x) for x in done.stdout.split())
    return whole, setup, first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=60)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    evaluator = BatchEvaluator(load(str(ROOT / "robots/3-upu.yaml")))
    coded = evaluator.coded
    assert coded is not None, "the 3-UPU's plan is covered by the compiled verdict"
    q, pose = _closed(evaluator, args.side)
    n = len(q)
    evaluator._verdicts(q[:2], pose[:2])  # compiled (or loaded from the cache)
    best: dict[str, float] = {}
    for _ in range(args.repeat):
        for name, threads in (("numpy", 0), ("compiled, 1 thread", 1), ("compiled, 2 threads", 2)):
            evaluator.coded = None if threads == 0 else coded
            if threads:
                compiled.set_threads(threads)
            seconds = _stage(evaluator, q, pose)
            best[name] = min(best.get(name, math.inf), seconds)
    print(f"3-UPU verdict stage, {n} poses ({args.side}^3 grid), best of {args.repeat}:")
    for name, seconds in best.items():
        print(f"  {name:22s} {seconds / n * 1e6:8.2f} µs/pose  ({seconds:.2f} s)")
    with tempfile.TemporaryDirectory() as empty:
        for name in ("cold compile", "warm cache"):
            whole, setup, first = _process({"NUMBA_CACHE_DIR": empty})
            print(f"{name}: first call {first:.2f} s, process {whole:.2f} s, set-up {setup:.2f} s")
    print(f"cache: {compiled.cache_dir()}")


if __name__ == "__main__":
    main()
