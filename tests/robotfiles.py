"""The reference robots of ``robots/`` and exact transformations of their descriptions.

Each file in ``robots/`` cites its source in its header. The helpers here change a
description (as parsed YAML) by a rigid motion of the whole robot or by a change of
units, so tests can check that results transform accordingly.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from gcasing.model.loader import expand, load_text
from gcasing.model.robot import POSE_COORDINATES, Robot, rotation_from_pose

ROOT = Path(__file__).resolve().parent.parent
ROBOTS_DIR = ROOT / "robots"
ROBOT_FILES = sorted(ROBOTS_DIR.glob("*.yaml"))
ROBOT_IDS = [path.stem for path in ROBOT_FILES]


def read_description(path: Path) -> dict[str, Any]:
    """The description at ``path`` as data, in its explicit form (a parametric file's
    parameters, expressions and leg patterns expanded, ``docs/parameters.md``)."""
    return expand(path)


def load_description(data: dict[str, Any], path: Path) -> Robot:
    """Load a (modified) description as if it were the file at ``path``."""
    return load_text(yaml.safe_dump(data), file=str(path), base_dir=path.parent)


def load_undeclared(path: Path) -> Robot:
    """The robot file at ``path`` without its declared ``motion``: every pose coordinate
    the task leaves free is then an unknown of the numeric closure solve (and no leg is
    solved in closed form, docs/conventions.md, "Closed-form legs")."""
    data = expand(path)
    assert data.pop("motion", None) is not None, f"{path} declares no motion"
    return load_description(data, path)


def euler_zyx_from_rotation(rotation: np.ndarray) -> tuple[float, float, float]:
    """Angles (rx, ry, rz) with ``Rz(rz) Ry(ry) Rx(rx) = rotation`` (away from gimbal lock)."""
    ry = float(np.arcsin(-np.clip(rotation[2, 0], -1.0, 1.0)))
    rx = float(np.arctan2(rotation[2, 1], rotation[2, 2]))
    rz = float(np.arctan2(rotation[1, 0], rotation[0, 0]))
    return rx, ry, rz


def _moved_pose(pose: dict[str, float] | None, R: np.ndarray, t: np.ndarray) -> dict[str, float]:
    values = np.array([float((pose or {}).get(name, 0.0)) for name in POSE_COORDINATES])
    position = R @ values[:3] + t
    rx, ry, rz = euler_zyx_from_rotation(R @ rotation_from_pose(values))
    return dict(zip(POSE_COORDINATES, [*position.tolist(), rx, ry, rz], strict=True))


def moved_description(data: dict[str, Any], R: np.ndarray, t: np.ndarray) -> dict[str, Any]:
    """The description of the same robot after the rigid motion ``x ↦ R x + t`` of everything.

    World-frame geometry moves; platform-frame geometry (attachments of legs on
    the base, joints of legs on the platform) does not, since the platform pose moves.
    """
    out = copy.deepcopy(data)
    if "reference" in out:
        out["reference"] = _moved_pose(data.get("reference"), R, t)
    out["home"] = _moved_pose(data.get("home"), R, t)
    for leg in out["legs"]:
        in_world = leg.get("mount", "base") == "base"
        joint_lists = [leg.get("joints", [])] + [b["joints"] for b in leg.get("branches", [])]
        if in_world:
            for joints in joint_lists:
                for joint in joints:
                    joint["point"] = (R @ joint["point"] + t).tolist()
                    if "axis" in joint:
                        joint["axis"] = (R @ joint["axis"]).tolist()
                    if "axes" in joint:
                        joint["axes"] = [(R @ a).tolist() for a in joint["axes"]]
                    if "link" in joint:
                        joint["link"] = (R @ joint["link"]).tolist()
        else:
            for holder in [leg, *leg.get("branches", [])]:
                if "attachment" in holder:
                    holder["attachment"] = (R @ holder["attachment"] + t).tolist()
    return out


def scaled_description(data: dict[str, Any], factor: float, units: str) -> dict[str, Any]:
    """The same robot with every length multiplied by ``factor`` and ``units`` declared."""
    out = copy.deepcopy(data)
    out["units"] = units
    for key in ("home", "reference"):
        if key in out:
            out[key] = {
                name: value * factor if name in ("x", "y", "z") else value
                for name, value in out[key].items()
            }
    if "length_scale" in out:
        out["length_scale"] *= factor
    for leg in out["legs"]:
        if "urdf" in leg:
            raise ValueError("URDF legs cannot be rescaled by editing the description")
        for holder in [leg, *leg.get("branches", [])]:
            if "attachment" in holder:
                holder["attachment"] = [factor * v for v in holder["attachment"]]
        for joints in [leg.get("joints", [])] + [b["joints"] for b in leg.get("branches", [])]:
            for joint in joints:
                joint["point"] = [factor * v for v in joint["point"]]
                for key in ("link",):
                    if key in joint:
                        joint[key] = [factor * v for v in joint[key]]
                for key in ("length", "pitch"):
                    if key in joint:
                        joint[key] *= factor
    return out


def has_urdf_legs(data: dict[str, Any]) -> bool:
    return any("urdf" in leg for leg in data["legs"])
