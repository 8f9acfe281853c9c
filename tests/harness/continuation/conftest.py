"""Shared models for the continuation tests (built once per session)."""
from __future__ import annotations

import json
import shutil

import pytest

from sbg_fmu import Model, ModelConfig
from sbg_fmu.datasets import DATA_ROOT

from harness.continuation import PeriodMap

DAMPING = 0.05
"""The bifurcations these tests locate were found at xi = 0.05 (the pre-calibration default);
the algorithms are tested there, independent of the data set's calibrated default."""


@pytest.fixture(scope="session")
def average_low_torque():
    """Average MS at T_m = 89.5 N m (the paper's low torque), xi = 0.05."""
    model = Model(ModelConfig(stiffness_model="average", reference_torque=89.5, damping_ratio=DAMPING), torque=89.5)
    return model, PeriodMap(model)


@pytest.fixture(scope="session")
def adaptive_nominal():
    """Adaptive MS at the nominal torque T_m = 179.04 N m."""
    model = Model(ModelConfig(stiffness_model="adaptive", reference_torque=179.04, damping_ratio=DAMPING),
                  torque=179.04)
    return model, PeriodMap(model)


@pytest.fixture(scope="session")
def linear_oscillator(tmp_path_factory):
    """Kahraman-Singh mesh with constant stiffness: a damped linear oscillator while in contact."""
    folder = tmp_path_factory.mktemp("data") / "linear"
    shutil.copytree(DATA_ROOT / "kahraman_singh", folder)
    path = folder / "parameters.json"
    data = json.loads(path.read_text())
    data["parameters"]["stiffness_variation"]["value"] = 0.0
    path.write_text(json.dumps(data))
    model = Model(ModelConfig(data_set=str(folder)))
    return model, PeriodMap(model)
