"""The closure-Jacobian verdict of a closed-loop mechanism (no platform needed).

Zlatanov, Fenton and Benhabib (ZFB), "A unifying framework for classification and
interpretation of mechanism singularities", ASME J. Mech. Des. 117(4), 1995, classify
a configuration by the velocity equation ``K q̇ = 0`` split into actuated and passive
coordinates, ``K = [K_a  K_p]`` (:meth:`gcasing.model.loops.LoopModel.jacobian`), and the
output velocity. Here the output is the loops' cut frames (where the branches of the
tree meet; for the 5-bar the end point), as no platform is named:

- *idle* motions are null-space motions that move no body, or only spin a cluster of
  bodies held by two joints about a line through them (see :func:`idle_basis`); they
  exist everywhere (a revolute joint written on both sides of a ``6d`` cut, a rod's
  spin, a universal joint's cross between a ball and a revolute through its centre)
  and are never a singularity;
- *mobility* ``m = dim null(K) − idle``; ``r`` the rank of the actuated coordinates
  over ``null(K)`` (how many actuators can be moved independently);
- *parallel* (actuation-loss, ZFB's redundant passive motion) singularity: with
  ``q̇_a = 0`` a non-idle motion remains beyond the mechanism's generic one:
  ``m − r > m_g − r_g``. By rank–nullity ``m − r`` is also the deficiency of the
  actuators' independence, so "the actuators can no longer be moved independently"
  (``r < r_g``, with ``m ≥ m_g``) is a case of it: the verdict reports the blocked
  actuator combination with it;
- *serial* (input-type, ZFB's redundant input) singularity: a non-idle motion of
  ``null(K)`` keeps every cut frame still (a branch moves with its ends held), beyond
  the generic number (Gosselin and Angeles's type I for the 5-bar: a leg stretched
  or folded).

``m_g``, ``r_g`` and the generic serial count are read at closed configurations near the
first one analysed (:func:`generic_ranks`); ``m_g ≠ n_a`` is reported as under- or
over-actuation, not as a singularity.

The closure Jacobian in the verdict's coordinates (column-normalised, the actuators'
rows, the bodies' and cut frames' twists) is :mod:`gcasing.verdict.loop_jacobian`'s; the
walk of a check or scan (mounting, continuation) :mod:`gcasing.verdict.loopsession`'s;
its documents and rows :mod:`gcasing.io.loop_report`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import LoopModel
from gcasing.model.mounting import MountingError, mount
from gcasing.model.precision import (
    ClosureTolerance,
)
from gcasing.verdict.loop_jacobian import (
    DEFAULT_LOOP_TOL,
    _actuator_split,
    _bodies,
    _body_rows,
    _cut_rows,
    _null,
    _scaled,
    _short,
)

__all__ = [
    "GenericRanks",
    "LoopVerdict",
    "generic_ranks",
    "idle_basis",
    "loop_verdict",
]


@dataclass(frozen=True)
class GenericRanks:
    """Generic mobility ``mobility`` and actuated rank ``actuated_rank`` (and at how
    many nearby closed configurations they were read)."""

    mobility: int
    actuated_rank: int
    serial: int
    samples: int


@dataclass(frozen=True)
class LoopVerdict:
    """The closure-Jacobian verdict of one closed configuration.

    ``kind`` is ``"none"``, ``"parallel"``, ``"serial"`` or ``"parallel+serial"``;
    ``actuation`` is ``"full"``, ``"under"`` or ``"over"`` (generic mobility against the
    number of actuators). ``uncontrolled`` (at a parallel singularity) is the passive
    joint motion left with the actuators locked, ``blocked`` (when the actuators are not
    independent) the actuator rate combination no motion of the mechanism produces,
    ``held`` (at a serial singularity) the joint motion that keeps every cut frame still,
    each of unit norm by joint name (``name[i]`` for the i-th velocity coordinate of a
    joint of several, as :meth:`~gcasing.model.loops.LoopModel.velocity` reads them).
    ``sigma_parallel`` and ``sigma_serial`` are the relative singular values that vanish
    at each kind (``measure`` the smaller).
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
    sigma_serial: float
    tolerance: float
    uncontrolled: dict[str, float] = field(default_factory=dict)
    blocked: dict[str, float] = field(default_factory=dict)
    held: dict[str, float] = field(default_factory=dict)

    @property
    def measure(self) -> float:
        return min(self.sigma_parallel, self.sigma_serial)

    @property
    def singular(self) -> bool:
        return self.kind != "none"


_MAX_CLUSTER = 3  # bodies of a spinning cluster (a rod split in two halves and its pin)
_PITCH_TOL = 1e-6  # |ω·v| / |ω|² over the length scale: a pure rotation


def _clusters(lm: LoopModel, bodies: list[int]) -> list[tuple[tuple[int, ...], list[str]]]:
    """Every connected set of at most :data:`_MAX_CLUSTER` bodies that is held by two
    joints or more, with the joints that can move when only it moves (those of the
    chains that hold it and of the chains that hang from it). The graph: a node per
    body and one for the ground (the root and everything rigid with it); an edge per
    joint (a tree joint, with the virtual links and held joints of its chain, between
    the bodies it joins) and per loop (between the bodies carrying its two frames)."""
    m = lm.model
    counted = set(bodies)

    def owner(jid: int) -> int:
        while jid != 0 and jid not in counted:
            jid = int(m.parents[jid])
        return jid

    edges: list[tuple[int, int]] = [(owner(int(m.parents[b])), b) for b in bodies]
    for loop in lm.loops:
        a = owner(int(m.frames[lm.frame_ids[loop.frame_a]].parentJoint))
        b = owner(int(m.frames[lm.frame_ids[loop.frame_b]].parentJoint))
        if a != b:
            edges.append((a, b))
    neighbours: dict[int, set[int]] = {b: set() for b in [0, *bodies]}
    for a, b in edges:
        neighbours[a].add(b)
        neighbours[b].add(a)
    hanging: dict[int, list[int]] = {}  # body -> the joints whose parent it owns
    for j in range(1, m.njoints):
        hanging.setdefault(owner(int(m.parents[j])), []).append(j)
    found: set[frozenset[int]] = set()
    frontier = [frozenset([b]) for b in bodies]
    while frontier:
        found.update(frontier)
        grown = {
            c | {n}
            for c in frontier
            if len(c) < _MAX_CLUSTER
            for b in c
            for n in neighbours[b]
            if n != 0 and n not in c
        }
        frontier = [c for c in grown if c not in found]
    out = []
    for cluster in sorted(found, key=lambda c: (len(c), sorted(c))):
        if sum((a in cluster) != (b in cluster) for a, b in edges) < 2:
            continue
        joints: set[int] = set()
        for b in cluster:
            joints.update(hanging.get(b, []))
            j = b  # the chain that holds it, up to the body above
            while j != 0:
                joints.add(j)
                j = int(m.parents[j])
                if j in counted:
                    break
        names = [str(m.names[j]) for j in sorted(joints) if str(m.names[j]) in lm.columns]
        out.append((tuple(sorted(cluster)), names))
    return out


def _spins(
    lm: LoopModel, K: FloatArray, B: FloatArray, bodies: list[int], cols: list[int], tol: float
) -> list[FloatArray]:
    """The spins among the motions of ``K`` (column-normalised, over ``cols``): for each
    cluster of bodies held by two joints or more (:func:`_clusters`), the motion in
    which it turns as one rigid body about a line, every other body still, when there
    is exactly one such motion and its twist is a pure rotation. Its line then passes
    through every point where the cluster is held (a ball's centre lies on it, a
    revolute's axis is it, since every neighbour is still): the spin of a rod between
    two balls, or of a universal joint's cross between a ball and a revolute through
    its centre. A body held by one joint (a pendulum, a crank) is no spin: its motion
    is a degree of freedom of the mechanism; nor is a motion that moves an actuated
    joint (a wheel its motor turns) or changes an actuator's rate (``K`` holds the
    actuators' rows too: :func:`_idle`). Only the joints of the cluster's chains can move
    in it (a joint between two still bodies moves no body), so each cluster's motions
    are solved over those columns alone. ``K``'s rows are scaled to its largest
    singular value ``tol`` is relative to (``B`` likewise)."""
    motors = set(lm.actuated)
    position = {b: k for k, b in enumerate(bodies)}
    out = []
    for cluster, names in _clusters(lm, bodies):
        free = [j for j in names if j not in motors]
        if not free:
            continue
        idx = [cols.index(k) for k in lm.dofs(free)]
        blocks = B[:, idx].reshape(len(bodies), 6, len(idx))  # each body's twist rows
        inside = [position[b] for b in cluster]
        first = blocks[inside[0]]
        others = np.delete(blocks, inside, axis=0).reshape(-1, len(idx))
        same = [blocks[k] - first for k in inside[1:]]
        S = _null(np.vstack([K[:, idx], others, *same]), tol, 1.0)
        if S.shape[1] == 0:
            continue
        W = first @ S  # the cluster's twists over those motions
        u, sigma, vt = np.linalg.svd(W)
        if int(np.sum(sigma > tol)) != 1:
            continue
        v, omega = u[:3, 0], u[3:, 0]
        w2 = float(omega @ omega)
        if w2 <= tol or abs(float(omega @ v)) > _PITCH_TOL * w2:
            continue
        motion = np.zeros(len(cols))
        motion[idx] = S @ vt[0]
        out.append(motion / np.linalg.norm(motion))
    return out


def _top(K: FloatArray) -> float:
    """The largest singular value of the column-normalised ``K``: the scale of its rank
    tolerance; 1 (a unit column's) when ``K`` has no rows (a mechanism whose only
    coupling is by tendon actuators has no closure row) or is zero (every loop
    redundant: a point held on its link's axis). A zero scale would make every motion
    null, a motor's turn of a massive link an "idle" one."""
    top = float(np.linalg.svd(K, compute_uv=False)[0]) if K.shape[0] else 0.0
    return top if top > 0 else 1.0


def idle_basis(lm: LoopModel, q: FloatArray, tol: float = DEFAULT_LOOP_TOL) -> FloatArray:
    """An orthonormal basis of the idle motions at ``q`` (in column-normalised
    coordinates over :meth:`LoopModel.dofs`): the motions of ``K q̇ = 0`` in which
    every body (:func:`_bodies`) keeps a zero twist (only massless links move: the
    revolute joint written on both sides of a ``6d`` cut), and the spins
    (:func:`_spins`: a cluster of bodies held by two joints or more turning about a
    line, all else still)."""
    K, norms, cols = _scaled(lm, q, tol)
    rows = _actuator_split(lm, q, cols, norms)[0]
    return _idle(lm, q, K, norms, cols, _top(K), tol, rows)


def _idle(
    lm: LoopModel,
    q: FloatArray,
    K: FloatArray,
    norms: FloatArray,
    cols: list[int],
    top: float,
    tol: float,
    rows: FloatArray,
) -> FloatArray:
    """:func:`idle_basis` from the column-normalised closure Jacobian at ``q``
    (:func:`_scaled`), its scale (:func:`_top`) and the actuators' unit rows in the
    same coordinates (:func:`_actuator_split`)."""
    B = _body_rows(lm, q, norms, cols)
    # An idle motion changes no actuator's rate either (a tendon that crosses a
    # massless link's joint, or a muscle attached off a spinning rod's axis, drives
    # that motion): the actuators' rows join the conditions, scaled as K's.
    R = rows * top
    still = _null(np.vstack([K, B, R]), tol, top)
    spins = _spins(lm, np.vstack([K, R]) / top, B, _bodies(lm), cols, tol)
    if not spins:
        return still
    u, sigma, _ = np.linalg.svd(np.column_stack([still, *spins]), full_matrices=False)
    return np.asarray(u[:, : int(np.sum(sigma > 1e-6 * sigma[0]))], dtype=float)


def _singular_values(matrix: FloatArray) -> FloatArray:
    """All ``matrix.shape[1]`` singular values, descending (zeros for missing rows)."""
    s = np.linalg.svd(matrix, compute_uv=False)
    return np.concatenate([s, np.zeros(matrix.shape[1] - s.size)])


def _counts(lm: LoopModel, q: FloatArray, tol: float) -> dict[str, Any]:
    K, norms, cols = _scaled(lm, q, tol)
    top = _top(K)
    C = _cut_rows(lm, q, norms, cols)
    N = _null(K, tol, top)
    rows, passive, act = _actuator_split(lm, q, cols, norms)
    idle = _idle(lm, q, K, norms, cols, top, tol, rows)
    # The non-idle part of null(K): null(K) ∩ idle^⊥ (idle ⊂ null(K)).
    if idle.shape[1]:
        P = N - idle @ (idle.T @ N)
        u, s, _ = np.linalg.svd(P, full_matrices=False)
        M = u[:, : int(np.sum(s > 0.5))]
    else:
        M = N
    A = rows @ M
    s_a = np.linalg.svd(A, compute_uv=False) if A.size else np.zeros(0)
    # Motions holding every cut frame still: null([K; C]), less the idle ones among them.
    H = np.vstack([K, C])
    s_h = _singular_values(H)
    # The idle motions that hold every cut frame still: idle ∩ null(C) (idle ⊂ null(K)).
    s_ci = _singular_values(C @ idle) if idle.shape[1] and C.size else np.zeros(0)
    idle_held = idle.shape[1] - int(np.sum(s_ci > tol))
    return {
        "K": K,
        "H": H,
        "s_h": s_h,
        "idle_held": idle_held,
        # Without a loop there is no cut frame to hold still: no serial singularity.
        "serial": int(np.sum(s_h <= tol * top)) - idle_held if lm.loops else 0,
        "norms": norms,
        "cols": cols,
        "idle": idle,
        "motions": M,
        "act": act,
        "actuator_rows": rows,
        "passive": passive,
        "A": A,
        "s_a": s_a,
        "mobility": M.shape[1],
        "rank": int(np.sum(s_a > tol)),  # M orthonormal: σ ≤ 1
        "top": top,
    }


def generic_ranks(
    lm: LoopModel,
    q: FloatArray,
    tol: float = DEFAULT_LOOP_TOL,
    *,
    samples: int = 3,
    closure: ClosureTolerance | None = None,
) -> GenericRanks:
    """Generic mobility, actuated rank and serial count: the smallest mobility and
    serial count and the largest actuated rank at ``q`` and at ``samples`` closed
    configurations a random step (0.2 rad along the closure's tangent space, seeded)
    away, each closed again with :func:`mount` to ``closure`` (at a singular
    configuration mobility and the serial count rise, the rank falls)."""
    import pinocchio as pin

    rng = np.random.default_rng(20251216)
    c = _counts(lm, q, tol)
    mobility, rank, serial, seen = c["mobility"], c["rank"], c["serial"], 1
    tangent = _null(c["K"], tol, c["top"])
    for _ in range(samples if tangent.shape[1] else 0):
        step = tangent @ rng.normal(size=tangent.shape[1])
        step = step / c["norms"]
        v = np.zeros(lm.model.nv)
        v[c["cols"]] = 0.2 * step / float(np.max(np.abs(step)))
        try:
            near = mount(
                lm,
                np.asarray(pin.integrate(lm.model, q, v), dtype=float),
                nearest=False,
                closure=closure,
            ).q
        except MountingError:  # a sample that does not close is skipped
            continue
        counts = _counts(lm, near, tol)
        mobility = min(mobility, counts["mobility"])
        rank = max(rank, counts["rank"])
        serial = min(serial, counts["serial"])
        seen += 1
    return GenericRanks(mobility, rank, serial, seen)


def _signed_unit(vector: FloatArray) -> FloatArray | None:
    """``vector`` of unit norm with its largest entry positive (None for zero)."""
    norm = float(np.linalg.norm(vector))
    if norm == 0:
        return None
    vector = vector / norm
    return -vector if vector[int(np.argmax(np.abs(vector)))] < 0 else vector


def _by_name(lm: LoopModel, cols: list[int], vector: FloatArray) -> dict[str, float]:
    """A velocity vector (over ``cols``) by joint name, unit norm, small entries dropped."""
    unit = _signed_unit(vector)
    if unit is None:
        return {}
    vector = unit
    out = {}
    for name in lm.joints:
        idx = [cols.index(k) for k in lm.dofs([name])]
        value = vector[idx]
        if float(np.max(np.abs(value))) > 1e-6:
            if value.size == 1:
                out[name] = float(value[0])
            else:  # a spherical joint: its velocity coordinates name[0], name[1], ...
                out.update({f"{name}[{i}]": float(x) for i, x in enumerate(value)})
    return out


def _by_actuator(names: tuple[str, ...], vector: FloatArray) -> dict[str, float]:
    """An actuator-rate vector by actuator name, as :func:`_by_name` writes joint rates
    (unit norm, its largest entry positive, entries below 1e-6 dropped)."""
    unit = _signed_unit(vector)
    if unit is None:
        return {}
    return {n: float(x) for n, x in zip(names, unit, strict=True) if abs(x) > 1e-6}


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
    M, act, cols, A = c["motions"], c["act"], c["cols"], c["A"]
    m, r = c["mobility"], c["rank"]
    locked_generic = generic.mobility - generic.actuated_rank
    # Parallel measure: K_p (column-normalised) on the complement of the idle motions;
    # its singular value after the generic locked motions (ZFB: rank of K_p). K_p is K
    # on the passive motions (the actuators' rates zero: :func:`_actuator_split`).
    # (For joint actuators P is columns of the identity: these are K's passive columns.)
    passive = c["passive"]
    K_p = c["K"] @ passive
    idle_p = passive.T @ c["idle"]
    if idle_p.shape[1]:
        u, s, _ = np.linalg.svd(idle_p, full_matrices=True)
        Q = u[:, int(np.sum(s > 1e-9)) :]
    else:
        Q = np.eye(passive.shape[1])
    s_p = _singular_values(K_p @ Q) if Q.size else np.zeros(0)
    count = Q.shape[1] - locked_generic
    sigma_parallel = float(s_p[count - 1] / c["top"]) if 0 < count <= s_p.size else 1.0
    # Serial measure: [K; C]'s singular value after its generic null space.
    s_h = c["s_h"]
    count = s_h.size - c["idle_held"] - generic.serial
    sigma_serial = float(s_h[count - 1] / c["top"]) if 0 < count <= s_h.size and lm.loops else 1.0
    parallel = (m - r) > locked_generic
    serial = c["serial"] > generic.serial
    uncontrolled: dict[str, float] = {}
    blocked: dict[str, float] = {}
    held: dict[str, float] = {}
    if parallel:
        # A motion of null(K) with the actuators still: the last right singular vector
        # of the actuated projection within the non-idle motions.
        _, _, vt = np.linalg.svd(A if A.shape[0] else np.zeros((1, M.shape[1])))
        uncontrolled = _by_name(lm, cols, (M @ vt[-1]) / c["norms"])
        if r < generic.actuated_rank:
            u, _, _ = np.linalg.svd(A)
            if act is not None:
                combo = np.zeros(len(cols))
                combo[act] = u[:, -1]
                blocked = _by_name(lm, cols, combo)
            else:
                blocked = _by_actuator(lm.actuator_names, u[:, -1])
    if serial:
        _, _, vt = np.linalg.svd(_short(c["H"]))
        held = _by_name(lm, cols, vt[-1 - c["idle_held"] - generic.serial] / c["norms"])
    kind = "+".join(k for k, on in (("parallel", parallel), ("serial", serial)) if on) or "none"
    n_act = A.shape[0]
    if generic.mobility == n_act == generic.actuated_rank:
        actuation = "full"
    elif generic.mobility > n_act:
        actuation = "under"
    else:
        actuation = "over"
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
        actuators=lm.actuator_names,
        sigma_parallel=sigma_parallel,
        sigma_serial=sigma_serial,
        tolerance=tol,
        uncontrolled=uncontrolled,
        blocked=blocked,
        held=held,
    )
