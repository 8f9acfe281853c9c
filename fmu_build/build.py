"""Build ``SBGMesh.fmu``: pythonfmu packs the slave, the sbg_fmu package and the data.

The FMU's ``resources/`` holds ``sbgmesh_fmu.py`` (the entry module pythonfmu
loads; it only re-exports :class:`sbg_fmu.slave.SBGMesh`), ``sbg_fmu/`` and
``data/`` side by side (so :data:`sbg_fmu.datasets.DATA_ROOT` resolves inside the
FMU), pythonfmu's own Python files and ``requirements.txt``. The archive is
written next to its destination and renamed into place (atomic on one file system).
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

import sbg_fmu

from . import model_description

MODEL_IDENTIFIER = "SBGMesh"
ENTRY_MODULE = "sbgmesh_fmu"
"""Name of the entry module in resources/ (distinct, so it cannot clash with another pythonfmu FMU)."""
SOURCE_ROOT = Path(sbg_fmu.__file__).resolve().parents[1]
"""Folder holding the ``sbg_fmu`` package and ``data/`` that are bundled."""
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
_LIBRARY_SUFFIX = {"win32": ".dll", "darwin": ".dylib"}.get(sys.platform, ".so")
"""The FMI library pythonfmu ships for this platform (the FMU would be unusable here without it)."""
_ENTRY_SOURCE = f'''"""Entry module of {MODEL_IDENTIFIER}.fmu: pythonfmu loads it from resources/.

The slave is sbg_fmu.slave.SBGMesh, imported from the sbg_fmu package bundled
next to this file (resources/ is first on sys.path).
"""
from sbg_fmu.slave import SBGMesh as _Slave


class {MODEL_IDENTIFIER}(_Slave):
    """Spiral-bevel-gear mesh: FMI 2.0 co-simulation slave (see sbg_fmu.slave)."""

    def __init__(self, **kwargs):
        # Keep this method: pythonfmu 0.7.0's loader re-executes this module at every
        # fmi2Instantiate and drops one reference to the module's globals it does not own;
        # a function defined here balances it (without one the second instance fails).
        super().__init__(**kwargs)
'''
CAPABILITIES = {"canHandleVariableCommunicationStepSize": True, "canGetAndSetFMUstate": True,
                "canSerializeFMUstate": True}


def build(out_dir: str | os.PathLike) -> Path:
    """Write ``out_dir/SBGMesh.fmu`` (model description completed, not yet validated); return its path."""
    from pythonfmu import builder
    from pythonfmu.builder import FmuBuilder

    if not any((Path(builder.HERE) / "resources" / "binaries").rglob(f"*{_LIBRARY_SUFFIX}")):
        raise RuntimeError(f"pythonfmu was imported from {builder.HERE}, which has no FMI binaries (an"
                           f" extracted FMU's bundled copy?): import pythonfmu before loading an FMU")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{MODEL_IDENTIFIER}.fmu"
    with tempfile.TemporaryDirectory(prefix="sbgmesh_build_") as tmp:
        tmp = Path(tmp)
        stage, entry_dir = tmp / "stage", tmp / "entry"
        stage.mkdir()
        entry_dir.mkdir()
        shutil.copytree(SOURCE_ROOT / "sbg_fmu", stage / "sbg_fmu", ignore=_IGNORE)
        shutil.copytree(SOURCE_ROOT / "data", stage / "data", ignore=_IGNORE)
        entry = entry_dir / f"{ENTRY_MODULE}.py"
        entry.write_text(_ENTRY_SOURCE)
        raw = tmp / "raw" / f"{MODEL_IDENTIFIER}.fmu"
        try:
            FmuBuilder.build_FMU(entry, dest=raw, project_files=[stage / "sbg_fmu", stage / "data"],
                                 **CAPABILITIES)
        finally:  # pythonfmu leaves the script folder on sys.path and the module imported
            while str(entry_dir) in sys.path:
                sys.path.remove(str(entry_dir))
            sys.modules.pop(ENTRY_MODULE, None)
        partial = out_dir / f".{MODEL_IDENTIFIER}.fmu.partial"
        rezip(raw, partial, model_description.complete,
              {"resources/requirements.txt": model_description.REQUIREMENTS})
    os.replace(partial, target)
    return target


def rezip(raw: Path, dest: Path, complete, extra: dict | None = None) -> None:
    """Copy pythonfmu's raw FMU to ``dest``: ``complete(xml_bytes)`` rewrites the model
    description, ``extra`` maps further archive names to their text."""
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "modelDescription.xml":
                data = complete(data)
            out.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)
        for name, text in (extra or {}).items():
            out.writestr(name, text)
