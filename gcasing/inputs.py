"""Reading input files safely: the one place robot, design and pose files are read.

Every file gcasing reads is read by :func:`read_text`, at most a documented size
(``MAX_FILE_BYTES`` for robot and design files, ``MAX_POSE_FILE_BYTES`` for pose
files), as UTF-8 text; ``/dev/zero`` or a directory is a one-line error, not an
exhausted memory or an exception's name. Every YAML file (robot descriptions,
design files, ``--poses`` YAML) goes through :func:`compose`, which gives what users
expect and keeps a hostile file bounded:

- scalars as YAML 1.2's core schema reads them: ``3e-1``, ``1E+3`` and ``.5e2`` are
  floats (PyYAML follows YAML 1.1, which reads them as strings); ``0_3``, ``1:30`` and
  ``010`` are not the numbers 3, 90 and 8, and ``yes``, ``no``, ``on``, ``off`` are
  words, not booleans (only ``true`` and ``false`` are);
- a key given twice in one mapping is an error (PyYAML silently keeps the last);
- a document holds at most ``MAX_NODES`` nodes: counted on the parse events before
  the node graph is built (8 MiB of numbers fails in seconds, not after 1.5 GB), then
  with aliases counted each time they are used, so a "billion laughs" file fails at
  once;
- nesting deeper than ``MAX_DEPTH`` is an error, not a RecursionError.

Each problem raises a one-line :class:`~gcasing.errors.DescriptionError` naming the
file and line.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import yaml

from gcasing.errors import DescriptionError
from gcasing.outputs import note_input

__all__ = [
    "LOOP_SUFFIXES",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_LINE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_NODES",
    "MAX_POSE_FILE_BYTES",
    "compose",
    "construct",
    "load",
    "number",
    "read_lines",
    "read_text",
]

LOOP_SUFFIXES = (".urdf", ".xml", ".xacro")
"""File suffixes read as closed-loop mechanisms (URDF + sidecar, MJCF, xacro refused)
by :mod:`gcasing.loops`; here so that telling a file's kind imports nothing more."""

MAX_FILE_BYTES = 8 * 1024**2
"""The largest robot or design file read (8 MiB; the largest in ``robots/`` is 10 kB)."""

MAX_POSE_FILE_BYTES = 256 * 1024**2
"""The largest pose file read (256 MiB: about ten million poses of CSV)."""

MAX_LINE_BYTES = 1024**2
"""The longest line of a pose file read a line at a time (1 MiB; a pose is a few dozen bytes)."""

MAX_NODES = 1_000_000
"""The most YAML nodes a file may hold, each alias counted every time it is used."""

MAX_DEPTH = 100
"""The deepest nesting of mappings and sequences a file may have."""

MAX_MAGNITUDE = 1e9
"""The largest magnitude of any number gcasing reads (a coordinate, a length, a pose
value), in the file's units: far beyond any robot, and small enough that products of
a few of them cannot overflow (1e308 would, in a determinant or an SVD)."""

# A decimal number as people type one: no underscores (Python's float() reads 0_3 as
# 3), no hexadecimal, no words (nan, inf, infinity).
_DECIMAL = re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")

# YAML 1.2's core schema (yaml.org/spec/1.2.2, section 10.3.2), in place of PyYAML's
# YAML 1.1 resolvers for booleans, integers and floats: no underscores, no sexagesimal
# numbers, no octal without 0o; yes/no/on/off and dates stay strings.
_CORE_12 = [
    ("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), "tTfF"),
    (
        "tag:yaml.org,2002:int",
        re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
        "-+0123456789",
    ),
    (
        "tag:yaml.org,2002:float",
        re.compile(
            r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
            r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
        ),
        "-+0123456789.",
    ),
]


def _open(path: Path, what: str) -> BinaryIO:
    """``path`` opened for reading bytes; a problem is a one-line :class:`DescriptionError`."""
    try:
        stream = path.open("rb")
        note_input(stream.fileno(), path)  # no output of the run may replace it
        return stream
    except FileNotFoundError:
        raise DescriptionError(f"no such {what}", file=str(path)) from None
    except IsADirectoryError:
        raise DescriptionError(f"is a directory, not a {what}", file=str(path)) from None
    except OSError as exc:
        raise DescriptionError(
            f"cannot read the {what} ({exc.strerror or exc})", file=str(path)
        ) from None


def _too_large(path: Path, limit: int, what: str) -> DescriptionError:
    return DescriptionError(
        f"larger than {limit // 1024**2} MiB: not a {what} gcasing reads", file=str(path)
    )


def read_text(path: str | Path, *, limit: int = MAX_FILE_BYTES, what: str = "file") -> str:
    """The text of ``path`` (UTF-8), read at most ``limit`` bytes; a problem is a
    one-line :class:`DescriptionError` naming the path."""
    path = Path(path)
    with _open(path, what) as stream:
        try:
            data = stream.read(limit + 1)
        except OSError as exc:
            raise DescriptionError(
                f"cannot read the {what} ({exc.strerror or exc})", file=str(path)
            ) from None
    if len(data) > limit:
        raise _too_large(path, limit, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DescriptionError(
            f"not UTF-8 text (byte {exc.start}): not a {what}", file=str(path)
        ) from None


_BOM = b"\xef\xbb\xbf"  # the UTF-8 byte order mark Excel's "CSV UTF-8" writes first


def read_lines(
    path: str | Path, *, limit: int = MAX_FILE_BYTES, what: str = "file"
) -> Iterator[str | DescriptionError]:
    """The lines of ``path`` (UTF-8, line ends kept), read one at a time as they are
    asked for: at most ``limit`` bytes in all and :data:`MAX_LINE_BYTES` a line, so
    memory stays bounded however large the file. One item per physical line, so item
    ``k`` is line ``k``; a leading UTF-8 byte order mark is dropped.

    A line that is not UTF-8 or longer than :data:`MAX_LINE_BYTES` is a one-line
    :class:`DescriptionError` naming the path and the line, given in the line's place
    (the reading goes on at the next line: a caller reports it and keeps the others);
    a problem with the whole file (it cannot be read, it is larger than ``limit``) is
    raised when reached."""
    path = Path(path)
    with _open(path, what) as stream:
        if os.fstat(stream.fileno()).st_size > limit:
            raise _too_large(path, limit, what)
        total = 0
        for line in itertools.count(1):
            raw = _read_line(stream, path, what, line)
            if not raw:
                return
            total += len(raw)
            if total > limit:
                raise _too_large(path, limit, what)
            if len(raw) > MAX_LINE_BYTES:
                yield DescriptionError(
                    f"a line longer than {MAX_LINE_BYTES // 1024} KiB: not a line of a {what}",
                    file=str(path),
                    line=line,
                )
                if not raw.endswith(b"\n"):  # the rest of the line, when the next is asked for
                    total += _skip_line(stream, path, what, line, limit - total)
                if total > limit:
                    raise _too_large(path, limit, what)
                continue
            yield _decoded(
                raw[len(_BOM) :] if line == 1 and raw.startswith(_BOM) else raw, path, line
            )


def _read_line(stream: BinaryIO, path: Path, what: str, line: int) -> bytes:
    """At most :data:`MAX_LINE_BYTES` + 1 bytes of ``stream``'s next line."""
    try:
        return stream.readline(MAX_LINE_BYTES + 1)
    except OSError as exc:
        raise DescriptionError(
            f"cannot read the {what} ({exc.strerror or exc})", file=str(path), line=line
        ) from None


def _skip_line(stream: BinaryIO, path: Path, what: str, line: int, budget: int) -> int:
    """The rest of a line too long to read skipped, in pieces (memory stays bounded),
    stopping past ``budget`` bytes (a file without line ends, ``/dev/zero``); returns
    the bytes skipped."""
    skipped = 0
    while skipped <= budget:
        piece = _read_line(stream, path, what, line)
        skipped += len(piece)
        if not piece or piece.endswith(b"\n"):
            break
    return skipped


def _decoded(raw: bytes, path: Path, line: int) -> str | DescriptionError:
    """A line's text, or the error naming the first byte (of the line) that is not UTF-8."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        return DescriptionError(
            f"not UTF-8 text (byte {exc.start + 1} of the line, 0x{raw[exc.start]:02x})",
            file=str(path),
            line=line,
        )


def number(value: Any, what: str, *, bound: float = MAX_MAGNITUDE) -> float:
    """``value`` (a number, or text such as ``"3e-1"``) as a float, checked: a decimal
    number, finite, of magnitude at most ``bound`` (:data:`MAX_MAGNITUDE`; ``math.inf``
    for a value only compared, such as a URDF joint limit). Otherwise a one-line
    :class:`ValueError` naming ``what`` and the value (callers raise their own error
    type with it).

    >>> number("3e-1", "z")
    0.3
    >>> number("0_3", "z")
    Traceback (most recent call last):
    ValueError: z: '0_3' is not a decimal number
    """
    if isinstance(value, str):
        text = value.strip()
        if not _DECIMAL.match(text):
            raise ValueError(f"{what}: {text!r} is not a decimal number")
        result = float(text)
    elif isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{what}: expected a number, got {value!r}")
    else:
        result = float(value)
    if not math.isfinite(result):
        raise ValueError(f"{what}: must be finite, got {value!r}")
    if abs(result) > bound:
        raise ValueError(f"{what}: {value!r} is larger in magnitude than {bound:g}")
    return result


def _loader(base: Any) -> Any:
    class Loader(base):  # type: ignore[misc]
        pass

    replaced = {tag for tag, _, _ in _CORE_12} | {"tag:yaml.org,2002:timestamp"}
    Loader.yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in resolvers if tag not in replaced]
        for first, resolvers in base.yaml_implicit_resolvers.items()
    }
    for tag, regexp, first in _CORE_12:
        Loader.add_implicit_resolver(tag, regexp, list(first))
    Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
    return Loader


def _construct_int(loader: Any, node: yaml.ScalarNode) -> int:
    """A YAML 1.2 integer: decimal (``010`` is ten), ``0o`` octal or ``0x`` hexadecimal."""
    text = str(loader.construct_scalar(node))
    if text[:2] in ("0o", "0x"):
        return int(text[2:], 8 if text[1] == "o" else 16)
    return int(text, 10)


# libyaml's loader where PyYAML was built with it (several times faster), else Python's;
# Python's always for PyYAML's own error messages.
_FAST: Any = _loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader))
_SAFE: Any = _loader(yaml.SafeLoader)


def _error(exc: yaml.YAMLError, file: str) -> DescriptionError:
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        return DescriptionError(f"not valid YAML: {exc.problem}", file=file, line=line)
    return DescriptionError(f"not valid YAML: {exc}", file=file)


def _count_nodes(text: str, file: str) -> None:
    """Refuse a document of more than ``MAX_NODES`` nodes before it is composed (its
    node graph takes about 8 µs and 400 bytes a node), counting parse events; aliases
    are counted once here, every time they are used by :func:`_check`. A YAML error
    stops the count: :func:`compose` reports it."""
    count = 0
    try:
        for event in yaml.parse(text, Loader=_FAST):
            if isinstance(event, yaml.NodeEvent):
                count += 1
                if count > MAX_NODES:
                    mark = event.start_mark
                    raise DescriptionError(
                        f"more than {MAX_NODES} YAML nodes",
                        file=file,
                        line=mark.line + 1 if mark is not None else None,
                    )
    except yaml.YAMLError:
        return


def compose(text: str, file: str) -> yaml.Node | None:
    """The node graph of a YAML document, checked (see the module docstring)."""
    _count_nodes(text, file)
    try:
        try:
            root = yaml.compose(text, Loader=_FAST)
        except yaml.YAMLError:
            root = yaml.compose(text, Loader=_SAFE)
    except yaml.YAMLError as exc:
        raise _error(exc, file) from None
    except RecursionError:
        raise DescriptionError(
            f"nested too deeply (at most {MAX_DEPTH} levels)", file=file
        ) from None
    if root is not None:
        _check(root, file)
    return root


def construct(root: yaml.Node | None, file: str) -> Any:
    """The Python data of a checked node graph (an alias is one shared object); a tag
    the safe loader does not know is a one-line error."""
    if root is None:
        return None
    try:
        return _FAST("").construct_document(root)
    except yaml.YAMLError as exc:
        raise _error(exc, file) from None


def load(text: str, file: str) -> Any:
    """:func:`compose` then :func:`construct`."""
    return construct(compose(text, file), file)


def _check(root: yaml.Node, file: str) -> None:
    """Count nodes (aliases each time), bound the depth, refuse duplicate keys."""
    count = 0
    stack: list[tuple[yaml.Node, int]] = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise DescriptionError(
                f"more than {MAX_NODES} YAML nodes once aliases are expanded (an alias bomb?)",
                file=file,
                line=node.start_mark.line + 1,
            )
        if depth > MAX_DEPTH:
            raise DescriptionError(
                f"nested deeper than {MAX_DEPTH} levels", file=file, line=node.start_mark.line + 1
            )
        if isinstance(node, yaml.MappingNode):
            seen: set[str] = set()
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode):
                    if key.value in seen:
                        raise DescriptionError(
                            f"key {key.value!r} given twice in one mapping",
                            file=file,
                            line=key.start_mark.line + 1,
                        )
                    seen.add(key.value)
                stack.append((key, depth + 1))
                stack.append((value, depth + 1))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, depth + 1) for item in node.value)
