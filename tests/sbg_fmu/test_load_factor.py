"""The adaptive law's load factor s (hypothesis): F = K_i(s F) d with K_i each step's secant stiffness."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sbg_fmu import ModelConfig, datasets, fourier, mesh
from sbg_fmu.parameters import _lever, validate


def _adaptive(load_factor: float, adaptive: bool = True):
    data = datasets.load("paper_tables_gte")
    a = _lever(ModelConfig(), data)
    lever, lever_p = data["mean_radius_gear"] * a, data["mean_radius_pinion"] * a
    limits = (data["forward_valid_torque"], data["reverse_valid_torque"])
    model = mesh.tca_mesh(data.forward, data.reverse, lever, lever_p, data["nominal_torque"], data["nominal_torque"],
                          limits, adaptive=adaptive, gte_sign=data["gte_sign"], load_factor=load_factor)
    curves = mesh.step_curves(data.forward, lever * data["nominal_torque"] / lever_p, limits[0])
    return model, curves, lever


def test_the_law_at_load_factor_s_solves_f_equal_secant_at_s_times_f_times_d_at_every_step():
    s = 1.321
    model, curves, lever = _adaptive(s)
    law = model.forward
    psi = 2 * np.pi * np.arange(len(curves)) / len(curves)
    for k in (64, 256, 512):  # nodes well inside the trusted range
        d = k * law.cell_width
        forces = fourier.evaluate(law.cells[k, :, 0], psi)  # the law at node k, at each mesh step's phase
        secants = np.array([c.secant(lever, s * f) for c, f in zip(curves, forces)])
        np.testing.assert_allclose(forces, secants * d, rtol=1e-9)


def test_a_load_factor_above_one_reads_the_stiffening_curves_higher_up_so_the_law_is_stiffer():
    plain, _, _ = _adaptive(1.0)
    scaled, _, _ = _adaptive(1.221)
    assert scaled.forward.cells.shape == plain.forward.cells.shape
    # the forward curves stiffen with load: read at a higher load, the same deflection carries more force
    k = 256
    assert scaled.forward.cells[k, 0, 0] > plain.forward.cells[k, 0, 0]
    assert scaled.valid_force[0] == pytest.approx(plain.valid_force[0] / 1.221)


def test_average_ms_does_not_depend_on_the_load_factor():
    plain, _, _ = _adaptive(1.0, adaptive=False)
    scaled, _, _ = _adaptive(1.321, adaptive=False)
    for a, b in ((plain.forward, scaled.forward), (plain.reverse, scaled.reverse)):
        np.testing.assert_array_equal(a.cells, b.cells)
    assert scaled.valid_force == plain.valid_force and scaled.k_max == plain.k_max


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, 11.0, "1.2"])
def test_a_bad_load_factor_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="load_factor"):
        validate(ModelConfig(load_factor=bad))
