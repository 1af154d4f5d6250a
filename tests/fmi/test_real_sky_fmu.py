"""Issue 12 in the LorentzTorque unit (through fmpy): the epoch jd0, IGRF-14 (field_model 2),
the epoch's centred dipole (3), J2's secular drift (orbit_model 2); the report's models (1)
unchanged bit for bit; bad dates refused with the reason; the scenario files' ISO dates.

The references are the physics layer's functions called directly (tested against ppigrf and
a numerical J2 integration in tests/physics/test_sky_*.py), or the report's pipeline rebuilt
here from its primitives.
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from lorentz_fmu import scenario
from lorentz_fmu.cosim.instance import DISCARD, FATAL, OK, FmuInstance
from lorentz_fmu.physics import epoch, igrf, reference
from lorentz_fmu.physics.attitude import dcm
from lorentz_fmu.physics.field import dipole_axis, dipole_field, eta_m_at
from lorentz_fmu.physics.orbit import Elements, propagate
from lorentz_fmu.physics.orbit_j2 import mean_elements, propagate_j2
from lorentz_fmu.physics.torque import report_torque
from lorentz_fmu.physics.vec import matvec, tmatvec
from lorentz_fmu.verification.monolithic import simulate_monolithic, torque_function

ROOT = Path(__file__).resolve().parents[2]
JD0 = epoch.jd_from_iso("2026-12-13T00:00:00Z")  # d
INPUTS = ["q1", "q2", "q3", "q4", "wx", "wy", "wz"]
POSITION = ["X", "Y", "Z"]
VELOCITY = ["VX", "VY", "VZ"]
FIELD_N = ["BX", "BY", "BZ"]
TORQUE_B = ["Mx", "My", "Mz"]
FIELD_TOL = 1e-6 * igrf.NANOTESLA  # T: the unit calls the same functions; only plumbing may differ
EL = Elements(
    reference.A, reference.E, reference.INC, reference.RAAN, reference.ARGP, reference.F0, reference.MU_EARTH
)
Q_UNIT = (0.1, -0.3, 0.2, math.sqrt(1 - 0.14))  # 1, a tilted attitude, unit norm
W_B = (0.02, -0.01, 3.0)  # rad/s


def run(fmu, values, times, stop=None):
    """{output: [value at each t]} after stepping the unit from 0 through ``times`` [s]."""
    with FmuInstance(fmu, "torque") as u:
        u.initialize(0.0, stop, values=values)
        u.set(dict(zip(INPUTS, [*Q_UNIT, *W_B], strict=True)))
        names = [v.name for v in u.model_description.modelVariables if v.causality == "output"]
        rows, t = [], 0.0
        for tk in times:
            if tk > t:
                assert u.do_step(t, tk - t) == OK
                t = tk
            rows.append(dict(zip(names, u.get(names), strict=True)))
        assert not u.problems(), u.problems()
    return rows


TIMES = (0.0, 700.0, 2345.0, 5989.0)  # s


@pytest.mark.parametrize("nmax", [13, 4])
def test_igrf_field_of_the_unit_is_igrf_at_its_orbit_positions(torque_fmu, nmax):
    rows = run(torque_fmu, {"jd0": JD0, "field_model": 2, "nmax": nmax, "Q": 1.0}, TIMES)
    D_B0 = igrf.dipole_parameters(JD0)[0]  # T.m3: the report torque's D under IGRF (docs/sky.md)
    for t, row in zip(TIMES, rows, strict=True):
        r_N = tuple(row[n] for n in POSITION)
        B_N = igrf.field_N(r_N, JD0, t, nmax)
        assert max(abs(row[n] - b) for n, b in zip(FIELD_N, B_N, strict=True)) < FIELD_TOL, t
        assert row["B"] == pytest.approx(math.hypot(*B_N), abs=FIELD_TOL)
        A = dcm(Q_UNIT)
        assert (
            max(abs(row[n] - b) for n, b in zip(["Bx", "By", "Bz"], matvec(A, B_N), strict=True)) < FIELD_TOL
        )
        M = report_torque(
            A, W_B, B_N, row["r"], 1.0, reference.D_SHELL, reference.H_SHELL, D_B0, reference.OMEGA_EARTH
        )
        scale = max(map(abs, M))
        assert max(abs(row[n] - m) for n, m in zip(TORQUE_B, M, strict=True)) < 1e-12 * scale
    # and the field is not the report's dipole: IGRF differs by percent to tens of percent
    dipole = run(torque_fmu, {}, TIMES)
    assert max(abs(a["B"] - b["B"]) / b["B"] for a, b in zip(rows, dipole, strict=True)) > 0.02


def test_epoch_dipole_is_igrf_degree_one(torque_fmu):
    rows = run(torque_fmu, {"jd0": JD0, "field_model": 3}, TIMES)
    B0, beta_m, eta_m0 = igrf.dipole_parameters(JD0)
    for t, row in zip(TIMES, rows, strict=True):
        r_N = tuple(row[n] for n in POSITION)
        r = math.hypot(*r_N)
        k_m = dipole_axis(beta_m, eta_m_at(eta_m0, reference.OMEGA_EARTH, t))
        expected = dipole_field(tuple(x / r for x in r_N), r, k_m, B0)
        assert max(abs(row[n] - b) for n, b in zip(FIELD_N, expected, strict=True)) < FIELD_TOL, t
        # IGRF to degree 1 at jd0 + t: the same dipole, but with its coefficients moving over
        # the 100 minutes (secular variation, < 0.03 % of B0 a year) and Earth turning at the
        # GMST rate (1e-12 rad/s from omega_earth): 0.01 nT covers both.
        degree_1 = igrf.field_N(r_N, JD0, t, 1)
        assert max(abs(row[n] - b) for n, b in zip(FIELD_N, degree_1, strict=True)) < 0.01 * igrf.NANOTESLA


def report_pipeline(t: float, p: dict) -> dict[str, float]:
    """Today's outputs, rebuilt from the report's primitives: Kepler, the tilted dipole of
    B0, beta_m, eta_m0, the report torque (50)-(52)."""
    st = propagate(EL, t)
    B_N = dipole_field(
        st.i_o, st.r, dipole_axis(p["beta_m"], eta_m_at(p["eta_m0"], p["omega_earth"], t)), p["B0"]
    )
    A = dcm(Q_UNIT)
    M_B = report_torque(A, W_B, B_N, st.r, p["Q"], p["d"], p["h"], p["B0"], p["omega_earth"])
    out = dict(zip(TORQUE_B, M_B, strict=True)) | dict(zip(["MX", "MY", "MZ"], tmatvec(A, M_B), strict=True))
    out |= dict(zip(FIELD_N, B_N, strict=True)) | dict(zip(POSITION, st.r_N, strict=True))
    return out | dict(zip(VELOCITY, st.v_N, strict=True)) | {"r": st.r, "f": st.f}


@pytest.mark.parametrize("sky", [{}, {"jd0": JD0, "nmax": 3, "field_model": 1, "orbit_model": 1}])
def test_report_models_are_bit_identical_to_todays_outputs(torque_fmu, sky):
    # With field_model 1 and orbit_model 1, jd0 and nmax change nothing, to the last bit.
    p = {**reference.TORQUE.__dict__, "Q": 1.0}
    rows = run(torque_fmu, {"Q": 1.0, **sky}, TIMES)
    for t, row in zip(TIMES, rows, strict=True):
        expected = report_pipeline(t, p)
        assert {n: row[n] for n in expected} == expected, t


def test_j2_orbit_is_the_secular_drift_of_the_mean_elements(torque_fmu):
    times = (0.0, 3000.0, 86400.0)
    rows = run(torque_fmu, {"orbit_model": 2}, times)
    kepler = run(torque_fmu, {}, times)
    mean = mean_elements(EL)  # the unit's elements are osculating at t = 0
    for t, row in zip(times, rows, strict=True):
        st = propagate_j2(mean, t)
        assert [row[n] for n in POSITION] == pytest.approx(st.r_N, abs=1e-6)  # m
        assert [row[n] for n in VELOCITY] == pytest.approx(st.v_N, abs=1e-9)  # m/s
    # over a day J2 moves the satellite by hundreds of km from the Kepler ellipse (docs/sky.md)
    gap = math.dist([rows[-1][n] for n in POSITION], [kepler[-1][n] for n in POSITION])
    assert gap > 100e3


def refusal(fmu, values, stop=None) -> str:
    with FmuInstance(fmu, "torque") as u:
        with pytest.raises(FMICallException) as exc:
            u.initialize(0.0, stop, values=values)
        assert exc.value.status == FATAL  # pythonfmu's only non-OK status for a failing call
        errors = [m.message for m in u.messages if m.status == 3]
    assert len(errors) == 1, errors
    return errors[0]


@pytest.mark.parametrize(
    ("values", "stop", "texts"),
    [
        (
            {"field_model": 2, "jd0": 2470000.5},
            None,
            ["jd0: 2470000.5 (2050-07-13", "1900-01-01 to 2030-01-01"],
        ),
        (
            {"field_model": 3, "jd0": 2400000.5},
            None,
            ["jd0: 2400000.5 (1858-11-17", "1900-01-01 to 2030-01-01"],
        ),
        ({"field_model": 2, "jd0": math.nan}, None, ["jd0 = nan d is not finite"]),
        ({"field_model": 4}, None, ["field_model = 4 is out of range", "1 <= field_model <= 3"]),
        ({"nmax": 14}, None, ["nmax = 14 is out of range", "1 <= nmax <= 13"]),
        ({"orbit_model": 0}, None, ["orbit_model = 0 is out of range", "1 <= orbit_model <= 2"]),
        # 2029-12-31T12:00Z plus a day's stopTime ends past IGRF-14's years
        (
            {"field_model": 2, "jd0": 2462502.0},
            86400.0,
            ["stopTime = 86400.0 s", "2030-01-01T12:00", "to 2030-01-01"],
        ),
    ],
)
def test_bad_dates_and_models_are_refused_naming_the_parameter(torque_fmu, values, stop, texts):
    message = refusal(torque_fmu, values, stop)
    assert message.startswith("fmi2ExitInitializationMode: ")
    for text in texts:
        assert text in message, message


def test_the_report_dipole_needs_no_date(torque_fmu):
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(0.0, 1e9, values={"jd0": 0.0, "field_model": 1, "orbit_model": 2})
        assert u.do_step(0.0, 10.0) == OK


def test_a_step_beyond_igrf_years_is_discarded_with_the_reason(torque_fmu):
    jd0 = epoch.jd_from_iso("2029-12-31T23:00:00Z")
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(0.0, values={"jd0": jd0, "field_model": 2})  # no stopTime given
        assert u.do_step(0.0, 1800.0) == OK
        before = u.get(["BX", "X"])
        assert u.do_step(1800.0, 3600.0) == DISCARD
        (msg,) = [m.message for m in u.messages if m.status == DISCARD]
        assert "t = 5400.0 s" in msg and "2030-01-01T00:30" in msg and "to 2030-01-01" in msg, msg
        assert u.get(["BX", "X"]) == before  # the state is that of the step's start
        assert u.do_step(1800.0, 1800.0) == OK  # up to the last instant of the model


def test_model_description_declares_the_day_and_the_ranges(torque_fmu):
    md = read_model_description(str(torque_fmu))
    (day,) = [u for u in md.unitDefinitions if u.name == "d"]
    assert day.baseUnit.s == 1 and float(day.baseUnit.factor) == 86400.0
    by_name = {v.name: v for v in md.modelVariables}
    assert by_name["jd0"].unit == "d" and float(by_name["jd0"].start) == 2451545.0
    for name, lo, hi, start in [("field_model", 1, 3, 1), ("nmax", 1, 13, 13), ("orbit_model", 1, 2, 1)]:
        v = by_name[name]
        assert (v.type, v.causality, v.variability) == ("Integer", "parameter", "fixed")
        assert (int(v.min), int(v.max), int(v.start)) == (lo, hi, start)
    # appended: the earlier value references are today's (the last of them, r, was 45)
    assert by_name["r"].valueReference == 45
    assert [by_name[n].valueReference for n in ("jd0", "field_model", "nmax", "orbit_model")] == [
        46,
        47,
        48,
        49,
    ]
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns}
    assert {"jd0", "field_model", "nmax", "orbit_model"} <= deps["BX"] and "orbit_model" in deps["X"]


def test_monolithic_reference_takes_the_new_parameters():
    params = {"jd0": JD0, "field_model": 2, "orbit_model": 2, "Q": 1.0}
    torque = torque_function(params)
    st = propagate_j2(mean_elements(EL), 600.0)
    B_N = igrf.field_N(st.r_N, JD0, 600.0, 13)
    D_B0 = igrf.dipole_parameters(JD0)[0]
    A = dcm(Q_UNIT)
    expected = report_torque(
        A, W_B, B_N, st.r, 1.0, reference.D_SHELL, reference.H_SHELL, D_B0, reference.OMEGA_EARTH
    )
    assert torque(600.0, Q_UNIT, W_B) == pytest.approx(expected, rel=1e-12)
    res = simulate_monolithic(np.linspace(0.0, 20.0, 3), params)
    assert np.isfinite(res["attitude.wz"]).all()
    with pytest.raises(ValueError, match=r"jd0: 2470000.5 .*1900-01-01 to 2030-01-01"):
        torque_function({"field_model": 2, "jd0": 2470000.5})


# --- scenario files and --set ------------------------------------------------------------
SCENARIO = ROOT / "examples" / "reference_spinner.toml"


def scenario_with(tmp_path, jd0_line: str) -> Path:
    text = SCENARIO.read_text().replace(
        "torque_model = 1 ", f"{jd0_line}\nfield_model = 2\ntorque_model = 1 "
    )
    path = tmp_path / "sky.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "line",
    [
        'jd0 = "2026-12-13T00:00:00Z"',
        'jd0 = "2026-12-13"',
        "jd0 = 2026-12-13T01:00:00+01:00",
        "jd0 = 2461387.5",
    ],
)
def test_scenario_takes_an_iso_date_for_jd0(tmp_path, line):
    sc = scenario.load(scenario_with(tmp_path, line))
    assert sc.parameters["torque"]["jd0"] == 2461387.5  # d: Vallado's JD of 2026-12-13 00:00 UTC


def test_set_takes_an_iso_date_for_jd0():
    assert scenario.parse_set("torque.jd0=2026-12-13T00:00:00Z") == ("torque", "jd0", 2461387.5)
    assert scenario.parse_set("torque.jd0=2461387.5") == ("torque", "jd0", 2461387.5)


def cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "lorentz_fmu.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize(
    ("line", "args", "texts"),
    [
        (
            'jd0 = "2026-13-01"',
            [],
            ["sky.toml: units.torque.parameters.jd0: '2026-13-01' is not an ISO 8601"],
        ),
        ('jd0 = "tomorrow"', [], ["units.torque.parameters.jd0: 'tomorrow'"]),
        (
            "jd0 = 2461387.5",
            ["--set", "torque.jd0=2026-12-32"],
            ["--set 'torque.jd0=2026-12-32': jd0: '2026-12-32'"],
        ),
    ],
)
def test_a_bad_date_is_one_message_and_exit_2(fmu_dir, tmp_path, line, args, texts):
    path = scenario_with(tmp_path, line)
    proc = cli("simulate", path, *args, "--stop", 1, "--out", tmp_path / "r.csv", "--build-dir", fmu_dir)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    (error,) = [ln for ln in proc.stderr.splitlines() if ln.startswith("lorentz-fmu simulate: error:")]
    for text in texts:
        assert text in error, error
    assert not (tmp_path / "r.csv").exists()


def test_cli_runs_igrf_from_an_iso_date(fmu_dir, tmp_path):
    path = scenario_with(tmp_path, "jd0 = 2451545.0")
    out = tmp_path / "r.csv"
    proc = cli(
        "simulate", path, "--set", "torque.jd0=2026-12-13T00:00:00Z", "--stop", 2, "--step", 1, "--out", out,
        "--build-dir", fmu_dir,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    # |B| at t = 0 is IGRF's at the orbit's first position at that date (the unit, not the CLI, is
    # checked against IGRF above; here: the date reached the unit)
    st = propagate(EL, 0.0)
    assert data["torqueB"][0] == pytest.approx(math.hypot(*igrf.field_N(st.r_N, JD0, 0.0)), abs=FIELD_TOL)


PROBE = """
import sys
from lorentz_fmu.cosim import FmuInstance
fmu = sys.argv[1]
with FmuInstance(fmu, "first") as u:  # the package is imported from this folder, then it goes
    u.initialize(0.0)
with FmuInstance(fmu, "second") as u:
    u.initialize(0.0, values={"jd0": 2461387.5, "field_model": 2})
    print("B =", u.get(["B"])[0])
"""


def test_igrf_works_after_the_first_instance_folder_is_gone(torque_fmu):
    # pythonfmu imports the bundled package once per process, from the first instance's
    # unzipped folder; FmuInstance removes it at close. The coefficients must not be read from
    # there later (they were: FileNotFoundError, fmi2Fatal). A child process: a fresh import.
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, str(torque_fmu)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    B = float(proc.stdout.split("B =")[1])
    assert 15e-6 < B < 60e-6  # T: a geomagnetic field at 750 km
