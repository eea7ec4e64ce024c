"""Issue #24's acceptance: working and assembly modes, against independent oracles.

Three robots written for it (``tests/data/modes/``, each citing its geometry): a
spherical 3-RRR with coaxial motors, a general planar 3-RPR and a five-bar. Their
oracles (``tests/mode_oracles.py``, plain numpy, checked among themselves by
``tests/test_mode_oracles.py``) give, per working mode, the actuated joint values of a
pose, Chablat and Wenger's ``det A`` and ``B`` and the closed-form singular sets.

At seeded random *generic* poses (random angles and positions, no symmetric ones) and
in every working mode, gcasing must give the oracle's actuated joint values; its
verdict is singular exactly on the oracle's sets, and at a distance ``d`` off them it
is regular with the ``det`` and σ-ratio the oracle predicts (the normalised 6×6 of
``docs/conventions.md`` built from the oracle's lines: for the spherical robot and the
3-RPR the actuation rows are orthogonal to the constraint span, so its |det| is
gcasing's exactly; the five-bar's leg 1 transmits any force through B1, gcasing's line
among them is its own choice, so there only ∝ d is asserted); ``check`` and ``scan``
agree; every working mode of a pose is found and named; |det| of the coaxial spherical
robot does not depend on rz within a mode; and a grid line of the 3-RPR that crosses
an actuation singularity where a leg's length would change sign nearby reports the
crossing with the modes unchanged. The assembly mode is the oracle's sign of
det(−B⁻¹ A) against home's; the numeric solve keeps a declared mode as the closed forms
do; random generic geometries of the 3-RPR and of the coaxial spherical robot (link
angles per leg, platform axes anywhere, random reference elbows) are checked in every
mode as well.

Where the oracle and gcasing disagree (issue #24 findings, left failing on purpose):
the five-bar's det solved alone has the other sign than along a scan at some regular
poses (the canonical orientation of its 4-row constraint basis, against a fixed
frame, turns over where det(N Fᵀ) passes 0), and its leg 1's serial singularity (A1,
B1 and P aligned: leg 1's distal link is the platform, its chain never loses rank) is
judged regular.

Tolerances: ``AGREE`` = 1e-9 (gcasing closes loops to 1e-9 of the length scale at
worst, the oracles are exact to rounding; joint values, det and σ-ratio are Lipschitz
with constants of order 1 away from singularities); ``ON_SET`` = 1e-8 and ``SPREAD`` =
1.2 as in ``tests/test_singular_sets.py``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import load
from gcasing.model.robot import Robot
from gcasing.verdict.analysis import Analyzer, PoseResult
from tests import mode_oracles as mo
from tests.oracles import bisect, first_root
from tests.robotfiles import load_description, read_description

DATA = Path(__file__).resolve().parent / "data" / "modes"
AGREE = 1e-9
ON_SET = 1e-8
SPREAD = 1.2
DISTANCES = (1e-3, 1e-4, 1e-5)
SEED = 2026_12_25

runner = CliRunner()


# --- the robots and their oracles -------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One acceptance robot with its oracle, in task coordinates."""

    file: Path
    task: tuple[str, ...]
    actuated: tuple[str, ...]
    labels: tuple[str, str]
    reference_modes: mo.Modes
    angular: bool  # actuated joints are angles (compared mod 2π)
    sample: Callable[[np.random.Generator], np.ndarray]
    reachable: Callable[[np.ndarray, float], bool]  # with a relative margin
    actuators: Callable[[np.ndarray, mo.Modes], np.ndarray]
    det_a: Callable[[np.ndarray, mo.Modes], float]  # the oracle's det A (type 2), signed
    matrix: Callable[[np.ndarray, mo.Modes, float], np.ndarray] | None  # gcasing's 6×6

    @property
    def legs(self) -> tuple[str, ...]:
        return tuple(f"leg{i + 1}" for i in range(len(self.actuated)))

    def modes(self) -> list[mo.Modes]:
        return mo.all_modes(self.labels, len(self.actuated))

    def poses(self, count: int, seed: int = SEED, margin: float = 0.05) -> list[np.ndarray]:
        rng = np.random.default_rng(seed)
        out: list[np.ndarray] = []
        while len(out) < count:
            task = self.sample(rng)
            if self.reachable(task, margin):
                out.append(task)
        return out

    def named(self, task: Sequence[float] | np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.task, task, strict=True)}


def sph_rotation(task: np.ndarray) -> np.ndarray:
    return mo.rotation_zyx(*task)


SPHERICAL = Case(
    file=DATA / "spherical-3rrr.yaml",
    task=("rx", "ry", "rz"),
    actuated=("M1", "M2", "M3"),
    labels=mo.ELBOWS,
    reference_modes=mo.SPH_REFERENCE_MODES,
    angular=True,
    sample=lambda rng: rng.uniform(-0.6, 0.6, 3),
    reachable=lambda t, margin: mo.sph_reachable(sph_rotation(t), margin),
    actuators=lambda t, m: mo.sph_actuators(sph_rotation(t), m),
    det_a=lambda t, m: mo.sph_type2(sph_rotation(t), m),
    matrix=lambda t, m, _scale: mo.sph_matrix(sph_rotation(t), m),
)
PLANAR_3RPR = Case(
    file=DATA / "planar-3rpr.yaml",
    task=("x", "y", "rz"),
    actuated=("P1", "P2", "P3"),
    labels=mo.LENGTHS,
    reference_modes=mo.RPR_REFERENCE_MODES,
    angular=False,
    sample=lambda rng: mo.RPR_HOME + rng.uniform([-0.1, -0.1, -0.6], [0.1, 0.1, 0.6]),
    reachable=lambda t, margin: True,
    actuators=mo.rpr_actuators,
    det_a=lambda t, m: float(np.linalg.det(mo.rpr_jacobians(t, m)[0])),
    matrix=mo.rpr_matrix,
)
FIVE_BAR = Case(
    file=DATA / "five-bar.yaml",
    task=("x", "y"),
    actuated=("M1", "M2"),
    labels=mo.ELBOWS,
    reference_modes=mo.FB_REFERENCE_MODES,
    angular=True,
    sample=lambda rng: mo.FB_HOME + rng.uniform(-0.12, 0.12, 2),
    reachable=mo.fb_reachable,
    actuators=mo.fb_actuators,
    det_a=lambda t, m: float(np.linalg.det(mo.fb_jacobians(t, m)[0])),
    matrix=None,
)
CASES = [SPHERICAL, PLANAR_3RPR, FIVE_BAR]
IDS = [case.file.stem for case in CASES]


def robot_in(case: Case, modes: mo.Modes | None = None) -> Robot:
    """The case's robot, each leg declaring its working mode ``modes`` (YAML ``mode``)."""
    if modes is None:
        return load(case.file)
    data = read_description(case.file)
    for leg, label in zip(data["legs"], modes, strict=True):
        leg["mode"] = label
    return load_description(data, case.file)


def home_of(case: Case) -> np.ndarray:
    robot = load(case.file)
    return np.array([robot.home_task()[n] for n in case.task])


def actuated_values(case: Case, result: PoseResult) -> np.ndarray:
    assert result.assembly is not None
    return np.array([result.assembly.joint_values[name][0] for name in case.actuated])


def assert_same_actuators(case: Case, got: np.ndarray, want: np.ndarray, info: Any) -> None:
    gap = mo.wrap(got - want) if case.angular else got - want
    assert np.max(np.abs(gap)) <= AGREE, (info, got, want)


def describe(result: PoseResult) -> str:
    pose = None if result.assembly is None else result.assembly.pose.tolist()
    return (
        f"task {result.task}: status {result.status}, kind {result.kind!r}, det {result.det!r}, "
        f"sigma ratio {result.sigma_ratio!r}, pose {pose}, reason {result.reason!r}"
    )


def assert_oracle_verdict(
    case: Case, result: PoseResult, task: np.ndarray, modes: mo.Modes, scale: float
) -> None:
    """Regular, with the oracle's |det| and σ-ratio (where its matrix is gcasing's)."""
    info = describe(result)
    assert result.status == "assembled" and result.kind == "none", info
    assert result.det is not None and result.sigma_ratio is not None, info
    if case.matrix is not None:
        matrix = case.matrix(task, modes, scale)
        assert abs(result.det) == pytest.approx(abs(np.linalg.det(matrix)), abs=AGREE), info
        assert result.sigma_ratio == pytest.approx(mo.sigma_ratio(matrix), abs=AGREE), info
    else:
        assert np.sign(result.det) != 0, info


# --- loading ----------------------------------------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_each_robot_loads_and_assembles_at_home(case: Case) -> None:
    robot = load(case.file)
    assert robot.source and tuple(robot.task) == case.task
    for closed_form in (False, True):
        home = Kinematics(robot, closed_form=closed_form).assemble(robot.home_task())
        assert home.ok, home.message
        assert home.residual <= 1e-12 * robot.length_scale
        assert np.allclose([home.joint_values[n][0] for n in case.actuated], 0.0, atol=1e-12)
    # The oracle's reference configuration is the file's: every actuator at 0.
    home_task = np.array([robot.home_task()[n] for n in case.task])
    assert np.allclose(case.actuators(home_task, case.reference_modes), 0.0, atol=1e-12)


# --- the reference working mode: generic poses ------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_reference_mode_matches_the_oracle_at_generic_poses(case: Case) -> None:
    """Each pose solved alone from the reference: the oracle's actuated values in the
    reference working mode, and its |det| and σ-ratio."""
    robot = load(case.file)
    analyzer = Analyzer(robot)
    for task in case.poses(12):
        result = analyzer.at_task(case.named(task))
        assert result.status == "assembled", describe(result)
        want = case.actuators(task, case.reference_modes)
        assert_same_actuators(case, actuated_values(case, result), want, describe(result))
        assert_oracle_verdict(case, result, task, case.reference_modes, robot.length_scale)


@pytest.mark.parametrize("case", [SPHERICAL, FIVE_BAR], ids=["spherical-3rrr", "five-bar"])
def test_unreachable_exactly_where_the_oracle_has_no_solution(case: Case) -> None:
    """A pose no leg mode reaches (the spherical legs' |cos δ| > 1, the five-bar's circles
    apart) is unreachable; a pose inside is assembled."""
    robot = load(case.file)
    analyzer = Analyzer(robot)
    rng = np.random.default_rng(SEED + 1)
    home = home_of(case)
    outside = inside = 0
    while outside < 4 or inside < 4:
        task = home + 2.5 * (case.sample(rng) - home)  # 2.5 times as far from home
        if case.reachable(task, 0.02) and inside < 4:
            inside += 1
            assert analyzer.at_task(case.named(task)).status == "assembled"
        elif not case.reachable(task, -0.02) and outside < 4:
            outside += 1
            result = analyzer.at_task(case.named(task))
            assert result.status == "unreachable", describe(result)


def test_spherical_abs_det_does_not_depend_on_rz_in_the_reference_mode() -> None:
    analyzer = Analyzer(load(SPHERICAL.file))
    rng = np.random.default_rng(SEED + 2)
    for rx, ry, _ in SPHERICAL.poses(4, seed=SEED + 2):
        dets = []
        for rz in rng.uniform(-1.2, 1.2, 4):
            result = analyzer.at_task({"rx": rx, "ry": ry, "rz": float(rz)})
            task = np.array([rx, ry, rz])
            want = SPHERICAL.actuators(task, SPHERICAL.reference_modes)
            assert_same_actuators(SPHERICAL, actuated_values(SPHERICAL, result), want, rz)
            assert result.det is not None
            dets.append(abs(result.det))
        assert max(dets) - min(dets) <= AGREE, dets


# --- singular sets ----------------------------------------------------------------------


def singular_points(case: Case, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Generic points on the type-2 set of the reference mode, each reached by a segment
    from a generic pose that every mode reaches all along (walked in steps of 1/200 of
    its reach to the first sign change of det A, then bisected); with the segment's unit
    direction."""
    rng = np.random.default_rng(seed)
    reach = 2.0 if case is SPHERICAL else (0.5 if case is PLANAR_3RPR else 0.2)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < count:
        (start,) = case.poses(1, seed=int(rng.integers(1 << 30)))
        direction = mo.unit(rng.normal(size=len(case.task)))

        def det(t: float, start: np.ndarray = start, direction: np.ndarray = direction) -> float:
            return case.det_a(start + t * direction, case.reference_modes)

        before = det(0.0)
        for t in np.linspace(0.0, reach, 201)[1:]:
            if not case.reachable(start + (t + 2 * DISTANCES[0]) * direction, 0.01):
                break
            if det(t) * before < 0:
                root = bisect(det, float(t - reach / 200), float(t))
                out.append((start + root * direction, direction))
                break
    return out


@pytest.mark.parametrize("case", [SPHERICAL, PLANAR_3RPR, FIVE_BAR], ids=IDS)
def test_actuation_singular_exactly_where_det_a_vanishes(case: Case) -> None:
    """On the oracle's type-2 set gcasing says ``actuation`` with det ≈ 0; a distance d
    back along the segment it is regular with the oracle's det and σ-ratio (∝ d)."""
    robot = load(case.file)
    analyzer = Analyzer(robot)
    for point, direction in singular_points(case, 3, SEED + 3):
        on = analyzer.at_task(case.named(point))
        assert on.status == "assembled", describe(on)
        assert_same_actuators(
            case, actuated_values(case, on), case.actuators(point, case.reference_modes), on.task
        )
        assert on.kind == "actuation", describe(on)
        assert on.det is not None and abs(on.det) <= ON_SET, describe(on)
        sigmas, dets = [], []
        for d in DISTANCES:
            task = point - d * direction
            off = analyzer.at_task(case.named(task))
            assert_oracle_verdict(case, off, task, case.reference_modes, robot.length_scale)
            assert off.det is not None and off.sigma_ratio is not None
            sigmas.append(off.sigma_ratio)
            dets.append(abs(off.det))
        for values in (sigmas, dets):
            ratios = np.array(values) / np.array(DISTANCES)
            assert ratios.max() <= SPREAD * ratios.min(), (values, describe(on))


def test_rpr_leg_singular_where_a_leg_length_vanishes() -> None:
    """B_i on A_i (s_i = 0, the zero of the oracle's B_ii): a leg singularity; a distance
    d away the pose is regular with the oracle's det (B_ii = −s_i ∝ d, det A is not)."""
    robot = load(PLANAR_3RPR.file)
    analyzer = Analyzer(robot)
    rng = np.random.default_rng(SEED + 4)
    for leg in range(3):
        phi = float(rng.uniform(-0.5, 0.5)) + mo.RPR_HOME[2]
        point = np.r_[mo.RPR_BASE[leg] - mo.RPR_PLATFORM[leg] @ mo.rot2(phi).T, phi]
        direction = np.r_[mo.unit(rng.normal(size=2)), 0.0]
        on = analyzer.at_task(PLANAR_3RPR.named(point))
        assert on.kind == "leg", describe(on)
        assert f"leg{leg + 1}" in on.reason, describe(on)
        for d in DISTANCES:
            task = point + d * direction
            _, B = mo.rpr_jacobians(task, mo.RPR_REFERENCE_MODES)
            assert abs(B[leg, leg]) == pytest.approx(d, rel=1e-9)
            off = analyzer.at_task(PLANAR_3RPR.named(task))
            got = actuated_values(PLANAR_3RPR, off)
            modes = tuple(
                "length+" if g + r > 0 else "length-"
                for g, r in zip(got, mo.RPR_LENGTH_REF, strict=True)
            )
            assert_same_actuators(PLANAR_3RPR, got, mo.rpr_actuators(task, modes), describe(off))
            assert_oracle_verdict(PLANAR_3RPR, off, task, modes, robot.length_scale)


# --- check and scan ---------------------------------------------------------------------


def cli_json(*args: str) -> tuple[int, dict[str, Any]]:
    result = runner.invoke(app, [*args, "--format", "json"])
    assert result.exit_code in (0, 1), (result.exit_code, result.stdout, result.stderr)
    return result.exit_code, json.loads(result.stdout)


def pose_arg(case: Case, task: Sequence[float] | np.ndarray) -> list[str]:
    return ["--pose", ",".join(repr(float(v)) for v in task)]


def grid(case: Case, centre: np.ndarray, half: float, count: int) -> list[str]:
    """``--range`` options of a 2-D grid of ``count`` × ``count`` about ``centre``."""
    args = []
    for name, value in list(zip(case.task, centre, strict=True))[:2]:
        args += ["--range", f"{float(value - half)!r}:{float(value + half)!r}:{count}"]
        args[-1] = f"{name}={args[-1]}"
    return args


def grid_centre(case: Case, half: float, seed: int) -> np.ndarray:
    """A generic pose whose grid of half-width ``half`` every leg reaches."""
    rng = np.random.default_rng(seed)
    while True:
        (centre,) = case.poses(1, seed=int(rng.integers(1 << 30)))
        corners = np.array(np.meshgrid(*[[-half, 0.0, half]] * 2)).reshape(2, -1).T
        if all(
            case.reachable(centre + np.r_[c, np.zeros(len(case.task) - 2)], 0.05) for c in corners
        ):
            return centre


def solved_alone(robot: Robot, case: Case, tasks: Sequence[Sequence[float]]) -> list[PoseResult]:
    """Each pose solved alone, as ``check --pose`` of that one pose solves it (no
    previous pose to continue from or to orient det by)."""
    analyzer = Analyzer(robot)
    return [analyzer.at_task(case.named(task)) for task in tasks]


def assert_scan_row_is_the_pose_alone(row: dict[str, Any], alone: PoseResult, info: Any) -> None:
    assert row["status"] == alone.status, (info, row, describe(alone))
    if alone.status != "assembled":
        return
    assert row["kind"] == alone.kind, (info, row, describe(alone))
    assert row["modes"] == alone.modes, (info, row, describe(alone))
    assert row["assembly"] == alone.assembly_mode, (info, row, describe(alone))
    assert alone.det is not None and alone.sigma_ratio is not None
    # A scan orients det to follow its walk, a pose alone canonically (docs/conventions.md,
    # "Continuity"): the size agrees; the assembly mode above is the sign that means
    # something (det dq_a/dtask against the reference pose's).
    assert abs(row["det"]) == pytest.approx(abs(alone.det), abs=AGREE), (info, row)
    assert row["sigma_ratio"] == pytest.approx(alone.sigma_ratio, abs=AGREE), (info, row)


WIDE_GRIDS = {  # a 6 × 6 grid over much of each robot's workspace (the third coordinate fixed)
    "spherical-3rrr": [
        "--range",
        "rx=-0.6:0.6:6",
        "--range",
        "ry=-0.6:0.6:6",
        "--range",
        "rz=0.37:0.37:1",
    ],
    "planar-3rpr": [
        "--range",
        "x=0.12:0.32:6",
        "--range",
        "y=0.07:0.27:6",
        "--range",
        "rz=0.1:0.1:1",
    ],
    "five-bar": ["--range", "x=-0.02:0.22:6", "--range", "y=0.18:0.42:6"],
}


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_check_and_scan_agree_in_the_reference_mode(case: Case) -> None:
    """A batched scan's rows over much of the workspace and each pose solved alone (as
    ``check --pose`` of it; the CLI's own for two of them): the same status, verdict,
    modes, det and σ-ratio to 1e-9; and the oracle's |det| where its matrix is gcasing's."""
    robot = load(case.file)
    _, scan = cli_json("scan", str(case.file), *WIDE_GRIDS[case.file.stem])
    rows = scan["results"]
    assert len(rows) == 36
    tasks = [[row["task"][n] for n in case.task] for row in rows]
    alone = solved_alone(robot, case, tasks)
    assert sum(r.status == "assembled" for r in alone) >= 24
    for row, result, task in zip(rows, alone, tasks, strict=True):
        assert_scan_row_is_the_pose_alone(row, result, task)
        if case.matrix is not None and result.kind == "none":
            matrix = case.matrix(np.array(task), case.reference_modes, robot.length_scale)
            assert abs(row["det"]) == pytest.approx(abs(np.linalg.det(matrix)), abs=AGREE)
    for k in (0, len(rows) - 1):
        _, checked = cli_json("check", str(case.file), *pose_arg(case, tasks[k]))
        (record,) = checked["results"]
        assert record["status"] == alone[k].status
        assert record["det"] == alone[k].det and record["sigma_ratio"] == alone[k].sigma_ratio


# --- a grid line across an actuation singularity, a leg's length sign flipping near -----


def rpr_crossing_line() -> tuple[float, float, np.ndarray]:
    """A line ``y = y0`` at ``rz = phi`` along which B1 passes A1 at 1e-4 (in length+ its
    length comes within 1e-4 of 0 and its line sweeps nearly 180°, through the meet of
    the other two: det A = 0), and 11 x values along it, 4 mm apart, the crossing in the
    middle step (the 6th), where det in length+ changes sign and would not if leg 1 went
    to length−."""
    phi = float(mo.RPR_HOME[2] + 0.17)
    offset = mo.RPR_PLATFORM[0] @ mo.rot2(phi).T  # B1 − p
    y0 = float(mo.RPR_BASE[0, 1] - offset[1] + 1e-4)
    x_pass = float(mo.RPR_BASE[0, 0] - offset[0])  # where B1 is nearest A1
    xs = x_pass + 0.004 * (np.arange(11) - 5) + 0.0005

    def det(x: float) -> float:
        return PLANAR_3RPR.det_a(np.array([x, y0, phi]), mo.RPR_REFERENCE_MODES)

    root = first_root(det, float(xs[4]), float(xs[6]), 2001)
    assert xs[4] < root < xs[5], (root, xs)
    return y0, phi, xs


def test_rpr_grid_line_reports_the_crossing_with_the_modes_unchanged() -> None:
    y0, phi, xs = rpr_crossing_line()
    tasks = [np.array([x, y0, phi]) for x in xs]
    normalised = [
        np.linalg.det(mo.rpr_matrix(t, mo.RPR_REFERENCE_MODES, mo.RPR_LENGTH_SCALE)) for t in tasks
    ]
    flipped = [
        np.linalg.det(mo.rpr_matrix(t, ("length-", "length+", "length+"), mo.RPR_LENGTH_SCALE))
        for t in tasks
    ]
    lengths = [mo.rpr_lengths(t, mo.RPR_REFERENCE_MODES)[0] for t in tasks]
    # The oracle's picture: one sign change of det in length+ between two grid poses,
    # leg 1's length within one step of 0 there; a walk that flipped leg 1 at that step
    # would see no sign change.
    changes = [k for k in range(len(xs) - 1) if normalised[k] * normalised[k + 1] < 0]
    assert len(changes) == 1, normalised
    (k,) = changes
    assert min(lengths[k], lengths[k + 1]) < 0.005
    assert normalised[k] * flipped[k + 1] > 0
    # gcasing's scan along the line.
    ranges = [
        "--range",
        f"x={float(xs[0])!r}:{float(xs[-1])!r}:{len(xs)}",
        "--range",
        f"y={y0!r}:{y0!r}:1",
        "--range",
        f"rz={phi!r}:{phi!r}:1",
    ]
    _, scan = cli_json("scan", str(PLANAR_3RPR.file), *ranges)
    rows = scan["results"]
    assert [row["task"]["x"] for row in rows] == pytest.approx(list(xs), abs=1e-12)
    dets = [row["det"] for row in rows]
    for row, want in zip(rows, normalised, strict=True):
        assert row["status"] == "assembled", row
        assert abs(row["det"]) == pytest.approx(abs(want), abs=AGREE), row
    assert dets[k] * dets[k + 1] < 0, dets  # the crossing is there (the map's det = 0 line)
    reference = dict(zip(PLANAR_3RPR.legs, mo.RPR_REFERENCE_MODES, strict=True))
    assert all(row["modes"] == reference for row in rows), [row["modes"] for row in rows]
    summary = scan["summary"]
    assert summary["mode_changes"] == 0, summary
    # The scan's own report of the crossing: one pair, these two poses, an actuation
    # singularity (the reference and the other assembly mode either side).
    assert summary["crossings"] == 1 and summary["assembly_changes"] == 1, summary
    (crossed,) = summary["crossed"]
    assert crossed["from"]["x"] == pytest.approx(xs[k]), crossed
    assert crossed["to"]["x"] == pytest.approx(xs[k + 1]), crossed
    assert rows[k]["assembly"] != rows[k + 1]["assembly"], (rows[k], rows[k + 1])
    signs = [np.sign(d) * np.sign(w) for d, w in zip(dets, normalised, strict=True)]
    assert len(set(signs)) == 1, signs  # gcasing's det follows the oracle's length+ det


# --- every working mode -----------------------------------------------------------------


def aspect(case: Case, task: np.ndarray, modes: mo.Modes) -> float:
    """The oracle's sign of det(∂q_a/∂task) = det(−B⁻¹ A) (the spherical task's ZYX rates
    map to ω by a matrix of determinant cos ry > 0): which assembly mode."""
    if case is SPHERICAL:
        A, B = mo.sph_jacobians(sph_rotation(task), modes)
    elif case is PLANAR_3RPR:
        A, B = mo.rpr_jacobians(task, modes)
    else:
        A, B = mo.fb_jacobians(task, modes)
    return float(np.sign(np.linalg.det(-np.linalg.solve(B, A))))


def oracle_assembly(case: Case, task: np.ndarray, modes: mo.Modes) -> str:
    """``reference`` where the pose is in the reference pose's aspect of its working mode."""
    same = aspect(case, task, modes) == aspect(case, home_of(case), modes)
    return "reference" if same else "other"


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_reference_modes_are_the_oracle_s(case: Case) -> None:
    kinematics = Kinematics(load(case.file))
    assert kinematics.legs is not None
    assert kinematics.legs.mode_names() == case.reference_modes
    assert kinematics.declared_modes == case.reference_modes
    for solver in kinematics.legs.solvers:
        assert set(solver.modes) == set(case.labels)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_every_working_mode_matches_the_oracle(case: Case) -> None:
    """Each leg declaring its mode (YAML ``mode``): the oracle's actuated values, modes
    named, |det| and σ-ratio, and the assembly mode (the oracle's aspect sign)."""
    tasks = case.poses(4, seed=SEED + 6)
    for modes in case.modes():
        robot = robot_in(case, modes)
        analyzer = Analyzer(robot)
        for task in tasks:
            result = analyzer.at_task(case.named(task))
            info = (modes, describe(result))
            assert result.status == "assembled", info
            assert result.modes == dict(zip(case.legs, modes, strict=True)), info
            assert result.assembly is not None
            assert result.assembly.modes == modes, info
            assert_same_actuators(
                case, actuated_values(case, result), case.actuators(task, modes), info
            )
            if result.kind == "none":
                assert_oracle_verdict(case, result, task, modes, robot.length_scale)
            assert result.assembly_mode == oracle_assembly(case, task, modes), info


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_closed_form_solve_gives_every_mode(case: Case) -> None:
    """``ClosedForm.solve(pose, start, modes=...)`` in each mode, one stack: the oracle's
    actuated values; ``identify`` names the mode back."""
    kinematics = Kinematics(load(case.file))
    forms = kinematics.legs
    assert forms is not None
    tasks = case.poses(3, seed=SEED + 7)
    combos = case.modes()
    poses = np.zeros((len(tasks) * len(combos), 6))
    index = np.zeros((len(poses), len(case.legs)), dtype=np.intp)
    columns = [list(("x", "y", "z", "rx", "ry", "rz")).index(n) for n in case.task]
    for k, (task, modes) in enumerate((t, m) for t in tasks for m in combos):
        poses[k] = kinematics.robot.home
        poses[k, columns] = task
        index[k] = [solver.modes.index(m) for solver, m in zip(forms.solvers, modes, strict=True)]
    poses = forms.task_pose(poses)
    start = np.tile(kinematics.reference_q(), (len(poses), 1))
    q, solved, ok, settled = forms.solve(poses, start, modes=index)
    assert np.all(ok) and np.all(settled)
    found, gap = forms.identify(solved, q)
    assert np.array_equal(found, index) and np.all(gap <= 1e-9)
    for k, (task, modes) in enumerate((t, m) for t in tasks for m in combos):
        values = kinematics.joint_values(q[k])
        got = np.array([values[n][0] for n in case.actuated])
        assert_same_actuators(case, got, case.actuators(task, modes), (task, modes))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_check_all_modes_finds_and_names_every_mode(case: Case) -> None:
    """``check --all-modes`` at generic poses: one record per working mode, every mode
    once, the robot's own first, each with the oracle's det and σ (``--mode`` of that
    mode gives the same record)."""
    tasks = case.poses(2, seed=SEED + 8)
    scale = load(case.file).length_scale
    _, document = cli_json(
        "check", str(case.file), "--all-modes", *[a for t in tasks for a in pose_arg(case, t)]
    )
    rows = document["results"]
    combos = case.modes()
    assert len(rows) == len(tasks) * len(combos)
    for k, task in enumerate(tasks):
        block = rows[k * len(combos) : (k + 1) * len(combos)]
        named = [tuple(row["modes"][leg] for leg in case.legs) for row in block]
        assert named[0] == case.reference_modes
        assert sorted(named) == sorted(combos)
        for row, modes in zip(block, named, strict=True):
            assert row["status"] == "assembled", row
            assert row["task"] == pytest.approx(case.named(task)), row
            assert row["assembly"] == oracle_assembly(case, task, modes), (modes, row)
            if case.matrix is not None and row["kind"] == "none":
                matrix = case.matrix(task, modes, scale)
                assert abs(row["det"]) == pytest.approx(abs(np.linalg.det(matrix)), abs=AGREE)
                assert row["sigma_ratio"] == pytest.approx(mo.sigma_ratio(matrix), abs=AGREE)
        # --mode of one of them: the same record.
        modes = named[-1]
        asked = [
            a for leg, m in zip(case.legs, modes, strict=True) for a in ("--mode", f"{leg}={m}")
        ]
        _, alone = cli_json("check", str(case.file), *asked, *pose_arg(case, task))
        (row,) = alone["results"]
        assert row["modes"] == block[-1]["modes"]
        assert row["det"] == pytest.approx(block[-1]["det"], abs=AGREE)
        assert row["sigma_ratio"] == pytest.approx(block[-1]["sigma_ratio"], abs=AGREE)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_check_and_scan_agree_in_every_mode(case: Case, tmp_path: Path) -> None:
    """In each working mode (``--mode`` for every leg), a scan over much of the workspace
    and each of its poses solved alone in that mode: the same status, verdict, det and
    σ-ratio to 1e-9, the mode asked named on every assembled row (JSON ``modes``, CSV
    ``modes``), no mode change counted, and the oracle's assembly mode."""
    for modes in case.modes():
        asked = [
            a for leg, m in zip(case.legs, modes, strict=True) for a in ("--mode", f"{leg}={m}")
        ]
        robot = robot_in(case, modes)
        out = tmp_path / f"{'_'.join(modes)}.csv"
        _, scan = cli_json(
            "scan", str(case.file), *asked, *WIDE_GRIDS[case.file.stem], "--out", str(out)
        )
        rows = scan["results"]
        assert scan["summary"]["mode_changes"] == 0, (modes, scan["summary"])
        tasks = [[row["task"][n] for n in case.task] for row in rows]
        named = dict(zip(case.legs, modes, strict=True))
        for row, alone, task in zip(rows, solved_alone(robot, case, tasks), tasks, strict=True):
            assert_scan_row_is_the_pose_alone(row, alone, modes)
            if alone.status != "assembled":
                continue
            assert row["modes"] == named, (modes, row)
            if alone.kind == "none":
                want = oracle_assembly(case, np.array(task), modes)
                assert row["assembly"] == alone.assembly_mode == want, (modes, row)
            if case.matrix is not None and alone.kind == "none":
                matrix = case.matrix(np.array(task), modes, robot.length_scale)
                assert abs(row["det"]) == pytest.approx(abs(np.linalg.det(matrix)), abs=AGREE)
        header, *lines = out.read_text().splitlines()
        columns = header.split(",")
        want = ";".join(f"{leg}={m}" for leg, m in zip(case.legs, modes, strict=True))
        assert len(lines) == len(rows)
        for line, row in zip(lines, rows, strict=True):
            fields = dict(zip(columns, line.split(","), strict=True))
            if row["status"] == "assembled":
                assert fields["modes"] == want, (want, line)


def test_spherical_abs_det_does_not_depend_on_rz_in_any_mode() -> None:
    rng = np.random.default_rng(SEED + 10)
    tasks = SPHERICAL.poses(2, seed=SEED + 10)
    for modes in SPHERICAL.modes():
        analyzer = Analyzer(robot_in(SPHERICAL, modes))
        for rx, ry, _ in tasks:
            dets = []
            for rz in rng.uniform(-np.pi, np.pi, 3):
                result = analyzer.at_task({"rx": rx, "ry": ry, "rz": float(rz)})
                assert result.modes == dict(zip(SPHERICAL.legs, modes, strict=True))
                assert result.det is not None, describe(result)
                dets.append(abs(result.det))
            assert max(dets) - min(dets) <= AGREE, (modes, dets)
            want = abs(SPHERICAL.det_a(np.array([rx, ry, 0.0]), modes))
            assert dets[0] == pytest.approx(want, abs=AGREE)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_assembly_mode_changes_across_an_actuation_singularity(case: Case) -> None:
    """Either side of the oracle's type-2 set, in the reference working mode: gcasing's
    ``assembly`` is the oracle's (the sign of det(−B⁻¹ A) against home's), and differs
    between the two sides."""
    analyzer = Analyzer(load(case.file))
    for point, direction in singular_points(case, 2, SEED + 11):
        sides = []
        for d in (-0.01, 0.01):
            task = point + d * direction
            result = analyzer.at_task(case.named(task))
            assert result.modes == dict(zip(case.legs, case.reference_modes, strict=True))
            want = oracle_assembly(case, task, case.reference_modes)
            assert result.assembly_mode == want, (d, describe(result))
            sides.append(want)
        assert sides[0] != sides[1]


def test_five_bar_both_assembly_modes_of_the_motors() -> None:
    """The two end points of generic motor angles (the oracle's forward kinematics): each,
    solved in its own working modes, gives the motors back and gcasing's assembly is the
    oracle's; ``check --actuators`` reaches one of the two."""
    rng = np.random.default_rng(SEED + 12)
    seen = set()
    for _ in range(4):
        motors = rng.uniform(-0.3, 0.3, 2)
        ends = mo.fb_forward(motors)
        assert len(ends) == 2
        for point in ends.values():
            modes = mo.fb_mode_of(point, motors)
            result = Analyzer(robot_in(FIVE_BAR, modes)).at_task(FIVE_BAR.named(point))
            assert result.status == "assembled", describe(result)
            assert_same_actuators(FIVE_BAR, actuated_values(FIVE_BAR, result), motors, modes)
            want = oracle_assembly(FIVE_BAR, point, modes)
            assert result.assembly_mode == want, (modes, describe(result))
            seen.add(want)
        reached = Analyzer(load(FIVE_BAR.file)).at_actuators(
            {"M1": float(motors[0]), "M2": float(motors[1])}
        )
        assert reached.assembly is not None
        p = reached.assembly.pose[:2]
        assert min(np.linalg.norm(p - e) for e in ends.values()) <= AGREE
    assert seen == {"reference", "other"}


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_numeric_solve_keeps_the_declared_mode(case: Case) -> None:
    """Without the closed forms (``closed_form=False``, the numeric solve they are tested
    against), each leg is solved in its declared working mode at poses every mode
    reaches: the oracle's actuated values, the modes named, no note."""
    tasks = case.poses(3, seed=SEED + 13)
    for modes in case.modes():
        kinematics = Kinematics(robot_in(case, modes), closed_form=False)
        for task in tasks:
            assembly = kinematics.assemble(case.named(task))
            info = (modes, task, assembly.status, assembly.modes, assembly.message)
            assert assembly.ok and not assembly.working_mode, info
            assert assembly.modes == modes, info
            got = np.array([assembly.joint_values[n][0] for n in case.actuated])
            assert_same_actuators(case, got, case.actuators(task, modes), info)


def fold_points(
    case: Case, count: int, seed: int, leg: int | None = None
) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """Generic points where a leg reaches no farther (its two modes meet: the zero of the
    oracle's B entry, ``det[u, v, w] = 0`` or A, B, P aligned), bisected to the last bit
    on the reachable side along a segment from a generic pose; with the segment's unit
    direction and the leg (only ``leg``'s boundary when given)."""
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray, int]] = []

    def excess(task: np.ndarray) -> np.ndarray:
        if case is SPHERICAL:
            return np.asarray(np.abs(mo.sph_cosines(sph_rotation(task))) - 1.0)
        return np.asarray(-mo.fb_discriminants(task) / mo.FB_PROXIMAL**2)

    while len(out) < count:
        (start,) = case.poses(1, seed=int(rng.integers(1 << 30)))
        direction = mo.unit(rng.normal(size=len(case.task)))
        reach = 2.0 if case is SPHERICAL else 0.3
        ts = np.linspace(0.0, reach, 201)
        outside = [k for k, t in enumerate(ts) if np.max(excess(start + t * direction)) > 0]
        if not outside:
            continue
        k = outside[0]

        def edge(t: float, start: np.ndarray = start, direction: np.ndarray = direction) -> float:
            return float(np.max(excess(start + t * direction)))

        t = bisect(edge, float(ts[k - 1]), float(ts[k]))
        if edge(t) > 0:
            t = float(np.nextafter(t, 0.0))
        limit = int(np.argmax(excess(start + t * direction)))
        if leg is None or limit == leg:
            out.append((start + t * direction, direction, limit))
    return out


@pytest.mark.parametrize(
    ("case", "leg"),
    [(SPHERICAL, None), (FIVE_BAR, 0), (FIVE_BAR, 1)],
    ids=["spherical-3rrr", "five-bar-leg1", "five-bar-leg2"],
)
def test_leg_singular_where_a_leg_reaches_no_farther(case: Case, leg: int | None) -> None:
    """On the boundary of a leg's reach (its serial singularity, where its B entry and the
    difference of its two modes vanish) gcasing says ``leg``, naming it; a distance d
    inside it is regular with the oracle's actuated values (and |det|, σ where the
    oracle's matrix is gcasing's), the B entry ∝ √d (a fold); d outside, unreachable."""
    robot = load(case.file)
    analyzer = Analyzer(robot)
    # On the boundary to rounding of the leg's discriminant (~1e-17) the leg is √1e-17
    # ≈ 3e-9 off its singular configuration, above the default rank tolerance 1e-9: the
    # pose on it is judged with tol = 1e-6 (as tests/test_singular_sets.py does the
    # Orthoglide's boundary), the oracle's entry there being below 1e-7.
    loose = Analyzer(robot, tol=1e-6)
    for point, direction, limit in fold_points(case, 3, SEED + 14, leg):
        if case is SPHERICAL:
            entry = mo.sph_serial(sph_rotation(point), case.reference_modes)[limit]
        else:
            entry = mo.fb_serial(point, case.reference_modes)[limit]
        assert abs(entry) <= 1e-7, entry
        on = loose.at_task(case.named(point))
        assert on.status == "assembled" and on.kind == "leg", describe(on)
        assert f"chain leg{limit + 1}/" in on.reason, (limit, describe(on))
        entries = []
        for d in (1e-10, 1e-8, 1e-6):
            task = point - d * direction
            inside = analyzer.at_task(case.named(task))
            assert_same_actuators(
                case,
                actuated_values(case, inside),
                case.actuators(task, case.reference_modes),
                describe(inside),
            )
            assert_oracle_verdict(case, inside, task, case.reference_modes, robot.length_scale)
            if case is SPHERICAL:
                entries.append(mo.sph_serial(sph_rotation(task), case.reference_modes)[limit])
            else:
                entries.append(mo.fb_serial(task, case.reference_modes)[limit])
            outside = analyzer.at_task(case.named(point + d * direction))
            assert outside.status == "unreachable", describe(outside)
        ratios = np.array(entries) ** 2 / np.array([1e-10, 1e-8, 1e-6])
        assert ratios.max() <= SPREAD * ratios.min(), entries


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_explain_states_the_modes(case: Case) -> None:
    """``explain`` with one leg's mode asked: every leg's mode (the asked one, the others
    the reference configuration's), which legs were declared, and the oracle's assembly
    mode."""
    (task,) = case.poses(1, seed=SEED + 15)
    other = "elbow+" if case.reference_modes[-1] == "elbow-" else "elbow-"
    if case is PLANAR_3RPR:
        other = "length-"
    modes = (*case.reference_modes[:-1], other)
    leg = case.legs[-1]
    result = runner.invoke(
        app,
        [
            "explain",
            str(case.file),
            *pose_arg(case, task),
            "--mode",
            f"{leg}={other}",
            "--format",
            "json",
        ],
    )
    assert result.exit_code in (0, 1), result.stderr
    assembly = json.loads(result.stdout)["explain"]["assembly"]
    assert assembly["modes"] == dict(zip(case.legs, modes, strict=True))
    assert assembly["modes_declared"] == {leg: other}
    assert assembly["assembly_mode"] == oracle_assembly(case, task, modes)


def random_rpr_robots(count: int, seed: int) -> list[mo.RprGeometry]:
    """Random generic 3-RPR geometries whose home is well away from every singularity
    (leg lengths above 0.05 m, the oracle's σ-ratio above 0.05)."""
    rng = np.random.default_rng(seed)
    out: list[mo.RprGeometry] = []
    while len(out) < count:
        geometry = mo.random_rpr(rng)
        matrix = mo.rpr_matrix(geometry.home, mo.RPR_REFERENCE_MODES, 1.0, geometry)
        if np.min(geometry.length_ref) > 0.05 and mo.sigma_ratio(matrix) > 0.05:
            out.append(geometry)
    return out


@pytest.mark.parametrize("k", range(3))
def test_random_3rpr_geometries_in_every_mode(k: int) -> None:
    """Random 3-RPR geometries (``mo.random_rpr``), every working mode declared in the
    description, at random poses near home: the oracle's slider values, modes, |det| and
    σ-ratio."""
    geometry = random_rpr_robots(3, SEED + 16)[k]
    rng = np.random.default_rng(SEED + 17 + k)
    poses = [
        geometry.home + rng.uniform([-0.05, -0.05, -0.3], [0.05, 0.05, 0.3]) for _ in range(3)
    ]
    for modes in mo.all_modes(mo.LENGTHS, 3):
        robot = load_description(mo.rpr_description(geometry, modes), PLANAR_3RPR.file)
        assert robot.length_scale == pytest.approx(geometry.length_scale)
        analyzer = Analyzer(robot)
        for pose in poses:
            result = analyzer.at_task(PLANAR_3RPR.named(pose))
            info = (modes, describe(result))
            assert result.status == "assembled", info
            assert result.modes == dict(zip(PLANAR_3RPR.legs, modes, strict=True)), info
            want = mo.rpr_actuators(pose, modes, geometry)
            assert_same_actuators(PLANAR_3RPR, actuated_values(PLANAR_3RPR, result), want, info)
            matrix = mo.rpr_matrix(pose, modes, robot.length_scale, geometry)
            if mo.sigma_ratio(matrix) > 1e-6:
                assert result.kind == "none", info
                assert result.det is not None and result.sigma_ratio is not None
                assert abs(result.det) == pytest.approx(abs(np.linalg.det(matrix)), abs=AGREE)
                assert result.sigma_ratio == pytest.approx(mo.sigma_ratio(matrix), abs=AGREE)


@pytest.mark.parametrize("k", range(3))
def test_random_spherical_geometries_in_every_mode(k: int) -> None:
    """Random coaxial spherical 3-RRRs (``mo.random_sph``: link angles per leg, platform
    axes at random azimuths, random reference elbows): gcasing names the reference's
    modes as the oracle does; in every mode declared, at random orientations, the
    oracle's motor angles, modes, |det| and σ-ratio, and |det| the same after a turn
    about the motors' axis."""
    rng = np.random.default_rng(SEED + 18 + k)
    geometry = mo.random_sph(rng)
    plain = load_description(mo.sph_description(geometry), SPHERICAL.file)
    assert Kinematics(plain).declared_modes == geometry.reference_modes
    tasks: list[np.ndarray] = []
    while len(tasks) < 2:
        task = rng.uniform(-0.3, 0.3, 3)
        if mo.sph_reachable(sph_rotation(task), 0.05, geometry):
            tasks.append(task)
    for modes in mo.all_modes(mo.ELBOWS, 3):
        robot = load_description(mo.sph_description(geometry, modes), SPHERICAL.file)
        analyzer = Analyzer(robot)
        for task in tasks:
            result = analyzer.at_task(SPHERICAL.named(task))
            info = (modes, describe(result))
            assert result.status == "assembled", info
            assert result.modes == dict(zip(SPHERICAL.legs, modes, strict=True)), info
            rotation = sph_rotation(task)
            want = mo.sph_actuators(rotation, modes, geometry)
            assert_same_actuators(SPHERICAL, actuated_values(SPHERICAL, result), want, info)
            matrix = mo.sph_matrix(rotation, modes, geometry)
            if mo.sigma_ratio(matrix) <= 1e-6:
                continue
            assert result.kind == "none" and result.det is not None, info
            assert abs(result.det) == pytest.approx(abs(np.linalg.det(matrix)), abs=AGREE)
            assert result.sigma_ratio == pytest.approx(mo.sigma_ratio(matrix), abs=AGREE)
            turned = np.array([task[0], task[1], task[2] + float(rng.uniform(-np.pi, np.pi))])
            again = analyzer.at_task(SPHERICAL.named(turned))
            assert again.det is not None, describe(again)
            assert abs(again.det) == pytest.approx(abs(result.det), abs=AGREE), info


def test_spherical_issue_scan_stays_in_the_reference_mode() -> None:
    """The issue's scan of the coaxial spherical robot (rx, ry in ±1.2, 11 × 11; 57 of 61
    assembled rows, home included, were in another mode): every assembled row is in the
    reference mode, is the pose solved alone, and the unreachable ones are the oracle's."""
    robot = load(SPHERICAL.file)
    _, scan = cli_json(
        "scan", str(SPHERICAL.file), "--range", "rx=-1.2:1.2:11", "--range", "ry=-1.2:1.2:11"
    )
    rows = scan["results"]
    assert len(rows) == 121 and scan["summary"]["mode_changes"] == 0
    tasks = [[row["task"][n] for n in SPHERICAL.task] for row in rows]
    reference = dict(zip(SPHERICAL.legs, SPHERICAL.reference_modes, strict=True))
    for row, alone, task in zip(rows, solved_alone(robot, SPHERICAL, tasks), tasks, strict=True):
        assert_scan_row_is_the_pose_alone(row, alone, task)
        reachable = SPHERICAL.reachable(np.array(task), 0.0)
        assert (row["status"] == "assembled") == reachable, (task, row)
        if reachable:
            assert row["modes"] == reference, (task, row)
            want = SPHERICAL.actuators(np.array(task), SPHERICAL.reference_modes)
            assert_same_actuators(SPHERICAL, actuated_values(SPHERICAL, alone), want, task)
    home = rows[60]
    assert home["task"] == {"rx": 0.0, "ry": 0.0, "rz": 0.0}
    _, checked = cli_json("check", str(SPHERICAL.file))
    assert home["det"] == pytest.approx(checked["results"][0]["det"], abs=AGREE)
