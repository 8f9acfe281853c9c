"""FMI 2.0 co-simulation slave ``SBGMesh``: the variable table mapped onto :class:`Model`.

The FMI part (registration in table order, typed get/set, the doStep guard,
FMU state, the status mapping) is :class:`fmiglue.slave.TableSlave`, shared
with the companion FMUs; this module only maps the table onto the physics. The
model is built once, at ``exit_initialization_mode``, from the parameters;
``step`` copies the inputs into :meth:`Model.set_inputs`, calls
:meth:`Model.advance` for exactly the communication step and writes the outputs.

Parameters left at their start values take the selected data set's values (the
start values are those of the ``paper_tables_gte`` data set): only parameters the master
sets are passed to :class:`ModelConfig`.

Refusals (status mapping: :mod:`fmiglue.slave`, docs/interoperability.md):

- a parameter outside its range (:func:`sbg_fmu.parameters.validate`) or a
  non-finite value: at the fmi2Set* call (fmi2Fatal, logged);
- a data set that does not load, a backlash below the GTE overlap, an input
  past its hard limit (:mod:`sbg_fmu.validity`): at fmi2ExitInitializationMode
  (fmi2Fatal, logged); every later doStep is refused with the same message;
- a bad input set while stepping, a step over the budget, a non-finite state,
  a free-mode runaway: that doStep (fmi2Discard, logged), the state left as it
  was, the ``refusal`` output says why. Inputs past the tables' range are
  accepted with a logged warning.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

from fmiglue import Refusal
from fmiglue.slave import Refused, TableSlave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

import sbg_fmu
from sbg_fmu import __version__, datasets, jit, parameters, validity
from sbg_fmu.model import Model, SolverError, StepStatistics
from sbg_fmu.parameters import ModelConfig

from .variables import VARIABLES

MAX_STEPS_PER_DO_STEP = 5_000_000
"""Most internal integration steps one ``do_step`` may take (about 10 s of computing here): a
longer step is refused (fmi2Discard) rather than left to look like a hang."""
DEFAULT_STOP_TIME = 0.1
"""Default experiment stop time [s] (about 310 mesh periods at the default n_s)."""
DEFAULT_STEP_SIZE = 1e-4
"""Default experiment communication step [s]."""

INPUTS = tuple(v.name for v in VARIABLES if v.causality == "input")
PARAMETERS = tuple(v.name for v in VARIABLES if v.causality == "parameter")
OUTPUTS = tuple(v.name for v in VARIABLES if v.causality == "output")
BUNDLE_ROOT = Path(sbg_fmu.__file__).resolve().parents[1]
"""Folder holding the ``sbg_fmu`` package this slave runs (the FMU's ``resources/`` when run from an FMU)."""


class SBGMesh(TableSlave):
    """Spiral-bevel-gear mesh (Molaie, Zippo, Pellicano 2025) as an FMI 2.0 co-simulation slave."""

    TABLE = VARIABLES
    STATE_MAGIC = b"SBGMESH-STATE"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "Spiral-bevel-gear torsional mesh dynamics (prescribed-speed SDOF or free 2-DOF)"
        self.version = __version__
        self.license = "MIT"
        self.default_experiment = DefaultExperiment(0.0, DEFAULT_STOP_TIME, DEFAULT_STEP_SIZE)
        self._model: Model | None = None
        self._last: StepStatistics | None = None
        self._warned: set[str] = set()
        self._inputs_in_model: tuple | None = None  # (T_m, T_l, n_s) validated into self._model, see _set_inputs
        resources = kwargs.get("resources")
        bundled_data = Path(resources) / "sbg_fmu" / "data" if resources else None
        self._data_root = bundled_data if bundled_data and bundled_data.is_dir() else datasets.DATA_ROOT
        self._check_bundle(resources)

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
            else:
                problem = jit.bundled_kernels_problem()
                if problem:
                    self.log(problem, Fmi2Status.warning)

    def check_value(self, name: str, value):
        """A non-finite value, or a parameter outside the range :func:`parameters.validate` checks."""
        problem = super().check_value(name, value)
        if problem or name not in PARAMETERS or name == "data_set":
            return problem
        try:
            parameters.validate(ModelConfig(**{name: value}))
        except (ValueError, TypeError) as exc:
            return str(exc)
        return None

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

    def _build(self, config: ModelConfig, values: dict) -> Model:
        """The model of ``config`` at the input values; Refused naming the parameter or input."""
        try:
            model = Model(config, speed=values["n_s"], torque=values["T_m"])
        except (datasets.DataSetError, OSError) as exc:
            raise Refused(Refusal.PARAMETER, f"parameter `data_set` = {values['data_set']!r}: {exc}") from None
        except ValueError as exc:
            raise Refused(Refusal.PARAMETER, str(exc)) from None
        self._set_inputs(model, values)
        return model

    def _set_inputs(self, model: Model, values: dict) -> None:
        """Inputs into the model, with their validity ranges (:mod:`sbg_fmu.validity`).

        The checks depend on the input values alone: the same values the last call set
        into ``self._model`` (and nothing has restored its state since) are not checked again.
        """
        inputs = (values["T_m"], values["T_l"], values["n_s"])
        if model is self._model and inputs == self._inputs_in_model:
            return
        self._inputs_in_model = None
        try:
            model.set_inputs(T_m=values["T_m"], T_l=values["T_l"], n_s=values["n_s"])
        except ValueError as exc:
            raise Refused(Refusal.INPUT, str(exc)) from None
        warnings, errors = validity.check_load(model, values["T_m"], values["T_l"])
        if model.config.mode == "prescribed":
            problem = validity.check_speed(model, values["n_s"], MAX_STEPS_PER_DO_STEP)
            errors += [problem] if problem else []
        if errors:
            raise Refused(Refusal.INPUT, "; ".join(errors))
        for message in warnings:
            if message not in self._warned:
                self._warned.add(message)
                self.log(message, Fmi2Status.warning)
        if model is self._model:
            self._inputs_in_model = inputs

    def enter_initialization(self):
        """Publish the static-equilibrium outputs of the start values already in initialization
        mode (engines read outputs there); problems are reported at exitInitializationMode."""
        try:
            self._write_initial(self._build(self.config(), self._v))
        except (Refused, ValueError, OSError):
            pass

    def initialize(self):
        self._inputs_in_model = None
        self._model = self._build(self.config(), self._v)
        state = self._model.get_state()
        state[4] = self._time  # model time starts at the experiment's start time
        self._model.set_state(state)
        self._write_initial(self._model)

    def _write_initial(self, model: Model) -> None:
        out = model.outputs()
        b = out["DTE_bar"]
        self._write(model, out, StepStatistics(0.0, b * b, b, b, float(out["contact"] == 0),
                                               float(out["contact"] == -1), 0))
        self._last = None
        self._v["omega_n"] = float(model.gear.omega_n)

    # -- stepping ---------------------------------------------------------------
    def step(self, current_time: float, step_size: float) -> None:
        model = self._model
        saved = model.get_state()
        try:
            self._set_inputs(model, self._v)
            steps = model.step_count(step_size)
            if steps > MAX_STEPS_PER_DO_STEP:
                raise Refused(Refusal.BUDGET, f"the interval needs {steps} internal steps, more than the limit"
                                              f" {MAX_STEPS_PER_DO_STEP} (pinion speed {model.inputs['n_s']!r}"
                                              f" rpm): split it into shorter intervals")
            try:
                stats = model.advance(step_size)
            except SolverError as exc:
                raise Refused(Refusal.DIVERGED, str(exc)) from None
            out = model.outputs()
            if not math.isfinite(sum(out.values())):  # one test for all (inf - inf is nan)
                bad = [name for name, value in out.items() if not math.isfinite(value)]
                raise Refused(Refusal.DIVERGED, f"non-finite outputs {bad} after the step")
            if model.config.mode == "free":
                runaway = validity.check_speed(model, validity.pinion_rpm(out["pinion_speed"]),
                                               MAX_STEPS_PER_DO_STEP, "the pinion speed")
                if runaway:
                    raise Refused(Refusal.DIVERGED, f"free-mode runaway: {runaway} (inputs {model.inputs})")
        except Refused:
            self._inputs_in_model = None
            model.set_state(saved)
            raise
        self._write(model, out, stats)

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

    # -- FMU state ------------------------------------------------------------
    def model_state(self):
        return {"model": None if self._model is None else [float(x) for x in self._model.get_state()],
                "last": None if self._last is None else [float(x) for x in self._last]}

    def restore_model(self, model_state, values: dict, explicit: set) -> None:
        self._inputs_in_model = None
        model = None
        if model_state["model"] is not None:
            config = self.config(values, explicit)
            model = self._model
            if model is None or model.config != config:
                try:
                    model = self._build(config, values)
                except Refused as exc:
                    raise ValueError(str(exc)) from None
            model.set_state(model_state["model"])
        last = model_state["last"]
        self._model = model
        self._last = None if last is None else StepStatistics(*last[:-1], int(last[-1]))
