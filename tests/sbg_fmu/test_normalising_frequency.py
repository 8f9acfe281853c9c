"""omega_n per torque (Eq. 15): the paper's values, an independent evaluation, and unchanged physics at 179.04 N m."""
import json
import math

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig, datasets
from sbg_fmu.parameters import equivalent_mass, normalising_frequency
from sbg_fmu.simulate import run_at_speed

NOMINAL, LOW = 179.04, 89.5


def test_omega_n_at_the_nominal_torque_is_the_papers_19714():
    assert normalising_frequency("paper_tables_gte", NOMINAL) == pytest.approx(19714.0, rel=5e-3)
    assert normalising_frequency("paper_study_gte", NOMINAL) == pytest.approx(19714.0, rel=5e-3)


def test_omega_n_ratio_between_the_two_torques_is_the_papers_17957_over_19714():
    ratio = normalising_frequency("paper_tables_gte", LOW) / normalising_frequency("paper_tables_gte", NOMINAL)
    assert ratio == pytest.approx(17957.0 / 19714.0, rel=5e-3)


def test_omega_n_is_the_mean_secant_stiffness_of_the_published_polynomials_over_m_eq():
    # Independent of the extended step curves: at 89.5 N m the gear torque (268.5 N m) lies inside every
    # step's trusted range, so K0 = mean_i F / (r_g a |f_i(x) - a10_i|) straight from Table 8. (At 537 N m
    # some steps are past it and the extended curves differ from the raw polynomials by 0.14 % in omega_n.)
    data = datasets.load("paper_tables_gte")
    a = math.cos(math.radians(data["pressure_angle"])) * math.cos(math.radians(data["spiral_angle"]))
    r_p, r_g = data["mean_radius_pinion"], data["mean_radius_gear"]
    for torque in (LOW, 60.0):
        force, x = torque / (r_p * a), torque * r_g / r_p
        deflection = np.abs([np.polyval(c, x) - c[-1] for c in data.forward])
        k0 = float(np.mean(force / (r_g * a * deflection)))
        m_eq = equivalent_mass(ModelConfig(), data)
        assert normalising_frequency("paper_tables_gte", torque) == pytest.approx(math.sqrt(k0 / m_eq), rel=1e-9)


def test_model_omega_n_and_damping_follow_the_reference_torque():
    for torque in (LOW, NOMINAL):
        gear = Model(ModelConfig(reference_torque=torque, damping_ratio=0.03), torque=torque).gear
        assert gear.omega_n == normalising_frequency(ModelConfig(), torque)
        assert gear.damping == pytest.approx(2 * 0.03 * gear.m_eq * gear.omega_n, rel=1e-14)
        assert gear.omega_ratio_to_rpm(2.0) == pytest.approx(2.0 * gear.omega_n * 60 / (2 * math.pi * 12), rel=1e-14)


def test_inertia_overrides_enter_omega_n_through_m_eq():
    base = normalising_frequency(ModelConfig(), NOMINAL)
    heavier = normalising_frequency(ModelConfig(inertia_pinion=4 * 1.769595e-4, inertia_gear=4 * 1.433372e-2), NOMINAL)
    assert heavier == pytest.approx(base / 2.0, rel=1e-12)


def test_a_data_set_stating_omega_n_keeps_it_at_every_torque(dataset_copy):
    folder = dataset_copy("kahraman_singh")
    path = folder / "parameters.json"
    meta = json.loads(path.read_text())
    meta["parameters"]["omega_n"] = {"value": 12345.0, "unit": "rad/s", "source": "assumed: test"}
    path.write_text(json.dumps(meta))
    assert normalising_frequency(str(folder), 10.0) == normalising_frequency(str(folder), 500.0) == 12345.0


def test_bad_torque_is_refused_with_its_name():
    with pytest.raises(ValueError, match="`torque`"):
        normalising_frequency("paper_tables_gte", -1.0)


def test_same_rpm_gives_the_same_dte_as_the_old_constant_omega_n_at_179_04(dataset_copy, tmp_path):
    # The previous definition: omega_n = 19714 rad/s stated in the data set (damping C = 2 xi m_eq 19714).
    # The FMU's physical input n_s [rpm] must give the same response at the nominal torque.
    folder = dataset_copy("paper_tables_gte")
    path = folder / "parameters.json"
    meta = json.loads(path.read_text())
    for name in ("forward", "reverse"):
        meta["mesh"][name] = str((datasets.DATA_ROOT / "paper_tables_gte" / f"{name}.csv").resolve())
    meta["parameters"]["omega_n"] = {"value": 19714.0, "unit": "rad/s", "source": "Sec. 4.1"}
    path.write_text(json.dumps(meta))
    old = Model(ModelConfig(data_set=str(folder), reference_torque=NOMINAL), torque=NOMINAL)
    new = Model(ModelConfig(reference_torque=NOMINAL), torque=NOMINAL)
    rpm = old.gear.omega_ratio_to_rpm(2.34)
    for model in (old, new):
        model.set_inputs(n_s=rpm)
        model.advance(300 * model.mesh_period())
    np.testing.assert_allclose(new.y[:2] / old.y[:2], 1.0, rtol=1e-5)
    assert run_at_speed(new, new.gear.rpm_to_omega_ratio(rpm), 0, 3).omega_ratio == pytest.approx(2.34, rel=1e-6)
