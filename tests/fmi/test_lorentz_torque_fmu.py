"""LorentzTorque.fmu through fmpy: interface, feedthrough, time, parameters, bad input."""

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from lorentz_fmu.cosim.instance import DISCARD, FATAL, OK, WARNING, FmuInstance
from lorentz_fmu.physics import reference as ref
from torque_oracle import INPUTS, OUTPUTS, expected_outputs, max_group_error

PLUMBING_REL_TOL = 1e-12  # the FMU and the oracle run the same physics: only plumbing can differ
rng = np.random.default_rng(2)


def random_quaternion():
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def read_outputs(unit: FmuInstance) -> dict[str, float]:
    return dict(zip(OUTPUTS, unit.get(OUTPUTS), strict=True))


def test_fmpy_validate_finds_no_problems(torque_fmu):
    assert validate_fmu(str(torque_fmu)) == []


def test_model_description_units_ranges_and_dependencies(torque_fmu):
    md = read_model_description(str(torque_fmu))
    units = {u.name for u in md.unitDefinitions}
    by_name = {v.name: v for v in md.modelVariables}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name
            if v.unit == "rad":
                assert v.displayUnit == "deg", v.name
    assert by_name["e"].min == "0.0" and by_name["e"].max == "1.0"
    assert by_name["torque_model"].min == "1" and by_name["torque_model"].max == "2"
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    # Q_in: the torque is the input charge's when charge_from_input is true (issue 14)
    assert deps["Mx"] == ["Q_in", "q1", "q2", "q3", "q4", "wy", "wz"]
    assert deps["Mz"] == ["Q_in", "q1", "q2", "q3", "q4", "wx", "wy"]
    assert deps["Mqx"] == ["q1", "q2", "q3", "q4", "wy", "wz"]  # per coulomb: not the charge
    assert deps["MqX"] == sorted(INPUTS)
    assert deps["MX"] == sorted([*INPUTS, "Q_in"])
    assert deps["Bx"] == ["q1", "q2", "q3", "q4"]
    for name in ["BX", "B", "X", "VZ", "f", "r"]:
        assert deps[name] == [], name
    initial = {u.variable.name for u in md.initialUnknowns}
    assert initial == set(OUTPUTS)
    assert md.defaultExperiment.stopTime == str(ref.PERIOD)
    assert md.coSimulation.canGetAndSetFMUstate


def test_set_inputs_then_get_outputs_without_doStep(torque_fmu):
    params = {"Q": 0.5, "torque_model": 1}
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(123.0, values=params)
        for _ in range(20):
            q, w = random_quaternion(), rng.normal(size=3)
            u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
            assert max_group_error(read_outputs(u), expected_outputs(params, 123.0, q, w)) < PLUMBING_REL_TOL


def test_after_doStep_outputs_belong_to_t_plus_h(torque_fmu):
    q, w = random_quaternion(), np.array([0.1, -0.2, 3.0])
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(0.0, values={"Q": 1.0})
        u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        t = 0.0
        for h in [0.5, 7.0, 100.0, 1e-3]:
            assert u.do_step(t, h) == OK
            t += h
            assert max_group_error(read_outputs(u), expected_outputs({"Q": 1.0}, t, q, w)) < PLUMBING_REL_TOL


def test_simulate_fmu_with_input_array_reproduces_physics(torque_fmu):
    dt, n = 2.0, 60
    times = np.arange(n + 1) * dt
    spin = 0.31  # rad/s, a slow attitude change so the rows differ
    quats = np.array(
        [[0.1 * math.sin(0.01 * t), 0.0, math.sin(spin * t / 2), math.cos(spin * t / 2)] for t in times]
    )
    quats /= np.linalg.norm(quats, axis=1)[:, None]
    rates = np.column_stack([0.01 * np.cos(times), 0.02 * np.ones_like(times), spin + 0 * times])
    signals = np.zeros(n + 1, dtype=[("time", float)] + [(name, float) for name in INPUTS])
    signals["time"] = times
    for i, name in enumerate(INPUTS):
        signals[name] = np.column_stack([quats, rates])[:, i]
    params = {"Q": 1.0}
    res = simulate_fmu(
        str(torque_fmu),
        stop_time=times[-1],
        output_interval=dt,
        input=signals,
        start_values=params,
        output=OUTPUTS,
    )
    assert len(res) == n + 1
    for k, row in enumerate(res):
        # fmpy samples the outputs after doStep(t_{k-1}, dt), with the inputs it set at t_{k-1}.
        j = max(k - 1, 0)
        expected = expected_outputs(params, row["time"], quats[j], rates[j])
        assert max_group_error({name: row[name] for name in OUTPUTS}, expected) < PLUMBING_REL_TOL


@pytest.mark.parametrize("seed", range(12))
def test_random_parameters_over_valid_ranges(torque_fmu, seed):
    g = np.random.default_rng(seed)
    e = g.uniform(0, 0.6)
    params = {
        "a": 6378137.0 / (1 - e) * g.uniform(1.0, 6.0),
        "e": e,
        "inc": g.uniform(0, math.pi),
        "raan": g.uniform(-7, 7),
        "argp": g.uniform(-7, 7),
        "f0": g.uniform(-20, 20),
        "Q": g.uniform(-10, 10),
        "d": g.uniform(0, 5),
        "h": g.uniform(0, 5),
        "beta_m": g.uniform(0, math.pi),
        "eta_m0": g.uniform(-7, 7),
        "B0": g.uniform(1e15, 1e16),
        "omega_earth": g.uniform(-1e-4, 1e-4),
        "torque_model": int(g.integers(1, 3)),
        "cx": g.normal(0, 0.2),
        "cy": g.normal(0, 0.2),
        "cz": g.normal(0, 0.2),
    }
    with FmuInstance(torque_fmu, f"torque{seed}") as u:
        t0 = float(g.uniform(-1e4, 1e4))
        u.initialize(t0, values=params)
        t = t0
        for _ in range(5):
            q = g.normal(size=4)
            q /= np.linalg.norm(q)
            w = g.normal(size=3)
            u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
            assert max_group_error(read_outputs(u), expected_outputs(params, t, q, w)) < PLUMBING_REL_TOL
            h = float(g.uniform(0.01, 500))
            assert u.do_step(t, h) == OK
            t += h
        assert not u.problems()


def test_two_instances_in_one_process_do_not_interfere(torque_fmu):
    p1, p2 = {"Q": 1.0, "a": 7.0e6}, {"Q": -3.0, "a": 8.0e6, "torque_model": 2, "cz": 0.1}
    q, w = random_quaternion(), np.array([0.2, 0.1, 2.0])
    with FmuInstance(torque_fmu, "one") as u1, FmuInstance(torque_fmu, "two") as u2:
        u1.initialize(0.0, values=p1)
        u2.initialize(0.0, values=p2)
        for u in (u1, u2):
            u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        for k in range(3):
            assert u1.do_step(10.0 * k, 10.0) == OK
            assert u2.do_step(10.0 * k, 10.0) == OK
        t = 30.0
        assert max_group_error(read_outputs(u1), expected_outputs(p1, t, q, w)) < PLUMBING_REL_TOL
        assert max_group_error(read_outputs(u2), expected_outputs(p2, t, q, w)) < PLUMBING_REL_TOL


BAD_PARAMETERS = [
    ("a", -1.0, "a = -1.0 m"),
    ("a", 0.0, "a = 0.0 m"),
    ("e", -0.1, "e = -0.1"),
    ("e", 1.0, "e = 1.0"),
    ("d", -0.5, "d = -0.5 m"),
    ("h", -2.0, "h = -2.0 m"),
    ("mu", 0.0, "mu = 0.0 m3/s2"),
    ("B0", -1.0, "B0 = -1.0 T.m3"),
    ("torque_model", 3, "torque_model = 3"),
    ("Q", math.nan, "Q = nan C"),
    ("inc", math.inf, "inc = inf rad"),
    ("raan", -math.inf, "raan = -inf rad"),
]


@pytest.mark.parametrize(("name", "value", "text"), BAD_PARAMETERS)
def test_bad_parameter_is_rejected_with_a_clear_message(torque_fmu, name, value, text):
    with FmuInstance(torque_fmu, "torque") as u:
        with pytest.raises(FMICallException) as exc:
            u.initialize(0.0, values={name: value})
        assert exc.value.status == FATAL  # pythonfmu's only non-OK status for a failing call
        errors = [m.message for m in u.messages if m.status == 3]
        assert len(errors) == 1
        assert text in errors[0] and "valid:" in errors[0], errors[0]


def test_perigee_below_earth_surface_is_rejected(torque_fmu):
    with FmuInstance(torque_fmu, "torque") as u:
        with pytest.raises(FMICallException):
            u.initialize(0.0, values={"a": 7.0e6, "e": 0.2})
        (msg,) = [m.message for m in u.messages if m.status == 3]
        assert "perigee" in msg and "a = 7000000.0 m" in msg and "e = 0.2" in msg and "6378137 m" in msg


@pytest.mark.parametrize(
    ("q", "w", "text"),
    [
        ((0, 0, 0, 0), (0, 0, 1), "norm 0.0"),
        ((math.nan, 0, 0, 1), (0, 0, 1), "norm nan"),
        ((math.inf, 0, 0, 1), (0, 0, 1), "norm inf"),
        ((0, 0, 0, 1), (0, math.nan, 1), "body rates"),
        ((0, 0, 0, 1), (0, 0, -math.inf), "body rates"),
    ],
)
def test_bad_inputs_discard_the_step_and_never_emit_nan(torque_fmu, q, w, text):
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(0.0, values={"Q": 1.0})
        u.set(dict(zip(INPUTS, [0, 0, 0, 1, 0.1, 0.2, 3.0], strict=True)))
        good = read_outputs(u)
        assert u.do_step(0.0, 1.0) == OK
        u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        values = read_outputs(u)
        assert all(math.isfinite(x) for x in values.values())
        assert values["Mx"] == good["Mx"] != 0.0  # the torque keeps its last valid value
        assert values["X"] != good["X"]  # while the orbit, which needs no input, moves on
        assert u.do_step(1.0, 1.0) == DISCARD
        reasons = [m.message for m in u.messages if m.status == DISCARD]
        assert reasons and text in reasons[-1] and "t = 1.0 s" in reasons[-1]


def test_non_unit_quaternion_is_normalized_and_logged_once(torque_fmu):
    q = np.array([0.1, 0.2, 0.3, 0.9]) * 1.01
    w = np.array([0.1, 0.2, 3.0])
    with FmuInstance(torque_fmu, "torque") as u:
        u.initialize(0.0, values={"Q": 1.0})
        u.set(dict(zip(INPUTS, [*q, *w], strict=True)))
        assert max_group_error(read_outputs(u), expected_outputs({"Q": 1.0}, 0.0, q, w)) < PLUMBING_REL_TOL
        for k in range(3):
            assert u.do_step(float(k), 1.0) == OK
            u.set({"q1": q[0] * (1 + 0.01 * k)})
            read_outputs(u)
        warnings = [m for m in u.messages if m.status == WARNING]
        assert len(warnings) == 1 and "normalized" in warnings[0].message


def run_python(code: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=300, cwd=cwd
    )


def test_repeated_rejection_and_instantiation_never_crash_the_importer(torque_fmu):
    # Regression for two pythonfmu 0.7.0 reference-count bugs (see build.py and fmi/errors.py),
    # in a child process so that a crash fails this test instead of killing the suite.
    proc = run_python(f"""
        from fmpy.fmi1 import FMICallException
        from lorentz_fmu.cosim.instance import FmuInstance
        for i in range(25):
            with FmuInstance({str(torque_fmu)!r}, f"i{{i}}") as u:
                try:
                    u.initialize(0.0, values={{"e": 2.0}} if i % 2 else {{}})
                except FMICallException:
                    pass
        print("survived")
    """)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "survived" in proc.stdout


def test_fmu_runs_its_bundled_physics_not_the_hosts(torque_fmu, tmp_path):
    # A decoy lorentz_fmu, imported first, whose torque is wrong: the FMU must not use it.
    decoy = tmp_path / "decoy" / "lorentz_fmu"
    (decoy / "physics").mkdir(parents=True)
    (decoy / "__init__.py").write_text("")
    (decoy / "physics" / "__init__.py").write_text("")
    (decoy / "physics" / "torque.py").write_text("def report_torque(*a, **k):\n    return (1.0, 2.0, 3.0)\n")
    proc = run_python(f"""
        import sys
        sys.path.insert(0, {str(decoy.parent)!r})
        import lorentz_fmu.physics.torque
        assert lorentz_fmu.physics.torque.report_torque() == (1.0, 2.0, 3.0)
        from fmpy import simulate_fmu
        res = simulate_fmu({str(torque_fmu)!r}, stop_time=10.0, output_interval=1.0,
                           start_values={{"Q": 1.0}}, output=["Mx"])
        print(repr(float(res["Mx"][-1])))
    """)
    assert proc.returncode == 0, proc.stderr[-2000:]
    expected = expected_outputs({"Q": 1.0}, 10.0, (0, 0, 0, 1), (0, 0, 0))
    assert float(proc.stdout.split()[-1]) == pytest.approx(expected["Mx"], rel=1e-12)


def test_an_internal_error_in_doStep_discards_instead_of_raising():
    # pythonfmu would turn an exception into fmi2Fatal; the slaves turn it into a Discard.
    from lorentz_fmu.fmi.lorentz_torque import LorentzTorque

    slave = LorentzTorque(instance_name="direct")
    slave.setup_experiment(2.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()

    def broken(t, h):
        raise ZeroDivisionError("boom")

    slave._do_step = broken
    assert slave.do_step(2.0, 1.0) is False
    (msg,) = [m.msg for m in slave.log_queue]
    assert "doStep at t = 2.0 s discarded: internal error ZeroDivisionError('boom')" in msg
