"""The scorecard's chaos test on series whose answer is known: a chaotic map passes, linear noise
through a static nonlinearity does not, and the classifier's verdict still gates the test."""
from __future__ import annotations

import numpy as np
import pytest

from harness.chaos import SurrogateChaosTest
from harness.regimes import chaotic_mask
from harness.sweep import PointResult

N = 200  # the sweep's recorded mesh periods per point


def _point(x, regime="chaotic", period=0):
    poincare = np.column_stack([x, np.gradient(x), np.zeros_like(x), np.zeros_like(x)])
    return PointResult(2.0, 1.0, 0.0, 1.0, period, regime, 0.0, 0.0, poincare, b"")


def _henon(n, a=1.4, b=0.3):
    x, y, out = 0.1, 0.0, np.empty(n + 100)
    for i in range(out.size):
        x, y = 1.0 - a * x * x + y, b * x
        out[i] = x
    return out[100:]


def _ar1_through_tanh(n, seed):
    rng = np.random.default_rng(seed)
    e, x = rng.standard_normal(n + 100), np.zeros(n + 100)
    for i in range(1, x.size):
        x[i] = 0.8 * x[i - 1] + e[i]
    return np.tanh(x[100:])


def test_a_chaotic_map_labelled_chaotic_passes_and_linear_noise_labelled_chaotic_does_not():
    test = SurrogateChaosTest()
    assert test(_point(_henon(N)))
    rejected = sum(test(_point(_ar1_through_tanh(N, seed))) for seed in range(10))
    assert rejected <= 2  # the null holds: a 5 % test rejects about one in twenty
    assert test.tested == 11


def test_the_classifier_gates_the_test_and_a_verdict_is_the_same_every_time():
    test = SurrogateChaosTest()
    henon = _henon(N)
    assert not test(_point(henon, regime="quasi-periodic"))
    assert not test(_point(np.tile([0.1, 0.2], N // 2), regime="periodic", period=2))
    assert test.tested == 0  # neither reached the surrogates
    first = test(_point(henon))
    assert SurrogateChaosTest()(_point(henon)) == first and test.tested == 1


def test_a_too_short_or_constant_series_is_not_chaotic_and_a_weak_test_is_refused():
    test = SurrogateChaosTest()
    assert not test(_point(_henon(40)))
    assert not test(_point(np.full(N, 0.3)))
    with pytest.raises(ValueError, match="n_surrogates"):
        SurrogateChaosTest(n_surrogates=9)


def test_it_plugs_into_the_detectors_mask():
    class Sweep:
        points = (_point(_henon(N)), _point(_ar1_through_tanh(N, 3)), _point(_henon(N), "periodic", 1))
    assert chaotic_mask(Sweep, SurrogateChaosTest()).tolist() == [True, False, False]
