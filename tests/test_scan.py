"""The batched scan path against the per-pose path, on every robot, across singularities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcasing.engine.per_pose import per_pose_blocks, rows_per_pose
from gcasing.engine.scan import BatchEvaluator, ScanRow
from gcasing.io.poses import grid_from_ranges
from gcasing.model.loader import load
from gcasing.verdict.analysis import Analyzer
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
    from gcasing.engine import scan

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
        # Lines the closed forms solve as one stack, across the constraint cylinder
        # x² + y² = 4(a − b)² and out of the Delta's reach.
        ("3-upu", ["x=0.0:0.4:41"]),
        ("delta-linear", ["x=-0.6:0.6:49"]),
    ],
    ids=["3-upu-line", "verne-line", "3-upu-box", "3-upu-cylinder-line", "delta-line"],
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


@pytest.mark.parametrize(
    ("name", "ranges"),
    [
        # Steps of a third of the reach, in and out of the workspace: the comb's predictor
        # (the slab before) lies nearer another working mode than the walk's last pose.
        ("delta-linear", ["x=-0.3:0.3:5", "y=-0.3:0.3:5", "z=-0.3:0.5:5"]),
        # Two working modes of the Orthoglide's z leg give the poses x = y = 0 the same
        # screws and the next poses different verdicts: the walk must keep its own mode.
        ("orthoglide", ["x=-0.3:0.3:9", "y=-0.3:0.3:9", "z=-0.3:0.3:5"]),
    ],
    ids=["delta-linear", "orthoglide"],
)
def test_coarse_grids_keep_the_walks_working_modes(name: str, ranges: list[str]) -> None:
    """Closed-form legs take each leg's working mode nearest a start: a batch pose whose
    mode is not the one nearest the walk's last pose (ClosedForm.follows), or whose
    assembly equals the per-pose one only in its screws, goes per pose, so the rows are
    the per-pose walk's (before, 2 of these 125 Delta-linear rows differed, and 9 of
    these 405 Orthoglide rows without the check on joint values, det off by up to a
    factor 46)."""
    robot = load(ROBOTS_DIR / f"{name}.yaml")
    grid = grid_from_ranges(ranges, robot)
    evaluator = BatchEvaluator(robot)
    batched = evaluator.evaluate_grid(grid)
    expected = per_pose(robot, grid)
    assert {r.status for r in batched} == {"assembled", "unreachable"}
    assert 0 < evaluator.fallbacks < len(batched)  # some poses are the batch's
    for got, want in zip(batched, expected, strict=True):
        assert want is not None
        assert_same_row(got, want)


def test_batch_covers_the_paper_robots_and_says_which_it_does_not() -> None:
    supported = {
        name: BatchEvaluator(load(ROBOTS_DIR / f"{name}.yaml")).supported for name in GRIDS
    }
    assert supported["3-upu"] and supported["delta-linear"] and supported["verne"]
    # So are the overconstrained ones (the Orthoglide's six constraint couples span
    # three, the SMG's four span two), every robot of the paper.
    assert supported["orthoglide"] and supported["mcgill-smg"]


def test_two_workers_give_the_same_rows_in_the_same_order() -> None:
    from gcasing.engine import workers

    robot = load(ROBOTS_DIR / "3-upu.yaml")
    grid = grid_from_ranges(["x=-0.03:0.03:30", "y=-0.03:0.03:30", "z=0.32:0.36:24"], robot)
    assert len(grid.poses) >= workers.PARALLEL_POSES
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
    from gcasing.verdict.screw_systems import orthonormal_rows, scaled_rows

    rng = np.random.default_rng(11)
    rows = np.concatenate([_rows(rng, 400, 2), _rows(rng, 400, 2, near=1.0)])
    basis, rank, relative = orthonormal_rows(rows, 0.3, 1e-9)
    d = scaled_rows(rows, 0.3)
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    sigma = np.linalg.svd(d, compute_uv=False)
    np.testing.assert_array_equal(rank, np.sum(sigma > 1e-9 * sigma[:, :1], axis=1))
    assert set(rank.tolist()) == {1, 2}
    # The closed form's singular-value ratio is the SVD's, to rounding of the larger one.
    np.testing.assert_allclose(relative[:, 1], sigma[:, 1] / sigma[:, 0], rtol=1e-6, atol=1e-15)
    unit = scaled_rows(basis, 0.3)
    full = rank == 2
    np.testing.assert_allclose(
        np.einsum("nai,nbi->nab", unit, unit)[full],
        np.broadcast_to(np.eye(2), (full.sum(), 2, 2)),
        atol=1e-12,
    )
    # The rows lie in the span of the basis.
    projected = np.einsum("nai,nbi,nbj->naj", d, unit, unit)
    np.testing.assert_allclose(projected[full], d[full], atol=1e-9)


@pytest.mark.parametrize("k", [4, 5, 6])
def test_reciprocal_rows_are_reciprocal_and_rank_is_the_svds(k: int) -> None:
    """The pivoted QR (and the SVD where it cannot prove the rank) against numpy's SVD of
    the unit screws: the same rank, bounds that hold, a reciprocal orthonormal system;
    screws from independent to dependent down to rounding, and structurally dependent
    ones (a repeated row, as a rod's idle spin repeats a sphere's)."""
    from gcasing.verdict.screw_systems import reciprocal_products, reciprocal_rows, scaled_rows

    rng = np.random.default_rng(12)
    rows = _rows(rng, 300, k, near=1.0)  # the last row nearly in the span of the others
    rows[:40, -1] = rows[:40, 0] * 2.0  # structurally dependent: a repeated line
    basis, rank, floor, beyond = reciprocal_rows(rows, 0.3, 1e-9)
    d = scaled_rows(rows, 0.3)
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    reference = np.linalg.svd(d, compute_uv=False)
    relative = reference / reference[:, :1]
    np.testing.assert_array_equal(rank, np.sum(reference > 1e-9 * reference[:, :1], axis=1))
    assert len(set(rank.tolist())) == 2
    every = np.arange(len(rows))
    padded = np.concatenate([np.ones((len(rows), 1)), relative, np.zeros((len(rows), 1))], 1)
    assert np.all(floor <= padded[every, rank] * (1 + 1e-12) + 1e-15)
    assert np.all(beyond >= padded[every, rank + 1] * (1 - 1e-9) - 1e-15)
    assert np.all(floor[:40] > 0.0) and np.all(beyond[:40] <= 1e-12)
    # Rows past the rank are reciprocal to every unit screw (scaled metric) up to the
    # singular values dropped, and orthonormal.
    for n in range(len(rows)):
        unit = scaled_rows(basis[n, rank[n] :], 0.3)
        products = reciprocal_products(unit[None], d[n][None])[0]
        dropped = reference[n, rank[n]] if rank[n] < min(k, 6) else 0.0
        assert np.abs(products).max(initial=0.0) <= dropped + 1e-12
        np.testing.assert_allclose(unit @ unit.T, np.eye(len(unit)), atol=1e-12)


def test_chain_rank_bound_agrees_with_the_svd_across_a_leg_singularity() -> None:
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    evaluator = BatchEvaluator(robot)
    assert evaluator.plan is not None
    from gcasing.verdict.leg_systems import _chain_rank_clear
    from gcasing.verdict.lines import CLEAR_RANK
    from gcasing.verdict.lines import settled as _settled
    from gcasing.verdict.screw_systems import orthonormal_rows, reciprocal_rows

    leg = evaluator.plan.legs[0]
    home = evaluator.home.assembly
    assert home is not None
    screws = np.repeat(home.chains[leg.chains[0]].stacked()[None], 200, axis=0)
    # Tilt the actuated screw towards the span of the passive ones, down to rounding.
    passive = screws[:, list(leg.layout.passive[0])]
    inside = np.einsum("nk,nki->ni", np.ones((200, passive.shape[1])), passive)
    acting = leg.layout.acting[0][0][0]
    t = np.logspace(-16, 0, 200)[:, None]
    screws[:, acting] = (1 - t) * inside + t * screws[:, acting]
    r, chain_rank = leg.ranks.locked[0], leg.ranks.chains[0]
    scale = robot.length_scale
    basis, _, floor, _ = reciprocal_rows(passive, scale, 1e-9)
    got = _chain_rank_clear(screws, leg.layout, 0, leg.ranks, basis[:, r:], floor, scale, 1e-9)
    # The batch vouches for the home rank exactly where the SVD finds it, clearly: its
    # singular value at least the fallback margin (elsewhere the per-pose path decides).
    _, rank, relative = orthonormal_rows(screws, scale, 1e-9)
    want = (rank == chain_rank) & _settled(relative, chain_rank)
    np.testing.assert_array_equal(got, want)
    assert got.any() and not got.all()
    assert np.all(rank[got] == chain_rank)
    assert np.all(relative[got, chain_rank - 1] >= CLEAR_RANK)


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


def _serpentine_reference(shape: tuple[int, ...]) -> list[int]:
    """The boustrophedon walk built recursively: slab after slab of the first axis,
    every other one walked backwards."""
    if len(shape) == 1:
        return list(range(shape[0]))
    inner, size = _serpentine_reference(shape[1:]), math.prod(shape[1:])
    return [i * size + k for i in range(shape[0]) for k in (inner if i % 2 == 0 else inner[::-1])]


def test_serpentine_stretches_are_the_recursive_walk() -> None:
    from gcasing.io.poses import serpentine

    rng = np.random.default_rng(11)
    for _ in range(200):
        shape = tuple(int(n) for n in rng.integers(1, 6, size=rng.integers(1, 5)))
        walk = _serpentine_reference(shape)
        assert serpentine(shape).tolist() == walk
        begin = int(rng.integers(0, len(walk) + 1))
        end = int(rng.integers(begin, len(walk) + 1))
        assert serpentine(shape, begin, end).tolist() == walk[begin:end]
        cells = np.array(np.unravel_index(walk, shape)).T
        assert np.all(np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1)  # neighbours


def test_grid_values_are_linspace_without_making_the_axes() -> None:
    robot = load(ROBOTS_DIR / "3-upu.yaml")
    rng = np.random.default_rng(12)
    for _ in range(50):
        start, stop = (float(v) for v in rng.normal(size=2))
        count = int(rng.integers(1, 40))
        grid = grid_from_ranges([f"x={start!r}:{stop!r}:{count}", "z=0.3:0.3:2"], robot)
        values = grid.task_values(np.arange(grid.size))
        np.testing.assert_array_equal(values["x"], np.repeat(np.linspace(start, stop, count), 2))
        np.testing.assert_array_equal(values["z"], 0.3)
    huge = grid_from_ranges(["z=0.3:0.4:1000000000", "x=-0.1:0.1:10000"], robot)
    assert huge.size == 10**13
    assert huge.poses[-1] == pytest.approx({"x": 0.1, "y": 0.0, "z": 0.4})
    # The last slab (odd, 10^9 - 1) is walked backwards: it ends at its first pose.
    assert huge.walk(10**13 - 2, 10**13).tolist() == [10**13 - 10**4 + 1, 10**13 - 10**4]


@pytest.mark.parametrize("count", ["1e9", "10_000", "-3", "+5", "2.0", "0x10", "", "٣"])
def test_a_range_count_is_digits(count: str) -> None:
    from gcasing.io.poses import PoseInputError

    robot = load(ROBOTS_DIR / "3-upu.yaml")
    with pytest.raises(PoseInputError, match=r"count .* is not a whole number written in digits"):
        grid_from_ranges([f"z=0.3:0.4:{count}"], robot)


def test_a_grid_beyond_max_poses_is_refused() -> None:
    from gcasing.io.poses import MAX_POSES, PoseInputError

    robot = load(ROBOTS_DIR / "3-upu.yaml")
    grid_from_ranges([f"z=0.3:0.4:{MAX_POSES}"], robot)  # at the bound: a grid
    with pytest.raises(PoseInputError, match=r"more than 1e\+15 poses"):
        grid_from_ranges([f"z=0.3:0.4:{10**8}", f"x=0:0.1:{10**8}"], robot)
    with pytest.raises(PoseInputError, match=r"more than 1e\+15 poses"):
        grid_from_ranges(["z=0.3:0.4:" + "9" * 5000], robot)


@pytest.mark.parametrize(
    ("name", "ranges"),
    [
        ("3-upu", ["z=0.2:-0.05:6", "x=-0.05:0.05:5", "y=-0.02:0.02:3"]),
        ("3-upu", ["y=-0.02:0.02:3", "z=0.2:-0.05:6", "x=-0.05:0.05:5"]),
        ("3-upu", ["x=-0.05:0.05:5", "y=-0.02:0.02:3", "z=0.2:-0.05:6"]),
        ("verne", ["y=-0.05:0.3:8", "x=-0.05:0.05:5"]),
        ("mcgill-smg", ["x=0.15:0.3:6", "y=0.25:0.35:5"]),  # the per-pose path
    ],
    ids=["3-upu-zxy", "3-upu-yzx", "3-upu-xyz", "verne-yx", "mcgill-smg"],
)
@pytest.mark.parametrize("cap", [1, 4])
def test_cut_slabs_give_the_per_pose_rows_along_their_walk(
    name: str, ranges: list[str], cap: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Slabs cut to ``cap`` poses (a comb of slabs) give the per-pose path's rows along
    the same walk, and the verdicts of whole slabs in the same order (det up to its
    sign: past a singular pose the sign follows the walk)."""
    from gcasing.engine import scan, slabs

    robot = load(ROBOTS_DIR / f"{name}.yaml")
    grid = grid_from_ranges(ranges, robot)
    whole = BatchEvaluator(robot).evaluate_grid(grid)
    monkeypatch.setattr(slabs, "SLAB_POSES", cap)
    monkeypatch.setattr(scan, "_SLAB_BATCH", 1)
    assert slabs.depth_of(grid.shape) > 1
    cut = BatchEvaluator(robot).evaluate_grid(grid)
    blocks = per_pose_blocks(Analyzer(robot), grid, depth=slabs.slab_depth(grid.shape))
    walked = [r for block in blocks for r in block.rows()]
    assert len(cut) == len(walked) == len(whole) == grid.size
    signs = {r.det > 0 for r in whole if r.det}
    kinds = {r.kind for r in whole} | {r.status for r in whole}
    assert len(kinds) > 2 or len(signs) == 2  # the grid crosses something
    for got, want, other in zip(cut, walked, whole, strict=True):
        assert_same_row(got, want)
        assert (got.status, got.kind, got.klass) == (other.status, other.kind, other.klass)
        if other.det is not None:
            assert abs(got.det) == pytest.approx(abs(other.det), rel=1e-9, abs=1e-14)
