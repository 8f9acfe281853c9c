"""Bad parameters, inputs and data sets, and solver failure: an error status and a logged message naming
the variable and its limit; never a crash, a hang or a NaN output."""
import math
import shutil

import numpy as np
import pytest

from fmu_helpers import OUTPUT_NAMES
from sbg_fmu import datasets

DISCARD = 2


def _assert_refused(fmu, *fragments):
    """doStep is refused (fmi2Discard, terminated), the log names the problem, outputs stay finite."""
    assert fmu.do_step(1e-4) == DISCARD
    assert fmu.terminated()
    assert any(all(f in e for f in fragments) for e in fmu.errors()), fmu.messages
    assert all(math.isfinite(v) for v in fmu.get(*OUTPUT_NAMES).values())


@pytest.mark.parametrize("name,value,limit", [
    ("half_backlash", 0.0, "> 0"),
    ("half_backlash", -1e-6, "> 0"),
    ("half_backlash", math.nan, "> 0"),
    ("damping_ratio", -0.01, "0 <= xi < 1"),
    ("damping_ratio", math.inf, "0 <= xi < 1"),
    ("inertia_gear", -1.0, "> 0"),
    ("pressure_angle", 90.0, "(0, 45)"),
    ("steps_per_mesh_period", 2, "[4, 100000]"),
    ("mode", "sideways", "one of"),
    ("stiffness_model", "linear", "one of"),
])
def test_out_of_range_parameter_is_refused_with_its_name_and_limit(driver, name, value, limit):
    fmu = driver({name: value})
    assert fmu.init_status == 0  # pythonfmu 0.7.0 cannot return fmi2Error here; the message is logged
    assert any(f"`{name}`" in e and limit in e for e in fmu.errors()), fmu.messages
    _assert_refused(fmu, f"`{name}`", limit)


def test_prescribed_speed_not_positive_at_initialization_is_refused(driver):
    fmu = driver({"n_s": 0.0})
    _assert_refused(fmu, "`n_s`", "> 0 rpm")


def test_unknown_data_set_is_refused_naming_data_set_and_the_bundled_sets(driver):
    fmu = driver({"data_set": "no_such_gear"})
    _assert_refused(fmu, "`data_set`", "no_such_gear", "paper")


def test_data_set_folder_with_a_broken_csv_is_refused_naming_the_file_and_line(driver, tmp_path):
    folder = tmp_path / "broken"
    shutil.copytree(datasets.DATA_ROOT / "paper", folder)
    lines = (folder / "forward.csv").read_text().splitlines()
    lines[3] = lines[3].replace(",", ",x", 1)
    (folder / "forward.csv").write_text("\n".join(lines) + "\n")
    fmu = driver({"data_set": str(folder)})
    _assert_refused(fmu, "`data_set`", "forward.csv")


@pytest.mark.parametrize("n_s", [0.0, -1500.0])
def test_prescribed_speed_input_not_positive_is_refused_and_the_state_kept(driver, n_s):
    fmu = driver({"mode": "prescribed", "stiffness_model": "average"})
    assert fmu.do_step(1e-4) == 0
    before = fmu.get(*OUTPUT_NAMES)
    fmu.set(n_s=n_s)
    _assert_refused(fmu, "`n_s`", "> 0 rpm")
    assert fmu.get(*OUTPUT_NAMES) == before
    fmu.set(n_s=15688.0)
    assert fmu.do_step(1e-4) == 0  # the master may correct the input and go on


def test_free_mode_accepts_zero_and_negative_speed_start(driver):
    fmu = driver({"mode": "free", "stiffness_model": "average", "n_s": -100.0})
    assert fmu.do_step(1e-4) == 0, fmu.messages


@pytest.mark.parametrize("name", ["T_m", "T_l", "n_s"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_refused_with_its_name(driver, name, value):
    fmu = driver({"mode": "free", "stiffness_model": "average"})
    fmu.set(**{name: value})
    _assert_refused(fmu, f"`{name}`", "finite")


def test_solver_failure_is_refused_the_state_restored_and_outputs_finite(driver):
    fmu = driver({"stiffness_model": "average"})
    assert fmu.do_step(1e-4) == 0
    before = fmu.get(*OUTPUT_NAMES)
    fmu.set(T_m=1e308)  # finite, but T_m / (r_p a) overflows: the state turns non-finite in the first step
    _assert_refused(fmu, "non-finite state", "T_m")
    assert fmu.get(*OUTPUT_NAMES) == before


def test_step_needing_too_many_internal_steps_is_refused_not_hung(driver):
    fmu = driver({"stiffness_model": "average"})
    fmu.set(n_s=1e12)
    _assert_refused(fmu, "internal steps", "limit", "split it")


def test_parameter_change_after_initialization_is_logged_and_ignored(driver):
    fmu = driver({"stiffness_model": "average"})
    fmu.set(half_backlash=-1.0)
    assert any("`half_backlash` is fixed after initialization" in e for e in fmu.errors())
    assert fmu.get("half_backlash")["half_backlash"] > 0
    assert fmu.do_step(1e-4) == 0
    assert np.isfinite(fmu.get("DTE")["DTE"])


def test_fmpy_simulate_fmu_stops_at_a_refused_step_instead_of_retrying(unzipdir):
    from fmpy import simulate_fmu
    inputs = np.array([(0.0, 15688.0), (5e-4, -1.0)], dtype=[("time", float), ("n_s", float)])
    result = simulate_fmu(unzipdir, start_values={"stiffness_model": "average"}, input=inputs,
                          stop_time=2e-3, output_interval=1e-4, output=["DTE"])
    assert result["time"][-1] < 1e-3  # fmi2Discard with fmi2Terminated: fmpy ends the run there
    assert np.all(np.isfinite(result["DTE"]))


def test_setting_an_output_or_calculated_parameter_is_logged_and_ignored(driver):
    fmu = driver({"stiffness_model": "average"})
    fmu.set(DTE=1.0, omega_n=5.0)
    assert any("`DTE` is computed by the FMU" in e for e in fmu.errors())
    assert any("`omega_n` is computed by the FMU" in e for e in fmu.errors())
    assert fmu.get("omega_n")["omega_n"] == pytest.approx(19714.0, rel=5e-3)  # omega_n(179.04 N m), Eq. 15
    assert fmu.do_step(1e-4) == 0
