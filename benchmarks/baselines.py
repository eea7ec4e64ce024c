"""Hand-written numpy baselines of ``gcasing scan`` (issue #14): what a user would write.

For a grid of platform translations ``p`` (shape (N, 3)) of the 3-UPU, the
Delta-linear and the Orthoglide, each baseline solves the legs' inverse kinematics
in closed form, builds the paper's 6 x 6 inverse Jacobian (constraint rows, then
actuation rows) and returns ``|det|`` and ``sigma_min / sigma_max`` from numpy's
batched ``det`` and SVD. Nothing of gcasing's kinematics or wrenches is used: the
geometry is the numbers of ``gcasing.model.loader.expand(path)`` (joint points, axes,
attachments, rod and link lengths) and the rows follow docs/conventions.md:

- a force along unit ``s`` through ``x`` is the row ``[s; (x - p) x s / L]``, a couple
  about unit ``n`` the row ``[0; n]`` (moments about the platform point ``p`` over the
  robot's ``length_scale`` ``L``; its default is the largest distance from the home
  platform point to a joint point or attachment, docs/robot-format.md);
- a leg's actuation wrench is the element of the wrench system its chains transmit
  (actuators locked) that does unit work on its actuator, moved by the leg's
  constraint couples so that its line passes through the leg's platform pivot (the
  mean of its attachments; docs/conventions.md, "the line through the platform pivot").

Only ``|det|`` is compared (its sign is fixed by an orientation rule that a baseline
need not copy). ``tests/test_benchmark_baselines.py`` checks every baseline against
gcasing's per-pose results to 1e-9.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ROOT = Path(__file__).resolve().parent.parent

# name: (x range, y range, z range) of the benchmark box, inside the reachable workspace
BOXES = {
    "3-upu": ((-0.05, 0.05), (-0.05, 0.05), (0.30, 0.40)),
    "delta-linear": ((-0.04, 0.04), (-0.04, 0.04), (-0.05, 0.05)),
    "orthoglide": ((-0.05, 0.05), (-0.05, 0.05), (-0.05, 0.05)),
}


def _unit(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True))


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(np.einsum("...i,...i->...", a, b))


def _force(s: FloatArray, moment: FloatArray, length_scale: float) -> FloatArray:
    """Rows ``[s; moment / L]`` of shape (N, 6)."""
    return np.concatenate([s, moment / length_scale], axis=-1)


def _couple(n: FloatArray) -> FloatArray:
    return np.concatenate([np.zeros_like(n), n], axis=-1)


def length_scale_of(description: dict[str, Any]) -> float:
    """The file's ``length_scale``, or its documented default (docs/robot-format.md)."""
    if "length_scale" in description:
        return float(description["length_scale"])
    home = np.array([description["home"].get(c, 0.0) for c in ("x", "y", "z")])
    distances = []

    def visit(chain: dict[str, Any]) -> None:
        for joint in chain.get("joints", []):
            distances.append(np.linalg.norm(np.array(joint["point"]) - home))
        if "attachment" in chain:
            distances.append(np.linalg.norm(chain["attachment"]))
        for branch in chain.get("branches", []):
            visit(branch)

    for leg in description["legs"]:
        visit(leg)
    return float(max(distances))


def grid(box: tuple[tuple[float, float], ...], side: int) -> FloatArray:
    """The ``side**3`` translations of ``box``, shape (side**3, 3), x slowest (C order)."""
    axes = [np.linspace(lo, hi, side) for lo, hi in box]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def measures(matrices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``|det|`` and ``sigma_min / sigma_max`` of a stack of 6 x 6 matrices (batched numpy)."""
    sigma = np.linalg.svd(matrices, compute_uv=False)
    return np.abs(np.linalg.det(matrices)), sigma[:, -1] / sigma[:, 0]


# --- 3-UPU (Sec. V.A) -------------------------------------------------------------------


def upu_geometry(description: dict[str, Any]) -> dict[str, Any]:
    legs = description["legs"]
    return {
        "base": np.array([leg["joints"][0]["point"] for leg in legs]),  # A_i
        "u1": _unit(np.array([leg["joints"][0]["axes"][0] for leg in legs])),  # fixed U axis
        "attach": np.array([leg["attachment"] for leg in legs]),  # B_i - p
        "L": length_scale_of(description),
    }


def upu_matrices(g: dict[str, Any], p: FloatArray) -> FloatArray:
    """Rows ``M1 M2 M3 F1 F2 F3`` (Eq. (28)) at translations ``p``, shape (N, 6, 6).

    The leg runs from ``A_i`` to ``B_i = p + b_i``; its U axes are the fixed ``u1`` and
    ``u2 ∝ u1 × s``, so the constraint couple is about ``n ∝ u1 × u2``, the part of the
    leg direction normal to ``u1`` (up to sign), and the actuation force runs along the
    leg (it is already a line and orthogonal to the couple in dimensionless coordinates).
    """
    s = _unit(p[:, None, :] + g["attach"] - g["base"])  # (N, 3 legs, 3)
    n = _unit(s - _dot(s, g["u1"])[..., None] * g["u1"])
    forces = _force(s, np.cross(g["attach"], s), g["L"])
    return np.concatenate([_couple(n), forces], axis=1)


# --- Delta-linear (Sec. V.B) ------------------------------------------------------------


def delta_geometry(description: dict[str, Any]) -> dict[str, Any]:
    legs = description["legs"]
    rods = [leg["branches"] for leg in legs]
    return {
        "axis": _unit(np.array([leg["joints"][0]["axis"] for leg in legs])),  # rail a_i
        "top1": np.array([r[0]["joints"][0]["point"] for r in rods]),  # rod ends at home
        "attach1": np.array([r[0]["attachment"] for r in rods]),
        "attach2": np.array([r[1]["attachment"] for r in rods]),
        "rod": np.array([r[0]["joints"][0]["length"] for r in rods]),
        "L": length_scale_of(description),
    }


def delta_matrices(g: dict[str, Any], p: FloatArray) -> FloatArray:
    """Rows ``M1 M2 M3 F1 F2 F3`` of the Delta-linear at translations ``p``, shape (N, 6, 6).

    Carriage ``i`` slides by ``q`` along ``a_i``; rod 1 joins ``A + q a`` to
    ``p + b_1`` with length ``ℓ``: ``|g + q a|² = ℓ²`` with ``g = A - p - b_1``, the
    root that is 0 at home. Both rods are parallel (unit ``s``); the leg's wrench
    system is the two rod forces, i.e. the couple about ``n ∝ (b_1 - b_2) × s`` and
    the force along ``s`` through the rods' midpoint, the leg's platform pivot.
    """
    gap = g["top1"] - p[:, None, :] - g["attach1"]  # (N, 3, 3)
    ga = _dot(gap, g["axis"])
    q = -ga + np.sqrt(ga**2 - _dot(gap, gap) + g["rod"] ** 2)
    s = _unit(gap + q[..., None] * g["axis"])
    n = _unit(np.cross(g["attach1"] - g["attach2"], s))
    m = np.cross(0.5 * (g["attach1"] + g["attach2"]), s)
    return np.concatenate([_couple(n), _force(s, m, g["L"])], axis=1)


# --- Orthoglide (Chablat and Wenger 2003) -----------------------------------------------


def orthoglide_geometry(description: dict[str, Any]) -> dict[str, Any]:
    legs = description["legs"]
    joints = [leg["joints"] for leg in legs]  # P, R, Pa, R
    return {
        "axis": _unit(np.array([j[0]["axis"] for j in joints])),  # slider a_i
        "carriage": np.array([j[1]["point"] for j in joints]),  # R_a point A_i at home
        "w": _unit(np.array([j[1]["axis"] for j in joints])),  # R axes w_i (fixed)
        "link": np.linalg.norm(np.array([j[2]["link"] for j in joints]), axis=1),
        "attach": np.array([leg["attachment"] for leg in legs]),  # B_i - p
        "L": length_scale_of(description),
    }


def orthoglide_matrices(g: dict[str, Any], p: FloatArray) -> FloatArray:
    """Three unit couples, then the link forces, at translations ``p``, shape (N, 6, 6).

    Link ``t = B - A`` from the carriage ``A + q a`` to ``B = p + b``: ``|g - q a|² = ℓ²``
    with ``g = p + b - A``, the root 0 at home. Each leg transmits the two couples normal
    to ``w`` and the force along ``t`` through ``B`` (it meets both R axes); the six
    couples span all couples, entered as an orthonormal basis (``det`` and ``σ`` do not
    depend on which). The actuation force is the one along ``t`` through ``B``, the leg's
    platform pivot.
    """
    gap = p[:, None, :] + g["attach"] - g["carriage"]
    ga = _dot(gap, g["axis"])
    q = ga - np.sqrt(ga**2 - _dot(gap, gap) + g["link"] ** 2)
    t = _unit(gap - q[..., None] * g["axis"])
    m = np.cross(g["attach"], t)
    couples = np.broadcast_to(_couple(np.eye(3)), (len(p), 3, 6))
    return np.concatenate([couples, _force(t, m, g["L"])], axis=1)


BASELINES: dict[str, tuple[Callable[[dict[str, Any]], dict[str, Any]], Any]] = {
    "3-upu": (upu_geometry, upu_matrices),
    "delta-linear": (delta_geometry, delta_matrices),
    "orthoglide": (orthoglide_geometry, orthoglide_matrices),
}


def geometry(name: str) -> dict[str, Any]:
    """The baseline's numbers of ``robots/<name>.yaml`` (via ``gcasing.model.loader.expand``)."""
    from gcasing.model.loader import expand

    read, _ = BASELINES[name]
    return read(expand(ROOT / "robots" / f"{name}.yaml"))


def baseline(name: str, g: dict[str, Any], p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``|det|`` and ``σ-ratio`` of robot ``name`` at translations ``p`` (shape (N, 3))."""
    _, matrices = BASELINES[name]
    return measures(matrices(g, p))
