"""The statuses a conforming master relies on: Error at the call for bad input, the instance usable after
it; Discard with the state unchanged for a step the model cannot take; NULL with a reason for a wrong
GUID or interface type. Each case runs in its own process (``contract_host.py``).

"Usable after it" is checked against a twin instance that never saw the bad call: the outputs after
the following steps must be bit-identical to the twin's. Statuses: 0 OK, 2 Discard, 3 Error, 4 Fatal.
"""
import math
import re

import pytest
from contract_fixtures import contract_unzipdirs, kind, run_case  # noqa: F401 - fixtures

OK, DISCARD, ERROR = 0, 2, 3
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")

BAD_PARAMETERS = {  # set in initialization mode: (name, bad value, what the message must name)
    "damping_ratio_1.5": ("damping_ratio", 1.5, [1.0]),
    "damping_ratio_negative": ("damping_ratio", -0.01, [0.0]),
    "damping_ratio_nan": ("damping_ratio", math.nan, ["finite", 1.0]),
    "half_backlash_0": ("half_backlash", 0.0, [0.0]),
    "half_backlash_negative": ("half_backlash", -1e-6, [0.0]),
    "inertia_pinion_0": ("inertia_pinion", 0.0, [0.0]),
    "inertia_gear_negative": ("inertia_gear", -1.0, [0.0]),
    "pressure_angle_90": ("pressure_angle", 90.0, [45.0, 22.5]),  # the native FMUs: a build constant (22.5)
    "steps_per_mesh_period_2": ("steps_per_mesh_period", 2, [4.0]),
    "mode_sideways": ("mode", "sideways", ["prescribed", "free"]),
    "stiffness_model_linear": ("stiffness_model", "linear", ["adaptive", "average"]),
    "T_m_nan": ("T_m", math.nan, ["finite"]),
    "T_l_infinite": ("T_l", math.inf, ["finite"]),
    "n_s_nan": ("n_s", math.nan, ["finite"]),
}
BAD_INPUTS_WHILE_STEPPING = {  # set after one step: (name, bad value, what the message must name)
    "T_m_nan": ("T_m", math.nan, ["finite"]),
    "T_l_infinite": ("T_l", -math.inf, ["finite"]),
    "n_s_nan": ("n_s", math.nan, ["finite"]),
    "n_s_negative": ("n_s", -1500.0, [0.0]),
    "T_m_past_hard_limit": ("T_m", 5e3, [10000.0, 3333.0]),
    "n_s_past_speed_limit": ("n_s", 1e9, [6.94e5]),
}


def _names_variable_and_limit(messages, name, limits):
    """Some message names ``name`` and one of ``limits``: a word, or a number (to 3 significant digits)."""
    for _, text in messages:
        if name not in text:
            continue
        numbers = [float(x) for x in NUMBER.findall(text.replace(name, ""))]
        for limit in limits:
            if isinstance(limit, str) and limit in text.lower():
                return True
            if not isinstance(limit, str) and any(math.isclose(x, limit, rel_tol=5e-3, abs_tol=1e-300)
                                                  for x in numbers):
                return True
    return False


def _assert_usable_like_its_twin(report):
    assert report["after"] == [OK, OK], report["messages"]
    assert report["finite"] and report["outputs"] == report["twin"]["outputs"]


@pytest.mark.parametrize("case", sorted(BAD_PARAMETERS))
def test_bad_value_in_initialization_is_an_error_at_the_call_and_the_instance_stays_usable(contract_unzipdirs,
                                                                                           kind, case):
    name, value, limits = BAD_PARAMETERS[case]
    report = run_case(contract_unzipdirs[kind], "bad_value", name=name, value=value)
    assert report["init"] == OK
    assert report["status"] == ERROR, report["messages"]
    assert _names_variable_and_limit(report["messages"], name, limits), report["messages"]
    assert report["exit"] == OK, report["messages"]  # the refused set left the start value in place
    _assert_usable_like_its_twin(report)


@pytest.mark.parametrize("case", sorted(BAD_INPUTS_WHILE_STEPPING))
def test_bad_input_while_stepping_is_an_error_at_the_call_and_the_next_steps_keep_the_old_value(
        contract_unzipdirs, kind, case):
    name, value, limits = BAD_INPUTS_WHILE_STEPPING[case]
    report = run_case(contract_unzipdirs[kind], "bad_value", name=name, value=value, while_stepping=True,
                      values={"stiffness_model": "average"})
    assert report["init"] == OK and report["before"] == OK
    assert report["status"] == ERROR, report["messages"]
    assert _names_variable_and_limit(report["messages"], name, limits), report["messages"]
    _assert_usable_like_its_twin(report)


DISCARDS = {  # start values, a step the model cannot take [s], the refusal output expected (None: any)
    "step_over_budget": ({"stiffness_model": "average", "n_s": 6e5}, 2.0, 4),
    "free_mode_runaway": ({"stiffness_model": "average", "mode": "free", "T_m": 0.0, "T_l": 9e3}, 0.1, 5),
}


@pytest.mark.parametrize("case", sorted(DISCARDS))
def test_step_the_model_cannot_take_is_discarded_with_the_state_unchanged_and_not_terminated(contract_unzipdirs,
                                                                                            kind, case):
    values, bad_step, refusal = DISCARDS[case]
    report = run_case(contract_unzipdirs[kind], "discard", values=values, bad_step=bad_step)
    assert report["init"] == OK and report["warm"] == [OK, OK]
    assert report["status"] == DISCARD and report["messages"], report
    assert report["after"] == report["before"]
    assert report["terminated"] == [OK, False]  # fmi2Terminated (FMI 3.0: terminateSimulation) stays false
    assert report["refusal"] in (None, refusal)
    assert report["next"] == OK and report["outputs"] == report["twin"]["outputs"]


@pytest.mark.parametrize("state", ["garbage", "truncated", "empty"])
def test_broken_serialized_state_is_an_error_and_the_instance_keeps_its_own(contract_unzipdirs, kind, state):
    report = run_case(contract_unzipdirs[kind], "bad_state", kind=state)
    assert report["status"] == ERROR and report["messages"], report
    assert report["next"] == OK and report["outputs"] == report["twin"]["outputs"]


def test_unknown_value_reference_and_set_of_an_output_are_errors_and_the_instance_stays_usable(contract_unzipdirs,
                                                                                               kind):
    report = run_case(contract_unzipdirs[kind], "bad_calls")
    assert (report["set_unknown"], report["get_unknown"], report["set_output"]) == (ERROR, ERROR, ERROR)
    assert any("999999" in m for _, m in report["messages"]) and any("DTE" in m for _, m in report["messages"])
    assert report["next"] == OK and report["outputs"] == report["twin"]["outputs"]


def test_wrong_guid_is_refused_with_the_reason_logged(contract_unzipdirs, kind):
    report = run_case(contract_unzipdirs[kind], "refused_instantiation",
                      token="{00000000-0000-0000-0000-000000000000}")
    assert report["refused"] and not report["not_exported"]
    assert any(re.search("guid|token", m, re.I) for _, m in report["messages"]), report["messages"]
    assert report["after"]["statuses"] == [OK]


def test_model_exchange_instantiation_of_the_co_simulation_fmu_is_refused_with_the_reason(contract_unzipdirs,
                                                                                           kind):
    report = run_case(contract_unzipdirs[kind], "refused_instantiation", model_exchange=True)
    assert report["refused"]
    if not report["not_exported"]:  # FMI 3.0 may leave fmi3InstantiateModelExchange out altogether
        assert any(re.search("model ?exchange|co-?simulation", m, re.I) for _, m in report["messages"]), \
            report["messages"]
    assert report["after"]["statuses"] == [OK]
