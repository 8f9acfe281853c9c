"""fmu_build: turns :class:`sbg_fmu.slave.SBGMesh` into ``SBGMesh.fmu`` and validates it.

``python -m fmu_build --out DIR`` (or ``sbg build --out DIR``) writes
``DIR/SBGMesh.fmu``: pythonfmu packs the slave with the ``sbg_fmu`` package and
the ``data/`` folder as ``resources/sbg_fmu`` and ``resources/data``;
:mod:`fmu_build.model_description` then completes ``modelDescription.xml``
(units, InitialUnknowns, capability flags, exact start values) and adds
``resources/requirements.txt``; :mod:`fmu_build.validate` runs
``fmpy.validate_fmu`` and ``fmutool -check``.
"""
from .build import MODEL_IDENTIFIER, build

__all__ = ["MODEL_IDENTIFIER", "build"]
