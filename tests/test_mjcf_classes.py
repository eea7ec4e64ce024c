"""The classes of Menagerie files issue #22 found unread, each reproduced by a small MJCF
model written here and compared with MuJoCo alone (``tests/mujoco_oracle.py``: the
nullity of MuJoCo's equality-constraint Jacobian and ``nu``, MuJoCo reading the file and
its includes itself):

- a mechanism whose only constraints are ``<joint>`` equalities (no loop);
- ``<include>`` trees (MuJoCo's own include resolution against gcasing's expansion), and
  the includes refused in one line: a ``..`` escape, an absolute path, a link out of
  the model's folder, a cycle, too many;
- a geom that names a mesh without ``type="mesh"`` (its type from a default class, or
  none);
- a light body whose inertia degenerates once its mesh geoms are small spheres;
- a hand coupled only by tendon actuators (no equality), and a plain tree refused;
- spatial-tendon actuators (sites, a pulley, a wrapping cylinder and sphere): their rows
  against MuJoCo's ``actuator_moment`` at random configurations.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gcasing.errors import DescriptionError
from gcasing.model.loop_files import read_loop_model
from gcasing.model.loops import LoopModel
from gcasing.verdict.loopsession import LoopSession
from tests import mujoco_oracle as mo
from tests.test_mjcf import _one_line


def _agree(path: Path) -> tuple[LoopModel, Any]:
    """gcasing's mobility + idle and actuator count at the file's configuration equal the
    oracle's nullity and ``nu``; the model and the verdict."""
    lm = read_loop_model(path)
    v = LoopSession.open(lm).at({}).verdict
    assert v is not None
    oracle = mo.nullity(path)
    counted = len(v.actuators) + len(lm.contact_actuators)
    assert (v.mobility + v.idle, counted) == (oracle.nullity, oracle.nu)
    return lm, v


ARM = """<mujoco model="coupled arm">
  <worldbody>
    <body name="l1"><joint name="j1" axis="0 0 1"/>
      <geom type="capsule" size=".05" fromto="0 0 0 .3 0 0"/>
      <body name="l2" pos=".3 0 0"><joint name="j2" axis="0 0 1"/>
        <geom type="capsule" size=".05" fromto="0 0 0 .3 0 0"/>
        <body name="l3" pos=".3 0 0"><joint name="j3" axis="0 1 0"/><geom size=".05"/>
          <body name="f1" pos=".05 0 0"><joint name="f1" type="slide" axis="0 1 0"/>
            <geom size=".01"/></body>
          <body name="f2" pos=".05 0 0"><joint name="f2" type="slide" axis="0 -1 0"/>
            <geom size=".01"/></body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality><joint joint1="f2" joint2="f1" polycoef="0 1 0 0 0"/>
    <joint joint1="j3" joint2="j2" polycoef="0.1 -0.5 0.2 0 0"/></equality>
  <actuator><motor joint="j1"/><motor joint="j2"/><position joint="f1"/></actuator>
</mujoco>
"""


def test_couplings_only_arm(tmp_path: Path) -> None:
    """An arm whose constraints are two joint couplings (a gripper's mirrored fingers, a
    quadratic wrist coupling), no loop: 5 joints − 2 couplings = 3 motions, 3 actuators,
    fully actuated; ``check`` gives the closure verdict and says why no platform."""
    from typer.testing import CliRunner

    from gcasing.cli import app

    path = tmp_path / "arm.xml"
    path.write_text(ARM)
    lm, v = _agree(path)
    assert (lm.loops, len(lm.couplings)) == ((), 2)
    assert (v.mobility, v.idle, v.actuation, v.kind) == (3, 0, "full", "none")
    assert v.generic.serial == 0 and v.sigma_serial == 1.0  # no cut frame to hold
    result = CliRunner().invoke(app, ["check", str(path), "--configuration", "j2=0.4"])
    assert result.exit_code == 0, result.output
    assert "0 loops, 2 couplings" in result.output
    assert "no loop closes onto a platform" in result.output
    # Away from qpos0 (j2 = 0.4, the coupling's slope -0.5 + 0.4 · 0.4): still 3.
    q = LoopSession.open(lm, lm.configuration({"j2": 0.4})).start.q
    assert abs(lm.residual(q)).max() < 1e-10 and abs(q[lm.columns["j2"][0]] - 0.4) < 0.4


def test_adhesion_actuators_counted_apart(tmp_path: Path) -> None:
    """Two adhesion actuators (body transmissions, as the fruit fly's feet): MuJoCo's
    ``nu`` counts them (5 = 3 + 2); they drive no joint rate (their ``actuator_moment``
    rows are zero), so the verdict is the arm's own (3 actuators, fully actuated) and the
    two are named apart, in the header and in JSON."""
    import json

    import mujoco
    from typer.testing import CliRunner

    from gcasing.cli import app

    text = ARM.replace(
        "</actuator>",
        '<adhesion name="grip1" body="f1" ctrlrange="0 1"/>'
        '<adhesion name="grip2" body="f2" ctrlrange="0 1"/></actuator>',
    )
    path = tmp_path / "arm.xml"
    path.write_text(text)
    lm, v = _agree(path)
    assert lm.contact_actuators == ("grip1", "grip2")
    assert (len(v.actuators), v.actuation) == (3, "full")
    model = mo.compile_without_files(path)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    moment = mo.actuator_moment(model, data)
    assert np.all(moment[3:] == 0) and np.all(np.abs(moment[:3]).sum(axis=1) > 0)
    result = CliRunner().invoke(app, ["check", str(path)])
    assert "2 more act through contacts, on no joint" in result.output, result.output
    result = CliRunner().invoke(app, ["check", str(path), "--format", "json"])
    assert json.loads(result.output)["contact_actuators"] == ["grip1", "grip2"]


def _tree(root: Path) -> Path:
    """main.xml including a body file (which includes its finger relative to its own
    folder), an equality file and an actuator file."""
    (root / "parts").mkdir()
    (root / "parts" / "arm.xml").write_text(
        "<mujoco><body name='l1'><joint name='j1'/><geom size='.05'/>"
        "<body name='l2' pos='.3 0 0'><joint name='j2'/><geom size='.05'/>"
        "<include file='finger.xml'/></body></body></mujoco>"
    )
    (root / "parts" / "finger.xml").write_text(
        "<mujoco><body name='f' pos='.1 0 0'><joint name='jf' type='slide'/>"
        "<geom size='.01'/></body></mujoco>"
    )
    (root / "equality.xml").write_text(
        "<mujoco><equality><joint joint1='jf' joint2='j2' polycoef='0 0.01 0 0 0'/>"
        "</equality></mujoco>"
    )
    (root / "act.xml").write_text("<mujoco><actuator><motor joint='j1'/></actuator></mujoco>")
    main = root / "main.xml"
    main.write_text(
        "<mujoco><worldbody><include file='parts/arm.xml'/></worldbody>"
        "<include file='equality.xml'/><include file='act.xml'/></mujoco>"
    )
    return main


def test_include_tree_as_mujoco_reads_it(tmp_path: Path) -> None:
    """The expanded tree is the model MuJoCo builds from the files itself (the oracle
    compiles with ``MjSpec.from_file``): 3 joints − 1 coupling, 1 actuator."""
    lm, v = _agree(_tree(tmp_path))
    assert set(lm.joints) == {"j1", "j2", "jf"} and len(lm.couplings) == 1
    assert (v.mobility, len(v.actuators)) == (2, 1)


def test_hostile_includes_are_one_line(tmp_path: Path) -> None:
    """Includes that leave the model's folder, a FIFO, cycles and too many: refused in
    one line naming the including file and the element, before anything is read
    (paths through :func:`gcasing.io.inputs.referenced`, as every path written in a file)."""
    import gcasing.model.mjcf

    inside = tmp_path / "model"
    inside.mkdir()
    (tmp_path / "outside.xml").write_text("<mujoco><worldbody/></mujoco>")
    main = inside / "m.xml"
    cases = {
        "<include file='../outside.xml'/>": "<include file>: '../outside.xml' leads out of",
        f"<include file='{tmp_path / 'outside.xml'}'/>": "is an absolute path",
        "<include file='link.xml'/>": "<include file>: 'link.xml' leads out of",
        "<include file='fifo.xml'/>": "<include file>: 'fifo.xml' is a FIFO",  # not opened
        "<include file='m.xml'/>": "<include file='m.xml'>: includes itself",
        "<include file='none.xml'/>": "<include file='none.xml'>: no such included MJCF",
        "<include file='notmjcf.xml'/>": "its root element is <robot>, not <mujoco>",
    }
    os.symlink(tmp_path / "outside.xml", inside / "link.xml")
    os.mkfifo(inside / "fifo.xml")
    (inside / "notmjcf.xml").write_text("<robot/>")
    for include, says in cases.items():
        main.write_text(f"<mujoco>{include}<worldbody/></mujoco>")
        line = _one_line("check", main)
        assert says in line, line
        assert "m.xml" in line
    # A chain of includes longer than the bounds.
    for k in range(12):
        (inside / f"c{k}.xml").write_text(f"<mujoco><include file='c{k + 1}.xml'/></mujoco>")
    (inside / "c12.xml").write_text("<mujoco/>")
    main.write_text("<mujoco><include file='c0.xml'/><worldbody/></mujoco>")
    assert "nested deeper than 8" in _one_line("check", main)
    many = "".join(
        "<include file='c12.xml'/>" for _ in range(gcasing.model.mjcf_compile.MAX_INCLUDES + 1)
    )
    main.write_text(f"<mujoco>{many}<worldbody/></mujoco>")
    assert f"more than {gcasing.model.mjcf_compile.MAX_INCLUDES} includes" in _one_line(
        "check", main
    )


def test_expanded_document_is_bounded(tmp_path: Path) -> None:
    """The body and joint limits apply to the expanded document: an included file of
    300 joints is refused as the same file written whole is."""
    nested = "".join("<body pos='0 0 .1'><joint/><geom size='.01'/>" for _ in range(300))
    (tmp_path / "big.xml").write_text(f"<mujoco>{nested}{'</body>' * 300}</mujoco>")
    main = tmp_path / "m.xml"
    main.write_text("<mujoco><worldbody><include file='big.xml'/></worldbody></mujoco>")
    with pytest.raises(DescriptionError, match="300 joints: at most 256"):
        read_loop_model(main)
    (tmp_path / "bad.xml").write_text("<mujoco><body pos='nan 0 0'><joint/></body></mujoco>")
    main.write_text("<mujoco><worldbody><include file='bad.xml'/></worldbody></mujoco>")
    with pytest.raises(DescriptionError, match="unusable number"):
        read_loop_model(main)


MESHES = """<mujoco>
  <default><default class="visual"><geom type="mesh" contype="0"/></default></default>
  <asset><mesh name="m1" file="absent1.stl"/><mesh name="m2" file="absent2.obj"/></asset>
  <worldbody>
    <body name="a"><joint name="ja"/><geom class="visual" mesh="m1"/>
      <body name="b" pos=".2 0 0"><joint name="jb"/><geom mesh="m2"/></body>
    </body>
  </worldbody>
  <equality><joint joint1="jb" joint2="ja"/></equality>
</mujoco>
"""


def test_geoms_naming_a_mesh_without_its_type(tmp_path: Path) -> None:
    """A geom of type mesh by its default class, and one naming a mesh with no type
    (MuJoCo fits a sphere to the mesh): both replaced, the mesh files never read."""
    path = tmp_path / "m.xml"
    path.write_text(MESHES)
    _, v = _agree(path)
    assert v.mobility == 1


def test_degenerate_inertia_of_small_spheres(tmp_path: Path) -> None:
    """A light body of three co-located mesh geoms (a fly's head, centimetre units):
    the 1 mm spheres give it a principal inertia MuJoCo rejects; compiled with the
    lower bound, every body's mass is MuJoCo's own (the bound changes no mass)."""
    import mujoco

    from gcasing.model.mjcf_compile import MIN_INERTIA, compile_mjcf

    geoms = "".join(f"<geom mesh='m{k}' density='0.7'/>" for k in range(3))
    xml = (
        "<mujoco><asset>"
        + "".join(f"<mesh name='m{k}' file='x.stl'/>" for k in range(3))
        + "</asset><worldbody><body name='thorax'><joint name='t'/><geom size='.05'/>"
        f"<body name='head' pos='.05 0 0'><joint name='h1'/><joint name='h2' axis='0 1 0'/>"
        f"{geoms}</body></body></worldbody>"
        "<tendon><fixed name='neck'><joint joint='h1' coef='1'/></fixed></tendon>"
        "<actuator><motor tendon='neck'/></actuator></mujoco>"
    )
    path = tmp_path / "fly.xml"
    path.write_text(xml)
    spec = mujoco.MjSpec.from_string(xml)
    for geom in spec.geoms:
        if geom.meshname:
            geom.type, geom.meshname = mujoco.mjtGeom.mjGEOM_SPHERE, ""
            geom.size = np.array([1e-3, 0, 0])
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    with pytest.raises(ValueError, match="inertia must have positive eigenvalues"):
        spec.compile()
    spec.compiler.boundinertia = MIN_INERTIA
    masses = np.array(spec.compile().body_mass)
    mj = compile_mjcf(path, xml)
    assert np.array_equal(np.array(mj.body_mass), masses) and masses[2] > 0
    lm = read_loop_model(path)
    v = LoopSession.open(lm).at({}).verdict
    assert v is not None and (v.mobility + v.idle, len(v.actuators)) == (3, mj.nu)


HAND = """<mujoco>
  <worldbody>
    <body name="palm">
      <body name="a1" pos=".02 0 0"><joint name="a1" axis="0 1 0"/><geom size=".01"/>
        <body name="a2" pos="0 0 .04"><joint name="a2" axis="0 1 0"/><geom size=".01"/></body>
      </body>
      <body name="b1" pos="-.02 0 0"><joint name="b1" axis="0 1 0"/><geom size=".01"/>
        <body name="b2" pos="0 0 .04"><joint name="b2" axis="0 1 0"/><geom size=".01"/>
          <body name="b3" pos="0 0 .03"><joint name="b3" axis="0 1 0"/><geom size=".01"/>
          </body></body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="ta"><joint joint="a1" coef="1"/><joint joint="a2" coef="1"/></fixed>
    <fixed name="tb"><joint joint="b2" coef="1"/><joint joint="b3" coef="0.5"/></fixed>
  </tendon>
  <actuator><position tendon="ta"/><position tendon="tb"/><motor joint="b1"/></actuator>
</mujoco>
"""


def test_tendon_only_hand(tmp_path: Path) -> None:
    """Two fingers driven by fixed tendons, no equality: zero closure rows, mobility the
    joints' count (5), the actuators MuJoCo's (3: two tendons and a joint)."""
    path = tmp_path / "hand.xml"
    path.write_text(HAND)
    lm, v = _agree(path)
    assert lm.rows == 0
    assert (v.mobility, v.actuated_rank, v.actuation) == (5, 3, "under")
    assert [a.transmission for a in lm.actuators] == ["tendon", "tendon", "joint"]


def test_a_tendon_that_crosses_no_joint_adds_no_actuated_motion(tmp_path: Path) -> None:
    """A spatial tendon between two sites of one body (a muscle of MS-Human-700 crossing
    no joint): MuJoCo's row is zero, so the hand's actuated rank stays the rank of
    MuJoCo's ``actuator_moment`` (3 of its 4 actuators); a roundoff row normalised to
    unit length would add a fourth direction."""
    import mujoco

    text = (
        HAND.replace(
            '<geom size=".01"/>\n          </body>',
            '<geom size=".01"/><site name="s1" pos=".01 0 0"/><site name="s2" pos="0 .01 .02"/>'
            "\n          </body>",
        )
        .replace(
            "</tendon>",
            '<spatial name="idle"><site site="s1"/><site site="s2"/></spatial></tendon>',
        )
        .replace("</actuator>", '<motor tendon="idle"/></actuator>')
    )
    path = tmp_path / "hand.xml"
    path.write_text(text)
    lm, _ = _agree(path)
    model = mo.compile_without_files(path)
    data = mujoco.MjData(model)
    data.qpos[:] = [0.3, -0.7, 0.4, 1.1, -0.2]
    mujoco.mj_forward(model, data)
    moment = mo.actuator_moment(model, data)
    assert (model.nu, np.linalg.matrix_rank(moment)) == (4, 3)
    q = lm.configuration({"a1": 0.3, "a2": -0.7, "b1": 0.4, "b2": 1.1, "b3": -0.2})
    pose = LoopSession.open(lm, q).at({})
    assert pose.verdict is not None
    assert (pose.verdict.mobility, pose.verdict.actuated_rank) == (5, 3)
    assert np.abs(lm.actuator_rows(q)[3]).max() < 1e-15


SPATIAL = """<mujoco>
  <worldbody>
    <site name="s0" pos="0 .02 .01"/>
    <body name="l1"><joint name="j1" axis="0 0 1"/>
      <geom type="capsule" size=".01" fromto="0 0 0 .1 0 0"/>
      <site name="s1" pos=".05 .02 0"/>
      <geom name="wrap" type="cylinder" size=".015 .01" pos=".1 0 0"/>
      <site name="side" pos=".1 .05 0"/>
      <body name="l2" pos=".1 0 0"><joint name="j2" axis="0 0 1"/>
        <joint name="j3" axis="0 1 0"/><geom type="capsule" size=".01" fromto="0 0 0 .1 0 0"/>
        <site name="s2" pos=".08 .01 0"/><site name="s3" pos=".1 -.01 .01"/>
        <geom name="ball" type="sphere" size=".012" pos=".05 0 0"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="straight"><site site="s0"/><site site="s1"/><site site="s2"/></spatial>
    <spatial name="wrapped"><site site="s1"/><geom geom="wrap" sidesite="side"/>
      <site site="s2"/><geom geom="ball"/><site site="s3"/></spatial>
    <spatial name="pulley"><site site="s0"/><site site="s1"/><pulley divisor="2"/>
      <site site="s1"/><site site="s3"/></spatial>
  </tendon>
  <actuator><motor tendon="straight"/><motor tendon="wrapped"/><motor tendon="pulley"/>
  </actuator>
</mujoco>
"""


def test_spatial_tendon_rows_are_mujocos(tmp_path: Path) -> None:
    """Each spatial tendon actuator's row (sites; a wrapping cylinder with a side site and
    a sphere; a pulley) equals MuJoCo's ``actuator_moment`` at the file's configuration
    and at random ones (MuJoCo's qpos of gcasing's q written from the joints' names);
    the counts are the oracle's."""
    import mujoco

    path = tmp_path / "spatial.xml"
    path.write_text(SPATIAL)
    lm, _ = _agree(path)
    assert [a.transmission for a in lm.actuators] == ["spatial"] * 3
    mj = mo.compile_without_files(path)
    data = mujoco.MjData(mj)
    rng = np.random.default_rng(7)
    wrapped = 0
    for trial in range(6):
        qpos = np.array(mj.qpos0) + (rng.uniform(-1.2, 1.2, mj.nq) if trial else 0)
        q = lm.file_configuration()
        for j in range(mj.njnt):
            name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j)
            q[lm.model.joints[lm.model.getJointId(name)].idx_q] = qpos[mj.jnt_qposadr[j]]
        data.qpos[:] = qpos
        mujoco.mj_forward(mj, data)
        moment = mo.actuator_moment(mj, data)
        rows = lm.actuator_rows(q)
        for j in range(mj.njnt):
            name = mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_JOINT, j)
            column = lm.columns[name][0]
            assert np.allclose(rows[:, column], moment[:, mj.jnt_dofadr[j]], atol=1e-12)
        wrapped += int(data.ten_wrapnum[1]) > 3  # the path touched a geom
        assert np.abs(rows).max() > 1e-3
    assert wrapped >= 2  # the wrapping was exercised, not only the straight path


ROBOTIQ = Path(__file__).parent / "data" / "menagerie" / "robotiq_2f85" / "2f85.xml"


def test_fixed_tendon_actuator_as_a_coordinate() -> None:
    """The 2F-85's one actuator drives the fixed tendon ``split`` (0.5 of each driver):
    ``--actuators fingers_actuator=v`` mounts with the tendon held at ``v``. Checked
    with MuJoCo: its ``ten_length`` of ``split`` at the mounted configuration is ``v``
    and its equality residuals vanish there; a scan's rows are at the values asked."""
    import mujoco
    from typer.testing import CliRunner

    from gcasing.cli import app
    from tests.test_mjcf import _mujoco, _qpos

    lm = read_loop_model(ROBOTIQ)
    session = LoopSession.open(lm)
    space = session.actuator_space()
    assert space.task == ["fingers_actuator"] and space.units == {"fingers_actuator": "rad"}
    mj = _mujoco(ROBOTIQ)
    data = mujoco.MjData(mj)
    tendon = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_TENDON, "split")
    for value in (0.1, 0.4, 0.7):
        pose = session.at({"fingers_actuator": value})
        assert pose.status == "closed" and pose.verdict is not None
        data.qpos[:] = _qpos(mj, lm, pose.mounting.q)
        mujoco.mj_forward(mj, data)
        assert abs(data.ten_length[tendon] - value) < 1e-9
        rows = data.efc_type == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        assert np.abs(data.efc_pos[rows]).max() < 1e-9
        assert abs(pose.actuators["fingers_actuator"] - value) < 1e-9
        assert pose.verdict.mobility == 3
    result = CliRunner().invoke(
        app, ["scan", str(ROBOTIQ), "--range", "fingers_actuator=0.1:0.7:3", "--format", "csv"]
    )
    assert result.exit_code == 0, result.output
    lines = [line.split(",") for line in result.output.splitlines() if line and line[0] != "#"]
    assert lines[0][0] == "fingers_actuator"
    assert [round(float(row[0]), 9) for row in lines[1:]] == [0.1, 0.4, 0.7]


SDF_PLUGIN = """  <extension>
    <plugin plugin="mujoco.sdf.sdflib"><instance name="sdf"><config key="aabb" value="0"/>
    </instance></plugin>
  </extension>
  <asset><mesh name="shell" file="shell.stl"/></asset>
"""


def test_sdf_plugin_geoms(tmp_path: Path) -> None:
    """An onshape-to-robot export's SDF geoms (orbita_mujoco: ``type="sdf"`` with a
    ``mujoco.sdf.sdflib`` plugin instance, which MuJoCo loads from a library when it
    parses the file): read without the plugin and the mesh file, with the mechanism of
    the same file without them (the oracle's count of that file)."""
    plain = tmp_path / "plain.xml"
    plain.write_text(ARM)
    sdf = ARM.replace("<worldbody>", SDF_PLUGIN + "  <worldbody>", 1).replace(
        '<geom size=".05"/>',
        '<geom size=".05"/><geom type="sdf" mesh="shell"><plugin instance="sdf"/></geom>',
        1,
    )
    assert sdf.count("sdf") > 3
    path = tmp_path / "sdf.xml"
    path.write_text(sdf)
    lm = read_loop_model(path)
    v = LoopSession.open(lm).at({}).verdict
    assert v is not None
    oracle = mo.nullity(plain)
    assert (v.mobility + v.idle, len(v.actuators)) == (oracle.nullity, oracle.nu)
