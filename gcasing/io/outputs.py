"""Output files written safely: whole or not at all, never through a link, never onto an input.

Every file gcasing writes — the rows of ``--out`` (CSV, JSON, Parquet), the map of
``--plot`` — goes through this module, whose guarantees ``docs/cli.md`` ("Running on
untrusted files") states:

- **Temporary files** are made by :func:`temporary`: ``mkstemp`` in the
  destination's folder (a random name, created with ``O_CREAT | O_EXCL |
  O_NOFOLLOW``: a committed ``rows.csv.partial`` or ``.gcasing-x`` link is never
  followed, never a predictable name), registered until renamed or removed.
- **A destination** is checked before any work by :func:`claim`: not a directory,
  not a special file (a device, a FIFO), in a folder that exists and can be written,
  and not an input of the run (the robot, design, pose, loop or mechanism file, or
  any file the run reads: :func:`note_input`), compared by device and inode after
  resolving links, so a symbolic or hard link to the robot file is refused too.
  :func:`commit` checks it again against every file read by then.
- **The file is replaced**, never written in place: :func:`commit` flushes the
  temporary file to disk (``fsync``) and renames it onto the destination with
  ``os.replace``. A destination that is a symbolic link is replaced by the file: the
  link goes, what it pointed to is never opened.
- **One run at a time writes a destination**: :func:`claim` holds a lock for the whole
  run (``flock`` on a ``mkstemp`` marker beside the destination, found by the hash of
  its name, under a short ``flock`` of the folder), so a second run naming the same
  file while the first is running stops at once (exit code 2, "being written by
  another gcasing run"): a run that reports success has its rows in the file, and two
  runs never mix. The kernel drops a dead run's lock; its marker then holds nothing.
- **Signals**: :func:`session` turns SIGTERM into :class:`Terminated` in the main
  thread, as Python turns SIGINT into ``KeyboardInterrupt``, so a run stopped either
  way unwinds as on an error; when the session ends, every temporary file still
  registered is removed and every claim released.

>>> import pathlib, tempfile
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> (folder / "victim").write_text("precious")
8
>>> (folder / "rows.csv").symlink_to("victim")
>>> with session():
...     claim("--out", folder / "rows.csv")
...     write("--out", folder / "rows.csv", lambda f: f.write(b"x,y\\n"))
>>> (folder / "rows.csv").read_text(), (folder / "victim").read_text()
('x,y\\n', 'precious')
>>> sorted(p.name for p in folder.iterdir())  # the link replaced, nothing left
['rows.csv', 'victim']
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import signal
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from gcasing.errors import OutputError
from gcasing.text import shown

__all__ = [
    "PREFIX",
    "Terminated",
    "check_claims",
    "claim",
    "commit",
    "discard",
    "note_input",
    "session",
    "temporary",
    "write",
]

PREFIX = ".gcasing-"
"""The start of the name of every temporary file gcasing makes (the rest is random)."""

_SIGNALS = {signal.SIGINT, signal.SIGTERM}

_temporaries: set[str] = set()  # temporary files made and not yet renamed or removed
# (dev, ino of the folder, name) → (the marker's descriptor, option, path as given)
_claims: dict[tuple[int, int, str], tuple[int, str, Path]] = {}
_explicit: dict[tuple[int, int, str], list[Path]] = {}  # a claim → inputs named by the command
_read: dict[tuple[int, int], str] = {}  # (dev, ino) → path of every input file opened


class Terminated(BaseException):
    """SIGTERM, raised in the main thread by :func:`session`'s handler."""


def _on_sigterm(signum: int, frame: Any) -> None:
    # Once: a second SIGTERM while the run unwinds does not break its cleaning up
    # (the session restores the handler it found).
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise Terminated


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM held back (not lost) while a temporary file is made, renamed
    or removed and registered, so no interrupt falls between the two."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextlib.contextmanager
def session() -> Iterator[None]:
    """One command's run: SIGTERM raises :class:`Terminated` (in the main thread), and
    at the end, however it ends, every temporary file is removed, every claim released,
    the record of inputs read cleared and the previous handler restored."""
    import threading

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main else None
    try:
        yield
    finally:
        with _signals_blocked():
            for name in list(_temporaries):
                with contextlib.suppress(OSError):
                    os.unlink(name)
            _temporaries.clear()
            for fd, _option, _path in _claims.values():
                os.close(fd)
            _claims.clear()
            _explicit.clear()
            _read.clear()
            if main:
                signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


def note_input(fd: int, path: str | os.PathLike[str]) -> None:
    """Record that the run reads the file open at ``fd`` (``path``): no output may
    replace it (:func:`commit`). Called by :mod:`gcasing.io.inputs` on every file it opens."""
    info = os.fstat(fd)
    _read.setdefault((info.st_dev, info.st_ino), os.fspath(path))


def temporary(directory: Path, suffix: str = ".part", prefix: str = PREFIX) -> tuple[int, Path]:
    """A new temporary file in ``directory`` (``mkstemp``: a random name, never a link
    followed), open for writing at the returned descriptor, removed when the session
    ends unless renamed first."""
    with _signals_blocked():
        fd, name = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=directory)
        _temporaries.add(name)
    return fd, Path(name)


def discard(path: Path) -> None:
    """Remove the temporary file ``path`` (made by :func:`temporary`), if it is there."""
    with _signals_blocked():
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        _temporaries.discard(os.fspath(path))


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        info = os.stat(path)  # links followed: a link to an input is that input
    except OSError:
        return None
    return info.st_dev, info.st_ino


def _key(path: Path) -> tuple[int, int, str]:
    info = os.stat(path.parent)
    return info.st_dev, info.st_ino, path.name


def _umask() -> int:
    with _signals_blocked():
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _why(exc: OSError) -> str:
    return (exc.strerror or str(exc)).lower()


def _check_not_input(option: str, path: Path, inputs: Iterable[Path]) -> None:
    target = _identity(path)
    if target is None:
        return  # not there yet (or a dangling link): no input
    named = [(_identity(p), os.fspath(p)) for p in inputs]
    for identity, name in [*named, *((k, v) for k, v in _read.items())]:
        if identity == target:
            raise OutputError(
                f"{option} {shown(path)}: is an input of this run ({shown(name)}); "
                "gcasing never writes over its inputs"
            )


def claim(option: str, path: Path, inputs: Iterable[Path] = ()) -> None:
    """Check, before any work, that ``path`` (given as ``option``) can be the run's
    output, and hold it for the run: see the module's docstring. A problem is an
    :class:`~gcasing.errors.OutputError` naming ``option`` and ``path`` as given.
    Claiming a path the run holds already only checks it again (against ``inputs`` and
    every file read so far)."""
    if path.is_dir():
        raise OutputError(f"{option} {shown(path)}: is a directory, not a file")
    if not path.parent.is_dir():
        raise OutputError(
            f"{option} {shown(path)}: the directory {shown(path.parent)} does not exist"
        )
    with contextlib.suppress(FileNotFoundError):
        mode = os.lstat(path).st_mode
        if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
            raise OutputError(
                f"{option} {shown(path)}: is not a regular file (a device, a FIFO or a "
                "socket); gcasing writes new files"
            )
    inputs = list(inputs)
    _check_not_input(option, path, inputs)
    key = _key(path)
    _explicit.setdefault(key, []).extend(inputs)
    if key in _claims:
        return
    try:
        _claims[key] = (_lock(option, path), option, path)
    except OSError as exc:
        raise OutputError(
            f"{option} {shown(path)}: cannot write in {shown(path.parent)} ({_why(exc)})"
        ) from None


def check_claims() -> None:
    """Check every destination claimed so far against the inputs read so far (a
    sidecar, a design's pose file, an MJCF include, found once the inputs are
    loaded), so that such an output is refused before the work, not after it."""
    for _fd, option, path in list(_claims.values()):
        _check_not_input(option, path, _explicit.get(_key(path), []))


def _lock(option: str, path: Path) -> int:
    """A locked marker for ``path``: a ``mkstemp`` file beside it whose name starts
    with the hash of ``path``'s name, made after checking, under a lock of the folder,
    that no live run holds a marker of that name."""
    tag = hashlib.sha256(os.fsencode(path.name)).hexdigest()[:16]
    prefix = f"{PREFIX}{tag}-"
    folder = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
    try:
        with contextlib.suppress(OSError):  # a file system without flock: no folder lock
            fcntl.flock(folder, fcntl.LOCK_EX)  # held a few milliseconds
        with os.scandir(folder) as entries:
            names = [e.name for e in entries if e.name.startswith(prefix)]
        for name in names:
            if name.endswith(".lock") and _held(folder, name):
                raise OutputError(
                    f"{option} {shown(path)}: is being written by another gcasing run"
                )
        fd, _ = temporary(path.parent, suffix=".lock", prefix=prefix)
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a new file: nobody else holds it
        return fd
    finally:
        os.close(folder)  # releases the folder's lock


def _held(folder: int, name: str) -> bool:
    """Whether a live process holds the lock of the marker ``name`` (a regular file;
    anything else of that name, a link included, is not opened or is not a marker)."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK, dir_fd=folder)
    except OSError:
        return False
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        return False
    finally:
        os.close(fd)


def commit(option: str, temporary_file: Path, path: Path) -> None:
    """Replace ``path`` by the finished temporary file ``temporary_file`` (in ``path``'s
    folder): claimed if it is not yet, checked again against every input the run has
    read, flushed to disk, renamed with ``os.replace`` (a link at ``path`` is
    replaced, not followed). A problem is an :class:`~gcasing.errors.OutputError`
    naming ``option`` and ``path``; the temporary file is then removed."""
    done = False
    try:
        claim(option, path)  # claimed now if not yet, checked again against every input read
        fd = os.open(temporary_file, os.O_RDONLY | os.O_NOFOLLOW)
        try:
            os.fchmod(fd, 0o666 & ~_umask())  # as open() makes a file, not mkstemp's 0600
            os.fsync(fd)
        finally:
            os.close(fd)
        with _signals_blocked():
            os.replace(temporary_file, path)
            _temporaries.discard(os.fspath(temporary_file))
            done = True
        folder = os.open(path.parent, os.O_RDONLY | os.O_DIRECTORY)
        try:
            with contextlib.suppress(OSError):  # not every file system syncs a folder
                os.fsync(folder)
        finally:
            os.close(folder)
    except OSError as exc:
        raise OutputError(f"{option} {shown(path)}: cannot write it ({_why(exc)})") from None
    finally:
        if not done:
            discard(temporary_file)


def write(
    option: str, path: Path, fill: Callable[[IO[bytes]], None], suffix: str = ".part"
) -> None:
    """Write ``path`` whole or not at all: ``fill`` writes the content to a binary
    file (a temporary file beside ``path``), then :func:`commit`."""
    try:
        fd, part = temporary(path.parent, suffix=suffix)
    except OSError as exc:
        raise OutputError(f"{option} {shown(path)}: cannot write it ({_why(exc)})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            fill(f)
    except OSError as exc:
        discard(part)
        raise OutputError(f"{option} {shown(path)}: cannot write it ({_why(exc)})") from None
    except BaseException:
        discard(part)
        raise
    commit(option, part, path)
