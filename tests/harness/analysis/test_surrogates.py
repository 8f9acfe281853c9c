"""iAAFT surrogates and the rank test: what they keep, what they reject, what they do not."""
import numpy as np
import pytest

from harness.analysis import systems
from harness.analysis.surrogates import (Statistic, iaaft, spectrum_error, surrogate_test,
                                         time_reversal_asymmetry)


def linear_through_tanh(seed, n=2048):
    """AR(1), coefficient 0.9, Gaussian innovations, measured through tanh(x / 2)."""
    e = np.random.default_rng(seed).normal(size=n + 100)
    ar = np.zeros_like(e)
    for i in range(1, e.shape[0]):
        ar[i] = 0.9 * ar[i - 1] + e[i]
    return np.tanh(ar[100:] / 2)


def test_iaaft_keeps_the_values_exactly_and_the_amplitude_spectrum_within_1_percent():
    x = linear_through_tanh(0)
    s = iaaft(x, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(np.sort(s), np.sort(x))
    assert spectrum_error(x, s) < 0.01
    assert spectrum_error(x, np.random.default_rng(1).permutation(x)) > 0.5  # a shuffle does not


def test_time_reversal_asymmetry_changes_sign_when_time_runs_backwards():
    x = systems.henon(2000)[:, 0]
    q = time_reversal_asymmetry(x)
    assert abs(q) > 0.3 and time_reversal_asymmetry(x[::-1]) == pytest.approx(-q, rel=1e-12)


@pytest.mark.parametrize("statistic", list(Statistic))
def test_linear_gaussian_noise_through_a_static_nonlinearity_is_not_rejected(statistic):
    res = surrogate_test(linear_through_tanh(2), rng=np.random.default_rng(3), n_surrogates=19,
                         statistic=statistic, dim=3, delay=1)
    assert not res.rejected and res.rank > 1
    assert res.surrogates.min() <= res.value <= res.surrogates.max()
    assert res.alpha == pytest.approx(0.1 if statistic.two_sided else 0.05)


@pytest.mark.parametrize("name, x, dim, delay", [
    ("henon", systems.henon(2048)[:, 0], 2, 1),
    ("lorenz", systems.lorenz(4 * 2048, dt=0.01)[::4, 0], 3, 4),
])
def test_henon_and_lorenz_are_rejected_by_the_prediction_error_at_0_05(name, x, dim, delay):
    res = surrogate_test(x, rng=np.random.default_rng(4), n_surrogates=19,
                         statistic=Statistic.PREDICTION_ERROR, dim=dim, delay=delay)
    assert res.rejected and res.rank == 1 and res.alpha == pytest.approx(0.05)
    assert res.value < 0.5 * res.surrogates.min()  # not a marginal call
    assert res.spectrum_error < 0.01


def test_surrogate_test_rejects_a_statistic_given_as_a_string():
    with pytest.raises(ValueError, match="Statistic"):
        surrogate_test(linear_through_tanh(0), rng=np.random.default_rng(0),
                       statistic="prediction_error")
