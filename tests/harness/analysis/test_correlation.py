"""Correlation sums and D2: brute-force identity, analytic and literature values."""
import numpy as np
import pytest
from scipy.spatial.distance import pdist

from harness.analysis import (Metric, correlation_sum, d2, embed, local_slopes, plateau,
                              systems)


def lorenz_x(n):
    return systems.lorenz(n, dt=0.02)[:, 0]


@pytest.mark.parametrize("metric, name", [(Metric.MAX, "chebyshev"), (Metric.EUCLIDEAN, "euclidean")])
def test_correlation_sum_equals_brute_force_pair_count(metric, name, rng):
    x = rng.normal(size=(600, 3))
    cs = correlation_sum(x, r_min=0.05, r_max=2.0, theiler=0, metric=metric)
    d = pdist(x, name)
    want = np.array([(d < r).sum() * 2 for r in cs.radii]) / (600 * 599)
    np.testing.assert_allclose(cs.values, want, rtol=1e-12)


def test_theiler_window_removes_close_in_time_pairs_from_numerator_and_denominator(rng):
    x = rng.normal(size=(300, 2))
    w = 5
    cs = correlation_sum(x, r_min=0.1, r_max=3.0, theiler=w)
    i, j = np.triu_indices(300, k=w)
    d = np.abs(x[i] - x[j]).max(axis=1)
    want = np.array([(d < r).sum() for r in cs.radii]) / i.size
    np.testing.assert_allclose(cs.values, want, rtol=1e-12)


def test_uniform_points_in_a_square_have_dimension_two(rng):
    # The uniform measure on the unit square has D2 = 2 (edge effects only at large r).
    x = rng.uniform(size=(20_000, 2))
    cs = correlation_sum(x, r_min=0.003, r_max=0.1, theiler=0, n_ref=4000, rng=rng)
    value, unc, _, _ = plateau(local_slopes(cs)[None, :], cs.radii)
    assert value == pytest.approx(2.0, abs=0.05)


def test_henon_d2_is_1_21_within_0_05(henon_states, rng):
    # Grassberger & Procaccia, Physica D 9 (1983) 189, doi:10.1016/0167-2789(83)90298-1:
    # Hénon (1.4, 0.3) D2 = 1.21 +- 0.01.
    est = d2(henon_states[:, 0], dims=range(2, 5), delay=1, theiler=1, r_min=2e-3,
             r_max=0.3, n_ref=5000, rng=rng)
    assert est.value == pytest.approx(1.21, abs=0.05)
    assert est.uncertainty < 0.05


def test_lorenz_d2_is_2_05_within_0_1(lorenz_states, rng):
    # Grassberger & Procaccia 1983 (same reference): Lorenz (10, 28, 8/3) D2 = 2.05 +- 0.01.
    x = lorenz_states[::2, 0]  # dt = 0.02
    est = d2(x, dims=range(4, 8), delay=8, theiler=100, r_min=0.1, r_max=6.0,
             n_ref=3000, rng=rng)
    assert est.value == pytest.approx(2.05, abs=0.1)


def test_plateau_without_finite_window_raises():
    with pytest.raises(ValueError, match="no window"):
        plateau(np.full((2, 20), np.nan), np.logspace(-2, 0, 20))


def test_correlation_sum_rejects_inverted_radii(rng):
    with pytest.raises(ValueError, match="r_min"):
        correlation_sum(rng.normal(size=(50, 2)), r_min=1.0, r_max=0.5, theiler=0)


@pytest.mark.parametrize("theiler", [0, 3])
def test_min_pairs_count_equals_brute_force_over_the_subset_each_radius_used(theiler):
    # min_pairs: the points in random order, a radius counting the pairs of the first k.
    n, seed = 2000, 7
    x = np.random.default_rng(1).normal(size=(n, 3))
    cs = correlation_sum(x, r_min=0.05, r_max=2.0, theiler=theiler, min_pairs=300,
                         rng=np.random.default_rng(seed))
    order = np.random.default_rng(seed).permutation(n)
    assert cs.references[-1] < cs.references[0] <= n  # large radii stopped early
    for r, c, p, k in zip(cs.radii, cs.values, cs.pair_counts, cs.references):
        sub = order[:k]
        i, j = np.triu_indices(k, k=1)
        keep = np.abs(sub[i] - sub[j]) >= max(theiler, 1)
        d = np.abs(x[sub[i[keep]]] - x[sub[j[keep]]]).max(axis=1)
        assert p == (d < r).sum()
        assert c == pytest.approx((d < r).sum() / keep.sum(), rel=1e-12)
    settled = cs.references < n
    assert np.all(cs.pair_counts[settled] >= 300)


@pytest.mark.parametrize("metric", [Metric.MAX, Metric.EUCLIDEAN])
def test_d2_counts_every_dimension_in_one_pass_as_correlation_sum_of_each_embedding(metric):
    # d2 bins each pair for all m at once; the sums equal correlation_sum of each embedding.
    x = lorenz_x(6000)
    common = dict(r_min=0.2, r_max=8.0, theiler=20, metric=metric)
    est = d2(x, dims=(1, 2, 4, 5), delay=6, n_ref=400, rng=np.random.default_rng(5), **common)
    seed = int(np.random.default_rng(5).integers(2 ** 62))
    n_common = x.shape[0] - 4 * 6
    for m, cs in zip(est.dims, est.sums):
        one = correlation_sum(embed(x, m, 6)[:n_common], n_ref=400,
                              rng=np.random.default_rng(seed), **common)
        np.testing.assert_array_equal(cs.pair_counts, one.pair_counts)
        np.testing.assert_allclose(cs.values, one.values, rtol=1e-12)


def test_min_pairs_of_d2_counts_each_pair_of_the_subset_once_in_every_dimension():
    x = lorenz_x(3000)
    est = d2(x, dims=(1, 3), delay=6, theiler=10, r_min=0.5, r_max=8.0, min_pairs=200, n_top=1,
             rng=np.random.default_rng(2))
    seed = int(np.random.default_rng(2).integers(2 ** 62))
    n = x.shape[0] - 2 * 6
    order = np.random.default_rng(seed).permutation(n)
    pts = embed(x, 3, 6)[:n]
    for m, cs in zip(est.dims, est.sums):
        for r, p, k in zip(cs.radii, cs.pair_counts, cs.references):
            sub = order[:k]
            i, j = np.triu_indices(k, k=1)
            keep = np.abs(sub[i] - sub[j]) >= 10
            d = np.abs(pts[sub[i[keep]], :m] - pts[sub[j[keep]], :m]).max(axis=1)
            assert p == (d < r).sum()
    assert np.all(est.sums[-1].pair_counts[est.sums[-1].references < n] >= 200)
    assert est.sums[0].references[0] < est.sums[1].references[0]  # m = 1 stops on its own


def test_min_pairs_gives_the_full_count_d2_within_its_uncertainty(lorenz_states):
    x = lorenz_states[::2, 0]
    common = dict(dims=range(4, 8), delay=8, theiler=100, r_min=0.1, r_max=6.0)
    full = d2(x, n_ref=3000, rng=np.random.default_rng(3), **common)
    fast = d2(x, min_pairs=20_000, rng=np.random.default_rng(3), **common)
    assert fast.value == pytest.approx(full.value, abs=2 * max(full.uncertainty, 0.03))


def test_n_ref_with_min_pairs_is_a_pair_budget_of_n_ref_references_against_all_points():
    n, n_ref = 2000, 100
    x = np.random.default_rng(4).normal(size=(n, 2))
    cs = correlation_sum(x, r_min=0.01, r_max=1.0, theiler=0, n_ref=n_ref, min_pairs=10 ** 9,
                         rng=np.random.default_rng(0))
    k = cs.references.max()
    assert k * (k - 1) / 2 >= n_ref * (n - 1) > (k - 2) * (k - 3) / 2  # the budget, met
    assert np.all(cs.references == k)  # no radius reached 10^9 pairs: all counted to the end


@pytest.mark.parametrize("period", [100.0, 20 * np.pi])  # a multiple of the sampling step or not
def test_sine_is_a_closed_curve_of_dimension_one(period):
    # A limit cycle has D2 = 1. Sampled at an integer period its points repeat exactly, so C(r)
    # is constant below the samples' spacing; that flat stretch is no plateau (slope 0).
    x = np.sin(2 * np.pi * np.arange(1000) / period)
    s = float(np.std(x))
    est = d2(x, dims=range(1, 5), delay=int(period // 4), theiler=1, r_min=s / 300, r_max=s,
             n_ref=5000, min_pairs=1_000_000, rng=np.random.default_rng(0))
    assert est.value == pytest.approx(1.0, abs=0.1)
    assert est.r_low > 0.05  # above the spacing of the samples along the circle (0.044)


def test_a_periodic_orbit_of_a_map_has_no_plateau_and_says_why():
    x = np.tile([0.1, 0.5, 0.9, 0.3], 500)  # period 4: four points, no scaling at any radius
    with pytest.raises(ValueError, match="finite set"):
        d2(x, dims=range(1, 4), delay=1, theiler=1, r_min=1e-3, r_max=0.3, n_ref=500,
           rng=np.random.default_rng(0))


def test_local_slopes_are_nan_where_no_pair_distance_lies_between_the_radii():
    cs = correlation_sum(np.tile([[0.0, 0.0], [1.0, 1.0]], (200, 1)), r_min=0.01, r_max=2.0,
                         theiler=1)
    slopes = local_slopes(cs)
    assert np.all(np.isnan(slopes[cs.radii < 0.5]))  # only the distances 0 and 1 occur
