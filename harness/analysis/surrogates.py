"""Surrogate data tests: iAAFT surrogates and a rank test with a nonlinear statistic.

The null hypothesis is a linear Gaussian process observed through a static,
monotone, possibly nonlinear measurement function. Iterated amplitude-adjusted
Fourier transform (iAAFT) surrogates (Schreiber & Schmitz 1996) realise it:
each has exactly the data's values (a permutation of them) and, to a stated
accuracy, the data's power spectrum, and nothing else of the data. A
statistic that is sensitive to nonlinear structure is computed for the data
and for ``n`` surrogates; the null is rejected at significance ``1 / (n + 1)``
(one-sided) when the data's value is the most extreme of all ``n + 1``
(Theiler et al. 1992; 19 surrogates for 0.05, 39 for 0.05 two-sided).

Statistics (:class:`Statistic`): the error of a nonlinear (nearest-neighbour,
"method of analogues") predictor, smaller for deterministic data (one-sided);
and the time-reversal asymmetry, zero for any time-reversible process, which
every linear Gaussian process is (two-sided).

References
----------
T. Schreiber, A. Schmitz, Improved surrogate data for nonlinearity tests,
Phys. Rev. Lett. 77 (1996) 635-638, https://doi.org/10.1103/PhysRevLett.77.635
J. Theiler, S. Eubank, A. Longtin, B. Galdrikian, J.D. Farmer, Testing for
nonlinearity in time series: the method of surrogate data, Physica D 58 (1992)
77-94, https://doi.org/10.1016/0167-2789(92)90102-S
T. Schreiber, A. Schmitz, Surrogate time series, Physica D 142 (2000) 346-382,
https://doi.org/10.1016/S0167-2789(00)00043-9
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from . import _neighbours as nb
from ._validation import as_series, check_int, check_rng
from .embedding import embed
from .options import Metric

MAX_ITERATIONS = 1000
MIN_SAMPLES = 64


class Statistic(enum.Enum):
    """Discriminating statistic of :func:`surrogate_test` and its sidedness."""

    PREDICTION_ERROR = "prediction_error"  # one-sided: data smaller than every surrogate
    TIME_REVERSAL = "time_reversal"        # two-sided: data the largest or the smallest

    @property
    def two_sided(self) -> bool:
        return self is Statistic.TIME_REVERSAL


def iaaft(x, *, rng: np.random.Generator, max_iter: int = MAX_ITERATIONS) -> np.ndarray:
    """One iAAFT surrogate of ``x`` (Schreiber & Schmitz 1996).

    From a random permutation of ``x``, alternate (1) keep the Fourier phases
    and give every frequency the data's amplitude, (2) give the result the
    data's values in its own rank order, until the rank order no longer
    changes or the spectrum error (:func:`spectrum_error`) of the
    rank-ordered series stops decreasing (or ``max_iter``). The surrogate
    returned is the rank-ordered one with the smallest spectrum error: its
    values are exactly those of ``x``.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        At least 64 samples, not constant.
    rng : numpy.random.Generator
        Draws the initial permutation.
    max_iter : int, default 1000

    Returns
    -------
    ndarray, shape (n_samples,)
    """
    x = as_series(x, min_length=MIN_SAMPLES)
    rng = check_rng(rng)
    max_iter = check_int(max_iter, "max_iter", 1)
    if np.ptp(x) == 0:
        raise ValueError("`x` is constant: it has no surrogates but itself.")
    values = np.sort(x)
    amplitude = np.abs(np.fft.rfft(x))
    norm = np.sqrt(np.sum(amplitude ** 2))
    s = rng.permutation(x)
    order, best, best_err = None, s, np.inf
    for _ in range(max_iter):
        f = np.fft.rfft(s)
        a = np.abs(f)
        err = np.sqrt(np.sum((a - amplitude) ** 2)) / norm  # spectrum error of s
        if err >= best_err:
            break
        best, best_err = s, err
        f *= amplitude / np.maximum(a, np.finfo(float).tiny)
        new = np.argsort(np.fft.irfft(f, x.shape[0]), kind="stable")
        if order is not None and np.array_equal(new, order):
            break
        order = new
        s = np.empty_like(values)
        s[new] = values
    return best


def spectrum_error(x, s) -> float:
    """Relative RMS difference of the amplitude spectra of ``s`` and ``x`` [-]."""
    a, b = np.abs(np.fft.rfft(as_series(x))), np.abs(np.fft.rfft(as_series(s, "s")))
    return float(np.sqrt(np.sum((b - a) ** 2) / np.sum(a ** 2)))


def time_reversal_asymmetry(x, lag: int = 1) -> float:
    """``<(x_{i+lag} - x_i)^3> / <(x_{i+lag} - x_i)^2>^(3/2)`` [-]; 0 for reversible processes."""
    x = as_series(x, min_length=3)
    d = x[check_int(lag, "lag", 1, x.shape[0] - 2):] - x[:-lag]
    m2 = np.mean(d * d)
    return float(np.mean(d * d * d) / m2 ** 1.5) if m2 > 0 else 0.0


def prediction_error(x, *, dim: int, delay: int, horizon: int | None = None,
                     theiler: int | None = None) -> float:
    """Normalised error of the nearest-neighbour ("analogue") predictor [-].

    Each delay vector ``y_i`` (``dim``, ``delay``) predicts ``x_{i + (dim-1)
    delay + horizon}`` by the sample that followed its nearest neighbour (exact
    box-assisted search, maximum norm, neighbours at least ``theiler`` samples
    away). Returns the RMS prediction error divided by the standard deviation
    of ``x``: near 0 for a low-dimensional deterministic series, near sqrt(2)
    for white noise.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    dim, delay : int
        Embedding dimension and delay [samples].
    horizon : int, optional
        Prediction time [samples], default ``delay``.
    theiler : int, optional
        Default ``dim * delay``.
    """
    x = as_series(x, min_length=MIN_SAMPLES)
    dim, delay = check_int(dim, "dim", 1), check_int(delay, "delay", 1)
    horizon = delay if horizon is None else check_int(horizon, "horizon", 1)
    theiler = dim * delay if theiler is None else check_int(theiler, "theiler", 0)
    n = x.shape[0] - (dim - 1) * delay - horizon
    if n < 10:
        raise ValueError(f"`x` is too short for dim={dim}, delay={delay}, horizon={horizon}.")
    pts = embed(x, dim, delay)[:n]
    g = nb.build_grid(pts, n)
    queries = np.arange(n, dtype=np.int64)
    j, _ = nb.nearest_neighbours(pts, queries, g.arrays, theiler, Metric.MAX.code)
    ok = j >= 0
    ahead = (dim - 1) * delay + horizon
    err = x[queries[ok] + ahead] - x[j[ok] + ahead]
    return float(np.sqrt(np.mean(err * err)) / np.std(x))


@dataclass(frozen=True)
class SurrogateTest:
    """Rank test of one statistic on the data against iAAFT surrogates.

    statistic : Statistic; value : the data's; surrogates : (n,) the
    surrogates' values; rank : 1 + number of surrogates more extreme than or
    as extreme as the data in the tested direction (1 = the data are the most
    extreme); alpha : the test's significance, (1 or 2) / (n + 1); rejected :
    the null (a linear Gaussian process, static monotone measurement) is
    rejected at ``alpha``; spectrum_error : the largest spectrum_error of the
    surrogates.
    """

    statistic: Statistic
    value: float
    surrogates: np.ndarray
    rank: int
    alpha: float
    rejected: bool
    spectrum_error: float


def _statistic(stat: Statistic, x, dim: int, delay: int) -> float:
    if stat is Statistic.PREDICTION_ERROR:
        return prediction_error(x, dim=dim, delay=delay)
    return time_reversal_asymmetry(x, delay)


def surrogate_test(x, *, rng: np.random.Generator, n_surrogates: int = 19,
                   statistic: Statistic = Statistic.PREDICTION_ERROR, dim: int = 3,
                   delay: int = 1) -> SurrogateTest:
    """Test ``x`` for nonlinearity: ``statistic`` on the data against iAAFT surrogates.

    Surrogates are made and evaluated one at a time (memory: a few copies of
    ``x``). One-sided statistics (PREDICTION_ERROR) reject when the data's
    value is below every surrogate's, at ``alpha = 1 / (n + 1)``; two-sided
    ones (TIME_REVERSAL) when it is above or below all of them, at
    ``2 / (n + 1)``.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    rng : numpy.random.Generator
    n_surrogates : int, default 19
        19 gives a one-sided test at 0.05; 39 a two-sided one.
    statistic : Statistic, default Statistic.PREDICTION_ERROR
    dim, delay : int, default 3 and 1
        Embedding of the prediction error; the delay is also the lag of the
        time-reversal asymmetry.

    Returns
    -------
    SurrogateTest

    Choosing parameters
    -------------------
    The embedding of the series (FNN dimension, AMI delay). Test a stretch
    whose first and last samples (and slopes) nearly match: the Fourier
    transform treats the series as periodic, and a jump between its ends puts
    spurious high frequencies into every surrogate (Schreiber & Schmitz 2000).
    """
    x = as_series(x, min_length=MIN_SAMPLES)
    rng = check_rng(rng)
    n_surrogates = check_int(n_surrogates, "n_surrogates", 1)
    if not isinstance(statistic, Statistic):
        raise ValueError(f"`statistic` must be a Statistic, got {statistic!r}.")
    value = _statistic(statistic, x, dim, delay)
    values, worst = np.empty(n_surrogates), 0.0
    for k in range(n_surrogates):
        s = iaaft(x, rng=rng)
        worst = max(worst, spectrum_error(x, s))
        values[k] = _statistic(statistic, s, dim, delay)
    if statistic.two_sided:
        rank = 1 + int(min(np.sum(values >= value), np.sum(values <= value)))
        alpha = 2.0 / (n_surrogates + 1)
    else:
        rank = 1 + int(np.sum(values <= value))
        alpha = 1.0 / (n_surrogates + 1)
    return SurrogateTest(statistic, value, values, rank, alpha, rank == 1, worst)
