"""Communication steps are honoured exactly; a wrong communication point or a step <= 0 is an error."""
import math

import numpy as np
import pytest

from fmu_helpers import OUTPUT_NAMES, assert_close, direct_model, direct_outputs

PERIOD = 60.0 / (12 * 15688.0)


@pytest.mark.parametrize("steps", [
    pytest.param([PERIOD * f for f in (0.1, 1.0, 3.3, 0.01, 7.0, 0.5)], id="variable"),
    pytest.param([1e-12, 3e-13, 1e-9, 1e-12], id="tiny"),
    pytest.param([PERIOD / 48 * 1.37] * 7, id="not-a-multiple-of-the-internal-step"),
    pytest.param([PERIOD * 250.0, PERIOD * 31.7], id="many-mesh-periods"),
])
def test_each_communication_step_integrates_exactly_that_interval(driver, steps):
    fmu = driver({"stiffness_model": "average"})
    model = direct_model("prescribed", "average")
    for step in steps:
        assert fmu.do_step(step) == 0, fmu.messages
        model.advance(step)
        assert_close(fmu.get(*OUTPUT_NAMES), direct_outputs(model), rtol=0.0)
    assert math.isclose(model.time, sum(steps), rel_tol=1e-14)


def test_one_long_step_equals_many_short_ones_to_integration_accuracy(driver):
    whole, pieces = driver({"stiffness_model": "average"}), driver({"stiffness_model": "average"})
    assert whole.do_step(40 * PERIOD) == 0
    for _ in range(160):
        assert pieces.do_step(PERIOD / 4) == 0
    a, b = whole.get("DTE", "mesh_phase"), pieces.get("DTE", "mesh_phase")
    assert abs(a["DTE"] - b["DTE"]) < 1e-9 * abs(a["DTE"])
    assert abs(a["mesh_phase"] - b["mesh_phase"]) < 1e-9


@pytest.mark.parametrize("offset", [1e-6, -1e-6, PERIOD, 1e-9 * PERIOD])
def test_wrong_current_communication_point_is_an_error_and_changes_nothing(driver, offset):
    fmu, reference = driver({"stiffness_model": "average"}), driver({"stiffness_model": "average"})
    for d in (fmu, reference):
        assert d.do_step(PERIOD) == 0
    assert fmu.do_step(PERIOD, time=fmu.time + offset) == 2
    assert fmu.terminated()
    assert any("currentCommunicationPoint" in e and "1e-12" in e for e in fmu.errors())
    assert fmu.do_step(PERIOD) == 0 and reference.do_step(PERIOD) == 0
    assert fmu.get(*OUTPUT_NAMES) == reference.get(*OUTPUT_NAMES)


def test_communication_point_within_the_relative_tolerance_is_accepted(driver):
    fmu = driver({"stiffness_model": "average"})
    assert fmu.do_step(0.01) == 0
    assert fmu.do_step(PERIOD, time=0.01 * (1 + 4e-13)) == 0


@pytest.mark.parametrize("step", [0.0, -PERIOD, math.nan, math.inf])
def test_step_size_not_positive_and_finite_is_an_error(driver, step):
    fmu = driver({"stiffness_model": "average"})
    assert fmu.do_step(step) == 2
    assert any("communicationStepSize must be finite and > 0" in e for e in fmu.errors())
    assert all(np.isfinite(v) for v in fmu.get(*OUTPUT_NAMES).values())
