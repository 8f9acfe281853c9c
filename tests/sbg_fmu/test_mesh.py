"""Mesh stiffness models against hand-checked table numbers and their defining properties."""
import numpy as np
import pytest
from scipy.optimize import brentq

from sbg_fmu import Model, ModelConfig, datasets, fourier, mesh
from sbg_fmu.equations import force_law, force_law_arrays

NOMINAL_GEAR_TORQUE = 179.04 * 36 / 12  # 537.12 N m (Fig. 8)


@pytest.fixture(scope="module")
def paper():
    return datasets.load("paper_tables_gte")


@pytest.fixture(scope="module")
def adaptive():
    return Model(ModelConfig(stiffness_model="adaptive"))


@pytest.fixture(scope="module")
def average():
    return Model(ModelConfig(stiffness_model="average"))


def _law_on_grid(law, deltas, psis):
    n_harm = (law.cells.shape[1] - 1) // 2
    w = fourier.weights_array(n_harm)
    kernel_law = force_law_arrays(law)
    force = np.empty((psis.size, deltas.size))
    stiff = np.empty_like(force)
    for i, psi in enumerate(psis):
        fourier.harmonics(psi, n_harm, w)
        for j, d in enumerate(deltas):
            force[i, j], stiff[i, j] = force_law(kernel_law, d, w)
    return force, stiff


def test_step1_secant_stiffness_at_nominal_torque_checked_by_hand(paper):
    # By hand (Horner on Table 8 row 1 at x = 537.12): f(x) - a10 = -8.5796e-4 rad,
    # so k = 537.12 / 8.5796e-4 = 6.2604e5 N m/rad on the gear side.
    curve = mesh.step_curves(paper.forward, NOMINAL_GEAR_TORQUE, 1000.0)[0]
    deflection = float(curve.deflection(NOMINAL_GEAR_TORQUE)[0])
    assert deflection == pytest.approx(8.5796e-4, rel=1e-4)
    assert NOMINAL_GEAR_TORQUE / deflection == pytest.approx(6.2604e5, rel=1e-4)


def test_mean_average_ms_and_its_fluctuation_match_the_design_bounds(average, paper):
    # DESIGN.md sanity bound: forward secant ~5.6e5 N m/rad gear side, +-25 %; reverse ~2.2e5.
    # Hand check: mean of the 20 forward secants of the raw polynomials = 5.579e5; on the LOA
    # k0 = 5.579e5/(r_g a)^2 with r_g a = 0.076885 * 0.756798 = 0.0581864 m -> 1.6477e8 N/m.
    # Step 13 is past its trusted range at 537 N m (its compliance there is a quarter of
    # the others'; it turns non-monotone at 688 N m), so the model's k0 uses the extension
    # for that step and comes out 0.14 % lower: 1.6454e8 N/m.
    lever = average.gear.r_g * average.gear.a
    assert lever == pytest.approx(0.0581864, rel=1e-5)
    assert average.mesh.k_mean == pytest.approx(1.6454e8, rel=2e-4)
    k_f = fourier.evaluate(average.mesh.forward.cells[0, :, 1], np.linspace(0, 2 * np.pi, 20, endpoint=False))
    assert 0.75 < k_f.min() / k_f.mean() and k_f.max() / k_f.mean() < 1.31
    k_r = fourier.evaluate(average.mesh.reverse.cells[0, :, 1], np.linspace(0, 2 * np.pi, 20, endpoint=False))
    assert k_r.mean() * lever**2 == pytest.approx(2.168e5, rel=2e-3)


def test_gte_range_follows_the_unloaded_rotations(average, paper):
    # a10 spans 1.5e-4 .. 6.2e-4 rad (Table 8): 4.7e-4 rad * 0.0581864 m = 27.35 um on the LOA.
    psi = np.linspace(0, 2 * np.pi, 20, endpoint=False)
    e_f = fourier.evaluate(average.mesh.gte[0], psi)
    assert np.ptp(e_f) == pytest.approx(27.35e-6, rel=1e-3)
    assert abs(e_f.mean()) < 1e-18  # the mean unloaded rotation is a kinematic offset
    # lambda grows when the gear lags: a larger unloaded gear rotation means smaller e
    assert np.argmax(e_f) == np.argmin(paper.forward[:, 9])


def test_static_deflection_at_nominal_torque_is_about_1e_minus_3_rad(average):
    # Step 1 at phase 0: 8.58e-4 rad gear rotation = 8.5796e-4 * 0.0581864 = 49.92 um on the LOA.
    e0 = fourier.evaluate(average.mesh.gte[0], np.array([0.0]))[0]
    deflection = average.static_dte(179.04) - average.gear.half_backlash - e0
    assert deflection == pytest.approx(49.92e-6, rel=1e-3)


def test_trusted_range_keeps_every_polynomial_monotone(paper):
    for table, limit in ((paper.forward, 1000.0), (paper.reverse, 1500.0)):
        for curve in mesh.step_curves(table, NOMINAL_GEAR_TORQUE, limit):
            x = np.linspace(0.0, curve.x_valid, 2000)
            raw = curve.sign * np.polyval(np.polyder(curve.coef), x)
            assert raw.min() > 0.0
            assert 400.0 < curve.x_valid <= limit


def test_trusted_range_cuts_the_curves_that_turn_non_monotone(paper):
    # Forward steps 12, 13 and 15 lose monotonicity below 1000 N m (zero compliance at
    # about 812, 688 and 994 N m): their trusted range must end before that.
    curves = mesh.step_curves(paper.forward, NOMINAL_GEAR_TORQUE, 1000.0)
    for step, turn in ((12, 812.0), (13, 688.0), (15, 994.0)):
        assert curves[step - 1].x_valid < turn


@pytest.mark.parametrize("flank", ["forward", "reverse"])
def test_adaptive_force_law_is_monotone_and_continuous_for_all_deflections_and_phases(adaptive, flank):
    law = getattr(adaptive.mesh, flank)
    deltas = np.linspace(0.0, 2.0 * law.grid_end, 1501)
    psis = np.linspace(0.0, 2 * np.pi, 73)
    force, stiff = _law_on_grid(law, deltas, psis)
    assert stiff.min() > 0.0
    assert np.all(np.diff(force, axis=1) > 0.0)
    step = deltas[1] - deltas[0]
    assert np.abs(np.diff(force, axis=1)).max() <= 1.1 * stiff.max() * step  # no jumps
    np.testing.assert_allclose(force[:, 0], 0.0, atol=1e-6)


def test_adaptive_law_at_a_step_node_reproduces_that_steps_loaded_tca_curve(adaptive, paper):
    # At phase 2 pi i / 20 the law must give back Eq. (2): torque x deflects the teeth
    # by |f_i(x) - a10_i|, i.e. F = x / (r_g a) at d = r_g a |f_i(x) - a10_i|.
    lever = adaptive.gear.r_g * adaptive.gear.a
    law = adaptive.mesh.forward
    curves = mesh.step_curves(paper.forward, NOMINAL_GEAR_TORQUE, 1000.0)
    for i in (0, 7, 12):
        coef = paper.forward[i]
        for x in (50.0, 300.0, min(NOMINAL_GEAR_TORQUE, curves[i].x_valid), curves[i].x_valid):
            d = lever * abs(np.polyval(coef, x) - coef[-1])
            force, _ = _law_on_grid(law, np.array([d]), np.array([2 * np.pi * i / 20]))
            assert force[0, 0] == pytest.approx(x / lever, rel=1e-4)  # C2 spline in d, 1024 cells


def test_interpolating_force_agrees_with_solving_the_implicit_stiffness_relation(adaptive, paper):
    # The paper's form: K(DMT, t) = Fourier interpolation over steps of the secant K_i(x),
    # with x the elastic gear torque, and F = K(x, t) d solved for F. Between nodes it
    # differs from our force interpolation only by the interpolation choice.
    lever = adaptive.gear.r_g * adaptive.gear.a
    curves = mesh.step_curves(paper.forward, NOMINAL_GEAR_TORQUE, 1000.0)
    law = adaptive.mesh.forward
    worst = 0.0
    for psi in (0.15, 1.1, 2.9, 4.4):
        for d in (20e-6, 50e-6, 70e-6):
            def residual(force):
                k_i = np.array([c.secant(lever, force) for c in curves])
                return force - fourier.evaluate(fourier.coefficients(k_i), np.array([psi]))[0] * d
            implicit = brentq(residual, 1.0, 1e5)
            ours = _law_on_grid(law, np.array([d]), np.array([psi]))[0][0, 0]
            worst = max(worst, abs(ours - implicit) / implicit)
    assert worst < 0.02


def test_average_ms_force_is_exactly_linear_in_deflection(average):
    deltas = np.array([10e-6, 20e-6, 40e-6, 80e-6, 300e-6])
    force, stiff = _law_on_grid(average.mesh.forward, deltas, np.array([0.0, 1.0, 4.0]))
    np.testing.assert_allclose(force / deltas, stiff, rtol=1e-13)
