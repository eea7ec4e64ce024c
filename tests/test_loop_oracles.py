"""Self-tests of the closed-loop oracles (``tests/loop_oracles.py``).

Each closed form is checked against a computation that does not use it: the URDF
tree's forward kinematics (the oracle's numpy FK and Pinocchio's) for the closure,
the rank of a finite-difference closure Jacobian for the parallel set, and a
sampling of the 4-bar driven from its output side for the dead points. Dimensions
are drawn at random: the 5-bar of Gepetto's example-parallel-robots is symmetric,
so its URDF is also rewritten with random joint origins (every revolute axis kept
parallel, the cut points kept at one height).

Tolerances
----------
- ``CLOSED`` = 1e-9 (metres, and on rotation matrix entries): the closed form is
  exact, the FK composes six 4×4 products; measured ≤ 1e-15.
- ``ON_SET`` = 1e-10 on the unit conditions at points placed on a set (measured
  ≤ 1e-13); on the parallel set the cut point is a double root (tangent circles),
  so a point there is only known to ``√ε`` ≈ 1e-8 (measured 5e-8) after a round trip through the
  actuators (checked to 1e-6).
- ``SPREAD`` = 1e-3: over d = 1e-3, 1e-4, 1e-5 the ratio condition / d is
  ``sin d / d`` (varies by 2e-7); the closure's rounding adds ≤ 1e-15 / 1e-5.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from tests import loop_oracles as lo

DATA = Path(__file__).parent / "data" / "example-parallel-robots"
FIVEBAR = DATA / "5bar_linkage" / "robot.urdf"
ISO6D = DATA / "5bar_linkage_iso6d" / "robot.urdf"
LOOP_JOINTS = ("mot1", "free1", "closedloop1_A", "mot2", "free2", "closedloop1_B")
CLOSED = 1e-9
ON_SET = 1e-10
SPREAD = 1e-3


def rpy_from_rotation(rotation: np.ndarray) -> tuple[float, float, float]:
    """Inverse of URDF's ``Rz(y) Ry(p) Rx(r)`` away from ``p = ±π/2``."""
    pitch = math.asin(-float(np.clip(rotation[2, 0], -1.0, 1.0)))
    roll = math.atan2(float(rotation[2, 1]), float(rotation[2, 2]))
    yaw = math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))
    return roll, pitch, yaw


def random_fivebar_urdf(rng: np.random.Generator, folder: Path) -> Path:
    """The example 5-bar with each loop joint's origin moved in the plane and turned
    about the plane's normal by random amounts; the sidecar copied beside it."""
    tree = ET.parse(FIVEBAR)
    joints = lo.urdf_joints(FIVEBAR)
    zero = lo.urdf_placements(joints, {})
    normal = zero["mot1"][:3, :3] @ joints["mot1"].axis
    for element in tree.getroot().iter("joint"):
        name = element.get("name", "")
        if name not in LOOP_JOINTS:
            continue
        joint = joints[name]
        parent_rotation = zero[joint.parent][:3, :3] if joint.parent != "built" else np.eye(3)
        local_normal = parent_rotation.T @ normal  # n in the parent link's axes
        move = rng.normal(size=3)
        move -= (move @ local_normal) * local_normal
        origin = joint.origin.copy()
        origin[:3, 3] += 0.08 * move
        turn = lo.rotation_axis_angle(local_normal, float(rng.uniform(-math.pi, math.pi)))
        origin[:3, :3] = turn @ origin[:3, :3]
        node = element.find("origin")
        assert node is not None
        node.set("xyz", " ".join(repr(float(x)) for x in origin[:3, 3]))
        node.set("rpy", " ".join(repr(x) for x in rpy_from_rotation(origin[:3, :3])))
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "robot.urdf"
    tree.write(path)
    (folder / "robot.yaml").write_text((FIVEBAR.parent / "robot.yaml").read_text())
    return path


@pytest.fixture(scope="module")
def bars(tmp_path_factory: pytest.TempPathFactory) -> list[lo.FiveBar]:
    """The example 5-bar and three of random dimensions."""
    rng = np.random.default_rng(12)
    root = tmp_path_factory.mktemp("fivebars")
    paths = [FIVEBAR] + [random_fivebar_urdf(rng, root / f"bar{k}") for k in range(3)]
    return [lo.fivebar_from_urdf(path) for path in paths]


def assembled(bar: lo.FiveBar, rng: np.random.Generator, count: int) -> list[tuple[float, float]]:
    """``count`` random actuator pairs at which the 5-bar assembles, away from its sets."""
    found: list[tuple[float, float]] = []
    while len(found) < count:
        mot1, mot2 = rng.uniform(-math.pi, math.pi, size=2)
        try:
            conditions = lo.fivebar_conditions(
                bar, lo.fivebar_closed_configuration(bar, mot1, mot2)
            )
        except ValueError:
            continue
        if min(abs(c) for c in conditions) > 0.05:
            found.append((float(mot1), float(mot2)))
    return found


def gap(placement_a: np.ndarray, placement_b: np.ndarray) -> tuple[float, float]:
    """(position distance, largest rotation-entry difference) of two 4×4 placements."""
    return (
        float(np.linalg.norm(placement_a[:3, 3] - placement_b[:3, 3])),
        float(np.abs(placement_a[:3, :3] - placement_b[:3, :3]).max()),
    )


def test_reads_the_example_fivebar() -> None:
    bar = lo.fivebar_from_urdf(FIVEBAR)
    assert bar.cut_type == "6d"
    assert [leg.joints for leg in bar.legs] == [
        ("mot1", "free1", "closedloop1_A"),
        ("mot2", "free2", "closedloop1_B"),
    ]
    # robot.urdf: free1 0.46 below mot1, closedloop1_A 0.46 below free1; mot1 and mot2
    # 0.3 apart along the base's y.
    for leg in bar.legs:
        assert leg.proximal == pytest.approx(0.46, abs=1e-12)
        assert leg.distal == pytest.approx(0.46, abs=1e-12)
    assert np.linalg.norm(bar.legs[0].pivot - bar.legs[1].pivot) == pytest.approx(0.3, abs=1e-12)
    # At q = 0 the file is open: the cut frames are 0.3 m apart.
    zero = lo.urdf_placements(lo.urdf_joints(FIVEBAR), {})
    assert gap(zero["closedloop1_A"], zero["closedloop1_B"])[0] == pytest.approx(0.3, abs=1e-9)


def test_rejects_what_is_not_a_planar_fivebar(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not the base joint"):
        lo.fivebar_from_urdf(ISO6D)
    tree = ET.parse(FIVEBAR)
    for element in tree.getroot().iter("joint"):
        if element.get("name") == "free2":
            axis = element.find("axis")
            assert axis is not None
            axis.set("xyz", "0 0.2 1")
    (tmp_path / "robot.yaml").write_text((FIVEBAR.parent / "robot.yaml").read_text())
    tree.write(tmp_path / "robot.urdf")
    with pytest.raises(ValueError, match="not parallel"):
        lo.fivebar_from_urdf(tmp_path / "robot.urdf")


def test_no_assembly_raises() -> None:
    bar = lo.fivebar_from_urdf(FIVEBAR)
    # Pivot 1 at +0.15 along e2, pivot 2 at −0.15, links along e1 at q = 0: turned
    # ±π/2 the elbows are 0.3 + 2 · 0.46 apart, beyond the distal links' 0.92.
    with pytest.raises(ValueError, match="do not meet"):
        lo.fivebar_closed_configuration(bar, math.pi / 2, -math.pi / 2)


@pytest.mark.parametrize("branch", [+1, -1])
def test_closed_configuration_closes_the_urdf_loop(bars: list[lo.FiveBar], branch: int) -> None:
    pin = pytest.importorskip("pinocchio")
    rng = np.random.default_rng(1 + branch)
    worst = 0.0
    for bar in bars:
        joints = lo.urdf_joints(bar.path)
        model = pin.buildModelFromUrdf(bar.path)
        data = model.createData()
        frame_a, frame_b = (model.getFrameId(name) for name in bar.loop)
        for mot1, mot2 in assembled(bar, rng, 4):
            q = lo.fivebar_closed_configuration(bar, mot1, mot2, branch, cut_a=rng.uniform(-3, 3))
            assert set(q) == {j.name for j in joints.values() if j.type != "fixed"}
            assert np.sign(lo.fivebar_conditions(bar, q)[0]) == branch
            placements = lo.urdf_placements(joints, q)
            own = gap(placements[bar.loop[0]], placements[bar.loop[1]])
            q_pin = pin.neutral(model)
            for index in range(1, model.njoints):
                value = q[model.names[index]]
                start, width = model.joints[index].idx_q, model.joints[index].nq
                q_pin[start : start + width] = (
                    [value] if width == 1 else [math.cos(value), math.sin(value)]
                )
            pin.framesForwardKinematics(model, data, q_pin)
            theirs = gap(data.oMf[frame_a].homogeneous, data.oMf[frame_b].homogeneous)
            worst = max(worst, *own, *theirs)
            # The two FKs agree frame by frame, not only on the gap.
            assert gap(placements[bar.loop[0]], data.oMf[frame_a].homogeneous)[0] < CLOSED
    assert worst < CLOSED


def test_singular_points_are_on_their_set(bars: list[lo.FiveBar]) -> None:
    rng = np.random.default_rng(5)
    for bar in bars:
        for which, kind in enumerate(lo.KINDS):
            placed = 0
            for _ in range(60):
                t, branch = rng.uniform(-math.pi, math.pi), int(rng.choice([-1, 1]))
                folded, solution = bool(rng.integers(2)), int(rng.choice([-1, 1]))
                try:
                    mots = lo.fivebar_singular_actuators(
                        bar, kind, t, branch, folded=folded, solution=solution
                    )
                except ValueError:
                    continue
                conditions = lo.fivebar_conditions(
                    bar, lo.fivebar_closed_configuration(bar, *mots, branch)
                )
                bound = 1e-6 if kind == "parallel" else ON_SET  # double root: see Tolerances
                assert abs(conditions[which]) <= bound, (kind, t, conditions)
                others = [abs(c) for k, c in enumerate(conditions) if k != which]
                placed += min(others) > 1e-6  # generic: on one set only
            assert placed >= 10, (bar.path, kind, placed)


def test_offset_condition_is_proportional_to_d(bars: list[lo.FiveBar]) -> None:
    rng = np.random.default_rng(6)
    for bar in bars:
        for which, kind in enumerate(lo.KINDS):
            checked = 0
            for _ in range(200):
                if checked == 4:
                    break
                t, branch = rng.uniform(-math.pi, math.pi), int(rng.choice([-1, 1]))
                folded = bool(rng.integers(2))
                try:
                    ratios = [
                        lo.fivebar_conditions(
                            bar,
                            lo.fivebar_closed_configuration(
                                bar,
                                *lo.fivebar_offset(bar, kind, t, d, branch, folded=folded),
                                branch,
                            ),
                        )[which]
                        / d
                        for d in (1e-3, 1e-4, 1e-5)
                    ]
                except ValueError:
                    continue
                assert abs(ratios[0]) > 0.5
                assert max(ratios) - min(ratios) <= SPREAD * abs(ratios[0]), (kind, ratios)
                checked += 1
            assert checked == 4, (bar.path, kind)


def closure_residual(bar: lo.FiveBar, joints: dict, q: dict[str, float]) -> np.ndarray:
    """Cut frames' gap: position difference and the rotation vector of ``R_A^T R_B``."""
    placements = lo.urdf_placements(joints, q)
    a, b = placements[bar.loop[0]], placements[bar.loop[1]]
    relative = a[:3, :3].T @ b[:3, :3]
    skew = 0.5 * (relative - relative.T)
    return np.r_[b[:3, 3] - a[:3, 3], skew[2, 1], skew[0, 2], skew[1, 0]]


def smallest_singular_value(bar: lo.FiveBar, q: dict[str, float], step: float = 1e-6) -> float:
    """σ_min of the closure Jacobian w.r.t. the passive joints (actuators and the side-A
    cut joint locked), by central differences of the numpy FK residual."""
    joints = lo.urdf_joints(bar.path)
    passive = [bar.legs[0].elbow, bar.legs[1].elbow, bar.legs[1].tip]
    columns = []
    for name in passive:
        assert name is not None
        plus, minus = dict(q), dict(q)
        plus[name] += step
        minus[name] -= step
        columns.append(
            (closure_residual(bar, joints, plus) - closure_residual(bar, joints, minus))
            / (2 * step)
        )
    return float(np.linalg.svd(np.column_stack(columns), compute_uv=False)[-1])


def test_parallel_condition_is_where_the_closure_jacobian_drops_rank(
    bars: list[lo.FiveBar],
) -> None:
    rng = np.random.default_rng(7)
    for bar in bars:
        checked = 0
        for _ in range(200):
            if checked == 3:
                break
            t, branch = rng.uniform(-math.pi, math.pi), int(rng.choice([-1, 1]))
            try:
                sigmas = [
                    smallest_singular_value(
                        bar,
                        lo.fivebar_closed_configuration(
                            bar, *lo.fivebar_offset(bar, "parallel", t, d, branch), branch
                        ),
                    )
                    for d in (1e-2, 1e-3, 1e-4)
                ]
                on_set = smallest_singular_value(
                    bar,
                    lo.fivebar_closed_configuration(
                        bar, *lo.fivebar_offset(bar, "parallel", t, 0.0, branch), branch
                    ),
                )
            except ValueError:
                continue
            ratios = np.array(sigmas) / [1e-2, 1e-3, 1e-4]
            assert on_set < 1e-7
            assert ratios.min() > 1e-3
            assert ratios.max() - ratios.min() <= 0.05 * ratios.max(), ratios
            checked += 1
        assert checked == 3, bar.path
        # And on the serial sets the locked-actuator Jacobian keeps its rank.
        serial = 0
        for t in np.linspace(-math.pi, math.pi, 40):
            for folded in (False, True):
                try:
                    mots = lo.fivebar_singular_actuators(bar, "serial1", t, +1, folded=folded)
                except ValueError:
                    continue
                q = lo.fivebar_closed_configuration(bar, *mots)
                if abs(lo.fivebar_conditions(bar, q)[0]) > 0.05:
                    assert smallest_singular_value(bar, q) > 1e-3
                    serial += 1
        assert serial >= 3


def random_fourbar(rng: np.random.Generator) -> lo.FourBar:
    """A 4-bar of random lengths in [0.5, 2] whose crank has dead points."""
    while True:
        bar = lo.FourBar(*rng.uniform(0.5, 2.0, size=4))
        if len(lo.fourbar_dead_points(bar)) > 0:
            return bar


def test_dead_points_are_the_input_extremes_when_driven_from_the_output() -> None:
    rng = np.random.default_rng(8)
    for _ in range(6):
        bar = random_fourbar(rng)
        a, b, c, d = bar.ground, bar.crank, bar.coupler, bar.rocker
        # Drive the rocker: B on its circle, the crank pin A on |A| = b, |A − B| = c.
        psi = np.linspace(-math.pi, math.pi, 200001)
        joint = np.c_[a + d * np.cos(psi), d * np.sin(psi)]
        reach = np.hypot(joint[:, 0], joint[:, 1])
        cos_gap = (b * b + reach * reach - c * c) / (2 * b * reach)
        inside = np.abs(cos_gap) <= 1
        extremes = []
        for sign in (1, -1):
            theta = np.arctan2(joint[:, 1], joint[:, 0]) + sign * np.arccos(
                np.clip(cos_gap, -1, 1)
            )
            for run in np.split(np.flatnonzero(inside), np.flatnonzero(np.diff(inside)) + 1):
                if len(run) < 3:
                    continue
                values = np.unwrap(theta[run])
                steps = np.diff(values)
                turns = np.flatnonzero(np.sign(steps[1:]) != np.sign(steps[:-1])) + 1
                extremes.extend(values[turns])
        expected = lo.fourbar_dead_points(bar)
        found = np.sort([lo._wrap(float(x)) for x in extremes])
        assert len(found) == len(expected), (bar, found, expected)
        wrapped = np.abs([lo._wrap(x) for x in found - expected])
        assert wrapped.max() < 1e-7, (bar, found, expected)
        for theta_dead in expected:
            assert (
                min(
                    abs(lo.fourbar_transmission(bar, theta_dead)),
                    abs(math.pi - lo.fourbar_transmission(bar, theta_dead)),
                )
                < 1e-6
            )


def output_speed(bar: lo.FourBar, theta: float) -> float:
    """|dψ/dθ| by central differences, step 1e-8."""
    step = 1e-8
    return abs(lo.fourbar_output(bar, theta + step) - lo.fourbar_output(bar, theta - step)) / (
        2 * step
    )


def test_output_speed_blows_up_at_a_dead_point() -> None:
    rng = np.random.default_rng(9)
    for _ in range(6):
        bar = random_fourbar(rng)
        theta_dead = float(lo.fourbar_dead_points(bar)[0])
        closes = []
        for side in (1, -1):
            try:
                lo.fourbar_output(bar, theta_dead + side * 1e-3)
                closes.append(side)
            except ValueError:
                pass
        assert len(closes) == 1  # the closure stops existing past the dead point
        side = closes[0]

        # |dψ/dθ| ∝ 1/√ε: a factor 10 between ε = 1e-4 and 1e-6.
        assert output_speed(bar, theta_dead + side * 1e-6) / output_speed(
            bar, theta_dead + side * 1e-4
        ) == pytest.approx(10.0, rel=0.05)


def test_fivebar_with_a_locked_motor_is_a_fourbar(bars: list[lo.FiveBar]) -> None:
    rng = np.random.default_rng(10)
    for bar in bars:
        sign = bar.legs[1].signs[0]
        for mot1, mot2 in assembled(bar, rng, 3):
            four, offset = lo.fourbar_from_fivebar(bar, mot1)
            theta = sign * mot2 + offset
            conditions = lo.fivebar_conditions(
                bar, lo.fivebar_closed_configuration(bar, mot1, mot2)
            )
            assert math.sin(lo.fourbar_transmission(four, theta)) == pytest.approx(
                abs(conditions[0]), abs=1e-12
            )
            for theta_dead in lo.fourbar_dead_points(four):
                q = lo.fivebar_closed_configuration(bar, mot1, sign * (theta_dead - offset))
                assert abs(lo.fivebar_conditions(bar, q)[0]) < 1e-6
