"""The FMU (fmpy simulate_fmu and low-level FMU2Slave) equals the direct Python API to 1e-12."""
import numpy as np
import pytest
from fmpy import simulate_fmu

from fmu_helpers import CONFIGS, OUTPUT_NAMES, assert_close, direct_model, direct_outputs

# omega_m / omega_n = 2.34 at T_m = 89.5 N m (the chaotic sweep point) and a speed-up for free mode
INPUTS = {"n_s": 2.34 * 15688.0, "T_m": 89.5, "T_l": 89.5 * 3.0}


@pytest.mark.parametrize("mode,stiffness", CONFIGS)
def test_simulate_fmu_equals_the_direct_api(unzipdir, mode, stiffness):
    period = 60.0 / (12 * INPUTS["n_s"])
    result = simulate_fmu(unzipdir, start_values={"mode": mode, "stiffness_model": stiffness, **INPUTS},
                          stop_time=40 * period, output_interval=period / 3, output=OUTPUT_NAMES)
    model = direct_model(mode, stiffness, **INPUTS)
    times = result["time"]
    assert len(times) == 121
    for k, step in enumerate(np.diff(times), start=1):  # fmpy's own step sizes, replayed exactly
        model.advance(step)
        if k % 10 == 0 or k == len(times) - 1:
            assert_close({n: result[n][k] for n in OUTPUT_NAMES}, direct_outputs(model))


@pytest.mark.parametrize("mode,stiffness", CONFIGS)
def test_low_level_fmu2slave_with_changing_inputs_equals_the_direct_api(driver, mode, stiffness):
    fmu = driver({"mode": mode, "stiffness_model": stiffness, **INPUTS})
    model = direct_model(mode, stiffness, **INPUTS)
    rng = np.random.default_rng(7)
    for k in range(60):
        inputs = {"T_m": 89.5 * (1 + 0.2 * np.sin(k / 5)), "T_l": 268.5 * (1 + 0.1 * np.cos(k / 7)),
                  "n_s": INPUTS["n_s"] * (1 + 0.05 * np.sin(k / 11))}
        step = float(rng.uniform(0.2, 1.5) * 60.0 / (12 * INPUTS["n_s"]))
        fmu.set(**inputs)
        model.set_inputs(**inputs)
        assert fmu.do_step(step) == 0, fmu.messages
        model.advance(step)
        assert_close(fmu.get(*OUTPUT_NAMES), direct_outputs(model))
    assert fmu.get("omega_n")["omega_n"] == model.gear.omega_n
    assert fmu.errors() == []
