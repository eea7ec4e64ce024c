"""``gcasing check`` over a folder of URDF closed-loop robots, against Pinocchio's own
constraint models (issue #22; not a test: it prints a table).

    python benchmarks/corpus_urdf.py /work/corpus/example-parallel-robots

For every ``*.urdf`` below DIR (one level of sub-folders, as example-parallel-robots'
``robots/<robot>/``): the exit code and time of ``gcasing check FILE -f json`` (a
subprocess, as a user runs it), the generic mobility and actuated rank it reports, and
at the mounted configuration the rank of gcasing's closure Jacobian and of the stack
of Pinocchio's ``getConstraintJacobian`` for the loops placed as Gepetto's loader places
them (``tests/pin_constraints_oracle.py``); ``agree`` says the two have the same rank
and row space (columns matched by joint name). A file gcasing cannot read or mount
has ``-`` for what it could not compute, and its one-line message below the table.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

CHECK = "from gcasing.cli import app; app()"


def _check(urdf: Path) -> tuple[int, float, dict[str, Any] | None, str]:
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", CHECK, "check", str(urdf), "-f", "json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
        check=False,
    )
    elapsed = time.perf_counter() - start
    try:
        document = json.loads(done.stdout)
    except json.JSONDecodeError:
        document = None
    return done.returncode, elapsed, document, done.stderr.strip()


def _oracle(urdf: Path) -> tuple[str, str, str]:
    """(gcasing rank, oracle rank, agree) at the mounted configuration."""
    from gcasing.errors import GcasingError
    from gcasing.model.loop_files import read_loop_model
    from gcasing.model.mounting import mount
    from tests import pin_constraints_oracle as oracle

    try:
        lm = read_loop_model(urdf)
        q = mount(lm, lm.file_configuration()).q
    except GcasingError:
        return "-", "-", "-"
    K = lm.scaled(lm.jacobian(q))
    try:
        check = oracle.Oracle(urdf, Path(lm.sidecar) if lm.sidecar else None)
        J = check.jacobian_at(oracle.joint_coordinates(lm.model, q))
    except (KeyError, ValueError, RuntimeError) as exc:
        return str(oracle.rank(K)), f"({type(exc).__name__})", "-"
    J = J[:, check.columns_for(lm.model)]
    J[:, [k for k in range(lm.model.nv) if k not in lm.dofs()]] = 0.0
    J *= np.linalg.norm(K, 2) / np.linalg.norm(J, 2)
    mine, theirs = oracle.rank(K), oracle.rank(J)
    agree = mine == theirs == oracle.rank(np.vstack([K, J]))
    return str(mine), str(theirs), "yes" if agree else "NO"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", type=Path)
    args = parser.parse_args()
    files = sorted(args.directory.glob("*.urdf")) + sorted(args.directory.glob("*/*.urdf"))
    header = ("file", "exit", "s", "mobility", "actuated rank", "rank", "oracle rank", "agree")
    rows, notes = [], []
    for urdf in files:
        code, elapsed, document, err = _check(urdf)
        generic = (document or {}).get("generic", {})
        mine, theirs, agree = _oracle(urdf)
        name = str(urdf.relative_to(args.directory))
        rows.append(
            (
                name,
                str(code),
                f"{elapsed:.2f}",
                str(generic.get("mobility", "-")),
                str(generic.get("actuated_rank", "-")),
                mine,
                theirs,
                agree,
            )
        )
        if err:
            notes.append(f"{name}: {err.splitlines()[-1]}")
    widths = [max(len(r[k]) for r in [header, *rows]) for k in range(len(header))]
    for row in [header, *rows]:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)))
    for note in notes:
        print(note)


if __name__ == "__main__":
    main()
