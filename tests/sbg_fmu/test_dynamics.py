"""Dynamics against independent truths: closed form, force balance, convergence, 2-DOF limit."""
import math

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig, SolverError
from sbg_fmu.equations import P_DAMPING, P_OMEGA, force_law
from sbg_fmu.simulate import run_at_speed, set_omega_ratio


def _linear_data_set(dataset_copy):
    return str(dataset_copy("kahraman_singh", stiffness_variation=0.0))


@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_constant_stiffness_without_contact_loss_matches_the_closed_form_steady_state(dataset_copy, ratio):
    # m_eq x'' + C x' + k (x - e(t) - b) = T/(r_p a), e = e_a cos(omega_m t):
    # x = b + T/(r_p a k) + Re[k e_a exp(i omega_m t) / (k - m_eq omega_m^2 + i C omega_m)]
    model = Model(ModelConfig(data_set=_linear_data_set(dataset_copy)))
    set_omega_ratio(model, ratio)
    g, k, e_a = model.gear, model.mesh.k_mean, 5e-6
    omega = g.teeth_pinion * model.kernel_arrays().p[P_OMEGA]
    model.advance(300 * model.mesh_period())
    worst = 0.0
    for _ in range(48):
        model.advance(model.mesh_period() / 16)
        psi = g.teeth_pinion * model.y[2]
        response = k * e_a * np.exp(1j * psi) / (k - g.m_eq * omega**2 + 1j * g.damping * omega)
        exact = g.half_backlash + model.inputs["T_m"] / (g.r_p * g.a * k) + response.real
        worst = max(worst, abs(model.y[0] - exact) / g.half_backlash)
        assert model.outputs()["contact"] == 1
    assert worst < 1e-8


def _backward_to(model, ratio, start=2.0, step=0.04):
    for r in np.arange(start, ratio - 1e-9, -step):
        run_at_speed(model, r, transient=150, record=1)
    return run_at_speed(model, ratio, transient=200, record=20)


FORCE_BALANCE_CASES = [
    # (stiffness, torque, damping ratio, half backlash, omega ratio, expected regime, backward start)
    # omega ratios on the paper's axis omega_n(T_m) (17987 rad/s at 89.5 N m)
    ("average", 179.04, None, None, 1.0, "contact", 2.0),
    ("adaptive", 179.04, None, None, 2.34, "contact", 2.0),
    ("average", 89.5, 0.02, 25e-6, 2.08, "separation", 2.19),
    ("average", 89.5, 0.02, 25e-6, 1.62, "backside", 2.19),
    ("adaptive", 89.5, 0.02, 25e-6, 1.78, "backside", 2.19),
]


@pytest.mark.parametrize("stiffness,torque,xi,b,ratio,regime,start", FORCE_BALANCE_CASES)
def test_time_average_of_dmt_equals_the_applied_torque(stiffness, torque, xi, b, ratio, regime, start):
    config = ModelConfig(stiffness_model=stiffness, reference_torque=torque, damping_ratio=xi, half_backlash=b)
    model = Model(config, torque=torque)
    steady = _backward_to(model, ratio, start=start)
    if regime == "contact":
        assert steady.separation_fraction == 0.0
    else:
        assert steady.separation_fraction > 0.01
    assert (steady.backside_fraction > 0.01) == (regime == "backside")
    samples, periods = 128, 80
    h = model.mesh_period() / samples
    dmt = np.empty(samples * periods)
    for i in range(dmt.size):
        model.advance(h)
        dmt[i] = model.outputs()["DMT"]
    assert dmt.mean() == pytest.approx(torque, rel=2e-3)


CONVERGENCE = [(sm, r) for sm in ("average", "adaptive") for r in (0.3, 0.5, 1.0, 2.0, 2.34, 3.2)]


def _record(model, periods):
    points, rms = [], []
    for _ in range(periods):
        s = model.advance(model.mesh_period())
        points.append((model.y[0] / model.gear.half_backlash, model.dimensionless_rate()))
        rms.append(s.mean_square_dte_bar)
    return np.array(points), math.sqrt(np.mean(rms))


@pytest.mark.parametrize("stiffness,ratio", CONVERGENCE)
def test_default_resolution_agrees_with_a_4x_finer_run_to_1e_minus_6(stiffness, ratio):
    default = ModelConfig(stiffness_model=stiffness)
    fine = default.with_(steps_per_mesh_period=4 * default.steps_per_mesh_period,
                         steps_per_contact_period=4 * default.steps_per_contact_period)
    coarse_model, fine_model = Model(default), Model(fine)
    run_at_speed(coarse_model, ratio, transient=300, record=1)
    fine_model.set_state(coarse_model.get_state())
    set_omega_ratio(fine_model, ratio)
    p1, rms1 = _record(coarse_model, 20)
    p4, rms4 = _record(fine_model, 20)
    assert np.abs(p1 - p4).max() < 1e-6
    assert abs(rms1 - rms4) < 1e-6


def test_low_torque_chaotic_horizon_agrees_with_a_4x_finer_run():
    # Compare a 20-mesh-period horizon from the same state (the paper's chaotic case).
    config = ModelConfig(reference_torque=89.5, damping_ratio=0.02, half_backlash=25e-6)
    model = Model(config, torque=89.5)
    _backward_to(model, 2.10)
    fine = Model(config.with_(steps_per_mesh_period=4 * config.steps_per_mesh_period,
                              steps_per_contact_period=4 * config.steps_per_contact_period), torque=89.5)
    fine.set_state(model.get_state())
    p1, _ = _record(model, 20)
    p4, _ = _record(fine, 20)
    assert np.abs(p1 - p4).max() < 1e-6


def _order(method, steps):
    base = Model(ModelConfig(stiffness_model="average"))
    run_at_speed(base, 2.0, transient=400, record=1)  # 2T orbit with contact loss every period
    state = base.get_state()

    def run(n):
        m = Model(ModelConfig(stiffness_model="average", method=method, steps_per_mesh_period=n,
                              steps_per_contact_period=max(4, n // 2)))
        m.set_state(state)
        return _record(m, 5)[0][:, 0]

    assert base.last.separation_fraction > 0.1
    reference = run(steps[-1] * 8)
    errors = [np.abs(run(n) - reference).max() for n in steps]
    return np.polyfit(np.log(steps), np.log(errors), 1)[0]


def test_observed_order_of_rk4_with_located_contact_events_is_4():
    assert 3.6 < -_order("rk4", [48, 96, 192]) < 4.4


def test_observed_order_of_dop853_with_located_contact_events_is_at_least_8():
    assert -_order("dop853", [8, 12, 16, 24]) > 7.5


def test_two_dof_with_the_pinion_held_at_constant_speed_reproduces_the_sdof_dte():
    # I_p -> infinity holds the pinion speed; then m_eq, T_eq of the SDOF follow (Eq. 11-12).
    heavy = dict(inertia_pinion=1e6, stiffness_model="adaptive")
    sdof = Model(ModelConfig(mode="prescribed", **heavy))
    free = Model(ModelConfig(mode="free", **heavy))
    for m in (sdof, free):
        set_omega_ratio(m, 1.3)
        m.y[3] = m.kernel_arrays().p[P_OMEGA]
    worst = 0.0
    for _ in range(60):
        sdof.advance(sdof.mesh_period())
        free.advance(sdof.mesh_period())
        worst = max(worst, abs(sdof.y[0] - free.y[0]) / sdof.gear.half_backlash)
    assert worst < 1e-6
    assert free.y[3] == pytest.approx(sdof.y[3], rel=1e-9)


def test_free_mode_conserves_angular_momentum_balance_under_applied_torques():
    # With T_l = 0, the total momentum I_p w_p + I_g w_g r_p/r_g... grows at T_m (Eqs. 4-5):
    # d/dt (I_p w_p + (r_p/r_g) I_g w_g) = T_m - (r_p/r_g) T_l.
    model = Model(ModelConfig(mode="free"))
    model.set_inputs(T_m=100.0, T_l=0.0)
    g = model.gear

    def momentum():
        o = model.outputs()
        return g.inertia_pinion * o["pinion_speed"] + g.r_p / g.r_g * g.inertia_gear * o["gear_speed"]

    before = momentum()
    duration = 0.01
    model.advance(duration)
    assert momentum() - before == pytest.approx(100.0 * duration, rel=1e-7)


def test_speed_change_keeps_mesh_phase_and_state_continuous():
    model = Model(ModelConfig())
    set_omega_ratio(model, 2.0)
    model.advance(3.3 * model.mesh_period())
    before = model.outputs()
    set_omega_ratio(model, 2.2)
    after = model.outputs()
    assert after["mesh_phase"] == before["mesh_phase"] and after["DTE"] == before["DTE"]
    model.advance(1e-7)
    assert abs(model.outputs()["mesh_phase"] - before["mesh_phase"]) < 2.2 * 19714 * 1e-7 * 1.01


def test_any_interval_is_honoured_exactly_and_splitting_changes_only_truncation():
    one, split = Model(ModelConfig()), Model(ModelConfig())
    for m in (one, split):
        set_omega_ratio(m, 2.34)
    total = 7.123456e-4
    one.advance(total)
    for h in (1e-9, 3.3e-5, 2.5e-4, total - 1e-9 - 3.3e-5 - 2.5e-4):
        split.advance(h)
    assert one.time == pytest.approx(total, rel=1e-15)
    assert split.time == pytest.approx(total, rel=1e-12)
    assert abs(one.y[0] - split.y[0]) / one.gear.half_backlash < 1e-6  # the convergence standard
    assert one.outputs()["pinion_angle"] == pytest.approx(one.kernel_arrays().p[P_OMEGA] * total, rel=1e-13)


@pytest.mark.parametrize("field,value,message", [
    ("half_backlash", 0.0, "`half_backlash` must be a finite number > 0"),
    ("half_backlash", float("nan"), "`half_backlash` must be a finite number > 0"),
    ("damping_ratio", -0.1, "`damping_ratio` must satisfy 0 <= xi < 1"),
    ("stiffness_model", "linear", "`stiffness_model` must be one of"),
    ("mode", "rolling", "`mode` must be one of"),
    ("steps_per_mesh_period", 2, "`steps_per_mesh_period` must be an integer in"),
    ("method", "euler", "unknown integration method 'euler'"),
])
def test_bad_configuration_names_the_field_and_the_limit(field, value, message):
    with pytest.raises(ValueError, match=message):
        Model(ModelConfig(**{field: value}))


def test_backlash_smaller_than_the_flank_gte_overlap_is_rejected():
    with pytest.raises(ValueError, match="`half_backlash` = .* is too small"):
        Model(ModelConfig(half_backlash=1e-6))


def test_bad_inputs_and_intervals_name_the_variable():
    model = Model(ModelConfig())
    with pytest.raises(ValueError, match="input `n_s` must be > 0 rpm"):
        model.set_inputs(n_s=0.0)
    with pytest.raises(ValueError, match="input `T_m` must be finite"):
        model.set_inputs(T_m=float("inf"))
    with pytest.raises(ValueError, match="`interval` must be finite and > 0"):
        model.advance(0.0)


def test_solver_failure_restores_the_state_and_raises():
    model = Model(ModelConfig())
    before = model.get_state()
    model.kernel_arrays().p[P_DAMPING] = float("inf")  # poison the kernel: the state turns non-finite
    with pytest.raises(SolverError, match="non-finite state"):
        model.advance(model.mesh_period())
    np.testing.assert_array_equal(model.get_state(), before)


@pytest.mark.parametrize("mode", ["prescribed", "free"])
def test_an_overflowing_state_raises_solver_error_and_never_indexes_outside_the_force_tables(mode):
    # 1e300 m of deflection: int(d / cell_width) would overflow; the law must take its linear tail.
    model = Model(ModelConfig(mode=mode))
    if mode == "prescribed":
        set_omega_ratio(model, 2.34)
        model.y[3] = model.kernel_arrays().p[P_OMEGA]  # what advance holds it at
    model.y[0] = 1e300
    before = model.get_state()
    with pytest.raises(SolverError, match="non-finite state"):
        model.advance(model.mesh_period())
    np.testing.assert_array_equal(model.get_state(), before)
    # far beyond the table the law is its linear tail, F = sum_j w_j (F_j(end) + F_j'(end) u)
    table = model.mesh.forward
    psi = 0.3
    cos_j, sin_j = np.cos(psi * np.arange(1, 11)), np.sin(psi * np.arange(1, 11))
    d = 1e200
    weights = np.concatenate([[1.0], cos_j, sin_j])
    tail = weights @ (table.end[:, 0] + table.end[:, 1] * (d - table.cells.shape[0] * table.cell_width))
    assert force_law(model.kernel_arrays().tables.fwd, d, weights)[0] == pytest.approx(tail, rel=1e-12)
