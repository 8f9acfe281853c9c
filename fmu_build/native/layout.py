"""The flat memory the native FMUs' C layer hands to the compiled entries: what lies where.

Three blocks of plain numbers pass between C and the compiled code (``fmu_build.native.entries``),
and C interprets none of them:

* the **mesh data** ``d`` (float64): one file ``resources/<stiffness_model>-<gte_mean>.bin`` per
  stiffness model and GTE-mean option, written at build time by :mod:`fmu_build.native.data` and read
  by C into memory as it is: a header (``D_*`` scalars: sizes, geometry, the mesh's stiffness scalars)
  followed by the GTE, its slope, the two force laws, the Runge-Kutta tableau and its stage fractions
  (the arrays of ``sbg_fmu.equations.MeshTables`` and ``sbg_fmu.integrator.Method``);
* the **instance block** ``f`` (float64) and the **cell block** ``c`` (int64), sized by the entry
  ``sbg_sizes``: the interface values first (:data:`OUT_NAMES`, read by C at ``fmi2GetReal``), then
  the model state, the parameter vector, the run record, the workspace and the slot buffer;
* the **parameter vector** ``q`` (float64, ``Q_*``) C fills from the FMI parameters and inputs.

Status codes of the entries (:data:`CODES`): 0 is OK; each other code names a check and carries a
message format (``printf``, three doubles: the value and two details) that the build writes into the
C layer's message table, so the limits and their wording come from here, not from C.
"""
from __future__ import annotations

from sbg_fmu.model import OUTPUT_NAMES

FORMAT_VERSION = 1.0
(D_VERSION, D_N_COEF, D_N_STAGES, D_FWD_ROWS, D_REV_ROWS, D_FWD_WIDTH, D_REV_WIDTH, D_TEETH, D_R_P, D_R_G, D_A,
 D_K0, D_OMEGA_N_FIXED, D_K_MAX, D_OVERLAP, D_FWD_VALID, D_REV_VALID, D_CAPACITY) = range(18)
D_HEADER = 18
"""Header of the mesh data: format version, sizes (harmonic coefficients, stages, force-law cell rows),
cell widths [m], pinion teeth, mean radii [m], lever a (Eq. 7), k0 [N/m] and a stated omega_n [rad/s]
(``sbg_fmu.parameters.omega_n_source``), the largest tangent stiffness [N/m], the flanks' GTE overlap
[m], the tables' valid gear torques [N m] (0: no load check), the slot-buffer capacity."""

OUT_NAMES = OUTPUT_NAMES + ("DTE_bar_rate", "step_rms_DTE_bar", "step_min_DTE_bar", "step_max_DTE_bar",
                            "step_separation_fraction", "step_backside_fraction", "omega_n")
"""The interface values at the start of the instance block, in this order (FMU variable names)."""
N_OUT = len(OUT_NAMES)
N_STATE = 11
"""Length of the model state vector (``sbg_fmu.model.STATE_FIELDS``)."""
N_SNAPSHOT = N_STATE + N_OUT
"""What an FMU state holds of the compiled side: the model state and the interface values."""

(Q_XI, Q_B, Q_I_P, Q_I_G, Q_MODE, Q_RELATIVE, Q_MIN_STEPS, Q_CONTACT_STEPS, Q_START_TIME, Q_T_M, Q_T_L,
 Q_N_S) = range(12)
N_Q = 12
Q_NAMES = {"damping_ratio": Q_XI, "half_backlash": Q_B, "inertia_pinion": Q_I_P, "inertia_gear": Q_I_G,
           "mode": Q_MODE, "damping_on": Q_RELATIVE, "steps_per_mesh_period": Q_MIN_STEPS,
           "steps_per_contact_period": Q_CONTACT_STEPS, "T_m": Q_T_M, "T_l": Q_T_L, "n_s": Q_N_S}
"""FMU variables that C copies into ``q`` (String values as their index in :data:`CHOICES`)."""
CHOICES = {"mode": ("prescribed", "free"), "damping_on": ("dte_rate", "relative_rate"),
           "stiffness_model": ("average", "adaptive"), "gte_mean": ("removed", "kept")}
"""Allowed values of the String parameters C maps (mode: ``equations.PRESCRIBED``/``FREE``; damping:
``DTE_RATE``/``RELATIVE_RATE``; the last two choose the mesh-data file)."""

CODES = (
    ("OK", "parameter", ""),
    ("DAMPING_RATIO", "parameter", "must satisfy 0 <= xi < 1, got %.17g"),
    ("POSITIVE", "parameter", "must be a finite number > 0, got %.17g"),
    ("STEPS", "parameter", "must be an integer in [%.0f, %.0f], got %.17g"),
    ("CLEARANCE", "parameter",
     "half_backlash = %.3g m is too small: the GTE of the two flanks overlaps by %.3g m, so b must exceed %.3g m"),
    ("NOT_FINITE", "input", "must be finite, got %.17g"),
    ("SPEED_SIGN", "input", "must be > 0 rpm in prescribed-speed mode, got %.17g"),
    ("LOAD", "input", "puts %.6g N m on the gear, more than %g x the tables' valid torque (limit %g N m)"),
    ("SPEED", "input",
     "= %.6g rpm exceeds the speed limit %.6g rpm (one second of simulated time in one doStep's budget of"
     " internal steps at %.0f steps per mesh period)"),
    ("BUDGET", "budget", "the interval needs %.0f internal steps, more than the limit %.0f: split it into"
                         " shorter intervals"),
    ("DIVERGED", "diverged", "integration produced a non-finite state within t = %.9g s + %.3g s"),
    ("RUNAWAY", "diverged", "free-mode runaway: the pinion speed %.6g rpm exceeds the speed limit %.6g rpm"),
    ("STATE", "call", "not a state of this FMU (a non-finite entry or a bad grid reference)"),
    ("LOAD_WARNING", "warning", "puts %.6g N m on the gear, past the tables' valid torque %g N m: the force law"
                                " there is the linear extension of the tables"),
)
"""(name, kind, message format) of every entry status code, code = position. Kinds: which refusal the
FMU reports (``fmiglue.Refusal``), ``warning`` (logged, the call succeeds)."""
CODE = {name: index for index, (name, _, _) in enumerate(CODES)}
(OK, DAMPING_RATIO, POSITIVE, STEPS, CLEARANCE, NOT_FINITE, SPEED_SIGN, LOAD, SPEED, BUDGET, DIVERGED, RUNAWAY,
 STATE, LOAD_WARNING) = range(len(CODES))
