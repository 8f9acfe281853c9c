"""SSP 1.0 package of a :class:`~harness.cosim.system.Drivetrain`: write and read.

``<name>.ssp`` is a zip with ``SystemStructure.ssd`` (one system: a component
per FMU instance with its connectors, the connections, the units, a default
experiment), the FMUs under ``resources/`` and a parameter set per component,
``resources/<component>.ssv``, bound in that component's ``ParameterBindings``
(names are the FMU's variable names; it holds every parameter and input start
value). Component-level bindings are what ecospy and libcosim both apply. The communication step, which
SSP 1.0 has no field for, is in an ``ssd:Annotation`` of type
:data:`ANNOTATION_TYPE`. Units and types come from the FMUs' model descriptions.
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from .system import Component, Connection, Drivetrain

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
ANNOTATION_TYPE = "org.sbg-fmu.cosim"
PARAMETER_SET = "drivetrain"
"""Name of every component's parameter set (ecospy applies sets by name: ``init(0, PARAMETER_SET)``)."""
FMU_MIME = "application/x-fmu-sharedlibrary"
_KIND = {"input": "input", "output": "output", "parameter": "parameter", "calculatedParameter": "calculatedParameter"}

for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _variables(fmu: Path) -> dict:
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    units = {u.name: u for u in md.unitDefinitions}
    return {v.name: v for v in md.modelVariables}, units


def _format(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _ssd(system: Drivetrain, variables: dict, units: dict) -> bytes:
    root = ET.Element(_q("ssd", "SystemStructureDescription"), {"version": "1.0", "name": system.name})
    sys_el = ET.SubElement(root, _q("ssd", "System"), {"name": system.name})
    elements = ET.SubElement(sys_el, _q("ssd", "Elements"))
    for comp in system.components:
        el = ET.SubElement(elements, _q("ssd", "Component"),
                           {"name": comp.name, "type": FMU_MIME, "source": f"resources/{comp.fmu}.fmu"})
        connectors = ET.SubElement(el, _q("ssd", "Connectors"))
        for var in variables[comp.fmu].values():
            if var.causality not in _KIND:
                continue
            con = ET.SubElement(connectors, _q("ssd", "Connector"), {"name": var.name, "kind": _KIND[var.causality]})
            attrs = {"unit": var.unit} if var.type == "Real" and var.unit else {}
            ET.SubElement(con, _q("ssc", var.type), attrs)
        bindings = ET.SubElement(el, _q("ssd", "ParameterBindings"))
        ET.SubElement(bindings, _q("ssd", "ParameterBinding"), {"type": "application/x-ssp-parameter-set", "source": f"resources/{comp.name}.ssv"})
    connections = ET.SubElement(sys_el, _q("ssd", "Connections"))
    for c in system.connections:
        ET.SubElement(connections, _q("ssd", "Connection"), {"startElement": c.source, "startConnector": c.output,
                                                              "endElement": c.target, "endConnector": c.input})
    used = sorted({v.unit for fmu in {c.fmu for c in system.components}
                   for v in variables[fmu].values() if v.type == "Real" and v.unit})
    units_el = ET.SubElement(root, _q("ssd", "Units"))
    for name in used:
        unit = ET.SubElement(units_el, _q("ssc", "Unit"), {"name": name})
        base = units[name].baseUnit
        attrs = {k: str(getattr(base, k)) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                 if base is not None and getattr(base, k)}
        if base is not None and base.factor != 1.0:
            attrs["factor"] = repr(base.factor)
        ET.SubElement(unit, _q("ssc", "BaseUnit"), attrs)
    ET.SubElement(root, _q("ssd", "DefaultExperiment"), {"startTime": "0.0", "stopTime": repr(system.stop_time)})
    annotations = ET.SubElement(root, _q("ssd", "Annotations"))
    ann = ET.SubElement(annotations, _q("ssc", "Annotation"), {"type": ANNOTATION_TYPE})
    ET.SubElement(ann, "CoSimulation", {"stepSize": repr(system.step),
                                        "order": " ".join(c.name for c in system.components)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _ssv(comp: Component, variables: dict) -> bytes:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
    params = ET.SubElement(root, _q("ssv", "Parameters"))
    for name, value in comp.values.items():
            var = variables[comp.fmu].get(name)
            if var is None:
                raise ValueError(f"{comp.fmu}.fmu has no variable `{name}` (component {comp.name!r})")
            p = ET.SubElement(params, _q("ssv", "Parameter"), {"name": name})
            attrs = {"value": _format(float(value) if var.type == "Real" else value)}
            if var.type == "Real" and var.unit:
                attrs["unit"] = var.unit
            ET.SubElement(p, _q("ssv", var.type), attrs)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def write(system: Drivetrain, fmus: dict, dest: str | os.PathLike) -> Path:
    """Write ``dest`` (a ``.ssp``) for ``system``; ``fmus`` maps model identifier -> FMU path. Atomic."""
    dest = Path(dest)
    variables, units = {}, {}
    for identifier in {c.fmu for c in system.components}:
        variables[identifier], u = _variables(Path(fmus[identifier]))
        units.update(u)
    partial = dest.with_name(f".{dest.name}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", _ssd(system, variables, units))
        for comp in system.components:
            z.writestr(f"resources/{comp.name}.ssv", _ssv(comp, variables))
        for identifier in sorted(variables):
            z.write(fmus[identifier], f"resources/{identifier}.fmu")
    os.replace(partial, dest)
    return dest


def _value(element: ET.Element):
    kind = element.tag.split("}")[1]
    raw = element.get("value")
    return {"Real": float, "Integer": int, "Boolean": lambda s: s == "true", "String": str}[kind](raw)


def read(ssp_dir: str | os.PathLike) -> Drivetrain:
    """The :class:`Drivetrain` of an extracted SSP folder (its SystemStructure.ssd and bound .ssv)."""
    ssp_dir = Path(ssp_dir)
    root = ET.parse(ssp_dir / "SystemStructure.ssd").getroot()
    sys_el = root.find("ssd:System", NS)
    components = []
    for el in sys_el.findall("ssd:Elements/ssd:Component", NS):
        values = {}
        for binding in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            ssv = ET.parse(ssp_dir / binding.get("source")).getroot()
            values.update({p.get("name"): _value(p[0]) for p in ssv.findall("ssv:Parameters/ssv:Parameter", NS)})
        components.append(Component(el.get("name"), Path(el.get("source")).stem, values))
    connections = tuple(Connection(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                                   c.get("endConnector"))
                        for c in sys_el.findall("ssd:Connections/ssd:Connection", NS))
    stop = float(root.find("ssd:DefaultExperiment", NS).get("stopTime"))
    step = None
    for ann in root.findall("ssd:Annotations/ssc:Annotation", NS):
        if ann.get("type") == ANNOTATION_TYPE:
            cosim = ann.find("CoSimulation")
            step = float(cosim.get("stepSize"))
            order = cosim.get("order").split()
            components = sorted(components, key=lambda c: order.index(c.name))
    if step is None:
        raise ValueError(f"{ssp_dir / 'SystemStructure.ssd'} has no {ANNOTATION_TYPE} annotation with the step size")
    return Drivetrain(root.get("name"), tuple(components), connections, step, stop)


def extract(ssp: str | os.PathLike, dest: str | os.PathLike) -> Path:
    """Unzip ``ssp`` into ``dest``; return ``dest``."""
    dest = Path(dest)
    with zipfile.ZipFile(ssp) as z:
        z.extractall(dest)
    return dest
