"""The JSON Schemas of gcasing's file formats (package data), and the one bounded
validation of a file against one of them.

:func:`first_errors` stops after :data:`MAX_ERRORS` errors: the error a file is refused
with is chosen among them (the first by line), so a large file with an error at every
item costs the time of a few errors, not of all of them (a 1.8 MB design with an error
in each of its 60 000 items took 57 s and 3 GB when every error was collected first).
"""

from __future__ import annotations

import itertools
from typing import Any

__all__ = ["MAX_ERRORS", "first_errors"]

MAX_ERRORS = 16
"""The most schema errors collected before one is reported."""


def first_errors(schema: dict[str, Any], instance: Any) -> list[Any]:
    """The first (at most :data:`MAX_ERRORS`) ``jsonschema.ValidationError`` of
    ``instance`` against the Draft 2020-12 ``schema``, in the validator's order; ``[]``
    when it is valid."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema)
    errors = validator.iter_errors(instance)
    try:
        return list(itertools.islice(errors, MAX_ERRORS))
    finally:
        errors.close()
