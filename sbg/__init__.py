"""The ``sbg`` command, the layer above :mod:`sbg_fmu`, :mod:`fmu_build` and :mod:`harness`.

Nothing below imports this package: the model (:mod:`sbg_fmu`) knows neither the
FMU build nor the harness, and the command line that combines them lives here.
"""
