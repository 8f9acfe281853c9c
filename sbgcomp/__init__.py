"""Companion slaves of the drivetrain co-simulation (bundled into each companion FMU as ``sbgcomp``).

The same package runs in the project and from an FMU's ``resources/``. It imports nothing but ``math``, pythonfmu and :mod:`fmiglue` (bundled
beside it in each companion FMU).
"""
