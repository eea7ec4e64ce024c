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
("finish": the finished file itself, not copied into another; ``inf`` where there is none).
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
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

SCANS = {
    "3-upu": ["x=-0.1:0.1:100", "y=-0.1:0.1:100", "z=0.3:0.4:{z}"],
    "mcgill-smg": ["x=-0.1:0.35:60", "y=0.2:0.4:50", "z=0.05:0.15:10"],
}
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
    from gcasing.io.sections import CsvSection, ParquetSection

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
            csv_path = out_dir / f"{name}.csv"
            start = time.perf_counter()
            section: Any = CsvSection(task, names, out_dir)
            for block in use:
                section.add(block)
            with csv_path.open("w", encoding="utf-8", newline="") as f:
                section.write_to(f)
            csv_seconds = time.perf_counter() - start
            start = time.perf_counter()
            section = ParquetSection(task, names, out_dir)
            for block in use:
                section.add(block)
            parquet_path = section.finish()
            parquet_seconds = time.perf_counter() - start
            final = out_dir / f"{name}.parquet"
            os.replace(parquet_path, final)
            finish_seconds = math.inf  # CSV by CsvSection.finish, where there is one
            if hasattr(CsvSection, "finish"):
                start = time.perf_counter()
                section = CsvSection(task, names, out_dir)
                for block in use:
                    section.add(block)
                os.replace(section.finish(), out_dir / f"{name}.finished.csv")
                finish_seconds = time.perf_counter() - start
            if warm:
                figures["warm_s"] += csv_seconds + parquet_seconds
                continue
            figures[name] = {
                "rows": rows,
                "csv_us": csv_seconds / rows * 1e6,
                "csv_finish_us": finish_seconds / rows * 1e6,
                "parquet_us": parquet_seconds / rows * 1e6,
                "csv_bytes": csv_path.stat().st_size,
                "parquet_bytes": final.stat().st_size,
                "csv_sha": hashlib.sha256(csv_path.read_bytes()).hexdigest(),
                "row_groups": pq.ParquetFile(final).num_row_groups,
            }
    return figures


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
                    b = best.setdefault(
                        (t, name),
                        {"csv_us": math.inf, "csv_finish_us": math.inf, "parquet_us": math.inf},
                    )
                    for key in b:
                        b[key] = min(b[key], figures[name][key])
        for t, (tree, compression) in enumerate(runs):
            warm = last[t]["warm_s"]
            print(
                f"{tree} {compression or ''}: the first pass (imports, 2 blocks each) {warm:.3f} s"
            )
        print(
            f"{'tree':<24}{'scan':<12}{'rows':>8}{'CSV µs':>8}{'finish':>8}{'Parquet µs':>11}"
            f"{'CSV MB':>8}{'Parquet MB':>11}{'groups':>7}  same as first"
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
                    f"{label:<24}{name:<12}{f['rows']:>8}{b['csv_us']:>8.3f}{b['csv_finish_us']:>8.3f}"
                    f"{b['parquet_us']:>11.3f}{f['csv_bytes'] / 1e6:>8.2f}"
                    f"{f['parquet_bytes'] / 1e6:>11.2f}{f['row_groups']:>7}"
                    f"  csv {csv_same}, parquet {pq_same}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
