"""The sign with which the unloaded rotations enter the GTE, checked against the tables themselves."""
import json

import numpy as np
import pytest

from sbg_fmu import Model, ModelConfig, datasets

PINION_TORQUE = 400.0 / 3.0  # 400 N m on the gear: inside every step's trusted range (>= 422 N m)


def _static_dte_at_steps(model, torque):
    return np.array([model.static_dte(torque, 2 * np.pi * i / 20) for i in range(20)])


def test_static_dte_reproduces_the_tables_loaded_te_with_the_data_sets_gte_sign():
    # Eq. (2) gives the loaded TE f_i(x) directly; the model's static DTE under the same load
    # must be -r_g a f_i(x) up to a constant (lambda grows when the gear lags).
    model = Model(ModelConfig(stiffness_model="adaptive"))
    lever = model.gear.r_g * model.gear.a
    x = PINION_TORQUE * 3.0
    loaded_te = np.array([np.polyval(c, x) for c in model.data.forward])
    static = _static_dte_at_steps(model, PINION_TORQUE)
    expected = -lever * loaded_te
    np.testing.assert_allclose(static - static.mean(), expected - expected.mean(), atol=2e-9)
    # the modifications compensate the deflection: the loaded TE fluctuates less than either part
    assert np.ptp(static) < 0.6 * np.ptp(lever * model.data.forward[:, 9])


def test_reversed_data_set_uses_the_same_tables_and_flips_only_the_gte():
    paper, reversed_ = datasets.load("paper_tables_gte"), datasets.load("paper_study_gte")
    np.testing.assert_array_equal(paper.forward, reversed_.forward)
    np.testing.assert_array_equal(paper.reverse, reversed_.reverse)
    assert (paper["gte_sign"], reversed_["gte_sign"]) == (-1.0, 1.0)
    a = Model(ModelConfig(data_set="paper_tables_gte"))
    b = Model(ModelConfig(data_set="paper_study_gte", gte_mean="removed"))  # its own option: kept
    np.testing.assert_allclose(a.mesh.gte, -b.mesh.gte, atol=0.0)
    np.testing.assert_array_equal(a.mesh.forward.cells, b.mesh.forward.cells)
    # with the reversed sign the static DTE no longer follows the tables' loaded TE
    assert np.ptp(_static_dte_at_steps(b, PINION_TORQUE)) > 3 * np.ptp(_static_dte_at_steps(a, PINION_TORQUE))


def test_gte_sign_other_than_plus_or_minus_one_is_rejected(dataset_copy):
    folder = dataset_copy("paper_tables_gte", gte_sign=0.5)
    with pytest.raises(datasets.DataSetError, match="'gte_sign' must be -1 or \\+1"):
        datasets.load(folder)


def test_missing_gte_sign_is_reported(dataset_copy):
    folder = dataset_copy("paper_tables_gte")
    meta = json.loads((folder / "parameters.json").read_text())
    del meta["parameters"]["gte_sign"]
    (folder / "parameters.json").write_text(json.dumps(meta))
    with pytest.raises(datasets.DataSetError, match="missing parameter 'gte_sign'"):
        datasets.load(folder)
