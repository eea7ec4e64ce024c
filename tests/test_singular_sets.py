"""Whole singular sets against independent closed forms (``tests/oracles.py``).

For each set, generic points (seeded random azimuths, heights, tilts, dimensions)
are placed *on* it by the oracle and gcasing is asked through its public API
(:class:`gcasing.verdict.analysis.Analyzer`, and ``gcasing check`` for a few): the pose must
be singular, of the right kind, of the class of the home pose, with the vanishing
condition and ``det`` ≈ 0. At a distance ``d`` off the set (along its normal) the
pose must be regular, with σ-ratio and the vanishing condition proportional to
``d``. A walk per robot checks that ``det`` changes sign only by passing through 0.

Tolerances
----------
- ``ON_SET`` = 1e-8 on unit conditions and on ``det``: the oracle places a point
  on the set to rounding (its own σ-ratio there is ≤ 1e-13), every condition is
  Lipschitz in the pose with a constant of order 1 (dimensionless), and gcasing
  closes the loops to 1e-9 of the length scale at worst, far better in practice.
- ``SPREAD`` = 1.2: over d = 1e-3, 1e-4, 1e-5 the ratio (measure / d) may vary by
  the curvature of the measure (relative O(d) = 0.1 % at d = 1e-3) and by the
  assembly's error over d (≤ 1e-13 / 1e-5); 20 % is the issue's allowance.
- The Orthoglide's leg singularity is a fold of the workspace boundary: a task point
  is on it only to rounding of ``D = L² − ρ²`` (≈ 1e-17), which leaves the link
  ``√D / L`` ≈ 1e-8 off normal to its slider, above the default rank tolerance
  1e-9. Those poses are taken ``2e-15 L`` inside the boundary (link 6e-8 off
  normal) and evaluated with ``tol = 1e-6``, as ``tests/test_singularity.py`` does
  for the Delta-linear's boundary.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.model.loader import load
from gcasing.model.robot import Robot
from gcasing.verdict.analysis import Analyzer, PoseResult
from tests import oracles
from tests.robotfiles import (
    ROBOT_FILES,
    ROBOT_IDS,
    ROBOTS_DIR,
    load_description,
    read_description,
)

ON_SET = 1e-8
SPREAD = 1.2
DISTANCES = (1e-3, 1e-4, 1e-5)
POSE = ("x", "y", "z", "rx", "ry", "rz")

UPU_FILE = ROBOTS_DIR / "3-upu.yaml"
# (a, b, h): the reference file's numbers, a wide base, and a platform larger than the base.
UPU_DESIGNS = [(0.30, 0.15, 0.35), (0.40, 0.10, 0.30), (0.22, 0.34, 0.28)]
UPU_IDS = ["file", "wide-base", "large-platform"]

runner = CliRunner()


# --- helpers ----------------------------------------------------------------------------


def upu_robot(a: float, b: float, h: float) -> Robot:
    """The reference file itself for its own numbers, otherwise the oracle's description."""
    if (a, b, h) == UPU_DESIGNS[0]:
        return load(UPU_FILE)
    return load_description(oracles.upu_description(a, b, h), UPU_FILE)


def xyz(p: Sequence[float]) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def describe(result: PoseResult) -> str:
    pose = None if result.assembly is None else result.assembly.pose.tolist()
    return (
        f"task {result.task}: kind {result.kind!r}, class {result.klass!r}, det {result.det!r}, "
        f"sigma ratio {result.sigma_ratio!r}, conditions {result.conditions()}, pose {pose}, "
        f"reason {result.reason!r}"
    )


def assert_on_set(
    result: PoseResult, kind: str, klass: str | None, vanishing: Sequence[str] = ()
) -> None:
    """Singular of ``kind``, class ``klass``, the ``vanishing`` conditions and det ≈ 0."""
    info = describe(result)
    assert result.status == "assembled", info
    assert result.kind == kind, info
    assert result.klass == klass, info
    conditions = result.conditions()
    for name in vanishing:
        assert name in conditions, info
        assert abs(conditions[name][1]) <= ON_SET, (name, info)
    assert result.det is not None, info
    assert abs(result.det) <= ON_SET, info


def assert_proportional(values: Sequence[float], distances: Sequence[float], what: str) -> None:
    """``values[k] / distances[k]`` constant within ``SPREAD`` (and non-zero)."""
    ratios = np.abs(np.asarray(values, dtype=float)) / np.asarray(distances)
    assert np.all(np.isfinite(ratios)) and np.all(ratios > 0), (what, ratios)
    assert ratios.max() <= SPREAD * ratios.min(), (what, dict(zip(distances, ratios, strict=True)))


def assert_off_set(
    results: Sequence[PoseResult], klass: str | None, vanishing: Sequence[str] = ()
) -> None:
    """Regular at every distance, σ-ratio ∝ d and each vanishing condition ∝ d."""
    for result in results:
        assert result.status == "assembled", describe(result)
        assert result.kind == "none", describe(result)
        assert result.klass == klass, describe(result)
    assert_proportional([r.sigma_ratio or 0.0 for r in results], DISTANCES, "sigma ratio")
    for name in vanishing:
        values = [r.conditions().get(name, (0.0, float("nan")))[1] for r in results]
        assert_proportional(values, DISTANCES, name)


def check_cli_path(
    path: Path, tasks: Sequence[Sequence[float]], *extra: str
) -> tuple[int, list[dict[str, Any]]]:
    """``gcasing check PATH --pose ... --format json``: exit code and result rows."""
    poses = [arg for task in tasks for arg in ("--pose", ",".join(repr(float(v)) for v in task))]
    result = runner.invoke(app, ["check", str(path), *poses, "--format", "json", *extra])
    document = json.loads(result.stdout)
    return result.exit_code, document["results"]


def check_cli(path: Path, task: Sequence[float], *extra: str) -> tuple[int, dict[str, Any]]:
    code, (row,) = check_cli_path(path, [task], *extra)
    return code, row


def home_class(analyzer: Analyzer) -> str | None:
    home = analyzer.at_task(analyzer.robot.home_task())
    assert home.kind == "none", describe(home)
    return home.klass


# --- 3-UPU: the oracle itself -----------------------------------------------------------


def test_upu_description_reproduces_the_reference_file() -> None:
    ours = oracles.upu_description(*UPU_DESIGNS[0])
    theirs = read_description(UPU_FILE)
    assert ours["home"] == {"x": 0.0, "y": 0.0, "z": 0.35}
    for mine, file_leg in zip(ours["legs"], theirs["legs"], strict=True):
        np.testing.assert_allclose(mine["attachment"], file_leg["attachment"], atol=1e-11)
        for joint, file_joint in zip(mine["joints"], file_leg["joints"], strict=True):
            assert (joint["name"], joint["type"]) == (file_joint["name"], file_joint["type"])
            assert joint.get("actuated", False) == file_joint.get("actuated", False)
            np.testing.assert_allclose(joint["point"], file_joint["point"], atol=1e-11)
            key = "axes" if "axes" in joint else "axis"
            np.testing.assert_allclose(joint[key], file_joint[key], atol=1e-11)


@pytest.mark.parametrize(("a", "b", "h"), UPU_DESIGNS, ids=UPU_IDS)
def test_upu_closed_forms_match_the_matrix_built_from_the_joint_axes(
    a: float, b: float, h: float
) -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        p = np.r_[rng.uniform(-2, 2, 2) * abs(a - b), rng.uniform(0.2, 2.0) * h]
        n = oracles.upu_constraint_axes(a, b, p)
        s = oracles.unit(oracles.upu_legs(a, b, p))
        constraint = float(np.cross(n[0], n[1]) @ n[2])
        actuation = float(np.cross(s[0], s[1]) @ s[2])
        assert oracles.upu_constraint_triple(a, b, p) == pytest.approx(constraint, abs=1e-14)
        assert oracles.upu_actuation_triple(a, b, p) == pytest.approx(actuation, abs=1e-14)
        # Block triangular: det = −(actuation)(constraint) with the couples first.
        det = np.linalg.det(oracles.upu_matrix(a, b, p, a))
        assert det == pytest.approx(-actuation * constraint, abs=1e-14)
    radius = oracles.upu_cylinder_radius(a, b)
    for theta, z in zip(rng.uniform(0, 2 * np.pi, 5), rng.uniform(0.2, 2.0, 5) * h, strict=True):
        p = np.array([radius * np.cos(theta), radius * np.sin(theta), z])
        n = oracles.upu_constraint_axes(a, b, p)
        assert np.linalg.svd(n, compute_uv=False)[-1] <= 1e-14  # the n_i are coplanar
        assert oracles.sigma_ratio(oracles.upu_matrix(a, b, p, a)) <= 1e-14
        assert abs(oracles.upu_actuation_triple(a, b, p)) > 0.05  # only the constraint vanishes


@pytest.mark.parametrize(("a", "b", "h"), UPU_DESIGNS, ids=UPU_IDS)
def test_upu_regular_poses_agree_with_the_oracle(a: float, b: float, h: float) -> None:
    # Class I rows are unit forces and unit couples, so |det| = |actuation · constraint|.
    analyzer = Analyzer(upu_robot(a, b, h))
    rng = np.random.default_rng(12)
    for _ in range(4):
        p = np.r_[rng.uniform(-0.5, 0.5, 2) * abs(a - b), rng.uniform(0.5, 1.5) * h]
        result = analyzer.at_task(xyz(p))
        actuation = oracles.upu_actuation_triple(a, b, p)
        constraint = oracles.upu_constraint_triple(a, b, p)
        conditions = result.conditions()
        assert result.kind == "none", describe(result)
        assert abs(conditions["actuation"][1]) == pytest.approx(abs(actuation), rel=1e-9)
        assert abs(conditions["constraint"][1]) == pytest.approx(abs(constraint), rel=1e-9)
        assert result.det is not None
        assert abs(result.det) == pytest.approx(abs(actuation * constraint), rel=1e-9)


# --- 3-UPU: the constraint cylinder and the base plane ----------------------------------


def assert_translating(result: PoseResult) -> None:
    """The 3-UPU's translational working mode, the one of its home pose.

    Within 1e-7 rad, a tenth of the line tolerance (``DEFAULT_LINE_TOL`` = 1e-6): a
    turned platform skews its U axes from the base ones, and each leg's constraint
    couple becomes a screw of large pitch. On the sets the platform may turn to first
    order (at z = 0 even finitely, about the vertical), so a solve that drifts along
    that motion answers for another mode.
    """
    assert result.assembly is not None, describe(result)
    assert np.max(np.abs(result.assembly.pose[3:])) <= 1e-7, describe(result)


def approached(analyzer: Analyzer, target: np.ndarray) -> PoseResult:
    """``target`` reached by continuation from the axis, radially at its height.

    Away from home the 3-UPU has non-translational assembly modes (the platform
    turned), which meet the translational one at the constraint singularity
    (Zlatanov, Bonev, Gosselin, "Constraint singularities as C-space singularities",
    2002); a path from the axis inside the cylinder stays in the home one.
    """
    previous = None
    for share in (0.25, 0.5, 0.75, 0.9, 0.97):
        previous = analyzer.at_task(
            xyz([share * target[0], share * target[1], target[2]]), previous
        )
    return analyzer.at_task(xyz(target), previous)


def cylinder_points(
    rng: np.random.Generator, h: float, count: int
) -> Iterator[tuple[np.ndarray, float]]:
    """(unit radial direction, height) of random points of the cylinder."""
    for theta, z in zip(
        rng.uniform(0, 2 * np.pi, count), rng.uniform(0.5, 1.5, count) * h, strict=True
    ):
        yield np.array([np.cos(theta), np.sin(theta), 0.0]), float(z)


@pytest.mark.parametrize(("a", "b", "h"), UPU_DESIGNS, ids=UPU_IDS)
def test_upu_constraint_cylinder(a: float, b: float, h: float) -> None:
    # Sec. V.A: the constraint moments n_i are coplanar on x² + y² = 4 (a − b)², any z.
    analyzer = Analyzer(upu_robot(a, b, h))
    klass = home_class(analyzer)
    radius = oracles.upu_cylinder_radius(a, b)
    for radial, z in cylinder_points(np.random.default_rng(21), h, 3):
        on = radius * radial + [0, 0, z]
        result = approached(analyzer, on)
        assert_on_set(result, "constraint", klass, ["constraint"])
        assert_translating(result)
        actuation = oracles.upu_actuation_triple(a, b, on)
        assert abs(result.conditions()["actuation"][1]) == pytest.approx(abs(actuation), rel=1e-6)
        # Off the set towards the axis, the side the home pose is on.
        off = [approached(analyzer, on - d * radial) for d in DISTANCES]
        assert_off_set(off, klass, ["constraint"])
        for d, row in zip(DISTANCES, off, strict=True):
            assert_translating(row)
            expected = oracles.upu_constraint_triple(a, b, on - d * radial)
            assert abs(row.conditions()["constraint"][1]) == pytest.approx(abs(expected), rel=1e-4)


def test_upu_cylinder_per_pose_from_the_reference() -> None:
    # The case (`gcasing check robots/3-upu.yaml --pose 0,0.3,0.35`), at random
    # azimuths and heights, each pose solved from the reference alone.
    analyzer = Analyzer(load(UPU_FILE))
    for radial, z in cylinder_points(np.random.default_rng(23), 0.35, 5):
        result = analyzer.at_task(xyz(0.3 * radial + [0, 0, z]))
        assert_on_set(result, "constraint", "I", ["constraint"])
        assert_translating(result)


@pytest.mark.parametrize(("a", "b", "h"), UPU_DESIGNS, ids=UPU_IDS)
def test_upu_base_plane(a: float, b: float, h: float) -> None:
    # At z = 0 the legs lie in the base plane: the leg directions are coplanar (actuation)
    # and so are the n_i (horizontal), Fig. 1 (b) and (e); the constraint rank drops, which
    # the verdict reports first (docs/conventions.md, "Kind").
    analyzer = Analyzer(upu_robot(a, b, h))
    klass = home_class(analyzer)
    rng = np.random.default_rng(22)
    points = 0
    while points < 3:
        q = rng.uniform(-0.8, 0.8, 2) * abs(a - b)
        alpha = oracles.RADIAL[:, :2] @ q - (a - b)
        if np.min(np.abs(alpha)) < 0.2 * abs(a - b):  # a leg along its first U axis
            continue
        points += 1
        result = analyzer.at_task(xyz([q[0], q[1], 0.0]))
        assert_on_set(result, "constraint", klass, ["actuation", "constraint"])
        assert_translating(result)
        off = [analyzer.at_task(xyz([q[0], q[1], d])) for d in DISTANCES]
        assert_off_set(off, klass, ["actuation", "constraint"])
        for row in off:
            assert_translating(row)
        # Both factors vanish linearly, so det ∝ d².
        assert_proportional(
            [(r.det or 0.0) / d for r, d in zip(off, DISTANCES, strict=True)], DISTANCES, "det / d"
        )


def test_upu_cylinder_through_the_command_line(tmp_path: Path) -> None:
    a, b, h = UPU_DESIGNS[1]
    other = tmp_path / "3-upu-wide.yaml"
    other.write_text(yaml.safe_dump(oracles.upu_description(a, b, h)), encoding="utf-8")
    code, row = check_cli(UPU_FILE, [0.0, 0.3, 0.35])
    assert (code, row["kind"], row["class"]) == (1, "constraint", "I"), row
    assert abs(row["conditions_unit"]["constraint"]) <= ON_SET, row
    assert row["det"] is not None and abs(row["det"]) <= ON_SET, row
    # Poses of one call are solved by continuation: approach radially, then the set and
    # a pose 1e-4 inside it.
    radial, z = np.array([np.cos(2.0), np.sin(2.0), 0.0]), 0.27
    radius = oracles.upu_cylinder_radius(a, b)
    path = [[share * radius * radial[0], share * radius * radial[1], z] for share in (0.5, 0.9)]
    inside = (radius - 1e-4) * radial + [0, 0, z]
    on = radius * radial + [0, 0, z]
    code, rows = check_cli_path(other, [*path, inside, on])
    assert code == 1
    assert (rows[2]["kind"], rows[2]["class"]) == ("none", "I"), rows[2]
    assert (rows[3]["kind"], rows[3]["class"]) == ("constraint", "I"), rows[3]
    assert abs(rows[3]["conditions_unit"]["constraint"]) <= ON_SET, rows[3]
    assert rows[3]["det"] is not None and abs(rows[3]["det"]) <= ON_SET, rows[3]


# --- 3-RPS: actuation singularities along tilts -----------------------------------------

RPS_FILE = ROBOTS_DIR / "3-rps.yaml"


def rps_tilts(rng: np.random.Generator, count: int) -> list[tuple[float, float, float]]:
    """(height, tilt azimuth, singular tilt) at random, keeping tilts below 1.3 rad.

    With ZYX angles the first singular tilt depends on the azimuth (0.8 to 2 rad at
    these heights); azimuths whose first root lies beyond 1.3 rad are drawn again.
    """
    cases: list[tuple[float, float, float]] = []
    while len(cases) < count:
        z, azimuth = rng.uniform(0.33, 0.47), rng.uniform(0, 2 * np.pi)
        try:
            cases.append((z, azimuth, oracles.rps_singular_tilt(z, azimuth, t_max=1.3)))
        except ValueError:
            continue
    return cases


def test_rps_oracle_inverse_kinematics() -> None:
    rng = np.random.default_rng(31)
    np.testing.assert_allclose(oracles.rps_parasitic(0.4, 0.0, 0.0), 0.0, atol=1e-15)
    for _ in range(10):
        z, rx, ry = rng.uniform(0.3, 0.5), *rng.uniform(-1.0, 1.0, 2)
        x, y, rz = oracles.rps_parasitic(z, rx, ry)
        arm = oracles.RPS_PLATFORM_RADIUS * (oracles.rotation_zyx(rx, ry, rz) @ oracles.RADIAL.T).T
        centres = np.array([x, y, z]) + arm
        # Each sphere centre lies in its leg's plane: normal to w_i through A_i.
        base = oracles.RPS_BASE_RADIUS * oracles.RADIAL
        residual = np.einsum("ij,ij->i", centres - base, oracles.TANGENT)
        assert np.max(np.abs(residual)) <= 1e-15
        if rx == 0 or ry == 0:
            assert abs(rz) <= 1e-15


def test_rps_oracle_root_is_the_first_sign_change_of_a_fine_sampling() -> None:
    rng = np.random.default_rng(32)
    for z, azimuth, tilt in rps_tilts(rng, 3):
        direction = np.array([np.cos(azimuth), np.sin(azimuth)])
        ts = np.linspace(0.0, tilt + 0.05, 3001)
        values = np.array([oracles.rps_det(z, *(t * direction)) for t in ts])
        changes = ts[:-1][np.sign(values[:-1]) != np.sign(values[1:])]
        assert len(changes) == 1 and changes[0] <= tilt <= changes[0] + ts[1], (tilt, changes)
        assert oracles.sigma_ratio(oracles.rps_matrix(z, *(tilt * direction))) <= 1e-13


def test_rps_regular_poses_match_the_oracle_inverse_kinematics() -> None:
    analyzer = Analyzer(load(RPS_FILE))
    rng = np.random.default_rng(33)
    for _ in range(4):
        z, rx, ry = rng.uniform(0.3, 0.5), *rng.uniform(-0.5, 0.5, 2)
        result = analyzer.at_task({"z": z, "rx": rx, "ry": ry})
        assert result.assembly is not None and result.kind == "none", describe(result)
        np.testing.assert_allclose(result.assembly.pose, oracles.rps_pose(z, rx, ry), atol=1e-9)


def test_rps_actuation_tilts() -> None:
    analyzer = Analyzer(load(RPS_FILE))
    klass = home_class(analyzer)
    rng = np.random.default_rng(34)
    for z, azimuth, tilt in rps_tilts(rng, 4):
        direction = np.array([np.cos(azimuth), np.sin(azimuth)])

        def task(t: float, z: float = z, direction: np.ndarray = direction) -> dict[str, float]:
            return {"z": z, "rx": t * direction[0], "ry": t * direction[1]}

        result = analyzer.at_task(task(tilt))
        assert_on_set(result, "actuation", klass)
        assert result.assembly is not None
        np.testing.assert_allclose(result.assembly.pose, oracles.rps_pose(**task(tilt)), atol=1e-9)
        off = [analyzer.at_task(task(tilt - d)) for d in DISTANCES]
        assert_off_set(off, klass)
        assert_proportional([r.det or 0.0 for r in off], DISTANCES, "det")


def test_rps_tilt_through_the_command_line() -> None:
    tilt = oracles.rps_singular_tilt(0.4, 0.0)
    code, row = check_cli(RPS_FILE, [0.4, tilt, 0.0])
    assert (code, row["kind"]) == (1, "actuation"), row
    assert row["det"] is not None and abs(row["det"]) <= ON_SET, row
    code, row = check_cli(RPS_FILE, [0.4, tilt - 1e-4, 0.0])
    assert (code, row["kind"]) == (0, "none"), row


# --- Gough–Stewart ----------------------------------------------------------------------

GS_FILE = ROBOTS_DIR / "gough-stewart.yaml"


def gs_task(pose: Sequence[float]) -> dict[str, float]:
    return dict(zip(POSE, map(float, pose), strict=True))


def test_gough_stewart_oracle_geometry_and_det() -> None:
    robot = load(GS_FILE)
    base, top = oracles.gough_stewart_joints()
    for j, leg in enumerate(robot.legs):
        np.testing.assert_allclose(leg.joints[0].point, base[j], atol=1e-11)
        np.testing.assert_allclose(leg.branches[0].attachment, top[j], atol=1e-11)
    analyzer = Analyzer(robot)
    rng = np.random.default_rng(41)
    for _ in range(4):
        pose = np.r_[rng.uniform(-0.05, 0.05, 2), rng.uniform(0.4, 0.6), rng.uniform(-0.2, 0.2, 3)]
        result = analyzer.at_task(gs_task(pose))
        assert result.kind == "none" and result.det is not None, describe(result)
        # The six rows are the unit leg lines, in leg order, each pointing base to platform.
        expected = oracles.gough_stewart_det(pose, robot.length_scale)
        assert result.det == pytest.approx(expected, rel=1e-9)


def test_gough_stewart_fichter_locus() -> None:
    # Fichter (1986): level and centred, singular at rz = ±π/2 at every height.
    analyzer = Analyzer(load(GS_FILE))
    klass = home_class(analyzer)
    rng = np.random.default_rng(42)
    for z, sign in zip(rng.uniform(0.35, 0.7, 3), (1.0, -1.0, 1.0), strict=True):
        on = np.array([0.0, 0.0, z, 0.0, 0.0, sign * np.pi / 2])
        assert oracles.sigma_ratio(oracles.gough_stewart_matrix(on)) <= 1e-14
        assert_on_set(analyzer.at_task(gs_task(on)), "actuation", klass)
        off = [analyzer.at_task(gs_task(on - [0, 0, 0, 0, 0, sign * d])) for d in DISTANCES]
        assert_off_set(off, klass)
        assert_proportional([r.det or 0.0 for r in off], DISTANCES, "det")


def test_gough_stewart_generic_singular_points() -> None:
    # Off Fichter's symmetric locus: a random pose, and the rz near π/2 where the
    # oracle's leg-line determinant vanishes.
    analyzer = Analyzer(load(GS_FILE))
    klass = home_class(analyzer)
    rng = np.random.default_rng(43)
    for _ in range(3):
        pose = np.r_[
            rng.uniform(-0.05, 0.05, 2), rng.uniform(0.4, 0.6), rng.uniform(-0.1, 0.1, 2), 0
        ]
        rz = oracles.gough_stewart_singular_rz(pose, 0.5, 2.5)
        on = np.r_[pose[:5], rz]
        assert oracles.sigma_ratio(oracles.gough_stewart_matrix(on)) <= 1e-13
        assert_on_set(analyzer.at_task(gs_task(on)), "actuation", klass)
        off = [analyzer.at_task(gs_task(on - [0, 0, 0, 0, 0, d])) for d in DISTANCES]
        assert_off_set(off, klass)


# --- Orthoglide -------------------------------------------------------------------------

ORTHOGLIDE_FILE = ROBOTS_DIR / "orthoglide.yaml"
ORTHOGLIDE_LEGS = ("legx", "legy", "legz")
ORTHOGLIDE_SLIDERS = ("P1", "P2", "P3")


def carriage_displacements(result: PoseResult) -> np.ndarray:
    assert result.assembly is not None
    return np.array([result.assembly.joint_values[n][0] for n in ORTHOGLIDE_SLIDERS])


def test_orthoglide_regular_poses_agree_with_the_oracle() -> None:
    analyzer = Analyzer(load(ORTHOGLIDE_FILE))
    home = -(oracles.ORTHOGLIDE_OFFSET + oracles.ORTHOGLIDE_LINK)  # carriage at p = 0
    np.testing.assert_allclose(oracles.orthoglide_carriages(np.zeros(3)), home)
    rng = np.random.default_rng(51)
    for _ in range(4):
        p = rng.uniform(-0.1, 0.1, 3)
        links = oracles.orthoglide_links(p)
        np.testing.assert_allclose(np.linalg.norm(links, axis=1), oracles.ORTHOGLIDE_LINK)
        result = analyzer.at_task(xyz(p))
        assert result.kind == "none", describe(result)
        np.testing.assert_allclose(
            carriage_displacements(result), oracles.orthoglide_carriages(p) - home, atol=1e-10
        )
        # Unit link forces and orthonormalised couples: |det| = |actuation| = |det[t̂_i]|.
        expected = abs(oracles.orthoglide_actuation_triple(p))
        assert abs(result.conditions()["actuation"][1]) == pytest.approx(expected, rel=1e-9)
        assert result.det is not None and abs(result.det) == pytest.approx(expected, rel=1e-9)


def orthoglide_boundary_points(
    rng: np.random.Generator, count: int
) -> Iterator[tuple[int, float, float]]:
    """(leg ``i``, angle, share) of random points of leg ``i``'s boundary.

    Leg ``i`` is at its boundary when the two other coordinates lie on the circle of
    radius L (at ``angle``); ``p_i`` is ``share`` times the smaller of them, so the
    other legs reach, and the angle is in the two quadrants where the three links
    stay far from coplanar (see :func:`orthoglide_point`).
    """
    for _ in range(count):
        leg = int(rng.integers(3))
        angle = rng.uniform(np.radians(122), np.radians(148)) + rng.choice([0.0, np.pi])
        yield leg, angle, rng.uniform(0.45, 0.85) * rng.choice([-1.0, 1.0])


def orthoglide_point(leg: int, angle: float, share: float, radius: float) -> np.ndarray:
    p = np.zeros(3)
    p[(leg + 1) % 3] = radius * np.cos(angle)
    p[(leg + 2) % 3] = radius * np.sin(angle)
    p[leg] = share * oracles.ORTHOGLIDE_LINK * min(abs(np.cos(angle)), abs(np.sin(angle)))
    return p


def test_orthoglide_leg_boundary() -> None:
    # Serial singularity of leg i: its link normal to its slider, D_i = 0, exactly on the
    # boundary (to rounding; the singular-root refinement closes it at the default
    # tolerance) and just inside it. The parallel wrench matrix stays regular there (the
    # link force is still a line, standing in for the undefined actuation wrench), so
    # det does not vanish: it is that of the link lines.
    analyzer = Analyzer(load(ORTHOGLIDE_FILE))
    klass = home_class(analyzer)
    L = oracles.ORTHOGLIDE_LINK
    rng = np.random.default_rng(52)
    boundary = [
        (*point, r) for point in orthoglide_boundary_points(rng, 4) for r in (1, 1 - 2e-15)
    ]
    for leg, angle, share, ratio in boundary:
        on = orthoglide_point(leg, angle, share, L * ratio)
        conditions = oracles.orthoglide_leg_condition(on)
        assert conditions[leg] <= 1e-7 and np.delete(conditions, leg).min() > 0.2
        triple = oracles.orthoglide_actuation_triple(on)
        assert abs(triple) > 0.1  # no parallel singularity nearby
        result = analyzer.at_task(xyz(on))
        info = describe(result)
        assert result.kind == "leg", info
        assert ORTHOGLIDE_LEGS[leg] in result.reason, info
        assert result.klass == klass, info
        assert result.det is not None, info
        assert abs(result.det) == pytest.approx(abs(triple), rel=1e-6), info
        assert carriage_displacements(result)[leg] == pytest.approx(
            oracles.orthoglide_carriages(on)[leg] + L + oracles.ORTHOGLIDE_OFFSET, abs=1e-6
        )
        off = [
            analyzer.at_task(xyz(orthoglide_point(leg, angle, share, L - d))) for d in DISTANCES
        ]
        for d, row in zip(DISTANCES, off, strict=True):
            assert row.kind == "none", describe(row)
            assert row.klass == klass, describe(row)
            p = orthoglide_point(leg, angle, share, L - d)
            expected = abs(oracles.orthoglide_actuation_triple(p))
            assert abs(row.conditions()["actuation"][1]) == pytest.approx(expected, rel=1e-6)
            # A fold: the link leaves the normal as √(2 d / L).
            assert oracles.orthoglide_leg_condition(p)[leg] == pytest.approx(
                np.sqrt(2 * d / L), rel=1e-2
            )


def test_orthoglide_parallel_singularity() -> None:
    # Links coplanar, det[t̂_x; t̂_y; t̂_z] = 0: on rays around −(1, 1, 1), where
    # det[[c, s, s], [s, c, s], [s, s, c]] = (c − s)² (c + 2 s) has a simple root.
    L = oracles.ORTHOGLIDE_LINK
    diagonal = oracles.orthoglide_singular_distance(-np.ones(3), 0.3)
    assert diagonal == pytest.approx(L / np.sqrt(2), rel=1e-12)  # c = −2 s: 6 s² = L²
    analyzer = Analyzer(load(ORTHOGLIDE_FILE))
    klass = home_class(analyzer)
    rng = np.random.default_rng(53)
    for _ in range(3):
        direction = oracles.unit(-np.ones(3) / np.sqrt(3) + 0.3 * rng.normal(size=3))
        s = oracles.orthoglide_singular_distance(direction, 0.3)
        on = s * direction
        assert np.min(oracles.orthoglide_leg_condition(on)) > 0.2
        assert_on_set(analyzer.at_task(xyz(on)), "actuation", klass, ["actuation"])
        off = [analyzer.at_task(xyz((s - d) * direction)) for d in DISTANCES]
        assert_off_set(off, klass, ["actuation"])


def test_orthoglide_batched_scan_across_its_parallel_singularity() -> None:
    """The batched scan of the overconstrained Orthoglide (its six constraint couples
    enter as an orthonormal basis of their span, jacobian.principal_rows on stacks) on
    rays crossing the parallel singular set at generic points, at the distances d off it
    and far from it: every row is the per-pose path's; |det| is the oracle's link
    triple |det[t̂_x; t̂_y; t̂_z]| (unit link forces, orthonormal couples) at every pose;
    det changes sign once along each ray, through the singular pose."""
    from gcasing.engine.scan import BatchEvaluator

    robot = load(ORTHOGLIDE_FILE)
    evaluator = BatchEvaluator(robot)
    assert evaluator.supported
    rng = np.random.default_rng(54)
    for _ in range(3):
        direction = oracles.unit(-np.ones(3) / np.sqrt(3) + 0.3 * rng.normal(size=3))
        s = oracles.orthoglide_singular_distance(direction, 0.3)
        distances = sorted(
            {*np.linspace(0.2 * s, 1.04 * s, 12), s, *(s - d for d in DISTANCES)}
            | {s + d for d in DISTANCES}
        )
        poses = [xyz(t * direction) for t in distances]
        rows = evaluator.evaluate_list(poses).rows()
        expected = list(Analyzer(robot).along(poses))
        assert [r.kind for r in rows] == [r.kind for r in expected]
        assert rows[distances.index(s)].kind == "actuation"
        signs = []
        for t, row, want in zip(distances, rows, expected, strict=True):
            assert row.status == "assembled" and want.det is not None, describe(want)
            assert row.det == pytest.approx(want.det, rel=1e-9, abs=1e-14)
            assert row.sigma_ratio == pytest.approx(want.sigma_ratio, rel=1e-9, abs=1e-14)
            triple = abs(oracles.orthoglide_actuation_triple(t * direction))
            assert abs(row.det) == pytest.approx(triple, rel=1e-6, abs=1e-12)
            if t != s:
                signs.append(np.sign(row.det))
        assert sum(a != b for a, b in itertools.pairwise(signs)) == 1
    # The batch vouched for the poses far from the set (the others went per pose).
    assert 0 < evaluator.fallbacks < 3 * 12


def test_orthoglide_boundary_through_the_command_line() -> None:
    on = orthoglide_point(0, np.radians(135), 0.8, oracles.ORTHOGLIDE_LINK * (1 - 2e-15))
    code, row = check_cli(ORTHOGLIDE_FILE, on, "--tolerance", "1e-6")
    assert (code, row["kind"]) == (1, "leg"), row


# --- walks: det changes sign only through zero ------------------------------------------

WALK_POSES = 36


def smooth_path(
    rng: np.random.Generator,
    robot: Robot,
    end: dict[str, float],
    wiggle: dict[str, float],
    start: dict[str, float] | None = None,
) -> list[dict[str, float]]:
    """From ``start`` (home) to ``end`` with two random sine modes of amplitude ``wiggle``."""
    start = {**robot.home_task(), **(start or {})}
    end = {**start, **end}
    s = np.linspace(0.0, 1.0, WALK_POSES)
    path = {}
    for name in robot.task:
        amplitude = wiggle.get(name, 0.0)
        modes = sum(c * np.sin((k + 1) * np.pi * s) for k, c in enumerate(rng.uniform(-1, 1, 2)))
        path[name] = start[name] + (end[name] - start[name]) * s + amplitude * modes / 2
    return [{name: float(path[name][k]) for name in robot.task} for k in range(WALK_POSES)]


def walk_for(
    name: str, robot: Robot, rng: np.random.Generator
) -> tuple[list[dict[str, float]], Callable[[dict[str, float]], float] | None, int | None]:
    """A path for robot ``name``, an oracle det along it (if any), the expected crossings."""
    if name == "3-upu":
        theta = rng.uniform(0, 2 * np.pi)
        start = {"x": 0.15 * np.cos(theta), "y": 0.15 * np.sin(theta), "z": 0.3}
        end = {"x": 0.45 * np.cos(theta + 0.3), "y": 0.45 * np.sin(theta + 0.3), "z": 0.4}
        path = smooth_path(rng, robot, end, {"x": 0.02, "y": 0.02, "z": 0.05}, start)

        a, b, _ = UPU_DESIGNS[0]

        def upu(task: dict[str, float]) -> float:
            p = [task["x"], task["y"], task["z"]]
            return oracles.upu_actuation_triple(a, b, p) * oracles.upu_constraint_triple(a, b, p)

        return path, upu, None
    if name == "3-rps":
        ((z, azimuth, tilt),) = rps_tilts(rng, 1)
        end = {"z": z, "rx": 1.2 * tilt * np.cos(azimuth), "ry": 1.2 * tilt * np.sin(azimuth)}
        path = smooth_path(rng, robot, end, {"z": 0.03, "rx": 0.05, "ry": 0.05})
        return path, lambda t: oracles.rps_det(t["z"], t["rx"], t["ry"]), None
    if name == "3-prs":
        azimuth = rng.uniform(0, 2 * np.pi)
        end = {"rx": 1.2 * np.cos(azimuth), "ry": 1.2 * np.sin(azimuth)}  # crosses near 1 rad
        return smooth_path(rng, robot, end, {"z": 0.02, "rx": 0.05, "ry": 0.05}), None, 1
    if name == "gough-stewart":
        end = {"x": 0.03, "y": -0.02, "z": 0.55, "rx": 0.05, "ry": -0.05, "rz": 2.2}
        wiggle = {"x": 0.02, "y": 0.02, "z": 0.03, "rx": 0.05, "ry": 0.05, "rz": 0.1}
        path = smooth_path(rng, robot, end, wiggle)
        return path, lambda t: oracles.gough_stewart_det([t[n] for n in POSE]), None
    if name == "orthoglide":
        direction = oracles.unit(-np.ones(3) / np.sqrt(3) + 0.2 * rng.normal(size=3))
        s = 1.15 * oracles.orthoglide_singular_distance(direction, 0.3)
        path = smooth_path(rng, robot, xyz(s * direction), {"x": 0.01, "y": 0.01, "z": 0.01})
        return path, lambda t: oracles.orthoglide_actuation_triple([t["x"], t["y"], t["z"]]), None
    if name == "mcgill-smg":
        # robots/mcgill-smg.yaml: Eq. (18) vanishes at x = 0.238774 (y = 0.3, z = 0.1).
        wiggle = {"y": 0.01, "z": 0.01, "rz": 0.05}
        return smooth_path(rng, robot, {"x": 0.3}, wiggle), None, 1
    if name == "verne":
        # robots/verne.yaml: Eq. (27) vanishes at y = 0.143 on x = 0.
        return smooth_path(rng, robot, {"y": 0.25}, {"x": 0.01, "z": 0.05}), None, 1
    if name == "delta-linear":
        end = {"x": 0.05, "y": -0.04, "z": 0.03}
        return smooth_path(rng, robot, end, {"x": 0.03, "y": 0.03, "z": 0.03}), None, None
    # solo12-stance: the body sways on its four feet (12 rows, no det).
    end = {"x": 0.02, "y": -0.01, "z": robot.home_task()["z"] - 0.02, "rz": 0.1}
    wiggle = {"x": 0.01, "y": 0.01, "z": 0.01, "rx": 0.05, "ry": 0.05, "rz": 0.05}
    return smooth_path(rng, robot, end, wiggle), None, None


def sign_changes(values: Sequence[float]) -> list[int]:
    """The ``k`` where ``values[k]`` and ``values[k + 1]`` have opposite signs."""
    signs = np.sign(np.asarray(values, dtype=float))
    return [k for k in range(len(values) - 1) if signs[k] * signs[k + 1] < 0]


def jumps(values: Sequence[float]) -> list[int]:
    """Sign changes of a sampled ``det`` that do not pass through zero.

    Where a smooth ``det`` crosses zero between samples ``k`` and ``k + 1``, the
    smaller of ``|det_k|``, ``|det_k+1|`` is at most one step, and steps vary little
    from one to the next: it is compared with twice the largest step among the two
    before and the two after that do not change sign themselves (the median of
    those over the walk if there are none). A row whose sign flipped alone
    (``det`` jumping by ``2 |det|``) fails this however smooth the rest is.
    """
    v = np.asarray(values, dtype=float)
    steps = np.abs(np.diff(v))
    changes = sign_changes(v)
    smooth = [j for j in range(len(steps)) if j not in changes]
    typical = float(np.median(steps[smooth])) if smooth else float("inf")
    out = []
    for k in changes:
        near = [steps[j] for j in (k - 2, k - 1, k + 1, k + 2) if j in smooth]
        reference = max(near) if near else typical
        if min(abs(v[k]), abs(v[k + 1])) > 2.0 * reference:
            out.append(k)
    return out


def test_jumps_tells_a_crossing_from_a_flipped_row() -> None:
    s = np.linspace(0.0, 1.0, 36)
    crossing = np.cos(2.0 * s) - 0.6  # one simple zero, at s = 0.46
    assert sign_changes(crossing) == [16] and jumps(crossing) == []
    flipped = crossing.copy()
    flipped[5] *= -1.0
    assert jumps(flipped) == [4, 5]
    tail = crossing.copy()
    tail[25:] *= -1.0  # an orientation lost from row 25 on
    assert jumps(tail) == [24]
    assert jumps(np.sin(20 * s)) == []  # fast but smooth


@pytest.mark.parametrize("path", ROBOT_FILES, ids=ROBOT_IDS)
def test_det_changes_sign_only_through_zero_along_a_walk(path: Path) -> None:
    robot = load(path)
    rng = np.random.default_rng(61)
    tasks, oracle, crossings = walk_for(path.stem, robot, rng)
    analyzer = Analyzer(robot)
    klass = home_class(analyzer)
    rows = list(analyzer.along(tasks))
    for row in rows:
        assert row.status == "assembled", describe(row)
        assert row.kind == "none", describe(row)  # the samples miss the sets themselves
        assert row.klass == klass, describe(row)
    dets = [row.det for row in rows]
    if robot.name.startswith("Solo"):
        assert all(det is None for det in dets)  # redundantly actuated: 12 rows
        return
    assert all(det is not None for det in dets)
    values = np.array(dets, dtype=float)
    assert jumps(values) == [], values.tolist()
    if oracle is not None:
        expected = sign_changes([oracle(task) for task in tasks])
        assert len(expected) >= 1  # the walk does cross the oracle's set
        assert sign_changes(values) == expected, values.tolist()
    if crossings is not None:
        assert len(sign_changes(values)) == crossings, values.tolist()
