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
- nesting deeper than ``MAX_DEPTH`` is an error, not a RecursionError;
- an integer too large for a float (more than ``MAX_INTEGER_DIGITS`` digits, or
  above 1.8e308) is an error naming its key, not an ``OverflowError`` or Python's
  int-digits limit.

A path written in a file (a design's ``robot`` and ``poses_file``, a mechanism's
``urdf`` and ``loops``, a robot's URDF legs) is resolved by :func:`referenced`: relative
to the file, inside its folder's tree (or the root :func:`rooted` sets, ``--root``), to
a regular file: an absolute path, a ``..`` or a link leading out, ``/proc``, a device
or a FIFO are refused before anything is opened.

Each problem raises a one-line :class:`~gcasing.errors.DescriptionError` naming the
file and line.
"""

from __future__ import annotations

import contextlib
import contextvars
import itertools
import math
import os
import re
import stat
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, BinaryIO

import yaml

from gcasing.errors import DescriptionError, RefusedPathError
from gcasing.io.outputs import note_input
from gcasing.text import shown

__all__ = [
    "LOOP_SUFFIXES",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_INTEGER_DIGITS",
    "MAX_LINE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_NODES",
    "MAX_POSE_FILE_BYTES",
    "compose",
    "construct",
    "count",
    "excerpt",
    "integer",
    "line_of",
    "load",
    "load_located",
    "number",
    "read_lines",
    "read_text",
    "referenced",
    "root",
    "rooted",
]

LOOP_SUFFIXES = (".urdf", ".xml", ".xacro")
"""File suffixes read as closed-loop mechanisms (URDF + sidecar, MJCF, xacro refused)
by :mod:`gcasing.model.loops`; here so that telling a file's kind imports nothing more."""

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

MAX_INTEGER_DIGITS = 309
"""The most digits of an integer read (1.8e308, the largest float, has 309): beyond it a
number is refused before Python converts it (its int-digits limit is 4300)."""

_INT_TAG = "tag:yaml.org,2002:int"
_EXCERPT = 40  # characters of a value echoed in an error line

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
    """``path`` opened for reading bytes; a problem is a one-line :class:`DescriptionError`.
    Opened without blocking (then read blocking): a FIFO without a writer reads as empty
    instead of hanging the run."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        try:
            if stat.S_ISDIR(os.fstat(fd).st_mode):
                raise IsADirectoryError
            os.set_blocking(fd, True)
            note_input(fd, path)  # no output of the run may replace it
            return os.fdopen(fd, "rb")
        except BaseException:
            os.close(fd)
            raise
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


def excerpt(value: Any) -> str:
    """A value as an error line echoes it: its ``repr`` (an integer of hundreds of digits
    by its size), escaped and cut to a few dozen characters by :func:`gcasing.text.shown`.

    >>> excerpt("1" * 100)
    "'11111111111111111111111111111111111111…"
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 10_000:
        return f"an integer of about {int(value.bit_length() * math.log10(2))} digits"
    return shown(repr(value), limit=_EXCERPT)


def integer(text: str) -> int:
    """The integer a YAML 1.2 integer literal spells (decimal, ``0o`` octal, ``0x``
    hexadecimal), if a float can hold it: at most :data:`MAX_INTEGER_DIGITS` digits
    and at most 1.8e308. Otherwise a one-line :class:`ValueError` with the value cut
    short (callers raise their own error type with it).

    >>> integer("010"), integer("0x1f")
    (10, 31)
    >>> integer("9" * 400)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ValueError: integer 9...… (400 digits): too large for a number (a float holds at most
    1.8e308)
    """
    body = text.lstrip("+-")
    base = {"0o": 8, "0x": 16}.get(body[:2], 10)
    digits = body[2:] if base != 10 else body
    too_large = ValueError(
        f"integer {shown(text, limit=_EXCERPT)} ({len(digits)} digits): too large for a "
        "number (a float holds at most 1.8e308)"
    )
    if len(digits.lstrip("0")) > (MAX_INTEGER_DIGITS if base == 10 else 256):
        raise too_large
    value = int(digits, base) * (-1 if text.startswith("-") else 1)
    try:
        float(value)
    except OverflowError:
        raise too_large from None
    return value


def number(value: Any, what: str, *, bound: float = MAX_MAGNITUDE) -> float:
    """``value`` (a number, or text such as ``"3e-1"``) as a float, checked: a decimal
    number, finite, of magnitude at most ``bound`` (:data:`MAX_MAGNITUDE`; ``math.inf``
    for a value only compared, such as a URDF joint limit). Otherwise a one-line
    :class:`ValueError` naming ``what`` and the value, cut short (callers raise their
    own error type with it).

    >>> number("3e-1", "z")
    0.3
    >>> number("0_3", "z")
    Traceback (most recent call last):
    ValueError: z: '0_3' is not a decimal number
    """
    if isinstance(value, str):
        text = value.strip()
        if not _DECIMAL.match(text):
            raise ValueError(f"{what}: {excerpt(text)} is not a decimal number")
        result = float(text)  # inf by overflow: "must be finite", below
    elif isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{what}: expected a number, got {excerpt(value)}")
    else:
        try:
            result = float(value)
        except OverflowError:
            raise ValueError(
                f"{what}: {excerpt(value)} is larger in magnitude than {bound:g}"
            ) from None
    if not math.isfinite(result):
        raise ValueError(f"{what}: must be finite, got {excerpt(value)}")
    if abs(result) > bound:
        raise ValueError(f"{what}: {excerpt(value)} is larger in magnitude than {bound:g}")
    return result


def count(value: Any, what: str, *, least: int = 1) -> int:
    """A count written in a file (a grid's number of points, a sample's size): an integer,
    or a float that is whole (``3.0``, ``1e1``), at least ``least``. Otherwise a one-line
    :class:`ValueError` naming ``what`` and the value.

    >>> count(3, "n"), count(3.0, "n"), count(1e1, "n")
    (3, 3, 10)
    >>> count(3.5, "z")
    Traceback (most recent call last):
    ValueError: z: a count is a whole number, got 3.5
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{what}: a count is a whole number, got {excerpt(value)}")
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise ValueError(f"{what}: a count is a whole number, got {excerpt(value)}")
    if value < least:
        raise ValueError(f"{what}: a count is at least {least}, got {excerpt(value)}")
    return int(value)


_ROOT: contextvars.ContextVar[Path | None] = contextvars.ContextVar("gcasing_root", default=None)
_SPECIAL = (Path("/proc"), Path("/sys"), Path("/dev"))  # files that stat as regular ones
_KINDS = {
    stat.S_IFDIR: "a directory",
    stat.S_IFIFO: "a FIFO",
    stat.S_IFSOCK: "a socket",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
}


def root() -> Path | None:
    """The root the paths written in files may reach (``--root``), or ``None``."""
    return _ROOT.get()


@contextlib.contextmanager
def rooted(directory: str | Path | None) -> Iterator[None]:
    """Within the block, a path written in a file may lead anywhere inside ``directory``
    (besides its file's own folder tree, always allowed): ``--root DIR``. ``None``
    changes nothing."""
    if directory is None:
        yield
        return
    token = _ROOT.set(Path(directory).resolve())
    try:
        yield
    finally:
        _ROOT.reset(token)


def referenced(
    value: str,
    *,
    file: str | Path,
    key: str,
    what: str = "file",
    line: int | None = None,
    folder: str | Path | None = None,
    tree: str | Path | None = None,
) -> Path:
    """The file the path ``value``, written under ``key`` in ``file``, names: relative to
    ``file``'s folder and inside that folder's tree, or inside :func:`root` when one is
    set, once links are resolved; a regular file (or none yet: reading it says so).
    ``folder`` is the file's folder when ``file`` is only a name (text loaded from a
    string); ``tree`` the folder whose tree the path must stay in when it is not the
    file's own (an MJCF ``<include>`` of an included file: the model file's folder, as
    MuJoCo resolves it). An absolute path is refused, unless a root is set and it leads
    inside it.
    Otherwise a one-line :class:`~gcasing.errors.RefusedPathError` naming the file (and
    ``line``), the key and the path, raised before anything is opened (a FIFO does not
    block, a file of ``/proc`` is not read).

    >>> referenced("../../etc/passwd", file="docs/examples/gate.yaml", key="robot")
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    gcasing.errors.RefusedPathError: docs/examples/gate.yaml: robot: '../../etc/passwd'
    leads out of the folder 'docs/examples' (paths in a file stay inside its folder; ...)
    """
    file = Path(file)
    quoted = "'" + shown(value, limit=120) + "'"

    def refused(problem: str) -> RefusedPathError:
        return RefusedPathError(f"{quoted} {problem}", file=str(file), line=line, element=key)

    here = Path(folder) if folder is not None else file.parent
    within = Path(tree) if tree is not None else here
    top = root()
    allowed = f"the folder '{shown(within)}'" + ("" if top is None else f" or '{shown(top)}'")
    hint = "" if top is not None else "; --root DIR allows a parent"
    absolute = os.path.isabs(value) or value.startswith(("/", "\\"))
    if "\x00" in value:
        raise refused("holds a NUL character: not a path")
    if any("\ud800" <= c <= "\udfff" for c in value):
        raise refused("holds a lone surrogate (not text a file system can name): not a path")
    if absolute and top is None:
        raise refused(f"is an absolute path (paths in a file are relative to its folder{hint})")
    candidate = here / value  # an absolute value: itself, allowed only inside the root
    try:
        resolved = candidate.resolve()
        inside = [within.resolve()] + ([top] if top is not None else [])
    except (OSError, RuntimeError) as exc:  # a loop of links, a name too long
        raise refused(f"cannot be resolved ({shown(exc, limit=120)})") from None
    if not any(resolved.is_relative_to(t) for t in inside):
        raise refused(f"leads out of {allowed} (paths in a file stay inside its folder{hint})")
    if absolute and not resolved.is_relative_to(top):  # type: ignore[arg-type]
        raise refused(f"leads out of the root '{shown(top)}'")
    if any(resolved.is_relative_to(t) for t in _SPECIAL):
        raise refused(f"is a special file ({shown(resolved)}): not a {what}")
    try:
        mode = os.stat(resolved).st_mode
    except OSError:  # missing, a name too long: opening it fails the same way, and says so
        return candidate
    if not stat.S_ISREG(mode):
        kind = _KINDS.get(stat.S_IFMT(mode), "not a regular file")
        raise refused(f"is {kind}, not a regular {what}")
    return candidate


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
    try:
        return integer(text)
    except ValueError as exc:  # refused by _check first, with its key, on compose's graph
        raise yaml.constructor.ConstructorError(None, None, str(exc), node.start_mark) from None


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


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """The cyclic garbage collector paused while a node graph or its data is built: it
    traverses every live object each time it runs, and runs every few hundred objects
    made, so a graph of 450 000 nodes took 16 s to compose instead of 3 (a 1.8 MB
    design file). A node graph has no cycles the collector is needed for meanwhile."""
    import gc

    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def compose(text: str, file: str) -> yaml.Node | None:
    """The node graph of a YAML document, checked (see the module docstring)."""
    _count_nodes(text, file)
    try:
        try:
            with _collector_paused():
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
        with _collector_paused():
            _check(root, file)
    return root


def construct(root: yaml.Node | None, file: str) -> Any:
    """The Python data of a checked node graph (an alias is one shared object); a tag
    the safe loader does not know is a one-line error."""
    if root is None:
        return None
    try:
        with _collector_paused():
            return _FAST("").construct_document(root)
    except yaml.YAMLError as exc:
        raise _error(exc, file) from None


def load(text: str, file: str) -> Any:
    """:func:`compose` then :func:`construct`."""
    return construct(compose(text, file), file)


def _check(root: yaml.Node, file: str) -> None:
    """Count nodes (aliases each time), bound the depth, refuse duplicate keys and
    integers a float cannot hold (:func:`integer`)."""
    count = 0
    stack: list[tuple[yaml.Node, int, tuple[Any, ...]]] = [(root, 1, ())]
    while stack:
        node, depth, path = stack.pop()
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
                            f"key {shown(key.value, limit=_EXCERPT)!r} given twice in one mapping",
                            file=file,
                            line=key.start_mark.line + 1,
                        )
                    seen.add(key.value)
                stack.append((key, depth + 1, path))
                stack.append((value, depth + 1, (*path, key.value)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, depth + 1, (*path, i)) for i, item in enumerate(node.value))
        elif node.tag == _INT_TAG:
            try:
                integer(node.value)
            except ValueError as exc:
                raise DescriptionError(
                    str(exc),
                    file=file,
                    line=node.start_mark.line + 1,
                    element=".".join(shown(p, limit=_EXCERPT) for p in path) or "document",
                ) from None


def load_located(text: str, file: str) -> tuple[Any, yaml.Node | None]:
    """:func:`load`, and the checked node graph it was built from, where
    :func:`line_of` finds the line of an element when an error needs it."""
    root = compose(text, file)
    return construct(root, file), root


def line_of(root: yaml.Node | None, path: Sequence[Any]) -> int | None:
    """The line of the element at ``path`` (keys and indices from the document's root,
    ``("workspace", "z", 2)``) in the node graph ``root``: a mapping value's is its
    key's; the nearest enclosing element's when the path goes no further."""
    if root is None:
        return None
    node, line = root, root.start_mark.line + 1
    for step in path:
        if isinstance(node, yaml.MappingNode):
            found = next(
                (
                    (k, v)
                    for k, v in node.value
                    if isinstance(k, yaml.ScalarNode)
                    and (k.value == step or str(k.value) == str(step))
                ),
                None,
            )
            if found is None:
                break
            node, line = found[1], found[0].start_mark.line + 1
        elif isinstance(node, yaml.SequenceNode) and isinstance(step, int):
            if not 0 <= step < len(node.value):
                break
            node = node.value[step]
            line = node.start_mark.line + 1
        else:
            break
    return line
