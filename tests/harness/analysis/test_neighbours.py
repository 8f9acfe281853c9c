"""Box-assisted nearest neighbours equal brute force (identity), with Theiler window."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from harness.analysis import _neighbours as nb
from harness.analysis._metrics import from_raw
from harness.analysis.options import Metric


def brute_nearest(x, i, theiler, metric):
    d = (np.linalg.norm(x - x[i], axis=1) if metric is Metric.EUCLIDEAN
         else np.abs(x - x[i]).max(axis=1))
    w = max(theiler, 1)
    d[max(0, i - w + 1): i + w] = np.inf
    return d.min()


@pytest.mark.parametrize("metric", list(Metric))
@pytest.mark.parametrize("dim", [1, 2, 4])
@pytest.mark.parametrize("theiler", [0, 7])
def test_grid_nearest_neighbour_distance_equals_brute_force(metric, dim, theiler, rng):
    x = rng.normal(size=(3000, dim)).cumsum(axis=0) * 0.1
    g = nb.build_grid(x, x.shape[0])
    q = np.arange(0, 3000, 11)
    idx, raw = nb.nearest_neighbours(x, q, g.arrays, theiler, metric.code)
    want = np.array([brute_nearest(x, i, theiler, metric) for i in q])
    np.testing.assert_allclose(from_raw(raw, metric), want, rtol=1e-12)
    assert np.all(np.abs(idx - q) >= max(theiler, 1))


@settings(max_examples=25, deadline=None)
@given(n=st.integers(5, 60), dim=st.integers(1, 3), theiler=st.integers(0, 3),
       seed=st.integers(0, 10_000))
def test_grid_nearest_neighbour_is_exact_for_arbitrary_small_clouds(n, dim, theiler, seed):
    x = np.random.default_rng(seed).integers(0, 4, size=(n, dim)).astype(float)  # many ties
    g = nb.build_grid(x, n)
    q = np.arange(n, dtype=np.int64)
    idx, raw = nb.nearest_neighbours(x, q, g.arrays, theiler, Metric.MAX.code)
    want = np.array([brute_nearest(x, i, theiler, Metric.MAX) for i in q])
    np.testing.assert_array_equal(raw, want)


@pytest.mark.parametrize("dim", [1, 3])
def test_points_are_boxed_in_index_order_within_each_box(dim, rng):
    # The counting sort must give what a stable sort of the box keys gives.
    x = rng.normal(size=(5000, dim))
    g = nb.build_grid(x, x.shape[0])
    lo0, lo1, c0, c1 = g.geometry
    n0, n1, a0, a1 = g.shape
    k0 = np.clip(((x[:, a0] - lo0) / c0).astype(np.int64), 0, n0 - 1)
    k1 = np.zeros_like(k0) if n1 == 1 else np.clip(((x[:, a1] - lo1) / c1).astype(np.int64), 0, n1 - 1)
    keys = k0 * n1 + k1
    np.testing.assert_array_equal(g.order, np.argsort(keys, kind="stable"))
    np.testing.assert_array_equal(g.starts, np.concatenate([[0], np.cumsum(np.bincount(keys, minlength=n0 * n1))]))
