"""Run the SSP package with ecospy and with libcosimpy; results in the master's :class:`Result` form.

Both engines load the pythonfmu FMUs in this process (the FMUs import numpy and
numba from this interpreter). Both use a fixed-step Jacobi scheme: every FMU
steps, then the connections are transferred; they also transfer outputs in
initialization mode, which is why each shaft starts from its ``tau_start``
parameter rather than from its (then not yet valid) flange inputs.
libcosim's time is an integer number of nanoseconds: the step must be a whole
number of ns.
"""
from __future__ import annotations

import os

import numpy as np

from sbg_fmi.errors import FmuError

from .master import Result
from .system import Drivetrain
from .ssp import PARAMETER_SET


def run_ecospy(ssp_file: str | os.PathLike, system: Drivetrain, record: tuple[str, ...],
               step: float | None = None, stop_time: float | None = None) -> Result:
    """Run ``ssp_file`` with ecospy (``EcosSimulation``, parameter set :data:`PARAMETER_SET`)."""
    from ecospy import EcosLib, EcosSimulation

    step = system.step if step is None else step
    n_steps = int(round((system.stop_time if stop_time is None else stop_time) / step))
    EcosLib.set_log_level("warn")
    names = [n.replace(".", "::", 1) for n in record]
    out = np.empty((n_steps + 1, len(record)))
    sim = EcosSimulation(step_size=step, ssp_path=str(ssp_file))
    try:
        if not sim.init(0.0, PARAMETER_SET):
            raise FmuError("ecospy init", None, str(EcosLib.get_last_error()))
        sim.step(1)  # ecospy reports outputs only after a step: sample 0 is taken from step 1's start
        out[1] = [sim.get_real(n) for n in names]
        for n in range(1, n_steps):
            sim.step(1)
            out[n + 1] = [sim.get_real(k) for k in names]
    finally:
        sim.terminate()
        sim.free()
    out[0] = np.nan
    return Result(np.arange(n_steps + 1) * step, {k: out[:, i].copy() for i, k in enumerate(record)}, "ecospy")


def run_libcosim(ssp_file: str | os.PathLike, system: Drivetrain, record: tuple[str, ...],
                 step: float | None = None, stop_time: float | None = None) -> Result:
    """Run ``ssp_file`` with libcosimpy (``CosimExecution.from_ssp_file``, fixed step in ns)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    step = system.step if step is None else step
    step_ns = round(step * 1e9)
    if abs(step_ns - step * 1e9) > 1e-6 * step * 1e9:
        raise ValueError(f"libcosim needs a step of whole nanoseconds, got {step!r} s")
    n_steps = int(round((system.stop_time if stop_time is None else stop_time) / step))
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp_file), step_size=step_ns)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    plan: dict[int, list] = {}
    for column, name in enumerate(record):
        comp, var = name.split(".", 1)
        refs = {v.name.decode(): v.reference for v in execution.slave_variables(index[comp])}
        plan.setdefault(index[comp], []).append((column, refs[var]))
    out = np.full((n_steps + 1, len(record)), np.nan)
    for n in range(n_steps):
        if not execution.step(1):
            raise FmuError(f"libcosim step {n} (t = {n * step!r} s)", None, str(execution.status()))
        for slave, items in plan.items():
            out[n + 1, [c for c, _ in items]] = observer.last_real_values(slave, [r for _, r in items])
    del execution
    return Result(np.arange(n_steps + 1) * step, {k: out[:, i].copy() for i, k in enumerate(record)}, "libcosim")
