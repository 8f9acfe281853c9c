"""--omega-n moves the omega_m/omega_n axis only: the same physical speed gives the same point; files record it."""
import json

import numpy as np
import pytest

from harness.spec import ModelSpec
from harness.sweep import SweepSpec, run_sweep
from harness.store import read_sweep, write_sweep
from sbg_fmu.parameters import normalising_frequency


def test_an_overridden_axis_gives_the_point_of_the_same_speed_on_the_papers_axis(tmp_path):
    own = normalising_frequency("paper_tables_gte", 89.5)
    base = ModelSpec(torque=89.5, stiffness="adaptive", backend="direct")
    old_axis = run_sweep(SweepSpec(ModelSpec(**{**base.as_dict(), "omega_n": 19714.0}), "forward", 2.0, 2.0, 0.1, 50, 20))
    paper_axis = run_sweep(SweepSpec(base, "forward", 2.0 * 19714.0 / own, 2.0 * 19714.0 / own, 0.1, 50, 20))
    assert old_axis.omega_n == 19714.0 and paper_axis.omega_n == own
    a, b = old_axis.points[0], paper_axis.points[0]
    assert a.rms_dte_bar == pytest.approx(b.rms_dte_bar, rel=1e-9)
    np.testing.assert_allclose(a.poincare[:, :2], b.poincare[:, :2], rtol=1e-8, atol=1e-10)
    write_sweep(old_axis, tmp_path)
    assert json.loads((tmp_path / "axis.json").read_text())["omega_n"] == 19714.0
    assert read_sweep(tmp_path).omega_n == 19714.0


def test_a_bad_omega_n_is_refused_by_name():
    with pytest.raises(ValueError, match="omega_n"):
        ModelSpec(torque=89.5, backend="direct", omega_n=-1.0)
