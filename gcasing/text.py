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
- a leading ``::`` or ``##[`` (GitHub Actions' and Azure Pipelines' workflow-command
  prefixes): its first character is written ``\\x3a`` or ``\\x23``, so a string from a
  file can never start a workflow command, even where it starts an output line.

Backslashes are left as they are, so an escaped string reads as the file spells it.
The result is one line of printable text. ``limit`` cuts it to that many characters
(the cut marked ``…``), for excerpts of a file's content in an error line.

>>> shown("leg1\\n::error::forged")
'leg1\\\\n::error::forged'
>>> shown("::stop-commands::x")
'\\\\x3a:stop-commands::x'
>>> shown("abc\\u202edef")
'abc\\\\u202edef'
>>> shown("1" * 50, limit=12)
'11111111111…'
"""

from __future__ import annotations

import os

__all__ = ["shown"]

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
_PREFIXES = ("::", "##[")  # workflow-command prefixes a line must never start with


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
    text: non-printable characters escaped, a leading workflow-command prefix defused,
    cut to ``limit`` characters when given (see the module's docstring)."""
    text = os.fspath(value) if isinstance(value, os.PathLike) else str(value)
    if isinstance(text, bytes):
        text = text.decode("utf-8", "surrogateescape")
    if not text.isprintable():
        text = "".join(ch if ch.isprintable() else _escaped(ch) for ch in text)
    if text.startswith(_PREFIXES):
        text = _escaped(text[0]) + text[1:]
    if limit is not None and len(text) > limit:
        text = text[: max(limit - 1, 0)] + "…"
    return text
