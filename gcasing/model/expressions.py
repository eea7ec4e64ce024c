"""Expressions of parametric robot descriptions, evaluated by a whitelisted ``ast`` walk.

A robot file may write an expression wherever it expects a number or a vector
(``docs/parameters.md``): ``sqrt(L**2 - (R - r)**2)``, ``rotz(angle) @ [a, 0, 0]``,
``normalize(cross(u1, B - A))``. The text is parsed by :func:`ast.parse` and walked
here; nothing is compiled or run by Python, and only the nodes, operators and
functions listed below are accepted. Cost is bounded before evaluation: at most
:data:`MAX_CHARS` characters, :data:`MAX_NODES` syntax nodes and :data:`MAX_DEPTH`
levels of nesting. Every number an expression makes — constants, intermediate
results and the value — goes through :func:`gcasing.io.inputs.number` (finite, of
magnitude at most 1e9), and a power whose result would be larger is refused from
the logarithms of its operands before it is computed.

Values are scalars (``float``), vectors (shape (3,)) and rotation matrices (shape
(3, 3), from ``rotx``, ``roty``, ``rotz``, ``rot``). Each problem raises
:class:`ExpressionError` with a one-line message; the loader adds the file, the line
and the element.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from gcasing._arrays import FloatArray
from gcasing.errors import did_you_mean
from gcasing.io import inputs
from gcasing.model.robot import rotations_about

__all__ = [
    "CONSTANTS",
    "FUNCTIONS",
    "MAX_CHARS",
    "MAX_DEPTH",
    "MAX_NODES",
    "ExpressionError",
    "UndefinedNameError",
    "Value",
    "evaluate",
    "kind",
]

MAX_CHARS = 1000
"""The longest expression read (characters)."""

MAX_NODES = 200
"""The most terms of one expression: constants, names, operations, calls and vectors
(``2 * a + 1`` has 5)."""

MAX_DEPTH = 40
"""The deepest nesting of one expression's syntax tree (Python's parser itself refuses
more than 200 nested parentheses)."""

_ACOS_SLACK = 1e-12  # asin/acos accept |x| <= 1 + this (a dot of unit vectors rounds)

Value = float | FloatArray
"""A scalar, a vector (shape (3,)) or a rotation matrix (shape (3, 3))."""

CONSTANTS: dict[str, float] = {"pi": math.pi}
"""Names every expression knows."""


class ExpressionError(ValueError):
    """An expression cannot be read or evaluated; the message is one line."""


class UndefinedNameError(ExpressionError):
    """An expression uses a name that is not defined (``name`` says which)."""

    def __init__(self, message: str, name: str) -> None:
        super().__init__(message)
        self.name = name


def kind(value: Value) -> str:
    """``"number"``, ``"vector"`` or ``"matrix"``."""
    if isinstance(value, float):
        return "number"
    return "vector" if value.shape == (3,) else "matrix"


def _show(node: ast.AST) -> str:
    text = ast.unparse(node)
    return text if len(text) <= 60 else text[:57] + "..."


def _number(value: float, node: ast.AST) -> float:
    """``value`` through the project's one number check, or an error naming ``node``."""
    try:
        return inputs.number(value, "")
    except ValueError:
        pass
    try:
        inputs.number(value, _show(node))
    except ValueError as exc:
        raise ExpressionError(str(exc)) from None
    raise AssertionError("unreachable")  # pragma: no cover


def _checked(value: Value, node: ast.AST) -> Value:
    if isinstance(value, float):
        return _number(value, node)
    for x in value.flat:
        _number(float(x), node)
    return value


def _scalar(value: Value, what: str) -> float:
    if not isinstance(value, float):
        raise ExpressionError(f"{what}: expected a number, got a {kind(value)}")
    return value


def _vector(value: Value, what: str) -> FloatArray:
    if isinstance(value, float) or value.shape != (3,):
        raise ExpressionError(f"{what}: expected a vector, got a {kind(value)}")
    return value


def _domain(name: str, low: float, high: float) -> Callable[[float], float]:
    function = getattr(math, name)

    def checked(x: float) -> float:
        if not low - _ACOS_SLACK <= x <= high + _ACOS_SLACK:
            raise ExpressionError(f"{name}({x!r}): outside [{low:g}, {high:g}]")
        return float(function(min(max(x, low), high)))

    return checked


def _sqrt(x: float) -> float:
    if x < 0:
        raise ExpressionError(f"sqrt of a negative number, {x!r}")
    return math.sqrt(x)


def _normalize(v: FloatArray) -> FloatArray:
    norm = float(np.linalg.norm(v))
    if norm == 0.0:
        raise ExpressionError("normalize of a zero vector")
    return v / norm


def _rot(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation by ``angle`` about ``axis`` (normalised):
    :func:`gcasing.model.robot.rotations_about`."""
    rotation: FloatArray = rotations_about(_normalize(axis), np.array([angle]))[0]
    return rotation


_X, _Y, _Z = np.eye(3)

# name: (argument kinds, function). "s" a number, "v" a vector.
FUNCTIONS: dict[str, tuple[str, Callable[..., Value]]] = {
    "sqrt": ("s", _sqrt),
    "sin": ("s", math.sin),
    "cos": ("s", math.cos),
    "tan": ("s", math.tan),
    "asin": ("s", _domain("asin", -1.0, 1.0)),
    "acos": ("s", _domain("acos", -1.0, 1.0)),
    "atan": ("s", math.atan),
    "atan2": ("ss", math.atan2),
    "radians": ("s", math.radians),
    "degrees": ("s", math.degrees),
    "abs": ("s", abs),
    "cross": ("vv", lambda u, v: np.cross(u, v)),
    "dot": ("vv", lambda u, v: float(np.dot(u, v))),
    "norm": ("v", lambda v: float(np.linalg.norm(v))),
    "normalize": ("v", _normalize),
    "rotx": ("s", lambda t: _rot(_X, t)),
    "roty": ("s", lambda t: _rot(_Y, t)),
    "rotz": ("s", lambda t: _rot(_Z, t)),
    "rot": ("vs", _rot),
}
"""The functions of expressions: argument kinds and implementation."""

_BINARY = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.MatMult)
_ALLOWED = (
    ast.Expression,
    ast.BinOp,
    ast.UnaryOp,
    ast.Call,
    ast.Name,
    ast.Load,
    ast.Constant,
    ast.List,
    ast.Tuple,
    ast.Subscript,
    ast.USub,
    ast.UAdd,
    *_BINARY,
)
_SYMBOL = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.MatMult: "@",
}


def _parse(text: str) -> ast.Expression:
    if len(text) > MAX_CHARS:
        raise ExpressionError(f"longer than {MAX_CHARS} characters ({len(text)})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        hint = ""
        if text.count("(") != text.count(")") or text.count("[") != text.count("]"):
            hint = (
                " (unbalanced brackets: in a YAML list, quote an item that holds a comma, "
                '["atan2(y, x)", 0, 0])'
            )
        raise ExpressionError(f"not an expression: {exc.msg}{hint}") from None
    except (ValueError, RecursionError, MemoryError):
        raise ExpressionError("not an expression") from None
    count = 0
    stack: list[tuple[ast.AST, int]] = [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        count += isinstance(node, ast.expr)
        if count > MAX_NODES:
            raise ExpressionError(f"more than {MAX_NODES} terms")
        if depth > MAX_DEPTH:
            raise ExpressionError(f"nested deeper than {MAX_DEPTH} levels")
        if not isinstance(node, _ALLOWED):
            raise ExpressionError(f"{_construct(node)} is not allowed in an expression")
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return tree


def _construct(node: ast.AST) -> str:
    names = {
        ast.Attribute: "an attribute (a.b)",
        ast.Compare: "a comparison",
        ast.BoolOp: "and/or",
        ast.Lambda: "lambda",
        ast.IfExp: "if/else",
        ast.Dict: "a mapping",
        ast.Set: "a set",
        ast.Starred: "*",
        ast.keyword: "a keyword argument",
        ast.NamedExpr: ":=",
        ast.FloorDiv: "//",
        ast.Mod: "%",
        ast.Not: "not",
        ast.Invert: "~",
        ast.Slice: "a slice",
        ast.JoinedStr: "an f-string",
    }
    for cls, name in names.items():
        if isinstance(node, cls):
            return name
    if isinstance(node, ast.operator):
        return "the operator " + type(node).__name__
    if isinstance(node, ast.expr):
        return repr(_show(node))
    return type(node).__name__


def evaluate(text: str, names: Mapping[str, Value]) -> Value:
    """The value of the expression ``text`` with ``names`` (and :data:`CONSTANTS`).

    Raises
    ------
    ExpressionError
        With a one-line message: a syntax error, a construct or function that is not
        allowed, an undefined name (:class:`UndefinedNameError`, with a "did you
        mean" hint), a division by zero, a value outside a function's domain, a
        number not finite or larger in magnitude than 1e9, operands of the wrong kind.

    Examples
    --------
    >>> evaluate("sqrt(a**2 + 4**2)", {"a": 3.0})
    5.0
    >>> evaluate("rotz(pi / 2) @ [b, 0, 0]", {"b": 2.0}).round(12).tolist()
    [0.0, 2.0, 0.0]
    >>> evaluate("10**400", {})
    Traceback (most recent call last):
    gcasing.model.expressions.ExpressionError: 10 ** 400 is larger in magnitude than 1e+09 (about 10^400)
    """  # noqa: E501
    tree = _parse(text)
    return _Walk(names).value(tree.body)


class _Walk:
    def __init__(self, names: Mapping[str, Value]) -> None:
        self.names = names

    def value(self, node: ast.expr) -> Value:
        return _checked(self._value(node), node)

    def _value(self, node: ast.expr) -> Value:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, int | float):
                raise ExpressionError(f"{node.value!r} is not a number")
            if isinstance(node.value, float) and not math.isfinite(node.value):
                raise ExpressionError("a number too large for a float (it overflows)")
            if isinstance(node.value, int) and abs(node.value) > inputs.MAX_MAGNITUDE:
                raise ExpressionError(
                    f"{_show(node)} is larger in magnitude than {inputs.MAX_MAGNITUDE:g}"
                )
            return float(node.value)
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.List | ast.Tuple):
            if len(node.elts) != 3:
                raise ExpressionError(
                    f"{_show(node)}: a vector has 3 components, got {len(node.elts)}"
                )
            parts = [_scalar(self.value(e), f"component of {_show(node)}") for e in node.elts]
            return np.array(parts, dtype=float)
        if isinstance(node, ast.UnaryOp):
            operand = self.value(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.BinOp):
            return self._binary(node)
        if isinstance(node, ast.Call):
            return self._call(node)
        if isinstance(node, ast.Subscript):
            vector = _vector(self.value(node.value), _show(node.value))
            index = node.slice
            if not (
                isinstance(index, ast.Constant)
                and type(index.value) is int
                and 0 <= index.value <= 2
            ):
                raise ExpressionError(f"{_show(node)}: a vector's index is 0, 1 or 2")
            return float(vector[index.value])
        raise ExpressionError(f"{_construct(node)} is not allowed in an expression")

    def _name(self, name: str) -> Value:
        if name in self.names:
            return self.names[name]
        if name in CONSTANTS:
            return CONSTANTS[name]
        if name in FUNCTIONS:
            raise ExpressionError(f"{name!r} is a function: call it, {name}(...)")
        hint = did_you_mean(name, [*self.names, *CONSTANTS, *FUNCTIONS])
        raise UndefinedNameError(f"undefined name {name!r}" + (f" ({hint})" if hint else ""), name)

    def _binary(self, node: ast.BinOp) -> Value:
        a, b = self.value(node.left), self.value(node.right)
        op = node.op
        symbol = _SYMBOL[type(op)]
        ka, kb = kind(a), kind(b)
        if isinstance(op, ast.Add | ast.Sub):
            if ka != kb:
                raise ExpressionError(f"{_show(node)}: cannot {symbol} a {ka} and a {kb}")
            return a + b if isinstance(op, ast.Add) else a - b
        if isinstance(op, ast.Mult):
            if ka != "number" and kb != "number":
                hint = " (use dot() or cross())" if ka == kb == "vector" else " (use @)"
                raise ExpressionError(f"{_show(node)}: cannot * a {ka} and a {kb}{hint}")
            return a * b
        if isinstance(op, ast.Div):
            divisor = _scalar(b, f"{_show(node)}: divisor")
            if divisor == 0.0:
                raise ExpressionError(f"division by zero in {_show(node)}")
            return a / divisor
        if isinstance(op, ast.Pow):
            return _power(_scalar(a, f"{_show(node)}: base"), _scalar(b, "exponent"), node)
        # ast.MatMult
        if ka != "matrix" or kb == "number":
            raise ExpressionError(
                f"{_show(node)}: @ takes a rotation and a vector or a rotation, got a {ka} "
                f"and a {kb}"
            )
        assert not isinstance(a, float) and not isinstance(b, float)  # kinds checked above
        result: FloatArray = np.asarray(a @ b, dtype=float)
        return result

    def _call(self, node: ast.Call) -> Value:
        if not isinstance(node.func, ast.Name):
            raise ExpressionError(f"{_show(node.func)} is not a function")
        name = node.func.id
        if name not in FUNCTIONS:
            hint = did_you_mean(name, FUNCTIONS)
            known = ", ".join(FUNCTIONS)
            raise ExpressionError(
                f"unknown function {name!r} ({hint + ' ' if hint else ''}functions: {known})"
            )
        kinds, function = FUNCTIONS[name]
        if node.keywords or len(node.args) != len(kinds):
            raise ExpressionError(
                f"{_show(node)}: {name} takes {len(kinds)} argument"
                f"{'s' if len(kinds) != 1 else ''}"
            )
        args: list[Any] = []
        for arg, want in zip(node.args, kinds, strict=True):
            value = self.value(arg)
            what = f"argument of {name}"
            args.append(_scalar(value, what) if want == "s" else _vector(value, what))
        try:
            result = function(*args)
        except (ValueError, OverflowError) as exc:
            if isinstance(exc, ExpressionError):
                raise
            raise ExpressionError(f"{_show(node)}: {exc}") from None
        return float(result) if isinstance(result, float | int) else np.asarray(result, float)


def _power(base: float, exponent: float, node: ast.AST) -> float:
    """``base ** exponent``, refused before it is computed when its magnitude would pass
    1e9 (by ``|exponent| · log10 |base|``) or when it is not a real number."""
    if base == 0.0:
        if exponent < 0:
            raise ExpressionError(f"division by zero in {_show(node)}")
        return 1.0 if exponent == 0 else 0.0
    if base < 0 and not exponent.is_integer():
        raise ExpressionError(f"{_show(node)}: a negative number to a fractional power")
    decades = exponent * math.log10(abs(base))
    if decades > math.log10(inputs.MAX_MAGNITUDE):
        raise ExpressionError(
            f"{_show(node)} is larger in magnitude than {inputs.MAX_MAGNITUDE:g} "
            f"(about 10^{decades:.0f})"
        )
    return float(math.pow(base, exponent))
