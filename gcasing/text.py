"""The one sink for untrusted text: strings from files and paths, made safe to print.

A robot, leg, joint or loop name, a mechanism's notes, a path, a value echoed in an
error: each comes from a file that may come from a pull request. Before any of them
reaches stdout, stderr, a table, a plot title, JSON or a CI annotation, it passes
:func:`shown`, which makes every character that a terminal or a CI log would act on
visible instead:

- every character Python does not call printable (:meth:`str.isprintable`): the C0
  and C1 control characters and DEL (newline, carriage return, ESC and so the start of
  an ANSI or OSC-8 sequence, NUL), the bidi overrides and isolates (U+202A–U+202E,
  U+2066–U+2069) and the other format characters, U+2028/U+2029, lone surrogates,
  private-use and unassigned code points, spaces other than U+0020. Each is written
  as ``\\n``, ``\\r``, ``\\t``, ``\\xNN``, ``\\uNNNN`` or ``\\UNNNNNNNN``, the
  spelling of a Python string literal;
- the workflow commands of CI logs, as their runners read a line: GitHub Actions
  takes a line that starts with ``::`` after leading spaces as a command, and a
  ``##[`` anywhere in a line (its first form, still read); Azure Pipelines a
  ``##vso[`` anywhere. So a ``:`` that starts the string after spaces is written
  ``\\x3a``, and the first ``#`` of every ``##[`` and ``##vso[`` ``\\x23``: a
  string from a file starts no command, even where it starts an output line, and
  holds none a runner would find inside a line.

Backslashes are left as they are, so an escaped string reads as the file spells it
(and as a Python string literal: without backslashes in the value, the literal is the
value). The result is one line of printable text. ``limit`` cuts it to that many
characters (the cut marked ``…``), for excerpts of a file's content in an error line.
:func:`json_text` is the JSON counterpart, where the exact string must come back.

>>> shown("leg1\\n::error::forged")
'leg1\\\\n::error::forged'
>>> shown("  ::stop-commands::x")
'  \\\\x3a:stop-commands::x'
>>> shown("ok ##[error]x")
'ok \\\\x23#[error]x'
>>> shown("abc\\u202edef")
'abc\\\\u202edef'
>>> shown("1" * 50, limit=12)
'11111111111…'
"""

from __future__ import annotations

import json
import os
import re
from typing import Any

__all__ = ["json_text", "shown"]

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
# A workflow command: "::" starting a line after spaces (GitHub Actions), "##[" (its
# first form) or "##vso[" (Azure Pipelines) anywhere in a line.
_LEADING = re.compile(r" *:(?=:)")
_ANYWHERE = re.compile(r"#(?=#(?:\[|vso\[))", re.IGNORECASE)


def _escaped(ch: str) -> str:
    if ch in _NAMED:
        return _NAMED[ch]
    code = ord(ch)
    if code <= 0xFF:
        return f"\\x{code:02x}"
    if code <= 0xFFFF:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def shown(value: object, limit: int | None = None) -> str:
    """``value`` (a string, a path, or anything with ``str``) as one line of printable
    text: non-printable characters escaped, workflow commands defused, cut to
    ``limit`` characters when given (see the module's docstring)."""
    text = os.fspath(value) if isinstance(value, os.PathLike) else str(value)
    if isinstance(text, bytes):
        text = text.decode("utf-8", "surrogateescape")
    if not text.isprintable():
        text = "".join(ch if ch.isprintable() else _escaped(ch) for ch in text)
    leading = _LEADING.match(text)
    if leading is not None:
        end = leading.end()
        text = text[: end - 1] + "\\x3a" + text[end:]
    if "#" in text:
        text = _ANYWHERE.sub(r"\\x23", text)
    if limit is not None and len(text) > limit:
        text = text[: max(limit - 1, 0)] + "…"
    return text


def json_text(value: Any, *, indent: int | None = None) -> str:
    """``json.dumps(value, indent=indent)``, ASCII (every control, bidi and other
    non-ASCII character a ``\\uXXXX`` escape), with the ``#`` that starts a ``##[`` or
    ``##vso[`` written ``\\u0023``: the same document to a JSON reader, which gets
    every string back exactly, and none of the workflow commands :func:`shown` defuses
    to a CI log that shows it (a ``#`` only occurs inside a JSON string).

    >>> json_text({"robot": "##[error]x\\n"})
    '{"robot": "\\\\u0023#[error]x\\\\n"}'
    >>> json.loads(json_text(["##vso[task.setvariable]"])) == ["##vso[task.setvariable]"]
    True
    """
    text = json.dumps(value, indent=indent, ensure_ascii=True)
    return _ANYWHERE.sub(r"\\u0023", text) if "#" in text else text
