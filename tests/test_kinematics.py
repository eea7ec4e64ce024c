"""Tests of gcasing.kinematics.assembly: assembly, forward kinematics, joint screws, invariance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gcasing.kinematics.assembled import Assembly, PoseError
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import load
from gcasing.model.robot import POSE_COORDINATES, Robot
from gcasing.screws import adjoint_from_transform, rank
from tests.randomgeom import random_rotation
from tests.robotfiles import (
    ROBOT_FILES,
    ROBOT_IDS,
    has_urdf_legs,
    load_description,
    moved_description,
    read_description,
    scaled_description,
)

METRES = {"m": 1.0, "mm": 1e-3}


def workspace_path(robot: Robot, steps: int = 6) -> list[dict[str, float]]:
    """Task poses on a short path from home: ±4 % of the length scale, ±0.04 rad."""
    home = robot.home_task()
    poses = []
    for s in np.linspace(0.0, 1.0, steps):
        pose = {}
        for k, name in enumerate(robot.task):
            amplitude = 0.04 * (robot.length_scale if name in ("x", "y", "z") else 1.0)
            pose[name] = home[name] + amplitude * np.sin(2.5 * s + k)
        poses.append(pose)
    return poses


@pytest.fixture(scope="module", params=ROBOT_FILES, ids=ROBOT_IDS)
def kinematics(request: pytest.FixtureRequest) -> Kinematics:
    return Kinematics(load(request.param))


def test_home_pose_assembles(kinematics: Kinematics) -> None:
    robot = kinematics.robot
    home = kinematics.assemble(robot.home_task())
    assert home.status == "assembled", home.message
    assert home.residual * METRES[robot.units] < 1e-10
    np.testing.assert_allclose(
        [home.pose[POSE_COORDINATES.index(n)] for n in robot.task],
        [robot.home_task()[n] for n in robot.task],
    )


def test_workspace_path_assembles_by_continuation(kinematics: Kinematics) -> None:
    robot = kinematics.robot
    previous: Assembly | None = None
    for task in workspace_path(robot):
        result = kinematics.assemble(task, start=previous)
        assert result.status == "assembled", (task, result.message)
        assert result.residual * METRES[robot.units] < 1e-10
        for name, value in task.items():
            assert result.pose[POSE_COORDINATES.index(name)] == pytest.approx(value, abs=1e-12)
        previous = result


def test_forward_kinematics_recovers_the_pose(kinematics: Kinematics) -> None:
    robot = kinematics.robot
    # Every actuated joint of the reference robots has one coordinate (a scalar input).
    assert all(j.coordinates == 1 for j in robot.actuated_joints())
    target = kinematics.assemble(workspace_path(robot)[2])
    assert target.ok
    inputs = {j.name: target.joint_values[j.name][0] for j in robot.actuated_joints()}
    result = kinematics.assemble_actuators(inputs, start=kinematics.assemble(robot.home_task()))
    assert result.status == "assembled", result.message
    np.testing.assert_allclose(result.pose, target.pose, atol=1e-9 * robot.length_scale)


def finite_difference_screw(
    kinematics: Kinematics, result: Assembly, tip_index: int, column: int, step: float = 1e-6
) -> np.ndarray:
    """Twist of a branch's end frame when one joint coordinate moves, by central differences."""
    placements = []
    for sign in (+1.0, -1.0):
        v = np.zeros(kinematics.n_coordinates)
        v[column] = sign * step
        q = kinematics._integrate(result.q, v)
        placements.append(kinematics.tip_placements(q, result.pose)[tip_index])
    (p_plus, R_plus), (p_minus, R_minus) = placements
    omega_matrix = (R_plus - R_minus) @ placements[0][1].T / (2 * step)
    omega = np.array([omega_matrix[2, 1], omega_matrix[0, 2], omega_matrix[1, 0]])
    p_dot = (p_plus - p_minus) / (2 * step)
    p = (p_plus + p_minus) / 2
    return np.concatenate([omega, p_dot - np.cross(omega, p)])  # (ω; velocity at the origin)


def test_joint_screws_match_finite_differences_of_frame_placements(
    kinematics: Kinematics,
) -> None:
    robot = kinematics.robot
    result = kinematics.assemble(workspace_path(robot)[3])
    assert result.ok
    scale = robot.length_scale
    for tip_index, (tip, chain) in enumerate(zip(kinematics.tips, result.chains, strict=True)):
        for pj, screws in zip(tip.joints, chain.joints, strict=False):
            assert pj.joint.name == screws.joint
            for row, column in enumerate(pj.columns):
                expected = finite_difference_screw(kinematics, result, tip_index, column)
                error = (
                    np.abs(screws.screws[row] - expected) * np.r_[np.ones(3), np.ones(3) / scale]
                )
                assert np.max(error) < 1e-6, (chain.branch, screws.joint, row)


def test_every_chain_has_the_rank_of_its_joints(kinematics: Kinematics) -> None:
    robot = kinematics.robot
    result = kinematics.assemble(robot.home_task())
    for chain in result.chains:
        n = sum(j.screws.shape[0] for j in chain.joints)
        rods = sum(1 for j in chain.joints if j.type == "SS")
        expected = min(6, n - rods)  # an SS rod's spin about itself is idle
        assert rank(chain.stacked(), length_scale=robot.length_scale) == expected, chain.branch


@pytest.mark.parametrize("path", ROBOT_FILES, ids=ROBOT_IDS)
def test_assembly_is_invariant_under_a_rigid_motion(path: Path) -> None:
    data = read_description(path)
    robot = load(path)
    rng = np.random.default_rng(11)
    R, t = random_rotation(rng), rng.normal(size=3) * robot.length_scale
    moved = load_description(moved_description(data, R, t), path)
    original, transformed = Kinematics(robot), Kinematics(moved)
    task = workspace_path(robot)[4]
    a = original.assemble(task)
    if set(robot.task) != {"x", "y", "z"} and set(robot.task) != set(POSE_COORDINATES):
        # Mixed task coordinates (z, rx, ry ...) are tied to the world axes: compare the
        # assembly found from the moved forward kinematics instead.
        inputs = {j.name: a.joint_values[j.name][0] for j in robot.actuated_joints()}
        b = transformed.assemble_actuators(inputs, start=transformed.assemble())
    elif set(robot.task) == {"x", "y", "z"}:
        position = R @ np.array([task["x"], task["y"], task["z"]]) + t
        b = transformed.assemble(dict(zip(("x", "y", "z"), position, strict=True)))
    else:
        pose = np.array([a.pose[POSE_COORDINATES.index(n)] for n in POSE_COORDINATES])
        from gcasing.model.robot import rotation_from_pose
        from tests.robotfiles import euler_zyx_from_rotation

        rx, ry, rz = euler_zyx_from_rotation(R @ rotation_from_pose(pose))
        position = R @ pose[:3] + t
        b = transformed.assemble(dict(zip(POSE_COORDINATES, [*position, rx, ry, rz], strict=True)))
    assert a.ok and b.ok, (a.message, b.message)
    # Joint values agree, except for spheres, whose coordinates are fixed to world axes
    # (and an SS rod's idle spin, which depends on the solver's path).
    spherical = {pj.joint.name for pj in original.joints if pj.joint.type.value in ("S", "SS")}
    for name, values in a.joint_values.items():
        if name not in spherical:
            np.testing.assert_allclose(b.joint_values[name], values, atol=1e-8, err_msg=name)
    adjoint = adjoint_from_transform(R, t)
    for chain_a, chain_b in zip(a.chains, b.chains, strict=True):
        for joint_a, joint_b in zip(chain_a.joints, chain_b.joints, strict=True):
            moved_rows = joint_a.screws @ adjoint.T
            if joint_a.type in ("S", "SS"):
                # Same screw system: stacking both keeps the rank.
                both = np.vstack([moved_rows, joint_b.screws])
                assert rank(both, length_scale=robot.length_scale) == rank(
                    moved_rows, length_scale=robot.length_scale
                ), joint_a.joint
            else:
                np.testing.assert_allclose(
                    joint_b.screws, moved_rows, atol=1e-8 * robot.length_scale
                )


NATIVE_FILES = [p for p in ROBOT_FILES if not has_urdf_legs(read_description(p))]


@pytest.mark.parametrize("path", NATIVE_FILES, ids=[p.stem for p in NATIVE_FILES])
def test_assembly_is_invariant_under_a_change_of_units(path: Path) -> None:
    # A URDF leg cannot be rescaled by editing the description (its lengths live in the
    # URDF file, converted to the description's unit on load), so only native files are.
    data = read_description(path)
    robot = load(path)
    in_mm = load_description(scaled_description(data, 1000.0, "mm"), path)
    assert in_mm.length_scale == pytest.approx(1000.0 * robot.length_scale)
    task = workspace_path(robot)[4]
    task_mm = {n: v * 1000.0 if n in ("x", "y", "z") else v for n, v in task.items()}
    a, b = Kinematics(robot).assemble(task), Kinematics(in_mm).assemble(task_mm)
    assert a.ok and b.ok
    assert b.residual * 1e-3 < 1e-10
    for pj in Kinematics(robot).joints:
        factor = np.array([1000.0 if c else 1.0 for c in _translational(pj.joint.type.value)])
        np.testing.assert_allclose(
            b.joint_values[pj.joint.name],
            factor[: len(a.joint_values[pj.joint.name])] * a.joint_values[pj.joint.name],
            rtol=1e-7,
            atol=1e-9,
        )
    for chain_a, chain_b in zip(a.chains, b.chains, strict=True):
        for joint_a, joint_b in zip(chain_a.joints, chain_b.joints, strict=True):
            # A translation twist [0; u] (P, and C's second row) is per unit of its own
            # coordinate, which is rescaled too; every other twist's moment is a length
            # (x 1000), the parallelogram's [0; u x t] included.
            expected = joint_a.screws.copy()
            lengths = {"P": [], "C": [0]}.get(joint_a.type, list(range(len(expected))))
            expected[lengths, 3:] *= 1000.0
            np.testing.assert_allclose(joint_b.screws, expected, atol=1e-6, err_msg=joint_a.joint)


def _translational(kind: str) -> list[bool]:
    """Which coordinates of a joint type are lengths."""
    return {"P": [True], "C": [False, True]}.get(kind, [False, False, False])


def test_unreachable_pose_is_a_status_not_an_exception() -> None:
    robot = load(Path(__file__).resolve().parent.parent / "robots" / "3-upu.yaml")
    kinematics = Kinematics(robot)
    # Leg lengths that violate the triangle inequality between two legs' base and
    # platform joints cannot close, whatever the pose: the solver says so.
    unreachable = kinematics.assemble_actuators({"P1": -0.5, "P2": 0.6, "P3": 0.6})
    assert unreachable.status == "unreachable"
    assert "closure residual" in unreachable.message
    assert unreachable.chains == ()


def test_pose_errors_name_the_bad_coordinate() -> None:
    robot = load(Path(__file__).resolve().parent.parent / "robots" / "3-upu.yaml")
    kinematics = Kinematics(robot)
    with pytest.raises(PoseError, match=r"unknown task coordinate 'rz' \(task coordinates: x"):
        kinematics.assemble({"rz": 0.1})
    with pytest.raises(PoseError, match=r"task coordinate z must be finite"):
        kinematics.assemble({"z": float("nan")})
    with pytest.raises(PoseError, match=r"'U1b' is not an actuated joint"):
        kinematics.assemble_actuators({"U1b": 0.1})
    with pytest.raises(PoseError, match=r"no value for actuated joint 'P2'"):
        kinematics.assemble_actuators({"P1": 0.1})
