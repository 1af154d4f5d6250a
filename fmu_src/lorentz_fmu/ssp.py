"""The coupled system as an SSP 1.0 package (System Structure and Parameterization,
Modelica Association, 2019): ``ChargedSpacecraft.ssp``.

Layout: ``SystemStructure.ssd`` at the root; both FMUs and one parameter set (.ssv) per
component under ``resources/``, bound to its component (component-level ParameterBindings,
the form the standard defines for a component's own parameters and the one libcosim
applies); the default experiment carries the Open Simulation Platform's fixed-step
annotation, which libcosim reads.
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from pathlib import Path

from .cosim import Connection, coupling
from .fmi import lorentz_torque, rigid_body_attitude
from .fmi.variables import UNITS, Var

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP)):
    ET.register_namespace(_prefix, _uri)

SYSTEM = "ChargedSpacecraft"
COMPONENTS = {  # instance -> (FMU model identifier, variable table), in Gauss-Seidel order
    "attitude": ("RigidBodyAttitude", rigid_body_attitude.VARIABLES),
    "torque": ("LorentzTorque", lorentz_torque.VARIABLES),
}
DEFAULT_STEP = 0.1  # s
DEFAULT_STOP = 5989.0  # s, one orbit


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _num(x: float | int) -> str:
    return repr(float(x)) if isinstance(x, float) else str(x)


def parameter_set(
    name: str, variables: list[Var], values: Mapping[str, float | int] | None = None
) -> ET.Element:
    """An ssv:ParameterSet of the variables' parameters (their start values, or ``values``), with units."""
    root = ET.Element(_q(SSV, "ParameterSet"), version="1.0", name=name)
    params = ET.SubElement(root, _q(SSV, "Parameters"))
    used = set()
    for v in variables:
        if v.causality != "parameter":
            continue
        value = (values or {}).get(v.name, v.start)
        p = ET.SubElement(params, _q(SSV, "Parameter"), name=v.name)
        if v.type == "Integer":
            ET.SubElement(p, _q(SSV, "Integer"), value=str(int(value)))
        else:
            ET.SubElement(p, _q(SSV, "Real"), value=_num(float(value)), unit=v.unit)
            used.add(v.unit)
    units = ET.SubElement(root, _q(SSV, "Units"))
    for unit in sorted(used):
        u = ET.SubElement(units, _q(SSC, "Unit"), name=unit)
        ET.SubElement(u, _q(SSC, "BaseUnit"), {k: str(e) for k, e in UNITS[unit].items()})
    return root


def system_structure(
    connections: list[Connection], step: float = DEFAULT_STEP, stop: float = DEFAULT_STOP
) -> ET.Element:
    """The SystemStructure.ssd element tree."""
    root = ET.Element(_q(SSD, "SystemStructureDescription"), version="1.0", name=SYSTEM)
    system = ET.SubElement(
        root,
        _q(SSD, "System"),
        name=SYSTEM,
        description="A charged spin-stabilised satellite: electric torque and rigid-body attitude",
    )
    elements = ET.SubElement(system, _q(SSD, "Elements"))
    for name, (model, variables) in COMPONENTS.items():
        comp = ET.SubElement(
            elements,
            _q(SSD, "Component"),
            name=name,
            source=f"resources/{model}.fmu",
            type="application/x-fmu-sharedlibrary",
        )
        connectors = ET.SubElement(comp, _q(SSD, "Connectors"))
        for v in variables:
            if v.causality in ("input", "output") and v.type == "Real":
                c = ET.SubElement(connectors, _q(SSD, "Connector"), name=v.name, kind=v.causality)
                ET.SubElement(c, _q(SSC, "Real"), unit=v.unit)
        bindings = ET.SubElement(comp, _q(SSD, "ParameterBindings"))
        ET.SubElement(bindings, _q(SSD, "ParameterBinding"), source=f"resources/{name}.ssv")
    conns = ET.SubElement(system, _q(SSD, "Connections"))
    for c in connections:
        su, sv = Connection.split(c.source)
        tu, tv = Connection.split(c.target)
        ET.SubElement(
            conns, _q(SSD, "Connection"), startElement=su, startConnector=sv, endElement=tu, endConnector=tv
        )
    # Units of the connectors, as the standard asks of an SSD that uses them.
    used = sorted(
        {
            v.unit
            for _, vs in COMPONENTS.values()
            for v in vs
            if v.causality in ("input", "output") and v.type == "Real"
        }
    )
    units = ET.SubElement(root, _q(SSD, "Units"))
    for unit in used:
        u = ET.SubElement(units, _q(SSC, "Unit"), name=unit)
        ET.SubElement(u, _q(SSC, "BaseUnit"), {k: str(e) for k, e in UNITS[unit].items()})
    exp = ET.SubElement(root, _q(SSD, "DefaultExperiment"), startTime="0.0", stopTime=_num(stop))
    ann = ET.SubElement(
        ET.SubElement(exp, _q(SSD, "Annotations")), _q(SSC, "Annotation"), type="com.opensimulationplatform"
    )
    alg = ET.SubElement(ann, _q(OSP, "Algorithm"))
    ET.SubElement(alg, _q(OSP, "FixedStepAlgorithm"), baseStepSize=_num(step))
    return root


def xml_bytes(el: ET.Element) -> bytes:
    """The element as an indented UTF-8 XML document."""
    ET.indent(el, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(el, encoding="utf-8") + b"\n"


def write_ssp(
    fmu_dir: str | Path,
    out: str | Path,
    frame: str = "equatorial",
    step: float = DEFAULT_STEP,
    stop: float = DEFAULT_STOP,
    parameters: Mapping[str, Mapping[str, float | int]] | None = None,
) -> Path:
    """Write the SSP package from the FMUs in fmu_dir; returns its path. The parameter sets
    hold the reference scenario, with ``parameters[component]`` values replacing it."""
    fmu_dir, out = Path(fmu_dir), Path(out)
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step = {step!r} s must be positive")
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", xml_bytes(system_structure(coupling(frame), step, stop)))
        for name, (model, variables) in COMPONENTS.items():
            z.write(fmu_dir / f"{model}.fmu", f"resources/{model}.fmu")
            values = (parameters or {}).get(name, {})
            z.writestr(
                f"resources/{name}.ssv", xml_bytes(parameter_set(f"{name} parameters", variables, values))
            )
    return out


def read_parameter_set(data: bytes | str) -> dict[str, float | int]:
    """name -> value of an ssv:ParameterSet (Real and Integer parameters)."""
    root = ET.fromstring(data)
    values: dict[str, float | int] = {}
    for p in root.iter(_q(SSV, "Parameter")):
        real, integer = p.find(_q(SSV, "Real")), p.find(_q(SSV, "Integer"))
        if real is not None:
            values[p.get("name")] = float(real.get("value"))
        elif integer is not None:
            values[p.get("name")] = int(integer.get("value"))
    return values


def load_ssp(
    path: str | Path, overrides: Mapping[str, str | Path] | None = None, workdir: str | Path | None = None
):
    """A :class:`lorentz_fmu.scenario.Scenario` from an SSP package (FMUs extracted to workdir).

    ``overrides`` maps component names to .ssv files whose parameters replace the bound ones.
    """
    from .scenario import Scenario, ScenarioError

    path = Path(path)
    workdir = Path(workdir or tempfile.mkdtemp(prefix="lorentz_fmu_ssp_"))
    try:
        z = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        raise ScenarioError(f"cannot read SSP package {path}: {exc}") from None
    with z:
        ssd = ET.fromstring(z.read("SystemStructure.ssd"))
        system = ssd.find(_q(SSD, "System"))
        units, parameters = {}, {}
        for comp in system.find(_q(SSD, "Elements")).findall(_q(SSD, "Component")):
            name, source = comp.get("name"), comp.get("source")
            units[name] = Path(z.extract(source, workdir))
            parameters[name] = {}
            for b in comp.iter(_q(SSD, "ParameterBinding")):
                if b.get("source"):
                    parameters[name].update(read_parameter_set(z.read(b.get("source"))))
        connections = [
            Connection(
                f"{c.get('startElement')}.{c.get('startConnector')}",
                f"{c.get('endElement')}.{c.get('endConnector')}",
            )
            for c in system.find(_q(SSD, "Connections")).findall(_q(SSD, "Connection"))
        ]
        exp = ssd.find(_q(SSD, "DefaultExperiment"))
        step_el = ssd.find(f".//{_q(OSP, 'FixedStepAlgorithm')}")
    for name, ssv in (overrides or {}).items():
        if name not in units:
            raise ScenarioError(
                f"--ssv {name}={ssv}: no component {name!r} in {path} (components: {', '.join(units)})"
            )
        parameters[name].update(read_parameter_set(Path(ssv).read_bytes()))
    frame = "equatorial" if any(c.source.endswith(".MX") for c in connections) else "body"
    return Scenario(
        units=units,
        parameters=parameters,
        connections=connections,
        start=float(exp.get("startTime", 0.0)) if exp is not None else 0.0,
        stop=float(exp.get("stopTime", DEFAULT_STOP)) if exp is not None else DEFAULT_STOP,
        step=float(step_el.get("baseStepSize")) if step_el is not None else DEFAULT_STEP,
        frame=frame,
        source=path,
    )
