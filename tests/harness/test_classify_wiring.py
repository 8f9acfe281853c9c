"""Period classification is wired from the backend's samples through harness.analysis."""
import math

import numpy as np

from harness.spec import PeriodSample
from harness.classify import classify
from harness.sweep import run_point


class SequenceBackend:
    """A fake backend whose once-per-period samples follow ``values(k)`` (no physics)."""

    name = "fake"
    omega_n = 1.0

    def __init__(self, values):
        self.values, self.k = values, 0

    def set_omega_ratio(self, ratio):
        pass

    def advance(self, duration):
        if duration > 2 * math.pi:  # the transient step
            return PeriodSample(0, 0, 0, 0, 0, 0, 0, 0, 0)
        x, y = self.values(self.k)
        self.k += 1
        return PeriodSample(x, y, 0.0, 1.0, abs(x), x, x, 0.0, 0.0)

    def get_state(self):
        return b""


def logistic(n, r=3.9, x=0.3):
    out = np.empty(n)
    for i in range(n):
        x = r * x * (1 - x)
        out[i] = x
    return out


def test_period_n_orbits_are_found_up_to_32():
    for n in (1, 2, 3, 8, 12, 16, 32):
        pattern = np.random.default_rng(n).normal(size=(n, 2))
        point = run_point(SequenceBackend(lambda k: pattern[k % n]), 1.0, 1, 400)
        assert (point.period, point.regime) == (n, "periodic"), n


def test_chaotic_and_quasi_periodic_samples_are_told_apart():
    x = logistic(600)
    point = run_point(SequenceBackend(lambda k: (x[k], x[k + 1])), 1.0, 1, 500)
    assert (point.period, point.regime) == (0, "chaotic")
    w = 2 * math.pi * (math.sqrt(5) - 1) / 2
    point = run_point(SequenceBackend(lambda k: (math.cos(w * k), math.sin(w * k))), 1.0, 1, 500)
    assert (point.period, point.regime) == (0, "quasi-periodic")


def test_roundoff_level_scatter_is_period_one_and_short_aperiodic_records_are_unresolved():
    rng = np.random.default_rng(0)
    assert classify(1.7 + 1e-10 * rng.normal(size=(200, 2))) == (1, "periodic")
    assert classify(rng.normal(size=(100, 2))) == (0, "aperiodic")


def test_unbounded_growth_is_flagged_not_classified():
    point = run_point(SequenceBackend(lambda k: (1.5 ** k, 0.0)), 1.0, 1, 200)
    assert (point.period, point.regime) == (0, "unbounded")
