"""Box-assisted neighbour search with a Theiler window (numba kernels).

Points are sorted into a grid of boxes over two coordinates (one for dim 1),
as in the box-assisted search of TISEAN (Schreiber 1995). A nearest-neighbour
query visits rings of boxes around the query's box until the best distance
found is no larger than the ring's lower bound, so the result is exact for the
Euclidean and the maximum norm alike (both dominate any single coordinate
difference). Pairs with ``|i - j| < max(theiler, 1)`` are never neighbours.
Distances are on the raw scale of :mod:`._metrics` (``metric`` code 0
squared Euclidean, 1 maximum norm), computed a box at a time.

The grid holds only an index array in box order (4 bytes per point) and the box
offsets; the points are read in place, so a delay embedding passed as a strided
view of the scalar series (:func:`~harness.analysis.embedding.embed`) costs no
copy at all: memory is O(n) integers whatever the dimension.

References
----------
T. Schreiber, Efficient neighbor searching in nonlinear time series analysis,
Int. J. Bifurcation Chaos 5 (1995) 349-358, https://doi.org/10.1142/S0218127495000296
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ._metrics import fill_gathered

MAX_BOXES_PER_AXIS = 2048
POINTS_PER_BOX = 4.0
N_CHUNKS = 64


@dataclass(frozen=True)
class Grid:
    """Boxes over two columns of ``points[:n]`` (see module docstring)."""

    order: np.ndarray          # (n,) int32 point indices sorted by box key (ascending in a box)
    starts: np.ndarray         # (n_boxes + 1,) offsets into ``order``
    geometry: np.ndarray       # [lo0, lo1, cell0, cell1]
    shape: np.ndarray          # [n0, n1, axis0, axis1] (int64)

    @property
    def arrays(self) -> tuple:
        """The arrays the kernels take, in their order."""
        return (self.order, self.starts, self.geometry, self.shape)


def build_grid(points: np.ndarray, n: int, min_cell: float = 0.0) -> Grid:
    """Sort ``points[:n]`` into boxes, each at least ``min_cell`` wide."""
    if n >= 2 ** 31:
        raise ValueError(f"the box grid indexes points with 32 bits: {n} points are too many.")
    dim = points.shape[1]
    axes = (0, dim - 1) if dim > 1 else (0, 0)
    sub = points[:n]
    lo = np.array([sub[:, axes[0]].min(), sub[:, axes[1]].min()])
    span = np.array([sub[:, axes[0]].max(), sub[:, axes[1]].max()]) - lo
    span = np.where(span > 0, span, 1.0)
    if dim > 1:
        nb = int(np.clip(np.sqrt(n / POINTS_PER_BOX), 1, MAX_BOXES_PER_AXIS))
        want = [nb, nb]
    else:
        want = [int(np.clip(n / POINTS_PER_BOX, 1, MAX_BOXES_PER_AXIS ** 2)), 1]
    cells, counts = [], []
    for a in range(2):
        if a == 1 and dim == 1:
            cells.append(np.inf)
            counts.append(1)
            continue
        cell = max(span[a] / want[a], min_cell) * (1 + 1e-12)
        cells.append(cell)
        counts.append(int(span[a] // cell) + 1)
    geometry = np.array([lo[0], lo[1], cells[0], cells[1]])
    shape = np.array([counts[0], counts[1], axes[0], axes[1]], dtype=np.int64)
    order, starts = _sort_into_boxes(sub, geometry, shape)
    return Grid(order, starts, geometry, shape)


@njit(cache=True)
def _box_of(p, i, geometry, shape):
    i0 = int((p[i, shape[2]] - geometry[0]) / geometry[2])
    i1 = 0 if shape[1] == 1 else int((p[i, shape[3]] - geometry[1]) / geometry[3])
    return min(max(i0, 0), shape[0] - 1), min(max(i1, 0), shape[1] - 1)


@njit(cache=True)
def _box_key(points, i, geometry, shape):
    i0, i1 = _box_of(points, i, geometry, shape)
    return i0 * shape[1] + i1


@njit(cache=True)
def _sort_into_boxes(points, geometry, shape):
    """Counting sort of the points by box key: ``order`` ascending within a box (what a
    stable sort gives) and the box offsets ``starts``. O(n) time; besides ``order`` it
    holds a cursor per box, the key computed twice rather than stored."""
    n = points.shape[0]
    n_boxes = shape[0] * shape[1]
    starts = np.zeros(n_boxes + 1, dtype=np.int64)
    for i in range(n):
        starts[_box_key(points, i, geometry, shape) + 1] += 1
    for b in range(n_boxes):
        starts[b + 1] += starts[b]
    cursor = starts[:-1].copy()
    order = np.empty(n, dtype=np.int32)  # 4 bytes per point (n < 2**31)
    for i in range(n):
        k = _box_key(points, i, geometry, shape)
        order[cursor[k]] = i
        cursor[k] += 1
    return order, starts


@njit(cache=True)
def _nearest_one(points, i, grid, theiler, metric, buf):
    order, starts, geometry, shape = grid
    c0, c1 = _box_of(points, i, geometry, shape)
    w = max(theiler, 1)
    best, best_j = np.inf, -1
    cellmin = geometry[2] if shape[1] == 1 else min(geometry[2], geometry[3])
    for r in range(max(shape[0], shape[1]) + 1):
        for b0 in range(max(c0 - r, 0), min(c0 + r, shape[0] - 1) + 1):
            edge0 = abs(b0 - c0) == r
            for b1 in range(max(c1 - r, 0), min(c1 + r, shape[1] - 1) + 1):
                if not edge0 and abs(b1 - c1) != r:
                    continue
                key = b0 * shape[1] + b1
                t0, t1 = starts[key], starts[key + 1]
                fill_gathered(points, i, order, t0, t1, buf, metric)
                for t in range(t0, t1):
                    if buf[t - t0] < best and abs(i - order[t]) >= w:
                        best, best_j = buf[t - t0], order[t]
        bound = r * cellmin
        if best <= (bound if metric == 1 else bound * bound):
            break
    return best_j, best


@njit(parallel=True, cache=True)
def nearest_neighbours(points, queries, grid, theiler, metric):
    """Index and raw distance of each query's nearest admissible neighbour (-1, inf if none)."""
    nq = queries.shape[0]
    idx = np.empty(nq, dtype=np.int64)
    raw = np.empty(nq)
    big = _largest_box(grid[1])
    for c in prange(N_CHUNKS):
        buf = np.empty(big)
        for q in range(c, nq, N_CHUNKS):
            idx[q], raw[q] = _nearest_one(points, queries[q], grid, theiler, metric, buf)
    return idx, raw


@njit(cache=True)
def _largest_box(starts):
    big = 1
    for b in range(starts.shape[0] - 1):
        big = max(big, starts[b + 1] - starts[b])
    return big
