"""The native FMUs of the test session (built once per process) and small drivers for them.

Not a conftest: the fixtures of these tests are plain cached functions, so one build serves every
module of the session (``sbg build --native`` takes well under a minute once numba's cache is warm).
"""
from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from fmu_build.native.build import build_native
from sbg_fmu import Model, ModelConfig

STATS = ("step_rms_DTE_bar", "step_min_DTE_bar", "step_max_DTE_bar", "step_separation_fraction",
         "step_backside_fraction")
CONFIG_FIELDS = ("data_set", "mode", "stiffness_model", "damping_ratio", "half_backlash", "inertia_pinion", "inertia_gear",
                 "damping_on", "gte_mean", "steps_per_mesh_period", "steps_per_contact_period")


@functools.lru_cache(maxsize=None)
def built() -> dict[int, Path]:
    """{2: SBGMeshNative.fmu, 3: SBGMeshNative3.fmu}, built once in a folder removed at exit."""
    folder = Path(tempfile.mkdtemp(prefix="sbg-native-tests-"))
    atexit.register(shutil.rmtree, folder, True)
    return build_native(folder / "out")


@functools.lru_cache(maxsize=None)
def unzipped(version: int) -> Path:
    """The FMU of FMI ``version`` extracted once."""
    fmu = built()[version]
    return Path(extract(str(fmu), str(fmu.parent.parent / f"unzipped{version}")))


def twin(values: dict) -> Model:
    """The ``sbg_fmu.Model`` an FMU instance with these parameter and input values runs."""
    config = ModelConfig(**{k: v for k, v in values.items() if k in CONFIG_FIELDS})
    start = {"T_m": 179.04, "T_l": 537.12, "n_s": 15688.0} | {k: values[k] for k in ("T_m", "T_l", "n_s") if k in values}
    model = Model(config, speed=start["n_s"], torque=start["T_m"])
    model.set_inputs(**start)
    return model


def twin_outputs(model: Model, names) -> dict:
    """The FMU outputs of the twin after an advance (the slave's formulas)."""
    out = dict(model.outputs())
    out["DTE_bar_rate"] = model.dimensionless_rate()
    s = model.last
    out.update(zip(STATS, (np.sqrt(s.mean_square_dte_bar), s.min_dte_bar, s.max_dte_bar, s.separation_fraction,
                           s.backside_fraction)))
    return {n: out[n] for n in names}


class Native3:
    """One FMI 3.0 instance through fmpy's FMU3Slave, by variable name; statuses as return values."""

    def __init__(self, unzipdir: Path, values: dict | None = None, start_time: float = 0.0):
        md = read_model_description(str(unzipdir))
        self.variables = {v.name: v for v in md.modelVariables}
        self.messages: list[tuple[int, str]] = []

        def log(env, status, category, message):
            self.messages.append((status, message.decode()))

        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="native3")
        self.fmu.instantiate(loggingOn=True, logMessage=log)
        self.fmu.enterInitializationMode(startTime=start_time)
        self.set(**(values or {}))
        self.fmu.exitInitializationMode()
        self.time = start_time

    def set(self, **values) -> None:
        for name, value in values.items():
            var = self.variables[name]
            setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32, "String": self.fmu.setString}
            setter[var.type]([var.valueReference], [value])

    def get(self, *names) -> dict:
        out = {}
        for name in names:
            var = self.variables[name]
            getter = {"Float64": self.fmu.getFloat64, "Int32": self.fmu.getInt32, "String": self.fmu.getString}
            out[name] = getter[var.type]([var.valueReference])[0]
        return out

    def do_step(self, step: float) -> None:
        self.fmu.doStep(self.time, step)
        self.time += step

    def free(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
