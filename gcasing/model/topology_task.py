"""The task of a closed-loop file's platform, and the sub-mechanism of its topology.

:func:`pose_of` is the platform's pose at a configuration; the platform's motions at a
closed configuration (its rates over the closure's null space) fix which pose
coordinates a task may hold (:func:`task_choice`: the given task checked, or the
coordinates chosen by a pivoted rank test; :func:`task_determined`: whether a task
still determines the platform's motion). :func:`sub_mechanism` is the mechanism of a
topology's legs alone, every other joint held.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.model.loops import LoopModel
from gcasing.model.robot import POSE_COORDINATES, angles_from_rotation
from gcasing.model.topology import Topology, TopologyError, _below, _frame_id, _path
from gcasing.model.topology_legs import _Geometry

__all__ = ["TaskChoice", "pose_of", "sub_mechanism", "task_choice", "task_determined"]


_RANK_TOL = 1e-9  # relative singular value: a platform twist direction


@dataclass(frozen=True)
class TaskChoice:
    """Task coordinates read from the platform's twists (see :func:`task_choice`).

    ``moving`` lists every pose coordinate whose rate is not zero over the platform's
    motions; ``aligned`` is true when these are exactly the chosen ones.
    """

    task: tuple[str, ...]
    moving: tuple[str, ...]
    degrees: int

    @property
    def aligned(self) -> bool:
        return self.moving == self.task


def _angle_rates(R: FloatArray) -> FloatArray:
    """``E`` with ``ω = E (ṙx, ṙy, ṙz)`` for ``R = Rz Ry Rx`` (base-frame ω)."""
    _, ry, rz = angles_from_rotation(R)
    cz, sz, cy, sy = np.cos(rz), np.sin(rz), np.cos(ry), np.sin(ry)
    ex = np.array([cz * cy, sz * cy, -sy])  # Rz Ry e_x
    ey = np.array([-sz, cz, 0.0])  # Rz e_y
    return np.column_stack([ex, ey, [0.0, 0.0, 1.0]])


def pose_of(lm: LoopModel, topo: Topology, q: FloatArray) -> FloatArray:
    """The platform pose (x, y, z, rx, ry, rz) in the base frame at ``q``: its
    reference point (:attr:`Topology.point`) and orientation."""
    R, p = _Geometry(lm, topo, q).platform(topo)
    rx, ry, rz = angles_from_rotation(R)
    return np.array([*p, rx, ry, rz])


def sub_mechanism(
    lm: LoopModel, topo: Topology, actuated: Sequence[str] | None = None
) -> LoopModel:
    """The mechanism of ``topo`` alone (:func:`gcasing.model.loop_actuation.sub_model`):
    the joints on its legs (the tree path from the base to the platform, and each counted loop's
    paths to its cut) less the springs (:attr:`LoopModel.springs`: the real robot's
    stiff springs, rigid where they are), its counted loops; every other joint held.
    ``actuated`` (default: the file's actuated joints on the legs)."""
    from gcasing.model.loop_actuation import sub_model

    m = lm.model
    chains = [_path(lm, topo.base_joint, topo.platform_joint)]
    for loop in topo.loops:
        for frame in (loop.frame_a, loop.frame_b):
            body = int(m.frames[lm.frame_ids[frame]].parentJoint)
            top = topo.platform_joint if _below(lm, body, topo.platform_joint) else topo.base_joint
            chains.append(_path(lm, top, body))
    names = lm.coupled(str(m.names[j]) for chain in chains for j in chain)
    # A joint coupled to one of the legs' joints stays free with it: held, it would lock
    # its partner (ToddlerBot's neck yaw follows its motor through a <joint> equality).
    joints = [j for j in lm.joints if j in names and j not in lm.springs]
    chosen = [j for j in lm.actuated if j in joints] if actuated is None else list(actuated)
    return sub_model(lm, joints, topo.loops, chosen)


def _pivots(matrix: FloatArray, count: int, groups: Sequence[Sequence[int]]) -> list[int]:
    """``count`` pivot columns of a column-pivoted QR of ``matrix`` (Businger and Golub
    1965: at each step the column of largest norm orthogonal to those chosen), taken
    from the ``groups`` of columns in turn: a later group only once no column of the
    earlier ones adds a direction (relative norm above ``_RANK_TOL``)."""
    rest = matrix.astype(float).copy()
    floor = _RANK_TOL * float(np.max(np.linalg.norm(rest, axis=0)))
    chosen: list[int] = []
    for group in groups:
        while len(chosen) < count:
            norms = np.linalg.norm(rest, axis=0)
            candidates = [k for k in group if k not in chosen]
            if not candidates:
                break
            k = max(candidates, key=lambda c: float(norms[c]))
            if norms[k] <= floor:
                break
            chosen.append(k)
            u = rest[:, k] / norms[k]
            rest -= np.outer(u, u @ rest)
    return chosen


def _platform_rates(
    lm: LoopModel, topo: Topology, q: FloatArray, scale: float, tol: float = _RANK_TOL
) -> tuple[FloatArray, int]:
    """An orthonormal basis (6 x degrees) of the platform's pose-coordinate rates over
    the mechanism's motions at ``q`` with the actuators free (positions over ``scale``),
    and their number, the platform's degrees of freedom (see :func:`task_choice`);
    ``tol`` the relative rank tolerance of the closure Jacobian and of the rates (the
    session's: raised to a file's printed precision, :attr:`LoopSession.tol`)."""
    import pinocchio as pin

    m = lm.model
    K_all = lm.jacobian(q)
    rows: list[int] = []
    start = 0
    for loop in lm.loops:
        if loop in topo.loops:
            rows.extend(range(start, start + loop.rows))
        start += loop.rows
    below = [
        j
        for j in lm.joints
        if int(m.getJointId(j)) != topo.base_joint
        and _below(lm, int(m.getJointId(j)), topo.base_joint)
    ]
    cols = lm.dofs(below)

    K = (
        lm.scaled(K_all)[np.ix_(np.array(rows, dtype=int), np.array(cols, dtype=int))]
        if rows
        else np.zeros((0, len(cols)))
    )
    from gcasing.verdict.loop_jacobian import _null

    N = _null(K, tol)
    geometry = _Geometry(lm, topo, q)
    fid = _frame_id(lm, topo.platform)
    J = pin.getFrameJacobian(m, geometry.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    J = np.reshape(J, (6, -1))  # a vector when nv = 1
    T = J[:, cols] @ N
    v, omega = geometry.R.T @ T[:3], geometry.R.T @ T[3:]
    R, origin = geometry.frame(topo.platform)
    _, point = geometry.platform(topo)
    v = v + np.cross(omega.T, point - origin).T  # the reference point's velocity
    rates = np.vstack([v / scale, np.linalg.solve(_angle_rates(R), omega)])
    u, s2, _ = np.linalg.svd(rates, full_matrices=False)
    degrees = int(np.sum(s2 > tol * s2[0])) if s2.size and s2[0] > 0 else 0
    if degrees == 0:
        raise TopologyError(
            f"platform {topo.platform!r} does not move with the loops closed", file=lm.path
        )
    basis = u[:, :degrees]  # orthonormal: the platform's coordinate-rate space
    return basis, degrees


def _determines(basis: FloatArray, degrees: int, chosen: Sequence[int]) -> bool:
    """Whether the coordinates ``chosen`` determine the platform's motion: as many as
    its degrees of freedom, their rows of the rate basis independent."""
    return (
        len(chosen) == degrees
        and len(_pivots(basis[list(chosen)].T, degrees, [range(degrees)])) == degrees
    )


def task_determined(
    lm: LoopModel,
    topo: Topology,
    q: FloatArray,
    scale: float,
    task: Sequence[str],
    tol: float = _RANK_TOL,
) -> bool:
    """Whether ``task`` still determines the platform's motion at ``q`` (it can stop
    doing so at a pose: the planar 5-bar's cut point on a leg's serial set, where the
    platform turns about the point while its coordinates stay still)."""
    basis, degrees = _platform_rates(lm, topo, q, scale, tol)
    return _determines(basis, degrees, [POSE_COORDINATES.index(c) for c in task])


def task_choice(
    lm: LoopModel,
    topo: Topology,
    q: FloatArray,
    scale: float,
    wanted: Sequence[str] | None = None,
    tol: float = _RANK_TOL,
) -> TaskChoice:
    """The task coordinates: the platform's pose-coordinate rates over the motions of
    the mechanism below the base with the actuators free (the null space of the
    counted loops' closure Jacobian; idle motions do not move the platform, which is
    no cut body), positions over ``scale``; the independent subset of
    (x, y, z, rx, ry, rz) that spans them, by column-pivoted QR of their basis: the
    rotations first, as many as the platform has rotational freedoms, then the
    translations (a platform turning about a fixed axis gets its angle, not the
    coordinates its origin sweeps; the paper's 3-RPS gets z, rx, ry; a translational
    robot x, y, z); with a reference point named (:attr:`Topology.point`) the
    translations first (the planar 5-bar's cut point gets its two coordinates).
    ``wanted`` (the user's task) is checked instead of chosen: as many coordinates as
    the platform has degrees of freedom, spanning its motions, else a one-line
    :class:`TopologyError`."""
    basis, degrees = _platform_rates(lm, topo, q, scale, tol)
    top = float(np.max(np.abs(basis)))
    moving = [k for k in range(6) if float(np.max(np.abs(basis[k]))) > 1e-9 * top]
    # A named reference point is there for its coordinates: translations first then.
    groups = [(0, 1, 2), (3, 4, 5)] if topo.point is not None else [(3, 4, 5), (0, 1, 2)]
    automatic = sorted(_pivots(basis.T, degrees, groups))
    chosen = automatic
    if wanted is not None:
        chosen = [POSE_COORDINATES.index(c) for c in wanted]
        if not _determines(basis, degrees, chosen):
            names = ", ".join
            raise TopologyError(
                f"task [{names(wanted)}] does not determine the platform's motion: it moves "
                f"with {degrees} degree(s) of freedom here, in "
                f"{names(POSE_COORDINATES[k] for k in moving)} (the automatic choice: "
                f"{names(POSE_COORDINATES[k] for k in automatic)})",
                file=lm.path,
                element="task",
            )
    return TaskChoice(
        tuple(POSE_COORDINATES[k] for k in chosen),
        tuple(POSE_COORDINATES[k] for k in moving),
        degrees,
    )
