"""``sbg sweep --fmu`` and ``sbg paper --fmu`` with the native FMU give the direct backend's results (the
native FMU computes ``sbg_fmu.Model``'s numbers), a sweep at another reference torque than the given
native FMU's through one built for it; the FMU backend refuses what it cannot drive."""
import csv
from dataclasses import replace

import numpy as np
import pytest

from harness.backend import open_backend
from harness.spec import ModelSpec
from harness.paper import StudyPlan, run_study
from sbg import cli

TOL = 1e-12
"""As the FMU backend's own test against the direct one (tests/harness/test_fmu_backend.py)."""
SWEEP = ["--torque", "179.04", "--stiffness", "adaptive", "--direction", "backward", "--omega-min", "1.9",
         "--omega-max", "2.05", "--step", "0.05", "--transient", "80", "--record", "150"]
"""At the native FMU's reference torque (a build constant: 179.04 N m by default)."""


def _summary(folder):
    with (folder / "summary.csv").open() as f:
        return list(csv.DictReader(f))


def test_sbg_sweep_through_the_native_fmu_equals_the_direct_backend(native_fmus, tmp_path):
    assert cli.main(["sweep", *SWEEP, "--fmu", str(native_fmus["fmi2"]), "--out", str(tmp_path / "fmu")]) == 0
    assert cli.main(["sweep", *SWEEP, "--backend", "direct", "--out", str(tmp_path / "direct")]) == 0
    fmu, direct = _summary(tmp_path / "fmu"), _summary(tmp_path / "direct")
    assert len(fmu) == len(direct) == 4
    for p, q in zip(fmu, direct):
        assert (p["regime"], p["period"], p["omega_ratio"]) == (q["regime"], q["period"], q["omega_ratio"])
        for name in ("rms_dte_bar", "min_dte_bar", "max_dte_bar", "separation_fraction", "backside_fraction"):
            assert abs(float(p[name]) - float(q[name])) <= TOL, name


TINY = StudyPlan(full_step=1.7, zoom_step=0.5, transient=20, record=150, trace_periods=40, trace_samples=8,
                 spectrum_periods=20, map_torques=(89.5,), backend="direct")


@pytest.mark.slow
def test_paper_study_through_the_native_fmu_equals_the_direct_backend(native_fmus, tmp_path, monkeypatch):
    """The study's low-torque sweeps need a native FMU built for reference torque 89.5 N m: the FMU
    backend builds it on first use into the user cache (here an empty one) and uses it."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    direct = run_study(TINY, tmp_path / "direct", workers=1)
    native = run_study(replace(TINY, backend="fmu", fmu_path=str(native_fmus["fmi2"])), tmp_path / "fmu",
                       workers=1)
    assert list(native.sweeps) == list(direct.sweeps)
    for name, sweep in native.sweeps.items():
        assert sweep.backend == "fmu"
        for p, q in zip(sweep.points, direct.sweeps[name].points, strict=True):
            assert (p.omega_ratio, p.period, p.regime) == (q.omega_ratio, q.period, q.regime), name
            np.testing.assert_allclose(p.poincare, q.poincare, rtol=0, atol=TOL, err_msg=name)
    for case, trace in native.traces.items():
        for key, values in trace.items():
            if isinstance(values, np.ndarray) and values.dtype.kind == "f":
                np.testing.assert_allclose(values, direct.traces[case][key], rtol=0, atol=TOL, err_msg=(case, key))


def test_fmu_backend_refuses_an_fmi3_fmu_naming_the_fmi2_kinds(native_fmus):
    spec = ModelSpec(torque=89.5, backend="fmu", fmu_path=str(native_fmus["fmi3"]))
    with pytest.raises(ValueError, match="FMI 3.0.*SBGMeshNative.fmu"):
        open_backend(spec, 2.0)
