"""Scan results as columns: rows, blocks of rows, and their CSV columns.

A scan of 10^7 poses cannot keep a Python object a pose. The batched path
(:mod:`gcasing.engine.scan`) hands out :class:`RowBlock` objects instead: consecutive
rows in grid order, the regular ones as numpy columns and the few others (a
singular pose, an unreachable one) as :class:`ScanRow` objects. Consumers
reduce each block as it comes — :class:`gcasing.io.tally.Tally` keeps the summary,
the exit code and the failing rows; :class:`gcasing.io.sections.CsvSection` writes the
rows to a file — so memory stays flat however many poses are asked for.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.text import shown
from gcasing.verdict.analysis import PoseResult, margin_measure, modes_text, passes_margin

__all__ = [
    "CSV_FIXED",
    "PLOT_MEASURES",
    "PlotData",
    "RowBlock",
    "ScanRow",
    "column_types",
    "csv_header",
]

BoolArray = npt.NDArray[np.bool_]

CSV_FIXED = (
    "status",
    "kind",
    "class",
    "det",
    "sigma_ratio",
    "case",
    "message",
    "modes",
    "assembly",
)
ASSEMBLY_MODES = {1: "reference", -1: "other"}
"""A row's ``assembly`` field by the sign of its aspect against the reference pose's
(:func:`gcasing.verdict.analysis.aspect_signs`); none where it is 0."""
_ASSEMBLY_CODES = {mode: code for code, mode in ASSEMBLY_MODES.items()}
REGULAR_REASON = "the governing lines are independent"


@dataclass(frozen=True)
class ScanRow:
    """One pose of a scan: the fields of its CSV row (and the full result when per-pose)."""

    task: dict[str, float]
    status: str
    kind: str
    klass: str | None
    det: float | None
    sigma_ratio: float | None
    condition_values: dict[str, tuple[float, float]] = field(default_factory=dict)
    case: str = ""
    message: str = ""
    result: PoseResult | None = None
    modes: dict[str, str | None] = field(default_factory=dict)
    assembly_mode: str | None = None

    @property
    def reason(self) -> str:
        """Why the verdict holds, or why the pose failed."""
        if self.message:
            return self.message
        return self.result.reason if self.result is not None else REGULAR_REASON

    def conditions(self) -> dict[str, tuple[float, float]]:
        """Condition name → (raw value, unit value)."""
        return self.condition_values

    def measure(self, name: str) -> float:
        """As :meth:`gcasing.verdict.analysis.PoseResult.measure`."""
        return margin_measure(self, name)

    def passes(self, measure: str, margin: float) -> bool:
        """As :meth:`gcasing.verdict.analysis.PoseResult.passes`."""
        return passes_margin(self, measure, margin)

    def to_dict(self) -> dict[str, Any]:
        """The JSON record; poses evaluated per pose carry every key of ``docs/cli.md``."""
        out: dict[str, Any] = self.result.to_dict() if self.result is not None else {}
        out.update(
            task=self.task,
            status=self.status,
            kind=self.kind,
            **{"class": self.klass},
            det=self.det,
            sigma_ratio=self.sigma_ratio,
            conditions={n: raw for n, (raw, _) in self.condition_values.items()},
            conditions_unit={n: unit for n, (_, unit) in self.condition_values.items()},
            case=self.case,
            message=self.message,
            modes=dict(self.modes),
            assembly=self.assembly_mode,
        )
        return out

    @classmethod
    def from_result(cls, result: PoseResult, flip: float = 1.0) -> ScanRow:
        """The row of a per-pose result, its constraint rows turned by ``flip`` (±1)."""
        v = result.verdict
        conditions = result.conditions()
        if flip < 0 and "constraint" in conditions and result.klass == "I":
            raw, unit = conditions["constraint"]
            conditions["constraint"] = (-raw, -unit)
        det = v.det if v is not None else None
        return cls(
            task=result.task,
            status=result.status,
            kind=result.kind,
            klass=result.klass,
            det=None if det is None else det * flip,
            sigma_ratio=v.sigma_ratio if v is not None and v.status == "assembled" else None,
            condition_values=conditions,
            case=result.classification.case() if result.classification is not None else "",
            message=result.message,
            result=result,
            modes=dict(result.modes),
            assembly_mode=result.assembly_mode,
        )


PLOT_MEASURES = ("det", "sigma_ratio", "log-sigma", "condition")
"""What a map's colour field may show besides a condition's name: the signed normalised
det, σmin/σmax, log10 σmin/σmax, the smallest |unit condition|."""
SIGMA_FLOOR = 1e-16  # the σ-ratio a log-sigma map shows at an exactly singular pose


@dataclass(frozen=True)
class PlotData:
    """What a singularity map of a scan draws, one value per pose in grid order.

    ``values`` is the colour field (``measure``, one of :data:`PLOT_MEASURES` or a
    condition name; see :meth:`RowBlock.plot_values`), ``det`` the signed normalised
    det, ``conditions`` each condition's signed unit value (NaN where a row has no such
    condition or none at all) and ``kinds`` each row's kind (``none``, ``actuation``,
    ``constraint``, ``leg``, ``unreachable``, ``invalid``). Gathered block by block,
    it costs a few floats a pose, which a 2-D map can afford.
    """

    measure: str
    values: FloatArray
    det: FloatArray
    conditions: dict[str, FloatArray]
    kinds: npt.NDArray[np.object_]

    def __len__(self) -> int:
        return len(self.values)

    @property
    def signed(self) -> bool:
        """True when the colour field is signed (the det or a condition), its zero level
        a singularity."""
        return self.measure not in PLOT_MEASURES[1:]

    @classmethod
    def concatenate(cls, parts: Sequence[PlotData], measure: str) -> PlotData:
        """The parts one after the other; a condition missing from a part is NaN there."""
        names = sorted(set().union(*(p.conditions for p in parts)))

        def column(p: PlotData, name: str) -> FloatArray:
            return p.conditions[name] if name in p.conditions else np.full(len(p), np.nan)

        def joined(arrays: list[Any], dtype: Any = float) -> Any:
            return np.concatenate(arrays) if arrays else np.zeros(0, dtype=dtype)

        return cls(
            measure,
            joined([p.values for p in parts]),
            joined([p.det for p in parts]),
            {n: joined([column(p, n) for p in parts]) for n in names},
            joined([p.kinds for p in parts], object),
        )


@dataclass
class RowBlock:
    """Consecutive rows of a scan, in grid order, from grid index ``start``.

    Where ``regular`` is true the row was computed by the batch: status
    ``assembled``, kind ``none``, class ``klass``, and its values are in the
    columns. Every other row is in ``others`` (local index → row).
    """

    start: int
    task_names: tuple[str, ...]
    task: FloatArray  # (n, len(task_names))
    regular: BoolArray
    det: FloatArray
    sigma_ratio: FloatArray
    conditions: dict[str, tuple[FloatArray, FloatArray]]  # name → (raw, unit) columns
    klass: str | None = None
    case: str = ""
    others: dict[int, Any] = field(default_factory=dict)  # ScanRow or PoseResult
    modes: dict[str, str | None] = field(default_factory=dict)  # the regular rows' modes
    aspect: FloatArray | None = None  # the regular rows' assembly modes (ASSEMBLY_MODES)

    @classmethod
    def from_rows(
        cls,
        rows: Sequence[Any],
        task_names: Sequence[str],
        start: int = 0,
        modes: dict[str, str | None] | None = None,
    ) -> RowBlock:
        """A block holding ``rows`` as they are (none of them in columns); ``modes``: the
        working modes asked for (leg → mode)."""
        n = len(rows)
        return cls(
            modes=dict(modes or {}),
            start=start,
            task_names=tuple(task_names),
            task=np.zeros((n, len(task_names))),
            regular=np.zeros(n, dtype=bool),
            det=np.full(n, np.nan),
            sigma_ratio=np.full(n, np.nan),
            conditions={},
            others=dict(enumerate(rows)),
        )

    def __len__(self) -> int:
        return len(self.regular)

    def row(self, i: int) -> Any:
        """Row ``i`` of the block as an object (a :class:`ScanRow` for a regular one)."""
        if not self.regular[i]:
            return self.others[i]
        det = float(self.det[i])
        return ScanRow(
            task=dict(zip(self.task_names, self.task[i].tolist(), strict=True)),
            status="assembled",
            kind="none",
            klass=self.klass,
            det=det if math.isfinite(det) else None,
            sigma_ratio=float(self.sigma_ratio[i]),
            condition_values={
                n: (float(raw[i]), float(unit[i])) for n, (raw, unit) in self.conditions.items()
            },
            case=self.case,
            modes=dict(self.modes),
            assembly_mode=self._assembly(i),
        )

    def _assembly(self, i: int) -> str | None:
        return None if self.aspect is None else ASSEMBLY_MODES.get(int(self.aspect[i]))

    def dets(self) -> FloatArray:
        """Every row's signed det in grid order: NaN where it has none."""
        det = np.where(self.regular, self.det, np.nan)
        for i, r in self.others.items():
            if r.status == "assembled" and r.det is not None:
                det[i] = r.det
        return det

    def aspects(self) -> npt.NDArray[np.int8]:
        """Every row's assembly mode as a code of :data:`ASSEMBLY_MODES` (0: none)."""
        out = np.zeros(len(self), dtype=np.int8)
        if self.aspect is not None:
            out[self.regular] = self.aspect[self.regular]
        for i, r in self.others.items():
            out[i] = _ASSEMBLY_CODES.get(getattr(r, "assembly_mode", None) or "", 0)
        return out

    def rows(self) -> list[Any]:
        """Every row of the block as an object, in order."""
        return [self.row(i) for i in range(len(self))]

    def measures(self, name: str) -> FloatArray:
        """Every row's margin measure (:func:`gcasing.verdict.analysis.margin_measure`); NaN where
        there is none."""
        out = np.full(len(self), np.nan)
        reg = self.regular
        units = {n: np.abs(unit) for n, (_, unit) in self.conditions.items()}
        if name == "sigma_ratio":
            out[reg] = self.sigma_ratio[reg]
        elif name == "det":
            out[reg] = np.abs(self.det[reg])
        elif name == "condition":
            if units:
                out[reg] = np.min(np.stack(list(units.values())), axis=0)[reg]
        elif name in units:
            out[reg] = units[name][reg]
        for i, r in self.others.items():
            out[i] = r.measure(name)
        return out

    def passes(self, measure: str, margin: float, values: FloatArray | None = None) -> BoolArray:
        """Which rows pass (:func:`gcasing.verdict.analysis.passes_margin`); ``values`` are
        :meth:`measures` of ``measure`` when the caller has them already."""
        ok = self.regular.copy()
        if margin > 0:
            value = self.measures(measure) if values is None else values
            ok &= np.isfinite(value) & (value >= margin)
        for i, r in self.others.items():
            ok[i] = r.passes(measure, margin)
        return ok

    def plot_values(self, measure: str) -> FloatArray:
        """The colour field of a singularity map (:data:`PLOT_MEASURES`): the signed
        normalised det, a condition's signed unit value, σmin/σmax, its log10, or the
        smallest |unit condition|; NaN where a row has none (unreachable, invalid, or a
        singular row with no det or no such condition)."""
        out = np.full(len(self), np.nan)
        reg = self.regular
        if measure == "det":
            out[reg] = self.det[reg]
        elif measure in ("sigma_ratio", "log-sigma"):
            out[reg] = self.sigma_ratio[reg]
        elif measure == "condition":
            out[reg] = self.measures("condition")[reg]
        elif measure in self.conditions:
            out[reg] = self.conditions[measure][1][reg]
        for i, r in self.others.items():
            if r.status != "assembled":
                continue
            if measure == "det":
                out[i] = np.nan if r.det is None else r.det
            elif measure in ("sigma_ratio", "log-sigma"):
                out[i] = np.nan if r.sigma_ratio is None else r.sigma_ratio
            elif measure == "condition":
                out[i] = r.measure("condition")
            elif measure in r.conditions():
                out[i] = r.conditions()[measure][1]
        if measure == "log-sigma":
            # σmin/σmax = 0 at a singular pose: floored at 1e-16, about the round-off of
            # a unit-scaled matrix, so that the map stays finite there.
            out = np.log10(np.maximum(out, SIGMA_FLOOR))
        return out

    def plot_data(self, measure: str) -> PlotData:
        """What a singularity map draws of this block's rows (see :class:`PlotData`)."""
        n = len(self)
        reg = self.regular
        det = self.dets()
        names = self.condition_names()
        conditions = {}
        for name in names:
            column = np.full(n, np.nan)
            if name in self.conditions:
                column[reg] = self.conditions[name][1][reg]
            conditions[name] = column
        kinds = np.full(n, "none", dtype=object)
        for i, r in self.others.items():
            kinds[i] = r.kind
            if r.status != "assembled":
                continue
            for name, (_, unit) in r.conditions().items():
                conditions[name][i] = unit
        return PlotData(measure, self.plot_values(measure), det, conditions, kinds)

    def condition_names(self) -> set[str]:
        """The names of every condition some row of the block has."""
        names = set(self.conditions) if np.any(self.regular) else set()
        for r in self.others.values():
            names.update(r.conditions())
        return names

    def columns(self, names: Sequence[str]) -> list[Any]:
        """The block's values as Arrow arrays, in the order of :func:`csv_header` with the
        conditions ``names``: float64 (null where the CSV field is empty: NaN, an
        infinity, none) and text as dictionary arrays of strings (the regular rows share
        one value; null where the CSV field is empty; the dictionary holds no null).
        Whole columns: Python runs a row only for the rows of ``others``, once each
        (:func:`_fields`)."""
        import pyarrow as pa

        n = len(self)
        reg = self.regular
        every = bool(reg.all())
        keys = sorted(self.others)
        at = np.array(keys, dtype=np.intp)
        fields = [_fields(self.others[i], self.task_names, names) for i in keys]
        table = list(zip(*fields, strict=True))  # table[k]: column k of the others

        def floats(regular: FloatArray | None, k: int) -> Any:
            if regular is None:
                out = np.full(n, np.nan)
            else:
                out = regular if every else np.where(reg, regular, np.nan)
            if len(at):
                out = out.copy() if out is regular else out  # the block's own is kept
                out[at] = np.array(table[k], dtype=float)  # None: NaN
            finite = np.isfinite(out)
            return pa.array(out, type=pa.float64(), mask=None if finite.all() else ~finite)

        def texts(regular: str | None, k: int, escaped: bool = False) -> Any:
            # ``escaped``: each distinct text through :func:`gcasing.text.shown`, once.
            index = {regular: 0} if regular else {}  # field → code; an empty one is null
            seen: dict[Any, int] = {}  # a row's text → code
            codes = np.full(n, 0 if regular else -1, dtype=np.int32)
            if len(at):
                for text in table[k]:
                    if text not in seen:
                        field = shown(text) if escaped else text
                        seen[text] = index.setdefault(field, len(index)) if field else -1
                codes[at] = [seen[text] for text in table[k]]
            return pa.DictionaryArray.from_arrays(
                pa.array(codes, mask=codes < 0), pa.array(list(index), type=pa.string())
            )

        t, c = len(self.task_names), len(names)
        aspects = self.aspects()
        return [
            *(floats(self.task[:, k], k) for k in range(t)),
            texts("assembled", t),
            texts("none", t + 1),
            texts(self.klass, t + 2),
            floats(self.det, t + 3),
            floats(self.sigma_ratio, t + 4),
            *(floats(self._condition(name, 0), t + 5 + k) for k, name in enumerate(names)),
            *(floats(self._condition(name, 1), t + 5 + c + k) for k, name in enumerate(names)),
            texts(self.case, t + 5 + 2 * c, escaped=True),
            texts(None, t + 6 + 2 * c, escaped=True),
            texts(shown(modes_text(self.modes)), t + 7 + 2 * c, escaped=True),
            pa.DictionaryArray.from_arrays(  # "other", none, "reference" by code -1, 0, 1
                pa.array(aspects.astype(np.int32) + 1, mask=aspects == 0),
                pa.array(["other", "", "reference"], type=pa.string()),
            ),
        ]

    def _condition(self, name: str, part: int) -> FloatArray | None:
        """The regular rows' raw (``part`` 0) or unit (1) values of a condition, if any."""
        return self.conditions[name][part] if name in self.conditions else None

    def joins(self, other: RowBlock) -> bool:
        """True when ``other`` can follow this block in one (:meth:`concatenate`): the
        same task coordinates, class, case, working modes and condition columns."""
        return (
            self.task_names == other.task_names
            and self.klass == other.klass
            and self.case == other.case
            and self.modes == other.modes
            and self.conditions.keys() == other.conditions.keys()
        )

    @classmethod
    def concatenate(cls, blocks: Sequence[RowBlock]) -> RowBlock:
        """The rows of ``blocks`` (each :meth:`joins` the first) one after the other, as
        one block from the first one's ``start`` (``numpy.concatenate`` of the columns)."""
        first = blocks[0]
        if len(blocks) == 1:
            return first
        others: dict[int, Any] = {}
        at = 0
        for b in blocks:
            others.update((at + i, r) for i, r in b.others.items())
            at += len(b)

        def joined(column: Any) -> Any:
            return np.concatenate([column(b) for b in blocks])

        aspect = None
        if any(b.aspect is not None for b in blocks):
            aspect = joined(lambda b: np.zeros(len(b)) if b.aspect is None else b.aspect)
        return cls(
            start=first.start,
            task_names=first.task_names,
            task=joined(lambda b: b.task),
            regular=joined(lambda b: b.regular),
            det=joined(lambda b: b.det),
            sigma_ratio=joined(lambda b: b.sigma_ratio),
            conditions={
                name: (
                    joined(lambda b, name=name: b.conditions[name][0]),
                    joined(lambda b, name=name: b.conditions[name][1]),
                )
                for name in first.conditions
            },
            klass=first.klass,
            case=first.case,
            others=others,
            modes=first.modes,
            aspect=aspect,
        )


def _fields(row: Any, task_names: Sequence[str], names: Sequence[str]) -> list[Any]:
    """A row object's values in the order of :meth:`RowBlock.columns` but the last
    (``None`` where there is none; texts as the row has them, not yet escaped)."""
    task, conditions = row.task, row.conditions()
    pairs = [conditions.get(n, _NO_VALUES) for n in names]
    out = [task.get(t) for t in task_names]
    out += (row.status, row.kind, row.klass, row.det, row.sigma_ratio)
    out += [raw for raw, _ in pairs]
    out += [unit for _, unit in pairs]
    out += (row.case, row.message, modes_text(row.modes))
    return out


_NO_VALUES = (None, None)  # a condition a row does not have: no raw, no unit value


TEXT_COLUMNS = frozenset(("status", "kind", "class", "case", "message", "modes", "assembly"))
"""The fixed columns of text; every other column of a row is a number."""


def csv_header(task_names: Sequence[str], names: Sequence[str]) -> list[str]:
    """The CSV header: task coordinates, fixed columns, raw then unit conditions."""
    return [
        *task_names,
        *CSV_FIXED[:5],
        *names,
        *(f"{n}_unit" for n in names),
        *CSV_FIXED[5:],
    ]


def column_types(task_names: Sequence[str], names: Sequence[str]) -> list[tuple[str, str]]:
    """The columns of :func:`csv_header`, each with its type: ``"text"`` (the fixed
    columns of :data:`TEXT_COLUMNS`) or ``"float"`` (the task, det, σ-ratio and
    conditions)."""
    width = len(task_names)
    return [
        (name, "text" if k >= width and name in TEXT_COLUMNS else "float")
        for k, name in enumerate(csv_header(task_names, names))
    ]
