"""What naming and keeping working modes costs: this tree against another, in one run.

    git worktree add /tmp/before <revision>          # e.g. the commit before issue #24
    python benchmarks/modes.py --baseline /tmp/before  # ratios after / before
    python benchmarks/modes.py                         # this tree's times only

For each bundled robot it times, as fresh processes, ``gcasing scan`` of a grid of
its task coordinates around home (``--poses`` poses, CSV to a temporary file) and
``gcasing check`` of its home pose, alternating the two trees run by run (so a load
spike on the shared machine hits both) and reporting medians and the ratio this tree
/ baseline. Each tree's own ``gcasing`` package is imported (the command runs with
the tree as its working directory); the robot files are this tree's. Not a test.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# name: (coordinate, half-width) pairs of the scanned box around home
GRIDS = {
    "3-upu": (("x", 0.05), ("y", 0.05), ("z", 0.05)),
    "3-rps": (("z", 0.05), ("rx", 0.1), ("ry", 0.1)),
    "delta-linear": (("x", 0.04), ("y", 0.04), ("z", 0.05)),
    "verne": (("x", 0.04), ("y", 0.04), ("z", 0.05)),
    "gough-stewart": (("x", 0.03), ("y", 0.03), ("z", 0.03)),
    "mcgill-smg": (("x", 0.05), ("y", 0.05), ("rz", 0.3)),
}


def _home(robot: str) -> dict[str, float]:
    from gcasing.model.loader import load

    r = load(ROOT / "robots" / f"{robot}.yaml")
    return r.home_task()


def _ranges(robot: str, side: int) -> list[str]:
    home = _home(robot)
    out = []
    for name, half in GRIDS[robot]:
        centre = home[name]
        out += ["--range", f"{name}={centre - half}:{centre + half}:{side}"]
    return out


def _time(tree: Path, args: list[str]) -> float:
    command = [sys.executable, "-c", "from gcasing.cli import app; app()", *args]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=tree, capture_output=True, text=True, check=False)
    elapsed = time.perf_counter() - start
    if done.returncode not in (0, 1):
        raise SystemExit(f"{tree}: {' '.join(args[:2])}: exit {done.returncode}: {done.stderr}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="another checkout to compare with")
    parser.add_argument("--side", type=int, default=20, help="points per axis (side^3 poses)")
    parser.add_argument("--runs", type=int, default=3, help="timed runs per tree (median)")
    parser.add_argument("--robots", nargs="*", default=list(GRIDS))
    args = parser.parse_args()
    trees = [ROOT] + ([args.baseline.resolve()] if args.baseline else [])
    print(f"{args.side}^3 = {args.side**3} poses a scan; median of {args.runs} runs\n")
    print(
        f"{'robot':<14} {'command':<6} "
        + " ".join(f"{t.name[:14]:>14}" for t in trees)
        + ("   ratio" if len(trees) == 2 else "")
    )
    with tempfile.TemporaryDirectory() as tmp:
        for robot in args.robots:
            path = str(ROOT / "robots" / f"{robot}.yaml")
            commands = {
                "scan": [
                    "scan",
                    path,
                    *_ranges(robot, args.side),
                    "--workers",
                    "1",
                    "--out",
                    str(Path(tmp) / "rows.csv"),
                ],
                "check": ["check", path],
            }
            for label, command in commands.items():
                times: dict[Path, list[float]] = {t: [] for t in trees}
                for _ in range(args.runs):
                    for tree in trees:
                        times[tree].append(_time(tree, command))
                medians = [statistics.median(times[t]) for t in trees]
                ratio = f"   {medians[0] / medians[1]:.2f}" if len(trees) == 2 else ""
                print(
                    f"{robot:<14} {label:<6} " + " ".join(f"{m:>13.2f}s" for m in medians) + ratio,
                    flush=True,
                )


if __name__ == "__main__":
    main()
