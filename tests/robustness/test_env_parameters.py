"""EnvironmentTorques.fmu refuses every bad parameter with one line naming it, its value and
its valid range, and survives a long series of refused instances (each in one child process:
a refusal is pythonfmu's fmi2Fatal, whose over-release would crash the process if mishandled)."""

import json
import math
import subprocess
import sys
import textwrap

import pytest
from lorentz_fmu.fmi import environment_torques as et


def past(bound: float, open_: bool, integer: bool, side: int) -> float | int:
    """The first invalid value beyond ``bound`` on ``side`` (the bound itself if it is open)."""
    if integer:
        return int(bound) + side
    return bound if open_ else bound + side * 1e-3 * max(1.0, abs(bound))


def bad_values() -> list[tuple[str, float | int, str]]:
    """(parameter, bad value, the text its message must hold) for every parameter: just past
    each bound, and NaN / infinity for each Real one."""
    cases = []
    for v in et.VARIABLES:
        if v.causality != "parameter":
            continue
        unit = f" {v.unit}" if v.unit and v.unit != "1" else ""
        integer = v.type != "Real"
        if v.min is not None:
            low = past(v.min, v.open_min, integer, -1)
            cases.append((v.name, low, f"parameter {v.name} = {low!r}{unit}"))
        if v.max is not None:
            high = past(v.max, v.open_max, integer, +1)
            cases.append((v.name, high, f"parameter {v.name} = {high!r}{unit}"))
        if not integer:
            bad = math.inf if v.name in ("raan", "cp_x", "Iy") else math.nan
            cases.append((v.name, bad, f"parameter {v.name} = {bad!r}{unit} is not finite"))
    return cases


CHILD = """
import json, math, sys
from fmpy.fmi1 import FMICallException
from lorentz_fmu.cosim.instance import FmuInstance

path, cases = sys.argv[1], json.loads(sys.argv[2])
out = []
for values in cases:
    # "nan", "inf" travel as text
    values = {k: float(v) if isinstance(v, str) else v for k, v in values.items()}
    with FmuInstance(path, "environment") as u:
        try:
            u.initialize(0.0, values=values)
            out.append("accepted")
        except FMICallException as exc:
            out.append([m.message for m in u.messages if m.status == 3])
print(json.dumps(out))
"""

# Parameters each in range but wrong together: LorentzTorque's checks (sky_errors), shared.
COMBINED = [
    ({"a": 7.0e6, "e": 0.2}, ["perigee", "a = 7000000.0 m", "e = 0.2", "6378137 m"]),
    ({"field_model": 2, "jd0": 2400000.5}, ["jd0", "2400000.5"]),
]


@pytest.fixture(scope="module")
def refusals(fmu_dir) -> list:
    """The logged errors of one child process that initializes one instance per case: every
    bad single parameter, then the COMBINED cases (about 50 refused instances in a row)."""
    cases = [{n: v} for n, v, _ in bad_values()] + [values for values, _ in COMBINED]
    wire = [
        {k: str(v) if isinstance(v, float) and not math.isfinite(v) else v for k, v in c.items()}
        for c in cases
    ]
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            textwrap.dedent(CHILD),
            str(fmu_dir / "EnvironmentTorques.fmu"),
            json.dumps(wire),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_every_bad_parameter_is_refused_with_a_message_naming_it(refusals):
    cases = bad_values()
    assert len(cases) > 40  # every parameter, both sides of each range
    for (name, value, text), result in zip(cases, refusals, strict=False):
        assert result != "accepted", (name, value)
        (message,) = result  # exactly one line, for the one bad parameter
        assert text in message and "valid:" in message, (name, value, message)
        assert message.startswith("fmi2ExitInitializationMode: parameter "), message


def test_combined_orbit_and_epoch_checks_are_lorentz_torques(refusals):
    for (values, texts), result in zip(COMBINED, refusals[-len(COMBINED) :], strict=True):
        assert result != "accepted", values
        (message,) = result
        assert all(t in message for t in texts), message
