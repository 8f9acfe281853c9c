"""The phase-grid stepper (prescribed speed): same physics as the general integrator, history-free cache."""
from __future__ import annotations

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig, integrator
from sbg_fmu.equations import P_OMEGA
from sbg_fmu.simulate import run_at_speed, set_omega_ratio

LOW_TORQUE = dict(reference_torque=89.5, damping_ratio=0.02, half_backlash=25e-6)
REGIMES = [
    # (stiffness, config, omega ratio, what the 40 compared periods contain, backward start);
    # omega ratios on the axis omega_n(reference_torque) (17987 rad/s at 89.5 N m)
    ("adaptive", {}, 2.34, "contact", 2.34),
    ("average", LOW_TORQUE, 2.08, "separation", 2.19),
    ("adaptive", LOW_TORQUE, 1.8, "backside", 2.19),
]


def _general_period(model: Model) -> tuple[np.ndarray, int]:
    """One mesh period from the model's state with the general integrator (phase as a state)."""
    k = model.kernel_arrays()
    y = model.y.copy()
    y[3] = k.p[P_OMEGA]
    n = model.step_count(model.mesh_period())
    stats = np.zeros(integrator.N_STATS)
    work = integrator.workspace(model.method, (k.tables.gte.shape[1] - 1) // 2)
    assert integrator.advance(y, np.zeros((4, 0)), model.mesh_period() / n, n, k.p, k.tables, k.method, work,
                              stats) == 0
    return y, int(stats[integrator.ST_EVENTS])


@pytest.mark.parametrize("damping_on", ["dte_rate", "relative_rate"])
@pytest.mark.parametrize("stiffness,extra,ratio,regime,start", REGIMES)
def test_grid_stepper_equals_the_general_integrator_to_rounding(stiffness, extra, ratio, regime, start, damping_on):
    """One mesh period from the same state, 40 times along the attractor, in each contact regime
    and for both damping options (the relative rate from the slot's GTE-slope table)."""
    model = Model(ModelConfig(stiffness_model=stiffness, damping_on=damping_on,
                              **({"reference_torque": 179.04} | extra)))
    for r in np.arange(start, ratio - 1e-9, -0.04):  # the backward branch, as the regime tests reach it
        run_at_speed(model, float(r), transient=60, record=3)
    run_at_speed(model, ratio, transient=200, record=3)
    b, rate = model.gear.half_backlash, model.gear.half_backlash * model.gear.omega_n
    events = 0
    separated = backside = worst = 0.0
    for _ in range(40):
        general, n_events = _general_period(model)
        s = model.advance(model.mesh_period())
        assert s.events == n_events
        events += n_events
        separated += s.separation_fraction
        backside += s.backside_fraction
        worst = max(worst, abs(model.y[0] - general[0]) / b, abs(model.y[1] - general[1]) / rate)
    assert model._grid.reference[0] == model.step_count(model.mesh_period())  # it really ran on the grid
    if regime == "contact":
        assert events == 0
    else:
        assert events >= 40 and separated > 0.4
        assert (backside > 0.4) == (regime == "backside")
    # Both carry the mesh phase to its rounding, ulp(psi) ~ 2e-12 rad at psi ~ 1e4 rad; through the GTE
    # slope (~1e-4 m/rad) that is ~1e-11 b per period. A wrong slot or stage phase would give > 1e-6 b.
    assert worst < 1e-10


def test_a_restored_state_continues_bit_identically_with_a_cold_cache():
    first = Model(ModelConfig(**LOW_TORQUE))
    run_at_speed(first, 1.62, transient=300, record=3)
    saved = first.get_state()
    warm = np.array([first.advance(first.mesh_period()).max_dte_bar for _ in range(30)] + list(first.y))
    second = Model(ModelConfig(**LOW_TORQUE))  # fresh tables, never filled
    second.set_state(saved)
    cold = np.array([second.advance(second.mesh_period()).max_dte_bar for _ in range(30)] + list(second.y))
    np.testing.assert_array_equal(warm, cold)


def test_whole_period_calls_reuse_one_grid_and_other_divisors_get_their_own():
    model = Model(ModelConfig())
    set_omega_ratio(model, 2.34)
    period = model.mesh_period()
    model.advance(100 * period)
    for _ in range(50):
        model.advance(period)
    assert model._grid.reference == (36, 0.0) and model._grid.builds == 1
    model.advance(period / 64)  # a trace's sampling step: 64 slots per period
    assert model._grid.reference[0] == 64
    set_omega_ratio(model, 0.3)  # contact-limited: more steps per period, still a whole number
    n = model.step_count(model.mesh_period())
    assert n > 36 and model.step_count(1000 * model.mesh_period()) == 1000 * n
    model.advance(model.mesh_period())
    assert model._grid.reference[0] == n


def test_an_interval_off_the_grid_falls_back_to_the_general_integrator():
    grid_model, general_model = Model(ModelConfig()), Model(ModelConfig())
    for m in (grid_model, general_model):
        set_omega_ratio(m, 2.34)
    interval = 0.37 * grid_model.mesh_period()
    grid_model.advance(interval)  # 13 steps of T/35.1: no whole number of slots per period
    assert grid_model._grid.reference == (0, 0.0)
    k = general_model.kernel_arrays()
    n = general_model.step_count(interval)
    y = general_model.y.copy()
    y[3] = k.p[P_OMEGA]  # Model.advance holds the prescribed speed at the input
    integrator.advance(y, np.zeros((4, 0)), interval / n, n, k.p, k.tables, k.method,
                       integrator.workspace(general_model.method, 10), np.zeros(integrator.N_STATS))
    np.testing.assert_array_equal(grid_model.y, y)


def test_a_period_with_contact_loss_does_not_depend_on_how_many_turns_the_pinion_made():
    """The same state with the pinion angle a million mesh periods on (mesh phase +2 pi 10^6, where its
    ulp is 1e-9 rad) gives the same mesh periods bit for bit: the located contact transitions start from
    the slot's own phase. From the call's absolute phase they differed by 1e-11-1e-10 b per period
    (the GTE through the phase's rounding), a floor that kept such orbits from settling."""
    from sbg_fmu.equations import P_N_P
    model = Model(ModelConfig(stiffness_model="average", **LOW_TORQUE))
    for r in (2.19, 2.15, 2.11):  # the separation regime of REGIMES, reached as there
        run_at_speed(model, r, transient=60, record=3)
    run_at_speed(model, 2.08, transient=100, record=3)
    near = model.get_state()
    far = near.copy()
    far[2] += 1e6 * 2.0 * np.pi / model.kernel_arrays().p[P_N_P]
    ends = []
    for state in (near, far):
        model.set_state(state)
        stats = [model.advance(model.mesh_period()) for _ in range(4)]
        assert sum(s.events for s in stats) >= 4  # a 2T orbit: separation and contact every other period
        ends.append(model.y[:2].copy())
    np.testing.assert_array_equal(ends[0], ends[1])
