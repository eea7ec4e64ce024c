"""A URDF with a loop sidecar (Gepetto's example-parallel-robots, arXiv 2504.04767).

:func:`find_sidecar` finds the sidecar beside a URDF (``robot.yaml``, ``<stem>.yaml``
or the one YAML file with a ``closed_loop`` key); :func:`_read_urdf` reads the URDF
(:mod:`gcasing.model.loop_urdf`) with its sidecar: ``closed_loop`` (pairs of frame
names), ``type`` (:data:`gcasing.model.loop_parts.LOOP_KINDS`), ``name_mot`` (the
actuated joints), optional ``joint_name`` / ``joint_type`` (a revolute standing in for
a ball, a universal joint or a rigid link: :data:`JOINT_TYPES`, rebuilt by
:func:`_retyped`); without a sidecar, the closing frames. Every loop joins two bodies
(:func:`check_loop_ends`).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from gcasing.errors import BrokenReferenceError, DescriptionError, InvalidValueError
from gcasing.io import inputs, yaml_reader
from gcasing.model.loop_actuation import _check_actuated
from gcasing.model.loop_parts import LOOP_ALIASES, LOOP_KINDS, MAX_LOOPS, FilePrecision, Loop
from gcasing.model.loop_urdf import (
    _build_urdf,
    _no_loops,
    _transmission_joints,
    closing_loops,
    mimic_couplings,
)
from gcasing.model.loops import LoopModel, _suggest
from gcasing.model.precision import precision_of

__all__ = ["check_loop_ends", "find_sidecar"]


_SIDECAR_KEYS = ("closed_loop", "type", "name_mot", "joint_name", "joint_type")


_SIDECAR_KEY = re.compile(r"^closed_loop\s*:", re.MULTILINE)
_MAX_DIRECTORY_ENTRIES = 1024  # entries of a URDF's folder looked at for its sidecar
_MAX_SIDECAR_BYTES = 1024**2


def find_sidecar(path: Path) -> Path | None:
    """The loop sidecar of the URDF ``path``: ``robot.yaml`` beside it, else
    ``<stem>.yaml``, else the one YAML file (``.yaml``, ``.yml``) of its folder with a
    top-level ``closed_loop:`` key (Gepetto's loader takes the sidecar's name from its
    robot list, e.g. ``true_talos_2_legs``: ``talos_full_v2.urdf`` + ``robot.yaml``);
    ``None`` when there is none. Several such YAML files are a one-line error. Each is
    a file of the URDF's folder tree (:func:`gcasing.io.inputs.referenced`): a link leading
    out of it, a FIFO or a device named like a sidecar is refused."""
    for candidate in (path.with_name("robot.yaml"), path.with_suffix(".yaml")):
        if os.path.lexists(candidate):
            inputs.referenced(candidate.name, file=path, key="loop sidecar", what="sidecar")
        if candidate.is_file():
            return candidate
    found: list[Path] = []
    try:
        with os.scandir(path.parent) as entries:
            for k, entry in enumerate(entries):
                if k >= _MAX_DIRECTORY_ENTRIES:
                    break
                name = entry.name
                if not name.lower().endswith((".yaml", ".yml")) or not entry.is_file():
                    continue
                try:
                    inputs.referenced(name, file=path, key="loop sidecar")
                except DescriptionError:  # a link out of the folder: not its sidecar
                    continue
                if entry.stat().st_size > _MAX_SIDECAR_BYTES:
                    continue
                try:
                    text = inputs.read_text(entry.path, limit=_MAX_SIDECAR_BYTES, what="YAML file")
                except DescriptionError:  # not UTF-8, unreadable: not a sidecar
                    continue
                if _SIDECAR_KEY.search(text):
                    found.append(Path(entry.path))
    except OSError:
        return None
    if len(found) > 1:
        names = ", ".join(sorted(p.name for p in found))
        raise DescriptionError(
            f"several loop sidecars beside it ({names}): give one with --loops FILE",
            file=str(path),
        )
    return found[0] if found else None


def _read_urdf(path: Path, text: str, sidecar: Path | None) -> LoopModel:
    model, root = _build_urdf(path, text)
    precision = precision_of(root)
    if sidecar is None:
        return _read_closing(path, model, root, precision)
    raw, loops = _sidecar_loops(path, model, sidecar)
    where = str(sidecar)
    motors = raw.get("name_mot", [])
    if not isinstance(motors, list) or not all(isinstance(n, str) for n in motors):
        raise InvalidValueError(
            f"a list of joint names, got {motors!r}", file=where, element="name_mot"
        )
    model, warnings = _retyped(model, raw, path, where)
    check_loop_ends(model, loops, where)
    result = LoopModel(
        str(path),
        model,
        tuple(loops),
        tuple(motors),
        "urdf+sidecar",
        where,
        warnings=warnings,
        couplings=mimic_couplings(path, root, model),
        precision=precision,
    )
    _check_actuated(result, where, "name_mot")
    return result


def _read_closing(
    path: Path, model: Any, root: ET.Element, precision: FilePrecision | None
) -> LoopModel:
    """A URDF without a sidecar: its loops are its ``closing_*`` frames
    (:func:`gcasing.model.loop_urdf.closing_loops`), its actuated joints the
    ``<transmission>`` joints."""
    loops = closing_loops(model, path)
    if not loops:
        raise DescriptionError(_no_loops(path, model), file=str(path))
    if len(loops) > MAX_LOOPS:
        raise DescriptionError(f"{len(loops)} loops: at most {MAX_LOOPS}", file=str(path))
    motors = _transmission_joints(root)
    check_loop_ends(model, loops, str(path))
    result = LoopModel(
        str(path),
        model,
        tuple(loops),
        tuple(motors),
        "urdf+closing",
        couplings=mimic_couplings(path, root, model),
        precision=precision,
    )
    _check_actuated(result, str(path), "<transmission>")
    return result


def _sidecar_loops(path: Path, model: Any, sidecar: Path) -> tuple[dict[str, Any], list[Loop]]:
    """The sidecar's mapping, checked, and its loops (``closed_loop`` pairs of frames of
    ``model``, ``type`` one of :data:`gcasing.model.loop_parts.LOOP_KINDS` per loop)."""
    raw = yaml_reader.load(inputs.read_text(sidecar, what="loop sidecar"), str(sidecar))
    where = str(sidecar)
    if not isinstance(raw, dict):
        raise InvalidValueError(
            f"a loop sidecar is a mapping ({', '.join(_SIDECAR_KEYS)}), got {type(raw).__name__}",
            file=where,
        )
    for key in raw:
        if key not in _SIDECAR_KEYS:
            raise DescriptionError(
                f"unknown key {key!r}{_suggest(str(key), _SIDECAR_KEYS)} "
                f"(keys: {', '.join(_SIDECAR_KEYS)})",
                file=where,
            )
    pairs = raw.get("closed_loop")
    if not isinstance(pairs, list) or not pairs:
        raise InvalidValueError(
            f"a non-empty list of [frame, frame] pairs, got {pairs!r}",
            file=where,
            element="closed_loop",
        )
    if len(pairs) > MAX_LOOPS:
        raise InvalidValueError(
            f"{len(pairs)} loops: at most {MAX_LOOPS}", file=where, element="closed_loop"
        )
    names = ", ".join([*LOOP_KINDS, *LOOP_ALIASES])
    kinds = raw.get("type", ["6d"] * len(pairs))
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise InvalidValueError(
            f"one of {names} per loop ({len(pairs)} loops), got {kinds!r}",
            file=where,
            element="type",
        )
    frames = [str(f.name) for f in model.frames]
    loops = []
    for k, (pair, kind) in enumerate(zip(pairs, kinds, strict=True), start=1):
        element = f"closed_loop[{k}]"
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not all(isinstance(n, str) for n in pair)
        ):
            raise InvalidValueError(
                f"expected [frame, frame], got {pair!r}", file=where, element=element
            )
        # Upstream reads '3D' and '3d' as a point loop (any other value as 6D).
        kind = kind.lower() if isinstance(kind, str) else kind
        kind = LOOP_ALIASES.get(kind, kind) if isinstance(kind, str) else kind
        if kind not in LOOP_KINDS:
            raise InvalidValueError(
                f"expected one of {names}, got {kind!r} (in any case)",
                file=where,
                element=f"type[{k}]",
            )
        for name in pair:
            if not model.existFrame(name):
                raise BrokenReferenceError(
                    f"no frame {name!r} in {path.name}{_suggest(name, frames)}",
                    file=where,
                    element=element,
                )
        loops.append(Loop(f"loop{k}", str(kind), pair[0], pair[1]))
    return raw, loops


def check_loop_ends(model: Any, loops: Sequence[Loop], where: str) -> None:
    """Each loop joins two frames on two bodies: a loop of a frame to itself, or of two
    frames on one body (one Pinocchio joint: links welded by fixed joints are one
    body), constrains nothing and is refused."""
    for k, loop in enumerate(loops, start=1):
        element = f"loop {k} ({loop.name})"
        if loop.frame_a == loop.frame_b:
            raise InvalidValueError(
                f"joins frame {loop.frame_a!r} to itself: a loop joins two bodies",
                file=where,
                element=element,
            )
        ja = int(model.frames[int(model.getFrameId(loop.frame_a))].parentJoint)
        jb = int(model.frames[int(model.getFrameId(loop.frame_b))].parentJoint)
        if ja == jb:
            raise InvalidValueError(
                f"frames {loop.frame_a!r} and {loop.frame_b!r} are on one body (joint "
                f"{str(model.names[ja])!r}): a loop joins two bodies",
                file=where,
                element=element,
            )


UJOINT_TYPES = tuple(f"UJOINT_{a}{b}" for a in "XYZ" for b in "XYZ" if a != b)
"""``UJOINT_AB``: a universal joint, a revolute about the joint frame's ``A`` axis then
one about the (moved) ``B`` axis (Gepetto's loader reads the last two letters:
``loader_tools.py``, ``ujoints_type[joint_type[-2]]`` then ``[-1]``)."""

JOINT_TYPES = ("SPHERICAL", "CARDAN", "FIXED", *UJOINT_TYPES)
"""What a sidecar's ``joint_type`` may make of a joint named in ``joint_name`` (the
convention of Gepetto's example-parallel-robots loader: a URDF has no ball or
universal joint, so a revolute stands in for one). ``CARDAN`` is the loader's older
name of ``UJOINT_XY`` (commit c725d36, replaced by ``UJOINT_*`` in 751f2b8)."""


def _retyped(
    model: Any, raw: Mapping[str, Any], path: Path, where: str
) -> tuple[Any, tuple[str, ...]]:
    """The model with the sidecar's ``joint_name`` joints turned into ``joint_type``, and
    the warnings: ``SPHERICAL`` a ball at the joint's placement; ``UJOINT_AB`` (and
    ``CARDAN`` = ``UJOINT_XY``) two revolutes, about the joint frame's ``A`` axis then
    ``B`` (named ``NAME_A``, ``NAME_B``, with a joint frame each; the child body and
    frames follow ``NAME_B``); ``FIXED`` locked at its neutral value. Every frame keeps
    its name and placement. A named joint the URDF lacks is a warning naming the
    nearest joint (Gepetto's loader ignores it)."""
    retype, warnings = _retypes(model, raw, path, where)
    if not retype:
        return model, tuple(warnings)
    return _rebuilt(model, retype), tuple(warnings)


def _retypes(
    model: Any, raw: Mapping[str, Any], path: Path, where: str
) -> tuple[dict[str, str], list[str]]:
    """The sidecar's ``joint_name`` / ``joint_type`` lists, checked: each named joint of
    the model and its new type (``CARDAN`` read as ``UJOINT_XY``), and a warning for each
    named joint the URDF lacks."""
    names = raw.get("joint_name", [])
    types = raw.get("joint_type", [])
    for key, value in (("joint_name", names), ("joint_type", types)):
        if not isinstance(value, list) or not all(isinstance(n, str) for n in value):
            raise InvalidValueError(f"a list of names, got {value!r}", file=where, element=key)
    if len(names) != len(types):
        raise InvalidValueError(
            f"one type per joint of joint_name ({len(names)} joints), got {len(types)}",
            file=where,
            element="joint_type",
        )
    joints = [str(n) for n in model.names]
    retype: dict[str, str] = {}
    warnings: list[str] = []
    for k, (name, kind) in enumerate(zip(names, types, strict=True), start=1):
        if kind.upper() not in JOINT_TYPES:
            raise InvalidValueError(
                f"expected one of {', '.join(JOINT_TYPES)}, got {kind!r}",
                file=where,
                element=f"joint_type[{k}]",
            )
        if name not in joints[1:]:
            warnings.append(
                f"{where}: joint_name[{k}]: no joint {name!r} in {path.name}"
                f"{_suggest(name, joints[1:])}: ignored, as Gepetto's loader does"
            )
            continue
        if name in retype:
            raise InvalidValueError(
                f"joint {name!r} is named twice", file=where, element=f"joint_name[{k}]"
            )
        upper = kind.upper()
        retype[name] = "UJOINT_XY" if upper == "CARDAN" else upper
        if name in raw.get("name_mot", []):
            raise InvalidValueError(
                f"joint {name!r} is actuated (name_mot): it cannot be made {upper}",
                file=where,
                element=f"joint_type[{k}]",
            )
    return retype, warnings


def _rebuilt(model: Any, retype: Mapping[str, str]) -> Any:
    """The Pinocchio model rebuilt joint by joint with the joints of ``retype`` turned
    into their new types (:func:`_retyped`), every frame kept."""
    import pinocchio as pin

    joints = [str(n) for n in model.names]
    axes = {"X": pin.JointModelRX, "Y": pin.JointModelRY, "Z": pin.JointModelRZ}
    new = pin.Model()
    new.name = model.name
    ends: dict[int, int] = {0: 0}  # old joint id -> the new joint its body hangs on
    fixed: list[str] = []
    split: list[tuple[str, int]] = []  # (name, new joint id) of each universal joint's halves
    for j in range(1, model.njoints):
        name, parent = joints[j], ends[int(model.parents[j])]
        placement, joint = model.jointPlacements[j], model.joints[j]
        kind = retype.get(name)
        if kind == "SPHERICAL":
            joint = pin.JointModelSpherical()
        elif kind is not None and kind.startswith("UJOINT_"):
            first, second = kind[-2], kind[-1]
            parent = new.addJoint(parent, axes[first](), placement, f"{name}_{first}")
            split.append((f"{name}_{first}", parent))
            joint, placement, name = axes[second](), pin.SE3.Identity(), f"{name}_{second}"
        elif kind == "FIXED":
            fixed.append(name)
        if kind is None:  # kept as it is: with its URDF limits (joint ranges are checked)
            q, v = (
                slice(joint.idx_q, joint.idx_q + joint.nq),
                slice(joint.idx_v, joint.idx_v + joint.nv),
            )
            ends[j] = new.addJoint(
                parent,
                joint,
                placement,
                name,
                model.effortLimit[v],
                model.velocityLimit[v],
                model.lowerPositionLimit[q],
                model.upperPositionLimit[q],
            )
        else:
            ends[j] = new.addJoint(parent, joint, placement, name)
        if kind is not None and kind.startswith("UJOINT_"):
            split.append((name, ends[j]))
        new.appendBodyToJoint(ends[j], model.inertias[j], pin.SE3.Identity())
    for frame in list(model.frames)[1:]:  # the universe frame is already there
        parent_frame = str(model.frames[int(frame.parentFrame)].name)
        new.addFrame(
            pin.Frame(
                str(frame.name),
                ends[int(frame.parentJoint)],
                int(new.getFrameId(parent_frame)) if new.existFrame(parent_frame) else 0,
                frame.placement,
                frame.type,
                frame.inertia,
            ),
            False,
        )
    for name, jid in split:  # as Gepetto's loader: a joint frame for each half
        if not new.existFrame(name):
            new.addFrame(pin.Frame(name, jid, 0, pin.SE3.Identity(), pin.FrameType.JOINT), False)
    if fixed:
        ids = [int(new.getJointId(n)) for n in fixed]
        new = pin.buildReducedModel(new, ids, pin.neutral(new))
    return new
