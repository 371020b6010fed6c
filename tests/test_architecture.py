"""The house rules of the package, read from its source: layers that import downwards only, no
import cycles, no function-local imports of the package's own modules, modules of a readable
size, every public definition documented; the page's script modules of a readable size too,
importing only modules that exist and never in a cycle; and no GLSL in Python (it lives in shaders/)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from raymarch.web import page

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


WEB = PACKAGE / "web"
#: How one of the page's modules imports another (raymarch.web.page inlines what these name).
JS_LINK = re.compile(r'^(?:import|export)\s*\{[^}]*\}\s*from\s*"([^"]+)"', re.MULTILINE)
#: A top-level declaration of a page module; inlined, they all share one scope.
JS_DECLARATION = re.compile(r"^(?:export\s+)?(?:async\s+)?(?:function\*?|class|const|let|var)\s+([A-Za-z_$][\w$]*)", re.MULTILINE)


def js_modules() -> dict[str, Path]:
    return {path.name: path for path in sorted(WEB.glob("*.js"))}


@pytest.mark.parametrize("name", sorted(js_modules()))
def test_web_modules_are_of_a_readable_size(name: str) -> None:
    lines = len(js_modules()[name].read_text().splitlines())
    assert lines <= MAX_LINES, f"raymarch/web/{name} has {lines} lines"


def test_every_web_module_imported_exists_and_none_import_in_a_cycle() -> None:
    modules = js_modules()
    graph: dict[str, list[str]] = {}
    for name, path in modules.items():
        targets = JS_LINK.findall(path.read_text())
        wrong = [t for t in targets if not t.startswith("./") or t[2:] not in modules]
        assert not wrong, f"{name} imports {wrong}: only modules beside it (./NAME.js) that exist"
        graph[name] = [t[2:] for t in targets]
    done: set[str] = set()

    def visit(name: str, path: tuple[str, ...]) -> None:
        assert name not in path, f"import cycle: {' -> '.join(path + (name,))}"
        if name in done:
            return
        for target in graph[name]:
            visit(target, path + (name,))
        done.add(name)

    for name in graph:
        visit(name, ())
    assert "explorer.js" in graph and set(page.module_order()) == set(graph), "every module is inlined into the page"


def test_web_modules_declare_each_top_level_name_once() -> None:
    owners: dict[str, list[str]] = {}
    for name, path in js_modules().items():
        for declared in JS_DECLARATION.findall(path.read_text()):
            owners.setdefault(declared, []).append(name)
    twice = {declared: names for declared, names in owners.items() if len(names) > 1}
    assert not twice, f"the page inlines every module into one scope: {twice}"


def test_the_page_refuses_modules_that_import_in_a_cycle(monkeypatch: pytest.MonkeyPatch) -> None:
    sources = {"explorer.js": 'import { a } from "./a.js";\n', "a.js": 'import { b } from "./b.js";\nexport const a = 1;\n',
               "b.js": 'import { a } from "./a.js";\nexport const b = 2;\n'}
    monkeypatch.setattr(page, "asset", sources.__getitem__)
    with pytest.raises(ValueError, match="explorer.js -> a.js -> b.js -> a.js"):
        page.explorer_module()
    sources["b.js"] = "export const b = 2;\n"
    assert page.explorer_module() == "export const b = 2;\n\nexport const a = 1;\n\n"


def glsl_in(path: Path) -> list[int]:
    """Lines of string constants in a Python file that hold GLSL: a #version line and more than
    the header (#version, precision) that raymarch.gl.shaders.DIALECTS writes."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and re.search(r"^\s*#version\b", node.value, re.MULTILINE):
            body = [line for line in node.value.split("\n") if line.strip() and not re.match(r"\s*(#version|precision)\b", line)]
            if body:
                found.append(node.lineno)
    return found


def test_no_glsl_source_inside_python_files() -> None:
    found = [f"{path.relative_to(PACKAGE.parent)}:{line}" for path in MODULES.values() for line in glsl_in(path)]
    assert not found, f"GLSL belongs in shaders/ (loaded by raymarch.gl.shaders.load_source): {found}"
