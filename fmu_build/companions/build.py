"""Build the companion FMUs (``SBGMotor.fmu``, ``SBGShaft.fmu``, ``SBGLoad.fmu``) through the one build flow.

Each FMU's ``resources/`` holds a distinct entry module (``sbgmotor_fmu.py``
...) that only subclasses the slave of :mod:`sbgcomp.slaves`, the ``sbgcomp``
package itself and :mod:`fmiglue` (identical in all FMUs, so whichever copy a
host imports first serves all of them) and pythonfmu; see
:func:`fmu_build.build.build_fmu`. The model description is completed by
:func:`.model_description.complete`.
"""
from __future__ import annotations

import os
from pathlib import Path

from fmu_build.build import build_fmu, entry_source

from . import model_description
import sbgcomp
from sbgcomp.table import TABLES

PACKAGE_DIR = Path(sbgcomp.__file__).resolve().parent
MODELS = {"SBGMotor": "Motor", "SBGShaft": "Shaft", "SBGLoad": "Load"}
"""Model identifier -> slave class in sbgcomp.slaves."""
TABLE_OF = {identifier: TABLES[slave] for identifier, slave in MODELS.items()}


def build(identifier: str, out_dir: str | os.PathLike) -> Path:
    """Write ``out_dir/<identifier>.fmu`` (model description completed); return its path."""
    if identifier not in MODELS:
        raise ValueError(f"`identifier` must be one of {sorted(MODELS)}, got {identifier!r}")
    slave = MODELS[identifier]
    entry = entry_source(identifier, "sbgcomp.slaves", slave, f"{slave} companion slave of the sbg-fmu drivetrain.")
    table = TABLE_OF[identifier]
    return build_fmu(identifier, entry, {"sbgcomp": PACKAGE_DIR},
                     lambda xml: model_description.complete(xml, table), out_dir)


def build_all(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Build the three companion FMUs into ``out_dir``; model identifier -> path."""
    return {identifier: build(identifier, out_dir) for identifier in MODELS}
