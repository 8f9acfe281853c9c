"""Fixtures of the FMI contract tests: the native FMUs (``native_fmus`` of tests/conftest.py, built once
per session) extracted once, each FMI version as a parameter, and a one-case host process.

The test modules import these fixtures by name. ``SBG_CONTRACT_FMU2`` / ``SBG_CONTRACT_FMU3``
point the tests at other FMU files instead (an FMI 2.0 / 3.0 co-simulation FMU with SBGMesh's
variables), e.g. ``SBG_CONTRACT_FMU2=DIR/SBGMesh.fmu`` runs the FMI 2.0 cases on the pythonfmu FMU.
"""
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import extract

HERE = Path(__file__).resolve().parent
KINDS = tuple(k for k in ("fmi2", "fmi3") if os.environ.get(f"SBG_CONTRACT_FMU{k[-1]}")) or ("fmi2", "fmi3")
"""The FMI versions under test: both native builds, or those that ``SBG_CONTRACT_FMU2``/``3`` name."""


@pytest.fixture(scope="session")
def contract_unzipdirs(native_fmus, tmp_path_factory) -> dict:
    return {kind: Path(extract(str(path), str(tmp_path_factory.mktemp(f"unzipped_{kind}"))))
            for kind, path in native_fmus.items()}


@pytest.fixture(params=KINDS)
def kind(request) -> str:
    """Each FMI version of :data:`KINDS`."""
    return request.param


def run_case(unzipdir, case: str, timeout: float = 600, **params) -> dict:
    """``contract_host.py`` case ``case`` on ``unzipdir`` in a new process; its report. A process
    that does not exit normally fails the test with its signal and the end of its stderr."""
    proc = subprocess.run([sys.executable, str(HERE / "contract_host.py"), str(unzipdir), case, json.dumps(params)],
                          capture_output=True, text=True, timeout=timeout)
    if proc.returncode:
        how = (f"killed by {signal.Signals(-proc.returncode).name}" if proc.returncode < 0
               else f"exit status {proc.returncode}")
        pytest.fail(f"host process of case {case} {params}: {how}; stderr: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])
