"""modelDescription.xml of the native FMUs, generated from the variable table.

Every variable keeps SBGMesh.fmu's name, value reference (its index in the table), causality,
variability, unit and start value; the start values of parameters are those of the data set the FMU
is built for (for the default build, SBGMesh.fmu's own), and the build constants (data set, pressure
angle, reference torque) carry the value they were built for. FMI 2.0 ``ScalarVariable`` elements
and FMI 3.0 typed elements (``Float64``, ``Int32``, ``String``) with the same value references.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from ..model_description import unit_definitions

DESCRIPTION = ("Spiral-bevel-gear torsional mesh dynamics (prescribed-speed SDOF or free 2-DOF), the numba kernels"
               " of sbg_fmu compiled to native code: no Python at run time")
LOG_CATEGORIES = (("logStatusWarning", "Log messages with status Warning."),
                  ("logStatusDiscard", "Log messages with status Discard."),
                  ("logStatusError", "Log messages with status Error."),
                  ("logStatusFatal", "Log messages with status Fatal."),
                  ("logAll", "Log all messages."))
EXPERIMENT = {"startTime": "0.0", "stopTime": "0.1", "stepSize": "0.0001"}
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "String": "String"}


def _start(var) -> str:
    return repr(float(var.start)) if var.type == "Real" else str(var.start)


def _has_start(var) -> bool:
    return var.start is not None and var.causality in ("input", "parameter")


def _common(root: ET.Element, table) -> None:
    root.append(unit_definitions(table))
    categories = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(categories, "Category", {"name": name, "description": text})
    ET.SubElement(root, "DefaultExperiment", EXPERIMENT)


def _finish(root: ET.Element) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _header(version: str, name: str, token_key: str, token: str, package_version: str) -> ET.Element:
    return ET.Element("fmiModelDescription", {
        "fmiVersion": version, "modelName": name, token_key: token, "description": DESCRIPTION,
        "generationTool": "sbg-fmu fmu_build.native", "variableNamingConvention": "structured",
        "license": "MIT", "version": package_version})


def fmi2(table, identifier: str, guid: str, package_version: str) -> bytes:
    """FMI 2.0 co-simulation model description of ``table`` (value reference = index)."""
    root = _header("2.0", identifier, "guid", guid, package_version)
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true"})
    _common(root, table)
    variables = ET.SubElement(root, "ModelVariables")
    outputs, unknowns = [], []
    for index, var in enumerate(table, start=1):
        scalar = ET.SubElement(variables, "ScalarVariable", {
            "name": var.name, "valueReference": str(index - 1), "description": var.description,
            "causality": var.causality, "variability": var.variability})
        attributes = {"unit": var.unit} if var.type == "Real" else {}
        if _has_start(var):
            attributes["start"] = _start(var)
        ET.SubElement(scalar, var.type, attributes)
        if var.causality == "output":
            outputs.append(index)
        if var.causality in ("output", "calculatedParameter"):
            unknowns.append(index)
    structure = ET.SubElement(root, "ModelStructure")
    element = ET.SubElement(structure, "Outputs")
    for index in outputs:
        ET.SubElement(element, "Unknown", {"index": str(index), "dependencies": ""})
    element = ET.SubElement(structure, "InitialUnknowns")
    for index in unknowns:
        ET.SubElement(element, "Unknown", {"index": str(index)})
    return _finish(root)


def fmi3(table, identifier: str, token: str, package_version: str) -> bytes:
    """FMI 3.0 co-simulation model description of ``table`` (the same value references)."""
    root = _header("3.0", identifier, "instantiationToken", token, package_version)
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false"})
    _common(root, table)
    variables = ET.SubElement(root, "ModelVariables")
    for index, var in enumerate(table):
        attributes = {"name": var.name, "valueReference": str(index), "description": var.description,
                      "causality": var.causality, "variability": var.variability}
        if var.type == "Real":
            attributes["unit"] = var.unit
        if _has_start(var) and var.type != "String":
            attributes["start"] = _start(var)
        element = ET.SubElement(variables, FMI3_TYPES[var.type], attributes)
        if _has_start(var) and var.type == "String":
            ET.SubElement(element, "Start", {"value": _start(var)})
    ET.SubElement(variables, "Float64", {"name": "time", "valueReference": str(len(table)),
                                         "causality": "independent", "variability": "continuous",
                                         "description": "simulation time (the one independent variable FMI 3.0"
                                                        " asks for; value reference after the table's)"})
    structure = ET.SubElement(root, "ModelStructure")
    for index, var in enumerate(table):
        if var.causality == "output":
            ET.SubElement(structure, "Output", {"valueReference": str(index), "dependencies": ""})
    for index, var in enumerate(table):
        if var.causality in ("output", "calculatedParameter"):
            ET.SubElement(structure, "InitialUnknown", {"valueReference": str(index), "dependencies": ""})
    return _finish(root)
