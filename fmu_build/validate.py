"""Validation of a built FMU: ``fmpy.validate_fmu`` (zero problems) and ``fmutool -check`` (passes).

Both checks always run; :class:`ValidationReport` collects everything found.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

def fmutool_pass_lines(fmi_version: str = "2.0") -> tuple[str, str]:
    """Lines ``fmutool -check`` prints for a conforming FMU of FMI ``fmi_version`` ("2.0", "3.0")."""
    return (f"This FMU seems to be compliant with FMI-{fmi_version}.",
            f"No semantic error against the FMI-{fmi_version[0]} standard.")


FMUTOOL_PASS_LINES = fmutool_pass_lines("2.0")
"""Lines ``fmutool -check`` prints for a conforming FMI 2.0 FMU."""


@dataclass(frozen=True)
class ValidationReport:
    """Result of :func:`validate`.

    Attributes
    ----------
    fmpy_problems : tuple of str
        Problems reported by ``fmpy.validation.validate_fmu`` (empty: none).
    fmutool_passed : bool
        ``fmutool -check`` exited 0, printed both :data:`FMUTOOL_PASS_LINES` and no ERROR line.
    fmutool_output : str
        Its combined output.
    """

    fmpy_problems: tuple[str, ...]
    fmutool_passed: bool
    fmutool_output: str

    @property
    def ok(self) -> bool:
        return not self.fmpy_problems and self.fmutool_passed

    def summary(self) -> str:
        lines = [f"fmpy.validate_fmu: {len(self.fmpy_problems)} problem(s)"]
        lines += [f"  {p}" for p in self.fmpy_problems]
        lines.append(f"fmutool -check: {'passed' if self.fmutool_passed else 'FAILED'}")
        lines += [f"  {line}" for line in self.fmutool_output.strip().splitlines()]
        return "\n".join(lines)


def fmutool_command() -> list[str]:
    """The ``fmutool`` executable: next to this interpreter, else on PATH."""
    local = Path(sys.executable).parent / "fmutool"
    if local.is_file() and os.access(local, os.X_OK):
        return [str(local)]
    found = shutil.which("fmutool")
    if found is None:
        raise FileNotFoundError("`fmutool` not found: pip install fmu-manipulation-toolbox")
    return [found]


def run_fmutool_check(fmu: str | os.PathLike, fmi_version: str = "2.0") -> tuple[bool, str]:
    """Run ``fmutool -input FMU -check`` on an FMU of FMI ``fmi_version``; return (passed, output)."""
    proc = subprocess.run([*fmutool_command(), "-input", str(fmu), "-check"], capture_output=True, text=True,
                          timeout=300)
    output = proc.stdout + proc.stderr
    lines = [line.split("|", 1)[-1].strip() for line in output.splitlines()]
    passed = (proc.returncode == 0 and all(expected in lines for expected in fmutool_pass_lines(fmi_version))
              and not any(line.startswith("ERROR") for line in output.splitlines()))
    return passed, output


def validate(fmu: str | os.PathLike) -> ValidationReport:
    """Run both validators on ``fmu``."""
    from fmpy.validation import validate_fmu

    problems = tuple(validate_fmu(str(fmu)))
    passed, output = run_fmutool_check(fmu)
    return ValidationReport(problems, passed, output)
