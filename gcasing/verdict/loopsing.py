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

(Over 600 lines: the closure verdict (ZFB counts, idle motions and spins), the walk of a
check or scan and its rows and documents; the rows and documents go to the io layer in
issue #25's restructuring.)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import CLOSURE_TOL, LoopModel
from gcasing.model.mounting import MountingError, mount
from gcasing.model.precision import (
    RANK_FACTOR,
    ClosureTolerance,
    closure_tolerance,
    rank_tolerance,
)
from gcasing.text import shown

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


def _short(matrix: FloatArray) -> FloatArray:
    """``matrix`` with no more rows than columns and the same singular values and right
    singular vectors (the ``R`` of its QR factorisation when it is taller), so that a
    full SVD of it needs ``n × n`` memory, not ``rows × rows``."""
    if matrix.shape[0] <= matrix.shape[1]:
        return matrix
    return np.asarray(np.linalg.qr(matrix, mode="r"), dtype=float)


def _null(matrix: FloatArray, tol: float, scale: float | None = None) -> FloatArray:
    """An orthonormal basis (columns) of the null space: singular values at most
    ``tol`` times ``scale`` (default the largest) count as zero."""
    n = matrix.shape[1]
    if matrix.shape[0] == 0:
        return np.eye(n)
    _, sigma, vt = np.linalg.svd(_short(matrix))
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
    """Joints whose child link exists only to carry a loop frame (a *cut body*, which
    :mod:`gcasing.model.topology` sees through to the body it hangs on): a leaf of the tree
    (no child joint) holding a frame of one loop and hanging idly from its parent body,
    by a ball (revolutes through one point: the virtual links (:func:`_virtual`) above
    it; a rod split in two halves at the cut) or by one revolute whose axis passes
    through its loop frame's origin (a cut pin written on both sides of a ``6d``
    cut); no joint of it actuated. A leaf held otherwise is a body of the mechanism
    (the coupler of a four-bar on its pin, a 5-bar's distal link as PlaCo exports it),
    as is a leaf holding frames of two loops or more (the platform of PlaCo's
    Orbita)."""
    import pinocchio as pin

    m = lm.model
    frames: dict[int, list[int]] = {}
    for loop in lm.loops:
        for frame in (loop.frame_a, loop.frame_b):
            fid = lm.frame_ids[frame]
            frames.setdefault(int(m.frames[fid].parentJoint), []).append(fid)
    data = None
    out: set[str] = set()
    for jid, fids in frames.items():
        if len(fids) > 1 or any(m.parents[j] == jid for j in range(1, m.njoints)):
            continue
        chain = [jid]
        while chain[-1] > 0 and _virtual(lm, int(m.parents[chain[-1]])):
            chain.append(int(m.parents[chain[-1]]))
        names = {str(m.names[j]) for j in chain if j > 0}
        if names & set(lm.actuated_joints()):
            continue
        if len(chain) == 1 and m.joints[jid].shortname() != "JointModelSpherical":
            if data is None:
                data = lm.data  # one Data per model (loops.py); filled here at neutral
                pin.computeJointJacobians(m, data, lm.neutral())
                pin.updateFramePlacements(m, data)
            joint = m.joints[jid]
            screws = np.reshape(data.J, (6, -1))  # a vector when nv = 1
            omega = screws[3:, joint.idx_v] if joint.nv == 1 else np.zeros(3)
            norm = float(np.linalg.norm(omega))
            gap = data.oMf[fids[0]].translation - data.oMi[jid].translation
            off = gap - (gap @ omega) * omega / norm**2 if norm > 0.5 else gap
            if float(np.linalg.norm(off)) > 1e-6 * lm.length_scale:
                continue  # a revolute that does not turn about the loop's point
        out |= names
    return out


def _actuator_split(
    lm: LoopModel, q: FloatArray, cols: list[int], norms: FloatArray
) -> tuple[FloatArray, FloatArray, list[int] | None]:
    """The actuators in the column-normalised coordinates of :func:`_scaled`: their
    rows ``R`` (one per actuator, :meth:`LoopModel.actuator_rows`, each of unit norm; a
    joint actuator is a unit coordinate row), an orthonormal basis ``P`` (columns) of
    the passive motions ``R y = 0``, and, when every actuator is a joint of its own,
    their column indices (``P`` is then exactly the other columns of the identity, as
    ZFB split ``K = [K_a K_p]``)."""
    rows = lm.actuator_rows(q)[:, cols] / norms
    n = len(cols)
    if rows.shape[0] == 0:
        return np.zeros((0, n)), np.eye(n), []
    # A row that is zero at q (a muscle whose path crosses no free joint there) stays
    # zero: normalised, its roundoff would become a unit direction it does not drive.
    scale = np.linalg.norm(rows, axis=1, keepdims=True)
    scale[scale <= 1e-12 * max(float(scale.max()), 1.0)] = 1.0
    rows = rows / scale
    nonzero = [np.flatnonzero(r) for r in rows]
    if all(len(z) == 1 for z in nonzero) and len({int(z[0]) for z in nonzero}) == len(nonzero):
        act = [int(z[0]) for z in nonzero]
        rows = np.eye(n)[act]
        passive = [i for i in range(n) if i not in set(act)]
        return rows, np.eye(n)[:, passive], act
    return rows, _null(rows, 1e-12), None


def _scaled(
    lm: LoopModel, q: FloatArray, tol: float = DEFAULT_LOOP_TOL
) -> tuple[FloatArray, FloatArray, list[int]]:
    """The column-normalised closure Jacobian over the free joints' velocities, the
    column norms, and those velocity indices."""

    cols = lm.dofs()
    K = lm.scaled(lm.jacobian(q))[:, cols]
    norms = np.linalg.norm(K, axis=0)
    # A joint that moves both ends of every loop alike (a serial joint above the loops)
    # has a zero column: it is not normalised (its roundoff would become O(1)); nor is
    # a column within the rank tolerance ``tol`` of zero (in a file closed to its printed
    # precision, such a joint moves the two ends apart by the residual's order only).
    top = float(np.max(norms)) if norms.size else 0.0
    norms[norms <= max(tol, 1e-9) * top] = 1.0
    return K / norms, norms, cols


def _bodies(lm: LoopModel) -> list[int]:
    """The links that count as bodies (joint ids): every link of a moving joint
    (:attr:`LoopModel.columns`) with mass, or massless but neither a virtual link
    (:func:`_virtual`) nor a leaf (a massless leaf carries a loop frame and nothing
    else: part of the joint at the cut)."""
    m = lm.model
    out = []
    for jid in range(1, m.njoints):
        if str(m.names[jid]) not in lm.columns or _virtual(lm, jid):
            continue
        leaf = not any(m.parents[j] == jid for j in range(1, m.njoints))
        if m.inertias[jid].mass > _VIRTUAL_MASS or not leaf:
            out.append(jid)
    return out


def _body_rows(lm: LoopModel, q: FloatArray, norms: FloatArray, cols: list[int]) -> FloatArray:
    """The world twists (from the supporting joint screws, ``data.J``) of every body
    (:func:`_bodies`), stacked (6 rows each, in :func:`_bodies`' order), in the scaled
    coordinates."""
    m = lm.model
    twists = lm.body_twists(q)
    rows = [np.zeros((0, len(cols)))]
    for jid in _bodies(lm):
        T = twists[str(m.names[jid])][:, cols] / norms
        T[:3] /= lm.length_scale
        rows.append(T)
    return np.vstack(rows)


def _cut_rows(lm: LoopModel, q: FloatArray, norms: FloatArray, cols: list[int]) -> FloatArray:
    """The twist of each loop's first cut frame (LOCAL_WORLD_ALIGNED frame Jacobian),
    the rows the loop transmits (:meth:`LoopModel.transmitted`; a ``3d`` loop: its
    origin's velocity), stacked, in the scaled coordinates (the closure makes the
    second frame's the same)."""
    import pinocchio as pin

    lm.residual(q)  # updates the Jacobians and frame placements at q
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = [np.zeros((0, len(cols)))]  # a mechanism of couplings alone has no cut frame
    for loop in lm.loops:
        J = pin.getFrameJacobian(lm.model, lm.data, lm.frame_ids[loop.frame_a], world)
        J = np.reshape(J, (6, -1))  # a vector when nv = 1
        J = J[:, cols] / norms
        J[:3] /= lm.length_scale
        rows.append(lm.transmitted(loop, J))
    return np.vstack(rows)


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


# --- poses: actuator values, continuation ------------------------------------------------

GCA_NOTE = (
    "closure-Jacobian verdict only: the Grassmann-Cayley classes need a platform and its "
    "legs (found when every loop closes onto one body, or named with --base and --platform)"
)


@dataclass(frozen=True)
class LoopPose:
    """One analysed configuration: the actuator values asked (empty: the mounted
    configuration), ``status`` ``"closed"``, ``"unreachable"`` (no closure found) or
    ``"invalid"`` (a malformed row of a pose file; then ``message`` says why), the
    mounting, the verdict and the actuator values at ``q``."""

    request: dict[str, float]
    status: str
    mounting: Any = None
    verdict: LoopVerdict | None = None
    actuators: dict[str, float] = field(default_factory=dict)
    message: str = ""
    out_of_range: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    def passes(self, margin: float = 0.0) -> bool:
        return (
            self.status == "closed"
            and self.verdict is not None
            and not self.verdict.singular
            and self.verdict.measure >= margin
        )


@dataclass(frozen=True)
class ActuatorSpace:
    """Actuated joints as the task coordinates of a scan grid
    (:func:`gcasing.io.poses.grid_from_ranges` reads ``name``, ``task``, ``home_task()``)."""

    name: str
    task: list[str]
    home: dict[str, float]
    units: dict[str, str] = field(default_factory=dict)  # ``rad`` or ``m`` by actuator

    def home_task(self) -> dict[str, float]:
        return dict(self.home)


_HALVINGS = 4  # levels of halfway actuator values tried before a pose is unreachable
MAX_ACTUATOR_STEP = 0.1
"""Continuation moves the actuators at most this far per closure (radians, or lengths
over the model's length scale), so that it follows one assembly mode."""


def _follow(
    lm: LoopModel,
    q0: FloatArray,
    values: dict[str, float],
    closure: ClosureTolerance | None = None,
) -> Any:
    """The closed configuration with ``values`` held, reached from ``q0`` along the
    straight line of actuator values in steps of at most :data:`MAX_ACTUATOR_STEP`,
    each mounted nearest the previous (:func:`_approach`); its ``distance`` is from
    ``q0`` (with ``values`` set)."""
    import dataclasses

    from gcasing.model.mounting import distance

    here = lm.joint_values(q0, list(values))
    scale = {k: 1.0 / lm.length_scale if lm.unit(k) == "m" else 1.0 for k in values}
    span = max((abs(v - here[k]) * scale[k] for k, v in values.items()), default=0.0)
    steps = max(1, math.ceil(span / MAX_ACTUATOR_STEP - 1e-12))
    q = q0
    mounting = None
    for i in range(1, steps + 1):
        t = i / steps
        target = (
            values if i == steps else {k: here[k] + t * (v - here[k]) for k, v in values.items()}
        )
        try:
            mounting = _approach(lm, q, target, _HALVINGS, closure)
        except MountingError as exc:
            asked = ", ".join(f"{k}={v:.6g}" for k, v in values.items())
            reached = lm.joint_values(q, list(values))
            last = ", ".join(f"{k}={v:.6g}" for k, v in reached.items())
            detail = str(exc).split(" held: ", 1)[-1]
            raise MountingError(
                f"{lm.path}: no closed configuration found with {asked} held (closed up "
                f"to {last}, then {detail})"
            ) from None
        q = mounting.q
    assert mounting is not None
    if steps == 1:
        return mounting
    joints = {k: v for k, v in values.items() if k not in lm.held_tendons()}
    return dataclasses.replace(mounting, distance=distance(lm, lm.configuration(joints, q0), q))


def _approach(
    lm: LoopModel,
    q0: FloatArray,
    values: dict[str, float],
    depth: int,
    closure: ClosureTolerance | None = None,
) -> Any:
    """:func:`mount` with ``values`` held, nearest ``q0``; when Gauss–Newton does not
    close from ``q0`` (a step too long near a singularity), the actuators are first
    moved halfway from their values at ``q0`` and the rest approached from there, at
    most ``depth`` levels deep (the error of the direct attempt is raised)."""
    try:
        return mount(lm, q0, values, closure=closure)
    except MountingError as exc:
        if depth == 0:
            raise
        direct = exc
    here = lm.joint_values(q0, list(values))
    middle = {k: (here[k] + v) / 2 for k, v in values.items()}
    try:
        halfway = _approach(lm, q0, middle, depth - 1, closure)
        return _approach(lm, halfway.q, values, depth - 1, closure)
    except MountingError:
        raise direct from None


@dataclass
class LoopSession:
    """A loop model mounted at its file's configuration, with its generic ranks: the
    start of every pose's continuation. ``closure`` is the closure tolerance every pose
    is mounted to; ``tol`` the verdict's relative rank tolerance, ``requested_tol`` (the
    ``--tolerance``) raised to the mounted residual's
    (:func:`gcasing.model.precision.rank_tolerance`)."""

    model: LoopModel
    start: Any  # Mounting at the file's configuration
    generic: GenericRanks
    tol: float
    origin: str = "the file's configuration"  # what ``start`` was mounted nearest
    closure: ClosureTolerance = field(default_factory=ClosureTolerance)
    requested_tol: float = DEFAULT_LOOP_TOL

    @classmethod
    def open(
        cls,
        lm: LoopModel,
        q0: FloatArray | None = None,
        *,
        tol: float = DEFAULT_LOOP_TOL,
        origin: str = "the file's configuration",
        closure: ClosureTolerance | None = None,
    ) -> LoopSession:
        """Mount ``lm`` nearest ``q0`` (default the file's configuration; ``origin`` says
        what ``q0`` is, e.g. ``keyframe 'home'``) to ``closure`` (default: the file's
        printed precision, :func:`gcasing.model.precision.closure_tolerance`); a failure is a
        :class:`~gcasing.model.mounting.MountingError` (bad input)."""
        closure = closure_tolerance(lm) if closure is None else closure
        start = mount(lm, lm.file_configuration() if q0 is None else q0, closure=closure)
        rank = rank_tolerance(tol, start.relative_residual)
        generic = generic_ranks(lm, start.q, rank, closure=closure)
        return cls(lm, start, generic, rank, origin, closure, tol)

    def at(self, values: dict[str, float], previous: FloatArray | None = None) -> LoopPose:
        """The configuration with the actuators at ``values``, mounted nearest
        ``previous`` (default the file's closed configuration); when it does not close
        from there, approached through the actuator values halfway (:func:`_approach`)."""
        lm = self.model
        q0 = self.start.q if previous is None else previous
        if values:
            try:
                mounting = _follow(lm, q0, values, self.closure)
            except MountingError as exc:
                return LoopPose(dict(values), "unreachable", message=str(exc))
        else:
            mounting = self.start
        return self.judged(values, mounting)

    def judged(self, request: dict[str, float], mounting: Any) -> LoopPose:
        """The closed pose of ``mounting`` (asked as ``request``) with this session's
        verdict (:func:`loop_verdict` against its generic ranks), its coordinates'
        values and the joints outside their ranges: :meth:`at`'s, and a loop group's at
        the whole file's configurations (:func:`gcasing.verdict.loopgroups.analyse_groups`)."""
        lm = self.model
        verdict = loop_verdict(lm, mounting.q, self.generic, tol=self.tol)
        return LoopPose(
            dict(request),
            "closed",
            mounting,
            verdict,
            lm.joint_values(mounting.q, lm.coordinates()),
            out_of_range=lm.out_of_range(mounting.q),
        )

    def actuator_space(self) -> ActuatorSpace:
        """The actuators as a scan's coordinates (their mounted values as home): the
        actuated joints and the fixed-tendon actuators (:meth:`LoopModel.coordinates`)."""
        lm = self.model
        names = lm.coordinates()
        return ActuatorSpace(
            lm.name,
            list(names),
            lm.joint_values(self.start.q, names),
            {name: lm.unit(name) for name in names},
        )

    def walk(self, requests: list[dict[str, float]]) -> list[LoopPose]:
        """Each request mounted nearest the previous closed configuration."""
        out: list[LoopPose] = []
        previous: FloatArray | None = None
        for values in requests:
            pose = self.at(values, previous)
            out.append(pose)
            if pose.status == "closed":
                previous = pose.mounting.q
        return out


def _round(value: float) -> float:
    return float(f"{value:.12g}")


def pose_row(pose: LoopPose) -> dict[str, Any]:
    """One pose as JSON data."""
    row: dict[str, Any] = {
        "actuators": {k: _round(v) for k, v in (pose.actuators or pose.request).items()},
        "status": pose.status,
    }
    if pose.status != "closed" or pose.verdict is None:
        row["message"] = pose.message
        return row
    v, m = pose.verdict, pose.mounting
    row.update(
        verdict="singular" if v.singular else "regular",
        kind=v.kind,
        actuation=v.actuation,
        mobility=v.mobility,
        actuated_rank=v.actuated_rank,
        idle=v.idle,
        idle_motions=v.idle_motions,
        sigma_parallel=v.sigma_parallel,
        sigma_serial=v.sigma_serial,
        measure=v.measure,
        uncontrolled=v.uncontrolled,
        blocked=v.blocked,
        held=v.held,
        residual={"position_m": m.residual[0], "rotation_rad": m.residual[1]},
        iterations=m.iterations,
        out_of_range={
            k: {"value": value, "range": [low, high]}
            for k, (value, low, high) in pose.out_of_range.items()
        },
    )
    return row


def session_document(session: LoopSession, poses: list[LoopPose]) -> dict[str, Any]:
    """The JSON document of a session's poses."""
    lm, start, g = session.model, session.start, session.generic
    return {
        "robot": lm.name,
        "file": lm.path,
        "source": lm.source,
        "sidecar": lm.sidecar,
        "loops": [
            {"name": loop.name, "type": loop.kind, "frames": [loop.frame_a, loop.frame_b]}
            for loop in lm.loops
        ],
        "actuated": list(lm.actuated),
        "actuators": [
            {"name": a.name, "joints": dict(a.joints), "transmission": a.transmission}
            for a in lm.actuator_forms
        ],
        "contact_actuators": list(lm.contact_actuators),
        "couplings": [
            {
                "name": c.name,
                "type": c.kind,
                "first": dict(c.first),
                "second": dict(c.second),
                "polycoef": list(c.polycoef),
            }
            for c in lm.couplings
        ],
        "file_notes": list(lm.notes),
        "warnings": list(lm.warnings),
        "tolerance": session.tol,
        "requested_tolerance": session.requested_tol,
        "mounting": {
            "initial_gap": {
                "position_m": start.initial_gap[0],
                "rotation_rad": start.initial_gap[1],
            },
            "residual": {"position_m": start.residual[0], "rotation_rad": start.residual[1]},
            "iterations": start.iterations,
            "distance": start.distance,
            "pull_back_steps": start.pulls,
            "stationarity": start.stationarity,
            "closure_tolerance": CLOSURE_TOL,
            "from": session.origin,
            "tolerance": {"position_m": start.tolerance[0], "rotation_rad": start.tolerance[1]},
            "tolerance_source": start.tolerance_source,
            "relative_residual": start.relative_residual,
            "length_scale_m": lm.length_scale,
        },
        "generic": {
            "mobility": g.mobility,
            "actuated_rank": g.actuated_rank,
            "samples": g.samples,
        },
        "note": GCA_NOTE,
        "poses": [pose_row(p) for p in poses],
    }


_ACTUATION = {"full": "fully actuated", "under": "under-actuated", "over": "over-actuated"}


def _motion(values: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:+.3g}" for k, v in values.items()) or "-"


def session_header(session: LoopSession) -> list[str]:
    """The first lines of a session's table: the file, its mounting, its generic ranks."""
    lm, start, g = session.model, session.start, session.generic
    return [
        f"{lm.name} ({lm.path}; {lm.source_label}): {len(lm.loops)} loops"
        + (
            f" ({', '.join(f'{x.kind} {x.frame_a}~{x.frame_b}' for x in lm.loops)})"
            if lm.loops
            else ""
        )
        + ", "
        + (
            f"{len(lm.couplings)} couplings ({', '.join(c.name for c in lm.couplings)}), "
            if lm.couplings
            else ""
        )
        + f"{len(lm.actuator_names)} actuators "
        f"({', '.join(lm.actuator_names) or 'none declared'})"
        + (
            f"; {len(lm.contact_actuators)} more act through contacts, on no joint, and are "
            f"not in the verdict ({', '.join(lm.contact_actuators)})"
            if lm.contact_actuators
            else ""
        ),
        f"mounted nearest {session.origin}: gap {start.initial_gap[0]:.3g} m, "
        f"{start.initial_gap[1]:.3g} rad -> residual {start.residual[0]:.2g} m, "
        f"{start.residual[1]:.2g} rad in {start.iterations} steps (tolerance "
        f"{session.closure.describe(start.tolerance)}); moved "
        f"{start.distance:.4g} (|q - q0| from it, rad and scaled lengths) in {start.pulls} "
        "pull-back steps",
        f"generic mobility {g.mobility}, actuated rank {g.actuated_rank}, serial {g.serial} "
        f"({g.samples} closed configurations); tolerance {session.tol:g}{_raised(session)}",
        *(f"file note: {note}" for note in lm.notes),
    ]


def _raised(session: LoopSession) -> str:
    """Why the rank tolerance is above ``--tolerance`` (empty when it is not)."""
    if session.tol <= session.requested_tol:
        return ""
    return (
        f" ({RANK_FACTOR:g} x the relative closure residual "
        f"{session.start.relative_residual:.2g}: singular values of that order are zero "
        "to the file's precision)"
    )


def pose_lines(pose: LoopPose, *, detailed: bool) -> list[str]:
    """One pose as text lines (``detailed``: its idle motions too)."""
    where = ", ".join(f"{k}={v:.6g}" for k, v in (pose.actuators or pose.request).items())
    if pose.status != "closed" or pose.verdict is None:
        return [f"[{where}] {pose.status}: {pose.message}"]
    v = pose.verdict
    verdict = "SINGULAR " + v.kind if v.singular else "regular"
    lines = [
        f"[{where}] {verdict}; {_ACTUATION[v.actuation]}, mobility {v.mobility}, "
        f"actuated rank {v.actuated_rank}, idle {v.idle}; sigma parallel "
        f"{v.sigma_parallel:.3g}, serial {v.sigma_serial:.3g}; residual "
        f"{pose.mounting.residual[0]:.2g} m"
    ]
    if v.uncontrolled:
        lines.append(f"  uncontrolled with the actuators locked: {_motion(v.uncontrolled)}")
    if v.blocked:
        lines.append(f"  actuator rates no motion produces: {_motion(v.blocked)}")
    if v.held:
        lines.append(f"  moves with every cut frame still: {_motion(v.held)}")
    if pose.out_of_range:
        outside = ", ".join(
            f"{k}={x:.6g} (range {lo:.6g}..{hi:.6g})"
            for k, (x, lo, hi) in pose.out_of_range.items()
        )
        lines.append(f"  outside the joint ranges: {outside}")
    if detailed:
        for k, motion in enumerate(v.idle_motions, start=1):
            lines.append(f"  idle motion {k} (not a singularity): {_motion(motion)}")
    return lines


def session_lines(session: LoopSession, poses: list[LoopPose], *, detailed: bool) -> list[str]:
    """A session as text lines (the table of ``check``; ``detailed``: idle motions too)."""
    lines = session_header(session)
    for pose in poses:
        lines.extend(pose_lines(pose, detailed=detailed))
    lines.append(f"note: {GCA_NOTE}")
    return lines


# --- scans: poses streamed in grid order, rows, tally -----------------------------------

LOOP_MEASURES = ("sigma_ratio",)
"""The margin measures of a closed-loop file: ``sigma_ratio`` is
:attr:`LoopVerdict.measure`, the smaller of the parallel and serial relative singular
values (the ``det`` and ``condition`` measures of robot files need the
Grassmann–Cayley class, which these files do not name)."""


class GridAnchors:
    """Where a walk of a grid in grid order (row-major) starts each pose: of the grid
    neighbours done before it that have a value of their own (a closed pose, not one
    that passed its start on) — the previous pose along the last axis and the pose one
    step back in the previous line (lines of at most ``MAX_LINE`` poses) — the better
    conditioned one (larger ``quality``: a pose near a parallel singularity, where the
    assembly modes meet, is a poor start); else, at the start of a line, the pose one
    step back along the axis that advanced. So after an unreachable stretch a pose
    starts beside a closed one, not from a pose across the grid (a 5-bar's map used to
    flip det's sign on whole columns that began in its unreachable corner). Memory is
    one value per axis and one line. The mounting of a scan (:func:`grid_poses`) and
    the orientation of its Grassmann-Cayley verdicts follow the same rule."""

    MAX_LINE = 4096

    def __init__(self, shape: tuple[int, ...]) -> None:
        self.shape = shape
        self._anchors: list[Any] = [None] * len(shape)
        self._previous: tuple[Any, float] | None = None  # (value, quality), own values only
        keep = len(shape) > 1 and shape[-1] <= self.MAX_LINE
        self._line: list[tuple[Any, float] | None] | None = [None] * shape[-1] if keep else None
        self._passed: Any = None  # the last value passed on

    def before(self, index: int) -> Any:
        """The value of the neighbour pose ``index`` starts from (None for the first)."""
        cell = np.unravel_index(index, self.shape)
        candidates = []
        if cell[-1] > 0 and self._previous is not None:
            candidates.append(self._previous)
        above = self._line[cell[-1]] if self._line is not None and cell[-2] > 0 else None
        if above is not None:
            candidates.append(above)
        if candidates:
            return max(candidates, key=lambda c: c[1])[0]
        if cell[-1] > 0:
            return self._passed
        stepped = [k for k in range(len(self.shape)) if cell[k] > 0]
        return self._anchors[stepped[-1]] if stepped else None

    def after(self, index: int, value: Any, own: bool = True, quality: float = 1.0) -> None:
        """Record the value pose ``index`` leaves for its neighbours: its own (a closed
        pose's, conditioned ``quality``), or with ``own`` false the start it passes on."""
        cell = np.unravel_index(index, self.shape)
        for k in range(len(self.shape)):
            if all(c == 0 for c in cell[k + 1 :]):
                self._anchors[k] = value
        mine = (value, quality) if own else None
        self._previous = mine
        self._passed = value
        if self._line is not None:
            self._line[cell[-1]] = mine


def grid_poses(session: LoopSession, grid: Any) -> Iterator[tuple[int, LoopPose]]:
    """Every pose of ``grid`` (a :class:`gcasing.io.poses.Grid` over the actuators), in grid
    order, each mounted nearest a grid neighbour solved before it
    (:class:`GridAnchors`; an unreachable pose passes its start on)."""
    anchors = GridAnchors(grid.shape)
    for index in range(grid.size):
        start = anchors.before(index)
        values = {k: float(c[0]) for k, c in grid.task_values(np.array([index])).items()}
        pose = session.at(values, start)
        closed = pose.status == "closed"
        quality = pose.verdict.sigma_parallel if closed and pose.verdict is not None else 0.0
        anchors.after(index, pose.mounting.q if closed else start, closed, quality)
        yield index, pose


def list_poses(
    session: LoopSession, requests: Iterable[dict[str, float] | Exception]
) -> Iterator[LoopPose]:
    """Each request mounted nearest the previous closed configuration (streamed); an
    exception in place of a request (a bad row of a pose file) is an invalid pose."""
    previous: FloatArray | None = None
    for values in requests:
        if isinstance(values, Exception):
            yield LoopPose({}, "invalid", message=str(values))
            continue
        pose = session.at(values, previous)
        if pose.status == "closed":
            previous = pose.mounting.q
        yield pose


CSV_COLUMNS = (
    "status",
    "kind",
    "actuation",
    "mobility",
    "actuated_rank",
    "idle",
    "sigma_parallel",
    "sigma_serial",
    "measure",
    "residual_m",
    "residual_rad",
    "distance",
    "uncontrolled",
    "blocked",
    "held",
    "message",
    "out_of_range",
)


def map_row(pose: LoopPose, gca: Any = None) -> Any:
    """One pose as a singularity map reads a row (:class:`gcasing.io.rows.ScanRow`, whose
    :meth:`~gcasing.io.rows.RowBlock.plot_data` makes the map's data): the closure
    verdict's kind and measure (``sigma_ratio``: :attr:`LoopVerdict.measure`), status
    ``assembled`` for a closed pose; with ``gca`` (the Grassmann-Cayley result of the
    derived robot at this pose, a :class:`gcasing.verdict.analysis.PoseResult`) its det, class
    and conditions, whose zero levels the map draws."""
    from gcasing.io.rows import ScanRow

    v = pose.verdict
    if pose.status != "closed" or v is None:
        return ScanRow(pose.actuators or pose.request, pose.status, pose.status, None, None, None)
    gca_ok = gca is not None and gca.status == "assembled"
    return ScanRow(
        pose.actuators,
        "assembled",
        v.kind,
        gca.klass if gca_ok else None,
        gca.det if gca_ok else None,
        v.measure,
        gca.conditions() if gca_ok else {},
    )


def csv_header(session: LoopSession) -> list[str]:
    """The CSV header of a session's rows: its actuators, then :data:`CSV_COLUMNS`."""
    return [*map(shown, session.model.coordinates()), *CSV_COLUMNS]


def _motion_field(values: dict[str, float]) -> str:
    return shown(" ".join(f"{k}:{v!r}" for k, v in values.items()))


def csv_fields(session: LoopSession, pose: LoopPose) -> list[str]:
    """One pose as CSV fields (numbers in full precision; motions ``name:rate ...``; text
    through :func:`gcasing.text.shown`, as every text output)."""
    where = pose.actuators or pose.request
    head = [repr(float(where[a])) if a in where else "" for a in session.model.coordinates()]
    v, m = pose.verdict, pose.mounting
    if pose.status != "closed" or v is None:
        return [*head, pose.status, pose.status, *[""] * 13, shown(pose.message), ""]
    return [
        *head,
        pose.status,
        v.kind,
        v.actuation,
        str(v.mobility),
        str(v.actuated_rank),
        str(v.idle),
        repr(v.sigma_parallel),
        repr(v.sigma_serial),
        repr(v.measure),
        repr(m.residual[0]),
        repr(m.residual[1]),
        repr(m.distance),
        _motion_field(v.uncontrolled),
        _motion_field(v.blocked),
        _motion_field(v.held),
        "",
        shown(" ".join(f"{k}:{x!r}" for k, (x, _, _) in pose.out_of_range.items())),
    ]


CSV_KINDS = {
    "status": "text",
    "kind": "text",
    "actuation": "text",
    "mobility": "int",
    "actuated_rank": "int",
    "idle": "int",
    "sigma_parallel": "float",
    "sigma_serial": "float",
    "measure": "float",
    "residual_m": "float",
    "residual_rad": "float",
    "distance": "float",
    "uncontrolled": "text",
    "blocked": "text",
    "held": "text",
    "message": "text",
    "out_of_range": "text",
}
"""The kind of each of :data:`CSV_COLUMNS` (:data:`gcasing.io.parquet.KINDS`); the
actuator columns are floats."""


def column_types(session: LoopSession) -> list[tuple[str, str]]:
    """The columns of :func:`csv_header`, each with its kind: the actuators ``float``,
    the others as :data:`CSV_KINDS` says (the schema of a scan's Parquet rows)."""
    width = len(session.model.coordinates())
    header = csv_header(session)
    return [(name, "float" if k < width else CSV_KINDS[name]) for k, name in enumerate(header)]


def typed_fields(session: LoopSession, pose: LoopPose) -> list[Any]:
    """:func:`csv_fields` parsed by :func:`column_types` (an empty field ``None``): the
    Parquet row of a pose is its CSV row, typed."""
    kinds = [kind for _, kind in column_types(session)]
    parse = {"float": float, "int": int, "text": str}
    return [
        None if text == "" else parse[kind](text)
        for text, kind in zip(csv_fields(session, pose), kinds, strict=True)
    ]


def document_head(session: LoopSession) -> dict[str, Any]:
    """The JSON document of a session without its poses (a scan streams them)."""
    head = session_document(session, [])
    head.pop("poses")
    return head


class LoopTally:
    """A scan's summary, kept pose by pose: counts by kind, failing poses (the first
    ``keep``), and the pose of smallest measure."""

    def __init__(self, margin: float, keep: int) -> None:
        self.margin = margin
        self.keep = keep
        self.poses = 0
        self.kinds: dict[str, int] = {}
        self.failing = 0
        self.failing_poses: list[LoopPose] = []
        self.worst: LoopPose | None = None

    def add(self, pose: LoopPose) -> bool:
        """Count ``pose``; True when it passes (closed, regular, measure ≥ margin)."""
        self.poses += 1
        v = pose.verdict
        key = v.kind if v is not None else pose.status
        self.kinds[key] = self.kinds.get(key, 0) + 1
        if v is not None and (self.worst is None or v.measure < self.worst_measure):
            self.worst = pose
        ok = pose.passes(self.margin)
        if not ok:
            self.failing += 1
            if len(self.failing_poses) < self.keep:
                self.failing_poses.append(pose)
        return ok

    @property
    def worst_measure(self) -> float:
        v = self.worst.verdict if self.worst is not None else None
        return v.measure if v is not None else math.nan

    def summary(self) -> dict[str, Any]:
        worst = self.worst
        return {
            "poses": self.poses,
            "kinds": dict(self.kinds),
            "singular": sum(
                n for k, n in self.kinds.items() if k not in ("none", "unreachable", "invalid")
            ),
            "unreachable": self.kinds.get("unreachable", 0),
            "invalid": self.kinds.get("invalid", 0),
            "failing": self.failing,
            "margin": self.margin,
            "measure": "sigma_ratio",
            "smallest_measure": None if worst is None else self.worst_measure,
            "smallest_at": None
            if worst is None
            else {k: _round(x) for k, x in worst.actuators.items()},
        }

    def line(self, name: str) -> str:
        """The summary in one line (the table of a scan)."""
        text = f"{name}: {self.poses} poses: " + ", ".join(
            f"{k} {n}" for k, n in self.kinds.items()
        )
        if self.worst is not None:
            where = ", ".join(f"{k}={v:.6g}" for k, v in self.worst.actuators.items())
            text += f"; smallest sigma {self.worst_measure:.3g} at {where}"
        return text + f"; failing {self.failing}"


def github_line(session: LoopSession, pose: LoopPose, margin: float, file: str) -> str:
    """A GitHub Actions ``::error`` command for a failing pose (the escapes of
    :func:`gcasing.io.report.github_lines`)."""
    from gcasing.io.report import _escape

    where = ", ".join(f"{k}={v:.6g}" for k, v in (pose.actuators or pose.request).items())
    v = pose.verdict
    if v is None:
        kind, why = pose.status, pose.message
    elif v.singular:
        kind, why = v.kind, pose_lines(pose, detailed=False)[0]
    else:
        kind, why = "none", f"sigma_ratio = {v.measure:.4g} is below the margin {margin:g}"
    title = f"{session.model.name}: {kind} at {where}"
    return f"::error file={_escape(file)},title={_escape(title)}::{_escape(why)}"
