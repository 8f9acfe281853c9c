"""Largest Lyapunov exponent from data: divergence curves and their fit.

The estimators return raw divergence curves (:class:`DivergenceCurve`); the
slope is fitted separately (:func:`detect_linear_region`,
:func:`fit_linear_region`, :func:`lyapunov_rates`, or :func:`fit_lyapunov`
for all three), so a caller can look at the curve before trusting a number.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _divergence as dv
from ._validation import as_points, check_int, check_positive, check_rng
from .options import AutoRegion, LinearRegion, Metric

MIN_DIVERGENCE_RISE = float(np.log(10.0))  # close pairs must separate at least tenfold


@dataclass(frozen=True)
class DivergenceCurve:
    """Mean log divergence of initially close trajectory pairs.

    Attributes
    ----------
    steps : ndarray, shape (horizon + 1,)
        Time after the start of the pairs [samples].
    log_divergence : ndarray, shape (horizon + 1,)
        Mean of ln(distance) [ln of the unit of the points].
    counts : ndarray, shape (horizon + 1,)
        Pairs (Rosenstein) or reference points (Kantz) behind each value.
    method : str
        "rosenstein" or "kantz".
    """

    steps: np.ndarray
    log_divergence: np.ndarray
    counts: np.ndarray
    method: str


def _queries(n_search: int, n_ref, rng) -> np.ndarray:
    if n_ref is None or n_ref >= n_search:
        return np.arange(n_search, dtype=np.int64)
    check_int(n_ref, "n_ref", 1)
    rng = check_rng(rng)
    return np.sort(rng.choice(n_search, size=n_ref, replace=False)).astype(np.int64)


def _prepare(points, theiler, horizon):
    pts = as_points(points, min_length=3)
    theiler = check_int(theiler, "theiler", 0)
    horizon = check_int(horizon, "horizon", 1, pts.shape[0] - 2)
    return pts, theiler, horizon, pts.shape[0] - horizon


def lle_rosenstein(points, *, theiler: int, horizon: int, metric: Metric = Metric.EUCLIDEAN,
                   n_ref: int | None = None, rng: np.random.Generator | None = None
                   ) -> DivergenceCurve:
    """Rosenstein et al. (1993) divergence curve.

    For every reference point ``i`` (all, or ``n_ref`` drawn with ``rng``) the
    nearest neighbour ``j`` with ``|i - j| >= theiler`` is found by an exact
    box-assisted search; the curve is ``y(k) = <ln ||x_{i+k} - x_{j+k}||>``
    averaged over the pairs, k = 0..horizon. Its slope in the linear region is
    the largest Lyapunov exponent per sample.

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
        Embedded (:func:`~harness.analysis.embedding.embed`) or measured states.
    theiler : int
        Theiler window [samples]: pairs closer in time are excluded (>= 0; the
        point itself is always excluded).
    horizon : int
        Last step k of the curve [samples], 1 <= horizon <= n_points - 2.
        Only points ``0..n_points-horizon-1`` serve as references and neighbours.
    metric : Metric, default Metric.EUCLIDEAN
    n_ref : int or None, default None
        Number of reference points; None uses all.
    rng : numpy.random.Generator, optional
        Required when ``n_ref`` subsamples.

    Returns
    -------
    DivergenceCurve
        ``counts[k]`` = number of pairs with non-zero distance at step k.

    Choosing parameters
    -------------------
    ``theiler`` of at least one mean period of the signal (or the first zero of
    the autocorrelation) so that neighbours lie on other passes of the orbit.
    ``horizon`` long enough to see the saturation plateau (several Lyapunov
    times, i.e. ``>> 1 / (lambda dt)``). For flows use the delay and dimension
    from AMI and FNN; for maps delay 1. Memory is O(n_points); time grows
    about linearly with ``n_points`` for low-dimensional attractors.

    Algorithm: nearest neighbours by a box-assisted search (rings of boxes
    until the best distance is below the ring's bound) on the slab grid of
    :mod:`._divergence`, exact, ties to the lowest index; the pairs' distances
    along the horizon on its column view (the series itself for a delay
    embedding), the logs summed as products with separate binary exponents.

    References
    ----------
    M.T. Rosenstein, J.J. Collins, C.J. De Luca, A practical method for
    calculating largest Lyapunov exponents from small data sets, Physica D 65
    (1993) 117-134, https://doi.org/10.1016/0167-2789(93)90009-P
    """
    pts, theiler, horizon, n_search = _prepare(points, theiler, horizon)
    queries = _queries(n_search, n_ref, rng)
    flat, off = dv.as_columns(pts)
    g = dv.slab_grid(flat, off, n_search, None)
    partners, _ = dv.slab_nearest(flat, off, queries, g.arrays, theiler, metric.code)
    del g
    sums, counts = dv.rosenstein_sums(flat, off, queries, partners, metric.code, horizon)
    with np.errstate(invalid="ignore", divide="ignore"):
        y = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return DivergenceCurve(np.arange(horizon + 1), y, counts, "rosenstein")


def lle_kantz(points, *, eps: float, theiler: int, horizon: int,
              metric: Metric = Metric.EUCLIDEAN, n_ref: int | None = None,
              rng: np.random.Generator | None = None) -> DivergenceCurve:
    """Kantz (1994) divergence curve.

    ``S(k) = < ln( <||x_{i+k} - x_{j+k}||>_{j in U_i} ) >_i`` where ``U_i`` are
    all points within ``eps`` of reference ``i`` with ``|i - j| >= theiler``;
    references without neighbours are skipped. The slope of S in its linear
    region estimates the largest Lyapunov exponent per sample.

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
    eps : float
        Neighbourhood radius in the unit of ``points``, > 0.
    theiler, horizon, metric, n_ref, rng
        As in :func:`lle_rosenstein`.

    Returns
    -------
    DivergenceCurve
        ``counts[k]`` = number of references with at least one neighbour.

    Choosing parameters
    -------------------
    ``eps`` small against the attractor (1-5 % of its extent) yet large enough
    that most references have neighbours; compare curves for two or three eps:
    the slopes should agree. Subsample references (``n_ref`` ~ 10^4) on long
    series: cost is n_ref x (neighbours per reference) x horizon.

    Algorithm: the points are sorted into a :class:`~._divergence.SlabGrid`
    (boxes eps/2 wide over two coordinates, each box ordered by a third, those
    coordinates stored in box order), so the candidates of a reference are a
    few contiguous runs found by bisection and read in sequence; each
    neighbour's distances along the horizon are contiguous passes over the
    column view (the series itself for a delay embedding). Memory:
    8 + 8 min(dim, 3) bytes per point plus the box offsets, and (horizon + 1)
    accumulators per parallel chunk.

    References
    ----------
    H. Kantz, A robust method to estimate the maximal Lyapunov exponent of a
    time series, Phys. Lett. A 185 (1994) 77-87,
    https://doi.org/10.1016/0375-9601(94)90991-4
    """
    pts, theiler, horizon, n_search = _prepare(points, theiler, horizon)
    eps = check_positive(eps, "eps")
    queries = _queries(n_search, n_ref, rng)
    flat, off = dv.as_columns(pts)
    g = dv.slab_grid(flat, off, n_search, eps)
    sums, counts, found = dv.kantz_sums(flat, off, queries, g.arrays, theiler, metric.code,
                                        eps, horizon)
    if found == 0:
        raise ValueError(f"no reference point has a neighbour within `eps`={eps}: increase it.")
    with np.errstate(invalid="ignore", divide="ignore"):
        y = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return DivergenceCurve(np.arange(horizon + 1), y, counts, "kantz")


def divergence_rise(curve: DivergenceCurve) -> float:
    """Rise of a divergence curve: ``max(y) - y[0]`` over its finite values [ln units].

    ``exp(rise)`` is the factor by which initially close pairs separate, on
    average, within the curve's horizon; 0 when fewer than two values are
    finite (every pair at distance zero, as on a fixed point).
    """
    y = np.asarray(curve.log_divergence, dtype=float)
    y = y[np.isfinite(y)]
    return float(np.max(y) - y[0]) if y.shape[0] >= 2 else 0.0


def diverges(curve: DivergenceCurve, min_rise: float = MIN_DIVERGENCE_RISE) -> bool:
    """Whether close pairs separate at least ``exp(min_rise)``-fold (default tenfold).

    A chaotic orbit's close pairs separate until they reach the attractor's
    size, many e-foldings for neighbours found among thousands of points
    (Hénon, 4000 samples, horizon 20: e^6.2; the gear's chaotic Poincaré
    series: e^4.7). On a periodic or quasi-periodic orbit they stay at their
    initial distance, up to round-off wiggles of a factor of a few (a
    period-1 trace of the gear model: e^1.6; a sine: e^1.2-1.3; all measured).
    Without a tenfold separation no exponential divergence is visible: report
    "no divergence" rather than the slope of round-off. Lengthen the horizon
    if slow divergence is expected.

    Parameters
    ----------
    curve : DivergenceCurve
        From :func:`lle_rosenstein` or :func:`lle_kantz`.
    min_rise : float, default ln 10
        Smallest rise [ln units] that counts as divergence.

    Returns
    -------
    bool

    References
    ----------
    M.T. Rosenstein, J.J. Collins, C.J. De Luca, Physica D 65 (1993) 117-134
    (the curve saturates at the attractor's size after the linear rise),
    https://doi.org/10.1016/0167-2789(93)90009-P
    """
    return divergence_rise(curve) >= check_positive(min_rise, "min_rise")


@dataclass(frozen=True)
class LineFit:
    """Least-squares line ``y = slope * k + intercept`` over ``region``."""

    slope: float
    intercept: float
    slope_stderr: float
    r_squared: float
    region: LinearRegion


def detect_linear_region(curve: DivergenceCurve, rule: AutoRegion = AutoRegion()) -> LinearRegion:
    """Linear region of a divergence curve between two fractions of its rise.

    With ``y0 = y[0]`` and ``y_sat = max(y)``, the region starts at the first
    step where ``y >= y0 + low (y_sat - y0)`` and stops after the first step
    where ``y >= y0 + high (y_sat - y0)``; it is widened to ``min_points``.
    This skips the initial re-orientation and the saturation plateau; check
    the curve (plots.divergence_figure) before trusting the slope.
    """
    y = np.asarray(curve.log_divergence, dtype=float)
    finite = np.isfinite(y)
    if finite.sum() < rule.min_points:
        raise ValueError("the divergence curve has too few finite values to fit.")
    y = np.where(finite, y, -np.inf)
    y0, ysat = y[0], np.max(y)
    if not np.isfinite(y0) or ysat <= y0:
        raise ValueError("the divergence curve does not rise: no linear region.")
    start = int(np.argmax(y >= y0 + rule.low * (ysat - y0)))
    stop = int(np.argmax(y >= y0 + rule.high * (ysat - y0))) + 1
    stop = min(max(stop, start + rule.min_points), y.shape[0])
    start = max(0, min(start, stop - rule.min_points))
    return LinearRegion(start, stop)


def fit_linear_region(curve: DivergenceCurve, region: LinearRegion) -> LineFit:
    """Ordinary least-squares fit of ``log_divergence`` over ``region`` (finite values)."""
    if region.stop > curve.steps.shape[0]:
        raise ValueError(f"`region.stop` must be <= {curve.steps.shape[0]}, got {region.stop}.")
    k = curve.steps[region.start:region.stop].astype(float)
    y = curve.log_divergence[region.start:region.stop]
    ok = np.isfinite(y)
    k, y = k[ok], y[ok]
    if k.shape[0] < 2:
        raise ValueError("fewer than 2 finite values in the fit region.")
    slope, intercept = np.polyfit(k, y, 1)
    resid = y - (slope * k + intercept)
    sxx = np.sum((k - k.mean()) ** 2)
    dof = max(k.shape[0] - 2, 1)
    stderr = float(np.sqrt(np.sum(resid ** 2) / dof / sxx)) if sxx > 0 else np.nan
    syy = np.sum((y - y.mean()) ** 2)
    r2 = float(1.0 - np.sum(resid ** 2) / syy) if syy > 0 else np.nan
    return LineFit(float(slope), float(intercept), stderr, r2, region)


@dataclass(frozen=True)
class LyapunovEstimate:
    """Largest Lyapunov exponent in three units (NaN where the scale is unknown).

    per_sample [1/sample], per_second [1/s] (needs ``dt``), per_mesh_period
    [1/mesh period] (needs ``samples_per_mesh_period``); ``stderr_per_sample``
    is the fit's standard error, ``fit`` the line behind it;
    ``uncertainty_per_sample`` the stated uncertainty of the exponent
    (:func:`region_uncertainty`, at least the standard error).
    """

    per_sample: float
    stderr_per_sample: float
    per_second: float
    per_mesh_period: float
    fit: LineFit
    uncertainty_per_sample: float = np.nan


def region_uncertainty(curve: DivergenceCurve, fit: LineFit) -> float:
    """Uncertainty of a fitted exponent [1/sample]: how much the slope depends on the region.

    The region is cut in two halves and each is fitted; the uncertainty is
    half the difference of the two slopes, or the fit's standard error if that
    is larger. A straight stretch of the curve gives two equal slopes; a curve
    that bends (re-orientation at the start, saturation at the end, the
    phase-dependent stretching of a forced flow within a period) does not,
    and the difference is the bias one more choice of region could make.
    """
    a, b = fit.region.start, fit.region.stop
    mid = (a + b) // 2
    if mid - a < 2 or b - mid < 2:
        return fit.slope_stderr
    halves = [fit_linear_region(curve, LinearRegion(lo, hi)).slope
              for lo, hi in ((a, mid + 1), (mid, b))]
    return float(max(abs(halves[1] - halves[0]) / 2.0, fit.slope_stderr))


def lyapunov_rates(fit: LineFit, dt: float | None = None,
                   samples_per_mesh_period: float | None = None,
                   uncertainty: float = np.nan) -> LyapunovEstimate:
    """Convert a fitted slope [1/sample] to 1/s (``/ dt``) and 1/mesh period."""
    per_s = fit.slope / check_positive(dt, "dt") if dt is not None else np.nan
    per_mesh = (fit.slope * check_positive(samples_per_mesh_period, "samples_per_mesh_period")
                if samples_per_mesh_period is not None else np.nan)
    return LyapunovEstimate(fit.slope, fit.slope_stderr, float(per_s), float(per_mesh), fit,
                            float(uncertainty))


def fit_lyapunov(curve: DivergenceCurve, region: LinearRegion | AutoRegion = AutoRegion(),
                 dt: float | None = None, samples_per_mesh_period: float | None = None
                 ) -> LyapunovEstimate:
    """Detect (or take) the linear region, fit it, and express the slope in units.

    The estimate carries :func:`region_uncertainty` as its stated uncertainty.
    """
    if isinstance(region, AutoRegion):
        region = detect_linear_region(curve, region)
    elif not isinstance(region, LinearRegion):
        raise ValueError("`region` must be a LinearRegion or an AutoRegion.")
    fit = fit_linear_region(curve, region)
    return lyapunov_rates(fit, dt, samples_per_mesh_period, region_uncertainty(curve, fit))
