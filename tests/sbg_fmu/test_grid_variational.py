"""The phase-grid tangent stepper (sbg_fmu.grid_variational) against independent truths.

* the general variational stepper (``sbg_fmu.integrator.advance`` with sensitivity columns) on a
  chaotic trajectory with contact loss (split steps at located events);
* a closed form: constant mesh stiffness, no GTE, no contact loss (a linear damped oscillator):
  the tangent map over one mesh period is ``expm(A T)``, both exponents are ``-xi omega_n = -C/(2 m)``.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from sbg_fmu import Model, ModelConfig, integrator
from sbg_fmu.equations import P_DAMPING, P_M_EQ, P_OMEGA, P_T_M, P_A, P_R_P, P_B, ForceLaw, MeshTables
from sbg_fmu.grid_variational import advance_grid_tangent, lyapunov_exponents, section_grid
from sbg_fmu.phase_grid import GridPlan


def _chaotic_point():
    """paper_study_gte, 89.5 N m, omega_m/omega_n 2.15: chaotic, about one contact transition per period."""
    model = Model(ModelConfig(data_set="paper_study_gte", reference_torque=89.5), torque=89.5)
    model.set_inputs(n_s=model.gear.omega_ratio_to_rpm(2.15))
    period = model.mesh_period()
    for _ in range(3):
        model.advance(100 * period)
    return model, period


def test_tangent_equals_the_general_variational_stepper_through_contact_transitions():
    model, period = _chaotic_point()
    arrays = model.kernel_arrays(copy_parameters=True)
    steps = model.step_count(period)
    h = period / steps
    method = model.method
    n_harm = (arrays.tables.gte.shape[1] - 1) // 2
    y_ref = np.array([model.y[0], model.y[1], 0.0, arrays.p[P_OMEGA]])
    y = y_ref.copy()
    v_ref = np.zeros((4, 2))
    v_ref[0, 0], v_ref[1, 1] = 1.0, 1.0 / model.gear.omega_n
    v = v_ref.copy()
    work_ref = integrator.workspace(method, n_harm, 2)
    work = integrator.workspace(method, n_harm, 2)
    stats = np.zeros(integrator.N_STATS)
    grid = section_grid(arrays.tables, method, steps)
    spacing = 2.0 * math.pi / steps
    for k in range(6):
        assert integrator.advance(y_ref, v_ref, h, steps, arrays.p, arrays.tables, method.arrays, work_ref,
                                  np.zeros(integrator.N_STATS)) == 0
        assert advance_grid_tangent(y, v, h, steps, GridPlan(0, k * steps * spacing, spacing, 0.0), arrays.p,
                                    arrays.tables, method.arrays, grid, work, stats) == 0
    assert stats[integrator.ST_EVENTS] >= 3  # the transition branch was exercised
    b = model.gear.half_backlash
    assert abs(y[0] - y_ref[0]) / b < 1e-10 and abs(y[1] - y_ref[1]) / (b * model.gear.omega_n) < 1e-10
    assert np.abs(v[2:]).max() == 0.0
    # the tangent grows by e^(0.3 x 6) here: compare relative to its size
    assert np.abs(v[:2] - v_ref[:2]).max() <= 1e-9 * np.abs(v_ref[:2]).max()


@pytest.fixture(scope="module")
def linear_oscillator():
    """Parameters and mesh tables of a constant-stiffness mesh without GTE, loaded far from contact loss."""
    model = Model(ModelConfig(data_set="paper_tables_gte", reference_torque=179.04), torque=179.04)
    arrays = model.kernel_arrays(copy_parameters=True)
    p = arrays.p
    n_coef = arrays.tables.gte.shape[1]
    m, c = p[P_M_EQ], p[P_DAMPING]
    stiffness = m * model.gear.omega_n ** 2
    load = p[P_T_M] / (p[P_R_P] * p[P_A])
    width = load / stiffness  # the static deflection lies at the start of cell 1
    cells = np.zeros((5, n_coef, 4))
    cells[:, 0, 0] = stiffness * width * np.arange(5)
    cells[:, 0, 1] = stiffness
    law = ForceLaw(cells, width)
    tables = MeshTables(np.zeros((2, n_coef)), np.zeros((2, n_coef)), law, law)
    p[P_OMEGA] = 2.3 * model.gear.omega_n / model.gear.teeth_pinion
    period = 2.0 * math.pi / (2.3 * model.gear.omega_n)
    y0 = np.array([p[P_B] + 1.01 * width, 0.05 * width * model.gear.omega_n])  # a small free vibration
    a = np.array([[0.0, 1.0], [-stiffness / m, -c / m]])
    return model, p, tables, period, y0, a


def test_linear_oscillator_tangent_map_is_the_matrix_exponential(linear_oscillator):
    model, p, tables, period, y0, a = linear_oscillator
    steps = model.step_count(period, omega=p[P_OMEGA])
    grid = section_grid(tables, model.method, steps)
    n_harm = (tables.gte.shape[1] - 1) // 2
    work = integrator.workspace(model.method, n_harm, 2)
    stats = np.zeros(integrator.N_STATS)
    y = np.array([y0[0], y0[1], 0.0, p[P_OMEGA]])
    v = np.zeros((4, 2))
    v[0, 0], v[1, 1] = 1.0, 1.0
    assert advance_grid_tangent(y, v, period / steps, steps, GridPlan(0, 0.0, 2.0 * math.pi / steps, 0.0), p, tables,
                                model.method.arrays, grid, work, stats) == 0
    assert stats[integrator.ST_T_SEP] == 0.0 and stats[integrator.ST_EVENTS] == 0.0  # never left contact
    exact = expm(a * period)
    scale = np.array([1.0, 1.0 / model.gear.omega_n])  # compare in units of (lambda, lambda_dot / omega_n)
    assert np.abs(scale[:, None] * (v[:2] - exact) / scale[None, :]).max() < 1e-9


def test_linear_oscillator_exponents_are_minus_xi_omega_n(linear_oscillator):
    model, p, tables, period, y0, a = linear_oscillator
    periods = 400
    b, wn = model.gear.half_backlash, model.gear.omega_n
    scale = np.array([1.0 / b, 1.0 / (b * wn)])
    conv = lyapunov_exponents(p, tables, model.method, y0, model.step_count(period, omega=p[P_OMEGA]), periods,
                              scale)
    sigma = p[P_DAMPING] / (2.0 * p[P_M_EQ])  # xi omega_n [1/s]
    # finite-time bound: |log R_ii(t) + sigma t| <= log cond(E), E the real eigenbasis of the scaled A
    scaled = scale[:, None] * a / scale[None, :]
    lam, vec = np.linalg.eig(scaled)
    basis = np.column_stack([vec[:, 0].real, vec[:, 0].imag])
    bound = math.log(np.linalg.cond(basis)) / (periods * period)
    for i in range(2):
        assert abs(conv[-1, i] + sigma) <= bound + 1e-9 * sigma, (i, conv[-1, i], -sigma, bound)
    assert bound < 0.05 * sigma  # the bound is tight enough for the check to mean something
    assert abs(conv[-1].sum() + 2.0 * sigma) <= 1e-9 * sigma  # the trace: -C/m exactly
