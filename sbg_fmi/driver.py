"""Low-level driving of SBGMesh.fmu through fmpy's ``FMU2Slave``, with the FMU's log captured.

Used by the tests, :mod:`harness.interop.matrix`, the co-simulation master and the
FMU benchmark. FMI call failures are returned as status codes (0 OK, 2 Discard,
...) instead of raised, so a caller can check the status of every call;
:meth:`Driver.error` turns one into :class:`sbg_fmi.errors.FmuError`.
"""
from __future__ import annotations

import os

# The host's own pythonfmu first (defect 3 of fmiglue.pythonfmu070).
import pythonfmu  # noqa: F401
from fmpy import calloc, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Terminated)

from fmiglue.table import Refusal

from .errors import STATUS, FmuError


def logging_callbacks(on_message):
    """fmi2CallbackFunctions whose logger calls ``on_message(status, category, message)`` (status
    name and decoded strings). Keep the returned object alive as long as the instance.

    Not fmpy.logging.addLoggerProxy: it holds one process-wide callback, so the messages of several
    instances would all reach the last one. pythonfmu passes preformatted messages.
    """
    def logger(env, instance, status, category, message):
        on_message(STATUS[status], (category or b"").decode(errors="replace"),
                   (message or b"").decode(errors="replace"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return callbacks


class Driver:
    """One SBGMesh instance: instantiated, parameters/start values set, initialized.

    Parameters
    ----------
    unzipdir : path
        Folder of the extracted FMU (``fmpy.extract``).
    values : dict, optional
        Parameter and input start values by name, set before initialization.
    start_time : float
        Experiment start time [s].
    instance_name : str

    Attributes
    ----------
    messages : list of (status, category, message)
        Everything the FMU logged.
    init_status : int
        The first non-OK status of setting ``values`` (the set stops there), else the
        status of ``fmi2ExitInitializationMode``.
    failed_call : str or None
        The call that gave ``init_status``, if not OK.
    """

    def __init__(self, unzipdir: str | os.PathLike, values: dict | None = None, start_time: float = 0.0,
                 instance_name: str = "sbgmesh"):
        md = read_model_description(str(unzipdir))
        self.variables = {v.name: v for v in md.modelVariables}
        self.messages: list[tuple[str, str, str]] = []
        self._callbacks = logging_callbacks(lambda *m: self.messages.append(m))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        try:
            self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        except Exception as exc:  # noqa: BLE001 - fmpy raises a bare Exception when fmi2Instantiate returns NULL
            raise FmuError("fmi2Instantiate", None, f"returned no instance; FMU log: {self.messages}") from exc
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.failed_call = None
        self.init_status = self.set(**(values or {}))
        if self.init_status == 0:
            self.init_status = self._call(self.fmu.exitInitializationMode)
            if self.init_status:
                self.failed_call = "fmi2ExitInitializationMode"
        self.time = start_time

    @staticmethod
    def _call(function, *args) -> int:
        try:
            function(*args)
        except FMICallException as exc:
            return exc.status
        return 0

    def errors(self) -> list[str]:
        """Messages logged with status Error."""
        return [m for status, _, m in self.messages if status == "Error"]

    def set(self, **values) -> int:
        """Set variables by name, one call each; the first non-OK status stops it and is returned (0: all OK)."""
        for name, value in values.items():
            var = self.variables[name]
            setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                      "String": self.fmu.setString, "Boolean": self.fmu.setBoolean}[var.type]
            status = self._call(setter, [var.valueReference], [value])
            if status:
                self.failed_call = f"fmi2Set{var.type}({name})"
                return status
        return 0

    def refusal(self) -> int | None:
        """The FMU's ``refusal`` output (:class:`fmiglue.Refusal`), None if it has none."""
        var = self.variables.get("refusal")
        return None if var is None else self.fmu.getInteger([var.valueReference])[0]

    def error(self, call: str, status: int, diverged: bool | None = None) -> FmuError:
        """The :class:`FmuError` of a failed call: the FMU's last error message, its refusal code."""
        errors = self.errors()
        if diverged is None:
            diverged = self.refusal() == Refusal.DIVERGED
        return FmuError(call, STATUS[status], errors[-1] if errors else "no message", diverged,
                        tuple(f"{s}: {m}" for s, _, m in self.messages[-5:]))

    def get(self, *names) -> dict:
        out = {}
        for name in names:
            var = self.variables[name]
            getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                      "String": self.fmu.getString, "Boolean": self.fmu.getBoolean}[var.type]
            value = getter([var.valueReference])[0]
            out[name] = value.decode() if isinstance(value, bytes) else value
        return out

    def do_step(self, step: float, time: float | None = None) -> int:
        """``fmi2DoStep`` from ``time`` (default: the driver's time); advances the time on success."""
        time = self.time if time is None else time
        status = self._call(self.fmu.doStep, time, step)
        if status == 0:
            self.time = time + step
        return status

    def terminated(self) -> bool:
        return bool(self.fmu.getBooleanStatus(fmi2Terminated))

    def free(self) -> None:
        self._call(self.fmu.terminate)
        self.fmu.freeInstance()
