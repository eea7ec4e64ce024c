"""One implementation of the verdict: the per-pose path (gcasing.wrenches.evaluate) and
the batched scan (gcasing.engine.scan.BatchEvaluator._verdicts) run the same stack kernels, so on
the same joint screws they give the same numbers, bit for bit, at generic regular poses
of every robot the batch covers; a sub-stack gives what the whole stack gave."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gcasing.engine.scan import BatchEvaluator
from gcasing.kinematics.assembled import Assembly
from gcasing.model.loader import load
from gcasing.verdict.jacobian import matrix_verdict
from gcasing.verdict.screw_systems import orthonormal_rows
from tests.robotfiles import ROBOT_FILES, ROBOT_IDS, ROBOTS_DIR

# The batch covers every bundled robot.
BATCHED = [
    "3-prs",
    "3-rps",
    "3-upu",
    "delta-linear",
    "gough-stewart",
    "mcgill-smg",
    "orthoglide",
    "solo12-stance",
    "verne",
]


def _with_screws(assembly: Assembly, screws: list[np.ndarray], n: int) -> Assembly:
    """``assembly`` with every chain's joint screws replaced by pose ``n`` of ``screws``
    (the batch's, per chain, in the rows of Kinematics.screws)."""
    chains = []
    for chain, rows in zip(assembly.chains, screws, strict=True):
        bounds = np.cumsum([0] + [j.screws.shape[0] for j in chain.joints])
        joints = tuple(
            dataclasses.replace(j, screws=rows[n, bounds[i] : bounds[i + 1]])
            for i, j in enumerate(chain.joints)
        )
        chains.append(dataclasses.replace(chain, joints=joints))
    return dataclasses.replace(assembly, chains=tuple(chains))


def _generic_poses(evaluator: BatchEvaluator, count: int, seed: int) -> list[Assembly]:
    """Per-pose assemblies at random task poses near home (a few per cent of the length
    scale, a few degrees), away from any symmetry of the home pose."""
    robot = evaluator.robot
    rng = np.random.default_rng(seed)
    home = robot.home_task()
    out = []
    for _ in range(4 * count):
        task = {
            name: value
            + (0.04 * robot.length_scale if name in "xyz" else 0.06) * float(rng.uniform(-1, 1))
            for name, value in home.items()
        }
        assembly = evaluator.kinematics.assemble(task)
        if assembly.ok and not assembly.working_mode:
            out.append(assembly)
        if len(out) == count:
            break
    return out


@pytest.mark.parametrize("path", ROBOT_FILES, ids=ROBOT_IDS)
def test_the_batch_covers_every_bundled_robot(path: Path) -> None:
    robot = load(path)
    assert BatchEvaluator(robot).supported is (path.stem in BATCHED)


@pytest.mark.parametrize("engine", ["numpy", "compiled"])
@pytest.mark.parametrize("name", BATCHED)
def test_per_pose_verdict_is_the_batchs_on_the_same_screws(
    name: str, engine: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The numpy batch runs the per-pose path's operations; the compiled verdict
    # (gcasing.engine.compiled, where it covers the plan) the same formulas in loops.
    monkeypatch.setenv("GCASING_ENGINE", engine)
    evaluator = BatchEvaluator(load(ROBOTS_DIR / f"{name}.yaml"))
    assemblies = _generic_poses(evaluator, 12, seed=7)
    assert len(assemblies) >= 8
    q = np.array([a.q for a in assemblies])
    pose = np.array([a.pose for a in assemblies])
    columns = evaluator._verdicts(q, pose)
    regular = columns["regular"]
    assert regular.sum() >= 6  # generic poses near home: most are vouched for
    screws = evaluator.batch.screws(q, pose)
    for n, assembly in enumerate(assemblies):
        if not regular[n]:
            continue
        verdict = evaluator.analyzer.evaluate(_with_screws(assembly, screws, n))
        assert verdict.kind == "none"
        # The same operations on the same inputs: equal to the last bits. Bit for bit
        # on the robots below; on the 3-PRS, 3-RPS, Solo-12 and SMG some poses differ by
        # an ulp or a few (LAPACK on a stack against a stack of one; 4.4e-15 at worst
        # over 12 poses of each). The compiled verdict's operations are its own (loops, a
        # Householder QR, an LU): to 1e-12 (2e-13 at worst on the VERNE's 12 poses).
        bound = 1e-14 if evaluator.coded is None else 1e-12
        if verdict.det is None:  # not six rows (the Solo-12's twelve)
            assert np.isnan(columns["det"][n])
        else:
            assert abs(verdict.det - columns["det"][n]) <= bound * max(1.0, abs(verdict.det))
        assert abs(verdict.sigma_ratio - columns["sigma_ratio"][n]) <= bound
        if name in ("3-upu", "delta-linear", "gough-stewart", "verne") and evaluator.coded is None:
            assert verdict.det == columns["det"][n]
            assert verdict.sigma_ratio == columns["sigma_ratio"][n]
        origin = pose[n, :3]
        rows = [w.screw for w in verdict.rows if w.role == "constraint"]
        if rows:
            centred = np.array(rows)
            centred[:, 3:] -= np.cross(origin, centred[:, :3])
            plan = evaluator.plan
            assert plan is not None
            chosen = plan.principal is not None or any(
                sum(leg.ranks.couples) >= 2 for leg in plan.legs
            )
            if evaluator.coded is not None and chosen:
                # The compiled verdict's rows of a couple space (an SVD's null space, any
                # orthonormal basis: LAPACK's choice) may be another basis of it, with
                # the same orientation (tests/test_engine.py, _assert_same_spans).
                theirs = columns["constraints"][n].copy()
                centred[:, 3:] /= evaluator.robot.length_scale
                theirs[:, 3:] /= evaluator.robot.length_scale
                np.testing.assert_allclose(centred.T @ centred, theirs.T @ theirs, atol=1e-13)
                assert np.linalg.det(centred @ theirs.T) > 0.5
            else:
                np.testing.assert_allclose(centred, columns["constraints"][n], rtol=0, atol=1e-14)
        # And the class conditions the batch computes are the per-pose classification's.
        conditions = evaluator.analyzer.classify(verdict).conditions()
        # (The same formulas; the per-pose lines are moved to the world frame and back,
        # so they agree to rounding; signs follow orientations, which the scan's walk
        # sets.)
        assert evaluator.plan is not None
        if evaluator.plan.klass == "I":
            for key in ("actuation", "constraint"):
                np.testing.assert_allclose(
                    abs(conditions[key].value), abs(columns[key][n]), rtol=1e-12, atol=1e-15
                )
        if evaluator.plan.klass == "II":
            for key in ("planes", "degenerate_plane"):
                for got, want in (
                    (columns[f"II.{key}"][n], conditions[key].value),
                    (columns[f"II.{key}_unit"][n], conditions[key].unit),
                ):
                    np.testing.assert_allclose(abs(want), abs(got), rtol=1e-9, atol=1e-13)
        if evaluator.plan.klass == "III":
            for key in ("eq27", "N", "tu", "tuba", "tudc"):
                np.testing.assert_allclose(
                    abs(conditions[key].value),
                    abs(columns[f"III.{key}"][n]),
                    rtol=1e-9,
                    atol=1e-13,
                )
    # A sub-stack (what the walk sends back, or a worker's share) gives the same columns.
    part = np.flatnonzero(np.arange(len(q)) % 3 == 1)
    alone = evaluator._verdicts(q[part], pose[part])
    for key in ("det", "sigma_ratio", "regular", "constraints"):
        np.testing.assert_array_equal(alone[key], columns[key][part])


def test_matrix_verdict_takes_the_svd_below_its_guard_and_agrees_above() -> None:
    """The 6 x 6 σ-ratio from the Gram matrix's eigenvalues against the SVD's: within
    ε κ² of it above the guard; below it (singular and near-singular matrices) exactly
    the SVD's, so a singular pose's σ-ratio is the SVD's."""
    rng = np.random.default_rng(3)
    n = 400
    u, _ = np.linalg.qr(rng.normal(size=(n, 6, 6)))
    v, _ = np.linalg.qr(rng.normal(size=(n, 6, 6)))
    spectrum = np.ones((n, 6))
    spectrum[:, 5] = np.logspace(-16, 0, n)  # σ-ratios from 1e-16 to 1
    spectrum[:, 1:5] = rng.uniform(0.2, 1.0, size=(n, 4))
    matrix = np.einsum("nij,nj,njk->nik", u, spectrum, v)
    sigma, ratio, rank, det = matrix_verdict(matrix, 1e-9)
    reference = np.linalg.svd(matrix, compute_uv=False)
    want = reference[:, 5] / reference[:, 0]
    low = want < 1e-3
    assert low.sum() > 50 and (~low).sum() > 50
    np.testing.assert_array_equal(sigma[low], reference[low])
    np.testing.assert_array_equal(ratio[low], want[low])
    error = np.abs(ratio[~low] - want[~low])
    assert np.all(error <= 1e-15 / want[~low] + 1e-15)
    np.testing.assert_allclose(det, np.linalg.det(matrix), rtol=0, atol=0)
    np.testing.assert_array_equal(rank, np.sum(reference > 1e-9 * reference[:, :1], axis=1))


def test_orthonormal_rows_of_one_pose_are_its_rows_in_a_stack() -> None:
    """Per pose the kernels run on a stack of one: the answer for a pose does not depend
    on what else is in its stack."""
    rng = np.random.default_rng(9)
    for k in (1, 2, 3, 5):
        rows = rng.normal(size=(50, k, 6))
        basis, rank, relative = orthonormal_rows(rows, 0.4, 1e-9)
        for n in (0, 17, 49):
            one = orthonormal_rows(rows[n : n + 1], 0.4, 1e-9)
            np.testing.assert_array_equal(one[0][0], basis[n])
            assert one[1][0] == rank[n]
            np.testing.assert_array_equal(one[2][0], relative[n])


def test_cross_is_numpys_bit_for_bit() -> None:
    """gcasing._arrays.cross stands in for np.cross in the verdict's kernels (for speed
    on stacks of one): the same operations, so the same bits, broadcast alike."""
    from gcasing._arrays import cross

    rng = np.random.default_rng(2)
    for left, right in [((3,), (3,)), ((40, 3), (40, 3)), ((8, 1, 3), (8, 5, 3)), ((3,), (9, 3))]:
        a, b = rng.normal(size=left), rng.normal(size=right)
        np.testing.assert_array_equal(cross(a, b), np.cross(a, b))


# --- the constraint-line stage on stacks ---------------------------------------------------


def _projector(rows: np.ndarray, scale: float) -> np.ndarray:
    """The orthogonal projector onto the span of screw rows (k, 6), coordinates (s, m/L)."""
    d = rows.copy()
    d[:, 3:] /= scale
    _, sigma, vt = np.linalg.svd(d, full_matrices=False)
    span = vt[sigma > 1e-9 * sigma[0]]
    return np.asarray(span.T @ span)


def _systems(rng: np.random.Generator, n: int, couples: int, lines: int, scale: float):  # type: ignore[no-untyped-def]
    """n screw systems, each spanned by ``couples`` random couples and ``lines`` random
    lines (points within 2 L), given as random invertible mixtures of them (so no row
    is a line or a couple)."""
    out = []
    for _ in range(n):
        rows = []
        for _ in range(couples):
            rows.append(np.r_[np.zeros(3), scale * oracles_unit(rng.normal(size=3))])
        for _ in range(lines):
            s = oracles_unit(rng.normal(size=3))
            rows.append(np.r_[s, np.cross(2 * scale * rng.uniform(-1, 1, 3), s)])
        k = len(rows)
        mix = rng.normal(size=(k, k)) + 2 * np.eye(k)
        out.append(mix @ np.array(rows))
    return np.array(out)


def oracles_unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v / np.linalg.norm(v))


@pytest.mark.parametrize(("couples", "lines"), [(2, 0), (0, 2), (1, 1), (2, 1), (1, 2), (3, 0)])
def test_constraint_lines_span_the_system_as_couples_then_lines(couples: int, lines: int) -> None:
    """lines.constraint_lines (the per-pose path's with N = 1, the batch's on stacks):
    the rows span the system (projectors equal), its couples first, then zero-pitch lines,
    the orientation canonical; a stack gives what each system alone gives, bit for bit."""
    from gcasing.verdict.lines import _REFERENCE_FRAME, constraint_lines, pitches

    scale = 0.4
    rng = np.random.default_rng(couples * 10 + lines)
    systems = _systems(rng, 30, couples, lines, scale)
    r = couples + lines
    stacked, rank, direction_rank, clear = constraint_lines(systems, scale, 1e-9, r, lines)
    assert stacked.shape == (30, r, 6) and (rank, direction_rank) == (r, lines)
    if lines >= 2 and r >= 3:
        # A line found in a coset of several screws not all couples: never vouched for
        # (lines_in_coset; the per-pose path decides these systems).
        assert not clear.any()
    else:
        assert clear.sum() >= 25  # random systems: nearly all clear
    for n in range(30):
        alone, rank_n, direction_n, _ = constraint_lines(systems[n : n + 1], scale, 1e-9)
        assert (rank_n, direction_n) == (r, min(lines, 3))
        np.testing.assert_array_equal(alone[0], stacked[n])
        np.testing.assert_allclose(
            _projector(stacked[n], scale), _projector(systems[n], scale), atol=1e-10
        )
        h = pitches(stacked[n], scale)
        assert np.all(np.isinf(h[:couples]))  # the couples first
        if clear[n]:
            assert np.all(np.abs(h[couples:]) <= 1e-9 * scale)  # then lines
        d = stacked[n].copy()
        d[:, 3:] /= scale
        if r >= 2:
            assert np.linalg.det(d @ _REFERENCE_FRAME[:r].T) >= 0
        else:
            assert d[0] @ _REFERENCE_FRAME[0] >= 0


def test_constraint_lines_are_not_clear_where_the_rank_is_not_settled() -> None:
    """A system whose second row is within 1e-7 of the first's span: its structural rank 2
    is not vouched for (the per-pose path, at its tolerance or accuracy, may see 1)."""
    from gcasing.verdict.lines import constraint_lines

    scale = 0.4
    rng = np.random.default_rng(5)
    systems = _systems(rng, 4, 0, 2, scale)
    near = systems.copy()
    near[:, 1] = near[:, 0] + 1e-7 * near[:, 1]
    _, _, _, clear = constraint_lines(systems, scale, 1e-9, 2, 2)
    _, _, _, doubt = constraint_lines(near, scale, 1e-9, 2, 2)
    assert clear.all() and not doubt.any()


def test_principal_rows_are_an_orthonormal_basis_of_the_principal_span() -> None:
    """jacobian.principal_rows: orthonormal rows (dimensionless) spanning the k leading
    right singular vectors of the rows; the same on a stack as alone; for couples, |det|
    of a matrix built with them does not depend on the order of the rows given."""
    from gcasing.verdict.jacobian import principal_rows
    from gcasing.verdict.lines import normalised

    scale = 0.3
    rng = np.random.default_rng(9)
    n, k = 20, 3
    # Six couples spanning three dimensions (the Orthoglide's constraint rows), with a
    # rounding-level direction part.
    normals = rng.normal(size=(n, 6, 3))
    couples = np.concatenate([1e-17 * rng.normal(size=(n, 6, 3)), scale * normals], axis=2)
    basis, relative, chosen, clear = principal_rows(couples, k, scale)
    assert chosen == [0, 1, 2] and clear.all()
    again, _, _, clear_again = principal_rows(couples, k, scale, chosen)
    np.testing.assert_array_equal(again, basis)
    assert clear_again.all()
    forces = rng.normal(size=(n, 3, 6))
    for i in range(n):
        d = normalised(basis[i : i + 1], scale)[0]
        np.testing.assert_allclose(d @ d.T, np.eye(k), atol=1e-12)
        alone = principal_rows(couples[i : i + 1], k, scale)[0][0]
        np.testing.assert_array_equal(alone, basis[i])
        rows = normalised(couples[i : i + 1], scale)[0]
        _, _, vt = np.linalg.svd(rows)
        np.testing.assert_allclose(d.T @ d, vt[:k].T @ vt[:k], atol=1e-12)
        assert relative[i, k] <= 1e-15
        shuffled = principal_rows(couples[i : i + 1, ::-1], k, scale)[0][0]
        one = np.linalg.det(normalised(np.concatenate([basis[i], forces[i]])[None], scale)[0])
        two = np.linalg.det(normalised(np.concatenate([shuffled, forces[i]])[None], scale)[0])
        assert abs(one) == pytest.approx(abs(two), rel=1e-12)


def _leg_screws(evaluator: BatchEvaluator, q: np.ndarray, pose: np.ndarray) -> list[np.ndarray]:
    """Every chain's joint screws (N, rows, 6), moments about the platform point."""
    origin = pose[:, None, :3]
    out = []
    for rows in evaluator.batch.screws(q, pose):
        moved = rows.copy()
        moved[..., 3:] += np.cross(-origin, moved[..., :3])
        out.append(moved)
    return out


def _assert_stage_vouches_only_for_its_own_ranks(
    evaluator: BatchEvaluator, screws: list[np.ndarray], leg_index: int
) -> np.ndarray:
    """leg_stack on the stack with the home ranks is clear only at poses whose own ranks
    (leg_stack on each pose alone) are the home ones; there its lines are the pose's.
    Returns the clear mask."""
    from gcasing.verdict.leg_systems import leg_stack

    assert evaluator.plan is not None
    leg = evaluator.plan.legs[leg_index]
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    on_leg = [screws[k] for k in leg.chains]
    stack = leg_stack(on_leg, leg.layout, scale, tol, leg.subsets, leg.ranks)
    for n in range(len(stack.clear)):
        alone = leg_stack([s[n : n + 1] for s in on_leg], leg.layout, scale, tol, leg.subsets)
        if not stack.clear[n]:
            continue
        assert alone.ranks == leg.ranks, n
        np.testing.assert_allclose(alone.constraint[0], stack.constraint[n], rtol=0, atol=1e-14)
        for mine, theirs in zip(alone.actuation, stack.actuation, strict=True):
            np.testing.assert_allclose(mine[0], theirs[n], rtol=0, atol=1e-14)
    return stack.clear


@pytest.mark.parametrize("name", BATCHED)
def test_leg_stack_assumes_the_home_ranks_only_where_they_are_the_poses_own(name: str) -> None:
    evaluator = BatchEvaluator(load(ROBOTS_DIR / f"{name}.yaml"))
    assemblies = _generic_poses(evaluator, 8, seed=11)
    q = np.array([a.q for a in assemblies])
    pose = np.array([a.pose for a in assemblies])
    screws = _leg_screws(evaluator, q, pose)
    assert evaluator.plan is not None
    for leg_index in range(len(evaluator.plan.legs)):
        clear = _assert_stage_vouches_only_for_its_own_ranks(evaluator, screws, leg_index)
        assert clear.sum() >= len(clear) // 2  # generic poses near home: mostly clear


@pytest.mark.parametrize("name", ["3-upu", "3-rps", "verne", "mcgill-smg"])
def test_leg_stack_is_not_clear_where_a_chain_degenerates(name: str) -> None:
    # One leg's first actuated screw slid into the span of its chain's passive screws,
    # from a random direction (t = 1) down to rounding (t = 1e-16): the chain's rank drops
    # at the tolerance; the stage must stop vouching before its own decision changes.
    evaluator = BatchEvaluator(load(ROBOTS_DIR / f"{name}.yaml"))
    assert evaluator.plan is not None
    home = evaluator.home.assembly
    assert home is not None
    rng = np.random.default_rng(3)
    leg_index = int(rng.integers(len(evaluator.plan.legs)))
    leg = evaluator.plan.legs[leg_index]
    c = next(c for c, acting in enumerate(leg.layout.acting) if acting)
    screws = [
        np.repeat(s, 120, axis=0) for s in _leg_screws(evaluator, home.q[None], home.pose[None])
    ]
    rows = screws[leg.chains[c]]
    passive = rows[:, list(leg.layout.passive[c])]
    inside = np.einsum("k,nki->ni", rng.normal(size=passive.shape[1]), passive)
    acting = leg.layout.acting[c][0][0]
    t = np.logspace(-16, 0, 120)[:, None]
    rows[:, acting] = (1 - t) * inside + t * rows[:, acting]
    clear = _assert_stage_vouches_only_for_its_own_ranks(evaluator, screws, leg_index)
    from gcasing.verdict.leg_systems import leg_stack

    on_leg = [screws[k] for k in leg.chains]
    scale, tol = evaluator.robot.length_scale, evaluator.tol
    own = [
        leg_stack([s[n : n + 1] for s in on_leg], leg.layout, scale, tol, leg.subsets).ranks
        for n in range(120)
    ]
    # Both sides of the change are reached: ranks of their own below, clear above.
    assert any(r != leg.ranks for r in own)
    assert clear.any() and not clear.all()
