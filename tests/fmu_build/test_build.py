"""The built SBGMesh.fmu: standards conformance, completed model description, bundled resources, CLI."""
import argparse
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from sbg import build as cli
from sbg.cli import main as sbg_main
from fmu_build.model_description import UNITS
from sbg_fmi.variables import VARIABLES

# Frozen value-reference map: pythonfmu numbers variables in registration order. Append only.
FROZEN_VALUE_REFERENCES = {
    "T_m": 0, "T_l": 1, "n_s": 2, "DTE": 3, "DTE_bar": 4, "DTE_dot": 5, "DMT": 6, "contact": 7,
    "mesh_stiffness": 8, "mesh_phase": 9, "pinion_speed": 10, "pinion_angle": 11, "gear_speed": 12,
    "gear_angle": 13, "DTE_bar_rate": 14, "step_rms_DTE_bar": 15, "step_min_DTE_bar": 16,
    "step_max_DTE_bar": 17, "step_separation_fraction": 18, "step_backside_fraction": 19, "mode": 20,
    "stiffness_model": 21, "data_set": 22, "damping_ratio": 23, "half_backlash": 24, "reference_torque": 25,
    "inertia_pinion": 26, "inertia_gear": 27, "pressure_angle": 28, "steps_per_mesh_period": 29,
    "steps_per_contact_period": 30, "omega_n": 31, "refusal": 32, "damping_on": 33, "gte_mean": 34,
}


def _description(fmu_file):
    with zipfile.ZipFile(fmu_file) as z:
        return ET.fromstring(z.read("modelDescription.xml")), z.namelist(), z


def test_fmpy_validate_fmu_reports_zero_problems(validation):
    assert validation.fmpy_problems == ()


def test_fmutool_check_passes(validation):
    assert validation.fmutool_passed, validation.fmutool_output


def test_value_reference_map_is_frozen(fmu_file):
    root, _, _ = _description(fmu_file)
    found = {s.get("name"): int(s.get("valueReference")) for s in root.iter("ScalarVariable")}
    assert found == FROZEN_VALUE_REFERENCES


def test_every_real_has_a_defined_unit_and_every_variable_a_description(fmu_file):
    root, _, _ = _description(fmu_file)
    defined = {u.get("name") for u in root.find("UnitDefinitions")}
    assert defined <= set(UNITS)
    for scalar in root.iter("ScalarVariable"):
        assert scalar.get("description")
        real = scalar.find("Real")
        if real is not None:
            assert real.get("unit") in defined, scalar.get("name")


def test_rpm_and_degree_units_carry_their_si_factor(fmu_file):
    root, _, _ = _description(fmu_file)
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.find("UnitDefinitions")}
    assert float(units["rpm"]["factor"]) * 60 == 2 * 3.141592653589793
    assert units["rpm"]["rad"] == "1" and units["rpm"]["s"] == "-1"
    assert units["N.m"] == {"kg": "1", "m": "2", "s": "-2"}


def test_initial_unknowns_are_the_outputs_and_calculated_parameters(fmu_file):
    root, _, _ = _description(fmu_file)
    indices = [int(u.get("index")) for u in root.find("ModelStructure/InitialUnknowns")]
    expected = [i for i, v in enumerate(VARIABLES, 1) if v.causality in ("output", "calculatedParameter")]
    assert indices == expected


def test_capability_flags_and_default_experiment(fmu_file):
    root, _, _ = _description(fmu_file)
    cs = root.find("CoSimulation").attrib
    for flag in ("canHandleVariableCommunicationStepSize", "canGetAndSetFMUstate", "canSerializeFMUstate"):
        assert cs[flag] == "true"
    experiment = root.find("DefaultExperiment").attrib
    assert float(experiment["stopTime"]) > float(experiment["startTime"]) == 0.0
    assert float(experiment["stepSize"]) > 0


def test_start_values_in_the_xml_are_the_table_values_exactly(fmu_file):
    root, _, _ = _description(fmu_file)
    table = {v.name: v for v in VARIABLES}
    for scalar in root.iter("ScalarVariable"):
        var = table[scalar.get("name")]
        if var.start is not None:
            text = scalar.find(var.type).get("start")
            assert (float(text) if var.type == "Real" else int(text) if var.type == "Integer" else text) == var.start


def test_resources_hold_the_package_data_side_by_side_and_requirements(fmu_file):
    _, names, _ = _description(fmu_file)
    assert "resources/sbg_fmi/slave.py" in names and "resources/sbg_fmu/model.py" in names
    assert ("resources/sbg_fmu/data/paper_tables_gte/forward.csv" in names
            and "resources/sbg_fmu/data/paper_tables_gte/parameters.json" in names)
    # the only cached files are the compiled kernels (numba's, with their record), no bytecode
    cached = [n for n in names if "__pycache__" in n or n.endswith((".nbi", ".nbc", ".pyc"))]
    assert cached and all(n.startswith("resources/sbg_fmu/__pycache__/")
                          and n.endswith((".nbi", ".nbc", "/kernels.json")) for n in cached)
    assert "resources/fmiglue/slave.py" in names  # the shared FMI glue travels with every FMU


def test_requirements_are_what_the_bundled_code_imports_pinned_to_the_installed_versions(fmu_file):
    from importlib.metadata import version
    with zipfile.ZipFile(fmu_file) as z:
        requirements = z.read("resources/requirements.txt").decode()
    pinned = dict(line.split("==") for line in requirements.splitlines() if line and not line.startswith("#"))
    assert pinned == {name: version(name) for name in ("numba", "numpy", "scipy")}


def test_import_scan_follows_relative_and_function_level_imports_and_skips_stdlib_and_unreached(tmp_path):
    from fmu_build.requirements import imported_modules
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("import json\n")
    (pkg / "a.py").write_text("from .sub import b\ndef f():\n    import numpy\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("from ..c import thing\nimport pythonfmu\n")
    (pkg / "c.py").write_text("from scipy import linalg\nthing = 1\n")
    (pkg / "unreached.py").write_text("import matplotlib\n")
    entry = tmp_path / "entry_fmu.py"
    entry.write_text("from pkg.a import f\n")
    assert imported_modules(entry, {"pkg": pkg}) == {"numpy", "scipy"}


def test_cli_builds_validates_and_replaces_atomically(tmp_path, capsys):
    (tmp_path / "SBGMesh.fmu").write_text("stale")
    assert sbg_main(["build", "--out", str(tmp_path)]) == 0
    assert "0 problem(s)" in capsys.readouterr().out
    assert zipfile.is_zipfile(tmp_path / "SBGMesh.fmu")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["SBGMesh.fmu"]  # no partial file left


def test_sbg_subcommand_registration_parses_build_out():
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["build", "--out", "somewhere"])
    assert args.func is cli.run and args.out == "somewhere"


def test_a_fresh_interpreter_runs_the_bundled_sbg_fmu_and_data(unzipdir, tmp_path):
    # Kernels run uncompiled (NUMBA_DISABLE_JIT) to keep this fast; what is proven is where the code
    # and data come from: the FMU's resources, not the project's (editable) installation.
    script = (
        "import sys; from sbg_fmi.driver import Driver\n"
        f"d = Driver({str(unzipdir)!r}, {{'stiffness_model': 'average'}})\n"
        "assert d.init_status == 0, d.messages\n"
        "assert d.do_step(2e-6) == 0, d.messages\n"
        "import sbg_fmu, sbg_fmu.datasets as ds\n"
        "print(sbg_fmu.__file__); print(ds.DATA_ROOT); print(d.get('DTE')['DTE'])\n"
        "d.free()\n")
    env = {"NUMBA_DISABLE_JIT": "1", "PATH": "/usr/bin:/bin", "PYTHONNOUSERSITE": "1"}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
                          env=env, timeout=900)
    assert proc.returncode == 0, proc.stderr
    module_file, data_root, dte = proc.stdout.split()[-3:]
    resources = Path(unzipdir).resolve() / "resources"
    assert Path(module_file).resolve() == resources / "sbg_fmu" / "__init__.py"
    assert Path(data_root).resolve() == resources / "sbg_fmu" / "data"
    assert 0 < float(dte) < 1e-3


BUILD_AFTER_LOADING = """
import sys, tempfile, zipfile
from fmpy import extract
from sbg_fmi.driver import Driver
fmu = Driver(extract(sys.argv[1], tempfile.mkdtemp()))
assert fmu.do_step(1e-4) == 0
fmu.free()
from fmu_build.build import build
names = zipfile.ZipFile(build(tempfile.mkdtemp())).namelist()
print("binaries/linux64/SBGMesh.so" in names, flush=True)
"""


def test_building_in_a_process_that_already_loaded_the_fmu_still_bundles_the_binaries(fmu_file):
    # The FMU puts its resources/ (with a pythonfmu copy lacking the builder's binaries) first on
    # sys.path; a host that had not imported pythonfmu itself would then build an unusable FMU.
    run = subprocess.run([sys.executable, "-c", BUILD_AFTER_LOADING, str(fmu_file)], capture_output=True,
                         text=True, timeout=900)
    assert run.stdout.strip() == "True", run.stderr[-2000:]


def test_build_refuses_a_pythonfmu_without_binaries(tmp_path, monkeypatch):
    import pytest
    from pythonfmu import builder

    from fmu_build.build import build
    monkeypatch.setattr(builder, "HERE", tmp_path)
    with pytest.raises(RuntimeError, match="no FMI binaries"):
        build(tmp_path / "out")
    assert not (tmp_path / "out" / "SBGMesh.fmu").exists()
