"""Idle spins (issue #22, item 8): a cluster of bodies held by two joints that turns
about a line, every other body still, is idle (gcasing.verdict.loopsing.idle_basis); checked
against spins built by hand from the geometry of tests/data/synthetic-loops/cross_4bar
(README there) and against the design mobility of Gepetto's files."""

from __future__ import annotations

import numpy as np
import pytest

from gcasing.model.loop_files import read_loop_model
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import idle_basis, loop_verdict

SYNTHETIC = "tests/data/synthetic-loops"
GEPETTO = "tests/data/example-parallel-robots"


def _in_span(lm, q, by_name: dict[str, float]) -> float:  # type: ignore[no-untyped-def]
    """The distance of a joint motion (unit norm, scaled coordinates) from the span
    of the idle basis at ``q``."""
    from gcasing.verdict.loop_jacobian import _scaled

    _, norms, cols = _scaled(lm, q)
    v = lm.velocity(by_name)[cols] * norms
    v /= np.linalg.norm(v)
    idle = idle_basis(lm, q)
    return float(np.linalg.norm(v - idle @ (idle.T @ v)))


def _others_still(lm, q, by_name: dict[str, float], moving: set[str]) -> float:  # type: ignore[no-untyped-def]
    """The largest displacement per unit step (link placements) of a link with mass
    outside ``moving``, and the loop residual, along a step of 1e-6 of the motion."""
    import pinocchio as pin

    m = lm.model
    data = m.createData()
    pin.forwardKinematics(m, data, q)
    before = [data.oMi[j].copy() for j in range(m.njoints)]
    h = 1e-6
    stepped = np.asarray(pin.integrate(m, q, h * lm.velocity(by_name)))
    pin.forwardKinematics(m, data, stepped)
    worst = float(np.linalg.norm(lm.residual(stepped))) / h
    for j in range(1, m.njoints):
        if str(m.names[j]) in moving or m.inertias[j].mass <= 1e-12:
            continue
        worst = max(worst, float(np.linalg.norm(pin.log6(before[j].inverse() * data.oMi[j]))) / h)
    return worst


def test_a_cross_between_a_ball_and_a_concentric_revolute_spins_idly() -> None:
    """cross_4bar: a four-bar (mobility 1) whose coupler hangs from the crank by a cross
    between a ball at A = (0, 0.1, 0) (revolutes x, y, z, aligned with the base at
    q = 0) and a revolute about x through A. Two spins, built by hand: the cross alone
    about x through A (ball_x +1, free_r −1: the coupler still), and cross and coupler
    together about AB, AB = (0.3, 0.05, 0) (the ball's rates along AB, free_r still)."""
    lm = read_loop_model(f"{SYNTHETIC}/cross_4bar.urdf")
    session = LoopSession.open(lm)
    q = session.start.q
    assert (session.generic.mobility, session.generic.actuated_rank) == (1, 1)
    verdict = loop_verdict(lm, q, session.generic)
    assert (verdict.kind, verdict.mobility, verdict.idle) == ("none", 1, 2)
    cross = {"ball_x": 1.0, "free_r": -1.0}
    u = np.array([0.3, 0.05, 0.0]) / np.linalg.norm([0.3, 0.05, 0.0])
    rod = {"ball_x": u[0], "ball_y": u[1], "ball_z": u[2]}
    for motion, moving in ((cross, {"ball_z"}), (rod, {"ball_z", "free_r"})):
        assert _others_still(lm, q, motion, moving) < 1e-4
        assert _in_span(lm, q, motion) < 1e-9
    # The four-bar's own motion is not idle.
    assert _in_span(lm, q, {"mot": 1.0}) > 0.1


def test_a_revolute_off_the_ball_centre_leaves_a_motion_of_the_mechanism() -> None:
    """cross_4bar_offset: the revolute's axis misses the ball's centre by 0.3 mm. The
    hand-built spin of the cross then drags the coupler (its point A moves on a circle
    of radius 3e-4 m), so it is a motion of the mechanism (mobility 2), and only the
    rod's spin about AB is idle."""
    lm = read_loop_model(f"{SYNTHETIC}/cross_4bar_offset.urdf")
    session = LoopSession.open(lm)
    q = session.start.q
    verdict = loop_verdict(lm, q, session.generic)
    assert (session.generic.mobility, verdict.mobility, verdict.idle) == (2, 2, 1)
    cross = {"ball_x": 1.0, "free_r": -1.0}
    assert _others_still(lm, q, cross, {"ball_z"}) > 1e-4  # the hand spin is not closed
    assert _in_span(lm, q, cross) > 1e-3


def test_a_body_held_by_one_joint_is_no_spin() -> None:
    """pendulum_5bar: a pendulum on a revolute of crank1 turns about a line with every
    other body still, but it is held by that joint alone: a degree of freedom of the
    mechanism (mobility 3 for 2 motors: under-actuated), not an idle spin."""
    lm = read_loop_model(f"{SYNTHETIC}/pendulum_5bar.urdf")
    session = LoopSession.open(lm)
    q = session.start.q
    assert _others_still(lm, q, {"swing": 1.0}, {"swing"}) < 1e-4
    assert _in_span(lm, q, {"swing": 1.0}) > 0.5
    verdict = loop_verdict(lm, q, session.generic)
    assert (session.generic.mobility, verdict.actuation) == (3, "under")


@pytest.mark.parametrize(
    "robot", ["5bar_linkage", "5bar_linkage_iso6d", "cassie_like", "digit_like", "robot_delta"]
)
def test_the_gepetto_files_keep_their_design_mobility(robot: str) -> None:
    """Files with no cross spin keep the counts they had before the spin rule (measured
    on main before it: each generic mobility and actuated rank equal to its number of
    motors, the design's): the spins of their rods, which the rule finds now, stay
    idle."""
    lm = read_loop_model(f"{GEPETTO}/{robot}/robot.urdf")
    g = LoopSession.open(lm).generic
    assert g.mobility == g.actuated_rank == len(lm.actuated)


SPIN_ROD = """<mujoco model="spin">
  <worldbody>
    <site name="s0" pos=".2 .2 .3"/>
    <body name="crank"><joint name="crank" axis="0 0 1"/>
      <geom type="capsule" size=".01" fromto="0 0 0 .1 0 0"/>
      <body name="rod" pos=".1 0 0"><joint name="ball" type="ball"/>
        <geom type="capsule" size=".01" fromto="0 0 0 0 .2 .1"/>
        <site name="off" pos=".02 .1 .05"/><site name="on" pos="0 .1 .05"/>
      </body>
    </body>
  </worldbody>
  <equality><connect body1="rod" body2="world" anchor="0 .2 .1"/></equality>
  <tendon><spatial name="t"><site site="s0"/><site site="SITE"/></spatial></tendon>
  <actuator><motor joint="crank"/><motor tendon="t"/></actuator>
</mujoco>
"""


@pytest.mark.parametrize(("site", "driven"), [("off", True), ("on", False)])
def test_a_spin_a_tendon_drives_is_no_idle_motion(tmp_path, site: str, driven: bool) -> None:  # type: ignore[no-untyped-def]
    """A rod between a ball (on a crank the pin locks) and a pin to the ground spins
    about the line through both centres: one motion (MuJoCo's nullity of its equality
    rows). A muscle from the ground to a site on the rod off that line changes length
    as it spins (MuJoCo's own ``actuator_moment`` row against the spin's ``qvel`` is not
    zero), so the spin is a motion the tendon drives, not an idle one; from a site on
    the line it is idle. Both read idle 1 when only joint actuators counted."""
    import mujoco

    from tests import mujoco_oracle as mo

    path = tmp_path / "rod.xml"
    path.write_text(SPIN_ROD.replace("SITE", site))
    model = mo.compile_without_files(path)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    moment = mo.actuator_moment(model, data)
    axis = np.array([0.0, 0.2, 0.1]) / np.linalg.norm([0.0, 0.2, 0.1])
    spin = np.concatenate([[0.0], axis])  # qvel: the crank still, the ball turning about it
    assert (abs(float(moment[1] @ spin)) > 1e-3) is driven
    assert mo.nullity(path).nullity == 1
    lm = read_loop_model(path)
    verdict = LoopSession.open(lm).at({}).verdict
    assert verdict is not None
    assert (verdict.mobility, verdict.idle) == ((1, 0) if driven else (0, 1))
