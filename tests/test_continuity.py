"""det changes sign along a walk only through zero; a single pose's sign is canonical.

docs/conventions.md (Wrenches and the verdict: orientation of constraint wrenches,
continuity) promises that ``det`` changes sign along a path only by crossing zero.
The walks here are seeded random smooth paths (at most 40 poses each, walked by
``Analyzer.along``) on every robot of ``robots/`` and on two closed loops of a public
URDF: the knee loop (thigh, shin, tarsus, Achilles rod) and the ankle loop (tarsus,
foot, ankle motor, plantar rod) of example-parallel-robots' ``cassie_like``
(``tests/data/cassie-knee.yaml``, ``tests/data/cassie-ankle.yaml``). Their legs hold
four and five constraint wrenches: a leg's multi-dimensional constraint system is
where the orientation used to be lost (its basis came in another order or turned
within itself from one pose to the next, and each row was only flipped to follow the
row of the same index).

A sign change between two consecutive regular rows passes through zero when the
smaller |det| of the two is within what |det| varies by in one step next to them; a
sign change with both |det| far above that is a jump.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from gcasing.engine.scan import BatchEvaluator
from gcasing.io.poses import grid_from_ranges
from gcasing.kinematics.assembly import Kinematics
from gcasing.model.loader import load
from gcasing.model.robot import Robot
from gcasing.verdict.analysis import Analyzer, PoseResult
from gcasing.verdict.lines import normalised_rows
from gcasing.wrenches import evaluate
from tests.robotfiles import ROBOT_FILES, ROBOTS_DIR

DATA = Path(__file__).resolve().parent / "data"
URDF_LOOPS = [DATA / "cassie-knee.yaml", DATA / "cassie-ankle.yaml"]
ALL_ROBOTS = [*ROBOT_FILES, *URDF_LOOPS]
IDS = [path.stem for path in ALL_ROBOTS]

POSES = 40  # per path
SEEDS = (0, 1)
MAX_ANGLE_STEP = 0.1  # rad, the issue's scan step
# Half-widths of the random paths about home: lengths as a fraction of the length
# scale, angles in radians. The two loops have one coordinate (the foot's or the
# tarsus's rotation) and a wide range, crossed in steps of at most 0.1 rad.
LENGTH_AMPLITUDE = 0.1
ANGLE_AMPLITUDE = {"cassie-knee": 0.85, "cassie-ankle": 0.5}
DEFAULT_ANGLE_AMPLITUDE = 0.15
# A sign change passes through zero when the smaller |det| of the two rows is at most
# this times the largest change of |det| over the steps just before and after them
# (linear det: at most one half of it).
THROUGH_ZERO = 3.0


def smooth_path(robot: Robot, seed: int, angle: float, n: int = POSES) -> list[dict[str, float]]:
    """A seeded random smooth path of ``n`` poses about home: per task coordinate, three
    sines of random amplitude and phase, scaled to the coordinate's half-width (``angle``
    for rotations), and down so that no rotation step exceeds ``MAX_ANGLE_STEP``."""
    rng = np.random.default_rng(seed)
    home = robot.home_task()
    t = np.linspace(0.0, 1.0, n)
    columns = {}
    for name in robot.task:
        coefficients = rng.normal(size=3)
        phases = rng.uniform(0.0, 2.0 * np.pi, size=3)
        wave = np.asarray(
            sum(
                c * np.sin(np.pi * (k + 1) * t + phi) / (k + 1)
                for k, (c, phi) in enumerate(zip(coefficients, phases, strict=True))
            )
        )
        if name in ("x", "y", "z"):
            wave *= LENGTH_AMPLITUDE * robot.length_scale / np.max(np.abs(wave))
        else:
            wave *= angle / np.max(np.abs(wave))
            wave *= min(1.0, 0.999 * MAX_ANGLE_STEP / np.max(np.abs(np.diff(wave))))
        columns[name] = home[name] + wave
    return [{name: float(columns[name][i]) for name in robot.task} for i in range(n)]


_LOADED: dict[Path, Robot] = {}


def load_cached(path: Path) -> Robot:
    if path not in _LOADED:
        _LOADED[path] = load(path)
    return _LOADED[path]


def path_of(path: Path, seed: int) -> list[dict[str, float]]:
    angle = ANGLE_AMPLITUDE.get(path.stem, DEFAULT_ANGLE_AMPLITUDE)
    return smooth_path(load_cached(path), seed, angle)


def regular_det(result: PoseResult) -> float | None:
    """det of a regular pose (``None`` for a singular, unreachable or invalid one)."""
    if result.status != "assembled" or result.kind != "none":
        return None
    return result.det


def jumps(dets: Sequence[float | None]) -> list[str]:
    """Sign changes of det between consecutive regular rows that do not pass through zero."""
    bad = []
    size = [None if d is None else abs(d) for d in dets]
    for i in range(len(dets) - 1):
        a, b = dets[i], dets[i + 1]
        if a is None or b is None or a * b >= 0:
            continue
        steps = [
            abs(size[j + 1] - size[j])  # type: ignore[operator]
            for j in (i - 1, i + 1)
            if 0 <= j < len(dets) - 1 and size[j] is not None and size[j + 1] is not None
        ]
        bound = THROUGH_ZERO * max(steps, default=0.0)
        if min(abs(a), abs(b)) > bound:
            bad.append(
                f"rows {i}, {i + 1}: det {a:.6g} -> {b:.6g} "
                f"(|det| changes by at most {max(steps, default=0.0):.3g} per step next to them)"
            )
    return bad


_WALKS: dict[tuple[Path, int], tuple[list[dict[str, float]], list[PoseResult]]] = {}


def walk(path: Path, seed: int) -> tuple[list[dict[str, float]], list[PoseResult]]:
    """The poses of a path and their results along it (``Analyzer.along``), computed once."""
    if (path, seed) not in _WALKS:
        tasks = path_of(path, seed)
        _WALKS[path, seed] = (tasks, list(Analyzer(load_cached(path)).along(tasks)))
    return _WALKS[path, seed]


# --- walks --------------------------------------------------------------------------------


def test_paths_are_smooth_and_angle_steps_at_most_a_tenth_of_a_radian() -> None:
    for path in ALL_ROBOTS:
        robot = load_cached(path)
        tasks = path_of(path, 0)
        assert len(tasks) <= 40
        for name in robot.task:
            values = np.array([task[name] for task in tasks])
            if name not in ("x", "y", "z"):
                assert np.max(np.abs(np.diff(values))) <= MAX_ANGLE_STEP, (path.stem, name)


# Solo-12 on four feet is redundantly actuated: twelve rows, no det to follow (its walk
# is checked below to have none, rather than skipped).
SIX_ROWS = [p for p in ALL_ROBOTS if p.stem != "solo12-stance"]


def test_a_redundantly_actuated_walk_has_no_det() -> None:
    path = ROBOTS_DIR / "solo12-stance.yaml"
    _, results = walk(path, SEEDS[0])
    assembled = [r for r in results if r.status == "assembled"]
    assert len(assembled) >= POSES // 2
    assert all(r.det is None and r.verdict is not None for r in assembled)
    assert all(len(r.verdict.rows) > 6 for r in assembled)  # type: ignore[union-attr]


@pytest.mark.parametrize("path", SIX_ROWS, ids=[p.stem for p in SIX_ROWS])
def test_det_changes_sign_along_a_walk_only_through_zero(path: Path) -> None:
    compared = 0
    for seed in SEEDS:
        tasks, results = walk(path, seed)
        dets = [regular_det(r) for r in results]
        compared += sum(a is not None and b is not None for a, b in itertools.pairwise(dets))
        bad = jumps(dets)
        assert not bad, (seed, bad, tasks)
    assert compared >= len(SEEDS) * (POSES - 1) // 2, compared  # the walks stay in reach


def test_the_issues_walk_on_the_knee_loop_keeps_the_sign_of_det() -> None:
    """The issue: rz from 2.0 to 3.8 in steps of 0.05 rad, regular all along, |det| about
    0.06 to 0.2; det flipped sign at several steps (2.05 -> 2.1, 2.15 -> 2.2, ...)."""
    robot = load_cached(DATA / "cassie-knee.yaml")
    tasks = [{"rz": 2.0 + 0.05 * k} for k in range(37)]
    results = list(Analyzer(robot).along(tasks))
    assert all(r.kind == "none" for r in results)
    dets = [regular_det(r) for r in results]
    assert min(abs(d) for d in dets if d is not None) > 0.05
    assert not jumps(dets)
    assert len({np.sign(d) for d in dets if d is not None}) == 1


def test_jumps_tells_a_crossing_from_a_jump() -> None:
    crossing = [0.3, 0.2, 0.1, 0.02, -0.08, -0.18, -0.28]
    assert jumps(crossing) == []
    assert jumps([0.3, 0.2, None, -0.2, -0.3]) == []  # not consecutive regular rows
    flipped = [0.13, 0.126, 0.121, -0.116, -0.112, -0.107]
    assert len(jumps(flipped)) == 1
    assert len(jumps([0.1, -0.1, 0.1, -0.1])) == 3


@pytest.mark.parametrize(
    ("name", "coordinate", "start", "stop"),
    [
        ("gough-stewart", "rz", 1.2, 1.8),  # Fichter's singularity at rz = pi/2
        ("verne", "y", -0.05, 0.25),  # Eq. (27) vanishes near y = 0.143
        ("mcgill-smg", "x", 0.15, 0.3),  # Eq. (18) vanishes near x = 0.24 (overconstrained)
    ],
)
def test_det_changes_sign_where_a_walk_crosses_a_singularity(
    name: str, coordinate: str, start: float, stop: float
) -> None:
    """A true zero crossing keeps its sign change (the walk orients constraint rows
    only; it does not hold det's sign)."""
    robot = load_cached(ROBOT_FILES[[p.stem for p in ROBOT_FILES].index(name)])
    tasks = [{coordinate: float(v)} for v in np.linspace(start, stop, 16)]
    dets = [regular_det(r) for r in Analyzer(robot).along(tasks)]
    assert all(d is not None for d in dets)
    signs = [np.sign(d) for d in dets if d is not None]
    assert sum(a != b for a, b in itertools.pairwise(signs)) == 1
    assert not jumps(dets)


@pytest.mark.parametrize("path", URDF_LOOPS, ids=[p.stem for p in URDF_LOOPS])
def test_scan_line_over_a_urdf_loop_keeps_the_sign_of_det(path: Path) -> None:
    """The scan's path (``gcasing scan --range rz=...``), steps of 0.05 rad."""
    robot = load_cached(path)
    home = robot.home_task()["rz"]
    grid = grid_from_ranges([f"rz={home - 0.5}:{home + 0.5}:21"], robot)
    rows = BatchEvaluator(robot).evaluate_grid(grid)
    dets = [row.det if row.kind == "none" else None for row in rows]
    assert sum(d is not None for d in dets) == len(rows)
    assert not jumps(dets)


# --- a single pose ---------------------------------------------------------------------------


def reference_frame() -> np.ndarray:
    """The fixed generic frame of docs/conventions.md: Gram-Schmidt of r = (√1, √2, √3, √5,
    √7, √11) and r_i cos(j i), j = 1..5, i = 0..5; its first row is r / |r|."""
    r = np.sqrt([1.0, 2.0, 3.0, 5.0, 7.0, 11.0])
    seeds = np.array([r, *(r * np.cos(j * np.arange(6.0)) for j in range(1, 6))])
    q, upper = np.linalg.qr(seeds.T)
    return np.asarray((q * np.sign(np.diag(upper))).T)


def orientation(rows: np.ndarray, origin: np.ndarray, scale: float) -> float:
    """det(C F_k^T) for rows C (world frame) in dimensionless form about ``origin``."""
    dimensionless = np.array(rows, dtype=float)
    dimensionless[:, 3:] -= np.cross(origin, dimensionless[:, :3])
    dimensionless[:, 3:] /= scale
    return float(np.linalg.det(dimensionless @ reference_frame()[: len(rows)].T))


@pytest.mark.parametrize("path", ALL_ROBOTS, ids=IDS)
def test_a_single_pose_has_the_canonical_orientation(path: Path) -> None:
    """Without a previous pose, each leg's constraint system C (k rows, (s, m/L) about
    the platform point) has det(C F_k^T) > 0; so have the constraint rows of an
    overconstrained robot as a whole. Its det does not depend on where the closure solve
    started (in the same assembly mode), and a walk only orients: |det| is the single
    pose's."""
    robot = load_cached(path)
    kinematics = Kinematics(robot)
    scale = robot.length_scale
    tasks, results = walk(path, 0)
    for i in range(0, len(tasks), 4):
        along = results[i]
        if along.status != "assembled" or along.assembly is None:
            continue
        alone = evaluate(robot, along.assembly)
        origin = alone.origin
        for leg in alone.legs:
            if len(leg.constraint) > 1 and not leg.singular:
                rows = np.array([w.screw for w in leg.constraint])
                assert orientation(rows, origin, scale) > 0, (path.stem, tasks[i], leg.leg)
        constraint = [w.screw for w in alone.rows if w.role == "constraint"]
        if sum(len(leg.constraint) for leg in alone.legs) > len(constraint) > 1:
            assert orientation(np.array(constraint), origin, scale) > 0, (path.stem, tasks[i])
        if alone.det is None or alone.kind != "none":
            continue
        assert abs(along.det) == pytest.approx(abs(alone.det), rel=1e-7, abs=1e-12), tasks[i]
        earlier = results[i - 2].assembly if i >= 2 else None
        resolved = kinematics.assemble(tasks[i], start=earlier)
        if resolved.ok and np.allclose(resolved.q, along.assembly.q, atol=1e-8):
            again = evaluate(robot, resolved)
            assert again.det == pytest.approx(alone.det, rel=1e-7, abs=1e-12), tasks[i]


def test_rows_of_the_loops_hold_a_multi_dimensional_constraint_system() -> None:
    """What the loops exercise: a leg with four (knee) or five (ankle) constraint wrenches,
    six rows, det defined."""
    for path, largest in zip(URDF_LOOPS, (4, 5), strict=True):
        robot = load_cached(path)
        verdict = evaluate(robot, Kinematics(robot).assemble(robot.home_task()))
        assert verdict.kind == "none"
        assert max(len(leg.constraint) for leg in verdict.legs) == largest
        assert len(verdict.rows) == 6 and verdict.det is not None
        matrix = normalised_rows(
            np.array([w.screw for w in verdict.rows]), verdict.origin, robot.length_scale
        )
        assert np.linalg.det(matrix) == pytest.approx(verdict.det)
