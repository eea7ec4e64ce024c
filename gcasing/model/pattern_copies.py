"""A leg pattern's copies moved: each copy of a ``repeat`` rotated about the pattern's axis.

:func:`_rotate_leg` moves one copy's joint points and axes, parallelogram links and
attachments by the copy's rotation of the world, each in its own frame (a base leg's
joints in the world and its attachments in the platform frame at the reference,
:func:`_reference_frame`; the other way round for a leg mounted on the platform).
Numbers that are not finite are left as they are, for the loader to report
(:mod:`gcasing.model.parametric` expands the patterns; ``docs/parameters.md``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.io import inputs
from gcasing.model.robot import POSE_COORDINATES, rotation_from_pose


def _reference_frame(data: dict[str, Any]) -> tuple[FloatArray, FloatArray]:
    """Rotation and position of the platform at the reference (where its numbers are
    numbers; the loader reports the others)."""
    pose = np.zeros(6)
    raw = data.get("reference", data.get("home"))
    if isinstance(raw, dict):
        for key, value in raw.items():
            if key in POSE_COORDINATES and _finite(value):
                pose[POSE_COORDINATES.index(key)] = float(value)
    return rotation_from_pose(pose), pose[:3]


def _finite(value: Any) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and math.isfinite(value)
        and abs(value) <= inputs.MAX_MAGNITUDE
    )


def _as_vector(value: Any) -> FloatArray | None:
    if isinstance(value, list) and len(value) == 3 and all(_finite(x) for x in value):
        return np.array(value, dtype=float)
    return None


def _rotate_leg(
    leg: dict[str, Any],
    R: FloatArray,
    centre: FloatArray,
    frame_rotation: FloatArray,
    frame_position: FloatArray,
) -> None:
    """Move a pattern's copy by the rotation ``x ↦ centre + R (x − centre)`` of the world:
    joint points and axes, parallelogram links and attachments, each in its frame (a
    base leg's joints in the world and its attachments in the platform frame at the
    reference; the other way round for a leg mounted on the platform)."""
    Rr, pr = frame_rotation, frame_position

    def world_point(x: FloatArray) -> FloatArray:
        out: FloatArray = centre + R @ (x - centre)
        return out

    def platform_point(x: FloatArray) -> FloatArray:
        out: FloatArray = Rr.T @ (world_point(Rr @ x + pr) - pr)
        return out

    def platform_vector(v: FloatArray) -> FloatArray:
        out: FloatArray = Rr.T @ (R @ (Rr @ v))
        return out

    def world_vector(v: FloatArray) -> FloatArray:
        out: FloatArray = R @ v
        return out

    on_base = leg.get("mount", "base") != "platform"
    point, vector = (world_point, world_vector) if on_base else (platform_point, platform_vector)
    attachment = platform_point if on_base else world_point

    def moved(holder: dict[str, Any], key: str, how: Any) -> None:
        v = _as_vector(holder.get(key))
        if v is not None:
            holder[key] = [float(x) for x in how(v)]

    raw_branches = leg.get("branches")
    branches = (
        [b for b in raw_branches if isinstance(b, dict)] if isinstance(raw_branches, list) else []
    )
    chains = [leg.get("joints"), *(b.get("joints") for b in branches)]
    for chain in chains:
        for joint in chain if isinstance(chain, list) else []:
            if not isinstance(joint, dict):
                continue
            moved(joint, "point", point)
            moved(joint, "axis", vector)
            moved(joint, "link", vector)
            axes = joint.get("axes")
            if isinstance(axes, list):
                joint["axes"] = [
                    [float(x) for x in vector(v)] if (v := _as_vector(a)) is not None else a
                    for a in axes
                ]
    for holder in [leg, *branches]:
        moved(holder, "attachment", attachment)
