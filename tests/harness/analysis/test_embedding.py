"""Delay embedding and delay selection (analytic cases)."""
import numpy as np
import pytest

from harness.analysis import (ami, autocorrelation, choose_delay, delay_from_acf, delay_from_ami,
                              embed, series_kind)


def test_embed_rows_are_delayed_samples_viewed_in_place_without_a_copy():
    x = np.arange(10.0)
    y = embed(x, 3, 2)
    assert y.shape == (6, 3)
    np.testing.assert_array_equal(y[0], [0, 2, 4])
    np.testing.assert_array_equal(y[-1], [5, 7, 9])
    assert np.shares_memory(y, x) and not y.flags["WRITEABLE"]
    with pytest.raises(ValueError, match="read-only"):
        y[0, 0] = 1.0


@pytest.mark.parametrize("kwargs, word", [
    (dict(x=np.zeros((3, 3)), dim=2, delay=1), "1-D"),
    (dict(x=np.arange(5.0), dim=0, delay=1), "dim"),
    (dict(x=np.arange(5.0), dim=2, delay=0), "delay"),
    (dict(x=np.arange(5.0), dim=4, delay=2), "too short"),
    (dict(x=np.array([1.0, np.nan, 2.0]), dim=1, delay=1), "finite"),
])
def test_embed_rejects_bad_input_naming_the_argument(kwargs, word):
    with pytest.raises(ValueError, match=word):
        embed(**kwargs)


def test_autocorrelation_of_a_sine_first_crosses_zero_at_a_quarter_period():
    period = 80
    x = np.sin(2 * np.pi * np.arange(80 * period) / period)
    assert abs(delay_from_acf(autocorrelation(x, 3 * period)) - period / 4) <= 1


def test_ami_of_a_noisy_sine_has_its_first_minimum_near_a_quarter_period(rng):
    # x(t) and x(t + P/4) are least dependent at a quarter period (the ellipse of
    # pairs is a circle). A noiseless sine is degenerate for a histogram
    # estimator (its pairs lie on a curve and the curve jitters with binning), so
    # 20 % noise makes the joint density two-dimensional.
    period = 100
    t = np.arange(500 * period)
    x = np.sin(2 * np.pi * t / period + 0.3) + 0.2 * rng.normal(size=t.size)
    tau = delay_from_ami(ami(x, period, n_bins=16))
    assert abs(tau - period / 4) <= 4


def test_ami_of_white_noise_is_close_to_zero_beyond_lag_zero(rng):
    # Independent samples: I(tau > 0) is only the histogram bias ~ (B-1)^2 / (2N).
    x = rng.normal(size=50_000)
    curve = ami(x, 5, n_bins=16)
    assert curve.values[0] > 2.0  # entropy of a 16-bin Gaussian histogram [nats]
    assert np.all(curve.values[1:] < 2 * 15 ** 2 / (2 * x.size))


def test_delay_from_ami_without_minimum_asks_for_a_longer_curve(lorenz_states):
    # The Lorenz x AMI decreases over its first ~16 lags at dt = 0.01.
    with pytest.raises(ValueError, match="max_lag"):
        delay_from_ami(ami(lorenz_states[:, 0], 5))


@pytest.mark.parametrize("period, kind", [(6, "map"), (7, "map"), (9, "flow"), (20, "flow")])
def test_series_kind_calls_a_sampled_sinusoid_a_flow_from_eight_samples_per_period(period, kind):
    x = np.sin(2 * np.pi * np.arange(5000) / period + 0.1)
    found, r1 = series_kind(x)
    assert r1 == pytest.approx(np.cos(2 * np.pi / period), abs=2e-3)  # r(1) = cos(2 pi / P)
    assert found == kind


def test_choose_delay_gives_1_for_maps_and_the_ami_minimum_for_flows(henon_states,
                                                                    lorenz_states):
    henon = choose_delay(henon_states[:, 0])
    assert (henon.kind, henon.delay, henon.ami) == ("map", 1, None)
    lorenz = choose_delay(lorenz_states[:8000:2, 0])
    assert lorenz.kind == "flow" and lorenz.delay == delay_from_ami(lorenz.ami)
    assert choose_delay(lorenz_states[:8000:2, 0], kind="map").delay == 1
    forced = choose_delay(henon_states[:4000, 0], kind="flow")
    assert forced.kind == "flow" and forced.delay > 1  # the AMI floor's fluctuation


def test_choose_delay_rejects_an_unknown_kind():
    with pytest.raises(ValueError, match="`kind` must be one of auto, map, flow"):
        choose_delay(np.arange(10.0), kind="ode")


def test_ami_until_minimum_is_the_full_curve_up_to_its_first_minimum(lorenz_states):
    from harness.analysis.embedding import ami_until_minimum, first_local_minimum
    x = lorenz_states[:, 0]
    full = ami(x, 400)
    part = ami_until_minimum(x, 400)
    np.testing.assert_array_equal(part.values, full.values[:part.values.shape[0]])
    assert first_local_minimum(part.values) == first_local_minimum(full.values) > 0
    assert part.values.shape[0] < full.values.shape[0]
