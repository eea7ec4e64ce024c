"""Mutated robot descriptions: the loader returns a Robot or raises a GcasingError, never
another exception, and no numpy floating-point warning escapes.

Every robot of ``robots/`` and every description of ``tests/data`` that loads is mutated
one place at a time: a value replaced (by another type, 0, a negative, 1e308, NaN, an
infinity, a huge string, an empty or long list), a key deleted, renamed (to an unknown
key or to another key of the format) or given twice, a value wrapped in a list or a
mapping. The mutated document is written as YAML flow text by :func:`emit` (so a key can
be given twice) and loaded with :func:`gcasing.model.loader.load_text`.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcasing.errors import GcasingError
from gcasing.io import yaml_reader
from gcasing.model.loader import load, load_text
from gcasing.model.robot import Robot

ROOT = Path(__file__).resolve().parent.parent
# robots/ holds parametric files (their parameters, define names, expressions and leg
# patterns are mutated); tests/data/explicit their explicit forms (every number of the
# geometry is mutated there too).
CANDIDATES = (
    sorted((ROOT / "robots").glob("*.yaml"))
    + sorted((ROOT / "tests" / "data").glob("*.yaml"))
    + sorted((ROOT / "tests" / "data" / "explicit").glob("*.yaml"))
)

KEYS = (
    "name", "type", "axis", "axes", "point", "attachment", "joints", "branches", "urdf",
    "length", "pitch", "link", "end", "mount", "units", "task", "home", "reference",
    "length_scale", "configuration", "tip_point", "merge", "actuated", "file", "base_link",
    "tip_link", "placement", "position", "rpy", "legs", "source", "z", "unknown_key",
    "parameters", "define", "repeat", "count", "angles", "step", "values", "value", "unit",
)  # fmt: skip
VALUES: tuple[Any, ...] = (
    "text", "", [], {}, None, True, False, 0, -1, -0.5, 1e308, -1e308, 1e-300,
    math.nan, math.inf, -math.inf, "x" * 100_000, [0] * 1000, [[0, 0, 1]] * 3, "R", "SS",
    "3e-1", "0_3", ".nan", 12345678901234567890, "example-robot-data:../../etc",
    "9**9**9", "1/0", "a" * 2000, "sqrt(-1)", "[1, 2]", "rotz(1)", "{i}", "leg{i/0}",
    {"count": 10**9}, {"count": 3, "step": "pi"},
)  # fmt: skip


@dataclass(frozen=True)
class Twice:
    """A mapping written with one of its keys given twice."""

    pairs: tuple[tuple[Any, Any], ...]


def emit(value: Any) -> str:
    """YAML flow text of ``value`` (JSON's syntax, plus .nan and .inf, and Twice)."""
    if isinstance(value, Twice):
        return "{" + ", ".join(f"{emit(k)}: {emit(v)}" for k, v in value.pairs) + "}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{emit(k)}: {emit(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(emit(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    return json.dumps(value)


def paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path of the document below the root, parents before children."""
    out: list[tuple[Any, ...]] = []
    items = (
        value.items()
        if isinstance(value, dict)
        else enumerate(value)
        if isinstance(value, list)
        else ()
    )
    for key, child in items:
        out.append((*prefix, key))
        out.extend(paths(child, (*prefix, key)))
    return out


@cache
def documents() -> tuple[tuple[Path, Any, tuple[tuple[Any, ...], ...]], ...]:
    """The descriptions that load, with their data and places."""
    found = []
    for path in CANDIDATES:
        try:
            load(path)
        except GcasingError:
            continue
        data = yaml_reader.load(path.read_text(encoding="utf-8"), str(path))
        found.append((path, data, tuple(paths(data))))
    return tuple(found)


def mutated(data: Any, path: tuple[Any, ...], kind: str, value: Any) -> Any:
    """``data`` with one mutation at ``path`` (a copy; ``data`` is left alone)."""
    data = copy.deepcopy(data)
    *head, last = path
    parent = data
    for step in head:
        parent = parent[step]
    if kind == "replace":
        parent[last] = value
    elif kind == "string":
        parent[last] = str(parent[last])
    elif kind == "wrap in a list":
        parent[last] = [parent[last]]
    elif kind == "wrap in a mapping":
        parent[last] = {"value": parent[last]}
    elif kind == "delete":
        del parent[last]
    elif isinstance(parent, dict) and kind == "rename":
        key = str(value)
        parent[key if key not in parent else key + "_2"] = parent.pop(last)
    elif isinstance(parent, dict) and kind == "twice":
        pairs = (*parent.items(), (last, value))
        if not head:
            return Twice(pairs)
        grand = data
        for step in head[:-1]:
            grand = grand[step]
        grand[head[-1]] = Twice(pairs)
    return data


KINDS = ("replace", "replace", "replace", "string", "wrap in a list", "wrap in a mapping",
         "delete", "rename", "twice")  # fmt: skip


def test_every_shipped_robot_is_mutated() -> None:
    loaded = {path.name for path, _, _ in documents()}
    assert {p.name for p in (ROOT / "robots").glob("*.yaml")} <= loaded
    assert {"upu-urdf.yaml", "cassie-knee.yaml"} <= loaded
    explicit = {p for p, _, _ in documents() if p.parent.name == "explicit"}
    assert len(explicit) == 6


MUTATION = st.tuples(
    st.integers(min_value=0),  # the place, modulo the document's number of places
    st.sampled_from(KINDS),
    st.one_of(
        st.sampled_from(VALUES),
        st.sampled_from(KEYS),
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(),
        st.text(max_size=8),
    ),
)


@settings(
    max_examples=2200,  # 1500 for 13 documents before the six explicit copies: as many each
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(document=st.integers(min_value=0), mutations=st.lists(MUTATION, min_size=1, max_size=2))
def test_a_mutated_description_loads_or_raises_a_gcasing_error(
    document: int, mutations: list[tuple[int, str, Any]]
) -> None:
    docs = documents()
    path, data, _ = docs[document % len(docs)]
    for place, kind, value in mutations:
        where = paths(data)
        if isinstance(data, Twice) or not where:
            break
        data = mutated(data, where[place % len(where)], kind, value)
    text = emit(data)
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        try:
            robot = load_text(text, file=str(path), base_dir=path.parent)
        except GcasingError as exc:
            assert "\n" not in str(exc)
            return
    assert isinstance(robot, Robot)


@pytest.mark.parametrize("path", [p for p in CANDIDATES if p.parent.name == "robots"], ids=str)
def test_emit_writes_the_same_document(path: Path) -> None:
    data = yaml_reader.load(path.read_text(encoding="utf-8"), str(path))
    assert yaml_reader.load(emit(data), "emitted") == data
