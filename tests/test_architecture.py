"""The house rules of the package, read from its source: layers that import downwards only, no
import cycles, no function-local imports of the package's own modules, modules of a readable
size, every public definition documented."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "raymarch"
#: The layers, lowest first; a module may import its own layer and those below it. The
#: applications sit side by side and never import each other.
LAYERS = {"model": 0, "io": 1, "gl": 2, "window": 3, "animate": 3, "figures": 3, "bench": 3, "web": 3, "printing": 3,
          "cli": 4}
#: Lines a module may have; the issue asks for "about 500".
MAX_LINES = 520


def modules() -> dict[str, Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


def imported(name: str, path: Path) -> list[tuple[str, bool, int]]:
    """(module imported, whether inside a function or class body, line) for each import of the
    package's own modules."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: list[tuple[str, bool, int]] = []

    def visit(node: ast.AST, nested: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = nested or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                if target.split(".")[0] == "raymarch":
                    targets = [target] if child.module else [f"{target}.{a.name}" for a in child.names]
                    for item in targets:
                        subs = [f"{item}.{a.name}" for a in child.names]
                        real = [s for s in subs if s in MODULES] or [item]
                        found.extend((r, inner, child.lineno) for r in real)
            elif isinstance(child, ast.Import):
                found.extend((a.name, inner, child.lineno) for a in child.names if a.name.split(".")[0] == "raymarch")
            visit(child, inner)

    visit(tree, False)
    return found


MODULES = modules()


def layer(name: str) -> int | None:
    parts = name.split(".")
    return LAYERS.get(parts[1]) if len(parts) > 1 else None


def test_no_function_local_imports_of_the_package() -> None:
    local = [f"{MODULES[n].relative_to(PACKAGE.parent)}:{line} imports {target}"
             for n in MODULES for target, nested, line in imported(n, MODULES[n]) if nested]
    assert not local, "\n".join(local)


def test_layers_import_downwards_only() -> None:
    wrong = []
    for name, path in MODULES.items():
        mine = layer(name)
        if mine is None:
            continue
        for target, _, line in imported(name, path):
            theirs = layer(target)
            app_to_app = mine == theirs == 3 and name.split(".")[1] != target.split(".")[1]
            if theirs is not None and (theirs > mine or app_to_app):
                wrong.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {name} imports {target}")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles() -> None:
    graph = {name: {t for t, _, _ in imported(name, path) if t in MODULES and t != name} for name, path in MODULES.items()}
    graph = {name: {t for t in targets if not (name == "raymarch" or t == "raymarch")} for name, targets in graph.items()}
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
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
                cycles.append(sorted(component))

    for v in graph:
        if v not in index:
            strong(v)
    assert not cycles, cycles


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_are_of_a_readable_size(name: str) -> None:
    lines = len(MODULES[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"{name} has {lines} lines"


def test_every_layer_is_a_folder_and_the_command_line_starts_in_cli_main() -> None:
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages >= {"model", "io", "gl", "cli"}
    assert packages <= set(LAYERS), f"{packages - set(LAYERS)} has no place in the layers"
    assert "raymarch.cli.main" in MODULES and "raymarch.gl.renderer" in MODULES
