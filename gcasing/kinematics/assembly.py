"""Assembly of a parallel manipulator at a pose, and its joint screws.

All legs of a robot form one kinematic tree (:class:`gcasing.kinematics.tree.Tree`): every
joint frame is aligned with the world at the reference configuration and sits at
the joint's point, so a joint's value is its displacement from the reference. A
branch ends in a frame at its attachment; closure asks that frame to coincide
with the attachment frame on the other body (position only for a spherical end).
Legs mounted on the platform are modelled in the platform frame and carried by
the platform pose. The tree's functions work on stacks of poses; this module
calls them on stacks of one, and :mod:`gcasing.kinematics.batch` on many.

Solving is damped least squares (Levenberg–Marquardt) from the reference
assembly, or from a previous :class:`~gcasing.kinematics.assembled.Assembly` so that
scans follow one working mode by continuation — or, for a pose the task fixes and legs
with closed forms, not solved at all (:mod:`gcasing.kinematics.legs`). A pose that cannot
be assembled comes back with ``status == "unreachable"``; it never raises.

:class:`Kinematics` is this module's; its refinement and accuracy
(:mod:`gcasing.kinematics.refine`) and its working modes
(:mod:`gcasing.kinematics.working_modes`) are mixed in from their modules, and the
results it returns are :mod:`gcasing.kinematics.assembled`'s.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.kinematics import legs
from gcasing.kinematics.assembled import Assembly, ChainScrews, JointScrews, PoseError
from gcasing.kinematics.legs import ClosedForm
from gcasing.kinematics.refine import (
    _STOP_TOL,
    _TRUNCATION,
    SAME_ASSEMBLY_GAP,
    _Refinement,
)
from gcasing.kinematics.tree import Tree, platform_placements
from gcasing.kinematics.working_modes import _WorkingModes
from gcasing.model.robot import POSE_COORDINATES, Robot

__all__ = ["DEFAULT_CLOSURE_TOL", "Kinematics", "assemble"]

DEFAULT_CLOSURE_TOL = 1e-9
"""An assembly is accepted when its closure residual is at most this fraction of the
robot's length scale (positions; rotations are multiplied by the length scale)."""


_MODE_ACCURACY = 1e-10  # a start known less accurately than this is treated as singular
_HOMOTOPY_STEPS = 8  # steps from home when a solve from the reference fails
_BRANCHES_NEAR = 1e-3  # closure singular values below this (relative): another branch near
_MODE_GAP = 1e-6  # a configuration this near a closed-form solution is in its working mode


class Kinematics(_WorkingModes, _Refinement):
    """The kinematic tree of a robot, built once and reused for every pose.

    Examples
    --------
    >>> from gcasing.model.loader import load
    >>> robot = load("robots/3-upu.yaml")
    >>> kin = Kinematics(robot)
    >>> home = kin.assemble(robot.home_task())
    >>> home.status, home.residual < 1e-10
    ('assembled', True)
    """

    def __init__(self, robot: Robot, *, closed_form: bool = True) -> None:
        """``closed_form``: use the legs' closed forms (:mod:`gcasing.kinematics.legs`) where they
        apply; ``False`` forces the numeric solve (the reference they are tested against)."""
        self.robot = robot
        self.tree = Tree(robot)
        self.joints = self.tree.joints
        self.tips = self.tree.tips
        self.nq, self.nv = self.tree.nq, self.tree.nv
        self.n_coordinates = self.tree.n_coordinates
        self.coupling = self.tree.coupling
        self.actuated_columns = self.tree.actuated_columns
        self._structural: dict[tuple[tuple[int, ...], tuple[int, ...]], int] = {}
        self.legs: ClosedForm | None = None
        """The legs' closed forms, when every leg has one and the task and the declared
        motion fix the whole pose, or the legs' conditions fix the free coordinates
        (:meth:`ClosedForm.free_coordinates`); then poses are assembled without closure
        iterations."""
        if closed_form:
            self.legs = legs.closed_form(self)
        self.leg_modes = legs.leg_modes(self)
        """The closed forms of the legs that have one (``self.legs`` when every leg has):
        they name each assembly's working modes (:attr:`Assembly.modes`)."""
        self._mode_legs = self._mode_layout()
        self.declared_modes: tuple[str | None, ...] = self._modes_by_leg(
            None if self.leg_modes is None else self.leg_modes.mode_names()
        )
        """Per leg, the working mode it is solved in (the description's ``mode``, else
        the reference configuration's); ``None`` for a leg without a closed form."""

    # --- configuration helpers --------------------------------------------------------

    def reference_q(self) -> FloatArray:
        """The configuration of the reference assembly (every joint value zero)."""
        return self.tree.neutral()

    def _integrate(self, q: FloatArray, v_model: FloatArray) -> FloatArray:
        return _one(self.tree.integrate(q[None], v_model[None]))

    def joint_values(self, q: FloatArray) -> dict[str, tuple[float, ...]]:
        """Coordinates of every model joint relative to the reference (an S joint's: its
        rotation vector; a Pa's: its first revolute's angle, the second's is opposite)."""
        values = self.tree.joint_values(q[None])
        return {
            mj.joint.name: tuple(float(x) for x in value[0])
            for mj, value in zip(self.joints, values, strict=True)
        }

    def with_actuators(self, q: FloatArray, values: Mapping[str, float]) -> FloatArray:
        """``q`` with the named actuated joints set to ``values`` (relative to the reference)."""
        q = q.copy()
        by_name = {pj.joint.name: pj for pj in self.joints if pj.joint.actuated}
        for name, value in values.items():
            pj = by_name[name]
            q[pj.q_index] = pj.coupling[:, 0] * value
        return q

    # --- closure ----------------------------------------------------------------------

    def _targets(self, pose: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
        """World position and orientation of every branch's attachment."""
        positions, rotations = self.tree.targets(platform_placements(pose[None]))
        return list(zip(positions[0], rotations[0], strict=True))

    def tip_placements(
        self, q: FloatArray, pose: FloatArray
    ) -> list[tuple[FloatArray, FloatArray]]:
        """World position and orientation of every branch's end frame at ``q`` and ``pose``."""
        frames = self.tree.frames(*self.tree.placements(q[None]))
        positions, rotations = self.tree.tip_frames(frames, platform_placements(pose[None]))
        return list(zip(positions[0], rotations[0], strict=True))

    def residual(self, q: FloatArray, pose: FloatArray) -> FloatArray:
        """Dimensionless closure residual (positions over the length scale, rotations in rad)."""
        return _one(self.tree.residual(q[None], pose[None]))

    def _joint_jacobian(self, q: FloatArray, pose: FloatArray) -> FloatArray:
        """d residual / d model coordinates (first order in the rotation error)."""
        return _one(self.tree.jacobian(q[None], pose[None], [])[0])

    def solve(
        self,
        q: FloatArray,
        pose: FloatArray,
        *,
        free_pose: list[int],
        fixed_columns: list[int],
        tol: float = DEFAULT_CLOSURE_TOL,
        refine: bool = True,
    ) -> Assembly:
        """Levenberg–Marquardt on the closure equations from ``(q, pose)``, then refinement.

        A closed assembly is polished by Newton steps; where the closure Jacobian is
        nearly singular (a constraint or leg singularity given by task coordinates, at
        which Newton converges only linearly and leaves the solution uncertain at
        √ε), it is refined on the augmented system of a singular root, which
        converges quadratically to full precision. The assembly states the accuracy
        reached (see ``docs/conventions.md``, "Accuracy of a verdict"). Without
        ``refine`` (the intermediate steps of a path) the assembly is only closed, and
        its accuracy is not estimated (``inf``).
        """
        free_columns = [c for c in range(self.n_coordinates) if c not in set(fixed_columns)]
        start_pose = pose.copy()
        q, pose, iterations = self._levenberg_marquardt(
            q, pose, free_pose, free_columns, truncate=_TRUNCATION
        )
        if free_pose and self._scaled_residual(q, pose) <= tol:
            q, pose, more = self._pull_back(q, pose, free_pose, free_columns, start_pose)
            iterations += more
        if self._scaled_residual(q, pose) > tol:
            # Truncation leaves nearly singular directions alone, which avoids drifting
            # along them; if that cannot close the loops, let every direction move.
            q, pose, more = self._levenberg_marquardt(
                q, pose, free_pose, free_columns, truncate=0.0
            )
            iterations += more
        accuracy, nullity, refinement, weakest = float("inf"), 0, "", 1.0
        if refine and self._scaled_residual(q, pose) <= tol:
            q, pose, accuracy, nullity, refinement, weakest = self._refine(
                q, pose, free_pose, free_columns, fixed_columns
            )
        result = self._result(q, pose, iterations, tol, accuracy, nullity, refinement)
        return dataclasses.replace(result, closure_sigma=weakest)

    def _result(
        self,
        q: FloatArray,
        pose: FloatArray,
        iterations: int,
        tol: float,
        accuracy: float = float("inf"),
        nullity: int = 0,
        refinement: str = "",
    ) -> Assembly:
        scale = self.robot.length_scale
        residual = float(np.max(np.abs(self.residual(q, pose)), initial=0.0)) * scale
        accepted = tol * scale
        ok = residual <= accepted
        return Assembly(
            status="assembled" if ok else "unreachable",
            pose=pose,
            q=q,
            residual=residual,
            tolerance=accepted,
            iterations=iterations,
            joint_values=self.joint_values(q),
            chains=self.screws(q, pose) if ok else (),
            message=""
            if ok
            else (
                f"closure residual {residual:.3g} {self.robot.units} exceeds "
                f"{accepted:.3g} {self.robot.units} after {iterations} iterations"
            ),
            accuracy=accuracy,
            nullity=nullity,
            refinement=refinement,
        )

    # --- public entry points ----------------------------------------------------------

    def _pose_from_task(self, task: Mapping[str, float], start: Assembly | None) -> FloatArray:
        unknown = sorted(set(task) - set(self.robot.task))
        if unknown:
            raise PoseError(
                f"{self.robot.name}: unknown task coordinate {unknown[0]!r} "
                f"(task coordinates: {', '.join(self.robot.task)})"
            )
        pose = (start.pose if start is not None else self.robot.home).copy()
        for name in self.robot.task:
            value = task.get(name, float(self.robot.home[POSE_COORDINATES.index(name)]))
            if not np.isfinite(value):
                raise PoseError(
                    f"{self.robot.name}: task coordinate {name} must be finite, got {value}"
                )
            pose[POSE_COORDINATES.index(name)] = float(value)
        return pose

    def assemble(
        self,
        task: Mapping[str, float] | None = None,
        *,
        start: Assembly | None = None,
        tol: float = DEFAULT_CLOSURE_TOL,
    ) -> Assembly:
        """Assemble at the given task coordinates (missing ones: home values).

        The remaining platform coordinates and every joint value are solved from
        the closure equations, starting from ``start`` (a previous assembly) or
        from the reference assembly. Where the task (with the declared ``motion``)
        fixes the whole pose and every leg has a closed form (``self.legs``,
        :mod:`gcasing.kinematics.legs`), the joint values are computed instead, each leg in the
        working mode nearest ``start``'s, and the assembly refined as a solved one.

        Continuation follows one working mode only from a regular ``start``: at a
        singular root of the closure (``start.nullity > 0``, or an assembly known
        only coarsely) several branches meet, so the pose is solved from the
        reference as well. When the two differ, the reference working mode's
        assembly is returned and ``working_mode`` says so; when only continuation
        closes, it is returned with a note.
        """
        if self.legs is not None:
            closed = self._assemble_closed(task or {}, start, tol)
            if closed is not None:
                return dataclasses.replace(closed, modes=self.declared_modes)
        if start is None or (start.nullity == 0 and start.accuracy <= _MODE_ACCURACY):
            return self._in_mode(self._assemble_from(task, start, tol), tol)
        fresh = self._assemble_from(task, None, tol)
        return self._in_mode(
            self._working_mode(self._assemble_from(task, start, tol, fresh), fresh), tol
        )

    def _assemble_closed(
        self, task: Mapping[str, float], start: Assembly | None, tol: float
    ) -> Assembly | None:
        """The assembly by the legs' closed forms (each leg in the working mode nearest
        ``start``'s, or the reference's; free pose coordinates by the small solve from
        ``start``'s, or home's): no closure iterations; then polished, refined and its
        accuracy estimated as a solved assembly's. ``None`` where free coordinates did
        not settle or a leg has no real solution: the numeric solve's to try."""
        assert self.legs is not None
        pose = self.legs.task_pose(self._pose_from_task(task, start)[None])[0]
        q0 = start.q if start is not None else self.reference_q()
        q, solved, ok, settled = self.legs.solve(pose[None], q0[None])
        if self.legs.free and not (settled[0] and np.all(ok)):
            return None
        if not np.all(ok):
            leg = self.robot.legs[int(np.argmin(ok[0]))].name
            return Assembly(
                status="unreachable",
                pose=pose,
                q=q0,
                residual=float("inf"),
                tolerance=tol * self.robot.length_scale,
                iterations=0,
                joint_values=self.joint_values(q0),
                message=f"leg {leg!r} does not reach this pose (no real closed-form solution)",
            )
        return self.solve(q[0], solved[0], free_pose=self.legs.free, fixed_columns=[], tol=tol)

    def _working_mode(self, continued: Assembly, fresh: Assembly) -> Assembly:
        """Choose between the assembly continued from a singular one and the one from the
        reference, with a sentence when they differ."""
        if not fresh.ok:
            if not continued.ok:
                return continued
            note = (
                "working mode: reached only by continuation through a singular pose; "
                "from the reference the pose does not assemble"
            )
            return dataclasses.replace(continued, working_mode=note)
        if not continued.ok:
            return fresh
        pose_gap, gap = self._gap(continued, fresh)
        if gap <= max(SAME_ASSEMBLY_GAP, 10 * (continued.accuracy + fresh.accuracy)):
            return continued
        moved = ", ".join(
            f"{name} = {continued.pose[i]:.3g}"
            for i, name in enumerate(POSE_COORDINATES)
            if pose_gap[i] > SAME_ASSEMBLY_GAP
        )
        note = (
            "working mode: continuation from the singular pose before reached another "
            f"assembly ({moved or 'other joint values'}; {gap:.2g} from the reference "
            "working mode's); reported is the reference working mode's assembly"
        )
        return dataclasses.replace(fresh, working_mode=note)

    def pose_gap(self, pose: FloatArray, other: FloatArray) -> FloatArray:
        """Per coordinate, how far apart two platform poses are: lengths over the length
        scale, angles in radians (comparable with ``SAME_ASSEMBLY_GAP``)."""
        weights = np.r_[np.full(3, 1.0 / self.robot.length_scale), np.ones(3)]
        return np.asarray(np.abs(pose - other) * weights, dtype=float)

    def _gap(self, one: Assembly, other: Assembly) -> tuple[FloatArray, float]:
        """How far apart two assemblies are: per pose coordinate (lengths over the length
        scale), and overall (the largest of those and of the joint values' gaps)."""
        scale = self.robot.length_scale
        pose_gap = self.pose_gap(one.pose, other.pose)
        joint_gap = max(
            (
                abs(a - b)
                for name, values in one.joint_values.items()
                if name in other.joint_values
                for a, b in zip(values, other.joint_values[name], strict=True)
            ),
            default=0.0,
        )
        return pose_gap, max(float(np.max(pose_gap)), joint_gap / max(1.0, scale))

    def _solve_task(
        self,
        task: Mapping[str, float],
        start: Assembly | None,
        tol: float,
        refine: bool = True,
    ) -> Assembly:
        """One solve at task coordinates, from ``start`` or from the reference."""
        pose = self._pose_from_task(task, start)
        q = start.q if start is not None else self.reference_q()
        if start is None:
            # Start from the reference pose in the solved coordinates, task values imposed.
            free_start = self.robot.reference.copy()
            for name in self.robot.task:
                free_start[POSE_COORDINATES.index(name)] = pose[POSE_COORDINATES.index(name)]
            pose = free_start
        return self.solve(
            q, pose, free_pose=self.robot.free_pose(), fixed_columns=[], tol=tol, refine=refine
        )

    def _assemble_from(
        self,
        task: Mapping[str, float] | None,
        start: Assembly | None,
        tol: float,
        fresh: Assembly | None = None,
    ) -> Assembly:
        """A solve at task coordinates with its fallbacks: the path from home for a pose
        the reference solve cannot close, and, near a singular set, the choice among
        continued, stepped and fresh assemblies (docs/conventions.md). ``fresh``, the
        solve from the reference, when the caller has it already."""
        result = self._solve_task(task or {}, start, tol)
        if start is None:
            return result if result.ok else self._homotopy(task or {}, result, tol)
        if result.ok and (
            result.residual <= 10 * _STOP_TOL * self.robot.length_scale
            and result.closure_sigma >= _BRANCHES_NEAR
        ):
            return result
        # Near a singular set another working mode passes close by: of the assemblies
        # continued in one step, solved from the reference, and continued in short steps,
        # the one whose solved platform coordinates are nearest the start's is this
        # working mode's (its joint values, when the task fixes the whole pose). One long
        # Newton step from the start can land on the other mode (the 3-UPU's turned
        # platforms meet the translational one on its cylinder); short steps are more
        # likely to follow the start's branch.
        if fresh is None:
            fresh = self._assemble_from(task, None, tol)
        if result.ok and fresh.ok and self._gap(result, fresh)[1] <= SAME_ASSEMBLY_GAP:
            return result  # one assembly: no other working mode here
        stepped = self._walk(start, task or {}, tol) or result
        candidates = [result, fresh, stepped]
        closed = [c for c in candidates if c.ok]
        if not closed:
            return result
        solved = self.robot.free_pose()

        def distance(c: Assembly) -> float:
            pose_gap, gap = self._gap(c, start)
            return float(np.max(pose_gap[solved])) if solved else gap

        return min(closed, key=distance)

    def _homotopy(self, task: Mapping[str, float], failed: Assembly, tol: float) -> Assembly:
        """A pose the solve from the reference could not close, reached from the home
        assembly along the straight task-space path in ``_HOMOTOPY_STEPS`` steps (near a
        singularity one long Levenberg–Marquardt run can stall where short continued
        steps do not); ``failed`` is returned if a step does not close."""
        home = self.robot.home_task()
        if home == {**home, **task}:
            return failed
        start = self._solve_task(home, None, tol, refine=False)
        return (self._walk(start, task, tol) if start.ok else None) or failed

    def _walk(self, start: Assembly, task: Mapping[str, float], tol: float) -> Assembly | None:
        """The straight task-space path from ``start`` to ``task`` in ``_HOMOTOPY_STEPS``
        continued steps, only the last refined; ``None`` if a step does not close."""
        begin = start.task(self.robot)
        target = {**begin, **{k: float(v) for k, v in task.items()}}
        current = start
        for step in range(1, _HOMOTOPY_STEPS + 1):
            t = step / _HOMOTOPY_STEPS
            here = {name: begin[name] + t * (target[name] - begin[name]) for name in target}
            current = self._solve_task(here, current, tol, refine=step == _HOMOTOPY_STEPS)
            if not current.ok:
                return None
        return current

    def assemble_actuators(
        self,
        actuators: Mapping[str, float],
        *,
        start: Assembly | None = None,
        tol: float = DEFAULT_CLOSURE_TOL,
    ) -> Assembly:
        """Forward kinematics: assemble with the actuated joints at ``actuators``.

        Values are displacements from the reference (rad or length), for every
        actuated joint (one coordinate each); the platform pose is solved.
        """
        by_name = {pj.joint.name: pj for pj in self.joints if pj.joint.actuated}
        unknown = sorted(set(actuators) - set(by_name))
        if unknown:
            raise PoseError(
                f"{self.robot.name}: {unknown[0]!r} is not an actuated joint "
                f"(actuated: {', '.join(by_name)})"
            )
        missing = [name for name in by_name if name not in actuators]
        if missing:
            raise PoseError(f"{self.robot.name}: no value for actuated joint {missing[0]!r}")
        for name, value in actuators.items():
            if by_name[name].joint.coordinates != 1:
                raise PoseError(
                    f"{self.robot.name}: actuated joint {name!r} has several coordinates; "
                    "state the pose by task coordinates instead"
                )
            if not np.isfinite(value):
                raise PoseError(f"{self.robot.name}: actuator {name} must be finite, got {value}")
        q = self.with_actuators(start.q if start is not None else self.reference_q(), actuators)
        pose = (start.pose if start is not None else self.robot.reference).copy()
        found = self.solve(
            q, pose, free_pose=list(range(6)), fixed_columns=self.actuated_columns, tol=tol
        )
        # The forward problem: the modes are whatever the solve reached, named.
        return (
            dataclasses.replace(found, modes=self.modes_of(found.pose, found.q))
            if found.ok
            else found
        )

    # --- screws -----------------------------------------------------------------------

    def screws(self, q: FloatArray, pose: FloatArray) -> tuple[ChainScrews, ...]:
        """Every branch chain's joint screws at ``(q, pose)``, world frame, direction first."""
        out = []
        for tip, rows in zip(self.tips, self.tree.screws(q[None], pose[None]), strict=True):
            joints, start = [], 0
            for mj in tip.joints:
                end = start + len(mj.columns)
                joints.append(
                    JointScrews(
                        mj.joint.name, mj.joint.type.value, mj.joint.actuated, rows[0, start:end]
                    )
                )
                start = end
            if tip.spherical:
                # The sphere at the attachment: rotations about three axes through it.
                joints.append(JointScrews(f"{tip.branch}:end", "S", False, rows[0, start:]))
            out.append(ChainScrews(tip.leg, tip.branch, tuple(joints)))
        return tuple(out)


def _one(stack: FloatArray) -> FloatArray:
    """The only element of a stack of one."""
    out: FloatArray = stack[0]
    return out


def assemble(robot: Robot, task: Mapping[str, float] | None = None, **kwargs: Any) -> Assembly:
    """Assemble ``robot`` at task coordinates ``task`` (see :meth:`Kinematics.assemble`)."""
    return Kinematics(robot).assemble(task, **kwargs)
