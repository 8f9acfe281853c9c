"""Largest Lyapunov exponent of an atlas point from the variational equations.

The exponent comes from :func:`harness.continuation.lyapunov.lyapunov_spectrum`
(Benettin/QR on the tangent map of the prescribed-speed model, renormalised
every mesh period), started on the point's last Poincaré sample. Its
uncertainty is the change of the running estimate over the second half of the
averaging window, ``|lambda(N) - lambda(N/2)|``: the estimate of a periodic
orbit converges like ``1/N``, of a chaotic one like ``N^-1/2``.
"""
from __future__ import annotations

import numpy as np

from harness.continuation.lyapunov import lyapunov_spectrum
from harness.continuation.periodmap import PeriodMap
from sbg_fmu.model import Model, SolverError


def period_map(model: Model) -> PeriodMap:
    """The stroboscopic map of a row's model (prescribed speed)."""
    return PeriodMap(model)


def largest_exponent(pmap: PeriodMap, z, ratio: float, periods: int) -> tuple[float, float, float]:
    """``(per mesh period [-], per second [1/s], uncertainty per mesh period [-])`` at ``z`` on the
    section ``(lambda/b, lambda_bar')`` and ``omega_m/omega_n = ratio``; NaN if the run diverges."""
    try:
        spec = lyapunov_spectrum(pmap, np.asarray(z, dtype=float), ratio, periods, transient=0)
    except SolverError:
        return np.nan, np.nan, np.nan
    period = pmap.period()
    column = int(np.argmax(spec.convergence[-1]))
    half = spec.convergence[periods // 2 - 1, column]
    return (float(spec.per_mesh_period[0]), float(spec.per_second[0]),
            float(abs(spec.convergence[-1, column] - half) * period))
