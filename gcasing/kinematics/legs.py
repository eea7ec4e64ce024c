"""Closed-form inverse kinematics of standard legs, for stacks of full platform poses.

When every leg of a robot is of a kind recognised here and the platform pose is
fully determined (a task of all six coordinates, or those a declared ``motion``
leaves), the joint values of a pose follow from the pose alone, leg by
leg, with no closure iterations. Where the task leaves pose coordinates free
(the parasitic motions of the 3-RPS, 3-PRS, VERNE), each leg reaches a full pose
only where a few scalar conditions hold; when they are as many as the free
coordinates, these are solved first by a small Newton solve on stacks
(:meth:`ClosedForm.free_coordinates`), then the legs' closed forms apply.
:class:`gcasing.kinematics.assembly.Kinematics` and
:class:`gcasing.kinematics.batch.BatchKinematics`
then use :class:`ClosedForm` instead of their numeric solves (which stay the
reference the closed forms are tested against, and solve the poses the small
solve does not settle).

Recognised legs (geometry read at the reference
configuration, where every frame is world-aligned, so a chain's motion is the
product of exponentials of its reference twists, Murray, Li, Sastry, "A
Mathematical Introduction to Robotic Manipulation", 1994, §3.2):

- ``U P`` with a spherical end, and ``U P U`` (UPS of the Gough–Stewart
  platform, UPU of the 3-UPU): the prismatic axis on the line from the base U
  centre to the wrist centre (the platform sphere, or the platform U centre);
- ``P`` then branches that are each one ``SS`` rod (Delta-linear, VERNE): the
  slider under the rods;
- ``P R Pa R`` (Orthoglide): the first R axis through the parallelogram's
  parent pivot, the last R axis through its child pivot;
- ``R R R`` to a spherical end, the first two axes meeting (a quadruped's leg to
  its foot contact, Solo-12), on the base or on the platform;
- ``R P`` and ``P R`` to a spherical end on the base, the slider normal to the R
  axis (3-RPS, 3-PRS);
- planar ``R P R``, ``R R R``, ``R R``, spherical ``R R R`` and the McGill SMG's
  ``R Pa Pa R`` legs (:mod:`gcasing.kinematics.legs_planar`).

The spatial legs are recognised in :mod:`gcasing.kinematics.legs_spatial`, the planar
and spherical ones in :mod:`gcasing.kinematics.legs_planar`, both from the pieces of
:mod:`gcasing.kinematics.legs_base` (subproblems, the platform, a leg's solver); this
module holds :class:`ClosedForm`, which solves every leg of a robot together.

A leg with several solutions (slider above or below, the two solutions of a
two-axis subproblem) names each (``_LegSolver.modes``: its working modes, Chablat
and Wenger, "Working modes and aspects in fully parallel manipulators", ICRA 1998),
and is solved in one of them at every pose: the description's ``mode`` of the leg,
or the reference configuration's (:attr:`ClosedForm.mode`). A pose has one answer
per working mode, the same from a single solve and from a scan.
An SS rod's first sphere turns by the minimal rotation that carries the rod from
its reference direction to its current one (no spin about the rod); see
``docs/conventions.md``, "Closed-form legs".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.errors import GcasingError, InvalidValueError
from gcasing.kinematics import legs_planar, legs_spatial
from gcasing.kinematics.legs_base import BoolArray, _LegSolver, _Platform
from gcasing.kinematics.tree import ModelJoint
from gcasing.model.robot import POSE_COORDINATES, JointType, Leg, Robot, is_angle
from gcasing.text import shown

__all__ = ["ClosedForm", "closed_form", "leg_modes", "mode_error"]

CONDITION_TOL = 1e-13
"""The small solve of the free pose coordinates stops where every leg's condition is
within this (dimensionless: lengths over the length scale)."""
CONDITION_SINGULAR = 1e-5
"""Where the conditions' Jacobian (scaled unknowns) has σmin/σmax below this, the small
solve gives the pose up (a constraint singularity near): the numeric solve takes it."""
_MAX_STEPS = 16  # Newton steps of the small solve


class _Kinematics(Protocol):
    """What the closed forms read of a robot's kinematics
    (:class:`gcasing.kinematics.assembly.Kinematics` is one): its robot, the layout of
    its joints in the configuration vector, the reference configuration, and its
    closed forms when it has them."""

    @property
    def robot(self) -> Robot: ...

    @property
    def joints(self) -> Sequence[ModelJoint]: ...

    @property
    def legs(self) -> ClosedForm | None: ...

    def reference_q(self) -> FloatArray: ...


@dataclass(frozen=True)
class _Columns:
    """Where one leg's candidate values go in the configuration vector: the values of
    its joints, concatenated in the order ``candidates`` gives them, become
    ``q[:, index] = values[:, source] * sign`` (a parallelogram's second pivot is its
    first's opposite); ``angular`` columns are angles (compared mod 2π), ``weight``
    is each column's share of the distance to the start (0 for sphere quaternions and
    a parallelogram's second pivot)."""

    index: npt.NDArray[np.intp]
    source: npt.NDArray[np.intp]
    sign: FloatArray
    angular: BoolArray
    weight: FloatArray


class ClosedForm:
    """Closed-form inverse kinematics of every leg of a robot, on stacks of poses.

    Built by :func:`closed_form`; :meth:`solve` gives the configurations (the
    layout of :class:`gcasing.kinematics.assembly.Kinematics`) of platform poses, their free
    coordinates (``free``, where the task leaves some) first solved by
    :meth:`free_coordinates`.
    """

    def __init__(self, kinematics: _Kinematics, solvers: list[_LegSolver]) -> None:
        self.robot = kinematics.robot
        self.solvers = solvers
        self.free = self.robot.free_pose()
        """The pose coordinates solved by the small solve (:meth:`free_coordinates`)."""
        self._units = np.where(np.array(self.free) < 3, self.robot.length_scale, 1.0)
        self._layout = {pj.joint.name: pj for pj in kinematics.joints}
        self._columns: dict[tuple[str, ...], _Columns] = {}
        self._leg_columns: dict[int, _Columns] = {}  # each solver's, once it has solved
        reference = self.robot.reference[None]
        self.reference_modes = tuple(
            self.identify(reference, kinematics.reference_q()[None])[0][0].tolist()
        )
        """Each solver's solution (an index into its ``modes``) that is the reference
        configuration at the reference pose: its working mode there."""
        self.mode = np.array(
            [
                self._declared(solver, k)
                for solver, k in zip(self.solvers, self.reference_modes, strict=True)
            ],
            dtype=np.intp,
        )
        """The working mode each solver's leg is solved in: the description's ``mode``
        of the leg, or the reference's (:attr:`reference_modes`)."""

    def _declared(self, solver: _LegSolver, reference: int) -> int:
        """The index of the leg's declared working mode (``Leg.mode``), else ``reference``."""
        leg = solver.leg
        if leg.mode is None:
            return reference
        if leg.mode not in solver.modes:
            raise mode_error(
                self.robot,
                leg,
                f"unknown working mode {shown(leg.mode)!r} (this leg's working modes: "
                f"{', '.join(solver.modes)})",
            )
        return solver.modes.index(leg.mode)

    def mode_names(self, index: npt.NDArray[np.intp] | None = None) -> tuple[str, ...]:
        """The name of each solver's working mode ``index`` (default: :attr:`mode`)."""
        chosen = self.mode if index is None else index
        return tuple(s.modes[int(k)] for s, k in zip(self.solvers, chosen, strict=True))

    def identify(self, pose: FloatArray, q: FloatArray) -> tuple[npt.NDArray[np.intp], FloatArray]:
        """Which working mode each solver's leg is in at configurations ``q`` (N, nq) of
        full platform poses ``pose`` (N, 6): the index (N, solvers) of the solution nearest
        ``q`` (angles mod 2π), and that solution's distance from ``q`` (N, solvers), in
        the distance :meth:`solve` uses (about 0 where ``q`` is that solution; ``inf``
        where no solution is real)."""
        platform = _Platform.of(pose, self.robot.reference)
        rows = np.arange(pose.shape[0])
        index = np.zeros((pose.shape[0], len(self.solvers)), dtype=np.intp)
        gap = np.zeros((pose.shape[0], len(self.solvers)))
        for i, solver in enumerate(self.solvers):
            columns, block, ok = self._solutions(solver, platform)
            cost = self._nearest(columns, block, ok, q)[1]
            index[:, i] = np.argmin(cost, axis=0)
            gap[:, i] = cost[index[:, i], rows]
        return index, gap

    def _columns_of(self, names: tuple[str, ...]) -> _Columns:
        if names not in self._columns:
            index: list[int] = []
            source: list[int] = []
            sign: list[float] = []
            angular: list[bool] = []
            weight: list[float] = []
            at = 0
            for name in names:
                pj = self._layout[name]
                kind = pj.joint.type
                if kind in (JointType.S, JointType.SS):
                    index += pj.q_index
                    source += range(at, at + 4)
                    sign += [1.0] * 4
                    angular += [False] * 4
                    weight += [0.0] * 4
                    at += 4
                    continue
                coordinates = pj.joint.coordinates
                for row, column in enumerate(pj.q_index):
                    # Pinocchio columns of the joint: v_pin = coupling @ v_model.
                    (model,) = np.flatnonzero(pj.coupling[row])
                    index.append(column)
                    source.append(at + int(model))
                    sign.append(float(pj.coupling[row, model]))
                    turns = is_angle(kind, int(model))
                    angular.append(turns)
                    first = row == model  # a Pa's second pivot repeats its first
                    weight.append(
                        (1.0 if turns else 1.0 / self.robot.length_scale) if first else 0.0
                    )
                at += coordinates
            self._columns[names] = _Columns(
                np.array(index, dtype=np.intp),
                np.array(source, dtype=np.intp),
                np.array(sign),
                np.array(angular, dtype=bool),
                np.array(weight),
            )
        return self._columns[names]

    def task_pose(self, pose: FloatArray) -> FloatArray:
        """Poses (N, 6) with the coordinates neither the task nor the small solve sets
        (``self.free``) as the declared motion keeps them (a translational platform:
        the reference orientation); the free ones stay, the small solve's start."""
        fixed = [
            k
            for k, name in enumerate(POSE_COORDINATES)
            if name not in self.robot.task and k not in self.free
        ]
        out = pose.copy()
        out[:, fixed] = self.robot.reference[fixed]
        return out

    def solve(
        self,
        pose: FloatArray,
        start: FloatArray,
        solutions: list[tuple[FloatArray, BoolArray]] | None = None,
        modes: npt.NDArray[np.intp] | None = None,
    ) -> tuple[FloatArray, FloatArray, BoolArray, BoolArray]:
        """Configurations (N, nq) at platform poses (N, 6), each leg in its working mode
        (:attr:`mode`, or ``modes`` (N, solvers) given), after the free pose coordinates
        are solved (:meth:`free_coordinates`, from ``pose``'s). The mode is chosen by its
        name, never by nearness to ``start``: a pose has one answer per working mode,
        whatever the path to it. Returns ``(q, pose, ok, settled)``:
        the poses solved, ``ok`` (N, legs) false where a leg has no real solution (its
        row of the configuration is then ``start``'s), ``settled`` (N,) false where the
        small solve did not settle (then nothing here is an assembly). A ``solutions``
        list given receives each leg's solutions at the poses solved (values
        (K, N, columns), ``ok`` (K, N)), for :meth:`follows`.

        An angle is written as ``start``'s plus the wrapped difference (mod 2π), so that
        joint values are continuous along a path.
        """
        pose, settled = self.free_coordinates(pose, modes)
        q, ok_legs = self.place(pose, start, solutions, modes)
        return q, pose, ok_legs, settled

    def place(
        self,
        pose: FloatArray,
        start: FloatArray,
        solutions: list[tuple[FloatArray, BoolArray]] | None = None,
        modes: npt.NDArray[np.intp] | None = None,
    ) -> tuple[FloatArray, BoolArray]:
        """``start`` (N, nq) with each solver's leg placed in its working mode at full
        platform poses ``pose`` (N, 6) (:meth:`solve` without the small solve): the
        configurations and ``ok`` (N, solvers)."""
        platform = _Platform.of(pose, self.robot.reference)
        q = start.copy()
        n = pose.shape[0]
        rows = np.arange(n)
        ok_legs = np.zeros((n, len(self.solvers)), dtype=bool)
        for index, solver in enumerate(self.solvers):
            columns, raw, real = self._solutions(solver, platform)
            if solutions is not None:
                solutions.append((raw, real))
            block, cost = self._nearest(columns, raw, real, start)
            best = np.broadcast_to(self.mode[index], (n,)) if modes is None else modes[:, index]
            found = np.isfinite(cost[best, rows])
            ok_legs[:, index] = found
            q[np.ix_(found, columns.index)] = block[best, rows][found]
        return q, ok_legs

    def free_coordinates(
        self, pose: FloatArray, modes: npt.NDArray[np.intp] | None = None
    ) -> tuple[FloatArray, BoolArray]:
        """The free pose coordinates (``self.free``; none when the task fixes the pose) of
        poses (N, 6), solved from theirs so that every leg's conditions vanish, each leg
        in its working mode (:attr:`mode`, or ``modes`` (N, solvers)). Returns the poses
        and ``settled`` (N,).

        Newton's method on the m = len(free) conditions (:class:`_LegSolver`) in the
        free coordinates (lengths over the length scale, angles), with their analytic
        Jacobian. A pose settles where every condition is within ``CONDITION_TOL`` with
        the Jacobian's σmin/σmax at least ``CONDITION_SINGULAR`` at every iterate; it
        does not where that is ill-conditioned, or ``_MAX_STEPS`` steps do not reach
        the tolerance (a leg with no real solution is found by :meth:`solve`).
        """
        n = pose.shape[0]
        if not self.free:
            return pose, np.ones(n, dtype=bool)
        pose = pose.copy()
        platform = _Platform.of(pose, self.robot.reference)
        rows = np.arange(n)
        chosen = [
            (np.broadcast_to(self.mode[i], (n,)) if modes is None else modes[:, i]).copy()
            if s.per_solution
            else np.zeros(n, dtype=np.intp)
            for i, s in enumerate(self.solvers)
        ]
        settled = np.zeros(n, dtype=bool)
        active = rows
        for _ in range(_MAX_STEPS + 1):
            c, J = self.conditions(platform, [best[active] for best in chosen])
            finite = np.all(np.isfinite(J), axis=(1, 2)) & np.all(np.isfinite(c), axis=1)
            J[~finite] = np.eye(len(self.free))
            sigma = np.linalg.svd(J, compute_uv=False)  # (n, m), largest first
            regular = finite & (sigma[:, -1] >= CONDITION_SINGULAR * sigma[:, 0])
            done = np.max(np.abs(c), axis=1) <= CONDITION_TOL
            settled[active[done & regular]] = True
            go = ~done & regular
            if not np.any(go):
                break
            active = active[go]
            step = np.linalg.solve(J[go], -c[go][..., None])[..., 0]
            pose[np.ix_(active, self.free)] += step * self._units
            platform = _Platform.of(pose[active], self.robot.reference)
        return pose, settled

    def conditions(
        self, platform: _Platform, chosen: list[npt.NDArray[np.intp]]
    ) -> tuple[FloatArray, FloatArray]:
        """Every leg's conditions at platform poses (N), leg i in its solution
        ``chosen[i]`` (N,): the values (N, m) and their Jacobian (N, m, m) in the free
        coordinates (lengths over the length scale, angles)."""
        rows = np.arange(platform.position.shape[0])
        values, gradients = [], []
        for solver, best in zip(self.solvers, chosen, strict=True):
            assert solver.conditions is not None  # closed_form checks
            c, dc = solver.conditions(platform)
            k = np.minimum(best, c.shape[0] - 1)
            values.append(c[k, rows])
            gradients.append(dc[k, rows])
        jacobian = np.concatenate(gradients, axis=1)[:, :, self.free] * self._units
        return np.concatenate(values, axis=-1), jacobian

    def ranked(
        self, solver: _LegSolver, platform: _Platform, start: FloatArray
    ) -> tuple[npt.NDArray[np.intp], FloatArray, FloatArray]:
        """Every solution of one leg: its configuration columns, their values
        (K, N, columns) (angles nearest ``start``'s mod 2π), and each solution's distance
        from ``start`` (K, N) (``inf`` where it is not real)."""
        columns, block, ok = self._solutions(solver, platform)
        block, cost = self._nearest(columns, block, ok, start)
        return columns.index, block, cost

    def _solutions(
        self, solver: _LegSolver, platform: _Platform
    ) -> tuple[_Columns, FloatArray, BoolArray]:
        """One leg's solutions: its columns, their values (K, N, columns) and ``ok`` (K, N)."""
        values, ok = solver.candidates(platform)
        columns = self._columns_of(tuple(values))
        self._leg_columns[id(solver)] = columns
        raw = np.concatenate([np.asarray(v, dtype=float) for v in values.values()], axis=-1)
        return columns, raw[..., columns.source] * columns.sign, ok

    @staticmethod
    def _nearest(
        columns: _Columns, block: FloatArray, ok: BoolArray, start: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Candidate values (K, N, columns) with their angles nearest ``start``'s mod 2π, and
        each candidate's distance from ``start`` (K, N) (``inf`` where not real)."""
        near = start[:, columns.index]
        wrapped = near + (block - near + np.pi) % (2 * np.pi) - np.pi
        block = np.where(columns.angular, wrapped, block)
        cost = np.where(ok, np.abs(block - near) @ columns.weight, np.inf)  # (K, N)
        return block, cost

    def follows(
        self,
        pose: FloatArray,
        q: FloatArray,
        start: FloatArray,
        solutions: list[tuple[FloatArray, BoolArray]] | None = None,
    ) -> BoolArray:
        """Where configurations ``q`` (N, nq), solutions at full poses ``pose`` (N, 6), are
        what :meth:`solve` from ``start`` (N, nq) gives: every leg in its working mode
        (:attr:`mode`; its values within 1e-9 of ``q``'s, angles mod 2π, in the distance
        of :meth:`identify`). ``solutions``: the legs' solutions at these poses as
        :meth:`solve` gave them (else they are computed)."""
        platform = None if solutions is not None else _Platform.of(pose, self.robot.reference)
        rows = np.arange(pose.shape[0])
        same = np.ones(pose.shape[0], dtype=bool)
        for index, solver in enumerate(self.solvers):
            if solutions is None:
                assert platform is not None
                columns, block, ok = self._solutions(solver, platform)
            else:
                columns = self._leg_columns[id(solver)]
                block, ok = solutions[index]
            best = np.broadcast_to(self.mode[index], rows.shape)
            # The chosen solution's distance from q itself.
            same &= self._nearest(columns, block, ok, q)[1][best, rows] <= 1e-9
        return same


def mode_error(robot: Robot, leg: Leg, problem: str) -> GcasingError:
    """The one-line error of a leg's ``mode``: at its line of the description, or, for a
    mode set for one run (``--mode``, no line), naming the option."""
    if leg.line is None:
        return GcasingError(f"--mode {shown(leg.name)}={shown(leg.mode or '')}: {problem}")
    return InvalidValueError(
        problem, file=robot.path, line=leg.line, element=f"leg {shown(leg.name)!r}, mode"
    )


def leg_modes(kinematics: _Kinematics) -> ClosedForm | None:
    """The closed forms of the legs of ``kinematics.robot`` that have one (its
    :attr:`Kinematics.legs` when every leg has), to name the working modes of
    assemblies however solved; ``None`` when no leg has one."""
    if kinematics.legs is not None:
        return kinematics.legs
    robot = kinematics.robot
    solvers = [s for s in (_recognised(leg, robot) for leg in robot.legs) if s is not None]
    return ClosedForm(kinematics, solvers) if solvers else None


def _recognised(leg: Leg, robot: Robot) -> _LegSolver | None:
    found = (r(leg, robot) for r in (*legs_spatial.RECOGNISERS, *legs_planar.RECOGNISERS))
    return next((s for s in found if s is not None), None)


def closed_form(kinematics: _Kinematics) -> ClosedForm | None:
    """The closed form of every leg of ``kinematics.robot``, or ``None`` when some leg is
    not of a recognised kind (module docstring), or when the task leaves pose
    coordinates free and the legs' conditions are not written or are not as many as
    the free coordinates."""
    solvers: list[_LegSolver] = []
    for leg in kinematics.robot.legs:
        solver = _recognised(leg, kinematics.robot)
        if solver is None:
            return None
        solvers.append(solver)
    free = kinematics.robot.free_pose()
    if free and (
        any(s.conditions is None for s in solvers)
        or sum(s.n_conditions for s in solvers) != len(free)
    ):
        return None
    return ClosedForm(kinematics, solvers)
