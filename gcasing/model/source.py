"""A robot description file as read: its data, the line of every node, its elements' names.

:class:`_Source` is what the loader (:mod:`gcasing.model.loader`), the parametric
expansion (:mod:`gcasing.model.parametric`) and the URDF legs (:mod:`gcasing.model.urdf`)
read a description through: the data (composed by :mod:`gcasing.io.yaml_reader`), the line
of every node and key, the human name of an element (``leg 'L1', joint 'p1', axis``),
and its numbers, each checked. The size limits (:data:`MAX_LEGS`, :data:`MAX_BRANCHES`,
:data:`MAX_CHAIN_JOINTS`, :data:`MAX_JOINTS`) are checked while the YAML is parsed,
before it is composed; the JSON Schema (:func:`schema`) after it is expanded
(:func:`_validate`), its first error as one line.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np
import yaml

from gcasing._arrays import FloatArray
from gcasing.errors import DescriptionError, InvalidValueError, MissingFieldError, UnknownKeyError
from gcasing.io import inputs, yaml_reader
from gcasing.text import shown

__all__ = ["MAX_BRANCHES", "MAX_CHAIN_JOINTS", "MAX_JOINTS", "MAX_LEGS", "SCHEMA", "schema"]


SCHEMA = "robot.schema.json"
"""File name of the JSON Schema inside the ``gcasing.schemas`` package data."""


MAX_LEGS = 64
"""The most legs a description may have (the largest in ``robots/`` has 6)."""

MAX_BRANCHES = 16
"""The most branches one leg may have."""

MAX_CHAIN_JOINTS = 32
"""The most joints of one chain from the mount to the far body: a leg's shared joints
and one branch's, or the moving joints of a URDF leg (after merges)."""

MAX_JOINTS = 512
"""The most joints a robot may have."""


# The lists of a description whose length is bounded: (path, limit, what they hold); an
# int in a path stands for any index.
_BOUNDED: tuple[tuple[tuple[str | int, ...], int, str], ...] = (
    (("legs",), MAX_LEGS, "legs"),
    (("legs", 0, "branches"), MAX_BRANCHES, "branches in one leg"),
    (("legs", 0, "joints"), MAX_CHAIN_JOINTS, "joints in one chain"),
    (("legs", 0, "branches", 0, "joints"), MAX_CHAIN_JOINTS, "joints in one chain"),
)
# libyaml's event parser where PyYAML has it: counting needs events only.
_EVENTS: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def schema() -> dict[str, Any]:
    """The JSON Schema of the robot format, as a dict."""
    text = resources.files("gcasing.schemas").joinpath(SCHEMA).read_text(encoding="utf-8")
    result: dict[str, Any] = json.loads(text)
    return result


def _bound(path: Sequence[Any]) -> tuple[int, str] | None:
    """The limit on the length of the list at ``path`` and what it holds, if bounded."""
    for pattern, limit, what in _BOUNDED:
        if len(pattern) == len(path) and all(
            isinstance(p, int) if isinstance(q, int) else p == q
            for p, q in zip(path, pattern, strict=True)
        ):
            return limit, what
    return None


def _too_many(what: str, count: str, limit: int, file: str, line: int | None) -> DescriptionError:
    return DescriptionError(f"too many {what}: {count}, at most {limit}", file=file, line=line)


@dataclass
class _Open:
    """A collection open while :func:`_check_sizes` walks the YAML events."""

    path: tuple[Any, ...] | None  # None inside a complex (collection) key
    mapping: bool
    is_key: bool  # the collection is itself a mapping key
    bound: tuple[int, str] | None = None  # a bounded sequence's limit (see _BOUNDED)
    items: int = 0  # a sequence's items so far
    key: Any = None  # a mapping's current key
    wants_key: bool = True  # a mapping's next node is a key


def _check_sizes(text: str, file: str) -> None:
    """Refuse a description with too many legs, branches or joints while parsing it, at
    the first item past a limit: a huge file fails before it is composed (the YAML node
    graph of 8 MiB takes seconds and hundreds of MB). YAML errors are left to compose."""
    stack: list[_Open] = []
    joints = 0
    try:
        for count, event in enumerate(yaml.parse(text, Loader=_EVENTS)):
            if count > yaml_reader.MAX_NODES:
                return  # too many nodes in any case: gcasing.io.inputs refuses the file
            if isinstance(event, yaml.CollectionEndEvent):
                closed = stack.pop()
                if stack and stack[-1].mapping:
                    stack[-1].wants_key = not closed.is_key  # a key's value, or the next key
                continue
            if not isinstance(event, yaml.NodeEvent):
                continue
            opens = isinstance(event, yaml.CollectionStartEvent)
            step: Any = None  # the key or index of the node, when it opens a collection
            is_key = False
            if stack:
                top = stack[-1]
                if top.mapping and top.wants_key:
                    is_key = True
                    top.key = event.value if isinstance(event, yaml.ScalarEvent) else None
                    top.wants_key = opens  # a collection key: wait until it closes
                elif top.mapping:
                    step, top.wants_key = top.key, not opens
                else:
                    step, top.items = top.items, top.items + 1
                    if top.bound is not None:
                        line = event.start_mark.line + 1 if event.start_mark else None
                        limit, what = top.bound
                        if step >= limit:
                            raise _too_many(what, f"{limit + 1} or more", limit, file, line)
                        if what.startswith("joints"):
                            joints += 1
                            if joints > MAX_JOINTS:
                                raise _too_many(
                                    "joints", f"{joints} or more", MAX_JOINTS, file, line
                                )
            if opens:
                parent = stack[-1].path if stack else None
                path: tuple[Any, ...] | None = (
                    () if not stack else None if is_key or parent is None else (*parent, step)
                )
                mapping = isinstance(event, yaml.MappingStartEvent)
                bound = None if path is None or mapping else _bound(path)
                stack.append(_Open(path, mapping, is_key, bound))
    except yaml.YAMLError:
        return


class _Source:
    """The parsed file: data, the line of every node, and how to name an element."""

    def __init__(self, text: str | None, file: str, data: Any = None) -> None:
        """Parse ``text`` (or take ``data``, a description gcasing wrote) and index its
        lines; :func:`gcasing.model.loader._read_source` then expands its parametric
        parts and checks its bounded lists (:meth:`check_lengths`)."""
        self.file = file
        root = None
        if text is not None:
            _check_sizes(text, file)
            # One reader for every YAML input (gcasing.io.inputs): YAML 1.2 numbers, no
            # duplicate keys, bounded aliases and nesting.
            root = yaml_reader.compose(text, file)
            data = yaml_reader.construct(root, file)
        self.data: Any = data  # ``data``: a description gcasing wrote (no lines then)
        self.lines: dict[tuple[Any, ...], int] = {}
        self.key_lines: dict[tuple[Any, ...], int] = {}
        # ("legs", n) of the expanded description -> where that leg is written in the
        # file (a leg pattern's template for its copies): see gcasing.model.parametric.
        self.remap: dict[tuple[Any, ...], tuple[Any, ...]] = {}
        if root is not None:
            self._index(root, ())
        self.overrides: dict[str, float] = {}  # the parameters set for this load

    def check_lengths(self) -> None:
        """The bounded lists of the (expanded) data, exactly: see :func:`_check_sizes`."""
        self._check_lengths(self.data, ())

    def _check_lengths(self, node: Any, path: tuple[Any, ...]) -> None:
        """The bounded lists of the data (aliases expanded), exactly: see _check_sizes."""
        if isinstance(node, list):
            bound = _bound(path)
            if bound is not None and len(node) > bound[0]:
                line = self.line([*path, bound[0]])
                raise _too_many(bound[1], str(len(node)), bound[0], self.file, line)
            items: Iterable[tuple[Any, Any]] = enumerate(node)
        elif isinstance(node, dict):
            items = node.items()
        else:
            return
        for key, value in items:
            if isinstance(value, list | dict) and len(path) < 5:  # the deepest bound list
                self._check_lengths(value, (*path, key))

    def _index(self, node: yaml.Node, path: tuple[Any, ...]) -> None:
        self.lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                key = key_node.value
                self.key_lines[(*path, key)] = key_node.start_mark.line + 1
                self._index(value_node, (*path, key))
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self._index(item, (*path, i))

    def line(self, path: Sequence[Any]) -> int | None:
        path = tuple(path)
        if path[:2] in self.remap:
            path = self.remap[path[:2]] + path[2:]
        while path:
            if path in self.key_lines:
                return self.key_lines[path]
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get(())

    def element(self, path: Sequence[Any]) -> str:
        """Human name of the element at ``path``: ``leg 'L1', joint 'p1', axis``."""
        parts: list[str] = []
        node: Any = self.data
        kinds = {"legs": "leg", "joints": "joint", "branches": "branch", "merge": "merge"}
        pending: str | None = None
        for step in path:
            if isinstance(step, int):
                label = pending or "item"
                name = node[step].get("name") if isinstance(node[step], dict) else None
                if label == "leg" and isinstance(node[step], dict) and "repeat" in node[step]:
                    label = "leg pattern"  # gcasing.model.parametric
                parts.append(f"{label} {name!r}" if name else f"{label} #{step + 1}")
                pending = None
            elif step in kinds and isinstance(node, dict) and isinstance(node.get(step), list):
                pending = kinds[step]
            else:
                parts.append(str(step))
            try:
                node = node[step]
            except (KeyError, IndexError, TypeError):
                break
        if pending:
            parts.append(pending + "s")
        return ", ".join(parts)

    def error(
        self, cls: type[DescriptionError], problem: str, path: Sequence[Any]
    ) -> DescriptionError:
        return cls(problem, file=self.file, line=self.line(path), element=self.element(path))

    def number(self, value: Any, path: Sequence[Any]) -> float:
        """The number at ``path``, through :func:`gcasing.io.inputs.number` (finite, of
        magnitude at most ``MAX_MAGNITUDE``): every number of a description is read here."""
        try:
            return inputs.number(value, self.element(path))
        except ValueError as exc:
            raise InvalidValueError(str(exc), file=self.file, line=self.line(path)) from None

    def vector(self, value: Any, path: Sequence[Any]) -> FloatArray:
        """The vector at ``path`` (three numbers after the schema), each through :meth:`number`."""
        return np.array([self.number(x, path) for x in value], dtype=float)


def _format_value(value: Any) -> str:
    text = json.dumps(value) if not isinstance(value, str) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _validate(source: _Source) -> None:
    import jsonschema

    from gcasing.schemas import first_errors

    errors = first_errors(schema(), source.data)  # bounded: see gcasing.schemas
    if not errors:
        return

    def first_line(error: jsonschema.ValidationError) -> tuple[int, int]:
        return (source.line(list(error.absolute_path)) or 0, -len(error.absolute_path))

    error = min(errors, key=first_line)
    # Descend into the most specific cause of a failed composite check.
    while error.context:
        error = min(error.context, key=first_line)
    path = list(error.absolute_path)
    if error.validator == "required":
        missing = [name for name in error.validator_value if name not in error.instance]
        raise source.error(MissingFieldError, f"missing field {missing[0]!r}", path)
    if error.validator == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = [key for key in error.instance if key not in allowed]
        hint = f" (expected one of: {', '.join(allowed)})" if allowed else ""
        raise source.error(UnknownKeyError, f"unknown key {extra[0]!r}{hint}", [*path, extra[0]])
    if error.validator == "enum":
        choices = ", ".join(str(c) for c in error.validator_value)
        raise source.error(
            InvalidValueError,
            f"invalid value {_format_value(error.instance)} (expected one of: {choices})",
            path,
        )
    if error.validator == "type":
        raise source.error(
            InvalidValueError,
            f"expected {error.validator_value}, got {_format_value(error.instance)}",
            path,
        )
    raise source.error(InvalidValueError, shown(error.message, limit=200), path)
