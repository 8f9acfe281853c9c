"""Period classification of a point's Poincaré samples, through ``harness.analysis``.

The estimator is :func:`harness.analysis.classify_period` (return-distance
test for nT with ``tol = rtol * spread``, then the 0-1 test for
quasi-periodic vs chaotic). The harness fixes its settings here, a priori,
for every sweep and the paper's scorecard:

* ``MAX_PERIOD = 64`` (nT up to 64; the paper's windows reach 16T), lowered
  to ``(record - 1) // 2`` for short records (the estimator needs more than
  ``2 n`` samples);
* ``RTOL = 1e-3`` of the spread of the section (the estimator's default),
  plus ``ATOL = 1e-6`` in lambda/b (50 pm at b = 50 um): a period-1 orbit has a
  spread of ~1e-10 (rounding and the last of the transient), which a purely
  relative tolerance would call aperiodic; 1e-6 is far below any physical
  amplitude and far above the integration error.

An aperiodic point with fewer than 200 samples cannot be told quasi-periodic
from chaotic by the 0-1 test; the harness records it as ``"aperiodic"``
(period 0) instead of guessing.
"""
from __future__ import annotations

import numpy as np

MAX_PERIOD = 64
RTOL = 1e-3
ATOL = 1e-6
REGIMES = ("periodic", "quasi-periodic", "chaotic", "aperiodic", "unbounded")
"""``unbounded`` is set by the sweep (see :data:`harness.sweep.UNBOUNDED_DTE_BAR`)."""
CLASSIFIER_NAME = "harness.analysis.classify_period"


def classify(samples: np.ndarray, function=None) -> tuple[int, str]:
    """``(period, regime)`` of Poincaré samples ``(n, dim)``.

    ``function`` replaces :func:`harness.analysis.classify_period` (same
    signature and result fields ``.period``, ``.regime``).
    """
    samples = np.ascontiguousarray(samples, dtype=float)
    if function is None:
        from harness.analysis import classify_period as function
    max_period = min(MAX_PERIOD, (samples.shape[0] - 1) // 2)
    try:
        result = function(samples, max_period=max_period, rtol=RTOL, atol=ATOL)
    except ValueError as exc:
        if "too few samples" not in str(exc):
            raise
        return 0, "aperiodic"
    return int(result.period), str(result.regime)
