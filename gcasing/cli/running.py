"""How a command runs and speaks: one stderr line per error, the exit codes, the
consoles of tables and progress bars.

Every usage error (an unknown option, a value that does not convert) and every
:class:`~gcasing.errors.GcasingError` becomes one line ``gcasing: ...`` on stderr and
exit code 2 (``--debug`` shows the traceback); Ctrl-C exits 130, SIGTERM 143, a reader
closing standard output early 141.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import typer
from typer.core import TyperGroup

from gcasing.text import shown

# click's usage error (typer 0.28 vendors click, older versions import it): found from
# typer's public BadParameter, so that every version is caught alike.
_USAGE_ERROR: type[Exception] = next(
    c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError"
)


class UsageLine(typer.BadParameter):
    """A usage error shown as one line, ``gcasing: COMMAND: problem`` (exit code 2)."""

    def __init__(self, line: str) -> None:
        super().__init__(line)
        self.line = line

    def format_message(self) -> str:
        return self.line

    def show(self, file: Any = None) -> None:
        say(self.line)


def _one_line(exc: Exception) -> Exception:
    """``exc`` (a click usage error) as a :class:`UsageLine`; a request for help
    (``gcasing`` alone) is left to print the help."""
    if isinstance(exc, UsageLine) or type(exc).__name__ == "NoArgsIsHelpError":
        return exc
    ctx = getattr(exc, "ctx", None)
    problem = exc.format_message()  # type: ignore[attr-defined]
    if ctx is not None and ctx.parent is not None:
        problem = f"{ctx.info_name}: {problem}"
    return UsageLine(problem)


class Group(TyperGroup):
    """The command group: every usage error (an unknown option, a value that does not
    convert, a missing argument) is one line on stderr instead of click's four."""

    def make_context(self, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().make_context(*args, **kwargs)
        except _USAGE_ERROR as exc:
            raise _one_line(exc) from None

    def invoke(self, ctx: Any) -> Any:
        try:
            return super().invoke(ctx)
        except _USAGE_ERROR as exc:
            raise _one_line(exc) from None


_LONGEST_MESSAGE = 500  # characters of an error line; a 100 kB value is cut in the middle


def say(message: str) -> None:
    """``gcasing: message`` on stderr as one line, through the text sink
    (:func:`gcasing.text.shown`: a line break, a control or bidi character of a name
    or a value in it is escaped visibly), and a message that quotes a huge value cut in
    the middle (its start names the file and the element, its end the problem)."""
    line = shown(message.strip())
    if len(line) > _LONGEST_MESSAGE:
        half = (_LONGEST_MESSAGE - 5) // 2
        line = f"{line[:half]} […] {line[-half:]}"
    typer.echo(f"gcasing: {line}", err=True)


def warn(message: str) -> None:
    """A warning of the library (a file read with a caveat) as ``gcasing: warning: ...``."""
    say(f"warning: {message}")


def echo(line: str) -> None:
    """One line of text on stdout, through the text sink (:func:`gcasing.text.shown`):
    every line of the text output that may hold a name, a note or a path from a file."""
    typer.echo(shown(line))


def fail(message: str) -> typer.Exit:
    say(message)
    return typer.Exit(2)


def run(debug: bool, body: Any, root: Path | None = None) -> None:
    """Run ``body``; a GcasingError becomes one stderr line and exit code 2, Ctrl-C one
    line and exit code 130, SIGTERM one line and exit code 143, and a reader closing
    standard output early exit code 141 (as a process stopped by SIGPIPE). However it
    ends, its temporary files are removed (:func:`gcasing.io.outputs.session`). Paths
    written in files may lead into ``root`` (``--root``: :func:`gcasing.io.inputs.rooted`)."""
    from gcasing.io import outputs

    with outputs.session():
        _run_body(debug, body, root)


def _run_body(debug: bool, body: Any, root: Path | None = None) -> None:
    from gcasing.errors import GcasingError
    from gcasing.io import inputs
    from gcasing.io.outputs import Terminated

    try:
        with inputs.rooted(root):
            code = body()
    except KeyboardInterrupt:
        if debug:
            raise
        say("interrupted")
        raise typer.Exit(130) from None
    except Terminated:
        if debug:
            raise
        say("terminated")
        raise typer.Exit(143) from None
    except BrokenPipeError:
        # Nothing more can reach the reader; what is still buffered would fail again
        # when Python flushes standard output at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        raise typer.Exit(141) from None
    except GcasingError as exc:
        if debug:
            raise
        raise fail(str(exc)) from None
    except (OSError, ValueError) as exc:
        if debug:
            raise
        raise fail(_problem(exc)) from None
    raise typer.Exit(code)


def _problem(exc: OSError | ValueError) -> str:
    """An unexpected OSError or ValueError in words (the file it concerns first)."""
    if isinstance(exc, OSError) and exc.strerror:
        where = f"{exc.filename}: " if exc.filename else ""
        return f"{where}{exc.strerror.lower()}"
    return str(exc) or "failed"


_PIPE_WIDTH = 10_000  # columns of a table written to a file or a pipe: never cut


def stdout_console() -> Any:
    """The console of tables: a terminal's width, or (into a file or a pipe) wide
    enough that no cell is cut to fit 80 columns. No emoji codes are replaced and
    nothing is highlighted: text from a file (a name ``:warning:``) is printed as it
    is, through :func:`gcasing.text.shown` (rich markup is escaped where it is used)."""
    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            # rich exits 1 here; run ends as every other output does (exit 141).
            self.quiet = True
            raise BrokenPipeError

    return _Console(
        width=None if sys.stdout.isatty() else _PIPE_WIDTH, emoji=False, highlight=False
    )


def stderr_console() -> Any:
    from rich.console import Console

    return Console(stderr=True, emoji=False, highlight=False)


def progress_bar(
    show: bool | None,
) -> Callable[[str, int | None], Any]:
    """The library's progress hook (``progress(title, total)``, a context manager giving
    ``advance(n)``): a transient bar on stderr, shown on a terminal unless ``show`` says
    otherwise (``--progress/--no-progress``)."""
    shown_bar = sys.stderr.isatty() if show is None else show

    @contextmanager
    def progress(title: str, total: int | None) -> Iterator[Callable[[int], None]]:
        from rich.markup import escape
        from rich.progress import Progress

        with Progress(disable=not shown_bar, transient=True, console=stderr_console()) as bar:
            task = bar.add_task(escape(title), total=total)
            yield lambda n: bar.advance(task, n)

    return progress
