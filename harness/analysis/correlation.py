"""Correlation sums (Grassberger-Procaccia), local slopes and the D2 plateau.

``C(r) = #{(i, j): |i - j| >= theiler, ||x_i - x_j|| < r} / #{admissible pairs}``
is accumulated for all radii at once from a log-binned histogram of pair
distances (10 bins per decade), and for all embedding dimensions of a delay
embedding at once (:mod:`._pair_counts`: a pair is walked along its
coordinates, the distance after m of them being its distance in dimension m).
Pairs are either references against all points, or (``min_pairs``) the pairs
of a growing random subset, each radius stopping once it holds enough; memory
stays O(n_points) at any series length.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _pair_counts as pc
from ._validation import as_points, as_series, check_int, check_positive, check_rng
from .embedding import embed
from .options import Metric

BINS_PER_DECADE = 10
FIRST_BATCH = 64  # points in the first subset of a ``min_pairs`` count


class NoPlateauError(ValueError):
    """The local slopes have no finite window: the correlation sums show no scaling region."""


@dataclass(frozen=True)
class CorrelationSum:
    """``C(r)`` on log-spaced radii.

    radii : (n_radii,) in the unit of the points; values : (n_radii,) C(r) in
    [0, 1]; pair_counts : (n_radii,) admissible pairs closer than r (the
    statistics behind each value); references : (n_radii,) reference points
    whose pairs were counted at each radius, or with ``min_pairs`` the size of
    the random subset whose pairs each radius counted (smaller at the larger
    radii, which stopped early).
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


def _radii(r_min: float, r_max: float) -> np.ndarray:
    n_bins = max(1, int(np.ceil(np.log10(r_max / r_min) * BINS_PER_DECADE - 1e-9)))
    return r_min * np.exp(np.log(r_max / r_min) / n_bins * np.arange(n_bins + 1))


def correlation_sum(points, *, r_min: float, r_max: float, theiler: int,
                    metric: Metric = Metric.MAX, n_ref: int | None = None,
                    min_pairs: int | None = None,
                    rng: np.random.Generator | None = None) -> CorrelationSum:
    """Correlation sum on radii from ``r_min`` to ``r_max`` (10 per decade).

    Without ``min_pairs``: ``n_ref`` references (all points if None) each
    against all points. With ``min_pairs``: a growing random subset, as in
    TISEAN's ``d2 -N`` but in random rather than scrambled-time order: the
    points are taken in random order, each compared with those taken before it
    (every unordered pair of the subset once), the subset growing in batches
    until a radius holds ``min_pairs`` pairs, when that radius stops counting;
    the largest radius still counting sets the box size. Large radii, where
    pairs are plenty, are settled by a few hundred points, the smallest by as
    many as they need. Each radius is normalised by the admissible pairs of
    the subset it stopped at, so C(r) is the same unbiased estimate of the
    correlation integral either way.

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
        With ``min_pairs``: a pair budget, no radius counting more pairs than
        ``n_ref`` references against all points would (the subset stops at
        ``sqrt(2 n_ref (n - 1))`` points).
    min_pairs : int or None, default None
        Pairs each radius should hold before it stops counting (>= 1);
        needs ``rng`` (the order of the points). None: every reference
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
    dim = pts.shape[1]
    return _sums(pts, (dim,), [(dim, dim, 0, dim - 1 if dim > 1 else -1)], r_min=r_min,
                 r_max=r_max, theiler=theiler, metric=metric, n_ref=n_ref,
                 min_pairs=min_pairs, rng=rng)[0]


def _passes(dims: tuple) -> list:
    """Kernel passes (m_lo, m_hi, axis0, axis1) for the prefix dimensions of one embedding:
    m = 1 on a grid over the first coordinate, m >= 2 jointly on the first two."""
    passes = [(1, 1, 0, -1)] if 1 in dims else []
    high = [m for m in dims if m >= 2]
    if high:
        passes.append((min(high), max(high), 0, 1))
    return passes


def _sums(pts, dims, passes, *, r_min, r_max, theiler, metric, n_ref, min_pairs, rng) -> list:
    """CorrelationSum of each m in ``dims`` (the first m columns of ``pts``), in ``dims`` order."""
    r_min, r_max = check_positive(r_min, "r_min"), check_positive(r_max, "r_max")
    if r_min >= r_max:
        raise ValueError(f"`r_min` must be < `r_max`, got {r_min} >= {r_max}.")
    n = pts.shape[0]
    theiler = check_int(theiler, "theiler", 0, n - 2)
    radii = _radii(r_min, r_max)
    if min_pairs is not None:
        min_pairs = check_int(min_pairs, "min_pairs", 1)
        limit = n
        if n_ref is not None:
            budget = float(check_int(n_ref, "n_ref", 1)) * (n - 1)
            limit = min(n, int(np.ceil(np.sqrt(2.0 * budget))) + 1)
        # the first `limit` of a random permutation (shuffled in int32, as permutation(n)
        # would in int64: the same order), copied so the full one is freed
        order = np.arange(n, dtype=np.int32)
        check_rng(rng).shuffle(order)
        order = order[:limit].astype(np.int64)
        counted = _growing(pts, passes, order, limit, radii, theiler, metric, min_pairs)
    else:
        if n_ref is None or n_ref >= n:
            queries = np.arange(n, dtype=np.int64)
        else:
            check_int(n_ref, "n_ref", 1)
            queries = np.sort(check_rng(rng).choice(n, size=n_ref, replace=False)).astype(np.int64)
        refs = np.full(radii.shape[0], queries.shape[0])
        total = np.full(radii.shape[0], _admissible_pairs(queries, n, theiler))
        members = np.arange(n, dtype=np.int64)
        counted = [(_pass_counts(pts, p, queries, members, _NO_RANK, radii, radii.shape[0] - 1,
                                 theiler, metric)[0], refs, total) for p in passes]
    out = {}
    for (m_lo, m_hi, _, _), (cum, refs, total) in zip(passes, counted):
        for m in range(m_lo, m_hi + 1):
            c = cum[m - m_lo]
            out[m] = CorrelationSum(radii, c / np.maximum(total, 1.0), c, refs)
    return [out[m] for m in dims]


_NO_RANK = np.empty(0, dtype=np.int32)


def _pass_counts(pts, one_pass, queries, members, rank, radii, top, theiler, metric):
    """Cumulative pair counts (rows m_lo..m_hi of ``one_pass``; columns radii 0..top) of
    ``queries`` against ``members`` (only earlier-ranked ones if ``rank`` is given), boxes
    half of ``radii[top]`` wide; and the (query, earlier point) pairs in the Theiler window."""
    m_lo, m_hi, a0, a1 = one_pass
    inv_cell = 2.0 / (radii[top] * (1 + 1e-9))
    bits = pc.table_bits(members.shape[0])
    order, starts = pc.hash_grid(pts, members, a0, a1, inv_cell, bits)
    hist, close = pc.pair_histograms(pts, m_lo, m_hi, queries, rank, order, starts, a0, a1,
                                     inv_cell, bits, theiler, metric.code,
                                     float(np.log(radii[0])), float(np.log(radii[1] / radii[0])),
                                     top)
    return np.cumsum(hist, axis=1), int(close)


def _growing(pts, passes, order, limit, radii, theiler, metric, min_pairs) -> list:
    """Pair counts of a growing random subset ``order[:k]`` until each radius has ``min_pairs``.

    Returns, for each pass, (cum (m_hi - m_lo + 1, n_radii), subset size per
    radius, admissible pairs per radius). Each pass counts its radii ``0..top``
    (those still short of pairs at some m of the pass, always a prefix since C
    grows with r) and stops on its own (m = 1 needs far fewer points than the
    higher dims). The next subset size aims at ``min_pairs`` for the neediest
    pass's radius ``top`` (pairs grow as k^2), 1.25 to 4 times the current one.
    """
    n_radii = radii.shape[0]
    rank = np.full(pts.shape[0], np.iinfo(np.int32).max, dtype=np.int32)  # others: never earlier
    rank[order] = np.arange(order.shape[0], dtype=np.int32)
    state = [(np.zeros((hi - lo + 1, n_radii), dtype=np.int64), np.zeros(n_radii, dtype=np.int64),
              np.zeros(n_radii)) for lo, hi, _, _ in passes]
    tops = [n_radii - 1] * len(passes)
    done, size, pairs = 0, min(FIRST_BATCH, limit), 0.0
    while max(tops) >= 0 and done < limit:
        grow = 1.25
        for p, (one_pass, (cum, refs, total)) in enumerate(zip(passes, state)):
            top = tops[p]
            if top < 0:
                continue
            counts, close = _pass_counts(pts, one_pass, order[done:size], order[:size], rank,
                                         radii, top, theiler, metric)
            new = (size * (size - 1) - done * (done - 1)) / 2.0 - close
            cum[:, :top + 1] += counts
            refs[:top + 1] = size
            total[:top + 1] = pairs + new
            short = np.nonzero(cum[:, :top + 1].min(axis=0) < min_pairs)[0]
            tops[p] = top = int(short[-1]) if short.size else -1
            if top >= 0:
                have = cum[:, top].min()
                grow = max(grow, np.sqrt(min_pairs / have) * 1.05 if have >= 20 else 2.0)
        pairs += new
        done, size = size, min(limit, int(np.ceil(size * min(4.0, grow))))
    return state


def local_slopes(csum: CorrelationSum, min_pairs: int = 100) -> np.ndarray:
    """``d ln C / d ln r`` at the radii of ``csum`` (central differences).

    Values resting on fewer than ``min_pairs`` pairs are NaN, and so are those
    where no pair distance lies between the neighbouring radii (C(r) constant):
    there the data are a finite set of points at that scale (a periodic orbit
    sampled at a multiple of its period repeats its points exactly, so C is
    constant below the spacing of its samples), and a slope of 0 there is a gap
    in the distances, not a scaling region. Shape (n_radii,).
    """
    c = np.where(csum.pair_counts >= min_pairs, csum.values, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        slopes = np.gradient(np.log(c), np.log(csum.radii))
    return np.where(_entered(csum), slopes, np.nan)


def _entered(csum: CorrelationSum) -> np.ndarray:
    """Whether pairs lie between the radii of each central difference (the same subset's
    count grew; radii counted on different subsets always differ)."""
    k = np.arange(csum.radii.shape[0])
    lo, hi = np.maximum(k - 1, 0), np.minimum(k + 1, k[-1])
    same = csum.references[lo] == csum.references[hi]
    return ~same | (csum.pair_counts[hi] > csum.pair_counts[lo])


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

    Correlation sums for each m in ``dims`` (those :func:`correlation_sum`
    gives for :func:`embed` at m, all counted in one pass over the pairs: m = 1
    in boxes over the first coordinate, m >= 2 jointly in boxes over the first
    two), local slopes (:func:`local_slopes`), and the plateau (:func:`plateau`,
    one decade wide) taken jointly over the ``n_top`` largest dims, where the
    slopes have converged in m.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    dims : sequence of int
        Embedding dimensions, e.g. range(1, 9).
    delay : int
        Delay [samples].
    theiler, r_min, r_max, metric, n_ref, min_pairs, rng
        As in :func:`correlation_sum`; the same references (or the same order
        of the subset) for every m. With ``min_pairs`` the dims m >= 2 stop a
        radius together, once the largest has ``min_pairs`` pairs (the smaller
        ones then hold more), m = 1 on its own.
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
    pts = embed(x, max(dims), delay)  # the same n - (max(dims) - 1) delay points for every m
    if pts.shape[0] < 3:
        raise ValueError(f"`x` gives {pts.shape[0]} delay vectors at m = {max(dims)}; need >= 3.")
    sub = None if rng is None else np.random.default_rng(int(check_rng(rng).integers(2 ** 62)))
    sums = _sums(pts, dims, _passes(dims), r_min=r_min, r_max=r_max, theiler=theiler,
                 metric=metric, n_ref=n_ref, min_pairs=min_pairs, rng=sub)
    slopes = np.vstack([local_slopes(s) for s in sums])
    try:
        value, unc, lo, hi = plateau(slopes[-n_top:], sums[0].radii, BINS_PER_DECADE)
    except NoPlateauError:
        raise NoPlateauError(_why_no_plateau(sums[-n_top:], dims[-n_top:])) from None
    return D2Estimate(value, unc, lo, hi, dims, slopes, tuple(sums))


def _why_no_plateau(sums, dims) -> str:
    """The reason no decade of radii has finite local slopes in every one of ``dims``."""
    why = []
    constant = sum(int(np.sum((np.diff(cs.pair_counts) == 0) & (np.diff(cs.references) == 0)))
                   for cs in sums)
    if constant:
        why.append(f"C(r) does not change over {constant} of the radius steps: no pair distances "
                   "there, the points form a finite set at those scales (a periodic orbit "
                   "sampled at a multiple of its period repeats its points exactly)")
    few = [cs.radii[np.nonzero(cs.pair_counts >= 100)[0][0]] if np.any(cs.pair_counts >= 100)
           else np.inf for cs in sums]
    if max(few) > sums[0].radii[0]:
        why.append(f"fewer than 100 pairs below r = {max(few):.3g}")
    m = f"m = {dims[0]}" + (f"-{dims[-1]}" if len(dims) > 1 else "")
    advice = " Widen the radii or add data." if not constant else ""
    return (f"no decade of radii with finite local slopes at {m}"
            + (": " + "; ".join(why) if why else "") + "." + advice)
