"""Delay embedding and the choice of the delay.

Functions
---------
embed : method of delays, (n_samples,) -> (n_points, dim).
ami : average mutual information curve I(tau).
delay_from_ami : first local minimum of I(tau).
autocorrelation : normalised autocorrelation curve.
delay_from_acf : first zero crossing of the autocorrelation.
series_kind : map or flow, from the lag-1 autocorrelation.
choose_delay : the automatic delay of ``sbg analyze`` (map: 1; flow: first AMI minimum).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ._validation import as_series, check_int

FLOW_SAMPLES_PER_PERIOD = 8  # fewest samples per oscillation for a delay > 1 to mean anything
FLOW_LAG1_CORRELATION = float(np.cos(2.0 * np.pi / FLOW_SAMPLES_PER_PERIOD))  # 0.707
KINDS = ("auto", "map", "flow")
MAX_AMI_LAG = 2000
AMI_FIRST_LAGS = 64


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
        A read-only strided view of ``x`` (``points[i, k]`` is
        ``x[i + k delay]``; no copy, whatever ``dim``), in the unit of ``x``.
        A float64 ``x`` is viewed directly, so later changes to ``x`` show
        through; ``np.array(points)`` makes an independent copy.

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
    step = x.strides[0]
    return np.lib.stride_tricks.as_strided(x, shape=(n, dim), strides=(step, delay * step),
                                           writeable=False)


@dataclass(frozen=True)
class DelayCurve:
    """A curve over delays: ``values[k]`` belongs to ``lags[k]`` samples.

    ``unit`` names the unit of ``values`` ("nats" for mutual information,
    "1" for the autocorrelation).
    """

    lags: np.ndarray
    values: np.ndarray
    unit: str


@njit(parallel=True, cache=True)
def _ami_kernel(codes, n_bins, lag0, max_lag):
    n = codes.shape[0]
    out = np.zeros(max_lag + 1 - lag0)
    for q in prange(max_lag + 1 - lag0):  # lags are independent: one histogram per lag
        lag = lag0 + q
        joint = np.zeros((n_bins, n_bins))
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
        out[q] = s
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
    values = _ami_kernel(_bin_codes(x, check_int(n_bins, "n_bins", 2)), n_bins, 0, max_lag)
    return DelayCurve(np.arange(max_lag + 1), values, "nats")


def _bin_codes(x: np.ndarray, n_bins: int) -> np.ndarray:
    lo, hi = x.min(), x.max()
    if hi == lo:
        raise ValueError("`x` is constant: mutual information is undefined.")
    return np.minimum(((x - lo) / (hi - lo) * n_bins).astype(np.int32), n_bins - 1)


def ami_until_minimum(x, max_lag: int, n_bins: int = 32) -> DelayCurve:
    """:func:`ami` over lags 0..L, L doubling from 64 until the curve has a local minimum.

    The first local minimum, and the curve up to it, are those of
    ``ami(x, max_lag, n_bins)``; the lags beyond are not computed (each lag
    costs one pass over the series). Stops at ``max_lag`` without a minimum.
    """
    x = as_series(x, min_length=4)
    max_lag = check_int(max_lag, "max_lag", 1, x.shape[0] - 2)
    codes = _bin_codes(x, check_int(n_bins, "n_bins", 2))
    values = _ami_kernel(codes, n_bins, 0, min(AMI_FIRST_LAGS, max_lag))
    while first_local_minimum(values) < 0 and values.shape[0] <= max_lag:
        top = min(2 * (values.shape[0] - 1), max_lag)
        values = np.concatenate([values, _ami_kernel(codes, n_bins, values.shape[0], top)])
    return DelayCurve(np.arange(values.shape[0]), values, "nats")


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


def series_kind(x) -> tuple[str, float]:
    """Tell a sampled flow from a map by the lag-1 autocorrelation.

    A sinusoid sampled ``P`` times per period has ``r(1) = cos(2 pi / P)``.
    The series is called a ``"flow"`` when ``r(1) >= cos(2 pi / 8)`` = 0.707,
    i.e. when it resolves its oscillation with at least
    ``FLOW_SAMPLES_PER_PERIOD`` = 8 samples, so that the first AMI minimum
    (near a quarter period) lies at 2 samples or more; otherwise consecutive
    samples are already nearly decorrelated, as in a map or a Poincaré
    (stroboscopic) section, and it is a ``"map"``.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        At least 4 samples, not constant.

    Returns
    -------
    (kind, r1) : tuple of str and float
        ``"map"`` or ``"flow"``, and the lag-1 autocorrelation [-].
    """
    r1 = float(autocorrelation(x, 1).values[1])
    return ("flow" if r1 >= FLOW_LAG1_CORRELATION else "map"), r1


@dataclass(frozen=True)
class DelayChoice:
    """An automatic delay and why: ``delay`` [samples], ``kind`` ("map" or
    "flow"), ``reason`` (one sentence), ``ami`` the AMI curve (None for a map)."""

    delay: int
    kind: str
    reason: str
    ami: DelayCurve | None


def choose_delay(x, kind: str = "auto", n_bins: int = 32) -> DelayChoice:
    """Delay for a delay embedding, for maps as well as flows.

    Rule: the kind is ``kind``, or :func:`series_kind` for ``"auto"``. A map
    gets delay 1: its samples are a time step of the dynamics apart, and
    any larger delay only weakens the dependence between coordinates
    (Kantz & Schreiber 2004). A flow gets the first local minimum of the AMI
    (Fraser & Swinney 1986) over lags up to ``min(n_samples // 10, 2000)``;
    without one, the first zero of the autocorrelation. A map whose samples
    vary slowly (a torus section with a slow rotation, ``r(1) >= 0.707``)
    counts as a flow under ``"auto"``: the data then say that a delay > 1 is
    needed. The reason: on a map the AMI estimated with ``n_bins`` bins falls
    steadily into its estimation floor (about ``n_bins**2 / (2 n)`` nats) and
    its "first minimum" is a fluctuation of that floor (measured with 32 bins:
    lag 9 on a chaotic Poincaré series of the gear model, 3000 samples; lag 19
    on the Hénon map, 4000 samples).

    Parameters
    ----------
    x : array_like, shape (n_samples,)
        Not constant, at least 4 samples.
    kind : {"auto", "map", "flow"}, default "auto"
    n_bins : int, default 32
        Histogram bins of :func:`ami`.

    Returns
    -------
    DelayChoice

    References
    ----------
    A.M. Fraser, H.L. Swinney, Phys. Rev. A 33 (1986) 1134-1140,
    https://doi.org/10.1103/PhysRevA.33.1134
    H. Kantz, T. Schreiber, Nonlinear Time Series Analysis, 2nd ed., Cambridge
    University Press (2004), https://doi.org/10.1017/CBO9780511755798
    """
    if kind not in KINDS:
        raise ValueError(f"`kind` must be one of {', '.join(KINDS)}, got {kind!r}.")
    x = as_series(x, min_length=4)
    if kind == "auto":
        kind, r1 = series_kind(x)
        why = f"lag-1 autocorrelation {r1:.2f} {'>=' if kind == 'flow' else '<'} " \
              f"{FLOW_LAG1_CORRELATION:.3f}: a {kind}"
    else:
        why = f"kind {kind} (given)"
    if kind == "map":
        return DelayChoice(1, kind, f"{why}, delay 1", None)
    lags = max(2, min(x.shape[0] // 10, MAX_AMI_LAG))
    curve = ami_until_minimum(x, lags, n_bins)
    try:
        return DelayChoice(delay_from_ami(curve), kind, f"{why}, first AMI minimum", curve)
    except ValueError:
        pass
    try:
        delay = delay_from_acf(autocorrelation(x, lags))
    except ValueError:
        raise ValueError(f"delay: the AMI has no minimum and the autocorrelation no zero "
                         f"within {lags} lags; give the delay.") from None
    return DelayChoice(delay, kind, f"{why}, no AMI minimum within {lags} lags: first "
                                    "autocorrelation zero", curve)
