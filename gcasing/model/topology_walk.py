"""The Grassmann–Cayley analysis of a closed-loop file along closed configurations.

:class:`GcaWalk` derives the robot of a topology at each closed configuration of a walk
(:func:`gcasing.model.topology_robot.derive`, keeping the first pose's length scale and
task) and judges it there (:class:`GcaPose`: the derived robot and its result, or why
there is none); :func:`gca_walk` starts one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import LoopModel
from gcasing.model.topology import Topology, TopologyError
from gcasing.model.topology_robot import Derived, derive
from gcasing.model.topology_task import task_determined

__all__ = ["GcaWalk", "gca_walk"]


@dataclass(frozen=True)
class GcaPose:
    """The derived robot at one closed configuration and its GCA result there."""

    derived: Derived
    result: Any  # gcasing.verdict.analysis.PoseResult at the robot's home (= this configuration)
    task_determined: bool = True  # the task still determines the platform's motion here


class GcaWalk:
    """The GCA result at closed configurations given one after the other (a walk): the
    robot derived at each (the first one's length scale and task kept, so that det and
    σ ratio compare along the walk), analysed at its home, each verdict oriented after
    the previous one and judged with the first robot's structure (its wrench structure
    and class, read at a regular pose). No assembly is solved: the reference of each
    robot is the configuration itself."""

    def __init__(
        self,
        lm: LoopModel,
        topo: Topology,
        *,
        tol: float,
        reference: FloatArray | None = None,
        task: Sequence[str] | None = None,
    ) -> None:
        """``reference``: the mechanism's own configuration (the mounted one), where the
        length scale, the task and the structure are read and the walk starts, so that
        a pose's numbers do not depend on which pose a command met first. ``task``: the
        user's task coordinates (checked at the first step), else the automatic choice."""
        self.lm = lm
        self.topo = topo
        self.tol = tol
        self.task = None if task is None else tuple(task)
        self.first: _First | None = None
        self._previous: Any = None
        self._last: tuple[FloatArray, GcaPose] | None = None  # the last step's q and pose
        if reference is not None:
            self.step(reference)

    def step(self, q: FloatArray, previous: Any = None) -> GcaPose:
        """The GCA result at ``q``, oriented after ``previous`` (a result of this walk at
        a neighbouring configuration, e.g. a grid neighbour) or by default the last
        assembled one. A step at the last step's configuration (the mounted one, which
        the walk starts from, met again as a command's first pose) is that step's pose:
        derived again and oriented after it, it would be the same."""
        from gcasing.verdict.analysis import Analyzer

        if self._last is not None and previous is None and np.array_equal(self._last[0], q):
            return self._last[1]
        first = self.first
        if first is None:
            derived = derive(self.lm, self.topo, q, task=self.task, rank_tol=self.tol)
        else:
            try:
                derived = derive(
                    self.lm,
                    self.topo,
                    q,
                    length_scale=first.derived.robot.length_scale,
                    task=first.derived.task,
                    rank_tol=self.tol,
                )
            except TopologyError as exc:
                # The robot of the first pose was derived; this pose's is not (its legs
                # meet differently here): no GCA result here, the closure verdict stands.
                from gcasing.verdict.analysis import PoseResult

                why = f"no derived robot at this configuration: {exc.problem}"
                return GcaPose(first.derived, PoseResult({}, "invalid", message=why))
        # The mechanism's structure is read once (Analyzer.structure), on the first robot.
        analyzer = Analyzer(
            derived.robot, tol=self.tol, structure=first.structure if first is not None else None
        )
        assembly = analyzer.kinematics.assemble(derived.robot.home_task())
        result = analyzer.result_of(
            derived.robot.home_task(),
            assembly,
            self._previous if previous is None else previous,
        )
        try:
            determined = first is None or task_determined(
                self.lm, self.topo, q, derived.robot.length_scale, derived.task.task, self.tol
            )
        except TopologyError:  # the platform does not move here: no task determines it
            determined = False
        pose = GcaPose(derived, result, determined)
        if first is None:
            self.first = _First(pose, analyzer.structure)
        if result.status == "assembled":
            self._previous = result
        self._last = (np.array(q, dtype=float), pose)
        return pose


def gca_walk(
    lm: LoopModel,
    topo: Topology,
    configurations: Sequence[FloatArray],
    *,
    tol: float,
    reference: FloatArray | None = None,
    task: Sequence[str] | None = None,
) -> list[GcaPose]:
    """:class:`GcaWalk` along ``configurations`` (from ``reference`` when given)."""
    walk = GcaWalk(lm, topo, tol=tol, reference=reference, task=task)
    return [walk.step(q) for q in configurations]


@dataclass(frozen=True)
class _First:
    pose: GcaPose
    structure: Any

    @property
    def derived(self) -> Derived:
        return self.pose.derived
