"""The native units under the real sky (issue 12): jd0, field_model (IGRF-14, its centred dipole),
nmax and orbit_model (J2), against the pure-Python physics functions (physics/igrf.py, sky.py,
orbit_j2.py: the reference implementation), not against the pythonfmu unit. The C port keeps the
Python operation order, so most outputs are bit-identical; the tolerances say where round-off may
differ."""

import functools
import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from c_hosting import compile_c
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from lorentz_fmu.cosim.instance import DISCARD, ERROR, OK, FmuInstance
from lorentz_fmu.fmi import lorentz_torque as lt
from lorentz_fmu.physics import epoch, igrf, orbit_j2, sky
from lorentz_fmu.physics.attitude import dcm
from lorentz_fmu.physics.orbit import Elements, initial_mean_anomaly
from lorentz_fmu.physics.reference import TorqueParameters
from lorentz_fmu.physics.torque import charge_moment_torque, report_torque
from lorentz_fmu.physics.vec import matvec, norm, tmatvec
from lorentz_fmu.verification.accuracy import torque_effect_error
from lorentz_fmu.verification.monolithic import STATE, simulate_monolithic
from test_native_agreement import (
    TORQUE_OUTPUTS,
    assert_agree,
    random_torque_inputs,
    random_torque_parameters,
    run_torque,
)
from test_native_coupled import PHASE_REL_TOL, RATE_REL_TOL, run_spacecraft

HERE = Path(__file__).resolve().parent
OUTPUTS = [v.name for v in lt.VARIABLES if v.causality == "output"]
ORBIT = ["X", "Y", "Z", "VX", "VY", "VZ", "f", "r"]
FIELD = ["BX", "BY", "BZ", "B"]
# IGRF-14 at degree 13 sums about 100 terms: C and Python run the same sums in the same order, so
# they agree to a few ulps at most (measured: bit for bit); 1e-12 of |B| is 0.05 pT at 750 km.
FIELD_REL_TOL = 1e-12  # 1, of |B| at that point
TORQUE_REL_TOL = 1e-12  # 1, of the largest torque component over the run
JD_FIRST, JD_LAST = igrf.load_coefficients().jds[0], igrf.load_coefficients().jds[-1]  # d, 1900 and 2030
EPOCH = epoch.jd_from_iso("2026-12-13T00:00:00Z")  # d


def reference_outputs(p: dict, t: float, q, w) -> dict[str, float]:
    """Every output of the torque unit at t [s] from the Python physics functions directly."""
    tp = TorqueParameters(**p)
    el = Elements(tp.a, tp.e, tp.inc, tp.raan, tp.argp, tp.f0, tp.mu)
    if tp.orbit_model == 2:
        el = orbit_j2.mean_elements(el)  # the given elements are osculating at t = 0
    st = sky.propagate_of(tp.orbit_model, el, t, initial_mean_anomaly(el))
    B0, beta_m, eta_m0 = sky.dipole_of(tp.field_model, tp.jd0, tp.B0, tp.beta_m, tp.eta_m0)
    if tp.field_model == 2:
        B0 = igrf.dipole_parameters(tp.jd0)[0]  # the report torque's D takes the epoch's dipole
    B_N = sky.field_N_of(tp.field_model, st, t, tp.jd0, tp.nmax, B0, beta_m, eta_m0, tp.omega_earth)
    n = math.sqrt(sum(x * x for x in q))
    A = dcm(tuple(x / n for x in q))

    def torque(Q: float):
        if tp.torque_model == 1:
            return report_torque(A, w, B_N, st.r, Q, tp.d, tp.h, B0, tp.omega_earth)
        offset = (tp.cx, tp.cy, tp.cz)
        return charge_moment_torque(A, w, st.r_N, st.v_N, B_N, Q, tp.d, tp.h, tp.omega_earth, offset)

    M_B, Mq_B = torque(tp.Q), torque(1.0)  # the torque, and per coulomb (issue 14)
    values = dict(zip(("Mx", "My", "Mz"), M_B, strict=True))
    values.update(zip(("Mqx", "Mqy", "Mqz"), Mq_B, strict=True))
    values.update(zip(("MqX", "MqY", "MqZ"), tmatvec(A, Mq_B), strict=True))
    values.update(zip(("MX", "MY", "MZ"), tmatvec(A, M_B), strict=True))
    values.update(zip(("BX", "BY", "BZ"), B_N, strict=True))
    values.update(zip(("Bx", "By", "Bz"), matvec(A, B_N), strict=True))
    values.update(zip(("X", "Y", "Z", "VX", "VY", "VZ"), (*st.r_N, *st.v_N), strict=True))
    values.update(B=norm(B_N), f=st.f, r=st.r)
    return values


def random_sky_parameters(rng: np.random.Generator, field_model: int, orbit_model: int) -> dict:
    p = random_torque_parameters(rng, int(rng.integers(1, 3)))
    p["a"] = rng.uniform(6.8e6, 4.2e7)  # m; IGRF is checked from 6,500 km out
    p["e"] = rng.uniform(0.0, min(0.3, 1.0 - 6.6e6 / p["a"]))
    jd0 = rng.uniform(JD_FIRST, JD_LAST - 1.0)  # d, a day before the end: room for the run
    nmax = int(rng.integers(1, 14))
    return {**p, "jd0": jd0, "field_model": field_model, "nmax": nmax, "orbit_model": orbit_model}


def run_both(fmu, params: dict, rng: np.random.Generator, n: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """(native rows, reference rows) of OUTPUTS at n random communication points (up to a day)."""
    native, ref = [], []
    with FmuInstance(fmu, "torque") as u:
        u.initialize(0.0, values=params)
        t = 0.0
        for _ in range(n):
            inputs = random_torque_inputs(rng)
            u.set(inputs)
            native.append(u.get(OUTPUTS))
            q = tuple(inputs[k] for k in ("q1", "q2", "q3", "q4"))
            w = tuple(inputs[k] for k in ("wx", "wy", "wz"))
            values = reference_outputs(params, t, q, w)
            ref.append([values[k] for k in OUTPUTS])
            h = float(rng.uniform(1.0, 7200.0))
            assert u.do_step(t, h) == OK
            t += h
        assert not [m for m in u.problems() if m.status > 1], u.problems()  # the norm warning may come
    return np.array(native), np.array(ref)


def columns(rows: np.ndarray, names: list[str]) -> np.ndarray:
    return rows[:, [OUTPUTS.index(n) for n in names]]


def assert_field_and_torque_agree(native: np.ndarray, ref: np.ndarray) -> None:
    B = columns(ref, ["B"])[:, 0]
    field_rel = (np.abs(columns(native, FIELD) - columns(ref, FIELD)).max(axis=1) / B).max()
    torque = ["Mx", "My", "Mz", "MX", "MY", "MZ"]
    scale = np.abs(columns(ref, torque)).max()
    torque_rel = np.abs(columns(native, torque) - columns(ref, torque)).max() / scale
    print(f"field: {field_rel:.2e} of |B|, torque: {torque_rel:.2e} of its largest component")
    assert field_rel <= FIELD_REL_TOL
    assert torque_rel <= TORQUE_REL_TOL


@pytest.mark.parametrize("orbit_model", [1, 2])
def test_igrf_field_and_torque_match_the_python_physics(orbit_model, native_torque):
    rng = np.random.default_rng(1200 + orbit_model)
    for _ in range(8):
        params = random_sky_parameters(rng, 2, orbit_model)
        native, ref = run_both(native_torque, params, rng)
        assert np.array_equal(columns(native, ORBIT), columns(ref, ORBIT))  # the orbit: bit for bit
        assert_field_and_torque_agree(native, ref)


def test_the_epochs_centred_dipole_is_igrfs_degree_1(native_torque):
    rng = np.random.default_rng(1210)
    for _ in range(6):
        params = random_sky_parameters(rng, 3, int(rng.integers(1, 3)))
        native, ref = run_both(native_torque, params, rng)
        assert np.array_equal(columns(native, ORBIT), columns(ref, ORBIT))
        assert_field_and_torque_agree(native, ref)
        # independently of the dipole formula: degree 1 of IGRF at jd0, turning with the Earth at the
        # GMST rate where the dipole turns at omega_earth (they part by 1e-12 rad/s, so only at t = 0)
        r_N = tuple(columns(native, ["X", "Y", "Z"])[0])
        B1 = igrf.field_N(r_N, params["jd0"], 0.0, nmax=1)
        assert np.abs(columns(native, FIELD[:3])[0] - B1).max() <= FIELD_REL_TOL * norm(B1)


def test_j2_orbit_is_orbit_j2_of_the_mean_elements(native_torque):
    rng = np.random.default_rng(1220)
    for _ in range(6):
        params = random_sky_parameters(rng, 1, 2)
        native, ref = run_both(native_torque, params, rng)
        assert np.array_equal(native, ref)  # field_model 1: every output bit for bit


def test_field_model_1_and_orbit_model_1_are_unchanged_bit_for_bit(native_torque):
    rng = np.random.default_rng(1230)
    for _ in range(4):
        params = random_sky_parameters(rng, 1, 1)
        params["jd0"] = rng.uniform(-1e7, 1e7)  # unused: no date check, no effect
        native, ref = run_both(native_torque, params, rng)
        assert np.array_equal(native, ref)
        legacy = {k: v for k, v in params.items() if k not in ("jd0", "field_model", "nmax", "orbit_model")}
        native_legacy, _ = run_both(native_torque, legacy, np.random.default_rng(0))
        native_again, _ = run_both(native_torque, params, np.random.default_rng(0))
        assert np.array_equal(native_legacy, native_again)


@functools.cache
def python_unit_has_the_sky(torque_fmu: Path) -> bool:
    """Whether the pythonfmu unit wires field_model (branch wip-sky1): its epoch's dipole moves B."""
    fields = []
    for values in ({}, {"jd0": EPOCH, "field_model": 3}):
        with FmuInstance(torque_fmu, "probe") as u:
            u.initialize(0.0, values=values)
            fields.append(u.get(["BX", "BY", "BZ"]))
    return fields[0] != fields[1]


@pytest.mark.parametrize(("field_model", "orbit_model"), [(2, 1), (2, 2), (3, 2)])
def test_the_native_and_the_pythonfmu_unit_agree_under_the_real_sky(
    field_model, orbit_model, native_torque, torque_fmu
):
    if not python_unit_has_the_sky(torque_fmu):
        pytest.skip("the pythonfmu unit does not wire jd0, field_model, orbit_model yet (wip-sky1)")
    rng = np.random.default_rng(1250 + 10 * field_model + orbit_model)
    for _ in range(2):
        params = random_sky_parameters(rng, field_model, orbit_model)
        times = np.concatenate([[0.0], np.cumsum(rng.uniform(1.0, 7200.0, size=6))])
        inputs = [random_torque_inputs(rng) for _ in range(len(times) - 1)]
        native = run_torque(native_torque, params, inputs, times)
        python = run_torque(torque_fmu, params, inputs, times)
        assert_agree(native, python, TORQUE_OUTPUTS)


def date_messages(fmu, start: float, stop: float | None, jd0: float) -> list[str]:
    """What a unit logs (Error, Discard) for a date outside IGRF-14 at initialization or in a step."""
    with FmuInstance(fmu, "u") as u:
        try:
            u.initialize(start, stop_time=stop, values={"jd0": jd0, "field_model": 2})
            while u.do_step(start, 10.0) == OK:
                start += 10.0
        except FMICallException:
            pass
        prefix = "fmi2ExitInitializationMode: "  # the pythonfmu guard names the call
        return [m.message.removeprefix(prefix) for m in u.problems() if m.status in (DISCARD, ERROR)]


def test_the_date_messages_are_the_pythonfmu_units(native_torque, torque_fmu):
    if not python_unit_has_the_sky(torque_fmu):
        pytest.skip("the pythonfmu unit does not wire jd0, field_model, orbit_model yet (wip-sky1)")
    near_end = JD_LAST - 25.0 / 86400.0
    for start, stop, jd0 in [
        (0.0, None, JD_LAST + 1.0),
        (0.0, 30.0, near_end),
        (-1e13, None, EPOCH),
        (0.0, None, near_end),
    ]:
        native = date_messages(native_torque, start, stop, jd0)
        python = [m for m in date_messages(torque_fmu, start, stop, jd0) if "py exception" not in m]
        assert native and native == python


def check_jd_message(jd: float, what: str) -> str:
    with pytest.raises(ValueError) as exc:
        igrf.check_jd(jd, what=what)
    return str(exc.value)


@pytest.mark.parametrize("fixture", ["native_torque", "native_spacecraft"])
@pytest.mark.parametrize("jd0", [JD_FIRST - 1e-3, JD_LAST + 1e-3, 1e12, math.inf])
def test_a_date_outside_igrf_is_an_error_at_initialization(fixture, jd0, request):
    fmu = request.getfixturevalue(fixture)
    for field_model in (2, 3):
        with FmuInstance(fmu, "u") as u:
            with pytest.raises(FMICallException):
                u.initialize(0.0, values={"jd0": jd0, "field_model": field_model})
            messages = [m.message for m in u.problems() if m.status == ERROR]
            if math.isfinite(jd0):
                expected = "parameter " + check_jd_message(jd0, "jd0")  # as parameter_errors() says it
            else:  # the range check of every parameter comes first
                expected = "parameter jd0 = inf d is not finite"
            assert any(m.startswith(expected) for m in messages), messages
    with FmuInstance(fmu, "u") as u:  # the report's dipole needs no date
        if math.isfinite(jd0):
            u.initialize(0.0, values={"jd0": jd0, "field_model": 1})


def test_the_date_message_is_igrfs_for_random_dates_outside(native_torque):
    rng = np.random.default_rng(1240)
    dates = [
        *rng.uniform(-2e6, JD_FIRST, 10),  # before 1900, also before the year 1 (no ISO text)
        *rng.uniform(JD_LAST, 6e6, 10),  # after 2030, also after the year 9999
        *(JD_FIRST - 10 ** -rng.uniform(0, 9, 5)),  # just outside: the ISO text rounds to the ms
        *(JD_LAST + 10 ** -rng.uniform(0, 9, 5)),
    ]
    for jd0 in map(float, dates):
        with FmuInstance(native_torque, "u") as u:
            with pytest.raises(FMICallException):
                u.initialize(0.0, values={"jd0": jd0, "field_model": 2})
            assert "parameter " + check_jd_message(jd0, "jd0") in [m.message for m in u.problems()]


@pytest.mark.parametrize("fixture", ["native_torque", "native_spacecraft"])
def test_the_stop_time_and_a_step_past_2030_under_igrf(fixture, request):
    fmu = request.getfixturevalue(fixture)
    jd0 = JD_LAST - 25.0 / 86400.0  # 25 s before 2030-01-01
    with FmuInstance(fmu, "u") as u:
        with pytest.raises(FMICallException):
            u.initialize(0.0, stop_time=30.0, values={"jd0": jd0, "field_model": 2})
        expected = check_jd_message(jd0 + 30.0 / 86400.0, "jd0 + stopTime (stopTime = 30.0 s)")
        assert expected in [m.message for m in u.problems()]
    with FmuInstance(fmu, "u") as u:
        u.initialize(0.0, stop_time=20.0, values={"jd0": jd0, "field_model": 2, "orbit_model": 2})
        assert u.do_step(0.0, 10.0) == OK
        assert u.do_step(10.0, 10.0) == OK
        assert u.do_step(20.0, 10.0) == DISCARD
        reason = check_jd_message(jd0 + 30.0 / 86400.0, "jd0 + t (t = 30.0 s)")
        discards = [m.message for m in u.problems() if m.status == DISCARD]
        assert any(m.startswith(f"doStep at t = 20.0 s, h = 10.0 s discarded: {reason}") for m in discards), (
            discards
        )
        assert u.do_step(20.0, 5.0) == OK  # the unit stayed at t = 20 s; 2030-01-01 itself is valid
    with FmuInstance(fmu, "u") as u:  # the epoch's dipole holds at any later time
        u.initialize(0.0, values={"jd0": jd0, "field_model": 3})
        assert u.do_step(0.0, 3600.0) == OK


def test_charged_spacecraft_under_igrf_and_j2_matches_the_monolithic_reference(native_spacecraft):
    params = {"Q": 1.0, "jd0": EPOCH, "field_model": 2, "nmax": 13, "orbit_model": 2, "torque_model": 1}
    stop = 120.0
    t, rows = run_spacecraft(native_spacecraft, stop, 10.0, params)
    full = {**{k: v for k, v in TorqueParameters().__dict__.items()}, **params}

    def torque(tt, q, w):
        m = reference_outputs(full, tt, q, w)
        return (m["Mx"], m["My"], m["Mz"])

    mono = simulate_monolithic(t, torque=torque)
    ref = np.column_stack([mono[f"attitude.{n}"] for n in STATE])
    got = rows[:, :7]
    wz = abs(ref[0, 6])
    assert np.abs(got[:, :4] - ref[:, :4]).max() <= PHASE_REL_TOL * wz * stop
    assert np.abs(got[:, 4:] - ref[:, 4:]).max() <= RATE_REL_TOL * np.abs(ref[:, 4:]).max()
    free = simulate_monolithic(t[[0, -1]], {"Q": 0.0})
    free_row = np.array([free[f"attitude.{n}"][-1] for n in STATE])
    # the torque changes the state measurably, and the native unit follows that change to 1e-6
    assert torque_effect_error(got[-1], ref[-1], free_row) <= 1e-6
    # IGRF, not the dipole: the same run with the report's dipole ends elsewhere
    _, dipole_rows = run_spacecraft(native_spacecraft, stop, 10.0, {**params, "field_model": 1})
    assert np.abs(dipole_rows[-1, 4:7] - got[-1, 4:7]).max() > 1e3 * RATE_REL_TOL * np.abs(ref[:, 4:]).max()


@pytest.mark.parametrize("model", ["LorentzTorque", "ChargedSpacecraft"])
def test_sky_session_under_valgrind_has_no_invalid_access_and_no_leak(model, native_dir, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed")
    session = compile_c(HERE / "sky_session.c", tmp_path / "sky_session")
    fmu = native_dir / f"{model}.fmu"
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    zipfile.ZipFile(fmu).extractall(tmp_path / "x")
    lib = tmp_path / "x" / "binaries" / "linux64" / f"{model}.so"
    names = ("jd0", "field_model", "nmax", "orbit_model", "B")
    cmd = [valgrind, "--error-exitcode=99", "--leak-check=full", str(session), str(lib), md.guid]
    cmd += [str(vr[n]) for n in names] + [repr(JD_LAST)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    assert "All heap blocks were freed" in proc.stderr or "definitely lost: 0 bytes" in proc.stderr
    assert 1e-6 < float(proc.stdout) < 1e-4  # T, |B| at the orbit: tens of microtesla
    assert "outside IGRF's valid range 1900-01-01 to 2030-01-01" in proc.stderr


def test_the_sky_parameters_are_appended_and_no_value_reference_moves(native_torque, native_spacecraft):
    sky_names = ["jd0", "field_model", "nmax", "orbit_model"]
    # the value references of the release before issue 12 (LorentzTorque: 46 variables;
    # ChargedSpacecraft: 65, torque parameters, attitude parameters, outputs, n_steps)
    before = {
        native_torque: {"a": 0, "cz": 17, "q1": 18, "Mx": 25, "r": 45},
        native_spacecraft: {"a": 0, "cz": 17, "Ix": 18, "max_steps": 31, "q1": 32, "Mx": 43, "n_steps": 64},
    }
    for fmu, anchors in before.items():
        vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
        n_old = max(anchors.values()) + 1
        assert {k: vr[k] for k in anchors} == anchors
        assert [vr[n] for n in sky_names] == list(range(n_old, n_old + 4))
