"""Maps: the singularity map of a 2-D scan and the design map of a sweep (matplotlib).

Nothing here computes: a scan's :class:`gcasing.io.rows.PlotData` (the measure, ``det``
and the class conditions of Eqs. (15), (18), (27) per pose, and each pose's kind) is
drawn as a colour field with the zero level of ``det`` and of each condition, and the
singular poses by kind (:func:`singularity_map`); a sweep's designs as markers coloured
by their smallest measure (:func:`design_map`). Every name from a file reaches a title
or a label through the text sink (:func:`_plot_text`). matplotlib is imported where a map
is drawn, never at import.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping
from typing import IO, TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.io.report import _fmt
from gcasing.text import shown

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from gcasing.io.poses import Grid
    from gcasing.io.rows import PlotData

__all__ = [
    "MAX_MAP_SIDE",
    "PLOT_FORMATS",
    "colour_limits",
    "design_map",
    "plot_design_map",
    "plot_map",
    "singularity_map",
]


PLOT_FORMATS = ("png", "svg", "pdf", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")
"""The file formats of a singularity map (by the file name's extension), as matplotlib
writes them."""

MAX_MAP_SIDE = 2048
"""The most poses a singularity map draws along each axis (a map of 2048 × 2048 cells
is beyond what a figure shows; its values, a few numbers a pose, are kept for the
drawing, so this bounds the memory of a map to a few hundred MB)."""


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
    (a robot's task coordinates: :func:`gcasing.io.report.task_units`; a closed-loop
    file's actuated joints: ``rad`` or ``m``). One drawing for both kinds of file: the
    axes are named by the grid, whatever they are.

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

    crossed, lines = _zero_levels(ax, x, y, shape, field, data)
    handles += lines
    singular, points = _singular_markers(ax, grid, names, kinds)
    handles += points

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


def _zero_levels(
    ax: Axes,
    x: FloatArray,
    y: FloatArray,
    shape: tuple[int, ...],
    field: Callable[[FloatArray], Any],
    data: PlotData,
) -> tuple[list[str], list[Any]]:
    """The zero level of the det and of every condition the rows carry, drawn where the
    field changes sign (a contour in a style of its own, gid ``"zero:NAME"``): the names
    that cross zero in the window, and the legend's handles of the curves drawn."""
    from matplotlib.lines import Line2D

    crossed: list[str] = []
    handles: list[Any] = []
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
    return crossed, handles


def _singular_markers(
    ax: Axes, grid: Grid, names: list[str], kinds: npt.NDArray[Any]
) -> tuple[list[tuple[str, int]], list[Any]]:
    """The singular poses of each kind, each kind with its own marker (gid
    ``"singular:KIND"``): each kind with its count, and the legend's handles."""
    handles: list[Any] = []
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
    return singular, handles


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
