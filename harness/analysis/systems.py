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
