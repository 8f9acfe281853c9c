"""Variational kernel: same trajectory as the base integrator, derivatives vs finite differences."""
from __future__ import annotations

import numpy as np
import pytest

from sbg_fmu import Model

from sbg_fmu.fourier import harmonics, slope_weights, weights_array
from sbg_fmu.equations import force_law, force_law_phase
from sbg_fmu.simulate import run_at_speed

from harness.continuation import PeriodMap

RATIO_CONTACT_LOSS = 1.85
"""Average MS, 89.5 N m: a 2T orbit with ~11 % separation (events in every period)."""


def _contact_loss_point(average_low_torque):
    model, pmap = average_low_torque
    run = run_at_speed(model, RATIO_CONTACT_LOSS, transient=1500, record=2)
    assert run.separation_fraction > 0.05  # the case really loses contact
    return pmap, run.poincare[-1]


def test_variational_stepper_reproduces_base_integrator_bit_for_bit(average_low_torque):
    pmap, z0 = _contact_loss_point(average_low_torque)
    pmap.set_parameters(ratio=RATIO_CONTACT_LOSS, torque=89.5)
    base = pmap.iterate(z0, 3)
    for n in (1, 2, 3):
        np.testing.assert_array_equal(pmap(z0, n).z, base[n - 1])


@pytest.mark.parametrize("damping_on", ["dte_rate", "relative_rate"])
def test_map_derivatives_match_central_differences_through_contact_loss(average_low_torque, damping_on):
    """Also with damping on lambda_dot - e_dot (Eq. 8): the Jacobian's extra phase and speed terms."""
    if damping_on == "dte_rate":
        pmap, z0 = _contact_loss_point(average_low_torque)
    else:
        model = Model(average_low_torque[0].config.with_(damping_on=damping_on), torque=89.5)
        pmap, z0 = _contact_loss_point((model, PeriodMap(model)))
    r, torque = RATIO_CONTACT_LOSS, 89.5
    value = pmap(z0, 2, ratio=r, torque=torque)
    eps = 1e-6
    fd = np.empty((2, 2))
    for i in range(2):
        dz = np.zeros(2)
        dz[i] = eps
        fd[:, i] = (pmap(z0 + dz, 2, ratio=r, torque=torque).z - pmap(z0 - dz, 2, ratio=r, torque=torque).z) / (2 * eps)
    np.testing.assert_allclose(value.jacobian, fd, rtol=1e-6, atol=1e-7 * np.abs(fd).max())
    d_r = (pmap(z0, 2, ratio=r + 1e-7, torque=torque).z - pmap(z0, 2, ratio=r - 1e-7, torque=torque).z) / 2e-7
    np.testing.assert_allclose(value.d_ratio, d_r, rtol=1e-5)
    d_t = (pmap(z0, 2, ratio=r, torque=torque + 1e-3).z - pmap(z0, 2, ratio=r, torque=torque - 1e-3).z) / 2e-3
    np.testing.assert_allclose(value.d_torque, d_t, rtol=1e-5)


def test_force_table_phase_derivative_matches_finite_difference(adaptive_nominal):
    model, _ = adaptive_nominal
    law = model.kernel_arrays().tables.fwd
    width, n_cells = law.width, law.cells.shape[0] - 1
    n_harm = (law.cells.shape[1] - 1) // 2
    w, dw = weights_array(n_harm), weights_array(n_harm)
    h = 1e-6
    for d in (0.3 * width, 17.5 * width, (n_cells + 3.2) * width):  # in the table and on its linear tail
        for psi in (0.1, 2.0, 4.4):
            harmonics(psi + h, n_harm, w)
            f_plus = force_law(law, d, w)[0]
            harmonics(psi - h, n_harm, w)
            f_minus = force_law(law, d, w)[0]
            harmonics(psi, n_harm, w)
            slope_weights(w, n_harm, dw)
            exact = force_law_phase(law, d, dw)
            assert abs(exact - (f_plus - f_minus) / (2 * h)) <= 1e-6 * max(abs(exact), abs(f_plus))
