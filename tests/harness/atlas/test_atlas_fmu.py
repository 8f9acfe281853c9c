"""``sbg atlas --fmu`` with the native FMU: its continuation sweeps give the batch kernel's atlas (the same
``run_point`` calls, through the FMU); what needs the model itself is refused before anything runs."""
import numpy as np
import pytest

from harness.atlas.fmu_rows import NOT_THROUGH_AN_FMU
from harness.atlas.grid import AtlasGrid, AtlasOptions, Axis
from harness.atlas.run import run_atlas
from sbg import cli

TOL = 1e-12
GRID = AtlasGrid(Axis("omega_ratio", 2.0, 2.4, 3), Axis("half_backlash", 4e-5, 6e-5, 2), torque=179.04)
"""At the native FMU's reference torque (a build constant), two half backlashes (a run-time parameter)."""
OPTIONS = dict(transient=40, record=30, keep_poincare=8)
EXACT = ("regime", "period", "n_attractors", "continuation_attractor", "omega_ratio", "speed_rpm", "omega_n")
CLOSE = ("rms_dte_bar", "p2p_dte_bar", "separation_fraction", "backside_fraction", "poincare_dte_bar")


def test_atlas_through_the_native_fmu_equals_the_batch_kernels_atlas(native_fmus):
    direct = run_atlas(GRID, AtlasOptions(**OPTIONS))
    native = run_atlas(GRID, AtlasOptions(**OPTIONS, fmu=str(native_fmus["fmi2"])))
    for name in EXACT:
        np.testing.assert_array_equal(native[name].values, direct[name].values, err_msg=name)
    for name in CLOSE:
        np.testing.assert_allclose(native[name].values, direct[name].values, rtol=0, atol=TOL, err_msg=name)
    for name in NOT_THROUGH_AN_FMU:  # no FMU output gives them: NaN, never another quantity under their name
        assert np.isfinite(direct[name].values).all() and np.isnan(native[name].values).all(), name
    assert native.attrs["run_key"] != direct.attrs["run_key"]  # a resume never mixes the two


@pytest.mark.parametrize("option", [{"initial_conditions": 2}, {"lle": True}, {"settle_tol": 1e-10}])
def test_atlas_options_through_an_fmu_refuse_what_needs_the_model_itself(option, tmp_path):
    with pytest.raises(ValueError, match=f"`{next(iter(option))}`"):
        AtlasOptions(**OPTIONS, **option, fmu=str(tmp_path / "any.fmu"))


def test_sbg_atlas_refuses_a_missing_fmu_with_exit_status_2(tmp_path, capsys):
    assert cli.main(["atlas", "--fmu", str(tmp_path / "missing.fmu"), "--out", str(tmp_path)]) == 2
    assert "missing.fmu does not exist" in capsys.readouterr().err
