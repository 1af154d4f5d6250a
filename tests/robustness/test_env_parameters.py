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
for name, value in cases:
    value = float(value) if isinstance(value, str) else value  # "nan", "inf" travel as text
    with FmuInstance(path, "environment") as u:
        try:
            u.initialize(0.0, values={name: value})
            out.append([name, "accepted"])
        except FMICallException as exc:
            out.append([name, exc.status, [m.message for m in u.messages if m.status == 3]])
print(json.dumps(out))
"""


def run_cases(fmu, cases):
    wire = [[n, str(v) if isinstance(v, float) and not math.isfinite(v) else v] for n, v in cases]
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(CHILD), str(fmu), json.dumps(wire)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_every_bad_parameter_is_refused_with_a_message_naming_it(fmu_dir):
    cases = bad_values()
    assert len(cases) > 40  # every parameter, both sides of each range
    results = run_cases(fmu_dir / "EnvironmentTorques.fmu", [(n, v) for n, v, _ in cases])
    for (name, value, text), result in zip(cases, results, strict=True):
        assert result[0] == name and result[1] != "accepted", (name, value)
        (message,) = result[2]  # exactly one line, for the one bad parameter
        assert text in message and "valid:" in message, (name, value, message)
        assert message.startswith("fmi2ExitInitializationMode: parameter "), message


@pytest.mark.parametrize(
    ("values", "texts"),
    [
        ({"a": 7.0e6, "e": 0.2}, ["perigee", "a = 7000000.0 m", "e = 0.2", "6378137 m"]),
        ({"field_model": 2, "jd0": 2400000.5}, ["jd0", "2400000.5"]),
    ],
)
def test_combined_orbit_and_epoch_checks_are_lorentz_torques(fmu_dir, values, texts):
    code = f"""
from fmpy.fmi1 import FMICallException
from lorentz_fmu.cosim.instance import FmuInstance
with FmuInstance({str(fmu_dir / "EnvironmentTorques.fmu")!r}, "environment") as u:
    try:
        u.initialize(0.0, values={values!r})
    except FMICallException:
        print("\\n".join(m.message for m in u.messages if m.status == 3))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1 and all(t in lines[0] for t in texts), lines
