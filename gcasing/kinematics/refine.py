"""Refining a numeric assembly and bounding its accuracy.

:class:`_Refinement` holds the steps of the per-pose numeric solve of
:class:`gcasing.kinematics.assembly.Kinematics` that follow the closure: the damped
least squares (:meth:`_Refinement._levenberg_marquardt`), the Newton polish and the
refinement to a singular root where the closure Jacobian is near singular, the
pull-back toward the start, the structural nullity at the reference, and the accuracy
of the result (``RESIDUAL_FLOOR``: the residual's rounding level;
``SAME_ASSEMBLY_GAP``: two assemblies this close are one). It is a mixin:
``Kinematics`` provides the tree, the layout and the closure residual it reads.
"""

from __future__ import annotations

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.kinematics.tree import Tree
from gcasing.model.robot import Robot

__all__ = ["RESIDUAL_FLOOR", "SAME_ASSEMBLY_GAP"]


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


SAME_ASSEMBLY_GAP = 1e-6
"""Two assemblies closer than this (lengths over the length scale, radians) are one."""


def _all_singular_values(matrix: FloatArray) -> FloatArray:
    """The singular values of an (m, n) matrix, padded with zeros to n, largest first."""
    sigma = np.linalg.svd(matrix, compute_uv=False) if matrix.size else np.zeros(0)
    out = np.zeros(matrix.shape[1])
    out[: sigma.size] = sigma[: matrix.shape[1]]
    return out


class _Refinement:
    """The numeric solve's refinement and accuracy, mixed into
    :class:`gcasing.kinematics.assembly.Kinematics` (whose tree, layout and closure it
    reads: the attributes and methods declared here)."""

    robot: Robot
    tree: Tree
    n_coordinates: int
    coupling: FloatArray
    _structural: dict[tuple[tuple[int, ...], tuple[int, ...]], int]

    # Kinematics's own (gcasing.kinematics.assembly), read here.
    def residual(self, q: FloatArray, pose: FloatArray) -> FloatArray:
        raise NotImplementedError

    def reference_q(self) -> FloatArray:
        raise NotImplementedError

    def pose_gap(self, pose: FloatArray, other: FloatArray) -> FloatArray:
        raise NotImplementedError

    def _integrate(self, q: FloatArray, v_model: FloatArray) -> FloatArray:
        raise NotImplementedError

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
            D = self._jv_difference(q, pose, V, norms, free_pose, free_columns, m, h)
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

    def _jv_difference(
        self,
        q: FloatArray,
        pose: FloatArray,
        V: FloatArray,
        norms: FloatArray,
        free_pose: list[int],
        free_columns: list[int],
        m: int,
        h: float,
    ) -> FloatArray:
        """The derivative (m k, n) of ``J V`` (flattened column by column) along each
        scaled coordinate, by central differences of step ``h`` of the analytic Jacobian
        (:meth:`_singular_root`)."""
        n, k = V.shape
        D = np.zeros((m * k, n))
        for i in range(n):
            e = np.zeros(n)
            e[i] = h
            q_p, pose_p = self._moved(q, pose, e / norms, free_pose, free_columns)
            q_m, pose_m = self._moved(q, pose, -e / norms, free_pose, free_columns)
            J_p = self._closure_jacobian(q_p, pose_p, free_pose, free_columns) / norms
            J_m = self._closure_jacobian(q_m, pose_m, free_pose, free_columns) / norms
            D[:, i] = ((J_p - J_m) @ V).ravel(order="F") / (2 * h)
        return D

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
