"""Closed forms: the damped linear oscillator (constant stiffness, no contact loss) and identities."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness.continuation import (NewtonOptions, feigenbaum_ratios, kaplan_yorke_dimension, lyapunov_spectrum,
                                  shoot)

RATIOS = (0.6, 2.5)
"""Speeds far from resonance: the 5 um GTE response stays far below the ~56 um static deflection."""


def _linear_constants(model):
    k, m, c = model.mesh.k_mean, model.gear.m_eq, model.gear.damping
    omega0 = math.sqrt(k / m)
    return k, m, c, omega0, c / (2.0 * m * omega0)


def _closed_form_orbit(model, pmap, ratio):
    """Steady state ``lambda = b + F/k + Re(X exp(i omega_m t))``, ``X = k e_a / (k - m w^2 + i C w)``."""
    k, m, c, _, _ = _linear_constants(model)
    b, wn = model.gear.half_backlash, model.gear.omega_n
    force = pmap.torque / (model.gear.r_p * model.gear.a)
    e_a = model.data["gte_amplitude"]
    w = ratio * wn
    x = k * e_a / (k - m * w * w + 1j * c * w)
    return np.array([(b + force / k + x.real) / b, -w * x.imag / (b * wn)])


@pytest.mark.parametrize("ratio", RATIOS)
def test_linear_oscillator_multipliers_equal_closed_form(linear_oscillator, ratio):
    model, pmap = linear_oscillator
    orbit = shoot(pmap, _closed_form_orbit(model, pmap, ratio) + 0.01, 1, ratio=ratio)
    _, _, _, omega0, xi = _linear_constants(model)
    period = pmap.period()
    exact = np.exp((-xi * omega0 + np.array([1j, -1j]) * omega0 * math.sqrt(1 - xi * xi)) * period)
    got = orbit.multipliers[np.argsort(orbit.multipliers.imag)[::-1]]
    np.testing.assert_allclose(got, exact[np.argsort(exact.imag)[::-1]], rtol=0, atol=1e-10)
    assert orbit.stable


@pytest.mark.parametrize("ratio", RATIOS)
def test_shooting_finds_the_closed_form_steady_state(linear_oscillator, ratio):
    model, pmap = linear_oscillator
    exact = _closed_form_orbit(model, pmap, ratio)
    orbit = shoot(pmap, exact + np.array([0.05, -0.05]), 1, ratio=ratio, options=NewtonOptions(tol=1e-12))
    np.testing.assert_allclose(orbit.z, exact, rtol=0, atol=1e-9)
    # no contact loss: lambda stays above e + b over the period
    assert pmap.iterate(orbit.z, 1, ratio=ratio)[0, 0] > 1.5


def test_linear_oscillator_lyapunov_spectrum_is_zero_and_twice_minus_xi_omega0(linear_oscillator):
    model, pmap = linear_oscillator
    ratio = RATIOS[1]
    z0 = _closed_form_orbit(model, pmap, ratio)
    pmap.set_parameters(ratio=1.3)  # the call must set its own speed
    spec = lyapunov_spectrum(pmap, z0, ratio, periods=1500, transient=0)
    assert pmap.ratio == ratio
    _, _, c, omega0, xi = _linear_constants(model)
    assert spec.per_second[0] == pytest.approx(0.0, abs=1e-9 * xi * omega0)
    np.testing.assert_allclose(spec.per_second[1:], -xi * omega0, rtol=1e-2)
    assert spec.per_second.sum() == pytest.approx(-c / model.gear.m_eq, rel=1e-9)
    np.testing.assert_allclose(spec.per_mesh_period, spec.per_second * pmap.period(), rtol=1e-14)
    np.testing.assert_allclose(spec.per_tau, spec.per_second / model.gear.omega_n, rtol=1e-14)
    assert spec.kaplan_yorke == pytest.approx(1.0)


def test_spectrum_sum_equals_phase_volume_contraction_with_contact_loss(average_low_torque):
    """Trace of the Jacobian is -C/m_eq in every contact state: the identity holds through impacts."""
    model, pmap = average_low_torque
    from sbg_fmu.simulate import run_at_speed
    run = run_at_speed(model, 2.03, transient=1000, record=1)  # paper's axis omega_n(89.5 N m)
    assert run.separation_fraction > 0.05
    spec = lyapunov_spectrum(pmap, run.poincare[-1], 2.03, periods=300, transient=0)
    assert spec.contraction_rate == pytest.approx(-2 * model.gear.damping_ratio * model.gear.omega_n, rel=1e-12)
    assert spec.per_second.sum() == pytest.approx(spec.contraction_rate, rel=1e-9)


def test_kaplan_yorke_dimension_of_hand_made_spectra():
    assert kaplan_yorke_dimension([0.5, 0.0, -1.0]) == pytest.approx(2.5)
    assert kaplan_yorke_dimension([0.0, -1.0, -2.0]) == pytest.approx(1.0)
    assert kaplan_yorke_dimension([-0.1, -1.0]) == 0.0
    assert kaplan_yorke_dimension([1.0, -0.5]) == 2.0


def test_feigenbaum_ratio_of_a_geometric_sequence_is_its_ratio():
    delta = 4.669201609102990
    r = 2.0 + 0.3 * delta ** -np.arange(5.0)
    np.testing.assert_allclose(feigenbaum_ratios(r), delta, rtol=1e-12)
    assert feigenbaum_ratios([1.0, 2.0]).size == 0
