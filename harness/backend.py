"""The backends of a sweep: :class:`DirectBackend` (in-process :class:`sbg_fmu.Model`) and
:func:`open_backend`, which picks it or :class:`harness.fmu.FmuBackend` (an FMU through fmpy) for a
:class:`harness.spec.ModelSpec`. Both make the same sequence of calls into the same physics, so they
agree to rounding (tested to 1e-12); the protocol is :class:`harness.spec.Backend`.
"""
from __future__ import annotations

import math

import numpy as np

from sbg_fmi.errors import FmuError

from .spec import Backend, ModelSpec, PeriodSample, model_config


class DirectBackend:
    """:class:`Backend` on :class:`sbg_fmu.Model` in this process.

    The model starts in static equilibrium at mesh phase 0 at the first speed.
    """

    name = "direct"

    def __init__(self, spec: ModelSpec, ratio: float):
        from sbg_fmu import Model
        self._model = Model(model_config(spec), torque=spec.torque)
        self.omega_n = self._model.gear.omega_n if spec.omega_n is None else float(spec.omega_n)
        self.set_omega_ratio(ratio)

    def set_omega_ratio(self, ratio: float) -> None:
        self._model.set_inputs(n_s=ratio * self.omega_n * 60.0 / (2.0 * math.pi * self._model.gear.teeth_pinion))

    def advance(self, duration: float) -> PeriodSample:
        from sbg_fmu import SolverError
        try:
            s = self._model.advance(duration)
        except SolverError as exc:
            raise FmuError(f"Model.advance({duration!r})", None, str(exc), diverged=True) from None
        o = self._model.outputs()
        return PeriodSample(o["DTE_bar"], self._model.dimensionless_rate(), o["mesh_phase"], o["DMT"],
                            math.sqrt(s.mean_square_dte_bar), s.min_dte_bar, s.max_dte_bar,
                            s.separation_fraction, s.backside_fraction)

    def sample(self) -> dict:
        o = self._model.outputs()
        return {"dte_bar": o["DTE_bar"], "dte_bar_rate": self._model.dimensionless_rate(),
                "dmt": o["DMT"], "contact": o["contact"], "mesh_phase": o["mesh_phase"]}

    def get_state(self) -> bytes:
        return np.asarray(self._model.get_state(), dtype="<f8").tobytes()

    def set_state(self, state: bytes) -> None:
        self._model.set_state(np.frombuffer(state, dtype="<f8"))

    def close(self) -> None:
        self._model = None


def open_backend(spec: ModelSpec, ratio: float) -> Backend:
    """A fresh backend for ``spec`` at ``omega_m / omega_n = ratio`` (static start)."""
    if spec.backend == "direct":
        return DirectBackend(spec, ratio)
    from .fmu import FmuBackend
    return FmuBackend(spec, ratio)
