"""Parametric robot descriptions, expanded into the explicit form the loader reads.

A description may hold a ``parameters`` block (named numbers with units), a
``define`` block (named numbers, vectors and rotations computed in order from the
parameters and the names before them), expressions wherever the format expects a
number or a vector, and leg patterns (``repeat``: legs written once and copied by a
rotation). :func:`expand` evaluates all of it in place on the loader's parsed file,
so the result is an explicit description that goes through the one loader path
(schema, geometry checks) unchanged, and every error still names the line of the
original file: a pattern's copies point at the pattern's lines. The format is
documented in ``docs/parameters.md``; expressions are :mod:`gcasing.model.expressions`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError, InvalidValueError, UnknownKeyError, did_you_mean
from gcasing.io import inputs, yaml_reader
from gcasing.model import expressions
from gcasing.model.expressions import (
    CONSTANTS,
    FUNCTIONS,
    ExpressionError,
    UndefinedNameError,
    Value,
)
from gcasing.model.pattern_copies import _reference_frame, _rotate_leg
from gcasing.model.robot import rotations_about
from gcasing.model.source import MAX_LEGS, _Source, schema

__all__ = ["MAX_EXPRESSIONS", "PARAMETER_UNITS", "PATTERN_VARIABLES", "expand"]

PARAMETER_UNITS = ("m", "mm", "rad", "deg", "1")
"""Units a parameter may declare: the file's length unit, ``rad``, ``deg`` (the value
is converted to radians) or ``1`` (a pure number)."""

PATTERN_VARIABLES = ("i", "angle")
"""Names a leg pattern defines in its copies: the copy's number (1, 2, …) and its
rotation angle (radians)."""

MAX_EXPRESSIONS = 50_000
"""The most expressions one description may evaluate (patterns' copies included)."""

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_FIELD = re.compile(r"\{([^{}]*)\}")
_PARAMETER_KEYS = ("value", "unit", "notes")
_REPEAT_KEYS = ("count", "angles", "step", "start", "axis", "point", "values")


@dataclass
class _Copy:
    """One leg of the expanded list: its data, where it was written, its pattern names."""

    data: Any
    origin: tuple[Any, ...]  # the path of the leg (or pattern template) in the file
    names: dict[str, Value] = field(default_factory=dict)
    words: dict[str, str] = field(default_factory=dict)
    rotation: tuple[FloatArray, FloatArray] | None = None  # (R, point) of a copy


def expand(source: _Source, overrides: Mapping[str, float] | None = None) -> None:
    """Expand the parametric parts of ``source.data`` in place (nothing to do for an
    explicit description, unless ``overrides`` are given: then it must have
    parameters). Legs made by a pattern are mapped to the pattern's lines in
    ``source.remap``. Raises a one-line :class:`DescriptionError` for any problem."""
    if isinstance(source.data, dict):
        _Expander(source).run(source.data, overrides or {})
    elif overrides:
        raise DescriptionError(
            "cannot set parameters: the description has no 'parameters' block",
            file=source.file,
            line=1,
        )


class _Expander:
    def __init__(self, source: _Source) -> None:
        self.source = source
        self.schema = schema()
        self.names: dict[str, Value] = {}
        self.kinds: dict[str, str] = {}  # name -> "parameter" or "name", for messages
        self.later: dict[str, int] = {}  # define names not yet evaluated -> their line
        self.count = 0  # expressions evaluated

    # --- errors ------------------------------------------------------------------------

    def fail(
        self, problem: str, path: Sequence[Any], cls: type[DescriptionError] = InvalidValueError
    ) -> DescriptionError:
        return self.source.error(cls, problem, path)

    # --- the document ------------------------------------------------------------------

    def run(self, data: dict[str, Any], overrides: Mapping[str, float]) -> None:
        if overrides and "parameters" not in data:
            names = ", ".join(repr(n) for n in overrides)
            raise DescriptionError(
                f"cannot set {names}: the description has no 'parameters' block",
                file=self.source.file,
                line=1,
            )
        self.parameters(data.get("parameters"), overrides)
        self.define(data.get("define"))
        data.pop("parameters", None)
        data.pop("define", None)
        properties = self.schema["properties"]
        for key in list(data):
            if key != "legs" and key in properties:
                data[key] = self.walk(properties[key], data[key], (key,), self.names)
        if isinstance(data.get("legs"), list):
            data["legs"] = self.legs(data["legs"], data)

    def parameters(self, raw: Any, overrides: Mapping[str, float]) -> None:
        if raw is None:
            return
        path: tuple[Any, ...] = ("parameters",)
        if not isinstance(raw, dict):
            raise self.fail(f"expected a mapping of names to numbers, got {_show(raw)}", path)
        units = self.source.data.get("units")
        scale: dict[str, float] = {}
        for name, entry in raw.items():
            where = (*path, name)
            self.check_name(name, where)
            value, unit = entry, None
            if isinstance(entry, dict):
                for key in entry:
                    if key not in _PARAMETER_KEYS:
                        raise self.fail(
                            f"unknown key {key!r} (expected one of: {', '.join(_PARAMETER_KEYS)})",
                            (*where, key),
                            UnknownKeyError,
                        )
                if "value" not in entry:
                    raise self.fail("missing field 'value'", where)
                value, unit = entry["value"], entry.get("unit")
                where = (*where, "value")
            if unit is not None:
                if unit not in PARAMETER_UNITS:
                    raise self.fail(
                        f"unknown unit {_show(unit)} (expected one of: "
                        f"{', '.join(PARAMETER_UNITS)})",
                        (*path, name, "unit"),
                    )
                if unit in ("m", "mm") and unit != units:
                    raise self.fail(
                        f"unit {unit!r} is not the file's unit of length {units!r}",
                        (*path, name, "unit"),
                    )
            scale[name] = math.pi / 180 if unit == "deg" else 1.0
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise self.fail(
                    f"a parameter is a number, got {_show(value)} (compute values from "
                    "parameters in the 'define' block)",
                    where,
                )
            self.set(name, self.number(value, where) * scale[name], "parameter")
        for name, value in overrides.items():
            if name not in raw:
                hint = did_you_mean(name, raw)
                raise self.fail(
                    f"cannot set {name!r}: not a parameter of this file "
                    f"({hint + ' ' if hint else ''}parameters: {', '.join(raw) or 'none'})",
                    path,
                )
            try:
                number = inputs.number(value, f"cannot set {name!r}")
            except ValueError as exc:
                raise self.fail(str(exc), path) from None
            self.names[name] = number * scale[name]

    def define(self, raw: Any) -> None:
        if raw is None:
            return
        path: tuple[Any, ...] = ("define",)
        if not isinstance(raw, dict):
            raise self.fail(f"expected a mapping of names to expressions, got {_show(raw)}", path)
        for name in raw:
            self.later[name] = self.source.line((*path, name)) or 0
        for name, entry in raw.items():
            where = (*path, name)
            self.check_name(name, where)
            del self.later[name]
            if isinstance(entry, list):
                if len(entry) != 3:
                    raise self.fail(f"a vector has 3 components, got {len(entry)}", where)
                items = [
                    self.number(self.scalar(x, (*where, k), self.names), (*where, k))
                    for k, x in enumerate(entry)
                ]
                value: Value = np.array(items, dtype=float)
            elif isinstance(entry, str):
                value = self.expression(entry, where, self.names)
            elif isinstance(entry, int | float) and not isinstance(entry, bool):
                value = self.number(entry, where)
            else:
                raise self.fail(
                    f"expected a number, a vector or an expression, got {_show(entry)}", where
                )
            self.set(name, value, "name")

    def check_name(self, name: Any, path: Sequence[Any]) -> None:
        if not isinstance(name, str) or not _NAME.match(name):
            raise self.fail(
                f"{_show(name)} is not a name (letters, digits and _, not first a digit)", path
            )
        if name in FUNCTIONS or name in CONSTANTS:
            what = "function" if name in FUNCTIONS else "constant"
            raise self.fail(f"{name!r} is the name of a {what} of expressions", path)
        if name in self.names:
            raise self.fail(f"{name!r} is defined twice (already a {self.kinds[name]})", path)

    def set(self, name: str, value: Value, what: str) -> None:
        self.names[name] = value
        self.kinds[name] = what

    # --- values ------------------------------------------------------------------------

    def number(self, value: Any, path: Sequence[Any]) -> float:
        try:
            return inputs.number(value, self.source.element(path))
        except ValueError as exc:
            raise InvalidValueError(
                str(exc), file=self.source.file, line=self.source.line(path)
            ) from None

    def expression(self, text: str, path: Sequence[Any], names: Mapping[str, Value]) -> Value:
        self.count += 1
        if self.count > MAX_EXPRESSIONS:
            raise self.fail(f"more than {MAX_EXPRESSIONS} expressions in one description", path)
        try:
            return expressions.evaluate(text, names)
        except UndefinedNameError as exc:
            problem = str(exc)
            if exc.name in self.later:
                problem = (
                    f"undefined name {exc.name!r} (it is defined later, at line "
                    f"{self.later[exc.name]}: a name can use only the names before it)"
                )
            raise self.fail(f"expression {_show(text)}: {problem}", path) from None
        except ExpressionError as exc:
            raise self.fail(f"expression {_show(text)}: {exc}", path) from None

    def scalar(self, value: Any, path: Sequence[Any], names: Mapping[str, Value]) -> Any:
        """A string at a number's place evaluated; anything else left to the loader."""
        if not isinstance(value, str):
            return value
        result = self.expression(value, path, names)
        if not isinstance(result, float):
            raise self.fail(
                f"expression {_show(value)}: expected a number, got a {expressions.kind(result)}",
                path,
            )
        return result

    def vector(self, value: Any, path: Sequence[Any], names: Mapping[str, Value]) -> Any:
        if isinstance(value, list):
            return [self.scalar(x, (*path, k), names) for k, x in enumerate(value)]
        if not isinstance(value, str):
            return value
        result = self.expression(value, path, names)
        if expressions.kind(result) != "vector":
            raise self.fail(
                f"expression {_show(value)}: expected a vector, got a {expressions.kind(result)}",
                path,
            )
        return [float(x) for x in np.asarray(result)]

    def walk(
        self, node: Any, value: Any, path: tuple[Any, ...], names: Mapping[str, Value]
    ) -> Any:
        """``value`` with every string at a place where the schema ``node`` expects a
        number or a vector evaluated (new containers: YAML aliases are not changed)."""
        while isinstance(node, dict) and "$ref" in node:
            name = node["$ref"].rsplit("/", 1)[1]
            if name == "vector":
                return self.vector(value, path, names)
            node = self.schema["$defs"][name]
        if not isinstance(node, dict):
            return value
        if node.get("type") == "number":
            return self.scalar(value, path, names)
        if isinstance(value, dict) and node.get("type") == "object":
            properties = node.get("properties", {})
            extra = node.get("additionalProperties")
            out = {}
            for key, item in value.items():
                sub = properties.get(key, extra if isinstance(extra, dict) else None)
                out[key] = self.walk(sub, item, (*path, key), names) if sub else item
            return out
        if isinstance(value, list) and isinstance(node.get("items"), dict):
            return [self.walk(node["items"], x, (*path, k), names) for k, x in enumerate(value)]
        return value

    # --- legs and patterns -------------------------------------------------------------

    def legs(self, raw: list[Any], data: dict[str, Any]) -> list[Any]:
        copies: list[_Copy] = []
        for j, item in enumerate(raw):
            if isinstance(item, dict) and "repeat" in item:
                copies.extend(self.pattern(item, ("legs", j), MAX_LEGS - len(copies)))
            else:
                copies.append(_Copy(item, ("legs", j)))
        legs = [copy.data for copy in copies]
        self.source.data["legs"] = legs  # names first: errors name the expanded legs
        self.source.remap = {("legs", n): copy.origin for n, copy in enumerate(copies)}
        leg_schema = self.schema["$defs"]["leg"]
        frame = _reference_frame(data)
        for n, copy in enumerate(copies):
            names = {**self.names, **copy.names}
            legs[n] = self.walk(leg_schema, copy.data, ("legs", n), names)
            if copy.rotation is not None and isinstance(legs[n], dict):
                _rotate_leg(legs[n], *copy.rotation, *frame)
        return legs

    def pattern(self, item: dict[str, Any], path: tuple[Any, ...], room: int) -> list[_Copy]:
        for key in item:
            if key not in ("repeat", "legs"):
                raise self.fail(
                    f"unknown key {key!r} of a leg pattern (expected: repeat, legs)",
                    (*path, key),
                    UnknownKeyError,
                )
        repeat, templates = item["repeat"], item.get("legs")
        where = (*path, "repeat")
        if not isinstance(repeat, dict):
            raise self.fail(f"expected a mapping (count, step, ...), got {_show(repeat)}", where)
        if not isinstance(templates, list) or not templates:
            raise self.fail("a leg pattern needs 'legs': the legs to repeat", path)
        for key in repeat:
            if key not in _REPEAT_KEYS:
                hint = did_you_mean(str(key), _REPEAT_KEYS)
                raise self.fail(
                    f"unknown key {key!r} ({hint + ' ' if hint else ''}expected one of: "
                    f"{', '.join(_REPEAT_KEYS)})",
                    (*where, key),
                    UnknownKeyError,
                )
        for name in PATTERN_VARIABLES:
            if name in self.names:
                raise self.fail(
                    f"the pattern variable {name!r} would hide the {self.kinds[name]} {name!r}",
                    where,
                )
        count, angles_raw = self.pattern_count(repeat, where)
        total = count * len(templates)
        if total > room:
            raise self.fail(
                f"too many legs: the pattern makes {count} × {len(templates)} = {total} legs, "
                f"and at most {room} more fit (a description has at most 64 legs)",
                (*where, "count" if "count" in repeat else "angles"),
            )
        budget = yaml_reader.MAX_NODES // count
        if _size(templates, budget) > budget:
            raise self.fail(
                f"the pattern's copies would hold more than {yaml_reader.MAX_NODES} YAML nodes",
                path,
            )
        if angles_raw is not None:
            angles = [
                self.number(
                    self.scalar(a, (*where, "angles", k), self.names), (*where, "angles", k)
                )
                for k, a in enumerate(angles_raw)
            ]
        else:
            start = self.pattern_number(repeat, "start", 0.0, where)
            step = self.pattern_number(repeat, "step", 2 * math.pi / count, where)
            angles = [start + k * step for k in range(count)]
        axis = self.pattern_vector(repeat, "axis", (0.0, 0.0, 1.0), where)
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise self.fail("the rotation axis must be non-zero", (*where, "axis"))
        point = self.pattern_vector(repeat, "point", (0.0, 0.0, 0.0), where)
        values = self.pattern_values(repeat.get("values"), count, (*where, "values"))
        rotations = rotations_about(axis / norm, np.array(angles))
        copies = []
        for k in range(count):
            names: dict[str, Value] = {"i": float(k + 1), "angle": angles[k]}
            words: dict[str, str] = {}
            for name, column in values.items():
                entry = column[k]
                if isinstance(entry, str):
                    words[name] = entry
                else:
                    names[name] = entry
            for t, template in enumerate(templates):
                origin = (*path, "legs", t)
                data = self.renamed(_copy(template), origin, {**self.names, **names}, words, k)
                copies.append(_Copy(data, origin, names, words, (rotations[k], point)))
        return copies

    def pattern_count(
        self, repeat: dict[str, Any], where: tuple[Any, ...]
    ) -> tuple[int, list[Any] | None]:
        """The number of copies of a pattern (its ``count``, or the number of its
        ``angles``, which must agree when both are given) and its ``angles`` as written."""
        angles_raw = repeat.get("angles")
        if angles_raw is not None:
            if not isinstance(angles_raw, list) or not angles_raw:
                raise self.fail(f"expected a list of angles, got {_show(angles_raw)}", where)
            count = len(angles_raw)
        if "count" in repeat:
            value = self.scalar(repeat["count"], (*where, "count"), self.names)
            number = self.number(value, (*where, "count"))
            if not number.is_integer() or number < 1:
                raise self.fail(
                    f"a count is a positive integer, got {_show(value)}", (*where, "count")
                )
            if angles_raw is not None and int(number) != count:
                raise self.fail(f"count {int(number)} but {count} angles", (*where, "count"))
            count = int(number)
        elif angles_raw is None:
            raise self.fail("missing field 'count' (or 'angles')", where)
        return count, angles_raw

    def pattern_number(
        self, repeat: dict[str, Any], key: str, default: float, where: tuple[Any, ...]
    ) -> float:
        if key not in repeat:
            return default
        value = self.scalar(repeat[key], (*where, key), self.names)
        return self.number(value, (*where, key))

    def pattern_vector(
        self,
        repeat: dict[str, Any],
        key: str,
        default: tuple[float, float, float],
        where: tuple[Any, ...],
    ) -> FloatArray:
        if key not in repeat:
            return np.array(default)
        value = self.vector(repeat[key], (*where, key), self.names)
        if not isinstance(value, list) or len(value) != 3:
            raise self.fail(f"expected a vector of 3 numbers, got {_show(value)}", (*where, key))
        return np.array([self.number(x, (*where, key, k)) for k, x in enumerate(value)])

    def pattern_values(
        self, raw: Any, count: int, where: tuple[Any, ...]
    ) -> dict[str, list[float | str]]:
        if raw is None:
            return {}
        if not isinstance(raw, dict):
            raise self.fail(f"expected a mapping of names to lists, got {_show(raw)}", where)
        out: dict[str, list[float | str]] = {}
        for name, column in raw.items():
            self.check_name(name, (*where, name))
            if name in PATTERN_VARIABLES:
                raise self.fail(f"{name!r} is a pattern variable already", (*where, name))
            if not isinstance(column, list) or len(column) != count:
                raise self.fail(
                    f"expected a list of {count} values (one a copy), got {_show(column)}",
                    (*where, name),
                )
            out[name] = [
                x
                if isinstance(x, str)
                else self.number(self.scalar(x, (*where, name, k), self.names), (*where, name, k))
                for k, x in enumerate(column)
            ]
        return out

    def renamed(
        self,
        leg: Any,
        origin: tuple[Any, ...],
        names: Mapping[str, Value],
        words: Mapping[str, str],
        k: int,
    ) -> Any:
        """The template ``leg`` with ``{...}`` fields of its names filled in (copy ``k``)."""
        if not isinstance(leg, dict):
            return leg
        if "urdf" in leg:
            raise self.fail(
                "a leg from a URDF cannot be repeated (its joint names are the URDF's)",
                (*origin, "urdf"),
            )

        def fill(holder: Any, path: tuple[Any, ...]) -> None:
            if isinstance(holder, dict) and isinstance(holder.get("name"), str):
                holder["name"] = self.filled(holder["name"], (*path, "name"), names, words, k)

        fill(leg, origin)
        for key in ("joints", "branches"):
            holders = leg.get(key)
            for b, holder in enumerate(holders if isinstance(holders, list) else []):
                fill(holder, (*origin, key, b))
                joints = holder.get("joints") if isinstance(holder, dict) else None
                if key == "branches" and isinstance(joints, list):
                    for j, joint in enumerate(joints):
                        fill(joint, (*origin, key, b, "joints", j))
        return leg

    def filled(
        self,
        text: str,
        path: tuple[Any, ...],
        names: Mapping[str, Value],
        words: Mapping[str, str],
        k: int,
    ) -> str:
        def field(match: re.Match[str]) -> str:
            inner = match.group(1).strip()
            if inner in words:
                return words[inner]
            value = self.expression(inner, path, names)
            if not isinstance(value, float) or not value.is_integer():
                raise self.fail(
                    f"name {_show(text)}, copy {k + 1}: {{{inner}}} is not a whole number "
                    f"or a word, got {value!r}",
                    path,
                )
            return str(int(value))

        result = _FIELD.sub(field, text)
        if "{" in result or "}" in result:
            raise self.fail(f"name {_show(text)}: unmatched brace", path)
        return result


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _copy(value: Any) -> Any:
    """A deep copy that does not share YAML aliases (each copy is rotated once)."""
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


def _size(value: Any, limit: int) -> int:
    """Nodes of ``value`` (aliases counted each time), counting stopped past ``limit``."""
    count, stack = 0, [value]
    while stack and count <= limit:
        item = stack.pop()
        count += 1
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return count
