"""Pair-distance histograms for correlation sums, every embedding dimension in one pass.

A pair of delay vectors is compared coordinate by coordinate, and the distance
after k coordinates is the distance in embedding dimension k: the maximum norm
(and the squared Euclidean sum) never decreases with k, so one walk along the
coordinates bins the pair for every dimension ``m_lo..m_hi`` at once and stops
at the first coordinate that takes it beyond the largest radius (the scheme of
TISEAN's ``d2``, Hegger, Kantz & Schreiber 1999). Candidates come from a
hashed grid of boxes over two coordinates (one for m = 1), each box half the
largest radius wide, so a query visits 5 x 5 boxes (5 on one axis); box indices
are wrapped into a table of about one slot per member (at most 2^20), so the
grid's cost does not depend on the extent of the data or the box size, and it
holds only the members given to it, in slot order.

Two ways to pick pairs: every member against the queries (``rank`` None), or,
for a growing random subset, only partners inserted earlier (``rank[j] <
rank[i]``), which counts each unordered pair of the subset once.

References
----------
T. Schreiber, Efficient neighbor searching in nonlinear time series analysis,
Int. J. Bifurcation Chaos 5 (1995) 349-358, https://doi.org/10.1142/S0218127495000296
R. Hegger, H. Kantz, T. Schreiber, Practical implementation of nonlinear time
series methods: The TISEAN package, Chaos 9 (1999) 413-435, https://doi.org/10.1063/1.166424
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

N_CHUNKS = 64
MAX_BITS = 10  # at most 1024 x 1024 slots (2^20 on one axis)
MIN_BITS = 3   # at least 8 slots per axis, more than the 5 boxes a query visits
REACH = 2      # boxes either side: a box is half the largest radius wide


def table_bits(n_members: int) -> int:
    """Bits per axis of the slot table: about one slot per member, 2^(2 bits) slots."""
    return int(np.clip(np.ceil(np.log2(max(n_members, 1)) / 2), MIN_BITS, MAX_BITS))


@njit(cache=True)
def _slot(points, i, a0, a1, inv_cell, bits, u, v):
    k0 = np.int64(np.floor(points[i, a0] * inv_cell)) + u
    if a1 < 0:
        return k0 & ((np.int64(1) << (2 * bits)) - 1)
    k1 = np.int64(np.floor(points[i, a1] * inv_cell)) + v
    mask = (np.int64(1) << bits) - 1
    return ((k0 & mask) << bits) | (k1 & mask)


@njit(cache=True)
def hash_grid(points, members, a0, a1, inv_cell, bits):
    """(order, starts): ``members`` sorted by slot (a counting sort); slot s holds
    ``order[starts[s]:starts[s + 1]]``."""
    n = members.shape[0]
    n_slots = np.int64(1) << (2 * bits)
    keys = np.empty(n, dtype=np.int64)
    starts = np.zeros(n_slots + 1, dtype=np.int64)
    for t in range(n):
        keys[t] = _slot(points, members[t], a0, a1, inv_cell, bits, 0, 0)
        starts[keys[t] + 1] += 1
    for s in range(n_slots):
        starts[s + 1] += starts[s]
    fill = starts[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for t in range(n):
        order[fill[keys[t]]] = members[t]
        fill[keys[t]] += 1
    return order, starts


@njit(cache=True)
def _bin(d, half, log_r0, dlog, n_bins):
    if d <= 0.0:
        return 0
    b = int(np.floor((half * np.log(d) - log_r0) / dlog)) + 1
    return min(max(b, 0), n_bins)


@njit(parallel=True, cache=True)
def pair_histograms(points, m_lo, m_hi, queries, rank, order, starts, a0, a1, inv_cell, bits,
                    theiler, metric, log_r0, dlog, n_bins):
    """Histograms of admissible pair distances from each query, for m = m_lo..m_hi.

    Row m - m_lo, bin 0 holds d < exp(log_r0); bin b >= 1 holds ln d in
    [log_r0 + (b-1) dlog, log_r0 + b dlog); d >= exp(log_r0 + n_bins dlog) is
    dropped. Pairs with |i - j| < max(theiler, 1) never count; with ``rank``
    (length > 0) only partners of lower rank count. Returns (hist of shape
    (m_hi - m_lo + 1, n_bins + 1), the number of (query, earlier point) pairs
    inside the Theiler window, for the normalisation).
    """
    nd = m_hi - m_lo + 1
    hist = np.zeros((N_CHUNKS, nd, n_bins + 1), dtype=np.int64)
    close = np.zeros(N_CHUNKS, dtype=np.int64)
    raw_top = np.exp(log_r0 + n_bins * dlog)
    if metric == 0:
        raw_top = raw_top * raw_top
    half = 1.0 if metric == 1 else 0.5
    w = max(theiler, 1)
    use_rank = rank.shape[0] > 0
    n = points.shape[0]
    r1 = 0 if a1 < 0 else REACH
    nq = queries.shape[0]
    for c in prange(N_CHUNKS):
        for q in range(c, nq, N_CHUNKS):
            i = queries[q]
            ri = rank[i] if use_rank else 0
            if use_rank:
                for j in range(max(i - w + 1, 0), min(i + w, n)):
                    if j != i and rank[j] < ri:
                        close[c] += 1
            for u in range(-REACH, REACH + 1):
                for v in range(-r1, r1 + 1):
                    s = _slot(points, i, a0, a1, inv_cell, bits, u, v)
                    for t in range(starts[s], starts[s + 1]):
                        j = order[t]
                        if abs(i - j) < w or (use_rank and rank[j] >= ri):
                            continue
                        d = 0.0
                        b = -1
                        for k in range(m_hi):
                            dx = points[i, k] - points[j, k]
                            if metric == 1:
                                dx = abs(dx)
                                if dx > d:
                                    d = dx
                                    b = -1
                            else:
                                d += dx * dx
                                b = -1
                            if d >= raw_top:
                                break
                            if k + 1 >= m_lo:
                                if b < 0:
                                    b = _bin(d, half, log_r0, dlog, n_bins)
                                hist[c, k + 1 - m_lo, b] += 1
    return hist.sum(axis=0), close.sum()
