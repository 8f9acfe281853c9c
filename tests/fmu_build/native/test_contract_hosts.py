"""Hosts that are not Python processes run the FMU with nothing prepared: a C host with an empty
environment (``env -i``: no LD_PRELOAD, no PYTHONHOME) for each FMI version, and the ``ecos``
command-line tool of the ecospy wheel (needs Debian's libtbb12), ecospy's out-of-process ``proxyfmu``
server, and (slow) fmpy in a fresh virtual environment holding nothing else. Each is a new process that must exit
normally; the outputs equal fmpy's ``simulate_fmu`` as the interoperability matrix requires (C hosts:
to ``RTOL`` of each output's range; fmpy passes step sizes ``t_next - t`` that differ from the C
hosts' in the last bits, which moves the internal steps by as much; the bit-identity of C hosts is
``test_equivalence_c_hosts``'s), ecos's to its CSV's 6 decimals.
"""
import signal
import subprocess
import sys

import numpy as np
import pytest
from contract_fixtures import kind  # noqa: F401 - fixture

from harness.interop import engines
from harness.interop import matrix as interop

SCENARIO = interop.Scenario(steps=100)


def _how(status):
    return f"killed by {signal.Signals(-status).name}" if status < 0 else f"exit status {status}"


def _run(runner, *args):
    try:
        return runner(*args)
    except RuntimeError as exc:  # the host printed nothing usable: say how it ended
        raise AssertionError(str(exc)) from None


def test_c_host_with_an_empty_environment_runs_the_fmu_and_equals_fmpy(native_fmus, kind):
    fmu = native_fmus[kind]
    assert interop.host_process_env(fmu) == {}  # the FMU is not a pythonfmu one: env -i
    reference = interop.run_fmpy(fmu, SCENARIO)
    outputs = _run(interop.run_c_host, fmu, SCENARIO)
    assert outputs["exit_status"] == 0, _how(outputs["exit_status"])
    assert interop.agreement(reference, outputs) <= interop.RTOL


def test_ecos_command_line_tool_runs_the_fmu_with_an_empty_environment_and_exits_normally(native_fmus, kind):
    fmu = native_fmus[kind]
    at_start = interop.Scenario(values={}, steps=SCENARIO.steps)
    outputs = _run(interop.run_ecos_cli, fmu, at_start)
    assert outputs["exit_status"] == 0, _how(outputs["exit_status"])
    reference = interop.run_fmpy(fmu, at_start)
    for name in interop.COMPARED:
        assert np.max(np.abs(outputs[name] - np.round(reference[name], interop.ECOS_DECIMALS))) <= 1e-6, name


def test_ecospy_out_of_process_proxy_runs_the_fmu_and_equals_fmpy(native_fmus, kind):
    """ecospy's ``proxyfmu`` server is a process that is not Python (SBGMesh.fmu dies there by SIGSEGV)."""
    fmu = native_fmus[kind]
    outputs = _run(engines.run_in, sys.executable, "ecospy_proxy", fmu, SCENARIO)
    assert outputs["exit_status"] == 0, _how(outputs["exit_status"])
    assert interop.agreement(interop.run_fmpy(fmu, SCENARIO), outputs) <= interop.RTOL


@pytest.mark.slow
def test_a_fresh_virtual_environment_with_fmpy_alone_simulates_both_native_fmus(native_fmus, tmp_path):
    """Nothing but fmpy (and what it pulls in) installed: no numpy pin, scipy or numba of the project's."""
    python = interop.fresh_env(tmp_path / "venv", None, hosts=("fmpy",))
    listed = subprocess.run([str(python), "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True,
                            check=True).stdout.lower()
    assert "fmpy==" in listed and "numba" not in listed and "scipy" not in listed
    for kind in sorted(native_fmus):
        outputs = _run(engines.run_in, python, "fmpy", native_fmus[kind], SCENARIO)
        assert outputs["exit_status"] == 0, (kind, _how(outputs["exit_status"]))
        assert interop.agreement(interop.run_fmpy(native_fmus[kind], SCENARIO), outputs) == 0.0, kind
