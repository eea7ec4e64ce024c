"""A closed-loop model's actuated joints: checked, and chosen for a sub-mechanism.

:func:`_check_actuated` checks that every actuated joint a reader or an option names is
a movable joint of the model, named once (one line naming the file and the element:
``name_mot``, ``<transmission>``, ``<actuator>``, ``--actuated``); :func:`sub_model` is
the mechanism of some joints and loops of a :class:`~gcasing.model.loops.LoopModel`
alone, actuated by some of them, every other joint held.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from gcasing.errors import BrokenReferenceError, InvalidValueError
from gcasing.model.loop_parts import Actuator, Loop
from gcasing.model.loops import LoopModel, _suggest

__all__ = ["sub_model"]


def _check_actuated(result: LoopModel, where: str, element: str) -> None:
    seen: set[str] = set()
    for name in result.actuated:
        if name not in result.columns:
            file_name = Path(result.path).name
            problem = (
                f"joint {name!r} of {file_name} is not a movable joint"
                if name in [str(n) for n in result.model.names]
                else f"no joint {name!r} in {file_name}{_suggest(name, result.joints)}"
            )
            raise BrokenReferenceError(
                problem,
                file=where,
                element=element,
            )
        if name in seen:
            raise InvalidValueError(f"joint {name!r} is given twice", file=where, element=element)
        seen.add(name)


def sub_model(
    lm: LoopModel, joints: Sequence[str], loops: Sequence[Loop], actuated: Sequence[str]
) -> LoopModel:
    """The mechanism of ``joints`` and ``loops`` alone, actuated by ``actuated`` (each one
    of ``joints``): the same tree, every other joint held (:attr:`LoopModel.held`: no
    column of the closure Jacobian, so mounting and the verdicts keep its value). The
    couplings stay (a coupling with a held joint holds the other); of the file's
    :attr:`LoopModel.actuators`, those on ``joints`` alone stay."""
    held = tuple(j for j in lm.joints if j not in joints)
    actuators: tuple[Actuator, ...] = ()
    if lm.actuators:
        # The file's actuators within ``joints`` (a joint actuator: on a joint of
        # ``actuated``), and a joint actuator for each other joint of ``actuated``.
        kept = [
            a
            for a in lm.actuators
            if all(j in joints for j, _ in a.joints)
            and (a.transmission != "joint" or a.joints[0][0] in actuated)
        ]
        driven = {a.joints[0][0] for a in kept if a.transmission == "joint"}
        kept += [Actuator(j, ((j, 1.0),)) for j in actuated if j not in driven]
        actuators = tuple(kept)
    result = LoopModel(
        lm.path,
        lm.model,
        tuple(loops),
        tuple(actuated),
        lm.source,
        lm.sidecar,
        lm.springs,
        (*lm.held, *held),
        lm.warnings,
        lm.couplings,
        actuators,
        lm.keyframes,
        lm.notes,
        lm.precision,
    )
    _check_actuated(result, lm.path, "--actuated")
    return result
