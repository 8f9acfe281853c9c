"""When a run has settled on a periodic orbit: the early end of the atlas's transient.

A sweep point integrates a fixed transient (1000 mesh periods) before it
records, whatever the motion does. Most points of the gear pair settle on a
stable nT orbit long before that (measured on the benchmark grid: Poincaré
returns agree to 1e-10 b after 230-470 mesh periods from the previous speed's
state), and everything the atlas records of a periodic orbit follows from one
period of it. This module holds the test that a run has settled, applied by
:func:`sbg_fmu.batch.sweep_step_lanes` after every mesh period of the
transient, and the layout of the per-period records from which the record
window is rebuilt.

The test (returns ``z_n`` on the section, after ``n`` mesh periods, in the
units of Eq. 10: ``(lambda / b, lambda_dot / (b omega_n))``, distances in the
max norm):

* residuals ``r_n(P) = |z_n - z_{n-P}|`` for ``P = 1 .. max_period``;
* for the smallest ``P`` whose latest residual is at most ``tol``: the block
  maxima ``R1 = max r_n(P)`` over the last ``K = max(8, 2 P)`` returns and
  ``R0`` over the ``K`` before them give the contraction of the period-P map,
  ``rho = (R1 / R0)^(P / K)``;
* the run has settled on a P-periodic orbit when ``rho < RHO_MAX`` and the
  error bound ``NON_NORMAL R1 / (1 - rho) <= tol``. P is a period of the orbit, not
  always its least one: an approach that turns by about half a turn per
  period (the damped mesh oscillation near omega_m / omega_n = 2) shrinks the
  period-2 residuals before the period-1 ones. The record does not care (it
  repeats P periods of the orbit), and the classifier finds the least period.

The bound is that of a contraction: if each application of the period-P map
shrinks the residual by ``rho``, each of the last P returns ``z_n`` lies within
``sum_{m>=1} |z_{n+mP} - z_{n+(m-1)P}| <= R1 sum_m rho^m = R1 / (1 - rho)`` of the
orbit (the first of those residuals is one not yet seen, taken as at most R1);
:data:`NON_NORMAL` = 2 allows for an elliptic approach of aspect ratio up to 2. ``rho`` is
estimated from the data (block maxima, so that a rotating, complex pair of
multipliers does not fake a contraction), so the bound is an estimate, checked
against full transients in ``tests/sbg_fmu/test_settle.py``. Chaotic and
quasi-periodic motion never pass: they would need ``2 K`` consecutive returns
within ``tol`` (1e-10 b by default) of a P-periodic repetition that keeps
shrinking. A run whose residuals stall at its round-off floor (``rho`` near 1)
does not settle either; it runs the whole transient, as without the test.
"""
from __future__ import annotations

import numpy as np

from .jit import kernel

RHO_MAX = 0.99
"""Largest estimated contraction of the period-P map accepted (the bound is then 200 R1)."""
NON_NORMAL = 2.0
"""Allowance of the bound for an approach along an ellipse rather than a circle (a rotating, non-normal
period-P map: the max-norm residual then shrinks unevenly, by up to the ellipse's aspect ratio)."""
MIN_BLOCK = 8
"""Fewest returns per block of the contraction estimate: ``K = max(MIN_BLOCK, 2 P)``."""
MAX_PERIOD = 64
"""Largest period tested (the classifier's, ``harness.classify.MAX_PERIOD``)."""
BUFFER = 2 * max(MIN_BLOCK, 2 * MAX_PERIOD) + MAX_PERIOD
"""Returns kept per run: two blocks of the largest period plus that period."""

# per-period record of a settled run (``pstats`` of sbg_fmu.batch.SettleWork)
PS_SUM_SQ, PS_MIN, PS_MAX, PS_T_SEP, PS_T_BACK, PS_SUM_END, PS_SUM_SQ_END, PS_N_END = range(8)
N_PS = 8


def block(period: int) -> int:
    """Returns per block of the contraction estimate of period ``period``."""
    return max(MIN_BLOCK, 2 * period)


@kernel(inline="always")
def _distance(z, i, j, s0, s1):
    """Max-norm distance of stored returns ``i`` and ``j`` scaled by ``(s0, s1)``."""
    return max(abs(z[i, 0] - z[j, 0]) * s0, abs(z[i, 1] - z[j, 1]) * s1)


@kernel(inline="always")
def _block_max(z, first, last, period, s0, s1):
    """``max r_n(period)`` over return numbers ``first .. last`` (stored at ``(n - 1) mod BUFFER``)."""
    nb = z.shape[0]
    out = 0.0
    for n in range(first, last + 1):
        out = max(out, _distance(z, (n - 1) % nb, (n - 1 - period) % nb, s0, s1))
    return out


@kernel
def settled_period(z, count, max_period, tol, s0, s1):
    """``(P, bound)`` when the run has settled on a P-periodic orbit (module docstring), else ``(0, inf)``.

    Parameters
    ----------
    z : (BUFFER, 2) float array
        Returns ``(lambda, lambda_dot)`` [m, m/s]; return number ``n`` (after ``n`` mesh periods)
        at row ``(n - 1) mod BUFFER``.
    count : int
        Returns stored so far (the latest is number ``count``).
    max_period : int
        Largest ``P`` tested (at most :data:`MAX_PERIOD`).
    tol : float
        Accepted error bound [units of b, Eq. 10].
    s0, s1 : float
        ``1 / b`` [1/m] and ``1 / (b omega_n)`` [s/m]: the section's scaling.
    """
    nb = z.shape[0]
    latest = (count - 1) % nb
    for period in range(1, max_period + 1):
        k = max(MIN_BLOCK, 2 * period)
        if count < 2 * k + period:
            break  # longer periods need still more returns
        if _distance(z, latest, (count - 1 - period) % nb, s0, s1) > tol:
            continue
        # the smallest candidate period decides: settled on it, or not (yet)
        r1 = _block_max(z, count - k + 1, count, period, s0, s1)
        if r1 == 0.0:
            return period, 0.0  # K returns repeating exactly
        r0 = _block_max(z, count - 2 * k + 1, count - k, period, s0, s1)
        if r0 > 0.0:
            rho = (r1 / r0) ** (period / k)
            if rho < RHO_MAX:
                bound = NON_NORMAL * r1 / (1.0 - rho)
                if bound <= tol:
                    return period, bound
        break
    return 0, np.inf
