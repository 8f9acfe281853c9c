"""The reference backend: ``SBGMesh.fmu`` driven through fmpy (FMI 2.0 co-simulation).

One :class:`fmpy.fmi2.FMU2Slave` instance per sweep, reused for every speed
point: the speed input ``n_s`` changes between points, ``doStep`` advances by
whole mesh periods, the ``step_*`` outputs give the statistics integrated over
the last ``doStep``, and the FMU state is serialised for checkpoints.

Every refused or failed FMI call raises :class:`sbg_fmi.errors.FmuError` with
the call, fmpy's status, the FMU's own message and its ``refusal`` output
(``diverged``), so that a sweep decides on fields, not on log text.
"""
from __future__ import annotations

import math
import shutil
import struct

from fmpy.fmi1 import FMICallException

from fmiglue import Refusal
from sbg_fmi.errors import STATUS, FmuError

from .spec import ModelSpec, PeriodSample

_SAMPLE_OUTPUTS = ("DTE_bar", "DTE_bar_rate", "mesh_phase", "DMT", "step_rms_DTE_bar",
                   "step_min_DTE_bar", "step_max_DTE_bar", "step_separation_fraction",
                   "step_backside_fraction")
_TIME = struct.Struct("<d")


def _teeth_and_omega_n(spec: ModelSpec) -> tuple[int, float]:
    """Pinion teeth and the model's ``omega_n(T_m)`` [rad/s] the FMU must report (Eq. 15)."""
    from sbg_fmu import datasets

    from .spec import model_omega_n
    return int(datasets.load(spec.data_set)["teeth_pinion"]), model_omega_n(spec)


def _keep_last(log: list, limit: int = 20):
    """``on_message`` for :func:`sbg_fmi.driver.logging_callbacks` keeping the last messages."""
    def on_message(status, _category, message):
        log.append((status, message))
        del log[:-limit]
    return on_message


class FmuBackend:
    """:class:`harness.spec.Backend` on ``SBGMesh.fmu`` through fmpy.

    Parameters
    ----------
    spec : ModelSpec
        Model definition; ``spec.fmu_path`` is the FMU file.
    ratio : float
        ``omega_m / omega_n`` of the first point (the speed input's start value).
    """

    name = "fmu"

    def __init__(self, spec: ModelSpec, ratio: float):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

        from sbg_fmi.driver import logging_callbacks

        self._md = md = read_model_description(spec.fmu_path)
        self._vr = {v.name: v.valueReference for v in md.modelVariables}
        missing = [n for n in _SAMPLE_OUTPUTS + ("n_s", "T_m", "T_l", "omega_n", "refusal") if n not in self._vr]
        if missing:
            raise ValueError(f"{spec.fmu_path}: the model description lacks {missing} (an FMU of another version?)")
        self._dir = extract(spec.fmu_path)
        self._teeth, omega_n = _teeth_and_omega_n(spec)
        self.omega_n = omega_n if spec.omega_n is None else float(spec.omega_n)
        self._fmu = fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dir,
                                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="sweep")
        self._log: list[tuple[str, str]] = []
        self._callbacks = logging_callbacks(_keep_last(self._log))
        try:
            fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception:  # noqa: BLE001 - fmpy raises a bare Exception when fmi2Instantiate returns NULL
            self._fmu = None
            self.close()
            raise self._error("fmi2Instantiate", None) from None
        self._call = "fmi2SetupExperiment"
        try:
            fmu.setupExperiment(startTime=0.0)
            self._set_parameters(spec, ratio)
            self._call = "fmi2EnterInitializationMode"
            fmu.enterInitializationMode()
            self._call = "fmi2ExitInitializationMode"
            fmu.exitInitializationMode()
        except FMICallException as exc:
            error = self._error(self._call, exc.status)
            self.close()
            raise error from None
        reported = self._fmu.getReal([self._vr["omega_n"]])[0]
        if not math.isclose(reported, omega_n, rel_tol=1e-12):
            raise ValueError(f"{spec.fmu_path}: FMU omega_n = {reported} rad/s differs from the model's"
                             f" omega_n(T_m) = {omega_n} (an FMU built from other data?)")
        self._time = 0.0
        # the sample's value references and values as ctypes arrays, made once (fmpy's getReal builds
        # both on every call)
        self._out_refs = (fmi2ValueReference * len(_SAMPLE_OUTPUTS))(*(self._vr[n] for n in _SAMPLE_OUTPUTS))
        self._out_values = (fmi2Real * len(_SAMPLE_OUTPUTS))()

    def _set_parameters(self, spec: ModelSpec, ratio: float) -> None:
        """Set one variable per call, so that a refusal names the variable (``self._call``)."""
        fmu, vr = self._fmu, self._vr
        strings = {"mode": "prescribed", "stiffness_model": spec.stiffness, "data_set": spec.data_set,
                   "damping_on": spec.damping_on, "gte_mean": spec.gte_mean}
        strings = {k: v for k, v in strings.items() if v is not None}
        for name, value in strings.items():
            self._call = f"fmi2SetString({name})"
            fmu.setString([vr[name]], [value])
        reals = {"reference_torque": spec.torque, "damping_ratio": spec.damping_ratio,
                 "half_backlash": spec.half_backlash, "inertia_pinion": spec.inertia_pinion,
                 "inertia_gear": spec.inertia_gear}
        reals = {k: v for k, v in reals.items() if v is not None}
        from sbg_fmu import datasets
        data = datasets.load(spec.data_set)
        reals.update(T_m=spec.torque, T_l=spec.torque * data["mean_radius_gear"] / data["mean_radius_pinion"],
                     n_s=self._rpm(ratio))
        for name, value in reals.items():
            self._call = f"fmi2SetReal({name})"
            fmu.setReal([vr[name]], [value])

    def _rpm(self, ratio: float) -> float:
        return ratio * self.omega_n * 60.0 / (2.0 * math.pi * self._teeth)

    def _error(self, call: str, status: int | None) -> FmuError:
        """A picklable :class:`FmuError` (fmpy's exception is not): the call, its status, the FMU's
        last error message and, after a refused step, whether the state diverged (``refusal``)."""
        diverged = False
        if status == 2:  # after fmi2Discard the instance still answers: read why it refused
            diverged = self._fmu.getInteger([self._vr["refusal"]])[0] == Refusal.DIVERGED
        errors = [m for s, m in self._log if s in ("Error", "Fatal") and not m.startswith("Fatal py exception")]
        reason = errors[-1] if errors else (self._log[-1][1] if self._log else "no message")
        return FmuError(call, None if status is None else STATUS[status], reason, diverged,
                        tuple(f"{s}: {m}" for s, m in self._log[-5:]))

    def set_omega_ratio(self, ratio: float) -> None:
        try:
            self._fmu.setReal([self._vr["n_s"]], [self._rpm(ratio)])
        except FMICallException as exc:
            raise self._error(f"fmi2SetReal(n_s) for omega_m/omega_n = {ratio}", exc.status) from None

    def advance(self, duration: float) -> PeriodSample:
        try:
            self._fmu.doStep(currentCommunicationPoint=self._time, communicationStepSize=duration)
        except FMICallException as exc:  # fmpy raises on status Discard and worse
            raise self._error(f"fmi2DoStep(t = {self._time!r}, h = {duration!r})", exc.status) from None
        self._time += duration
        fmu = self._fmu
        fmu.fmi2GetReal(fmu.component, self._out_refs, len(_SAMPLE_OUTPUTS), self._out_values)  # raises as getReal
        return PeriodSample(*self._out_values)

    def sample(self) -> dict:
        names = ("DTE_bar", "DTE_bar_rate", "DMT", "mesh_phase")
        v = self._fmu.getReal([self._vr[n] for n in names])
        contact = self._fmu.getInteger([self._vr["contact"]])[0]
        return {"dte_bar": v[0], "dte_bar_rate": v[1], "dmt": v[2], "mesh_phase": v[3], "contact": contact}

    def get_state(self) -> bytes:
        try:
            state = self._fmu.getFMUstate()
            try:
                data = bytes(self._fmu.serializeFMUstate(state))
            finally:
                self._fmu.freeFMUstate(state)
        except FMICallException as exc:
            raise self._error(exc.function, exc.status) from None
        return _TIME.pack(self._time) + data

    def set_state(self, state: bytes) -> None:
        try:
            fmu_state = self._fmu.deSerializeFMUstate(bytes(state[_TIME.size:]))
            try:
                self._fmu.setFMUstate(fmu_state)
            finally:
                self._fmu.freeFMUstate(fmu_state)
        except FMICallException as exc:
            raise self._error(exc.function, exc.status) from None
        (self._time,) = _TIME.unpack(state[:_TIME.size])

    def close(self) -> None:
        if getattr(self, "_fmu", None) is not None:
            try:
                self._fmu.terminate()
            except FMICallException:  # terminate after a failed init may fail too
                pass
            self._fmu.freeInstance()
            self._fmu = None
        if getattr(self, "_dir", None):
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None


__all__ = ["FmuBackend"]
