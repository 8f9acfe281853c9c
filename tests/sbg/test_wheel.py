"""The project as a user gets it: a wheel, installed into a fresh virtual environment, used from
another folder. It builds a model from the bundled data, advances it, builds SBGMesh.fmu and analyses a
small file, with the source tree nowhere on the path.

The environment's dependencies (numpy, scipy, numba for the model; pythonfmu and fmpy for ``sbg
build``) are linked from this environment's site-packages (``core_site``), so the test runs offline;
the project itself comes only from the wheel.
"""
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from test_core_install import ROOT, core_site

pytestmark = pytest.mark.slow

SCRIPT = r"""
import json, sys
import sbg_fmu
from sbg_fmu import Model, ModelConfig
from sbg_fmu.datasets import DATA_ROOT
model = Model(ModelConfig(stiffness_model="adaptive", reference_torque=89.5), torque=89.5)
model.advance(10 * model.mesh_period())
print(json.dumps(dict(module=sbg_fmu.__file__, data=str(DATA_ROOT), dte=model.outputs()["DTE"],
                      path=sys.path)))
"""


@pytest.fixture(scope="module")
def wheel_env(tmp_path_factory):
    """(python, sbg) of a fresh venv holding the project's wheel and nothing of the source tree."""
    base = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(base / "dist"),
                    str(ROOT)], check=True, cwd=base, timeout=600)
    (wheel,) = (base / "dist").glob("sbg_fmu-*.whl")
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    site = next((venv / "lib").glob("python*/site-packages"))
    (site / "deps.pth").write_text(f"{core_site(base / 'deps', extra=('pythonfmu', 'fmpy'))}\n")
    subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-deps", str(wheel)],
                   check=True, timeout=600)
    return venv / "bin" / "python", venv / "bin" / "sbg", site


def _run(cmd, cwd):
    env = {"PATH": "/usr/bin:/bin", "HOME": str(Path.home()), "PYTHONNOUSERSITE": "1"}
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=cwd, env=env, timeout=1200)


def test_the_installed_wheel_builds_and_advances_a_model_from_its_own_data(wheel_env, tmp_path):
    python, _, site = wheel_env
    proc = _run([python, "-c", SCRIPT], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.splitlines()[-1])
    assert Path(out["module"]).resolve().is_relative_to(site.resolve())
    assert Path(out["data"]).resolve() == (site / "sbg_fmu" / "data").resolve()
    assert str(ROOT) not in out["path"]
    assert 0.0 < out["dte"] < 1e-3


def test_the_installed_sbg_command_builds_the_fmu_and_analyses_a_file(wheel_env, tmp_path):
    _, sbg, _ = wheel_env
    proc = _run([sbg, "build", "--out", tmp_path / "fmu", "--no-validate"], tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    with zipfile.ZipFile(tmp_path / "fmu" / "SBGMesh.fmu") as fmu:
        names = set(fmu.namelist())
    assert {"resources/sbg_fmu/data/paper_tables_gte/forward.csv", "resources/sbg_fmi/slave.py",
            "resources/sbg_fmu/model.py"} <= names
    x, (u, v) = np.empty(2000), (0.1, 0.1)
    for i in range(x.size):
        u, v = 1 - 1.4 * u * u + v, 0.3 * u
        x[i] = u
    np.save(tmp_path / "henon.npy", x)
    proc = _run([sbg, "analyze", tmp_path / "henon.npy", "--json", "--dim", "2", "--delay", "1", "--only", "lle"],
                tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout)["lle"]
