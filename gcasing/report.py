"""Rendering of results: JSON documents, rich tables, CSV rows, GitHub annotations, text.

Nothing here computes: it formats :class:`gcasing.analysis.PoseResult` objects.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.analysis import PoseResult
from gcasing.gca import SUPERBRACKET_MONOMIALS
from gcasing.model import Robot

if TYPE_CHECKING:
    from rich.console import Console

    from gcasing.poses import Grid
    from gcasing.rows import ScanRow

    Row = PoseResult | ScanRow

__all__ = [
    "csv_text",
    "document",
    "explain_text",
    "github_lines",
    "json_safe",
    "plot_map",
    "print_results",
    "summary",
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


def _fmt(value: float | None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}"


def _task_text(result: Row) -> str:
    return ", ".join(f"{k}={_fmt(v, 6)}" for k, v in result.task.items()) or "-"


def summary(results: Sequence[Row], measure: str) -> dict[str, Any]:
    """Counts by kind and the pose of smallest margin."""
    from gcasing.rows import Tally

    return Tally(measure, 0.0).add_rows(results, ()).summary()


def print_results(
    console: Console,
    robot: Robot,
    results: Sequence[Row],
    *,
    measure: str,
    margin: float,
    detailed: bool,
) -> None:
    """A rich table of the results, and per pose details when ``detailed``."""
    from rich.table import Table

    table = Table(title=f"{robot.name} ({robot.path})", title_justify="left")
    for name in robot.task:
        table.add_column(f"{name} [{_unit(robot, name)}]", justify="right")
    for column in ("verdict", "kind", "class", "det", "σ ratio", "conditions (unit)"):
        table.add_column(column)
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
        )
    console.print(table)
    if not detailed:
        return
    for r in results:
        if not isinstance(r, PoseResult):
            continue  # a batched scan row has no details to show
        console.print(f"[bold]{_task_text(r)}[/bold]: {r.kind}", highlight=False)
        if r.message:
            console.print(f"  {r.message}", highlight=False)
        if r.classification is not None:
            equivalent = ", ".join(r.classification.equivalent_classes)
            line = f"  class {r.klass}" + (f" (equivalent: {equivalent})" if equivalent else "")
            console.print(line, highlight=False)
            for name, (raw, unit) in r.conditions().items():
                console.print(f"  {name}: {_fmt(raw, 6)} (unit {_fmt(unit, 6)})", highlight=False)
            if r.classification.case():
                console.print(f"  case: {r.classification.case()}", highlight=False)
        if r.verdict is not None:
            if r.verdict.reason:
                console.print(f"  {r.verdict.reason}", highlight=False)
            for twist in r.verdict.uncontrolled:
                console.print(f"  uncontrolled motion: {twist.words}", highlight=False)


def csv_text(robot: Robot, results: Sequence[Row]) -> str:
    """One CSV row per pose: task coordinates, status, kind, class, det, σ-ratio, conditions."""
    from gcasing.rows import csv_fields, csv_header

    names = sorted({n for r in results for n in r.conditions()})
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(csv_header(robot.task, names))
    for r in results:
        writer.writerow(csv_fields(robot.task, r, names))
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
    lines = []
    for r in failing:
        why = r.reason
        if r.kind == "none":
            why = f"{measure} = {_fmt(r.measure(measure))} is below the margin {margin:g}"
        title = f"{robot.name}: {r.kind} at {_task_text(r)}"
        lines.append(f"::error file={robot.path},title={_escape(title)}::{_escape(why)}")
    lines.append(
        f"::notice file={robot.path},title={_escape(robot.name)}::"
        f"{counts['poses']} poses, {counts['singular']} singular, "
        f"{counts['unreachable']} unreachable, "
        f"{len(failing) if n_failing is None else n_failing} failing"
    )
    return lines


def _escape(text: str) -> str:
    return (
        text.replace("%", "%25")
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
        return "\n".join(out)
    pose = result.assembly.pose
    out.append(
        "platform pose: "
        + ", ".join(
            f"{n}={_fmt(float(v), 6)}"
            for n, v in zip(("x", "y", "z", "rx", "ry", "rz"), pose, strict=True)
        )
        + f" (closure residual {_fmt(result.assembly.residual, 3)} {robot.units})"
    )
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
        c = result.classification
        out.append("")
        equivalent = ", ".join(c.equivalent_classes) or "none"
        out.append(f"Class {c.klass} (equivalent representations: {equivalent})")
        for rep in c.representations:
            out.append(f"  {rep.name}: class {rep.klass}")
            if rep.klass == "general":
                types = ", ".join(f"{w.role} {w.type}" for w in rep.rows)
                out.append(f"    not a class of Sec. IV: {types}")
                continue
            out.append(
                "    GCA points (dimensionless, w = 0 at infinity), in the positions a..l "
                "of Eq. (13):"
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
    return "\n".join(out)


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" if abs(x) > 5e-13 else "0" for x in v) + ")"


def _line(w: Any) -> str:
    if w.type == "couple":
        return f"couple about {_vec(w.direction)}"
    text = f"{w.type} along {_vec(w.direction)} through {_vec(w.point)}"
    if w.type == "screw":
        text += f", pitch {w.pitch:.6g}"
    return text


def plot_map(
    path: str,
    robot: Robot,
    grid: Grid,
    values: FloatArray,
    *,
    measure: str,
    signed: bool,
    singular: Sequence[tuple[float, float]] = (),
) -> None:
    """A singularity map of a 2-D scan: ``values`` (grid order, NaN where unreachable) in
    a colour map — diverging when ``signed``, its zero level drawn as singularity curves
    — and the ``singular`` poses (coordinates on the two axes) marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    names = list(grid.axes)
    if len(names) != 2:
        raise ValueError("a singularity map needs a 2-D scan (two --range options)")
    field = np.ma.masked_invalid(values.reshape(grid.shape))
    x, y = grid.axes[names[0]], grid.axes[names[1]]
    fig, ax = plt.subplots(figsize=(7.0, 5.6), dpi=120)
    cmap = plt.get_cmap("RdBu_r" if signed else "viridis").with_extremes(bad="0.75")
    finite = field.compressed()
    if signed and finite.size:
        bound = float(np.max(np.abs(finite))) or 1.0
        norm = TwoSlopeNorm(vcenter=0.0, vmin=-bound, vmax=bound)
    else:
        norm = None
    mesh = ax.pcolormesh(x, y, field.T, cmap=cmap, norm=norm, shading="nearest")
    label = {
        "det": "normalised det",
        "sigma_ratio": "σ_min/σ_max",
        "condition": "smallest |condition|",
    }
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    ax.set_aspect("equal" if _unit(robot, names[0]) == _unit(robot, names[1]) else "auto")
    colour_axis = make_axes_locatable(ax).append_axes("right", size="4%", pad=0.12)
    fig.colorbar(mesh, cax=colour_axis, label=label.get(measure, f"{measure} (unit)"))
    crossing = bool(
        signed
        and finite.size
        and np.nanmin(values) < 0 < np.nanmax(values)
        and min(field.shape) > 1
    )
    if crossing:
        ax.contour(x, y, field.T, levels=[0.0], colors="k", linewidths=1.6)
    if singular:
        sx, sy = zip(*singular, strict=True)
        ax.plot(sx, sy, "kx", markersize=5, label="singular pose")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel(f"{names[0]} [{_unit(robot, names[0])}]")
    ax.set_ylabel(f"{names[1]} [{_unit(robot, names[1])}]")
    others = {n: v for n, v in robot.home_task().items() if n not in names}
    fixed = ", ".join(f"{n}={_fmt(v, 4)}" for n, v in others.items())
    ax.set_title(
        f"{robot.name}: singularity map"
        + (f" ({fixed})" if fixed else "")
        + (
            "\nblack curve: zero level (parallel singularity); grey: unreachable"
            if crossing
            else "\nno parallel singularity crossed in this window; grey: unreachable"
        ),
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
