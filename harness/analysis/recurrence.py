"""Recurrence quantification analysis (RQA), streamed without an N x N matrix.

Conventions (one choice, used everywhere)
-----------------------------------------
* ``R_ij = 1`` iff ``||x_i - x_j|| <= eps`` (Euclidean or maximum norm) and
  ``|i - j| >= theiler``. Entries inside the Theiler band are *excluded*: they
  are neither recurrences nor part of any denominator.
* ``theiler=1`` (default) removes the line of identity (LOI) from everything,
  as the paper's RR does ("excluding the LOI"). ``theiler=0`` keeps the LOI in
  RR and in vertical lines, which is pyunicorn's convention (its RR is
  ``sum(R) / N**2``); ``theiler=w > 1`` also removes ``0 < |i - j| < w``.
* The LOI never counts as a diagonal line (pyunicorn and Marwan et al. 2007).
* RR = recurrences / admissible entries (N^2 for theiler 0,
  (N - w)(N - w + 1) for theiler w >= 1).
* Lines are counted in the full (symmetric) matrix: every upper-triangle
  diagonal line also appears in the lower triangle.
* ENT is the Shannon entropy in **bits** of the diagonal lines of length
  ``>= lmin`` (the paper's Table 3 is in bits; pyunicorn and the CRP toolbox
  use nats: ENT_nats = ENT_bits * ln 2).
* ``lmin`` is the minimal length of both diagonal and vertical lines.
* TND is the least-squares slope of the recurrence rate of diagonal ``k``
  against ``k`` over ``max(theiler, 1) <= k < N - ceil(N / 10)`` (the shortest
  tenth of the diagonals is dropped), in units of RR per sample of offset.

References
----------
N. Marwan, M.C. Romano, M. Thiel, J. Kurths, Recurrence plots for the analysis
of complex systems, Phys. Rep. 438 (2007) 237-329,
https://doi.org/10.1016/j.physrep.2006.11.001
J.P. Zbilut, C.L. Webber, Embeddings and delays as derived from quantification
of recurrence plots, Phys. Lett. A 171 (1992) 199-203,
https://doi.org/10.1016/0375-9601(92)90426-M
"""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from . import _rqa_kernels as K
from ._metrics import from_raw, to_raw
from ._validation import as_points, check_int
from .options import FixedRecurrenceRate, Metric, RecurrenceThreshold

SELECTION_BINS = 4096
SELECTION_CHUNKS = 16
SELECTION_MAX_COLLECT = 2_000_000  # distances a histogram bin may hold (16 MB)
SAMPLE_POINTS = 1500  # subsample bracketing the rank: at most ~1.1 M distances (9 MB)
BRACKET_FACTOR = 2.0
TIGHT_COLLECT = 500_000  # distances a tight bracket expects (buffers: 2x, 8 MB)
MAX_PASSES = 12
BANDED_MIN_POINTS = 4096  # below this the serial sweep is as fast


@dataclass(frozen=True)
class RecurrenceCounts:
    """Everything the RQA measures need, O(N) in size.

    n_points : N; theiler : the Theiler window used; eps : threshold [unit of
    points] (NaN for a given matrix); n_recurrences, n_admissible : numerator
    and denominator of RR; diagonal, vertical : (N + 1,) counts of lines by
    length; offset_rate : (N,) recurrence rate of the upper diagonal ``k``
    (NaN where excluded).
    """

    n_points: int
    theiler: int
    eps: float
    n_recurrences: int
    n_admissible: int
    diagonal: np.ndarray
    vertical: np.ndarray
    offset_rate: np.ndarray


def _offset_rate(per_k: np.ndarray, n: int, theiler: int) -> np.ndarray:
    k = np.arange(n)
    rate = per_k / np.maximum(n - k, 1)
    rate = rate.astype(float)
    rate[: max(theiler, 1)] = np.nan
    return rate


def _admissible(n: int, theiler: int) -> int:
    return n * n if theiler == 0 else (n - theiler) * (n - theiler + 1)


def recurrence_counts(points, eps: float, *, theiler: int = 1,
                      metric: Metric = Metric.EUCLIDEAN) -> RecurrenceCounts:
    """Line histograms and recurrence counts, streamed (O(N) memory, O(N^2) time).

    For theiler >= 1 and N >= 4096 the rows are split into one band per numba
    thread, swept in parallel, and runs crossing band edges are joined
    afterwards (identical counts to the serial sweep).

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
    eps : float
        Threshold [unit of points], > 0.
    theiler : int, default 1
        Theiler window, 0 <= theiler < n_points.
    metric : Metric, default Metric.EUCLIDEAN
    """
    pts = np.ascontiguousarray(as_points(points, min_length=2))  # rows streamed
    theiler = check_int(theiler, "theiler", 0, pts.shape[0] - 1)
    n = pts.shape[0]
    eps = float(eps)
    if not eps > 0:
        raise ValueError(f"`eps` must be > 0, got {eps}.")
    thr = to_raw(eps, metric)
    n_bands = numba.get_num_threads()
    if theiler >= 1 and n >= BANDED_MIN_POINTS and n_bands > 1:
        dh, vh, per_k = K.line_histograms_banded(pts, thr, theiler, metric.code,
                                                 band_bounds(n, theiler, n_bands))
    else:
        dh, vh, per_k = K.line_histograms(pts, thr, theiler, metric.code)
    n_rec = 2 * int(per_k.sum()) + (n if theiler == 0 else 0)
    return RecurrenceCounts(n, theiler, float(eps), n_rec, _admissible(n, theiler), dh, vh,
                            _offset_rate(per_k, n, theiler))


def band_bounds(n: int, theiler: int, n_bands: int) -> np.ndarray:
    """Row edges splitting the upper triangle into bands of equal pair counts."""
    m = n - max(theiler, 1)
    frac = np.arange(n_bands + 1) / n_bands
    edges = np.round(m * (1.0 - np.sqrt(1.0 - frac))).astype(np.int64)
    edges[-1] = n
    return np.unique(edges)


def _runs(v: np.ndarray, hist: np.ndarray) -> None:
    length = 0
    for value in v:
        if value:
            length += 1
        elif length:
            hist[length] += 1
            length = 0
    if length:
        hist[length] += 1


def counts_from_matrix(matrix, *, theiler: int = 1) -> RecurrenceCounts:
    """:class:`RecurrenceCounts` of a given square 0/1 recurrence matrix.

    The same conventions as :func:`recurrence_counts`; meant for small,
    hand-made or externally computed matrices (O(N^2) memory).
    """
    r = np.asarray(matrix)
    if r.ndim != 2 or r.shape[0] != r.shape[1] or r.shape[0] < 2:
        raise ValueError(f"`matrix` must be square with N >= 2, got shape {r.shape}.")
    n = r.shape[0]
    theiler = check_int(theiler, "theiler", 0, n - 1)
    i, j = np.indices((n, n))
    r = np.where(np.abs(i - j) >= theiler, r != 0, False)
    dh = np.zeros(n + 1, dtype=np.int64)
    vh = np.zeros(n + 1, dtype=np.int64)
    for k in range(1, n):
        _runs(np.diagonal(r, k), dh)
        _runs(np.diagonal(r, -k), dh)
    for c in range(n):
        _runs(r[:, c], vh)
    per_k = np.array([np.diagonal(r, k).sum() for k in range(n)])
    return RecurrenceCounts(n, theiler, float("nan"), int(r.sum()), _admissible(n, theiler),
                            dh, vh, _offset_rate(per_k, n, theiler))


def _raw_bound(pts: np.ndarray, metric: Metric) -> float:
    span = np.ptp(pts, axis=0)
    bound = span.max() if metric is Metric.MAX else np.sum(span ** 2)
    return float(bound) * (1 + 1e-9) + 1e-300


def _bracket(pts, rank_fraction, kmin, metric, bound):
    stride = -(-pts.shape[0] // SAMPLE_POINTS)  # ceil: at most SAMPLE_POINTS points
    idx = np.arange(0, pts.shape[0], stride, dtype=np.int64)
    sample = K.sample_distances(pts, idx, kmin, metric.code)
    if sample.size < 10:
        return 0.0, bound
    lo = np.quantile(sample, rank_fraction / BRACKET_FACTOR)
    hi = np.quantile(sample, rank_fraction * BRACKET_FACTOR) if (
        rank_fraction * BRACKET_FACTOR < 1) else bound
    return float(lo), float(min(max(hi, lo * (1 + 1e-9) + 1e-300), bound))


def compact_rows(buf: np.ndarray, count: np.ndarray) -> np.ndarray:
    """The first ``count[c]`` values of each row ``c`` of ``buf``, one after another, as a
    view of ``buf`` itself (moved to its front in place: no second buffer)."""
    flat = buf.reshape(-1)
    end = 0
    for c in range(buf.shape[0]):
        flat[end:end + count[c]] = buf[c, :count[c]]  # numpy copes with the overlap
        end += int(count[c])
    return flat[:end]


def _tight_select(pts, rank, n_upper, theiler, metric):
    """One-pass selection inside a tight bracket from the subsample; None if it misses."""
    stride = -(-pts.shape[0] // SAMPLE_POINTS)  # ceil: at most SAMPLE_POINTS points
    idx = np.arange(0, pts.shape[0], stride, dtype=np.int64)
    sample = K.sample_distances(pts, idx, max(theiler, 1), metric.code)
    sample.sort()  # in place: no second copy
    if sample.size < 1000:
        return None
    p = rank / n_upper
    half = min(0.25 * p, 0.5 * TIGHT_COLLECT / n_upper)
    lo = sample[int(np.clip(np.floor((p - half) * sample.size), 0, sample.size - 1))]
    hi = sample[int(np.clip(np.ceil((p + half) * sample.size), 0, sample.size - 1))]
    del sample  # freed before the pass: the two never coexist
    if not hi > lo:
        return None
    cap = int(2 * TIGHT_COLLECT // SELECTION_CHUNKS)
    below, count, buf = K.bracket_collect(pts, theiler, metric.code, lo, hi, cap,
                                          SELECTION_CHUNKS)
    nb = int(below.sum())
    if np.any(count > cap) or not nb < rank <= nb + int(count.sum()):
        return None
    values = compact_rows(buf, count)
    values.partition(rank - nb - 1)  # in place: no second copy
    return float(values[rank - nb - 1])


def _select(pts, rank, theiler, metric, lo, hi, bound):
    """Raw distance of the given rank (1-based) among upper-triangle pairs."""
    for _ in range(MAX_PASSES):
        hist = K.distance_histogram(pts, theiler, metric.code, lo, hi, SELECTION_BINS,
                                    SELECTION_CHUNKS)
        below = int(hist[:, 0].sum())
        cum = below + np.cumsum(hist[:, 1:].sum(axis=0))
        if rank <= below:
            lo, hi = 0.0, lo
            continue
        if rank > cum[-1]:
            lo, hi = hi, bound
            continue
        b = int(np.searchsorted(cum, rank))
        before = int(cum[b - 1]) if b > 0 else below
        per = np.ascontiguousarray(hist[:, 1 + b])
        width = (hi - lo) / SELECTION_BINS
        if per.sum() <= SELECTION_MAX_COLLECT or width <= 1e-12 * hi:
            break
        lo, hi = lo + b * width, lo + (b + 1) * width
    else:
        raise RuntimeError("threshold selection did not converge")  # pragma: no cover
    if per.sum() > SELECTION_MAX_COLLECT:
        return lo + (b + 1) * width
    values = K.distances_in_bin(pts, theiler, metric.code, lo, hi, SELECTION_BINS, b,
                                per)
    values.partition(rank - before - 1)  # in place
    return float(values[rank - before - 1])


def threshold_for_rate(points, rr: float, *, theiler: int = 1,
                       metric: Metric = Metric.EUCLIDEAN) -> float:
    """Threshold giving recurrence rate ``rr``, found exactly by selection.

    The target is the ``K``-th smallest upper-triangle pair distance, ``K`` set
    so that ``RR = rr`` under the conventions of this module (for theiler 0
    the LOI's N recurrences count). All pair distances of a deterministic
    subsample (every ``ceil(N / 1500)``-th point) bracket the rank tightly; one
    streamed pass counts the N^2 / 2 distances below the bracket and collects
    those inside it (about half a million), and a partition selects rank K.
    If the rank falls outside the bracket, a wider bracket is histogrammed
    (4,096 bins, widened and repeated as needed) and a second pass collects
    the bin holding rank K. The subsample only speeds things up: the result is
    always the exact order statistic. No N x N storage. Ties at the threshold
    make RR slightly larger than ``rr``.
    """
    pts = np.ascontiguousarray(as_points(points, min_length=2))  # rows streamed
    theiler = check_int(theiler, "theiler", 0, pts.shape[0] - 1)
    rr = FixedRecurrenceRate(rr).rr
    n, kmin = pts.shape[0], max(theiler, 1)
    n_upper = (n - kmin) * (n - kmin + 1) // 2
    target = np.ceil((rr * n * n - n) / 2) if theiler == 0 else np.ceil(rr * n_upper)
    rank = int(np.clip(target, 1, n_upper))
    raw = _tight_select(pts, rank, n_upper, theiler, metric)
    if raw is None:
        bound = _raw_bound(pts, metric)
        lo, hi = _bracket(pts, rank / n_upper, kmin, metric, bound)
        raw = _select(pts, rank, theiler, metric, lo, hi, bound)
    return float(from_raw(raw, metric))


def resolve_threshold(points, threshold, *, theiler: int = 1,
                      metric: Metric = Metric.EUCLIDEAN) -> float:
    """``eps`` for a :class:`RecurrenceThreshold` or a :class:`FixedRecurrenceRate`."""
    if isinstance(threshold, RecurrenceThreshold):
        return threshold.eps
    if isinstance(threshold, FixedRecurrenceRate):
        return threshold_for_rate(points, threshold.rr, theiler=theiler, metric=metric)
    raise ValueError("`threshold` must be a RecurrenceThreshold or a FixedRecurrenceRate.")


def recurrence_image(points, eps: float, *, size: int = 1000, theiler: int = 1,
                     metric: Metric = Metric.EUCLIDEAN) -> np.ndarray:
    """Recurrence plot downsampled by block density, shape (s, s), s = min(size, N).

    Pixel (a, b) is the fraction of recurrent admissible entries in its block
    of about (N / s)^2 entries, so thin diagonal lines stay visible at any N
    (naive subsampling would alias them away). Streamed: O(s^2) memory.
    Row 0 is time 0.
    """
    pts = np.ascontiguousarray(as_points(points, min_length=2))  # rows streamed
    theiler = check_int(theiler, "theiler", 0, pts.shape[0] - 1)
    size = min(check_int(size, "size", 1), pts.shape[0])
    return K.density_image(pts, to_raw(float(eps), metric), theiler, metric.code, size)
