"""RQA measures, one function each, from :class:`~harness.analysis.recurrence.RecurrenceCounts`.

All follow the conventions stated in :mod:`harness.analysis.recurrence`; ``lmin``
(default 2) is the minimal line length for diagonal and vertical lines alike.
Measures of an empty line set are NaN (e.g. DET when no recurrence exists).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validation import check_int
from .options import Metric, RecurrenceThreshold, FixedRecurrenceRate
from .recurrence import RecurrenceCounts, recurrence_counts, resolve_threshold

TREND_DROP_FRACTION = 0.1


def _lengths(hist: np.ndarray) -> np.ndarray:
    return np.arange(hist.shape[0], dtype=float)


def _ratio(a: float, b: float) -> float:
    return float(a / b) if b > 0 else float("nan")


def recurrence_rate(counts: RecurrenceCounts) -> float:
    """RR = recurrences / admissible entries [-]."""
    return _ratio(counts.n_recurrences, counts.n_admissible)


def determinism(counts: RecurrenceCounts, *, lmin: int = 2) -> float:
    """DET = sum_{l>=lmin} l P(l) / sum_{l>=1} l P(l) over diagonal lines [-]."""
    lmin = check_int(lmin, "lmin", 1)
    lp = _lengths(counts.diagonal) * counts.diagonal
    return _ratio(lp[lmin:].sum(), lp[1:].sum())


def average_diagonal_line(counts: RecurrenceCounts, *, lmin: int = 2) -> float:
    """L = mean length of diagonal lines with l >= lmin [samples]."""
    lmin = check_int(lmin, "lmin", 1)
    p = counts.diagonal
    return _ratio((_lengths(p) * p)[lmin:].sum(), p[lmin:].sum())


def max_diagonal_line(counts: RecurrenceCounts) -> int:
    """Lmax = longest diagonal line, LOI excluded [samples] (0 if none)."""
    nz = np.nonzero(counts.diagonal)[0]
    return int(nz.max()) if nz.size else 0


def divergence(counts: RecurrenceCounts) -> float:
    """DIV = 1 / Lmax [1/sample] (NaN without diagonal lines)."""
    lmax = max_diagonal_line(counts)
    return 1.0 / lmax if lmax > 0 else float("nan")


def entropy(counts: RecurrenceCounts, *, lmin: int = 2) -> float:
    """ENT = -sum p(l) log2 p(l), p(l) = P(l) / sum_{l>=lmin} P(l), l >= lmin [bits]."""
    lmin = check_int(lmin, "lmin", 1)
    p = counts.diagonal[lmin:].astype(float)
    total = p.sum()
    if total == 0:
        return float("nan")
    p = p[p > 0] / total
    return float(-(p * np.log2(p)).sum())


def trend(counts: RecurrenceCounts) -> float:
    """TND: slope of the diagonal recurrence rate RR_k against offset k [1/sample].

    Least squares over ``max(theiler, 1) <= k < N - ceil(N / 10)``; NaN when
    fewer than 3 diagonals remain. Drifting (non-stationary) data give |TND| >> 0.
    """
    n = counts.n_points
    k_hi = n - int(np.ceil(TREND_DROP_FRACTION * n))
    k = np.arange(max(counts.theiler, 1), k_hi)
    if k.size < 3:
        return float("nan")
    y = counts.offset_rate[k]
    kc = k - k.mean()
    return float(np.sum(kc * (y - y.mean())) / np.sum(kc * kc))


def laminarity(counts: RecurrenceCounts, *, lmin: int = 2) -> float:
    """LAM = sum_{v>=lmin} v P(v) / sum_{v>=1} v P(v) over vertical lines [-]."""
    lmin = check_int(lmin, "lmin", 1)
    vp = _lengths(counts.vertical) * counts.vertical
    return _ratio(vp[lmin:].sum(), vp[1:].sum())


def trapping_time(counts: RecurrenceCounts, *, lmin: int = 2) -> float:
    """TT = mean length of vertical lines with v >= lmin [samples]."""
    lmin = check_int(lmin, "lmin", 1)
    p = counts.vertical
    return _ratio((_lengths(p) * p)[lmin:].sum(), p[lmin:].sum())


def max_vertical_line(counts: RecurrenceCounts) -> int:
    """Vmax = longest vertical line [samples] (0 if none)."""
    nz = np.nonzero(counts.vertical)[0]
    return int(nz.max()) if nz.size else 0


@dataclass(frozen=True)
class RQAResult:
    """All RQA measures with their conventions (see :mod:`harness.analysis.recurrence`).

    RR, DET, LAM [-]; L, Lmax, TT, Vmax [samples]; DIV [1/sample]; ENT [bits];
    TND [RR per sample of offset]; eps [unit of points]; metric, theiler, lmin,
    n_points: the settings behind the numbers.
    """

    RR: float
    DET: float
    L: float
    Lmax: int
    DIV: float
    ENT: float
    TND: float
    LAM: float
    TT: float
    Vmax: int
    eps: float
    theiler: int
    lmin: int
    metric: str
    n_points: int

    def measures(self) -> dict:
        """The ten measures as a plain dict (JSON-ready)."""
        keys = ("RR", "DET", "L", "Lmax", "DIV", "ENT", "TND", "LAM", "TT", "Vmax")
        return {k: getattr(self, k) for k in keys}


def rqa_from_counts(counts: RecurrenceCounts, *, lmin: int = 2,
                    metric: Metric = Metric.EUCLIDEAN) -> RQAResult:
    """Every measure from one :class:`RecurrenceCounts`."""
    return RQAResult(
        recurrence_rate(counts), determinism(counts, lmin=lmin),
        average_diagonal_line(counts, lmin=lmin), max_diagonal_line(counts),
        divergence(counts), entropy(counts, lmin=lmin), trend(counts),
        laminarity(counts, lmin=lmin), trapping_time(counts, lmin=lmin),
        max_vertical_line(counts), counts.eps, counts.theiler, lmin, metric.value,
        counts.n_points)


def rqa(points, threshold: RecurrenceThreshold | FixedRecurrenceRate, *, theiler: int = 1,
        lmin: int = 2, metric: Metric = Metric.EUCLIDEAN) -> RQAResult:
    """Recurrence quantification of a trajectory without an N x N matrix.

    Parameters
    ----------
    points : array_like, shape (n_points, dim)
        Embedded or measured states.
    threshold : RecurrenceThreshold or FixedRecurrenceRate
        Fixed ``eps``, or ``eps`` selected exactly for a recurrence rate.
    theiler : int, default 1
        Theiler window (1 removes only the line of identity).
    lmin : int, default 2
        Minimal diagonal and vertical line length.
    metric : Metric, default Metric.EUCLIDEAN

    Returns
    -------
    RQAResult

    Notes
    -----
    Time O(N^2 dim) in one serial numba sweep (plus two or three parallel
    sweeps for a fixed recurrence rate), memory O(N).

    Choosing parameters
    -------------------
    Embed as for the other estimators (AMI delay, FNN dimension). A fixed
    recurrence rate of 1-10 % compares regimes fairly; a fixed ``eps`` of a
    few percent of the attractor's diameter keeps RR comparable to the
    paper's Table 3. A Theiler window of about one delay removes the thick
    tangential band of flows.

    References
    ----------
    N. Marwan et al., Phys. Rep. 438 (2007) 237-329,
    https://doi.org/10.1016/j.physrep.2006.11.001
    """
    lmin = check_int(lmin, "lmin", 1)
    eps = resolve_threshold(points, threshold, theiler=theiler, metric=metric)
    return rqa_from_counts(recurrence_counts(points, eps, theiler=theiler, metric=metric),
                           lmin=lmin, metric=metric)
