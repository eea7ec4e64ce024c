"""The scan of closed-loop files (``scan``, ``gate`` and ``check --format github`` of a
URDF + sidecar, an MJCF file or a mechanism file naming one).

Over a grid of actuator values or a list of them, each pose is mounted nearest a
neighbour solved before it (:func:`gcasing.verdict.loopsession.grid_poses`), streamed:
the rows go to temporary files as they come (standard output's in the temporary
folder, ``--out``'s beside it), which are copied or renamed once every pose is done —
nothing partially written, and memory does not grow with the grid. With a platform
(:mod:`gcasing.model.topology`), the derived robot's Grassmann-Cayley result at each
closed pose too (in each row, ``gca``, and in the table's summary). With ``plot``, the
singularity map of a 2-D grid (:func:`gcasing.io.plots.plot_map`, the drawing of
robot files) over the actuators, from :func:`gcasing.verdict.loop_report.map_row` of each
pose, drawn once the rows are written. The table is the caller's: each file's
:class:`LoopFileScan` is handed to ``render`` once its poses are done.
"""

from __future__ import annotations

import os
import tempfile
import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from gcasing.engine.loopfile import (
    LoopArgs,
    LoopOptions,
    gca_record,
    loop_args,
    mechanism_document,
)
from gcasing.engine.runs import Progress, no_progress, why
from gcasing.text import json_text, shown

_MAP_BLOCK = 4096  # poses of a closed-loop scan turned into map data at a time


@dataclass(frozen=True)
class LoopScanRequest:
    """What is scanned, and how: a grid (``ranges``), a list of poses (``pose_list``,
    or ``actuator_texts`` parsed per file) or a pose file (``poses_file``); the options
    of closed-loop files (``options``, as ``check``'s); the margin (None: the mechanism
    file's, else 0), measure and tolerances; ``extra`` keys of the JSON document; ``workspace``, a
    design's, whose coordinates are checked in the design file's words; ``where``, what
    a bad pose of the list is called; ``listed``, the failing poses a table lists."""

    ranges: list[str] | None = None
    pose_list: list[dict[str, float]] | None = None
    poses_file: Path | None = None
    actuator_texts: list[str] | None = None
    where: str = "pose"
    options: LoopOptions = field(default_factory=LoopOptions)
    margin: float | None = None
    measure: str = "sigma_ratio"
    tolerance: float = 1e-9
    extra: dict[str, Any] | None = None
    workspace: Any = None
    listed: int = 20


@dataclass
class LoopFileScan:
    """One closed-loop file's scan, filled as its poses come: the options, session,
    actuator space and grid; the derived robot's topology, its walker (None without a
    platform) and the note saying why not; the tally of the closure verdicts and the
    GCA results' kinds, smallest σ ratio and poses where the task does not determine
    the platform's motion."""

    args: LoopArgs
    session: Any
    space: Any
    grid: Any
    poses: Any
    topo: Any
    walker: Any
    note: str
    tally: Any
    passed: bool = True
    gca_kinds: dict[str, int] = field(default_factory=dict)
    gca_least: tuple[float, dict[str, float]] | None = None
    undetermined: int = 0
    map_rows: list[Any] = field(default_factory=list)  # of the block being gathered
    map_parts: list[Any] = field(default_factory=list)

    @property
    def margin(self) -> float:
        return self.args.margin


def scan_loop_files(
    paths: list[Path],
    request: LoopScanRequest,
    *,
    stdout: IO[str],
    stdout_kind: str | None = None,
    out: Path | None = None,
    plot: Path | None = None,
    plot_measure: str | None = None,
    progress: Progress = no_progress,
    warn: Callable[[str], None] = lambda message: None,
    render: Callable[[LoopFileScan], None] | None = None,
) -> int:
    """Scan ``paths``: the rows of ``stdout_kind`` (``json``, ``csv``, ``github``; None:
    none) written to ``stdout`` once every pose is done, ``--out``'s to ``out``, the
    maps to ``plot``; each file's scan handed to ``render`` when done. Returns the exit
    code: 0 when every pose passes (the closure verdict, and the GCA result where
    there is one), else 1."""
    parquet = _check_outputs(paths, request, out, plot)
    sinks = _Sinks(stdout_kind, out, parquet)
    maps: list[tuple[str, Any, Any, dict[str, str]]] = []  # (name, grid, data, units)
    passed = True
    try:
        for k, path in enumerate(paths):
            scan = _open_file(path, request, plot, plot_measure, warn)
            sinks.begin(scan, request, k, len(paths))
            _walk(scan, sinks, plot is not None, plot_measure, progress)
            passed = passed and scan.passed and scan.tally.failing == 0
            sinks.end(scan, k, len(paths))
            if plot is not None:
                from gcasing.io.rows import PlotData

                scan.map_parts.append(_map_part(scan.map_rows, scan.space, plot_measure))
                data = PlotData.concatenate(scan.map_parts, plot_measure or "sigma_ratio")
                maps.append((scan.session.model.name, scan.grid, data, scan.space.units))
            if render is not None:
                render(scan)
        sinks.commit(out, stdout)
    finally:
        sinks.close()
    if maps:
        _write_maps(paths, maps, plot)
    return 0 if passed else 1


def _check_outputs(
    paths: list[Path], request: LoopScanRequest, out: Path | None, plot: Path | None
) -> bool:
    """Refuse, before any work, a measure a closed-loop file has not and an output that
    cannot be written; whether ``out`` is a Parquet file."""
    from gcasing.engine.runs import check_out, check_parquet, check_plot_file
    from gcasing.io.poses import PoseInputError
    from gcasing.verdict import loopsession

    if request.measure not in loopsession.LOOP_MEASURES:
        raise PoseInputError(
            f"--measure {request.measure}: a closed-loop file has sigma_ratio only (the "
            "smaller relative singular value of the closure verdict; det and condition need "
            "the Grassmann-Cayley class)"
        )
    inputs = [*paths, request.poses_file, request.options.loops]
    parquet = out is not None and check_out(out, inputs=inputs) == ".parquet"
    if parquet:
        assert out is not None
        check_parquet(out, paths[:1])  # pyarrow; several files go in one table
    if plot is not None:
        check_plot_file(plot, inputs)
    return parquet


def _open_file(
    path: Path,
    request: LoopScanRequest,
    plot: Path | None,
    plot_measure: str | None,
    warn: Callable[[str], None],
) -> LoopFileScan:
    """One file read and mounted, its poses to scan (a generator) and its walker."""
    from typing import cast

    from gcasing.engine.loopfile import loop_topology, open_session
    from gcasing.engine.runs import check_loop_plot_measure, check_plot_grid
    from gcasing.io import loop_report, outputs
    from gcasing.io.poses import grid_from_ranges
    from gcasing.model.robot import Robot
    from gcasing.verdict import loopsession
    from gcasing.verdict.loopgroups import gca_walker

    r, o = request, request.options
    args = loop_args(
        path, o.loops, o.configuration, o.base, o.platform, o.actuated, r.margin, o.keyframe
    )
    session = open_session(args, r.tolerance, o.closure_tolerance, warn)
    outputs.check_claims()  # a sidecar found beside the file is an input too
    space = session.actuator_space()
    if r.workspace is not None:  # a design's grid: its errors in the file's words
        r.workspace.check_coordinates(space)
    grid = grid_from_ranges(r.ranges, cast("Robot", space)) if r.ranges else None
    if plot is not None:
        check_plot_grid(grid, r.ranges or [])
    requests = _requests(path, request, space)
    poses: Any = (
        (p for _, p in loopsession.grid_poses(session, grid))
        if grid is not None
        else loopsession.list_poses(session, requests)
    )
    topo, note = loop_topology(session, args)
    walker, note = gca_walker(session, topo, tol=r.tolerance, task=args.task, note=note)
    if plot is not None:
        check_loop_plot_measure(session, walker, plot_measure or "sigma_ratio")
    tally = loop_report.LoopTally(args.margin, r.listed)
    return LoopFileScan(args, session, space, grid, poses, topo, walker, note, tally)


def _requests(path: Path, request: LoopScanRequest, space: Any) -> Any:
    """The poses of a list (``--actuators`` values parsed against the file's actuators)
    or a pose file (streamed; its columns must be actuators; a bad row is an invalid
    pose); an actuator a list names that the file has not is bad input."""
    from typing import cast

    from gcasing.io.poses import PoseInputError, _values
    from gcasing.model.robot import Robot

    pose_list = request.pose_list
    if request.actuator_texts is not None:
        texts = request.actuator_texts
        pose_list = [_values(t, space.task, "--actuators") for t in texts] or [{}]
    for i, asked in enumerate(pose_list or []):
        unknown = [name for name in asked if name not in space.task]
        if unknown:
            raise PoseInputError(
                f"{request.where}.{i}: {unknown[0]!r} is not an actuator of "
                f"{path.name} (actuators: {', '.join(space.task) or 'none'})"
            )
    if request.poses_file is not None:
        from gcasing.io.poses import read_poses

        return read_poses(request.poses_file, cast("Robot", space))
    return pose_list or []


def _walk(
    scan: LoopFileScan,
    sinks: _Sinks,
    mapped: bool,
    plot_measure: str | None,
    progress: Progress,
) -> None:
    """Every pose of ``scan``: tallied, its GCA result walked (a grid's oriented after
    the neighbour its mounting started from), written to the sinks and (``mapped``) to
    the map's rows."""
    from gcasing.io import loop_report
    from gcasing.verdict import loopsession

    # A grid's GCA verdicts are oriented after the grid neighbour its mounting started
    # from (the pose before in grid order is across the grid at a line's start: the
    # det's sign would flip there).
    oriented = loopsession.GridAnchors(scan.grid.shape) if scan.grid is not None else None
    total = scan.grid.size if scan.grid else None
    with progress(f"scanning {shown(scan.session.model.name)}", total) as advance:
        for n, pose in enumerate(scan.poses):
            ok = scan.tally.add(pose)
            record = loop_report.pose_row(pose)
            gca = _gca_step(scan, oriented, n, pose, record)
            sinks.pose(scan, n, pose, record, ok)
            if mapped:
                scan.map_rows.append(loop_report.map_row(pose, gca))
                if len(scan.map_rows) == _MAP_BLOCK:
                    scan.map_parts.append(_map_part(scan.map_rows, scan.space, plot_measure))
                    scan.map_rows = []
            advance(1)


def _gca_step(scan: LoopFileScan, oriented: Any, n: int, pose: Any, record: Any) -> Any:
    """The derived robot's GCA result at pose ``n`` (None where there is none), put in
    its ``record`` and counted in ``scan``."""
    from gcasing.verdict.loopgroups import gca_passes

    gca = None
    walker = scan.walker
    if walker is not None and pose.status == "closed":
        before = oriented.before(n) if oriented is not None else None
        walked = walker.step(pose.mounting.q, before)
        gca = walked.result
        scan.undetermined += not walked.task_determined
    if oriented is not None:
        ok_gca = gca is not None and gca.status == "assembled"
        oriented.after(
            n,
            gca if ok_gca else oriented.before(n),
            ok_gca,
            pose.verdict.sigma_parallel if ok_gca else 0.0,
        )
    if gca is not None:
        record["gca"] = gca_record(walked)
        scan.gca_kinds[gca.kind] = scan.gca_kinds.get(gca.kind, 0) + 1
        if gca.sigma_ratio is not None and (
            scan.gca_least is None or gca.sigma_ratio < scan.gca_least[0]
        ):
            scan.gca_least = (gca.sigma_ratio, record["actuators"])
        scan.passed = scan.passed and gca_passes(gca, scan.margin)
    return gca


def _map_part(rows: list[Any], space: Any, plot_measure: str | None) -> Any:
    """The map data (:class:`gcasing.io.rows.PlotData`) of
    :func:`gcasing.verdict.loop_report.map_row` rows."""
    from gcasing.io.rows import RowBlock

    return RowBlock.from_rows(rows, space.task).plot_data(plot_measure or "sigma_ratio")


def _write_maps(
    paths: list[Path], maps: list[tuple[str, Any, Any, dict[str, str]]], plot: Path | None
) -> None:
    """Each file's map to ``plot`` (one file) or ``plot`` with the file's stem appended."""
    from gcasing.engine.runs import write_plot
    from gcasing.io import plots

    for (name, grid, data, units), path in zip(maps, paths, strict=True):
        assert plot is not None
        target = plot if len(paths) == 1 else plot.with_stem(f"{plot.stem}-{path.stem}")
        write_plot(target, plots.plot_map, name, grid, data, units)


class _Sinks:
    """Where a closed-loop scan's rows go as they come: standard output's format into a
    temporary file, ``--out``'s (CSV, JSON) into a temporary file beside it or (Parquet)
    into one section a file; copied, renamed or written whole once every pose is done."""

    def __init__(self, stdout_kind: str | None, out: Path | None, parquet: bool) -> None:
        from gcasing.errors import OutputError
        from gcasing.io import outputs

        self.files: list[tuple[str, Any]] = []  # (kind, open file)
        self.sections: list[tuple[str, Any]] = []  # (file, ParquetRows) of --out FILE.parquet
        self.writers: dict[int, Any] = {}
        self.annotation = ""  # the file GitHub's annotations name
        self.parquet = parquet
        self.out = out
        self.stdout_file = None
        self.partial: Path | None = None
        if stdout_kind is not None:
            self.stdout_file = tempfile.TemporaryFile("w+", encoding="utf-8", newline="")  # noqa: SIM115 (closed below)
            self.files.append((stdout_kind, self.stdout_file))
        if out is not None and not parquet:  # Parquet rows go to their sections
            try:
                fd, self.partial = outputs.temporary(out.parent)
            except OSError as exc:
                raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
            handle = os.fdopen(fd, "w", encoding="utf-8")
            self.files.append((out.suffix.lower().lstrip("."), handle))

    def begin(self, scan: LoopFileScan, request: LoopScanRequest, k: int, count: int) -> None:
        """The head of file ``k`` of ``count``: the JSON document's keys, the CSV header."""
        import csv

        from gcasing.io import loop_report, report

        session = scan.session
        self.annotation = report.annotation_path(session.model.path)
        for kind, f in self.files:
            if kind == "json":
                head = loop_report.document_head(session)
                head.update(margin=scan.margin, measure=request.measure, **(request.extra or {}))
                head.update(mechanism_document(scan.args))
                if scan.walker is not None:
                    head["note"] = (
                        "closure-Jacobian verdict, and in each closed row's gca the "
                        f"Grassmann-Cayley result of the robot derived with base "
                        f"{scan.topo.base} and platform {scan.topo.platform}"
                    )
                elif scan.note:
                    head["note"] = scan.note
                text = json_text(report.json_safe(head), indent=2)
                f.write(("[\n" if k == 0 else ",\n") if count > 1 else "")
                f.write(text[: -len("\n}")] + ',\n  "poses": [')
            elif kind == "csv":
                self.writers[id(f)] = csv.writer(f, lineterminator="\n")
                self.writers[id(f)].writerow(loop_report.csv_header(session))
        if self.parquet:
            self.sections.append((shown(session.model.path), self._parquet_rows(session)))

    def _parquet_rows(self, session: Any) -> Any:
        """The Parquet rows of one closed-loop file's scan
        (:class:`gcasing.io.parquet.ParquetRows` with the CSV's columns, typed:
        :func:`gcasing.verdict.loop_report.column_types`), in a temporary file beside
        ``out``."""
        from gcasing.errors import OutputError
        from gcasing.io import loop_report
        from gcasing.io.parquet import ParquetRows

        out = self.out
        assert out is not None
        try:
            return ParquetRows(loop_report.column_types(session), out.parent)
        except OSError as exc:
            raise OutputError(
                f"--out {out}: cannot make a temporary file for the Parquet rows in "
                f"{out.parent} ({why(exc)})"
            ) from None

    def pose(self, scan: LoopFileScan, n: int, pose: Any, record: Any, ok: bool) -> None:
        """Pose ``n``'s row in every sink (a failing one only in GitHub's)."""
        from gcasing.io import loop_report, report

        session = scan.session
        for kind, f in self.files:
            if kind == "json":
                row = json_text(report.json_safe(record), indent=2)
                f.write(("\n" if n == 0 else ",\n") + textwrap.indent(row, "    "))
            elif kind == "csv":
                self.writers[id(f)].writerow(loop_report.csv_fields(session, pose))
            elif not ok:  # github
                f.write(
                    loop_report.github_line(session, pose, scan.margin, self.annotation) + "\n"
                )
        if self.parquet:
            self.sections[-1][1].add_row(loop_report.typed_fields(session, pose))

    def end(self, scan: LoopFileScan, k: int, count: int) -> None:
        """The tail of file ``k`` of ``count``: the JSON summary, GitHub's notice."""
        from gcasing.io import report

        summary = scan.tally.summary()
        name = scan.session.model.name
        for kind, f in self.files:
            if kind == "json":
                f.write("\n  ]" if scan.tally.poses else "]")
                f.write(',\n  "summary": ' + json_text(report.json_safe(summary)) + "\n}")
                f.write(("\n]\n" if k == count - 1 else "") if count > 1 else "\n")
            elif kind == "github":
                f.write(
                    f"::notice file={report._escape(self.annotation)},"
                    f"title={report._escape(name)}::"
                    f"{summary['poses']} poses, {summary['singular']} singular, "
                    f"{summary['unreachable']} unreachable, {scan.tally.failing} failing\n"
                )

    def commit(self, out: Path | None, stdout: IO[str]) -> None:
        """``--out`` renamed into place, standard output's rows copied to ``stdout``."""
        from gcasing.errors import OutputError
        from gcasing.io import outputs

        for _, f in self.files:
            f.flush()
        if out is not None:
            try:
                if self.parquet:
                    from gcasing.io.parquet import write_sections

                    self.partial = write_sections(self.sections, out.parent, "file")
                else:
                    self.files[-1][1].close()
            except OSError as exc:
                raise OutputError(f"--out {out}: cannot write it ({why(exc)})") from None
            assert self.partial is not None
            outputs.commit("--out", self.partial, out)
        if self.stdout_file is not None:
            stdout_file = self.stdout_file
            stdout_file.seek(0)
            for chunk in iter(lambda: stdout_file.read(1 << 20), ""):
                stdout.write(chunk)

    def close(self) -> None:
        """Close every file; remove what was not committed."""
        from gcasing.io import outputs

        for _, f in self.files:
            f.close()
        for _, rows in self.sections:
            rows.discard()
        if self.partial is not None:
            outputs.discard(self.partial)


def scan_loop_design(spec: Any, listed: int = 20, **outputs: Any) -> int:
    """``gate`` of a design (:class:`gcasing.model.design.Design`) whose robot is a
    closed-loop file: :func:`scan_loop_files` of its workspace, poses or pose file, with
    its ``base``, ``platform`` and ``actuated`` (the options of ``check``), to
    ``outputs`` (:func:`scan_loop_files`' keywords; ``listed`` failing poses kept for
    a table); a wrong link or joint is an error
    naming the design file and its key."""
    from gcasing.errors import DescriptionError

    where = str(spec.path)
    if spec.actuated is not None and spec.base is None and spec.platform is None:
        raise DescriptionError(
            "names a sub-mechanism's actuators: give its base (or platform) too",
            file=where,
            element="actuated",
        )
    request = LoopScanRequest(
        workspace=spec.workspace,
        ranges=spec.ranges or None,
        pose_list=spec.pose_list,
        poses_file=spec.poses_file,
        where=f"{where}: poses",
        margin=spec.margin,
        measure=spec.measure,
        tolerance=spec.tolerance,
        extra={"design": where},
        options=LoopOptions(
            base=spec.base,
            platform=spec.platform,
            actuated=",".join(spec.actuated) if spec.actuated is not None else None,
        ),
        listed=listed,
    )
    try:
        return scan_loop_files([spec.robot], request, **outputs)
    except DescriptionError as exc:
        # The options' errors (--base: no link ..., --actuated: no joint ...) in the
        # design's words: its file and key.
        for key in ("base", "platform", "actuated"):
            option = f"--{key}"
            if exc.element == option or exc.problem.startswith(f"{option}: "):
                problem = exc.problem.removeprefix(f"{option}: ")
                name = Path(exc.file or spec.robot).name
                if name not in problem:
                    what, hint, rest = problem.partition(" (did you mean")
                    problem = f"{what} in {name}{hint}{rest}"
                raise DescriptionError(
                    problem,
                    file=where,
                    element=key,
                ) from None
        raise
