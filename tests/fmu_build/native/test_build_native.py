"""sbg build --native: two FMUs that fmpy validates with zero problems, with SBGMesh.fmu's interface."""
from __future__ import annotations

import zipfile

import pytest
from fmpy import read_model_description

from fmu_build.native import build as native_build
from fmu_build.native import layout
from fmu_build.native.validate import validate_native
from native_fmus import built
from sbg_fmi.variables import VARIABLES

FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "String": "String"}


@pytest.mark.parametrize("version", [2, 3])
def test_fmpy_finds_zero_problems_and_fmutool_check_passes(version):
    report = validate_native(built()[version])
    assert report.fmpy_problems == ()
    assert report.fmutool_passed, report.fmutool_output


@pytest.mark.parametrize("version", [2, 3])
def test_every_variable_keeps_sbgmesh_name_value_reference_unit_causality_and_start(version):
    md = read_model_description(str(built()[version]))
    assert md.fmiVersion == f"{version}.0"
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    variables = [v for v in md.modelVariables if v.causality != "independent"]
    assert [v.name for v in variables] == [v.name for v in VARIABLES]
    if version == 3:  # FMI 3.0 asks for one independent variable: time, after the table's value references
        (time,) = [v for v in md.modelVariables if v.causality == "independent"]
        assert time.name == "time" and time.valueReference == len(VARIABLES)
    for var, row in zip(variables, VARIABLES):
        assert var.valueReference == VARIABLES.index(row)
        assert var.causality == row.causality and var.variability == row.variability
        assert var.type == (row.type if version == 2 else FMI3_TYPES[row.type])
        if row.type == "Real":
            assert (var.unit or "") == row.unit, row.name
        if row.causality in ("input", "parameter"):
            start = {"Real": float, "Integer": int, "String": str}[row.type](var.start)
            assert start == row.start, row.name


def test_the_fmus_carry_the_mesh_data_of_every_stiffness_model_and_gte_mean():
    with zipfile.ZipFile(built()[2]) as archive:
        names = set(archive.namelist())
    assert {f"resources/{s}-{g}.bin" for s in layout.CHOICES["stiffness_model"]
            for g in layout.CHOICES["gte_mean"]} <= names


def test_a_build_constant_carries_the_built_value_and_a_start_of_another_data_set():
    table = {v.name: v for v in native_build.native_table(native_build.NativeConfig("kahraman_singh"))}
    default = {v.name: v for v in native_build.native_table(native_build.NativeConfig())}
    assert default == {v.name: v for v in VARIABLES}  # the default build: SBGMesh.fmu's start values
    assert table["data_set"].start == "kahraman_singh" and table["damping_ratio"] != default["damping_ratio"]
