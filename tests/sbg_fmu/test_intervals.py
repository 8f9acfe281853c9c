"""Model.advance_intervals (the compiled multi-interval driver) against the per-call loop it replaces."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig
from sbg_fmu.model import SolverError
from sbg_fmu.phase_grid import ALIGNMENT_TOL, MAX_SLOTS_PER_PERIOD, plan_phase
from sbg_fmu.simulate import run_at_speed

LOW_TORQUE = dict(reference_torque=89.5, damping_ratio=0.02, half_backlash=25e-6)
REGIMES = [  # (stiffness, config, omega ratio, regime, backward start), as tests/sbg_fmu/test_phase_grid.py
    ("adaptive", {}, 2.34, "contact", 2.34),
    ("average", LOW_TORQUE, 2.08, "separation", 2.19),
    ("adaptive", LOW_TORQUE, 1.8, "backside", 2.19),
]


def _reach(stiffness, extra, ratio, start) -> Model:
    model = Model(ModelConfig(stiffness_model=stiffness, **({"reference_torque": 179.04} | extra)))
    for r in np.arange(start, ratio - 1e-9, -0.04):  # the backward branch, as the regime tests reach it
        run_at_speed(model, float(r), transient=60, record=3)
    run_at_speed(model, ratio, transient=200, record=3)
    return model


def _twin(model: Model) -> Model:
    """A fresh model (no slot tables yet) in the same state."""
    twin = Model(model.config)
    twin.set_state(model.get_state())
    return twin


def _per_call(model: Model, interval: float, count: int):
    """``count`` calls of Model.advance: end states and statistics."""
    ends, stats = [], []
    for _ in range(count):
        stats.append(tuple(model.advance(interval))[1:])
        ends.append(model.y.copy())
    return np.array(ends), np.array(stats)


def _record_table(rec) -> np.ndarray:
    return np.column_stack((rec.mean_square_dte_bar, rec.min_dte_bar, rec.max_dte_bar, rec.separation_fraction,
                            rec.backside_fraction, rec.events))


@pytest.mark.parametrize("stiffness,extra,ratio,regime,start", REGIMES)
def test_intervals_equal_one_advance_per_period_bit_for_bit(stiffness, extra, ratio, regime, start):
    loop = _reach(stiffness, extra, ratio, start)
    driven = _twin(loop)  # a cold model: the driver first asks for its slot tables
    period = loop.mesh_period()
    ends, stats = _per_call(loop, period, 60)
    rec = driven.advance_intervals(period, 60)
    np.testing.assert_array_equal(rec.y, ends)
    np.testing.assert_array_equal(_record_table(rec), stats)
    np.testing.assert_array_equal(driven.get_state(), loop.get_state())  # time, steps, grid reference
    assert driven.last == loop.last
    assert driven._grid.reference[0] == loop.step_count(period)  # it ran on the grid
    events, separated, backside = stats[:, 5].sum(), stats[:, 3].mean(), stats[:, 4].mean()
    if regime == "contact":
        assert events == 0 and separated == 0.0
    else:  # the transition steps (split step from the slot's phase) are part of the comparison
        assert events >= 60 and separated > 0.05
        assert (backside > 0.05) == (regime == "backside")


def test_run_at_speed_equals_the_per_period_loop_it_replaced():
    model = _reach("average", LOW_TORQUE, 2.08, 2.19)
    reference = _twin(model)
    run = run_at_speed(model, 2.1, transient=100, record=50)
    reference.set_inputs(n_s=reference.gear.omega_ratio_to_rpm(2.1))
    period = reference.mesh_period()
    reference.advance(100 * period)
    points, sums = np.empty((50, 2)), np.zeros(3)
    lo, hi = math.inf, -math.inf
    for k in range(50):
        s = reference.advance(period)
        points[k] = reference.y[0] / reference.gear.half_backlash, reference.dimensionless_rate()
        sums += (s.mean_square_dte_bar, s.separation_fraction, s.backside_fraction)
        lo, hi = min(lo, s.min_dte_bar), max(hi, s.max_dte_bar)
    np.testing.assert_array_equal(run.poincare, points)
    assert (run.rms_dte_bar, run.min_dte_bar, run.max_dte_bar, run.separation_fraction, run.backside_fraction) \
        == (math.sqrt(sums[0] / 50), lo, hi, sums[1] / 50, sums[2] / 50)
    assert run.separation_fraction > 0.05
    np.testing.assert_array_equal(model.get_state(), reference.get_state())


@pytest.mark.parametrize("case", ["off the grid", "free rotation", "new speed"])
def test_intervals_off_the_grid_in_free_rotation_and_after_a_speed_change(case):
    config = ModelConfig(mode="free") if case == "free rotation" else ModelConfig()
    loop = Model(config)
    loop.advance(50 * loop.mesh_period())
    if case == "new speed":  # other slot tables: the driver stops, Model rebuilds them, the driver goes on
        loop.set_inputs(n_s=loop.inputs["n_s"] * 0.7)
    driven = Model(config)
    driven.advance(50 * driven.mesh_period())
    driven.set_state(loop.get_state())
    interval = loop.mesh_period() * (0.37 if case == "off the grid" else 1.0)
    ends, stats = _per_call(loop, interval, 25)
    rec = driven.advance_intervals(interval, 25)
    np.testing.assert_array_equal(rec.y, ends)
    np.testing.assert_array_equal(_record_table(rec), stats)
    np.testing.assert_array_equal(driven.get_state(), loop.get_state())
    if case == "free rotation":
        assert np.ptp(ends[:, 3]) > 0.0  # the speed is a state: each interval's step count is taken afresh
    elif case == "off the grid":  # the general stepper; the grid of the 50 whole periods before stays
        assert driven._grid.builds == 1 and driven._grid.reference[0] == loop.step_count(loop.mesh_period())
    else:
        assert driven._grid.builds == 2 and driven._grid.reference[0] == loop.step_count(interval)


def test_a_diverging_interval_is_refused_with_the_state_and_grid_restored():
    model = Model(ModelConfig())
    model.advance(10 * model.mesh_period())
    before = model.get_state()
    model.set_inputs(T_m=1.7e308, n_s=model.inputs["n_s"] * 0.5)  # T_m / (r_p a) overflows
    with pytest.raises(SolverError, match="non-finite"):
        model.advance_intervals(model.mesh_period(), 5)
    after = model.get_state()
    keep = [0, 1, 2, 4, 5]  # DTE, its rate, pinion angle, time, steps; the speed is the new input, as in advance
    np.testing.assert_array_equal(after[keep], before[keep])
    assert after[3] == after[8] == 0.5 * before[8]
    np.testing.assert_array_equal(after[9:], before[9:])  # the grid reference from before the rebuild
    with pytest.raises(ValueError, match="count"):
        model.advance_intervals(model.mesh_period(), 0)


def _former_plan(psi, delta, slots, origin):
    """PhaseGrid.plan's arithmetic as it was written in Python before it moved into plan_phase."""
    if not (math.isfinite(psi) and delta > 0.0):
        return None
    g = round(2.0 * math.pi / delta)
    if not 1 <= g <= MAX_SLOTS_PER_PERIOD or abs(g * delta - 2.0 * math.pi) > ALIGNMENT_TOL * 2 * math.pi:
        return None
    spacing = 2.0 * math.pi / g
    offset = psi - math.floor(psi / spacing) * spacing
    tol = 64.0 * (math.ulp(psi) + math.ulp(2.0 * math.pi))
    shift = (offset - origin) % spacing
    if g != slots or min(shift, spacing - shift) > tol:
        slots, origin = g, offset
    index = round((psi - origin) / spacing)
    return slots, origin, int(index % slots), origin + index * spacing, spacing


def test_the_compiled_plan_equals_the_former_python_arithmetic():
    rng = np.random.default_rng(7)
    on_grid = 0
    for _ in range(20000):
        g = int(rng.integers(1, MAX_SLOTS_PER_PERIOD + 200))
        delta = 2 * math.pi / g * (1.0 + rng.choice([0.0, 1e-15, -3e-14, 1e-12]))
        spacing = 2 * math.pi / g
        # on a grid phase, a few ulps or far off it, half-way between two (round half to even), negative
        psi = float(rng.integers(-10**6, 10**7) * spacing + rng.choice([0.0, 3e-12, -3e-12, 0.5 * spacing, 1e-9]))
        slots = g if rng.random() < 0.8 else int(rng.integers(0, 50))
        origin = float(rng.choice([0.0, rng.random() * spacing, psi - math.floor(psi / spacing) * spacing]))
        expected = _former_plan(psi, delta, slots, origin)
        got = plan_phase(psi, delta, slots, origin)
        if expected is None:
            assert got[0] == 0
        else:
            on_grid += 1
            assert got == expected
    assert on_grid > 10000
    for psi, delta in ((math.inf, 0.1), (1.0, math.nan), (1.0, 0.0), (1.0, -0.1), (1.0, 2 * math.pi / 4097)):
        assert plan_phase(psi, delta, 0, 0.0)[0] == 0
