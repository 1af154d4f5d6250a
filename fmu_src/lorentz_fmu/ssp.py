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
from .fmi.variables import Var, base_unit
from .scenario import Scenario, ScenarioError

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
    name: str, variables: list[Var], values: Mapping[str, float | int | bool] | None = None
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
        if v.type == "Boolean":
            ET.SubElement(p, _q(SSV, "Boolean"), value="true" if value else "false")
        elif v.type == "Integer":
            ET.SubElement(p, _q(SSV, "Integer"), value=str(int(value)))
        else:
            ET.SubElement(p, _q(SSV, "Real"), value=_num(float(value)), unit=v.unit)
            used.add(v.unit)
    units = ET.SubElement(root, _q(SSV, "Units"))
    for unit in sorted(used):
        u = ET.SubElement(units, _q(SSC, "Unit"), name=unit)
        ET.SubElement(u, _q(SSC, "BaseUnit"), base_unit(unit))  # the day with factor="86400"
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
        ET.SubElement(u, _q(SSC, "BaseUnit"), base_unit(unit))  # the day with factor="86400"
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
    parameters: Mapping[str, Mapping[str, float | int | bool]] | None = None,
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


def _xml(data: bytes | str, origin: str, root_tag: str) -> ET.Element:
    """The root element of an SSP document, checked to be ``root_tag`` (with its namespace)."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise ScenarioError(f"{origin}: not well-formed XML: {exc}") from None
    if root.tag != root_tag:
        ns, _, tag = root_tag[1:].partition("}")
        raise ScenarioError(f"{origin}: the root element is {root.tag!r}, not {tag} in the namespace {ns}")
    return root


# xs:boolean's four spellings (SSP 1.0 types ssv:Boolean's value as xs:boolean)
XS_BOOLEAN = {"true": True, "1": True, "false": False, "0": False}
_SSV_KINDS = ("Real", "Integer", "Boolean")


def read_parameter_set(data: bytes | str, origin: str = "parameter set") -> dict[str, float | int | bool]:
    """name -> value of an ssv:ParameterSet (Real, Integer and Boolean parameters); ``origin``
    names the document in messages. Anything else (no SSV namespace, another type, a value that
    is not of its type: a Boolean is true, false, 1 or 0) is a :class:`ScenarioError`."""
    root = _xml(data, origin, _q(SSV, "ParameterSet"))
    values: dict[str, float | int | bool] = {}
    for p in root.iter(_q(SSV, "Parameter")):
        name = p.get("name")
        if not name:
            raise ScenarioError(f"{origin}: a Parameter without a name")
        if name in values:
            raise ScenarioError(f"{origin}: parameter {name!r} is given twice")
        kinds = [child for child in p if child.tag.startswith(f"{{{SSV}}}")]
        if len(kinds) != 1 or kinds[0].tag not in [_q(SSV, k) for k in _SSV_KINDS]:
            found = ", ".join(c.tag.rpartition("}")[2] for c in kinds) or "nothing"
            raise ScenarioError(
                f"{origin}: parameter {name!r} holds {found}; "
                "the units take one Real, Integer or Boolean value"
            )
        kind = kinds[0].tag.rpartition("}")[2]
        text = kinds[0].get("value")
        if text is None:
            raise ScenarioError(f"{origin}: parameter {name!r}: the {kind} element has no value attribute")
        if kind == "Boolean":
            if text.strip() not in XS_BOOLEAN:
                raise ScenarioError(
                    f"{origin}: parameter {name!r} = {text!r} is not a Boolean value (true, false, 1 or 0)"
                )
            values[name] = XS_BOOLEAN[text.strip()]
            continue
        try:
            values[name] = float(text) if kind == "Real" else int(text)
        except ValueError:
            raise ScenarioError(f"{origin}: parameter {name!r} = {text!r} is not an {kind} value") from None
    return values


def _checked(values: dict[str, float | int | bool], fmu: Path, origin: str) -> dict[str, float | int | bool]:
    """The values of a parameter set, each checked to be a parameter of that type in the FMU."""
    from fmpy import read_model_description

    try:
        variables = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
    except Exception as exc:  # fmpy raises several kinds for a damaged FMU
        raise ScenarioError(f"{origin}: cannot read the modelDescription of {fmu.name}: {exc}") from None
    for name, value in values.items():
        v = variables.get(name)
        if v is None or v.causality != "parameter":
            raise ScenarioError(f"{origin}: {fmu.name} has no parameter {name!r}")
        kind = "Boolean" if isinstance(value, bool) else "Integer" if isinstance(value, int) else "Real"
        if v.type != kind:
            raise ScenarioError(f"{origin}: parameter {name!r} is {v.type} in {fmu.name}, given as {kind}")
    return values


def _member(z: zipfile.ZipFile, path: Path, name: str | None, what: str) -> bytes:
    if not name:
        raise ScenarioError(f"{path}: {what} names no file")
    try:
        return z.read(name)
    except KeyError:
        raise ScenarioError(f"{path}: {what} {name!r} is not in the package") from None
    except (OSError, zipfile.BadZipFile, EOFError) as exc:  # a damaged member
        raise ScenarioError(f"{path}: cannot read {name!r}: {exc}") from None


def _seconds(path: Path, el: ET.Element | None, key: str, what: str, default: float) -> float:
    text = el.get(key) if el is not None else None
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise ScenarioError(f"{path}: SystemStructure.ssd {what} {key} = {text!r} is not a number") from None


def load_ssp(
    path: str | Path, overrides: Mapping[str, str | Path] | None = None, workdir: str | Path | None = None
) -> Scenario:
    """A :class:`lorentz_fmu.scenario.Scenario` from an SSP package (FMUs extracted to workdir;
    without one, to a temporary folder that lives as long as the scenario).

    ``overrides`` maps component names to .ssv files whose parameters replace the bound ones.
    """
    keep = None
    if workdir is None:  # removed when the scenario goes (weakref.finalize), or at exit
        keep = tempfile.TemporaryDirectory(prefix="lorentz_fmu_ssp_")
    try:
        sc = _read_ssp(Path(path), overrides or {}, Path(workdir if keep is None else keep.name))
    except BaseException:
        if keep is not None:
            keep.cleanup()
        raise
    sc.resources = keep
    return sc


def _read_ssp(path: Path, overrides: Mapping[str, str | Path], workdir: Path) -> Scenario:
    try:
        z = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        raise ScenarioError(f"cannot read SSP package {path}: {exc}") from None
    with z:
        ssd = _xml(
            _member(z, path, "SystemStructure.ssd", "the system structure"),
            f"{path}: SystemStructure.ssd",
            _q(SSD, "SystemStructureDescription"),
        )
        system = ssd.find(_q(SSD, "System"))
        elements = system.find(_q(SSD, "Elements")) if system is not None else None
        if elements is None:
            raise ScenarioError(f"{path}: SystemStructure.ssd has no System with Elements")
        units, parameters = {}, {}
        for comp in elements.findall(_q(SSD, "Component")):
            name, source = comp.get("name"), comp.get("source")
            if not name or name in units:
                raise ScenarioError(f"{path}: a Component without a name, or a name used twice ({name!r})")
            _member(z, path, source, f"component {name!r} source")
            try:
                units[name] = Path(z.extract(source, workdir))
            except (OSError, zipfile.BadZipFile, EOFError) as exc:
                raise ScenarioError(f"{path}: cannot extract {source!r}: {exc}") from None
            parameters[name] = {}
            for b in comp.iter(_q(SSD, "ParameterBinding")):
                if b.get("source"):
                    data = _member(z, path, b.get("source"), f"the parameter binding of {name!r}")
                    origin = f"{path}: {b.get('source')}"
                    parameters[name].update(_checked(read_parameter_set(data, origin), units[name], origin))
        if not units:
            raise ScenarioError(f"{path}: SystemStructure.ssd has no Component")
        connections = []
        links = system.find(_q(SSD, "Connections"))
        for c in links.findall(_q(SSD, "Connection")) if links is not None else []:
            ends = [c.get(k) for k in ("startElement", "startConnector", "endElement", "endConnector")]
            if not all(ends):
                raise ScenarioError(f"{path}: SystemStructure.ssd has a Connection without {ends}")
            connections.append(Connection(f"{ends[0]}.{ends[1]}", f"{ends[2]}.{ends[3]}"))
        exp = ssd.find(_q(SSD, "DefaultExperiment"))
        step_el = ssd.find(f".//{_q(OSP, 'FixedStepAlgorithm')}")
    for name, ssv in overrides.items():
        if name not in units:
            raise ScenarioError(
                f"--ssv {name}={ssv}: no component {name!r} in {path} (components: {', '.join(units)})"
            )
        try:
            data = Path(ssv).read_bytes()
        except OSError as exc:
            raise ScenarioError(f"--ssv {name}={ssv}: cannot read {ssv}: {exc.strerror}") from None
        parameters[name].update(_checked(read_parameter_set(data, str(ssv)), units[name], str(ssv)))
    frame = "equatorial" if any(c.source.endswith(".MX") for c in connections) else "body"
    return Scenario(
        units=units,
        parameters=parameters,
        connections=connections,
        start=_seconds(path, exp, "startTime", "DefaultExperiment", 0.0),
        stop=_seconds(path, exp, "stopTime", "DefaultExperiment", DEFAULT_STOP),
        step=_seconds(path, step_el, "baseStepSize", "FixedStepAlgorithm", DEFAULT_STEP),
        frame=frame,
        source=path,
        keys={
            "start": "DefaultExperiment startTime",
            "stop": "DefaultExperiment stopTime",
            "step": "FixedStepAlgorithm baseStepSize",
        },
    )
