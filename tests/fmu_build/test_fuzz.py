"""Hypothesis fuzz: random input sequences and step sizes never give a NaN output, a crash or a hang;
a non-finite input is refused where it is set (fmi2Fatal), any other bad one at the doStep (fmi2Discard)."""
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fmu_helpers import OUTPUT_NAMES

BAD = st.sampled_from([math.nan, math.inf, -math.inf])
TORQUE = st.one_of(st.floats(-2000.0, 2000.0), BAD)
SPEED = st.one_of(st.floats(-1e5, 1e5), BAD)
STEP = st.one_of(st.floats(1e-10, 2e-3), st.sampled_from([0.0, -1e-4, math.nan]))
ACTIONS = st.lists(st.tuples(STEP, TORQUE, TORQUE, SPEED), min_size=1, max_size=8)


@pytest.fixture(scope="module")
def instances(unzipdir):
    from sbg_fmi.driver import Driver
    made = {}
    for mode, stiffness in (("prescribed", "adaptive"), ("free", "average")):
        fmu = Driver(unzipdir, {"mode": mode, "stiffness_model": stiffness, "T_m": 89.5})
        made[mode] = (fmu, fmu.fmu.getFMUstate())
    yield made
    for fmu, state in made.values():
        fmu.fmu.freeFMUstate(state)
        fmu.free()


@pytest.mark.parametrize("mode", ["prescribed", "free"])
@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(actions=ACTIONS)
def test_random_inputs_and_steps_never_give_nan_or_crash(instances, mode, actions):
    fmu, initial = instances[mode]
    fmu.fmu.setFMUstate(initial)  # every example starts from the same initialized state
    fmu.time = 0.0
    refused_sets = 0
    for step, t_m, t_l, n_s in actions:
        status = fmu.set(T_m=t_m, T_l=t_l, n_s=n_s)
        finite = all(math.isfinite(x) for x in (t_m, t_l, n_s))
        assert status == (0 if finite else 4)
        refused_sets += not finite
        before, logged = fmu.time, len(fmu.errors())
        status = fmu.do_step(step)
        assert status in (0, 2)
        if status == 2:  # refused: the time stays and the reason is logged
            assert fmu.time == before and len(fmu.errors()) == logged + 1
        outputs = fmu.get(*OUTPUT_NAMES)
        assert all(math.isfinite(v) for v in outputs.values()), outputs
    fatal = [m for s, _, m in fmu.messages if s == "Fatal"]
    assert len(fatal) == refused_sets  # the messages accumulate over examples: compare this example's
    fmu.messages.clear()
