"""Independent loop groups analysed alone (issue #22, item 7): loops that share no
moving joint form separate groups (gcasing.model.topology_groups.loop_groups), each with its
closure verdict and, where it has a platform, its derived robot's GCA result; checked
against the named sub-mechanism (--base/--platform), a mobility count over the tree,
and a closed-form singular set (tests/data/synthetic-loops/README.md)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.model.loop_files import read_loop_model
from gcasing.model.mounting import MountingError, mount
from gcasing.model.topology_groups import group_model, loop_groups
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import generic_ranks

GEPETTO = "tests/data/example-parallel-robots"
CASSIE = f"{GEPETTO}/cassie_like/robot.urdf"
DIGIT = f"{GEPETTO}/digit_like/robot.urdf"
BRANCHED = "tests/data/synthetic-loops/branched_knee.urdf"
ROBOTIQ = "tests/data/menagerie/robotiq_2f85/2f85.xml"
runner = CliRunner()


def _json(*args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    result = runner.invoke(app, ["check", *args, "--format", "json"])
    return result.exit_code, json.loads(result.stdout)


def test_the_groups_of_cassie_and_digit() -> None:
    """cassie_like's ankle loop hangs below the tarsus, its knee loop below the thigh;
    digit_like's two toe loops share the tarsus joints, its knee loop is alone."""
    groups = loop_groups(read_loop_model(CASSIE))
    assert [([x.name for x in g.loops], g.base) for g in groups] == [
        (["loop1"], "tarsus"),
        (["loop2"], "tigh"),
    ]
    groups = loop_groups(read_loop_model(DIGIT))
    assert [([x.name for x in g.loops], g.base) for g in groups] == [
        (["loop1"], "hip_x"),
        (["loop2", "loop3"], "tarsus"),
    ]


def test_the_groups_and_the_serial_joints_make_the_whole_mobility() -> None:
    """The whole file's generic mobility is the sum of the groups' and one per moving
    joint in no group's chains (a serial joint above the loops, free with them): also
    for the 2F-85, whose two finger loops a <joint> equality and one tendon tie into
    one group (apart, each finger's driver held by the coupling read mobility 0).
    A file with springs (joints of a stiffness) adds up less its springs: a group holds
    them."""
    gripper = read_loop_model(ROBOTIQ)
    (fingers,) = loop_groups(gripper)
    assert [x.name for x in fingers.loops] == ["loop1", "loop2"]
    # Its two spring links held (gripper.springs), the fingers close as one motion,
    # which the tendon drives: the whole file's 3 less the two springs.
    start = LoopSession.open(gripper).start.q
    ranks = generic_ranks(group_model(gripper, fingers), start)
    assert len(gripper.springs) == 2 and (ranks.mobility, ranks.actuated_rank) == (1, 1)
    for path in (CASSIE, DIGIT):
        lm = read_loop_model(path)
        session = LoopSession.open(lm)
        groups = loop_groups(lm)
        inside = {j for g in groups for j in g.joints}
        serial = [j for j in lm.joints if j not in inside]
        total = sum(generic_ranks(group_model(lm, g), session.start.q).mobility for g in groups)
        assert session.generic.mobility == total + len(serial), (path, serial)


def test_a_group_gives_the_named_sub_mechanism_result() -> None:
    """cassie_like's knee group: its derived robot and verdicts are those of
    ``--base tigh --platform tarsus`` (the documented sub-mechanism)."""
    code, whole = _json(CASSIE)
    assert code == 0
    knee = whole["sub_mechanisms"][1]
    assert knee["loops"] == ["loop2"] and knee["topology"]["platform"] == "tarsus"
    code, named = _json(CASSIE, "--base", "tigh", "--platform", "tarsus")
    assert code == 0 and "sub_mechanisms" not in named
    mine, theirs = knee["poses"][0], named["poses"][0]
    for key in ("mobility", "actuated_rank", "idle", "kind"):
        assert mine[key] == theirs[key], key
    assert abs(mine["gca"]["det"] - theirs["gca"]["det"]) < 1e-9
    assert abs(mine["gca"]["sigma_ratio"] - theirs["gca"]["sigma_ratio"]) < 1e-9
    assert knee["generic"]["mobility"] == named["generic"]["mobility"] == 1


def test_one_group_files_are_unchanged() -> None:
    code, document = _json(f"{GEPETTO}/5bar_linkage/robot.urdf")
    assert code == 0 and "sub_mechanisms" not in document and "topology" in document


def test_a_knee_four_bar_below_a_hip_motor() -> None:
    """branched_knee (the TALOS-like class): the whole file has no derived robot (its
    legs share the hip motor), the knee group, below the thigh, has one; on the knee's
    parallel set (the rod's line meeting the knee axis: the shank turns with the
    crank locked; found by bisection of the coplanarity read from Pinocchio's
    frames along the passive knee) both the group's verdicts are singular."""
    import pinocchio as pin

    from gcasing.model.topology import find_topology
    from gcasing.model.topology_walk import GcaWalk
    from gcasing.verdict.loopsing import loop_verdict

    result = runner.invoke(app, ["check", BRANCHED])
    assert result.exit_code == 0
    assert "sub-mechanism 1 of 1 (loops loop1; base thigh; actuators mot_knee)" in result.stdout
    assert "    GCA: regular; class general" in result.stdout
    lm = read_loop_model(BRANCHED)
    session = LoopSession.open(lm)
    (group,) = loop_groups(lm)
    sub = group_model(lm, group)
    generic = generic_ranks(sub, session.start.q)
    walk = GcaWalk(sub, find_topology(sub, group.base), tol=1e-9, reference=session.start.q)
    m = sub.model

    def side(knee: float, q0: np.ndarray) -> tuple[float, np.ndarray]:
        q = mount(sub, q0, {"free_knee": knee}).q
        data = m.createData()
        pin.forwardKinematics(m, data, q)
        pin.updateFramePlacements(m, data)
        axis = data.oMi[m.getJointId("free_knee")]
        o, a = axis.translation, axis.rotation[:, 1]
        c = data.oMi[m.getJointId("ball_x")].translation
        s = data.oMf[m.getFrameId("closing_a")].translation
        return float((s - o) @ np.cross(a, c - s)), q

    def crossing(direction: float) -> tuple[float, float, float, np.ndarray] | None:
        lo, (f_lo, q) = 0.0, side(0.0, session.start.q)
        for k in range(1, 40):
            hi = direction * 0.05 * k
            try:
                f_hi, q_hi = side(hi, q)
            except MountingError:
                return None
            if np.sign(f_hi) != np.sign(f_lo):
                return lo, hi, f_lo, q
            lo, f_lo, q = hi, f_hi, q_hi
        return None

    found = crossing(1.0) or crossing(-1.0)
    assert found is not None, "no crossing of the rod's line and the knee axis"
    lo, hi, f_lo, q = found
    for _ in range(45):
        mid = (lo + hi) / 2
        f_mid, q_mid = side(mid, q)
        if np.sign(f_mid) == np.sign(f_lo):
            lo, f_lo, q = mid, f_mid, q_mid
        else:
            hi = mid
    assert loop_verdict(sub, q, generic).kind == "parallel"
    assert walk.step(q).result.kind == "actuation"
    knee = sub.joint_values(q, ["free_knee"])["free_knee"]
    for offset in (-0.02, 0.02):
        off = mount(sub, q, {"free_knee": knee + offset}).q
        assert loop_verdict(sub, off, generic).kind == "none"
        assert walk.step(off).result.kind == "none"


def test_a_group_without_actuators_has_no_gca_verdict() -> None:
    """The MJCF Cassie declares no actuators: each of its four loop groups gets its
    closure verdict and a note that the classes need actuated joints, never a
    ``GCA: SINGULAR actuation`` of a robot with no motor (exit 1 comes from the whole
    file's serial singularity at its qpos0, docs/closed-loops.md)."""
    code, document = _json("tests/data/pinocchio/closed_chain.xml")
    groups = document["sub_mechanisms"]
    # In the file's order of its <equality> connects: left foot, left knee, right foot,
    # right knee (the foot loop's base is the tarsus, the knee loop's the hip pitch).
    assert [g["base"] for g in groups] == [
        "left-tarsus",
        "left-hip-pitch",
        "right-tarsus",
        "right-hip-pitch",
    ]
    for group in groups:
        assert group["actuated"] == [] and "topology" not in group
        assert "need actuated joints" in group["note"]
        assert all("gca" not in row for row in group["poses"])
    assert code == 1 and document["poses"][0]["kind"] == "serial"


def test_when_the_groups_are_analysed_alone() -> None:
    """The rule of docs/closed-loops.md, at the library (gcasing.verdict.loopgroups): one group
    is analysed alone only when the whole file has no derived robot and the group's
    base is not the root (branched_knee's knee, below the thigh; never the 5-bar,
    whose loop hangs from the root); a named sub-mechanism has no groups."""
    from gcasing.model.topology import TopologyError, find_topology
    from gcasing.model.topology_task import sub_mechanism
    from gcasing.verdict.loopgroups import analyse_groups, check_session

    five = LoopSession.open(read_loop_model(f"{GEPETTO}/5bar_linkage/robot.urdf"))
    assert analyse_groups(five, five.walk([{}]), tol=1e-9, underived=True) == []
    branched = LoopSession.open(read_loop_model(BRANCHED))
    poses = branched.walk([{}])
    assert analyse_groups(branched, poses, tol=1e-9, underived=False) == []
    (knee,) = analyse_groups(branched, poses, tol=1e-9, underived=True)
    assert knee.group.base == "thigh" and knee.first is not None and knee.passes(0.0)
    whole = check_session(branched, [{}], tol=1e-9)
    assert whole.first is None and whole.gca == ()
    assert whole.note.startswith("closure-Jacobian verdict only: ")
    assert [g.group.base for g in whole.groups] == ["thigh"]
    assert whole.passes(0.0) and not whole.passes(2.0)  # a σ ratio is at most 1
    lm = read_loop_model(CASSIE)
    cassie = LoopSession.open(lm)
    assert len(check_session(cassie, [{}], tol=1e-9).groups) == 2
    with pytest.raises(TopologyError, match="no platform"):  # named: no note, an error
        check_session(cassie, [{}], tol=1e-9, base="tigh")
    sub = sub_mechanism(lm, find_topology(lm, "tigh", "tarsus"))
    named = LoopSession.open(sub, cassie.start.q)
    knee_alone = check_session(named, [{}], tol=1e-9, base="tigh", platform="tarsus")
    assert knee_alone.groups == () and knee_alone.first is not None


def test_a_group_marks_its_joints_outside_their_ranges() -> None:
    """Menagerie's Cassie at qpos0 (its foot cranks at 0, outside −140°..−30°): each
    foot group's row marks its own crank and foot out of range, as the whole file's row
    does, and the knee groups none (a group's row is the session's one judgement,
    :meth:`LoopSession.judged`)."""
    _, document = _json("tests/data/menagerie/agility_cassie/cassie.xml")
    whole = document["poses"][0]["out_of_range"]
    assert sorted(whole) == ["left-foot", "left-foot-crank", "right-foot", "right-foot-crank"]
    by_base = {
        g["base"]: sorted(g["poses"][0]["out_of_range"]) for g in document["sub_mechanisms"]
    }
    assert by_base == {
        "left-tarsus": ["left-foot", "left-foot-crank"],
        "left-hip-pitch": [],
        "right-tarsus": ["right-foot", "right-foot-crank"],
        "right-hip-pitch": [],
    }
    for group in document["sub_mechanisms"]:
        for name, entry in group["poses"][0]["out_of_range"].items():
            assert entry == whole[name]
