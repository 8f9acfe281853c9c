"""Largest Lyapunov exponent: literature values, analytic fit checks, units."""
import numpy as np
import pytest

from harness.analysis import (AutoRegion, LinearRegion, Metric, detect_linear_region,
                              divergence_rise, diverges, embed,
                              fit_linear_region, fit_lyapunov, lle_kantz, lle_rosenstein, systems)
from harness.analysis.lyapunov import DivergenceCurve

LORENZ_DT = 0.01  # sampling of the lorenz_states fixture

# Reference exponents: J.C. Sprott, Chaos and Time-Series Analysis, Oxford University
# Press (2003), Appendix A: Lorenz (10, 28, 8/3) 0.9056 per time unit; Hénon (1.4, 0.3)
# 0.41922 per iteration. Logistic map at r = 4: ln 2 exactly (conjugate to the tent map).
LORENZ_LLE = 0.9056
HENON_LLE = 0.41922


def test_rosenstein_recovers_the_lorenz_exponent_within_5_percent(lorenz_states):
    curve = lle_rosenstein(lorenz_states, theiler=100, horizon=400)
    est = fit_lyapunov(curve, AutoRegion(), dt=LORENZ_DT)
    assert est.per_second == pytest.approx(LORENZ_LLE, rel=0.05)


def test_kantz_recovers_the_lorenz_exponent_within_5_percent_over_a_chosen_region(
        lorenz_states, rng):
    # Region chosen by looking at the curve: skip the first 0.6 time units, where
    # neighbours re-orient towards the unstable direction, stop at 3 time units.
    curve = lle_kantz(lorenz_states, eps=0.3, theiler=100, horizon=300, n_ref=4000, rng=rng)
    est = fit_lyapunov(curve, LinearRegion(60, 300), dt=LORENZ_DT)
    assert est.per_second == pytest.approx(LORENZ_LLE, rel=0.05)


def test_rosenstein_on_the_embedded_henon_x_recovers_0_419_within_5_percent(henon_states):
    curve = lle_rosenstein(embed(henon_states[:, 0], 2, 1), theiler=1, horizon=20)
    assert fit_lyapunov(curve).per_sample == pytest.approx(HENON_LLE, rel=0.05)


def test_kantz_on_the_henon_map_recovers_0_419_within_5_percent(henon_states):
    curve = lle_kantz(henon_states, eps=0.005, theiler=1, horizon=20)
    assert fit_lyapunov(curve).per_sample == pytest.approx(HENON_LLE, rel=0.05)


def test_rosenstein_on_the_logistic_map_at_r4_recovers_ln2_within_2_percent():
    x = systems.logistic(20_000, r=4.0)
    est = fit_lyapunov(lle_rosenstein(x, theiler=1, horizon=20))
    assert est.per_sample == pytest.approx(np.log(2.0), rel=0.02)


def test_maximum_norm_gives_the_same_henon_exponent_within_5_percent(henon_states):
    curve = lle_rosenstein(henon_states, theiler=1, horizon=20, metric=Metric.MAX)
    assert fit_lyapunov(curve).per_sample == pytest.approx(HENON_LLE, rel=0.05)


def synthetic_curve(slope=0.05, n=200):
    # Rise with `slope` until k = 100, then a plateau: the shape of a divergence curve.
    k = np.arange(n)
    y = np.minimum(slope * k, slope * 100) - 3.0
    return DivergenceCurve(k, y, np.ones(n, dtype=int), "synthetic")


def test_fit_of_an_exact_line_returns_its_slope_with_zero_error():
    fit = fit_linear_region(synthetic_curve(), LinearRegion(10, 60))
    assert fit.slope == pytest.approx(0.05, rel=1e-12)
    assert fit.slope_stderr == pytest.approx(0.0, abs=1e-12)
    assert fit.r_squared == pytest.approx(1.0)


def test_detected_region_lies_inside_the_rising_part():
    reg = detect_linear_region(synthetic_curve(), AutoRegion(0.1, 0.6))
    assert (reg.start, reg.stop) == (10, 61)  # 10 % and 60 % of the rise of 100 steps


def test_rates_are_converted_to_per_second_and_per_mesh_period():
    est = fit_lyapunov(synthetic_curve(), LinearRegion(10, 60), dt=1e-4,
                       samples_per_mesh_period=16)
    assert est.per_second == pytest.approx(0.05 / 1e-4)
    assert est.per_mesh_period == pytest.approx(0.05 * 16)
    assert np.isnan(fit_lyapunov(synthetic_curve(), LinearRegion(10, 60)).per_second)


def test_flat_curve_has_no_linear_region():
    flat = DivergenceCurve(np.arange(10), np.zeros(10), np.ones(10, dtype=int), "flat")
    with pytest.raises(ValueError, match="does not rise"):
        detect_linear_region(flat)


@pytest.mark.parametrize("kwargs, word", [
    (dict(theiler=-1, horizon=5), "theiler"),
    (dict(theiler=1, horizon=0), "horizon"),
    (dict(theiler=1, horizon=5, n_ref=10), "rng"),
])
def test_rosenstein_rejects_bad_parameters_naming_them(kwargs, word, henon_states):
    with pytest.raises(ValueError, match=word):
        lle_rosenstein(henon_states[:500], **kwargs)


def test_divergence_rise_is_the_log_factor_by_which_close_pairs_separate():
    y = np.array([np.nan, -5.0, -3.0, np.log(10.0) - 5.0 + 4.0, -2.0])
    curve = DivergenceCurve(np.arange(5), y, np.ones(5, dtype=int), "hand")
    assert divergence_rise(curve) == pytest.approx(np.log(10.0) + 4.0)  # max - first finite
    nothing = DivergenceCurve(np.arange(3), np.full(3, np.nan), np.zeros(3, dtype=int), "zero")
    assert divergence_rise(nothing) == 0.0 and not diverges(nothing)


def test_a_periodic_orbit_does_not_diverge_and_the_henon_map_does(henon_states):
    t = np.arange(4000)
    periodic = np.sin(2 * np.pi * t / 64) + 0.3 * np.sin(4 * np.pi * t / 64 + 1.0)
    flat = lle_rosenstein(embed(periodic, 3, 16), theiler=64, horizon=200)
    assert not diverges(flat)  # close pairs stay within round-off of each other
    chaotic = lle_rosenstein(embed(henon_states[:4000, 0], 2, 1), theiler=2, horizon=20)
    assert diverges(chaotic) and divergence_rise(chaotic) > 2 * np.log(10.0)
