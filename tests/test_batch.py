"""The batched kinematics (gcasing.kinematics.batch) on every robot: its Jacobian against central
differences, its solve against the per-pose assembly, its predictor on polynomials."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.batch import BatchKinematics
from gcasing.model.loader import load
from gcasing.model.robot import POSE_COORDINATES
from tests.robotfiles import ROBOT_FILES, ROBOT_IDS


@pytest.fixture(scope="module", params=ROBOT_FILES, ids=ROBOT_IDS)
def pair(request: pytest.FixtureRequest) -> tuple[Kinematics, BatchKinematics]:
    kinematics = Kinematics(load(request.param))
    return kinematics, BatchKinematics(kinematics)


def _random_states(
    kinematics: Kinematics, rng: np.random.Generator, n: int
) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """``n`` random configurations (0.1 from the reference), poses (0.01 from home) and
    the robot's free pose coordinates."""
    robot = kinematics.robot
    Q = np.array(
        [
            kinematics._integrate(
                kinematics.reference_q(), 0.1 * rng.normal(size=kinematics.n_coordinates)
            )
            for _ in range(n)
        ]
    )
    poses = robot.home + 0.01 * rng.normal(size=(n, 6))
    free = [k for k, name in enumerate(POSE_COORDINATES) if name not in robot.task]
    return Q, poses, free


def test_jacobian_matches_central_differences(pair) -> None:  # type: ignore[no-untyped-def]
    """The closure Jacobian's joint columns (world angular velocities in the rotation rows)
    and its analytic pose columns (SO(3) Jacobians) against central differences of the
    residual.
    (The tree's residual and screws are checked against Pinocchio in
    test_tree_vs_pinocchio.py.)"""
    kinematics, batch = pair
    robot = kinematics.robot
    Q, poses, free = _random_states(kinematics, np.random.default_rng(4), 3)
    Jq, Jx = batch._jacobian(Q, poses, free)
    # The joint rows of a rotation residual phi = log(E) are the world angular velocity w;
    # the residual moves by Jlog3(E) E^T w (E turned on the left), Pinocchio's Jlog3.
    r = batch.residual(Q, poses)
    moved_by = np.broadcast_to(np.eye(r.shape[1]), (3, r.shape[1], r.shape[1])).copy()
    row = 0
    for tip in batch.tree.tips:
        row += 3
        if not tip.spherical:
            for n in range(3):
                E = pin.exp3(r[n, row : row + 3])
                moved_by[n, row : row + 3, row : row + 3] = pin.Jlog3(E) @ E.T
            row += 3
    h = 1e-6
    for c in range(kinematics.n_coordinates):
        e = np.zeros((3, kinematics.n_coordinates))
        e[:, c] = h
        plus = batch.residual(batch.integrate(Q, e), poses)
        minus = batch.residual(batch.integrate(Q, -e), poses)
        np.testing.assert_allclose(
            np.einsum("nij,nj->ni", moved_by, Jq[:, :, c]), (plus - minus) / (2 * h), atol=1e-8
        )
    for c, k in enumerate(free):
        step = h * (robot.length_scale if k < 3 else 1.0)
        moved = poses.copy()
        moved[:, k] += step
        plus = batch.residual(Q, moved)
        moved[:, k] -= 2 * step
        minus = batch.residual(Q, moved)
        np.testing.assert_allclose(Jx[:, :, c], (plus - minus) / (2 * step), atol=1e-8)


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
    spheres = [int(block[0]) for block in batch.tree.sphere_q]
    for depth in (2, 3, 4):
        ahead = batch.extrapolate(*samples[:depth])
        for qi in spheres:
            np.testing.assert_allclose(np.linalg.norm(ahead[:, qi : qi + 4], axis=1), 1.0)
    exact = batch.integrate(base, velocity * 4 + 0.3 * velocity * 4**3)
    scalar = [k for k in range(base.shape[1]) if not any(qi <= k < qi + 4 for qi in spheres)]
    np.testing.assert_allclose(
        batch.extrapolate(*samples)[:, scalar], exact[:, scalar], atol=1e-12
    )


def test_large_stacks_are_evaluated_in_chunks_with_the_same_results(
    pair,  # type: ignore[no-untyped-def]
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Stacks beyond ``gcasing.kinematics.tree.CHUNK`` poses are cut and joined: every row
    equals the pose evaluated alone (residual, both Jacobian parts, every chain's screws)."""
    from gcasing.kinematics import tree

    kinematics, batch = pair
    Q, poses, free = _random_states(kinematics, np.random.default_rng(9), 5)
    monkeypatch.setattr(tree, "CHUNK", 2)
    residual, (Jq, Jx), screws = (
        batch.residual(Q, poses),
        batch._jacobian(Q, poses, free),
        batch.screws(Q, poses),
    )
    assert residual.shape[0] == Jq.shape[0] == Jx.shape[0] == screws[0].shape[0] == 5
    for n in range(5):
        one = slice(n, n + 1)
        np.testing.assert_allclose(residual[n], batch.residual(Q[one], poses[one])[0], atol=1e-14)
        Jq1, Jx1 = batch._jacobian(Q[one], poses[one], free)
        np.testing.assert_allclose(Jq[n], Jq1[0], atol=1e-14)
        np.testing.assert_allclose(Jx[n], Jx1[0], atol=1e-14)
        for rows, alone in zip(screws, batch.screws(Q[one], poses[one]), strict=True):
            np.testing.assert_allclose(rows[n], alone[0], atol=1e-14)


def test_placements_given_give_what_placements_computed_afresh_give(
    pair,  # type: ignore[no-untyped-def]
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Residual and screws from placements computed once for a stack (as the closed
    forms' solve keeps them, BatchSolution.placements) are, bit for bit, those the tree
    computes afresh: for the whole stack, for a sub-stack (placements_at), across chunks."""
    from gcasing.kinematics import tree

    kinematics, batch = pair
    Q, poses, _ = _random_states(kinematics, np.random.default_rng(10), 5)
    monkeypatch.setattr(tree, "CHUNK", 2)
    placements = batch.tree.placements(Q)
    np.testing.assert_array_equal(
        batch.tree.residual(Q, poses, placements), batch.residual(Q, poses)
    )
    for rows in (np.array([True, False, True, True, False]), np.array([4, 1])):
        sub = tree.placements_at(placements, rows)
        given = batch.screws(Q[rows], poses[rows], sub)
        for ours, fresh in zip(given, batch.screws(Q[rows], poses[rows]), strict=True):
            np.testing.assert_array_equal(ours, fresh)


def test_closed_form_verdicts_take_the_placements_of_the_residual_check(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A batch of 3-UPU poses (closed-form legs) in the scan: the tree's placements are
    computed once, by the closed form's residual check, and the verdict columns from them
    equal those from placements computed afresh."""
    from gcasing.engine.scan import BatchEvaluator
    from gcasing.kinematics import tree as tree_module
    from tests.robotfiles import ROBOTS_DIR

    evaluator = BatchEvaluator(load(ROBOTS_DIR / "3-upu.yaml"), engine="numpy")  # its closure
    robot = evaluator.robot
    home = evaluator.home.assembly
    assert home is not None and evaluator.kinematics.legs is not None
    N = 40
    rng = np.random.default_rng(12)
    task = {
        name: value + 0.02 * robot.length_scale * rng.uniform(-1, 1, N)
        for name, value in robot.home_task().items()
    }
    monkeypatch.setattr(tree_module, "CHUNK", 16)  # the given placements cut in chunks too
    tree = evaluator.batch.tree
    original = tree.placements
    calls: list[int] = []

    def counted(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        calls.append(len(q))
        return original(q)

    monkeypatch.setattr(tree, "placements", counted)
    q, pose, ok, values = evaluator._solve_part(
        np.tile(home.q, (N, 1)), np.tile(home.pose, (N, 1)), task
    )
    assert ok.all() and calls == [N]
    fresh = evaluator._verdicts(q, pose)
    assert calls == [N, 16, 16, 8]  # screws computed their own placements, chunk by chunk
    assert values["regular"].sum() >= N // 2
    for key, column in fresh.items():
        if key != "regular":  # (the solve's ``regular`` also asks for a tight residual)
            np.testing.assert_array_equal(values[key], column, err_msg=key)
