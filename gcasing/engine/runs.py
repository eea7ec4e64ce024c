"""What the runs of the commands share: the checks of their output files before any
work (``--out``, ``--plot``: a suffix the command writes, a file that can be made and is
not an input), the drawing of a map to its file, and the progress hook.

The library reports progress through a hook the caller gives, ``progress(title,
total)``: a context manager whose value is ``advance(n)`` (the command line's draws a
bar on stderr); :func:`no_progress` draws nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from gcasing.model.robot import Robot

Progress = Callable[[str, int | None], AbstractContextManager[Callable[[int], None]]]
"""``progress(title, total)``: a context manager giving ``advance(n)`` (``total`` None:
not known, a stream)."""


@contextmanager
def no_progress(title: str, total: int | None) -> Iterator[Callable[[int], None]]:
    """The progress hook that shows nothing."""
    yield lambda n: None


def why(exc: OSError) -> str:
    """An OSError's reason in words, lower case (``no space left on device``)."""
    return (exc.strerror or str(exc)).lower()


def check_parquet(out: Path, robots: Sequence[Path]) -> None:
    """``--out FILE.parquet``: pyarrow installed and one robot file (one table), checked
    before the scan."""
    from gcasing.io.poses import PoseInputError

    if len(robots) > 1:
        raise PoseInputError(
            f"--out {out}: a Parquet file holds the rows of one robot file "
            f"({len(robots)} given): scan them one at a time, or use --out FILE.csv"
        )
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise PoseInputError(
            f"--out {out}: Parquet output needs pyarrow: pip install 'gcasing[parquet]'"
        ) from None


def check_out(
    out: Path, *, parquet_refused_by: str | None = None, inputs: Sequence[Path | None] = ()
) -> str:
    """Refuse, before any work, an ``--out`` the command cannot write: its suffix (.csv,
    .json, and .parquet unless ``parquet_refused_by`` names who writes CSV/JSON only),
    then the file itself (:func:`check_output`, not one of ``inputs``). Returns the
    suffix, lower case."""
    from gcasing.io.poses import PoseInputError

    suffix = out.suffix.lower()
    if parquet_refused_by is not None and suffix == ".parquet":
        raise PoseInputError(
            f"--out {out}: Parquet output is for scans of robot files; "
            f"{parquet_refused_by} writes .csv or .json"
        )
    kinds = (".csv", ".json") if parquet_refused_by is not None else (".csv", ".json", ".parquet")
    if suffix not in kinds:
        names = ".csv or .json" if len(kinds) == 2 else ".csv, .json or .parquet"
        raise PoseInputError(f"--out {out}: the file name must end in {names}")
    check_output("--out", out, inputs)
    return suffix


def check_output(option: str, path: Path, inputs: Sequence[Path | None] = ()) -> None:
    """Refuse, before any work, an output file that cannot be written (a directory, a
    missing directory, one where no file can be made, each named as the user wrote
    it), that is one of ``inputs``, or that another run is writing; else hold it for
    this run (:func:`gcasing.io.outputs.claim`)."""
    from gcasing.io import outputs

    outputs.claim(option, path, [p for p in inputs if p is not None])


def check_plot_file(plot: Path, inputs: Sequence[Path | None] = ()) -> None:
    """A map's file: a format matplotlib writes, in a directory that can be written."""
    from gcasing.errors import OutputError
    from gcasing.io import plots

    kind = plot.suffix.lower().lstrip(".")
    if kind not in plots.PLOT_FORMATS:
        raise OutputError(
            f"--plot {plot}: {plot.suffix or 'no extension'} is not a format a map is drawn "
            f"in (expected one of: {', '.join(plots.PLOT_FORMATS)})"
        )
    check_output("--plot", plot, inputs)


def check_plot_grid(grid: Any, ranges: Sequence[str]) -> None:
    """A map needs a 2-D grid (of ``ranges``) of more than one pose (one axis of one
    value draws a strip), at most ``plots.MAX_MAP_SIDE`` values along each axis."""
    from gcasing.io import plots
    from gcasing.io.poses import PoseInputError

    if grid is None or len(grid.shape) != 2:
        raise PoseInputError("--plot needs a 2-D scan: exactly two --range options")
    if grid.shape == (1, 1):
        raise PoseInputError(
            "--plot: both --range options have one value; a map needs at least 2 along one axis"
        )
    names = [item.partition("=")[0].strip() for item in ranges]
    for name, count in zip(names, grid.shape, strict=True):
        if count > plots.MAX_MAP_SIDE:
            raise PoseInputError(
                f"--plot: the --range of {name} has {count} values; a map draws at most "
                f"{plots.MAX_MAP_SIDE} along each axis (scan without --plot, or use fewer)"
            )


def check_plot_measure(robot: Robot, measure: str) -> None:
    """Refuse an unknown ``--plot-measure`` before the scan (and before ``--out`` is
    written): a measure, or a condition of the robot's class (at its home pose)."""
    from gcasing.io.poses import PoseInputError
    from gcasing.io.rows import PLOT_MEASURES
    from gcasing.verdict.analysis import Analyzer

    if measure in PLOT_MEASURES:
        return
    names = list(Analyzer(robot).at_task(robot.home_task()).conditions())
    if measure not in names:
        raise PoseInputError(
            f"--plot-measure {measure}: not a measure nor a condition of {robot.name} "
            f"(expected one of: {', '.join([*PLOT_MEASURES, *names])})"
        )


def check_loop_plot_measure(session: Any, walker: Any, measure: str) -> None:
    """Refuse, before the scan, a ``--plot-measure`` a closed-loop file's map cannot
    show: ``sigma_ratio`` and ``log-sigma`` are the closure verdict's measure; ``det``,
    ``condition`` and a condition's name need the Grassmann-Cayley result of a derived
    robot (a platform)."""
    from gcasing.io.poses import PoseInputError

    own = ["sigma_ratio", "log-sigma"]
    if measure in own:
        return
    names: list[str] = []
    if walker is not None and walker.first is not None:
        names = ["det", "condition", *walker.first.pose.result.conditions()]
        if measure in names:
            return
    why = "" if names else " (det and conditions need a platform: --platform LINK)"
    raise PoseInputError(
        f"--plot-measure {measure}: not a measure of {session.model.name}'s map "
        f"(expected one of: {', '.join([*own, *names])}){why}"
    )


def write_plot(target: Path, draw: Any, *args: Any, **kwargs: Any) -> None:
    """``--plot``'s map drawn by ``draw`` (:func:`gcasing.io.plots.plot_map` or
    :func:`~gcasing.io.plots.plot_design_map`) to ``target``, whole or not at all
    (:func:`gcasing.io.outputs.write`)."""
    from gcasing.io import outputs

    kind = target.suffix.lower().lstrip(".")
    outputs.write(
        "--plot", target, lambda f: draw(f, *args, format=kind, **kwargs), suffix=".part"
    )
