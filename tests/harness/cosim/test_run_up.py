"""Run-up through the main resonance at low torque (89.5 N m): the jump onto the softening branch and contact loss."""
import numpy as np
import pytest

import sbg_fmu
from sbg_fmu.parameters import normalising_frequency
from harness.cosim import checks, engines, master, ssp, system


@pytest.fixture(scope="module")
def run_up(fmus, tmp_path_factory):
    """The run-up (omega_m/omega_n 0.8 -> 1.2 in 0.12 s under PI speed control), run by ecospy (the
    engines agree with the fmpy master, test_ssp_and_engines; ecospy is the fastest here)."""
    sysd = system.build(run_up=system.RunUp())
    package = ssp.write(sysd, fmus, tmp_path_factory.mktemp("runup") / "drivetrain_runup.ssp")
    result = engines.run_ecospy(package, sysd, master.default_record(sysd))
    gear = system.run_up_gear().gear  # the run's axis
    return result, checks.run_up_response(result, gear.omega_n, gear.teeth_pinion)


def test_the_run_up_axis_is_omega_n_at_the_run_up_torque_not_at_the_steady_one():
    axis = system.run_up_gear().gear.omega_n
    assert axis == pytest.approx(normalising_frequency(sbg_fmu.ModelConfig(), system.RunUp().torque), rel=1e-12)
    assert axis < 0.95 * normalising_frequency(sbg_fmu.ModelConfig(), system.DrivetrainParameters().torque)


def test_run_up_holds_the_mesh_torque_and_follows_the_speed_ramp(run_up):
    result, response = run_up
    late = result.window(0.01)
    assert np.mean(result["gear.DMT"][late]) == pytest.approx(89.5, rel=0.1)
    assert response.omega_ratio[0] < 0.85 and response.omega_ratio[-1] > 1.19


def test_run_up_jumps_onto_the_resonance_branch_and_loses_contact(run_up):
    # SDOF reference (sbg_fmu prescribed speed, quasi-static stepped sweep up, 300 + 100 mesh periods per
    # point), on the paper's axis omega_n(89.5 N m) = 17987 rad/s: jump and contact loss at 1.0-1.025,
    # separation fraction up to 0.37. The ramp (about 1.2e-3 in omega_m/omega_n per mesh period) delays
    # the jump past the fold (measured here: contact loss from ~1.11).
    _, response = run_up
    assert 1.02 <= response.separation_onset <= 1.16
    assert response.max_separation > 0.25
    assert np.nanmax(response.peak_to_peak) > 2.5 * response.peak_to_peak[0]
    assert response.jump_size > 0.6 and 1.02 <= response.jump_at <= 1.16
    # at the calibrated xi = 0.02 the softening branch with contact loss reaches past the ramp's
    # end (1.2); below the resonance the mesh stays in contact
    assert np.all(response.separation[response.omega_ratio < 1.0] == 0.0)
