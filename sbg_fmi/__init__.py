"""sbg_fmi: the FMI run-time of the gear model, Python side.

- :mod:`.variables`: the FMU's variable table (names, value references, units, start values), the
  interface contract every FMU kind of the project shares;
- :mod:`.slave`: ``SBGMesh``, the pythonfmu co-simulation slave that maps the table onto
  :class:`sbg_fmu.Model` (bundled into SBGMesh.fmu with :mod:`fmiglue` and :mod:`sbg_fmu`);
- :mod:`.driver` and :mod:`.errors`: the host side, an fmpy wrapper that drives an FMU of this table
  and turns its refusals into :class:`~.errors.FmuError`.

Importing the package imports none of them (the FMU imports only the slave; hosts only the driver).
"""
