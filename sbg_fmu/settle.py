"""When a run has settled on a periodic orbit: the early end of the atlas's transient.

A sweep point integrates a fixed transient (1000 mesh periods) before it
records, whatever the motion does. Most points of the gear pair settle on a
stable nT orbit long before that (measured on the benchmark grid: Poincaré
returns agree to 1e-10 b after 230-470 mesh periods from the previous speed's
state), and everything the atlas records of a periodic orbit follows from one
period of it. This module holds the test that a run has settled, applied by
:func:`sbg_fmu.lane_sweep.sweep_step_lanes` after every mesh period of the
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
  error bound ``NON_NORMAL R1 / (1 - rho) <= tol``; or, when both blocks are already below
  ``(1 - RHO_MAX) tol / NON_NORMAL`` (a run that starts on the orbit, at its round-off floor, where
  ``rho`` cannot be measured), with the bound of the slowest accepted contraction,
  ``NON_NORMAL R1 / (1 - RHO_MAX)``. P is a period of the orbit, not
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
within ``tol`` (1e-10 b in the benchmark) of a P-periodic repetition that keeps
shrinking. A run whose residuals stall above ``(1 - RHO_MAX) tol / NON_NORMAL``
(``rho`` near 1) does not settle either; it runs the whole transient, as without the test.

Before it settles a run may jump to the fixed point extrapolated from its last
residuals (:func:`extrapolated_orbit`, in the linear regime of the approach);
the test then runs on the fresh returns with the jump's contraction, and the
lane driver undoes the jumps of a run that does not settle within
:data:`VERIFY_PERIODS` (``sbg_fmu.lane_sweep._settling_transient``).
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

# per-period record of a settled run (``pstats`` of sbg_fmu.lane_sweep.SettleWork)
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
def settled_period(z, count, max_period, tol, s0, s1, known_period=0, known_rho=0.0):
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
    known_period, known_rho : int, float
        After an extrapolation jump (:func:`extrapolated_orbit`): only ``P = known_period`` is
        tested, with the contraction ``rho = known_rho`` of the jump's linear model (measured on the
        approach, where the residuals were far above the round-off floor that a good jump lands
        on), over one block of ``K`` fresh returns.
    """
    nb = z.shape[0]
    latest = (count - 1) % nb
    if known_period > 0:
        k = max(MIN_BLOCK, 2 * known_period)
        if count < k + known_period or _distance(z, latest, (count - 1 - known_period) % nb, s0, s1) > tol:
            return 0, np.inf
        bound = NON_NORMAL * _block_max(z, count - k + 1, count, known_period, s0, s1) / (1.0 - known_rho)
        if bound <= tol:
            return known_period, bound
        return 0, np.inf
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
        if max(r0, r1) * NON_NORMAL <= tol * (1.0 - RHO_MAX):
            # at the round-off floor already (no contraction measurable): the bound holds for
            # every contraction the test accepts
            return period, NON_NORMAL * r1 / (1.0 - RHO_MAX)
        if r0 > 0.0:
            rho = (r1 / r0) ** (period / k)
            if rho < RHO_MAX:
                bound = NON_NORMAL * r1 / (1.0 - rho)
                if bound <= tol:
                    return period, bound
        break
    return 0, np.inf


VERIFY_PERIODS = 200
"""Mesh periods after its first extrapolation jump within which a run must settle, else it is put back."""
JUMP_RESIDUAL = 1e-3
"""Largest latest residual ``|z_n - z_(n-P)|`` [b] at which the approach is extrapolated (linear regime)."""
JUMP_PARALLEL = 1e-3
"""Below this ``|sin|`` of the angle between two residuals the 2-D model is singular: the scalar one is used."""


@kernel(inline="always")
def _residual(z, n, period, s0, s1):
    """Scaled residual vector ``z_n - z_(n-P)`` (Eq. 10 units) of return number ``n``."""
    nb = z.shape[0]
    i, j = (n - 1) % nb, (n - 1 - period) % nb
    return (z[i, 0] - z[j, 0]) * s0, (z[i, 1] - z[j, 1]) * s1


@kernel
def extrapolated_orbit(z, count, max_period, s0, s1, out):
    """The fixed point of the period-P map that the last returns approach, extrapolated: ``(P, rho)``,
    its period (0: no extrapolation) and the spectral radius of the model, with
    ``out = (lambda, lambda_dot)`` [m, m/s].

    For the smallest ``P`` whose latest residual ``d2 = z_n - z_(n-P)`` is at most
    :data:`JUMP_RESIDUAL`, with ``d0, d1`` the residuals one and two applications of the map before
    and ``|d2| < |d1| < |d0|`` (max norm): the linear model ``d_(m+1) = J d_m`` of the map near its
    fixed point gives ``J = [d1 d2] [d0 d1]^-1`` (the 2-D minimal polynomial extrapolation) and the
    fixed point ``z* = z_n + J (I - J)^-1 d2``; when ``d0, d1`` are nearly parallel (a real dominant
    multiplier) the scalar model ``J = rho I``, ``rho = d2.d1 / d1.d1``. Accepted when ``J``'s
    spectral radius is below :data:`RHO_MAX` and the jump is at most ``2 |d2| / (1 - radius)``.
    The caller integrates on from ``z*`` and tests it with :func:`settled_period` on fresh returns.
    """
    nb = z.shape[0]
    n = count
    for period in range(1, max_period + 1):
        if count < 3 * period + 1:
            break
        d2x, d2y = _residual(z, n, period, s0, s1)
        r2 = max(abs(d2x), abs(d2y))
        if r2 > JUMP_RESIDUAL:
            continue
        d1x, d1y = _residual(z, n - period, period, s0, s1)
        d0x, d0y = _residual(z, n - 2 * period, period, s0, s1)
        r1, r0 = max(abs(d1x), abs(d1y)), max(abs(d0x), abs(d0y))
        if not (r2 < r1 < r0):
            return 0, 0.0
        det = d0x * d1y - d0y * d1x
        if abs(det) > JUMP_PARALLEL * np.hypot(d0x, d0y) * np.hypot(d1x, d1y):
            # J = [d1 d2] [d0 d1]^-1
            j00 = (d1x * d1y - d2x * d0y) / det
            j01 = (d2x * d0x - d1x * d1x) / det
            j10 = (d1y * d1y - d2y * d0y) / det
            j11 = (d2y * d0x - d1y * d1x) / det
        else:
            rho = (d2x * d1x + d2y * d1y) / (d1x * d1x + d1y * d1y)
            j00, j01, j10, j11 = rho, 0.0, 0.0, rho
        tr, dt = j00 + j11, j00 * j11 - j01 * j10
        disc = tr * tr - 4.0 * dt
        if disc < 0.0:
            radius = np.sqrt(max(dt, 0.0))
        else:
            sq = np.sqrt(disc)
            radius = max(abs(0.5 * (tr + sq)), abs(0.5 * (tr - sq)))
        if not radius < RHO_MAX:
            return 0, 0.0
        # (I - J)^-1 d2, then J times it
        a00, a01, a10, a11 = 1.0 - j00, -j01, -j10, 1.0 - j11
        da = a00 * a11 - a01 * a10
        if da == 0.0:
            return 0, 0.0
        ux = (a11 * d2x - a01 * d2y) / da
        uy = (-a10 * d2x + a00 * d2y) / da
        jx, jy = j00 * ux + j01 * uy, j10 * ux + j11 * uy
        if not max(abs(jx), abs(jy)) <= 2.0 * r2 / (1.0 - radius):
            return 0, 0.0
        i = (n - 1) % nb
        out[0] = z[i, 0] + jx / s0
        out[1] = z[i, 1] + jy / s1
        return period, radius
    return 0, 0.0
