"""The closure Jacobian of a closed-loop mechanism in the coordinates of its verdict.

The velocity equation ``K q̇ = 0`` of Zlatanov, Fenton and Benhabib (ZFB, ASME J. Mech.
Des. 117(4), 1995; :meth:`gcasing.model.loops.LoopModel.jacobian`) is read over the free
joints' velocities with its columns normalised (:func:`_scaled`); the actuators split
it into ``K = [K_a  K_p]`` (:func:`_actuator_split`); the twists of the mechanism's
bodies (:func:`_bodies`, :func:`_body_rows`) and of its loops' cut frames
(:func:`_cut_rows`) are the outputs :mod:`gcasing.verdict.loopsing` judges the motions of
``null(K)`` by. :func:`cut_joints` names the joints whose child link only carries a loop
frame (a *cut body*, which :mod:`gcasing.model.topology` sees through).
"""

from __future__ import annotations

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import LoopModel

__all__ = ["DEFAULT_LOOP_TOL", "cut_joints"]

DEFAULT_LOOP_TOL = 1e-9
"""Singular when a relative singular value (σ/σ_max of the column-normalised matrix)
is at most this (the ``--tolerance`` of ``check``)."""

_VIRTUAL_MASS = 1e-12  # kg: a link lighter than this carries nothing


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
