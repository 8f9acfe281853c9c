"""Delay embedding and the choice of the delay.

Functions
---------
embed : method of delays, (n_samples,) -> (n_points, dim).
ami : average mutual information curve I(tau).
delay_from_ami : first local minimum of I(tau).
autocorrelation : normalised autocorrelation curve.
delay_from_acf : first zero crossing of the autocorrelation.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ._validation import as_series, check_int


def embedding_length(n_samples: int, dim: int, delay: int) -> int:
    """Number of delay vectors obtained from ``n_samples`` samples."""
    return n_samples - (dim - 1) * delay


def embed(x, dim: int, delay: int) -> np.ndarray:
    """Delay-embed a scalar series.

    ``y_i = (x_i, x_{i+delay}, ..., x_{i+(dim-1) delay})`` (Takens 1981).

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        Scalar series, any unit.
    dim : int
        Embedding dimension m >= 1.
    delay : int
        Delay tau >= 1 in samples.

    Returns
    -------
    points : ndarray, shape (n_samples - (dim - 1) * delay, dim)
        A C-contiguous copy (not a strided view), in the unit of ``x``.

    References
    ----------
    F. Takens, Detecting strange attractors in turbulence, Lecture Notes in
    Mathematics 898 (1981) 366-381, https://doi.org/10.1007/BFb0091924
    """
    x = as_series(x)
    dim = check_int(dim, "dim", 1)
    delay = check_int(delay, "delay", 1)
    n = embedding_length(x.shape[0], dim, delay)
    if n < 2:
        raise ValueError(
            f"`x` is too short for dim={dim}, delay={delay}: needs more than "
            f"{(dim - 1) * delay + 1} samples, got {x.shape[0]}."
        )
    out = np.empty((n, dim))
    for k in range(dim):
        out[:, k] = x[k * delay: k * delay + n]
    return out


@dataclass(frozen=True)
class DelayCurve:
    """A curve over delays: ``values[k]`` belongs to ``lags[k]`` samples.

    ``unit`` names the unit of ``values`` ("nats" for mutual information,
    "1" for the autocorrelation).
    """

    lags: np.ndarray
    values: np.ndarray
    unit: str


@njit(cache=True)
def _ami_kernel(codes, n_bins, max_lag):
    n = codes.shape[0]
    out = np.zeros(max_lag + 1)
    joint = np.zeros((n_bins, n_bins))
    for lag in range(max_lag + 1):
        joint[:, :] = 0.0
        m = n - lag
        for i in range(m):
            joint[codes[i], codes[i + lag]] += 1.0
        pa = joint.sum(axis=1) / m
        pb = joint.sum(axis=0) / m
        s = 0.0
        for a in range(n_bins):
            for b in range(n_bins):
                if joint[a, b] > 0.0:
                    p = joint[a, b] / m
                    s += p * np.log(p / (pa[a] * pb[b]))
        out[lag] = s
    return out


def ami(x, max_lag: int, n_bins: int = 32) -> DelayCurve:
    """Average mutual information between ``x_i`` and ``x_{i+tau}``.

    ``I(tau) = sum_ab p_ab(tau) ln(p_ab(tau) / (p_a p_b))`` with the marginals
    of each lag recomputed over the overlapping samples, from a histogram of
    ``n_bins`` equal-width bins spanning the range of ``x`` (Fraser & Swinney
    1986 use adaptive partitions; equal bins give the same first minimum in
    practice and cost O(n) per lag).

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    max_lag : int
        Largest delay in samples, 1 <= max_lag < n_samples - 1.
    n_bins : int, default 32
        Histogram bins per axis, >= 2.

    Returns
    -------
    DelayCurve
        ``lags`` = 0..max_lag [samples], ``values`` = I(tau) [nats].

    Choosing parameters
    -------------------
    ``max_lag`` must pass the first minimum, a few times the dominant period
    divided by four is safe. With n samples, keep ``n_bins**2`` well below n
    (32 bins for 10^4-10^6 samples).

    References
    ----------
    A.M. Fraser, H.L. Swinney, Independent coordinates for strange attractors
    from mutual information, Phys. Rev. A 33 (1986) 1134-1140,
    https://doi.org/10.1103/PhysRevA.33.1134
    """
    x = as_series(x, min_length=4)
    max_lag = check_int(max_lag, "max_lag", 1, x.shape[0] - 2)
    n_bins = check_int(n_bins, "n_bins", 2)
    lo, hi = x.min(), x.max()
    if hi == lo:
        raise ValueError("`x` is constant: mutual information is undefined.")
    codes = np.minimum(((x - lo) / (hi - lo) * n_bins).astype(np.int64), n_bins - 1)
    values = _ami_kernel(codes, n_bins, max_lag)
    return DelayCurve(np.arange(max_lag + 1), values, "nats")


def first_local_minimum(values) -> int:
    """Index of the first strict local minimum (-1 if the curve has none)."""
    v = np.asarray(values, dtype=float)
    for k in range(1, v.shape[0] - 1):
        if v[k] < v[k - 1] and v[k] <= v[k + 1]:
            return k
    return -1


def delay_from_ami(curve: DelayCurve) -> int:
    """Delay [samples] at the first local minimum of an :func:`ami` curve.

    Raises ValueError when the curve has no minimum (increase ``max_lag``).
    """
    k = first_local_minimum(curve.values)
    if k < 0:
        raise ValueError("the AMI curve has no local minimum: increase `max_lag`.")
    return int(curve.lags[k])


def autocorrelation(x, max_lag: int) -> DelayCurve:
    """Normalised autocorrelation ``r(tau)``, tau = 0..max_lag, via the FFT.

    Biased estimator ``r(tau) = sum_i (x_i - m)(x_{i+tau} - m) / sum_i (x_i - m)^2``.
    """
    x = as_series(x, min_length=4)
    max_lag = check_int(max_lag, "max_lag", 1, x.shape[0] - 2)
    d = x - x.mean()
    if not np.any(d):
        raise ValueError("`x` is constant: autocorrelation is undefined.")
    nfft = 1 << int(np.ceil(np.log2(2 * x.shape[0])))
    f = np.fft.rfft(d, nfft)
    acf = np.fft.irfft(f * np.conj(f), nfft)[: max_lag + 1]
    return DelayCurve(np.arange(max_lag + 1), acf / acf[0], "1")


def delay_from_acf(curve: DelayCurve) -> int:
    """Delay [samples] at the first zero crossing of an autocorrelation curve."""
    below = np.nonzero(curve.values <= 0.0)[0]
    if below.size == 0:
        raise ValueError("the autocorrelation never crosses zero: increase `max_lag`.")
    return int(curve.lags[below[0]])
