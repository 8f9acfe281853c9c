"""The compiled kernels travel in SBGMesh.fmu (numba's cache files, fmu_build.kernels): an extraction
in any folder loads them instead of compiling; on another CPU or numba the FMU says it compiles."""
import hashlib
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from sbg_fmu.jit import cache_target

KERNEL_MODULES = ("fourier", "integrator", "intervals", "model", "parameters", "phase_grid", "stepper")
"""Modules whose kernels a run of the FMU calls from Python (sbg_fmu.model.compile_kernels); the kernels of
``equations`` are called only from compiled code since the step moved into ``sbg_fmu.stepper``, so they are
compiled into their callers' cache entries and have none of their own."""


def _cache_files(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in (folder / "resources" / "sbg_fmu" / "__pycache__").glob("*.nb[ic]")}


def test_the_fmu_bundles_cache_files_of_every_kernel_module_and_the_record_of_this_machine(fmu_file):
    with zipfile.ZipFile(fmu_file) as z:
        names = [n for n in z.namelist() if n.startswith("resources/sbg_fmu/__pycache__/")]
        record = json.loads(z.read("resources/sbg_fmu/__pycache__/kernels.json"))
    stems = {Path(n).name.split(".")[0] for n in names if n.endswith(".nbi")}
    assert set(KERNEL_MODULES) <= stems
    assert all(n.endswith((".nbi", ".nbc", "kernels.json")) for n in names)  # no .pyc of the build
    assert record == cache_target()


HOST = """
import sys
from sbg_fmi.driver import Driver
d = Driver(sys.argv[1], {"stiffness_model": "adaptive"})
assert d.init_status == 0, d.messages
for _ in range(3):
    assert d.do_step(1e-4) == 0, d.messages
print([m for s, _, m in d.messages if s == "Warning"], flush=True)
d.free()
"""


def _host(unzipdir, tmp_path, jit=True):
    env = {"PATH": "/usr/bin:/bin", "PYTHONNOUSERSITE": "1", **({} if jit else {"NUMBA_DISABLE_JIT": "1"})}
    proc = subprocess.run([sys.executable, "-c", HOST, str(unzipdir)], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout.strip().splitlines()[-1]


def test_kernels_built_for_another_cpu_give_one_warning_that_they_compile(fmu_file, tmp_path):
    unzipdir = tmp_path / "unzipped"
    zipfile.ZipFile(fmu_file).extractall(unzipdir)
    record = unzipdir / "resources" / "sbg_fmu" / "__pycache__" / "kernels.json"
    built = json.loads(record.read_text())
    built["target"][1] = "some-other-cpu"
    record.write_text(json.dumps(built))
    warnings = _host(unzipdir, tmp_path, jit=False)  # the check does not need the kernels themselves
    assert warnings.count("compiles them on first use") == 1 and "some-other-cpu" in warnings


@pytest.mark.slow
def test_a_fresh_extraction_loads_the_bundled_kernels_and_writes_no_cache_file(fmu_file, tmp_path):
    # numba writes an index (.nbi) and a data file (.nbc) for every kernel it compiles; loading
    # from a valid cache writes nothing. Without the bundled files (or with stale ones) the
    # folder would gain or change files.
    unzipdir = tmp_path / "unzipped"
    zipfile.ZipFile(fmu_file).extractall(unzipdir)
    before = _cache_files(unzipdir)
    assert before
    assert _host(unzipdir, tmp_path) == "[]"  # and no warning
    assert _cache_files(unzipdir) == before


@pytest.mark.slow
def test_without_the_bundled_files_the_same_run_compiles_and_writes_them(fmu_file, tmp_path):
    # the counter-check of the test above: its observable does change when numba compiles
    unzipdir = tmp_path / "unzipped"
    zipfile.ZipFile(fmu_file).extractall(unzipdir)
    bundled = _cache_files(unzipdir)
    for name in bundled:
        (unzipdir / "resources" / "sbg_fmu" / "__pycache__" / name).unlink()
    _host(unzipdir, tmp_path)
    written = _cache_files(unzipdir)
    assert written and set(written) <= set(bundled)  # compiled now; the bundle held every one of them
