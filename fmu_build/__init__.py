"""fmu_build: turns :class:`sbg_fmi.slave.SBGMesh` into ``SBGMesh.fmu`` and validates it.

``sbg build --out DIR`` (:mod:`sbg.build`) writes ``DIR/SBGMesh.fmu``: pythonfmu packs the slave
(:mod:`sbg_fmi`) with the ``sbg_fmu`` package and its data sets as ``resources/sbg_fmi`` and
``resources/sbg_fmu``;
:mod:`fmu_build.model_description` then completes ``modelDescription.xml``
(units, InitialUnknowns, capability flags, exact start values) and adds
``resources/requirements.txt``; :mod:`fmu_build.validate` runs
``fmpy.validate_fmu`` and ``fmutool -check``.

Import what you need from the submodules (``from fmu_build.build import build``): importing the
package itself loads nothing, so that e.g. :mod:`sbg_fmi.driver` can drive an FMU without
importing the project's ``sbg_fmu`` (the FMU must load its bundled copy).
"""
