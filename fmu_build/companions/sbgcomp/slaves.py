"""pythonfmu slaves of the companion models: each maps its variable table onto :mod:`.physics`.

Every variable of the table is registered in table order (the value-reference
map); values live in one dict. Parameters are checked at
``exit_initialization_mode``; a bad one is logged (status Error) and every
``do_step`` is then refused (fmi2Discard), as for SBGMesh. Outputs change only
in ``do_step`` (and at initialization), never in a getter, so a master's order
of getting and setting between steps cannot change the results.

FMU state: the value dict, the communication time and the initialization
error (JSON through pythonfmu's default codec); every model state is a
registered variable, so that is the complete state.
"""
from __future__ import annotations

import math
from functools import partial

from pythonfmu import Fmi2Slave, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability

from . import physics
from .table import LOAD, MOTOR, SHAFT

_TYPES = {"Real": Real, "Integer": Integer, "String": String}
TIME_RTOL = 1e-12
"""Relative tolerance of the ``currentCommunicationPoint`` check."""


class TableSlave(Fmi2Slave):
    """A slave whose variables come from a table; subclasses implement ``initialize`` and ``advance``."""

    TABLE: tuple = ()
    OUTPUTS: frozenset = frozenset()
    PREVIEW = True
    """Preview outputs in initialization mode (ecospy and libcosim transfer outputs then)."""
    POSITIVE: tuple[str, ...] = ()
    """Parameters that must be finite and > 0."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.license = "MIT"
        self.version = "0.1.0"
        self.default_experiment = DefaultExperiment(0.0, 0.1, 1e-5)
        self._v = {v.name: ({"Real": 0.0, "Integer": 0, "String": ""}[v.type] if v.start is None else v.start)
                   for v in self.TABLE}
        self._time = 0.0
        self._ready = False
        self._init_error = None
        for var in self.TABLE:
            setter = partial(self._v.__setitem__, var.name) if var.causality in ("input", "parameter") else None
            kwargs = {"causality": Fmi2Causality[var.causality], "variability": Fmi2Variability[var.variability],
                      "description": var.description, "getter": partial(self._get, var.name),
                      "setter": setter}
            if var.start is not None:
                kwargs["start"] = var.start
            self.register_variable(_TYPES[var.type](var.name, **kwargs))

    def _get(self, name):
        """A variable's value; before initialization has finished, outputs are previewed from the
        current parameters and inputs (a master may read them in initialization mode)."""
        if not self._ready and self._init_error is None and name in self.OUTPUTS and self.PREVIEW:
            try:
                return self.preview()[name]
            except (ArithmeticError, TypeError, ValueError):
                return self._v[name]
        return self._v[name]

    def preview(self) -> dict:
        """Initial outputs from the current parameter and input values."""
        return {}

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def exit_initialization_mode(self):
        problems = self._check()
        if problems:
            self._init_error = "exitInitializationMode: " + "; ".join(problems)
            self.log(self._init_error, Fmi2Status.error)
            return
        self.initialize()
        self._ready = True

    def _check(self) -> list[str]:
        problems = []
        for var in self.TABLE:
            value = self._v[var.name]
            if var.type == "Real" and not (isinstance(value, (int, float)) and math.isfinite(value)):
                problems.append(f"`{var.name}` must be finite, got {value!r}")
        for name in self.POSITIVE:
            value = self._v[name]
            if isinstance(value, (int, float)) and math.isfinite(value) and not value > 0.0:
                problems.append(f"`{name}` must be > 0, got {value!r}")
        return problems + self.check()

    def check(self) -> list[str]:
        """Model-specific parameter problems (empty: none)."""
        return []

    def do_step(self, current_time, step_size):
        try:
            return self._step(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - an escaping exception would be fmi2Fatal
            return self._refuse(f"doStep at t = {current_time!r} s: unexpected {type(exc).__name__}: {exc}")

    def _step(self, current_time, step_size) -> bool:
        if not self._ready:
            return self._refuse(self._init_error or "doStep: called before exitInitializationMode")
        if not (math.isfinite(step_size) and step_size > 0.0):
            return self._refuse(f"doStep: communicationStepSize must be finite and > 0, got {step_size!r}")
        tol = TIME_RTOL * max(abs(self._time), abs(current_time), step_size)
        if not abs(current_time - self._time) <= tol:
            return self._refuse(f"doStep: currentCommunicationPoint = {current_time!r} s must equal the FMU"
                                f" time {self._time!r} s")
        bad = [v.name for v in self.TABLE if v.causality == "input" and not math.isfinite(self._v[v.name])]
        if bad:
            return self._refuse(f"doStep at t = {current_time!r} s: non-finite inputs {bad}")
        new = self.advance(current_time, step_size)
        bad = [name for name, value in new.items() if not math.isfinite(value)]
        if bad:
            return self._refuse(f"doStep at t = {current_time!r} s, step {step_size!r} s: non-finite {bad}"
                                f" after the step (unstable? inputs {self.inputs()})")
        self._v.update(new)
        self._time = current_time + step_size
        return True

    def inputs(self) -> dict:
        return {v.name: self._v[v.name] for v in self.TABLE if v.causality == "input"}

    def _refuse(self, message: str) -> bool:
        self.log(message, Fmi2Status.error)
        return False

    def _get_fmu_state(self):
        return {"values": dict(self._v), "time": self._time, "ready": self._ready, "init_error": self._init_error}

    def _set_fmu_state(self, state):
        try:
            values = state["values"]
            if set(values) != set(self._v):
                raise ValueError("the state's variables differ from this FMU's")
            self._v.update(values)
            self._time, self._ready = float(state["time"]), bool(state["ready"])
            self._init_error = state["init_error"]
        except (KeyError, TypeError, ValueError) as exc:
            self.log(f"setFMUstate: the state cannot be restored ({exc}); the instance is unchanged",
                     Fmi2Status.error)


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

    def initialize(self):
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

    def initialize(self):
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

    def initialize(self):
        self._v.update(self.preview())

    def advance(self, t, step):
        v = self._v
        rhs = physics.load_rhs(v["J"], v["c0"], v["c2"], v["w_smooth"], v["tau"])
        y = physics.rk4(rhs, t, [v["phi"], v["w"], v["E_drag"]], step, physics.substeps(step, v["max_substep"]))
        return {"phi": y[0], "w": y[1], "E_drag": y[2],
                "tau_drag": physics.drag_torque(v["c0"], v["c2"], v["w_smooth"], y[1])}
