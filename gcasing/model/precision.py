"""How closed a closed-loop file can be: the precision its numbers are printed to.

Exporters (onshape-to-robot, PlaCo, MuJoCo Menagerie's converters) round every
coordinate to 6–8 digits and write a cut revolute as two point constraints, so a
parallelogram or a spherical mechanism written by them has no exact closure: the best
configuration leaves a residual of the size of the rounding (ToddlerBot's neck 1e-8 m,
PlaCo's SPM 3e-7 m). :func:`gcasing.model.mounting.mount` closes such a file to its
least-squares configuration and accepts it when the residual is within what the
printed digits allow (:class:`ClosureTolerance`):

- **File precision** (:func:`file_precision`): each placement number of the file (URDF
  joint ``origin``/``axis``; MJCF ``pos``, ``quat``, ``axisangle``, ``euler``,
  ``xyaxes``, ``zaxis``, ``axis`` of bodies, joints, sites and frames, ``connect``
  anchors, ``weld`` poses) is taken as rounded to ``S`` significant digits, ``S`` the
  most any number of its class (lengths; rotations) shows, at least :data:`MIN_DIGITS`:
  an exporter drops trailing zeros, so a shorter number is one the rounding left exact
  (and a file of short numbers only is written by hand). The rounding unit ``u`` of
  a class is half a unit in the last place of the largest number printed with ``S``
  digits (the coarsest last place: for a ``%g`` exporter the largest number's, for a
  fixed-decimals one every full number's).
- **Propagation** (:meth:`ClosureTolerance.limits`): rounding a placement on a loop by
  ``δp`` (``|δp| ≤ √3 u_len``) and ``δθ`` (``|δθ| ≤ k u_rot``) moves the loop's end
  by at most ``|δp| + |δθ| ρ`` (``ρ`` the placement's distance from the end at the
  closed configuration) and turns it by ``|δθ|``; the placements common to both sides
  of a loop move both ends alike and do not count. Summed over the placements of both
  sides (joints and the two loop frames), doubled (:data:`COMPOSED`: a model placement
  may compose two printed ones, an MJCF body's and its joint's), this bounds the
  residual the rounded file has at the design's closed configuration, hence its
  least-squares residual, to first order. ``k`` (:data:`ROTATION_FACTOR`) bounds a
  rotation written by rounded numbers: 4 for a quaternion (``2‖δq‖``, ``‖δq‖ ≤ 2u``),
  3 for roll–pitch–yaw, and a joint axis rounded by ``√3 u`` turning a joint by up to
  π radians adds ``√3 π``.
- **--closure-tolerance T**: T metres and T radians, given by the user.
- **Default** (a file whose numbers cannot be read): ``loops.CLOSURE_TOL`` length scales
  and radians, the exact closure.

A redundant constraint that holds only to the file's precision is redundant, not
rigidifying: the closure Jacobian's singular values that vanish in the design are
perturbed by the rounding, to the size of the residual. :func:`rank_tolerance` makes
the verdict's relative rank tolerance ``max(tol, RANK_FACTOR · ε)``, ``ε`` the mounted
residual relative to the length scale (docs/closed-loops.md, "Files closed to their
printed precision").
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gcasing.errors import GcasingError
from gcasing.io import inputs
from gcasing.model.loop_parts import FilePrecision
from gcasing.model.loops import CLOSURE_TOL, LoopModel
from gcasing.model.mjcf_compile import expand_includes

if TYPE_CHECKING:
    from gcasing._arrays import FloatArray

__all__ = [
    "COMPOSED",
    "MIN_DIGITS",
    "RANK_FACTOR",
    "ROTATION_FACTOR",
    "ClosureTolerance",
    "closure_tolerance",
    "file_precision",
    "precision_of",
    "rank_tolerance",
]

COMPOSED = 2.0
"""Printed placements per placement of the model (an MJCF body's and its joint's; a
URDF joint's origin and axis)."""

ROTATION_FACTOR = 4.0 + math.sqrt(3.0) * math.pi
"""Radians of rotation per rounding unit of the rotation numbers (module docstring)."""

RANK_FACTOR = 100.0
"""The verdict's relative rank tolerance is at least this times the mounted residual
(relative to the length scale). Rounding a design by δ perturbs the closure Jacobian by
O(δ) (Weyl: each singular value moves by at most the perturbation's norm) and leaves a
residual of O(δ): the singular values that vanish in the design come out of the
residual's order. Measured (σ/σ_max over the relative residual): 0.04–0.08 on PlaCo's
SPM, 0.11 on the rounded double parallelogram of the tests, 0.88 on ToddlerBot's neck;
100 keeps them zero with a margin of 100 or more. A residual of 1e-7 to 1e-5 makes the
tolerance 1e-5 to 1e-3: a pose whose measure is below it is singular to the file's
precision. A configuration closed to ``loops.CLOSURE_TOL`` keeps ``--tolerance``."""

MIN_DIGITS = 6
"""The fewest significant digits a file is taken to be printed to: no exporter prints
fewer (``%g``'s default is 6), so a file whose placement numbers are all shorter is
written by hand, its numbers exact to at least that."""

SOURCES = ("file precision", "--closure-tolerance", "default")

# Placement numbers by format: element tag -> (length attributes, rotation attributes).
_MJCF_PLACEMENTS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    tag: (("pos",), ("quat", "axisangle", "euler", "xyaxes", "zaxis", "axis"))
    for tag in ("body", "joint", "site", "frame")
} | {"connect": (("anchor",), ()), "weld": (("relpose",), ())}
_URDF_PLACEMENTS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "origin": (("xyz",), ("rpy",)),
    "axis": ((), ("xyz",)),
}


def _digits(word: str) -> tuple[int, int] | None:
    """(significant digits, decimal exponent of the leading digit) of a printed number;
    None for zero or a word that is not a number."""
    try:
        value = Decimal(word)
    except InvalidOperation:
        return None
    if not value.is_finite() or value == 0:
        return None
    _, digits, exponent = value.as_tuple()
    assert isinstance(exponent, int)  # finite
    return len(digits), len(digits) + exponent - 1


def _unit(words: list[tuple[int, int]]) -> tuple[float, int]:
    """Half a unit in the last place of the largest number printed with the most
    significant digits, and those digits (0.0, 0 for no number); with fewer than
    :data:`MIN_DIGITS` digits, of the largest number printed with that many."""
    if not words:
        return 0.0, 0
    most = max(s for s, _ in words)
    if most < MIN_DIGITS:
        return 0.5 * 10.0 ** (max(e for _, e in words) - MIN_DIGITS + 1), MIN_DIGITS
    top = max(e for s, e in words if s == most)
    return 0.5 * 10.0 ** (top - most + 1), most


def file_precision(path: str | Path) -> FilePrecision | None:
    """The printed precision of a URDF (``.urdf``) or MJCF (``.xml``) file's placement
    numbers (module docstring, :func:`precision_of`); None when there is no such file,
    it has no placement number or it is not XML (the reader reports that). The readers
    take it from the XML they have parsed (:attr:`gcasing.model.loops.LoopModel.precision`)."""
    path = Path(path)
    if not path.is_file():  # a model built in memory: nothing printed
        return None
    text = inputs.read_text(path, what="robot file")
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return None
    if root.tag == "mujoco":
        try:  # the placements of its included files too (the reader has checked them)
            root = expand_includes(path, text)
        except GcasingError:
            return None
    return precision_of(root)


def precision_of(root: ET.Element) -> FilePrecision | None:
    """The printed precision of the placement numbers of a parsed URDF (``<robot>``) or
    MJCF (``<mujoco>``, its includes expanded) document (module docstring); None when it
    has none."""
    if root.tag == "mujoco":
        spec = _MJCF_PLACEMENTS
        compiler = root.find("compiler")
        degrees = compiler is None or compiler.get("angle", "degree") == "degree"
        elements = list(root.iter())
    elif root.tag == "robot":  # the joints' placements (not visuals, collisions, inertias)
        spec, degrees = _URDF_PLACEMENTS, False
        elements = [child for joint in root.iter("joint") for child in joint]
    else:
        return None
    lengths: list[tuple[int, int]] = []
    rotations: list[tuple[int, int]] = []
    angle_words: list[tuple[int, int]] = []  # MJCF euler angles: degrees by default
    for element in elements:
        lengths_of, rotations_of = spec.get(str(element.tag), ((), ()))
        for attributes, out in ((lengths_of, lengths), (rotations_of, rotations)):
            for attribute in attributes:
                words = element.get(attribute)
                if words is None:
                    continue
                target = angle_words if attribute == "euler" and degrees else out
                target.extend(d for d in map(_digits, words.split()) if d is not None)
    length, length_digits = _unit(lengths)
    rotation, rotation_digits = _unit(rotations)
    angle, angle_digits = _unit(angle_words)
    if not lengths and not rotations and not angle_words:
        return None
    rotation = max(rotation, math.radians(angle))
    return FilePrecision(length, rotation, (length_digits, max(rotation_digits, angle_digits)))


@dataclass(frozen=True)
class ClosureTolerance:
    """How closed a configuration must be: ``source`` is ``"file precision"``
    (``precision`` the file's, :func:`precision_of`), ``"--closure-tolerance"``
    (``given`` metres and radians) or ``"default"`` (``loops.CLOSURE_TOL``)."""

    source: str = "default"
    given: float | None = None
    precision: FilePrecision | None = None

    def limits(self, lm: LoopModel, q: FloatArray) -> tuple[float, float]:
        """The largest loop position error (metres) and rotation error (radians) that
        count as closed at the configuration ``q`` (module docstring: the rounding's
        first-order bound over every loop; never below ``loops.CLOSURE_TOL``)."""
        floor = (CLOSURE_TOL * lm.length_scale, CLOSURE_TOL)
        if self.given is not None:
            return max(self.given, floor[0]), max(self.given, floor[1])
        if self.precision is None:
            return floor
        u_len, u_rot = self.precision.length_m, self.precision.rotation_rad
        turn = ROTATION_FACTOR * u_rot
        model, data = lm.model, lm.data
        lm.residual(q)  # frame and joint placements at q
        position, rotation = 0.0, 0.0
        for loop in lm.loops:
            ends = []
            for name in (loop.frame_a, loop.frame_b):
                fid = lm.frame_ids[name]
                joint = int(model.frames[fid].parentJoint)
                ends.append((set(int(j) for j in model.supports[joint]) - {0}, fid))
            (side_a, fa), (side_b, fb) = ends
            bound = 2 * math.sqrt(3.0) * u_len  # the two loop frames' own placements
            count = 2
            for side, fid in ((side_a - side_b, fa), (side_b - side_a, fb)):
                end = data.oMf[fid].translation
                for j in side:
                    lever = float(np.linalg.norm(end - data.oMi[j].translation))
                    bound += math.sqrt(3.0) * u_len + turn * lever
                    count += 1
            position = max(position, COMPOSED * bound)
            rotation = max(rotation, COMPOSED * count * turn)
        return max(position, floor[0]), max(rotation, floor[1])

    def describe(self, limits: tuple[float, float]) -> str:
        """``limits`` and where they come from, e.g. ``"1.9e-05 m, 6.6e-05 rad (file
        precision: 6 and 6 significant digits)"`` (the lengths' and the rotations')."""
        text = f"{limits[0]:.2g} m, {limits[1]:.2g} rad ({self.source}"
        if self.precision is not None and self.source == "file precision":
            digits = self.precision.digits
            text += f": {digits[0]} and {digits[1]} significant digits"
        return text + ")"


def closure_tolerance(lm: LoopModel, given: float | None = None) -> ClosureTolerance:
    """The closure tolerance of ``lm``: ``given`` (``--closure-tolerance``, metres and
    radians) when not None, else its file's printed precision (read with the file:
    :attr:`gcasing.model.loops.LoopModel.precision`), else the default."""
    if given is not None:
        return ClosureTolerance("--closure-tolerance", given=given)
    precision = lm.precision
    if precision is None:
        return ClosureTolerance()
    return ClosureTolerance("file precision", precision=precision)


def rank_tolerance(tol: float, residual: float) -> float:
    """The verdict's relative rank tolerance: ``max(tol, RANK_FACTOR · residual)``,
    ``residual`` the mounted closure residual relative to the length scale (the norm of
    :meth:`gcasing.model.loops.LoopModel.scaled` residual); ``tol`` for a configuration that
    closes (a residual at most ``loops.CLOSURE_TOL``).

    Examples
    --------
    >>> rank_tolerance(1e-9, 1e-14)  # an exact closure: --tolerance
    1e-09
    >>> rank_tolerance(1e-9, 6e-6)  # PlaCo's SPM, closed to 6 digits
    0.0006
    """
    return tol if residual <= CLOSURE_TOL else max(tol, RANK_FACTOR * residual)
