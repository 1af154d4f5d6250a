"""Numbers with units in scenario files and on the command line: ``inc = "25 deg"``,
``a = "7128.137 km"``, ``wz_0 = "34 rpm"``, ``output_interval = "10 min"``.

A value is a number and a unit name, with or without a space between them. The units a
variable accepts are its declared unit (what its modelDescription says, SI), the display
units its modelDescription declares for that unit (``deg`` for ``rad``, ``deg/s`` for
``rad/s``) and the few extra units of :data:`EXTRA_UNITS` (``km``, ``min``, ``h``, ``d``,
``rpm``). A plain number is in the declared unit, as before.

Host side only: the FMUs never import it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

# declared unit -> {unit: factor}, value in that unit = factor * value in the declared unit
# (the FMI 2.0 DisplayUnit convention, offset 0); beside what a modelDescription declares.
EXTRA_UNITS: dict[str, dict[str, float]] = {
    "m": {"km": 1e-3},
    "s": {"min": 1.0 / 60.0, "h": 1.0 / 3600.0, "d": 1.0 / 86400.0},
    "rad/s": {"rpm": 60.0 / (2.0 * math.pi)},
}
# the units of an output interval [s]; "steps" counts communication steps
INTERVAL_UNITS = ("s", *EXTRA_UNITS["s"], "steps")

_QUANTITY = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d.+-][^\s]*)?\s*")


def split_quantity(text: str) -> tuple[float, str] | None:
    """(number, unit) of "25 deg" or "25deg" ("" for a bare number); None if ``text`` is
    not a number optionally followed by a unit."""
    m = _QUANTITY.fullmatch(text)
    if m is None:
        return None
    return float(m.group(1)), m.group(2) or ""


def accepted_units(
    unit: str, display_units: Mapping[str, tuple[float, float]] | None = None
) -> dict[str, tuple[float, float]]:
    """unit -> (factor, offset) of every unit a variable declared in ``unit`` accepts:
    ``unit`` itself, then its ``display_units`` (from the modelDescription: name ->
    (factor, offset), display value = factor * value + offset), then :data:`EXTRA_UNITS`."""
    accepted = {unit: (1.0, 0.0)} if unit else {}
    accepted.update(display_units or {})
    for name, factor in EXTRA_UNITS.get(unit, {}).items():
        accepted.setdefault(name, (factor, 0.0))
    return accepted


def to_declared(
    where: str, value: str, unit: str, display_units: Mapping[str, tuple[float, float]] | None = None
) -> float:
    """[the declared ``unit``] The value of ``value`` ("25 deg") in ``unit``; ValueError
    naming ``where``, the value and the accepted units otherwise."""
    accepted = accepted_units(unit, display_units)
    allowed = ", ".join(accepted)
    parsed = split_quantity(value)
    if parsed is None:
        with_unit = f" (or a number and a unit: {allowed})" if allowed else ""
        raise ValueError(f"{where} = {value!r} must be a number{with_unit}")
    number, name = parsed
    if not name:
        return number
    if name not in accepted:
        declared = f"declared in {unit}; " if unit else ""
        raise ValueError(
            f"{where} = {value!r}: {name!r} is not a unit of this variable "
            f"({declared}units: {allowed or 'none, a plain number'})"
        )
    factor, offset = accepted[name]
    return (number - offset) / factor


def display_units(model_description) -> dict[str, dict[str, tuple[float, float]]]:
    """unit -> {display unit: (factor, offset)} of an fmpy ModelDescription's UnitDefinitions."""
    return {
        u.name: {d.name: (float(d.factor), float(d.offset)) for d in u.displayUnits}
        for u in model_description.unitDefinitions
    }


def parse_interval(where: str, value: object) -> tuple[float, str]:
    """(amount, "s") or (count, "steps") of an output interval: a number [s], "60 s", "10 min",
    "1 h", "1 d" or "100 steps" (a whole number); ValueError naming ``where`` otherwise."""
    allowed = f"a number of seconds or a number with one of {', '.join(INTERVAL_UNITS)}"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"{where} = {value!r} must be {allowed}")
    if isinstance(value, str):
        parsed = split_quantity(value)
        if parsed is None or parsed[1] not in ("", *INTERVAL_UNITS, "step"):
            raise ValueError(f"{where} = {value!r} must be {allowed}, e.g. '60 s' or '100 steps'")
        number, name = parsed
    else:
        number, name = float(value), ""
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f"{where} = {value!r} must be positive and finite")
    if name in ("steps", "step"):
        if number != int(number):
            raise ValueError(f"{where} = {value!r}: a number of steps must be whole")
        return number, "steps"
    factor = 1.0 if name in ("", "s") else EXTRA_UNITS["s"][name]
    return number / factor, "s"
