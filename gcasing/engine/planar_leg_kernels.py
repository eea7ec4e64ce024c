"""The planar, spherical and McGill SMG legs' closed forms at one full platform pose, for
the compiled closure (issue #25 item 2): the one-pose forms of
:mod:`gcasing.kinematics.legs_planar`'s candidates, from the pieces of
:mod:`gcasing.engine.leg_pieces`, dispatched by
:func:`gcasing.engine.leg_kernels.place_legs` (the patterns and tables are that
module's). Plain Python here is the readable reference; numba compiles it
(:mod:`gcasing.engine.compiled`).
"""

from __future__ import annotations

import math

from gcasing._arrays import FloatArray
from gcasing.engine.leg_pieces import (
    ROOT_TOL,
    along3,
    angle_about,
    cross3,
    dot3,
    minus3,
    platform_point,
    product_into,
    rotation_about_into,
    slider_under_sphere,
    subproblem1,
    subproblem2,
    subproblem3_spread,
    turn3,
    vec,
)

# Of a RPR leg: the R axis, the slider's, the base R's point, the top R's point at the
# reference, its arm normal to the R axis, the top R's axis and a unit normal to it.
RPR_W, RPR_U, RPR_BASE, RPR_TOP, RPR_ARM, RPR_LAST, RPR_NORMAL, RPR_SIZE = (
    0, 3, 6, 9, 12, 15, 18, 21
)  # fmt: skip
# Of a SPHERICAL leg: its three axes and a unit normal to the last.
SP_A1, SP_A2, SP_A3, SP_NORMAL, SP_SIZE = 0, 3, 6, 9, 12
# Of a PLANAR leg: the first axis, the second's, the three axis points at the reference
# (base, elbow, tip), the last axis and a unit normal to it, then subproblem 3's
# constants about the second axis (as RRR_THETA0 ...: from the tip to the base).
PL_W, PL_A2, PL_BASE, PL_ELBOW, PL_TIP, PL_LAST, PL_NORMAL = 0, 3, 6, 9, 12, 15, 18
PL_THETA0, PL_NU, PL_NV, PL_ALONG, PL_SIZE = 21, 22, 23, 24, 25
# Of a SMG leg: the column's axis, the parallelograms', their links, the top R's point
# at the reference, the column's point, the fixed offset c, u normal to the column, the
# leg plane's side, the top R's axis and a unit normal to it; then the geometry
# tolerance, the links' lengths normal to u, u · c, u · ω and |u normal to ω|.
SMG_W, SMG_U, SMG_T1, SMG_T2, SMG_TOP, SMG_COLUMN, SMG_OFFSET = 0, 3, 6, 9, 12, 15, 18
SMG_UH, SMG_SIDE, SMG_LAST, SMG_NORMAL, SMG_TOL, SMG_L1, SMG_L2 = 21, 24, 27, 30, 33, 34, 35
SMG_UO, SMG_UW, SMG_UHN, SMG_SIZE = 36, 37, 38, 39


def rpr_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    only: int, work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A planar ``R P R`` leg's two solutions (``legs_planar._rpr_leg``): in the plane
    normal to ω, the slider's line meets the circle of the top pivot's distance about the
    R axis (``legs_base._turned_slider``), θ by subproblem 1, the top R's angle from
    ``Rot(ω, θ)ᵀ R_rel``. ``raw`` (2, 3): θ, s, θ_top."""
    w, u, arm = vec(f, at + RPR_W), vec(f, at + RPR_U), vec(f, at + RPR_ARM)
    now = minus3(
        platform_point(relative, reference, pose, vec(f, at + RPR_TOP)), vec(f, at + RPR_BASE)
    )
    now_p = along3(now, -dot3(now, w), w)
    reach = math.sqrt(dot3(now_p, now_p))
    for k in range(2):
        if only >= 0 and k != only:
            continue
        s, ok = slider_under_sphere(u, (-arm[0], -arm[1], -arm[2]), reach, 1.0 - 2.0 * k)
        theta = subproblem1(w, along3(arm, s, u), now_p)
        rotation_about_into(w, theta, work[0])
        product_into(work[0], relative, work[1], True)  # Rot(ω, θ)ᵀ R_rel
        raw[k, 0], raw[k, 1] = theta, s
        raw[k, 2] = angle_about(vec(f, at + RPR_LAST), vec(f, at + RPR_NORMAL), work[1])
        real[k] = 1.0 if ok else 0.0


def spherical_leg(
    f: FloatArray, at: int, relative: FloatArray, only: int, work: FloatArray,
    raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A spherical ``R R R`` leg's two solutions (``legs_planar._spherical_rrr_leg``): the
    first two angles carry the last axis to ``R_rel a3`` (subproblem 2), the last from
    ``(Rot(a1, θ1) Rot(a2, θ2))ᵀ R_rel``. ``raw`` (2, 3): θ1, θ2, θ3."""
    a1, a2, a3 = vec(f, at + SP_A1), vec(f, at + SP_A2), vec(f, at + SP_A3)
    w = turn3(relative, a3)
    for k in range(2):
        if only >= 0 and k != only:
            continue
        t1, t2, ok = subproblem2(a1, a2, a3, w, 1.0 - 2.0 * k)
        rotation_about_into(a1, t1, work[0])
        rotation_about_into(a2, t2, work[1])
        product_into(work[0], work[1], work[2], False)
        product_into(work[2], relative, work[0], True)
        raw[k, 0], raw[k, 1] = t1, t2
        raw[k, 2] = angle_about(a3, vec(f, at + SP_NORMAL), work[0])
        real[k] = 1.0 if ok else 0.0


def planar_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A planar ``R R R`` leg's two solutions (``legs_planar._rrr_planar_leg``, its 2R arm
    ``legs_planar._Arm.solve``): the tip's target in its plane, the elbow angle by
    subproblem 3 (the distance from the base), θ1 by subproblem 1, the two ordered by
    the elbow's sign ω · ((B − A) × (C − B)) (the first root's: positive first), the last
    angle from ``(Rot(ω, θ1) Rot(ω2, θ2))ᵀ R_rel``. ``raw`` (2, 3): θ1, θ2, θ3."""
    w, a2 = vec(f, at + PL_W), vec(f, at + PL_A2)
    base, elbow, tip = vec(f, at + PL_BASE), vec(f, at + PL_ELBOW), vec(f, at + PL_TIP)
    target = platform_point(relative, reference, pose, tip)
    target = along3(target, -dot3(minus3(target, tip), w), w)
    to_target = minus3(target, base)
    spread, ok = subproblem3_spread(
        f[at + PL_NU], f[at + PL_NV], f[at + PL_ALONG], math.sqrt(dot3(to_target, to_target))
    )
    swap = False
    for r in range(2):
        t2 = f[at + PL_THETA0] + spread if r == 0 else f[at + PL_THETA0] - spread
        rotation_about_into(a2, t2, work[0])
        arm = turn3(work[0], minus3(tip, elbow))
        turned = (
            elbow[0] + arm[0] - base[0],
            elbow[1] + arm[1] - base[1],
            elbow[2] + arm[2] - base[2],
        )
        t1 = subproblem1(w, turned, to_target)
        if r == 0:
            rotation_about_into(w, t1, work[1])
            link = turn3(work[1], minus3(elbow, base))  # B − A
            point = (base[0] + link[0], base[1] + link[1], base[2] + link[2])
            swap = dot3(w, cross3(minus3(point, base), minus3(target, point))) < 0
        k = 1 - r if swap else r
        rotation_about_into(w, t1, work[1])
        product_into(work[1], work[0], work[2], False)
        product_into(work[2], relative, work[1], True)
        raw[k, 0], raw[k, 1] = t1, t2
        raw[k, 2] = angle_about(vec(f, at + PL_LAST), vec(f, at + PL_NORMAL), work[1])
        real[k] = 1.0 if ok else 0.0


def smg_leg(
    f: FloatArray, at: int, relative: FloatArray, reference: FloatArray, pose: FloatArray,
    work: FloatArray, raw: FloatArray, real: FloatArray,
) -> None:  # fmt: skip
    """A ``R Pa Pa R`` leg's two solutions (``legs_planar._smg_leg``): the column turns u
    normal to ``Rot(ω, θ)ᵀ g − c`` (θ0 ± acos(k), the turn facing the platform pivot on
    the reference's side; 0 with the pivot on the column's axis), then in the leg's
    plane the elbow ``a D̂ ∓ h (u × D̂)`` of the two links, φ1, φ2 by subproblem 1, the
    last R from ``Rot(ω, θ)ᵀ R_rel``. ``raw`` (2, 4): θ, φ1, φ2, θ_top."""
    w, u, side = vec(f, at + SMG_W), vec(f, at + SMG_U), vec(f, at + SMG_SIDE)
    g = minus3(
        platform_point(relative, reference, pose, vec(f, at + SMG_TOP)), vec(f, at + SMG_COLUMN)
    )
    g_h = along3(g, -dot3(g, w), w)
    norm_h = math.sqrt(dot3(g_h, g_h))
    on_axis = norm_h <= f[at + SMG_TOL]
    k = (f[at + SMG_UO] - f[at + SMG_UW] * dot3(g, w)) / (
        f[at + SMG_UHN] * (1.0 if on_axis else norm_h)
    )
    ok_turn = abs(k) <= 1.0 or on_axis
    spread = math.acos(min(max(k, -1.0), 1.0))
    theta0 = subproblem1(w, vec(f, at + SMG_UH), g_h)
    rotation_about_into(w, theta0 + spread, work[0])
    rotation_about_into(w, theta0 - spread, work[1])
    first, second = dot3(turn3(work[0], side), g_h), dot3(turn3(work[1], side), g_h)
    theta = 0.0 if on_axis else (theta0 + spread if first >= second else theta0 - spread)
    rotation_about_into(w, theta, work[0])
    back_g = (
        work[0, 0, 0] * g[0] + work[0, 1, 0] * g[1] + work[0, 2, 0] * g[2],
        work[0, 0, 1] * g[0] + work[0, 1, 1] * g[1] + work[0, 2, 1] * g[2],
        work[0, 0, 2] * g[0] + work[0, 1, 2] * g[1] + work[0, 2, 2] * g[2],
    )  # Rot(ω, θ)ᵀ g
    v = minus3(back_g, vec(f, at + SMG_OFFSET))
    D = along3(v, -dot3(v, u), u)
    d = math.sqrt(dot3(D, D))
    safe = d if d > 0 else 1.0
    l1, l2 = f[at + SMG_L1], f[at + SMG_L2]
    along = (l1**2 - l2**2 + d**2) / (2 * safe)
    h2 = l1**2 - along**2
    ok = h2 >= -ROOT_TOL * l1**2 and d > 0 and ok_turn
    unit = (D[0] / safe, D[1] / safe, D[2] / safe)
    normal = cross3(u, unit)
    product_into(work[0], relative, work[1], True)  # Rot(ω, θ)ᵀ R_rel
    last = angle_about(vec(f, at + SMG_LAST), vec(f, at + SMG_NORMAL), work[1])
    for m in range(2):
        h = math.sqrt(max(h2, 0.0)) * (-1.0 if m == 0 else 1.0)
        elbow = (
            along * unit[0] + h * normal[0],
            along * unit[1] + h * normal[1],
            along * unit[2] + h * normal[2],
        )
        raw[m, 0], raw[m, 3] = theta, last
        raw[m, 1] = subproblem1(u, vec(f, at + SMG_T1), elbow)
        raw[m, 2] = subproblem1(u, vec(f, at + SMG_T2), minus3(D, elbow))
        real[m] = 1.0 if ok else 0.0
