"""The compiled closure against numpy's (issue #25 item 2).

Run from the repository root: ``python benchmarks/closure.py [--rounds 3]``. Prints, per
robot the compiled closure covers (gcasing.engine.tree_plan.uncovered_closure), the
closure + screws stage's µs a pose on one of the scan's 16 384-pose chunks:

- numpy: ``BatchKinematics.solve`` (the closed forms) then ``.screws`` of the closed
  poses (from the solve's placements), ``leg_pivots`` and ``pose_twists`` — what the
  scan's slab computes before the verdict;
- compiled (gcasing.engine.closure.closure_inputs) on 1 and 2 threads, every leg's
  every solution computed (``BatchSolution.solutions``'s), and on 1 thread its working
  mode's only (``every=False``: all the walk's check reads);

alternated in one run, best of ``rounds``; the whole slab (closure and verdict) of the
3-UPU chunk with the compiled verdict: ``BatchEvaluator._solve_part`` by numpy's closure
and the fused pass (``gcasing.engine.fused.fused_slab``: the compiled closure, verdict and
the walk's checks), 1 thread; a
control, a trivially parallel numba loop on 1 and 2 threads (whether the machine gave
the process two cores: the 2-thread figures mean nothing where it did not); then the
cold compile of the closure kernels (a fresh cache directory) and a warm start (cache
hit), each a whole process.
"""

from __future__ import annotations

import argparse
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

from gcasing.engine import compiled  # noqa: E402
from gcasing.engine.closure import closure_inputs, code_closure  # noqa: E402
from gcasing.engine.fused import fused_slab  # noqa: E402
from gcasing.engine.scan import BatchEvaluator  # noqa: E402
from gcasing.engine.tree_plan import coded_closure  # noqa: E402
from gcasing.io.poses import grid_from_ranges  # noqa: E402
from gcasing.kinematics.assembly import Kinematics  # noqa: E402
from gcasing.kinematics.batch import BatchKinematics  # noqa: E402
from gcasing.model.loader import load  # noqa: E402
from gcasing.model.robot import POSE_COORDINATES, pose_twists  # noqa: E402
from gcasing.verdict.leg_systems import leg_pivots  # noqa: E402

CHUNK = 16_384  # gcasing.engine.scan.CHUNK
GRIDS = {
    "robots/3-upu.yaml": ["x=-0.1:0.1:26", "y=-0.1:0.1:26", "z=0.3:0.4:26"],
    "robots/gough-stewart.yaml": [
        "x=-0.1:0.1:5",
        "y=-0.1:0.1:5",
        "z=0.45:0.55:5",
        "rx=-0.2:0.2:5",
        "ry=-0.2:0.2:5",
        "rz=-0.2:0.2:6",
    ],
    "robots/delta-linear.yaml": ["x=-0.1:0.1:26", "y=-0.1:0.1:26", "z=-0.1:0.1:26"],
    "robots/orthoglide.yaml": ["x=-0.1:0.1:26", "y=-0.1:0.1:26", "z=-0.1:0.1:26"],
    "robots/solo12-stance.yaml": [
        "x=-0.05:0.05:5",
        "y=-0.05:0.05:5",
        "z=0.18:0.25:5",
        "rx=-0.2:0.2:5",
        "ry=-0.2:0.2:5",
        "rz=-0.2:0.2:6",
    ],
    "robots/mcgill-smg.yaml": ["x=-0.1:0.1:12", "y=0.2:0.4:12", "z=0.0:0.2:12", "rz=-0.6:0.6:12"],
    "tests/data/legs_planar/3-rpr.yaml": ["x=0.1:0.5:26", "y=0.05:0.4:26", "rz=-0.4:0.8:26"],
    "tests/data/legs_planar/3-rrr.yaml": ["x=0.1:0.5:26", "y=0.0:0.4:26", "rz=-0.6:0.4:26"],
    "tests/data/legs_planar/spherical-3rrr.yaml": [
        "rx=-0.5:0.5:26",
        "ry=-0.5:0.5:26",
        "rz=-0.2:0.8:26",
    ],
}
_COLD = """
import time
t0 = time.perf_counter()
import numpy as np
from gcasing.engine.closure import closure_inputs
from gcasing.engine.tree_plan import coded_closure
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import load
kin = Kinematics(load("robots/3-upu.yaml"))
coded = coded_closure(kin)
t1 = time.perf_counter()
closure_inputs(coded, kin.robot.reference[None], kin.reference_q()[None], 1e-9)
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""


def _chunk(kin: Kinematics, specs: list[str]) -> tuple[Any, Any]:
    """The first ``CHUNK`` poses of a grid (the task set) and the reference as start."""
    robot = kin.robot
    grid = grid_from_ranges(specs, robot)
    task = grid.task_values(np.arange(min(CHUNK, int(np.prod(grid.shape)))))
    n = len(next(iter(task.values())))
    pose = np.tile(robot.reference, (n, 1))
    for name, values in task.items():
        pose[:, POSE_COORDINATES.index(name)] = values
    return pose, np.tile(kin.reference_q(), (n, 1))


def _numpy(kin: Kinematics, batch: BatchKinematics, pose: Any, start: Any) -> int:
    solution = batch.solve(start, pose, {}, tol=1e-9)
    ok = solution.ok.astype(bool)
    q, closed = solution.q[ok], solution.pose[ok]
    np.concatenate(batch.screws(q, closed, solution.placements_at(ok)), axis=1)
    leg_pivots(kin.robot, closed)
    pose_twists(closed, closed[:, :3])
    return int(np.count_nonzero(ok))


def _slab(rounds: int) -> tuple[float, float]:
    """µs a pose of the 3-UPU chunk's slab, numpy's closure then the compiled one."""
    os.environ["GCASING_ENGINE"] = "compiled"
    evaluator = BatchEvaluator(load(str(ROOT / "robots/3-upu.yaml")))
    coded = code_closure(evaluator)
    assert coded is not None
    pose, start = _chunk(evaluator.kinematics, GRIDS["robots/3-upu.yaml"])
    task = {"x": pose[:, 0], "y": pose[:, 1], "z": pose[:, 2]}
    compiled.set_threads(1)
    evaluator._solve_part(start[:2], pose[:2], {k: v[:2] for k, v in task.items()})
    fused_slab(
        evaluator, coded, start[:2], pose[:2], {k: v[:2] for k, v in task.items()}, 1e-12, None
    )
    times: list[list[float]] = [[], []]
    for _ in range(rounds):
        times[0].append(_timed(lambda: evaluator._solve_part(start, pose, task)))
        times[1].append(
            _timed(lambda: fused_slab(evaluator, coded, start, pose, task, 1e-12, None))
        )
    return 1e6 * min(times[0]) / len(pose), 1e6 * min(times[1]) / len(pose)


def _control() -> tuple[float, float]:
    """Seconds of a trivially parallel numba loop (sums of sines) on 1 and 2 threads."""
    numba: Any = compiled._numba()

    @numba.njit(parallel=True)
    def sums(x: Any, out: Any) -> None:
        for b in numba.prange(out.shape[0]):
            total = 0.0
            for i in range(x.shape[0]):
                total += np.sin(x[i] + b)
            out[b] = total

    x, out = np.linspace(0, 1, 100_000), np.zeros(64)
    sums(x, out)
    seconds = []
    for threads in (1, 2):
        compiled.set_threads(threads)
        seconds.append(min(_timed(lambda: sums(x, out)) for _ in range(3)))
    return seconds[0], seconds[1]


def _timed(f: Any) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def _measure(
    kin: Kinematics, batch: BatchKinematics, coded: Any, pose: Any, start: Any, rounds: int
) -> dict[str, float]:
    """µs a pose of numpy's stage and of the compiled one, alternated, best of ``rounds``."""
    times: dict[str, list[float]] = {"numpy": [], "1": [], "2": [], "mode": []}
    for _ in range(rounds):
        times["numpy"].append(_timed(lambda: _numpy(kin, batch, pose, start)))
        for threads in ("1", "2"):
            compiled.set_threads(int(threads))
            times[threads].append(_timed(lambda: closure_inputs(coded, pose, start, 1e-9)))
        compiled.set_threads(1)
        times["mode"].append(_timed(lambda: closure_inputs(coded, pose, start, 1e-9, every=False)))
    return {k: 1e6 * min(v) / len(pose) for k, v in times.items()}


def _process(code: str, cache: str) -> tuple[float, float, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(ROOT))
    t = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env, cwd=ROOT
    )
    whole = time.perf_counter() - t
    setup, first = (float(v) for v in out.stdout.split())
    return whole, setup, first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    cases = []
    for path, specs in GRIDS.items():
        kin = Kinematics(load(str(ROOT / path)))
        pose, start = _chunk(kin, specs)
        coded = coded_closure(kin)
        closure_inputs(coded, pose[:2], start[:2], 1e-9)  # compiled (or the cache loaded)
        cases.append((path, kin, BatchKinematics(kin), coded, pose, start))
    print(f"closure + screws stage, µs a pose ({CHUNK}-pose chunks, best of {args.rounds})")
    print(
        f"{'robot':42} {'poses':>6} {'numpy':>8} {'1 thread':>9} {'2 threads':>9}"
        f" {'1, mode only':>13}"
    )
    for path, kin, batch, coded, pose, start in cases:
        us = _measure(kin, batch, coded, pose, start, args.rounds)
        print(
            f"{path:42} {len(pose):6d} {us['numpy']:8.2f} {us['1']:9.2f} {us['2']:9.2f}"
            f" {us['mode']:13.2f}"
        )
    slab = _slab(args.rounds)
    print(
        f"3-UPU slab, closure + compiled verdict, 1 thread: numpy closure {slab[0]:.2f}, "
        f"compiled closure {slab[1]:.2f} µs a pose"
    )
    one, two = _control()
    print(f"control (parallel sines): 1 thread {one:.3f} s, 2 threads {two:.3f} s")
    with tempfile.TemporaryDirectory() as cache:
        cold = _process(_COLD, cache)
        warm = _process(_COLD, cache)
    print(
        f"cold compile (fresh cache): whole process {cold[0]:.1f} s, first call {cold[2]:.1f} s; "
        f"warm (cache hit): whole process {warm[0]:.2f} s, first call {warm[2]:.3f} s"
    )


if __name__ == "__main__":
    main()
