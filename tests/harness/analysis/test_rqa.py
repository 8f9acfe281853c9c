"""RQA: a hand-made matrix worked by hand, streaming = dense, exact rate selection,
and the expected extremes of periodic and random data."""
import numpy as np
import pytest

from harness.analysis import (FixedRecurrenceRate, Metric, RecurrenceThreshold,
                              average_diagonal_line, counts_from_matrix, determinism, divergence,
                              embed, entropy, laminarity, max_diagonal_line, max_vertical_line,
                              recurrence_counts, recurrence_rate, rqa, rqa_from_counts,
                              threshold_for_rate, trapping_time, trend)
from harness.analysis import _rqa_kernels as K
from harness.analysis._metrics import to_raw

# Hand-made symmetric 8 x 8 recurrence matrix, given by its upper-triangle recurrences:
#   offset k=1: (0,1) (1,2) (2,3) . (4,5) (5,6) .   -> diagonal lines of length 3 and 2
#   offset k=2: (0,2) (1,3) . . . (5,7)             -> lengths 2 and 1
#   offset k=3: . . . . (4,7)                       -> length 1
# Theiler 1 (LOI excluded). Lines in the full matrix (both triangles):
#   P(1) = 4, P(2) = 4, P(3) = 2; sum l P(l) = 4 + 8 + 6 = 18 = number of recurrences.
#   RR  = 18 / (N - w)(N - w + 1) = 18 / 56
#   DET = (2*4 + 3*2) / 18 = 14/18;  L = 14 / 6;  Lmax = 3;  DIV = 1/3
#   ENT over l >= 2: p = (4/6, 2/6) -> -(2/3 log2 2/3 + 1/3 log2 1/3) = 0.918296 bits
# Vertical lines, column by column (rows of recurrent entries, LOI excluded):
#   c0 {1,2}: 2 | c1 {0},{2,3}: 1,2 | c2 {0,1},{3}: 2,1 | c3 {1,2}: 2 | c4 {5},{7}: 1,1
#   c5 {4},{6,7}: 1,2 | c6 {5}: 1 | c7 {4,5}: 2   -> P(1) = 6, P(2) = 6 (sum v P = 18)
#   LAM = 12/18;  TT = 12/6 = 2;  Vmax = 2
# TND: diagonal rates RR_k = 5/7, 3/6, 1/5, 0, 0, 0 for k = 1..6 (k < N - ceil(N/10) = 7);
#   slope = sum (k - 3.5) RR_k / sum (k - 3.5)^2 = -2.635714 / 17.5 = -0.150612
# With Theiler 0 the LOI joins RR and the vertical lines (never the diagonal lines):
#   RR = 26/64; verticals c0 3 | c1 4 | c2 4 | c3 3 | c4 2,1 | c5 4 | c6 2 | c7 2,1
#   -> P(1) = 2, P(2) = 3, P(3) = 2, P(4) = 3; LAM = 24/26, TT = 24/8 = 3, Vmax = 4
UPPER = [(0, 1), (1, 2), (2, 3), (4, 5), (5, 6), (0, 2), (1, 3), (5, 7), (4, 7)]


def hand_matrix(with_loi: bool):
    r = np.eye(8, dtype=np.uint8) if with_loi else np.zeros((8, 8), dtype=np.uint8)
    for i, j in UPPER:
        r[i, j] = r[j, i] = 1
    return r


def test_hand_made_matrix_measures_match_the_hand_computation():
    c = counts_from_matrix(hand_matrix(with_loi=True), theiler=1)
    assert recurrence_rate(c) == pytest.approx(18 / 56)
    assert determinism(c, lmin=2) == pytest.approx(14 / 18)
    assert average_diagonal_line(c, lmin=2) == pytest.approx(14 / 6)
    assert max_diagonal_line(c) == 3
    assert divergence(c) == pytest.approx(1 / 3)
    assert entropy(c, lmin=2) == pytest.approx(0.9182958340544896)
    assert laminarity(c, lmin=2) == pytest.approx(12 / 18)
    assert trapping_time(c, lmin=2) == pytest.approx(2.0)
    assert max_vertical_line(c) == 2
    assert trend(c) == pytest.approx(-2.635714285714 / 17.5)


def test_hand_made_matrix_with_theiler_zero_counts_the_loi_in_rr_and_vertical_lines():
    c = counts_from_matrix(hand_matrix(with_loi=True), theiler=0)
    assert recurrence_rate(c) == pytest.approx(26 / 64)
    assert determinism(c, lmin=2) == pytest.approx(14 / 18)  # the LOI is no diagonal line
    np.testing.assert_array_equal(c.vertical[:5], [0, 2, 3, 2, 3])
    assert laminarity(c, lmin=2) == pytest.approx(24 / 26)
    assert trapping_time(c, lmin=2) == pytest.approx(3.0)
    assert max_vertical_line(c) == 4


def test_lmin_three_keeps_only_the_two_long_diagonals():
    c = counts_from_matrix(hand_matrix(with_loi=False), theiler=1)
    assert determinism(c, lmin=3) == pytest.approx(6 / 18)
    assert entropy(c, lmin=3) == pytest.approx(0.0)  # a single length: no uncertainty
    assert np.isnan(trapping_time(c, lmin=3))  # no vertical line of length >= 3


@pytest.mark.parametrize("metric", list(Metric))
@pytest.mark.parametrize("theiler", [0, 1, 4])
def test_streaming_kernel_equals_the_dense_matrix_count(metric, theiler, rng):
    for n in (7, 40, 151):
        x = rng.normal(size=(n, 2)).cumsum(axis=0) * 0.3
        dense = counts_from_matrix(K.dense_recurrence_matrix(x, to_raw(0.8, metric), theiler,
                                                             metric.code), theiler=theiler)
        stream = recurrence_counts(x, 0.8, theiler=theiler, metric=metric)
        np.testing.assert_array_equal(stream.diagonal, dense.diagonal)
        np.testing.assert_array_equal(stream.vertical, dense.vertical)
        assert stream.n_recurrences == dense.n_recurrences
        assert stream.n_admissible == dense.n_admissible
        np.testing.assert_allclose(stream.offset_rate, dense.offset_rate, equal_nan=True)


@pytest.mark.parametrize("metric", list(Metric))
@pytest.mark.parametrize("theiler", [0, 1, 5])
@pytest.mark.parametrize("rr", [0.01, 0.2, 0.6])
def test_fixed_recurrence_rate_threshold_is_the_exact_order_statistic(metric, theiler, rr, rng):
    x = rng.normal(size=(500, 3))
    eps = threshold_for_rate(x, rr, theiler=theiler, metric=metric)
    n, kmin = 500, max(theiler, 1)
    i, j = np.triu_indices(n, k=kmin)
    d = (np.linalg.norm(x[i] - x[j], axis=1) if metric is Metric.EUCLIDEAN
         else np.abs(x[i] - x[j]).max(axis=1))
    n_upper = i.size
    rank = int(np.ceil((rr * n * n - n) / 2) if theiler == 0 else np.ceil(rr * n_upper))
    assert eps == pytest.approx(np.sort(d)[rank - 1], rel=1e-12)
    got = recurrence_rate(recurrence_counts(x, eps, theiler=theiler, metric=metric))
    assert got == pytest.approx(rr, abs=2.0 / n_upper)


def test_periodic_signal_is_fully_deterministic_and_noise_is_not(rng):
    # Marwan et al., Phys. Rep. 438 (2007) 237, doi:10.1016/j.physrep.2006.11.001, Sec. 3:
    # periodic motion gives long diagonal lines only (DET -> 1, Lmax ~ N), uncorrelated
    # noise gives isolated points (DET and LAM near the chance level, short lines).
    t = np.arange(3000)
    sine = embed(np.sin(2 * np.pi * t / 50.3), 2, 12)
    noise = embed(rng.normal(size=3000), 2, 12)
    a = rqa(sine, FixedRecurrenceRate(0.05), theiler=1, lmin=2)
    b = rqa(noise, FixedRecurrenceRate(0.05), theiler=1, lmin=2)
    assert a.DET > 0.99 and b.DET < 0.25
    assert a.Lmax > 2500 and b.Lmax < 10
    assert a.L > 20 * b.L
    assert b.LAM < 0.25
    assert a.ENT > b.ENT  # long lines of many lengths vs lines of one or two samples


def test_periodic_signal_recurs_more_than_chaotic_at_the_same_threshold(lorenz_states):
    # The paper's Table 3 orderings: periodic RR and DET above the chaotic ones.
    t = np.arange(6000)
    x_chaos = lorenz_states[:6000:, 0]
    x_per = np.sin(2 * np.pi * t / 77.0) * np.std(x_chaos) * np.sqrt(2)
    eps = 0.1 * np.std(x_chaos)
    chaos = rqa(embed(x_chaos, 3, 16), RecurrenceThreshold(eps), theiler=1)
    per = rqa(embed(x_per, 3, 16), RecurrenceThreshold(eps), theiler=1)
    assert per.RR > chaos.RR
    assert per.DET >= chaos.DET


def test_rqa_result_carries_its_settings(rng):
    res = rqa(rng.normal(size=(200, 2)), RecurrenceThreshold(0.5), theiler=3, lmin=4,
              metric=Metric.MAX)
    assert (res.eps, res.theiler, res.lmin, res.metric, res.n_points) == (0.5, 3, 4, "max", 200)
    assert set(res.measures()) == {"RR", "DET", "L", "Lmax", "DIV", "ENT", "TND", "LAM", "TT",
                                   "Vmax"}


@pytest.mark.parametrize("bad, word", [(0.0, "eps"), (-1.0, "eps")])
def test_recurrence_threshold_rejects_non_positive_eps(bad, word):
    with pytest.raises(ValueError, match=word):
        RecurrenceThreshold(bad)


def test_fixed_rate_rejects_rates_outside_the_unit_interval():
    with pytest.raises(ValueError, match="rr"):
        FixedRecurrenceRate(1.5)


def test_counts_from_matrix_rejects_non_square_input():
    with pytest.raises(ValueError, match="square"):
        counts_from_matrix(np.zeros((3, 4)))


def test_recurrence_image_block_density_preserves_the_recurrence_rate(rng):
    from harness.analysis.recurrence import recurrence_image
    x = rng.normal(size=(400, 2))
    img = recurrence_image(x, 0.7, size=400, theiler=0)
    dense = K.dense_recurrence_matrix(x, 0.49, 0, 0)
    np.testing.assert_allclose(img, dense)  # one pixel per entry: the matrix itself
    small = recurrence_image(x, 0.7, size=40, theiler=0)
    assert small.shape == (40, 40)
    assert small.mean() == pytest.approx(dense.mean(), rel=1e-12)  # equal blocks of 10 x 10


@pytest.mark.parametrize("metric", list(Metric))
def test_histogram_fallback_of_the_rate_selection_is_exact_too(metric, rng, monkeypatch):
    # Force the path taken when the subsample's tight bracket misses the rank.
    from harness.analysis import recurrence
    monkeypatch.setattr(recurrence, "_tight_select", lambda *a: None)
    x = rng.normal(size=(400, 2))
    i, j = np.triu_indices(400, k=1)
    d = (np.linalg.norm(x[i] - x[j], axis=1) if metric is Metric.EUCLIDEAN
         else np.abs(x[i] - x[j]).max(axis=1))
    for rr in (0.003, 0.1, 0.9):
        eps = threshold_for_rate(x, rr, theiler=1, metric=metric)
        assert eps == pytest.approx(np.sort(d)[int(np.ceil(rr * i.size)) - 1], rel=1e-12)


@pytest.mark.parametrize("theiler", [1, 3])
def test_parallel_bands_give_the_serial_sweep_counts_for_any_band_edges(theiler, rng):
    # Runs crossing band edges (diagonal, vertical, and spanning whole bands) must join.
    for trial in range(40):
        n = int(rng.integers(8, 90))
        x = rng.normal(size=(n, 2)).cumsum(axis=0) * rng.uniform(0.05, 0.5)
        cuts = np.sort(rng.choice(np.arange(1, n), size=int(rng.integers(1, 5)), replace=False))
        bounds = np.concatenate(([0], cuts, [n])).astype(np.int64)
        for metric in (0, 1):
            serial = K.line_histograms(x, 0.6, theiler, metric)
            banded = K.line_histograms_banded(x, 0.6, theiler, metric, bounds)
            for a, b in zip(serial, banded):
                np.testing.assert_array_equal(a, b)


def test_band_edges_split_the_pairs_evenly():
    from harness.analysis.recurrence import band_bounds
    edges = band_bounds(10_000, 1, 2)
    rows = np.arange(10_000)
    pairs = np.maximum(10_000 - rows - 1, 0)
    first, second = pairs[edges[0]:edges[1]].sum(), pairs[edges[1]:edges[2]].sum()
    assert abs(first - second) / (first + second) < 1e-3


def test_compacting_the_selection_buffer_in_place_keeps_every_value_in_order(rng):
    # Rows nearly full make a row's values overlap the place they move to.
    from harness.analysis.recurrence import compact_rows
    for trial in range(30):
        buf = rng.normal(size=(16, 50))
        count = rng.integers(0, 51, size=16)
        want = np.concatenate([buf[c, :count[c]] for c in range(16)])
        got = compact_rows(buf, count)
        np.testing.assert_array_equal(got, want)
        assert np.shares_memory(got, buf)
