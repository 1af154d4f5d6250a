"""Declarative FMU variable tables: one list per unit drives both the pythonfmu
registration (and so the value references, in list order) and the completed
modelDescription (units, ranges, descriptions, dependencies).

Standard library only (besides pythonfmu, which every pythonfmu FMU bundles).
"""

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

DEG_PER_RAD = 180.0 / math.pi

# unit name -> exponents of the SI base units (FMI 2.0 BaseUnit, kg m s A K mol cd rad)
BASE_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "d": {"s": 1},  # the day, 86400 s (UNIT_FACTORS): Julian dates
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m3/s2": {"m": 3, "s": -2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "C": {"s": 1, "A": 1},
    "T": {"kg": 1, "s": -2, "A": -1},
    "T.m3": {"kg": 1, "m": 3, "s": -2, "A": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s": {"kg": 1, "m": 2, "s": -1},
    "N.m/s": {"kg": 1, "m": 2, "s": -3},
    "N.m/C": {"kg": 1, "m": 2, "s": -3, "A": -1},  # torque per coulomb (charge control)
    "J": {"kg": 1, "m": 2, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "kg/m3": {"kg": 1, "m": -3},
    "A.m2": {"A": 1, "m": 2},
    "N.m.s/T2": {"kg": -1, "m": 2, "s": 3, "A": 2},  # (kg m2 s-1) / (kg2 s-4 A-2)
}
# unit name -> BaseUnit factor, for units that are not coherent SI: value in SI = factor * value
# (FMI 2.0 BaseUnit; offset 0). Every other unit has factor 1.
UNIT_FACTORS: dict[str, float] = {"d": 86400.0}


def base_unit(name: str) -> dict[str, str]:
    """The BaseUnit attributes of unit ``name`` (FMI 2.0 and SSP 1.0 alike): the exponents, and
    the factor where it is not 1 (%.17g: the day's is written "86400")."""
    attrs = {k: str(e) for k, e in BASE_UNITS[name].items()}
    if name in UNIT_FACTORS:
        attrs["factor"] = f"{UNIT_FACTORS[name]:.17g}"
    return attrs


# unit name -> (display unit, factor) with display value = factor * value (FMI 2.0 DisplayUnit)
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "rad": ("deg", DEG_PER_RAD),
    "rad/s": ("deg/s", DEG_PER_RAD),
}


@dataclass(frozen=True)
class Var:
    """One FMU variable. ``depends`` names the inputs an output depends on at
    communication points; ``init_depends`` the inputs and parameters it depends on in
    Initialization Mode (FMI 2.0 ModelStructure, Outputs and InitialUnknowns)."""

    name: str
    causality: str  # "parameter", "input", "output" or "local"
    unit: str  # a key of BASE_UNITS; "" for Integer and Boolean variables
    description: str
    start: float | int | bool | None = None
    type: str = "Real"  # "Real", "Integer" or "Boolean"
    min: float | None = None
    max: float | None = None
    display_unit: str | None = None
    depends: tuple[str, ...] = ()
    init_depends: tuple[str, ...] = ()
    open_min: bool = False  # min itself is invalid (the XML's min is inclusive by definition)
    open_max: bool = False  # max itself is invalid

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise ValueError(f"variable {self.name}: type {self.type!r} is not one of {TYPES}")


TYPES = ("Real", "Integer", "Boolean")  # the FMI types the tables, both builds and the host serve


def param(name: str, unit: str, start: float, description: str, **kw) -> Var:
    """A fixed Real parameter; angles [rad] are displayed in deg."""
    if unit in DISPLAY_UNITS and "display_unit" not in kw:
        kw["display_unit"] = DISPLAY_UNITS[unit][0]
    return Var(name, "parameter", unit, description, start, **kw)


def flag(name: str, start: bool, description: str, causality: str = "parameter", **kw) -> Var:
    """A Boolean variable (a fixed parameter by default): no unit, no range."""
    if type(start) is not bool:
        raise TypeError(f"flag {name}: start = {start!r} must be True or False")
    return Var(name, causality, "", description, start, type="Boolean", **kw)


def inp(name: str, unit: str, start: float, description: str) -> Var:
    """A continuous Real input."""
    return Var(name, "input", unit, description, start)


def out(name: str, unit: str, description: str, depends: Iterable[str], init_depends: Iterable[str]) -> Var:
    """A continuous Real output (initial = calculated)."""
    disp = DISPLAY_UNITS[unit][0] if unit == "rad" else None
    return Var(
        name,
        "output",
        unit,
        description,
        display_unit=disp,
        depends=tuple(depends),
        init_depends=tuple(init_depends),
    )


def register(
    slave,
    variables: list[Var],
    getter: Callable[[str], Callable],
    setter: Callable[[str], Callable],
) -> None:
    """Register ``variables`` with a pythonfmu slave in list order (value reference = index).

    ``getter(name)`` and ``setter(name)`` return the accessors for one variable.
    """
    from pythonfmu import Boolean, Integer, Real
    from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Variability

    kinds = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
    for v in variables:
        kind = kinds[v.type]  # KeyError: a table names a type this project does not support
        if v.causality == "local":
            sv = kind(
                v.name,
                causality=Fmi2Causality.local,
                variability=Fmi2Variability.discrete,
                initial=Fmi2Initial.calculated,
                description=v.description,
                getter=getter(v.name),
            )
        elif v.causality == "output":
            sv = kind(
                v.name,
                causality=Fmi2Causality.output,
                variability=Fmi2Variability.continuous if v.type == "Real" else Fmi2Variability.discrete,
                initial=Fmi2Initial.calculated,
                description=v.description,
                getter=getter(v.name),
            )
        else:
            is_param = v.causality == "parameter"
            sv = kind(
                v.name,
                causality=Fmi2Causality.parameter if is_param else Fmi2Causality.input,
                variability=(
                    Fmi2Variability.fixed
                    if is_param
                    else Fmi2Variability.continuous
                    if v.type == "Real"
                    else Fmi2Variability.discrete
                ),
                description=v.description,
                getter=getter(v.name),
                setter=setter(v.name),
            )
        slave.register_variable(sv)


def range_text(v: Var) -> str:
    """The valid range of a variable as a person reads it, e.g. '0 <= e < 1'."""
    if v.type == "Boolean":
        return f"{v.name} true or false"
    lo = "" if v.min is None else f"{v.min:.10g} {'<' if v.open_min else '<='} "
    hi = "" if v.max is None else f" {'<' if v.open_max else '<='} {v.max:.10g}"
    return f"{lo}{v.name}{hi}" if (lo or hi) else f"{v.name} finite"


def check_range(v: Var, value: float) -> str | None:
    """None if ``value`` is finite and within [min, max]; else one line naming the
    parameter, its value (with unit) and the valid range. A Boolean must be a bool."""
    if v.type == "Boolean":
        return (
            None
            if type(value) is bool
            else f"parameter {v.name} = {value!r} is not a Boolean (valid: {range_text(v)})"
        )
    unit = f" {v.unit}" if v.unit and v.unit != "1" else ""
    if not math.isfinite(value):
        return f"parameter {v.name} = {value!r}{unit} is not finite (valid: {range_text(v)}{unit})"
    below = v.min is not None and (value <= v.min if v.open_min else value < v.min)
    above = v.max is not None and (value >= v.max if v.open_max else value > v.max)
    if below or above:
        return f"parameter {v.name} = {value!r}{unit} is out of range (valid: {range_text(v)}{unit})"
    return None
