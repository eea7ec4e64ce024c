"""A check's poses: the requests of the command line (``--pose``, ``--poses``,
``--actuators``) in the order given, each evaluated nearest the one before
(:class:`gcasing.verdict.analysis.Analyzer`), in the robot's working modes or in every
combination of them (``--all-modes``); and the robot description a command loads.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from gcasing.model.robot import Robot
    from gcasing.verdict.analysis import PoseResult


def load_robot(path: Path, overrides: Mapping[str, float] | None = None) -> Robot:
    """The robot description at ``path`` (:func:`gcasing.model.loader.load`, with the
    parameters ``overrides``); a closed-loop file is refused (the commands that read one
    say so before)."""
    from gcasing.io.inputs import LOOP_SUFFIXES
    from gcasing.model.loader import load

    if path.suffix.lower() in LOOP_SUFFIXES:
        from gcasing.errors import DescriptionError

        raise DescriptionError(
            "a closed-loop file (URDF + sidecar or MJCF): check, scan and explain read it, "
            "not this command",
            file=str(path),
        )
    return load(path, overrides=overrides)


def requests(
    robot: Robot, poses: list[str] | None, poses_file: Path | None, actuators: list[str] | None
) -> list[tuple[str, Any]]:
    """("task" | "actuators" | "error", value) items in the order given. A malformed
    ``--pose`` or ``--actuators`` is bad input (PoseInputError, exit code 2); a bad row
    of a pose file is an "error" item, reported on its row."""
    from gcasing.io.poses import PoseInputError, parse_actuators, parse_pose, read_poses

    items: list[tuple[str, Any]] = [
        ("task", parse_pose(t, robot, what="--pose")) for t in poses or []
    ]
    if poses_file is not None:
        for pose in read_poses(poses_file, robot):
            items.append(("error", pose) if isinstance(pose, PoseInputError) else ("task", pose))
    for text in actuators or []:
        items.append(("actuators", parse_actuators(text, robot, what="--actuators")))
    if not items:
        items.append(("task", robot.home_task()))
    return items


def with_modes_given(robot: Robot, mode: Sequence[str] | None) -> Robot:
    """``robot`` with ``--mode LEG=MODE`` applied (bad input: exit 2)."""
    from gcasing.kinematics.modes import parse_modes, with_modes

    return with_modes(robot, parse_modes(mode))


def mode_variants(robot: Robot) -> list[Robot]:
    """``robot`` in every combination of its legs' working modes (its own first), each
    named with its modes (``scan --all-modes``: one outcome, one summary each)."""
    from gcasing.kinematics.modes import every_mode, with_modes

    return [
        dataclasses.replace(
            with_modes(robot, modes), name=f"{robot.name} [{' '.join(modes.values())}]"
        )
        for modes in every_mode(robot)
    ]


def evaluate_requests(
    robot: Robot, items: list[tuple[str, Any]], tolerance: float, all_modes: bool = False
) -> list[PoseResult]:
    """The results of the requests in order; with ``all_modes``, each request's in every
    combination of the legs' working modes (the robot's own first)."""
    from gcasing.kinematics.modes import every_mode, with_modes
    from gcasing.verdict.analysis import Analyzer

    if not all_modes:
        return evaluate_in_mode(Analyzer(robot, tol=tolerance), items)
    first = Analyzer(robot, tol=tolerance)
    per_mode = [
        evaluate_in_mode(
            Analyzer(with_modes(robot, modes), tol=tolerance, structure=first.structure), items
        )
        for modes in every_mode(robot)
    ]
    return [results[i] for i in range(len(items)) for results in per_mode]


def evaluate_in_mode(analyzer: Any, items: list[tuple[str, Any]]) -> list[PoseResult]:
    from gcasing.verdict.analysis import PoseResult

    results: list[PoseResult] = []
    previous = None
    for kind, value in items:
        if kind == "error":
            results.append(
                PoseResult({}, "invalid", message=str(value), modes=analyzer.modes_of())
            )
            continue
        result = (
            analyzer.at_task(value, previous)
            if kind == "task"
            else analyzer.at_actuators(value, previous)
        )
        results.append(result)
        if result.status == "assembled":
            previous = result
    return results
