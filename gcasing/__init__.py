"""gcasing: singularity analysis of lower-mobility parallel manipulators.

The method is Kanaan, Wenger, Caro and Chablat, "Singularity analysis of
lower-mobility parallel manipulators using Grassmann–Cayley algebra". The
algebra lives in :mod:`gcasing.screws` (screws and lines in Plücker coordinates)
and :mod:`gcasing.verdict.gca` (brackets, join and meet, the superbracket).
"""

from typing import Any

from gcasing.errors import GcasingError, GeometryError

__all__ = ["GcasingError", "GeometryError", "__version__"]


def __getattr__(name: str) -> Any:
    # The version is read on demand: importlib.metadata costs tens of milliseconds at
    # start-up, which every command would pay.
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("gcasing")
        except PackageNotFoundError:  # pragma: no cover - running from a source tree
            return "0+unknown"
    raise AttributeError(f"module 'gcasing' has no attribute {name!r}")
