"""Model options `damping_on` (Eq. 13 vs Eq. 8) and `gte_mean` (GTE mean removed or kept)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig, datasets, fourier
from sbg_fmu.simulate import run_at_speed

LOW_TORQUE = dict(reference_torque=89.5, damping_ratio=0.02, half_backlash=25e-6)


@pytest.mark.parametrize("ratio", [0.9, 1.9, 2.6])
def test_both_damping_options_give_identical_motion_when_the_gte_is_constant(dataset_copy, ratio):
    """Zero GTE amplitude: e_dot = 0, so lambda_dot - e_dot = lambda_dot exactly, in every regime."""
    folder = dataset_copy("kahraman_singh", gte_amplitude=0.0)
    runs = []
    for damping_on in ("dte_rate", "relative_rate"):
        model = Model(ModelConfig(data_set=str(folder), damping_on=damping_on))
        runs.append(run_at_speed(model, ratio, transient=100, record=20))
        model.advance(0.37 * model.mesh_period())  # off the phase grid: the general stepper
        runs.append(model.y.copy())
    np.testing.assert_array_equal(runs[0].poincare, runs[2].poincare)
    np.testing.assert_array_equal(runs[1], runs[3])
    assert runs[0].rms_dte_bar == runs[2].rms_dte_bar


def _state_in(model: Model, regime: str, psi: float) -> np.ndarray:
    """A state at mesh phase ``psi`` in forward contact, separation or backside contact."""
    b = model.gear.half_backlash
    e_f, e_r = (float(fourier.evaluate(model.mesh.gte[i], psi)) for i in (0, 1))
    lam = {"forward": e_f + b + 0.3 * b, "separated": 0.5 * (e_f + b + e_r - b), "backside": e_r - b - 0.2 * b}
    omega = model.inputs["n_s"] * 2 * math.pi / 60
    return np.array([lam[regime], 0.7 * b * model.gear.omega_n, psi / model.gear.teeth_pinion, omega])


@pytest.mark.parametrize("regime", ["forward", "separated", "backside"])
def test_relative_rate_damping_force_is_c_times_the_drive_flank_gte_rate(regime):
    """DMT(relative) - DMT(dte_rate) = -r_p a C e_dot with e_dot = de^F/dpsi N_p omega_p (Eq. 8),
    de^F/dpsi by central differences of the GTE series: the drive flank in every contact state."""
    models = {d: Model(ModelConfig(damping_on=d), speed=14000.0) for d in ("dte_rate", "relative_rate")}
    gear = models["dte_rate"].gear
    for psi in (0.3, 1.7, 4.1):
        y = _state_in(models["dte_rate"], regime, psi)
        dmt = {}
        for name, model in models.items():
            model.y[:] = y
            out = model.outputs()
            assert out["contact"] == {"forward": 1, "separated": 0, "backside": -1}[regime]
            dmt[name] = out["DMT"]
        h = 1e-5
        slope = float(fourier.evaluate(models["dte_rate"].mesh.gte[0], psi + h)
                      - fourier.evaluate(models["dte_rate"].mesh.gte[0], psi - h)) / (2 * h)
        e_dot = slope * gear.teeth_pinion * y[3]
        expected = -gear.r_p * gear.a * gear.damping * e_dot
        assert abs(e_dot) > 1e-3 * y[1]  # the term is really there at this phase
        assert dmt["relative_rate"] - dmt["dte_rate"] == pytest.approx(expected, rel=1e-7,
                                                                      abs=1e-9 * abs(dmt["dte_rate"]))


def test_gte_mean_kept_shifts_the_static_dte_by_the_flanks_mean_unloaded_rotation():
    """Static DTE(kept) - DTE(removed) = gte_sign r_g a mean(a10) of the loaded flank, at every phase."""
    data = datasets.load("paper_tables_gte")
    removed, kept = (Model(ModelConfig(stiffness_model="adaptive", gte_mean=g)) for g in ("removed", "kept"))
    lever = removed.gear.r_g * removed.gear.a
    for torque, table in ((179.04, data.forward), (-60.0, data.reverse)):
        assert table.shape[0] == 20  # the distinct steps (row 21 = row 1 is dropped on loading)
        shift = data["gte_sign"] * lever * table[:, 9].mean()
        for psi in (0.0, 1.3, 3.9):
            assert kept.static_dte(torque, psi) - removed.static_dte(torque, psi) == pytest.approx(
                shift, rel=1e-9, abs=1e-12 * removed.gear.half_backlash)


@pytest.mark.parametrize("field,value", [("damping_on", "lambda_dot"), ("gte_mean", "zero")])
def test_unknown_option_values_name_the_field_and_the_allowed_values(field, value):
    allowed = {"damping_on": "('dte_rate', 'relative_rate')", "gte_mean": "('removed', 'kept')"}[field]
    with pytest.raises(ValueError, match=f"`{field}` must be one of {allowed.replace('(', '[(]').replace(')', '[)]')}"):
        Model(ModelConfig(**{field: value}))


def _with_options(folder, options: dict):
    import json
    path = folder / "parameters.json"
    meta = json.loads(path.read_text())
    meta["options"] = options
    path.write_text(json.dumps(meta, indent=1))
    return folder


def test_a_data_sets_options_apply_when_the_config_leaves_them_unset_and_a_set_field_overrides_them(
        dataset_copy):
    """The data set's ``options`` give the same model as the same values set in ModelConfig."""
    src = "assumed: test"
    folder = _with_options(dataset_copy("paper_tables_gte"), {"gte_mean": {"value": "kept", "source": src},
                                                    "damping_on": {"value": "relative_rate", "source": src}})
    by_data = Model(ModelConfig(data_set=str(folder)), speed=14000.0)
    by_config = Model(ModelConfig(gte_mean="kept", damping_on="relative_rate"), speed=14000.0)
    overridden = Model(ModelConfig(data_set=str(folder), gte_mean="removed", damping_on="dte_rate"), speed=14000.0)
    plain = Model(ModelConfig(), speed=14000.0)
    assert (by_data.gear.gte_mean, by_data.gear.damping_on) == ("kept", "relative_rate")
    assert (overridden.gear.gte_mean, overridden.gear.damping_on) == ("removed", "dte_rate")
    runs = {}
    for name, model in (("data", by_data), ("config", by_config), ("override", overridden), ("plain", plain)):
        model.advance(25 * model.mesh_period())
        runs[name] = model.y.copy()
    np.testing.assert_array_equal(runs["data"], runs["config"])
    np.testing.assert_array_equal(runs["override"], runs["plain"])
    assert abs(runs["data"][0] - runs["plain"][0]) > 1e-3 * plain.gear.half_backlash


def test_the_paper_reading_carries_its_calibrated_options_with_provenance():
    data = datasets.load("paper_study_gte")
    assert data.options == {"damping_on": "dte_rate", "gte_mean": "kept"}
    assert all("calibration.md" in data.option_sources[k] for k in ("damping_on", "gte_mean"))
    assert datasets.load("paper_tables_gte").options == {"damping_on": "dte_rate", "gte_mean": "removed"}


@pytest.mark.parametrize("options,words", [
    ({"gte_mean": {"value": "zero", "source": "assumed: x"}}, ["gte_mean", "('removed', 'kept')", "'zero'"]),
    ({"gte_mean": {"value": "kept"}}, ["gte_mean", "needs value and source"]),
    ({"gte_mean": {"value": "kept", "source": "because"}}, ["gte_mean", "source must start"]),
    ({"damping": {"value": "dte_rate", "source": "assumed: x"}}, ["unknown option 'damping'"]),
])
def test_bad_data_set_options_are_refused_naming_the_file_line_and_option(dataset_copy, options, words):
    folder = _with_options(dataset_copy("paper_tables_gte"), options)
    with pytest.raises(datasets.DataSetError) as info:
        datasets.load(folder)
    message = str(info.value)
    assert str(folder / "parameters.json") in message
    for word in words:
        assert word in message
