"""Grassmann–Cayley algebra of the projective space P³ (Kanaan et al., Sec. II).

Points are homogeneous 4-vectors ``(x, y, z, w)``; ``w = 0`` is a point at
infinity. Lines are Plücker vectors ``(direction; moment)`` as in
:mod:`gcasing.screws`. A plane is a 4-vector ``π`` of coefficients, with a point
``x`` on it when ``π · x = 0``; :func:`plane_from_points` returns the plane
``abc`` with ``π · x = [a b c x]`` exactly.

The join ``∨`` and the meet ``∧`` are written as the paper writes them: ``abc``
is the plane through a, b, c; ``(abc) ∧ (def)`` is the line of two planes.

The superbracket of six lines ``[ab, cd, ef, gh, ij, kl]`` is expanded into the
24 bracket monomials of Eq. (13). The list printed in Appendix A of our copy of
the paper has transcription errors (see ``docs/conventions.md``); the table
:data:`SUPERBRACKET_MONOMIALS` is the corrected one, and every one of its terms is
pinned by an exact integer witness in ``tests/test_gca.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gcasing._arrays import FloatArray, as_rows, as_vector
from gcasing.errors import GeometryError
from gcasing.screws import lines_from_points, reciprocal_product

__all__ = [
    "DEFAULT_INCIDENCE_TOL",
    "POINT_NAMES",
    "SUPERBRACKET_MONOMIALS",
    "are_concurrent",
    "are_coplanar",
    "bracket",
    "brackets",
    "eq12",
    "eq12s",
    "four_planes_meet",
    "line_from_planes",
    "lines_meet",
    "meet_four_planes",
    "meet_line_plane",
    "meet_planes_of_points",
    "meets_of_planes",
    "plane_from_points",
    "superbracket",
    "superbracket_terms",
]

POINT_NAMES = "abcdefghijkl"
"""Names of the twelve points of a superbracket, in order: lines ab, cd, ef, gh, ij, kl."""

DEFAULT_INCIDENCE_TOL = 1e-9
"""Threshold of the incidence predicates, applied to dimensionless quantities.

Finite points are divided by a length scale (default: the largest distance of
one of the points from their centroid), points at infinity and line directions
are scaled to unit length, so the predicates give the same answer in any unit."""

# Eq. (13) / Appendix A, corrected. Each entry: (sign, first, second, third bracket).
# With this table  superbracket(points) = -det([line(a, b); ...; line(k, l)])
# for Plücker rows ordered (direction; moment) (docs/conventions.md, "Superbracket").
# Departures from the printed appendix: y3 is printed -[abcd][efgi][hikl] (point i twice);
# it is -[abcd][efgj][hikl], the missing (g, j) member of the y1..y4 family. The signs of
# y1, y2, y3, y5, y7 and y8 are printed with the opposite sign to the other eighteen terms
# relative to the determinant, and are corrected here. With these corrections Eq. (14)
# holds with a plus sign (tests/test_gca.py::test_eq14_class_one_identity).
SUPERBRACKET_MONOMIALS: tuple[tuple[int, str, str, str], ...] = (
    (-1, "abcd", "efgi", "hjkl"),  # y1
    (+1, "abcd", "efhi", "gjkl"),  # y2
    (+1, "abcd", "efgj", "hikl"),  # y3
    (-1, "abcd", "efhj", "gikl"),  # y4
    (+1, "abce", "dfgh", "ijkl"),  # y5
    (-1, "abde", "cfgh", "ijkl"),  # y6
    (-1, "abcf", "degh", "ijkl"),  # y7
    (+1, "abdf", "cegh", "ijkl"),  # y8
    (-1, "abce", "dghi", "fjkl"),  # y9
    (+1, "abde", "cghi", "fjkl"),  # y10
    (+1, "abcf", "dghi", "ejkl"),  # y11
    (+1, "abce", "dghj", "fikl"),  # y12
    (-1, "abdf", "cghi", "ejkl"),  # y13
    (-1, "abde", "cghj", "fikl"),  # y14
    (+1, "abdf", "cghj", "eikl"),  # y15
    (-1, "abcf", "dghj", "eikl"),  # y16
    (+1, "abcg", "defi", "hjkl"),  # y17
    (-1, "abdg", "cefi", "hjkl"),  # y18
    (-1, "abch", "defi", "gjkl"),  # y19
    (-1, "abcg", "defj", "hikl"),  # y20
    (+1, "abdh", "cefi", "gjkl"),  # y21
    (+1, "abdg", "cefj", "hikl"),  # y22
    (+1, "abch", "defj", "gikl"),  # y23
    (-1, "abdh", "cefj", "gikl"),  # y24
)

_MONOMIAL_INDEX = np.array(
    [
        [[POINT_NAMES.index(ch) for ch in word] for word in words]
        for _, *words in SUPERBRACKET_MONOMIALS
    ]
)  # shape (24, 3, 4): point indices of each bracket
_MONOMIAL_SIGN = np.array([sign for sign, *_ in SUPERBRACKET_MONOMIALS], dtype=float)


def bracket(a: Any, b: Any, c: Any, d: Any) -> float:
    """Bracket ``[abcd]``: the determinant of four homogeneous points as columns, Eq. (1).

    It vanishes when the four points are coplanar (Eq. (2)) and changes sign
    with an odd permutation (Eq. (3)).

    Examples
    --------
    >>> bracket([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1])
    -1.0
    """
    points = [as_vector(x, 4, f"point {n}") for x, n in zip((a, b, c, d), "abcd", strict=True)]
    return float(brackets(*points))


def brackets(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> FloatArray:
    """:func:`bracket` on stacks: homogeneous points (..., 4), brackets (...), Eq. (1)."""
    return np.asarray(np.linalg.det(np.stack([a, b, c, d], axis=-1)))


def plane_from_points(a: Any, b: Any, c: Any) -> FloatArray:
    """Plane ``abc`` (the join of three points) as coefficients ``π`` with ``π·x = [abcx]``.

    ``π = 0`` when the three points are collinear. Three points at infinity give
    the plane at infinity ``(0, 0, 0, w)``.

    Examples
    --------
    >>> plane_from_points([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]).tolist()  # z = 0
    [0.0, 0.0, -1.0, 0.0]
    """
    m = np.column_stack(
        [as_vector(x, 4, f"point {n}") for x, n in zip((a, b, c), "abc", strict=True)]
    )
    # Cofactor expansion of [a b c x] along its last column x.
    return np.array([(-1) ** (i + 3) * np.linalg.det(np.delete(m, i, axis=0)) for i in range(4)])


def line_from_planes(first: Any, second: Any) -> FloatArray:
    """Plücker vector of the line common to two planes ``(n1, d1)`` and ``(n2, d2)``.

    Direction ``n2 × n1``, moment ``d2 n1 − d1 n2``: the sign and scale are those
    of the meet of Eq. (8), so that
    ``line_from_planes(plane_from_points(a, b, c), plane_from_points(d, e, f))``
    equals :func:`meet_planes_of_points` ``(a, b, c, d, e, f)`` exactly. It is zero
    when the planes coincide; two parallel planes meet in a line at infinity.

    Examples
    --------
    >>> line_from_planes([0, 1, 0, 0], [1, 0, 0, 0]).tolist()  # y = 0 and x = 0: the z axis
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    """
    p = as_vector(first, 4, "plane")
    q = as_vector(second, 4, "plane")
    return np.concatenate([np.cross(q[:3], p[:3]), q[3] * p[:3] - p[3] * q[:3]])


def meet_planes_of_points(a: Any, b: Any, c: Any, d: Any, e: Any, f: Any) -> FloatArray:
    """The meet ``(abc) ∧ (def)`` of Eq. (8), as a Plücker vector.

    Evaluated literally: ``[adef] bc − [bdef] ac − [cdef] ba``, each join of two
    points being :func:`~gcasing.screws.line_from_points`. It is the line of the
    two planes, with the scale the algebra gives it.
    """
    points = [
        as_vector(x, 4, f"point {n}") for x, n in zip((a, b, c, d, e, f), "abcdef", strict=True)
    ]
    return np.asarray(meets_of_planes(*points), dtype=float)


def meets_of_planes(
    a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray, e: FloatArray, f: FloatArray
) -> FloatArray:
    """:func:`meet_planes_of_points` on stacks: points (..., 4), lines (..., 6)."""
    return np.asarray(
        brackets(a, d, e, f)[..., None] * lines_from_points(b, c)  # Eq. (8)
        - brackets(b, d, e, f)[..., None] * lines_from_points(a, c)
        - brackets(c, d, e, f)[..., None] * lines_from_points(b, a)
    )


def meet_line_plane(line: Any, plane: Any) -> FloatArray:
    """Homogeneous point where ``line`` ``(s; m)`` meets ``plane`` ``(n, d)``.

    Returns ``(n × m − d s, n · s)``: a point at infinity when the line is
    parallel to the plane, and the zero vector when the line lies in it.

    Examples
    --------
    >>> meet_line_plane([0, 0, 1, 1, 0, 0], [0, 0, 1, -2]).tolist()  # line x=0,y=1 ∧ z=2
    [0.0, 1.0, 2.0, 1.0]
    """
    s_m = as_vector(line, 6, "line")
    n_d = as_vector(plane, 4, "plane")
    s, m, n, d = s_m[:3], s_m[3:], n_d[:3], n_d[3]
    return np.concatenate([np.cross(n, m) - d * s, [n @ s]])


def meet_four_planes(*planes: Any) -> float:
    """Common-point test of four planes: ``det`` of their coefficient rows.

    Zero exactly when the four planes share a point (possibly at infinity).
    For planes given by points (:func:`plane_from_points`) it equals Eq. (9),
    :func:`four_planes_meet`, exactly.
    """
    if len(planes) != 4:
        raise GeometryError(f"meet_four_planes takes four planes, got {len(planes)}")
    return float(np.linalg.det(np.array([as_vector(p, 4, "plane") for p in planes])))


def four_planes_meet(points: Any) -> float:
    r"""Eq. (9): the meet ``(abc) ∧ (def) ∧ (ijk) ∧ (lmn)`` of four planes given by points.

    Parameters
    ----------
    points
        Shape (12, 4): a, b, c, d, e, f, i, j, k, l, m, n.

    Returns
    -------
    float
        :math:`[\dot a\,def][\dot b\,ijk][\dot c\,lmn]`, the sum over the six
        permutations of (a, b, c) with their signs. Zero exactly when the four
        planes have a common point.
    """
    pts = as_rows(points, 4, "points")
    if pts.shape[0] != 12:
        raise GeometryError(f"four_planes_meet needs 12 points, got {pts.shape[0]}")
    a, b, c, d, e, f, i, j, k, l_, m, n = pts
    total = 0.0
    for sign, (x, y, z) in (
        (1, (a, b, c)),
        (-1, (a, c, b)),
        (-1, (b, a, c)),
        (1, (b, c, a)),
        (1, (c, a, b)),
        (-1, (c, b, a)),
    ):
        total += sign * bracket(x, d, e, f) * bracket(y, i, j, k) * bracket(z, l_, m, n)  # Eq. (9)
    return total


def eq12(points: Any) -> float:
    """Eq. (12): ``((abc) ∧ (def)) ∧ gh = [defg][habc] − [defh][gabc]``.

    Parameters
    ----------
    points
        Shape (8, 4): a, b, c, d, e, f, g, h.

    Returns
    -------
    float
        Zero exactly when the line ``gh`` meets the line common to the planes
        ``abc`` and ``def``; it equals ``−reciprocal_product((abc) ∧ (def), gh)``.
    """
    pts = as_rows(points, 4, "points")
    if pts.shape[0] != 8:
        raise GeometryError(f"eq12 needs 8 points, got {pts.shape[0]}")
    return float(eq12s(*pts))


def eq12s(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    e: FloatArray,
    f: FloatArray,
    g: FloatArray,
    h: FloatArray,
) -> FloatArray:
    """:func:`eq12` on stacks of the eight points (..., 4): values (...)."""
    return np.asarray(
        brackets(d, e, f, g) * brackets(h, a, b, c) - brackets(d, e, f, h) * brackets(g, a, b, c)
    )  # Eq. (12)


def _normalised_points(points: FloatArray, length_scale: float | None) -> FloatArray:
    finite = np.abs(points[:, 3]) > 0
    out = points.copy()
    out[finite] /= points[finite, 3:4]
    if length_scale is None:
        if np.count_nonzero(finite) >= 2:
            centred = out[finite, :3] - out[finite, :3].mean(axis=0)
            length_scale = float(np.max(np.linalg.norm(centred, axis=1)))
        length_scale = length_scale or 1.0
    out[finite, :3] /= length_scale
    at_infinity = ~finite
    norms = np.linalg.norm(out[at_infinity, :3], axis=1)
    if np.any(norms == 0):
        raise GeometryError("the zero vector is not a point")
    out[at_infinity, :3] /= norms[:, np.newaxis]
    return out


def are_coplanar(
    a: Any,
    b: Any,
    c: Any,
    d: Any,
    *,
    tol: float = DEFAULT_INCIDENCE_TOL,
    length_scale: float | None = None,
) -> bool:
    """True when four points lie in one plane (the bracket of Eq. (2) vanishes).

    Points are normalised first (see :data:`DEFAULT_INCIDENCE_TOL`), so the
    answer does not depend on the unit of length.

    Examples
    --------
    >>> are_coplanar([0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1], [1, 1, 0, 0])
    True
    """
    pts = _normalised_points(
        np.array([as_vector(x, 4, "point") for x in (a, b, c, d)]), length_scale
    )
    return abs(float(np.linalg.det(pts.T))) <= tol


def _unit_lines(lines: Any) -> FloatArray:
    rows = as_rows(lines, 6, "lines")
    scale = np.linalg.norm(rows[:, :3], axis=1)
    at_infinity = scale == 0
    scale[at_infinity] = np.linalg.norm(rows[at_infinity, 3:], axis=1)
    if np.any(scale == 0):
        raise GeometryError("the zero vector is not a line")
    return np.asarray(rows / scale[:, np.newaxis], dtype=float)


def lines_meet(
    first: Any,
    second: Any,
    *,
    tol: float = DEFAULT_INCIDENCE_TOL,
    length_scale: float = 1.0,
) -> bool:
    """True when two lines are coplanar: they meet, possibly at infinity (parallel).

    The test is the reciprocal product of the two lines scaled to unit
    direction, divided by ``length_scale``.

    Examples
    --------
    >>> lines_meet([1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0])
    True
    >>> lines_meet([1, 0, 0, 0, 0, 0], [0, 1, 0, -1, 0, 0])  # skew: y-parallel line at z = 1
    False
    """
    unit_lines = _unit_lines([first, second])
    return abs(reciprocal_product(unit_lines[0], unit_lines[1])) <= tol * length_scale


def are_concurrent(
    lines: Any,
    *,
    tol: float = DEFAULT_INCIDENCE_TOL,
    length_scale: float | None = None,
) -> bool:
    """True when all ``lines`` (shape (k, 6), k ≥ 2) pass through one point, possibly at infinity.

    Lines are concurrent when a single homogeneous point ``x`` lies on all of
    them: ``x̄ · m = 0`` and ``x̄ × s = w m`` for every line. The test is that
    the stacked linear system in ``x`` has a null vector, judged on the
    dimensionless system (unit directions, moments over ``length_scale``;
    default: the largest distance of a line from the origin).

    Examples
    --------
    >>> are_concurrent([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [1, 1, 1, 0, 0, 0]])
    True
    >>> are_concurrent([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 1], [0, 0, 1, 0, 0, 0]])
    False
    """
    rows = _unit_lines(lines)
    if rows.shape[0] < 2:
        raise GeometryError("are_concurrent needs at least two lines")
    finite = np.linalg.norm(rows[:, :3], axis=1) > 0
    if length_scale is None:
        length_scale = float(np.max(np.linalg.norm(rows[finite, 3:], axis=1), initial=0.0)) or 1.0
    equations = []
    for s, m in zip(rows[:, :3], rows[:, 3:] / length_scale, strict=True):
        # x̄ × s − w m = 0 (three rows) and x̄ · m = 0, in unknowns (x̄, w).
        s_cross = np.array([[0.0, s[2], -s[1]], [-s[2], 0.0, s[0]], [s[1], -s[0], 0.0]])
        equations.append(np.hstack([s_cross, -m[:, np.newaxis]]))
        equations.append(np.concatenate([m, [0.0]])[np.newaxis, :])
    sigma = np.linalg.svd(np.vstack(equations), compute_uv=False)
    return bool(sigma[-1] <= tol * max(sigma[0], 1.0))


def superbracket_terms(points: Any) -> FloatArray:
    """The 24 signed bracket monomials ``y1 … y24`` of Eq. (13), corrected.

    Parameters
    ----------
    points
        Shape (12, 4): homogeneous points a … l, forming the lines ab, cd, ef,
        gh, ij, kl (see :data:`POINT_NAMES`). Points may be at infinity.

    Returns
    -------
    numpy.ndarray
        Shape (24,): term ``k`` is ``sign_k [·][·][·]`` from
        :data:`SUPERBRACKET_MONOMIALS`. Their sum is :func:`superbracket`.
    """
    pts = as_rows(points, 4, "points")
    if pts.shape[0] != 12:
        raise GeometryError(f"a superbracket needs 12 points (a..l), got {pts.shape[0]}")
    # (24, 3, 4, 4): for every monomial and bracket, the four points as columns.
    matrices = np.swapaxes(pts[_MONOMIAL_INDEX], -1, -2)
    brackets = np.linalg.det(matrices)
    return np.asarray(_MONOMIAL_SIGN * np.prod(brackets, axis=1), dtype=float)


def superbracket(points: Any) -> float:
    """Superbracket ``[ab, cd, ef, gh, ij, kl]``: Eq. (13), the sum of 24 bracket monomials.

    It equals ``−det`` of the 6 × 6 matrix whose rows are
    ``line_from_points(a, b), …, line_from_points(k, l)`` (direction first);
    ``docs/conventions.md`` explains the sign. It is zero exactly when the six
    lines are linearly dependent, i.e. at a singularity when they are the
    governing lines of a manipulator.

    Examples
    --------
    >>> from gcasing.screws import line_from_points
    >>> rng = np.random.default_rng(1)
    >>> P = rng.normal(size=(12, 4))
    >>> rows = [line_from_points(P[2 * k], P[2 * k + 1]) for k in range(6)]
    >>> bool(np.isclose(superbracket(P), -np.linalg.det(rows)))
    True
    """
    return float(np.sum(superbracket_terms(points)))
