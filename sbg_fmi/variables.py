"""The FMU's variable table: the interface contract, in one place.

pythonfmu assigns value references in registration order, so this table's
order *is* the value-reference map: new variables are only ever appended
(a test freezes the map). Names follow the contract in DESIGN.md.
"""
from __future__ import annotations

from fmiglue import Variable

from sbg_fmu import datasets
from sbg_fmu.parameters import ModelConfig

_PAPER_SET = datasets.load("paper_tables_gte")
_PAPER = _PAPER_SET.values
_DEFAULT = ModelConfig()


V = Variable
VARIABLES: tuple[Variable, ...] = (
    # inputs
    V("T_m", "input", "continuous", "Real", "N.m", _PAPER["nominal_torque"], "pinion (input) torque T_m"),
    V("T_l", "input", "continuous", "Real", "N.m", _PAPER["nominal_torque"] * _PAPER["teeth_gear"] / _PAPER["teeth_pinion"], "gear load torque T_l (free mode; opposes the gear rotation)"),
    V("n_s", "input", "continuous", "Real", "rpm", 15688.0,
      "pinion speed n_s (prescribed mode); in free mode its start value is the initial pinion speed"),
    # outputs
    V("DTE", "output", "continuous", "Real", "m", None, "dynamic transmission error lambda along the line of action (Eq. 7)"),
    V("DTE_bar", "output", "continuous", "Real", "1", None, "lambda / b (Eq. 10)"),
    V("DTE_dot", "output", "continuous", "Real", "m/s", None, "d lambda / dt"),
    V("DMT", "output", "continuous", "Real", "N.m",
      None, "dynamic mesh torque about the pinion axis r_p a F_n (= a times Eq. 19); its mean equals T_m"),
    V("contact", "output", "discrete", "Integer", "", None, "+1 forward contact, 0 separated, -1 backside contact"),
    V("mesh_stiffness", "output", "continuous", "Real", "N/m", None, "secant mesh stiffness F_el / deflection (Eq. 1), 0 when separated"),
    V("mesh_phase", "output", "continuous", "Real", "rad", None, "mesh phase N_p phi_p modulo 2 pi"),
    V("pinion_speed", "output", "continuous", "Real", "rad/s", None, "pinion angular speed"),
    V("pinion_angle", "output", "continuous", "Real", "rad", None, "pinion angle phi_p"),
    V("gear_speed", "output", "continuous", "Real", "rad/s", None, "gear angular speed"),
    V("gear_angle", "output", "continuous", "Real", "rad", None, "gear angle theta_g"),
    V("DTE_bar_rate", "output", "continuous", "Real", "1", None, "d(lambda/b)/d tau with tau = omega_n t (Eq. 10)"),
    V("step_rms_DTE_bar", "output", "discrete", "Real", "1", None, "RMS of lambda/b over the last communication step (integrated)"),
    V("step_min_DTE_bar", "output", "discrete", "Real", "1", None, "minimum of lambda/b over the last communication step"),
    V("step_max_DTE_bar", "output", "discrete", "Real", "1", None, "maximum of lambda/b over the last communication step"),
    V("step_separation_fraction", "output", "discrete", "Real", "1", None, "fraction of the last communication step without contact"),
    V("step_backside_fraction", "output", "discrete", "Real", "1", None, "fraction of the last communication step in backside contact"),
    # parameters
    V("mode", "parameter", "fixed", "String", "", _DEFAULT.mode, "kinematic mode: 'prescribed' (SDOF, Eq. 13) or 'free' (2-DOF, Eqs. 4-5)"),
    V("stiffness_model", "parameter", "fixed", "String", "", _DEFAULT.stiffness_model, "mesh stiffness: 'adaptive' (Eq. 18) or 'average' (Eq. 17)"),
    V("data_set", "parameter", "fixed", "String", "", _DEFAULT.data_set, "gear-pair data set (name under resources/data or a folder path)"),
    V("damping_ratio", "parameter", "fixed", "Real", "1", _PAPER["damping_ratio"], "mesh damping ratio xi (Eq. 12)"),
    V("half_backlash", "parameter", "fixed", "Real", "m", _PAPER["half_backlash"], "half backlash b along the line of action"),
    V("reference_torque", "parameter", "fixed", "Real", "N.m", _PAPER["nominal_torque"], "pinion torque at which average MS is evaluated"),
    V("inertia_pinion", "parameter", "fixed", "Real", "kg.m2", _PAPER["inertia_pinion"], "pinion polar inertia I_p"),
    V("inertia_gear", "parameter", "fixed", "Real", "kg.m2", _PAPER["inertia_gear"], "gear polar inertia I_g"),
    V("pressure_angle", "parameter", "fixed", "Real", "deg", _PAPER["pressure_angle"], "normal pressure angle alpha"),
    V("steps_per_mesh_period", "parameter", "fixed", "Integer", "", _DEFAULT.steps_per_mesh_period, "integrator resolution: minimum steps per mesh period"),
    V("steps_per_contact_period", "parameter", "fixed", "Integer", "", _DEFAULT.steps_per_contact_period, "integrator resolution: minimum steps per contact oscillation period"),
    V("omega_n", "calculatedParameter", "fixed", "Real", "rad/s", None, "normalising natural frequency omega_n (omega_m/omega_n = N_p n_s 2 pi / 60 / omega_n)"),
    V("refusal", "output", "discrete", "Integer", "", None,
      "why the last call was refused (fmiglue.Refusal): 0 none, 1 parameter, 2 input, 3 call, 4 step budget,"
      " 5 diverged (non-finite state or free-mode runaway)"),
    V("damping_on", "parameter", "fixed", "String", "", _PAPER_SET.options["damping_on"], "mesh damping on 'dte_rate' (lambda_dot, Eq. 13) or 'relative_rate' (lambda_dot - e_dot of the drive flank, Eq. 8); not set: the data set's option"),
    V("gte_mean", "parameter", "fixed", "String", "", _PAPER_SET.options["gte_mean"], "flank GTE mean: 'removed' (e = gte_sign r_g a (a10 - mean a10)) or 'kept' (e = gte_sign r_g a a10); not set: the data set's option"),
)
