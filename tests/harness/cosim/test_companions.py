"""Companion FMUs: standards conformance (fmpy + fmutool), units, and each model against its closed form."""
import math
import xml.etree.ElementTree as ET
import zipfile

import pytest

from fmu_build.companions.sbgcomp import physics
from fmu_build.driver import Driver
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


def test_bad_companion_parameter_is_logged_and_every_step_refused(unzipdirs):
    d = Driver(unzipdirs["SBGMotor"], {"J": -1.0})
    try:
        assert any("`J` must be > 0" in m for m in d.errors())
        assert d.do_step(1e-5) != 0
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
