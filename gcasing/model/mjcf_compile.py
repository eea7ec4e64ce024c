"""MJCF files compiled by MuJoCo: includes expanded, the XML checked, mesh assets dropped.

:func:`expand_includes` expands a file's ``<include>`` elements, read only from inside
its folder (at most :data:`MAX_INCLUDES` files, :data:`MAX_INCLUDE_DEPTH` deep, no
cycle); :func:`_check_xml` counts bodies and joints in the XML (at most
:data:`MAX_BODIES` and :data:`MAX_JOINTS`, ``<replicate>`` counts multiplied), checks
its numbers and refuses what is not read (``<attach>``); :func:`compile_mjcf` compiles
it with ``mujoco.MjSpec`` after dropping the assets that read a file (meshes, height
fields, textures, skins: each such geom becomes a 1 mm sphere) and MuJoCo's SDF
plugins, the inertias bounded below by :data:`MIN_INERTIA`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcasing.errors import DescriptionError
from gcasing.io import inputs
from gcasing.model.loop_parts import MAX_LOOPS
from gcasing.model.xml_numbers import _MJCF_NUMBERS, _check_numbers

__all__ = ["MAX_BODIES", "MAX_JOINTS", "compile_mjcf"]


MAX_BODIES = 1024
"""At most this many ``<body>`` elements in an MJCF file (counted in the XML before
compiling, ``<replicate>`` counts multiplied)."""

MAX_JOINTS = 256
"""At most this many joints in an MJCF file (``<joint>`` and ``<freejoint>`` of the
bodies, counted as :data:`MAX_BODIES`): the verdict's dense linear algebra grows with
the cube of the joints (a 300-joint chain used to take gigabytes)."""

MIN_INERTIA = 1e-12
"""The lower bound (kg m², MuJoCo's ``compiler boundinertia``) on each body's principal
inertias when the file's own bound is lower: a 1 mm sphere of density 1000 has about
``1.7e-12``, so the bound changes the inertia of nothing but degenerate bodies."""


_REFUSED = {
    "attach": "<attach> is not read: merge the attached model first",
}

MAX_INCLUDES = 64
"""At most this many ``<include>`` elements read for one MJCF file (Menagerie's
MS-Human-700 has 22), nested at most :data:`MAX_INCLUDE_DEPTH` deep, and at most
``gcasing.io.inputs.MAX_FILE_BYTES`` of text in all."""

MAX_INCLUDE_DEPTH = 8


def _count(element: ET.Element, multiplier: int = 1) -> Iterator[tuple[str, int]]:
    """(tag, count) of the bodies and joints below ``element``, ``<replicate>`` counts
    multiplied."""
    for child in element:
        factor = multiplier
        if child.tag == "replicate":
            try:
                factor *= max(1, int(str(child.get("count", "1")).strip()))
            except ValueError:
                factor *= 1
        if child.tag in ("body", "joint", "freejoint"):
            yield str(child.tag), multiplier
        yield from _count(child, min(factor, 10**9))


def _parse(path: Path, text: str) -> ET.Element:
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"is not valid XML ({exc})", file=str(path)) from None


@dataclass
class _Includes:
    """The state of one expansion: the model file's folder (every included file is in
    its tree), the files read and the bytes read so far."""

    top: Path
    count: int = 0
    size: int = 0


def _included(including: Path, element: ET.Element, state: _Includes) -> Path:
    """The file an ``<include file=...>`` of ``including`` names: a relative path,
    resolved from the including file's folder (as MuJoCo resolves it), inside the model
    file's folder tree once links are followed, a regular file
    (:func:`gcasing.io.inputs.referenced`, the one resolver of paths written in files);
    anything else is a one-line error naming the including file and the element."""
    from gcasing.io import inputs

    name = str(element.get("file", ""))
    what = f"<include file={name!r}>"
    if not name.strip():
        raise DescriptionError(f"{what}: no file named", file=str(including))
    if ":" in name:  # a drive or a URL: not a path relative to the model's folder
        raise DescriptionError(
            f"{what}: an absolute path is not read (only a path relative to the model "
            "file's folder)",
            file=str(including),
        )
    return inputs.referenced(
        name, file=including, key="<include file>", what="MJCF file", tree=state.top
    )


def _expand(path: Path, root: ET.Element, state: _Includes, stack: tuple[Path, ...]) -> None:
    """Replace each ``<include>`` below ``root`` (of the file ``path``) by the children of
    the included file's ``<mujoco>`` root, recursively (:func:`expand_includes`)."""
    for parent in list(root.iter()):
        for index, child in reversed(list(enumerate(parent))):
            if child.tag != "include":
                continue
            target = _included(path, child, state)
            what = f"<include file={child.get('file')!r}>"
            if target in stack:
                raise DescriptionError(f"{what}: includes itself (a cycle)", file=str(path))
            if len(stack) > MAX_INCLUDE_DEPTH:
                raise DescriptionError(
                    f"{what}: includes nested deeper than {MAX_INCLUDE_DEPTH} "
                    "(gcasing.model.mjcf_compile.MAX_INCLUDE_DEPTH)",
                    file=str(path),
                )
            state.count += 1
            if state.count > MAX_INCLUDES:
                raise DescriptionError(
                    f"{what}: more than {MAX_INCLUDES} includes "
                    "(gcasing.model.mjcf_compile.MAX_INCLUDES)",
                    file=str(path),
                )
            try:
                text = inputs.read_text(target, what="included MJCF file")
            except DescriptionError as exc:
                raise DescriptionError(f"{what}: {exc.problem}", file=str(path)) from None
            state.size += len(text)
            if state.size > inputs.MAX_FILE_BYTES:
                raise DescriptionError(
                    f"{what}: the included files exceed "
                    f"{inputs.MAX_FILE_BYTES // 1024**2} MiB in all",
                    file=str(path),
                )
            included = _parse(target, text)
            if included.tag != "mujoco":
                raise DescriptionError(
                    f"is not MJCF: its root element is <{included.tag}>, not <mujoco> "
                    f"(included by {path.name})",
                    file=str(target),
                )
            _expand(target, included, state, (*stack, target))
            parent.remove(child)
            for k, grandchild in enumerate(list(included)):
                parent.insert(index + k, grandchild)


def expand_includes(path: Path, text: str) -> ET.Element:
    """The root of the MJCF ``text`` (of the file ``path``) with every ``<include
    file=...>`` replaced by the children of the included file's ``<mujoco>`` root, as
    MuJoCo does (the file named relative to the including file's folder). Only files
    inside ``path``'s folder tree are read (a relative path without an escaping
    ``..``, and no link leading out), each through ``gcasing.io.inputs.read_text``; at
    most :data:`MAX_INCLUDES` files, :data:`MAX_INCLUDE_DEPTH` deep, no cycle."""
    root = _parse(path, text)
    if root.find(".//include") is None:
        return root
    top = path.resolve().parent
    _expand(path, root, _Includes(top), (path.resolve(),))
    return root


def _check_xml(path: Path, root: ET.Element) -> None:
    """The refusals and bounds of :func:`read_mjcf` on the XML, before MuJoCo reads it."""
    if root.tag != "mujoco":
        raise DescriptionError(
            f"is not MJCF: its root element is <{root.tag}>, not <mujoco>", file=str(path)
        )
    for tag, message in _REFUSED.items():
        if root.find(f".//{tag}") is not None:
            raise DescriptionError(message, file=str(path))
    for asset in root.iter("model"):
        raise DescriptionError(
            f"<asset><model> {asset.get('name', '')!r} is not read: merge the model first",
            file=str(path),
        )
    bodies = joints = 0
    for world in root.iter("worldbody"):
        for tag, n in _count(world):
            if tag == "body":
                bodies += n
            else:
                joints += n
    if bodies > MAX_BODIES:
        raise DescriptionError(
            f"{bodies} bodies: at most {MAX_BODIES} (gcasing.model.mjcf_compile.MAX_BODIES)",
            file=str(path),
        )
    if joints > MAX_JOINTS:
        raise DescriptionError(
            f"{joints} joints: at most {MAX_JOINTS} (gcasing.model.mjcf_compile.MAX_JOINTS)",
            file=str(path),
        )
    _check_numbers(path, root, _MJCF_NUMBERS)
    equality = root.findall("equality/*")
    if len(equality) > MAX_LOOPS:
        raise DescriptionError(
            f"<equality> holds {len(equality)} constraints: at most {MAX_LOOPS} loops",
            file=str(path),
        )


def _one_line(exc: BaseException) -> str:
    return "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())


def compile_mjcf(path: Path, text: str) -> Any:
    """The ``mujoco.MjModel`` of the MJCF ``text`` (read from ``path``), compiled by
    MuJoCo without reading any other file but its includes (:func:`expand_includes`):
    mesh, height-field and SDF geoms become 1 mm spheres and the mesh, height-field,
    texture and skin assets are removed before compiling. A MuJoCo error is one
    :class:`DescriptionError` line."""
    return _compile_root(path, expand_includes(path, text))


_SDF_PLUGIN = "mujoco.sdf."


def _drop_sdf_plugins(root: ET.Element) -> None:
    """Remove the signed-distance-field plugins (``<extension><plugin
    plugin="mujoco.sdf.…">``, which MuJoCo loads from a library at parse time, and each
    geom's or mesh's ``<plugin>`` using one): their geoms become small spheres like the
    mesh geoms (:func:`_compile_root`), and no other plugin is touched (an actuator's
    plugin is an actuator)."""
    instances: set[str] = set()
    for extension in root.iter("extension"):
        for plugin in list(extension.findall("plugin")):
            if str(plugin.get("plugin", "")).startswith(_SDF_PLUGIN):
                instances |= {str(i.get("name")) for i in plugin.iter("instance")}
                extension.remove(plugin)
    for parent in root.iter():
        if parent.tag not in ("geom", "mesh"):
            continue
        for child in list(parent.findall("plugin")):
            if child.get("instance") in instances or str(child.get("plugin", "")).startswith(
                _SDF_PLUGIN
            ):
                parent.remove(child)


_FILE_ASSETS = ("mesh", "hfield", "texture", "skin")  # the assets that read a file


def _drop_file_assets(root: ET.Element) -> None:
    """Remove the assets that read a file (meshes, height fields, textures, skins) from
    the document before MuJoCo parses it: deleting them from the spec afterwards costs a
    search of the whole spec per asset (2.8 s for MS-Human-700's 190 meshes)."""
    for parent in root.iter():
        if parent.tag in ("asset", "deformable"):
            for child in [c for c in parent if c.tag in _FILE_ASSETS]:
                parent.remove(child)


def _compile_root(path: Path, root: ET.Element) -> Any:
    """:func:`compile_mjcf` of the parsed document ``root``, its includes expanded (its
    SDF plugins and file assets removed in place: :func:`_drop_sdf_plugins`,
    :func:`_drop_file_assets`)."""
    import mujoco

    _check_xml(path, root)
    _drop_sdf_plugins(root)
    _drop_file_assets(root)
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
        shapes = (
            mujoco.mjtGeom.mjGEOM_MESH,
            mujoco.mjtGeom.mjGEOM_HFIELD,
            mujoco.mjtGeom.mjGEOM_SDF,
        )
        for geom in spec.geoms:
            # A geom naming a mesh or a height field takes its shape from it, whatever
            # its type says (a default class may give the type, or none).
            if geom.type in shapes or geom.meshname or geom.hfieldname:
                geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
                geom.size = np.array([1e-3, 0.0, 0.0])
                geom.meshname = ""
                geom.hfieldname = ""
                geom.plugin.active = False
        for material in spec.materials:
            material.textures = [""] * len(material.textures)
        # Small spheres in place of meshes can leave a light body (a fly's head: three
        # co-located spheres, centimetre units) with an inertia MuJoCo rejects as
        # degenerate; a lower bound on the principal inertias keeps it compilable and
        # changes no mass (only a mass of zero or not matters here: idle motions).
        spec.compiler.boundinertia = max(float(spec.compiler.boundinertia), MIN_INERTIA)
        return spec.compile()
    except (ValueError, RuntimeError) as exc:
        raise DescriptionError(
            f"MuJoCo cannot compile it: {_one_line(exc)}", file=str(path)
        ) from None
