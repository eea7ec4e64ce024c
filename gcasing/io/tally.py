"""A scan's tally: its counts, smallest margin and failing rows, block by block.

:class:`Tally` reduces the :class:`gcasing.io.rows.RowBlock` objects of a scan as they
come (the summary, the exit code, the failing rows a gate reports), so memory stays
flat however many poses are asked for.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing.io.rows import RowBlock

__all__ = ["Tally"]

BoolArray = npt.NDArray[np.bool_]


class Tally:
    """Counts, smallest margin and failing rows of a scan, block by block.

    ``keep`` caps how many failing rows are kept (``None``: all of them).
    """

    def __init__(self, measure: str, margin: float, keep: int | None = None) -> None:
        self.measure = measure
        self.margin = margin
        self.keep = keep
        self.poses = 0
        self.kinds: Counter[str] = Counter()
        self.failing = 0
        self.failing_rows: list[Any] = []
        self._smallest: tuple[float, Any] | None = None
        self.mode_changes = 0
        """Assembled rows in other working modes than the ones asked for."""
        self.line: int | None = None
        """The length of a grid's last axis of more than one value: rows ``i`` and
        ``i + 1`` of one such line are neighbours (set by a grid scan; ``None``: no
        neighbours, no crossings counted)."""
        self.crossings = 0
        """Neighbouring rows along a grid's last axis whose det has opposite signs: a
        singular set crossed between them."""
        self.assembly_changes = 0
        """Neighbouring rows (as for ``crossings``) in the reference and the other
        assembly mode: an actuation singularity crossed between them."""
        self.crossed: list[tuple[dict[str, float], dict[str, float]]] = []
        self._last: tuple[int, float, int, dict[str, float]] | None = None  # the row before

    def add(self, block: RowBlock) -> None:
        """Count the rows of ``block``."""
        self.poses += len(block)
        regular = int(np.count_nonzero(block.regular))
        if regular:
            self.kinds["none"] += regular
        self.kinds.update(r.kind for r in block.others.values())
        self.mode_changes += sum(
            1
            for r in block.others.values()
            if r.status == "assembled"
            and any(
                r.modes.get(leg) != m
                for leg, m in (getattr(r, "asked_modes", None) or block.modes).items()
                if m is not None
            )
        )
        if self.line is not None:
            self._cross(block)
        values = block.measures(self.measure)
        finite = np.isfinite(values)
        if np.any(finite):
            i = int(np.argmin(np.where(finite, values, np.inf)))
            if self._smallest is None or values[i] < self._smallest[0]:
                self._smallest = (float(values[i]), block.row(i))
        ok = block.passes(self.measure, self.margin, values)
        bad = np.flatnonzero(~ok)
        self.failing += len(bad)
        room = len(bad) if self.keep is None else max(0, self.keep - len(self.failing_rows))
        self.failing_rows += [block.row(int(i)) for i in bad[:room]]

    def _cross(self, block: RowBlock) -> None:
        """Count the neighbouring pairs of ``block`` (and of its first row with the row
        before it) across which det or the assembly mode changes sign."""
        assert self.line is not None
        n = len(block)
        if not n:
            return
        det, aspect = block.dets(), block.aspects()
        index = block.start + np.arange(n)
        last = self._last
        joined = last is not None and last[0] == block.start - 1
        if joined:
            assert last is not None
            det, aspect = np.r_[last[1], det], np.r_[np.int8(last[2]), aspect]
            index = np.r_[last[0], index]
        neighbours = index[1:] % self.line != 0
        crossing = neighbours & (det[:-1] * det[1:] < 0)  # NaN compares false
        self.crossings += int(np.count_nonzero(crossing))
        self.assembly_changes += int(
            np.count_nonzero(neighbours & (aspect[:-1].astype(int) * aspect[1:] == -1))
        )
        for k in np.flatnonzero(crossing)[: max(0, 10 - len(self.crossed))].tolist():
            i = k + 1 - int(joined)  # the later pose's row in the block
            before = last[3] if i == 0 and last is not None else block.row(i - 1).task
            self.crossed.append((dict(before), dict(block.row(i).task)))
        self._last = (int(index[-1]), float(det[-1]), int(aspect[-1]), block.row(n - 1).task)

    def add_rows(self, rows: Iterable[Any], task_names: Sequence[str]) -> Tally:
        """Count row objects; returns the tally."""
        self.add(RowBlock.from_rows(list(rows), task_names))
        return self

    @property
    def passed(self) -> bool:
        """True when every row passes."""
        return self.failing == 0

    def summary(self) -> dict[str, Any]:
        """Counts by kind and the pose of smallest margin (``docs/cli.md``)."""
        kinds = self.kinds
        smallest = None
        if self._smallest is not None:
            value, row = self._smallest
            smallest = {"task": row.task, "value": value, "kind": row.kind}
        return {
            "poses": self.poses,
            "by_kind": dict(sorted(kinds.items())),
            "singular": sum(
                n for k, n in kinds.items() if k in ("actuation", "constraint", "leg")
            ),
            "unreachable": kinds.get("unreachable", 0),
            "invalid": kinds.get("invalid", 0),
            "measure": self.measure,
            "smallest_margin": smallest,
            "mode_changes": self.mode_changes,
            **(
                {
                    "crossings": self.crossings,
                    "assembly_changes": self.assembly_changes,
                    "crossed": [{"from": a, "to": b} for a, b in self.crossed],
                }
                if self.line is not None
                else {}
            ),
        }
