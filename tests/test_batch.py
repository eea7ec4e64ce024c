"""The batched kinematics against Pinocchio (gcasing.kinematics), on every robot."""

from __future__ import annotations

import numpy as np
import pytest

from gcasing.batch import BatchKinematics
from gcasing.kinematics import Kinematics
from gcasing.loader import load
from gcasing.model import POSE_COORDINATES
from tests.robotfiles import ROBOT_FILES, ROBOT_IDS


@pytest.fixture(scope="module", params=ROBOT_FILES, ids=ROBOT_IDS)
def pair(request: pytest.FixtureRequest) -> tuple[Kinematics, BatchKinematics]:
    kinematics = Kinematics(load(request.param))
    return kinematics, BatchKinematics(kinematics)


def test_residual_screws_and_jacobians_match_pinocchio(pair) -> None:  # type: ignore[no-untyped-def]
    kinematics, batch = pair
    robot = kinematics.robot
    rng = np.random.default_rng(4)
    qs = [
        kinematics._integrate(
            kinematics.reference_q(), 0.1 * rng.normal(size=kinematics.n_coordinates)
        )
        for _ in range(3)
    ]
    poses = np.array([robot.home + 0.01 * rng.normal(size=6) for _ in range(3)])
    Q = np.array(qs)
    np.testing.assert_allclose(
        batch.residual(Q, poses),
        [kinematics.residual(q, p) for q, p in zip(qs, poses, strict=True)],
        atol=1e-14,
    )
    free = [k for k, name in enumerate(POSE_COORDINATES) if name not in robot.task]
    Jq, Jx = batch._jacobian(Q, poses, free)
    for n, (q, p) in enumerate(zip(qs, poses, strict=True)):
        np.testing.assert_allclose(Jq[n], kinematics._joint_jacobian(q, p), atol=1e-13)
        # Analytic pose columns (SO(3) Jacobians) against Pinocchio and central differences.
        np.testing.assert_allclose(Jx[n], kinematics._pose_jacobian(q, p, free), atol=1e-8)
        chains = kinematics.screws(q, p)
        for c, rows in enumerate(batch.screws(Q, poses)):
            np.testing.assert_allclose(rows[n], chains[c].stacked(), atol=1e-13)


def test_batched_solve_matches_the_per_pose_assembly(pair) -> None:  # type: ignore[no-untyped-def]
    kinematics, batch = pair
    robot = kinematics.robot
    home = kinematics.assemble(robot.home_task())
    N = 5
    name = robot.task[0]
    step = 0.03 * (robot.length_scale if name in ("x", "y", "z") else 1.0)
    task = {n: np.full(N, v) for n, v in robot.home_task().items()}
    task[name] = task[name] + np.linspace(-step, step, N)
    solution = batch.solve(np.tile(home.q, (N, 1)), np.tile(home.pose, (N, 1)), task, tol=1e-9)
    assert solution.ok.all()
    for n in range(N):
        single = kinematics.assemble({k: float(v[n]) for k, v in task.items()}, start=home)
        np.testing.assert_allclose(solution.pose[n], single.pose, atol=1e-11)
        assert solution.residual[n] < 1e-10 * robot.length_scale


def test_predictor_is_exact_on_polynomials_and_keeps_quaternions_unit(pair) -> None:  # type: ignore[no-untyped-def]
    kinematics, batch = pair
    rng = np.random.default_rng(7)
    base = np.tile(kinematics.reference_q(), (4, 1))
    velocity = 0.05 * rng.normal(size=(4, batch.coupling.shape[1]))
    # Four equally spaced samples of a cubic in the step (positions; spheres turn along it).
    samples = [batch.integrate(base, velocity * t + 0.3 * velocity * t**3) for t in (3, 2, 1, 0)]
    spheres = [batch.idx_q[j] for j in range(1, batch.n) if batch.kind[j] == 3]
    for depth in (2, 3, 4):
        ahead = batch.extrapolate(*samples[:depth])
        for qi in spheres:
            np.testing.assert_allclose(np.linalg.norm(ahead[:, qi : qi + 4], axis=1), 1.0)
    exact = batch.integrate(base, velocity * 4 + 0.3 * velocity * 4**3)
    scalar = [k for k in range(base.shape[1]) if not any(qi <= k < qi + 4 for qi in spheres)]
    np.testing.assert_allclose(
        batch.extrapolate(*samples)[:, scalar], exact[:, scalar], atol=1e-12
    )
