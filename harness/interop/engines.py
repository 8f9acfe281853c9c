"""The engine runners of the interoperability matrix: one scenario through fmpy, ecospy or libcosimpy.

This file imports only numpy and the engine: :func:`run_in` runs it as a plain script in a new
process of any interpreter (a fresh environment that holds neither the project nor, for a native
FMU, anything but the engines), so that every run is a cold start of its own.
"""
from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

COMPARED = ("DTE", "DTE_bar", "DTE_dot", "DMT", "mesh_phase", "pinion_speed", "pinion_angle", "gear_speed",
            "gear_angle", "step_rms_DTE_bar")


@dataclass(frozen=True)
class Scenario:
    """One co-simulation run: start values (parameters and constant inputs), fixed step, step count."""

    values: dict = field(default_factory=lambda: {"stiffness_model": "adaptive", "mode": "prescribed",
                                                  "T_m": 89.5, "n_s": 2.34 * 15688.0})
    # T_m is harness.regimes.LOW_TORQUE, written out: this file runs without the project's packages
    step_ns: int = 100_000
    steps: int = 200

    @property
    def step(self) -> float:
        return self.step_ns * 1e-9


SCENARIO = Scenario()


def run_fmpy(fmu: Path, scenario: Scenario) -> dict:
    """fmpy.simulate_fmu outputs after each step, {name: array (steps,)}."""
    from fmpy import simulate_fmu
    result = simulate_fmu(str(fmu), start_values=scenario.values, stop_time=scenario.steps * scenario.step,
                          output_interval=scenario.step, output=list(COMPARED))
    return {name: np.asarray(result[name][1:scenario.steps + 1]) for name in COMPARED}


def run_ecospy(fmu: Path, scenario: Scenario, proxy: bool = False) -> dict:
    """ecospy (fixed-step engine) outputs after each step; ``proxy``: the FMU runs out of process, in
    the ``proxyfmu`` server ecospy starts (its URI ``proxyfmu://localhost?file=PATH``)."""
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure
    EcosLib.set_log_level("warn")
    structure = EcosSimulationStructure()
    if proxy:
        _proxyfmu_on_path()
    structure.add_model("gear", f"proxyfmu://localhost?file={Path(fmu).resolve()}" if proxy else str(fmu))
    structure.add_parameter_set("start", {f"gear::{k}": v for k, v in scenario.values.items()})
    sim = EcosSimulation(structure=structure, step_size=scenario.step)
    try:
        if not sim.init(parameter_set="start"):
            raise RuntimeError(f"ecospy init failed: {EcosLib.get_last_error()}")
        rows = []
        for _ in range(scenario.steps):
            sim.step()
            rows.append([sim.get_real(f"gear::{name}") for name in COMPARED])
        sim.terminate()
    finally:
        sim.free()
        structure.free()
    return dict(zip(COMPARED, np.array(rows).T))


def run_ecospy_proxy(fmu: Path, scenario: Scenario) -> dict:
    """:func:`run_ecospy` with the FMU in ecospy's out-of-process ``proxyfmu`` server (a process that is
    not Python: it loads the FMU's binary with nothing prepared)."""
    return run_ecospy(fmu, scenario, proxy=True)


def _proxyfmu_on_path() -> None:
    """Put an executable copy of the ecospy wheel's ``proxyfmu`` server first on this process's PATH
    (ecospy starts it by name through the shell; the wheel ships it without an execute bit)."""
    import atexit
    import shutil

    import ecospy

    folder = Path(tempfile.mkdtemp(prefix="proxyfmu_"))
    atexit.register(shutil.rmtree, folder, True)
    shutil.copy2(Path(ecospy.__file__).parent / "binaries" / "proxyfmu", folder / "proxyfmu")
    (folder / "proxyfmu").chmod(0o755)
    os.environ["PATH"] = f"{folder}{os.pathsep}{os.environ.get('PATH', '')}"


def run_libcosimpy(fmu: Path, scenario: Scenario) -> dict:
    """libcosimpy (OSP libcosim, integer-nanosecond clock) outputs after each step."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=scenario.step_ns)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="gear"))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    for name, value in scenario.values.items():
        if isinstance(value, str):
            execution.string_initial_value(index, refs[name], value)
        else:
            execution.real_initial_value(index, refs[name], float(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = []
    for _ in range(scenario.steps):
        if not execution.step():
            raise RuntimeError(f"libcosim step failed: {execution.status()}")
        rows.append(observer.last_real_values(index, [refs[name] for name in COMPARED]))
    return dict(zip(COMPARED, np.array(rows).T))


_RUNNER = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("interop_runner", sys.argv[1])
interop = sys.modules["interop_runner"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(interop)
tool, fmu, scenario = sys.argv[2], sys.argv[3], interop.Scenario(**json.loads(sys.argv[4]))
outputs = getattr(interop, "run_" + tool)(fmu, scenario)
print(json.dumps({name: [float(x) for x in values] for name, values in outputs.items()}), flush=True)
"""


def run_in(python: str | os.PathLike, tool: str, fmu: Path, scenario: Scenario = SCENARIO) -> dict:
    """``run_<tool>`` in a new process of interpreter ``python`` (outputs as arrays, ``"wall_s"``: the
    process's wall time [s], a cold start: a new extraction and the FMU's first instantiation, and
    ``"exit_status"``: the process's, after its normal exit); RuntimeError with the exit code and the
    end of stderr if it printed no outputs."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["PYTHONNOUSERSITE"] = "1"
    with tempfile.TemporaryDirectory(prefix="sbgmesh_host_") as cwd:
        start = time.perf_counter()
        proc = subprocess.run([str(python), "-c", _RUNNER, str(Path(__file__).resolve()), tool, str(fmu),
                               json.dumps(asdict(scenario))], capture_output=True, text=True, cwd=cwd, env=env,
                              timeout=1800)
        wall = time.perf_counter() - start
    try:
        printed = json.loads(proc.stdout.strip().splitlines()[-1])
    except (IndexError, ValueError):
        raise RuntimeError(f"{tool} host process exited with {proc.returncode}: {proc.stderr[-1500:]}") from None
    outputs = {name: np.asarray(values) for name, values in printed.items()}
    outputs.update(wall_s=wall, exit_status=proc.returncode)
    return outputs
