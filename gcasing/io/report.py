"""Rendering of results: JSON documents, rich tables, CSV rows, GitHub annotations, text.

Nothing here computes: it formats :class:`gcasing.verdict.analysis.PoseResult` objects.
"""

from __future__ import annotations

import csv
import io
import math
import os
import textwrap
from collections.abc import Mapping, Sequence
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.robot import Robot
from gcasing.text import shown
from gcasing.verdict.analysis import PoseResult
from gcasing.verdict.gca import SUPERBRACKET_MONOMIALS

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from rich.console import Console
    from rich.text import Text

    from gcasing.io.poses import Grid
    from gcasing.io.rows import PlotData, ScanRow

    Row = PoseResult | ScanRow

__all__ = [
    "MAX_MAP_SIDE",
    "PLOT_FORMATS",
    "annotation_path",
    "colour_limits",
    "csv_text",
    "design_map",
    "document",
    "explain_document",
    "explain_text",
    "github_lines",
    "json_safe",
    "plot_design_map",
    "plot_map",
    "print_results",
    "print_sweep",
    "singularity_map",
    "summary",
    "task_units",
]

PLOT_FORMATS = ("png", "svg", "pdf", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")
"""The file formats of a singularity map (by the file name's extension), as matplotlib
writes them."""

MAX_MAP_SIDE = 2048
"""The most poses a singularity map draws along each axis (a map of 2048 × 2048 cells
is beyond what a figure shows; its values, a few numbers a pose, are kept for the
drawing, so this bounds the memory of a map to a few hundred MB)."""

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
    from gcasing.io.rows import Tally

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
    return "\n".join(map(shown, out))  # each line through the text sink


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


_MAP_LABELS = {
    "det": "normalised det",
    "sigma_ratio": "σmin/σmax",
    "log-sigma": "log10 σmin/σmax",
    "condition": "smallest |condition| (unit)",
}
# Zero levels: the det's under the conditions' (for class I, det = actuation · constraint,
# so the det's curve and a condition's coincide and both must stay visible).
_DET_STYLE: dict[str, Any] = {"colors": "k", "linewidths": 3.0, "linestyles": "solid"}
_CONDITION_STYLES: dict[str, tuple[str, Any]] = {
    "actuation": ("tab:green", "dashdot"),
    "constraint": ("magenta", "dashed"),
}
_MORE_STYLES: list[tuple[str, Any]] = [
    ("tab:orange", "dashed"),
    ("tab:cyan", "dashdot"),
    ("tab:olive", "dotted"),
    ("tab:brown", (0, (6, 2, 1, 2, 1, 2))),
    ("tab:pink", (0, (1, 1))),
]
# The kinds of the closure verdict of a closed-loop file (gcasing.verdict.loopsing) are marked
# as their Grassmann-Cayley counterparts: parallel (actuation loss) as actuation, serial
# (a leg stretched or folded) as leg.
_KIND_MARKERS = {
    "actuation": "^",
    "constraint": "X",
    "leg": "s",
    "parallel": "^",
    "serial": "s",
    "parallel+serial": "D",
}
_MORE_MARKERS = ["D", "P", "v", "*"]
_FAILED_KINDS = ("unreachable", "invalid")


def colour_limits(
    values: FloatArray, *, signed: bool, quantile: float = 0.98
) -> tuple[float, float, str]:
    """Limits of a map's colour scale, robust to outliers, and the colour bar's
    ``extend`` (which ends are clipped: ``"neither"``, ``"min"``, ``"max"``, ``"both"``).

    Signed values get a scale symmetric about zero, to the ``quantile`` of |value|
    (``"both"`` when some value lies beyond it); others one from the ``1 - quantile``
    to the ``quantile`` quantile. Quantiles are taken at a value of the data (the
    ``lower`` one), so that one outlier among a few values is clipped too. NaNs are
    ignored; with no finite value the scale is [-1, 1] (signed) or [0, 1].

    Examples
    --------
    >>> values = np.r_[np.linspace(-1.0, 0.5, 99), 1e6]
    >>> colour_limits(values, signed=True)
    (-1.0, 1.0, 'both')
    >>> colour_limits(np.array([0.2, 0.4, np.nan]), signed=False)
    (0.2, 0.4, 'neither')
    """
    finite = values[np.isfinite(values)]
    if not finite.size:
        return (-1.0, 1.0, "neither") if signed else (0.0, 1.0, "neither")
    if signed:
        magnitude = np.abs(finite)
        top = float(magnitude.max())
        bound = float(np.quantile(magnitude, quantile, method="lower")) or top or 1.0
        return -bound, bound, "both" if top > bound else "neither"
    low, high = float(finite.min()), float(finite.max())
    lo = float(np.quantile(finite, 1.0 - quantile, method="higher"))
    hi = float(np.quantile(finite, quantile, method="lower"))
    if hi <= lo:
        lo, hi = low, high
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    extend = {(False, False): "neither", (True, False): "min", (False, True): "max"}
    return lo, hi, extend.get((low < lo, high > hi), "both")


def _changes_sign(values: FloatArray) -> bool:
    finite = values[np.isfinite(values)]
    return bool(finite.size and finite.min() < 0.0 < finite.max())


def _edges(values: FloatArray, width: float) -> FloatArray:
    """Cell edges around grid values (midway between them); a single value gets a cell
    a tenth of ``width`` wide."""
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        return np.array([v[0] - 0.05 * width, v[0] + 0.05 * width])
    middle = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - middle[0]], middle, [2 * v[-1] - middle[-1]]])


def _plot_text(text: str) -> str:
    """``text`` (a name from a file) in a plot's title or label: through the text sink
    (:func:`gcasing.text.shown`), and a ``$`` escaped so that matplotlib does not read
    it as mathtext (a name ``$\\frac$`` is not a formula to parse)."""
    return shown(text).replace("$", "\\$")


def _poses(n: int) -> str:
    return f"{n} pose" if n == 1 else f"{n} poses"


def singularity_map(
    mechanism: str, grid: Grid, data: PlotData, units: Mapping[str, str]
) -> Figure:
    """The figure of a singularity map of a 2-D scan (:func:`plot_map` saves it).

    ``mechanism`` is the name the title gives, ``units`` the unit of each axis by name
    (a robot's task coordinates: :func:`task_units`; a closed-loop file's actuated
    joints: ``rad`` or ``m``). One drawing for both kinds of file: the axes are named
    by the grid, whatever they are.

    The colour field is ``data.measure`` (NaN rows blank) on a scale clipped at the
    quantiles of :func:`colour_limits`, diverging about zero when signed. Over it: the
    zero level of the det and of every condition the rows carry (a contour where the
    field changes sign, in a style of its own, gid ``"zero:det"`` or
    ``"zero:NAME"``), the singular poses of each kind (their own marker), the
    unreachable and invalid poses in grey, and a legend naming each. The title says
    which singular kinds the rows hold and how many poses, and which zero levels cross
    the window; only when there is neither does it say that no parallel singularity is
    in the window.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    names = list(grid.axes)
    if len(names) != 2:
        raise ValueError("a singularity map needs a 2-D scan (two --range options)")
    if len(data) != grid.size:
        raise ValueError(f"a map of {grid.size} poses got {len(data)} values")
    shape = grid.shape
    x, y = grid.axes[names[0]], grid.axes[names[1]]
    width = max(float(np.ptp(x)), float(np.ptp(y))) or 1.0
    cells = _edges(x, width), _edges(y, width)  # a cell around each pose

    def field(values: FloatArray) -> np.ma.MaskedArray[Any, Any]:
        return np.ma.masked_invalid(values.reshape(shape).T)  # rows along the second axis

    fig, ax = plt.subplots(figsize=(7.0, 6.4), dpi=120)
    cmap = plt.get_cmap("RdBu_r" if data.signed else "viridis").with_extremes(bad="white")
    lo, hi, extend = colour_limits(data.values, signed=data.signed)
    mesh = ax.pcolormesh(*cells, field(data.values), cmap=cmap, norm=Normalize(lo, hi))
    kinds = data.kinds
    failed = np.isin(kinds, _FAILED_KINDS)
    handles: list[Any] = []
    if np.any(failed):
        grey = np.where(failed, 1.0, np.nan)
        ax.pcolormesh(*cells, field(grey), cmap=ListedColormap(["0.6"]))
        handles.append(Patch(color="0.6", label=f"unreachable ({_poses(int(failed.sum()))})"))

    crossed: list[str] = []
    levels: list[tuple[str, FloatArray, dict[str, Any]]] = []
    if np.any(np.isfinite(data.det)):
        levels.append(("det", data.det, _DET_STYLE))
    more = iter(_MORE_STYLES * (1 + len(data.conditions) // len(_MORE_STYLES)))
    for name, values in data.conditions.items():
        colour, style = _CONDITION_STYLES.get(name) or next(more)
        levels.append((name, values, {"colors": colour, "linewidths": 1.6, "linestyles": style}))
    for name, values, style in levels:
        if not _changes_sign(values):
            continue
        crossed.append(name)  # the title says so even where no curve can be drawn
        if min(shape) < 2:
            continue  # a contour needs two poses along each axis
        contour = ax.contour(x, y, field(values), levels=[0.0], **style)
        contour.set_gid(f"zero:{name}")
        if not any(np.size(path.vertices) for path in contour.get_paths()):
            continue  # the sign changes only across poses with no value
        handles.append(
            Line2D(
                [],
                [],
                color=style["colors"],
                linewidth=style["linewidths"],
                linestyle=style["linestyles"],
                label="det = 0" if name == "det" else f"{name} condition = 0",
            )
        )

    singular: list[tuple[str, int]] = []
    markers = iter(_MORE_MARKERS * (1 + len(set(kinds.tolist())) // len(_MORE_MARKERS)))
    task = grid.task_values(np.arange(grid.size))
    for kind in sorted(set(kinds.tolist()) - {"none", *_FAILED_KINDS}):
        where = kinds == kind
        count = int(where.sum())
        singular.append((kind, count))
        colour = _CONDITION_STYLES.get(kind, ("k", ""))[0]
        (points,) = ax.plot(
            task[names[0]][where],
            task[names[1]][where],
            linestyle="none",
            marker=_KIND_MARKERS.get(kind) or next(markers),
            markersize=6,
            markerfacecolor=colour,
            markeredgecolor="k",
            markeredgewidth=0.6,
            label=f"{kind} singularity ({_poses(count)})",
        )
        points.set_gid(f"singular:{kind}")
        handles.append(points)

    same_unit = units[names[0]] == units[names[1]]
    ax.set_aspect("equal" if same_unit and min(shape) > 1 else "auto")
    ax.set_xlabel(_plot_text(f"{names[0]} [{units[names[0]]}]"))
    ax.set_ylabel(_plot_text(f"{names[1]} [{units[names[1]]}]"))
    divider = make_axes_locatable(ax)
    colour_axis = divider.append_axes("right", size="4%", pad=0.12)
    label = _MAP_LABELS.get(data.measure, f"{data.measure} condition (unit)")
    fig.colorbar(mesh, cax=colour_axis, extend=extend, label=label)
    if handles:
        # Below the axis label, at a distance in inches whatever the axes' shape.
        legend_axis = divider.append_axes("bottom", size=0.2 * ((len(handles) + 1) // 2), pad=0.5)
        legend_axis.axis("off")
        legend_axis.legend(handles=handles, loc="upper center", ncol=2, fontsize=8, frameon=False)
    ax.set_title(_map_title(mechanism, grid, singular, crossed, label), fontsize=10)
    return fig


def _map_title(
    name: str, grid: Grid, singular: list[tuple[str, int]], crossed: list[str], label: str
) -> str:
    fixed = ", ".join(f"{n}={_fmt(v, 4)}" for n, v in grid.home.items() if n not in grid.axes)
    head = _plot_text(f"{name}: singularity map of the {label}" + (f" ({fixed})" if fixed else ""))
    found = [f"{kind} singularity: {_poses(n)}" for kind, n in singular]
    if crossed:
        zero = [n if n == "det" else f"{n} condition" for n in crossed]
        found.append("crossing zero: " + ", ".join(zero))
    if not found:
        found = ["no parallel singularity in this window"]
    return "\n".join([head, *textwrap.wrap("; ".join(found), 90)])


def plot_map(
    path: str | IO[bytes],
    mechanism: str,
    grid: Grid,
    data: PlotData,
    units: Mapping[str, str],
    format: str | None = None,
) -> None:
    """Save the singularity map of :func:`singularity_map` to ``path`` (PNG, SVG, PDF),
    a file name or a binary file (then ``format``, one of :data:`PLOT_FORMATS`)."""
    fig = singularity_map(mechanism, grid, data, units)  # selects the Agg backend
    import matplotlib.pyplot as plt

    try:
        fig.savefig(path, format=format, bbox_inches="tight")
    finally:
        plt.close(fig)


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


def design_map(
    names: tuple[str, str],
    points: FloatArray,
    values: FloatArray,
    passed: np.ndarray,
    *,
    measure: str,
    margin: float,
    title: str,
) -> Figure:
    """A design-space map of a sweep over two parameters: each design (``points``, shape
    (n, 2)) a marker coloured by ``values`` (the smallest of ``measure`` over its
    workspace) on a scale of :func:`colour_limits`, a design with no value grey, and
    every design that fails the gate crossed out in red (gid ``"failing"``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize

    fig, ax = plt.subplots(figsize=(7.0, 6.0), dpi=120)
    lo, hi, extend = colour_limits(values, signed=False)
    finite = np.isfinite(values)
    size = max(12.0, min(120.0, 6e4 / max(len(values), 1)))
    if (~finite).any():
        ax.scatter(
            points[~finite, 0], points[~finite, 1], s=size, c="0.6", marker="s", label="no value"
        )
    dots = ax.scatter(
        points[finite, 0],
        points[finite, 1],
        s=size,
        c=values[finite],
        cmap="viridis",
        norm=Normalize(lo, hi),
        marker="s",
        edgecolors="none",
    )
    failing = ~np.asarray(passed, dtype=bool)
    label = f"failing (margin {margin:g})" if margin > 0 else "failing"
    crosses = ax.scatter(
        points[failing, 0],
        points[failing, 1],
        s=size * 0.6,
        c="red",
        marker="x",
        linewidths=1.0,
        label=label,
    )
    crosses.set_gid("failing")
    fig.colorbar(dots, ax=ax, extend=extend, label=f"smallest {_MAP_LABELS.get(measure, measure)}")
    ax.set_xlabel(_plot_text(names[0]))
    ax.set_ylabel(_plot_text(names[1]))
    ax.set_title(_plot_text(title), fontsize=10)
    if failing.any() or (~finite).any():
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    return fig


def plot_design_map(
    path: str | IO[bytes],
    *args: Any,
    format: str | None = None,
    **kwargs: Any,
) -> None:
    """Save the map of :func:`design_map` to ``path`` (PNG, SVG, PDF, …), a file name or
    a binary file (then ``format``, one of :data:`PLOT_FORMATS`)."""
    fig = design_map(*args, **kwargs)  # selects the Agg backend
    import matplotlib.pyplot as plt

    try:
        fig.savefig(path, format=format, bbox_inches="tight")
    finally:
        plt.close(fig)
