"""Governing lines of screw systems, on stacks of poses (Sec. III.B; the rows of Eq. (28)).

Each row of the inverse Jacobian is written as a *governing line* where one exists: a
finite line (a force, zero pitch), a line at infinity (a couple ``[0; n]``), or else a
general screw with its pitch (:func:`governing_lines`). A leg's constraint system is given
a basis preferring lines, couples first (:func:`constraint_lines`), and an actuation
wrench, defined up to the constraint system, is replaced by a line of its coset
(:func:`lines_in_coset`). Signs and orientations are canonical (:func:`canonical_signs`,
against the fixed generic frame ``_REFERENCE_FRAME``) or follow the previous pose of a
path (:func:`_aligned`), so that ``det`` changes sign only by crossing zero
(docs/conventions.md, "Orientation of constraint wrenches").

One implementation of each computation, on stacks (N, ...): the per-pose verdict
(:func:`gcasing.wrenches.evaluate`) calls these with N = 1, the batched scan
(:mod:`gcasing.engine.scan`) with N poses. Besides its values each returns where its
decision is *clear*: far enough from its threshold that no other threshold (the per-pose
tolerance or its accuracy) or rounding of the inputs decides otherwise
(docs/conventions.md, "Fast scans"). The batch vouches for a pose only where every
decision is clear; the per-pose path ignores the masks.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray, cross
from gcasing.verdict.screw_systems import orthonormal_rows, scaled_rows

__all__ = [
    "CLEAR_RANK",
    "DEFAULT_LINE_TOL",
    "ROUNDING",
    "canonical_signs",
    "constraint_lines",
    "governing_lines",
    "lines_in_coset",
    "normalised",
    "normalised_rows",
    "orientation_signs",
    "pitches",
    "settled",
]

DEFAULT_LINE_TOL = 1e-6
"""A wrench is written as a line when its pitch is at most this fraction of the length
scale, and as a couple when its direction part is at most this fraction of its moment
(dimensionless). Looser than the rank tolerance: near a singularity the closure solve
leaves parasitic coordinates uncertain at the 1e-13 level, which tilts ideal couples
and lines into screws of tiny pitch."""
_PITCH_TOL = DEFAULT_LINE_TOL


CLEAR_RANK = 1e-4
"""Kept relative singular values, root separations and ill-conditioned corrections: a
decision is clear when what it divides by is at least this (relative)."""
_TIE = 1e-8  # pitch-quadratic roots: double roots and ties in size, relative
_LINE_MARGIN = 10.0  # line types: this far inside DEFAULT_LINE_TOL on either side (the
# test is at the fixed DEFAULT_LINE_TOL; what may differ is rounding, or ~3e-8 of a
# near-singular assembly's drift: a factor 10 clears both, where 1e3 kept the Verne's
# leg-I constraint screw per pose wherever its pitch was below 1e-3 L)

ROUNDING = 1e-10
"""What a structural zero may reach: a dependent row's relative singular value, a
couple's direction part (relative). A rank is *settled* where the kept relative singular
value is at least ``CLEAR_RANK`` and the next at most this (:func:`settled`)."""


def normalised(rows: FloatArray, scale: float) -> FloatArray:
    """Rows (..., 6), moments already about the platform point, made dimensionless: moments
    over ``scale``, each row divided by the norm of its direction part (of its moment
    part for couples), so forces and couples become unit lines; zero rows stay zero."""
    out = scaled_rows(rows, scale)
    s = np.linalg.norm(out[..., :3], axis=-1)
    m = np.linalg.norm(out[..., 3:], axis=-1)
    size = np.where(s > 1e-12 * m, s, m)
    return np.asarray(out / np.where(size > 0, size, 1.0)[..., None])


def normalised_rows(rows: FloatArray, origin: FloatArray, length_scale: float) -> FloatArray:
    """Rows made dimensionless: moments about ``origin`` over ``length_scale``, unit norm.

    Each row is divided by the norm of its direction part (the norm of its moment
    part for couples), so forces and couples become unit lines (:func:`normalised`).
    """
    return normalised(_moved_screws(rows, -origin), length_scale)


def _moved_screws(screws: FloatArray, offset: FloatArray) -> FloatArray:
    """Screws (rows) expressed with the origin moved by ``-offset``: m ↦ m + offset × s."""
    out = np.array(screws, dtype=float, copy=True)
    out[..., 3:] += cross(offset, out[..., :3])
    return out


def pitches(w: FloatArray, scale: float) -> FloatArray:
    """Pitches (N,) of screws (N, 6): ``inf`` for a couple (direction part at most
    ``DEFAULT_LINE_TOL`` of the moment over ``scale``), else s·m / s·s."""
    s, m = w[:, :3], w[:, 3:]
    couple = np.linalg.norm(s, axis=1) * scale <= _PITCH_TOL * np.linalg.norm(m, axis=1)
    ss = np.einsum("ni,ni->n", s, s)
    h = np.einsum("ni,ni->n", s, m) / np.where(ss > 0, ss, 1.0)
    return np.asarray(np.where(couple, np.inf, h))


def governing_lines(w: FloatArray, scale: float) -> dict[str, FloatArray]:
    """Screws (N, 6), moments about the platform point, as forces, couples or screws.

    Returns the unit screw (a force rewritten ``[s; p × s]``, a couple ``[0; n]``),
    ``kind`` (0 force, 1 couple, 2 screw), the unit direction, the axis point nearest
    the platform point, the pitch (0 for forces, inf for couples) and ``clear``: the
    type is decided by a factor ``_LINE_MARGIN`` on either side of ``DEFAULT_LINE_TOL``
    (a couple's direction, a force's pitch at rounding level; a force not nearly at
    infinity, a screw's pitch not nearly zero).
    """
    h = pitches(w, scale)
    couple = np.isinf(h)
    size_s = np.linalg.norm(w[:, :3], axis=1)
    unit = w / np.where(couple | (size_s == 0), 1.0, size_s)[:, None]
    s = unit[:, :3]
    hh = np.where(couple, 0.0, h)
    foot = cross(s, unit[:, 3:] - hh[:, None] * s)
    point = foot - s * np.einsum("ni,ni->n", foot, s)[:, None]
    force = ~couple & (np.abs(h) <= _PITCH_TOL * scale)
    screw = unit.copy()
    screw[force, 3:] = cross(point[force], s[force])
    size_m = np.linalg.norm(w[:, 3:], axis=1)
    n = w[:, 3:] / np.where(size_m > 0, size_m, 1.0)[:, None]
    screw[couple, :3] = 0.0
    screw[couple, 3:] = n[couple]
    clear = np.where(
        couple,
        size_s * scale * _LINE_MARGIN <= _PITCH_TOL * size_m,
        (size_s * scale >= _LINE_MARGIN * _PITCH_TOL * size_m)
        & np.where(
            force,
            np.abs(hh) * _LINE_MARGIN <= _PITCH_TOL * scale,
            np.abs(hh) >= _LINE_MARGIN * _PITCH_TOL * scale,
        ),
    )
    return {
        "screw": screw,
        "kind": np.where(couple, 1, np.where(force, 0, 2)),
        "direction": np.where(couple[:, None], n, s),
        "point": point,
        "pitch": np.where(force, 0.0, h),
        "clear": clear & np.where(couple, size_m > 0, size_s > 0),
    }


def lines_in_coset(
    w: FloatArray, others: FloatArray, scale: float, pivot: FloatArray | None = None
) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    """An element of ``w + span(others)`` of zero pitch near ``w``, for stacks w (N, 6),
    others (N, k, 6); ``w`` itself where it is a line or a couple already, or where none
    is found. And ``clear`` (N,): where the choice is far from degenerate.

    With ``pivot`` (N, 3), a point (about the same origin as the moments), ``w`` is first
    moved by the couples among ``others`` to the element of its coset whose moment about
    the pivot is least: the line through the pivot where the coset has one (an actuation
    force through its leg's platform pivot, :func:`leg_pivots`), whatever the couples'
    angle to ``w``'s direction; the rules below then apply to that element.

    Where ``others`` hold couples ``[0; n]``, adding them changes only the moment:
    s·(m + Σ α_j n_j) = 0 is linear in α, and its least-norm solution is the smallest
    change that makes ``w`` a line. Otherwise each other screw c is tried alone: the
    pitch condition ``(s_w + λ s_c)·(m_w + λ m_c) = 0`` is a quadratic in λ; the
    smallest real root wins (the first on a tie). Clear, for couples (one or several,
    orthonormal, so the correction does not depend on their basis): |(n_j · s)_j| at least
    ``CLEAR_RANK`` of |s| |n|; for one other screw: the linear coefficient at least
    ``CLEAR_RANK`` of what it multiplies, the quadratic neither near a double root nor
    near a tie between its roots (``_TIE``: the two paths' inputs differ by rounding
    only); with several screws not all couples, only a ``w`` that needed nothing is clear.
    """
    n_poses, k = others.shape[:2]
    if k == 0:
        return np.array(w, dtype=float, copy=True), np.ones(n_poses, dtype=bool)
    flat = others.reshape(-1, 6)
    couple = np.isinf(pitches(flat, scale)).reshape(n_poses, k)
    if pivot is not None:
        w = _through_pivot(w, others * couple[..., None], pivot, scale)
    h = pitches(w, scale)
    done = np.isinf(h) | (np.abs(h) <= _PITCH_TOL * scale)
    out = np.array(w, dtype=float, copy=True)
    sw, mw = w[:, :3], w[:, 3:]
    along = np.einsum("nki,ni->nk", others[..., 3:], sw) * couple
    size = np.einsum("nk,nk->n", along, along)
    by_couples = ~done & couple.any(axis=1) & (size > 0)
    if by_couples.any():
        at = np.flatnonzero(by_couples)
        alpha = -np.einsum("ni,ni->n", sw[at], mw[at])[:, None] * along[at] / size[at, None]
        out[at] = w[at] + np.einsum("nk,nki->ni", alpha, others[at] * couple[at, :, None])
    sc, mc = others[..., :3], others[..., 3:]
    a2 = np.einsum("nki,nki->nk", sc, mc)
    a1 = np.einsum("ni,nki->nk", sw, mc) + np.einsum("nki,ni->nk", sc, mw)
    a0 = np.broadcast_to(np.einsum("ni,ni->n", sw, mw)[:, None], a2.shape)
    linear = np.abs(a2) <= 1e-14 * (np.abs(a1) + np.abs(a0))
    disc = a1 * a1 - 4 * a2 * a0
    root = np.sqrt(np.maximum(disc, 0.0))
    safe = np.where(linear, 1.0, a2)
    lam = np.stack([(-a1 + root) / (2 * safe), (-a1 - root) / (2 * safe)], axis=2)
    lam[..., 0] = np.where(linear, -a0 / np.where(a1 == 0, 1.0, a1), lam[..., 0])
    valid = np.stack([np.where(linear, a1 != 0, disc >= 0), ~linear & (disc >= 0)], axis=2)
    candidates = w[:, None, None, :] + lam[..., None] * others[:, :, None, :]
    valid &= np.linalg.norm(candidates[..., :3], axis=-1) > 0
    size_lam = np.where(valid, np.abs(lam), np.inf).reshape(n_poses, -1)
    best = np.argmin(size_lam, axis=1)
    found = np.isfinite(size_lam[np.arange(n_poses), best])
    by_roots = ~done & ~by_couples & found
    chosen = candidates.reshape(n_poses, -1, 6)[np.arange(n_poses), best]
    out[by_roots] = chosen[by_roots]
    # Couples only: the correction divides by |along|, which must not be small.
    by_couples_clear = np.sqrt(size) >= CLEAR_RANK * np.max(
        np.linalg.norm(others[..., 3:], axis=2), axis=1
    ) * np.linalg.norm(sw, axis=1)
    if k > 1:
        return out, done | (couple.all(axis=1) & by_couples_clear)
    first, second = lam[:, 0, 0], lam[:, 0, 1]
    b1, b0, b2, dd = a1[:, 0], a0[:, 0], a2[:, 0], disc[:, 0]
    quadratic = (np.abs(dd) >= _TIE * (b1 * b1 + np.abs(4 * b2 * b0))) & (
        np.abs(np.abs(first) - np.abs(second)) >= _TIE * (np.abs(first) + np.abs(second))
    )
    conditioned = np.where(
        couple[:, 0],
        by_couples_clear,
        np.where(linear[:, 0], np.abs(b1) >= CLEAR_RANK * np.abs(b0), quadratic),
    )
    return out, done | conditioned


def _through_pivot(
    w: FloatArray, couples: FloatArray, pivot: FloatArray, scale: float
) -> FloatArray:
    """``w + Σ α_j c_j`` (N, 6) for the couples ``c`` (N, k, 6; zero rows are no couple)
    whose moment about ``pivot`` (N, 3) is least: ``m + Σ α_j n_j`` nearest ``pivot × s``
    in least squares (the couples' moments, SVD-based ``pinv``: well conditioned, the
    couples of a system being independent). Where the coset has a line through the pivot
    this is that line to rounding, also where every couple is nearly normal to ``s``
    (there the pitch alone would move the line far away: the SMG's forearm force near
    vertical). Couples (``w``'s direction part at most ``DEFAULT_LINE_TOL``) are kept."""
    s, m = w[:, :3], w[:, 3:]
    axes = np.swapaxes(couples[..., 3:], 1, 2)  # (N, 3, k): the couples' moments
    alpha = np.einsum("nki,ni->nk", np.linalg.pinv(axes), cross(pivot, s) - m)
    moved = w + np.einsum("nk,nki->ni", alpha, couples)
    keep = np.isinf(pitches(w, scale))
    return np.asarray(np.where(keep[:, None], w, moved))


def settled(relative: FloatArray, rank: int) -> npt.NDArray[np.bool_]:
    """Where relative singular values (N, k), largest first, give ``rank`` clearly: the
    ``rank``-th at least ``CLEAR_RANK`` and the next at most ``ROUNDING`` (a structural
    zero), so no threshold between them (a tolerance or its accuracy) decides otherwise."""
    ok = np.ones(relative.shape[0], dtype=bool)
    if 0 < rank <= relative.shape[1]:
        ok &= relative[:, rank - 1] >= CLEAR_RANK
    if rank < relative.shape[1]:
        ok &= relative[:, rank] <= ROUNDING
    return ok


def orientation_signs(rows: FloatArray, reference: FloatArray) -> FloatArray:
    """+1 where det(rows · referenceᵀ) ≥ 0, else -1, for stacks of k rows (N, k, 6)
    against ``reference`` (N, k, 6) or (k, 6): the orientation of the span of each
    stack relative to the reference rows (+1 for k = 0)."""
    n, k = rows.shape[:2]
    if k == 0:
        return np.ones(n)
    value = np.linalg.det(rows @ np.swapaxes(reference, -1, -2))
    return np.where(value >= 0, 1.0, -1.0)


_REFERENCE = np.sqrt([1.0, 2.0, 3.0, 5.0, 7.0, 11.0]) / np.sqrt(29.0)


def _reference_frame() -> FloatArray:
    """A fixed generic orthonormal frame of screw space (rows), its first row ``_REFERENCE``:
    Gram–Schmidt of ``r`` and ``r_i cos(j i)`` (j = 1…5, i = 0…5), with r = (√1, √2, √3, √5,
    √7, √11)."""
    r = _REFERENCE * np.sqrt(29.0)
    seeds = np.array([r, *(r * np.cos(j * np.arange(6.0)) for j in range(1, 6))])
    q, upper = np.linalg.qr(seeds.T)
    frame = (q * np.where(np.diag(upper) < 0, -1.0, 1.0)).T
    frame.setflags(write=False)
    return np.asarray(frame, dtype=float)


_REFERENCE_FRAME = _reference_frame()


def canonical_signs(screws: FloatArray, scale: float) -> FloatArray:
    """+1 or -1 for each screw (N, 6): the sign that makes its dimensionless form point
    along the fixed generic direction ``_REFERENCE``. An SVD's sign can flip under
    rounding when singular values tie; this choice does not (it fails only for screws
    normal to that direction)."""
    return np.where(scaled_rows(screws, scale) @ _REFERENCE >= 0, 1.0, -1.0)


def constraint_lines(
    system: FloatArray,
    scale: float,
    tol: float,
    rank: int | None = None,
    direction_rank: int | None = None,
) -> tuple[FloatArray, int, int, npt.NDArray[np.bool_]]:
    """A basis of each screw system (N, k, 6) preferring lines, in its canonical form.

    An orthonormal basis of the system
    (:func:`gcasing.verdict.screw_systems.orthonormal_rows`); with two rows or more, its
    couples first (the combinations with no direction part, from
    the SVD of the direction parts), then each remaining screw replaced by a zero-pitch
    element of its coset (:func:`lines_in_coset`, against the rows after it and the
    lines found). Each row is signed canonically (:func:`canonical_signs`), and the
    basis oriented canonically (det(C F_rᵀ) ≥ 0, C the rows in coordinates (s, m/L),
    F_r the first rows of a fixed generic frame; the last row turned if needed).

    ``rank`` and ``direction_rank`` (of the system and of its direction part) are the
    structure's where given (a stack of poses of one structure); else each is decided
    at ``tol`` for a stack of one (a single pose). Returns the lines (N, rank, 6), the
    two ranks and where every decision is clear (ranks :func:`settled`, each coset's
    line found clearly).
    """
    n = system.shape[0]
    basis, ranks, relative = orthonormal_rows(system, scale, tol)
    clear = np.ones(n, dtype=bool)
    if rank is None:
        rank = int(ranks[0]) if n else 0
    else:
        clear &= (ranks == rank) & settled(relative, rank)
    basis = basis[:, :rank]
    if rank < 2:
        lines = basis  # one row: its own line
        direction_rank = rank if direction_rank is None else direction_rank
    else:
        # Couples: combinations with zero direction part (right singular vectors of the
        # direction parts beyond their rank).
        _, sigma, vt = np.linalg.svd(np.swapaxes(basis[..., :3], 1, 2), full_matrices=True)
        top = np.maximum(1.0, sigma[:, :1])
        if direction_rank is None:
            direction_rank = int(np.sum(sigma[0] > tol * top[0])) if n else 0
        else:
            clear &= settled(sigma / top, direction_rank)
        if direction_rank == 0:
            # A system of couples only: kept as it is (an SVD of the rounding noise in its
            # direction part would only turn it arbitrarily).
            lines = basis
        else:
            found = list(np.swapaxes(vt[:, direction_rank:] @ basis, 0, 1))
            rest = list(np.swapaxes(vt[:, :direction_rank] @ basis, 0, 1))
            while rest:
                w = rest.pop(0)
                others = rest + found
                stacked = np.stack(others, axis=1) if others else np.zeros((n, 0, 6))
                line, ok = lines_in_coset(w, stacked, scale)
                clear &= ok
                found.append(line)
            lines = np.stack(found, axis=1)
    lines = lines * canonical_signs(lines.reshape(-1, 6), scale).reshape(n, rank)[..., None]
    if rank >= 2:
        turn = orientation_signs(scaled_rows(lines, scale), _REFERENCE_FRAME[:rank])
        lines[:, -1] *= turn[:, None]
    return lines, rank, int(direction_rank), clear


def _aligned(
    rows: list[FloatArray], previous: list[FloatArray], origin: FloatArray, scale: float
) -> list[FloatArray]:
    """``rows`` re-oriented to follow ``previous`` (the same leg at a neighbouring pose).

    A system of couples only is rotated within itself onto the previous basis
    (orthogonal Procrustes), so the rows vary continuously along a path. Other rows
    (lines) are matched to the previous rows of the same type they overlap most (the
    basis of a system of several lines may come in another order at the next pose) and
    flipped in sign to follow them, which keeps them lines. Last, the orientation of the
    system is kept, det(N Oᵀ) > 0 for the new and previous rows in dimensionless form,
    by turning the least certain row if needed: that is what makes ``det`` continuous.
    """
    if len(rows) != len(previous) or not rows:
        return rows
    new = normalised_rows(np.array(rows), origin, scale)
    old = normalised_rows(np.array(previous), origin, scale)
    if np.allclose(new[:, :3], 0.0) and np.allclose(old[:, :3], 0.0) and len(rows) > 1:
        u, _, vt = np.linalg.svd(old @ new.T)
        rotated = (u @ vt) @ new
        out = [np.r_[np.zeros(3), r[3:] / np.linalg.norm(r[3:])] for r in rotated]
    else:
        order = _matching(new, old)
        rows = [rows[i] for i in order]
        new = new[order]
        out = [r if float(n @ o) >= 0 else -r for r, n, o in zip(rows, new, old, strict=True)]
    turned = normalised_rows(np.array(out), origin, scale)
    overlap = turned @ old.T
    if orientation_signs(turned[None], old)[0] < 0:
        k = int(np.argmin(np.abs(np.diag(overlap))))
        out[k] = -out[k]
    return out


def _matching(new: FloatArray, old: FloatArray) -> list[int]:
    """For each previous row, the new row (of the same type: couple or not) it overlaps
    most, greedily by |overlap|; the identity when the types do not correspond."""
    couple_new = np.linalg.norm(new[:, :3], axis=1) <= _PITCH_TOL * np.linalg.norm(new, axis=1)
    couple_old = np.linalg.norm(old[:, :3], axis=1) <= _PITCH_TOL * np.linalg.norm(old, axis=1)
    identity = list(range(new.shape[0]))
    if sorted(couple_new.tolist()) != sorted(couple_old.tolist()):
        return identity
    overlap = np.abs(old @ new.T)
    overlap[couple_old[:, None] != couple_new[None, :]] = -1.0
    order = [-1] * new.shape[0]
    free_old, free_new = set(identity), set(identity)
    for flat in np.argsort(-overlap, axis=None, kind="stable"):
        i, j = divmod(int(flat), new.shape[0])
        if i in free_old and j in free_new and overlap[i, j] >= 0:
            order[i] = j
            free_old.discard(i)
            free_new.discard(j)
    return order if not free_old else identity
