"""Physics of the drivetrain run: power balance and the gear's DTE against the prescribed-speed SDOF model."""
import pytest

from harness.cosim import checks

WINDOW_START = 0.012
"""Start of the steady window [s] (the initial mesh transient has decayed by then)."""

POWER_RTOL = 1e-3
"""Energy balance over the steady window [12, 30] ms, relative to the motor's work. The residual is the
explicit coupling's energy error (zero-order hold) plus the uncounted mesh damping (~1e-5 of the
power) and the trapezoidal damper integral (the CLI's figure: docs/drivetrain.md)."""
DTE_RTOL = 5e-3
"""RMS of lambda/b in the drivetrain against the SDOF model (Eq. 13) at the window's mean speed and
torque. With T_l = T_m r_g/r_p and constant speed the 2-DOF free pair has exactly the SDOF's DTE
equation; the differences are the pinion-speed modulation by the mesh (measured 1.1 % peak-to-peak,
a phase modulation of ~1e-2 rad) and the shaft-torque ripple; measured 1.6e-4."""


def test_power_balance_over_a_steady_window(steady_runs, steady_from_ssd):
    balance = checks.power_balance(steady_runs["fmpy"], steady_from_ssd, WINDOW_START)
    assert balance.input > 0 and balance.output > 0.99 * balance.input
    assert abs(balance.relative_error) < POWER_RTOL, balance


def test_steady_dte_matches_the_prescribed_speed_sdof_model(steady_runs):
    comparison = checks.dte_against_sdof(steady_runs["fmpy"], WINDOW_START)
    assert comparison.omega_ratio == pytest.approx(0.8, abs=2e-3)
    assert comparison.torque == pytest.approx(179.04, rel=2e-3)
    assert abs(comparison.relative_difference) < DTE_RTOL, comparison
    assert abs(comparison.peak_to_peak_relative_difference) < P2P_RTOL, comparison


P2P_RTOL = 0.1
"""Peak-to-peak of lambda/b against the SDOF model. Besides the speed modulation, the shaft dampers act
on the mesh vibration: the input-shaft damper d on the pinion adds about d m_p^2 / (a r_p)^2 ~ 100 N s/m
along the line of action, the output one ~60 N s/m (mesh C = 835 N s/m), so the drivetrain's mesh is
~20 % more damped; away from resonance (0.8) that changes the amplitude by a few per cent (measured
+3.3 %)."""
