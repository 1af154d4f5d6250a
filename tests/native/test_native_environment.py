"""The native EnvironmentTorques against the pythonfmu one (the reference implementation): every
output for seeded random parameter sets over the valid ranges (all three field models, both orbit
models, the switches) and random inputs; the same messages and statuses for bad parameters, bad
inputs, non-finite results and dates outside IGRF-14; the modelDescription, fmpy's validator, its
own sources; FMU states; the native engine with the three units (torque, environment, attitude)."""

import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from c_hosting import compile_c
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from lorentz_fmu import api
from lorentz_fmu.cosim import STATE_OUTPUTS, Connection, coupling, simulate
from lorentz_fmu.cosim.engines.native import is_native_fmu, simulate_native
from lorentz_fmu.cosim.instance import DISCARD, ERROR, OK, WARNING, FmuInstance
from lorentz_fmu.fmi import environment_torques as et
from lorentz_fmu.native_build import UNITS
from lorentz_fmu.physics import igrf
from lorentz_fmu.physics.environment_unit import SWITCHES
from test_native_agreement import assert_agree, random_torque_inputs, random_torque_parameters, run_torque
from test_native_interface import variables_xml

HERE = Path(__file__).resolve().parent
OUTPUTS = [v.name for v in et.VARIABLES if v.causality == "output"]
PARAMS = {v.name: v for v in et.VARIABLES if v.causality == "parameter"}
JD_FIRST, JD_LAST = igrf.load_coefficients().jds[0], igrf.load_coefficients().jds[-1]  # d, 1900 and 2030
# Both builds run the same operations in the same order on IEEE doubles (measured: bit for bit).
# They may differ where libm and CPython's math round differently, and on Python 3.12+, whose
# sum() of the five torques is compensated.
AGREEMENT_REL_TOL = 1e-12  # 1, of each output's largest magnitude over the run
COUPLED_REL_TOL = 1e-12  # 1, of each recorded column's largest magnitude
LIBCOSIM_REL_TOL = 1e-10  # 1, of each column's largest magnitude: same algorithm, round-off only


def switch_value(name: str, on: bool):
    """A switch's value as its table declares it (Boolean, or Integer 0/1 before wip-bool)."""
    return bool(on) if PARAMS[name].type == "Boolean" else int(on)


def random_environment_parameters(rng: np.random.Generator, field_model: int, orbit_model: int) -> dict:
    shared = random_torque_parameters(rng, 1)
    p = {n: shared[n] for n in PARAMS if n in shared}
    p["a"] = 6378137.0 + 10 ** rng.uniform(5.23, 7.56)  # m, 170 km to GEO, log-uniform: many LEO bands
    p["e"] = rng.uniform(0.0, min(0.3, 1.0 - 6.45e6 / p["a"]))
    p["jd0"] = rng.uniform(JD_FIRST, JD_LAST - 1.0)  # d, a day before IGRF-14's end: room for the run
    p.update(field_model=field_model, nmax=int(rng.integers(1, 14)), orbit_model=orbit_model)
    p.update(zip(("Ix", "Iy", "Iz"), map(float, rng.uniform(0.5, 50.0, 3)), strict=True))
    p.update(zip(("m_res_x", "m_res_y", "m_res_z"), map(float, rng.normal(scale=0.5, size=3)), strict=True))
    p["k_eddy"] = float(10 ** rng.uniform(2, 5))
    p["CD"], p["CR"] = float(rng.uniform(0.0, 4.0)), float(rng.uniform(0.0, 2.0))
    p.update(zip(("cp_x", "cp_y", "cp_z"), map(float, rng.uniform(-0.3, 0.3, 3)), strict=True))
    p.update({s: switch_value(s, rng.uniform() < 0.8) for s in SWITCHES})
    assert not et.parameter_errors({**{n: v.start for n, v in PARAMS.items()}, **p}), p
    return p


@pytest.mark.parametrize(("field_model", "orbit_model"), [(1, 1), (2, 2), (3, 1)])
def test_environment_unit_matches_python_for_random_parameters_and_inputs(
    field_model, orbit_model, native_environment, environment_fmu
):
    rng = np.random.default_rng(1300 + 10 * field_model + orbit_model)
    lit = []
    for _ in range(3):
        params = random_environment_parameters(rng, field_model, orbit_model)
        times = np.concatenate([[0.0], np.cumsum(rng.uniform(1.0, 7200.0, size=8))])
        inputs = [random_torque_inputs(rng) for _ in range(len(times) - 1)]
        native = run_torque(native_environment, params, inputs, times, OUTPUTS)
        python = run_torque(environment_fmu, params, inputs, times, OUTPUTS)
        assert_agree(native, python, OUTPUTS)
        lit += list(python[:, OUTPUTS.index("illumination")])
    assert {0.0, 1.0} <= set(lit)  # the shadow and the Sun's side both compared


# --- messages and statuses --------------------------------------------------------------------

BAD = [
    {"e": 1.0},
    {"a": 6.0e6, "CR": 2.5},
    {"a": 7.0e6, "e": 0.5},
    {"Ix": 0.0, "k_eddy": -1.0, "cp_z": math.nan, "CD": -math.inf},
    {"field_model": 2, "jd0": JD_LAST + 1.0},
    {"nmax": 14, "orbit_model": 0},
]


def test_bad_parameters_give_the_python_units_messages(native_environment, environment_fmu):
    defaults = {n: v.start for n, v in PARAMS.items()}
    for bad in BAD:
        got = {}
        for build, fmu in (("native", native_environment), ("python", environment_fmu)):
            with FmuInstance(fmu, "u") as u:
                with pytest.raises(FMICallException) as exc:
                    u.initialize(0.0, values=bad)
                # pythonfmu's wrapper turns the refusal (an exception) into fmi2Fatal
                assert exc.value.status == ERROR if build == "native" else exc.value.status >= ERROR
                got[build] = [m.message for m in u.problems() if m.status == ERROR]
        assert got["native"] == et.parameter_errors({**defaults, **bad}), bad
        assert all(any(m.endswith(n) for m in got["python"]) for n in got["native"]), got


def problems(u: FmuInstance) -> list[tuple[int, str]]:
    """(status, message) of what a unit logged, without the pythonfmu guard's call prefix and
    its record of the Python exception."""
    out = []
    for m in u.problems():
        text = m.message.removeprefix("fmi2ExitInitializationMode: ")
        if m.status >= WARNING and "py exception" not in text:
            out.append((m.status, text))
    return out


def scripted_session(fmu) -> list:
    """Statuses, outputs and messages of a session of bad inputs, results and dates."""
    log = []
    with FmuInstance(fmu, "u") as u:
        u.initialize(0.0, values={"k_eddy": 1e308})
        u.set({"q1": 0.01, "wz": 3.0})  # |q| off 1 by 5e-5: one Warning, normalized
        log.append(u.get(OUTPUTS))
        log.append(u.do_step(0.0, 10.0))
        u.set({"q4": math.nan})
        log.append(u.get(["MX", "rho"]))  # the last valid torque, the new time's density
        log.append(u.do_step(10.0, 10.0))
        u.set({"q4": 1.0, "wx": -math.inf})
        log.append(u.do_step(10.0, 10.0))
        u.set({"wx": 1e200})  # k_eddy |B|^2 w overflows
        log.append(u.do_step(10.0, 10.0))
        u.set({"wx": 0.1})
        log.append(u.do_step(10.0, 10.0))
        log.append(u.get(OUTPUTS))
        log.append(problems(u))
    jd0 = JD_LAST - 25.0 / 86400.0  # 25 s before IGRF-14's end
    with FmuInstance(fmu, "u") as u:
        with pytest.raises(FMICallException):
            u.initialize(0.0, stop_time=30.0, values={"jd0": jd0, "field_model": 2})
        log.append(problems(u))
    with FmuInstance(fmu, "u") as u:
        u.initialize(0.0, values={"jd0": jd0, "field_model": 2})
        log += [u.do_step(0.0, 20.0), u.do_step(20.0, 10.0), u.get(OUTPUTS), u.do_step(20.0, 5.0)]
        log.append(problems(u))
    with FmuInstance(fmu, "u") as u:  # an orbit beyond double precision at the start time
        with pytest.raises(FMICallException):
            u.initialize(1e200, values={"mu": 1e300})
        log.append(problems(u))
    return log


def test_bad_inputs_results_and_dates_give_the_python_units_statuses_and_messages(
    native_environment, environment_fmu
):
    native, python = scripted_session(native_environment), scripted_session(environment_fmu)
    assert native == python
    statuses = [x for x in native if isinstance(x, int)]
    assert statuses == [OK, DISCARD, DISCARD, DISCARD, OK, OK, DISCARD, OK]
    texts = [
        m
        for entry in native
        if isinstance(entry, list) and entry and isinstance(entry[0], tuple)
        for _, m in entry
    ]
    for part in (
        "input quaternion norm",
        "has norm nan",
        "(wx, wy, wz) = (-inf",
        "non-finite torque",
        "jd0 + stopTime",
        "jd0 + t (t = 30.0 s)",
        "non-finite rho",
    ):
        assert any(part in m for m in texts), part


# --- the FMU itself -------------------------------------------------------------------------------


def test_variables_validator_and_sources(native_environment, environment_fmu):
    assert variables_xml(native_environment) == variables_xml(environment_fmu)
    assert validate_fmu(str(native_environment)) == []
    md = read_model_description(str(native_environment))
    assert not md.coSimulation.needsExecutionTool and md.coSimulation.modelIdentifier == "EnvironmentTorques"
    names = set(zipfile.ZipFile(native_environment).namelist())
    assert not any(n.endswith(".py") for n in names)  # no Python inside
    sources = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert {"environment.c", "environment_physics.c"} <= set(sources)
    # the listed sources are the ones the builder compiled the binary from (an importer on another
    # platform compiles them: the slow test_native_host case does it with fmpy and cmake), and
    # every header they include is there
    unit = next(u for u in UNITS if u.model_identifier == "EnvironmentTorques")
    assert list(sources) == list(unit.sources)
    with zipfile.ZipFile(native_environment) as z:
        for name in (n for n in z.namelist() if n.startswith("sources/") and n.endswith((".c", ".h"))):
            text = z.read(name).decode()
            included = re.findall(r'^#include "([^"]+)"', text, flags=re.MULTILINE)
            assert all(f"sources/{h}" in names for h in included), (name, included)


def test_states_roll_back_and_foreign_states_are_refused(native_environment, native_torque):
    outs = ["MX", "MeddyY", "rho", "sunX"]
    with FmuInstance(native_torque, "t") as other:
        other.initialize(0.0)
        foreign = other.slave.serializeFMUstate(other.slave.getFMUstate())
    with FmuInstance(native_environment, "e") as u:
        u.initialize(0.0, values={"field_model": 2, "orbit_model": 2, "jd0": 2461022.5})
        u.set({"wz": 3.0, "q1": 0.3, "q4": math.sqrt(0.91)})
        assert u.do_step(0.0, 60.0) == OK
        state = u.slave.getFMUstate()
        blob = u.slave.serializeFMUstate(state)
        assert u.do_step(60.0, 60.0) == OK
        first = u.get(outs)
        u.slave.setFMUstate(u.slave.deSerializeFMUstate(blob))
        assert u.get(outs) != first  # back at t = 60 s
        assert u.do_step(60.0, 60.0) == OK
        assert u.get(outs) == first
        with pytest.raises(FMICallException):
            u.slave.deSerializeFMUstate(foreign)
        assert "belongs to a LorentzTorque unit, not to EnvironmentTorques" in problems(u)[-1][1]
        u.slave.freeFMUstate(state)


@pytest.mark.parametrize("program", ["session", pytest.param("sky_session", marks=pytest.mark.slow)])
def test_valgrind_session_has_no_invalid_access_and_no_leak(program, native_environment, tmp_path):
    # session: good and bad calls, states; sky_session: IGRF-14's dates refused, the Discard past 2030
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed")
    md = read_model_description(str(native_environment))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    zipfile.ZipFile(native_environment).extractall(tmp_path / "x")
    lib = str(tmp_path / "x" / "binaries" / "linux64" / "EnvironmentTorques.so")
    exe = str(compile_c(HERE / f"{program}.c", tmp_path / program))
    cmd = [valgrind, "--error-exitcode=99", "--leak-check=full", exe, lib, md.guid]
    if program == "session":
        outputs = ",".join(str(vr[n]) for n in ("MggX", "MeddyY", "MX", "Mz", "rho", "sunX", "illumination"))
        cmd += ["60.0", "10", outputs, str(vr["wz"])]
    else:
        cmd += [str(vr[n]) for n in ("jd0", "field_model", "nmax", "orbit_model", "MmagX")] + [repr(JD_LAST)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    assert "All heap blocks were freed" in proc.stderr or "definitely lost: 0 bytes" in proc.stderr
    values = [float(x) for x in proc.stdout.strip().split(",")]
    assert all(math.isfinite(x) for x in values) and any(x != 0.0 for x in values)


def test_build_native_lists_the_unit(native_dir):
    assert "EnvironmentTorques" in [u.model_identifier for u in UNITS]
    assert (native_dir / "EnvironmentTorques.fmu").is_file()


# --- three units under the native engine ------------------------------------------------------------


def three_units() -> list[Connection]:
    """torque -> attitude.MX..MZ, environment -> attitude.MX2..MZ2, the attitude state -> both."""
    return coupling(environment="environment")


THREE_OUTPUTS = [f"attitude.{v}" for v in STATE_OUTPUTS] + [
    "torque.Mx",
    "environment.MX",
    "environment.MeddyZ",
]


@pytest.mark.parametrize("scheme", ["hold", "predictor-corrector"])
def test_native_engine_runs_torque_environment_attitude_bit_identically(
    scheme, native_torque, native_environment, native_attitude
):
    units = {"attitude": native_attitude, "torque": native_torque, "environment": native_environment}
    kw = dict(stop=60.0, step=0.1, outputs=THREE_OUTPUTS, parameters={"torque": {"Q": 1.0}}, scheme=scheme)
    python = simulate(units, three_units(), **kw)
    native = simulate_native(units, three_units(), **kw)
    assert python.shape == native.shape == (601,)
    assert python.tobytes() == native.tobytes()
    # the environment acted: its torque (mostly the eddy currents' damping, ~2e-5 N.m) changes
    # the spin beyond what the electric torque alone does
    alone = simulate_native(
        {"attitude": native_attitude, "torque": native_torque},
        coupling(),
        **{**kw, "outputs": THREE_OUTPUTS[:7]},
    )
    assert np.abs(native["environment.MX"]).max() > 1e-6  # N.m, the budget's size
    assert np.abs(native["attitude.wz"][-1] - alone["attitude.wz"][-1]) > 1e-7  # rad/s


SCENARIO = """
[simulation]
stop = 10.0
step = 0.1
outputs = [{outputs}]

[units.attitude]
fmu = "RigidBodyAttitude"

[units.torque]
fmu = "LorentzTorque"
parameters = {{ Q = 1.0, jd0 = "2026-12-13T00:00:00Z", field_model = 2 }}

[units.environment]
fmu = "EnvironmentTorques"
parameters = {{ jd0 = "2026-12-13T00:00:00Z", field_model = 2, aerodynamic = false }}
{connections}
"""


def test_a_three_unit_scenario_runs_natively_as_with_the_pythonfmu_units(tmp_path, fmu_dir, native_dir):
    # a scenario file through the API, as `lorentz-fmu simulate [--native]` runs it: the
    # pythonfmu units under the Python master, then the native ones under the native engine
    links = "".join(f'[[connections]]\nfrom = "{c.source}"\nto = "{c.target}"\n' for c in three_units())
    path = tmp_path / "three.toml"
    path.write_text(SCENARIO.format(outputs=", ".join(f'"{o}"' for o in THREE_OUTPUTS), connections=links))
    build = tmp_path / "build"
    shutil.copytree(fmu_dir, build)
    shutil.copytree(native_dir, build / "native")
    python = api.run_scenario(path, build_dir=build, engine="python")
    native = api.run_scenario(path, build_dir=build, native=True, engine="native")
    assert python.dtype.names == native.dtype.names and len(native) == 101
    a = np.column_stack([native[c] for c in native.dtype.names])
    b = np.column_stack([python[c] for c in python.dtype.names])
    rel = (np.abs(a - b).max(axis=0) / np.abs(b).max(axis=0)).max()
    print(f"largest relative difference {rel:.2e}")
    assert rel <= COUPLED_REL_TOL
    assert np.abs(native["environment.MX"]).max() > 1e-6  # N.m: the environment torque acted


def test_libcosim_runs_the_three_unit_package_with_native_units(native_dir, tmp_path):
    # ChargedSpacecraftEnvironment.ssp written from the native FMUs, in an engine no one here
    # wrote, against our Jacobi master holding its inputs as libcosim does
    pytest.importorskip("libcosimpy")
    from lorentz_fmu.cosim.engines.libcosim import simulate_libcosim
    from lorentz_fmu.ssp import load_ssp, write_ssp

    stop, step = 10.0, 0.1
    package = write_ssp(native_dir, tmp_path / "three.ssp", step=step, system="ChargedSpacecraftEnvironment")
    lc = simulate_libcosim(package, stop, step, THREE_OUTPUTS)
    sc = load_ssp(package, workdir=tmp_path / "x")
    assert sorted(sc.units) == ["attitude", "environment", "torque"]
    assert all(is_native_fmu(p) for p in sc.units.values())  # the package holds the native units
    ours = simulate(
        sc.units,
        sc.connections,
        stop=stop,
        step=step,
        parameters=sc.parameters,
        outputs=THREE_OUTPUTS,
        algorithm="jacobi",
        scheme="hold",
    )
    assert len(lc) == len(ours) == round(stop / step) + 1
    for c in THREE_OUTPUTS:
        scale = np.abs(ours[c]).max()
        assert scale > 0.0 and np.abs(lc[c] - ours[c]).max() <= LIBCOSIM_REL_TOL * scale, c
