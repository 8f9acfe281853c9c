"""Largest Lyapunov exponent of an atlas point from the variational equations.

The exponent comes from :func:`harness.continuation.lyapunov.lyapunov_spectrum`
(Benettin/QR on the tangent map of the prescribed-speed model, renormalised
every mesh period), started on the point's last Poincaré sample. The exponent reported is that
of the first QR column, the largest exponent of the tangent map of
``(lambda, lambda_dot)``: the tangent map of the 3-D extended space is block
triangular (``[[M, c], [0, 1]]``), so the first two columns never leave the
``(lambda, lambda_dot)`` plane and the third carries the phase direction,
whose exponent is exactly zero and says nothing about the motion (taking the
largest of all three would report 0 for every periodic orbit). Its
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
    run = spec.convergence[:, 0]  # running estimate of the largest (lambda, lambda_dot) exponent [1/s]
    return float(run[-1] * period), float(run[-1]), float(abs(run[-1] - run[periods // 2 - 1]) * period)
