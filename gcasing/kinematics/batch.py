"""Batched kinematics: closure solved for N poses at once with array operations.

The kinematic tree (:class:`gcasing.kinematics.tree.Tree`) of a
:class:`gcasing.kinematics.assembly.Kinematics`
is evaluated on stacks of configurations — the same functions the per-pose solver
calls on stacks of one — so that a batch of poses is solved with a few vectorised
Newton steps. Joint screws come out in exactly the order and basis of
:meth:`Kinematics.screws`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.tree import placements_at
from gcasing.model.robot import POSE_COORDINATES

__all__ = ["PREDICTORS", "BatchKinematics", "BatchSolution"]

# Weights of the polynomial predictor through the last n equally spaced solutions.
PREDICTORS = {2: (2.0, -1.0), 3: (3.0, -3.0, 1.0), 4: (4.0, -6.0, 4.0, -1.0)}
_STOP = 1e-13  # scaled residual at which a pose stops (as gcasing.kinematics.assembly)


@dataclass(frozen=True)
class BatchSolution:
    """Configurations, poses and closure residuals of N poses (``ok`` where assembled)."""

    q: FloatArray  # (N, nq)
    pose: FloatArray  # (N, 6)
    residual: FloatArray  # (N,), in the robot's length unit
    ok: FloatArray  # (N,) bool
    iterations: int
    # Tree.placements of q where the solve computed them (the closed forms' residual
    # check), for the joint screws of the same poses (BatchKinematics.screws).
    placements: tuple[FloatArray, FloatArray] | None = None
    # Each leg's closed-form solutions at every pose, where the task fixes the pose
    # (legs.ClosedForm.solve), for the walk's working-mode check (ClosedForm.follows).
    solutions: list[tuple[FloatArray, npt.NDArray[np.bool_]]] | None = None

    def placements_at(self, rows: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """:attr:`placements` of the poses ``rows`` (a mask or indices), or None."""
        return None if self.placements is None else placements_at(self.placements, rows)


class BatchKinematics:
    """Vectorised evaluation of a :class:`Kinematics` tree."""

    def __init__(self, kinematics: Kinematics) -> None:
        self.kin = kinematics
        self.tree = kinematics.tree
        self.coupling = kinematics.coupling
        self.scale = kinematics.robot.length_scale

    def residual(self, q: FloatArray, pose: FloatArray) -> FloatArray:
        """Closure residuals (N, rows): :meth:`Tree.residual`."""
        return self.tree.residual(q, pose)

    def _jacobian(
        self, q: FloatArray, pose: FloatArray, free_pose: list[int]
    ) -> tuple[FloatArray, FloatArray]:
        return self.tree.jacobian(q, pose, free_pose)

    def integrate(self, q: FloatArray, v_model: FloatArray) -> FloatArray:
        """Configurations (N, nq) moved by model velocities (N, n_coordinates)."""
        return self.tree.integrate(q, v_model)

    def extrapolate(self, *previous: FloatArray) -> FloatArray:
        """The polynomial predictor of configurations one grid step on from
        ``previous`` (newest first, equally spaced): ``2 q1 - q2`` from two,
        ``3 q1 - 3 q2 + q3`` from three, and so on to four; quaternions renormalised."""
        weights = PREDICTORS[len(previous)]
        out = sum(w * q for w, q in zip(weights, previous, strict=True))
        assert isinstance(out, np.ndarray)
        for block in self.tree.sphere_q:  # each sphere's quaternion indices
            first = previous[0][:, block]
            quaternion = np.zeros_like(first)
            for w, q in zip(weights, previous, strict=True):
                part = q[:, block]
                same = np.einsum("ni,ni->n", first, part) >= 0  # q and -q: one rotation
                quaternion += w * np.where(same[:, None], part, -part)
            out[:, block] = quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)
        return out

    def solve(
        self,
        q: FloatArray,
        pose: FloatArray,
        task: dict[str, FloatArray],
        *,
        tol: float,
        max_iterations: int = 30,
    ) -> BatchSolution:
        """Damped Newton from ``(q, pose)`` with the task coordinates set to ``task``; by
        the legs' closed forms where :attr:`Kinematics.legs` has them (poses whose free
        coordinates did not settle, or where a leg does not reach, solved by Newton)."""
        pose = pose.copy()
        for name, values in task.items():
            pose[:, POSE_COORDINATES.index(name)] = values
        if self.kin.legs is None:
            return self._newton(q, pose, tol, max_iterations)
        closed = self._solve_closed(q, pose, tol)
        retry = (
            np.flatnonzero(np.logical_not(closed.ok))
            if self.kin.legs.free
            else np.zeros(0, dtype=int)
        )
        if retry.size == 0:
            return closed
        numeric = self._newton(q[retry], pose[retry], tol, max_iterations)
        q, pose, residual, ok = closed.q, closed.pose, closed.residual, closed.ok
        q[retry], pose[retry], residual[retry], ok[retry] = (
            numeric.q,
            numeric.pose,
            numeric.residual,
            numeric.ok,
        )
        return BatchSolution(q, pose, residual, ok, numeric.iterations)

    def _newton(
        self, q: FloatArray, pose: FloatArray, tol: float, max_iterations: int
    ) -> BatchSolution:
        """The damped Newton solve of :meth:`solve` (``pose`` with the task set)."""
        free = self.kin.robot.free_pose()
        q = q.copy()
        r = self.residual(q, pose)
        cost = np.einsum("ni,ni->n", r, r)
        damping = np.full(q.shape[0], 1e-6)
        iterations = 0
        active = np.max(np.abs(r), axis=1) > _STOP
        while np.any(active) and iterations < max_iterations:
            iterations += 1
            idx = np.flatnonzero(active)
            Jq, Jx = self._jacobian(q[idx], pose[idx], free)
            J = np.concatenate([Jq, Jx], axis=2)
            norms = np.linalg.norm(J, axis=1)
            norms[norms == 0] = 1.0
            Js = J / norms[:, None, :]
            A = np.swapaxes(Js, 1, 2) @ Js
            A[:, np.arange(A.shape[1]), np.arange(A.shape[1])] += damping[idx, None] ** 2
            g = np.einsum("nji,nj->ni", Js, r[idx])
            try:
                step = -np.linalg.solve(A, g[:, :, None])[:, :, 0] / norms
            except np.linalg.LinAlgError:
                step = -np.einsum("nij,nj->ni", np.linalg.pinv(A), g) / norms
            n_joint = Jq.shape[2]
            q_new = self.integrate(q[idx], step[:, :n_joint])
            pose_new = pose[idx].copy()
            pose_new[:, free] += step[:, n_joint:]
            r_new = self.residual(q_new, pose_new)
            cost_new = np.einsum("ni,ni->n", r_new, r_new)
            better = cost_new < cost[idx]
            accept = idx[better]
            q[accept], pose[accept], r[accept], cost[accept] = (
                q_new[better],
                pose_new[better],
                r_new[better],
                cost_new[better],
            )
            # The floor keeps J^T J + λ² I invertible (idle rod spins make J^T J singular).
            damping[accept] = np.maximum(damping[accept] / 3.0, 1e-7)
            damping[idx[~better]] *= 4.0
            # Stop where converged, where damping has grown hopeless, and, after a few
            # steps, where the residual is still far from zero (out of reach).
            far = (iterations >= 8) & (np.max(np.abs(r), axis=1) > 1e-3)
            active = (np.max(np.abs(r), axis=1) > _STOP) & (damping < 1e6) & ~far
        residual = np.max(np.abs(r), axis=1) * self.scale
        return BatchSolution(q, pose, residual, residual <= tol * self.scale, iterations)

    def _solve_closed(self, q: FloatArray, pose: FloatArray, tol: float) -> BatchSolution:
        """Poses by the legs' closed forms (:mod:`gcasing.kinematics.legs`; free coordinates by its
        small solve from ``pose``'s), each leg in the working mode nearest ``q``'s;
        ``ok`` where the free coordinates settled, every leg reaches and the closure
        residual (of this tree) is within ``tol``. Where coordinates are free, a start
        that closes already (within the Newton stop; the scan's second pass, at its
        solutions) is kept, as the Newton solve keeps it; where the task fixes the pose,
        a closing start is its own nearest solution."""
        assert self.kin.legs is not None
        pose = self.kin.legs.task_pose(pose)
        ok = np.ones(len(q), dtype=bool)
        q = q.copy()
        solutions: list[tuple[FloatArray, npt.NDArray[np.bool_]]] | None = None
        if self.kin.legs.free:
            placements = self.tree.placements(q)
            residual = np.max(np.abs(self.tree.residual(q, pose, placements)), axis=1)
            open_ = np.flatnonzero(residual > _STOP)
        else:
            # The task fixes the pose: a closing start is its own nearest solution, so
            # every pose is solved (and the tree placed once).
            residual = np.full(len(q), np.inf)
            open_ = np.arange(len(q))
            solutions = []
        if open_.size:
            q[open_], pose[open_], reached, settled = self.kin.legs.solve(
                pose[open_], q[open_], solutions
            )
            placements = self.tree.placements(q)
            residual[open_] = np.max(
                np.abs(self.tree.residual(q, pose, placements)[open_]), axis=1
            )
            ok[open_] = settled & np.all(reached, axis=1)
        else:
            placements = self.tree.placements(q)  # nothing solved here (an empty stack)
        residual *= self.scale
        ok &= residual <= tol * self.scale
        return BatchSolution(q, pose, residual, ok, 0, placements, solutions or None)

    def screws(
        self,
        q: FloatArray,
        pose: FloatArray,
        placements: tuple[FloatArray, FloatArray] | None = None,
    ) -> list[FloatArray]:
        """Per branch chain, its screws (N, n_rows, 6) in the rows of :meth:`Kinematics.screws`;
        ``placements``: the tree's placements of ``q`` if already computed
        (:attr:`BatchSolution.placements`)."""
        return self.tree.screws(q, pose, placements)
