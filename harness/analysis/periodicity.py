"""Periodicity from Poincaré samples (nT detection) and the Feigenbaum ratio."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validation import as_points, check_int, check_positive
from .zero_one import zero_one_test

MIN_SAMPLES_FOR_ZERO_ONE = 200
ROUNDOFF_ULPS = 1000  # round-off floor: 1000 machine epsilons (2e-13) of the magnitude
ZERO_ONE_SPLIT = 0.5


@dataclass(frozen=True)
class PeriodResult:
    """Classification of once-per-forcing-period samples.

    period : n of an nT orbit (0 when none was found); regime : 'periodic',
    'quasi-periodic' or 'chaotic'; tolerance : the return distance accepted
    [unit of samples]; residual : the largest return distance at ``period``
    (or the smallest over all tested n when aperiodic); spread : RMS distance
    of the samples from their centroid; zero_one_K : K of the 0-1 test on
    the first coordinate (NaN if periodic or too few samples).
    """

    period: int
    regime: str
    tolerance: float
    residual: float
    spread: float
    zero_one_K: float


def _return_residual(p: np.ndarray, n: int) -> float:
    """``max_i ||p_{i+n} - p_i||`` (Euclidean) of points ``p`` (n_samples, dim)."""
    return np.max(np.linalg.norm(p[n:] - p[:-n], axis=1))


def classify_period(samples, *, max_period: int = 64, rtol: float = 1e-3,
                    atol: float = 0.0) -> PeriodResult:
    """Detect an nT orbit in Poincaré samples, else tell quasi-periodic from chaotic.

    Tolerance rule: ``tol = rtol * spread + atol + 1000 eps_mach max|p|``, where
    ``spread`` is the RMS distance of the samples from their centroid (the
    attractor's size in the section) and the last term is a round-off floor of
    2e-13 relative: iterated maps and integrators settle on fixed points into
    round-off cycles of a few ulps, which are no orbit of the dynamics. The
    period is the smallest n <= max_period with every return
    ``||p_{i+n} - p_i|| <= tol`` over all samples. Otherwise the 0-1 test (deterministic
    frequencies) on the first coordinate decides: ``K < 0.5`` quasi-periodic
    (a torus section: regular but not closing), else chaotic. With fewer than
    200 samples and no period it raises ValueError instead of guessing.

    Parameters
    ----------
    samples : array_like, shape (n_samples, dim)
        Once-per-forcing-period states after transients; n_samples must exceed
        ``2 * max_period`` and be >= 200 for an aperiodic verdict.
    max_period : int, default 64
        Largest n tested (>= 32 covers the paper's 16T windows with margin).
    rtol : float, default 1e-3
        Return tolerance relative to the spread.
    atol : float, default 0
        Absolute floor [unit of samples], e.g. the integrator's error.

    Returns
    -------
    PeriodResult
    """
    p = as_points(samples)
    max_period = check_int(max_period, "max_period", 1)
    if p.shape[0] <= 2 * max_period:
        raise ValueError(f"`samples` needs more than 2 * max_period = {2 * max_period} "
                         f"samples, got {p.shape[0]}.")
    rtol, atol = check_positive(rtol, "rtol"), check_positive(atol, "atol", allow_zero=True)
    spread = float(np.sqrt(np.mean(np.sum((p - p.mean(axis=0)) ** 2, axis=1))))
    tol = rtol * spread + atol + ROUNDOFF_ULPS * np.finfo(float).eps * float(np.abs(p).max())
    smallest = np.inf
    for n in range(1, max_period + 1):  # the smallest period first: the rest is not needed then
        r = _return_residual(p, n)
        if r <= tol:
            return PeriodResult(n, "periodic", tol, float(r), spread, float("nan"))
        smallest = min(smallest, r)
    if p.shape[0] < MIN_SAMPLES_FOR_ZERO_ONE:
        raise ValueError(f"no period <= {max_period} found and too few samples "
                         f"({p.shape[0]} < {MIN_SAMPLES_FOR_ZERO_ONE}) to tell "
                         "quasi-periodic from chaotic.")
    k = zero_one_test(p[:, 0]).K
    regime = "quasi-periodic" if k < ZERO_ONE_SPLIT else "chaotic"
    return PeriodResult(0, regime, tol, float(smallest), spread, k)


@dataclass(frozen=True)
class FeigenbaumEstimate:
    """Feigenbaum ratios of consecutive period-doubling intervals.

    ratios : (n_points - 2,) ``delta_k = (p_k - p_{k-1}) / (p_{k+1} - p_k)``;
    delta : the last ratio (the best one: closest to the accumulation point);
    accumulation : ``p_n + (p_n - p_{n-1}) / (delta - 1)``, the geometric
    extrapolation of the cascade's limit [unit of the parameter].
    """

    ratios: np.ndarray
    delta: float
    accumulation: float


def feigenbaum(points) -> FeigenbaumEstimate:
    """Feigenbaum ratio from a monotone sequence of period-doubling parameters.

    Parameters
    ----------
    points : array_like, shape (n_points,), n_points >= 3
        Parameter values of successive doublings (1T->2T, 2T->4T, ...),
        increasing or decreasing (a backward sweep gives a decreasing one).

    Returns
    -------
    FeigenbaumEstimate
        delta tends to 4.669201... for one-dimensional quadratic maps.

    References
    ----------
    M.J. Feigenbaum, Quantitative universality for a class of nonlinear
    transformations, J. Stat. Phys. 19 (1978) 25-52, https://doi.org/10.1007/BF01020332
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 1 or p.shape[0] < 3 or not np.all(np.isfinite(p)):
        raise ValueError(f"`points` must be 1-D, finite, with >= 3 values, got shape {p.shape}.")
    d = np.diff(p)
    if not (np.all(d > 0) or np.all(d < 0)):
        raise ValueError("`points` must be strictly monotone.")
    ratios = d[:-1] / d[1:]
    delta = float(ratios[-1])
    return FeigenbaumEstimate(ratios, delta, float(p[-1] + d[-1] / (delta - 1.0)))
