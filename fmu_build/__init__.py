"""fmu_build: turns :class:`sbg_fmu.slave.SBGMesh` into ``SBGMesh.fmu`` and validates it.

``python -m fmu_build --out DIR`` (or ``sbg build --out DIR``) writes
``DIR/SBGMesh.fmu``: pythonfmu packs the slave with the ``sbg_fmu`` package and
the ``data/`` folder as ``resources/sbg_fmu`` and ``resources/data``;
:mod:`fmu_build.model_description` then completes ``modelDescription.xml``
(units, InitialUnknowns, capability flags, exact start values) and adds
``resources/requirements.txt``; :mod:`fmu_build.validate` runs
``fmpy.validate_fmu`` and ``fmutool -check``.

Import what you need from the submodules (``from fmu_build.build import build``): importing the
package itself loads nothing, so that e.g. :mod:`fmu_build.driver` can drive an FMU without
importing the project's ``sbg_fmu`` (the FMU must load its bundled copy).
"""
