"""Closed-form planar and spherical legs (gcasing/kinematics/legs_planar.py) against the numeric
closure solve, their working modes against the geometric sign that names them, and the
declared motions ``planar`` and ``spherical`` (gcasing/verdict/motion.py ``check_motion``).

The robots are tests/data/legs_planar/ (a planar 3-RPR, a planar 3-RRR, a five-bar and a
spherical 3-RRR), loaded with random dimensions (every parameter moved). At random poses,
every working mode of every leg (the others in their reference mode), asked for by its
index, is what the numeric solve (``Kinematics(robot, closed_form=False)``) started near
it converges to; the mode's name is the sign of its geometric formula evaluated on the
numeric assembly's joint screws (the axis lines at the pose), not on the closed form's
internals.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from gcasing.errors import DescriptionError
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.legs import ClosedForm, closed_form
from gcasing.kinematics.legs_base import _Platform
from gcasing.kinematics.legs_planar import ELBOW_MODES, LENGTH_MODES, RECOGNISERS
from gcasing.model.loader import expand, load
from gcasing.model.robot import JointType, Robot, rotations_about
from gcasing.verdict.analysis import Analyzer
from gcasing.verdict.motion import feasible_twists, motion_twists
from gcasing.wrenches import evaluate
from tests.robotfiles import load_description
from tests.test_legs import assert_batched_is_per_pose, assert_same_assembly, assert_same_verdict

DATA = Path(__file__).parent / "data" / "legs_planar"
SMG = Path(__file__).parent / "data" / "mcgill-smg-parametric.yaml"
NAMES = ["3-rpr", "3-rrr", "five-bar", "spherical-3rrr", "mcgill-smg"]


def _parameters(name: str) -> dict[str, float]:
    data = yaml.safe_load((DATA / f"{name}.yaml").read_text(encoding="utf-8"))
    return {
        k: float(v["value"] if isinstance(v, dict) else v) for k, v in data["parameters"].items()
    }


def random_robot(name: str, rng: np.random.Generator) -> Robot:
    """The robot with every parameter moved at random (lengths by up to 0.02 m, the
    spherical robot's axis angles by up to 0.1 rad): generic dimensions. The McGill SMG
    from tests/data/mcgill-smg-parametric.yaml (robots/mcgill-smg.yaml's design), its
    link lengths unequal."""
    if name == "mcgill-smg":
        design = {"b": 0.2, "h0": 0.15, "L1": 0.3, "L2": 0.3, "c": 0.05}
        moved = {k: v + float(rng.uniform(-0.02, 0.02)) for k, v in design.items()}
        return load(SMG, overrides=moved)
    overrides = {}
    for key, value in _parameters(name).items():
        size = 0.1 if name == "spherical-3rrr" and not key.startswith("o") else 0.02
        overrides[key] = value + float(rng.uniform(-size, size))
    return load(DATA / f"{name}.yaml", overrides=overrides)


def random_task(robot: Robot, rng: np.random.Generator) -> dict[str, float]:
    home = robot.home_task()
    return {
        k: v + float(rng.uniform(-1, 1)) * (0.03 if k in "xyz" else 0.12) for k, v in home.items()
    }


def _point(screw: np.ndarray) -> np.ndarray:
    """The point of a unit revolute screw's axis nearest the origin: ω × (r × ω)."""
    return np.cross(screw[:3], screw[3:])


def geometric_modes(robot: Robot, assembly: Assembly) -> list[str]:
    """Each leg's working mode named from the sign of its formula (module docstring of
    gcasing/kinematics/legs_planar.py), evaluated on the assembly's joint screws at the pose."""
    names = []
    for leg, chain in zip(robot.legs, assembly.chains, strict=True):
        types = [j.type for j in leg.joints]
        screws = [j.screws[0] for j in chain.joints]
        if types == [JointType.R, JointType.P, JointType.R]:
            # The leg length: along the slider's current direction, base axis to top axis.
            length = (_point(screws[2]) - _point(screws[0])) @ screws[1][3:]
            names.append(LENGTH_MODES[0 if length > 0 else 1])
            continue
        if types == [JointType.R, JointType.PA, JointType.PA, JointType.R]:
            # A parallelogram's screw is (0; u × t): (u × t1) × (u × t2) = u · (t1 × t2) u,
            # u the parallelograms' axis as the column turned it.
            column, arm = leg.joints[0], leg.joints[1]
            turn = assembly.joint_values[column.name][0]
            u = rotations_about(column.axes[0], np.array(turn)) @ arm.axes[0]
            sign = u @ np.cross(screws[1][3:], screws[2][3:])
            names.append(ELBOW_MODES[0 if sign > 0 else 1])
            continue
        axes = [s[:3] for s in screws]
        if len(types) == 3 and abs(axes[0] @ axes[1]) < 1 - 1e-9:  # spherical
            sign = np.linalg.det(np.array(axes))
        else:
            a, b = _point(screws[0]), _point(screws[1])
            c = _point(screws[2]) if len(screws) == 3 else assembly.pose[:3]
            sign = axes[0] @ np.cross(b - a, c - b)
        names.append(ELBOW_MODES[0 if sign > 0 else 1])
    return names


def _kick(kin: Kinematics, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``q`` moved by up to 0.02 in every joint coordinate (rad, or over the length scale)."""
    kick = rng.uniform(-0.02, 0.02, kin.n_coordinates)
    sliders = [c for pj in kin.joints if pj.joint.type is JointType.P for c in pj.columns]
    kick[sliders] *= kin.robot.length_scale
    return kin._integrate(q, kick)


@pytest.mark.parametrize("name", NAMES)
def test_every_working_mode_is_the_numeric_solve_from_a_start_in_it(name: str) -> None:
    """Each of the two solutions of each leg, asked for by its mode index, equals the
    numeric solve (with the free coordinates as unknowns: the five-bar's rz) from a start
    near it, and is named by the sign of its geometric formula at that assembly."""
    rng = np.random.default_rng(11 + sum(map(ord, name)))
    tried = 0
    for _ in range(2):
        robot = random_robot(name, rng)
        closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
        legs = closed.legs
        assert legs is not None and numeric.legs is None
        assert [len(s.modes) for s in legs.solvers] == [2] * len(robot.legs)
        home = closed.assemble(robot.home_task())
        assert home.ok and home.iterations == 0
        assert geometric_modes(robot, home) == list(legs.mode_names(legs.reference_modes))
        for _ in range(2):
            pose = legs.task_pose(home.pose[None])[0]
            for k, value in random_task(robot, rng).items():
                pose[["x", "y", "z", "rx", "ry", "rz"].index(k)] = value
            for i in range(len(robot.legs)):
                for k in (0, 1):
                    asked = legs.mode.copy()
                    asked[i] = k
                    q, solved, ok, settled = legs.solve(
                        pose[None], home.q[None], modes=asked[None]
                    )
                    assert np.all(ok) and np.all(settled)
                    got = closed.solve(q[0], solved[0], free_pose=[], fixed_columns=[])
                    assert got.ok and got.iterations == 0
                    assert got.residual <= 1e-13 * robot.length_scale
                    start_pose = solved[0].copy()
                    start_pose[robot.free_pose()] += 0.01  # the five-bar's rz: solved
                    want = numeric.solve(
                        _kick(closed, q[0], rng),
                        start_pose,
                        free_pose=robot.free_pose(),
                        fixed_columns=[],
                    )
                    assert want.iterations > 0
                    assert_same_assembly(got, want, robot)
                    assert_same_verdict(robot, got, want)
                    # The mode asked for, by its geometric sign on the numeric assembly,
                    # and as the closed forms tell it.
                    assert geometric_modes(robot, want) == list(legs.mode_names(asked))
                    index, gap = legs.identify(want.pose[None], want.q[None])
                    assert np.array_equal(index[0], asked) and np.max(gap) <= 1e-9
                    tried += 1
    assert tried == 2 * 2 * 2 * len(robot.legs)


@pytest.mark.parametrize("name", NAMES)
def test_closed_form_assembles_as_the_numeric_solve_at_random_poses(name: str) -> None:
    """``assemble`` at random tasks (the reference working modes): no closure iteration,
    the numeric solve's assembly and verdict."""
    rng = np.random.default_rng(3 + sum(map(ord, name)))
    robot = random_robot(name, rng)
    closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
    for _ in range(4):
        task = random_task(robot, rng)
        got, want = closed.assemble(task), numeric.assemble(task)
        assert got.iterations == 0 and want.iterations > 0
        assert got.residual <= 1e-13 * robot.length_scale
        assert_same_assembly(got, want, robot)
        assert_same_verdict(robot, got, want)


def test_the_spherical_modes_are_the_sign_of_the_subproblem_2_intermediate() -> None:
    """det[u, v, w] = γ |u × v0|² (legs_planar: v = Rot(u, θ1) v0, w = Rot(u, θ1) z, z the
    subproblem's intermediate point): checked on the closed form's own solutions at random
    orientations, the first solution's determinant positive, the second's negative."""
    rng = np.random.default_rng(5)
    robot = random_robot("spherical-3rrr", rng)
    legs = Kinematics(robot).legs
    assert legs is not None
    poses = np.repeat(robot.reference[None], 20, axis=0)
    poses[:, 3:] += rng.uniform(-0.4, 0.4, (20, 3))
    platform = _Platform.of(poses, robot.reference)
    for solver, leg in zip(legs.solvers, robot.legs, strict=True):
        values, ok = solver.candidates(platform)
        assert np.all(ok)
        a1, a2, a3 = (j.axes[0] for j in leg.joints)
        t1 = values[leg.joints[0].name][..., 0]
        R1 = rotations_about(a1, t1)
        v = np.einsum("knij,j->kni", R1, a2)
        w = np.einsum("nij,j->ni", platform.relative, a3)
        det = np.einsum("i,kni->kn", a1, np.cross(v, w[None]))
        assert np.all(det[0] > 0) and np.all(det[1] < 0)


def test_the_five_bar_condition_jacobian_is_its_central_difference() -> None:
    """Leg 1's condition (the platform's turn minus its distal link's) has the analytic
    derivative in the six pose coordinates: central differences, in both solutions; leg 2
    has no condition (m = 0 blocks), and the conditions' Jacobian in rz is 1 × 1."""
    rng = np.random.default_rng(9)
    robot = random_robot("five-bar", rng)
    legs = Kinematics(robot).legs
    assert legs is not None and legs.free == [5]
    assert [s.n_conditions for s in legs.solvers] == [1, 0]
    h = 1e-6
    for _ in range(3):
        pose = robot.reference.copy()
        pose[[0, 1]] += rng.uniform(-0.03, 0.03, 2)
        pose[5] += rng.uniform(-0.3, 0.3)
        for k in (0, 1):
            chosen = [np.array([k]), np.array([0])]
            c, J = legs.conditions(_Platform.of(pose[None], robot.reference), chosen)
            assert c.shape == (1, 1) and J.shape == (1, 1, 1)
            solver = legs.solvers[0]
            assert solver.conditions is not None
            _, full = solver.conditions(_Platform.of(pose[None], robot.reference))
            for j in range(6):
                ahead, behind = pose.copy(), pose.copy()
                unit = robot.length_scale if j < 3 else 1.0
                ahead[j] += h * unit
                behind[j] -= h * unit
                diff = (
                    solver.conditions(_Platform.of(ahead[None], robot.reference))[0]
                    - solver.conditions(_Platform.of(behind[None], robot.reference))[0]
                )[k, 0, 0] / (2 * h * unit)
                assert full[k, 0, 0, j] == pytest.approx(diff, abs=1e-6 / unit)
            empty_c, empty_J = legs.solvers[1].conditions(  # type: ignore[misc]
                _Platform.of(pose[None], robot.reference)
            )
            assert empty_c.shape == (1, 1, 0) and empty_J.shape == (1, 1, 0, 6)


def test_the_five_bar_small_solve_turns_the_platform_with_its_distal_link() -> None:
    """The five-bar's rz is leg 1's distal link angle: solved from any start rz, it is the
    angle of P − B1 (the elbow from the numeric assembly's screw) plus the reference's
    offset, in both modes of leg 1."""
    robot = load(DATA / "five-bar.yaml")
    kin = Kinematics(robot)
    legs = kin.legs
    assert legs is not None
    offset = robot.reference[5] - np.arctan2(
        *(robot.reference[:2] - robot.legs[0].joints[1].point[:2])[::-1]
    )
    for k in (0, 1):
        asked = legs.mode.copy()
        asked[0] = k
        pose = robot.reference.copy()
        pose[[0, 1, 5]] += [0.02, -0.01, 0.7]  # rz far from the answer: the start only
        q, solved, ok, settled = legs.solve(pose[None], kin.reference_q()[None], modes=asked[None])
        assert ok.all() and settled.all()
        got = kin.solve(q[0], solved[0], free_pose=[], fixed_columns=[])
        elbow = _point(got.chains[0].joints[1].screws[0])
        link = np.arctan2(*(solved[0, :2] - elbow[:2])[::-1])
        gap = (solved[0, 5] - link - offset + np.pi) % (2 * np.pi) - np.pi
        assert abs(gap) <= 1e-12


@pytest.mark.parametrize("name", NAMES[:4])
def test_declared_motions_are_accepted_and_the_five_bar_is_inside_planar(name: str) -> None:
    """The four robots' declared motions hold: their feasible twists lie in the motion's
    space, the whole of it but for the five-bar, whose platform has two (x, y with its
    turn tied to them) of the three planar twists."""
    robot = load(DATA / f"{name}.yaml")
    analyzer = Analyzer(robot)  # accepted
    verdict = evaluate(robot, analyzer.kinematics.assemble(robot.home_task()))
    allowed, feasible = motion_twists(robot), feasible_twists(verdict, robot.length_scale)
    assert len(allowed) == 3 and len(feasible) == (2 if name == "five-bar" else 3)
    outside = feasible - feasible @ allowed.T @ allowed
    assert np.max(np.abs(outside)) <= 1e-9


@pytest.mark.parametrize(
    ("name", "motion", "task", "needs"),
    [
        # A 3-RPR's platform moves in its plane, not about a point.
        ("3-rpr", "spherical", "[rz]", "a rotation about the platform's reference point"),
        # A spherical 3-RRR turns about tilted axes and moves its off-centre points.
        ("spherical-3rrr", "planar", "[rz]", "with ωx = ωy = vz = 0"),
    ],
)
def test_a_false_planar_or_spherical_declaration_is_refused(
    name: str, motion: str, task: str, needs: str
) -> None:
    """One line naming the file, the ``motion`` key's line, what the wrenches are and a
    feasible twist outside the declared motion."""
    data = expand(DATA / f"{name}.yaml")
    data["motion"] = motion
    data["task"] = yaml.safe_load(task)  # home is the reference: it keeps what is fixed
    path = DATA / f"{name}-as-{motion}.yaml"
    robot = load_description(data, path)
    with pytest.raises(DescriptionError) as info:
        Analyzer(robot)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{robot.motion_line}: motion: '{motion}', but "), message
    assert "they let the platform move by ω = (" in message and needs in message, message


def test_the_recognisers_refuse_what_they_do_not_cover() -> None:
    """A slider out of the plane, a spherical leg whose last axis misses the centre, a 2R
    arm whose end point is on its elbow axis: the recognisers return None. Planar legs
    without ``motion: planar`` (the 3-RRR with its motion taken away, rz, rx, ry then
    free) are recognised without written conditions: no closed form of the robot, the
    numeric solve's assemblies, whose working modes the legs' closed forms still name."""
    data = expand(DATA / "3-rrr.yaml")
    del data["motion"]
    general = load_description(data, DATA / "3-rrr-general.yaml")
    assert general.free_pose() == [2, 3, 4]
    assert all(
        r(leg, general) is None or r(leg, general).conditions is None  # type: ignore[union-attr]
        for leg in general.legs
        for r in RECOGNISERS
    )
    kin = Kinematics(general)
    assert kin.legs is None and kin.leg_modes is not None
    declared = Kinematics(load(DATA / "3-rrr.yaml"))
    task = general.home_task() | {"x": general.home[0] + 0.02, "rz": general.home[5] - 0.05}
    got, want = kin.assemble(task), declared.assemble(task)
    assert got.iterations > 0 and want.iterations == 0
    assert_same_assembly(got, want, general)
    assert kin.modes_of(got.pose, got.q) == declared.modes_of(want.pose, want.q)
    assert geometric_modes(general, got) == list(kin.modes_of(got.pose, got.q))

    data = expand(DATA / "3-rpr.yaml")
    data["legs"][0]["joints"][1]["axis"] = [0.6, 0.0, 0.8]  # the slider tilted out of z = 0
    tilted = load_description(data, DATA / "3-rpr-tilted.yaml")
    assert all(r(tilted.legs[0], tilted) is None for r in RECOGNISERS)
    assert all(r(leg, tilted) is not None for leg in tilted.legs[1:] for r in RECOGNISERS[:1])

    data = expand(DATA / "spherical-3rrr.yaml")
    x, y, z = (float(c) for c in data["legs"][0]["joints"][2]["point"])
    data["legs"][0]["joints"][2]["point"] = [x + 0.01, y, z]
    data["legs"][0]["joints"][2]["axis"] = [0.0, 0.0, 1.0]  # the off-centre line misses O
    missed = load_description(data, DATA / "spherical-missed.yaml")
    assert all(r(missed.legs[0], missed) is None for r in RECOGNISERS)

    data = expand(DATA / "five-bar.yaml")
    data["legs"][0]["joints"][1]["point"] = [data["home"]["x"], data["home"]["y"], 0.0]
    on_axis = load_description(data, DATA / "five-bar-on-axis.yaml")
    assert all(r(on_axis.legs[0], on_axis) is None for r in RECOGNISERS)


def test_zero_condition_legs_count_with_the_conditioned_ones() -> None:
    """``closed_form``: the five-bar's legs give 1 + 0 conditions for its one free
    coordinate; the 3-RRR's declared mode of a leg is solved in that mode."""
    robot = load(DATA / "five-bar.yaml")
    kin = Kinematics(robot, closed_form=False)
    legs = closed_form(kin)
    assert isinstance(legs, ClosedForm) and legs.free == [5]
    three = load(DATA / "3-rrr.yaml")
    reference = Kinematics(three).legs
    assert reference is not None
    flipped = dataclasses.replace(
        three,
        legs=(
            dataclasses.replace(three.legs[0], mode=ELBOW_MODES[1 - reference.mode[0]]),
            *three.legs[1:],
        ),
    )
    kin3 = Kinematics(flipped)
    assert kin3.legs is not None and kin3.legs.mode[0] == 1 - reference.mode[0]
    got = kin3.assemble(three.home_task())
    assert got.ok and geometric_modes(three, got)[0] == ELBOW_MODES[1 - reference.mode[0]]


def test_a_spherical_leg_off_its_motion_has_the_centre_conditions() -> None:
    """Without ``motion: spherical`` a spherical leg's conditions are that its centre
    stays, (B − O)/L = 0, with the derivative ∂B/∂pose / L: zero at the robot's poses
    (O is the platform's reference point, which the legs hold), and the central
    difference of the values at a moved pose."""
    data = expand(DATA / "spherical-3rrr.yaml")
    del data["motion"]
    robot = load_description(data, DATA / "spherical-general.yaml")
    solvers = [r(leg, robot) for leg in robot.legs for r in RECOGNISERS[1:2]]
    assert all(s is not None and s.n_conditions == 3 for s in solvers)
    assert Kinematics(robot).legs is None  # nine conditions for three free coordinates
    solver = solvers[0]
    assert solver is not None and solver.conditions is not None
    pose = robot.reference + np.array([0.0, 0.0, 0.0, 0.2, -0.1, 0.3])
    c, _ = solver.conditions(_Platform.of(pose[None], robot.reference))
    assert np.max(np.abs(c)) <= 1e-15
    moved = pose + np.array([0.01, -0.02, 0.005, 0.1, 0.05, -0.2])
    _, J = solver.conditions(_Platform.of(moved[None], robot.reference))
    h = 1e-6
    for j in range(6):
        ahead, behind = moved.copy(), moved.copy()
        ahead[j] += h
        behind[j] -= h
        diff = (
            solver.conditions(_Platform.of(ahead[None], robot.reference))[0]
            - solver.conditions(_Platform.of(behind[None], robot.reference))[0]
        ) / (2 * h)
        assert np.max(np.abs(J[0, 0, :, j] - diff[0, 0])) <= 1e-8


def test_a_spherical_robot_whose_reference_point_is_off_its_centre_is_refused() -> None:
    """The spherical 3-RRR with its platform's reference point 0.05 m beside the axes'
    common point O: the platform turns about O, so its reference point moves (v = ω × (p −
    O) ≠ 0), and ``motion: spherical`` (which keeps x, y, z) is refused in one line; the
    legs' closed forms then keep the centre conditions (none is dropped for the motion)."""
    data = expand(DATA / "spherical-3rrr.yaml")
    data["home"]["x"] = float(data["home"]["x"]) + 0.05
    path = DATA / "spherical-off-centre.yaml"
    robot = load_description(data, path)
    assert all(s.n_conditions == 3 for s in (_spherical(leg, robot) for leg in robot.legs))
    with pytest.raises(DescriptionError) as info:
        Analyzer(robot)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}:{robot.motion_line}: motion: ")
    assert "a rotation about the platform's reference point" in message, message


def _spherical(leg, robot):  # type: ignore[no-untyped-def]
    solver = RECOGNISERS[1](leg, robot)
    assert solver is not None
    return solver


def test_check_names_the_modes_and_refuses_a_false_motion_in_one_line(tmp_path: Path) -> None:
    """``check --all-modes`` on the 3-RPR: eight results, every combination of the legs'
    ``length±`` named in JSON; the file declaring ``motion: spherical`` (task [rz]) exits 2
    with one ``gcasing:`` line naming the file, the line of ``motion`` and the witness."""
    import json

    from typer.testing import CliRunner

    from gcasing.cli import app

    runner = CliRunner()
    done = runner.invoke(
        app, ["check", str(DATA / "3-rpr.yaml"), "--all-modes", "--format", "json"]
    )
    assert done.exit_code == 0, done.stderr
    data = json.loads(done.stdout)
    results = data["results"] if isinstance(data, dict) else data
    combos = {tuple(r["modes"][leg] for leg in ("leg1", "leg2", "leg3")) for r in results}
    assert combos == {(a, b, c) for a in LENGTH_MODES for b in LENGTH_MODES for c in LENGTH_MODES}
    text = (DATA / "3-rpr.yaml").read_text(encoding="utf-8")
    false = tmp_path / "3-rpr-spherical.yaml"
    false.write_text(
        text.replace("task: [x, y, rz]", "task: [rz]").replace(
            "motion: planar", "motion: spherical"
        ),
        encoding="utf-8",
    )
    line = next(i for i, x in enumerate(text.splitlines(), 1) if x.startswith("motion:"))
    bad = runner.invoke(app, ["check", str(false)])
    assert bad.exit_code == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1
    assert bad.stderr.startswith(f"gcasing: {false}:{line}: motion: 'spherical', but "), bad.stderr
    assert "they let the platform move by ω = (" in bad.stderr
    assert "spherical needs every feasible twist a rotation about" in bad.stderr


@pytest.mark.parametrize("name", NAMES)
def test_batched_closed_forms_are_the_per_pose_ones(name: str) -> None:
    """On a stack of poses (``BatchKinematics``, the scans' path) the closed forms give
    each pose's per-pose assembly, with no Newton iteration (the five-bar's rz by the
    batched small solve)."""
    rng = np.random.default_rng(13 + sum(map(ord, name)))
    robot = random_robot(name, rng)
    kin = Kinematics(robot)
    assert_batched_is_per_pose(kin, [random_task(robot, rng) for _ in range(7)], 1e-12)
