"""Periodic orbits beyond sweeps: shooting, continuation, Floquet stability, Lyapunov spectrum.

Works on the prescribed-speed model of :mod:`sbg_fmu` (the paper's SDOF,
Eq. 13) through its stroboscopic map once per mesh period, with derivatives
from the variational equations (:mod:`sbg_fmu.variational`).
See ``docs/continuation.md``.
"""
from .bifurcation import Cascade, FEIGENBAUM_DELTA, feigenbaum_ratios, follow_cascade, switch_at_period_doubling
from .continuation import Bifurcation, Branch, ContinuationOptions, continue_branch, test_functions
from .lyapunov import LyapunovSpectrum, kaplan_yorke_dimension, lyapunov_spectrum
from .periodmap import MapValue, PeriodMap
from .shooting import ConvergenceError, NewtonOptions, PeriodicOrbit, floquet_multipliers, shoot

__all__ = ["Bifurcation", "Branch", "Cascade", "ContinuationOptions", "ConvergenceError", "FEIGENBAUM_DELTA",
           "LyapunovSpectrum", "MapValue", "NewtonOptions", "PeriodMap", "PeriodicOrbit", "continue_branch",
           "feigenbaum_ratios", "floquet_multipliers", "follow_cascade", "kaplan_yorke_dimension",
           "lyapunov_spectrum", "shoot", "switch_at_period_doubling", "test_functions"]
