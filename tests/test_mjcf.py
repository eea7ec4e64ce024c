"""MJCF files compiled by MuJoCo and rebuilt as gcasing's model (gcasing/model/mjcf.py),
checked against MuJoCo's own computations:

- kinematics: every body's and site's world pose (MuJoCo's ``mj_kinematics``:
  ``xpos``/``xmat``, ``site_xpos``/``site_xmat``) equals the Pinocchio frame's, at the
  file's configuration and at random ones (``ref`` offsets, ``<default>`` joint
  positions, several joints on a body, ball and free joints, the ``qpos`` mapping);
- loop points: each ``connect``'s two anchor points as MuJoCo places them
  (``xpos + xmat @ eq_data``, or the sites) equal gcasing's loop frames' origins;
- the constraint Jacobian: MuJoCo's equality rows of ``efc_J`` (after ``mj_forward``,
  contacts disabled), the free joints' columns removed as gcasing holds them, have the
  nullity of gcasing's closure Jacobian at the mounted configuration (mobility + idle,
  couplings included), with a clear gap in the singular values, and MuJoCo's
  ``efc_pos`` vanishes there (the equations are MuJoCo's);
- actuators as MuJoCo counts them (``nu``), the coupling rows' Jacobian against a
  central difference of the residual, and bad input as one line.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gcasing.errors import DescriptionError
from gcasing.model.loop_files import read_loop_model
from gcasing.model.loops import LoopModel
from gcasing.model.mjcf_compile import MAX_BODIES, compile_mjcf
from gcasing.model.mounting import mount
from gcasing.verdict.loopsession import LoopSession
from gcasing.verdict.loopsing import generic_ranks, loop_verdict
from tests.test_loops import _fd_jacobian

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).parent.parent
MENAGERIE = DATA / "menagerie"
FILES = sorted(
    {
        *(p for p in DATA.rglob("*.xml")),
        *(p for p in (ROOT / "docs").rglob("*.xml")),
    }
)
ROBOTIQ = MENAGERIE / "robotiq_2f85" / "2f85.xml"
CASSIE = MENAGERIE / "agility_cassie" / "cassie.xml"
TODDLERBOT = MENAGERIE / "toddlerbot_2xc" / "toddlerbot_2xc.xml"
# ToddlerBot's site pairs close only to the file's printed digits (about 2e-8 m): it is
# mounted to that precision here, and ranks are read at that relative tolerance (the
# redundant rows of its cut revolutes hold to 3e-8 only; the precision of files is
# another part of issue #22).
CLOSURE = {TODDLERBOT.name: 1e-6}
RANK_TOL = {TODDLERBOT.name: 1e-6}


def _mujoco(path: Path) -> Any:
    import mujoco

    mj = compile_mjcf(path, path.read_text(encoding="utf-8"))
    mj.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    mj.opt.jacobian = int(mujoco.mjtJacobian.mjJAC_DENSE)
    return mj


def _qpos(mj: Any, lm: LoopModel, q: np.ndarray) -> np.ndarray:
    """MuJoCo's qpos of gcasing's q, by joint name (written here from the two
    conventions: MuJoCo's quaternions (w, x, y, z), Pinocchio's (x, y, z, w))."""
    import mujoco

    qpos = np.array(mj.qpos0)
    for j in range(mj.njnt):
        name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j)
        body = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, int(mj.jnt_bodyid[j]))
        jid = lm.model.getJointId(name or f"{body}_free")
        iq, adr = int(lm.model.joints[jid].idx_q), int(mj.jnt_qposadr[j])
        kind = int(mj.jnt_type[j])
        if kind == int(mujoco.mjtJoint.mjJNT_FREE):
            qpos[adr : adr + 3] = q[iq : iq + 3]
            qpos[adr + 3] = q[iq + 6]
            qpos[adr + 4 : adr + 7] = q[iq + 3 : iq + 6]
        elif kind == int(mujoco.mjtJoint.mjJNT_BALL):
            qpos[adr] = q[iq + 3]
            qpos[adr + 1 : adr + 4] = q[iq : iq + 3]
        else:
            qpos[adr] = q[iq]
    return qpos


def _random_q(lm: LoopModel, seed: int, spread: float = 0.5) -> np.ndarray:
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    v = np.zeros(lm.model.nv)
    v[lm.dofs()] = rng.uniform(-spread, spread, size=len(lm.dofs()))
    return np.asarray(pin.integrate(lm.model, lm.file_configuration(), v), dtype=float)


def test_every_mjcf_file_is_checked() -> None:
    """The MuJoCo checks below run on every MJCF file of the repository (tests/data and
    docs/): Pinocchio's Cassie (twice), Menagerie's 2F-85, Cassie and ToddlerBot."""
    assert {ROBOTIQ, CASSIE, TODDLERBOT} <= set(FILES)
    assert len(FILES) == 5


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_kinematics_match_mujoco(path: Path) -> None:
    import mujoco
    import pinocchio as pin

    lm = read_loop_model(path)
    mj = _mujoco(path)
    data = mujoco.MjData(mj)
    for seed in (None, 1, 2):
        q = lm.file_configuration() if seed is None else _random_q(lm, seed)
        data.qpos[:] = _qpos(mj, lm, q)
        mujoco.mj_kinematics(mj, data)
        pin.framesForwardKinematics(lm.model, lm.data, q)
        for b in range(1, mj.nbody):
            name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_BODY, b)
            frame = lm.data.oMf[lm.model.getFrameId(name, pin.FrameType.BODY)]
            assert np.allclose(frame.translation, data.xpos[b], atol=1e-12), name
            assert np.allclose(frame.rotation, data.xmat[b].reshape(3, 3), atol=1e-12), name
        for s in range(mj.nsite):
            name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_SITE, s)
            if name:
                frame = lm.data.oMf[lm.model.getFrameId(name, pin.FrameType.OP_FRAME)]
                assert np.allclose(frame.translation, data.site_xpos[s], atol=1e-12), name


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_loop_points_are_mujocos_anchors(path: Path) -> None:
    """Each ``connect``'s two points where MuJoCo puts them (body semantic: body1's
    point ``eq_data[0:3]``, body2's ``eq_data[3:6]``; site semantic: the sites), at a
    random configuration (not closed: each side's point moves with its own body)."""
    import mujoco
    import pinocchio as pin

    lm = read_loop_model(path)
    mj = _mujoco(path)
    data = mujoco.MjData(mj)
    q = _random_q(lm, 3)
    data.qpos[:] = _qpos(mj, lm, q)
    mujoco.mj_kinematics(mj, data)
    pin.framesForwardKinematics(lm.model, lm.data, q)
    connects = [e for e in range(mj.neq) if int(mj.eq_type[e]) == int(mujoco.mjtEq.mjEQ_CONNECT)]
    assert len(connects) == sum(x.kind == "3d" for x in lm.loops) > 0
    for loop, e in zip([x for x in lm.loops if x.kind == "3d"], connects, strict=True):
        one, two = int(mj.eq_obj1id[e]), int(mj.eq_obj2id[e])
        if int(mj.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
            points = [data.site_xpos[one], data.site_xpos[two]]
        else:
            d = mj.eq_data[e]
            points = [
                data.xpos[one] + data.xmat[one].reshape(3, 3) @ d[0:3],
                data.xpos[two] + data.xmat[two].reshape(3, 3) @ d[3:6],
            ]
        for frame, point in zip((loop.frame_a, loop.frame_b), points, strict=True):
            assert np.allclose(lm.data.oMf[lm.frame_ids[frame]].translation, point, atol=1e-12)


def test_robotiq_loop_points_are_placed_right() -> None:
    """The 2F-85's followers carry a joint ``pos`` from their ``<default>`` class; the
    connect anchor is in body1's frame: at the file's configuration both anchors of each
    loop coincide (Pinocchio's parser put them 22.5 mm apart), and at the world position
    MuJoCo's ``xpos + xmat @ anchor`` gives."""
    import mujoco
    import pinocchio as pin

    lm = read_loop_model(ROBOTIQ)
    mj = _mujoco(ROBOTIQ)
    data = mujoco.MjData(mj)
    mujoco.mj_kinematics(mj, data)
    pin.framesForwardKinematics(lm.model, lm.data, lm.file_configuration())
    follower = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, "right_follower")
    expected = data.xpos[follower] + data.xmat[follower].reshape(3, 3) @ mj.eq_data[0, 0:3]
    a, b = (lm.data.oMf[lm.frame_ids[f]].translation for f in ("loop1_a", "loop1_b"))
    assert np.allclose(a, expected, atol=1e-12)
    assert np.linalg.norm(a - b) < 1e-12
    assert np.linalg.norm(lm.residual(lm.file_configuration())) < 1e-12


def _gcasing_nullity(lm: LoopModel, q: np.ndarray, tol: float) -> tuple[int, int, int]:
    generic = generic_ranks(lm, q, tol, samples=0)
    v = loop_verdict(lm, q, generic, tol=tol)
    return v.mobility + v.idle, v.mobility, v.idle


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_nullity_matches_mujocos_equality_jacobian(path: Path) -> None:
    import mujoco

    lm = read_loop_model(path)
    start = mount(lm, lm.file_configuration(), tol=CLOSURE.get(path.name, 1e-10))
    q = start.q
    mj = _mujoco(path)
    data = mujoco.MjData(mj)
    data.qpos[:] = _qpos(mj, lm, q)
    mujoco.mj_forward(mj, data)
    rows = np.flatnonzero(data.efc_type == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))
    assert rows.size == lm.rows  # every active equality, as many rows as gcasing's
    J = data.efc_J.reshape(data.nefc, mj.nv)[rows]
    free = [
        int(mj.jnt_dofadr[j]) + k
        for j in range(mj.njnt)
        if int(mj.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_FREE)
        for k in range(6)
    ]
    J = np.delete(J, free, axis=1)
    assert np.max(np.abs(data.efc_pos[rows])) < 10 * CLOSURE.get(path.name, 1e-10)
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    s = np.linalg.svd(J / norms, compute_uv=False)
    s = np.concatenate([s, np.zeros(J.shape[1] - s.size)])
    tol = RANK_TOL.get(path.name, 1e-9)
    nullity, _, _ = _gcasing_nullity(lm, q, tol)
    rank = J.shape[1] - nullity
    assert J.shape[1] == len(lm.dofs())
    # MuJoCo's rank is gcasing's, with a gap about the tolerance.
    assert s[rank - 1] > 100 * tol * s[0], (path.name, s[rank - 3 : rank + 3])
    assert rank == J.shape[1] or s[rank] < tol / 10 * s[0], (path.name, s[rank - 3 : rank + 3])
    # Away from qpos0 (where every equation holds by construction): closed from a random
    # configuration, MuJoCo's own equality residuals vanish too.
    far = mount(lm, _random_q(lm, 6, 0.2), tol=CLOSURE.get(path.name, 1e-10), nearest=False).q
    assert distance_moved(lm, far) > 0.02
    data.qpos[:] = _qpos(mj, lm, far)
    mujoco.mj_forward(mj, data)
    rows = np.flatnonzero(data.efc_type == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))
    assert np.max(np.abs(data.efc_pos[rows])) < 10 * CLOSURE.get(path.name, 1e-10)


def distance_moved(lm: LoopModel, q: np.ndarray) -> float:
    from gcasing.model.mounting import distance

    return distance(lm, lm.file_configuration(), q)


def test_actuators_as_mujoco_counts_them() -> None:
    """The 2F-85's one tendon actuator drives both drivers (coef 0.5 each): one actuator,
    of actuated rank 1 (it used to read 0 actuators); Cassie's and ToddlerBot's as
    many as MuJoCo's ``nu``."""
    lm = read_loop_model(ROBOTIQ)
    assert lm.actuator_names == ("fingers_actuator",)
    rows = lm.actuator_rows()
    a, b = (lm.columns[j][0] for j in ("right_driver_joint", "left_driver_joint"))
    assert rows.shape == (1, lm.model.nv) and rows[0, a] == rows[0, b] == 0.5
    session = LoopSession.open(lm)
    v = session.at({}).verdict
    assert v is not None
    assert (v.mobility, v.actuated_rank, v.actuation, v.idle) == (3, 1, "under", 0)
    # The parallel measure, K on the motions with the actuator still, computed here by
    # projecting the columns (I - a aᵀ) instead of a basis of a's null space: the
    # singular value after the generic locked motions (mobility 3 - rank 1), over K's.
    q, cols = session.start.q, lm.dofs()
    K = lm.scaled(lm.jacobian(q))[:, cols]
    norms = np.linalg.norm(K, axis=0)
    K, a = K / norms, rows[0, cols] / norms
    a /= np.linalg.norm(a)
    s = np.linalg.svd(K @ (np.eye(len(cols)) - np.outer(a, a)), compute_uv=False)
    top = np.linalg.svd(K, compute_uv=False)[0]
    assert np.isclose(v.sigma_parallel, s[len(cols) - 1 - 2 - 1] / top, rtol=1e-9)
    for path in (CASSIE, TODDLERBOT):
        assert len(read_loop_model(path).actuator_names) == _mujoco(path).nu


def test_coupling_rows_are_the_residual_derivative() -> None:
    """The joint-equality and tendon-coupling rows (ToddlerBot, the 2F-85) against a
    central difference of the residual, at random configurations."""
    for path in (ROBOTIQ, TODDLERBOT):
        lm = read_loop_model(path)
        assert lm.couplings
        for seed in (4, 5):
            q = _random_q(lm, seed)
            K = lm.jacobian(q)
            assert np.max(np.abs(K - _fd_jacobian(lm, q))) < 1e-7


def _xml(body: str, equality: str) -> str:
    return f"<mujoco><worldbody>{body}</worldbody><equality>{equality}</equality></mujoco>"


def test_several_joints_on_one_body_keep_their_names(tmp_path: Path) -> None:
    """A body with a hinge and a slide: two Pinocchio joints of MuJoCo's names, chained
    (Pinocchio's parser merged them into one ``Composite_*``), an actuator on each."""
    path = tmp_path / "two.xml"
    path.write_text(
        "<mujoco><worldbody>"
        "<body name='a'><joint name='ja' axis='0 0 1'/><geom size='.1'/>"
        "<body name='b' pos='1 0 0'><joint name='h' axis='0 1 1' pos='0.1 0 0' ref='0.3'/>"
        "<joint name='s' type='slide' axis='1 0 0'/><geom size='.1'/>"
        "<site name='tip' pos='1 0 0'/></body></body>"
        "<body name='c' pos='2 0.5 0'><joint name='jc' axis='0 0 1'/><geom size='.1'/></body>"
        "</worldbody><equality><connect body1='a' body2='c' anchor='0 0 0' active='false'/>"
        "<connect body1='b' body2='c' anchor='1 0 0'/></equality>"
        "<actuator><motor joint='h'/><position joint='s'/><motor joint='h'/></actuator>"
        "</mujoco>"
    )
    lm = read_loop_model(path)
    assert list(lm.model.names)[1:] == ["ja", "h", "s", "jc"]
    assert lm.actuated == ("h", "s") and len(lm.actuator_names) == 3
    assert lm.notes and "inactive" in lm.notes[0]
    assert len(lm.loops) == 1
    test_kinematics_match_mujoco(path)
    test_nullity_matches_mujocos_equality_jacobian(path)


def _one_line(*args: str | Path) -> str:
    from typer.testing import CliRunner

    from gcasing.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    return lines[0]


@pytest.mark.parametrize(
    ("xml", "says"),
    [
        (
            _xml(
                "<body name='a'><joint/><geom size='.1'/></body>",
                "<connect body1='a' body2='a' anchor='0 0 0'/>",
            ),
            "repeated in equality constraint",
        ),
        (
            _xml(
                "<body name='a'><joint/><geom size='.1'/><site name='p'/>"
                "<site name='r' pos='1 0 0'/></body>",
                "<weld site1='p' site2='r'/>",
            ),
            "body 'a' is connected to itself",
        ),
        (
            _xml("<body childclass='nope'><joint/><geom size='.1'/></body>", ""),
            "unknown default childclass",
        ),
        (
            _xml("<body pos='0 0'><joint/><geom size='.1'/></body>", ""),
            "'pos' does not have enough data",
        ),
        (
            _xml(
                "<body name='a'><joint/><geom type='sdf' size='.1'/></body>"
                "<body name='b'><joint/><geom size='.1'/></body>",
                "",
            ),
            "no <equality> constraint and no tendon actuator: a tree",
        ),
        (
            "<mujoco><include file='other.xml'/></mujoco>",
            "<include file='other.xml'>: no such included",
        ),
    ],
)
def test_bad_mjcf_is_one_line(xml: str, says: str, tmp_path: Path) -> None:
    path = tmp_path / "m.xml"
    path.write_text(xml)
    line = _one_line("check", path)
    assert "m.xml" in line and says in line


def test_too_many_bodies_fail_fast(tmp_path: Path) -> None:
    """300 nested bodies (45 kB; it used to take 3.6 GB) and a replicated body are
    refused from the XML, before compiling."""
    nested = "".join(
        f"<body name='b{k}' pos='0 0 0.1'><joint/><geom size='.01'/>" for k in range(300)
    )
    path = tmp_path / "deep.xml"
    path.write_text(_xml(nested + "</body>" * 300, ""))
    begin = time.perf_counter()
    with pytest.raises(DescriptionError, match="300 joints: at most 256"):
        read_loop_model(path)
    wide = "<replicate count='2000' offset='0 0 0.1'><body><geom size='.01'/></body></replicate>"
    path.write_text(_xml(wide, ""))
    with pytest.raises(DescriptionError, match=f"2000 bodies: at most {MAX_BODIES}"):
        read_loop_model(path)
    assert time.perf_counter() - begin < 1.0


def _run(*args: str | Path) -> tuple[int, str]:
    from typer.testing import CliRunner

    from gcasing.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    return result.exit_code, result.output


def _degrees_range(path: Path, joint: str) -> tuple[float, float]:
    """A joint's ``range`` as the file writes it (degrees: MuJoCo's default angle unit)."""
    import xml.etree.ElementTree as ET

    for element in ET.parse(path).getroot().iter("joint"):
        if element.get("name") == joint:
            low, high = (float(x) for x in str(element.get("range")).split())
            return np.radians(low), np.radians(high)
    raise AssertionError(joint)


def test_cassie_home_keyframe_is_regular_and_qpos0_is_out_of_range(tmp_path: Path) -> None:
    """docs/closed-loops.md: the Menagerie Cassie's qpos0 is a dead point of its foot
    four-bars with the cranks at 0, outside their range; its ``home`` keyframe is
    regular and within every range."""
    import json

    code, out = _run("check", CASSIE, "--keyframe", "home", "-f", "json")
    assert code == 0, out
    doc = json.loads(out)
    (pose,) = doc["poses"]
    assert pose["verdict"] == "regular" and pose["out_of_range"] == {}
    assert doc["mounting"]["from"] == "keyframe 'home'"
    code, out = _run("check", CASSIE, "-f", "json")
    assert code == 1
    (pose,) = json.loads(out)["poses"]
    assert pose["kind"] == "parallel+serial"
    low, high = _degrees_range(CASSIE, "left-foot-crank")
    assert pose["out_of_range"]["left-foot-crank"] == {"value": 0.0, "range": [low, high]}
    assert set(pose["out_of_range"]) == {
        f"{side}-{joint}" for side in ("left", "right") for joint in ("foot-crank", "foot")
    }
    line = _one_line("check", CASSIE, "--keyframe", "hom")
    assert "no keyframe 'hom' in cassie.xml (did you mean 'home'?) (keyframes: home)" in line
    mechanism = tmp_path / "cassie.yaml"
    mechanism.write_text(f"gcasing: 1\nmjcf: {CASSIE}\nkeyframe: home\n")
    assert _run("check", str(mechanism), "--root", str(MENAGERIE))[0] == 0  # its absolute path


def test_a_scan_row_outside_a_range_is_marked(tmp_path: Path) -> None:
    """The knee loop of Pinocchio's MJCF Cassie scanned past the knee's lower limit
    (−164°): that row's ``out_of_range`` names the knee (and the tarsus, which leaves
    its 50°–170° there), the others' is empty."""
    import csv

    out = tmp_path / "rows.csv"
    path = DATA / "pinocchio" / "closed_chain.xml"
    code, text = _run(
        "scan", path, "--base", "left-hip-pitch", "--platform", "left-tarsus",
        "--actuated", "left-knee", "--range", "left-knee=-2.9:-1.75:2", "--out", out,
    )  # fmt: skip
    assert code == 0, text
    with out.open(encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    low, _ = _degrees_range(path, "left-knee")
    assert -2.9 < low < -1.75
    assert rows[0]["out_of_range"].split()[0] == "left-knee:-2.9"
    assert rows[1]["out_of_range"] == ""


def test_ball_and_free_joints_in_configuration() -> None:
    """``NAME[i]`` sets a ball joint's rotation vector (the others kept) and a free
    joint's position and rotation vector: the quaternion MuJoCo's ``mju_axisAngle2Quat``
    gives for that axis and angle."""
    import mujoco

    lm = read_loop_model(DATA / "pinocchio" / "closed_chain.xml")
    r = np.array([0.0, 0.3, -0.2])
    q = lm.configuration({"left-achilles-rod[1]": 0.3, "left-achilles-rod[2]": -0.2})
    expected = np.zeros(4)
    mujoco.mju_axisAngle2Quat(expected, r / np.linalg.norm(r), float(np.linalg.norm(r)))
    joint = lm.model.joints[lm.model.getJointId("left-achilles-rod")]
    xyzw = q[joint.idx_q : joint.idx_q + 4]
    assert np.allclose([xyzw[3], *xyzw[:3]], expected, atol=1e-15)
    q = lm.configuration({"cassie-pelvis_free[2]": 0.5, "cassie-pelvis_free[3]": 0.1})
    assert np.allclose(q[:7], [0, 0, 0.5, np.sin(0.05), 0, 0, np.cos(0.05)], atol=1e-15)
    code, out = _run(
        "check", DATA / "pinocchio" / "closed_chain.xml",
        "--configuration", "left-achilles-rod[0]=0.2,left-knee=-0.9",
    )  # fmt: skip
    assert code in (0, 1) and "mounted nearest" in out
    assert "left-achilles-rod[3]" in _one_line(
        "check", DATA / "pinocchio" / "closed_chain.xml",
        "--configuration", "left-achilles-rod[3]=0.2",
    )  # fmt: skip


@pytest.mark.parametrize(
    "weld",
    [
        "<weld body1='e' body2='w'/>",
        "<weld body1='w' body2='e' anchor='0.2 0 0'/>",
        "<weld site1='tip' site2='seat'/>",
    ],
)
def test_weld_is_a_6d_loop_as_mujoco_writes_it(weld: str, tmp_path: Path) -> None:
    """A spatial chain of six hinges and a slide (two joints on each of two bodies,
    ``ref`` offsets) welded to a fixed body (body semantic, each way round, with the
    ``relpose`` MuJoCo computes at ``qpos0``; site semantic): MuJoCo's residuals vanish
    where gcasing closes it, at and away from ``qpos0``, and the nullity of MuJoCo's
    equality Jacobian is gcasing's (mobility 1: seven joints, six equations)."""
    path = tmp_path / "weld.xml"
    path.write_text(
        "<mujoco><worldbody>"
        "<body name='w' pos='2.5 0.5 0.3' euler='10 20 30'><geom size='.1'/>"
        "<site name='seat' pos='0.1 0 0' euler='0 0 15'/></body>"
        "<body name='a'><joint name='ja' axis='0 0 1' ref='10'/><geom size='.1'/>"
        "<body name='b' pos='1 0 0'><joint name='jb' axis='0 1 0' ref='-20'/><geom size='.1'/>"
        "<body name='c' pos='1 0 0'><joint name='jc' axis='1 0 1'/><geom size='.1'/>"
        "<body name='d' pos='1 0 0'><joint name='jd' axis='0 0 1' pos='0 0.1 0'/>"
        "<joint name='jd2' axis='1 0 0' ref='5'/><geom size='.1'/>"
        "<body name='e' pos='0.5 0 0'><joint name='je' axis='0 1 0'/>"
        "<joint name='je2' type='slide' axis='1 0 0' ref='0.1'/><geom size='.1'/>"
        "<site name='tip' pos='0.2 0 0' euler='5 0 0'/></body>"
        f"</body></body></body></body></worldbody><equality>{weld}</equality></mujoco>"
    )
    lm = read_loop_model(path)
    assert [x.kind for x in lm.loops] == ["6d"]
    assert _gcasing_nullity(lm, mount(lm, lm.file_configuration()).q, 1e-9)[0] == 1
    test_kinematics_match_mujoco(path)
    test_nullity_matches_mujocos_equality_jacobian(path)
