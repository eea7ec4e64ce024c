"""The batched scan path against the per-pose path, on every robot, across singularities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcasing.analysis import Analyzer
from gcasing.loader import load
from gcasing.poses import grid_from_ranges
from gcasing.scan import BatchEvaluator, ScanRow, rows_per_pose
from tests.robotfiles import ROBOTS_DIR

# Grids that cross each robot's singularities (or reach its workspace boundary).
GRIDS = {
    "3-upu": ["z=0.2:-0.05:6", "x=-0.05:0.05:5"],  # legs in the base plane at z = 0
    "delta-linear": ["x=-0.12:0.06:7", "y=-0.05:0.05:3"],  # rods horizontal at x = -0.1
    "verne": ["x=-0.05:0.05:5", "y=-0.05:0.3:8"],  # Eq. (27) vanishes at y ~ 0.143; reach ~0.27
    "mcgill-smg": ["x=0.15:0.3:6", "y=0.25:0.35:3"],  # Eq. (18) vanishes near x = 0.24
    "gough-stewart": ["rz=1.2:1.8:7", "z=0.45:0.55:2"],  # Fichter's singularity at rz = pi/2
    "3-rps": ["rx=-0.3:0.3:4", "ry=-0.3:0.3:4"],
    "3-prs": ["rx=-0.3:0.3:4", "ry=-0.3:0.3:4"],
    "orthoglide": ["x=-0.05:0.05:3", "y=-0.05:0.05:3"],
    "solo12-stance": ["x=-0.03:0.03:3", "rz=-0.1:0.1:3"],
}


def per_pose(robot, grid):  # type: ignore[no-untyped-def]
    rows: list[ScanRow | None] = [None] * len(grid.poses)
    walked = Analyzer(robot).along([grid.poses[k] for k in grid.order])
    for k, result in zip(grid.order, walked, strict=True):
        rows[k] = ScanRow.from_result(result)
    return rows


def assert_same_row(got: ScanRow, want: ScanRow) -> None:
    """The batched row equals the per-pose one: status, kind, class, case and message
    exactly (an unreachable pose's up to its iteration count), det, σ-ratio and
    conditions to 1e-9 relative."""
    assert (got.status, got.kind, got.klass) == (want.status, want.kind, want.klass), got.task
    assert got.task == pytest.approx(want.task)
    if want.det is None or got.det is None:
        assert got.det is want.det is None
    else:
        assert got.det == pytest.approx(want.det, rel=1e-9, abs=1e-14)
    if want.sigma_ratio is not None and math.isfinite(want.sigma_ratio):
        assert got.sigma_ratio == pytest.approx(want.sigma_ratio, rel=1e-9, abs=1e-14)
    assert set(got.conditions()) == set(want.conditions())
    for key, (raw, unit) in want.conditions().items():
        assert got.conditions()[key][0] == pytest.approx(raw, rel=1e-9, abs=1e-13)
        assert got.conditions()[key][1] == pytest.approx(unit, rel=1e-9, abs=1e-13)
    assert got.case == want.case
    if want.status == "unreachable":
        # A failing solve's iteration count depends on its start to rounding; the
        # residual it reports does not.
        assert got.message.split(" after ")[0] == want.message.split(" after ")[0]
    else:
        assert got.message == want.message


_EXPECTED: dict[str, list[ScanRow | None]] = {}


@pytest.mark.parametrize("slab_batch", [256, 1], ids=["grouped-slabs", "slab-by-slab"])
@pytest.mark.parametrize("name", sorted(GRIDS))
def test_batched_scan_gives_the_per_pose_verdicts(
    name: str, slab_batch: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    from gcasing import scan

    # Small slabs are closed in the calling process and evaluated in groups; large ones
    # are closed and evaluated slab by slab (a pool's way): both must agree per pose.
    monkeypatch.setattr(scan, "_SLAB_BATCH", slab_batch)
    robot = load(ROBOTS_DIR / f"{name}.yaml")
    grid = grid_from_ranges(GRIDS[name], robot)
    batched = BatchEvaluator(robot).evaluate_grid(grid)
    if name not in _EXPECTED:
        _EXPECTED[name] = per_pose(robot, grid)
    expected = _EXPECTED[name]
    assert len(batched) == len(expected) == len(grid.poses)
    for got, want in zip(batched, expected, strict=True):
        assert want is not None
        assert_same_row(got, want)


@pytest.mark.parametrize(
    ("name", "ranges"),
    [
        ("3-upu", ["z=0.3:-0.1:41"]),  # a line through the base-plane singularity
        ("verne", ["y=-0.05:0.3:30"]),  # a line across Eq. (27) = 0 and out of reach
        ("3-upu", ["x=-0.05:0.05:3", "z=0.1:-0.05:4", "y=-0.02:0.02:3"]),  # three axes
    ],
    ids=["3-upu-line", "verne-line", "3-upu-box"],
)
def test_lines_and_boxes_give_the_per_pose_verdicts(name: str, ranges: list[str]) -> None:
    robot = load(ROBOTS_DIR / f"{name}.yaml")
    grid = grid_from_ranges(ranges, robot)
    batched = BatchEvaluator(robot).evaluate_grid(grid)
    expected = per_pose(robot, grid)
    kinds = {r.kind for r in batched}
    assert len(kinds) > 1, kinds  # the path crosses a singularity or leaves the workspace
    for got, want in zip(batched, expected, strict=True):
        assert want is not None
        assert_same_row(got, want)


def test_batch_covers_the_paper_robots_and_says_which_it_does_not() -> None:
    supported = {
        name: BatchEvaluator(load(ROBOTS_DIR / f"{name}.yaml")).supported for name in GRIDS
    }
    assert supported["3-upu"] and supported["delta-linear"] and supported["verne"]
    # Overconstrained robots (couple systems of dimension two) are evaluated per pose.
    assert not supported["mcgill-smg"] and not supported["orthoglide"]


def test_two_workers_give_the_same_rows_in_the_same_order() -> None:
    from gcasing import scan

    robot = load(ROBOTS_DIR / "3-upu.yaml")
    grid = grid_from_ranges(["x=-0.03:0.03:30", "y=-0.03:0.03:30", "z=0.32:0.36:24"], robot)
    assert len(grid.poses) >= scan._PARALLEL_POSES
    evaluator = BatchEvaluator(robot)
    one = evaluator.evaluate_grid(grid, workers=1)
    two = evaluator.evaluate_grid(grid, workers=2)
    assert [r.task for r in one] == [r.task for r in two]
    for a, b in zip(one, two, strict=True):
        assert (a.status, a.kind, a.klass, a.det, a.sigma_ratio) == (
            b.status, b.kind, b.klass, b.det, b.sigma_ratio,
        )  # fmt: skip
        assert a.conditions() == b.conditions()


# --- the closed forms of the batch against the SVDs they stand in for -----------------------


def _rows(rng, n, k, near=0.0):  # type: ignore[no-untyped-def]
    """n stacks of k screw rows; with ``near`` the last row is within ``near`` of the span."""
    rows = rng.normal(size=(n, k, 6))
    if near:
        mix = rng.normal(size=(n, k - 1))
        rows[:, -1] = np.einsum("nk,nki->ni", mix, rows[:, :-1])
        rows[:, -1] += near * np.logspace(-14, 0, n)[:, None] * rng.normal(size=(n, 6))
    return rows


def test_two_row_orthonormal_decides_rank_as_the_svd_and_spans_the_rows() -> None:
    from gcasing.scan import _orthonormal, _scaled

    rng = np.random.default_rng(11)
    rows = np.concatenate([_rows(rng, 400, 2), _rows(rng, 400, 2, near=1.0)])
    basis, rank, _ = _orthonormal(rows, 0.3, 1e-9)
    d = _scaled(rows, 0.3)
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    sigma = np.linalg.svd(d, compute_uv=False)
    np.testing.assert_array_equal(rank, np.sum(sigma > 1e-9 * sigma[:, :1], axis=1))
    assert set(rank.tolist()) == {1, 2}
    unit = _scaled(basis, 0.3)
    full = rank == 2
    np.testing.assert_allclose(
        np.einsum("nai,nbi->nab", unit, unit)[full],
        np.broadcast_to(np.eye(2), (full.sum(), 2, 2)),
        atol=1e-12,
    )
    # The rows lie in the span of the basis.
    projected = np.einsum("nai,nbi,nbj->naj", d, unit, unit)
    np.testing.assert_allclose(projected[full], d[full], atol=1e-9)


def test_subset_reciprocal_has_the_svd_null_space_and_rank() -> None:
    from gcasing.scan import _reciprocal, _scaled

    rng = np.random.default_rng(12)
    rows = _rows(rng, 300, 6, near=1.0)  # six screws, the last nearly in the span of five
    basis, rank, smallest, _ = _reciprocal(rows, 0.3, 1e-9, subset=[0, 1, 2, 3, 4])
    reference, rank_svd, _, _ = _reciprocal(rows, 0.3, 1e-9)
    # Where the left-out screw is at rounding level from the span, both find rank 5 and
    # the same null direction; elsewhere the subset path reports a rank other than 5.
    five = rank == 5
    assert five.sum() > 10 and (~five).sum() > 10
    assert np.all(rank_svd[five] == 5)
    cosine = np.abs(np.einsum("ni,ni->n", basis[five, 5], reference[five, 5]))
    cosine /= np.linalg.norm(basis[five, 5], axis=1) * np.linalg.norm(reference[five, 5], axis=1)
    np.testing.assert_allclose(cosine, 1.0, atol=1e-9)
    # The bound handed on is the subset's smallest singular value: at most the whole
    # matrix's fifth (interlacing), of the normalised scaled rows.
    d = _scaled(rows, 0.3)
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    sigma = np.linalg.svd(d, compute_uv=False)
    assert np.all(smallest[five] <= sigma[five, 4] * (1 + 1e-12))
    assert np.all(smallest[five] > 0)


def test_chain_rank_bound_agrees_with_the_svd_across_a_leg_singularity() -> None:
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    evaluator = BatchEvaluator(robot)
    assert evaluator.plan is not None
    from gcasing.scan import _FALLBACK_RANK, _rank, _reciprocal, _settled

    leg = evaluator.plan.legs[0]
    home = evaluator.home.assembly
    assert home is not None
    screws = np.repeat(home.chains[leg.chains[0]].stacked()[None], 200, axis=0)
    # Tilt the actuated screw towards the span of the passive ones, down to rounding.
    passive = screws[:, leg.passive[0]]
    inside = np.einsum("nk,nki->ni", np.ones((200, passive.shape[1])), passive)
    acting = leg.acting[0][0][0]
    t = np.logspace(-16, 0, 200)[:, None]
    screws[:, acting] = (1 - t) * inside + t * screws[:, acting]
    basis, _, smallest, _ = _reciprocal(passive, robot.length_scale, 1e-9, leg.independent[0])
    got = evaluator._chain_rank(screws, leg, 0, basis[:, leg.locked_rank[0] :], smallest)
    # The batch vouches for the home rank exactly where the SVD finds it, clearly: its
    # singular value at least the fallback margin (elsewhere the per-pose path decides).
    rank, relative = _rank(screws, robot.length_scale, 1e-9)
    want = (rank == leg.chain_rank[0]) & _settled(relative, leg.chain_rank[0])
    np.testing.assert_array_equal(got, want)
    assert got.any() and not got.all()
    assert np.all(rank[got] == leg.chain_rank[0])
    assert np.all(relative[got, leg.chain_rank[0] - 1] >= _FALLBACK_RANK)


@pytest.mark.parametrize("name", ["3-upu", "verne", "mcgill-smg"])
def test_pose_lists_give_the_per_pose_rows(name: str) -> None:
    from gcasing.errors import GcasingError

    robot = load(ROBOTS_DIR / f"{name}.yaml")
    home = robot.home_task()
    rng = np.random.default_rng(5)
    first, second = robot.task[0], robot.task[1]
    items: list[dict[str, float] | GcasingError] = []
    for k in range(40):
        # Jumps of a few centimetres, a stretch through a singular or unreachable
        # region, a pose outside any reach, and an unreadable row.
        step = 0.02 * robot.length_scale / 0.3
        pose = {first: home[first] + step * rng.normal(), second: home[second] + step * k / 8}
        items.append(pose)
    items[7] = GcasingError("row 8: 'x' is not a number")
    items[12] = {first: home[first] + 50.0 * robot.length_scale}
    items[20] = {"z": 0.0} if name == "3-upu" else items[20]  # legs in the base plane
    batched = BatchEvaluator(robot).evaluate_list(items).rows()
    expected = rows_per_pose(Analyzer(robot), items, range(len(items)))
    statuses = {r.status for r in expected}
    assert statuses >= {"assembled", "invalid"}
    assert "unreachable" in statuses or name == "3-upu"  # its prismatic legs reach anywhere
    if name == "3-upu":
        assert expected[20].kind == "constraint"
    for got, want in zip(batched, expected, strict=True):
        assert_same_row(got, want)
