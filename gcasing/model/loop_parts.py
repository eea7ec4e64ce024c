"""The parts a closed-loop model is made of: loops, couplings, actuators, printed precision.

Plain records, shared by the readers (:mod:`gcasing.model.loop_files`), the model
(:mod:`gcasing.model.loops`) and the precision of a file
(:mod:`gcasing.model.precision`): a :class:`Loop` joins two frames with the equations
of its kind (:data:`LOOP_KINDS`); a :class:`Coupling` is a scalar equation between
joint values; an :class:`Actuator` a linear form on the joint rates (a spatial
tendon's through its :class:`TendonPath`); :class:`FilePrecision` the rounding of a
file's placement numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

from gcasing._arrays import FloatArray

__all__ = [
    "LOOP_ALIASES",
    "LOOP_KINDS",
    "MAX_LOOPS",
    "Actuator",
    "Coupling",
    "FilePrecision",
    "Loop",
]


LOOP_KINDS: dict[str, tuple[int, int]] = {
    "6d": (3, 3),
    "3d": (3, 0),
    "5d": (3, 2),
    "cylindrical": (2, 2),
    "planar": (1, 2),
}
"""Closure types by sidecar ``type``: (position equations, rotation equations)."""

LOOP_ALIASES = {"revolute": "5d"}
"""Other sidecar ``type`` spellings."""

MAX_LOOPS = 256
"""At most this many loops in one file (the peer files have 1 to 4): the verdict's
dense linear algebra grows with the cube of the closure rows."""


@dataclass(frozen=True)
class Loop:
    """One loop closure: two frames of the tree that the mechanism joins.

    ``kind`` is one of :data:`LOOP_KINDS` (``"revolute"`` is read as ``"5d"``): its
    equations are ``position_rows`` position equations (metres) then
    ``rows - position_rows`` rotation equations (radians, or sines of angles).
    """

    name: str
    kind: str
    frame_a: str
    frame_b: str

    @property
    def rows(self) -> int:
        return sum(LOOP_KINDS[self.kind])

    @property
    def position_rows(self) -> int:
        return LOOP_KINDS[self.kind][0]


@dataclass(frozen=True)
class Coupling:
    """A scalar equality between joint values (MuJoCo's ``<equality><joint>`` and
    ``<equality><tendon>`` between fixed tendons).

    With ``x = Σ c·q`` over ``first`` and ``y = Σ c·q`` over ``second`` (a joint
    equality: one joint, coefficient 1; a fixed tendon: its joints and coefficients; q
    the Pinocchio value, which is MuJoCo's ``qpos``), the equation is MuJoCo's

    .. math:: (x - x_0) - \\sum_{k=0}^{4} c_k (y - y_0)^k = 0

    with ``x_0``, ``y_0`` (``refs``) the values at MuJoCo's ``qpos0`` and ``c``
    (``polycoef``) the constraint's ``eq_data[0:5]``; without ``second`` it is
    ``x - x_0 - c_0 = 0`` (MuJoCo's ``engine_core_constraint.c``, ``mjEQ_JOINT`` /
    ``mjEQ_TENDON``). Its residual row is in the joints' units (radians or metres).
    """

    name: str
    kind: str  # "joint", "tendon" (MJCF) or "mimic" (URDF)
    first: tuple[tuple[str, float], ...]
    second: tuple[tuple[str, float], ...]
    refs: tuple[float, float]
    polycoef: tuple[float, ...]


class TendonPath(Protocol):
    """The straight segments of a spatial tendon at a configuration (MJCF: a
    ``gcasing.model.mjcf_tendons.SpatialPath``): per segment ``(joint0, point0, joint1, point1,
    weight)``, each end a point fixed in a Pinocchio joint's frame at ``q`` (a site, or
    where the tendon leaves a wrapping geom), ``weight`` one over the divisor of the
    branch it is on (1 before any pulley)."""

    def segments(self, q: FloatArray) -> list[tuple[int, FloatArray, int, FloatArray, float]]:
        """The segments at ``q`` (Pinocchio's configuration)."""
        ...


@dataclass(frozen=True)
class Actuator:
    """An actuator as a linear form on the joint rates: ``rate = Σ c·q̇`` over
    ``joints`` (a joint actuator: one joint, coefficient 1; a fixed-tendon actuator: the
    tendon's joints and coefficients; a spatial-tendon actuator: ``path``, its rate
    depending on the configuration (:meth:`LoopModel.actuator_rows`), ``joints`` its
    coefficients at the file's configuration, for display)."""

    name: str
    joints: tuple[tuple[str, float], ...]
    transmission: str = "joint"  # "joint", "tendon" (fixed) or "spatial"
    path: TendonPath | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class FilePrecision:
    """The rounding of a file's placement numbers: ``length_m`` (metres) and
    ``rotation_rad`` (radians, or the unit of quaternion and axis components), half a
    unit in the last place of the largest number printed with ``digits`` significant
    digits (lengths, rotations)."""

    length_m: float
    rotation_rad: float
    digits: tuple[int, int]
