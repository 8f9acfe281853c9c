"""Session fixtures: every FMU built (and validated) once, the SSP packages written once, the steady
drivetrain run once per engine (short: 0.03 s of simulated time)."""

import pytest

import sbg_fmu  # noqa: F401 - imported first: the FMUs reuse this process's compiled kernels
from fmu_build.build import build as build_gear
from fmu_build.companions import build_all
from harness.cosim import engines, master, ssp, system

STEADY_STOP = 0.03
WINDOW_START = 0.012


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("cosim_fmus")
    return {**build_all(out), system.GEAR_FMU: build_gear(out)}


@pytest.fixture(scope="session")
def unzipdirs(fmus, tmp_path_factory):
    return master.extract_all(fmus, tmp_path_factory.mktemp("cosim_unzipped"))


@pytest.fixture(scope="session")
def steady_system():
    return system.build(system.DrivetrainParameters(stop_time=STEADY_STOP))


@pytest.fixture(scope="session")
def steady_ssp(steady_system, fmus, tmp_path_factory):
    return ssp.write(steady_system, fmus, tmp_path_factory.mktemp("ssp") / "drivetrain.ssp")


@pytest.fixture(scope="session")
def steady_from_ssd(steady_ssp, tmp_path_factory):
    """The system as the fmpy master reads it back from the package's SystemStructure.ssd."""
    return ssp.read(ssp.extract(steady_ssp, tmp_path_factory.mktemp("ssp_x")))


@pytest.fixture(scope="session")
def steady_runs(steady_from_ssd, steady_ssp, unzipdirs):
    record = master.default_record(steady_from_ssd)
    return {"fmpy": master.run(steady_from_ssd, unzipdirs, "jacobi", record=record),
            "ecospy": engines.run_ecospy(steady_ssp, steady_from_ssd, record),
            "libcosim": engines.run_libcosim(steady_ssp, steady_from_ssd, record)}
