"""Validation of a native FMU: ``fmpy.validate_fmu`` (zero problems) and ``fmutool -check`` (passes),
for FMI 2.0 and 3.0 alike."""
from __future__ import annotations

import os

from ..validate import ValidationReport, run_fmutool_check


def validate_native(fmu: str | os.PathLike) -> ValidationReport:
    """Both validators on a native FMU (its FMI version read from its model description)."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    version = read_model_description(str(fmu), validate=False).fmiVersion
    problems = tuple(validate_fmu(str(fmu)))
    passed, output = run_fmutool_check(fmu, version)
    return ValidationReport(problems, passed, output)
