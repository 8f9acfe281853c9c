"""Reference dynamical systems for validation, examples and benchmarks.

Lorenz (1963) flow integrated by classical RK4 at a fixed step, Hénon (1976)
and logistic maps iterated exactly. Initial transients are discarded. All
generators are deterministic given their arguments.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._validation import check_int, check_positive

RK4_SUBSTEPS = 10


@njit(cache=True)
def _lorenz_rhs(s, sigma, rho, beta):
    return np.array([sigma * (s[1] - s[0]), s[0] * (rho - s[2]) - s[1], s[0] * s[1] - beta * s[2]])


@njit(cache=True)
def _lorenz_kernel(n, dt, n_transient, sigma, rho, beta, s0):
    h = dt / RK4_SUBSTEPS
    out = np.empty((n, 3))
    s = s0.copy()
    for i in range(n + n_transient):
        for _ in range(RK4_SUBSTEPS):
            k1 = _lorenz_rhs(s, sigma, rho, beta)
            k2 = _lorenz_rhs(s + 0.5 * h * k1, sigma, rho, beta)
            k3 = _lorenz_rhs(s + 0.5 * h * k2, sigma, rho, beta)
            k4 = _lorenz_rhs(s + h * k3, sigma, rho, beta)
            s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if i >= n_transient:
            out[i - n_transient] = s
    return out


def lorenz(n: int, dt: float = 0.01, n_transient: int = 5000,
           params: tuple = (10.0, 28.0, 8.0 / 3.0), initial=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Lorenz flow sampled every ``dt`` time units, shape (n, 3) = (x, y, z).

    RK4 with ``dt / 10`` internal steps. Largest Lyapunov exponent for the
    default parameters: 0.9056 per time unit (Sprott 2003).
    """
    n = check_int(n, "n", 1)
    dt = check_positive(dt, "dt")
    sigma, rho, beta = (float(p) for p in params)
    return _lorenz_kernel(n, dt, check_int(n_transient, "n_transient", 0), sigma, rho, beta,
                          np.asarray(initial, dtype=float))


@njit(cache=True)
def _henon_kernel(n, n_transient, a, b, x0, y0):
    out = np.empty((n, 2))
    x, y = x0, y0
    for i in range(n + n_transient):
        x, y = 1.0 - a * x * x + y, b * x
        if i >= n_transient:
            out[i - n_transient, 0] = x
            out[i - n_transient, 1] = y
    return out


def henon(n: int, a: float = 1.4, b: float = 0.3, n_transient: int = 1000,
          initial=(0.1, 0.1)) -> np.ndarray:
    """Hénon map orbit, shape (n, 2) = (x, y). LLE 0.41922 per iteration (Sprott 2003)."""
    n = check_int(n, "n", 1)
    return _henon_kernel(n, check_int(n_transient, "n_transient", 0), float(a), float(b),
                         float(initial[0]), float(initial[1]))


@njit(cache=True)
def _logistic_kernel(n, r, n_transient, x0):
    out = np.empty(n)
    x = x0
    for i in range(n + n_transient):
        x = r * x * (1.0 - x)
        if i >= n_transient:
            out[i - n_transient] = x
    return out


def logistic(n: int, r: float = 4.0, n_transient: int = 1000, initial: float = 0.3) -> np.ndarray:
    """Logistic map orbit ``x <- r x (1 - x)``, shape (n,). LLE ln 2 at r = 4."""
    n = check_int(n, "n", 1)
    if not 0.0 < r <= 4.0:
        raise ValueError(f"`r` must lie in (0, 4], got {r}.")
    if not 0.0 < initial < 1.0:
        raise ValueError(f"`initial` must lie in (0, 1), got {initial}.")
    return _logistic_kernel(n, float(r), check_int(n_transient, "n_transient", 0), float(initial))


DUFFING = (0.3, 0.5, 1.2)  # damping delta, forcing gamma, frequency omega: a chaotic double well


@njit(cache=True)
def _duffing_rhs(t, s, delta, gamma, omega):
    x, v, a, b = s[0], s[1], s[2], s[3]  # state and one tangent vector (a, b)
    return np.array([v, -delta * v + x - x ** 3 + gamma * np.cos(omega * t),
                     b, -delta * b + (1.0 - 3.0 * x * x) * a])


@njit(cache=True)
def _duffing_kernel(n, per_period, substeps, n_transient, delta, gamma, omega, s0):
    h = 2.0 * np.pi / omega / (per_period * substeps)
    out = np.empty((n, 2))
    s = s0.copy()
    log_growth = 0.0
    for i in range(n + n_transient):
        for k in range(substeps):
            t = (i * substeps + k) * h  # t0 + n h, never a running sum
            k1 = _duffing_rhs(t, s, delta, gamma, omega)
            k2 = _duffing_rhs(t + 0.5 * h, s + 0.5 * h * k1, delta, gamma, omega)
            k3 = _duffing_rhs(t + 0.5 * h, s + 0.5 * h * k2, delta, gamma, omega)
            k4 = _duffing_rhs(t + h, s + h * k3, delta, gamma, omega)
            s = s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        norm = np.sqrt(s[2] * s[2] + s[3] * s[3])
        s[2] /= norm
        s[3] /= norm
        if i >= n_transient:
            out[i - n_transient, 0] = s[0]
            out[i - n_transient, 1] = s[1]
            log_growth += np.log(norm)
    return out, log_growth / (n * substeps * h)


def duffing(n: int, samples_per_period: int = 16, params: tuple = DUFFING,
            n_transient_periods: int = 200, initial=(0.1, 0.0)) -> tuple[np.ndarray, float]:
    """Forced double-well Duffing oscillator ``x'' + delta x' - x + x^3 = gamma cos(omega t)``.

    Sampled ``samples_per_period`` times per forcing period ``2 pi / omega``,
    starting at forcing phase 0, so ``states[::samples_per_period]`` is its
    stroboscopic Poincaré section. RK4 at 320 steps per forcing period; a tangent
    vector integrated alongside by the variational equations and renormalised
    every sample gives the largest Lyapunov exponent (Benettin et al. 1980),
    an estimate independent of any time-series method.

    Parameters
    ----------
    n : int
        Samples kept after the transient.
    samples_per_period : int, default 16
    params : (delta, gamma, omega), default (0.3, 0.5, 1.2)
        A chaotic attractor (Guckenheimer & Holmes 1983, Section 2.2).
    n_transient_periods : int, default 200
    initial : (x, x') at t = 0

    Returns
    -------
    (states, lle) : (n, 2) array of (x, x') and the largest Lyapunov exponent
        [1/time unit] over the kept samples.

    References
    ----------
    J. Guckenheimer, P. Holmes, Nonlinear Oscillations, Dynamical Systems, and
    Bifurcations of Vector Fields, Springer (1983), https://doi.org/10.1007/978-1-4612-1140-2
    G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Lyapunov characteristic
    exponents for smooth dynamical systems, Meccanica 15 (1980) 9-20,
    https://doi.org/10.1007/BF02128236
    """
    n = check_int(n, "n", 1)
    per = check_int(samples_per_period, "samples_per_period", 1)
    delta, gamma, omega = (float(p) for p in params)
    check_positive(omega, "omega")
    s0 = np.array([float(initial[0]), float(initial[1]), 1.0, 0.0])
    transient = check_int(n_transient_periods, "n_transient_periods", 0) * per
    return _duffing_kernel(n, per, max(1, 320 // per), transient, delta, gamma, omega, s0)
