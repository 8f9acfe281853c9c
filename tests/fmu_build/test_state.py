"""FMU state: get/set and serialization capture everything (integrator state, mesh phase, counters)."""
import numpy as np
import pytest

from fmu_helpers import OUTPUT_NAMES

SETTINGS = {"stiffness_model": "adaptive", "n_s": 2.34 * 15688.0, "T_m": 89.5}
PERIOD = 60.0 / (12 * SETTINGS["n_s"])


def _run(fmu, steps, inputs=None):
    rows = []
    for k, step in enumerate(steps):
        if inputs is not None:
            fmu.set(T_m=inputs[k])
        assert fmu.do_step(step) == 0, fmu.messages
        rows.append([fmu.get(*OUTPUT_NAMES)[n] for n in OUTPUT_NAMES])
    return np.array(rows)


@pytest.mark.parametrize("mode", ["prescribed", "free"])
def test_get_state_step_set_state_step_gives_identical_numbers(driver, mode):
    fmu = driver({**SETTINGS, "mode": mode})
    _run(fmu, [PERIOD] * 20)
    state = fmu.fmu.getFMUstate()
    time = fmu.time
    steps, torques = [PERIOD * 0.37, PERIOD * 2.5, PERIOD] * 5, np.linspace(80, 100, 15)
    first = _run(fmu, steps, torques)
    fmu.fmu.setFMUstate(state)
    fmu.time = time
    second = _run(fmu, steps, torques)
    fmu.fmu.freeFMUstate(state)
    assert np.array_equal(first, second)


@pytest.mark.parametrize("mode", ["prescribed", "free"])
def test_serialized_state_restored_into_a_new_instance_continues_identically(driver, mode):
    settings = {**SETTINGS, "mode": mode, "damping_ratio": 0.04}
    fmu = driver(settings)
    _run(fmu, [PERIOD] * 25)
    fmu.set(T_m=95.0)
    state = fmu.fmu.getFMUstate()
    data = fmu.fmu.serializeFMUstate(state)
    fmu.fmu.freeFMUstate(state)
    reference = _run(fmu, [PERIOD * 0.7] * 30)

    other = driver({"mode": mode, "stiffness_model": "average"})  # a different configuration, replaced by the state
    restored = other.fmu.deSerializeFMUstate(data)
    other.fmu.setFMUstate(restored)
    other.fmu.freeFMUstate(restored)
    other.time = fmu.time - 30 * PERIOD * 0.7
    assert other.get("damping_ratio", "stiffness_model", "T_m") == {
        "damping_ratio": 0.04, "stiffness_model": "adaptive", "T_m": 95.0}
    continued = _run(other, [PERIOD * 0.7] * 30)
    assert np.array_equal(reference, continued)
    assert other.errors() == []


def test_corrupt_serialized_state_is_refused_with_an_error_status_a_logged_reason_and_no_change(driver):
    fmu = driver(SETTINGS)
    _run(fmu, [PERIOD] * 3)
    before = fmu.get(*OUTPUT_NAMES)
    state = fmu.fmu.deSerializeFMUstate(b"not a state at all")
    assert fmu._call(fmu.fmu.setFMUstate, state) == 4  # fmi2Fatal: pythonfmu 0.7.0 has no fmi2Error
    fmu.fmu.freeFMUstate(state)
    assert any("fmi2SetFMUstate" in e and "bad magic" in e for e in fmu.errors())
    after = fmu.get(*OUTPUT_NAMES)
    assert after.pop("refusal") == 3 and before.pop("refusal") == 0  # fmiglue.Refusal.CALL
    assert after == before
