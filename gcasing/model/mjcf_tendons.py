"""MJCF tendons as gcasing reads them: fixed tendons' joint combinations, spatial paths.

A fixed tendon is a linear combination of joints (:func:`_fixed_tendon`); a spatial
tendon's length depends on the configuration through its path of sites and wrapping
geoms (:class:`SpatialPath`: its straight segments at a configuration, evaluated by
MuJoCo on a copy of the model, :class:`_Wrapped`); an actuator on one is a spatial
actuator (:func:`_spatial_actuator`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError
from gcasing.model.loop_parts import Actuator
from gcasing.model.mjcf_build import _Built, _name


def _fixed_tendon(
    mj: Any, names: list[str], t: int, path: Path, what: str
) -> tuple[tuple[str, float], ...]:
    """A fixed tendon's joints and coefficients (its length is ``Σ coef·qpos``); a
    spatial tendon is a one-line error naming ``what`` uses it."""
    import mujoco

    tendon = _name(mj, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"
    start, count = int(mj.tendon_adr[t]), int(mj.tendon_num[t])
    out = []
    for w in range(start, start + count):
        if int(mj.wrap_type[w]) != int(mujoco.mjtWrap.mjWRAP_JOINT):
            raise DescriptionError(
                f"{what}: tendon {tendon!r} is a spatial tendon: only fixed tendons (a "
                "combination of joint values) are read",
                file=str(path),
            )
        out.append((names[int(mj.wrap_objid[w])], float(mj.wrap_prm[w])))
    return tuple(out)


@dataclass
class _Wrapped:
    """One ``MjData`` for every spatial tendon of a model (an ``MjData`` of a 700-muscle
    model is large), with MuJoCo's tendon paths at the last ``qpos`` asked."""

    mj: Any
    data: Any = None
    qpos: FloatArray | None = None

    def at(self, qpos: FloatArray) -> Any:
        """The ``MjData`` after ``mj_kinematics``, ``mj_comPos`` and ``mj_tendon`` at
        ``qpos`` (computed once per configuration)."""
        import mujoco

        if self.data is None:
            self.data = mujoco.MjData(self.mj)
        if self.qpos is None or not np.array_equal(self.qpos, qpos):
            self.data.qpos[:] = qpos
            mujoco.mj_kinematics(self.mj, self.data)
            mujoco.mj_comPos(self.mj, self.data)
            mujoco.mj_tendon(self.mj, self.data)
            self.qpos = np.array(qpos)
        return self.data


@dataclass
class SpatialPath:
    """A spatial tendon's straight segments at a configuration
    (:class:`gcasing.model.loop_parts.TendonPath`), its path as MuJoCo's ``mj_tendon`` lays it.

    The wrap objects (``tendon_adr``, ``tendon_num``, ``wrap_type``, ``wrap_objid``,
    ``wrap_prm``) in order: a site is a point of its body; a pulley starts a branch
    whose lengths count ``1 / divisor``; a wrapping geom (sphere, cylinder) adds the
    two points where the path touches it, or none when the straight path misses it
    (MuJoCo's ``wrap_xpos``, ``wrap_obj`` at that configuration: the one thing taken
    from MuJoCo at run time, and only for a tendon that has a wrapping geom; the arc
    between the two points is not a segment). Each point is given in the frame of the
    Pinocchio joint its body hangs on (:func:`pinocchio_from_mujoco`)."""

    mj: Any
    tendon: int
    built: _Built
    wraps: bool
    state: _Wrapped
    _fixed: list[tuple[int, FloatArray, int, FloatArray, float]] | None = field(
        default=None, init=False, repr=False
    )

    def _local(self, body: int, point: FloatArray) -> FloatArray:
        """A point of MuJoCo body ``body`` (in the body's frame) in its joint's frame."""
        frame = self.built.body_frame[body]
        return np.asarray(frame.rotation @ point + frame.translation, dtype=float)

    def _points(self, q: FloatArray) -> list[tuple[str, int, FloatArray, float]]:
        """The path's points in order: ``(kind, body, point in the body's frame,
        divisor)``, ``kind`` ``"site"``, ``"geom"`` or ``"pulley"``."""
        import mujoco

        mj = self.mj
        start, count = int(mj.tendon_adr[self.tendon]), int(mj.tendon_num[self.tendon])
        objects = [
            (int(mj.wrap_type[w]), int(mj.wrap_objid[w]), float(mj.wrap_prm[w]))
            for w in range(start, start + count)
        ]
        site, pulley = int(mujoco.mjtWrap.mjWRAP_SITE), int(mujoco.mjtWrap.mjWRAP_PULLEY)
        data, num = None, 0  # MuJoCo's path at q: only for a tendon with a wrapping geom
        if self.wraps:
            data = self.state.at(self.built.qpos_map.qpos_from_q(q, np.array(mj.qpos0)))
            adr, num = int(data.ten_wrapadr[self.tendon]), int(data.ten_wrapnum[self.tendon])
            ids = np.asarray(data.wrap_obj).ravel()[adr : adr + num]
            where = np.asarray(data.wrap_xpos).reshape(-1, 3)[adr : adr + num]
        out: list[tuple[str, int, FloatArray, float]] = []
        k = 0
        for kind, obj, prm in objects:
            if kind == site:
                out.append(("site", int(mj.site_bodyid[obj]), np.array(mj.site_pos[obj]), 0))
                k += 1
            elif kind == pulley:
                out.append(("pulley", 0, np.zeros(3), prm))
                k += 1
            elif data is not None and k + 1 < num and ids[k] == obj and ids[k + 1] == obj:
                body = int(mj.geom_bodyid[obj])
                rotation = np.array(data.xmat[body]).reshape(3, 3)
                for point in where[k : k + 2]:
                    local = rotation.T @ (point - np.array(data.xpos[body]))
                    out.append(("geom", body, local, float(obj)))
                k += 2
        return out

    def segments(self, q: FloatArray) -> list[tuple[int, FloatArray, int, FloatArray, float]]:
        """The straight segments at ``q`` (:class:`gcasing.model.loop_parts.TendonPath`); a path
        without a wrapping geom has the same segments at every ``q`` (sites and pulleys
        are fixed in their bodies): they are laid once."""
        if not self.wraps and self._fixed is not None:
            return self._fixed
        out = self._segments(q)
        if not self.wraps:
            self._fixed = out
        return out

    def _segments(self, q: FloatArray) -> list[tuple[int, FloatArray, int, FloatArray, float]]:
        points = self._points(q)
        out = []
        weight = 1.0
        for (k0, b0, p0, x0), (k1, b1, p1, x1) in itertools.pairwise(points):
            if k0 == "pulley":
                weight = 1.0 / x0
                continue
            if k1 == "pulley" or (k0 == k1 == "geom" and x0 == x1):
                continue  # a branch's end, or the arc on a wrapping geom
            out.append(
                (
                    self.built.body_joint[b0],
                    self._local(b0, p0),
                    self.built.body_joint[b1],
                    self._local(b1, p1),
                    weight,
                )
            )
        return out


def _is_spatial(mj: Any, t: int) -> bool:
    import mujoco

    start = int(mj.tendon_adr[t])
    return int(mj.wrap_type[start]) != int(mujoco.mjtWrap.mjWRAP_JOINT)


def _spatial_actuator(
    mj: Any, built: _Built, t: int, name: str, path: Path, state: _Wrapped
) -> Actuator:
    """The actuator of spatial tendon ``t`` (:class:`SpatialPath`); a wrap object other
    than a site, a pulley, a sphere or a cylinder is a one-line error."""
    import mujoco

    start, count = int(mj.tendon_adr[t]), int(mj.tendon_num[t])
    kinds = {int(mj.wrap_type[w]) for w in range(start, start + count)}
    geoms = {int(mujoco.mjtWrap.mjWRAP_SPHERE), int(mujoco.mjtWrap.mjWRAP_CYLINDER)}
    known = geoms | {int(mujoco.mjtWrap.mjWRAP_SITE), int(mujoco.mjtWrap.mjWRAP_PULLEY)}
    if not kinds <= known:
        tendon = _name(mj, mujoco.mjtObj.mjOBJ_TENDON, t) or f"tendon{t}"
        raise DescriptionError(
            f"<actuator> {name!r}: spatial tendon {tendon!r} has a wrap object that is not "
            "a site, a pulley, a sphere or a cylinder: not read",
            file=str(path),
        )
    route = SpatialPath(mj, t, built, bool(kinds & geoms), state)
    return Actuator(name, (), "spatial", route)  # ``joints``: :func:`read_mjcf`
