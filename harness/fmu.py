"""The reference backend: ``SBGMesh.fmu`` driven through fmpy (FMI 2.0 co-simulation).

One :class:`fmpy.fmi2.FMU2Slave` instance per sweep, reused for every speed
point: the speed input ``n_s`` changes between points, ``doStep`` advances by
whole mesh periods, the ``step_*`` outputs give the statistics integrated over
the last ``doStep``, and the FMU state is serialised for checkpoints.
"""
from __future__ import annotations

import math
import shutil
import struct

from .backend import ModelSpec, PeriodSample, StepRefused

_SAMPLE_OUTPUTS = ("DTE_bar", "DTE_bar_rate", "mesh_phase", "DMT", "step_rms_DTE_bar",
                   "step_min_DTE_bar", "step_max_DTE_bar", "step_separation_fraction",
                   "step_backside_fraction")
_TIME = struct.Struct("<d")


class FmiError(RuntimeError):
    """An FMI call failed; the message names the call and carries the FMU's error log."""


def _teeth_and_omega_n(spec: ModelSpec) -> tuple[int, float]:
    """Pinion teeth and the model's ``omega_n(T_m)`` [rad/s] the FMU must report (Eq. 15)."""
    from sbg_fmu import datasets

    from .backend import model_omega_n
    return int(datasets.load(spec.data_set)["teeth_pinion"]), model_omega_n(spec)


def _keep_last(log: list, limit: int = 20):
    """``on_message`` for :func:`fmu_build.driver.logging_callbacks` keeping the last messages."""
    def on_message(status, _category, message):
        log.append(f"{status}: {message}")
        del log[:-limit]
    return on_message


class FmuBackend:
    """:class:`harness.backend.Backend` on ``SBGMesh.fmu`` through fmpy.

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
        from fmpy.fmi2 import FMU2Slave

        from fmu_build.driver import logging_callbacks

        self._md = md = read_model_description(spec.fmu_path)
        self._vr = {v.name: v.valueReference for v in md.modelVariables}
        missing = [n for n in _SAMPLE_OUTPUTS + ("n_s", "T_m", "T_l", "omega_n") if n not in self._vr]
        if missing:
            raise FmiError(f"{spec.fmu_path}: model description lacks {missing}")
        self._dir = extract(spec.fmu_path)
        self._teeth, omega_n = _teeth_and_omega_n(spec)
        self.omega_n = omega_n if spec.omega_n is None else float(spec.omega_n)
        self._fmu = fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dir,
                                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="sweep")
        self._log: list[str] = []
        self._callbacks = logging_callbacks(_keep_last(self._log))
        try:
            fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
            self._set_parameters(spec, ratio)
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
        except Exception as exc:  # fmpy raises its own FMICallException
            self.close()
            raise FmiError(f"initialising {spec.fmu_path}: {exc}; FMU log: {self._log[-3:]}") from None
        reported = self._fmu.getReal([self._vr["omega_n"]])[0]
        if not math.isclose(reported, omega_n, rel_tol=1e-12):
            raise FmiError(f"FMU omega_n = {reported} rad/s differs from the model's omega_n(T_m) = {omega_n}")
        self._time = 0.0
        self._out_refs = [self._vr[n] for n in _SAMPLE_OUTPUTS]

    def _set_parameters(self, spec: ModelSpec, ratio: float) -> None:
        fmu, vr = self._fmu, self._vr
        strings = {"mode": "prescribed", "stiffness_model": spec.stiffness, "data_set": spec.data_set}
        fmu.setString([vr[k] for k in strings], list(strings.values()))
        reals = {"reference_torque": spec.torque, "damping_ratio": spec.damping_ratio,
                 "half_backlash": spec.half_backlash, "inertia_pinion": spec.inertia_pinion,
                 "inertia_gear": spec.inertia_gear}
        reals = {k: v for k, v in reals.items() if v is not None}
        from sbg_fmu import datasets
        data = datasets.load(spec.data_set)
        reals.update(T_m=spec.torque, T_l=spec.torque * data["mean_radius_gear"] / data["mean_radius_pinion"],
                     n_s=self._rpm(ratio))
        fmu.setReal([vr[k] for k in reals], list(reals.values()))

    def _rpm(self, ratio: float) -> float:
        return ratio * self.omega_n * 60.0 / (2.0 * math.pi * self._teeth)

    def _failed(self, what: str, exc: Exception) -> FmiError:
        """A picklable error (fmpy's exception is not) naming the call, with the FMU's last messages."""
        return FmiError(f"{what}: {exc}; FMU log: {self._log[-3:]}")

    def set_omega_ratio(self, ratio: float) -> None:
        try:
            self._fmu.setReal([self._vr["n_s"]], [self._rpm(ratio)])
        except Exception as exc:  # noqa: BLE001 - fmpy's FMICallException
            raise self._failed(f"fmi2SetReal(n_s) for omega_m/omega_n = {ratio}", exc) from None

    def advance(self, duration: float) -> PeriodSample:
        try:
            self._fmu.doStep(currentCommunicationPoint=self._time, communicationStepSize=duration)
        except Exception as exc:  # noqa: BLE001 - fmpy raises on status Discard and worse
            # the FMU's log is the only channel for the reason (sbg_fmu.slave writes Model's message)
            diverged = any("non-finite" in m for m in self._log[-3:])
            raise StepRefused(str(self._failed(f"fmi2DoStep(t = {self._time!r}, h = {duration!r})", exc)),
                              diverged=diverged) from None
        self._time += duration
        v = self._fmu.getReal(self._out_refs)
        return PeriodSample(*v)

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
        except Exception as exc:  # noqa: BLE001 - fmpy's FMICallException
            raise self._failed("fmi2GetFMUstate/fmi2SerializeFMUstate", exc) from None
        return _TIME.pack(self._time) + data

    def set_state(self, state: bytes) -> None:
        try:
            fmu_state = self._fmu.deSerializeFMUstate(bytes(state[_TIME.size:]))
            try:
                self._fmu.setFMUstate(fmu_state)
            finally:
                self._fmu.freeFMUstate(fmu_state)
        except Exception as exc:  # noqa: BLE001 - fmpy's FMICallException
            raise self._failed("fmi2DeSerializeFMUstate/fmi2SetFMUstate", exc) from None
        (self._time,) = _TIME.unpack(state[:_TIME.size])

    def close(self) -> None:
        if getattr(self, "_fmu", None) is not None:
            try:
                self._fmu.terminate()
            except Exception:  # noqa: BLE001 - terminate after a failed init may fail too
                pass
            self._fmu.freeInstance()
            self._fmu = None
        if getattr(self, "_dir", None):
            shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None


__all__ = ["FmiError", "FmuBackend"]
