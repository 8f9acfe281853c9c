"""Outputs are published already in initialization mode (co-simulation engines read them there)."""
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from sbg_fmu import Model, ModelConfig


def test_outputs_in_initialization_mode_are_the_static_equilibrium_of_the_start_values(unzipdir):
    md = read_model_description(unzipdir)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="init_outputs")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        dte, dmt = fmu.getReal([refs["DTE"], refs["DMT"]])
        fmu.exitInitializationMode()
    finally:
        fmu.terminate()
        fmu.freeInstance()
    model = Model(ModelConfig())
    assert dte == model.outputs()["DTE"] and dte > 0.0
    assert abs(dmt - 179.04) < 1e-9
