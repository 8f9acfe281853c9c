"""SBGMesh.fmu in a host prepared from the FMU alone: a new virtual environment holding only the FMU's
requirements.txt and the host package, the project not installed; fmpy, ecospy and libcosimpy each run
it in their own process and give the direct API's DTE."""
import numpy as np
import pytest

from fmu_build import interop
from fmu_helpers import direct_model

pytestmark = pytest.mark.slow  # a virtual environment and three fresh host processes: minutes, not seconds


@pytest.fixture(scope="module")
def fresh_python(fmu_file, tmp_path_factory):
    return interop.fresh_env(tmp_path_factory.mktemp("fresh") / "venv", fmu_file)


def test_fresh_environment_holds_the_requirements_and_hosts_and_not_the_project(fresh_python):
    import subprocess
    code = ("import importlib.util as u; print([u.find_spec(m) is not None for m in"
            " ('numpy', 'scipy', 'numba', 'fmpy', 'ecospy', 'libcosimpy', 'sbg_fmu', 'fmiglue', 'harness')])")
    out = subprocess.run([str(fresh_python), "-c", code], capture_output=True, text=True, check=True,
                         cwd=fresh_python.parents[2], env={"PATH": "/usr/bin:/bin", "PYTHONNOUSERSITE": "1"})
    assert out.stdout.strip() == str([True] * 6 + [False] * 3)


@pytest.mark.parametrize("tool", interop.HOSTS)
def test_tool_runs_the_fmu_in_the_fresh_environment_with_the_direct_apis_dte(fresh_python, fmu_file, tool):
    scenario = interop.SCENARIO
    outputs = interop.run_in(fresh_python, tool, fmu_file, scenario)
    values = scenario.values
    model = direct_model(values["mode"], values["stiffness_model"], T_m=values["T_m"], n_s=values["n_s"])
    expected = []
    for _ in range(scenario.steps):
        model.advance(scenario.step)
        expected.append(model.outputs()["DTE"])
    np.testing.assert_allclose(outputs["DTE"], expected, rtol=1e-12, atol=0)
