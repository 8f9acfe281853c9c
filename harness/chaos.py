"""The scorecard's chaos test: the 0-1 test's verdict backed by a surrogate-data test.

A sweep point is chaotic (:class:`SurrogateChaosTest`, a :data:`harness.regimes.ChaosTest`) when

1. the classifier calls it chaotic (:mod:`harness.classify`: no period up to 64 in its Poincaré
   samples, 0-1 test K near 1; Gottwald and Melbourne 2004), and
2. its stroboscopic series of lambda_bar (one sample per mesh period, the sweep's recorded periods)
   rejects the null hypothesis of a linear Gaussian process seen through a static monotone
   measurement: the nearest-neighbour prediction error of the data (delay embedding ``DIM`` = 3,
   delay 1: a map) is smaller than that of each of ``SURROGATES`` = 19 iAAFT surrogates (Schreiber and
   Schmitz 1996), a one-sided rank test at significance 1/20 = 0.05 (Theiler et al. 1992;
   :func:`harness.analysis.surrogates.surrogate_test`).

Part 2 is what a referee asks of a chaos claim made from a positive exponent or a 0-1 test alone:
the irregularity is not linear noise. The surrogates are drawn from a generator seeded from the
point's own samples, so the verdict of a point is the same in every run. Verdicts are memoised per
point (a scorecard asks for the same sweep several times).
"""
from __future__ import annotations

import hashlib

import numpy as np

from .regimes import classified_chaotic

SURROGATES = 19
"""iAAFT surrogates per point: the smallest number for a one-sided test at 0.05."""
DIM = 3
"""Delay-embedding dimension of the prediction error (the section of a forced one-DOF oscillator is
a two-dimensional map; 3 > 2 x its dimension below 1.5)."""
MIN_SAMPLES = 64
"""Shortest stroboscopic series tested (the iAAFT's own minimum); a shorter one is not chaotic here."""


class SurrogateChaosTest:
    """``test(point) -> bool``: :func:`harness.regimes.classified_chaotic` and the surrogate rank test.

    ``tested`` and ``rejected`` count the points that went through the surrogate test and those whose
    null was rejected (for the scorecard's header).
    """

    name = f"0-1 test and iAAFT surrogates ({SURROGATES}, nearest-neighbour prediction error, one-sided 0.05)"

    def __init__(self, n_surrogates: int = SURROGATES, dim: int = DIM):
        if int(n_surrogates) < SURROGATES:
            raise ValueError(f"`n_surrogates` must be at least {SURROGATES} (a test at 0.05), got {n_surrogates!r}")
        self.n_surrogates, self.dim = int(n_surrogates), int(dim)
        self._memo: dict = {}

    def __call__(self, point) -> bool:
        if not classified_chaotic(point):
            return False
        x = np.ascontiguousarray(point.poincare[:, 0], dtype=float)
        key = hashlib.sha1(x.tobytes()).hexdigest()
        if key not in self._memo:
            self._memo[key] = self._rejected(x, int(key[:8], 16))
        return self._memo[key]

    def _rejected(self, x: np.ndarray, seed: int) -> bool:
        if x.size < MIN_SAMPLES or np.ptp(x) == 0.0:
            return False
        from harness.analysis.surrogates import Statistic, surrogate_test
        result = surrogate_test(x, rng=np.random.default_rng(seed), n_surrogates=self.n_surrogates,
                                statistic=Statistic.PREDICTION_ERROR, dim=self.dim, delay=1)
        return bool(result.rejected)

    @property
    def tested(self) -> int:
        return len(self._memo)

    @property
    def rejected(self) -> int:
        return sum(self._memo.values())


__all__ = ["DIM", "MIN_SAMPLES", "SURROGATES", "SurrogateChaosTest"]
