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
assembly, or from a previous :class:`Assembly` so that scans follow one
working mode by continuation — or, for a pose the task fixes and legs with
closed forms, not solved at all (:mod:`gcasing.kinematics.legs`). A pose that cannot be
assembled comes back with ``status == "unreachable"``; it never raises.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.errors import GcasingError
from gcasing.kinematics import legs
from gcasing.kinematics.legs import ClosedForm
from gcasing.kinematics.tree import Tree, platform_placements
from gcasing.model.robot import POSE_COORDINATES, Robot
from gcasing.text import shown

__all__ = [
    "DEFAULT_CLOSURE_TOL",
    "RESIDUAL_FLOOR",
    "SAME_ASSEMBLY_GAP",
    "Assembly",
    "ChainScrews",
    "JointScrews",
    "Kinematics",
    "PoseError",
    "assemble",
]

DEFAULT_CLOSURE_TOL = 1e-9
"""An assembly is accepted when its closure residual is at most this fraction of the
robot's length scale (positions; rotations are multiplied by the length scale)."""

_STOP_TOL = 1e-13  # the solver stops when the scaled residual is below this
_MAX_ITERATIONS = 200
_MIN_DAMPING = 1e-9
_TRUNCATION = 1e-8  # first pass: singular values below this (relative) are not stepped along

RESIDUAL_FLOOR = 1e-15
"""The smallest closure residual the accuracy model assumes (dimensionless): the
rounding level of a residual evaluated in double precision."""

_NEAR_SINGULAR = 1e-5  # a closure singular value below this (relative) may be a singular root
_STRUCTURAL_NULL = 1e-8  # relative singular values below this at the reference are structural
_SINGULAR_ROOT_TOL = 1e-10  # |J v| accepted at a refined singular root (dimensionless)
_MAX_REFINE = 12
_MODE_ACCURACY = 1e-10  # a start known less accurately than this is treated as singular
SAME_ASSEMBLY_GAP = 1e-6
"""Two assemblies closer than this (lengths over the length scale, radians) are one."""
_HOMOTOPY_STEPS = 8  # steps from home when a solve from the reference fails
_BRANCHES_NEAR = 1e-3  # closure singular values below this (relative): another branch near
_MODE_GAP = 1e-6  # a configuration this near a closed-form solution is in its working mode


class PoseError(GcasingError, ValueError):
    """A pose request names unknown coordinates or joints, or lacks values."""


@dataclass(frozen=True)
class JointScrews:
    """Screws of one joint at an assembled configuration.

    ``screws`` has shape (k, 6), world frame, direction first; one row per
    velocity coordinate of the joint (an SS rod has three: its first sphere), and
    three for the spherical end of a branch (``joint == "<branch>:end"``).
    """

    joint: str
    type: str
    actuated: bool
    screws: FloatArray


@dataclass(frozen=True)
class ChainScrews:
    """The serial chain of one branch of a leg: its joints' screws, base to platform."""

    leg: str
    branch: str
    joints: tuple[JointScrews, ...]

    def stacked(self) -> FloatArray:
        """All screws of the chain, shape (n, 6)."""
        return np.vstack([j.screws for j in self.joints])


@dataclass(frozen=True)
class Assembly:
    """The mechanism assembled (or not) at a pose.

    Attributes
    ----------
    status
        ``"assembled"`` or ``"unreachable"``.
    pose
        Shape (6,): platform pose (x, y, z, rx, ry, rz) found (or last tried).
    q
        Configuration of the whole tree (:class:`gcasing.kinematics.tree.Tree`: quaternions
        (x, y, z, w) for spheres).
    residual
        Closure residual: the largest position error over the branches, or
        length scale × rotation error, in the robot's length unit.
    tolerance
        Residual accepted, in the robot's length unit.
    iterations
        Solver iterations used.
    joint_values
        Name → coordinates of every joint relative to the reference (rad or
        length; an S joint's is its rotation vector).
    chains
        Screws of every branch chain, in leg order.
    message
        Why an unreachable pose failed.
    accuracy
        Estimated error of the solved unknowns (column-scaled, dimensionless: about
        radians, or lengths over the length scale) — see ``docs/conventions.md``,
        "Accuracy of a verdict".
    nullity
        At a refined singular root, the dimension of the closure Jacobian's null
        space beyond the mechanism's structural one (idle motions); 0 otherwise.
    refinement
        ``"newton"`` (a regular root polished by Newton steps) or ``"singular root"``
        (converged on the augmented system of a singular solution).
    working_mode
        Empty, or a sentence when this assembly was asked to continue from a singular
        one and continuation and a solve from the reference disagreed (see
        :meth:`Kinematics.assemble`).
    closure_sigma
        The smallest singular value of the column-scaled closure Jacobian over its
        largest (structural null directions left out), before refinement: small near
        a constraint or leg singularity given by task coordinates.
    modes
        Per leg, the working mode the assembly is in (a name of its closed form's
        solutions, :mod:`gcasing.kinematics.legs`); ``None`` for a leg without a closed form.
        Empty when not assembled by :meth:`Kinematics.assemble`.
    """

    status: str
    pose: FloatArray
    q: FloatArray
    residual: float
    tolerance: float
    iterations: int
    joint_values: Mapping[str, tuple[float, ...]]
    chains: tuple[ChainScrews, ...] = field(default=())
    message: str = ""
    accuracy: float = 0.0
    nullity: int = 0
    refinement: str = ""
    working_mode: str = ""
    closure_sigma: float = 1.0
    modes: tuple[str | None, ...] = ()

    @property
    def ok(self) -> bool:
        """True when the pose was assembled."""
        return self.status == "assembled"

    def task(self, robot: Robot) -> dict[str, float]:
        """Task coordinates of the assembled pose."""
        return {name: float(self.pose[POSE_COORDINATES.index(name)]) for name in robot.task}


class Kinematics:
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

    # --- working modes ------------------------------------------------------------------

    def _mode_layout(self) -> list[int]:
        """The robot leg of each solver of ``self.leg_modes``; a leg declaring a ``mode``
        without a closed form is an error (it has no named working modes)."""
        solved = [] if self.leg_modes is None else [s.leg.name for s in self.leg_modes.solvers]
        for leg in self.robot.legs:
            if leg.mode is not None and leg.name not in solved:
                raise legs.mode_error(
                    self.robot,
                    leg,
                    f"{shown(leg.mode)!r} names a working mode, but this leg has no "
                    "closed-form inverse kinematics, whose solutions the modes name "
                    '(docs/conventions.md, "Closed-form legs")',
                )
        names = [leg.name for leg in self.robot.legs]
        return [names.index(n) for n in solved]

    def _modes_by_leg(self, labels: Sequence[str | None] | None) -> tuple[str | None, ...]:
        out: list[str | None] = [None] * len(self.robot.legs)
        for leg, label in zip(self._mode_legs, labels or (), strict=False):
            out[leg] = label
        return tuple(out)

    def modes_of(self, pose: FloatArray, q: FloatArray) -> tuple[str | None, ...]:
        """Per leg, the working mode configuration ``q`` is in at the full platform pose
        ``pose`` (the name of the closed-form solution it is, to 1e-6 in the distance of
        :meth:`gcasing.kinematics.legs.ClosedForm.identify`); ``None`` for a leg without a closed
        form, or where ``q`` is none of its solutions."""
        if self.leg_modes is None:
            return self._modes_by_leg(None)
        index = self.mode_indices(pose[None], q[None])[0]
        return self._modes_by_leg(
            tuple(
                s.modes[k] if k >= 0 else None
                for s, k in zip(self.leg_modes.solvers, index.tolist(), strict=True)
            )
        )

    def mode_indices(self, pose: FloatArray, q: FloatArray) -> npt.NDArray[np.intp]:
        """The working mode (N, solvers) of each solver's leg of ``self.leg_modes`` at
        configurations ``q`` (N, nq) of full platform poses ``pose`` (N, 6): the index of
        the closed-form solution ``q`` is, to 1e-6 in the distance of
        :meth:`gcasing.kinematics.legs.ClosedForm.identify`; -1 where it is none of them."""
        assert self.leg_modes is not None
        index, gap = self.leg_modes.identify(pose, q)
        return np.asarray(np.where(gap <= _MODE_GAP, index, -1), dtype=np.intp)

    def in_declared_modes(self, pose: FloatArray, q: FloatArray) -> npt.NDArray[np.bool_]:
        """Where configurations ``q`` (N, nq) at poses ``pose`` (N, 6) have every leg that
        names its working modes in its declared one (:attr:`declared_modes`)."""
        if self.leg_modes is None:
            return np.ones(len(q), dtype=bool)
        return np.asarray(np.all(self.mode_indices(pose, q) == self.leg_modes.mode, axis=1))

    def _in_mode(self, result: Assembly, tol: float) -> Assembly:
        """``result`` (a numeric solve) with its working modes named; where a leg is in
        another mode than its declared one, solved again from that leg's declared-mode
        configuration at the same pose. Reported unreachable when the declared mode has
        no real solution there; kept, with a note, when the solve from it does not stay
        in it."""
        if not result.ok:
            return result
        if self.leg_modes is None:
            return dataclasses.replace(result, modes=self.declared_modes)
        modes = self.modes_of(result.pose, result.q)
        off = [i for i, m in enumerate(modes) if m != self.declared_modes[i]]
        if not off:
            return dataclasses.replace(result, modes=modes)
        q, reached = self.leg_modes.place(result.pose[None], result.q[None])
        solver_of = {leg: k for k, leg in enumerate(self._mode_legs)}
        missing = [i for i in off if not reached[0, solver_of[i]]]
        if missing:
            leg = self.robot.legs[missing[0]]
            return dataclasses.replace(
                result,
                status="unreachable",
                chains=(),
                modes=modes,
                message=(
                    f"leg {shown(leg.name)!r} does not reach this pose in its working mode "
                    f"{self.declared_modes[missing[0]]} (it does in "
                    f"{modes[missing[0]] or 'another'})"
                ),
            )
        again = self.solve(
            q[0], result.pose, free_pose=self.robot.free_pose(), fixed_columns=[], tol=tol
        )
        if again.ok:
            now = self.modes_of(again.pose, again.q)
            if now == self.declared_modes:
                return dataclasses.replace(again, modes=now)
        legs_off = ", ".join(
            f"leg {shown(self.robot.legs[i].name)!r} in {modes[i] or 'none of its modes'} "
            f"(declared {self.declared_modes[i]})"
            for i in off
        )
        note = (
            f"working mode: assembled with {legs_off}: the solve from the declared modes "
            "does not stay in them"
        )
        return dataclasses.replace(result, modes=modes, working_mode=note)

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

    # --- refinement and accuracy --------------------------------------------------------

    def structural_nullity(self, free_pose: list[int], fixed_columns: list[int]) -> int:
        """Null-space dimension of the closure Jacobian at the reference assembly.

        These are the mechanism's idle motions (an SS rod's spin), present at every
        pose; a singular root has more.
        """
        key = (tuple(free_pose), tuple(fixed_columns))
        if key not in self._structural:
            free_columns = [c for c in range(self.n_coordinates) if c not in set(fixed_columns)]
            scaled, _ = self._scaled_jacobian(
                self.reference_q(), self.robot.reference.copy(), free_pose, free_columns
            )
            sigma = _all_singular_values(scaled)
            self._structural[key] = int(np.sum(sigma <= _STRUCTURAL_NULL * sigma[0]))
        return self._structural[key]

    def _refine(
        self,
        q: FloatArray,
        pose: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
        fixed_columns: list[int],
    ) -> tuple[FloatArray, FloatArray, float, int, str, float]:
        """Polish a closed assembly and estimate its accuracy.

        Returns ``(q, pose, accuracy, nullity, refinement, weakest)``, ``weakest`` the
        smallest relative singular value of the closure Jacobian before refinement.

        The accuracy model: along a right singular direction of the column-scaled
        closure Jacobian with singular value σ, a residual η leaves the unknowns
        uncertain by ``min(η / σ, √η)`` (the second is a double root's, with unit
        curvature in scaled unknowns); ``η`` is the residual, at least
        ``RESIDUAL_FLOOR``. Structural null directions (idle motions) are left out.
        """
        q, pose, scaled, norms = self._newton_polish(q, pose, free_pose, free_columns)
        structural = self.structural_nullity(free_pose, fixed_columns)
        sigma = _all_singular_values(scaled)
        active = sigma[: sigma.size - structural]
        eta = max(self._scaled_residual(q, pose), RESIDUAL_FLOOR)
        if active.size == 0:
            return q, pose, eta, 0, "newton", 1.0
        weakest = float(active[-1] / sigma[0])
        accuracy = float(np.max(np.minimum(eta / np.maximum(active, 1e-300), np.sqrt(eta))))
        weak = int(np.sum(active < _NEAR_SINGULAR * sigma[0]))
        if weak == 0 or weak > 3:
            return q, pose, accuracy, 0, "newton", weakest
        for k in range(weak, 0, -1):
            found = self._singular_root(q, pose, free_pose, free_columns, structural + k)
            if found is None:
                continue
            q_s, pose_s, acc_s = found
            # A singular root is the assembly only if it is as exact a solution as the
            # polished one and lies within that one's uncertainty: a pose off the
            # singular set by δ has a singular point at residual ~δ² and distance ~δ.
            moved = self._distance(q, pose, q_s, pose_s, free_pose, free_columns, norms)
            if self._scaled_residual(q_s, pose_s) <= 4 * eta and moved <= 10 * accuracy:
                return q_s, pose_s, acc_s, k, "singular root", weakest
        return q, pose, accuracy, 0, "newton", weakest

    def _distance(
        self,
        q: FloatArray,
        pose: FloatArray,
        q_other: FloatArray,
        pose_other: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
        norms: FloatArray,
    ) -> float:
        """The distance between two assemblies (to first order) in unknowns scaled by the
        closure Jacobian's column ``norms``."""
        v_tree = self.tree.difference(q[None], q_other[None])[0]
        v_model, *_ = np.linalg.lstsq(self.coupling, v_tree, rcond=None)
        step = np.r_[v_model[free_columns], (pose_other - pose)[free_pose]]
        return float(np.max(np.abs(step * norms), initial=0.0))

    def _newton_polish(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int], free_columns: list[int]
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Undamped Gauss–Newton steps (well-determined directions only) while they help;
        returns ``(q, pose)`` and the scaled Jacobian there with its column norms."""
        r = self.residual(q, pose)
        for _ in range(4):
            scaled, norms = self._scaled_jacobian(q, pose, free_pose, free_columns)
            u, sigma, vt = np.linalg.svd(scaled, full_matrices=False)
            kept = sigma > _TRUNCATION * (sigma[0] if sigma.size else 0.0)
            step = -(vt[kept].T / sigma[kept]) @ (u[:, kept].T @ r) / norms
            q_new, pose_new = self._moved(q, pose, step, free_pose, free_columns)
            r_new = self.residual(q_new, pose_new)
            if np.max(np.abs(r_new), initial=0.0) >= np.max(np.abs(r), initial=0.0):
                return q, pose, scaled, norms  # the Jacobian is the one at (q, pose)
            q, pose, r = q_new, pose_new, r_new
        scaled, norms = self._scaled_jacobian(q, pose, free_pose, free_columns)
        return q, pose, scaled, norms

    def _singular_root(
        self,
        q: FloatArray,
        pose: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
        k: int,
    ) -> tuple[FloatArray, FloatArray, float] | None:
        """Gauss–Newton on the augmented system of a singular root with a k-dimensional
        null space: ``F(y) = 0``, ``J(y) V = 0``, ``V0ᵀ V = I`` (Griewank–Reddien
        bordering). At a singular solution of ``F`` this system is regular, so it
        converges quadratically to full precision where Newton on ``F`` alone converges
        linearly. ``J V`` is differentiated by central differences of the (analytic)
        Jacobian: an inexact step changes the rate, not the point converged to.

        Returns ``None`` unless both ``F`` and ``J V`` vanish (the pose is a singular
        solution to within ``_SINGULAR_ROOT_TOL``).
        """
        scaled, norms = self._scaled_jacobian(q, pose, free_pose, free_columns)
        m, n = scaled.shape
        if k >= n:
            return None
        _, _, vt = np.linalg.svd(scaled, full_matrices=True)
        V = vt[n - k :].T.copy()
        V0 = V.copy()
        h = 1e-6
        identity = np.eye(k)

        # The closure rows are weighted heavily: where the pose is off the singular set
        # by rounding (a description written to 12 digits), the least-squares point keeps
        # F at rounding level and leaves |J V| at what the pose allows.
        weight = 1e3

        def augmented(q_: FloatArray, pose_: FloatArray, V_: FloatArray) -> FloatArray:
            J_ = self._closure_jacobian(q_, pose_, free_pose, free_columns) / norms
            return np.concatenate(
                [
                    weight * self.residual(q_, pose_),
                    (J_ @ V_).ravel(order="F"),
                    (V0.T @ V_ - identity).ravel(),
                ]
            )

        residual = augmented(q, pose, V)
        step_norm = float("inf")
        for _ in range(_MAX_REFINE):
            J = self._closure_jacobian(q, pose, free_pose, free_columns) / norms
            D = np.zeros((m * k, n))
            for i in range(n):
                e = np.zeros(n)
                e[i] = h
                q_p, pose_p = self._moved(q, pose, e / norms, free_pose, free_columns)
                q_m, pose_m = self._moved(q, pose, -e / norms, free_pose, free_columns)
                J_p = self._closure_jacobian(q_p, pose_p, free_pose, free_columns) / norms
                J_m = self._closure_jacobian(q_m, pose_m, free_pose, free_columns) / norms
                D[:, i] = ((J_p - J_m) @ V).ravel(order="F") / (2 * h)
            A = np.block(
                [
                    [weight * J, np.zeros((m, n * k))],
                    [D, np.kron(identity, J)],
                    [np.zeros((k * k, n)), np.kron(identity, V0.T)],
                ]
            )
            # Truncated: where the singular solutions form a family (a finite motion),
            # the augmented system is itself singular along it; no step is taken there.
            delta, *_ = np.linalg.lstsq(A, -residual, rcond=1e-10)
            # The Newton correction at (q, pose): where it is not taken (no longer
            # helping, down to rounding), it is that point's distance from the root.
            step_norm = float(np.linalg.norm(delta))
            q_new, pose_new = self._moved(q, pose, delta[:n] / norms, free_pose, free_columns)
            V_new = V + delta[n:].reshape(n, k, order="F")
            residual_new = augmented(q_new, pose_new, V_new)
            if np.linalg.norm(residual_new) >= np.linalg.norm(residual):
                break  # down to rounding
            q, pose, V, residual = q_new, pose_new, V_new, residual_new
            if step_norm <= 1e-14:
                break
        step_norm = 0.0 if step_norm == float("inf") else step_norm
        J = self._closure_jacobian(q, pose, free_pose, free_columns) / norms
        F_max = self._scaled_residual(q, pose)
        JV_max = float(np.max(np.abs(J @ V), initial=0.0))
        if F_max > 10 * _STOP_TOL or JV_max > _SINGULAR_ROOT_TOL:
            return None
        # Accuracy: the last step (the correction not taken, where the iteration stopped
        # at rounding), and along the null directions |J V| itself (with unit curvature,
        # an error e along v leaves |J v| of about e).
        eta = max(F_max, RESIDUAL_FLOOR)
        return q, pose, max(step_norm, eta, 2.0 * JV_max)

    def _scaled_jacobian(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int], free_columns: list[int]
    ) -> tuple[FloatArray, FloatArray]:
        """The closure Jacobian in the free unknowns, unit-norm columns, and their norms."""
        J = self._closure_jacobian(q, pose, free_pose, free_columns)
        norms = np.linalg.norm(J, axis=0)
        norms[norms == 0] = 1.0
        return J / norms, norms

    def _closure_jacobian(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int], free_columns: list[int]
    ) -> FloatArray:
        """d residual / d free unknowns (joint coordinates, then pose coordinates)."""
        joint_part, pose_part = self.tree.jacobian(q[None], pose[None], free_pose)
        return np.hstack([joint_part[0][:, free_columns], pose_part[0]])

    def _moved(
        self,
        q: FloatArray,
        pose: FloatArray,
        step: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
    ) -> tuple[FloatArray, FloatArray]:
        """``(q, pose)`` after a step in the free unknowns (joint coordinates, then pose)."""
        v = np.zeros(self.n_coordinates)
        v[free_columns] = step[: len(free_columns)]
        moved_pose = pose.copy()
        moved_pose[free_pose] += step[len(free_columns) :]
        return self._integrate(q, v), moved_pose

    def _scaled_residual(self, q: FloatArray, pose: FloatArray) -> float:
        return float(np.max(np.abs(self.residual(q, pose)), initial=0.0))

    def _levenberg_marquardt(
        self,
        q: FloatArray,
        pose: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
        *,
        truncate: float,
    ) -> tuple[FloatArray, FloatArray, int]:
        """Damped least squares on column-scaled unknowns; singular values below
        ``truncate`` times the largest are left out of every step."""
        q, pose = q.copy(), pose.copy()
        r = self.residual(q, pose)
        cost = float(r @ r)
        damping = 1e-3
        iterations = 0
        while iterations < _MAX_ITERATIONS and np.max(np.abs(r), initial=0.0) > _STOP_TOL:
            iterations += 1
            scaled, norms = self._scaled_jacobian(q, pose, free_pose, free_columns)
            u, sigma, vt = np.linalg.svd(scaled, full_matrices=False)
            kept = sigma > truncate * (sigma[0] if sigma.size else 0.0)
            while True:
                # Damped least squares, dx = -V diag(σ / (σ² + λ²)) Uᵀ r, scaled unknowns.
                gain = np.where(kept, sigma / (sigma**2 + damping**2), 0.0)
                step = -(vt.T * gain) @ (u.T @ r) / norms
                q_new, pose_new = self._moved(q, pose, step, free_pose, free_columns)
                r_new = self.residual(q_new, pose_new)
                cost_new = float(r_new @ r_new)
                if cost_new < cost:
                    q, pose, r, cost = q_new, pose_new, r_new, cost_new
                    damping = max(damping / 3.0, _MIN_DAMPING)
                    break
                damping *= 4.0
                if damping > 1e6:
                    return q, pose, iterations
        return q, pose, iterations

    def _pull_back(
        self,
        q: FloatArray,
        pose: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
        start_pose: FloatArray,
    ) -> tuple[FloatArray, FloatArray, int]:
        """Move along the closure's null space towards the starting pose, then re-close.

        At a pose the task coordinates do not determine (the 3-UPU with its legs in the
        base plane may turn about the vertical), the solve may land anywhere on a family
        of assemblies; this picks the one nearest the start, so results do not depend on
        the solver's path. At a regular pose the null space holds no platform motion and
        nothing moves. A starting coordinate within ``SAME_ASSEMBLY_GAP`` of the reference's is
        taken at the reference's value, so that drift along such a family (of the size
        of a near-singular solve's accuracy) does not accumulate along a path.
        """
        reference = self.robot.reference
        snapped = self.pose_gap(start_pose, reference) <= SAME_ASSEMBLY_GAP
        start_pose = np.where(snapped, reference, start_pose)
        iterations = 0
        # On a curved family each move is exact to first order only; the gap shrinks
        # about quadratically, so a few rounds reach rounding.
        for _ in range(8):
            scaled, norms = self._scaled_jacobian(q, pose, free_pose, free_columns)
            _, sigma, vt = np.linalg.svd(scaled, full_matrices=True)
            rank = int(np.sum(sigma > _NEAR_SINGULAR * (sigma[0] if sigma.size else 0.0)))
            null = vt[rank:].T / norms[:, None]  # null-space directions, unscaled unknowns
            pose_part = null[len(free_columns) :]
            wanted = start_pose[free_pose] - pose[free_pose]
            if null.shape[1] == 0 or np.linalg.norm(pose_part.T @ wanted) <= 1e-12:
                break
            coefficients, *_ = np.linalg.lstsq(pose_part, wanted, rcond=None)
            step = null @ coefficients
            q_try, pose_try = self._moved(q, pose, step, free_pose, free_columns)
            q_try, pose_try, more = self._levenberg_marquardt(
                q_try, pose_try, free_pose, free_columns, truncate=_TRUNCATION
            )
            iterations += more + 1
            if self._scaled_residual(q_try, pose_try) > _STOP_TOL * 10:
                break
            q, pose = q_try, pose_try
        return q, pose, iterations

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


def _all_singular_values(matrix: FloatArray) -> FloatArray:
    """The singular values of an (m, n) matrix, padded with zeros to n, largest first."""
    sigma = np.linalg.svd(matrix, compute_uv=False) if matrix.size else np.zeros(0)
    out = np.zeros(matrix.shape[1])
    out[: sigma.size] = sigma[: matrix.shape[1]]
    return out


def assemble(robot: Robot, task: Mapping[str, float] | None = None, **kwargs: Any) -> Assembly:
    """Assemble ``robot`` at task coordinates ``task`` (see :meth:`Kinematics.assemble`)."""
    return Kinematics(robot).assemble(task, **kwargs)
