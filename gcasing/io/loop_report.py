"""Rendering of a closed-loop file's poses: JSON documents, text lines, CSV and Parquet
rows, map rows, GitHub annotations, and a scan's tally.

Nothing here computes a verdict: it formats the :class:`gcasing.verdict.loopsession.LoopPose`
objects of a :class:`gcasing.verdict.loopsession.LoopSession` (each with its
closure-Jacobian verdict, :class:`gcasing.verdict.loopsing.LoopVerdict`). Every text from
a file goes through the text sink (:func:`gcasing.text.shown`).
"""

from __future__ import annotations

import math
from typing import Any

from gcasing.model.loops import CLOSURE_TOL
from gcasing.model.precision import RANK_FACTOR
from gcasing.text import shown
from gcasing.verdict.loopsession import LoopPose, LoopSession

__all__ = [
    "CSV_COLUMNS",
    "CSV_KINDS",
    "GCA_NOTE",
    "LoopTally",
    "column_types",
    "csv_fields",
    "csv_header",
    "document_head",
    "github_line",
    "map_row",
    "pose_lines",
    "pose_row",
    "session_document",
    "session_header",
    "session_lines",
    "typed_fields",
]


GCA_NOTE = (
    "closure-Jacobian verdict only: the Grassmann-Cayley classes need a platform and its "
    "legs (found when every loop closes onto one body, or named with --base and --platform)"
)


def _round(value: float) -> float:
    return float(f"{value:.12g}")


def pose_row(pose: LoopPose) -> dict[str, Any]:
    """One pose as JSON data."""
    row: dict[str, Any] = {
        "actuators": {k: _round(v) for k, v in (pose.actuators or pose.request).items()},
        "status": pose.status,
    }
    if pose.status != "closed" or pose.verdict is None:
        row["message"] = pose.message
        return row
    v, m = pose.verdict, pose.mounting
    row.update(
        verdict="singular" if v.singular else "regular",
        kind=v.kind,
        actuation=v.actuation,
        mobility=v.mobility,
        actuated_rank=v.actuated_rank,
        idle=v.idle,
        idle_motions=v.idle_motions,
        sigma_parallel=v.sigma_parallel,
        sigma_serial=v.sigma_serial,
        measure=v.measure,
        uncontrolled=v.uncontrolled,
        blocked=v.blocked,
        held=v.held,
        residual={"position_m": m.residual[0], "rotation_rad": m.residual[1]},
        iterations=m.iterations,
        out_of_range={
            k: {"value": value, "range": [low, high]}
            for k, (value, low, high) in pose.out_of_range.items()
        },
    )
    return row


def session_document(session: LoopSession, poses: list[LoopPose]) -> dict[str, Any]:
    """The JSON document of a session's poses."""
    lm, start, g = session.model, session.start, session.generic
    return {
        "robot": lm.name,
        "file": lm.path,
        "source": lm.source,
        "sidecar": lm.sidecar,
        "loops": [
            {"name": loop.name, "type": loop.kind, "frames": [loop.frame_a, loop.frame_b]}
            for loop in lm.loops
        ],
        "actuated": list(lm.actuated),
        "actuators": [
            {"name": a.name, "joints": dict(a.joints), "transmission": a.transmission}
            for a in lm.actuator_forms
        ],
        "contact_actuators": list(lm.contact_actuators),
        "couplings": [
            {
                "name": c.name,
                "type": c.kind,
                "first": dict(c.first),
                "second": dict(c.second),
                "polycoef": list(c.polycoef),
            }
            for c in lm.couplings
        ],
        "file_notes": list(lm.notes),
        "warnings": list(lm.warnings),
        "tolerance": session.tol,
        "requested_tolerance": session.requested_tol,
        "mounting": {
            "initial_gap": {
                "position_m": start.initial_gap[0],
                "rotation_rad": start.initial_gap[1],
            },
            "residual": {"position_m": start.residual[0], "rotation_rad": start.residual[1]},
            "iterations": start.iterations,
            "distance": start.distance,
            "pull_back_steps": start.pulls,
            "stationarity": start.stationarity,
            "closure_tolerance": CLOSURE_TOL,
            "from": session.origin,
            "tolerance": {"position_m": start.tolerance[0], "rotation_rad": start.tolerance[1]},
            "tolerance_source": start.tolerance_source,
            "relative_residual": start.relative_residual,
            "length_scale_m": lm.length_scale,
        },
        "generic": {
            "mobility": g.mobility,
            "actuated_rank": g.actuated_rank,
            "samples": g.samples,
        },
        "note": GCA_NOTE,
        "poses": [pose_row(p) for p in poses],
    }


_ACTUATION = {"full": "fully actuated", "under": "under-actuated", "over": "over-actuated"}


def _motion(values: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:+.3g}" for k, v in values.items()) or "-"


def session_header(session: LoopSession) -> list[str]:
    """The first lines of a session's table: the file, its mounting, its generic ranks."""
    lm, start, g = session.model, session.start, session.generic
    return [
        f"{lm.name} ({lm.path}; {lm.source_label}): {len(lm.loops)} loops"
        + (
            f" ({', '.join(f'{x.kind} {x.frame_a}~{x.frame_b}' for x in lm.loops)})"
            if lm.loops
            else ""
        )
        + ", "
        + (
            f"{len(lm.couplings)} couplings ({', '.join(c.name for c in lm.couplings)}), "
            if lm.couplings
            else ""
        )
        + f"{len(lm.actuator_names)} actuators "
        f"({', '.join(lm.actuator_names) or 'none declared'})"
        + (
            f"; {len(lm.contact_actuators)} more act through contacts, on no joint, and are "
            f"not in the verdict ({', '.join(lm.contact_actuators)})"
            if lm.contact_actuators
            else ""
        ),
        f"mounted nearest {session.origin}: gap {start.initial_gap[0]:.3g} m, "
        f"{start.initial_gap[1]:.3g} rad -> residual {start.residual[0]:.2g} m, "
        f"{start.residual[1]:.2g} rad in {start.iterations} steps (tolerance "
        f"{session.closure.describe(start.tolerance)}); moved "
        f"{start.distance:.4g} (|q - q0| from it, rad and scaled lengths) in {start.pulls} "
        "pull-back steps",
        f"generic mobility {g.mobility}, actuated rank {g.actuated_rank}, serial {g.serial} "
        f"({g.samples} closed configurations); tolerance {session.tol:g}{_raised(session)}",
        *(f"file note: {note}" for note in lm.notes),
    ]


def _raised(session: LoopSession) -> str:
    """Why the rank tolerance is above ``--tolerance`` (empty when it is not)."""
    if session.tol <= session.requested_tol:
        return ""
    return (
        f" ({RANK_FACTOR:g} x the relative closure residual "
        f"{session.start.relative_residual:.2g}: singular values of that order are zero "
        "to the file's precision)"
    )


def pose_lines(pose: LoopPose, *, detailed: bool) -> list[str]:
    """One pose as text lines (``detailed``: its idle motions too)."""
    where = ", ".join(f"{k}={v:.6g}" for k, v in (pose.actuators or pose.request).items())
    if pose.status != "closed" or pose.verdict is None:
        return [f"[{where}] {pose.status}: {pose.message}"]
    v = pose.verdict
    verdict = "SINGULAR " + v.kind if v.singular else "regular"
    lines = [
        f"[{where}] {verdict}; {_ACTUATION[v.actuation]}, mobility {v.mobility}, "
        f"actuated rank {v.actuated_rank}, idle {v.idle}; sigma parallel "
        f"{v.sigma_parallel:.3g}, serial {v.sigma_serial:.3g}; residual "
        f"{pose.mounting.residual[0]:.2g} m"
    ]
    if v.uncontrolled:
        lines.append(f"  uncontrolled with the actuators locked: {_motion(v.uncontrolled)}")
    if v.blocked:
        lines.append(f"  actuator rates no motion produces: {_motion(v.blocked)}")
    if v.held:
        lines.append(f"  moves with every cut frame still: {_motion(v.held)}")
    if pose.out_of_range:
        outside = ", ".join(
            f"{k}={x:.6g} (range {lo:.6g}..{hi:.6g})"
            for k, (x, lo, hi) in pose.out_of_range.items()
        )
        lines.append(f"  outside the joint ranges: {outside}")
    if detailed:
        for k, motion in enumerate(v.idle_motions, start=1):
            lines.append(f"  idle motion {k} (not a singularity): {_motion(motion)}")
    return lines


def session_lines(session: LoopSession, poses: list[LoopPose], *, detailed: bool) -> list[str]:
    """A session as text lines (the table of ``check``; ``detailed``: idle motions too)."""
    lines = session_header(session)
    for pose in poses:
        lines.extend(pose_lines(pose, detailed=detailed))
    lines.append(f"note: {GCA_NOTE}")
    return lines


CSV_COLUMNS = (
    "status",
    "kind",
    "actuation",
    "mobility",
    "actuated_rank",
    "idle",
    "sigma_parallel",
    "sigma_serial",
    "measure",
    "residual_m",
    "residual_rad",
    "distance",
    "uncontrolled",
    "blocked",
    "held",
    "message",
    "out_of_range",
)


def map_row(pose: LoopPose, gca: Any = None) -> Any:
    """One pose as a singularity map reads a row (:class:`gcasing.io.rows.ScanRow`, whose
    :meth:`~gcasing.io.rows.RowBlock.plot_data` makes the map's data): the closure
    verdict's kind and measure (``sigma_ratio``: :attr:`LoopVerdict.measure`), status
    ``assembled`` for a closed pose; with ``gca`` (the Grassmann-Cayley result of the
    derived robot at this pose, a :class:`gcasing.verdict.analysis.PoseResult`) its det, class
    and conditions, whose zero levels the map draws."""
    from gcasing.io.rows import ScanRow

    v = pose.verdict
    if pose.status != "closed" or v is None:
        return ScanRow(pose.actuators or pose.request, pose.status, pose.status, None, None, None)
    gca_ok = gca is not None and gca.status == "assembled"
    return ScanRow(
        pose.actuators,
        "assembled",
        v.kind,
        gca.klass if gca_ok else None,
        gca.det if gca_ok else None,
        v.measure,
        gca.conditions() if gca_ok else {},
    )


def csv_header(session: LoopSession) -> list[str]:
    """The CSV header of a session's rows: its actuators, then :data:`CSV_COLUMNS`."""
    return [*map(shown, session.model.coordinates()), *CSV_COLUMNS]


def _motion_field(values: dict[str, float]) -> str:
    return shown(" ".join(f"{k}:{v!r}" for k, v in values.items()))


def csv_fields(session: LoopSession, pose: LoopPose) -> list[str]:
    """One pose as CSV fields (numbers rendered as every CSV's,
    :func:`gcasing.io.csvtext.number_texts`; motions ``name:rate ...``; text through
    :func:`gcasing.text.shown`, as every text output)."""
    from gcasing.io.csvtext import number_texts

    where = pose.actuators or pose.request
    coordinates = session.model.coordinates()
    v, m = pose.verdict, pose.mounting
    closed = pose.status == "closed" and v is not None
    numbers: list[float | None] = [float(where[a]) if a in where else None for a in coordinates]
    if closed:
        assert v is not None
        numbers += [v.sigma_parallel, v.sigma_serial, v.measure]
        numbers += [m.residual[0], m.residual[1], m.distance]
    text = number_texts(numbers)
    head = text[: len(coordinates)]
    if not closed or v is None:
        return [*head, pose.status, pose.status, *[""] * 13, shown(pose.message), ""]
    return [
        *head,
        pose.status,
        v.kind,
        v.actuation,
        str(v.mobility),
        str(v.actuated_rank),
        str(v.idle),
        *text[len(coordinates) :],
        _motion_field(v.uncontrolled),
        _motion_field(v.blocked),
        _motion_field(v.held),
        "",
        shown(" ".join(f"{k}:{x!r}" for k, (x, _, _) in pose.out_of_range.items())),
    ]


CSV_KINDS = {
    "status": "text",
    "kind": "text",
    "actuation": "text",
    "mobility": "int",
    "actuated_rank": "int",
    "idle": "int",
    "sigma_parallel": "float",
    "sigma_serial": "float",
    "measure": "float",
    "residual_m": "float",
    "residual_rad": "float",
    "distance": "float",
    "uncontrolled": "text",
    "blocked": "text",
    "held": "text",
    "message": "text",
    "out_of_range": "text",
}
"""The kind of each of :data:`CSV_COLUMNS` (:data:`gcasing.io.parquet.KINDS`); the
actuator columns are floats."""


def column_types(session: LoopSession) -> list[tuple[str, str]]:
    """The columns of :func:`csv_header`, each with its kind: the actuators ``float``,
    the others as :data:`CSV_KINDS` says (the schema of a scan's Parquet rows)."""
    width = len(session.model.coordinates())
    header = csv_header(session)
    return [(name, "float" if k < width else CSV_KINDS[name]) for k, name in enumerate(header)]


def typed_fields(session: LoopSession, pose: LoopPose) -> list[Any]:
    """:func:`csv_fields` parsed by :func:`column_types` (an empty field ``None``): the
    Parquet row of a pose is its CSV row, typed."""
    kinds = [kind for _, kind in column_types(session)]
    parse = {"float": float, "int": int, "text": str}
    return [
        None if text == "" else parse[kind](text)
        for text, kind in zip(csv_fields(session, pose), kinds, strict=True)
    ]


def document_head(session: LoopSession) -> dict[str, Any]:
    """The JSON document of a session without its poses (a scan streams them)."""
    head = session_document(session, [])
    head.pop("poses")
    return head


class LoopTally:
    """A scan's summary, kept pose by pose: counts by kind, failing poses (the first
    ``keep``), and the pose of smallest measure."""

    def __init__(self, margin: float, keep: int) -> None:
        self.margin = margin
        self.keep = keep
        self.poses = 0
        self.kinds: dict[str, int] = {}
        self.failing = 0
        self.failing_poses: list[LoopPose] = []
        self.worst: LoopPose | None = None

    def add(self, pose: LoopPose) -> bool:
        """Count ``pose``; True when it passes (closed, regular, measure ≥ margin)."""
        self.poses += 1
        v = pose.verdict
        key = v.kind if v is not None else pose.status
        self.kinds[key] = self.kinds.get(key, 0) + 1
        if v is not None and (self.worst is None or v.measure < self.worst_measure):
            self.worst = pose
        ok = pose.passes(self.margin)
        if not ok:
            self.failing += 1
            if len(self.failing_poses) < self.keep:
                self.failing_poses.append(pose)
        return ok

    @property
    def worst_measure(self) -> float:
        v = self.worst.verdict if self.worst is not None else None
        return v.measure if v is not None else math.nan

    def summary(self) -> dict[str, Any]:
        worst = self.worst
        return {
            "poses": self.poses,
            "kinds": dict(self.kinds),
            "singular": sum(
                n for k, n in self.kinds.items() if k not in ("none", "unreachable", "invalid")
            ),
            "unreachable": self.kinds.get("unreachable", 0),
            "invalid": self.kinds.get("invalid", 0),
            "failing": self.failing,
            "margin": self.margin,
            "measure": "sigma_ratio",
            "smallest_measure": None if worst is None else self.worst_measure,
            "smallest_at": None
            if worst is None
            else {k: _round(x) for k, x in worst.actuators.items()},
        }

    def line(self, name: str) -> str:
        """The summary in one line (the table of a scan)."""
        text = f"{name}: {self.poses} poses: " + ", ".join(
            f"{k} {n}" for k, n in self.kinds.items()
        )
        if self.worst is not None:
            where = ", ".join(f"{k}={v:.6g}" for k, v in self.worst.actuators.items())
            text += f"; smallest sigma {self.worst_measure:.3g} at {where}"
        return text + f"; failing {self.failing}"


def github_line(session: LoopSession, pose: LoopPose, margin: float, file: str) -> str:
    """A GitHub Actions ``::error`` command for a failing pose (the escapes of
    :func:`gcasing.io.report.github_lines`)."""
    from gcasing.io.report import _escape

    where = ", ".join(f"{k}={v:.6g}" for k, v in (pose.actuators or pose.request).items())
    v = pose.verdict
    if v is None:
        kind, why = pose.status, pose.message
    elif v.singular:
        kind, why = v.kind, pose_lines(pose, detailed=False)[0]
    else:
        kind, why = "none", f"sigma_ratio = {v.measure:.4g} is below the margin {margin:g}"
    title = f"{session.model.name}: {kind} at {where}"
    return f"::error file={_escape(file)},title={_escape(title)}::{_escape(why)}"
