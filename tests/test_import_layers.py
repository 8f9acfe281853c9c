"""The packages' imports point one way: sbg -> harness -> fmu_build -> sbg_fmi -> sbg_fmu, and no
module imports itself through others (no import circle).

A static scan of every module's AST (all ``import`` statements at any depth,
plus calls of ``importlib.import_module``/``__import__``, the way a hidden
dependency by string slips in). ``harness.analysis`` stands apart: arrays in,
results out, no FMI and no model. Optional packages (the extras of
pyproject.toml) are imported at module level only where a module exists for
them; everywhere else inside the function that needs them.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = {"fmpy", "pythonfmu", "h5py", "tqdm", "dask", "distributed", "matplotlib"}
# (package, top-level names it must never import, at any depth)
PACKAGES = ("sbg", "harness", "fmu_build", "sbgcomp", "sbg_fmi", "fmiglue", "sbg_fmu")
FORBIDDEN = [
    ("sbg_fmu", {"harness", "fmu_build", "sbg", "sbg_fmi", "fmiglue", "sbgcomp"}),
    ("fmiglue", {"harness", "fmu_build", "sbg", "sbg_fmi", "sbg_fmu", "sbgcomp"}),
    ("sbgcomp", {"harness", "fmu_build", "sbg", "sbg_fmi", "sbg_fmu"}),
    ("sbg_fmi", {"harness", "fmu_build", "sbg", "sbgcomp"}),
    ("fmu_build", {"harness", "sbg"}),
    ("harness", {"sbg"}),
    ("harness/analysis", {"fmpy", "pythonfmu", "sbg_fmu", "sbg_fmi", "fmiglue", "sbgcomp", "fmu_build", "sbg",
                          "harness"}),
]
KNOWN_CIRCLES: list = []
"""Import circles still to be cut (none may be added)."""
# module-level imports of an extra that are the purpose of the module
MODULE_LEVEL_EXTRAS_ALLOWED = {
    "sbg_fmi/slave.py": {"pythonfmu"},      # the FMU slave itself (extra `fmu`)
    "sbg_fmi/driver.py": {"pythonfmu", "fmpy"},  # the fmpy driver of an FMU (extra `fmu`)
    "harness/analysis/plots.py": {"matplotlib"},  # plotting only, imported when asked
}


def imported_names(tree: ast.AST, module_level_only: bool) -> set[str]:
    """Top-level package names imported in ``tree`` (relative imports excluded)."""
    nodes = tree.body if module_level_only else list(ast.walk(tree))
    if module_level_only:  # statements nested in top-level if/try still run at import
        nodes = [n for top in tree.body for n in ast.walk(top)
                 if not isinstance(top, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    names = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
        elif (isinstance(node, ast.Call) and not module_level_only
              and getattr(node.func, "attr", getattr(node.func, "id", None))
              in ("import_module", "__import__")):
            names.add("<import by string>")
    return names


def modules(package: str):
    return sorted((ROOT / package).rglob("*.py"))


def test_the_scan_sees_a_violation_it_is_meant_to_catch():
    tree = ast.parse("import numpy\ndef f():\n    from harness import cli\n"
                     "    importlib.import_module('sbg.build')\n")
    assert imported_names(tree, module_level_only=False) == {"numpy", "harness",
                                                             "<import by string>"}
    assert imported_names(tree, module_level_only=True) == {"numpy"}


@pytest.mark.parametrize("package, forbidden", FORBIDDEN, ids=[p for p, _ in FORBIDDEN])
def test_no_module_imports_a_layer_above_it_or_by_string(package, forbidden):
    bad = {}
    for path in modules(package):
        if package == "harness" and "analysis" in path.parts:
            continue  # checked with its own, stricter list
        names = imported_names(ast.parse(path.read_text()), module_level_only=False)
        hit = names & (forbidden | {"<import by string>"})
        if hit:
            bad[str(path.relative_to(ROOT))] = sorted(hit)
    assert bad == {}


@pytest.mark.parametrize("package", ["sbg_fmu", "sbg_fmi", "harness", "fmu_build", "sbg"])
def test_optional_packages_are_imported_at_module_level_only_where_allowed(package):
    bad = {}
    for path in modules(package):
        rel = str(path.relative_to(ROOT))
        if package not in ("sbg_fmu", "sbg_fmi") and not rel.startswith(("harness/analysis", "sbg/")):
            continue  # harness and fmu_build are the extras' own packages
        names = imported_names(ast.parse(path.read_text()), module_level_only=True) & EXTRAS
        names -= MODULE_LEVEL_EXTRAS_ALLOWED.get(rel, set())
        if names:
            bad[rel] = sorted(names)
    assert bad == {}


def module_graph(root: Path = ROOT, packages=PACKAGES) -> dict[str, set[str]]:
    """{module: project modules it imports, at any depth}; ``from pkg import name`` is an edge to the
    submodule ``pkg.name`` when there is one, else to ``pkg`` (its ``__init__``)."""
    modules = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            modules[".".join(parts[:-1] if is_package else parts)] = (path, is_package)

    def known(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for name, (path, is_package) in modules.items():
        package = name if is_package else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1])
                    base = f"{anchor}.{node.module}" if node.module else anchor
                targets |= {f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names}
        graph[name] = {t for t in map(known, targets) if t and t != name}
    return graph


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph.get(node, ()):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(circles)


def test_the_circle_finder_sees_a_circle_through_a_function_level_import(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "a.py").write_text("from .b import f\n")
    (tmp_path / "pkg" / "b.py").write_text("def f():\n    from pkg import a\n")
    (tmp_path / "pkg" / "c.py").write_text("from pkg import a\n")
    assert import_circles(module_graph(tmp_path, ("pkg",))) == [["pkg.a", "pkg.b"]]


def test_no_import_circles():
    assert import_circles(module_graph()) == KNOWN_CIRCLES
