"""``sbg host-env FMU``: the environment lines a non-Python host needs (the C host itself runs in
tests/fmu_build/test_fresh_env.py), and a clear refusal when the interpreter cannot serve."""
import shlex
import subprocess
import sys
import venv
from pathlib import Path

from sbg.cli import main


def _lines(out: str) -> dict:
    return dict(shlex.split(line)[0].split("=", 1) for line in out.splitlines())


def test_prints_the_shared_libpython_and_the_paths_holding_the_fmus_requirements(fmu_file, capsys):
    assert main(["host-env", str(fmu_file)]) == 0
    env = _lines(capsys.readouterr().out)
    assert sorted(env) == ["LD_PRELOAD", "PYTHONHOME", "PYTHONPATH"]
    library = Path(env["LD_PRELOAD"])
    assert library.is_file() and library.name.startswith(f"libpython{sys.version_info[0]}.{sys.version_info[1]}.so")
    assert Path(env["PYTHONHOME"]) == Path(sys.base_prefix)
    # the printed paths alone make the requirements importable, in an interpreter that ignores its own site
    probe = subprocess.run([sys.executable, "-S", "-c", "import numba, numpy, scipy; print(numba.__file__)"],
                           capture_output=True, text=True, env={"PATH": "/usr/bin:/bin", **env})
    assert probe.returncode == 0, probe.stderr[-2000:]
    assert any(probe.stdout.startswith(p) for p in env["PYTHONPATH"].split(":"))


def test_refuses_an_interpreter_without_the_requirements_and_names_them(fmu_file, tmp_path, capsys):
    venv.EnvBuilder(with_pip=False).create(tmp_path / "bare")
    assert main(["host-env", str(fmu_file), "--python", str(tmp_path / "bare" / "bin" / "python")]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "lacks the FMU's requirements ['numba', 'numpy', 'scipy']" in captured.err
    assert "pip install -r requirements.txt" in captured.err


def test_refuses_a_file_that_is_not_an_fmu(tmp_path, capsys):
    (tmp_path / "x.fmu").write_text("not a zip")
    assert main(["host-env", str(tmp_path / "x.fmu")]) == 2
    assert "no resources/requirements.txt" in capsys.readouterr().err


def test_a_missing_fmu_path_is_named_as_missing(tmp_path, capsys):
    assert main(["host-env", str(tmp_path / "nowhere.fmu")]) == 2
    err = capsys.readouterr().err
    assert "nowhere.fmu: no such file or folder" in err and "requirements.txt" not in err
