"""Embedding dimension by FNN (Kennel 1992) and Cao (1997)."""
import numpy as np
import pytest

from harness.analysis import (FNNCurve, cao, choose_dimension, dimension_from_cao,
                              dimension_from_fnn, fnn)


def test_fnn_gives_dimension_two_for_the_henon_map(henon_states):
    # The Hénon map is 2-D: one delay coordinate leaves ~80 % false neighbours, two none.
    curve = fnn(henon_states[:10_000, 0], max_dim=4, delay=1)
    assert curve.fraction[0] > 0.5 and np.all(curve.fraction[1:] < 0.01)
    assert dimension_from_fnn(curve) == 2


def test_cao_e1_saturates_at_two_for_henon_and_e2_departs_from_one(henon_states):
    # Cao, Physica D 110 (1997) 43, doi:10.1016/S0167-2789(97)00118-8: E1 stops changing
    # beyond the minimal dimension; E2 != 1 for deterministic data.
    curve = cao(henon_states[:10_000, 0], max_dim=5, delay=1)
    assert dimension_from_cao(curve) == 2
    assert np.all(np.abs(curve.e2[1:] - 1.0) > 0.2)


def test_cao_e2_is_one_for_white_noise_at_every_dimension(rng):
    curve = cao(rng.normal(size=10_000), max_dim=5, delay=1)
    np.testing.assert_allclose(curve.e2, 1.0, atol=0.05)


def test_cao_needs_three_dimensions_for_lorenz_x(lorenz_states):
    curve = cao(lorenz_states[:30_000, 0], max_dim=6, delay=16, theiler=16)
    assert dimension_from_cao(curve) == 3


def test_fnn_threshold_rule_raises_when_never_met(rng):
    curve = fnn(rng.normal(size=3000), max_dim=2, delay=1)
    with pytest.raises(ValueError, match="max_dim"):
        dimension_from_fnn(curve)


def test_fnn_reference_subsampling_requires_a_generator(henon_states):
    with pytest.raises(ValueError, match="rng"):
        fnn(henon_states[:2000, 0], max_dim=3, delay=1, n_ref=100)


def test_choose_dimension_takes_the_threshold_rule_when_it_is_met():
    curve = FNNCurve(np.arange(1, 5), np.array([0.9, 0.3, 0.04, 0.0]), np.full(4, 100))
    assert choose_dimension(curve) == (3, "FNN 4.0 % < 10 % at m = 3")


def test_choose_dimension_falls_back_to_the_lowest_fraction_and_says_so():
    curve = FNNCurve(np.arange(1, 6), np.array([0.95, 0.4, 0.2, 0.2, 0.3]), np.full(5, 100))
    dim, reason = choose_dimension(curve)
    assert dim == 3  # the first m where the fraction is lowest
    assert reason == ("FNN never fell below 10 % (lowest 20.0 % at m = 3 of 1..5): m = 3, "
                      "where it is lowest")
