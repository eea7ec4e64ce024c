"""One leg of one pose, for the compiled verdict: its chains with their actuators locked,
its wrench system, constraint lines and actuation lines (issue #25 item 2).

One-pose forms of :mod:`gcasing.verdict.leg_systems`' stacked ``leg_stack`` and its clear
tests, driven by the plan's tables (:mod:`gcasing.engine.pose_kernel` describes them) and
written on workspace rows like :mod:`gcasing.engine.kernels`. No compiler is imported
here.
"""

from __future__ import annotations

import math

from gcasing._arrays import FloatArray
from gcasing.engine.kernels import (
    CLEAR_RANK,
    ROUNDING,
    IntArray,
    combine,
    least_norm,
    null_space,
    orthonormal,
    orthonormal_rank,
    reciprocal,
    reciprocal_system,
    scale_rows,
    settled,
    unit_rows,
)
from gcasing.engine.line_kernels import constraint_lines, lines_in_coset
from gcasing.engine.small_linalg import copy_rows, norm, zero_rows


def chain_rank_clear(
    w: FloatArray,
    rows: int,
    k: int,
    acting: int,
    n_acting: int,
    pool: IntArray,
    rank: int,
    r: int,
    locked: int,
    smallest: float,
    scale: float,
    tol: float,
    th: FloatArray,
    top: int,
) -> bool:
    """Whether a chain's screws (k, 6) ``rows ..`` have ``rank`` clearly, by the bound on
    one actuated row (``pool[acting]``) beyond passive rows of rank ``r`` (6 - r locked
    wrenches ``locked ..``) where it serves, else by their orthonormal rows
    (``verdict.leg_systems._chain_rank_clear``). Scratch: 2k + 14 rows."""
    if n_acting == 1 and rank == r + 1:
        a = rows + pool[acting]
        copy_rows(w, a, top, 1)
        scale_rows(w, top, 1, scale)
        size = norm(w, top, 0, 6)
        reciprocal(w, locked, 6 - r, a, 1, top)
        total = 0.0
        for j in range(6 - r):
            along = w[top + j, 0] / (scale * size)
            total += along * along
        bound = math.sqrt(total) * min(smallest, 0.73) / (2 * math.sqrt(r + 1))
        if bound >= th[CLEAR_RANK]:
            return True
    rel = top
    found = orthonormal_rank(w, rows, k, scale, tol, rel, rel + 1)
    return found == rank and settled(w, rel, min(k, 6), rank, th)


def chain_step(
    w: FloatArray,
    rows: int,
    chain: int,
    chains: IntArray,
    pool: IntArray,
    scale: float,
    tol: float,
    th: FloatArray,
    forces: int,
    locked: int,
    top: int,
) -> bool:
    """One chain (row ``chain`` of ``chains``; its screws the rows ``rows ..``) with its
    actuators locked (``verdict.leg_systems.chain_transmission`` and the clear tests
    ``leg_stack`` puts on it): its locked wrenches into rows ``locked ..``, its chain
    forces into rows ``forces ..``, and whether every rank and solve is clear.
    Scratch: 3 passive + 4 acting + 40 rows."""
    passive, n_passive = chains[chain, 2], chains[chain, 3]
    subset, n_subset = chains[chain, 4], chains[chain, 5]
    acting, n_acting = chains[chain, 6], chains[chain, 7]
    chain_rank, expected = chains[chain, 8], chains[chain, 9]
    inputs, basis = top, top + n_passive
    twists, gt = basis + 6, basis + 6 + n_acting
    target, x = gt + n_acting, gt + 2 * n_acting
    scratch = x + n_acting
    for p in range(n_passive):
        copy_rows(w, rows + pool[passive + p], inputs + p, 1)
    rank, floor, beyond = reciprocal_system(
        w, inputs, n_passive, scale, tol, pool, subset, n_subset, basis, expected, scratch
    )
    n_locked = 6 - expected
    copy_rows(w, basis + expected, locked, n_locked)
    for m in range(n_acting):
        copy_rows(w, rows + pool[acting + m], twists + m, 1)
        for e in range(n_acting):  # the force of actuator m: unit work on it alone
            w[target + m, e] = 1.0 if e == m else 0.0
    reciprocal(w, twists, n_acting, locked, n_locked, gt)  # gt = (locked · twists)ᵀ
    clear = least_norm(w, gt, n_acting, n_locked, target, n_acting, x, scratch)
    for m in range(n_acting):
        combine(w, x + m, n_locked, locked, forces + m)
    clear = clear and rank == expected and floor >= th[CLEAR_RANK] and beyond <= th[ROUNDING]
    return clear and chain_rank_clear(
        w, rows, chains[chain, 1], acting, n_acting, pool, chain_rank, expected, locked,
        floor, scale, tol, th, scratch,
    )  # fmt: skip


def _leg_wrenches(
    w: FloatArray,
    system: int,
    system_rank: int,
    acting: int,
    n_act: int,
    n_constraint: int,
    th: FloatArray,
    wrenches: int,
    source: int,
    top: int,
) -> tuple[bool, int]:
    """A leg's actuation wrenches (the least-norm ones, outside its constraints) into
    rows ``wrenches ..`` from its wrench system (``system_rank`` orthonormal rows) and its
    actuated screws (rows ``acting ..``), and its constraint system (the system's part
    reciprocal to every actuated screw) into rows ``source ..``; whether the solves and
    the null space's rank are clear, and the constraint system's row count."""
    gt, target, x = top, top + n_act, top + 2 * n_act
    sigma, vt = x + n_act, x + n_act + 1
    scratch = vt + max(system_rank, 1)
    reciprocal(w, acting, n_act, system, system_rank, gt)  # gt = (system · acting)ᵀ
    for a in range(n_act):  # the targets: unit work on one actuated joint each
        for e in range(n_act):
            w[target + a, e] = 1.0 if e == a else 0.0
    clear = least_norm(w, gt, n_act, system_rank, target, n_act, x, scratch)
    for a in range(n_act):  # least norm: outside the constraints
        combine(w, x + a, system_rank, system, wrenches + a)
    if not (n_act and system_rank):
        copy_rows(w, system, source, system_rank)
        return clear, system_rank
    largest = 1.0
    for a in range(n_act):
        for k in range(system_rank):
            largest = max(largest, abs(w[gt + a, k]))
    count = null_space(w, gt, n_act, system_rank, sigma, vt, scratch)
    kept = system_rank - n_constraint
    found = 0
    for i in range(count):
        if w[sigma, i] > 1e-9 * largest:
            found += 1
    for i in range(count):
        w[sigma, i] /= largest
    clear = clear and found == kept and settled(w, sigma, count, kept, th)
    for r in range(system_rank - kept):
        combine(w, vt + kept + r, system_rank, system, source + r)
    return clear, system_rank - kept


def leg_step(
    w: FloatArray,
    screws: int,
    leg: int,
    tables: tuple[IntArray, IntArray, IntArray, IntArray, IntArray, IntArray, IntArray],
    pivot: int,
    scale: float,
    tol: float,
    th: FloatArray,
    frame: FloatArray,
    constraint: int,
    actuation: int,
    forces: int,
    top: int,
) -> bool:
    """One leg (row ``leg`` of the legs' table; the pose's screws the rows ``screws ..``,
    its pivot row ``pivot``): its constraint lines into rows ``constraint ..``, its
    actuation lines into ``actuation ..``, its chain forces into ``forces ..``, and
    whether every rank and choice is the home's clearly
    (``verdict.leg_systems.leg_stack`` with the home ranks)."""
    legs, chains, acts, pool = tables[0], tables[1], tables[2], tables[3]
    first, n_chains, a0, n_act = legs[leg, 0], legs[leg, 1], legs[leg, 2], legs[leg, 3]
    system_rank, n_constraint = legs[leg, 4], legs[leg, 5]
    direction, chain_span = legs[leg, 6], legs[leg, 7]
    n_forces, n_locked = 0, 0
    for c in range(first, first + n_chains):
        n_forces += chains[c, 7]
        n_locked += 6 - chains[c, 9]
    transmitted, acting = top, top + n_locked
    system, rel = acting + n_act, acting + n_act + 6
    wrenches, source = rel + 1, rel + 1 + n_act
    units, scratch = source + 6, source + 6 + max(n_constraint, 1)
    zero_rows(w, forces, n_forces)
    clear, at, put = True, 0, 0
    for c in range(first, first + n_chains):
        ok = chain_step(
            w, screws + chains[c, 0], c, chains, pool, scale, tol, th, forces + at,
            transmitted + put, scratch,
        )  # fmt: skip
        put += 6 - chains[c, 9]
        at += chains[c, 7]
        clear = clear and ok
    for a in range(n_act):
        copy_rows(w, screws + chains[acts[a0 + a, 0], 0] + acts[a0 + a, 1], acting + a, 1)
    rank = orthonormal(w, transmitted, n_locked, scale, tol, system, rel, scratch)
    clear = clear and rank == system_rank and settled(w, rel, min(n_locked, 6), system_rank, th)
    ok, n_source = _leg_wrenches(
        w, system, system_rank, acting, n_act, n_constraint, th, wrenches, source, scratch
    )
    clear = clear and ok
    if n_forces == system_rank:
        found = orthonormal_rank(w, forces, n_forces, scale, tol, rel, scratch)
        clear = clear and found == chain_span and settled(w, rel, min(n_forces, 6), chain_span, th)
    ok = constraint_lines(
        w, source, n_source, scale, tol, n_constraint, direction, th, frame, constraint, scratch
    )
    clear = clear and ok
    copy_rows(w, constraint, units, n_constraint)
    unit_rows(w, units, n_constraint, scale)
    for i in range(n_constraint):
        size = norm(w, units + i, 0, 3)
        if pool[legs[leg, 8] + i]:
            clear = clear and size <= th[ROUNDING]
        else:
            clear = clear and size >= th[CLEAR_RANK]
    for a in range(n_act):
        ok = lines_in_coset(
            w, wrenches + a, constraint, n_constraint, scale, th, pivot, True, actuation + a,
            scratch,
        )  # fmt: skip
        clear = clear and ok
    return clear
