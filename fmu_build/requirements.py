"""``resources/requirements.txt`` of an FMU, derived from what its bundled code imports.

:func:`imported_modules` follows the imports (every ``import`` statement, also
those inside functions) from the FMU's entry module through the bundled
packages; what is neither bundled, nor in the standard library, nor pythonfmu
(bundled by pythonfmu itself) must come from the host. :func:`requirements`
maps those import names to their distributions
(:func:`importlib.metadata.packages_distributions`) and pins each to the
version installed here, i.e. the version the FMU was built and tested with.
"""
from __future__ import annotations

import ast
import sys
from importlib import metadata
from pathlib import Path

HOST_BUNDLED = frozenset({"pythonfmu"})
"""Imports the FMU needs but does not list: pythonfmu copies its own Python files into resources/."""


def _module_file(name: str, roots: dict[str, Path]) -> Path | None:
    """The source file of module ``name`` inside a bundled package (None if not bundled)."""
    top, *rest = name.split(".")
    if top not in roots:
        return None
    base = roots[top].joinpath(*rest)
    for candidate in (base / "__init__.py", base.with_suffix(".py")):
        if candidate.is_file():
            return candidate
    return None


def _imports(path: Path, module: str, is_package: bool) -> set[str]:
    """Absolute names of everything ``path`` (module ``module``) imports."""
    found = set()
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module
            found.add(target)
            found.update(f"{target}.{alias.name}" for alias in node.names)  # submodules imported by name
    return found


def imported_modules(entry: Path, packages: dict[str, Path]) -> set[str]:
    """Top-level names of the modules outside ``packages`` that ``entry`` needs, directly or through
    the bundled packages (``packages``: top-level name -> source folder)."""
    external: set[str] = set()
    todo = [(entry, entry.stem, False)]
    seen = {entry.stem}

    def visit(name: str) -> None:
        if name not in seen:
            seen.add(name)
            source = _module_file(name, packages)
            if source is not None:
                todo.append((source, name, source.name == "__init__.py"))

    while todo:
        path, module, is_package = todo.pop()
        for name in _imports(path, module, is_package):
            if name.split(".")[0] not in packages:
                external.add(name.split(".")[0])
                continue
            parts = name.split(".")
            for depth in range(1, len(parts) + 1):  # importing a.b.c runs a and a.b first
                visit(".".join(parts[:depth]))
    return {name for name in external if name not in sys.stdlib_module_names and name not in HOST_BUNDLED
            and name != "__future__"}


def requirements(entry: Path, packages: dict[str, Path], identifier: str) -> str:
    """The text of ``requirements.txt``: one pinned distribution per external import of ``entry``."""
    distributions = metadata.packages_distributions()
    lines = []
    for name in sorted(imported_modules(entry, packages)):
        if name not in distributions:
            raise RuntimeError(f"{identifier}: the bundled code imports `{name}`, which no installed"
                               f" distribution provides")
        for dist in sorted(set(distributions[name])):
            lines.append(f"{dist}=={metadata.version(dist)}")
    header = (f"# Runtime dependencies of {identifier}.fmu: what its bundled code imports, pinned to the versions\n"
              f"# it was built and tested with (derived by fmu_build.requirements). The host must be a Python\n"
              f"# >= 3.11 process; pythonfmu and the bundled packages travel in resources/.\n")
    return header + "".join(f"{line}\n" for line in sorted(set(lines)))
