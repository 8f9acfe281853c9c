"""Time histories continued from a sweep's saved state (same branch).

A trace at ``omega_m / omega_n = r`` starts from the state saved after the
sweep point nearest to ``r`` (so it stays on the branch the sweep followed,
e.g. the backward one), sets the speed to ``r``, integrates ``transient``
mesh periods if ``r`` is not that point's speed, then samples
``samples_per_period`` times per mesh period. The result is the input format
of the analysis CLI: HDF5 with 1-D ``dte_bar``, attributes ``dt`` [s] and
``samples_per_mesh_period``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .backend import open_backend
from .spec import mesh_period
from .store import read_sweep, write_trace

TRACE_FIELDS = ("t", "dte_bar", "dte_bar_rate", "dmt", "contact", "mesh_phase")


@dataclass(frozen=True)
class TraceSpec:
    """What to record: speed, length and resolution.

    ``omega_ratio`` [-]; ``periods`` mesh periods recorded; ``samples_per_period``
    samples per mesh period; ``transient`` mesh periods run first when the
    speed differs from the nearest sweep point's.
    """

    omega_ratio: float
    periods: int = 1000
    samples_per_period: int = 32
    transient: int = 1000

    def __post_init__(self):
        if not self.omega_ratio > 0:
            raise ValueError(f"`omega_ratio` must be > 0, got {self.omega_ratio!r}")
        if self.periods < 1 or self.samples_per_period < 1 or self.transient < 0:
            raise ValueError("`periods` and `samples_per_period` must be >= 1, `transient` >= 0")


def record_trace(backend, ratio: float, periods: int, samples_per_period: int) -> dict:
    """Sample the backend ``samples_per_period`` times per mesh period for ``periods`` periods."""
    h = mesh_period(backend.omega_n, ratio) / samples_per_period
    n = periods * samples_per_period
    out = {k: np.empty(n) for k in TRACE_FIELDS}
    out["t"] = (np.arange(n) + 1) * h
    for k in range(n):
        backend.advance(h)
        s = backend.sample()
        for name in TRACE_FIELDS[1:]:
            out[name][k] = s[name]
    return out


def trace_from_sweep(sweep_folder, spec: TraceSpec, out_file=None, fmu_path=None, progress=None,
                     omega_n: float | None = None) -> dict:
    """Record a trace continued from the sweep in ``sweep_folder``; optionally write it.

    ``fmu_path`` overrides the FMU location stored with an FMU sweep; ``omega_n``
    [rad/s] the normalising frequency of ``spec.omega_ratio`` (default: the sweep's,
    see :class:`harness.spec.ModelSpec`).
    ``progress(done, total)`` is called after each recorded mesh period.
    Returns the dict of arrays (:data:`TRACE_FIELDS`) plus ``attrs``.
    """
    sweep = read_sweep(sweep_folder)
    model = sweep.spec.model if fmu_path is None else replace(sweep.spec.model, fmu_path=str(fmu_path))
    if omega_n is not None:
        model = replace(model, omega_n=float(omega_n))
    ratios = sweep.column("omega_ratio")
    i = int(np.argmin(np.abs(ratios - spec.omega_ratio)))
    start = sweep.points[i]
    backend = open_backend(model, start.omega_ratio)
    try:
        backend.set_state(start.state)
        backend.set_omega_ratio(spec.omega_ratio)
        if abs(start.omega_ratio - spec.omega_ratio) > 1e-12 and spec.transient:
            backend.advance(spec.transient * mesh_period(backend.omega_n, spec.omega_ratio))
        chunks = []
        step = max(1, spec.periods // 100)
        for done in range(0, spec.periods, step):
            chunks.append(record_trace(backend, spec.omega_ratio, min(step, spec.periods - done),
                                       spec.samples_per_period))
            if progress is not None:
                progress(min(done + step, spec.periods), spec.periods)
        omega_n = backend.omega_n
    finally:
        backend.close()
    h = mesh_period(omega_n, spec.omega_ratio) / spec.samples_per_period
    trace = {k: np.concatenate([c[k] for c in chunks]) for k in TRACE_FIELDS}
    trace["t"] = (np.arange(trace["t"].size) + 1) * h
    attrs = {"dt": h, "samples_per_mesh_period": spec.samples_per_period, "omega_ratio": spec.omega_ratio,
             "omega_n": omega_n, "omega_n_units": "rad/s", "mesh_period": h * spec.samples_per_period,
             "continued_from_omega_ratio": start.omega_ratio, "direction": sweep.spec.direction,
             "torque": model.torque, "stiffness": model.stiffness, "backend": sweep.backend,
             "half_backlash": "default (data set)" if model.half_backlash is None else model.half_backlash,
             "damping_ratio": "default (data set)" if model.damping_ratio is None else model.damping_ratio,
             "transient_periods": spec.transient, "t_units": "s after the trace start"}
    if out_file is not None:
        write_trace(trace, out_file, attrs)
    trace["attrs"] = attrs
    return trace
