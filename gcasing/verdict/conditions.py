"""The classes' geometric singularity conditions (Sec. IV), and the cases they name.

One implementation of each condition, on stacks of poses (N, ...): the per-pose
classification (:func:`gcasing.classify.classify`) evaluates them on stacks of one, the
batched scan (:mod:`gcasing.engine.scan`) on stacks of poses. All inputs are
dimensionless (points about the platform point over the length scale, unit directions):

- class I: Eq. (15), ``actuation`` = (s1 × s2) · s3 and ``constraint`` = (n1 × n2) · n3
  (:func:`class_one_conditions`), whose product is det [F1 F2 F3 M1 M2 M3];
- class II: the two legs' forces made to meet (:func:`meeting_pairs`, as the paper takes
  both forces of an SMG leg through one point, Sec. V.C), then Eq. (18),
  (m1 × m2) · m3, and Eq. (17)'s degenerate planes (:func:`class_two_conditions`);
- class III: Eqs. (8), (12) and (24)–(27) on its six lines (:func:`class_three_conditions`).

The words of the geometric case that holds, with the paper's figure (Fig. 1 (a)–(g) for
class I, :func:`_case_one`; Fig. 3 (i)–(vi) for class III, :func:`_case_three`), are
read from the same values.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray, cross
from gcasing.screws import lines_from_points
from gcasing.verdict.gca import eq12s, meets_of_planes
from gcasing.verdict.lines import CLEAR_RANK

__all__ = [
    "MEET_GAP",
    "class_one_conditions",
    "class_three_conditions",
    "class_two_conditions",
    "meeting_pairs",
    "meets",
]


def _triples(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """(a × b) · c of vectors (N, 3)."""
    return np.asarray(np.einsum("ni,ni->n", cross(a, b), c))


def class_one_conditions(
    forces: Sequence[FloatArray], couples: Sequence[FloatArray]
) -> dict[str, FloatArray]:
    """Class I's conditions for stacks of the three actuation forces' unit directions
    s_k (N, 3) and the three constraint couples' axes n_k (N, 3): ``actuation`` =
    (s1 × s2) · s3, Eq. (15a), and ``constraint`` = (n1 × n2) · n3, Eq. (15b)."""
    return {
        "actuation": _triples(forces[0], forces[1], forces[2]),  # Eq. (15a)
        "constraint": _triples(couples[0], couples[1], couples[2]),  # Eq. (15b)
    }


MEET_GAP = 1e-7
"""Two force lines meet where the distance between them is at most this (relative to
max(1, the distance between their points))."""


def meets(
    p1: FloatArray, s1: FloatArray, p2: FloatArray, s2: FloatArray, tol: float
) -> tuple[FloatArray, npt.NDArray[np.bool_], FloatArray, FloatArray]:
    """Where stacks of two lines (points p, directions s (N, 3)) meet: their common point
    (N, 3), ``ok`` (not parallel to ``tol``: |s1 × s2| > tol, and at most ``MEET_GAP``
    apart), the distance between the lines over max(1, |p2 - p1|), and |s1 × s2|."""
    normal = cross(s1, s2)
    size = np.linalg.norm(normal, axis=1)
    d = p2 - p1
    safe = np.where(size > 0, size, 1.0)
    # The lines meet when (p2 - p1) · (s1 × s2) = 0.
    gap = (
        np.abs(np.einsum("ni,ni->n", d, normal))
        / safe
        / np.maximum(1.0, np.linalg.norm(d, axis=1))
    )
    t = np.einsum("ni,ni->n", cross(d, s2), normal) / (safe * safe)
    ok = (size > tol) & (gap <= MEET_GAP)
    return p1 + t[:, None] * s1, ok, gap, size


def meeting_pairs(
    first: tuple[FloatArray, FloatArray, FloatArray],
    second: tuple[FloatArray, FloatArray, FloatArray],
    normals: FloatArray,
    tol: float,
) -> tuple[FloatArray, FloatArray, FloatArray, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Two stacks of force lines ``(s, m, point)`` (each (N, 3)) made to intersect, the
    first moved by the couples of axes ``normals`` (N, k, 3) where they do not meet.

    Adding a couple row to a force row changes neither the span nor the determinant; a
    couple ``[0; n]`` with ``n ⟂ s1`` translates the line of ``f1``: that is how the paper
    takes both forces of an SMG leg through one point (Sec. V.C). The couples' weights α
    solve n·s1 = 0 and Σ α n·s2 = -(s1·m2 + s2·m1) (the lines' reciprocal product) in
    least squares (exactly, or not at all).

    Returns the first line's moment and its point (N, 3) (moved or not), the common
    point (N, 3), where one is found, and where each decision is clear: a meeting (or
    not) a factor 100 from ``MEET_GAP``, the lines a factor 10 from parallel to
    ``tol``, the couples' equations solvable with σ_min/σ_max at least ``CLEAR_RANK``
    (or not needed).
    """
    s1, m1, p1 = first
    s2, m2, p2 = second
    point, direct, gap, size = meets(p1, s1, p2, s2, tol)
    clear = ((gap <= MEET_GAP / 100) | (gap >= MEET_GAP * 100)) & (size >= 10 * tol)
    mismatch = np.einsum("ni,ni->n", s1, m2) + np.einsum("ni,ni->n", s2, m1)
    system = np.stack(
        [np.einsum("nki,ni->nk", normals, s1), np.einsum("nki,ni->nk", normals, s2)], axis=1
    )  # (N, 2, k): n·s1 = 0, n·s2 = -mismatch
    target = np.stack([np.zeros_like(mismatch), -mismatch], axis=1)
    alpha = np.einsum("nkj,nj->nk", np.linalg.pinv(system), target)
    solvable = np.all(
        np.abs(np.einsum("njk,nk->nj", system, alpha) - target) <= 1e-12 + 1e-5 * np.abs(target),
        axis=1,
    )
    moved = m1 + np.einsum("nk,nki->ni", alpha, normals)
    near = cross(s1, moved)  # the moved line's point nearest the origin
    near = near + s1 * np.einsum("ni,ni->n", p1 - near, s1)[:, None]
    shifted, ok, gap2, _ = meets(near, s1, p2, s2, tol)
    sigma = np.linalg.svd(system, compute_uv=False)
    conditioned = sigma[:, -1] >= CLEAR_RANK * np.maximum(sigma[:, 0], 1e-300)
    moving = ~direct
    clear &= ~moving | (conditioned & solvable & (gap2 <= MEET_GAP / 100))
    found = direct | (solvable & ok)
    moment = np.where(moving[:, None], moved, m1)
    anchor = np.where(moving[:, None], near, p1)
    return moment, anchor, np.where(moving[:, None], shifted, point), found, clear


def class_two_conditions(
    b: FloatArray, e: FloatArray, forces: Sequence[FloatArray], couples: Sequence[FloatArray]
) -> dict[str, FloatArray]:
    """Class II's conditions for stacks of the two legs' meeting points b, e (N, 3), the
    unit directions of their forces s11, s12, s21, s22 and the couples' axes n1, n2
    (N, 3), dimensionless. Eq. (17) writes the superbracket as the meet of the planes
    (abc), (dfe), (beh) and the plane at infinity (gih), of normals m1 = s11 × s12,
    m2 = s21 × s22, m3 = (e - b) × h with h = n1 × n2: ``planes`` = (m1 × m2) · m3
    (Eq. (18)) and over the normals' norms; ``degenerate_plane`` = |h| |m1| |m2| |m3|
    and over max(1, |e - b|)."""
    s11, s12, s21, s22 = forces
    h = cross(couples[0], couples[1])
    m1, m2 = cross(s11, s12), cross(s21, s22)
    m3 = cross(e - b, h)
    planes = _triples(m1, m2, m3)  # Eq. (18)
    norms = [np.linalg.norm(m, axis=1) for m in (m1, m2, m3)]
    unit = planes / np.where(
        norms[0] * norms[1] * norms[2] > 0, norms[0] * norms[1] * norms[2], 1.0
    )
    degenerate = np.linalg.norm(h, axis=1) * norms[0] * norms[1] * norms[2]
    return {
        "planes": planes,
        "planes_unit": unit,
        "degenerate_plane": degenerate,
        "degenerate_plane_unit": degenerate / np.maximum(1.0, np.linalg.norm(e - b, axis=1)),
        "m1": m1,
        "m2": m2,
        "m3": m3,
    }


def class_three_conditions(
    anchors: Sequence[FloatArray], directions: Sequence[FloatArray]
) -> dict[str, FloatArray]:
    """Class III's conditions for stacks of its six lines ab, cd, ef, gh, ij, kl (ef ∥ gh,
    ij ∥ kl): points (N, 3) and unit directions (N, 3), dimensionless (about the platform
    point, over the length scale). Each parallel pair is oriented alike first.

    Returns Eq. (27)'s value and its value over the product of the six lines' norms,
    |N| (N = ef × ij, Eq. (26)), |tu| (Eq. (24): the line common to the planes of legs
    II and III, by Eq. (8)) and the sine between those planes, Eq. (24a)/(24b)'s
    [tuba], [tudc] (by Eq. (12)) and each over max(1, |tu|).
    """
    dirs = list(directions)
    for first, second in ((2, 3), (4, 5)):
        flip = np.einsum("ni,ni->n", dirs[first], dirs[second]) < 0
        dirs[second] = np.where(flip[:, None], -dirs[second], dirs[second])
    pts = []
    for p, sv in zip(anchors, dirs, strict=True):
        pts += [p, p + sv]
    one = np.ones((len(pts[0]), 1))
    homogeneous = [np.concatenate([x, one], axis=1) for x in pts]
    a, b, c, d, e, f, g, _h, i, j, k, _l = homogeneous
    matrix = np.stack(
        [lines_from_points(homogeneous[2 * m], homogeneous[2 * m + 1]) for m in range(6)], axis=1
    )
    # Eq. (19): ef || gh and ij || kl; with unit directions o = f - e = h - g, p = j - i.
    N = cross(f[:, :3] - e[:, :3], j[:, :3] - i[:, :3])  # N = ef x ij
    tu = meets_of_planes(i, j, k, f, e, g)  # Eq. (8): (ijk) ∧ (feg)
    tuba = eq12s(i, j, k, f, e, g, b, a)  # Eq. (24a)
    tudc = eq12s(i, j, k, f, e, g, d, c)  # Eq. (24b)
    feqr = np.einsum("ni,ni->n", d[:, :3] - c[:, :3], N)  # Eq. (25)
    feqs = np.einsum("ni,ni->n", b[:, :3] - a[:, :3], N)
    value = feqr * tuba - feqs * tudc  # Eq. (26) = Eq. (27)
    norms = np.prod(np.linalg.norm(matrix, axis=2), axis=1)
    plane_two = cross(f[:, :3] - e[:, :3], g[:, :3] - e[:, :3])
    plane_three = cross(j[:, :3] - i[:, :3], k[:, :3] - i[:, :3])
    plane_two /= np.linalg.norm(plane_two, axis=1, keepdims=True)
    plane_three /= np.linalg.norm(plane_three, axis=1, keepdims=True)
    tu_norm = np.maximum(1.0, np.linalg.norm(tu, axis=1))
    return {
        "eq27": value,
        "eq27_unit": value / norms,
        "N": np.linalg.norm(N, axis=1),
        "tu": np.linalg.norm(tu[:, :3], axis=1),
        "tu_unit": np.linalg.norm(cross(plane_two, plane_three), axis=1),
        "tuba": tuba,
        "tuba_unit": tuba / tu_norm,
        "tudc": tudc,
        "tudc_unit": tudc / tu_norm,
    }


def _unit(v: FloatArray) -> FloatArray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else v


def _parallel(a: FloatArray, b: FloatArray, tol: float) -> bool:
    return float(np.linalg.norm(cross(_unit(a), _unit(b)))) <= tol


def _coplanar_case(
    vectors: list[FloatArray], figures: tuple[str, str, str], what: str, symbol: str, tol: float
) -> str:
    """Fig. 1 (b)-(d) or (e)-(g): three coplanar vectors, two parallel, or all three parallel."""
    pairs = [
        (i, j)
        for i, j in itertools.combinations(range(3), 2)
        if _parallel(vectors[i], vectors[j], tol)
    ]
    if len(pairs) == 3:
        return f"Fig. 1 ({figures[2]}): the three {what} are parallel"
    if pairs:
        i, j = pairs[0]
        return f"Fig. 1 ({figures[1]}): {what} {i + 1} and {j + 1} are parallel"
    return (
        f"Fig. 1 ({figures[0]}): the three {what} are parallel to one plane "
        f"({symbol}1, {symbol}2, {symbol}3 coplanar)"
    )


def _case_one(
    s: list[FloatArray], n: list[FloatArray], actuation: float, constraint: float, tol: float
) -> str:
    parts = []
    if abs(actuation) <= tol:
        parts.append(_coplanar_case(s, ("b", "c", "d"), "actuation forces", "s", tol))
    if abs(constraint) <= tol:
        parts.append(_coplanar_case(n, ("e", "f", "g"), "constraint moments", "n", tol))
    if not parts:
        return "Fig. 1 (a): regular: (s1 x s2) . s3 and (n1 x n2) . n3 are both non-zero"
    return "; ".join(parts)


def _case_three(
    dirs: list[FloatArray], unit: float, tu: float, n: float, tuba: float, tudc: float, tol: float
) -> str:
    ab, cd, ef, ij = dirs[0], dirs[1], dirs[2], dirs[4]
    if tu <= tol:
        return (
            "Fig. 3 (i): the planes of the two parallelogram legs are coplanar or parallel "
            "(|tu| = 0)"
        )
    if n <= tol:
        return "Fig. 3 (ii): ef and ij are parallel (|N| = 0)"
    if (_parallel(ef, cd, tol) and _parallel(ij, ab, tol)) or (
        _parallel(ef, ab, tol) and _parallel(ij, cd, tol)
    ):
        return "Fig. 3 (iii): ef, cd parallel and ij, ab parallel (or ef, ab and ij, cd)"
    if abs(tuba) <= tol and abs(tudc) <= tol:
        return "Fig. 3 (iv): ab and cd both meet tu: the six forces form a singular linear complex"
    if abs(unit) <= tol:
        for x, y, z in ((ef, cd, tudc), (ij, cd, tudc), (ij, ab, tuba), (ef, ab, tuba)):
            if _parallel(x, y, tol) and abs(z) <= tol:
                return "Fig. 3 (v): a parallel pair with tu coplanar to ab or cd"
        return "Fig. 3 (vi): the six forces form a general linear complex and Eq. (27) vanishes"
    return "regular: Eq. (27) is non-zero"
