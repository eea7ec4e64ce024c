"""The MuJoCo oracle (tests/mujoco_oracle.py) against hand-derived counts and against its
own second computation (finite differences of the equality residuals).

Each small model is written here; its count is derived by hand in its docstring. The
Menagerie files are tests/data/menagerie/<model>/<file>.xml (README there).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests import mujoco_oracle as mo

DATA = Path(__file__).parent / "data"

# A planar four-bar in the x-z plane (hinges about y): crank 1 m up, coupler 2 m along
# x, rocker to (0.5, 0, -1.4) from the coupler's end; the rocker's end is held to the
# world by a connect (a ball). Grübler in the plane: 3 (4 - 1) - 2 * 4 = 1; MuJoCo's
# connect has 3 rows, the one along y is zero (every motion is planar): rank 2 of 3
# columns, nullity 1.
FOUR_BAR = """
<mujoco>
  <worldbody>
    <body name="crank">
      <joint name="a" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 1" size="0.02"/>
      <body name="coupler" pos="0 0 1">
        <joint name="b" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 2 0 0" size="0.02"/>
        <body name="rocker" pos="2 0 0">
          <joint name="c" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0.5 0 -1.4" size="0.02"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect body1="rocker" body2="world" anchor="0.5 0 -1.4"/>
  </equality>
  {extra}
</mujoco>
"""

# Two hinges coupled by a joint equality (b = 0.5 a): one row, 2 - 1 = 1.
COUPLED = """
<mujoco>
  <worldbody>
    <body><joint name="a" axis="0 0 1"/><geom size="0.1"/>
      <body pos="1 0 0"><joint name="b" axis="0 0 1"/><geom size="0.1"/></body>
    </body>
  </worldbody>
  <equality><joint joint1="b" joint2="a" polycoef="0 0.5 0 0 0"/></equality>
</mujoco>
"""

# Three hinges, a fixed tendon a + 2 b - c held by a tendon equality, a motor on the
# tendon: one row, 3 - 1 = 2; nu = 1.
TENDON = """
<mujoco>
  <worldbody>
    <body><joint name="a" axis="0 0 1"/><geom size="0.1"/>
      <body pos="1 0 0"><joint name="b" axis="0 0 1"/><geom size="0.1"/>
        <body pos="1 0 0"><joint name="c" axis="0 0 1"/><geom size="0.1"/></body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="t"><joint joint="a" coef="1"/><joint joint="b" coef="2"/>
      <joint joint="c" coef="-1"/></fixed>
  </tendon>
  <equality><tendon tendon1="t"/></equality>
  <actuator><motor tendon="t"/></actuator>
</mujoco>
"""

# A planar 3R arm (hinges about y, at (0,0,0), (1,0,0) and (1,0,1): not on one line)
# whose end is welded to the world: 6 rows, only the in-plane x, z and the rotation
# about y are nonzero: rank 3 of 3 columns, nullity 0. (With the three hinges on one
# line the arm is stretched, a serial singularity: rank 2.)
# A 7R arm with axes in general directions welded likewise: rank 6 of 7, nullity 1.
WELD_PLANAR = """
<mujoco>
  <worldbody>
    <body><joint axis="0 1 0"/><geom type="capsule" fromto="0 0 0 1 0 0" size="0.02"/>
      <body pos="1 0 0"><joint axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.02"/>
        <body name="end" pos="0 0 1"><joint axis="0 1 0"/><geom size="0.05"/></body>
      </body>
    </body>
  </worldbody>
  <equality><weld body1="end"/></equality>
</mujoco>
"""


_OFFSETS = [
    "0.3 0 0",
    "0 0.3 0.1",
    "0.2 0 0.3",
    "0 -0.2 0.3",
    "0.3 0.1 0",
    "0.1 0.3 0.2",
    "0.2 0.2 0",
]


def _chain(axes: list[str], weld: bool) -> str:
    """A chain of hinges with these axes, each body offset from its parent by the next
    of ``_OFFSETS`` (joint origins not on one line); the last body "end" welded to the
    world when ``weld``."""
    last = len(axes) - 1
    text = (
        f'<body name="end" pos="{_OFFSETS[last]}"><joint axis="{axes[last]}"/>'
        '<geom size="0.05"/></body>'
    )
    for k in range(len(axes) - 2, -1, -1):
        text = (
            f'<body pos="{_OFFSETS[k]}"><joint axis="{axes[k]}"/><geom size="0.05"/>{text}</body>'
        )
    eq = '<equality><weld body1="end"/></equality>' if weld else ""
    return f"<mujoco><worldbody>{text}</worldbody>{eq}</mujoco>"


WELD_7R = _chain(["0 0 1", "0 1 0", "1 0 0", "1 1 0", "0 1 1", "1 0 1", "1 2 3"], weld=True)

# The four-bar on a floating base (a free joint): MuJoCo has nv = 6 + 3; the oracle drops
# the six free columns and finds the four-bar's nullity 1.
FLOATING = """
<mujoco>
  <worldbody>
    <body name="base"><freejoint/><geom size="0.1"/>
      <body name="crank">
        <joint axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0 0 1" size="0.02"/>
        <body pos="0 0 1"><joint axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 2 0 0" size="0.02"/>
          <body name="rocker" pos="2 0 0"><joint axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 0.5 0 -1.4" size="0.02"/></body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality><connect body1="rocker" body2="base" anchor="0.5 0 -1.4"/></equality>
</mujoco>
"""


def _write(tmp_path: Path, text: str, name: str = "model.xml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _fd_agrees(path: Path, keyframe: str | None = None) -> mo.OracleResult:
    """The oracle's rank equals the finite-difference rank at the same (closed)
    configuration; returns the oracle's result."""
    result = mo.nullity(path, keyframe=keyframe)
    model = mo.compile_without_files(path)
    q = mo.configuration(model, keyframe)
    if result.residual_file > mo.CLOSE_TOL:  # the oracle closed it: do the same here
        _J, _, _, data = mo.equality_jacobian(model, q)
        keep = [i for i in range(model.nv) if i not in set(result.free_columns)]
        q = mo._close(model, data, q, keep)
    rank, D = mo.finite_difference_rank(path, q)
    assert rank == result.rank
    assert D.shape == (result.rows, result.columns)
    return result


@pytest.mark.parametrize(
    ("text", "nullity", "rank", "rows", "nu"),
    [
        (FOUR_BAR.format(extra=""), 1, 2, 3, 0),
        (COUPLED, 1, 1, 1, 0),
        (TENDON, 2, 1, 1, 1),
        (WELD_PLANAR, 0, 3, 6, 0),
        (WELD_7R, 1, 6, 6, 0),
    ],
    ids=["four-bar-connect", "joint-coupling", "tendon-equality", "weld-planar", "weld-7R"],
)
def test_hand_counts(
    tmp_path: Path, text: str, nullity: int, rank: int, rows: int, nu: int
) -> None:
    result = _fd_agrees(_write(tmp_path, text))
    assert (result.nullity, result.rank, result.rows, result.nu) == (nullity, rank, rows, nu)
    assert result.free_columns == ()
    assert result.residual < 1e-12


def test_weld_open_chain_is_free(tmp_path: Path) -> None:
    """The same 7R chain without its weld has no equality rows: nullity 7."""
    result = mo.nullity(_write(tmp_path, _chain(["0 0 1"] * 7, weld=False)))
    assert (result.nullity, result.rows) == (7, 0)


def test_free_joint_columns_dropped(tmp_path: Path) -> None:
    result = _fd_agrees(_write(tmp_path, FLOATING))
    assert result.nv == 9
    assert result.free_columns == (0, 1, 2, 3, 4, 5)
    assert (result.columns, result.nullity) == (3, 1)


def test_keyframe_is_closed_first(tmp_path: Path) -> None:
    """A keyframe with the crank turned 0.3 rad is not closed (the connect's second
    anchor is computed at qpos0); the oracle closes it and counts there."""
    path = _write(
        tmp_path, FOUR_BAR.format(extra='<keyframe><key name="k" qpos="0.3 0 0"/></keyframe>')
    )
    result = _fd_agrees(path, keyframe="k")
    assert result.configuration == "k"
    assert result.residual_file > 0.1
    assert result.residual < 1e-10
    assert result.nullity == 1


def test_inactive_equality_has_no_rows(tmp_path: Path) -> None:
    text = FOUR_BAR.format(extra="").replace(
        'anchor="0.5 0 -1.4"', 'anchor="0.5 0 -1.4" active="false"'
    )
    result = mo.nullity(_write(tmp_path, text))
    assert result.inactive == ("#0",)
    assert (result.rows, result.nullity) == (0, 3)


def test_meshes_and_textures_are_not_needed(tmp_path: Path) -> None:
    """A mesh geom (by default class, with no type written) and a textured material
    whose files do not exist: compiled without them, the count is the four-bar's."""
    extra = """<asset><mesh name="m" file="missing.stl"/>
      <texture name="t" type="2d" file="missing.png"/><material name="mt" texture="t"/></asset>
      <default><default class="vis"><geom type="mesh" mesh="m" material="mt"/></default>
      </default>"""
    text = (
        FOUR_BAR.format(extra=extra)
        .replace(
            '<joint name="c" axis="0 1 0"/>', '<joint name="c" axis="0 1 0"/><geom class="vis"/>'
        )
        .replace(
            '<joint name="a" axis="0 1 0"/>', '<joint name="a" axis="0 1 0"/><geom mesh="m"/>'
        )
    )
    result = mo.nullity(_write(tmp_path, text))
    assert (result.nullity, result.rows) == (1, 3)


def test_errors(tmp_path: Path) -> None:
    with pytest.raises(mo.OracleError, match="no keyframe 'home'"):
        mo.nullity(_write(tmp_path, COUPLED), keyframe="home")
    with pytest.raises(mo.OracleError, match=r"bad\.xml: MuJoCo cannot compile it"):
        mo.nullity(_write(tmp_path, COUPLED.replace('joint2="a"', 'joint2="zz"'), "bad.xml"))


def test_sparse_jacobian_is_densified(tmp_path: Path) -> None:
    """The sparse layout of efc_J gives the dense one."""
    import mujoco

    model = mo.compile_without_files(_write(tmp_path, WELD_7R))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    dense = mo.dense_jacobian(model, data)
    model.opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert mujoco.mj_isSparse(model)
    np.testing.assert_allclose(mo.dense_jacobian(model, data), dense, atol=1e-14)


def _declared_rows(path: Path) -> int:
    """3 per connect, 6 per weld, 1 per joint or tendon equality, read from the XML with
    xml.etree (every equality of these files is active)."""
    import xml.etree.ElementTree as ET

    per = {"connect": 3, "weld": 6, "joint": 1, "tendon": 1}
    root = ET.parse(path).getroot()
    return sum(per[child.tag] for eq in root.iter("equality") for child in eq)


REPO_MJCF = [
    *sorted((DATA / "menagerie").glob("*/*.xml")),
    DATA / "pinocchio" / "closed_chain.xml",
]


@pytest.mark.parametrize("path", REPO_MJCF, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_repository_files(path: Path) -> None:
    """Every MJCF file of the repository: the rows are the declared ones, and the rank
    equals the finite-difference rank."""
    result = _fd_agrees(path)
    assert result.rows == _declared_rows(path)
    assert result.inactive == ()


def test_robotiq_hand_count() -> None:
    """The 2F-85: each finger is a planar five-bar (base, driver, coupler, follower,
    spring link: 4 hinges and the connect's pin, mobility 2), the two drivers coupled by
    a joint equality: 2 + 2 - 1 = 3; one tendon actuator, nu = 1."""
    result = mo.nullity(DATA / "menagerie" / "robotiq_2f85" / "2f85.xml")
    assert (result.nullity, result.nu, result.columns) == (3, 1, 8)
