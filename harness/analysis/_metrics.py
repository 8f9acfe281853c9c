"""Distances on the "raw" scale for the numba kernels.

Raw distance = squared Euclidean distance (metric code 0) or maximum-norm
distance (code 1). The kernels fill whole rows (or whole boxes) of raw
distances with :func:`raw_row` (or, for the points of a box read in place
through an index array, :func:`gather_row`), which tests the metric once per
row rather than once per pair: a per-pair branch keeps LLVM from vectorising
the coordinate loop and costs about ten times more. The point arrays may be
strided views (a delay embedding as returned by ``embed``): the kernels read
``a[j, k]`` wherever it lives.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .options import Metric


@njit(cache=True)
def raw_row(a, i, b, j0, j1, out):
    """``out[t] = raw distance(a[i], b[j0 + t])`` for t < j1 - j0 (squared Euclidean)."""
    for t in range(j1 - j0):
        d = 0.0
        for k in range(a.shape[1]):
            v = a[i, k] - b[j0 + t, k]
            d += v * v
        out[t] = d


@njit(cache=True)
def raw_row_max(a, i, b, j0, j1, out):
    """As :func:`raw_row` for the maximum norm."""
    for t in range(j1 - j0):
        d = 0.0
        for k in range(a.shape[1]):
            v = abs(a[i, k] - b[j0 + t, k])
            if v > d:
                d = v
        out[t] = d


@njit(cache=True)
def fill_raw(a, i, b, j0, j1, out, metric):
    """Dispatch once per row to :func:`raw_row` (0) or :func:`raw_row_max` (1)."""
    if metric == 1:
        raw_row_max(a, i, b, j0, j1, out)
    else:
        raw_row(a, i, b, j0, j1, out)


@njit(cache=True)
def gather_row(a, i, order, t0, t1, out):
    """``out[t] = raw distance(a[i], a[order[t0 + t]])`` (squared Euclidean), points in place."""
    for t in range(t1 - t0):
        j = order[t0 + t]
        d = 0.0
        for k in range(a.shape[1]):
            v = a[i, k] - a[j, k]
            d += v * v
        out[t] = d


@njit(cache=True)
def gather_row_max(a, i, order, t0, t1, out):
    """As :func:`gather_row` for the maximum norm."""
    for t in range(t1 - t0):
        j = order[t0 + t]
        d = 0.0
        for k in range(a.shape[1]):
            v = abs(a[i, k] - a[j, k])
            if v > d:
                d = v
        out[t] = d


@njit(cache=True)
def fill_gathered(a, i, order, t0, t1, out, metric):
    """Dispatch once per box to :func:`gather_row` (0) or :func:`gather_row_max` (1)."""
    if metric == 1:
        gather_row_max(a, i, order, t0, t1, out)
    else:
        gather_row(a, i, order, t0, t1, out)


@njit(cache=True)
def raw_pair(a, i, b, j, metric):
    """Raw distance of one pair (for code that is not per-row)."""
    d = 0.0
    if metric == 1:
        for k in range(a.shape[1]):
            d = max(d, abs(a[i, k] - b[j, k]))
    else:
        for k in range(a.shape[1]):
            v = a[i, k] - b[j, k]
            d += v * v
    return d


def to_raw(eps: float, metric: Metric) -> float:
    """A distance on the raw scale of ``metric``."""
    return eps * eps if metric is Metric.EUCLIDEAN else eps


def from_raw(raw, metric: Metric):
    """Invert :func:`to_raw` (arrays too)."""
    return np.sqrt(raw) if metric is Metric.EUCLIDEAN else raw
