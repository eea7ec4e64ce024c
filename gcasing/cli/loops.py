"""The rendering of closed-loop files' results: ``check``'s text and JSON document
of a :class:`gcasing.verdict.loopgroups.LoopCheck` (the closure verdict, the derived
robot's topology and Grassmann-Cayley result, each loop group analysed alone), and a
scan's table (:class:`gcasing.engine.loopscan.LoopFileScan`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcasing.cli.options import SCAN_ROWS, Format
from gcasing.cli.running import echo, warn
from gcasing.engine.loopfile import LoopArgs, LoopOptions, gca_record, mechanism_document
from gcasing.text import json_text

if TYPE_CHECKING:
    from gcasing.engine.loopscan import LoopFileScan


def _group_lines(result: Any, detailed: bool) -> list[str]:
    """The text of one loop group analysed alone
    (:class:`gcasing.verdict.loopgroups.GroupResult`)."""
    from gcasing.io.loop_report import pose_lines

    g, lm, gen = result.group, result.session.model, result.session.generic
    out = [
        f"sub-mechanism {result.index} of {result.count} (loops "
        f"{', '.join(x.name for x in g.loops)}; base {g.base}; actuators "
        f"{', '.join(lm.actuated) or 'none'}): generic mobility {gen.mobility}, actuated "
        f"rank {gen.actuated_rank}, serial {gen.serial}"
    ]
    if result.first is not None:
        out += ["  " + x for x in _topology_lines(result.topo, result.first)]
    for k, pose in enumerate(result.poses):
        text = pose_lines(pose, detailed=detailed)
        if result.gca:
            text.insert(1, _gca_line(result.gca[k].result, result.gca[k].task_determined))
        out += ["  " + x for x in text]
    if result.note:
        out.append(f"  note: {result.note}")
    return out


def _group_document(result: Any) -> dict[str, Any]:
    """One loop group analysed alone as a JSON document's ``sub_mechanisms`` item."""
    from gcasing.io.loop_report import pose_row

    gen, g = result.session.generic, result.group
    rows = [pose_row(p) for p in result.poses]
    out: dict[str, Any] = {
        "loops": [x.name for x in g.loops],
        "base": g.base,
        "joints": list(g.joints),
        "actuated": list(result.session.model.actuated),
        "generic": {
            "mobility": gen.mobility,
            "actuated_rank": gen.actuated_rank,
            "serial": gen.serial,
            "samples": gen.samples,
        },
        "poses": rows,
        "note": result.note or "closure-Jacobian verdict and Grassmann-Cayley result",
    }
    _attach_gca(out, result)
    return out


def _attach_gca(document: dict[str, Any], result: Any) -> None:
    """The derived robot's part of a closed-loop document: its ``topology`` and each
    pose row's ``gca`` record (a :class:`gcasing.verdict.loopgroups.LoopCheck` or
    ``GroupResult``; nothing without a derived robot)."""
    if result.first is None:
        return
    document["topology"] = _topology_document(result.topo, result.first)
    for row, walked in zip(document["poses"], result.gca, strict=True):
        row["gca"] = gca_record(walked)


def _topology_lines(topo: Any, first: Any) -> list[str]:
    d = first.derived
    how = "found: every loop closes onto it" if topo.automatic else "named"
    if topo.point is not None:
        how += f"; reference point {topo.point}"
    lines = [
        f"Grassmann-Cayley analysis: base {topo.base}, platform {topo.platform} ({how}"
        + (f"; {', '.join(topo.alternatives)} would do too" if topo.alternatives else "")
        + f"); {len(d.robot.legs)} legs:"
    ]
    lines += [f"  leg {text}" for text in d.legs]
    lines += [f"  left out: {text}" for text in d.left_out]
    lines += [f"  loop {text} not counted" for text in topo.ignored]
    choice = d.task
    others = [c for c in choice.moving if c not in choice.task]
    aligned = (
        "the other coordinates stay still"
        if choice.aligned
        else f"also moving: {', '.join(others)} (the motion is not along base axes alone)"
    )
    lines.append(
        f"  task [{', '.join(choice.task)}] ({choice.degrees} degree(s) of freedom with "
        f"the actuators free; {aligned})"
    )
    return lines


def _gca_line(result: Any, determined: bool = True) -> str:
    if result.status != "assembled":
        return f"  GCA: {result.status}: {result.message}"
    if not determined:
        task = ", ".join(result.task)
        determined_text = f"; task [{task}] does not determine the platform's motion here"
    else:
        determined_text = ""
    verdict = "SINGULAR " + result.kind if result.kind != "none" else "regular"
    conditions = ", ".join(f"{k} {v[1]:.3g}" for k, v in result.conditions().items())
    det = "-" if result.det is None else f"{result.det:.6g}"
    return (
        f"  GCA: {verdict}; class {result.klass}; det {det}; sigma ratio "
        f"{result.sigma_ratio:.3g}"
        + (f"; conditions {conditions}" if conditions else "")
        + determined_text
    )


def loop_check(
    paths: list[Path],
    actuators: list[str] | None,
    options: LoopOptions,
    fmt: Format,
    margin: float | None,
    tolerance: float,
    detailed: bool = True,
) -> int:
    """``check`` of closed-loop files (:func:`gcasing.engine.loopfile.check_loop_file`),
    rendered; ``--format github`` is a scan of the poses
    (:func:`gcasing.engine.loopscan.scan_loop_files`)."""
    from gcasing.engine.loopfile import check_loop_file
    from gcasing.engine.loopscan import LoopScanRequest, scan_loop_files

    if fmt is Format.github:
        request = LoopScanRequest(
            actuator_texts=actuators or [],
            options=options,
            margin=margin,
            tolerance=tolerance,
            listed=SCAN_ROWS,
        )
        return scan_loop_files(paths, request, stdout=sys.stdout, stdout_kind="github", warn=warn)
    documents, passed = [], True
    for path in paths:
        args, result = check_loop_file(
            path, actuators, options, tolerance=tolerance, margin=margin, warn=warn
        )
        passed = passed and result.passes(args.margin)
        if fmt is Format.json:
            documents.append(_check_document(args, result))
            continue
        for line in _check_lines(args, result, detailed):
            echo(line)
    if fmt is Format.json:
        from gcasing.io import report

        payload = documents[0] if len(documents) == 1 else documents
        sys.stdout.write(json_text(report.json_safe(payload), indent=2) + "\n")
    return 0 if passed else 1


def _check_lines(args: LoopArgs, result: Any, detailed: bool) -> list[str]:
    """``check``'s text of one closed-loop file (a ``LoopCheck``)."""
    from gcasing.io.loop_report import GCA_NOTE, session_lines

    lines = session_lines(result.session, list(result.poses), detailed=detailed)
    lines = [x for x in lines if x != f"note: {GCA_NOTE}"]
    if result.first is not None:
        out = _topology_lines(result.topo, result.first)
        pose_lines = [i for i, x in enumerate(lines) if x.startswith("[")]
        for k, i in reversed(list(enumerate(pose_lines))):
            gca = result.gca[k]
            lines.insert(i + 1, _gca_line(gca.result, gca.task_determined))
        lines = lines[:3] + out + lines[3:]
    else:
        lines.append(f"note: {result.note}")
    for group in result.groups:
        lines += _group_lines(group, detailed)
    lines[1:1] = _mechanism_lines(args)
    return lines


def scan_table(scan: LoopFileScan) -> None:
    """A closed-loop file's scan as a table (text): the tally's line, the mechanism
    file, the derived robot's topology and GCA summary (or the note saying why there is
    none), and the failing poses (the first ``SCAN_ROWS``)."""
    from gcasing.io import loop_report

    tally, walker = scan.tally, scan.walker
    echo(tally.line(scan.session.model.name))
    for text in _mechanism_lines(scan.args):
        echo(text)
    if walker is not None and walker.first is not None:
        for text in _topology_lines(scan.topo, walker.first):
            echo(text)
        least = ""
        if scan.gca_least is not None:
            at = ", ".join(f"{k}={v:.6g}" for k, v in scan.gca_least[1].items())
            least = f"; smallest sigma ratio {scan.gca_least[0]:.3g} at {at}"
        kinds = ", ".join(f"{k} {n}" for k, n in scan.gca_kinds.items())
        if scan.undetermined:
            least += (
                f"; at {scan.undetermined} poses the task does not determine the platform's motion"
            )
        echo(f"  GCA: {kinds}{least}")
    elif scan.note:
        echo(f"note: {scan.note}")
    if tally.failing > SCAN_ROWS:
        echo(
            f"{tally.failing} poses fail; the first {SCAN_ROWS} are listed "
            "(--out FILE writes every row)"
        )
    for pose in tally.failing_poses:
        for line in loop_report.pose_lines(pose, detailed=False):
            echo(line)
        if pose.verdict is not None and not pose.verdict.singular:
            echo(f"  below the margin {scan.margin:g}: sigma_ratio {pose.verdict.measure:.4g}")


def _check_document(args: LoopArgs, result: Any) -> dict[str, Any]:
    """``check --format json`` of one closed-loop file
    (:class:`gcasing.verdict.loopgroups.LoopCheck`)."""
    from gcasing.io.loop_report import session_document

    document = session_document(result.session, list(result.poses))
    document["note"] = result.note or "closure-Jacobian verdict and Grassmann-Cayley result"
    document.update(mechanism_document(args))
    _attach_gca(document, result)
    if result.groups:
        document["sub_mechanisms"] = [_group_document(g) for g in result.groups]
    return document


def _mechanism_lines(args: LoopArgs) -> list[str]:
    if args.mechanism is None:
        return []
    notes = f": {args.notes}" if args.notes else ""
    return [f"mechanism file {args.mechanism}{notes}"]


def _topology_document(topo: Any, first: Any) -> dict[str, Any]:
    d = first.derived
    return {
        "base": topo.base,
        "platform": topo.platform,
        "automatic": topo.automatic,
        "alternatives": list(topo.alternatives),
        "legs": list(d.legs),
        "left_out": list(d.left_out),
        "ignored_loops": list(topo.ignored),
        "task": list(d.task.task),
        "moving": list(d.task.moving),
        "degrees_of_freedom": d.task.degrees,
        "length_scale_m": d.robot.length_scale,
    }
