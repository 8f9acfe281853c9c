"""The 0-1 test for chaos (Gottwald & Melbourne), correlation method."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validation import as_series, check_int, check_rng

C_LOW, C_HIGH = np.pi / 5, 4 * np.pi / 5
GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
MIN_SAMPLES = 100


def random_frequencies(rng: np.random.Generator, n: int = 100) -> np.ndarray:
    """``n`` frequencies c drawn uniformly from (pi/5, 4 pi/5) (Gottwald & Melbourne 2009)."""
    return check_rng(rng).uniform(C_LOW, C_HIGH, size=check_int(n, "n", 1))


def golden_frequencies(n: int = 100) -> np.ndarray:
    """``n`` deterministic, evenly spread frequencies in (pi/5, 4 pi/5).

    ``c_k = pi/5 + (3 pi / 5) frac((k + 1) g)``, g the golden ratio conjugate: a
    low-discrepancy sequence, for a reproducible test without a generator.
    """
    k = np.arange(1, check_int(n, "n", 1) + 1)
    return C_LOW + (C_HIGH - C_LOW) * np.mod(k * GOLDEN, 1.0)


@dataclass(frozen=True)
class ZeroOneResult:
    """K (median over c) and the per-frequency K_c; K ~ 0 regular, K ~ 1 chaotic."""

    K: float
    K_per_c: np.ndarray
    c_values: np.ndarray


def _mean_square_displacement(phi: np.ndarray, c: float, n_cut: int) -> np.ndarray:
    n = phi.shape[0]
    j = np.arange(1, n + 1)
    z = np.cumsum(phi * np.exp(1j * j * c))
    a = np.abs(z) ** 2
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.fft(z, nfft)
    cross = np.fft.ifft(f * np.conj(f))[: n_cut + 1].real  # sum_j Re(z_{j+k} conj z_j)
    cs = np.concatenate(([0.0], np.cumsum(a)))
    k = np.arange(1, n_cut + 1)
    total = (cs[n] - cs[k]) + cs[n - k]  # sum_j |z_{j+k}|^2 + |z_j|^2, j < n - k
    return (total - 2.0 * cross[1:]) / (n - k)


def zero_one_test(x, *, c_values=None, n_cut: int | None = None) -> ZeroOneResult:
    """Gottwald-Melbourne 0-1 test, correlation method.

    For each frequency c: ``p_c(n) + i q_c(n) = sum_{j<=n} phi_j e^{ijc}``, mean
    square displacement ``M_c(n)`` (n = 1..n_cut), corrected
    ``D_c(n) = M_c(n) - <phi>^2 (1 - cos nc) / (1 - cos c)``, and
    ``K_c = corr(n, D_c(n))``; ``K = median_c K_c``.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        Observable, at least 100 samples.
    c_values : array_like, optional
        Frequencies in (0, pi); default :func:`golden_frequencies` (100).
        Use :func:`random_frequencies` for the original random choice.
    n_cut : int, optional
        Largest displacement lag; default n_samples // 10.

    Returns
    -------
    ZeroOneResult

    Choosing parameters
    -------------------
    Oversampled flows look regular on short scales: subsample so that
    consecutive samples are roughly decorrelated (e.g. one sample per mean
    period, or Poincaré samples), and use >= 1000 samples. K is near 0 for
    periodic and quasi-periodic data, near 1 for chaotic data; values in
    between mean too little data or too fine sampling.

    References
    ----------
    G.A. Gottwald, I. Melbourne, On the implementation of the 0-1 test for
    chaos, SIAM J. Appl. Dyn. Syst. 8 (2009) 129-145, https://doi.org/10.1137/080718851
    G.A. Gottwald, I. Melbourne, A new test for chaos in deterministic
    systems, Proc. R. Soc. Lond. A 460 (2004) 603-611, https://doi.org/10.1098/rspa.2003.1183
    """
    phi = as_series(x, min_length=MIN_SAMPLES)
    c = golden_frequencies() if c_values is None else np.asarray(c_values, dtype=float)
    if c.ndim != 1 or c.size == 0 or np.any((c <= 0) | (c >= np.pi)):
        raise ValueError("`c_values` must be a non-empty 1-D array inside (0, pi).")
    n = phi.shape[0]
    n_cut = n // 10 if n_cut is None else check_int(n_cut, "n_cut", 3, n // 2)
    k = np.arange(1, n_cut + 1)
    mean2 = np.mean(phi) ** 2
    kc = np.empty(c.size)
    for t, ct in enumerate(c):
        d = _mean_square_displacement(phi, ct, n_cut) - mean2 * (1 - np.cos(k * ct)) / (
            1 - np.cos(ct))
        kc[t] = np.corrcoef(k, d)[0, 1] if np.std(d) > 0 else 0.0
    return ZeroOneResult(float(np.median(kc)), kc, c)
