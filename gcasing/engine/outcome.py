"""A scan of a robot description as the outputs need it: :class:`Outcome` gathers the
blocks of rows (:class:`gcasing.io.rows.RowBlock`) of :func:`scan_into` — the tally
(summary, exit code, failing rows), every row when an output lists them all, the CSV and
Parquet sections being written, the values of a map — and :func:`write_rows` writes
``--out``; :func:`scan_robots` is the whole ``scan`` of robot files but its rendering.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcasing.engine.runs import Progress, no_progress, why
from gcasing.text import json_text, shown

if TYPE_CHECKING:
    from gcasing.io.poses import Grid
    from gcasing.io.rows import PlotData
    from gcasing.model.robot import Robot

_JSON_ROWS = 10**6  # rows of a grid scan's JSON output (the document is made in memory)


class Outcome:
    """One robot's results as the outputs need them, gathered a block at a time: the
    tally (summary, exit code, failing rows), every row when an output lists them all,
    the CSV sections being written, and the values of a map."""

    def __init__(
        self,
        robot: Robot,
        measure: str,
        margin: float,
        *,
        keep_rows: bool,
        keep_failing: int | None,
        plot_measure: str | None = None,
    ) -> None:
        from gcasing.io.tally import Tally

        self.robot = robot
        self.tally = Tally(measure, margin, keep=keep_failing)
        self.rows: list[Any] | None = [] if keep_rows else None
        self.csv: list[Any] = []  # CsvSection objects, set by scan_into
        self.parquet: Any = None  # the ParquetSection of --out FILE.parquet, set by scan_into
        self.plot_measure = plot_measure
        self.plot_parts: list[PlotData] = []  # of each block, when a map is drawn

    @classmethod
    def of(cls, robot: Robot, results: list[Any], measure: str, margin: float) -> Outcome:
        """The outcome of a list of results (``check``), every row kept."""
        from gcasing.io.rows import RowBlock

        outcome = cls(robot, measure, margin, keep_rows=True, keep_failing=None)
        outcome.add(RowBlock.from_rows(results, robot.task))
        return outcome

    def add(self, block: Any) -> None:
        self.tally.add(block)
        if self.rows is not None:
            self.rows.extend(block.rows())
        for section in self.csv:
            section.add(block)
        if self.parquet is not None:
            self.parquet.add(block)
        if self.plot_measure is not None:
            self.plot_parts.append(block.plot_data(self.plot_measure))

    def plot_data(self) -> PlotData:
        """The PlotData of every row so far, in grid order (a map must be asked for)."""
        from gcasing.io.poses import PoseInputError
        from gcasing.io.rows import PLOT_MEASURES, PlotData

        assert self.plot_measure is not None
        data = PlotData.concatenate(self.plot_parts, self.plot_measure)
        if self.plot_measure not in (*PLOT_MEASURES, *data.conditions):
            have = ", ".join([*PLOT_MEASURES, *data.conditions])
            raise PoseInputError(
                f"--plot-measure {self.plot_measure}: not a measure nor a condition of "
                f"{self.robot.name}'s rows (expected one of: {have})"
            )
        return data

    def discard(self) -> None:
        """Remove the temporary files of unwritten CSV and Parquet sections."""
        for section in self.csv:
            section.discard()
        if self.parquet is not None:
            self.parquet.discard()


def scan_into(
    outcome: Outcome,
    items: Any,
    tolerance: float,
    progress: Progress = no_progress,
    workers: int = 0,
    csv_dirs: Sequence[Path] = (),
    parquet_dir: Path | None = None,
) -> None:
    """Scan a grid (batched, a slab at a time) or a pose list or stream (assembled pose
    by pose, evaluated a chunk at a time) into ``outcome``, with a CSV section in each of
    ``csv_dirs`` and a Parquet section in ``parquet_dir``."""
    from gcasing.engine.scan import BatchEvaluator
    from gcasing.io.poses import Grid, PoseInputError
    from gcasing.io.sections import CsvSection, ParquetSection

    robot = outcome.robot
    total = items.size if isinstance(items, Grid) else None  # a stream: not known
    with progress(f"scanning {shown(robot.name)}", total) as advance:
        evaluator = BatchEvaluator(robot, tol=tolerance)
        if isinstance(items, Grid):
            # Neighbours along the last axis of more than one value: the crossings counted.
            outcome.tally.line = next((k for k in reversed(items.shape) if k > 1), 1)
        count = workers if workers > 0 else (os.cpu_count() or 1)
        blocks = evaluator.workspace_blocks(items, progress=advance, workers=count)
        for directory in csv_dirs:
            try:
                outcome.csv.append(CsvSection(robot.task, evaluator.condition_names, directory))
            except OSError as exc:
                raise PoseInputError(
                    f"cannot make a temporary file for the CSV rows in {directory} ({why(exc)})"
                ) from None
        if parquet_dir is not None:
            try:
                outcome.parquet = ParquetSection(
                    robot.task, evaluator.condition_names, parquet_dir
                )
            except OSError as exc:
                raise PoseInputError(
                    f"cannot make a temporary file for the Parquet rows in {parquet_dir} "
                    f"({why(exc)})"
                ) from None
        try:
            for block in blocks:
                outcome.add(block)
        finally:
            if hasattr(blocks, "close"):
                blocks.close()  # a generator stopped early closes its process pool


def write_rows(out: Path, outcomes: list[Outcome], tolerance: float) -> None:
    """Every row to ``out`` (CSV, JSON or Parquet), through a temporary file: nothing
    partially written (:mod:`gcasing.io.outputs`)."""
    import io

    from gcasing.errors import OutputError
    from gcasing.io import outputs, report

    if out.suffix.lower() == ".parquet":
        (o,) = outcomes  # one robot file (check_parquet)
        try:
            finished = o.parquet.finish()
        except OSError as exc:
            raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
        outputs.commit("--out", finished, out)
        return
    if out.suffix.lower() == ".csv" and len(outcomes) == 1:
        # One robot file: its section's finished file (in --out's folder) is renamed into
        # place, as Parquet's is, not copied.
        try:
            finished = outcomes[0].csv[0].finish()
        except OSError as exc:
            raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
        outputs.commit("--out", finished, out)
        return

    def fill(binary: Any) -> None:
        f = io.TextIOWrapper(binary, encoding="utf-8", newline="")
        try:
            if out.suffix.lower() == ".json":
                documents = [
                    report.document(
                        o.robot,
                        o.rows or [],
                        tolerance=tolerance,
                        extra={"summary": o.tally.summary()},
                    )
                    for o in outcomes
                ]
                f.write(json_text(documents[0] if len(documents) == 1 else documents, indent=2))
                f.write("\n")
            else:
                for o in outcomes:
                    o.csv[0].write_to(f)
        finally:
            f.detach()  # flushed; outputs.write closes the file

    outputs.write("--out", out, fill)


def check_scan_outputs(
    robots: Sequence[Path], poses: Path | None, out: Path | None, plot: Path | None
) -> str | None:
    """Refuse, before any work, a scan's ``--out`` and ``--plot`` it cannot write
    (:func:`gcasing.engine.runs.check_out`; Parquet: one robot file and pyarrow). Returns
    ``--out``'s suffix, lower case (None without one)."""
    from gcasing.engine.runs import check_out, check_parquet, check_plot_file

    inputs = [*robots, poses]
    suffix = check_out(out, inputs=inputs) if out is not None else None
    if out is not None and suffix == ".parquet":
        check_parquet(out, robots)
    if plot is not None:
        check_plot_file(plot, inputs)
    return suffix


def scan_robots(
    outcomes: list[Outcome],
    robots: Sequence[Path],
    *,
    ranges: list[str] | None,
    poses: Path | None,
    out: Path | None,
    suffix: str | None,
    stdout: str,
    overrides: Mapping[str, float],
    mode: Sequence[str] | None,
    all_modes: bool,
    tolerance: float,
    measure: str,
    margin: float,
    plot_measure: str | None,
    workers: int,
    listed: int,
    progress: Progress = no_progress,
) -> tuple[list[Grid | None], int | None]:
    """The scan of robot files over ``ranges`` (a grid) or the pose file ``poses``, one
    :class:`Outcome` appended to ``outcomes`` per robot (and per combination of working
    modes with ``all_modes``); ``stdout`` is the format of standard output (``json`` and
    ``csv`` keep what it prints), ``listed`` the failing rows a table lists, and a map is
    gathered when ``plot_measure`` is given. Returns the grid of each outcome and the
    index of the CSV section that holds standard output's rows (``stdout`` ``csv``)."""
    import tempfile

    from gcasing.engine.requests import load_robot, mode_variants, with_modes_given
    from gcasing.engine.runs import check_plot_grid, check_plot_measure
    from gcasing.io import outputs
    from gcasing.io.poses import PoseInputError, grid_from_ranges, read_poses

    csv_dirs = [out.parent] if out is not None and suffix == ".csv" else []
    if stdout == "csv":
        csv_dirs.append(Path(tempfile.gettempdir()))
    grids: list[Grid | None] = []
    variants = []
    for path in robots:
        loaded = with_modes_given(load_robot(path, overrides), mode)
        outputs.check_claims()  # any file the robot's reading opened is an input too
        variants += mode_variants(loaded) if all_modes else [loaded]
    for robot in variants:
        grid = grid_from_ranges(ranges, robot) if ranges else None
        if plot_measure is not None:
            check_plot_grid(grid, ranges or [])
            check_plot_measure(robot, plot_measure)
        keep_rows = stdout == "json" or suffix == ".json"
        if keep_rows and grid is not None and grid.size > _JSON_ROWS:
            raise PoseInputError(
                f"a grid of {grid.size} poses is too large for JSON output "
                f"(at most {_JSON_ROWS} rows): use --out FILE.csv"
            )
        outcome = Outcome(
            robot,
            measure,
            margin,
            keep_rows=keep_rows,
            keep_failing=None if stdout == "github" else listed,
            plot_measure=plot_measure,
        )
        outcomes.append(outcome)
        items = grid if grid is not None else read_poses(poses, robot)  # type: ignore[arg-type]
        parquet_dir = out.parent if out is not None and suffix == ".parquet" else None
        scan_into(outcome, items, tolerance, progress, workers, csv_dirs, parquet_dir)
        grids.append(grid)
    return grids, len(csv_dirs) - 1 if stdout == "csv" else None


def write_maps(plot: Path, outcomes: list[Outcome], grids: list[Grid | None]) -> None:
    """``--plot``: each outcome's map (:func:`gcasing.io.plots.plot_map`), to ``plot``
    for one robot, else to ``plot`` with the robot file's stem appended."""
    from gcasing.engine.runs import write_plot
    from gcasing.io import plots, report

    for outcome, grid in zip(outcomes, grids, strict=True):
        target = (
            plot
            if len(outcomes) == 1
            else plot.with_stem(
                f"{plot.stem}-{Path(outcome.robot.path or outcome.robot.name).stem}"
            )
        )
        assert grid is not None
        data = outcome.plot_data()
        units = report.task_units(outcome.robot)
        write_plot(target, plots.plot_map, outcome.robot.name, grid, data, units)


def exit_code(outcomes: list[Outcome]) -> int:
    """0 when every outcome passes, else 1."""
    return 0 if all(o.tally.passed for o in outcomes) else 1
