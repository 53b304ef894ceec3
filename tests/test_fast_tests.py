"""The fast loop (``pytest -m "not slow"``) covers every module of ``ptinto_opt/``: some test
not marked slow imports the module, or the package it is in.

What a test file imports is read from its AST: the imports inside tests not marked slow,
and the file's top-level imports whose names something other than a slow test uses.
``from pkg import name`` imports ``pkg.name`` where that is a module, else the module
``pkg`` takes ``name`` from (its lazy exports, or its own ``from ... import``).
"""

from __future__ import annotations

import ast
from pathlib import Path

from test_layout import MODULES

TESTS = Path(__file__).resolve().parent


def _is_slow_mark(node: ast.AST) -> bool:
    """Whether ``node`` is ``pytest.mark.slow`` (or a list or tuple holding it)."""
    if isinstance(node, (ast.List, ast.Tuple)):
        return any(_is_slow_mark(e) for e in node.elts)
    return isinstance(node, ast.Attribute) and node.attr == "slow" and isinstance(
        node.value, ast.Attribute) and node.value.attr == "mark"


def slow_file(tree: ast.Module) -> bool:
    """Whether a test file marks all its tests slow (``pytestmark``)."""
    return any(isinstance(node, ast.Assign) and _is_slow_mark(node.value)
               and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in node.targets)
               for node in tree.body)


def slow_test(node: ast.AST) -> bool:
    """Whether ``node`` is a test function marked slow."""
    return isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and any(
        _is_slow_mark(d) for d in node.decorator_list)


def _exported(package: str, name: str) -> str | None:
    """The module ``package`` takes ``name`` from, or None."""
    if package not in MODULES or MODULES[package].name != "__init__.py":
        return None
    tree = ast.parse(MODULES[package].read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict) and any(
                isinstance(t, ast.Name) and t.id == "_HOMES" for t in node.targets):
            for key, home in zip(node.value.keys, node.value.values, strict=True):
                if isinstance(key, ast.Constant) and key.value == name:
                    return f"{package}.{home.value}"
        if isinstance(node, ast.ImportFrom) and node.module and any(
                alias.name == name for alias in node.names):
            return node.module
    return None


def resolved(module: str, name: str | None) -> set[str]:
    """The modules of ``ptinto_opt`` an ``import module`` (``name`` None) or
    ``from module import name`` imports."""
    found = {module} if module in MODULES else set()
    if name is None:
        return found
    if f"{module}.{name}" in MODULES:
        return found | {f"{module}.{name}"}
    home = _exported(module, name)
    return found | (resolved(home, name) if home and home != module else set())


def _import_targets(node: ast.AST) -> list[tuple[str, str | None, str]]:
    """(module, name or None, the name bound) of each import statement under ``node``."""
    out = []
    for sub in ast.walk(node):
        if isinstance(sub, ast.Import):
            out += [(a.name, None, (a.asname or a.name).split(".")[0]) for a in sub.names]
        elif isinstance(sub, ast.ImportFrom) and sub.module and not sub.level:
            out += [(sub.module, a.name, a.asname or a.name) for a in sub.names]
    return [t for t in out if t[0].split(".")[0] == "ptinto_opt"]


def fast_imports(path: Path) -> set[str]:
    """The modules of ``ptinto_opt`` the fast tests of the file ``path`` import."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    if slow_file(tree):
        return set()
    fast = [node for node in tree.body if not slow_test(node)
            and not isinstance(node, (ast.Import, ast.ImportFrom))]
    used = {n.id for node in fast for n in ast.walk(node) if isinstance(n, ast.Name)}
    found: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for module, name, bound in _import_targets(node):
                if bound in used:
                    found |= resolved(module, name)
    for node in fast:  # imports inside fast tests, helpers and fixtures
        for module, name, _ in _import_targets(node):
            found |= resolved(module, name)
    return found


def uncovered() -> list[str]:
    """The modules of ``ptinto_opt`` no fast test imports, by itself or by its package."""
    imported = set().union(*(fast_imports(p) for p in sorted(TESTS.glob("test_*.py"))))
    return [m for m in MODULES if m not in imported and m.rpartition(".")[0] not in imported
            and m != "ptinto_opt"]


def test_the_reader_tells_slow_tests_and_lazy_exports_apart():
    tree = ast.parse("import pytest\n@pytest.mark.slow\ndef test_a():\n    pass\n"
                     "def test_b():\n    pass\n")
    assert [slow_test(node) for node in tree.body] == [False, True, False]
    assert slow_file(ast.parse("import pytest\npytestmark = [pytest.mark.slow]\n"))
    assert not slow_file(ast.parse("import pytest\npytestmark = pytest.mark.skipif(True)\n"))
    assert "ptinto_opt.planners.optimiser.planner" in resolved("ptinto_opt", "plan")
    assert "ptinto_opt.cli.main" in resolved("ptinto_opt.cli", "main")
    assert resolved("ptinto_opt.terrain", "ground") == {"ptinto_opt.terrain",
                                                        "ptinto_opt.terrain.ground"}


def test_every_module_has_a_fast_test():
    assert uncovered() == []
