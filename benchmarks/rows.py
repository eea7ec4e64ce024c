"""A scan's rows stage alone (issue #25 item 3): µs a row for CSV and Parquet.

Run from the repository root::

    python benchmarks/rows.py                          # this tree's writers
    python benchmarks/rows.py --against /work/main     # and another tree's, alternated
    python benchmarks/rows.py --blocks /tmp/b.pickle   # keep the blocks for the next run
    python benchmarks/rows.py --compressions none,zstd # and Parquet pages compressed so

The rows are real: the :class:`gcasing.io.rows.RowBlock` objects of two scans, made once
by this tree's engine (``BatchEvaluator.blocks``) and pickled — the 3-UPU on the issue's
x, y ∈ [−0.1, 0.1] × 100, z ∈ [0.3, 0.4] × ``--z`` grid (every row regular) and the McGill SMG
on x ∈ [−0.1, 0.35] × 60, y ∈ [0.2, 0.4] × 50, z ∈ [0.05, 0.15] × 10 (30 000 rows, 3 % of
them per-pose rows: unreachable poses and rows the walk took per pose; written four times
over, 120 000 rows, so that a file's fixed costs weigh as in a larger scan). Each tree's
writers then run in a fresh process (its ``gcasing`` imported, pyarrow imported and
warmed up before the clock), a scan's whole rows stage as ``scan --out`` runs it:
``CsvSection.add`` of every block then ``write_to`` a file (the columns, the verdict
words, the text, the writes: "CSV µs"), ``ParquetSection.add`` of every block then
``finish``, and, where the tree has it, ``CsvSection.finish`` instead of ``write_to``
("finish": the finished file itself, not copied into another; ``inf`` where there is none),
each as elapsed time and as the process's CPU time (user and system: less disturbed by
the other processes of a shared machine).
The trees alternate, ``--rounds`` rounds; a figure is the best round's (the machine is
shared). Printed: the first pass's seconds (the imports and Arrow's first calls, 2 blocks
of each scan in each format: paid once a process), µs a row, the file sizes, the row
groups, and whether the trees' files agree — the CSV
bytes identical, the Parquet tables equal as read back by pyarrow (names, types, values).
``--compressions`` adds runs of this tree with ``gcasing.io.parquet.COMPRESSION`` replaced.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import pickle
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

SCANS = {
    "3-upu": ["x=-0.1:0.1:100", "y=-0.1:0.1:100", "z=0.3:0.4:{z}"],
    "mcgill-smg": ["x=-0.1:0.35:60", "y=0.2:0.4:50", "z=0.05:0.15:10"],
}
KEYS = ("csv_us", "csv_cpu_us", "finish_cpu_us", "parquet_us", "parquet_cpu_us")
TIMES = {"3-upu": 1, "mcgill-smg": 4}
"""How many times a scan's blocks are written one after the other (the SMG's 30 000 rows
four times over: a file's fixed costs, a few milliseconds, weigh as in a larger scan)."""


def make_blocks(path: Path, z: int) -> None:
    """The blocks of every scan of :data:`SCANS`, pickled to ``path`` (this tree's engine)."""
    sys.path.insert(0, str(ROOT))
    from gcasing.engine.scan import BatchEvaluator
    from gcasing.io.poses import grid_from_ranges
    from gcasing.model.loader import load

    scans = {}
    for name, ranges in SCANS.items():
        robot = load(ROOT / "robots" / f"{name}.yaml")
        grid = grid_from_ranges([r.format(z=z) for r in ranges], robot)
        evaluator = BatchEvaluator(robot)
        blocks = list(evaluator.blocks(grid))
        scans[name] = (tuple(robot.task), tuple(evaluator.condition_names), blocks)
        others = sum(len(b.others) for b in blocks)
        print(f"{name}: {grid.size} rows in {len(blocks)} blocks, {others} per-pose", flush=True)
    with path.open("wb") as f:
        pickle.dump(scans, f, protocol=pickle.HIGHEST_PROTOCOL)


def time_tree(blocks_path: Path, out_dir: Path, compression: str | None) -> dict[str, Any]:
    """Time the rows stage of this process's ``gcasing`` (imported from ``sys.path``) on
    the pickled blocks: seconds and output of each scan and format (``compression``: the
    Parquet pages', instead of ``gcasing.io.parquet.COMPRESSION``)."""
    import pyarrow.parquet as pq

    from gcasing.io import parquet
    from gcasing.io.sections import CsvSection

    if compression is not None:
        parquet.COMPRESSION = compression  # type: ignore[attr-defined]

    with blocks_path.open("rb") as f:
        scans = pickle.load(f)
    figures: dict[str, Any] = {"gcasing": str(Path(sys.modules["gcasing"].__file__).parent)}
    figures["warm_s"] = 0.0
    for warm in (True, False):  # a first pass imports and warms pyarrow's kernels
        for name, (task, names, blocks) in scans.items():
            use = blocks[:2] if warm else blocks * TIMES[name]
            rows = sum(len(b) for b in use)
            csv_path, final = out_dir / f"{name}.csv", out_dir / f"{name}.parquet"

            times = {
                "csv": clocked(partial(write, "csv", task, names, use, csv_path)),
                "parquet": clocked(partial(write, "parquet", task, names, use, final)),
            }
            if hasattr(CsvSection, "finish"):
                finished = out_dir / f"{name}.finished.csv"
                times["finish"] = clocked(partial(write, "finish", task, names, use, finished))
            if warm:
                figures["warm_s"] += times["csv"][0] + times["parquet"][0]
                continue
            figures[name] = {
                "rows": rows,
                "csv_bytes": csv_path.stat().st_size,
                "parquet_bytes": final.stat().st_size,
                "csv_sha": hashlib.sha256(csv_path.read_bytes()).hexdigest(),
                "row_groups": pq.ParquetFile(final).num_row_groups,
            }
            for key in ("csv", "finish", "parquet"):
                wall, cpu = times.get(key, (math.inf, math.inf))
                figures[name][f"{key}_us"] = wall / rows * 1e6
                figures[name][f"{key}_cpu_us"] = cpu / rows * 1e6
    return figures


def write(how: str, task: Any, names: Any, blocks: list[Any], path: Path) -> None:
    """``blocks`` written to ``path`` as a scan writes them: ``csv`` (``CsvSection.add``,
    ``write_to``), ``finish`` (``CsvSection.add``, ``finish``) or ``parquet``."""
    from gcasing.io.sections import CsvSection, ParquetSection

    section: Any = (ParquetSection if how == "parquet" else CsvSection)(task, names, path.parent)
    for block in blocks:
        section.add(block)
    if how == "csv":
        with path.open("w", encoding="utf-8", newline="") as f:
            section.write_to(f)
    else:
        os.replace(section.finish(), path)


def clocked(f: Any) -> tuple[float, float]:
    """The wall and CPU seconds (this process's, user and system) of ``f()``, the file it
    writes removed before (not replaced: a new file, as a first scan writes it)."""
    f.args[-1].unlink(missing_ok=True)
    wall, cpu = time.perf_counter(), time.process_time()
    f()
    return time.perf_counter() - wall, time.process_time() - cpu


def run_tree(
    tree: Path, blocks_path: Path, out_dir: Path, compression: str | None = None
) -> dict[str, Any]:
    """:func:`time_tree` in a fresh process importing ``tree``'s ``gcasing``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(tree))
    command = [sys.executable, __file__, "--time", str(blocks_path), "--out-dir", str(out_dir)]
    command += ["--compression", compression] if compression else []
    done = subprocess.run(command, env=env, cwd=tree, capture_output=True, text=True, check=True)
    figures: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    if Path(figures["gcasing"]).resolve() != (tree / "gcasing").resolve():
        raise SystemExit(f"{tree}: imported {figures['gcasing']}")
    return figures


def same_parquet(a: Path, b: Path) -> bool:
    """The two files read back equal by pyarrow: names, types and values."""
    import pyarrow.parquet as pq

    return bool(pq.read_table(a).equals(pq.read_table(b)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", type=Path, action="append", default=[], help="another tree")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--z", type=int, default=30, help="the 3-UPU grid's points along z")
    parser.add_argument("--blocks", type=Path, help="the pickled blocks (made if missing)")
    parser.add_argument(
        "--compressions",
        default="",
        help="also this tree with these Parquet compressions, e.g. none,zstd (comma-separated)",
    )
    parser.add_argument("--compression", help=argparse.SUPPRESS)
    parser.add_argument("--time", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--out-dir", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.time is not None:
        print(json.dumps(time_tree(args.time, args.out_dir, args.compression)))
        return
    runs: list[tuple[Path, str | None]] = [(ROOT, None)]
    runs += [(t.resolve(), None) for t in args.against]
    runs += [(ROOT, c) for c in args.compressions.split(",") if c]
    with tempfile.TemporaryDirectory() as tmp:
        blocks = args.blocks or Path(tmp) / "blocks.pickle"
        if not blocks.exists():
            make_blocks(blocks, args.z)
        best: dict[tuple[int, str], dict[str, float]] = {}
        last: dict[int, dict[str, Any]] = {}
        for r in range(args.rounds):
            order = range(len(runs)) if r % 2 == 0 else reversed(range(len(runs)))
            for t in order:
                figures = run_tree(runs[t][0], blocks, Path(tmp) / f"tree{t}", runs[t][1])
                last[t] = figures
                for name in SCANS:
                    b = best.setdefault((t, name), dict.fromkeys(KEYS, math.inf))
                    for key in b:
                        b[key] = min(b[key], figures[name][key])
        for t, (tree, compression) in enumerate(runs):
            warm = last[t]["warm_s"]
            print(
                f"{tree} {compression or ''}: the first pass (imports, 2 blocks each) {warm:.3f} s"
            )
        print("µs a row, best round; wall: elapsed, cpu: this process's CPU (user + system)")
        print(
            f"{'tree':<24}{'scan':<12}{'rows':>8}{'CSV':>7}{'cpu':>7}{'finish':>7}"
            f"{'Parquet':>8}{'cpu':>7}{'CSV MB':>8}{'Parquet MB':>11}{'groups':>7}  same as first"
        )
        for t, (tree, compression) in enumerate(runs):
            label = str(tree)[-24:] if compression is None else f"{str(tree)[-14:]} {compression}"
            for name in SCANS:
                f, b = last[t][name], best[(t, name)]
                csv_same = f["csv_sha"] == last[0][name]["csv_sha"]
                pq_same = same_parquet(
                    Path(tmp) / f"tree{t}" / f"{name}.parquet",
                    Path(tmp) / "tree0" / f"{name}.parquet",
                )
                print(
                    f"{label:<24}{name:<12}{f['rows']:>8}"
                    + "".join(f"{b[k]:>7.3f}" for k in KEYS[:3])
                    + f" {b['parquet_us']:>7.3f}{b['parquet_cpu_us']:>7.3f}"
                    f"{f['csv_bytes'] / 1e6:>8.2f}"
                    f"{f['parquet_bytes'] / 1e6:>11.2f}{f['row_groups']:>7}"
                    f"  csv {csv_same}, parquet {pq_same}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
