"""Sweep throughput, designs per second, measured in one run (not a test; it prints a table).

    python benchmarks/sweep.py                      # 24 designs of 3-UPUs, 61 poses each
    python benchmarks/sweep.py --designs 8 --poses 21   # quicker

One sweep of Tsai 3-UPUs of base radius ``a`` and platform radius ``b`` (a Latin
hypercube of ``a`` in [0.20, 0.36], ``b`` in [0.06, 0.18], seed 1), each design gated
over the segment 0 ≤ x ≤ 0.3 of ``--poses`` poses (y = 0, z = 0.35), run three ways
by :func:`gcasing.engine.sweep.run_sweep`:

(a) in this process (one design after another);
(b) on two local processes (``--workers 2``; their start, a fork, is timed);
(c) on a ``dask.distributed.LocalCluster`` of two worker processes, one thread each,
    started here (its start-up is not timed; each worker builds the robots itself);

with the ratios b/a and c/a, and a check that the three give the same rows. The
designs are ``robots/3-upu.yaml`` with its parameters ``a`` and ``b`` set
(:class:`gcasing.engine.sweep.RobotText`, as ``gcasing sweep`` loads them), so its legs'
closed forms apply. ``--oracle`` builds them from ``tests/oracles.upu_description``
instead (legs with an ``attachment``, which the closed forms do not recognise: the
numeric solve, as a robot without closed forms has). Figures vary with the machine's
load: compare ratios from one run.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


@dataclass(frozen=True)
class Upu:
    """The 3-UPU of radii a, b at home height 0.35 (picklable: sent to the workers)."""

    def __call__(self, values: Mapping[str, float]) -> Any:
        import yaml

        from gcasing.model.loader import load_text
        from tests import oracles

        text = yaml.safe_dump(oracles.upu_description(values["a"], values["b"], 0.35))
        return load_text(text, file="3-upu")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=24)
    parser.add_argument("--poses", type=int, default=61)
    parser.add_argument("--oracle", action="store_true", help="designs of tests/oracles.py")
    args = parser.parse_args()

    from distributed import Client, LocalCluster

    from gcasing.engine.sweep import RobotText, csv_fields, run_sweep
    from gcasing.model.design import Settings, Workspace
    from gcasing.model.sweep_file import lhs_designs

    values = lhs_designs([(0.20, 0.36), (0.06, 0.18)], args.designs, seed=1)
    designs = [{"a": a, "b": b} for a, b in values.tolist()]
    workspace = Workspace(ranges=[f"x=0.0:0.3:{args.poses}"])
    settings = Settings(margin=0.004)
    task = ["x", "y", "z"]
    factory = Upu() if args.oracle else RobotText.read(ROOT / "robots" / "3-upu.yaml")

    def timed(**how: Any) -> tuple[float, list[list[str]]]:
        start = time.perf_counter()
        rows = [
            csv_fields(r, ["a", "b"], task)
            for r in run_sweep(factory, designs, workspace, settings, **how)
        ]
        return len(designs) / (time.perf_counter() - start), rows

    # One design first, untimed: imports, and a compiled engine's load from its cache
    # (GCASING_ENGINE=compiled), are the process's start-up, not a design's cost.
    list(run_sweep(factory, designs[:1], workspace, settings, workers=1))
    here, rows_here = timed(workers=1)
    local, rows_local = timed(workers=2)
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        client.run(lambda: __import__("gcasing.engine.sweep"))  # imports are not timed
        cluster_rate, rows_cluster = timed(client=client)
    same = rows_here == rows_local == rows_cluster
    print(f"{len(designs)} designs x {args.poses} poses (3-UPU, batched grid path)")
    print(f"(a) this process:          {here:8.2f} designs/s")
    print(f"(b) 2 local processes:     {local:8.2f} designs/s   b/a = {local / here:.2f}")
    ratio = cluster_rate / here
    print(f"(c) 2-worker LocalCluster: {cluster_rate:8.2f} designs/s   c/a = {ratio:.2f}")
    print(f"rows identical: {same}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
