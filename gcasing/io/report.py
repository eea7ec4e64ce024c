"""Rendering of results: JSON documents, rich tables, CSV rows, GitHub annotations, text.

Nothing here computes: it formats :class:`gcasing.verdict.analysis.PoseResult` objects.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from gcasing.model.robot import Robot
from gcasing.text import shown
from gcasing.verdict.analysis import PoseResult
from gcasing.verdict.gca import SUPERBRACKET_MONOMIALS

if TYPE_CHECKING:
    from rich.console import Console
    from rich.text import Text

    from gcasing.classify import Classification
    from gcasing.io.rows import ScanRow

    Row = PoseResult | ScanRow

__all__ = [
    "annotation_path",
    "csv_text",
    "document",
    "explain_document",
    "explain_text",
    "github_lines",
    "json_safe",
    "print_results",
    "print_sweep",
    "summary",
    "task_units",
]


UNITS = {"x": "length", "y": "length", "z": "length", "rx": "rad", "ry": "rad", "rz": "rad"}


def json_safe(value: Any) -> Any:
    """``value`` with NaN and infinities as ``None`` and numpy scalars as Python numbers."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def document(
    robot: Robot,
    results: Sequence[Row],
    *,
    tolerance: float,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The JSON document of ``docs/cli.md`` for one robot."""
    out: dict[str, Any] = {
        "robot": robot.name,
        "file": robot.path,
        "units": robot.units,
        "task_coordinates": list(robot.task),
        "tolerance": tolerance,
        "results": [r.to_dict() for r in results],
    }
    if extra:
        out.update(extra)
    return json_safe(out)  # type: ignore[no-any-return]


def _unit(robot: Robot, name: str) -> str:
    return robot.units if UNITS[name] == "length" else "rad"


def task_units(robot: Robot) -> dict[str, str]:
    """The unit of each task coordinate of ``robot`` (its length unit, or ``rad``): the
    axis labels of its singularity maps."""
    return {name: _unit(robot, name) for name in robot.task}


def _fmt(value: float | None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}"


def _task_text(result: Row) -> str:
    return ", ".join(f"{k}={_fmt(v, 6)}" for k, v in result.task.items()) or "-"


def summary(results: Sequence[Row], measure: str) -> dict[str, Any]:
    """Counts by kind and the pose of smallest margin."""
    from gcasing.io.tally import Tally

    return Tally(measure, 0.0).add_rows(results, ()).summary()


def _title(text: str) -> Text:
    """A table's title: through the text sink (:func:`gcasing.text.shown`), as text,
    never markup, and on one line (rich wraps a title to the table's width, and a line
    it wraps could start with a workflow command's ``::`` from a name)."""
    from rich.text import Text

    return Text(shown(text), no_wrap=True, overflow="ignore")


def print_results(
    console: Console,
    robot: Robot,
    results: Sequence[Row],
    *,
    measure: str,
    margin: float,
    detailed: bool,
) -> None:
    """A rich table of the results, and per pose details when ``detailed``. Why a pose
    is unreachable or invalid (or changed working mode) is in the details, or without
    them in a last column of the table."""
    from rich.markup import escape
    from rich.table import Table
    from rich.text import Text

    table = Table(title=_title(f"{robot.name} ({robot.path})"), title_justify="left")
    for name in robot.task:
        table.add_column(escape(shown(f"{name} [{_unit(robot, name)}]")), justify="right")
    for column in ("verdict", "kind", "class", "det", "σ ratio", "conditions (unit)"):
        table.add_column(column)
    named = [leg.name for leg in robot.legs if any(_modes(r).get(leg.name) for r in results)]
    if named:
        table.add_column(escape(shown(f"modes ({', '.join(named)})")))
        table.add_column("assembly")
    why = not detailed and any(r.message for r in results)
    if why:
        table.add_column("message")
    for r in results:
        verdict = "pass" if r.passes(measure, margin) else "FAIL"
        conditions = ", ".join(f"{n}={_fmt(u)}" for n, (_, u) in r.conditions().items())
        det, sigma = r.det, r.sigma_ratio
        table.add_row(
            *[_fmt(r.task.get(n), 6) for n in robot.task],
            verdict,
            r.kind,
            r.klass or "-",
            _fmt(det),
            _fmt(sigma),
            conditions or "-",
            *(
                [
                    Text(shown(" ".join(_modes(r).get(n) or "-" for n in named))),
                    getattr(r, "assembly_mode", None) or "-",
                ]
                if named
                else []
            ),
            *([Text(shown(r.message))] if why else []),
        )
    console.print(table)
    if not detailed:
        return
    for r in results:
        if not isinstance(r, PoseResult):
            continue  # a batched scan row has no details to show
        console.print(f"[bold]{escape(_task_text(r))}[/bold]: {escape(r.kind)}", highlight=False)
        if r.message:
            console.print(shown(f"  {r.message}"), highlight=False, markup=False)
        if r.classification is not None:
            equivalent = ", ".join(r.classification.equivalent_classes)
            line = f"  class {r.klass}" + (f" (equivalent: {equivalent})" if equivalent else "")
            console.print(shown(line), highlight=False, markup=False)
            for name, (raw, unit) in r.conditions().items():
                console.print(
                    f"  {name}: {_fmt(raw, 6)} (unit {_fmt(unit, 6)})",
                    highlight=False,
                    markup=False,
                )
            if r.classification.case():
                console.print(
                    shown(f"  case: {r.classification.case()}"), highlight=False, markup=False
                )
        if r.verdict is not None:
            if r.verdict.reason:
                console.print(shown(f"  {r.verdict.reason}"), highlight=False, markup=False)
            for twist in r.verdict.uncontrolled:
                console.print(
                    shown(f"  uncontrolled motion: {twist.words}"), highlight=False, markup=False
                )


def _modes(row: Row) -> dict[str, str | None]:
    """A row's working modes (leg → mode)."""
    return dict(getattr(row, "modes", None) or {})


def _mode_lines(robot: Robot, result: PoseResult) -> list[str]:
    """What ``explain`` says of the working and assembly modes of a result."""
    declared = {leg.name: leg.mode for leg in robot.legs}
    named = [
        f"{leg} {mode} ("
        + ("declared" if declared.get(leg) else "the reference configuration's")
        + ("" if result.asked_modes.get(leg) in (None, mode) else ", not the one asked")
        + ")"
        for leg, mode in result.modes.items()
        if mode is not None
    ]
    if not named:
        return ["working modes: not named (no leg has a closed-form inverse kinematics)"]
    aspect = {
        "reference": "the reference pose's (same sign of det dq_a/dtask)",
        "other": "not the reference pose's (the other sign of det dq_a/dtask)",
        None: "not defined here (a singularity, or not as many actuators as task coordinates)",
    }[result.assembly_mode]
    return [f"working modes: {', '.join(named)}", f"assembly mode: {aspect}"]


def csv_text(robot: Robot, results: Sequence[Row]) -> str:
    """One CSV row per pose: task coordinates, status, kind, class, det, σ-ratio, conditions
    (the columns and the rendering of a scan's CSV: :class:`gcasing.io.rows.RowBlock`,
    :func:`gcasing.io.csvtext.csv_lines`)."""
    from gcasing.io.csvtext import csv_lines
    from gcasing.io.rows import RowBlock, csv_header

    names = sorted({n for r in results for n in r.conditions()})
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(csv_header(robot.task, names))
    block = RowBlock.from_rows(results, robot.task)
    buffer.write(csv_lines(block.columns(names)).decode("utf-8"))
    return buffer.getvalue()


def github_lines(
    robot: Robot,
    failing: Sequence[Row],
    counts: dict[str, Any],
    *,
    measure: str,
    margin: float,
    n_failing: int | None = None,
) -> list[str]:
    """GitHub Actions commands: an ``::error`` per failing pose, a ``::notice`` summary
    (``counts`` is :func:`summary`'s; ``n_failing`` defaults to ``len(failing)``)."""
    file = _escape(annotation_path(robot.path))
    lines = []
    for r in failing:
        why = r.reason
        if r.kind == "none":
            why = f"{measure} = {_fmt(r.measure(measure))} is below the margin {margin:g}"
        title = f"{robot.name}: {r.kind} at {_task_text(r)}"
        lines.append(f"::error file={file},title={_escape(title)}::{_escape(why)}")
    lines.append(
        f"::notice file={file},title={_escape(robot.name)}::"
        f"{counts['poses']} poses, {counts['singular']} singular, "
        f"{counts['unreachable']} unreachable, "
        f"{len(failing) if n_failing is None else n_failing} failing"
    )
    return lines


def annotation_path(path: str | None) -> str:
    """A file as an annotation names it: normalised (``docs/examples/../../robots/x.yaml``
    is ``robots/x.yaml``) and relative to the working directory when it lies under it
    (a workflow runs at the repository's root)."""
    if not path:
        return ""
    normal = os.path.normpath(path)
    absolute, here = os.path.abspath(normal), os.getcwd()
    try:
        inside = os.path.commonpath([absolute, here]) == here
    except ValueError:  # another drive
        inside = False
    return os.path.relpath(absolute, here) if inside else normal


def _escape(text: str) -> str:
    """``text`` in a workflow command's property or message: through the text sink
    (:func:`gcasing.text.shown`: control and bidi characters visible), then
    percent-encoded as GitHub Actions decodes it."""
    return (
        shown(text)
        .replace("%", "%25")
        .replace("\r", "%0D")
        .replace("\n", "%0A")
        .replace(",", "%2C")
        .replace(":", "%3A")
    )


def explain_text(robot: Robot, result: PoseResult) -> str:
    """The long form for one pose: screws, wrenches, governing lines, GCA points, conditions."""
    out = [f"{robot.name} ({robot.path}) at {_task_text(result)}: {result.status}"]
    if result.assembly is None or result.verdict is None or result.status != "assembled":
        out.append(f"  {result.message}")
        return "\n".join(map(shown, out))
    pose = result.assembly.pose
    out.append(
        "platform pose: "
        + ", ".join(
            f"{n}={_fmt(float(v), 6)}"
            for n, v in zip(("x", "y", "z", "rx", "ry", "rz"), pose, strict=True)
        )
        + f" (closure residual {_fmt(result.assembly.residual, 3)} {robot.units})"
    )
    a = result.assembly
    refined = "refined to a singular root" if a.refinement == "singular root" else "Newton"
    out.append(
        f"assembly accuracy: {a.accuracy:.2g} ({refined}"
        + (f", closure null space +{a.nullity}" if a.nullity else "")
        + f"); sigma ratio and ranks known to {result.verdict.accuracy:.2g}"
    )
    out.extend(_mode_lines(robot, result))
    if result.message:
        out.append(result.message)
    out.append("")
    out.append("Joint screws (world frame, direction; moment):")
    for chain in result.assembly.chains:
        out.append(f"  chain {chain.leg}/{chain.branch}:")
        for j in chain.joints:
            mark = " (actuated)" if j.actuated else ""
            for k, screw in enumerate(j.screws):
                out.append(f"    {j.joint}[{k}] {j.type}{mark}: {_vec(screw)}")
    out.append("")
    out.append("Wrenches applied by each leg (Sec. III.B):")
    for lw in result.verdict.legs:
        out.append(f"  leg {lw.leg}:" + (f" {lw.reason}" if lw.reason else ""))
        for w in lw.constraint:
            out.append(f"    constraint {_line(w)}")
        for w in lw.actuation:
            out.append(f"    actuation of {w.joint}: {_line(w)}")
        for w in lw.chain_actuation if lw.chain_forces_span else ():
            out.append(f"    chain force {w.branch} ({w.joint}): {_line(w)}")
    out.append("")
    v = result.verdict
    out.append(
        f"Inverse Jacobian: {len(v.rows)} rows, rank {v.rank}, det {_fmt(v.det, 6)}, "
        f"sigma ratio {_fmt(v.sigma_ratio, 6)} (tolerance {v.tolerance:g})"
    )
    out.append(f"Verdict: {v.kind}: {v.reason}")
    for twist in v.uncontrolled:
        out.append(f"  uncontrolled motion: {twist.words}")
    if result.classification is not None:
        out.append("")
        out.extend(_classification_lines(result.classification))
    return "\n".join(map(shown, out))  # each line through the text sink


def _classification_lines(c: Classification) -> list[str]:
    """:func:`explain_text`'s class section: each representation's class, its GCA points
    in the positions of Eq. (13), its superbracket and vanishing monomials, and its
    conditions with their equations and the case."""
    out: list[str] = []
    equivalent = ", ".join(c.equivalent_classes) or "none"
    out.append(f"Class {c.klass} (equivalent representations: {equivalent})")
    for rep in c.representations:
        out.append(f"  {rep.name}: class {rep.klass}")
        if rep.klass == "general":
            types = ", ".join(f"{w.role} {w.type}" for w in rep.rows)
            out.append(f"    not a class of Sec. IV: {types}")
            continue
        out.append(
            "    GCA points (dimensionless, w = 0 at infinity), in the positions a..l of Eq. (13):"
        )
        for position, name, point in zip("abcdefghijkl", rep.labels, rep.points, strict=True):
            out.append(f"      {position}: {name} = {_vec(point)}")
        lines = ", ".join(rep.labels[k : k + 2] for k in range(0, 12, 2))
        out.append(f"    superbracket [{lines}], Eq. (13): {_fmt(rep.superbracket, 6)}")
        vanishing = ", ".join(f"y{k}" for k, _ in rep.vanishing)
        out.append(
            f"    vanishing monomials ({len(rep.vanishing)} of 24, brackets of positions): "
            f"{vanishing}"
        )
        for k, why in rep.vanishing:
            _, *words = SUPERBRACKET_MONOMIALS[k - 1]
            out.append(f"      y{k} = [{']['.join(words)}]: {why}")
        for name, cond in rep.conditions.items():
            out.append(
                f"    {name}, Eq. {cond.equation}: {cond.formula} = {_fmt(cond.value, 6)} "
                f"(unit {_fmt(cond.unit, 6)})"
            )
        out.append(f"    case: {rep.case}")
    return out


def explain_document(robot: Robot, result: PoseResult, *, tolerance: float) -> dict[str, Any]:
    """``explain --format json``: the :func:`document` of the pose, and under
    ``explain`` what :func:`explain_text` shows: the assembly's accuracy, every chain's
    joint screws, every leg's wrenches, the inverse Jacobian's verdict and the
    classification (each representation's GCA points, vanishing monomials and
    conditions with their equations)."""
    parts: dict[str, Any] = {}
    a, v = result.assembly, result.verdict
    if a is not None and v is not None and result.status == "assembled":
        parts["assembly"] = {
            "accuracy": a.accuracy,
            "refinement": a.refinement,
            "closure_nullity": a.nullity,
            "modes": dict(result.modes),
            "modes_declared": {leg.name: leg.mode for leg in robot.legs if leg.mode},
            "assembly_mode": result.assembly_mode,
        }
        parts["joint_screws"] = [
            {
                "leg": chain.leg,
                "branch": chain.branch,
                "joints": [
                    {
                        "joint": j.joint,
                        "type": j.type,
                        "actuated": j.actuated,
                        "screws": j.screws.tolist(),
                    }
                    for j in chain.joints
                ],
            }
            for chain in a.chains
        ]
        parts["leg_wrenches"] = [
            {
                "leg": lw.leg,
                "reason": lw.reason,
                "constraint": [w.to_dict() for w in lw.constraint],
                "actuation": [w.to_dict() for w in lw.actuation],
                "chain_forces": [w.to_dict() for w in lw.chain_actuation]
                if lw.chain_forces_span
                else [],
            }
            for lw in v.legs
        ]
        parts["inverse_jacobian"] = v.to_dict()
        if result.classification is not None:
            parts["classification"] = result.classification.to_dict()
    return document(robot, [result], tolerance=tolerance, extra={"explain": parts})


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" if abs(x) > 5e-13 else "0" for x in v) + ")"


def _line(w: Any) -> str:
    if w.type == "couple":
        return f"couple about {_vec(w.direction)}"
    text = f"{w.type} along {_vec(w.direction)} through {_vec(w.point)}"
    if w.type == "screw":
        text += f", pitch {w.pitch:.6g}"
    return text


# --- design sweeps (gcasing.engine.sweep) ------------------------------------------------------


def _share(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.3g}%"


def print_sweep(
    console: Console,
    title: str,
    rows: Sequence[Any],
    names: Sequence[str],
    *,
    measure: str,
    margin: float,
) -> None:
    """A rich table of design rows (:class:`gcasing.engine.sweep.DesignRow`) in the order given
    (the best first): parameters, verdict, the shares of the workspace reachable and
    singular by kind, the smallest σ-ratio and |condition|, the pose of the smallest
    value of the sweep's measure, and why a design is invalid."""
    from rich.markup import escape
    from rich.table import Table
    from rich.text import Text

    from gcasing.engine.sweep import KINDS

    table = Table(title=_title(title), title_justify="left")
    for column in ("rank", "design", *names, "verdict", "reachable", *KINDS):
        table.add_column(escape(shown(column)), justify="right")
    table.add_column("min σ ratio", justify="right")
    table.add_column("min |condition|", justify="right")
    table.add_column(escape(f"at (min {measure})"))
    why = any(r.message for r in rows)
    if why:
        table.add_column("message")
    for rank, r in enumerate(rows, 1):
        verdict = "pass" if r.passed else ("invalid" if r.status == "invalid" else "FAIL")
        at = r.smallest.get(measure)
        table.add_row(
            str(rank),
            str(r.index),
            *(_fmt(r.parameters[n], 6) for n in names),
            verdict,
            _share(r.reachable),
            *(_share(r.fraction(k)) for k in KINDS),
            _fmt(r.smallest["sigma_ratio"].value if "sigma_ratio" in r.smallest else None),
            _fmt(r.smallest["condition"].value if "condition" in r.smallest else None),
            ", ".join(f"{k}={_fmt(v, 6)}" for k, v in at.task.items()) if at else "-",
            *([Text(shown(r.message))] if why else []),
        )
    console.print(table)
