"""Mechanism files: a gcasing YAML that names a closed-loop file (URDF + loop sidecar,
or MJCF) and says what that file cannot: the base, platform and reference point of
the Grassmann–Cayley analysis, the actuated joints, the configuration to mount
near, the task coordinates, a margin, notes.

.. code-block:: yaml

    gcasing: 1
    name: planar 5-bar
    urdf: robot.urdf              # or  mjcf: model.xml  (relative to this file)
    loops: robot.yaml             # the loop sidecar (default: robot.yaml beside it)
    platform_point: closedloop1_A # the cut point: the task is its coordinates
    task: [y, z]
    margin: 0.02
    notes: "the end effector is the distal links' common pin"

Every key but ``urdf``/``mjcf`` is optional; an option given on the command line
wins over the file's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gcasing.errors import DescriptionError
from gcasing.io import inputs, yaml_reader
from gcasing.model.robot import POSE_COORDINATES

__all__ = ["MECHANISM_SCHEMA", "Mechanism", "is_mechanism_file", "read_mechanism"]

_NAME = {"type": "string", "minLength": 1, "maxLength": 200}

MECHANISM_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "gcasing mechanism file (a closed-loop file and what it cannot say)",
    "type": "object",
    "additionalProperties": False,
    "oneOf": [{"required": ["urdf"]}, {"required": ["mjcf"]}],
    "properties": {
        "gcasing": {"const": 1},
        "name": _NAME,
        "source": {"type": "string"},
        "notes": {"type": "string"},
        "urdf": _NAME,
        "mjcf": _NAME,
        "loops": _NAME,
        "configuration": {
            "type": "object",
            "minProperties": 1,
            "maxProperties": 512,
            "patternProperties": {"": {"type": "number"}},
        },
        "keyframe": _NAME,
        "base": _NAME,
        "platform": _NAME,
        "platform_point": _NAME,
        "actuated": {"type": "array", "minItems": 1, "maxItems": 512, "items": _NAME},
        "task": {
            "type": "array",
            "minItems": 1,
            "maxItems": 6,
            "uniqueItems": True,
            "items": {"enum": list(POSE_COORDINATES)},
        },
        "margin": {"type": "number", "minimum": 0},
        "tolerance": {"type": "number", "exclusiveMinimum": 0},
    },
}

# A top-level block key (column 0) naming the closed-loop file: how a mechanism file
# is told from a robot description without parsing it twice.
_KEY = re.compile(r"^(urdf|mjcf)[ \t]*:", re.MULTILINE)
_SIDECAR = re.compile(r"^closed_loop[ \t]*:", re.MULTILINE)


@dataclass(frozen=True)
class Mechanism:
    """A mechanism file read: the closed-loop file and what the file adds."""

    path: Path
    file: Path
    loops: Path | None = None
    configuration: dict[str, float] | None = None
    base: str | None = None
    platform: str | None = None
    platform_point: str | None = None
    actuated: tuple[str, ...] | None = None
    task: tuple[str, ...] | None = None
    margin: float | None = None
    tolerance: float | None = None
    name: str | None = None
    notes: str = ""
    keyframe: str | None = None


def is_mechanism_file(path: str | Path) -> bool:
    """Whether ``path`` is a YAML mechanism file (a top-level ``urdf:`` or ``mjcf:``
    key). A Gepetto loop sidecar (top-level ``closed_loop:``) given instead of its URDF
    is a one-line error saying so."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        return False
    text = inputs.read_text(path, what="robot file")
    if _KEY.search(text):
        return True
    if _SIDECAR.search(text):
        raise DescriptionError(
            "this is a loop sidecar (closed_loop, type, name_mot): give the URDF beside "
            "it, e.g. gcasing check robot.urdf",
            file=str(path),
            element="closed_loop",
        )
    return False


def read_mechanism(path: str | Path) -> Mechanism:
    """Read and validate a mechanism file; a problem raises a one-line
    :class:`~gcasing.errors.DescriptionError` naming the file and key."""
    from gcasing.schemas import first_errors
    from gcasing.text import shown

    path = Path(path)
    data, root = yaml_reader.load_located(inputs.read_text(path, what="mechanism file"), str(path))
    errors = sorted(first_errors(MECHANISM_SCHEMA, data), key=lambda e: list(e.absolute_path))
    if errors:
        error = errors[0]
        where = ".".join(shown(p, limit=40) for p in error.absolute_path) or "mechanism"
        message = shown(error.message, limit=200)
        if error.validator == "oneOf":
            message = "give exactly one of urdf (with its loop sidecar) and mjcf"
        raise DescriptionError(message, file=str(path), element=where)
    key = "urdf" if "urdf" in data else "mjcf"
    suffix = {"urdf": ".urdf", "mjcf": ".xml"}[key]
    if not str(data[key]).lower().endswith(suffix):
        raise DescriptionError(
            f"{data[key]!r}: a {key} file ends in {suffix}", file=str(path), element=key
        )
    if "loops" in data and "mjcf" in data:
        raise DescriptionError(
            "an MJCF file holds its own loops (equality constraints): no loops sidecar",
            file=str(path),
            element="loops",
        )

    def number(value: Any, where: str) -> float:
        try:
            return inputs.number(value, where)
        except ValueError as exc:
            raise DescriptionError(str(exc), file=str(path), element=where) from None

    def referenced(name: str) -> Path:
        line = yaml_reader.line_of(root, (name,))
        return inputs.referenced(str(data[name]), file=path, key=name, line=line)

    configuration = data.get("configuration")
    return Mechanism(
        path=path,
        file=referenced(key),
        loops=referenced("loops") if "loops" in data else None,
        configuration=None
        if configuration is None
        else {str(k): number(v, f"configuration.{k}") for k, v in configuration.items()},
        base=data.get("base"),
        platform=data.get("platform"),
        platform_point=data.get("platform_point"),
        actuated=tuple(data["actuated"]) if "actuated" in data else None,
        task=tuple(data["task"]) if "task" in data else None,
        margin=number(data["margin"], "margin") if "margin" in data else None,
        tolerance=number(data["tolerance"], "tolerance") if "tolerance" in data else None,
        name=data.get("name"),
        notes=str(data.get("notes", "")),
        keyframe=data.get("keyframe"),
    )
