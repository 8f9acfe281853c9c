"""The harness's own co-simulation master (fmpy), fixed communication step.

Algorithms (``t_n = n H``, never a running sum):

- ``"jacobi"``: every FMU steps ``[t_n, t_n + H]`` with the inputs it holds;
  then every connection copies ``source.output(t_{n+1}) -> target.input``.
  This is the scheme of ecospy's and libcosim's fixed-step algorithms; with
  the companions' outputs changing only in ``doStep`` it is independent of the
  order of the transfers, so the three engines can agree to rounding.
- ``"gauss-seidel"``: the FMUs step one after the other in the system's
  component order; before its step each FMU's inputs are set from the latest
  outputs (so a component later in the order sees outputs already at
  ``t_{n+1}``). The drivetrain puts the inertias first and the shafts last:
  each shaft then sees both flanges at ``t_{n+1}`` and its extrapolated
  torque is the one for ``t_{n+2}``, which the inertias hold over
  ``[t_{n+1}, t_{n+2}]`` (an end-of-step torque instead of Jacobi's
  one-step-old one). A shaft fed one flange at ``t_{n+1}`` and the other at
  ``t_n`` would see a twist error ``H w`` (0.03 rad at 1300 rad/s): do not order
  a shaft between its two inertias.

Before the first step every connection is transferred once (the start values
of the inputs are consistent with the initial outputs, so this changes
nothing for the example). A refused step (fmi2Discard/Error) raises
:class:`sbg_fmi.errors.FmuError` naming the component, the call, the time and its log.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sbg_fmi.driver import Driver
from sbg_fmi.errors import FmuError

from .system import Drivetrain

ALGORITHMS = ("jacobi", "gauss-seidel")


@dataclass(frozen=True)
class Result:
    """Recorded signals at the communication points ``t`` (shape ``(n_steps + 1,)``), keyed ``component.variable``."""

    t: np.ndarray
    signals: dict
    engine: str
    failure: str | None = None
    """Why the run stopped early (``stop_on_error=True``), else None."""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def window(self, start: float) -> np.ndarray:
        """Boolean mask of ``t >= start``."""
        return self.t >= start - 1e-12


def default_record(system: Drivetrain) -> tuple[str, ...]:
    """Every Real output of the components that the checks and plots use."""
    names = {"SBGMotor": ("phi", "w", "tau_drive", "E_drive"), "SBGShaft": ("tau", "P_damp"),
             "SBGLoad": ("phi", "w", "tau_drag", "E_drag"),
             "SBGMesh": ("DTE", "DTE_bar", "DTE_dot", "DMT", "pinion_speed", "pinion_angle", "gear_speed",
                         "gear_angle", "step_rms_DTE_bar", "step_min_DTE_bar", "step_max_DTE_bar",
                         "step_separation_fraction")}
    return tuple(f"{c.name}.{v}" for c in system.components for v in names[c.fmu])


def _check(status: int, what: str, driver: Driver) -> None:
    if status != 0:
        raise driver.error(what, status)


def run(system: Drivetrain, unzipdirs: dict, algorithm: str = "jacobi", step: float | None = None,
        stop_time: float | None = None, record: tuple[str, ...] | None = None,
        stop_on_error: bool = False) -> Result:
    """Co-simulate ``system``; ``unzipdirs`` maps model identifier -> extracted FMU folder.

    Parameters
    ----------
    algorithm : {"jacobi", "gauss-seidel"}
    step, stop_time : float, optional
        Communication step and stop time [s] (default: the system's).
    record : tuple of str, optional
        ``component.variable`` names recorded at every communication point (default :func:`default_record`).
    stop_on_error : bool
        On a refused step return the run up to the last good point (``Result.failure`` says why)
        instead of raising :class:`sbg_fmi.errors.FmuError`.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"`algorithm` must be one of {ALGORITHMS}, got {algorithm!r}")
    step = system.step if step is None else step
    stop_time = system.stop_time if stop_time is None else stop_time
    if not (step > 0 and stop_time > 0):
        raise ValueError(f"`step` and `stop_time` must be > 0, got {step!r}, {stop_time!r}")
    n_steps = int(round(stop_time / step))
    record = default_record(system) if record is None else record
    drivers = {}
    try:
        for c in system.components:
            d = Driver(unzipdirs[c.fmu], c.values, instance_name=c.name)
            drivers[c.name] = d
            _check(d.init_status, f"{c.name}: {d.failed_call}", d)
        links = [(drivers[k.source], drivers[k.source].variables[k.output].valueReference,
                  drivers[k.target], drivers[k.target].variables[k.input].valueReference, k.target)
                 for k in system.connections]
        incoming = {c.name: [x for x in links if x[4] == c.name] for c in system.components}
        by_comp: dict[str, list] = {}
        for index, name in enumerate(record):
            comp, var = name.split(".", 1)
            by_comp.setdefault(comp, []).append((index, drivers[comp].variables[var].valueReference))
        out = np.empty((n_steps + 1, len(record)))

        def sample(row):
            for comp, items in by_comp.items():
                out[row, [i for i, _ in items]] = drivers[comp].fmu.getReal([vr for _, vr in items])

        def transfer(items):
            for src, svr, dst, dvr, _ in items:
                dst.fmu.setReal([dvr], src.fmu.getReal([svr]))

        transfer(links)
        sample(0)
        order = [(c.name, drivers[c.name]) for c in system.components]
        done, failure = n_steps, None
        for n in range(n_steps):
            t = n * step
            try:
                for name, d in order:
                    if algorithm == "gauss-seidel":
                        transfer(incoming[name])
                    _check(d.do_step(step, t), f"{name}: doStep at t = {t!r} s, H = {step!r} s", d)
            except FmuError as exc:
                if not stop_on_error:
                    raise
                done, failure = n, str(exc)
                break
            if algorithm == "jacobi":
                transfer(links)
            sample(n + 1)
    finally:
        for d in drivers.values():
            d.free()
    t = np.arange(done + 1) * step
    return Result(t, {name: out[: done + 1, i].copy() for i, name in enumerate(record)}, f"fmpy-{algorithm}",
                  failure)


def extract_all(fmus: dict, dest: str | os.PathLike) -> dict:
    """Extract each FMU (identifier -> path) into ``dest/<identifier>``; identifier -> folder."""
    from fmpy import extract
    return {k: extract(str(v), str(Path(dest) / k)) for k, v in fmus.items()}
