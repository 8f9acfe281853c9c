"""Session fixtures: SBGMesh.fmu is built, validated and extracted once per test session."""
import pytest
from fmpy import extract

import sbg_fmu  # noqa: F401 - imported first: the FMU then reuses this process's compiled kernels
from fmu_build.build import build
from sbg_fmi.driver import Driver
from fmu_build.validate import validate


@pytest.fixture(scope="session")
def fmu_file(tmp_path_factory):
    return build(tmp_path_factory.mktemp("fmu"))


@pytest.fixture(scope="session")
def validation(fmu_file):
    return validate(fmu_file)


@pytest.fixture(scope="session")
def unzipdir(fmu_file, tmp_path_factory):
    return extract(str(fmu_file), str(tmp_path_factory.mktemp("unzipped")))


@pytest.fixture
def driver(unzipdir):
    """Factory of initialized FMU instances, freed after the test."""
    made = []

    def make(values=None, **kwargs):
        d = Driver(unzipdir, values, **kwargs)
        made.append(d)
        return d

    yield make
    for d in made:
        d.free()
