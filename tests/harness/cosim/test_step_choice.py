"""Communication step: the analysis of the explicit coupling, and what a too-large step does."""
import numpy as np

from harness.cosim import master, stability, system

TOO_LARGE = 2e-4
"""Ten times the chosen step, above the analysis' critical step (1.26e-4 s): spectral radius ~1.18."""


def test_analysis_chooses_the_example_step_below_the_critical_one():
    params = system.DrivetrainParameters()
    choice = stability.choose_step(params, mesh_period=2.65e-4)
    assert choice.chosen_step == params.step == 2e-5
    assert choice.chosen_step <= choice.critical_step / 2
    assert choice.omega_max_h <= stability.ACCURACY
    c = stability.chain(params)
    assert stability.spectral_radius(c, choice.chosen_step) <= 1.0 + 1e-9
    assert stability.spectral_radius(c, TOO_LARGE) > 1.1


def test_undamped_shafts_make_the_explicit_coupling_unstable_at_any_step():
    # the zero-order hold injects energy; only the shaft damping removes it
    c = stability.chain(system.DrivetrainParameters(input_damping=0.0, output_damping=0.0))
    assert stability.spectral_radius(c, 1e-5) > 1.0 + 1e-6


def test_too_large_step_goes_unstable_in_the_cosimulation(steady_from_ssd, unzipdirs, steady_runs):
    stop = 0.01
    big = master.run(steady_from_ssd, unzipdirs, "jacobi", step=TOO_LARGE, stop_time=stop, stop_on_error=True)
    ref = steady_runs["fmpy"]
    n_ref = int(round(stop / steady_from_ssd.step))
    ref_swing = np.ptp(ref["shaft_in.tau"][: n_ref + 1])
    big_swing = np.ptp(big["shaft_in.tau"])
    assert big.failure is not None or big_swing > 10 * ref_swing, (big_swing, ref_swing)
    # the oscillation grows from step to step (spectral radius > 1), it is not a one-off error
    tau = np.abs(big["shaft_in.tau"] - 179.04)
    quarter = len(tau) // 4
    assert np.max(tau[-quarter:]) > 10 * np.max(tau[:quarter])
