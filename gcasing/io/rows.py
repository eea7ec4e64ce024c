"""Scan results as columns: blocks of rows, their tally, and their CSV text.

A scan of 10^7 poses cannot keep a Python object a pose. The batched path
(:mod:`gcasing.engine.scan`) hands out :class:`RowBlock` objects instead: consecutive
rows in grid order, the regular ones as numpy columns and the few others (a
singular pose, an unreachable one) as :class:`ScanRow` objects. Consumers
reduce each block as it comes — :class:`Tally` keeps the summary, the exit code
and the failing rows; :class:`CsvSection` writes the rows to a file — so memory
stays flat however many poses are asked for.
"""

from __future__ import annotations

import csv
import math
import os
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import numpy.typing as npt

from gcasing._arrays import FloatArray
from gcasing.io import outputs
from gcasing.text import shown
from gcasing.verdict.analysis import PoseResult, margin_measure, modes_text, passes_margin

__all__ = [
    "CSV_FIXED",
    "PLOT_MEASURES",
    "CsvSection",
    "ParquetSection",
    "PlotData",
    "RowBlock",
    "ScanRow",
    "Tally",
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
        conditions ``names``: float64 (null where the CSV field is empty) and text as
        dictionary arrays (a block's regular rows share one value; null where the CSV
        field is empty)."""
        import pyarrow as pa

        n = len(self)
        reg = self.regular
        others = sorted(self.others.items())

        def floats(regular: FloatArray | None, value: Any) -> Any:
            out = np.full(n, np.nan)
            if regular is not None:
                out[reg] = regular[reg]
            for i, r in others:
                v = value(r)
                out[i] = np.nan if v is None else v
            return pa.array(out, type=pa.float64(), mask=~np.isfinite(out))

        def texts(regular: str | None, value: Any) -> Any:
            # Codes into the distinct values: 0 the regular rows' value.
            values: list[str | None] = [regular or None]
            codes = np.zeros(n, dtype=np.int32)
            for i, r in others:
                text = value(r) or None
                if text not in values:
                    values.append(text)
                codes[i] = values.index(text)
            null = np.array([v is None for v in values])[codes]
            return pa.DictionaryArray.from_arrays(
                pa.array(codes, mask=null), pa.array(values, type=pa.string())
            )

        conditions = {i: r.conditions() for i, r in others}

        def condition(name: str, part: int) -> Any:
            column = self.conditions[name][part] if name in self.conditions else None
            out = np.full(n, np.nan) if column is None else np.where(reg, column, np.nan)
            for i, _ in others:
                if name in conditions[i]:
                    out[i] = conditions[i][name][part]
            return pa.array(out, type=pa.float64(), mask=~np.isfinite(out))

        aspects = self.aspects()
        return [
            *(
                floats(self.task[:, k], lambda r, t=t: r.task.get(t))
                for k, t in enumerate(self.task_names)
            ),
            texts("assembled", lambda r: r.status),
            texts("none", lambda r: r.kind),
            texts(self.klass, lambda r: r.klass),
            floats(self.det, lambda r: r.det),
            floats(self.sigma_ratio, lambda r: r.sigma_ratio),
            *(condition(name, 0) for name in names),
            *(condition(name, 1) for name in names),
            texts(self.case, lambda r: shown(r.case)),
            texts(None, lambda r: shown(r.message)),
            texts(shown(modes_text(self.modes)), lambda r: shown(modes_text(r.modes))),
            pa.DictionaryArray.from_arrays(  # "other", none, "reference" by code -1, 0, 1
                pa.array(aspects.astype(np.int32) + 1, mask=aspects == 0),
                pa.array(["other", "", "reference"], type=pa.string()),
            ),
        ]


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


class CsvSection:
    """One robot's CSV rows, written block by block to a temporary file.

    The header needs every condition name, which the batch knows (``names``) but a
    row evaluated per pose may add to. Lines go out with ``names``
    (:func:`gcasing.io.csvtext.csv_lines` of :meth:`RowBlock.columns`); rows that have
    others are kept, and :meth:`write_to` then reads the lines back typed and writes them
    with the full set, the new columns given as the Parquet rows' are (:func:`_widened`).
    """

    def __init__(self, task_names: Sequence[str], names: Iterable[str], directory: Path) -> None:
        self.task_names = tuple(task_names)
        self.names = sorted(set(names))
        self._extra: dict[int, Any] = {}  # row number → row with conditions beyond names
        self._rows = 0
        fd, self.path = outputs.temporary(directory, ".csv.part")
        self._file: IO[bytes] = os.fdopen(fd, "wb")

    def add(self, block: RowBlock) -> None:
        """Write the lines of ``block``."""
        from gcasing.io.csvtext import csv_lines

        for i, r in block.others.items():
            if not set(r.conditions()) <= set(self.names):
                self._extra[self._rows + i] = r
        if len(block):
            self._file.write(csv_lines(block.columns(self.names)))
        self._rows += len(block)

    def write_to(self, out: IO[str]) -> None:
        """Write the header and every line to ``out``, and remove the temporary file."""
        self._file.close()
        names = sorted(set(self.names).union(*(r.conditions() for r in self._extra.values())))
        csv.writer(out, lineterminator="\n").writerow(csv_header(self.task_names, names))
        if names == self.names:
            with open(self.path, encoding="utf-8", newline="") as body:
                for chunk in iter(lambda: body.read(1 << 20), ""):
                    out.write(chunk)
        elif self._rows:
            self._widen_to(out, names)
        self.discard()

    def _widen_to(self, out: IO[str], names: list[str]) -> None:
        import pyarrow.csv as pcsv

        from gcasing.io.csvtext import csv_lines

        header = csv_header(self.task_names, self.names)
        types = dict(zip(header, parquet_schema(self.task_names, self.names).types, strict=True))
        reader = pcsv.open_csv(
            self.path,
            read_options=pcsv.ReadOptions(column_names=header),
            parse_options=pcsv.ParseOptions(newlines_in_values=True),
            convert_options=pcsv.ConvertOptions(column_types=types, strings_can_be_null=True),
        )
        schema, start = parquet_schema(self.task_names, names), 0
        for batch in reader:
            wide = _widened(batch, start, self.names, names, self._extra, schema)
            out.write(csv_lines(wide.columns).decode("utf-8"))
            start += batch.num_rows

    def discard(self) -> None:
        """Remove the temporary file (after an error, or once written)."""
        if not self._file.closed:
            self._file.close()
        outputs.discard(self.path)


class ParquetSection:
    """One robot's rows as a Parquet file, written block by block to a temporary file
    (:class:`gcasing.io.parquet.ParquetRows`, the one Parquet writer).

    The columns and their order are the CSV's (:func:`column_types`): floats as
    float64, text as strings, an empty CSV field a null. As for :class:`CsvSection`,
    a row evaluated per pose may have conditions beyond ``names``: its row is kept, and
    :meth:`write_to` then adds their columns (null in the other rows). Blocks are
    gathered into row groups of about ``group_rows`` rows, so memory stays flat.
    """

    def __init__(
        self,
        task_names: Sequence[str],
        names: Iterable[str],
        directory: Path,
        group_rows: int = 1 << 17,
    ) -> None:
        from gcasing.io.parquet import ParquetRows

        self.task_names = tuple(task_names)
        self.names = sorted(set(names))
        self.group_rows = group_rows
        self._extra: dict[int, Any] = {}  # row number → row with conditions beyond names
        self._rows = ParquetRows(column_types(self.task_names, self.names), directory, group_rows)
        self.path = self._rows.path

    def add(self, block: RowBlock) -> None:
        """Write the rows of ``block`` (once a row group's worth is gathered)."""
        for i, r in block.others.items():
            if not set(r.conditions()) <= set(self.names):
                self._extra[self._rows.rows + i] = r
        if not len(block):
            return
        self._rows.add(block.columns(self.names))

    def finish(self) -> Path:
        """The whole file, finished: a temporary file in the section's folder
        (:func:`gcasing.io.outputs.temporary`), for the caller to rename into place
        (:func:`gcasing.io.outputs.commit`); the section's other temporary file is removed."""
        import pyarrow.parquet as pq

        self._rows.close()
        names = sorted(set(self.names).union(*(r.conditions() for r in self._extra.values())))
        if names == self.names:
            return self.path
        # Conditions beyond the batch's: the new columns are added, null but in the
        # rows that have them, a row group at a time.
        schema = parquet_schema(self.task_names, names)
        fd, wider = outputs.temporary(self.path.parent, ".parquet.part")
        try:
            with os.fdopen(fd, "wb") as f, pq.ParquetWriter(f, schema) as writer:
                start = 0
                for batch in pq.ParquetFile(self.path).iter_batches(batch_size=self.group_rows):
                    writer.write_batch(
                        _widened(batch, start, self.names, names, self._extra, schema)
                    )
                    start += batch.num_rows
        except BaseException:
            outputs.discard(wider)
            raise
        finally:
            self.discard()
        return wider

    def discard(self) -> None:
        """Remove the temporary file (after an error, or once written)."""
        self._rows.discard()


def parquet_schema(task_names: Sequence[str], names: Sequence[str]) -> Any:
    """The Parquet schema of :func:`column_types`: float64 and string columns."""
    from gcasing.io.parquet import schema

    return schema(column_types(task_names, names))


def _widened(
    batch: Any,
    start: int,
    names: Sequence[str],
    wider: Sequence[str],
    extra: Mapping[int, Any],
    schema: Any,
) -> Any:
    """A record batch of rows from row ``start`` with the condition columns ``wider``
    instead of ``names``: a new column is null but in the rows of ``extra`` (row number
    → row) that have its condition."""
    import pyarrow as pa

    n = batch.num_rows
    rows = [(i - start, r) for i, r in extra.items() if start <= i < start + n]
    columns = {}
    for part, suffix in ((0, ""), (1, "_unit")):
        for name in wider:
            if name in names:
                continue
            column = np.full(n, np.nan)
            for i, r in rows:
                conditions = r.conditions()
                if name in conditions:
                    column[i] = conditions[name][part]
            columns[name + suffix] = _arrow(np.where(np.isfinite(column), column, np.nan))
    arrays = [columns[f.name] if f.name in columns else batch.column(f.name) for f in schema]
    return pa.RecordBatch.from_arrays(arrays, schema=schema)


def _arrow(column: npt.NDArray[Any]) -> Any:
    """A column of :meth:`RowBlock.columns` as an Arrow array (NaN and ``None`` null)."""
    import pyarrow as pa

    if column.dtype == object:
        return pa.array(column, type=pa.string())
    return pa.array(column, type=pa.float64(), mask=np.isnan(column))
