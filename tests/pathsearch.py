"""Drive a robot onto a singularity: a 1-D root search of a scalar along a task-space path."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from gcasing.classify import Classification, classify
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.assembly import Kinematics
from gcasing.verdict.results import Verdict
from gcasing.wrenches import evaluate

Path = Callable[[float], dict[str, float]]
Measure = Callable[[Verdict, Classification], float]


@dataclass(frozen=True)
class Evaluated:
    s: float
    assembly: Assembly
    verdict: Verdict
    classification: Classification


def evaluate_at(
    kinematics: Kinematics,
    task: dict[str, float],
    start: Assembly | None,
    previous: Verdict | None,
) -> Evaluated | None:
    assembly = kinematics.assemble(task, start=start)
    if not assembly.ok:
        return None
    verdict = evaluate(kinematics.robot, assembly, previous=previous)
    return Evaluated(0.0, assembly, verdict, classify(kinematics.robot, verdict))


def find_root(
    kinematics: Kinematics,
    path: Path,
    measure: Measure,
    *,
    samples: int = 41,
    iterations: int = 60,
) -> Evaluated:
    """The first zero of ``measure`` along ``path(s)``, s in [0, 1] (continuation, bisection)."""
    previous: Evaluated | None = None
    for k in range(samples):
        s = k / (samples - 1)
        here = evaluate_at(
            kinematics,
            path(s),
            None if previous is None else previous.assembly,
            None if previous is None else previous.verdict,
        )
        if here is None:
            raise AssertionError(f"the path leaves the workspace at s = {s}")
        here = Evaluated(s, here.assembly, here.verdict, here.classification)
        if previous is not None:
            f0 = measure(previous.verdict, previous.classification)
            f1 = measure(here.verdict, here.classification)
            if not (f0 == f0 and f1 == f1):
                raise AssertionError(f"the measure is undefined near s = {s}")
            if f0 == 0.0:
                return previous
            if f0 * f1 < 0:
                return _bisect(kinematics, path, measure, previous, here, iterations)
        previous = here
    raise AssertionError("no sign change of the measure along the path")


def _bisect(
    kinematics: Kinematics,
    path: Path,
    measure: Measure,
    left: Evaluated,
    right: Evaluated,
    iterations: int,
) -> Evaluated:
    f_left = measure(left.verdict, left.classification)
    for _ in range(iterations):
        s = 0.5 * (left.s + right.s)
        middle = evaluate_at(kinematics, path(s), left.assembly, left.verdict)
        assert middle is not None
        middle = Evaluated(s, middle.assembly, middle.verdict, middle.classification)
        f_middle = measure(middle.verdict, middle.classification)
        if f_middle != f_middle:
            raise AssertionError(f"the measure is undefined at s = {s}")
        if f_middle == 0.0:
            return middle
        if f_left * f_middle < 0:
            right = middle
        else:
            left, f_left = middle, f_middle
    return left if abs(f_left) <= abs(measure(right.verdict, right.classification)) else right
