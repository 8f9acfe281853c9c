"""Embedding dimension: false nearest neighbours (Kennel 1992) and Cao (1997)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _neighbours as nb
from ._metrics import from_raw
from ._validation import as_series, check_int, check_positive, check_rng
from .embedding import embed
from .options import Metric

FNN_THRESHOLD = 0.10  # the paper's 10 % rule (Section 4.4.2)


def _nearest(points: np.ndarray, theiler: int, metric: Metric, queries: np.ndarray):
    g = nb.build_grid(points, points.shape[0])
    idx, raw = nb.nearest_neighbours(points, queries, g.arrays, theiler, metric.code)
    return idx, from_raw(raw, metric)


def _reference_points(n: int, n_ref, rng) -> np.ndarray:
    if n_ref is None or n_ref >= n:
        return np.arange(n, dtype=np.int64)
    check_int(n_ref, "n_ref", 1)
    return np.sort(check_rng(rng).choice(n, size=n_ref, replace=False)).astype(np.int64)


@dataclass(frozen=True)
class FNNCurve:
    """Fraction of false nearest neighbours per embedding dimension.

    dims : (k,) m values; fraction : (k,) in [0, 1]; n_tested : (k,) pairs tested.
    """

    dims: np.ndarray
    fraction: np.ndarray
    n_tested: np.ndarray


def fnn(x, *, max_dim: int, delay: int, theiler: int = 0, rtol: float = 10.0,
        atol: float = 2.0, metric: Metric = Metric.EUCLIDEAN, n_ref: int | None = None,
        rng: np.random.Generator | None = None) -> FNNCurve:
    """False nearest neighbours for m = 1..max_dim (Kennel, Brown & Abarbanel 1992).

    For each reference ``y_i`` in dimension m and its nearest neighbour ``y_j``
    (distance ``R_m``, ``|i - j| >= theiler``), the pair is false if
    ``|x_{i+m tau} - x_{j+m tau}| / R_m > rtol`` (criterion 1) or
    ``R_{m+1} / R_A > atol`` with ``R_A`` the standard deviation of x
    (criterion 2). All m use the same N - max_dim * delay points.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    max_dim : int
        Largest m tested, >= 1.
    delay : int
        Delay [samples].
    theiler : int, default 0
        Theiler window [samples].
    rtol, atol : float, default 10 and 2
        Kennel's thresholds.
    metric : Metric, default Metric.EUCLIDEAN
    n_ref, rng
        Optional subsample of reference points (all points are candidates).

    Returns
    -------
    FNNCurve

    Choosing parameters
    -------------------
    Take the delay from :func:`~harness.analysis.embedding.ami`; pick the
    smallest m whose fraction falls below 10 % (:func:`dimension_from_fnn`,
    the paper's rule). A Theiler window of about one delay avoids counting
    temporal neighbours of oversampled flows as true neighbours. Noise keeps
    the fraction from reaching 0.

    References
    ----------
    M.B. Kennel, R. Brown, H.D.I. Abarbanel, Determining embedding dimension
    for phase-space reconstruction using a geometrical construction, Phys.
    Rev. A 45 (1992) 3403-3411, https://doi.org/10.1103/PhysRevA.45.3403
    """
    x = as_series(x)
    max_dim = check_int(max_dim, "max_dim", 1)
    delay = check_int(delay, "delay", 1)
    theiler = check_int(theiler, "theiler", 0)
    rtol, atol = check_positive(rtol, "rtol"), check_positive(atol, "atol")
    n = x.shape[0] - max_dim * delay
    if n < 10:
        raise ValueError(f"`x` is too short for max_dim={max_dim}, delay={delay}.")
    queries = _reference_points(n, n_ref, rng)
    r_a = float(np.std(x))
    frac, tested = [], []
    for m in range(1, max_dim + 1):
        pts = embed(x, m, delay)[:n]
        j, r = _nearest(pts, theiler, metric, queries)
        ok = (j >= 0) & (r > 0)
        extra = np.abs(x[queries[ok] + m * delay] - x[j[ok] + m * delay])
        false = (extra / r[ok] > rtol) | (np.sqrt(r[ok] ** 2 + extra ** 2) / r_a > atol)
        frac.append(false.mean() if false.size else np.nan)
        tested.append(int(ok.sum()))
    return FNNCurve(np.arange(1, max_dim + 1), np.array(frac), np.array(tested))


def dimension_from_fnn(curve: FNNCurve, threshold: float = FNN_THRESHOLD) -> int:
    """Smallest m whose FNN fraction is below ``threshold`` (default 10 %)."""
    below = np.nonzero(curve.fraction < threshold)[0]
    if below.size == 0:
        raise ValueError(f"the FNN fraction never falls below {threshold}: raise `max_dim`.")
    return int(curve.dims[below[0]])


def choose_dimension(curve: FNNCurve, threshold: float = FNN_THRESHOLD) -> tuple[int, str]:
    """Embedding dimension from an FNN curve that may never reach the threshold.

    Rule: the smallest m whose fraction is below ``threshold``
    (:func:`dimension_from_fnn`, the paper's 10 % rule, Kennel et al. 1992).
    If none is (noise, too short a series, or ``max_dim`` too small), the
    smallest m at which the fraction is lowest: beyond it more coordinates
    no longer remove false neighbours, which is what the threshold stands for.

    Parameters
    ----------
    curve : FNNCurve
    threshold : float, default 0.10

    Returns
    -------
    (dim, reason) : tuple of int and str
        The dimension and one sentence saying which rule chose it.

    References
    ----------
    M.B. Kennel, R. Brown, H.D.I. Abarbanel, Phys. Rev. A 45 (1992) 3403-3411,
    https://doi.org/10.1103/PhysRevA.45.3403
    """
    frac = np.asarray(curve.fraction, dtype=float)
    if not np.any(np.isfinite(frac)):
        raise ValueError("FNN found no neighbour pair at a non-zero distance.")
    try:
        m = dimension_from_fnn(curve, threshold)
        k = int(np.nonzero(curve.dims == m)[0][0])
        return m, f"FNN {100 * frac[k]:.1f} % < {100 * threshold:.0f} % at m = {m}"
    except ValueError:
        k = int(np.nanargmin(frac))
        m = int(curve.dims[k])
        return m, (f"FNN never fell below {100 * threshold:.0f} % (lowest {100 * frac[k]:.1f} % "
                   f"at m = {m} of 1..{int(curve.dims[-1])}): m = {m}, where it is lowest")


@dataclass(frozen=True)
class CaoCurve:
    """Cao's E1(d) and E2(d), d = dims (each from dimensions d and d + 1)."""

    dims: np.ndarray
    e1: np.ndarray
    e2: np.ndarray


def cao(x, *, max_dim: int, delay: int, theiler: int = 0, n_ref: int | None = None,
        rng: np.random.Generator | None = None) -> CaoCurve:
    """Cao's (1997) averaged false-neighbour statistics E1 and E2, d = 1..max_dim.

    With the maximum norm and ``n(i, d)`` the nearest neighbour of ``y_i(d)``,
    ``a(i, d) = ||y_i(d+1) - y_n(d+1)|| / ||y_i(d) - y_n(d)||``,
    ``E(d) = <a(i, d)>``, ``E1(d) = E(d+1)/E(d)``;
    ``E*(d) = <|x_{i+d tau} - x_{n+d tau}|>``, ``E2(d) = E*(d+1)/E*(d)``.
    E1 stops changing (near 1) beyond the minimal embedding dimension; E2 stays
    near 1 for all d for random data and departs from 1 for deterministic data.

    Parameters
    ----------
    x : array_like, shape (n_samples,)
    max_dim : int
        Largest d, >= 1 (dimensions up to max_dim + 2 are embedded).
    delay, theiler, n_ref, rng
        As in :func:`fnn`.

    Returns
    -------
    CaoCurve

    Choosing parameters
    -------------------
    The dimension is where E1 saturates (:func:`dimension_from_cao`); it needs
    no threshold on distances, only on the flattening of E1.

    References
    ----------
    L. Cao, Practical method for determining the minimum embedding dimension
    of a scalar time series, Physica D 110 (1997) 43-50,
    https://doi.org/10.1016/S0167-2789(97)00118-8
    """
    x = as_series(x)
    max_dim = check_int(max_dim, "max_dim", 1)
    delay = check_int(delay, "delay", 1)
    theiler = check_int(theiler, "theiler", 0)
    n = x.shape[0] - (max_dim + 1) * delay
    if n < 10:
        raise ValueError(f"`x` is too short for max_dim={max_dim}, delay={delay}.")
    queries = _reference_points(n, n_ref, rng)
    e, estar = [], []
    for d in range(1, max_dim + 2):
        pts = embed(x, d, delay)[:n]
        j, r = _nearest(pts, theiler, Metric.MAX, queries)
        ok = (j >= 0) & (r > 0)
        extra = np.abs(x[queries[ok] + d * delay] - x[j[ok] + d * delay])
        e.append(np.mean(np.maximum(r[ok], extra) / r[ok]))
        estar.append(np.mean(extra))
    e, estar = np.array(e), np.array(estar)
    with np.errstate(divide="ignore", invalid="ignore"):
        return CaoCurve(np.arange(1, max_dim + 1), e[1:] / e[:-1], estar[1:] / estar[:-1])


def dimension_from_cao(curve: CaoCurve, tol: float = 0.1) -> int:
    """Smallest d with ``E1(d) >= (1 - tol) * max(E1)``: where E1 has saturated."""
    e1 = curve.e1
    hit = np.nonzero(e1 >= (1.0 - tol) * np.nanmax(e1))[0]
    return int(curve.dims[hit[0]])
