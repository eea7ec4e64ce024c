"""The Menagerie acceptance corpus of issue #22: gcasing's MJCF reader against MuJoCo.

    python benchmarks/menagerie_corpus.py DIR            # table of every selected model
    python benchmarks/menagerie_corpus.py DIR --list     # only the selected files
    python benchmarks/menagerie_corpus.py DIR --json out.json --no-check-time

``DIR`` holds Menagerie model folders (``DIR/<model>/*.xml``, as in the repository
google-deepmind/mujoco_menagerie). :func:`find_models` selects, by parsing each model
file (its ``<include>`` files expanded), **every** model that has an ``<equality>``
constraint (connect, weld, joint, tendon, flex …) or a tendon actuator (an actuator
element with a ``tendon=`` attribute); a model file is an ``.xml`` file directly in a
model folder that is not a ``scene*.xml`` (unless the folder has no other model), is
not ``<include>``d by another file of the folder that is not a scene, and has a body in
its ``<worldbody>``.

For each selected file it reports (a) gcasing's reader and closure verdict at the file's
configuration (``gcasing.model.loop_files.read_loop_model``,
``gcasing.verdict.loopsession.LoopSession``, in a child process with a time and memory
limit), (b) MuJoCo's count (``tests/mujoco_oracle.py``: the nullity of the
equality-constraint Jacobian, free-joint columns dropped, and ``nu``), whether they
agree (gcasing's mobility + idle motions == the oracle's nullity, and gcasing's actuator
count == ``nu``) and the wall time of ``gcasing check FILE`` (a fresh process, start-up
included).

gcasing is imported from the current directory when it holds a ``gcasing`` package (so
``cd /work/wt-mjcf && python /work/wt-corpus/benchmarks/menagerie_corpus.py DIR`` runs
that worktree's reader), else from the installed package; the oracle is always the one
beside this script.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
TIMEOUT = 120.0  # s for one model's gcasing evaluation, and for one `check`
MEMORY = 4 << 30  # bytes of address space for a child process
MAX_INCLUDE_DEPTH = 16


@dataclass(frozen=True)
class Candidate:
    """A selected model file: its folder's name, its path and why it was selected
    (``"equality:connect"``, ``"tendon-actuator:NAME"``, …)."""

    model: str
    path: Path
    reasons: tuple[str, ...]


def _expanded(path: Path, depth: int = 0) -> ET.Element:
    """The root of ``path`` with each ``<include file=...>`` replaced by the children of
    the included file's root (paths relative to the including file, as MuJoCo does)."""
    root = ET.parse(path).getroot()
    if depth > MAX_INCLUDE_DEPTH:
        raise ValueError(f"{path}: includes nested deeper than {MAX_INCLUDE_DEPTH}")
    _expand_into(root, path.parent, depth)
    return root


def _expand_into(element: ET.Element, folder: Path, depth: int) -> None:
    for index, child in reversed(list(enumerate(element))):
        if child.tag == "include":
            included = _expanded(folder / child.get("file", ""), depth + 1)
            element.remove(child)
            for k, grandchild in enumerate(list(included)):
                element.insert(index + k, grandchild)
        else:
            _expand_into(child, folder, depth)


SCENES = ("scene", "mjx_scene")


def included_files(folder: Path) -> set[Path]:
    """The files that some ``.xml`` file of ``folder`` (any depth) includes, a scene's
    includes left out (a scene includes the model it shows)."""
    out: set[Path] = set()
    for xml in folder.rglob("*.xml"):
        if xml.name.startswith(SCENES):
            continue
        try:
            root = ET.parse(xml).getroot()
        except ET.ParseError:
            continue
        for inc in root.iter("include"):
            out.add((xml.parent / inc.get("file", "")).resolve())
    return out


def reasons(root: ET.Element) -> tuple[str, ...]:
    """Why a model (expanded root) is selected: each equality constraint's type, each
    actuator with a ``tendon=`` attribute; empty when neither."""
    out: list[str] = []
    for section in root.iter("equality"):
        out.extend(f"equality:{child.tag}" for child in section)
    for section in root.iter("actuator"):
        out.extend(
            f"tendon-actuator:{child.get('name') or child.get('tendon')}"
            for child in section
            if child.get("tendon")
        )
    return tuple(out)


def model_files(folder: Path) -> list[Path]:
    """The model files of one model folder (module docstring)."""
    included = included_files(folder)
    files = []
    for xml in sorted(folder.glob("*.xml")):
        if xml.resolve() in included:
            continue
        try:
            root = _expanded(xml)
        except (ET.ParseError, OSError, ValueError):
            files.append(xml)  # unreadable: let the readers say why
            continue
        if root.tag == "mujoco" and any(
            child.tag == "body" for wb in root.iter("worldbody") for child in wb
        ):
            files.append(xml)
    models = [f for f in files if not f.name.startswith(SCENES)]
    return models or files


def find_models(root: Path) -> tuple[list[Path], list[Candidate]]:
    """Every model file under ``root`` (one folder per model) and the selected ones."""
    every: list[Path] = []
    selected: list[Candidate] = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        for xml in model_files(folder):
            every.append(xml)
            try:
                why = reasons(_expanded(xml))
            except (ET.ParseError, OSError, ValueError) as exc:
                why = (f"unparsable: {exc}",)
            if why:
                selected.append(Candidate(folder.name, xml, why))
    return every, selected


# --- the two sides ------------------------------------------------------------------------


def _oracle() -> Any:
    """``tests/mujoco_oracle.py`` beside this script (whatever gcasing is imported)."""
    if "mujoco_oracle" in sys.modules:
        return sys.modules["mujoco_oracle"]
    spec = importlib.util.spec_from_file_location(
        "mujoco_oracle", HERE.parent / "tests" / "mujoco_oracle.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["mujoco_oracle"] = module
    spec.loader.exec_module(module)
    return module


def oracle_row(path: Path, keyframe: str | None = None) -> dict[str, Any]:
    """The oracle's numbers for one file, or its error."""
    oracle = _oracle()
    try:
        r = oracle.nullity(path, keyframe=keyframe)
    except oracle.OracleError as exc:
        return {"error": str(exc)}
    return {
        "nullity": r.nullity,
        "rank": r.rank,
        "rows": r.rows,
        "columns": r.columns,
        "nu": r.nu,
        "free": len(r.free_columns),
        "gap": r.gap,
        "residual_file": r.residual_file,
        "residual": r.residual,
        "inactive": list(r.inactive),
        "equalities": r.equalities,
    }


def gcasing_row(path: Path) -> dict[str, Any]:
    """gcasing's reader and verdict at the file's configuration (in this process)."""
    from gcasing.errors import GcasingError
    from gcasing.model.loop_files import read_loop_model
    from gcasing.verdict.loopsession import LoopSession

    start = time.perf_counter()
    try:
        lm = read_loop_model(path)
        pose = LoopSession.open(lm).at({})
    except GcasingError as exc:
        return {"error": str(exc).splitlines()[0], "seconds": time.perf_counter() - start}
    except Exception as exc:  # a crash is a finding, reported as one line
        return {"crash": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    v = pose.verdict
    assert v is not None
    return {
        "mobility": v.mobility,
        "idle": v.idle,
        # the verdict's actuators and those acting through contacts, as check reports them
        "actuators": len(v.actuators) + len(lm.contact_actuators),
        "loops": len(lm.loops),
        "kind": v.kind,
        "seconds": time.perf_counter() - start,
    }


def _limits() -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def _child(args: list[str], timeout: float) -> tuple[int | str, str, float]:
    """Run ``python args`` in the current directory with the limits: (exit code or
    ``"timeout"``, stdout, seconds)."""
    start = time.perf_counter()
    try:
        done = subprocess.run(
            [sys.executable, *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=_limits,
            cwd=os.getcwd(),
        )
    except subprocess.TimeoutExpired:
        return "timeout", "", time.perf_counter() - start
    return done.returncode, done.stdout, time.perf_counter() - start


def gcasing_in_child(path: Path) -> dict[str, Any]:
    code, out, _seconds = _child([str(Path(__file__).resolve()), "--one", str(path)], TIMEOUT)
    if code == "timeout":
        return {"crash": f"no answer within {TIMEOUT:.0f} s"}
    try:
        return dict(json.loads(out.strip().splitlines()[-1]))
    except (ValueError, IndexError):
        return {
            "crash": f"child exited {code} without a result (memory limit {MEMORY >> 30} GiB?)"
        }


def check_time(path: Path) -> tuple[float, int | str]:
    """Wall time and exit code of ``gcasing check FILE`` in a fresh process."""
    code, _, seconds = _child(
        [
            "-c",
            "import sys; sys.path.insert(0, ''); from gcasing.cli import app; app()",
            "check",
            str(path),
        ],
        TIMEOUT,
    )
    return seconds, code


# --- the table ------------------------------------------------------------------------------


def agree(g: dict[str, Any], o: dict[str, Any]) -> bool:
    return (
        "mobility" in g
        and "nullity" in o
        and g["mobility"] + g["idle"] == o["nullity"]
        and g["actuators"] == o["nu"]
    )


def _cell_gcasing(g: dict[str, Any]) -> tuple[str, str, str]:
    if "mobility" in g:
        return "ok", f"{g['mobility']} + {g['idle']}", str(g["actuators"])
    text = g.get("error") or g.get("crash", "?")
    kind = "error" if "error" in g else "CRASH"
    return f"{kind}: {text[:110]}".replace("|", "/"), "-", "-"


def oracle_note(o: dict[str, Any]) -> str:
    """What to know about the oracle's count: a configuration it had to close, one it
    could not close, a rank decision near its tolerance, inactive equalities."""
    notes = []
    if o.get("residual_file", 0.0) > 1e-10:
        notes.append(f"file configuration open by {o['residual_file']:.1e}")
    if o.get("residual", 0.0) > 1e-10:
        notes.append(f"closed only to {o['residual']:.1e}")
    if o.get("gap", float("inf")) < 1e6:
        notes.append(f"rank gap {o['gap']:.1e}")
    if o.get("inactive"):
        notes.append(f"{len(o['inactive'])} inactive equalities")
    return "; ".join(notes)


def table(rows: list[dict[str, Any]]) -> str:
    head = (
        "| model | file | read | gcasing mobility + idle | oracle nullity | "
        "gcasing actuators | MuJoCo nu | agree | check s (exit) | oracle note |"
    )
    lines = [head, "|" + "---|" * 10]
    for row in rows:
        g, o = row["gcasing"], row["oracle"]
        read, mob, act = _cell_gcasing(g)
        null = str(o["nullity"]) if "nullity" in o else f"oracle error: {o['error']}"
        nu = str(o.get("nu", "-"))
        t = row.get("check")
        timing = f"{t[0]:.2f} ({t[1]})" if t else "-"
        lines.append(
            f"| {row['model']} | {row['file']} | {read} | {mob} | {null} | {act} | {nu} | "
            f"{'yes' if agree(g, o) else 'NO'} | {timing} | {oracle_note(o)} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, nargs="?")
    parser.add_argument("--list", action="store_true", help="print the selected files only")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON")
    parser.add_argument("--no-check-time", action="store_true", help="skip timing `check`")
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if Path.cwd().joinpath("gcasing", "__init__.py").is_file():
        sys.path.insert(0, str(Path.cwd()))
    if args.one is not None:  # the child: one model, one JSON line
        print(json.dumps(gcasing_row(args.one)))
        return 0
    if args.root is None:
        parser.error("give the directory of Menagerie model folders")
    every, selected = find_models(args.root)
    print(
        f"{len(every)} model files in {len(list(p for p in args.root.iterdir() if p.is_dir()))} "
        f"folders; {len(selected)} selected (an <equality> or a tendon actuator)"
    )
    for c in selected:
        kinds = sorted(
            {
                r.split(":")[0] + (":" + r.split(":")[1] if r.startswith("equality") else "")
                for r in c.reasons
            }
        )
        print(f"  {c.model}/{c.path.name}: {', '.join(kinds)}")
    if args.list:
        return 0
    rows = []
    for c in selected:
        row: dict[str, Any] = {"model": c.model, "file": c.path.name}
        row["gcasing"] = gcasing_in_child(c.path)
        row["oracle"] = oracle_row(c.path)
        if not args.no_check_time:
            row["check"] = check_time(c.path)
        rows.append(row)
        print(f"  done {c.model}/{c.path.name}", file=sys.stderr, flush=True)
    print(table(rows))
    both = sum(agree(r["gcasing"], r["oracle"]) for r in rows)
    print(f"agree: {both} of {len(rows)}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
