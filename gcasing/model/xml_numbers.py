"""The numbers of a closed-loop XML file, checked before Pinocchio or MuJoCo reads them.

:func:`_check_numbers` reads every numeric attribute a spec names (the URDF's,
:data:`_URDF_NUMBERS`, beyond the joints' that :mod:`gcasing.model.urdf_tree` checks;
the MJCF's, :data:`_MJCF_NUMBERS`) as finite decimal numbers of bounded magnitude, so
that ``nan`` or ``1e308`` is a one-line error naming the element, not a placement
carried through every computation.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

from gcasing.errors import DescriptionError
from gcasing.io import inputs

# Numeric attributes Pinocchio reads that gcasing.model.urdf's checks (joints only) leave out:
# (element tag, attributes). Each word must be a finite decimal number.
_URDF_NUMBERS: dict[str, tuple[str, ...]] = {
    "origin": ("xyz", "rpy"),
    "axis": ("xyz",),
    "mass": ("value",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "limit": ("effort", "velocity"),
    "dynamics": ("damping", "friction"),
    "mimic": ("multiplier", "offset"),
}
_MJCF_NUMBERS: dict[str, tuple[str, ...]] = {
    tag: ("pos", "quat", "axisangle", "euler", "xyaxes", "zaxis", "mass", "diaginertia")
    for tag in ("body", "inertial", "site", "geom", "frame")
} | {
    "joint": ("pos", "axis", "range", "ref", "springref"),
    "connect": ("anchor",),
    "weld": ("relpose", "anchor", "torquescale"),
}


def _check_numbers(path: Path, root: ET.Element, spec: Mapping[str, tuple[str, ...]]) -> None:
    """Every numeric attribute of ``spec`` under ``root`` is made of finite decimal
    numbers of magnitude at most :data:`gcasing.io.inputs.MAX_MAGNITUDE` (Pinocchio would
    read ``nan`` or ``1e308`` and carry it into every placement)."""
    for element in root.iter():
        for attribute in spec.get(str(element.tag), ()):
            text = element.get(attribute)
            if text is None:
                continue
            owner = element.get("name")
            what = f"<{element.tag}{f' name={owner!r}' if owner else ''} {attribute}>"
            for word in text.split():
                try:
                    inputs.number(word, what)
                except ValueError as exc:
                    raise DescriptionError(
                        f"has an unusable number: {exc}", file=str(path)
                    ) from None
