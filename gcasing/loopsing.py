"""The closure-Jacobian verdict of a closed-loop mechanism (no platform needed).

Zlatanov, Fenton and Benhabib (ZFB), "A unifying framework for classification and
interpretation of mechanism singularities", ASME J. Mech. Des. 117(4), 1995, classify
a configuration by the velocity equation ``K q̇ = 0`` split into actuated and passive
coordinates, ``K = [K_a  K_p]`` (:meth:`gcasing.loops.LoopModel.jacobian`):

- *idle* motions are null-space motions that move no body of the mechanism but the
  cut bodies (see :func:`idle_basis`); they exist everywhere (a revolute joint written
  on both sides of a ``6d`` cut, a rod's spin) and are never a singularity;
- *mobility* ``m = dim null(K) − idle``; ``r`` the rank of the actuated coordinates
  over ``null(K)`` (how many actuators can be moved independently);
- *parallel* (actuation-loss) singularity: with ``q̇_a = 0`` a non-idle motion remains
  beyond the mechanism's generic one: ``m − r > m_g − r_g``;
- *input* (serial-type) singularity: the actuators can no longer be moved
  independently: ``r < r_g``.

``m_g`` and ``r_g`` are the generic mobility and actuated rank, read at closed
configurations near the first one analysed (:func:`generic_ranks`); ``m_g ≠ n_a`` is
reported as under- or over-actuation, not as a singularity.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.loops import LoopModel, MountingError, mount

__all__ = [
    "DEFAULT_LOOP_TOL",
    "GenericRanks",
    "LoopVerdict",
    "cut_joints",
    "generic_ranks",
    "idle_basis",
    "loop_verdict",
]

DEFAULT_LOOP_TOL = 1e-9
"""Singular when a relative singular value (σ/σ_max of the column-normalised matrix)
is at most this (the ``--tolerance`` of ``check``)."""

_VIRTUAL_MASS = 1e-12  # kg: a link lighter than this carries nothing


@dataclass(frozen=True)
class GenericRanks:
    """Generic mobility ``mobility`` and actuated rank ``actuated_rank`` (and at how
    many nearby closed configurations they were read)."""

    mobility: int
    actuated_rank: int
    samples: int


@dataclass(frozen=True)
class LoopVerdict:
    """The closure-Jacobian verdict of one closed configuration.

    ``kind`` is ``"none"``, ``"parallel"``, ``"input"`` or ``"parallel+input"``;
    ``actuation`` is ``"full"``, ``"under"`` or ``"over"`` (generic mobility against the
    number of actuators). ``uncontrolled`` (at a parallel singularity) is the passive
    joint motion left with the actuators locked, ``blocked`` (at an input singularity)
    the actuator rate combination no motion of the mechanism produces, each of unit
    norm by joint name. ``sigma_parallel`` and ``sigma_input`` are the relative singular
    values that vanish at each kind (``measure`` the smaller).
    """

    kind: str
    actuation: str
    mobility: int
    generic: GenericRanks
    actuated_rank: int
    idle: int
    idle_motions: list[dict[str, float]]
    actuators: tuple[str, ...]
    sigma_parallel: float
    sigma_input: float
    tolerance: float
    uncontrolled: dict[str, float] = field(default_factory=dict)
    blocked: dict[str, float] = field(default_factory=dict)

    @property
    def measure(self) -> float:
        return min(self.sigma_parallel, self.sigma_input)

    @property
    def singular(self) -> bool:
        return self.kind != "none"


def _null(matrix: FloatArray, tol: float, scale: float | None = None) -> FloatArray:
    """An orthonormal basis (columns) of the null space: singular values at most
    ``tol`` times ``scale`` (default the largest) count as zero."""
    n = matrix.shape[1]
    if matrix.shape[0] == 0:
        return np.eye(n)
    _, sigma, vt = np.linalg.svd(matrix)
    top = float(sigma[0]) if sigma.size else 0.0
    top = top if scale is None else scale
    rank = int(np.sum(sigma > tol * top)) if top > 0 else 0
    return np.asarray(vt[rank:].T, dtype=float)


def _virtual(lm: LoopModel, jid: int) -> bool:
    """A massless link between two joints whose origins coincide: an intermediate link
    by which a spherical or universal joint is written as revolutes."""
    m = lm.model
    children = [j for j in range(1, m.njoints) if m.parents[j] == jid]
    if m.inertias[jid].mass > _VIRTUAL_MASS or len(children) != 1:
        return False
    return bool(np.linalg.norm(m.jointPlacements[children[0]].translation) < 1e-12)


def cut_joints(lm: LoopModel) -> set[str]:
    """Joints whose child link exists only to carry a loop frame (a *cut body*): a
    leaf of the tree (no child joint) holding a loop frame, and the virtual links
    (:func:`_virtual`) above it; with the actuated joints left out."""
    m = lm.model
    carriers = {int(m.frames[f].parentJoint) for f in lm.frame_ids.values()}
    out: set[str] = set()
    for jid in carriers:
        if any(m.parents[j] == jid for j in range(1, m.njoints)):
            continue
        out.add(str(m.names[jid]))
        parent = int(m.parents[jid])
        while parent > 0 and _virtual(lm, parent):
            out.add(str(m.names[parent]))
            parent = int(m.parents[parent])
    return out - set(lm.actuated)


def _scaled(lm: LoopModel, q: FloatArray) -> tuple[FloatArray, FloatArray, list[int]]:
    """The column-normalised closure Jacobian over the free joints' velocities, the
    column norms, and those velocity indices."""
    from gcasing.loops import _scaled_rows

    cols = lm.dofs()
    K = _scaled_rows(lm, lm.jacobian(q))[:, cols]
    norms = np.linalg.norm(K, axis=0)
    # A joint that moves both ends of every loop alike (a serial joint above the loops)
    # has a zero column: it is not normalised (its roundoff would become O(1)).
    top = float(np.max(norms)) if norms.size else 0.0
    norms[norms <= 1e-9 * top] = 1.0
    return K / norms, norms, cols


def idle_basis(lm: LoopModel, q: FloatArray, tol: float = DEFAULT_LOOP_TOL) -> FloatArray:
    """An orthonormal basis of the idle motions at ``q`` (in column-normalised
    coordinates over :meth:`LoopModel.dofs`): ``K q̇ = 0`` and every link that is not a
    cut body (:func:`cut_joints`) nor a virtual link keeps a zero twist (its world
    twist from the supporting joint screws, ``data.J``)."""
    K, norms, cols = _scaled(lm, q)
    cut = cut_joints(lm)
    m = lm.model
    rows = [K]
    twists = lm.body_twists(q)
    for jid in range(1, m.njoints):
        name = str(m.names[jid])
        if name in cut or name not in lm.columns or _virtual(lm, jid):
            continue
        T = twists[name][:, cols] / norms
        T[:3] /= lm.length_scale
        rows.append(T)
    stacked = np.vstack(rows)
    return _null(stacked, tol, float(np.linalg.svd(K, compute_uv=False)[0]))


def _counts(lm: LoopModel, q: FloatArray, tol: float) -> dict[str, Any]:
    K, norms, cols = _scaled(lm, q)
    sigma_top = float(np.linalg.svd(K, compute_uv=False)[0])
    N = _null(K, tol, sigma_top)
    idle = idle_basis(lm, q, tol)
    # The non-idle part of null(K): null(K) ∩ idle^⊥.
    if idle.shape[1]:
        P = N - idle @ (idle.T @ N)
        u, s, _ = np.linalg.svd(P, full_matrices=False)
        M = u[:, : int(np.sum(s > 0.5))]
    else:
        M = N
    act = [cols.index(k) for k in lm.dofs(lm.actuated)]
    A = M[act] if act else np.zeros((0, M.shape[1]))
    s_a = np.linalg.svd(A, compute_uv=False) if A.size else np.zeros(0)
    rank = int(np.sum(s_a > tol)) if s_a.size else 0  # M orthonormal: σ ≤ 1
    return {
        "K": K,
        "norms": norms,
        "cols": cols,
        "idle": idle,
        "motions": M,
        "act": act,
        "mobility": M.shape[1],
        "rank": rank,
        "sigma_top": sigma_top,
    }


def generic_ranks(
    lm: LoopModel, q: FloatArray, tol: float = DEFAULT_LOOP_TOL, *, samples: int = 3
) -> GenericRanks:
    """Generic mobility and actuated rank: the smallest mobility and the largest
    actuated rank at ``q`` and at ``samples`` closed configurations a random step
    (0.2 rad along the closure's tangent space, seeded) away, each closed again
    with :func:`mount` (singular configurations have more mobility or less rank)."""
    import pinocchio as pin

    rng = np.random.default_rng(20251216)
    first = _counts(lm, q, tol)
    mobility, rank, seen = first["mobility"], first["rank"], 1
    for _ in range(samples):
        c = _counts(lm, q, tol)
        tangent = _null(c["K"], tol, c["sigma_top"])
        if tangent.shape[1] == 0:
            break
        step = tangent @ rng.normal(size=tangent.shape[1])
        step *= 0.2 / float(np.max(np.abs(step / c["norms"])))
        v = np.zeros(lm.model.nv)
        v[c["cols"]] = step / c["norms"]
        try:
            near = mount(lm, np.asarray(pin.integrate(lm.model, q, v), dtype=float)).q
        except MountingError:  # a sample that does not close is skipped
            continue
        counts = _counts(lm, near, tol)
        mobility = min(mobility, counts["mobility"])
        rank = max(rank, counts["rank"])
        seen += 1
    return GenericRanks(mobility, rank, seen)


def _by_name(lm: LoopModel, cols: list[int], vector: FloatArray) -> dict[str, float]:
    """A velocity vector (over ``cols``) by joint name, unit norm, small entries dropped."""
    norm = float(np.linalg.norm(vector))
    if norm == 0:
        return {}
    vector = vector / norm
    if vector[int(np.argmax(np.abs(vector)))] < 0:
        vector = -vector
    out = {}
    for name in lm.joints:
        idx = [cols.index(k) for k in lm.dofs([name])]
        value = vector[idx]
        if float(np.max(np.abs(value))) > 1e-6:
            out[name] = float(value[0]) if value.size == 1 else float(np.linalg.norm(value))
    return out


def loop_verdict(
    lm: LoopModel,
    q: FloatArray,
    generic: GenericRanks,
    *,
    tol: float = DEFAULT_LOOP_TOL,
) -> LoopVerdict:
    """ZFB's velocity-equation verdict at the closed configuration ``q`` (module
    docstring), against the generic ranks ``generic`` (:func:`generic_ranks`)."""
    c = _counts(lm, q, tol)
    M, act, cols = c["motions"], c["act"], c["cols"]
    n_act = len(act)
    m, r = c["mobility"], c["rank"]
    locked_generic = generic.mobility - generic.actuated_rank
    # Input measure: the actuated projection's r_g-th singular value (M orthonormal).
    A = M[act] if n_act else np.zeros((0, M.shape[1]))
    s_a = np.linalg.svd(A, compute_uv=False) if A.size else np.zeros(0)
    k = generic.actuated_rank
    sigma_input = float(s_a[k - 1]) if 0 < k <= s_a.size else (1.0 if k == 0 else 0.0)
    # Parallel measure: K_p (column-normalised) on the complement of the idle motions;
    # the singular value after the generic locked motions (ZFB's "K_p rank" condition).
    passive = [i for i in range(len(cols)) if i not in set(act)]
    K_p = c["K"][:, passive]
    idle_p = c["idle"][passive]
    if idle_p.shape[1]:
        u, s, _ = np.linalg.svd(idle_p, full_matrices=True)
        rank_idle = int(np.sum(s > 1e-9))
        Q = u[:, rank_idle:]
    else:
        Q = np.eye(len(passive))
    s_p = np.linalg.svd(K_p @ Q, compute_uv=False) if Q.size else np.zeros(0)
    count = Q.shape[1] - locked_generic
    sigma_parallel = float(s_p[count - 1] / c["sigma_top"]) if 0 < count <= s_p.size else 1.0
    parallel = (m - r) > locked_generic
    input_ = r < generic.actuated_rank
    uncontrolled: dict[str, float] = {}
    blocked: dict[str, float] = {}
    if parallel:
        # A motion of null(K) with the actuators still: the last right singular vector
        # of the actuated projection within the non-idle motions.
        _, _, vt = np.linalg.svd(A if n_act else np.zeros((1, M.shape[1])))
        motion = M @ vt[-1]
        uncontrolled = _by_name(lm, cols, motion / c["norms"])
    if input_:
        u, _, _ = np.linalg.svd(A)
        combo = np.zeros(len(cols))
        combo[act] = u[:, -1]
        blocked = _by_name(lm, cols, combo)
    kind = (
        "parallel+input"
        if parallel and input_
        else "parallel"
        if parallel
        else "input"
        if input_
        else "none"
    )
    actuation = (
        "full"
        if generic.mobility == n_act == generic.actuated_rank
        else "under"
        if generic.mobility > n_act
        else "over"
    )
    idle = c["idle"]
    motions = [_by_name(lm, cols, idle[:, j] / c["norms"]) for j in range(idle.shape[1])]
    return LoopVerdict(
        kind=kind,
        actuation=actuation,
        mobility=m,
        generic=generic,
        actuated_rank=r,
        idle=idle.shape[1],
        idle_motions=motions,
        actuators=lm.actuated,
        sigma_parallel=sigma_parallel,
        sigma_input=sigma_input,
        tolerance=tol,
        uncontrolled=uncontrolled,
        blocked=blocked,
    )
