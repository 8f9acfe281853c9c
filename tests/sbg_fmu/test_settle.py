"""The early end of the atlas's transient (sbg_fmu.settle, batch.sweep_step_lanes with settle_tol > 0)."""
from __future__ import annotations

import numpy as np
import pytest

from harness.atlas import AtlasGrid, AtlasOptions, Axis, run_atlas
from sbg_fmu import settle

TOL = 1e-10


def _buffer(returns: np.ndarray) -> tuple[np.ndarray, int]:
    """A settle buffer holding ``returns`` (n, 2) as consecutive return numbers 1..n."""
    z = np.zeros((settle.BUFFER, 2))
    for n, r in enumerate(returns, start=1):
        z[(n - 1) % settle.BUFFER] = r
    return z, len(returns)


def _first_settled(returns: np.ndarray, max_period: int = 64, tol: float = TOL):
    """``(count, period, bound)`` at the first return at which the test reports a period, or None."""
    z = np.zeros((settle.BUFFER, 2))
    for n, r in enumerate(returns, start=1):
        z[(n - 1) % settle.BUFFER] = r
        period, bound = settle.settled_period(z, n, max_period, tol, 1.0, 1.0)
        if period:
            return n, period, bound
    return None


def _deviation(n: int, rho: float, angle: float) -> np.ndarray:
    """A rotating contraction: ``rho`` per mesh period, ``angle`` [rad] per period, ellipse 0.3 x 0.6."""
    k = np.arange(n)
    return 0.3 * rho ** k[:, None] * np.column_stack([np.cos(angle * k), 2.0 * np.sin(angle * k)])


def _orbit(n: int, period: int, rho: float, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """Returns approaching a P-periodic cycle, and their deviation from it."""
    cycle = np.random.default_rng(3).uniform(-1.0, 1.0, size=(period, 2))
    dev = _deviation(n, rho, angle)
    return cycle[np.arange(n) % period] + dev, dev


@pytest.mark.parametrize("period, rho, angle", [(1, 0.94, 3.0), (2, 0.9, 1.1), (3, 0.97, 0.4), (8, 0.95, 2.5)])
def test_converging_orbit_settles_on_its_period_within_the_bound(period, rho, angle):
    """The test reports a period of the orbit (its least period, or a multiple when the approach
    turns by about half a turn per period: then the period-2P residuals shrink first), and each of
    the last P returns (those a settled lane continues from) lies within the reported bound (at
    most the tolerance) of the cycle."""
    returns, dev = _orbit(1500, period, rho, angle)
    found = _first_settled(returns)
    assert found is not None
    count, p, bound = found
    assert p % period == 0 and p <= 2 * period
    assert np.max(np.abs(dev[count - p:count])) <= bound <= TOL


def test_rounding_floor_and_slow_contraction_do_not_settle():
    """Residuals that stall above the tolerance, or shrink too slowly to bound, never settle."""
    rng = np.random.default_rng(0)
    floor = np.full((1200, 2), 0.5) + rng.normal(scale=1e-11, size=(1200, 2))  # stalls at ~1e-11 > tol/99
    assert _first_settled(floor) is None
    slow, _ = _orbit(1200, 1, 0.999, 2.0)  # still 1e-1 away after 1200 periods
    assert _first_settled(slow) is None


def test_a_run_already_at_its_rounding_floor_settles_with_the_slowest_accepted_bound():
    """Returns that repeat to 1e-14 from the start (a point continuing on the orbit it is on): no
    contraction can be measured, but the residuals are below tol/200, so the bound of the slowest
    accepted contraction, 2 R1 / (1 - 0.99), is within tol."""
    rng = np.random.default_rng(1)
    floor = np.full((200, 2), 0.5) + rng.normal(scale=1e-14, size=(200, 2))
    count, period, bound = _first_settled(floor)
    assert period == 1 and count == 2 * settle.MIN_BLOCK + 1 and bound <= TOL
    assert np.max(np.abs(floor - 0.5)) <= bound


def test_chaotic_and_quasi_periodic_sequences_never_settle():
    n = 3000
    x = np.empty(n)
    x[0] = 0.3
    for k in range(1, n):  # the logistic map at r = 3.9 (chaotic)
        x[k] = 3.9 * x[k - 1] * (1.0 - x[k - 1])
    assert _first_settled(np.column_stack([x, np.roll(x, 1)])) is None
    k = np.arange(n)  # rotation by the golden mean on a circle (quasi-periodic), and near 1/3
    for omega in ((np.sqrt(5.0) - 1.0) / 2.0, 1.0 / 3.0 + 1e-7):
        angle = 2.0 * np.pi * omega * k
        assert _first_settled(np.column_stack([np.cos(angle), np.sin(angle)])) is None


def _row(data_set, torque, ratios, tol, jumps=4, transient=1000, record=200):
    grid = AtlasGrid(Axis("omega_ratio", ratios[0], ratios[-1], len(ratios)), Axis("torque", torque, torque, 1),
                     data_set=data_set)
    return run_atlas(grid, AtlasOptions(transient=transient, record=record, keep_poincare=record,
                                        settle_tol=tol, settle_jumps=jumps)).isel(torque=0)


def test_extrapolation_of_a_linear_approach_lands_on_the_cycle():
    """A rotating linear approach (the model is exact there): one jump lands on the fixed point to
    rounding, with the approach's contraction as the model's spectral radius."""
    for period, rho, angle in ((1, 0.94, 3.0), (2, 0.9, 1.1), (3, 0.97, 0.4)):
        returns, dev = _orbit(400, period, rho, angle)
        out = np.zeros(2)
        for n in range(3 * period + 1, 400):  # the first return at which it extrapolates
            z, count = _buffer(returns[:n])
            p, radius = settle.extrapolated_orbit(z, count, 64, 1.0, 1.0, out)
            if p:
                break
        assert p % period == 0 and n < 200
        cycle = returns[n - 1] - dev[n - 1]
        assert np.max(np.abs(out - cycle)) <= 1e-12
        assert abs(radius - rho ** p) <= 1e-6


def test_extrapolation_refuses_a_growing_or_large_residual():
    z, count = _buffer(_orbit(40, 1, 1.05, 2.0)[0] * 1e-4)  # small but growing
    assert settle.extrapolated_orbit(z, count, 64, 1.0, 1.0, np.zeros(2))[0] == 0
    z, count = _buffer(_orbit(40, 1, 0.9, 2.0)[0])  # contracting but far from the cycle (0.3 x 0.9^40)
    assert settle.extrapolated_orbit(z, count, 64, 1.0, 1.0, np.zeros(2))[0] == 0


@pytest.mark.parametrize("jumps", [0, 4])
def test_periodic_point_ends_its_transient_early_and_matches_the_full_transient(jumps):
    """Event-free 1T points (250 N m): the settled run stops well before 1000 periods (with the
    extrapolation jumps after at most 150), and its Poincaré samples and statistics equal the full
    transient's within the bound."""
    ratios = (2.5, 2.75, 3.0)
    full = _row("paper_tables_gte", 250.0, ratios, 0.0)
    early = _row("paper_tables_gte", 250.0, ratios, TOL, jumps)
    assert np.all(full.transient_periods.values == 1000)
    assert np.all(early.transient_periods.values < (150 if jumps else 600))
    assert np.array_equal(full.period.values, early.period.values) and np.all(full.period.values == 1)
    for name in ("poincare_dte_bar", "poincare_dte_bar_rate"):
        assert np.max(np.abs(full[name].values - early[name].values)) <= TOL
    for name in ("rms_dte_bar", "mean_dte_bar", "std_dte_bar", "p2p_dte_bar", "separation_fraction"):
        assert np.max(np.abs(full[name].values - early[name].values)) <= 10 * TOL, name


@pytest.mark.parametrize("data_set, torque, ratio, regime", [
    ("paper_study_gte", 89.5, 1.9, "chaotic"),
])
def test_chaotic_or_quasi_periodic_point_runs_the_whole_transient_bit_for_bit(data_set, torque, ratio, regime):
    full = _row(data_set, torque, (ratio,), 0.0)
    early = _row(data_set, torque, (ratio,), TOL)
    codes = ("periodic", "quasi-periodic", "chaotic", "aperiodic", "unbounded")
    assert codes[int(full.regime.values[0, 0])] == regime
    assert np.all(early.transient_periods.values == 1000)
    for name in ("regime", "poincare_dte_bar", "poincare_dte_bar_rate", "rms_dte_bar", "std_dte_bar"):
        np.testing.assert_array_equal(full[name].values, early[name].values)


@pytest.mark.parametrize("ratio, period", [(2.1, 3), (2.35, 2)])
@pytest.mark.parametrize("transient", [400, 401])
def test_settled_point_leaves_the_orbit_point_of_the_full_transient(ratio, period, transient):
    """The same speed twice (paper_study_gte, 89.5 N m): the second point continues from the state
    the first left; with a settled first point (its record aligned and rebuilt from P periods) that
    state is the full run's orbit point, so the second point's samples agree one by one, not only up
    to the orbit's phase."""
    full = _row("paper_study_gte", 89.5, (ratio, ratio), 0.0, transient=transient)
    early = _row("paper_study_gte", 89.5, (ratio, ratio), TOL, transient=transient)
    assert np.all(full.period.values == period) and np.all(early.transient_periods.values < transient)
    for name in ("poincare_dte_bar", "poincare_dte_bar_rate"):
        for direction, second in ((0, 1), (1, 0)):  # the backward row runs the columns reversed
            diff = full[name].values[direction, second] - early[name].values[direction, second]
            assert np.max(np.abs(diff)) <= 1e-11
