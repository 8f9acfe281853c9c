"""Divergence kernels of the Lyapunov estimators (numba), on a column view of the points.

The Rosenstein and Kantz curves follow many pairs of points ``(i, j)`` for
``horizon + 1`` steps and need ``||x_{i+k} - x_{j+k}||`` for k = 0..horizon.
Read as ``points[i + k, c]`` through a strided (n, dim) view, every step costs
``dim`` scattered loads and a branch on the metric. Here the points are seen as
*columns*: one contiguous 1-D array ``flat`` and an offset per coordinate with
``points[i, c] == flat[i + offsets[c]]`` (:func:`as_columns`). For a delay
embedding (:func:`~harness.analysis.embedding.embed`) ``flat`` is the scalar
series itself and ``offsets[c] = c * delay``: no copy. Any other layout is
copied once to column order (n x dim floats). The distance of a pair along its
whole horizon is then ``dim`` passes over contiguous runs of ``flat``
(vectorised by LLVM), summed (squared Euclidean) or maxed (maximum norm) into
one buffer, and the metric is tested once per pair, not once per step.

Neighbours come from a :class:`SlabGrid`: boxes over two coordinates, each
box sorted by a third (its values stored in box order), so the candidates of
a query are cut short by bisection (fixed radius, Kantz) or by the running
best distance (nearest neighbour, Rosenstein).

Rosenstein's mean of ``ln d`` over pairs is accumulated as a product: per
step the raw distances (squared for Euclidean) of up to :data:`PRODUCT_RUN`
pairs are multiplied, then the product's binary exponent is taken out
(``frexp``) and summed as an integer, so one ``log`` serves many pairs; values outside
``2**+-PRODUCT_EXP`` (which could overflow the product) take their own ``log``.
The result equals the sum of logs to round-off (one rounding per factor).

References
----------
T. Schreiber, Efficient neighbor searching in nonlinear time series analysis,
Int. J. Bifurcation Chaos 5 (1995) 349-358, https://doi.org/10.1142/S0218127495000296
(box-assisted search);
M.T. Rosenstein, J.J. Collins, C.J. De Luca, Physica D 65 (1993) 117-134,
https://doi.org/10.1016/0167-2789(93)90009-P;
H. Kantz, Phys. Lett. A 185 (1994) 77-87, https://doi.org/10.1016/0375-9601(94)90991-4
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

N_CHUNKS = 64
CELL_PER_EPS = 0.5  # box width of the slab grid [eps]
NN_POINTS_PER_BOX = 2.0  # nearest-neighbour grid: points per box of the bounding rectangle
MAX_CELLS_PER_AXIS = 1024
PRODUCT_RUN = 8          # pairs multiplied before the exponent is taken out
PRODUCT_EXP = 120        # |log2| bound of a factor: 8 x 120 < 1022, no overflow
LN2 = math.log(2.0)


def as_columns(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(flat, offsets)`` with ``points[i, c] == flat[i + offsets[c]]`` (read-only).

    A view whose rows advance by one element (a delay embedding) is seen in
    place; anything else is copied to column (Fortran) order.
    """
    n, dim = points.shape
    item = points.itemsize
    s0, s1 = points.strides
    if points.dtype == np.float64 and s0 == item and (dim == 1 or (s1 > 0 and s1 % item == 0)):
        step = s1 // item if dim > 1 else 0
        flat = np.lib.stride_tricks.as_strided(points, shape=(n + (dim - 1) * step,),
                                               strides=(item,), writeable=False)
    else:
        step = n
        flat = np.asfortranarray(points, dtype=np.float64).ravel(order="F")
        flat.setflags(write=False)
    return flat, np.arange(dim, dtype=np.int64) * step


@njit(cache=True, fastmath=True)
def _pair_run(flat, off, i, j, horizon, metric, out):
    """``out[k]`` = raw distance of points i + k and j + k, k = 0..horizon (codes of _metrics).

    Each coordinate is one pass over two contiguous slices of ``flat`` (slices
    rather than offset indices: LLVM then vectorises the loop).
    """
    h = horizon + 1
    a, b = flat[i + off[0]:i + off[0] + h], flat[j + off[0]:j + off[0] + h]
    if metric == 1:
        for k in range(h):
            out[k] = abs(a[k] - b[k])
        for c in range(1, off.shape[0]):
            a, b = flat[i + off[c]:i + off[c] + h], flat[j + off[c]:j + off[c] + h]
            for k in range(h):
                out[k] = max(out[k], abs(a[k] - b[k]))
    else:
        for k in range(h):
            e = a[k] - b[k]
            out[k] = e * e
        for c in range(1, off.shape[0]):
            a, b = flat[i + off[c]:i + off[c] + h], flat[j + off[c]:j + off[c] + h]
            for k in range(h):
                e = a[k] - b[k]
                out[k] += e * e


@njit(cache=True)
def _cell(flat, off, i, geometry, shape):
    i0 = int((flat[i + off[shape[2]]] - geometry[0]) / geometry[2])
    i1 = 0 if shape[1] == 1 else int((flat[i + off[shape[3]]] - geometry[1]) / geometry[3])
    return min(max(i0, 0), shape[0] - 1), min(max(i1, 0), shape[1] - 1)


@dataclass(frozen=True)
class SlabGrid:
    """Boxes over two coordinates, each box's points sorted by a third (the *slab* axis).

    The points ``flat[i + offsets]`` for ``i < n`` are sorted into a dense
    grid of boxes over coordinates 0 and dim - 1 (as :mod:`._neighbours`),
    boxes about ``eps / 2`` wide; inside a box they are in ascending order of
    coordinate 1, so the points of a box within ``eps`` of a query in that
    coordinate are one contiguous run, found by bisection. For dim >= 3 this
    cuts the candidates of a fixed-radius search from a prism through the
    whole attractor to a (5 eps/2)^2 x 2 eps block, about three times the
    eps-ball of a 3-D embedding. Only the slab coordinate is stored in box
    order (for the bisection and the early stop); the other coordinates of a
    candidate are read in place. Memory: 12 bytes per point (a 32-bit index
    and the slab value) plus 4 bytes per box: storing all three gridded
    coordinates (32 bytes per point) was no faster at 10^6 samples and put
    ``sbg analyze`` 16 MB above its 200 MB budget.
    """

    order: np.ndarray        # (n,) point indices in box order, by slab value inside a box
    coords: np.ndarray       # (n, 1) the slab coordinate ``axes[0]`` of those points
    starts: np.ndarray       # (n_boxes + 1,) offsets into ``order``
    geometry: np.ndarray     # [lo0, lo1, cell0, cell1]
    shape: np.ndarray        # [n0, n1, box axis 0, box axis 1] (int64)
    axes: np.ndarray         # the coordinate in ``coords``: the slab axis

    @property
    def arrays(self) -> tuple:
        return (self.order, self.coords, self.starts, self.geometry, self.shape, self.axes)


def slab_grid(flat: np.ndarray, off: np.ndarray, n: int, eps: float | None) -> SlabGrid:
    """Sort the first ``n`` points of the column view into a :class:`SlabGrid`.

    Boxes ``eps * CELL_PER_EPS`` wide for a search within radius ``eps``; with
    ``eps=None`` (nearest neighbours) about ``NN_POINTS_PER_BOX`` points per
    box of the bounding rectangle. At most ``MAX_CELLS_PER_AXIS`` boxes per axis.
    """
    dim = off.shape[0]
    box_axes = (0, dim - 1) if dim > 1 else (0, 0)
    stored = [0] if dim < 3 else [1]  # the slab coordinate only: 12 bytes per point
    geometry = np.zeros(4)
    counts = [1, 1]
    for a in range(2 if dim > 1 else 1):
        col = flat[off[box_axes[a]]:off[box_axes[a]] + n]
        lo, span = float(col.min()), float(col.max() - col.min())
        cap = MAX_CELLS_PER_AXIS if dim > 1 else MAX_CELLS_PER_AXIS ** 2
        if eps is None:
            want = (n / NN_POINTS_PER_BOX) ** (0.5 if dim > 1 else 1.0)
            width = span / max(want, 1.0)
        else:
            width = eps * CELL_PER_EPS
        cell = max(width, span / cap, np.finfo(float).tiny) * (1 + 1e-12)
        geometry[a], geometry[2 + a] = lo, cell
        counts[a] = int(span // cell) + 1
    if dim == 1:
        geometry[3] = np.inf
    shape = np.array([counts[0], counts[1], box_axes[0], box_axes[1]], dtype=np.int64)
    axes = np.array(stored, dtype=np.int64)
    order, coords, starts = _fill_slab_grid(flat, off, n, geometry, shape, axes)
    return SlabGrid(order, coords, starts, geometry, shape, axes)


@njit(cache=True)
def _shell_sort_rows(coords, order, t0, t1, row):
    """Sort rows t0..t1-1 of ``coords`` (and ``order`` with them) by column 0.

    Shell sort with Knuth's gaps 1, 4, 13, 40, ...: an insertion sort for the
    usual few points per box, O(s^1.5) for a crowded one (a periodic orbit, a
    cluster), in place.
    """
    h = 1
    while h < (t1 - t0) // 3:
        h = 3 * h + 1
    while h >= 1:
        for t in range(t0 + h, t1):
            if coords[t - h, 0] <= coords[t, 0]:
                continue
            row[:] = coords[t]
            o = order[t]
            u = t - h
            while u >= t0 and coords[u, 0] > row[0]:
                coords[u + h] = coords[u]
                order[u + h] = order[u]
                u -= h
            coords[u + h] = row
            order[u + h] = o
        h //= 3


@njit(cache=True)
def _fill_slab_grid(flat, off, n, geometry, shape, axes):
    """Counting sort of the points (and their stored coordinates) by box, then each
    box sorted by the slab coordinate."""
    n_boxes = shape[0] * shape[1]
    starts = np.zeros(n_boxes + 1, dtype=np.int32)  # offsets < n < 2**31
    for i in range(n):
        c0, c1 = _cell(flat, off, i, geometry, shape)
        starts[c0 * shape[1] + c1 + 1] += 1
    for b in range(n_boxes):
        starts[b + 1] += starts[b]
    fill = starts[:-1].copy()
    order = np.empty(n, dtype=np.int32)  # n < 2**31
    coords = np.empty((n, axes.shape[0]))
    for i in range(n):  # points read in sequence, scattered to their boxes
        c0, c1 = _cell(flat, off, i, geometry, shape)
        t = fill[c0 * shape[1] + c1]
        fill[c0 * shape[1] + c1] += 1
        order[t] = i
        for a in range(axes.shape[0]):
            coords[t, a] = flat[i + off[axes[a]]]
    row = np.empty(axes.shape[0])
    for b in range(n_boxes):
        _shell_sort_rows(coords, order, starts[b], starts[b + 1], row)
    return order, coords, starts


@njit(cache=True)
def _stored_raw(coords, t, here, metric):
    """Raw distance (max norm, or squared Euclidean) of row ``t`` of ``coords`` from ``here``
    over the stored coordinates: the first part of a candidate's distance."""
    d = 0.0
    for a in range(here.shape[0]):
        e = coords[t, a] - here[a]
        d = max(d, abs(e)) if metric == 1 else d + e * e
    return d


@njit(cache=True)
def _rest_axes(dim, axes):
    """The coordinates of a ``dim``-dimensional point not stored in the grid (``axes``)."""
    rest = np.ones(dim, dtype=np.bool_)
    for a in range(axes.shape[0]):
        rest[axes[a]] = False
    return np.nonzero(rest)[0]


@njit(cache=True)
def _add_rest(flat, off, i, j, rest_axes, metric, d):
    """Raw distance of points i and j: ``d`` over the stored coordinates completed with
    ``rest_axes``, read in place."""
    for a in rest_axes:
        e = flat[i + off[a]] - flat[j + off[a]]
        d = max(d, abs(e)) if metric == 1 else d + e * e
    return d


@njit(cache=True)
def _first_at_least(coords, t0, t1, v):
    """First t in [t0, t1) with coords[t, 0] >= v (t1 if none): bisection."""
    while t0 < t1:
        mid = (t0 + t1) // 2
        if coords[mid, 0] < v:
            t0 = mid + 1
        else:
            t1 = mid
    return t0


@njit(parallel=True, cache=True, fastmath=True)
def kantz_sums(flat, off, queries, grid, theiler, metric, eps, horizon):
    """Kantz (1994): sums over references of ``ln mean_j ||x_{i+k} - x_{j+k}||``.

    ``grid`` is a :class:`SlabGrid`'s arrays over the same points; the
    neighbours ``j`` of reference ``i`` are the gridded points within ``eps``
    with ``|i - j| >= max(theiler, 1)``, visited on the fly. Returns (sums,
    counts of references with a positive mean distance at step k, number of
    references with a neighbour); per-chunk accumulators of horizon + 1
    values, nothing per reference.
    """
    order, coords, starts, geometry, shape, axes = grid
    nq = queries.shape[0]
    dim, ns = off.shape[0], axes.shape[0]
    sums = np.zeros((N_CHUNKS, horizon + 1))
    counts = np.zeros((N_CHUNKS, horizon + 1), dtype=np.int64)
    found = np.zeros(N_CHUNKS, dtype=np.int64)
    raw_eps = eps if metric == 1 else eps * eps
    reach0 = int(np.ceil(eps / geometry[2]))
    reach1 = 0 if shape[1] == 1 else int(np.ceil(eps / geometry[3]))
    margin = eps * (1.0 + 1e-9)  # the slab is a pre-filter: the distance decides
    rest_axes = _rest_axes(dim, axes)
    w = max(theiler, 1)
    for c in prange(N_CHUNKS):
        acc = np.zeros(horizon + 1)
        run = np.empty(horizon + 1)
        here = np.empty(ns)
        for q in range(c, nq, N_CHUNKS):
            i = queries[q]
            acc[:] = 0.0
            n_nb = 0
            for a in range(ns):
                here[a] = flat[i + off[axes[a]]]
            y = here[0]
            c0, c1 = _cell(flat, off, i, geometry, shape)
            for b0 in range(max(c0 - reach0, 0), min(c0 + reach0, shape[0] - 1) + 1):
                for b1 in range(max(c1 - reach1, 0), min(c1 + reach1, shape[1] - 1) + 1):
                    key = b0 * shape[1] + b1
                    t1 = starts[key + 1]
                    t = _first_at_least(coords, starts[key], t1, y - margin)
                    while t < t1 and coords[t, 0] <= y + margin:
                        d = _stored_raw(coords, t, here, metric)
                        j = order[t]
                        t += 1
                        if d > raw_eps or abs(i - j) < w:
                            continue
                        d = _add_rest(flat, off, i, j, rest_axes, metric, d)
                        if d > raw_eps:
                            continue
                        n_nb += 1
                        _pair_run(flat, off, i, j, horizon, metric, run)
                        if metric == 1:
                            for k in range(horizon + 1):
                                acc[k] += run[k]
                        else:
                            for k in range(horizon + 1):
                                acc[k] += np.sqrt(run[k])
            if n_nb == 0:
                continue
            found[c] += 1
            for k in range(horizon + 1):
                if acc[k] > 0.0:
                    sums[c, k] += np.log(acc[k] / n_nb)
                    counts[c, k] += 1
    return sums.sum(axis=0), counts.sum(axis=0), found.sum()


@njit(cache=True)
def _scan_box(flat, off, i, here, coords, order, t0, t1, rest_axes, w, metric, best, best_j):
    """Best (raw distance, index) of the points of one box against the running best.

    From the query's slab value outwards in both directions, stopping where the
    slab coordinate alone is farther than the best; ties go to the lower index.
    """
    y = here[0]
    p = _first_at_least(coords, t0, t1, y)
    for direction in (1, -1):
        t = p if direction == 1 else p - 1
        while t0 <= t < t1:
            dy = abs(coords[t, 0] - y)
            if (dy if metric == 1 else dy * dy) > best:
                break
            d = _stored_raw(coords, t, here, metric)
            j = order[t]
            t += direction
            if d > best or abs(i - j) < w:
                continue
            d = _add_rest(flat, off, i, j, rest_axes, metric, d)
            if d < best or (d == best and j < best_j):
                best, best_j = d, j
    return best, best_j


@njit(parallel=True, cache=True)
def slab_nearest(flat, off, queries, grid, theiler, metric):
    """Nearest admissible neighbour of each query (index, raw distance; -1, inf if none).

    Rings of boxes around the query's box are visited until the best distance
    is no larger than the ring's lower bound (exact for both norms, as in
    :mod:`._neighbours`); inside a box the slab order limits the candidates
    (:func:`_scan_box`). Among equally near points the lowest index wins.
    """
    order, coords, starts, geometry, shape, axes = grid
    nq = queries.shape[0]
    dim, ns = off.shape[0], axes.shape[0]
    rest_axes = _rest_axes(dim, axes)
    w = max(theiler, 1)
    cellmin = geometry[2] if shape[1] == 1 else min(geometry[2], geometry[3])
    idx = np.empty(nq, dtype=np.int64)
    raw = np.empty(nq)
    for c in prange(N_CHUNKS):
        here = np.empty(ns)
        for q in range(c, nq, N_CHUNKS):
            i = queries[q]
            for a in range(ns):
                here[a] = flat[i + off[axes[a]]]
            c0, c1 = _cell(flat, off, i, geometry, shape)
            best, best_j = np.inf, -1
            for r in range(max(shape[0], shape[1]) + 1):
                for b0 in range(max(c0 - r, 0), min(c0 + r, shape[0] - 1) + 1):
                    edge0 = abs(b0 - c0) == r
                    for b1 in range(max(c1 - r, 0), min(c1 + r, shape[1] - 1) + 1):
                        if not edge0 and abs(b1 - c1) != r:
                            continue
                        key = b0 * shape[1] + b1
                        best, best_j = _scan_box(flat, off, i, here, coords, order, starts[key],
                                                 starts[key + 1], rest_axes, w, metric, best,
                                                 best_j)
                bound = r * cellmin
                if best < (bound if metric == 1 else bound * bound):
                    break
            idx[q], raw[q] = best_j, best
    return idx, raw


@njit(parallel=True, cache=True, fastmath=True)
def rosenstein_sums(flat, off, queries, partners, metric, horizon):
    """Rosenstein (1993): sum and count of ``ln ||x_{i+k} - x_{j+k}||`` over the pairs.

    Pairs with ``partners[q] < 0`` are skipped, zero distances not counted.
    The logs are accumulated as products with separate binary exponents (see
    the module docstring).
    """
    sums = np.zeros((N_CHUNKS, horizon + 1))
    counts = np.zeros((N_CHUNKS, horizon + 1), dtype=np.int64)
    half = 1.0 if metric == 1 else 0.5
    lo, hi = 2.0 ** -PRODUCT_EXP, 2.0 ** PRODUCT_EXP
    nq = queries.shape[0]
    for c in prange(N_CHUNKS):
        run = np.empty(horizon + 1)
        prod = np.ones(horizon + 1)
        expo = np.zeros(horizon + 1, dtype=np.int64)
        direct = np.zeros(horizon + 1)
        cnt = np.zeros(horizon + 1, dtype=np.int64)
        pending = 0
        for q in range(c, nq, N_CHUNKS):
            i, j = queries[q], partners[q]
            if j < 0:
                continue
            _pair_run(flat, off, i, j, horizon, metric, run)
            for k in range(horizon + 1):
                d = run[k]
                if d >= lo and d <= hi:
                    prod[k] *= d
                    cnt[k] += 1
                elif d > 0.0:
                    direct[k] += np.log(d)
                    cnt[k] += 1
            pending += 1
            if pending == PRODUCT_RUN:
                pending = 0
                for k in range(horizon + 1):
                    m, e = math.frexp(prod[k])
                    prod[k] = m
                    expo[k] += e
        for k in range(horizon + 1):
            sums[c, k] = half * (np.log(prod[k]) + expo[k] * LN2 + direct[k])
            counts[c, k] = cnt[k]
    return sums.sum(axis=0), counts.sum(axis=0)
