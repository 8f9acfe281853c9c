"""The native FMUs (FMI 2.0 through fmpy's FMU2Slave, FMI 3.0 through FMU3Slave) give sbg_fmu.Model's
outputs bit for bit: forward contact, separation, backside contact, free mode, across a speed and
torque change, after get/set/serialize of the FMU state and after fmi2Reset, and with parameters set
at run time."""
from __future__ import annotations

import math

import pytest

from sbg_fmi.driver import Driver
from native_fmus import Native3, twin, twin_outputs, unzipped
from sbg_fmi.variables import VARIABLES

OUTPUTS = [v.name for v in VARIABLES if v.causality == "output" and v.name != "refusal"]
PERIOD = 60.0 / (12 * 15688.0)
LOW = {"T_m": 30.0, "T_l": 90.0}
SCENARIOS = {  # name: (parameters and start inputs, inputs set before step k, steps, step size [s])
    "forward contact": ({}, {}, 40, PERIOD / 3),
    "separation and backside": ({"stiffness_model": "average", "half_backlash": 20e-6, "damping_ratio": 0.01,
                                 "n_s": 15688.0 * 0.98, **LOW}, {}, 120, PERIOD / 2),
    "free mode": ({"mode": "free", "T_l": 537.0}, {}, 60, PERIOD / 3),
    "speed and torque change": ({}, {20: {"n_s": 15688.0 * 1.7, "T_m": 120.0}, 40: {"T_m": 60.0, "T_l": 200.0}},
                                60, PERIOD * 0.37),
}


def _native(version: int, values: dict):
    return (Driver(unzipped(2), values) if version == 2 else Native3(unzipped(3), values))


def _run(fmu, schedule: dict, steps: int, step: float) -> list[dict]:
    rows = []
    for k in range(steps):
        if k in schedule:
            fmu.set(**schedule[k])
        status = fmu.do_step(step)
        assert status in (0, None), fmu.messages[-3:]
        rows.append(fmu.get(*OUTPUTS))
    return rows


def _run_twin(values: dict, schedule: dict, steps: int, step: float) -> list[dict]:
    model = twin(values)
    rows = []
    for k in range(steps):
        if k in schedule:
            model.set_inputs(**schedule[k])
        model.advance(step)
        rows.append(twin_outputs(model, OUTPUTS))
    return rows


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_native_outputs_equal_the_model_bit_for_bit(version, scenario):
    values, schedule, steps, step = SCENARIOS[scenario]
    fmu = _native(version, values)
    try:
        got = _run(fmu, schedule, steps, step)
    finally:
        fmu.free()
    expected = _run_twin(values, schedule, steps, step)
    assert got == expected
    contact = {row["contact"] for row in got}
    if scenario == "separation and backside":
        assert {1, 0, -1} <= contact  # every contact state was visited
    elif scenario == "forward contact":
        assert contact == {1}
    elif scenario == "free mode":
        assert len({row["pinion_speed"] for row in got}) == steps  # the speed is a state
    else:  # the prescribed speed follows the input
        assert got[19]["pinion_speed"] == 15688.0 * 2.0 * math.pi / 60.0
        assert got[20]["pinion_speed"] == 15688.0 * 1.7 * 2.0 * math.pi / 60.0


RUN_TIME = {  # parameters set at run time, the model of the same config (free mode, average MS, Eq. 8 damping)
    "prescribed": {"damping_ratio": 0.05, "half_backlash": 40e-6, "inertia_pinion": 2.0e-4,
                   "inertia_gear": 1.2e-2, "stiffness_model": "average", "damping_on": "relative_rate",
                   "gte_mean": "kept", "steps_per_mesh_period": 48, "steps_per_contact_period": 40},
    "free": {"mode": "free", "damping_ratio": 0.03, "inertia_pinion": 1.5e-4, "stiffness_model": "average",
             "steps_per_mesh_period": 40, "T_l": 530.0},
}


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", list(RUN_TIME))
def test_parameters_set_at_run_time_reproduce_the_model_of_that_config(version, case):
    values = RUN_TIME[case]
    fmu = _native(version, values)
    try:
        got = _run(fmu, {}, 30, PERIOD / 3)
        omega_n = fmu.get("omega_n")["omega_n"]
    finally:
        fmu.free()
    model = twin(values)
    assert got == _run_twin(values, {}, 30, PERIOD / 3)
    assert omega_n == model.gear.omega_n and omega_n != twin({}).gear.omega_n


def _state_calls(fmu, version: int):
    """(get, set, serialize, deserialize) of an instance's FMU state."""
    f = fmu.fmu
    if version == 2:
        return f.getFMUstate, f.setFMUstate, f.serializeFMUstate, f.deSerializeFMUstate
    return f.getFMUState, f.setFMUState, f.serializeFMUState, f.deserializeFMUState


@pytest.mark.parametrize("version", [2, 3])
def test_a_restored_or_deserialized_state_continues_as_the_model_does(version):
    values, schedule = {"n_s": 15688.0 * 1.3}, {12: {"n_s": 15688.0 * 0.8}}
    step = PERIOD * 0.6
    fmu = _native(version, values)
    get, set_, serialize, deserialize = _state_calls(fmu, version)
    try:
        first = _run(fmu, {}, 10, step)
        state = get()
        data = serialize(state)
        time = fmu.time
        ahead = _run(fmu, schedule, 20, step)
        set_(state)
        fmu.time = time
        again = _run(fmu, schedule, 20, step)
        set_(deserialize(data))
        fmu.time = time
        thawed = _run(fmu, schedule, 20, step)
    finally:
        fmu.free()
    shifted = {k + 10: v for k, v in schedule.items()}
    assert first + ahead == _run_twin(values, shifted, 30, step)
    assert again == ahead and thawed == ahead


@pytest.mark.parametrize("version", [2, 3])
def test_after_reset_the_instance_runs_as_a_fresh_one(version):
    values = {"stiffness_model": "average", "T_m": 100.0}
    fmu = _native(version, values)
    try:
        first = _run(fmu, {}, 15, PERIOD / 2)
        fmu.fmu.reset()
        if version == 2:
            fmu.fmu.setupExperiment(startTime=0.0)
            fmu.fmu.enterInitializationMode()
        else:
            fmu.fmu.enterInitializationMode(startTime=0.0)
        assert fmu.get("stiffness_model")["stiffness_model"] in ("adaptive", b"adaptive")  # start values back
        fmu.set(**values)
        fmu.fmu.exitInitializationMode()
        fmu.time = 0.0
        again = _run(fmu, {}, 15, PERIOD / 2)
    finally:
        fmu.free()
    assert again == first == _run_twin(values, {}, 15, PERIOD / 2)
