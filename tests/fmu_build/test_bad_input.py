"""Every refusal is visible to the host: a non-OK status at the call that sets a bad value or at the latest
at fmi2ExitInitializationMode, fmi2Discard for a step the FMU cannot take, a logged message naming the
variable and its limit, the ``refusal`` output saying why, and never a crash, a hang or a NaN output.

Each group of call sequences runs in a fresh process (``host_sequence.py``), so a crash fails its
tests instead of killing the suite. Statuses: 0 OK, 2 Discard, 4 Fatal (pythonfmu 0.7.0 answers an
exception with fmi2Fatal and has no fmi2Error; see docs/interoperability.md, "Status mapping").
"""
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fmiglue import Refusal
from sbg_fmu import datasets

OK, DISCARD, FATAL = 0, 2, 4
HERE = Path(__file__).resolve().parent
STEP = ["step", 1e-4]


def _run_cases(unzipdir, cases: dict) -> dict:
    proc = subprocess.run([sys.executable, str(HERE / "host_sequence.py"), str(unzipdir), json.dumps(cases)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"host process ended with {proc.returncode}: {proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


BAD_PARAMETERS = {  # refused at the fmi2Set* call that sets them
    "damping_1.5": ("damping_ratio", 1.5, "0 <= xi < 1"),
    "damping_nan": ("damping_ratio", math.nan, "finite"),
    "damping_negative": ("damping_ratio", -0.01, "0 <= xi < 1"),
    "half_backlash_0": ("half_backlash", 0.0, "> 0"),
    "half_backlash_negative": ("half_backlash", -1e-6, "> 0"),
    "inertia_pinion_0": ("inertia_pinion", 0.0, "> 0"),
    "inertia_gear_negative": ("inertia_gear", -1.0, "> 0"),
    "pressure_angle_90": ("pressure_angle", 90.0, "(0, 45)"),
    "steps_per_mesh_period_2": ("steps_per_mesh_period", 2, "[4, 100000]"),
    "mode_sideways": ("mode", "sideways", "one of"),
    "stiffness_model_linear": ("stiffness_model", "linear", "one of"),
}


@pytest.fixture(scope="module")
def bad_parameters(unzipdir):
    return _run_cases(unzipdir, {case: {"values": {name: value}, "actions": [STEP]}
                                 for case, (name, value, _) in BAD_PARAMETERS.items()})


@pytest.mark.parametrize("case", sorted(BAD_PARAMETERS))
def test_bad_parameter_is_refused_at_the_set_call_naming_it_and_its_limit(bad_parameters, case):
    name, _, limit = BAD_PARAMETERS[case]
    r = bad_parameters[case]
    assert r["init_status"] == FATAL and r["failed_call"].endswith(f"({name})")
    assert any(f"`{name}`" in e and limit in e for e in r["errors"]), r["errors"]
    assert r["statuses"] == [DISCARD]  # a host that steps on anyway is refused, and nothing crashes
    assert r["outputs_finite"]


@pytest.fixture(scope="module")
def bad_initialization(unzipdir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("broken") / "broken"
    shutil.copytree(datasets.DATA_ROOT / "paper_tables_gte", folder)
    lines = (folder / "forward.csv").read_text().splitlines()
    lines[3] = lines[3].replace(",", ",x", 1)
    (folder / "forward.csv").write_text("\n".join(lines) + "\n")
    cases = {
        "unknown_data_set": {"data_set": "no_such_gear"},
        "broken_csv": {"data_set": str(folder)},
        "backlash_below_gte_overlap": {"half_backlash": 1e-9},
        "n_s_zero_prescribed": {"n_s": 0.0},
        "T_m_past_hard_limit": {"T_m": 1e12},
        "T_l_past_hard_limit": {"mode": "free", "T_l": 1e7},
        "n_s_past_speed_limit": {"n_s": 1e9},
        "T_m_past_tables": {"stiffness_model": "average", "T_m": 500.0},
    }
    return _run_cases(unzipdir, {case: {"values": values, "actions": [STEP]} for case, values in cases.items()})


@pytest.mark.parametrize("case,fragments", [
    ("unknown_data_set", ("`data_set`", "no_such_gear", "paper_tables_gte")),
    ("broken_csv", ("`data_set`", "forward.csv")),
    ("backlash_below_gte_overlap", ("`half_backlash`", "too small")),
    ("n_s_zero_prescribed", ("`n_s`", "> 0 rpm")),
    ("T_m_past_hard_limit", ("`T_m`", "limit 10000 N m")),
    ("T_l_past_hard_limit", ("`T_l`", "limit 10000 N m")),
    ("n_s_past_speed_limit", ("`n_s`", "speed limit")),
])
def test_bad_configuration_is_refused_at_exit_initialization_mode_and_every_later_step(bad_initialization, case,
                                                                                        fragments):
    r = bad_initialization[case]
    assert r["init_status"] == FATAL and r["failed_call"] == "fmi2ExitInitializationMode"
    assert sum(all(f in e for f in fragments) for e in r["errors"]) == 2, r["errors"]  # exit, then doStep
    assert r["statuses"] == [DISCARD] and r["terminated"] and r["outputs_finite"]


def test_load_past_the_tables_range_is_accepted_with_a_logged_warning(bad_initialization):
    r = bad_initialization["T_m_past_tables"]  # 500 N m on the pinion = 1500 N m on the gear > 1000
    assert r["init_status"] == OK and r["statuses"] == [OK] and r["errors"] == []
    assert any("`T_m`" in w and "valid torque 1000 N m" in w for w in r["warnings"]), r["warnings"]


@pytest.fixture(scope="module")
def bad_steps(unzipdir):
    average = {"stiffness_model": "average"}
    cases = {
        "n_s_zero": {"values": average, "actions": [STEP, ["set", "n_s", 0.0], STEP, ["set", "n_s", 15688.0], STEP]},
        "n_s_negative": {"values": average, "actions": [STEP, ["set", "n_s", -1500.0], STEP]},
        "T_m_past_hard_limit": {"values": average, "actions": [STEP, ["set", "T_m", 5e3], STEP]},
        "step_over_budget": {"values": {**average, "n_s": 6e5}, "actions": [["step", 2.0]]},
        "free_runaway": {"values": {**average, "mode": "free", "T_m": 0.0, "T_l": 9e3},
                         "actions": [["step", 1e-2]] * 10},
        "non_finite_input": {"values": average, "actions": [STEP, ["set", "T_l", math.inf], STEP]},
    }
    return _run_cases(unzipdir, cases)


@pytest.mark.parametrize("case,statuses,refusal,fragments", [
    ("n_s_zero", [OK, OK, DISCARD, OK, OK], Refusal.NONE, ("`n_s`", "> 0 rpm")),
    ("n_s_negative", [OK, OK, DISCARD], Refusal.INPUT, ("`n_s`", "> 0 rpm")),
    ("T_m_past_hard_limit", [OK, OK, DISCARD], Refusal.INPUT, ("`T_m`", "limit 10000 N m")),
    ("step_over_budget", [DISCARD], Refusal.BUDGET, ("internal steps", "limit", "split it")),
    ("non_finite_input", [OK, FATAL, OK], Refusal.NONE, ("`T_l`", "finite")),
])
def test_bad_input_while_stepping_is_refused_and_the_master_may_go_on(bad_steps, case, statuses, refusal, fragments):
    r = bad_steps[case]
    assert r["init_status"] == OK and r["statuses"] == statuses, r["errors"]
    assert r["refusal"] == refusal  # the last call's: 0 after a successful step
    assert any(all(f in e for f in fragments) for e in r["errors"]), r["errors"]
    assert r["outputs_finite"]


def test_free_mode_runaway_is_detected_and_refused_as_diverged(bad_steps):
    r = bad_steps["free_runaway"]  # T_l = 9 kN m against T_m = 0: the gear is driven backwards
    assert OK in r["statuses"] and r["statuses"][-1] == DISCARD
    assert r["refusal"] == Refusal.DIVERGED
    assert any("free-mode runaway" in e and "speed limit" in e for e in r["errors"]), r["errors"]
    assert r["outputs_finite"]


def test_ignored_sets_and_unknown_value_references_give_an_error_status_and_never_a_crash(unzipdir, fmu_file):
    from fmpy import read_model_description
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu_file)).modelVariables}
    actions = [STEP, ["set", "DTE", 1.0], ["set", "omega_n", 5.0], ["set", "half_backlash", 1e-4],
               ["set", "data_set", "paper_tables_gte"], ["raw", "setReal", 999], ["raw", "setReal", 999],
               ["raw", "setReal", 999], ["raw", "getReal", 999], ["raw", "setReal", vr["steps_per_mesh_period"]],
               STEP]
    r = _run_cases(unzipdir, {"calls": {"values": {"stiffness_model": "average"}, "actions": actions}})["calls"]
    assert r["statuses"] == [OK] + [FATAL] * 9 + [OK]  # the instance survives every refusal
    for fragment in ("`DTE` is computed by the FMU", "`omega_n` is computed by the FMU",
                     "parameter `half_backlash` is fixed after initialization",
                     "parameter `data_set` is fixed after initialization", "fmi2SetReal: unknown value reference 999",
                     "fmi2GetReal: unknown value reference 999", "is a Integer, not a Real"):
        assert any(fragment in e for e in r["errors"]), (fragment, r["errors"])
    assert r["refusal"] == Refusal.NONE and r["outputs_finite"]


SIMULATE = """
import json, sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
report = {}
try:
    simulate_fmu(sys.argv[1], start_values={"data_set": "nonexistent"}, stop_time=1e-3)
    report["raised"] = None
except FMICallException as exc:
    report["raised"] = [exc.function, exc.status]
inputs = np.array([(0.0, 15688.0), (5e-4, -1.0)], dtype=[("time", float), ("n_s", float)])
result = simulate_fmu(sys.argv[1], start_values={"stiffness_model": "average"}, input=inputs, stop_time=2e-3,
                      output_interval=1e-4, output=["DTE"])
report.update(last_time=float(result["time"][-1]), finite=bool(np.all(np.isfinite(result["DTE"]))))
print(json.dumps(report), flush=True)
"""


def test_fmpy_simulate_fmu_raises_for_a_bad_start_value_and_stops_at_a_refused_step(unzipdir):
    proc = subprocess.run([sys.executable, "-c", SIMULATE, str(unzipdir)], capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["raised"] == ["fmi2ExitInitializationMode", FATAL]
    assert report["last_time"] < 1e-3  # fmi2Discard with fmi2Terminated: fmpy ends the run there
    assert report["finite"]
