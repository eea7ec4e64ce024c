"""The measurement baseline of issue #14, in one run (not a test; it prints tables).

    python benchmarks/pipeline.py                   # 60^3 grids: ~5 minutes
    python benchmarks/pipeline.py --side 40 --profile-side 30   # quicker

For the 3-UPU, the Delta-linear and the Orthoglide, on one machine in one run:

(a) numpy's batched ``det`` of 10^6 random 6 x 6 matrices per second (and, for scale,
    its batched singular values, ``svd(..., compute_uv=False)``, of 2 x 10^5);
(b) the hand-written numpy baseline (benchmarks/baselines.py: closed-form inverse
    kinematics, the six rows, batched ``det`` and SVD, no file output) in poses per
    second on the side^3 grid of x, y, z, in this process (median of 3; numpy imported,
    the numbers read, so no start-up); and the same script also writing its rows as a
    user would, ``np.savetxt`` of x, y, z, det and the sigma ratio (``%.17g``, the
    digits that read back exactly) to a CSV file ("numpy+CSV");
(c) ``gcasing scan ROBOT --range ... --out FILE.csv`` end to end, a fresh process each,
    with ``--workers 1`` and ``--workers 2``: poses per second of wall time, start-up
    included; the start-up alone is timed as a one-pose scan (median of 3), and the
    rate net of it is printed too (``--orthoglide-side`` gives the Orthoglide another
    grid; by default it has ``--side``'s); the ratios are of rates;
(d) ``gcasing check robots/3-upu.yaml`` wall time, median of 5 after one warm-up, with
    Python's bytecode cache allowed (a user's installation keeps compiled modules; the
    warm-up writes them even where ``PYTHONDONTWRITEBYTECODE`` is set, as on the
    project's machines) and, for comparison, with none (every module compiled at each
    start: an empty ``PYTHONPYCACHEPREFIX``);

then the ratios issue #14 names (scan/baseline, scan/det-rate, 2 workers/1 worker) and
a cProfile of one in-process ``--workers 1`` scan per robot (``--profile-side`` grid),
as shares of the profiled time by what the code does: closure solve
(``BatchKinematics.solve``), batched verdicts (``BatchEvaluator._verdicts``), the
per-pose path (every ``gcasing.verdict.analysis`` call: home, structure, poses left aside), CSV
text and writes, file load, and the rest (grid, rows, orientation, pipeline, CLI). A
share counts a function's time once, however deeply it nests within its category. The
machine is shared: compare ratios from one run.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import pstats
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import baselines

ROOT = baselines.ROOT


def _gcasing() -> list[str]:
    script = Path(sys.executable).parent / "gcasing"
    if script.exists():
        return [str(script)]
    found = shutil.which("gcasing")
    return [found] if found else [sys.executable, "-c", "from gcasing.cli import app; app()"]


def det_rate(n: int = 1_000_000) -> float:
    matrices = np.random.default_rng(0).normal(size=(n, 6, 6))
    start = time.perf_counter()
    np.linalg.det(matrices)
    return n / (time.perf_counter() - start)


def svd_rate(n: int = 200_000) -> float:
    matrices = np.random.default_rng(1).normal(size=(n, 6, 6))
    start = time.perf_counter()
    np.linalg.svd(matrices, compute_uv=False)
    return n / (time.perf_counter() - start)


def baseline_rate(name: str, side: int, repeats: int = 3) -> float:
    g = baselines.geometry(name)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        poses = baselines.grid(baselines.BOXES[name], side)
        det, sigma = baselines.baseline(name, g, poses)
        times.append(time.perf_counter() - start)
        assert np.all(np.isfinite(det)) and np.all(np.isfinite(sigma))
    return side**3 / statistics.median(times)


def baseline_csv_rate(name: str, side: int, repeats: int = 3) -> float:
    """:func:`baseline_rate` with the rows written to a CSV file by ``np.savetxt``."""
    g = baselines.geometry(name)
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "baseline.csv"
        for _ in range(repeats):
            start = time.perf_counter()
            poses = baselines.grid(baselines.BOXES[name], side)
            det, sigma = baselines.baseline(name, g, poses)
            rows = np.column_stack([poses, det, sigma])
            np.savetxt(out, rows, fmt="%.17g", delimiter=",", header="x,y,z,det,sigma_ratio")
            times.append(time.perf_counter() - start)
    return side**3 / statistics.median(times)


def scan_args(name: str, side: int, out: Path, workers: int) -> list[str]:
    args = ["scan", str(ROOT / "robots" / f"{name}.yaml")]
    for c, (lo, hi) in zip("xyz", baselines.BOXES[name], strict=True):
        args += ["--range", f"{c}={lo}:{hi}:{side}" if side > 1 else f"{c}={lo}:{lo}:1"]
    return [*args, "--out", str(out), "--no-progress", "--workers", str(workers)]


def scan_seconds(name: str, side: int, workers: int) -> float:
    """Wall time of ``gcasing scan`` to a CSV in a fresh process; checks the row count."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "scan.csv"
        start = time.perf_counter()
        subprocess.run(
            [*_gcasing(), *scan_args(name, side, out, workers)],
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        elapsed = time.perf_counter() - start
        with out.open() as f:
            rows = sum(1 for _ in f) - 1
    if rows != side**3:
        raise RuntimeError(f"{name}: {rows} rows, expected {side**3}")
    return elapsed


def check_seconds(repeats: int = 5, *, bytecode: bool = True) -> list[float]:
    """Wall times of ``gcasing check robots/3-upu.yaml``, with Python's bytecode cache
    allowed (``bytecode``) or not."""
    import os

    env = dict(os.environ)
    times = []
    with tempfile.TemporaryDirectory() as empty:
        if bytecode:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
        else:
            # Compiled modules are looked for in an empty folder and never written, so
            # every module is compiled at each start (PYTHONDONTWRITEBYTECODE alone
            # still reads the caches the warm-up wrote).
            env["PYTHONDONTWRITEBYTECODE"] = "1"
            env["PYTHONPYCACHEPREFIX"] = empty
        command = [*_gcasing(), "check", str(ROOT / "robots" / "3-upu.yaml")]
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=env)  # warm-up
        for _ in range(repeats):
            start = time.perf_counter()
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=env)
            times.append(time.perf_counter() - start)
    return times


Key = tuple[str, int, str]
CATEGORIES: list[tuple[str, Callable[[Key], bool]]] = [
    ("closure solve", lambda k: k[0].endswith("gcasing/kinematics/batch.py") and k[2] == "solve"),
    (
        "batched verdicts",
        lambda k: k[0].endswith("gcasing/engine/scan.py") and k[2] == "_verdicts",
    ),
    ("per-pose path", lambda k: k[0].endswith("gcasing/verdict/analysis.py")),
    (
        "CSV text and writes",
        lambda k: (
            (k[0].endswith("gcasing/io/rows.py") and k[2] in ("csv_lines", "csv_header"))
            or k[2]
            in (
                "<method 'writerow' of '_csv.writer' objects>",
                "<method 'writerows' of '_csv.writer' objects>",
                "<method 'write' of '_io.TextIOWrapper' objects>",
            )
        ),
    ),
    ("file load", lambda k: k[0].endswith("gcasing/model/loader.py") and k[2] == "load"),
]


def profile(name: str, side: int, path: Path) -> tuple[float, dict[str, float]]:
    """cProfile of one ``--workers 1`` scan in this process: total seconds, shares."""
    import gcasing.engine.scan  # noqa: F401  (imported before: the profile is of the scan)
    from gcasing.cli import app

    with tempfile.TemporaryDirectory() as tmp:
        profiler = cProfile.Profile()
        profiler.enable()
        with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):
            app(scan_args(name, side, Path(tmp) / "scan.csv", 1), standalone_mode=False)
        profiler.disable()
    profiler.dump_stats(str(path))
    stats: dict[Key, Any] = pstats.Stats(str(path)).stats  # type: ignore[attr-defined]
    total = sum(entry[2] for entry in stats.values())
    shares = {}
    for label, member in CATEGORIES:
        members = {k for k in stats if member(k)}
        # Time entering the category from outside it: nested calls counted once.
        inflow = sum(
            edge[3]
            for k in members
            for caller, edge in stats[k][4].items()
            if caller not in members
        )
        shares[label] = inflow / total
    shares["rest (grid, rows, orientation, pipeline, CLI)"] = 1.0 - sum(shares.values())
    return total, shares


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=60, help="points per axis (side^3 poses)")
    parser.add_argument(
        "--orthoglide-side", type=int, default=None, help="the Orthoglide's side (--side's)"
    )
    parser.add_argument("--profile-side", type=int, default=40, help="side of the profiled scans")
    parser.add_argument("--profile-dir", type=Path, default=Path(tempfile.gettempdir()))
    args = parser.parse_args()
    sides = {name: args.side for name in baselines.BOXES}
    sides["orthoglide"] = args.orthoglide_side or args.side

    a = det_rate()
    svd = svd_rate()
    print(f"(a) numpy batched det of 10^6 random 6x6: {a:,.0f} per second", flush=True)
    print(f"    numpy batched singular values of 6x6: {svd:,.0f} per second", flush=True)
    header = (
        "robot", "poses", "(b) numpy/s", "numpy+CSV/s", "(c) 1w/s", "(c) 2w/s", "start s",
        "net 1w/s", "net 2w/s",
    )  # fmt: skip
    print("{:<13}{:>8}{:>13}{:>13}{:>11}{:>11}{:>9}{:>10}{:>10}".format(*header), flush=True)
    results = {}
    for name, side in sides.items():
        b = baseline_rate(name, args.side)
        b_csv = baseline_csv_rate(name, args.side)
        start_up = statistics.median(scan_seconds(name, 1, 1) for _ in range(3))
        one = scan_seconds(name, side, 1)
        two = scan_seconds(name, side, 2)
        n = side**3
        results[name] = (b, b_csv, n / one, n / two)
        print(
            f"{name:<13}{n:>8}{b:>13,.0f}{b_csv:>13,.0f}{n / one:>11,.0f}{n / two:>11,.0f}"
            f"{start_up:>9.2f}"
            f"{n / (one - start_up):>10,.0f}{n / (two - start_up):>10,.0f}",
            flush=True,
        )
    for bytecode in (True, False):
        check = check_seconds(bytecode=bytecode)
        cache = "bytecode cached" if bytecode else "no bytecode cache"
        print(
            f"(d) gcasing check robots/3-upu.yaml ({cache}): median "
            f"{statistics.median(check):.3f} s (runs {', '.join(f'{t:.3f}' for t in check)})",
            flush=True,
        )
    print("ratios (targets: scan/numpy >= 2, scan/det >= 0.20 (0.05 Verne), 2w/1w >= 1.8)")
    print("{:<13}{:>13}{:>13}{:>13}{:>11}{:>11}{:>9}".format(
        "robot", "1w/numpy", "2w/numpy", "2w/numpy+CSV", "1w/det", "2w/det", "2w/1w"))  # fmt: skip
    for name, (b, b_csv, one, two) in results.items():
        print(
            f"{name:<13}{one / b:>13.5f}{two / b:>13.5f}{two / b_csv:>13.5f}{one / a:>11.5f}"
            f"{two / a:>11.5f}{two / one:>9.2f}",
            flush=True,
        )
    print(f"profile of one --workers 1 scan (in process, files in {args.profile_dir})")
    for name in sides:
        side = min(args.profile_side, sides[name])
        path = args.profile_dir / f"gcasing-scan-{name}.prof"
        total, shares = profile(name, side, path)
        parts = ", ".join(f"{label} {share:.0%}" for label, share in shares.items())
        print(f"{name} ({side}^3, {total:.1f} s profiled): {parts}", flush=True)


if __name__ == "__main__":
    main()
