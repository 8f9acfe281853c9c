"""Detector primitives on hand-made series with known answers: peaks, bands, cascades, regime-matched cases."""
from __future__ import annotations

import numpy as np
import pytest

from harness import regimes as R
from harness.sweep import PointResult, SweepResult, SweepSpec
from harness.spec import ModelSpec


def test_a_peak_is_a_local_maximum_never_an_end_point_and_needs_a_quarter_over_its_base():
    r = np.linspace(0.0, 1.0, 11)
    rising = r + 1.0
    assert R.peaks(r, rising) == []  # the largest value is the last point: no peak
    bump = np.full(11, 1.0)
    bump[5] = 1.3
    (p,) = R.peaks(r, bump)
    assert p.ratio == pytest.approx(0.5) and p.over_base == pytest.approx(1.3)
    bump[5] = 1.2
    assert R.peaks(r, bump) == []  # 1.2 x its base < 1.25


def test_a_band_counts_its_grid_points_at_the_best_shift_within_the_tolerance():
    r = np.round(np.arange(0.0, 1.0001, 0.01), 10)
    mask = (r >= 0.45) & (r <= 0.65)
    exact = R.band(r, mask, 0.45, 0.65, 0.0, 0.01)
    assert exact.fraction == 1.0 and exact.points == 21 and exact.shift == 0.0
    moved = R.band(r, mask, 0.40, 0.60, 0.05, 0.01)  # the property sits 0.05 higher: within the tolerance
    assert moved.fraction == 1.0 and moved.shift == pytest.approx(0.05)
    far = R.band(r, mask, 0.10, 0.30, 0.05, 0.01)
    assert far.fraction == 0.0


def test_cascades_chain_doublings_of_one_branch_only():
    dbl = [(2.46, 1, 2), (2.29, 2, 4), (2.10, 4, 8), (2.05, 8, 16), (1.95, 3, 6), (2.04, 16, 32)]
    chains = R.cascades(dbl)
    assert [d[0] for d in chains[0]] == [2.46, 2.29, 2.10, 2.05, 2.04]
    assert [d[0] for d in chains[1]] == [1.95]


def test_runs_near_assign_a_run_to_the_nearest_band_and_skip_runs_of_fewer_than_three_points():
    runs = [(1.80, 1.87), (2.22, 2.22)]
    centres = {"this": 2.345, "other": 1.965}
    assert R.runs_near(runs, centres, "other", 0.01) == [(1.80, 1.87)]
    assert R.runs_near(runs, centres, "this", 0.01) == []


def _sweep(period, regime, backside):
    spec = SweepSpec(ModelSpec(torque=89.5, backend="direct"), "backward", 1.8, 2.8, 0.01, 10, 3)
    pts = tuple(PointResult(float(r), 2.0, 1.5, 2.5, period(r), regime(r), 0.0, backside(r), np.zeros((3, 4)), b"")
                for r in spec.ratios())
    return SweepResult(spec, pts, "direct", "synthetic", 17987.0)


def test_case_points_are_the_papers_speeds_when_the_regime_matches_else_the_nearest_matching_point():
    s = _sweep(lambda r: 0 if r < 2.0 else 2, lambda r: "chaotic" if r < 2.0 else "periodic",
               lambda r: 0.01 if 2.10 <= r <= 2.15 else 0.0)
    m = R.case_points(s)
    assert m["case_I"]["ratio"] == pytest.approx(1.99) and not m["case_I"]["matched"]
    assert m["case_I"]["at_paper"]["period"] == 2
    assert m["case_II"]["ratio"] == pytest.approx(2.10) and not m["case_II"]["matched"]
    periodic = _sweep(lambda r: 3, lambda r: "periodic", lambda r: 0.01)
    m = R.case_points(periodic)
    assert m["case_I"]["ratio"] is None and m["case_II"]["matched"] and m["case_II"]["ratio"] == pytest.approx(2.09)
    # a chaos test decides which points are chaotic
    assert R.case_points(periodic, chaos_test=lambda p: p.omega_ratio > 2.5)["case_I"]["ratio"] == pytest.approx(2.51)


def test_the_location_tolerance_is_the_rounding_spread_plus_half_a_step():
    assert R.location_tolerance(0.01) == pytest.approx(R.ROUNDING_SPREAD + 0.005)
    assert R.resolves_features(0.005) and not R.resolves_features(0.1)


def test_a_doubling_is_found_across_one_unresolved_point_at_the_flip_only_when_asked():
    r = np.array([2.60, 2.59, 2.58, 2.57, 2.56, 2.55])
    per = np.array([1, 1, 0, 2, 2, 4])
    assert R.doublings(r, per) == [(pytest.approx(2.555), 2, 4)]
    assert R.doublings(r, per, gap=1) == [(pytest.approx(2.58), 1, 2), (pytest.approx(2.555), 2, 4)]
    two_gaps = np.array([1, 0, 0, 2, 2, 2])
    assert R.doublings(r, two_gaps, gap=1) == []  # two unresolved points: a band, not a flip
