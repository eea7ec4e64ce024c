"""The derived robot never aborts the check (issue #22, item 6): actuated concurrent
revolutes stay actuated revolutes, a crank is never the platform, and a file whose
robot cannot be derived gets its closure verdict, a one-line reason and the closure
verdict's exit code. Files: tests/data/synthetic-loops (tests/data/synthetic-loops/README.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.model.loop_files import read_loop_model
from gcasing.model.mounting import mount
from gcasing.model.topology import find_topology
from gcasing.model.topology_walk import GcaWalk
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import loop_verdict

SYNTHETIC = "tests/data/synthetic-loops"
CRANK_5BAR = f"{SYNTHETIC}/crank_5bar.urdf"
HIP = f"{SYNTHETIC}/actuated_hip.urdf"
BRANCHED = f"{SYNTHETIC}/branched_knee.urdf"
LEAF_5BAR = f"{SYNTHETIC}/leaf_5bar.urdf"
GEPETTO = "tests/data/example-parallel-robots"
runner = CliRunner()


def _check(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, ["check", *args])
    return result.exit_code, result.stdout, result.stderr


def _walk_kinds(path: str, poses: list[dict[str, float]]) -> list[tuple[str, str]]:
    """(closure kind, GCA kind) at each pose, walked from the mounted configuration."""
    lm = read_loop_model(path)
    session = LoopSession.open(lm)
    walk = GcaWalk(lm, find_topology(lm), tol=1e-9, reference=session.start.q)
    out = []
    for pose in session.walk(poses):
        assert pose.status == "closed", pose.message
        assert pose.verdict is not None
        out.append((pose.verdict.kind, walk.step(pose.mounting.q).result.kind))
    return out


def test_a_crank_is_never_the_platform() -> None:
    """The 5-bar whose loop is listed from crank2's tip: crank2 is a side of the loop
    but the motor alone places it; the platform is the distal link, and the derived
    robot agrees with the closure verdict (regular) instead of a leg singularity of a
    one-motor leg at every pose."""
    lm = read_loop_model(CRANK_5BAR)
    topo = find_topology(lm)
    assert topo.platform == "distal2" and topo.alternatives == ()
    poses = [{}, {"mot1": 0.2, "mot2": -0.1}, {"mot1": -0.3, "mot2": 0.25}]
    assert _walk_kinds(CRANK_5BAR, poses) == [("none", "none")] * 3
    code, out, _ = _check(CRANK_5BAR, "--actuators", "mot1=0.2,mot2=-0.1")
    assert code == 0 and "leg base-distal2: R R R (mot1, free1, free_end)" in out


def test_a_5bar_with_leaf_distal_links_has_a_distal_platform() -> None:
    """Both distal links are leaves carrying the cut on their pins (PlaCo's
    planar-2dof): bodies of the mechanism, not cut bodies (they do not hang idly: their
    pins do not pass through the cut), so the platform is a distal link, not a crank.
    On the parallel set (the distal links aligned, built by hand: crank1 at 90°,
    distal1 pointed at crank2's tip at 2 l from crank1's) both verdicts are singular
    (with the distal links as cut bodies the closure verdict took the uncontrolled
    motion for idle); 0.02 rad off it both are regular."""
    lm = read_loop_model(LEAF_5BAR)
    topo = find_topology(lm)
    assert (topo.platform, topo.alternatives) == ("distal1", ("distal2",))
    assert _walk_kinds(LEAF_5BAR, [{"mot1": 0.2, "mot2": -0.1}]) == [("none", "none")]
    # A2 = (0.2, 0) + 0.1 (cos b, sin b) at 2 l from A1 = (0, 0.1): |A2 − A1|² = 0.08,
    # i.e. 0.06 + 0.04 cos b − 0.02 sin b = 0.08, 2 cos b − sin b = 1.
    b = float(np.arccos(1 / np.sqrt(5)) - np.arctan2(1, 2))
    a1, a2 = np.array([0.0, 0.1]), np.array([0.2 + 0.1 * np.cos(b), 0.1 * np.sin(b)])
    assert abs(np.linalg.norm(a2 - a1) - 2 * np.sqrt(0.02)) < 1e-15
    direction = float(np.arctan2(*(a2 - a1)[::-1]))
    session = LoopSession.open(lm)
    walk = GcaWalk(lm, topo, tol=1e-9, reference=session.start.q)
    kinds = []
    # crank1 stays at +y (mot1 = 0); distal1, at 45° at q = 0, turned to A2; crank2 to A2.
    free1 = direction - np.pi / 4
    held = {"mot1": 0.0, "free1": free1, "mot2": b - np.pi / 2}
    singular = mount(lm, session.start.q, held).q
    for q in [singular] + [
        mount(lm, singular, {"mot1": 0.0, "free1": free1 + offset}).q for offset in (0.02, -0.02)
    ]:
        kinds.append((loop_verdict(lm, q, session.generic).kind, walk.step(q).result.kind))
    assert kinds[0] == ("parallel", "actuation")
    assert kinds[1:] == [("none", "none")] * 2


@pytest.mark.parametrize("robot", ["5bar_linkage", "5bar_linkage_iso6d"])
def test_the_gepetto_5bar_platform_is_a_distal_link(robot: str) -> None:
    """Gepetto's 5-bars: the platform's tree path from the base holds a passive joint
    (read from the Pinocchio model's supports, not from the topology's own path)."""
    lm = read_loop_model(f"{GEPETTO}/{robot}/robot.urdf")
    topo = find_topology(lm)
    m = lm.model
    support = [str(m.names[j]) for j in m.supports[topo.platform_joint] if j > 0]
    assert any(name not in lm.actuated for name in support), support
    for name in topo.alternatives:
        joint = int(m.frames[m.getFrameId(name)].parentJoint)
        assert any(str(m.names[j]) not in lm.actuated for j in m.supports[joint] if j > 0)


def _hip_singular(lm, session):  # type: ignore[no-untyped-def]
    """A closed configuration (mot_z = 0) where the rod's line meets the passive axis
    free_y (the rod gives no moment about it: the platform turns with the motors
    locked, a fold of mot_x, so the passive free_y is walked from the mount, mot_x
    following), then bisection of the coplanarity (B − O)·(a × (T − B)) read from
    Pinocchio's frames."""
    import pinocchio as pin

    m = lm.model

    def side(value: float, q0: np.ndarray) -> tuple[float, np.ndarray]:
        q = mount(lm, q0, {"mot_z": 0.0, "free_y": value}).q
        data = m.createData()
        pin.forwardKinematics(m, data, q)
        pin.updateFramePlacements(m, data)
        free_y = data.oMi[m.getJointId("free_y")]
        o, a = free_y.translation, free_y.rotation[:, 1]
        t = data.oMi[m.getJointId("top_x")].translation
        b = data.oMf[m.getFrameId("closing_a")].translation
        return float((b - o) @ np.cross(a, t - b)), q

    for direction in (1.0, -1.0):
        start = lm.joint_values(session.start.q, ["free_y"])["free_y"]
        lo, (f_lo, q) = start, side(start, session.start.q)
        for k in range(1, 40):
            hi = start + direction * 0.05 * k
            f_hi, q_hi = side(hi, q)
            if np.sign(f_hi) != np.sign(f_lo):
                for _ in range(45):
                    mid = (lo + hi) / 2
                    f_mid, q_mid = side(mid, q)
                    if np.sign(f_mid) == np.sign(f_lo):
                        lo, f_lo, q = mid, f_mid, q_mid
                    else:
                        hi = mid
                return q
            lo, f_lo, q = hi, f_hi, q_hi
    pytest.fail("no crossing of the rod's line and the free_y axis")


def test_an_actuated_concurrent_hip_stays_actuated_revolutes() -> None:
    """Two motors and a passive revolute meeting at one point: three revolutes (two
    actuated), not a passive ball; the derived robot's verdict is the closure
    verdict's at generic poses and on the parallel set found by a closed form."""
    code, out, err = _check(HIP)
    assert code == 0, err
    assert "leg base-platform: R R R (mot_z, mot_x, free_y), rigid end" in out
    lm = read_loop_model(HIP)
    session = LoopSession.open(lm)
    topo = find_topology(lm)
    walk = GcaWalk(lm, topo, tol=1e-9, reference=session.start.q)
    actuated = [j for leg in walk.first.derived.robot.legs for j in leg.joints if j.actuated]
    assert len(actuated) == 2
    assert (
        _walk_kinds(HIP, [{"mot_z": 0.3, "mot_x": 0.2}, {"mot_z": -0.2, "mot_x": -0.4}])
        == [("none", "none")] * 2
    )
    q = _hip_singular(lm, session)
    value = lm.joint_values(q, ["mot_x"])["mot_x"]
    closure = loop_verdict(lm, q, session.generic)
    assert closure.kind == "parallel"
    assert walk.step(q).result.kind == "actuation"
    # A fold of mot_x: 0.02 rad of free_y to either side is regular for both.
    free_y = lm.joint_values(q, ["free_y"])["free_y"]
    for offset in (-0.02, 0.02):
        off = mount(lm, q, {"mot_z": 0.0, "free_y": free_y + offset}).q
        assert loop_verdict(lm, off, session.generic).kind == "none"
        assert walk.step(off).result.kind == "none"
    assert abs(value) > 0.1  # not the mounted configuration


def test_no_derived_robot_is_one_line_and_the_closure_exit_code() -> None:
    """A leg whose knee loop shares the hip motor with the tree leg (the TALOS-like
    class): no derived robot, said in one line naming the base and platform; the
    closure verdict (regular) decides the exit code; JSON says it too."""
    code, out, err = _check(BRANCHED)
    assert code == 0 and err == "", err
    notes = [line for line in out.splitlines() if line.startswith("note:")]
    assert notes == [
        "note: closure-Jacobian verdict only: no Grassmann-Cayley robot derived with base "
        "base and platform shank: loop1: its leg shares joints mot_hip with another leg "
        "(branched legs are not derived)"
    ]
    assert "<robot>" not in out + err
    code, out, _ = _check(BRANCHED, "--format", "json")
    document = json.loads(out)
    assert code == 0 and "no Grassmann-Cayley robot derived" in document["note"]
    assert "topology" not in document
    result = runner.invoke(
        app, ["scan", BRANCHED, "--range", "mot_knee=-0.2:0.2:3", "--range", "mot_hip=0:0.1:2"]
    )
    assert result.exit_code == 0 and "no Grassmann-Cayley robot derived" in result.stdout


def test_a_derivation_error_names_the_file() -> None:
    """Every error of the derivation names the file (it said ``<robot>``)."""
    from gcasing.model.topology import TopologyError
    from gcasing.model.topology_robot import derive

    lm = read_loop_model(BRANCHED)
    session = LoopSession.open(lm)
    with pytest.raises(TopologyError) as info:
        derive(lm, find_topology(lm), session.start.q)
    assert str(info.value).startswith(f"{BRANCHED}: ")


def test_a_later_pose_without_a_derived_robot_does_not_fail(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Where the robot of the mounted configuration is derived but a later pose's is not
    (its legs would meet differently there), that pose's GCA line says so and the
    exit code stays the closure verdict's (forced here: derive fails after its first
    call)."""
    import gcasing.model.topology_walk as topology

    real = topology.derive
    calls = []

    def failing(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        if len(calls) > 1:
            raise topology.TopologyError("legs meet differently", file="x.urdf")
        return real(*args, **kwargs)

    monkeypatch.setattr(topology, "derive", failing)
    code, out, _ = _check(CRANK_5BAR, "--actuators", "mot1=0.1,mot2=0.0")
    assert code == 0, out
    assert "  GCA: invalid: no derived robot at this configuration: legs meet differently" in out


def test_a_joint_a_coupling_ties_to_a_motor_is_actuated_on_its_leg() -> None:
    """ToddlerBot 2XC (tests/data/menagerie): its platform neck_yaw_link hangs on
    neck_yaw_driven, which a <joint> equality ties to the motor neck_yaw_drive off the
    leg. The derived robot's leg R (neck_yaw_driven) is actuated through the coupling
    (it read ``GCA: SINGULAR actuation``, exit 1, at a regular pose), and the
    sub-mechanism keeps the motor free beside it: its own closure verdict (the
    independent check) is one motion, actuated, as the coupled pair has."""
    from gcasing.model.topology_task import sub_mechanism

    path = "tests/data/menagerie/toddlerbot_2xc/toddlerbot_2xc.xml"
    code, out, _ = _check(path)
    assert code == 0, out
    assert "leg universe-neck_yaw_link: R (neck_yaw_driven)" in out
    assert "GCA: regular" in out
    lm = read_loop_model(path)
    assert {"neck_yaw_driven", "neck_yaw_drive"} <= lm.driven_joints()
    sub = sub_mechanism(lm, find_topology(lm))
    assert "neck_yaw_drive" in sub.joints and "neck_yaw_drive" in sub.actuated
    session = LoopSession.open(sub)
    verdict = session.at({}).verdict
    assert verdict is not None
    assert (verdict.mobility, verdict.actuated_rank, verdict.actuation) == (1, 1, "full")


@pytest.mark.parametrize(
    "path",
    [
        HIP,
        f"{SYNTHETIC}/crank_5bar.urdf",
        f"{SYNTHETIC}/cross_4bar_offset.urdf",
        f"{SYNTHETIC}/pendulum_5bar.urdf",
        f"{GEPETTO}/5bar_linkage_iso6d/robot.urdf",
        "tests/data/precision/spm/rounded.urdf",
    ],
)
def test_derived_descriptions_are_valid_robot_files(path: str) -> None:
    """``gcasing.model.loader.load_description`` builds a derived robot without the schema
    check a file from outside gets: every description ``derive`` writes satisfies the
    shipped JSON Schema (checked here with jsonschema itself), and loaded as a robot
    file it is the same robot."""
    import jsonschema

    from gcasing.model.loader import load_text
    from gcasing.model.source import schema

    lm = read_loop_model(path)
    session = LoopSession.open(lm)
    topo = find_topology(lm)
    walk = GcaWalk(lm, topo, tol=1e-9, reference=session.start.q)
    assert walk.first is not None
    derived = walk.first.derived
    jsonschema.Draft202012Validator(schema()).validate(derived.description)
    again = load_text(json.dumps(derived.description), file="derived.yaml")
    assert again.task == derived.robot.task
    assert [leg.name for leg in again.legs] == [leg.name for leg in derived.robot.legs]
    for mine, theirs in zip(derived.robot.legs, again.legs, strict=True):
        for a, b in zip(mine.joints, theirs.joints, strict=True):
            assert (a.name, a.type, a.actuated) == (b.name, b.type, b.actuated)
