"""A closed-loop file's configurations: mounted, followed by continuation, and judged.

A :class:`LoopSession` mounts a loop model at its file's configuration and reads its
generic ranks (:func:`gcasing.verdict.loopsing.generic_ranks`); each pose asked by
actuator values is reached from a closed neighbour along the straight line of actuator
values (:func:`_follow`, steps of at most :data:`MAX_ACTUATOR_STEP`, halved near a
singularity: :func:`_approach`), so it stays in one assembly mode, and is given the
closure-Jacobian verdict (:func:`gcasing.verdict.loopsing.loop_verdict`). A scan walks
its grid in grid order, each pose started from a grid neighbour (:class:`GridAnchors`,
:func:`grid_poses`); a pose list from the previous closed pose (:func:`list_poses`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import LoopModel
from gcasing.model.mounting import MountingError, mount
from gcasing.model.precision import ClosureTolerance, closure_tolerance, rank_tolerance
from gcasing.verdict.loop_jacobian import DEFAULT_LOOP_TOL
from gcasing.verdict.loopsing import GenericRanks, LoopVerdict, generic_ranks, loop_verdict

__all__ = [
    "LOOP_MEASURES",
    "MAX_ACTUATOR_STEP",
    "ActuatorSpace",
    "GridAnchors",
    "LoopPose",
    "LoopSession",
    "grid_poses",
    "list_poses",
]


@dataclass(frozen=True)
class LoopPose:
    """One analysed configuration: the actuator values asked (empty: the mounted
    configuration), ``status`` ``"closed"``, ``"unreachable"`` (no closure found) or
    ``"invalid"`` (a malformed row of a pose file; then ``message`` says why), the
    mounting, the verdict and the actuator values at ``q``."""

    request: dict[str, float]
    status: str
    mounting: Any = None
    verdict: LoopVerdict | None = None
    actuators: dict[str, float] = field(default_factory=dict)
    message: str = ""
    out_of_range: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    def passes(self, margin: float = 0.0) -> bool:
        return (
            self.status == "closed"
            and self.verdict is not None
            and not self.verdict.singular
            and self.verdict.measure >= margin
        )


@dataclass(frozen=True)
class ActuatorSpace:
    """Actuated joints as the task coordinates of a scan grid
    (:func:`gcasing.io.poses.grid_from_ranges` reads ``name``, ``task``, ``home_task()``)."""

    name: str
    task: list[str]
    home: dict[str, float]
    units: dict[str, str] = field(default_factory=dict)  # ``rad`` or ``m`` by actuator

    def home_task(self) -> dict[str, float]:
        return dict(self.home)


_HALVINGS = 4  # levels of halfway actuator values tried before a pose is unreachable


MAX_ACTUATOR_STEP = 0.1
"""Continuation moves the actuators at most this far per closure (radians, or lengths
over the model's length scale), so that it follows one assembly mode."""


def _follow(
    lm: LoopModel,
    q0: FloatArray,
    values: dict[str, float],
    closure: ClosureTolerance | None = None,
    anchor: FloatArray | None = None,
) -> Any:
    """The closed configuration with ``values`` held, reached from ``q0`` along the
    straight line of actuator values in steps of at most :data:`MAX_ACTUATOR_STEP`,
    each closed from the previous and pulled back nearest ``anchor`` (default: the
    previous; :func:`_approach`); its ``distance`` is from ``q0`` (with ``values``
    set)."""
    import dataclasses

    from gcasing.model.mounting import distance

    here = lm.joint_values(q0, list(values))
    scale = {k: 1.0 / lm.length_scale if lm.unit(k) == "m" else 1.0 for k in values}
    span = max((abs(v - here[k]) * scale[k] for k, v in values.items()), default=0.0)
    steps = max(1, math.ceil(span / MAX_ACTUATOR_STEP - 1e-12))
    q = q0
    mounting = None
    for i in range(1, steps + 1):
        t = i / steps
        target = (
            values if i == steps else {k: here[k] + t * (v - here[k]) for k, v in values.items()}
        )
        try:
            mounting = _approach(lm, q, target, _HALVINGS, closure, anchor)
        except MountingError as exc:
            asked = ", ".join(f"{k}={v:.6g}" for k, v in values.items())
            reached = lm.joint_values(q, list(values))
            last = ", ".join(f"{k}={v:.6g}" for k, v in reached.items())
            detail = str(exc).split(" held: ", 1)[-1]
            raise MountingError(
                f"{lm.path}: no closed configuration found with {asked} held (closed up "
                f"to {last}, then {detail})"
            ) from None
        q = mounting.q
    assert mounting is not None
    if steps == 1:
        return mounting
    joints = {k: v for k, v in values.items() if k not in lm.held_tendons()}
    return dataclasses.replace(mounting, distance=distance(lm, lm.configuration(joints, q0), q))


def _approach(
    lm: LoopModel,
    q0: FloatArray,
    values: dict[str, float],
    depth: int,
    closure: ClosureTolerance | None = None,
    anchor: FloatArray | None = None,
) -> Any:
    """:func:`mount` with ``values`` held, from ``q0`` and nearest ``anchor`` (default
    ``q0``); when Gauss–Newton does not close from ``q0`` (a step too long near a
    singularity), the actuators are first moved halfway from their values at ``q0`` and
    the rest approached from there, at most ``depth`` levels deep (the error of the
    direct attempt is raised)."""
    try:
        return mount(lm, q0, values, closure=closure, anchor=anchor)
    except MountingError as exc:
        if depth == 0:
            raise
        direct = exc
    here = lm.joint_values(q0, list(values))
    middle = {k: (here[k] + v) / 2 for k, v in values.items()}
    try:
        halfway = _approach(lm, q0, middle, depth - 1, closure, anchor)
        return _approach(lm, halfway.q, values, depth - 1, closure, anchor)
    except MountingError:
        raise direct from None


@dataclass
class LoopSession:
    """A loop model mounted at its file's configuration, with its generic ranks: the
    start of every pose's continuation. ``closure`` is the closure tolerance every pose
    is mounted to; ``tol`` the verdict's relative rank tolerance, ``requested_tol`` (the
    ``--tolerance``) raised to the mounted residual's
    (:func:`gcasing.model.precision.rank_tolerance`)."""

    model: LoopModel
    start: Any  # Mounting at the file's configuration
    generic: GenericRanks
    tol: float
    origin: str = "the file's configuration"  # what ``start`` was mounted nearest
    closure: ClosureTolerance = field(default_factory=ClosureTolerance)
    requested_tol: float = DEFAULT_LOOP_TOL

    @classmethod
    def open(
        cls,
        lm: LoopModel,
        q0: FloatArray | None = None,
        *,
        tol: float = DEFAULT_LOOP_TOL,
        origin: str = "the file's configuration",
        closure: ClosureTolerance | None = None,
    ) -> LoopSession:
        """Mount ``lm`` nearest ``q0`` (default the file's configuration; ``origin`` says
        what ``q0`` is, e.g. ``keyframe 'home'``) to ``closure`` (default: the file's
        printed precision, :func:`gcasing.model.precision.closure_tolerance`); a failure is a
        :class:`~gcasing.model.mounting.MountingError` (bad input)."""
        closure = closure_tolerance(lm) if closure is None else closure
        start = mount(lm, lm.file_configuration() if q0 is None else q0, closure=closure)
        rank = rank_tolerance(tol, start.relative_residual)
        generic = generic_ranks(lm, start.q, rank, closure=closure)
        return cls(lm, start, generic, rank, origin, closure, tol)

    def at(self, values: dict[str, float], previous: FloatArray | None = None) -> LoopPose:
        """The configuration with the actuators at ``values``, closed by continuation
        from ``previous`` (default the file's closed configuration; when it does not
        close from there, approached through the actuator values halfway,
        :func:`_approach`), with the motions the actuators leave free (idle spins,
        uncontrolled motions) nearest the file's closed configuration: so a pose's
        configuration, and every measure of it, does not depend on the path that
        reached it (``check`` at one pose and a scan through it agree)."""
        lm = self.model
        q0 = self.start.q if previous is None else previous
        if values:
            try:
                mounting = _follow(lm, q0, values, self.closure, self.start.q)
            except MountingError as exc:
                return LoopPose(dict(values), "unreachable", message=str(exc))
        else:
            mounting = self.start
        return self.judged(values, mounting)

    def judged(self, request: dict[str, float], mounting: Any) -> LoopPose:
        """The closed pose of ``mounting`` (asked as ``request``) with this session's
        verdict (:func:`loop_verdict` against its generic ranks), its coordinates'
        values and the joints outside their ranges: :meth:`at`'s, and a loop group's at
        the whole file's configurations (:func:`gcasing.verdict.loopgroups.analyse_groups`)."""
        lm = self.model
        verdict = loop_verdict(lm, mounting.q, self.generic, tol=self.tol)
        return LoopPose(
            dict(request),
            "closed",
            mounting,
            verdict,
            lm.joint_values(mounting.q, lm.coordinates()),
            out_of_range=lm.out_of_range(mounting.q),
        )

    def actuator_space(self) -> ActuatorSpace:
        """The actuators as a scan's coordinates (their mounted values as home): the
        actuated joints and the fixed-tendon actuators (:meth:`LoopModel.coordinates`)."""
        lm = self.model
        names = lm.coordinates()
        return ActuatorSpace(
            lm.name,
            list(names),
            lm.joint_values(self.start.q, names),
            {name: lm.unit(name) for name in names},
        )

    def walk(self, requests: list[dict[str, float]]) -> list[LoopPose]:
        """Each request mounted nearest the previous closed configuration."""
        out: list[LoopPose] = []
        previous: FloatArray | None = None
        for values in requests:
            pose = self.at(values, previous)
            out.append(pose)
            if pose.status == "closed":
                previous = pose.mounting.q
        return out


LOOP_MEASURES = ("sigma_ratio",)
"""The margin measures of a closed-loop file: ``sigma_ratio`` is
:attr:`LoopVerdict.measure`, the smaller of the parallel and serial relative singular
values (the ``det`` and ``condition`` measures of robot files need the
Grassmann–Cayley class, which these files do not name)."""


class GridAnchors:
    """Where a walk of a grid in grid order (row-major) starts each pose: of the grid
    neighbours done before it that have a value of their own (a closed pose, not one
    that passed its start on) — the previous pose along the last axis and the pose one
    step back in the previous line (lines of at most ``MAX_LINE`` poses) — the better
    conditioned one (larger ``quality``: a pose near a parallel singularity, where the
    assembly modes meet, is a poor start); else, at the start of a line, the pose one
    step back along the axis that advanced. So after an unreachable stretch a pose
    starts beside a closed one, not from a pose across the grid (a 5-bar's map used to
    flip det's sign on whole columns that began in its unreachable corner). Memory is
    one value per axis and one line. The mounting of a scan (:func:`grid_poses`) and
    the orientation of its Grassmann-Cayley verdicts follow the same rule."""

    MAX_LINE = 4096

    def __init__(self, shape: tuple[int, ...]) -> None:
        self.shape = shape
        self._anchors: list[Any] = [None] * len(shape)
        self._previous: tuple[Any, float] | None = None  # (value, quality), own values only
        keep = len(shape) > 1 and shape[-1] <= self.MAX_LINE
        self._line: list[tuple[Any, float] | None] | None = [None] * shape[-1] if keep else None
        self._passed: Any = None  # the last value passed on

    def before(self, index: int) -> Any:
        """The value of the neighbour pose ``index`` starts from (None for the first)."""
        cell = np.unravel_index(index, self.shape)
        candidates = []
        if cell[-1] > 0 and self._previous is not None:
            candidates.append(self._previous)
        above = self._line[cell[-1]] if self._line is not None and cell[-2] > 0 else None
        if above is not None:
            candidates.append(above)
        if candidates:
            return max(candidates, key=lambda c: c[1])[0]
        if cell[-1] > 0:
            return self._passed
        stepped = [k for k in range(len(self.shape)) if cell[k] > 0]
        return self._anchors[stepped[-1]] if stepped else None

    def after(self, index: int, value: Any, own: bool = True, quality: float = 1.0) -> None:
        """Record the value pose ``index`` leaves for its neighbours: its own (a closed
        pose's, conditioned ``quality``), or with ``own`` false the start it passes on."""
        cell = np.unravel_index(index, self.shape)
        for k in range(len(self.shape)):
            if all(c == 0 for c in cell[k + 1 :]):
                self._anchors[k] = value
        mine = (value, quality) if own else None
        self._previous = mine
        self._passed = value
        if self._line is not None:
            self._line[cell[-1]] = mine


def grid_poses(session: LoopSession, grid: Any) -> Iterator[tuple[int, LoopPose]]:
    """Every pose of ``grid`` (a :class:`gcasing.io.poses.Grid` over the actuators), in grid
    order, each mounted nearest a grid neighbour solved before it
    (:class:`GridAnchors`; an unreachable pose passes its start on)."""
    anchors = GridAnchors(grid.shape)
    for index in range(grid.size):
        start = anchors.before(index)
        values = {k: float(c[0]) for k, c in grid.task_values(np.array([index])).items()}
        pose = session.at(values, start)
        closed = pose.status == "closed"
        quality = pose.verdict.sigma_parallel if closed and pose.verdict is not None else 0.0
        anchors.after(index, pose.mounting.q if closed else start, closed, quality)
        yield index, pose


def list_poses(
    session: LoopSession, requests: Iterable[dict[str, float] | Exception]
) -> Iterator[LoopPose]:
    """Each request mounted nearest the previous closed configuration (streamed); an
    exception in place of a request (a bad row of a pose file) is an invalid pose."""
    previous: FloatArray | None = None
    for values in requests:
        if isinstance(values, Exception):
            yield LoopPose({}, "invalid", message=str(values))
            continue
        pose = session.at(values, previous)
        if pose.status == "closed":
            previous = pose.mounting.q
        yield pose
