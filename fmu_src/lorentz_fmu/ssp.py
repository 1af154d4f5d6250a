"""The coupled systems as SSP 1.0 packages (System Structure and Parameterization, Modelica
Association, 2019): ``ChargedSpacecraft.ssp`` (torque and attitude) and
``ChargedSpacecraftEnvironment.ssp`` (torque, environment and attitude).

Layout: ``SystemStructure.ssd`` at the root; the FMUs and the parameter sets (.ssv) under
``resources/``, bound to the components (component-level ParameterBindings, the form the
standard defines for a component's own parameters and the one libcosim applies); the default
experiment carries the Open Simulation Platform's fixed-step annotation, which libcosim reads.

ChargedSpacecraft binds one set per component. ChargedSpacecraftEnvironment binds one set,
``resources/parameters.ssv``, to all three: each value is written once, and every unit takes
the parameters it has (the orbit, epoch, field and drum go to torque and environment, the
inertia to environment and attitude), so the units cannot disagree about the shared ones.
libcosim applies only a component's first binding, so the shared values cannot be a second
set beside per-component ones; it warns about the names a unit does not have and ignores them,
as the standard allows.
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from .cosim import Connection, coupling
from .fmi import SSP_SYSTEMS, environment_torques, lorentz_torque, rigid_body_attitude
from .fmi.variables import Var, base_unit
from .scenario import Scenario, ScenarioError

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
for _prefix, _uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP)):
    ET.register_namespace(_prefix, _uri)


@dataclass(frozen=True)
class System:
    """One coupled system: its components (instance -> (FMU model identifier, variable table),
    in Gauss-Seidel order) and whether one parameter set binds them all."""

    name: str
    description: str
    components: dict[str, tuple[str, list[Var]]]
    shared_parameters: bool = False

    def connections(self, frame: str) -> list[Connection]:
        env = "environment" if "environment" in self.components else None
        return coupling(frame, environment=env)


SYSTEMS = {
    s.name: s
    for s in (
        System(
            "ChargedSpacecraft",
            "A charged spin-stabilised satellite: electric torque and rigid-body attitude",
            {
                "attitude": ("RigidBodyAttitude", rigid_body_attitude.VARIABLES),
                "torque": ("LorentzTorque", lorentz_torque.VARIABLES),
            },
        ),
        System(
            "ChargedSpacecraftEnvironment",
            "A charged spin-stabilised satellite: electric and environment torques (gravity "
            "gradient, residual dipole, eddy currents, aerodynamic, solar pressure) on the rigid body",
            {
                "attitude": ("RigidBodyAttitude", rigid_body_attitude.VARIABLES),
                "torque": ("LorentzTorque", lorentz_torque.VARIABLES),
                "environment": ("EnvironmentTorques", environment_torques.VARIABLES),
            },
            shared_parameters=True,
        ),
    )
}
# fmi/ names the packages for build.py, which does not import this module (it imports numpy)
assert {n: tuple(m for m, _ in s.components.values()) for n, s in SYSTEMS.items()} == SSP_SYSTEMS
SYSTEM = "ChargedSpacecraft"
COMPONENTS = SYSTEMS[SYSTEM].components
SHARED_SET = "resources/parameters.ssv"  # the one set of a system with shared parameters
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
    connections: list[Connection],
    step: float = DEFAULT_STEP,
    stop: float = DEFAULT_STOP,
    system: str = SYSTEM,
) -> ET.Element:
    """The SystemStructure.ssd element tree."""
    sys_ = SYSTEMS[system]
    root = ET.Element(_q(SSD, "SystemStructureDescription"), version="1.0", name=sys_.name)
    system_el = ET.SubElement(root, _q(SSD, "System"), name=sys_.name, description=sys_.description)
    elements = ET.SubElement(system_el, _q(SSD, "Elements"))
    for name, (model, variables) in sys_.components.items():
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
        source = SHARED_SET if sys_.shared_parameters else f"resources/{name}.ssv"
        ET.SubElement(bindings, _q(SSD, "ParameterBinding"), source=source)
    conns = ET.SubElement(system_el, _q(SSD, "Connections"))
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
            for _, vs in sys_.components.values()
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


def shared_values(
    system: System, parameters: Mapping[str, Mapping[str, float | int | bool]] | None = None
) -> tuple[list[Var], dict[str, float | int | bool]]:
    """The one parameter set of a system with shared parameters: every component's parameters,
    each name once (in component order), and the values of ``parameters[component]``.
    ValueError if two components disagree about a shared parameter's default or value."""
    variables: dict[str, Var] = {}
    values: dict[str, float | int | bool] = {}
    given: dict[str, str] = {}  # parameter -> the component whose value was taken
    for _, table in system.components.values():
        for v in table:
            if v.causality != "parameter":
                continue
            seen = variables.setdefault(v.name, v)
            if (seen.start, seen.unit, seen.type) != (v.start, v.unit, v.type):
                raise ValueError(f"{system.name}: parameter {v.name} differs between the units that share it")
    for name, vals in (parameters or {}).items():
        if name not in system.components:
            raise ValueError(
                f"parameters given for unknown component {name!r} (components: {list(system.components)})"
            )
        own = {v.name for v in system.components[name][1] if v.causality == "parameter"}
        for k, x in vals.items():
            if k not in own:
                raise ValueError(f"component {name!r} has no parameter {k!r}")
            if k in values and values[k] != x:
                raise ValueError(
                    f"parameter {k} is shared: {given[k]} gives {values[k]!r}, {name} gives {x!r} "
                    "(one parameter set binds one value to every unit)"
                )
            values[k], given[k] = x, name
    return list(variables.values()), values


def write_ssp(
    fmu_dir: str | Path,
    out: str | Path,
    frame: str = "equatorial",
    step: float = DEFAULT_STEP,
    stop: float = DEFAULT_STOP,
    parameters: Mapping[str, Mapping[str, float | int | bool]] | None = None,
    system: str = SYSTEM,
) -> Path:
    """Write the SSP package of ``system`` (a key of SYSTEMS) from the FMUs in fmu_dir; returns
    its path. The parameter sets hold the reference scenario, with ``parameters[component]``
    values replacing it (in a system with shared parameters, a shared one for every unit)."""
    fmu_dir, out = Path(fmu_dir), Path(out)
    if system not in SYSTEMS:
        raise ValueError(f"system = {system!r} is not one of {sorted(SYSTEMS)}")
    sys_ = SYSTEMS[system]
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"step = {step!r} s must be positive")
    shared = shared_values(sys_, parameters) if sys_.shared_parameters else None
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        ssd = system_structure(sys_.connections(frame), step, stop, system)
        z.writestr("SystemStructure.ssd", xml_bytes(ssd))
        for name, (model, variables) in sys_.components.items():
            z.write(fmu_dir / f"{model}.fmu", f"resources/{model}.fmu")
            if shared is None:
                values = (parameters or {}).get(name, {})
                z.writestr(
                    f"resources/{name}.ssv", xml_bytes(parameter_set(f"{name} parameters", variables, values))
                )
        if shared is not None:
            z.writestr(SHARED_SET, xml_bytes(parameter_set(f"{system} parameters", *shared)))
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


def _parameter_types(fmu: Path, origin: str) -> dict[str, str]:
    """name -> type ("Real", "Integer", ...) of the FMU's parameters."""
    from fmpy import read_model_description

    try:
        variables = read_model_description(str(fmu)).modelVariables
    except Exception as exc:  # fmpy raises several kinds for a damaged FMU
        raise ScenarioError(f"{origin}: cannot read the modelDescription of {fmu.name}: {exc}") from None
    return {v.name: v.type for v in variables if v.causality == "parameter"}


def _checked(values: dict[str, float | int | bool], fmu: Path, origin: str) -> dict[str, float | int | bool]:
    """The values of a parameter set, each checked to be a parameter of that type in the FMU."""
    return _checked_shared(values, {"": fmu}, origin)[""]


def _checked_shared(
    values: dict[str, float | int | bool], fmus: Mapping[str, Path], origin: str
) -> dict[str, dict[str, float | int | bool]]:
    """component -> the values of a parameter set bound to several components that are its
    parameters. Each value must be a parameter of that type in at least one of them."""
    types = {name: _parameter_types(fmu, origin) for name, fmu in fmus.items()}
    kind_of = {bool: "Boolean", int: "Integer", float: "Real"}
    out: dict[str, dict[str, float | int | bool]] = {name: {} for name in fmus}
    for key, value in values.items():
        kind = kind_of[type(value)]
        having = [name for name in fmus if key in types[name]]
        if not having:
            names = ", ".join(fmu.name for fmu in fmus.values())
            raise ScenarioError(
                f"{origin}: {names} {'has' if len(fmus) == 1 else 'have'} no parameter {key!r}"
            )
        for name in having:
            if types[name][key] != kind:
                raise ScenarioError(
                    f"{origin}: parameter {key!r} is {types[name][key]} in {fmus[name].name}, given as {kind}"
                )
            out[name][key] = value
    return out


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
        bound: dict[str, list[str]] = {}  # parameter set -> the components bound to it, in order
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
                if set_file := b.get("source"):
                    bound.setdefault(set_file, []).append(name)
        if not units:
            raise ScenarioError(f"{path}: SystemStructure.ssd has no Component")
        shared: dict[str, tuple[str, ...]] = {}  # component -> those bound to its set with it
        for source, names in bound.items():  # a set bound to several components: each takes its own
            if len(names) > 1:
                shared.update({n: tuple(names) for n in names})
            data = _member(z, path, source, f"the parameter binding of {names[0]!r}")
            origin = f"{path}: {source}"
            split = _checked_shared(read_parameter_set(data, origin), {n: units[n] for n in names}, origin)
            for n, values in split.items():
                parameters[n].update(values)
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
        values = _checked(read_parameter_set(data, str(ssv)), units[name], str(ssv))
        parameters[name].update(values)
        for other in shared.get(name, ()):  # one value per parameter in a shared set
            parameters[other].update({k: v for k, v in values.items() if k in parameters[other]})
    # the frame of the electric torque: which attitude port it feeds (the environment's is MX2..)
    frame = "equatorial" if any(c.target.endswith(".MX") for c in connections) else "body"
    return Scenario(
        units=units,
        parameters=parameters,
        connections=connections,
        start=_seconds(path, exp, "startTime", "DefaultExperiment", 0.0),
        stop=_seconds(path, exp, "stopTime", "DefaultExperiment", DEFAULT_STOP),
        step=_seconds(path, step_el, "baseStepSize", "FixedStepAlgorithm", DEFAULT_STEP),
        frame=frame,
        source=path,
        shared=shared,
        keys={
            "start": "DefaultExperiment startTime",
            "stop": "DefaultExperiment stopTime",
            "step": "FixedStepAlgorithm baseStepSize",
        },
    )
