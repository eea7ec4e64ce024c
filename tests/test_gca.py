"""Tests of gcasing.verdict.gca: brackets, join and meet, the superbracket of Eq. (13)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcasing.errors import GeometryError
from gcasing.screws import line_from_point_direction, line_from_points, reciprocal_product
from gcasing.verdict.gca import (
    POINT_NAMES,
    SUPERBRACKET_MONOMIALS,
    are_concurrent,
    are_coplanar,
    bracket,
    eq12,
    four_planes_meet,
    line_from_planes,
    lines_meet,
    meet_four_planes,
    meet_line_plane,
    meet_planes_of_points,
    plane_from_points,
    superbracket,
    superbracket_terms,
)
from tests.randomgeom import random_finite_point, random_point_at_infinity, random_points

seeds = st.integers(min_value=0, max_value=2**32 - 1)


def plucker_det(points: np.ndarray) -> float:
    """Independent side: the determinant of the six Plücker rows ab, cd, ..., kl."""
    rows = [line_from_points(points[2 * k], points[2 * k + 1]) for k in range(6)]
    return float(np.linalg.det(np.array(rows)))


def permutation_sign(perm: tuple[int, ...]) -> int:
    sign = 1
    for i, j in itertools.combinations(range(len(perm)), 2):
        if perm[i] > perm[j]:
            sign = -sign
    return sign


# --- brackets -------------------------------------------------------------------------


@given(seeds)
def test_bracket_is_alternating(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = random_points(rng, 4)
    value = bracket(*points)
    for perm in itertools.permutations(range(4)):
        assert bracket(*points[list(perm)]) == pytest.approx(
            permutation_sign(perm) * value, rel=1e-9, abs=1e-12
        )
    # Eq. (2): a repeated point gives zero.
    assert abs(bracket(points[0], points[1], points[0], points[3])) <= 1e-12 * max(1.0, abs(value))


@given(seeds)
def test_bracket_is_multilinear(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = random_points(rng, 4)
    x, y = rng.normal(size=4), rng.normal(size=4)
    alpha, beta = rng.normal(size=2)
    for slot in range(4):
        combined, first, second = points.copy(), points.copy(), points.copy()
        combined[slot] = alpha * x + beta * y
        first[slot], second[slot] = x, y
        expected = alpha * bracket(*first) + beta * bracket(*second)
        assert bracket(*combined) == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_bracket_of_unit_tetrahedron_is_its_signed_volume() -> None:
    # [abcd] of four finite points (w = 1) is -6 times the signed volume of abcd.
    a, b, c, d = ([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1])
    assert bracket(a, b, c, d) == pytest.approx(-1.0)


def test_bracket_rejects_bad_points() -> None:
    with pytest.raises(GeometryError, match=r"point c must have shape \(4,\)"):
        bracket([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0], [0, 0, 1, 1])


# --- join and meet ----------------------------------------------------------------------


@given(seeds)
def test_plane_from_points_is_the_bracket_form(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b, c, x = random_points(rng, 4)
    plane = plane_from_points(a, b, c)
    assert plane @ x == pytest.approx(bracket(a, b, c, x), rel=1e-9, abs=1e-12)
    for p in (a, b, c):
        assert abs(plane @ p) < 1e-9 * np.linalg.norm(plane) * np.linalg.norm(p)


@given(seeds)
def test_eq8_meet_of_two_planes(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b, c, d, e, f = random_points(rng, 6)
    a, d = random_finite_point(rng), random_finite_point(rng)  # neither plane at infinity
    line = meet_planes_of_points(a, b, c, d, e, f)
    first, second = plane_from_points(a, b, c), plane_from_points(d, e, f)
    np.testing.assert_allclose(
        line, line_from_planes(first, second), rtol=1e-9, atol=1e-9 * np.linalg.norm(line)
    )
    # Two points of the line (where it meets two random planes) lie on both planes.
    for _ in range(2):
        point = meet_line_plane(line, rng.normal(size=4))
        scale = np.linalg.norm(point) * np.linalg.norm(first) * np.linalg.norm(second)
        assert abs(first @ point) < 1e-9 * scale / np.linalg.norm(second)
        assert abs(second @ point) < 1e-9 * scale / np.linalg.norm(first)


def test_line_of_two_parallel_planes_is_at_infinity() -> None:
    line = line_from_planes([0, 0, 1, 0], [0, 0, 1, -1])  # z = 0 and z = 1
    np.testing.assert_allclose(line[:3], 0.0)
    assert np.linalg.norm(line[3:]) > 0


@given(seeds)
def test_meet_line_plane_lies_on_both(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p, q = random_points(rng, 2)
    line, plane = line_from_points(p, q), rng.normal(size=4)
    x = meet_line_plane(line, plane)
    # On the plane, and on the line: p, q and x are collinear (rank 2).
    assert abs(plane @ x) < 1e-9 * np.linalg.norm(plane) * np.linalg.norm(x)
    assert np.linalg.matrix_rank(np.array([p, q, x]), tol=1e-9 * np.linalg.norm(x)) == 2


@given(seeds)
def test_eq9_four_planes_meet(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = random_points(rng, 12)
    planes = [plane_from_points(*points[3 * k : 3 * k + 3]) for k in range(4)]
    value = four_planes_meet(points)
    assert value == pytest.approx(meet_four_planes(*planes), rel=1e-9)
    # Put a common point x on all four planes: the meet vanishes.
    x = random_finite_point(rng)
    concurrent = points.copy()
    for k in range(4):
        concurrent[3 * k] = x
    scale = np.prod([np.linalg.norm(p) for p in concurrent[[0, 1, 2, 3, 4, 5, 6, 7, 8]]])
    assert abs(four_planes_meet(concurrent)) < 1e-9 * scale


@given(seeds)
def test_eq12_equals_eq10_and_the_meet_of_lines(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = random_points(rng, 8)
    points[0] = random_finite_point(rng)  # keep the two planes distinct
    a, b, c, d, e, f, g, h = points
    eq10 = (
        bracket(a, d, e, f) * bracket(b, c, g, h)
        - bracket(b, d, e, f) * bracket(a, c, g, h)
        - bracket(c, d, e, f) * bracket(b, a, g, h)
    )
    value = eq12(points)
    assert value == pytest.approx(eq10, rel=1e-9, abs=1e-12)
    meet = meet_planes_of_points(a, b, c, d, e, f)
    assert value == pytest.approx(
        -reciprocal_product(meet, line_from_points(g, h)), rel=1e-9, abs=1e-12
    )
    # When gh passes through a point of the meet line, Eq. (12) vanishes.
    g_on = meet_line_plane(meet, rng.normal(size=4))
    assert np.linalg.norm(g_on) > 0
    on_line = points.copy()
    on_line[6] = g_on
    assert abs(eq12(on_line)) < 1e-8 * np.prod(np.linalg.norm(on_line, axis=1))


def test_incidence_predicates() -> None:
    assert are_coplanar([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [2, 3, 0, 1])
    assert not are_coplanar([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1])
    # Points at infinity are all in the plane at infinity.
    assert are_coplanar([1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 1, 0], [3, -1, 2, 0])
    x_axis = line_from_point_direction([0, 0, 0], [1, 0, 0])
    assert lines_meet(x_axis, line_from_point_direction([5, 0, 0], [0, 0, 1]))
    assert lines_meet(x_axis, line_from_point_direction([0, 4, 4], [1, 0, 0]))  # parallel
    assert not lines_meet(x_axis, line_from_point_direction([0, 0, 1], [0, 1, 0]))
    through = [line_from_point_direction([1, 2, 3], d) for d in ([1, 0, 0], [0, 1, 1], [1, 1, 0])]
    assert are_concurrent(through)
    assert are_concurrent([line_from_point_direction(p, [0, 0, 1]) for p in np.eye(3)])  # parallel
    assert not are_concurrent(
        [through[0], through[1], line_from_point_direction([1, 2, 4], [1, 0, 0])]
    )
    with pytest.raises(GeometryError, match="at least two lines"):
        are_concurrent([x_axis])
    with pytest.raises(GeometryError, match="zero vector is not a line"):
        lines_meet(np.zeros(6), x_axis)


def test_incidence_predicates_do_not_depend_on_units() -> None:
    # A point 1e-7 m off the plane is off it; the same geometry in mm is too.
    for k in (1.0, 1000.0):
        near = [[0, 0, 0, 1], [k, 0, 0, 1], [0, k, 0, 1], [k, k, 1e-7 * k, 1]]
        assert not are_coplanar(*near)
        assert are_coplanar(*near, tol=1e-6)
        skewish = line_from_point_direction([0, 0, 1e-7 * k], [0, 1, 0])
        x_axis = line_from_point_direction([0, 0, 0], [1, 0, 0])
        assert lines_meet(x_axis, skewish, tol=1e-6, length_scale=k)
        assert not lines_meet(x_axis, skewish, length_scale=k)


# --- superbracket -----------------------------------------------------------------------


@given(seeds, st.sampled_from([0.0, 0.3, 0.6]))
def test_superbracket_equals_minus_plucker_determinant(seed: int, p_infinity: float) -> None:
    rng = np.random.default_rng(seed)
    points = random_points(rng, 12, p_infinity)
    expected = -plucker_det(points)
    scale = np.sum(np.abs(superbracket_terms(points)))  # the terms' own size: guards cancellation
    assert abs(superbracket(points) - expected) <= 1e-9 * max(abs(expected), scale * 1e-3)
    assert superbracket(points) == pytest.approx(expected, rel=1e-9, abs=1e-12 * scale)


def test_superbracket_with_every_point_of_a_kind() -> None:
    rng = np.random.default_rng(7)
    finite = np.array([random_finite_point(rng) for _ in range(12)])
    assert superbracket(finite) == pytest.approx(-plucker_det(finite), rel=1e-9)
    # b, d, f, h, j, l at infinity: six lines each through a finite point.
    mixed = finite.copy()
    mixed[1::2] = [random_point_at_infinity(rng) for _ in range(6)]
    assert superbracket(mixed) == pytest.approx(-plucker_det(mixed), rel=1e-9)


# Exact witnesses, one per monomial: the 12 points are basis vectors e1..e4 (digit k is
# e_k for points a..l). At each witness exactly one of the 24 monomials is non-zero, so
# -det(Plücker rows) fixes that monomial's sign alone, in exact integer arithmetic. They
# were found by a random search over assignments and are checked here, not trusted.
WITNESSES = (
    "342131412432", "241341123243", "413234131224", "142331344221", "324213412143",
    "232414131243", "413132421243", "212443312341", "342313241214", "422313431421",
    "412113342342", "342414323112", "313234241214", "121431343224", "424341233112",
    "243441122313", "324234131214", "411334232124", "431421423231", "431423242113",
    "212314243413", "121324414332", "231341344221", "411243133224",
)  # fmt: skip


@pytest.mark.parametrize("term", range(24), ids=[f"y{k + 1}" for k in range(24)])
def test_each_monomial_sign_is_fixed_by_an_exact_witness(term: int) -> None:
    points = np.eye(4)[[int(ch) - 1 for ch in WITNESSES[term]]]
    values = superbracket_terms(points)
    nonzero = np.flatnonzero(np.abs(values) > 0.5)
    assert nonzero.tolist() == [term], "the witness must isolate its monomial"
    assert abs(values[term]) == pytest.approx(1.0)
    assert round(-plucker_det(points)) == round(values[term])


def test_monomial_table_is_a_partition_of_the_twelve_points() -> None:
    assert len(SUPERBRACKET_MONOMIALS) == 24
    seen = set()
    for sign, *words in SUPERBRACKET_MONOMIALS:
        assert sign in (-1, 1)
        assert sorted("".join(words)) == sorted(POINT_NAMES)
        assert words[0].startswith("ab")
        seen.add(tuple(words))
    assert len(seen) == 24


def test_least_squares_fit_of_the_signs_agrees_with_the_table() -> None:
    # A fit is not a derivation, but it cross-checks the whole table at once: with the
    # unsigned monomials as regressors, -det is reproduced by coefficients exactly +-1.
    rng = np.random.default_rng(2024)
    samples = [random_points(rng, 12, 0.3) for _ in range(120)]
    unsigned = np.array([superbracket_terms(p) for p in samples]) * np.array(
        [s for s, *_ in SUPERBRACKET_MONOMIALS]
    )
    target = np.array([-plucker_det(p) for p in samples])
    coefficients, *_ = np.linalg.lstsq(unsigned, target, rcond=None)
    np.testing.assert_allclose(coefficients, [s for s, *_ in SUPERBRACKET_MONOMIALS], atol=1e-8)


@given(seeds)
def test_projective_change_of_coordinates_scales_both_sides_alike(seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = random_points(rng, 12)
    transform = rng.normal(size=(4, 4))
    factor = np.linalg.det(transform) ** 3  # three brackets per monomial; det of Λ²A is det(A)³
    moved = points @ transform.T
    assert superbracket(moved) == pytest.approx(factor * superbracket(points), rel=1e-8)
    assert plucker_det(moved) == pytest.approx(factor * plucker_det(points), rel=1e-8)


@given(seeds)
def test_eq14_class_one_identity(seed: int) -> None:
    # Lines [ab, cd, ef, gh, gi, hi], with b, d, f, g, h, i at infinity (Sec. IV.B).
    rng = np.random.default_rng(seed)
    a, c, e = (random_finite_point(rng) for _ in range(3))
    b, d, f, g, h, i = (random_point_at_infinity(rng) for _ in range(6))
    points = np.array([a, b, c, d, e, f, g, h, g, i, h, i])
    expected = bracket(a, b, d, f) * bracket(c, g, h, i) * bracket(e, g, h, i)  # Eq. (14)
    assert superbracket(points) == pytest.approx(expected, rel=1e-9, abs=1e-14)
    assert -plucker_det(points) == pytest.approx(expected, rel=1e-9, abs=1e-14)


def test_superbracket_rejects_wrong_point_count() -> None:
    with pytest.raises(GeometryError, match="needs 12 points"):
        superbracket(np.ones((11, 4)))


def test_stacked_forms_equal_the_single_ones_row_by_row() -> None:
    """brackets, meets_of_planes, eq12s and lines_from_points (what the class conditions
    use on stacks) give, row by row of a stack, what bracket, meet_planes_of_points, eq12
    and line_from_points give for one set of points (points at infinity included)."""
    from gcasing.screws import lines_from_points
    from gcasing.verdict.gca import brackets, eq12s, meets_of_planes

    rng = np.random.default_rng(12)
    stack = rng.normal(size=(8, 7, 4))  # eight points a ... h, seven rows
    stack[3, 2, 3] = stack[5, 4, 3] = 0.0  # two points at infinity
    rows = [stack[:, n] for n in range(stack.shape[1])]
    np.testing.assert_array_equal(brackets(*stack[:4]), [bracket(*r[:4]) for r in rows])
    np.testing.assert_array_equal(
        meets_of_planes(*stack[:6]), [meet_planes_of_points(*r[:6]) for r in rows]
    )
    np.testing.assert_array_equal(eq12s(*stack), [eq12(r) for r in rows])
    np.testing.assert_array_equal(
        lines_from_points(stack[0], stack[1]), [line_from_points(r[0], r[1]) for r in rows]
    )
