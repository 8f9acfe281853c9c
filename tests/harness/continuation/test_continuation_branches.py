"""Continuation on the gear model: located bifurcations vs direct sweeps, branch switching, T_m."""
from __future__ import annotations

import numpy as np
import pytest

from sbg_fmu.simulate import run_at_speed

from harness.continuation import ContinuationOptions, continue_branch, shoot, switch_at_period_doubling

SWEEP_STEP = 0.002
"""Resolution of the direct sweeps [omega_m/omega_n]."""


def _located(pmap, model, start, end, n=1):
    run = run_at_speed(model, start, transient=2000, record=2)
    orbit = shoot(pmap, run.poincare[-1], n, ratio=start)
    return continue_branch(pmap, orbit, (start, end), ContinuationOptions(), direction=np.sign(end - start))


def _sweep_period_two_onset(model, start, stop, transient=500, record=400):
    """Backward direct sweep: the first speed at which the period-1 response stops attracting.

    At each speed (state carried over) the response is kicked by 1e-6 in
    ``lambda_bar'`` and integrated; the period-1 orbit attracts if the
    period-to-period change of the Poincaré samples decays over ``record``
    periods and repels (period doubling passed) if it grows. Direct
    integration only: no variational information.
    """
    ratios = np.arange(start, stop - 1e-12, -SWEEP_STEP)
    run_at_speed(model, ratios[0], transient=3000, record=1)
    previous = ratios[0]
    for r in ratios:
        run_at_speed(model, r, transient=transient, record=1)
        model.y[1] += 1e-6 * model.gear.half_backlash * model.gear.omega_n
        points = run_at_speed(model, r, transient=0, record=record).poincare
        change = np.abs(np.diff(points[:, 1]))
        if change[-1] > 1e-3 or change[-10:].mean() > change[:10].mean():
            return previous, r
        previous = r
    raise AssertionError("no period doubling in the sweep")


def test_adaptive_nominal_period_doubling_agrees_with_fine_sweep(adaptive_nominal):
    """Adaptive MS, 179.04 N m: period-1 loses stability at a subcritical flip near 2.434 (sweep jumps to 2T)."""
    model, pmap = adaptive_nominal
    branch = _located(pmap, model, 2.5, 2.40)
    pds = [b for b in branch.bifurcations if b.kind == "period_doubling"]
    assert len(pds) == 1
    pd = pds[0]
    assert abs(pd.multipliers[0] + 1.0) < 1e-7
    above, below = _sweep_period_two_onset(model, 2.446, 2.42)
    assert below <= pd.ratio <= above


def test_average_low_torque_period_doubling_agrees_with_fine_sweep(average_low_torque):
    """Average MS, 89.5 N m: the upper edge of the principal parametric tongue near 2.110 (paper's axis)."""
    model, pmap = average_low_torque
    branch = _located(pmap, model, 2.19, 2.08)
    pds = [b for b in branch.bifurcations if b.kind == "period_doubling"]
    assert len(pds) == 1
    pd = pds[0]
    above, below = _sweep_period_two_onset(model, 2.111, 2.087)
    assert below <= pd.ratio <= above


def test_switched_branch_is_period_two_and_passes_folds_with_unit_multiplier(adaptive_nominal):
    model, pmap = adaptive_nominal
    pd = [b for b in _located(pmap, model, 2.5, 2.40).bifurcations if b.kind == "period_doubling"][0]
    orbit2, away = switch_at_period_doubling(pmap, pd)
    assert orbit2.period_n == 2
    assert np.max(np.abs(pmap(orbit2.z, 1, ratio=orbit2.ratio).z - orbit2.z)) > 1e-4
    branch = continue_branch(pmap, orbit2, (2.3, 2.5), ContinuationOptions(max_points=80), initial_tangent=away)
    folds = [b for b in branch.bifurcations if b.kind == "fold"]
    assert folds, "the subcritical 2T branch must turn at a fold"
    fold = folds[0]
    assert abs(fold.multipliers[0] - 1.0) < 1e-6
    i = fold.index
    assert branch.stable[i] != branch.stable[i + 1]
    # past the fold the branch runs back in omega: the parameter turned
    assert (branch.ratio[i] - fold.ratio) * (branch.ratio[i + 1] - fold.ratio) >= 0.0


def test_stable_period_two_orbit_equals_long_time_integration(adaptive_nominal):
    """Shooting reaches the sweep's attractor to 1e-8 in lambda/b (2T orbit at 2.40)."""
    model, pmap = adaptive_nominal
    run_at_speed(model, 2.40, transient=10, record=1)
    model.set_state(np.array([2.2 * model.gear.half_backlash, 0.4 * model.gear.half_backlash * model.gear.omega_n,
                              0.0, model.y[3], 0.0, 0.0, 179.04, model.inputs["T_l"], model.y[3], 0.0, 0.0]))
    run = run_at_speed(model, 2.40, transient=3000, record=4)
    assert abs(run.poincare[0, 1] - run.poincare[1, 1]) > 0.1  # the 2T attractor
    orbit = shoot(pmap, run.poincare[-1] + np.array([0.01, -0.01]), 2, ratio=2.40)
    assert orbit.stable
    assert abs(orbit.z[0] - run.poincare[-1, 0]) < 1e-8
    assert abs(orbit.z[1] - run.poincare[-1, 1]) < 1e-8


def test_torque_continuation_matches_shooting_at_the_end_torque(average_low_torque):
    model, pmap = average_low_torque
    run = run_at_speed(model, 2.2, transient=1000, record=1)
    orbit = shoot(pmap, run.poincare[-1], 1, ratio=2.2, torque=89.5)
    branch = continue_branch(pmap, orbit, (89.5, 100.0), ContinuationOptions(parameter="torque", step=0.01,
                                                                              step_max=0.05))
    assert branch.stop_reason == "parameter bound"
    assert np.all(np.diff(branch.torque) > 0.0)
    end = shoot(pmap, branch.z[-2], 1, ratio=2.2, torque=branch.torque[-2])
    np.testing.assert_allclose(end.z, branch.z[-2], atol=1e-9)


def test_options_reject_bad_arguments_by_name():
    with pytest.raises(ValueError, match="parameter"):
        ContinuationOptions(parameter="speed")
    with pytest.raises(ValueError, match="step_min"):
        ContinuationOptions(step=1.0, step_max=0.1)


def test_lyapunov_exponents_of_a_stable_orbit_equal_log_floquet_multipliers(adaptive_nominal):
    """On a periodic attractor the Benettin exponents are ln|mu_i| / (n T) (plus the zero of time)."""
    from harness.continuation import lyapunov_spectrum
    model, pmap = adaptive_nominal
    z = np.array([2.11984685, -0.32657857])  # near the stable 2T orbit at 2.40
    orbit = shoot(pmap, z, 2, ratio=2.40)
    spec = lyapunov_spectrum(pmap, orbit.z, 2.40, periods=2000, transient=0, renormalise=2)
    floquet = np.sort(np.log(np.abs(orbit.multipliers)) / (2 * pmap.period()))[::-1]
    assert spec.per_second[0] == pytest.approx(0.0, abs=1e-6)
    # the running means carry an O(1/t) offset from the initial frame: it drops out of the slope
    # of the accumulated logarithms over the second half of the run (QR once per orbit period)
    t = 2 * pmap.period() * np.arange(1, spec.convergence.shape[0] + 1)
    half = t.size // 2
    slope = (spec.convergence[-1] * t[-1] - spec.convergence[half] * t[half]) / (t[-1] - t[half])
    np.testing.assert_allclose(np.sort(slope)[::-1][1:], floquet, rtol=1e-6)
    np.testing.assert_allclose(spec.per_second[1:], floquet, rtol=1e-2)


def test_adaptive_nominal_period_two_fold_agrees_with_forward_sweep(adaptive_nominal):
    """The stable 2T orbit (from the subcritical flip) ends at a fold near 2.4523: a forward sweep
    on it jumps back to period 1 one sweep step later."""
    model, pmap = adaptive_nominal
    pd = [b for b in _located(pmap, model, 2.5, 2.40).bifurcations if b.kind == "period_doubling"][0]
    orbit2, away = switch_at_period_doubling(pmap, pd)
    branch = continue_branch(pmap, orbit2, (2.3, 2.5), ContinuationOptions(max_points=80), initial_tangent=away)
    fold = max((b for b in branch.bifurcations if b.kind == "fold"), key=lambda b: b.ratio)
    stable_2t = branch.z[branch.stable & (branch.ratio < 2.44) & (branch.ratio > 2.43)][0]
    run_at_speed(model, 2.43, transient=1, record=1)
    model.y[0], model.y[1] = stable_2t[0] * model.gear.half_backlash, stable_2t[1] * model.gear.half_backlash * model.gear.omega_n
    model.y[2] = 0.0
    last_2t = None
    for r in np.arange(2.44, 2.47, SWEEP_STEP):
        points = run_at_speed(model, r, transient=3000, record=2).poincare
        if abs(points[0, 1] - points[1, 1]) < 1e-2:
            break
        last_2t = r
    assert last_2t is not None
    assert last_2t <= fold.ratio <= r
