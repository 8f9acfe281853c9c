"""The drivetrain as data: components (FMU + parameters), connections, experiment.

Block diagram (docs/drivetrain.md)::

    motor --phi,w--> shaft_in.a   shaft_in.b <--pinion_angle,pinion_speed-- gear
    motor.tau_shaft <--tau-- shaft_in --tau--> gear.T_m
    gear --gear_angle,gear_speed--> shaft_out.a   shaft_out.b <--phi,w-- load
    gear.T_l <--tau-- shaft_out --tau--> load.tau

Each inertia (motor rotor, gear pair, load rotor) integrates its own state
(DirectInertia: torque in, angle and speed out); each shaft computes its torque
from the angles and speeds of its two flanges (SpringDamper). Start values of
every input equal the connected output's initial value (a preloaded static
equilibrium) and each shaft outputs its preload ``tau_start`` until its first
step, so an engine's transfers in initialization mode (ecospy and libcosim
make them while SBGMesh's outputs are still zero) cannot change the run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from sbg_fmu import Model, ModelConfig

from ..regimes import LOW_TORQUE, NOMINAL_TORQUE

GEAR_FMU = "SBGMesh"
FMUS = ("SBGMotor", "SBGShaft", GEAR_FMU, "SBGLoad")


@dataclass(frozen=True)
class Component:
    """One FMU instance: name, model identifier (``<identifier>.fmu``) and its start values by variable."""

    name: str
    fmu: str
    values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """``source.output -> target.input``."""

    source: str
    output: str
    target: str
    input: str


@dataclass(frozen=True)
class Drivetrain:
    """A co-simulation system: components (in Gauss-Seidel order), connections, experiment."""

    name: str
    components: tuple[Component, ...]
    connections: tuple[Connection, ...]
    step: float
    stop_time: float

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise ValueError(f"no component named {name!r}")


@dataclass(frozen=True)
class DrivetrainParameters:
    """Physical parameters of the helicopter-like drivetrain (SI units, gear side = after the mesh).

    Defaults: a small turboshaft (rotor 0.05 kg m^2) on a short stiff input shaft
    (1e4 N m/rad), the SBG pair (ratio 3), a stiffer output shaft (1e5 N m/rad) and a
    rotor (5 kg m^2) with quadratic aerodynamic drag. ``omega_ratio`` sets the
    steady pinion speed (omega_m / omega_n), ``torque`` the pinion torque there.
    """

    torque: float = NOMINAL_TORQUE
    omega_ratio: float = 0.8
    motor_inertia: float = 0.05
    ripple: float = 0.0
    ripple_order: float = 2.0
    input_stiffness: float = 1.0e4
    input_damping: float = 0.05
    output_stiffness: float = 1.0e5
    output_damping: float = 20.0
    load_inertia: float = 5.0
    constant_drag_fraction: float = 0.3
    stiffness_model: str = "adaptive"
    step: float = 2.0e-5
    stop_time: float = 0.05
    max_substep: float = 1.0e-5


@dataclass(frozen=True)
class RunUp:
    """A run-up with the motor's PI speed controller: pinion speed ramps ``start -> end`` (omega_m/omega_n).

    The load drag is a constant torque chosen so that the mean mesh torque stays
    ``torque`` during the ramp (the acceleration torque of the gear and load
    inertias is taken out of the drag).
    """

    start: float = 0.8
    end: float = 1.2
    duration: float = 0.12
    Kp: float = 15.0
    """Proportional gain [N m s/rad]: also damps the motor mode, which the ramp's torque step excites."""
    Ki: float = 1000.0
    torque: float = LOW_TORQUE
    """Pinion torque [N m] of the run-up: the low-torque case, where the resonance near 1 loses contact."""
    load_inertia: float = 0.2
    """Load inertia [kg m^2] of the run-up (a test-rig brake rather than the rotor: keeps the drag positive)."""


def _gear(p: DrivetrainParameters) -> Model:
    return Model(ModelConfig(mode="free", stiffness_model=p.stiffness_model, reference_torque=p.torque),
                 speed=1.0, torque=p.torque)


def run_up_gear(p: DrivetrainParameters = DrivetrainParameters(), run_up: RunUp = RunUp()) -> Model:
    """The gear model of a run-up (pinion torque ``run_up.torque``): its ``gear.omega_n`` is the
    normalising frequency of the run-up's ``omega_m / omega_n`` axis (Eq. 15 at that torque)."""
    return _gear(replace(p, torque=run_up.torque, load_inertia=run_up.load_inertia))


def speed_of_ratio(model: Model, ratio: float) -> float:
    """Pinion speed [rad/s] at ``omega_m / omega_n = ratio``."""
    return ratio * model.gear.omega_n / model.gear.teeth_pinion


def build(p: DrivetrainParameters = DrivetrainParameters(), run_up: RunUp | None = None) -> Drivetrain:
    """The drivetrain at a preloaded equilibrium (steady) or set up for a run-up."""
    if run_up is not None:
        p = replace(p, torque=run_up.torque, load_inertia=run_up.load_inertia)
    gear = _gear(p)
    g = gear.gear
    ratio = g.r_g / g.r_p
    w_p = speed_of_ratio(gear, run_up.start if run_up else p.omega_ratio)
    w_g = w_p / ratio
    t_l = p.torque * ratio
    dte0 = gear.static_dte(p.torque)
    gear_angle0 = -dte0 / g.a / g.r_g
    motor = {"J": p.motor_inertia, "T0": p.torque, "ripple": p.ripple, "ripple_order": p.ripple_order,
             "phi0": p.torque / p.input_stiffness, "w0": w_p, "tau_shaft": p.torque, "max_substep": p.max_substep}
    load = {"J": p.load_inertia, "phi0": gear_angle0 - t_l / p.output_stiffness, "w0": w_g, "tau": t_l,
            "max_substep": p.max_substep}
    stop = p.stop_time
    if run_up is None:
        c0 = p.constant_drag_fraction * t_l
        load.update(c0=c0, c2=(t_l - c0 * math.tanh(w_g)) / w_g**2)
    else:
        alpha_p = (speed_of_ratio(gear, run_up.end) - w_p) / run_up.duration
        inertia_at_pinion = p.motor_inertia + g.inertia_pinion + (g.inertia_gear + p.load_inertia) / ratio**2
        motor.update(T0=p.torque + inertia_at_pinion * alpha_p, controller=1, Kp=run_up.Kp, Ki=run_up.Ki,
                     w_ref0=w_p, w_ref_rate=alpha_p, w_ref_end=speed_of_ratio(gear, run_up.end))
        load.update(c0=t_l - (g.inertia_gear + p.load_inertia) * alpha_p / ratio, c2=0.0)
        stop = run_up.duration
    gear_values = {"mode": "free", "stiffness_model": p.stiffness_model, "reference_torque": p.torque,
                   "T_m": p.torque, "T_l": t_l, "n_s": w_p * 60.0 / (2.0 * math.pi)}
    shaft_in = {"c": p.input_stiffness, "d": p.input_damping, "tau_start": p.torque, "phi_a": motor["phi0"], "w_a": w_p,
                "phi_b": 0.0, "w_b": w_p}
    shaft_out = {"c": p.output_stiffness, "d": p.output_damping, "tau_start": t_l, "phi_a": gear_angle0, "w_a": w_g,
                 "phi_b": load["phi0"], "w_b": w_g}
    # Gauss-Seidel order: the inertias first, then the shafts, so that a shaft sees both of its
    # flanges at the same time level (a mixed pair would be a twist error of H w, ~0.03 rad here).
    components = (Component("motor", "SBGMotor", motor), Component("gear", GEAR_FMU, gear_values),
                  Component("load", "SBGLoad", load), Component("shaft_in", "SBGShaft", shaft_in),
                  Component("shaft_out", "SBGShaft", shaft_out))
    C = Connection
    connections = (
        C("motor", "phi", "shaft_in", "phi_a"), C("motor", "w", "shaft_in", "w_a"),
        C("gear", "pinion_angle", "shaft_in", "phi_b"), C("gear", "pinion_speed", "shaft_in", "w_b"),
        C("shaft_in", "tau", "motor", "tau_shaft"), C("shaft_in", "tau", "gear", "T_m"),
        C("gear", "gear_angle", "shaft_out", "phi_a"), C("gear", "gear_speed", "shaft_out", "w_a"),
        C("load", "phi", "shaft_out", "phi_b"), C("load", "w", "shaft_out", "w_b"),
        C("shaft_out", "tau", "gear", "T_l"), C("shaft_out", "tau", "load", "tau"),
    )
    name = "drivetrain_runup" if run_up else "drivetrain"
    return Drivetrain(name, components, connections, p.step, stop)
