"""Distinct attractors among the runs of one point (continuation and seeded initial conditions).

Two runs reached the same attractor when their classification agrees (same
regime and period; every unbounded run is one "attractor at infinity") and
their Poincaré sets are close: the modified Hausdorff distance

    d(A, B) = max( mean_a min_b |a - b|, mean_b min_a |a - b| )

(Dubuisson & Jain 1994) of the section points ``(lambda/b, lambda_bar')`` is at
most ``max(ATTRACTOR_TOL, SAMPLING_FACTOR * max(s_A, s_B))``, where ``s_A`` is
the mean nearest-neighbour distance within ``A`` (zero for a periodic orbit,
whose set is its n points): two finite samples of one chaotic attractor are as
far from each other as from themselves, so the sampling resolution of the
sets, not a fixed length, bounds their distance there. Both coordinates are in units of the half
backlash ``b`` (``lambda_bar' = lambda_dot / (b omega_n)``, Eq. 10), so the
tolerance is a distance in units of b. A periodic orbit's set is its n points,
whatever the sample it started on; two samples of one chaotic attractor of
``record`` points lie within their mean nearest-neighbour spacing of each other.

Fixed before any run: ``ATTRACTOR_TOL = 0.1`` b and ``SAMPLING_FACTOR = 2``.
Coexisting orbits of the gear pair differ by whole contact regimes (separation
vs contact, a jump of order b), so 0.1 b separates them, and it lies far above
the 1e-6 b period tolerance of the classifier.

References
----------
M.-P. Dubuisson, A. K. Jain, A modified Hausdorff distance for object matching,
Proc. 12th Int. Conf. Pattern Recognition (1994) 566-568, doi:10.1109/ICPR.1994.576361.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ATTRACTOR_TOL = 0.1
"""Largest modified Hausdorff distance of two Poincaré sets of one attractor [units of b]."""
SAMPLING_FACTOR = 2.0
"""Multiple of the sets' own mean nearest-neighbour spacing also accepted (finite samples)."""


@dataclass(frozen=True)
class Run:
    """One run at a point: classification and the section points ``(n, 2)`` (NaN when unbounded)."""

    period: int
    regime: str
    poincare: np.ndarray


def _distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances of the 2-D points ``a`` (n, 2) to ``b`` (m, 2): shape (n, m)."""
    dx = a[:, None, 0] - b[None, :, 0]
    dy = a[:, None, 1] - b[None, :, 1]
    return np.sqrt(dx * dx + dy * dy)


def set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Modified Hausdorff distance of two point sets ``(n, 2)``, ``(m, 2)`` [their unit]."""
    d = _distances(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return float(max(d.min(axis=1).mean(), d.min(axis=0).mean()))


def spacing(a: np.ndarray) -> float:
    """Mean nearest-neighbour distance within a point set ``(n, 2)``, each point's own distance
    excluded (about zero for a periodic orbit, whose samples repeat its n points)."""
    a = np.asarray(a, dtype=float)
    if a.shape[0] < 2:
        return 0.0
    d = _distances(a, a)
    np.fill_diagonal(d, np.inf)
    return float(d.min(axis=1).mean())


def same_attractor(r: Run, s: Run) -> bool:
    """Whether runs ``r`` and ``s`` reached the same attractor (module docstring)."""
    if r.regime != s.regime or r.period != s.period:
        return False
    if r.regime == "unbounded":
        return True
    d = set_distance(r.poincare, s.poincare)
    if d <= ATTRACTOR_TOL:  # within the smallest tolerance: the spacings cannot change the answer
        return True
    return d <= max(ATTRACTOR_TOL, SAMPLING_FACTOR * max(spacing(r.poincare), spacing(s.poincare)))


def group(runs: list[Run]) -> np.ndarray:
    """Attractor label of each run, ``0, 1, ...`` in order of first appearance (greedy: a run joins
    the first attractor whose first run it matches)."""
    labels = np.empty(len(runs), dtype=np.int64)
    representatives: list[Run] = []
    for i, r in enumerate(runs):
        for k, rep in enumerate(representatives):
            if same_attractor(r, rep):
                labels[i] = k
                break
        else:
            labels[i] = len(representatives)
            representatives.append(r)
    return labels


def fractions(labels: np.ndarray, first_ic: int, n_labels: int) -> np.ndarray:
    """Fraction of the seeded initial conditions (runs ``first_ic:``) reaching each attractor."""
    ic = labels[first_ic:]
    if ic.size == 0:
        return np.full(n_labels, np.nan)
    return np.bincount(ic, minlength=n_labels)[:n_labels] / ic.size
