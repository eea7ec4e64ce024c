"""gcasing's numpy kinematic tree (gcasing.kinematics.tree) against Pinocchio
(tests/pin_reference.py).

For every bundled robot, at random dimensions (parameter overrides), after a random
rigid motion of the whole description (a turned reference), and for a variant with
C and H joints, at random configurations (random joint values, random unit
quaternions) and platform poses: every tip frame placement, the tip frames'
LOCAL_WORLD_ALIGNED Jacobians with the coupling, ``integrate``, ``difference``,
``neutral``, joint values, the closure residual and the joint screws agree with
Pinocchio's to 1e-12.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.rotations import log3
from gcasing.kinematics.tree import PRISMATIC, SPHERICAL, Tree
from gcasing.model.loader import load
from gcasing.model.robot import Robot
from tests.pin_reference import PinReference
from tests.randomgeom import random_rotation
from tests.robotfiles import (
    ROBOT_FILES,
    ROBOT_IDS,
    ROBOTS_DIR,
    has_urdf_legs,
    load_description,
    moved_description,
    read_description,
)

TOL = 1e-12
N = 4  # configurations per stack


def _overrides(path: Path, rng: np.random.Generator) -> dict[str, float]:
    """Every parameter of ``path`` scaled by a random factor in [0.9, 1.1]."""
    parameters = yaml.safe_load(path.read_text()).get("parameters") or {}
    return {name: float(p["value"]) * rng.uniform(0.9, 1.1) for name, p in parameters.items()}


def _variants() -> list[tuple[str, Robot]]:
    rng = np.random.default_rng(20261216)
    out = []
    for path, name in zip(ROBOT_FILES, ROBOT_IDS, strict=True):
        out.append((name, load(path)))
        overrides = _overrides(path, rng)
        if overrides:
            out.append((f"{name}-dimensions", load(path, overrides=overrides)))
        data = read_description(path)
        if not has_urdf_legs(data):
            moved = moved_description(data, random_rotation(rng), rng.normal(size=3))
            out.append((f"{name}-moved", load_description(moved, path)))
    data = read_description(ROBOTS_DIR / "3-upu.yaml")
    data["legs"][0]["joints"][1]["type"] = "C"
    data["legs"][1]["joints"][1].update(type="H", pitch=0.02)
    out.append(("3-ucu-uhu-upu", load_description(data, ROBOTS_DIR / "3-upu.yaml")))
    return out


VARIANTS = _variants()


@pytest.fixture(scope="module", params=[v[1] for v in VARIANTS], ids=[v[0] for v in VARIANTS])
def pair(request: pytest.FixtureRequest) -> tuple[Tree, PinReference]:
    return Tree(request.param), PinReference(request.param)


def _random_q(reference: PinReference, rng: np.random.Generator) -> np.ndarray:
    """Random joint values (0.5 rad or 0.2 length scales) and random unit quaternions
    (rotations by up to 2.5 rad: Pinocchio's log3 loses digits nearer π, test_log3)."""
    model = reference.model
    q = np.asarray(pin.neutral(model), dtype=float).copy()
    for joint in model.joints[1:]:
        if joint.nq == 4:
            axis = rng.normal(size=3)
            angle = rng.uniform(0.0, 2.5)
            q[joint.idx_q : joint.idx_q + 4] = np.r_[
                np.sin(angle / 2) * axis / np.linalg.norm(axis), np.cos(angle / 2)
            ]
        else:
            q[joint.idx_q] = rng.normal() * (
                0.5 if "Prismatic" not in joint.shortname() else 0.2 * reference.robot.length_scale
            )
    return q


def _stack(
    tree: Tree, reference: PinReference, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    Q = np.array([_random_q(reference, rng) for _ in range(N)])
    scale = tree.robot.length_scale
    poses = (
        tree.robot.home
        + np.c_[0.05 * scale * rng.normal(size=(N, 3)), 0.1 * rng.normal(size=(N, 3))]
    )
    V = rng.normal(size=(N, tree.n_coordinates))
    return Q, poses, V


def test_layout_matches_pinocchio(pair: tuple[Tree, PinReference]) -> None:
    tree, reference = pair
    model = reference.model
    assert (tree.nq, tree.nv, tree.n) == (model.nq, model.nv, model.njoints)
    assert tree.names == [str(n) for n in model.names]
    assert tree.parent == [int(p) for p in model.parents]
    assert tree.idx_q[1:] == [int(j.idx_q) for j in model.joints[1:]]
    assert tree.idx_v[1:] == [int(j.idx_v) for j in model.joints[1:]]
    np.testing.assert_array_equal(tree.coupling, reference.coupling)
    np.testing.assert_array_equal(tree.neutral(), pin.neutral(model))
    assert [(t.leg, t.branch) for t in tree.tips] == [(t.leg, t.branch) for t in reference.tips]


def test_frames_and_jacobians_match_pinocchio(pair: tuple[Tree, PinReference]) -> None:
    """Tip frames, and the residual's joint Jacobian against Pinocchio's tip frame
    Jacobians (LOCAL_WORLD_ALIGNED, with the coupling): per tip, its position rows (over
    the length scale), then its rotation rows unless it ends in a sphere, turned by the
    platform's rotation (Pinocchio's rpyToMatrix) for a leg on the platform."""
    tree, reference = pair
    Q, poses, _ = _stack(tree, reference, 1)
    positions, frame_rotations = tree.frames(*tree.placements(Q))
    joint_part, _ = tree.jacobian(Q, poses, [])
    for n, q in enumerate(Q):
        expected = reference.frames(q)
        pin_jacobians = reference.frame_jacobians(q)
        turn = pin.rpy.rpyToMatrix(*poses[n, 3:])
        rows = []
        for k, (pin_pos, pin_rot) in enumerate(expected):
            np.testing.assert_allclose(positions[n, k], pin_pos, atol=TOL * tree.scale)
            np.testing.assert_allclose(frame_rotations[n, k], pin_rot, atol=TOL)
            J = pin_jacobians[k] @ reference.coupling  # (linear; angular)
            if tree.tips[k].mount == "platform":
                J = np.vstack([turn @ J[:3], turn @ J[3:]])
            rows.append(J[:3] / tree.scale)
            if not tree.tips[k].spherical:
                rows.append(J[3:])
        np.testing.assert_allclose(joint_part[n], np.vstack(rows), atol=TOL)


def test_integrate_difference_and_joint_values_match_pinocchio(
    pair: tuple[Tree, PinReference],
) -> None:
    tree, reference = pair
    model = reference.model
    Q, _, V = _stack(tree, reference, 2)
    moved = tree.integrate(Q, 0.3 * V)
    back = tree.difference(Q, moved)
    other, _, _ = _stack(tree, reference, 3)
    apart = tree.difference(Q, other)
    values = tree.joint_values(Q)
    for n, q in enumerate(Q):
        expected = pin.integrate(model, q, reference.coupling @ (0.3 * V[n]))
        np.testing.assert_allclose(moved[n], expected, atol=TOL)
        np.testing.assert_allclose(back[n], pin.difference(model, q, expected), atol=TOL)
        np.testing.assert_allclose(apart[n], pin.difference(model, q, other[n]), atol=TOL)
        for (joint, _, q_index, _), value in zip(reference.joint_v, values, strict=True):
            if joint.type.value in ("S", "SS"):
                rotation = pin.Quaternion(q[q_index]).matrix()
                np.testing.assert_allclose(value[n], pin.log3(rotation), atol=TOL)
            else:
                np.testing.assert_allclose(value[n], q[q_index][: joint.coordinates], atol=0)


def test_residual_and_screws_match_pinocchio(pair: tuple[Tree, PinReference]) -> None:
    tree, reference = pair
    Q, poses, _ = _stack(tree, reference, 4)
    residual = tree.residual(Q, poses)
    screws = tree.screws(Q, poses)
    for n, (q, pose) in enumerate(zip(Q, poses, strict=True)):
        np.testing.assert_allclose(residual[n], reference.residual(q, pose), atol=TOL)
        for ours, theirs in zip(screws, reference.screws(q, pose), strict=True):
            np.testing.assert_allclose(ours[n], theirs, atol=TOL * max(1.0, tree.scale))


def test_per_pose_kinematics_is_the_tree_on_stacks_of_one() -> None:
    """Kinematics (per pose) against Pinocchio at a reachable pose: its screws chain by
    chain and joint by joint, its tip placements, residual and joint values."""
    robot = load(ROBOTS_DIR / "gough-stewart.yaml", overrides={"rb": 0.55, "ap": 12.0})
    kinematics = Kinematics(robot)
    reference = PinReference(robot)
    assembly = kinematics.assemble({"x": 0.02, "y": -0.01, "z": 0.52, "rx": 0.05, "rz": 0.1})
    assert assembly.ok
    q, pose = assembly.q, assembly.pose
    np.testing.assert_allclose(kinematics.residual(q, pose), reference.residual(q, pose), atol=TOL)
    for chain, theirs in zip(assembly.chains, reference.screws(q, pose), strict=True):
        np.testing.assert_allclose(chain.stacked(), theirs, atol=TOL)
        rows = 0
        for joint in chain.joints[:-1]:  # the last is the spherical end
            assert joint.screws.shape[0] == len(reference.columns[joint.joint])
            rows += joint.screws.shape[0]
        assert chain.joints[-1].joint.endswith(":end") and rows + 3 == theirs.shape[0]
    for (pos, _), (pin_pos, _) in zip(
        kinematics.tip_placements(q, pose), reference.frames(q), strict=True
    ):
        np.testing.assert_allclose(pos, pin_pos, atol=TOL)  # base legs: the world frame


def test_a_mutated_axis_is_caught(pair: tuple[Tree, PinReference]) -> None:
    """The comparison has teeth: the first joint axis reversed in the tree moves a tip frame."""
    tree, reference = pair
    j = next(j for j in range(1, tree.n) if tree.kind[j] != SPHERICAL)
    q = _stack(tree, reference, 5)[0][:1]
    q[0, tree.idx_q[j]] = 0.7 if tree.kind[j] != PRISMATIC else 0.2 * tree.scale
    saved = tree.axis[j].copy()
    tree.axis[j] = -saved
    try:
        positions, rotations = tree.frames(*tree.placements(q))
    finally:
        tree.axis[j] = saved
    gap = max(
        max(
            float(np.abs(positions[0, k] - pin_pos).max()) / tree.scale,
            float(np.abs(rotations[0, k] - pin_rot).max()),
        )
        for k, (pin_pos, pin_rot) in enumerate(reference.frames(q[0]))
    )
    assert gap > 0.1


def test_log3_inverts_exp3_at_every_angle() -> None:
    """Rotation vectors of random rotations, including angles within 1e-9 of π and of 0:
    exp3 of the result gives the rotation back to rounding (Pinocchio's log3 loses
    digits near π, so it is compared only below 3 rad)."""
    rng = np.random.default_rng(11)
    axes = rng.normal(size=(400, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.r_[
        rng.uniform(0, np.pi, 380), np.pi - np.logspace(-9, -1, 10), np.logspace(-9, -1, 10)
    ]
    rotations = np.array([pin.exp3(a * u) for a, u in zip(angles, axes, strict=True)])
    vectors = log3(rotations)
    for vector, rotation, angle in zip(vectors, rotations, angles, strict=True):
        np.testing.assert_allclose(pin.exp3(vector), rotation, atol=1e-15 * 4)
        assert np.linalg.norm(vector) <= np.pi + 1e-15
        if angle < 3.0:
            np.testing.assert_allclose(vector, pin.log3(rotation), atol=TOL)
