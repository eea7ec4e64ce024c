"""The kinematic tree of one pose, for the compiled closure (issue #25 item 2): every
joint frame's placement, the closure residual and the joint screws of
:class:`gcasing.kinematics.tree.Tree` (``placements``, ``residual``, ``screws``), written
on small fixed-size ``float64`` arrays with explicit loops, driven by the tree's tables
(:func:`gcasing.engine.tree_plan.coded_closure`; every robot runs the same code).

Run as plain Python this module is the readable reference of the compiled code
(:mod:`gcasing.engine.compiled` compiles it with numba; no compiler is imported here).
Nothing here allocates: every result is written into an array the caller passes.

The tables (one row an elementary joint, index 0 the world):

- ``joints`` (n, 3) int: its kind (:data:`gcasing.kinematics.tree.REVOLUTE`, ...), its
  parent (a lower index) and its first configuration index;
- ``joint_geometry`` (n, 9): its axis, its offset in the parent's frame at the
  reference, the angle and the slide per unit of its value, and its pitch;
- ``tips`` (K, 4) int: a branch end's joint, whether it is on the platform, whether it
  ends in a sphere, and its first residual row;
- ``tip_geometry`` (K, 15): its offset in that joint's frame, its attachment's position
  and rotation (row-major) as :class:`gcasing.kinematics.tree.Tip` gives them;
- ``coordinates`` (c, 3) int: per model coordinate, its velocity coordinates (one, or two
  for a parallelogram's, -1 for none) and whether its leg is on the platform;
  ``coupling`` (c, 2) their weights (:attr:`Tree.coupling`);
- ``screw_rows`` (R, 3) int: per row of the stacked screws (chain by chain, as
  :meth:`Tree.screws` gives them), 0 and its model coordinate, or 1, its tip and the
  world axis of a spherical end's rotation.

Screws are direction first, then moment about the world origin (docs/conventions.md).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray

IntArray = npt.NDArray[np.int64]

REVOLUTE, PRISMATIC, HELICAL, SPHERICAL = 0, 1, 2, 3  # gcasing.kinematics.tree's kinds

# Columns of ``joints`` and ``joint_geometry``.
J_KIND, J_PARENT, J_Q = 0, 1, 2
G_AXIS, G_OFFSET, G_TURN, G_SLIDE, G_PITCH = 0, 3, 6, 7, 8
# Columns of ``tips`` and ``tip_geometry``.
T_JOINT, T_PLATFORM, T_SPHERE, T_ROW = 0, 1, 2, 3
T_OFFSET, T_TARGET, T_ROTATION = 0, 3, 6


def pose_rotation(pose: FloatArray, out: FloatArray) -> None:
    """``Rz(rz) Ry(ry) Rx(rx)`` (3, 3) of a pose (6,) into ``out``
    (:func:`gcasing.model.robot.rotations_from_poses`, multiplied out); all NaN where an
    angle is not finite (as there: a NaN factor spreads through the products)."""
    if not math.isfinite(pose[3] + pose[4] + pose[5]):
        for i in range(3):
            for k in range(3):
                out[i, k] = math.nan
        return
    cx, sx = math.cos(pose[3]), math.sin(pose[3])
    cy, sy = math.cos(pose[4]), math.sin(pose[4])
    cz, sz = math.cos(pose[5]), math.sin(pose[5])
    out[0, 0] = cz * cy
    out[0, 1] = cz * sy * sx - sz * cx
    out[0, 2] = cz * sy * cx + sz * sx
    out[1, 0] = sz * cy
    out[1, 1] = sz * sy * sx + cz * cx
    out[1, 2] = sz * sy * cx - cz * sx
    out[2, 0] = -sy
    out[2, 1] = cy * sx
    out[2, 2] = cy * cx


def rotation_from_quaternion_into(q: FloatArray, at: int, out: FloatArray) -> None:
    """The rotation (3, 3) of the unit quaternion ``q[at : at + 4]`` (x, y, z, w) into
    ``out``: ``(w² - |v|²) I + 2 v vᵀ + 2 w [v]x``
    (:func:`gcasing.kinematics.rotations.rotation_from_quaternion`)."""
    x, y, z, w = q[at], q[at + 1], q[at + 2], q[at + 3]
    xx, yy, zz = 2.0 * x * x, 2.0 * y * y, 2.0 * z * z
    diagonal = w * w - 0.5 * (xx + yy + zz)
    w2 = 2.0 * w
    out[0, 0], out[1, 1], out[2, 2] = xx + diagonal, yy + diagonal, zz + diagonal
    out[0, 1] = 2.0 * x * y + w2 * -z
    out[0, 2] = 2.0 * x * z + w2 * y
    out[1, 0] = 2.0 * y * x + w2 * z
    out[1, 2] = 2.0 * y * z + w2 * -x
    out[2, 0] = 2.0 * z * x + w2 * -y
    out[2, 1] = 2.0 * z * y + w2 * x


def log3_into(R: FloatArray, out: FloatArray, at: int) -> None:
    """The rotation vector of ``R`` (3, 3), angle in [0, π], into ``out[at : at + 3]``
    (:func:`gcasing.kinematics.rotations.log3`: the angle by atan2, the axis from the
    symmetric part near π)."""
    cosine = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    v0 = 0.5 * (R[2, 1] - R[1, 2])
    v1 = 0.5 * (R[0, 2] - R[2, 0])
    v2 = 0.5 * (R[1, 0] - R[0, 1])
    sine = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    angle = math.atan2(sine, cosine)
    factor = angle / (sine if sine > 0.0 else 1.0)
    out[at], out[at + 1], out[at + 2] = v0 * factor, v1 * factor, v2 * factor
    if cosine < -0.9:
        k = 0
        best = R[0, 0] - cosine
        for i in range(1, 3):
            if R[i, i] - cosine > best:  # argmax of B's diagonal, its first maximum
                k, best = i, R[i, i] - cosine
        size = math.sqrt(best * (1.0 - cosine))
        a0 = (0.5 * (R[0, k] + R[k, 0]) - (cosine if k == 0 else 0.0)) / size
        a1 = (0.5 * (R[1, k] + R[k, 1]) - (cosine if k == 1 else 0.0)) / size
        a2 = (0.5 * (R[2, k] + R[k, 2]) - (cosine if k == 2 else 0.0)) / size
        sign = -1.0 if a0 * v0 + a1 * v1 + a2 * v2 < 0 else 1.0
        out[at], out[at + 1], out[at + 2] = a0 * sign * angle, a1 * sign * angle, a2 * sign * angle


def placements(
    q: FloatArray, joints: IntArray, geometry: FloatArray, local: FloatArray, world: FloatArray
) -> None:
    """Every joint frame's placement ``[R | t]`` (n, 3, 4) at configuration ``q`` (nq,)
    into ``world`` (index 0 the world; legs on the platform in its frame), ``local``
    (3, 4) scratch (:meth:`gcasing.kinematics.tree.Tree.placements`): each joint's
    motion in its parent's frame, a rotation about its axis by Rodrigues' formula
    ``a aᵀ + cos θ (I - a aᵀ) + sin θ [a]x`` (or its quaternion's) and its offset plus
    its slide, composed root to tip."""
    for i in range(3):
        for k in range(4):
            world[0, i, k] = 1.0 if i == k else 0.0
    for j in range(1, joints.shape[0]):
        value_at = joints[j, J_Q]
        if joints[j, J_KIND] == SPHERICAL:
            rotation_from_quaternion_into(q, value_at, local)
            for i in range(3):
                local[i, 3] = geometry[j, G_OFFSET + i]
        else:
            value = q[value_at]
            angle = value * geometry[j, G_TURN]
            slide = value * geometry[j, G_SLIDE]
            a0, a1, a2 = geometry[j, G_AXIS], geometry[j, G_AXIS + 1], geometry[j, G_AXIS + 2]
            rodrigues_into(a0, a1, a2, math.cos(angle), math.sin(angle), local)
            local[0, 3] = geometry[j, G_OFFSET] + a0 * slide
            local[1, 3] = geometry[j, G_OFFSET + 1] + a1 * slide
            local[2, 3] = geometry[j, G_OFFSET + 2] + a2 * slide
        parent = joints[j, J_PARENT]
        if parent == 0:  # placed by its local motion alone
            for i in range(3):
                for k in range(4):
                    world[j, i, k] = local[i, k]
            continue
        for i in range(3):  # [Rp | tp] [R | t] = [Rp R | Rp t + tp]
            r0, r1, r2 = world[parent, i, 0], world[parent, i, 1], world[parent, i, 2]
            for k in range(4):
                world[j, i, k] = r0 * local[0, k] + r1 * local[1, k] + r2 * local[2, k]
            world[j, i, 3] += world[parent, i, 3]


def rodrigues_into(a0: float, a1: float, a2: float, c: float, s: float, out: FloatArray) -> None:
    """The rotation about the unit axis (a0, a1, a2) by the angle of cosine ``c`` and sine
    ``s`` into ``out[:3, :3]``: ``a aᵀ + c (I - a aᵀ) + s [a]x`` (``Tree.placements``)."""
    o00, o11, o22 = a0 * a0, a1 * a1, a2 * a2
    o01, o02, o10 = a0 * a1, a0 * a2, a1 * a0
    o12, o20, o21 = a1 * a2, a2 * a0, a2 * a1
    out[0, 0] = o00 + c * (1.0 - o00) + s * 0.0
    out[0, 1] = o01 + c * (0.0 - o01) + s * -a2
    out[0, 2] = o02 + c * (0.0 - o02) + s * a1
    out[1, 0] = o10 + c * (0.0 - o10) + s * a2
    out[1, 1] = o11 + c * (1.0 - o11) + s * 0.0
    out[1, 2] = o12 + c * (0.0 - o12) + s * -a0
    out[2, 0] = o20 + c * (0.0 - o20) + s * -a1
    out[2, 1] = o21 + c * (0.0 - o21) + s * a0
    out[2, 2] = o22 + c * (1.0 - o22) + s * 0.0


def tip_frames(
    world: FloatArray,
    tips: IntArray,
    tip_geometry: FloatArray,
    platform: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
    block: FloatArray,
) -> None:
    """The tip frames' world positions (K, 3) and rotations (K, 3, 3) into ``position``
    and ``rotation``: each on its joint at its offset, those on the platform carried by
    its placement ``platform`` (3, 4) (``Tree.frames`` then ``Tree.tip_frames``);
    ``block`` (3, 4) scratch."""
    for k in range(tips.shape[0]):
        j = tips[k, T_JOINT]
        for i in range(3):
            position[k, i] = world[j, i, 3] + (
                world[j, i, 0] * tip_geometry[k, T_OFFSET]
                + world[j, i, 1] * tip_geometry[k, T_OFFSET + 1]
                + world[j, i, 2] * tip_geometry[k, T_OFFSET + 2]
            )
            for c in range(3):
                rotation[k, i, c] = world[j, i, c]
        if tips[k, T_PLATFORM]:
            for i in range(3):
                block[i, 0] = position[k, i]
            for i in range(3):
                position[k, i] = (
                    platform[i, 0] * block[0, 0]
                    + platform[i, 1] * block[1, 0]
                    + platform[i, 2] * block[2, 0]
                ) + platform[i, 3]
            for i in range(3):
                for c in range(3):
                    block[i, c] = rotation[k, i, c]
            for i in range(3):
                for c in range(3):
                    rotation[k, i, c] = (
                        platform[i, 0] * block[0, c]
                        + platform[i, 1] * block[1, c]
                        + platform[i, 2] * block[2, c]
                    )


def residual_rows(
    tips: IntArray,
    tip_geometry: FloatArray,
    platform: FloatArray,
    position: FloatArray,
    rotation: FloatArray,
    scale: float,
    block: FloatArray,
    error: FloatArray,
    out: FloatArray,
) -> None:
    """The dimensionless closure residual (rows,) into ``out``
    (:meth:`gcasing.kinematics.tree.Tree.residual_rows`): per tip, its position's error
    from its attachment's over the length scale, then, unless it ends in a sphere,
    ``log(R Rtᵀ)``; attachments on the platform (a leg on the base) carried by its
    placement ``platform`` (3, 4) (``Tree.targets``). ``block``, ``error`` (3, 3) scratch."""
    for k in range(tips.shape[0]):
        row = tips[k, T_ROW]
        on_base = not tips[k, T_PLATFORM]
        for i in range(3):
            target = tip_geometry[k, T_TARGET + i]
            if on_base:
                target = (
                    platform[i, 0] * tip_geometry[k, T_TARGET]
                    + platform[i, 1] * tip_geometry[k, T_TARGET + 1]
                    + platform[i, 2] * tip_geometry[k, T_TARGET + 2]
                ) + platform[i, 3]
            out[row + i] = (position[k, i] - target) / scale
        if tips[k, T_SPHERE]:
            continue
        # R Rtᵀ, Rt the attachment's rotation (turned by the platform for a leg on the base).
        for i in range(3):
            for c in range(3):
                t = tip_geometry[k, T_ROTATION + 3 * i + c]
                if on_base:
                    t = (
                        platform[i, 0] * tip_geometry[k, T_ROTATION + c]
                        + platform[i, 1] * tip_geometry[k, T_ROTATION + 3 + c]
                        + platform[i, 2] * tip_geometry[k, T_ROTATION + 6 + c]
                    )
                block[i, c] = t
        for i in range(3):
            for c in range(3):
                error[i, c] = (
                    rotation[k, i, 0] * block[c, 0]
                    + rotation[k, i, 1] * block[c, 1]
                    + rotation[k, i, 2] * block[c, 2]
                )
        log3_into(error, out, row + 3)


def joint_screws(
    world: FloatArray,
    joints: IntArray,
    geometry: FloatArray,
    coordinates: IntArray,
    coupling: FloatArray,
    screw_rows: IntArray,
    position: FloatArray,
    platform: FloatArray,
    velocity: FloatArray,
    out: FloatArray,
) -> None:
    """The joint screws (R, 6), world frame, direction first, moments about the world
    origin, into ``out``: every chain's rows stacked as
    :meth:`gcasing.kinematics.tree.Tree.screws` gives them (each model coordinate's twist,
    ``Tree.twists`` with ``Tree.coupling``, turned into the world by the platform
    ``platform`` (3, 4) for a leg on it; a spherical end's three rotations about the
    world axes through the tip's ``position`` (K, 3)). ``velocity`` (nv, 6) scratch
    (:func:`velocity_twists`)."""
    velocity_twists(world, joints, geometry, velocity)
    for r in range(screw_rows.shape[0]):
        if screw_rows[r, 0] == 1:  # a spherical end's rotation about world axis e_k
            tip, k = screw_rows[r, 1], screw_rows[r, 2]
            p0, p1, p2 = position[tip, 0], position[tip, 1], position[tip, 2]
            e0, e1, e2 = (
                (1.0 if k == 0 else 0.0),
                (1.0 if k == 1 else 0.0),
                (1.0 if k == 2 else 0.0),
            )
            out[r, 0], out[r, 1], out[r, 2] = e0, e1, e2
            out[r, 3] = p1 * e2 - p2 * e1
            out[r, 4] = p2 * e0 - p0 * e2
            out[r, 5] = p0 * e1 - p1 * e0
            continue
        c = screw_rows[r, 1]
        first, second = coordinates[c, 0], coordinates[c, 1]
        for i in range(6):
            if second < 0 and coupling[c, 0] == 1.0:
                out[r, i] = velocity[first, i]
            else:
                out[r, i] = coupling[c, 0] * velocity[first, i]
                if second >= 0:
                    out[r, i] += coupling[c, 1] * velocity[second, i]
        if coordinates[c, 2]:  # on the platform: ω' = R ω, v' = R v + p × ω'
            w0, w1, w2 = out[r, 0], out[r, 1], out[r, 2]
            m0, m1, m2 = out[r, 3], out[r, 4], out[r, 5]
            for i in range(3):
                out[r, i] = platform[i, 0] * w0 + platform[i, 1] * w1 + platform[i, 2] * w2
            p0, p1, p2 = platform[0, 3], platform[1, 3], platform[2, 3]
            o0, o1, o2 = out[r, 0], out[r, 1], out[r, 2]
            for i in range(3):
                out[r, 3 + i] = platform[i, 0] * m0 + platform[i, 1] * m1 + platform[i, 2] * m2
            out[r, 3] += p1 * o2 - p2 * o1
            out[r, 4] += p2 * o0 - p0 * o2
            out[r, 5] += p0 * o1 - p1 * o0


def velocity_twists(
    world: FloatArray, joints: IntArray, geometry: FloatArray, velocity: FloatArray
) -> None:
    """Each velocity coordinate's twist (nv, 6) in the tree's frame into ``velocity``
    (``Tree.twists`` before the coupling): a revolute's ``[a; t × a]``, a helical's
    ``[a; t × a + h a]``, a prismatic's ``[0; a]``, a sphere's ``[R e_k; t × R e_k]``, for
    the joint's world axis ``a`` and origin ``t`` (``world``, :func:`placements`)."""
    v = 0
    for j in range(1, joints.shape[0]):
        t0, t1, t2 = world[j, 0, 3], world[j, 1, 3], world[j, 2, 3]
        if joints[j, J_KIND] == SPHERICAL:
            for k in range(3):
                c0, c1, c2 = world[j, 0, k], world[j, 1, k], world[j, 2, k]
                velocity[v + k, 0], velocity[v + k, 1], velocity[v + k, 2] = c0, c1, c2
                velocity[v + k, 3] = t1 * c2 - t2 * c1
                velocity[v + k, 4] = t2 * c0 - t0 * c2
                velocity[v + k, 5] = t0 * c1 - t1 * c0
            v += 3
            continue
        g0, g1, g2 = geometry[j, 0], geometry[j, 1], geometry[j, 2]
        a0 = world[j, 0, 0] * g0 + world[j, 0, 1] * g1 + world[j, 0, 2] * g2
        a1 = world[j, 1, 0] * g0 + world[j, 1, 1] * g1 + world[j, 1, 2] * g2
        a2 = world[j, 2, 0] * g0 + world[j, 2, 1] * g1 + world[j, 2, 2] * g2
        turns = geometry[j, G_TURN]
        velocity[v, 0], velocity[v, 1], velocity[v, 2] = a0 * turns, a1 * turns, a2 * turns
        if joints[j, J_KIND] == PRISMATIC:
            velocity[v, 3], velocity[v, 4], velocity[v, 5] = a0, a1, a2
        else:
            h = geometry[j, G_PITCH]
            velocity[v, 3] = (t1 * a2 - t2 * a1) + h * a0
            velocity[v, 4] = (t2 * a0 - t0 * a2) + h * a1
            velocity[v, 5] = (t0 * a1 - t1 * a0) + h * a2
        v += 1
