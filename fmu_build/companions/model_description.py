"""Completion of pythonfmu's modelDescription.xml for the companion FMUs.

:func:`fmu_build.model_description.complete` is bound to SBGMesh's own table
(:data:`sbg_fmu.variables.VARIABLES`), so the same completion is done here for
any table: ``UnitDefinitions`` and a ``unit`` on every Real, exact start values
(``repr``), ``InitialUnknowns`` (every output), ``dependencies=""`` on every
output (outputs change only in ``doStep``: no direct feedthrough) and the
co-simulation capability flags. The unit definitions extend
:data:`fmu_build.model_description.UNITS`.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from fmu_build.model_description import UNITS as GEAR_UNITS

UNITS = {
    **GEAR_UNITS,
    "s": ({"s": 1}, 1.0),
    "J": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "W": ({"kg": 1, "m": 2, "s": -3}, 1.0),
    "rad/s2": ({"rad": 1, "s": -2}, 1.0),
    "N.m/rad": ({"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    "N.m.s/rad": ({"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
    "N.m.s2/rad2": ({"kg": 1, "m": 2, "rad": -2}, 1.0),
}
"""Unit name -> (SI base-unit exponents, factor)."""
CAPABILITY_FLAGS = {"canHandleVariableCommunicationStepSize": "true", "canGetAndSetFMUstate": "true",
                    "canSerializeFMUstate": "true", "canInterpolateInputs": "false",
                    "canBeInstantiatedOnlyOncePerProcess": "false"}


def unit_definitions(table) -> ET.Element:
    """``UnitDefinitions`` of the Real units used in ``table``."""
    defs = ET.Element("UnitDefinitions")
    for name in sorted({v.unit for v in table if v.type == "Real"}):
        exponents, factor = UNITS[name]
        unit = ET.SubElement(defs, "Unit", {"name": name})
        base = {key: str(value) for key, value in exponents.items()}
        if factor != 1.0:
            base["factor"] = repr(factor)
        ET.SubElement(unit, "BaseUnit", base)
    return defs


def complete(xml: bytes, table) -> bytes:
    """The completed model description (UTF-8 bytes); ValueError if pythonfmu's does not follow ``table``."""
    root = ET.fromstring(xml)
    cosim = root.find("CoSimulation")
    for key, value in CAPABILITY_FLAGS.items():
        cosim.set(key, value)
    if root.find("UnitDefinitions") is None:
        root.insert(list(root).index(cosim) + 1, unit_definitions(table))
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    names = [s.get("name") for s in scalars]
    if names != [v.name for v in table]:
        raise ValueError(f"model variables {names} do not follow the variable table")
    outputs = []
    for index, (scalar, var) in enumerate(zip(scalars, table), start=1):
        if int(scalar.get("valueReference")) != index - 1:
            raise ValueError(f"`{var.name}` has value reference {scalar.get('valueReference')}, expected {index - 1}")
        element = scalar.find(var.type)
        if var.type == "Real":
            element.set("unit", var.unit)
            if var.start is not None:
                element.set("start", repr(float(var.start)))
        if var.causality == "output":
            outputs.append(index)
    structure = root.find("ModelStructure")
    for tag in ("Outputs", "InitialUnknowns"):
        for old in structure.findall(tag):
            structure.remove(old)
    if outputs:
        out = ET.SubElement(structure, "Outputs")
        for index in outputs:
            ET.SubElement(out, "Unknown", {"index": str(index), "dependencies": ""})
        unknowns = ET.SubElement(structure, "InitialUnknowns")
        for index in outputs:
            ET.SubElement(unknowns, "Unknown", {"index": str(index)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
