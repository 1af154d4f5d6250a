"""Complete the modelDescription.xml that pythonfmu 0.7.0 writes.

pythonfmu writes names, causalities and start values only. This adds what importers and
validators expect (FMI 2.0.4 standard, section 2.2): UnitDefinitions with BaseUnit
exponents, unit/displayUnit/min/max on each variable, descriptions, a DefaultExperiment,
and a ModelStructure whose Outputs and InitialUnknowns carry true dependencies.
"""

import xml.etree.ElementTree as ET

from .variables import DISPLAY_UNITS, Var, base_unit

# Order of fmiModelDescription's children in the FMI 2.0 schema.
_CHILD_ORDER = (
    "ModelExchange",
    "CoSimulation",
    "UnitDefinitions",
    "TypeDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "VendorAnnotations",
    "ModelVariables",
    "ModelStructure",
)


_ATTR_ORDER = ("declaredType", "quantity", "unit", "displayUnit", "min", "max", "start")


def _num(x: float | int | bool) -> str:
    """Shortest text that reads back to the same double (pythonfmu writes %.16g, which
    does not round-trip); a Boolean as xs:boolean ("true", "false")."""
    if isinstance(x, bool):
        return "true" if x else "false"
    return repr(float(x)) if isinstance(x, float) else str(x)


def _unit_definitions(variables: list[Var]) -> ET.Element:
    used = sorted({v.unit for v in variables if v.unit})
    defs = ET.Element("UnitDefinitions")
    for name in used:
        unit = ET.SubElement(defs, "Unit", name=name)
        ET.SubElement(unit, "BaseUnit", base_unit(name))
        if name in DISPLAY_UNITS:
            disp, factor = DISPLAY_UNITS[name]
            ET.SubElement(unit, "DisplayUnit", name=disp, factor=repr(factor))
    return defs


def _model_structure(variables: list[Var]) -> ET.Element:
    index = {v.name: i + 1 for i, v in enumerate(variables)}  # ScalarVariable index, 1-based
    structure = ET.Element("ModelStructure")
    outputs = ET.SubElement(structure, "Outputs")
    initial = ET.SubElement(structure, "InitialUnknowns")
    for v in variables:
        if v.causality != "output":
            continue
        deps = " ".join(str(index[n]) for n in sorted(v.depends, key=index.__getitem__))
        ET.SubElement(outputs, "Unknown", index=str(index[v.name]), dependencies=deps)
        ideps = " ".join(str(index[n]) for n in sorted(v.init_depends, key=index.__getitem__))
        ET.SubElement(initial, "Unknown", index=str(index[v.name]), dependencies=ideps)
    return structure


def complete(
    xml_text: str,
    variables: list[Var],
    *,
    description: str,
    default_experiment: dict[str, float],
    version: str | None = None,
) -> str:
    """The completed modelDescription as text; ``variables`` in registration order;
    ``version`` the package's, written as the model's version."""
    root = ET.fromstring(xml_text)
    root.set("description", description)
    if version is not None:
        root.set("version", version)
    model_variables = root.find("ModelVariables")
    if model_variables is None:
        raise RuntimeError("the modelDescription has no ModelVariables")
    scalars = model_variables.findall("ScalarVariable")
    names = [sv.get("name") for sv in scalars]
    if names != [v.name for v in variables]:
        raise RuntimeError(f"variable order differs from the table: {names}")
    for sv, v in zip(scalars, variables, strict=True):
        if v.type == "Boolean" and (v.unit or v.min is not None or v.max is not None or v.display_unit):
            # the FMI 2.0 schema gives <Boolean> a start value only
            raise ValueError(f"Boolean variable {v.name} has a unit or range; Booleans have neither")
        sv.set("description", v.description)
        typed = sv[0]
        if v.type == "Real":
            typed.set("unit", v.unit)
            if v.display_unit:
                typed.set("displayUnit", v.display_unit)
        if v.min is not None:
            typed.set("min", _num(v.min))
        if v.max is not None:
            typed.set("max", _num(v.max))
        if v.start is not None:
            typed.set("start", _num(v.start))
        # Attribute order as the standard lists it, for readers who diff the file.
        typed.attrib = dict(sorted(typed.attrib.items(), key=lambda kv: _ATTR_ORDER.index(kv[0])))
    for tag in ("UnitDefinitions", "DefaultExperiment", "ModelStructure"):
        old = root.find(tag)
        if old is not None:
            root.remove(old)
    root.append(_unit_definitions(variables))
    root.append(ET.Element("DefaultExperiment", {k: _num(x) for k, x in default_experiment.items()}))
    root.append(_model_structure(variables))
    root[:] = sorted(root, key=lambda el: _CHILD_ORDER.index(el.tag))
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
