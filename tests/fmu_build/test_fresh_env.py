"""SBGMesh.fmu in a host prepared from the FMU alone: a new virtual environment holding only the FMU's
requirements.txt and the host package, the project not installed; fmpy, ecospy and libcosimpy each run
it in their own process and give the direct API's DTE."""
import numpy as np
import pytest

from harness.interop import matrix as interop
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


def test_c_host_with_the_environment_sbg_host_env_prints_matches_fmpy(fresh_python, fmu_file, tmp_path, capsys):
    # A non-Python host (harness/interop/c_host/host.c: dlopen, FMI 2.0 calls) built with gcc and the
    # FMI headers fmpy ships; it runs with nothing but PATH and the lines `sbg host-env` prints for the
    # fresh environment's interpreter.
    import shlex
    import subprocess
    import zipfile

    from fmpy import read_model_description

    from sbg.cli import main

    host = interop.build_c_host(tmp_path)
    assert main(["host-env", str(fmu_file), "--python", str(fresh_python)]) == 0
    env = dict(shlex.split(line)[0].split("=", 1) for line in capsys.readouterr().out.splitlines())
    assert sorted(env) == ["LD_PRELOAD", "PYTHONHOME", "PYTHONPATH"]
    unzipdir = tmp_path / "unzipped"
    zipfile.ZipFile(fmu_file).extractall(unzipdir)
    md = read_model_description(str(fmu_file))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    scenario = interop.SCENARIO
    args = [f"s:{vr[name]}={value}" if isinstance(value, str) else f"r:{vr[name]}={float(value)!r}"
            for name, value in scenario.values.items()]
    args += [f"o:{vr['DTE']}", f"o:{vr['DMT']}"]
    proc = subprocess.run([str(host), str(unzipdir), md.coSimulation.modelIdentifier, md.guid, str(scenario.steps),
                           repr(scenario.step), *args], capture_output=True, text=True, timeout=1800,
                          cwd=tmp_path, env={"PATH": "/usr/bin:/bin", **env})
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = np.array([[float(x) for x in line.split()] for line in proc.stdout.splitlines()])
    assert rows.shape == (scenario.steps, 3)
    reference = interop.run_in(fresh_python, "fmpy", fmu_file, scenario)
    for column, name in ((1, "DTE"), (2, "DMT")):
        np.testing.assert_allclose(rows[:, column], reference[name], rtol=1e-12, atol=0, err_msg=name)
