"""Divergence kernels of the LLE estimators against brute force in numpy."""
import numpy as np
import pytest

from harness.analysis import Metric, embed, lle_kantz, lle_rosenstein, systems
from harness.analysis import _divergence as dv


def brute_distances(pts, i, metric):
    diff = np.abs(pts - pts[i])
    return diff.max(axis=1) if metric is Metric.MAX else np.sqrt((diff ** 2).sum(axis=1))


def brute_kantz(pts, queries, eps, theiler, horizon, metric):
    """Kantz's S(k) by brute force: all pairs within eps, mean distance per step, log."""
    n_search = pts.shape[0] - horizon
    sums, counts = np.zeros(horizon + 1), np.zeros(horizon + 1, dtype=int)
    w = max(theiler, 1)
    for i in queries:
        d = brute_distances(pts[:n_search], i, metric)
        js = np.nonzero((d <= eps) & (np.abs(np.arange(n_search) - i) >= w))[0]
        if js.size == 0:
            continue
        mean = np.array([brute_distances(pts, i + k, metric)[js + k].mean()
                         for k in range(horizon + 1)])
        ok = mean > 0
        sums[ok] += np.log(mean[ok])
        counts[ok] += 1
    return sums / np.maximum(counts, 1), counts


def brute_rosenstein(pts, theiler, horizon, metric):
    n_search = pts.shape[0] - horizon
    logs = np.zeros(horizon + 1)
    counts = np.zeros(horizon + 1, dtype=int)
    for i in range(n_search):
        d = brute_distances(pts[:n_search], i, metric)
        d[np.abs(np.arange(n_search) - i) < max(theiler, 1)] = np.inf
        j = int(np.argmin(d))
        diff = np.abs(pts[i:i + horizon + 1] - pts[j:j + horizon + 1])
        dk = diff.max(axis=1) if metric is Metric.MAX else np.sqrt((diff ** 2).sum(axis=1))
        logs[dk > 0] += np.log(dk[dk > 0])
        counts[dk > 0] += 1
    return logs / np.maximum(counts, 1), counts


@pytest.mark.parametrize("metric", [Metric.EUCLIDEAN, Metric.MAX])
@pytest.mark.parametrize("dim, delay", [(1, 1), (2, 3), (3, 5), (4, 2)])
def test_kantz_curve_equals_brute_force(metric, dim, delay):
    x = systems.lorenz(1500, dt=0.02)[:, 0]
    pts = embed(x, dim, delay)
    eps = 1.5 if dim > 1 else 0.2
    # the references lle_kantz draws from this generator (sorted, without replacement)
    queries = np.sort(np.random.default_rng(20240611).choice(pts.shape[0] - 10, size=60,
                                                             replace=False))
    want, want_counts = brute_kantz(np.array(pts), queries, eps, 7, 10, metric)
    curve = lle_kantz(pts, eps=eps, theiler=7, horizon=10, metric=metric, n_ref=60,
                      rng=np.random.default_rng(20240611))
    np.testing.assert_array_equal(curve.counts, want_counts)
    np.testing.assert_allclose(curve.log_divergence, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("metric", [Metric.EUCLIDEAN, Metric.MAX])
def test_rosenstein_curve_equals_brute_force(metric):
    pts = systems.henon(600)
    want, want_counts = brute_rosenstein(pts, 3, 8, metric)
    curve = lle_rosenstein(pts, theiler=3, horizon=8, metric=metric)
    np.testing.assert_array_equal(curve.counts, want_counts)
    np.testing.assert_allclose(curve.log_divergence, want, rtol=1e-12, atol=1e-12)


def test_column_view_of_a_delay_embedding_is_the_series_itself():
    x = np.sin(np.arange(200) * 0.1)
    pts = embed(x, 4, 7)
    flat, off = dv.as_columns(pts)
    assert np.shares_memory(flat, pts)
    np.testing.assert_array_equal(flat[np.arange(pts.shape[0])[:, None] + off], pts)


@pytest.mark.parametrize("layout", ["C", "F", "columns 0 and 2", "reversed"])
def test_column_view_of_any_layout_reads_the_same_points(layout, rng):
    a = rng.standard_normal((50, 3))
    pts = {"C": a, "F": np.asfortranarray(a), "columns 0 and 2": a[:, ::2],
           "reversed": a[::-1]}[layout]
    flat, off = dv.as_columns(pts)
    np.testing.assert_array_equal(flat[np.arange(pts.shape[0])[:, None] + off], pts)
    assert not flat.flags.writeable


def test_kantz_does_not_depend_on_the_memory_layout_of_the_points(lorenz_states):
    states = lorenz_states[:5000]
    kw = dict(eps=1.0, theiler=50, horizon=30)
    c = lle_kantz(states, **kw)
    f = lle_kantz(np.asfortranarray(states), **kw)
    np.testing.assert_array_equal(c.counts, f.counts)
    np.testing.assert_allclose(c.log_divergence, f.log_divergence, rtol=1e-13)


def test_rosenstein_log_sum_by_products_equals_the_sum_of_logs_over_extreme_scales(rng):
    # Squared distances from 1e-140 to 1e140: the product path, its exponent extraction
    # and the direct logs of factors beyond 2**+-PRODUCT_EXP all take part.
    n, horizon = 400, 5
    flat = np.concatenate([np.zeros(n + horizon + 1),
                           10.0 ** rng.uniform(-70, 70, n + horizon + 1)])
    flat.setflags(write=False)
    off = np.zeros(1, dtype=np.int64)
    queries = np.arange(n, dtype=np.int64)
    partners = queries + n + horizon + 1
    partners[::7] = -1  # no partner: skipped
    sums, counts = dv.rosenstein_sums(flat, off, queries, partners, 0, horizon)
    keep = partners >= 0
    d = np.abs(flat[queries[keep, None] + np.arange(horizon + 1)]
               - flat[partners[keep, None] + np.arange(horizon + 1)])
    np.testing.assert_array_equal(counts, keep.sum())
    np.testing.assert_allclose(sums, np.log(d).sum(axis=0), rtol=1e-12)


def test_slab_grid_holds_every_point_once_sorted_by_the_slab_coordinate_in_each_box(rng):
    pts = embed(rng.standard_normal(3000).cumsum(), 3, 4)
    flat, off = dv.as_columns(pts)
    g = dv.slab_grid(flat, off, 2500, eps=0.8)
    np.testing.assert_array_equal(np.sort(g.order), np.arange(2500))
    np.testing.assert_array_equal(g.axes, [1])  # only the slab coordinate is stored
    np.testing.assert_array_equal(g.coords, pts[g.order][:, g.axes])
    for b in range(g.starts.shape[0] - 1):
        assert np.all(np.diff(g.coords[g.starts[b]:g.starts[b + 1], 0]) >= 0)


def brute_nearest(pts, n, i, theiler, metric):
    """Lowest-index nearest admissible neighbour among the first n points (-1 if none)."""
    d = brute_distances(pts[:n], i, metric)
    d[np.abs(np.arange(n) - i) < max(theiler, 1)] = np.inf
    j = int(np.argmin(d))  # the first of equally near points
    return (j, d[j]) if np.isfinite(d[j]) else (-1, np.inf)


@pytest.mark.parametrize("metric", [Metric.EUCLIDEAN, Metric.MAX])
@pytest.mark.parametrize("dim", [1, 2, 3, 5])
@pytest.mark.parametrize("data", ["continuous", "integers"])
def test_slab_nearest_neighbour_equals_brute_force_ties_to_the_lowest_index(metric, dim, data,
                                                                            rng):
    # integers: few distinct values, so crowded boxes (merge-sorted) and many exact ties
    n = 1500
    x = rng.standard_normal(n + 20).cumsum() if data == "continuous" else \
        rng.integers(0, 4, n + 20).astype(float)
    pts = embed(x, dim, 3)
    n_grid = pts.shape[0] - 5
    flat, off = dv.as_columns(pts)
    g = dv.slab_grid(flat, off, n_grid, None)
    queries = np.arange(0, n_grid, 7, dtype=np.int64)
    idx, raw = dv.slab_nearest(flat, off, queries, g.arrays, 4, metric.code)
    want = [brute_nearest(np.array(pts), n_grid, i, 4, metric) for i in queries]
    np.testing.assert_array_equal(idx, [j for j, _ in want])
    scale = 1.0 if metric is Metric.MAX else 2.0  # raw = squared distance for Euclidean
    np.testing.assert_allclose(raw, [d ** scale for _, d in want], rtol=1e-12)


def test_crowded_boxes_are_sorted_by_the_slab_coordinate_too(rng):
    pts = embed(rng.integers(0, 3, 5000).astype(float) + 1e-3 * rng.standard_normal(5000), 3, 2)
    flat, off = dv.as_columns(pts)
    g = dv.slab_grid(flat, off, 4000, eps=0.5)
    sizes = np.diff(g.starts)
    assert sizes.max() > 300  # crowded: the Shell sort's larger gaps take part
    np.testing.assert_array_equal(np.sort(g.order), np.arange(4000))
    np.testing.assert_array_equal(g.coords, pts[g.order][:, g.axes])
    for b in np.nonzero(sizes > 1)[0]:
        assert np.all(np.diff(g.coords[g.starts[b]:g.starts[b + 1], 0]) >= 0)
