"""Companion FMUs: standards conformance (fmpy + fmutool), units, and each model against its closed form."""
import math
import xml.etree.ElementTree as ET
import zipfile

import pytest

from sbgcomp import physics
from sbg_fmi.driver import Driver
from fmu_build.validate import validate


@pytest.mark.parametrize("identifier", ["SBGMotor", "SBGShaft", "SBGLoad"])
def test_companion_fmu_validates_with_zero_problems_and_units_on_every_real(fmus, identifier):
    report = validate(fmus[identifier])
    assert report.ok, report.summary()
    root = ET.fromstring(zipfile.ZipFile(fmus[identifier]).read("modelDescription.xml"))
    defined = {u.get("name") for u in root.find("UnitDefinitions")}
    for scalar in root.iter("ScalarVariable"):
        real = scalar.find("Real")
        if real is not None:
            assert real.get("unit") in defined, scalar.get("name")


def test_shaft_torque_is_spring_damper_with_speed_extrapolation(unzipdirs):
    d = Driver(unzipdirs["SBGShaft"], {"c": 1000.0, "d": 2.0, "tau_start": 7.0})
    try:
        assert d.get("tau")["tau"] == 7.0  # the preload until the first step
        d.set(phi_a=0.3, w_a=5.0, phi_b=0.1, w_b=1.0)
        assert d.do_step(1e-3) == 0
        assert d.get("tau")["tau"] == pytest.approx(1000.0 * (0.2 + 1e-3 * 4.0) + 2.0 * 4.0, rel=1e-14)
    finally:
        d.free()


def test_load_spins_down_as_the_closed_form_of_quadratic_drag(unzipdirs):
    # J w' = -c2 w^2  ->  w(t) = w0 / (1 + c2 w0 t / J)
    d = Driver(unzipdirs["SBGLoad"], {"J": 2.0, "c2": 1e-3, "w0": 100.0, "max_substep": 1e-4})
    try:
        for k in range(100):
            assert d.do_step(1e-3, k * 1e-3) == 0
        w = d.get("w")["w"]
        assert w == pytest.approx(100.0 / (1.0 + 1e-3 * 100.0 * 0.1 / 2.0), rel=1e-9)
        # the absorbed work equals the lost kinetic energy
        assert d.get("E_drag")["E_drag"] == pytest.approx(0.5 * 2.0 * (100.0**2 - w**2), rel=1e-9)
    finally:
        d.free()


def test_motor_ripple_and_pi_controller_follow_their_formulas():
    p = physics.MotorParameters(J=1.0, T0=10.0, ripple=0.1, ripple_order=2.0, ripple_frequency=0.0,
                                controller=1, Kp=2.0, Ki=3.0, w_ref0=5.0, w_ref_rate=1.0, w_ref_end=6.0)
    assert physics.speed_reference(p, 0.5) == 5.5 and physics.speed_reference(p, 3.0) == 6.0
    torque = physics.motor_torque(p, 0.5, 0.25, 5.0, 0.1)
    assert torque == pytest.approx((10.0 + 2.0 * 0.5 + 3.0 * 0.1) * (1.0 + 0.1 * math.sin(0.5)))


def test_bad_companion_parameter_is_refused_at_exit_initialization_and_every_step(unzipdirs):
    d = Driver(unzipdirs["SBGMotor"], {"J": -1.0})
    try:
        assert d.init_status == 4 and d.failed_call == "fmi2ExitInitializationMode"  # fmi2Fatal, logged
        assert any("`J` must be > 0" in m for m in d.errors())
        assert d.do_step(1e-5) == 2
    finally:
        d.free()


def test_motor_state_restores_exactly_after_get_and_set(unzipdirs):
    d = Driver(unzipdirs["SBGMotor"], {"J": 0.05, "T0": 100.0, "ripple": 0.1, "controller": 1, "Kp": 2.0,
                                       "Ki": 5.0, "w_ref0": 10.0, "w0": 9.0, "tau_shaft": 90.0})
    try:
        assert d.do_step(1e-3) == 0
        state = d.fmu.getFMUState()
        assert d.do_step(1e-3) == 0
        first = d.get("phi", "w", "E_drive")
        d.fmu.setFMUState(state)
        d.time = 1e-3
        assert d.do_step(1e-3) == 0
        assert d.get("phi", "w", "E_drive") == first
        d.fmu.freeFMUState(state)
    finally:
        d.free()


# Frozen value-reference maps: pythonfmu numbers variables in table order. Append only.
FROZEN_VALUE_REFERENCES = {
    "SBGMotor": {"tau_shaft": 0, "phi": 1, "w": 2, "tau_drive": 3, "E_drive": 4, "w_ref": 5, "J": 6, "T0": 7,
                 "ripple": 8, "ripple_order": 9, "ripple_frequency": 10, "controller": 11, "Kp": 12, "Ki": 13,
                 "w_ref0": 14, "w_ref_rate": 15, "w_ref_end": 16, "phi0": 17, "w0": 18, "max_substep": 19,
                 "e_int": 20},
    "SBGShaft": {"phi_a": 0, "w_a": 1, "phi_b": 2, "w_b": 3, "tau": 4, "P_damp": 5, "c": 6, "d": 7,
                 "extrapolate": 8, "tau_start": 9},
    "SBGLoad": {"tau": 0, "phi": 1, "w": 2, "tau_drag": 3, "E_drag": 4, "J": 5, "c0": 6, "c2": 7, "w_smooth": 8,
                "phi0": 9, "w0": 10, "max_substep": 11},
}


@pytest.mark.parametrize("identifier", sorted(FROZEN_VALUE_REFERENCES))
def test_companion_value_reference_map_is_frozen(fmus, identifier):
    root = ET.fromstring(zipfile.ZipFile(fmus[identifier]).read("modelDescription.xml"))
    found = {s.get("name"): int(s.get("valueReference")) for s in root.iter("ScalarVariable")}
    assert found == FROZEN_VALUE_REFERENCES[identifier]


def test_companion_outputs_declare_no_direct_feedthrough(fmus):
    root = ET.fromstring(zipfile.ZipFile(fmus["SBGShaft"]).read("modelDescription.xml"))
    outputs = root.find("ModelStructure").find("Outputs")
    assert [u.get("dependencies") for u in outputs] == ["", ""]


def test_motor_time_ripple_reaches_the_torque_output(unzipdirs):
    d = Driver(unzipdirs["SBGMotor"], {"J": 1.0, "T0": 50.0, "ripple": 0.2, "ripple_frequency": 1000.0,
                                       "w0": 100.0, "tau_shaft": 50.0})
    try:
        for k in range(7):
            assert d.do_step(1e-4, k * 1e-4) == 0
        assert d.get("tau_drive")["tau_drive"] == pytest.approx(50.0 * (1.0 + 0.2 * math.sin(1000.0 * 7e-4)),
                                                                rel=1e-12)
    finally:
        d.free()
