"""The package's shape (docs/architecture.md): layers without import cycles, modules and
functions of a readable size, and no compiler imported by ``import gcasing``.

Imports are read from the source (``ast``), those inside functions included: a
function-level import is still a dependency (an import under ``if TYPE_CHECKING:``, for
the type checker alone, is not one: it never runs). A module over :data:`MODULE_LINES` lines or a
function over :data:`FUNCTION_LINES` lines (its ``def`` line to its last, docstring
included) must say why at its top: a comment line starting ``# Long: `` before the
module's first ``def`` or ``class``, or among a function's first :data:`REASON_WITHIN`
lines.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "gcasing"
MODULE_LINES = 600
FUNCTION_LINES = 80
REASON_WITHIN = 12
LAYERS = ("io", "model", "kinematics", "verdict", "engine", "cli")


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (imports for the type
    checker only, never run)."""
    out: list[ast.AST] = []
    todo = [tree]
    while todo:
        node = todo.pop()
        out.append(node)
        if isinstance(node, ast.If) and ast.unparse(node.test) in (
            "TYPE_CHECKING",
            "typing.TYPE_CHECKING",
        ):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))
    return out


def _imports(path: Path) -> set[str]:
    """The gcasing modules ``path`` imports when it runs, anywhere in it."""
    found: set[str] = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module in MODULES:
                found.add(node.module)
            found.update(
                f"{node.module}.{a.name}"
                for a in node.names
                if f"{node.module}.{a.name}" in MODULES
            )
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in MODULES)
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle(tmp_path: Path) -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    source = tmp_path / "m.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from gcasing.engine.scan import BatchEvaluator\n"
        "def f():\n    from gcasing.wrenches import evaluate\n",
        encoding="utf-8",
    )
    assert _imports(source) == {"gcasing.wrenches"}


def test_no_import_cycles() -> None:
    # The package's __init__ modules import nothing of their children's (a child's
    # import of its parent package is the language's, not a dependency).
    graph = {m: {t for t in _imports(p) if not m.startswith(t + ".")} for m, p in MODULES.items()}
    assert _cycles(graph) == []


def _reason(lines: list[str]) -> bool:
    return any(line.strip().startswith("# Long: ") for line in lines)


def test_modules_and_functions_are_of_a_readable_size() -> None:
    too_long = []
    for name, path in MODULES.items():
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        tree = ast.parse(text)
        if len(lines) > MODULE_LINES:
            first = min(
                (n.lineno for n in tree.body if isinstance(n, ast.FunctionDef | ast.ClassDef)),
                default=len(lines),
            )
            if not _reason(lines[: first - 1]):
                too_long.append(f"{name}: {len(lines)} lines")
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                assert node.end_lineno is not None
                size = node.end_lineno - node.lineno + 1
                top = lines[node.lineno - 1 : node.lineno - 1 + REASON_WITHIN]
                if size > FUNCTION_LINES and not _reason(top):
                    too_long.append(f"{name}.{node.name}: {size} lines")
    assert too_long == []


def test_layers_are_packages() -> None:
    for layer in LAYERS:
        assert f"gcasing.{layer}" in MODULES, layer
    # The design card's names.
    for name in ("gcasing.cli", "gcasing.screws", "gcasing.wrenches", "gcasing.classify"):
        assert name in MODULES, name


@pytest.mark.parametrize("statement", ["import gcasing", "from gcasing.cli import app"])
def test_importing_gcasing_imports_no_compiler(statement: str) -> None:
    compilers = "m.split('.')[0] in ('numba', 'llvmlite')"
    code = f"import sys; {statement}; print(sorted(m for m in sys.modules if {compilers}))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout.strip() == "[]"


def test_check_imports_no_compiler() -> None:
    """``gcasing check`` of a robot file (the per-pose path) never pays for a compiler."""
    robot = PACKAGE.parent / "robots" / "3-upu.yaml"
    code = (
        "import sys\n"
        "from gcasing.cli import app\n"
        f"sys.argv = ['gcasing', 'check', {str(robot)!r}]\n"
        "try:\n    app()\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip().splitlines()[-1] == "[]"
