"""The drivetrain with the native gear FMU (``sbg cosim --gear-fmu DIR/SBGMeshNative.fmu``): in each of the
three engines every recorded signal equals the run with SBGMesh.fmu bit for bit (both FMUs compute
``sbg_fmu.Model``'s numbers), and the CLI puts the given FMU into the SSP package."""
import argparse
import json
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from harness.cosim import engines, master, ssp, system
from sbg import cosim as cli


@pytest.fixture(scope="module")
def native_runs(native_fmus, fmus, steady_system, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("native_gear")
    gear = {**fmus, system.GEAR_FMU: native_fmus["fmi2"]}
    package = ssp.write(steady_system, gear, tmp / "drivetrain.ssp")
    sysd = ssp.read(ssp.extract(package, tmp / "ssp_x"))
    dirs = master.extract_all(gear, tmp / "unzipped")
    record = master.default_record(sysd)
    return {"fmpy": master.run(sysd, dirs, "jacobi", record=record),
            "ecospy": engines.run_ecospy(package, sysd, record),
            "libcosim": engines.run_libcosim(package, sysd, record)}


@pytest.mark.parametrize("engine", ["fmpy", "ecospy", "libcosim"])
def test_engine_runs_the_drivetrain_with_the_native_gear_as_with_sbgmesh_bit_for_bit(native_runs, steady_runs,
                                                                                     engine):
    ref, native = steady_runs[engine], native_runs[engine]
    assert native.failure is None and np.array_equal(ref.t, native.t)
    assert list(native.signals) == list(ref.signals)
    for name in ref.signals:
        np.testing.assert_array_equal(native[name], ref[name], err_msg=name)


def _cosim(*argv):
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["cosim", *argv])
    return args.func(args)


def test_cosim_cli_runs_the_example_with_the_given_gear_fmu_in_the_package(native_fmus, tmp_path):
    assert _cosim("--out", str(tmp_path), "--engine", "ecospy", "--stop-time", "0.005", "--gear-fmu",
                  str(native_fmus["fmi2"])) == 0
    with zipfile.ZipFile(tmp_path / "drivetrain.ssp") as z:
        z.extract(f"resources/{system.GEAR_FMU}.fmu", tmp_path / "x")
    gear = read_model_description(str(tmp_path / "x" / "resources" / f"{system.GEAR_FMU}.fmu"))
    assert gear.coSimulation.modelIdentifier == read_model_description(str(native_fmus["fmi2"])).coSimulation.modelIdentifier
    assert json.loads((tmp_path / "summary.json").read_text())["engine"]
    assert not (tmp_path / "fmus" / "SBGMesh.fmu").exists()  # the given gear FMU is used, none is built


def test_cosim_cli_refuses_an_fmi3_gear_fmu_naming_the_fmi2_one(native_fmus, tmp_path):
    with pytest.raises(ValueError, match="FMI 3.0.*SBGMeshNative.fmu"):
        _cosim("--out", str(tmp_path), "--gear-fmu", str(native_fmus["fmi3"]))
