"""Completion of pythonfmu's modelDescription.xml.

pythonfmu 0.7.0 writes no units, no InitialUnknowns and start values with 16
significant digits. :func:`complete` adds ``UnitDefinitions`` and a ``unit`` on
every Real, the ``InitialUnknowns`` (every output and calculated parameter,
FMI 2.0 section 2.2.8), exact start values (``repr``, round-trip) from
:data:`sbg_fmi.variables.VARIABLES`, and sets the co-simulation capability flags.
It checks that pythonfmu's value references follow the table order.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from sbg_fmi.variables import VARIABLES

UNITS = {
    # name: (base-unit exponents, factor)
    "1": ({}, 1.0),
    "m": ({"m": 1}, 1.0),
    "m/s": ({"m": 1, "s": -1}, 1.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "N/m": ({"kg": 1, "s": -2}, 1.0),
    "kg.m2": ({"kg": 1, "m": 2}, 1.0),
    "rad": ({"rad": 1}, 1.0),
    "rad/s": ({"rad": 1, "s": -1}, 1.0),
    "rpm": ({"rad": 1, "s": -1}, 2.0 * math.pi / 60.0),
    "deg": ({"rad": 1}, math.pi / 180.0),
}
"""Units of the variable table in FMI 2.0 form: SI base-unit exponents and factor."""
CAPABILITY_FLAGS = {"canHandleVariableCommunicationStepSize": "true", "canGetAndSetFMUstate": "true",
                    "canSerializeFMUstate": "true", "canInterpolateInputs": "false",
                    "canBeInstantiatedOnlyOncePerProcess": "false"}


def unit_definitions(table, units=None) -> ET.Element:
    """``UnitDefinitions`` of the Real units used in ``table`` (``units``: name -> (exponents, factor))."""
    units = UNITS if units is None else units
    defs = ET.Element("UnitDefinitions")
    for name in sorted({v.unit for v in table if v.type == "Real"}):
        exponents, factor = units[name]
        unit = ET.SubElement(defs, "Unit", {"name": name})
        base = {key: str(value) for key, value in exponents.items()}
        if factor != 1.0:
            base["factor"] = repr(factor)
        ET.SubElement(unit, "BaseUnit", base)
    return defs


def complete(xml: bytes, table=VARIABLES, units=None) -> bytes:
    """The completed model description (UTF-8 bytes) of an FMU whose variables follow ``table``.

    ``table`` defaults to SBGMesh's (:data:`sbg_fmi.variables.VARIABLES`), ``units`` to
    :data:`UNITS`; the companion FMUs pass their own. Outputs are declared without
    direct feedthrough (``dependencies=""``: they change only in ``doStep``).
    Raises ValueError if pythonfmu's variables do not follow the table order.
    """
    root = ET.fromstring(xml)
    cosim = root.find("CoSimulation")
    for key, value in CAPABILITY_FLAGS.items():
        cosim.set(key, value)
    if root.find("UnitDefinitions") is None:
        root.insert(list(root).index(cosim) + 1, unit_definitions(table, units))
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    names = [s.get("name") for s in scalars]
    if names != [v.name for v in table]:
        raise ValueError(f"model variables {names} do not follow the variable table")
    outputs, initial_unknowns = [], []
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
        if var.causality in ("output", "calculatedParameter"):
            initial_unknowns.append(index)
    structure = root.find("ModelStructure")
    for tag in ("Outputs", "InitialUnknowns"):
        for old in structure.findall(tag):
            structure.remove(old)
    if outputs:
        element = ET.SubElement(structure, "Outputs")
        for index in outputs:
            ET.SubElement(element, "Unknown", {"index": str(index), "dependencies": ""})
    if initial_unknowns:
        element = ET.SubElement(structure, "InitialUnknowns")
        for index in initial_unknowns:
            ET.SubElement(element, "Unknown", {"index": str(index)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
