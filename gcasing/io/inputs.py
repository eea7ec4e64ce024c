"""Reading input files safely: the one place robot, design and pose files are read.

Every file gcasing reads is read by :func:`read_text`, at most a documented size
(``MAX_FILE_BYTES`` for robot and design files, ``MAX_POSE_FILE_BYTES`` for pose
files), as UTF-8 text; ``/dev/zero`` or a directory is a one-line error, not an
exhausted memory or an exception's name. Every YAML file (robot descriptions,
design files, ``--poses`` YAML) is then read by :mod:`gcasing.io.yaml_reader` (YAML
1.2 scalars, no duplicate keys, bounded nodes and nesting). Every number is read by
:func:`number` (finite, decimal, of magnitude at most ``MAX_MAGNITUDE``; an integer of
at most ``MAX_INTEGER_DIGITS`` digits: :func:`integer`).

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
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

from gcasing.errors import DescriptionError, RefusedPathError
from gcasing.io.outputs import note_input
from gcasing.text import shown

__all__ = [
    "LOOP_SUFFIXES",
    "MAX_FILE_BYTES",
    "MAX_INTEGER_DIGITS",
    "MAX_LINE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_POSE_FILE_BYTES",
    "count",
    "excerpt",
    "integer",
    "number",
    "read_lines",
    "read_text",
    "referenced",
    "root",
    "rooted",
]

LOOP_SUFFIXES = (".urdf", ".xml", ".xacro")
"""File suffixes read as closed-loop mechanisms (URDF + sidecar, MJCF, xacro refused)
by :mod:`gcasing.model.loop_files`; here so that telling a file's kind imports nothing more."""

MAX_FILE_BYTES = 8 * 1024**2
"""The largest robot or design file read (8 MiB; the largest in ``robots/`` is 10 kB)."""

MAX_POSE_FILE_BYTES = 256 * 1024**2
"""The largest pose file read (256 MiB: about ten million poses of CSV)."""

MAX_LINE_BYTES = 1024**2
"""The longest line of a pose file read a line at a time (1 MiB; a pose is a few dozen bytes)."""


MAX_MAGNITUDE = 1e9
"""The largest magnitude of any number gcasing reads (a coordinate, a length, a pose
value), in the file's units: far beyond any robot, and small enough that products of
a few of them cannot overflow (1e308 would, in a determinant or an SVD)."""

MAX_INTEGER_DIGITS = 309
"""The most digits of an integer read (1.8e308, the largest float, has 309): beyond it a
number is refused before Python converts it (its int-digits limit is 4300)."""

_EXCERPT = 40  # characters of a value echoed in an error line

# A decimal number as people type one: no underscores (Python's float() reads 0_3 as
# 3), no hexadecimal, no words (nan, inf, infinity).
_DECIMAL = re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")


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
