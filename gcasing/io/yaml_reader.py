"""Reading YAML as users expect it, and bounded: every YAML file gcasing reads.

Robot descriptions, design files and ``--poses`` YAML (their text read by
:func:`gcasing.io.inputs.read_text`) go through :func:`compose` (then
:func:`construct`; :func:`load` does both), which gives what users expect and keeps a
hostile file bounded:

- scalars as YAML 1.2's core schema reads them: ``3e-1``, ``1E+3`` and ``.5e2`` are
  floats (PyYAML follows YAML 1.1, which reads them as strings); ``0_3``, ``1:30`` and
  ``010`` are not the numbers 3, 90 and 8, and ``yes``, ``no``, ``on``, ``off`` are
  words, not booleans (only ``true`` and ``false`` are);
- a key given twice in one mapping is an error (PyYAML silently keeps the last);
- a document holds at most ``MAX_NODES`` nodes: counted on the parse events before
  the node graph is built (8 MiB of numbers fails in seconds, not after 1.5 GB), then
  with aliases counted each time they are used, so a "billion laughs" file fails at
  once;
- nesting deeper than ``MAX_DEPTH`` is an error, not a RecursionError;
- an integer too large for a float (more than
  :data:`gcasing.io.inputs.MAX_INTEGER_DIGITS` digits, or above 1.8e308) is an error
  naming its key, not an ``OverflowError`` or Python's int-digits limit.

:func:`load_located` also keeps the node graph, whose :func:`line_of` gives the line of
an element. Each problem raises a one-line :class:`~gcasing.errors.DescriptionError`
naming the file and line.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator, Sequence
from typing import Any

import yaml

from gcasing.errors import DescriptionError
from gcasing.io.inputs import _EXCERPT, integer
from gcasing.text import shown

__all__ = ["MAX_DEPTH", "MAX_NODES", "compose", "construct", "line_of", "load", "load_located"]


MAX_NODES = 1_000_000
"""The most YAML nodes a file may hold, each alias counted every time it is used."""

MAX_DEPTH = 100
"""The deepest nesting of mappings and sequences a file may have."""


_INT_TAG = "tag:yaml.org,2002:int"


# YAML 1.2's core schema (yaml.org/spec/1.2.2, section 10.3.2), in place of PyYAML's
# YAML 1.1 resolvers for booleans, integers and floats: no underscores, no sexagesimal
# numbers, no octal without 0o; yes/no/on/off and dates stay strings.
_CORE_12 = [
    ("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), "tTfF"),
    (
        "tag:yaml.org,2002:int",
        re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
        "-+0123456789",
    ),
    (
        "tag:yaml.org,2002:float",
        re.compile(
            r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
            r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
        ),
        "-+0123456789.",
    ),
]


def _loader(base: Any) -> Any:
    class Loader(base):  # type: ignore[misc]
        pass

    replaced = {tag for tag, _, _ in _CORE_12} | {"tag:yaml.org,2002:timestamp"}
    Loader.yaml_implicit_resolvers = {
        first: [(tag, rx) for tag, rx in resolvers if tag not in replaced]
        for first, resolvers in base.yaml_implicit_resolvers.items()
    }
    for tag, regexp, first in _CORE_12:
        Loader.add_implicit_resolver(tag, regexp, list(first))
    Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
    return Loader


def _construct_int(loader: Any, node: yaml.ScalarNode) -> int:
    """A YAML 1.2 integer: decimal (``010`` is ten), ``0o`` octal or ``0x`` hexadecimal."""
    text = str(loader.construct_scalar(node))
    try:
        return integer(text)
    except ValueError as exc:  # refused by _check first, with its key, on compose's graph
        raise yaml.constructor.ConstructorError(None, None, str(exc), node.start_mark) from None


# libyaml's loader where PyYAML was built with it (several times faster), else Python's;
# Python's always for PyYAML's own error messages.
_FAST: Any = _loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader))
_SAFE: Any = _loader(yaml.SafeLoader)


def _error(exc: yaml.YAMLError, file: str) -> DescriptionError:
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        return DescriptionError(f"not valid YAML: {exc.problem}", file=file, line=line)
    return DescriptionError(f"not valid YAML: {exc}", file=file)


def _count_nodes(text: str, file: str) -> None:
    """Refuse a document of more than ``MAX_NODES`` nodes before it is composed (its
    node graph takes about 8 µs and 400 bytes a node), counting parse events; aliases
    are counted once here, every time they are used by :func:`_check`. A YAML error
    stops the count: :func:`compose` reports it."""
    count = 0
    try:
        for event in yaml.parse(text, Loader=_FAST):
            if isinstance(event, yaml.NodeEvent):
                count += 1
                if count > MAX_NODES:
                    mark = event.start_mark
                    raise DescriptionError(
                        f"more than {MAX_NODES} YAML nodes",
                        file=file,
                        line=mark.line + 1 if mark is not None else None,
                    )
    except yaml.YAMLError:
        return


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """The cyclic garbage collector paused while a node graph or its data is built: it
    traverses every live object each time it runs, and runs every few hundred objects
    made, so a graph of 450 000 nodes took 16 s to compose instead of 3 (a 1.8 MB
    design file). A node graph has no cycles the collector is needed for meanwhile."""
    import gc

    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def compose(text: str, file: str) -> yaml.Node | None:
    """The node graph of a YAML document, checked (see the module docstring)."""
    _count_nodes(text, file)
    try:
        try:
            with _collector_paused():
                root = yaml.compose(text, Loader=_FAST)
        except yaml.YAMLError:
            root = yaml.compose(text, Loader=_SAFE)
    except yaml.YAMLError as exc:
        raise _error(exc, file) from None
    except RecursionError:
        raise DescriptionError(
            f"nested too deeply (at most {MAX_DEPTH} levels)", file=file
        ) from None
    if root is not None:
        with _collector_paused():
            _check(root, file)
    return root


def construct(root: yaml.Node | None, file: str) -> Any:
    """The Python data of a checked node graph (an alias is one shared object); a tag
    the safe loader does not know is a one-line error."""
    if root is None:
        return None
    try:
        with _collector_paused():
            return _FAST("").construct_document(root)
    except yaml.YAMLError as exc:
        raise _error(exc, file) from None


def load(text: str, file: str) -> Any:
    """:func:`compose` then :func:`construct`."""
    return construct(compose(text, file), file)


def _check(root: yaml.Node, file: str) -> None:
    """Count nodes (aliases each time), bound the depth, refuse duplicate keys and
    integers a float cannot hold (:func:`integer`)."""
    count = 0
    stack: list[tuple[yaml.Node, int, tuple[Any, ...]]] = [(root, 1, ())]
    while stack:
        node, depth, path = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise DescriptionError(
                f"more than {MAX_NODES} YAML nodes once aliases are expanded (an alias bomb?)",
                file=file,
                line=node.start_mark.line + 1,
            )
        if depth > MAX_DEPTH:
            raise DescriptionError(
                f"nested deeper than {MAX_DEPTH} levels", file=file, line=node.start_mark.line + 1
            )
        if isinstance(node, yaml.MappingNode):
            seen: set[str] = set()
            for key, value in node.value:
                if isinstance(key, yaml.ScalarNode):
                    if key.value in seen:
                        raise DescriptionError(
                            f"key {shown(key.value, limit=_EXCERPT)!r} given twice in one mapping",
                            file=file,
                            line=key.start_mark.line + 1,
                        )
                    seen.add(key.value)
                stack.append((key, depth + 1, path))
                stack.append((value, depth + 1, (*path, key.value)))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, depth + 1, (*path, i)) for i, item in enumerate(node.value))
        elif node.tag == _INT_TAG:
            try:
                integer(node.value)
            except ValueError as exc:
                raise DescriptionError(
                    str(exc),
                    file=file,
                    line=node.start_mark.line + 1,
                    element=".".join(shown(p, limit=_EXCERPT) for p in path) or "document",
                ) from None


def load_located(text: str, file: str) -> tuple[Any, yaml.Node | None]:
    """:func:`load`, and the checked node graph it was built from, where
    :func:`line_of` finds the line of an element when an error needs it."""
    root = compose(text, file)
    return construct(root, file), root


def line_of(root: yaml.Node | None, path: Sequence[Any]) -> int | None:
    """The line of the element at ``path`` (keys and indices from the document's root,
    ``("workspace", "z", 2)``) in the node graph ``root``: a mapping value's is its
    key's; the nearest enclosing element's when the path goes no further."""
    if root is None:
        return None
    node, line = root, root.start_mark.line + 1
    for step in path:
        if isinstance(node, yaml.MappingNode):
            found = next(
                (
                    (k, v)
                    for k, v in node.value
                    if isinstance(k, yaml.ScalarNode)
                    and (k.value == step or str(k.value) == str(step))
                ),
                None,
            )
            if found is None:
                break
            node, line = found[1], found[0].start_mark.line + 1
        elif isinstance(node, yaml.SequenceNode) and isinstance(step, int):
            if not 0 <= step < len(node.value):
                break
            node = node.value[step]
            line = node.start_mark.line + 1
        else:
            break
    return line
