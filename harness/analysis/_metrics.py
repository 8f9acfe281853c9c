"""Distance kernels on the "raw" scale, passed to other kernels as arguments.

Raw distance = squared Euclidean distance, or maximum-norm distance. Compiled
kernels take the raw-distance function as an argument (numba specialises
them per function), which keeps the metric test out of the hot loops.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .options import Metric


@njit(cache=True)
def squared_euclidean(a, i, b, j):
    """``||a[i] - b[j]||_2 ** 2`` for 2-D arrays ``a``, ``b``."""
    d = 0.0
    for k in range(a.shape[1]):
        v = a[i, k] - b[j, k]
        d += v * v
    return d


@njit(cache=True)
def maximum_norm(a, i, b, j):
    """``max_k |a[i, k] - b[j, k]|``."""
    d = 0.0
    for k in range(a.shape[1]):
        v = abs(a[i, k] - b[j, k])
        if v > d:
            d = v
    return d


def raw_kernel(metric: Metric):
    """The raw-distance kernel of ``metric``."""
    return squared_euclidean if metric is Metric.EUCLIDEAN else maximum_norm


def to_raw(eps: float, metric: Metric) -> float:
    """A distance on the raw scale of ``metric``."""
    return eps * eps if metric is Metric.EUCLIDEAN else eps


def from_raw(raw, metric: Metric):
    """Invert :func:`to_raw` (arrays too)."""
    return np.sqrt(raw) if metric is Metric.EUCLIDEAN else raw
