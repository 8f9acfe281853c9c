"""nT detection from Poincaré samples, quasi-periodic vs chaotic, Feigenbaum ratio, 0-1 test."""
import numpy as np
import pytest

from harness.analysis import classify_period, feigenbaum, random_frequencies, systems
from harness.analysis import zero_one_test

FEIGENBAUM_DELTA = 4.669201609  # Feigenbaum, J. Stat. Phys. 19 (1978) 25


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 12, 16, 31, 32, 48])
def test_exact_nt_orbits_are_detected_with_their_least_period(n, rng):
    base = rng.normal(size=(n, 3))
    # 1e-9 jitter, as from an integrator; atol states that noise floor (for n = 1 the
    # spread is the jitter itself, so a purely relative tolerance cannot accept it).
    samples = np.tile(base, (300 // n + 2, 1))[:300] + 1e-9 * rng.normal(size=(300, 3))
    res = classify_period(samples, max_period=64, atol=1e-7)
    assert (res.period, res.regime) == (n, "periodic")


@pytest.mark.parametrize("r, n", [(3.2, 2), (3.5, 4), (3.56, 8), (3.568, 16), (3.5694, 32)])
def test_logistic_map_cascade_periods_are_recognised(r, n):
    # Periods of the logistic map's attracting orbits between its doubling points.
    x = systems.logistic(400, r=r, n_transient=400_000)
    assert classify_period(x[:, None]).period == n


def test_irrational_rotation_is_quasi_periodic():
    k = np.arange(2000)
    phase = 2 * np.pi * k * (np.sqrt(5) - 1) / 2
    res = classify_period(np.c_[np.cos(phase), np.sin(phase)])
    assert (res.period, res.regime) == (0, "quasi-periodic")
    assert res.zero_one_K < 0.2


def test_henon_attractor_samples_are_chaotic(henon_states):
    res = classify_period(henon_states[:2000])
    assert (res.period, res.regime) == (0, "chaotic")
    assert res.zero_one_K > 0.8


def test_tolerance_scales_with_the_spread_of_the_samples(rng):
    base = rng.normal(size=(4, 2))
    samples = np.tile(base, (100, 1))
    small, large = classify_period(samples), classify_period(1000 * samples)
    assert large.tolerance == pytest.approx(1000 * small.tolerance)
    assert small.period == large.period == 4


def test_too_few_samples_for_the_period_range_is_rejected(rng):
    with pytest.raises(ValueError, match="max_period"):
        classify_period(rng.normal(size=(50, 2)), max_period=32)


def test_feigenbaum_ratio_of_the_literature_logistic_doubling_points():
    # Logistic-map period-doubling points r_1..r_6 (e.g. Strogatz, Nonlinear Dynamics and
    # Chaos, 2nd ed. (2015), Sec. 10.2, doi:10.1201/9780429492563): the ratios tend to delta.
    r = [3.0, 3.449490, 3.544090, 3.564407, 3.568759, 3.569692]
    est = feigenbaum(r)
    assert est.delta == pytest.approx(FEIGENBAUM_DELTA, rel=0.01)
    assert est.accumulation == pytest.approx(3.569946, abs=1e-4)


def doubling_point(lo, hi, period):
    """Bisection for the parameter where the logistic orbit leaves `period`."""
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        x = systems.logistic(300, r=mid, n_transient=200_000)
        if classify_period(x[:, None], max_period=64, rtol=1e-6).period == period:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_feigenbaum_ratio_from_doubling_points_found_by_classify_period():
    # Bracket each doubling between parameters of known period, then bisect.
    brackets = [(2.9, 3.2, 1), (3.2, 3.5, 2), (3.5, 3.56, 4), (3.56, 3.568, 8)]
    points = [doubling_point(lo, hi, n) for lo, hi, n in brackets]
    np.testing.assert_allclose(points, [3.0, 3.449490, 3.544090, 3.564407], atol=2e-3)
    assert feigenbaum(points).delta == pytest.approx(FEIGENBAUM_DELTA, rel=0.03)


def test_feigenbaum_rejects_non_monotone_points():
    with pytest.raises(ValueError, match="monotone"):
        feigenbaum([3.0, 3.5, 3.4])


def test_zero_one_test_separates_periodic_from_chaotic_data():
    # Gottwald & Melbourne, SIAM J. Appl. Dyn. Syst. 8 (2009) 129: K ~ 0 regular, K ~ 1 chaos.
    n = np.arange(5000)
    assert abs(zero_one_test(np.sin(0.7 * n) + 0.5 * np.cos(1.9 * n)).K) < 0.1
    assert zero_one_test(systems.logistic(5000, r=4.0)).K > 0.9


def test_zero_one_test_with_random_frequencies_agrees_on_the_logistic_map(rng):
    c = random_frequencies(rng, 50)
    assert zero_one_test(systems.logistic(5000, r=3.9), c_values=c).K > 0.9
