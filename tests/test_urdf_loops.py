"""URDF closed-loop files as the ecosystem writes them (issue #22): the whole Gepetto
sidecar vocabulary, a sidecar under another name, onshape-to-robot ``closing_*``
frames, degenerate loops and trees refused in one line, the size limit, and the
closure Jacobian's rank against Pinocchio's own constraint models
(``tests/pin_constraints_oracle.py``) on every example-parallel-robots file here."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.errors import DescriptionError
from gcasing.model.loop_files import read_loop_model
from gcasing.model.loop_urdf import MAX_VELOCITIES
from gcasing.model.mounting import mount
from tests import pin_constraints_oracle as oracle

ROOT = Path(__file__).resolve().parent.parent
EPR = ROOT / "tests" / "data" / "example-parallel-robots"
FIVEBAR = EPR / "5bar_linkage" / "robot.urdf"
EPR_FILES = sorted(EPR.glob("*/robot.urdf"))
runner = CliRunner()


def _one_line(*args: object) -> str:
    result = runner.invoke(app, [str(a) for a in args])
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    return lines[0]


# --- the closure Jacobian's rank against Pinocchio's constraint models -------------------


@pytest.mark.parametrize("urdf", EPR_FILES, ids=lambda p: p.parent.name)
def test_closure_rank_equals_pinocchio_constraint_models(urdf: Path) -> None:
    """At the mounted configuration, gcasing's closure Jacobian and the stack of
    Pinocchio's ``getConstraintJacobian`` for the loops as Gepetto's loader builds them
    (``RigidConstraintModel`` 3D/6D between the frames' joints) have the same rank and
    the same row space (stacked, the rank does not grow), hence the same null space:
    the same mobility, joint by joint (columns matched by joint name)."""
    lm = read_loop_model(urdf)
    q = mount(lm, lm.file_configuration()).q
    K = lm.scaled(lm.jacobian(q))
    check = oracle.Oracle(urdf, urdf.with_name("robot.yaml"))
    J = check.jacobian_at(oracle.joint_coordinates(lm.model, q))[:, check.columns_for(lm.model)]
    J[:, [k for k in range(lm.model.nv) if k not in lm.dofs()]] = 0.0  # a fixed root
    rank = oracle.rank(K)
    assert rank == oracle.rank(J)
    J *= np.linalg.norm(K, 2) / np.linalg.norm(J, 2)  # the same largest singular value
    assert oracle.rank(np.vstack([K, J])) == rank


def test_digit_like_2legs_reads_its_universal_joints() -> None:
    """The peer file with the current vocabulary (``UJOINT_XY``, ``SPHERICAL``): every
    ``UJOINT_XY`` joint becomes its ``_X`` and ``_Y`` halves, and it mounts."""
    urdf = EPR / "digit_like_2legs" / "robot.urdf"
    lm = read_loop_model(urdf)
    names = {str(n) for n in lm.model.names}
    import yaml

    raw = yaml.safe_load(urdf.with_name("robot.yaml").read_text(encoding="utf-8"))
    universal = [
        n for n, t in zip(raw["joint_name"], raw["joint_type"], strict=True) if "UJOINT" in t
    ]
    assert universal
    for name in universal:
        assert {f"{name}_X", f"{name}_Y"} <= names and name not in names


# --- the sidecar vocabulary and its discovery -------------------------------------------


SIDE = "closed_loop: [['closedloop1_A', 'closedloop1_B']]\nname_mot: ['mot1', 'mot2']\n"


@pytest.mark.parametrize(("written", "read"), [("6D", "6d"), ("3D", "3d"), ("Revolute", "5d")])
def test_loop_types_in_any_case(written: str, read: str, tmp_path: Path) -> None:
    shutil.copy(FIVEBAR, tmp_path / "robot.urdf")
    (tmp_path / "robot.yaml").write_text(SIDE + f"type: ['{written}']\n")
    assert [x.kind for x in read_loop_model(tmp_path / "robot.urdf").loops] == [read]


def test_sidecar_under_another_name(tmp_path: Path) -> None:
    """No robot.yaml nor <stem>.yaml: the one YAML file with a closed_loop key is the
    sidecar (a YAML file without one is not), and the output names it."""
    shutil.copy(FIVEBAR, tmp_path / "fivebar.urdf")
    (tmp_path / "loops.yaml").write_text(SIDE)
    (tmp_path / "notes.yaml").write_text("name: a five-bar\n")
    lm = read_loop_model(tmp_path / "fivebar.urdf")
    assert lm.sidecar == str(tmp_path / "loops.yaml") and lm.actuated == ("mot1", "mot2")
    result = runner.invoke(app, ["check", str(tmp_path / "fivebar.urdf")])
    assert result.exit_code == 0, result.stderr
    assert "urdf+sidecar loops.yaml" in result.stdout.splitlines()[0]
    (tmp_path / "more.yml").write_text(SIDE)
    line = _one_line("check", tmp_path / "fivebar.urdf")
    assert "several loop sidecars beside it (loops.yaml, more.yml)" in line


def test_no_loops_says_what_was_looked_for(tmp_path: Path) -> None:
    shutil.copy(FIVEBAR, tmp_path / "fivebar.urdf")
    line = _one_line("check", tmp_path / "fivebar.urdf")
    assert "no loop sidecar (robot.yaml, fivebar.yaml, or the one YAML file" in line
    assert "closing_NAME_1 / closing_NAME_2 frames" in line
    # Gepetto's loop frames, named but without their sidecar (kangaroo_like_2leg)
    assert line.endswith(
        "its frames name 1 loop as example-parallel-robots does "
        "(closedloop1_A~closedloop1_B), which upstream reads only from a sidecar "
        "(closed_loop, type 3d/6d)"
    )
    lone = FIVEBAR.read_text(encoding="utf-8").replace("closedloop1_B", "tip_B")
    (tmp_path / "fivebar.urdf").write_text(lone, encoding="utf-8")
    assert "example-parallel-robots" not in _one_line("check", tmp_path / "fivebar.urdf")


# --- onshape-to-robot closing_* frames ---------------------------------------------------


def _inertial() -> str:
    return (
        '<inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
    )


def _dummy(name: str, parent: str, xyz: np.ndarray) -> str:
    """A frame as onshape-to-robot writes one in a URDF: a dummy link on a fixed joint."""
    x, y, z = xyz
    return (
        f'<link name="{name}"/><joint name="{name}_frame" type="fixed">'
        f'<origin xyz="{x:.15g} {y:.15g} {z:.15g}" rpy="0 0 0"/>'
        f'<parent link="{parent}"/><child link="{name}"/></joint>'
    )


def _closed_chain(
    path: Path, *, z_points: str = "none", partner: bool = True, transmission: bool = False
) -> Path:
    """A spatial chain of 6 revolutes (seeded axes) closed to its base by frames
    ``closing_tip_1`` (on the last link) and ``closing_tip_2`` (on the base, where
    ``_1`` is at q = 0: every rpy is zero, so the chain's frames are translations);
    ``z_points``: ``"on_axis"`` adds ``closing_tip_1_z``/``_2_z`` 0.1 m along z (a
    revolute closing), ``"off_axis"`` puts them off the z axis."""
    rng = np.random.default_rng(7)
    parts = ['<robot name="chain">', '<link name="base"/>']
    end = np.zeros(3)
    parent = "base"
    for k in range(1, 7):
        offset = rng.uniform(-0.3, 0.3, 3) if k > 1 else np.zeros(3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        end = end + offset
        parts.append(f'<link name="l{k}">{_inertial()}</link>')
        parts.append(
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="l{k}"/>'
            f'<origin xyz="{offset[0]:.15g} {offset[1]:.15g} {offset[2]:.15g}" rpy="0 0 0"/>'
            f'<axis xyz="{axis[0]:.15g} {axis[1]:.15g} {axis[2]:.15g}"/>'
            '<limit effort="1" velocity="1" lower="-3" upper="3"/></joint>'
        )
        parent = f"l{k}"
    tip = np.array([0.1, 0.05, 0.0])
    parts.append(_dummy("closing_tip_1", "l6", tip))
    if partner:
        parts.append(_dummy("closing_tip_2", "base", end + tip))
    if z_points != "none":
        up = np.array([0.0, 0.0, 0.1]) if z_points == "on_axis" else np.array([0.02, 0.0, 0.1])
        parts.append(_dummy("closing_tip_1_z", "l6", tip + up))
        parts.append(_dummy("closing_tip_2_z", "base", end + tip + up))
    if transmission:
        parts.append('<transmission name="t1"><joint name="j1"/></transmission>')
    parts.append("</robot>")
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("z_points", "kinds", "rank"),
    [("none", ["3d"], 3), ("on_axis", ["5d"], 5), ("off_axis", ["3d", "3d"], 5)],
)
def test_closing_frames_are_loops(
    z_points: str, kinds: list[str], rank: int, tmp_path: Path
) -> None:
    """``closing_NAME_1``/``_2`` without a sidecar: a point loop; with their ``_z``
    points on the connectors' z axes (a revolute mate), a ``5d`` loop; with ``_z``
    points elsewhere, two point loops (a revolute about the line through the two
    points). The closure Jacobian's rank at q = 0 (closed by construction) equals
    Pinocchio's CONTACT_3D models (two for a revolute mate, as onshape-to-robot's MuJoCo
    export writes two ``connect``); with 6 generic joints a revolute closing leaves 1
    motion, the point closing 3."""
    urdf = _closed_chain(tmp_path / "robot.urdf", z_points=z_points)
    lm = read_loop_model(urdf)
    assert lm.source == "urdf+closing" and [x.kind for x in lm.loops] == kinds
    q = lm.neutral()
    assert np.max(np.abs(lm.residual(q))) < 1e-12
    got = oracle.rank(lm.jacobian(q)[:, lm.dofs()])
    check = oracle.Oracle(urdf)
    assert check.rank_at(oracle.joint_coordinates(lm.model, q)) == got == rank
    assert lm.actuated == ()


def test_closing_frames_actuators_from_transmissions_or_the_command_line(tmp_path: Path) -> None:
    urdf = _closed_chain(tmp_path / "robot.urdf", z_points="on_axis", transmission=True)
    assert read_loop_model(urdf).actuated == ("j1",)
    bare = _closed_chain(tmp_path / "bare.urdf", z_points="on_axis")
    result = runner.invoke(app, ["check", str(bare), "--actuated", "j1", "-f", "json"])
    assert json.loads(result.stdout)["actuated"] == ["j1"], result.stderr
    line = _one_line("check", urdf, "--actuated", "j2")
    assert "declares j1" in line and "give --base" in line


def test_closing_frame_without_partner(tmp_path: Path) -> None:
    line = _one_line("check", _closed_chain(tmp_path / "robot.urdf", partner=False))
    assert "frame closing_tip_1 has no partner closing_tip_2" in line


# --- degenerate loops and trees ----------------------------------------------------------


def test_loop_of_a_frame_to_itself_or_one_body(tmp_path: Path) -> None:
    shutil.copy(FIVEBAR, tmp_path / "robot.urdf")
    (tmp_path / "robot.yaml").write_text(
        "closed_loop: [['closedloop1_A', 'closedloop1_A']]\nname_mot: ['mot1', 'mot2']\n"
    )
    line = _one_line("check", tmp_path / "robot.urdf")
    assert "loop 1 (loop1): joins frame 'closedloop1_A' to itself" in line
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(FIVEBAR))
    owner = model.frames[model.getFrameId("closedloop1_A")].parentJoint
    other = next(
        str(f.name)
        for f in model.frames
        if f.parentJoint == owner and str(f.name) != "closedloop1_A"
    )
    (tmp_path / "robot.yaml").write_text(
        f"closed_loop: [['closedloop1_A', '{other}']]\nname_mot: ['mot1', 'mot2']\n"
    )
    line = _one_line("check", tmp_path / "robot.urdf")
    assert f"frames 'closedloop1_A' and '{other}' are on one body" in line


_LIMIT = '<limit effort="1" velocity="1" lower="-1" upper="1"/>'


def _tree(joints: list[tuple[str, str, str, str]], links: list[str]) -> str:
    body = "".join(f'<link name="{n}"/>' for n in links)
    for name, kind, parent, child in joints:
        body += (
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><axis xyz="0 0 1"/>{_LIMIT}</joint>'
        )
    return f'<robot name="t">{body}</robot>'


@pytest.mark.parametrize(
    ("joints", "links", "says"),
    [
        (
            [
                ("j1", "revolute", "a", "b"),
                ("j2", "revolute", "b", "c"),
                ("j3", "revolute", "a", "c"),
            ],
            ["a", "b", "c"],
            "link 'c' is the child of two joints ('j2' and 'j3')",
        ),
        (
            [("j1", "revolute", "b", "c"), ("j2", "revolute", "c", "b")],
            ["a", "b", "c"],
            "link 'b' is on a cycle of joints, not reached from the root 'a'",
        ),
        ([("j1", "revolute", "a", "b")], ["a", "b", "c"], "one root link, found 'a', 'c'"),
        ([("j1", "revolute", "a", "z")], ["a", "b"], "joint 'j1': no child link 'z'"),
        ([("j1", "rotary", "a", "b")], ["a", "b"], "Joint [j1] has no known type [rotary]"),
    ],
)
def test_broken_tree_is_one_line_without_console_noise(
    joints: list[tuple[str, str, str, str]],
    links: list[str],
    says: str,
    tmp_path: Path,
    capfd: pytest.CaptureFixture[str],
) -> None:
    """A URDF that is not one tree is refused before Pinocchio reads it, and what
    urdfdom writes on the C++ standard error stream (file descriptor 2) is captured
    into the one line."""
    (tmp_path / "robot.urdf").write_text(_tree(joints, links))
    (tmp_path / "robot.yaml").write_text("closed_loop: [['a', 'b']]\n")
    capfd.readouterr()
    line = _one_line("check", tmp_path / "robot.urdf")
    assert says in line
    assert capfd.readouterr().err == ""


# --- size ----------------------------------------------------------------------------------


_PROBE = """
import sys
from gcasing.errors import GcasingError
from gcasing.model.loop_files import read_loop_model
from gcasing.verdict.loopsession import LoopSession
try:
    session = LoopSession.open(read_loop_model(sys.argv[1]))
    print(session.generic.mobility)
except GcasingError as exc:
    print(exc)
# VmHWM is this process image's own peak (ru_maxrss would carry the forking pytest's).
peak = [line for line in open("/proc/self/status") if line.startswith("VmHWM:")]
print(int(peak[0].split()[1]) // 1024)
"""


def _planar_ring(path: Path, n: int) -> Path:
    """A planar ring of ``n`` revolutes (a regular polygon, closed at q = 0 by a point
    loop from the last link's tip to the base)."""
    step = 2 * np.pi / n
    side = 2 * np.sin(step / 2)
    parts = ['<robot name="ring">', '<link name="l0"/>']
    for k in range(1, n + 1):
        xyz, rpy = ("0 0 0", "0 0 0") if k == 1 else (f"{side:.15g} 0 0", f"0 0 {step:.15g}")
        parts.append(f'<link name="l{k}">{_inertial()}</link>')
        parts.append(
            f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>{_LIMIT}</joint>'
        )
    parts.append(
        f'<link name="tip"/><joint name="tip_frame" type="fixed"><parent link="l{n}"/>'
        f'<child link="tip"/><origin xyz="{side:.15g} 0 0"/></joint></robot>'
    )
    path.write_text("\n".join(parts), encoding="utf-8")
    path.with_name("robot.yaml").write_text("closed_loop: [['tip', 'l0']]\ntype: ['3d']\n")
    return path


def _probe(urdf: Path) -> tuple[str, int]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, str(urdf)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
        check=True,
    )
    result, peak = done.stdout.strip().splitlines()
    return result, int(peak)


def test_size_limit_and_a_200_joint_mechanism(tmp_path: Path) -> None:
    """A ring of 400 revolutes is refused on the XML, in one line and little memory
    (Pinocchio's Data alone would be 4 GB: nv³ tensors); a ring of 200 mounts and
    gives its mobility in bounded memory: Grübler's planar count for one loop of
    N = 201 revolute pairs (the point loop is a pin in the plane), N − 3 = 198."""
    (tmp_path / "big").mkdir()
    message, peak = _probe(_planar_ring(tmp_path / "big" / "robot.urdf", 400))
    assert f"400 joint velocity coordinates (401 joints): at most {MAX_VELOCITIES}" in message
    assert peak < 400  # MB
    (tmp_path / "ring").mkdir()
    mobility, peak = _probe(_planar_ring(tmp_path / "ring" / "robot.urdf", 200))
    assert mobility == "198"
    assert peak < 1000  # MB: Pinocchio's Data is 0.5 GB at nv = 200


def test_size_limit_counts_velocities(tmp_path: Path) -> None:
    (tmp_path / "robot.urdf").write_text(
        _tree(
            [(f"j{k}", "floating", "a", f"b{k}") for k in range(40)],
            ["a"] + [f"b{k}" for k in range(40)],
        )
    )
    with pytest.raises(DescriptionError, match="240 joint velocity coordinates"):
        read_loop_model(tmp_path / "robot.urdf", tmp_path / "none.yaml")


def _five_bar_with_mimic(tmp_path: Path, mimic: str) -> Path:
    """Gepetto's 5-bar with ``mimic`` (a ``<mimic …/>`` element) added to joint free1."""
    source = ROOT / "tests" / "data" / "example-parallel-robots" / "5bar_linkage"
    text = (source / "robot.urdf").read_text(encoding="utf-8")
    head, tail = text.split('<joint name="free1" type="revolute">', 1)
    tmp_path.mkdir(exist_ok=True)
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(f'{head}<joint name="free1" type="revolute">{mimic}{tail}', encoding="utf-8")
    shutil.copy(source / "robot.yaml", tmp_path / "robot.yaml")
    return urdf


def test_a_mimic_joint_is_a_coupling_not_a_free_joint(tmp_path: Path) -> None:
    """A URDF ``<mimic>`` is a constraint of the mechanism (Pinocchio's parser alone
    reads it as an independent joint): the 5-bar's two motions become one with
    free1 = 0.5·mot1 + 0.1. Checked against Pinocchio's own constraint models of the
    loop stacked with the mimic's row (e_free1 − 0.5 e_mot1, which the oracle reads from
    the XML itself), and the mounted values satisfy the URDF's equation."""
    from gcasing.verdict.loopsession import LoopSession

    urdf = _five_bar_with_mimic(tmp_path, '<mimic joint="mot1" multiplier="0.5" offset="0.1"/>')
    lm = read_loop_model(urdf)
    assert [c.kind for c in lm.couplings] == ["mimic"]
    session = LoopSession.open(lm)
    values = lm.joint_values(session.start.q, ["free1", "mot1"])
    assert values["free1"] == pytest.approx(0.5 * values["mot1"] + 0.1, abs=1e-9)
    check = oracle.Oracle(urdf, urdf.with_name("robot.yaml"))
    q = session.start.q
    assert check.mimics == [("free1", "mot1", 0.5)]
    J = check.jacobian_at(oracle.joint_coordinates(lm.model, q))[:, check.columns_for(lm.model)]
    nullity = lm.model.nv - oracle.rank(J)
    pose = session.at({})
    assert pose.verdict is not None
    assert (pose.verdict.mobility, pose.verdict.idle) == (1, 1)  # idle: the cut pin
    assert pose.verdict.mobility + pose.verdict.idle == nullity
    assert (
        LoopSession.open(
            read_loop_model(_five_bar_with_mimic(tmp_path / "no", ""))
        ).generic.mobility
        == 2
    )


def test_a_mimic_of_an_unknown_joint_is_one_line(tmp_path: Path) -> None:
    urdf = _five_bar_with_mimic(tmp_path, '<mimic joint="mot9"/>')
    with pytest.raises(DescriptionError, match=r"'mot9' is not a one-coordinate joint"):
        read_loop_model(urdf)


# --- a file that cannot close: the error line names the loops to look at ----------------


def _revolute(name: str, parent: str, child: str, xyz: str = "0 0 0") -> str:
    return (
        f'<link name="{child}">{_inertial()}</link>'
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        '<limit effort="1" velocity="1" lower="-3" upper="3"/></joint>'
    )


def _frame(name: str, parent: str, xyz: str, rpy: str = "0 0 0") -> str:
    return (
        f'<link name="{name}"/><joint name="{name}_frame" type="fixed">'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><parent link="{parent}"/><child link="{name}"/></joint>'
    )


def test_an_inconsistent_file_names_the_loops_open_even_alone(tmp_path: Path) -> None:
    """The two defects of example-parallel-robots' kangaroo files (docs/closed-loops.md),
    each on its own branch of one base, beside a loop that closes:

    - ``far~tip`` (as kangaroo_like_2legs' point loops): a point loop whose rod is too
      short: ``tip`` 1 m from the axis of ``j1``, ``far`` 3 m from it, so
      ``|tip − far| ≥ 3 − 1 = 2 m`` at every angle (the triangle inequality);
    - ``weld_a~weld_b`` (as kangaroo_like's ``6d`` loops): a ``6d`` weld across two
      revolutes about z whose frames' z axes are 0.3 rad apart (``weld_b``'s rpy
      ``0.3 0 0``): a turn about z on either side keeps the angle between the z axes, so
      the rotation gap is at least 0.3 rad, reached with the position closed (q = 0);
    - ``ok_a~ok_b`` closes (at ``j4 = π/2``).

    The line names the first two with those gaps and not the third."""
    parts = ['<robot name="inconsistent">', '<link name="base"/>']
    parts += [_revolute("j1", "base", "l1"), _frame("tip", "l1", "1 0 0")]
    parts.append(_frame("far", "base", "3 0 0"))
    parts += [_revolute("j2", "base", "l2", "0 -5 0"), _revolute("j3", "l2", "l3", "1 0 0")]
    parts += [_frame("weld_b", "l3", "1 0 0", "0.3 0 0"), _frame("weld_a", "base", "2 -5 0")]
    parts += [_revolute("j4", "base", "l4", "0 5 0"), _frame("ok_b", "l4", "1 0 0")]
    parts += [_frame("ok_a", "base", "0 6 0"), "</robot>"]
    (tmp_path / "robot.urdf").write_text("\n".join(parts), encoding="utf-8")
    (tmp_path / "robot.yaml").write_text(
        "closed_loop: [['far', 'tip'], ['weld_a', 'weld_b'], ['ok_a', 'ok_b']]\n"
        "type: ['3d', '6d', '3d']\nname_mot: ['j1']\n"
    )
    line = _one_line("check", tmp_path / "robot.urdf")
    assert "no closed configuration found" in line
    assert "2 of 3 loops stay open even alone (check their type and frames)" in line
    assert "ok_a" not in line
    far = re.search(r"far~tip ([-+.e0-9]+) m[;)]?", line)
    weld = re.search(r"weld_a~weld_b ([-+.e0-9]+) m, ([-+.e0-9]+) rad", line)
    assert far is not None and weld is not None, line
    # the line gives 3 significant digits
    assert abs(float(far.group(1)) - 2.0) <= 0.005
    assert float(weld.group(1)) < 1e-9 and abs(float(weld.group(2)) - 0.3) <= 0.0005


def test_loops_that_close_alone_but_not_together_are_named_as_conflicting(
    tmp_path: Path,
) -> None:
    """One link turning about z at the origin carries ``t1`` and ``t2`` at (1, 0, 0);
    point loops hold them at ``a1`` = (0, 1, 0) and ``a2`` = (0, −1, 0): each closes
    alone (the link at ±π/2), not both (one point cannot be at two places). (One
    joint: the closure Jacobian is (rows, 1), Pinocchio's frame Jacobian a vector.)"""
    parts = ['<robot name="conflict">', '<link name="base"/>', _revolute("j1", "base", "l1")]
    parts += [_frame("t1", "l1", "1 0 0"), _frame("t2", "l1", "1 0 0")]
    parts += [_frame("a1", "base", "0 1 0"), _frame("a2", "base", "0 -1 0"), "</robot>"]
    (tmp_path / "robot.urdf").write_text("\n".join(parts), encoding="utf-8")
    (tmp_path / "robot.yaml").write_text(
        "closed_loop: [['a1', 't1'], ['a2', 't2']]\ntype: ['3d', '3d']\nname_mot: ['j1']\n"
    )
    line = _one_line("check", tmp_path / "robot.urdf")
    assert "2 of 2 loops open, each closes alone (they conflict): a" in line
    assert "a1~t1" in line and "a2~t2" in line and "even alone" not in line


def _regular_pose(urdf: Path) -> dict:  # type: ignore[type-arg]
    """``check --format json`` of ``urdf`` at its mounted configuration, which must pass
    (exit 0): its one pose row."""
    result = CliRunner().invoke(app, ["check", str(urdf), "--format", "json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.output)["poses"][0]  # type: ignore[no-any-return]


def test_a_one_joint_mechanism_is_judged_whole(tmp_path: Path) -> None:
    """One actuated link turning about z, its point (0, 0, 1) on the axis held by a point
    loop: the loop never opens, so the link keeps its one motion (mobility 1, fully
    actuated), by the whole pipeline (mounting, verdict, cut rows, topology) on a model
    whose frame Jacobians Pinocchio returns as vectors (nv = 1)."""
    parts = ['<robot name="pinned">', '<link name="base"/>', _revolute("j1", "base", "l1")]
    parts += [_frame("t1", "l1", "0 0 1"), _frame("a1", "base", "0 0 1"), "</robot>"]
    (tmp_path / "robot.urdf").write_text("\n".join(parts), encoding="utf-8")
    (tmp_path / "robot.yaml").write_text(
        "closed_loop: [['a1', 't1']]\ntype: ['3d']\nname_mot: ['j1']\n"
    )
    pose = _regular_pose(tmp_path / "robot.urdf")
    assert (pose["mobility"], pose["actuation"]) == (1, "full")


def test_a_sidecar_retyping_keeps_the_other_joints_limits(tmp_path: Path) -> None:
    """Rebuilding the model for ``joint_type`` keeps every other joint's URDF limits
    (its joint range is checked, ``LoopModel.ranges``), as the URDF read alone gives
    them; the retyped joint has none (a ball)."""
    parts = ['<robot name="chain">', '<link name="base"/>', _revolute("j1", "base", "l1")]
    parts += [_revolute("j2", "l1", "l2", "1 0 0"), _frame("tip", "l2", "1 0 0")]
    parts += [_frame("anchor", "base", "2 0 0"), "</robot>"]
    (tmp_path / "robot.urdf").write_text("\n".join(parts), encoding="utf-8")
    sidecar = "closed_loop: [['anchor', 'tip']]\ntype: ['3d']\nname_mot: ['j1']\n"
    (tmp_path / "robot.yaml").write_text(sidecar)
    plain = read_loop_model(tmp_path / "robot.urdf").ranges
    assert plain == {"j1": (-3.0, 3.0), "j2": (-3.0, 3.0)}
    (tmp_path / "robot.yaml").write_text(sidecar + "joint_name: [j2]\njoint_type: [SPHERICAL]\n")
    assert read_loop_model(tmp_path / "robot.urdf").ranges == {"j1": (-3.0, 3.0)}


def test_a_body_free_to_turn_three_ways_is_no_spin(tmp_path: Path) -> None:
    """A massive body on a ball whose centre a point loop also holds (the loop is
    redundant): it is held twice, like a spinning rod, but it can turn about any line
    through the centre, three motions, so none of them is an idle spin (the spin rule
    takes a cluster's motion only when it is the only one): mobility 3, idle 0, as the
    spherical pendulum it is."""
    parts = ['<robot name="ball">', '<link name="base"/>', _revolute("ball", "base", "body")]
    parts += [_frame("on_body", "body", "0 0 0"), _frame("on_base", "base", "0 0 0")]
    parts += [_frame("tip", "body", "1 0 0"), "</robot>"]
    (tmp_path / "robot.urdf").write_text("\n".join(parts), encoding="utf-8")
    (tmp_path / "robot.yaml").write_text(
        "closed_loop: [['on_base', 'on_body']]\ntype: ['3d']\n"
        "joint_name: [ball]\njoint_type: [SPHERICAL]\n"
    )
    pose = _regular_pose(tmp_path / "robot.urdf")
    assert (pose["mobility"], pose["idle"]) == (3, 0)


def test_a_screw_motion_is_no_spin(tmp_path: Path) -> None:
    """A massive nut on a slider along z and a revolute about z that a <mimic> ties to
    it (turn = 5·lift: a screw), its axis also held by a redundant cylindrical loop: it
    is held twice and has one motion, but a helical one (pitch 1/5 m per radian), not a
    turn about a line, so it is a degree of freedom, not an idle spin: mobility 1."""
    limit = '<limit effort="1" velocity="1" lower="-1" upper="1"/>'
    parts = ['<robot name="screw">', '<link name="base"/>', '<link name="slider"/>']
    parts += [
        '<joint name="lift" type="prismatic"><parent link="base"/><child link="slider"/>'
        f'<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>{limit}</joint>',
        f'<link name="nut">{_inertial()}</link>',
        '<joint name="turn" type="revolute"><parent link="slider"/><child link="nut"/>'
        '<origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        f'<mimic joint="lift" multiplier="5" offset="0"/>{limit}</joint>',
    ]
    parts += [_frame("on_nut", "nut", "0 0 0.5"), _frame("on_base", "base", "0 0 0.5")]
    parts += [_frame("tip", "nut", "1 0 0"), "</robot>"]
    (tmp_path / "robot.urdf").write_text("\n".join(parts), encoding="utf-8")
    (tmp_path / "robot.yaml").write_text(
        "closed_loop: [['on_base', 'on_nut']]\ntype: ['cylindrical']\n"
    )
    pose = _regular_pose(tmp_path / "robot.urdf")
    assert (pose["mobility"], pose["idle"]) == (1, 0)
