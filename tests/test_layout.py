"""The package's layout: no import cycles, no private names across modules, short modules.

The import graph is read from every ``import`` and ``from ... import`` statement in each
module's AST, function-local ones included; relative imports are resolved, and
``from pkg import name`` is an edge to ``pkg.name`` when that is a module, else to ``pkg``.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "ptinto_opt"
MAX_LINES = 400
MAX_PLAIN_MODULES = 8  # plain modules at the top of ptinto_opt/, __init__ included
# The layers, lowest first (docs/architecture.md): a module may import from its own layer
# and the ones before it. A layer is a top-level package or a plain module's name.
LAYERS = (
    ("errors", "input_limits", "lazy", "interrupts", "fileio", "jsonio", "notices"),
    ("robot",),
    ("terrain",),
    ("statics",),
    ("verify",),
    ("navigation",),
    ("runs",),
    ("planners",),
    ("movement",),
    ("viz",),
    ("show",),
    ("sweep",),
    ("ros",),
    ("cli",),
)


def _modules() -> dict[str, Path]:
    mods = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def _package(name: str) -> str:
    """The package a module's relative imports start from."""
    return name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]


def _imports(name: str) -> list[tuple[str, str | None]]:
    """(imported module, imported name or None) of every import statement in ``name``."""
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    found: list[tuple[str, str | None]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, None) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package(name).split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found += [(target, alias.name) for alias in node.names]
    return [(m, n) for m, n in found if m == "ptinto_opt" or m.startswith("ptinto_opt.")]


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {name: set() for name in MODULES}
    for name in MODULES:
        for module, imported in _imports(name):
            sub = f"{module}.{imported}" if imported else None
            target = sub if sub in MODULES else module
            if target in MODULES and target != name:
                graph[name].add(target)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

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
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def layer(name: str) -> int:
    """The layer of a module ``ptinto_opt.X...``; the package root stands above all."""
    parts = name.split(".")
    if len(parts) == 1:
        return len(LAYERS)
    for i, names in enumerate(LAYERS):
        if parts[1] in names:
            return i
    raise AssertionError(f"{name} is in no layer of LAYERS")


def violations() -> set[str]:
    found = []
    graph = _graph()
    for name, targets in graph.items():
        for target in targets:
            if layer(target) > layer(name):
                found.append(f"upward: {name} imports {target}")
    for name in MODULES:
        for module, imported in _imports(name):
            if module != name and imported is not None and _private(imported):
                found.append(f"private: {name} imports {imported} from {module}")
            if any(_private(part) for part in module.split(".")):
                found.append(f"private: {name} imports the private module {module}")
    found += [f"cycle: {', '.join(c)}" for c in _cycles(graph)]
    for name, path in MODULES.items():
        if len(path.read_text(encoding="utf-8").splitlines()) > MAX_LINES:
            found.append(f"long: {name}")
    return set(found)


def test_the_graph_sees_function_local_and_relative_imports():
    graph = _graph()
    assert "ptinto_opt.errors" in graph["ptinto_opt.cli.main"]
    # inside run_method
    assert "ptinto_opt.planners.optimiser" in graph["ptinto_opt.planners.methods"]
    assert "ptinto_opt.cli.plan" in graph["ptinto_opt.cli.main"]  # from . import plan


def test_cycles_are_found():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def test_no_cycles_no_private_imports_no_long_modules():
    found = sorted(violations())
    assert not found, "layout violations:\n" + "\n".join(found)


def test_layers_are_found():
    assert layer("ptinto_opt.robot.geometry") < layer("ptinto_opt.verify.checker")
    assert layer("ptinto_opt.errors") == 0 and layer("ptinto_opt") == len(LAYERS)


def test_few_plain_modules_at_the_top():
    plain = sorted(p.name for p in ROOT.glob("*.py"))
    assert len(plain) <= MAX_PLAIN_MODULES, plain
    assert all(layer(f"ptinto_opt.{p[:-3]}") == 0 for p in plain if p != "__init__.py")
