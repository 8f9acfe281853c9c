"""Largest Lyapunov exponent of an atlas point from the variational equations, on the phase grid.

Benettin/QR on the tangent map of ``(lambda, lambda_dot)`` of the prescribed-speed
model, renormalised every mesh period, started on the point's last Poincaré
sample: :func:`sbg_fmu.grid_variational.lyapunov_exponents`, the 2 x 2 tangent
system integrated with the phase-grid stepper (the same state sequence as
:func:`harness.continuation.lyapunov.lyapunov_spectrum`'s general variational
stepper up to rounding; their exponents agree within the running estimate's
uncertainty, tested). The phase direction of the extended space is left out:
the tangent map of the 3-D extended space is block triangular
(``[[M, c], [0, 1]]``), its exponent is exactly zero and says nothing about the
motion (taking the largest of all three would report 0 for every periodic
orbit). The exponent reported is that of the first QR column, the largest of
``M``. Its uncertainty is the change of the running estimate over the second
half of the averaging window, ``|lambda(N) - lambda(N/2)|``: the estimate of a
periodic orbit converges like ``1/N``, of a chaotic one like ``N^-1/2``.
"""
from __future__ import annotations

import numpy as np

from harness.continuation.periodmap import PeriodMap
from sbg_fmu.grid_variational import lyapunov_exponents
from sbg_fmu.model import Model


def period_map(model: Model) -> PeriodMap:
    """The stroboscopic map of a row's model (prescribed speed)."""
    return PeriodMap(model)


def largest_exponent(pmap: PeriodMap, z, ratio: float, periods: int) -> tuple[float, float, float]:
    """``(per mesh period [-], per second [1/s], uncertainty per mesh period [-])`` at ``z`` on the
    section ``(lambda/b, lambda_bar')`` and ``omega_m/omega_n = ratio``; NaN if the run diverges."""
    if not (isinstance(periods, (int, np.integer)) and periods >= 2):
        raise ValueError(f"`periods` must be an integer >= 2, got {periods!r}")
    pmap.set_parameters(ratio=ratio)
    b = pmap.half_backlash
    scale = np.array([1.0 / b, 1.0 / (b * pmap.omega_n)])
    run = lyapunov_exponents(pmap.p, pmap.kernel.tables, pmap.model.method, pmap.to_state(z),
                             pmap.steps_per_period(), int(periods), scale)[:, 0]
    if not np.isfinite(run[-1]):
        return np.nan, np.nan, np.nan
    period = pmap.period()
    return float(run[-1] * period), float(run[-1]), float(abs(run[-1] - run[periods // 2 - 1]) * period)
