"""Companion slaves: each maps its variable table onto :mod:`.physics` through :mod:`fmiglue`.

The FMI part (registration in table order, typed get/set, the doStep guard,
FMU state, the status mapping) is :class:`fmiglue.slave.TableSlave`, shared
with SBGMesh. Parameters are checked at ``exit_initialization_mode``: a bad one
gives a logged message and fmi2Fatal there, and every later ``do_step`` is
refused (fmi2Discard). Outputs change only in ``do_step`` (and at
initialization), never in a getter, so a master's order of getting and setting
between steps cannot change the results; before initialization has finished
they are previewed from the current parameters and inputs (ecospy and libcosim
transfer outputs in initialization mode). Every model state is a registered
variable, so the glue's state (values, time) is the complete state.
"""
from __future__ import annotations

import math

from fmiglue import Refusal
from fmiglue.slave import Refused
from fmiglue.slave import TableSlave as _GlueSlave
from pythonfmu.default_experiment import DefaultExperiment

from . import physics
from .table import LOAD, MOTOR, SHAFT


class TableSlave(_GlueSlave):
    """A companion slave; subclasses implement ``preview``, ``initialize`` and ``advance``."""

    OUTPUTS: frozenset = frozenset()
    POSITIVE: tuple[str, ...] = ()
    """Parameters that must be finite and > 0."""
    STATE_MAGIC = b"SBGCOMP-STATE"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.license = "MIT"
        self.version = "0.1.0"
        self.default_experiment = DefaultExperiment(0.0, 0.1, 1e-5)

    def value_of(self, name):
        """A variable's value; before initialization has finished, outputs are previewed from the
        current parameters and inputs (a master may read them in initialization mode)."""
        if not self.initialized and self._init_error is None and name in self.OUTPUTS:
            try:
                return self.preview()[name]
            except (ArithmeticError, TypeError, ValueError):
                return self._v[name]
        return self._v[name]

    def preview(self) -> dict:
        """Initial outputs from the current parameter and input values."""
        return {}

    def initialize(self):
        problems = [f"`{name}` must be > 0, got {self._v[name]!r}" for name in self.POSITIVE
                    if not self._v[name] > 0.0]
        problems += self.check()
        if problems:
            raise Refused(Refusal.PARAMETER, "; ".join(problems))
        self.start()

    def check(self) -> list[str]:
        """Model-specific parameter problems (empty: none)."""
        return []

    def start(self) -> None:
        """Set the initial outputs (parameters checked)."""

    def step(self, current_time, step_size):
        bad = [v.name for v in self.TABLE if v.causality == "input" and not math.isfinite(self._v[v.name])]
        if bad:
            raise Refused(Refusal.INPUT, f"non-finite inputs {bad}")
        new = self.advance(current_time, step_size)
        bad = [name for name, value in new.items() if not math.isfinite(value)]
        if bad:
            raise Refused(Refusal.DIVERGED, f"non-finite {bad} after the step (unstable? inputs {self.inputs()})")
        self._v.update(new)

    def inputs(self) -> dict:
        return {v.name: self._v[v.name] for v in self.TABLE if v.causality == "input"}


class Motor(TableSlave):
    """Drive motor: rotor inertia (DirectInertia) with rippled torque and optional PI speed control."""

    TABLE = MOTOR
    OUTPUTS = frozenset(v.name for v in MOTOR if v.causality == "output")
    POSITIVE = ("J", "max_substep")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "Drive motor: rotor inertia, mean torque with ripple, optional PI speed controller"

    def check(self):
        v = self._v
        problems = [] if v["controller"] in (0, 1) else [f"`controller` must be 0 or 1, got {v['controller']!r}"]
        if not -1.0 < v["ripple"] < 1.0:
            problems.append(f"`ripple` must be in (-1, 1), got {v['ripple']!r}")
        return problems

    def parameters(self) -> physics.MotorParameters:
        v = self._v
        return physics.MotorParameters(v["J"], v["T0"], v["ripple"], v["ripple_order"], v["ripple_frequency"],
                                       int(v["controller"]), v["Kp"], v["Ki"], v["w_ref0"], v["w_ref_rate"],
                                       v["w_ref_end"])

    def preview(self):
        v, p = self._v, self.parameters()
        return {"phi": v["phi0"], "w": v["w0"], "E_drive": 0.0, "w_ref": physics.speed_reference(p, self._time),
                "tau_drive": physics.motor_torque(p, self._time, v["phi0"], v["w0"], 0.0)}

    def start(self):
        self._p = self.parameters()
        self._v.update(self.preview(), e_int=0.0)

    def advance(self, t, step):
        v = self._v
        if not hasattr(self, "_p"):
            self._p = self.parameters()
        y = physics.rk4(physics.motor_rhs(self._p, v["tau_shaft"]), t, [v["phi"], v["w"], v["E_drive"], v["e_int"]],
                        step, physics.substeps(step, v["max_substep"]))
        t1 = t + step
        return {"phi": y[0], "w": y[1], "E_drive": y[2], "e_int": y[3], "w_ref": physics.speed_reference(self._p, t1),
                "tau_drive": physics.motor_torque(self._p, t1, y[0], y[1], y[3])}


class Shaft(TableSlave):
    """Torsional shaft (SpringDamper): flange angles and speeds in, torque out."""

    TABLE = SHAFT
    OUTPUTS = frozenset(v.name for v in SHAFT if v.causality == "output")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "Torsional shaft (spring-damper): angles and speeds of both flanges in, torque out"

    def check(self):
        v = self._v
        problems = [] if v["extrapolate"] in (0, 1) else [f"`extrapolate` must be 0 or 1, got {v['extrapolate']!r}"]
        problems += [f"`{n}` must be >= 0, got {v[n]!r}" for n in ("c", "d") if not v[n] >= 0.0]
        return problems

    def preview(self):
        # Not from the inputs: in initialization mode they may hold SBGMesh's not-yet-computed zeros.
        return {"tau": self._v["tau_start"], "P_damp": 0.0}

    def start(self):
        self._v.update(self.preview())

    def _torque(self, lead):
        v = self._v
        tau = physics.shaft_torque(v["c"], v["d"], v["phi_a"], v["w_a"], v["phi_b"], v["w_b"], lead)
        return {"tau": tau, "P_damp": v["d"] * (v["w_a"] - v["w_b"]) ** 2}

    def advance(self, t, step):
        return self._torque(step if self._v["extrapolate"] else 0.0)


class Load(TableSlave):
    """Driven rotor (DirectInertia) with drag ``c0 tanh(w / w_smooth) + c2 w |w|``."""

    TABLE = LOAD
    OUTPUTS = frozenset(v.name for v in LOAD if v.causality == "output")
    POSITIVE = ("J", "w_smooth", "max_substep")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "Driven rotor: inertia with speed-dependent drag torque c0 + c2 w^2"

    def preview(self):
        v = self._v
        return {"phi": v["phi0"], "w": v["w0"], "E_drag": 0.0,
                "tau_drag": physics.drag_torque(v["c0"], v["c2"], v["w_smooth"], v["w0"])}

    def start(self):
        self._v.update(self.preview())

    def advance(self, t, step):
        v = self._v
        rhs = physics.load_rhs(v["J"], v["c0"], v["c2"], v["w_smooth"], v["tau"])
        y = physics.rk4(rhs, t, [v["phi"], v["w"], v["E_drag"]], step, physics.substeps(step, v["max_substep"]))
        return {"phi": y[0], "w": y[1], "E_drag": y[2],
                "tau_drag": physics.drag_torque(v["c0"], v["c2"], v["w_smooth"], y[1])}
