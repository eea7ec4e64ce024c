"""Base, platform and legs from a closed-loop file (gcasing.model.topology), against a hand
conversion (tests/data/cassie-knee.yaml) and the 5-bar's closed forms (loop_oracles)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcasing.model.loader import load
from gcasing.model.loop_files import read_loop_model
from gcasing.model.mounting import mount
from gcasing.model.topology import TopologyError, find_topology
from gcasing.model.topology_task import pose_of
from gcasing.model.topology_walk import gca_walk
from gcasing.verdict.analysis import Analyzer
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import loop_verdict
from tests import loop_oracles as oracles

DATA = "tests/data/example-parallel-robots"
CASSIE = f"{DATA}/cassie_like/robot.urdf"
FIVEBAR = f"{DATA}/5bar_linkage/robot.urdf"
DELTA = f"{DATA}/robot_delta/robot.urdf"

# The hand conversion's configuration (tests/data/cassie-knee.yaml, header comment).
_HAND = {
    "free_knee": 0.45856026586416476,
    "tigh_half_hachil_rode_2_rev0": 1.4402666406040734,
    "tigh_half_hachil_rode_2_rev1": -0.7867251260562893,
}


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    gcasing = str(Path(sys.executable).with_name("gcasing"))
    return subprocess.run([gcasing, *args], capture_output=True, text=True, check=False)


@pytest.fixture(scope="module")
def cassie():  # type: ignore[no-untyped-def]
    lm = read_loop_model(CASSIE)
    # The hand conversion's assembly: its joints held while the rest of the rod closes,
    # then only motor_knee held (the knee loop has two assembly modes at motor_knee = 0).
    start = mount(lm, lm.configuration(_HAND, lm.neutral()), {"motor_knee": 0.0, **_HAND})
    return lm, mount(lm, start.q, {"motor_knee": 0.0}).q


def test_cassie_knee_matches_the_hand_conversion(cassie) -> None:  # type: ignore[no-untyped-def]
    """--base tigh --platform tarsus gives the hand file's legs, and the same verdicts
    (kind, class, det, σ ratio) at its home and with motor_knee moved (each hand pose at
    the platform's rz of the derived one, by continuation)."""
    lm, q0 = cassie
    topo = find_topology(lm, "tigh", "tarsus")
    assert [x.name for x in topo.loops] == ["loop2"]
    configurations = [q0]
    for value in (0.05, 0.1, 0.15, 0.2):
        configurations.append(mount(lm, configurations[-1], {"motor_knee": value}).q)
    walked = gca_walk(lm, topo, configurations, tol=1e-9)
    derived = walked[0].derived
    hand = load("tests/data/cassie-knee.yaml")
    # One degree of freedom, a turn about the knee axis (x and y of the tarsus origin
    # follow it): rotations are chosen first, so the task is the hand file's rz.
    assert derived.task.degrees == 1 and derived.task.task == hand.task == ("rz",)
    assert set(derived.task.moving) == {"x", "y", "rz"}
    assert [[j.type.value for j in leg.joints] for leg in derived.robot.legs] == [
        ["R", "R"],
        ["U"],
    ]
    assert [leg.branches[0].spherical_end for leg in derived.robot.legs] == [False, True]
    assert any("idle spin" in text for text in derived.left_out)
    np.testing.assert_allclose(derived.robot.home, hand.home, atol=1e-9)
    assert abs(derived.robot.length_scale - hand.length_scale) < 1e-12
    analyzer = Analyzer(hand)
    previous = None
    for q, ours in zip(configurations, walked, strict=True):
        rz = float(pose_of(lm, topo, q)[5])
        theirs = analyzer.at_task({"rz": rz}, previous)
        previous = theirs
        mine = ours.result
        assert (mine.kind, mine.klass) == (theirs.kind, theirs.klass) == ("none", "general")
        assert abs(mine.det - theirs.det) < 1e-9, (mine.det, theirs.det)
        assert abs(mine.sigma_ratio - theirs.sigma_ratio) < 1e-9
        np.testing.assert_allclose(theirs.assembly.pose, pose_of(lm, topo, q), atol=1e-8)
    assert len({round(r.result.det, 6) for r in walked}) == len(walked)  # not hollow


@pytest.fixture(scope="module")
def fivebar():  # type: ignore[no-untyped-def]
    lm = read_loop_model(FIVEBAR)
    return oracles.fivebar_from_urdf(FIVEBAR), LoopSession.open(lm), find_topology(lm)


def test_fivebar_platform_and_task(fivebar) -> None:  # type: ignore[no-untyped-def]
    bar, session, topo = fivebar
    lm = session.model
    assert topo.automatic and topo.platform == "rod_2" and topo.alternatives == ("end_rod",)
    (first,) = gca_walk(lm, topo, [session.start.q], tol=1e-9)
    d = first.derived
    # The idle cut pin is one revolute at the cut: its duplicate is left out.
    assert d.left_out == ("closedloop1_A (on cut loop1: the same axis as closedloop1_B)",)
    # In the plane: every axis along the oracle's normal n; two task coordinates, among
    # the coordinates that move (the positions in the plane, the rotation about n).
    for leg in d.robot.legs:
        for joint in leg.joints:
            assert np.linalg.norm(np.cross(joint.axes[0], bar.normal)) < 1e-9
    assert d.task.degrees == 2 and set(d.task.task) <= set(d.task.moving)
    in_plane = {"xyz"[k] for k in range(3) if abs(bar.normal[k]) < 1e-9}
    assert set(c for c in d.task.moving if len(c) == 1) == in_plane


SETS = [
    ("parallel", -1.0, "actuation"),
    ("parallel", -0.6, "actuation"),
    ("serial1", -1.0, "none"),
    ("serial2", 0.3, "leg"),
    ("serial2", 2.0, "leg"),
]


def _both(bar, session, topo, mot, tol):  # type: ignore[no-untyped-def]
    angles = oracles.fivebar_closed_configuration(bar, *mot, 1)
    lm = session.model
    q = lm.configuration(angles)
    # Along a path from the mounted configuration (the robot's length scale and task).
    (_, here) = gca_walk(lm, topo, [session.start.q, q], tol=tol)
    return here.result, loop_verdict(lm, q, session.generic, tol=tol), angles


@pytest.mark.parametrize(("kind", "t", "gca"), SETS)
def test_fivebar_gca_on_the_closed_form_sets(kind: str, t: float, gca: str, fivebar) -> None:  # type: ignore[no-untyped-def]
    """On each set the closure verdict is singular; the GCA verdict of the derived
    robot (platform rod_2, the distal link of leg 1) too, except on leg 1's serial set:
    there the cut point loses a direction but rod_2's pose does not (it is the closure
    verdict's output, the cut frames, that stops). d off the sets both are regular and
    the GCA σ ratio and the closure's measure vanish like d. Points on the parallel set
    are accurate to ~1e-8 (tangent circles): tolerance 1e-6, as in test_loops."""
    bar, session, topo = fivebar
    tol = 1e-6
    on, closure, angles = _both(
        bar, session, topo, oracles.fivebar_singular_actuators(bar, kind, t), tol
    )
    assert (
        abs(
            oracles.fivebar_conditions(bar, angles)[
                {"parallel": 0, "serial1": 1, "serial2": 2}[kind]
            ]
        )
        < 1e-7
    )
    assert closure.singular
    assert on.kind == gca, on
    if gca == "actuation":
        assert on.det is not None and abs(on.det) < 1e-6
    ratios, measures = [], []
    for d in (1e-3, 1e-4):
        off, closure_off, _ = _both(
            bar, session, topo, oracles.fivebar_offset(bar, kind, t, d), tol
        )
        assert off.kind == "none" and not closure_off.singular, (d, off)
        ratios.append(off.sigma_ratio)
        measures.append(
            closure_off.sigma_parallel if kind == "parallel" else closure_off.sigma_serial
        )
    assert 8.0 < measures[0] / measures[1] < 12.0
    if gca == "actuation":
        assert 8.0 < ratios[0] / ratios[1] < 12.0  # the GCA measure vanishes with d too
    else:  # a leg singularity is the leg's own rank; the 6 x 6 stays well conditioned
        assert ratios[1] > 1e-2


def test_fivebar_det_changes_sign_across_the_parallel_set(fivebar) -> None:  # type: ignore[no-untyped-def]
    """Independent of the GCA rows: along a walk across the parallel set (assembly
    branch -1 to +1 of the oracle, at d = 3e-2, 1e-2 rad on either side), the derived
    robot's det changes sign exactly where the oracle's parallel condition (i) does,
    vanishes like d (a simple zero), and the closure Jacobian's parallel measure
    vanishes like d too."""
    bar, session, topo = fivebar
    lm = session.model
    t = -0.8
    sides = [(-1, 3e-2), (-1, 1e-2), (+1, 1e-2), (+1, 3e-2)]
    configurations, conditions, measures = [], [], []
    for branch, d in sides:
        mot = oracles.fivebar_offset(bar, "parallel", t, d, branch)
        angles = oracles.fivebar_closed_configuration(bar, *mot, branch)
        q = lm.configuration(angles)
        configurations.append(q)
        conditions.append(oracles.fivebar_conditions(bar, angles)[0])
        measures.append(loop_verdict(lm, q, session.generic, tol=1e-9).sigma_parallel)
    np.testing.assert_allclose(
        np.abs(conditions), [np.sin(d) for _, d in sides], rtol=1e-9
    )  # the oracle places each point where it says
    walked = gca_walk(lm, topo, [session.start.q, *configurations], tol=1e-9)[1:]
    dets = np.array([w.result.det for w in walked])
    assert np.all(np.sign(dets) * np.sign(conditions) == np.sign(dets[0] * conditions[0]))
    assert np.sign(dets[1]) != np.sign(dets[2])
    for near, far in ((1, 0), (2, 3)):  # a simple zero: |det| and the measure ~ sin d
        assert 2.5 < abs(dets[far] / dets[near]) < 3.5
        assert 2.5 < measures[far] / measures[near] < 3.5


def test_no_platform_refusals() -> None:
    lm = read_loop_model(DELTA)
    with pytest.raises(TopologyError, match="candidate bodies: transmission, connecting_rod2"):
        find_topology(lm)
    run = _cli("check", DELTA, "--platform", "effector")
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert "name one with --platform LINK; candidate bodies:" in run.stderr
    run = _cli("check", DELTA)
    assert run.returncode in (0, 1)
    assert (
        "closure-Jacobian verdict only: the Grassmann-Cayley classes need a platform" in run.stdout
    )
    assert "candidate bodies: transmission" in run.stdout
    run = _cli("check", CASSIE, "--base", "thigh")
    assert run.returncode == 2 and "--base: no link 'thigh' (did you mean 'tigh'?)" in run.stderr
    run = _cli("check", "robots/3-upu.yaml", "--platform", "x")
    assert run.returncode == 2 and "--base and --platform are for closed-loop files" in run.stderr


def test_cli_gives_both_verdicts() -> None:
    run = _cli("check", FIVEBAR, "--actuators", "mot1=0.3,mot2=-0.2")
    assert run.returncode == 0, run.stderr
    assert "Grassmann-Cayley analysis: base built, platform rod_2" in run.stdout
    assert "  GCA: regular; class general; det " in run.stdout
    assert "sigma parallel 0.259" in run.stdout


def test_a_closed_loop_scan_streams_the_gca_result_of_each_closed_row() -> None:
    # The scan's rows carry the derived robot's result; at each pose it is the one a
    # check of that pose alone gives (the same walk from the mounted configuration).
    import json

    scan = _cli("scan", FIVEBAR, "--range", "mot1=-0.2:0.2:3", "--range", "mot2=0:0.1:2")
    assert scan.returncode == 0, scan.stderr
    assert "Grassmann-Cayley analysis: base built, platform rod_2" in scan.stdout
    assert "  GCA: none 6; smallest sigma ratio" in scan.stdout
    rows = json.loads(
        _cli(
            "scan",
            FIVEBAR,
            "--range",
            "mot1=-0.2:0.2:3",
            "--range",
            "mot2=0:0.1:2",
            "--format",
            "json",
        ).stdout
    )["poses"]
    assert len(rows) == 6 and all(r["gca"]["class"] == "general" for r in rows)
    one = json.loads(
        _cli("check", FIVEBAR, "--actuators", "mot1=0.2,mot2=0.1", "--format", "json").stdout
    )
    (last,) = [r for r in rows if r["actuators"] == {"mot1": 0.2, "mot2": 0.1}]
    theirs = one["poses"][0]["gca"]
    assert abs(abs(last["gca"]["det"]) - abs(theirs["det"])) < 1e-9
    assert abs(last["gca"]["sigma_ratio"] - theirs["sigma_ratio"]) < 1e-9


POINT_SETS = [
    ("parallel", -0.7, "actuation", True),
    ("serial1", -1.0, "leg", False),
    ("serial1", -0.4, "leg", False),
    ("serial2", 0.3, "leg", False),
    ("serial2", 2.0, "leg", False),
]


@pytest.mark.parametrize(("kind", "t", "gca", "determined"), POINT_SETS)
def test_fivebar_with_the_cut_point_as_platform_point(  # type: ignore[no-untyped-def]
    kind: str, t: float, gca: str, determined: bool, fivebar
) -> None:
    """With the cut point named as the platform's reference point (closedloop1_A, on
    the idle pin of rod_2), the task is the point's two in-plane coordinates. On the
    parallel set the GCA verdict is an actuation singularity; on leg 2's serial set a
    leg singularity; on leg 1's serial set rod_2's screws stay independent (leg 1 is
    its serial chain) but it turns about the cut point, whose coordinates then no
    longer determine its motion: the constraint wrenches stop fixing the free
    coordinate (verdict.jacobian.free_coordinate_sigma), a leg singularity of the task, and
    ``task_determined`` says so on both serial sets, as the closure verdict's cut
    frames stop. d = 1e-3 off each set all is regular."""
    bar, session, _ = fivebar
    lm = session.model
    topo = find_topology(lm, point="closedloop1_A")
    in_plane = tuple("xyz"[k] for k in range(3) if abs(bar.normal[k]) < 1e-9)
    tol = 1e-6
    for d, expected, spans in ((0.0, gca, determined), (1e-3, "none", True)):
        mot = oracles.fivebar_offset(bar, kind, t, d)
        q = lm.configuration(oracles.fivebar_closed_configuration(bar, *mot, 1))
        (_, here) = gca_walk(lm, topo, [session.start.q, q], tol=tol)
        assert here.derived.task.task == in_plane
        assert here.result.kind == expected, (d, here.result)
        assert here.task_determined is spans, d
        assert loop_verdict(lm, q, session.generic, tol=tol).singular is (d == 0.0)


def test_a_named_task_must_determine_the_platform_motion(fivebar) -> None:  # type: ignore[no-untyped-def]
    """The task a user names is checked against the platform's motions: rod_2's origin
    (an elbow) moves on a circle, so its two coordinates do not determine the pose."""
    bar, session, topo = fivebar
    lm = session.model
    in_plane = tuple("xyz"[k] for k in range(3) if abs(bar.normal[k]) < 1e-9)
    with pytest.raises(TopologyError, match=r"does not determine the platform's motion"):
        gca_walk(lm, topo, [session.start.q], tol=1e-9, task=in_plane)
    named = find_topology(lm, point="closedloop1_A")
    (first,) = gca_walk(lm, named, [session.start.q], tol=1e-9, task=in_plane)
    assert first.derived.task.task == in_plane
    with pytest.raises(TopologyError, match=r"not on platform 'rod_2'"):
        find_topology(lm, point="closedloop1_B")
    with pytest.raises(TopologyError, match=r"no frame 'closedloop1_D' \(did you mean"):
        find_topology(lm, point="closedloop1_D")
