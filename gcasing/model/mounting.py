"""Mounting a closed-loop model: the closed configuration nearest a given one.

:func:`mount` solves the closure equations of a :class:`~gcasing.model.loops.LoopModel`
(its residual and Jacobian) from a start configuration, with some joints fixed: a
bounded Gauss–Newton descent to the closed set (:func:`_close`; to the file's printed
precision, the least-squares point across the closure), then pull-back steps toward
the start within the closed set (:func:`_pull_back`), so that the result is the
nearest closed configuration in the distance of :func:`distance`. What it found is a
:class:`Mounting`; a start that does not close is a :class:`MountingError` naming the
loops left open (:func:`_open_loops`). How closed is closed is
:class:`gcasing.model.precision.ClosureTolerance`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import GcasingError
from gcasing.model.loop_parts import Coupling
from gcasing.model.loops import _TRANSLATIONS, CLOSURE_TOL, LoopModel
from gcasing.model.precision import ClosureTolerance, rank_tolerance

__all__ = ["Mounting", "MountingError", "distance", "mount"]


_MAX_ITERATIONS = 100


class MountingError(GcasingError):
    """No closed configuration was found near the one asked for."""


@dataclass(frozen=True)
class Mounting:
    """A closed configuration and how it was found.

    ``initial_gap`` and ``residual`` are the closure residual's largest position error
    (metres) and largest rotation error (radians) at the start and at ``q``;
    ``distance`` is how far ``q`` is from the start (:func:`distance`), ``pulls`` the
    number of pull-back steps taken toward the start within the closed set, and
    ``stationarity`` the norm of the distance's gradient along the closed set at ``q``
    (zero at a nearest point; NaN when no pull-back was asked). ``tolerance`` is the
    largest position error (metres) and rotation error (radians) that counted as
    closed, from ``tolerance_source`` (:data:`gcasing.model.precision.SOURCES`: the file's
    printed precision, ``--closure-tolerance``, or the default :data:`CLOSURE_TOL`);
    ``relative_residual`` the norm of the scaled residual at ``q``
    (:meth:`LoopModel.scaled`), from which the verdict's rank tolerance follows
    (:func:`gcasing.model.precision.rank_tolerance`).
    """

    q: FloatArray
    initial_gap: tuple[float, float]
    residual: tuple[float, float]
    iterations: int
    fixed: dict[str, float]
    distance: float = math.nan
    pulls: int = 0
    stationarity: float = math.nan
    tolerance: tuple[float, float] = (math.nan, math.nan)
    tolerance_source: str = "default"
    relative_residual: float = 0.0


def _loop_gaps(lm: LoopModel, residual: FloatArray) -> list[tuple[float, float]]:
    """Per loop of ``lm``, the norm of its position rows (metres) and of its rotation
    rows (radians) in ``residual`` (:meth:`LoopModel.residual`)."""
    out = []
    row = 0
    for loop in lm.loops:
        split = row + loop.position_rows
        out.append(
            (
                float(np.linalg.norm(residual[row:split])),
                float(np.linalg.norm(residual[split : row + loop.rows])),
            )
        )
        row += loop.rows
    return out


def _gaps(lm: LoopModel, residual: FloatArray) -> tuple[float, float]:
    per_loop = _loop_gaps(lm, residual)
    position = max((p for p, _ in per_loop), default=0.0)
    rotation = max((r for _, r in per_loop), default=0.0)
    row = sum(loop.rows for loop in lm.loops)
    if residual.size > row:  # the couplings' rows (radians, or metres of a slide)
        rotation = max(rotation, float(np.max(np.abs(residual[row:]))))
    return position, rotation


def _weights(lm: LoopModel) -> FloatArray:
    """Per velocity coordinate, the unit of :func:`distance`: 1 for a rotation (radian),
    ``1 / length_scale`` for a prismatic joint's translation."""
    w = np.ones(lm.model.nv)
    for name, (start, stop) in lm.columns.items():
        if lm.model.joints[lm.model.getJointId(name)].shortname() in _TRANSLATIONS:
            w[start:stop] = 1.0 / lm.length_scale
    return w


def distance(lm: LoopModel, q0: FloatArray, q: FloatArray) -> float:
    """``‖W (q ⊖ q0)‖``: the norm of ``pin.difference(q0, q)`` (the velocity that takes
    ``q0`` to ``q`` in unit time) with translations divided by the length scale
    (:func:`_weights`) — radians for revolute joints, scaled lengths for prismatic ones."""
    import pinocchio as pin

    return float(np.linalg.norm(_weights(lm) * pin.difference(lm.model, q0, q)))


_STEP_BOUND = 0.5  # radians (or scaled lengths): the largest Gauss–Newton step
_STALLED = 0.5  # a step that keeps more than this fraction of ‖r‖ is slow progress
_STATIONARY = 1e-6  # a step that removes less than this fraction of ‖r‖ is none


def _within(gaps: tuple[float, float], limits: tuple[float, float] | None) -> bool:
    return limits is not None and gaps[0] <= limits[0] and gaps[1] <= limits[1]


def _search(
    lm: LoopModel, q: FloatArray, free: list[int], step: FloatArray, norm: float
) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """The backtracking line search along ``step`` (at most :data:`_STEP_BOUND`): the
    first of the steps ``α step`` (α = 1, 1/2, ... down to 1e-4) that lowers the scaled
    residual below ``norm``, else the last tried: ``(q, residual, r, ‖r‖)`` (the
    residual, :meth:`LoopModel.residual`, and ``r`` it scaled)."""
    import pinocchio as pin

    largest = float(np.max(np.abs(step))) if step.size else 0.0
    if largest > _STEP_BOUND:  # keep Newton in its basin
        step = step * (_STEP_BOUND / largest)
    alpha = 1.0
    while True:
        v = np.zeros(lm.model.nv)
        v[free] = alpha * step
        trial = np.asarray(pin.integrate(lm.model, q, v), dtype=float)
        raw = lm.residual(trial)
        r_trial = lm.scaled(raw)
        n_trial = float(np.linalg.norm(r_trial))
        if n_trial < norm or alpha < 1e-4:
            return trial, raw, r_trial, n_trial
        alpha /= 2


def _pinv_step(c: FloatArray, sigma: FloatArray, vt: FloatArray, cut: float) -> FloatArray:
    """``V Σ⁺ c`` over the singular values above ``cut`` (``c = Uᵀ(−r)``)."""
    keep = sigma > cut
    return np.asarray(vt[keep].T @ (c[keep] / sigma[keep]), dtype=float)


def _close(
    lm: LoopModel,
    q: FloatArray,
    free: list[int],
    tol: float,
    max_iterations: int,
    limits: tuple[float, float] | None = None,
) -> tuple[FloatArray, FloatArray, float, int]:
    """Gauss–Newton on the scaled residual from ``q`` (free velocity coordinates
    ``free``) to ``‖r‖ ≤ tol`` or a stationary residual: ``(q, residual, ‖r‖, steps)``
    (the residual at ``q``, :meth:`LoopModel.residual`, unscaled).

    Minimum-norm steps ``δv = −K⁺ r`` (singular values below 1e-12 of the largest
    dropped), at most :data:`_STEP_BOUND`, with a backtracking line search
    (:func:`_search`). A file rounded to its printed digits has directions along which
    ``K`` is of the rounding's order (the mechanism's motions, which a redundant closure
    holds only to the rounding): the Gauss–Newton step along them is huge and useless.
    So, given ``limits`` (metres, radians: the file's precision,
    :class:`gcasing.model.precision.ClosureTolerance`), a step that does not halve the
    residual is tried again without the singular values at most ``limits`` relative to
    the length scale, and the better of the two is taken; once the residual is within
    ``limits``, only that truncated step is taken, also without the singular values at
    most ``‖r‖ / _STEP_BOUND`` (a direction along which a step of the bound changes the
    residual by less than the residual itself cannot close it near here): Gauss–Newton
    then converges to the least-squares point across the closure instead of wandering
    along it. Stops when a step removes less than :data:`_STATIONARY` of ``‖r‖``.
    """
    raw = lm.residual(q)
    r = lm.scaled(raw)
    norm = float(np.linalg.norm(r))
    iterations = 0
    precision = 0.0 if limits is None else limits[0] / lm.length_scale
    while norm > tol and iterations < max_iterations:
        iterations += 1
        K = lm.scaled(lm.jacobian(q))[:, free]
        if K.size == 0:
            break
        u, sigma, vt = np.linalg.svd(K, full_matrices=False)
        top = float(sigma[0]) if sigma.size else 0.0
        c = u.T @ -r
        exact = 1e-12 * top
        cut = max(exact, precision * top)
        if precision > 0 and _within(_gaps(lm, raw), limits):
            # Closed to the file's precision: no chase along the closure.
            step = _pinv_step(c, sigma, vt, max(cut, norm / _STEP_BOUND))
            found = _search(lm, q, free, step, norm)
        else:
            found = _search(lm, q, free, _pinv_step(c, sigma, vt, exact), norm)
            if found[3] > _STALLED * norm and cut > exact:
                other = _search(lm, q, free, _pinv_step(c, sigma, vt, cut), norm)
                if other[3] < found[3]:
                    found = other
        trial, raw_trial, r_trial, n_trial = found
        if n_trial >= norm:
            break  # a local minimum of ‖r‖
        stationary = n_trial > (1 - _STATIONARY) * norm
        q, raw, r, norm = trial, raw_trial, r_trial, n_trial
        if stationary:
            break
    return q, raw, norm, iterations


_MAX_PULLS = 50
_NULL_RCOND = 1e-9  # relative singular value below which a direction of K is free


def _pull_back(
    lm: LoopModel,
    q: FloatArray,
    q0: FloatArray,
    free: list[int],
    tol: float,
    limits: tuple[float, float] | None = None,
) -> tuple[FloatArray, int, float]:
    """From the closed ``q``, steps that shorten :func:`distance` to ``q0`` along the
    closed set: the Gauss–Newton step of ``½‖W (q ⊖ q0)‖²`` restricted to the
    closure's tangent space ``null(K)`` (``pin.dDifference`` is the exact derivative
    of ``q ⊖ q0``), then closed again (:func:`_close`), halved until the distance
    falls. Stops when the gradient along ``null(K)`` is at roundoff or no step
    shortens the distance. Returns ``(q, steps, gradient norm along null(K))``.

    ``null(K)`` counts singular values up to the rank tolerance of the residual at ``q``
    (:func:`gcasing.model.precision.rank_tolerance` of :data:`_NULL_RCOND`); a step is closed
    when its residual is within ``limits`` (metres, radians; default ``tol`` on the
    scaled residual)."""
    import pinocchio as pin

    w = _weights(lm)[free]
    steps, gradient = 0, math.nan
    here = distance(lm, q0, q)
    for _ in range(_MAX_PULLS):
        r = lm.scaled(lm.residual(q))
        rcond = rank_tolerance(_NULL_RCOND, float(np.linalg.norm(r)))
        K = lm.scaled(lm.jacobian(q))[:, free]
        _, sigma, vt = np.linalg.svd(K) if K.size else (None, np.zeros(0), np.eye(len(free)))
        rank = int(np.sum(sigma > rcond * sigma[0])) if sigma.size and sigma[0] > 0 else 0
        N = vt[rank:].T  # free velocity coordinates
        if N.shape[1] == 0:
            return q, steps, 0.0
        e = w * np.asarray(pin.difference(lm.model, q0, q), dtype=float)[free]
        D = w[:, None] * np.asarray(pin.dDifference(lm.model, q0, q, pin.ARG1))[np.ix_(free, free)]
        A = D @ N
        g = A.T @ e
        gradient = float(np.linalg.norm(g))
        if gradient <= 1e-12 * max(1.0, here):
            break
        y = np.linalg.lstsq(A, -e, rcond=1e-12)[0]
        alpha, moved = 1.0, False
        while alpha >= 1.0 / 64:
            v = np.zeros(lm.model.nv)
            v[free] = alpha * (N @ y)
            trial, residual, norm, _ = _close(
                lm, np.asarray(pin.integrate(lm.model, q, v), dtype=float), free, tol, 20, limits
            )
            closed = norm <= tol if limits is None else _within(_gaps(lm, residual), limits)
            there = distance(lm, q0, trial)
            if closed and there < here:
                q, here, moved = trial, there, True
                break
            alpha /= 2
        if not moved:
            break
        steps += 1
    return q, steps, gradient


_NAMED_OPEN = 3  # the open loops a failed mounting names
_ALONE_CHECKS = 32  # the open loops (the widest first) it tries to close alone


def _open_loops(
    lm: LoopModel,
    q: FloatArray,
    free: list[int],
    tol: float,
    limits: tuple[float, float],
    held: bool = False,
) -> str:
    """Where a failed mounting stays open, for its error line, e.g. ``"; 5 of 11 loops
    stay open even alone (check their type and frames): closedloop10_A~closedloop10_B
    0.0205 m, 0.0508 rad; ...; 2 more"`` (example-parallel-robots' kangaroo_like).

    Each loop open at ``q`` (the closest configuration found: gap above ``limits``) is
    closed again alone, every other loop and coupling removed, the same joints free,
    from ``q`` (:func:`_close`; the :data:`_ALONE_CHECKS` widest open). A loop that stays
    open alone cannot be met by the joints between its two frames near there, whatever
    the rest of the mechanism does: its type (a ``6d`` weld where the joints leave
    fewer than six motions between the frames) or its frames are the place to look;
    those are named, with their gap alone, the widest first (position over the length
    scale plus rotation). When every open loop closes alone, the loops conflict with one
    another, and the widest open at ``q`` are named. With joints ``held`` (not in
    ``free``), a loop open alone may be open only because of them: the line says so
    instead of pointing at the file. Couplings are not named (their gap is in the
    residual's radians)."""
    from dataclasses import replace

    def width(gap: tuple[float, float]) -> float:
        return gap[0] / lm.length_scale + gap[1]

    gaps = _loop_gaps(lm, lm.residual(q))
    open_ = sorted(
        (k for k, gap in enumerate(gaps) if not _within(gap, limits)),
        key=lambda k: -width(gaps[k]),
    )
    if not open_:
        return ""
    alone_open = []
    for k in open_[:_ALONE_CHECKS]:
        alone = replace(lm, loops=(lm.loops[k],), couplings=())
        _, residual, norm, _ = _close(alone, q, free, tol, _MAX_ITERATIONS, limits)
        gap = _gaps(alone, residual)
        if norm > tol and not _within(gap, limits):
            alone_open.append((k, gap))
    if alone_open:
        alone_open.sort(key=lambda item: -width(item[1]))
        named = alone_open
        why = "with those joints held" if held else "(check their type and frames)"
        head = f"{len(alone_open)} of {len(lm.loops)} loops stay open even alone {why}"
    else:
        named = [(k, gaps[k]) for k in open_]
        head = f"{len(open_)} of {len(lm.loops)} loops open, each closes alone (they conflict)"
    parts = []
    for k, gap in named[:_NAMED_OPEN]:
        loop = lm.loops[k]
        text = f"{loop.frame_a}~{loop.frame_b} {gap[0]:.3g} m"
        if loop.rows > loop.position_rows:
            text += f", {gap[1]:.3g} rad"
        parts.append(text)
    more = f"; {len(named) - _NAMED_OPEN} more" if len(named) > _NAMED_OPEN else ""
    return f"; {head}: {'; '.join(parts)}{more}"


def mount(
    lm: LoopModel,
    q0: FloatArray,
    fixed: Mapping[str, float] | None = None,
    *,
    tol: float = CLOSURE_TOL,
    max_iterations: int = _MAX_ITERATIONS,
    nearest: bool = True,
    closure: ClosureTolerance | None = None,
    anchor: FloatArray | None = None,
) -> Mounting:
    """The closed configuration nearest ``q0`` (joints of ``fixed`` held at their values;
    a held tendon of ``fixed``, :meth:`LoopModel.held_tendons`, held at its length by
    one more row ``Σ coef·q − value``, a coupling of the mounting alone).

    First minimum-norm Gauss–Newton steps ``δv = −K⁺ r`` on the scaled residual (the
    Moore–Penrose step moves ``q`` as little as the linearised closure allows: to first
    order, the nearest), with a backtracking line search on ``‖r‖``, steps through
    ``pin.integrate``, to ``‖r‖ ≤ tol`` or, for a file closed only to its printed
    precision, the least-squares point across the closure (:func:`_close`); then
    (``nearest``) :func:`_pull_back` toward ``q0`` within the closed set, to a
    configuration where the :func:`distance` to ``q0`` is stationary along the closure's
    tangent space (a local minimum: a step along it and a new closure does not shorten
    the distance). With ``anchor``, the closure starts from ``q0`` but the pull-back is
    toward ``anchor`` (with ``fixed`` set): a continuation's step closes from the last
    configuration, and the motions left free with ``fixed`` held (idle spins,
    uncontrolled motions) settle where they are nearest the anchor, whatever the path
    (``Mounting.distance`` stays the distance from ``q0``).

    ``closure`` (:class:`gcasing.model.precision.ClosureTolerance`; default: ``tol`` length
    scales and radians, an exact closure) says which residual counts as closed, by
    :meth:`~gcasing.model.precision.ClosureTolerance.limits` at the configuration reached.
    Raises :class:`MountingError` when the residual is above it, naming both.
    """
    closure = closure or ClosureTolerance()
    fixed = dict(fixed or {})
    tendons = lm.held_tendons()
    lengths = {k: v for k, v in fixed.items() if k in tendons}
    if lengths:  # each held tendon: one more row, its length less the value asked
        holds = tuple(
            Coupling(f"{k} held", "tendon", tendons[k].joints, (), (0.0, 0.0), (v, 0, 0, 0, 0))
            for k, v in lengths.items()
        )
        lm = dataclasses.replace(lm, couplings=(*lm.couplings, *holds))
    held_values = {k: v for k, v in fixed.items() if k not in lengths}
    start = lm.configuration(held_values, q0)
    held = set(fixed) - set(lengths)
    free = lm.dofs([j for j in lm.joints if j not in held])
    initial = _gaps(lm, lm.residual(start))
    limits = closure.limits(lm, start)
    q, residual, norm, iterations = _close(lm, start, free, tol, max_iterations, limits)
    final = _gaps(lm, residual)
    limits = closure.limits(lm, q)
    if norm > tol and not _within(final, limits):
        what = f" with {', '.join(f'{k}={v:.6g}' for k, v in fixed.items())} held" if fixed else ""
        raise MountingError(
            f"{lm.path}: no closed configuration found{what}: residual "
            f"{final[0]:.3g} m, {final[1]:.3g} rad after {iterations} steps from a gap of "
            f"{initial[0]:.3g} m, {initial[1]:.3g} rad (tolerance {closure.describe(limits)})"
            f"{_open_loops(lm, q, free, tol, limits, bool(fixed))}"
        )
    pulls, gradient = 0, math.nan
    if nearest:
        target = start if anchor is None else lm.configuration(held_values, anchor)
        q, pulls, gradient = _pull_back(lm, q, target, free, tol, limits)
        residual = lm.residual(q)
    return Mounting(
        q,
        initial,
        _gaps(lm, residual),
        iterations,
        fixed,
        distance(lm, start, q),
        pulls,
        gradient,
        limits,
        closure.source,
        float(np.linalg.norm(lm.scaled(residual))),
    )
