"""Variable tables of the companion FMUs: one table per FMU, order = value-reference map.

Rotational causality follows Modelica's ``Rotational.Examples.GenerationOfFMUs``:
an inertia takes a torque and gives angle and speed (DirectInertia), a
compliance takes the angles and speeds of both flanges and gives the torque
(the SpringDamper pattern). Sign convention: every angle and speed is positive
in the driving direction; a shaft's torque ``tau`` is what flange ``a`` (driving
side) delivers to flange ``b`` (driven side).
"""
from __future__ import annotations

from fmiglue import Variable


V = Variable

_INERTIA_COMMON = (
    V("phi0", "parameter", "fixed", "Real", "rad", 0.0, "initial angle"),
    V("w0", "parameter", "fixed", "Real", "rad/s", 0.0, "initial speed"),
    V("max_substep", "parameter", "fixed", "Real", "s", 1e-5,
      "largest internal RK4 step; a communication step H is split into ceil(H / max_substep) equal steps"),
)

MOTOR: tuple[Variable, ...] = (
    V("tau_shaft", "input", "continuous", "Real", "N.m", 0.0,
      "torque of the input shaft on the rotor (opposes rotation when the motor drives)"),
    V("phi", "output", "continuous", "Real", "rad", None, "rotor angle"),
    V("w", "output", "continuous", "Real", "rad/s", None, "rotor speed"),
    V("tau_drive", "output", "continuous", "Real", "N.m", None, "electromagnetic (drive) torque at the communication point"),
    V("E_drive", "output", "continuous", "Real", "J", None, "work done by the drive torque since the start (integrated)"),
    V("w_ref", "output", "continuous", "Real", "rad/s", None, "speed reference of the controller at the communication point"),
    V("J", "parameter", "fixed", "Real", "kg.m2", 0.02, "rotor inertia"),
    V("T0", "parameter", "fixed", "Real", "N.m", 179.04, "mean torque (the feed-forward torque when the controller is on)"),
    V("ripple", "parameter", "fixed", "Real", "1", 0.0, "relative torque ripple r: T = T_base (1 + r sin(...))"),
    V("ripple_order", "parameter", "fixed", "Real", "1", 2.0, "ripple order k per revolution (angle ripple: sin(k phi))"),
    V("ripple_frequency", "parameter", "fixed", "Real", "rad/s", 0.0,
      "time ripple sin(Omega t) when > 0 (then ripple_order is unused)"),
    V("controller", "parameter", "fixed", "Integer", "", 0, "1: PI speed controller on (T_base = T0 + Kp e + Ki int e), 0: off"),
    V("Kp", "parameter", "fixed", "Real", "N.m.s/rad", 0.0, "proportional gain of the speed controller"),
    V("Ki", "parameter", "fixed", "Real", "N.m/rad", 0.0, "integral gain of the speed controller"),
    V("w_ref0", "parameter", "fixed", "Real", "rad/s", 0.0, "speed reference at t = 0"),
    V("w_ref_rate", "parameter", "fixed", "Real", "rad/s2", 0.0, "speed-reference ramp rate (run-up)"),
    V("w_ref_end", "parameter", "fixed", "Real", "rad/s", 0.0, "speed reference at which the ramp stops"),
    *_INERTIA_COMMON,
    V("e_int", "local", "continuous", "Real", "rad", None, "integral of the speed error (controller state)"),
)

SHAFT: tuple[Variable, ...] = (
    V("phi_a", "input", "continuous", "Real", "rad", 0.0, "angle of flange a (driving side)"),
    V("w_a", "input", "continuous", "Real", "rad/s", 0.0, "speed of flange a"),
    V("phi_b", "input", "continuous", "Real", "rad", 0.0, "angle of flange b (driven side)"),
    V("w_b", "input", "continuous", "Real", "rad/s", 0.0, "speed of flange b"),
    V("tau", "output", "continuous", "Real", "N.m", None,
      "torque from flange a to flange b: c (phi_a - phi_b) + d (w_a - w_b)"),
    V("P_damp", "output", "continuous", "Real", "W", None, "damper power d (w_a - w_b)^2 at the communication point"),
    V("c", "parameter", "fixed", "Real", "N.m/rad", 2.0e4, "torsional stiffness"),
    V("d", "parameter", "fixed", "Real", "N.m.s/rad", 1.0, "torsional damping"),
    V("extrapolate", "parameter", "fixed", "Integer", "", 1,
      "1: tau at the step end from the angles extrapolated with the flange speeds (phi + H w); 0: hold (tau from the step-start inputs)"),
    V("tau_start", "parameter", "fixed", "Real", "N.m", 0.0,
      "torque output until the first doStep (the preload): masters transfer outputs in initialization mode,"
      " before the connected angles are valid"),
)

LOAD: tuple[Variable, ...] = (
    V("tau", "input", "continuous", "Real", "N.m", 0.0, "driving torque of the output shaft on the rotor"),
    V("phi", "output", "continuous", "Real", "rad", None, "rotor angle"),
    V("w", "output", "continuous", "Real", "rad/s", None, "rotor speed"),
    V("tau_drag", "output", "continuous", "Real", "N.m", None, "drag torque c0 tanh(w / w_smooth) + c2 w |w| at the communication point"),
    V("E_drag", "output", "continuous", "Real", "J", None, "work absorbed by the drag since the start (integrated)"),
    V("J", "parameter", "fixed", "Real", "kg.m2", 2.0, "rotor inertia"),
    V("c0", "parameter", "fixed", "Real", "N.m", 0.0, "constant drag torque"),
    V("c2", "parameter", "fixed", "Real", "N.m.s2/rad2", 0.0, "quadratic drag coefficient"),
    V("w_smooth", "parameter", "fixed", "Real", "rad/s", 1.0, "speed over which the constant drag turns on (tanh)"),
    *_INERTIA_COMMON,
)

TABLES = {"Motor": MOTOR, "Shaft": SHAFT, "Load": LOAD}
"""Model identifier -> variable table."""
