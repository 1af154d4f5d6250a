"""examples/charge_control.py and .toml: the controlled spinner on a short horizon (V never
increases, the charge stays within Q_max, the co-simulation follows a monolithic integration
of the same closed loop), and the ten-orbit claims of docs/charge_control.md (slow)."""

import math
import shutil

import numpy as np
import pytest
from lorentz_fmu.physics.attitude import angular_momentum_N, dcm
from lorentz_fmu.physics.charge_control import control
from lorentz_fmu.physics.torque_unit import TorqueUnitModel, torque_parameters
from lorentz_fmu.scenario import load
from lorentz_fmu.verification.monolithic import simulate_monolithic

SHORT = 240.0  # s, the default run
ANGLE_NOISE = 1e-12  # rad: |H| is kept by the attitude unit to its rtol 1e-12, so its direction
Q_MAX = 1.0  # C
# 1, of the angle's fall over the short run: the co-simulation (0.2 s, predictor-corrector)
# against the monolithic closed loop; measured 8e-7
COSIM_REL_TOL = 1e-4


@pytest.fixture(scope="module")
def example(examples):
    return examples.charge_control


@pytest.fixture(scope="module")
def short_run(example, fmu_dir):
    return example.run_case("controlled", stop=SHORT, step=0.2, native=False, build_dir=fmu_dir)


def test_the_scenario_is_the_issues(example):
    sc = load(example.SCENARIO)
    assert list(sc.units) == ["attitude", "controller", "torque"]
    a, c, t = (sc.parameters[n] for n in sc.units)
    H0 = np.array(
        angular_momentum_N(
            (a["q1_0"], a["q2_0"], a["q3_0"], a["q4_0"]),
            (a["wx_0"], a["wy_0"], a["wz_0"]),
            (a["Ix"], a["Iy"], a["Iz"]),
        )
    )
    target = example.target()
    angle = math.degrees(math.atan2(np.linalg.norm(np.cross(H0, target)), H0 @ target))
    assert angle == pytest.approx(10.0, abs=1e-5)  # deg: 6 digits of the target
    assert c["Q_max"] == Q_MAX and t["torque_model"] == 1 and t["charge_from_input"] is True


def test_short_run_never_increases_the_angle_and_keeps_the_charge(example, short_run):
    m = example.measure(short_run)
    # the controller's own angle is the one computed here from the recorded H
    assert np.max(np.abs(short_run["controller.angle"] - m.angle)) <= ANGLE_NOISE
    assert m.max_rise <= ANGLE_NOISE  # V = 1 - cos(angle) never increases
    assert m.fall > 100 * ANGLE_NOISE
    assert np.max(np.abs(short_run["controller.Q"])) <= Q_MAX
    assert m.max_abs_Q <= Q_MAX * (1 + 1e-12)  # the charge the torque was evaluated for
    assert m.ratio >= 0.8


def test_short_run_follows_the_monolithic_closed_loop(example, short_run):
    """The same law evaluated continuously inside one ODE (no hold, no exchange): the
    co-simulated fall of the angle agrees with it."""
    sc = load(example.SCENARIO)
    a, c = sc.parameters["attitude"], sc.parameters["controller"]
    model = TorqueUnitModel(
        torque_parameters({k: v for k, v in sc.parameters["torque"].items() if k != "charge_from_input"})
    )
    inertia = (a["Ix"], a["Iy"], a["Iz"])
    target = tuple(example.target())

    def torque(t, q, w):
        n = math.sqrt(sum(x * x for x in q))
        q = tuple(x / n for x in q)
        st, B_N = model.orbit(t)
        A = dcm(q)
        Mq_B = np.array(model.torque_B(A, w, st, B_N, 1.0))
        Mq_N = tuple(np.array(A).T @ Mq_B)
        law = control(angular_momentum_N(q, w, inertia), Mq_N, target, c["Q_max"], c["width"])
        return tuple(law.Q_cmd * Mq_B)

    t_eval = np.array([0.0, SHORT])
    ref = simulate_monolithic(t_eval, attitude_params=a, torque=torque, rtol=1e-10, atol=1e-12)
    q, w = (
        [ref[f"attitude.{n}"][-1] for n in ("q1", "q2", "q3", "q4")],
        [ref[f"attitude.{n}"][-1] for n in ("wx", "wy", "wz")],
    )
    H = np.array(angular_momentum_N(tuple(q), tuple(w), inertia))
    angle_ref = math.atan2(np.linalg.norm(np.cross(H, target)), H @ target)
    m = example.measure(short_run)
    fall_ref = m.angle[0] - angle_ref
    assert m.fall == pytest.approx(fall_ref, rel=COSIM_REL_TOL)


@pytest.mark.slow
def test_ten_orbits_reach_eighty_percent_of_the_bound_orbit_by_orbit(example, fmu_dir):
    if not (shutil.which("cc") or shutil.which("gcc")):
        pytest.skip("no C compiler")
    for case in ("controlled", "tau = 10 s", "tau = 100 s"):
        res = example.run_case(case, build_dir=fmu_dir)  # native units, native engine
        m = example.measure(res)
        assert m.ratio >= 0.8, case
        assert np.all(np.diff(m.orbit_angles) < 0), case  # the angle falls orbit by orbit
        # valid ranges: the charge, the angle, |H| (the torque turns H; its w_g part barely
        # changes |H|), every recorded value finite
        assert m.max_abs_Q <= Q_MAX * (1 + 1e-12) and np.max(np.abs(res["controller.Q"])) <= Q_MAX
        assert np.all((m.angle >= 0) & (m.angle <= math.pi))
        assert m.H_change < 1e-6  # measured 8.6e-8 (tau = 0)
        assert all(np.isfinite(res[n]).all() for n in res.dtype.names)
