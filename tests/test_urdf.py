"""Legs from URDF files: gcasing.model.urdf through the loader, the Solo-12 stance, round trips."""

from __future__ import annotations

import copy
import logging
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from gcasing.errors import (
    BranchError,
    BrokenReferenceError,
    DescriptionError,
    InvalidValueError,
    UnsupportedJointError,
    URDFChainError,
)
from gcasing.kinematics.assembled import Assembly, ChainScrews
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import load, load_text
from gcasing.model.robot import JointType, Robot, rotation_from_pose

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
SOLO = ROOT / "robots" / "solo12-stance.yaml"
SOLO_URDF = "example-robot-data:solo_description/robots/solo12.urdf"
INLINE = str(DATA / "inline.yaml")  # the name given to descriptions built in the tests


def describe(urdf: dict[str, Any], *, units: str = "m", **leg: Any) -> str:
    """YAML text of a one-leg robot whose leg comes from ``urdf``."""
    poses: dict[str, Any] = {k: leg.pop(k) for k in ("home", "reference") if k in leg}
    document: dict[str, Any] = {
        "gcasing": 1,
        "name": "one URDF leg",
        "source": "tests/test_urdf.py",
        "units": units,
        "task": ["x", "y", "z", "rx", "ry", "rz"],
        **poses,
        "legs": [{"name": "L1", **leg, "urdf": urdf}],
    }
    return yaml.safe_dump(document, sort_keys=False)


def load_leg(urdf: dict[str, Any], **leg: Any) -> Robot:
    return load_text(describe(urdf, **leg), file=INLINE, base_dir=DATA)


def chain(tip: str = "tip", **extra: Any) -> dict[str, Any]:
    """A ``urdf`` block on tests/data/urdf/chain.urdf."""
    return {"file": "urdf/chain.urdf", "base_link": "base", "tip_link": tip, **extra}


def without_merges(path: Path) -> Robot:
    """The robot of ``path`` with every ``merge`` of its URDF legs removed."""
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    for leg in data["legs"]:
        leg.get("urdf", {}).pop("merge", None)
    return load_text(yaml.safe_dump(data), file=str(path), base_dir=path.parent)


def with_solo_hips_merged() -> Robot:
    """Solo-12 with each leg's HAA and HFE merged into one U joint."""
    data = yaml.safe_load(SOLO.read_text(encoding="utf-8"))
    for leg in data["legs"]:
        name = leg["name"]
        leg["urdf"]["actuated"] = [f"{name}_KFE"]
        leg["urdf"]["merge"] = [
            {"name": f"{name}_hip", "type": "U", "joints": [f"{name}_HAA", f"{name}_HFE"]}
        ]
    return load_text(yaml.safe_dump(data), file=str(SOLO), base_dir=SOLO.parent)


def rank(rows: np.ndarray, tol: float = 1e-9) -> int:
    singular = np.linalg.svd(rows, compute_uv=False)
    return int(np.sum(singular > tol * max(1.0, float(singular[0]))))


def assert_same_span(a: np.ndarray, b: np.ndarray) -> None:
    assert rank(a) == rank(b) == rank(np.vstack([a, b]))


def assert_rows_equal_up_to_sign(a: np.ndarray, b: np.ndarray, tol: float) -> None:
    assert a.shape == b.shape
    for row_a, row_b in zip(a, b, strict=True):
        error = min(np.max(np.abs(row_a - row_b)), np.max(np.abs(row_a + row_b)))
        assert error <= tol, (row_a, row_b)


def joint_rows(chain_screws: ChainScrews) -> np.ndarray:
    """Screws of a chain's joints, without the spherical end's three."""
    return np.vstack([j.screws for j in chain_screws.joints if not j.joint.endswith(":end")])


def assembled(robot: Robot, **change: float) -> Assembly:
    task = robot.home_task()
    task.update(change)
    result = Kinematics(robot).assemble(task)
    assert result.status == "assembled", result.message
    assert result.residual < 1e-10
    return result


# --- Solo-12 -----------------------------------------------------------------------------


def test_solo12_legs_are_urdf_chains_with_twelve_motors() -> None:
    robot = load(SOLO)
    assert [leg.name for leg in robot.legs] == ["FL", "FR", "HL", "HR"]
    assert [j.name for j in robot.actuated_joints()] == [
        f"{leg}_{motor}" for leg in ("FL", "FR", "HL", "HR") for motor in ("HAA", "HFE", "KFE")
    ]
    for leg in robot.legs:
        assert leg.mount == "platform"
        assert [j.type for j in leg.joints] == [JointType.R] * 3
        (branch,) = leg.branches
        assert branch.name == leg.name and branch.spherical_end
        # The home height puts every foot on the ground (z = 0), 0.1946 m ahead/behind.
        assert abs(branch.attachment[2]) < 1e-15
        assert abs(abs(branch.attachment[0]) - 0.1946) < 1e-15
    assert robot.task == ("x", "y", "z", "rx", "ry", "rz")
    np.testing.assert_array_equal(robot.home, robot.reference)


def test_solo12_geometry_matches_pinocchio_urdf_parser() -> None:
    """Joint frames at the SRDF standing posture, from Pinocchio's own URDF parser."""
    import pinocchio as pin

    from gcasing.model.urdf import _example_robot_data_dir

    robots = _example_robot_data_dir()
    assert robots is not None
    model = pin.buildModelFromUrdf(str(robots / "solo_description/robots/solo12.urdf"))
    pin.loadReferenceConfigurations(model, str(robots / "solo_description/srdf/solo.srdf"), False)
    q = model.referenceConfigurations["standing"]
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    robot = load(SOLO)
    described = yaml.safe_load(SOLO.read_text(encoding="utf-8"))
    for leg, raw in zip(robot.legs, described["legs"], strict=True):
        for joint in leg.joints:
            pin_joint = model.joints[model.getJointId(joint.name)]
            assert raw["urdf"]["configuration"][joint.name] == q[pin_joint.idx_q]
            placement = data.oMi[model.getJointId(joint.name)]
            local = np.eye(3)[0 if pin_joint.shortname() == "JointModelRX" else 1]
            np.testing.assert_allclose(joint.point, placement.translation, atol=1e-12)
            np.testing.assert_allclose(joint.axes[0], placement.rotation @ local, atol=1e-12)
        foot = data.oMf[model.getFrameId(f"{leg.name}_FOOT")].translation
        np.testing.assert_allclose(leg.branches[0].attachment, foot + robot.home[:3], atol=1e-12)


def test_solo12_assembles_at_home() -> None:
    robot = load(SOLO)
    home = assembled(robot)
    assert home.iterations == 0
    assert [c.leg for c in home.chains] == ["FL", "FR", "HL", "HR"]
    for chain_screws in home.chains:
        assert chain_screws.stacked().shape == (6, 6)  # 3 motors + the foot's sphere


@pytest.mark.parametrize(
    "change",
    [
        {"x": 0.03},
        {"y": -0.03},
        {"z": 0.19},
        {"z": 0.24},
        {"rx": 0.05},
        {"ry": -0.06},
        {"rz": 0.07},
        {"x": 0.02, "y": 0.01, "z": 0.2, "rx": 0.03, "ry": 0.04, "rz": -0.05},
    ],
)
def test_solo12_assembles_near_home(change: dict[str, float]) -> None:
    robot = load(SOLO)
    result = assembled(robot, **change)
    kinematics = Kinematics(robot)
    feet = [pos for pos, _ in kinematics.tip_placements(result.q, result.pose)]
    for foot, leg in zip(feet, robot.legs, strict=True):
        np.testing.assert_allclose(foot, leg.branches[0].attachment, atol=1e-10)


def test_solo12_hips_merge_into_u_joints_with_the_same_screws() -> None:
    robot, merged = load(SOLO), with_solo_hips_merged()
    for leg, joined_leg in zip(robot.legs, merged.legs, strict=True):
        hip = joined_leg.joints[0]
        assert hip.type is JointType.U and not hip.actuated
        # HFE's axis meets HAA's at the HAA joint's origin.
        np.testing.assert_allclose(hip.point, leg.joints[0].point, atol=1e-15)
        np.testing.assert_allclose(hip.axes, np.vstack([j.axes for j in leg.joints[:2]]))
    change = {"x": 0.02, "z": 0.2, "rx": 0.04, "ry": -0.03}
    for plain, joined in zip(
        assembled(robot, **change).chains, assembled(merged, **change).chains, strict=True
    ):
        assert_same_span(joint_rows(plain), joint_rows(joined))
        assert_rows_equal_up_to_sign(joint_rows(plain), joint_rows(joined), 1e-9)


# --- round trip: the same legs in YAML and in URDF ---------------------------------------


@pytest.mark.parametrize("change", [{}, {"x": 0.02, "y": -0.01, "z": 0.33}])
def test_round_trip_yaml_and_urdf_legs_give_the_same_screws(change: dict[str, float]) -> None:
    from_urdf = load(DATA / "upu-urdf.yaml")
    from_yaml = load(DATA / "upu-yaml.yaml")
    urdf_chains = assembled(from_urdf, **change).chains
    yaml_chains = assembled(from_yaml, **change).chains
    assert len(urdf_chains) == len(yaml_chains) == 3
    for a, b in zip(urdf_chains, yaml_chains, strict=True):
        assert (a.leg, a.branch) == (b.leg, b.branch)
        assert [(j.joint, j.type, j.actuated) for j in a.joints] == [
            (j.joint, j.type, j.actuated) for j in b.joints
        ]
        for ja, jb in zip(a.joints, b.joints, strict=True):
            assert_rows_equal_up_to_sign(ja.screws, jb.screws, 1e-12)


def test_round_trip_legs_match_the_published_3upu_to_its_digits() -> None:
    published = load(ROOT / "robots" / "3-upu.yaml")
    from_urdf = load(DATA / "upu-urdf.yaml")
    R, p = rotation_from_pose(from_urdf.reference), from_urdf.reference[:3]
    for mine, theirs in zip(from_urdf.legs, published.legs, strict=True):
        joints = mine.joints if mine.mount == "base" else mine.joints[::-1]
        for a, b in zip(joints, theirs.joints, strict=True):
            point = a.point if mine.mount == "base" else R @ a.point + p
            if a.type is not JointType.P:  # a slider's point is any point of its leg
                np.testing.assert_allclose(point, b.point, atol=1e-11)
            axes = a.axes if mine.mount == "base" else (R @ a.axes.T).T[::-1]
            assert_rows_equal_up_to_sign(axes, b.axes, 1e-11)


def test_merge_into_u_spans_the_same_screws_as_the_unmerged_revolutes() -> None:
    merged = load(DATA / "upu-urdf.yaml")
    plain = without_merges(DATA / "upu-urdf.yaml")
    assert [j.type for j in plain.legs[0].joints] == [JointType.R] * 2 + [JointType.P] + [
        JointType.R
    ] * 2
    assert [j.name for j in merged.legs[2].joints] == ["U3p", "P3", "U3b"]
    change = {"x": 0.02, "y": -0.01, "z": 0.33}
    for a, b in zip(
        assembled(merged, **change).chains, assembled(plain, **change).chains, strict=True
    ):
        assert rank(a.stacked()) == 5
        assert_same_span(a.stacked(), b.stacked())


def test_merge_into_s_spans_the_same_screws_as_the_unmerged_revolutes() -> None:
    block = {
        "file": "urdf/wrist.urdf",
        "base_link": "base",
        "tip_link": "flange",
        "configuration": {"r1": 0.1, "p": 0.03, "w1": 0.2, "w2": -0.5, "w3": 0.3},
        "actuated": ["r1", "p"],
    }
    plain = load_leg(block)
    merged = load_leg(
        {**block, "merge": [{"name": "wrist", "type": "S", "joints": ["w1", "w2", "w3"]}]}
    )
    assert [j.type for j in merged.legs[0].joints] == [JointType.R, JointType.P, JointType.S]
    wrist = merged.legs[0].joints[2]
    np.testing.assert_allclose(wrist.point, plain.legs[0].joints[2].point, atol=1e-15)
    assert wrist.axes.shape == (0, 3)
    (a,) = assembled(plain).chains
    (b,) = assembled(merged).chains
    assert [j.joint for j in b.joints] == ["r1", "p", "wrist"]
    assert rank(a.stacked()) == 5
    assert_same_span(a.stacked(), b.stacked())
    assert_same_span(joint_rows(a)[2:], b.joints[2].screws)


# --- conversion details ------------------------------------------------------------------


def test_continuous_joint_is_a_revolute_with_one_coordinate() -> None:
    robot = load_leg(chain(configuration={"j2": 4.0}))
    leg = robot.legs[0]
    assert [(j.name, j.type) for j in leg.joints] == [
        ("j1", JointType.R),
        ("j2", JointType.R),
        ("j3", JointType.P),
        ("j4", JointType.R),
    ]
    np.testing.assert_allclose(leg.joints[1].axes, [[1.0, 0.0, 0.0]])
    # j2 at 4 rad (beyond ±π: a continuous joint has no limits) turns j4's axis about x.
    np.testing.assert_allclose(leg.joints[3].axes[0], [0.0, np.cos(4.0), np.sin(4.0)], atol=1e-15)
    kinematics = Kinematics(robot)
    assert kinematics.nq == kinematics.nv == 4


def test_configuration_poses_the_chain_in_the_mount_frame() -> None:
    robot = load_leg(chain(configuration={"j1": 0.5, "j3": 0.05}))
    j1, j2, j3, j4 = robot.legs[0].joints
    c, s = np.cos(0.5), np.sin(0.5)
    np.testing.assert_allclose(j1.point, [0, 0, 0.1])
    np.testing.assert_allclose(j2.point, [-0.02 * s, 0.02 * c, 0.2], atol=1e-15)
    np.testing.assert_allclose(j2.axes[0], [c, s, 0], atol=1e-15)
    np.testing.assert_allclose(j3.point, [-0.02 * s, 0.02 * c, 0.25], atol=1e-15)
    np.testing.assert_allclose(j4.point, [-0.02 * s, 0.02 * c, 0.35], atol=1e-15)
    np.testing.assert_allclose(j4.axes[0], [-s, c, 0], atol=1e-15)


def test_placement_puts_base_link_in_the_mount_frame() -> None:
    placement = {"position": [0.1, -0.2, 0.3], "rpy": [0.3, -0.2, 1.1]}
    plain = load_leg(chain())
    placed = load_leg(chain(placement=placement))
    # URDF rpy is Rz(yaw) Ry(pitch) Rx(roll), the same composition as a pose's angles.
    R = rotation_from_pose(np.array([0, 0, 0, *placement["rpy"]]))
    for a, b in zip(plain.legs[0].joints, placed.legs[0].joints, strict=True):
        np.testing.assert_allclose(b.point, R @ a.point + placement["position"], atol=1e-15)
        np.testing.assert_allclose(b.axes, a.axes @ R.T, atol=1e-15)


def test_default_attachment_is_the_tip_in_the_far_body_frame() -> None:
    reference = {"x": 0.1, "y": 0.2, "z": 0.3, "rx": 0.1, "ry": -0.2, "rz": 0.3}
    pose = np.array([reference[k] for k in ("x", "y", "z", "rx", "ry", "rz")])
    R, p = rotation_from_pose(pose), pose[:3]
    tip = np.array([0.0, 0.02, 0.4])  # chain.urdf's tip at the zero configuration
    on_base = load_leg(chain(), reference=reference, home=reference)
    np.testing.assert_allclose(on_base.legs[0].branches[0].attachment, R.T @ (tip - p))
    on_platform = load_leg(chain(), mount="platform", reference=reference, home=reference)
    np.testing.assert_allclose(on_platform.legs[0].branches[0].attachment, R @ tip + p)
    given = load_leg(chain(), attachment=tip.tolist(), end="spherical")
    np.testing.assert_array_equal(given.legs[0].branches[0].attachment, tip)
    assert given.legs[0].branches[0].spherical_end
    assert not on_base.legs[0].branches[0].spherical_end
    assert assembled(on_base).iterations == 0


def test_urdf_metres_become_millimetres() -> None:
    block = chain(configuration={"j3": 0.05}, tip_point=[0.01, 0, 0.02])  # tip_point: URDF m
    metres = load_leg(block)
    millimetres = load_leg(block, units="mm")
    for a, b in zip(metres.legs[0].joints, millimetres.legs[0].joints, strict=True):
        np.testing.assert_allclose(b.point, 1000 * a.point, atol=1e-12)
        np.testing.assert_array_equal(b.axes, a.axes)
    (a,), (b,) = metres.legs[0].branches, millimetres.legs[0].branches
    np.testing.assert_allclose(b.attachment, 1000 * a.attachment, atol=1e-12)


def test_actuated_joints_are_marked() -> None:
    robot = load_leg(chain(actuated=["j3", "j1"]))
    assert [j.name for j in robot.actuated_joints()] == ["j1", "j3"]


def test_loading_urdf_is_silent(caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG)
    load(SOLO)
    with pytest.raises(DescriptionError):
        load_leg({"file": "urdf/broken.urdf", "base_link": "base", "tip_link": "tip"})
    assert caplog.records == []


def test_the_same_urdf_joint_in_two_legs_is_a_duplicate_name() -> None:
    data = yaml.safe_load(describe(chain(), attachment=[0, 0, 0]))
    data["legs"].append(copy.deepcopy(data["legs"][0]) | {"name": "L2"})
    with pytest.raises(DescriptionError, match=r"duplicate joint name 'j1'"):
        load_text(yaml.safe_dump(data), file=INLINE, base_dir=DATA)


# --- errors ------------------------------------------------------------------------------

ERRORS = [
    # (urdf block, error class, message pattern, URDF file named)
    (
        {"file": "urdf/missing.urdf", "base_link": "base", "tip_link": "tip"},
        BrokenReferenceError,
        r"urdf, file: URDF file 'urdf/missing\.urdf' not found \(looked for .*missing\.urdf\)",
    ),
    (
        {
            "file": "example-robot-data:solo_description/robots/solo13.urdf",
            "base_link": "a",
            "tip_link": "b",
        },
        BrokenReferenceError,
        r"urdf, file: URDF file 'example-robot-data:solo_description/robots/solo13\.urdf' "
        r"not found",
    ),
    (
        {"file": "urdf/broken.urdf", "base_link": "base", "tip_link": "tip"},
        DescriptionError,
        r"urdf, file: URDF 'urdf/broken\.urdf' is not valid XML \(no element found: line 6",
    ),
    (
        {"file": "urdf/not_urdf.urdf", "base_link": "base", "tip_link": "tip"},
        DescriptionError,
        r"URDF 'urdf/not_urdf\.urdf' is not a URDF: its root element is <sdf>",
    ),
    (
        {"file": "urdf/no_parent.urdf", "base_link": "base", "tip_link": "a"},
        DescriptionError,
        r"URDF 'urdf/no_parent\.urdf' is not a URDF: joint 'j1' has no <parent link=\.\.\.>",
    ),
    (
        {"file": "urdf/bad_number.urdf", "base_link": "base", "tip_link": "a"},
        DescriptionError,
        r"URDF 'urdf/bad_number\.urdf' has an unusable number: joint 'j1', <origin xyz>: "
        r"'zero' is not a decimal number",
    ),
    (
        chain() | {"base_link": "bsae"},
        BrokenReferenceError,
        r"urdf, base_link: no link 'bsae' in URDF 'urdf/chain\.urdf' \(did you mean 'base'\? "
        r"links: base, a, b, c, d, tip, float_body, planar_body, \.\.\. \(11 in all\)\)",
    ),
    (
        chain("FOOT"),
        BrokenReferenceError,
        r"urdf, tip_link: no link 'FOOT' in URDF 'urdf/chain\.urdf' \(links: base, a,",
    ),
    (
        chain("float_body") | {"base_link": "a"},
        URDFChainError,
        r"urdf, tip_link: URDF 'urdf/chain\.urdf' is not a chain from 'a' to 'float_body': "
        r"going up from 'float_body' reaches the root link 'base' without meeting 'a'",
    ),
    (
        chain("base") | {"base_link": "tip"},
        URDFChainError,
        r"is not a chain from 'tip' to 'base': 'base' is the root link",
    ),
    (
        chain("float_body"),
        UnsupportedJointError,
        r"leg 'L1', urdf: joint 'free' of URDF 'urdf/chain\.urdf' is floating",
    ),
    (
        chain("planar_body"),
        UnsupportedJointError,
        r"leg 'L1', urdf: joint 'slide' of URDF 'urdf/chain\.urdf' is planar",
    ),
    (
        chain("mimic_body"),
        UnsupportedJointError,
        r"joint 'copy' of URDF 'urdf/chain\.urdf' mimics 'j1'",
    ),
    (
        chain("odd_body"),
        DescriptionError,
        r"joint 'odd' of URDF 'urdf/chain\.urdf' has type 'ball', which is not a URDF joint",
    ),
    (
        chain("zero_body"),
        InvalidValueError,
        r"leg 'L1', urdf: joint 'zero' of URDF 'urdf/chain\.urdf' has a zero axis",
    ),
    (
        chain(actuated=["j1", "jx"]),
        BrokenReferenceError,
        r"urdf, actuated, item #2: no joint 'jx' in URDF 'urdf/chain\.urdf' "
        r"\(joints from 'base' to 'tip': j1, j2, j3, j4, ee\)",
    ),
    (
        chain("c", actuated=["j4"]),
        BrokenReferenceError,
        r"urdf, actuated, item #1: joint 'j4' of URDF 'urdf/chain\.urdf' is not on the chain "
        r"from 'base' to 'c' \(its joints: j1, j2, j3\)",
    ),
    (
        chain(configuration={"j1": 0.1, "j11": 0.2}),
        BrokenReferenceError,
        r"urdf, configuration, j11: no joint 'j11' in URDF 'urdf/chain\.urdf' "
        r"\(did you mean 'j1'\? joints from 'base' to 'tip'",
    ),
    (
        chain(merge=[{"name": "u", "type": "U", "joints": ["j1", "jx"]}]),
        BrokenReferenceError,
        r"urdf, merge 'u', joint #2: no joint 'jx' in URDF 'urdf/chain\.urdf'",
    ),
    (
        chain(actuated=["ee"]),
        InvalidValueError,
        r"actuated, item #1: joint 'ee' of URDF 'urdf/chain\.urdf' is fixed: it cannot be "
        r"actuated",
    ),
    (
        chain(configuration={"ee": 0.1}),
        InvalidValueError,
        r"configuration, ee: joint 'ee' of URDF 'urdf/chain\.urdf' is fixed: it takes no value",
    ),
    (
        chain(configuration={"j1": 1.5}),
        InvalidValueError,
        r"configuration, j1: value 1\.5 of joint 'j1' is outside its limits \[-1, 1\] in URDF "
        r"'urdf/chain\.urdf'",
    ),
    (
        chain(merge=[{"name": "u", "type": "U", "joints": ["j1", "j2"]}]),
        InvalidValueError,
        r"urdf, merge 'u': the axes of joints 'j1', 'j2' of URDF 'urdf/chain\.urdf' do not "
        r"meet in one point: they are 0\.02 m apart \(tolerance 4e-07 m from a common point\)",
    ),
    (
        chain(merge=[{"name": "u", "type": "U", "joints": ["j2", "j4"]}]),
        InvalidValueError,
        r"merge 'u', joints: joints j2, j4 of URDF 'urdf/chain\.urdf' are not consecutive "
        r"along the chain, listed from base to tip \(its moving joints: j1, j2, j3, j4\)",
    ),
    (
        chain(merge=[{"name": "u", "type": "U", "joints": ["j2", "j1"]}]),
        InvalidValueError,
        r"joints j2, j1 of URDF 'urdf/chain\.urdf' are not consecutive",
    ),
    (
        chain(merge=[{"name": "u", "type": "U", "joints": ["j2", "j3"]}]),
        InvalidValueError,
        r"merge 'u', joint #2: joint 'j3' of URDF 'urdf/chain\.urdf' is prismatic: only "
        r"revolute joints merge into a U",
    ),
    (
        chain(merge=[{"name": "s", "type": "S", "joints": ["j1", "j2"]}]),
        InvalidValueError,
        r"merge 's', joints: an S merges 3 revolute joints, got 2: j1, j2 of URDF "
        r"'urdf/chain\.urdf'",
    ),
    (
        chain(
            merge=[
                {"name": "u", "type": "U", "joints": ["j1", "j2"]},
                {"name": "v", "type": "U", "joints": ["j2", "j3"]},
            ]
        ),
        InvalidValueError,
        r"merge 'v', joint #1: joint 'j2' of URDF 'urdf/chain\.urdf' is already merged into 'u'",
    ),
    (
        {
            "file": SOLO_URDF,
            "base_link": "base_link",
            "tip_link": "FL_FOOT",
            "merge": [{"name": "knee", "type": "U", "joints": ["FL_HFE", "FL_KFE"]}],
        },
        InvalidValueError,
        r"merge 'knee': the axes of joints 'FL_HFE', 'FL_KFE' of URDF "
        r"'example-robot-data:solo_description/robots/solo12\.urdf' are parallel",
    ),
    (
        {
            "file": SOLO_URDF,
            "base_link": "base_link",
            "tip_link": "FL_FOOT",
            "merge": [{"name": "leg", "type": "S", "joints": ["FL_HAA", "FL_HFE", "FL_KFE"]}],
        },
        InvalidValueError,
        r"merge 'leg': the axes of joints 'FL_HAA', 'FL_HFE', 'FL_KFE' of URDF "
        r"'example-robot-data:solo_description/robots/solo12\.urdf' have coplanar "
        r"directions at the reference: they do not make an S",
    ),
    (
        {
            "file": "urdf/wrist.urdf",
            "base_link": "base",
            "tip_link": "flange",
            "actuated": ["w2"],
            "merge": [{"name": "s", "type": "S", "joints": ["w1", "w2", "w3"]}],
        },
        InvalidValueError,
        r"actuated, item #1: joint 'w2' of URDF 'urdf/wrist\.urdf' is merged into 's': set "
        r"'actuated' on the merge instead",
    ),
    (
        chain("tip") | {"base_link": "d"},
        BranchError,
        r"leg 'L1', urdf: a leg needs at least one joint: URDF 'urdf/chain\.urdf' has only "
        r"fixed joints from 'd' to 'tip'",
    ),
]


@pytest.mark.parametrize(("block", "error", "pattern"), ERRORS)
def test_error(block: dict[str, Any], error: type[DescriptionError], pattern: str) -> None:
    with pytest.raises(error, match=pattern) as info:
        load_leg(block, attachment=[0, 0, 0])
    assert type(info.value) is error
    message = str(info.value)
    # One line naming the YAML file and line, the leg, and the URDF file.
    assert "\n" not in message
    assert re.match(rf"{re.escape(INLINE)}:\d+: leg 'L1', urdf", message)
    assert f"'{block['file']}'" in message


def test_example_robot_data_missing(monkeypatch: pytest.MonkeyPatch) -> None:
    import gcasing.model.urdf

    monkeypatch.setattr(gcasing.model.urdf, "_example_robot_data_dir", lambda: None)
    block = {"file": SOLO_URDF, "base_link": "base_link", "tip_link": "FL_FOOT"}
    with pytest.raises(
        BrokenReferenceError,
        match=rf"{re.escape(INLINE)}:\d+: leg 'L1', urdf, file: URDF file "
        rf"'{re.escape(SOLO_URDF)}' not found: example-robot-data is not installed",
    ):
        load_leg(block)


# --- numbers of the URDF file and of the urdf block --------------------------------------


def chain_urdf_with(tmp_path: Path, old: str, new: str) -> str:
    """tests/data/urdf/chain.urdf with one attribute changed, written to ``tmp_path``: its
    name there (a description's URDF path stays inside its folder, here ``tmp_path``)."""
    text = (DATA / "urdf" / "chain.urdf").read_text(encoding="utf-8")
    assert text.count(old) == 1
    path = tmp_path / "changed.urdf"
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path.name


@pytest.mark.parametrize(
    ("old", "new", "problem"),
    [
        (
            'xyz="0 0.02 0.1"',
            'xyz="0 1e309 0.1"',
            "joint 'j2', <origin xyz>: must be finite, got '1e309'",
        ),
        (
            'xyz="0 0.02 0.1"',
            'xyz="0 nan 0.1"',
            "joint 'j2', <origin xyz>: 'nan' is not a decimal",
        ),
        ('xyz="0 0.02 0.1"', 'xyz="0 1e10 0.1"', "joint 'j2', <origin xyz>: '1e10' is larger in"),
        (
            '<origin xyz="0 0 0.1"/>\n    <axis xyz="0 0 1"/>',
            '<origin xyz="0 0 0.1" rpy="0 inf 0"/>\n    <axis xyz="0 0 1"/>',
            "joint 'j1', <origin rpy>: 'inf' is not",
        ),
        (
            '<axis xyz="1 0 0"/>',
            '<axis xyz="1 0 1e400"/>',
            "joint 'j2', <axis xyz>: must be finite",
        ),
        (
            'lower="-0.1" upper="0.1"',
            'lower="-0.1" upper="NaN"',
            "joint 'j3', <limit upper>: 'NaN' is not",
        ),
        (
            'lower="-1" upper="1" effort="1" velocity="1"/>\n  </joint>\n  <joint name="j2"',
            'lower="-1e999" upper="1" effort="1" velocity="1"/>\n  </joint>\n  <joint name="j2"',
            "joint 'j1', <limit lower>: must be finite, got '-1e999'",
        ),
    ],
)
def test_non_finite_urdf_numbers_name_the_file_joint_and_attribute(
    tmp_path: Path, old: str, new: str, problem: str
) -> None:
    file = chain_urdf_with(tmp_path, old, new)
    with pytest.raises(DescriptionError, match=re.escape(problem)) as info:
        load_text(describe(chain(file=file)), file=INLINE, base_dir=tmp_path)
    message = str(info.value)
    assert message.startswith(f"{INLINE}:") and "\n" not in message
    assert f"leg 'L1', urdf, file: URDF '{file}' has an unusable number: {problem}" in message


def test_a_huge_urdf_limit_is_no_limit(tmp_path: Path) -> None:
    # Some files write -1e16 for "no limit" (example-robot-data's iris): only compared.
    file = chain_urdf_with(tmp_path, 'lower="-0.1" upper="0.1"', 'lower="-1e16" upper="1e16"')
    robot = load_text(describe(chain(file=file, configuration={"j3": 5.0})), base_dir=tmp_path)
    assert robot.legs[0].joints[2].point[2] == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("block", "problem"),
    [
        (chain(configuration={"j1": float("nan")}), "configuration, j1: must be finite, got nan"),
        (chain(configuration={"j2": 1e300}), "configuration, j2: 1e+300 is larger in magnitude"),
        (chain(placement={"position": [0, float("inf"), 0]}), "placement, position: must be"),
        (chain(placement={"rpy": [0, 0, -1e308]}), "placement, rpy: -1e+308 is larger"),
    ],
)
def test_non_finite_numbers_of_the_urdf_block_are_refused(
    block: dict[str, Any], problem: str
) -> None:
    with pytest.raises(
        InvalidValueError, match=rf"^{re.escape(INLINE)}:\d+: leg 'L1', urdf, "
    ) as info:
        load_leg(block)
    assert problem in str(info.value)


# --- closure at the reference -------------------------------------------------------------


@pytest.mark.parametrize(
    ("angle", "slide"), [(-0.40489178628508343, 0.1), (-0.3, 0.0807886552931954)]
)
def test_a_urdf_leg_that_does_not_reach_its_attachment_is_refused_with_the_gap(
    angle: float, slide: float
) -> None:
    text = (DATA / "upu-urdf.yaml").read_text(encoding="utf-8")
    old = "configuration: {U1b_1: -0.40489178628508343, P1: 0.0807886552931954}"
    assert text.count(old) == 1
    changed = text.replace(old, f"configuration: {{U1b_1: {angle!r}, P1: {slide!r}}}")
    # Forward kinematics of urdf/upu.urdf's leg 1 by hand: U1b_1 at (0.3, 0, 0) turns about
    # y, P1 slides along the turned z, the fixed rod1 adds 0.3 along it; the tip is there.
    tip = np.array([0.3, 0, 0]) + (0.3 + slide) * np.array([np.sin(angle), 0, np.cos(angle)])
    gap = float(np.linalg.norm(tip - np.array([0.15, 0, 0.35])))  # attachment, at home
    assert gap > 1e-3
    with pytest.raises(BranchError) as info:
        load_text(changed, file=str(DATA / "upu-urdf.yaml"), base_dir=DATA)
    message = str(info.value)
    assert message.startswith(
        f"{DATA / 'upu-urdf.yaml'}:14: leg 'leg1', attachment: the leg does not reach it at "
        "the reference: URDF 'urdf/upu.urdf' posed at its configuration puts 'L1_tip' "
    )
    reported = float(re.search(r"'L1_tip' (\S+) m away", message).group(1))  # type: ignore[union-attr]
    assert reported == pytest.approx(gap, rel=1e-8)


def test_a_urdf_leg_on_the_platform_is_checked_in_the_world() -> None:
    # Leg 3 hangs from the platform: its attachment is on the ground (world frame); moving
    # it by d along y leaves it d from the chain's end.
    text = (DATA / "upu-urdf.yaml").read_text(encoding="utf-8")
    old = "attachment: [-0.15, -0.2598076211353315, 0]"
    assert text.count(old) == 1
    changed = text.replace(old, "attachment: [-0.15, -0.26, 0]")
    gap = 0.26 - 0.2598076211353315
    with pytest.raises(BranchError) as info:
        load_text(changed, file="upu.yaml", base_dir=DATA)
    message = str(info.value)
    assert message.startswith("upu.yaml:37: leg 'leg3', attachment: the leg does not reach it")
    reported = float(re.search(r"'L3_ground' (\S+) m away", message).group(1))  # type: ignore[union-attr]
    assert reported == pytest.approx(gap, rel=1e-8)


def test_a_urdf_file_name_too_long_for_the_file_system_is_one_short_line() -> None:
    # The mutation test found it: Path.is_file raised OSError (File name too long).
    with pytest.raises(BrokenReferenceError) as info:
        load_leg(chain(file="x" * 100_000))
    message = str(info.value)
    assert "\n" not in message and len(message) < 400
    assert re.search(
        r"urdf, file: URDF file 'x+'\.\.\. cannot be read \(File name too long\)$", message
    )
