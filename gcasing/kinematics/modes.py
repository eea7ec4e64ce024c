"""Working modes asked for by name: a robot with some legs' modes set, and every mode.

A leg with a closed-form inverse kinematics (:mod:`gcasing.kinematics.legs`) has a few
solutions at a pose, each named (``elbow+``, ``slider-``, ...): its working modes
(Chablat and Wenger, "Working modes and aspects in fully parallel manipulators",
ICRA 1998). A robot is solved with every leg in one mode: the description's
``mode`` of the leg, else the reference configuration's. This module sets them
for one run (``--mode LEG=MODE``) and lists every combination (``--all-modes``);
see docs/robot-format.md, "Working and assembly modes".
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence

from gcasing.errors import GcasingError
from gcasing.model.robot import Robot
from gcasing.text import shown

__all__ = ["MAX_MODE_COMBINATIONS", "every_mode", "parse_modes", "with_modes"]

MAX_MODE_COMBINATIONS = 256
"""``--all-modes`` evaluates at most this many combinations of the legs' modes."""


def parse_modes(options: Sequence[str] | None) -> dict[str, str]:
    """``--mode LEG=MODE[,LEG=MODE...]`` options as a mapping; malformed is bad input."""
    out: dict[str, str] = {}
    for option in options or []:
        for item in option.split(","):
            leg, equals, mode = (part.strip() for part in item.partition("="))
            if not equals or not leg or not mode:
                raise GcasingError(
                    f"--mode {shown(item.strip())!r}: expected LEG=MODE, e.g. leg1=elbow-"
                )
            if leg in out:
                raise GcasingError(f"--mode: leg {shown(leg)!r} given twice")
            out[leg] = mode
    return out


def with_modes(robot: Robot, modes: Mapping[str, str]) -> Robot:
    """``robot`` with the named legs declaring the working modes ``modes`` (leg →
    mode). An unknown leg is an error here; an unknown mode is one when the robot's
    kinematics is built (:class:`gcasing.kinematics.assembly.Kinematics`), naming the leg's
    modes."""
    names = [leg.name for leg in robot.legs]
    for leg in modes:
        if leg not in names:
            raise GcasingError(
                f"--mode {shown(leg)}: no leg {shown(leg)!r} in {shown(robot.name)} "
                f"(legs: {', '.join(shown(n) for n in names)})"
            )
    if not modes:
        return robot
    return dataclasses.replace(
        robot,
        legs=tuple(
            dataclasses.replace(leg, mode=modes[leg.name], line=None) if leg.name in modes else leg
            for leg in robot.legs
        ),
    )


def every_mode(robot: Robot) -> list[dict[str, str]]:
    """Every combination of the working modes of the legs that have named ones (leg →
    mode), the robot's own first; at most :data:`MAX_MODE_COMBINATIONS`."""
    from gcasing.kinematics.assembly import Kinematics

    kinematics = Kinematics(robot)
    forms = kinematics.leg_modes
    if forms is None:
        raise GcasingError(
            f"--all-modes: no leg of {shown(robot.name)} has a closed-form inverse "
            "kinematics, whose solutions name working modes (docs/conventions.md, "
            '"Closed-form legs")'
        )
    legs = [s.leg.name for s in forms.solvers]
    choices = [s.modes for s in forms.solvers]
    count = math.prod(len(c) for c in choices)
    if count > MAX_MODE_COMBINATIONS:
        raise GcasingError(
            f"--all-modes: {shown(robot.name)} has {count} combinations of working modes "
            f"({' × '.join(str(len(c)) for c in choices)}), more than {MAX_MODE_COMBINATIONS}; "
            "choose some legs' modes with --mode instead"
        )
    own = tuple(forms.mode_names())
    combos = [own, *(c for c in itertools.product(*choices) if c != own)]
    return [dict(zip(legs, combo, strict=True)) for combo in combos]
