"""Closed-loop files as the ecosystem writes them, read into one
:class:`~gcasing.model.loops.LoopModel`.

Input forms, read unchanged:

- a URDF tree with a loop sidecar beside it (``robot.yaml``, ``<stem>.yaml`` or the one
  YAML file with a ``closed_loop`` key: :func:`gcasing.model.sidecar.find_sidecar`;
  Gepetto's example-parallel-robots / toolbox-parallel-robots, arXiv 2504.04767):
  ``closed_loop`` (pairs of frame names), ``type`` (``3d``: the two frames' origins
  coincide; ``6d``: the two frames coincide, in any case; gcasing's additions
  ``5d``/``revolute``, ``cylindrical``, ``planar`` about the frames' z axes:
  :data:`gcasing.model.loop_parts.LOOP_KINDS`), ``name_mot`` (the actuated joints),
  optional ``joint_name``/``joint_type`` (a revolute standing in for a ball, a
  universal joint or a rigid link: :data:`gcasing.model.sidecar.JOINT_TYPES`);
- a URDF tree without a sidecar whose frames follow onshape-to-robot's
  ``closing_NAME_1`` / ``closing_NAME_2`` convention
  (:func:`gcasing.model.loop_urdf.closing_loops`; actuated joints: its
  ``<transmission>`` joints, else none declared);
- an MJCF file, compiled by MuJoCo and rebuilt as a Pinocchio model
  (:mod:`gcasing.model.mjcf`): ``connect`` and ``weld`` equalities are loops, ``joint``
  and ``tendon`` equalities couplings (:class:`~gcasing.model.loop_parts.Coupling`),
  actuators as MuJoCo counts them (:class:`~gcasing.model.loop_parts.Actuator`: a
  joint, or a fixed tendon's combination of joints).

:func:`read_loop_model` reads a file by its suffix: a URDF through
:mod:`gcasing.model.loop_urdf` (Pinocchio's model of the checked tree, its closing
frames and mimic joints) and :mod:`gcasing.model.sidecar` (the loop sidecar), an MJCF
file through :mod:`gcasing.model.mjcf`.
"""

from __future__ import annotations

from pathlib import Path

from gcasing.errors import DescriptionError
from gcasing.io import inputs
from gcasing.model.loop_actuation import _check_actuated
from gcasing.model.loops import LoopModel
from gcasing.model.sidecar import _read_urdf, find_sidecar

__all__ = ["read_loop_model"]


def read_loop_model(path: str | Path, loops_file: str | Path | None = None) -> LoopModel:
    """Read a closed-loop mechanism: ``.urdf`` (with ``loops_file``, else the sidecar
    :func:`find_sidecar` finds beside it, else the ``closing_*`` frames of the
    onshape-to-robot / PlaCo convention: :func:`closing_loops`) or ``.xml`` (MJCF); a
    ``.xacro`` file is refused."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".xacro":
        raise DescriptionError(
            f"a xacro file: expand it first (xacro {path.name} > {path.stem}.urdf) and check "
            "the URDF",
            file=str(path),
        )
    text = inputs.read_text(path, what="robot file")
    if suffix == ".xml":
        if loops_file is not None:
            raise DescriptionError(
                "--loops is for a URDF; an MJCF file holds its loops (<equality>)", file=str(path)
            )
        return _read_mjcf(path, text)
    if suffix != ".urdf":
        raise DescriptionError(
            f"{path.suffix or 'no suffix'}: not a closed-loop file (.urdf or .xml)", file=str(path)
        )
    sidecar = Path(loops_file) if loops_file is not None else find_sidecar(path)
    return _read_urdf(path, text, sidecar)


def _read_mjcf(path: Path, text: str) -> LoopModel:
    """An MJCF file compiled by MuJoCo and rebuilt as a :class:`LoopModel`
    (:func:`gcasing.model.mjcf.read_mjcf`)."""
    from gcasing.model.mjcf import read_mjcf

    result = read_mjcf(path, text)
    _check_actuated(result, str(path), "<actuator>")
    return result
