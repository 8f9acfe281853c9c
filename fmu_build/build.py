"""Build the project's FMUs with pythonfmu: one build flow (:func:`build_fmu`) for every FMU.

An FMU's ``resources/`` holds its entry module (the module pythonfmu loads; a
distinct name per FMU, so two FMUs cannot clash in one host), the packages it
bundles side by side (always :mod:`fmiglue`, the shared FMI glue), pythonfmu's
own Python files and ``requirements.txt`` (derived from the bundled code's
imports, :mod:`fmu_build.requirements`). The model description is completed
(:mod:`fmu_build.model_description`), and pythonfmu's Linux binary no longer touches its
interpreter state at exit and is never unmapped by ``dlclose`` (:mod:`fmu_build.teardown`: the
abort some hosts died of at exit, the SIGSEGV of in-process hosts that unload a refused instance at
once). The archive is written next to its destination and renamed into place (atomic on one file
system).

``SBGMesh.fmu`` (:func:`build`) bundles ``sbg_fmu`` (with its data sets, so
:data:`sbg_fmu.datasets.DATA_ROOT` resolves inside the FMU), ``sbg_fmi`` (its slave) and the
compiled kernels (:mod:`fmu_build.kernels`); the companion FMUs (:mod:`fmu_build.companions`)
bundle ``sbgcomp``.
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

import fmiglue
import sbg_fmi
import sbg_fmu

from fmiglue import pythonfmu070

from . import model_description, teardown
from .requirements import requirements

MODEL_IDENTIFIER = "SBGMesh"
MODEL_DIR = Path(sbg_fmu.__file__).resolve().parent
"""The ``sbg_fmu`` package (with its ``data/``) that SBGMesh.fmu bundles."""
RUNTIME_DIR = Path(sbg_fmi.__file__).resolve().parent
"""The ``sbg_fmi`` package (the slave and the variable table) that SBGMesh.fmu bundles."""
GLUE_DIR = Path(fmiglue.__file__).resolve().parent
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
_LIBRARY_SUFFIX = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")
"""The FMI library pythonfmu ships for this platform (the FMU would be unusable here without it)."""
CAPABILITIES = {"canHandleVariableCommunicationStepSize": True, "canGetAndSetFMUstate": True,
                "canSerializeFMUstate": True}


def entry_source(identifier: str, module: str, slave: str, doc: str) -> str:
    """Source of an entry module: a class ``identifier`` subclassing ``module.slave``, with the
    ``__init__`` pythonfmu 0.7.0 needs (:data:`fmiglue.pythonfmu070.ENTRY_INIT`)."""
    return (f'''"""Entry module of {identifier}.fmu: pythonfmu loads it from resources/ (first on sys.path)."""
from {module} import {slave} as _Slave


class {identifier}(_Slave):
    """{doc}"""
''' + pythonfmu070.ENTRY_INIT)


def check_pythonfmu_binaries() -> None:
    """RuntimeError if the imported pythonfmu is not the version whose defects the build works around
    (:func:`fmiglue.pythonfmu070.check_version`) or has no FMI binary for this platform."""
    from pythonfmu import builder

    pythonfmu070.check_version()
    if not any((Path(builder.HERE) / "resources" / "binaries").rglob(f"*{_LIBRARY_SUFFIX}")):
        raise RuntimeError(f"pythonfmu was imported from {builder.HERE}, which has no FMI binaries (an"
                           f" extracted FMU's bundled copy?): import pythonfmu before loading an FMU")


def build_fmu(identifier: str, entry: str, packages: dict[str, Path], complete, out_dir: str | os.PathLike,
              data: dict[str, Path] | None = None, extra_files=None) -> Path:
    """Write ``out_dir/<identifier>.fmu``; return its path.

    Parameters
    ----------
    identifier : str
        Model identifier (and archive name).
    entry : str
        Source of the entry module (:func:`entry_source`); its module name is ``identifier.lower() + "_fmu"``.
    packages : dict
        Top-level package name -> source folder, bundled in resources/ (fmiglue is added).
    complete : callable
        ``complete(xml_bytes) -> xml_bytes``, the model-description completion.
    data : dict, optional
        Further folders to bundle in resources/ (name -> source folder), e.g. ``data``.
    extra_files : callable, optional
        ``extra_files(stage) -> {archive name: bytes}``, further files made from the staged copy of
        the bundled folders (``stage/<name>``), e.g. the compiled kernels.
    """
    from pythonfmu.builder import FmuBuilder

    check_pythonfmu_binaries()
    packages = {**packages, "fmiglue": GLUE_DIR}
    module = f"{identifier.lower()}_fmu"
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"{module}_build_") as tmp:
        tmp = Path(tmp)
        stage, entry_dir = tmp / "stage", tmp / "entry"
        entry_dir.mkdir()
        for name, source in {**packages, **(data or {})}.items():
            shutil.copytree(source, stage / name, ignore=_IGNORE)
        entry_file = entry_dir / f"{module}.py"
        entry_file.write_text(entry)
        text = requirements(entry_file, {name: stage / name for name in packages}, identifier)
        raw = tmp / "raw" / f"{identifier}.fmu"
        saved_path, saved_modules = list(sys.path), set(sys.modules)
        sys.path.append(str(stage))  # pythonfmu imports the entry module; the host's own copies go first
        try:
            FmuBuilder.build_FMU(entry_file, dest=raw, project_files=[stage / n for n in {**packages, **(data or {})}],
                                 **CAPABILITIES)
        finally:  # pythonfmu leaves its folders on sys.path and the modules it imported
            sys.path[:] = saved_path
            for name in set(sys.modules) - saved_modules:
                if name.split(".")[0] in (module, *packages):
                    sys.modules.pop(name)
        partial = out_dir / f".{identifier}.fmu.partial"
        extra = {"resources/requirements.txt": text, **(extra_files(stage) if extra_files else {})}
        rezip(raw, partial, complete, extra)
    target = out_dir / f"{identifier}.fmu"
    os.replace(partial, target)
    return target


def build(out_dir: str | os.PathLike) -> Path:
    """Write ``out_dir/SBGMesh.fmu`` (model description completed, not yet validated); return its path.

    The compiled kernels go in as numba's cache files, ``resources/sbg_fmu/__pycache__/*.nbi, *.nbc``
    and ``kernels.json`` (:mod:`fmu_build.kernels`): compiled on first build of these sources on
    this machine (about 30 s), then taken from the user cache."""
    from .kernels import kernel_files

    def kernels(stage: Path) -> dict:
        return {f"resources/sbg_fmu/__pycache__/{name}": data for name, data in kernel_files(stage).items()}

    entry = entry_source(MODEL_IDENTIFIER, "sbg_fmi.slave", "SBGMesh",
                         "Spiral-bevel-gear mesh: FMI 2.0 co-simulation slave (see sbg_fmi.slave).")
    return build_fmu(MODEL_IDENTIFIER, entry, {"sbg_fmu": MODEL_DIR, "sbg_fmi": RUNTIME_DIR},
                     model_description.complete, out_dir, extra_files=kernels)


def bundled_sources() -> list[Path]:
    """Every source file SBGMesh.fmu bundles (for a cache key: :mod:`fmu_build.cache`)."""
    roots = [MODEL_DIR, RUNTIME_DIR, GLUE_DIR, Path(__file__).resolve().parent]
    return sorted(p for root in roots for p in root.rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".nbi", ".nbc"))


def rezip(raw: Path, dest: Path, complete, extra: dict | None = None) -> None:
    """Copy pythonfmu's raw FMU to ``dest``: ``complete(xml_bytes)`` rewrites the model
    description, the ``binaries/linux64`` library goes through
    :func:`fmu_build.teardown.patch_binary` (the build fails if it does not apply), ``extra`` maps further archive names to
    their text or bytes."""
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "modelDescription.xml":
                data = complete(data)
            elif info.filename.startswith("binaries/linux64/") and info.filename.endswith(".so"):
                data = teardown.patch_binary(data)
            out.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)
        for name, text in (extra or {}).items():
            out.writestr(name, text)
