"""Exceptions raised by gcasing.

Every failure the library reports on purpose is a :class:`GcasingError`; the
command line turns one into a single line on stderr and exit code 2. Subclasses
say what kind of input was wrong, and their messages name the offending value.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "BranchError",
    "BrokenReferenceError",
    "DescriptionError",
    "GcasingError",
    "GeometryError",
    "InvalidValueError",
    "MissingFieldError",
    "OutputError",
    "RefusedPathError",
    "URDFChainError",
    "UnknownJointTypeError",
    "UnknownKeyError",
    "UnsupportedJointError",
    "did_you_mean",
]


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``did you mean 'X'?`` for the candidate nearest a mistyped ``name``, or ``""``
    (the hint of every "no such link/joint/frame/key" message).

    >>> did_you_mean("FL_FOT", ["FL_FOOT", "FR_FOOT"])
    "did you mean 'FL_FOOT'?"
    """
    close = difflib.get_close_matches(name, list(candidates), n=1)
    return f"did you mean {close[0]!r}?" if close else ""


class GcasingError(Exception):
    """Base class of every error gcasing raises on purpose."""


class OutputError(GcasingError):
    """An output file (``--out``, ``--plot``) cannot be written where the user asked."""


class GeometryError(GcasingError, ValueError):
    """An array given to the algebra has the wrong shape, is not finite, or is degenerate.

    Examples: a zero joint axis, a point with five coordinates, a NaN moment.
    """


class DescriptionError(GcasingError):
    """A robot description file is invalid.

    The message has the form ``FILE:LINE: ELEMENT: problem`` (the line where known),
    e.g. ``robots/x.yaml:12: leg 'leg1', joint 'p1', axis: must be non-zero, got [0, 0, 0]``.
    """

    def __init__(
        self, problem: str, *, file: str | None = None, line: int | None = None, element: str = ""
    ) -> None:
        self.problem = problem
        self.file = file
        self.line = line
        self.element = element
        where = file or "<robot>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {element}: {problem}" if element else f"{where}: {problem}")


class MissingFieldError(DescriptionError):
    """A required field is absent."""


class UnknownKeyError(DescriptionError):
    """A key is not part of the format (often a typo); it is never silently ignored."""


class UnknownJointTypeError(DescriptionError):
    """A joint type is not one of R, P, H, C, U, S, Pa, SS."""


class InvalidValueError(DescriptionError):
    """A value has the wrong type, is not finite, or is geometrically impossible (a zero axis)."""


class BranchError(DescriptionError):
    """A branch does not reach the platform (or the base), or is built wrongly."""


class BrokenReferenceError(DescriptionError):
    """A referenced file, URDF link or URDF joint does not exist."""


class URDFChainError(DescriptionError):
    """A URDF does not hold a serial chain between the two links named."""


class UnsupportedJointError(DescriptionError):
    """A URDF joint type gcasing cannot model (floating, planar)."""


class RefusedPathError(DescriptionError):
    """A path written in a file is refused: absolute, leading out of the file's folder
    tree (or of ``--root``), or naming a special file (``/proc``, a device, a FIFO)."""
