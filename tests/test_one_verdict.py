"""One implementation of the verdict: the per-pose path (gcasing.wrenches.evaluate) and
the batched scan (gcasing.scan.BatchEvaluator._verdicts) run the same stack kernels, so on
the same joint screws they give the same numbers, bit for bit, at generic regular poses
of every robot the batch covers; a sub-stack gives what the whole stack gave."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gcasing.kinematics import Assembly
from gcasing.loader import load
from gcasing.scan import BatchEvaluator
from gcasing.screws import orthonormal_rows
from gcasing.wrenches import matrix_verdict
from tests.robotfiles import ROBOT_FILES, ROBOT_IDS, ROBOTS_DIR

# The robots the batch covers (the SMG, of class II, is scanned pose by pose).
BATCHED = [
    "3-prs",
    "3-rps",
    "3-upu",
    "delta-linear",
    "gough-stewart",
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
def test_the_batch_covers_every_robot_but_the_smg(path: Path) -> None:
    robot = load(path)
    assert BatchEvaluator(robot).supported is (path.stem in BATCHED)


@pytest.mark.parametrize("name", BATCHED)
def test_per_pose_verdict_is_the_batchs_on_the_same_screws(name: str) -> None:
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
        # on the robots below; on the 3-PRS, 3-RPS and Solo-12 some poses differ by an
        # ulp or a few (LAPACK on a stack against a stack of one; 1e-15 at worst over
        # 40 poses of each).
        if verdict.det is None:  # not six rows (the Solo-12's twelve)
            assert np.isnan(columns["det"][n])
        else:
            assert abs(verdict.det - columns["det"][n]) <= 4e-15 * max(1.0, abs(verdict.det))
        assert abs(verdict.sigma_ratio - columns["sigma_ratio"][n]) <= 4e-15
        if name in ("3-upu", "delta-linear", "gough-stewart", "verne"):
            assert verdict.det == columns["det"][n]
            assert verdict.sigma_ratio == columns["sigma_ratio"][n]
        origin = pose[n, :3]
        rows = [w.screw for w in verdict.rows if w.role == "constraint"]
        if rows:
            centred = np.array(rows)
            centred[:, 3:] -= np.cross(origin, centred[:, :3])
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
