"""The packages' imports point one way: sbg -> harness -> fmu_build -> sbg_fmu.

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
FORBIDDEN = [
    ("sbg_fmu", {"harness", "fmu_build", "sbg"}),
    ("fmu_build", {"harness", "sbg"}),
    ("harness", {"sbg"}),
    ("harness/analysis", {"fmpy", "pythonfmu", "sbg_fmu", "fmu_build", "sbg", "harness"}),
]
# module-level imports of an extra that are the purpose of the module
MODULE_LEVEL_EXTRAS_ALLOWED = {
    "sbg_fmu/slave.py": {"pythonfmu"},      # the FMU slave itself (extra `fmu`)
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
                     "    importlib.import_module('fmu_build.cli')\n")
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


@pytest.mark.parametrize("package", ["sbg_fmu", "harness", "fmu_build", "sbg"])
def test_optional_packages_are_imported_at_module_level_only_where_allowed(package):
    bad = {}
    for path in modules(package):
        rel = str(path.relative_to(ROOT))
        if package != "sbg_fmu" and not rel.startswith(("harness/analysis", "sbg/")):
            continue  # harness and fmu_build are the extras' own packages
        names = imported_names(ast.parse(path.read_text()), module_level_only=True) & EXTRAS
        names -= MODULE_LEVEL_EXTRAS_ALLOWED.get(rel, set())
        if names:
            bad[rel] = sorted(names)
    assert bad == {}
