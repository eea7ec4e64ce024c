"""Closed-form legs (gcasing/kinematics/legs.py) against the numeric closure solve.

Every bundled robot whose legs have closed forms and whose pose the task fixes — the
3-UPU, Delta-linear and Orthoglide (declared ``motion: translational``), the
Gough–Stewart platform and the Solo-12 standing on its feet (tasks of all six
coordinates) — is loaded with random dimensions (parameter overrides; the Solo-12's
URDF legs have none) and assembled at random reachable poses twice: by
the closed forms and by the numeric solve (``Kinematics(robot, closed_form=False)``,
Levenberg–Marquardt with refinement). Joint values (mod 2π; an SS rod's spin aside:
its screws are compared as a span), the joint screws and the verdicts must agree;
every working mode of every leg is reached by the closed form from a start in that
mode and equals the numeric solve from the same start. Poses beyond reach, by a bound
derived here from the geometry (not by the closed form), fail in both.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gcasing.engine.scan import BatchEvaluator
from gcasing.errors import DescriptionError
from gcasing.io.poses import grid_from_ranges
from gcasing.kinematics.assembled import Assembly
from gcasing.kinematics.assembly import Kinematics
from gcasing.kinematics.batch import BatchKinematics
from gcasing.kinematics.legs import ClosedForm
from gcasing.model.loader import expand, load, load_text
from gcasing.model.robot import POSE_COORDINATES, JointType, Robot
from gcasing.verdict.analysis import Analyzer
from tests.robotfiles import ROBOTS_DIR, load_description, load_undeclared, moved_description
from tests.test_scan import assert_same_row

TOL = 1e-9


def random_dimensions(name: str, rng: np.random.Generator) -> dict[str, float]:
    """Random parameter overrides of a robot file, well inside its valid designs."""
    u = rng.uniform
    if name == "3-upu":
        return {"a": u(0.25, 0.4), "b": u(0.08, 0.18), "h": u(0.25, 0.45)}
    if name == "delta-linear":
        return {"R": u(0.22, 0.3), "r": u(0.03, 0.08), "L": u(0.28, 0.36), "d": u(0.04, 0.08)}
    if name == "orthoglide":
        return {"L": u(0.25, 0.4), "e": u(0.03, 0.08)}
    if name == "solo12-stance":
        return {}  # URDF legs, no parameters: the poses alone are random
    assert name == "gough-stewart"
    return {
        "rb": u(0.4, 0.6),
        "ab": u(10, 20),
        "rp": u(0.25, 0.35),
        "ap": u(8, 14),
        "z0": u(0.4, 0.6),
    }


def random_task(robot: Robot, rng: np.random.Generator) -> dict[str, float]:
    """A random pose near home (well inside the workspace, away from singular sets)."""
    step = {"3-UPU": 0.15, "Delta-linear": 0.12, "Orthoglide": 0.25, "Gough-Stewart": 0.06}
    step["Solo-12"] = 0.1
    size = next(v for k, v in step.items() if robot.name.startswith(k)) * robot.length_scale
    home = robot.home_task()
    return {
        k: home[k] + rng.uniform(-1, 1) * (size if k in ("x", "y", "z") else 0.12)
        for k in robot.task
    }


NAMES = ["3-upu", "delta-linear", "orthoglide", "gough-stewart", "solo12-stance"]


def _non_spheres(assembly: Assembly, robot: Robot) -> dict[str, tuple[float, ...]]:
    spheres = {j.name for j in robot.joints() if j.type in (JointType.S, JointType.SS)}
    return {k: v for k, v in assembly.joint_values.items() if k not in spheres}


def assert_same_assembly(got: Assembly, want: Assembly, robot: Robot) -> None:
    """Same pose, joint values (angles mod 2π), and every joint's screws as a span."""
    assert got.ok and want.ok, (got.message, want.message)
    assert np.allclose(got.pose, want.pose, atol=TOL * robot.length_scale)
    got_values, want_values = _non_spheres(got, robot), _non_spheres(want, robot)
    for name, values in want_values.items():
        gap = np.array(got_values[name]) - np.array(values)
        gap = (gap + np.pi) % (2 * np.pi) - np.pi  # lengths are far below π here
        assert np.max(np.abs(gap)) <= TOL, (name, got_values[name], values)
    for chain_got, chain_want in zip(got.chains, want.chains, strict=True):
        for a, b in zip(chain_got.joints, chain_want.joints, strict=True):
            # Projectors onto the span of the joint's screws (an SS sphere's basis turns
            # with its idle spin; its span does not).
            pa = np.linalg.pinv(a.screws) @ a.screws
            pb = np.linalg.pinv(b.screws) @ b.screws
            assert np.max(np.abs(pa - pb)) <= TOL, (chain_got.branch, a.joint)


def assert_same_verdict(robot: Robot, got: Assembly, want: Assembly) -> None:
    one, other = Analyzer(robot), Analyzer(robot)
    v1, v2 = one.evaluate(got), other.evaluate(want)
    assert v1.kind == v2.kind
    assert v1.sigma_ratio == pytest.approx(v2.sigma_ratio, rel=TOL, abs=1e-13)
    if v2.det is None:  # more than six governing lines (the Solo-12's twelve): no det
        assert v1.det is None and v1.rank == v2.rank
    else:
        assert v1.det == pytest.approx(v2.det, rel=TOL, abs=1e-13)


@pytest.mark.parametrize("name", NAMES)
def test_closed_form_equals_the_numeric_solve_at_random_poses(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(3):
        robot = load(ROBOTS_DIR / f"{name}.yaml", overrides=random_dimensions(name, rng))
        closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
        assert closed.legs is not None and numeric.legs is None
        for _ in range(4):
            task = random_task(robot, rng)
            got, want = closed.assemble(task), numeric.assemble(task)
            assert got.iterations == 0 and want.iterations > 0
            # Closed at rounding, by the tree's own residual; the accuracy as a solve's.
            assert got.residual <= 1e-13 * robot.length_scale
            assert got.accuracy <= 1e-12
            assert_same_assembly(got, want, robot)
            assert_same_verdict(robot, got, want)


def _modes(legs: ClosedForm, pose: np.ndarray, start: np.ndarray) -> list[list[np.ndarray]]:
    """Per leg, the configuration of each of its closed-form solutions at ``pose`` (the
    other legs as ``start``'s)."""
    from gcasing.kinematics.legs_base import _Platform

    robot = legs.robot
    platform = _Platform.of(pose[None], robot.reference)
    out = []
    for solver in legs.solvers:
        columns, block, cost = legs.ranked(solver, platform, start[None])
        assert np.all(np.isfinite(cost))
        configurations = []
        for k in range(block.shape[0]):
            q = start.copy()
            q[columns] = block[k, 0]
            configurations.append(q)
        out.append(configurations)
    return out


@pytest.mark.parametrize("name", NAMES)
def test_every_working_mode_is_the_numeric_solve_from_a_start_in_it(name: str) -> None:
    """Each solution of each leg (the others in their reference mode), asked for by its
    working mode, is what the numeric solve from a start near it converges to."""
    rng = np.random.default_rng(7 + sum(map(ord, name)))
    robot = load(ROBOTS_DIR / f"{name}.yaml", overrides=random_dimensions(name, rng))
    closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
    assert closed.legs is not None
    task = random_task(robot, rng)
    base = closed.assemble(task)
    pose = base.pose
    modes = _modes(closed.legs, pose, base.q)
    four = ([JointType.P, JointType.R, JointType.PA, JointType.R], [JointType.R] * 3)
    assert [len(m) for m in modes] == [
        4 if [j.type for j in leg.all_joints()] in four else 2 for leg in robot.legs
    ]
    tried = 0
    for i, leg_modes in enumerate(modes):
        for k, q_mode in enumerate(leg_modes):
            # A start near the mode: its joint coordinates moved by up to 0.02 (rad or
            # length over the length scale).
            kick = rng.uniform(-0.02, 0.02, closed.n_coordinates)
            kick[
                [c for pj in closed.joints if pj.joint.type is JointType.P for c in pj.columns]
            ] *= robot.length_scale
            start = closed._integrate(q_mode, kick)
            asked = closed.legs.mode.copy()
            asked[i] = k
            q, _, ok, settled = closed.legs.solve(pose[None], start[None], modes=asked[None])
            assert np.all(ok) and np.all(settled)
            got = closed.solve(q[0], pose, free_pose=[], fixed_columns=[])
            want = numeric.solve(start, pose, free_pose=[], fixed_columns=[])
            assert got.iterations == 0
            assert_same_assembly(got, want, robot)
            # ... and that is the mode started near (not another one).
            got_mode = Assembly(
                "assembled", pose, q_mode, 0.0, 0.0, 0, closed.joint_values(q_mode)
            )
            assert (
                max(
                    abs(((a - b) + np.pi) % (2 * np.pi) - np.pi)
                    for k, v in _non_spheres(got_mode, robot).items()
                    for a, b in zip(v, got.joint_values[k], strict=True)
                )
                <= 1e-12
            )
            tried += 1
    assert tried == sum(len(m) for m in modes)


def test_delta_linear_is_unreachable_exactly_beyond_its_rods() -> None:
    """Leg 1's rail is vertical at (R, 0): its rods reach the platform joints iff their
    horizontal distance to the rail's line, sqrt((R − r − x)² + y²) at y = 0, is at most
    L, i.e. x ≥ R − r − L. Just inside both solves assemble; just outside both fail."""
    rng = np.random.default_rng(3)
    for _ in range(3):
        dims = random_dimensions("delta-linear", rng)
        robot = load(ROBOTS_DIR / "delta-linear.yaml", overrides=dims)
        closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
        bound = dims["R"] - dims["r"] - dims["L"]
        for factor, reachable in ((0.97, True), (1.03, False)):
            task = {"x": bound * factor, "y": 0.0, "z": 0.0}
            got, want = closed.assemble(task), numeric.assemble(task)
            assert got.ok is want.ok is reachable, (task, got.message, want.message)
            if reachable:
                assert_same_assembly(got, want, robot)
            else:
                assert "leg 'leg1'" in got.message


def test_orthoglide_is_unreachable_exactly_beyond_its_links() -> None:
    """Leg x slides along x: its parallelogram (links of length L from the carriage to
    the platform's R axis, which moves with p) reaches iff y² + z² ≤ L²."""
    rng = np.random.default_rng(4)
    for _ in range(3):
        dims = random_dimensions("orthoglide", rng)
        robot = load(ROBOTS_DIR / "orthoglide.yaml", overrides=dims)
        closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
        angle = rng.uniform(0.2, 0.6)  # in the y-z plane, away from the axes
        for factor, reachable in ((0.97, True), (1.03, False)):
            radius = dims["L"] * factor
            task = {"x": 0.0, "y": radius * np.cos(angle), "z": radius * np.sin(angle)}
            got, want = closed.assemble(task), numeric.assemble(task)
            assert got.ok is want.ok is reachable, (task, got.message, want.message)
            if reachable:
                assert_same_assembly(got, want, robot)


def assert_batched_is_per_pose(
    kin: Kinematics, tasks: list[dict[str, float]], atol: float
) -> None:
    """The batched closed forms from the reference give each task's per-pose assembly
    (pose to ``atol``, joint values to 1e-12), with no Newton iteration."""
    robot = kin.robot
    columns = {k: np.array([t[k] for t in tasks]) for k in robot.task}
    q0 = np.repeat(kin.reference_q()[None], len(tasks), axis=0)
    p0 = np.repeat(robot.reference[None], len(tasks), axis=0)
    solution = BatchKinematics(kin).solve(q0, p0, columns, tol=1e-9)
    assert solution.iterations == 0 and np.all(solution.ok)
    assert np.all(solution.residual <= 1e-13 * robot.length_scale)
    for k, task in enumerate(tasks):
        one = kin.assemble(task)
        assert np.allclose(solution.pose[k], one.pose, atol=atol)
        assert np.allclose(solution.q[k], one.q, atol=1e-12)


def test_batched_closed_form_is_the_per_pose_one_and_iterates_nothing() -> None:
    rng = np.random.default_rng(5)
    for name in NAMES:
        robot = load(ROBOTS_DIR / f"{name}.yaml", overrides=random_dimensions(name, rng))
        kin = Kinematics(robot)
        assert_batched_is_per_pose(kin, [random_task(robot, rng) for _ in range(6)], 1e-15)


@pytest.mark.parametrize(
    ("name", "motion", "found"),
    [
        # The Verne's legs: two couples and a force (its platform turns about one axis
        # coupled to its translation, and that force hinders a translation).
        ("verne", "translational", "2 couples, 1 force (couples of rank 2;"),
        ("verne", "schoenflies", "2 couples, 1 force (couples of rank 2, 2 not normal"),
        # Three couples leave no rotation at all; the Orthoglide's six span three.
        ("3-upu", "schoenflies", "3 couples (couples of rank 3,"),
        ("delta-linear", "schoenflies", "(couples of rank 3,"),
        ("orthoglide", "schoenflies", "6 couples (couples of rank 3,"),
    ],
)
def test_a_false_declaration_is_refused(name: str, motion: str, found: str) -> None:
    """A declared motion the legs' constraint wrenches do not give is refused when the
    analysis starts, in one line naming the file, the key and what the wrenches are."""
    data = expand(ROBOTS_DIR / f"{name}.yaml")
    data["motion"] = motion
    robot = load_description(data, ROBOTS_DIR / f"{name}-moved.yaml")
    assert robot.motion == motion
    with pytest.raises(DescriptionError) as info:
        Analyzer(robot)
    message = str(info.value)
    assert "\n" not in message
    path = ROBOTS_DIR / f"{name}-moved.yaml"
    assert message.startswith(f"{path}:{robot.motion_line}: motion: '{motion}', but "), message
    assert found in message, message


@pytest.mark.parametrize(
    ("name", "motion"), [("3-rps", "translational"), ("3-prs", "schoenflies")]
)
def test_a_declared_motion_refuses_a_task_listing_what_it_keeps(name: str, motion: str) -> None:
    """The 3-RPS and 3-PRS tasks list the tilts rx and ry, which either motion keeps at
    the reference's: the file contradicts itself, and is refused at load."""
    data = expand(ROBOTS_DIR / f"{name}.yaml")
    data["motion"] = motion
    with pytest.raises(DescriptionError, match=f"task: lists 'rx', which motion '{motion}'"):
        load_description(data, ROBOTS_DIR / f"{name}-moved.yaml")


def test_a_tilted_smg_is_refused_as_schoenflies_about_z() -> None:
    """The SMG tilted by 0.3 rad about x turns about its tilted axis: its four couples
    (rank 2) are normal to that axis, not to z, so Schönflies motion about the base z
    axis is refused; the untilted file is accepted (the next test)."""
    c, s = np.cos(0.3), np.sin(0.3)
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    data = moved_description(expand(ROBOTS_DIR / "mcgill-smg.yaml"), tilt, np.zeros(3))
    robot = load_description(data, ROBOTS_DIR / "mcgill-smg-tilted.yaml")
    with pytest.raises(
        DescriptionError, match=r"4 couples \(couples of rank 2, 4 not normal to z"
    ):
        Analyzer(robot)


def test_the_smg_declared_schoenflies_keeps_rx_and_ry_and_moves_no_row() -> None:
    """The McGill SMG's legs apply couples normal to z only (Sec. V.C): its declared
    Schönflies motion is accepted, rx and ry are no unknowns, and assemblies and verdicts
    at random poses are those of the numeric solve that has them as unknowns."""
    declared = load(ROBOTS_DIR / "mcgill-smg.yaml")
    undeclared = load_undeclared(ROBOTS_DIR / "mcgill-smg.yaml")
    assert declared.motion == "schoenflies"
    assert declared.free_pose() == [] and undeclared.free_pose() == [3, 4]
    Analyzer(declared)  # accepted
    rng = np.random.default_rng(17)
    home = declared.home_task()
    one, other = Kinematics(declared), Kinematics(undeclared)
    compared = 0
    for _ in range(8):
        task = {
            name: value + (0.05 if name != "rz" else 0.3) * float(rng.uniform(-1, 1))
            for name, value in home.items()
        }
        got, want = one.assemble(task), other.assemble(task)
        if not want.ok:
            continue
        assert np.all(got.pose[3:5] == declared.reference[3:5])  # kept, exactly
        assert np.max(np.abs(want.pose[3:5])) <= 1e-12  # solved: zero to rounding
        assert_same_assembly(got, want, declared)
        assert_same_verdict(declared, got, want)
        compared += 1
    assert compared >= 6


def test_a_true_declaration_is_accepted_and_fixes_the_orientation() -> None:
    """Without the declaration the 3-UPU's numeric solve finds the orientation (0, as
    Tsai's design keeps it); with it the orientation is not an unknown at all."""
    undeclared = load_undeclared(ROBOTS_DIR / "3-upu.yaml")
    declared = load(ROBOTS_DIR / "3-upu.yaml")
    assert declared.free_pose() == [] and undeclared.free_pose() == [3, 4, 5]
    Analyzer(declared)  # accepted
    task = {"x": 0.05, "y": -0.04, "z": 0.33}
    got = Kinematics(declared).assemble(task)
    want = Kinematics(undeclared).assemble(task)
    assert np.max(np.abs(want.pose[3:])) <= 1e-12
    assert_same_assembly(got, want, declared)


def test_scan_rows_across_the_3_upu_cylinder_equal_the_numeric_solve() -> None:
    """A grid crossing the constraint cylinder x² + y² = 0.3² (tests/test_scan_singular.py)
    gives the same rows by the closed form as by the numeric solve."""
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    grid = grid_from_ranges(["x=-0.4:0.4:9", "y=-0.4:0.4:9"], robot)  # step 0.1
    closed = BatchEvaluator(robot)
    numeric = BatchEvaluator(robot)
    numeric.kinematics.legs = None  # the numeric solve, batched and per pose
    assert closed.kinematics.legs is not None
    got, want = closed.evaluate_grid(grid), numeric.evaluate_grid(grid)
    singular = 0
    for a, b in zip(got, want, strict=True):
        assert_same_row(a, b)
        singular += b.kind == "constraint"
    assert singular >= 4  # (±0.3, 0) and (0, ±0.3) at least


def test_free_pose_coordinates_follow_task_and_motion() -> None:
    robot = load(ROBOTS_DIR / "3-rps.yaml")
    assert robot.motion == "general"
    assert robot.free_pose() == [POSE_COORDINATES.index(k) for k in ("x", "y", "rz")]
    legs = Kinematics(robot).legs  # the task does not fix the pose: the small solve
    assert legs is not None and legs.free == robot.free_pose()
    # The SMG's R Pa Pa R legs have a closed form where its declared Schönflies motion
    # fixes rx and ry (gcasing.kinematics.legs_planar), none without it (four conditions on the two
    # free tilts).
    smg = Kinematics(load(ROBOTS_DIR / "mcgill-smg.yaml")).legs
    assert smg is not None and smg.free == []
    assert Kinematics(load_undeclared(ROBOTS_DIR / "mcgill-smg.yaml")).legs is None


def test_on_the_3_upu_cylinder_the_closed_form_is_exact_and_singular() -> None:
    """On the constraint cylinder (x² + y² = a², here (0.18, 0.24)) the closed form
    gives the translational assembly with no iteration, accurate to rounding (no
    √ε drift along the platform's turning), and the verdict is the constraint
    singularity the numeric solve of the undeclared robot (rotations solved) finds."""
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    undeclared = load_undeclared(ROBOTS_DIR / "3-upu.yaml")
    task = {"x": 0.18, "y": 0.24, "z": 0.35}
    got = Analyzer(robot).at_task(task)
    want = Analyzer(undeclared).at_task(task)
    assert got.assembly is not None and want.assembly is not None
    assert got.assembly.iterations == 0 and want.assembly.iterations > 0
    assert np.all(got.assembly.pose[3:] == 0.0)
    assert got.assembly.accuracy <= 1e-13
    assert got.kind == want.kind == "constraint"
    assert got.verdict is not None and got.verdict.det is not None
    assert abs(got.verdict.det) <= 1e-12


def test_solo12_feet_beyond_the_legs_reach_are_unreachable() -> None:
    """A foot farther from its hip (where the abduction and flexion axes meet) than the
    hip-to-knee-axis plus knee-axis-to-foot distances (the triangle inequality; both
    stay fixed as the leg turns) cannot be reached: raising the body past that fails
    in both solves, and a little below it both assemble."""
    robot = load(ROBOTS_DIR / "solo12-stance.yaml")
    closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
    leg = robot.legs[0]
    hip_abduction, _, knee = leg.joints + leg.branches[0].joints
    hip = hip_abduction.point  # on the flexion axis too (checked by the closed form)
    foot = leg.branches[0].attachment - robot.reference[:3]  # platform frame, level body
    reach = float(np.linalg.norm(knee.point - hip) + np.linalg.norm(foot - knee.point))
    # Raise the level body by dz: the foot is then at foot - dz e_z from the hip's view.
    horizontal = float(np.hypot(*(foot - hip)[:2]))
    depth = float(hip[2] - foot[2])
    limit = float(np.sqrt(reach**2 - horizontal**2)) - depth  # |foot - hip| = reach
    home = robot.home_task()
    got = closed.assemble({**home, "z": home["z"] + 1.05 * limit})
    want = numeric.assemble({**home, "z": home["z"] + 1.05 * limit})
    assert not got.ok and not want.ok
    inside = {**home, "z": home["z"] + 0.5 * limit}
    assert_same_assembly(closed.assemble(inside), numeric.assemble(inside), robot)


# --- Robots with parasitic motions: closed-form legs and the small solve -------------
#
# The 3-RPS, 3-PRS (task z, rx, ry; x, y, rz parasitic) and VERNE (task x, y, z; the
# rotations parasitic) are assembled by their legs' closed forms once the free pose
# coordinates are solved from the legs' conditions (gcasing/kinematics/legs.py,
# ClosedForm.free_coordinates); the reference is the numeric closure solve of all
# unknowns at once (Kinematics(robot, closed_form=False)).

PARASITIC = ["3-rps", "3-prs", "verne"]


def parasitic_dimensions(name: str, rng: np.random.Generator) -> dict[str, float]:
    """Random parameter overrides (VERNE's file has none: its poses alone are random)."""
    u = rng.uniform
    if name == "3-rps":
        return {"ra": u(0.25, 0.4), "rb": u(0.08, 0.2), "z0": u(0.3, 0.5)}
    if name == "3-prs":
        rg, rp = u(0.2, 0.3), u(0.06, 0.14)
        return {"Rg": rg, "rp": rp, "Lk": u(rg - rp + 0.1, rg - rp + 0.25), "zh": u(0.25, 0.4)}
    assert name == "verne"
    return {}


def parasitic_task(robot: Robot, rng: np.random.Generator) -> dict[str, float]:
    """A random pose well inside the workspace: tilts up to 0.25 rad (3-RPS, 3-PRS),
    translations up to 0.06 (VERNE's reach in x is about ±0.105)."""
    home = robot.home_task()
    size = {"x": 0.06, "y": 0.1, "z": 0.05, "rx": 0.25, "ry": 0.25}
    return {k: home[k] + rng.uniform(-1, 1) * size[k] for k in robot.task}


def rps_variant(
    radii: list[float], offsets: list[float], ra: float = 0.3, z0: float = 0.4
) -> Robot:
    """A 3-RPS with R joints at ra e_i (axes w_i tangent, t_i = 0, 120, 240 degrees) and
    leg i's sphere at radii[i] e_i + offsets[i] w_i in the platform frame (home level
    at height z0): each leg its own platform radius, the sphere off the slider's
    line by ``offsets[i]`` along the R axis; the slider along the projection of
    B_i − A_i normal to w_i (so the leg is an RPS leg of the kind recognised)."""
    legs = []
    for i, (r, h) in enumerate(zip(radii, offsets, strict=True)):
        t = 2 * np.pi * i / 3
        e, w = np.array([np.cos(t), np.sin(t), 0.0]), np.array([-np.sin(t), np.cos(t), 0.0])
        a = ra * e
        along = r * e + np.array([0.0, 0.0, z0]) - a
        legs.append(
            {
                "name": f"leg{i + 1}",
                "joints": [
                    {"name": f"R{i + 1}", "type": "R", "point": a.tolist(), "axis": w.tolist()},
                    {
                        "name": f"P{i + 1}",
                        "type": "P",
                        "point": a.tolist(),
                        "axis": (along / np.linalg.norm(along)).tolist(),
                        "actuated": True,
                    },
                ],
                "attachment": (r * e + h * w).tolist(),
                "end": "spherical",
            }
        )
    data = {
        "gcasing": 1,
        "name": "3-RPS variant",
        "source": "tests/test_legs.py (a 3-RPS of robots/3-rps.yaml with other platform radii)",
        "units": "m",
        "task": ["z", "rx", "ry"],
        "home": {"z": z0, "rx": 0.0, "ry": 0.0},
        "legs": legs,
    }
    import yaml

    return load_text(yaml.safe_dump(data), file="3-rps-variant.yaml")


def _parasitic_robot(name: str, rng: np.random.Generator) -> Robot:
    if name == "3-rps-offset":
        # Unequal platform radii and spheres off the sliders' lines: ω·(B0 − A) ≠ 0.
        return rps_variant(
            list(rng.uniform(0.1, 0.2, 3)),
            list(rng.uniform(-0.04, 0.04, 3)),
            ra=rng.uniform(0.25, 0.35),
        )
    return load(ROBOTS_DIR / f"{name}.yaml", overrides=parasitic_dimensions(name, rng))


@pytest.mark.parametrize("name", [*PARASITIC, "3-rps-offset"])
def test_small_solve_equals_the_numeric_solve_at_random_poses(name: str) -> None:
    """Closed forms with the small solve give the numeric solve's pose, joint values,
    screws and verdict at random poses of random designs, with no closure iteration,
    closed at rounding by the tree's own residual; the parasitic motion is real."""
    rng = np.random.default_rng(11 + sum(map(ord, name)))
    parasitic = 0.0
    for _ in range(3):
        robot = _parasitic_robot(name, rng)
        closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
        assert closed.legs is not None and closed.legs.free == robot.free_pose()
        assert numeric.legs is None
        for _ in range(3):
            task = parasitic_task(robot, rng)
            got, want = closed.assemble(task), numeric.assemble(task)
            assert got.iterations == 0 and want.iterations > 0, (got.iterations, task)
            assert got.residual <= 1e-13 * robot.length_scale
            assert got.accuracy <= 1e-12
            assert_same_assembly(got, want, robot)
            assert_same_verdict(robot, got, want)
            free = robot.free_pose()
            parasitic = max(
                parasitic, float(np.max(np.abs(want.pose[free] - robot.reference[free])))
            )
    assert parasitic > 1e-3  # the free coordinates did move


def _mode_of(legs: ClosedForm, leg: int, q: np.ndarray, pose: np.ndarray) -> int:
    """Which of leg ``leg``'s closed-form solutions at ``pose`` the configuration ``q`` is."""
    modes = _modes(legs, pose, q)[leg]
    gaps = [np.max(np.abs(((m - q) + np.pi) % (2 * np.pi) - np.pi)) for m in modes]
    assert min(gaps) <= 1e-9, gaps
    return int(np.argmin(gaps))


# Legs flipped together into their other solution. VERNE's parallelograms (legs II,
# III) are flipped together: one alone (its carriage below the platform) makes its
# rods' plane normal, b × d (b the rod spacing along y, d the rod), parallel to the
# other's, so the two forbid the same rotation — a constraint singularity at home.
FLIPS = {"3-rps": [[0], [1], [2]], "3-prs": [[0], [1], [2]], "verne": [[0], [1, 2]]}


@pytest.mark.parametrize("name", PARASITIC)
def test_small_solve_keeps_the_start_working_mode_as_the_numeric_solve(name: str) -> None:
    """With legs declared in their other solution (an RPS slider through its R joint, a
    PRS or VERNE carriage on the far side), the closed form with the small solve stays
    in that mode and equals the numeric solve started in it."""
    rng = np.random.default_rng(5 + sum(map(ord, name)))
    robot = load(ROBOTS_DIR / f"{name}.yaml", overrides=parasitic_dimensions(name, rng))
    closed = Kinematics(robot)
    assert closed.legs is not None
    home = closed.assemble(robot.home_task())
    for flipped in FLIPS[name]:
        wanted = {leg: 1 - int(closed.legs.mode[leg]) for leg in flipped}
        declared = Kinematics(with_modes(robot, closed.legs, wanted))
        numeric = Kinematics(with_modes(robot, closed.legs, wanted), closed_form=False)
        assert declared.legs is not None
        # The start: that mode, the free coordinates solved for it (VERNE's move).
        q, pose, ok, settled = declared.legs.solve(home.pose[None], home.q[None])
        assert np.all(ok) and np.all(settled)
        start = declared.solve(q[0], pose[0], free_pose=robot.free_pose(), fixed_columns=[])
        assert start.ok and start.iterations == 0
        for _ in range(2):
            task = parasitic_task(robot, rng)
            got = declared.assemble(task, start=start)
            want = numeric.assemble(task, start=start)
            assert got.iterations == 0
            assert_same_assembly(got, want, robot)
            assert_same_verdict(robot, got, want)
            for leg, mode in wanted.items():
                assert _mode_of(closed.legs, leg, got.q, got.pose) == mode
            # ... and the same from no start at all: the mode is the declared one.
            alone = declared.assemble(task)
            assert_same_assembly(alone, got, robot)
    if name == "verne":
        asked = closed.legs.mode.copy()
        asked[1] = 1 - asked[1]
        *_, settled = closed.legs.solve(home.pose[None], home.q[None], modes=asked[None])
        assert not settled[0]


def with_modes(robot: Robot, legs: ClosedForm, wanted: dict[int, int]) -> Robot:
    """``robot`` with legs ``wanted`` (index → solution) declaring that working mode."""
    return dataclasses.replace(
        robot,
        legs=tuple(
            dataclasses.replace(leg, mode=legs.solvers[i].modes[wanted[i]]) if i in wanted else leg
            for i, leg in enumerate(robot.legs)
        ),
    )


def test_verne_beyond_its_rods_falls_back_and_fails_as_the_numeric_solve() -> None:
    """Leg III's rods reach the platform only while |x| + G − bp cos ry ≤ L (its guide
    at x = −G; the file's header): at x = 0.12 > 0.105 no carriage height closes them,
    the small solve finds no real solution and both solves report the pose unreachable;
    at x = 0.09 both assemble, the same assembly."""
    robot = load(ROBOTS_DIR / "verne.yaml")
    closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
    far = {"x": 0.12, "y": 0.0, "z": 0.0}
    assert closed.legs is not None
    pose = robot.home.copy()
    pose[0] = far["x"]
    *_, settled = closed.legs.solve(pose[None], closed.reference_q()[None])
    assert not settled[0]
    got, want = closed.assemble(far), numeric.assemble(far)
    assert not got.ok and not want.ok
    near = {"x": 0.09, "y": 0.0, "z": 0.0}
    got, want = closed.assemble(near), numeric.assemble(near)
    assert got.iterations == 0
    assert_same_assembly(got, want, robot)


# A 3-RPS near a constraint singularity at home. With the R axes w_i tangent (t_i = 0,
# 120, 240 degrees) and the spheres at r_i e_i, a sphere centre stays in the radial
# plane of its leg, so its horizontal position is ρ_i e_i with ρ_i = e_i · B_i, and the
# parasitic motions (x, y, rz) are fixed unless the three constraint lines (through B_i
# along w_i) meet in a point of the horizontal plane: e_i · c = ρ_i for one c, i.e.
# det[e_i | ρ_i] = (√3/2) Σ ρ_i = 0; with Σ e_i · p = 0 the condition is
# Σ_i r_i e_iᵀ R e_i = 0, at the level home Σ r_i = 0. Radii summing to 1e-6 put home
# that close to it (the conditions' σmin/σmax about 1e-6); a tilt θ moves the sum by
# about r θ², so at θ = 0.3 rad it is far.
NEAR_SINGULAR_RADII = [0.15, 0.15, -0.3 + 1e-6]


def _concurrency(pose: np.ndarray) -> float:
    """Σ_i r_i e_iᵀ R e_i at ``pose`` (zero on the constraint singularity)."""
    from gcasing.model.robot import rotation_from_pose

    R = rotation_from_pose(pose)
    total = 0.0
    for i, r in enumerate(NEAR_SINGULAR_RADII):
        t = 2 * np.pi * i / 3
        e = np.array([np.cos(t), np.sin(t), 0.0])
        total += r * float(e @ R @ e)
    return total


def _tilted(t: float) -> dict[str, float]:
    """A tilt by about t about a horizontal direction (between e_1 and e_2)."""
    return {"z": 0.4, "rx": 0.6 * t, "ry": 0.8 * t}


def test_near_a_constraint_singularity_the_small_solve_hands_over_to_the_numeric_one() -> None:
    """Where the constraint lines nearly meet in a point (Σ r_i e_iᵀ R e_i ≈ 0, by the
    geometry above, not by the code) the small solve does not settle and the assembly
    is the numeric solve's, the same verdict; farther off the closed form takes the
    pose again, equal to the numeric one."""
    robot = rps_variant(NEAR_SINGULAR_RADII, [0.0, 0.0, 0.0])
    closed, numeric = Kinematics(robot), Kinematics(robot, closed_form=False)
    assert closed.legs is not None
    for t in (1e-5, 1e-4):
        want = numeric.assemble(_tilted(t))
        assert abs(_concurrency(want.pose)) <= 2e-6
        assert want.closure_sigma <= 1e-5
        *_, settled = closed.legs.solve(want.pose[None], want.q[None])
        assert not settled[0]
        got = closed.assemble(_tilted(t))
        assert got.iterations == want.iterations > 0
        assert_same_assembly(got, want, robot)
        assert_same_verdict(robot, got, want)
    # A little farther the numeric solve does not close (the parasitic motions are
    # that sensitive): nor does the closed form's fallback, with the same message.
    got, want = closed.assemble(_tilted(1e-3)), numeric.assemble(_tilted(1e-3))
    assert not got.ok and not want.ok and got.message == want.message
    want = numeric.assemble(_tilted(0.3))
    assert abs(_concurrency(want.pose)) >= 1e-3
    got = closed.assemble(_tilted(0.3))
    assert got.iterations == 0
    assert_same_assembly(got, want, robot)
    assert_same_verdict(robot, got, want)


def test_batched_small_solve_is_the_per_pose_one_and_falls_back_per_pose() -> None:
    """The batched closed forms with the small solve give the per-pose assemblies with
    no Newton iteration; a batch that also holds poses beyond reach and on the
    constraint singularity solves those (only) by the batched Newton, as the numeric
    batch does."""
    rng = np.random.default_rng(8)
    for name in PARASITIC:
        robot = load(ROBOTS_DIR / f"{name}.yaml", overrides=parasitic_dimensions(name, rng))
        kin = Kinematics(robot)
        assert_batched_is_per_pose(kin, [parasitic_task(robot, rng) for _ in range(6)], 1e-14)
    # Near the singularity (1e-4 rad), regular (0.3, 0.2), and beyond the legs' reach
    # (VERNE at x = 0.12, the test above): here the variant's tilts, by the numeric
    # batch and by the closed forms with their Newton fallback.
    robot = rps_variant(NEAR_SINGULAR_RADII, [0.0, 0.0, 0.0])
    kin, reference = Kinematics(robot), Kinematics(robot, closed_form=False)
    tilts = np.array([0.3, 1e-4, 0.2])
    columns = {k: np.array([_tilted(t)[k] for t in tilts]) for k in robot.task}
    q0 = np.repeat(kin.reference_q()[None], 3, axis=0)
    p0 = np.repeat(robot.reference[None], 3, axis=0)
    got = BatchKinematics(kin).solve(q0, p0, columns, tol=1e-9)
    want = BatchKinematics(reference).solve(q0, p0, columns, tol=1e-9)
    assert got.iterations > 0 and np.all(got.ok) and np.all(want.ok)
    assert np.allclose(got.pose, want.pose, atol=1e-9)
    solved = kin.legs
    assert solved is not None
    *_, settled = solved.solve(got.pose, got.q)
    assert settled.tolist() == [True, False, True]
    robot = load(ROBOTS_DIR / "verne.yaml")
    kin, reference = Kinematics(robot), Kinematics(robot, closed_form=False)
    columns = {"x": np.array([0.05, 0.12]), "y": np.zeros(2), "z": np.zeros(2)}
    q0 = np.repeat(kin.reference_q()[None], 2, axis=0)
    p0 = np.repeat(robot.reference[None], 2, axis=0)
    got = BatchKinematics(kin).solve(q0, p0, columns, tol=1e-9)
    want = BatchKinematics(reference).solve(q0, p0, columns, tol=1e-9)
    assert got.ok.tolist() == want.ok.tolist() == [True, False]
    assert np.allclose(got.pose[0], want.pose[0], atol=1e-12)


@pytest.mark.parametrize("name", PARASITIC)
def test_scan_rows_of_robots_with_parasitic_motions_equal_the_numeric_solve(name: str) -> None:
    """A grid over the task gives the same rows by the closed forms with the small solve
    as by the numeric solve (batched and per pose)."""
    robot = load(ROBOTS_DIR / f"{name}.yaml")
    ranges = {
        "3-rps": ["z=0.35:0.45:3", "rx=-0.3:0.3:5", "ry=-0.3:0.3:5"],
        "3-prs": ["z=0.27:0.33:3", "rx=-0.3:0.3:5", "ry=-0.3:0.3:5"],
        "verne": ["x=-0.1:0.1:5", "y=-0.1:0.25:8", "z=0:0.02:2"],
    }[name]
    grid = grid_from_ranges(ranges, robot)
    closed, numeric = BatchEvaluator(robot), BatchEvaluator(robot)
    numeric.kinematics.legs = None
    assert closed.kinematics.legs is not None
    got, want = closed.evaluate_grid(grid), numeric.evaluate_grid(grid)
    for a, b in zip(got, want, strict=True):
        assert_same_row(a, b)


@pytest.mark.parametrize("name", [*PARASITIC, "3-rps-offset"])
def test_conditions_jacobian_is_their_central_difference(name: str) -> None:
    """The analytic Jacobian of the legs' conditions (platform point derivatives
    a_k × (B − p), the slider's ds = v_0 · dB_0 / (v_0 · u)) equals central differences
    of the conditions in the free coordinates, at random poses, in both solutions."""
    rng = np.random.default_rng(21 + sum(map(ord, name)))
    robot = _parasitic_robot(name, rng)
    legs = Kinematics(robot).legs
    assert legs is not None
    from gcasing.kinematics.legs_base import _Platform

    def at(pose: np.ndarray) -> _Platform:
        return _Platform.of(pose[None], robot.reference)

    free, h = legs.free, 1e-6
    units = np.where(np.array(free) < 3, robot.length_scale, 1.0)
    for _ in range(3):
        pose = (
            robot.reference
            + rng.uniform(-0.05, 0.05, 6) * np.r_[[robot.length_scale] * 3, [2] * 3]
        )
        for mode in (0, 1):
            chosen = [np.array([mode]) for _ in legs.solvers]
            _, J = legs.conditions(at(pose), chosen)
            numeric = np.empty_like(J[0])
            for j, (k, unit) in enumerate(zip(free, units, strict=True)):
                ahead, behind = pose.copy(), pose.copy()
                ahead[k] += h * unit
                behind[k] -= h * unit
                numeric[:, j] = (
                    legs.conditions(at(ahead), chosen)[0][0]
                    - legs.conditions(at(behind), chosen)[0][0]
                ) / (2 * h)
            assert np.max(np.abs(J[0] - numeric)) <= 1e-7 * max(1.0, np.max(np.abs(J[0])))


def test_the_small_solve_starts_from_the_start_pose() -> None:
    """The free coordinates of the pose handed in are the small solve's start (a scan's
    previous pose or predictor), not the reference's: at a settled pose nothing moves,
    bit for bit; a declared translational robot's rotations are still the reference's."""
    robot = load(ROBOTS_DIR / "3-rps.yaml")
    kin = Kinematics(robot)
    assert kin.legs is not None
    got = kin.assemble({"z": 0.42, "rx": 0.2, "ry": -0.15})
    assert np.max(np.abs(got.pose[robot.free_pose()])) > 1e-3
    assert np.array_equal(kin.legs.task_pose(got.pose[None])[0], got.pose)
    pose, settled = kin.legs.free_coordinates(got.pose[None])
    assert settled[0] and np.array_equal(pose[0], got.pose)
    upu = Kinematics(load(ROBOTS_DIR / "3-upu.yaml")).legs
    assert upu is not None and upu.free == []
    turned = np.array([[0.01, 0.02, 0.35, 0.1, 0.2, 0.3]])
    assert np.array_equal(upu.task_pose(turned)[0], np.r_[turned[0, :3], 0.0, 0.0, 0.0])


@pytest.mark.parametrize("name", NAMES)
def test_follows_tells_the_declared_working_mode_with_or_without_the_solves_solutions(
    name: str,
) -> None:
    """ClosedForm.follows: true where a configuration is what solve gives (every leg in
    its declared mode), false where a leg is in another working mode, whatever the
    start; the same answers from the solutions solve kept as from solutions computed
    afresh."""
    rng = np.random.default_rng(17)
    robot = load(ROBOTS_DIR / f"{name}.yaml")
    kin = Kinematics(robot)
    legs = kin.legs
    assert legs is not None
    tasks = [random_task(robot, rng) for _ in range(8)]
    poses = legs.task_pose(np.array([kin.assemble(t).pose for t in tasks]))
    start = np.repeat(kin.reference_q()[None], len(tasks), axis=0)
    kept: list[tuple[np.ndarray, np.ndarray]] = []
    q, _, ok, _ = legs.solve(poses, start, kept)
    assert ok.all()
    assert legs.follows(poses, q, start, kept).all() and legs.follows(poses, q, start).all()
    # Every leg's farthest solution from the reference: a start in another mode.
    other = start.copy()
    platform_q = q.copy()
    for solver in legs.solvers:
        index, block, cost = legs.ranked(solver, _platform(legs, poses), start)
        far = np.argmax(np.where(np.isfinite(cost), cost, -1.0), axis=0)
        other[:, index] = block[far, np.arange(len(tasks))]
    moved = ~np.all(np.isclose(other, platform_q), axis=1)
    assert moved.any()
    # From any start, q is the declared mode's; the other mode's configurations are not.
    assert legs.follows(poses, q, other).all() and legs.follows(poses, q, other, kept).all()
    fresh, kept_answer = legs.follows(poses, other, start), legs.follows(poses, other, start, kept)
    np.testing.assert_array_equal(fresh, kept_answer)
    assert not fresh[moved].any()


def _platform(legs: ClosedForm, poses: np.ndarray):  # type: ignore[no-untyped-def]
    from gcasing.kinematics.legs_base import _Platform

    return _Platform.of(poses, legs.robot.reference)
