"""Scenario files (TOML): the units as named instances, their parameters, the coupling,
the communication step, the stop time and the recorded outputs.

Everything is checked against the units' modelDescriptions before anything runs; a
problem raises :class:`ScenarioError` with one message that says what and where.
"""

from __future__ import annotations

import datetime as _dt
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from .cosim import ALGORITHMS, FRAMES, SCHEMES, Connection, check_result_size, coupling
from .fmi import MODEL_IDENTIFIERS as PYTHON_MODELS
from .physics.epoch import jd_from_iso

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

# ChargedSpacecraft (the pair in one unit, the torque inside the integrator) exists in the
# native build only; the other units in both.
NATIVE_ONLY = ("ChargedSpacecraft",)
MODEL_IDENTIFIERS = (*PYTHON_MODELS, *NATIVE_ONLY)
NATIVE_SUBDIR = "native"  # the native build's folder inside the build folder


class ScenarioError(ValueError):
    """A scenario that cannot run, with the reason."""


# Every key a scenario file may hold, by table: anything else is a typo (``stpo = 3.0`` would
# otherwise be ignored and the default stop run).
TOP_KEYS = ("simulation", "units", "connections")
SIMULATION_KEYS = ("start", "stop", "step", "frame", "algorithm", "scheme", "outputs")
UNIT_KEYS = ("fmu", "parameters")
CONNECTION_KEYS = ("from", "to")
# Where start, stop and step came from, for the messages: keys of a TOML scenario
TOML_KEYS = {"start": "simulation.start", "stop": "simulation.stop", "step": "simulation.step"}


@dataclass
class Scenario:
    """A coupled run, ready for :func:`lorentz_fmu.cosim.simulate`."""

    units: dict[str, Path]  # instance -> FMU file, in Gauss-Seidel order
    parameters: dict[str, dict[str, float | int | bool]]
    connections: list[Connection]
    start: float = 0.0
    stop: float = 10.0
    step: float = 0.1
    frame: str = "equatorial"
    algorithm: str = "gauss-seidel"
    scheme: str = "auto"
    outputs: list[str] = field(default_factory=list)
    source: Path | None = None
    keys: dict[str, str] = field(default_factory=lambda: dict(TOML_KEYS))  # start/stop/step -> origin
    resources: object = field(default=None, repr=False, compare=False)  # keeps the units' folder alive

    def run_kwargs(self) -> dict:
        """Keyword arguments for :func:`lorentz_fmu.cosim.simulate`."""
        return {
            "units": self.units,
            "connections": self.connections,
            "stop": self.stop,
            "step": self.step,
            "parameters": self.parameters,
            "outputs": self.outputs,
            "start": self.start,
            "algorithm": self.algorithm,
            "scheme": self.scheme,
        }


def _number(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where} = {value!r} must be a number")
    return float(value)


def _string(where: str, value) -> str:
    if not isinstance(value, str):
        raise ScenarioError(f"{where} = {value!r} must be a string")
    return value


def _table(where: str, value) -> dict:
    if not isinstance(value, dict):
        raise ScenarioError(f"{where} = {value!r} must be a table ([{where}] with keys)")
    return value


DATE_PARAMETERS = ("jd0",)  # Julian-date parameters [d]: a scenario may give an ISO 8601 date


def _date(where: str, value):
    """A date parameter's value: a number as it is, an ISO 8601 string (or a TOML date-time,
    UTC if it has no offset) as its Julian date [d]; ``where`` names the key in the message."""
    if isinstance(value, (_dt.datetime, _dt.date)):
        value = value.isoformat()
    elif isinstance(value, _dt.time):
        raise ScenarioError(
            f"{where} = {value.isoformat()} is a time of day; a date is needed, e.g. 2026-12-13T00:00:00Z"
        )
    if not isinstance(value, str):
        return value
    try:
        return jd_from_iso(value)
    except ValueError as exc:  # its message starts with "jd0: " and names the text
        raise ScenarioError(f"{where}: {str(exc).partition(': ')[2]}") from None


def _dates(where: str, params: dict) -> dict:
    """``params`` with its date parameters made Julian dates (:func:`_date`)."""
    return {k: _date(f"{where}.{k}", v) if k in DATE_PARAMETERS else v for k, v in params.items()}


def _known(where: str, table: dict, keys: tuple[str, ...]) -> None:
    for key in table:
        if key not in keys:
            raise ScenarioError(f"{where} has no key {key!r} (keys: {', '.join(keys)})")


def _read_toml(path: Path) -> dict:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: not a TOML scenario (byte {exc.start} is not UTF-8 text; "
            "an SSP package must be named *.ssp)"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None


def load(path: str | Path, build_dir: str | Path = "build") -> Scenario:
    """Read a TOML scenario. ``fmu = "LorentzTorque"`` names a unit built into build_dir (a
    native-only unit into build_dir/native); a value ending in .fmu is a file, relative to
    the scenario's folder."""
    path = Path(path)
    doc = _read_toml(path)
    _known(f"{path}: the scenario", doc, TOP_KEYS)
    sim = _table(f"{path}: simulation", doc.get("simulation", {}))
    _known(f"{path}: [simulation]", sim, SIMULATION_KEYS)
    units_doc = doc.get("units")
    if not isinstance(units_doc, dict) or not units_doc:
        raise ScenarioError(f"{path}: a [units.<name>] table per unit is required")
    units, parameters = {}, {}
    for name, spec in units_doc.items():
        if not isinstance(spec, dict) or "fmu" not in spec:
            raise ScenarioError(
                f'{path}: [units.{name}] needs fmu = "LorentzTorque", "RigidBodyAttitude" or a .fmu path'
            )
        _known(f"{path}: [units.{name}]", spec, UNIT_KEYS)
        fmu = _string(f"{path}: units.{name}.fmu", spec["fmu"])
        if not fmu.endswith(".fmu") and fmu not in MODEL_IDENTIFIERS:
            raise ScenarioError(
                f"{path}: [units.{name}] fmu = {fmu!r} is neither a unit this project builds "
                f"({', '.join(MODEL_IDENTIFIERS)}) nor a .fmu file"
            )
        if fmu.endswith(".fmu"):
            units[name] = path.parent / fmu
        elif fmu in NATIVE_ONLY:
            units[name] = Path(build_dir) / NATIVE_SUBDIR / f"{fmu}.fmu"
        else:
            units[name] = Path(build_dir) / f"{fmu}.fmu"
        where = f"{path}: units.{name}.parameters"
        parameters[name] = _dates(where, dict(_table(where, spec.get("parameters", {}))))
    frame = _string(f"{path}: simulation.frame", sim.get("frame", "equatorial"))
    if "connections" in doc:
        links = doc["connections"]
        if not isinstance(links, list) or not all(isinstance(c, dict) for c in links):
            raise ScenarioError(
                f"{path}: connections = {links!r} must be [[connections]] tables with from and to"
            )
        connections = []
        for i, c in enumerate(links):
            where = f"{path}: connections[{i}]"
            _known(where, c, CONNECTION_KEYS)
            ends = [_string(f"{where}.{key}", c.get(key)) for key in CONNECTION_KEYS]
            connections.append(Connection(*ends))
    else:
        kinds = {n: Path(p).stem for n, p in units.items()}
        torque = [n for n, k in kinds.items() if k == "LorentzTorque"]
        attitude = [n for n, k in kinds.items() if k == "RigidBodyAttitude"]
        if len(torque) != 1 or len(attitude) != 1:
            raise ScenarioError(
                f"{path}: without [[connections]], the scenario needs one LorentzTorque "
                "and one RigidBodyAttitude unit"
            )
        if frame not in FRAMES:
            raise ScenarioError(f"{path}: simulation.frame = {frame!r} must be one of {sorted(FRAMES)}")
        connections = coupling(frame, torque[0], attitude[0])
    outputs = sim.get("outputs", [])
    if not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs):
        raise ScenarioError(
            f'{path}: simulation.outputs = {outputs!r} must be a list of "unit.variable" strings'
        )
    return Scenario(
        units=units,
        parameters=parameters,
        connections=connections,
        start=_number(f"{path}: simulation.start", sim.get("start", 0.0)),
        stop=_number(f"{path}: simulation.stop", sim.get("stop", 10.0)),
        step=_number(f"{path}: simulation.step", sim.get("step", 0.1)),
        frame=frame,
        algorithm=_string(f"{path}: simulation.algorithm", sim.get("algorithm", "gauss-seidel")),
        scheme=_string(f"{path}: simulation.scheme", sim.get("scheme", "auto")),
        outputs=list(outputs),
        source=path,
    )


BOOLEAN_WORDS = {"true": True, "false": False}  # --set unit.flag=true|false (any case)


def parse_set(text: str) -> tuple[str, str, float | int | bool]:
    """'unit.name=value' -> (unit, name, number or bool); true and false (any case) are the
    Booleans; a date parameter (jd0) also takes an ISO 8601 date, e.g.
    torque.jd0=2026-12-13T00:00:00Z, as its Julian date [d]. Whether the type fits the
    parameter is checked by :func:`validate`."""
    target, sep, value = text.partition("=")
    unit, dot, name = target.strip().partition(".")
    if not sep or not dot or not unit or not name:
        raise ScenarioError(f"--set {text!r}: expected unit.name=value")
    if value.strip().lower() in BOOLEAN_WORDS:
        return unit, name, BOOLEAN_WORDS[value.strip().lower()]
    try:
        number: float | int = int(value) if value.strip().lstrip("+-").isdigit() else float(value)
    except ValueError:
        if name in DATE_PARAMETERS:  # not a number: it must be a date
            return unit, name, _date(f"--set {text!r}: {name}", value.strip())
        raise ScenarioError(f"--set {text!r}: {value!r} is not a number, true or false") from None
    return unit, name, number


def apply_overrides(
    sc: Scenario, stop: float | None = None, step: float | None = None, sets: list[str] | None = None
) -> Scenario:
    """The command line's --stop, --step and --set, on top of the file."""
    if stop is not None:
        sc.stop, sc.keys["stop"] = stop, "--stop"
    if step is not None:
        sc.step, sc.keys["step"] = step, "--step"
    for text in sets or []:
        unit, name, value = parse_set(text)
        if unit not in sc.units:
            raise ScenarioError(f"--set {text!r}: unknown unit {unit!r} (units: {', '.join(sc.units)})")
        sc.parameters[unit][name] = value
    return sc


def validate(sc: Scenario) -> None:
    """Check the scenario against the units' modelDescriptions (the FMUs must exist)."""
    where = f"{sc.source}: " if sc.source else ""
    keys = {**TOML_KEYS, **sc.keys}
    if not math.isfinite(sc.start):
        raise ScenarioError(f"{where}{keys['start']}: start = {sc.start!r} s must be finite")
    if not (math.isfinite(sc.step) and sc.step > 0):
        raise ScenarioError(f"{where}{keys['step']}: step = {sc.step!r} s must be positive and finite")
    if not (math.isfinite(sc.stop) and sc.stop > sc.start):
        raise ScenarioError(
            f"{where}{keys['stop']}: stop = {sc.stop!r} s must be after start = {sc.start!r} s and finite"
        )
    if sc.start + sc.step == sc.start:
        raise ScenarioError(
            f"{where}{keys['step']}: step = {sc.step!r} s is below the resolution of the time "
            f"near start = {sc.start!r} s"
        )
    try:
        check_result_size(sc.start, sc.stop, sc.step, len(sc.outputs))
    except ValueError as exc:
        raise ScenarioError(f"{where}{keys['stop']} and {keys['step']}: {exc}") from None
    for ref in sc.outputs:
        if sc.outputs.count(ref) > 1:
            raise ScenarioError(f"{where}output {ref!r} is listed twice")
    if sc.scheme not in (*SCHEMES, "auto"):
        raise ScenarioError(f"{where}simulation.scheme = {sc.scheme!r} must be one of {[*SCHEMES, 'auto']}")
    if sc.algorithm not in ALGORITHMS:
        raise ScenarioError(
            f"{where}simulation.algorithm = {sc.algorithm!r} must be one of {list(ALGORITHMS)}"
        )
    variables = {}
    for name, fmu in sc.units.items():
        if not Path(fmu).is_file():
            raise ScenarioError(f"{where}unit {name!r}: no FMU at {fmu} (run `lorentz-fmu build`)")
        variables[name] = {v.name: v for v in read_model_description(str(fmu)).modelVariables}

    def lookup(ref: str, what: str):
        unit, dot, var = ref.partition(".")
        if not dot or unit not in variables:
            raise ScenarioError(
                f"{where}{what} {ref!r}: unknown unit {unit!r} (units: {', '.join(variables)})"
            )
        if var not in variables[unit]:
            raise ScenarioError(f"{where}{what} {ref!r}: unit {unit!r} has no variable {var!r}")
        return variables[unit][var]

    for unit, values in sc.parameters.items():
        for name, value in values.items():
            v = lookup(f"{unit}.{name}", "parameter")
            if v.causality != "parameter":
                raise ScenarioError(f"{where}{unit}.{name} is an {v.causality}, not a parameter")
            if v.type == "Boolean" and not isinstance(value, bool):
                # strict: 0/1 or "yes" in a scenario is more likely a mix-up than a Boolean
                raise ScenarioError(f"{where}{unit}.{name} = {value!r} must be true or false (a Boolean)")
            if v.type == "Integer" and (isinstance(value, bool) or not isinstance(value, int)):
                raise ScenarioError(f"{where}{unit}.{name} = {value!r} must be an integer")
            if v.type == "Real" and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise ScenarioError(f"{where}{unit}.{name} = {value!r} must be a number")
            if v.type == "Real" and not math.isfinite(value):
                raise ScenarioError(f"{where}{unit}.{name} = {value!r} must be finite")
    for c in sc.connections:
        lookup(c.source, "connection source")
        lookup(c.target, "connection target")
    for ref in sc.outputs:
        if lookup(ref, "output").type != "Real":
            raise ScenarioError(f"{where}output {ref!r} must be a Real variable")
