"""How a scan cuts a grid into slabs (split from :mod:`gcasing.engine.scan`): how many
leading axes a slab fixes, a slab of named columns, and a result collected like a pool's."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy.typing as npt

Columns = dict[str, npt.NDArray[Any]]  # as gcasing.engine.scan's
SLAB_POSES = 1 << 16
"""A slab of more poses is cut (a slab of the axes after the first few)."""


def slab_depth(shape: Sequence[int]) -> int:
    """How many leading axes the slabs of a grid of ``shape`` fix, as
    :meth:`gcasing.engine.scan.BatchEvaluator.blocks` cuts them: one, or :func:`depth_of`
    for slabs over ``SLAB_POSES`` poses."""
    return depth_of(shape) if math.prod(shape[1:]) > SLAB_POSES else 1


def depth_of(shape: Sequence[int]) -> int:
    """How many leading axes a grid's slabs fix: the fewest (at least one) leaving a
    slab of at most ``SLAB_POSES`` poses."""
    depth = 1
    while depth < len(shape) and math.prod(shape[depth:]) > SLAB_POSES:
        depth += 1
    return depth


def done(value: list[Any]) -> Callable[[], list[Any]]:
    """A result already there, collected like a pool's."""
    return lambda: value


def slabs_of(columns: Columns, size: int) -> Callable[[int], Columns]:
    """Slab ``j`` (``size`` rows) of named columns, as a function of ``j``."""

    def slab(j: int) -> Columns:
        return {k: v[j * size : (j + 1) * size] for k, v in columns.items()}

    return slab
