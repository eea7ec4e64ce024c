"""Closed-loop files read as the ecosystem writes them: URDF + loop sidecar, MJCF.

Every peer file (tests/data/example-parallel-robots, tests/data/pinocchio; sources and
licences beside them) loads unchanged, mounts, and gets a verdict. Independent checks:
the closure Jacobian against a central difference of the residual and against
Pinocchio's own constraint Jacobian (MJCF); idle motions against a finite difference of
the link placements; the 5-bar's singular sets against the closed forms of
tests/loop_oracles.py (copied from the wt-e worktree: Gosselin and Angeles 1990's
five-bar, circle intersections), at generic points and at a distance d off them.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.errors import BrokenReferenceError, DescriptionError
from gcasing.model.loop_files import read_loop_model
from gcasing.model.mounting import MountingError, mount
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import loop_verdict
from tests import loop_oracles as oracles

DATA = Path(__file__).resolve().parent / "data"
EPR = DATA / "example-parallel-robots"
URDF_PEERS = ["5bar_linkage", "5bar_linkage_iso6d", "cassie_like", "digit_like", "robot_delta"]
FIVEBAR = EPR / "5bar_linkage" / "robot.urdf"
MJCF = DATA / "pinocchio" / "closed_chain.xml"
PEERS = [EPR / r / "robot.urdf" for r in URDF_PEERS] + [MJCF]
runner = CliRunner()


@pytest.fixture(scope="module")
def sessions() -> dict[str, LoopSession]:
    return {str(p): LoopSession.open(read_loop_model(p)) for p in PEERS}


def _fd_jacobian(lm, q, h=1e-6):  # type: ignore[no-untyped-def]
    import pinocchio as pin

    K = np.zeros((lm.rows, lm.model.nv))
    for k in lm.dofs():
        v = np.zeros(lm.model.nv)
        v[k] = h
        plus = lm.residual(np.asarray(pin.integrate(lm.model, q, v)))
        minus = lm.residual(np.asarray(pin.integrate(lm.model, q, -v)))
        K[:, k] = (plus - minus) / (2 * h)
    return K


@pytest.mark.parametrize("path", PEERS, ids=lambda p: p.parent.name)
def test_peer_mounts_and_gets_a_verdict(path: Path, sessions: dict[str, LoopSession]) -> None:
    s = sessions[str(path)]
    lm = s.model
    # The files are not closed as given (gaps measured), and close to roundoff.
    assert max(s.start.residual) < 1e-9
    assert np.linalg.norm(lm.residual(s.start.q)[:3]) < 1e-9
    verdict = loop_verdict(lm, s.start.q, s.generic)
    if lm.source == "urdf+sidecar":
        # Every URDF peer is regular and fully actuated at its mounted configuration:
        # its generic mobility is its number of motors (name_mot).
        assert verdict.kind == "none", verdict
        assert verdict.actuation == "full"
        assert verdict.mobility == len(lm.actuated)
    else:
        # No <actuator> in the MJCF file: under-actuated, the achilles rods' spins idle.
        assert lm.actuated == ()
        assert verdict.actuation == "under"
        assert verdict.idle == 2


@pytest.mark.parametrize("path", PEERS, ids=lambda p: p.parent.name)
def test_closure_jacobian_is_the_residual_derivative(
    path: Path, sessions: dict[str, LoopSession]
) -> None:
    import pinocchio as pin

    lm = sessions[str(path)].model
    rng = np.random.default_rng(3)
    closed = sessions[str(path)].start.q
    v = np.zeros(lm.model.nv)
    v[lm.dofs()] = rng.uniform(-0.3, 0.3, len(lm.dofs()))
    for q in (closed, np.asarray(pin.integrate(lm.model, closed, v))):  # closed, and open
        K = lm.jacobian(q)
        assert np.max(np.abs(K - _fd_jacobian(lm, q))) < 1e-7


def test_mjcf_jacobian_matches_pinocchio_constraints(sessions: dict[str, LoopSession]) -> None:
    """Pinocchio's own point-anchor constraint Jacobians (after ``calc``) give the same
    velocity of every loop's gap (up to the frame they are written in). (gcasing reads
    the file with MuJoCo's compiler and rebuilds the tree, :mod:`gcasing.model.mjcf`: the same
    joints in the same order on this file; Pinocchio lists the constraints in another
    order, so each is matched to the loop joining the same two joints.)"""
    import pinocchio as pin

    lm = sessions[str(MJCF)].model
    q = sessions[str(MJCF)].start.q
    model, points, frames = pin.buildModelAndConstraintsFromMJCF(str(MJCF))
    assert len(points) == 4 and len(frames) == 0
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    K = lm.jacobian(q)
    V = np.random.default_rng(0).normal(size=(model.nv, 6))
    V[:6] = 0.0  # the free flyer is held (the loops are internal)
    ends = [
        (
            int(lm.model.frames[lm.frame_ids[x.frame_a]].parentJoint),
            int(lm.model.frames[lm.frame_ids[x.frame_b]].parentJoint),
        )
        for x in lm.loops
    ]
    assert list(model.names) == list(lm.model.names)
    for constraint in points:
        k = ends.index((int(constraint.joint1_id), int(constraint.joint2_id)))
        cdata = constraint.createData()
        constraint.calc(model, data, cdata)
        J = constraint.jacobian(model, data, cdata)
        ours = np.linalg.norm(K[3 * k : 3 * k + 3] @ V, axis=0)
        assert np.allclose(np.linalg.norm(J @ V, axis=0), ours, atol=1e-12, rtol=1e-9)


@pytest.mark.parametrize("path", PEERS, ids=lambda p: p.parent.name)
def test_idle_motions_only_spin(path: Path, sessions: dict[str, LoopSession]) -> None:
    """Each idle motion: a finite step along it keeps the loops closed (to second order),
    moves no actuated joint, and each link with mass it moves (link placements, not
    ``data.J``) turns about a line (a pure rotation: its displacement's pitch
    vanishes; a basis vector may combine the spins of several clusters)."""
    import pinocchio as pin

    s = sessions[str(path)]
    lm, q = s.model, s.start.q
    verdict = loop_verdict(lm, q, s.generic)
    data = lm.model.createData()
    pin.forwardKinematics(lm.model, data, q)
    before = [data.oMi[j].copy() for j in range(lm.model.njoints)]
    for motion in verdict.idle_motions:
        assert not {key.partition("[")[0] for key in motion} & set(lm.actuated)
        v = lm.velocity(motion)
        h = 1e-5
        stepped = np.asarray(pin.integrate(lm.model, q, h * v))
        assert np.linalg.norm(lm.residual(stepped)) < 1e-8
        pin.forwardKinematics(lm.model, data, stepped)
        moves = []
        for j in range(1, lm.model.njoints):
            if lm.model.inertias[j].mass <= 1e-12:
                continue
            # The world displacement of the link (v at the world origin; ω), per step.
            moved = pin.log6(data.oMi[j] * before[j].inverse()).vector / h
            if np.linalg.norm(moved) > 1e-4:
                moves.append(moved)
        # A basis vector may combine the spins of several clusters: every moving link
        # turns, and links that move alike (a cluster) are few.
        for moved in moves:
            linear, angular = moved[:3], moved[3:]
            assert abs(linear @ angular) < 1e-4 * (angular @ angular) * lm.length_scale


def test_fivebar_idle_cut_pin_is_not_a_singularity(sessions: dict[str, LoopSession]) -> None:
    """The 6d cut duplicates the end pin on both sides: K_p always has a null vector
    (the two cut joints counter-rotating), so a plain rank test of K_p would call every
    pose singular; the idle rule does not."""
    s = sessions[str(FIVEBAR)]
    lm, q = s.model, s.start.q
    K = lm.jacobian(q)
    passive = lm.dofs([j for j in lm.joints if j not in lm.actuated])
    sigma = np.linalg.svd(K[:, passive], compute_uv=False)
    assert sigma[-1] < 1e-12 * sigma[0]  # the naive test: singular
    verdict = loop_verdict(lm, q, s.generic)
    assert verdict.kind == "none" and verdict.idle == 1
    assert set(verdict.idle_motions[0]) == {"closedloop1_A", "closedloop1_B"}


# --- the planar 5-bar against closed forms -----------------------------------------------


@pytest.fixture(scope="module")
def fivebar() -> tuple[oracles.FiveBar, LoopSession]:
    return oracles.fivebar_from_urdf(FIVEBAR), LoopSession.open(read_loop_model(FIVEBAR))


def _verdict_at(bar, session, mot, branch, tol):  # type: ignore[no-untyped-def]
    angles = oracles.fivebar_closed_configuration(bar, *mot, branch)
    q = session.model.configuration(angles)
    assert np.linalg.norm(session.model.residual(q)) < 1e-12  # the oracle closes our loop
    return loop_verdict(session.model, q, session.generic, tol=tol), angles


SETS = [
    ("parallel", -1.0, 1),
    ("parallel", -0.6, 1),
    ("serial1", -1.0, 1),
    ("serial1", -0.3, 1),
    ("serial2", 0.3, 1),
    ("serial2", 2.0, 1),
]


@pytest.mark.parametrize(("kind", "t", "branch"), SETS)
def test_fivebar_singular_sets(kind: str, t: float, branch: int, fivebar) -> None:  # type: ignore[no-untyped-def]
    """On the set (d = 0) the verdict is that kind; d = 1e-3 and 1e-4 off it, regular,
    the vanishing measure ∝ d. The oracle's points on the parallel set are tangent
    circle intersections, accurate to ~1e-8 (the square root of roundoff): the tolerance
    is 1e-6 here, far below the measure at d = 1e-4 (~1e-5)."""
    bar, session = fivebar
    expected = "parallel" if kind == "parallel" else "serial"
    tol = 1e-6
    on, angles = _verdict_at(
        bar, session, oracles.fivebar_singular_actuators(bar, kind, t, branch), branch, tol
    )
    conditions = oracles.fivebar_conditions(bar, angles)
    assert abs(conditions[{"parallel": 0, "serial1": 1, "serial2": 2}[kind]]) < 1e-7
    assert on.kind == expected, on
    measures = []
    for d in (1e-3, 1e-4):
        off, _ = _verdict_at(
            bar, session, oracles.fivebar_offset(bar, kind, t, d, branch), branch, tol
        )
        assert off.kind == "none", (d, off)
        measures.append(off.sigma_parallel if kind == "parallel" else off.sigma_serial)
    assert 8.0 < measures[0] / measures[1] < 12.0  # linear in d
    if kind == "parallel":
        # Actuators locked: the uncontrolled motion is passive (elbows and cut joints).
        assert on.uncontrolled and not set(on.uncontrolled) & {"mot1", "mot2"}
    else:
        # The stretched/folded leg moves alone with the cut frame still.
        leg = bar.legs[0] if kind == "serial1" else bar.legs[1]
        other = bar.legs[1] if kind == "serial1" else bar.legs[0]
        assert {leg.motor, leg.elbow} <= set(on.held)
        assert not {other.motor, other.elbow} & set(on.held)


def test_fivebar_locked_motor_dead_points_are_parallel(fivebar) -> None:  # type: ignore[no-untyped-def]
    """With mot1 locked the 5-bar is a 4-bar driven by mot2; its dead points
    (transmission angle 0 or π: Uicker, Pennock, Shigley) are on the parallel set."""
    bar, session = fivebar
    mot1 = -0.2
    four, offset = oracles.fourbar_from_fivebar(bar, mot1)
    dead = oracles.fourbar_dead_points(four)
    assert dead.size
    sign = bar.legs[1].signs[0]
    found = 0
    for theta in dead:
        mot2 = sign * (theta - offset)
        for branch in (1, -1):
            try:
                verdict, angles = _verdict_at(bar, session, (mot1, mot2), branch, 1e-6)
            except ValueError:
                continue
            assert abs(oracles.fivebar_conditions(bar, angles)[0]) < 1e-6
            assert "parallel" in verdict.kind
            found += 1
            break
    assert found


# --- mounting and scans ------------------------------------------------------------------


def test_mounting_with_actuators_matches_the_closed_form(fivebar) -> None:  # type: ignore[no-untyped-def]
    """Mounting nearest the file's configuration with the motors held gives the closed
    form's joint values (on the branch it lands on)."""
    bar, session = fivebar
    lm = session.model
    pose = session.at({"mot1": 0.3, "mot2": -0.2})
    assert pose.status == "closed"
    got = lm.joint_values(pose.mounting.q, [bar.legs[0].elbow, bar.legs[1].elbow])
    best = min(
        abs(
            got[bar.legs[0].elbow]
            - oracles.fivebar_closed_configuration(bar, 0.3, -0.2, b)[bar.legs[0].elbow]
        )
        for b in (1, -1)
    )
    assert best < 1e-9


def test_unreachable_actuators_refused(fivebar) -> None:  # type: ignore[no-untyped-def]
    _, session = fivebar
    with pytest.raises(MountingError, match=r"no closed configuration found with mot1=1\.5"):
        mount(session.model, session.start.q, {"mot1": 1.5, "mot2": -1.5})


def run(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


@pytest.mark.parametrize("path", PEERS, ids=lambda p: p.parent.name)
def test_cli_check_and_scan_every_peer(path: Path, sessions: dict[str, LoopSession]) -> None:
    code, out, _ = run("check", path, "--format", "json")
    document = json.loads(out)
    assert document["mounting"]["residual"]["position_m"] < 1e-9
    assert "Grassmann-Cayley" in document["note"]
    (row,) = document["poses"]
    assert code == (0 if row["verdict"] == "regular" else 1)
    actuators = sessions[str(path)].model.actuated
    if not actuators:
        return
    start = row["actuators"]
    ranges = [f"--range={a}={start[a] - 0.05}:{start[a] + 0.05}:2" for a in actuators[:2]]
    code, out, _ = run("scan", path, *ranges, "--format", "json")
    rows = json.loads(out)["poses"]
    assert len(rows) == 4 and all(r["status"] == "closed" for r in rows)
    assert code == (0 if all(r["verdict"] == "regular" for r in rows) else 1)


def test_cli_table_and_actuators() -> None:
    code, out, _ = run("check", FIVEBAR, "--actuators", "mot1=0.3,mot2=-0.2")
    assert code == 0
    assert "[mot1=0.3, mot2=-0.2] regular" in out
    assert "idle motion 1 (not a singularity): closedloop1_A" in out


def _one_line(*args: object) -> str:
    code, out, err = run(*[str(a) for a in args])
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    return lines[0]


def _copy_fivebar(tmp_path: Path, sidecar: str) -> Path:
    shutil.copy(FIVEBAR, tmp_path / "robot.urdf")
    (tmp_path / "robot.yaml").write_text(sidecar)
    return tmp_path / "robot.urdf"


def test_bad_sidecar_frame(tmp_path: Path) -> None:
    urdf = _copy_fivebar(
        tmp_path,
        "closed_loop: [['closedloop1_A', 'closedloop_B']]\n"
        "type: ['6d']\nname_mot: ['mot1', 'mot2']\n",
    )
    line = _one_line("check", urdf)
    assert (
        "closed_loop[1]: no frame 'closedloop_B'" in line
        and "did you mean 'closedloop1_B'" in line
    )
    with pytest.raises(BrokenReferenceError):
        read_loop_model(urdf)


def test_bad_sidecar_actuator(tmp_path: Path) -> None:
    urdf = _copy_fivebar(
        tmp_path,
        "closed_loop: [['closedloop1_A', 'closedloop1_B']]\n"
        "type: ['6d']\nname_mot: ['mot1', 'mot3']\n",
    )
    line = _one_line("check", urdf)
    assert "name_mot: no joint 'mot3'" in line and "did you mean" in line


def test_bad_sidecar_key_and_type(tmp_path: Path) -> None:
    urdf = _copy_fivebar(tmp_path, "closed_loops: []\n")
    assert "unknown key 'closed_loops'" in _one_line("check", urdf)
    urdf = _copy_fivebar(
        tmp_path, "closed_loop: [['closedloop1_A', 'closedloop1_B']]\ntype: ['7d']\n"
    )
    assert "type[1]: expected one of 6d, 3d, 5d, cylindrical, planar, revolute, got '7d'" in (
        _one_line("check", urdf)
    )


def test_missing_sidecar(tmp_path: Path) -> None:
    shutil.copy(FIVEBAR, tmp_path / "arm.urdf")
    assert "no loop sidecar" in _one_line("check", tmp_path / "arm.urdf")
    # --loops names one elsewhere.
    code, _, _ = run(
        "check", tmp_path / "arm.urdf", "--loops", EPR / "5bar_linkage" / "robot.yaml"
    )
    assert code == 0


def test_xacro_refused(tmp_path: Path) -> None:
    xacro = tmp_path / "model.xacro"
    xacro.write_text("<robot/>")
    assert "expand it first (xacro model.xacro > model.urdf)" in _one_line("check", xacro)
    with pytest.raises(DescriptionError, match="xacro"):
        read_loop_model(xacro)


def test_non_closable_configuration() -> None:
    line = _one_line("check", FIVEBAR, "--actuators", "mot1=1.5,mot2=-1.5")
    assert "no closed configuration found with mot1=1.5, mot2=-1.5 held" in line


def test_pose_options_refused() -> None:
    assert "takes --actuators" in _one_line("check", FIVEBAR, "--pose", "0,0,0")
    assert "--loops and --configuration are for closed-loop files" in _one_line(
        "check", "robots/3-upu.yaml", "--configuration", "a=1"
    )


def test_not_mjcf_and_bad_options(tmp_path: Path) -> None:
    xml = tmp_path / "model.xml"
    xml.write_text("<robot name='x'/>")
    assert "is not MJCF: its root element is <robot>" in _one_line("check", xml)
    xml.write_text(
        "<mujoco><worldbody><body name='a'><joint name='j' type='hinge'/>"
        "<geom size='0.1'/></body></worldbody></mujoco>"
    )
    assert "no <equality> constraint and no tendon actuator: a tree" in _one_line("check", xml)
    assert "unknown name 'mot3'" in _one_line("check", FIVEBAR, "--actuators", "mot3=0.1")
    assert "--configuration" in _one_line("check", FIVEBAR, "--configuration", "nope=1")


def test_configuration_option_starts_the_mounting_elsewhere() -> None:
    """Mounting from mot1 = 0.4 ends nearer 0.4 than mounting from the file's
    configuration does (mot1 = -0.034 there)."""
    code, out, _ = run("check", FIVEBAR, "--configuration", "mot1=0.4", "--format", "json")
    assert code == 0
    (row,) = json.loads(out)["poses"]
    _, out, _ = run("check", FIVEBAR, "--format", "json")
    (start,) = json.loads(out)["poses"]
    assert abs(row["actuators"]["mot1"] - 0.4) < abs(start["actuators"]["mot1"] - 0.4) - 0.1


# --- closure types: 5d (revolute), cylindrical, planar ---------------------------------

# (dim null(K) of a free 6-joint chain closed on a fixed frame, the relative twist of
# frame b (v at its origin; ω) that each leaves: which components stay free).
FREE_MOTIONS = {"6d": 0, "3d": 3, "5d": 1, "cylindrical": 2, "planar": 3}


def _chain_urdf(tmp_path: Path, kind: str) -> Path:
    """A 6-joint chain (prismatic x, y, z, then revolutes x, y, z about one point, every
    link with mass) from the base to frame ``b``, and frame ``a`` fixed on the base
    (tilted), with a sidecar joining them by ``kind``."""
    links, joints = ['<link name="base"/>'], []
    parent = "base"
    inertial = (
        '<inertial><mass value="1"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>'
    )
    for k, (kind_j, axis) in enumerate(
        [
            ("prismatic", "1 0 0"),
            ("prismatic", "0 1 0"),
            ("prismatic", "0 0 1"),
            ("revolute", "1 0 0"),
            ("revolute", "0 1 0"),
            ("revolute", "0 0 1"),
        ]
    ):
        child = f"l{k}"
        links.append(f'<link name="{child}">{inertial}</link>')
        joints.append(
            f'<joint name="j{k}" type="{kind_j}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="0.1 0.05 0" rpy="0 0 0"/>'
            f'<axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        )
        parent = child
    for name, on, xyz, rpy in (
        ("a", "base", "0.5 0.3 0.2", "0.3 -0.4 0.7"),
        ("b", parent, "0.05 -0.02 0.1", "-0.2 0.5 0.1"),
    ):
        links.append(f'<link name="{name}_link"/>')
        joints.append(
            f'<joint name="{name}" type="fixed"><parent link="{on}"/>'
            f'<child link="{name}_link"/><origin xyz="{xyz}" rpy="{rpy}"/></joint>'
        )
    urdf = tmp_path / f"chain_{kind}.urdf"
    urdf.write_text('<robot name="chain">' + "".join(links + joints) + "</robot>")
    (tmp_path / f"chain_{kind}.yaml").write_text(
        f"closed_loop: [[a, b]]\ntype: [{kind}]\nname_mot: []\n"
    )
    return urdf


@pytest.mark.parametrize("kind", [*FREE_MOTIONS, "revolute"])
def test_closure_types_jacobian_and_free_motions(tmp_path: Path, kind: str) -> None:
    """Each closure type: ``K`` is the central difference of the residual (closed and
    open configurations), and at a closed configuration it leaves the relative
    motions the joint allows: 5d (a revolute about z_a) one rotation about z_a,
    cylindrical that and a translation along z_a, planar a rotation about z_a and
    translations across it, by the relative twist of frame b (Pinocchio's frame
    Jacobian, not ``K``)."""
    import pinocchio as pin

    lm = read_loop_model(_chain_urdf(tmp_path, kind))
    rng = np.random.default_rng(11)
    q_open = rng.uniform(-0.6, 0.6, lm.model.nq)
    closed = mount(lm, q_open)
    assert np.max(np.abs(lm.scaled(lm.residual(closed.q)))) < 1e-10
    for q in (q_open, closed.q):
        assert np.max(np.abs(lm.jacobian(q) - _fd_jacobian(lm, q))) < 1e-7
    K = lm.jacobian(closed.q)
    kind = {"revolute": "5d"}.get(kind, kind)
    _, s, vt = np.linalg.svd(K)
    assert s[-1] > 1e-6  # the rows are independent
    null = vt[lm.rows :].T
    assert null.shape[1] == FREE_MOTIONS[kind]
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    lm.residual(closed.q)
    J_b = pin.getFrameJacobian(lm.model, lm.data, lm.frame_ids["b"], world)
    z = lm.data.oMf[lm.frame_ids["a"]].rotation[:, 2]
    twists = J_b @ null  # frame a is fixed: b's twist is the relative one
    v, w = twists[:3], twists[3:]
    if kind == "3d":  # a spherical joint: any rotation about b's origin
        assert np.allclose(v, 0, atol=1e-9)
    elif null.shape[1]:
        # rotation only about z_a
        assert np.allclose(w - np.outer(z, z @ w), 0, atol=1e-9)
        along = np.outer(z, z @ v)
        if kind == "5d":
            assert np.allclose(v, 0, atol=1e-9)
        if kind == "cylindrical":
            assert np.allclose(v - along, 0, atol=1e-9)
        if kind == "planar":
            assert np.allclose(along, 0, atol=1e-9)
    # and each free motion of the joint is there (rank of the twists)
    assert np.linalg.matrix_rank(twists, tol=1e-9) == FREE_MOTIONS[kind]


def test_fivebar_5d_end_frees_the_knee(tmp_path: Path) -> None:
    """Gepetto's 5-bar with its two cut revolutes made fixed: a ``6d`` loop locks the
    end joint (mobility 1: a four-bar), a ``5d`` loop about the frames' z axis (the
    axis of the removed revolutes) restores it (mobility 2, as the original file, no
    idle motion left), and closes at the same end point for the same actuators."""
    text = FIVEBAR.read_text(encoding="utf-8")
    for joint in ("closedloop1_A", "closedloop1_B"):
        old = f'<joint name="{joint}" type="revolute">'
        assert old in text
        text = text.replace(old, f'<joint name="{joint}" type="fixed">')
    urdf = tmp_path / "five.urdf"
    urdf.write_text(text)
    original = LoopSession.open(read_loop_model(FIVEBAR))
    mobility = {}
    for kind in ("6d", "5d"):
        (tmp_path / "five.yaml").write_text(
            f"closed_loop: [[closedloop1_A, closedloop1_B]]\ntype: [{kind}]\n"
            "name_mot: [mot1, mot2]\n"
        )
        s = LoopSession.open(read_loop_model(urdf))
        mobility[kind] = s.generic.mobility
        if kind == "5d":
            pose = s.at({"mot1": 0.3, "mot2": -0.2})
            ref = original.at({"mot1": 0.3, "mot2": -0.2})
            assert pose.verdict is not None and pose.verdict.kind == "none"
            assert pose.verdict.idle == 0 and ref.verdict is not None and ref.verdict.idle == 1
            lm, lm0 = s.model, original.model
            lm.residual(pose.mounting.q)
            lm0.residual(ref.mounting.q)
            p = lm.data.oMf[lm.frame_ids["closedloop1_A"]].translation
            p0 = lm0.data.oMf[lm0.frame_ids["closedloop1_A"]].translation
            assert np.linalg.norm(p - p0) < 1e-9
    assert mobility == {"6d": 1, "5d": 2}
    assert original.generic.mobility == 2


# --- mounting: the nearest closed configuration ------------------------------------


@pytest.mark.parametrize("name", ["5bar_linkage", "robot_delta", "cassie_like"])
def test_mounting_is_a_local_minimum_of_the_distance(name: str) -> None:
    """The mounted configuration is closed to the stated accuracy, and no nearby closed
    configuration is nearer the file's: steps of 1e-3 and 1e-2 along each direction of
    null(K) (± each basis vector and random combinations), closed again without the
    pull-back, never shorten :func:`distance` (beyond roundoff). The plain Gauss–Newton
    closure (first-order nearest) is never nearer."""
    import pinocchio as pin

    from gcasing.model.loops import CLOSURE_TOL
    from gcasing.model.mounting import distance

    lm = read_loop_model(EPR / name / "robot.urdf")
    q0 = lm.file_configuration()
    m = mount(lm, q0)
    assert np.max(np.abs(lm.scaled(lm.residual(m.q)))) <= CLOSURE_TOL
    assert m.distance == pytest.approx(distance(lm, q0, m.q), rel=1e-12)
    assert m.distance <= mount(lm, q0, nearest=False).distance + 1e-12

    free = lm.dofs()
    K = lm.scaled(lm.jacobian(m.q))[:, free]
    _, s, vt = np.linalg.svd(K)
    N = vt[int(np.sum(s > 1e-9 * s[0])) :].T
    rng = np.random.default_rng(5)
    directions = [*N.T, *(-N.T), *(N @ rng.normal(size=(N.shape[1], 6))).T]
    for h in (1e-3, 1e-2):
        for d in directions:
            v = np.zeros(lm.model.nv)
            v[free] = h * d / np.linalg.norm(d)
            near = mount(lm, np.asarray(pin.integrate(lm.model, m.q, v)), nearest=False)
            assert distance(lm, q0, near.q) >= m.distance - 1e-9


# --- scans: outputs at parity with robot files --------------------------------------

# A regular region of the 5-bar (relative σ 0.047 to 0.1): one assembly mode throughout.
SCAN = ["--range", "mot1=0.2:0.5:4", "--range", "mot2=-0.4:-0.1:3"]


def _csv_rows(text: str) -> list[dict[str, str]]:
    import csv
    import io

    return list(csv.DictReader(io.StringIO(text)))


def test_scan_rows_csv_json_and_stdout_agree_in_grid_order(tmp_path: Path) -> None:
    """``--out rows.csv``, ``--out rows.json`` and ``--format csv|json`` hold the same
    rows, in row-major grid order (the actuator values np.linspace gives), and each
    row's measure is the one a pose mounted on its own from the file's closed
    configuration gets (the continuation keeps the assembly mode)."""
    code, _, _ = run("scan", FIVEBAR, *SCAN, "--out", tmp_path / "rows.csv")
    assert code == 0
    rows = _csv_rows((tmp_path / "rows.csv").read_text())
    code, out, _ = run("scan", FIVEBAR, *SCAN, "--format", "csv")
    assert code == 0 and _csv_rows(out) == rows
    assert run("scan", FIVEBAR, *SCAN, "--out", tmp_path / "rows.json")[0] == 0
    document = json.loads((tmp_path / "rows.json").read_text())
    code, out, _ = run("scan", FIVEBAR, *SCAN, "--format", "json")
    assert json.loads(out)["poses"] == document["poses"]
    assert document["summary"]["poses"] == 12 and document["summary"]["failing"] == 0
    grid = [(a, b) for a in np.linspace(0.2, 0.5, 4) for b in np.linspace(-0.4, -0.1, 3)]
    assert [(float(r["mot1"]), float(r["mot2"])) for r in rows] == grid
    session = LoopSession.open(read_loop_model(FIVEBAR))
    for row, pose in zip(rows, document["poses"], strict=True):
        assert pose["actuators"] == {"mot1": float(row["mot1"]), "mot2": float(row["mot2"])}
        alone = session.at({"mot1": float(row["mot1"]), "mot2": float(row["mot2"])})
        assert alone.verdict is not None
        assert float(row["measure"]) == pytest.approx(alone.verdict.measure, rel=1e-6)
        assert float(row["residual_m"]) < 1e-9


def test_scan_margin_github_and_exit_code(tmp_path: Path) -> None:
    """``--margin``: the poses whose sigma_ratio (the CSV's measure column) is below it
    fail, one ``::error`` each, exit 1; the table lists them."""
    code, out, _ = run("scan", FIVEBAR, *SCAN, "--format", "csv")
    measures = [float(r["measure"]) for r in _csv_rows(out)]
    margin = float(np.median(measures))
    below = sum(m < margin for m in measures)
    assert 0 < below < len(measures)
    code, out, _ = run("scan", FIVEBAR, *SCAN, "--margin", str(margin), "--format", "github")
    assert code == 1
    errors = [line for line in out.splitlines() if line.startswith("::error")]
    assert len(errors) == below and all("below the margin" in e for e in errors)
    assert out.splitlines()[-1].startswith("::notice") and f"{below} failing" in out
    code, out, _ = run("scan", FIVEBAR, *SCAN, "--margin", str(margin))
    assert code == 1 and f"failing {below}" in out and out.count("below the margin") == below
    assert run("scan", FIVEBAR, *SCAN)[0] == 0
    code, out, _ = run("check", FIVEBAR, "--actuators", "mot1=0.3,mot2=-0.2", "-f", "github")
    assert code == 0 and out.startswith("::notice") and "1 poses" in out


def test_scan_out_is_written_whole_or_not_at_all(tmp_path: Path) -> None:
    """A scan that fails on its second file leaves an existing ``--out`` as it was and
    no partial file."""
    rows = tmp_path / "rows.csv"
    rows.write_text("old\n")
    bad = _copy_fivebar(tmp_path, "closed_loop: [[closedloop1_A, nowhere]]\n")
    code, _, err = run("scan", FIVEBAR, bad, "--range", "mot1=0:0.1:2", "--out", rows)
    assert code == 2 and "nowhere" in err
    assert rows.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.urdf", "robot.yaml", "rows.csv"]


def test_scan_refusals() -> None:
    assert "sigma_ratio only" in _one_line("scan", FIVEBAR, *SCAN, "--measure", "det")
    one_axis = ["--range", "mot1=0:0.1:3", "--plot", "m.png"]
    assert "--plot needs a 2-D scan" in _one_line("scan", FIVEBAR, *one_axis)
    assert "must end in .csv, .json or .parquet" in _one_line(
        "scan", FIVEBAR, *SCAN, "--out", "r.txt"
    )


def test_grid_poses_stream() -> None:
    """A grid of 10^12 poses is walked lazily (no limit on the count; memory per axis)."""
    import itertools
    from typing import cast

    from gcasing.io.poses import grid_from_ranges
    from gcasing.verdict.loopsession import grid_poses

    session = LoopSession.open(read_loop_model(FIVEBAR))
    ranges = ["mot1=-0.1:0.1:1000000", "mot2=-0.1:0.1:1000000"]
    grid = grid_from_ranges(ranges, cast("Any", session.actuator_space()))
    first = list(itertools.islice(grid_poses(session, grid), 3))
    assert [i for i, _ in first] == [0, 1, 2]
    assert all(p.status == "closed" for _, p in first)


def test_gate_of_a_closed_loop_design(tmp_path: Path) -> None:
    """``gate`` of a design whose robot is a closed-loop file: its workspace is the
    actuator ranges, and it fails the poses a scan with the same margin fails."""
    shutil.copy(FIVEBAR, tmp_path / "robot.urdf")
    shutil.copy(FIVEBAR.with_suffix(".yaml"), tmp_path / "robot.yaml")
    _, out, _ = run("scan", FIVEBAR, *SCAN, "--format", "csv")
    measures = [float(r["measure"]) for r in _csv_rows(out)]
    margin = float(np.median(measures))
    design = tmp_path / "d.yaml"
    design.write_text(
        "robot: robot.urdf\nworkspace:\n  mot1: [0.2, 0.5, 4]\n  mot2: [-0.4, -0.1, 3]\n"
        f"margin: {margin!r}\n"
    )
    code, out, _ = run("gate", design, "--format", "json")
    assert code == 1
    document = json.loads(out)
    assert document["summary"]["failing"] == sum(m < margin for m in measures)
    assert document["design"] == str(design)
    design.write_text("robot: robot.urdf\nposes:\n  - {mot1: 0.1, mot2: 0.2}\n")
    assert run("gate", design)[0] == 0
    design.write_text("robot: robot.urdf\nposes:\n  - {mot3: 0.1}\n")
    assert "poses.0: 'mot3' is not an actuator" in _one_line("gate", design)


def test_a_pose_file_of_actuator_values_is_streamed_and_a_bad_row_is_invalid(
    tmp_path: Path,
) -> None:
    # scan --poses and a gate's poses_file take closed-loop robots too: each row mounted
    # nearest the previous closed one, as a list of --actuators values would be.
    poses = tmp_path / "poses.csv"
    poses.write_text("mot1,mot2\n0.1,0.2\nnan,0\n0.2,0.1\n", encoding="utf-8")
    result = runner.invoke(app, ["scan", str(FIVEBAR), "--poses", str(poses), "-f", "json"])
    assert result.exit_code == 1, result.stderr  # the invalid row fails
    rows = json.loads(result.stdout)["poses"]
    assert [r["status"] for r in rows] == ["closed", "invalid", "closed"]
    assert "poses.csv:3, mot1: 'nan'" in rows[1]["message"]
    listed = runner.invoke(
        app,
        [
            "check",
            str(FIVEBAR),
            "--actuators",
            "mot1=0.1,mot2=0.2",
            "--actuators",
            "mot1=0.2,mot2=0.1",
            "-f",
            "json",
        ],
    )
    expected = [r for r in json.loads(listed.stdout)["poses"]]
    for got, want in zip([rows[0], rows[2]], expected, strict=True):
        assert got["actuators"] == want["actuators"]
        assert got["sigma_parallel"] == pytest.approx(want["sigma_parallel"], abs=1e-12)
    design = tmp_path / "design.yaml"
    design.write_text(f"robot: {FIVEBAR}\nposes_file: poses.csv\n", encoding="utf-8")
    gated = runner.invoke(app, ["gate", str(design), "-f", "json", "--root", str(EPR)])
    assert gated.exit_code == 1
    assert [r["status"] for r in json.loads(gated.stdout)["poses"]] == [
        "closed",
        "invalid",
        "closed",
    ]


SIDE = (
    "closed_loop: [['closedloop1_A', 'closedloop1_B']]\ntype: ['6d']\nname_mot: ['mot1', 'mot2']\n"
)


@pytest.mark.parametrize(
    "universal", ["CARDAN", "UJOINT_XY", "UJOINT_ZY", "UJOINT_YZ", "ujoint_zx"]
)
def test_sidecar_joint_types_rebuild_the_tree(universal: str, tmp_path: Path) -> None:
    """``joint_name``/``joint_type`` (example-parallel-robots' loader convention): at
    the neutral configuration every frame of the rebuilt tree is where the URDF's is;
    a SPHERICAL joint has three rates (a ball at the joint's origin), a ``UJOINT_AB``
    joint (``CARDAN``: the older ``UJOINT_XY``) is two revolutes about its frame's A
    then B axis (both through its origin; the loader takes ``joint_type[-2]`` then
    ``[-1]``), with a joint frame each; a FIXED one is gone. Checked against
    Pinocchio's own model of the unchanged URDF."""
    import pinocchio as pin

    urdf = _copy_fivebar(
        tmp_path,
        SIDE + "joint_name: [closedloop1_A, free1, free2]\n"
        f"joint_type: [SPHERICAL, {universal}, fixed]\n",
    )
    old, new = read_loop_model(FIVEBAR).model, read_loop_model(urdf).model
    d_old, d_new = old.createData(), new.createData()
    pin.framesForwardKinematics(old, d_old, pin.neutral(old))
    pin.computeJointJacobians(new, d_new, pin.neutral(new))
    pin.updateFramePlacements(new, d_new)
    letters = "XY" if universal == "CARDAN" else universal[-2:].upper()
    halves = [f"free1_{letter}" for letter in letters]
    frame = d_old.oMi[old.getJointId("free1")]
    for f in new.frames:
        name = str(f.name)
        placement = frame if name in halves else d_old.oMf[old.getFrameId(name)]
        np.testing.assert_allclose(
            d_new.oMf[new.getFrameId(name)].homogeneous, placement.homogeneous, atol=1e-12
        )
    names = [str(n) for n in new.names]
    assert "free2" not in names and set(halves) <= set(names)
    assert new.joints[new.getJointId("closedloop1_A")].nv == 3
    assert [new.existFrame(h) for h in halves] == [True, True]
    assert new.parents[new.getJointId(halves[1])] == new.getJointId(halves[0])
    for half, letter in zip(halves, letters, strict=True):
        joint = new.joints[new.getJointId(half)]
        twist = d_new.J[:, joint.idx_v]  # WORLD: (v at the origin; w)
        np.testing.assert_allclose(twist[3:], frame.rotation[:, "XYZ".index(letter)], atol=1e-12)
        # the axis passes through the joint's origin: v = -w x origin
        np.testing.assert_allclose(twist[:3], -np.cross(twist[3:], frame.translation), atol=1e-12)
    assert new.nv == old.nv - 1 + 2 + 1  # free2 gone, the ball +2, the universal joint +1


def test_sidecar_joint_the_urdf_lacks_is_a_warning(tmp_path: Path) -> None:
    """A ``joint_name`` the URDF lacks (disney_robot's ``left_spherical_free_foot``
    for ``left_sĥerical_free_foot``): ignored, as Gepetto's loader does, with one
    warning line on stderr naming the nearest joint; the analysis goes on."""
    urdf = _copy_fivebar(
        tmp_path, SIDE + "joint_name: [fre1, free2]\njoint_type: [SPHERICAL, FIXED]\n"
    )
    lm = read_loop_model(urdf)
    assert len(lm.warnings) == 1
    assert "joint_name[1]: no joint 'fre1'" in lm.warnings[0]
    assert "did you mean 'free1'" in lm.warnings[0]
    assert "free2" not in [str(n) for n in lm.model.names]  # the rest is applied
    result = runner.invoke(app, ["check", str(urdf)])
    assert result.exit_code == 0, result.output
    warned = [line for line in result.stderr.splitlines() if "warning" in line]
    assert len(warned) == 1 and "'fre1'" in warned[0], result.stderr
    document = json.loads(runner.invoke(app, ["check", str(urdf), "--format", "json"]).stdout)
    assert document["warnings"] == list(lm.warnings)


@pytest.mark.parametrize(
    ("extra", "says"),
    [
        ("joint_name: [free1]\njoint_type: [BALL]\n", "joint_type[1]: expected one of"),
        ("joint_name: [free1, free2]\njoint_type: [FIXED]\n", "one type per joint"),
        ("joint_name: [mot1]\njoint_type: [FIXED]\n", "'mot1' is actuated (name_mot)"),
        ("joint_name: [free1, free1]\njoint_type: [FIXED, FIXED]\n", "named twice"),
        ("joint_name: free1\njoint_type: [FIXED]\n", "joint_name: a list of names"),
    ],
)
def test_bad_sidecar_joint_types(extra: str, says: str, tmp_path: Path) -> None:
    line = _one_line("check", _copy_fivebar(tmp_path, SIDE + extra))
    assert "robot.yaml" in line and says in line, line
