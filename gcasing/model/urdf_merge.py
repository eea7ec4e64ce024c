"""URDF revolutes merged into one gcasing joint: a ``merge`` entry of a URDF leg.

A URDF has no universal or spherical joint, so it writes one as two or three revolutes
whose axes meet. A ``urdf:`` block's ``merge`` list names them (:func:`_merges`,
checked against the chain); each becomes one U or S joint at the axes' meeting point
(:func:`_merged_joint`: the least-squares point of the axis lines, which must meet
within :data:`CONCURRENCY_TOL` of the leg's size, the axes not parallel).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import InvalidValueError
from gcasing.model.robot import Joint, JointType
from gcasing.model.source import _Source
from gcasing.model.urdf_tree import _MOVABLE, _Lookup, _names

__all__ = ["CONCURRENCY_TOL"]


CONCURRENCY_TOL = 1e-6
"""Merged revolute axes must meet within this fraction of the leg's size."""


_PARALLEL_TOL = 1e-9  # |u1 × u2| (U) or |det(u1, u2, u3)| (S) below this: degenerate merge


@dataclass(frozen=True)
class _Merge:
    """A ``merge`` entry, checked."""

    name: str
    type: JointType
    members: tuple[str, ...]
    actuated: bool
    path: list[Any]


def _meeting_point(points: FloatArray, axes: FloatArray) -> tuple[FloatArray, float]:
    """Point nearest (least squares) to the lines, and the largest distance to one of them."""
    projectors = [np.eye(3) - np.outer(u, u) for u in axes]
    lhs = np.sum(projectors, axis=0)
    rhs = np.sum([P @ p for P, p in zip(projectors, points, strict=True)], axis=0)
    centre = np.asarray(np.linalg.solve(lhs, rhs), dtype=float)
    miss = max(
        float(np.linalg.norm(P @ (centre - p))) for P, p in zip(projectors, points, strict=True)
    )
    return centre, miss


def _merges(
    source: _Source,
    block: dict[str, Any],
    chain_joint: _Lookup,
    movable: list[str],
    label: str,
    at: list[Any],
) -> list[_Merge]:
    """The ``merge`` entries, checked for membership, type and order (not yet geometry)."""
    merges: list[_Merge] = []
    taken: dict[str, str] = {}
    for k, entry in enumerate(block.get("merge", [])):
        where = [*at, k]
        kind = JointType(entry["type"])
        members = tuple(entry["joints"])
        count = 2 if kind is JointType.U else 3
        if len(members) != count:
            raise source.error(
                InvalidValueError,
                f"{'an S' if kind is JointType.S else 'a U'} merges {count} revolute joints, "
                f"got {len(members)}: {', '.join(members)} of {label}",
                [*where, "joints"],
            )
        for i, name in enumerate(members):
            joint = chain_joint(name, [*where, "joints", i])
            if _MOVABLE.get(joint.type) is not JointType.R:
                raise source.error(
                    InvalidValueError,
                    f"joint {name!r} of {label} is {joint.type}: only revolute joints merge "
                    f"into a {kind}",
                    [*where, "joints", i],
                )
            if name in taken:
                raise source.error(
                    InvalidValueError,
                    f"joint {name!r} of {label} is already merged into {taken[name]!r}",
                    [*where, "joints", i],
                )
            taken[name] = entry["name"]
        first = movable.index(members[0])
        if list(members) != movable[first : first + count]:
            raise source.error(
                InvalidValueError,
                f"joints {', '.join(members)} of {label} are not consecutive along the chain, "
                f"listed from base to tip (its moving joints: {_names(movable)})",
                [*where, "joints"],
            )
        merges.append(
            _Merge(entry["name"], kind, members, bool(entry.get("actuated", False)), where)
        )
    return merges


def _merged_joint(
    source: _Source,
    merge: _Merge,
    lines: dict[str, tuple[FloatArray, FloatArray]],
    extent: float,
    label: str,
) -> Joint:
    """The U or S joint of a merge whose revolute axes meet in one point."""
    points = np.array([lines[name][0] for name in merge.members])
    axes = np.array([lines[name][1] for name in merge.members])
    members = ", ".join(repr(name) for name in merge.members)
    if merge.type is JointType.U:
        degenerate = float(np.linalg.norm(np.cross(axes[0], axes[1]))) < _PARALLEL_TOL
        shape, article = "are parallel", "a U"
    else:
        degenerate = abs(float(np.linalg.det(axes))) < _PARALLEL_TOL
        shape, article = "have coplanar directions", "an S"
    if degenerate:
        raise source.error(
            InvalidValueError,
            f"the axes of joints {members} of {label} {shape} at the reference: they do "
            f"not make {article}",
            merge.path,
        )
    centre, miss = _meeting_point(points, axes)
    tolerance = CONCURRENCY_TOL * (extent or 1.0)
    if miss > tolerance:
        units = source.data.get("units", "m")
        if merge.type is JointType.U:
            normal = np.cross(axes[0], axes[1])
            gap = abs(float((points[1] - points[0]) @ normal)) / float(np.linalg.norm(normal))
            how = f"they are {gap:.3g} {units} apart"
        else:
            how = f"one passes {miss:.3g} {units} from the point nearest to all three"
        raise source.error(
            InvalidValueError,
            f"the axes of joints {members} of {label} do not meet in one point: {how} "
            f"(tolerance {tolerance:.3g} {units} from a common point)",
            merge.path,
        )
    return Joint(
        name=merge.name,
        type=merge.type,
        point=centre,
        axes=axes if merge.type is JointType.U else np.zeros((0, 3)),
        actuated=merge.actuated,
        line=source.line(merge.path),
    )
