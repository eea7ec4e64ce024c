"""The compiled verdict against numpy's (issue #25 item 2), on every covered robot.

Run from the repository root: ``python benchmarks/engine.py [--copies 20] [--repeat 3]``.
For every robot of ``tests/test_engine.py``'s ``COVERED`` list, on the closed poses of
its grid there (repeated ``--copies`` times), it prints µs a pose, alternated in one
run (best of ``--repeat``):

- ``numpy``: the batch's verdict stage (``BatchEvaluator._verdicts`` from ``q`` and
  ``pose``, joint screws included, ``GCASING_ENGINE=numpy``), in the scan's chunks of
  16 384 poses;
- ``stage 1t``: the same stage compiled, on one thread (the same numpy work before the
  compiled loop: joint screws, pivots, pose twists);
- ``loop 1t`` / ``loop 2t``: the compiled loop alone (``gcasing.engine.compiled.verdicts``
  on those inputs) on one and two threads;

then the cold compile (a fresh cache directory) and a warm start (a new process:
``import``, evaluator set-up and the first call, cache hit), both whole processes.

``--tree DIR --loops-only`` times another checkout's compiled loop on the same poses
(its ``gcasing`` imported instead of this one's: e.g. ``git archive 38106af | tar -x -C
/tmp/base``), to compare two versions as whole processes alternated; ``--cpu`` times it
by the process's CPU time instead of the wall clock (on a loaded machine the wall clock
counts the time other processes hold the core).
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
if "--tree" in sys.argv:  # another checkout's gcasing, before this one's
    sys.path.insert(0, str(Path(sys.argv[sys.argv.index("--tree") + 1]).resolve()))
# The compiled verdict is opt-in (gcasing.engine.coded.ENGINE): asked for here, in this
# process and in the processes it starts.
os.environ.setdefault("GCASING_ENGINE", "compiled")

from gcasing.engine import compiled  # noqa: E402
from gcasing.engine.scan import BatchEvaluator  # noqa: E402
from gcasing.io.poses import grid_from_ranges  # noqa: E402
from gcasing.model.loader import load  # noqa: E402
from gcasing.model.robot import pose_twists  # noqa: E402
from gcasing.verdict.leg_systems import leg_pivots  # noqa: E402
from tests.test_engine import COVERED  # noqa: E402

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
_CHUNK = 16384


def _closed(evaluator: BatchEvaluator, specs: list[str], copies: int) -> tuple[Any, Any]:
    """The closed poses (q, pose) of a grid, ``copies`` times over."""
    grid = grid_from_ranges(specs, evaluator.robot)
    size = math.prod(grid.shape[1:])

    def task_of(i: int) -> dict[str, Any]:
        return grid.task_values(np.arange(i * size, (i + 1) * size))

    slabs = list(evaluator._solve_slabs(grid.shape, task_of))
    q = np.concatenate([s["q"][s["ok"]] for s in slabs])
    pose = np.concatenate([s["pose"][s["ok"]] for s in slabs])
    return np.tile(q, (copies, 1)), np.tile(pose, (copies, 1))


def _stage(evaluator: BatchEvaluator, q: Any, pose: Any) -> float:
    """Seconds of the verdict stage over every pose, in the scan's chunks."""
    start = time.perf_counter()
    for begin in range(0, len(q), _CHUNK):
        evaluator._verdicts(q[begin : begin + _CHUNK], pose[begin : begin + _CHUNK])
    return time.perf_counter() - start


def _inputs(evaluator: BatchEvaluator, q: Any, pose: Any) -> list[tuple[Any, ...]]:
    """The compiled loop's inputs, chunk by chunk."""
    out = []
    for begin in range(0, len(q), _CHUNK):
        qc, pc = q[begin : begin + _CHUNK], pose[begin : begin + _CHUNK]
        screws = np.concatenate(evaluator.batch.screws(qc, pc), axis=1)
        out.append(
            (screws, pc[:, :3].copy(), leg_pivots(evaluator.robot, pc), pose_twists(pc, pc[:, :3]))
        )
    return out


def _loop(evaluator: BatchEvaluator, chunks: list[tuple[Any, ...]], cpu: bool = False) -> float:
    """Seconds of the compiled loop alone over every chunk (CPU seconds with ``cpu``)."""
    coded = evaluator.coded
    assert coded is not None
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    clock = time.process_time if cpu else time.perf_counter
    start = clock()
    for chunk in chunks:
        compiled.verdicts(coded, *chunk, scale, tol)
    return clock() - start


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


def _robot(path: str, copies: int, repeat: int) -> dict[str, float]:
    """µs a pose of each measure for one robot (best of ``repeat``, alternated)."""
    evaluator = BatchEvaluator(load(str(ROOT / path)))
    coded = evaluator.coded
    assert coded is not None, f"{path}: covered by the compiled verdict"
    q, pose = _closed(evaluator, COVERED[path], copies)
    chunks = _inputs(evaluator, q, pose)
    evaluator._verdicts(q[:2], pose[:2])  # compiled (or loaded from the cache)
    best: dict[str, float] = {}
    for _ in range(repeat):
        for name in ("numpy", "stage 1t", "loop 1t", "loop 2t"):
            evaluator.coded = None if name == "numpy" else coded
            compiled.set_threads(2 if name == "loop 2t" else 1)
            seconds = (
                _loop(evaluator, chunks) if name.startswith("loop") else _stage(evaluator, q, pose)
            )
            best[name] = min(best.get(name, math.inf), seconds / len(q) * 1e6)
    best["poses"] = len(q)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--robots", nargs="*", default=list(COVERED))
    parser.add_argument("--no-compile", action="store_true", help="skip the start-up runs")
    parser.add_argument("--tree", help="time this checkout's gcasing instead (see above)")
    parser.add_argument("--loops-only", action="store_true", help="the compiled loop, 1 thread")
    parser.add_argument("--cpu", action="store_true", help="--loops-only by CPU time")
    args = parser.parse_args()
    if args.loops_only:
        print(f"gcasing from {Path(compiled.__file__).parent.parent}")
        for path in args.robots:
            evaluator = BatchEvaluator(load(str(ROOT / path)))
            q, pose = _closed(evaluator, COVERED[path], args.copies)
            chunks = _inputs(evaluator, q, pose)
            compiled.set_threads(1)
            evaluator._verdicts(q[:2], pose[:2])  # compiled (or loaded from the cache)
            runs = (_loop(evaluator, chunks, args.cpu) for _ in range(args.repeat))
            best = min(runs) / len(q) * 1e6
            print(f"{path:44s} {len(q):8d} loop 1t {best:8.2f}", flush=True)
        return
    print(f"µs a pose, best of {args.repeat}, alternated (see the module docstring)")
    names = ("poses", "numpy", "stage 1t", "loop 1t", "loop 2t", "numpy/loop 1t")
    print(f"{'robot':44s} " + " ".join(f"{name:>8s}" for name in names))
    for path in args.robots:
        b = _robot(path, args.copies, args.repeat)
        print(
            f"{path:44s} {int(b['poses']):8d} {b['numpy']:8.2f} {b['stage 1t']:8.2f} "
            f"{b['loop 1t']:8.2f} {b['loop 2t']:8.2f} {b['numpy'] / b['loop 1t']:8.1f}",
            flush=True,
        )
    if args.no_compile:
        return
    with tempfile.TemporaryDirectory() as empty:
        for name in ("cold compile", "warm cache"):
            whole, setup, first = _process({"NUMBA_CACHE_DIR": empty})
            print(f"{name}: first call {first:.2f} s, process {whole:.2f} s, set-up {setup:.2f} s")
    print(f"cache: {compiled.cache_dir()}")


if __name__ == "__main__":
    main()
