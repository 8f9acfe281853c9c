"""The SSP package and the three engines: fmpy master (from the .ssd), ecospy, libcosimpy agree."""
import zipfile

import numpy as np
import pytest

from harness.cosim import master

ENGINE_RTOL = 1e-9
"""Agreement of the engines, relative to each signal's largest magnitude. All three run the same
fixed-step Jacobi scheme on the same FMUs; measured over the 0.03 s run: ecospy = fmpy master bit for
bit, libcosim within 1.2e-10 (its time is integer nanoseconds, so its FMUs see slightly different
communication points; the largest relative difference is in the small damper power)."""


def test_ssp_package_holds_ssd_fmus_and_parameter_sets(steady_ssp, steady_system):
    names = set(zipfile.ZipFile(steady_ssp).namelist())
    assert "SystemStructure.ssd" in names
    assert {f"resources/{c.fmu}.fmu" for c in steady_system.components} <= names
    assert {f"resources/{c.name}.ssv" for c in steady_system.components} <= names


def test_ssd_reads_back_to_the_same_system(steady_from_ssd, steady_system):
    assert steady_from_ssd == steady_system


@pytest.mark.parametrize("engine", ["ecospy", "libcosim"])
def test_engine_matches_the_fmpy_jacobi_master_on_every_signal(steady_runs, engine):
    ref, other = steady_runs["fmpy"], steady_runs[engine]
    assert np.array_equal(ref.t, other.t)
    for name in ref.signals:
        a, b = ref[name][1:], other[name][1:]  # sample 0: ecospy reports outputs only after a step
        scale = max(np.max(np.abs(a)), 1e-300)
        assert np.max(np.abs(a - b)) <= ENGINE_RTOL * scale, name


def test_gauss_seidel_agrees_with_jacobi_to_the_coupling_error(steady_from_ssd, unzipdirs, steady_runs):
    gs = master.run(steady_from_ssd, unzipdirs, "gauss-seidel", stop_time=0.01)
    ja = steady_runs["fmpy"]
    n = len(gs.t)
    for name in ("gear.pinion_speed", "load.w", "gear.DTE_bar"):
        a, b = gs[name], ja[name][:n]
        assert np.max(np.abs(a - b)) <= 2e-2 * np.max(np.abs(b)), name
