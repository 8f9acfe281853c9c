"""Correlation sums (Grassberger-Procaccia), local slopes and the D2 plateau.

``C(r) = #{(i, j): |i - j| >= theiler, ||x_i - x_j|| < r} / #{admissible pairs}``
is accumulated for all radii at once from a log-binned histogram of pair
distances (box-assisted, references optionally subsampled), so memory stays
O(n_points) at any series length.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _neighbours as nb
from ._validation import as_points, as_series, check_int, check_positive, check_rng
from .embedding import embed
from .options import Metric

BINS_PER_DECADE = 10
FIRST_BATCH = 64  # references in the first batch of a ``min_pairs`` count (then doubling)


class NoPlateauError(ValueError):
    """The local slopes have no finite window: the correlation sums show no scaling region."""


@dataclass(frozen=True)
class CorrelationSum:
    """``C(r)`` on log-spaced radii.

    radii : (n_radii,) in the unit of the points; values : (n_radii,) C(r) in
    [0, 1]; pair_counts : (n_radii,) admissible pairs closer than r (the
    statistics behind each value); references : (n_radii,) reference points
    whose pairs were counted at each radius (all the same unless ``min_pairs``
    stopped the count early at the larger radii).
    """

    radii: np.ndarray
    values: np.ndarray
    pair_counts: np.ndarray
    references: np.ndarray


def _admissible_pairs(queries: np.ndarray, n: int, theiler: int) -> float:
    w = max(theiler, 1)
    lo = np.maximum(queries - w + 1, 0)
    hi = np.minimum(queries + w - 1, n - 1)
    return float(np.sum(n - (hi - lo + 1)))


def correlation_sum(points, *, r_min: float, r_max: float, theiler: int,
                    metric: Metric = Metric.MAX, n_ref: int | None = None,
                    min_pairs: int | None = None,
                    rng: np.random.Generator | None = None) -> CorrelationSum:
    """Correlation sum on radii from ``r_min`` to ``r_max`` (10 per decade).

    With ``min_pairs``, references are taken in random order in doubling
    batches (64, 128, ...), and a radius stops collecting once it holds
    ``min_pairs`` pairs (TISEAN's d2 ``-N``): the large radii, where pairs are
    plenty, are settled by a few references, and the search radius (and the
    box size) shrinks to the largest radius still short of pairs. Each radius
    is normalised by the pairs its own references admit.

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
    r_min, r_max : float
        Smallest and largest radius [unit of points], 0 < r_min < r_max.
    theiler : int
        Pairs with ``|i - j| < theiler`` are excluded (Theiler 1986); >= 0.
    metric : Metric, default Metric.MAX
        The maximum norm keeps box searches cheap, as in TISEAN's d2.
    n_ref : int or None
        Reference points (drawn with ``rng``); all others serve as partners.
        With ``min_pairs``: the most references any radius may use.
    min_pairs : int or None, default None
        Pairs each radius should hold before it stops counting (>= 1);
        needs ``rng`` (the order of the references). None: every reference
        counts at every radius.
    rng : numpy.random.Generator, optional

    Returns
    -------
    CorrelationSum

    References
    ----------
    P. Grassberger, I. Procaccia, Characterization of strange attractors,
    Phys. Rev. Lett. 50 (1983) 346-349, https://doi.org/10.1103/PhysRevLett.50.346
    J. Theiler, Spurious dimension from correlation algorithms applied to
    limited time-series data, Phys. Rev. A 34 (1986) 2427-2432,
    https://doi.org/10.1103/PhysRevA.34.2427
    """
    pts = as_points(points, min_length=3)
    r_min, r_max = check_positive(r_min, "r_min"), check_positive(r_max, "r_max")
    if r_min >= r_max:
        raise ValueError(f"`r_min` must be < `r_max`, got {r_min} >= {r_max}.")
    theiler = check_int(theiler, "theiler", 0, pts.shape[0] - 2)
    n = pts.shape[0]
    n_bins = max(1, int(np.ceil(np.log10(r_max / r_min) * BINS_PER_DECADE - 1e-9)))
    dlog = np.log(r_max / r_min) / n_bins
    radii = r_min * np.exp(dlog * np.arange(n_bins + 1))
    if min_pairs is not None:
        min_pairs = check_int(min_pairs, "min_pairs", 1)
        limit = n if n_ref is None else min(check_int(n_ref, "n_ref", 1), n)
        order = check_rng(rng).permutation(n)[:limit].astype(np.int64)
        cum, refs, total = _counts_until(pts, order, radii, theiler, metric, min_pairs)
        return CorrelationSum(radii, cum / np.maximum(total, 1.0), cum, refs)
    if n_ref is None or n_ref >= n:
        queries = np.arange(n, dtype=np.int64)
    else:
        check_int(n_ref, "n_ref", 1)
        queries = np.sort(check_rng(rng).choice(n, size=n_ref, replace=False)).astype(np.int64)
    g = nb.build_grid(pts, n, min_cell=r_max / 2)
    hist = nb.pair_distance_histogram(pts, queries, g.arrays, theiler, metric.code,
                                      np.log(r_min), dlog, n_bins)
    cum = np.cumsum(hist)  # cum[b] = pairs with d < r_min * exp(b dlog)
    total = _admissible_pairs(queries, n, theiler)
    return CorrelationSum(radii, cum / total, cum, np.full(n_bins + 1, queries.shape[0]))


def _counts_until(pts, order, radii, theiler, metric, min_pairs):
    """Pair counts per radius from batches of ``order`` until each radius has ``min_pairs``.

    Returns (cum, references, admissible pairs) per radius; bins ``0..top``
    (the radii still short of pairs, always a prefix since C grows with r)
    are counted by each batch, with boxes at least ``radii[top] / 2`` wide.
    """
    n, n_radii = pts.shape[0], radii.shape[0]
    dlog = float(np.log(radii[1] / radii[0]))
    cum = np.zeros(n_radii, dtype=np.int64)
    refs = np.zeros(n_radii, dtype=np.int64)
    total = np.zeros(n_radii)
    top, start, batch, cell = n_radii - 1, 0, FIRST_BATCH, np.inf
    while top >= 0 and start < order.shape[0]:
        if radii[top] < cell / 2:  # the search radius halved: finer boxes
            cell = radii[top]
            g = nb.build_grid(pts, n, min_cell=cell / 2)
        q = np.sort(order[start:start + batch])
        hist = nb.pair_distance_histogram(pts, q, g.arrays, theiler, metric.code,
                                          np.log(radii[0]), dlog, top)
        cum[:top + 1] += np.cumsum(hist)
        refs[:top + 1] += q.shape[0]
        total[:top + 1] += _admissible_pairs(q, n, theiler)
        start, batch = start + batch, 2 * batch
        short = np.nonzero(cum[:top + 1] < min_pairs)[0]
        top = int(short[-1]) if short.size else -1
    return cum, refs, total


def local_slopes(csum: CorrelationSum, min_pairs: int = 100) -> np.ndarray:
    """``d ln C / d ln r`` at the radii of ``csum`` (central differences).

    Values resting on fewer than ``min_pairs`` pairs are NaN. Shape (n_radii,).
    """
    c = np.where(csum.pair_counts >= min_pairs, csum.values, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.gradient(np.log(c), np.log(csum.radii))


@dataclass(frozen=True)
class D2Estimate:
    """Correlation dimension from a plateau of local slopes.

    value, uncertainty : the mean and the standard deviation of the local
    slopes inside the plateau (over radii and the dims used) [-];
    r_low, r_high : the plateau's radius range [unit of points];
    dims : embedding dimensions that entered; slopes : (n_dims, n_radii) local
    slopes for every dim in ``sums`` order; sums : the correlation sums.
    """

    value: float
    uncertainty: float
    r_low: float
    r_high: float
    dims: tuple
    slopes: np.ndarray
    sums: tuple


def plateau(slopes: np.ndarray, radii: np.ndarray, width: int = 10) -> tuple:
    """Flattest window of ``width`` consecutive radii over the rows of ``slopes``.

    Every window whose slopes are all finite is scored by the standard
    deviation of all its values (all rows); the lowest wins. Returns
    (mean, std, r_low, r_high). Raises ValueError if no window is finite.
    """
    s = np.atleast_2d(slopes)
    best = (np.inf, np.nan, np.nan, np.nan)
    for a in range(s.shape[1] - width + 1):
        win = s[:, a:a + width]
        if np.all(np.isfinite(win)) and np.std(win) < best[0]:
            best = (float(np.std(win)), float(np.mean(win)), radii[a], radii[a + width - 1])
    if not np.isfinite(best[0]):
        raise NoPlateauError("no window of finite local slopes: widen the radii or add data.")
    return best[1], best[0], float(best[2]), float(best[3])


def d2(x, *, dims, delay: int, theiler: int, r_min: float, r_max: float,
       n_top: int = 3, metric: Metric = Metric.MAX, n_ref: int | None = None,
       min_pairs: int | None = None, rng: np.random.Generator | None = None) -> D2Estimate:
    """Correlation dimension of a scalar series over a range of embedding dimensions.

    Correlation sums for each m in ``dims`` (:func:`correlation_sum` of
    :func:`embed`), local slopes (:func:`local_slopes`), and the plateau
    (:func:`plateau`, one decade wide) taken jointly over the ``n_top``
    largest dims, where the slopes have converged in m.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    dims : sequence of int
        Embedding dimensions, e.g. range(1, 9).
    delay : int
        Delay [samples].
    theiler, r_min, r_max, metric, n_ref, min_pairs, rng
        As in :func:`correlation_sum`; the same references for every m.
    n_top : int, default 3

    Returns
    -------
    D2Estimate
        Raises NoPlateauError when the local slopes have no finite window.

    Choosing parameters
    -------------------
    ``theiler`` at least the autocorrelation time (Theiler 1986), ``r_max``
    about the attractor's standard deviation, ``r_min`` two to three decades
    lower; more data extend the scaling region downwards (roughly, N points
    resolve dimensions up to 2 log10 N, Eckmann & Ruelle 1992). Look at the
    slope curves (plots.slopes_figure): the plateau should be flat over a
    decade and the same for the top dims.

    References
    ----------
    P. Grassberger, I. Procaccia, Measuring the strangeness of strange
    attractors, Physica D 9 (1983) 189-208, https://doi.org/10.1016/0167-2789(83)90298-1
    J.-P. Eckmann, D. Ruelle, Fundamental limitations for estimating dimensions
    and Lyapunov exponents in dynamical systems, Physica D 56 (1992) 185-187,
    https://doi.org/10.1016/0167-2789(92)90023-G
    """
    x = as_series(x)
    dims = tuple(check_int(m, "dims[i]", 1) for m in dims)
    if len(dims) == 0:
        raise ValueError("`dims` must not be empty.")
    n_top = check_int(n_top, "n_top", 1, len(dims))
    delay = check_int(delay, "delay", 1)
    n_common = x.shape[0] - (max(dims) - 1) * delay
    seed = None if rng is None else int(check_rng(rng).integers(2 ** 62))
    sums = []
    for m in dims:  # a generator re-seeded alike draws the same references for every m
        pts = embed(x, m, delay)[:n_common]
        sub = None if seed is None else np.random.default_rng(seed)
        sums.append(correlation_sum(pts, r_min=r_min, r_max=r_max, theiler=theiler,
                                    metric=metric, n_ref=n_ref, min_pairs=min_pairs, rng=sub))
    slopes = np.vstack([local_slopes(s) for s in sums])
    value, unc, lo, hi = plateau(slopes[-n_top:], sums[0].radii, BINS_PER_DECADE)
    return D2Estimate(value, unc, lo, hi, dims, slopes, tuple(sums))
