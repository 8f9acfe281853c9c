"""Box-assisted neighbour search with a Theiler window (numba kernels).

Points are sorted into a grid of boxes over two coordinates (one for dim 1),
as in the box-assisted search of TISEAN (Schreiber 1995). A nearest-neighbour
query visits rings of boxes around the query's box until the best distance
found is no larger than the ring's lower bound, so the result is exact for the
Euclidean and the maximum norm alike (both dominate any single coordinate
difference). Pairs with ``|i - j| < max(theiler, 1)`` are never neighbours.

References
----------
T. Schreiber, Efficient neighbor searching in nonlinear time series analysis,
Int. J. Bifurcation Chaos 5 (1995) 349-358, https://doi.org/10.1142/S0218127495000296
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

MAX_BOXES_PER_AXIS = 2048
POINTS_PER_BOX = 4.0


@dataclass(frozen=True)
class Grid:
    """Boxes over columns ``axes`` of ``points[:n]`` (see module docstring)."""

    order: np.ndarray    # (n,) point indices sorted by box key
    sorted_points: np.ndarray  # (n, dim) = points[order], contiguous per box
    starts: np.ndarray   # (n_boxes + 1,) offsets into ``order``
    geometry: np.ndarray  # [lo0, lo1, cell0, cell1]
    shape: np.ndarray    # [n0, n1, axis0, axis1] (int64)

    @property
    def arrays(self) -> tuple:
        """The arrays the kernels take, in their order."""
        return (self.order, self.sorted_points, self.starts, self.geometry, self.shape)


def build_grid(points: np.ndarray, n: int, min_cell: float = 0.0) -> Grid:
    """Sort ``points[:n]`` into boxes; each box at least ``min_cell`` wide."""
    dim = points.shape[1]
    axes = (0, dim - 1) if dim > 1 else (0, 0)
    sub = points[:n]
    lo = np.array([sub[:, axes[0]].min(), sub[:, axes[1]].min()])
    span = np.array([sub[:, axes[0]].max(), sub[:, axes[1]].max()]) - lo
    span = np.where(span > 0, span, 1.0)
    if dim > 1:
        nb = int(np.clip(np.sqrt(n / POINTS_PER_BOX), 1, MAX_BOXES_PER_AXIS))
        counts = [nb, nb]
    else:
        counts = [int(np.clip(n / POINTS_PER_BOX, 1, MAX_BOXES_PER_AXIS ** 2)), 1]
    cells = []
    for a in range(2):
        cell = max(span[a] / counts[a], min_cell) * (1 + 1e-12)
        counts[a] = int(span[a] // cell) + 1 if a == 0 or dim > 1 else 1
        cells.append(cell if a == 0 or dim > 1 else np.inf)
    geometry = np.array([lo[0], lo[1], cells[0], cells[1]])
    shape = np.array([counts[0], counts[1], axes[0], axes[1]], dtype=np.int64)
    order, starts = _sort_into_boxes(sub, geometry, shape)
    return Grid(order, np.ascontiguousarray(sub[order]), starts, geometry, shape)


@njit(cache=True)
def _box_of(p, geometry, shape):
    i0 = int((p[shape[2]] - geometry[0]) / geometry[2])
    i1 = 0 if shape[1] == 1 else int((p[shape[3]] - geometry[1]) / geometry[3])
    i0 = min(max(i0, 0), shape[0] - 1)
    i1 = min(max(i1, 0), shape[1] - 1)
    return i0, i1


@njit(cache=True)
def _sort_into_boxes(points, geometry, shape):
    n = points.shape[0]
    keys = np.empty(n, dtype=np.int64)
    for i in range(n):
        i0, i1 = _box_of(points[i], geometry, shape)
        keys[i] = i0 * shape[1] + i1
    order = np.argsort(keys, kind="mergesort").astype(np.int64)
    starts = np.zeros(shape[0] * shape[1] + 1, dtype=np.int64)
    for i in range(n):
        starts[keys[i] + 1] += 1
    for b in range(shape[0] * shape[1]):
        starts[b + 1] += starts[b]
    return order, starts


@njit(cache=True)
def distance(a, b, metric):
    """Euclidean (metric 0) or maximum-norm (metric 1) distance."""
    if metric == 1:
        d = 0.0
        for k in range(a.shape[0]):
            v = abs(a[k] - b[k])
            if v > d:
                d = v
        return d
    s = 0.0
    for k in range(a.shape[0]):
        v = a[k] - b[k]
        s += v * v
    return np.sqrt(s)


@njit(cache=True)
def bounded_distance(a, b, metric, bound):
    """Distance as :func:`distance`, or ``inf`` as soon as it must exceed ``bound``."""
    if metric == 1:
        d = 0.0
        for k in range(a.shape[0]):
            v = abs(a[k] - b[k])
            if v > bound:
                return np.inf
            if v > d:
                d = v
        return d
    s = 0.0
    b2 = bound * bound
    for k in range(a.shape[0]):
        v = a[k] - b[k]
        s += v * v
        if s > b2:
            return np.inf
    return np.sqrt(s)


@njit(cache=True)
def _nearest_one(points, i, order, sp, starts, geometry, shape, theiler, metric):
    c0, c1 = _box_of(points[i], geometry, shape)
    w = max(theiler, 1)
    best, best_j = np.inf, -1
    cellmin = geometry[2] if shape[1] == 1 else min(geometry[2], geometry[3])
    r_max = max(shape[0], shape[1])
    for r in range(r_max + 1):
        for b0 in range(max(c0 - r, 0), min(c0 + r, shape[0] - 1) + 1):
            edge0 = abs(b0 - c0) == r
            for b1 in range(max(c1 - r, 0), min(c1 + r, shape[1] - 1) + 1):
                if not edge0 and abs(b1 - c1) != r:
                    continue
                key = b0 * shape[1] + b1
                for t in range(starts[key], starts[key + 1]):
                    j = order[t]
                    if abs(i - j) < w:
                        continue
                    d = bounded_distance(points[i], sp[t], metric, best)
                    if d < best:
                        best, best_j = d, j
        if best <= r * cellmin:
            break
    return best_j, best


@njit(parallel=True, cache=True)
def nearest_neighbours(points, queries, grid_arrays, theiler, metric):
    """Index and distance of each query's nearest admissible neighbour (-1, inf if none)."""
    order, sp, starts, geometry, shape = grid_arrays
    nq = queries.shape[0]
    idx = np.empty(nq, dtype=np.int64)
    dist = np.empty(nq)
    for q in prange(nq):
        idx[q], dist[q] = _nearest_one(points, queries[q], order, sp, starts, geometry,
                                       shape, theiler, metric)
    return idx, dist


@njit(parallel=True, cache=True)
def pair_distance_histogram(points, queries, grid_arrays, theiler, metric, log_r0, dlog,
                            n_bins):
    """Histogram of admissible pair distances from each query to all gridded points.

    Bin 0 holds d < exp(log_r0); bin b >= 1 holds log d in
    [log_r0 + (b-1) dlog, log_r0 + b dlog); distances beyond the last edge are
    dropped. Returns counts of shape (n_bins + 1,).
    """
    order, sp, starts, geometry, shape = grid_arrays
    n_chunks = 64
    hist = np.zeros((n_chunks, n_bins + 1), dtype=np.int64)
    r_top = np.exp(log_r0 + n_bins * dlog)
    reach0 = int(np.ceil(r_top / geometry[2]))
    reach1 = 0 if shape[1] == 1 else int(np.ceil(r_top / geometry[3]))
    w = max(theiler, 1)
    nq = queries.shape[0]
    for c in prange(n_chunks):
        for q in range(c, nq, n_chunks):
            i = queries[q]
            c0, c1 = _box_of(points[i], geometry, shape)
            for b0 in range(max(c0 - reach0, 0), min(c0 + reach0, shape[0] - 1) + 1):
                for b1 in range(max(c1 - reach1, 0), min(c1 + reach1, shape[1] - 1) + 1):
                    key = b0 * shape[1] + b1
                    for t in range(starts[key], starts[key + 1]):
                        j = order[t]
                        if abs(i - j) < w:
                            continue
                        d = bounded_distance(points[i], sp[t], metric, r_top)
                        if d >= r_top:
                            continue
                        if d <= 0.0:
                            hist[c, 0] += 1
                            continue
                        b = int(np.floor((np.log(d) - log_r0) / dlog)) + 1
                        if b < 0:
                            b = 0
                        if b <= n_bins:
                            hist[c, min(b, n_bins)] += 1
    return hist.sum(axis=0)


@njit(parallel=True, cache=True)
def neighbours_divergence(points, queries, grid_arrays, theiler, metric, eps, horizon):
    """Kantz (1994) per-reference curves: ln mean_j ||x_{i+k} - x_{j+k}||.

    Neighbours j of reference i are the gridded points within ``eps``. Returns
    (curves (n_queries, horizon+1), n_neighbours (n_queries,)); rows of
    references without neighbours are NaN.
    """
    order, sp, starts, geometry, shape = grid_arrays
    nq = queries.shape[0]
    curves = np.full((nq, horizon + 1), np.nan)
    counts = np.zeros(nq, dtype=np.int64)
    reach0 = int(np.ceil(eps / geometry[2]))
    reach1 = 0 if shape[1] == 1 else int(np.ceil(eps / geometry[3]))
    w = max(theiler, 1)
    for q in prange(nq):
        i = queries[q]
        acc = np.zeros(horizon + 1)
        c0, c1 = _box_of(points[i], geometry, shape)
        for b0 in range(max(c0 - reach0, 0), min(c0 + reach0, shape[0] - 1) + 1):
            for b1 in range(max(c1 - reach1, 0), min(c1 + reach1, shape[1] - 1) + 1):
                key = b0 * shape[1] + b1
                for t in range(starts[key], starts[key + 1]):
                    j = order[t]
                    if abs(i - j) < w or bounded_distance(points[i], sp[t], metric, eps) > eps:
                        continue
                    counts[q] += 1
                    for k in range(horizon + 1):
                        acc[k] += distance(points[i + k], points[j + k], metric)
        if counts[q] > 0:
            for k in range(horizon + 1):
                curves[q, k] = np.log(acc[k] / counts[q]) if acc[k] > 0 else np.nan
    return curves, counts


@njit(parallel=True, cache=True)
def pair_divergence(points, queries, partners, metric, horizon):
    """Rosenstein (1993) curves: sum and count of ln ||x_{i+k} - x_{j+k}|| over pairs."""
    n_chunks = 64
    sums = np.zeros((n_chunks, horizon + 1))
    counts = np.zeros((n_chunks, horizon + 1), dtype=np.int64)
    nq = queries.shape[0]
    for c in prange(n_chunks):
        for q in range(c, nq, n_chunks):
            i, j = queries[q], partners[q]
            if j < 0:
                continue
            for k in range(horizon + 1):
                d = distance(points[i + k], points[j + k], metric)
                if d > 0.0:
                    sums[c, k] += np.log(d)
                    counts[c, k] += 1
    return sums.sum(axis=0), counts.sum(axis=0)
