"""Build the companion FMUs (``SBGMotor.fmu``, ``SBGShaft.fmu``, ``SBGLoad.fmu``) with pythonfmu.

Each FMU's ``resources/`` holds a distinct entry module (``sbgcomp_motor.py``
...) that only subclasses the slave of :mod:`.sbgcomp.slaves`, the
``sbgcomp`` package itself (identical in all three FMUs, so whichever copy a
host imports first serves all of them) and pythonfmu. The model description is
completed by :func:`.model_description.complete`; the archive is written next
to its destination and renamed into place.
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

from fmu_build.build import rezip

from . import model_description
from .sbgcomp.table import TABLES

PACKAGE_DIR = Path(__file__).resolve().parent / "sbgcomp"
MODELS = {"SBGMotor": ("sbgcomp_motor", "Motor"), "SBGShaft": ("sbgcomp_shaft", "Shaft"),
          "SBGLoad": ("sbgcomp_load", "Load")}
"""Model identifier -> (entry module, slave class in sbgcomp.slaves)."""
TABLE_OF = {"SBGMotor": TABLES["Motor"], "SBGShaft": TABLES["Shaft"], "SBGLoad": TABLES["Load"]}
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc")
_CAPABILITIES = {"canHandleVariableCommunicationStepSize": True, "canGetAndSetFMUstate": True,
                 "canSerializeFMUstate": True}


def _entry_source(identifier: str, slave: str) -> str:
    return f'''"""Entry module of {identifier}.fmu (pythonfmu loads it from resources/); see sbgcomp.slaves.{slave}."""
from sbgcomp.slaves import {slave} as _Slave


class {identifier}(_Slave):
    """{slave} companion slave of the sbg-fmu drivetrain."""

    def __init__(self, **kwargs):
        # Keep a function defined in this module: pythonfmu 0.7.0's loader re-executes the entry
        # module at every fmi2Instantiate and drops one reference to its globals (see fmu_build.build).
        super().__init__(**kwargs)
'''


def build(identifier: str, out_dir: str | os.PathLike) -> Path:
    """Write ``out_dir/<identifier>.fmu`` (model description completed); return its path."""
    from pythonfmu.builder import FmuBuilder

    if identifier not in MODELS:
        raise ValueError(f"`identifier` must be one of {sorted(MODELS)}, got {identifier!r}")
    module, slave = MODELS[identifier]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix="sbgcomp_build_") as tmp:
        tmp = Path(tmp)
        stage, entry_dir = tmp / "stage", tmp / "entry"
        shutil.copytree(PACKAGE_DIR, stage / "sbgcomp", ignore=_IGNORE)
        entry_dir.mkdir()
        entry = entry_dir / f"{module}.py"
        entry.write_text(_entry_source(identifier, slave))
        raw = tmp / "raw" / f"{identifier}.fmu"
        saved_path = list(sys.path)
        sys.path.insert(0, str(stage))
        try:
            FmuBuilder.build_FMU(entry, dest=raw, project_files=[stage / "sbgcomp"], **_CAPABILITIES)
        finally:  # pythonfmu leaves its folders on sys.path and the modules imported
            sys.path[:] = saved_path
            for name in [m for m in sys.modules if m == module or m == "sbgcomp" or m.startswith("sbgcomp.")]:
                sys.modules.pop(name)
        partial = out_dir / f".{identifier}.fmu.partial"
        rezip(raw, partial, lambda xml: model_description.complete(xml, TABLE_OF[identifier]))
    os.replace(partial, target)
    return target


def build_all(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Build the three companion FMUs into ``out_dir``; model identifier -> path."""
    return {identifier: build(identifier, out_dir) for identifier in MODELS}
