"""``TableSlave``: a pythonfmu slave driven by a variable table, with every refusal visible to the host.

What pythonfmu 0.7.0's C++ wrapper (``pythonfmu-export/src/pythonfmu/fmi2.cpp``
and ``PySlaveInstance.cpp``) makes of the Python side, call by call:

- ``do_step`` returning a false value gives fmi2Discard and sets fmi2Terminated
  (``fmi2GetBooleanStatus``); a true value gives fmi2OK.
- The return value of every other method (set_*, setup_experiment,
  enter/exit_initialization_mode, terminate, the state methods) is ignored:
  fmi2OK whatever it is.
- A Python exception escaping any method gives fmi2Fatal, with the message
  "Fatal py exception encountered: [<call>] ..." logged at status Fatal. Before
  that, ``cleanPyObject()`` releases the wrapper's references to the slave
  class, the slave instance and its log queue but keeps the pointers: the next
  call (or fmi2FreeInstance) works on released objects. After two such
  exceptions the log queue is freed and the host crashes (fmpy: a segfault at
  the third ``setReal([999])``).
- fmi2Error is never returned for anything the Python side does (only for
  C++ exceptions that are not pythonfmu's ``fatal_error``).

At fmi2Instantiate the loader also releases one reference to the entry module's
globals that it does not own; :func:`~fmiglue.pythonfmu070.keep_entry_module_globals` balances it
(every workaround of a pythonfmu defect is in :mod:`fmiglue.pythonfmu070`).

So this class refuses

- in ``doStep``: with a logged message (status Error) and fmi2Discard; the
  state is left as it was and a master may correct the input and call again;
- in any other call: with a logged message and an exception, i.e. fmi2Fatal.
  Before the exception leaves, :func:`~fmiglue.pythonfmu070.balance_release` takes one reference of
  each object pythonfmu is about to release, so the instance stays intact: the
  host gets an error status and never a crash.

:class:`Refused` carries a :class:`~fmiglue.table.Refusal` code, which a table
with a ``refusal`` output publishes (0 after a successful call).
"""
from __future__ import annotations

import functools
import math
from functools import partial

from pythonfmu import Boolean, Fmi2Slave, Integer, Real, String
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability

from . import state as codec
from .pythonfmu070 import balance_release, keep_entry_module_globals
from .table import Refusal

TIME_RTOL = 1e-12
"""Relative tolerance of the ``currentCommunicationPoint`` check."""
_TYPES = {"Real": Real, "Integer": Integer, "String": String, "Boolean": Boolean}
_ZERO = {"Real": 0.0, "Integer": 0, "String": "", "Boolean": False}
_CAST = {"Real": float, "Integer": int, "String": str, "Boolean": bool}


class Refused(Exception):
    """A refused FMI call: ``code`` (:class:`~fmiglue.table.Refusal`) and the message naming what was wrong."""

    def __init__(self, code: Refusal, message: str):
        super().__init__(message)
        self.code = Refusal(code)


def _fmi_call(call: str):
    """Run an FMI method; a refusal is logged and leaves as :class:`Refused` (pythonfmu: fmi2Fatal)."""
    def decorate(method):
        @functools.wraps(method)
        def guarded(self, *args):
            try:
                return method(self, *args)
            except Refused as exc:
                refused = exc
            except Exception as exc:  # noqa: BLE001 - any escaping exception is pythonfmu's fmi2Fatal
                refused = Refused(Refusal.CALL, f"unexpected {type(exc).__name__}: {exc}")
            message = f"{call}: {refused}"
            self._set_refusal(refused.code)
            self.log(message, Fmi2Status.error)
            if self._under_pythonfmu:
                balance_release(self)
            raise Refused(refused.code, message) from None
        return guarded
    return decorate


class TableSlave(Fmi2Slave):
    """A slave whose variables are one table (:class:`fmiglue.table.Variable` rows).

    Subclasses set ``TABLE`` and ``STATE_MAGIC`` and implement the model hooks:
    ``initialize()`` (build the model from the parameters at
    exitInitializationMode; raise :class:`Refused` or ValueError to refuse),
    ``step(t, h)`` (advance exactly ``h``; raise :class:`Refused` to refuse, with
    the state unchanged), and optionally ``enter_initialization()``,
    ``check_value(name, value)``, ``value_of(name)`` (outputs previewed before
    initialization), ``model_state()`` / ``restore_model(obj, values, explicit)``
    for state beyond the variables.

    Values live in one dict, ``self._v``; ``self._explicit`` holds the names of
    the parameters the master set.
    """

    TABLE: tuple = ()
    STATE_MAGIC = b"FMIGLUE-STATE"

    def __init__(self, **kwargs):
        self._under_pythonfmu = kwargs.get("logger") is not None  # the C++ wrapper passes its logger
        if self._under_pythonfmu:
            keep_entry_module_globals(kwargs.get("resources"))
        super().__init__(**kwargs)
        self._v = {v.name: _ZERO[v.type] if v.start is None else v.start for v in self.TABLE}
        self._explicit: set[str] = set()
        self._time = 0.0
        self._initialized = False
        self._init_error: str | None = None
        self.refusal = Refusal.NONE
        self._by_vr = dict(enumerate(self.TABLE))
        self._names = {kind: {vr: v.name for vr, v in self._by_vr.items() if v.type == kind} for kind in _TYPES}
        previews = type(self).value_of is not TableSlave.value_of
        self._read = self.value_of if previews else self._v.__getitem__
        for var in self.TABLE:
            settable = var.causality in ("input", "parameter")
            options = {"causality": Fmi2Causality[var.causality], "variability": Fmi2Variability[var.variability],
                       "description": var.description, "getter": partial(self._v.__getitem__, var.name),
                       "setter": partial(self._v.__setitem__, var.name) if settable else None}
            if var.start is not None:
                options["start"] = var.start
            self.register_variable(_TYPES[var.type](var.name, **options))

    # -- model hooks (defaults) -------------------------------------------------
    def check_value(self, name: str, value) -> str | None:
        """The problem with setting ``name`` to ``value`` (None: none). Default: a Real must be finite."""
        if isinstance(value, float) and not math.isfinite(value):
            return f"`{name}` must be finite, got {value!r}"
        return None

    def value_of(self, name: str):
        """A variable's current value (override to preview outputs before initialization)."""
        return self._v[name]

    def enter_initialization(self) -> None:
        """Hook of fmi2EnterInitializationMode."""

    def initialize(self) -> None:
        """Hook of fmi2ExitInitializationMode: build the model from the parameters."""

    def step(self, current_time: float, step_size: float) -> None:
        """Hook of fmi2DoStep: advance the model by exactly ``step_size`` [s]."""
        raise NotImplementedError

    def model_state(self):
        """JSON-able model state beyond the variables (default: none)."""
        return None

    def restore_model(self, model_state, values: dict, explicit: set) -> None:
        """Restore :meth:`model_state` (raise ValueError if it does not fit this instance)."""

    # -- helpers ----------------------------------------------------------------
    @property
    def initialized(self) -> bool:
        return self._initialized

    def _set_refusal(self, code: Refusal) -> None:
        self.refusal = code if type(code) is Refusal else Refusal(code)  # no Enum call on every doStep
        if "refusal" in self._v:
            self._v["refusal"] = int(code)

    def _variable(self, vr, kind: str):
        var = self._by_vr.get(vr)
        if var is None:
            raise Refused(Refusal.CALL, f"unknown value reference {vr} (this FMU has 0 to {len(self.TABLE) - 1})")
        if var.type != kind:
            raise Refused(Refusal.CALL, f"value reference {vr} (`{var.name}`) is a {var.type}, not a {kind}")
        return var

    # -- get / set --------------------------------------------------------------
    def _get(self, vrs, kind: str) -> list:
        read, names, cast = self._read, self._names[kind], _CAST[kind]
        try:
            return [cast(read(names[vr])) for vr in vrs]
        except KeyError:
            for vr in vrs:
                self._variable(vr, kind)
            raise

    def _set(self, vrs, values, kind: str) -> None:
        checked = []
        for vr, value in zip(vrs, values):
            var = self._variable(vr, kind)
            if var.causality not in ("input", "parameter"):
                raise Refused(Refusal.CALL, f"`{var.name}` is computed by the FMU and cannot be set"
                                            f" (the value {value!r} is refused)")
            if var.causality == "parameter" and var.variability == "fixed" and (
                    self._initialized or self._init_error is not None):
                raise Refused(Refusal.CALL, f"parameter `{var.name}` is fixed after initialization"
                                            f" (the value {value!r} is refused)")
            problem = self.check_value(var.name, value)
            if problem:
                raise Refused(Refusal.PARAMETER if var.causality == "parameter" else Refusal.INPUT, problem)
            checked.append((var, value))
        for var, value in checked:
            self._v[var.name] = value
            if var.causality == "parameter":
                self._explicit.add(var.name)

    @_fmi_call("fmi2GetReal")
    def get_real(self, vrs):
        return self._get(vrs, "Real")

    @_fmi_call("fmi2GetInteger")
    def get_integer(self, vrs):
        return self._get(vrs, "Integer")

    @_fmi_call("fmi2GetBoolean")
    def get_boolean(self, vrs):
        return self._get(vrs, "Boolean")

    @_fmi_call("fmi2GetString")
    def get_string(self, vrs):
        return self._get(vrs, "String")

    @_fmi_call("fmi2SetReal")
    def set_real(self, vrs, values):
        self._set(vrs, values, "Real")

    @_fmi_call("fmi2SetInteger")
    def set_integer(self, vrs, values):
        self._set(vrs, values, "Integer")

    @_fmi_call("fmi2SetBoolean")
    def set_boolean(self, vrs, values):
        self._set(vrs, values, "Boolean")

    @_fmi_call("fmi2SetString")
    def set_string(self, vrs, values):
        self._set(vrs, values, "String")

    # -- initialization ---------------------------------------------------------
    @_fmi_call("fmi2SetupExperiment")
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if not math.isfinite(start_time):
            raise Refused(Refusal.CALL, f"startTime must be finite, got {start_time!r}")
        self._time = float(start_time)

    @_fmi_call("fmi2EnterInitializationMode")
    def enter_initialization_mode(self):
        self.enter_initialization()

    @_fmi_call("fmi2ExitInitializationMode")
    def exit_initialization_mode(self):
        try:
            self.initialize()
        except Refused as exc:
            self._init_error = f"exitInitializationMode: {exc}"
            raise
        except (ValueError, OSError) as exc:
            self._init_error = f"exitInitializationMode: {exc}"
            raise Refused(Refusal.PARAMETER, str(exc)) from None
        self._initialized = True
        self._set_refusal(Refusal.NONE)

    @_fmi_call("fmi2Terminate")
    def terminate(self):
        pass

    # -- stepping ---------------------------------------------------------------
    def do_step(self, current_time, step_size):
        """fmi2DoStep: True (fmi2OK) or a logged refusal and False (fmi2Discard, state unchanged)."""
        try:
            self._check_step(current_time, step_size)
            self.step(current_time, step_size)
        except Refused as exc:
            return self._refuse_step(exc.code, f"doStep at t = {current_time!r} s, step {step_size!r} s: {exc}")
        except Exception as exc:  # noqa: BLE001 - an escaping exception would be fmi2Fatal
            return self._refuse_step(Refusal.CALL, f"doStep at t = {current_time!r} s: unexpected"
                                                   f" {type(exc).__name__}: {exc}")
        self._time = current_time + step_size
        self._set_refusal(Refusal.NONE)
        return True

    def _check_step(self, current_time: float, step_size: float) -> None:
        if not self._initialized:
            raise Refused(Refusal.PARAMETER if self._init_error else Refusal.CALL,
                          self._init_error or "called before exitInitializationMode")
        if not (math.isfinite(step_size) and step_size > 0.0):
            raise Refused(Refusal.CALL, f"communicationStepSize must be finite and > 0, got {step_size!r}")
        t = self._time
        tol = TIME_RTOL * max(abs(t), abs(current_time), step_size)
        if not (math.isfinite(current_time) and abs(current_time - t) <= tol):
            raise Refused(Refusal.CALL, f"currentCommunicationPoint = {current_time!r} s must equal the FMU"
                                        f" time {t!r} s (relative tolerance {TIME_RTOL:g})")

    def _refuse_step(self, code: Refusal, message: str) -> bool:
        self._set_refusal(code)
        self.log(message, Fmi2Status.error)
        return False

    # -- FMU state --------------------------------------------------------------
    @_fmi_call("fmi2GetFMUstate")
    def _get_fmu_state(self):
        bad = [name for name, value in self._v.items() if isinstance(value, float) and not math.isfinite(value)]
        if bad:
            raise Refused(Refusal.CALL, f"the state holds non-finite {bad} and cannot be saved")
        return {"values": dict(self._v), "explicit": sorted(self._explicit), "time": self._time,
                "initialized": self._initialized, "init_error": self._init_error, "model": self.model_state()}

    @_fmi_call("fmi2SetFMUstate")
    def _set_fmu_state(self, state):
        try:
            if "invalid" in state:
                raise ValueError(state["invalid"])
            values, explicit = dict(state["values"]), set(state["explicit"])
            if set(values) != set(self._v):
                raise ValueError(f"the state's variables differ from this FMU's"
                                 f" ({sorted(set(values) ^ set(self._v))})")
            self.restore_model(state["model"], values, explicit)
        except (ValueError, KeyError, TypeError) as exc:
            raise Refused(Refusal.CALL, f"the state cannot be restored ({exc}); the instance is unchanged") from None
        self._v.update(values)  # the registered getters and setters are bound to this dict
        self._explicit = explicit
        self._time = float(state["time"])
        self._initialized, self._init_error = bool(state["initialized"]), state["init_error"]

    @classmethod
    def _fmu_state_to_bytes(cls, state) -> bytes:
        # Called on the class (no instance to balance a refusal with): never raises. A state that
        # cannot be encoded was refused by _get_fmu_state; the fallback decodes as a refused state.
        try:
            return codec.encode(state, cls.STATE_MAGIC)
        except (ValueError, KeyError, TypeError):
            return cls.STATE_MAGIC + bytes([0])

    @classmethod
    def _fmu_state_from_bytes(cls, data):
        # Never raises either: a bad state is refused by _set_fmu_state.
        try:
            return codec.decode(data, cls.STATE_MAGIC)
        except ValueError as exc:
            return {"invalid": str(exc)}
