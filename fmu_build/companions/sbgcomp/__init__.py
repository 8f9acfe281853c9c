"""Companion slaves of the drivetrain co-simulation (bundled into each companion FMU as ``sbgcomp``).

Imports inside this package are relative, so it works both as
``fmu_build.companions.sbgcomp`` (in the project) and as ``sbgcomp`` (from an
FMU's ``resources/``). It imports nothing but ``math``, pythonfmu and :mod:`fmiglue` (bundled
beside it in each companion FMU).
"""
