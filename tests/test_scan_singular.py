"""The batched scan at and near a singular set: the 3-UPU's constraint cylinder.

Tsai's 3-UPU (``robots/3-upu.yaml``; Kanaan et al., Sec. V.A) is constraint-singular
on the whole cylinder x² + y² = 0.3² (the base-joint radius), at every height: there
the three constraint moments become coplanar (Eq. (15b) vanishes, Fig. 1 (e)). A
scan over x, y at z = 0.35 holds grid poses exactly on it (to rounding). The batch
must leave every such pose, and every pose near it, to the per-pose path, and so
give exactly the per-pose rows; no row may carry a σ-ratio above 1 or a det that is
not a finite number.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcasing.engine.batch_verdict import _FALLBACK_SIGMA
from gcasing.engine.per_pose import rows_per_pose
from gcasing.engine.scan import BatchEvaluator
from gcasing.io.poses import grid_from_ranges
from gcasing.io.rows import ScanRow
from gcasing.model.loader import load
from gcasing.verdict.analysis import Analyzer
from tests.robotfiles import ROBOTS_DIR
from tests.test_scan import assert_same_row, per_pose

RADIUS = 0.3  # of the base joints: the singular cylinder's


def on_cylinder(row: ScanRow) -> bool:
    """The pose is on x² + y² = 0.3² to rounding (grid values carry ~1e-17)."""
    return abs(row.task["x"] ** 2 + row.task["y"] ** 2 - RADIUS**2) <= 1e-12


@pytest.fixture(scope="module")
def robot():  # type: ignore[no-untyped-def]
    return load(ROBOTS_DIR / "3-upu.yaml")


@pytest.fixture(scope="module")
def scan_81(robot):  # type: ignore[no-untyped-def]
    """The issue's scan: 81 x 81 poses over x, y in [-0.4, 0.4] at the home z = 0.35."""
    grid = grid_from_ranges(["x=-0.4:0.4:81", "y=-0.4:0.4:81"], robot)
    evaluator = BatchEvaluator(robot)
    return evaluator, evaluator.evaluate_grid(grid)


def test_81_grid_rows_hold_only_possible_numbers(scan_81) -> None:  # type: ignore[no-untyped-def]
    evaluator, rows = scan_81
    assert len(rows) == 81 * 81 and all(r.status == "assembled" for r in rows)
    for row in rows:
        # σmin/σmax is in [0, 1]; det is a number at every assembled pose (six rows
        # always, the paper's 6 x 6 kept at singular poses).
        assert row.sigma_ratio is not None and 0.0 <= row.sigma_ratio <= 1.0, row.task
        assert row.det is not None and math.isfinite(row.det), row.task
    on = [r for r in rows if on_cylinder(r)]
    assert len(on) == 12  # (±0.3, 0), (0, ±0.3), (±0.18, ±0.24), (±0.24, ±0.18)
    # Every pose on the cylinder, and every near-singular pose, is the per-pose path's
    # row (which carries its full result); the batch keeps only poses it can vouch for.
    for row in rows:
        if on_cylinder(row) or row.sigma_ratio < _FALLBACK_SIGMA:
            assert row.result is not None, row.task
    assert evaluator.fallbacks >= sum(r.sigma_ratio < _FALLBACK_SIGMA for r in rows)


def test_81_grid_every_pose_on_the_cylinder_is_a_constraint_singularity(scan_81) -> None:  # type: ignore[no-untyped-def]
    """DEPENDS ON THE PER-POSE PATH (the batch leaves these poses to it): the verdict
    on the singular set itself — a constraint singularity of class I, the 6 x 6's det
    ≈ 0 as a number — is the per-pose path's (refinement of the assembly, structural
    rows). Off the set every grid pose is regular."""
    _, rows = scan_81
    wrong = [
        (r.task["x"], r.task["y"], r.kind, r.klass, r.det, r.sigma_ratio)
        for r in rows
        if on_cylinder(r)
        and not (
            r.kind == "constraint"
            and r.klass == "I"
            and r.det is not None
            and abs(r.det) <= 1e-9
            and r.sigma_ratio is not None
            and r.sigma_ratio <= 1e-9
        )
    ]
    assert not wrong, f"poses on the cylinder not found constraint-singular: {wrong}"
    off = [(r.task["x"], r.task["y"], r.kind) for r in rows if not on_cylinder(r)]
    assert all(kind == "none" for *_, kind in off), [p for p in off if p[2] != "none"]


def test_81_grid_no_row_carries_a_det_from_a_degenerate_basis(scan_81) -> None:  # type: ignore[no-untyped-def]
    """DEPENDS ON THE PER-POSE PATH (every row near the cylinder is its own): in the
    translational working mode of home the normalised |det| is at most 0.14 over this
    grid; a det of thousands or millions comes from constraint couples computed as
    forces far away (an assembly drifted along the uncontrolled rotation, or continued
    into a tilted working mode near the cylinder)."""
    _, rows = scan_81
    largest = max(abs(r.det) for r in rows if r.result is None)  # the batch's own rows
    assert largest < 0.2
    wrong = [(r.task["x"], r.task["y"], r.kind, r.det) for r in rows if abs(r.det) > 1.0]
    assert not wrong, f"rows with a det from a degenerate basis: {wrong}"


def test_17_grid_through_the_cylinder_gives_the_per_pose_rows(robot) -> None:  # type: ignore[no-untyped-def]
    # Step 0.05: (±0.3, 0) and (0, ±0.3) are grid poses, (±0.25, 0.15) and the like lie
    # within 0.0016 of the cylinder (σ-ratio ~1e-3): both sides of the fallback margin.
    grid = grid_from_ranges(["x=-0.4:0.4:17", "y=-0.4:0.4:17"], robot)
    evaluator = BatchEvaluator(robot)
    batched = evaluator.evaluate_grid(grid)
    expected = per_pose(robot, grid)
    assert sum(on_cylinder(r) for r in batched) == 4
    assert 4 <= evaluator.fallbacks < len(batched) // 10  # the batch still does the rest
    for got, want in zip(batched, expected, strict=True):
        assert want is not None
        assert got.sigma_ratio is not None and 0.0 <= got.sigma_ratio <= 1.0
        assert_same_row(got, want)


def test_pose_list_on_the_cylinder_gives_the_per_pose_rows(robot) -> None:  # type: ignore[no-untyped-def]
    # The twelve poses of the 81 x 81 grid on the cylinder, each after a pose just
    # inside it, as a design's pose list would give them.
    items = []
    for x, y in [(0.3, 0.0), (-0.18, 0.24), (0.24, -0.18), (0.0, -0.3)]:
        for sx, sy in [(1, 1), (-1, 1), (1, -1)]:
            items.append({"x": 0.95 * sx * x, "y": 0.95 * sy * y})
            items.append({"x": sx * x, "y": sy * y})
    batched = BatchEvaluator(robot).evaluate_list(items).rows()
    expected = rows_per_pose(Analyzer(robot), items, range(len(items)))
    for got, want in zip(batched, expected, strict=True):
        assert got.sigma_ratio is not None and 0.0 <= got.sigma_ratio <= 1.0
        assert_same_row(got, want)


# --- the guards themselves ---------------------------------------------------------------


def test_batch_does_not_vouch_for_poses_on_or_near_the_cylinder(robot) -> None:  # type: ignore[no-untyped-def]
    evaluator = BatchEvaluator(robot)
    home = evaluator.home.assembly
    assert home is not None
    # Radially through the cylinder at eight angles: on it, within 1e-9 ... 1e-4 of it,
    # and 0.05 inside it.
    offsets = np.array([0.0, 1e-9, -1e-7, 1e-6, -1e-5, 1e-4, -0.05])
    angles = np.arange(8) * np.pi / 4 + 0.1
    radius = np.tile(RADIUS + offsets, len(angles))
    theta = np.repeat(angles, len(offsets))
    task = {"x": radius * np.cos(theta), "y": radius * np.sin(theta)}
    task["z"] = np.full(len(radius), 0.35)
    n = len(radius)
    solution = evaluator.batch.solve(
        np.tile(home.q, (n, 1)), np.tile(home.pose, (n, 1)), task, tol=1e-9
    )
    assert solution.ok.all()
    columns = evaluator._verdicts(solution.q, solution.pose)
    far = np.tile(offsets == -0.05, len(angles))
    np.testing.assert_array_equal(columns["regular"], far)
    assert np.all(columns["sigma_ratio"][far] >= _FALLBACK_SIGMA)


def test_batch_leaves_a_non_finite_pose_to_the_per_pose_path(robot) -> None:  # type: ignore[no-untyped-def]
    # A pose the batch could not compute must not stop its batch (LAPACK refuses NaN
    # for every pose of a stack) nor be vouched for.
    evaluator = BatchEvaluator(robot)
    home = evaluator.home.assembly
    assert home is not None
    q = np.tile(home.q, (3, 1))
    pose = np.tile(home.pose, (3, 1))
    pose[1, 0] = np.nan
    columns = evaluator._verdicts(q, pose)
    np.testing.assert_array_equal(columns["regular"], [True, False, True])
    alone = evaluator._verdicts(q[:1], pose[:1])
    assert columns["det"][0] == alone["det"][0]
    assert columns["sigma_ratio"][2] == alone["sigma_ratio"][0]


def test_line_and_root_decisions_near_their_thresholds_are_not_vouched_for() -> None:
    from gcasing.verdict.lines import governing_lines as _lines
    from gcasing.verdict.lines import lines_in_coset
    from gcasing.verdict.lines import settled as _settled

    scale = 0.3
    # A force 10 length scales away is clear; 3e5 of them away it is nearly a couple
    # (DEFAULT_LINE_TOL is 1e-6 of |m| / L, the margin a factor 10): the type is left to
    # the per-pose path.
    s = np.array([[0.0, 0.0, 1.0]])
    for distance, clear in [(10.0, True), (3e5, False)]:
        point = np.array([[distance * scale, 0.0, 0.0]])
        w = np.concatenate([s, np.cross(point, s)], axis=1)
        line = _lines(w, scale)
        assert line["kind"][0] == 0 and bool(line["clear"][0]) is clear
    # A couple whose direction part is at rounding level is clear, at 2e-6 (within a
    # factor 10 of DEFAULT_LINE_TOL with L = 0.3) not.
    for part, clear in [(1e-15, True), (2e-6, False)]:
        line = _lines(np.array([[part, 0.0, 0.0, 0.0, 0.0, 1.0]]), scale)
        assert line["kind"][0] == 1 and bool(line["clear"][0]) is clear
    # The pitch quadratic with two roots of equal size (a tie: which one the per-pose
    # path takes is rounding) or a double root is not clear; two distinct roots are.
    constraint = np.array([1.0, 0.0, 0.0, 1.0, 0.0, 0.0])  # pitch 1: a2 = 1
    wrenches = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, -1.0, 0.0],  # a1 = 0, a0 = -1: roots ±1, a tie
            [0.0, 1.0, 0.0, 2.0, 1.0, 0.0],  # a1 = 2, a0 = 1: a double root at -1
            [0.0, 1.0, 0.0, 0.5, -1.0, 0.0],  # a1 = 0.5, a0 = -1: roots 0.78, -1.28
        ]
    )
    _, clear = lines_in_coset(wrenches, np.tile(constraint, (3, 1, 1)), 1.0)
    assert clear.tolist() == [False, False, True]
    # A wrench that vanished (a degenerate least norm) gives no NaN (warnings are
    # errors here) and is never vouched for.
    from gcasing.verdict.lines import normalised as _normalised
    from gcasing.verdict.screw_systems import orthonormal_rows as _orthonormal

    zero = np.zeros((1, 6))
    assert not _lines(zero, scale)["clear"][0]
    assert not np.any(_normalised(zero[:, None], scale))
    _, rank, relative = _orthonormal(np.stack([wrenches[2:], zero], axis=1), scale, 1e-9)
    assert rank[0] == 1 and not _settled(relative, 2)[0]
    # Ranks: the kept singular value at least 1e-4 and the next one at most 1e-10.
    relative = np.array([[1.0, 0.3, 1e-13], [1.0, 1e-5, 1e-13], [1.0, 0.3, 1e-8]])
    assert _settled(relative, 2).tolist() == [True, False, False]


def test_the_working_mode_check_ignores_an_idle_rod_spin() -> None:
    """After a per-pose pose the walk compares the per-pose assembly with the batch's
    (walk.Walker._same_screws): the Verne's SS rods spin freely, which turns their
    spheres' screw rows but not the verdict; a moved platform is another input (another
    working mode's turned actuator axes: test_scan's 3-UPU grid through z = 0)."""
    from gcasing.engine import walk

    robot = load(ROBOTS_DIR / "verne.yaml")
    evaluator = BatchEvaluator(robot)
    home = evaluator.home.assembly
    assert home is not None
    q, pose = home.q[None], home.pose[None]
    free = [
        k for k, name in enumerate(("x", "y", "z", "rx", "ry", "rz")) if name not in robot.task
    ]
    Jq, Jx = evaluator.batch._jacobian(q, pose, free)
    _, sigma, vt = np.linalg.svd(np.concatenate([Jq, Jx], axis=2)[0], full_matrices=True)
    null = vt[int(np.sum(sigma > 1e-9 * sigma[0])) :]
    assert len(null) == 6  # the six rods' spins, the closure's structural null motions
    idle = null[0, : Jq.shape[2]]
    assert np.abs(null[0, Jq.shape[2] :]).max() < 1e-9  # the platform does not move
    spun = evaluator.batch.integrate(q, 0.5 * idle[None] / np.abs(idle).max())
    assert np.abs(evaluator.batch.residual(spun, pose)).max() < 1e-12
    rows = [r[0] for r in evaluator.batch.screws(spun, pose)]
    assert max(np.abs(c.stacked() - r).max() for c, r in zip(home.chains, rows, strict=True)) > 0.1
    walker = walk.Walker(evaluator)
    assert walker._same_screws(home, spun[0], pose[0])
    moved = pose[0].copy()
    moved[robot.task.index("x") if "x" in robot.task else 0] += 1e-3
    assert not walker._same_screws(home, spun[0], moved)
