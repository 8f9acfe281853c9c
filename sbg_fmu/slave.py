"""FMI 2.0 co-simulation slave ``SBGMesh`` (pythonfmu): the variable table mapped onto :class:`Model`.

The slave is thin. Every variable of :data:`sbg_fmu.variables.VARIABLES` is
registered in table order (that order is the value-reference map); the model
is built once, at ``exit_initialization_mode``, from the parameters; ``do_step``
copies the inputs into :meth:`Model.set_inputs`, calls :meth:`Model.advance`
for exactly the communication step and writes the outputs.

Parameters left at their start values take the selected data set's values
(the start values are those of the ``paper`` data set): only parameters the
master sets are passed to :class:`ModelConfig`.

Errors never leave Python (pythonfmu turns an escaping exception into
fmi2Fatal). pythonfmu 0.7.0 can only report fmi2OK, fmi2Discard (``do_step``
returns False; the wrapper then also reports ``fmi2Terminated``) or fmi2Fatal,
so a failure is reported as a logged message (status ``fmi2Error``, category
``logStatusError``) naming the variable and its limit, plus fmi2Discard from
``fmi2DoStep``:

- a bad parameter or data set: logged at ``exit_initialization_mode``; every
  later ``do_step`` is refused with the same message;
- a bad input, a wrong ``currentCommunicationPoint``, a step <= 0 or a solver
  failure: that ``do_step`` is refused and the state left as it was, so the
  master may correct the input and call again.

FMU state (get/set/serialize) holds the complete model state
(:meth:`Model.get_state`: integrator state, mesh phase via the pinion angle,
time and step counter, inputs), every variable's value, the last step's
statistics and the communication time; :mod:`sbg_fmu.state_codec` gives its bytes.
"""
from __future__ import annotations

import math
import sys
from functools import partial
from pathlib import Path

from pythonfmu import Fmi2Slave, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability

from . import __version__, datasets, state_codec
from .model import Model, SolverError, StepStatistics
from .parameters import ModelConfig
from .variables import VARIABLES

TIME_RTOL = 1e-12
"""Relative tolerance of the ``currentCommunicationPoint`` check."""
MAX_STEPS_PER_DO_STEP = 5_000_000
"""Most internal integration steps one ``do_step`` may take (about 10 s of computing here): a
longer step is refused (fmi2Discard) rather than left to look like a hang."""
DEFAULT_STOP_TIME = 0.1
"""Default experiment stop time [s] (about 310 mesh periods at the default n_s)."""
DEFAULT_STEP_SIZE = 1e-4
"""Default experiment communication step [s]."""

_TYPES = {"Real": Real, "Integer": Integer, "String": String}
INPUTS = tuple(v.name for v in VARIABLES if v.causality == "input")
PARAMETERS = tuple(v.name for v in VARIABLES if v.causality == "parameter")
OUTPUTS = tuple(v.name for v in VARIABLES if v.causality == "output")
BUNDLE_ROOT = Path(__file__).resolve().parents[1]
"""Folder holding this ``sbg_fmu`` package (the FMU's ``resources/`` when run from an FMU)."""


def _zero(var) -> object:
    return {"Real": 0.0, "Integer": 0, "String": ""}[var.type]


class SBGMesh(Fmi2Slave):
    """Spiral-bevel-gear mesh (Molaie, Zippo, Pellicano 2025) as an FMI 2.0 co-simulation slave."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "Spiral-bevel-gear torsional mesh dynamics (prescribed-speed SDOF or free 2-DOF)"
        self.version = __version__
        self.license = "MIT"
        self.default_experiment = DefaultExperiment(0.0, DEFAULT_STOP_TIME, DEFAULT_STEP_SIZE)
        self._v = {v.name: _zero(v) if v.start is None else v.start for v in VARIABLES}
        self._explicit: set[str] = set()
        self._model: Model | None = None
        self._init_error: str | None = None
        self._last: StepStatistics | None = None
        self._time = 0.0
        resources = kwargs.get("resources")
        bundled_data = Path(resources) / "data" if resources else None
        self._data_root = bundled_data if bundled_data and bundled_data.is_dir() else datasets.DATA_ROOT
        for var in VARIABLES:
            self._register(var)
        self._real_names = {vr: v.name for vr, v in self.vars.items() if isinstance(v, Real)}
        self._check_bundle(kwargs.get("resources"))

    # -- registration ---------------------------------------------------------
    def _register(self, var) -> None:
        if var.causality == "input":
            setter = partial(self._v.__setitem__, var.name)
        elif var.causality == "parameter":
            setter = partial(self._set_parameter, var.name)
        else:  # outputs and calculated parameters: refused (pythonfmu would raise, i.e. fmi2Fatal)
            setter = partial(self._refuse_set, var.name)
        kwargs = {"causality": Fmi2Causality[var.causality], "variability": Fmi2Variability[var.variability],
                  "description": var.description, "getter": partial(self._v.__getitem__, var.name),
                  "setter": setter}
        if var.start is not None:
            kwargs["start"] = var.start
        self.register_variable(_TYPES[var.type](var.name, **kwargs))

    def get_real(self, vrs):
        """fmi2GetReal: the values straight from the variable dict (pythonfmu's generic
        version calls one getter per reference; this is the per-step hot path of a master)."""
        v, names = self._v, self._real_names
        try:
            return [float(v[names[vr]]) for vr in vrs]
        except KeyError:
            bad = [vr for vr in vrs if vr not in names]
            raise TypeError(f"value references {bad} are not Real variables of this FMU") from None

    def _set_parameter(self, name: str, value) -> None:
        if self._model is not None or self._init_error is not None:
            self.log(f"parameter `{name}` is fixed after initialization: the value {value!r} is ignored",
                     Fmi2Status.error)
            return
        self._v[name] = value
        self._explicit.add(name)

    def _refuse_set(self, name: str, value) -> None:
        self.log(f"variable `{name}` is computed by the FMU and cannot be set: the value {value!r} is ignored",
                 Fmi2Status.error)

    def _check_bundle(self, resources) -> None:
        """Keep one ``resources`` entry on sys.path; say which sbg_fmu runs if not the bundled one."""
        if resources:
            while sys.path.count(resources) > 1:
                sys.path.reverse()
                sys.path.remove(resources)
                sys.path.reverse()
            bundled = Path(resources).resolve()
            if (bundled / "sbg_fmu").is_dir() and bundled != BUNDLE_ROOT:
                self.log(f"the host had already imported sbg_fmu {__version__} from {BUNDLE_ROOT}; this"
                         f" instance runs that copy, not the one bundled in {bundled}", Fmi2Status.warning)

    # -- initialization -------------------------------------------------------
    def config(self, values: dict | None = None, explicit=None) -> ModelConfig:
        """The :class:`ModelConfig` of the parameter values (only explicitly set ones override the data set)."""
        values = self._v if values is None else values
        explicit = self._explicit if explicit is None else explicit
        fields = {name: values[name] for name in PARAMETERS
                  if name in explicit or name in ("mode", "stiffness_model", "data_set")}
        own = self._data_root / str(fields["data_set"])
        if Path(fields["data_set"]).name == fields["data_set"] and (own / "parameters.json").is_file():
            fields["data_set"] = str(own)  # this instance's own resources/data, whichever sbg_fmu runs
        return ModelConfig(**fields)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def exit_initialization_mode(self):
        try:
            self._model = self._build(self.config(), self._v)
        except (ValueError, OSError) as exc:  # includes datasets.DataSetError
            where = f"parameter `data_set` = {self._v['data_set']!r}: " if isinstance(
                exc, (datasets.DataSetError, OSError)) else ""
            self._init_error = f"exitInitializationMode: {where}{exc}"
            self.log(self._init_error, Fmi2Status.error)
            return
        state = self._model.get_state()
        state[4] = self._time  # model time starts at the experiment's start time
        self._model.set_state(state)
        self._write_initial(self._model)

    def enter_initialization_mode(self):
        """Publish the static-equilibrium outputs of the start values already in initialization
        mode (engines read outputs there); problems are reported at exitInitializationMode."""
        try:
            self._write_initial(self._build(self.config(), self._v))
        except (ValueError, OSError):
            pass

    def _write_initial(self, model: Model) -> None:
        out = model.outputs()
        b = out["DTE_bar"]
        self._write(model, out, StepStatistics(0.0, b * b, b, b, float(out["contact"] == 0),
                                               float(out["contact"] == -1), 0))
        self._last = None
        self._v["omega_n"] = float(model.gear.omega_n)

    @staticmethod
    def _build(config: ModelConfig, values: dict) -> Model:
        for name in INPUTS:
            value = values[name]
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"input `{name}` must be finite, got {value!r}")
        model = Model(config, speed=values["n_s"], torque=values["T_m"])
        model.set_inputs(T_m=values["T_m"], T_l=values["T_l"], n_s=values["n_s"])
        return model

    # -- stepping ---------------------------------------------------------------
    def do_step(self, current_time, step_size):
        try:
            return self._step(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - an escaping exception would be fmi2Fatal
            return self._refuse(f"doStep at t = {current_time!r} s: unexpected {type(exc).__name__}: {exc}")

    def _step(self, current_time: float, step_size: float) -> bool:
        model = self._model
        if model is None:
            return self._refuse(self._init_error or "doStep: called before exitInitializationMode")
        if not (math.isfinite(step_size) and step_size > 0.0):
            return self._refuse(f"doStep: communicationStepSize must be finite and > 0, got {step_size!r}")
        t = self._time
        tol = TIME_RTOL * max(abs(t), abs(current_time), step_size)
        if not (math.isfinite(current_time) and abs(current_time - t) <= tol):
            return self._refuse(f"doStep: currentCommunicationPoint = {current_time!r} s must equal the FMU"
                                f" time {t!r} s (relative tolerance {TIME_RTOL:g})")
        saved = model.get_state()
        v = self._v
        try:
            model.set_inputs(T_m=v["T_m"], T_l=v["T_l"], n_s=v["n_s"])
            stats = model.advance(step_size, max_steps=MAX_STEPS_PER_DO_STEP)
            out = model.outputs()
            if not math.isfinite(sum(out.values())):  # one test for all (inf - inf is nan)
                bad = [name for name, value in out.items() if not math.isfinite(value)]
                raise SolverError(f"non-finite outputs {bad} after the step")
        except (ValueError, SolverError) as exc:
            model.set_state(saved)
            return self._refuse(f"doStep at t = {current_time!r} s, step {step_size!r} s: {exc}")
        self._write(model, out, stats)
        self._time = current_time + step_size
        return True

    def _write(self, model: Model, out: dict, stats: StepStatistics) -> None:
        v = self._v
        v.update(out)
        v["DTE_bar_rate"] = float(model.dimensionless_rate())
        v["step_rms_DTE_bar"] = math.sqrt(stats.mean_square_dte_bar)
        v["step_min_DTE_bar"] = float(stats.min_dte_bar)
        v["step_max_DTE_bar"] = float(stats.max_dte_bar)
        v["step_separation_fraction"] = float(stats.separation_fraction)
        v["step_backside_fraction"] = float(stats.backside_fraction)
        self._last = stats

    def _refuse(self, message: str) -> bool:
        self.log(message, Fmi2Status.error)
        return False

    # -- FMU state ------------------------------------------------------------
    def _get_fmu_state(self):
        last = None if self._last is None else [float(x) for x in self._last]
        return {"values": dict(self._v), "explicit": sorted(self._explicit),
                "model": None if self._model is None else self._model.get_state(),
                "time": self._time, "last": last, "init_error": self._init_error}

    def _set_fmu_state(self, state):
        try:
            if "invalid" in state:
                raise ValueError(state["invalid"])
            self._restore(state)
        except (ValueError, KeyError, TypeError) as exc:
            self.log(f"setFMUstate: the state cannot be restored ({exc}); the instance is unchanged",
                     Fmi2Status.error)

    def _restore(self, state: dict) -> None:
        values, explicit = dict(state["values"]), set(state["explicit"])
        if set(values) != set(self._v):
            raise ValueError(f"the state's variables differ from this FMU's ({sorted(set(values) ^ set(self._v))})")
        model = None
        if state["model"] is not None:
            config = self.config(values, explicit)
            model = self._model
            if model is None or model.config != config:
                model = self._build(config, values)
            model.set_state(state["model"])
        last = state["last"]
        self._v.update(values)  # the registered getters and setters are bound to this dict
        self._explicit, self._model = explicit, model
        self._time = float(state["time"])
        self._init_error = state["init_error"]
        self._last = None if last is None else StepStatistics(*last[:-1], int(last[-1]))

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return state_codec.encode(state)

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        try:
            return state_codec.decode(data)
        except ValueError as exc:  # reported by _set_fmu_state: an exception here would be fmi2Fatal
            return {"invalid": str(exc)}
