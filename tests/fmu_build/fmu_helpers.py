"""Helpers shared by the FMU tests: direct-API twins of FMU instances and comparisons."""
import numpy as np

from sbg_fmu import Model, ModelConfig
from sbg_fmi.variables import VARIABLES

CONFIGS = [("prescribed", "adaptive"), ("prescribed", "average"), ("free", "adaptive"), ("free", "average")]
DEFAULTS = {v.name: v.start for v in VARIABLES if v.causality == "input"}
OUTPUT_NAMES = [v.name for v in VARIABLES if v.causality == "output"]


def direct_model(mode="prescribed", stiffness_model="average", **inputs):
    """The direct-API twin of an FMU instance with these settings (inputs default to the start values)."""
    values = {**DEFAULTS, **inputs}
    model = Model(ModelConfig(mode=mode, stiffness_model=stiffness_model), speed=values["n_s"], torque=values["T_m"])
    model.set_inputs(**values)
    return model


def direct_outputs(model):
    """The FMU outputs computed from the direct API after an advance (same formulas as the slave)."""
    out = dict(model.outputs())
    out["DTE_bar_rate"] = model.dimensionless_rate()
    s = model.last
    out.update(step_rms_DTE_bar=np.sqrt(s.mean_square_dte_bar), step_min_DTE_bar=s.min_dte_bar,
               step_max_DTE_bar=s.max_dte_bar, step_separation_fraction=s.separation_fraction,
               step_backside_fraction=s.backside_fraction)
    return out


def assert_close(fmu_values, direct_values, rtol=1e-12):
    """Every output agrees to ``rtol`` relative to its own scale (absolute floor 1e-300)."""
    for name, expected in direct_values.items():
        got = fmu_values[name]
        assert abs(got - expected) <= rtol * max(abs(expected), 1e-300), (name, got, expected)
