"""Streaming recurrence kernels: no N x N matrix is ever stored.

Each kernel sweeps the upper triangle ``j >= i + max(theiler, 1)`` row by row,
computing each distance once and keeping O(N) state: the current run length
on every diagonal and in every column. By symmetry, vertical lines in the
lower triangle of column ``i`` are the horizontal runs of row ``i``.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._metrics import fill_raw, raw_pair

N_CHUNKS = 64


@njit(cache=True)
def line_histograms(x, thr, theiler, metric):
    """Diagonal and vertical line-length histograms of the recurrence plot.

    ``R_ij = 1`` iff ``raw distance(x_i, x_j) <= thr`` (see ``_metrics``)
    and ``|i - j| >= theiler``; with
    ``theiler == 0`` the line of identity is recurrent (it joins vertical lines)
    but is never counted as a diagonal line.

    Returns (diag (N+1,), vert (N+1,), upper_per_offset (N,)): ``diag[l]`` and
    ``vert[l]`` count lines of length ``l`` in the full matrix;
    ``upper_per_offset[k]`` counts recurrences on the upper diagonal ``j-i=k``.
    """
    n = x.shape[0]
    kmin = max(theiler, 1)
    dhist = np.zeros(n + 1, dtype=np.int64)
    vhist = np.zeros(n + 1, dtype=np.int64)
    per_k = np.zeros(n, dtype=np.int64)
    diag = np.zeros(n, dtype=np.int64)
    col = np.zeros(n, dtype=np.int64)
    row = np.empty(n)
    for i in range(n):
        fill_raw(x, i, x, i + kmin, n, row, metric)
        if theiler == 0:
            h = col[i] + 1  # column i's upper run continues through R_ii
            col[i] = 0
        else:
            h = 0
            c = i + theiler - 1  # column whose upper part ended at row i - 1
            if c < n and col[c] > 0:
                vhist[col[c]] += 1
                col[c] = 0
        for j in range(i + kmin, n):
            k = j - i
            if row[j - i - kmin] <= thr:
                diag[k] += 1
                col[j] += 1
                h += 1
                per_k[k] += 1
            else:
                if diag[k] > 0:
                    dhist[diag[k]] += 2
                    diag[k] = 0
                if col[j] > 0:
                    vhist[col[j]] += 1
                    col[j] = 0
                if h > 0:
                    vhist[h] += 1
                    h = 0
        if h > 0:
            vhist[h] += 1
        k_end = n - 1 - i
        if k_end >= kmin and diag[k_end] > 0:
            dhist[diag[k_end]] += 2
            diag[k_end] = 0
    for j in range(n):
        if col[j] > 0:
            vhist[col[j]] += 1
    return dhist, vhist, per_k


@njit(parallel=True, cache=True)
def distance_histogram(x, theiler, metric, lo, hi, n_bins, n_chunks):
    """Per-chunk counts of upper-triangle raw distances: [:, 0] below ``lo``,
    [:, 1 + b] in bin b of ``n_bins`` equal bins of [lo, hi). Chunk c holds rows
    ``c, c + n_chunks, ...``."""
    n = x.shape[0]
    kmin = max(theiler, 1)
    hist = np.zeros((n_chunks, n_bins + 1), dtype=np.int64)
    scale = n_bins / (hi - lo)
    for c in prange(n_chunks):
        row = np.empty(n)
        for i in range(c, n, n_chunks):
            fill_raw(x, i, x, i + kmin, n, row, metric)
            for j in range(i + kmin, n):
                d = row[j - i - kmin]
                if d < lo:
                    hist[c, 0] += 1
                elif d < hi:
                    hist[c, 1 + min(int((d - lo) * scale), n_bins - 1)] += 1
    return hist


@njit(parallel=True, cache=True)
def distances_in_bin(x, theiler, metric, lo, hi, n_bins, b, per):
    """Raw distances that :func:`distance_histogram` put in bin ``b``.

    ``per[c]`` is that bin's count in chunk c; the bin test is the same
    arithmetic, so the counts match exactly.
    """
    n = x.shape[0]
    kmin = max(theiler, 1)
    n_chunks = per.shape[0]
    scale = n_bins / (hi - lo)
    offs = np.zeros(n_chunks + 1, dtype=np.int64)
    for c in range(n_chunks):
        offs[c + 1] = offs[c] + per[c]
    out = np.empty(offs[n_chunks])
    for c in prange(n_chunks):
        p = offs[c]
        row = np.empty(n)
        for i in range(c, n, n_chunks):
            fill_raw(x, i, x, i + kmin, n, row, metric)
            for j in range(i + kmin, n):
                d = row[j - i - kmin]
                if lo <= d < hi and min(int((d - lo) * scale), n_bins - 1) == b:
                    if p < offs[c + 1]:
                        out[p] = d
                    p += 1
    return out


@njit(cache=True)
def sample_distances(x, idx, kmin, metric):
    """Raw distances of all pairs of ``x[idx]`` whose indices differ by >= kmin."""
    m = idx.shape[0]
    out = np.empty(m * (m - 1) // 2)
    p = 0
    for a in range(m):
        for b in range(a + 1, m):
            if idx[b] - idx[a] >= kmin:
                out[p] = raw_pair(x, idx[a], x, idx[b], metric)
                p += 1
    return out[:p]


@njit(parallel=True, cache=True)
def density_image(x, thr, theiler, metric, size):
    """Fraction of recurrent entries in each of ``size x size`` blocks of the RP.

    Block (a, b) covers rows ``a n / size .. (a+1) n / size``; excluded
    (Theiler) entries count neither as recurrent nor in the block's area.
    """
    n = x.shape[0]
    kmin = max(theiler, 1)
    rec = np.zeros((size, size))
    area = np.zeros((size, size))
    for a in prange(size):
        i0 = a * n // size
        i1 = (a + 1) * n // size
        row = np.empty(n)
        for i in range(i0, i1):
            fill_raw(x, i, x, i + kmin, n, row, metric)
            for j in range(i + kmin, n):
                b = j * size // n
                area[a, b] += 1.0
                if row[j - i - kmin] <= thr:
                    rec[a, b] += 1.0
    for a in range(size):
        for b in range(a, size):
            if a == b:
                rec[a, a] *= 2.0
                area[a, a] *= 2.0
            else:
                rec[b, a] = rec[a, b]
                area[b, a] = area[a, b]
    if theiler == 0:
        for i in range(n):
            a = i * size // n
            rec[a, a] += 1.0
            area[a, a] += 1.0
    out = np.zeros((size, size))
    for a in range(size):
        for b in range(size):
            if area[a, b] > 0:
                out[a, b] = rec[a, b] / area[a, b]
    return out


@njit(cache=True)
def dense_recurrence_matrix(x, thr, theiler, metric):
    """Full recurrence matrix (uint8) for small N, with the Theiler band zeroed."""
    n = x.shape[0]
    r = np.zeros((n, n), dtype=np.uint8)
    for i in range(n):
        for j in range(n):
            if abs(i - j) >= theiler and raw_pair(x, i, x, j, metric) <= thr:
                r[i, j] = 1
    return r


@njit(parallel=True, cache=True)
def bracket_collect(x, theiler, metric, lo, hi, capacity, n_chunks):
    """One pass: per chunk, the count of raw distances below ``lo`` and the values
    in [lo, hi) (at most ``capacity`` stored per chunk; the count goes on, so
    ``count > capacity`` signals an overflow)."""
    n = x.shape[0]
    kmin = max(theiler, 1)
    below = np.zeros(n_chunks, dtype=np.int64)
    count = np.zeros(n_chunks, dtype=np.int64)
    buf = np.empty((n_chunks, capacity))
    for c in prange(n_chunks):
        row = np.empty(n)
        for i in range(c, n, n_chunks):
            fill_raw(x, i, x, i + kmin, n, row, metric)
            for j in range(i + kmin, n):
                d = row[j - i - kmin]
                if d < lo:
                    below[c] += 1
                elif d < hi:
                    if count[c] < capacity:
                        buf[c, count[c]] = d
                    count[c] += 1
    return below, count, buf


@njit(cache=True)
def _band_sweep(x, thr, theiler, metric, r0, r1, out_d, out_v, per_k, edge):
    """Rows r0..r1-1 of :func:`line_histograms` (theiler >= 1) with fresh state.

    Runs that touch row r0 ("top" runs) are not counted but reported in
    edge[0] (diagonals, top length), edge[1] (diagonals, bottom length),
    edge[2] (diagonal spans the band: 1), edge[3..5] likewise for columns, so
    that :func:`_merge_bands` can join them with the neighbouring bands.
    """
    n = x.shape[0]
    kmin = theiler
    diag = np.zeros(n, dtype=np.int64)
    col = np.zeros(n, dtype=np.int64)
    dtop = np.zeros(n, dtype=np.bool_)
    ctop = np.zeros(n, dtype=np.bool_)
    row = np.empty(n)
    for i in range(r0, r1):
        h = 0
        c = i + theiler - 1
        if c < n and col[c] > 0:
            if ctop[c]:
                edge[3, c] = col[c]
                ctop[c] = False
            else:
                out_v[col[c]] += 1
            col[c] = 0
        fill_raw(x, i, x, i + kmin, n, row, metric)
        for j in range(i + kmin, n):
            k = j - i
            if row[j - i - kmin] <= thr:
                if diag[k] == 0 and i == r0:
                    dtop[k] = True
                if col[j] == 0 and i == r0:
                    ctop[j] = True
                diag[k] += 1
                col[j] += 1
                h += 1
                per_k[k] += 1
            else:
                if diag[k] > 0:
                    if dtop[k]:
                        edge[0, k] = diag[k]
                        dtop[k] = False
                    else:
                        out_d[diag[k]] += 2
                    diag[k] = 0
                if col[j] > 0:
                    if ctop[j]:
                        edge[3, j] = col[j]
                        ctop[j] = False
                    else:
                        out_v[col[j]] += 1
                    col[j] = 0
                if h > 0:
                    out_v[h] += 1
                    h = 0
        if h > 0:
            out_v[h] += 1
        k_end = n - 1 - i
        if k_end >= kmin and diag[k_end] > 0:
            if dtop[k_end]:
                edge[0, k_end] = diag[k_end]
                dtop[k_end] = False
            else:
                out_d[diag[k_end]] += 2
            diag[k_end] = 0
    for k in range(n):
        if diag[k] > 0:
            if dtop[k]:
                edge[0, k] = diag[k]
                edge[2, k] = 1
            else:
                edge[1, k] = diag[k]
        if col[k] > 0:
            if ctop[k]:
                edge[3, k] = col[k]
                edge[5, k] = 1
            else:
                edge[4, k] = col[k]


@njit(cache=True)
def _merge_bands(edges, dhist, vhist):
    """Join runs across band boundaries (see :func:`_band_sweep`)."""
    n = edges.shape[2]
    for off, hist, weight in ((0, dhist, 2), (3, vhist, 1)):
        for k in range(n):
            carry = 0
            for b in range(edges.shape[0]):
                top, bottom, spans = edges[b, off, k], edges[b, off + 1, k], edges[b, off + 2, k]
                if spans:
                    carry += top
                    continue
                if top > 0:
                    hist[carry + top] += weight
                elif carry > 0:
                    hist[carry] += weight
                carry = bottom
            if carry > 0:
                hist[carry] += weight


@njit(parallel=True, cache=True)
def line_histograms_banded(x, thr, theiler, metric, bounds):
    """:func:`line_histograms` for theiler >= 1, rows split into bands run in parallel.

    ``bounds`` (n_bands + 1,) are the band edges in rows; results are identical
    to the serial sweep.
    """
    n = x.shape[0]
    nb = bounds.shape[0] - 1
    dh = np.zeros((nb, n + 1), dtype=np.int64)
    vh = np.zeros((nb, n + 1), dtype=np.int64)
    pk = np.zeros((nb, n), dtype=np.int64)
    edges = np.zeros((nb, 6, n), dtype=np.int64)
    for b in prange(nb):
        _band_sweep(x, thr, theiler, metric, bounds[b], bounds[b + 1], dh[b], vh[b], pk[b],
                    edges[b])
    dhist = dh.sum(axis=0)
    vhist = vh.sum(axis=0)
    _merge_bands(edges, dhist, vhist)
    return dhist, vhist, pk.sum(axis=0)
