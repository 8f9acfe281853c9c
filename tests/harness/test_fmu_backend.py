"""The reference path: SBGMesh.fmu through fmpy, against the direct API, resumed, and on Dask.

The FMU is built once for this module's session (``sbg build``)
into a temporary folder.
"""
import subprocess
import sys
from dataclasses import replace

import h5py
import numpy as np
import pytest

from harness.spec import ModelSpec
from harness.checkpoint import Checkpoint
from harness.parallel import run_sweeps
from harness.sweep import SweepInterrupted, SweepSpec, run_sweep
from harness.trace import TraceSpec, trace_from_sweep

TOL = 1e-12


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmu")
    subprocess.run([sys.executable, "-m", "sbg", "build", "--out", str(out)], check=True, capture_output=True)
    return str(out / "SBGMesh.fmu")


def spec(fmu_path, backend="fmu", **kw):
    model = ModelSpec(torque=89.5, damping_ratio=0.02, backend=backend, fmu_path=fmu_path)
    base = SweepSpec(model, "backward", 2.0, 2.15, 0.05, 80, 150)
    return replace(base, **kw)


@pytest.fixture(scope="module")
def fmu_sweep(fmu_path):
    return run_sweep(spec(fmu_path))


def test_fmu_backend_equals_direct_backend_to_1e_12(fmu_path, fmu_sweep):
    direct = run_sweep(spec(None, backend="direct"))
    assert fmu_sweep.backend == "fmu" and direct.backend == "direct"
    for p, q in zip(fmu_sweep.points, direct.points):
        assert p.omega_ratio == q.omega_ratio and p.period == q.period and p.regime == q.regime
        np.testing.assert_allclose(p.poincare, q.poincare, rtol=0, atol=TOL)
        for name in ("rms_dte_bar", "min_dte_bar", "max_dte_bar", "separation_fraction", "backside_fraction"):
            assert abs(getattr(p, name) - getattr(q, name)) <= TOL, name


@pytest.mark.parametrize("data_set,options", [
    ("paper_tables_gte", {"damping_on": "relative_rate", "gte_mean": "kept"}),   # options set through the FMU's strings
    ("paper_study_gte", {}),                                         # the data set's own options (GTE mean kept)
])
def test_fmu_backend_applies_the_model_options_as_the_direct_backend_does(fmu_path, data_set, options):
    """damping_on / gte_mean reach the FMU (set, or the data set's), giving the direct backend's motion."""
    runs = []
    for backend, path in (("fmu", fmu_path), ("direct", None)):
        model = ModelSpec(torque=89.5, backend=backend, fmu_path=path, data_set=data_set, **options)
        runs.append(run_sweep(SweepSpec(model, "backward", 2.4, 2.5, 0.1, 40, 20)))
    plain = run_sweep(SweepSpec(ModelSpec(torque=89.5, backend="direct", data_set=data_set,
                                          damping_on="dte_rate", gte_mean="removed"), "backward", 2.4, 2.5, 0.1, 40, 20))
    for p, q, r in zip(runs[0].points, runs[1].points, plain.points):
        np.testing.assert_allclose(p.poincare, q.poincare, rtol=0, atol=TOL)
        assert np.max(np.abs(q.poincare - r.poincare)) > 1e-6  # the options change the motion


def test_killed_fmu_sweep_resumes_from_serialized_fmu_state_identically(fmu_path, fmu_sweep, tmp_path):
    def kill(i, point):
        if i == 1:
            raise SweepInterrupted("killed")

    with pytest.raises(SweepInterrupted):
        run_sweep(spec(fmu_path), checkpoint=Checkpoint(tmp_path), stop=kill)
    resumed = run_sweep(spec(fmu_path), checkpoint=Checkpoint(tmp_path))
    for p, q in zip(resumed.points, fmu_sweep.points):
        np.testing.assert_array_equal(p.poincare, q.poincare)
        assert (p.rms_dte_bar, p.period) == (q.rms_dte_bar, q.period)


def test_dask_local_cluster_gives_results_identical_to_serial(fmu_path, tmp_path):
    from distributed import Client, LocalCluster

    jobs = [(spec(fmu_path, direction=d, omega_min=2.05), tmp_path / d) for d in ("forward", "backward")]
    serial = run_sweeps(jobs, workers=1)
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        on_dask = run_sweeps([(s, tmp_path / f"dask_{s.direction}") for s, _ in jobs], scheduler=client)
    for a, b in zip(serial, on_dask):
        for p, q in zip(a.points, b.points):
            np.testing.assert_array_equal(p.poincare, q.poincare)
            assert (p.rms_dte_bar, p.period, p.regime) == (q.rms_dte_bar, q.period, q.regime)


def test_trace_continues_the_fmu_sweep_state_in_the_analysis_format(fmu_path, tmp_path):
    from harness.parallel import sweep_to_folder
    sweep_to_folder(spec(fmu_path, omega_min=2.1), tmp_path / "sweep")
    out = tmp_path / "trace.h5"
    tr = trace_from_sweep(tmp_path / "sweep", TraceSpec(2.1, periods=20, samples_per_period=16), out)
    with h5py.File(out) as f:
        assert f["dte_bar"].ndim == 1 and f["dte_bar"].size == 320
        assert f.attrs["samples_per_mesh_period"] == 16
        from sbg_fmu.parameters import normalising_frequency
        omega_n = normalising_frequency("paper_tables_gte", 89.5)  # the paper's axis at this torque (Eq. 15)
        assert f.attrs["omega_n"] == omega_n
        assert f.attrs["dt"] == pytest.approx(2 * np.pi / (2.1 * omega_n) / 16, rel=1e-12)
        for name in ("dmt", "contact", "dte_bar_rate"):
            assert f[name].shape == (320,)
    # the trace starts from the state saved after the sweep's last point (2.1): one mesh period on,
    # it matches a single one-period step from that state (16 sub-steps vs 1: integration error only)
    from harness.backend import open_backend
    from harness.spec import mesh_period
    from harness.store import read_sweep
    sweep = read_sweep(tmp_path / "sweep")
    backend = open_backend(sweep.spec.model, 2.1)
    backend.set_state(sweep.points[-1].state)
    one = backend.advance(mesh_period(backend.omega_n, 2.1))
    backend.close()
    assert tr["dte_bar"][15] == pytest.approx(one.dte_bar, abs=1e-8)


def test_a_refused_fmu_step_raises_a_picklable_error_with_the_fmu_message_and_the_instance_restarts(fmu_path):
    import pickle

    from sbg_fmi.errors import FmuError
    from harness.fmu import FmuBackend
    backend = FmuBackend(spec(fmu_path).model, 2.0)
    try:
        start = backend.get_state()
        with pytest.raises(FmuError) as caught:
            backend.advance(100.0)  # ~22 million internal steps: the slave refuses (fmi2Discard)
        backend.set_state(start)  # the instance stays usable: a sweep restarts from here
        assert np.isfinite(backend.advance(1e-3).dte_bar)
    finally:
        backend.close()
    copy = pickle.loads(pickle.dumps(caught.value))  # process pools pickle worker errors
    for error in (caught.value, copy):
        assert error.call == "fmi2DoStep(t = 0.0, h = 100.0)" and error.status == "Discard"
        assert "internal steps" in error.reason
        assert not error.diverged  # a bad interval (refusal BUDGET), not a diverging state


REFUSED_SWEEP = """
import sys
from sbg.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("option,value,fragment", [
    ("--damping-ratio", "2", "`damping_ratio` must satisfy 0 <= xi < 1, got 2.0"),
    ("--half-backlash", "-1", "`half_backlash` must be"),
])
def test_sweep_with_a_parameter_the_fmu_refuses_ends_with_its_message_on_one_line_and_exit_2(
        fmu_path, tmp_path, option, value, fragment):
    proc = subprocess.run([sys.executable, "-c", REFUSED_SWEEP, "sweep", "--torque", "89.5", option, value,
                           "--omega-min", "2.0", "--omega-max", "2.1", "--step", "0.05", "--fmu", fmu_path,
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=600,
                          cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-3000:]
    lines = [line for line in proc.stderr.splitlines() if "error" in line.lower() or "Traceback" in line]
    assert len(lines) == 1 and fragment in lines[0] and lines[0].startswith("sbg sweep: error:"), proc.stderr
    assert not (tmp_path / "build").exists()  # nothing is built into the working folder


def test_fmu_backend_reports_the_fmus_own_message_for_a_refused_parameter(fmu_path):
    from sbg_fmi.errors import FmuError
    from harness.fmu import FmuBackend
    with pytest.raises(FmuError) as caught:
        FmuBackend(ModelSpec(torque=89.5, damping_ratio=1.5, fmu_path=fmu_path), 2.0)
    assert caught.value.call == "fmi2SetReal(damping_ratio)" and caught.value.status == "Fatal"
    assert "`damping_ratio` must satisfy 0 <= xi < 1, got 1.5" in caught.value.reason
